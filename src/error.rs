//! The error type of every fallible orient call, and its `Result` alias.

/// Everything that can go wrong in orient. Messages are one line and name
/// what was expected and what was found.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The Vulkan loader (`libvulkan.so.1`) could not be loaded.
    #[error("no Vulkan loader: {0}; install lavapipe (`apt-get install mesa-vulkan-drivers libvulkan1`) or use the CPU backend (`--backend cpu`)")]
    NoLoader(String),
    /// The loader works but offers no usable compute device.
    #[error("no usable Vulkan device: {0}; install lavapipe (`apt-get install mesa-vulkan-drivers`) or use the CPU backend (`--backend cpu`)")]
    NoDevice(String),
    /// The crate was built without the `gpu` feature.
    #[error("this build of orient has no GPU backend (built without the `gpu` feature)")]
    GpuNotBuilt,
    /// The device lacks something a kernel needs (e.g. shaderFloat64).
    #[error("device does not support {0}")]
    Unsupported(String),
    /// Host or device memory ran out.
    #[error("out of memory: {0}")]
    OutOfMemory(String),
    /// The device was lost; this engine submits nothing more.
    #[error("device lost: {0}")]
    DeviceLost(String),
    /// A submission did not finish in time.
    #[error("GPU work did not finish within {0} ms")]
    Timeout(u64),
    /// Any other Vulkan failure, with the call that returned it.
    #[error("Vulkan call {call} failed: {result}")]
    Vulkan {
        /// The Vulkan entry point that failed.
        call: &'static str,
        /// The `VkResult` it returned, as text.
        result: String,
    },
    /// Input lengths do not broadcast against each other.
    #[error("length mismatch: {name} has {found} elements, expected {expected} or 1")]
    LengthMismatch {
        /// The argument that has the wrong length.
        name: &'static str,
        /// The length every argument must have (or 1).
        expected: usize,
        /// The length it has.
        found: usize,
    },
    /// An output slice has the wrong length.
    #[error("{name} has room for {found} elements, expected {expected}")]
    OutputLength {
        /// The output argument.
        name: &'static str,
        /// The number of elements the call produces.
        expected: usize,
        /// The number of elements the slice holds.
        found: usize,
    },
    /// An element is invalid (see [`crate::status`]); `index` is its position.
    #[error("invalid element at index {index}: {reason}")]
    InvalidElement {
        /// Index of the first invalid element.
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A table bound whole (keyframes) does not fit the device's per-binding
    /// range or the memory budget; split the job.
    #[error("{what} is {bytes} bytes, more than the {limit} bytes the device allows for it; split the job")]
    TableTooLarge {
        /// The table: `the table of keys` from [`Engine::sample`](crate::Engine::sample)
        /// and its kin, `table 1 of kernel sample` from the generic calls.
        what: String,
        /// Its size in bytes.
        bytes: u64,
        /// The limit it exceeds.
        limit: u64,
    },
    /// Keyframe times of a track do not increase strictly.
    #[error("key times not increasing in track {track} at key {key}")]
    KeysNotIncreasing {
        /// The track (0-based).
        track: usize,
        /// The first key (0-based, within the track) not after its predecessor.
        key: usize,
    },
    /// A configuration value is out of range.
    #[error("invalid configuration: {0}")]
    Config(String),
}

/// `Result` with orient's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

//! [`Engine`]: one entry point that runs any kernel on the chosen backend.

use std::sync::OnceLock;
use std::time::Duration;

use crate::cpu::{self, Arg};
use crate::kernel::{Column, Elem, Kernel, Table};
use crate::status::Status;
use crate::{Error, Real, Result};

/// Where a job runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Backend {
    /// Per call, the faster of the GPU and the CPU for that kernel and
    /// size: the CPU for small jobs, else as a calibration measured once
    /// per kernel and cached on disk says (see
    /// [`calibrate`](crate::calibrate)); the CPU, with a notice (see
    /// [`Engine::notice`]), where Vulkan has no device.
    #[default]
    Auto,
    /// The Vulkan device (lavapipe or a real GPU); an error if there is none.
    Gpu,
    /// The CPU twins on every core.
    Cpu,
    /// The scalar glam oracle on one thread: what every test diffs against.
    Reference,
}

impl Backend {
    /// Parses `auto`, `gpu`, `cpu` or `reference`.
    pub fn parse(s: &str) -> Option<Backend> {
        match s {
            "auto" => Some(Backend::Auto),
            "gpu" => Some(Backend::Gpu),
            "cpu" => Some(Backend::Cpu),
            "reference" => Some(Backend::Reference),
            _ => None,
        }
    }

    /// The name `parse` accepts.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Gpu => "gpu",
            Backend::Cpu => "cpu",
            Backend::Reference => "reference",
        }
    }
}

/// How an [`Engine`] is built. Every field has a working default.
#[derive(Debug, Clone, Default)]
pub struct EngineConfig {
    /// Enable the Khronos validation layer and collect its messages (see
    /// [`Engine::validation_messages`]). Also on when `ORIENT_VALIDATION=1`.
    pub validation: bool,
    /// Device selector: an index in `orient info`'s order or a name
    /// substring. Defaults to the `ORIENT_DEVICE` environment variable.
    pub device: Option<String>,
    /// Lower the per-binding byte limit (default: the device's
    /// maxStorageBufferRange). For tests of the chunking.
    pub max_storage_buffer_range: Option<u64>,
    /// Lower the workgroups per dispatch (default: `maxComputeWorkGroupCount[0]`).
    pub max_workgroup_count: Option<u32>,
    /// Bytes of device memory one job may hold (default: half the heap).
    pub memory_budget: Option<u64>,
    /// Threads for [`Backend::Cpu`], and for the GPU backend's host copies
    /// of 4 MiB and more into and out of device memory (default: all
    /// cores).
    pub threads: Option<usize>,
    /// Fault injection for tests: every device buffer allocation larger
    /// than this many bytes fails with [`Error::OutOfMemory`], as a full
    /// heap would. The engine stays usable for smaller jobs.
    pub fail_allocations_over: Option<u64>,
    /// Milliseconds one GPU submission may take before [`Error::Timeout`]
    /// (default 120,000). After a timeout the engine submits nothing more
    /// ([`Error::DeviceLost`]); drop it and make a new one.
    pub fence_timeout_ms: Option<u64>,
    /// Bind the kernels' buffers through descriptor sets even where the
    /// device offers buffer device addresses, which are otherwise used
    /// (see [`DeviceInfo::buffer_device_address`]); for comparing the two.
    /// [`Engine::record`] and engines on a caller's device always bind.
    /// Also on when `ORIENT_DESCRIPTOR_BINDINGS=1`.
    pub descriptor_bindings: bool,
    /// Whether the kernels' subgroups claim their work from a counter
    /// while they run, so that a core the machine slows down is left less
    /// of it, instead of each workgroup taking a fixed share. Claiming
    /// dispatches only 4 workgroups per host core, which suits a CPU
    /// device, not a GPU. Default (`None`): on CPU devices such as
    /// lavapipe, which gives each of its threads a fixed share of a
    /// dispatch's workgroups; off on GPUs. Only the addressed kernels
    /// claim (see
    /// [`descriptor_bindings`](Self::descriptor_bindings)). When `None`,
    /// `ORIENT_CLAIM_WORK=1` or `0` sets it.
    pub claim_work: Option<bool>,
}

impl EngineConfig {
    /// [`threads`](Self::threads), or every core, at least 1.
    pub(crate) fn thread_count(&self) -> usize {
        self.threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
            .max(1)
    }
}

/// A Vulkan device as `orient info` reports it.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DeviceInfo {
    /// Position in the loader's enumeration (what `ORIENT_DEVICE` takes).
    pub index: usize,
    /// The device name, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`.
    pub name: String,
    /// Discrete, integrated, virtual or CPU.
    pub kind: DeviceKind,
    /// The Vulkan version the device supports.
    pub api_version: String,
    /// Driver name and version.
    pub driver: String,
    /// Whether the device supports f64 in shaders.
    pub shader_f64: bool,
    /// Whether the device supports 64-bit integers in shaders
    /// (shaderInt64), which the addressed kernels need besides
    /// [`DeviceInfo::buffer_device_address`] and
    /// [`DeviceInfo::subgroup_ballot`].
    pub shader_int64: bool,
    /// Whether compute shaders may use subgroup ballot operations
    /// (Vulkan 1.1's subgroupSupportedOperations and Stages): the
    /// keyframe-sampling kernels need them (see
    /// [`Kernel::uses_subgroups`](crate::Kernel::uses_subgroups)), and so
    /// do the addressed variants of every kernel, whose element loop
    /// claims work with them (see [`EngineConfig::claim_work`]).
    pub subgroup_ballot: bool,
    /// Invocations per subgroup (Vulkan 1.1's subgroupSize; 8 on lavapipe
    /// with 256-bit vectors). A claim of the element loop is 64 units of
    /// this many lanes (see [`EngineConfig::claim_work`]).
    pub subgroup_size: u32,
    /// Whether the device offers buffer device addresses (Vulkan 1.2's
    /// bufferDeviceAddress). An engine that creates its own device then
    /// (with [`DeviceInfo::shader_int64`] and
    /// [`DeviceInfo::subgroup_ballot`]) runs each kernel's addressed
    /// variant, which reaches its buffers through addresses in the push
    /// constants instead of descriptors (faster on lavapipe; see
    /// [`EngineConfig::descriptor_bindings`]).
    pub buffer_device_address: bool,
    /// Whether it has a compute-capable queue.
    pub compute_queue: bool,
    /// maxStorageBufferRange in bytes.
    pub max_storage_buffer_range: u64,
    /// maxComputeWorkGroupCount.
    pub max_workgroup_count: [u32; 3],
    /// maxComputeWorkGroupInvocations.
    pub max_workgroup_invocations: u32,
    /// maxPushConstantsSize in bytes.
    pub max_push_constants_size: u32,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period_ns: f32,
    /// Size of each memory heap in bytes.
    pub heaps: Vec<u64>,
}

/// The kind of a Vulkan device, in the order orient prefers them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeviceKind {
    /// A discrete GPU.
    DiscreteGpu,
    /// A GPU integrated with the CPU.
    IntegratedGpu,
    /// A virtualized GPU.
    VirtualGpu,
    /// A software implementation on the CPU, such as lavapipe.
    Cpu,
    /// Anything else.
    Other,
}

impl DeviceKind {
    /// Lower is preferred.
    pub fn preference(self) -> u8 {
        self as u8
    }

    /// Lower-case name for display.
    pub fn name(self) -> &'static str {
        match self {
            DeviceKind::DiscreteGpu => "discrete-gpu",
            DeviceKind::IntegratedGpu => "integrated-gpu",
            DeviceKind::VirtualGpu => "virtual-gpu",
            DeviceKind::Cpu => "cpu",
            DeviceKind::Other => "other",
        }
    }
}

/// Lists the Vulkan devices the loader offers, in `ORIENT_DEVICE`'s order.
///
/// Errors with [`Error::NoLoader`] when there is no Vulkan loader and
/// [`Error::GpuNotBuilt`] without the `gpu` feature.
pub fn devices() -> Result<Vec<DeviceInfo>> {
    #[cfg(feature = "gpu")]
    {
        crate::vk::list_devices()
    }
    #[cfg(not(feature = "gpu"))]
    {
        Err(Error::GpuNotBuilt)
    }
}

/// What one [`Engine::run`] did besides writing its outputs.
#[derive(Debug, Clone, Default)]
pub struct RunInfo {
    /// Per-element status bits.
    pub status: Status,
    /// GPU kernel time from timestamp queries, summed over chunks (GPU only).
    pub kernel_time: Option<Duration>,
    /// Number of chunks (dispatches) the job was split into (GPU only).
    pub chunks: usize,
    /// The backend that actually ran the job.
    pub backend: Backend,
}

/// Runs orient's kernels on one backend.
///
/// `Engine` is `Send + Sync`: share it between threads by reference or
/// `Arc`. GPU jobs from several threads are serialized on the one queue
/// (each job holds the engine's command state while it runs); CPU jobs run
/// concurrently.
///
/// ```
/// use orient::{Backend, Engine};
/// // The reference backend needs no GPU; `Backend::Auto` picks the GPU when
/// // there is one.
/// let engine = Engine::new(Backend::Reference)?;
/// let half = std::f32::consts::FRAC_1_SQRT_2;
/// // 90 degrees about z, stored x, y, z, w.
/// let (out, status) = engine.rotate_vec(&[[1.0f32, 0.0, 0.0]], &[[0.0, 0.0, half, half]])?;
/// status.check()?;
/// assert!((out[0][0] - 0.0).abs() < 1e-6 && (out[0][1] - 1.0).abs() < 1e-6);
/// # Ok::<(), orient::Error>(())
/// ```
pub struct Engine {
    backend: Backend,
    #[cfg_attr(not(feature = "gpu"), allow(dead_code))]
    config: EngineConfig,
    notice: OnceLock<String>,
    /// The GPU: created at once for `Gpu`, on the first call that the
    /// calibration sends to it for `Auto`, never for the CPU backends.
    #[cfg(feature = "gpu")]
    gpu: OnceLock<Option<crate::vk::Gpu>>,
    #[cfg(feature = "gpu")]
    /// `Auto`'s cached crossovers, read from disk at its first large call.
    calibration: OnceLock<crate::calibrate::Calibration>,
    /// Held while `Auto` measures a crossover, so that the first calls of
    /// two threads on this engine do not time each other (the second finds
    /// the first's; two engines may still measure at once).
    #[cfg(feature = "gpu")]
    measuring: std::sync::Mutex<()>,
    /// Status words of dropped results, for the next call (see
    /// [`Engine::run_reusing`]).
    status_pool: std::sync::Arc<crate::status::StatusPool>,
    /// The CPU backend's threads, started at its first split call.
    workers: cpu::Workers,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("backend", &self.backend)
            .field("device", &self.device().map(|d| d.name.clone()))
            .finish()
    }
}

impl Engine {
    /// An engine on `backend` with the default [`EngineConfig`].
    pub fn new(backend: Backend) -> Result<Engine> {
        Engine::with_config(backend, EngineConfig::default())
    }

    /// An engine on `backend` with `config`.
    ///
    /// [`Backend::Gpu`] starts Vulkan now and fails with [`Error::NoLoader`]
    /// or [`Error::NoDevice`] when there is no Vulkan device.
    /// [`Backend::Auto`] starts nothing now: each call goes to the CPU or
    /// the GPU by its size and the cached calibration (see
    /// [`calibrate`](crate::calibrate)), Vulkan is started only when a call
    /// is sent to it, and if that fails the CPU runs it and
    /// [`Engine::notice`] says why.
    pub fn with_config(backend: Backend, config: EngineConfig) -> Result<Engine> {
        let threads = config.thread_count();
        let mut config = config;
        if std::env::var("ORIENT_VALIDATION").is_ok_and(|v| v == "1") {
            config.validation = true;
        }
        if std::env::var("ORIENT_DESCRIPTOR_BINDINGS").is_ok_and(|v| v == "1") {
            config.descriptor_bindings = true;
        }
        if config.claim_work.is_none() {
            match std::env::var("ORIENT_CLAIM_WORK").as_deref() {
                Ok("1") => config.claim_work = Some(true),
                Ok("0") => config.claim_work = Some(false),
                _ => {}
            }
        }
        let engine = Engine {
            backend,
            config,
            notice: OnceLock::new(),
            #[cfg(feature = "gpu")]
            gpu: OnceLock::new(),
            #[cfg(feature = "gpu")]
            calibration: OnceLock::new(),
            #[cfg(feature = "gpu")]
            measuring: Default::default(),
            status_pool: Default::default(),
            workers: cpu::Workers::new(threads),
        };
        if backend == Backend::Gpu {
            engine.attach_gpu()?;
        }
        Ok(engine)
    }

    /// An engine on an already created GPU backend (external devices).
    #[cfg(feature = "gpu")]
    pub(crate) fn with_gpu(gpu: crate::vk::Gpu, config: EngineConfig) -> Engine {
        let threads = config.thread_count();
        let engine = Engine {
            backend: Backend::Gpu,
            config,
            notice: OnceLock::new(),
            gpu: OnceLock::new(),
            calibration: OnceLock::new(),
            measuring: Default::default(),
            status_pool: Default::default(),
            workers: cpu::Workers::new(threads),
        };
        let _ = engine.gpu.set(Some(gpu));
        engine
    }

    #[cfg(feature = "gpu")]
    fn attach_gpu(&self) -> Result<()> {
        let gpu = crate::vk::Gpu::new(&self.config)?;
        let _ = self.gpu.set(Some(gpu));
        Ok(())
    }

    #[cfg(not(feature = "gpu"))]
    fn attach_gpu(&self) -> Result<()> {
        Err(Error::GpuNotBuilt)
    }

    /// The GPU, starting Vulkan now if this is an `Auto` engine that has not
    /// yet (a failure is remembered, and noted in [`Engine::notice`]).
    #[cfg(feature = "gpu")]
    pub(crate) fn gpu(&self) -> Option<&crate::vk::Gpu> {
        self.gpu
            .get_or_init(|| {
                if self.backend != Backend::Auto {
                    return None;
                }
                match crate::vk::Gpu::new(&self.config) {
                    Ok(g) => Some(g),
                    Err(e) => {
                        let _ = self
                            .notice
                            .set(format!("no GPU backend ({e}); using the CPU"));
                        None
                    }
                }
            })
            .as_ref()
    }

    /// The backend asked for. `Auto` chooses per call (see
    /// [`RunInfo::backend`] for the one that ran).
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Why `Auto` could not use the GPU, if it tried and failed (no
    /// device, or a job whose tables the GPU's bindings could not hold,
    /// which the CPU then ran), or could not cache or finish its
    /// calibration (see [`calibrate`](crate::calibrate)): the first such
    /// reason.
    pub fn notice(&self) -> Option<&str> {
        self.notice.get().map(String::as_str)
    }

    /// The Vulkan device in use, if any.
    pub fn device(&self) -> Option<&DeviceInfo> {
        #[cfg(feature = "gpu")]
        {
            self.gpu.get().and_then(|g| g.as_ref()).map(|g| g.info())
        }
        #[cfg(not(feature = "gpu"))]
        {
            None
        }
    }

    /// Takes the validation-layer messages collected so far (empty unless
    /// validation is on). Tests fail on any.
    pub fn validation_messages(&self) -> Vec<String> {
        #[cfg(feature = "gpu")]
        {
            self.gpu
                .get()
                .and_then(|g| g.as_ref())
                .map(|g| g.take_messages())
                .unwrap_or_default()
        }
        #[cfg(not(feature = "gpu"))]
        {
            Vec::new()
        }
    }

    /// Creates the GPU pipeline of `kernel` at precision `R` now instead of
    /// at its first use (no-op on the CPU backends, and on an `Auto`
    /// engine before a call has started Vulkan, which `prepare` does not
    /// do for it). On lavapipe the shader is still compiled to machine
    /// code at the first dispatch.
    pub fn prepare<R: Real>(&self, kernel: Kernel) -> Result<()> {
        #[cfg(feature = "gpu")]
        if let Some(g) = self.gpu.get().and_then(|g| g.as_ref()) {
            return g.prepare(kernel, R::IS_F64);
        }
        let _ = kernel;
        Ok(())
    }

    /// Elements per GPU dispatch for `kernel` at precision `R` (None
    /// without a GPU): what the chunking limits allow.
    pub fn chunk_elements<R: Real>(&self, kernel: Kernel) -> Option<usize> {
        #[cfg(feature = "gpu")]
        {
            self.gpu
                .get()
                .and_then(|g| g.as_ref())
                .map(|g| g.chunk_elements(kernel, R::IS_F64) as usize)
        }
        #[cfg(not(feature = "gpu"))]
        {
            let _ = kernel;
            None
        }
    }

    /// Runs any kernel on flat scalar slices: `inputs[k]` holds input k's
    /// elements back to back (`width` scalars each, see
    /// [`Kernel::spec`]), and has `n` elements or 1 (broadcast); each
    /// `outputs[k]` must hold exactly `n` elements. The typed methods
    /// ([`Engine::rotate`] and friends) are thin wrappers over the same
    /// job, which name their arguments (`rotations`, `out`) in its errors
    /// where this says `input 1` and `output 0`.
    pub fn run<R: Real>(
        &self,
        kernel: Kernel,
        inputs: &[&[R]],
        outputs: &mut [&mut [R]],
    ) -> Result<RunInfo> {
        self.run_with(kernel, 0, inputs, outputs)
    }

    /// [`Engine::run`] with the kernel-specific option word `flags` (the
    /// shader's `pc.flags`, the twin's `flags` argument), e.g. an Euler
    /// sequence or an interpolation method; each kernel documents its own.
    pub fn run_with<R: Real>(
        &self,
        kernel: Kernel,
        flags: u32,
        inputs: &[&[R]],
        outputs: &mut [&mut [R]],
    ) -> Result<RunInfo> {
        self.run_tables(kernel, flags, inputs, &[], outputs)
    }

    /// [`Engine::run_with`] for a kernel with tables
    /// ([`KernelSpec::tables`](crate::kernel::KernelSpec::tables)): each
    /// table is bound whole in every chunk, its length is the caller's
    /// business (the kernel's documentation says what it expects), and the
    /// twin sees it whole. A table must fit the device's
    /// maxStorageBufferRange and, with one chunk of elements, the memory
    /// budget ([`Error::TableTooLarge`] otherwise).
    pub fn run_tables<R: Real>(
        &self,
        kernel: Kernel,
        flags: u32,
        inputs: &[&[R]],
        tables: &[Table<'_, R>],
        outputs: &mut [&mut [R]],
    ) -> Result<RunInfo> {
        self.run_reusing(kernel, flags, inputs, tables, outputs, Status::default())
    }

    /// [`Engine::run_tables`] writing the status words into `reuse`'s
    /// memory, which comes back in [`RunInfo::status`]: pass the status of
    /// the previous call to skip allocating (and the kernel's first touch
    /// of) a fresh word per element, which for the memory-bound kernels on
    /// the CPU costs as much as the kernel itself. Without words to reuse
    /// (`Status::default()`, or device memory on a CPU call) the engine
    /// takes those of a status it made and that was dropped, when their
    /// number is near this call's (see [`Status`]), else fresh ones.
    ///
    /// ```
    /// use orient::{Backend, Engine, Kernel, Status};
    /// let engine = Engine::new(Backend::Cpu)?;
    /// let points = vec![1.0f32; 3 * 1000];
    /// let q = [0.0f32, 0.0, 0.0, 1.0];
    /// let mut out = vec![0.0f32; 3 * 1000];
    /// let mut status = Status::default();
    /// for _frame in 0..3 {
    ///     let info = engine.run_reusing(Kernel::Rotate, 0, &[&points, &q], &[], &mut [&mut out], status)?;
    ///     status = info.status;
    ///     status.check()?;
    /// }
    /// assert_eq!(out, points);
    /// # Ok::<(), orient::Error>(())
    /// ```
    pub fn run_reusing<R: Real>(
        &self,
        kernel: Kernel,
        flags: u32,
        inputs: &[&[R]],
        tables: &[Table<'_, R>],
        outputs: &mut [&mut [R]],
        reuse: Status,
    ) -> Result<RunInfo> {
        self.run_named(
            kernel,
            flags,
            inputs,
            tables,
            outputs,
            reuse,
            ArgNames::GENERIC,
        )
    }

    /// [`Engine::run_reusing`] with the arguments called `names` in its
    /// errors (the typed methods' parameter names).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run_named<R: Real>(
        &self,
        kernel: Kernel,
        flags: u32,
        inputs: &[&[R]],
        tables: &[Table<'_, R>],
        outputs: &mut [&mut [R]],
        reuse: Status,
        names: ArgNames,
    ) -> Result<RunInfo> {
        let out_lens: Vec<usize> = outputs.iter().map(|o| o.len()).collect();
        let (n, broadcast) = job_shape(kernel, inputs, tables, &out_lens, names)?;
        let backend = match self.backend {
            Backend::Auto => self.choose::<R>(kernel, flags, &broadcast, n),
            b => b,
        };
        let result = self
            .execute(
                backend, kernel, flags, n, inputs, &broadcast, tables, outputs, reuse,
            )
            .map_err(|e| names.name_table(e));
        match result {
            // `Auto` sent it to the GPU, whose bindings cannot hold its
            // tables (found before any dispatch): the CPU can. Running out
            // of memory is not retried there: on lavapipe it is the same
            // memory.
            Err(e @ Error::TableTooLarge { .. })
                if self.backend == Backend::Auto && backend == Backend::Gpu =>
            {
                let _ = self.notice.set(format!(
                    "the GPU could not take a {} job of {n} elements ({e}); the CPU ran it",
                    kernel.spec().name
                ));
                self.execute(
                    Backend::Cpu,
                    kernel,
                    flags,
                    n,
                    inputs,
                    &broadcast,
                    tables,
                    outputs,
                    Status::default(),
                )
            }
            r => r,
        }
    }

    /// Runs a checked job on `backend`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn execute<R: Real>(
        &self,
        backend: Backend,
        kernel: Kernel,
        flags: u32,
        n: usize,
        inputs: &[&[R]],
        broadcast: &[bool],
        tables: &[Table<'_, R>],
        outputs: &mut [&mut [R]],
        reuse: Status,
    ) -> Result<RunInfo> {
        let spec = kernel.spec();
        // Every backend writes every word, so reused words need no clearing.
        let mut status = reuse.into_words(n, &self.status_pool);
        match backend {
            #[cfg(feature = "gpu")]
            Backend::Gpu => {
                let gpu = self.gpu().ok_or(Error::GpuNotBuilt)?;
                let args: Vec<_> = inputs
                    .iter()
                    .zip(broadcast)
                    .map(|(d, &b)| crate::vk::GpuArg {
                        data: d,
                        broadcast: b,
                    })
                    .collect();
                let table_bytes: Vec<&[u8]> = tables.iter().map(|t| t.bytes()).collect();
                let r = gpu.run(kernel, flags, n, &args, &table_bytes, outputs, &mut status)?;
                Ok(RunInfo {
                    status: Status::pooled(status, &self.status_pool),
                    kernel_time: r.kernel_time,
                    chunks: r.chunks,
                    backend: Backend::Gpu,
                })
            }
            backend => {
                let workers = (backend == Backend::Cpu).then_some(&self.workers);
                let args: Vec<_> = inputs
                    .iter()
                    .zip(broadcast)
                    .map(|(d, &b)| Arg {
                        data: d,
                        broadcast: b,
                    })
                    .collect();
                let twin = match spec.table_twins {
                    Some(_) if backend == Backend::Cpu => match R::fast_table(kernel) {
                        Some(f) => cpu::Twin::TableBlock(f, tables),
                        None => cpu::Twin::Table(R::table_twin(kernel), tables),
                    },
                    Some(_) => cpu::Twin::Table(R::table_twin(kernel), tables),
                    None if backend == Backend::Cpu => {
                        cpu::Twin::Block(R::fast(kernel).unwrap_or(R::block(kernel)))
                    }
                    None => cpu::Twin::Block(R::block(kernel)),
                };
                cpu::run(flags, spec, twin, &args, outputs, &mut status, workers);
                Ok(RunInfo {
                    status: Status::pooled(status, &self.status_pool),
                    kernel_time: None,
                    chunks: usize::from(n > 0),
                    backend: if backend == Backend::Reference {
                        Backend::Reference
                    } else {
                        Backend::Cpu
                    },
                })
            }
        }
    }

    /// `Auto`'s choice for `n` elements of `kernel`: the CPU below
    /// [`crate::calibrate::MIN_GPU_N`] (a submit costs more than the CPU
    /// needs for the whole job), else the GPU from the calibrated crossover
    /// on (measured once per kernel, option word, set of broadcast inputs
    /// and precision, cached on disk).
    fn choose<R: Real>(&self, kernel: Kernel, flags: u32, broadcast: &[bool], n: usize) -> Backend {
        #[cfg(feature = "gpu")]
        {
            if n < crate::calibrate::MIN_GPU_N {
                return Backend::Cpu;
            }
            let calibration = self.calibration.get_or_init(|| {
                let c = &self.config;
                crate::calibrate::Calibration::load(&format!(
                    "{:?}|{}|{:?}",
                    c.device, c.descriptor_bindings, c.claim_work
                ))
            });
            let threshold = match calibration.threshold(kernel, flags, broadcast, R::IS_F64) {
                Some(t) => t,
                None => {
                    if self.gpu().is_none() {
                        return Backend::Cpu;
                    }
                    let _one = self.measuring.lock().unwrap_or_else(|e| e.into_inner());
                    match calibration.threshold(kernel, flags, broadcast, R::IS_F64) {
                        Some(t) => t,
                        None => {
                            let (t, why) =
                                calibration.measure_and_store::<R>(self, kernel, flags, broadcast);
                            if let Some(why) = why {
                                let _ = self.notice.set(why);
                            }
                            t
                        }
                    }
                }
            };
            if (n as u64) >= threshold && self.gpu().is_some() {
                return Backend::Gpu;
            }
            Backend::Cpu
        }
        #[cfg(not(feature = "gpu"))]
        {
            let _ = (kernel, flags, broadcast, n, R::IS_F64);
            Backend::Cpu
        }
    }

    /// A typed method's job, its arguments named as its parameters.
    pub(crate) fn run_typed<R: Real>(
        &self,
        kernel: Kernel,
        flags: u32,
        inputs: &[&[R]],
        outputs: &mut [&mut [R]],
        names: ArgNames,
    ) -> Result<Status> {
        self.run_named(
            kernel,
            flags,
            inputs,
            &[],
            outputs,
            Status::default(),
            names,
        )
        .map(|r| r.status)
    }
}

/// What a job's arguments are called in its errors: a typed method's
/// parameter names, or `input k` and `output k` for [`Engine::run`] and
/// the other generic calls.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ArgNames {
    pub inputs: &'static [&'static str],
    pub outputs: &'static [&'static str],
    /// What each table holds (`keys`), where the caller names them.
    pub tables: &'static [&'static str],
}

impl ArgNames {
    /// `input 0` ... and `output 0` ...
    pub(crate) const GENERIC: ArgNames = ArgNames {
        inputs: &["input 0", "input 1", "input 2", "input 3"],
        outputs: &["output 0", "output 1", "output 2", "output 3"],
        tables: &[],
    };

    /// Parameter names: inputs, then outputs.
    pub(crate) const fn new(
        inputs: &'static [&'static str],
        outputs: &'static [&'static str],
    ) -> ArgNames {
        ArgNames {
            inputs,
            outputs,
            tables: &[],
        }
    }

    /// These names, with the tables' too.
    pub(crate) const fn with_tables(self, tables: &'static [&'static str]) -> ArgNames {
        ArgNames { tables, ..self }
    }

    /// `e` with a table it names by position (`table 1 of kernel sample`)
    /// named by what it holds (`the table of keys`).
    fn name_table(&self, e: Error) -> Error {
        match e {
            Error::TableTooLarge { what, bytes, limit } => {
                let named = self
                    .tables
                    .iter()
                    .enumerate()
                    .find(|(t, _)| what.starts_with(&format!("table {t} ")));
                Error::TableTooLarge {
                    what: named.map_or(what, |(_, name)| format!("the table of {name}")),
                    bytes,
                    limit,
                }
            }
            e => e,
        }
    }
}

/// Checks a job against its kernel's table line: the number and types of
/// inputs, tables and outputs, whole elements, a common length (`n`, or 1
/// for a broadcast input) and outputs of exactly `n` elements (`out_lens`
/// in scalars). Returns `n` and which inputs broadcast.
pub(crate) fn job_shape<R: Real>(
    kernel: Kernel,
    inputs: &[&[R]],
    tables: &[Table<'_, R>],
    out_lens: &[usize],
    names: ArgNames,
) -> Result<(usize, Vec<bool>)> {
    let spec = kernel.spec();
    debug_assert!(
        spec.inputs.len() <= names.inputs.len() && spec.outputs.len() <= names.outputs.len(),
        "kernel {} has more arguments than names",
        spec.name
    );
    if inputs.len() != spec.inputs.len()
        || out_lens.len() != spec.outputs.len()
        || inputs.len() > names.inputs.len()
        || out_lens.len() > names.outputs.len()
    {
        return Err(Error::Config(format!(
            "kernel {} takes {} inputs and {} outputs, got {} and {}",
            spec.name,
            spec.inputs.len(),
            spec.outputs.len(),
            inputs.len(),
            out_lens.len()
        )));
    }
    if tables.len() != spec.tables.len()
        || tables.iter().zip(spec.tables).any(|(t, c)| {
            matches!(
                (t, c),
                (Table::Real(_), Column::Index) | (Table::Index(_), Column::Elem(_))
            )
        })
    {
        return Err(Error::Config(format!(
            "kernel {} takes tables {:?}, got {} table(s) of other types",
            spec.name,
            spec.tables,
            tables.len()
        )));
    }
    for (t, table) in tables.iter().enumerate() {
        if let Table::Index(offsets) = table {
            if let Some(i) = offsets.windows(2).position(|w| w[1] < w[0]) {
                return Err(Error::Config(format!(
                    "table {t} of kernel {} holds offsets, which must not decrease: entry {} is {}, entry {} is {}",
                    spec.name,
                    i,
                    offsets[i],
                    i + 1,
                    offsets[i + 1]
                )));
            }
        }
    }
    // `len` scalars of argument `name` as whole elements of `elem`.
    let whole = |name: &str, len: usize, elem: Elem| {
        if len % elem.width() != 0 {
            return Err(Error::Config(format!(
                "{name} of {}: {len} scalars is not a whole number of {}-scalar elements",
                spec.name,
                elem.width()
            )));
        }
        Ok(len / elem.width())
    };
    let mut lens = Vec::with_capacity(inputs.len());
    for (k, (data, &elem)) in inputs.iter().zip(spec.inputs).enumerate() {
        lens.push(whole(names.inputs[k], data.len(), elem)?);
    }
    let n = broadcast_len(&lens, names.inputs)?;
    for (k, (&out, &elem)) in out_lens.iter().zip(spec.outputs).enumerate() {
        whole(names.outputs[k], out, elem)?;
        if out != n * elem.width() {
            return Err(Error::OutputLength {
                name: names.outputs[k],
                expected: n,
                found: out / elem.width(),
            });
        }
    }
    let broadcast: Vec<bool> = lens.iter().map(|&l| l == 1 && n != 1).collect();
    Ok((n, broadcast))
}

/// The common length of arguments that are `n` long or 1 long (broadcast).
pub(crate) fn broadcast_len(lens: &[usize], names: &[&'static str]) -> Result<usize> {
    let n = lens.iter().copied().find(|&l| l != 1).unwrap_or(1);
    for (k, &l) in lens.iter().enumerate() {
        if l != n && l != 1 {
            return Err(Error::LengthMismatch {
                name: names[k],
                expected: n,
                found: l,
            });
        }
    }
    Ok(n)
}

fn flat<const W: usize, R: Real>(s: &[[R; W]]) -> &[R] {
    s.as_flattened()
}

fn flat_mut<const W: usize, R: Real>(s: &mut [[R; W]]) -> &mut [R] {
    s.as_flattened_mut()
}

fn out_len(lens: &[usize], names: &[&'static str]) -> Result<usize> {
    broadcast_len(lens, names)
}

/// Typed operations. Quaternions are `[x, y, z, w]`, matrices `[m00, m01,
/// m02, m10, ..., m22]` (row-major, acting on column vectors), points
/// `[x, y, z]`. Each argument has `n` elements or one (broadcast against
/// all). Quaternions are normalized before use (status bit
/// [`NON_UNIT`](crate::status::NON_UNIT)); invalid elements give NaN.
impl Engine {
    /// Rotates `points` by `rotations`: `out[i] = q p q*`. One rotation
    /// broadcasts over all points.
    pub fn rotate<R: Real>(
        &self,
        points: &[[R; 3]],
        rotations: &[[R; 4]],
        out: &mut [[R; 3]],
    ) -> Result<Status> {
        self.run_typed(
            Kernel::Rotate,
            0,
            &[flat(points), flat(rotations)],
            &mut [flat_mut(out)],
            ArgNames::new(&["points", "rotations"], &["out"]),
        )
    }

    /// [`Engine::rotate`] into a new `Vec`.
    pub fn rotate_vec<R: Real>(
        &self,
        points: &[[R; 3]],
        rotations: &[[R; 4]],
    ) -> Result<(Vec<[R; 3]>, Status)> {
        let n = out_len(&[points.len(), rotations.len()], &["points", "rotations"])?;
        let mut out = vec![[R::default(); 3]; n];
        let st = self.rotate(points, rotations, &mut out)?;
        Ok((out, st))
    }

    /// Rigid transform with quaternion rotations: `out[i] = R(q) p + t`.
    pub fn rigid_quat<R: Real>(
        &self,
        points: &[[R; 3]],
        rotations: &[[R; 4]],
        translations: &[[R; 3]],
        out: &mut [[R; 3]],
    ) -> Result<Status> {
        self.run_typed(
            Kernel::RigidQuat,
            0,
            &[flat(points), flat(rotations), flat(translations)],
            &mut [flat_mut(out)],
            ArgNames::new(&["points", "rotations", "translations"], &["out"]),
        )
    }

    /// Rigid transform with row-major matrices: `out[i] = M p + t`. The
    /// matrix is applied as given; status flags non-orthogonal matrices
    /// and rejects reflections and singular ones.
    pub fn rigid_matrix<R: Real>(
        &self,
        points: &[[R; 3]],
        matrices: &[[R; 9]],
        translations: &[[R; 3]],
        out: &mut [[R; 3]],
    ) -> Result<Status> {
        self.run_typed(
            Kernel::RigidMatrix,
            0,
            &[flat(points), flat(matrices), flat(translations)],
            &mut [flat_mut(out)],
            ArgNames::new(&["points", "matrices", "translations"], &["out"]),
        )
    }

    /// Composes rotations: `out[i] = a[i] * b[i]`, b applied first (as
    /// scipy's `a * b`).
    pub fn compose<R: Real>(
        &self,
        a: &[[R; 4]],
        b: &[[R; 4]],
        out: &mut [[R; 4]],
    ) -> Result<Status> {
        self.run_typed(
            Kernel::Compose,
            0,
            &[flat(a), flat(b)],
            &mut [flat_mut(out)],
            ArgNames::new(&["a", "b"], &["out"]),
        )
    }

    /// Inverts rotations: the conjugate of each normalized quaternion.
    pub fn invert<R: Real>(&self, q: &[[R; 4]], out: &mut [[R; 4]]) -> Result<Status> {
        self.run_typed(Kernel::Invert, 0, &[flat(q)], &mut [flat_mut(out)], Q_OUT)
    }

    /// Normalizes quaternions to unit length, keeping their sign.
    pub fn normalize<R: Real>(&self, q: &[[R; 4]], out: &mut [[R; 4]]) -> Result<Status> {
        self.run_typed(
            Kernel::Normalize,
            0,
            &[flat(q)],
            &mut [flat_mut(out)],
            Q_OUT,
        )
    }

    /// Quaternions to row-major rotation matrices.
    pub fn quat_to_matrix<R: Real>(&self, q: &[[R; 4]], out: &mut [[R; 9]]) -> Result<Status> {
        self.run_typed(
            Kernel::QuatToMatrix,
            0,
            &[flat(q)],
            &mut [flat_mut(out)],
            Q_OUT,
        )
    }

    /// Row-major rotation matrices to canonical quaternions (w ≥ 0; at
    /// w = 0 the first nonzero of x, y, z positive), by the largest-pivot
    /// method, stable at 180°. A non-orthogonal matrix is flagged
    /// ([`NON_ORTHOGONAL`](crate::status::NON_ORTHOGONAL)), not projected.
    pub fn matrix_to_quat<R: Real>(&self, m: &[[R; 9]], out: &mut [[R; 4]]) -> Result<Status> {
        let names = ArgNames::new(&["m"], &["out"]);
        self.run_typed(
            Kernel::MatrixToQuat,
            0,
            &[flat(m)],
            &mut [flat_mut(out)],
            names,
        )
    }

    /// Rotation angles in radians, in [0, π].
    pub fn magnitude<R: Real>(&self, q: &[[R; 4]], out: &mut [R]) -> Result<Status> {
        self.run_typed(Kernel::Magnitude, 0, &[flat(q)], &mut [out], Q_OUT)
    }

    /// Angles in radians, in [0, π], of the rotations between `a` and `b`
    /// (the magnitude of `a⁻¹ b`).
    pub fn distance<R: Real>(&self, a: &[[R; 4]], b: &[[R; 4]], out: &mut [R]) -> Result<Status> {
        let names = ArgNames::new(&["a", "b"], &["out"]);
        self.run_typed(Kernel::Distance, 0, &[flat(a), flat(b)], &mut [out], names)
    }
}

/// The names of a method's arguments `q` and `out`.
const Q_OUT: ArgNames = ArgNames::new(&["q"], &["out"]);

#[allow(dead_code)]
fn _assert_send_sync() {
    fn is<T: Send + Sync>() {}
    is::<Engine>();
    let _ = Elem::Real;
}

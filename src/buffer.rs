//! Buffers the engine allocates for its caller, so that a GPU job runs on
//! them in place ([`Engine::alloc`], [`Engine::run_buffers`]).
//!
//! On the [`Gpu`](crate::Backend::Gpu) backend a [`HostBuffer`] is mapped
//! device memory (host-visible and coherent; on lavapipe the very memory
//! the shaders read): the caller fills it through a plain `&mut [R]`, and
//! [`Engine::run_buffers`] binds ranges of it to the kernel directly, with
//! no copy in or out. Only memory the engine fully owns is bound this way:
//! never a caller's own slice, whose neighbouring pages a device mapping
//! could reach. On the other backends (and for buffers of another engine)
//! it is ordinary memory and `run_buffers` is [`Engine::run_reusing`].

use crate::kernel::Table;
use crate::status::Status;
#[cfg(feature = "gpu")]
use crate::{
    engine::{job_shape, ArgNames},
    Backend,
};
use crate::{Engine, Error, Kernel, Real, Result, RunInfo};

/// `len` scalars of `R` allocated by an [`Engine`] (see the module
/// documentation); it reads and writes as a slice (`Deref<Target = [R]>`).
/// Layouts are those of the kernel table: quaternions x, y, z, w,
/// matrices row-major, elements back to back. Starts zeroed.
pub struct HostBuffer<R: Real> {
    inner: Inner<R>,
}

enum Inner<R> {
    Heap(Vec<R>),
    #[cfg(feature = "gpu")]
    Mapped(crate::vk::MappedBuffer, usize),
}

impl<R: Real> HostBuffer<R> {
    /// Number of scalars.
    pub fn len(&self) -> usize {
        match &self.inner {
            Inner::Heap(v) => v.len(),
            #[cfg(feature = "gpu")]
            Inner::Mapped(_, len) => *len,
        }
    }

    /// Whether it holds no scalars.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether it is mapped device memory (which GPU jobs bind in place).
    pub fn is_device_memory(&self) -> bool {
        match &self.inner {
            Inner::Heap(_) => false,
            #[cfg(feature = "gpu")]
            Inner::Mapped(..) => true,
        }
    }

    /// The scalars.
    pub fn as_slice(&self) -> &[R] {
        match &self.inner {
            Inner::Heap(v) => v,
            #[cfg(feature = "gpu")]
            Inner::Mapped(m, _) => bytemuck::cast_slice(m.bytes()),
        }
    }

    /// The scalars, writable.
    pub fn as_mut_slice(&mut self) -> &mut [R] {
        match &mut self.inner {
            Inner::Heap(v) => v,
            #[cfg(feature = "gpu")]
            Inner::Mapped(m, _) => bytemuck::cast_slice_mut(m.bytes_mut()),
        }
    }

    #[cfg(feature = "gpu")]
    fn mapped(&self) -> Option<&crate::vk::MappedBuffer> {
        match &self.inner {
            Inner::Heap(_) => None,
            Inner::Mapped(m, _) => Some(m),
        }
    }
}

impl<R: Real> std::ops::Deref for HostBuffer<R> {
    type Target = [R];
    fn deref(&self) -> &[R] {
        self.as_slice()
    }
}

impl<R: Real> std::ops::DerefMut for HostBuffer<R> {
    fn deref_mut(&mut self) -> &mut [R] {
        self.as_mut_slice()
    }
}

impl<R: Real> std::fmt::Debug for HostBuffer<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HostBuffer")
            .field("len", &self.len())
            .field("device_memory", &self.is_device_memory())
            .finish()
    }
}

impl Engine {
    /// A zeroed buffer of `len` scalars for this engine's jobs: mapped
    /// device memory on the [`Gpu`](crate::Backend::Gpu) backend, ordinary memory
    /// otherwise (see [`crate::buffer`]).
    ///
    /// ```
    /// use orient::{Backend, Engine, Kernel, Status};
    /// let engine = Engine::new(Backend::Cpu)?;
    /// let mut points = engine.alloc::<f32>(3 * 4)?;
    /// points.copy_from_slice(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]);
    /// let mut q = engine.alloc::<f32>(4)?;
    /// let h = std::f32::consts::FRAC_1_SQRT_2;
    /// q.copy_from_slice(&[0.0, 0.0, h, h]); // 90 degrees about z
    /// let mut out = engine.alloc::<f32>(3 * 4)?;
    /// let info = engine.run_buffers(Kernel::Rotate, 0, &[&points, &q], &[], &mut [&mut out], Status::default())?;
    /// info.status.check()?;
    /// assert!((out[1] - 1.0).abs() < 1e-6); // x went to y
    /// # Ok::<(), orient::Error>(())
    /// ```
    pub fn alloc<R: Real>(&self, len: usize) -> Result<HostBuffer<R>> {
        let too_large = || {
            Error::OutOfMemory(format!(
                "a buffer of {len} scalars of {} bytes does not fit",
                std::mem::size_of::<R>()
            ))
        };
        #[cfg(feature = "gpu")]
        if self.backend() == Backend::Gpu {
            if let Some(gpu) = self.gpu() {
                let bytes = len
                    .checked_mul(std::mem::size_of::<R>())
                    .ok_or_else(too_large)?;
                let mut m = gpu.alloc(bytes)?;
                m.bytes_mut().fill(0);
                return Ok(HostBuffer {
                    inner: Inner::Mapped(m, len),
                });
            }
        }
        // The allocator asked once, so that a size it refuses is an error,
        // then the zeroed vector from fresh (lazily zero) pages.
        Vec::<R>::new()
            .try_reserve_exact(len)
            .map_err(|_| too_large())?;
        Ok(HostBuffer {
            inner: Inner::Heap(vec![R::default(); len]),
        })
    }

    /// [`Engine::run_reusing`] on buffers from [`Engine::alloc`]: on the
    /// GPU backend, when every buffer is this engine's device memory, each
    /// chunk binds ranges of them in place, so nothing is copied but the
    /// `tables` (once per call: they are small and bound whole). The
    /// status words are written in place too: the returned
    /// [`RunInfo::status`] is mapped device memory
    /// ([`Status::is_device_memory`]), and passed back as `reuse` it is
    /// written again when it holds `n` words (else a fresh one is
    /// allocated). Otherwise (other backends, other engines' buffers) it
    /// runs on their slices, with `reuse` as in `run_reusing`.
    pub fn run_buffers<R: Real>(
        &self,
        kernel: Kernel,
        flags: u32,
        inputs: &[&HostBuffer<R>],
        tables: &[Table<'_, R>],
        outputs: &mut [&mut HostBuffer<R>],
        reuse: Status,
    ) -> Result<RunInfo> {
        #[cfg(feature = "gpu")]
        if let Some(gpu) = self.gpu().filter(|_| self.backend() == Backend::Gpu) {
            let ours = |b: &HostBuffer<R>| b.mapped().is_some_and(|m| m.belongs_to(gpu));
            if inputs.iter().all(|b| ours(b)) && outputs.iter().all(|b| ours(b)) {
                let ins: Vec<&[R]> = inputs.iter().map(|b| b.as_slice()).collect();
                let out_lens: Vec<usize> = outputs.iter().map(|b| b.len()).collect();
                let (n, broadcast) = job_shape(kernel, &ins, tables, &out_lens, ArgNames::GENERIC)?;
                // The status words too are mapped memory the kernels write
                // in place: the caller's from the previous call when it
                // holds n words, else fresh (a typed error if that fails).
                let status = match reuse.into_mapped(gpu, n) {
                    Some(m) => m,
                    None => gpu.alloc(4 * n)?,
                };
                let args: Vec<crate::vk::MappedArg<'_>> = inputs
                    .iter()
                    .zip(&broadcast)
                    .map(|(b, &broadcast)| crate::vk::MappedArg {
                        buf: b.mapped().expect("checked above"),
                        broadcast,
                    })
                    .collect();
                let outs: Vec<&crate::vk::MappedBuffer> = outputs
                    .iter()
                    .map(|b| b.mapped().expect("checked above"))
                    .collect();
                let table_bytes: Vec<&[u8]> = tables.iter().map(|t| t.bytes()).collect();
                let r =
                    gpu.run_mapped::<R>(kernel, flags, n, &args, &table_bytes, &outs, &status)?;
                return Ok(RunInfo {
                    status: Status::mapped(status, n),
                    kernel_time: r.kernel_time,
                    chunks: r.chunks,
                    backend: Backend::Gpu,
                });
            }
        }
        let ins: Vec<&[R]> = inputs.iter().map(|b| b.as_slice()).collect();
        let mut outs: Vec<&mut [R]> = outputs.iter_mut().map(|b| b.as_mut_slice()).collect();
        self.run_reusing(kernel, flags, &ins, tables, &mut outs, reuse)
    }
}

//! Embedding orient in a renderer: an [`Engine`] on the caller's Vulkan
//! device, and kernels recorded into the caller's command buffers, reading
//! and writing the caller's buffers.
//!
//! # The contract
//! [`Engine::from_external`] borrows the caller's `ash::Instance`,
//! `ash::Device`, physical device and one compute-capable queue. orient
//! never destroys any of them; it creates its own pipelines, descriptor
//! pools, a command pool, a fence, a query pool and (for
//! [`Engine::run`]-style jobs) host-visible buffers, and destroys them when
//! the engine is dropped, after `vkDeviceWaitIdle`. The caller must:
//! - keep the instance and device alive until the engine is dropped;
//! - have created the device with Vulkan 1.1 or later, the queue family
//!   given supporting compute, and `shaderFloat64` enabled if it asks for
//!   f64 kernels (say so in [`ExternalDevice::shader_f64`]); the
//!   keyframe-sampling kernels also need the device to support subgroup
//!   ballot in compute shaders, which orient reads from the physical device
//!   ([`DeviceInfo::subgroup_ballot`](crate::DeviceInfo::subgroup_ballot))
//!   and checks before it makes their pipelines;
//! - not use the queue from another thread while an orient job submits to
//!   it (queue submission needs external synchronization in Vulkan).
//!   Recording ([`Engine::record`]) never touches the queue.
//!
//! # Recording
//! [`Engine::record`] records one dispatch of a kernel into a command
//! buffer in the recording state: it binds orient's pipeline and a
//! descriptor set for the given buffers, pushes the constants and
//! dispatches. It records no barriers. Around it the caller places:
//! - **before**: a barrier making the writes to every input and table
//!   buffer visible to `COMPUTE_SHADER` / `SHADER_STORAGE_READ`, and one
//!   ordering earlier reads of the output and status buffers before
//!   `COMPUTE_SHADER` / `SHADER_STORAGE_WRITE` (a write-after-read hazard
//!   when the same buffers are reused frame after frame);
//! - **after**: a barrier from `COMPUTE_SHADER` / `SHADER_STORAGE_WRITE` to
//!   the stage and access that consume the outputs (e.g. `VERTEX_SHADER` /
//!   `SHADER_STORAGE_READ`, or `COPY` / `TRANSFER_READ`).
//!
//! Descriptor sets are cached per distinct set of buffers, offsets and
//! lengths and never updated after creation, so re-recording the same
//! bindings every frame allocates nothing. [`Engine::clear_recordings`]
//! frees them (only when no command buffer using them is pending).
//!
//! Buffers need `STORAGE_BUFFER` usage; offsets must be multiples of
//! `minStorageBufferOffsetAlignment`; each binding's byte range must fit
//! `maxStorageBufferRange`, and `n` must fit one dispatch
//! (`maxComputeWorkGroupCount[0]` workgroups of the kernel's size). Layouts
//! are those of the kernel table: elements packed, quaternions x,y,z,w,
//! matrices row-major; the status buffer holds one `u32` per element.
//! The packed kernels ([`Kernel::packed`]: `rotate`, `rigid_quat`,
//! `rigid_matrix`, `compose`, `quat_to_matrix`, `matrix_to_quat`) bind
//! each region rounded up to a whole 4-scalar word
//! ([`Kernel::binding_bytes`]; e.g. 3 f32 points bind 48 bytes, 3 status
//! words 16): the buffer must extend that far past the region's start.
//! Sizing every buffer by `binding_bytes` holds for all kernels.
//! Recorded dispatches run the bound variant of each kernel (descriptor
//! sets), whatever the device offers.

use ash::vk;

use super::{Device, Gpu, Instance, State};
use crate::kernel::{Column, Kernel};
use crate::{Engine, EngineConfig, Error, Real, Result};

/// The caller's Vulkan objects an external [`Engine`] runs on.
#[derive(Clone)]
pub struct ExternalDevice {
    /// The caller's instance (orient keeps a clone of the function table).
    pub instance: ash::Instance,
    /// The physical device `device` was created from.
    pub physical_device: vk::PhysicalDevice,
    /// The caller's logical device.
    pub device: ash::Device,
    /// A queue family with compute capability.
    pub queue_family: u32,
    /// The index of the queue orient may submit to (for its own jobs).
    pub queue_index: u32,
    /// Whether `shaderFloat64` was enabled on `device` (f64 kernels need it).
    pub shader_f64: bool,
}

/// A region of one of the caller's storage buffers bound to a recorded
/// kernel: `len` elements from byte `offset` on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DeviceSlice {
    /// The buffer (created with `STORAGE_BUFFER` usage).
    pub buffer: vk::Buffer,
    /// Byte offset (a multiple of `minStorageBufferOffsetAlignment`).
    pub offset: u64,
    /// Number of elements (of the binding's layout) in the region.
    pub len: u64,
}

/// The buffers of one recorded dispatch, in the kernel table's order.
#[derive(Debug, Clone, Copy)]
pub struct Recording<'a> {
    /// One slice per input, each `n` elements long or 1 (broadcast).
    pub inputs: &'a [DeviceSlice],
    /// One slice per output, `n` elements each.
    pub outputs: &'a [DeviceSlice],
    /// `n` `u32` status words.
    pub status: DeviceSlice,
    /// One slice per table, for kernels with tables (bound whole).
    pub tables: &'a [DeviceSlice],
}

/// Identifies a cached descriptor set.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) struct RecordKey {
    kernel: Kernel,
    f64: bool,
    bindings: Vec<(vk::Buffer, u64, u64)>,
}

impl Engine {
    /// An engine on the caller's device (see the module documentation
    /// for the contract). It behaves as [`Backend::Gpu`](crate::Backend::Gpu)
    /// for [`Engine::run`] and friends, and can also [`Engine::record`].
    ///
    /// # Safety
    /// `ext` must hold a live instance, a physical device of it, a live
    /// device created from that physical device, and a queue family and
    /// index that exist on the device; all must outlive the engine and
    /// everything it made on the device (the [`HostBuffer`](crate::HostBuffer)s
    /// from [`Engine::alloc`] and the [`Status`](crate::Status) words of
    /// its jobs, which free their device memory when dropped), and the
    /// queue must not be used concurrently while an orient job runs.
    pub unsafe fn from_external(ext: &ExternalDevice, config: EngineConfig) -> Result<Engine> {
        let instance = Instance::external(ext.instance.clone());
        // SAFETY: forwarded from this function's contract.
        let device = unsafe {
            Device::external(
                instance,
                ext.physical_device,
                ext.device.clone(),
                ext.queue_family,
                ext.queue_index,
                ext.shader_f64,
            )?
        };
        let gpu = Gpu::on_device(device, &config)?;
        Ok(Engine::with_gpu(gpu, config))
    }

    /// Records one dispatch of `kernel` over `n` elements into `cmd`, on the
    /// caller's buffers (see the module documentation for the barriers the
    /// caller places around it). `flags` is the kernel's option word, as
    /// for [`Engine::run_with`]; `R` picks the f32 or f64 variant.
    ///
    /// # Safety
    /// The engine must have been made by [`Engine::from_external`] on the
    /// device that owns `cmd` and the buffers. `cmd` must be in the
    /// recording state and outside a render pass; the buffers must be
    /// valid, have `STORAGE_BUFFER` usage and hold the given regions, and
    /// stay alive until the command buffer has finished executing.
    pub unsafe fn record<R: Real>(
        &self,
        cmd: vk::CommandBuffer,
        kernel: Kernel,
        flags: u32,
        n: u32,
        rec: &Recording<'_>,
    ) -> Result<()> {
        let gpu = self.gpu().ok_or(Error::GpuNotBuilt)?;
        // SAFETY: forwarded from this function's contract.
        unsafe { gpu.record::<R>(cmd, kernel, flags, n, rec) }
    }

    /// Frees the cached descriptor sets of recorded dispatches.
    ///
    /// # Safety
    /// No command buffer recorded with this engine may be pending.
    pub unsafe fn clear_recordings(&self) -> Result<()> {
        let gpu = self.gpu().ok_or(Error::GpuNotBuilt)?;
        let mut state = gpu.lock()?;
        let d = &gpu.device.raw;
        state.record_sets.clear();
        for p in state.record_pools.drain(..) {
            // SAFETY: the caller guarantees no pending command buffer uses them.
            unsafe { d.destroy_descriptor_pool(p, None) };
        }
        Ok(())
    }
}

impl Gpu {
    pub(super) fn lock(&self) -> Result<std::sync::MutexGuard<'_, State>> {
        self.state
            .lock()
            .map_err(|_| Error::DeviceLost("engine poisoned".into()))
    }

    /// See [`Engine::record`].
    unsafe fn record<R: Real>(
        &self,
        cmd: vk::CommandBuffer,
        kernel: Kernel,
        flags: u32,
        n: u32,
        rec: &Recording<'_>,
    ) -> Result<()> {
        let spec = kernel.spec();
        let name = spec.name;
        if rec.inputs.len() != spec.inputs.len()
            || rec.outputs.len() != spec.outputs.len()
            || rec.tables.len() != spec.tables.len()
        {
            return Err(Error::Config(format!(
                "kernel {name} takes {} inputs, {} outputs and {} tables; got {}, {} and {}",
                spec.inputs.len(),
                spec.outputs.len(),
                spec.tables.len(),
                rec.inputs.len(),
                rec.outputs.len(),
                rec.tables.len()
            )));
        }
        if R::IS_F64 && !self.device.info.shader_f64 {
            return Err(Error::Unsupported(format!(
                "shaderFloat64 on {}",
                self.device.info.name
            )));
        }
        let size = std::mem::size_of::<R>() as u64;
        // (slice, (scalars per element, bytes per scalar), what) for every
        // binding in order.
        let mut all: Vec<(DeviceSlice, (u64, u64), String)> = Vec::new();
        let mut bcast = 0u32;
        for (k, (s, e)) in rec.inputs.iter().zip(spec.inputs).enumerate() {
            if s.len == 1 && n != 1 {
                bcast |= 1 << k;
            } else if s.len != u64::from(n) {
                return Err(Error::LengthMismatch {
                    name: "recorded input",
                    expected: n as usize,
                    found: s.len as usize,
                });
            }
            all.push((*s, (e.width() as u64, size), format!("input {k}")));
        }
        for (k, (s, e)) in rec.outputs.iter().zip(spec.outputs).enumerate() {
            if s.len != u64::from(n) {
                return Err(Error::OutputLength {
                    name: "recorded output",
                    expected: n as usize,
                    found: s.len as usize,
                });
            }
            all.push((*s, (e.width() as u64, size), format!("output {k}")));
        }
        if rec.status.len != u64::from(n) {
            return Err(Error::OutputLength {
                name: "recorded status",
                expected: n as usize,
                found: rec.status.len as usize,
            });
        }
        all.push((rec.status, (1, 4), "status".into()));
        for (k, (s, c)) in rec.tables.iter().zip(spec.tables).enumerate() {
            let bytes = match c {
                Column::Elem(e) => (e.width() as u64, size),
                Column::Index => (1, 4),
            };
            all.push((*s, bytes, format!("table {k}")));
        }
        let align = self.device.min_offset_alignment.max(1);
        let max_range = self.device.info.max_storage_buffer_range;
        let mut bindings = Vec::with_capacity(all.len());
        for (s, bytes, what) in &all {
            if s.offset % align != 0 {
                return Err(Error::Config(format!(
                    "{name} {what}: offset {} is not a multiple of minStorageBufferOffsetAlignment ({align})",
                    s.offset
                )));
            }
            let range = kernel.binding_bytes(s.len, bytes.0, bytes.1);
            if range > max_range {
                return Err(Error::Config(format!(
                    "{name} {what}: {range} bytes exceed maxStorageBufferRange ({max_range}); record several dispatches"
                )));
            }
            bindings.push((s.buffer, s.offset, range));
        }
        let mut state = self.lock()?;
        let (raw, layout, set_layout, workgroup) = {
            // Recorded dispatches bind the caller's buffers: the bound variant.
            let p = self.pipeline(&mut state, kernel, R::IS_F64, false)?;
            (p.raw, p.layout, p.set_layout, p.workgroup)
        };
        let groups = super::workgroups(kernel, workgroup, n);
        if groups > self.device.info.max_workgroup_count[0] {
            return Err(Error::Config(format!(
                "{name}: {n} elements need {groups} workgroups, more than maxComputeWorkGroupCount[0] ({}); record several dispatches",
                self.device.info.max_workgroup_count[0]
            )));
        }
        let key = RecordKey {
            kernel,
            f64: R::IS_F64,
            bindings,
        };
        let set = match state.record_sets.get(&key) {
            Some(&set) => set,
            None => {
                let set =
                    self.allocate_record_set(&mut state, set_layout, key.bindings.len() as u32)?;
                // SAFETY: the set is new (no command buffer uses it yet) and
                // the buffers are valid per the caller's contract.
                unsafe { super::write_storage_set(&self.device.raw, set, &key.bindings) };
                state.record_sets.insert(key, set);
                set
            }
        };
        let push: [u32; 4] = [n, bcast, flags, 0];
        let d = &self.device.raw;
        // SAFETY: `cmd` is recording on this device (caller's contract); the
        // pipeline, layout and set are orient's and live until the engine
        // is dropped, which waits for the device to be idle.
        unsafe { super::cmd_kernel(d, cmd, (raw, layout, set), &push, groups) };
        Ok(())
    }

    /// A descriptor set for `bindings` storage buffers from the record
    /// pools, adding a pool when the last one is full.
    fn allocate_record_set(
        &self,
        state: &mut State,
        layout: vk::DescriptorSetLayout,
        bindings: u32,
    ) -> Result<vk::DescriptorSet> {
        const SETS: u32 = 64;
        let d = &self.device.raw;
        let layouts = [layout];
        if let Some(&pool) = state.record_pools.last() {
            let info = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(pool)
                .set_layouts(&layouts);
            // SAFETY: the pool and layout are this device's.
            match unsafe { d.allocate_descriptor_sets(&info) } {
                Ok(s) => return Ok(s[0]),
                Err(vk::Result::ERROR_OUT_OF_POOL_MEMORY | vk::Result::ERROR_FRAGMENTED_POOL) => {}
                Err(e) => return Err(self.device.check("vkAllocateDescriptorSets", e)),
            }
        }
        let sizes = [vk::DescriptorPoolSize::default()
            .ty(vk::DescriptorType::STORAGE_BUFFER)
            .descriptor_count(SETS * bindings.max(8))];
        // SAFETY: a plain create on this device; the pool is stored in the
        // state and destroyed with it.
        let pool = unsafe {
            d.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default()
                    .max_sets(SETS)
                    .pool_sizes(&sizes),
                None,
            )
        }
        .map_err(|e| self.device.check("vkCreateDescriptorPool", e))?;
        state.record_pools.push(pool);
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        // SAFETY: as above, from the fresh pool.
        let sets = unsafe { d.allocate_descriptor_sets(&info) }
            .map_err(|e| self.device.check("vkAllocateDescriptorSets", e))?;
        Ok(sets[0])
    }
}

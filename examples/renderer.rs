//! A renderer embedding orient, written as a renderer would: its own
//! Vulkan instance (with the validation layer and synchronization
//! validation) and device, a per-frame loop that uploads new keyframes on
//! the device, records orient's keyframe sampling (100,000 tracks into
//! rotation matrices) into its own command buffer with the barriers orient
//! documents, and consumes the matrices on the device (a copy into the
//! buffer it would draw from). `tests/embed.rs` runs this same code and
//! requires zero validation messages.
//!
//! ```text
//! cargo run --release --example renderer
//! ```
//!
//! The renderer uses `ash` directly (`unsafe`, as any renderer does);
//! orient's own code keeps its `unsafe` in `src/vk`.

use std::ffi::c_void;
use std::sync::Mutex;

use orient::ash::{self, vk};
use orient::embed::{DeviceSlice, ExternalDevice, Recording};
use orient::interp::{SampleMethod, Tracks};
use orient::{Backend, Engine, EngineConfig, Kernel};

static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "system" fn on_message(
    _severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid data for the duration of the call.
    let text = unsafe { data.as_ref().and_then(|d| d.message_as_c_str()) }
        .map(|m| m.to_string_lossy().into_owned())
        .unwrap_or_default();
    MESSAGES.lock().unwrap().push(text);
    vk::FALSE
}

/// A host-visible storage buffer of the renderer.
struct Buf {
    raw: vk::Buffer,
    mem: vk::DeviceMemory,
    ptr: *mut u8,
    size: u64,
}

struct Renderer {
    _entry: ash::Entry,
    instance: ash::Instance,
    debug: (ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT),
    phys: vk::PhysicalDevice,
    device: ash::Device,
    family: u32,
    queue: vk::Queue,
    memory_type: u32,
}

impl Renderer {
    fn new() -> Renderer {
        // SAFETY (whole function): standard instance and device creation;
        // every create-info outlives its call.
        unsafe {
            let entry = ash::Entry::load().expect("Vulkan loader");
            let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_3);
            let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
            let exts = [ash::ext::debug_utils::NAME.as_ptr()];
            let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
            let mut features =
                vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
            // One create info for the instance's chain (messages during
            // instance creation) and a fresh one, with no pNext, for the
            // messenger itself.
            let messenger_info = || {
                vk::DebugUtilsMessengerCreateInfoEXT::default()
                    .message_severity(
                        vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                            | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
                    )
                    .message_type(
                        vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                            | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                            | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                    )
                    .pfn_user_callback(Some(on_message))
            };
            let mut messenger = messenger_info();
            let info = vk::InstanceCreateInfo::default()
                .application_info(&app)
                .enabled_layer_names(&layers)
                .enabled_extension_names(&exts)
                .push_next(&mut features)
                .push_next(&mut messenger);
            let instance = entry
                .create_instance(&info, None)
                .expect("instance with validation");
            let du = ash::ext::debug_utils::Instance::new(&entry, &instance);
            let m = du
                .create_debug_utils_messenger(&messenger_info(), None)
                .unwrap();
            let phys = instance.enumerate_physical_devices().unwrap()[0];
            let family = instance
                .get_physical_device_queue_family_properties(phys)
                .iter()
                .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE))
                .unwrap() as u32;
            let prio = [1.0];
            let qinfo = [vk::DeviceQueueCreateInfo::default()
                .queue_family_index(family)
                .queue_priorities(&prio)];
            let mut v13 = vk::PhysicalDeviceVulkan13Features::default().synchronization2(true);
            let device = instance
                .create_device(
                    phys,
                    &vk::DeviceCreateInfo::default()
                        .queue_create_infos(&qinfo)
                        .push_next(&mut v13),
                    None,
                )
                .unwrap();
            let queue = device.get_device_queue(family, 0);
            let mem = instance.get_physical_device_memory_properties(phys);
            let want =
                vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT;
            let memory_type = (0..mem.memory_type_count)
                .find(|&i| mem.memory_types[i as usize].property_flags.contains(want))
                .unwrap();
            Renderer {
                _entry: entry,
                instance,
                debug: (du, m),
                phys,
                device,
                family,
                queue,
                memory_type,
            }
        }
    }

    fn buffer(&self, size: u64) -> Buf {
        // SAFETY: a host-visible buffer bound to fresh memory and mapped.
        unsafe {
            let usage = vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::TRANSFER_SRC
                | vk::BufferUsageFlags::TRANSFER_DST;
            let raw = self
                .device
                .create_buffer(
                    &vk::BufferCreateInfo::default().size(size).usage(usage),
                    None,
                )
                .unwrap();
            let req = self.device.get_buffer_memory_requirements(raw);
            let mem = self
                .device
                .allocate_memory(
                    &vk::MemoryAllocateInfo::default()
                        .allocation_size(req.size)
                        .memory_type_index(self.memory_type),
                    None,
                )
                .unwrap();
            self.device.bind_buffer_memory(raw, mem, 0).unwrap();
            let ptr = self
                .device
                .map_memory(mem, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty())
                .unwrap();
            Buf {
                raw,
                mem,
                ptr: ptr.cast(),
                size,
            }
        }
    }

    fn write<T: bytemuck::Pod>(&self, b: &Buf, data: &[T]) {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        assert!(bytes.len() as u64 <= b.size);
        // SAFETY: the mapping covers `size` bytes; no GPU work uses it now.
        unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), b.ptr, bytes.len()) };
    }

    fn read<T: bytemuck::Pod + Default + Clone>(&self, b: &Buf, n: usize) -> Vec<T> {
        let mut out = vec![T::default(); n];
        let bytes: &mut [u8] = bytemuck::cast_slice_mut(&mut out);
        // SAFETY: as in `write`; the frame's fence was waited for.
        unsafe { std::ptr::copy_nonoverlapping(b.ptr, bytes.as_mut_ptr(), bytes.len()) };
        out
    }

    /// Ends `cmd`, submits it and waits for `fence` (then resets it).
    ///
    /// # Safety
    /// `cmd` must be recording on this device and `fence` unsignaled.
    unsafe fn submit_and_wait(&self, cmd: vk::CommandBuffer, fence: vk::Fence) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            self.device.end_command_buffer(cmd).unwrap();
            let cmds = [cmd];
            self.device
                .queue_submit(
                    self.queue,
                    &[vk::SubmitInfo::default().command_buffers(&cmds)],
                    fence,
                )
                .unwrap();
            self.device
                .wait_for_fences(&[fence], true, u64::MAX)
                .unwrap();
            self.device.reset_fences(&[fence]).unwrap();
        }
    }

    fn free(&self, b: Buf) {
        // SAFETY: the device is idle when buffers are freed.
        unsafe {
            self.device.destroy_buffer(b.raw, None);
            self.device.free_memory(b.mem, None);
        }
    }
}

fn barrier(
    r: &Renderer,
    cmd: vk::CommandBuffer,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
) {
    let b = [vk::MemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)];
    // SAFETY: `cmd` is recording.
    unsafe {
        r.device
            .cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&b))
    };
}

/// What the frames did: validation messages, the largest difference from
/// orient's reference backend, and the time of each frame.
pub struct Report {
    /// Every validation-layer message (none expected).
    pub messages: Vec<String>,
    /// Largest |GPU - reference| over checked matrix entries (and, relative
    /// to max(1, |reference|), over the rotated particles).
    pub max_diff: f32,
    /// Wall time of each frame (record, submit, wait).
    pub frame_times: Vec<std::time::Duration>,
}

/// Runs `frames` frames sampling `tracks` two-key tracks each.
pub fn run(frames: usize, tracks: usize) -> Report {
    let r = Renderer::new();
    let ext = ExternalDevice {
        instance: r.instance.clone(),
        physical_device: r.phys,
        device: r.device.clone(),
        queue_family: r.family,
        queue_index: 0,
        shader_f64: false,
    };
    // SAFETY: the renderer's objects outlive the engine (dropped first
    // below) and this test does not use the queue while orient submits.
    let engine = unsafe { Engine::from_external(&ext, EngineConfig::default()) }.unwrap();
    assert!(engine.device().is_some());

    let n = tracks; // one sample per track, at t = 0.5
    let times: Vec<f32> = [0.0f32, 1.0].repeat(tracks);
    let key_offsets: Vec<u32> = (0..=tracks as u32).map(|t| 2 * t).collect();
    let sample_offsets: Vec<u32> = (0..=tracks as u32).collect();
    let at = vec![0.5f32; n];
    let (times_b, keys_b, staging_b) = (
        r.buffer(8 * tracks as u64),
        r.buffer(32 * tracks as u64),
        r.buffer(32 * tracks as u64),
    );
    let (koff_b, soff_b, at_b) = (
        r.buffer(4 * (tracks as u64 + 1)),
        r.buffer(4 * (tracks as u64 + 1)),
        r.buffer(4 * n as u64),
    );
    let (out_b, status_b, readback_b) = (
        r.buffer(36 * n as u64),
        r.buffer(4 * n as u64),
        r.buffer(36 * n as u64),
    );
    r.write(&times_b, &times);
    r.write(&koff_b, &key_offsets);
    r.write(&soff_b, &sample_offsets);
    r.write(&at_b, &at);

    // SAFETY (setup): command pool, buffer and fence of the renderer.
    let (pool, cmd, fence) = unsafe {
        let pool = r
            .device
            .create_command_pool(
                &vk::CommandPoolCreateInfo::default()
                    .queue_family_index(r.family)
                    .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                None,
            )
            .unwrap();
        let cmd = r
            .device
            .allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(pool)
                    .command_buffer_count(1),
            )
            .unwrap()[0];
        let fence = r
            .device
            .create_fence(&vk::FenceCreateInfo::default(), None)
            .unwrap();
        (pool, cmd, fence)
    };
    let reference = Engine::new(Backend::Reference).unwrap();
    let slice = |b: &Buf, len: usize| DeviceSlice {
        buffer: b.raw,
        offset: 0,
        len: len as u64,
    };
    let mut max_diff = 0.0f32;
    let mut frame_times = Vec::new();
    for frame in 0..frames {
        let started = std::time::Instant::now();
        // The renderer's new keyframes: identity, then a turn about z.
        let keys: Vec<[f32; 4]> = (0..tracks)
            .flat_map(|t| {
                let a = 0.5 * ((t % 360) as f32 * 0.01 + frame as f32 * 0.1);
                [[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, a.sin(), a.cos()]]
            })
            .collect();
        r.write(&staging_b, &keys);
        // SAFETY (frame): recording and submitting the renderer's frame.
        unsafe {
            r.device
                .begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
                .unwrap();
            // The renderer writes the keyframes on the device (a copy) ...
            let region = [vk::BufferCopy::default().size(staging_b.size)];
            r.device
                .cmd_copy_buffer(cmd, staging_b.raw, keys_b.raw, &region);
            // ... orient's "before" barrier: writes visible to the compute
            // shader, earlier reads of the outputs done before it writes.
            barrier(
                &r,
                cmd,
                (
                    vk::PipelineStageFlags2::COPY | vk::PipelineStageFlags2::HOST,
                    vk::AccessFlags2::TRANSFER_WRITE
                        | vk::AccessFlags2::TRANSFER_READ
                        | vk::AccessFlags2::HOST_WRITE,
                ),
                (
                    vk::PipelineStageFlags2::COMPUTE_SHADER,
                    vk::AccessFlags2::SHADER_STORAGE_READ | vk::AccessFlags2::SHADER_STORAGE_WRITE,
                ),
            );
            let inputs = [slice(&at_b, n)];
            let outputs = [slice(&out_b, n)];
            let tables = [
                slice(&times_b, 2 * tracks),
                slice(&keys_b, 2 * tracks),
                slice(&koff_b, tracks + 1),
                slice(&soff_b, tracks + 1),
            ];
            engine
                .record::<f32>(
                    cmd,
                    Kernel::SampleMatrix,
                    SampleMethod::Slerp.flags(),
                    n as u32,
                    &Recording {
                        inputs: &inputs,
                        outputs: &outputs,
                        status: slice(&status_b, n),
                        tables: &tables,
                    },
                )
                .unwrap();
            // ... orient's "after" barrier, then the renderer reads the matrices.
            barrier(
                &r,
                cmd,
                (
                    vk::PipelineStageFlags2::COMPUTE_SHADER,
                    vk::AccessFlags2::SHADER_STORAGE_WRITE,
                ),
                (
                    vk::PipelineStageFlags2::COPY,
                    vk::AccessFlags2::TRANSFER_READ,
                ),
            );
            let region = [vk::BufferCopy::default().size(out_b.size)];
            r.device
                .cmd_copy_buffer(cmd, out_b.raw, readback_b.raw, &region);
            barrier(
                &r,
                cmd,
                (
                    vk::PipelineStageFlags2::COPY,
                    vk::AccessFlags2::TRANSFER_WRITE,
                ),
                (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
            );
            r.submit_and_wait(cmd, fence);
        }
        frame_times.push(started.elapsed());
        let got: Vec<[f32; 9]> = r.read(&readback_b, n);
        let status: Vec<u32> = r.read(&status_b, n);
        if let Some(bad) = status.iter().position(|&s| s != 0) {
            MESSAGES.lock().unwrap().push(format!(
                "frame {frame}: status {:#x} at sample {bad}",
                status[bad]
            ));
        }
        let t = Tracks::new(
            &times,
            &keys,
            &key_offsets.iter().map(|&o| o as usize).collect::<Vec<_>>(),
        )
        .unwrap();
        let mut want = vec![[0.0f32; 9]; n];
        reference
            .sample_matrix(
                &t,
                SampleMethod::Slerp,
                &at,
                &sample_offsets
                    .iter()
                    .map(|&o| o as usize)
                    .collect::<Vec<_>>(),
                &mut want,
            )
            .unwrap();
        for i in (0..n).step_by(997).chain([n - 1]) {
            for k in 0..9 {
                max_diff = max_diff.max((got[i][k] - want[i][k]).abs());
            }
        }
    }
    // The renderer also turns its m particles by one rotation: `rotate`, a
    // packed kernel, whose bindings are rounded up to a whole 4-scalar
    // word (`Kernel::binding_bytes`), so the buffers are sized by it; m is
    // not a multiple of 4, so the tail group is partial.
    let m = 1001usize;
    let pts: Vec<f32> = (0..3 * m).map(|i| (i % 17) as f32 - 8.0).collect();
    let q = [0.0f32, 0.0, 0.6, 0.8];
    let rot = Kernel::Rotate;
    let (p_b, q_b) = (
        r.buffer(rot.binding_bytes(m as u64, 3, 4)),
        r.buffer(rot.binding_bytes(1, 4, 4)),
    );
    let (o_b, s_b) = (
        r.buffer(rot.binding_bytes(m as u64, 3, 4)),
        r.buffer(rot.binding_bytes(m as u64, 1, 4)),
    );
    r.write(&p_b, &pts);
    r.write(&q_b, &q);
    // SAFETY (particles): recording and submitting one more command buffer;
    // the previous frame's fence was waited for.
    unsafe {
        r.device
            .begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
            .unwrap();
        barrier(
            &r,
            cmd,
            (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_WRITE),
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_READ | vk::AccessFlags2::SHADER_STORAGE_WRITE,
            ),
        );
        engine
            .record::<f32>(
                cmd,
                rot,
                0,
                m as u32,
                &Recording {
                    inputs: &[slice(&p_b, m), slice(&q_b, 1)],
                    outputs: &[slice(&o_b, m)],
                    status: slice(&s_b, m),
                    tables: &[],
                },
            )
            .unwrap();
        barrier(
            &r,
            cmd,
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_WRITE,
            ),
            (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
        );
        r.submit_and_wait(cmd, fence);
    }
    let got: Vec<f32> = r.read(&o_b, 3 * m);
    let status: Vec<u32> = r.read(&s_b, m);
    if let Some(bad) = status.iter().position(|&s| s != 0) {
        MESSAGES.lock().unwrap().push(format!(
            "particles: status {:#x} at point {bad}",
            status[bad]
        ));
    }
    let mut want = vec![0.0f32; 3 * m];
    reference.run(rot, &[&pts, &q], &mut [&mut want]).unwrap();
    for (a, b) in got.iter().zip(&want) {
        max_diff = max_diff.max((a - b).abs() / b.abs().max(1.0));
    }
    drop(engine);
    // SAFETY: the engine is gone and waited for the device; tear down.
    unsafe {
        r.device.device_wait_idle().unwrap();
        r.device.destroy_fence(fence, None);
        r.device.destroy_command_pool(pool, None);
    }
    for b in [
        times_b, keys_b, staging_b, koff_b, soff_b, at_b, out_b, status_b, readback_b, p_b, q_b,
        o_b, s_b,
    ] {
        r.free(b);
    }
    // SAFETY: everything created from the device and instance is destroyed.
    unsafe {
        r.device.destroy_device(None);
        r.debug.0.destroy_debug_utils_messenger(r.debug.1, None);
        r.instance.destroy_instance(None);
    }
    Report {
        messages: MESSAGES.lock().unwrap().clone(),
        max_diff,
        frame_times,
    }
}

#[allow(dead_code)] // tests/embed.rs includes this file and calls `run`
fn main() {
    let report = run(5, 100_000);
    for (i, t) in report.frame_times.iter().enumerate() {
        println!(
            "frame {i}: 100000 tracks sampled into matrices in {:.2} ms",
            t.as_secs_f64() * 1e3
        );
    }
    println!("max |gpu - reference| = {:.2e}", report.max_diff);
    println!("validation messages: {}", report.messages.len());
    for m in &report.messages {
        println!("  {m}");
    }
}

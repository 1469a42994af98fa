//! The Vulkan backend: the only module of orient with `unsafe` code.
//!
//! Ownership follows wgpu-hal: [`Device`] holds an `Arc<Instance>`, and
//! [`Gpu`] (pipelines, buffers, command state) holds an `Arc<Device>`, so
//! Rust's drop order destroys the per-job objects, then the device, then the
//! instance. Every `vk::Result` becomes an [`Error`] in [`map_err`] alone.
//!
//! Memory: each binding slot has one persistently mapped buffer in a
//! HOST_VISIBLE | HOST_COHERENT memory type (DEVICE_LOCAL too where one
//! exists: on lavapipe the single memory type is all of these, so the shader
//! reads the very pages the host wrote). On a discrete GPU without such a
//! type the shader reads host memory over the bus: correct, not fast; staging
//! through device-local buffers is planned with the performance work.
//!
//! Jobs are split into chunks that respect maxStorageBufferRange,
//! `maxComputeWorkGroupCount[0]` and a memory budget derived from the heap
//! (each lowerable through [`crate::EngineConfig`]).

use std::collections::HashMap;
use std::ffi::{c_void, CStr, CString};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ash::vk;

use crate::kernel::{address_push_words, Kernel, KernelSpec};

pub mod embed;
use crate::{EngineConfig, Error, Real, Result};

/// Maps a failed Vulkan call to orient's error, in one place.
fn map_err(call: &'static str, r: vk::Result) -> Error {
    match r {
        vk::Result::ERROR_OUT_OF_HOST_MEMORY | vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => {
            Error::OutOfMemory(format!("{call} returned {r}"))
        }
        vk::Result::ERROR_DEVICE_LOST => Error::DeviceLost(format!("{call} returned {r}")),
        _ => Error::Vulkan {
            call,
            result: format!("{r}"),
        },
    }
}

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Messages from the validation layer, collected for tests to assert on.
type MessageLog = Mutex<Vec<String>>;

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid callback data for the duration of the
    // call; `user` is the `MessageLog` boxed in `Instance`, which outlives
    // the messenger (destroyed first in `Instance::drop`).
    unsafe {
        let text = data
            .as_ref()
            .and_then(|d| d.message_as_c_str())
            .map(|m| m.to_string_lossy().into_owned())
            .unwrap_or_default();
        if let Some(log) = (user as *const MessageLog).as_ref() {
            if let Ok(mut log) = log.lock() {
                log.push(format!("[{severity:?}] {text}"));
            }
        }
    }
    vk::FALSE
}

/// The loader and a `VkInstance`, with the debug messenger when validating.
pub(crate) struct Instance {
    /// The loader, when orient loaded it (a caller's instance keeps its own).
    entry: Option<ash::Entry>,
    raw: ash::Instance,
    /// False for a caller's instance, which orient never destroys.
    owned: bool,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    messages: Box<MessageLog>,
}

impl Instance {
    /// Loads the Vulkan loader and creates a Vulkan 1.3 instance, with the
    /// Khronos validation layer and a message collector if `validation`.
    pub(crate) fn new(validation: bool) -> Result<Arc<Self>> {
        // SAFETY: loading the system's Vulkan loader runs its initializers;
        // it is the documented way to use ash without linking libvulkan.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::NoLoader(e.to_string()))?;
        let app = vk::ApplicationInfo::default()
            .application_name(c"orient")
            .engine_name(c"orient")
            .api_version(vk::API_VERSION_1_3);
        let messages: Box<MessageLog> = Box::default();
        let mut layers = Vec::new();
        let mut extensions = Vec::new();
        if validation {
            // SAFETY: plain query on a loaded entry.
            let available = unsafe { entry.enumerate_instance_layer_properties() }
                .map_err(|r| map_err("vkEnumerateInstanceLayerProperties", r))?;
            let found = available
                .iter()
                .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
            if !found {
                return Err(Error::Unsupported(
                    "the Khronos validation layer (install vulkan-validationlayers)".into(),
                ));
            }
            layers.push(VALIDATION_LAYER.as_ptr());
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        let user = &*messages as *const MessageLog as *mut c_void;
        let mut debug_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                    | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(debug_callback))
            .user_data(user);
        // Synchronization validation too: hazards between orient's own
        // dispatches and host accesses are errors in tests.
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if validation {
            info = info.push_next(&mut debug_info).push_next(&mut features);
        }
        // SAFETY: every pointer in `info` (names, layers, the chained messenger
        // info and its user data) lives until this call returns.
        let raw = unsafe { entry.create_instance(&info, None) }.map_err(|r| match r {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => Error::NoDevice(
                "the loader found no Vulkan 1.3 driver (VK_ERROR_INCOMPATIBLE_DRIVER)".into(),
            ),
            // Measured: the loader of Debian bookworm (1.3.239) returns this
            // for a driver manifest it cannot parse, not only when memory
            // runs out.
            vk::Result::ERROR_OUT_OF_HOST_MEMORY => Error::OutOfMemory(format!(
                "vkCreateInstance returned {r} (the Vulkan loader also returns it for a driver \
                 manifest it cannot parse: check the JSON files that VK_DRIVER_FILES or \
                 VK_ICD_FILENAMES name, else those in /usr/share/vulkan/icd.d)"
            )),
            r => map_err("vkCreateInstance", r),
        })?;
        let debug = if validation {
            let du = ash::ext::debug_utils::Instance::new(&entry, &raw);
            // SAFETY: the instance is alive and has the debug-utils extension;
            // `messages` stays boxed in the returned Instance.
            match unsafe { du.create_debug_utils_messenger(&debug_info, None) } {
                Ok(m) => Some((du, m)),
                Err(r) => {
                    // SAFETY: nothing was created from this instance yet.
                    unsafe { raw.destroy_instance(None) };
                    return Err(map_err("vkCreateDebugUtilsMessengerEXT", r));
                }
            }
        } else {
            None
        };
        Ok(Arc::new(Instance {
            entry: Some(entry),
            raw,
            owned: true,
            debug,
            messages,
        }))
    }

    /// Wraps a caller's instance without taking ownership.
    pub(crate) fn external(raw: ash::Instance) -> Arc<Self> {
        Arc::new(Instance {
            entry: None,
            raw,
            owned: false,
            debug: None,
            messages: Box::default(),
        })
    }

    /// Takes the validation messages collected so far.
    pub(crate) fn take_messages(&self) -> Vec<String> {
        self.messages
            .lock()
            .map(|mut m| std::mem::take(&mut *m))
            .unwrap_or_default()
    }

    /// Every physical device with what `orient info` shows of it.
    pub(crate) fn devices(&self) -> Result<Vec<(vk::PhysicalDevice, crate::DeviceInfo)>> {
        // SAFETY: plain query on a live instance.
        let phys = unsafe { self.raw.enumerate_physical_devices() }
            .map_err(|r| map_err("vkEnumeratePhysicalDevices", r))?;
        Ok(phys
            .into_iter()
            .enumerate()
            .map(|(index, p)| (p, self.describe(index, p)))
            .collect())
    }

    fn describe(&self, index: usize, p: vk::PhysicalDevice) -> crate::DeviceInfo {
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default()
            .push_next(&mut driver)
            .push_next(&mut subgroup);
        // SAFETY: `p` came from this instance; the chained struct outlives the call.
        unsafe { self.raw.get_physical_device_properties2(p, &mut props2) };
        let props = props2.properties;
        // SAFETY: as above.
        let features = unsafe { self.raw.get_physical_device_features(p) };
        // SAFETY: as above.
        let mem = unsafe { self.raw.get_physical_device_memory_properties(p) };
        // SAFETY: as above.
        let families = unsafe { self.raw.get_physical_device_queue_family_properties(p) };
        let lim = props.limits;
        let v = props.api_version;
        // bufferDeviceAddress is core in Vulkan 1.2; older devices are not
        // asked (their feature chain need not know the struct).
        let mut addresses = vk::PhysicalDeviceBufferDeviceAddressFeatures::default();
        if vk::api_version_major(v) > 1 || vk::api_version_minor(v) >= 2 {
            let mut features2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut addresses);
            // SAFETY: as above.
            unsafe { self.raw.get_physical_device_features2(p, &mut features2) };
        }
        let cstr = |r: std::result::Result<&CStr, _>| {
            r.map(|c: &CStr| c.to_string_lossy().into_owned())
                .unwrap_or_default()
        };
        crate::DeviceInfo {
            index,
            name: cstr(props.device_name_as_c_str()),
            kind: match props.device_type {
                vk::PhysicalDeviceType::DISCRETE_GPU => crate::DeviceKind::DiscreteGpu,
                vk::PhysicalDeviceType::INTEGRATED_GPU => crate::DeviceKind::IntegratedGpu,
                vk::PhysicalDeviceType::VIRTUAL_GPU => crate::DeviceKind::VirtualGpu,
                vk::PhysicalDeviceType::CPU => crate::DeviceKind::Cpu,
                _ => crate::DeviceKind::Other,
            },
            api_version: format!(
                "{}.{}.{}",
                vk::api_version_major(v),
                vk::api_version_minor(v),
                vk::api_version_patch(v)
            ),
            driver: format!(
                "{} {}",
                cstr(driver.driver_name_as_c_str()),
                cstr(driver.driver_info_as_c_str())
            )
            .trim()
            .to_string(),
            shader_f64: features.shader_float64 == vk::TRUE,
            shader_int64: features.shader_int64 == vk::TRUE,
            subgroup_ballot: subgroup
                .supported_operations
                .contains(vk::SubgroupFeatureFlags::BASIC | vk::SubgroupFeatureFlags::BALLOT)
                && subgroup
                    .supported_stages
                    .contains(vk::ShaderStageFlags::COMPUTE),
            subgroup_size: subgroup.subgroup_size,
            buffer_device_address: addresses.buffer_device_address == vk::TRUE,
            compute_queue: families
                .iter()
                .any(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE)),
            max_storage_buffer_range: u64::from(lim.max_storage_buffer_range),
            max_workgroup_count: lim.max_compute_work_group_count,
            max_workgroup_invocations: lim.max_compute_work_group_invocations,
            max_push_constants_size: lim.max_push_constants_size,
            timestamp_period_ns: lim.timestamp_period,
            heaps: (0..mem.memory_heap_count as usize)
                .map(|h| mem.memory_heaps[h].size)
                .collect(),
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if !self.owned {
            return; // the caller's instance: never destroyed here
        }
        // SAFETY: every device created from this instance holds an Arc to it,
        // so none is alive now; the messenger goes before the instance.
        unsafe {
            if let Some((du, m)) = self.debug.take() {
                du.destroy_debug_utils_messenger(m, None);
            }
            self.raw.destroy_instance(None);
        }
        let _ = &self.entry;
    }
}

/// A logical device with one compute queue.
pub(crate) struct Device {
    instance: Arc<Instance>,
    raw: ash::Device,
    info: crate::DeviceInfo,
    queue: vk::Queue,
    queue_family: u32,
    memory_type: u32,
    heap_size: u64,
    max_allocation: u64,
    timestamp_bits: u32,
    lost: AtomicBool,
    /// False for a caller's device, which orient never destroys.
    owned: bool,
    /// minStorageBufferOffsetAlignment (for recorded bindings).
    min_offset_alignment: u64,
    /// Whether bufferDeviceAddress is enabled: the engine's buffers then
    /// have addresses, and its own jobs run the addressed kernels.
    addressed: bool,
}

impl Device {
    /// Picks a device (`selector` is an index in `orient info`'s order or a
    /// name substring; else discrete > integrated > virtual > CPU) and
    /// creates it with shaderFloat64 where supported, and with
    /// bufferDeviceAddress and shaderInt64 where both are supported
    /// unless `bind_only`.
    pub(crate) fn new(
        instance: Arc<Instance>,
        selector: Option<&str>,
        bind_only: bool,
    ) -> Result<Arc<Self>> {
        let devices = instance.devices()?;
        let usable: Vec<_> = devices.iter().filter(|(_, d)| d.compute_queue).collect();
        let chosen = match selector {
            Some(sel) => {
                let sel = sel.trim();
                let hit = match sel.parse::<usize>() {
                    Ok(i) => devices.iter().find(|(_, d)| d.index == i),
                    Err(_) => devices
                        .iter()
                        .find(|(_, d)| d.name.to_lowercase().contains(&sel.to_lowercase())),
                };
                hit.ok_or_else(|| {
                    Error::NoDevice(format!(
                        "ORIENT_DEVICE={sel:?} matches none of {} device(s) (see `orient info`)",
                        devices.len()
                    ))
                })?
            }
            None => usable
                .iter()
                .min_by_key(|(_, d)| d.kind.preference())
                .copied()
                .ok_or_else(|| Error::NoDevice("the Vulkan loader found no device".into()))?,
        };
        let (phys, info) = (chosen.0, chosen.1.clone());
        let raw_i = &instance.raw;
        // SAFETY: `phys` came from this instance.
        let families = unsafe { raw_i.get_physical_device_queue_family_properties(phys) };
        let queue_family = families
            .iter()
            .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE))
            .ok_or_else(|| Error::NoDevice(format!("{} has no compute queue", info.name)))?
            as u32;
        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        // The addressed kernels move 4-scalar words as 64-bit halves.
        // Their element loop claims work with subgroup broadcasts.
        let addressed =
            info.buffer_device_address && info.shader_int64 && info.subgroup_ballot && !bind_only;
        let features = vk::PhysicalDeviceFeatures::default()
            .shader_float64(info.shader_f64)
            .shader_int64(addressed);
        let mut addresses =
            vk::PhysicalDeviceBufferDeviceAddressFeatures::default().buffer_device_address(true);
        let mut device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_features(&features);
        if addressed {
            device_info = device_info.push_next(&mut addresses);
        }
        // SAFETY: the create info and everything it points to live until
        // the call returns; only features the device reports are enabled.
        let raw = unsafe { raw_i.create_device(phys, &device_info, None) }
            .map_err(|r| map_err("vkCreateDevice", r))?;
        // SAFETY: family and index 0 were requested in `queue_info`.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };
        Self::wrap(
            instance,
            phys,
            info,
            raw,
            queue,
            queue_family,
            true,
            addressed,
        )
    }

    /// Wraps a caller's device and queue without taking ownership.
    ///
    /// # Safety
    /// `phys` and `raw` belong to `instance`; `queue_family` and
    /// `queue_index` name a queue created with `raw` (see
    /// `Engine::from_external` for the whole contract).
    pub(crate) unsafe fn external(
        instance: Arc<Instance>,
        phys: vk::PhysicalDevice,
        raw: ash::Device,
        queue_family: u32,
        queue_index: u32,
        shader_f64: bool,
    ) -> Result<Arc<Self>> {
        let mut info = instance.describe(0, phys);
        // SAFETY: a plain query on the caller's live physical device.
        let api = unsafe { instance.raw.get_physical_device_properties(phys) }.api_version;
        if vk::api_version_major(api) == 1 && vk::api_version_minor(api) < 1 {
            return Err(Error::Unsupported(format!(
                "{}: Vulkan 1.1 or later (the device reports {})",
                info.name, info.api_version
            )));
        }
        // SAFETY: a plain query on the caller's live physical device.
        let families = unsafe {
            instance
                .raw
                .get_physical_device_queue_family_properties(phys)
        };
        let family = families.get(queue_family as usize).ok_or_else(|| {
            Error::Config(format!(
                "queue family {queue_family} does not exist on {}",
                info.name
            ))
        })?;
        if !family.queue_flags.contains(vk::QueueFlags::COMPUTE) {
            return Err(Error::Config(format!(
                "queue family {queue_family} of {} has no compute capability",
                info.name
            )));
        }
        if queue_index >= family.queue_count {
            return Err(Error::Config(format!(
                "queue family {queue_family} has {} queue(s); index {queue_index} does not exist",
                family.queue_count
            )));
        }
        // f64 kernels only if the caller enabled shaderFloat64 on its device.
        info.shader_f64 &= shader_f64;
        // SAFETY: the caller guarantees the queue was created with `raw`.
        let queue = unsafe { raw.get_device_queue(queue_family, queue_index) };
        Self::wrap(instance, phys, info, raw, queue, queue_family, false, false)
    }

    /// Reads the memory and timing properties orient needs, and wraps.
    #[allow(clippy::too_many_arguments)]
    fn wrap(
        instance: Arc<Instance>,
        phys: vk::PhysicalDevice,
        info: crate::DeviceInfo,
        raw: ash::Device,
        queue: vk::Queue,
        queue_family: u32,
        owned: bool,
        addressed: bool,
    ) -> Result<Arc<Self>> {
        let raw_i = &instance.raw;
        // SAFETY: plain queries on a live physical device of this instance.
        let families = unsafe { raw_i.get_physical_device_queue_family_properties(phys) };
        let timestamp_bits = families[queue_family as usize].timestamp_valid_bits;
        // SAFETY: as above.
        let mem = unsafe { raw_i.get_physical_device_memory_properties(phys) };
        let want = vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT;
        let types = &mem.memory_types[..mem.memory_type_count as usize];
        let memory_type = types
            .iter()
            .position(|t| {
                t.property_flags
                    .contains(want | vk::MemoryPropertyFlags::DEVICE_LOCAL)
            })
            .or_else(|| types.iter().position(|t| t.property_flags.contains(want)))
            .ok_or_else(|| Error::NoDevice("no host-visible coherent memory".into()))?
            as u32;
        let heap_size = mem.memory_heaps[types[memory_type as usize].heap_index as usize].size;
        let mut maint3 = vk::PhysicalDeviceMaintenance3Properties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut maint3);
        // SAFETY: as above; the chained struct outlives the call.
        unsafe { raw_i.get_physical_device_properties2(phys, &mut props2) };
        let min_offset_alignment = props2.properties.limits.min_storage_buffer_offset_alignment;
        let max_allocation = maint3.max_memory_allocation_size;
        Ok(Arc::new(Device {
            instance,
            raw,
            info,
            queue,
            queue_family,
            memory_type,
            heap_size,
            max_allocation,
            timestamp_bits,
            lost: AtomicBool::new(false),
            owned,
            min_offset_alignment,
            addressed,
        }))
    }

    fn check(&self, call: &'static str, r: vk::Result) -> Error {
        let e = map_err(call, r);
        if matches!(e, Error::DeviceLost(_)) {
            self.lost.store(true, Ordering::SeqCst);
        }
        e
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        if !self.owned {
            return; // the caller's device: never destroyed here
        }
        // SAFETY: every object created from this device is owned by a `Gpu`,
        // which holds an Arc to this device and is therefore gone; waiting
        // for idle first covers work a failed job may have left queued.
        unsafe {
            let _ = self.raw.device_wait_idle();
            self.raw.destroy_device(None);
        }
        let _ = &self.instance;
    }
}

/// A persistently mapped storage buffer.
struct Buffer {
    raw: vk::Buffer,
    memory: vk::DeviceMemory,
    ptr: *mut u8,
    size: u64,
    /// Its device address (0 unless the device is addressed).
    address: u64,
}

/// A compute pipeline with its layouts and its one descriptor set (none
/// for an addressed kernel, whose buffers are addresses in its push
/// constants).
struct Pipeline {
    raw: vk::Pipeline,
    layout: vk::PipelineLayout,
    set_layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
    workgroup: u32,
}

/// Command state, pipelines and buffers; used by one job at a time.
struct State {
    command_pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    queries: vk::QueryPool,
    /// By kernel, f64 and addressed.
    pipelines: HashMap<(Kernel, bool, bool), Pipeline>,
    slots: Vec<Option<Buffer>>,
    /// Descriptor pools and sets of recorded dispatches (see `embed`): one
    /// set per distinct binding of caller buffers, never updated again.
    record_pools: Vec<vk::DescriptorPool>,
    record_sets: HashMap<embed::RecordKey, vk::DescriptorSet>,
    /// The claim counter of the addressed kernels on a CPU device (see
    /// `dispatch`), made at the first dispatch that claims.
    claims: Option<Buffer>,
    /// Threads for host copies into and out of the slots (see
    /// `copy_bytes`): `EngineConfig::thread_count`, at most 4, kept for
    /// the backend's life.
    copy_workers: crate::cpu::Workers,
}

// SAFETY: the raw mapped pointers in `Buffer` are only dereferenced while
// the `Mutex<State>` that owns them is locked, so moving `State` between
// threads (or sharing the mutex) cannot race.
unsafe impl Send for State {}

/// The GPU backend of an [`Engine`](crate::Engine).
pub(crate) struct Gpu {
    state: Mutex<State>,
    device: Arc<Device>,
    limits: Limits,
}

/// The limits a job is chunked by (device limits, possibly lowered).
#[derive(Debug, Clone, Copy)]
struct Limits {
    max_binding_bytes: u64,
    max_workgroups: u32,
    budget: u64,
    /// Test hook: fail allocations larger than this (EngineConfig).
    fail_allocations_over: Option<u64>,
    /// How long one submission may take before `Error::Timeout`.
    fence_timeout_ms: u64,
    /// Workgroups per dispatch when the addressed kernels claim their work
    /// from a counter (`EngineConfig::claim_work`; by default on CPU
    /// devices): a few per core, so every lavapipe thread (one per core)
    /// has some. `None`: fixed shares.
    claim_groups: Option<u32>,
}

/// The outcome of one GPU job.
pub(crate) struct GpuRun {
    pub kernel_time: Option<Duration>,
    pub chunks: usize,
}

/// One chunk of a job: the option word, the index of its first element in
/// the whole job (`pc.first`) and its length.
struct Chunk {
    flags: u32,
    first: u32,
    len: usize,
    f64: bool,
}

/// One argument of a GPU job: flat scalars, broadcast or one element each.
pub(crate) struct GpuArg<'a, R> {
    pub data: &'a [R],
    pub broadcast: bool,
}

impl Gpu {
    /// Creates the instance, device and command state.
    pub(crate) fn new(config: &EngineConfig) -> Result<Self> {
        let instance = Instance::new(config.validation)?;
        let selector = config
            .device
            .clone()
            .or_else(|| std::env::var("ORIENT_DEVICE").ok());
        let device = Device::new(instance, selector.as_deref(), config.descriptor_bindings)?;
        Self::on_device(device, config)
    }

    /// The command state and limits of an engine on `device`.
    pub(crate) fn on_device(device: Arc<Device>, config: &EngineConfig) -> Result<Self> {
        let d = &device.raw;
        let lim = &device.info;
        let max_binding_bytes = config
            .max_storage_buffer_range
            .unwrap_or(u64::MAX)
            .min(lim.max_storage_buffer_range)
            .min(device.max_allocation);
        let max_workgroups = config
            .max_workgroup_count
            .unwrap_or(u32::MAX)
            .min(lim.max_workgroup_count[0]);
        let budget = config.memory_budget.unwrap_or(device.heap_size / 2);
        if max_binding_bytes < 64 || max_workgroups == 0 || budget < 1024 {
            return Err(Error::Config(format!(
                "limits too small: binding {max_binding_bytes} B, {max_workgroups} workgroups, budget {budget} B"
            )));
        }
        let limits = Limits {
            max_binding_bytes,
            max_workgroups,
            budget,
            fail_allocations_over: config.fail_allocations_over,
            fence_timeout_ms: config.fence_timeout_ms.unwrap_or(120_000),
            // Counted once: available_parallelism reads the cgroup's
            // quota files each time (about 50 µs a call here).
            claim_groups: config
                .claim_work
                .unwrap_or(lim.kind == crate::DeviceKind::Cpu)
                .then(|| {
                    let cores = std::thread::available_parallelism().map_or(4, |n| n.get());
                    (4 * cores).min(1024) as u32
                }),
        };
        // SAFETY (this block): `d` is a live device; each object is stored in
        // `State` and destroyed in `Gpu::drop` before the device goes.
        let state = unsafe {
            let command_pool = d
                .create_command_pool(
                    &vk::CommandPoolCreateInfo::default()
                        .queue_family_index(device.queue_family)
                        .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                    None,
                )
                .map_err(|r| map_err("vkCreateCommandPool", r))?;
            let mut state = State {
                command_pool,
                cmd: vk::CommandBuffer::null(),
                fence: vk::Fence::null(),
                queries: vk::QueryPool::null(),
                pipelines: HashMap::new(),
                slots: Vec::new(),
                record_pools: Vec::new(),
                record_sets: HashMap::new(),
                claims: None,
                copy_workers: crate::cpu::Workers::new(config.thread_count().min(4)),
            };
            let gpu_err = |s: State, e: Error| {
                destroy_state(&device.raw, s);
                e
            };
            match d.allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(command_pool)
                    .level(vk::CommandBufferLevel::PRIMARY)
                    .command_buffer_count(1),
            ) {
                Ok(c) => state.cmd = c[0],
                Err(r) => return Err(gpu_err(state, map_err("vkAllocateCommandBuffers", r))),
            }
            match d.create_fence(&vk::FenceCreateInfo::default(), None) {
                Ok(f) => state.fence = f,
                Err(r) => return Err(gpu_err(state, map_err("vkCreateFence", r))),
            }
            if device.timestamp_bits > 0 {
                match d.create_query_pool(
                    &vk::QueryPoolCreateInfo::default()
                        .query_type(vk::QueryType::TIMESTAMP)
                        .query_count(2),
                    None,
                ) {
                    Ok(q) => state.queries = q,
                    Err(r) => return Err(gpu_err(state, map_err("vkCreateQueryPool", r))),
                }
            }
            state
        };
        Ok(Gpu {
            state: Mutex::new(state),
            device,
            limits,
        })
    }

    /// The chosen device.
    pub(crate) fn info(&self) -> &crate::DeviceInfo {
        &self.device.info
    }

    /// Validation messages collected so far (taken).
    pub(crate) fn take_messages(&self) -> Vec<String> {
        self.device.instance.take_messages()
    }

    /// Elements per chunk of `kernel` with no input broadcast and no tables.
    pub(crate) fn chunk_elements(&self, kernel: Kernel, f64: bool) -> u64 {
        self.chunk_elements_beside(&elem_bytes(kernel.spec(), &[], f64), kernel, f64, 0)
    }

    /// [`Gpu::chunk_elements`] when `reserved` bytes of the budget are
    /// held by tables bound whole.
    fn chunk_elements_beside(
        &self,
        elem_bytes: &[u64],
        kernel: Kernel,
        f64: bool,
        reserved: u64,
    ) -> u64 {
        let widest = elem_bytes.iter().copied().max().unwrap_or(1).max(1);
        let total: u64 = elem_bytes.iter().sum::<u64>().max(1);
        let per = kernel.elems_per_invocation();
        // A packed kernel's ranges are rounded up to a word: leave room.
        let slack = if kernel.packed() {
            if f64 {
                32
            } else {
                16
            }
        } else {
            0
        };
        let by_range = self.limits.max_binding_bytes.saturating_sub(slack) / widest;
        let per_group = kernel.reflected().workgroup_size[0] * per;
        let by_groups = u64::from(self.limits.max_workgroups) * u64::from(per_group);
        let by_budget = self.limits.budget.saturating_sub(reserved) / total;
        by_range.min(by_groups).min(by_budget).max(1)
    }

    /// Creates the pipeline of `kernel` now (it is otherwise created by the
    /// first job that needs it).
    pub(crate) fn prepare(&self, kernel: Kernel, f64: bool) -> Result<()> {
        self.usable(f64)?;
        let mut state = self
            .state
            .lock()
            .map_err(|_| Error::DeviceLost("engine poisoned".into()))?;
        self.pipeline(&mut state, kernel, f64, self.device.addressed)
            .map(|_| ())
    }

    /// Creates (once) and returns the pipeline of `kernel` in one precision,
    /// addressed (buffers as addresses in the push constants: the engine's
    /// own jobs on an addressed device) or bound (descriptor sets).
    fn pipeline<'s>(
        &self,
        state: &'s mut State,
        kernel: Kernel,
        f64: bool,
        addressed: bool,
    ) -> Result<&'s Pipeline> {
        let key = (kernel, f64, addressed);
        if state.pipelines.contains_key(&key) {
            return Ok(&state.pipelines[&key]);
        }
        if !self.device.info.subgroup_ballot && kernel.uses_subgroups() {
            return Err(Error::Unsupported(format!(
                "{}: subgroup ballot in compute shaders, which {} needs",
                self.device.info.name,
                kernel.spec().name
            )));
        }
        let r = kernel.reflected();
        let d = &self.device.raw;
        let words = match (f64, addressed) {
            (false, false) => r.spirv_f32,
            (true, false) => r.spirv_f64,
            (false, true) => r.spirv_f32_addressed,
            (true, true) => r.spirv_f64_addressed,
        };
        let n = r.bindings.len() as u32;
        let bindings: Vec<_> = (0..n)
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let push_size = if addressed {
            address_push_words(n as usize) as u32 * 4
        } else {
            r.push_constant_size
        };
        let ranges = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .size(push_size)];
        let entry = CString::new("main").expect("no NUL");
        // SAFETY (this block): `d` is live; the SPIR-V was validated by naga
        // in build.rs (the addressed variant's source and bindings through
        // the bound one's); every create-info outlives its call; partial
        // objects are destroyed on the error paths (destroying a null
        // handle does nothing), the rest in `destroy_state`.
        unsafe {
            let set_layout = if addressed {
                vk::DescriptorSetLayout::null()
            } else {
                d.create_descriptor_set_layout(
                    &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
                    None,
                )
                .map_err(|e| self.device.check("vkCreateDescriptorSetLayout", e))?
            };
            let layouts = [set_layout];
            let layouts: &[vk::DescriptorSetLayout] = if addressed { &[] } else { &layouts };
            let layout = match d.create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default()
                    .set_layouts(layouts)
                    .push_constant_ranges(&ranges),
                None,
            ) {
                Ok(l) => l,
                Err(e) => {
                    d.destroy_descriptor_set_layout(set_layout, None);
                    return Err(self.device.check("vkCreatePipelineLayout", e));
                }
            };
            let cleanup = |module: Option<vk::ShaderModule>, pool: Option<vk::DescriptorPool>| {
                if let Some(m) = module {
                    d.destroy_shader_module(m, None);
                }
                if let Some(p) = pool {
                    d.destroy_descriptor_pool(p, None);
                }
                d.destroy_pipeline_layout(layout, None);
                d.destroy_descriptor_set_layout(set_layout, None);
            };
            let module = match d
                .create_shader_module(&vk::ShaderModuleCreateInfo::default().code(words), None)
            {
                Ok(m) => m,
                Err(e) => {
                    cleanup(None, None);
                    return Err(self.device.check("vkCreateShaderModule", e));
                }
            };
            let stage = vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::COMPUTE)
                .module(module)
                .name(&entry);
            let info = [vk::ComputePipelineCreateInfo::default()
                .stage(stage)
                .layout(layout)];
            let raw = match d.create_compute_pipelines(vk::PipelineCache::null(), &info, None) {
                Ok(p) => p[0],
                Err((_, e)) => {
                    cleanup(Some(module), None);
                    return Err(self.device.check("vkCreateComputePipelines", e));
                }
            };
            d.destroy_shader_module(module, None);
            // An addressed kernel has no descriptor set.
            let (pool, set) = if addressed {
                (vk::DescriptorPool::null(), vk::DescriptorSet::null())
            } else {
                let sizes = [vk::DescriptorPoolSize::default()
                    .ty(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(n)];
                let pool = match d.create_descriptor_pool(
                    &vk::DescriptorPoolCreateInfo::default()
                        .max_sets(1)
                        .pool_sizes(&sizes),
                    None,
                ) {
                    Ok(p) => p,
                    Err(e) => {
                        d.destroy_pipeline(raw, None);
                        cleanup(None, None);
                        return Err(self.device.check("vkCreateDescriptorPool", e));
                    }
                };
                let set = match d.allocate_descriptor_sets(
                    &vk::DescriptorSetAllocateInfo::default()
                        .descriptor_pool(pool)
                        .set_layouts(layouts),
                ) {
                    Ok(s) => s[0],
                    Err(e) => {
                        d.destroy_pipeline(raw, None);
                        cleanup(None, Some(pool));
                        return Err(self.device.check("vkAllocateDescriptorSets", e));
                    }
                };
                (pool, set)
            };
            state.pipelines.insert(
                key,
                Pipeline {
                    raw,
                    layout,
                    set_layout,
                    pool,
                    set,
                    workgroup: r.workgroup_size[0],
                },
            );
        }
        Ok(&state.pipelines[&key])
    }

    /// Makes slot `k` hold at least `size` bytes, reallocating if needed.
    fn ensure_slot(&self, state: &mut State, k: usize, size: u64) -> Result<()> {
        if state.slots.len() <= k {
            state.slots.resize_with(k + 1, || None);
        }
        if state.slots[k].as_ref().is_some_and(|b| b.size >= size) {
            return Ok(());
        }
        let d = &self.device.raw;
        if let Some(old) = state.slots[k].take() {
            // SAFETY: no submission is pending (each job waits for its fence),
            // so the old buffer is not in use.
            unsafe { destroy_buffer(d, old) };
        }
        state.slots[k] = Some(self.create_mapped(size)?);
        Ok(())
    }

    /// A storage buffer of at least `size` bytes (256 at least), bound to
    /// host-visible coherent memory and mapped whole; with a device
    /// address on an addressed device.
    fn create_mapped(&self, size: u64) -> Result<Buffer> {
        let d = &self.device.raw;
        let size = size.max(256);
        if self.limits.fail_allocations_over.is_some_and(|l| size > l) {
            return Err(Error::OutOfMemory(format!(
                "forced: {size} B buffer (test hook)"
            )));
        }
        let addressed = self.device.addressed;
        let usage = if addressed {
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS
        } else {
            vk::BufferUsageFlags::STORAGE_BUFFER
        };
        let mut flags =
            vk::MemoryAllocateFlagsInfo::default().flags(vk::MemoryAllocateFlags::DEVICE_ADDRESS);
        // SAFETY (this block): `d` is live; the buffer is bound to memory of a
        // host-visible coherent type chosen in `Device::new` and mapped whole
        // (memory with a device address only where bufferDeviceAddress is
        // enabled); on failure every partial object is destroyed here.
        unsafe {
            let raw = d
                .create_buffer(
                    &vk::BufferCreateInfo::default()
                        .size(size)
                        .usage(usage)
                        .sharing_mode(vk::SharingMode::EXCLUSIVE),
                    None,
                )
                .map_err(|e| self.device.check("vkCreateBuffer", e))?;
            let req = d.get_buffer_memory_requirements(raw);
            if req.memory_type_bits & (1 << self.device.memory_type) == 0 {
                d.destroy_buffer(raw, None);
                return Err(Error::Unsupported(
                    "storage buffers in host-visible memory".into(),
                ));
            }
            let mut alloc = vk::MemoryAllocateInfo::default()
                .allocation_size(req.size)
                .memory_type_index(self.device.memory_type);
            if addressed {
                alloc = alloc.push_next(&mut flags);
            }
            let memory = match d.allocate_memory(&alloc, None) {
                Ok(m) => m,
                Err(e) => {
                    d.destroy_buffer(raw, None);
                    return Err(self.device.check("vkAllocateMemory", e));
                }
            };
            let mapped = d.bind_buffer_memory(raw, memory, 0).and_then(|()| {
                d.map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty())
            });
            match mapped {
                Ok(ptr) => Ok(Buffer {
                    raw,
                    memory,
                    ptr: ptr.cast(),
                    size,
                    address: if addressed {
                        d.get_buffer_device_address(
                            &vk::BufferDeviceAddressInfo::default().buffer(raw),
                        )
                    } else {
                        0
                    },
                }),
                Err(e) => {
                    d.destroy_buffer(raw, None);
                    d.free_memory(memory, None);
                    Err(self.device.check("vkMapMemory", e))
                }
            }
        }
    }

    /// Whether a job may run: the device is not lost, and f64 jobs need
    /// shaderFloat64.
    fn usable(&self, f64: bool) -> Result<()> {
        if self.device.lost.load(Ordering::SeqCst) {
            return Err(Error::DeviceLost("an earlier job lost this device".into()));
        }
        if f64 && !self.device.info.shader_f64 {
            return Err(Error::Unsupported(format!(
                "shaderFloat64 on {}",
                self.device.info.name
            )));
        }
        Ok(())
    }

    /// Runs `kernel` over `n` elements: `inputs` (flat scalars) and
    /// `outputs` (flat scalars, `n` elements each) as in the kernel table,
    /// `status` one word per element; `tables` are bound whole in every
    /// chunk, after the status buffer.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run<R: Real>(
        &self,
        kernel: Kernel,
        flags: u32,
        n: usize,
        inputs: &[GpuArg<'_, R>],
        tables: &[&[u8]],
        outputs: &mut [&mut [R]],
        status: &mut [u32],
    ) -> Result<GpuRun> {
        self.usable(R::IS_F64)?;
        let spec: &KernelSpec = kernel.spec();
        if n == 0 {
            return Ok(GpuRun {
                kernel_time: Some(Duration::ZERO),
                chunks: 0,
            });
        }
        let size = std::mem::size_of::<R>() as u64;
        let widths: Vec<u64> = spec
            .inputs
            .iter()
            .chain(spec.outputs)
            .map(|e| e.width() as u64)
            .chain([1])
            .collect();
        let broadcast: Vec<bool> = inputs.iter().map(|a| a.broadcast).collect();
        let (mut state, elem_bytes, reserved) =
            self.begin_job(kernel, R::IS_F64, n, &broadcast, tables)?;
        let chunk = self
            .chunk_elements_beside(&elem_bytes, kernel, R::IS_F64, reserved)
            .min(n as u64) as usize;
        for (k, &w) in widths.iter().enumerate() {
            let s = if k == widths.len() - 1 { 4 } else { size };
            let elems = if k < inputs.len() && inputs[k].broadcast {
                1
            } else {
                chunk
            };
            self.ensure_slot(&mut state, k, kernel.binding_bytes(elems as u64, w, s))?;
        }
        // Broadcast inputs and tables are written once for the whole job.
        for (k, a) in inputs.iter().enumerate() {
            if a.broadcast {
                write_slot(&state, k, bytemuck::cast_slice(a.data));
            }
        }
        let table_ranges = self.write_tables(&mut state, widths.len(), tables)?;
        let mut total = Duration::ZERO;
        let mut timed = true;
        let mut chunks = 0;
        let mut start = 0;
        while start < n {
            let len = chunk.min(n - start);
            for (k, a) in inputs.iter().enumerate() {
                if !a.broadcast {
                    let w = widths[k] as usize;
                    write_slot(
                        &state,
                        k,
                        bytemuck::cast_slice(&a.data[start * w..(start + len) * w]),
                    );
                }
            }
            let job = Chunk {
                flags,
                first: start as u32,
                len,
                f64: R::IS_F64,
            };
            let bindings = slot_bindings(&state, kernel, inputs, &widths, &table_ranges, len, size);
            let bcast = bcast_mask(inputs.iter().map(|a| a.broadcast));
            let t = self.dispatch(&mut state, kernel, &job, &bindings, bcast)?;
            match t {
                Some(t) => total += t,
                None => timed = false,
            }
            let nin = inputs.len();
            for (o, out) in outputs.iter_mut().enumerate() {
                let w = widths[nin + o] as usize;
                read_slot(
                    &state,
                    nin + o,
                    bytemuck::cast_slice_mut(&mut out[start * w..(start + len) * w]),
                );
            }
            read_slot(
                &state,
                widths.len() - 1,
                bytemuck::cast_slice_mut(&mut status[start..start + len]),
            );
            start += len;
            chunks += 1;
        }
        Ok(GpuRun {
            kernel_time: timed.then_some(total),
            chunks,
        })
    }

    /// The start of a job of `n` elements, shared by [`Gpu::run`] and
    /// [`Gpu::run_mapped`]: locks the job state, creates the pipeline if
    /// needed and checks the tables. Returns the state, each per-element
    /// binding's bytes ([`elem_bytes`]) and the tables' bytes.
    fn begin_job(
        &self,
        kernel: Kernel,
        f64: bool,
        n: usize,
        broadcast: &[bool],
        tables: &[&[u8]],
    ) -> Result<(std::sync::MutexGuard<'_, State>, Vec<u64>, u64)> {
        let elem_bytes = elem_bytes(kernel.spec(), broadcast, f64);
        let mut state = self
            .state
            .lock()
            .map_err(|_| Error::DeviceLost("engine poisoned".into()))?;
        let per_group = self
            .pipeline(&mut state, kernel, f64, self.device.addressed)?
            .workgroup
            * kernel.elems_per_invocation();
        let reserved = self.table_bytes(kernel.spec(), n, tables, &elem_bytes, per_group)?;
        Ok((state, elem_bytes, reserved))
    }

    /// Checks `tables` (bound whole in every chunk) against the limits:
    /// elements indexed with 32 bits, each table within one binding, all
    /// of them with one workgroup's worth (`per_group`) of elements of
    /// `elem_bytes` within the budget. Returns their bytes.
    fn table_bytes(
        &self,
        spec: &KernelSpec,
        n: usize,
        tables: &[&[u8]],
        elem_bytes: &[u64],
        per_group: u32,
    ) -> Result<u64> {
        if tables.is_empty() {
            return Ok(0);
        }
        if u32::try_from(n).is_err() {
            return Err(Error::Config(format!(
                "kernel {} indexes elements with 32 bits; {n} elements are too many",
                spec.name
            )));
        }
        let mut reserved = 0u64;
        for (t, bytes) in tables.iter().enumerate() {
            let len = bytes.len() as u64;
            if len > self.limits.max_binding_bytes {
                return Err(Error::TableTooLarge {
                    what: format!("table {t} of kernel {}", spec.name),
                    bytes: len,
                    limit: self.limits.max_binding_bytes,
                });
            }
            reserved += len;
        }
        let group_bytes = elem_bytes.iter().sum::<u64>() * u64::from(per_group);
        if reserved + group_bytes > self.limits.budget {
            return Err(Error::TableTooLarge {
                what: format!("the tables of kernel {}", spec.name),
                bytes: reserved,
                limit: self.limits.budget.saturating_sub(group_bytes),
            });
        }
        Ok(reserved)
    }

    /// Writes `tables` into the slots from `first` on, once for a whole
    /// job; returns their binding ranges.
    fn write_tables(&self, state: &mut State, first: usize, tables: &[&[u8]]) -> Result<Vec<u64>> {
        let ranges: Vec<u64> = tables.iter().map(|b| (b.len() as u64).max(4)).collect();
        for (t, bytes) in tables.iter().enumerate() {
            self.ensure_slot(state, first + t, ranges[t])?;
            write_slot(state, first + t, bytes);
        }
        Ok(ranges)
    }

    /// Records, submits and waits for one chunk on `bindings` (one per
    /// binding, in the kernel's order); `bcast` has bit k set for a
    /// broadcast input k.
    fn dispatch(
        &self,
        state: &mut State,
        kernel: Kernel,
        job: &Chunk,
        bindings: &[Span],
        bcast: u32,
    ) -> Result<Option<Duration>> {
        let (flags, len) = (job.flags, job.len);
        let d = &self.device.raw;
        // The pipeline exists: `run` created it before the first chunk.
        let f64 = job.f64;
        let addressed = self.device.addressed;
        let (raw, layout, set, workgroup) = {
            let p = self.pipeline(state, kernel, f64, addressed)?;
            (p.raw, p.layout, p.set, p.workgroup)
        };
        let mut push = vec![len as u32, bcast, flags, job.first];
        let mut groups = workgroups(kernel, workgroup, len as u32);
        if addressed {
            // Claiming (by default on a CPU device), subgroups take their
            // work from a counter (shaders/lib/common.glsl): lavapipe gives
            // each of its threads a fixed share of a dispatch's workgroups,
            // so one core the machine slows down would hold up the whole
            // dispatch. A few workgroups per core then take all the work.
            let claims = if let Some(claim_groups) = self.limits.claim_groups {
                if state.claims.is_none() {
                    state.claims = Some(self.create_mapped(4)?);
                }
                let c = state.claims.as_ref().expect("made above");
                // SAFETY: the counter's mapping holds at least 4 bytes and
                // no submission uses it (the previous one was waited for).
                unsafe { c.ptr.cast::<u32>().write(0) };
                groups = groups.min(claim_groups);
                c.address
            } else {
                0
            };
            push.extend(address_words(claims));
            push.extend(address_push(kernel, f64, bindings));
        }
        let timed = state.queries != vk::QueryPool::null();
        // SAFETY (this block): the previous submission has completed (we
        // waited on its fence), so the descriptor set and command buffer are
        // not in use; every handle recorded belongs to this device; the
        // barrier makes the shader's writes visible to the host reads that
        // follow the fence wait.
        unsafe {
            if !addressed {
                let ranges: Vec<_> = bindings
                    .iter()
                    .map(|b| (b.buffer, b.offset, b.range))
                    .collect();
                write_storage_set(d, set, &ranges);
            }
            let cmd = state.cmd;
            d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .map_err(|e| self.device.check("vkResetCommandBuffer", e))?;
            d.begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .map_err(|e| self.device.check("vkBeginCommandBuffer", e))?;
            if timed {
                d.cmd_reset_query_pool(cmd, state.queries, 0, 2);
                d.cmd_write_timestamp(cmd, vk::PipelineStageFlags::TOP_OF_PIPE, state.queries, 0);
            }
            cmd_kernel(d, cmd, (raw, layout, set), &push, groups);
            let barrier = [vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::SHADER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ)];
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &barrier,
                &[],
                &[],
            );
            if timed {
                d.cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    state.queries,
                    1,
                );
            }
            d.end_command_buffer(cmd)
                .map_err(|e| self.device.check("vkEndCommandBuffer", e))?;
            let cmds = [cmd];
            let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
            d.queue_submit(self.device.queue, &submit, state.fence)
                .map_err(|e| self.device.check("vkQueueSubmit", e))?;
            let timeout_ms = self.limits.fence_timeout_ms;
            let waited =
                d.wait_for_fences(&[state.fence], true, timeout_ms.saturating_mul(1_000_000));
            match waited {
                Ok(()) => {}
                Err(vk::Result::TIMEOUT) => {
                    // The job may still run: treat the device as unusable.
                    self.device.lost.store(true, Ordering::SeqCst);
                    return Err(Error::Timeout(timeout_ms));
                }
                Err(e) => return Err(self.device.check("vkWaitForFences", e)),
            }
            d.reset_fences(&[state.fence])
                .map_err(|e| self.device.check("vkResetFences", e))?;
            if !timed {
                return Ok(None);
            }
            let mut stamps = [0u64; 2];
            d.get_query_pool_results(
                state.queries,
                0,
                &mut stamps,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
            .map_err(|e| self.device.check("vkGetQueryPoolResults", e))?;
            let mask = if self.device.timestamp_bits >= 64 {
                u64::MAX
            } else {
                (1u64 << self.device.timestamp_bits) - 1
            };
            let ticks = (stamps[1].wrapping_sub(stamps[0])) & mask;
            let ns = ticks as f64 * f64::from(self.device.info.timestamp_period_ns);
            Ok(Some(Duration::from_nanos(ns as u64)))
        }
    }
}

/// Points binding `k` of `set` at `bindings[k]` (buffer, offset, range),
/// all storage buffers: the one place descriptor sets are written.
///
/// # Safety
/// `set` must not be in use by a pending command buffer, and the buffers
/// must be valid buffers of `d` holding the given ranges.
unsafe fn write_storage_set(
    d: &ash::Device,
    set: vk::DescriptorSet,
    bindings: &[(vk::Buffer, u64, u64)],
) {
    let infos: Vec<[vk::DescriptorBufferInfo; 1]> = bindings
        .iter()
        .map(|&(buffer, offset, range)| {
            [vk::DescriptorBufferInfo::default()
                .buffer(buffer)
                .offset(offset)
                .range(range)]
        })
        .collect();
    let writes: Vec<_> = infos
        .iter()
        .enumerate()
        .map(|(k, info)| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(k as u32)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(info)
        })
        .collect();
    // SAFETY: guaranteed by the caller; every pointer in `writes` lives
    // until the call returns.
    unsafe { d.update_descriptor_sets(&writes, &[]) };
}

/// A buffer of mapped device memory the engine allocated for a caller
/// ([`crate::HostBuffer`]): the shaders read and write it in place.
pub(crate) struct MappedBuffer {
    device: Arc<Device>,
    buf: Buffer,
    /// Bytes the caller asked for (the buffer may be larger).
    len: usize,
}

// SAFETY: the mapping is owned by this value alone (like a `Box<[u8]>`);
// it is only read or written through `&self` / `&mut self`, and the engine
// only binds it during a call that borrows it and waits for its fence.
unsafe impl Send for MappedBuffer {}
// SAFETY: as above; `&self` gives read-only access.
unsafe impl Sync for MappedBuffer {}

impl MappedBuffer {
    /// The caller's bytes.
    pub(crate) fn bytes(&self) -> &[u8] {
        // SAFETY: `ptr` maps `size >= len` bytes of coherent memory owned by
        // this value; no submission uses it outside a call that borrows it.
        unsafe { std::slice::from_raw_parts(self.buf.ptr, self.len) }
    }

    /// The caller's bytes, writable.
    pub(crate) fn bytes_mut(&mut self) -> &mut [u8] {
        // SAFETY: as in `bytes`, and `&mut self` makes the access exclusive.
        unsafe { std::slice::from_raw_parts_mut(self.buf.ptr, self.len) }
    }

    /// Whether `gpu` can bind this buffer (it was allocated on its device).
    pub(crate) fn belongs_to(&self, gpu: &Gpu) -> bool {
        Arc::ptr_eq(&self.device, &gpu.device)
    }
}

impl Drop for MappedBuffer {
    fn drop(&mut self) {
        let b = Buffer {
            raw: self.buf.raw,
            memory: self.buf.memory,
            ptr: self.buf.ptr,
            size: self.buf.size,
            address: self.buf.address,
        };
        // SAFETY: no submission uses the buffer (calls that bind it wait
        // for their fence while borrowing it), and the device outlives it
        // (the Arc held here).
        unsafe { destroy_buffer(&self.device.raw, b) };
    }
}

/// One argument of a job on mapped buffers: the buffer and whether it is
/// one element shared by all.
pub(crate) struct MappedArg<'a> {
    pub buf: &'a MappedBuffer,
    pub broadcast: bool,
}

impl Gpu {
    /// A mapped buffer of `len` bytes for a caller, padded to a whole
    /// 16-scalar line (so a packed kernel's rounded binding range stays
    /// inside it).
    pub(crate) fn alloc(&self, len: usize) -> Result<MappedBuffer> {
        let padded = (len as u64)
            .checked_next_multiple_of(128)
            .filter(|&p| p <= isize::MAX as u64)
            .ok_or_else(|| {
                Error::OutOfMemory(format!("a mapped buffer of {len} bytes does not fit"))
            })?;
        let buf = self.create_mapped(padded)?;
        Ok(MappedBuffer {
            device: self.device.clone(),
            buf,
            len,
        })
    }

    /// Runs `kernel` over `n` elements directly on mapped buffers: each
    /// chunk binds a range of the caller's buffers and of `status` (`4 n`
    /// bytes at least, one word per element), so nothing is copied in or
    /// out. `tables` are
    /// written to slots once and bound whole in every chunk. Chunks are a
    /// multiple of minStorageBufferOffsetAlignment elements, so every
    /// offset is a multiple of it in bytes.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run_mapped<R: Real>(
        &self,
        kernel: Kernel,
        flags: u32,
        n: usize,
        inputs: &[MappedArg<'_>],
        tables: &[&[u8]],
        outputs: &[&MappedBuffer],
        status: &MappedBuffer,
    ) -> Result<GpuRun> {
        self.usable(R::IS_F64)?;
        let spec = kernel.spec();
        if n == 0 {
            return Ok(GpuRun {
                kernel_time: Some(Duration::ZERO),
                chunks: 0,
            });
        }
        let size = std::mem::size_of::<R>() as u64;
        let in_w: Vec<u64> = spec.inputs.iter().map(|e| e.width() as u64).collect();
        let out_w: Vec<u64> = spec.outputs.iter().map(|e| e.width() as u64).collect();
        let broadcast: Vec<bool> = inputs.iter().map(|a| a.broadcast).collect();
        let (mut state, elem_bytes, reserved) =
            self.begin_job(kernel, R::IS_F64, n, &broadcast, tables)?;
        // Whole multiples of the offset alignment A (a power of two at most
        // 256): every chunk's byte offset, start * width * size, is then a
        // multiple of A.
        let align = self.device.min_offset_alignment.clamp(1, 256);
        let chunk = self.chunk_elements_beside(&elem_bytes, kernel, R::IS_F64, reserved);
        if chunk < n as u64 && chunk < align {
            return Err(Error::Config(format!(
                "{}: chunks of {chunk} elements cannot start at multiples of minStorageBufferOffsetAlignment ({align}); raise the limits",
                spec.name
            )));
        }
        let chunk = if chunk < n as u64 {
            chunk / align * align
        } else {
            chunk
        };
        let chunk = chunk.min(n as u64) as usize;
        // Tables go to the slots after the one `run` gives the status.
        let status_slot = in_w.len() + out_w.len();
        let table_ranges = self.write_tables(&mut state, status_slot + 1, tables)?;
        let bcast = bcast_mask(inputs.iter().map(|a| a.broadcast));
        let (mut total, mut timed, mut chunks, mut start) = (Duration::ZERO, true, 0, 0);
        while start < n {
            let len = chunk.min(n - start);
            let range =
                |w: u64, s: u64| (start as u64 * w * s, kernel.binding_bytes(len as u64, w, s));
            let mut bindings: Vec<Span> = Vec::new();
            for (a, &w) in inputs.iter().zip(&in_w) {
                if a.broadcast {
                    bindings.push(Span::of(&a.buf.buf, 0, kernel.binding_bytes(1, w, size)));
                } else {
                    let (off, r) = range(w, size);
                    bindings.push(Span::of(&a.buf.buf, off, r));
                }
            }
            for (o, &w) in outputs.iter().zip(&out_w) {
                let (off, r) = range(w, size);
                bindings.push(Span::of(&o.buf, off, r));
            }
            let (off, r) = range(1, 4);
            bindings.push(Span::of(&status.buf, off, r));
            for (t, &r) in table_ranges.iter().enumerate() {
                let slot = state.slots[status_slot + 1 + t]
                    .as_ref()
                    .expect("table slot");
                bindings.push(Span::of(slot, 0, r));
            }
            let job = Chunk {
                flags,
                first: start as u32,
                len,
                f64: R::IS_F64,
            };
            match self.dispatch(&mut state, kernel, &job, &bindings, bcast)? {
                Some(t) => total += t,
                None => timed = false,
            }
            start += len;
            chunks += 1;
        }
        Ok(GpuRun {
            kernel_time: timed.then_some(total),
            chunks,
        })
    }
}

/// Bytes per element of each per-element binding of a chunk, in the
/// kernel's order (inputs, outputs, then the 4-byte status word): 0 for an
/// input `broadcast` marks (missing entries: not broadcast).
fn elem_bytes(spec: &KernelSpec, broadcast: &[bool], f64: bool) -> Vec<u64> {
    let size = if f64 { 8 } else { 4 };
    spec.inputs
        .iter()
        .enumerate()
        .map(|(k, e)| {
            if broadcast.get(k) == Some(&true) {
                0
            } else {
                e.width() as u64 * size
            }
        })
        .chain(spec.outputs.iter().map(|e| e.width() as u64 * size))
        .chain([4])
        .collect()
}

/// Bit k set for each broadcast input k (the shader's `pc.bcast`; also
/// the calibration's key for a set of broadcast inputs).
pub(crate) fn bcast_mask(broadcast: impl IntoIterator<Item = bool>) -> u32 {
    broadcast
        .into_iter()
        .enumerate()
        .filter(|&(_, b)| b)
        .fold(0, |m, (k, _)| m | (1 << k))
}

/// Workgroups of `workgroup` invocations that `n` elements of `kernel`
/// need (each invocation handles `elems_per_invocation` of them).
fn workgroups(kernel: Kernel, workgroup: u32, n: u32) -> u32 {
    n.div_ceil(workgroup * kernel.elems_per_invocation())
}

/// One binding of a dispatch: `range` bytes of `buffer` from `offset`, and
/// the buffer's device address (0 where it has none).
#[derive(Debug, Clone, Copy)]
struct Span {
    buffer: vk::Buffer,
    address: u64,
    offset: u64,
    range: u64,
}

impl Span {
    /// `range` bytes of `buf` from `offset`.
    fn of(buf: &Buffer, offset: u64, range: u64) -> Self {
        Span {
            buffer: buf.raw,
            address: buf.address,
            offset,
            range,
        }
    }
}

/// A device address as the shaders' uvec2: low word first.
fn address_words(a: u64) -> [u32; 2] {
    [a as u32, (a >> 32) as u32]
}

/// The push-constant words of an addressed kernel after the claim
/// counter's address:
/// each binding's address (its buffer's plus the offset), then its length
/// in elements, as `OpArrayLength` would give for the range.
fn address_push(kernel: Kernel, f64: bool, bindings: &[Span]) -> Vec<u32> {
    let reflected = kernel.reflected().bindings;
    let mut words: Vec<u32> = bindings
        .iter()
        .flat_map(|b| address_words(b.address + b.offset))
        .collect();
    words.extend(bindings.iter().zip(reflected).map(|(b, r)| {
        let scalar = if r.scalar == "u32" || !f64 { 4 } else { 8 };
        (b.range / (u64::from(r.width) * scalar)) as u32
    }));
    words
}

/// Records one kernel dispatch into `cmd`: pipeline, descriptor set (none
/// for an addressed kernel: a null `set`), push constants, then `groups`
/// workgroups (none when 0). The one place both the engine's own jobs and
/// `Engine::record` record a kernel.
///
/// # Safety
/// `cmd` must be recording on `d`; the pipeline, layout and set must be
/// live objects of `d` that outlive the command buffer's execution, and
/// `push` must fill the layout's push-constant range.
unsafe fn cmd_kernel(
    d: &ash::Device,
    cmd: vk::CommandBuffer,
    (raw, layout, set): (vk::Pipeline, vk::PipelineLayout, vk::DescriptorSet),
    push: &[u32],
    groups: u32,
) {
    // SAFETY: guaranteed by the caller.
    unsafe {
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, raw);
        if set != vk::DescriptorSet::null() {
            d.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::COMPUTE, layout, 0, &[set], &[]);
        }
        d.cmd_push_constants(
            cmd,
            layout,
            vk::ShaderStageFlags::COMPUTE,
            0,
            bytemuck::cast_slice(push),
        );
        if groups > 0 {
            d.cmd_dispatch(cmd, groups, 1, 1);
        }
    }
}

/// The bindings of a chunk of `len` elements held in the engine's slots:
/// per-element slots (`widths` scalars per element, the status last),
/// then the tables (`table_ranges` bytes each).
fn slot_bindings<R>(
    state: &State,
    kernel: Kernel,
    inputs: &[GpuArg<'_, R>],
    widths: &[u64],
    table_ranges: &[u64],
    len: usize,
    size: u64,
) -> Vec<Span> {
    widths
        .iter()
        .enumerate()
        .map(|(k, &w)| {
            let s = if k == widths.len() - 1 { 4 } else { size };
            let elems = if k < inputs.len() && inputs[k].broadcast {
                1
            } else {
                len as u64
            };
            let buf = state.slots[k].as_ref().expect("slot allocated in run");
            Span::of(buf, 0, kernel.binding_bytes(elems, w, s))
        })
        .chain(table_ranges.iter().enumerate().map(|(t, &range)| {
            let buf = state.slots[widths.len() + t]
                .as_ref()
                .expect("table slot allocated in run");
            Span::of(buf, 0, range)
        }))
        .collect()
}

/// Copies `bytes` to the start of slot `k`'s mapped memory.
fn write_slot(state: &State, k: usize, bytes: &[u8]) {
    let buf = state.slots[k].as_ref().expect("slot allocated");
    assert!(bytes.len() as u64 <= buf.size, "slot sized for the chunk");
    // SAFETY: `ptr` maps `size` bytes of coherent memory that no submission
    // is using (jobs wait for their fence) and that no other reference
    // points into (slots are reached only through `state`, held under the
    // engine's state mutex for the whole job), and the assert keeps the
    // slice inside it.
    let dst = unsafe { std::slice::from_raw_parts_mut(buf.ptr, bytes.len()) };
    copy_bytes(bytes, dst, &state.copy_workers);
}

/// Copies the start of slot `k`'s mapped memory into `out`.
fn read_slot(state: &State, k: usize, out: &mut [u8]) {
    let buf = state.slots[k].as_ref().expect("slot allocated");
    assert!(out.len() as u64 <= buf.size, "slot sized for the chunk");
    // SAFETY: as in `write_slot`; the fence wait and the shader-to-host
    // barrier make the kernel's writes visible here.
    let src = unsafe { std::slice::from_raw_parts(buf.ptr, out.len()) };
    copy_bytes(src, out, &state.copy_workers);
}

/// Copies `src` into `dst` (equal lengths), split over `workers`' threads
/// from 4 MiB on: one thread copies into and out of mapped memory at only
/// 7-11 GB/s here, and the device is idle while the host copies. Two
/// parts per thread, in whole cache lines.
fn copy_bytes(src: &[u8], dst: &mut [u8], workers: &crate::cpu::Workers) {
    const SPLIT: usize = 4 << 20;
    let threads = workers.threads();
    if src.len() < SPLIT || threads <= 1 {
        dst.copy_from_slice(src);
        return;
    }
    let per = src.len().div_ceil(2 * threads).next_multiple_of(64);
    let parts: Vec<(&mut [u8], &[u8])> = dst.chunks_mut(per).zip(src.chunks(per)).collect();
    workers.run_parts(parts, |(d, c)| d.copy_from_slice(c));
}

/// Destroys a buffer and frees its memory.
///
/// # Safety
/// The buffer must not be in use by any pending submission.
unsafe fn destroy_buffer(d: &ash::Device, b: Buffer) {
    // SAFETY: guaranteed by the caller; unmapping happens with the free.
    unsafe {
        d.destroy_buffer(b.raw, None);
        d.free_memory(b.memory, None);
    }
}

/// Destroys everything in `state`.
///
/// # Safety
/// Nothing in `state` may be in use by a pending submission.
unsafe fn destroy_state(d: &ash::Device, state: State) {
    // SAFETY: guaranteed by the caller; null handles are ignored by Vulkan.
    unsafe {
        for (_, p) in state.pipelines {
            d.destroy_pipeline(p.raw, None);
            d.destroy_descriptor_pool(p.pool, None);
            d.destroy_pipeline_layout(p.layout, None);
            d.destroy_descriptor_set_layout(p.set_layout, None);
        }
        for b in state.slots.into_iter().flatten().chain(state.claims) {
            destroy_buffer(d, b);
        }
        for p in state.record_pools {
            d.destroy_descriptor_pool(p, None);
        }
        d.destroy_query_pool(state.queries, None);
        d.destroy_fence(state.fence, None);
        d.destroy_command_pool(state.command_pool, None);
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        let state = match self.state.get_mut() {
            Ok(s) => std::mem::replace(s, empty_state()),
            Err(p) => std::mem::replace(p.into_inner(), empty_state()),
        };
        // SAFETY: waiting for the device to go idle guarantees no submission
        // uses these objects; the device outlives this call (we hold its Arc).
        unsafe {
            let _ = self.device.raw.device_wait_idle();
            destroy_state(&self.device.raw, state);
        }
    }
}

fn empty_state() -> State {
    State {
        command_pool: vk::CommandPool::null(),
        cmd: vk::CommandBuffer::null(),
        fence: vk::Fence::null(),
        queries: vk::QueryPool::null(),
        pipelines: HashMap::new(),
        slots: Vec::new(),
        record_pools: Vec::new(),
        record_sets: HashMap::new(),
        claims: None,
        copy_workers: crate::cpu::Workers::new(1),
    }
}

/// Lists the devices the loader offers (for `orient info`), or why none.
pub(crate) fn list_devices() -> Result<Vec<crate::DeviceInfo>> {
    let instance = Instance::new(false)?;
    Ok(instance.devices()?.into_iter().map(|(_, d)| d).collect())
}

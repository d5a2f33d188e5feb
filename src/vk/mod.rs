//! The Vulkan runtime, and the host-memory advice of [`host`]: the only module with `unsafe`.
//! Headless instance, device choice, one compute queue, buffers through gpu-allocator, compute
//! pipelines, timestamped dispatch. Every handle is owned by one RAII value; the private `Shared`
//! is dropped last, after every buffer and pipeline that holds it.

mod conv;
pub mod fault;
pub mod host;

use std::ffi::{CStr, c_void};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{
    Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc,
};

use crate::error::{Error, Result};
pub use conv::DeviceKind;

/// How long a fence wait may take before the run is reported as hung.
pub const FENCE_TIMEOUT_S: u64 = 120;

/// Which device to open.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum DeviceSelector {
    /// A discrete or integrated GPU if one exists, else a CPU device such as lavapipe.
    #[default]
    Auto,
    /// The device at this index in `vkbrdf devices`.
    Index(usize),
    /// The first device whose name contains this text (case-insensitive).
    Name(String),
}

impl std::str::FromStr for DeviceSelector {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        if s.is_empty() || s == "auto" {
            Ok(DeviceSelector::Auto)
        } else if let Ok(i) = s.parse() {
            Ok(DeviceSelector::Index(i))
        } else {
            Ok(DeviceSelector::Name(s.to_string()))
        }
    }
}

fn descriptor_type(uniform_mask: u32, binding: u32) -> vk::DescriptorType {
    if uniform_mask & (1 << binding) != 0 {
        vk::DescriptorType::UNIFORM_BUFFER
    } else {
        vk::DescriptorType::STORAGE_BUFFER
    }
}

/// What `vkbrdf devices` lists.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DeviceInfo {
    /// Index for `--device`.
    pub index: usize,
    /// Driver-reported name.
    pub name: String,
    /// discrete, integrated, virtual, cpu or other.
    pub kind: DeviceKind,
    /// `major.minor.patch`.
    pub api_version: String,
    /// Driver name and info, where the driver reports them.
    pub driver: String,
    /// Largest storage buffer range in bytes.
    pub max_storage_buffer_range: u64,
    /// Largest uniform buffer range in bytes.
    pub max_uniform_buffer_range: u64,
    /// Alignment of a storage buffer binding's offset, in bytes.
    pub min_storage_buffer_offset_alignment: u64,
    /// Storage buffers one compute shader may bind.
    pub max_per_stage_storage_buffers: u32,
    /// Largest workgroup count in x.
    pub max_workgroup_count_x: u32,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period_ns: f32,
    /// Whether the compute queue supports timestamps.
    pub timestamps: bool,
    /// Whether shaderFloat64 is supported.
    pub float64: bool,
    /// Whether shaderInt64 is supported (enabled on the device when it is).
    pub int64: bool,
    /// Subgroup size.
    pub subgroup_size: u32,
}

/// Instance, device and allocator, shared by every object created from them.
struct Shared {
    _entry: ash::Entry,
    instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    device: ash::Device,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    messages: Box<Mutex<Vec<String>>>,
}

impl Drop for Shared {
    fn drop(&mut self) {
        // SAFETY: every object created from this device holds an Arc<Shared>, so none is alive now;
        // the allocator is dropped before the device it allocates from, the device before the instance.
        unsafe {
            let _ = self.device.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            if let Some((loader, messenger)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

static VALIDATION_MESSAGES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Validation messages received by any device in this process (the CLI fails when it is not 0).
pub fn validation_message_count() -> usize {
    VALIDATION_MESSAGES.load(std::sync::atomic::Ordering::SeqCst)
}

/// Collects validation messages; each is a test failure.
unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    if severity.intersects(
        vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
            | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
    ) && !data.is_null()
        && !user.is_null()
    {
        // SAFETY: the loader passes a valid callback-data pointer for the duration of the call, and
        // `user` is the Box<Mutex<Vec<String>>> owned by Shared, which outlives the messenger.
        unsafe {
            let msg = if (*data).p_message.is_null() {
                "(no message)".to_string()
            } else {
                CStr::from_ptr((*data).p_message)
                    .to_string_lossy()
                    .into_owned()
            };
            VALIDATION_MESSAGES.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            let sink = &*(user as *const Mutex<Vec<String>>);
            if let Ok(mut v) = sink.lock() {
                v.push(msg);
            }
        }
    }
    vk::FALSE
}

fn vkerr(call: &'static str) -> impl FnOnce(vk::Result) -> Error {
    move |result| Error::Vk { call, result }
}

fn load_entry() -> Result<ash::Entry> {
    // SAFETY: loading the system Vulkan loader runs its initialisers; nothing else in the process
    // depends on a particular loader state.
    unsafe { ash::Entry::load() }.map_err(|e| Error::NoLoader(e.to_string()))
}

fn want_validation(entry: &ash::Entry) -> bool {
    let asked = std::env::var("VKBRDF_VALIDATION").is_ok_and(|v| v != "0" && !v.is_empty());
    asked && has_layer(entry, c"VK_LAYER_KHRONOS_validation")
}

fn has_layer(entry: &ash::Entry, name: &CStr) -> bool {
    // SAFETY: a plain enumeration call on a loaded entry.
    let layers = unsafe { entry.enumerate_instance_layer_properties() }.unwrap_or_default();
    layers
        .iter()
        .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == name))
}

/// Whether the validation layer is installed on this machine.
pub fn validation_layer_installed() -> bool {
    load_entry().is_ok_and(|e| has_layer(&e, c"VK_LAYER_KHRONOS_validation"))
}

fn create_instance(entry: &ash::Entry, validation: bool) -> Result<ash::Instance> {
    let app = vk::ApplicationInfo::default()
        .application_name(c"vkbrdf")
        .engine_name(c"vkbrdf")
        .api_version(vk::API_VERSION_1_2);
    let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
    // VkValidationFeaturesEXT (synchronisation validation) needs the layer's extension.
    let layer_exts = if validation {
        // SAFETY: plain enumeration on a loaded entry.
        unsafe {
            entry.enumerate_instance_extension_properties(Some(c"VK_LAYER_KHRONOS_validation"))
        }
        .unwrap_or_default()
    } else {
        Vec::new()
    };
    let has_features = layer_exts.iter().any(|e| {
        e.extension_name_as_c_str()
            .is_ok_and(|n| n == ash::ext::validation_features::NAME)
    });
    let mut exts = vec![ash::ext::debug_utils::NAME.as_ptr()];
    if has_features {
        exts.push(ash::ext::validation_features::NAME.as_ptr());
    }
    let sync = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&sync);
    let mut info = vk::InstanceCreateInfo::default().application_info(&app);
    if validation {
        info = info
            .enabled_layer_names(&layers)
            .enabled_extension_names(&exts);
        if has_features {
            info = info.push_next(&mut features);
        }
    }
    // SAFETY: every pointer in `info` refers to locals that outlive the call.
    unsafe { entry.create_instance(&info, None) }.map_err(|r| match r {
        vk::Result::ERROR_INCOMPATIBLE_DRIVER => Error::NoDevice(" (no driver)".into()),
        r => Error::Vk {
            call: "vkCreateInstance",
            result: r,
        },
    })
}

fn describe(instance: &ash::Instance, index: usize, pd: vk::PhysicalDevice) -> DeviceInfo {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default()
        .push_next(&mut driver)
        .push_next(&mut subgroup);
    // SAFETY: `pd` came from this instance; the chained structs outlive the call.
    unsafe { instance.get_physical_device_properties2(pd, &mut props2) };
    let p = props2.properties;
    // SAFETY: as above.
    let feats = unsafe { instance.get_physical_device_features(pd) };
    // SAFETY: as above.
    let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
    let ts = families
        .iter()
        .find(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE))
        .is_some_and(|f| f.timestamp_valid_bits > 0)
        && p.limits.timestamp_period > 0.0;
    let name = p
        .device_name_as_c_str()
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dname = driver
        .driver_name_as_c_str()
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dinfo = driver
        .driver_info_as_c_str()
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_default();
    DeviceInfo {
        index,
        name,
        kind: conv::device_kind(p.device_type),
        api_version: conv::version_string(p.api_version),
        driver: format!("{dname} {dinfo}").trim().to_string(),
        max_storage_buffer_range: u64::from(p.limits.max_storage_buffer_range),
        max_uniform_buffer_range: u64::from(p.limits.max_uniform_buffer_range),
        min_storage_buffer_offset_alignment: p.limits.min_storage_buffer_offset_alignment,
        max_per_stage_storage_buffers: p.limits.max_per_stage_descriptor_storage_buffers,
        max_workgroup_count_x: p.limits.max_compute_work_group_count[0],
        timestamp_period_ns: p.limits.timestamp_period,
        timestamps: ts,
        float64: feats.shader_float64 == vk::TRUE,
        int64: feats.shader_int64 == vk::TRUE,
        subgroup_size: subgroup.subgroup_size,
    }
}

/// Lists the Vulkan 1.2+ devices (the same list and indices `--device` uses).
pub fn list_devices() -> Result<Vec<DeviceInfo>> {
    let entry = load_entry()?;
    let instance = create_instance(&entry, false)?;
    // SAFETY: the instance is valid; it is destroyed below after the last use.
    let pds = unsafe { instance.enumerate_physical_devices() };
    let out = pds.map(|pds| {
        pds.iter()
            .enumerate()
            .map(|(i, &pd)| describe(&instance, i, pd))
            .collect::<Vec<_>>()
    });
    // SAFETY: nothing created from this instance is alive.
    unsafe { instance.destroy_instance(None) };
    out.map_err(vkerr("vkEnumeratePhysicalDevices"))
}

/// Where a buffer lives: written by the host or read back by it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BufferUse {
    /// Host writes, shader reads.
    Upload,
    /// Shader writes, host reads.
    Readback,
}

/// A storage buffer with its memory. Host-visible so it can be written and read in place.
pub struct Buffer {
    shared: Arc<Shared>,
    buffer: vk::Buffer,
    alloc: ManuallyDrop<Allocation>,
    size: u64,
}

impl Buffer {
    /// Size in bytes.
    pub fn size(&self) -> u64 {
        self.size
    }
    /// Copies `data` to the start of the buffer.
    pub fn write(&mut self, data: &[u8]) -> Result<()> {
        let dst = self
            .alloc
            .mapped_slice_mut()
            .ok_or_else(|| Error::invalid("buffer memory is not host-visible"))?;
        if data.len() > dst.len() {
            return Err(Error::invalid("upload larger than its buffer"));
        }
        dst[..data.len()].copy_from_slice(data);
        Ok(())
    }
    /// Sets every byte of the buffer to `byte`.
    pub fn fill(&mut self, byte: u8) -> Result<()> {
        self.alloc
            .mapped_slice_mut()
            .ok_or_else(|| Error::invalid("buffer memory is not host-visible"))?
            .fill(byte);
        Ok(())
    }
    /// The buffer's bytes, readable after the dispatch that wrote them finished.
    pub fn read(&self) -> Result<&[u8]> {
        let s = self
            .alloc
            .mapped_slice()
            .ok_or_else(|| Error::invalid("buffer memory is not host-visible"))?;
        Ok(&s[..self.size as usize])
    }
    /// The buffer's bytes, writable by the host between dispatches.
    pub fn read_mut(&mut self) -> Result<&mut [u8]> {
        let size = self.size as usize;
        let s = self
            .alloc
            .mapped_slice_mut()
            .ok_or_else(|| Error::invalid("buffer memory is not host-visible"))?;
        Ok(&mut s[..size])
    }
}

/// A binding of `range` bytes of a buffer from `offset`: a part of a buffer larger than the
/// device's binding range can be bound, one part per dispatch.
#[derive(Clone, Copy)]
pub struct Bind<'a> {
    /// The buffer.
    pub buffer: &'a Buffer,
    /// First byte (a multiple of the device's offset alignment for storage bindings).
    pub offset: u64,
    /// Bytes bound.
    pub range: u64,
}

impl<'a> From<&'a Buffer> for Bind<'a> {
    /// The whole buffer.
    fn from(buffer: &'a Buffer) -> Bind<'a> {
        Bind {
            buffer,
            offset: 0,
            range: buffer.size,
        }
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the buffer is idle (every dispatch waits on its fence before returning), and the
        // allocation is taken exactly once here.
        unsafe {
            let alloc = ManuallyDrop::take(&mut self.alloc);
            if let Ok(mut a) = self.shared.allocator.lock() {
                let _ = a.free(alloc);
            }
            self.shared.device.destroy_buffer(self.buffer, None);
        }
    }
}

/// A compute pipeline with its layout: `bindings` storage buffers at set 0 and a push-constant block.
pub struct Pipeline {
    shared: Arc<Shared>,
    module: vk::ShaderModule,
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    bindings: u32,
    /// Bit b set: binding b is a uniform buffer (else a storage buffer).
    uniform_mask: u32,
    push_size: u32,
}

/// How a shader reads one binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binding {
    /// A storage buffer (`buffer` block).
    Storage,
    /// A uniform buffer (`uniform` block): small read-only inputs, which llvmpipe loads without its
    /// per-lane storage-buffer loop.
    Uniform,
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        // SAFETY: no dispatch is in flight (dispatch waits), so the handles are unused; each is
        // destroyed once.
        unsafe {
            let d = &self.shared.device;
            d.destroy_pipeline(self.pipeline, None);
            d.destroy_pipeline_layout(self.layout, None);
            d.destroy_descriptor_set_layout(self.set_layout, None);
            d.destroy_shader_module(self.module, None);
        }
    }
}

/// An open device with a compute queue: creates buffers and pipelines and runs dispatches.
pub struct Gpu {
    info: DeviceInfo,
    queue: vk::Queue,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    queries: Option<vk::QueryPool>,
    validation: bool,
    pipeline_cache: vk::PipelineCache,
    identity: crate::cache::DeviceIdentity,
    // One command buffer and fence: dispatches from several threads take turns.
    submit: Mutex<()>,
    shared: Arc<Shared>,
}

impl Drop for Gpu {
    fn drop(&mut self) {
        // SAFETY: dispatch waits on its fence before returning, so the queue is idle; each handle
        // is destroyed once, before `shared` (which may own the device) is released.
        unsafe {
            let d = &self.shared.device;
            let _ = d.queue_wait_idle(self.queue);
            if self.pipeline_cache != vk::PipelineCache::null() {
                if let Ok(blob) = d.get_pipeline_cache_data(self.pipeline_cache) {
                    crate::cache::store_pipeline_cache(&self.identity, &blob);
                }
                d.destroy_pipeline_cache(self.pipeline_cache, None);
            }
            if let Some(q) = self.queries {
                d.destroy_query_pool(q, None);
            }
            d.destroy_fence(self.fence, None);
            d.destroy_command_pool(self.pool, None);
        }
    }
}

fn pick(infos: &[DeviceInfo], sel: &DeviceSelector) -> Result<usize> {
    let available = || {
        infos
            .iter()
            .map(|i| format!("{}: {}", i.index, i.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match sel {
        DeviceSelector::Auto => {
            let rank = |k: DeviceKind| match k {
                DeviceKind::Discrete => 0,
                DeviceKind::Integrated => 1,
                DeviceKind::Virtual => 2,
                DeviceKind::Cpu => 3,
                DeviceKind::Other => 4,
            };
            infos
                .iter()
                .min_by_key(|i| (rank(i.kind), i.index))
                .map(|i| i.index)
                .ok_or_else(|| Error::NoDevice(String::new()))
        }
        DeviceSelector::Index(i) if *i < infos.len() => Ok(*i),
        DeviceSelector::Index(i) => Err(Error::DeviceNotFound {
            wanted: i.to_string(),
            available: available(),
        }),
        DeviceSelector::Name(n) => infos
            .iter()
            .find(|i| i.name.to_lowercase().contains(&n.to_lowercase()))
            .map(|i| i.index)
            .ok_or_else(|| Error::DeviceNotFound {
                wanted: n.clone(),
                available: available(),
            }),
    }
}

impl Gpu {
    /// Opens the selected device. Validation is on when `VKBRDF_VALIDATION=1` and the layer exists.
    pub fn open(sel: &DeviceSelector) -> Result<Gpu> {
        Gpu::open_with(sel, false)
    }

    /// Opens the selected device, with the validation layer if `validation` (or `VKBRDF_VALIDATION=1`)
    /// and the layer is installed.
    pub fn open_with(sel: &DeviceSelector, validation: bool) -> Result<Gpu> {
        let entry = load_entry()?;
        let validation = (validation && has_layer(&entry, c"VK_LAYER_KHRONOS_validation"))
            || want_validation(&entry);
        let instance = create_instance(&entry, validation)?;
        let messages: Box<Mutex<Vec<String>>> = Box::default();
        // From here on, failures must destroy what was made: `Partial` does that on drop.
        struct Partial {
            instance: Option<ash::Instance>,
            debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
        }
        impl Drop for Partial {
            fn drop(&mut self) {
                // SAFETY: only reached on an error path, before any device was created.
                unsafe {
                    if let Some((l, m)) = self.debug.take() {
                        l.destroy_debug_utils_messenger(m, None);
                    }
                    if let Some(i) = self.instance.take() {
                        i.destroy_instance(None);
                    }
                }
            }
        }
        let mut partial = Partial {
            instance: Some(instance.clone()),
            debug: None,
        };
        if validation {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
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
                .user_data(&*messages as *const Mutex<Vec<String>> as *mut c_void);
            // SAFETY: `messages` is boxed and moved into Shared, which destroys the messenger first.
            let m = unsafe { loader.create_debug_utils_messenger(&info, None) }
                .map_err(vkerr("vkCreateDebugUtilsMessengerEXT"))?;
            partial.debug = Some((loader, m));
        }
        // SAFETY: valid instance.
        let pds = unsafe { instance.enumerate_physical_devices() }
            .map_err(vkerr("vkEnumeratePhysicalDevices"))?;
        let infos: Vec<DeviceInfo> = pds
            .iter()
            .enumerate()
            .map(|(i, &pd)| describe(&instance, i, pd))
            .filter(|d| conv::at_least_1_2(&d.api_version))
            .collect();
        if infos.is_empty() {
            return Err(Error::NoDevice(String::new()));
        }
        let index = pick(&infos, sel)?;
        let info = infos
            .iter()
            .find(|i| i.index == index)
            .cloned()
            .ok_or_else(|| Error::NoDevice(String::new()))?;
        let pd = pds[index];
        // SAFETY: pd belongs to this instance.
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let family = families
            .iter()
            .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE))
            .ok_or_else(|| Error::NoDevice(" (device has no compute queue)".into()))?
            as u32;
        let prio = [1.0f32];
        let qinfo = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(family)
            .queue_priorities(&prio)];
        // SAFETY: pd belongs to this instance.
        let feats = unsafe { instance.get_physical_device_features(pd) };
        let enabled = vk::PhysicalDeviceFeatures {
            shader_float64: feats.shader_float64,
            shader_int64: feats.shader_int64,
            ..Default::default()
        };
        let dinfo = vk::DeviceCreateInfo::default()
            .queue_create_infos(&qinfo)
            .enabled_features(&enabled);
        // SAFETY: all pointers in dinfo refer to locals alive for the call.
        let device =
            unsafe { instance.create_device(pd, &dinfo, None) }.map_err(vkerr("vkCreateDevice"))?;
        let allocator = match Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: pd,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        }) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: the device has no child objects yet.
                unsafe { device.destroy_device(None) };
                return Err(Error::Alloc {
                    what: "allocator",
                    bytes: 0,
                    msg: e.to_string(),
                });
            }
        };
        let shared = Arc::new(Shared {
            _entry: entry,
            instance,
            debug: partial.debug.take(),
            device,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            messages,
        });
        partial.instance = None; // owned by Shared now
        let d = &shared.device;
        // SAFETY: family index was validated above; queue 0 exists (we asked for one).
        let queue = unsafe { d.get_device_queue(family, 0) };
        let pinfo = vk::CommandPoolCreateInfo::default()
            .queue_family_index(family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device and create info.
        let pool =
            unsafe { d.create_command_pool(&pinfo, None) }.map_err(vkerr("vkCreateCommandPool"))?;
        let ainfo = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool was just created on this device.
        let cmd = match unsafe { d.allocate_command_buffers(&ainfo) } {
            Ok(v) => v[0],
            Err(r) => {
                // SAFETY: pool unused.
                unsafe { d.destroy_command_pool(pool, None) };
                return Err(Error::Vk {
                    call: "vkAllocateCommandBuffers",
                    result: r,
                });
            }
        };
        // SAFETY: valid device.
        let fence = match unsafe { d.create_fence(&vk::FenceCreateInfo::default(), None) } {
            Ok(f) => f,
            Err(r) => {
                // SAFETY: pool unused.
                unsafe { d.destroy_command_pool(pool, None) };
                return Err(Error::Vk {
                    call: "vkCreateFence",
                    result: r,
                });
            }
        };
        let queries = if info.timestamps {
            let qi = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::TIMESTAMP)
                .query_count(2);
            // SAFETY: valid device; timestamps are supported on this queue family.
            unsafe { d.create_query_pool(&qi, None) }.ok()
        } else {
            None
        };
        // SAFETY: pd belongs to this instance.
        let props = unsafe { shared.instance.get_physical_device_properties(pd) };
        let identity = crate::cache::DeviceIdentity {
            vendor_id: props.vendor_id,
            device_id: props.device_id,
            driver_version: props.driver_version,
            uuid: props.pipeline_cache_uuid,
        };
        let initial = crate::cache::load_pipeline_cache(&identity).unwrap_or_default();
        let pcinfo = vk::PipelineCacheCreateInfo::default().initial_data(&initial);
        // SAFETY: the initial data passed our header and Vulkan-header checks for this device; a
        // driver may still reject it, in which case we start empty.
        let pipeline_cache = unsafe { d.create_pipeline_cache(&pcinfo, None) }
            .or_else(|_| {
                // SAFETY: as above, without initial data.
                unsafe { d.create_pipeline_cache(&vk::PipelineCacheCreateInfo::default(), None) }
            })
            .unwrap_or(vk::PipelineCache::null());
        Ok(Gpu {
            info,
            queue,
            pipeline_cache,
            identity,
            pool,
            cmd,
            fence,
            queries,
            validation,
            submit: Mutex::new(()),
            shared,
        })
    }

    /// The device's description.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// Whether the validation layer is active on this device.
    pub fn validation_enabled(&self) -> bool {
        self.validation
    }

    /// Validation messages received so far (drained).
    pub fn take_validation_messages(&self) -> Vec<String> {
        self.shared
            .messages
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }

    /// Makes one deliberately invalid call (vkCreateBuffer with size 0, VUID-VkBufferCreateInfo-size-00912)
    /// and returns what the validation layer reported: proves that messages reach the tests.
    #[doc(hidden)]
    pub fn validation_self_test(&self) -> Vec<String> {
        let d = &self.shared.device;
        let info = vk::BufferCreateInfo::default()
            .size(0)
            .usage(vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: the call is invalid only in its size, which the layer reports before the driver
        // sees it; a buffer that does get created is destroyed at once and never bound.
        unsafe {
            if let Ok(b) = d.create_buffer(&info, None) {
                d.destroy_buffer(b, None);
            }
        }
        self.take_validation_messages()
    }

    /// A storage buffer holding `data` (host-written, shader-read).
    pub fn upload(&self, data: &[u8], what: &'static str) -> Result<Buffer> {
        let mut b = self.buffer(data.len() as u64, BufferUse::Upload, what)?;
        b.write(data)?;
        Ok(b)
    }

    /// A host-visible storage buffer of `size` bytes (at least 16).
    pub fn buffer(&self, size: u64, usage: BufferUse, what: &'static str) -> Result<Buffer> {
        let size = size.max(16);
        let d = &self.shared.device;
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info.
        let buffer = unsafe { d.create_buffer(&info, None) }.map_err(vkerr("vkCreateBuffer"))?;
        // SAFETY: the buffer was just created on this device.
        let requirements = unsafe { d.get_buffer_memory_requirements(buffer) };
        let location = match usage {
            BufferUse::Upload => MemoryLocation::CpuToGpu,
            BufferUse::Readback => MemoryLocation::GpuToCpu,
        };
        let alloc = if fault::hit(fault::Fault::Alloc) {
            Err(gpu_allocator::AllocationError::OutOfMemory)
        } else {
            self.shared
                .allocator
                .lock()
                .map_err(|_| Error::invalid("allocator lock poisoned"))?
                .allocate(&AllocationCreateDesc {
                    name: what,
                    requirements,
                    location,
                    linear: true,
                    allocation_scheme: AllocationScheme::GpuAllocatorManaged,
                })
        };
        let alloc = match alloc {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: the buffer has no memory bound and is unused.
                unsafe { d.destroy_buffer(buffer, None) };
                return Err(Error::Alloc {
                    what,
                    bytes: size,
                    msg: e.to_string(),
                });
            }
        };
        // SAFETY: the allocation satisfies the buffer's requirements and is bound once.
        if let Err(r) = unsafe { d.bind_buffer_memory(buffer, alloc.memory(), alloc.offset()) } {
            if let Ok(mut a) = self.shared.allocator.lock() {
                let _ = a.free(alloc);
            }
            // SAFETY: unused buffer.
            unsafe { d.destroy_buffer(buffer, None) };
            return Err(Error::Vk {
                call: "vkBindBufferMemory",
                result: r,
            });
        }
        Ok(Buffer {
            shared: self.shared.clone(),
            buffer,
            alloc: ManuallyDrop::new(alloc),
            size,
        })
    }

    /// Whether `b` was created on this device (a buffer of another device must never be bound).
    pub fn owns(&self, b: &Buffer) -> bool {
        Arc::ptr_eq(&self.shared, &b.shared)
    }

    /// A compute pipeline from SPIR-V words with `bindings` storage buffers and a push block.
    pub fn pipeline(&self, spirv: &[u32], bindings: u32, push_size: u32) -> Result<Pipeline> {
        let kinds = vec![Binding::Storage; bindings as usize];
        self.pipeline_with(spirv, &kinds, push_size)
    }

    /// A compute pipeline whose set-0 bindings are `kinds`, in order.
    pub fn pipeline_with(
        &self,
        spirv: &[u32],
        kinds: &[Binding],
        push_size: u32,
    ) -> Result<Pipeline> {
        let bindings = kinds.len() as u32;
        let uniform_mask = kinds
            .iter()
            .enumerate()
            .filter(|(_, k)| **k == Binding::Uniform)
            .fold(0u32, |m, (i, _)| m | (1 << i));
        let d = &self.shared.device;
        let minfo = vk::ShaderModuleCreateInfo::default().code(spirv);
        // SAFETY: `spirv` is a complete module produced by shaderc.
        let module = unsafe { d.create_shader_module(&minfo, None) }
            .map_err(vkerr("vkCreateShaderModule"))?;
        let binds: Vec<_> = (0..bindings)
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b)
                    .descriptor_type(descriptor_type(uniform_mask, b))
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let slinfo = vk::DescriptorSetLayoutCreateInfo::default().bindings(&binds);
        // Build the rest into a Pipeline as we go, so an error drops what exists.
        let mut p = Pipeline {
            shared: self.shared.clone(),
            module,
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
            bindings,
            uniform_mask,
            push_size,
        };
        // SAFETY: valid device; destroying null handles in Drop is allowed.
        p.set_layout = unsafe { d.create_descriptor_set_layout(&slinfo, None) }
            .map_err(vkerr("vkCreateDescriptorSetLayout"))?;
        let ranges = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .offset(0)
            .size(push_size.max(4))];
        let layouts = [p.set_layout];
        let linfo = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&layouts)
            .push_constant_ranges(&ranges);
        // SAFETY: as above.
        p.layout = unsafe { d.create_pipeline_layout(&linfo, None) }
            .map_err(vkerr("vkCreatePipelineLayout"))?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(p.module)
            .name(c"main");
        let cinfo = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(p.layout)];
        // SAFETY: module and layout are valid and match the shader's interface.
        p.pipeline = unsafe { d.create_compute_pipelines(self.pipeline_cache, &cinfo, None) }
            .map_err(|(_, r)| Error::Vk {
                call: "vkCreateComputePipelines",
                result: r,
            })?[0];
        Ok(p)
    }

    /// Records and runs one dispatch, waits for it, and returns the kernel time in seconds
    /// (from timestamps where the queue has them, else the wall time of submit + wait).
    pub fn dispatch(
        &self,
        p: &Pipeline,
        buffers: &[&Buffer],
        push: &[u8],
        groups: [u32; 3],
    ) -> Result<f64> {
        let binds: Vec<Bind<'_>> = buffers.iter().map(|&b| b.into()).collect();
        self.dispatch_bound(p, &binds, push, groups)
    }

    /// [`Gpu::dispatch`] with each binding a part of its buffer.
    pub fn dispatch_bound(
        &self,
        p: &Pipeline,
        binds: &[Bind<'_>],
        push: &[u8],
        groups: [u32; 3],
    ) -> Result<f64> {
        if binds.len() != p.bindings as usize || push.len() > p.push_size.max(4) as usize {
            return Err(Error::invalid(
                "dispatch does not match its pipeline layout",
            ));
        }
        for (i, b) in binds.iter().enumerate() {
            if !self.owns(b.buffer) {
                return Err(Error::invalid(format!(
                    "binding {i} is a buffer of another device"
                )));
            }
            let uniform =
                descriptor_type(p.uniform_mask, i as u32) == vk::DescriptorType::UNIFORM_BUFFER;
            let (kind, max) = if uniform {
                ("uniform", self.info.max_uniform_buffer_range)
            } else {
                ("storage", self.info.max_storage_buffer_range)
            };
            if b.range > max {
                return Err(Error::invalid(format!(
                    "{kind} binding {i} is {} bytes, over the device's range of {max}",
                    b.range
                )));
            }
            let align = self.info.min_storage_buffer_offset_alignment.max(1);
            if b.range == 0
                || b.offset
                    .checked_add(b.range)
                    .is_none_or(|e| e > b.buffer.size)
                || (!uniform && b.offset % align != 0)
                || (uniform && b.offset != 0)
            {
                return Err(Error::invalid(format!(
                    "{kind} binding {i}: bytes {}..+{} of a {}-byte buffer are not a valid binding",
                    b.offset, b.range, b.buffer.size
                )));
            }
        }
        let max = self.info.max_workgroup_count_x;
        if groups.iter().any(|&g| g == 0 || g > max) {
            return Err(Error::invalid(format!(
                "workgroup count {groups:?} outside the device limit 1..={max}"
            )));
        }
        let _turn = self
            .submit
            .lock()
            .map_err(|_| Error::invalid("a previous dispatch panicked"))?;
        let d = &self.shared.device;
        let uniforms = p.uniform_mask.count_ones();
        let sizes = [
            vk::DescriptorPoolSize::default()
                .ty(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count((p.bindings - uniforms).max(1)),
            vk::DescriptorPoolSize::default()
                .ty(vk::DescriptorType::UNIFORM_BUFFER)
                .descriptor_count(uniforms.max(1)),
        ];
        let dpinfo = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid device; the pool is destroyed at the end of this call, after the fence.
        let dpool = unsafe { d.create_descriptor_pool(&dpinfo, None) }
            .map_err(vkerr("vkCreateDescriptorPool"))?;
        struct PoolGuard<'a>(&'a ash::Device, vk::DescriptorPool);
        impl Drop for PoolGuard<'_> {
            fn drop(&mut self) {
                // SAFETY: the dispatch using its set finished (or never started).
                unsafe { self.0.destroy_descriptor_pool(self.1, None) };
            }
        }
        let _guard = PoolGuard(d, dpool);
        let layouts = [p.set_layout];
        let sinfo = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(dpool)
            .set_layouts(&layouts);
        // SAFETY: the pool has room for one set of this layout.
        let set = unsafe { d.allocate_descriptor_sets(&sinfo) }
            .map_err(vkerr("vkAllocateDescriptorSets"))?[0];
        let infos: Vec<[vk::DescriptorBufferInfo; 1]> = binds
            .iter()
            .map(|b| {
                [vk::DescriptorBufferInfo::default()
                    .buffer(b.buffer.buffer)
                    .offset(b.offset)
                    .range(b.range)]
            })
            .collect();
        let writes: Vec<_> = infos
            .iter()
            .enumerate()
            .map(|(i, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(i as u32)
                    .descriptor_type(descriptor_type(p.uniform_mask, i as u32))
                    .buffer_info(info)
            })
            .collect();
        let cmd = self.cmd;
        // SAFETY: the set and buffers are valid; the command buffer is idle (previous dispatch
        // waited on the fence) and is re-recorded from scratch; the fence is unsignalled.
        unsafe {
            d.update_descriptor_sets(&writes, &[]);
            d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .map_err(vkerr("vkResetCommandBuffer"))?;
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            d.begin_command_buffer(cmd, &begin)
                .map_err(vkerr("vkBeginCommandBuffer"))?;
            // Host writes to the inputs happen before submit, which makes them visible to the device.
            if let Some(q) = self.queries {
                d.cmd_reset_query_pool(cmd, q, 0, 2);
                d.cmd_write_timestamp(cmd, vk::PipelineStageFlags::TOP_OF_PIPE, q, 0);
            }
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, p.pipeline);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                p.layout,
                0,
                &[set],
                &[],
            );
            if !push.is_empty() {
                d.cmd_push_constants(cmd, p.layout, vk::ShaderStageFlags::COMPUTE, 0, push);
            }
            d.cmd_dispatch(cmd, groups[0], groups[1], groups[2]);
            if let Some(q) = self.queries {
                d.cmd_write_timestamp(cmd, vk::PipelineStageFlags::BOTTOM_OF_PIPE, q, 1);
            }
            // Make shader writes available to the host before the fence signals.
            let barrier = vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::SHADER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ);
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[barrier],
                &[],
                &[],
            );
            d.end_command_buffer(cmd)
                .map_err(vkerr("vkEndCommandBuffer"))?;
        }
        let cmds = [cmd];
        let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
        let t0 = std::time::Instant::now();
        // SAFETY: the command buffer is fully recorded; the fence is unsignalled and owned by us.
        unsafe {
            if fault::hit(fault::Fault::Submit) {
                return Err(Error::Vk {
                    call: "vkQueueSubmit",
                    result: vk::Result::ERROR_DEVICE_LOST,
                });
            }
            d.queue_submit(self.queue, &submit, self.fence)
                .map_err(vkerr("vkQueueSubmit"))?;
            let mut waited =
                d.wait_for_fences(&[self.fence], true, FENCE_TIMEOUT_S * 1_000_000_000);
            if fault::hit(fault::Fault::Fence) {
                waited = Err(vk::Result::TIMEOUT);
            } else if fault::hit(fault::Fault::Lost) {
                waited = Err(vk::Result::ERROR_DEVICE_LOST);
            }
            match waited {
                Ok(()) => {}
                Err(vk::Result::TIMEOUT) => {
                    // The device may still use the command buffer: wait it out before returning.
                    let _ = d.device_wait_idle();
                    let _ = d.reset_fences(&[self.fence]);
                    return Err(Error::Timeout(FENCE_TIMEOUT_S));
                }
                Err(r) => {
                    return Err(Error::Vk {
                        call: "vkWaitForFences",
                        result: r,
                    });
                }
            }
            d.reset_fences(&[self.fence])
                .map_err(vkerr("vkResetFences"))?;
        }
        let wall = t0.elapsed().as_secs_f64();
        if let Some(q) = self.queries {
            let mut ts = [0u64; 2];
            // SAFETY: both queries were written by the finished submission.
            let ok =
                unsafe { d.get_query_pool_results(q, 0, &mut ts, vk::QueryResultFlags::TYPE_64) };
            if ok.is_ok() && ts[1] >= ts[0] {
                return Ok((ts[1] - ts[0]) as f64
                    * f64::from(self.info.timestamp_period_ns)
                    * 1e-9);
            }
        }
        Ok(wall)
    }
}

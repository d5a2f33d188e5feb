//! The open device: instance, logical device, allocator and compute queue, owned together, and
//! what is made once per device (command buffer, fence, timestamp queries, pipeline cache).

use std::ffi::c_void;
use std::mem::ManuallyDrop;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::fault::FaultPlan;
use super::instance::{
    DeviceInfo, DeviceSelector, create_instance, debug_callback, describe, has_layer, load_entry,
    pick,
};
use super::pipeline_cache::{DeviceIdentity, PipelineCacheFile};
use super::{conv, vkerr};
use crate::error::{Error, Result, WarnFn};

/// Instance, device and allocator, shared by every object created from them.
pub(super) struct Shared {
    _entry: ash::Entry,
    pub(super) instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    pub(super) device: ash::Device,
    pub(super) allocator: ManuallyDrop<Mutex<Allocator>>,
    /// VK_EXT_external_memory_host's functions, where the device has it enabled.
    pub(super) host_memory: Option<ash::ext::external_memory_host::Device>,
    messages: Box<Mutex<Vec<String>>>,
    /// Set when a submission ran past the fence timeout: the device may still be executing it
    /// (a shader loop that never ends), so nothing is waited on or destroyed any more; the
    /// handles are left to the process's exit.
    pub(super) abandoned: std::sync::atomic::AtomicBool,
}

impl Shared {
    /// Whether the device was abandoned after a timeout.
    pub(super) fn is_abandoned(&self) -> bool {
        self.abandoned.load(std::sync::atomic::Ordering::Acquire)
    }
}

/// Devices this process holds open: each [`Gpu`] and every buffer made from it keep theirs.
static OPEN_DEVICES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// How many Vulkan devices this process holds open now (an abandoned one counts as released): a
/// caller checks that closing an evaluator released its device.
pub fn open_devices() -> usize {
    OPEN_DEVICES.load(std::sync::atomic::Ordering::Acquire)
}

impl Drop for Shared {
    fn drop(&mut self) {
        OPEN_DEVICES.fetch_sub(1, std::sync::atomic::Ordering::AcqRel);
        if self.is_abandoned() {
            return;
        }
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

/// An open device with a compute queue: creates buffers and pipelines and runs dispatches.
pub struct Gpu {
    pub(super) info: DeviceInfo,
    pub(super) queue: vk::Queue,
    pool: vk::CommandPool,
    pub(super) cmd: vk::CommandBuffer,
    pub(super) fence: vk::Fence,
    pub(super) queries: Option<vk::QueryPool>,
    validation: bool,
    pub(super) pipeline_cache: vk::PipelineCache,
    cache_file: Option<PipelineCacheFile>,
    pub(super) faults: FaultPlan,
    // One command buffer and fence: dispatches from several threads take turns.
    pub(super) submit: Mutex<()>,
    pub(super) shared: Arc<Shared>,
    pub(super) fence_timeout_s: u64,
    pub(super) cancel: Option<Arc<std::sync::atomic::AtomicBool>>,
}

/// How a device is opened.
#[derive(Clone, Default)]
pub struct GpuOptions {
    /// Turn on the Khronos validation layer (with synchronisation validation) when it is installed.
    pub validation: bool,
    /// The folder of the driver's pipeline-cache file; `None` keeps no file.
    pub cache_dir: Option<PathBuf>,
    /// Faults to inject (tests).
    pub faults: FaultPlan,
    /// Where warnings go (a stale cache file, say).
    pub on_warning: Option<WarnFn>,
    /// Seconds a submission may run before it is abandoned ([`super::FENCE_TIMEOUT_S`] when 0).
    pub fence_timeout_s: u64,
    /// When set, every later submission fails with [`crate::Error::Cancelled`] instead of running
    /// (a caller's interrupt); the one in flight finishes first.
    pub cancel: Option<Arc<std::sync::atomic::AtomicBool>>,
}

impl Drop for Gpu {
    fn drop(&mut self) {
        if self.shared.is_abandoned() {
            return;
        }
        // SAFETY: dispatch waits on its fence before returning, so the queue is idle; each handle
        // is destroyed once, before `shared` (which may own the device) is released.
        unsafe {
            let d = &self.shared.device;
            let _ = d.queue_wait_idle(self.queue);
            if self.pipeline_cache != vk::PipelineCache::null() {
                if let (Ok(blob), Some(f)) = (
                    d.get_pipeline_cache_data(self.pipeline_cache),
                    &self.cache_file,
                ) {
                    f.store(&blob);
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

impl Gpu {
    /// Opens the selected device.
    pub fn open(sel: &DeviceSelector, opts: &GpuOptions) -> Result<Gpu> {
        let entry = load_entry()?;
        let validation = opts.validation && has_layer(&entry, c"VK_LAYER_KHRONOS_validation");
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
        let exts = [ash::ext::external_memory_host::NAME.as_ptr()];
        let n_exts = usize::from(info.host_import_alignment.is_some());
        let dinfo = vk::DeviceCreateInfo::default()
            .queue_create_infos(&qinfo)
            .enabled_features(&enabled)
            .enabled_extension_names(&exts[..n_exts]);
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
        let host_memory = info
            .host_import_alignment
            .map(|_| ash::ext::external_memory_host::Device::new(&instance, &device));
        let shared = Arc::new(Shared {
            _entry: entry,
            instance,
            debug: partial.debug.take(),
            device,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            host_memory,
            messages,
            abandoned: std::sync::atomic::AtomicBool::new(false),
        });
        OPEN_DEVICES.fetch_add(1, std::sync::atomic::Ordering::AcqRel);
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
        let identity = DeviceIdentity {
            vendor_id: props.vendor_id,
            device_id: props.device_id,
            driver_version: props.driver_version,
            uuid: props.pipeline_cache_uuid,
        };
        let cache_file = opts
            .cache_dir
            .as_deref()
            .and_then(|dir| PipelineCacheFile::new(dir, identity, opts.on_warning.clone()));
        let initial = cache_file
            .as_ref()
            .and_then(PipelineCacheFile::load)
            .unwrap_or_default();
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
            cache_file,
            faults: opts.faults.clone(),
            pool,
            cmd,
            fence,
            queries,
            validation,
            submit: Mutex::new(()),
            shared,
            fence_timeout_s: if opts.fence_timeout_s == 0 {
                super::FENCE_TIMEOUT_S
            } else {
                opts.fence_timeout_s
            },
            cancel: opts.cancel.clone(),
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
}

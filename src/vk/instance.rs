//! The instance and the devices it finds: loading the loader, the validation layer and its
//! messages, describing and choosing a physical device.

use std::ffi::{CStr, c_void};
use std::sync::Mutex;

use ash::vk;

use super::conv::{self, DeviceKind};
use super::vkerr;
use crate::error::{Error, Result};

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
    /// With VK_EXT_external_memory_host: the alignment of host memory the device can read where
    /// it lies (`minImportedHostPointerAlignment`), enabled on the device when it is listed.
    pub host_import_alignment: Option<u64>,
}

static VALIDATION_MESSAGES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Validation messages received by any device in this process (the CLI fails when it is not 0).
pub fn validation_message_count() -> usize {
    VALIDATION_MESSAGES.load(std::sync::atomic::Ordering::SeqCst)
}

/// Collects validation messages; each is a test failure.
pub(super) unsafe extern "system" fn debug_callback(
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

pub(super) fn load_entry() -> Result<ash::Entry> {
    // SAFETY: loading the system Vulkan loader runs its initialisers; nothing else in the process
    // depends on a particular loader state.
    unsafe { ash::Entry::load() }.map_err(|e| Error::NoLoader(e.to_string()))
}

pub(super) fn has_layer(entry: &ash::Entry, name: &CStr) -> bool {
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

pub(super) fn create_instance(entry: &ash::Entry, validation: bool) -> Result<ash::Instance> {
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

pub(super) fn describe(
    instance: &ash::Instance,
    index: usize,
    pd: vk::PhysicalDevice,
) -> DeviceInfo {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
    let mut host = vk::PhysicalDeviceExternalMemoryHostPropertiesEXT::default();
    // SAFETY: `pd` came from this instance.
    let host_import = unsafe { instance.enumerate_device_extension_properties(pd) }
        .unwrap_or_default()
        .iter()
        .any(|e| e.extension_name_as_c_str() == Ok(ash::ext::external_memory_host::NAME));
    let mut props2 = vk::PhysicalDeviceProperties2::default()
        .push_next(&mut driver)
        .push_next(&mut subgroup);
    if host_import {
        props2 = props2.push_next(&mut host);
    }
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
        host_import_alignment: (host_import && host.min_imported_host_pointer_alignment > 0)
            .then_some(host.min_imported_host_pointer_alignment),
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

pub(super) fn pick(infos: &[DeviceInfo], sel: &DeviceSelector) -> Result<usize> {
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

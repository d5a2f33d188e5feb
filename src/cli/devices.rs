//! `vkbrdf devices`: the Vulkan devices and their limits.

use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Args;

/// List Vulkan devices.
#[derive(Args, Debug)]
pub struct DevicesArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(a: &DevicesArgs) -> Result<ExitCode> {
    let list = vkbrdf::vk::list_devices()?;
    if a.json {
        say!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(ExitCode::SUCCESS);
    }
    if list.is_empty() {
        bail!(
            "no Vulkan device found; install a driver (for a CPU device: `apt-get install mesa-vulkan-drivers`)"
        );
    }
    for d in &list {
        say!(
            "{}: {} ({}, Vulkan {}, {}) maxStorageBufferRange {} MiB, maxWorkGroupCount.x {}, timestamps {}, f64 {}, subgroup {}",
            d.index,
            d.name,
            d.kind,
            d.api_version,
            d.driver,
            d.max_storage_buffer_range >> 20,
            d.max_workgroup_count_x,
            if d.timestamps {
                format!("{} ns/tick", d.timestamp_period_ns)
            } else {
                "no".into()
            },
            d.float64,
            d.subgroup_size
        );
    }
    Ok(ExitCode::SUCCESS)
}

//! `orient info [--json]`: the Vulkan devices, their limits, the chosen one.

use super::{json, Args, Failure};
use orient::{Backend, DeviceInfo, Engine};

fn device_json(d: &DeviceInfo) -> String {
    format!(
        "{{\"index\":{},\"name\":{},\"kind\":{},\"api_version\":{},\"driver\":{},\"shader_f64\":{},\"shader_int64\":{},\"subgroup_ballot\":{},\"subgroup_size\":{},\"buffer_device_address\":{},\
         \"max_storage_buffer_range\":{},\"max_workgroup_count\":[{},{},{}],\"max_workgroup_invocations\":{},\
         \"max_push_constants_size\":{},\"timestamp_period_ns\":{},\"heaps\":[{}]}}",
        d.index,
        json::string(&d.name),
        json::string(d.kind.name()),
        json::string(&d.api_version),
        json::string(&d.driver),
        d.shader_f64,
        d.shader_int64,
        d.subgroup_ballot,
        d.subgroup_size,
        d.buffer_device_address,
        d.max_storage_buffer_range,
        d.max_workgroup_count[0],
        d.max_workgroup_count[1],
        d.max_workgroup_count[2],
        d.max_workgroup_invocations,
        d.max_push_constants_size,
        json::number(f64::from(d.timestamp_period_ns)),
        d.heaps.iter().map(|h| h.to_string()).collect::<Vec<_>>().join(",")
    )
}

pub const HELP: &str = "\
orient info: the Vulkan devices, their limits and features, and the one a GPU
engine chooses (ORIENT_DEVICE: an index in this list or a name substring)

usage: orient info [--json]
  --json         one JSON object: {\"version\", \"devices\":[...], \"chosen\": the
                 chosen device's index or null, \"error\": why none, or null}
example: orient info
";

pub fn run(mut args: Args) -> Result<(), Failure> {
    let as_json = args.flag("--json");
    args.finish()?;
    let devices = orient::devices();
    // The device a GPU engine would choose (honours ORIENT_DEVICE).
    let chosen = Engine::new(Backend::Gpu);
    let chosen_index = chosen
        .as_ref()
        .ok()
        .and_then(|e| e.device().map(|d| d.index));
    if as_json {
        let list = match &devices {
            Ok(ds) => ds.iter().map(device_json).collect::<Vec<_>>().join(","),
            Err(_) => String::new(),
        };
        let error = match (&devices, &chosen) {
            (Err(e), _) | (Ok(_), Err(e)) => json::string(&e.to_string()),
            _ => "null".into(),
        };
        println!(
            "{{\"version\":{},\"devices\":[{list}],\"chosen\":{},\"error\":{error}}}",
            json::string(env!("CARGO_PKG_VERSION")),
            chosen_index.map_or("null".into(), |i| i.to_string())
        );
        return Ok(());
    }
    match &devices {
        Err(e) => println!("no Vulkan devices: {e}"),
        Ok(ds) if ds.is_empty() => println!("the Vulkan loader reports no devices"),
        Ok(ds) => {
            for d in ds {
                let mark = if Some(d.index) == chosen_index {
                    "*"
                } else {
                    " "
                };
                println!(
                    "{mark} [{}] {} ({}, Vulkan {})",
                    d.index,
                    d.name,
                    d.kind.name(),
                    d.api_version
                );
                println!("      driver: {}", d.driver);
                println!(
                    "      shaderFloat64: {}  shaderInt64: {}  subgroup ballot: {} (size {})  buffer device address: {}  maxStorageBufferRange: {} MiB  maxComputeWorkGroupCount: {:?}",
                    if d.shader_f64 { "yes" } else { "no" },
                    if d.shader_int64 { "yes" } else { "no" },
                    if d.subgroup_ballot { "yes" } else { "no" },
                    d.subgroup_size,
                    if d.buffer_device_address { "yes" } else { "no" },
                    d.max_storage_buffer_range >> 20,
                    d.max_workgroup_count
                );
                println!(
                    "      maxComputeWorkGroupInvocations: {}  push constants: {} B  timestamp period: {} ns",
                    d.max_workgroup_invocations, d.max_push_constants_size, d.timestamp_period_ns
                );
                let heaps: Vec<String> =
                    d.heaps.iter().map(|h| format!("{} MiB", h >> 20)).collect();
                println!("      heaps: {}", heaps.join(", "));
            }
        }
    }
    match chosen {
        Ok(e) => {
            if let Some(d) = e.device() {
                println!(
                    "chosen: [{}] {} (set ORIENT_DEVICE to override)",
                    d.index, d.name
                );
            }
        }
        Err(e) => println!("no usable device: {e}"),
    }
    Ok(())
}

//! `orient shaders --format spirv|wgsl|msl|hlsl -o DIR`: every kernel,
//! translated by naga, plus `kernels.json` describing the interfaces.

use super::{Args, Failure};
use orient::export::{description_json, export, ShaderFormat};

pub const HELP: &str = "\
orient shaders: write every kernel as SPIR-V, WGSL, MSL or HLSL, with kernels.json
describing each one's bindings, push constants and workgroup size

usage: orient shaders --format spirv|wgsl|msl|hlsl -o DIR [--force]
example: orient shaders --format wgsl -o shaders-wgsl
";

pub fn run(mut args: Args) -> Result<(), Failure> {
    let format = args
        .value("--format")?
        .ok_or_else(|| Failure::usage("missing --format (spirv, wgsl, msl or hlsl)"))?;
    let format = ShaderFormat::parse(&format).ok_or_else(|| {
        Failure::usage(format!(
            "--format expects spirv, wgsl, msl or hlsl, got {format:?}"
        ))
    })?;
    let dir = args
        .value("-o")?
        .ok_or_else(|| Failure::usage("missing -o DIR"))?;
    let force = args.flag("--force");
    let quiet = args.flag("--quiet");
    args.finish()?;
    let dir = std::path::PathBuf::from(dir);
    if dir.exists() && !dir.is_dir() {
        return Err(Failure::usage(format!(
            "-o {}: not a folder (shaders writes one file per kernel into a folder)",
            dir.display()
        )));
    }
    let (shaders, skipped) = export(format);
    let mut files: Vec<(String, Vec<u8>)> = shaders
        .iter()
        .map(|s| (s.file_name(format), s.bytes()))
        .collect();
    files.push(("kernels.json".into(), description_json(format).into_bytes()));
    if !force {
        if let Some((name, _)) = files.iter().find(|(n, _)| dir.join(n).exists()) {
            return Err(Failure::usage(format!(
                "{} exists; pass --force to replace it",
                dir.join(name).display()
            )));
        }
    }
    std::fs::create_dir_all(&dir)
        .map_err(|e| Failure::runtime(format!("cannot create {}: {e}", dir.display())))?;
    for (name, bytes) in &files {
        let target = dir.join(name);
        super::io::Output::check(&target.to_string_lossy(), &[], true)?.write_bytes(bytes)?;
    }
    if !quiet {
        eprintln!(
            "orient: wrote {} shaders and kernels.json to {}",
            shaders.len(),
            dir.display()
        );
        for s in &skipped {
            eprintln!(
                "orient: not exported: {} {}: {}",
                s.kernel.spec().name,
                s.precision,
                s.reason
            );
        }
    }
    Ok(())
}

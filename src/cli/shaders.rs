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
    check_folder(&dir)?;
    let (shaders, skipped) = export(format);
    let mut files: Vec<(String, Vec<u8>)> = shaders
        .iter()
        .map(|s| (s.file_name(format), s.bytes()))
        .collect();
    files.push(("kernels.json".into(), description_json(format).into_bytes()));
    if !dir.is_dir() {
        std::fs::create_dir_all(&dir)
            .map_err(|e| Failure::runtime(format!("cannot create {}: {e}", dir.display())))?;
    }
    // Every file is checked before any is written: a name in the way fails
    // the command with nothing written (a folder just made holds none).
    let outputs = files
        .iter()
        .map(|(name, _)| super::io::Output::check(&dir.join(name).to_string_lossy(), &[], force))
        .collect::<Result<Vec<_>, _>>()?;
    for (output, (_, bytes)) in outputs.iter().zip(&files) {
        output.write_bytes(bytes)?;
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

/// Refuses (exit 2, before any work) an `-o` that cannot be the folder of
/// the files: stdout, an existing non-folder, a symbolic link to nothing,
/// and a folder to make inside a file.
fn check_folder(dir: &std::path::Path) -> Result<(), Failure> {
    let shown = dir.display();
    if dir.as_os_str() == "-" {
        return Err(Failure::usage(
            "-o -: shaders writes a folder of files, not stdout; name a folder",
        ));
    }
    if std::fs::symlink_metadata(dir).is_ok() {
        return match std::fs::metadata(dir) {
            Err(_) => Err(Failure::usage(format!(
                "-o {shown} is a symbolic link to nothing; remove it, or name a folder"
            ))),
            Ok(m) if !m.is_dir() => Err(Failure::usage(format!(
                "-o {shown}: not a folder (shaders writes one file per kernel into a folder)"
            ))),
            Ok(_) => Ok(()),
        };
    }
    // A folder to make: the nearest part of its path that exists must be
    // a folder.
    match dir
        .ancestors()
        .skip(1)
        .filter(|a| !a.as_os_str().is_empty())
        .find(|a| std::fs::symlink_metadata(a).is_ok())
    {
        Some(a) if !a.is_dir() => Err(Failure::usage(format!(
            "-o {shown}: {} is not a folder",
            a.display()
        ))),
        _ => Ok(()),
    }
}

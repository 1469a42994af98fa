//! Shader export: every kernel's WGSL passes naga's WGSL front end and
//! validator; the CLI writes the files and a description that matches.
#![cfg(feature = "gpu")]

use orient::export::{description_json, export, ShaderFormat};
use orient::Kernel;

#[test]
fn exported_wgsl_validates() {
    let (shaders, skipped) = export(ShaderFormat::Wgsl);
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!(
        shaders.len(),
        (Kernel::ALL.len() + Kernel::WITH_TABLES.len()) * 2
    );
    for s in &shaders {
        let orient::export::ShaderCode::Text(text) = s.code else {
            panic!("WGSL is text")
        };
        let module = naga::front::wgsl::parse_str(text).unwrap_or_else(|e| {
            panic!(
                "{}: {}",
                s.file_name(ShaderFormat::Wgsl),
                e.emit_to_string(text)
            )
        });
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {e:?}", s.file_name(ShaderFormat::Wgsl)));
        assert_eq!(module.entry_points[0].workgroup_size, [256, 1, 1]);
    }
}

#[test]
fn msl_skips_f64_with_a_reason_and_hlsl_has_all() {
    let (msl, skipped) = export(ShaderFormat::Msl);
    assert_eq!(msl.len(), Kernel::ALL.len() + Kernel::WITH_TABLES.len());
    assert!(skipped
        .iter()
        .all(|s| s.precision == "f64" && s.reason.contains("64-bit")));
    let (hlsl, skipped) = export(ShaderFormat::Hlsl);
    assert!(
        skipped.is_empty() && hlsl.len() == (Kernel::ALL.len() + Kernel::WITH_TABLES.len()) * 2
    );
    // The entry point's system-value semantics are distinct: naga gives
    // built-ins it has no HLSL semantic for (gl_NumWorkGroups without a
    // special-constants binding) another one's, which DXC refuses.
    for s in &hlsl {
        let orient::export::ShaderCode::Text(text) = s.code else {
            panic!("HLSL is text")
        };
        let name = s.file_name(ShaderFormat::Hlsl);
        let main = text
            .lines()
            .find(|l| l.starts_with("void main("))
            .unwrap_or_else(|| panic!("{name}: no entry point"));
        // The arguments, or the members of the input struct naga made.
        let inputs = if main.contains("ComputeInput_main ") {
            let at = text.find("struct ComputeInput_main {").expect(&name);
            let end = at + text[at..].find("};").expect(&name);
            text[at..end].to_string()
        } else {
            main.to_string()
        };
        let semantics: Vec<&str> = inputs
            .split(':')
            .skip(1)
            .map(|p| p.trim_start().split([',', ')', ';']).next().unwrap().trim())
            .collect();
        assert!(!semantics.is_empty(), "{name}: {inputs}");
        let mut unique = semantics.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), semantics.len(), "{name}: {inputs}");
    }
    // MSL: every binding at buffer(k), the push constants at the slot
    // after them, no fake bindings, and the entry point kernels.json names.
    let json = description_json(ShaderFormat::Msl);
    for s in &msl {
        let orient::export::ShaderCode::Text(text) = s.code else {
            panic!("MSL is text")
        };
        let name = s.file_name(ShaderFormat::Msl);
        let spec = s.kernel.spec();
        let slots = spec.inputs.len() + spec.outputs.len() + 1 + spec.tables.len();
        assert!(!text.contains("fake"), "{name}: fake bindings");
        let entry = ShaderFormat::Msl.entry_point();
        assert!(
            text.contains(&format!("kernel void {entry}(")),
            "{name}: no entry point {entry}"
        );
        for k in 0..=slots {
            assert!(
                text.contains(&format!("[[buffer({k})]]")),
                "{name}: nothing at buffer({k})"
            );
        }
        let desc = format!("\"name\":\"{}\"", spec.name);
        let rest = &json[json.find(&desc).unwrap()..];
        let rest = &rest[..rest.find("\"files\"").unwrap()];
        assert!(
            rest.contains(&format!(
                "\"msl_buffer\":{slots}}},\"msl_sizes_buffer\":{}",
                slots + 1
            )) && rest.contains("\"entry_point\":\"main_\""),
            "{name}: {rest:.400}"
        );
    }
    assert!(json.contains("\"not_exported\":[{"));
    // Table bindings are described as the others are.
    assert!(json.contains("\"role\":\"table\",\"element\":\"quat_xyzw\",\"scalars\":4"));
    assert!(json.contains("\"role\":\"table\",\"element\":\"u32\",\"scalars\":1"));
    assert!(!json.contains("Elem("), "{json:.400}");
    // Users of the exported shaders size their dispatch from this.
    for k in Kernel::ALL.iter().chain(Kernel::WITH_TABLES) {
        let name = format!("{{\"name\":\"{}\"", k.spec().name);
        let at = json
            .find(&name)
            .unwrap_or_else(|| panic!("{name} in kernels.json"));
        let rest = &json[at..];
        let field = format!(
            "\"elems_per_invocation\":{},\"packed_words\":{},\"subgroups\":{}",
            k.elems_per_invocation(),
            k.packed(),
            k.uses_subgroups()
        );
        assert!(
            rest[..rest.find("\"files\"").unwrap()].contains(&field),
            "{name}"
        );
    }
    assert_eq!(Kernel::Rotate.elems_per_invocation(), 8);
    // Only the keyframe-sampling kernels broadcast within a subgroup, and
    // they read `first` from the push constants.
    for &k in Kernel::ALL.iter().chain(Kernel::WITH_TABLES) {
        assert_eq!(
            k.uses_subgroups(),
            !k.spec().tables.is_empty(),
            "{}",
            k.spec().name
        );
    }
    assert!(json.contains("\"fields\":[\"count\",\"bcast\",\"flags\",\"first\"]"));
}

#[test]
fn cli_writes_every_shader_and_the_description() {
    let dir = std::env::temp_dir().join(format!("orient-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_orient"))
            .args(["shaders", "--format", "spirv", "-o"])
            .arg(&dir)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let spv = std::fs::read(dir.join("rotate.f32.spv")).unwrap();
    assert_eq!(&spv[..4], &0x0723_0203u32.to_le_bytes(), "SPIR-V magic");
    let json = std::fs::read_to_string(dir.join("kernels.json")).unwrap();
    for k in Kernel::ALL.iter().chain(Kernel::WITH_TABLES) {
        assert!(json.contains(&format!("\"name\":\"{}\"", k.spec().name)));
    }
    assert_eq!(
        run(&[]).status.code(),
        Some(2),
        "existing files need --force"
    );
    assert!(run(&["--force"]).status.success());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `-o` that cannot hold the files, and a file name in the way, are exit 2
/// before anything is written: no shader is left behind.
#[test]
fn cli_refuses_before_writing_any_shader() {
    let base = std::env::temp_dir().join(format!("orient-export-refused-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    let run = |dir: &std::path::Path, extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_orient"))
            .args(["shaders", "--format", "wgsl", "-o"])
            .arg(dir)
            .args(extra)
            .output()
            .unwrap()
    };
    let entries = |dir: &std::path::Path| std::fs::read_dir(dir).unwrap().count();
    let refused = |o: &std::process::Output, says: &str| {
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(says), "expected {says:?} in: {err}");
    };
    #[cfg(unix)]
    {
        // kernels.json a link to nothing, in a folder otherwise empty.
        let d1 = base.join("d1");
        std::fs::create_dir(&d1).unwrap();
        std::os::unix::fs::symlink(base.join("nothere"), d1.join("kernels.json")).unwrap();
        refused(&run(&d1, &[]), "symbolic link to nothing");
        assert_eq!(entries(&d1), 1, "nothing written beside the link");
        // -o itself a link to nothing.
        let dl = base.join("dl");
        std::os::unix::fs::symlink(base.join("nowhere"), &dl).unwrap();
        refused(&run(&dl, &[]), "symbolic link to nothing");
    }
    // kernels.json a folder, even with --force.
    let d2 = base.join("d2");
    std::fs::create_dir_all(d2.join("kernels.json")).unwrap();
    refused(&run(&d2, &["--force"]), "is a directory");
    assert_eq!(entries(&d2), 1, "nothing written beside the folder");
    // A folder to make inside a file.
    std::fs::write(base.join("f"), b"x").unwrap();
    refused(&run(&base.join("f").join("sub"), &[]), "is not a folder");
    // stdout.
    refused(&run(std::path::Path::new("-"), &[]), "not stdout");
    assert!(!std::path::Path::new("-").exists());
    let _ = std::fs::remove_dir_all(&base);
}

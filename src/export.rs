//! Every kernel as SPIR-V, or translated by naga to WGSL, MSL or HLSL, with
//! a machine-readable description of its interface, for renderers that use
//! wgpu, Metal or D3D (`orient shaders` writes them to a directory).
//!
//! The translations are made at build time by build.rs from the validated
//! SPIR-V; a kernel naga cannot translate (e.g. f64 for Metal) is listed
//! with the reason instead.
//!
//! Interface of every kernel: storage buffers at set 0, bindings 0.. (the
//! inputs, then the outputs, then a `u32` status buffer), elements packed
//! (a point is 3 scalars, a quaternion 4 as x,y,z,w, a matrix 9 row-major);
//! a 16-byte push-constant block `{ count, bcast, flags, first }` (u32
//! each: elements in this dispatch, a bit per broadcast input, kernel
//! options, and the index of the dispatch's first element in the whole job:
//! 0 when one dispatch covers it, which the keyframe-sampling kernels use
//! to place each sample in its track), which HLSL receives as a constant
//! buffer at `b0, space1`. MSL takes binding k at `[[buffer(k)]]`, the push
//! constants in the buffer after the last binding (`msl_buffer`) and
//! naga's array of the buffers' sizes in the one after that
//! (`msl_sizes_buffer`). The entry point is `main`, in MSL `main_`
//! (`entry_point`); workgroups of `workgroup_size`, each invocation
//! handling `elems_per_invocation` elements (8, the keyframe-sampling
//! kernels 16). The packed kernels
//! (`"packed_words": true`) read and write their 3-vector and matrix
//! bindings as 4-scalar words (4 points in 3 words, 4 matrices in 9) and
//! their status as 4-word vectors, so each binding's range is rounded up
//! to a whole 4-scalar word. Dispatch
//! `count.div_ceil(workgroup_size * elems_per_invocation)` workgroups. A
//! kernel whose description says `"subgroups": true` (the
//! keyframe-sampling ones) uses subgroup broadcasts: wgpu's `SUBGROUP`
//! feature, Metal's SIMD-group functions, HLSL's wave intrinsics, Vulkan's
//! subgroup ballot.
//!
//! ```
//! use orient::export::{export, ShaderFormat};
//! let (shaders, skipped) = export(ShaderFormat::Wgsl);
//! assert!(shaders.iter().any(|s| s.kernel == orient::Kernel::Rotate));
//! assert!(skipped.is_empty());
//! ```

use crate::kernel::{Column, Elem, Kernel};

/// A shader language to export to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShaderFormat {
    /// SPIR-V words as compiled by glslang (`.spv`).
    Spirv,
    /// WGSL (`.wgsl`), for wgpu and browsers.
    Wgsl,
    /// Metal Shading Language 2.1 (`.metal`); f32 only.
    Msl,
    /// HLSL shader model 6.0 (`.hlsl`).
    Hlsl,
}

impl ShaderFormat {
    /// Parses `spirv`, `wgsl`, `msl` or `hlsl`.
    pub fn parse(s: &str) -> Option<ShaderFormat> {
        match s {
            "spirv" | "spv" => Some(ShaderFormat::Spirv),
            "wgsl" => Some(ShaderFormat::Wgsl),
            "msl" | "metal" => Some(ShaderFormat::Msl),
            "hlsl" => Some(ShaderFormat::Hlsl),
            _ => None,
        }
    }

    /// The entry point's name in this format's files: `main`, which naga's
    /// Metal back end renames `main_` (a C++ program's `main` is reserved).
    pub fn entry_point(self) -> &'static str {
        match self {
            ShaderFormat::Msl => "main_",
            _ => "main",
        }
    }

    /// The file extension used for this format.
    pub fn extension(self) -> &'static str {
        match self {
            ShaderFormat::Spirv => "spv",
            ShaderFormat::Wgsl => "wgsl",
            ShaderFormat::Msl => "metal",
            ShaderFormat::Hlsl => "hlsl",
        }
    }
}

/// The code of one exported shader.
#[derive(Debug, Clone, Copy)]
pub enum ShaderCode {
    /// SPIR-V words.
    Spirv(&'static [u32]),
    /// Source text.
    Text(&'static str),
}

/// One kernel in one precision and format.
#[derive(Debug, Clone, Copy)]
pub struct ExportedShader {
    /// The kernel.
    pub kernel: Kernel,
    /// `"f32"` or `"f64"`.
    pub precision: &'static str,
    /// The code.
    pub code: ShaderCode,
}

impl ExportedShader {
    /// The file name `orient shaders` writes it to, e.g. `rotate.f32.wgsl`.
    pub fn file_name(&self, format: ShaderFormat) -> String {
        format!(
            "{}.{}.{}",
            self.kernel.spec().name,
            self.precision,
            format.extension()
        )
    }

    /// The bytes of the file (SPIR-V little-endian).
    pub fn bytes(&self) -> Vec<u8> {
        match self.code {
            ShaderCode::Spirv(w) => w.iter().flat_map(|x| x.to_le_bytes()).collect(),
            ShaderCode::Text(t) => t.as_bytes().to_vec(),
        }
    }
}

/// A kernel that could not be exported, and why.
#[derive(Debug, Clone)]
pub struct Skipped {
    /// The kernel.
    pub kernel: Kernel,
    /// `"f32"` or `"f64"`.
    pub precision: &'static str,
    /// naga's reason (or the target's limitation).
    pub reason: &'static str,
}

/// Every kernel in both precisions in `format`, and those that naga could
/// not translate.
pub fn export(format: ShaderFormat) -> (Vec<ExportedShader>, Vec<Skipped>) {
    let mut done = Vec::new();
    let mut skipped = Vec::new();
    for &kernel in Kernel::ALL.iter().chain(Kernel::WITH_TABLES) {
        let r = kernel.reflected();
        for (precision, f64) in [("f32", false), ("f64", true)] {
            let code = match format {
                ShaderFormat::Spirv => Ok(ShaderCode::Spirv(kernel.spirv(f64))),
                other => {
                    let e = if f64 { &r.export_f64 } else { &r.export_f32 };
                    let i = match other {
                        ShaderFormat::Wgsl => 0,
                        ShaderFormat::Msl => 1,
                        _ => 2,
                    };
                    e[i].map(ShaderCode::Text)
                }
            };
            match code {
                Ok(code) => done.push(ExportedShader {
                    kernel,
                    precision,
                    code,
                }),
                Err(reason) => skipped.push(Skipped {
                    kernel,
                    precision,
                    reason,
                }),
            }
        }
    }
    (done, skipped)
}

fn elem_name(e: Elem) -> &'static str {
    match e {
        Elem::Real => "scalar",
        Elem::Vec3 => "vec3",
        Elem::Quat => "quat_xyzw",
        Elem::Mat3 => "mat3_row_major",
    }
}

/// JSON describing every kernel's interface (bindings, element layouts,
/// push constants, workgroup size) and what `format` could not export.
pub fn description_json(format: ShaderFormat) -> String {
    let (done, skipped) = export(format);
    let q = |s: &str| format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""));
    let kernels: Vec<String> = Kernel::ALL
        .iter()
        .chain(Kernel::WITH_TABLES)
        .map(|&k| {
            let spec = k.spec();
            let r = k.reflected();
            let mut bindings = Vec::new();
            for (i, e) in spec.inputs.iter().enumerate() {
                bindings.push(format!(
                    "{{\"binding\":{i},\"role\":\"input\",\"element\":{},\"scalars\":{},\"writable\":false}}",
                    q(elem_name(*e)),
                    e.width()
                ));
            }
            for (j, e) in spec.outputs.iter().enumerate() {
                bindings.push(format!(
                    "{{\"binding\":{},\"role\":\"output\",\"element\":{},\"scalars\":{},\"writable\":true}}",
                    spec.inputs.len() + j,
                    q(elem_name(*e)),
                    e.width()
                ));
            }
            let status_binding = spec.inputs.len() + spec.outputs.len();
            bindings.push(format!(
                "{{\"binding\":{status_binding},\"role\":\"status\",\"element\":\"u32\",\"scalars\":1,\"writable\":true}}"
            ));
            let per = r.elems_per_invocation;
            for (t, c) in spec.tables.iter().enumerate() {
                // Named as the other bindings' elements are; an index
                // table holds u32 offsets.
                let (element, scalars) = match c {
                    Column::Elem(e) => (elem_name(*e), e.width()),
                    Column::Index => ("u32", 1),
                };
                bindings.push(format!(
                    "{{\"binding\":{},\"role\":\"table\",\"element\":{},\"scalars\":{scalars},\"writable\":false}}",
                    status_binding + 1 + t,
                    q(element)
                ));
            }
            // MSL's slots: binding k at buffer(k), then the push
            // constants, then naga's buffer sizes (build.rs).
            let slots = status_binding + 1 + spec.tables.len();
            let files: Vec<String> = done
                .iter()
                .filter(|s| s.kernel == k)
                .map(|s| q(&s.file_name(format)))
                .collect();
            format!(
                "{{\"name\":{},\"set\":0,\"bindings\":[{}],\"push_constants\":{{\"size\":{},\"fields\":[\"count\",\"bcast\",\"flags\",\"first\"],\"hlsl\":\"b0, space1\",\"msl_buffer\":{slots}}},\"msl_sizes_buffer\":{},\"workgroup_size\":[{},{},{}],\"elems_per_invocation\":{per},\"packed_words\":{},\"subgroups\":{},\"entry_point\":{},\"files\":[{}]}}",
                q(spec.name),
                bindings.join(","),
                r.push_constant_size,
                slots + 1,
                r.workgroup_size[0],
                r.workgroup_size[1],
                r.workgroup_size[2],
                k.packed(),
                k.uses_subgroups(),
                q(format.entry_point()),
                files.join(",")
            )
        })
        .collect();
    let skipped: Vec<String> = skipped
        .iter()
        .map(|s| {
            format!(
                "{{\"kernel\":{},\"precision\":{},\"reason\":{}}}",
                q(s.kernel.spec().name),
                q(s.precision),
                q(s.reason)
            )
        })
        .collect();
    format!(
        "{{\"format\":{},\"scalar_types\":{{\"f32\":\"float\",\"f64\":\"double\"}},\"kernels\":[{}],\"not_exported\":[{}]}}\n",
        q(format.extension()),
        kernels.join(","),
        skipped.join(",")
    )
}

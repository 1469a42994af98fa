//! CPU twins of the kernels, written with glam, and the loops that run them.
//!
//! Each `src/cpu/<kernel>.rs` mirrors `shaders/<kernel>.comp` line for line.
//! Its body is written once inside the `twin!` macro, which instantiates it for f32
//! (glam `Vec3`, `Quat`, `Mat3`) and f64 (`DVec3`, `DQuat`, `DMat3`), as glam
//! itself does for its own types. The [`Reference`](crate::Backend::Reference)
//! backend runs the twins on one thread; [`Cpu`](crate::Backend::Cpu) runs the
//! same twins on every core.

use crate::kernel::{ElementFn, KernelSpec, MAX_IO};
use crate::real::Real;
use crate::status::INVALID;

/// Instantiates a twin body for both precisions, as `f32` and `f64` modules.
/// Inside the body `R`, `V3`, `V4`, `Q` and `M3` name the precision's scalar
/// and glam types, and the helpers of [`common`] are in scope.
macro_rules! twin {
    // The helper modules themselves: only the glam types.
    (@base $($body:tt)*) => {
        /// The f32 instantiation.
        pub mod f32 {
            #[allow(unused_imports)]
            use glam::{Mat3 as M3, Quat as Q, Vec3 as V3, Vec4 as V4};
            #[allow(dead_code)]
            type R = f32;
            $($body)*
        }
        /// The f64 instantiation.
        pub mod f64 {
            #[allow(unused_imports)]
            use glam::{DMat3 as M3, DQuat as Q, DVec3 as V3, DVec4 as V4};
            #[allow(dead_code)]
            type R = f64;
            $($body)*
        }
    };
    ($($body:tt)*) => {
        /// The f32 instantiation (glam `Vec3`, `Quat`, `Mat3`).
        pub mod f32 {
            #[allow(unused_imports)]
            use glam::{Mat3 as M3, Quat as Q, Vec3 as V3, Vec4 as V4};
            #[allow(unused_imports)]
            use crate::cpu::common::f32::*;
            #[allow(unused_imports)]
            use crate::cpu::trig::f32 as trig;
            #[allow(dead_code)]
            type R = f32;
            $($body)*
        }
        /// The f64 instantiation (glam `DVec3`, `DQuat`, `DMat3`).
        pub mod f64 {
            #[allow(unused_imports)]
            use glam::{DMat3 as M3, DQuat as Q, DVec3 as V3, DVec4 as V4};
            #[allow(unused_imports)]
            use crate::cpu::common::f64::*;
            #[allow(unused_imports)]
            use crate::cpu::trig::f64 as trig;
            #[allow(dead_code)]
            type R = f64;
            $($body)*
        }
    };
}
pub(crate) use twin;

pub mod common;
pub mod trig;

pub mod compose;
pub mod convert_mat3_mat3;
pub mod convert_mat3_quat;
pub mod convert_mat3_vec3;
pub mod convert_quat_mat3;
pub mod convert_quat_quat;
pub mod convert_quat_vec3;
pub mod convert_vec3_mat3;
pub mod convert_vec3_quat;
pub mod convert_vec3_vec3;
pub mod distance;
pub mod invert;
pub mod magnitude;
pub mod matrix_to_quat;
pub mod normalize;
pub mod quat_to_matrix;
pub mod rep;
pub mod rigid_matrix;
pub mod rigid_quat;
pub mod rotate;

/// One argument of a call: its scalars and whether it is broadcast (one
/// element shared by all).
pub(crate) struct Arg<'a, R> {
    pub data: &'a [R],
    pub broadcast: bool,
}

/// Runs `twin` over elements `0..n` on the calling thread.
#[allow(clippy::too_many_arguments)]
fn run_range<R: Real>(
    flags: u32,
    twin: ElementFn<R>,
    spec: &KernelSpec,
    inputs: &[Arg<'_, R>],
    outputs: &mut [&mut [R]],
    status: &mut [u32],
    first: usize,
) {
    let widths_in: Vec<usize> = spec.inputs.iter().map(|e| e.width()).collect();
    let widths_out: Vec<usize> = spec.outputs.iter().map(|e| e.width()).collect();
    for (local, st_out) in status.iter_mut().enumerate() {
        let i = first + local;
        let mut ins: [&[R]; MAX_IO] = [&[]; MAX_IO];
        for (k, arg) in inputs.iter().enumerate() {
            let w = widths_in[k];
            let j = if arg.broadcast { 0 } else { i };
            ins[k] = &arg.data[j * w..(j + 1) * w];
        }
        let mut outs: [&mut [R]; MAX_IO] = Default::default();
        for (k, o) in outputs.iter_mut().enumerate() {
            let w = widths_out[k];
            outs[k] = &mut o[local * w..(local + 1) * w];
        }
        let st = twin(flags, &ins[..inputs.len()], &mut outs[..widths_out.len()]);
        if st & INVALID != 0 {
            for o in outs.iter_mut() {
                o.fill(R::NAN);
            }
        }
        *st_out = st;
    }
}

/// Runs a kernel's CPU twin over `n` elements on `threads` threads.
pub(crate) fn run<R: Real>(
    flags: u32,
    spec: &KernelSpec,
    twin: ElementFn<R>,
    inputs: &[Arg<'_, R>],
    outputs: &mut [&mut [R]],
    status: &mut [u32],
    threads: usize,
) {
    let n = status.len();
    let threads = threads.clamp(1, n.div_ceil(4096).max(1));
    if threads == 1 {
        run_range(flags, twin, spec, inputs, outputs, status, 0);
        return;
    }
    let per = n.div_ceil(threads);
    let widths_out: Vec<usize> = spec.outputs.iter().map(|e| e.width()).collect();
    // Split every output and the status into the same element ranges.
    type Part<'a, R> = (usize, Vec<&'a mut [R]>, &'a mut [u32]);
    let mut parts: Vec<Part<'_, R>> = Vec::new();
    let mut rest_out: Vec<&mut [R]> = outputs.iter_mut().map(|o| &mut **o).collect();
    let mut rest_st = status;
    let mut first = 0;
    while !rest_st.is_empty() {
        let take = per.min(rest_st.len());
        let (st_head, st_tail) = std::mem::take(&mut rest_st).split_at_mut(take);
        rest_st = st_tail;
        let mut heads = Vec::new();
        for (k, o) in rest_out.iter_mut().enumerate() {
            let (h, t) = std::mem::take(o).split_at_mut(take * widths_out[k]);
            heads.push(h);
            *o = t;
        }
        parts.push((first, heads, st_head));
        first += take;
    }
    std::thread::scope(|s| {
        for (first, mut outs, st) in parts {
            s.spawn(move || run_range(flags, twin, spec, inputs, &mut outs, st, first));
        }
    });
}

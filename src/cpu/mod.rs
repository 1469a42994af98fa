//! CPU twins of the kernels, written with glam, and the loops that run them.
//!
//! Each `src/cpu/<kernel>.rs` mirrors `shaders/<kernel>.comp` line for line
//! (where the shader computes the same map in another form for speed, the
//! twin's module says so).
//! Its body is written once inside the `twin!` macro, which instantiates it for f32
//! (glam `Vec3`, `Quat`, `Mat3`) and f64 (`DVec3`, `DQuat`, `DMat3`), as glam
//! itself does for its own types. The [`Reference`](crate::Backend::Reference)
//! backend runs the twins on one thread; [`Cpu`](crate::Backend::Cpu) runs the
//! same twins on every core.

use crate::kernel::{BlockFn, KernelSpec, Table, TableBlockFn, TableFn, MAX_IO};
use crate::real::Real;
use crate::status::INVALID;

/// Instantiates a twin body for both precisions, as `f32` and `f64` modules.
/// Inside the body `R`, `V3`, `V4`, `Q` and `M3` name the precision's scalar
/// and glam types, the helpers of [`common`] are in scope, and `trig`,
/// `rep` and `interp` name those modules' instantiations in the same
/// precision.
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
            #[allow(unused_imports)]
            use crate::cpu::rep::f32 as rep;
            #[allow(unused_imports)]
            use crate::cpu::interp::f32 as interp;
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
            #[allow(unused_imports)]
            use crate::cpu::rep::f64 as rep;
            #[allow(unused_imports)]
            use crate::cpu::interp::f64 as interp;
            #[allow(dead_code)]
            type R = f64;
            $($body)*
        }
    };
}
pub(crate) use twin;

pub(crate) mod aos;
pub mod common;
pub mod fast;
pub mod trig;

pub mod interp;
pub mod interpolate;
pub mod power;
pub mod sample;
pub mod sample_matrix;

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

/// The per-element twin slot of a kernel with tables: such kernels run
/// only through their table twin, so this marks the element invalid.
pub fn needs_tables<R>(_flags: u32, _inputs: &[&[R]], _outputs: &mut [&mut [R]]) -> u32 {
    INVALID
}

/// The table-twin slot of a kernel without tables (never called by the
/// engine, which runs those through their element twins).
pub fn no_table_twin<R>(
    _flags: u32,
    _index: usize,
    _tables: &[Table<'_, R>],
    _inputs: &[&[R]],
    _outputs: &mut [&mut [R]],
) -> u32 {
    INVALID
}

/// A twin as the loops run it: a kernel's block function (its element twin
/// inlined into the loop), or a table twin with the job's tables.
#[derive(Clone, Copy)]
pub(crate) enum Twin<'a, R> {
    Block(BlockFn<R>),
    Table(TableFn<R>, &'a [Table<'a, R>]),
    /// A table kernel's block function (its fast path) with the tables.
    TableBlock(TableBlockFn<R>, &'a [Table<'a, R>]),
}

/// One argument of a call: its scalars and whether it is broadcast (one
/// element shared by all).
#[derive(Debug, Clone, Copy)]
pub struct Arg<'a, R> {
    /// The argument's scalars, elements back to back.
    pub data: &'a [R],
    /// Whether the one element is shared by all.
    pub broadcast: bool,
}

/// Runs `twin` over the elements `first..first + status.len()` on the
/// calling thread. Generic over the element function and the number of
/// inputs (`NI`) and outputs (`NO`), so that each kernel's block function
/// (generated by the table) inlines its twin into a loop with fixed-size
/// argument arrays. A broadcast input has step 0: it reads element 0.
#[inline(always)]
pub fn run_range<
    R: Real,
    F: Fn(u32, &[&[R]], &mut [&mut [R]]) -> u32,
    const NI: usize,
    const NO: usize,
>(
    flags: u32,
    twin: F,
    spec: &KernelSpec,
    inputs: &[Arg<'_, R>],
    outputs: &mut [&mut [R]],
    status: &mut [u32],
    first: usize,
) {
    debug_assert!(NI <= MAX_IO && NO <= MAX_IO);
    let w_in: [usize; NI] = std::array::from_fn(|k| spec.inputs[k].width());
    let step: [usize; NI] = std::array::from_fn(|k| if inputs[k].broadcast { 0 } else { w_in[k] });
    let data: [&[R]; NI] = std::array::from_fn(|k| inputs[k].data);
    let w_out: [usize; NO] = std::array::from_fn(|k| spec.outputs[k].width());
    let mut outs_all: [&mut [R]; NO] = {
        let mut it = outputs.iter_mut();
        std::array::from_fn(|_| std::mem::take(it.next().expect("one slice per output")))
    };
    for (local, st_out) in status.iter_mut().enumerate() {
        let i = first + local;
        let ins: [&[R]; NI] = std::array::from_fn(|k| &data[k][i * step[k]..i * step[k] + w_in[k]]);
        let mut outs: [&mut [R]; NO] = {
            let mut it = outs_all.iter_mut();
            std::array::from_fn(|k| {
                let o = it.next().expect("NO outputs");
                &mut o[local * w_out[k]..(local + 1) * w_out[k]]
            })
        };
        let st = twin(flags, &ins, &mut outs);
        if st & INVALID != 0 {
            for o in outs.iter_mut() {
                o.fill(R::NAN);
            }
        }
        *st_out = st;
    }
    // Hand the output slices back to the caller's array.
    for (slot, o) in outputs.iter_mut().zip(outs_all.iter_mut()) {
        *slot = std::mem::take(o);
    }
}

/// Runs a table twin over the elements `first..first + status.len()`:
/// each element also sees its global index and the job's whole tables.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_table_range<R: Real>(
    flags: u32,
    f: TableFn<R>,
    tables: &[Table<'_, R>],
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
        let outs_k = &mut outs[..widths_out.len()];
        let st = f(flags, i, tables, &ins[..inputs.len()], outs_k);
        if st & INVALID != 0 {
            for o in outs_k.iter_mut() {
                o.fill(R::NAN);
            }
        }
        *st_out = st;
    }
}

/// Runs either kind of twin over a range of elements on this thread.
fn run_twin<R: Real>(
    flags: u32,
    twin: Twin<'_, R>,
    spec: &KernelSpec,
    inputs: &[Arg<'_, R>],
    outputs: &mut [&mut [R]],
    status: &mut [u32],
    first: usize,
) {
    match twin {
        Twin::Block(block) => block(flags, spec, inputs, outputs, status, first),
        Twin::Table(f, tables) => {
            run_table_range(flags, f, tables, spec, inputs, outputs, status, first)
        }
        Twin::TableBlock(f, tables) => f(flags, spec, tables, inputs, outputs, status, first),
    }
}

/// Worker threads (the CPU backend's, and the GPU backend's for its host
/// copies): started at the first call that splits its work, kept for the
/// engine's life, so a call pays a wake-up (microseconds) instead of
/// spawning threads (about 0.1 ms per call on the 2-core machines this
/// was measured on). A job on `threads` threads is run by `threads - 1`
/// workers and the calling thread.
pub(crate) struct Workers {
    threads: usize,
    /// `None` inside when the threads could not be started: then every
    /// call runs on its caller's thread.
    pool: std::sync::OnceLock<Option<rayon::ThreadPool>>,
}

impl Workers {
    /// Workers for `threads` threads (at least 1; with 1 none are started).
    pub(crate) fn new(threads: usize) -> Workers {
        Workers {
            threads: threads.max(1),
            pool: std::sync::OnceLock::new(),
        }
    }

    /// The pool, started on first use.
    fn pool(&self) -> Option<&rayon::ThreadPool> {
        self.pool
            .get_or_init(|| {
                // The calling thread takes parts too.
                rayon::ThreadPoolBuilder::new()
                    .num_threads(self.threads - 1)
                    .thread_name(|i| format!("orient-cpu-{i}"))
                    .build()
                    .ok()
            })
            .as_ref()
    }

    /// The threads a job is split for (the calling thread included).
    pub(crate) fn threads(&self) -> usize {
        self.threads
    }

    /// Runs `f` on each of `parts`: the pool's threads and the calling
    /// thread take the next part, in order, each time they are done with
    /// one, so a thread the machine slows down is left fewer of them. With
    /// one thread, one part, or a pool that could not be started, the
    /// calling thread runs them all.
    pub(crate) fn run_parts<T: Send>(&self, parts: Vec<T>, f: impl Fn(T) + Sync) {
        let pool = if self.threads > 1 && parts.len() > 1 {
            self.pool()
        } else {
            None
        };
        let Some(pool) = pool else {
            parts.into_iter().for_each(f);
            return;
        };
        let queue = std::sync::Mutex::new(parts.into_iter());
        let next = || queue.lock().unwrap_or_else(|e| e.into_inner()).next();
        let take_parts = || {
            while let Some(part) = next() {
                f(part);
            }
        };
        pool.in_place_scope(|s| {
            for _ in 0..pool.current_num_threads() {
                s.spawn(|_| take_parts());
            }
            take_parts();
        });
    }
}

/// The fewest elements in a part of a split job.
const MIN_PART: usize = 4096;

/// How many elements each part of an `n`-element job on `threads`
/// threads holds: about eight parts per thread, so that a thread the
/// machine slows down (a shared host) is left fewer of them, each at
/// least [`MIN_PART`] and a multiple of 64 (whole blocks of the lane
/// loops). `n` itself when the job is not split.
fn part_len(n: usize, threads: usize) -> usize {
    if threads <= 1 || n <= MIN_PART {
        return n;
    }
    n.div_ceil(threads * 8).max(MIN_PART).next_multiple_of(64)
}

/// Runs a kernel's CPU twin over `n` elements, on the calling thread when
/// `workers` is `None`, else split into parts that `workers`' threads take
/// in turn.
pub(crate) fn run<R: Real>(
    flags: u32,
    spec: &KernelSpec,
    twin: Twin<'_, R>,
    inputs: &[Arg<'_, R>],
    outputs: &mut [&mut [R]],
    status: &mut [u32],
    workers: Option<&Workers>,
) {
    let n = status.len();
    let per = part_len(n, workers.map_or(1, Workers::threads));
    let Some(workers) = workers.filter(|_| per < n) else {
        run_twin(flags, twin, spec, inputs, outputs, status, 0);
        return;
    };
    let widths_out: Vec<usize> = spec.outputs.iter().map(|e| e.width()).collect();
    // Split every output and the status into the same element ranges.
    type Part<'a, R> = (usize, Vec<&'a mut [R]>, &'a mut [u32]);
    let mut parts: Vec<Part<'_, R>> = Vec::with_capacity(n.div_ceil(per));
    let mut rest_out: Vec<&mut [R]> = outputs.iter_mut().map(|o| &mut **o).collect();
    let mut rest_st = status;
    let mut first = 0;
    while !rest_st.is_empty() {
        let take = per.min(rest_st.len());
        let (st_head, st_tail) = std::mem::take(&mut rest_st).split_at_mut(take);
        rest_st = st_tail;
        let mut heads = Vec::with_capacity(rest_out.len());
        for (k, o) in rest_out.iter_mut().enumerate() {
            let (h, t) = std::mem::take(o).split_at_mut(take * widths_out[k]);
            heads.push(h);
            *o = t;
        }
        parts.push((first, heads, st_head));
        first += take;
    }
    workers.run_parts(parts, |(first, mut outs, st)| {
        run_twin(flags, twin, spec, inputs, &mut outs, st, first)
    });
}

#[cfg(test)]
mod tests {
    use super::part_len;

    #[test]
    fn parts_are_whole_blocks_and_cover_the_job() {
        assert_eq!(part_len(0, 2), 0);
        assert_eq!(part_len(4096, 2), 4096);
        assert_eq!(part_len(1 << 20, 1), 1 << 20);
        for n in [4097usize, 8191, 100_000, 1 << 20, (1 << 24) + 1] {
            let per = part_len(n, 2);
            assert!(per >= 4096 && per % 64 == 0 && per < n, "n {n}: {per}");
            assert!(n.div_ceil(per) <= 16, "n {n}: {} parts", n.div_ceil(per));
        }
    }
}

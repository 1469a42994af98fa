//! Fast CPU paths for the point kernels, used by
//! [`Backend::Cpu`](crate::Backend::Cpu) instead of the generic twin loop.
//!
//! The loops work on blocks of [`LANES`] points written as fixed-length
//! loops over plain arrays, which the compiler vectorizes (safe code; every
//! loop is compiled for AVX2 too and picks it at run time where the CPU has
//! it, and then moves its f32 blocks between memory and lanes by pulp's
//! safe shuffle intrinsics, module `cpu::aos`); the tail
//! runs the very same function with one lane, so the result of a point
//! never depends on where a thread's range starts.
//!
//! - `rotate` and `rigid_quat`, with one quaternion or one per point:
//!   glam's `mul_vec3`, `(w² − b·b) v + 2 (b·v) b + 2w (b × v)`, per lane
//!   (the shaders apply the same map as a matrix, `quat_point_rows`), so
//!   that a quaternion inside the unit tolerance, which is not normalized,
//!   rotates as the twin's does. A shared quaternion runs the very same
//!   lanes, so a point's result does not depend on whether the job (or a
//!   streamed chunk of it) broadcast it.
//! - `rigid_matrix` with one shared matrix: checked once, then `M p + t`
//!   per point, left to right as the twin.
//! - `sample` and `sample_matrix`, every method: the twin's span search
//!   (`block_spans`: branch-free where a block's samples share a track),
//!   then by slerp or nlerp the slerp or lerp lanes, by squad the twin's
//!   `squad_at4` per lane, with each span's keys and control points
//!   computed once for the samples on it (so squad gives the twin's very
//!   bits).
//! - `interpolate` by shortest-arc slerp: the twin's half-arc series per
//!   lane (only multiplies and adds after one square root, selects instead
//!   of branches), ends exact, t outside [0, 1] clamped and flagged as the
//!   twin does; by lerp and nlerp: the twin's weighted sum per lane (b
//!   brought into a's hemisphere and the sum normalized for nlerp).
//! - `power`: the twin's q^t per lane, in the twin's order of operations
//!   (bit for bit the twin's for unit quaternions); `magnitude`: the
//!   twin's 2 atan2(|v|, |w|) per lane (likewise bit for bit);
//!   `normalize` and `invert`: quat_check's arithmetic per lane (bit for
//!   bit for unit quaternions); `distance`: the angle of conj(a) b, its
//!   product summed in pairs as `compose`'s.
//! - Every `convert_*` kernel, radians or degrees: each element is read
//!   into a canonical unit quaternion (a quaternion checked and
//!   normalized; axis-angle, a rotation vector or Euler angles in any of
//!   the 24 sequences by the twin's own `rep::axis_angle_quat`,
//!   `rep::rotvec_quat` and `rep::euler_quat`; a matrix as given or by
//!   its polar factor, the twin's `polar_step`s per lane, then Shepperd's
//!   pivot by selects), then written as the output representation by the
//!   twin's `rep::rotvec_of`, `rep::euler_of` (GIMBAL_LOCK included),
//!   `rep::axis_angle_of` or glam's `Mat3::from_quat` order. These are
//!   written with selects, so the lanes run the twin's very functions:
//!   bit for bit the twin's results wherever the input is valid and not
//!   NON_UNIT, matrices within the GPU tolerance. The cross-product
//!   method on matrices runs the twin loop.
//! - `quat_to_matrix`: glam's `Mat3::from_quat` per lane (bit for bit the
//!   twin's for unit quaternions); `compose`: the Hamilton product per
//!   lane, its products summed in pairs; `matrix_to_quat`: Shepperd's
//!   pivot by selects, made canonical, for matrices within a hair of a
//!   rotation or clearly non-orthogonal (singular ones and reflections go
//!   to the twin).
//!
//! Status bits are the twins' exactly: a lane the block cannot decide
//! cheaply (a non-finite or zero quaternion, an overflowing |q|², or |q|²
//! within a hair of the non-unit threshold) is recomputed by the kernel's
//! twin (for slerp and nlerp also a hemisphere test within rounding of
//! a · b = 0, for all three a non-finite t, for lerp a sum within a hair
//! of zero). Outputs agree with
//! the twins to the GPU tolerances (the quaternion formula and the sums of
//! |q|² and a · b round differently from glam's), and for `rigid_matrix`
//! bit for bit; tests hold them to that (tests/reference.rs).

use crate::kernel::{BlockFn, Kernel, TableBlockFn};

/// Points per block of the lane loops (two 256-bit vectors of f32).
pub const LANES: usize = 8;

crate::cpu::twin! {
    use crate::cpu::Arg;
    use crate::kernel::Table;
    use crate::kernel::KernelSpec;
    use crate::status::{INVALID, KEYS_NOT_INCREASING, NONFINITE, NON_UNIT, OUT_OF_RANGE};
    use super::LANES;
    use crate::cpu::aos::{simd, Aos, Io};
    use crate::status::{NON_ORTHOGONAL, SINGULAR_TOL, ZERO_NORM2};

    /// A kernel's block function that runs a lane function (option word 0)
    /// over the range through [`all`]: `lane_kernel!(doc, name, Kernel
    /// variant, lane function)`. The lane functions are passed as closures marked to
    /// inline, not as function items: a fn item's call shim is not inlined
    /// into the AVX2 function, and the lanes then ran outside it (slerp 2.5x
    /// slower than the baseline).
    macro_rules! lane_kernel {
        ($(#[$doc:meta])* $name:ident, $kernel:ident, $lanes:ident) => {
            $(#[$doc])*
            pub fn $name(_f: u32, _s: &KernelSpec, ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
                all(
                    crate::Kernel::$kernel,
                    0,
                    #[inline(always)] |io, a, o, s| $lanes::<LANES>(io, a, o, s),
                    #[inline(always)] |io, a, o, s| $lanes::<1>(io, a, o, s),
                    ins,
                    outs[0],
                    st,
                    first,
                )
            }
        };
    }

    /// +0 for a finite `x`, NaN for an infinite or NaN one: summed over an
    /// element's scalars, one comparison tells whether all are finite, and
    /// subtracting the sum leaves a result as it is (even -0) or makes it
    /// NaN, without a select that would keep the stores from vectorizing.
    #[inline(always)]
    #[allow(clippy::eq_op)]
    fn probe(x: R) -> R {
        x - x
    }

    /// `N` points (3 scalars each) by the row-major matrix `m`, plus their
    /// translations `ts` (with `TS` one shared, 3 scalars, else 3 per
    /// point; a compile-time choice: the shared case 1.1-1.2x):
    /// a non-finite point or translation sets
    /// NONFINITE and gives NaN; every status also carries `st_base` (the
    /// rotation's own bits, never invalid here).
    #[inline(always)]
    fn affine<const N: usize, const TS: bool>(
        io: Io,
        m: &[R; 9],
        p: &[R],
        ts: &[R],
        o: &mut [R],
        st: &mut [u32],
        st_base: u32,
    ) {
        let [x, y, z] = R::load::<N, 3>(io, p);
        let t = lanes::<N, 3>(io, ts, TS);
        let st = &mut st[..N];
        let mut r = [[0.0; N]; 3];
        for j in 0..N {
            let pr = probe(x[j]) + probe(y[j]) + probe(z[j]) + (probe(t[0][j]) + probe(t[1][j]) + probe(t[2][j]));
            let bad = pr != 0.0;
            for c in 0..3 {
                // Left to right, as glam's Mat3 * Vec3: bit for bit the
                // twin's; `- pr` leaves it as it is, or makes it NaN.
                let v = m[3 * c] * x[j] + m[3 * c + 1] * y[j] + m[3 * c + 2] * z[j];
                r[c][j] = (v + t[c][j]) - pr;
            }
            st[j] = st_base | (u32::from(bad) * NONFINITE);
        }
        R::store(io, o, &r);
    }

    /// The translations of elements `first..first + n`: a shared one
    /// (zeros without any), or the range's own scalars when there is one
    /// per element; the lane functions are told which at compile time
    /// (their `TS`; in a block of one both hold 3 scalars, and mean the
    /// same).
    fn translations<'a>(trans: Option<Arg<'a, R>>, first: usize, n: usize) -> ([R; 3], Option<&'a [R]>) {
        match trans {
            Some(t) if t.broadcast => ([t.data[0], t.data[1], t.data[2]], None),
            Some(t) => ([0.0; 3], Some(&t.data[first * 3..(first + n) * 3])),
            None => ([0.0; 3], None),
        }
    }

    /// Every point of `status`'s range by one matrix, its translation shared
    /// (`TS`) or per point: blocks of LANES, then the tail one point at a
    /// time through the same function.
    fn affine_all<const TS: bool>(
        m: &[R; 9],
        points: &[R],
        trans: Arg<'_, R>,
        out: &mut [R],
        status: &mut [u32],
        first: usize,
        st_base: u32,
    ) {
        let n = status.len();
        let pts = &points[first * 3..(first + n) * 3];
        let (one, each) = translations(Some(trans), first, n);
        let w = 3 * LANES;
        let blocks = n / LANES;
        // The matrix by value, so the loop keeps it in registers (see
        // quat_range).
        let m = *m;
        simd(#[inline(always)] move |io| {
            let m = &m;
            for b in 0..blocks {
                let r = b * w..(b + 1) * w;
                let t = each.map_or(&one[..], |e| &e[r.clone()]);
                affine::<LANES, TS>(io, m, &pts[r.clone()], t, &mut out[r], &mut status[b * LANES..(b + 1) * LANES], st_base);
            }
            for i in blocks * LANES..n {
                let r = 3 * i..3 * i + 3;
                let t = each.map_or(&one[..], |e| &e[r.clone()]);
                affine::<1, TS>(io, m, &pts[r.clone()], t, &mut out[r], &mut status[i..i + 1], st_base);
            }
        })
    }

    /// Whether quat_check on |q|² = `n2` needs the twin: not finite, near
    /// zero, or so near the non-unit threshold that the order of the sum
    /// could decide it: within a thousandth of the threshold or 8 ulps of
    /// 1, whichever is wider (in f32 the thousandth, 1e-8, is a tenth of
    /// an ulp, and four components summed in another order than glam's
    /// land on either side of it).
    #[inline(always)]
    fn undecided(n2: R) -> bool {
        let off = (n2 - 1.0).abs();
        let margin = (UNIT_TOL_R * 1e-3).max(8.0 * R::EPSILON);
        n2.is_nan() || n2 < 4.0 * ZERO_NORM2 as R || n2 > R::MAX || (off - UNIT_TOL_R).abs() <= margin
    }

    /// quat_check's arithmetic without its rare branches: |q|² (summed
    /// in the order below) and q normalized when it is non-unit. The one
    /// place both the per-point and the shared path normalize, so both
    /// give the same bits.
    #[inline(always)]
    fn normalize(q: [R; 4]) -> ([R; 4], R) {
        let n2 = norm2(q);
        (scale(q, n2), n2)
    }

    /// |q|² as [`normalize`] sums it.
    #[inline(always)]
    fn norm2(q: [R; 4]) -> R {
        (q[0] * q[0] + q[1] * q[1]) + (q[2] * q[2] + q[3] * q[3])
    }

    /// Whether quat_check flags |q|² `n2` NON_UNIT, and [`scale`]
    /// divides by |q| (false for NaN, which the twin redoes).
    #[inline(always)]
    fn non_unit(n2: R) -> bool {
        (n2 - 1.0).abs() > UNIT_TOL_R
    }

    /// q divided by |q| when it is [`non_unit`], else q itself (divided
    /// by 1).
    #[inline(always)]
    fn scale(q: [R; 4], n2: R) -> [R; 4] {
        let s = if non_unit(n2) { n2.sqrt() } else { 1.0 };
        q.map(|c| c / s)
    }

    /// [`normalize`] on `N` lanes of raw quaternions: the lanes and their
    /// |q|². A block of unit quaternions (the usual case) skips the
    /// divisions by 1, which would leave them as they are.
    #[inline(always)]
    fn normalize_lanes<const N: usize>(mut q: [[R; N]; 4]) -> ([[R; N]; 4], [R; N]) {
        let n2: [R; N] = std::array::from_fn(|j| norm2([q[0][j], q[1][j], q[2][j], q[3][j]]));
        if n2.iter().fold(false, |any, &m| any | non_unit(m)) {
            for j in 0..N {
                let u = scale([q[0][j], q[1][j], q[2][j], q[3][j]], n2[j]);
                for c in 0..4 {
                    q[c][j] = u[c];
                }
            }
        }
        (q, n2)
    }

    /// `N` points by quaternions plus their translations `ts` when `ADD`
    /// (with `TS` one shared, 3 scalars, else 3 per point; a compile-time
    /// choice: the shared case 1.1-1.2x). With
    /// `SHARED`, `shared` is one quaternion already through [`normalize`]
    /// and its NON_UNIT bit (`qs` is not read); else `qs` holds 4 raw
    /// scalars (x y z w) per point. Returns
    /// whether any lane must be redone by the twin (see [`undecided`]),
    /// and which.
    #[inline(always)]
    fn quat_lanes<const N: usize, const ADD: bool, const SHARED: bool, const TS: bool>(
        io: Io,
        p: &[R],
        qs: &[R],
        shared: ([R; 4], u32),
        ts: &[R],
        o: &mut [R],
        st: &mut [u32],
    ) -> (bool, [bool; N]) {
        let [x, y, z] = R::load::<N, 3>(io, p);
        let (q, n2): ([[R; N]; 4], [R; N]) = if SHARED {
            (std::array::from_fn(|c| [shared.0[c]; N]), [1.0; N])
        } else {
            normalize_lanes(R::load::<N, 4>(io, qs))
        };
        let [bx, by, bz, w] = q;
        let t = if ADD { lanes::<N, 3>(io, ts, TS) } else { [[0.0; N]; 3] };
        let st = &mut st[..N];
        let mut out = [[0.0; N]; 3];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            // glam's mul_vec3: (w² − b·b) v + 2 (b·v) b + 2w (b × v).
            let s = w[j] * w[j] - (bx[j] * bx[j] + by[j] * by[j] + bz[j] * bz[j]);
            let d = 2.0 * (x[j] * bx[j] + y[j] * by[j] + z[j] * bz[j]);
            let w2 = 2.0 * w[j];
            let mut r = [
                x[j] * s + bx[j] * d + (by[j] * z[j] - y[j] * bz[j]) * w2,
                y[j] * s + by[j] * d + (bz[j] * x[j] - z[j] * bx[j]) * w2,
                z[j] * s + bz[j] * d + (bx[j] * y[j] - x[j] * by[j]) * w2,
            ];
            let mut pr = probe(x[j]) + probe(y[j]) + probe(z[j]);
            if ADD {
                pr += probe(t[0][j]) + probe(t[1][j]) + probe(t[2][j]);
                for c in 0..3 {
                    r[c] += t[c][j];
                }
            }
            // `- pr` leaves a result as it is (pr is +0) or makes it NaN:
            // no select, so the stores stay vector stores.
            for c in 0..3 {
                out[c][j] = r[c] - pr;
            }
            let unit_bit = if SHARED { shared.1 } else { u32::from(non_unit(n2[j])) * NON_UNIT };
            st[j] = (u32::from(pr != 0.0) * NONFINITE) | unit_bit;
            if !SHARED {
                redo[j] = undecided(n2[j]);
                any |= redo[j];
            }
        }
        R::store(io, o, &out);
        (any, redo)
    }

    /// Redoes element `i` (of the job; `local` in this range) with the twin.
    fn redo(kernel: crate::Kernel, flags: u32, ins: &[Arg<'_, R>], out: &mut [R], status: &mut [u32], i: usize, local: usize) {
        let spec = kernel.spec();
        let w_out = spec.outputs[0].width();
        let args: Vec<&[R]> = ins
            .iter()
            .zip(spec.inputs)
            .map(|(a, e)| {
                let w = e.width();
                let j = if a.broadcast { 0 } else { i };
                &a.data[j * w..(j + 1) * w]
            })
            .collect();
        let o = &mut out[w_out * local..w_out * (local + 1)];
        let st = <R as crate::Real>::twin(kernel)(flags, &args, &mut [&mut *o]);
        if st & INVALID != 0 {
            o.fill(R::NAN);
        }
        status[local] = st;
    }

    /// The quaternion kernels over `status`'s range, blocks then tail. A
    /// shared quaternion is normalized once by the same [`normalize`] the
    /// per-point lanes use, so a point's result does not depend on whether
    /// the job (or a streamed chunk of it) broadcast it.
    /// Returns false, having done nothing, when a shared quaternion is
    /// [`undecided`] (the twin loop then runs the range).
    fn quat_all<const ADD: bool>(kernel: crate::Kernel, ins: &[Arg<'_, R>], out: &mut [R], status: &mut [u32], first: usize) -> bool {
        if ins[1].broadcast {
            let q: [R; 4] = ins[1].data[..4].try_into().expect("four scalars");
            let (u, n2) = normalize(q);
            if undecided(n2) {
                return false;
            }
            let f = if ADD && ins[2].broadcast { quat_range::<ADD, true, true> } else { quat_range::<ADD, true, false> };
            f(kernel, ins, &[], (u, u32::from(non_unit(n2)) * NON_UNIT), out, status, first)
        } else {
            let n = status.len();
            let qs = &ins[1].data[first * 4..(first + n) * 4];
            let f = if ADD && ins[2].broadcast { quat_range::<ADD, false, true> } else { quat_range::<ADD, false, false> };
            f(kernel, ins, qs, ([0.0; 4], 0), out, status, first)
        }
        true
    }

    /// [`quat_all`] with `qs` the range's quaternions, or with `SHARED`
    /// `shared`: the one normalized shared quaternion and its status bit,
    /// passed by value so the loop keeps them in registers (read through
    /// the closure's captures, they were loaded again in every block).
    fn quat_range<const ADD: bool, const SHARED: bool, const TS: bool>(
        kernel: crate::Kernel,
        ins: &[Arg<'_, R>],
        qs: &[R],
        shared: ([R; 4], u32),
        out: &mut [R],
        status: &mut [u32],
        first: usize,
    ) {
        let n = status.len();
        let pts = &ins[0].data[first * 3..(first + n) * 3];
        let trans = if ADD { Some(ins[2]) } else { None };
        let (t_one, t_each) = translations(trans, first, n);
        let q_at = |a: usize, b: usize| if SHARED { qs } else { &qs[4 * a..4 * b] };
        let w = 3 * LANES;
        let blocks = n / LANES;
        simd(#[inline(always)] move |io| {
            for b in 0..blocks {
                let r = b * w..(b + 1) * w;
                let lanes = b * LANES..(b + 1) * LANES;
                let t = t_each.map_or(&t_one[..], |e| &e[r.clone()]);
                let q = q_at(lanes.start, lanes.end);
                let (any, lane) = quat_lanes::<LANES, ADD, SHARED, TS>(io, &pts[r.clone()], q, shared, t, &mut out[r], &mut status[lanes.clone()]);
                if any {
                    for (j, _) in lane.iter().enumerate().filter(|(_, &l)| l) {
                        let local = lanes.start + j;
                        redo(kernel, 0, ins, out, status, first + local, local);
                    }
                }
            }
            for i in blocks * LANES..n {
                let r = 3 * i..3 * i + 3;
                let t = t_each.map_or(&t_one[..], |e| &e[r.clone()]);
                if quat_lanes::<1, ADD, SHARED, TS>(io, &pts[r.clone()], q_at(i, i + 1), shared, t, &mut out[r], &mut status[i..i + 1]).0 {
                    redo(kernel, 0, ins, out, status, first + i, i);
                }
            }
        })
    }

    /// A point kernel: a shared matrix through [`affine_all`] (when it is
    /// valid), quaternions (shared or per point) through [`quat_all`]
    /// (unless a shared one is undecided); the rest through the twin loop.
    fn points(kernel: crate::Kernel, spec: &KernelSpec, ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        let add = ins.len() == 3;
        if st.is_empty() {
            return;
        }
        if !ins[0].broadcast {
            if kernel == crate::Kernel::RigidMatrix {
                if ins[1].broadcast {
                    let m = mat3_from_rows(&ins[1].data[..9]);
                    let st_base = matrix_check(m);
                    let t_ok = !ins[2].broadcast || load3(&ins[2].data[..3]).is_finite();
                    if st_base & INVALID == 0 && t_ok {
                        let rows: [R; 9] = ins[1].data[..9].try_into().expect("nine scalars");
                        let f = if ins[2].broadcast { affine_all::<true> } else { affine_all::<false> };
                        return f(&rows, ins[0].data, ins[2], outs[0], st, first, st_base);
                    }
                }
            } else {
                let done = if add {
                    quat_all::<true>(kernel, ins, outs[0], st, first)
                } else {
                    quat_all::<false>(kernel, ins, outs[0], st, first)
                };
                if done {
                    return;
                }
            }
        }
        // Rare shapes (one point against many rotations, an invalid shared
        // matrix or translation, a matrix per point): the generic twin loop.
        match ins.len() {
            2 => crate::cpu::run_range::<R, _, 2, 1>(0, <R as crate::Real>::twin(kernel), spec, ins, outs, st, first),
            _ => crate::cpu::run_range::<R, _, 3, 1>(0, <R as crate::Real>::twin(kernel), spec, ins, outs, st, first),
        }
    }

    /// `N` elements of `K` scalars as lanes (see [`Aos::load`]), or `N`
    /// copies of one shared element (`one`).
    #[inline(always)]
    fn lanes<const N: usize, const K: usize>(io: Io, s: &[R], one: bool) -> [[R; N]; K] {
        if one { std::array::from_fn(|k| [s[k]; N]) } else { R::load::<N, K>(io, s) }
    }

    /// `N` powers q^t, the power twin per lane (q on its w ≥ 0 branch, the
    /// angle scaled by t). `ins` is q (4 raw scalars per element) and t
    /// (one), each with whether it is one shared element (see [`block`]). A lane is left
    /// to the twin (returned `true`) when quat_check would be [`undecided`]
    /// on q or when t is not finite; every other lane's status is NON_UNIT
    /// or 0, as the twin's.
    #[inline(always)]
    fn power_lanes<const N: usize>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        let rq = lanes::<N, 4>(io, ins[0].0, ins[0].1);
        let [t] = lanes::<N, 1>(io, ins[1].0, ins[1].1);
        let st = &mut st[..N];
        let mut r = [[0.0; N]; 4];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            let (u, n2) = normalize([rq[0][j], rq[1][j], rq[2][j], rq[3][j]]);
            let c = if flips(u[0], u[1], u[2], u[3]) { u.map(|x| -x) } else { u };
            // |v| summed as glam's Vec3 length.
            let len = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            let (f, ch) = interp::power_weights(len, c[3], t[j]);
            for k in 0..3 {
                r[k][j] = c[k] * f;
            }
            r[3][j] = ch;
            st[j] = if non_unit(n2) { NON_UNIT } else { 0 };
            redo[j] = undecided(n2) || !t[j].is_finite();
            any |= redo[j];
        }
        R::store(io, o, &r);
        (any, redo)
    }

    lane_kernel!(
        /// Block function of `power`: `power_lanes` over the range.
        power, Power, power_lanes
    );

    /// The rotation angle 2 atan2(|v|, |w|) of the unit quaternion x, y,
    /// z, w, in [0, π], |v| summed as glam's Vec3 length (the magnitude
    /// and distance twins' arithmetic).
    #[inline(always)]
    fn angle(x: R, y: R, z: R, w: R) -> R {
        2.0 * trig::atan2_poly((x * x + y * y + z * z).sqrt(), w.abs())
    }

    /// `N` rotation angles 2 atan2(|v|, |w|) of quaternions (4 raw scalars
    /// each, see [`block`]): the magnitude twin's arithmetic per lane (bit
    /// for bit its result for unit quaternions). Lanes quat_check would be
    /// [`undecided`] on are left to the twin.
    #[inline(always)]
    fn magnitude_lanes<const N: usize>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        let ([x, y, z, w], n2) = normalize_lanes(lanes::<N, 4>(io, ins[0].0, ins[0].1));
        let o = &mut o[..N];
        let st = &mut st[..N];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            o[j] = angle(x[j], y[j], z[j], w[j]);
            st[j] = u32::from(non_unit(n2[j])) * NON_UNIT;
            redo[j] = undecided(n2[j]);
            any |= redo[j];
        }
        (any, redo)
    }

    lane_kernel!(
        /// Block function of `magnitude`: `magnitude_lanes` over the range.
        magnitude, Magnitude, magnitude_lanes
    );

    /// `N` quaternions (4 raw scalars each, see [`block`]) through
    /// quat_check's arithmetic (normalized where NON_UNIT, sign kept), then
    /// conjugated when `CONJ`: the normalize twin's and the invert twin's
    /// results per lane (bit for bit for unit quaternions). Lanes
    /// quat_check would be [`undecided`] on are left to the twin.
    #[inline(always)]
    fn unit_lanes<const N: usize, const CONJ: bool>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        let (mut q, n2) = normalize_lanes(lanes::<N, 4>(io, ins[0].0, ins[0].1));
        let st = &mut st[..N];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            if CONJ {
                for c in q.iter_mut().take(3) {
                    c[j] = -c[j];
                }
            }
            st[j] = u32::from(non_unit(n2[j])) * NON_UNIT;
            redo[j] = undecided(n2[j]);
            any |= redo[j];
        }
        R::store(io, o, &q);
        (any, redo)
    }

    /// [`unit_lanes`] without the conjugate.
    #[inline(always)]
    fn normalize_only_lanes<const N: usize>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        unit_lanes::<N, false>(io, ins, o, st)
    }

    /// [`unit_lanes`] with the conjugate.
    #[inline(always)]
    fn invert_lanes<const N: usize>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        unit_lanes::<N, true>(io, ins, o, st)
    }

    lane_kernel!(
        /// Block function of `normalize`: `unit_lanes` over the range.
        normalize_quats, Normalize, normalize_only_lanes
    );

    lane_kernel!(
        /// Block function of `invert`: `unit_lanes` (conjugated) over the range.
        invert, Invert, invert_lanes
    );

    /// `N` angles between rotations a and b (4 raw scalars each, either one
    /// shared, see [`block`]): the angle of conj(a) b, 2 atan2(|v|, |w|),
    /// as the distance twin, the product by [`product`] (within the GPU
    /// tolerance of the twin).
    /// Lanes quat_check would be [`undecided`] on, for a or b, are left to
    /// the twin.
    #[inline(always)]
    fn distance_lanes<const N: usize>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        let ([x0, y0, z0, w0], na2) = normalize_lanes(lanes::<N, 4>(io, ins[0].0, ins[0].1));
        let ([x1, y1, z1, w1], nb2) = normalize_lanes(lanes::<N, 4>(io, ins[1].0, ins[1].1));
        let o = &mut o[..N];
        let st = &mut st[..N];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            let [x, y, z, w] = product([-x0[j], -y0[j], -z0[j], w0[j]], [x1[j], y1[j], z1[j], w1[j]]);
            o[j] = angle(x, y, z, w);
            st[j] = u32::from(non_unit(na2[j]) | non_unit(nb2[j])) * NON_UNIT;
            redo[j] = undecided(na2[j]) | undecided(nb2[j]);
            any |= redo[j];
        }
        (any, redo)
    }

    lane_kernel!(
        /// Block function of `distance`: `distance_lanes` over the range.
        distance, Distance, distance_lanes
    );

    /// `N` quaternions (4 raw scalars each, see [`block`]) through the
    /// convert twin's quat_check and canonical sign, as lanes x, y, z, w,
    /// with quat_check's status per lane (NON_UNIT or 0) in `st`; returns
    /// the lanes quat_check would be [`undecided`] on (the twin redoes
    /// them) as [`block`] takes them.
    #[inline(always)]
    fn canonical_lanes<const N: usize>(io: Io, q: (&[R], bool), st: &mut [u32]) -> ([[R; N]; 4], (bool, [bool; N])) {
        let ([x, y, z, w], n2) = normalize_lanes(lanes::<N, 4>(io, q.0, q.1));
        let st = &mut st[..N];
        let mut c = [[0.0; N]; 4];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            // Times -1 is negation, bit for bit (NaN lanes are redone).
            let s = if flips(x[j], y[j], z[j], w[j]) { -1.0 } else { 1.0 };
            c[0][j] = s * x[j];
            c[1][j] = s * y[j];
            c[2][j] = s * z[j];
            c[3][j] = s * w[j];
            st[j] = u32::from(non_unit(n2[j])) * NON_UNIT;
            redo[j] = undecided(n2[j]);
            any |= redo[j];
        }
        (c, (any, redo))
    }

    /// Where a `convert_*` job's elements come from, decided once per job
    /// from its kernel and option word; each carries its angle scale (1,
    /// or radians per degree).
    #[derive(Clone, Copy)]
    enum FromRep {
        Quat,
        AxisAngle(R),
        Rotvec(R),
        Euler(rep::EulerInAxes, R),
        /// A matrix, made a rotation by its polar factor (ORTHO_SVD) when
        /// set, else taken as given (ORTHO_NONE).
        Matrix(bool),
    }

    /// What a `convert_*` job writes, with its angle scale (1, or degrees
    /// per radian).
    #[derive(Clone, Copy)]
    enum ToRep {
        Quat,
        AxisAngle(R),
        Rotvec(R),
        Euler(rep::EulerAxes, R),
        Matrix,
    }

    /// The lane loops' reading of `kernel`'s option word `flags`, or None
    /// where the twin loop runs it (a matrix made a rotation by the
    /// cross-product method).
    fn conversion(kernel: crate::Kernel, flags: u32) -> Option<(FromRep, ToRep)> {
        use crate::kernel::Elem;
        use crate::rep::flags::{DEGREES, IN_ALT, ORTHO_NONE, ORTHO_SHIFT, ORTHO_SVD, OUT_ALT};
        let spec = kernel.spec();
        let (to_rad, to_deg) = if flags & DEGREES != 0 { (rep::DEG, rep::RAD_TO_DEG) } else { (1.0, 1.0) };
        let alt_in = flags & IN_ALT != 0;
        let alt_out = flags & OUT_ALT != 0;
        let from = match spec.inputs[0] {
            Elem::Quat if alt_in => FromRep::AxisAngle(to_rad),
            Elem::Quat => FromRep::Quat,
            Elem::Vec3 if alt_in => FromRep::Euler(rep::euler_in_axes(flags & 31), to_rad),
            Elem::Vec3 => FromRep::Rotvec(to_rad),
            Elem::Mat3 => match (flags >> ORTHO_SHIFT) & 3 {
                ORTHO_NONE => FromRep::Matrix(false),
                ORTHO_SVD => FromRep::Matrix(true),
                _ => return None,
            },
            _ => return None,
        };
        let to = match spec.outputs[0] {
            Elem::Quat if alt_out => ToRep::AxisAngle(to_deg),
            Elem::Quat => ToRep::Quat,
            Elem::Vec3 if alt_out => ToRep::Euler(rep::euler_axes((flags >> 5) & 31), to_deg),
            Elem::Vec3 => ToRep::Rotvec(to_deg),
            Elem::Mat3 => ToRep::Matrix,
            Elem::Real => return None,
        };
        Some((from, to))
    }

    /// `N` 3-vectors (rotation vectors or Euler angles, see [`block`]) as
    /// canonical unit quaternions by `quat` (the twin's own function of
    /// the three scalars); status 0, and the non-finite lanes left to the
    /// twin.
    #[inline(always)]
    fn vec3_canonical_lanes<const N: usize>(io: Io, v: (&[R], bool), st: &mut [u32], quat: impl Fn(R, R, R) -> [R; 4]) -> ([[R; N]; 4], (bool, [bool; N])) {
        let [x, y, z] = lanes::<N, 3>(io, v.0, v.1);
        let st = &mut st[..N];
        let mut c = [[0.0; N]; 4];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            let q = quat(x[j], y[j], z[j]);
            let s = if flips(q[0], q[1], q[2], q[3]) { -1.0 } else { 1.0 };
            for k in 0..4 {
                c[k][j] = s * q[k];
            }
            st[j] = 0;
            redo[j] = probe(x[j]) + probe(y[j]) + probe(z[j]) != 0.0;
            any |= redo[j];
        }
        (c, (any, redo))
    }

    /// `N` axis-angle pairs (x, y, z, angle; the angle times `scale`) as
    /// canonical unit quaternions by the twin's `rep::axis_angle_quat`,
    /// NON_UNIT for an axis whose |axis|² is off 1 by more than UNIT_TOL.
    /// Non-finite lanes and axes of |axis|² below ZERO_NORM2 are left to
    /// the twin.
    #[inline(always)]
    fn axis_angle_canonical_lanes<const N: usize>(io: Io, e: (&[R], bool), st: &mut [u32], scale: R) -> ([[R; N]; 4], (bool, [bool; N])) {
        let [x, y, z, a] = lanes::<N, 4>(io, e.0, e.1);
        let st = &mut st[..N];
        let mut c = [[0.0; N]; 4];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            let (q, n2) = rep::axis_angle_quat(x[j], y[j], z[j], scale * a[j]);
            let s = if flips(q[0], q[1], q[2], q[3]) { -1.0 } else { 1.0 };
            for k in 0..4 {
                c[k][j] = s * q[k];
            }
            st[j] = u32::from((n2 - 1.0).abs() > UNIT_TOL_R) * NON_UNIT;
            redo[j] = (probe(x[j]) + probe(y[j]) + probe(z[j]) + probe(a[j]) != 0.0) | (n2 < ZERO_NORM2 as R);
            any |= redo[j];
        }
        (c, (any, redo))
    }

    /// `N` canonical unit quaternions `c` (lanes x, y, z, w) written as
    /// `to` into `o`, as the convert twin's `quat_to_rep` (its own scalar
    /// functions, so bit for bit); Euler angles add GIMBAL_LOCK to `st`.
    #[inline(always)]
    fn store_rep<const N: usize>(io: Io, to: ToRep, c: &[[R; N]; 4], o: &mut [R], st: &mut [u32]) {
        let [x, y, z, w] = c;
        match to {
            ToRep::Quat => R::store(io, o, c),
            ToRep::AxisAngle(scale) => {
                let mut r = [[0.0; N]; 4];
                for j in 0..N {
                    let e = rep::axis_angle_of(x[j], y[j], z[j], w[j]);
                    for k in 0..3 {
                        r[k][j] = e[k];
                    }
                    r[3][j] = scale * e[3];
                }
                R::store(io, o, &r);
            }
            ToRep::Rotvec(scale) => {
                let mut r = [[0.0; N]; 3];
                for j in 0..N {
                    let v = rep::rotvec_of(x[j], y[j], z[j], w[j]);
                    for k in 0..3 {
                        r[k][j] = scale * v[k];
                    }
                }
                R::store(io, o, &r);
            }
            ToRep::Euler(ax, scale) => {
                let (qw, qi, qj, qk) = (&c[3], &c[ax.i], &c[ax.j], &c[ax.k]);
                let st = &mut st[..N];
                let mut r = [[0.0; N]; 3];
                for j in 0..N {
                    let (e, lock) = rep::euler_of(ax, qw[j], qi[j], qj[j], qk[j]);
                    for k in 0..3 {
                        r[k][j] = scale * e[k];
                    }
                    st[j] |= lock;
                }
                R::store(io, o, &r);
            }
            ToRep::Matrix => {
                let o = &mut o[..9 * N];
                for j in 0..N {
                    o[9 * j..9 * j + 9].copy_from_slice(&rows9(x[j], y[j], z[j], w[j]));
                }
            }
        }
    }

    /// `N` elements of a `convert_*` kernel: read as `from` into
    /// canonical unit quaternions with the twin's status, then written as
    /// `to` ([`store_rep`]); returns the lanes left to the twin, as
    /// [`block`] takes them.
    #[inline(always)]
    fn convert_lanes<const N: usize>(io: Io, from: FromRep, to: ToRep, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        let (c, redo) = match from {
            FromRep::Quat => canonical_lanes::<N>(io, ins[0], st),
            FromRep::AxisAngle(scale) => axis_angle_canonical_lanes::<N>(io, ins[0], st, scale),
            FromRep::Rotvec(scale) => vec3_canonical_lanes::<N>(io, ins[0], st, #[inline(always)] |x, y, z| rep::rotvec_quat(scale * x, scale * y, scale * z)),
            FromRep::Euler(ax, scale) => vec3_canonical_lanes::<N>(io, ins[0], st, #[inline(always)] |x, y, z| rep::euler_quat(ax, scale * x, scale * y, scale * z)),
            FromRep::Matrix(polar) => matrix_canonical_lanes::<N>(io, ins[0], st, polar),
        };
        store_rep::<N>(io, to, &c, o, st);
        redo
    }

    /// A `convert_*` kernel over the range: [`convert_lanes`] where
    /// [`conversion`] reads the option word, else the twin loop.
    #[allow(clippy::redundant_closure)] // the closures are inlined, fn items are not
    fn convert(kernel: crate::Kernel, flags: u32, spec: &KernelSpec, ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        let Some((from, to)) = conversion(kernel, flags) else {
            return crate::cpu::run_range::<R, _, 1, 1>(flags, <R as crate::Real>::twin(kernel), spec, ins, outs, st, first);
        };
        // Closures marked to inline, as in `lane_kernel!`.
        all(
            kernel,
            flags,
            #[inline(always)] |io, a, o, s| convert_lanes::<LANES>(io, from, to, a, o, s),
            #[inline(always)] |io, a, o, s| convert_lanes::<1>(io, from, to, a, o, s),
            ins,
            outs[0],
            st,
            first,
        )
    }

    /// The block functions of the `convert_*` kernels: [`convert`] with the
    /// kernel named.
    macro_rules! convert_kernels {
        ($($name:ident: $kernel:ident),* $(,)?) => {$(
            #[doc = concat!("Block function of `", stringify!($name), "`: the `convert_*` lane loops on it (the twin loop for the cross-product method).")]
            pub fn $name(flags: u32, spec: &KernelSpec, ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
                convert(crate::Kernel::$kernel, flags, spec, ins, outs, st, first)
            }
        )*};
    }

    convert_kernels!(
        convert_quat_quat: ConvertQuatQuat,
        convert_quat_vec3: ConvertQuatVec3,
        convert_quat_mat3: ConvertQuatMat3,
        convert_vec3_quat: ConvertVec3Quat,
        convert_vec3_vec3: ConvertVec3Vec3,
        convert_vec3_mat3: ConvertVec3Mat3,
        convert_mat3_quat: ConvertMat3Quat,
        convert_mat3_vec3: ConvertMat3Vec3,
        convert_mat3_mat3: ConvertMat3Mat3,
    );

    /// `N` shortest-arc slerps: the interpolate twin's `slerp`, per lane,
    /// without its rare branches. `ins` is a and b (4 raw scalars per
    /// element) and t (one), each with whether it is one shared element
    /// (see [`block`]). A t outside [0, 1] is clamped onto an end and flagged
    /// OUT_OF_RANGE, and the ends are exact (a, and b in a's hemisphere),
    /// as in the twin. A lane is left to the twin (returned `true`) when
    /// quat_check would be [`undecided`] on a or b, when a · b is so near 0
    /// that the order of its sum could pick the other hemisphere, or when t
    /// is not finite.
    #[inline(always)]
    fn slerp_lanes<const N: usize>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        let (ra, rb) = (lanes::<N, 4>(io, ins[0].0, ins[0].1), lanes::<N, 4>(io, ins[1].0, ins[1].1));
        let [t] = lanes::<N, 1>(io, ins[2].0, ins[2].1);
        let st = &mut st[..N];
        let mut r = [[0.0; N]; 4];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            let (ua, na2) = normalize([ra[0][j], ra[1][j], ra[2][j], ra[3][j]]);
            let (ub, nb2) = normalize([rb[0][j], rb[1][j], rb[2][j], rb[3][j]]);
            // b into a's hemisphere, then the twin's slerp.
            let d = (ua[0] * ub[0] + ua[1] * ub[1]) + (ua[2] * ub[2] + ua[3] * ub[3]);
            let ub = if interp::joins_negated(ua, ub, d) { ub.map(|c| -c) } else { ub };
            // The twin's half arc: the midpoint, cos H - 1 and the weights.
            let mut p2 = 0.0;
            for c in 0..4 {
                let s = ua[c] + ub[c];
                p2 += s * s;
            }
            let p = p2.sqrt();
            let inv_p = 1.0 / p;
            // The twin clamps a t outside [0, 1] (flagging it) onto an end.
            let tc = t[j].clamp(0.0, 1.0);
            let lower = tc < 0.5;
            let h = if lower { 2.0 * tc } else { 2.0 * tc - 1.0 };
            // Exactly a at t = 0 and b at t = 1 (weights 1 and 0), not
            // normalized again, as the twin.
            let (fu, fh) = interp::sin_ratios(1.0 - h, h, 0.5 * p - 1.0);
            for k in 0..4 {
                let m = (ua[k] + ub[k]) * inv_p;
                let (e0, e1) = if lower { (ua[k], m) } else { (m, ub[k]) };
                r[k][j] = e0 * fu + e1 * fh;
            }
            let non_unit = non_unit(na2) || non_unit(nb2);
            let out_of_range = t[j] < 0.0 || t[j] > 1.0;
            st[j] = if non_unit { NON_UNIT } else { 0 } | if out_of_range { OUT_OF_RANGE } else { 0 };
            // Near d = 0 the order of the sum could flip the hemisphere.
            let hemisphere_tie = d.abs() < 64.0 * R::EPSILON;
            redo[j] = undecided(na2) || undecided(nb2) || hemisphere_tie || !t[j].is_finite();
            any |= redo[j];
        }
        R::store(io, o, &r);
        (any, redo)
    }

    /// `N` lerps (`NORM` false) or normalized lerps of b brought into a's
    /// hemisphere (`NORM`): the interpolate twin's `lerp` and `nlerp` per
    /// lane, t outside [0, 1] clamped and flagged OUT_OF_RANGE as there.
    /// `ins` as [`slerp_lanes`] takes them. Left to the twin: lanes
    /// quat_check would be [`undecided`] on, a non-finite t, a · b within
    /// rounding of 0 (nlerp), and a lerp whose |r|² is below 4 ZERO_NORM2
    /// (the twin flags those under ZERO_NORM2 DEGENERATE).
    #[inline(always)]
    fn lerp_lanes<const N: usize, const NORM: bool>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        let (ra, rb) = (lanes::<N, 4>(io, ins[0].0, ins[0].1), lanes::<N, 4>(io, ins[1].0, ins[1].1));
        let [t] = lanes::<N, 1>(io, ins[2].0, ins[2].1);
        let st = &mut st[..N];
        let mut r = [[0.0; N]; 4];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            let (ua, na2) = normalize([ra[0][j], ra[1][j], ra[2][j], ra[3][j]]);
            let (ub, nb2) = normalize([rb[0][j], rb[1][j], rb[2][j], rb[3][j]]);
            let d = (ua[0] * ub[0] + ua[1] * ub[1]) + (ua[2] * ub[2] + ua[3] * ub[3]);
            let ub = if NORM && interp::joins_negated(ua, ub, d) { ub.map(|c| -c) } else { ub };
            let tc = t[j].clamp(0.0, 1.0);
            let v: [R; 4] = std::array::from_fn(|k| ua[k] * (1.0 - tc) + ub[k] * tc);
            let n2 = norm2(v);
            let len = if NORM { n2.sqrt() } else { 1.0 };
            for k in 0..4 {
                r[k][j] = v[k] / len;
            }
            let non_unit = non_unit(na2) || non_unit(nb2);
            let out_of_range = t[j] < 0.0 || t[j] > 1.0;
            st[j] = (u32::from(non_unit) * NON_UNIT) | (u32::from(out_of_range) * OUT_OF_RANGE);
            let tie = NORM && d.abs() < 64.0 * R::EPSILON;
            // (The twin flags a lerp below ZERO_NORM2 DEGENERATE.)
            let near_zero = !NORM && n2 < 4.0 * ZERO_NORM2 as R;
            redo[j] = undecided(na2) || undecided(nb2) || tie || near_zero || !t[j].is_finite();
            any |= redo[j];
        }
        R::store(io, o, &r);
        (any, redo)
    }

    /// `N` rotation matrices, row-major, of quaternions (4 raw scalars
    /// each, see [`block`]): the twin's glam `Mat3::from_quat` per lane, in
    /// its order of operations (bit for bit the twin's for unit
    /// quaternions). Lanes quat_check would be [`undecided`] on (non-finite,
    /// zero, overflowing, at the non-unit threshold) are left to the twin.
    #[inline(always)]
    fn matrix_lanes<const N: usize>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        let ([x, y, z, w], n2) = normalize_lanes(lanes::<N, 4>(io, ins[0].0, ins[0].1));
        let o = &mut o[..9 * N];
        let st = &mut st[..N];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            o[9 * j..9 * j + 9].copy_from_slice(&rows9(x[j], y[j], z[j], w[j]));
            st[j] = u32::from(non_unit(n2[j])) * NON_UNIT;
            redo[j] = undecided(n2[j]);
            any |= redo[j];
        }
        (any, redo)
    }

    lane_kernel!(
        /// Block function of `quat_to_matrix`: `matrix_lanes` over the range.
        quat_to_matrix, QuatToMatrix, matrix_lanes
    );

    /// The Hamilton product a b of quaternions x, y, z, w, summed in
    /// pairs, as glam's SSE2 `Quat * Quat` (its f32 version on x86-64)
    /// does.
    #[inline(always)]
    fn product(a: [R; 4], b: [R; 4]) -> [R; 4] {
        let ([x0, y0, z0, w0], [x1, y1, z1, w1]) = (a, b);
        [
            (w0 * x1 + x0 * w1) + (y0 * z1 - z0 * y1),
            (w0 * y1 - x0 * z1) + (y0 * w1 + z0 * x1),
            (w0 * z1 + x0 * y1) + (z0 * w1 - y0 * x1),
            (w0 * w1 - x0 * x1) - (y0 * y1 + z0 * z1),
        ]
    }

    /// `N` Hamilton products a b (b applied first) of normalized a and b
    /// (4 raw scalars each, either one shared, see [`block`]), per lane.
    /// Lanes quat_check would be [`undecided`] on, for a or b, are left to
    /// the twin.
    #[inline(always)]
    fn compose_lanes<const N: usize>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        let ([x0, y0, z0, w0], na2) = normalize_lanes(lanes::<N, 4>(io, ins[0].0, ins[0].1));
        let ([x1, y1, z1, w1], nb2) = normalize_lanes(lanes::<N, 4>(io, ins[1].0, ins[1].1));
        let mut r = [[0.0; N]; 4];
        let st = &mut st[..N];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            let q = product([x0[j], y0[j], z0[j], w0[j]], [x1[j], y1[j], z1[j], w1[j]]);
            for k in 0..4 {
                r[k][j] = q[k];
            }
            st[j] = u32::from(non_unit(na2[j]) | non_unit(nb2[j])) * NON_UNIT;
            redo[j] = undecided(na2[j]) | undecided(nb2[j]);
            any |= redo[j];
        }
        R::store(io, o, &r);
        (any, redo)
    }

    lane_kernel!(
        /// Block function of `compose`: `compose_lanes` over the range.
        compose, Compose, compose_lanes
    );

    /// `N` canonical quaternions of row-major matrices (9 raw scalars each,
    /// see [`block`]), made rotations first by the polar factor when
    /// `polar` (the twin's `polar_step`s per lane, each lane stopping
    /// where the twin's iteration does); the status by matrix_check's
    /// arithmetic, then [`shepperd_lanes`]. Left to the twin: lanes that
    /// are not finite, whose determinant is below a hair above
    /// SINGULAR_TOL (singular matrices and reflections among them), or
    /// whose orthogonality error is within a hair of ORTHO_TOL.
    #[inline(always)]
    fn matrix_canonical_lanes<const N: usize>(io: Io, ins: (&[R], bool), st: &mut [u32], polar: bool) -> ([[R; N]; 4], (bool, [bool; N])) {
        let mut m = lanes::<N, 9>(io, ins.0, ins.1);
        let st = &mut st[..N];
        let mut redo = [false; N];
        let mut any = false;
        for j in 0..N {
            let rows: [[R; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|k| m[3 * i + k][j]));
            let pr = rows.iter().flatten().fold(0.0, |a, &x| a + probe(x));
            // matrix_check: the plain determinant (a lane where its error
            // bound reaches SINGULAR_TOL is left to the twin, which then
            // takes det_rows), and max |M Mᵀ - I| (entry (i, k) is row i ·
            // row k).
            let (det, bound) = det_plain(rows);
            // (Bitwise | and &, and a select for max, below: branch-free,
            // so the lanes stay in vectors.)
            let mut e: R = 0.0;
            for (i, a) in rows.iter().enumerate() {
                for (k, b) in rows.iter().enumerate() {
                    let d = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] - if i == k { 1.0 } else { 0.0 }).abs();
                    e = if d > e { d } else { e };
                }
            }
            let singular = SINGULAR_TOL as R;
            // (A NaN margin, from a det and bound that overflow, is redone.)
            let margin = det - bound;
            redo[j] = (pr != 0.0) | margin.is_nan() | (margin < singular * (1.0 + 1e-3)) | ((e - ORTHO_TOL_R).abs() <= ORTHO_TOL_R * 1e-3);
            any |= redo[j];
            st[j] = u32::from(e > ORTHO_TOL_R) * NON_ORTHOGONAL;
        }
        if polar {
            polar_lanes(&mut m);
        }
        (shepperd_lanes(&m), (any, redo))
    }

    /// The polar factor of `N` row-major matrices (lanes of their 9
    /// scalars): the twin's `polar_rows` per lane, [`polar_step`]s while
    /// any lane's iteration goes on, each lane kept as it is once the
    /// twin's would have stopped.
    #[inline(always)]
    fn polar_lanes<const N: usize>(m: &mut [[R; N]; 9]) {
        let mut done = [false; N];
        for _ in 0..20 {
            for j in 0..N {
                let rows: [[R; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|k| m[3 * i + k][j]));
                let (n, delta) = polar_step(rows);
                for k in 0..9 {
                    m[k][j] = if done[j] { m[k][j] } else { n[k / 3][k % 3] };
                }
                done[j] |= delta < POLAR_TOL2;
            }
            if done.iter().all(|&d| d) {
                break;
            }
        }
    }

    /// Shepperd's pivot of `N` row-major matrices (lanes of their 9
    /// scalars) by selects, in the twin's order of operations, then
    /// normalized and made canonical.
    #[inline(always)]
    fn shepperd_lanes<const N: usize>(m: &[[R; N]; 9]) -> [[R; N]; 4] {
        let mut r = [[0.0; N]; 4];
        for j in 0..N {
            let [m00, m01, m02, m10, m11, m12, m20, m21, m22]: [R; 9] = std::array::from_fn(|k| m[k][j]);
            // Shepperd: the largest of the trace and the diagonal pivots.
            let tr = m00 + m11 + m22;
            let p0 = (tr >= m00) & (tr >= m11) & (tr >= m22);
            let p1 = !p0 & (m00 >= m11) & (m00 >= m22);
            let p2 = !p0 & !p1 & (m11 >= m22);
            let q0 = [m21 - m12, m02 - m20, m10 - m01, 1.0 + tr];
            let q1 = [1.0 + m00 - m11 - m22, m01 + m10, m02 + m20, m21 - m12];
            let q2 = [m01 + m10, 1.0 + m11 - m00 - m22, m12 + m21, m02 - m20];
            let q3 = [m02 + m20, m12 + m21, 1.0 + m22 - m00 - m11, m10 - m01];
            // The pivot's vector by bit masks (exactly one is all ones): a
            // chain of selects would keep the compiler from vectorizing.
            let masks = [p0, p1, p2, !(p0 | p1 | p2)].map(|p| if p { !0 } else { 0 });
            let q: [R; 4] = std::array::from_fn(|k| {
                let each = [q0[k], q1[k], q2[k], q3[k]];
                R::from_bits(each.iter().zip(masks).fold(0, |acc, (x, m)| acc | (x.to_bits() & m)))
            });
            let len = norm2(q).sqrt();
            let [qx, qy, qz, qw] = q.map(|c| c / len);
            // Times -1 is negation, bit for bit.
            let sign = if flips(qx, qy, qz, qw) { -1.0 } else { 1.0 };
            for (k, c) in [qx, qy, qz, qw].into_iter().enumerate() {
                r[k][j] = c * sign;
            }
        }
        r
    }

    /// [`matrix_canonical_lanes`] stored as quaternions.
    #[inline(always)]
    fn matrix_quat_lanes<const N: usize>(io: Io, ins: &[(&[R], bool)], o: &mut [R], st: &mut [u32]) -> (bool, [bool; N]) {
        let (q, redo) = matrix_canonical_lanes::<N>(io, ins[0], st, false);
        R::store(io, o, &q);
        redo
    }

    lane_kernel!(
        /// Block function of `matrix_to_quat`: `matrix_quat_lanes` over the
        /// range.
        matrix_to_quat, MatrixToQuat, matrix_quat_lanes
    );

    /// Element range `lo..hi` of this call's range of argument `arg` (its
    /// one element when broadcast), `w` scalars per element.
    #[inline(always)]
    fn span<'a>(arg: Arg<'a, R>, w: usize, first: usize, lo: usize, hi: usize) -> &'a [R] {
        if arg.broadcast { &arg.data[..w] } else { &arg.data[(first + lo) * w..(first + hi) * w] }
    }

    /// A lane loop on the `N` elements from `lo` (each input's scalars for
    /// them, or its one shared element), then `kernel`'s twin on the lanes
    /// it leaves.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn block<const N: usize>(
        kernel: crate::Kernel,
        flags: u32,
        io: Io,
        lanes: &impl Fn(Io, &[(&[R], bool)], &mut [R], &mut [u32]) -> (bool, [bool; N]),
        ins: &[Arg<'_, R>],
        out: &mut [R],
        status: &mut [u32],
        first: usize,
        lo: usize,
    ) {
        let spec = kernel.spec();
        let hi = lo + N;
        let mut args = [(&[][..], false); crate::kernel::MAX_IO];
        for (k, (a, e)) in ins.iter().zip(spec.inputs).enumerate() {
            args[k] = (span(*a, e.width(), first, lo, hi), a.broadcast);
        }
        let w = spec.outputs[0].width();
        let (any, lane) = lanes(io, &args[..ins.len()], &mut out[w * lo..w * hi], &mut status[lo..hi]);
        if any {
            for (j, _) in lane.iter().enumerate().filter(|(_, &l)| l) {
                redo(kernel, flags, ins, out, status, first + lo + j, lo + j);
            }
        }
    }

    /// A lane loop over `status`'s range: [`block`]s of [`LANES`] (`wide`),
    /// then the tail one lane at a time (`one`, the very same arithmetic, so
    /// a result does not depend on where a range starts), compiled for AVX2
    /// where the CPU has it (see `cpu::aos::simd`; `wide` and `one` must be
    /// closures marked `#[inline(always)]`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn all(
        kernel: crate::Kernel,
        flags: u32,
        wide: impl Fn(Io, &[(&[R], bool)], &mut [R], &mut [u32]) -> (bool, [bool; LANES]),
        one: impl Fn(Io, &[(&[R], bool)], &mut [R], &mut [u32]) -> (bool, [bool; 1]),
        ins: &[Arg<'_, R>],
        out: &mut [R],
        status: &mut [u32],
        first: usize,
    ) {
        simd(#[inline(always)] |io| blocks(io, kernel, flags, &wide, &one, ins, out, status, first))
    }

    /// [`all`]'s loop, moving blocks by `io`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn blocks(
        io: Io,
        kernel: crate::Kernel,
        flags: u32,
        wide: &impl Fn(Io, &[(&[R], bool)], &mut [R], &mut [u32]) -> (bool, [bool; LANES]),
        one: &impl Fn(Io, &[(&[R], bool)], &mut [R], &mut [u32]) -> (bool, [bool; 1]),
        ins: &[Arg<'_, R>],
        out: &mut [R],
        status: &mut [u32],
        first: usize,
    ) {
        let n = status.len();
        let blocks = n / LANES;
        for b in 0..blocks {
            block::<LANES>(kernel, flags, io, wide, ins, out, status, first, b * LANES);
        }
        for i in blocks * LANES..n {
            block::<1>(kernel, flags, io, one, ins, out, status, first, i);
        }
    }

    /// Block function of `interpolate`: shortest-arc slerp through
    /// `slerp_lanes`, lerp and nlerp through `lerp_lanes`, every other
    /// method (long-arc slerp, matrix and Euler lerps) through the twin
    /// loop.
    #[allow(clippy::redundant_closure)] // the closures are inlined, fn items are not
    pub fn interpolate(flags: u32, spec: &KernelSpec, ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        // Closures marked to inline, as in `lane_kernel!`.
        let kernel = crate::Kernel::Interpolate;
        if flags == interp::SLERP {
            all(
                kernel,
                flags,
                #[inline(always)] |io, a, o, s| slerp_lanes::<LANES>(io, a, o, s),
                #[inline(always)] |io, a, o, s| slerp_lanes::<1>(io, a, o, s),
                ins,
                outs[0],
                st,
                first,
            )
        } else if flags == interp::NLERP {
            all(
                kernel,
                flags,
                #[inline(always)] |io, a, o, s| lerp_lanes::<LANES, true>(io, a, o, s),
                #[inline(always)] |io, a, o, s| lerp_lanes::<1, true>(io, a, o, s),
                ins,
                outs[0],
                st,
                first,
            )
        } else if flags == interp::LERP {
            all(
                kernel,
                flags,
                #[inline(always)] |io, a, o, s| lerp_lanes::<LANES, false>(io, a, o, s),
                #[inline(always)] |io, a, o, s| lerp_lanes::<1, false>(io, a, o, s),
                ins,
                outs[0],
                st,
                first,
            )
        } else {
            crate::cpu::run_range::<R, _, 3, 1>(flags, <R as crate::Real>::twin(crate::Kernel::Interpolate), spec, ins, outs, st, first)
        }
    }

    /// The row-major matrix of the unit quaternion x, y, z, w, in glam's
    /// `Mat3::from_quat` order of operations (as `interp::rows`).
    #[inline(always)]
    fn rows9(x: R, y: R, z: R, w: R) -> [R; 9] {
        let (x2, y2, z2) = (x + x, y + y, z + z);
        let (xx, xy, xz) = (x * x2, x * y2, x * z2);
        let (yy, yz, zz) = (y * y2, y * z2, z * z2);
        let (wx, wy, wz) = (w * x2, w * y2, w * z2);
        [
            1.0 - (yy + zz),
            xy - wz,
            xz + wy,
            xy + wz,
            1.0 - (xx + zz),
            yz - wx,
            xz - wy,
            yz + wx,
            1.0 - (xx + yy),
        ]
    }

    /// The spans of a block's `N` samples, lane by lane: the fields of
    /// `interp::Span`, and `some[l]` false where sample `l`'s track has no
    /// keys (a NaN sample with KEYS_NOT_INCREASING, as the twin's).
    struct Spans<const N: usize> {
        some: [bool; N],
        j: [usize; N],
        j1: [usize; N],
        k0: [usize; N],
        k1: [usize; N],
        h: [R; N],
        st: [u32; N],
    }

    impl<const N: usize> Spans<N> {
        /// No spans yet.
        #[inline(always)]
        fn new() -> Self {
            Spans { some: [false; N], j: [0; N], j1: [0; N], k0: [0; N], k1: [0; N], h: [0.0; N], st: [0; N] }
        }

        /// Lane `l` set to the twin's span `sp`.
        #[inline(always)]
        fn set(&mut self, l: usize, sp: Option<interp::Span>) {
            self.some[l] = sp.is_some();
            if let Some(sp) = sp {
                (self.j[l], self.j1[l], self.k0[l], self.k1[l], self.h[l], self.st[l]) = (sp.j, sp.j1, sp.k0, sp.k1, sp.h, sp.st);
            }
        }
    }

    /// The spans of `N` samples from element `g0` of the job (times `s`)
    /// on track `track`, which holds them all, into `sp` where each one
    /// falls in the usual case: inside the track's time range (of two or
    /// more keys), between the keys its guess from evenly spaced keys
    /// names. There the twin's search (`interp::sample_span`) ends at that
    /// guess, without a branch of its binary search or a status bit, so
    /// this is its very arithmetic, written lane by lane without branches
    /// (the guess's index as an `i32`: the same wherever it is usual, as
    /// the track has fewer than 2^31 keys). Returns which lanes are usual;
    /// the others are for the twin's search: this writes every lane of
    /// `sp`, and those lanes must be set again (as [`block_spans`] does).
    #[inline(always)]
    fn usual_spans<const N: usize>(tables: &[Table<'_, R>], track: usize, s: &[R; N], sp: &mut Spans<N>) -> [bool; N] {
        let times = tables[0].reals();
        let (k0, k1) = interp::track_keys(tables, track);
        let mut usual = [false; N];
        if k1 - k0 < 2 || k1 - k0 > i32::MAX as usize {
            return usual;
        }
        let (t0, tl, b) = (times[k0], times[k1 - 1], k1 - 1);
        let (nb, top) = ((b - k0) as R, (b - k0 - 1) as i32);
        let mut r = [0.0; N];
        let mut off = [0i32; N];
        for l in 0..N {
            r[l] = (s[l] - t0) / (tl - t0);
            off[l] = ((r[l] * nb) as i32).clamp(0, top);
        }
        let (mut ta, mut tb) = ([0.0; N], [0.0; N]);
        for l in 0..N {
            let jg = k0 + off[l] as usize;
            (ta[l], tb[l]) = (times[jg], times[jg + 1]);
        }
        for l in 0..N {
            let sl = s[l];
            usual[l] = sl.is_finite() & (sl >= t0) & (sl <= tl) & (0.0..=1.0).contains(&r[l]) & (ta[l] <= sl) & (tb[l] > sl);
            sp.h[l] = ((sl - ta[l]) / (tb[l] - ta[l])).clamp(0.0, 1.0);
            sp.j[l] = k0 + off[l] as usize;
            sp.j1[l] = sp.j[l] + 1;
            (sp.k0[l], sp.k1[l], sp.st[l], sp.some[l]) = (k0, k1, 0, true);
        }
        usual
    }

    /// The times of `N` samples from element `g0` of the job, and their
    /// spans into `sp`; the track search starts from `track` (a track at
    /// or before the first sample's; it comes back as the first one's).
    /// Each span is [`usual_spans`]'s when all `N` are on one track, else,
    /// and for the lanes that leaves, the twin's own search
    /// `interp::sample_span`. The offsets tables hold a track
    /// ([`tracks_ok`]).
    #[inline(always)]
    fn block_spans<const N: usize>(tables: &[Table<'_, R>], times: Arg<'_, R>, g0: usize, track: &mut usize, sp: &mut Spans<N>) -> [R; N] {
        let soff = tables[3].indices();
        let mut s = [times.data[0]; N];
        if !times.broadcast {
            s.copy_from_slice(&times.data[g0..g0 + N]);
        }
        // The track of the first sample: the last whose first sample is at
        // most g0 (as interp::sample_track finds it; offsets never
        // decrease), walking on from the previous block's.
        let last = soff.len() - 2;
        while *track < last && soff[*track + 1] as usize <= g0 {
            *track += 1;
        }
        let one_track = *track == last || soff[*track + 1] as usize >= g0 + N;
        let usual = if one_track { usual_spans::<N>(tables, *track, &s, sp) } else { [false; N] };
        for l in 0..N {
            if !usual[l] {
                sp.set(l, interp::sample_span(g0 + l, tables, s[l]));
            }
        }
        s
    }

    /// `N` samples of `sample` by slerp or nlerp from element `g0` of the
    /// job, into `out` (4 N scalars) and `status` (N words), `track` as
    /// [`block_spans`] takes it: each sample's span by `block_spans`, its
    /// two keys gathered, then [`slerp_lanes`] or [`lerp_lanes`] on them.
    /// A sample whose track has no keys, and a lane the lanes leave to the
    /// twin, is redone by the twin's `interp::sample_one`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn sample_block<const N: usize>(
        io: Io,
        flags: u32,
        tables: &[Table<'_, R>],
        times: Arg<'_, R>,
        out: &mut [R],
        status: &mut [u32],
        g0: usize,
        track: &mut usize,
    ) {
        let keys = tables[1].reals();
        let mut sp = Spans::<N>::new();
        let s = block_spans::<N>(tables, times, g0, track, &mut sp);
        let mut a = [[0.0; 4]; N];
        let mut b = [[0.0; 4]; N];
        let mut h = [0.0; N];
        for j in 0..N {
            if sp.some[j] {
                a[j] = interp::key(keys, sp.j[j]).to_array();
                b[j] = interp::key(keys, sp.j1[j]).to_array();
                h[j] = sp.h[j];
            }
        }
        let mut st = [0u32; N];
        let ins = [(a.as_flattened(), false), (b.as_flattened(), false), (&h[..], false)];
        let (_, redo) = if flags & 15 == interp::NLERP {
            lerp_lanes::<N, true>(io, &ins, &mut out[..4 * N], &mut st)
        } else {
            slerp_lanes::<N>(io, &ins, &mut out[..4 * N], &mut st)
        };
        for j in 0..N {
            let o = &mut out[4 * j..4 * (j + 1)];
            let bits = match sp.some[j] && !redo[j] {
                true => sp.st[j] | st[j],
                false => {
                    let (q, bits) = interp::sample_one(flags, g0 + j, tables, s[j]);
                    o.copy_from_slice(&q.to_array());
                    bits
                }
            };
            // As the table loop does (a non-finite time on a track of one
            // key, say, has a finite slerp).
            if bits & INVALID != 0 {
                o.fill(R::NAN);
            }
            status[j] = bits;
        }
    }

    /// Whether `sample`'s or `sample_matrix`'s offsets tables hold a track,
    /// as the lane loops take them (else the table twin runs, which makes
    /// every sample NaN with KEYS_NOT_INCREASING).
    fn tracks_ok(tables: &[Table<'_, R>]) -> bool {
        let (koff, soff) = (tables[2].indices(), tables[3].indices());
        soff.len() >= 2 && koff.len() >= soff.len()
    }

    /// The last span a squad block met (j, j1, k0, k1), with its squad
    /// keys and their status bits.
    type SquadMemo = Option<([usize; 4], [V4; 4], u32)>;

    /// `N` samples by squad from sample `g0` on, into `out` as quaternions
    /// or (`matrix`) as the twin's matrices, `track` as [`block_spans`]
    /// takes it: each sample's span by `block_spans`, its keys and control points by the twin's
    /// `squad_keys` (kept in `memo` while samples stay on one span: the
    /// twin computes them for every sample, four logs and two exps), then
    /// the twin's `squad_at4` per lane, so the very bits of the twin's
    /// table loop.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn squad_block<const N: usize>(
        io: Io,
        tables: &[Table<'_, R>],
        times: Arg<'_, R>,
        out: &mut [R],
        status: &mut [u32],
        g0: usize,
        track: &mut usize,
        memo: &mut SquadMemo,
        matrix: bool,
    ) {
        let keys = tables[1].reals();
        let mut sp = Spans::<N>::new();
        block_spans::<N>(tables, times, g0, track, &mut sp);
        // The four quaternions of each lane's span, by component: k[q][c][j].
        let mut k = [[[0.0; N]; 4]; 4];
        let mut h = [0.0; N];
        let status = &mut status[..N];
        for j in 0..N {
            let (kj, hj, bits) = if sp.some[j] {
                // Field by field: comparing against an array just built
                // from them waits on store forwarding (a tenth of the time).
                let (kk, ks) = match *memo {
                    Some((m, kk, ks)) if m[0] == sp.j[j] && m[1] == sp.j1[j] && m[2] == sp.k0[j] && m[3] == sp.k1[j] => (kk, ks),
                    _ => {
                        let span = [sp.j[j], sp.j1[j], sp.k0[j], sp.k1[j]];
                        let (kk, ks) = interp::squad_keys(keys, span[0], span[1], span[2], span[3]);
                        *memo = Some((span, kk, ks));
                        (kk, ks)
                    }
                };
                (kk, sp.h[j], sp.st[j] | ks)
            } else {
                // NaN keys and weight: a NaN sample, as the twin's.
                ([V4::splat(R::NAN); 4], R::NAN, KEYS_NOT_INCREASING)
            };
            for (q, key) in kj.iter().enumerate() {
                for (c, &x) in key.to_array().iter().enumerate() {
                    k[q][c][j] = x;
                }
            }
            h[j] = hj;
            status[j] = bits;
        }
        let mut r = [[0.0; N]; 4];
        for j in 0..N {
            let key = |q: usize| [k[q][0][j], k[q][1][j], k[q][2][j], k[q][3][j]];
            let q = interp::squad_at4([key(0), key(1), key(2), key(3)], h[j]);
            for c in 0..4 {
                r[c][j] = q[c];
            }
        }
        let w = if matrix { 9 } else { 4 };
        if matrix {
            for j in 0..N {
                let q = V4::new(r[0][j], r[1][j], r[2][j], r[3][j]);
                out[9 * j..9 * j + 9].copy_from_slice(&interp::unit_matrix(q));
            }
        } else {
            R::store(io, out, &r);
        }
        // As the table loop does.
        for j in 0..N {
            if status[j] & INVALID != 0 {
                out[w * j..w * (j + 1)].fill(R::NAN);
            }
        }
    }

    /// `sample` (quaternions) or `sample_matrix` (`matrix`) by squad over
    /// the range (offsets tables that hold a track): `squad_block`s of
    /// [`LANES`], then the tail one sample at a time through the same
    /// function.
    fn squad_range(tables: &[Table<'_, R>], times: Arg<'_, R>, out: &mut [R], status: &mut [u32], first: usize, matrix: bool) {
        let n = status.len();
        let w = if matrix { 9 } else { 4 };
        let mut memo = None;
        let mut track = interp::sample_track(first, tables[3].indices());
        simd(#[inline(always)] |io| {
            let blocks = n / LANES;
            for b in 0..blocks {
                let lo = b * LANES;
                squad_block::<LANES>(io, tables, times, &mut out[w * lo..], &mut status[lo..], first + lo, &mut track, &mut memo, matrix);
            }
            for i in blocks * LANES..n {
                squad_block::<1>(io, tables, times, &mut out[w * i..], &mut status[i..], first + i, &mut track, &mut memo, matrix);
            }
        })
    }

    /// Block function of `sample` on the CPU backend: by slerp or nlerp
    /// through `sample_block`s of [`LANES`], then the tail one sample at a
    /// time through the same function; squad through `squad_range`;
    /// malformed offset tables through the table twin.
    pub fn sample(flags: u32, spec: &KernelSpec, tables: &[Table<'_, R>], ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        if !tracks_ok(tables) {
            let twin = <R as crate::Real>::table_twin(crate::Kernel::Sample);
            return crate::cpu::run_table_range(flags, twin, tables, spec, ins, outs, st, first);
        }
        if flags & 15 == interp::SQUAD {
            return squad_range(tables, ins[0], outs[0], st, first, false);
        }
        let n = st.len();
        let out = &mut *outs[0];
        let mut track = interp::sample_track(first, tables[3].indices());
        simd(#[inline(always)] |io| {
            let blocks = n / LANES;
            for b in 0..blocks {
                let lo = b * LANES;
                sample_block::<LANES>(io, flags, tables, ins[0], &mut out[4 * lo..], &mut st[lo..], first + lo, &mut track);
            }
            for i in blocks * LANES..n {
                sample_block::<1>(io, flags, tables, ins[0], &mut out[4 * i..], &mut st[i..], first + i, &mut track);
            }
        })
    }

    /// The matrices of `N` sampled quaternions `q` (4 N scalars, NaN for an
    /// invalid sample), each normalized, as the `sample_matrix` twin does,
    /// then made a matrix by [`rows9`].
    #[inline(always)]
    fn unit_rows<const N: usize>(q: &[R], o: &mut [R]) {
        for j in 0..N {
            let v = [q[4 * j], q[4 * j + 1], q[4 * j + 2], q[4 * j + 3]];
            let s = norm2(v).sqrt();
            o[9 * j..9 * j + 9].copy_from_slice(&rows9(v[0] / s, v[1] / s, v[2] / s, v[3] / s));
        }
    }

    /// Block function of `sample_matrix` on the CPU backend: `sample`'s
    /// blocks into quaternions, then their matrices (`unit_rows`); squad
    /// through `squad_range`; malformed offset tables through the table
    /// twin.
    pub fn sample_matrix(flags: u32, spec: &KernelSpec, tables: &[Table<'_, R>], ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        if !tracks_ok(tables) {
            let twin = <R as crate::Real>::table_twin(crate::Kernel::SampleMatrix);
            return crate::cpu::run_table_range(flags, twin, tables, spec, ins, outs, st, first);
        }
        if flags & 15 == interp::SQUAD {
            return squad_range(tables, ins[0], outs[0], st, first, true);
        }
        let n = st.len();
        let out = &mut *outs[0];
        let mut track = interp::sample_track(first, tables[3].indices());
        simd(#[inline(always)] |io| {
            let mut q = [0.0; 4 * LANES];
            let blocks = n / LANES;
            for b in 0..blocks {
                let lo = b * LANES;
                sample_block::<LANES>(io, flags, tables, ins[0], &mut q, &mut st[lo..], first + lo, &mut track);
                unit_rows::<LANES>(&q, &mut out[9 * lo..9 * (lo + LANES)]);
            }
            for i in blocks * LANES..n {
                sample_block::<1>(io, flags, tables, ins[0], &mut q, &mut st[i..], first + i, &mut track);
                unit_rows::<1>(&q, &mut out[9 * i..9 * (i + 1)]);
            }
        })
    }

    /// Block function of `rotate`.
    pub fn rotate(_f: u32, s: &KernelSpec, ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        points(crate::Kernel::Rotate, s, ins, outs, st, first)
    }

    /// Block function of `rigid_quat`.
    pub fn rigid_quat(_f: u32, s: &KernelSpec, ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        points(crate::Kernel::RigidQuat, s, ins, outs, st, first)
    }

    /// Block function of `rigid_matrix`.
    pub fn rigid_matrix(_f: u32, s: &KernelSpec, ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        points(crate::Kernel::RigidMatrix, s, ins, outs, st, first)
    }
}

/// The fast block function of `kernel` in f32, if it has one.
pub fn block_f32(kernel: Kernel) -> Option<BlockFn<f32>> {
    match kernel {
        Kernel::Rotate => Some(f32::rotate),
        Kernel::RigidQuat => Some(f32::rigid_quat),
        Kernel::RigidMatrix => Some(f32::rigid_matrix),
        Kernel::Interpolate => Some(f32::interpolate),
        Kernel::Power => Some(f32::power),
        Kernel::Magnitude => Some(f32::magnitude),
        Kernel::QuatToMatrix => Some(f32::quat_to_matrix),
        Kernel::Compose => Some(f32::compose),
        Kernel::Normalize => Some(f32::normalize_quats),
        Kernel::Invert => Some(f32::invert),
        Kernel::Distance => Some(f32::distance),
        Kernel::MatrixToQuat => Some(f32::matrix_to_quat),
        Kernel::ConvertQuatQuat => Some(f32::convert_quat_quat),
        Kernel::ConvertQuatVec3 => Some(f32::convert_quat_vec3),
        Kernel::ConvertQuatMat3 => Some(f32::convert_quat_mat3),
        Kernel::ConvertVec3Quat => Some(f32::convert_vec3_quat),
        Kernel::ConvertVec3Vec3 => Some(f32::convert_vec3_vec3),
        Kernel::ConvertVec3Mat3 => Some(f32::convert_vec3_mat3),
        Kernel::ConvertMat3Quat => Some(f32::convert_mat3_quat),
        Kernel::ConvertMat3Vec3 => Some(f32::convert_mat3_vec3),
        Kernel::ConvertMat3Mat3 => Some(f32::convert_mat3_mat3),
        _ => None,
    }
}

/// The fast block function of table kernel `kernel` in f32, if it has one.
pub fn table_block_f32(kernel: Kernel) -> Option<TableBlockFn<f32>> {
    match kernel {
        Kernel::Sample => Some(f32::sample),
        Kernel::SampleMatrix => Some(f32::sample_matrix),
        _ => None,
    }
}

/// The fast block function of table kernel `kernel` in f64, if it has one.
pub fn table_block_f64(kernel: Kernel) -> Option<TableBlockFn<f64>> {
    match kernel {
        Kernel::Sample => Some(f64::sample),
        Kernel::SampleMatrix => Some(f64::sample_matrix),
        _ => None,
    }
}

/// The fast block function of `kernel` in f64, if it has one.
pub fn block_f64(kernel: Kernel) -> Option<BlockFn<f64>> {
    match kernel {
        Kernel::Rotate => Some(f64::rotate),
        Kernel::RigidQuat => Some(f64::rigid_quat),
        Kernel::RigidMatrix => Some(f64::rigid_matrix),
        Kernel::Interpolate => Some(f64::interpolate),
        Kernel::Power => Some(f64::power),
        Kernel::Magnitude => Some(f64::magnitude),
        Kernel::QuatToMatrix => Some(f64::quat_to_matrix),
        Kernel::Compose => Some(f64::compose),
        Kernel::Normalize => Some(f64::normalize_quats),
        Kernel::Invert => Some(f64::invert),
        Kernel::Distance => Some(f64::distance),
        Kernel::MatrixToQuat => Some(f64::matrix_to_quat),
        Kernel::ConvertQuatQuat => Some(f64::convert_quat_quat),
        Kernel::ConvertQuatVec3 => Some(f64::convert_quat_vec3),
        Kernel::ConvertQuatMat3 => Some(f64::convert_quat_mat3),
        Kernel::ConvertVec3Quat => Some(f64::convert_vec3_quat),
        Kernel::ConvertVec3Vec3 => Some(f64::convert_vec3_vec3),
        Kernel::ConvertVec3Mat3 => Some(f64::convert_vec3_mat3),
        Kernel::ConvertMat3Quat => Some(f64::convert_mat3_quat),
        Kernel::ConvertMat3Vec3 => Some(f64::convert_mat3_vec3),
        Kernel::ConvertMat3Mat3 => Some(f64::convert_mat3_mat3),
        _ => None,
    }
}

//! Fast CPU paths for the hottest kernels, used by
//! [`Backend::Cpu`](crate::Backend::Cpu) instead of the generic twin loop: the same glam
//! math and the same status rules as the twins, written as tight loops over
//! `chunks_exact` so the compiler drops the bounds checks and keeps the
//! broadcast rotation's check out of the loop. Tests hold them to the
//! twins (tests/reference.rs).

use crate::kernel::{BlockFn, Kernel};

crate::cpu::twin! {
    use crate::cpu::Arg;
    use crate::status::{INVALID, NONFINITE};

    /// One point: `q p + t`, with the status rules of the twins.
    #[inline(always)]
    fn apply(p: &[R], q: Q, st_q: u32, t: V3, add: bool, o: &mut [R]) -> u32 {
        let v = V3::new(p[0], p[1], p[2]);
        let mut st = st_q;
        if !v.is_finite() || !t.is_finite() {
            st |= NONFINITE;
        }
        let r = if st & INVALID != 0 {
            V3::NAN
        } else if add {
            q.mul_vec3(v) + t
        } else {
            // No translation: do not add +0, which would turn -0 into +0.
            q.mul_vec3(v)
        };
        o[0] = r.x;
        o[1] = r.y;
        o[2] = r.z;
        st
    }

    /// `rotate` and `rigid_quat`: points, quaternions, optional translations,
    /// one loop per broadcast combination so nothing is re-decided per point.
    #[inline(always)]
    fn rotate_points(
        points: &[R],
        quats: Arg<'_, R>,
        trans: Option<Arg<'_, R>>,
        out: &mut [R],
        status: &mut [u32],
        first: usize,
    ) {
        let n = status.len();
        let pts = &points[first * 3..(first + n) * 3];
        let rows = pts.chunks_exact(3).zip(out.chunks_exact_mut(3)).zip(status.iter_mut());
        let t_each = trans.filter(|t| !t.broadcast).map(|t| &t.data[first * 3..(first + n) * 3]);
        let t_one = trans.filter(|t| t.broadcast).map_or(V3::ZERO, |t| load3(&t.data[..3]));
        let add = trans.is_some();
        match (quats.broadcast, t_each) {
            (true, None) => {
                let (q, st_q) = quat_check(load4(&quats.data[..4]));
                for ((p, o), s) in rows {
                    *s = apply(p, q, st_q, t_one, add, o);
                }
            }
            (true, Some(ts)) => {
                let (q, st_q) = quat_check(load4(&quats.data[..4]));
                for (((p, o), s), t) in rows.zip(ts.chunks_exact(3)) {
                    *s = apply(p, q, st_q, V3::new(t[0], t[1], t[2]), true, o);
                }
            }
            (false, None) => {
                let qs = &quats.data[first * 4..(first + n) * 4];
                for (((p, o), s), q) in rows.zip(qs.chunks_exact(4)) {
                    let (q, st_q) = quat_check(V4::new(q[0], q[1], q[2], q[3]));
                    *s = apply(p, q, st_q, t_one, add, o);
                }
            }
            (false, Some(ts)) => {
                let qs = &quats.data[first * 4..(first + n) * 4];
                for ((((p, o), s), q), t) in rows.zip(qs.chunks_exact(4)).zip(ts.chunks_exact(3)) {
                    let (q, st_q) = quat_check(V4::new(q[0], q[1], q[2], q[3]));
                    *s = apply(p, q, st_q, V3::new(t[0], t[1], t[2]), true, o);
                }
            }
        }
    }

    /// Block function of `rotate`.
    pub fn rotate(_f: u32, _s: &crate::kernel::KernelSpec, ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        let p = if ins[0].broadcast { None } else { Some(ins[0].data) };
        match p {
            Some(p) => rotate_points(p, ins[1], None, outs[0], st, first),
            None => broadcast_points(ins, outs, st, first),
        }
    }

    /// Block function of `rigid_quat`.
    pub fn rigid_quat(_f: u32, _s: &crate::kernel::KernelSpec, ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        if ins[0].broadcast {
            return broadcast_points(ins, outs, st, first);
        }
        rotate_points(ins[0].data, ins[1], Some(ins[2]), outs[0], st, first)
    }

    /// One point against many rotations: rare, so the generic twin loop.
    fn broadcast_points(ins: &[Arg<'_, R>], outs: &mut [&mut [R]], st: &mut [u32], first: usize) {
        if ins.len() == 2 {
            crate::cpu::run_range::<R, _, 2, 1>(0, <R as crate::Real>::twin(crate::Kernel::Rotate), crate::Kernel::Rotate.spec(), ins, outs, st, first)
        } else {
            crate::cpu::run_range::<R, _, 3, 1>(0, <R as crate::Real>::twin(crate::Kernel::RigidQuat), crate::Kernel::RigidQuat.spec(), ins, outs, st, first)
        }
    }
}

/// The fast block function of `kernel` in f32, if it has one.
pub fn block_f32(kernel: Kernel) -> Option<BlockFn<f32>> {
    match kernel {
        Kernel::Rotate => Some(f32::rotate),
        Kernel::RigidQuat => Some(f32::rigid_quat),
        _ => None,
    }
}

/// The fast block function of `kernel` in f64, if it has one.
pub fn block_f64(kernel: Kernel) -> Option<BlockFn<f64>> {
    match kernel {
        Kernel::Rotate => Some(f64::rotate),
        Kernel::RigidQuat => Some(f64::rigid_quat),
        _ => None,
    }
}

//! Twin of `shaders/rotate.comp`: `q p q*` with q normalized, by glam's
//! `mul_vec3` (the shader applies the same map as a matrix).
crate::cpu::twin! {
    /// One element: inputs (point, quaternion), output the rotated point.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let p = load3(i[0]);
        let (q, mut st) = quat_check(load4(i[1]));
        if !p.is_finite() {
            st |= crate::status::NONFINITE;
        }
        store(o[0], &q.mul_vec3(p).to_array());
        st
    }
}

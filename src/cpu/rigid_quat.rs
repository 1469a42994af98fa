//! Twin of `shaders/rigid_quat.comp`: `R(q) p + t`, by glam's `mul_vec3`
//! (the shader applies the same map as a matrix).
crate::cpu::twin! {
    /// One element: inputs (point, quaternion, translation), output the point.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let p = load3(i[0]);
        let t = load3(i[2]);
        let (q, mut st) = quat_check(load4(i[1]));
        if !p.is_finite() || !t.is_finite() {
            st |= crate::status::NONFINITE;
        }
        store(o[0], &(q.mul_vec3(p) + t).to_array());
        st
    }
}

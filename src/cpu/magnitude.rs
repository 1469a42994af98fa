//! Twin of `shaders/magnitude.comp`: the rotation angle 2 atan2(|v|, |w|)
//! in [0, π], with the project's polynomial atan2.
crate::cpu::twin! {
    /// One element: input q, output its rotation angle in radians.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let (q, st) = quat_check(load4(i[0]));
        let v = V3::new(q.x, q.y, q.z);
        o[0][0] = 2.0 * trig::atan2_poly(v.length(), q.w.abs());
        st
    }
}

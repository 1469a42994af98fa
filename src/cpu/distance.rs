//! Twin of `shaders/distance.comp`: the angle of `conj(a) * b`, in [0, π].
crate::cpu::twin! {
    /// One element: inputs (a, b), output the angle between the rotations.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let (a, sa) = quat_check(load4(i[0]));
        let (b, sb) = quat_check(load4(i[1]));
        let d = a.conjugate() * b;
        o[0][0] = 2.0 * trig::atan2_poly(V3::new(d.x, d.y, d.z).length(), d.w.abs());
        sa | sb
    }
}

//! Twin of `shaders/compose.comp`: `a * b`, b applied first.
crate::cpu::twin! {
    /// One element: inputs (a, b), output a * b of the normalized inputs.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let (a, sa) = quat_check(load4(i[0]));
        let (b, sb) = quat_check(load4(i[1]));
        store(o[0], &(a * b).to_array());
        sa | sb
    }
}

//! Twin of `shaders/invert.comp`: the conjugate of the normalized input.
crate::cpu::twin! {
    /// One element: input q, output its inverse rotation.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let (q, st) = quat_check(load4(i[0]));
        store(o[0], &q.conjugate().to_array());
        st
    }
}

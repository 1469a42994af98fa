//! Twin of `shaders/normalize.comp`: `q / |q|`, sign kept.
crate::cpu::twin! {
    /// One element: input q, output q normalized.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let (q, st) = quat_check(load4(i[0]));
        store(o[0], &q.to_array());
        st
    }
}

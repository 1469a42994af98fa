//! Twin of `shaders/rigid_matrix.comp`: `M p + t`, M row-major, as given.
crate::cpu::twin! {
    /// One element: inputs (point, matrix, translation), output the point.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let p = load3(i[0]);
        let t = load3(i[2]);
        let m = mat3_from_rows(i[1]);
        let mut st = matrix_check(m);
        if !p.is_finite() || !t.is_finite() {
            st |= crate::status::NONFINITE;
        }
        store(o[0], &(m * p + t).to_array());
        st
    }
}

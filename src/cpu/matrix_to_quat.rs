//! Twin of `shaders/matrix_to_quat.comp`: glam's `Quat::from_mat3`
//! (a largest-pivot method), normalized and made canonical.
crate::cpu::twin! {
    /// One element: input a row-major matrix, output its canonical quaternion.
    pub fn element(i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let m = mat3_from_rows(i[0]);
        let st = matrix_check(m);
        let q = canonical(Q::from_mat3(&m).normalize());
        store(o[0], &q.to_array());
        st
    }
}

//! Twin of `shaders/quat_to_matrix.comp`: glam's `Mat3::from_quat`, written
//! out row-major.
crate::cpu::twin! {
    /// One element: input q, output the row-major rotation matrix.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let (q, st) = quat_check(load4(i[0]));
        mat3_to_rows(M3::from_quat(q), o[0]);
        st
    }
}

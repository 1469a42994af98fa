//! Twin of `shaders/matrix_to_quat.comp`: the largest-pivot (Shepperd)
//! method (`common::shepperd`, as the shader does it), made canonical.
//! For rotation matrices it agrees with glam's `Quat::from_mat3` (checked in
//! tests/reference.rs); for non-orthogonal input (flagged) the pivot choice
//! matters, so the twin follows the shader exactly.
crate::cpu::twin! {
    /// One element: input a row-major matrix, output its canonical quaternion.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let st = matrix_check(mat3_from_rows(i[0]));
        store(o[0], &canonical(shepperd(i[0])).to_array());
        st
    }
}

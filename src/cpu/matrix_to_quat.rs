//! Twin of `shaders/matrix_to_quat.comp`: the largest-pivot (Shepperd)
//! method written out as the shader does it, normalized and made canonical.
//! For rotation matrices it agrees with glam's `Quat::from_mat3` (checked in
//! tests/reference.rs); for non-orthogonal input (flagged) the pivot choice
//! matters, so the twin follows the shader exactly.
crate::cpu::twin! {
    /// Shepperd's method on a row-major matrix; see `matrix_to_quat` in
    /// shaders/lib/matrix.glsl.
    pub fn shepperd(m: &[R]) -> Q {
        let [m00, m01, m02, m10, m11, m12, m20, m21, m22] = [m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]];
        let tr = m00 + m11 + m22;
        let q = if tr >= m00 && tr >= m11 && tr >= m22 {
            V4::new(m21 - m12, m02 - m20, m10 - m01, 1.0 + tr)
        } else if m00 >= m11 && m00 >= m22 {
            V4::new(1.0 + m00 - m11 - m22, m01 + m10, m02 + m20, m21 - m12)
        } else if m11 >= m22 {
            V4::new(m01 + m10, 1.0 + m11 - m00 - m22, m12 + m21, m02 - m20)
        } else {
            V4::new(m02 + m20, m12 + m21, 1.0 + m22 - m00 - m11, m10 - m01)
        };
        Q::from_vec4(q / q.dot(q).sqrt())
    }

    /// One element: input a row-major matrix, output its canonical quaternion.
    pub fn element(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let st = matrix_check(mat3_from_rows(i[0]));
        store(o[0], &canonical(shepperd(i[0])).to_array());
        st
    }
}

//! Twin of `shaders/sample_matrix.comp` (keyframe sampling to matrices); the body is in
//! [`interp`](crate::cpu::interp), shared with the other interpolation kernels.

/// The f32 instantiation.
pub mod f32 {
    pub use crate::cpu::interp::f32::sample_matrix as element;
}

/// The f64 instantiation.
pub mod f64 {
    pub use crate::cpu::interp::f64::sample_matrix as element;
}

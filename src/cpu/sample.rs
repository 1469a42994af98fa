//! Twin of `shaders/sample.comp` (keyframe sampling to quaternions); the body is in
//! [`interp`](crate::cpu::interp), shared with the other interpolation kernels.

/// The f32 instantiation.
pub mod f32 {
    pub use crate::cpu::interp::f32::sample as element;
}

/// The f64 instantiation.
pub mod f64 {
    pub use crate::cpu::interp::f64::sample as element;
}

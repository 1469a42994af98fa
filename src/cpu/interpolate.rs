//! Twin of `shaders/interpolate.comp` (interpolation of a to b at t); the body is in
//! [`interp`](crate::cpu::interp), shared with the other interpolation kernels.

/// The f32 instantiation.
pub mod f32 {
    pub use crate::cpu::interp::f32::interpolate as element;
}

/// The f64 instantiation.
pub mod f64 {
    pub use crate::cpu::interp::f64::interpolate as element;
}

//! # orient: batch 3D rotations on Vulkan compute, checked against glam
//!
//! orient applies quaternion rotation, rigid transforms, composition,
//! inversion, normalization and conversions to millions of elements at a
//! time, as Vulkan compute kernels (Mesa's lavapipe on any machine, or a real
//! GPU), and keeps a glam CPU twin of every kernel as the oracle.
//!
//! ## Conventions (followed everywhere)
//! - **Active rotations**, right-handed frames, the **Hamilton** product;
//!   a point rotates as `v' = q v q*`.
//! - **Quaternions are stored `[x, y, z, w]`** (w is the scalar part), as
//!   glam and scipy do. `q` and `-q` are the same rotation.
//! - **Matrices are row-major `[R; 9]`** per element (`[m00, m01, m02, m10,
//!   ...]`, as NumPy writes an `(N, 3, 3)` array) and act on **column
//!   vectors**: `out = M v`. glam's `Mat3` and GLSL's `mat3` are
//!   column-major, so the conversion happens in one place
//!   (`cpu::common::mat3_from_rows`), and kernels read nine scalars.
//! - **Composition** `a * b` applies `b` first (as scipy's `a * b`).
//! - **Angles** are in radians; rotation angles lie in `[0, π]`.
//! - Every operation returns one [`status`] word per element; invalid
//!   elements (NaN input, zero-norm quaternion, reflection, singular matrix)
//!   get NaN outputs, and [`Status::check`](status::Status::check) turns them
//!   into [`Error::InvalidElement`].
//!
//! ## Representations
//! Quaternions, matrices, rotation vectors, axis-angle and Euler angles in
//! all 24 conventions (scipy's), converted in one dispatch in any direction:
//! see [`rep`] and [`Engine::convert`].
//!
//! ## Backends
//! [`Backend::Gpu`] runs the SPIR-V kernels compiled from `shaders/`;
//! [`Backend::Reference`] runs the glam twins on one thread;
//! [`Backend::Cpu`] runs the same twins on every core; [`Backend::Auto`]
//! takes, per call, whichever of the two is faster for that kernel and
//! size on this machine (small jobs the CPU; measured once, cached), and
//! the CPU where there is no Vulkan device. Each kernel
//! exists in f32 and f64 ([`Real`]).
//!
//! ```
//! use orient::{Backend, Engine};
//! let engine = Engine::new(Backend::Auto)?; // GPU or CPU, whichever is faster
//! let points = vec![[1.0f64, 2.0, 3.0]; 1000];
//! let flip_z = [[0.0f64, 0.0, 1.0, 0.0]]; // 180 degrees about z, broadcast
//! let (out, status) = engine.rotate_vec(&points, &flip_z)?;
//! status.check()?;
//! assert!((out[999][0] + 1.0).abs() < 1e-12 && (out[999][1] + 2.0).abs() < 1e-12);
//! # Ok::<(), orient::Error>(())
//! ```
//!
//! ## Features
//! `gpu` (default): the Vulkan backend. Without it orient builds with no
//! C++ compiler and no Vulkan loader, with the CPU backends only.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod buffer;
#[cfg(feature = "gpu")]
pub mod calibrate;
pub mod cpu;
mod engine;
mod error;
#[cfg(feature = "gpu")]
pub mod export;
pub mod interp;
pub mod kernel;
pub mod npy;
mod real;
pub mod rep;
pub mod status;
#[cfg(feature = "gpu")]
#[allow(unsafe_code)]
mod vk;

#[cfg(feature = "gpu")]
pub use ash;
pub use buffer::HostBuffer;
pub use engine::{devices, Backend, DeviceInfo, DeviceKind, Engine, EngineConfig, RunInfo};
pub use error::{Error, Result};
pub use kernel::Kernel;
pub use real::Real;
pub use status::Status;
#[cfg(feature = "gpu")]
pub use vk::embed;

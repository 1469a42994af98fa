//! Per-element status bits, the same on every backend.
//!
//! Every operation returns one `u32` per output element. The bits and the
//! thresholds below are defined once here and once in
//! `shaders/lib/common.glsl`; the CPU twins use these constants, the kernels
//! theirs, and tests check the two agree.
//!
//! | bit | name | meaning | invalid? |
//! |----:|------|---------|----------|
//! | 1 | [`NONFINITE`] | a NaN or infinite input component | yes |
//! | 2 | [`ZERO_NORM`] | quaternion with \|q\|² < 1e-24 | yes |
//! | 4 | [`NON_UNIT`] | quaternion with \|\|q\|² − 1\| > 1e-5 (f32) / 1e-12 (f64); it was normalized | no |
//! | 8 | [`NON_ORTHOGONAL`] | matrix with max \|(M Mᵀ − I)ᵢⱼ\| > 1e-4 (f32) / 1e-9 (f64) | no |
//! | 16 | [`REFLECTION`] | matrix with det < 0 | yes |
//! | 32 | [`SINGULAR`] | matrix with \|det\| < 1e-6 | yes |
//! | 64 | [`GIMBAL_LOCK`] | Euler extraction at gimbal lock | no |
//! | 128 | [`DEGENERATE`] | an interpolation used its defined fallback | no |
//! | 256 | [`KEYS_NOT_INCREASING`] | keyframe times not increasing | yes |
//! | 512 | [`OUT_OF_RANGE`] | a time or t outside its range (clamped) | no |
//!
//! Invalid elements get NaN in every output component.

use crate::{Error, Result};

/// A NaN or infinite input component.
pub const NONFINITE: u32 = 1;
/// A quaternion whose squared norm is below [`ZERO_NORM2`].
pub const ZERO_NORM: u32 = 2;
/// A quaternion that was not of unit norm (it was normalized).
pub const NON_UNIT: u32 = 4;
/// A matrix that is not orthogonal within the tolerance.
pub const NON_ORTHOGONAL: u32 = 8;
/// A matrix with negative determinant.
pub const REFLECTION: u32 = 16;
/// A singular matrix (or one that cannot be orthonormalized).
pub const SINGULAR: u32 = 32;
/// Euler extraction at gimbal lock (third angle set to 0).
pub const GIMBAL_LOCK: u32 = 64;
/// A degenerate interpolation where a defined fallback was used.
pub const DEGENERATE: u32 = 128;
/// Keyframe times that do not increase.
pub const KEYS_NOT_INCREASING: u32 = 256;
/// A time or t outside its range, clamped.
pub const OUT_OF_RANGE: u32 = 512;
/// The bits that make an element invalid.
pub const INVALID: u32 = NONFINITE | ZERO_NORM | REFLECTION | SINGULAR | KEYS_NOT_INCREASING;

/// Zero-norm threshold on |q|², both precisions.
pub const ZERO_NORM2: f64 = 1e-24;
/// Singular-matrix threshold on |det|, both precisions.
pub const SINGULAR_TOL: f64 = 1e-6;
/// Non-unit threshold on ||q|² − 1|: (f32, f64).
pub const UNIT_TOL: (f64, f64) = (1e-5, 1e-12);
/// Non-orthogonality threshold on max |(M Mᵀ − I)ᵢⱼ|: (f32, f64).
pub const ORTHO_TOL: (f64, f64) = (1e-4, 1e-9);

/// Human-readable names of the bits set in `bits`, lowest first.
pub fn describe(bits: u32) -> String {
    const NAMES: [&str; 10] = [
        "non-finite input",
        "zero-norm quaternion",
        "non-unit quaternion (normalized)",
        "non-orthogonal matrix",
        "reflection (det < 0)",
        "singular matrix",
        "gimbal lock",
        "degenerate interpolation",
        "key times not increasing",
        "time or t out of range (clamped)",
    ];
    let names: Vec<&str> = (0..NAMES.len())
        .filter(|b| bits & (1 << b) != 0)
        .map(|b| NAMES[b])
        .collect();
    if names.is_empty() {
        "ok".to_string()
    } else {
        names.join(", ")
    }
}

/// The status of every element of one call.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Status {
    /// One word of bits per element.
    pub bits: Vec<u32>,
}

impl Status {
    /// Number of elements with any of `mask` set.
    pub fn count(&self, mask: u32) -> usize {
        self.bits.iter().filter(|&&b| b & mask != 0).count()
    }

    /// The index of the first invalid element, if any.
    pub fn first_invalid(&self) -> Option<usize> {
        self.bits.iter().position(|&b| b & INVALID != 0)
    }

    /// The bitwise OR of every element's bits.
    pub fn union(&self) -> u32 {
        self.bits.iter().fold(0, |a, &b| a | b)
    }

    /// `Err(InvalidElement)` naming the first invalid element, else `Ok`.
    ///
    /// ```
    /// use orient::{status::{Status, ZERO_NORM}, Error};
    /// let s = Status { bits: vec![0, ZERO_NORM] };
    /// assert!(matches!(s.check(), Err(Error::InvalidElement { index: 1, .. })));
    /// ```
    pub fn check(&self) -> Result<()> {
        match self.first_invalid() {
            None => Ok(()),
            Some(index) => Err(Error::InvalidElement {
                index,
                reason: describe(self.bits[index] & INVALID),
            }),
        }
    }
}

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

/// The status of every element of one call: one `u32` of bits per
/// element, read as a slice through [`Status::bits`].
///
/// Usually ordinary memory. A status that came back from
/// [`Engine::run_buffers`](crate::Engine::run_buffers) on the GPU backend
/// is the engine's mapped device memory instead, which the kernels wrote
/// in place: pass it back to the next `run_buffers` call and nothing is
/// copied for it there either ([`Status::is_device_memory`]).
///
/// A status an engine made gives its words back to that engine when it is
/// dropped: the engine keeps the largest such vector of 2^18 words or more
/// (one vector) and writes the next call's status into it when that call
/// has between half its size and its size (a smaller call frees it), so
/// calls that allocate a status (the typed methods, `Engine::run`) do not
/// touch fresh pages each time: at 16 M elements that first touch cost as
/// much as a CPU kernel.
///
/// ```
/// use orient::{status::ZERO_NORM, Status};
/// let s = Status::new(vec![0, ZERO_NORM, 0]);
/// assert_eq!(s.bits(), &[0, ZERO_NORM, 0]);
/// assert_eq!((s.len(), s.count(ZERO_NORM), s.first_invalid()), (3, 1, Some(1)));
/// ```
#[derive(Default)]
pub struct Status {
    words: Words,
    /// The engine's pool its words go back to when it is dropped.
    pool: Option<std::sync::Weak<StatusPool>>,
}

/// An engine's spare status words: the largest vector of a dropped
/// [`Status`] it handed out (at least [`StatusPool::MIN`] words), which its
/// next call without words to reuse writes into, when of a size near that
/// call's, instead of touching fresh pages (at 16 M elements that first
/// touch cost as much as the kernel).
#[derive(Default)]
pub(crate) struct StatusPool(std::sync::Mutex<Option<Vec<u32>>>);

impl StatusPool {
    /// The fewest words worth keeping: smaller vectors come from the
    /// allocator's own free lists.
    const MIN: usize = 1 << 18;

    /// Keeps `v` when it is larger than the vector kept now.
    fn put(&self, v: Vec<u32>) {
        if v.capacity() < Self::MIN {
            return;
        }
        if let Ok(mut slot) = self.0.lock() {
            if slot.as_ref().is_none_or(|s| s.capacity() < v.capacity()) {
                *slot = Some(v);
            }
        }
    }

    /// `n` words to overwrite: the kept vector when it holds `n` and is at
    /// most twice that, else fresh ones. A kept vector more than twice `n`
    /// is freed, so that a small job's status never holds a large job's
    /// memory and the pool keeps the sizes now in use.
    pub(crate) fn take(&self, n: usize) -> Vec<u32> {
        let kept = self.0.lock().ok().and_then(|mut slot| match slot.as_ref() {
            Some(v) if v.capacity() >= n && v.capacity() / 2 <= n => slot.take(),
            Some(v) if v.capacity() / 2 > n => {
                *slot = None;
                None
            }
            _ => None,
        });
        match kept {
            Some(v) => fit(v, n),
            None => vec![0; n],
        }
    }
}

/// `v` as `n` words: truncated (nothing written), or grown with zeros.
fn fit(mut v: Vec<u32>, n: usize) -> Vec<u32> {
    v.truncate(n);
    v.resize(n, 0);
    v
}

/// Hands the words of a status the engine made back to its pool.
impl Drop for Status {
    fn drop(&mut self) {
        let pool = self.pool.take().and_then(|p| p.upgrade());
        if let (Some(pool), Words::Heap(v)) = (pool, std::mem::take(&mut self.words)) {
            pool.put(v);
        }
    }
}

/// Where a [`Status`]'s words live.
#[derive(Default)]
enum Words {
    #[default]
    Empty,
    Heap(Vec<u32>),
    /// Mapped device memory of at least `len` words, written by kernels.
    #[cfg(feature = "gpu")]
    Mapped(crate::vk::MappedBuffer, usize),
}

impl Status {
    /// A status holding `bits`, one word per element.
    pub fn new(bits: Vec<u32>) -> Status {
        Status {
            words: Words::Heap(bits),
            pool: None,
        }
    }

    /// A status holding `bits`, which go back to `pool` when it is dropped.
    pub(crate) fn pooled(bits: Vec<u32>, pool: &std::sync::Arc<StatusPool>) -> Status {
        Status {
            words: Words::Heap(bits),
            pool: Some(std::sync::Arc::downgrade(pool)),
        }
    }

    /// One word of bits per element.
    pub fn bits(&self) -> &[u32] {
        match &self.words {
            Words::Empty => &[],
            Words::Heap(v) => v,
            #[cfg(feature = "gpu")]
            Words::Mapped(m, len) => &bytemuck::cast_slice(m.bytes())[..*len],
        }
    }

    /// One word of bits per element, writable.
    pub fn bits_mut(&mut self) -> &mut [u32] {
        match &mut self.words {
            Words::Empty => &mut [],
            Words::Heap(v) => v,
            #[cfg(feature = "gpu")]
            Words::Mapped(m, len) => &mut bytemuck::cast_slice_mut(m.bytes_mut())[..*len],
        }
    }

    /// The words as a vector (copied when they are device memory).
    pub fn into_vec(mut self) -> Vec<u32> {
        match std::mem::take(&mut self.words) {
            Words::Empty => Vec::new(),
            Words::Heap(v) => v,
            #[cfg(feature = "gpu")]
            Words::Mapped(m, len) => bytemuck::cast_slice(m.bytes())[..len].to_vec(),
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.bits().len()
    }

    /// Whether it has no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the words are the engine's mapped device memory (see the
    /// type's documentation).
    pub fn is_device_memory(&self) -> bool {
        match self.words {
            Words::Empty | Words::Heap(_) => false,
            #[cfg(feature = "gpu")]
            Words::Mapped(..) => true,
        }
    }

    /// `n` words of ordinary memory for a backend to overwrite: this
    /// status's vector when it has one, else `pool`'s.
    pub(crate) fn into_words(mut self, n: usize, pool: &StatusPool) -> Vec<u32> {
        match std::mem::take(&mut self.words) {
            Words::Heap(v) => fit(v, n),
            _ => pool.take(n),
        }
    }

    /// The mapped buffer behind this status, when it has one that holds
    /// `n` words and belongs to `gpu`.
    #[cfg(feature = "gpu")]
    pub(crate) fn into_mapped(
        mut self,
        gpu: &crate::vk::Gpu,
        n: usize,
    ) -> Option<crate::vk::MappedBuffer> {
        match std::mem::take(&mut self.words) {
            Words::Mapped(m, _) if m.belongs_to(gpu) && m.bytes().len() >= 4 * n => Some(m),
            _ => None,
        }
    }

    /// A status of `n` words in `buf` (which holds at least that many).
    #[cfg(feature = "gpu")]
    pub(crate) fn mapped(buf: crate::vk::MappedBuffer, n: usize) -> Status {
        debug_assert!(buf.bytes().len() >= 4 * n);
        Status {
            words: Words::Mapped(buf, n),
            pool: None,
        }
    }

    /// Number of elements with any of `mask` set.
    pub fn count(&self, mask: u32) -> usize {
        self.bits().iter().filter(|&&b| b & mask != 0).count()
    }

    /// The index of the first invalid element, if any.
    pub fn first_invalid(&self) -> Option<usize> {
        // Blocks OR-reduced first (a loop the compiler vectorizes; a
        // word-by-word search with its exit test is not), then the first
        // block with an invalid word searched: 16 M words took 15 ms.
        const BLOCK: usize = 256;
        let bits = self.bits();
        let (k, block) = bits
            .chunks(BLOCK)
            .enumerate()
            .find(|(_, c)| c.iter().fold(0, |a, &b| a | b) & INVALID != 0)?;
        block
            .iter()
            .position(|&b| b & INVALID != 0)
            .map(|j| k * BLOCK + j)
    }

    /// The bitwise OR of every element's bits.
    pub fn union(&self) -> u32 {
        self.bits().iter().fold(0, |a, &b| a | b)
    }

    /// `Err(InvalidElement)` naming the first invalid element, else `Ok`.
    ///
    /// ```
    /// use orient::{status::{Status, ZERO_NORM}, Error};
    /// let s = Status::new(vec![0, ZERO_NORM]);
    /// assert!(matches!(s.check(), Err(Error::InvalidElement { index: 1, .. })));
    /// ```
    pub fn check(&self) -> Result<()> {
        match self.first_invalid() {
            None => Ok(()),
            Some(index) => Err(Error::InvalidElement {
                index,
                reason: describe(self.bits()[index] & INVALID),
            }),
        }
    }
}

impl From<Vec<u32>> for Status {
    fn from(bits: Vec<u32>) -> Status {
        Status::new(bits)
    }
}

/// A copy in ordinary memory.
impl Clone for Status {
    fn clone(&self) -> Status {
        Status::new(self.bits().to_vec())
    }
}

/// Equal when the words are, wherever they live.
impl PartialEq for Status {
    fn eq(&self, other: &Status) -> bool {
        self.bits() == other.bits()
    }
}

impl Eq for Status {}

impl std::fmt::Debug for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Status")
            .field("bits", &self.bits())
            .field("device_memory", &self.is_device_memory())
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first invalid word wherever it lies against the search's blocks
    /// of 256 words, behind flags that are not invalid and before later
    /// invalid words; none in a status without one.
    #[test]
    fn first_invalid_at_block_edges() {
        let n = 3 * 256 + 5;
        assert_eq!(Status::new(vec![NON_UNIT; n]).first_invalid(), None);
        assert_eq!(Status::default().first_invalid(), None);
        for i in [0, 1, 255, 256, 257, 511, 512, 2 * 256 + 100, n - 1] {
            let mut v = vec![0; n];
            v[..i].fill(NON_UNIT | GIMBAL_LOCK);
            v[i] = ZERO_NORM;
            v[n - 1] |= NONFINITE;
            assert_eq!(Status::new(v).first_invalid(), Some(i), "{i}");
        }
    }

    /// The pool hands its vector to jobs of between half its size and its
    /// size, and keeps the larger one: a small job never holds a large
    /// job's words.
    #[test]
    fn pool_hands_out_vectors_near_the_size_asked() {
        let pool = StatusPool(std::sync::Mutex::new(None));
        let big = StatusPool::MIN * 4;
        pool.put(vec![0; big]);
        let half = pool.take(big / 2);
        assert_eq!((half.len(), half.capacity()), (big / 2, big));
        assert!(pool.0.lock().unwrap().is_none());
        pool.put(half);
        pool.put(vec![0; StatusPool::MIN]);
        assert_eq!(pool.take(big).capacity(), big);
        // A job of less than half the kept size gets fresh words and frees
        // the kept ones; its own are kept next.
        pool.put(vec![0; big]);
        let small = pool.take(StatusPool::MIN);
        assert!(small.capacity() < big, "{}", small.capacity());
        assert!(pool.0.lock().unwrap().is_none());
        pool.put(small);
        assert_eq!(pool.take(StatusPool::MIN).capacity(), StatusPool::MIN);
    }
}

//! Interpolation and keyframe sampling: the methods, their option words,
//! keyframe [`Tracks`] and the typed [`Engine`] calls over the kernels
//! `interpolate`, `power`, `sample` and `sample_matrix`.
//!
//! All methods take and return quaternions `[x, y, z, w]`; methods that
//! work on another representation convert inside the kernel. Outputs are
//! **not** canonicalized: signs stay continuous along t and along a track.
//!
//! | method | what it does | fallback (status bit 128) |
//! |---|---|---|
//! | [`Method::Lerp`] | `(1−t) a + t b`, raw, not normalized | zero-norm result |
//! | [`Method::Nlerp`] | b into a's hemisphere, lerp, normalize | — |
//! | [`Method::Slerp`] | shortest arc at constant angular speed | — |
//! | [`Method::SlerpLong`] | the other way round (the long arc) | a = ±b: a full turn about a's z axis |
//! | [`Method::MatrixLerp`] | lerp the matrices, then orthonormalize | singular blend: slerp |
//! | [`Method::EulerLerp`] | lerp raw Euler angles (24 sequences) | — (bit 64 at gimbal lock) |
//! | [`Method::AxisAngle`] | each end canonical; turn the axis about n₁ × n₂, lerp the angle | antiparallel axes: a fixed perpendicular |
//!
//! Slerp is computed without trigonometry: with b sign-aligned to a (so
//! the arc between them is at most π/2), the half of the arc that holds
//! t runs from a to the midpoint m = (a + b)/|a + b| (at 2t) or from m to
//! b (at 2t − 1). That half arc H has cos H = |a + b|/2 ≥ cos π/4, and the
//! weights sin((1−s)H)/sin H and sin(sH)/sin H come from Eberly's series
//! in cos H − 1 ("A Fast and Accurate Estimate for SLERP", 2011; 6 terms
//! in f32, 16 in f64, the last one scaled for the tail as Eberly does,
//! truncation error 8.6e-9 / 1.0e-17). So it is finite
//! and unit for identical, nearly identical, opposite-sign and near-180°
//! pairs, and it returns a and b exactly at t = 0 and 1 (where the weights
//! are exactly 1 and 0). The result is not normalized again: for unit ends
//! |q| is 1 within the rounding of the weighted sum (a few ulp, 2.6e-7 in
//! f32 at worst over 2 M random slerps), and ends inside the unit tolerance
//! (not normalized, status 0) give a result inside it. `t` outside
//! [0, 1] is clamped (bit 512). Ends exactly 180° apart (a · b = 0), where
//! both arcs are shortest, take the arc of the canonical rotation from a
//! to b (the first nonzero of conj(a) b's vector part positive), as scipy's
//! `Slerp` does, so either sign of either end gives one path.
//!
//! Thresholds (f32 / f64): the long arc is undefined for Ω < 1e-3 / 1e-7;
//! axes are (anti)parallel for |n₁ × n₂| < 1e-3 / 1e-7; Euler gimbal lock
//! when the middle angle is within 1e-6 / 1e-7 of its singular value;
//! a matrix blend is singular for det < 1e-6 (or a column shorter than that
//! with `cross`).
//!
//! Sampling ([`Engine::sample`]): each sample finds its segment by binary
//! search on the device; keys are sign-aligned along each track (each into
//! its predecessor's hemisphere, a tie at 180° broken as for slerp's ends)
//! when the [`Tracks`] are built; times outside
//! a track clamp to its end keys (bit 512). `squad` is Shoemake's, with the
//! control points `sᵢ = qᵢ exp(−(log(qᵢ⁻¹qᵢ₊₁) + log(qᵢ⁻¹qᵢ₋₁))/4)` and **the
//! end keys as their own neighbours** (q₋₁ = q₀, q_K = q_{K−1}); like
//! Shoemake's it ignores the spacing of the key times.

use crate::cpu::interp::f64 as code;
use crate::engine::ArgNames;
use crate::kernel::Table;
use crate::status::{Status, KEYS_NOT_INCREASING};
use crate::{Engine, Error, Kernel, Real, Result};

/// How [`Method::MatrixLerp`] makes the blended matrix a rotation again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ortho {
    /// The nearest rotation: the polar factor `U Vᵀ` of the SVD (computed
    /// by Higham's scaled Newton iteration).
    #[default]
    Svd,
    /// Gram-Schmidt by cross products on the columns: a = â′,
    /// b = (c′ × a)^, c = a × b.
    Cross,
}

/// The Euler sequence of [`Method::EulerLerp`]: the one type every
/// representation uses ([`crate::rep::EulerSeq`]; `"xyz".parse()`).
pub use crate::rep::EulerSeq;

/// An interpolation method of [`Engine::interpolate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Raw lerp of the quaternions, not normalized.
    Lerp,
    /// Sign-aligned, normalized lerp.
    Nlerp,
    /// Shortest-arc spherical linear interpolation.
    #[default]
    Slerp,
    /// The long arc (the other way round).
    SlerpLong,
    /// Lerp of the rotation matrices, orthonormalized.
    MatrixLerp(Ortho),
    /// Lerp of raw Euler angles in a sequence.
    EulerLerp(EulerSeq),
    /// The lecture's axis-angle method.
    AxisAngle,
}

impl Method {
    /// Parses the CLI names `lerp`, `nlerp`, `slerp`, `slerp-long`,
    /// `matrix-lerp`, `euler-lerp:SEQ`, `axis-angle` (with `ortho` for
    /// `matrix-lerp`).
    pub fn parse(s: &str, ortho: Ortho) -> Option<Method> {
        Some(match s {
            "lerp" => Method::Lerp,
            "nlerp" => Method::Nlerp,
            "slerp" => Method::Slerp,
            "slerp-long" => Method::SlerpLong,
            "matrix-lerp" => Method::MatrixLerp(ortho),
            "axis-angle" => Method::AxisAngle,
            _ => Method::EulerLerp(s.strip_prefix("euler-lerp:")?.parse().ok()?),
        })
    }

    /// The option word (`pc.flags`) of the `interpolate` kernel.
    pub fn flags(self) -> u32 {
        match self {
            Method::Lerp => code::LERP,
            Method::Nlerp => code::NLERP,
            Method::Slerp => code::SLERP,
            Method::SlerpLong => code::SLERP_LONG,
            Method::MatrixLerp(Ortho::Svd) => code::MATRIX_LERP,
            Method::MatrixLerp(Ortho::Cross) => code::MATRIX_LERP | code::LERP_ORTHO_CROSS,
            Method::EulerLerp(seq) => code::EULER_LERP | seq.code() << 8,
            Method::AxisAngle => code::AXIS_ANGLE,
        }
    }
}

/// How [`Engine::sample`] interpolates between keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SampleMethod {
    /// Slerp per segment (agrees with scipy's `Slerp` up to sign).
    #[default]
    Slerp,
    /// Normalized lerp per segment.
    Nlerp,
    /// Shoemake's squad (end keys as their own neighbours).
    Squad,
}

impl SampleMethod {
    /// Parses `slerp`, `nlerp` or `squad`.
    pub fn parse(s: &str) -> Option<SampleMethod> {
        match s {
            "slerp" => Some(SampleMethod::Slerp),
            "nlerp" => Some(SampleMethod::Nlerp),
            "squad" => Some(SampleMethod::Squad),
            _ => None,
        }
    }

    /// The option word of the `sample` kernels.
    pub fn flags(self) -> u32 {
        match self {
            SampleMethod::Slerp => code::SLERP,
            SampleMethod::Nlerp => code::NLERP,
            SampleMethod::Squad => code::SQUAD,
        }
    }
}

/// Keyframe tracks ready for sampling: T tracks of possibly unequal length,
/// their key times and keys back to back, keys sign-aligned along each
/// track.
#[derive(Debug, Clone)]
pub struct Tracks<R> {
    times: Vec<R>,
    keys: Vec<R>,
    offsets: Vec<u32>,
    /// Tracks whose times do not increase, with the first offending key.
    bad: Vec<(usize, usize)>,
}

impl<R: Real> Tracks<R> {
    /// Tracks from key times and keys back to back; track `t` owns keys
    /// `offsets[t] .. offsets[t + 1]` (`offsets` has T + 1 entries, starts
    /// at 0 and ends at `keys.len()`; every track has at least one key).
    /// Non-increasing key times are not an error here: see
    /// [`Tracks::check`]; their samples get bit 256 and NaN.
    pub fn new(times: &[R], keys: &[[R; 4]], offsets: &[usize]) -> Result<Tracks<R>> {
        if times.len() != keys.len() {
            return Err(Error::Config(format!(
                "{} key times for {} keys: expected one per key",
                times.len(),
                keys.len()
            )));
        }
        let ok = offsets.len() >= 2
            && offsets[0] == 0
            && offsets[offsets.len() - 1] == keys.len()
            && offsets.windows(2).all(|w| w[0] < w[1]);
        if !ok {
            return Err(Error::Config(format!(
                "track offsets must start at 0, increase strictly (every track has a key) and end at the {} keys",
                keys.len()
            )));
        }
        let offsets32 = offsets
            .iter()
            .map(|&o| u32::try_from(o))
            .collect::<std::result::Result<Vec<u32>, _>>()
            .map_err(|_| Error::Config("more than 2^32 keys".into()))?;
        let mut aligned = Vec::with_capacity(keys.len() * 4);
        let mut bad = Vec::new();
        for (track, w) in offsets.windows(2).enumerate() {
            let mut prev: Option<[f64; 4]> = None;
            for k in w[0]..w[1] {
                let q = keys[k].map(|c| c.to_f64());
                // Into the predecessor's hemisphere, by the rule of
                // `slerp`'s ends (a tie at 180° broken by the rotation
                // between them, so the path is a function of the keys).
                let q = match prev {
                    Some(p)
                        if code::joins_negated(
                            p,
                            q,
                            p.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>(),
                        ) =>
                    {
                        q.map(|c| -c)
                    }
                    _ => q,
                };
                aligned.extend(q.map(R::from_f64));
                prev = Some(q);
                if k > w[0]
                    && times[k].partial_cmp(&times[k - 1]) != Some(std::cmp::Ordering::Greater)
                    && bad.last().map(|b: &(usize, usize)| b.0) != Some(track)
                {
                    bad.push((track, k - w[0]));
                }
            }
        }
        Ok(Tracks {
            times: times.to_vec(),
            keys: aligned,
            offsets: offsets32,
            bad,
        })
    }

    /// `tracks` tracks of `k` keys each: `times` holds k shared times or
    /// `tracks × k` (row by row), `keys` `tracks × k` keys.
    pub fn equal(times: &[R], keys: &[[R; 4]], tracks: usize) -> Result<Tracks<R>> {
        if tracks == 0 || keys.len() % tracks != 0 {
            return Err(Error::Config(format!(
                "{} keys do not split into {tracks} equal tracks",
                keys.len()
            )));
        }
        let k = keys.len() / tracks;
        let times: Vec<R> = if times.len() == k && tracks > 1 {
            times.iter().copied().cycle().take(k * tracks).collect()
        } else if times.len() == keys.len() {
            times.to_vec()
        } else {
            return Err(Error::Config(format!(
                "{} key times for {tracks} tracks of {k} keys: expected {k} (shared) or {}",
                times.len(),
                keys.len()
            )));
        };
        let offsets: Vec<usize> = (0..=tracks).map(|t| t * k).collect();
        Tracks::new(&times, keys, &offsets)
    }

    /// The number of tracks.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Always false: a [`Tracks`] has at least one track.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The sign-aligned keys, back to back (`[x, y, z, w]` each).
    pub fn keys(&self) -> &[R] {
        &self.keys
    }

    /// `Err(KeysNotIncreasing)` naming the first track whose key times do
    /// not increase strictly, and the key.
    pub fn check(&self) -> Result<()> {
        match self.bad.first() {
            Some(&(track, key)) => Err(Error::KeysNotIncreasing { track, key }),
            None => Ok(()),
        }
    }
}

/// Keyframe tracks of the shape `orient bench` and `Backend::Auto`'s
/// calibration time sampling on: [`SyntheticTracks::KEYS`] keys one time
/// unit apart per track (uniform random rotations, sign-aligned along each
/// track), [`SyntheticTracks::SAMPLES`] samples per track (fewer tracks
/// for small `n`) at uniform random times over the track, so neighbouring
/// samples rarely share a segment.
#[doc(hidden)]
pub struct SyntheticTracks<R> {
    /// The key times, track by track.
    pub times: Vec<R>,
    /// The keys, 4 scalars each (x, y, z, w).
    pub keys: Vec<R>,
    /// Each track's first key, and the end.
    pub key_offsets: Vec<u32>,
    /// Each track's first sample, and the end.
    pub sample_offsets: Vec<u32>,
    /// The sample times.
    pub at: Vec<R>,
}

impl<R: Real> SyntheticTracks<R> {
    /// Keys per track.
    pub const KEYS: usize = 32;
    /// Samples per track.
    pub const SAMPLES: usize = 1600;

    /// `n` samples, every random number drawn from `unit` (uniform in
    /// [0, 1)): first three per key (Shoemake, "Uniform random rotations",
    /// Graphics Gems III, 1992), then one per sample time.
    pub fn new(n: usize, mut unit: impl FnMut() -> f64) -> Result<SyntheticTracks<R>> {
        let tracks = n.div_ceil(Self::SAMPLES).max(1);
        let big = || Error::Config("synthetic tracks: at most 2^32 samples".into());
        let tau = std::f64::consts::TAU;
        let raw: Vec<[R; 4]> = (0..tracks * Self::KEYS)
            .map(|_| {
                let (u1, u2, u3) = (unit(), unit(), unit());
                let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
                [
                    a * (tau * u2).sin(),
                    a * (tau * u2).cos(),
                    b * (tau * u3).sin(),
                    b * (tau * u3).cos(),
                ]
                .map(R::from_f64)
            })
            .collect();
        let times: Vec<R> = (0..tracks * Self::KEYS)
            .map(|k| R::from_f64((k % Self::KEYS) as f64))
            .collect();
        let keys = Tracks::equal(&times, &raw, tracks)?.keys().to_vec();
        let offsets = |per: &dyn Fn(usize) -> usize| {
            (0..=tracks)
                .map(|t| u32::try_from(per(t)).map_err(|_| big()))
                .collect::<Result<Vec<u32>>>()
        };
        let key_offsets = offsets(&|t| t * Self::KEYS)?;
        let sample_offsets = offsets(&|t| t * n / tracks)?;
        let span = (Self::KEYS - 1) as f64;
        let at = (0..n).map(|_| R::from_f64(unit() * span)).collect();
        Ok(SyntheticTracks {
            times,
            keys,
            key_offsets,
            sample_offsets,
            at,
        })
    }

    /// The tables in the sampling kernels' order.
    pub fn tables(&self) -> Vec<Table<'_, R>> {
        vec![
            Table::Real(&self.times),
            Table::Real(&self.keys),
            Table::Index(&self.key_offsets),
            Table::Index(&self.sample_offsets),
        ]
    }
}

fn flat<const W: usize, R>(s: &[[R; W]]) -> &[R] {
    s.as_flattened()
}

/// Interpolation and sampling. Arguments have `n` elements or one
/// (broadcast); quaternions are normalized before use (bit 4).
impl Engine {
    /// Interpolates `a[i]` to `b[i]` at `t[i]` by `method`.
    pub fn interpolate<R: Real>(
        &self,
        a: &[[R; 4]],
        b: &[[R; 4]],
        t: &[R],
        method: Method,
        out: &mut [[R; 4]],
    ) -> Result<Status> {
        self.run_typed(
            Kernel::Interpolate,
            method.flags(),
            &[flat(a), flat(b), t],
            &mut [out.as_flattened_mut()],
            ArgNames::new(&["a", "b", "t"], &["out"]),
        )
    }

    /// The rotations raised to `t`: the angle scaled by t on the shortest
    /// branch (q canonical, so q and −q give one result), as scipy's
    /// `Rotation.__pow__` (`p (p⁻¹ q)^t` is slerp).
    pub fn power<R: Real>(&self, q: &[[R; 4]], t: &[R], out: &mut [[R; 4]]) -> Result<Status> {
        self.run_typed(
            Kernel::Power,
            0,
            &[flat(q), t],
            &mut [out.as_flattened_mut()],
            ArgNames::new(&["q", "t"], &["out"]),
        )
    }

    /// Samples `tracks` at the times `at`: track `t` owns the samples
    /// `at_offsets[t] .. at_offsets[t + 1]` (T + 1 entries, from 0 to
    /// `at.len()`; a track may have none). Writes quaternions; see
    /// [`Engine::sample_matrix`] for matrices. Samples of tracks whose key
    /// times do not increase get bit 256 and NaN.
    pub fn sample<R: Real>(
        &self,
        tracks: &Tracks<R>,
        method: SampleMethod,
        at: &[R],
        at_offsets: &[usize],
        out: &mut [[R; 4]],
    ) -> Result<Status> {
        self.sample_into(
            Kernel::Sample,
            tracks,
            method,
            at,
            at_offsets,
            out.as_flattened_mut(),
        )
    }

    /// [`Engine::sample`] writing row-major rotation matrices, computed in
    /// the same dispatch.
    pub fn sample_matrix<R: Real>(
        &self,
        tracks: &Tracks<R>,
        method: SampleMethod,
        at: &[R],
        at_offsets: &[usize],
        out: &mut [[R; 9]],
    ) -> Result<Status> {
        self.sample_into(
            Kernel::SampleMatrix,
            tracks,
            method,
            at,
            at_offsets,
            out.as_flattened_mut(),
        )
    }

    fn sample_into<R: Real>(
        &self,
        kernel: Kernel,
        tracks: &Tracks<R>,
        method: SampleMethod,
        at: &[R],
        at_offsets: &[usize],
        out: &mut [R],
    ) -> Result<Status> {
        let ok = at_offsets.len() == tracks.offsets.len()
            && at_offsets[0] == 0
            && at_offsets[at_offsets.len() - 1] == at.len()
            && at_offsets.windows(2).all(|w| w[0] <= w[1]);
        if !ok {
            return Err(Error::Config(format!(
                "sample offsets must have {} entries (one per track, plus one), start at 0, not decrease and end at the {} samples",
                tracks.offsets.len(),
                at.len()
            )));
        }
        let soff = at_offsets
            .iter()
            .map(|&o| u32::try_from(o))
            .collect::<std::result::Result<Vec<u32>, _>>()
            .map_err(|_| Error::Config("more than 2^32 samples".into()))?;
        let tables = [
            Table::Real(&tracks.times),
            Table::Real(&tracks.keys),
            Table::Index(&tracks.offsets),
            Table::Index(&soff),
        ];
        let mut info = self.run_named(
            kernel,
            method.flags(),
            &[at],
            &tables,
            &mut [out],
            Status::default(),
            ArgNames::new(&["at"], &["out"]).with_tables(&[
                "key times",
                "keys",
                "key offsets",
                "sample offsets",
            ]),
        )?;
        // Whole tracks with non-increasing key times are invalid, on every backend.
        let w = kernel.spec().outputs[0].width();
        for &(track, _) in &tracks.bad {
            for i in at_offsets[track]..at_offsets[track + 1] {
                info.status.bits_mut()[i] |= KEYS_NOT_INCREASING;
                out[i * w..(i + 1) * w].fill(R::NAN);
            }
        }
        Ok(info.status)
    }
}

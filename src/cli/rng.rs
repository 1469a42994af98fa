//! A small seeded generator (SplitMix64) for demo and bench inputs.

/// SplitMix64 (Steele, Lea, Flood, "Fast splittable pseudorandom number
/// generators", OOPSLA 2014).
pub struct Rng(u64);

/// SplitMix64's increment (the golden ratio in 64 bits).
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The generator `Rng::new(seed)` becomes after `draws` draws: its
    /// state only ever adds the same constant, so any point of the stream
    /// is reached at once, and parts of one stream can be drawn in
    /// parallel.
    pub fn skipped(seed: u64, draws: u64) -> Self {
        Rng(seed.wrapping_add(draws.wrapping_mul(GAMMA)))
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GAMMA);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A rotation uniform over SO(3) (Shoemake, "Uniform random rotations",
    /// Graphics Gems III, 1992), as x, y, z, w.
    pub fn quat(&mut self) -> [f64; 4] {
        let (u1, u2, u3) = (self.unit(), self.unit(), self.unit());
        let tau = std::f64::consts::TAU;
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        [
            a * (tau * u2).sin(),
            a * (tau * u2).cos(),
            b * (tau * u3).sin(),
            b * (tau * u3).cos(),
        ]
    }
}

/// `n` rotations uniform over SO(3) from `seed`, x, y, z, w each, flat:
/// the same values, bit for bit, as `n` calls of [`Rng::quat`] on
/// `Rng::new(seed)` (then rounded to `R`), drawn in parts on every core
/// (each quaternion takes three draws). Fails (exit 4) when they do not
/// fit in memory.
pub fn quats<R: orient::Real>(n: usize, seed: u64) -> Result<Vec<R>, super::Failure> {
    use rayon::prelude::*;
    const PART: usize = 8192;
    let mut q = super::io::zeroed(n.saturating_mul(4), "the rotations")?;
    q.par_chunks_mut(4 * PART)
        .enumerate()
        .for_each(|(k, part)| {
            let mut rng = Rng::skipped(seed, 3 * (k * PART) as u64);
            for e in part.chunks_exact_mut(4) {
                let v = rng.quat();
                for (c, x) in e.iter_mut().zip(v) {
                    *c = R::from_f64(x);
                }
            }
        });
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::{quats, Rng};

    /// A skipped generator continues the stream where the draws left off,
    /// and `quats` in parts gives the one sequential stream's bits, across
    /// part boundaries.
    #[test]
    fn parts_continue_the_one_stream() {
        let mut a = Rng::new(7);
        for _ in 0..10 {
            a.next_u64();
        }
        let mut b = Rng::skipped(7, 10);
        for _ in 0..5 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        let n = 3 * 8192 + 5;
        let mut seq = Rng::new(42);
        let want: Vec<[f64; 4]> = (0..n).map(|_| seq.quat()).collect();
        let got: Vec<f64> = quats(n, 42).unwrap();
        assert_eq!(got.len(), 4 * n);
        for (i, (g, w)) in got.chunks(4).zip(&want).enumerate() {
            let g: Vec<u64> = g.iter().map(|x| x.to_bits()).collect();
            assert_eq!(g, w.map(f64::to_bits), "quaternion {i}");
        }
    }
}

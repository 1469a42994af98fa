//! `Backend::Auto`'s calibration: for each kernel and precision, the job
//! size from which the GPU beats the CPU on this machine, measured once and
//! cached on disk so later processes choose without starting Vulkan.
//!
//! Measurement (the first `Auto` call of a kernel with at least
//! [`MIN_GPU_N`] elements, when no cached value exists): both backends run
//! the kernel on 2^16, 2^18 and 2^20 seeded elements, taking turns (one
//! warm-up each, then the best of five each, so a slow spell of the
//! machine slows both), and the crossover is the smallest measured size
//! from which the GPU is faster at every larger one, placed between it
//! and the size below by the two backends' lines through those points;
//! below 2^16 and above 2^20 it is extrapolated by the nearest two
//! points' lines (never, if the GPU's slope is not smaller). A crossover
//! beyond 2^20 (the CPU faster at every measured size) is checked at
//! 2^22 before it is believed, and taken from all four sizes: one slow
//! spell during a single measurement once put it at 2.4 M elements for a
//! kernel the CPU ran 2.9x faster at 16 M. The middle size keeps a
//! crossover near 2^16, where both take about as long and two points'
//! lines went wrong by 30x, from being extrapolated across the sizes
//! people run. This costs 0.3 to 1.2 s per kernel (and option word) on
//! lavapipe, once, and about as much again when the crossover needs its
//! check; a size stops repeating after two timed rounds once it has taken
//! 150 ms, so a slow kernel (squad sampling on the CPU) costs about as much.
//! A measurement whose runs fail (an allocation over a budget) is not
//! cached: `Auto` uses the CPU for that kernel in that engine and says so
//! in [`Engine::notice`](crate::Engine::notice). The sampling kernels are measured on tracks of 32
//! evenly spaced keys with 1600 samples each at random times (their cost
//! depends on the tables; this is `orient bench`'s shape).
//!
//! Cache: `$ORIENT_CACHE_DIR`, else `$XDG_CACHE_HOME/orient`, else
//! `$HOME/.cache/orient`, file `calibration-v2.txt`, one line per kernel,
//! option word (a convert or interpolate kernel's cost depends on it),
//! set of broadcast inputs (rotating by one quaternion costs less than by
//! one per point) and precision, keyed by the orient version, a hash of
//! the shaders and CPU loops it was built from (so a changed build
//! recalibrates), the device-selecting environment (`ORIENT_DEVICE`,
//! `VK_DRIVER_FILES`, `VK_ICD_FILENAMES`) and the engine's settings that
//! change its speed (`EngineConfig::device`, `descriptor_bindings`,
//! `claim_work`, and their variables). A relative `XDG_CACHE_HOME`
//! is ignored. Only a regular file of at most 1 MiB is read, and a line
//! that is not valid UTF-8 or not of the form `KEY NAME f32|f64 COUNT` is
//! dropped, not the whole file. A new entry is written into the file as
//! it is then (entries other processes added meanwhile are kept) through
//! a new temporary file renamed over it; where the cache cannot be
//! written, [`Engine::notice`](crate::Engine::notice) says so (every
//! process then measures again). Delete the file to recalibrate.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::interp::SyntheticTracks;
use crate::kernel::{Elem, Kernel, Table};
use crate::{Backend, Engine, Real};

/// Below this many elements `Auto` always uses the CPU: one GPU submit
/// costs 60-250 µs on lavapipe, in which the CPU finishes such a job.
pub const MIN_GPU_N: usize = 4096;

const FILE: &str = "calibration-v2.txt";

/// Part of the cache key: a change of the measurement below measures again.
const METHOD: &str = "three-sizes-interleaved-checked";

/// The job sizes the calibration measures.
const SIZES: [usize; 3] = [1 << 16, 1 << 18, 1 << 20];

/// The time after which one size's measurement stops repeating (after at
/// least two timed rounds), so that a slow kernel's first run stays bounded.
const SIZE_BUDGET: Duration = Duration::from_millis(150);

/// The size a crossover beyond [`SIZES`] is checked at.
const CHECK_SIZE: usize = 1 << 22;

/// Cached crossovers (kernel name, f64) → element count.
pub(crate) struct Calibration {
    map: Mutex<HashMap<(String, bool), u64>>,
    path: Option<PathBuf>,
    key: String,
}

/// The cache folder: `$ORIENT_CACHE_DIR` as given, else an absolute
/// `$XDG_CACHE_HOME` (a relative one is ignored, as the XDG specification
/// says), else `$HOME/.cache`, with `orient` appended to either.
fn cache_dir() -> Option<PathBuf> {
    let env = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    env("ORIENT_CACHE_DIR")
        .or_else(|| {
            env("XDG_CACHE_HOME")
                .filter(|d| d.is_absolute())
                .map(|d| d.join("orient"))
        })
        .or_else(|| env("HOME").map(|h| h.join(".cache").join("orient")))
}

/// The most the cache file is read (it holds a few hundred bytes a
/// build); a larger file is treated as empty.
const MAX_CACHE_BYTES: u64 = 1 << 20;

/// The cache file's well-formed lines (`KEY NAME f32|f64 COUNT`): only a
/// regular file of at most [`MAX_CACHE_BYTES`] is read (not a pipe, which
/// would block, nor a device), and a line that is not valid UTF-8 or not
/// of that form is skipped, not the whole file.
fn cache_lines(path: &Path) -> Vec<(String, String, bool, u64)> {
    use std::io::Read;
    let regular = std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.len() <= MAX_CACHE_BYTES);
    let mut bytes = Vec::new();
    let read = regular
        && std::fs::File::open(path)
            .and_then(|f| f.take(MAX_CACHE_BYTES).read_to_end(&mut bytes))
            .is_ok();
    if !read {
        return Vec::new();
    }
    bytes
        .split(|&b| b == b'\n')
        .filter_map(|line| {
            let line = std::str::from_utf8(line).ok()?;
            let f: Vec<&str> = line.split_whitespace().collect();
            let [key, name, prec, n] = f[..] else {
                return None;
            };
            let f64 = match prec {
                "f32" => false,
                "f64" => true,
                _ => return None,
            };
            Some((key.to_string(), name.to_string(), f64, n.parse().ok()?))
        })
        .collect()
}

/// Writes `text` to a new temporary file beside `path` (created new, so
/// no link planted at its name is followed; a taken name is skipped) and
/// renames it over `path`.
fn replace_file(path: &Path, text: &str) -> std::io::Result<()> {
    use std::io::Write;
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let mut last = None;
    for _ in 0..64 {
        let k = NEXT.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{FILE}.{}-{k}.tmp", std::process::id()));
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp);
        match file {
            Ok(mut f) => {
                let written = f
                    .write_all(text.as_bytes())
                    .and_then(|()| std::fs::rename(&tmp, path));
                if written.is_err() {
                    let _ = std::fs::remove_file(&tmp);
                }
                return written;
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no free temporary name")))
}

/// FNV-1a: a stable hash for the cache key.
fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

impl Calibration {
    /// Reads the cache (a missing or unreadable file is an empty cache).
    /// `settings` are the engine's settings that change its speed (the
    /// device chosen, how buffers are bound and work is shared), part of
    /// the key beside the environment that does.
    pub(crate) fn load(settings: &str) -> Calibration {
        let var = |k: &str| std::env::var(k).unwrap_or_default();
        let key = format!(
            "{:016x}",
            fnv(&format!(
                "{}|{}|{}|{}|{}|{}|{}|{}|{settings}",
                METHOD,
                env!("CARGO_PKG_VERSION"),
                env!("ORIENT_CODE_HASH"),
                var("ORIENT_DEVICE"),
                var("VK_DRIVER_FILES"),
                var("VK_ICD_FILENAMES"),
                var("ORIENT_DESCRIPTOR_BINDINGS"),
                var("ORIENT_CLAIM_WORK")
            ))
        );
        let path = cache_dir().map(|d| d.join(FILE));
        let mut map = HashMap::new();
        for (k, name, f64, n) in path.as_deref().map(cache_lines).unwrap_or_default() {
            if k == key {
                map.insert((name, f64), n);
            }
        }
        Calibration {
            map: Mutex::new(map),
            path,
            key,
        }
    }

    /// The cached crossover of `kernel` with option word `flags` and the
    /// broadcast inputs `broadcast`, if measured.
    pub(crate) fn threshold(
        &self,
        kernel: Kernel,
        flags: u32,
        broadcast: &[bool],
        f64: bool,
    ) -> Option<u64> {
        let map = self.map.lock().ok()?;
        map.get(&(entry_name(kernel, flags, broadcast), f64))
            .copied()
    }

    /// Measures `kernel`'s crossover on `engine` (see [`measure`]),
    /// remembers it and caches it; with it, what `Auto`'s notice should
    /// say: that the cache cannot be written, or that the measurement
    /// failed (then the CPU is used for it in this engine, and nothing is
    /// cached: a failed run says nothing of the speeds).
    pub(crate) fn measure_and_store<R: Real>(
        &self,
        engine: &Engine,
        kernel: Kernel,
        flags: u32,
        broadcast: &[bool],
    ) -> (u64, Option<String>) {
        match measure::<R>(engine, kernel, flags, broadcast) {
            Some(t) => (t, self.store(kernel, flags, broadcast, R::IS_F64, t).err()),
            None => {
                self.remember(kernel, flags, broadcast, R::IS_F64, u64::MAX);
                let why = format!(
                    "the calibration of {} failed; Auto uses the CPU for it in this process",
                    kernel.spec().name
                );
                (u64::MAX, Some(why))
            }
        }
    }

    /// Remembers a crossover for this engine only (a measurement that
    /// failed is not written to the cache).
    fn remember(&self, kernel: Kernel, flags: u32, broadcast: &[bool], f64: bool, n: u64) {
        if let Ok(mut map) = self.map.lock() {
            map.insert((entry_name(kernel, flags, broadcast), f64), n);
        }
    }

    /// Remembers a crossover and writes it to the cache file: the file as
    /// it is now (another process may have added entries since this one
    /// read it) with this entry replaced, through a new temporary file
    /// renamed over it. Where the cache cannot be written, the reason
    /// (the crossover is still remembered; other processes measure again).
    fn store(
        &self,
        kernel: Kernel,
        flags: u32,
        broadcast: &[bool],
        f64: bool,
        n: u64,
    ) -> Result<(), String> {
        self.remember(kernel, flags, broadcast, f64, n);
        let Some(path) = &self.path else {
            return Err(
                "no calibration cache (none of ORIENT_CACHE_DIR, XDG_CACHE_HOME, HOME is set); Auto measures again in every process"
                    .into(),
            );
        };
        let name = entry_name(kernel, flags, broadcast);
        let prec = |f64: bool| if f64 { "f64" } else { "f32" };
        let mut lines: Vec<String> = cache_lines(path)
            .into_iter()
            .filter(|(k, nm, is64, _)| !(*k == self.key && *nm == name && *is64 == f64))
            .map(|(k, nm, is64, c)| format!("{k} {nm} {} {c}", prec(is64)))
            .collect();
        lines.push(format!("{} {name} {} {n}", self.key, prec(f64)));
        lines.sort();
        lines.dedup();
        replace_file(path, &(lines.join("\n") + "\n")).map_err(|e| {
            format!(
                "the calibration cache {} cannot be written ({e}); Auto measures again in every process",
                path.display()
            )
        })
    }
}

/// A cache entry's name: the kernel's, with its option word when it has
/// one (`interpolate:2` is slerp), since the cost of a convert or
/// interpolate kernel depends on it, and the broadcast inputs as a bit
/// mask when there are any (`rotate@2` is rotate by one quaternion: the
/// CPU's fast path for it moves less memory than one per point).
fn entry_name(kernel: Kernel, flags: u32, broadcast: &[bool]) -> String {
    let mut name = kernel.spec().name.to_string();
    if flags != 0 {
        name += &format!(":{flags}");
    }
    let mask = crate::vk::bcast_mask(broadcast.iter().copied());
    if mask != 0 {
        name += &format!("@{mask}");
    }
    name
}

/// A seeded generator of numbers uniform in [0, 1) (a 64-bit LCG's top
/// 53 bits).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Seeded valid inputs for one element layout.
fn inputs<R: Real>(elem: Elem, n: usize, seed: u64) -> Vec<R> {
    let mut unit = uniform(seed);
    let mut next = move || unit() * 2.0 - 1.0;
    let mut v = Vec::with_capacity(n * elem.width());
    for _ in 0..n {
        match elem {
            Elem::Quat => {
                let q = [next(), next(), next(), next()];
                let l = q.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-3);
                v.extend(q.map(|x| R::from_f64(x / l)));
            }
            // The matrix of a random unit quaternion: general rotations, so
            // that a kernel's branches (Shepperd's pivot) are as mixed as
            // in real data, not all alike.
            Elem::Mat3 => {
                let q = [next(), next(), next(), next()];
                let l = q.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-3);
                let [x, y, z, w] = q.map(|c| c / l);
                v.extend(
                    [
                        1.0 - 2.0 * (y * y + z * z),
                        2.0 * (x * y - w * z),
                        2.0 * (x * z + w * y),
                        2.0 * (x * y + w * z),
                        1.0 - 2.0 * (x * x + z * z),
                        2.0 * (y * z - w * x),
                        2.0 * (x * z - w * y),
                        2.0 * (y * z + w * x),
                        1.0 - 2.0 * (x * x + y * y),
                    ]
                    .map(R::from_f64),
                );
            }
            _ => v.extend((0..elem.width()).map(|_| R::from_f64(next()))),
        }
    }
    v
}

/// The CPU's and the GPU's times at `n` elements: one warm-up each, then
/// five runs each, the two backends taking turns; the best of each. None
/// if either fails.
#[allow(clippy::too_many_arguments)]
fn times_at<R: Real>(
    engine: &Engine,
    kernel: Kernel,
    flags: u32,
    ins: &[Vec<R>],
    tables: &[Table<'_, R>],
    bcast: &[bool],
    n: usize,
) -> Option<(f64, f64)> {
    let spec = kernel.spec();
    let refs: Vec<&[R]> = ins.iter().map(|v| v.as_slice()).collect();
    let mut outs: Vec<Vec<R>> = spec
        .outputs
        .iter()
        .map(|e| vec![R::default(); n * e.width()])
        .collect();
    let mut best = [Duration::MAX; 2];
    let started = Instant::now();
    for rep in 0..6 {
        // A slow kernel (squad on the CPU) stops after two timed rounds
        // once this size has taken its share of the time.
        if rep > 2 && started.elapsed() > SIZE_BUDGET {
            break;
        }
        for (b, backend) in [Backend::Cpu, Backend::Gpu].into_iter().enumerate() {
            let mut o: Vec<&mut [R]> = outs.iter_mut().map(|v| v.as_mut_slice()).collect();
            let t = Instant::now();
            engine
                .execute(
                    backend,
                    kernel,
                    flags,
                    n,
                    &refs,
                    bcast,
                    tables,
                    &mut o,
                    Default::default(),
                )
                .ok()?;
            if rep > 0 {
                best[b] = best[b].min(t.elapsed());
            }
        }
    }
    Some((best[0].as_secs_f64(), best[1].as_secs_f64()))
}

/// Measures the element count from which the GPU is faster (u64::MAX:
/// never), with the inputs `broadcast` marks as one shared element. See
/// the module documentation. None when a run failed (an allocation over
/// a budget, say): that says nothing about which backend is faster.
fn measure<R: Real>(
    engine: &Engine,
    kernel: Kernel,
    flags: u32,
    broadcast: &[bool],
) -> Option<u64> {
    let spec = kernel.spec();
    let at = |n: usize| -> Option<(f64, f64)> {
        // A sampling kernel's one input is its tracks' sample times.
        let (ins, tracks) = if spec.tables.is_empty() {
            let ins: Vec<Vec<R>> = spec
                .inputs
                .iter()
                .enumerate()
                .map(|(k, &e)| inputs::<R>(e, if broadcast[k] { 1 } else { n }, k as u64 + 1))
                .collect();
            (ins, None)
        } else {
            let mut tr = SyntheticTracks::<R>::new(n, uniform(9)).ok()?;
            (vec![std::mem::take(&mut tr.at)], Some(tr))
        };
        let tables = tracks.as_ref().map_or(Vec::new(), SyntheticTracks::tables);
        times_at(engine, kernel, flags, &ins, &tables, broadcast, n)
    };
    let (mut sizes, mut cpu, mut gpu) = (SIZES.to_vec(), Vec::new(), Vec::new());
    for &n in &SIZES {
        let (c, g) = at(n)?;
        cpu.push(c);
        gpu.push(g);
    }
    let cross = crossover(&sizes, &cpu, &gpu);
    if cross == u64::MAX || cross <= SIZES[SIZES.len() - 1] as u64 {
        return Some(cross);
    }
    let (c, g) = at(CHECK_SIZE)?;
    sizes.push(CHECK_SIZE);
    cpu.push(c);
    gpu.push(g);
    Some(crossover(&sizes, &cpu, &gpu))
}

/// The crossover from times measured at `sizes` (increasing) on the CPU
/// and the GPU: see the module documentation. At least [`MIN_GPU_N`];
/// `u64::MAX` for never.
fn crossover(sizes: &[usize], cpu: &[f64], gpu: &[f64]) -> u64 {
    let last = sizes.len() - 1;
    // Where two lines through points i and j of each backend meet.
    let meet = |i: usize, j: usize| -> f64 {
        let (ni, nj) = (sizes[i] as f64, sizes[j] as f64);
        let bc = (cpu[j] - cpu[i]) / (nj - ni);
        let bg = (gpu[j] - gpu[i]) / (nj - ni);
        if bg >= bc {
            return f64::INFINITY;
        }
        ni + ((gpu[i] - cpu[i]) / (bc - bg))
    };
    // The smallest size from which the GPU wins at every larger one.
    let from = (0..=last).rev().take_while(|&i| gpu[i] < cpu[i]).last();
    let cross = match from {
        // The CPU wins at the largest size: beyond it, if ever.
        None => meet(last - 1, last).max(sizes[last] as f64),
        // The GPU wins everywhere measured: below the smallest size.
        Some(0) => meet(0, 1).min(sizes[0] as f64),
        // Between the size below and this one.
        Some(i) => meet(i - 1, i).clamp(sizes[i - 1] as f64, sizes[i] as f64),
    };
    if cross.is_finite() {
        cross.max(MIN_GPU_N as f64).round() as u64
    } else {
        u64::MAX
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Times of `a + b n` at the calibration sizes.
    fn line(a: f64, b: f64) -> Vec<f64> {
        SIZES.iter().map(|&n| a + b * n as f64).collect()
    }

    #[test]
    fn crossover_of_two_lines() {
        // CPU 10 ns per element; GPU 200 us + 2 ns: they meet at 25,000.
        let cpu = line(0.0, 10e-9);
        let gpu = line(200e-6, 2e-9);
        assert_eq!(crossover(&SIZES, &cpu, &gpu), 25_000);
        // Meeting at 100,000, between the first and the middle size.
        let gpu = line(800e-6, 2e-9);
        assert_eq!(crossover(&SIZES, &cpu, &gpu), 100_000);
        // Beyond the largest size: 2,000,000.
        let gpu = line(16e-3, 2e-9);
        assert_eq!(crossover(&SIZES, &cpu, &gpu), 2_000_000);
        // A GPU that is never faster, and one faster even at MIN_GPU_N.
        assert_eq!(crossover(&SIZES, &cpu, &line(1e-3, 20e-9)), u64::MAX);
        assert_eq!(crossover(&SIZES, &cpu, &line(0.0, 1e-9)), MIN_GPU_N as u64);
    }

    #[test]
    fn crossover_follows_the_measured_sizes() {
        // A noisy first point that a line through the outer two points
        // alone would carry far off: the GPU loses at 2^16 and wins at
        // 2^18 and 2^20, so the crossover lies between 2^16 and 2^18.
        let cpu = [1.0e-3, 4.0e-3, 16.0e-3];
        let gpu = [1.1e-3, 2.0e-3, 6.0e-3];
        let n = crossover(&SIZES, &cpu, &gpu);
        assert!((SIZES[0] as u64..=SIZES[1] as u64).contains(&n), "{n}");
        // A win at 2^16 only (noise), lost at 2^18: not a crossover there.
        let gpu = [0.9e-3, 4.5e-3, 12.0e-3];
        let n = crossover(&SIZES, &cpu, &gpu);
        assert!((SIZES[1] as u64..=SIZES[2] as u64).contains(&n), "{n}");
    }

    #[test]
    fn a_crossover_beyond_the_sizes_is_checked_at_a_fourth() {
        // The CPU 4.2 ns per element, the GPU 10 ns, but the GPU's 2^18
        // run slowed by a spell of the machine: its 2^18 -> 2^20 line is
        // flatter than the CPU's and meets it beyond 2^20.
        let cpu: Vec<f64> = SIZES.iter().map(|&n| 20e-6 + 4.2e-9 * n as f64).collect();
        let mut gpu: Vec<f64> = SIZES.iter().map(|&n| 250e-6 + 10e-9 * n as f64).collect();
        gpu[1] *= 3.0;
        let n = crossover(&SIZES, &cpu, &gpu);
        assert!(n > SIZES[2] as u64 && n < u64::MAX, "{n}");
        // Checked at 2^22: the GPU's line from 2^20 is steeper, never.
        let sizes = [SIZES[0], SIZES[1], SIZES[2], CHECK_SIZE];
        let at = |a: f64, b: f64| a + b * CHECK_SIZE as f64;
        let (cpu4, gpu4) = (
            [&cpu[..], &[at(20e-6, 4.2e-9)]].concat(),
            [&gpu[..], &[at(250e-6, 10e-9)]].concat(),
        );
        assert_eq!(crossover(&sizes, &cpu4, &gpu4), u64::MAX);
        // A GPU that does win by 2^22 keeps its crossover, now between the
        // last two sizes.
        let gpu4 = [&gpu[..], &[at(5e-3, 2e-9)]].concat();
        let n = crossover(&sizes, &cpu4, &gpu4);
        assert!((SIZES[2] as u64..=CHECK_SIZE as u64).contains(&n), "{n}");
    }

    /// A scratch folder of this test.
    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("orient-cal-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn calibration(path: PathBuf) -> Calibration {
        Calibration {
            map: Mutex::new(HashMap::new()),
            path: Some(path),
            key: "k1".into(),
        }
    }

    #[test]
    fn a_bad_line_is_dropped_not_the_file() {
        let d = scratch("lines");
        let p = d.join(FILE);
        std::fs::write(
            &p,
            b"k1 rotate f32 100\n\xff\xfe junk\nk1 compose f16 0\nk1 slerp f64 -5\nk1 a b c d\nk2 rotate f64 7\n",
        )
        .unwrap();
        let lines = cache_lines(&p);
        assert_eq!(
            lines,
            vec![
                ("k1".into(), "rotate".into(), false, 100),
                ("k2".into(), "rotate".into(), true, 7)
            ]
        );
        // Storing keeps the good lines and drops the bad ones.
        let c = calibration(p.clone());
        c.store(Kernel::Compose, 0, &[false, false], false, 5)
            .unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert_eq!(
            text,
            "k1 compose f32 5\nk1 rotate f32 100\nk2 rotate f64 7\n"
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Another process's entry, written after this one read the cache,
    /// survives this one's store.
    #[test]
    fn a_store_keeps_what_others_wrote_meanwhile() {
        let d = scratch("merge");
        let p = d.join(FILE);
        let c = calibration(p.clone());
        std::fs::write(&p, "k1 rotate f64 9\n").unwrap();
        c.store(Kernel::Rotate, 0, &[false, false], false, 3)
            .unwrap();
        c.store(Kernel::Rotate, 0, &[false, false], false, 4)
            .unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert_eq!(text, "k1 rotate f32 4\nk1 rotate f64 9\n");
        let _ = std::fs::remove_dir_all(&d);
    }

    /// A pipe or a device at the cache's name is not read (a pipe would
    /// block), and links planted at temporary names are not followed.
    #[cfg(unix)]
    #[test]
    fn only_a_regular_file_is_read_and_temporaries_are_new() {
        let d = scratch("special");
        let fifo = d.join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            assert!(cache_lines(&fifo).is_empty());
        }
        let zero = d.join("zero");
        std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
        assert!(cache_lines(&zero).is_empty());
        let victim = d.join("victim");
        std::fs::write(&victim, "precious").unwrap();
        for k in 0..8 {
            let tmp = d.join(format!(".{FILE}.{}-{k}.tmp", std::process::id()));
            std::os::unix::fs::symlink(&victim, tmp).unwrap();
        }
        let p = d.join(FILE);
        replace_file(&p, "k1 rotate f32 1\n").unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "k1 rotate f32 1\n");
        assert!(!std::fs::symlink_metadata(&p)
            .unwrap()
            .file_type()
            .is_symlink());
        let _ = std::fs::remove_dir_all(&d);
    }
}

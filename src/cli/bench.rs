//! `orient bench`: in one run, the machine's memory-bandwidth ceiling
//! (measured before and after the runs; fractions are of the higher), then
//! every op at every size on every backend (elements/s, GB/s, fraction of
//! the triad ceiling, medians after warm-up, the backends of one op and
//! size taking turns so that a drifting machine slows them alike), call
//! latency for small N,
//! and pipeline-creation and first-dispatch times. `--json` prints one
//! object; `--plot FILE.svg` draws GB/s against N per backend with the
//! ceiling as a line.
//!
//! Ops are the kernels by name, plus `<kernel>_one` for the point kernels
//! (`rotate_one`, `rigid_quat_one`, `rigid_matrix_one`): every point by
//! one shared rotation (and translation), the broadcast case.
//!
//! `sample` is keyframe sampling by slerp: tracks of 32 keys, 1600 samples
//! per track at random times (see `orient::interp::SyntheticTracks`). Inputs are seeded random
//! rotations and scalars in [-1, 1], except interpolate's t (`slerp` and
//! `interpolate`), which is in [0, 1]: outside it the kernel clamps onto
//! an end and flags the element, a path that would stand for half the
//! elements otherwise.
//!
//! Bytes per element of an op: every input and output element it reads or
//! writes plus the 4-byte status word (broadcast inputs and the tables of
//! `sample`, under 2 % of its traffic and cache-resident per track,
//! are not counted); e.g. rotate f32 with a quaternion per point is
//! 12 + 16 + 12 + 4 = 44 B, rotate_one 12 + 12 + 4 = 28 B, sample 4 + 16 + 4
//! = 24 B.

use std::time::{Duration, Instant};

use super::demo::inputs;
use super::{json, Args, Failure};
use orient::interp::SyntheticTracks;
use orient::{Backend, Engine, Kernel, Real};

/// Copy and triad bandwidth with all threads (GB = 1e9 bytes).
pub struct Ceiling {
    pub copy_gbs: f64,
    pub triad_gbs: f64,
    pub threads: usize,
    pub bytes: usize,
    /// Triad measured before the runs ([`Ceiling::higher`]; `triad_gbs`
    /// for a single measurement).
    pub triad_before_gbs: f64,
    /// Triad measured after the runs (likewise).
    pub triad_after_gbs: f64,
}

impl Ceiling {
    /// The higher of a ceiling measured before the runs and one after: a
    /// shared machine's bandwidth drifts over minutes, and a fraction of
    /// the higher one never flatters the kernels.
    pub fn higher(before: Ceiling, after: Ceiling) -> Ceiling {
        Ceiling {
            copy_gbs: before.copy_gbs.max(after.copy_gbs),
            triad_gbs: before.triad_gbs.max(after.triad_gbs),
            triad_before_gbs: before.triad_gbs,
            triad_after_gbs: after.triad_gbs,
            ..before
        }
    }
}

/// Streams arrays far larger than any cache, with all threads: copy
/// (`b = a`, 2 arrays moved) and triad (`a = b + s c`, 3 arrays moved);
/// medians of 7 after a warm-up.
pub fn ceiling() -> Ceiling {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let len = 1usize << 25; // 32 Mi f64 = 256 MiB per array
    let mut a = vec![1.0f64; len];
    let mut b = vec![2.0f64; len];
    let c = vec![3.0f64; len];
    let chunk = len.div_ceil(threads);
    let mut copy = Vec::new();
    let mut triad = Vec::new();
    for rep in 0..8 {
        let t = Instant::now();
        std::thread::scope(|s| {
            for (dst, src) in b.chunks_mut(chunk).zip(a.chunks(chunk)) {
                s.spawn(move || dst.copy_from_slice(src));
            }
        });
        let tc = t.elapsed();
        let t = Instant::now();
        std::thread::scope(|s| {
            for ((dst, x), y) in a
                .chunks_mut(chunk)
                .zip(b.chunks(chunk))
                .zip(c.chunks(chunk))
            {
                s.spawn(move || {
                    for ((d, x), y) in dst.iter_mut().zip(x).zip(y) {
                        *d = x + 0.5 * y;
                    }
                });
            }
        });
        let tt = t.elapsed();
        if rep > 0 {
            copy.push(tc);
            triad.push(tt);
        }
    }
    std::hint::black_box(&a);
    let bytes = len * 8;
    let triad_gbs = 3.0 * bytes as f64 / median(triad).as_secs_f64() / 1e9;
    Ceiling {
        copy_gbs: 2.0 * bytes as f64 / median(copy).as_secs_f64() / 1e9,
        triad_gbs,
        threads,
        bytes,
        triad_before_gbs: triad_gbs,
        triad_after_gbs: triad_gbs,
    }
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// One measured point.
pub struct Point {
    pub op: String,
    pub n: usize,
    pub backend: &'static str,
    pub elems_per_s: f64,
    pub gbs: f64,
    pub fraction_of_triad: f64,
    /// The median of the GPU's own time (timestamps) in this backend's
    /// calls, for the GPU backends.
    pub kernel_secs: Option<f64>,
}

/// One benchmarked op: a kernel, with every input but the first broadcast
/// when `one` is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Op {
    pub kernel: Kernel,
    pub one: bool,
    /// The kernel's option word, with the name it goes by (`slerp`).
    pub flags: Option<(u32, &'static str)>,
}

impl Op {
    /// Its name on the command line and in the report.
    pub fn name(self) -> String {
        let k = self.kernel.spec().name;
        match (self.flags, self.one) {
            (Some((_, alias)), _) => alias.to_string(),
            (None, true) => format!("{k}_one"),
            (None, false) => k.to_string(),
        }
    }

    /// Every op `--ops` accepts: each kernel (`interpolate` with its
    /// default method, lerp; `convert_quat_vec3` to rotation vectors),
    /// `slerp` (interpolate by slerp), `sample` and `sample_matrix`
    /// (keyframe sampling by slerp to quaternions and to matrices, see
    /// `SyntheticTracks`), `quat_to_euler` (`convert_quat_vec3` to
    /// intrinsic ZYX Euler angles, yaw-pitch-roll), then the `_one`
    /// variants.
    pub fn all() -> Vec<Op> {
        let each = Kernel::ALL.iter().map(|&kernel| Op {
            kernel,
            one: false,
            flags: None,
        });
        let slerp = Op {
            kernel: Kernel::Interpolate,
            one: false,
            flags: Some((orient::interp::Method::Slerp.flags(), "slerp")),
        };
        let sample = Op {
            kernel: Kernel::Sample,
            one: false,
            flags: Some((orient::interp::SampleMethod::Slerp.flags(), "sample")),
        };
        let sample_matrix = Op {
            kernel: Kernel::SampleMatrix,
            flags: Some((orient::interp::SampleMethod::Slerp.flags(), "sample_matrix")),
            ..sample
        };
        let one = Kernel::ALL
            .iter()
            .filter(|k| {
                let s = k.spec();
                s.inputs.len() > 1
                    && s.inputs[0] == orient::kernel::Elem::Vec3
                    && s.tables.is_empty()
            })
            .map(|&kernel| Op {
                kernel,
                one: true,
                flags: None,
            });
        let zyx: orient::rep::EulerSeq = "ZYX".parse().expect("a sequence");
        let euler = Op {
            kernel: Kernel::ConvertQuatVec3,
            one: false,
            flags: Some((
                orient::rep::convert_flags(
                    orient::rep::Rep::Quat,
                    orient::rep::Rep::Euler(zyx),
                    &Default::default(),
                ),
                "quat_to_euler",
            )),
        };
        each.chain([slerp, sample, sample_matrix, euler])
            .chain(one)
            .collect()
    }

    /// Whether input `k` is one shared element.
    fn broadcast(self, k: usize) -> bool {
        self.one && k > 0
    }
}

/// One op's inputs and outputs, allocated once. The status words are the
/// caller's to reuse (`Engine::run_reusing`): each backend keeps its own
/// (see [`time_interleaved`]).
struct Job<R: Real> {
    kernel: Kernel,
    flags: u32,
    ins: Vec<Vec<R>>,
    tables: Option<SyntheticTracks<R>>,
    outs: Vec<Vec<R>>,
    /// The inputs and outputs again in buffers the GPU engine allocated
    /// (`gpu-e2e`), once [`Job::alloc_buffers`] made them.
    bufs: Option<Buffers<R>>,
}

/// A job's inputs (filled once) and outputs in `Engine::alloc` buffers.
struct Buffers<R: Real> {
    ins: Vec<orient::HostBuffer<R>>,
    outs: Vec<orient::HostBuffer<R>>,
}

/// How one bench backend calls the engine: on the job's slices, or on its
/// [`Buffers`].
#[derive(Clone, Copy)]
enum Via<'e> {
    Slices(&'e Engine),
    Buffers(&'e Engine),
}

impl<R: Real> Job<R> {
    fn new(op: Op, n: usize, reference: &Engine) -> Result<Self, Failure> {
        let kernel = op.kernel;
        let spec = kernel.spec();
        let mut rng = super::rng::Rng::new(0xBE4C ^ n as u64);
        // The kernels with tables are the keyframe-sampling ones, which
        // take sample times and these tracks.
        let (ins, tables) = if spec.tables.is_empty() {
            let mut ins: Vec<Vec<R>> = spec
                .inputs
                .iter()
                .enumerate()
                .map(|(k, &e)| {
                    inputs::<R>(e, if op.broadcast(k) { 1 } else { n }, &mut rng, reference)
                })
                .collect::<Result<_, _>>()?;
            if kernel == Kernel::Interpolate {
                for t in ins[2].iter_mut() {
                    *t = R::from_f64((t.to_f64() + 1.0) / 2.0);
                }
            }
            (ins, None)
        } else {
            let mut tracks = SyntheticTracks::new(n, || rng.unit())?;
            let at = std::mem::take(&mut tracks.at);
            (vec![at], Some(tracks))
        };
        let outs = spec
            .outputs
            .iter()
            .map(|e| super::io::zeroed(n.saturating_mul(e.width()), "the job's outputs"))
            .collect::<Result<_, _>>()?;
        Ok(Job {
            kernel,
            flags: op.flags.map_or(0, |f| f.0),
            ins,
            tables,
            outs,
            bufs: None,
        })
    }

    /// One call on the job's slices, writing the status into `reuse`'s
    /// words (they come back in the result's status).
    fn run(&mut self, engine: &Engine, reuse: orient::Status) -> Result<orient::RunInfo, Failure> {
        let tables = self
            .tables
            .as_ref()
            .map_or(Vec::new(), SyntheticTracks::tables);
        let ins: Vec<&[R]> = self.ins.iter().map(|v| v.as_slice()).collect();
        let mut outs: Vec<&mut [R]> = self.outs.iter_mut().map(|v| v.as_mut_slice()).collect();
        Ok(engine.run_reusing(self.kernel, self.flags, &ins, &tables, &mut outs, reuse)?)
    }

    /// Copies the job into buffers `engine` allocated, for
    /// [`Via::Buffers`].
    fn alloc_buffers(&mut self, engine: &Engine) -> Result<(), Failure> {
        let mut ins = Vec::new();
        for v in &self.ins {
            let mut b = engine.alloc::<R>(v.len())?;
            b.copy_from_slice(v);
            ins.push(b);
        }
        let mut outs = Vec::new();
        for v in &self.outs {
            outs.push(engine.alloc::<R>(v.len())?);
        }
        self.bufs = Some(Buffers { ins, outs });
        Ok(())
    }

    /// One call: [`Job::run`], or `Engine::run_buffers` on the
    /// [`Buffers`] (the `gpu-e2e` backend, the whole call with nothing to
    /// copy); the status goes into `reuse`'s words as in [`Job::run`].
    fn call(&mut self, via: Via<'_>, reuse: orient::Status) -> Result<orient::RunInfo, Failure> {
        let engine = match via {
            Via::Slices(e) => return self.run(e, reuse),
            Via::Buffers(e) => e,
        };
        let tables = self
            .tables
            .as_ref()
            .map_or(Vec::new(), SyntheticTracks::tables);
        let bufs = self
            .bufs
            .as_mut()
            .ok_or_else(|| Failure::runtime("bench: buffers not allocated".to_string()))?;
        let in_refs: Vec<&orient::HostBuffer<R>> = bufs.ins.iter().collect();
        let mut out_refs: Vec<&mut orient::HostBuffer<R>> = bufs.outs.iter_mut().collect();
        Ok(engine.run_buffers(
            self.kernel,
            self.flags,
            &in_refs,
            &tables,
            &mut out_refs,
            reuse,
        )?)
    }
}

/// The calls one backend made so far, in [`time_interleaved`].
#[derive(Default)]
struct Calls {
    walls: Vec<Duration>,
    kernels: Vec<Duration>,
    spent: Duration,
    /// This backend's status words, reused from call to call as a caller
    /// would. One set shared by all backends handed the CPU ones fresh
    /// pages whenever the GPU's mapped words came before them (its first
    /// touch of 64 MB cost as much as the kernel: `cpu` 0.8-0.9x at 16 M).
    status: orient::Status,
}

impl Calls {
    /// Enough for a median: `reps` calls and at least 0.3 s of them (a
    /// median of many for small jobs), or 3 once 1.5 s are spent, or
    /// [`Calls::MAX`].
    fn enough(&self, reps: usize) -> bool {
        let n = self.walls.len();
        (n >= reps.max(3) && self.spent >= Duration::from_millis(300))
            || (n >= 3 && self.spent >= Duration::from_millis(1500))
            || n >= Self::MAX
    }

    /// The most calls one backend makes.
    const MAX: usize = 5000;
}

/// Median wall time and (GPU) kernel time of each of `vias` on `job`,
/// after one warm-up call each (whose status must show no invalid
/// element: a benchmark of the error path would mislead). The backends
/// take turns, about 25 ms (at most 100 calls) each and each round in a
/// fresh seeded random order, until every one has enough
/// ([`Calls::enough`]): a machine whose speed drifts then slows every
/// backend alike, and their ratios stay true. The order is shuffled, not
/// rotated, because a rotation keeps each backend after the same one
/// (nearly always: `auto` followed the one-thread reference in 4 of 5
/// rounds, and measured 0.82-0.87x of `cpu` while running the very same
/// code). Each backend reuses its own status words ([`Calls::status`]).
fn time_interleaved<R: Real>(
    job: &mut Job<R>,
    vias: &[Via<'_>],
    reps: usize,
) -> Result<Vec<(Duration, Option<Duration>)>, Failure> {
    let mut calls: Vec<Calls> = vias.iter().map(|_| Calls::default()).collect();
    for (&via, c) in vias.iter().zip(&mut calls) {
        let info = job.call(via, orient::Status::default())?;
        info.status
            .check()
            .map_err(|e| Failure::runtime(format!("bench inputs: {e}")))?;
        c.status = info.status;
    }
    let mut rng = super::rng::Rng::new(0x0DE5);
    let mut order: Vec<usize> = (0..vias.len()).collect();
    while !calls.iter().all(|c| c.enough(reps)) {
        // Fisher-Yates: every order alike, so that none follows the same
        // one each round (the slow one-thread reference, say).
        for k in (1..order.len()).rev() {
            order.swap(k, (rng.next_u64() % (k as u64 + 1)) as usize);
        }
        for &i in &order {
            let (via, c) = (vias[i], &mut calls[i]);
            if c.walls.len() >= Calls::MAX {
                continue;
            }
            let (turn, before) = (Instant::now(), c.walls.len());
            loop {
                let reuse = std::mem::take(&mut c.status);
                let t = Instant::now();
                let mut info = job.call(via, reuse)?;
                let wall = t.elapsed();
                c.status = std::mem::take(&mut info.status);
                c.walls.push(wall);
                c.spent += wall;
                c.kernels.extend(info.kernel_time);
                // At most 100 calls a turn: small jobs then take ten turns
                // or more, not all their calls in one burst.
                let this_turn = c.walls.len() - before;
                if turn.elapsed() >= Duration::from_millis(25)
                    || this_turn >= 100
                    || c.walls.len() >= Calls::MAX
                {
                    break;
                }
            }
        }
    }
    Ok(calls
        .into_iter()
        .map(|c| {
            let k = (!c.kernels.is_empty()).then(|| median(c.kernels));
            (median(c.walls), k)
        })
        .collect())
}

/// Bytes an op reads and writes per element (see the module doc).
pub fn bytes_per_element<R: Real>(op: Op) -> usize {
    let spec = op.kernel.spec();
    let scalars: usize = spec
        .inputs
        .iter()
        .enumerate()
        .filter(|(k, _)| !op.broadcast(*k))
        .map(|(_, e)| e)
        .chain(spec.outputs)
        .map(|e| e.width())
        .sum();
    scalars * std::mem::size_of::<R>() + 4
}

/// `orient bench --help`: the options and every op's name.
pub fn help() -> String {
    let names: Vec<String> = Op::all().into_iter().map(Op::name).collect();
    let ops = super::name_list(&names);
    format!(
        "\
orient bench: this machine's memory ceiling (copy, triad; all threads), then every
op's throughput per size and backend (gpu-kernel, gpu-e2e, gpu-slice, cpu,
reference, auto) as medians, with bytes/s and the fraction of the triad ceiling;
the latency of one call for N = 1 ... 1024, and pipeline and first-dispatch times

usage: orient bench [--ops LIST] [--n LIST] [--dtype f32|f64] [--reps K] [--json]
                    [--plot FILE.svg] [--quiet]
  --ops LIST     ops to measure, comma-separated (default: all of them)
  --n LIST       sizes, comma-separated counts of at least 1 (1000, 1e6, 2^24;
                 default 1000,100000,1000000,16777216)
  --dtype        f32 (default) or f64
  --reps K       timed runs per op, size and backend (default 7)
  --json         one JSON object on stdout instead of the table
  --plot FILE    throughput against N per backend, with the ceiling (SVG); it
                 replaces an earlier plot without --force (it is regenerated)
  --quiet        no progress lines on stderr
example: orient bench --ops rotate_one,slerp --n 1e6,2^24 --plot bench.svg

ops:
{ops}
"
    )
}

/// `--n`'s sizes: counts of at least 1 (a rate over no elements, and the
/// plot's logarithmic axis at 0, mean nothing).
fn parse_list(s: &str) -> Result<Vec<usize>, Failure> {
    s.split(',')
        .map(|x| match super::count("--n", x)? {
            0 => Err(Failure::usage("--n: sizes must be at least 1 (got 0)")),
            n => Ok(n),
        })
        .collect()
}

pub fn run(mut args: Args) -> Result<(), Failure> {
    let all = Op::all();
    let ops: Vec<Op> = match args.value("--ops")? {
        None => all,
        Some(list) => list
            .split(',')
            .map(|name| {
                all.iter()
                    .copied()
                    .find(|op| op.name() == name.trim())
                    .ok_or_else(|| {
                        Failure::usage(format!(
                            "--ops: no op named {name:?} (`orient bench --help` lists them)"
                        ))
                    })
            })
            .collect::<Result<_, _>>()?,
    };
    let ns = match args.value("--n")? {
        None => vec![1_000, 100_000, 1_000_000, 16_777_216],
        Some(s) => parse_list(&s)?,
    };
    let as_json = args.flag("--json");
    // The plot replaces an earlier one (it is regenerated, not data);
    // checked now, written at the end through a temporary file.
    let plot = match args.value("--plot")? {
        Some(p) if p == "-" || p == "/dev/stdout" => {
            return Err(Failure::usage(
                "--plot -: stdout holds the table (or the JSON); name a file for the plot",
            ))
        }
        Some(p) => Some(super::io::Output::check(&p, &[], true)?),
        None => None,
    };
    let quiet = args.flag("--quiet");
    let f64 = match args.value("--dtype")?.as_deref() {
        None | Some("f32") => false,
        Some("f64") => true,
        Some(d) => {
            return Err(Failure::usage(format!(
                "--dtype expects f32 or f64, got {d:?}"
            )))
        }
    };
    let reps = match args.value("--reps")? {
        None => 7,
        Some(r) => match r.parse::<usize>() {
            Ok(r) if r >= 1 => r,
            _ => {
                return Err(Failure::usage(format!(
                    "--reps expects a count of at least 1, got {r:?}"
                )))
            }
        },
    };
    args.finish()?;
    if f64 {
        bench::<f64>(&ops, &ns, reps, as_json, plot, quiet)
    } else {
        bench::<f32>(&ops, &ns, reps, as_json, plot, quiet)
    }
}

fn bench<R: Real>(
    ops: &[Op],
    ns: &[usize],
    reps: usize,
    as_json: bool,
    plot: Option<super::io::Output>,
    quiet: bool,
) -> Result<(), Failure> {
    let progress = |msg: &str| {
        if !quiet {
            eprintln!("bench: {msg}");
        }
    };
    progress("measuring the memory ceiling (copy, triad; all threads)");
    let before = ceiling();
    let reference = Engine::new(Backend::Reference)?;
    let cpu = Engine::new(Backend::Cpu)?;
    let t = Instant::now();
    let gpu = Engine::new(Backend::Gpu);
    // None without a GPU: nothing was created to time.
    let engine_create = gpu.is_ok().then(|| t.elapsed());
    let auto = Engine::new(Backend::Auto)?;
    let gpu = match gpu {
        Ok(g) => Some(g),
        Err(e) => {
            progress(&format!(
                "no GPU backend ({e}); measuring the CPU backends only"
            ));
            None
        }
    };
    let (device, driver) = gpu
        .as_ref()
        .and_then(|g| g.device())
        .map_or(("none".to_string(), "none".to_string()), |d| {
            (d.name.clone(), d.driver.clone())
        });
    let mut points = Vec::new();
    for &op in ops {
        let bpe = bytes_per_element::<R>(op) as f64;
        let name = op.name();
        for &n in ns {
            let mut job = Job::<R>::new(op, n, &reference)?;
            let mut backends = Vec::new();
            if let Some(g) = &gpu {
                job.alloc_buffers(g)?;
                backends.extend([("gpu-slice", Via::Slices(g)), ("gpu-e2e", Via::Buffers(g))]);
            }
            backends.extend([
                ("cpu", Via::Slices(&cpu)),
                ("reference", Via::Slices(&reference)),
                ("auto", Via::Slices(&auto)),
            ]);
            let names: Vec<&str> = backends.iter().map(|b| b.0).collect();
            progress(&format!("{name} n={n}: {}, taking turns", names.join(", ")));
            let vias: Vec<Via<'_>> = backends.iter().map(|b| b.1).collect();
            let times = time_interleaved(&mut job, &vias, reps)?;
            let mut push = |backend: &'static str, t: Duration, kernel: Option<Duration>| {
                let eps = n as f64 / t.as_secs_f64().max(1e-12);
                let gbs = eps * bpe / 1e9;
                points.push(Point {
                    op: name.clone(),
                    n,
                    backend,
                    elems_per_s: eps,
                    gbs,
                    fraction_of_triad: 0.0, // once the ceiling is known
                    kernel_secs: kernel.map(|k| k.as_secs_f64()),
                });
            };
            for (&(backend, _), (wall, kernel)) in backends.iter().zip(times) {
                // The slice calls' timestamps: the GPU's own time.
                if let ("gpu-slice", Some(k)) = (backend, kernel) {
                    push("gpu-kernel", k, Some(k));
                }
                push(backend, wall, kernel);
            }
        }
    }
    progress("measuring the memory ceiling again");
    let ceil = Ceiling::higher(before, ceiling());
    for p in &mut points {
        p.fraction_of_triad = p.gbs / ceil.triad_gbs;
    }
    // Latency of one call for small N (rotate, or the first op).
    let lat_op = ops
        .iter()
        .copied()
        .find(|op| op.kernel == Kernel::Rotate)
        .unwrap_or(ops[0]);
    let mut latency = Vec::new();
    progress("latency of one call, N = 1 .. 1024");
    for n in [1usize, 16, 256, 1024] {
        let mut job = Job::<R>::new(lat_op, n, &reference)?;
        let mut engines: Vec<(&str, &Engine)> =
            vec![("cpu", &cpu), ("reference", &reference), ("auto", &auto)];
        if let Some(g) = &gpu {
            engines.insert(0, ("gpu", g));
        }
        for (name, e) in engines {
            let mut status = job.run(e, orient::Status::default())?.status;
            let mut t = Vec::new();
            for _ in 0..51 {
                let s = Instant::now();
                let mut info = job.run(e, std::mem::take(&mut status))?;
                t.push(s.elapsed());
                status = std::mem::take(&mut info.status);
            }
            latency.push((n, name, median(t)));
        }
    }
    // Pipeline creation and the first dispatch (lavapipe compiles then).
    let mut compile = Vec::new();
    if gpu.is_some() {
        progress("pipeline creation and first-dispatch times (fresh engine)");
        let fresh = Engine::new(Backend::Gpu)?;
        let mut kernels: Vec<Kernel> = Vec::new();
        for op in ops {
            if !kernels.contains(&op.kernel) {
                kernels.push(op.kernel);
            }
        }
        for kernel in kernels {
            let t = Instant::now();
            fresh.prepare::<R>(kernel)?;
            let create = t.elapsed();
            let op = Op {
                kernel,
                one: false,
                flags: None,
            };
            let mut job = Job::<R>::new(op, 1, &reference)?;
            let t = Instant::now();
            job.run(&fresh, orient::Status::default())?;
            let first = t.elapsed();
            let t = Instant::now();
            job.run(&fresh, orient::Status::default())?;
            let second = t.elapsed();
            compile.push((kernel.spec().name, create, first, second));
        }
    }
    let report = Report {
        device: &device,
        driver: &driver,
        ceil: &ceil,
        points: &points,
        latency: &latency,
        engine_create,
        compile: &compile,
        dtype: R::NAME,
    };
    if as_json {
        print_json(&report);
    } else {
        print_table(&report);
    }
    if let Some(out) = plot {
        let svg = super::plot::throughput_svg(&points, &ceil, &device, R::NAME);
        out.write_bytes(svg.as_bytes())?;
        progress(&format!("plot written to {}", out.path()));
    }
    Ok(())
}

type Latency<'a> = (usize, &'a str, Duration);
type Compile<'a> = (&'a str, Duration, Duration, Duration);

/// Everything one run measured, as the text and JSON printers take it.
#[derive(Clone, Copy)]
struct Report<'a> {
    device: &'a str,
    driver: &'a str,
    ceil: &'a Ceiling,
    points: &'a [Point],
    latency: &'a [Latency<'a>],
    /// The GPU engine's creation time (None without a GPU).
    engine_create: Option<Duration>,
    compile: &'a [Compile<'a>],
    dtype: &'a str,
}

fn print_table(r: &Report<'_>) {
    let Report {
        device,
        driver,
        ceil,
        points,
        latency,
        engine_create,
        compile,
        dtype,
    } = *r;
    println!("orient bench ({dtype}) on {device} [{driver}]");
    println!(
        "memory ceiling ({} threads, {} MiB arrays): copy {:.1} GB/s, triad {:.1} GB/s",
        ceil.threads,
        ceil.bytes >> 20,
        ceil.copy_gbs,
        ceil.triad_gbs
    );
    let (before, after) = (ceil.triad_before_gbs, ceil.triad_after_gbs);
    println!("  (the higher of before and after the runs: triad {before:.1} then {after:.1} GB/s)");
    if before.max(after) > 1.25 * before.min(after) {
        println!("  note: the memory bandwidth changed during the run (a shared machine); compare ratios within one run");
    }
    println!(
        "{:<16} {:>10} {:<11} {:>11} {:>8} {:>8}",
        "op", "n", "backend", "Melem/s", "GB/s", "triad"
    );
    for p in points {
        println!(
            "{:<16} {:>10} {:<11} {:>11.1} {:>8.2} {:>7.1}%",
            p.op,
            p.n,
            p.backend,
            p.elems_per_s / 1e6,
            p.gbs,
            100.0 * p.fraction_of_triad
        );
    }
    for line in summary(points) {
        println!("{line}");
    }
    println!("latency of one call (median of 51):");
    for (n, b, t) in latency {
        println!("  n={n:<5} {b:<10} {:>9.1} µs", t.as_secs_f64() * 1e6);
    }
    if let (false, Some(engine_create)) = (compile.is_empty(), engine_create) {
        println!(
            "GPU engine creation: {:.1} ms",
            engine_create.as_secs_f64() * 1e3
        );
        println!("pipeline creation / first dispatch / second dispatch:");
        for (op, c, f, s) in compile {
            println!(
                "  {op:<16} {:>8.2} ms {:>8.2} ms {:>8.3} ms",
                c.as_secs_f64() * 1e3,
                f.as_secs_f64() * 1e3,
                s.as_secs_f64() * 1e3
            );
        }
    }
}

/// Two ratios per run, at their worst over the ops and sizes: `auto`'s
/// elements/s against the better of `cpu` and `gpu-slice` (what a caller
/// with slices could have chosen), and at the largest N `gpu-e2e`'s time
/// against the GPU's own time in the same calls (their timestamps: the
/// `gpu-kernel` column comes from the `gpu-slice` calls, taken in other
/// turns, and a machine whose speed drifts between turns put that ratio
/// anywhere from 0.76 to 1.36 in one stop's runs).
fn summary(points: &[Point]) -> Vec<String> {
    let eps = |p: &Point, backend: &str| {
        points
            .iter()
            .find(|q| q.op == p.op && q.n == p.n && q.backend == backend)
            .map(|q| q.elems_per_s)
    };
    let worst = |ratio: &dyn Fn(&Point) -> Option<f64>, low: bool| {
        points
            .iter()
            .filter_map(|p| ratio(p).map(|r| (r, p)))
            .reduce(|a, b| if (b.0 < a.0) == low { b } else { a })
    };
    let mut lines = Vec::new();
    let auto = |p: &Point| {
        let best = eps(p, "cpu")?.max(eps(p, "gpu-slice").unwrap_or(0.0));
        (p.backend == "auto").then(|| p.elems_per_s / best)
    };
    if let Some((r, p)) = worst(&auto, true) {
        lines.push(format!(
            "auto against the better of cpu and gpu-slice: worst {r:.2}x ({} n={})",
            p.op, p.n
        ));
    }
    let top = points.iter().map(|p| p.n).max().unwrap_or(0);
    let e2e = |p: &Point| {
        let k = p.kernel_secs.filter(|&k| k > 0.0)?;
        (p.backend == "gpu-e2e" && p.n == top).then(|| p.n as f64 / p.elems_per_s / k)
    };
    if let Some((r, p)) = worst(&e2e, false) {
        lines.push(format!(
            "gpu-e2e time against the GPU's own time in the same calls at n={top}: worst {r:.2}x ({})",
            p.op
        ));
    }
    lines
}

fn print_json(r: &Report<'_>) {
    let Report {
        device,
        driver,
        ceil,
        points,
        latency,
        engine_create,
        compile,
        dtype,
    } = *r;
    let results: Vec<String> = points
        .iter()
        .map(|p| {
            format!(
                "{{\"op\":{},\"n\":{},\"backend\":{},\"elems_per_s\":{},\"gbs\":{},\"fraction_of_triad\":{}}}",
                json::string(&p.op),
                p.n,
                json::string(p.backend),
                json::number(p.elems_per_s),
                json::number(p.gbs),
                json::number(p.fraction_of_triad)
            )
        })
        .collect();
    let lat: Vec<String> = latency
        .iter()
        .map(|(n, b, t)| {
            format!(
                "{{\"n\":{n},\"backend\":{},\"seconds\":{}}}",
                json::string(b),
                json::number(t.as_secs_f64())
            )
        })
        .collect();
    let comp: Vec<String> = compile
        .iter()
        .map(|(op, c, f, s)| {
            format!(
                "{}:{{\"pipeline_creation_s\":{},\"first_dispatch_s\":{},\"second_dispatch_s\":{}}}",
                json::string(op),
                json::number(c.as_secs_f64()),
                json::number(f.as_secs_f64()),
                json::number(s.as_secs_f64())
            )
        })
        .collect();
    println!(
        "{{\"device\":{},\"driver\":{},\"dtype\":{},\"ceiling\":{{\"copy_gbs\":{},\"triad_gbs\":{},\"triad_before_gbs\":{},\"triad_after_gbs\":{},\"threads\":{}}},\
         \"results\":[{}],\"latency\":[{}],\"compile\":{{\"engine_creation_s\":{},\"kernels\":{{{}}}}}}}",
        json::string(device),
        json::string(driver),
        json::string(dtype),
        json::number(ceil.copy_gbs),
        json::number(ceil.triad_gbs),
        json::number(ceil.triad_before_gbs),
        json::number(ceil.triad_after_gbs),
        ceil.threads,
        results.join(","),
        lat.join(","),
        engine_create.map_or("null".to_string(), |d| json::number(d.as_secs_f64())),
        comp.join(",")
    );
}

#[cfg(test)]
mod tests {
    use super::{summary, Point};

    fn point(backend: &'static str, n: usize, secs: f64, kernel: Option<f64>) -> Point {
        Point {
            op: "rotate".into(),
            n,
            backend,
            elems_per_s: n as f64 / secs,
            gbs: 0.0,
            fraction_of_triad: 0.0,
            kernel_secs: kernel,
        }
    }

    /// `gpu-e2e`'s overhead is taken against the GPU time of its own
    /// calls, not against the `gpu-kernel` column (other calls, other
    /// turns), and `auto` against the better of `cpu` and `gpu-slice`.
    #[test]
    fn summary_takes_e2e_against_its_own_calls() {
        let n = 1000;
        let points = [
            point("gpu-kernel", n, 0.2, Some(0.2)),
            point("gpu-slice", n, 0.25, Some(0.2)),
            point("gpu-e2e", n, 0.13, Some(0.1)),
            point("cpu", n, 0.5, None),
            point("auto", n, 0.3125, None),
            // A smaller N is left out of the e2e check.
            point("gpu-e2e", 10, 1.0, Some(0.1)),
        ];
        let lines = summary(&points);
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(
            lines[0].ends_with("worst 0.80x (rotate n=1000)"),
            "{}",
            lines[0]
        );
        assert!(
            lines[1].ends_with("at n=1000: worst 1.30x (rotate)"),
            "{}",
            lines[1]
        );
    }
}

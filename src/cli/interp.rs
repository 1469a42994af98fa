//! `interpolate`, `power` and `sample`: thin over [`orient::interp`],
//! following the contract in `io` (outputs are not canonicalized).

use super::io::{self, Common, Kind, Operand, Output};
use super::ops::{outputs, required, run_spare, COMMON_HELP};
use super::stream::{self, Plan};
use super::{Args, Failure};
use orient::interp::{Method, Ortho, SampleMethod, Tracks};
use orient::npy::{self, shape_text, Data, Element};
use orient::status;
use orient::{Engine, Error, Kernel, Real};

pub const INTERPOLATE_HELP: &str = "\
orient interpolate: rotations between A and B at t in [0, 1] (outside: clamped, bit 512)

usage: orient interpolate -a A.npy -b B.npy --t T [--method M] [--orthonormalize svd|cross]
                          -o OUT.npy [options]

  -a, -b A.npy          (N,4) quaternions (or (4,)); either may broadcast
  --t T                 a number, or an (N,) / (1,) .npy
  --method M            slerp (default; shortest arc, constant speed), lerp (raw), nlerp,
                        slerp-long (the long arc; bit 128 where a = +-b), matrix-lerp,
                        euler-lerp:SEQ (SEQ one of the 24 sequences, e.g. xyz or ZXZ;
                        bit 64 at gimbal lock), axis-angle (bit 128 for antiparallel axes)
  --orthonormalize O    for matrix-lerp: svd (nearest rotation, default) or cross
  -o OUT.npy            (N,4) quaternions, not canonicalized
example: orient interpolate -a start.npy -b end.npy --t 0.25 -o quarter.npy
";

pub const POWER_HELP: &str = "\
orient power: rotations raised to t (the angle scaled by t on the shortest branch,
as scipy's Rotation.__pow__)

usage: orient power -i Q.npy --t T -o OUT.npy [options]
  --t T                 a number, or an (N,) / (1,) .npy
example: orient power -i q.npy --t 0.5 -o half.npy
";

pub const SAMPLE_HELP: &str = "\
orient sample: sample keyframe tracks at times (each sample finds its segment on the device)

usage: orient sample --times KT.npy --keys KQ.npy --at S.npy -o OUT.npy
                     [--method slerp|nlerp|squad] [--matrix] [options]

  one track:  KT (K,), KQ (K,4), S (M,)                   -> OUT (M,4)
  T tracks:   KT (T,K) or shared (K,), KQ (T,K,4), S (T,M) or shared (M,) -> OUT (T,M,4)
  --matrix    write (...,3,3) row-major matrices instead (same dispatch)
  --method    slerp (default), nlerp, or squad (Shoemake's; the end keys are their own
              neighbours)
Keys are sign-aligned along each track. Key times must increase strictly (exit 3
naming the track and key; with --lenient those tracks' samples are NaN, bit 256).
Times outside a track clamp to its end keys (bit 512).
example: orient sample --times kt.npy --keys kq.npy --at s.npy -o poses.npy --matrix
";

/// `--t` as given: a usage error (before any input is read) for text made
/// of number characters that is no number, no stream and no file
/// (`0.5,0.5`).
fn t_text(args: &mut Args) -> Result<String, Failure> {
    let text = required(args, "--t")?;
    let numeric = text
        .chars()
        .all(|c| c.is_ascii_digit() || "+-.,eE _".contains(c));
    if numeric
        && text.trim().parse::<f64>().is_err()
        && !npy::is_stream(&text)
        && !std::path::Path::new(&text).exists()
    {
        return Err(Failure::usage(format!(
            "--t expects one number or an .npy file of them, got {text:?}"
        )));
    }
    Ok(text)
}

/// `--t`: a number, or an (N,) / () array, streamed with the other operands.
fn t_operand(text: &str, common: &Common) -> Result<Operand, Failure> {
    if text.trim().parse::<f64>().is_ok() {
        return Operand::literal("--t", text, Kind::Angle, common);
    }
    Operand::open(text, Kind::Angle, "--t", common)
}

/// Streams `kernel` with option word `flags` over `ops` (broadcast against
/// each other) to quaternions at `dest`, a chunk at a time (see
/// [`stream::run`]): a file of any length runs in a few chunks' memory.
fn stream_quats(
    engine: &Engine,
    common: &Common,
    ops: &[&Operand],
    (kernel, flags): (Kernel, u32),
    dest: &Output,
    status_dest: &Option<Output>,
) -> Result<(), Failure> {
    let (n, bare) = io::broadcast(ops)?;
    let plan = Plan {
        engine,
        common,
        ops,
        n,
        bare,
        out_kind: Kind::Quat,
        dest,
        status_dest,
    };
    fn streamed<R: Real + Element + Send>(
        plan: &Plan<'_>,
        kernel: Kernel,
        flags: u32,
    ) -> Result<(), Failure> {
        stream::run::<R, _>(plan, |chunk, m, spare| {
            let mut status = spare.zeroed_status(m);
            let values: Vec<_> = chunk.iter().map(|o| o.values_ref::<R>()).collect();
            let refs: Vec<&[R]> = values.iter().map(|v| v.as_ref()).collect();
            let out = run_spare(plan.engine, spare, kernel, flags, &refs, m, &mut status)?;
            Ok((out, status))
        })
    }
    if io::use_f64(common, ops) {
        streamed::<f64>(&plan, kernel, flags)
    } else {
        streamed::<f32>(&plan, kernel, flags)
    }
}

pub fn interpolate(mut args: Args) -> Result<(), Failure> {
    // Before `Common::parse`, which would take it as conversions do.
    let ortho_text = args.value("--orthonormalize")?;
    let common = Common::parse(&mut args)?;
    let a_path = required(&mut args, "-a")?;
    let b_path = required(&mut args, "-b")?;
    let t_text = t_text(&mut args)?;
    let method_text = args.value("--method")?;
    let ortho = match ortho_text.as_deref() {
        None | Some("svd") => Ortho::Svd,
        Some("cross") => Ortho::Cross,
        Some(o) => {
            return Err(Failure::usage(format!(
                "--orthonormalize expects svd or cross, got {o:?}"
            )))
        }
    };
    let method = match method_text.as_deref() {
        None => Method::Slerp,
        Some(m) => Method::parse(m, ortho).ok_or_else(|| {
            Failure::usage(format!(
                "--method expects lerp, nlerp, slerp, slerp-long, matrix-lerp, euler-lerp:SEQ (e.g. euler-lerp:xyz, euler-lerp:ZXZ) or axis-angle, got {m:?}"
            ))
        })?,
    };
    if ortho_text.is_some() && !matches!(method, Method::MatrixLerp(_)) {
        return Err(Failure::usage(
            "--orthonormalize applies to --method matrix-lerp only",
        ));
    }
    let mut inputs = vec![a_path.as_str(), b_path.as_str()];
    if t_text.trim().parse::<f64>().is_err() {
        inputs.push(t_text.as_str());
    }
    let (dest, status_dest) = outputs(&mut args, &common, &inputs)?;
    args.finish()?;
    let a = Operand::open(&a_path, Kind::Quat, "--rep quat", &common)?;
    let b = Operand::open(&b_path, Kind::Quat, "--rep quat", &common)?;
    let t = t_operand(&t_text, &common)?;
    let engine = common.engine()?;
    stream_quats(
        &engine,
        &common,
        &[&a, &b, &t],
        (Kernel::Interpolate, method.flags()),
        &dest,
        &status_dest,
    )
}

pub fn power(mut args: Args) -> Result<(), Failure> {
    let common = Common::parse(&mut args)?;
    let q_path = required(&mut args, "-i")?;
    let t_text = t_text(&mut args)?;
    let mut inputs = vec![q_path.as_str()];
    if t_text.trim().parse::<f64>().is_err() {
        inputs.push(t_text.as_str());
    }
    let (dest, status_dest) = outputs(&mut args, &common, &inputs)?;
    args.finish()?;
    let q = Operand::open(&q_path, Kind::Quat, "--rep quat", &common)?;
    let t = t_operand(&t_text, &common)?;
    let engine = common.engine()?;
    stream_quats(
        &engine,
        &common,
        &[&q, &t],
        (Kernel::Power, 0),
        &dest,
        &status_dest,
    )
}

fn load_float(path: &str) -> Result<npy::Array, Failure> {
    let a = npy::read_path(path).map_err(Failure::from)?;
    if matches!(a.data, Data::U32(_)) {
        return Err(Failure::invalid(format!(
            "{path}: dtype uint32 is not a float array (supported: float32, float64)"
        )));
    }
    Ok(a)
}

pub fn sample(mut args: Args) -> Result<(), Failure> {
    let common = Common::parse(&mut args)?;
    let kt_path = required(&mut args, "--times")?;
    let kq_path = required(&mut args, "--keys")?;
    let s_path = required(&mut args, "--at")?;
    let matrix = args.flag("--matrix");
    let method = match args.value("--method")?.as_deref() {
        None => SampleMethod::Slerp,
        Some(m) => SampleMethod::parse(m).ok_or_else(|| {
            Failure::usage(format!("--method expects slerp, nlerp or squad, got {m:?}"))
        })?,
    };
    let (dest, status_dest) = outputs(&mut args, &common, &[&kt_path, &kq_path, &s_path])?;
    args.finish()?;
    let kt = load_float(&kt_path)?;
    let kq = load_float(&kq_path)?;
    let s = load_float(&s_path)?;
    // Shapes: one track (K,) (K,4) (M,), or T tracks.
    let (tracks, k, single) = match kq.shape.as_slice() {
        [k, 4] => (1, *k, true),
        [t, k, 4] => (*t, *k, false),
        other => {
            return Err(Failure::invalid(format!(
            "{kq_path}: shape {} does not fit --keys: expected (K, 4) for one track or (T, K, 4)",
            shape_text(other)
        )))
        }
    };
    if tracks == 0 || k == 0 {
        return Err(Failure::invalid(format!(
            "{kq_path}: every track needs at least one key"
        )));
    }
    match kt.shape.as_slice() {
        [kk] if *kk == k => {}
        [t, kk] if !single && *t == tracks && *kk == k => {}
        other => {
            return Err(Failure::invalid(format!(
                "{kt_path}: shape {} does not fit --times for keys {}: expected ({k},){}",
                shape_text(other),
                shape_text(&kq.shape),
                if single {
                    String::new()
                } else {
                    format!(" or ({tracks}, {k})")
                }
            )))
        }
    }
    let m = match s.shape.as_slice() {
        [m] => *m,
        [t, m] if !single && *t == tracks => *m,
        other => {
            return Err(Failure::invalid(format!(
                "{s_path}: shape {} does not fit --at: expected (M,){}",
                shape_text(other),
                if single {
                    String::new()
                } else {
                    format!(" or ({tracks}, M)")
                }
            )))
        }
    };
    let shared_at = s.shape.len() == 1;
    let f64 = match common.dtype {
        Some(d) => d == npy::Dtype::F64,
        None => [&kt, &kq, &s]
            .iter()
            .any(|a| a.data.dtype() == npy::Dtype::F64),
    };
    let mut keys = kq.data.to_f64();
    if common.scalar_first {
        keys.chunks_exact_mut(4).for_each(|q| q.rotate_left(1));
    }
    // Strict checks name the file, the track and the key.
    if !common.lenient {
        for (i, q) in keys.chunks_exact(4).enumerate() {
            let (_, st) = orient::cpu::common::f64::quat_check(glam::DVec4::from_slice(q));
            if st & status::INVALID != 0 {
                return Err(Failure::invalid(format!(
                    "{kq_path}: key {} of track {} is invalid: {} (pass --lenient to write NaN instead)",
                    i % k,
                    i / k,
                    status::describe(st)
                )));
            }
        }
    }
    let times = kt.data.to_f64();
    let at = s.data.to_f64();
    if !common.lenient {
        let bad = |v: &[f64]| v.iter().position(|x| !x.is_finite());
        if let Some(i) = bad(&times) {
            return Err(Failure::invalid(format!(
                "{kt_path}: key time {} of track {} is not finite ({})",
                i % k,
                i / k,
                times[i]
            )));
        }
        if let Some(i) = bad(&at) {
            let place = if shared_at {
                format!("sample time {i}")
            } else {
                format!("sample time {} of track {}", i % m, i / m)
            };
            return Err(Failure::invalid(format!(
                "{s_path}: {place} is not finite ({}) (pass --lenient to write NaN instead)",
                at[i]
            )));
        }
    }
    let mut out_shape = if single { vec![m] } else { vec![tracks, m] };
    let status_shape = out_shape.clone();
    out_shape.extend_from_slice(if matrix { &[3, 3][..] } else { &[4][..] });
    let engine = common.engine()?;
    #[allow(clippy::too_many_arguments)]
    fn job<R: Real + Element>(
        engine: &Engine,
        times: &[f64],
        keys: &[f64],
        at: &[f64],
        (tracks, m): (usize, usize),
        method: SampleMethod,
        matrix: bool,
        common: &Common,
        paths: (&str, &Output, &Option<Output>),
        shapes: (&[usize], &[usize]),
    ) -> Result<(), Failure> {
        let t: Vec<R> = times.iter().map(|&x| R::from_f64(x)).collect();
        let q: Vec<[R; 4]> = keys
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]].map(R::from_f64))
            .collect();
        let tr = Tracks::equal(&t, &q, tracks)?;
        if let Err(Error::KeysNotIncreasing { track, key }) = tr.check() {
            let msg = format!(
                "{}: key times not increasing in track {track} at key {key}",
                paths.0
            );
            if !common.lenient {
                return Err(Failure::invalid(msg));
            }
        }
        // Every sample time of every track (one list repeated for each
        // track when they share it).
        let mut all_at: Vec<R> = io::zeroed(tracks * m, "the sample times")?;
        for (x, &s) in all_at.iter_mut().zip(at.iter().cycle()) {
            *x = R::from_f64(s);
        }
        let at = all_at;
        let offsets: Vec<usize> = (0..=tracks).map(|i| i * m).collect();
        let (mut out, st) = if matrix {
            let mut o: Vec<[R; 9]> = io::zeroed(at.len(), "the sampled matrices")?;
            let st = engine.sample_matrix(&tr, method, &at, &offsets, &mut o)?;
            (o.into_flattened(), st)
        } else {
            let mut o: Vec<[R; 4]> = io::zeroed(at.len(), "the sampled quaternions")?;
            let st = engine.sample(&tr, method, &at, &offsets, &mut o)?;
            (o.into_flattened(), st)
        };
        // The status's shape is (M,) for one track given as (K, 4) keys.
        let single = shapes.1.len() == 1;
        let place = |i: usize| {
            if single {
                format!("sample {i}")
            } else {
                format!("sample {} of track {}", i % m, i / m)
            }
        };
        io::check_status_at(&st, &[], common, R::IS_F64, &place)?;
        if !matrix && common.scalar_first {
            io::to_scalar_first(&mut out);
        }
        io::write_with_status(
            paths.1,
            shapes.0,
            &out,
            paths.2.as_ref().map(|sd| (sd, shapes.1, st.bits())),
        )
    }
    let dims = (tracks, m);
    let paths = (kt_path.as_str(), &dest, &status_dest);
    let shapes = (out_shape.as_slice(), status_shape.as_slice());
    if f64 {
        job::<f64>(
            &engine, &times, &keys, &at, dims, method, matrix, &common, paths, shapes,
        )
    } else {
        job::<f32>(
            &engine, &times, &keys, &at, dims, method, matrix, &common, paths, shapes,
        )
    }
}

/// The help text of each command in this module, or None.
pub fn help(cmd: &str) -> Option<String> {
    let text = match cmd {
        "interpolate" => INTERPOLATE_HELP,
        "power" => POWER_HELP,
        "sample" => SAMPLE_HELP,
        _ => return None,
    };
    Some(format!("{text}{COMMON_HELP}"))
}

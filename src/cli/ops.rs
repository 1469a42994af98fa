//! `rotate`, `compose`, `invert`, `normalize` and `convert`: thin over the
//! library, following the contract in `io`.

use super::io::{self, Common, Kind, Operand, Output};
use super::{Args, Failure};
use orient::npy::Element;
use orient::{Engine, Kernel, Real};

/// `--rep`: how rotations are written in files.
fn rep(args: &mut Args, flag: &str) -> Result<Kind, Failure> {
    match args.value(flag)?.as_deref() {
        None | Some("quat") => Ok(Kind::Quat),
        Some("matrix") => Ok(Kind::Matrix),
        Some(other) => Err(Failure::usage(format!(
            "{flag} expects quat or matrix, got {other:?}"
        ))),
    }
}

fn rep_name(k: Kind) -> &'static str {
    match k {
        Kind::Quat => "quat",
        Kind::Matrix => "matrix",
        Kind::Vec3 => "points",
    }
}

pub(super) fn required(args: &mut Args, flag: &str) -> Result<String, Failure> {
    args.value(flag)?
        .ok_or_else(|| Failure::usage(format!("missing {flag} (see --help)")))
}

/// Runs one kernel; `n` is the job's length (inputs are N or 1 long).
fn run<R: Real>(
    engine: &Engine,
    kernel: Kernel,
    inputs: &[&[R]],
    n_out: usize,
    status: &mut [u32],
) -> Result<Vec<R>, Failure> {
    let width = kernel.spec().outputs[0].width();
    let mut out = vec![R::default(); n_out * width];
    let info = engine.run(kernel, inputs, &mut [&mut out])?;
    io::merge(status, &info.status);
    Ok(out)
}

/// Rotations of `op` as quaternions (matrices converted on the device).
fn to_quat<R: Real>(engine: &Engine, op: &Operand, status: &mut [u32]) -> Result<Vec<R>, Failure> {
    let v = op.values::<R>();
    match op.kind {
        Kind::Matrix => run(engine, Kernel::MatrixToQuat, &[&v], op.len, status),
        _ => Ok(v),
    }
}

/// Quaternions written as `kind` (matrices converted on the device).
fn from_quat<R: Real>(
    engine: &Engine,
    kind: Kind,
    q: Vec<R>,
    n: usize,
    status: &mut [u32],
) -> Result<Vec<R>, Failure> {
    match kind {
        Kind::Matrix => run(engine, Kernel::QuatToMatrix, &[&q], n, status),
        _ => Ok(q),
    }
}

/// Canonical sign: w > 0, or at w = 0 the first nonzero of x, y, z positive.
fn canonicalize<R: Real>(q: &mut [R]) {
    let zero = R::default();
    for e in q.chunks_exact_mut(4) {
        let first = [e[3], e[0], e[1], e[2]].into_iter().find(|&c| c != zero);
        if first.is_some_and(|c| c < zero) {
            for c in e.iter_mut() {
                *c = R::from_f64(-c.to_f64());
            }
        }
    }
}

/// Writes the result (scalar-first if asked) and the status, after the
/// strict check.
#[allow(clippy::too_many_arguments)]
fn finish<R: Real + Element>(
    mut out: Vec<R>,
    kind: Kind,
    status: Vec<u32>,
    n: usize,
    bare: bool,
    ops: &[&Operand],
    common: &Common,
    dest: &Output,
    status_dest: &Option<Output>,
) -> Result<(), Failure> {
    io::check_status(
        &orient::status::Status {
            bits: status.clone(),
        },
        ops,
        common,
    )?;
    if kind == Kind::Quat && common.scalar_first {
        io::to_scalar_first(&mut out);
    }
    io::write_status(&status, n, bare, status_dest)?;
    dest.write(&io::out_shape(n, bare, kind.elem_shape()), &out)
}

/// Checks `-o` and `--status` against the inputs before any work is done.
pub(super) fn outputs(
    args: &mut Args,
    common: &Common,
    inputs: &[&str],
) -> Result<(Output, Option<Output>), Failure> {
    let o = required(args, "-o")?;
    let dest = Output::check(&o, inputs, common.force)?;
    let status_dest = match &common.status_path {
        Some(s) if *s == o => return Err(Failure::usage("--status and -o name the same file")),
        Some(s) if s == "-" && o == "-" => {
            return Err(Failure::usage("--status and -o cannot both be stdout"))
        }
        Some(s) => Some(Output::check(s, inputs, common.force)?),
        None => None,
    };
    Ok((dest, status_dest))
}

macro_rules! by_precision {
    ($f64:expr, $body:ident ( $($arg:expr),* )) => {
        if $f64 { $body::<f64>($($arg),*) } else { $body::<f32>($($arg),*) }
    };
}

pub const ROTATE_HELP: &str = "\
orient rotate: rotate points (and translate: a rigid transform R x + t)

usage: orient rotate -i POINTS.npy (--quat X,Y,Z,W | --rotations R.npy) [--rep quat|matrix]
                     [--translation TX,TY,TZ | --translations T.npy] -o OUT.npy [options]

  -i POINTS.npy         (N,3) points, or (3,) for one; '-' reads stdin
  --quat X,Y,Z,W        one rotation for all points (W,X,Y,Z with --scalar-first)
  --rotations R.npy     (N,4) quaternions or, with --rep matrix, (N,3,3) row-major matrices
  --translation/--translations   added after rotating: out = R p + t
  -o OUT.npy            (N,3) result; '-' writes stdout
";

pub const COMMON_HELP: &str = "
options (every command):
  --rep quat|matrix     how rotations are stored (default quat, x,y,z,w)
  --scalar-first        quaternions in files and --quat are w,x,y,z
  --dtype f32|f64       compute and output precision (default: f64 if any input file is f64)
  --backend B           auto (default), gpu, cpu or reference
  --status S.npy        write a uint32 status word per element (bits in the README)
  --lenient             write NaN for invalid elements instead of failing
  --force               replace an existing output file
  --quiet               no notes on stderr
exit codes: 0 ok, 2 usage, 3 invalid input, 4 device or write failure, 130 interrupted
";

pub fn rotate(mut args: Args) -> Result<(), Failure> {
    let common = Common::parse(&mut args)?;
    let kind = rep(&mut args, "--rep")?;
    let input = required(&mut args, "-i")?;
    let quat = args.value("--quat")?;
    let rotations = args.value("--rotations")?;
    let translation = args.value("--translation")?;
    let translations = args.value("--translations")?;
    let files: Vec<&str> = [
        Some(input.as_str()),
        rotations.as_deref(),
        translations.as_deref(),
    ]
    .into_iter()
    .flatten()
    .collect();
    let (dest, status_dest) = outputs(&mut args, &common, &files)?;
    args.finish()?;
    let rep_text = format!("--rep {}", rep_name(kind));
    // Usage errors (literals, flag combinations) before any file is read.
    let literal_rot = match (&quat, &rotations) {
        (Some(q), None) => {
            if kind != Kind::Quat {
                return Err(Failure::usage(
                    "--quat takes a quaternion; use --rotations with --rep matrix",
                ));
            }
            Some(Operand::literal("--quat", q, Kind::Quat, &common)?)
        }
        (None, Some(_)) => None,
        _ => return Err(Failure::usage("give exactly one of --quat and --rotations")),
    };
    let literal_trans = match (&translation, &translations) {
        (None, None) | (None, Some(_)) => None,
        (Some(t), None) => Some(Operand::literal("--translation", t, Kind::Vec3, &common)?),
        _ => {
            return Err(Failure::usage(
                "give at most one of --translation and --translations",
            ))
        }
    };
    let points = Operand::load(&input, Kind::Vec3, "points", &common)?;
    let rot = match (literal_rot, &rotations) {
        (Some(r), _) => r,
        (None, Some(r)) => Operand::load(r, kind, &rep_text, &common)?,
        (None, None) => return Err(Failure::usage("give exactly one of --quat and --rotations")),
    };
    let trans = match (literal_trans, &translations) {
        (Some(t), _) => Some(t),
        (None, Some(t)) => Some(Operand::load(t, Kind::Vec3, "translations", &common)?),
        (None, None) => None,
    };
    let mut ops = vec![&points, &rot];
    ops.extend(trans.as_ref());
    let (n, bare) = io::broadcast(&ops)?;
    let engine = common.engine()?;
    fn job<R: Real + Element>(
        engine: &Engine,
        points: &Operand,
        rot: &Operand,
        trans: Option<&Operand>,
        n: usize,
    ) -> Result<(Vec<R>, Vec<u32>), Failure> {
        let mut status = vec![0u32; n];
        let p = points.values::<R>();
        let r = rot.values::<R>();
        let out = match (rot.kind, trans) {
            (Kind::Quat, None) => run(engine, Kernel::Rotate, &[&p, &r], n, &mut status)?,
            (Kind::Quat, Some(t)) => run(
                engine,
                Kernel::RigidQuat,
                &[&p, &r, &t.values::<R>()],
                n,
                &mut status,
            )?,
            (_, t) => {
                let t = t.map_or_else(|| vec![R::default(); 3], |t| t.values::<R>());
                run(engine, Kernel::RigidMatrix, &[&p, &r, &t], n, &mut status)?
            }
        };
        Ok((out, status))
    }
    let f64 = io::use_f64(&common, &ops);
    if f64 {
        let (out, st) = job::<f64>(&engine, &points, &rot, trans.as_ref(), n)?;
        common.notice(&engine);
        finish(
            out,
            Kind::Vec3,
            st,
            n,
            bare,
            &ops,
            &common,
            &dest,
            &status_dest,
        )
    } else {
        let (out, st) = job::<f32>(&engine, &points, &rot, trans.as_ref(), n)?;
        common.notice(&engine);
        finish(
            out,
            Kind::Vec3,
            st,
            n,
            bare,
            &ops,
            &common,
            &dest,
            &status_dest,
        )
    }
}

pub const COMPOSE_HELP: &str = "\
orient compose: compose rotations, out = a * b (b applied first, as scipy's a * b)

usage: orient compose -a A.npy -b B.npy -o OUT.npy [--rep quat|matrix] [options]
example: orient compose -a yaw.npy -b pitch.npy -o both.npy
";

pub const INVERT_HELP: &str = "\
orient invert: the inverse rotations (conjugate quaternions; transposed matrices)

usage: orient invert -i Q.npy -o OUT.npy [--rep quat|matrix] [options]
example: orient invert -i poses.npy -o inverse.npy
";

pub const NORMALIZE_HELP: &str = "\
orient normalize: unit quaternions (sign kept), or matrices re-orthonormalized through
the quaternion

usage: orient normalize -i Q.npy -o OUT.npy [--rep quat|matrix] [options]
example: orient normalize -i drifted.npy -o unit.npy
";

pub const CONVERT_HELP: &str = "\
orient convert: convert rotations between representations (quaternions written
canonical: w >= 0, at w = 0 the first nonzero of x,y,z positive)

usage: orient convert --from quat|matrix --to quat|matrix -i IN.npy -o OUT.npy [options]
example: orient convert --from matrix --to quat -i R.npy -o q.npy
";

/// A unary or binary rotation command on quaternions, in any `--rep`.
fn quat_command(
    mut args: Args,
    names: &[&str],
    kernel: Option<Kernel>,
    convert: bool,
) -> Result<(), Failure> {
    let common = Common::parse(&mut args)?;
    let (from, to) = if convert {
        let f = rep(&mut args, "--from")?;
        let t = rep(&mut args, "--to")?;
        (f, t)
    } else {
        let k = rep(&mut args, "--rep")?;
        (k, k)
    };
    let paths: Vec<String> = names
        .iter()
        .map(|n| required(&mut args, n))
        .collect::<Result<_, _>>()?;
    let refs: Vec<&str> = paths.iter().map(|s| s.as_str()).collect();
    let (dest, status_dest) = outputs(&mut args, &common, &refs)?;
    args.finish()?;
    let what = format!(
        "{} {}",
        if convert { "--from" } else { "--rep" },
        rep_name(from)
    );
    let ops: Vec<Operand> = paths
        .iter()
        .map(|p| Operand::load(p, from, &what, &common))
        .collect::<Result<_, _>>()?;
    let op_refs: Vec<&Operand> = ops.iter().collect();
    let (n, bare) = io::broadcast(&op_refs)?;
    let engine = common.engine()?;
    fn job<R: Real + Element>(
        engine: &Engine,
        ops: &[&Operand],
        kernel: Option<Kernel>,
        to: Kind,
        canonical: bool,
        n: usize,
    ) -> Result<(Vec<R>, Vec<u32>), Failure> {
        let mut status = vec![0u32; n];
        let quats: Vec<Vec<R>> = ops
            .iter()
            .map(|o| to_quat::<R>(engine, o, &mut status))
            .collect::<Result<_, _>>()?;
        let refs: Vec<&[R]> = quats.iter().map(|q| q.as_slice()).collect();
        let kernel = kernel.unwrap_or(Kernel::Normalize);
        let mut q = run(engine, kernel, &refs, n, &mut status)?;
        if canonical && to == Kind::Quat {
            canonicalize(&mut q);
        }
        let out = from_quat(engine, to, q, n, &mut status)?;
        Ok((out, status))
    }
    let f64 = io::use_f64(&common, &op_refs);
    by_precision!(
        f64,
        job_and_finish(
            &engine,
            &op_refs,
            kernel,
            to,
            convert,
            n,
            bare,
            &common,
            &dest,
            &status_dest
        )
    )?;
    #[allow(clippy::too_many_arguments)]
    fn job_and_finish<R: Real + Element>(
        engine: &Engine,
        ops: &[&Operand],
        kernel: Option<Kernel>,
        to: Kind,
        canonical: bool,
        n: usize,
        bare: bool,
        common: &Common,
        dest: &Output,
        status_dest: &Option<Output>,
    ) -> Result<(), Failure> {
        let (out, st) = job::<R>(engine, ops, kernel, to, canonical, n)?;
        common.notice(engine);
        finish(out, to, st, n, bare, ops, common, dest, status_dest)
    }
    Ok(())
}

pub fn compose(args: Args) -> Result<(), Failure> {
    quat_command(args, &["-a", "-b"], Some(Kernel::Compose), false)
}

pub fn invert(args: Args) -> Result<(), Failure> {
    quat_command(args, &["-i"], Some(Kernel::Invert), false)
}

pub fn normalize(args: Args) -> Result<(), Failure> {
    quat_command(args, &["-i"], Some(Kernel::Normalize), false)
}

pub fn convert(args: Args) -> Result<(), Failure> {
    quat_command(args, &["-i"], None, true)
}

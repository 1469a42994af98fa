//! `rotate`, `compose`, `invert`, `normalize` and `convert`: thin over the
//! library, following the contract in `io`.

use super::io::{self, Common, Kind, Operand, Output};
use super::stream::{self, Plan};
use super::{Args, Failure};
use orient::npy::Element;
use orient::rep::{Orthonormalize, Rep};
use orient::{Engine, Kernel, Real};

/// `--rep` (or `--from`, `--to`): how rotations are written in files.
/// `rigid` (4x4 or 3x4 transforms) only where `rigid_ok`.
fn rep(args: &mut Args, flag: &str, rigid_ok: bool) -> Result<Kind, Failure> {
    match args.value(flag)?.as_deref() {
        None => Ok(Kind::Quat),
        Some("rigid") if rigid_ok => Ok(Kind::Rigid { rows4: true }),
        Some(s) => match Rep::parse(s) {
            Ok(r) => Ok(Kind::of(r)),
            Err(_) => Err(Failure::usage(format!(
                "{flag} expects quat, matrix, rotvec, axis-angle, euler:SEQ (SEQ one of xyz xzy yxz \
                 yzx zxy zyx xyx xzx yxy yzy zxz zyz, upper case intrinsic){}, got {s:?}",
                if rigid_ok { " or rigid" } else { "" }
            ))),
        },
    }
}

fn rep_name(k: Kind) -> String {
    k.name()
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
    run_spare(
        engine,
        &mut stream::Spare::default(),
        kernel,
        0,
        inputs,
        n_out,
        status,
    )
}

/// [`run`] into the buffers of `spare` (an earlier chunk's), which the
/// engine's status words go back to.
pub(super) fn run_spare<R: Real>(
    engine: &Engine,
    spare: &mut stream::Spare<R>,
    kernel: Kernel,
    flags: u32,
    inputs: &[&[R]],
    n_out: usize,
    status: &mut [u32],
) -> Result<Vec<R>, Failure> {
    let width = kernel.spec().outputs[0].width();
    let mut out = std::mem::take(&mut spare.out);
    // Every value is overwritten: keep the old ones, only add.
    out.truncate(n_out * width);
    out.resize(n_out * width, R::default());
    let reuse = std::mem::take(&mut spare.engine);
    let info = engine.run_reusing(kernel, flags, inputs, &[], &mut [&mut out], reuse)?;
    io::merge(status, &info.status);
    spare.engine = info.status;
    Ok(out)
}

/// Converts `n_in` elements of `input` from `from` to `to` in one dispatch.
fn convert_run<R: Real>(
    engine: &Engine,
    from: Rep,
    to: Rep,
    common: &Common,
    input: &[R],
    status: &mut [u32],
) -> Result<Vec<R>, Failure> {
    let n_in = input.len() / from.elem().width();
    let mut out = vec![R::default(); n_in * to.elem().width()];
    let st = engine.convert(from, to, &common.convert_options(), input, &mut out)?;
    io::merge(status, &st);
    Ok(out)
}

/// A rigid operand's rotations (row-major 3x3) and translations. A 4x4
/// element's bottom row must be 0, 0, 0, 1 (a non-finite one is flagged).
fn split_rigid<R: Real>(op: &Operand, status: &mut [u32]) -> Result<(Vec<R>, Vec<R>), Failure> {
    let v = op.values::<R>();
    let w = op.kind.width();
    let mut m = Vec::with_capacity(op.len * 9);
    let mut t = Vec::with_capacity(op.len * 3);
    for (i, e) in v.chunks_exact(w).enumerate() {
        for r in 0..3 {
            m.extend_from_slice(&e[r * 4..r * 4 + 3]);
            t.push(e[r * 4 + 3]);
        }
        if w == 16 {
            let bottom: Vec<f64> = e[12..16].iter().map(|x| x.to_f64()).collect();
            if bottom.iter().any(|x| !x.is_finite()) {
                if op.len == 1 {
                    status
                        .iter_mut()
                        .for_each(|b| *b |= orient::status::NONFINITE);
                } else {
                    status[i] |= orient::status::NONFINITE;
                }
            } else if bottom != [0.0, 0.0, 0.0, 1.0] {
                return Err(Failure::invalid(format!(
                    "{}: element {} has bottom row {bottom:?}, expected [0, 0, 0, 1] (a rigid transform)",
                    op.name,
                    op.first + i
                )));
            }
        }
    }
    Ok((m, t))
}

/// Rigid transforms from row-major rotations and translations.
fn join_rigid<R: Real>(m: &[R], t: &[R], rows4: bool) -> Vec<R> {
    let zero = R::default();
    let one = R::from_f64(1.0);
    let mut out = Vec::with_capacity(m.len() / 9 * if rows4 { 16 } else { 12 });
    for (mi, ti) in m.chunks_exact(9).zip(t.chunks_exact(3)) {
        for r in 0..3 {
            out.extend_from_slice(&mi[r * 3..r * 3 + 3]);
            out.push(ti[r]);
        }
        if rows4 {
            out.extend([zero, zero, zero, one]);
        }
    }
    out
}

/// Rotations of `op` as quaternions (other representations converted on
/// the device, in one dispatch).
fn to_quat<R: Real>(
    engine: &Engine,
    op: &Operand,
    common: &Common,
    status: &mut [u32],
) -> Result<Vec<R>, Failure> {
    match op.kind {
        Kind::Quat => Ok(op.values::<R>()),
        Kind::Rigid { .. } => {
            let (m, _) = split_rigid::<R>(op, status)?;
            convert_run(engine, Rep::Matrix, Rep::Quat, common, &m, status)
        }
        k => {
            let rep = k
                .rep()
                .ok_or_else(|| Failure::usage(format!("{} is not a rotation", op.name)))?;
            convert_run(engine, rep, Rep::Quat, common, &op.values::<R>(), status)
        }
    }
}

/// Quaternions written as `kind` (converted on the device).
fn from_quat<R: Real>(
    engine: &Engine,
    kind: Kind,
    q: Vec<R>,
    common: &Common,
    status: &mut [u32],
) -> Result<Vec<R>, Failure> {
    match kind.rep() {
        None | Some(Rep::Quat) => Ok(q),
        Some(rep) => convert_run(engine, Rep::Quat, rep, common, &q, status),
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
    let status = orient::status::Status::new(status);
    io::check_status(&status, ops, common, R::IS_F64)?;
    if kind == Kind::Quat && common.scalar_first {
        io::to_scalar_first(&mut out);
    }
    let st_shape = io::out_shape(n, bare, &[]);
    io::write_with_status(
        dest,
        &io::out_shape(n, bare, kind.elem_shape()),
        &out,
        status_dest
            .as_ref()
            .map(|o| (o, &st_shape[..], status.bits())),
    )
}

/// Checks `-o` and `--status` against the inputs before any work is done.
pub(super) fn outputs(
    args: &mut Args,
    common: &Common,
    inputs: &[&str],
) -> Result<(Output, Option<Output>), Failure> {
    let o = required(args, "-o")?;
    io::streams_once(inputs)?;
    let dest = Output::check(&o, inputs, common.force)?.synced(common.sync);
    let status_dest = match &common.status_path {
        Some(s) => Some(Output::check(s, inputs, common.force)?.synced(common.sync)),
        None => None,
    };
    if let Some(s) = &status_dest {
        if s.same_as(&dest) {
            return Err(Failure::usage(if o == "-" {
                "--status and -o cannot both be stdout".to_string()
            } else {
                format!("--status and -o name the same file ({o})")
            }));
        }
    }
    Ok((dest, status_dest))
}

macro_rules! by_precision {
    ($f64:expr, $body:ident ( $($arg:expr),* )) => {
        if $f64 { $body::<f64>($($arg),*) } else { $body::<f32>($($arg),*) }
    };
}

pub const ROTATE_HELP: &str = "\
orient rotate: rotate points (and translate: a rigid transform R x + t)

usage: orient rotate -i POINTS.npy (--quat X,Y,Z,W | --rotations R.npy) [--rep REP]
                     [--translation TX,TY,TZ | --translations T.npy] -o OUT.npy [options]

  -i POINTS.npy         (N,3) points, or (3,) for one; '-' reads stdin
  --quat X,Y,Z,W        one rotation for all points (W,X,Y,Z with --scalar-first)
  --rotations R.npy     rotations in --rep (default quat (N,4)); with --rep rigid, (N,4,4)
                        or (N,3,4) transforms [R | t] applied as R p + t
  --translation/--translations   added after rotating: out = R p + t
  -o OUT.npy            (N,3) result; '-' writes stdout
";

pub const COMMON_HELP: &str = "
representations (--rep, --from, --to):
  quat (N,4) x,y,z,w | matrix (N,3,3) row-major | rotvec (N,3) axis*angle
  axis-angle (N,4) unit axis, angle in [0,pi] | euler:SEQ (N,3), SEQ one of xyz xzy yxz
  yzx zxy zyx xyx xzx yxy yzy zxz zyz: lower case extrinsic (fixed axes), upper case
  intrinsic (moving axes); XYZ(a,b,c) = Rx(a) Ry(b) Rz(c), xyz(a,b,c) = Rz(c) Ry(b) Rx(a)
  rigid (N,4,4) or (N,3,4) [R | t] (rotate, compose, invert, normalize, magnitude, distance)

options (of every command where they apply):
  --rep REP             how rotations are stored (default quat; rotate, compose, invert,
                        normalize, magnitude and distance: convert has --from and --to)
  --degrees             angles read and written in degrees (Euler, axis-angle, rotvec, angles)
  --orthonormalize M    matrix input: svd (default, nearest rotation), cross (the lecture's
                        cross-product method), none (as given; bit 8 still warns)
  --scalar-first        quaternions in files and --quat are w,x,y,z
  --dtype f32|f64       compute and output precision (default: f64 if any input file is f64)
  --backend B           auto (default), gpu, cpu or reference
  --status S.npy        write a uint32 status word per element (bits in the README)
  --lenient             write NaN for invalid elements instead of failing
  --force               replace an existing output file
  --no-sync             rename outputs into place without waiting for the disk (faster for
                        large files; a machine crash soon after may leave one empty or partial)
  --quiet               no notes on stderr
exit codes: 0 ok, 2 usage, 3 invalid input, 4 device or write failure, 130 interrupted
";

pub fn rotate(mut args: Args) -> Result<(), Failure> {
    let common = Common::parse(&mut args)?;
    let kind = rep(&mut args, "--rep", true)?;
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
    if matches!(kind, Kind::Rigid { .. }) && (translation.is_some() || translations.is_some()) {
        return Err(Failure::usage(
            "--rep rigid transforms carry their translations; drop --translation(s)",
        ));
    }
    // Usage errors (literals, flag combinations) before any file is read.
    let literal_rot = match (&quat, &rotations) {
        (Some(q), None) => {
            if kind != Kind::Quat {
                return Err(Failure::usage(format!(
                    "--quat takes a quaternion; use --rotations with --rep {}",
                    rep_name(kind)
                )));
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
    let points = Operand::open(&input, Kind::Vec3, "points", &common)?;
    let rot = match (literal_rot, &rotations) {
        (Some(r), _) => r,
        (None, Some(r)) => Operand::open(r, kind, &rep_text, &common)?,
        (None, None) => return Err(Failure::usage("give exactly one of --quat and --rotations")),
    };
    let trans = match (literal_trans, &translations) {
        (Some(t), _) => Some(t),
        (None, Some(t)) => Some(Operand::open(t, Kind::Vec3, "translations", &common)?),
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
        common: &Common,
        spare: &mut stream::Spare<R>,
    ) -> Result<(Vec<R>, Vec<u32>), Failure> {
        let mut status = spare.zeroed_status(n);
        let p = points.values_ref::<R>();
        let as_given = common.orthonormalize == Orthonormalize::None;
        let out = match (rot.kind, trans) {
            (Kind::Rigid { .. }, _) => {
                let (m, t) = split_rigid::<R>(rot, &mut status)?;
                if as_given {
                    run_spare(
                        engine,
                        spare,
                        Kernel::RigidMatrix,
                        0,
                        &[&p, &m, &t],
                        n,
                        &mut status,
                    )?
                } else {
                    let q = convert_run(engine, Rep::Matrix, Rep::Quat, common, &m, &mut status)?;
                    run_spare(
                        engine,
                        spare,
                        Kernel::RigidQuat,
                        0,
                        &[&p, &q, &t],
                        n,
                        &mut status,
                    )?
                }
            }
            (Kind::Matrix, t) if as_given => {
                let r = rot.values::<R>();
                let t = t.map_or_else(|| vec![R::default(); 3], |t| t.values::<R>());
                run_spare(
                    engine,
                    spare,
                    Kernel::RigidMatrix,
                    0,
                    &[&p, &r, &t],
                    n,
                    &mut status,
                )?
            }
            (_, None) => {
                let q = to_quat::<R>(engine, rot, common, &mut status)?;
                run_spare(engine, spare, Kernel::Rotate, 0, &[&p, &q], n, &mut status)?
            }
            (_, Some(t)) => {
                let q = to_quat::<R>(engine, rot, common, &mut status)?;
                run_spare(
                    engine,
                    spare,
                    Kernel::RigidQuat,
                    0,
                    &[&p, &q, &t.values::<R>()],
                    n,
                    &mut status,
                )?
            }
        };
        Ok((out, status))
    }
    let plan = Plan {
        engine: &engine,
        common: &common,
        ops: &ops,
        n,
        bare,
        out_kind: Kind::Vec3,
        dest: &dest,
        status_dest: &status_dest,
    };
    fn streamed<R: Real + Element + Send>(plan: &Plan<'_>) -> Result<(), Failure> {
        stream::run::<R, _>(plan, |ch, m, spare| {
            job::<R>(
                plan.engine,
                &ch[0],
                &ch[1],
                ch.get(2),
                m,
                plan.common,
                spare,
            )
        })
    }
    by_precision!(io::use_f64(&common, &ops), streamed(&plan))
}

pub const COMPOSE_HELP: &str = "\
orient compose: compose rotations, out = a * b (b applied first, as scipy's a * b)

usage: orient compose -a A.npy -b B.npy -o OUT.npy [--rep REP] [options]
with --rep rigid: R_a R_b and R_a t_b + t_a (b applied first)
example: orient compose -a yaw.npy -b pitch.npy -o both.npy
";

pub const INVERT_HELP: &str = "\
orient invert: the inverse rotations (conjugate quaternions; transposed matrices;
with --rep rigid R^T and -R^T t)

usage: orient invert -i Q.npy -o OUT.npy [--rep REP] [options]
example: orient invert -i poses.npy -o inverse.npy
";

pub const NORMALIZE_HELP: &str = "\
orient normalize: unit quaternions (sign kept), or matrices re-orthonormalized through
the quaternion

usage: orient normalize -i Q.npy -o OUT.npy [--rep REP] [options]
example: orient normalize -i drifted.npy -o unit.npy
";

pub const CONVERT_HELP: &str = "\
orient convert: convert rotations between representations, in one GPU dispatch
(quaternions written canonical: w >= 0, at w = 0 the first nonzero of x,y,z positive;
Euler angles in scipy's ranges: first and third in [-pi, pi], second in [-pi/2, pi/2]
or [0, pi] for proper orders; at gimbal lock the third is 0 and status bit 64 is set)

usage: orient convert --from REP --to REP -i IN.npy -o OUT.npy [--unwrap] [options]
  --from, --to REP      the input and output representations (each quat when not given)
  --unwrap              with --to euler:SEQ: make consecutive rows continuous (each row
                        takes the equivalent angles nearest the previous row)
example: orient convert --from matrix --to euler:ZYX --degrees -i R.npy -o ypr.npy
";

pub const MAGNITUDE_HELP: &str = "\
orient magnitude: the rotation angle of each element, in [0, pi] (radians unless --degrees)

usage: orient magnitude -i R.npy -o OUT.npy [--rep REP] [options]
example: orient magnitude --rep matrix -i R.npy -o angle.npy
";

pub const DISTANCE_HELP: &str = "\
orient distance: the angle of the rotation between a and b (magnitude of a^-1 b), in [0, pi]

usage: orient distance -a A.npy -b B.npy -o OUT.npy [--rep REP] [options]
example: orient distance -a estimate.npy -b truth.npy -o err.npy
";

pub const RANDOM_HELP: &str = "\
orient random: rotations uniform over SO(3) (Shoemake's method, seeded), written in --rep
(f32 unless --dtype f64; quaternions canonical)

usage: orient random --n N [--seed S] -o OUT.npy [--rep REP] [options]
example: orient random --n 1000 --seed 7 --rep euler:xyz -o angles.npy
";

/// The start shared by commands over rotation files: the common options,
/// `--rep`, the files named by `names` opened (not read) against it, and
/// the checked outputs.
struct RotationFiles {
    common: Common,
    ops: Vec<Operand>,
    dest: Output,
    status_dest: Option<Output>,
}

impl RotationFiles {
    fn open(mut args: Args, names: &[&str]) -> Result<RotationFiles, Failure> {
        let common = Common::parse(&mut args)?;
        let kind = rep(&mut args, "--rep", true)?;
        let paths: Vec<String> = names
            .iter()
            .map(|n| required(&mut args, n))
            .collect::<Result<_, _>>()?;
        let refs: Vec<&str> = paths.iter().map(|s| s.as_str()).collect();
        let (dest, status_dest) = outputs(&mut args, &common, &refs)?;
        args.finish()?;
        let what = format!("--rep {}", rep_name(kind));
        let ops = paths
            .iter()
            .map(|p| Operand::open(p, kind, &what, &common))
            .collect::<Result<_, _>>()?;
        Ok(RotationFiles {
            common,
            ops,
            dest,
            status_dest,
        })
    }
}

/// A unary or binary rotation command on quaternions, in any `--rep`.
fn quat_command(args: Args, names: &[&str], kernel: Kernel) -> Result<(), Failure> {
    let RotationFiles {
        common,
        ops,
        dest,
        status_dest,
    } = RotationFiles::open(args, names)?;
    let op_refs: Vec<&Operand> = ops.iter().collect();
    let (n, bare) = io::broadcast(&op_refs)?;
    let engine = common.engine()?;
    fn job<R: Real + Element>(
        engine: &Engine,
        ops: &[&Operand],
        kernel: Kernel,
        common: &Common,
        n: usize,
    ) -> Result<(Vec<R>, Vec<u32>), Failure> {
        let mut status = vec![0u32; n];
        let quats: Vec<Vec<R>> = ops
            .iter()
            .map(|o| to_quat::<R>(engine, o, common, &mut status))
            .collect::<Result<_, _>>()?;
        let refs: Vec<&[R]> = quats.iter().map(|q| q.as_slice()).collect();
        let q = run(engine, kernel, &refs, n, &mut status)?;
        let kind = ops[0].kind;
        let Kind::Rigid { rows4 } = kind else {
            return Ok((from_quat(engine, kind, q, common, &mut status)?, status));
        };
        // Translations: compose R_a t_b + t_a, invert -R^T t, normalize t.
        let ts: Vec<Vec<R>> = ops
            .iter()
            .map(|o| split_rigid::<R>(o, &mut status).map(|(_, t)| t))
            .collect::<Result<_, _>>()?;
        let t = match kernel {
            Kernel::Compose => run(
                engine,
                Kernel::RigidQuat,
                &[&ts[1], &quats[0], &ts[0]],
                n,
                &mut status,
            )?,
            Kernel::Invert => run(engine, Kernel::Rotate, &[&ts[0], &q], n, &mut status)?
                .into_iter()
                .map(|x| R::from_f64(-x.to_f64()))
                .collect(),
            _ => {
                let t0 = &ts[0];
                if t0.len() == 3 * n {
                    t0.clone()
                } else {
                    t0.repeat(n)
                }
            }
        };
        let m = convert_run(engine, Rep::Quat, Rep::Matrix, common, &q, &mut status)?;
        Ok((join_rigid(&m, &t, rows4), status))
    }
    let plan = Plan {
        engine: &engine,
        common: &common,
        ops: &op_refs,
        n,
        bare,
        out_kind: op_refs[0].kind,
        dest: &dest,
        status_dest: &status_dest,
    };
    fn streamed<R: Real + Element + Send>(plan: &Plan<'_>, kernel: Kernel) -> Result<(), Failure> {
        stream::run::<R, _>(plan, |ch, m, _| {
            let refs: Vec<&Operand> = ch.iter().collect();
            job::<R>(plan.engine, &refs, kernel, plan.common, m)
        })
    }
    by_precision!(io::use_f64(&common, &op_refs), streamed(&plan, kernel))
}

/// `convert --from A --to B`: one dispatch of a convert kernel.
pub fn convert(mut args: Args) -> Result<(), Failure> {
    let common = Common::parse(&mut args)?;
    let from = rep(&mut args, "--from", false)?;
    let to = rep(&mut args, "--to", false)?;
    let unwrap = args.flag("--unwrap");
    let input = required(&mut args, "-i")?;
    let (dest, status_dest) = outputs(&mut args, &common, &[&input])?;
    args.finish()?;
    let (Some(from_rep), Some(to_rep)) = (from.rep(), to.rep()) else {
        return Err(Failure::usage(
            "--from and --to take rotation representations",
        ));
    };
    let seq = match to_rep {
        Rep::Euler(s) => Some(s),
        _ if unwrap => return Err(Failure::usage("--unwrap needs --to euler:SEQ")),
        _ => None,
    };
    let op = Operand::open(&input, from, &format!("--from {}", rep_name(from)), &common)?;
    let ops = [&op];
    let (n, bare) = io::broadcast(&ops)?;
    let engine = common.engine()?;
    let plan = Plan {
        engine: &engine,
        common: &common,
        ops: &ops,
        n,
        bare,
        out_kind: Kind::of(to_rep),
        dest: &dest,
        status_dest: &status_dest,
    };
    /// Each chunk converted; with `--unwrap` the previous chunk's last
    /// finite row goes first, so rows stay continuous across chunks.
    fn streamed<R: Real + Element + Send>(
        plan: &Plan<'_>,
        from: Rep,
        to: Rep,
        unwrap: Option<orient::rep::EulerSeq>,
    ) -> Result<(), Failure> {
        let mut last: Option<[R; 3]> = None;
        stream::run::<R, _>(plan, |ch, m, _| {
            let mut status = vec![0u32; m];
            let mut out = convert_run(
                plan.engine,
                from,
                to,
                plan.common,
                &ch[0].values::<R>(),
                &mut status,
            )?;
            if let Some(seq) = unwrap {
                let mut rows: Vec<R> = last.iter().flatten().copied().collect();
                let skip = rows.len();
                rows.extend_from_slice(&out);
                orient::rep::unwrap_euler(&mut rows, seq, plan.common.degrees)?;
                out = rows.split_off(skip);
                if let Some(r) = out
                    .chunks_exact(3)
                    .rev()
                    .find(|r| r.iter().all(|x| x.to_f64().is_finite()))
                {
                    last = Some([r[0], r[1], r[2]]);
                }
            }
            Ok((out, status))
        })
    }
    let unwrap = seq.filter(|_| unwrap);
    by_precision!(
        io::use_f64(&common, &ops),
        streamed(&plan, from_rep, to_rep, unwrap)
    )
}

/// `magnitude` (one operand) and `distance` (two): an angle per element.
fn angle_command(args: Args, names: &[&str], kernel: Kernel) -> Result<(), Failure> {
    let RotationFiles {
        common,
        ops,
        dest,
        status_dest,
    } = RotationFiles::open(args, names)?;
    let op_refs: Vec<&Operand> = ops.iter().collect();
    let (n, bare) = io::broadcast(&op_refs)?;
    let engine = common.engine()?;
    fn job<R: Real + Element>(
        engine: &Engine,
        ops: &[&Operand],
        kernel: Kernel,
        n: usize,
        common: &Common,
    ) -> Result<(Vec<R>, Vec<u32>), Failure> {
        let mut status = vec![0u32; n];
        let quats: Vec<Vec<R>> = ops
            .iter()
            .map(|o| to_quat::<R>(engine, o, common, &mut status))
            .collect::<Result<_, _>>()?;
        let refs: Vec<&[R]> = quats.iter().map(|q| q.as_slice()).collect();
        let mut out = run(engine, kernel, &refs, n, &mut status)?;
        if common.degrees {
            out.iter_mut()
                .for_each(|x| *x = R::from_f64(x.to_f64().to_degrees()));
        }
        Ok((out, status))
    }
    let plan = Plan {
        engine: &engine,
        common: &common,
        ops: &op_refs,
        n,
        bare,
        out_kind: Kind::Angle,
        dest: &dest,
        status_dest: &status_dest,
    };
    fn streamed<R: Real + Element + Send>(plan: &Plan<'_>, kernel: Kernel) -> Result<(), Failure> {
        stream::run::<R, _>(plan, |ch, m, _| {
            let refs: Vec<&Operand> = ch.iter().collect();
            job::<R>(plan.engine, &refs, kernel, m, plan.common)
        })
    }
    by_precision!(io::use_f64(&common, &op_refs), streamed(&plan, kernel))
}

pub fn magnitude(args: Args) -> Result<(), Failure> {
    angle_command(args, &["-i"], Kernel::Magnitude)
}

pub fn distance(args: Args) -> Result<(), Failure> {
    angle_command(args, &["-a", "-b"], Kernel::Distance)
}

/// `random --n N --seed S`: rotations uniform over SO(3) in `--rep`.
pub fn random(mut args: Args) -> Result<(), Failure> {
    let common = Common::parse(&mut args)?;
    let kind = rep(&mut args, "--rep", false)?;
    let n_text = required(&mut args, "--n")?;
    let n = super::count("--n", &n_text)?;
    let seed_text = args.value("--seed")?.unwrap_or_else(|| "0".into());
    let seed: u64 = seed_text
        .parse()
        .map_err(|_| Failure::usage(format!("--seed expects an integer, got {seed_text:?}")))?;
    let (dest, status_dest) = outputs(&mut args, &common, &[])?;
    args.finish()?;
    let engine = common.engine()?;
    #[allow(clippy::too_many_arguments)]
    fn job<R: Real + Element>(
        engine: &Engine,
        kind: Kind,
        n: usize,
        seed: u64,
        common: &Common,
        dest: &Output,
        status_dest: &Option<Output>,
    ) -> Result<(), Failure> {
        let mut q: Vec<R> = super::rng::quats(n, seed)?;
        canonicalize(&mut q);
        let mut status = vec![0u32; n];
        let out = from_quat(engine, kind, q, common, &mut status)?;
        finish(out, kind, status, n, false, &[], common, dest, status_dest)
    }
    let f64 = io::use_f64(&common, &[]);
    by_precision!(
        f64,
        job(&engine, kind, n, seed, &common, &dest, &status_dest)
    )
}

pub fn compose(args: Args) -> Result<(), Failure> {
    quat_command(args, &["-a", "-b"], Kernel::Compose)
}

pub fn invert(args: Args) -> Result<(), Failure> {
    quat_command(args, &["-i"], Kernel::Invert)
}

pub fn normalize(args: Args) -> Result<(), Failure> {
    quat_command(args, &["-i"], Kernel::Normalize)
}

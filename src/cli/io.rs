//! The `.npy` contract shared by every command: loading operands against a
//! representation's shape, broadcasting, dtype choice, scalar-first order,
//! strict/lenient status handling and atomic output.

use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

use super::interrupt::Temporary;
use super::{Args, Failure};
use orient::npy::{self, shape_text, Data, Element};
use orient::rep::{ConvertOptions, EulerSeq, Orthonormalize, Rep};
use orient::status::{self, Status};
use orient::{Backend, Engine, Real};

/// The options every command shares.
pub struct Common {
    pub backend: Backend,
    pub dtype: Option<npy::Dtype>,
    pub scalar_first: bool,
    pub force: bool,
    /// Not `--no-sync`: outputs reach the disk before they are renamed
    /// into place.
    pub sync: bool,
    pub lenient: bool,
    pub quiet: bool,
    pub status_path: Option<String>,
    /// `--degrees`: every angle read or written is in degrees.
    pub degrees: bool,
    /// `--orthonormalize svd|cross|none` for matrix input.
    pub orthonormalize: Orthonormalize,
}

impl Common {
    pub fn parse(args: &mut Args) -> Result<Common, Failure> {
        let backend = match args.value("--backend")? {
            None => Backend::Auto,
            Some(b) => Backend::parse(&b).ok_or_else(|| {
                Failure::usage(format!(
                    "--backend expects auto, gpu, cpu or reference, got {b:?}"
                ))
            })?,
        };
        let dtype = match args.value("--dtype")?.as_deref() {
            None => None,
            Some("f32") | Some("float32") => Some(npy::Dtype::F32),
            Some("f64") | Some("float64") => Some(npy::Dtype::F64),
            Some(d) => {
                return Err(Failure::usage(format!(
                    "--dtype expects f32 or f64, got {d:?}"
                )))
            }
        };
        let orthonormalize = match args.value("--orthonormalize")?.as_deref() {
            None => Orthonormalize::Svd,
            Some(m) => Orthonormalize::parse(m).ok_or_else(|| {
                Failure::usage(format!(
                    "--orthonormalize expects svd, cross or none, got {m:?}"
                ))
            })?,
        };
        Ok(Common {
            degrees: args.flag("--degrees"),
            orthonormalize,
            backend,
            dtype,
            scalar_first: args.flag("--scalar-first"),
            force: args.flag("--force"),
            sync: !args.flag("--no-sync"),
            lenient: args.flag("--lenient"),
            quiet: args.flag("--quiet"),
            status_path: args.value("--status")?,
        })
    }

    /// The engine for `--backend`; when the command is done with it, its
    /// notice (why `auto` could not use the GPU) goes to stderr unless
    /// `--quiet`, whatever the command.
    pub fn engine(&self) -> Result<CommandEngine, Failure> {
        Ok(CommandEngine {
            engine: Engine::new(self.backend)?,
            quiet: self.quiet,
        })
    }

    /// The conversion options (`--degrees`, `--orthonormalize`).
    pub fn convert_options(&self) -> ConvertOptions {
        ConvertOptions {
            degrees: self.degrees,
            orthonormalize: self.orthonormalize,
        }
    }
}

/// A command's engine: prints the engine's notice, if any, when dropped.
pub struct CommandEngine {
    engine: Engine,
    quiet: bool,
}

impl std::ops::Deref for CommandEngine {
    type Target = Engine;
    fn deref(&self) -> &Engine {
        &self.engine
    }
}

impl Drop for CommandEngine {
    fn drop(&mut self) {
        if let Some(n) = self.engine.notice() {
            if !self.quiet {
                eprintln!("orient: {n}");
            }
        }
    }
}

/// What an operand's elements are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Points or translations, (N, 3).
    Vec3,
    /// Quaternions, (N, 4), stored x,y,z,w (w,x,y,z with --scalar-first).
    Quat,
    /// Rotation matrices, (N, 3, 3), row-major.
    Matrix,
    /// Rotation vectors, (N, 3).
    Rotvec,
    /// Unit axis and angle, (N, 4).
    AxisAngle,
    /// Euler angles in a sequence, (N, 3).
    Euler(EulerSeq),
    /// Rigid transforms, (N, 4, 4) when `rows4`, else (N, 3, 4).
    Rigid { rows4: bool },
    /// One angle per element, (N,).
    Angle,
}

impl Kind {
    pub fn elem_shape(self) -> &'static [usize] {
        match self {
            Kind::Vec3 => &[3],
            Kind::Quat => &[4],
            Kind::Matrix => &[3, 3],
            Kind::Rotvec | Kind::Euler(_) => &[3],
            Kind::AxisAngle => &[4],
            Kind::Rigid { rows4: true } => &[4, 4],
            Kind::Rigid { rows4: false } => &[3, 4],
            Kind::Angle => &[],
        }
    }

    /// The rotation representation this kind stores (rigid: its rotation).
    pub fn rep(self) -> Option<Rep> {
        match self {
            Kind::Quat => Some(Rep::Quat),
            Kind::Matrix | Kind::Rigid { .. } => Some(Rep::Matrix),
            Kind::Rotvec => Some(Rep::Rotvec),
            Kind::AxisAngle => Some(Rep::AxisAngle),
            Kind::Euler(s) => Some(Rep::Euler(s)),
            Kind::Vec3 | Kind::Angle => None,
        }
    }

    /// The kind that stores `rep`.
    pub fn of(rep: Rep) -> Kind {
        match rep {
            Rep::Quat => Kind::Quat,
            Rep::Matrix => Kind::Matrix,
            Rep::Rotvec => Kind::Rotvec,
            Rep::AxisAngle => Kind::AxisAngle,
            Rep::Euler(s) => Kind::Euler(s),
        }
    }

    /// The name `--rep` takes.
    pub fn name(self) -> String {
        match self {
            Kind::Rigid { .. } => "rigid".into(),
            Kind::Vec3 => "points".into(),
            Kind::Angle => "angles".into(),
            k => k.rep().map_or_else(String::new, |r| r.name()),
        }
    }

    pub fn width(self) -> usize {
        self.elem_shape().iter().product()
    }
}

/// One input array, checked against its kind: held whole (`data`), or
/// open for streaming (`source`, see [`Operand::open`] and
/// [`Operand::chunk`]).
#[derive(Clone)]
pub struct Operand {
    /// The file (or `-`, or the flag it came from).
    pub name: String,
    pub kind: Kind,
    /// Elements (1 for a single element with or without the leading axis).
    pub len: usize,
    /// True when the array had no leading axis.
    pub bare: bool,
    /// Values in C order, quaternions already x,y,z,w.
    pub data: Data,
    /// Given on the command line (`--quat`), not read from a file.
    pub literal: bool,
    /// Index of `data`'s first element in the whole array (a chunk's start).
    pub first: usize,
    /// The open file when the values are read a chunk at a time (`data`
    /// is then empty, of the file's dtype).
    pub source: Option<std::sync::Arc<npy::NpyFile>>,
}

/// Reorders quaternions w,x,y,z → x,y,z,w in place.
fn from_scalar_first<T: Copy>(v: &mut [T]) {
    for q in v.chunks_exact_mut(4) {
        q.rotate_left(1);
    }
}

/// Reorders quaternions x,y,z,w → w,x,y,z in place.
pub fn to_scalar_first<T: Copy>(v: &mut [T]) {
    for q in v.chunks_exact_mut(4) {
        q.rotate_right(1);
    }
}

impl Operand {
    /// Loads `path` as an array of `kind` elements; `what` names the
    /// option for messages (e.g. `--rep quat`).
    pub fn load(path: &str, kind: Kind, what: &str, common: &Common) -> Result<Operand, Failure> {
        let array = npy::read_path(path).map_err(Failure::from)?;
        if matches!(array.data, Data::U32(_)) {
            return Err(Failure::invalid(format!(
                "{path}: dtype uint32 is not a float array (supported: float32, float64)"
            )));
        }
        Operand::from_array(path, array.shape, array.data, kind, what, common)
    }

    /// Like [`Operand::load`], but a file with more than one element is
    /// only opened (header checked against the file size): its values are
    /// read later, a range at a time, by [`Operand::chunk`]. Stdin (`-`)
    /// and other streams (pipes) are read at once, as far as their header
    /// says ([`npy::read_stream`]).
    pub fn open(path: &str, kind: Kind, what: &str, common: &Common) -> Result<Operand, Failure> {
        if npy::is_stream(path) {
            return Operand::load(path, kind, what, common);
        }
        let file = npy::NpyFile::open(path).map_err(Failure::from)?;
        let layout = file.layout();
        let empty = match layout.dtype {
            npy::Dtype::F32 => Data::F32(Vec::new()),
            npy::Dtype::F64 => Data::F64(Vec::new()),
            npy::Dtype::U32 => {
                return Err(Failure::invalid(format!(
                    "{path}: dtype uint32 is not a float array (supported: float32, float64)"
                )))
            }
        };
        let probe = Operand::from_array(path, layout.shape.clone(), empty, kind, what, common)?;
        if probe.len <= 1 {
            let array = file.read_all().map_err(Failure::from)?;
            return Operand::from_array(path, array.shape, array.data, kind, what, common);
        }
        Ok(Operand {
            source: Some(std::sync::Arc::new(file)),
            ..probe
        })
    }

    /// Elements `start..start + count` as an operand held whole (the
    /// operand itself when it broadcasts: length 1), read into the buffer
    /// of `reuse` (an earlier chunk) when given.
    pub fn chunk(
        &self,
        start: usize,
        count: usize,
        common: &Common,
        reuse: Option<Operand>,
    ) -> Result<Operand, Failure> {
        if self.len == 1 {
            return Ok(self.clone());
        }
        let w = self.kind.width();
        let mut data = match &self.source {
            Some(f) => f
                .read_rows_into(start, count, reuse.map(|o| o.data))
                .map_err(Failure::from)?,
            None => {
                let r = start * w..(start + count) * w;
                match &self.data {
                    Data::F32(v) => Data::F32(v[r].to_vec()),
                    Data::F64(v) => Data::F64(v[r].to_vec()),
                    Data::U32(v) => Data::U32(v[r].to_vec()),
                }
            }
        };
        if self.source.is_some() && self.kind == Kind::Quat && common.scalar_first {
            match &mut data {
                Data::F32(v) => from_scalar_first(v),
                Data::F64(v) => from_scalar_first(v),
                Data::U32(_) => {}
            }
        }
        Ok(Operand {
            name: self.name.clone(),
            kind: self.kind,
            len: count,
            bare: self.bare,
            data,
            literal: self.literal,
            first: start,
            source: None,
        })
    }

    fn from_array(
        name: &str,
        shape: Vec<usize>,
        mut data: Data,
        kind: Kind,
        what: &str,
        common: &Common,
    ) -> Result<Operand, Failure> {
        let kind = match kind {
            Kind::Rigid { .. } => Kind::Rigid {
                rows4: shape.len() >= 2 && shape[shape.len() - 2] == 4,
            },
            k => k,
        };
        let elem = kind.elem_shape();
        let (len, bare) = if shape == elem {
            (1, true)
        } else if shape.len() == elem.len() + 1 && &shape[1..] == elem {
            (shape[0], false)
        } else {
            let mut want = shape_text(&[&[usize::MAX][..], elem].concat())
                .replace(&usize::MAX.to_string(), "N");
            if let Kind::Rigid { .. } = kind {
                want = "(N, 4, 4), (N, 3, 4)".into();
            }
            return Err(Failure::invalid(format!(
                "{name}: shape {} does not fit {what}: expected {want} or {}",
                shape_text(&shape),
                shape_text(elem)
            )));
        };
        if kind == Kind::Quat && common.scalar_first {
            match &mut data {
                Data::F32(v) => from_scalar_first(v),
                Data::F64(v) => from_scalar_first(v),
                Data::U32(_) => {}
            }
        }
        Ok(Operand {
            name: name.to_string(),
            kind,
            len,
            bare,
            data,
            literal: false,
            first: 0,
            source: None,
        })
    }

    /// An operand from numbers given on the command line (`--quat 0,0,0,1`).
    pub fn literal(
        flag: &str,
        text: &str,
        kind: Kind,
        common: &Common,
    ) -> Result<Operand, Failure> {
        let values: Result<Vec<f64>, _> =
            text.split(',').map(|s| s.trim().parse::<f64>()).collect();
        let values = values
            .ok()
            .filter(|v| v.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                Failure::usage(format!(
                    "{flag} expects {} comma-separated finite numbers, got {text:?}",
                    kind.width()
                ))
            })?;
        if values.len() != kind.width() {
            return Err(Failure::usage(format!(
                "{flag} expects {} comma-separated numbers, got {}",
                kind.width(),
                values.len()
            )));
        }
        let mut v = values;
        if kind == Kind::Quat && common.scalar_first {
            from_scalar_first(&mut v);
        }
        // Literals do not take part in the dtype rule (files and --dtype do).
        Ok(Operand {
            name: flag.to_string(),
            kind,
            len: 1,
            bare: true,
            data: Data::F64(v),
            literal: true,
            first: 0,
            source: None,
        })
    }

    /// The values as `R`, borrowed when they already are `R` (no copy).
    pub fn values_ref<R: Real>(&self) -> std::borrow::Cow<'_, [R]> {
        match (&self.data, R::IS_F64) {
            (Data::F32(v), false) => std::borrow::Cow::Borrowed(bytemuck::cast_slice(v)),
            (Data::F64(v), true) => std::borrow::Cow::Borrowed(bytemuck::cast_slice(v)),
            _ => std::borrow::Cow::Owned(self.values()),
        }
    }

    /// The values converted to the compute precision.
    pub fn values<R: Real>(&self) -> Vec<R> {
        match &self.data {
            Data::F32(v) => v.iter().map(|&x| R::from_f64(f64::from(x))).collect(),
            Data::F64(v) => v.iter().map(|&x| R::from_f64(x)).collect(),
            Data::U32(v) => v.iter().map(|&x| R::from_f64(f64::from(x))).collect(),
        }
    }

    /// Element `i`'s values (element 0 when broadcast), widened to f64.
    pub fn element_f64(&self, i: usize) -> Vec<f64> {
        let w = self.kind.width();
        let j = if self.len == 1 { 0 } else { i };
        let all = match &self.data {
            Data::F32(v) => v[j * w..(j + 1) * w]
                .iter()
                .map(|&x| f64::from(x))
                .collect(),
            Data::F64(v) => v[j * w..(j + 1) * w].to_vec(),
            Data::U32(v) => v[j * w..(j + 1) * w]
                .iter()
                .map(|&x| f64::from(x))
                .collect(),
        };
        all
    }
}

/// The common length N of the operands (each N or 1), and whether every
/// operand was a bare element (then outputs have no leading axis either).
pub fn broadcast(ops: &[&Operand]) -> Result<(usize, bool), Failure> {
    let n = ops.iter().map(|o| o.len).find(|&l| l != 1).unwrap_or(1);
    for o in ops {
        if o.len != n && o.len != 1 {
            let other = ops
                .iter()
                .find(|p| p.len == n)
                .map_or("", |p| p.name.as_str());
            return Err(Failure::invalid(format!(
                "{}: {} elements do not match {other}'s {n} (lengths must be equal, or 1 to broadcast)",
                o.name, o.len
            )));
        }
    }
    Ok((n, ops.iter().all(|o| o.bare)))
}

/// Whether to compute in f64: `--dtype`, else f64 if any input is f64.
pub fn use_f64(common: &Common, ops: &[&Operand]) -> bool {
    match common.dtype {
        Some(d) => d == npy::Dtype::F64,
        None => ops
            .iter()
            .any(|o| !o.literal && o.data.dtype() == npy::Dtype::F64),
    }
}

/// Where a checked output goes.
#[derive(Clone, Debug)]
enum Dest {
    /// `-`: standard output, written once every check has passed.
    Stdout,
    /// An existing file that is not a regular one (a character device such
    /// as `/dev/null`, a named pipe): written through, like stdout, once
    /// every check has passed; never replaced.
    Through(PathBuf),
    /// A regular file, or none yet: written to a temporary file beside
    /// `target` and renamed over it.
    File {
        /// The file to replace or create (a symbolic link's own target, so
        /// the link is kept).
        target: PathBuf,
        /// `--force`: an existing file may be replaced. Without it, a file
        /// that appears while the job runs is kept and the job fails.
        replace: bool,
        /// The permissions of the file replaced, which its replacement keeps.
        permissions: Option<std::fs::Permissions>,
    },
}

/// A checked output destination: refuses to replace an existing file
/// without `--force` and any path that is also an input.
#[derive(Clone, Debug)]
pub struct Output {
    /// The path as given, for messages (`-` for stdout).
    path: String,
    dest: Dest,
    /// Whether the file is synced before it is renamed over the target
    /// (true unless `--no-sync`).
    sync: bool,
}

/// The folder that holds `path` (`.` for a bare file name).
pub fn folder_of(path: &Path) -> &Path {
    path.parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// `path` with its folder's symbolic links and `.`/`..` resolved (and the
/// file's own, when it exists), for telling whether two spellings name one
/// file; None when its folder cannot be resolved.
fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = std::fs::canonicalize(path) {
        return Some(p);
    }
    let name = path.file_name()?;
    Some(std::fs::canonicalize(folder_of(path)).ok()?.join(name))
}

/// Whether `a` and `b` name the same file: the same resolved path, or (for
/// files that exist) the same file by device and inode, which also catches
/// a hard link.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if a == b {
        return true;
    }
    if let (Some(x), Some(y)) = (file_identity(a), file_identity(b)) {
        return x == y;
    }
    matches!((resolved(a), resolved(b)), (Some(x), Some(y)) if x == y)
}

/// Whether an existing file that is not a regular one is written through:
/// a character device (`/dev/null`, a terminal) or a named pipe, not a
/// block device or a socket.
fn streams_through(meta: &std::fs::Metadata) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        t.is_char_device() || t.is_fifo()
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        false
    }
}

/// Refuses one stream named for two inputs (`-` twice, `-` and
/// `/dev/stdin` when stdin is a pipe, one named pipe by two names): a
/// stream is read once, in order, so the second would get what follows
/// the first array.
pub fn streams_once(inputs: &[&str]) -> Result<(), Failure> {
    let mut seen: Vec<(&str, Option<(u64, u64)>)> = Vec::new();
    for &path in inputs.iter().filter(|p| npy::is_stream(p)) {
        let id = stream_identity(path);
        let same = |(p, i): &&(&str, Option<(u64, u64)>)| *p == path || (i.is_some() && *i == id);
        if let Some((first, _)) = seen.iter().find(same) {
            return Err(Failure::usage(if path == "-" && *first == "-" {
                "stdin (-) can be given for one input only: it is read once".to_string()
            } else {
                format!("{first} and {path} are one stream, read once: give it for one input only")
            }));
        }
        seen.push((path, id));
    }
    Ok(())
}

/// A stream input's device and inode (`-`: stdin's, by `/dev/stdin`).
fn stream_identity(path: &str) -> Option<(u64, u64)> {
    file_identity(Path::new(if path == "-" { "/dev/stdin" } else { path }))
}

/// The device and inode of the file at `path` (links followed).
fn file_identity(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// [`file_identity`] of a regular file (None for anything else: a pipe, a
/// terminal, `/dev/null`).
fn regular_file_identity(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(path)
            .ok()
            .filter(|m| m.is_file())
            .map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

impl Output {
    /// Checks `path` (`-`: stdout) as an output of a job reading `inputs`:
    /// it must not be one of them (by any spelling, or a hard link), and a
    /// new file's folder must exist; an
    /// existing file is replaced only with `force`, a directory never; an
    /// existing character device or named pipe (`/dev/null`) is written
    /// through, and a block device or socket refused.
    pub fn check(path: &str, inputs: &[&str], force: bool) -> Result<Output, Failure> {
        let output = |dest| {
            Ok(Output {
                path: path.into(),
                dest,
                sync: true,
            })
        };
        // stdin, or stdout, redirected from or to an input's file: the
        // file named by another way.
        let input_identity =
            |i: &str| regular_file_identity(Path::new(if i == "-" { "/dev/stdin" } else { i }));
        if path == "-" {
            if let Some(out) = regular_file_identity(Path::new("/dev/stdout")) {
                if let Some(i) = inputs.iter().find(|i| input_identity(i) == Some(out)) {
                    return Err(Failure::usage(format!(
                        "output - (stdout) is the file of input {i}; inputs are never overwritten"
                    )));
                }
            }
            return output(Dest::Stdout);
        }
        let p = Path::new(path);
        for i in inputs {
            let same = if *i == "-" {
                input_identity(i).is_some_and(|id| Some(id) == file_identity(p))
            } else {
                same_file(p, Path::new(i))
            };
            if same {
                return Err(Failure::usage(format!(
                    "output {path} is also an input{}; inputs are never overwritten",
                    if *i == "-" { " (stdin)" } else { "" }
                )));
            }
        }
        if path.ends_with('/') {
            return Err(Failure::usage(format!(
                "output {path} names a folder; name a file"
            )));
        }
        let Ok(own) = std::fs::symlink_metadata(p) else {
            let dir = folder_of(p);
            if !dir.is_dir() {
                return Err(Failure::usage(if dir.exists() {
                    format!("output {path}: {} is not a folder", dir.display())
                } else {
                    format!("output {path}: its folder {} does not exist", dir.display())
                }));
            }
            return output(Dest::File {
                target: p.to_path_buf(),
                replace: force,
                permissions: None,
            });
        };
        let Ok(meta) = std::fs::metadata(p) else {
            return Err(Failure::usage(format!(
                "output {path} is a symbolic link to nothing; remove it, or name a file"
            )));
        };
        if meta.is_dir() {
            return Err(Failure::usage(format!("output {path} is a directory")));
        }
        if !meta.is_file() {
            if streams_through(&meta) {
                return output(Dest::Through(p.to_path_buf()));
            }
            return Err(Failure::usage(format!(
                "output {path} is neither a file, a character device nor a named pipe (a block device or a socket); orient does not write there"
            )));
        }
        if !force {
            return Err(Failure::usage(format!(
                "output {path} exists; pass --force to replace it"
            )));
        }
        let target = if own.file_type().is_symlink() {
            std::fs::canonicalize(p).map_err(|e| {
                Failure::usage(format!("output {path}: cannot resolve its link: {e}"))
            })?
        } else {
            p.to_path_buf()
        };
        output(Dest::File {
            target,
            replace: true,
            permissions: Some(meta.permissions()),
        })
    }

    /// The same output, synced before its rename only when `sync` (see
    /// [`Common::sync`]).
    pub fn synced(self, sync: bool) -> Output {
        Output { sync, ..self }
    }

    /// Whether the file is synced before it is renamed over the target
    /// (a file written through, like stdout, is not).
    pub fn sync(&self) -> bool {
        self.sync && self.is_file()
    }

    /// The path given (`-` for stdout).
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Whether the output is a file renamed into place (not stdout, not a
    /// file written through).
    pub fn is_file(&self) -> bool {
        matches!(self.dest, Dest::File { .. })
    }

    /// Whether `self` and `other` are one destination by any spelling
    /// (`-` and `/dev/stdout`, a pipe named twice, stdout redirected to the
    /// file named), `/dev/null` excepted.
    pub fn same_as(&self, other: &Output) -> bool {
        match (&self.dest, &other.dest) {
            (Dest::Stdout, Dest::Stdout) => true,
            (Dest::File { target: a, .. }, Dest::File { target: b, .. }) => same_file(a, b),
            _ => {
                let (a, b) = (self.identity(), other.identity());
                a.is_some() && a == b && a != file_identity(Path::new("/dev/null"))
            }
        }
    }

    /// The device and inode the output writes to, where it exists.
    fn identity(&self) -> Option<(u64, u64)> {
        match &self.dest {
            Dest::Stdout => file_identity(Path::new("/dev/stdout")),
            Dest::Through(p) => file_identity(p),
            Dest::File { target, .. } => file_identity(target),
        }
    }

    /// Creates the temporary file to fill: beside the target, with the
    /// permissions of the file it will replace; for stdout and a file
    /// written through, in the system's temporary folder (see
    /// [`Output::finish`]).
    ///
    /// The file is created new (`O_EXCL`, which follows no symbolic link):
    /// a name already taken, by a file or a link planted there, is skipped
    /// for the next one, never opened.
    pub fn create_temporary(&self) -> Result<(Temporary, std::fs::File), Failure> {
        for _ in 0..64 {
            if let Some(made) = self.try_temporary()? {
                return Ok(made);
            }
        }
        Err(self.temporary_failure(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            "64 names for its temporary file were all taken",
        )))
    }

    /// The failure to create the temporary file: for stdout and a file
    /// written through, it is the system's temporary folder that failed.
    fn temporary_failure(&self, e: std::io::Error) -> Failure {
        match &self.dest {
            Dest::File { .. } => write_failure(&self.path, e),
            _ => Failure::runtime(format!(
                "cannot write {}: cannot create its temporary file in {}: {e}",
                self.path,
                std::env::temp_dir().display()
            )),
        }
    }

    /// One try of [`Output::create_temporary`]: None when the name is taken.
    fn try_temporary(&self) -> Result<Option<(Temporary, std::fs::File)>, Failure> {
        static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let pid = std::process::id();
        let path = match &self.dest {
            Dest::File { target, .. } => {
                let dir = folder_of(target);
                let mut name = target
                    .file_name()
                    .map_or("out".into(), |n| n.to_string_lossy().into_owned());
                // File names have at most 255 bytes; the suffix needs 40.
                while name.len() > 200 {
                    name.pop();
                }
                dir.join(format!(".{name}.orient-{pid}-{k}.tmp"))
            }
            Dest::Stdout | Dest::Through(_) => {
                std::env::temp_dir().join(format!("orient-stdout-{pid}-{k}.tmp"))
            }
        };
        // Registered before it exists, so that an interrupt during the
        // open removes it; a name that is taken is let go unremoved.
        let tmp = Temporary::new(path);
        let f = match std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(tmp.path())
        {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                tmp.let_go();
                return Ok(None);
            }
            Err(e) => return Err(self.temporary_failure(e)),
        };
        if let Dest::File {
            permissions: Some(p),
            ..
        } = &self.dest
        {
            f.set_permissions(p.clone())
                .map_err(|e| write_failure(&self.path, e))?;
        }
        Ok(Some((tmp, f)))
    }

    /// After a later output failed to be put in place: removes this one's
    /// file where it was created new by this job (not with `--force`,
    /// whose replaced file is gone), so that a failure leaves both targets
    /// as they were.
    pub fn undo_new(&self) {
        if let Dest::File {
            target,
            replace: false,
            ..
        } = &self.dest
        {
            let _ = std::fs::remove_file(target);
        }
    }

    /// Puts a finished temporary file from [`Output::create_temporary`] in
    /// place: renamed over the target (then the folder synced, unless
    /// `--no-sync`), or for stdout and a file written through, copied there
    /// from its start.
    pub fn finish(&self, tmp: &Temporary, file: &mut std::fs::File) -> Result<(), Failure> {
        let result = match &self.dest {
            Dest::File {
                target, replace, ..
            } => tmp.rename_over(target, *replace, self.sync),
            Dest::Stdout | Dest::Through(_) => (|| {
                file.rewind()?;
                super::interrupt::writing_through(&self.path);
                let mut out = self.open_through()?;
                std::io::copy(file, &mut out)?;
                out.flush()?;
                super::interrupt::written_through();
                Ok(())
            })(),
        };
        result.map_err(|e| write_failure(&self.path, e))
    }

    /// Stdout, or the file written through (neither is a [`Dest::File`]).
    fn open_through(&self) -> std::io::Result<Box<dyn Write>> {
        Ok(match &self.dest {
            Dest::Through(p) => Box::new(std::fs::OpenOptions::new().write(true).open(p)?),
            _ => Box::new(std::io::stdout().lock()),
        })
    }

    /// Writes the array to stdout or through a non-regular file (None),
    /// else to a temporary file beside the target, synced unless
    /// `--no-sync` (a large one in the background while it is written),
    /// that [`Staged::commit`] renames over the target.
    pub fn stage<T: Element>(
        &self,
        shape: &[usize],
        data: &[T],
    ) -> Result<Option<Staged>, Failure> {
        if !self.is_file() {
            let fail = |e| write_failure(&self.path, e);
            let mut w = std::io::BufWriter::new(self.open_through().map_err(fail)?);
            npy::write(&mut w, shape, data).map_err(fail)?;
            return w.flush().map(|()| None).map_err(fail);
        }
        // In parts, so that a large output is synced in the background
        // while the rest is written (stream.rs: Background).
        const PART: usize = 1 << 20;
        let mut background = super::stream::Background::new(self.sync());
        self.stage_with(|w| {
            npy::check_count(shape, data.len())?;
            w.write_all(&npy::header(shape, T::DTYPE))?;
            for part in data.chunks(PART) {
                npy::write_values(w, part)?;
                background.wrote(w.get_ref(), std::mem::size_of_val(part) as u64)?;
            }
            w.flush()?;
            background.finish()
        })
        .map(Some)
    }

    /// Writes `bytes` (a plot, a shader) the same way: to stdout or through
    /// a non-regular file, else a temporary file beside the target, renamed
    /// over it.
    pub fn write_bytes(&self, bytes: &[u8]) -> Result<(), Failure> {
        if !self.is_file() {
            let fail = |e| write_failure(&self.path, e);
            let mut out = self.open_through().map_err(fail)?;
            return out
                .write_all(bytes)
                .and_then(|()| out.flush())
                .map_err(fail);
        }
        self.stage_with(|w| w.write_all(bytes))?.commit()
    }

    /// Runs `fill` on a temporary file beside the target and syncs it
    /// (unless `--no-sync`); on any error the temporary is removed.
    fn stage_with(
        &self,
        fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
    ) -> Result<Staged, Failure> {
        // On an error `tmp` is dropped, which removes the file.
        let (tmp, f) = self.create_temporary()?;
        let result = (|| {
            let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
            fill(&mut w)?;
            let f = w.into_inner().map_err(|e| e.into_error())?;
            if self.sync() {
                f.sync_all()?;
            }
            Ok(f)
        })();
        let file = result.map_err(|e| write_failure(&self.path, e))?;
        Ok(Staged {
            tmp,
            file,
            out: self.clone(),
        })
    }
}

/// An output written whole to its temporary file (and synced unless
/// `--no-sync`) but not yet renamed over its target, so that a job's
/// outputs can all be staged before any is renamed; dropped uncommitted,
/// the temporary is removed.
pub struct Staged {
    tmp: Temporary,
    file: std::fs::File,
    out: Output,
}

impl Staged {
    /// Renames the file over its target, then syncs the target's folder
    /// (unless `--no-sync`).
    pub fn commit(mut self) -> Result<(), Failure> {
        self.out.finish(&self.tmp, &mut self.file)
    }
}

/// The error for a failed write of the output named `name` (exit 4; a
/// file that appeared in its place while the job ran, exit 2, as for one
/// there before).
pub fn write_failure(name: &str, e: std::io::Error) -> Failure {
    let message = format!("cannot write {name}: {e}");
    if e.kind() == std::io::ErrorKind::AlreadyExists {
        Failure::usage(message)
    } else {
        Failure::runtime(message)
    }
}

/// `len` default values for a buffer the job holds whole, or the
/// out-of-memory failure (exit 4) naming `what` when they do not fit.
pub fn zeroed<T: Clone + Default>(len: usize, what: &str) -> Result<Vec<T>, Failure> {
    let mut v = reserved(len, what)?;
    v.resize(len, T::default());
    Ok(v)
}

/// An empty vector with room for `len` elements, or the out-of-memory
/// failure (exit 4) naming `what` where they do not fit (a length that
/// saturated at `usize::MAX` never does).
pub fn reserved<T>(len: usize, what: &str) -> Result<Vec<T>, Failure> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| {
        Failure::runtime(format!(
            "out of memory: {} bytes for {what} do not fit",
            len.saturating_mul(std::mem::size_of::<T>())
        ))
    })?;
    Ok(v)
}

/// Writes a job's array and, with `--status`, its status words: both
/// staged (whole, and synced unless `--no-sync`) before either is
/// renamed, so a failure leaves both targets as they were. One that goes
/// to stdout or through a non-regular file is written after the files are
/// staged and before they are renamed.
pub fn write_with_status<T: Element>(
    dest: &Output,
    shape: &[usize],
    data: &[T],
    status: Option<(&Output, &[usize], &[u32])>,
) -> Result<(), Failure> {
    let stage_status = |files: bool| match status {
        Some((o, st_shape, bits)) if o.is_file() == files => o.stage(st_shape, bits),
        _ => Ok(None),
    };
    let staged_status = stage_status(true)?;
    let staged = dest.stage(shape, data)?;
    stage_status(false)?;
    let placed_status = match staged_status {
        Some(s) => {
            s.commit()?;
            status.map(|(o, _, _)| o)
        }
        None => None,
    };
    if let Some(s) = staged {
        if let Err(e) = s.commit() {
            if let Some(o) = placed_status {
                o.undo_new();
            }
            return Err(e);
        }
    }
    Ok(())
}

/// Output shape: `elem` with a leading N unless every input was bare.
pub fn out_shape(n: usize, bare: bool, elem: &[usize]) -> Vec<usize> {
    if bare {
        elem.to_vec()
    } else {
        [&[n][..], elem].concat()
    }
}

/// ` in A.npy, B.npy`: the operands whose element `i` alone has any of
/// `bits` (empty when none does) when computed in f64 (`f64`) or f32, for
/// messages about invalid elements. A value that is finite but beyond
/// float32's range is named as such.
pub fn culprits<O: std::borrow::Borrow<Operand>>(
    ops: &[O],
    i: usize,
    bits: u32,
    f64: bool,
) -> String {
    let names: Vec<String> = ops
        .iter()
        .map(|o| o.borrow())
        .filter(|o| element_bits(o, i, f64) & bits != 0)
        .map(|o| {
            let e = o.element_f64(i);
            if e.iter().all(|x| x.is_finite()) && e.iter().any(|x| x.abs() > f64::from(f32::MAX)) {
                format!(
                    "{} (a value beyond float32's range; pass --dtype f64)",
                    o.name
                )
            } else {
                o.name.clone()
            }
        })
        .collect();
    if names.is_empty() {
        String::new()
    } else {
        format!(" in {}", names.join(", "))
    }
}

/// Applies the strict/lenient policy: fails (exit 3) on any invalid element
/// unless `--lenient`, naming the count, the first index, the reason and
/// the operand it came from; prints the warning summary unless `--quiet`.
/// `f64` says the precision the job computed in.
pub fn check_status(
    status: &Status,
    ops: &[&Operand],
    common: &Common,
    f64: bool,
) -> Result<(), Failure> {
    check_status_at(status, ops, common, f64, &|i| format!("index {i}"))
}

/// [`check_status`] with the first invalid element's place written by
/// `place` from its flat index (`sample`'s track and sample).
pub fn check_status_at(
    status: &Status,
    ops: &[&Operand],
    common: &Common,
    f64: bool,
    place: &dyn Fn(usize) -> String,
) -> Result<(), Failure> {
    if let Some(first) = status.first_invalid() {
        let count = status.count(status::INVALID);
        let bits = status.bits()[first] & status::INVALID;
        let whose = culprits(ops, first, bits, f64);
        let at = place(first);
        if !common.lenient {
            return Err(Failure::invalid(format!(
                "{count} invalid element(s); first at {at}{whose}: {} (pass --lenient to write NaN there instead)",
                status::describe(bits)
            )));
        }
        if !common.quiet {
            eprintln!(
                "orient: warning: {count} invalid element(s) written as NaN; first at {at}{whose}: {}",
                status::describe(bits)
            );
        }
    }
    if !common.quiet {
        let mut parts = Vec::new();
        for bit in 0..10 {
            let b = 1u32 << bit;
            if b & status::INVALID != 0 {
                continue;
            }
            let c = status.count(b);
            if c > 0 {
                parts.push(format!("{c} {}", status::describe(b)));
            }
        }
        if !parts.is_empty() {
            eprintln!("orient: note: {}", parts.join("; "));
        }
    }
    Ok(())
}

/// The status bits of one operand's element on its own, computed in f64
/// or f32 (for messages).
pub fn element_bits(o: &Operand, i: usize, f64: bool) -> u32 {
    let e = o.element_f64(i);
    let overflows = |x: &f64| !f64 && x.abs() > f64::from(f32::MAX);
    if e.iter().any(|x| !x.is_finite() || overflows(x)) {
        return status::NONFINITE;
    }
    match o.kind {
        Kind::Vec3 | Kind::Angle => 0,
        Kind::Quat => {
            let (_, st) = orient::cpu::common::f64::quat_check(glam::DVec4::from_slice(&e));
            st
        }
        Kind::Matrix | Kind::Rigid { .. } => {
            let m: Vec<f64> = (0..9)
                .map(|k| e[k / 3 * o.kind.elem_shape()[1] + k % 3])
                .collect();
            orient::cpu::common::f64::matrix_check(orient::cpu::common::f64::mat3_from_rows(&m))
        }
        k => k.rep().map_or(0, |r| {
            let flags = orient::rep::convert_flags(r, Rep::Quat, &ConvertOptions::default());
            orient::cpu::rep::f64::rep_to_quat(flags, &e).1
        }),
    }
}

/// ORs a stage's status into the job's (`into` has N entries; `other` has
/// N, or 1 when the stage ran on a broadcast operand).
pub fn merge(into: &mut [u32], other: &Status) {
    match other.bits() {
        [one] => into.iter_mut().for_each(|b| *b |= one),
        bits => into.iter_mut().zip(bits).for_each(|(a, b)| *a |= b),
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::Output;
    use orient::npy;

    /// An empty folder of this process's own for a test's files.
    pub fn scratch_folder(tag: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("orient-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// The shape and values of the float32 `.npy` at `path`.
    pub fn read_f32(path: &std::path::Path) -> (Vec<usize>, Vec<f32>) {
        let a = npy::read_path(path.to_str().unwrap()).unwrap();
        let npy::Data::F32(values) = a.data else {
            panic!("{} is not float32", path.display());
        };
        (a.shape, values)
    }

    /// Temporary names already taken (here by symbolic links to a file
    /// that must survive) are skipped, never opened: with the next 64
    /// names all taken, creating one fails and the linked file is
    /// untouched; with them gone, it succeeds.
    #[test]
    fn temporary_files_are_created_new() {
        let dir = scratch_folder("tmp-new");
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, b"precious").unwrap();
        let out = Output::check(dir.join("o.npy").to_str().unwrap(), &[], false).unwrap();
        let pid = std::process::id();
        let links: Vec<_> = (0..2000)
            .map(|k| dir.join(format!(".o.npy.orient-{pid}-{k}.tmp")))
            .collect();
        for l in &links {
            std::os::unix::fs::symlink(&victim, l).unwrap();
        }
        let e = out.create_temporary().err().expect("every name taken");
        assert!(e.message.contains("were all taken"), "{}", e.message);
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        assert!(links.iter().all(|l| l.is_symlink()));
        for l in &links {
            std::fs::remove_file(l).unwrap();
        }
        let (tmp, _file) = out.create_temporary().unwrap();
        assert!(tmp.path().is_file());
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
    }

    /// A status file is not left behind by a job whose output cannot be
    /// put in place (a file of its name appeared while it ran).
    #[test]
    fn a_status_file_goes_when_its_output_cannot_be_placed() {
        let dir = scratch_folder("status-undo");
        let (o, s) = (dir.join("o.npy"), dir.join("s.npy"));
        let out = Output::check(o.to_str().unwrap(), &[], false).unwrap();
        let st = Output::check(s.to_str().unwrap(), &[], false).unwrap();
        std::fs::write(&o, b"appeared").unwrap();
        let e = super::write_with_status(&out, &[1], &[1.0f32], Some((&st, &[1], &[0])))
            .expect_err("the output's name is taken");
        assert_eq!(e.code, 2, "{}", e.message);
        assert_eq!(std::fs::read(&o).unwrap(), b"appeared");
        assert!(!s.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    }

    /// A whole array written in parts (several, the last one short, with
    /// the background sync running past 8 MiB) reads back whole and in
    /// order, synced or not, with no temporary left beside it.
    #[test]
    fn staged_arrays_are_written_whole() {
        for sync in [true, false] {
            let dir = scratch_folder(&format!("stage-{sync}"));
            let path = dir.join("a.npy");
            let out = Output::check(path.to_str().unwrap(), &[], true)
                .unwrap()
                .synced(sync);
            let n = 3 * (1 << 20) + 7;
            let data: Vec<f32> = (0..n).map(|i| i as f32).collect();
            out.stage(&[n], &data).unwrap().unwrap().commit().unwrap();
            let (shape, values) = read_f32(&path);
            assert_eq!(shape, [n]);
            assert!(values == data, "sync {sync}: the file differs");
            assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
            std::fs::remove_file(&path).unwrap();
            // A shape that does not hold the values is refused, nothing left.
            assert!(out.stage(&[n + 1], &data).is_err());
            assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}

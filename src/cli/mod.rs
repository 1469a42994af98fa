//! Command dispatch, argument parsing and exit codes.
//!
//! Exit codes: 0 success, 2 usage error, 3 invalid input, 4 device, runtime
//! or write failure.

mod bench;
mod demo;
mod info;
mod interp;
mod interrupt;
mod io;
mod json;
mod ops;
mod plot;
pub mod rng;
#[cfg(feature = "gpu")]
mod shaders;
mod stream;

use orient::Error;

const USAGE: &str = "\
orient: batch 3D rotations on Vulkan compute (lavapipe or a GPU), checked against glam

usage: orient <command> [options]

commands:
  rotate     rotate points by quaternions or matrices, optionally + translation
  compose    a * b (b applied first)
  invert     inverse rotations
  normalize  unit quaternions
  convert    between representations: quat, matrix, rotvec, axis-angle, euler:SEQ
  magnitude  rotation angle of each element
  distance   angle between rotations a and b
  random     rotations uniform over SO(3)
  bench [--ops LIST] [--n LIST] [--dtype f32|f64] [--json] [--plot FILE.svg]
                       memory ceiling, then throughput of every op, size and backend
  shaders --format spirv|wgsl|msl|hlsl -o DIR
                       every kernel translated by naga, with kernels.json (interfaces)
  interpolate          between rotations (slerp, nlerp, lerp, slerp-long, matrix-lerp,
                       euler-lerp:SEQ, axis-angle)
  power                rotations raised to t
  sample               keyframe tracks at times (slerp, nlerp, squad)
  info [--json]        list Vulkan devices, their limits and the chosen one
  demo [--n N] [--kernels K,...]
                       run every kernel (or those named) on the GPU and the glam reference
                       on N random elements (default 4194304): max error and throughput

`orient <command> --help` (or `orient help <command>`) shows each command's options and an example.

environment:
  ORIENT_DEVICE        device index (as `orient info` lists them) or name substring
  ORIENT_VALIDATION=1  enable the Khronos validation layer
  ORIENT_DESCRIPTOR_BINDINGS=1
                       bind buffers through descriptor sets even where the device
                       offers buffer device addresses (to compare the two)
  ORIENT_CLAIM_WORK=1|0
                       subgroups claim their work while they run (default on CPU
                       devices such as lavapipe) or workgroups take fixed shares
                       (default on GPUs)

conventions: quaternions x,y,z,w (Hamilton, active, v' = q v q*); matrices row-major,
acting on column vectors; angles in radians.

exit codes: 0 success, 2 usage error, 3 invalid input, 4 device or runtime failure,
            130 interrupted

examples:
  orient rotate -i points.npy --quat 0,0,0.7071068,0.7071068 -o rotated.npy
  orient convert --from matrix --to quat -i R.npy -o q.npy
  orient convert --from quat --to euler:ZYX --degrees -i q.npy -o ypr.npy
  orient random --n 1000 --seed 7 -o q.npy
  orient info --json
  orient demo --n 1000000
";

/// A failure with its exit code.
#[derive(Debug)]
pub struct Failure {
    pub code: i32,
    pub message: String,
}

impl Failure {
    pub fn usage(message: impl Into<String>) -> Self {
        Failure {
            code: 2,
            message: message.into(),
        }
    }

    pub fn invalid(message: impl Into<String>) -> Self {
        Failure {
            code: 3,
            message: message.into(),
        }
    }

    pub fn runtime(message: impl Into<String>) -> Self {
        Failure {
            code: 4,
            message: message.into(),
        }
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        let code = match e {
            Error::LengthMismatch { .. }
            | Error::InvalidElement { .. }
            | Error::OutputLength { .. }
            | Error::KeysNotIncreasing { .. } => 3,
            Error::Config(_) => 2,
            _ => 4,
        };
        Failure {
            code,
            message: e.to_string(),
        }
    }
}

/// A file that cannot be read is invalid input (exit 3), unless memory
/// ran out holding it (exit 4, as [`Error::OutOfMemory`]).
impl From<orient::npy::NpyError> for Failure {
    fn from(e: orient::npy::NpyError) -> Self {
        match &e {
            orient::npy::NpyError::Io { error, .. }
                if error.kind() == std::io::ErrorKind::OutOfMemory =>
            {
                Failure::runtime(e.to_string())
            }
            _ => Failure::invalid(e.to_string()),
        }
    }
}

/// `names` as a help page lists them: indented, comma-separated, in lines
/// of at most 78 characters.
pub fn name_list<S: AsRef<str>>(names: &[S]) -> String {
    let (mut out, mut width) = (String::from(" "), 1);
    for (k, name) in names.iter().enumerate() {
        let sep = if k + 1 < names.len() { "," } else { "" };
        let item = format!("{}{sep}", name.as_ref());
        if width > 1 && width + 1 + item.len() > 78 {
            out.push_str("\n ");
            width = 1;
        }
        out.push(' ');
        out.push_str(&item);
        width += 1 + item.len();
    }
    out
}

/// A count given to `flag`: digits (`_` allowed between them), `1eK` or
/// `2^K`, as `random --n`, `demo --n` and `bench --n` take it.
pub fn count(flag: &str, text: &str) -> Result<usize, Failure> {
    let t = text.trim();
    let c: Vec<char> = t.chars().collect();
    let digit = |k: usize| c.get(k).is_some_and(char::is_ascii_digit);
    let between_digits =
        (0..c.len()).all(|k| c[k] != '_' || (k > 0 && digit(k - 1) && digit(k + 1)));
    let x = t.replace('_', "");
    let v = if !between_digits {
        None
    } else if let Some(e) = x.strip_prefix("1e") {
        e.parse::<u32>().ok().and_then(|e| 10usize.checked_pow(e))
    } else if let Some(p) = x.strip_prefix("2^") {
        p.parse::<u32>().ok().and_then(|p| 2usize.checked_pow(p))
    } else {
        x.parse::<usize>().ok()
    };
    v.ok_or_else(|| {
        Failure::usage(format!(
            "{flag}: {t:?} is not a count (e.g. 1000, 1_000_000, 1e6, 2^24)"
        ))
    })
}

/// Every option that takes a value, in any command: the token after one of
/// these is its value, whatever it looks like (`-o --force` names a file
/// `--force`; `--t -0.5` is a number), and never a flag or another option.
/// [`Args::value`] asserts (in debug builds) that its option is listed.
const VALUE_OPTIONS: &[&str] = &[
    "-o",
    "-i",
    "-a",
    "-b",
    "--t",
    "--quat",
    "--rotations",
    "--translation",
    "--translations",
    "--rep",
    "--from",
    "--to",
    "--backend",
    "--dtype",
    "--status",
    "--orthonormalize",
    "--method",
    "--times",
    "--keys",
    "--at",
    "--n",
    "--seed",
    "--ops",
    "--plot",
    "--reps",
    "--kernels",
    "--format",
];

/// One argument as [`Args`] read it.
#[derive(Debug, Clone, PartialEq)]
enum Item {
    /// An option of [`VALUE_OPTIONS`] with its value (`--name V` or
    /// `--name=V`), or `None` when it came last with nothing after it.
    Valued(String, Option<String>),
    /// Anything else: a flag, or a stray word.
    Word(String),
}

/// A tiny flag parser: `--name value`, `--name=value` and bare `--flag`,
/// read left to right once (see [`VALUE_OPTIONS`]); commands then take
/// what they know and [`Args::finish`] refuses the rest.
pub struct Args {
    items: Vec<Item>,
}

impl Args {
    pub fn new(tokens: Vec<String>) -> Self {
        let mut items = Vec::new();
        let mut it = tokens.into_iter();
        while let Some(t) = it.next() {
            if VALUE_OPTIONS.contains(&t.as_str()) {
                items.push(Item::Valued(t, it.next()));
            } else if let Some((name, v)) = t
                .split_once('=')
                .filter(|(name, _)| VALUE_OPTIONS.contains(name))
            {
                items.push(Item::Valued(name.to_string(), Some(v.to_string())));
            } else {
                items.push(Item::Word(t));
            }
        }
        Args { items }
    }

    /// Removes the flag `name` (every time it is given) and returns
    /// whether it was.
    pub fn flag(&mut self, name: &str) -> bool {
        debug_assert!(!VALUE_OPTIONS.contains(&name), "{name} takes a value");
        let before = self.items.len();
        self.items
            .retain(|i| !matches!(i, Item::Word(w) if w == name));
        before != self.items.len()
    }

    /// Removes `name V` / `name=V` and returns V; a usage error when it has
    /// no value, an empty one, or is given more than once.
    pub fn value(&mut self, name: &str) -> Result<Option<String>, Failure> {
        debug_assert!(
            VALUE_OPTIONS.contains(&name),
            "{name} is missing from VALUE_OPTIONS"
        );
        let mut found = None;
        let mut k = 0;
        while k < self.items.len() {
            match &self.items[k] {
                Item::Valued(n, _) if n == name => {
                    if found.is_some() {
                        return Err(Failure::usage(format!("{name} is given more than once")));
                    }
                    let Item::Valued(_, v) = self.items.remove(k) else {
                        unreachable!("matched as Valued")
                    };
                    found = Some(v);
                }
                _ => k += 1,
            }
        }
        match found {
            None => Ok(None),
            Some(None) => Err(Failure::usage(format!("{name} needs a value"))),
            Some(Some(v)) if v.is_empty() => Err(Failure::usage(format!(
                "{name} needs a value, got an empty one"
            ))),
            Some(Some(v)) => Ok(Some(v)),
        }
    }

    /// Whether `-h` or `--help` was given (not as an option's value).
    pub fn wants_help(&self) -> bool {
        self.items
            .iter()
            .any(|i| matches!(i, Item::Word(w) if w == "-h" || w == "--help"))
    }

    /// Fails on anything left over.
    pub fn finish(self) -> Result<(), Failure> {
        match self.items.first() {
            None => Ok(()),
            Some(Item::Word(a) | Item::Valued(a, _)) => Err(Failure::usage(format!(
                "unexpected argument {a:?} (see `orient --help`)"
            ))),
        }
    }
}

/// Options may come before the command: they are moved after it (an
/// option of [`VALUE_OPTIONS`] with its value).
fn command_first(argv: Vec<String>) -> Option<(String, Vec<String>)> {
    let mut before = Vec::new();
    let mut it = argv.into_iter();
    while let Some(a) = it.next() {
        if a.starts_with('-')
            && a.len() > 1
            && a != "--help"
            && a != "-h"
            && a != "--version"
            && a != "-V"
        {
            let takes = VALUE_OPTIONS.contains(&a.as_str());
            before.push(a);
            if takes {
                before.extend(it.next());
            }
            continue;
        }
        let mut rest = before;
        rest.extend(it);
        return Some((a, rest));
    }
    None
}

fn help(text: &str, args: &Args) -> Option<String> {
    args.wants_help()
        .then(|| format!("{text}{}", ops::COMMON_HELP))
}

pub fn main(argv: Vec<String>) -> i32 {
    interrupt::install();
    let Some((cmd, rest)) = command_first(argv) else {
        eprint!("{USAGE}");
        return 2;
    };
    // `orient help CMD` is `orient CMD --help` (options around it aside).
    let args = Args::new(rest);
    let named = (cmd == "help")
        .then(|| {
            args.items.iter().find_map(|i| match i {
                Item::Word(w) if !w.starts_with('-') => Some(w.clone()),
                _ => None,
            })
        })
        .flatten();
    let (cmd, args) = match named {
        Some(c) => (c, Args::new(vec!["--help".to_string()])),
        None => (cmd, args),
    };
    let command_help = match cmd.as_str() {
        "rotate" => help(ops::ROTATE_HELP, &args),
        "compose" => help(ops::COMPOSE_HELP, &args),
        "invert" => help(ops::INVERT_HELP, &args),
        "normalize" => help(ops::NORMALIZE_HELP, &args),
        "convert" => help(ops::CONVERT_HELP, &args),
        #[cfg(feature = "gpu")]
        "shaders" => args.wants_help().then(|| shaders::HELP.to_string()),
        "bench" => args.wants_help().then(bench::help),
        "info" => args.wants_help().then(|| info::HELP.to_string()),
        "demo" => args.wants_help().then(demo::help),
        "interpolate" | "power" | "sample" if args.wants_help() => interp::help(&cmd),
        "magnitude" => help(ops::MAGNITUDE_HELP, &args),
        "distance" => help(ops::DISTANCE_HELP, &args),
        "random" => help(ops::RANDOM_HELP, &args),
        _ => None,
    };
    if let Some(h) = command_help {
        print!("{h}");
        return 0;
    }
    let result = match cmd.as_str() {
        "rotate" => ops::rotate(args),
        "compose" => ops::compose(args),
        "invert" => ops::invert(args),
        "normalize" => ops::normalize(args),
        "convert" => ops::convert(args),
        "interpolate" => interp::interpolate(args),
        "power" => interp::power(args),
        "sample" => interp::sample(args),
        "magnitude" => ops::magnitude(args),
        "distance" => ops::distance(args),
        "random" => ops::random(args),
        "-h" | "--help" | "help" => {
            print!("{USAGE}");
            Ok(())
        }
        "-V" | "--version" => {
            println!("orient {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
        "info" => info::run(args),
        "demo" => demo::run(args),
        "bench" => bench::run(args),
        #[cfg(feature = "gpu")]
        "shaders" => shaders::run(args),
        other => Err(Failure::usage(format!(
            "unknown command {other:?} (see `orient --help`)"
        ))),
    };
    match result {
        Ok(()) => 0,
        Err(f) => {
            eprintln!("orient: {}", f.message);
            f.code
        }
    }
}

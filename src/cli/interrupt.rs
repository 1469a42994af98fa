//! Ctrl-C (SIGINT/SIGTERM): stop cleanly, leave nothing partial behind.
//!
//! Outputs are written to temporary files that are renamed only when
//! complete; the handler removes every temporary file still registered and
//! exits with 130, so an interrupt leaves either the old state or the whole
//! new output, never a piece of one.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Temporary files to delete on interrupt, and whether an output has been
/// renamed into place (the job is then finishing, not to be undone).
struct Pending {
    files: Vec<PathBuf>,
    committed: bool,
}

static PENDING: Mutex<Pending> = Mutex::new(Pending {
    files: Vec::new(),
    committed: false,
});

/// Installs the handler (once, at start-up). An interrupt after the last
/// output was renamed into place (nothing pending) lets the process finish
/// with its own exit code: the output is whole, and saying otherwise
/// would be wrong.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        if let Ok(pending) = PENDING.lock() {
            if pending.committed && pending.files.is_empty() {
                return;
            }
            for p in pending.files.iter() {
                let _ = std::fs::remove_file(p);
            }
        }
        eprintln!("orient: interrupted; no output was written");
        std::process::exit(130);
    });
}

/// Registers a temporary file to delete on interrupt.
fn register(path: &Path) {
    if let Ok(mut p) = PENDING.lock() {
        p.files.push(path.to_path_buf());
    }
}

/// Unregisters a temporary file (removed, or copied to stdout).
fn unregister(path: &Path) {
    if let Ok(mut p) = PENDING.lock() {
        p.files.retain(|q| q != path);
    }
}

/// Renames the temporary `tmp` over `target` and unregisters it, as one
/// step for the handler: an interrupt sees either the temporary pending
/// (removed, target untouched) or the output in place, never the output
/// renamed but reported as not written.
fn commit(tmp: &Path, target: &Path) -> std::io::Result<()> {
    let mut p = PENDING.lock().unwrap_or_else(|e| e.into_inner());
    let r = std::fs::rename(tmp, target);
    p.files.retain(|q| q != tmp);
    if r.is_ok() {
        p.committed = true;
    }
    r
}

/// A temporary output file, registered for the handler from creation to
/// drop. Dropped, it is removed and unregistered (once renamed into place
/// there is nothing left to remove), so an output that fails or is
/// abandoned never leaves it behind.
pub struct Temporary(PathBuf);

impl Temporary {
    /// Registers `path` (the file is created by the caller).
    pub fn new(path: PathBuf) -> Temporary {
        register(&path);
        Temporary(path)
    }

    /// The temporary file's path.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// Renames the file over `target` (see [`commit`]), then, when `sync`,
    /// syncs the target's folder, so that the rename outlasts a crash of
    /// the machine too.
    pub fn rename_over(&self, target: &Path, sync: bool) -> std::io::Result<()> {
        commit(&self.0, target)?;
        if !sync {
            return Ok(());
        }
        let dir = target
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::File::open(dir)
            .and_then(|d| d.sync_all())
            .map_err(|e| {
                std::io::Error::new(
                    e.kind(),
                    format!("renamed into place, but its folder could not be synced: {e}"),
                )
            })
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
        unregister(&self.0);
    }
}

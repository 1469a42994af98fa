//! Ctrl-C, SIGTERM and SIGHUP: stop cleanly, leave nothing partial behind.
//!
//! Outputs are written to temporary files that are renamed only when
//! complete; the handler removes every temporary file still registered and
//! exits with 130, so an interrupt leaves either the old state or the whole
//! new output, never a piece of one.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Temporary files to delete on interrupt, whether an output has been
/// renamed into place (the job is then finishing, not to be undone), and
/// the output copied to stdout or through a file, if one is, and whether
/// its copy is done (an interrupt during it leaves it cut short).
struct Pending {
    files: Vec<PathBuf>,
    committed: bool,
    through: Option<(String, bool)>,
}

static PENDING: Mutex<Pending> = Mutex::new(Pending {
    files: Vec::new(),
    committed: false,
    through: None,
});

/// Installs the handler (once, at start-up). An interrupt after the last
/// output was renamed into place (nothing pending) lets the process finish
/// with its own exit code: the output is whole, and saying otherwise
/// would be wrong.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        let mut cut = None;
        if let Ok(pending) = PENDING.lock() {
            if pending.committed && pending.files.is_empty() {
                return;
            }
            for p in pending.files.iter() {
                let _ = std::fs::remove_file(p);
            }
            cut = pending.through.clone();
        }
        match cut {
            Some((name, false)) => {
                eprintln!("orient: interrupted; {name} received part of the output")
            }
            Some((name, true)) => {
                eprintln!(
                    "orient: interrupted; {name} received the whole output, no other was written"
                )
            }
            None => eprintln!("orient: interrupted; no output was written"),
        }
        std::process::exit(130);
    });
}

/// Notes that the output `name` (`-`, or a file written through) is being
/// copied there: an interrupt from now on leaves it cut short, and says so.
pub fn writing_through(name: &str) {
    if let Ok(mut p) = PENDING.lock() {
        p.through = Some((name.to_string(), false));
    }
}

/// Notes that the copy [`writing_through`] started is complete.
pub fn written_through() {
    if let Ok(mut p) = PENDING.lock() {
        if let Some((_, done)) = p.through.as_mut() {
            *done = true;
        }
    }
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

/// Moves the temporary `tmp` to `target` and unregisters it, as one step
/// for the handler: an interrupt sees either the temporary pending
/// (removed, target untouched) or the output in place, never the output
/// placed but reported as not written. With `replace` it is renamed over
/// whatever is there; without, it takes the name only if none holds it
/// (see [`place_new`]).
fn commit(tmp: &Path, target: &Path, replace: bool) -> std::io::Result<()> {
    let mut p = PENDING.lock().unwrap_or_else(|e| e.into_inner());
    let r = if replace {
        std::fs::rename(tmp, target)
    } else {
        place_new(tmp, target)
    };
    p.files.retain(|q| q != tmp);
    if r.is_ok() {
        p.committed = true;
    }
    r
}

/// Gives `tmp` the name `target` unless a file holds it already (one made
/// while the job ran, since its output was checked): a hard link, which
/// the file system refuses atomically when the name is taken, then the
/// temporary name removed. On a file system without hard links it is a
/// check, then a rename.
fn place_new(tmp: &Path, target: &Path) -> std::io::Result<()> {
    let taken = || {
        std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            "a file of that name appeared while the job ran; pass --force to replace it",
        )
    };
    match std::fs::hard_link(tmp, target) {
        Ok(()) => std::fs::remove_file(tmp),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(taken()),
        Err(_) if std::fs::symlink_metadata(target).is_ok() => Err(taken()),
        Err(_) => std::fs::rename(tmp, target),
    }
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

    /// Unregisters the path without removing what is there (a name found
    /// taken: the file is not this job's).
    pub fn let_go(self) {
        unregister(&self.0);
        std::mem::forget(self);
    }

    /// Moves the file to `target` (see [`commit`]: over an existing file
    /// only when `replace`), then, when `sync`, syncs the target's folder,
    /// so that the rename outlasts a crash of the machine too.
    pub fn rename_over(&self, target: &Path, replace: bool, sync: bool) -> std::io::Result<()> {
        commit(&self.0, target, replace)?;
        if !sync {
            return Ok(());
        }
        std::fs::File::open(super::io::folder_of(target))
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

#[cfg(test)]
mod tests {
    use super::Temporary;
    use crate::cli::io::tests::scratch_folder;

    /// Without `replace`, a temporary takes its target's name only while
    /// no file holds it: a file that appeared meanwhile is kept, and so is
    /// the temporary (for its guard to remove); with `replace` it is
    /// renamed over it.
    #[test]
    fn a_file_that_appeared_is_kept_unless_replaced() {
        let dir = scratch_folder("place");
        let (tmp, target) = (dir.join(".t.tmp"), dir.join("t.npy"));
        std::fs::write(&tmp, b"new").unwrap();
        std::fs::write(&target, b"appeared").unwrap();
        let t = Temporary::new(tmp.clone());
        let e = t.rename_over(&target, false, true).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&target).unwrap(), b"appeared");
        assert!(tmp.exists());
        t.rename_over(&target, true, true).unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert!(!tmp.exists());
        std::fs::remove_file(&target).unwrap();
        std::fs::write(&tmp, b"newer").unwrap();
        let t = Temporary::new(tmp.clone());
        t.rename_over(&target, false, false).unwrap();
        drop(t);
        assert_eq!(std::fs::read(&target).unwrap(), b"newer");
        assert!(!tmp.exists());
        std::fs::remove_dir_all(dir).unwrap();
    }
}

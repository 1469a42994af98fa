//! Ctrl-C (SIGINT/SIGTERM): stop cleanly, leave nothing partial behind.
//!
//! Outputs are written to temporary files that are renamed only when
//! complete; the handler removes every temporary file still registered and
//! exits with 130, so an interrupt leaves either the old state or the whole
//! new output, never a piece of one.

use std::path::PathBuf;
use std::sync::Mutex;

static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Installs the handler (once, at start-up).
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        if let Ok(pending) = PENDING.lock() {
            for p in pending.iter() {
                let _ = std::fs::remove_file(p);
            }
        }
        eprintln!("orient: interrupted; no output was written");
        std::process::exit(130);
    });
}

/// Registers a temporary file to delete on interrupt.
pub fn register(path: &std::path::Path) {
    if let Ok(mut p) = PENDING.lock() {
        p.push(path.to_path_buf());
    }
}

/// Unregisters a temporary file (renamed or removed).
pub fn unregister(path: &std::path::Path) {
    if let Ok(mut p) = PENDING.lock() {
        p.retain(|q| q != path);
    }
}

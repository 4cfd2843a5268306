//! Atomic output: every file octobeam writes appears whole or not at all.
//!
//! A file is written to a temporary sibling in the same directory (so the
//! final rename stays on one file system), flushed and synced, and renamed
//! over the target only once complete; POSIX `rename` replaces the target
//! atomically. On any error the temporary file is removed and a previous
//! file at the target is left as it was. A set of files (a benchmark's
//! results) is written into a temporary directory beside them and moved
//! in only once every file is complete.
//!
//! Interruption: the temporary paths still being written are registered
//! ([`PENDING`]); [`remove_pending`], called from the interrupt handler of
//! the command line, removes them before the process exits, so that Ctrl-C
//! leaves neither a partial target nor a stray temporary file.
//!
//! Invariant: at every instant the target is either its previous content
//! (or absent) or the complete new content.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// Temporary files and directories being written, to remove on interrupt.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// A counter that makes temporary names unique within the process.
static NEXT: AtomicU64 = AtomicU64::new(0);

/// A registered temporary path, removed when dropped unless kept.
struct Temporary {
    path: PathBuf,
    kept: bool,
}

impl Temporary {
    /// A fresh temporary sibling of `target`: `.NAME.octobeam-PID-N.tmp`.
    fn beside(target: &Path) -> Temporary {
        let name = target
            .file_name()
            .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let file = format!(".{name}.octobeam-{}-{n}.tmp", std::process::id());
        let path = target.with_file_name(file);
        lock().push(path.clone());
        Temporary { path, kept: false }
    }

    /// Renames the temporary path to `target` and forgets it.
    fn commit(mut self, target: &Path) -> io::Result<()> {
        std::fs::rename(&self.path, target)?;
        self.kept = true;
        Ok(())
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        if !self.kept {
            remove(&self.path);
        }
        lock().retain(|p| p != &self.path);
    }
}

fn lock() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Removes a file or a directory tree, ignoring errors (it may be gone).
fn remove(path: &Path) {
    if path.is_dir() {
        let _ = std::fs::remove_dir_all(path);
    } else {
        let _ = std::fs::remove_file(path);
    }
}

/// Removes every temporary file and directory still being written: for an
/// interrupt handler, before the process exits.
pub fn remove_pending() {
    for path in lock().drain(..) {
        remove(&path);
    }
}

/// Writes `target` atomically with `write`, which gets a buffered writer
/// of a temporary sibling; the target is replaced only if `write`, the
/// flush and the sync all succeed.
pub fn write_file(
    target: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let temporary = Temporary::beside(target);
    let mut out = BufWriter::new(File::create(&temporary.path)?);
    write(&mut out)?;
    let file = out.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    drop(file);
    temporary.commit(target)
}

/// Writes `bytes` to `target` atomically.
pub fn write_bytes(target: &Path, bytes: &[u8]) -> io::Result<()> {
    write_file(target, |out| out.write_all(bytes))
}

/// Writes a set of files into the directory `dir` (made if missing) as
/// one: `fill` writes them into a fresh temporary directory inside `dir`,
/// and only once it has succeeded are they renamed into `dir`, each over
/// any file of its name; other files of `dir` are left alone. On an error
/// nothing in `dir` changes. Returns `fill`'s value and the files' final
/// paths.
pub fn write_files_into<T, E: From<io::Error>>(
    dir: &Path,
    fill: impl FnOnce(&Path) -> Result<T, E>,
) -> Result<(T, Vec<PathBuf>), E> {
    std::fs::create_dir_all(dir)?;
    let staging = Temporary::beside(&dir.join("results"));
    std::fs::create_dir(&staging.path)?;
    let value = fill(&staging.path)?;
    let mut names: Vec<_> = std::fs::read_dir(&staging.path)?
        .map(|entry| entry.map(|e| e.file_name()))
        .collect::<io::Result<_>>()?;
    names.sort();
    let mut written = Vec::with_capacity(names.len());
    for name in names {
        let target = dir.join(&name);
        std::fs::rename(staging.path.join(&name), &target)?;
        written.push(target);
    }
    Ok((value, written))
}

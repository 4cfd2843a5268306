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
    PENDING.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The tests share the process's list of pending temporaries.
    static SERIAL: Mutex<()> = Mutex::new(());

    fn scratch(test: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("octobeam-output-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_failed_write_leaves_the_previous_file_and_no_temporary() {
        let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
        let dir = scratch("failed");
        let target = dir.join("out.png");
        std::fs::write(&target, b"previous").unwrap();
        // A writer that fails after some bytes, as a full disk does.
        let result = write_file(&target, |out| {
            out.write_all(&[7; 100_000])?;
            Err(io::Error::other("disk full"))
        });
        assert!(result.is_err());
        assert_eq!(std::fs::read(&target).unwrap(), b"previous");
        assert_eq!(entries(&dir), ["out.png"]);
        assert!(lock().is_empty());
        write_bytes(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert_eq!(entries(&dir), ["out.png"]);
    }

    #[test]
    fn files_move_in_together_or_not_at_all() {
        let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
        let dir = scratch("together");
        std::fs::write(dir.join("report.md"), b"old report").unwrap();
        std::fs::write(dir.join("mine.txt"), b"the user's").unwrap();
        let failed: Result<((), Vec<PathBuf>), io::Error> = write_files_into(&dir, |tmp| {
            std::fs::write(tmp.join("report.md"), b"new report")?;
            Err(io::Error::other("interrupted"))
        });
        assert!(failed.is_err());
        assert_eq!(entries(&dir), ["mine.txt", "report.md"]);
        assert_eq!(std::fs::read(dir.join("report.md")).unwrap(), b"old report");
        let ((), written) = write_files_into(&dir, |tmp| {
            std::fs::write(tmp.join("report.md"), b"new report")?;
            std::fs::write(tmp.join("results.csv"), b"a,b")
        })
        .unwrap();
        assert_eq!(written, [dir.join("report.md"), dir.join("results.csv")]);
        assert_eq!(entries(&dir), ["mine.txt", "report.md", "results.csv"]);
        assert_eq!(std::fs::read(dir.join("report.md")).unwrap(), b"new report");
    }

    #[test]
    fn pending_temporaries_are_removed_on_interrupt() {
        let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
        let dir = scratch("interrupt");
        let target = dir.join("out.ppm");
        let result = write_file(&target, |out| {
            out.write_all(b"partial")?;
            out.flush()?;
            assert_eq!(entries(&dir).len(), 1, "the temporary file exists");
            remove_pending();
            assert!(entries(&dir).is_empty(), "and is gone after an interrupt");
            Ok(())
        });
        // The rename then fails: the temporary is gone; nothing is left.
        assert!(result.is_err());
        assert!(entries(&dir).is_empty());
    }
}

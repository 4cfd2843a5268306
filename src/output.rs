//! Atomic output: every file octobeam writes appears whole or not at all.
//!
//! A file is written to a temporary sibling in the same directory (so the
//! final rename stays on one file system), flushed and synced, and renamed
//! over the target only once complete; POSIX `rename` replaces the target
//! atomically. On any error the temporary file is removed and a previous
//! file at the target is left as it was. A set of files (a benchmark's
//! results) is written into a temporary directory beside them and moved
//! in only once every file is complete. Targets that are no regular files
//! (`/dev/null`, a FIFO) are written into directly.
//!
//! Interruption: the temporary paths still being written are registered
//! ([`PENDING`]); [`remove_pending_and_exit`], called from the interrupt
//! handler of the command line, removes them and exits, so that Ctrl-C
//! leaves neither a partial target nor a stray temporary file.
//!
//! Invariant: at every instant the target is either its previous content
//! (or absent) or the complete new content.

use std::fs::{File, OpenOptions};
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

/// The longest part of a target's name kept in its temporary's name.
const NAME_PART: usize = 64;

impl Temporary {
    /// Creates a fresh temporary sibling of `target`,
    /// `.NAME.octobeam-PID-N.tmp`: a new file (never an existing one, nor
    /// through a link) or, with `directory`, a new directory. It is made
    /// and registered under the lock, so an interrupt either removes it or
    /// comes before it exists.
    fn create_beside(target: &Path, directory: bool) -> io::Result<(Temporary, Option<File>)> {
        let name = target
            .file_name()
            .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
        let cut = (0..=NAME_PART.min(name.len()))
            .rev()
            .find(|&i| name.is_char_boundary(i))
            .unwrap_or(0);
        let mut pending = lock();
        let (path, file) = loop {
            let n = NEXT.fetch_add(1, Ordering::Relaxed);
            let temporary = format!(".{}.octobeam-{}-{n}.tmp", &name[..cut], std::process::id());
            let path = target.with_file_name(temporary);
            let made = if directory {
                std::fs::create_dir(&path).map(|()| None)
            } else {
                OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(&path)
                    .map(Some)
            };
            match made {
                Ok(file) => break (path, file),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        };
        pending.push(path.clone());
        Ok((Temporary { path, kept: false }, file))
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
        let mut pending = lock();
        if !self.kept {
            remove(&self.path);
        }
        pending.retain(|p| p != &self.path);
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

/// Removes every temporary file and directory still being written.
pub fn remove_pending() {
    remove_all(&mut lock());
}

/// For an interrupt handler: removes every temporary still being written
/// and exits with `code`, holding the lock to the end so that no new
/// temporary appears in between.
pub fn remove_pending_and_exit(code: i32) -> ! {
    let mut pending = lock();
    remove_all(&mut pending);
    std::process::exit(code)
}

fn remove_all(pending: &mut Vec<PathBuf>) {
    for path in pending.drain(..) {
        remove(&path);
    }
}

/// Writes `target` atomically with `write`, which gets a buffered writer
/// of a temporary sibling; the target is replaced only if `write`, the
/// flush and the sync all succeed. A link is followed (the file it names
/// is replaced, the link kept), a replaced file's permissions are kept,
/// and a target that exists but is no regular file (a device such as
/// `/dev/null`, a FIFO) is written into directly, as there is nothing to
/// replace.
pub fn write_file(
    target: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let existing = std::fs::metadata(target).ok();
    if existing.as_ref().is_some_and(|m| !m.is_file()) {
        let mut out = BufWriter::new(OpenOptions::new().write(true).open(target)?);
        write(&mut out)?;
        return out.flush();
    }
    let is_link = std::fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink());
    let target = match is_link {
        true => std::fs::canonicalize(target)?,
        false => target.to_path_buf(),
    };
    let (temporary, file) = Temporary::create_beside(&target, false)?;
    let file = file.expect("a temporary file was created");
    if let Some(existing) = existing {
        file.set_permissions(existing.permissions())?;
    }
    let mut out = BufWriter::new(file);
    write(&mut out)?;
    let file = out.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    drop(file);
    temporary.commit(&target)
}

/// Writes `bytes` to `target` atomically.
pub fn write_bytes(target: &Path, bytes: &[u8]) -> io::Result<()> {
    write_file(target, |out| out.write_all(bytes))
}

/// Makes the directory `dir` (and its parents) if missing and checks that
/// a file can be made in it: for a long job to fail at once, not at its end.
pub fn prepare_directory(dir: &Path) -> io::Result<()> {
    std::fs::create_dir_all(dir)?;
    Temporary::create_beside(&dir.join("probe"), false).map(drop)
}

/// Writes a set of files into the directory `dir` (made if missing) as
/// one: `fill` writes them into a fresh temporary directory inside `dir`,
/// and only once it has succeeded are they renamed into `dir`, each over
/// any file of its name; other files of `dir` are left alone. If `fill`
/// fails, nothing in `dir` changes; the moves themselves (renames within
/// one directory) run under the lock, so an interrupt waits for them, and
/// only an I/O error among them could leave some files new and some old.
/// Returns `fill`'s value and the files' final paths.
pub fn write_files_into<T, E: From<io::Error>>(
    dir: &Path,
    fill: impl FnOnce(&Path) -> Result<T, E>,
) -> Result<(T, Vec<PathBuf>), E> {
    std::fs::create_dir_all(dir)?;
    let (staging, _) = Temporary::create_beside(&dir.join("results"), true)?;
    let value = fill(&staging.path)?;
    let mut names: Vec<_> = std::fs::read_dir(&staging.path)?
        .map(|entry| entry.map(|e| e.file_name()))
        .collect::<io::Result<_>>()?;
    names.sort();
    let mut written = Vec::with_capacity(names.len());
    {
        let _moving = lock();
        for name in names {
            let target = dir.join(&name);
            std::fs::rename(staging.path.join(&name), &target)?;
            written.push(target);
        }
    }
    Ok((value, written))
}

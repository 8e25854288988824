//! Files and directories a run leaves while it works: each carries the process id of
//! the run that made it, so that a later run can remove a killed run's leftovers
//! without ever touching a live run's.
//!
//! - Output files are written atomically ([`AtomicFile`]): to
//!   `.<name>.<pid>.cosim-partial` beside the target, renamed onto the target when
//!   finished. A reader never sees a half-written file, and runs writing the same
//!   path never interleave: the last one to finish wins, whole.
//! - FMUs unpack into `cosim-fmu-<pid>-*` in the temporary directory
//!   ([`UNPACK_PREFIX`]).
//!
//! After `SIGKILL` nothing can be finished or removed; [`remove_stale`] and
//! [`remove_stale_partials`] clear what such a run left once its process is gone.
//! Whether a process exists is read from `/proc` (this master runs on Linux).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The prefix of the directories FMUs are unpacked into, followed by the process id.
pub const UNPACK_PREFIX: &str = "cosim-fmu-";

/// The suffix of a partial output file.
const PARTIAL_SUFFIX: &str = ".cosim-partial";

/// Whether a process with this id exists.
pub fn process_alive(pid: u32) -> bool {
    Path::new("/proc").join(pid.to_string()).exists()
}

/// The process id in a leftover's name: `<prefix><pid>-...`.
fn pid_after_prefix(name: &str, prefix: &str) -> Option<u32> {
    let rest = name.strip_prefix(prefix)?;
    rest.split('-').next()?.parse().ok()
}

/// The process id in a partial file's name: `.<name>.<pid>.cosim-partial`.
fn pid_of_partial(name: &str) -> Option<u32> {
    let stem = name.strip_prefix('.')?.strip_suffix(PARTIAL_SUFFIX)?;
    stem.rsplit('.').next()?.parse().ok()
}

/// Removes the entries of `dir` that `pid_of` names as a dead process's; returns
/// how many. Errors are ignored: a leftover that cannot be removed now is tried again
/// by the next run.
fn remove_dead(dir: &Path, pid_of: impl Fn(&str) -> Option<u32>) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(&pid_of) else {
            continue;
        };
        if pid == std::process::id() || process_alive(pid) {
            continue;
        }
        let path = entry.path();
        let gone = if path.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        removed += usize::from(gone.is_ok());
    }
    removed
}

/// Removes the unpack directories of runs that no longer exist from the temporary
/// directory; returns how many.
pub fn remove_stale() -> usize {
    remove_dead(&std::env::temp_dir(), |name| {
        pid_after_prefix(name, UNPACK_PREFIX)
    })
}

/// Removes the partial output files of runs that no longer exist from `dir`;
/// returns how many.
pub fn remove_stale_partials(dir: &Path) -> usize {
    remove_dead(dir, pid_of_partial)
}

/// The directory of `path` (`.` for a bare file name).
fn directory_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// An output file written under a partial name beside its target and renamed onto
/// the target by [`commit`](Self::commit). Dropped uncommitted, it removes the
/// partial file and leaves the target as it was.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    partial: PathBuf,
    out: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Creates the partial file for `target` (creating the directory if needed, and
    /// clearing dead runs' partial files there first).
    pub fn create(target: &Path) -> Result<AtomicFile> {
        let dir = directory_of(target);
        // A file where a directory is needed: name it, rather than "File exists".
        if let Some(file) = dir.ancestors().find(|a| a.exists()).filter(|a| !a.is_dir()) {
            return Err(Error::io(
                target,
                std::io::Error::new(
                    std::io::ErrorKind::NotADirectory,
                    format!("{} exists and is not a directory", file.display()),
                ),
            ));
        }
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        if target.is_dir() {
            return Err(Error::io(
                target,
                std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"),
            ));
        }
        remove_stale_partials(dir);
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let partial = dir.join(format!(".{name}.{}{PARTIAL_SUFFIX}", std::process::id()));
        let file = File::create(&partial).map_err(|e| Error::io(&partial, e))?;
        Ok(AtomicFile {
            target: target.to_owned(),
            partial,
            out: Some(BufWriter::new(file)),
        })
    }

    /// The target path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The partial file's path.
    pub fn partial(&self) -> &Path {
        &self.partial
    }

    /// Flushes the partial file and renames it onto the target. Once committed, the
    /// file takes no more writes; committing again does nothing. The rename is what
    /// makes the file appear whole to every other process; there is no `fsync`, which
    /// would only matter if the machine lost power and costs milliseconds per file.
    pub fn commit(&mut self) -> Result<()> {
        let Some(out) = self.out.take() else {
            return Ok(());
        };
        let file = out
            .into_inner()
            .map_err(|e| Error::io(&self.partial, e.into_error()))?;
        drop(file);
        std::fs::rename(&self.partial, &self.target).map_err(|e| Error::io(&self.target, e))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.out.as_mut() {
            Some(out) => out.write(buf),
            None => Err(std::io::Error::other("the file is committed")),
        }
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match self.out.as_mut() {
            Some(out) => out.write_all(buf),
            None => Err(std::io::Error::other("the file is committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self.out.as_mut() {
            Some(out) => out.flush(),
            None => Ok(()),
        }
    }
}

impl std::io::Seek for AtomicFile {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        match self.out.as_mut() {
            Some(out) => out.seek(pos),
            None => Err(std::io::Error::other("the file is committed")),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_the_process_id() {
        assert_eq!(
            pid_after_prefix("cosim-fmu-1234-abcd", UNPACK_PREFIX),
            Some(1234)
        );
        assert_eq!(pid_after_prefix("cosim-fmu-abcd", UNPACK_PREFIX), None);
        assert_eq!(pid_of_partial(".run.mcap.77.cosim-partial"), Some(77));
        assert_eq!(pid_of_partial("run.mcap"), None);
    }

    #[test]
    fn a_file_appears_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.txt");
        std::fs::write(&target, "old").unwrap();
        let mut file = AtomicFile::create(&target).unwrap();
        file.write_all(b"new content").unwrap();
        assert!(file.partial().is_file());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        file.commit().unwrap();
        file.commit().unwrap();
        assert!(file.write_all(b"more").is_err());
        drop(file);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new content");
        // Dropped without a commit: the target keeps its content, nothing is left.
        let mut file = AtomicFile::create(&target).unwrap();
        file.write_all(b"abandoned").unwrap();
        let partial = file.partial().to_owned();
        drop(file);
        assert!(!partial.exists());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new content");
    }

    #[test]
    fn a_dead_runs_partial_file_is_removed_and_a_live_ones_is_not() {
        let dir = tempfile::tempdir().unwrap();
        // No process has an id this large (pid_max is at most 2^22).
        let dead = dir.path().join(".x.mcap.4000000000.cosim-partial");
        std::fs::write(&dead, "left by a killed run").unwrap();
        let live = dir
            .path()
            .join(format!(".x.mcap.{}.cosim-partial", std::process::id()));
        std::fs::write(&live, "ours").unwrap();
        let other = dir.path().join("x.mcap");
        std::fs::write(&other, "a result").unwrap();
        assert_eq!(remove_stale_partials(dir.path()), 1);
        assert!(!dead.exists() && live.exists() && other.exists());
    }
}

//! Files and directories a run leaves while it works: each carries the process id of
//! the run that made it, so that a later run can remove a killed run's leftovers
//! without ever touching a live run's.
//!
//! - Output files are written under `.<name>.<pid>.cosim-partial` beside their target
//!   and renamed onto it when finished (the output module's `OutputFile`).
//! - FMUs unpack into `cosim-fmu-<pid>-*` in the temporary directory
//!   ([`UNPACK_PREFIX`]).
//!
//! After `SIGKILL` nothing can be finished or removed; [`remove_stale`] and
//! [`remove_stale_partials`] clear what such a run left once its process is gone.
//! Whether a process exists is read from `/proc` (this master runs on Linux).

use std::path::Path;

/// The prefix of the directories FMUs are unpacked into, followed by the process id.
pub const UNPACK_PREFIX: &str = "cosim-fmu-";

/// How the master opens FMUs: the default limits, unpacked into
/// `cosim-fmu-<pid>-*` ([`UNPACK_PREFIX`]), which [`remove_stale`] clears once that
/// process is gone.
pub fn open_options() -> fmi_import::OpenOptions {
    fmi_import::OpenOptions {
        unpack_prefix: UNPACK_PREFIX,
        ..Default::default()
    }
}

/// Opens the FMU at `path` as the master does ([`open_options`]).
pub fn open_fmu(path: &Path) -> fmi_import::Result<fmi_import::Fmu> {
    fmi_import::Fmu::open_with(path, &open_options())
}

/// The suffix of a partial output file.
pub(crate) const PARTIAL_SUFFIX: &str = ".cosim-partial";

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

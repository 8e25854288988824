//! Output files that never destroy what they should not.
//!
//! Every file the master writes (`--out`, `--csv`, `--save-state`, a sweep's or a
//! merge's `--out`) goes through [`OutputFile`]:
//!
//! - **A regular file, or a path where nothing is yet**, is written under a partial
//!   name beside it, `.<name>.<pid>.cosim-partial`, and renamed onto it when finished
//!   ([`OutputFile::commit`]). A reader never sees half a file, and runs writing the
//!   same path never interleave: the last one to finish wins, whole.
//! - **A symbolic link** is followed, through every level: the file it points to is
//!   replaced as above (the partial file is written beside that file, so the rename
//!   stays in its directory), and the link stays a link.
//! - **An existing path that is not a regular file** (a character or block device such
//!   as `/dev/null`, a FIFO) is written straight through: never replaced and never
//!   renamed onto. It cannot seek ([`OutputFile::is_seekable`]); the MCAP writer then
//!   writes without seeking. A socket cannot be opened as a file and is refused.
//! - **An existing file is replaced only by something worth keeping**: a run that
//!   failed before its first point [completes](OutputFile::complete) its outputs
//!   without replacing an existing file (the partial file is removed and the target
//!   keeps what it had), while a new file is still written, with the log that says
//!   why the run failed.
//!
//! [`check_distinct`] refuses, before anything runs, an output that is the same file as
//! an input of the run or as another output. Files are compared by device and inode, so
//! `./x`, `x`, a symbolic link to `x` and a hard link of `x` all count as `x`.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::leftovers::{PARTIAL_SUFFIX, remove_stale_partials};

/// How many symbolic links are followed before giving up, as the kernel's `ELOOP`.
const MAX_LINKS: usize = 40;

/// The directory of `path` (`.` for a bare file name).
pub(crate) fn directory_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// `path` with every symbolic link along its last component followed: the file a
/// write to `path` would reach (which need not exist: a dangling link's target).
fn follow_links(path: &Path) -> Result<PathBuf> {
    let mut current = path.to_owned();
    for _ in 0..MAX_LINKS {
        match fs::symlink_metadata(&current) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = fs::read_link(&current).map_err(|e| Error::io(&current, e))?;
                current = if link.is_absolute() {
                    link
                } else {
                    directory_of(&current).join(link)
                };
            }
            _ => return Ok(current),
        }
    }
    Err(Error::io(
        path,
        io::Error::other(format!("more than {MAX_LINKS} levels of symbolic links")),
    ))
}

/// Where the bytes of an [`OutputFile`] go.
#[derive(Debug)]
enum Destination {
    /// A partial file beside `real`, renamed onto it by [`OutputFile::commit`];
    /// `existed`: whether `real` was there when the output was opened.
    Replace {
        real: PathBuf,
        partial: PathBuf,
        existed: bool,
    },
    /// Straight into an existing device or FIFO.
    Stream,
}

/// An output file; see the [module documentation](self) for what happens to each kind
/// of path. Dropped without [`commit`](Self::commit), it is
/// [abandoned](Self::abandon).
#[derive(Debug)]
pub struct OutputFile {
    target: PathBuf,
    destination: Destination,
    out: Option<BufWriter<File>>,
    /// Bytes written so far: the position a stream reports to [`Seek`].
    position: u64,
}

impl OutputFile {
    /// Opens the output `target`: a partial file beside the file it names (its
    /// directory is created, and dead runs' partial files there are removed first), or
    /// the device or FIFO itself. A FIFO blocks here until a reader opens it.
    pub fn create(target: &Path) -> Result<OutputFile> {
        let real = follow_links(target)?;
        match fs::metadata(&real) {
            Ok(m) if m.is_file() => OutputFile::replacing(target, real, true),
            Ok(m) if m.is_dir() => Err(Error::io(
                target,
                io::Error::new(io::ErrorKind::IsADirectory, "is a directory"),
            )),
            Ok(m) if m.file_type().is_socket() => Err(Error::io(
                target,
                io::Error::other("is a socket, which cannot be written as a file"),
            )),
            Ok(_) => {
                let file = OpenOptions::new()
                    .write(true)
                    .open(&real)
                    .map_err(|e| Error::io(target, e))?;
                Ok(OutputFile {
                    target: target.to_owned(),
                    destination: Destination::Stream,
                    out: Some(BufWriter::new(file)),
                    position: 0,
                })
            }
            // Nothing there yet (or a file where a directory should be, which
            // `replacing` names).
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::NotFound | io::ErrorKind::NotADirectory
                ) =>
            {
                OutputFile::replacing(target, real, false)
            }
            Err(e) => Err(Error::io(target, e)),
        }
    }

    /// A partial file for the regular (or absent) file `real` that `target` names.
    fn replacing(target: &Path, real: PathBuf, existed: bool) -> Result<OutputFile> {
        let dir = directory_of(&real).to_owned();
        // A file where a directory is needed: name it, rather than "File exists".
        if let Some(file) = dir.ancestors().find(|a| a.exists()).filter(|a| !a.is_dir()) {
            return Err(Error::io(
                target,
                io::Error::new(
                    io::ErrorKind::NotADirectory,
                    format!("{} exists and is not a directory", file.display()),
                ),
            ));
        }
        fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        remove_stale_partials(&dir);
        let name = real
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let partial = dir.join(format!(".{name}.{}{PARTIAL_SUFFIX}", std::process::id()));
        let file = File::create(&partial).map_err(|e| Error::io(&partial, e))?;
        Ok(OutputFile {
            target: target.to_owned(),
            destination: Destination::Replace {
                real,
                partial,
                existed,
            },
            out: Some(BufWriter::new(file)),
            position: 0,
        })
    }

    /// Writes `bytes` as the whole of `target` (see [`create`](Self::create)).
    pub fn write_whole(target: &Path, bytes: &[u8]) -> Result<()> {
        let mut file = OutputFile::create(target)?;
        file.write_all(bytes).map_err(|e| Error::io(target, e))?;
        file.commit()
    }

    /// The path as given.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The partial file being written, or `None` for a device or FIFO written straight
    /// through.
    pub fn partial(&self) -> Option<&Path> {
        match &self.destination {
            Destination::Replace { partial, .. } => Some(partial),
            Destination::Stream => None,
        }
    }

    /// Whether the output can seek: a partial file can, a device or FIFO cannot.
    pub fn is_seekable(&self) -> bool {
        matches!(self.destination, Destination::Replace { .. })
    }

    /// Flushes, and renames the partial file onto the file the target names. Once
    /// committed, the file takes no more writes; committing again does nothing. The
    /// rename is what makes the file appear whole to every other process; there is no
    /// `fsync`, which would only matter if the machine lost power and costs
    /// milliseconds per file.
    pub fn commit(&mut self) -> Result<()> {
        let Some(out) = self.out.take() else {
            return Ok(());
        };
        let file = out
            .into_inner()
            .map_err(|e| Error::io(&self.target, e.into_error()))?;
        drop(file);
        match &self.destination {
            Destination::Replace { real, partial, .. } => {
                fs::rename(partial, real).map_err(|e| Error::io(&self.target, e))
            }
            Destination::Stream => Ok(()),
        }
    }

    /// Gives the output up: the partial file is removed and the target keeps what it
    /// had. A device or FIFO has had its bytes already; they are flushed. Idempotent.
    pub fn abandon(&mut self) {
        let Some(mut out) = self.out.take() else {
            return;
        };
        match &self.destination {
            Destination::Replace { partial, .. } => {
                drop(out);
                let _ = fs::remove_file(partial);
            }
            Destination::Stream => {
                let _ = out.flush();
            }
        }
    }

    /// What the writers call when they finish, told whether the output holds a
    /// point: [`commit`](Self::commit), except that an existing file is replaced only
    /// by an output that holds one (otherwise it is [abandoned](Self::abandon) and the
    /// file keeps what it had).
    pub fn complete(&mut self, holds_a_point: bool) -> Result<()> {
        let replaces = matches!(self.destination, Destination::Replace { existed: true, .. });
        if holds_a_point || !replaces {
            self.commit()
        } else {
            self.abandon();
            Ok(())
        }
    }

    fn open(&mut self) -> io::Result<&mut BufWriter<File>> {
        self.out
            .as_mut()
            .ok_or_else(|| io::Error::other("the file is finished"))
    }
}

impl Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.open()?.write(buf)?;
        self.position += n as u64;
        Ok(n)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.open()?.write_all(buf)?;
        self.position += buf.len() as u64;
        Ok(())
    }

    fn flush(&mut self) -> io::Result<()> {
        match self.out.as_mut() {
            Some(out) => out.flush(),
            None => Ok(()),
        }
    }
}

impl Seek for OutputFile {
    /// A partial file seeks; a device or FIFO answers only where it is (what a writer
    /// that does not seek asks).
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        if self.is_seekable() {
            let position = self.open()?.seek(pos)?;
            self.position = position;
            return Ok(position);
        }
        match pos {
            SeekFrom::Current(0) => Ok(self.position),
            SeekFrom::Start(p) if p == self.position => Ok(p),
            _ => Err(io::Error::new(
                io::ErrorKind::Unsupported,
                format!("{} cannot seek", self.target.display()),
            )),
        }
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        self.abandon();
    }
}

/// The identity of an existing file: its device and inode, links followed.
fn file_id(path: &Path) -> Option<(u64, u64)> {
    fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// Where a write to `path` lands, as an absolute path with its directory resolved:
/// how two outputs that do not exist yet are compared.
fn landing_place(path: &Path) -> PathBuf {
    let real = follow_links(path).unwrap_or_else(|_| path.to_owned());
    let absolute = std::path::absolute(&real).unwrap_or(real);
    let dir = directory_of(&absolute);
    let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_owned());
    dir.join(absolute.file_name().unwrap_or_default())
}

/// One file of a run, for [`check_distinct`]: how it was named (`--out`, `the FMU of
/// instance \`plant\``) and its path.
#[derive(Debug, Clone, Copy)]
pub struct RunFile<'a> {
    /// The option or role that names it.
    pub role: &'a str,
    /// Its path.
    pub path: &'a Path,
}

/// Refuses an output that is the same file as an input or as another output (by device
/// and inode where the file exists, by where it would land where it does not), naming
/// both. `option` of the error is the output's role when it is an option.
pub fn check_distinct(outputs: &[RunFile<'_>], inputs: &[RunFile<'_>]) -> Result<()> {
    let refuse = |output: &RunFile<'_>, other: &RunFile<'_>| {
        Err(Error::SameFile {
            output: output.role.to_string(),
            path: output.path.to_owned(),
            other: format!("{} {}", other.role, other.path.display()),
        })
    };
    for (i, output) in outputs.iter().enumerate() {
        let id = file_id(output.path);
        if let Some(id) = id {
            for input in inputs {
                if file_id(input.path) == Some(id) {
                    return refuse(output, input);
                }
            }
        }
        for earlier in &outputs[..i] {
            let same = match (id, file_id(earlier.path)) {
                (Some(a), Some(b)) => a == b,
                _ => landing_place(output.path) == landing_place(earlier.path),
            };
            if same {
                return refuse(output, earlier);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_appears_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.txt");
        fs::write(&target, "old").unwrap();
        let mut file = OutputFile::create(&target).unwrap();
        file.write_all(b"new content").unwrap();
        assert!(file.partial().unwrap().is_file());
        assert_eq!(fs::read_to_string(&target).unwrap(), "old");
        file.commit().unwrap();
        file.commit().unwrap();
        assert!(file.write_all(b"more").is_err());
        drop(file);
        assert_eq!(fs::read_to_string(&target).unwrap(), "new content");
        // Dropped without a commit: the target keeps its content, nothing is left.
        let mut file = OutputFile::create(&target).unwrap();
        file.write_all(b"abandoned").unwrap();
        let partial = file.partial().unwrap().to_owned();
        drop(file);
        assert!(!partial.exists());
        assert_eq!(fs::read_to_string(&target).unwrap(), "new content");
    }

    #[test]
    fn an_existing_file_is_replaced_only_by_an_output_that_holds_a_point() {
        let dir = tempfile::tempdir().unwrap();
        let existing = dir.path().join("kept.mcap");
        fs::write(&existing, "a good result").unwrap();
        let mut file = OutputFile::create(&existing).unwrap();
        file.write_all(b"header of a failed run").unwrap();
        file.complete(false).unwrap();
        assert_eq!(fs::read_to_string(&existing).unwrap(), "a good result");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
        // A new file is written either way: its log says why the run failed.
        let new = dir.path().join("new.mcap");
        let mut file = OutputFile::create(&new).unwrap();
        file.write_all(b"the log of a failed run").unwrap();
        file.complete(false).unwrap();
        assert_eq!(fs::read_to_string(&new).unwrap(), "the log of a failed run");
        let mut file = OutputFile::create(&existing).unwrap();
        file.write_all(b"a newer result").unwrap();
        file.complete(true).unwrap();
        assert_eq!(fs::read_to_string(&existing).unwrap(), "a newer result");
    }

    #[test]
    fn a_link_is_followed_and_stays_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let real_dir = dir.path().join("real");
        fs::create_dir(&real_dir).unwrap();
        let real = real_dir.join("data.csv");
        fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink("real/data.csv", &link).unwrap();
        let chain = dir.path().join("chain.csv");
        std::os::unix::fs::symlink(&link, &chain).unwrap();
        let mut file = OutputFile::create(&chain).unwrap();
        assert_eq!(file.partial().unwrap().parent(), Some(real_dir.as_path()));
        file.write_all(b"new").unwrap();
        file.commit().unwrap();
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert!(
            fs::symlink_metadata(&chain)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read_to_string(&real).unwrap(), "new");
        // A dangling link gets its target created.
        let dangling = dir.path().join("dangling.csv");
        std::os::unix::fs::symlink("real/new.csv", &dangling).unwrap();
        OutputFile::write_whole(&dangling, b"made").unwrap();
        assert_eq!(
            fs::read_to_string(real_dir.join("new.csv")).unwrap(),
            "made"
        );
        assert!(
            fs::symlink_metadata(&dangling)
                .unwrap()
                .file_type()
                .is_symlink()
        );
    }

    #[test]
    fn a_device_is_written_straight_through_and_cannot_seek() {
        let mut file = OutputFile::create(Path::new("/dev/null")).unwrap();
        assert!(!file.is_seekable() && file.partial().is_none());
        file.write_all(b"12345").unwrap();
        assert_eq!(file.stream_position().unwrap(), 5);
        assert!(file.seek(SeekFrom::Start(0)).is_err());
        file.commit().unwrap();
        assert!(
            fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device()
        );
    }

    #[test]
    fn the_same_file_under_two_names_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("s.toml");
        fs::write(&input, "x").unwrap();
        let hard = dir.path().join("hard.toml");
        fs::hard_link(&input, &hard).unwrap();
        let inputs = [RunFile {
            role: "the scenario",
            path: &input,
        }];
        let out = |role, path| RunFile { role, path };
        let dotted = dir.path().join(".").join("s.toml");
        for name in [&input, &hard, &dotted] {
            let e = check_distinct(&[out("--out", name)], &inputs).unwrap_err();
            assert!(e.to_string().contains("the scenario"), "{e}");
        }
        let a = dir.path().join("a.mcap");
        let b = dir.path().join("sub/../a.mcap");
        fs::create_dir(dir.path().join("sub")).unwrap();
        let e = check_distinct(&[out("--out", &a), out("--csv", &b)], &inputs).unwrap_err();
        assert!(e.to_string().starts_with("--csv"), "{e}");
        let c = dir.path().join("c.csv");
        check_distinct(&[out("--out", &a), out("--csv", &c)], &inputs).unwrap();
    }
}

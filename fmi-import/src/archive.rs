//! Defensive extraction of an `.fmu` (zip) archive.
//!
//! An FMU comes from somewhere else, so its archive is treated as hostile input:
//!
//! - member names that are absolute (`/etc/x`, `C:\x`, `\\server\x`), contain a `..`
//!   component, a NUL byte, or a backslash-smuggled `..` are refused;
//! - symbolic links are refused (a link member could point anywhere, and a later member
//!   could be written through it), as are encrypted members;
//! - the archive file, every member, the sum of all members and the member count have
//!   limits ([`Limits`]); a member's size is enforced while decompressing, not only as
//!   declared in the zip directory, so a lying header cannot fill the disk;
//! - files are created with `create_new`, so two members with the same name are refused
//!   instead of one silently overwriting the other.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Read, Write};
use std::path::{Component, Path, PathBuf};

use crate::error::{Error, Result};

/// Safety limits for unpacking an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest `.fmu` file accepted, in bytes.
    pub max_archive_bytes: u64,
    /// Largest uncompressed member, in bytes.
    pub max_member_bytes: u64,
    /// Largest total uncompressed size, in bytes.
    pub max_total_bytes: u64,
    /// Most members (files and directories) accepted.
    pub max_members: usize,
}

impl Default for Limits {
    /// 512 MiB archive, 256 MiB per member, 1 GiB in total, 10 000 members: far above
    /// any real FMU, far below what would hurt the machine.
    fn default() -> Self {
        Limits {
            max_archive_bytes: 512 << 20,
            max_member_bytes: 256 << 20,
            max_total_bytes: 1 << 30,
            max_members: 10_000,
        }
    }
}

fn mib(bytes: u64) -> String {
    format!("{} MiB", bytes >> 20)
}

/// Checks a member name and returns the relative path it may be written to.
fn safe_relative_path(name: &str) -> std::result::Result<PathBuf, &'static str> {
    if name.contains('\0') {
        return Err("the name contains a NUL byte");
    }
    if name.starts_with('/') || name.starts_with('\\') {
        return Err("absolute path");
    }
    let bytes = name.as_bytes();
    if bytes.len() >= 2 && bytes[0].is_ascii_alphabetic() && bytes[1] == b':' {
        return Err("absolute path (drive letter)");
    }
    let mut path = PathBuf::new();
    for part in name.split(['/', '\\']) {
        match part {
            "" | "." => {}
            ".." => return Err("the path contains `..`"),
            part => path.push(part),
        }
    }
    // Paranoia: the result must consist of plain components only.
    if !path.components().all(|c| matches!(c, Component::Normal(_))) {
        return Err("the path is not a plain relative path");
    }
    Ok(path)
}

/// One record of the central directory, as [`central_directory`] reads it.
#[derive(Debug, Clone, PartialEq, Eq)]
struct CentralRecord {
    name: String,
    method: u16,
    compressed_size: u64,
    uncompressed_size: u64,
    local_header: u64,
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

/// Every record of the archive's central directory, duplicates included: the `zip`
/// crate keeps one entry per name (the last), so an archive with two members of one
/// name is read here, by the format's own layout (the end record, its ZIP64 form, the
/// 46-byte records with their ZIP64 extra fields). Only called when the `zip` crate has
/// said there are duplicates.
fn central_directory(file: &mut File) -> Option<Vec<CentralRecord>> {
    use io::{Seek, SeekFrom};
    let len = file.seek(SeekFrom::End(0)).ok()?;
    // The end record is within the last 22 + 65 535 (comment) bytes.
    let tail_len = len.min(22 + 65_535);
    file.seek(SeekFrom::Start(len - tail_len)).ok()?;
    let mut tail = vec![0u8; tail_len as usize];
    file.read_exact(&mut tail).ok()?;
    let end = (0..tail.len().saturating_sub(21))
        .rev()
        .find(|&i| u32_at(&tail, i) == Some(0x0605_4b50))?;
    let mut count = u64::from(u16_at(&tail, end + 10)?);
    let mut size = u64::from(u32_at(&tail, end + 12)?);
    let mut offset = u64::from(u32_at(&tail, end + 16)?);
    // ZIP64: the locator just before the end record points at the ZIP64 end record.
    if end >= 20 && u32_at(&tail, end - 20) == Some(0x0706_4b50) {
        let record = u64_at(&tail, end - 20 + 8)?;
        file.seek(SeekFrom::Start(record)).ok()?;
        let mut z = [0u8; 56];
        file.read_exact(&mut z).ok()?;
        if u32_at(&z, 0) == Some(0x0606_4b50) {
            count = u64_at(&z, 32)?;
            size = u64_at(&z, 40)?;
            offset = u64_at(&z, 48)?;
        }
    }
    if size > len {
        return None;
    }
    file.seek(SeekFrom::Start(offset)).ok()?;
    let mut cd = vec![0u8; size as usize];
    file.read_exact(&mut cd).ok()?;
    let mut records = Vec::new();
    let mut at = 0usize;
    for _ in 0..count {
        if u32_at(&cd, at)? != 0x0201_4b50 {
            return None;
        }
        let method = u16_at(&cd, at + 10)?;
        let mut compressed_size = u64::from(u32_at(&cd, at + 20)?);
        let mut uncompressed_size = u64::from(u32_at(&cd, at + 24)?);
        let name_len = usize::from(u16_at(&cd, at + 28)?);
        let extra_len = usize::from(u16_at(&cd, at + 30)?);
        let comment_len = usize::from(u16_at(&cd, at + 32)?);
        let mut local_header = u64::from(u32_at(&cd, at + 42)?);
        let name = String::from_utf8_lossy(cd.get(at + 46..at + 46 + name_len)?).into_owned();
        // The ZIP64 extra field holds, in this order, the values set to all ones.
        let extra = cd.get(at + 46 + name_len..at + 46 + name_len + extra_len)?;
        let mut e = 0;
        while e + 4 <= extra.len() {
            let (id, n) = (u16_at(extra, e)?, usize::from(u16_at(extra, e + 2)?));
            if id == 0x0001 {
                let mut field = e + 4;
                for value in [
                    &mut uncompressed_size,
                    &mut compressed_size,
                    &mut local_header,
                ] {
                    if *value == u64::from(u32::MAX) {
                        *value = u64_at(extra, field)?;
                        field += 8;
                    }
                }
            }
            e += 4 + n;
        }
        records.push(CentralRecord {
            name,
            method,
            compressed_size,
            uncompressed_size,
            local_header,
        });
        at += 46 + name_len + extra_len + comment_len;
    }
    Some(records)
}

/// The uncompressed bytes of one central-directory record (stored or deflated), read
/// within `budget` bytes.
fn record_bytes(file: &mut File, record: &CentralRecord, budget: u64) -> Option<Vec<u8>> {
    use io::{Seek, SeekFrom};
    if record.uncompressed_size > budget {
        return None;
    }
    file.seek(SeekFrom::Start(record.local_header)).ok()?;
    let mut header = [0u8; 30];
    file.read_exact(&mut header).ok()?;
    if u32_at(&header, 0)? != 0x0403_4b50 {
        return None;
    }
    let skip = u64::from(u16_at(&header, 26)?) + u64::from(u16_at(&header, 28)?);
    file.seek(SeekFrom::Current(skip as i64)).ok()?;
    let data = (&mut *file).take(record.compressed_size);
    let mut bytes = Vec::new();
    match record.method {
        0 => data.take(budget + 1).read_to_end(&mut bytes).ok()?,
        8 => flate2::read::DeflateDecoder::new(data)
            .take(budget + 1)
            .read_to_end(&mut bytes)
            .ok()?,
        _ => return None,
    };
    (bytes.len() as u64 == record.uncompressed_size).then_some(bytes)
}

/// For an archive with two or more members of one name: accepted, with one warning
/// per name, when every copy has the same bytes (the Reference FMUs' own CMake build
/// writes each `extra/` member twice, and fmusim and FMPy run such FMUs); refused,
/// naming the member, when two copies differ or cannot be compared.
fn check_duplicates(fmu: &Path, limits: &Limits) -> Result<Vec<String>> {
    let refuse = |member: String, reason| Error::UnsafeMember {
        fmu: fmu.to_owned(),
        member,
        reason,
    };
    let mut file = File::open(fmu).map_err(|e| Error::io(fmu, e))?;
    let records = central_directory(&mut file).ok_or_else(|| {
        refuse(
            "?".to_string(),
            "the archive holds more than one member of one name, and its central directory cannot be read to compare them",
        )
    })?;
    let mut warnings = Vec::new();
    let mut done = std::collections::HashSet::new();
    for (i, record) in records.iter().enumerate() {
        let copies: Vec<&CentralRecord> = records[i..]
            .iter()
            .filter(|r| r.name == record.name)
            .collect();
        if copies.len() < 2 || !done.insert(record.name.clone()) {
            continue;
        }
        let budget = limits.max_member_bytes;
        let first = record_bytes(&mut file, record, budget);
        let same = first.is_some()
            && copies[1..]
                .iter()
                .all(|copy| record_bytes(&mut file, copy, budget) == first);
        if !same {
            return Err(refuse(
                record.name.clone(),
                "the archive holds more than one member of this name, with different contents",
            ));
        }
        warnings.push(format!(
            "the archive holds member `{}` {} times, with the same bytes; one copy is used",
            record.name,
            copies.len()
        ));
    }
    Ok(warnings)
}

/// An archive whose central directory passed every check: its members, each with its
/// safe relative path.
pub(crate) struct CheckedArchive {
    archive: zip::ZipArchive<io::BufReader<File>>,
    /// (index, name, relative path, is a directory)
    members: Vec<(usize, String, PathBuf, bool)>,
    /// What was accepted but is worth saying (a member stored twice, the same bytes).
    pub(crate) warnings: Vec<String>,
}

/// What an existing path that is not a regular file is, for messages.
fn describe_file_type(file_type: fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_fifo() {
            return "a FIFO (named pipe)";
        } else if file_type.is_char_device() {
            return "a character device";
        } else if file_type.is_block_device() {
            return "a block device";
        } else if file_type.is_socket() {
            return "a socket";
        }
    }
    if file_type.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// Opens an input file for reading, refusing at once anything that is not a regular
/// file: a FIFO (whose open would block until someone writes to it), a device, a
/// directory, each named in the error (`expected`: "an .fmu file", say). The open
/// itself does not block: it is non-blocking, and the type is read from the opened
/// file, so nothing can be swapped in between.
pub fn open_input(path: &Path, expected: &'static str) -> Result<File> {
    let mut options = OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(|e| Error::io(path, e))?;
    let file_type = file.metadata().map_err(|e| Error::io(path, e))?.file_type();
    if !file_type.is_file() {
        return Err(Error::NotAFile {
            path: path.to_owned(),
            kind: describe_file_type(file_type),
            expected,
        });
    }
    // Reads of a regular file never block; clearing the flag keeps it a plain file.
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        // SAFETY: fcntl on a file descriptor this function owns; no memory is passed.
        unsafe {
            let flags = libc::fcntl(file.as_raw_fd(), libc::F_GETFL);
            if flags >= 0 {
                libc::fcntl(file.as_raw_fd(), libc::F_SETFL, flags & !libc::O_NONBLOCK);
            }
        }
    }
    Ok(file)
}

/// Reads an input file as UTF-8 text, refusing what is not a regular file as
/// [`open_input`] does.
pub fn read_input_text(path: &Path, expected: &'static str) -> Result<String> {
    let mut text = String::new();
    open_input(path, expected)?
        .read_to_string(&mut text)
        .map_err(|e| Error::io(path, e))?;
    Ok(text)
}

/// Opens the archive at `fmu` and checks it without writing anything: a file, not a
/// directory; within the size and member limits; no duplicate names; every member a
/// safe relative path, not a link, not encrypted, within its size limits.
pub(crate) fn open_checked(fmu: &Path, limits: &Limits) -> Result<CheckedArchive> {
    if fmu.is_dir() {
        return Err(Error::Unsupported {
            fmu: fmu.to_owned(),
            reason: "is a directory, not an .fmu file (a zip archive); an unpacked FMU must be zipped again"
                .to_string(),
        });
    }
    let file = open_input(fmu, "an .fmu file (a zip archive)")?;
    let metadata = file.metadata().map_err(|e| Error::io(fmu, e))?;
    let archive_len = metadata.len();
    if archive_len > limits.max_archive_bytes {
        return Err(Error::TooLarge {
            fmu: fmu.to_owned(),
            what: format!("the archive ({archive_len} bytes)"),
            limit: mib(limits.max_archive_bytes),
        });
    }
    let mut archive =
        zip::ZipArchive::new(io::BufReader::new(file)).map_err(|source| Error::NotZip {
            fmu: fmu.to_owned(),
            source,
        })?;
    let warnings = if archive.has_duplicate_names() {
        check_duplicates(fmu, limits)?
    } else {
        Vec::new()
    };
    if archive.len() > limits.max_members {
        return Err(Error::TooLarge {
            fmu: fmu.to_owned(),
            what: format!("the member count ({})", archive.len()),
            limit: format!("{} members", limits.max_members),
        });
    }

    // First pass over the central directory: names, kinds and declared sizes, so that
    // nothing is written for an archive that is refused.
    let mut members = Vec::with_capacity(archive.len());
    let mut paths = std::collections::HashSet::with_capacity(archive.len());
    let mut declared_total: u64 = 0;
    for index in 0..archive.len() {
        let entry = archive
            .by_index_raw(index)
            .map_err(|source| Error::NotZip {
                fmu: fmu.to_owned(),
                source,
            })?;
        let name = String::from_utf8_lossy(entry.name_raw()).into_owned();
        let unsafe_member = |reason| Error::UnsafeMember {
            fmu: fmu.to_owned(),
            member: name.clone(),
            reason,
        };
        let relative = safe_relative_path(&name).map_err(unsafe_member)?;
        if entry.is_symlink() {
            return Err(unsafe_member("symbolic links are not allowed"));
        }
        if entry.encrypted() {
            return Err(unsafe_member("encrypted members are not supported"));
        }
        if entry.size() > limits.max_member_bytes {
            return Err(Error::TooLarge {
                fmu: fmu.to_owned(),
                what: format!("member `{name}` ({} bytes)", entry.size()),
                limit: mib(limits.max_member_bytes),
            });
        }
        declared_total = declared_total.saturating_add(entry.size());
        if declared_total > limits.max_total_bytes {
            return Err(Error::TooLarge {
                fmu: fmu.to_owned(),
                what: "the total uncompressed size".to_string(),
                limit: mib(limits.max_total_bytes),
            });
        }
        // Two names for one path (`a/./b` and `a/b`): refused before anything is read,
        // so that no reader of the archive can pick a different one.
        if !entry.is_dir() && !paths.insert(relative.clone()) {
            return Err(unsafe_member("another member has the same path"));
        }
        members.push((index, name, relative, entry.is_dir()));
    }
    Ok(CheckedArchive {
        archive,
        members,
        warnings,
    })
}

/// Extracts the archive at `fmu` into the existing directory `dest`, refusing anything
/// unsafe. Returns the relative paths of the extracted files, and the warnings of
/// [`open_checked`].
pub(crate) fn extract(
    fmu: &Path,
    dest: &Path,
    limits: &Limits,
) -> Result<(Vec<PathBuf>, Vec<String>)> {
    let CheckedArchive {
        mut archive,
        members: plan,
        warnings,
    } = open_checked(fmu, limits)?;
    let mut written_total: u64 = 0;
    let mut files = Vec::new();
    for (index, name, relative, is_dir) in plan {
        let target = dest.join(&relative);
        if is_dir || relative.as_os_str().is_empty() {
            fs::create_dir_all(&target).map_err(|e| Error::io(&target, e))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
        }
        let mut member = archive.by_index(index).map_err(|source| Error::Extract {
            fmu: fmu.to_owned(),
            member: name.clone(),
            source,
        })?;
        let mut out = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
            .map_err(|e| {
                if e.kind() == io::ErrorKind::AlreadyExists {
                    Error::UnsafeMember {
                        fmu: fmu.to_owned(),
                        member: name.clone(),
                        reason: "a member with this name was already extracted",
                    }
                } else {
                    Error::io(&target, e)
                }
            })?;
        // Copy at most one byte more than allowed, to detect a lying size header.
        let budget = limits
            .max_member_bytes
            .min(limits.max_total_bytes - written_total.min(limits.max_total_bytes));
        let copied = copy_within(fmu, &name, &mut member, &mut out, budget)?;
        out.flush().map_err(|e| Error::io(&target, e))?;
        written_total += copied;
        files.push(relative);
    }
    Ok((files, warnings))
}

/// Reads one member of a checked archive into memory, within the member and total
/// limits (a member that holds more than its header declares is refused too). `None`:
/// no member of that name.
pub(crate) fn read_member(
    fmu: &Path,
    checked: &mut CheckedArchive,
    wanted: &str,
    limits: &Limits,
) -> Result<Option<Vec<u8>>> {
    let Some(&(index, ref name, _, false)) = checked
        .members
        .iter()
        .find(|(_, _, relative, is_dir)| !is_dir && relative == Path::new(wanted))
    else {
        return Ok(None);
    };
    let name = name.clone();
    let mut member = checked
        .archive
        .by_index(index)
        .map_err(|source| Error::Extract {
            fmu: fmu.to_owned(),
            member: name.clone(),
            source,
        })?;
    let budget = limits.max_member_bytes.min(limits.max_total_bytes);
    let mut bytes = Vec::with_capacity(member.size().min(budget) as usize);
    copy_within(fmu, &name, &mut member, &mut bytes, budget)?;
    Ok(Some(bytes))
}

/// Copies the member `name` into `out`, refusing it if it holds more than `budget`
/// bytes: at most one byte more is read, to detect a lying size header. Returns the
/// bytes copied.
fn copy_within(
    fmu: &Path,
    name: &str,
    member: &mut impl Read,
    out: &mut impl Write,
    budget: u64,
) -> Result<u64> {
    let copied = io::copy(&mut member.take(budget + 1), out).map_err(|e| Error::Extract {
        fmu: fmu.to_owned(),
        member: name.to_string(),
        source: zip::result::ZipError::Io(e),
    })?;
    if copied > budget {
        return Err(Error::TooLarge {
            fmu: fmu.to_owned(),
            what: format!("member `{name}` (more than its declared size)"),
            limit: mib(budget),
        });
    }
    Ok(copied)
}

impl CheckedArchive {
    /// The platforms the archive has binaries for: the directories under `binaries/`.
    pub(crate) fn platforms(&self) -> Vec<String> {
        let mut platforms: Vec<String> = self
            .members
            .iter()
            .filter_map(|(_, _, relative, is_dir)| {
                let mut parts = relative.components();
                let first = parts.next()?.as_os_str();
                let platform = parts.next()?.as_os_str().to_str()?;
                // A platform is a directory: a directory member, or one with members.
                (first == "binaries" && (*is_dir || parts.next().is_some()))
                    .then(|| platform.to_string())
            })
            .collect();
        platforms.sort();
        platforms.dedup();
        platforms
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_plain_relative_names() {
        assert_eq!(
            safe_relative_path("binaries/linux64/M.so"),
            Ok(PathBuf::from("binaries/linux64/M.so"))
        );
        assert_eq!(
            safe_relative_path("./modelDescription.xml"),
            Ok(PathBuf::from("modelDescription.xml"))
        );
        assert_eq!(
            safe_relative_path("documentation\\index.html"),
            Ok(PathBuf::from("documentation/index.html"))
        );
        assert_eq!(
            safe_relative_path("resources/"),
            Ok(PathBuf::from("resources"))
        );
    }

    #[test]
    fn refuses_escaping_names() {
        assert!(safe_relative_path("/etc/passwd").is_err());
        assert!(safe_relative_path("\\windows\\x").is_err());
        assert!(safe_relative_path("C:/x").is_err());
        assert!(safe_relative_path("../x").is_err());
        assert!(safe_relative_path("a/../../x").is_err());
        assert!(safe_relative_path("a\\..\\x").is_err());
        assert!(safe_relative_path("a/..").is_err());
        assert!(safe_relative_path("a\0b").is_err());
    }
}

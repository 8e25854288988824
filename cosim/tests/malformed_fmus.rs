//! Broken FMUs, built from the real ones in a temporary directory.

mod common;

use std::path::{Path, PathBuf};

use common::*;
use harness::import::{Limits, unpack};
use harness::{Error, Fmu, Simulation};

fn open_error(path: &Path) -> Error {
    match Fmu::open(path) {
        Ok(_) => panic!("{} was accepted", path.display()),
        Err(e) => {
            assert!(!e.to_string().contains('\n'), "one line: {e}");
            e
        }
    }
}

fn copy_with(
    dir: &Path,
    name: &str,
    edit: impl FnMut(&str, &[u8]) -> Member,
    extra: Vec<Extra>,
) -> PathBuf {
    let path = dir.join(name);
    rewrite_fmu(&plant(), &path, edit, extra);
    path
}

#[test]
fn the_real_fmus_open() {
    for path in [plant(), controller()] {
        let fmu = Fmu::open(&path).unwrap();
        assert!(fmu.model_description().co_simulation.is_some());
        assert!(fmu.resource_uri().starts_with("file:///"));
    }
}

#[test]
fn not_a_zip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("text.fmu");
    std::fs::write(&path, "this is not a zip archive").unwrap();
    let e = open_error(&path);
    assert!(matches!(e, Error::NotZip { .. }), "{e}");
    assert!(e.to_string().contains("not a zip archive"), "{e}");

    let e = open_error(&dir.path().join("absent.fmu"));
    assert!(matches!(e, Error::Io { .. }), "{e}");
}

#[test]
fn zip_slip_members_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let inner = dir.path().join("inner");
    std::fs::create_dir(&inner).unwrap();
    for (name, member) in [
        ("dotdot.fmu", "../../escaped.txt"),
        ("nested.fmu", "resources/../../escaped.txt"),
        ("absolute.fmu", "/cosim-escaped-by-a-test.txt"),
        ("backslash.fmu", "..\\escaped.txt"),
    ] {
        let path = copy_with(
            &inner,
            name,
            |_, _| Member::Keep,
            vec![Extra::File(member, b"gotcha".to_vec())],
        );
        let e = open_error(&path);
        match &e {
            Error::UnsafeMember { member: m, .. } => assert_eq!(m, member),
            other => panic!("{name}: expected UnsafeMember, got {other}"),
        }
        assert!(e.to_string().contains(member), "{e}");
    }
    assert!(!dir.path().join("escaped.txt").exists());
    assert!(!Path::new("/cosim-escaped-by-a-test.txt").exists());
}

#[test]
fn symbolic_links_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = copy_with(
        dir.path(),
        "link.fmu",
        |_, _| Member::Keep,
        vec![Extra::Symlink("resources/passwd", "/etc/passwd")],
    );
    let e = open_error(&path);
    assert!(matches!(e, Error::UnsafeMember { .. }), "{e}");
    assert!(e.to_string().contains("symbolic link"), "{e}");
}

#[test]
fn duplicate_members_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = copy_with(
        dir.path(),
        "dup.fmu",
        |_, _| Member::Keep,
        vec![Extra::File(
            "documentation/./index.html",
            b"second copy".to_vec(),
        )],
    );
    let e = open_error(&path);
    assert!(e.to_string().contains("already extracted"), "{e}");
}

/// The bytes of `path` with every occurrence of `from` replaced by `to` (same
/// length): a member name in its local header and in the central directory.
fn rename_member_bytes(path: &Path, from: &str, to: &str) {
    assert_eq!(from.len(), to.len());
    let bytes = std::fs::read(path).unwrap();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    let mut renamed = 0;
    while i < bytes.len() {
        if bytes[i..].starts_with(from.as_bytes()) {
            out.extend_from_slice(to.as_bytes());
            i += from.len();
            renamed += 1;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    assert_eq!(
        renamed, 2,
        "the name in the local header and the central directory"
    );
    std::fs::write(path, out).unwrap();
}

#[test]
fn a_second_model_description_member_is_refused_by_name() {
    // The zip writer refuses a duplicate name, so the second member is written under
    // a name of the same length and renamed in the bytes afterwards. Before, the
    // zip index kept the last one and `cosim info` showed its author.
    let dir = tempfile::tempdir().unwrap();
    let path = copy_with(
        dir.path(),
        "two-descriptions.fmu",
        |_, _| Member::Keep,
        vec![Extra::File(
            "modelDescription.xmX",
            b"<fmiModelDescription fmiVersion=\"2.0\" author=\"someone else\"/>".to_vec(),
        )],
    );
    rename_member_bytes(&path, "modelDescription.xmX", "modelDescription.xml");
    let e = open_error(&path);
    let text = e.to_string();
    assert!(
        text.contains("refusing member `modelDescription.xml`")
            && text.contains("more than one member of this name"),
        "{text}"
    );
    // Nothing was unpacked for it: the same error from unpack, before any write.
    let e = unpack(&path, &Limits::default()).unwrap_err().to_string();
    assert!(e.contains("more than one member"), "{e}");
}

#[test]
fn size_and_count_limits() {
    let limits = Limits {
        max_member_bytes: 64 * 1024,
        ..Limits::default()
    };
    let e = unpack(&plant(), &limits).expect_err("the .so is larger than 64 KiB");
    assert!(matches!(e, Error::TooLarge { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("binaries/linux64/InvertedPendulum.so"),
        "{e}"
    );

    let limits = Limits {
        max_members: 2,
        ..Limits::default()
    };
    let e = unpack(&plant(), &limits).expect_err("the FMU has 3 members");
    assert!(e.to_string().contains("member count"), "{e}");

    let limits = Limits {
        max_archive_bytes: 1024,
        ..Limits::default()
    };
    let e = unpack(&plant(), &limits).expect_err("the FMU is larger than 1 KiB");
    assert!(e.to_string().contains("the archive"), "{e}");
}

#[test]
fn missing_model_description() {
    let dir = tempfile::tempdir().unwrap();
    let path = copy_with(
        dir.path(),
        "noxml.fmu",
        |name, _| {
            if name == "modelDescription.xml" {
                Member::Drop
            } else {
                Member::Keep
            }
        },
        vec![],
    );
    let e = open_error(&path);
    assert!(matches!(e, Error::MissingModelDescription { .. }), "{e}");
}

#[test]
fn missing_linux64_binary() {
    let dir = tempfile::tempdir().unwrap();
    let path = copy_with(
        dir.path(),
        "nobinary.fmu",
        |name, _| {
            if name.starts_with("binaries/linux64/") {
                Member::Drop
            } else {
                Member::Keep
            }
        },
        vec![Extra::File(
            "binaries/win64/InvertedPendulum.dll",
            b"MZ".to_vec(),
        )],
    );
    let e = open_error(&path);
    assert!(matches!(e, Error::MissingBinary { .. }), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("binaries/linux64/InvertedPendulum.so"),
        "{text}"
    );
    assert!(text.contains("win64"), "{text}");
}

#[test]
fn model_exchange_only() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("me.fmu");
    with_model_description(&plant(), &path, |xml| {
        let start = xml.find("<CoSimulation").unwrap();
        let end = start + xml[start..].find("/>").unwrap() + 2;
        format!(
            "{}<ModelExchange modelIdentifier=\"InvertedPendulum\"/>{}",
            &xml[..start],
            &xml[end..]
        )
    });
    let e = open_error(&path);
    assert!(matches!(e, Error::Unsupported { .. }), "{e}");
    assert!(e.to_string().contains("Model Exchange only"), "{e}");
    // `cosim info` still describes it.
    let unpacked = unpack(&path, &Limits::default()).unwrap();
    assert!(harness::info::info_text(&unpacked).contains("Model Exchange"));
}

#[test]
fn guid_mismatch_fails_instantiation_with_the_fmus_message() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("guid.fmu");
    let guid = guid_of(&plant());
    with_model_description(&plant(), &path, |xml| {
        xml.replace(&guid, "{00000000-0000-0000-0000-000000000000}")
    });
    // Parsing and loading succeed; fmi2Instantiate returns NULL.
    let fmu = Fmu::open(&path).unwrap();
    let e = fmu
        .instantiate("plant", false)
        .expect_err("a GUID mismatch");
    assert!(matches!(e, Error::Instantiate { .. }), "{e}");
    let text = e.to_string();
    assert!(text.contains("plant: fmi2Instantiate failed"), "{text}");
    assert!(text.contains("GUID"), "{text}");

    // And through the master.
    let mut s = default_scenario();
    s.fmus.get_mut("plant").unwrap().path = path;
    let mut memory = harness::MemoryRecorder::new();
    let e = Simulation::new(&s)
        .unwrap()
        .run(&mut [&mut memory])
        .expect_err("a GUID mismatch");
    assert!(matches!(e, Error::Instantiate { .. }), "{e}");
    // The observers were started, told, and finished.
    assert!(matches!(
        memory.end.unwrap().reason,
        harness::observer::EndReason::Failed(_)
    ));
    assert!(
        memory
            .logs
            .iter()
            .any(|(_, who, m)| who == "cosim" && m.message.contains("GUID"))
    );
}

#[test]
fn truncated_model_description() {
    let dir = tempfile::tempdir().unwrap();
    for fraction in [2, 3, 10] {
        let path = dir.path().join(format!("truncated{fraction}.fmu"));
        rewrite_fmu(
            &plant(),
            &path,
            |name, bytes| {
                if name == "modelDescription.xml" {
                    Member::Replace(bytes[..bytes.len() * (fraction - 1) / fraction].to_vec())
                } else {
                    Member::Keep
                }
            },
            vec![],
        );
        let e = open_error(&path);
        assert!(matches!(e, Error::ModelDescription { .. }), "{e}");
        assert!(e.to_string().contains("modelDescription.xml"), "{e}");
    }
}

#[test]
fn wrong_fmi_version() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fmi3.fmu");
    with_model_description(&plant(), &path, |xml| {
        xml.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"")
    });
    let e = open_error(&path);
    assert!(
        e.to_string()
            .contains("fmiVersion \"3.0\" is not supported"),
        "{e}"
    );
}

#[test]
fn a_directory_given_as_the_fmu_is_named_as_one() {
    let dir = tempfile::tempdir().unwrap();
    let e = open_error(dir.path()).to_string();
    assert!(e.contains("is a directory, not an .fmu file"), "{e}");
    assert!(!e.contains("os error 22"), "{e}");
}

#[test]
fn a_binary_that_is_not_a_library_gives_the_loaders_reason() {
    let dir = tempfile::tempdir().unwrap();
    let path = copy_with(
        dir.path(),
        "text.fmu",
        |name, _| {
            if name.ends_with(".so") {
                Member::Replace(b"this is not a shared library\n".to_vec())
            } else {
                Member::Keep
            }
        },
        Vec::new(),
    );
    let e = open_error(&path).to_string();
    // dlerror()'s own text follows libloading's "dlopen failed".
    assert!(e.contains("dlopen failed: "), "{e}");
    assert!(
        e.contains("invalid ELF header") || e.contains("file too short"),
        "{e}"
    );
}

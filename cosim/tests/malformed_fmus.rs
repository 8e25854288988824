//! Broken FMUs, built from the real ones in a temporary directory.

mod common;

use std::path::{Path, PathBuf};

use common::*;
use fmi_import::{Error, Limits, OpenOptions, unpack};
use harness::{Fmu, Simulation};

/// Opening options with these archive limits.
fn with(limits: Limits) -> OpenOptions {
    OpenOptions {
        limits,
        ..OpenOptions::default()
    }
}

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
    assert!(
        e.to_string().contains("another member has the same path"),
        "{e}"
    );
    // `cosim info` reads the archive without extracting it, and refuses it alike.
    let e = fmi_import::info::info_of(&path, &Limits::default()).unwrap_err();
    assert!(
        e.to_string().contains("another member has the same path"),
        "{e}"
    );
}

/// A copy of the plant without its `modelDescription.xml`, as `dir/name`.
fn without_model_description(dir: &Path, name: &str) -> PathBuf {
    copy_with(
        dir,
        name,
        |member, _| {
            if member == "modelDescription.xml" {
                Member::Drop
            } else {
                Member::Keep
            }
        },
        vec![],
    )
}

#[test]
fn info_reads_the_archive_as_unpacking_does() {
    // The same description and platforms, without extracting anything.
    for fmu in [plant(), controller()] {
        let unpacked = unpack(&fmu, &OpenOptions::default()).unwrap();
        let (md, platforms) = harness::import::inspect(&fmu, &Limits::default()).unwrap();
        assert_eq!(platforms, unpacked.platforms());
        assert_eq!(platforms, ["linux64"]);
        assert_eq!(
            fmi_import::info::describe(&md, &platforms),
            fmi_import::info::info_text(&unpacked)
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let no_description = without_model_description(dir.path(), "none.fmu");
    let e = fmi_import::info::info_of(&no_description, &Limits::default()).unwrap_err();
    assert!(e.to_string().contains("modelDescription.xml"), "{e}");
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
    let e = unpack(&path, &OpenOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("more than one member"), "{e}");
}

#[test]
fn size_and_count_limits() {
    let limits = Limits {
        max_member_bytes: 64 * 1024,
        ..Limits::default()
    };
    let e = unpack(&plant(), &with(limits)).expect_err("the .so is larger than 64 KiB");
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
    let e = unpack(&plant(), &with(limits)).expect_err("the FMU has 3 members");
    assert!(e.to_string().contains("member count"), "{e}");

    let limits = Limits {
        max_archive_bytes: 1024,
        ..Limits::default()
    };
    let e = unpack(&plant(), &with(limits)).expect_err("the FMU is larger than 1 KiB");
    assert!(e.to_string().contains("the archive"), "{e}");
}

#[test]
fn missing_model_description() {
    let dir = tempfile::tempdir().unwrap();
    let path = without_model_description(dir.path(), "noxml.fmu");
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
fn model_exchange_only_loads_and_runs_as_model_exchange() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("me.fmu");
    with_model_description(&plant(), &path, |xml| {
        let start = xml.find("<CoSimulation").unwrap();
        let end = start + xml[start..].find("/>").unwrap() + 2;
        let stripped = format!("{}{}", &xml[..start], &xml[end..]);
        assert!(stripped.contains("<ModelExchange"));
        stripped
    });
    let fmu = Fmu::open(&path).unwrap();
    assert!(fmu.model_description().co_simulation.is_none());
    let e = fmu
        .instantiate("plant", harness::import::Interface::CoSimulation, false)
        .expect_err("no Co-Simulation");
    assert!(
        e.to_string()
            .contains("the FMU does not declare Co-Simulation (no <CoSimulation> element)"),
        "{e}"
    );
    // In the default scenario it runs as Model Exchange without being told, every
    // point of it.
    let mut s = default_scenario();
    s.fmus.get_mut("plant").unwrap().path = path.clone();
    let mut memory = harness::MemoryRecorder::new();
    let mut simulation = Simulation::new(&s).unwrap();
    let end = simulation.run(&mut [&mut memory]).unwrap();
    assert_eq!(end.reason, harness::observer::EndReason::Completed);
    assert_eq!(memory.times_ns.len(), 501);
    let stats = simulation.solver_stats();
    assert_eq!(stats.len(), 1);
    assert!(
        stats[0].0 == "plant" && stats[0].1.steps >= 500,
        "{stats:?}"
    );
    // `cosim info` still describes it.
    let unpacked = unpack(&path, &OpenOptions::default()).unwrap();
    assert!(fmi_import::info::info_text(&unpacked).contains("Model Exchange"));
}

#[test]
fn model_exchange_of_another_binary_is_refused_before_anything_runs() {
    // Loaded with its Co-Simulation binary, the FMU cannot make a Model Exchange
    // instance of another one: the scenario check says so, and the run writes nothing.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two.fmu");
    with_model_description(&plant(), &path, |xml| {
        xml.replace(
            "<ModelExchange modelIdentifier=\"InvertedPendulum\"",
            "<ModelExchange modelIdentifier=\"InvertedPendulumME\"",
        )
    });
    let out = dir.path().join("never.mcap");
    let o = cosim_without_fmus(&[
        "run",
        arg(&path),
        "--interface",
        "model-exchange",
        "--out",
        arg(&out),
    ]);
    let err = one_line_error(&o);
    assert!(
        err.contains(
            "fmus.InvertedPendulum.interface: the Model Exchange binary `InvertedPendulumME` of \
             InvertedPendulum differs from its Co-Simulation one `InvertedPendulum`; only FMUs \
             with one binary for both run as Model Exchange"
        ),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written");
    // As Co-Simulation, its default, it runs.
    ok(&cosim_without_fmus(&[
        "run",
        arg(&path),
        "--out",
        arg(&out),
    ]));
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
        .instantiate("plant", harness::import::Interface::CoSimulation, false)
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
    assert!(
        matches!(e, harness::Error::Import(Error::Instantiate { .. })),
        "{e}"
    );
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
        xml.replace("fmiVersion=\"2.0\"", "fmiVersion=\"4.0\"")
    });
    let e = open_error(&path);
    assert!(
        e.to_string()
            .contains("fmiVersion \"4.0\" is not supported (this master imports FMI 2.0 and 3.0)"),
        "{e}"
    );
    // An FMI 2.0 description relabelled 3.0 is read as FMI 3.0, and fails as one.
    with_model_description(&plant(), &path, |xml| {
        xml.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"")
    });
    let e = open_error(&path).to_string();
    assert!(
        e.contains("lacks the required attribute `instantiationToken`"),
        "{e}"
    );
}

/// The FMI 3.0 Reference FMU with a variable of every type.
fn feedthrough3() -> PathBuf {
    let path = reference_fmu("fmi3", "Feedthrough");
    assert!(path.is_file(), "{} is missing", path.display());
    path
}

#[test]
fn malformed_fmi3_descriptions_name_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let float64_input = r#"<Float64 name="Float64_continuous_input" valueReference="7" causality="input" start="0" initial="exact"/>"#;
    let cases: [(&str, &str, String, &str); 12] = [
        (
            "bad dimension reference",
            float64_input,
            float64_input.replace("/>", "><Dimension valueReference=\"999\"/></Float64>"),
            "a <Dimension> of `Float64_continuous_input` refers to valueReference 999, which no variable has",
        ),
        (
            "dimension sized by a float",
            float64_input,
            float64_input.replace("/>", "><Dimension valueReference=\"5\"/></Float64>"),
            "refers to `Float64_fixed_parameter`, which is not a scalar integer structural parameter or constant",
        ),
        (
            "unknown type element",
            r#"<Int8 name="Int8_input""#,
            r#"<Int9 name="Int8_input""#.to_string(),
            "<ModelVariables> has an unknown element <Int9> (an FMI 3.0 variable is one of Float32, Float64",
        ),
        (
            "Int8 start out of range",
            r#"<Int8 name="Int8_input" valueReference="11" causality="input" start="0"/>"#,
            r#"<Int8 name="Int8_input" valueReference="11" causality="input" start="128"/>"#
                .to_string(),
            "variable `Int8_input`: start=\"128\" is not a valid Int8 (-128 to 127)",
        ),
        (
            "UInt64 start negative",
            r#"<UInt64 name="UInt64_input" valueReference="25" causality="input" start="0"/>"#,
            r#"<UInt64 name="UInt64_input" valueReference="25" causality="input" start="-1"/>"#
                .to_string(),
            "start=\"-1\" is not a valid UInt64 (0 to 18446744073709551615)",
        ),
        (
            "Binary start not hex",
            r#"<Start value="666f6f"/>"#,
            r#"<Start value="66f"/>"#.to_string(),
            "variable `Binary_input`: start=\"66f\" is not a valid Binary (hexadecimal bytes)",
        ),
        (
            "missing token",
            r#"instantiationToken="{37B954F1-CC86-4D8F-B97F-C7C36F6670D2}""#,
            String::new(),
            "<fmiModelDescription> lacks the required attribute `instantiationToken`",
        ),
        (
            "duplicate value reference",
            r#"<Int8 name="Int8_output" valueReference="12""#,
            r#"<Int8 name="Int8_output" valueReference="11""#.to_string(),
            "the valueReference 11 of `Int8_output` is used by another variable too",
        ),
        (
            "output of no variable",
            r#"<Output valueReference="2" dependencies="1""#,
            r#"<Output valueReference="200" dependencies="1""#.to_string(),
            "<ModelStructure> entry refers to valueReference 200",
        ),
        (
            "continuous integer",
            r#"<Int16 name="Int16_input" valueReference="15" causality="input""#,
            r#"<Int16 name="Int16_input" valueReference="15" causality="input" variability="continuous""#
                .to_string(),
            "variable `Int16_input` is an Int16 and cannot be continuous",
        ),
        (
            "bad causality",
            r#"<Int16 name="Int16_input" valueReference="15" causality="input""#,
            r#"<Int16 name="Int16_input" valueReference="15" causality="inptu""#.to_string(),
            "causality=\"inptu\" is not an FMI 3.0 causality",
        ),
        (
            "scalar with two start values",
            r#"<Start value="Set me!"/>"#,
            r#"<Start value="a"/><Start value="b"/>"#.to_string(),
            "the scalar `String_input` has 2 start values",
        ),
    ];
    for (what, from, to, expected) in cases {
        let path = dir.path().join(format!("{}.fmu", what.replace(' ', "_")));
        with_model_description(&feedthrough3(), &path, |xml| {
            assert!(xml.contains(from), "{what}: `{from}` not in the XML");
            xml.replacen(from, &to, 1)
        });
        let e = open_error(&path);
        assert!(matches!(e, Error::ModelDescription { .. }), "{what}: {e}");
        let text = e.to_string();
        assert!(text.contains(expected), "{what}: {text}");
        // Errors found while reading an element name its line.
        if !what.contains("reference") && !what.contains("dimension") {
            assert!(text.contains(": line "), "{what}: no line number in {text}");
        }
    }
    // Truncated at any point: an error, never a panic.
    let xml = {
        let fmu = harness::import::unpack(&feedthrough3(), &OpenOptions::default()).unwrap();
        std::fs::read_to_string(fmu.directory().join("modelDescription.xml")).unwrap()
    };
    for cut in (0..xml.len()).step_by(97) {
        let result = harness::ModelDescription::parse(Path::new("cut.fmu"), &xml[..cut]);
        assert!(result.is_err(), "accepted when cut at byte {cut}");
    }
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

/// A copy of the plant with two members named `extra/notes.txt`, holding `first` and
/// `second`, written with data descriptors (flag bit 3, as a streaming writer does)
/// or without. The zip writer refuses a repeated name, so the second is written as
/// `extra/notes.txX` and renamed in the bytes.
fn with_two_notes(dir: &Path, name: &str, first: &[u8], second: &[u8], streamed: bool) -> PathBuf {
    use std::io::{Read, Write};
    let path = dir.join(name);
    let mut archive = zip::ZipArchive::new(std::fs::File::open(plant()).unwrap()).unwrap();
    let file = std::fs::File::create(&path).unwrap();
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut add = |out: &mut dyn FnMut(&str, &[u8])| {
        for i in 0..archive.len() {
            let mut member = archive.by_index(i).unwrap();
            if member.is_dir() {
                continue;
            }
            let member_name = member.name().unwrap().to_string();
            let mut bytes = Vec::new();
            member.read_to_end(&mut bytes).unwrap();
            out(&member_name, &bytes);
        }
        out("extra/notes.txt", first);
        out("extra/notes.txX", second);
    };
    if streamed {
        let mut zip = zip::ZipWriter::new_stream(file);
        add(&mut |n, b| {
            zip.start_file(n, options).unwrap();
            zip.write_all(b).unwrap();
        });
        zip.finish().unwrap();
    } else {
        let mut zip = zip::ZipWriter::new(file);
        add(&mut |n, b| {
            zip.start_file(n, options).unwrap();
            zip.write_all(b).unwrap();
        });
        zip.finish().unwrap();
    }
    rename_member_bytes(&path, "extra/notes.txX", "extra/notes.txt");
    path
}

#[test]
fn a_member_stored_twice_with_the_same_bytes_is_accepted_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    for streamed in [false, true] {
        let name = format!("twice-{streamed}.fmu");
        let path = with_two_notes(dir.path(), &name, b"the same", b"the same", streamed);
        let flags = std::fs::read(&path).unwrap()[6];
        assert_eq!(flags & 8 != 0, streamed, "data descriptors as asked");
        let fmu = Fmu::open(&path).unwrap();
        assert_eq!(
            fmu.warnings(),
            [
                "the archive holds member `extra/notes.txt` 2 times, with the same bytes; one copy is used"
            ]
        );
        // `cosim info` says so on stderr and lists the model; a run warns and runs.
        let o = cosim(&["info", arg(&path)]);
        assert!(ok(&o).contains("InvertedPendulum"));
        assert!(
            stderr(&o).contains("member `extra/notes.txt` 2 times"),
            "{}",
            stderr(&o)
        );
        let scenario = dir.path().join("s.toml");
        std::fs::write(
            &scenario,
            format!(
                "step = 0.02\nstop_time = 0.1\n[fmus.plant]\npath = {:?}\nstart = {{ u = 0.0 }}\n",
                arg(&path)
            ),
        )
        .unwrap();
        let out = dir.path().join("twice.mcap");
        let o = cosim(&["run", arg(&scenario), "--out", arg(&out)]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("warning: plant [cosim] at t = 0 s:")
                && stderr(&o).contains("extra/notes.txt"),
            "{}",
            stderr(&o)
        );
    }
}

#[test]
fn a_member_stored_twice_with_different_bytes_is_refused_by_its_real_name() {
    let dir = tempfile::tempdir().unwrap();
    for streamed in [false, true] {
        let name = format!("differ-{streamed}.fmu");
        let path = with_two_notes(dir.path(), &name, b"one text", b"another!", streamed);
        let e = open_error(&path).to_string();
        assert!(
            e.contains("refusing member `extra/notes.txt`")
                && e.contains("more than one member of this name, with different contents"),
            "{e}"
        );
        let e = fmi_import::info::info_of(&path, &Limits::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("`extra/notes.txt`"), "{e}");
    }
}

//! Shared helpers for the integration tests: locating the real FMUs, building
//! broken copies of them, and reading MCAP files back with the `mcap` crate.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use harness::Scenario;

/// The workspace root (`cosim/..`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("cosim/ has a parent")
        .to_owned()
}

/// `<workspace>/target/fmu/<name>.fmu` (`fmi3/<name>` for an FMI 3.0 build), which
/// must exist.
pub fn fmu(name: &str) -> PathBuf {
    existing(
        workspace_root()
            .join("target/fmu")
            .join(format!("{name}.fmu")),
        "run `cargo xtask fmus` in the workspace root first",
    )
}

/// `../shared/reference-fmus`, the Modelica Reference FMUs beside the workspace.
pub fn reference_dir() -> PathBuf {
    existing(
        workspace_root().join("../shared/reference-fmus"),
        "the Reference FMUs belong beside the workspace",
    )
}

/// The Reference FMU `model` of `standard` (`fmi2` or `fmi3`), which must exist.
pub fn reference_fmu(standard: &str, model: &str) -> PathBuf {
    existing(
        reference_dir().join(standard).join(format!("{model}.fmu")),
        "the Reference FMUs belong beside the workspace",
    )
}

/// `path`, after asserting that it exists (`what_to_do` says how to get it).
fn existing(path: PathBuf, what_to_do: &str) -> PathBuf {
    assert!(path.exists(), "{} is missing: {what_to_do}", path.display());
    path
}

/// The plant FMU.
pub fn plant() -> PathBuf {
    fmu("InvertedPendulum")
}

/// The controller FMU.
pub fn controller() -> PathBuf {
    fmu("NonlinearController")
}

/// The built-in scenario, with paths resolved against the workspace root (tests run
/// in `cosim/`).
pub fn default_scenario() -> Scenario {
    plant();
    controller();
    an_choi::scenario::builtin_in(&workspace_root())
}

/// The built-in scenario's text (`scenarios/default.toml`) with its paths relative to
/// the workspace root, where [`scenario`] resolves them, and each `(from, to)` of
/// `edits` replaced (each must occur).
pub fn default_toml(edits: &[(&str, &str)]) -> String {
    let mut text = an_choi::scenario::DEFAULT_TOML.replace("\"../target/", "\"target/");
    for (from, to) in edits {
        assert!(text.contains(from), "the built-in scenario has no `{from}`");
        text = text.replace(from, to);
    }
    text
}

/// A scenario from TOML text, with paths relative to the workspace root.
pub fn scenario(text: &str) -> Scenario {
    plant();
    controller();
    Scenario::from_toml_str(text, &workspace_root(), Path::new("test.toml")).expect("valid TOML")
}

/// What to do with one member when copying an FMU.
pub enum Member {
    Keep,
    Drop,
    Replace(Vec<u8>),
}

/// Extra members to add to a copied FMU.
pub enum Extra {
    File(&'static str, Vec<u8>),
    Symlink(&'static str, &'static str),
}

/// Copies the FMU at `src` to `dst`, letting `edit` keep, drop or replace each member
/// (by name), then appends `extra` members.
pub fn rewrite_fmu(
    src: &Path,
    dst: &Path,
    mut edit: impl FnMut(&str, &[u8]) -> Member,
    extra: Vec<Extra>,
) {
    let mut archive = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut out = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for i in 0..archive.len() {
        let mut member = archive.by_index(i).unwrap();
        let name = member.name().unwrap().to_string();
        if member.is_dir() {
            out.add_directory(name, options).unwrap();
            continue;
        }
        let mut bytes = Vec::new();
        member.read_to_end(&mut bytes).unwrap();
        drop(member);
        match edit(&name, &bytes) {
            // Copied without recompressing, which is slow in debug builds.
            Member::Keep => out.raw_copy_file(archive.by_index_raw(i).unwrap()).unwrap(),
            Member::Drop => {}
            Member::Replace(b) => {
                out.start_file(name, options).unwrap();
                out.write_all(&b).unwrap();
            }
        }
    }
    for e in extra {
        match e {
            Extra::File(name, bytes) => {
                out.start_file(name, options).unwrap();
                out.write_all(&bytes).unwrap();
            }
            Extra::Symlink(name, target) => out.add_symlink(name, target, options).unwrap(),
        }
    }
    out.finish().unwrap();
}

/// Copies an FMU with its `modelDescription.xml` edited as text.
pub fn with_model_description(src: &Path, dst: &Path, edit: impl Fn(&str) -> String) {
    rewrite_fmu(
        src,
        dst,
        |name, bytes| {
            if name == "modelDescription.xml" {
                let text = std::str::from_utf8(bytes).unwrap();
                let edited = edit(text);
                assert_ne!(edited, text, "the edit changed nothing");
                Member::Replace(edited.into_bytes())
            } else {
                Member::Keep
            }
        },
        vec![],
    );
}

/// One message read back from an MCAP file.
#[derive(Debug, Clone)]
pub struct Message {
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub json: serde_json::Value,
}

/// An MCAP file read back with the `mcap` crate.
#[derive(Debug, Default)]
pub struct McapContents {
    /// Messages by topic, in file order.
    pub topics: BTreeMap<String, Vec<Message>>,
    /// Per topic: (message encoding, schema name, schema encoding, schema data).
    pub channels: BTreeMap<String, (String, String, String, String)>,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Compression of each chunk.
    pub chunk_compression: Vec<String>,
}

/// Reads every message, the channels, metadata and chunk indexes of an MCAP file.
pub fn read_mcap(path: &Path) -> McapContents {
    let bytes = std::fs::read(path).unwrap();
    let mut contents = McapContents::default();
    for message in mcap::MessageStream::new(&bytes).expect("MCAP header") {
        let message = message.expect("a readable message");
        let topic = message.channel.topic.clone();
        let schema = message
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        contents.channels.entry(topic.clone()).or_insert_with(|| {
            (
                message.channel.message_encoding.clone(),
                schema.name.clone(),
                schema.encoding.clone(),
                String::from_utf8(schema.data.to_vec()).unwrap(),
            )
        });
        contents.topics.entry(topic).or_default().push(Message {
            sequence: message.sequence,
            log_time: message.log_time,
            publish_time: message.publish_time,
            json: serde_json::from_slice(&message.data).expect("JSON message"),
        });
    }
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().expect("schema");
        contents
            .channels
            .entry(channel.topic.clone())
            .or_insert_with(|| {
                (
                    channel.message_encoding.clone(),
                    schema.name.clone(),
                    schema.encoding.clone(),
                    String::from_utf8(schema.data.to_vec()).unwrap(),
                )
            });
    }
    for index in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, index).unwrap();
        contents.metadata.insert(m.name, m.metadata);
    }
    contents.chunk_compression = summary
        .chunk_indexes
        .iter()
        .map(|c| c.compression.clone())
        .collect();
    contents
}

/// The GUID attribute of an FMU's modelDescription.xml.
pub fn guid_of(fmu: &Path) -> String {
    let fmu = harness::import::unpack(fmu, &Default::default()).unwrap();
    fmu.model_description().guid.clone()
}

/// Runs the `cosim` binary with `args` in the workspace root, where the built-in
/// scenario finds `target/fmu/*.fmu`, after checking that the FMUs are there.
pub fn cosim(args: &[&str]) -> Output {
    plant();
    controller();
    cosim_without_fmus(args)
}

/// Runs the `cosim` binary with `args` in the workspace root (for commands that
/// need no FMU).
pub fn cosim_without_fmus(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .current_dir(workspace_root())
        .output()
        .expect("cosim runs")
}

/// A command's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A command's standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The standard output of a command that must have succeeded.
pub fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", stderr(o));
    stdout(o)
}

/// The standard error of a command that must have failed with exit code 1 and one
/// line starting `error: `.
pub fn one_line_error(o: &Output) -> String {
    assert_eq!(o.status.code(), Some(1), "stderr: {}", stderr(o));
    let err = stderr(o);
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    err
}

/// A path as a command-line argument.
pub fn arg(p: &Path) -> &str {
    p.to_str().expect("test paths are UTF-8")
}

/// Waits (at most a minute) until `ready` holds.
pub fn wait_for(what: &str, mut ready: impl FnMut() -> bool) {
    let started = Instant::now();
    while !ready() {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The entries of `dir` whose names start with `prefix`.
pub fn entries(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .map(|e| e.path())
        .collect()
}

/// A C fixture under `tests/fixtures/`: its folder, its C source and its
/// modelDescription.xml there, the modelIdentifier that names the binary, and the
/// standard's platform folder for it (`linux64` or `x86_64-linux`).
pub struct CFixture {
    pub folder: &'static str,
    pub source: &'static str,
    pub model_description: &'static str,
    pub identifier: &'static str,
    pub platform: &'static str,
}

/// Compiles a C fixture against the standard's headers (warnings are errors) and
/// packages it as `dir/<fmu_name>` with its modelDescription.xml passed through `edit`;
/// returns the `.fmu` path.
pub fn c_fixture_fmu(
    dir: &Path,
    fixture: &CFixture,
    fmu_name: &str,
    edit: impl Fn(&str) -> String,
) -> PathBuf {
    let folder = workspace_root()
        .join("cosim/tests/fixtures")
        .join(fixture.folder);
    let include = workspace_root().join("../shared/reference-fmus/include");
    let so = dir.join(format!("{fmu_name}.so"));
    let cc = std::env::var_os("CC").unwrap_or_else(|| "cc".into());
    let out = Command::new(&cc)
        .args([
            "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", "-O1", "-I",
        ])
        .arg(&include)
        .arg("-o")
        .arg(&so)
        .arg(folder.join(fixture.source))
        .arg("-lm")
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler {cc:?}: {e}"));
    assert!(
        out.status.success(),
        "compiling the fixture failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let xml = std::fs::read_to_string(folder.join(fixture.model_description)).unwrap();
    let fmu = dir.join(fmu_name);
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    zip.start_file("modelDescription.xml", options).unwrap();
    zip.write_all(edit(&xml).as_bytes()).unwrap();
    zip.start_file(
        format!("binaries/{}/{}.so", fixture.platform, fixture.identifier),
        options,
    )
    .unwrap();
    std::io::copy(&mut std::fs::File::open(so).unwrap(), &mut zip).unwrap();
    zip.finish().unwrap();
    fmu
}

/// `tests/fixtures/array_gain`: an FMI 3.0 Co-Simulation FMU with arrays.
pub const ARRAY_GAIN: CFixture = CFixture {
    folder: "array_gain",
    source: "ArrayGain.c",
    model_description: "modelDescription.xml",
    identifier: "ArrayGain",
    platform: "x86_64-linux",
};

/// Compiles the C fixture `tests/fixtures/array_gain` (an FMI 3.0 FMU with arrays)
/// against the standard's headers and packages it into `dir` with its
/// modelDescription.xml passed through `edit`; returns the `.fmu` path.
pub fn array_gain_fmu(dir: &Path, edit: impl Fn(&str) -> String) -> PathBuf {
    c_fixture_fmu(dir, &ARRAY_GAIN, "ArrayGain.fmu", edit)
}

/// `tests/fixtures/me_faults` in FMI 2.0: a Model Exchange FMU whose `mode` parameter
/// selects a fault from the time `t_fault` on (see its `model.h`).
pub const ME_FAULTS_FMI2: CFixture = CFixture {
    folder: "me_faults",
    source: "fmi2.c",
    model_description: "fmi2.xml",
    identifier: "MeFaults",
    platform: "linux64",
};

/// The same in FMI 3.0.
pub const ME_FAULTS_FMI3: CFixture = CFixture {
    folder: "me_faults",
    source: "fmi3.c",
    model_description: "fmi3.xml",
    identifier: "MeFaults",
    platform: "x86_64-linux",
};

//! Output that survives signals, races and a closed stdout: `cosim run` stopped by
//! SIGTERM or SIGHUP (or while loading), killed by SIGKILL, piped into `head -0`,
//! run twice at once on the same `--out`, or given the same file twice; and `cosim
//! info`, whose long listing is streamed, read only in part.

mod common;

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

use common::*;

/// `cosim run ARGS` as a child, its output captured.
fn spawn(args: &[&str]) -> Child {
    plant();
    controller();
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .current_dir(workspace_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cosim starts")
}

fn send(child: &Child, signal: &str) {
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

fn unpacked_by(pid: u32) -> Vec<PathBuf> {
    entries(&std::env::temp_dir(), &format!("cosim-fmu-{pid}-"))
}

/// A long run, stopped by `signal` once it has started writing: the exit status is
/// 128 + the signal, the MCAP is finished (indexed, with its summary) and in place,
/// and nothing unpacked is left.
fn stopped_by(signal: &str, code: i32) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("long.mcap");
    let child = spawn(&["run", "--stop-time", "100000", "--out", arg(&out)]);
    let pid = child.id();
    wait_for("the partial MCAP file", || {
        !entries(dir.path(), ".long.mcap.").is_empty()
    });
    send(&child, signal);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(code), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("interrupted by SIG{signal}: stopped after t = ")),
        "{}",
        stderr(&o)
    );
    let mcap = read_mcap(&out);
    let points = mcap.topics["/plant"].len();
    assert!(points > 0, "no points");
    assert!(
        stdout(&o).contains(&format!("points:        {points} ")),
        "{}",
        stdout(&o)
    );
    assert!(
        entries(dir.path(), ".long.mcap.").is_empty(),
        "partial file left"
    );
    assert!(unpacked_by(pid).is_empty(), "{:?}", unpacked_by(pid));
}

#[test]
fn sigterm_finishes_the_file_and_exits_143() {
    stopped_by("TERM", 143);
}

#[test]
fn sighup_finishes_the_file_and_exits_129() {
    stopped_by("HUP", 129);
}

#[test]
fn a_signal_while_loading_removes_what_was_unpacked() {
    // The second FMU carries 400 MB of zeros (compressed to a few hundred kB): the
    // signal arrives while the first FMU is unpacked and the second still unpacks.
    let dir = tempfile::tempdir().unwrap();
    let heavy = dir.path().join("heavy.fmu");
    let zeros = || vec![0u8; 200 << 20];
    rewrite_fmu(
        &controller(),
        &heavy,
        |_, _| Member::Keep,
        vec![
            Extra::File("resources/zeros-0.bin", zeros()),
            Extra::File("resources/zeros-1.bin", zeros()),
        ],
    );
    let scenario = dir.path().join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "step = 0.02\nstop_time = 1\n[fmus.a]\npath = {:?}\n[fmus.b]\npath = {:?}\n",
            arg(&controller()),
            arg(&heavy)
        ),
    )
    .unwrap();
    let out = dir.path().join("never.mcap");
    let child = spawn(&["run", arg(&scenario), "--out", arg(&out)]);
    let pid = child.id();
    wait_for("the first FMU unpacked", || !unpacked_by(pid).is_empty());
    send(&child, "TERM");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("interrupted by SIGTERM while loading the FMUs"),
        "{}",
        stderr(&o)
    );
    assert!(unpacked_by(pid).is_empty(), "{:?}", unpacked_by(pid));
    assert!(!out.exists());
}

#[test]
fn after_sigkill_the_named_output_keeps_its_content_and_the_next_run_clears_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("kept.mcap");
    std::fs::write(&out, b"the previous result").unwrap();
    let mut child = spawn(&["run", "--stop-time", "100000", "--out", arg(&out)]);
    let pid = child.id();
    wait_for("the partial MCAP file", || {
        !entries(dir.path(), ".kept.mcap.").is_empty()
    });
    send(&child, "KILL");
    child.wait().unwrap();
    assert_eq!(std::fs::read(&out).unwrap(), b"the previous result");
    let partial = entries(dir.path(), ".kept.mcap.");
    assert_eq!(partial.len(), 1);
    assert!(
        partial[0]
            .to_string_lossy()
            .ends_with(&format!(".{pid}.cosim-partial")),
        "{partial:?}"
    );
    assert_eq!(unpacked_by(pid).len(), 2, "the killed run's FMUs are left");
    // A later run (here a short one writing beside it) removes what the dead one left.
    let o = cosim(&["run", "--stop-time", "0.1", "--out", arg(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(entries(dir.path(), ".kept.mcap.").is_empty());
    assert!(unpacked_by(pid).is_empty(), "{:?}", unpacked_by(pid));
    assert_eq!(read_mcap(&out).topics["/plant"].len(), 6);
}

#[test]
fn a_closed_stdout_ends_quietly_with_the_runs_own_exit_status() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("piped.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["run", "--stop-time", "2", "--out", arg(&out)])
        .current_dir(workspace_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // `| head -0`: the reading end is closed before anything is printed.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    assert_eq!(read_mcap(&out).topics["/plant"].len(), 101);
}

#[test]
fn concurrent_runs_on_one_output_leave_one_whole_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shared.mcap");
    let children: Vec<Child> = ["0.5", "1.0", "0.7"]
        .iter()
        .map(|theta0| {
            let set = format!("plant.theta0={theta0}");
            spawn(&["run", "--set", &set, "--out", arg(&out)])
        })
        .collect();
    for child in children {
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // Whichever finished last, its file is whole: indexed, summary and all points.
    let mcap = read_mcap(&out);
    assert_eq!(mcap.topics["/plant"].len(), 501);
    assert!(entries(dir.path(), ".shared.mcap.").is_empty());
}

#[test]
fn out_and_csv_naming_one_file_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mcap");
    let same = dir.path().join(".").join("x.mcap");
    let o = cosim(&["run", "--out", arg(&out), "--csv", arg(&same)]);
    let err = one_line_error(&o);
    assert!(err.contains("is the same file as --out"), "{err}");
    assert!(!out.exists());
}

#[test]
fn an_output_under_a_regular_file_names_that_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-dir");
    std::fs::write(&file, "x").unwrap();
    let out = file.join("sub").join("run.mcap");
    let err = one_line_error(&cosim(&["run", "--out", arg(&out)]));
    assert!(
        err.contains(&format!("{} exists and is not a directory", file.display())),
        "{err}"
    );
}

/// The controller with `n` extra local variables: an `info` listing far longer than
/// one piece of output.
fn large_controller(dir: &std::path::Path, n: usize) -> PathBuf {
    let fmu = dir.join("Large.fmu");
    with_model_description(&controller(), &fmu, |xml| {
        let extra: String = (0..n)
            .map(|i| {
                format!(
                    "<ScalarVariable name=\"extra_{i}\" valueReference=\"{}\" causality=\"local\"><Real/></ScalarVariable>\n",
                    100_000 + i
                )
            })
            .collect();
        xml.replacen("</ModelVariables>", &format!("{extra}</ModelVariables>"), 1)
    });
    fmu
}

#[test]
fn info_streams_the_same_text_as_the_library_and_a_closed_stdout_ends_it_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = large_controller(dir.path(), 20_000);
    // Whole: what the library formats, byte for byte.
    let o = cosim(&["info", arg(&fmu)]);
    let expected = fmi_import::info::info_of(&fmu, &harness::import::Limits::default()).unwrap();
    assert!(expected.len() > 500_000, "{} bytes", expected.len());
    assert_eq!(ok(&o), expected);
    // `| head -c 100`: the reader goes away after the first bytes.
    let mut child = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["info", arg(&fmu)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 100];
    std::io::Read::read_exact(child.stdout.as_mut().unwrap(), &mut first).unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    assert_eq!(&first[..], &expected.as_bytes()[..100]);
}

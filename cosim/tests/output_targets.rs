//! Outputs that never destroy what they should not, inputs that are not files, and
//! sizes that never abort: devices, FIFOs and symbolic links as outputs; an output
//! that is also an input; a run that fails before its first point; FIFOs, devices and
//! directories as inputs; arrays and grids too large to hold; and the small rules of
//! the command line (help, `--shard 0/0`, long numbers, Boolean text, the progress
//! bar's first frame).

mod common;

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::*;

fn mknod_null(path: &Path) {
    // The numbers of /dev/null: a character device that swallows what it is given.
    let status = Command::new("mknod")
        .arg(path)
        .args(["c", "1", "3"])
        .status()
        .unwrap();
    assert!(status.success(), "mknod {}", path.display());
}

fn mkfifo(path: &Path) {
    assert!(Command::new("mkfifo").arg(path).status().unwrap().success());
}

fn is_char_device(path: &Path) -> bool {
    std::fs::symlink_metadata(path)
        .unwrap()
        .file_type()
        .is_char_device()
}

fn is_symlink(path: &Path) -> bool {
    std::fs::symlink_metadata(path)
        .unwrap()
        .file_type()
        .is_symlink()
}

/// `cosim ARGS` as a child; waits at most `limit`, killing it after that.
fn cosim_within(args: &[&str], limit: Duration) -> Output {
    plant();
    controller();
    let mut child = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .current_dir(workspace_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > limit {
            child.kill().unwrap();
            let o = child.wait_with_output().unwrap();
            panic!("cosim {args:?} still runs after {limit:?}: {}", stderr(&o));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

/// The unpack directories of process `pid`.
fn unpacked_by(pid: u32) -> Vec<PathBuf> {
    entries(&std::env::temp_dir(), &format!("cosim-fmu-{pid}-"))
}

/// An error exit (1) with one line, no panic and no backtrace, and nothing unpacked
/// left behind; returns the line.
fn clean_failure(args: &[&str]) -> String {
    let child = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .current_dir(workspace_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let o = child.wait_with_output().unwrap();
    let err = one_line_error(&o);
    assert!(
        !err.contains("panicked") && !err.contains("internal error"),
        "{err}"
    );
    assert!(!stderr(&o).contains("backtrace"), "{}", stderr(&o));
    assert!(unpacked_by(pid).is_empty(), "{:?}", unpacked_by(pid));
    err
}

#[test]
fn a_device_as_out_and_csv_stays_a_device() {
    let dir = tempfile::tempdir().unwrap();
    let (out, csv) = (dir.path().join("null-a"), dir.path().join("null-b"));
    mknod_null(&out);
    mknod_null(&csv);
    let o = cosim(&[
        "run",
        "--stop-time",
        "0.2",
        "--out",
        arg(&out),
        "--csv",
        arg(&csv),
    ]);
    assert!(ok(&o).contains("11 points"), "{}", stdout(&o));
    assert!(is_char_device(&out) && is_char_device(&csv));
    assert!(entries(dir.path(), ".null").is_empty(), "partial file left");
}

#[test]
fn a_fifo_as_out_gives_its_reader_a_whole_mcap() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("stream.mcap");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    let o = cosim(&["run", "--stop-time", "0.5", "--out", arg(&fifo)]);
    ok(&o);
    let bytes = reader.join().unwrap();
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    // What the reader got is the file a regular path gets, byte for byte.
    let regular = dir.path().join("regular.mcap");
    ok(&cosim(&[
        "run",
        "--stop-time",
        "0.5",
        "--out",
        arg(&regular),
    ]));
    assert_eq!(bytes, std::fs::read(&regular).unwrap());
    let copy = dir.path().join("copy.mcap");
    std::fs::write(&copy, &bytes).unwrap();
    assert_eq!(read_mcap(&copy).topics["/plant"].len(), 26);
}

#[test]
fn a_symlink_as_out_and_csv_replaces_its_target_and_stays_a_link() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    std::fs::create_dir(&results).unwrap();
    let (mcap_target, csv_target) = (results.join("run.mcap"), results.join("run.csv"));
    std::fs::write(&mcap_target, "old").unwrap();
    let (out, csv) = (
        dir.path().join("latest.mcap"),
        dir.path().join("latest.csv"),
    );
    std::os::unix::fs::symlink("results/run.mcap", &out).unwrap();
    // A dangling link: its target is created.
    std::os::unix::fs::symlink(&csv_target, &csv).unwrap();
    ok(&cosim(&[
        "run",
        "--stop-time",
        "0.2",
        "--out",
        arg(&out),
        "--csv",
        arg(&csv),
    ]));
    assert!(is_symlink(&out) && is_symlink(&csv));
    assert_eq!(read_mcap(&mcap_target).topics["/plant"].len(), 11);
    let text = std::fs::read_to_string(&csv_target).unwrap();
    assert_eq!(text.lines().count(), 12);
    assert!(entries(&results, ".run").is_empty(), "partial file left");
}

/// A scenario in `dir` whose plant is a copy of the plant FMU there.
fn scenario_with_own_plant(dir: &Path) -> (PathBuf, PathBuf) {
    let fmu = dir.join("plant.fmu");
    std::fs::copy(plant(), &fmu).unwrap();
    let scenario = dir.join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "step = 0.02\nstop_time = 0.2\n[fmus.plant]\npath = \"plant.fmu\"\n\
             [fmus.controller]\npath = {:?}\n\
             [[connections]]\nfrom = \"plant.theta\"\nto = \"controller.theta\"\n\
             [[connections]]\nfrom = \"plant.z\"\nto = \"controller.z\"\n\
             [[connections]]\nfrom = \"controller.u\"\nto = \"plant.u\"\n",
            arg(&controller())
        ),
    )
    .unwrap();
    (scenario, fmu)
}

/// `args` are refused with a message naming `what` (the input), and every file in
/// `kept` is byte-identical after.
fn refused_as_same_file(args: &[&str], what: &str, kept: &[&Path]) {
    let before: Vec<Vec<u8>> = kept.iter().map(|p| std::fs::read(p).unwrap()).collect();
    let err = one_line_error(&cosim(args));
    assert!(err.contains("is the same file as"), "{err}");
    assert!(err.contains(what), "{err}");
    for (path, bytes) in kept.iter().zip(before) {
        assert_eq!(std::fs::read(path).unwrap(), bytes, "{}", path.display());
    }
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let (scenario, fmu) = scenario_with_own_plant(dir.path());
    let s = arg(&scenario);
    // The scenario's own FMU, also through `./` and a hard link.
    let dotted = dir.path().join(".").join("plant.fmu");
    let hard = dir.path().join("hard.fmu");
    std::fs::hard_link(&fmu, &hard).unwrap();
    for name in [&fmu, &dotted, &hard] {
        refused_as_same_file(
            &["run", s, "--out", arg(name)],
            "the FMU of instance `plant`",
            &[&fmu],
        );
    }
    refused_as_same_file(&["run", s, "--out", s], "the scenario", &[&scenario]);
    refused_as_same_file(
        &[
            "run",
            s,
            "--csv",
            s,
            "--out",
            arg(&dir.path().join("x.mcap")),
        ],
        "the scenario",
        &[&scenario],
    );
    // Two outputs that are one file.
    let x = dir.path().join("x.mcap");
    let o = cosim(&[
        "run",
        s,
        "--out",
        arg(&x),
        "--save-state",
        arg(&x),
        "--at",
        "0.1",
    ]);
    let err = one_line_error(&o);
    assert!(
        err.contains("--save-state") && err.contains("--out"),
        "{err}"
    );
    assert!(!x.exists());
    // The state file being resumed.
    let state = dir.path().join("st.json");
    ok(&cosim(&[
        "run",
        s,
        "--out",
        arg(&dir.path().join("first.mcap")),
        "--save-state",
        arg(&state),
        "--at",
        "0.1",
    ]));
    refused_as_same_file(
        &["run", "--resume", arg(&state), "--out", arg(&state)],
        "the state file of --resume",
        &[&state],
    );
}

#[test]
fn merge_and_sweep_refuse_to_overwrite_their_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let part = |i: usize| dir.path().join(format!("p{i}.json"));
    for i in 0..2 {
        ok(&cosim(&[
            "sweep",
            "--grid",
            "--theta0",
            "0.1:0.2:2",
            "--theta-dot0",
            "0:0:1",
            "--law",
            "linear",
            "--shard",
            &format!("{i}/2"),
            "--out",
            arg(&part(i)),
        ]));
    }
    refused_as_same_file(
        &[
            "merge",
            arg(&part(0)),
            arg(&part(1)),
            "--out",
            arg(&part(0)),
        ],
        "the part",
        &[&part(0), &part(1)],
    );
    let (scenario, fmu) = scenario_with_own_plant(dir.path());
    refused_as_same_file(
        &["sweep", arg(&scenario), "--grid", "--out", arg(&fmu)],
        "the FMU of instance `plant`",
        &[&fmu],
    );
}

#[test]
fn a_run_that_fails_before_its_first_point_leaves_the_previous_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("good.mcap");
    ok(&cosim(&["run", "--stop-time", "0.1", "--out", arg(&out)]));
    let good = std::fs::read(&out).unwrap();
    // The CSV cannot be created: after --out was opened.
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let csv = file.join("run.csv");
    let err = one_line_error(&cosim(&["run", "--out", arg(&out), "--csv", arg(&csv)]));
    assert!(err.contains("is not a directory"), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), good);
    // The FMUs cannot be initialized: no point is ever recorded.
    let err = one_line_error(&cosim(&[
        "run",
        "--out",
        arg(&out),
        "--set",
        "plant.integrator_step=-1",
    ]));
    assert!(err.contains("integrator_step"), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), good);
    assert!(
        entries(dir.path(), ".good.mcap.").is_empty(),
        "partial file left"
    );
}

#[test]
fn inputs_that_are_not_files_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.fmu");
    mkfifo(&fifo);
    let limit = Duration::from_secs(5);
    let o = cosim_within(&["info", arg(&fifo)], limit);
    let err = one_line_error(&o);
    assert!(
        err.contains("is a FIFO (named pipe), not an .fmu file"),
        "{err}"
    );
    let toml = dir.path().join("pipe.toml");
    mkfifo(&toml);
    let err = one_line_error(&cosim_within(&["run", arg(&toml)], limit));
    assert!(
        err.contains("is a FIFO (named pipe), not an .fmu file or a scenario file"),
        "{err}"
    );
    let err = one_line_error(&cosim_within(&["info", "/dev/zero"], limit));
    assert!(err.contains("is a character device"), "{err}");
    let err = one_line_error(&cosim_within(&["run", arg(dir.path())], limit));
    assert!(err.contains("is a directory"), "{err}");
    // A scenario naming a FIFO as its FMU.
    let scenario = dir.path().join("s.toml");
    std::fs::write(
        &scenario,
        "step = 0.1\nstop_time = 1\n[fmus.a]\npath = \"pipe.fmu\"\n",
    )
    .unwrap();
    let err = one_line_error(&cosim_within(&["run", arg(&scenario)], limit));
    assert!(err.contains("is a FIFO"), "{err}");
    // The state file of --resume, and a part to merge.
    let err = one_line_error(&cosim_within(&["run", "--resume", arg(&toml)], limit));
    assert!(
        err.contains("is a FIFO (named pipe), not a state file"),
        "{err}"
    );
    let out = dir.path().join("m.json");
    let err = one_line_error(&cosim_within(
        &["merge", arg(&toml), "--out", arg(&out)],
        limit,
    ));
    assert!(
        err.contains("is a FIFO (named pipe), not a sweep file"),
        "{err}"
    );
}

#[test]
fn arrays_too_large_to_hold_are_refused_with_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    // A structural parameter set from the command line.
    let fmu = array_gain_fmu(dir.path(), str::to_string);
    let scenario = dir.path().join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "step = 0.5\nstop_time = 1\n[fmus.ag]\npath = {:?}\n",
            arg(&fmu)
        ),
    )
    .unwrap();
    let err = clean_failure(&["run", arg(&scenario), "--set", "ag.n=1000000000"]);
    assert!(
        err.contains("`u` would have 1000000000 elements")
            && err.contains("the limit of 4194304 elements per array variable"),
        "{err}"
    );
    // A fixed dimension in the modelDescription.
    let big = dir.path().join("big");
    std::fs::create_dir(&big).unwrap();
    let fmu = array_gain_fmu(&big, |xml| {
        xml.replace(
            "<Dimension start=\"2\"/>",
            "<Dimension start=\"1000000000\"/>",
        )
        .replace("<Output valueReference=\"5\"/>", "")
    });
    let scenario = big.join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "step = 0.5\nstop_time = 1\n[fmus.ag]\npath = {:?}\n",
            arg(&fmu)
        ),
    )
    .unwrap();
    let err = clean_failure(&["run", arg(&scenario)]);
    assert!(
        err.contains("`pair` would have 1000000000 elements"),
        "{err}"
    );
    // Arrays that fit one by one but not together: u and y of 2^22 elements each.
    let err = clean_failure(&[
        "run",
        arg(&dir.path().join("s.toml")),
        "--set",
        "ag.n=4194304",
    ]);
    assert!(err.contains("in total"), "{err}");
}

#[test]
fn a_grid_too_large_for_one_process_suggests_shards() {
    let err = clean_failure(&[
        "sweep",
        "--grid",
        "--theta0",
        "0:1.6:100000000",
        "--theta-dot0",
        "-8:8:100000000",
    ]);
    assert!(
        err.contains("more than the limit of 4194304 points per process")
            && err.contains("--shard"),
        "{err}"
    );
    assert!(err.contains("into at least 4768371583 parts"), "{err}");
}

#[test]
fn help_names_both_standards_and_help_has_its_own_help() {
    let o = cosim_without_fmus(&["--help"]);
    assert!(ok(&o).contains("FMI 2.0 and FMI 3.0"), "{}", stdout(&o));
    let o = cosim_without_fmus(&["help", "--help"]);
    assert!(
        ok(&o).contains("Usage: cosim help [COMMAND]"),
        "{}",
        stdout(&o)
    );
    let o = cosim_without_fmus(&["help", "run"]);
    assert!(ok(&o).contains("Usage: cosim run"), "{}", stdout(&o));
    let err = one_line_error(&cosim_without_fmus(&["help", "rn"]));
    assert!(err.contains("did you mean `run`"), "{err}");
}

#[test]
fn shard_zero_of_zero_says_what_n_must_be() {
    let err = one_line_error(&cosim(&["sweep", "--grid", "--shard", "0/0"]));
    assert!(err.contains("N must be at least 1"), "{err}");
    assert!(!err.contains("0/0 to"), "{err}");
}

#[test]
fn a_huge_stop_time_is_named_in_a_short_message() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("s.toml");
    std::fs::write(
        &scenario,
        "step = 0.1\nstop_time = 1e300\n[fmus.a]\npath = \"x.fmu\"\n",
    )
    .unwrap();
    let err = one_line_error(&cosim(&["run", arg(&scenario)]));
    assert!(err.contains("1e300 s is out of range"), "{err}");
    assert!(err.len() < 200, "{err}");
}

#[test]
fn booleans_take_one_rule_in_toml_and_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let (scenario, _) = scenario_with_own_plant(dir.path());
    let text = std::fs::read_to_string(&scenario).unwrap();
    let run = |coupled: &str, set: &[&str]| {
        std::fs::write(
            &scenario,
            text.replace(
                "path = \"plant.fmu\"",
                &format!("path = \"plant.fmu\"\nstart = {{ theta0 = 0.5, coupled = {coupled} }}"),
            ),
        )
        .unwrap();
        let csv = dir.path().join("r.csv");
        let _ = std::fs::remove_file(&csv);
        let mcap = dir.path().join("r.mcap");
        let mut args = vec![
            "run",
            arg(&scenario),
            "--out",
            arg(&mcap),
            "--csv",
            arg(&csv),
        ];
        args.extend(set);
        let o = cosim(&args);
        (o, std::fs::read_to_string(&csv).unwrap_or_default())
    };
    let (o, by_name) = run("false", &[]);
    ok(&o);
    let (o, by_number) = run("0", &[]);
    ok(&o);
    assert_eq!(by_name, by_number);
    let (o, by_set) = run("true", &["--set", "plant.coupled=0"]);
    ok(&o);
    assert_eq!(by_name, by_set);
    let (o, coupled) = run("1", &[]);
    ok(&o);
    assert_ne!(by_name, coupled);
    let (o, _) = run("2", &[]);
    assert!(
        one_line_error(&o).contains("type mismatch"),
        "{}",
        stderr(&o)
    );
    let (o, _) = run("true", &["--set", "plant.coupled=2"]);
    assert!(
        one_line_error(&o).contains("type mismatch"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn the_progress_bars_first_frame_shows_a_time() {
    // `script` gives the run a terminal, where the bar is drawn.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("long.mcap");
    let command = format!(
        "{} run --stop-time 2000 --out {}",
        env!("CARGO_BIN_EXE_cosim"),
        out.display()
    );
    plant();
    let o = Command::new("script")
        .args(["-qfec", &command, "/dev/null"])
        .current_dir(workspace_root())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}");
    assert!(text.contains(" points, t = "), "no bar drawn: {text}");
    assert!(!text.contains("t =  s"), "{text}");
}

#[test]
fn a_long_sweep_reports_progress_when_stderr_is_a_pipe() {
    let dir = tempfile::tempdir().unwrap();
    let started = Instant::now();
    let o = cosim(&[
        "sweep",
        "--grid",
        "--law",
        "nonlinear",
        "--theta0",
        "0:1.6:40",
        "--theta-dot0",
        "-8:8:40",
        "--threads",
        "2",
        "--progress-interval",
        "0.05",
        "--out",
        arg(&dir.path().join("g.csv")),
    ]);
    let elapsed = started.elapsed().as_secs_f64();
    ok(&o);
    let lines: Vec<String> = stderr(&o)
        .lines()
        .filter(|l| l.starts_with("sweep: "))
        .map(str::to_string)
        .collect();
    // A line every 0.05 s of the sweep (loading the FMUs not counted).
    assert!(
        !lines.is_empty() && lines.len() as f64 <= elapsed / 0.05 + 1.0,
        "{elapsed} s: {lines:?}"
    );
    assert!(lines[0].contains("/1600 runs ("), "{lines:?}");
    let err = one_line_error(&cosim(&["sweep", "--progress-interval", "0"]));
    assert!(err.contains("--progress-interval"), "{err}");
}

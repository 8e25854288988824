//! The multi-platform archives of `target/dist/`, checked from Linux (feature `dist`;
//! `cargo xtask test` runs this after `cargo xtask dist` and after the Windows build of
//! the other tests, whose trajectory driver it needs):
//!
//! - each archive holds exactly `modelDescription.xml`, the documentation, the Linux
//!   `.so` and the Windows `.dll`, and all but the DLL are byte for byte those of the
//!   `target/fmu/` archive (`cargo xtask fmus`) of the same build;
//! - each DLL, read from its PE headers, is an x86-64 DLL that exports exactly its
//!   standard's functions (the 44 `fmi2*` or the 75 `fmi3*` of `fmi3Functions.h`) and
//!   nothing else, and imports only Windows system DLLs: no MinGW runtime to ship;
//! - the trajectory driver (`src/bin/fmu-trajectories.rs`) run natively through the
//!   `.so` and, cross-compiled, under Wine through the `.dll` prints the same bits for
//!   the plant's open loop and the closed loop of both FMUs, in both standards, and
//!   the FMI 2.0 and FMI 3.0 runs agree too.
//!
//! What it needs from `cargo xtask test`: `FMU_TESTS_WINDOWS_DRIVER`, the cross-built
//! driver, and `FMU_TESTS_WINE`, the program that runs it (with `WINEPREFIX` set).

use fmu_tests::{CONTROLLER, PLANT, all_function_names, workspace_root};
use object::LittleEndian;
use object::read::pe::PeFile64;
use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One standard's archives: where `cargo xtask fmus` and `cargo xtask dist` put them,
/// and the two platforms' binary folders.
struct Standard {
    name: &'static str,
    flag: &'static str,
    fmu_dir: &'static str,
    dist_dir: &'static str,
    linux: &'static str,
    windows: &'static str,
}

const STANDARDS: [Standard; 2] = [
    Standard {
        name: "FMI 2.0",
        flag: "--fmi2",
        fmu_dir: "fmu",
        dist_dir: "dist/fmi2",
        linux: "binaries/linux64",
        windows: "binaries/win64",
    },
    Standard {
        name: "FMI 3.0",
        flag: "--fmi3",
        fmu_dir: "fmu/fmi3",
        dist_dir: "dist/fmi3",
        linux: "binaries/x86_64-linux",
        windows: "binaries/x86_64-windows",
    },
];

fn archive(dir: &str, id: &str) -> PathBuf {
    let path = dir
        .split('/')
        .fold(workspace_root().join("target"), |p, part| p.join(part))
        .join(format!("{id}.fmu"));
    assert!(
        path.is_file(),
        "{} is missing: run `cargo xtask fmus` and `cargo xtask dist` first",
        path.display()
    );
    path
}

/// Every member of a zip archive by name, with its bytes.
fn members(path: &Path) -> Vec<(String, Vec<u8>)> {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut zip = zip::ZipArchive::new(file).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (0..zip.len())
        .map(|i| {
            let mut member = zip.by_index(i).expect("a readable member");
            let mut bytes = Vec::new();
            member.read_to_end(&mut bytes).expect("a readable member");
            (member.name().expect("a member name").to_string(), bytes)
        })
        .collect()
}

#[test]
fn each_archive_carries_both_platforms_and_otherwise_what_cargo_xtask_fmus_packages() {
    for standard in &STANDARDS {
        for id in [PLANT, CONTROLLER] {
            let dist = members(&archive(standard.dist_dir, id));
            let names: Vec<&str> = dist.iter().map(|(n, _)| n.as_str()).collect();
            let so = format!("{}/{id}.so", standard.linux);
            let dll = format!("{}/{id}.dll", standard.windows);
            assert_eq!(
                names,
                [
                    "modelDescription.xml",
                    "documentation/index.html",
                    so.as_str(),
                    dll.as_str()
                ],
                "{} {id}: the members of the target/dist archive",
                standard.name
            );
            let linux_only = members(&archive(standard.fmu_dir, id));
            assert_eq!(
                &dist[..3],
                &linux_only[..],
                "{} {id}: the target/dist archive differs from the target/fmu one beyond the DLL (is one of them from an older build?)",
                standard.name
            );
            assert!(dist[3].1.starts_with(b"MZ"), "{dll} is not a PE file");
        }
    }
}

/// The 75 functions of `fmi3Functions.h` (the Reference FMUs' copy beside the
/// workspace), from its `FMI3_Export <type> <name>;` lines.
fn fmi3_functions() -> BTreeSet<String> {
    let header = workspace_root().join("../shared/reference-fmus/include/fmi3Functions.h");
    let text = std::fs::read_to_string(&header).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; the Reference FMUs' headers belong beside the workspace (../shared/reference-fmus)",
            header.display()
        )
    });
    let names: BTreeSet<String> = text
        .lines()
        .filter_map(|line| line.trim().strip_prefix("FMI3_Export"))
        .filter_map(|rest| rest.split_whitespace().nth(1))
        .map(|name| name.trim_end_matches(';').to_string())
        .collect();
    assert_eq!(names.len(), 75, "fmi3Functions.h declares {names:?}");
    names
}

/// Windows system DLLs, as the FMUs may import them (compared case-insensitively).
/// `bcryptprimitives.dll` (`ProcessPrng`) and the `api-ms-win-core-synch` API set
/// (`WaitOnAddress`) are why the floor is Windows 10.
const SYSTEM_DLLS: [&str; 7] = [
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "userenv.dll",
    "ws2_32.dll",
    "bcryptprimitives.dll",
    "api-ms-win-core-synch-l1-2-0.dll",
];

#[test]
fn each_dll_exports_exactly_its_standards_functions_and_imports_only_system_dlls() {
    let fmi2: BTreeSet<String> = all_function_names()
        .into_iter()
        .map(str::to_string)
        .collect();
    assert_eq!(fmi2.len(), 44);
    let fmi3 = fmi3_functions();
    for (standard, expected) in STANDARDS.iter().zip([&fmi2, &fmi3]) {
        for id in [PLANT, CONTROLLER] {
            let name = format!("{}/{id}.dll", standard.windows);
            let bytes = members(&archive(standard.dist_dir, id))
                .into_iter()
                .find(|(n, _)| *n == name)
                .unwrap_or_else(|| panic!("{} {id}: no {name}", standard.name))
                .1;
            let what = format!("{} {name}", standard.name);
            let pe = PeFile64::parse(&*bytes).unwrap_or_else(|e| panic!("{what}: {e}"));
            let header = pe.nt_headers().file_header;
            assert_eq!(
                header.machine.get(LittleEndian),
                object::pe::IMAGE_FILE_MACHINE_AMD64,
                "{what} is not x86-64"
            );
            assert_ne!(
                header.characteristics.get(LittleEndian) & object::pe::IMAGE_FILE_DLL,
                0,
                "{what} is not a DLL"
            );
            let exports: BTreeSet<String> = pe
                .export_table()
                .unwrap_or_else(|e| panic!("{what}: {e}"))
                .unwrap_or_else(|| panic!("{what} has no export table"))
                .exports()
                .unwrap_or_else(|e| panic!("{what}: {e}"))
                .iter()
                .map(|export| {
                    String::from_utf8_lossy(export.name.expect("exported by name")).into_owned()
                })
                .collect();
            let extra: Vec<&String> = exports.difference(expected).collect();
            let missing: Vec<&String> = expected.difference(&exports).collect();
            assert!(
                extra.is_empty() && missing.is_empty(),
                "{what}: {} exports; beyond the standard's {}: {extra:?}; missing: {missing:?}",
                exports.len(),
                expected.len()
            );
            let imports = pe.import_table().unwrap_or_else(|e| panic!("{what}: {e}"));
            let mut libraries = Vec::new();
            if let Some(table) = imports {
                let mut descriptors = table.descriptors().expect("import descriptors");
                while let Some(descriptor) = descriptors.next().expect("an import descriptor") {
                    let library = table
                        .name(descriptor.name.get(LittleEndian))
                        .expect("an import library name");
                    libraries.push(String::from_utf8_lossy(library).to_ascii_lowercase());
                }
            }
            assert!(
                libraries.iter().any(|l| l == "kernel32.dll"),
                "{what} imports {libraries:?}, not even KERNEL32.dll: the import table was not read"
            );
            for library in &libraries {
                assert!(
                    SYSTEM_DLLS.contains(&library.as_str()),
                    "{what} imports {library}, which is not a Windows system DLL (all: {libraries:?})"
                );
            }
        }
    }
}

/// An environment variable `cargo xtask test` sets.
fn from_xtask(name: &str) -> String {
    std::env::var(name).unwrap_or_else(|_| {
        panic!("{name} is not set: run these tests through `cargo xtask test`, which cross-builds the Windows driver and sets it")
    })
}

/// The driver's output for one standard, checking that it ran the binaries of
/// `binaries` (which it names on its standard error).
fn driver_output(mut cmd: Command, standard: &Standard, platform: &str, binaries: &str) -> String {
    cmd.arg(standard.flag)
        .arg(archive(standard.dist_dir, PLANT))
        .arg(archive(standard.dist_dir, CONTROLLER));
    let output = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot start the {platform} driver {cmd:?}: {e}"));
    assert!(
        output.status.success(),
        "the {platform} driver failed on the {} archives ({}): {}",
        standard.name,
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    let folder = binaries.trim_start_matches("binaries/");
    assert!(
        stderr.contains(&format!("ran the {folder} binaries")),
        "the {platform} driver did not run the {folder} binaries: {stderr}"
    );
    String::from_utf8(output.stdout).expect("ASCII output")
}

/// The rows of one section of the driver's output, as numbers.
fn section(text: &str, title: &str) -> Vec<Vec<f64>> {
    let start = text
        .lines()
        .position(|l| l.starts_with(title))
        .unwrap_or_else(|| panic!("no section {title:?}"));
    text.lines()
        .skip(start + 1)
        .take_while(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .map(|bits| f64::from_bits(u64::from_str_radix(bits, 16).expect("hex bits")))
                .collect()
        })
        .collect()
}

#[test]
fn the_trajectory_driver_gives_the_same_bits_through_the_so_and_under_wine_through_the_dll() {
    let windows_driver = from_xtask("FMU_TESTS_WINDOWS_DRIVER");
    let wine = from_xtask("FMU_TESTS_WINE");
    let mut outputs = Vec::new();
    for standard in &STANDARDS {
        let native = driver_output(
            Command::new(env!("CARGO_BIN_EXE_fmu-trajectories")),
            standard,
            "Linux",
            standard.linux,
        );
        let mut under_wine = Command::new(&wine);
        under_wine.arg(&windows_driver);
        let windows = driver_output(under_wine, standard, "Windows", standard.windows);
        if let Some((line, (a, b))) = native
            .lines()
            .zip(windows.lines())
            .enumerate()
            .find(|(_, (a, b))| a != b)
        {
            panic!(
                "{}: the Windows DLLs under Wine and the Linux .so differ from line {}:\nLinux:   {a}\nWindows: {b}",
                standard.name,
                line + 1
            );
        }
        assert_eq!(
            native.lines().count(),
            windows.lines().count(),
            "{}: the two drivers printed different numbers of lines",
            standard.name
        );
        outputs.push(native);
    }
    assert!(
        outputs[0] == outputs[1],
        "the FMI 2.0 and FMI 3.0 builds gave different trajectories"
    );
    // What the numbers say: 501 points of 10 s each; from 0.1 rad with no voltage the
    // pendulum falls; from 1.0 rad the nonlinear controller holds it.
    let open = section(&outputs[0], "open loop");
    let closed = section(&outputs[0], "closed loop");
    assert_eq!((open.len(), closed.len()), (501, 501));
    assert_eq!(open[500][0], 10.0);
    assert!(
        open[500][1].abs() > 1.5,
        "theta(10 s) open loop = {}",
        open[500][1]
    );
    assert_eq!(closed[0][1], 1.0);
    for point in &closed[400..] {
        assert!(
            point[1].abs() < 0.05 && point[3].abs() < 0.2,
            "the closed loop is not balanced at t = {}: {point:?}",
            point[0]
        );
    }
}

//! The Windows side of `cargo xtask dist` and `cargo xtask test`: the cross toolchain,
//! the cargo that builds with it, and Wine to run what it builds.
//!
//! Why Debian's compiler and not rustup's: a Windows build of the FMUs needs the
//! `x86_64-pc-windows-gnu` standard library, and rustup cannot download it here (nor
//! `rust-src`); Debian's `libstd-rust-dev-windows` and bookworm's `rustc-web` are older
//! than the workspace's `rust-version`. Debian's security suite carries a newer
//! `rustc-web` with its exact standard-library sources (`rust-web-src`), from which
//! `-Zbuild-std` compiles std for Windows (a stable compiler with an unstable flag:
//! `RUSTC_BOOTSTRAP=1`). The sources must match the compiler exactly, so both come from
//! one source package version, and [`Toolchain::ensure`] checks that they do.
//!
//! Why unpacked and not installed: `apt-get install rustc-web` would put `/usr/bin/rustc`
//! and `cargo` in place of the system's toolchain. `apt-get download` + `dpkg-deb -x`
//! into `target/cross-toolchain/` leaves the system untouched; the cross build points
//! `RUSTC` and `LD_LIBRARY_PATH` there. What the unpacked programs need and the system
//! lacks (their libLLVM, libgit2 and so on) is unpacked beside them: apt's own dependency
//! resolution (`apt-get install --simulate`) says which packages those are.
//!
//! What is installed into the system with `apt-get install`: the MinGW-w64 linker (and
//! its binutils) for the build, and Wine for the tests. Those are ordinary tools that
//! replace nothing.
//!
//! The cross build has a target directory of its own (`target/cross/`): its compiler
//! differs from the system one, and sharing `target/` would rebuild everything each time
//! one or the other builds.

use super::{Result, workspace_root};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The Rust version of the cross toolchain: the major.minor of Debian's `rustc-web`
/// (bookworm-security). The one place it is named. Any Debian revision of it will do
/// (a security update replaces the exact version in the registry); the compiler and its
/// sources always come from the same one.
pub const RUST_VERSION: &str = "1.96";

/// The Windows target.
pub const WINDOWS_TARGET: &str = "x86_64-pc-windows-gnu";

/// The linker of the Windows target (package `gcc-mingw-w64-x86-64`).
const MINGW_GCC: &str = "x86_64-w64-mingw32-gcc";

/// The system packages the cross build needs: the MinGW-w64 C compiler as the linker,
/// and its binutils.
const BUILD_PACKAGES: [&str; 2] = ["gcc-mingw-w64-x86-64", "binutils-mingw-w64-x86-64"];

/// The system packages the Windows tests need besides: Wine (64-bit).
const TEST_PACKAGES: [&str; 1] = ["wine64"];

/// The Debian packages of the compiler and its sources, all of one version: the compiler
/// (`rustc-web` and the libraries it runs on), cargo, the host standard library (build
/// scripts and proc macros run on Linux), the standard library's sources, and clippy
/// (the Windows-only code is linted for the Windows target).
fn rust_packages() -> [String; 6] {
    [
        "rustc-web".to_string(),
        "cargo-web".to_string(),
        "rust-web-src".to_string(),
        "libstd-rust-web-dev".to_string(),
        format!("libstd-rust-web-{RUST_VERSION}"),
        "rust-web-clippy".to_string(),
    ]
}

/// Runs `cmd` and returns its standard output, or an error with its standard error.
fn output_of(cmd: &mut Command, what: &str) -> Result<String> {
    let output = cmd
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("{what}: cannot start {:?}: {e}", cmd.get_program()))?;
    if output.status.success() {
        Ok(String::from_utf8_lossy(&output.stdout).into_owned())
    } else {
        Err(format!(
            "{what} failed ({}): {}",
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        ))
    }
}

fn apt_get() -> Command {
    let mut cmd = Command::new("apt-get");
    cmd.env("DEBIAN_FRONTEND", "noninteractive");
    cmd
}

/// `apt-get update`, whose failure is not fatal by itself: a third-party source that
/// cannot be reached must not stop the Debian ones from being read. Whether the needed
/// packages are then known is checked by the caller.
fn apt_update() {
    eprintln!("==> apt-get update (the package lists lack what is needed)");
    let status = apt_get()
        .args(["update", "-q"])
        .stdin(Stdio::null())
        .status();
    if !matches!(status, Ok(s) if s.success()) {
        eprintln!("warning: apt-get update did not finish cleanly ({status:?}); going on");
    }
}

/// Whether the Debian package `name` is installed on the system.
fn installed(name: &str) -> bool {
    Command::new("dpkg-query")
        .args(["-W", "-f=${Status}", name])
        .stderr(Stdio::null())
        .output()
        .is_ok_and(|o| o.status.success() && o.stdout == b"install ok installed")
}

/// Installs those of `packages` that are missing with `apt-get install`, updating the
/// package lists first if apt cannot install them from the lists it has.
pub(crate) fn ensure_system_packages(packages: &[&str], purpose: &str) -> Result {
    let missing: Vec<&str> = packages.iter().copied().filter(|p| !installed(p)).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let install = || {
        eprintln!("==> apt-get install {} ({purpose})", missing.join(" "));
        apt_get()
            .args(["install", "-y", "-q", "--no-install-recommends"])
            .args(&missing)
            .stdin(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if install() {
        return Ok(());
    }
    apt_update();
    if install() {
        Ok(())
    } else {
        Err(format!(
            "cannot install {} ({purpose}): `apt-get install {}` failed; install them by hand (as root) and run this again",
            missing.join(", "),
            missing.join(" ")
        ))
    }
}

/// The versions of `package` the package lists offer, newest first.
fn offered_versions(package: &str) -> Result<Vec<String>> {
    let listing = output_of(
        Command::new("apt-cache").args(["madison", package]),
        &format!("apt-cache madison {package}"),
    )?;
    Ok(listing
        .lines()
        .filter_map(|line| {
            let mut fields = line.split('|').map(str::trim);
            (fields.next() == Some(package))
                .then(|| fields.next().map(str::to_string))
                .flatten()
        })
        .collect())
}

/// The newest Debian version of the compiler/sources pair for [`RUST_VERSION`] that
/// the package lists offer for every package of [`rust_packages`].
fn offered_pair() -> Result<std::result::Result<String, String>> {
    let prefix = format!("{RUST_VERSION}.");
    let compiler = offered_versions("rustc-web")?;
    let Some(version) = compiler.iter().find(|v| v.starts_with(&prefix)) else {
        return Ok(Err(format!(
            "the package registry offers no rustc-web {RUST_VERSION}.x (it offers: {}); the cross toolchain is Debian bookworm-security's rustc-web {RUST_VERSION} with its rust-web-src",
            if compiler.is_empty() {
                "none".to_string()
            } else {
                compiler.join(", ")
            }
        )));
    };
    let mut missing = Vec::new();
    for package in rust_packages() {
        if !offered_versions(&package)?.contains(version) {
            missing.push(format!("{package} {version}"));
        }
    }
    if missing.is_empty() {
        Ok(Ok(version.clone()))
    } else {
        Ok(Err(format!(
            "the package registry offers rustc-web {version} but not the matching {}",
            missing.join(", ")
        )))
    }
}

/// The compiler, cargo and standard-library sources of [`RUST_VERSION`], unpacked into
/// `target/cross-toolchain/`.
pub struct Toolchain {
    /// The unpacked root: `usr/bin/rustc` and so on.
    root: PathBuf,
    /// What the check found, for the progress line: `rustc 1.96.0 (…)`.
    description: String,
}

impl Toolchain {
    fn root() -> PathBuf {
        workspace_root().join("target").join("cross-toolchain")
    }

    fn rustc(&self) -> PathBuf {
        self.root.join("usr").join("bin").join("rustc")
    }

    fn library_path(&self) -> PathBuf {
        self.root.join("usr").join("lib").join("x86_64-linux-gnu")
    }

    /// A command of the unpacked toolchain, able to find its shared libraries.
    fn command(&self, program: &str) -> Command {
        let mut cmd = Command::new(self.root.join("usr").join("bin").join(program));
        let mut paths = vec![self.library_path()];
        if let Some(old) = std::env::var_os("LD_LIBRARY_PATH") {
            paths.extend(std::env::split_paths(&old));
        }
        cmd.env(
            "LD_LIBRARY_PATH",
            std::env::join_paths(paths).expect("library paths without ':'"),
        );
        cmd
    }

    /// The cross toolchain, installed first if it is missing or broken, and the system
    /// packages the cross build needs.
    pub fn ensure() -> Result<Toolchain> {
        ensure_system_packages(&BUILD_PACKAGES, "the Windows linker")?;
        let root = Self::root();
        let marker = root.join("installed");
        if marker.is_file() {
            match Toolchain::check(root.clone()) {
                Ok(toolchain) => {
                    eprintln!(
                        "==> cross toolchain: {} in target/cross-toolchain",
                        toolchain.description
                    );
                    return Ok(toolchain);
                }
                Err(e) => eprintln!(
                    "==> the cross toolchain in target/cross-toolchain is broken ({e}); installing it again"
                ),
            }
        }
        let started = std::time::Instant::now();
        let version = match offered_pair()? {
            Ok(version) => version,
            Err(_) => {
                apt_update();
                offered_pair()?.map_err(|e| format!("cannot install the cross toolchain: {e}"))?
            }
        };
        eprintln!(
            "==> installing the cross toolchain: Debian's Rust {version} ({}) into target/cross-toolchain",
            rust_packages().join(", ")
        );
        let packages = Self::packages_to_unpack(&version)?;
        if root.exists() {
            std::fs::remove_dir_all(&root)
                .map_err(|e| format!("cannot clear {}: {e}", root.display()))?;
        }
        let debs = root.join("debs");
        std::fs::create_dir_all(&debs)
            .map_err(|e| format!("cannot create {}: {e}", debs.display()))?;
        eprintln!(
            "==> apt-get download: {}",
            packages
                .iter()
                .map(|(name, _)| name.as_str())
                .collect::<Vec<_>>()
                .join(" ")
        );
        output_of(
            apt_get()
                .arg("download")
                .args(
                    packages
                        .iter()
                        .map(|(name, version)| format!("{name}={version}")),
                )
                .current_dir(&debs),
            "apt-get download of the cross toolchain",
        )
        .map_err(|e| format!("cannot download the cross toolchain: {e}"))?;
        let mut files: Vec<PathBuf> = std::fs::read_dir(&debs)
            .map_err(|e| format!("cannot read {}: {e}", debs.display()))?
            .flatten()
            .map(|entry| entry.path())
            .filter(|path| path.extension().is_some_and(|e| e == "deb"))
            .collect();
        files.sort();
        if files.len() != packages.len() {
            return Err(format!(
                "apt-get download left {} packages in {}, expected {}",
                files.len(),
                debs.display(),
                packages.len()
            ));
        }
        eprintln!("==> dpkg-deb -x: unpacking {} packages", files.len());
        for file in &files {
            output_of(
                Command::new("dpkg-deb").arg("-x").arg(file).arg(&root),
                &format!("dpkg-deb -x {}", file.display()),
            )?;
        }
        std::fs::remove_dir_all(&debs)
            .map_err(|e| format!("cannot remove {}: {e}", debs.display()))?;
        eprintln!("==> checking that the compiler and its sources match");
        let toolchain = Toolchain::check(root)?;
        std::fs::write(&marker, format!("{version}\n"))
            .map_err(|e| format!("cannot write {}: {e}", marker.display()))?;
        eprintln!(
            "==> cross toolchain: {} installed in {:.0?}",
            toolchain.description,
            started.elapsed()
        );
        Ok(toolchain)
    }

    /// Every package to unpack: those of [`rust_packages`] at `version`, and the ones apt
    /// would install with them because the system lacks them (their libraries).
    fn packages_to_unpack(version: &str) -> Result<Vec<(String, String)>> {
        let mut packages: Vec<(String, String)> = rust_packages()
            .into_iter()
            .map(|p| (p, version.to_string()))
            .collect();
        let plan = output_of(
            apt_get()
                .args(["install", "--simulate", "--no-install-recommends"])
                .args(
                    packages
                        .iter()
                        .map(|(name, version)| format!("{name}={version}")),
                ),
            "apt-get install --simulate of the cross toolchain",
        )
        .map_err(|e| format!("cannot resolve the cross toolchain's dependencies: {e}"))?;
        // `Inst NAME [OLD] (VERSION SUITE [ARCH])`
        for line in plan.lines() {
            let Some(rest) = line.strip_prefix("Inst ") else {
                continue;
            };
            let mut words = rest.split_whitespace();
            let Some(name) = words.next() else { continue };
            let Some(version) = words.find_map(|w| w.strip_prefix('(')) else {
                return Err(format!("cannot read apt's plan line {line:?}"));
            };
            if !packages.iter().any(|(p, _)| p == name) {
                packages.push((name.to_string(), version.to_string()));
            }
        }
        Ok(packages)
    }

    /// Checks the unpacked toolchain: the compiler runs and is [`RUST_VERSION`], cargo
    /// runs and is the same release, and the standard-library sources in the compiler's
    /// sysroot are those of the compiler's release.
    fn check(root: PathBuf) -> Result<Toolchain> {
        let mut toolchain = Toolchain {
            root,
            description: String::new(),
        };
        let verbose = output_of(
            toolchain.command("rustc").arg("-vV"),
            "the unpacked rustc -vV",
        )?;
        let release = verbose
            .lines()
            .find_map(|l| l.strip_prefix("release: "))
            .ok_or_else(|| format!("rustc -vV printed no release: {verbose}"))?
            .to_string();
        if !release.starts_with(&format!("{RUST_VERSION}.")) {
            return Err(format!(
                "the unpacked rustc is {release}, not {RUST_VERSION}"
            ));
        }
        let cargo = output_of(
            toolchain.command("cargo").arg("-V"),
            "the unpacked cargo -V",
        )?;
        if !cargo.starts_with(&format!("cargo {release}")) {
            return Err(format!(
                "the unpacked cargo is {:?}, not {release}",
                cargo.trim()
            ));
        }
        let clippy = output_of(
            toolchain.command("clippy-driver").arg("-V"),
            "the unpacked clippy-driver -V",
        )?;
        // Clippy numbers itself 0.MAJOR.MINOR after the compiler.
        if !clippy.starts_with(&format!("clippy 0.{RUST_VERSION}")) {
            return Err(format!(
                "the unpacked clippy is {:?}, not that of rustc {release}",
                clippy.trim()
            ));
        }
        let sysroot = output_of(
            toolchain.command("rustc").args(["--print", "sysroot"]),
            "the unpacked rustc --print sysroot",
        )?;
        let sources = Path::new(sysroot.trim())
            .join("lib")
            .join("rustlib")
            .join("src")
            .join("rust");
        let resolved = sources.canonicalize().map_err(|e| {
            format!(
                "the standard-library sources {} are missing ({e}): rust-web-src was not unpacked",
                sources.display()
            )
        })?;
        let expected = format!("rustc-{release}");
        if resolved.file_name().is_none_or(|n| n != expected.as_str()) {
            return Err(format!(
                "the standard-library sources are {}, not those of rustc {release}",
                resolved.display()
            ));
        }
        if !resolved
            .join("library")
            .join("core")
            .join("src")
            .join("lib.rs")
            .is_file()
        {
            return Err(format!(
                "{} holds no library/core: the standard-library sources are incomplete",
                resolved.display()
            ));
        }
        toolchain.description = verbose.lines().next().unwrap_or_default().to_string();
        Ok(toolchain)
    }

    /// The unpacked cargo, set up to build for [`WINDOWS_TARGET`] into `target/cross/`
    /// with std compiled from the sources: append the subcommand's own arguments.
    /// `clippy` runs the unpacked `cargo-clippy` directly (cargo would find rustup's
    /// proxy of that name first), telling it which cargo to drive.
    pub fn cargo(&self, subcommand: &str) -> Command {
        let mut cmd = if subcommand == "clippy" {
            let mut cmd = self.command("cargo-clippy");
            cmd.env("CARGO", self.root.join("usr").join("bin").join("cargo"));
            cmd
        } else {
            self.command("cargo")
        };
        cmd.current_dir(workspace_root())
            .arg(subcommand)
            .args(["--target", WINDOWS_TARGET])
            // Unwinding, never abort: every export catches panics with catch_unwind.
            .arg("-Zbuild-std=std,panic_unwind")
            .arg("--target-dir")
            .arg(cross_target_dir())
            .env("RUSTC", self.rustc())
            .env("RUSTDOC", self.root.join("usr").join("bin").join("rustdoc"))
            .env("RUSTC_BOOTSTRAP", "1")
            .env("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER", MINGW_GCC);
        cmd
    }
}

/// The cross build's target directory.
pub fn cross_target_dir() -> PathBuf {
    workspace_root().join("target").join("cross")
}

/// Wine, set up to run the Windows tests: a prefix of its own under `target/wine/`
/// and the test-only stand-in for `bcryptprimitives.dll` in it.
pub struct Wine {
    prefix: PathBuf,
    /// The 64-bit loader: Debian's `wine64` package installs it as
    /// `/usr/lib/wine/wine64` (the `wine64` on `PATH` comes with the `wine` package).
    program: PathBuf,
}

impl Wine {
    /// Installs Wine if it is missing, creates the prefix once, and builds and installs
    /// the stand-in DLL (`tests/wine/bcryptprimitives.c`) into it.
    ///
    /// Why the stand-in: Rust's std imports `ProcessPrng` from `bcryptprimitives.dll`
    /// (Windows 10 and later), which Wine 8 does not have, so no Rust program starts
    /// under it. The stand-in exports `ProcessPrng` on top of `RtlGenRandom`. It lives
    /// only in this scratch prefix, never in an FMU: on Windows the real DLL is there.
    pub fn ensure() -> Result<Wine> {
        ensure_system_packages(&TEST_PACKAGES, "Wine, to run the Windows tests")?;
        let on_path = std::env::var_os("PATH")
            .into_iter()
            .flat_map(|paths| std::env::split_paths(&paths).collect::<Vec<_>>())
            .map(|dir| dir.join("wine64"));
        let program = on_path
            .chain([PathBuf::from("/usr/lib/wine/wine64")])
            .find(|p| p.is_file())
            .ok_or("the wine64 package is installed, but neither wine64 on PATH nor /usr/lib/wine/wine64 exists")?;
        let wine = Wine {
            prefix: workspace_root().join("target").join("wine"),
            program,
        };
        let system32 = wine.prefix.join("drive_c").join("windows").join("system32");
        if !system32.is_dir() {
            std::fs::create_dir_all(&wine.prefix)
                .map_err(|e| format!("cannot create {}: {e}", wine.prefix.display()))?;
            let mut boot = Command::new(&wine.program);
            wine.configure(&mut boot);
            super::run(
                boot.args(["wineboot", "--init"]).stdin(Stdio::null()),
                "creating the Wine prefix target/wine (wineboot --init)",
            )?;
        }
        let source = workspace_root()
            .join("tests")
            .join("wine")
            .join("bcryptprimitives.c");
        super::run(
            Command::new(MINGW_GCC)
                .args(["-shared", "-O2", "-Wall", "-Werror", "-o"])
                .arg(system32.join("bcryptprimitives.dll"))
                .arg(&source)
                .arg("-ladvapi32"),
            "building the test-only bcryptprimitives.dll stand-in into the Wine prefix",
        )?;
        Ok(wine)
    }

    /// Sets the environment Wine needs on `cmd`: the prefix, no debug channels, no
    /// Mono or Gecko installers.
    pub fn configure(&self, cmd: &mut Command) {
        cmd.env("WINEPREFIX", &self.prefix)
            .env("WINEDEBUG", "-all")
            .env("WINEDLLOVERRIDES", "mscoree,mshtml=");
    }

    /// The program that runs a Windows executable here, for cargo's `runner`.
    pub fn runner(&self) -> &Path {
        &self.program
    }
}

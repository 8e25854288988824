//! `crosscheck-files ROOT FMU...`: writes the FMI cross-check file set of the packaged
//! FMUs under `ROOT/target/cross-check/` (see [`an_choi::crosscheck_files`]); run by
//! `cargo xtask crosscheck`.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args_os().skip(1).map(PathBuf::from);
    let Some(root) = args.next() else {
        eprintln!("usage: crosscheck-files ROOT FMU...");
        return ExitCode::from(2);
    };
    let fmus: Vec<PathBuf> = args.collect();
    match an_choi::crosscheck_files::write_all(&root, &fmus) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

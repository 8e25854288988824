//! The committed report must be what the FMUs give now.
//!
//! Regenerates the whole report through the packaged FMUs (`cargo xtask fmus` puts
//! them in `target/fmu/`) into a temporary directory and compares `REPORT.md` and
//! every figure with `report/` in the workspace, byte for byte (PNGs pixel for
//! pixel). When it fails, `cargo xtask reproduce` brings the committed files up to
//! date.

use std::path::Path;

/// The `*.svg` and `*.png` names in `dir`, sorted (none if it does not exist).
fn figure_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".svg") || n.ends_with(".png"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

#[test]
fn committed_report_is_up_to_date() {
    let root = report::workspace_root();
    let generated = report::generate(&report::Options::new(root.clone())).unwrap_or_else(|e| {
        panic!("generating the report (are the FMUs packaged? `cargo xtask fmus`): {e}")
    });
    let fresh = tempfile::tempdir().unwrap();
    generated.write(fresh.path()).unwrap();

    let committed = root.join("report");
    let mut stale = Vec::new();
    let mut files = vec![report::REPORT_FILE.to_string()];
    let fresh_figures = figure_files(&fresh.path().join(report::FIGURES_DIR));
    assert_eq!(fresh_figures.len(), 2 * generated.figures.len());
    files.extend(
        fresh_figures
            .iter()
            .map(|n| format!("{}/{n}", report::FIGURES_DIR)),
    );
    for file in &files {
        let new = std::fs::read(fresh.path().join(file)).unwrap();
        match std::fs::read(committed.join(file)) {
            Ok(old) if report::same_contents(Path::new(file), &old, &new) => {}
            Ok(_) => stale.push(format!("{file} differs")),
            Err(_) => stale.push(format!("{file} is missing")),
        }
    }
    for name in figure_files(&committed.join(report::FIGURES_DIR)) {
        if !fresh_figures.contains(&name) {
            stale.push(format!(
                "{}/{name} is no longer generated",
                report::FIGURES_DIR
            ));
        }
    }
    assert!(
        stale.is_empty(),
        "report/ is stale ({}); run `cargo xtask reproduce`",
        stale.join(", ")
    );
    // The library's own comparison agrees.
    assert!(generated.differences(&committed).unwrap().is_empty());
}

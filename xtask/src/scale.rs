//! The scale benchmark of `cargo xtask bench`: reading a large `modelDescription.xml`.
//!
//! Copies of `target/fmu/NonlinearController.fmu` are written into a temporary
//! directory, each with [`SIZES`] extra variables appended to `<ModelVariables>`:
//! locals `extra_i` (continuous, `initial="calculated"`, `<Real/>`), whose value
//! references follow the largest one of the FMU. Locals need no `ModelStructure`
//! entry, and appending keeps the indices of the existing variables (which
//! `ModelStructure` refers to) as they are. The other members of the archive are
//! copied unchanged, still compressed.
//!
//! For each size, in alternating order round by round, it times
//! - `cosim info FILE.fmu` as a child process of the release binary, wall clock from
//!   spawn to exit, output discarded; and
//! - `fmpy.read_model_description(FILE.fmu)`, timed inside Python by
//!   `tests/python/bench_md_scale.py` with the project's `.venv`.
//!
//! Before the timed runs, one untimed `cosim info` per size checks that cosim reads
//! every variable (its `Variables` line); each FMPy run reports how many it read.

use std::fmt::Write as _;
use std::io::{Read, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use bench_stats::{Timing, format_duration, verdict};
use serde_json::Value;

use super::Result;

/// The extra variables of each modelDescription, ascending.
const SIZES: [usize; 3] = [10_000, 100_000, 400_000];
/// The growth of cosim's time is taken between the last two sizes.
const GROWTH_FROM: usize = 100_000;
const GROWTH_TO: usize = 400_000;

/// `cosim info` over FMPy's `read_model_description`, at every size.
const COSIM_OVER_FMPY: f64 = 0.1;
/// cosim's time at 400 000 extra variables over its time at 100 000 (4x the
/// variables; 4x is linear).
const COSIM_GROWTH: f64 = 5.0;

/// The FMU that is copied, under `target/fmu/`.
const SOURCE_FMU: &str = "NonlinearController.fmu";
const MODEL_DESCRIPTION: &str = "modelDescription.xml";
const PYTHON_HELPER: &str = "tests/python/bench_md_scale.py";

/// The times of one size.
pub struct SizeTimes {
    /// Extra variables.
    extra: usize,
    /// Variables in all (the FMU's own plus the extra ones).
    variables: usize,
    /// Size of the `.fmu` file, bytes.
    archive_bytes: u64,
    /// Size of its `modelDescription.xml`, bytes.
    xml_bytes: usize,
    cosim: Timing,
    fmpy: Timing,
}

/// Everything the scale table prints.
pub struct ScaleTimes {
    sizes: Vec<SizeTimes>,
    rounds: usize,
    fmpy_version: String,
}

/// Runs the scale benchmark with `rounds` timed runs of each reader per size (0:
/// skip it, `Ok(None)`). `fmu_dir` holds the packaged FMUs; the temporary copies
/// are removed whatever happens.
pub fn scale_benchmark(
    cosim: &Path,
    python: &Path,
    root: &Path,
    fmu_dir: &Path,
    rounds: usize,
) -> Result<Option<ScaleTimes>> {
    if rounds == 0 {
        return Ok(None);
    }
    let source = fmu_dir.join(SOURCE_FMU);
    let work_dir = std::env::temp_dir().join(format!("cosim-scale-{}", std::process::id()));
    if work_dir.exists() {
        std::fs::remove_dir_all(&work_dir)
            .map_err(|e| format!("cannot clear {}: {e}", work_dir.display()))?;
    }
    std::fs::create_dir_all(&work_dir)
        .map_err(|e| format!("cannot create {}: {e}", work_dir.display()))?;
    let result = run_sizes(cosim, python, root, &source, &work_dir, rounds);
    let _ = std::fs::remove_dir_all(&work_dir);
    result.map(Some)
}

/// One FMU copy, written and checked, not yet timed.
struct Prepared {
    extra: usize,
    variables: usize,
    path: PathBuf,
    archive_bytes: u64,
    xml_bytes: usize,
}

fn run_sizes(
    cosim: &Path,
    python: &Path,
    root: &Path,
    source: &Path,
    work_dir: &Path,
    rounds: usize,
) -> Result<ScaleTimes> {
    let original = read_model_description(source)?;
    let base = count_variables(&original);
    let mut prepared = Vec::with_capacity(SIZES.len());
    for extra in SIZES {
        eprintln!(
            "==> scale: writing {SOURCE_FMU} with {} extra variables",
            group(extra)
        );
        let xml = with_extra_variables(&original, extra)
            .map_err(|e| format!("{}: {e}", source.display()))?;
        let path = work_dir.join(format!("NonlinearController-{extra}.fmu"));
        write_copy(source, &path, &xml)?;
        let archive_bytes = std::fs::metadata(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?
            .len();
        let variables = base + extra;
        check_cosim_reads_all(cosim, root, &path, variables)?;
        prepared.push(Prepared {
            extra,
            variables,
            path,
            archive_bytes,
            xml_bytes: xml.len(),
        });
    }

    let mut cosim_s = vec![Vec::with_capacity(rounds); prepared.len()];
    let mut fmpy_s = vec![Vec::with_capacity(rounds); prepared.len()];
    let mut fmpy_version = String::from("?");
    for round in 1..=rounds {
        let cosim_first = round % 2 == 1;
        for (i, p) in prepared.iter().enumerate() {
            eprintln!(
                "==> scale round {round}/{rounds}: {} extra variables, {}",
                group(p.extra),
                if cosim_first {
                    "cosim info, then FMPy"
                } else {
                    "FMPy, then cosim info"
                }
            );
            for cosim_now in [cosim_first, !cosim_first] {
                if cosim_now {
                    cosim_s[i].push(time_cosim_info(cosim, root, &p.path)?);
                } else {
                    let (seconds, version) = time_fmpy(python, root, &p.path, p.variables)?;
                    fmpy_s[i].push(seconds);
                    fmpy_version = version;
                }
            }
        }
    }

    let sizes = prepared
        .into_iter()
        .zip(cosim_s.into_iter().zip(fmpy_s))
        .map(|(p, (cosim, fmpy))| SizeTimes {
            extra: p.extra,
            variables: p.variables,
            archive_bytes: p.archive_bytes,
            xml_bytes: p.xml_bytes,
            cosim: Timing::of_seconds(cosim),
            fmpy: Timing::of_seconds(fmpy),
        })
        .collect();
    Ok(ScaleTimes {
        sizes,
        rounds,
        fmpy_version,
    })
}

/// The `modelDescription.xml` of the `.fmu` at `path`.
fn read_model_description(path: &Path) -> Result<String> {
    let file = std::fs::File::open(path).map_err(|e| {
        format!(
            "cannot open {}: {e} (run `cargo xtask fmus` first)",
            path.display()
        )
    })?;
    let mut archive = zip::ZipArchive::new(file)
        .map_err(|e| format!("{} is not a zip archive: {e}", path.display()))?;
    let mut member = archive
        .by_name(MODEL_DESCRIPTION)
        .map_err(|e| format!("{} has no {MODEL_DESCRIPTION}: {e}", path.display()))?;
    let mut xml = String::new();
    member
        .read_to_string(&mut xml)
        .map_err(|e| format!("cannot read {MODEL_DESCRIPTION} of {}: {e}", path.display()))?;
    Ok(xml)
}

/// How many `<ScalarVariable` elements `xml` holds.
fn count_variables(xml: &str) -> usize {
    xml.matches("<ScalarVariable ").count()
}

/// The largest `valueReference` in `xml`.
fn max_value_reference(xml: &str) -> std::result::Result<u32, String> {
    const ATTRIBUTE: &str = "valueReference=\"";
    let mut max = None;
    for (at, _) in xml.match_indices(ATTRIBUTE) {
        let rest = &xml[at + ATTRIBUTE.len()..];
        let digits = rest.split('"').next().unwrap_or_default();
        let vr: u32 = digits
            .parse()
            .map_err(|e| format!("valueReference=\"{digits}\" is not a u32 ({e})"))?;
        max = max.max(Some(vr));
    }
    max.ok_or_else(|| format!("{MODEL_DESCRIPTION} declares no valueReference"))
}

/// `xml` with `extra` local Real variables `extra_0` .. appended to
/// `<ModelVariables>`, value references after the largest existing one.
fn with_extra_variables(xml: &str, extra: usize) -> std::result::Result<String, String> {
    const CLOSE: &str = "</ModelVariables>";
    let mut closes = xml.match_indices(CLOSE).map(|(at, _)| at);
    let close = match (closes.next(), closes.next()) {
        (Some(at), None) => at,
        (None, _) => return Err(format!("{MODEL_DESCRIPTION} has no {CLOSE}")),
        (Some(_), Some(_)) => return Err(format!("{MODEL_DESCRIPTION} has more than one {CLOSE}")),
    };
    if xml.contains("name=\"extra_") {
        return Err(format!(
            "{MODEL_DESCRIPTION} already has a variable named extra_...; the extra names would clash"
        ));
    }
    let first_vr = max_value_reference(xml)?
        .checked_add(1)
        .ok_or_else(|| "the largest valueReference is u32::MAX".to_string())?;
    let last_vr = u32::try_from(extra)
        .ok()
        .and_then(|n| first_vr.checked_add(n))
        .ok_or_else(|| format!("{extra} more value references do not fit in a u32"))?;
    // Insert at the start of the closing tag's line, so that it keeps its indent.
    let insert_at = xml[..close].rfind('\n').map_or(close, |nl| nl + 1);
    let mut out = String::with_capacity(xml.len() + extra * 160);
    out.push_str(&xml[..insert_at]);
    for (i, vr) in (first_vr..last_vr).enumerate() {
        // Writing into a String cannot fail.
        let _ = write!(
            out,
            "    <ScalarVariable name=\"extra_{i}\" valueReference=\"{vr}\" causality=\"local\" variability=\"continuous\" initial=\"calculated\">\n      <Real/>\n    </ScalarVariable>\n"
        );
    }
    out.push_str(&xml[insert_at..]);
    Ok(out)
}

/// Writes the `.fmu` at `target`: the members of `source` in their order, its
/// `modelDescription.xml` replaced by `xml` (deflated, fixed timestamp, mode 644),
/// the others copied as they are stored.
fn write_copy(source: &Path, target: &Path, xml: &str) -> Result {
    use zip::write::SimpleFileOptions;
    let input = std::fs::File::open(source)
        .map_err(|e| format!("cannot open {}: {e}", source.display()))?;
    let mut archive = zip::ZipArchive::new(input)
        .map_err(|e| format!("{} is not a zip archive: {e}", source.display()))?;
    let output = std::fs::File::create(target)
        .map_err(|e| format!("cannot create {}: {e}", target.display()))?;
    let mut zip = zip::ZipWriter::new(std::io::BufWriter::new(output));
    let mut replaced = false;
    for i in 0..archive.len() {
        let member = archive
            .by_index_raw(i)
            .map_err(|e| format!("cannot read member {i} of {}: {e}", source.display()))?;
        let name = member.name().map(|n| n.into_owned()).unwrap_or_default();
        if name == MODEL_DESCRIPTION {
            drop(member);
            let options = SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Deflated)
                .last_modified_time(zip::DateTime::default())
                .unix_permissions(0o644);
            zip.start_file(MODEL_DESCRIPTION, options)
                .and_then(|()| zip.write_all(xml.as_bytes()).map_err(Into::into))
                .map_err(|e| {
                    format!(
                        "cannot add {MODEL_DESCRIPTION} to {}: {e}",
                        target.display()
                    )
                })?;
            replaced = true;
        } else {
            zip.raw_copy_file(member)
                .map_err(|e| format!("cannot copy {name} into {}: {e}", target.display()))?;
        }
    }
    if !replaced {
        return Err(format!(
            "{} has no {MODEL_DESCRIPTION} member",
            source.display()
        ));
    }
    zip.finish()
        .map_err(|e| format!("cannot finish {}: {e}", target.display()))?
        .flush()
        .map_err(|e| format!("cannot write {}: {e}", target.display()))
}

/// One untimed `cosim info`, its output read: it must succeed and count
/// `variables` variables.
fn check_cosim_reads_all(cosim: &Path, root: &Path, fmu: &Path, variables: usize) -> Result {
    let output = Command::new(cosim)
        .arg("info")
        .arg(fmu)
        .current_dir(root)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("cannot start cosim info: {e}"))?;
    if !output.status.success() {
        return Err(format!(
            "cosim info {} failed ({}): {}",
            fmu.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        ));
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let counted = stdout
        .lines()
        .map(str::split_whitespace)
        .find_map(
            |mut words| match (words.next(), words.next(), words.next()) {
                (Some("Variables"), Some(n), None) => n.parse::<usize>().ok(),
                _ => None,
            },
        )
        .ok_or_else(|| format!("cosim info {} printed no `Variables N` line", fmu.display()))?;
    if counted == variables {
        Ok(())
    } else {
        Err(format!(
            "cosim info {} counts {counted} variables, the file has {variables}",
            fmu.display()
        ))
    }
}

/// Wall time of one `cosim info FMU` child, spawn to exit, seconds.
fn time_cosim_info(cosim: &Path, root: &Path, fmu: &Path) -> Result<f64> {
    let started = Instant::now();
    let output = Command::new(cosim)
        .arg("info")
        .arg(fmu)
        .current_dir(root)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .map_err(|e| format!("cannot start cosim info: {e}"))?;
    let wall = started.elapsed().as_secs_f64();
    if output.status.success() {
        Ok(wall)
    } else {
        Err(format!(
            "cosim info {} failed ({}): {}",
            fmu.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        ))
    }
}

/// One `read_model_description` by the Python helper: its time, seconds, and the
/// FMPy version. Fails unless FMPy read `variables` variables.
fn time_fmpy(python: &Path, root: &Path, fmu: &Path, variables: usize) -> Result<(f64, String)> {
    let output = Command::new(python)
        .arg(root.join(PYTHON_HELPER))
        .arg(fmu)
        .current_dir(root)
        .stdin(Stdio::null())
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("{PYTHON_HELPER}: cannot start {}: {e}", python.display()))?;
    if !output.status.success() {
        return Err(format!(
            "{PYTHON_HELPER} {} failed ({})",
            fmu.display(),
            output.status
        ));
    }
    let report: Value = serde_json::from_slice(&output.stdout)
        .map_err(|e| format!("{PYTHON_HELPER} printed no JSON object ({e})"))?;
    let seconds = report["seconds"]
        .as_f64()
        .ok_or_else(|| format!("{PYTHON_HELPER} reported no `seconds`"))?;
    let read = report["variables"]
        .as_u64()
        .ok_or_else(|| format!("{PYTHON_HELPER} reported no `variables`"))?;
    if read != variables as u64 {
        return Err(format!(
            "FMPy read {read} variables from {}, the file has {variables}",
            fmu.display()
        ));
    }
    let version = report["fmpy_version"].as_str().unwrap_or("?").to_string();
    Ok((seconds, version))
}

/// `400000` as `400 000`.
fn group(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// Bytes as `338 kB` or `2.68 MB` (powers of 10).
fn format_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    if b < 1e6 {
        format!("{:.0} kB", b / 1e3)
    } else {
        format!("{:.2} MB", b / 1e6)
    }
}

pub fn print_scale(s: &ScaleTimes, load_after: Option<f64>) {
    println!();
    println!(
        "modelDescription scale: {SOURCE_FMU} + N local Real variables; `cosim info FILE` child process wall time (spawn to exit, output discarded) vs FMPy {} read_model_description(FILE) timed inside Python; medians of {} rounds, alternating; 1-min load average {} after",
        s.fmpy_version,
        s.rounds,
        load_after.map_or_else(|| "?".to_string(), |l| format!("{l:.2}"))
    );
    println!(
        "{:<28} {:>9} {:>9} {:>10} {:>10} {:>10} {:>9}  verdict",
        "variables (extra + own)", "archive", "XML", "cosim", "FMPy", "cosim/FMPy", "target"
    );
    for t in &s.sizes {
        let ratio = t.cosim.median_s / t.fmpy.median_s;
        println!(
            "{:<28} {:>9} {:>9} {:>10} {:>10} {:>10} {:>9}  {}",
            format!("{} + {}", group(t.extra), group(t.variables - t.extra)),
            format_bytes(t.archive_bytes),
            format_bytes(t.xml_bytes as u64),
            format_duration(t.cosim.median_s),
            format_duration(t.fmpy.median_s),
            format!("{ratio:.3}x"),
            format!("<= {COSIM_OVER_FMPY}x"),
            verdict(ratio <= COSIM_OVER_FMPY)
        );
    }
    let at = |extra: usize| s.sizes.iter().find(|t| t.extra == extra);
    if let (Some(from), Some(to)) = (at(GROWTH_FROM), at(GROWTH_TO)) {
        let cosim_growth = to.cosim.median_s / from.cosim.median_s;
        let fmpy_growth = to.fmpy.median_s / from.fmpy.median_s;
        println!(
            "{:<28} {:>9} {:>9} {:>10} {:>10} {:>10} {:>9}  {}",
            format!("growth {} / {}", group(GROWTH_TO), group(GROWTH_FROM)),
            "",
            "",
            format!("{cosim_growth:.2}x"),
            format!("{fmpy_growth:.2}x"),
            "",
            format!("<= {COSIM_GROWTH:.0}x"),
            verdict(cosim_growth <= COSIM_GROWTH)
        );
        println!(
            "(the growth target is on cosim's time; {}x the variables is {}x when linear)",
            GROWTH_TO / GROWTH_FROM,
            GROWTH_TO / GROWTH_FROM
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = "<fmiModelDescription>\n  <ModelVariables>\n    <ScalarVariable name=\"a\" valueReference=\"3\" causality=\"input\">\n      <Real start=\"0\"/>\n    </ScalarVariable>\n    <ScalarVariable name=\"b\" valueReference=\"7\" causality=\"output\">\n      <Integer/>\n    </ScalarVariable>\n  </ModelVariables>\n  <ModelStructure/>\n</fmiModelDescription>\n";

    #[test]
    fn appends_locals_after_the_largest_value_reference() {
        let out = with_extra_variables(XML, 2).unwrap();
        assert_eq!(count_variables(&out), 4);
        assert!(out.contains("name=\"extra_0\" valueReference=\"8\""));
        assert!(out.contains("name=\"extra_1\" valueReference=\"9\""));
        assert!(out.contains("</ScalarVariable>\n  </ModelVariables>\n"));
        assert!(out.ends_with("  <ModelStructure/>\n</fmiModelDescription>\n"));
        assert_eq!(max_value_reference(&out), Ok(9));
    }

    #[test]
    fn refuses_what_it_cannot_extend() {
        assert!(with_extra_variables("<ModelVariables/>", 1).is_err());
        assert!(with_extra_variables(&XML.replace("\"a\"", "\"extra_0\""), 1).is_err());
        assert!(with_extra_variables(&XML.replace("\"7\"", "\"4294967295\""), 1).is_err());
    }

    #[test]
    fn groups_thousands() {
        assert_eq!(group(0), "0");
        assert_eq!(group(999), "999");
        assert_eq!(group(10_000), "10 000");
        assert_eq!(group(400_000), "400 000");
        assert_eq!(group(1_234_567), "1 234 567");
    }
}

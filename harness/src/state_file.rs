//! State files: every FMU's state at one communication point, for
//! `cosim run --save-state FILE --at T` and `cosim run --resume FILE`.
//!
//! # The save point
//!
//! The states are saved at communication point `k` **after the exchange and the
//! recording of `t_k`, just before `fmi2DoStep(t_k, step)`**
//! ([`Simulation::save_states_at`]): every input holds the value set at `t_k`, every
//! output has been read and recorded, and no FMU has stepped past `t_k`. At the stop
//! time (the last point) there is no step; the save is after the recording. The run
//! then goes on to the stop time as if nothing had happened (saving only reads).
//!
//! A resumed run ([`Simulation::run_resumed`]) instantiates and initializes the FMUs
//! as the original run did (`fmi2SetupExperiment` with the same start and stop time,
//! the same start values), restores each saved state (`fmi2DeSerializeFMUstate`,
//! `fmi2SetFMUstate`), and then runs point `k` again: exchange, record, step, and on
//! to the stop time. The exchange at `t_k` sets the values the inputs already hold in
//! the restored states (the outputs it reads are functions of the restored state and
//! inputs), so it changes nothing, and the record at `t_k` equals the original one.
//! From there the resumed run makes the same calls with the same arguments on the
//! same states as the original, so every value is bit-identical; its MCAP holds the
//! points `k`, `k + 1`, ... and the metadata `resumed_from`.
//!
//! # Format (version 1)
//!
//! A JSON object (UTF-8), written with these members in this order:
//!
//! ```json
//! {
//!   "format": "cosim-state",
//!   "version": 1,
//!   "harness_version": "0.1.0",
//!   "point": 250,
//!   "time_ns": 5000000000,
//!   "scenario": "step = 0.02\nstop_time = 10.0\n...",
//!   "instances": [
//!     { "name": "sink", "guid": "{d9bc9078-...}", "state": "Rk1JMlNUQVQB..." },
//!     { "name": "source", "guid": "{c4bece5f-...}", "state": "Rk1JMlNUQVQB..." }
//!   ],
//!   "checksum": "crc32:5f3a09c1"
//! }
//! ```
//!
//! - `scenario`: the resolved scenario (`--set` overrides folded into the start
//!   values) as TOML, with absolute FMU paths; a resumed run loads its FMUs from there.
//! - `point`, `time_ns`: the communication point `k` and `t_k` in nanoseconds.
//! - `instances`, in the scenario's (name) order: the GUID of the FMU the state came
//!   from and the bytes of `fmi2SerializeFMUstate`, in standard base64 with padding.
//!   The bytes are the FMU's own format, opaque here.
//! - `checksum`: CRC-32 (IEEE) of the canonical encoding of all the other members: the
//!   bytes `cosim-state`, then `version` as u32, `harness_version`, `point` and
//!   `time_ns` as u64, `scenario`, the number of instances as u64 and, for each, its
//!   `name`, `guid` and decoded state bytes; integers little-endian, each text or byte
//!   string preceded by its length as u64. Reformatting the JSON keeps it valid; any
//!   change of content is detected.
//!
//! Reading names the first problem: not a state file, another format version,
//! truncated, corrupted (bad JSON, a missing or mistyped member, bad base64, a
//! checksum mismatch). A state that belongs to another FMU than the scenario's is
//! refused before any FMU is called ([`Simulation::check_saved_states`]); bytes that
//! an FMU itself refuses end the resumed run with that FMU's `fmi2Error` message.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::master::{HARNESS_VERSION, Simulation};
pub use crate::master::{InstanceState, SavedStates};
use crate::scenario::{Scenario, TimeGrid};

/// The `format` member of every state file.
pub const FORMAT: &str = "cosim-state";
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// The contents of a state file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateFile {
    /// The version of the harness that wrote it.
    pub harness_version: String,
    /// The resolved scenario, TOML, with absolute FMU paths.
    pub scenario: String,
    /// The states.
    pub states: SavedStates,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonInstance {
    name: String,
    guid: String,
    state: String,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonFile {
    format: String,
    version: u32,
    harness_version: String,
    point: u64,
    /// Written only when it differs from `point` (files without it stay readable).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sequence: Option<u64>,
    time_ns: i64,
    scenario: String,
    instances: Vec<JsonInstance>,
    checksum: String,
}

impl StateFile {
    /// The state file for what `simulation` saved, if it has saved anything.
    pub fn from_simulation(simulation: &Simulation) -> Option<StateFile> {
        Some(StateFile {
            harness_version: HARNESS_VERSION.to_string(),
            scenario: simulation.state_scenario_toml(),
            states: simulation.saved_states()?.clone(),
        })
    }

    /// CRC-32 of the canonical encoding (see the [module documentation](self)).
    pub fn checksum(&self) -> u32 {
        fn field(out: &mut Vec<u8>, bytes: &[u8]) {
            out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
            out.extend_from_slice(bytes);
        }
        let mut out = Vec::new();
        out.extend_from_slice(FORMAT.as_bytes());
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        field(&mut out, self.harness_version.as_bytes());
        out.extend_from_slice(&self.states.point.to_le_bytes());
        if self.states.sequence != self.states.point {
            out.extend_from_slice(&self.states.sequence.to_le_bytes());
        }
        out.extend_from_slice(&self.states.time_ns.to_le_bytes());
        field(&mut out, self.scenario.as_bytes());
        out.extend_from_slice(&(self.states.instances.len() as u64).to_le_bytes());
        for instance in &self.states.instances {
            field(&mut out, instance.name.as_bytes());
            field(&mut out, instance.guid.as_bytes());
            field(&mut out, &instance.state);
        }
        crc32fast::hash(&out)
    }

    /// The file's text.
    pub fn to_json(&self) -> String {
        let file = JsonFile {
            format: FORMAT.to_string(),
            version: FORMAT_VERSION,
            harness_version: self.harness_version.clone(),
            point: self.states.point,
            sequence: (self.states.sequence != self.states.point).then_some(self.states.sequence),
            time_ns: self.states.time_ns,
            scenario: self.scenario.clone(),
            instances: self
                .states
                .instances
                .iter()
                .map(|i| JsonInstance {
                    name: i.name.clone(),
                    guid: i.guid.clone(),
                    state: base64_encode(&i.state),
                })
                .collect(),
            checksum: format!("crc32:{:08x}", self.checksum()),
        };
        let mut text = serde_json::to_string_pretty(&file).unwrap_or_default();
        text.push('\n');
        text
    }

    /// Writes the file (its directory is created) as an
    /// [`OutputFile`](crate::output::OutputFile): via a partial file and a rename, so a
    /// failed write never leaves half a state file under the name.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::output::OutputFile::write_whole(path, self.to_json().as_bytes())
    }

    /// Reads and checks a state file; see the [module documentation](self) for what
    /// is checked.
    pub fn read(path: &Path) -> Result<StateFile> {
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(
            &mut crate::import::open_input(path, "a state file")?,
            &mut bytes,
        )
        .map_err(|e| Error::io(path, e))?;
        StateFile::parse(&bytes).map_err(|message| Error::StateFile {
            path: path.to_owned(),
            message,
        })
    }

    /// Parses and checks the bytes of a state file; the error names the problem.
    pub fn parse(bytes: &[u8]) -> std::result::Result<StateFile, String> {
        let not_a_state_file = || {
            format!(
                "not a cosim state file (expected a JSON object with \"format\": \"{FORMAT}\", as \
                 written by `cosim run --save-state`)"
            )
        };
        let Ok(text) = std::str::from_utf8(bytes) else {
            return Err(not_a_state_file());
        };
        let marked = text.contains(&format!("\"{FORMAT}\""));
        let value: serde_json::Value = match serde_json::from_str(text) {
            Ok(value) => value,
            Err(_) if !marked => return Err(not_a_state_file()),
            Err(e) if e.is_eof() => {
                return Err(format!(
                    "truncated: the file ends early (JSON {e}); it was not written completely"
                ));
            }
            Err(e) => return Err(format!("corrupted: not valid JSON ({e})")),
        };
        if value.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
            return Err(not_a_state_file());
        }
        match value.get("version").map(|v| v.as_u64()) {
            Some(Some(v)) if v == u64::from(FORMAT_VERSION) => {}
            Some(Some(v)) => {
                return Err(format!(
                    "state file format version {v}; this cosim ({HARNESS_VERSION}) reads version \
                     {FORMAT_VERSION}"
                ));
            }
            _ => return Err("corrupted: `version` is missing or not a number".to_string()),
        }
        let file: JsonFile =
            serde_json::from_value(value).map_err(|e| format!("corrupted: {e}"))?;
        let mut instances = Vec::with_capacity(file.instances.len());
        for i in file.instances {
            let state = base64_decode(&i.state).ok_or_else(|| {
                format!(
                    "corrupted: the state of instance `{}` is not valid base64",
                    i.name
                )
            })?;
            instances.push(InstanceState {
                name: i.name,
                guid: i.guid,
                state,
            });
        }
        let state_file = StateFile {
            harness_version: file.harness_version,
            scenario: file.scenario,
            states: SavedStates {
                point: file.point,
                sequence: file.sequence.unwrap_or(file.point),
                time_ns: file.time_ns,
                instances,
            },
        };
        let computed = format!("crc32:{:08x}", state_file.checksum());
        if file.checksum != computed {
            return Err(format!(
                "corrupted: checksum mismatch (the file says {}, its contents give {computed})",
                file.checksum
            ));
        }
        Ok(state_file)
    }

    /// The saved scenario. Its FMU paths are absolute.
    pub fn scenario(&self, path: &Path) -> Result<Scenario> {
        let source = PathBuf::from(format!("{} (saved scenario)", path.display()));
        Scenario::from_toml_str(&self.scenario, Path::new("/"), &source).map_err(|e| {
            Error::StateFile {
                path: path.to_owned(),
                message: format!("corrupted: the saved scenario does not parse ({e})"),
            }
        })
    }
}

/// The communication point at `text` seconds (`--at`), which must be on the grid.
pub fn point_at(grid: &TimeGrid, text: &str) -> Result<u64> {
    let bad = |message: String| Error::Argument {
        option: "--at",
        value: text.to_string(),
        message,
    };
    let ns = crate::time::parse_seconds(text).map_err(|e| bad(format!("{e}")))?;
    let (start, step, stop) = (
        i128::from(grid.start_ns),
        i128::from(grid.step_ns),
        i128::from(grid.stop_ns),
    );
    let seconds = |ns: i128| crate::time::format_seconds(ns as i64);
    if ns < start || ns > stop {
        return Err(bad(format!(
            "not within the run ({} s to {} s)",
            seconds(start),
            seconds(stop)
        )));
    }
    if (ns - start) % step != 0 {
        let below = start + (ns - start) / step * step;
        return Err(bad(format!(
            "not a communication point: the step is {} s; the nearest points are {} s and {} s",
            seconds(step),
            seconds(below),
            seconds(below + step)
        )));
    }
    Ok(((ns - start) / step) as u64)
}

/// First difference between two scenarios (times, instances, FMU paths, start
/// values, debug logging, connections), for a mismatch message.
fn scenario_difference(saved: &Scenario, given: &Scenario) -> Option<String> {
    let times = [
        ("start_time", saved.start_time, given.start_time),
        ("step", saved.step, given.step),
        ("stop_time", saved.stop_time, given.stop_time),
    ];
    for (name, a, b) in times {
        if a != b {
            return Some(format!(
                "`{name}` is {b} s, but the state was saved with {a} s"
            ));
        }
    }
    let saved_names: Vec<&String> = saved.fmus.keys().collect();
    let given_names: Vec<&String> = given.fmus.keys().collect();
    if saved_names != given_names {
        return Some(format!(
            "the instances are {given_names:?}, but the state was saved with {saved_names:?}"
        ));
    }
    for ((name, a), b) in saved.fmus.iter().zip(given.fmus.values()) {
        if a.path != b.path {
            return Some(format!(
                "`{name}` is {}, but the state was saved from {}",
                b.path.display(),
                a.path.display()
            ));
        }
        if a.start != b.start {
            let keys: std::collections::BTreeSet<&String> =
                a.start.keys().chain(b.start.keys()).collect();
            let show = |v: Option<&toml::Value>| v.map_or("unset".to_string(), |v| v.to_string());
            if let Some(key) = keys
                .into_iter()
                .find(|k| a.start.get(*k) != b.start.get(*k))
            {
                return Some(format!(
                    "`{name}.{key}` is {}, but the state was saved with {}",
                    show(b.start.get(key)),
                    show(a.start.get(key))
                ));
            }
        }
        if a.debug_logging != b.debug_logging {
            return Some(format!("`{name}` debug_logging differs"));
        }
    }
    if saved.connections != given.connections {
        return Some("the connections differ".to_string());
    }
    None
}

/// Everything `cosim run --resume FILE` needs: a loaded simulation of the saved
/// scenario, the states to restore, and notes for the user.
#[derive(Debug)]
pub struct Resume {
    /// The simulation, loaded (FMUs opened and checked) but not started; run it
    /// with [`Simulation::run_resumed`].
    pub simulation: Simulation,
    /// The states to restore.
    pub states: SavedStates,
    /// Things worth telling (a state file written by another harness version).
    pub notes: Vec<String>,
}

/// Reads a state file and loads its scenario. A `given` scenario (a scenario file or
/// `--set`, `--stop-time`, `--step` on the command line) must resolve to the saved
/// one, or it is an error naming the first difference. The FMUs must be the ones the
/// states came from (same instances, same GUIDs).
pub fn load_for_resume(path: &Path, given: Option<&Scenario>) -> Result<Resume> {
    let file = StateFile::read(path)?;
    let state_error = |message: String| Error::StateFile {
        path: path.to_owned(),
        message,
    };
    let saved_scenario = file.scenario(path)?;
    let simulation = match given {
        None => Simulation::new(&saved_scenario)?,
        Some(given) => {
            let simulation = Simulation::new(given)?;
            let given_resolved = Scenario::from_toml_str(
                &simulation.state_scenario_toml(),
                Path::new("/"),
                &given.source,
            )?;
            if let Some(difference) = scenario_difference(&saved_scenario, &given_resolved) {
                return Err(state_error(format!(
                    "scenario mismatch: {difference} (leave the scenario out to resume the saved one)"
                )));
            }
            simulation
        }
    };
    simulation
        .check_saved_states(&file.states)
        .map_err(state_error)?;
    simulation.check_state_support("resuming from a saved state")?;
    let mut notes = Vec::new();
    if file.harness_version != HARNESS_VERSION {
        notes.push(format!(
            "{} was written by cosim {}; this is cosim {HARNESS_VERSION}",
            path.display(),
            file.harness_version
        ));
    }
    Ok(Resume {
        simulation,
        states: file.states,
        notes,
    })
}

const BASE64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 (RFC 4648) with padding.
pub fn base64_encode(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(BASE64[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Decodes what [`base64_encode`] writes; `None` for anything else (wrong length,
/// a character outside the alphabet, misplaced padding, non-zero padding bits).
pub fn base64_decode(text: &str) -> Option<Vec<u8>> {
    let bytes = text.as_bytes();
    if !bytes.len().is_multiple_of(4) {
        return None;
    }
    let value = |c: u8| BASE64.iter().position(|&a| a == c).map(|p| p as u32);
    let mut out = Vec::with_capacity(bytes.len() / 4 * 3);
    let quads = bytes.len() / 4;
    for (q, quad) in bytes.chunks(4).enumerate() {
        let padding = quad.iter().rev().take_while(|&&c| c == b'=').count();
        if padding > 2 || (padding > 0 && q + 1 != quads) {
            return None;
        }
        let mut n = 0u32;
        for &c in &quad[..4 - padding] {
            n = (n << 6) | value(c)?;
        }
        n <<= 6 * padding as u32;
        let decoded = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        let keep = 3 - padding;
        if decoded[keep..].iter().any(|&b| b != 0) {
            return None;
        }
        out.extend_from_slice(&decoded[..keep]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> StateFile {
        StateFile {
            harness_version: "0.1.0".to_string(),
            scenario: "step = 0.5\nstop_time = 1.0\n".to_string(),
            states: SavedStates {
                point: 1,
                sequence: 1,
                time_ns: 500_000_000,
                instances: vec![InstanceState {
                    name: "a".to_string(),
                    guid: "{1}".to_string(),
                    state: vec![0, 1, 2, 250, 255],
                }],
            },
        }
    }

    #[test]
    fn base64_round_trips() {
        for n in 0..40u8 {
            let bytes: Vec<u8> = (0..n).map(|i| i.wrapping_mul(37).wrapping_add(n)).collect();
            let text = base64_encode(&bytes);
            assert_eq!(base64_decode(&text).as_deref(), Some(&bytes[..]), "{text}");
        }
        assert_eq!(base64_encode(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64_encode(b"fo"), "Zm8=");
        assert_eq!(base64_decode("Zm8"), None);
        assert_eq!(base64_decode("Zm9="), None, "non-zero padding bits");
        assert_eq!(base64_decode("Zm8=Zm8="), None, "padding in the middle");
        assert_eq!(base64_decode("Zm*="), None);
    }

    #[test]
    fn round_trips_and_survives_reformatting() {
        let file = sample();
        let text = file.to_json();
        assert_eq!(StateFile::parse(text.as_bytes()).unwrap(), file);
        let compact: serde_json::Value = serde_json::from_str(&text).unwrap();
        let compact = serde_json::to_string(&compact).unwrap();
        assert_eq!(StateFile::parse(compact.as_bytes()).unwrap(), file);
    }

    #[test]
    fn each_problem_is_named() {
        let text = sample().to_json();
        let err = |t: &str| StateFile::parse(t.as_bytes()).unwrap_err();
        assert!(err("step = 0.02\n").starts_with("not a cosim state file"));
        assert!(err("{\"format\": \"other\"}").starts_with("not a cosim state file"));
        assert!(
            StateFile::parse(&[0xff, 0xfe, 0])
                .unwrap_err()
                .starts_with("not a cosim state file")
        );
        assert!(err(&text[..text.len() / 2]).starts_with("truncated"));
        assert!(err(&text.replace("\"version\": 1", "\"version\": 7")).contains("version 7"));
        let tampered = text.replace("\"point\": 1", "\"point\": 2");
        assert!(
            err(&tampered).contains("checksum mismatch"),
            "{}",
            err(&tampered)
        );
        assert!(err(&text.replace("AAEC+v8=", "AAEC+v9=")).contains("not valid base64"));
        assert!(err(&text.replace("AAEC+v8=", "AAEC+v4=")).contains("checksum"));
        assert!(err(&text.replace("\"point\": 1,", "")).contains("missing field `point`"));
        assert!(err(&text.replacen('{', "{,", 1)).starts_with("corrupted: not valid JSON"));
    }

    fn grid() -> TimeGrid {
        TimeGrid::regular(0, 20_000_000, 500)
    }

    #[test]
    fn save_points_are_on_the_grid() {
        assert_eq!(point_at(&grid(), "5").unwrap(), 250);
        assert_eq!(point_at(&grid(), "0").unwrap(), 0);
        assert_eq!(point_at(&grid(), "10.0").unwrap(), 500);
        let err = point_at(&grid(), "5.01").unwrap_err().to_string();
        assert!(err.contains("nearest points are 5 s and 5.02 s"), "{err}");
        let err = point_at(&grid(), "11").unwrap_err().to_string();
        assert!(err.contains("not within the run (0 s to 10 s)"), "{err}");
        assert!(point_at(&grid(), "-1").is_err());
        assert!(point_at(&grid(), "soon").is_err());
    }
}

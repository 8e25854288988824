//! The CSV observer: one row per communication point.
//!
//! The header is `time,<instance>.<variable>,...`, every input and output of every
//! FMU (a signal source's columns are the inputs they feed), or the scenario's
//! `record` in its order. For one FMU on its own ([`CsvWriter::single_fmu`]) it is
//! `time,<variable>,...` with the FMU's outputs in modelDescription order, as fmusim
//! and FMPy write results and as the Reference FMUs' result files are. `time` is the
//! exact decimal number of seconds of `t_k`; Reals are written in the shortest text that reads back as the
//! same `f64` (Float32 as the same `f32`), integers of every width exactly, Booleans
//! as `true`/`false`, Strings quoted as RFC 4180 says, Binary as lowercase hex. An
//! FMI 3.0 array is one column: its elements, row-major, separated by spaces (the
//! form of the Reference FMUs' CSVs).

use std::io::Write;
use std::path::{Path, PathBuf};

use super::{Observer, Point, Role, RunEnd, RunSetup, Slot, push_hex, push_json_value};
use crate::error::{Error, Result};
use crate::import::Causality;
use crate::import::Value;
use crate::output::OutputFile;
use crate::time::format_seconds;

/// Writes a run as CSV. [`Observer::finish`] flushes and, for a file made by
/// [`create`](Self::create), puts it in place once it holds a point.
pub struct CsvWriter<W: Write = OutputFile> {
    path: PathBuf,
    out: W,
    line: Vec<u8>,
    /// What finishing does with the output, told whether a point was recorded.
    complete: fn(&mut W, bool) -> Result<()>,
    recorded: bool,
    /// Bare names and the outputs only, for one FMU on its own.
    single_fmu: bool,
    /// The columns after `time`, once started.
    slots: Vec<Slot>,
}

impl CsvWriter<OutputFile> {
    /// Writes `path` as an [`OutputFile`]: the file appears, whole, when the run
    /// finishes (a run that fails before its first point leaves an existing file as it
    /// was, see [`OutputFile::complete`]); its directory is created if needed.
    pub fn create(path: &Path) -> Result<Self> {
        let mut writer = CsvWriter::new(OutputFile::create(path)?, path);
        writer.complete = OutputFile::complete;
        Ok(writer)
    }
}

impl<W: Write> CsvWriter<W> {
    /// Writes CSV to `out`; `name` identifies it in error messages.
    pub fn new(out: W, name: &Path) -> Self {
        CsvWriter {
            path: name.to_owned(),
            out,
            line: Vec::with_capacity(256),
            complete: |_, _| Ok(()),
            recorded: false,
            single_fmu: false,
            slots: Vec::new(),
        }
    }

    /// Columns as for one FMU on its own: bare variable names, and by default the
    /// FMU's outputs (see [`CsvWriter`]).
    pub fn single_fmu(mut self) -> Self {
        self.single_fmu = true;
        self
    }

    /// Flushes and returns the underlying writer.
    pub fn into_inner(mut self) -> Result<W> {
        self.out.flush().map_err(|e| Error::io(&self.path, e))?;
        Ok(self.out)
    }

    fn write_line(&mut self) -> Result<()> {
        self.line.push(b'\n');
        let result = self.out.write_all(&self.line);
        self.line.clear();
        result.map_err(|e| Error::io(&self.path, e))
    }
}

fn push_field(line: &mut Vec<u8>, text: &str) {
    if text.contains([',', '"', '\n', '\r']) {
        line.push(b'"');
        line.extend_from_slice(text.replace('"', "\"\"").as_bytes());
        line.push(b'"');
    } else {
        line.extend_from_slice(text.as_bytes());
    }
}

/// One array cell: the elements separated by spaces (a cell with strings is quoted
/// as a whole where needed).
fn push_array(line: &mut Vec<u8>, items: &[Value]) {
    let mut cell = Vec::new();
    for (i, item) in items.iter().enumerate() {
        if i > 0 {
            cell.push(b' ');
        }
        match item {
            Value::String(s) => cell.extend_from_slice(s.as_bytes()),
            Value::Binary(b) => push_hex(&mut cell, b),
            other => push_json_value(&mut cell, other),
        }
    }
    push_field(line, &String::from_utf8_lossy(&cell));
}

impl<W: Write> Observer for CsvWriter<W> {
    fn start(&mut self, setup: &RunSetup) -> Result<()> {
        let single = self.single_fmu;
        self.slots = setup.selected_slots(|instance| instance.role == Role::Fmu);
        if single && setup.selection.is_none() {
            self.slots.retain(|slot| {
                let instance = &setup.instances[slot.instance];
                let v = &instance.model_description.variables[instance.recorded[slot.position]];
                v.causality == Causality::Output
            });
        }
        self.line.clear();
        self.line.extend_from_slice(b"time");
        for slot in &self.slots {
            let instance = &setup.instances[slot.instance];
            let v = &instance.model_description.variables[instance.recorded[slot.position]];
            self.line.push(b',');
            if single {
                push_field(&mut self.line, &v.name);
            } else {
                push_field(&mut self.line, &format!("{}.{}", instance.name, v.name));
            }
        }
        self.write_line()
    }

    fn record(&mut self, point: &Point<'_>) -> Result<()> {
        self.recorded = true;
        self.line
            .extend_from_slice(format_seconds(point.time_ns).as_bytes());
        for slot in &self.slots {
            let value = &point.values[slot.instance][slot.position];
            self.line.push(b',');
            match value {
                Value::String(s) => push_field(&mut self.line, s),
                Value::Binary(b) => push_hex(&mut self.line, b),
                Value::Array(items) => push_array(&mut self.line, items),
                other => push_json_value(&mut self.line, other),
            }
        }
        self.write_line()
    }

    fn finish(&mut self, _end: &RunEnd) -> Result<()> {
        self.out.flush().map_err(|e| Error::io(&self.path, e))?;
        (self.complete)(&mut self.out, self.recorded)
    }
}

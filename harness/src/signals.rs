//! Signal sources: CSV time series that feed FMU inputs.
//!
//! A source is read as fmusim's `--input-file` and FMPy's `input=` are: a header row
//! of names (quoted or not), then one row per time; the first column is the time in
//! seconds, whatever its name; the separator is `,`, `;` or a tab, whichever the header
//! uses most (`,` when it uses none). Times are non-decreasing. Every other column is a
//! signal, parsed by the type of the input it feeds ([`ColumnSpec`]): Float32 and
//! Float64 as decimals, integers exactly (Int64 and UInt64 never through a double),
//! Booleans as `0`, `1`, `true` or `false`, Strings as text, Binary as hexadecimal, an
//! FMI 3.0 array as its elements separated by spaces.
//!
//! # Values between rows
//!
//! With `t` the time asked for ([`SignalSource::sample`]):
//!
//! - [`Interpolation::Linear`] (the default of inputs with `variability="continuous"`:
//!   Real, Float32, Float64): linear interpolation between the last row at or before
//!   `t` and the next one;
//! - [`Interpolation::Hold`] (every other input): the value of the last row at or
//!   before `t`;
//! - a time that appears in two rows is an **event**: before it the first value, from
//!   that time on the second (the value at `t` is always the value *after* whatever
//!   happens at `t`); a held column whose value changes from one row to the next is an
//!   event at the second row's time too ([`SignalSource::next_event`]);
//! - before the first row, the first row's value (as FMPy does; fmusim extrapolates a
//!   continuous column from its first two rows); after the last row, the last row's.
//!
//! Row times are rounded to whole nanoseconds for events (two rows whose times round
//! alike are one event); interpolation uses the times as written.
//!
//! # Streaming
//!
//! The file is read as the run advances, never whole: a source holds the last row at
//! or before the time asked for and the row after it, so a run costs the same memory
//! for a thousand rows as for a million. Times asked for must not decrease. A row that
//! cannot be read ends the run at that point with an error naming the file, its line
//! and column; the rows of a file beyond the run's stop time are never read.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::import::{Value, ValueKind, VarType, parse_hex};
use crate::time::{format_seconds, nearest_nanos};

/// How a source's values between rows are found (see the [module
/// documentation](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    /// Linear interpolation between the rows around the time (continuous inputs).
    Linear,
    /// The last row at or before the time (every other input).
    Hold,
}

impl Interpolation {
    /// The rule's name, as a scenario writes it.
    pub fn as_str(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::Hold => "hold",
        }
    }
}

/// The header of a signal file: its columns and separator.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SignalHeader {
    /// The file.
    pub path: PathBuf,
    /// The name of the time column (the first), as written.
    pub time_column: String,
    /// The signal columns, in file order (the time column not included).
    pub columns: Vec<String>,
    /// The separator.
    pub delimiter: u8,
}

/// The separator a header line uses: `,`, `;` or a tab, whichever occurs most outside
/// quotes (`,` when none does).
fn detect_delimiter(line: &str) -> u8 {
    let mut counts = [0usize; 3];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => counts[0] += 1,
            ';' if !quoted => counts[1] += 1,
            '\t' if !quoted => counts[2] += 1,
            _ => {}
        }
    }
    let candidates = [b',', b';', b'\t'];
    let best = (0..3)
        .max_by_key(|&i| (counts[i], usize::from(i == 0)))
        .unwrap_or(0);
    if counts[best] == 0 {
        b','
    } else {
        candidates[best]
    }
}

/// An error in a signal file, naming its place.
fn file_error(path: &Path, message: String) -> Error {
    Error::SignalFile {
        path: path.to_owned(),
        message,
    }
}

fn csv_reader(file: impl Read + 'static, delimiter: u8) -> csv::Reader<Box<dyn Read>> {
    csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::Fields)
        .from_reader(Box::new(file) as Box<dyn Read>)
}

impl SignalHeader {
    /// Reads the header of the signal file at `path` (refusing what is not a regular
    /// file): an empty file, a header without a time column or with a duplicate column
    /// name are errors naming the file.
    pub fn read(path: &Path) -> Result<SignalHeader> {
        let file = crate::import::open_input(path, "a signal file (CSV)")?;
        let mut first_line = String::new();
        BufReader::new(file)
            .read_line(&mut first_line)
            .map_err(|e| Error::io(path, e))?;
        if first_line.trim().is_empty() {
            return Err(file_error(
                path,
                "line 1: the file is empty; expected a header row of names, the time first"
                    .to_string(),
            ));
        }
        let delimiter = detect_delimiter(&first_line);
        let mut reader = csv_reader(std::io::Cursor::new(first_line.into_bytes()), delimiter);
        let mut record = csv::StringRecord::new();
        let read = reader
            .read_record(&mut record)
            .map_err(|e| file_error(path, format!("line 1: {e}")))?;
        let names: Vec<String> = record.iter().map(str::to_string).collect();
        if !read || names.is_empty() || names[0].is_empty() {
            return Err(file_error(
                path,
                "line 1: the header has no time column (its first name is empty)".to_string(),
            ));
        }
        for (i, name) in names.iter().enumerate() {
            if name.is_empty() {
                return Err(file_error(
                    path,
                    format!("line 1, column {}: the column has no name", i + 1),
                ));
            }
            if let Some(first) = names[..i].iter().position(|n| n == name) {
                return Err(file_error(
                    path,
                    format!(
                        "line 1, column {}: `{name}` is also column {}; every column needs its own name",
                        i + 1,
                        first + 1
                    ),
                ));
            }
        }
        Ok(SignalHeader {
            path: path.to_owned(),
            time_column: names[0].clone(),
            columns: names[1..].to_vec(),
            delimiter,
        })
    }

    /// The index (into [`columns`](Self::columns)) of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
}

/// A column a run uses, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnSpec {
    /// Its index in [`SignalHeader::columns`].
    pub column: usize,
    /// The type of the input it feeds: how its cells are parsed.
    pub var_type: VarType,
    /// For an FMI 3.0 array input, its element count.
    pub elements: Option<usize>,
    /// How values between rows are found.
    pub interpolation: Interpolation,
}

/// One row of the used columns.
#[derive(Debug, Clone)]
struct Row {
    /// Its line in the file.
    line: u64,
    /// The time as written, s.
    time_s: f64,
    /// The time rounded to whole nanoseconds.
    time_ns: i64,
    /// The values of the used columns, in the order of the specs.
    values: Vec<Value>,
}

/// A signal file being read as a run advances (see the [module documentation](self)).
pub struct SignalSource {
    header: SignalHeader,
    specs: Vec<ColumnSpec>,
    reader: csv::Reader<Box<dyn Read>>,
    record: csv::StringRecord,
    /// The last row at or before the time asked for, once there is one.
    current: Option<Row>,
    /// The row after it, unless the file has ended.
    next: Option<Row>,
    /// Where the source stands: times asked for must not be before it.
    position_ns: i64,
}

impl std::fmt::Debug for SignalSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SignalSource")
            .field("path", &self.header.path)
            .field("position_ns", &self.position_ns)
            .finish_non_exhaustive()
    }
}

/// Parses one cell of `kind` (an array: its elements separated by spaces).
fn parse_cell(
    text: &str,
    var_type: VarType,
    elements: Option<usize>,
) -> std::result::Result<Value, String> {
    let kind = var_type.kind();
    let scalar = |t: &str| -> std::result::Result<Value, String> {
        let value = match kind {
            ValueKind::Binary => parse_hex(t).map(Value::Binary),
            ValueKind::String => Some(Value::String(t.to_string())),
            // Read as a double and rounded to a float, as FMPy reads every column
            // and stores a Float32 input's: the same f32 for the same text, and the
            // same interpolation between them.
            ValueKind::Float32 => t.parse::<f64>().ok().map(|v| Value::Float32(v as f32)),
            _ => Value::parse_kind(kind, t),
        };
        let value = value.ok_or_else(|| format!("`{t}` is not {}", var_type.with_article()))?;
        match value.as_f64() {
            Some(v)
                if !v.is_finite() && matches!(kind, ValueKind::Float32 | ValueKind::Float64) =>
            {
                Err(format!("`{t}` is not a finite number"))
            }
            _ => Ok(value),
        }
    };
    match elements {
        None => scalar(text),
        Some(n) => {
            let items = text
                .split_whitespace()
                .map(scalar)
                .collect::<std::result::Result<Vec<_>, _>>()?;
            if items.len() != n {
                return Err(format!(
                    "the array input has {n} elements, and the cell `{text}` has {}",
                    items.len()
                ));
            }
            Ok(Value::Array(items))
        }
    }
}

/// The value at `t` on the line through `(t0, v0)` and `(t1, v1)`, computed as FMPy's
/// `Input.interpolate` does (`w0 = (t1 - t) / (t1 - t0)`, `w1 = 1 - w0`,
/// `w0 v0 + w1 v1`), so that the two set the same doubles. fmusim computes
/// `v0 + (t - t0) (v1 - v0) / (t1 - t0)`, which can differ in the last bits.
fn interpolate(t0: f64, v0: f64, t1: f64, v1: f64, t: f64) -> f64 {
    let w0 = (t1 - t) / (t1 - t0);
    let w1 = 1.0 - w0;
    w0 * v0 + w1 * v1
}

impl SignalSource {
    /// Opens the file of `header` to read the columns `specs` (its header line is
    /// skipped) and reads its first row: a file without a data row is an error.
    pub fn open(header: &SignalHeader, specs: Vec<ColumnSpec>) -> Result<SignalSource> {
        let file: File = crate::import::open_input(&header.path, "a signal file (CSV)")?;
        let mut source = SignalSource {
            header: header.clone(),
            specs,
            reader: csv_reader(BufReader::with_capacity(1 << 16, file), header.delimiter),
            record: csv::StringRecord::new(),
            current: None,
            next: None,
            position_ns: i64::MIN,
        };
        // The header row.
        source.read_raw()?;
        source.next = source.read_row(None)?;
        if source.next.is_none() {
            return Err(file_error(
                &header.path,
                "has a header but no data row".to_string(),
            ));
        }
        Ok(source)
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.header.path
    }

    /// Reads the next record into `self.record`; `false` at the end of the file.
    fn read_raw(&mut self) -> Result<bool> {
        loop {
            let read = self
                .reader
                .read_record(&mut self.record)
                .map_err(|e| file_error(&self.header.path, e.to_string()))?;
            // Blank lines (a trailing newline, say) carry nothing.
            let blank = read && self.record.len() == 1 && self.record[0].is_empty();
            if !blank {
                return Ok(read);
            }
        }
    }

    /// The time and line of the row read last, which the next must not precede.
    fn last_read(&self) -> Option<(i64, u64)> {
        self.next
            .as_ref()
            .or(self.current.as_ref())
            .map(|r| (r.time_ns, r.line))
    }

    /// Reads and checks the next data row; `previous` is the time and line of the row
    /// before it, whose time it must not precede.
    fn read_row(&mut self, previous: Option<(i64, u64)>) -> Result<Option<Row>> {
        if !self.read_raw()? {
            return Ok(None);
        }
        let line = self.record.position().map_or(0, |p| p.line());
        let path = &self.header.path;
        let expected = self.header.columns.len() + 1;
        if self.record.len() != expected {
            return Err(file_error(
                path,
                format!(
                    "line {line}: {} cells, and the header has {expected} columns",
                    self.record.len()
                ),
            ));
        }
        let time_text = &self.record[0];
        let time_s = time_text
            .parse::<f64>()
            .ok()
            .filter(|t| t.is_finite())
            .ok_or_else(|| {
                file_error(
                    path,
                    format!(
                        "line {line}, column 1 (`{}`): `{time_text}` is not a finite number of seconds",
                        self.header.time_column
                    ),
                )
            })?;
        let time_ns = nearest_nanos(time_s).ok_or_else(|| {
            file_error(
                path,
                format!("line {line}, column 1: the time {time_text} s is out of range"),
            )
        })?;
        if let Some((previous_ns, previous_line)) = previous
            && time_ns < previous_ns
        {
            return Err(file_error(
                path,
                format!(
                    "line {line}, column 1: the time goes backwards, to {time_text} s after {} s on line {}",
                    format_seconds(previous_ns),
                    previous_line
                ),
            ));
        }
        let mut values = Vec::with_capacity(self.specs.len());
        for spec in &self.specs {
            let text = &self.record[spec.column + 1];
            let value = parse_cell(text, spec.var_type, spec.elements).map_err(|message| {
                file_error(
                    path,
                    format!(
                        "line {line}, column {} (`{}`): {message}",
                        spec.column + 2,
                        self.header.columns[spec.column]
                    ),
                )
            })?;
            values.push(value);
        }
        Ok(Some(Row {
            line,
            time_s,
            time_ns,
            values,
        }))
    }

    /// Moves on to `time_ns`: every row at or before it is read (the last one becomes
    /// the current row).
    fn advance(&mut self, time_ns: i64) -> Result<()> {
        debug_assert!(
            time_ns >= self.position_ns,
            "signal times must not decrease"
        );
        self.position_ns = self.position_ns.max(time_ns);
        while self.next.as_ref().is_some_and(|n| n.time_ns <= time_ns) {
            let next = self.read_row(self.last_read())?;
            self.current = std::mem::replace(&mut self.next, next);
        }
        Ok(())
    }

    /// The values of the used columns at `time_ns` (see the [module
    /// documentation](self)), into `out` (one per spec, in order).
    pub fn sample(&mut self, time_ns: i64, out: &mut [Value]) -> Result<()> {
        self.advance(time_ns)?;
        let t = crate::time::to_seconds(time_ns);
        for (i, (spec, slot)) in self.specs.iter().zip(out.iter_mut()).enumerate() {
            let value = match (&self.current, &self.next) {
                // Before the first row: the first row's value.
                (None, Some(first)) => &first.values[i],
                (Some(row), next) => match (spec.interpolation, next) {
                    (Interpolation::Linear, Some(next)) => {
                        let (Some(v0), Some(v1)) =
                            (row.values[i].as_f64(), next.values[i].as_f64())
                        else {
                            return Err(file_error(
                                &self.header.path,
                                format!(
                                    "column `{}` cannot be interpolated",
                                    self.header.columns[spec.column]
                                ),
                            ));
                        };
                        let v = interpolate(row.time_s, v0, next.time_s, v1, t);
                        *slot = match spec.var_type.kind() {
                            ValueKind::Float32 => Value::Float32(v as f32),
                            _ => Value::Real(v),
                        };
                        continue;
                    }
                    _ => &row.values[i],
                },
                (None, None) => unreachable!("a source has a data row"),
            };
            slot.clone_from(value);
        }
        Ok(())
    }

    /// The first event after `after_ns` and at or before `until_ns`, if any: a time
    /// that two rows share, or where a held column's value changes. The rows before it
    /// are read on the way (the next [`sample`](Self::sample) must not be before
    /// `after_ns`).
    pub fn next_event(&mut self, after_ns: i64, until_ns: i64) -> Result<Option<i64>> {
        self.advance(after_ns)?;
        loop {
            let Some(next) = &self.next else {
                return Ok(None);
            };
            if next.time_ns > until_ns {
                return Ok(None);
            }
            if let Some(current) = &self.current {
                let repeated = current.time_ns == next.time_ns;
                let held_change = self.specs.iter().enumerate().any(|(i, spec)| {
                    spec.interpolation == Interpolation::Hold && current.values[i] != next.values[i]
                });
                if repeated || held_change {
                    return Ok(Some(next.time_ns));
                }
            }
            // Not an event: move past it.
            let time = next.time_ns;
            let following = self.read_row(self.last_read())?;
            self.current = std::mem::replace(&mut self.next, following);
            self.position_ns = time;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    fn spec(column: usize, var_type: VarType, interpolation: Interpolation) -> ColumnSpec {
        ColumnSpec {
            column,
            var_type,
            elements: None,
            interpolation,
        }
    }

    const S: i64 = 1_000_000_000;
    const REAL: VarType = VarType::Fmi2(fmi2::schema::VarType::Real);
    const INTEGER: VarType = VarType::Fmi2(fmi2::schema::VarType::Integer);
    fn t3(t: fmi3::schema::VarType) -> VarType {
        VarType::Fmi3(t)
    }

    #[test]
    fn headers_are_read_with_their_separator() {
        let dir = tempfile::tempdir().unwrap();
        for (text, delimiter) in [
            ("time,u,\"y z\"\n0,1,2\n", b','),
            ("t;u;\"y z\"\n0;1;2\n", b';'),
            ("t\tu\t\"y z\"\n0\t1\t2\n", b'\t'),
        ] {
            let h = SignalHeader::read(&write(dir.path(), "a.csv", text)).unwrap();
            assert_eq!(h.columns, ["u", "y z"]);
            assert_eq!(h.delimiter, delimiter);
        }
        let e = SignalHeader::read(&write(dir.path(), "e.csv", "")).unwrap_err();
        assert!(e.to_string().contains("line 1: the file is empty"), "{e}");
        let e = SignalHeader::read(&write(dir.path(), "d.csv", "time,u,v,u\n")).unwrap_err();
        assert!(
            e.to_string().contains("column 4: `u` is also column 2"),
            "{e}"
        );
        let e = SignalHeader::read(&write(dir.path(), "n.csv", ",u\n")).unwrap_err();
        assert!(e.to_string().contains("no time column"), "{e}");
    }

    #[test]
    fn values_follow_the_rules_between_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(
            dir.path(),
            "s.csv",
            "time,x,n\n1,10,1\n2,20,1\n2,30,5\n4,10,7\n",
        );
        let header = SignalHeader::read(&path).unwrap();
        let specs = vec![
            spec(0, REAL, Interpolation::Linear),
            spec(1, INTEGER, Interpolation::Hold),
        ];
        let mut source = SignalSource::open(&header, specs).unwrap();
        let mut out = vec![Value::Real(0.0), Value::Integer(0)];
        let mut at = |t: i64, source: &mut SignalSource| {
            source.sample(t, &mut out).unwrap();
            (out[0].as_f64().unwrap(), out[1].clone())
        };
        // Before the first row: the first row's values.
        assert_eq!(at(0, &mut source), (10.0, Value::Integer(1)));
        assert_eq!(at(S + S / 2, &mut source), (15.0, Value::Integer(1)));
        // At the repeated time: the second row's values.
        assert_eq!(at(2 * S, &mut source), (30.0, Value::Integer(5)));
        assert_eq!(at(3 * S, &mut source), (20.0, Value::Integer(5)));
        // After the last row: the last row's values.
        assert_eq!(at(9 * S, &mut source), (10.0, Value::Integer(7)));
    }

    #[test]
    fn events_are_repeated_times_and_changes_of_held_columns() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(
            dir.path(),
            "s.csv",
            "time,x,n\n0,0,1\n1,5,1\n2,6,1\n2,7,1\n3,8,2\n4,9,2\n",
        );
        let header = SignalHeader::read(&path).unwrap();
        let specs = vec![
            spec(0, REAL, Interpolation::Linear),
            spec(1, INTEGER, Interpolation::Hold),
        ];
        let mut source = SignalSource::open(&header, specs.clone()).unwrap();
        assert_eq!(source.next_event(0, 10 * S).unwrap(), Some(2 * S));
        assert_eq!(source.next_event(2 * S, 10 * S).unwrap(), Some(3 * S));
        assert_eq!(source.next_event(3 * S, 10 * S).unwrap(), None);
        // Not beyond `until`.
        let mut source = SignalSource::open(&header, specs).unwrap();
        assert_eq!(source.next_event(0, S + S / 2).unwrap(), None);
        let mut out = vec![Value::Real(0.0), Value::Integer(0)];
        source.sample(S + S / 2, &mut out).unwrap();
        assert_eq!(out[0], Value::Real(5.5));
    }

    #[test]
    fn bad_rows_name_the_line_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let cases = [
            (
                "time,x\n0,1\n1,abc\n",
                "line 3, column 2 (`x`): `abc` is not a Real",
            ),
            (
                "time,x\n0,1\n1,nan\n",
                "line 3, column 2 (`x`): `nan` is not a finite number",
            ),
            (
                "time,x\n1,1\n0.5,2\n",
                "line 3, column 1: the time goes backwards",
            ),
            (
                "time,x\n0,1,2\n",
                "line 2: 3 cells, and the header has 2 columns",
            ),
            ("time,x\n", "has a header but no data row"),
            (
                "time,x\ninf,1\n",
                "line 2, column 1 (`time`): `inf` is not a finite number",
            ),
        ];
        for (text, expected) in cases {
            let path = write(dir.path(), "bad.csv", text);
            let header = SignalHeader::read(&path).unwrap();
            let specs = vec![spec(0, REAL, Interpolation::Linear)];
            let result = SignalSource::open(&header, specs).and_then(|mut s| {
                let mut out = vec![Value::Real(0.0)];
                s.sample(10 * S, &mut out)
            });
            let e = result.unwrap_err().to_string();
            assert!(e.contains(expected), "{text:?}: {e}");
        }
    }

    #[test]
    fn integers_are_exact_and_booleans_take_one_rule() {
        assert_eq!(
            parse_cell(
                "18446744073709551615",
                t3(fmi3::schema::VarType::UInt64),
                None
            ),
            Ok(Value::UInt64(u64::MAX))
        );
        assert_eq!(
            parse_cell(
                "-9223372036854775808",
                t3(fmi3::schema::VarType::Int64),
                None
            ),
            Ok(Value::Int64(i64::MIN))
        );
        assert!(parse_cell("1.5", INTEGER, None).is_err());
        assert!(parse_cell("256", t3(fmi3::schema::VarType::UInt8), None).is_err());
        for (text, b) in [("1", true), ("0", false), ("true", true), ("false", false)] {
            assert_eq!(
                parse_cell(text, t3(fmi3::schema::VarType::Boolean), None),
                Ok(Value::Boolean(b))
            );
        }
        assert!(parse_cell("yes", t3(fmi3::schema::VarType::Boolean), None).is_err());
        assert_eq!(
            parse_cell("666f6f", t3(fmi3::schema::VarType::Binary), None),
            Ok(Value::Binary(b"foo".to_vec()))
        );
        assert_eq!(
            parse_cell("1 2 3", REAL, Some(3)),
            Ok(Value::Array(vec![
                Value::Real(1.0),
                Value::Real(2.0),
                Value::Real(3.0)
            ]))
        );
        assert!(parse_cell("1 2", REAL, Some(3)).is_err());
    }
}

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
use std::io::{BufRead, BufReader};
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
        let mut records = Records::new(first_line.as_bytes(), delimiter);
        let read = records
            .next()
            .map_err(|e| file_error(path, format!("line 1: {e}")))?;
        let names: Vec<String> = (0..records.len())
            .map(|i| String::from_utf8_lossy(records.field(i)).into_owned())
            .collect();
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

/// The records of a CSV file, one at a time, for [`SignalSource`].
///
/// A line without a quote, the common case of numeric time series, is split at the
/// separator directly (`memchr`); a line with one goes through `csv-core`, the
/// tokenizer of the `csv` crate, which also takes a quoted field across lines. Both
/// give the same fields; the fast path makes a row cost a third of what the `csv`
/// crate's reader costs, which matters at a million rows.
struct Records<R> {
    input: R,
    delimiter: u8,
    /// The bytes of the current record (its lines).
    bytes: Vec<u8>,
    /// Where each field is: in `bytes`, or in `unquoted` when the record was tokenized.
    fields: Vec<(usize, usize)>,
    tokenized: bool,
    unquoted: Vec<u8>,
    ends: Vec<usize>,
    core: csv_core::Reader,
    /// The line the current record starts on, and the next line to read.
    line: u64,
    next_line: u64,
}

impl<R: BufRead> Records<R> {
    fn new(input: R, delimiter: u8) -> Records<R> {
        Records {
            input,
            delimiter,
            bytes: Vec::with_capacity(256),
            fields: Vec::with_capacity(16),
            tokenized: false,
            unquoted: Vec::new(),
            ends: Vec::new(),
            core: csv_core::ReaderBuilder::new().delimiter(delimiter).build(),
            line: 0,
            next_line: 1,
        }
    }

    /// Appends the next line (with its line end) to `bytes`; `false` at the end.
    fn read_line(&mut self) -> std::io::Result<bool> {
        let n = self.input.read_until(b'\n', &mut self.bytes)?;
        if n > 0 {
            self.next_line += 1;
        }
        Ok(n > 0)
    }

    /// Reads the next record that is not a blank line; `false` at the end of the file.
    fn next(&mut self) -> std::result::Result<bool, String> {
        loop {
            self.bytes.clear();
            self.line = self.next_line;
            if !self.read_line().map_err(|e| e.to_string())? {
                return Ok(false);
            }
            let content = trim_line_end(&self.bytes);
            if content.is_empty() {
                continue;
            }
            if memchr::memchr(b'"', content).is_none() {
                self.tokenized = false;
                self.fields.clear();
                let mut start = 0;
                for at in memchr::memchr_iter(self.delimiter, content) {
                    self.fields.push((start, at));
                    start = at + 1;
                }
                self.fields.push((start, content.len()));
                return Ok(true);
            }
            return self.tokenize().map(|()| true);
        }
    }

    /// Splits a record with quotes with `csv-core`, reading more lines while a quoted
    /// field goes on.
    fn tokenize(&mut self) -> std::result::Result<(), String> {
        use csv_core::ReadRecordResult;
        self.core.reset();
        self.tokenized = true;
        let mut consumed = 0;
        let (mut written, mut ended) = (0, 0);
        loop {
            // A field is never longer than the record's bytes.
            self.unquoted.resize(self.bytes.len() + 1, 0);
            self.ends.resize(self.bytes.len() + 2, 0);
            let (result, nin, nout, nend) = self.core.read_record(
                &self.bytes[consumed..],
                &mut self.unquoted[written..],
                &mut self.ends[ended..],
            );
            consumed += nin;
            written += nout;
            ended += nend;
            match result {
                ReadRecordResult::Record => break,
                ReadRecordResult::InputEmpty => {
                    if !self.read_line().map_err(|e| e.to_string())? {
                        // The end of the file ends the record.
                        let (result, _, nout, nend) = self.core.read_record(
                            &[],
                            &mut self.unquoted[written..],
                            &mut self.ends[ended..],
                        );
                        written += nout;
                        ended += nend;
                        let _ = written;
                        if matches!(result, ReadRecordResult::Record | ReadRecordResult::End) {
                            break;
                        }
                        return Err("a quoted field is not closed".to_string());
                    }
                }
                ReadRecordResult::OutputFull | ReadRecordResult::OutputEndsFull => {}
                ReadRecordResult::End => break,
            }
        }
        self.fields.clear();
        let mut start = 0;
        for &end in &self.ends[..ended] {
            self.fields.push((start, end));
            start = end;
        }
        Ok(())
    }

    fn len(&self) -> usize {
        self.fields.len()
    }

    /// Field `i` of the current record, without the spaces around it.
    fn field(&self, i: usize) -> &[u8] {
        let (start, end) = self.fields[i];
        let bytes = if self.tokenized {
            &self.unquoted
        } else {
            &self.bytes
        };
        bytes[start..end].trim_ascii()
    }
}

/// A line without its `\n` or `\r\n`.
fn trim_line_end(line: &[u8]) -> &[u8] {
    let line = line.strip_suffix(b"\n").unwrap_or(line);
    line.strip_suffix(b"\r").unwrap_or(line)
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

impl Row {
    /// Storage for a row of `columns` values.
    fn empty(columns: usize) -> Row {
        Row {
            line: 0,
            time_s: 0.0,
            time_ns: 0,
            values: vec![Value::Real(0.0); columns],
        }
    }
}

/// A signal file being read as a run advances (see the [module documentation](self)).
pub struct SignalSource {
    header: SignalHeader,
    specs: Vec<ColumnSpec>,
    rows: ReadAhead,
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

/// How many rows [`ReadAhead`] hands over at once, and how many such batches it may
/// hold read before they are taken: what bounds a source's memory.
const BATCH_ROWS: usize = 1024;
const BATCHES_AHEAD: usize = 4;

/// Reads and checks the rows of a signal file: the part of a source that runs on a
/// thread of its own ([`ReadAhead`]).
struct RowParser {
    header: SignalHeader,
    specs: Vec<ColumnSpec>,
    records: Records<BufReader<File>>,
    /// The time and line of the row read last.
    previous: Option<(i64, u64)>,
}

impl RowParser {
    /// Reads the next record; `false` at the end of the file.
    fn read_raw(&mut self) -> Result<bool> {
        self.records
            .next()
            .map_err(|e| file_error(&self.header.path, e))
    }

    /// Cell `j` of the record read last, as text without the spaces around it.
    #[inline]
    fn cell(&self, j: usize, line: u64) -> Result<&str> {
        std::str::from_utf8(self.records.field(j)).map_err(|_| {
            file_error(
                &self.header.path,
                format!("line {line}, column {}: not UTF-8 text", j + 1),
            )
        })
    }

    /// Reads and checks the next data row into `row`, whose values are overwritten in
    /// place; `false` at the end of the file. Its time must not precede the previous
    /// row's.
    fn read_row(&mut self, row: &mut Row) -> Result<bool> {
        let previous = self.previous;
        if !self.read_raw()? {
            return Ok(false);
        }
        let line = self.records.line;
        let path = &self.header.path;
        let expected = self.header.columns.len() + 1;
        if self.records.len() != expected {
            return Err(file_error(
                path,
                format!(
                    "line {line}: {} cells, and the header has {expected} columns",
                    self.records.len()
                ),
            ));
        }
        let time_s = finite_number(self.records.field(0)).ok_or_else(|| {
            file_error(
                path,
                format!(
                    "line {line}, column 1 (`{}`): `{}` is not a finite number of seconds",
                    self.header.time_column,
                    String::from_utf8_lossy(self.records.field(0))
                ),
            )
        })?;
        let time_text = format_args!("{time_s}");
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
        for (spec, slot) in self.specs.iter().zip(row.values.iter_mut()) {
            // The common case, a number of a float column, straight from the bytes.
            if spec.elements.is_none() {
                let bytes = self.records.field(spec.column + 1);
                match (spec.var_type.kind(), finite_number(bytes)) {
                    (ValueKind::Float64, Some(v)) => {
                        *slot = Value::Real(v);
                        continue;
                    }
                    (ValueKind::Float32, Some(v)) => {
                        *slot = Value::Float32(v as f32);
                        continue;
                    }
                    _ => {}
                }
            }
            let text = self.cell(spec.column + 1, line)?;
            *slot = parse_cell(text, spec.var_type, spec.elements).map_err(|message| {
                file_error(
                    &self.header.path,
                    format!(
                        "line {line}, column {} (`{}`): {message}",
                        spec.column + 2,
                        self.header.columns[spec.column]
                    ),
                )
            })?;
        }
        row.line = line;
        row.time_s = time_s;
        row.time_ns = time_ns;
        self.previous = Some((time_ns, line));
        Ok(true)
    }
}

/// What the reading thread hands over.
enum Batch {
    /// The next rows, in file order.
    Rows(Vec<Row>),
    /// The file has no more rows.
    End,
    /// The next row cannot be read: the error names its line and column.
    Failed(Error),
}

/// The rows of a signal file, read and parsed ahead on a thread of their own while the
/// run goes on, at most [`BATCHES_AHEAD`] batches of [`BATCH_ROWS`] ahead: on a machine
/// with a second core, reading a file costs the run little. The batches go back to the
/// reading thread once taken, so rows are parsed into the same memory again (no
/// allocation per row, and none freed on another thread than it was made on). An error
/// reaches the run after the rows before it, where it would have been read.
struct ReadAhead {
    batches: std::sync::mpsc::Receiver<Batch>,
    returns: std::sync::mpsc::Sender<Vec<Row>>,
    batch: Vec<Row>,
    taken: usize,
    finished: bool,
    path: PathBuf,
}

impl ReadAhead {
    fn start(mut parser: RowParser) -> Result<ReadAhead> {
        let path = parser.header.path.clone();
        let (sender, batches) = std::sync::mpsc::sync_channel(BATCHES_AHEAD);
        let (returns, returned) = std::sync::mpsc::channel::<Vec<Row>>();
        let columns = parser.specs.len();
        std::thread::Builder::new()
            .name("signal-reader".to_string())
            .spawn(move || {
                loop {
                    let mut rows = returned
                        .try_recv()
                        .unwrap_or_else(|_| Vec::with_capacity(BATCH_ROWS));
                    let mut filled = 0;
                    let last = loop {
                        if filled == BATCH_ROWS {
                            break None;
                        }
                        if filled == rows.len() {
                            rows.push(Row::empty(columns));
                        }
                        match parser.read_row(&mut rows[filled]) {
                            Ok(true) => filled += 1,
                            Ok(false) => break Some(Batch::End),
                            Err(e) => break Some(Batch::Failed(e)),
                        }
                    };
                    rows.truncate(filled);
                    // The run has gone (it ended, or failed): stop reading.
                    if filled > 0 && sender.send(Batch::Rows(rows)).is_err() {
                        return;
                    }
                    if let Some(last) = last {
                        let _ = sender.send(last);
                        return;
                    }
                }
            })
            .map_err(|e| Error::io(&path, e))?;
        Ok(ReadAhead {
            batches,
            returns,
            batch: Vec::new(),
            taken: 0,
            finished: false,
            path,
        })
    }

    /// Copies the next row into `row`; `false` at the end of the file.
    #[inline]
    fn next_into(&mut self, row: &mut Row) -> Result<bool> {
        loop {
            if let Some(next) = self.batch.get(self.taken) {
                self.taken += 1;
                row.line = next.line;
                row.time_s = next.time_s;
                row.time_ns = next.time_ns;
                for (slot, value) in row.values.iter_mut().zip(&next.values) {
                    slot.assign(value);
                }
                return Ok(true);
            }
            if self.finished {
                return Ok(false);
            }
            let done = std::mem::take(&mut self.batch);
            if done.capacity() > 0 {
                // If the thread has ended, the batch is simply dropped here.
                let _ = self.returns.send(done);
            }
            self.taken = 0;
            match self.batches.recv() {
                Ok(Batch::Rows(rows)) => self.batch = rows,
                Ok(Batch::End) => self.finished = true,
                Ok(Batch::Failed(e)) => {
                    self.finished = true;
                    return Err(e);
                }
                Err(_) => {
                    self.finished = true;
                    return Err(file_error(
                        &self.path,
                        "the thread reading the file stopped".to_string(),
                    ));
                }
            }
        }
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

/// A finite decimal number (`1`, `-0.5`, `2e-3`), read from the bytes of a cell; the
/// same double as `str::parse` gives (both round correctly).
#[inline]
fn finite_number(bytes: &[u8]) -> Option<f64> {
    lexical_core::parse::<f64>(bytes)
        .ok()
        .filter(|v| v.is_finite())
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
        let mut parser = RowParser {
            header: header.clone(),
            specs: specs.clone(),
            records: Records::new(BufReader::with_capacity(1 << 16, file), header.delimiter),
            previous: None,
        };
        // The header row.
        parser.read_raw()?;
        let mut rows = ReadAhead::start(parser)?;
        let mut first = Row::empty(specs.len());
        if !rows.next_into(&mut first)? {
            return Err(file_error(
                &header.path,
                "has a header but no data row".to_string(),
            ));
        }
        Ok(SignalSource {
            header: header.clone(),
            specs,
            rows,
            current: None,
            next: Some(first),
            position_ns: i64::MIN,
        })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.header.path
    }

    /// Makes the next row the current one and takes the row after it, into the
    /// storage of the row that was current.
    fn shift(&mut self) -> Result<()> {
        let mut spare = self
            .current
            .take()
            .unwrap_or_else(|| Row::empty(self.specs.len()));
        let more = self.rows.next_into(&mut spare)?;
        self.current = self.next.take();
        self.next = more.then_some(spare);
        Ok(())
    }

    /// Moves on to `time_ns`: every row at or before it is read (the last one becomes
    /// the current row).
    fn advance(&mut self, time_ns: i64) -> Result<()> {
        debug_assert!(
            self.current.as_ref().is_none_or(|c| time_ns >= c.time_ns),
            "signal times must not go back before a row already passed"
        );
        self.position_ns = self.position_ns.max(time_ns);
        while self.next.as_ref().is_some_and(|n| n.time_ns <= time_ns) {
            self.shift()?;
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
            slot.assign(value);
        }
        Ok(())
    }

    /// The time of the next row not yet reached, if the file has one.
    pub fn next_row_ns(&self) -> Option<i64> {
        self.next.as_ref().map(|row| row.time_ns)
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
            self.shift()?;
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
    fn records_split_quoted_and_unquoted_lines_alike() {
        let text = "a,b\r\n\n1, 2 ,x\n\"q,1\",\"two\nlines\",\"say \"\"hi\"\"\"\n3;4\n";
        let mut records = Records::new(text.as_bytes(), b',');
        let mut all = Vec::new();
        while records.next().unwrap() {
            let fields: Vec<String> = (0..records.len())
                .map(|i| String::from_utf8_lossy(records.field(i)).into_owned())
                .collect();
            all.push((records.line, fields));
        }
        let expected: Vec<(u64, Vec<&str>)> = vec![
            (1, vec!["a", "b"]),
            (3, vec!["1", "2", "x"]),
            (4, vec!["q,1", "two\nlines", "say \"hi\""]),
            (6, vec!["3;4"]),
        ];
        let all: Vec<(u64, Vec<&str>)> = all
            .iter()
            .map(|(l, f)| (*l, f.iter().map(String::as_str).collect()))
            .collect();
        assert_eq!(all, expected);
        // A quote left open at the end of the file ends with it, as the csv crate reads it.
        let mut open = Records::new("\"never closed\n".as_bytes(), b',');
        assert!(open.next().unwrap());
        assert_eq!(open.field(0), b"never closed");
        assert!(!open.next().unwrap());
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

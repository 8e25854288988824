//! The MCAP observer; see [`McapWriter`].
//!
//! # Why protobuf as the binary encoding
//!
//! Foxglove decodes `json`, `protobuf` and `cdr` (`ros2msg`) natively. Protobuf is
//! chosen for the binary encoding because its schema is data, not text to parse: a
//! `FileDescriptorSet` generated here from the modelDescription, with the FMI types
//! mapped one to one (Real `double`, Integer and Enumeration `int32`, Boolean `bool`,
//! String `string`; FMI 3.0 Float32 `float`, Float64 `double`, Int8/Int16/Int32
//! `int32`, UInt8/UInt16/UInt32 `uint32`, Int64 and Enumeration `int64`, UInt64
//! `uint64`, Binary `bytes`, arrays `repeated`, numbers packed) and, per field, the `json_name` option to carry the FMI name
//! unchanged. A ROS 2 message definition could not keep upper-case names such as
//! `Float64_continuous_input` at all (ROS 2 field names are lower case), so every
//! such name would be changed with nothing in the schema to say what it was. Protobuf
//! field names are identifiers, so names such as `der(x)` or `arm.angle` are still
//! mapped ([`protobuf_field_name`]), and `json_name` keeps the original.

use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};
use serde_json::{Map, Value as Json, json};

use super::{LogEntry, Observer, Point, RunEnd, RunSetup, push_json_value};
use crate::error::{Error, Result};
use crate::import::{Dimension, ModelDescription, Status, Value, ValueKind, Variable};
use crate::output::OutputFile;

/// How the instances' messages are encoded (`cosim run --encoding`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// `json` with a `jsonschema` schema: readable by any script; the default.
    #[default]
    Json,
    /// `protobuf` with a `FileDescriptorSet` schema: several times smaller and
    /// cheaper to write.
    Protobuf,
}

impl Encoding {
    /// Every encoding, by its name.
    pub const ALL: [Encoding; 2] = [Encoding::Json, Encoding::Protobuf];

    /// The name: `json` or `protobuf` (also the MCAP message encoding).
    pub fn as_str(self) -> &'static str {
        match self {
            Encoding::Json => "json",
            Encoding::Protobuf => "protobuf",
        }
    }

    /// The encoding of a name.
    pub fn parse(name: &str) -> Option<Encoding> {
        Encoding::ALL.into_iter().find(|e| e.as_str() == name)
    }

    /// The chunk compression that goes with the encoding: zstd (level
    /// [`MCAP_ZSTD_LEVEL`]) for JSON, whose digits compress to a fifth; none for
    /// protobuf, whose eight-byte doubles barely compress (the default run's file is
    /// about two thirds of the uncompressed size with zstd) while compressing would
    /// cost more than the whole unlogged run.
    pub fn compression(self) -> Option<mcap::Compression> {
        match self {
            Encoding::Json => Some(mcap::Compression::Zstd),
            Encoding::Protobuf => None,
        }
    }
}

impl std::fmt::Display for Encoding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The protobuf package of the instance messages.
pub const PROTOBUF_PACKAGE: &str = "fmi";

/// A protobuf identifier for an FMI name, by one rule: every character that is not an
/// ASCII letter, digit or `_` becomes `_`, and a name that does not start with a
/// letter gets the prefix `f_` (`der(x)` is `der_x_`, `arm.angle` is `arm_angle`,
/// `2nd` is `f_2nd`). `taken` holds the names given so far; a name already taken gets
/// `_2`, `_3`, ... appended. The FMI name itself stays in the field's `json_name`.
pub fn protobuf_field_name(
    fmi_name: &str,
    taken: &mut std::collections::HashSet<String>,
) -> String {
    let mut name: String = fmi_name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if !name.starts_with(|c: char| c.is_ascii_alphabetic()) {
        name.insert_str(0, "f_");
    }
    let mut candidate = name.clone();
    let mut n = 2;
    while !taken.insert(candidate.clone()) {
        candidate = format!("{name}_{n}");
        n += 1;
    }
    candidate
}

/// The protobuf type of the values of a kind.
fn protobuf_type(kind: ValueKind) -> Type {
    match kind {
        ValueKind::Float64 => Type::Double,
        ValueKind::Float32 => Type::Float,
        ValueKind::Int8 | ValueKind::Int16 | ValueKind::Int32 => Type::Int32,
        ValueKind::UInt8 | ValueKind::UInt16 | ValueKind::UInt32 => Type::Uint32,
        ValueKind::Int64 => Type::Int64,
        ValueKind::UInt64 => Type::Uint64,
        ValueKind::Boolean | ValueKind::Clock => Type::Bool,
        ValueKind::String => Type::String,
        ValueKind::Binary => Type::Bytes,
    }
}

/// The protobuf schema of an instance's messages: the fully qualified message name
/// (`fmi.<modelName>`, the name mapped as a field name is) and the serialized
/// `FileDescriptorSet` that declares it, one field per recorded variable, numbered
/// from 1 in the order of the record, `json_name` the FMI name. Proto3; every field
/// is written in every message.
pub fn instance_protobuf_schema<'a>(
    model: &ModelDescription,
    variables: impl IntoIterator<Item = &'a Variable>,
) -> (String, Vec<u8>) {
    let message = protobuf_field_name(&model.model_name, &mut Default::default());
    let mut taken = std::collections::HashSet::new();
    let fields = variables
        .into_iter()
        .enumerate()
        .map(|(i, v)| FieldDescriptorProto {
            name: Some(protobuf_field_name(&v.name, &mut taken)),
            number: Some(i as i32 + 1),
            label: Some(if v.is_array() {
                Label::Repeated
            } else {
                Label::Optional
            } as i32),
            r#type: Some(protobuf_type(v.var_type.kind()) as i32),
            json_name: Some(v.name.clone()),
            ..Default::default()
        })
        .collect();
    let file = FileDescriptorProto {
        name: Some(format!("{PROTOBUF_PACKAGE}/{message}.proto")),
        package: Some(PROTOBUF_PACKAGE.to_string()),
        message_type: vec![DescriptorProto {
            name: Some(message.clone()),
            field: fields,
            ..Default::default()
        }],
        syntax: Some("proto3".to_string()),
        ..Default::default()
    };
    let set = FileDescriptorSet { file: vec![file] };
    (format!("{PROTOBUF_PACKAGE}.{message}"), set.encode_to_vec())
}

/// The protobuf key of field `number` for variable `v` (the field number and the
/// wire type, as a varint), rendered once per variable. An array of numbers is
/// packed (one length-delimited record); an array of strings or bytes repeats the
/// key before every element.
fn protobuf_key(number: u32, v: &Variable) -> Vec<u8> {
    use prost::encoding::{WireType, encode_key};
    let kind = v.var_type.kind();
    let wire_type = match kind {
        _ if v.is_array() => WireType::LengthDelimited,
        ValueKind::Float64 => WireType::SixtyFourBit,
        ValueKind::Float32 => WireType::ThirtyTwoBit,
        ValueKind::String | ValueKind::Binary => WireType::LengthDelimited,
        _ => WireType::Varint,
    };
    let mut key = Vec::with_capacity(5);
    encode_key(number, wire_type, &mut key);
    key
}

/// Appends one value after its pre-rendered [`protobuf_key`], in protobuf's wire
/// format (what `prost::encoding` writes for a `double`, `int32`, `bool` or
/// `string` field).
#[inline]
fn push_protobuf_value(buf: &mut Vec<u8>, key: &[u8], value: &Value) {
    use prost::encoding::{encode_varint, encoded_len_varint};
    match value {
        // The FMI 2.0 types first, written inline: this is on the path of every
        // logged value.
        Value::Real(v) => {
            buf.extend_from_slice(key);
            buf.extend_from_slice(&v.to_le_bytes());
        }
        // int32 is sign-extended to 64 bits on the wire.
        Value::Integer(v) => {
            buf.extend_from_slice(key);
            encode_varint(i64::from(*v) as u64, buf);
        }
        Value::Boolean(v) => {
            buf.extend_from_slice(key);
            buf.push(u8::from(*v));
        }
        Value::Array(items) => {
            if matches!(items.first(), Some(Value::String(_) | Value::Binary(_))) {
                for item in items {
                    push_protobuf_value(buf, key, item);
                }
            } else {
                // Packed: the key, the length of the elements, the elements.
                buf.extend_from_slice(key);
                let len: usize = items
                    .iter()
                    .map(|item| match item {
                        Value::Real(_) => 8,
                        Value::Float32(_) => 4,
                        other => encoded_len_varint(protobuf_varint(other)),
                    })
                    .sum();
                encode_varint(len as u64, buf);
                for item in items {
                    push_protobuf_scalar(buf, item);
                }
            }
        }
        scalar => {
            buf.extend_from_slice(key);
            push_protobuf_scalar(buf, scalar);
        }
    }
}

/// The varint of an integer or Boolean value as protobuf writes it: `int32` and
/// `int64` as two's complement in 64 bits, unsigned types as they are.
fn protobuf_varint(value: &Value) -> u64 {
    match value {
        Value::Integer(v) => i64::from(*v) as u64,
        Value::Int8(v) => i64::from(*v) as u64,
        Value::Int16(v) => i64::from(*v) as u64,
        Value::Int64(v) => *v as u64,
        Value::UInt8(v) => u64::from(*v),
        Value::UInt16(v) => u64::from(*v),
        Value::UInt32(v) => u64::from(*v),
        Value::UInt64(v) => *v,
        Value::Boolean(v) => u64::from(*v),
        _ => 0,
    }
}

/// One scalar after its key: fixed 64 or 32 bits for floats, a varint for integers
/// and Booleans, length and bytes for strings and binaries.
fn push_protobuf_scalar(buf: &mut Vec<u8>, value: &Value) {
    use prost::encoding::encode_varint;
    match value {
        Value::Real(v) => buf.extend_from_slice(&v.to_le_bytes()),
        Value::Float32(v) => buf.extend_from_slice(&v.to_le_bytes()),
        Value::Boolean(v) => buf.push(u8::from(*v)),
        Value::String(v) => {
            encode_varint(v.len() as u64, buf);
            buf.extend_from_slice(v.as_bytes());
        }
        Value::Binary(v) => {
            encode_varint(v.len() as u64, buf);
            buf.extend_from_slice(v);
        }
        // Only scalars get here; an array's elements are written by the caller.
        Value::Array(_) => {}
        other => encode_varint(protobuf_varint(other), buf),
    }
}

/// The JSON Schema of `foxglove.Log` (the fields Foxglove's Log panel reads).
pub const FOXGLOVE_LOG_SCHEMA: &str = r#"{
  "title": "foxglove.Log",
  "description": "A log message",
  "type": "object",
  "properties": {
    "timestamp": {
      "type": "object",
      "title": "time",
      "description": "Timestamp of log message",
      "properties": {
        "sec": { "type": "integer", "minimum": 0 },
        "nsec": { "type": "integer", "minimum": 0, "maximum": 999999999 }
      }
    },
    "level": {
      "title": "foxglove.LogLevel",
      "description": "Log level",
      "oneOf": [
        { "title": "UNKNOWN", "const": 0 },
        { "title": "DEBUG", "const": 1 },
        { "title": "INFO", "const": 2 },
        { "title": "WARNING", "const": 3 },
        { "title": "ERROR", "const": 4 },
        { "title": "FATAL", "const": 5 }
      ]
    },
    "message": { "type": "string", "description": "Log message" },
    "name": { "type": "string", "description": "Process or node name" },
    "file": { "type": "string", "description": "Filename" },
    "line": { "type": "integer", "minimum": 0, "description": "Line number in the file" }
  },
  "required": ["timestamp", "level", "message", "name", "file", "line"]
}"#;

/// The `foxglove.LogLevel` of an FMI status.
fn log_level(status: Status) -> u8 {
    match status {
        Status::Ok | Status::Pending => 2,
        Status::Warning => 3,
        Status::Discard | Status::Error => 4,
        Status::Fatal => 5,
    }
}

fn json_type(kind: ValueKind) -> &'static str {
    match kind {
        ValueKind::Float64 | ValueKind::Float32 => "number",
        ValueKind::Boolean | ValueKind::Clock => "boolean",
        ValueKind::String | ValueKind::Binary => "string",
        _ => "integer",
    }
}

/// An integer as exact JSON (the bounds of Int64 and UInt64 included).
fn json_integer(n: i128) -> Json {
    if let Ok(n) = i64::try_from(n) {
        json!(n)
    } else if let Ok(n) = u64::try_from(n) {
        json!(n)
    } else {
        Json::Null
    }
}

/// The JSON Schema of an instance's messages: an object with one property per
/// recorded variable, carrying its JSON type (`number`, `integer` with the FMI 3.0
/// type's `minimum` and `maximum`, `boolean`, `string`; an FMI 3.0 array is `array`
/// with the element type as `items` and `fmiDimensions`, each a size or the name of
/// the structural parameter that gives it), description, FMI type (`fmiType`, the
/// element name in its standard), causality and unit. Binary is a `string` of
/// lowercase hexadecimal (`contentEncoding` `base16`). Keys are sorted, so the text
/// is reproducible.
pub fn instance_json_schema<'a>(
    model: &ModelDescription,
    variables: impl IntoIterator<Item = &'a Variable>,
) -> String {
    let mut properties = Map::new();
    let mut required = Vec::new();
    for v in variables {
        let mut p = Map::new();
        let kind = v.var_type.kind();
        let mut element = Map::new();
        element.insert("type".into(), json!(json_type(kind)));
        if let Some((min, max)) = match v.var_type {
            crate::import::VarType::Fmi3(t) => t.integer_range(),
            crate::import::VarType::Fmi2(_) => None,
        } {
            // Int64 and UInt64 bounds are exact JSON integers.
            element.insert("minimum".into(), json_integer(min));
            element.insert("maximum".into(), json_integer(max));
        }
        let mut description = v.description.clone().unwrap_or_default();
        if kind == ValueKind::Binary {
            element.insert("contentEncoding".into(), json!("base16"));
            description = if description.is_empty() {
                "bytes as lowercase hexadecimal".to_string()
            } else {
                format!("{description} (bytes as lowercase hexadecimal)")
            };
        }
        if v.is_array() {
            p.insert("type".into(), json!("array"));
            p.insert("items".into(), Json::Object(element));
            let dims: Vec<Json> = v
                .dimensions
                .iter()
                .map(|d| match d {
                    Dimension::Fixed(n) => json!(n),
                    Dimension::Variable(i) => json!(model.variables[*i].name),
                })
                .collect();
            p.insert("fmiDimensions".into(), Json::Array(dims));
        } else {
            p.extend(element);
        }
        if let Some(unit) = &v.unit {
            p.insert("unit".into(), json!(unit));
            description = if description.is_empty() {
                format!("[{unit}]")
            } else {
                format!("{description} [{unit}]")
            };
        }
        if !description.is_empty() {
            p.insert("description".into(), json!(description));
        }
        p.insert("fmiType".into(), json!(v.var_type.as_str()));
        p.insert("causality".into(), json!(v.causality_name()));
        properties.insert(v.name.clone(), Json::Object(p));
        required.push(json!(v.name));
    }
    let mut schema = Map::new();
    schema.insert(
        "$schema".into(),
        json!("https://json-schema.org/draft/2020-12/schema"),
    );
    schema.insert("title".into(), json!(model.model_name));
    if let Some(d) = &model.description {
        schema.insert("description".into(), json!(d));
    }
    schema.insert("type".into(), json!("object"));
    schema.insert("properties".into(), Json::Object(properties));
    schema.insert("required".into(), Json::Array(required));
    schema.insert("additionalProperties".into(), json!(false));
    serde_json::to_string_pretty(&Json::Object(schema)).unwrap_or_default()
}

/// The zstd level of the chunks. Level 1 (zstd's `fast` strategy) compresses this
/// log of 17-digit numbers both faster and smaller than the default level 3
/// (`cosim bench` measures the whole cost of logging).
pub const MCAP_ZSTD_LEVEL: u32 = 1;

/// The `library` field of the MCAP header.
pub const MCAP_LIBRARY: &str = concat!("cosim ", env!("CARGO_PKG_VERSION"));

struct Channel {
    id: u16,
    /// The instance whose values it carries.
    instance: usize,
    /// The positions of its values in the instance's record, when the run records a
    /// selection; `None`: all of them, in order.
    positions: Option<Vec<usize>>,
    /// For each variable it carries, pre-rendered: `"name":` (JSON) or its field key
    /// (protobuf).
    keys: Vec<Vec<u8>>,
}

/// Writes a run to MCAP.
///
/// Layout of the file:
///
/// - one channel per instance, topic `/<instance>`, message encoding `json`, with a
///   `jsonschema` schema generated from the modelDescription ([`instance_json_schema`]),
///   or with [`Encoding::Protobuf`] message encoding `protobuf` and a
///   `FileDescriptorSet` schema ([`instance_protobuf_schema`]); one message per
///   communication point holding every input and output by name,
///   `log_time = publish_time = t_k` in ns (for a run that starts before 0, the time
///   since the start, with the metadata key `log_time_origin` saying so) and
///   `sequence = k`;
/// - `/log`, schema `foxglove.Log` ([`FOXGLOVE_LOG_SCHEMA`]): FMU log messages, with
///   the instance as `name` and the FMI log category as `file` (JSON in either
///   encoding: the log is a handful of messages);
/// - a metadata record `cosim` with the resolved scenario (TOML), the GUIDs and the
///   harness version.
///
/// The file is chunked and, with JSON messages, zstd-compressed (level 1,
/// single-threaded, so the bytes do not depend on the machine's core count; protobuf
/// chunks are not compressed, see [`Encoding::compression`]), and it holds no
/// wall-clock time: the same scenario gives the same bytes.
///
/// Call [`finish`](Self::finish) (the master does, through [`Observer::finish`]) to
/// write the summary section and see any error; dropping an unfinished writer
/// finishes it as a backstop and ignores errors.
pub struct McapWriter<W: Write + Seek = OutputFile> {
    path: PathBuf,
    /// What finishing does to the finished writer, told whether a point was
    /// recorded: puts a file in place, or abandons it.
    complete: fn(&mut W, bool) -> Result<()>,
    /// Whether a point has been recorded.
    recorded: bool,
    writer: Option<mcap::Writer<W>>,
    finished: Option<W>,
    channels: Vec<Channel>,
    log_channel: u16,
    log_sequence: u32,
    buffer: Vec<u8>,
    encoding: Encoding,
    /// The simulation time of MCAP time 0: 0, or a negative start time (MCAP times
    /// are unsigned).
    time_origin_ns: i64,
}

impl McapWriter<OutputFile> {
    /// Writes `path` as an [`OutputFile`]: the file appears, whole, when the
    /// writer is finished (also after a failed run, with the points up to the
    /// failure; a run that failed before its first point leaves an existing file
    /// as it was, see [`OutputFile::complete`]); its directory is created if needed.
    /// JSON messages.
    pub fn create(path: &Path) -> Result<Self> {
        McapWriter::create_with(path, Encoding::Json)
    }

    /// [`create`](Self::create) with the instances' messages in `encoding`.
    pub fn create_with(path: &Path, encoding: Encoding) -> Result<Self> {
        let file = OutputFile::create(path)?;
        // A device or FIFO cannot seek: the chunks are then assembled in memory and
        // written whole, the same bytes.
        let seeking = file.is_seekable();
        let mut writer = McapWriter::with_options(file, path, encoding, seeking)?;
        writer.complete = OutputFile::complete;
        Ok(writer)
    }
}

impl<W: Write + Seek> McapWriter<W> {
    /// Writes MCAP to `out`; `name` identifies it in error messages. JSON messages.
    pub fn new(out: W, name: &Path) -> Result<Self> {
        McapWriter::with_encoding(out, name, Encoding::Json)
    }

    /// [`new`](Self::new) with the instances' messages in `encoding`.
    pub fn with_encoding(out: W, name: &Path, encoding: Encoding) -> Result<Self> {
        McapWriter::with_options(out, name, encoding, true)
    }

    /// [`with_encoding`](Self::with_encoding), seeking `out` or not: an `out` that
    /// cannot seek must answer only `SeekFrom::Current(0)`, as a device or FIFO
    /// [`OutputFile`] does.
    pub fn with_options(out: W, name: &Path, encoding: Encoding, seeking: bool) -> Result<Self> {
        let writer = mcap::WriteOptions::new()
            .compression(encoding.compression())
            .compression_level(MCAP_ZSTD_LEVEL)
            .compression_threads(0)
            .library(MCAP_LIBRARY)
            .disable_seeking(!seeking)
            .create(out)
            .map_err(|source| Error::Mcap {
                path: name.to_owned(),
                source,
            })?;
        Ok(McapWriter {
            path: name.to_owned(),
            complete: |_, _| Ok(()),
            recorded: false,
            writer: Some(writer),
            finished: None,
            channels: Vec::new(),
            log_channel: 0,
            log_sequence: 0,
            buffer: Vec::with_capacity(1024),
            encoding,
            time_origin_ns: 0,
        })
    }

    fn mcap_error(&self, source: mcap::McapError) -> Error {
        Error::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    fn writer(&mut self) -> Result<&mut mcap::Writer<W>> {
        let path = self.path.clone();
        self.writer.as_mut().ok_or_else(|| Error::Observer {
            observer: path.display().to_string(),
            message: "the MCAP writer is already finished".to_string(),
        })
    }

    /// Writes the summary section and flushes. Idempotent.
    pub fn finish(&mut self) -> Result<()> {
        let Some(mut writer) = self.writer.take() else {
            return Ok(());
        };
        writer.finish().map_err(|e| self.mcap_error(e))?;
        let mut out = writer.into_inner();
        out.flush().map_err(|e| Error::io(&self.path, e))?;
        let completed = (self.complete)(&mut out, self.recorded);
        self.finished = Some(out);
        completed
    }

    /// Finishes and returns the underlying writer (a `Cursor<Vec<u8>>`, say).
    pub fn into_inner(mut self) -> Result<W> {
        self.finish()?;
        Ok(self
            .finished
            .take()
            .unwrap_or_else(|| unreachable!("finish() stores the writer")))
    }

    /// An MCAP time (unsigned nanoseconds) for the simulation time `time_ns`: the same
    /// number, or, for a run that starts before 0, the time since its start.
    fn mcap_time(&self, time_ns: i64) -> u64 {
        time_ns.saturating_sub(self.time_origin_ns).max(0) as u64
    }

    fn write_log(
        &mut self,
        time_ns: i64,
        name: &str,
        status: Status,
        category: &str,
        text: &str,
    ) -> Result<()> {
        let time_ns = self.mcap_time(time_ns);
        let record = json!({
            "timestamp": {
                "sec": time_ns / 1_000_000_000,
                "nsec": time_ns % 1_000_000_000,
            },
            "level": log_level(status),
            "message": text,
            "name": name,
            "file": category,
            "line": 0,
        });
        let data = serde_json::to_vec(&record).unwrap_or_default();
        let header = mcap::records::MessageHeader {
            channel_id: self.log_channel,
            sequence: self.log_sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.log_sequence = self.log_sequence.wrapping_add(1);
        let result = self.writer()?.write_to_known_channel(&header, &data);
        result.map_err(|e| self.mcap_error(e))
    }
}

/// One message of a channel: each key followed by its value.
#[inline]
fn encode<'a>(
    buffer: &mut Vec<u8>,
    encoding: Encoding,
    keys: &[Vec<u8>],
    values: impl Iterator<Item = &'a Value>,
) {
    match encoding {
        Encoding::Json => {
            buffer.push(b'{');
            for (i, (key, value)) in keys.iter().zip(values).enumerate() {
                if i > 0 {
                    buffer.push(b',');
                }
                buffer.extend_from_slice(key);
                push_json_value(buffer, value);
            }
            buffer.push(b'}');
        }
        Encoding::Protobuf => {
            for (key, value) in keys.iter().zip(values) {
                push_protobuf_value(buffer, key, value);
            }
        }
    }
}

impl<W: Write + Seek> Observer for McapWriter<W> {
    fn start(&mut self, setup: &RunSetup) -> Result<()> {
        self.time_origin_ns = setup.grid.start_ns.min(0);
        let no_metadata = BTreeMap::new();
        let mut channels = Vec::new();
        let encoding = self.encoding;
        for (index, instance) in setup.instances.iter().enumerate() {
            let model = &instance.model_description;
            // With a selection, the instance's selected variables in the order given
            // (an instance with none gets no channel).
            let positions: Option<Vec<usize>> = setup.selection.as_ref().map(|slots| {
                slots
                    .iter()
                    .filter(|slot| slot.instance == index)
                    .map(|slot| slot.position)
                    .collect()
            });
            if positions.as_ref().is_some_and(Vec::is_empty) {
                continue;
            }
            let variables: Vec<&Variable> = match &positions {
                None => instance.recorded_variables().collect(),
                Some(positions) => positions
                    .iter()
                    .map(|&p| &model.variables[instance.recorded[p]])
                    .collect(),
            };
            let (schema_name, schema_encoding, schema) = match encoding {
                Encoding::Json => (
                    model.model_name.clone(),
                    "jsonschema",
                    instance_json_schema(model, variables.iter().copied()).into_bytes(),
                ),
                Encoding::Protobuf => {
                    let (name, data) = instance_protobuf_schema(model, variables.iter().copied());
                    (name, "protobuf", data)
                }
            };
            let writer = self.writer()?;
            let result = writer
                .add_schema(&schema_name, schema_encoding, &schema)
                .and_then(|schema_id| {
                    writer.add_channel(
                        schema_id,
                        &format!("/{}", instance.name),
                        encoding.as_str(),
                        &no_metadata,
                    )
                });
            let id = result.map_err(|e| self.mcap_error(e))?;
            let keys = (1..)
                .zip(variables)
                .map(|(number, v)| match encoding {
                    Encoding::Json => {
                        let mut key = serde_json::to_vec(&v.name).unwrap_or_default();
                        key.push(b':');
                        key
                    }
                    Encoding::Protobuf => protobuf_key(number, v),
                })
                .collect();
            channels.push(Channel {
                id,
                instance: index,
                positions,
                keys,
            });
        }
        self.channels = channels;
        let writer = self.writer()?;
        let result = writer
            .add_schema("foxglove.Log", "jsonschema", FOXGLOVE_LOG_SCHEMA.as_bytes())
            .and_then(|schema_id| writer.add_channel(schema_id, "/log", "json", &no_metadata));
        self.log_channel = result.map_err(|e| self.mcap_error(e))?;
        let mut metadata = setup.metadata.clone();
        if self.time_origin_ns < 0 {
            metadata.insert(
                "log_time_origin".to_string(),
                format!(
                    "log_time 0 is t = {} s: the run starts before 0, and MCAP times are unsigned",
                    crate::time::format_seconds(self.time_origin_ns)
                ),
            );
        }
        let metadata = mcap::records::Metadata {
            name: "cosim".to_string(),
            metadata,
        };
        let result = self.writer()?.write_metadata(&metadata);
        result.map_err(|e| self.mcap_error(e))
    }

    fn record(&mut self, point: &Point<'_>) -> Result<()> {
        self.recorded = true;
        let mut buffer = std::mem::take(&mut self.buffer);
        for channel in &self.channels {
            let values = &point.values[channel.instance];
            buffer.clear();
            match &channel.positions {
                None => encode(&mut buffer, self.encoding, &channel.keys, values.iter()),
                Some(positions) => encode(
                    &mut buffer,
                    self.encoding,
                    &channel.keys,
                    positions.iter().map(|&p| &values[p]),
                ),
            }
            let header = mcap::records::MessageHeader {
                channel_id: channel.id,
                // MCAP sequences are 32 bits; they wrap after 4e9 points.
                sequence: point.index as u32,
                log_time: self.mcap_time(point.time_ns),
                publish_time: self.mcap_time(point.time_ns),
            };
            let Some(writer) = self.writer.as_mut() else {
                break;
            };
            if let Err(e) = writer.write_to_known_channel(&header, &buffer) {
                self.buffer = buffer;
                return Err(self.mcap_error(e));
            }
        }
        self.buffer = buffer;
        Ok(())
    }

    fn log(&mut self, entry: &LogEntry<'_>) -> Result<()> {
        let m = entry.message;
        self.write_log(
            entry.time_ns,
            entry.instance,
            m.status,
            &m.category,
            &m.message,
        )
    }

    fn finish(&mut self, end: &RunEnd) -> Result<()> {
        let _ = end;
        McapWriter::finish(self)
    }
}

impl<W: Write + Seek> Drop for McapWriter<W> {
    fn drop(&mut self) {
        let _ = McapWriter::finish(self);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_disk_is_named_in_the_error() {
        // /dev/full refuses every write with ENOSPC.
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let mut writer =
            McapWriter::new(std::io::BufWriter::new(full), Path::new("/dev/full")).unwrap();
        let e = writer.finish().unwrap_err().to_string();
        assert!(e.contains("No space left on device"), "{e}");
    }

    #[test]
    fn protobuf_names_follow_one_rule_and_never_collide() {
        let mut taken = std::collections::HashSet::new();
        let names: Vec<String> = [
            "der(x)",
            "arm.angle",
            "arm_angle",
            "2nd",
            "Float64_in",
            "arm.angle",
        ]
        .iter()
        .map(|n| protobuf_field_name(n, &mut taken))
        .collect();
        assert_eq!(
            names,
            [
                "der_x_",
                "arm_angle",
                "arm_angle_2",
                "f_2nd",
                "Float64_in",
                "arm_angle_3"
            ]
        );
    }

    #[test]
    fn the_protobuf_schema_keeps_the_fmi_names_and_types() {
        let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="My Model" guid="g">
<CoSimulation modelIdentifier="M"/><ModelVariables>
<ScalarVariable name="der(x)" valueReference="0" causality="output"><Real/></ScalarVariable>
<ScalarVariable name="n" valueReference="1" causality="output" variability="discrete"><Integer/></ScalarVariable>
<ScalarVariable name="on" valueReference="2" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
<ScalarVariable name="s" valueReference="3" causality="input" variability="discrete"><String start=""/></ScalarVariable>
</ModelVariables></fmiModelDescription>"#;
        let md = ModelDescription::parse(Path::new("m.fmu"), xml).unwrap();
        let (name, data) = instance_protobuf_schema(&md, &md.variables);
        assert_eq!(name, "fmi.My_Model");
        let set = FileDescriptorSet::decode(data.as_slice()).unwrap();
        let message = &set.file[0].message_type[0];
        let fields: Vec<(&str, &str, i32, Type)> = message
            .field
            .iter()
            .map(|f| (f.name(), f.json_name(), f.number(), f.r#type()))
            .collect();
        assert_eq!(
            fields,
            [
                ("der_x_", "der(x)", 1, Type::Double),
                ("n", "n", 2, Type::Int32),
                ("on", "on", 3, Type::Bool),
                ("s", "s", 4, Type::String),
            ]
        );
        // A message: every field, in order, with protobuf's wire format.
        let mut buf = Vec::new();
        for (number, value) in (1..).zip([
            Value::Real(0.5),
            Value::Integer(-1),
            Value::Boolean(true),
            Value::String("é".into()),
        ]) {
            let v = &md.variables[number as usize - 1];
            push_protobuf_value(&mut buf, &protobuf_key(number, v), &value);
        }
        // prost's own encoders write the same bytes.
        let mut by_prost = Vec::new();
        prost::encoding::double::encode(1, &0.5, &mut by_prost);
        prost::encoding::int32::encode(2, &-1, &mut by_prost);
        prost::encoding::bool::encode(3, &true, &mut by_prost);
        prost::encoding::string::encode(4, &"é".to_string(), &mut by_prost);
        assert_eq!(buf, by_prost);
        let mut expected = vec![0x09];
        expected.extend_from_slice(&0.5f64.to_le_bytes());
        expected.extend_from_slice(&[
            0x10, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01,
        ]);
        expected.extend_from_slice(&[0x18, 0x01, 0x22, 0x02, 0xc3, 0xa9]);
        assert_eq!(buf, expected);
    }
}

//! The serialized FMU state: a small, versioned, checksummed byte format.
//!
//! Layout (little-endian):
//!
//! | field | bytes |
//! |---|---|
//! | magic: `FMI2STAT` from the FMI 2.0 build, `FMI3STAT` from the FMI 3.0 build | 8 |
//! | format version (1) | 2 |
//! | GUID: length, UTF-8 | 2 + n |
//! | model identifier: length, UTF-8 | 2 + n |
//! | state-machine state | 2 |
//! | time, stop time (NaN: none), last successful time | 3 × 8 |
//! | flags (bit 0: terminated by the model) | 1 |
//! | settable variables: count, then per variable a type tag (0 Real, 1 Integer, 2 Boolean) and its value (8, 4 or 1 bytes) | 4 + … |
//! | model-internal state: count, then `f64` words | 4 + 8 n |
//! | CRC-32 of everything above | 4 |
//!
//! Settable variables (parameters and inputs) are stored by value in table order and
//! restored through the table's setters, so derived model data is rebuilt exactly as
//! when an importer sets them. What the table does not hold (the integrator state,
//! previous samples) is the model's internal state ([`crate::FmuModel::internal_state`]).
//!
//! A state names the standard that wrote it, and each build refuses the other's: the
//! two state machines name and allow their states differently, so a state saved
//! through one API is not a state of the other's instance.

use crate::state::{ModelState, Standard};

/// The magic that starts a state written through `standard`'s API.
fn magic(standard: Standard) -> &'static [u8; 8] {
    match standard {
        Standard::Fmi2 => b"FMI2STAT",
        Standard::Fmi3 => b"FMI3STAT",
    }
}

fn standard_name(standard: Standard) -> &'static str {
    match standard {
        Standard::Fmi2 => "FMI 2.0",
        Standard::Fmi3 => "FMI 3.0",
    }
}
/// The format version written by this build.
pub const FORMAT_VERSION: u16 = 1;

/// A value of a settable variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StoredValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// Everything an FMU state holds, decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// The standard whose API saved the state.
    pub standard: Standard,
    pub guid: String,
    pub model_identifier: String,
    pub state: ModelState,
    pub time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
    pub terminated_by_model: bool,
    pub values: Vec<StoredValue>,
    pub internal: Vec<f64>,
}

const STATES: [ModelState; 9] = [
    ModelState::Instantiated,
    ModelState::InitializationMode,
    ModelState::EventMode,
    ModelState::ContinuousTimeMode,
    ModelState::StepComplete,
    ModelState::StepFailed,
    ModelState::StepCanceled,
    ModelState::Terminated,
    ModelState::Error,
];

fn put_str(out: &mut Vec<u8>, s: &str) {
    let bytes = s.as_bytes();
    let len = u16::try_from(bytes.len()).unwrap_or(u16::MAX);
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&bytes[..len as usize]);
}

impl Snapshot {
    /// Encodes the snapshot.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(128 + 9 * self.values.len() + 8 * self.internal.len());
        out.extend_from_slice(magic(self.standard));
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        put_str(&mut out, &self.guid);
        put_str(&mut out, &self.model_identifier);
        out.extend_from_slice(&(self.state as u16).to_le_bytes());
        for t in [
            self.time,
            self.stop_time.unwrap_or(f64::NAN),
            self.last_successful_time,
        ] {
            out.extend_from_slice(&t.to_le_bytes());
        }
        out.push(u8::from(self.terminated_by_model));
        out.extend_from_slice(&(self.values.len() as u32).to_le_bytes());
        for v in &self.values {
            match *v {
                StoredValue::Real(x) => {
                    out.push(0);
                    out.extend_from_slice(&x.to_le_bytes());
                }
                StoredValue::Integer(i) => {
                    out.push(1);
                    out.extend_from_slice(&i.to_le_bytes());
                }
                StoredValue::Boolean(b) => {
                    out.push(2);
                    out.push(u8::from(b));
                }
            }
        }
        out.extend_from_slice(&(self.internal.len() as u32).to_le_bytes());
        for w in &self.internal {
            out.extend_from_slice(&w.to_le_bytes());
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Decodes and checks bytes written by [`Snapshot::to_bytes`] for the model with
    /// `expected_guid`, through `standard`'s API. Each failure names what is wrong
    /// with the bytes.
    pub fn from_bytes(
        bytes: &[u8],
        expected_guid: &str,
        standard: Standard,
    ) -> Result<Snapshot, String> {
        let expected = magic(standard);
        if bytes.len() < expected.len() + 2 || &bytes[..expected.len()] != expected {
            let other = match standard {
                Standard::Fmi2 => Standard::Fmi3,
                Standard::Fmi3 => Standard::Fmi2,
            };
            if bytes.starts_with(magic(other)) {
                return Err(format!(
                    "the state was saved by the {} build of this model, and this is the {} build; a state is restored only by the build that saved it",
                    standard_name(other),
                    standard_name(standard)
                ));
            }
            return Err(format!(
                "the {} bytes are not a serialized FMU state of this exporter (no {} header)",
                bytes.len(),
                String::from_utf8_lossy(expected)
            ));
        }
        let version = u16::from_le_bytes([bytes[8], bytes[9]]);
        if version != FORMAT_VERSION {
            return Err(format!(
                "the serialized state has format version {version}; this FMU reads version {FORMAT_VERSION}"
            ));
        }
        let (body, crc_bytes) = bytes.split_at(bytes.len().saturating_sub(4));
        if crc_bytes.len() < 4 || body.len() < 10 {
            return Err("the serialized state is truncated".to_string());
        }
        let stored_crc = u32::from_le_bytes(crc_bytes.try_into().expect("4 bytes"));
        let actual_crc = crc32fast::hash(body);
        let mut reader = Reader { bytes: &body[10..] };
        // Read the identity first: a state of another FMU is worth naming even when
        // the checksum also fails.
        let guid = reader.string("GUID");
        let model_identifier = reader.string("model identifier");
        if let (Ok(guid), Ok(id)) = (&guid, &model_identifier)
            && stored_crc == actual_crc
            && guid != expected_guid
        {
            return Err(format!(
                "the serialized state belongs to {id} {guid}, not to this FMU {expected_guid}"
            ));
        }
        if stored_crc != actual_crc {
            return Err(format!(
                "the serialized state is corrupted or truncated (checksum {actual_crc:08x}, stored {stored_crc:08x})"
            ));
        }
        let (guid, model_identifier) = (guid?, model_identifier?);
        let raw_state = reader.u16("state")?;
        let state = STATES
            .into_iter()
            .find(|s| *s as u16 == raw_state)
            .ok_or_else(|| {
                format!("the serialized state has an unknown state-machine state {raw_state}")
            })?;
        let time = reader.f64("time")?;
        let stop = reader.f64("stop time")?;
        let last_successful_time = reader.f64("last successful time")?;
        let flags = reader.u8("flags")?;
        let count = reader.u32("variable count")? as usize;
        let mut values = Vec::with_capacity(count.min(4096));
        for i in 0..count {
            let value = match reader.u8("type tag")? {
                0 => StoredValue::Real(reader.f64("Real value")?),
                1 => StoredValue::Integer(reader.u32("Integer value")? as i32),
                2 => StoredValue::Boolean(reader.u8("Boolean value")? != 0),
                tag => {
                    return Err(format!(
                        "variable {i} of the serialized state has an unknown type tag {tag}"
                    ));
                }
            };
            values.push(value);
        }
        let words = reader.u32("internal state length")? as usize;
        let mut internal = Vec::with_capacity(words.min(4096));
        for _ in 0..words {
            internal.push(reader.f64("internal state")?);
        }
        if !reader.bytes.is_empty() {
            return Err(format!(
                "the serialized state has {} unexpected trailing bytes",
                reader.bytes.len()
            ));
        }
        Ok(Snapshot {
            standard,
            guid,
            model_identifier,
            state,
            time,
            stop_time: (!stop.is_nan()).then_some(stop),
            last_successful_time,
            terminated_by_model: flags & 1 != 0,
            values,
            internal,
        })
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
}

impl Reader<'_> {
    fn take(&mut self, n: usize, what: &str) -> Result<&[u8], String> {
        if self.bytes.len() < n {
            return Err(format!("the serialized state is truncated (in the {what})"));
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Ok(head)
    }

    fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }

    fn u16(&mut self, what: &str) -> Result<u16, String> {
        Ok(u16::from_le_bytes(
            self.take(2, what)?.try_into().expect("2 bytes"),
        ))
    }

    fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }

    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }

    fn string(&mut self, what: &str) -> Result<String, String> {
        let len = self.u16(what)? as usize;
        let bytes = self.take(len, what)?;
        String::from_utf8(bytes.to_vec())
            .map_err(|_| format!("the {what} in the serialized state is not UTF-8"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Snapshot {
        Snapshot {
            standard: Standard::Fmi2,
            guid: "{abc}".to_string(),
            model_identifier: "Model".to_string(),
            state: ModelState::StepComplete,
            time: 0.5,
            stop_time: None,
            last_successful_time: 0.5,
            terminated_by_model: false,
            values: vec![
                StoredValue::Real(1.25),
                StoredValue::Integer(-3),
                StoredValue::Boolean(true),
            ],
            internal: vec![0.1, -0.2],
        }
    }

    #[test]
    fn round_trips() {
        let s = sample();
        assert_eq!(
            Snapshot::from_bytes(&s.to_bytes(), "{abc}", Standard::Fmi2).unwrap(),
            s
        );
    }

    #[test]
    fn every_kind_of_bad_bytes_is_named() {
        let good = sample().to_bytes();
        let err = |bytes: &[u8]| Snapshot::from_bytes(bytes, "{abc}", Standard::Fmi2).unwrap_err();
        assert!(err(b"garbage").contains("not a serialized FMU state"));
        assert!(err(&good[..good.len() - 7]).contains("corrupted or truncated"));
        let mut flipped = good.clone();
        flipped[40] ^= 0x10;
        assert!(err(&flipped).contains("corrupted"));
        let mut other_version = good.clone();
        other_version[8] = 9;
        assert!(err(&other_version).contains("format version 9"));
        assert!(
            Snapshot::from_bytes(&good, "{other}", Standard::Fmi2)
                .unwrap_err()
                .contains("belongs to Model {abc}")
        );
        let fmi3 = Snapshot {
            standard: Standard::Fmi3,
            ..sample()
        };
        assert_eq!(
            Snapshot::from_bytes(&fmi3.to_bytes(), "{abc}", Standard::Fmi3).unwrap(),
            fmi3
        );
        let refused = Snapshot::from_bytes(&fmi3.to_bytes(), "{abc}", Standard::Fmi2).unwrap_err();
        assert!(refused.contains("saved by the FMI 3.0 build"), "{refused}");
        let refused = Snapshot::from_bytes(&good, "{abc}", Standard::Fmi3).unwrap_err();
        assert!(refused.contains("saved by the FMI 2.0 build"), "{refused}");
        for cut in 0..good.len() {
            assert!(
                Snapshot::from_bytes(&good[..cut], "{abc}", Standard::Fmi2).is_err(),
                "cut at {cut}"
            );
        }
    }
}

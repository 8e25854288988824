//! The types and values of variables of either standard.
//!
//! [`VarType`] is the type element of a variable as its own standard names it: FMI
//! 2.0's five types or FMI 3.0's fifteen, from the shared vocabularies (`fmi2::schema`,
//! `fmi3::schema`), never spelled again here. What the master needs to know of a type
//! is its [`ValueKind`], the C type values travel in: FMI 2.0 `Real` and FMI 3.0
//! `Float64` are both `double`, FMI 2.0 `Integer` and FMI 3.0 `Int32` both `int32`, so
//! each pair shares one [`Value`] variant and may be connected. Every other FMI 3.0
//! type has a variant of its own (Int64 and UInt64 as integers: every bit is kept).
//! An FMI 3.0 array is a [`Value::Array`] of elements of its type, in row-major order.

use std::fmt;

/// The type element of a variable, in the words of its standard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// An FMI 2.0 type.
    Fmi2(fmi2::schema::VarType),
    /// An FMI 3.0 type.
    Fmi3(fmi3::schema::VarType),
}

/// The FMI 2.0 names, so that `v.var_type == VarType::Real` reads as it always has.
#[allow(non_upper_case_globals)]
impl VarType {
    /// FMI 2.0 `Real`.
    pub const Real: VarType = VarType::Fmi2(fmi2::schema::VarType::Real);
    /// FMI 2.0 `Integer`.
    pub const Integer: VarType = VarType::Fmi2(fmi2::schema::VarType::Integer);
    /// FMI 2.0 `Boolean`.
    pub const Boolean: VarType = VarType::Fmi2(fmi2::schema::VarType::Boolean);
    /// FMI 2.0 `String`.
    pub const String: VarType = VarType::Fmi2(fmi2::schema::VarType::String);
    /// FMI 2.0 `Enumeration`.
    pub const Enumeration: VarType = VarType::Fmi2(fmi2::schema::VarType::Enumeration);
}

/// The C type a value travels in, one per [`Value`] variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ValueKind {
    /// `double`: FMI 2.0 Real, FMI 3.0 Float64.
    Float64,
    /// `float`.
    Float32,
    /// `int8_t`.
    Int8,
    /// `uint8_t`.
    UInt8,
    /// `int16_t`.
    Int16,
    /// `uint16_t`.
    UInt16,
    /// `int32_t`: FMI 2.0 Integer and Enumeration, FMI 3.0 Int32.
    Int32,
    /// `uint32_t`.
    UInt32,
    /// `int64_t`: FMI 3.0 Int64 and Enumeration.
    Int64,
    /// `uint64_t`.
    UInt64,
    /// A Boolean.
    Boolean,
    /// A string.
    String,
    /// FMI 3.0 Binary: bytes.
    Binary,
    /// FMI 3.0 Clock (never exchanged: such FMUs are refused).
    Clock,
}

impl VarType {
    /// The name of the type element (`Real`, `Float64`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            VarType::Fmi2(t) => t.as_str(),
            VarType::Fmi3(t) => t.as_str(),
        }
    }

    /// The kind of its values.
    pub fn kind(self) -> ValueKind {
        use fmi2::schema::VarType as T2;
        use fmi3::schema::VarType as T3;
        match self {
            VarType::Fmi2(T2::Real) | VarType::Fmi3(T3::Float64) => ValueKind::Float64,
            VarType::Fmi2(T2::Integer | T2::Enumeration) | VarType::Fmi3(T3::Int32) => {
                ValueKind::Int32
            }
            VarType::Fmi2(T2::Boolean) | VarType::Fmi3(T3::Boolean) => ValueKind::Boolean,
            VarType::Fmi2(T2::String) | VarType::Fmi3(T3::String) => ValueKind::String,
            VarType::Fmi3(T3::Float32) => ValueKind::Float32,
            VarType::Fmi3(T3::Int8) => ValueKind::Int8,
            VarType::Fmi3(T3::UInt8) => ValueKind::UInt8,
            VarType::Fmi3(T3::Int16) => ValueKind::Int16,
            VarType::Fmi3(T3::UInt16) => ValueKind::UInt16,
            VarType::Fmi3(T3::UInt32) => ValueKind::UInt32,
            VarType::Fmi3(T3::Int64 | T3::Enumeration) => ValueKind::Int64,
            VarType::Fmi3(T3::UInt64) => ValueKind::UInt64,
            VarType::Fmi3(T3::Binary) => ValueKind::Binary,
            VarType::Fmi3(T3::Clock) => ValueKind::Clock,
        }
    }

    /// Whether it is an enumeration (of either standard).
    pub fn is_enumeration(self) -> bool {
        matches!(
            self,
            VarType::Fmi2(fmi2::schema::VarType::Enumeration)
                | VarType::Fmi3(fmi3::schema::VarType::Enumeration)
        )
    }

    /// Whether an output of this type may feed an input of type `other`: the same C
    /// type, and both or neither an enumeration (FMI 2.0 Real into FMI 3.0 Float64,
    /// say, but not Integer into Enumeration).
    pub fn connects_to(self, other: VarType) -> bool {
        self.kind() == other.kind() && self.is_enumeration() == other.is_enumeration()
    }

    /// "a Real", "an Int8", for messages.
    pub fn with_article(self) -> String {
        let name = self.as_str();
        // "an Int8", "an Enumeration", but "a UInt8" (you-int).
        let vowel = name.starts_with(['A', 'E', 'I', 'O']);
        format!("{} {name}", if vowel { "an" } else { "a" })
    }
}

impl fmt::Display for VarType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A value of one variable.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// FMI 2.0 Real, FMI 3.0 Float64.
    Real(f64),
    /// FMI 2.0 Integer or Enumeration, FMI 3.0 Int32.
    Integer(i32),
    /// A Boolean.
    Boolean(bool),
    /// A String.
    String(String),
    /// FMI 3.0 Float32.
    Float32(f32),
    /// FMI 3.0 Int8.
    Int8(i8),
    /// FMI 3.0 UInt8.
    UInt8(u8),
    /// FMI 3.0 Int16.
    Int16(i16),
    /// FMI 3.0 UInt16.
    UInt16(u16),
    /// FMI 3.0 UInt32.
    UInt32(u32),
    /// FMI 3.0 Int64 or Enumeration.
    Int64(i64),
    /// FMI 3.0 UInt64.
    UInt64(u64),
    /// FMI 3.0 Binary.
    Binary(Vec<u8>),
    /// An FMI 3.0 array: its elements, all of the variable's kind, row-major.
    Array(Vec<Value>),
}

/// Parses an integer of type `T` from decimal text.
fn int<T: std::str::FromStr>(text: &str) -> Option<T> {
    text.parse().ok()
}

impl Value {
    /// Makes `self` a copy of `other`: in place for the numbers and Booleans (no drop
    /// glue, no call: this is on the path of every value a master moves), by cloning
    /// for the rest.
    #[inline]
    pub fn assign(&mut self, other: &Value) {
        match (self, other) {
            (Value::Real(a), Value::Real(b)) => *a = *b,
            (Value::Float32(a), Value::Float32(b)) => *a = *b,
            (Value::Integer(a), Value::Integer(b)) => *a = *b,
            (Value::Boolean(a), Value::Boolean(b)) => *a = *b,
            (Value::Int64(a), Value::Int64(b)) => *a = *b,
            (Value::UInt64(a), Value::UInt64(b)) => *a = *b,
            (slot, other) => slot.clone_from(other),
        }
    }

    /// Parses one scalar of `kind` from text (a `--set` value, a start attribute).
    ///
    /// Floats take any decimal or `inf`/`nan`; integers a decimal in their type's
    /// range; Booleans `true`, `false`, `1` or `0`; Strings anything; Binary an even
    /// number of hexadecimal digits.
    pub fn parse_kind(kind: ValueKind, text: &str) -> Option<Value> {
        let t = text.trim();
        Some(match kind {
            ValueKind::Float64 => Value::Real(t.parse().ok()?),
            ValueKind::Float32 => Value::Float32(t.parse().ok()?),
            ValueKind::Int8 => Value::Int8(int(t)?),
            ValueKind::UInt8 => Value::UInt8(int(t)?),
            ValueKind::Int16 => Value::Int16(int(t)?),
            ValueKind::UInt16 => Value::UInt16(int(t)?),
            ValueKind::Int32 => Value::Integer(int(t)?),
            ValueKind::UInt32 => Value::UInt32(int(t)?),
            ValueKind::Int64 => Value::Int64(int(t)?),
            ValueKind::UInt64 => Value::UInt64(int(t)?),
            ValueKind::Boolean => Value::Boolean(match t {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return None,
            }),
            ValueKind::String => Value::String(text.to_string()),
            ValueKind::Binary => Value::Binary(parse_hex(t)?),
            ValueKind::Clock => return None,
        })
    }

    /// Parses a scalar value of `var_type` from text; see [`parse_kind`](Self::parse_kind).
    pub fn parse(var_type: VarType, text: &str) -> Option<Value> {
        Value::parse_kind(var_type.kind(), text)
    }

    /// The zero of a kind: 0, false, the empty string or the empty binary.
    pub fn zero(kind: ValueKind) -> Value {
        match kind {
            ValueKind::Float64 => Value::Real(0.0),
            ValueKind::Float32 => Value::Float32(0.0),
            ValueKind::Int8 => Value::Int8(0),
            ValueKind::UInt8 => Value::UInt8(0),
            ValueKind::Int16 => Value::Int16(0),
            ValueKind::UInt16 => Value::UInt16(0),
            ValueKind::Int32 => Value::Integer(0),
            ValueKind::UInt32 => Value::UInt32(0),
            ValueKind::Int64 => Value::Int64(0),
            ValueKind::UInt64 => Value::UInt64(0),
            ValueKind::Boolean | ValueKind::Clock => Value::Boolean(false),
            ValueKind::String => Value::String(String::new()),
            ValueKind::Binary => Value::Binary(Vec::new()),
        }
    }

    /// The kind of a scalar; of an array, the kind of its first element (`None` for
    /// an empty array).
    pub fn kind(&self) -> Option<ValueKind> {
        Some(match self {
            Value::Real(_) => ValueKind::Float64,
            Value::Integer(_) => ValueKind::Int32,
            Value::Boolean(_) => ValueKind::Boolean,
            Value::String(_) => ValueKind::String,
            Value::Float32(_) => ValueKind::Float32,
            Value::Int8(_) => ValueKind::Int8,
            Value::UInt8(_) => ValueKind::UInt8,
            Value::Int16(_) => ValueKind::Int16,
            Value::UInt16(_) => ValueKind::UInt16,
            Value::UInt32(_) => ValueKind::UInt32,
            Value::Int64(_) => ValueKind::Int64,
            Value::UInt64(_) => ValueKind::UInt64,
            Value::Binary(_) => ValueKind::Binary,
            Value::Array(items) => return items.first().and_then(Value::kind),
        })
    }

    /// Whether this value fits a variable of `kind` with `elements` elements
    /// (`None`: a scalar).
    pub fn fits(&self, kind: ValueKind, elements: Option<usize>) -> bool {
        match (self, elements) {
            (Value::Array(items), Some(n)) => {
                items.len() == n && items.iter().all(|v| v.fits(kind, None))
            }
            (Value::Array(_), None) | (_, Some(_)) => false,
            (scalar, None) => scalar.kind() == Some(kind),
        }
    }

    /// The name of the value's type, for messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Real(_) => "Real",
            Value::Integer(_) => "Integer",
            Value::Boolean(_) => "Boolean",
            Value::String(_) => "String",
            Value::Float32(_) => "Float32",
            Value::Int8(_) => "Int8",
            Value::UInt8(_) => "UInt8",
            Value::Int16(_) => "Int16",
            Value::UInt16(_) => "UInt16",
            Value::UInt32(_) => "UInt32",
            Value::Int64(_) => "Int64",
            Value::UInt64(_) => "UInt64",
            Value::Binary(_) => "Binary",
            Value::Array(_) => "array",
        }
    }

    /// The value as `f64`, for the float kinds.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Real(v) => Some(*v),
            Value::Float32(v) => Some(f64::from(*v)),
            _ => None,
        }
    }
}

impl Value {
    /// The JSON form: numbers exact (Int64 and UInt64 too), Binary as lowercase hex,
    /// arrays as arrays; a non-finite float is `null`.
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::Value as J;
        match self {
            Value::Real(v) => serde_json::Number::from_f64(*v).map_or(J::Null, J::Number),
            Value::Float32(v) => {
                serde_json::Number::from_f64(f64::from(*v)).map_or(J::Null, J::Number)
            }
            Value::Integer(v) => (*v).into(),
            Value::Int8(v) => (*v).into(),
            Value::UInt8(v) => (*v).into(),
            Value::Int16(v) => (*v).into(),
            Value::UInt16(v) => (*v).into(),
            Value::UInt32(v) => (*v).into(),
            Value::Int64(v) => (*v).into(),
            Value::UInt64(v) => (*v).into(),
            Value::Boolean(v) => (*v).into(),
            Value::String(v) => v.clone().into(),
            Value::Binary(v) => hex(v).into(),
            Value::Array(items) => J::Array(items.iter().map(Value::to_json).collect()),
        }
    }
}

/// Lowercase hexadecimal text of bytes: how Binary values are shown and logged.
pub fn hex(bytes: &[u8]) -> String {
    let mut text = Vec::with_capacity(bytes.len() * 2);
    push_hex(&mut text, bytes);
    String::from_utf8(text).unwrap_or_default()
}

/// Appends the lowercase hexadecimal text of `bytes`.
pub fn push_hex(text: &mut Vec<u8>, bytes: &[u8]) {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    for &b in bytes {
        text.push(DIGITS[usize::from(b >> 4)]);
        text.push(DIGITS[usize::from(b & 15)]);
    }
}

/// Bytes of hexadecimal text (either case, an even number of digits).
pub fn parse_hex(text: &str) -> Option<Vec<u8>> {
    let digits = text.as_bytes();
    if !digits.len().is_multiple_of(2) {
        return None;
    }
    let nibble = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
    digits
        .chunks_exact(2)
        .map(|pair| Some(nibble(pair[0])? << 4 | nibble(pair[1])?))
        .collect()
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v}"),
            Value::Integer(v) => write!(f, "{v}"),
            Value::Boolean(v) => write!(f, "{v}"),
            Value::String(v) => write!(f, "{v:?}"),
            Value::Float32(v) => write!(f, "{v}"),
            Value::Int8(v) => write!(f, "{v}"),
            Value::UInt8(v) => write!(f, "{v}"),
            Value::Int16(v) => write!(f, "{v}"),
            Value::UInt16(v) => write!(f, "{v}"),
            Value::UInt32(v) => write!(f, "{v}"),
            Value::Int64(v) => write!(f, "{v}"),
            Value::UInt64(v) => write!(f, "{v}"),
            Value::Binary(v) => f.write_str(&hex(v)),
            Value::Array(items) => {
                f.write_str("[")?;
                for (i, item) in items.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{item}")?;
                }
                f.write_str("]")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_join_the_two_standards_where_the_c_type_is_the_same() {
        let float64 = VarType::Fmi3(fmi3::schema::VarType::Float64);
        let int32 = VarType::Fmi3(fmi3::schema::VarType::Int32);
        let enum3 = VarType::Fmi3(fmi3::schema::VarType::Enumeration);
        assert!(VarType::Real.connects_to(float64));
        assert!(VarType::Integer.connects_to(int32));
        assert!(!VarType::Integer.connects_to(VarType::Enumeration));
        assert!(!VarType::Enumeration.connects_to(enum3));
        assert_eq!(enum3.kind(), ValueKind::Int64);
        assert_eq!(float64.with_article(), "a Float64");
        assert_eq!(int32.with_article(), "an Int32");
        assert_eq!(
            VarType::Fmi3(fmi3::schema::VarType::UInt8).with_article(),
            "a UInt8"
        );
    }

    #[test]
    fn integers_parse_in_their_range_only() {
        assert_eq!(
            Value::parse_kind(ValueKind::Int8, "-128"),
            Some(Value::Int8(-128))
        );
        assert_eq!(Value::parse_kind(ValueKind::Int8, "128"), None);
        assert_eq!(Value::parse_kind(ValueKind::UInt8, "-1"), None);
        assert_eq!(
            Value::parse_kind(ValueKind::UInt64, "18446744073709551615"),
            Some(Value::UInt64(u64::MAX))
        );
        assert_eq!(
            Value::parse_kind(ValueKind::Int64, "-9223372036854775807"),
            Some(Value::Int64(-9_223_372_036_854_775_807))
        );
    }

    #[test]
    fn binary_is_hex_both_ways() {
        assert_eq!(parse_hex("666F6f"), Some(b"foo".to_vec()));
        assert_eq!(parse_hex("6"), None);
        assert_eq!(parse_hex("zz"), None);
        assert_eq!(hex(&[0, 0xab, 0xff]), "00abff");
        assert_eq!(Value::Binary(vec![1, 2]).to_string(), "0102");
    }

    #[test]
    fn values_fit_their_shape() {
        let array = Value::Array(vec![Value::Int8(1), Value::Int8(2)]);
        assert!(array.fits(ValueKind::Int8, Some(2)));
        assert!(!array.fits(ValueKind::Int8, Some(3)));
        assert!(!array.fits(ValueKind::Int8, None));
        assert!(!Value::Int8(1).fits(ValueKind::Int16, None));
    }
}

//! Simulation time as an integer count of nanoseconds.
//!
//! The master never accumulates floating-point time. A scenario's times are given in
//! seconds; each is converted once, exactly, to nanoseconds (a value such as `0.02`
//! becomes `20_000_000`, a value such as `1e-10` is rejected because it is not a whole
//! number of nanoseconds). Communication point `k` is at `t_k = start + k * step`,
//! computed in integers, and turned into `f64` seconds only at the FMI call, by
//! [`to_seconds`], which gives the `f64` nearest to the exact decimal value.

/// Nanoseconds per second.
pub const NANOS_PER_SECOND: u64 = 1_000_000_000;

/// Why a time in seconds cannot be used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TimeError {
    /// Not a decimal number.
    NotANumber,
    /// Has digits beyond the ninth decimal place.
    NotWholeNanoseconds,
    /// Does not fit the nanosecond counter.
    OutOfRange,
}

impl std::fmt::Display for TimeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TimeError::NotANumber => "not a finite decimal number of seconds",
            TimeError::NotWholeNanoseconds => "not a whole number of nanoseconds",
            TimeError::OutOfRange => "out of range",
        })
    }
}

/// Parses a decimal number of seconds (`"0.02"`, `"10"`, `"-1.5"`, `"2e-2"`) exactly
/// into signed nanoseconds.
pub fn parse_seconds(text: &str) -> Result<i128, TimeError> {
    let text = text.trim();
    let (negative, rest) = match text.as_bytes().first() {
        Some(b'-') => (true, &text[1..]),
        Some(b'+') => (false, &text[1..]),
        _ => (false, text),
    };
    let (mantissa, exponent) = match rest.find(['e', 'E']) {
        Some(i) => {
            let exp: i32 = rest[i + 1..].parse().map_err(|_| TimeError::NotANumber)?;
            (&rest[..i], exp)
        }
        None => (rest, 0),
    };
    let (int_part, frac_part) = match mantissa.find('.') {
        Some(i) => (&mantissa[..i], &mantissa[i + 1..]),
        None => (mantissa, ""),
    };
    if int_part.is_empty() && frac_part.is_empty() {
        return Err(TimeError::NotANumber);
    }
    if !int_part
        .bytes()
        .chain(frac_part.bytes())
        .all(|b| b.is_ascii_digit())
    {
        return Err(TimeError::NotANumber);
    }
    // The value is digits * 10^(exponent - frac_len) seconds.
    let digits = format!("{int_part}{frac_part}");
    let digits = digits.trim_start_matches('0');
    let frac_len = i32::try_from(frac_part.len()).map_err(|_| TimeError::OutOfRange)?;
    // In nanoseconds: digits * 10^(exponent - frac_len + 9).
    let mut power = exponent
        .checked_sub(frac_len)
        .and_then(|p| p.checked_add(9))
        .ok_or(TimeError::OutOfRange)?;
    let mut digits = digits.to_string();
    // Strip trailing zeros that a negative power would divide away.
    while power < 0 && digits.ends_with('0') {
        digits.pop();
        power += 1;
    }
    if digits.is_empty() {
        return Ok(0);
    }
    if power < 0 {
        return Err(TimeError::NotWholeNanoseconds);
    }
    if digits.len() > 30 || power > 30 {
        return Err(TimeError::OutOfRange);
    }
    let mut value: i128 = digits.parse().map_err(|_| TimeError::OutOfRange)?;
    for _ in 0..power {
        value = value.checked_mul(10).ok_or(TimeError::OutOfRange)?;
    }
    if value > i128::from(i64::MAX) {
        return Err(TimeError::OutOfRange);
    }
    Ok(if negative { -value } else { value })
}

/// Converts an `f64` number of seconds, as read from a TOML file, exactly into signed
/// nanoseconds.
///
/// The conversion goes through the shortest decimal text that reads back as the same
/// `f64` (what Rust's `Display` prints), so `0.02` is 20 000 000 ns even though the
/// binary value of `0.02` is not exactly two hundredths.
pub fn seconds_to_nanos(seconds: f64) -> Result<i128, TimeError> {
    if !seconds.is_finite() {
        return Err(TimeError::NotANumber);
    }
    parse_seconds(&seconds.to_string())
}

/// The `f64` number of seconds nearest to `nanos` nanoseconds (exact below 2^53 ns,
/// about 104 days, either side of zero).
pub fn to_seconds(nanos: i64) -> f64 {
    nanos as f64 / NANOS_PER_SECOND as f64
}

/// The nearest whole number of nanoseconds to `seconds` (a time read from a data file,
/// such as `0.30000000000000004`, that need not be a whole number of nanoseconds), or
/// `None` when it is not finite or out of the counter's range.
pub fn nearest_nanos(seconds: f64) -> Option<i64> {
    let ns = (seconds * NANOS_PER_SECOND as f64).round();
    // i64::MAX as f64 rounds up to 2^63, which is already out of range.
    (ns.is_finite() && ns >= i64::MIN as f64 && ns < i64::MAX as f64).then_some(ns as i64)
}

/// A number of seconds as given (an `f64` from a file or an argument), for messages:
/// the shortest text that reads back as the same number, in exponent form when it is
/// very large or very small (`1e300`, not three hundred digits).
pub fn display_seconds(seconds: f64) -> String {
    let magnitude = seconds.abs();
    if seconds.is_finite() && magnitude != 0.0 && !(1e-6..1e16).contains(&magnitude) {
        format!("{seconds:e}")
    } else {
        seconds.to_string()
    }
}

/// Formats nanoseconds as the exact decimal number of seconds: `"0.02"`, `"10"`,
/// `"-1.5"`.
pub fn format_seconds(nanos: i64) -> String {
    let sign = if nanos < 0 { "-" } else { "" };
    let magnitude = nanos.unsigned_abs();
    let whole = magnitude / NANOS_PER_SECOND;
    let frac = magnitude % NANOS_PER_SECOND;
    if frac == 0 {
        format!("{sign}{whole}")
    } else {
        let frac = format!("{frac:09}");
        format!("{sign}{whole}.{}", frac.trim_end_matches('0'))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_for_messages_stay_short() {
        assert_eq!(display_seconds(1e300), "1e300");
        assert_eq!(display_seconds(-2.5e-12), "-2.5e-12");
        assert_eq!(display_seconds(0.02), "0.02");
        assert_eq!(display_seconds(10.0), "10");
        assert_eq!(display_seconds(0.0), "0");
        assert_eq!(display_seconds(f64::NAN), "NaN");
    }

    #[test]
    fn parses_exact_decimals() {
        assert_eq!(parse_seconds("0.02"), Ok(20_000_000));
        assert_eq!(parse_seconds("10"), Ok(10_000_000_000));
        assert_eq!(parse_seconds("10.0"), Ok(10_000_000_000));
        assert_eq!(parse_seconds("2e-2"), Ok(20_000_000));
        assert_eq!(parse_seconds("1E3"), Ok(1_000_000_000_000));
        assert_eq!(parse_seconds(".5"), Ok(500_000_000));
        assert_eq!(parse_seconds("-1.5"), Ok(-1_500_000_000));
        assert_eq!(parse_seconds("0.000000001"), Ok(1));
        assert_eq!(parse_seconds("0.0000000010"), Ok(1));
        assert_eq!(parse_seconds("0"), Ok(0));
        assert_eq!(parse_seconds("-0"), Ok(0));
    }

    #[test]
    fn rejects_what_is_not_whole_nanoseconds() {
        assert_eq!(
            parse_seconds("0.0000000001"),
            Err(TimeError::NotWholeNanoseconds)
        );
        assert_eq!(parse_seconds("1e-10"), Err(TimeError::NotWholeNanoseconds));
        assert_eq!(parse_seconds("abc"), Err(TimeError::NotANumber));
        assert_eq!(parse_seconds(""), Err(TimeError::NotANumber));
        assert_eq!(parse_seconds("."), Err(TimeError::NotANumber));
        assert_eq!(parse_seconds("1e400"), Err(TimeError::OutOfRange));
        assert_eq!(parse_seconds("1.2.3"), Err(TimeError::NotANumber));
    }

    #[test]
    fn converts_toml_floats_by_their_shortest_text() {
        assert_eq!(seconds_to_nanos(0.02), Ok(20_000_000));
        assert_eq!(
            seconds_to_nanos(0.1 + 0.2),
            Err(TimeError::NotWholeNanoseconds)
        );
        assert_eq!(seconds_to_nanos(1e-3), Ok(1_000_000));
        assert_eq!(seconds_to_nanos(f64::NAN), Err(TimeError::NotANumber));
    }

    #[test]
    fn integer_time_round_trips_to_the_nearest_f64() {
        assert_eq!(to_seconds(20_000_000), 0.02);
        assert_eq!(to_seconds(62 * 20_000_000), 1.24);
        assert_eq!(to_seconds(500 * 20_000_000), 10.0);
        assert_eq!(format_seconds(20_000_000), "0.02");
        assert_eq!(format_seconds(-1_500_000_000), "-1.5");
        assert_eq!(format_seconds(-3_000_000_000), "-3");
        assert_eq!(nearest_nanos(0.1 + 0.2), Some(300_000_000));
        assert_eq!(nearest_nanos(-0.25), Some(-250_000_000));
        assert_eq!(nearest_nanos(1e300), None);
        assert_eq!(nearest_nanos(f64::NAN), None);
        assert_eq!(format_seconds(10_000_000_000), "10");
        assert_eq!(format_seconds(1), "0.000000001");
    }
}

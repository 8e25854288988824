//! The calls of an exchange: reading outputs (batched by type where the standard
//! allows, checked to be finite), setting inputs, and the start values before
//! initialization.

use super::plan::{Exchange, ExchangeGroup, Slave};
use crate::error::{Error, Result};
use crate::import::{Experiment, Instance, Value, ValueKind};

/// Sets typed start values, batched by type (the FMI 3.0-only types and arrays one
/// at a time).
pub(super) fn set_values(
    instance: &mut Instance,
    values: &[(u32, ValueKind, &Value)],
) -> Result<()> {
    let mut reals = (Vec::new(), Vec::new());
    let mut integers = (Vec::new(), Vec::new());
    let mut booleans = (Vec::new(), Vec::new());
    let mut strings = (Vec::new(), Vec::new());
    for &(vr, kind, value) in values {
        match value {
            Value::Real(v) => {
                reals.0.push(vr);
                reals.1.push(*v);
            }
            Value::Integer(v) => {
                integers.0.push(vr);
                integers.1.push(*v);
            }
            Value::Boolean(v) => {
                booleans.0.push(vr);
                booleans.1.push(*v);
            }
            Value::String(v) => {
                strings.0.push(vr);
                strings.1.push(v.clone());
            }
            other => instance.set_value(vr, kind, other)?,
        }
    }
    instance.set_float64(&reals.0, &reals.1)?;
    instance.set_int32(&integers.0, &integers.1)?;
    instance.set_boolean(&booleans.0, &booleans.1)?;
    Ok(instance.set_string(&strings.0, &strings.1)?)
}

/// Everything between `fmi2Instantiate` and `fmi2ExitInitializationMode` for one
/// instance: the start values, then what the signal sources give at the start time
/// (`fed`), so that initialization sees the inputs the first step will.
pub(super) fn prepare(
    instance: &mut Instance,
    slave: &Slave,
    fed: &[(u32, ValueKind, &Value)],
    start: f64,
    stop: f64,
) -> Result<()> {
    if slave.debug_logging {
        instance.set_debug_logging(true)?;
    }
    instance.set_up_experiment(Experiment {
        start,
        stop: Some(stop),
        tolerance: None,
    })?;
    let mut values: Vec<(u32, ValueKind, &Value)> = slave
        .start_values
        .iter()
        .map(|(vr, kind, v)| (*vr, *kind, v))
        .collect();
    values.extend_from_slice(fed);
    set_values(instance, &values)?;
    Ok(instance.enter_initialization_mode()?)
}

/// A Real [`ExchangeGroup`] in one `fmi2GetReal` and one `fmi2SetReal`.
///
/// Returns `Ok(false)`, having set and recorded nothing, when a value read is not
/// finite: the caller then repeats the group connection by connection. A failed
/// call is its error (with the FMU's message); the group's values are then not
/// recorded, and which of a failed `fmi2SetReal`'s values the FMU kept is up to it,
/// as the standard leaves it.
#[inline]
pub(super) fn batched_exchange(
    instances: &mut [Instance],
    values: &mut [Vec<Value>],
    g: &mut ExchangeGroup,
) -> Result<bool> {
    let (from, to) = (g.connections[0].from, g.connections[0].to);
    instances[from].get_float64(&g.from_vrs, &mut g.buffer)?;
    if !g.buffer.iter().all(|v| v.is_finite()) {
        return Ok(false);
    }
    instances[to].set_float64(&g.to_vrs, &g.buffer)?;
    for (e, &v) in g.connections.iter().zip(&g.buffer) {
        put_real(&mut values[from][e.from_slot], v);
        put_real(&mut values[to][e.to_slot], v);
    }
    Ok(true)
}

/// Reads the batched outputs of one instance (scalar Float64/Real, Int32/Integer,
/// Boolean, String) into its record, refusing a value that is not finite.
#[inline]
pub(super) fn read_batches(
    instance: &mut Instance,
    slave: &mut Slave,
    record: &mut [Value],
    time_ns: i64,
) -> Result<()> {
    let r = &mut slave.reads;
    instance.get_float64(&r.reals.vrs, &mut r.reals.buffer)?;
    for (&slot, &v) in r.reals.slots.iter().zip(&r.reals.buffer) {
        if !v.is_finite() {
            return Err(Error::NonFinite {
                instance: slave.name.clone(),
                variable: slave.names[slot].clone(),
                value: v,
                time_ns,
            });
        }
        put_real(&mut record[slot], v);
    }
    instance.get_int32(&r.integers.vrs, &mut r.integers.buffer)?;
    for (&slot, &v) in r.integers.slots.iter().zip(&r.integers.buffer) {
        match &mut record[slot] {
            Value::Integer(x) => *x = v,
            other => *other = Value::Integer(v),
        }
    }
    instance.get_boolean(&r.booleans.vrs, &mut r.booleans.buffer)?;
    for (&slot, &v) in r.booleans.slots.iter().zip(&r.booleans.buffer) {
        match &mut record[slot] {
            Value::Boolean(x) => *x = v,
            other => *other = Value::Boolean(v),
        }
    }
    instance.get_string(&r.strings.vrs, &mut r.strings.buffer)?;
    for (&slot, v) in r.strings.slots.iter().zip(&r.strings.buffer) {
        record[slot] = Value::String(v.clone());
    }
    Ok(())
}

/// Stores a Real in a record slot, in place when it holds one already (always, but
/// for the first point): assigning a new `Value` would run its drop glue, which
/// since arrays and binaries is a call, at every value of every point.
#[inline]
pub(super) fn put_real(slot: &mut Value, v: f64) {
    match slot {
        Value::Real(x) => *x = v,
        other => *other = Value::Real(v),
    }
}

/// Refuses a float value (or array element) that is not finite.
#[inline]
pub(super) fn check_finite(
    instance: &Instance,
    names: &[String],
    slot: usize,
    value: &Value,
    time_ns: i64,
) -> Result<()> {
    let bad = match value {
        Value::Array(items) => items
            .iter()
            .filter_map(Value::as_f64)
            .find(|v| !v.is_finite()),
        scalar => scalar.as_f64().filter(|v| !v.is_finite()),
    };
    match bad {
        None => Ok(()),
        Some(value) => Err(Error::NonFinite {
            instance: instance.name().to_string(),
            variable: names[slot].clone(),
            value,
            time_ns,
        }),
    }
}

/// The error for an output that is not a finite number.
#[cold]
#[inline(never)]
pub(super) fn non_finite(
    source: &Instance,
    slave: &Slave,
    slot: usize,
    value: f64,
    time_ns: i64,
) -> Error {
    Error::NonFinite {
        instance: source.name().to_string(),
        variable: slave.names[slot].clone(),
        value,
        time_ns,
    }
}

/// Reads a connection's source output, checked, into its record slot.
pub(super) fn read_output(
    source: &mut Instance,
    slave: &Slave,
    values: &mut [Vec<Value>],
    e: &Exchange,
    time_ns: i64,
) -> Result<()> {
    let vr = [e.from_vr];
    let value = match (e.kind, e.array) {
        (ValueKind::Float64, false) => {
            let mut v = [0.0];
            source.get_float64(&vr, &mut v)?;
            if !v[0].is_finite() {
                return Err(non_finite(source, slave, e.from_slot, v[0], time_ns));
            }
            Value::Real(v[0])
        }
        (ValueKind::Int32, false) => {
            let mut v = [0];
            source.get_int32(&vr, &mut v)?;
            Value::Integer(v[0])
        }
        (ValueKind::Boolean, false) => {
            let mut v = [false];
            source.get_boolean(&vr, &mut v)?;
            Value::Boolean(v[0])
        }
        (ValueKind::String, false) => {
            let mut v = [String::new()];
            source.get_string(&vr, &mut v)?;
            let [s] = v;
            Value::String(s)
        }
        (kind, _) => {
            // In place: the slot has the variable's kind and shape.
            let slot = &mut values[e.from][e.from_slot];
            source.get_value(e.from_vr, kind, slot)?;
            return check_finite(source, &slave.names, e.from_slot, slot, time_ns);
        }
    };
    values[e.from][e.from_slot] = value;
    Ok(())
}

/// Sets one value on `target`: scalars of the four FMI 2.0 kinds through their own
/// setter, everything else (the FMI 3.0 types, arrays) through `set_value`.
pub(super) fn set_one(
    target: &mut Instance,
    vr: u32,
    kind: ValueKind,
    array: bool,
    value: &Value,
) -> Result<()> {
    let vrs = [vr];
    Ok(match value {
        Value::Real(v) if !array => target.set_float64(&vrs, &[*v]),
        Value::Integer(v) if !array => target.set_int32(&vrs, &[*v]),
        Value::Boolean(v) if !array => target.set_boolean(&vrs, &[*v]),
        Value::String(v) if !array => target.set_string(&vrs, std::slice::from_ref(v)),
        other => target.set_value(vr, kind, other),
    }?)
}

/// One connection of a type that is not batched: get, check, set, record.
pub(super) fn exchange_one(
    instances: &mut [Instance],
    slaves: &[Slave],
    values: &mut [Vec<Value>],
    e: &Exchange,
    time_ns: i64,
) -> Result<()> {
    read_output(&mut instances[e.from], &slaves[e.from], values, e, time_ns)?;
    let value = &values[e.from][e.from_slot];
    set_one(&mut instances[e.to], e.to_vr, e.kind, e.array, value)?;
    if (e.from, e.from_slot) != (e.to, e.to_slot) {
        let value = values[e.from][e.from_slot].clone();
        values[e.to][e.to_slot] = value;
    }
    Ok(())
}

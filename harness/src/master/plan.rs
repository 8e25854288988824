//! The plan of a run: everything the scenario and the model descriptions fix, built
//! once ([`Plan::build`]) and then only read by the loop: the instances to create with
//! their start values, the exchanges in dependency order (consecutive Reals between
//! the same two instances batched), the signal sources and what they feed, which
//! outputs recording reads, and the record's initial values.

use std::collections::BTreeMap;
use std::sync::Arc;

use super::HARNESS_VERSION;
use crate::error::Result;
use crate::import::{
    Causality, Dimension, Fmu, Interface, ModelDescription, Value, ValueKind, VarType, Variability,
    Variable,
};
use crate::observer::{InstanceSetup, RecordedConnection, Role, RunSetup, Slot};
use crate::scenario::{
    CheckedScenario, CheckedSource, RecordRef, Scenario, SolverKind, SolverSettings, TimeGrid,
};
use crate::signals::Interpolation;

/// The wiring of a run.
pub(super) struct Plan {
    pub(super) grid: TimeGrid,
    /// What observers are told at the start.
    pub(super) setup: RunSetup,
    /// The signal sources (their record rows follow the FMUs').
    pub(super) sources: Vec<CheckedSource>,
    pub(super) feeds: Vec<Feed>,
    /// Whether steps are cut at the sources' events (one FMU on its own that accepts
    /// variable steps).
    pub(super) cut_at_events: bool,
    /// Whether this is one FMU on its own (whose events are recorded as points).
    pub(super) single_fmu: bool,
    pub(super) slaves: Vec<Slave>,
    pub(super) exchanges: Vec<ExchangeGroup>,
    /// The record before the first point.
    pub(super) initial_values: Vec<Vec<Value>>,
    /// The scenario with its start values resolved, kept up to date by
    /// [`Simulation::reset`](super::Simulation::reset) for the `scenario` metadata.
    pub(super) resolved: Scenario,
}

impl Plan {
    /// Checks the scenario against the FMUs' model descriptions (one FMU per instance,
    /// in the order of `scenario.fmus`) and builds the plan.
    pub(super) fn build(scenario: &Scenario, fmus: Vec<Fmu>) -> Result<Plan> {
        let models: Vec<_> = fmus.iter().map(|f| f.model_description()).collect();
        let headers = scenario.signal_headers()?;
        let checked: CheckedScenario = scenario.check_with(&models, &headers)?;
        // One FMU on its own that accepts variable steps has its steps cut at input
        // events, as fmusim and FMPy do.
        let cut_at_events = scenario.single_fmu
            && !checked.sources.is_empty()
            && checked.instances.iter().zip(&models).all(|(instance, md)| {
                instance.interface == Interface::ModelExchange
                    || md
                        .co_simulation
                        .as_ref()
                        .is_some_and(|cs| cs.can_handle_variable_communication_step_size)
            });
        let resolved = scenario.resolved(&checked, &models);
        let notes = interface_notes(scenario, &checked, &models);
        let mut metadata = BTreeMap::new();
        metadata.insert("scenario".to_string(), resolved.to_toml());
        metadata.insert("harness_version".to_string(), HARNESS_VERSION.to_string());
        for (instance, fmu) in checked.instances.iter().zip(&fmus) {
            metadata.insert(
                format!("guid.{}", instance.name),
                fmu.model_description().guid.clone(),
            );
        }
        let grid = checked.grid;

        let mut setups = Vec::with_capacity(fmus.len());
        let mut values = Vec::with_capacity(fmus.len());
        let mut slaves = Vec::with_capacity(fmus.len());
        // slot_of[instance][variable index] = position in the record.
        let mut slot_of: Vec<BTreeMap<usize, usize>> = Vec::with_capacity(fmus.len());
        // The element count of every array variable, by instance and variable index
        // (sizes from structural parameters: the scenario's values, else their start).
        let mut elements_of: Vec<BTreeMap<usize, usize>> = Vec::with_capacity(fmus.len());
        // Outputs that a connection reads at every point: recording reuses that value.
        let connected: std::collections::BTreeSet<(usize, usize)> = checked
            .connections
            .iter()
            .map(|c| (c.from.instance, c.from.variable))
            .collect();
        for (instance_index, (checked_instance, fmu)) in
            checked.instances.iter().zip(fmus).enumerate()
        {
            let model = fmu.model_description_arc();
            let starts: BTreeMap<usize, &Value> = checked_instance
                .start_values
                .iter()
                .map(|(i, v)| (*i, v))
                .collect();
            let mut recorded: Vec<usize> = model
                .variables
                .iter()
                .enumerate()
                .filter(|(_, v)| matches!(v.causality, Causality::Input | Causality::Output))
                .map(|(i, _)| i)
                .collect();
            // The other variables `record` names (locals, parameters), read at every
            // point as outputs are.
            for r in &checked.record {
                if let RecordRef::Variable(v) = r
                    && v.instance == instance_index
                    && !recorded.contains(&v.variable)
                {
                    recorded.push(v.variable);
                }
            }
            let elements = &checked_instance.elements;
            let mut reads = OutputReads::default();
            let mut record = Vec::with_capacity(recorded.len());
            let mut slots = BTreeMap::new();
            let mut names = Vec::with_capacity(recorded.len());
            for (slot, &index) in recorded.iter().enumerate() {
                let v = &model.variables[index];
                slots.insert(index, slot);
                names.push(v.name.clone());
                let kind = v.var_type.kind();
                let n = elements.get(&index).copied();
                let initial = starts
                    .get(&index)
                    .map(|v| (*v).clone())
                    .or_else(|| v.start.clone())
                    // An XML start of another size than the scenario's structural
                    // parameters give is not the value; the first point reads it.
                    .filter(|start| start.fits(kind, n))
                    .unwrap_or_else(|| default_value(kind, n));
                record.push(initial);
                // Inputs are recorded from the master's own copy of what it set.
                if v.causality != Causality::Input && !connected.contains(&(instance_index, index))
                {
                    let vr = v.value_reference;
                    match (kind, n) {
                        (ValueKind::Float64, None) => reads.reals.push(vr, slot),
                        (ValueKind::Int32, None) => reads.integers.push(vr, slot),
                        (ValueKind::Boolean, None) => reads.booleans.push(vr, slot),
                        (ValueKind::String, None) => reads.strings.push(vr, slot),
                        _ => reads.others.push((vr, kind, slot)),
                    }
                }
            }
            let start_values = checked_instance
                .start_values
                .iter()
                .map(|(index, value)| {
                    let v = &model.variables[*index];
                    (v.value_reference, v.var_type.kind(), value.clone())
                })
                .collect();
            elements_of.push(elements.clone());
            setups.push(InstanceSetup {
                name: checked_instance.name.clone(),
                model_description: Arc::clone(&model),
                recorded,
                role: Role::Fmu,
            });
            values.push(record);
            slot_of.push(slots);
            slaves.push(Slave {
                fmu,
                name: checked_instance.name.clone(),
                debug_logging: checked_instance.debug_logging,
                start_values,
                reads,
                names,
                elements: elements.clone(),
                interface: checked_instance.interface,
                solver: checked_instance.solver,
                discrete_inputs: false,
            });
        }

        let mut exchanges: Vec<Exchange> = Vec::with_capacity(checked.connections.len());
        exchanges.extend(checked.connections.iter().map(|c| {
            let from_model = &setups[c.from.instance].model_description;
            let to_model = &setups[c.to.instance].model_description;
            Exchange {
                kind: c.var_type.kind(),
                array: elements_of[c.from.instance].contains_key(&c.from.variable),
                from: c.from.instance,
                from_vr: from_model.variables[c.from.variable].value_reference,
                from_slot: slot_of[c.from.instance][&c.from.variable],
                to: c.to.instance,
                to_vr: to_model.variables[c.to.variable].value_reference,
                to_slot: slot_of[c.to.instance][&c.to.variable],
            }
        }));
        let connections = exchanges
            .iter()
            .map(|e| RecordedConnection {
                from: Slot {
                    instance: e.from,
                    position: e.from_slot,
                },
                to: Slot {
                    instance: e.to,
                    position: e.to_slot,
                },
            })
            .collect();
        let exchanges = ExchangeGroup::group(&exchanges);
        for c in &checked.connections {
            let target = &setups[c.to.instance].model_description.variables[c.to.variable];
            if target.variability != Variability::Continuous {
                slaves[c.to.instance].discrete_inputs = true;
            }
        }

        // The signal sources: after the FMUs in the setup and the record, their array
        // columns sized as the inputs they feed.
        let fmu_count = slaves.len();
        let sources = checked.sources.clone();
        let mut feeds = Vec::with_capacity(checked.feeds.len());
        for feed in &checked.feeds {
            let to = feed.to;
            let target = &setups[to.instance].model_description.variables[to.variable];
            let elements = elements_of[to.instance].get(&to.variable).copied();
            feeds.push(Feed {
                source: feed.source,
                column: feed.column,
                to: to.instance,
                to_vr: target.value_reference,
                to_slot: slot_of[to.instance].get(&to.variable).copied(),
                kind: target.var_type.kind(),
                array: elements.is_some(),
                before_initialization: target.accepts_start_value(),
                continuous: target.variability == Variability::Continuous,
                interpolated: sources[feed.source].columns[feed.column].interpolation
                    == Interpolation::Linear,
            });
        }
        for feed in &feeds {
            if !feed.continuous {
                slaves[feed.to].discrete_inputs = true;
            }
        }
        for source in &sources {
            let description = source_description(source);
            values.push(
                description
                    .variables
                    .iter()
                    .zip(&source.columns)
                    .map(|(v, spec)| default_value(v.var_type.kind(), spec.elements))
                    .collect(),
            );
            setups.push(InstanceSetup {
                name: source.name.clone(),
                recorded: (0..source.columns.len()).collect(),
                model_description: Arc::new(description),
                role: Role::Source,
            });
        }
        let selection = (!checked.record.is_empty()).then(|| {
            checked
                .record
                .iter()
                .map(|r| match *r {
                    RecordRef::Variable(v) => Slot {
                        instance: v.instance,
                        position: slot_of[v.instance][&v.variable],
                    },
                    RecordRef::Column { source, column } => Slot {
                        instance: fmu_count + source,
                        position: column,
                    },
                })
                .collect()
        });

        Ok(Plan {
            grid,
            setup: RunSetup {
                grid,
                instances: setups,
                connections,
                metadata,
                selection,
                notes: checked.notes.iter().cloned().chain(notes).collect(),
            },
            sources,
            feeds,
            cut_at_events,
            single_fmu: scenario.single_fmu,
            slaves,
            exchanges,
            initial_values: values,
            resolved,
        })
    }
}

/// Output value references of one type, and where their values go in the record.
#[derive(Debug, Default)]
pub(super) struct Batch<T> {
    pub(super) vrs: Vec<u32>,
    pub(super) slots: Vec<usize>,
    pub(super) buffer: Vec<T>,
}

impl<T: Clone + Default> Batch<T> {
    pub(super) fn push(&mut self, vr: u32, slot: usize) {
        self.vrs.push(vr);
        self.slots.push(slot);
        self.buffer.push(T::default());
    }
}

/// Reads of all recorded outputs of one instance, batched by type.
#[derive(Debug, Default)]
pub(super) struct OutputReads {
    pub(super) reals: Batch<f64>,
    pub(super) integers: Batch<i32>,
    pub(super) booleans: Batch<bool>,
    pub(super) strings: Batch<String>,
    /// FMI 3.0 outputs of the other types, and arrays: read one at a time, straight
    /// into their record slot (`vr`, kind, slot).
    pub(super) others: Vec<(u32, ValueKind, usize)>,
}

/// A column of a source into an input (or tunable parameter), resolved to the value
/// reference and record slots.
#[derive(Debug, Clone, Copy)]
pub(super) struct Feed {
    /// The source, and the column among its used columns (also its record position).
    pub(super) source: usize,
    pub(super) column: usize,
    /// The instance it sets, the value reference, and the record slot when the
    /// variable is recorded (an input is; a tunable parameter need not be).
    pub(super) to: usize,
    pub(super) to_vr: u32,
    pub(super) to_slot: Option<usize>,
    pub(super) kind: ValueKind,
    pub(super) array: bool,
    /// Whether the variable may be set before initialization, where the source's
    /// value at the start time is set with the start values.
    pub(super) before_initialization: bool,
    /// Whether the variable is continuous (a Model Exchange instance takes any other
    /// in Event Mode only).
    pub(super) continuous: bool,
    /// Whether the column is interpolated linearly (a single Model Exchange FMU takes
    /// it at every time its solver evaluates it).
    pub(super) interpolated: bool,
}

/// What the summary says about how the instances run: the solver of every Model
/// Exchange instance, and for one FMU on its own that has both interfaces, which one.
fn interface_notes(
    scenario: &Scenario,
    checked: &CheckedScenario,
    models: &[&ModelDescription],
) -> Vec<String> {
    let mut notes = Vec::new();
    for (instance, md) in checked.instances.iter().zip(models) {
        let both = md.co_simulation.is_some() && md.model_exchange.is_some();
        match &instance.solver {
            Some(s) => {
                let how = match s.kind {
                    SolverKind::Euler => format!("Euler, step {} s", s.step),
                    SolverKind::Cvode => format!(
                        "CVODE, rtol {:e}, atol {}, max step {} s",
                        s.rtol,
                        s.atol
                            .map_or_else(|| "rtol × nominal".to_string(), |a| format!("{a:e}")),
                        s.max_step
                    ),
                };
                notes.push(format!(
                    "`{}` runs as Model Exchange ({how})",
                    instance.name
                ));
            }
            None if scenario.single_fmu && both => {
                notes.push(format!(
                    "`{}` runs as Co-Simulation (--interface model-exchange integrates it here)",
                    instance.name
                ));
            }
            None => {}
        }
    }
    notes
}

/// The model description a signal source shows observers: one output per column it
/// feeds, typed as the input it feeds (FMI 3.0 when any is), continuous when
/// interpolated linearly, with the file as its name.
pub(super) fn source_description(source: &CheckedSource) -> ModelDescription {
    let fmi3 = source
        .columns
        .iter()
        .any(|c| matches!(c.var_type, VarType::Fmi3(_)));
    let variables = source
        .columns
        .iter()
        .enumerate()
        .map(|(i, spec)| Variable {
            name: source.header.columns[spec.column].clone(),
            value_reference: i as u32,
            description: Some(format!(
                "column {} of {}",
                spec.column + 2,
                source.header.path.display()
            )),
            causality: Causality::Output,
            variability: match spec.interpolation {
                Interpolation::Linear => Variability::Continuous,
                Interpolation::Hold => Variability::Discrete,
            },
            initial: None,
            var_type: spec.var_type,
            declared_type: None,
            unit: None,
            start: None,
            min: None,
            max: None,
            derivative: None,
            structural: false,
            dimensions: spec
                .elements
                .map(|n| vec![Dimension::Fixed(n as u64)])
                .unwrap_or_default(),
        })
        .collect();
    ModelDescription {
        fmi_version: if fmi3 { "3.0" } else { "2.0" }.to_string(),
        model_name: format!(
            "signal source {}",
            source
                .header
                .path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        ),
        variables,
        ..ModelDescription::default()
    }
}

/// One FMU and the bookkeeping for its instance.
pub(super) struct Slave {
    pub(super) fmu: Fmu,
    pub(super) name: String,
    pub(super) debug_logging: bool,
    /// Start values by value reference, with the variable's kind, set before
    /// initialization.
    pub(super) start_values: Vec<(u32, ValueKind, Value)>,
    pub(super) reads: OutputReads,
    /// Variable names by recorded slot, for messages.
    pub(super) names: Vec<String>,
    /// The element count of every array variable, by variable index.
    pub(super) elements: BTreeMap<usize, usize>,
    /// The interface it runs through.
    pub(super) interface: Interface,
    /// How it is integrated, for Model Exchange.
    pub(super) solver: Option<SolverSettings>,
    /// Whether a connection or source sets one of its inputs that is not continuous
    /// (for Model Exchange: set in Event Mode only).
    pub(super) discrete_inputs: bool,
}

/// One connection, resolved to value references and record slots.
#[derive(Debug, Clone, Copy)]
pub(super) struct Exchange {
    pub(super) kind: ValueKind,
    /// Whether the variables are arrays (exchanged through [`Instance::get_value`]).
    pub(super) array: bool,
    pub(super) from: usize,
    pub(super) from_vr: u32,
    pub(super) from_slot: usize,
    pub(super) to: usize,
    pub(super) to_vr: u32,
    pub(super) to_slot: usize,
}

impl Exchange {
    pub(super) fn is_real_scalar(&self) -> bool {
        self.kind == ValueKind::Float64 && !self.array
    }
}

/// Connections that follow each other in dependency order, between the same two
/// instances and of type Real: one `fmi2GetReal` reads them all and one `fmi2SetReal`
/// writes them all (two angles from one FMU into another, say).
/// Merging them cannot change a value: setting an input of one instance does not
/// change the outputs of another. Any other type is exchanged one connection at a
/// time.
#[derive(Debug, Clone)]
pub(super) struct ExchangeGroup {
    pub(super) connections: Vec<Exchange>,
    pub(super) from_vrs: Vec<u32>,
    pub(super) to_vrs: Vec<u32>,
    /// The values of one exchange (Real groups).
    pub(super) buffer: Vec<f64>,
}

impl ExchangeGroup {
    pub(super) fn batched(&self) -> bool {
        self.connections[0].is_real_scalar()
    }

    /// Splits `exchanges`, in order, into groups.
    pub(super) fn group(exchanges: &[Exchange]) -> Vec<ExchangeGroup> {
        let mut groups: Vec<ExchangeGroup> = Vec::new();
        for &e in exchanges {
            let joins = groups.last().is_some_and(|g| {
                let first = g.connections[0];
                g.batched()
                    && e.is_real_scalar()
                    && e.from == first.from
                    && e.to == first.to
                    && e.from != e.to
            });
            if !joins {
                groups.push(ExchangeGroup {
                    connections: Vec::new(),
                    from_vrs: Vec::new(),
                    to_vrs: Vec::new(),
                    buffer: Vec::new(),
                });
            }
            if let Some(g) = groups.last_mut() {
                g.connections.push(e);
                g.from_vrs.push(e.from_vr);
                g.to_vrs.push(e.to_vr);
                g.buffer.push(0.0);
            }
        }
        groups
    }
}

/// The value of a variable that has no start value: zeros of its shape.
pub(super) fn default_value(kind: ValueKind, elements: Option<usize>) -> Value {
    match elements {
        None => Value::zero(kind),
        Some(n) => Value::Array(vec![Value::zero(kind); n]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exchange(kind: ValueKind, from: usize, to: usize, vr: u32) -> Exchange {
        Exchange {
            kind,
            array: false,
            from,
            from_vr: vr,
            from_slot: vr as usize,
            to,
            to_vr: 100 + vr,
            to_slot: vr as usize,
        }
    }

    #[test]
    fn only_consecutive_real_connections_between_two_instances_are_grouped() {
        let real = ValueKind::Float64;
        let exchanges = [
            exchange(real, 0, 1, 0),
            exchange(real, 0, 1, 1),
            exchange(real, 1, 0, 2),
            exchange(ValueKind::Int32, 0, 1, 3),
            exchange(ValueKind::Int32, 0, 1, 4),
            exchange(real, 0, 1, 5),
            exchange(real, 0, 2, 6),
            exchange(real, 2, 2, 7),
            exchange(real, 2, 2, 8),
        ];
        let groups = ExchangeGroup::group(&exchanges);
        let shape: Vec<Vec<u32>> = groups.iter().map(|g| g.from_vrs.clone()).collect();
        assert_eq!(
            shape,
            [
                vec![0, 1],
                vec![2],
                vec![3],
                vec![4],
                vec![5],
                vec![6],
                vec![7],
                vec![8]
            ]
        );
        assert_eq!(groups[0].to_vrs, [100, 101]);
        assert_eq!(groups[0].buffer.len(), 2);
        assert!(groups[0].batched() && !groups[2].batched());
        // Every connection is kept, in order.
        let flat: Vec<u32> = groups
            .iter()
            .flat_map(|g| g.connections.iter().map(|e| e.from_vr))
            .collect();
        assert_eq!(flat, (0..9).collect::<Vec<_>>());
    }
}

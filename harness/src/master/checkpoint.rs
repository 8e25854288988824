//! Saving every FMU's state at one communication point, and resuming a run from it
//! (`cosim run --save-state FILE --at T` and `cosim run --resume FILE`). Where in the
//! step the states are taken, and why resuming is bit-identical: see the state file
//! module, which writes them to a file and reads them back.

use super::Simulation;
use crate::error::{Error, Result};
use crate::observer::{Observer, RunEnd};

/// One instance's saved state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InstanceState {
    /// The instance name.
    pub name: String,
    /// The GUID of the FMU the state came from.
    pub guid: String,
    /// The bytes of `fmi2SerializeFMUstate`.
    pub state: Vec<u8>,
}

/// Every instance's state at one communication point.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SavedStates {
    /// The communication point `k`.
    pub point: u64,
    /// The point's sequence number (its MCAP `sequence`): `k`, plus the points
    /// before it where a single FMU's step was cut at an input event.
    pub sequence: u64,
    /// `t_k`, ns.
    pub time_ns: i64,
    /// Per instance, in the scenario's order.
    pub instances: Vec<InstanceState>,
}

/// What [`Simulation::save_states_at`] asked for, and what was saved.
#[derive(Debug, Default)]
pub(super) struct Checkpoint {
    /// The communication point at which to save.
    at: Option<u64>,
    /// The states saved there.
    saved: Option<SavedStates>,
}

impl Checkpoint {
    /// Drops what an earlier run saved (the save point stays asked for).
    pub(super) fn forget_saved(&mut self) {
        self.saved = None;
    }
}

impl Simulation {
    /// Refuses FMUs that do not declare `canGetAndSetFMUstate` and
    /// `canSerializeFMUstate` (in the element of the interface each runs through),
    /// naming the first one and the missing capability.
    pub fn check_state_support(&self, what: &str) -> Result<()> {
        for slave in &self.plan.slaves {
            let md = slave.fmu.model_description();
            let (get_set, serialize) = match slave.interface {
                crate::import::Interface::CoSimulation => md
                    .co_simulation
                    .as_ref()
                    .map(|cs| (cs.can_get_and_set_fmu_state, cs.can_serialize_fmu_state)),
                crate::import::Interface::ModelExchange => md
                    .model_exchange
                    .as_ref()
                    .map(|me| (me.can_get_and_set_fmu_state, me.can_serialize_fmu_state)),
            }
            .unwrap_or((false, false));
            let [get_set_name, serialize_name] = md.state_capability_attributes();
            let missing: Vec<&str> = [
                (!get_set).then_some(get_set_name),
                (!serialize).then_some(serialize_name),
            ]
            .into_iter()
            .flatten()
            .collect();
            if !missing.is_empty() {
                return Err(Error::Import(fmi_import::Error::Unsupported {
                    fmu: slave.fmu.path().to_owned(),
                    reason: format!(
                        "instance `{}` ({}) does not declare {}, which {what} needs",
                        slave.name,
                        md.model_name,
                        missing.join(" or ")
                    ),
                }));
            }
        }
        Ok(())
    }

    /// Asks the run to save every FMU's state at communication point `k`, after its
    /// exchange and recording, before its step (see the state file module). Fails if an FMU cannot
    /// save its state or `k` is past the stop time. The states are then available
    /// from [`saved_states`](Self::saved_states) once the run has passed `t_k`.
    pub fn save_states_at(&mut self, k: u64) -> Result<()> {
        self.check_state_support("saving the state")?;
        if k > self.plan.grid.steps {
            return Err(Error::scenario(
                "--at",
                format!(
                    "point {k} is after the last point {} (the stop time)",
                    self.plan.grid.steps
                ),
            ));
        }
        self.checkpoint = Checkpoint {
            at: Some(k),
            saved: None,
        };
        Ok(())
    }

    /// The states saved at the point given to [`save_states_at`](Self::save_states_at),
    /// once the run has got there.
    pub fn saved_states(&self) -> Option<&SavedStates> {
        self.checkpoint.saved.as_ref()
    }

    /// The resolved scenario (overrides folded into the start values) with every FMU
    /// and input file path absolute, as TOML: what a state file records, so that it can be resumed
    /// from any directory.
    pub fn state_scenario_toml(&self) -> String {
        let mut scenario = self.plan.resolved.clone();
        let absolute = |path: &std::path::Path| {
            let joined = scenario.base_dir.join(path);
            std::fs::canonicalize(&joined)
                .or_else(|_| std::path::absolute(&joined))
                .unwrap_or(joined)
        };
        let fmus: Vec<_> = scenario.fmus.values().map(|e| absolute(&e.path)).collect();
        let inputs: Vec<_> = scenario
            .inputs
            .values()
            .map(|e| absolute(&e.path))
            .collect();
        for (entry, path) in scenario.fmus.values_mut().zip(fmus) {
            entry.path = path;
        }
        for (entry, path) in scenario.inputs.values_mut().zip(inputs) {
            entry.path = path;
        }
        scenario.to_toml()
    }

    /// Called after the record at `t_k`: saves the states if `k` is the save point.
    pub(super) fn save_if_due(&mut self) -> Result<()> {
        // On the grid only: a point where a step was cut at an input event has the
        // `k` of the grid point before it.
        if self.checkpoint.at != Some(self.k) || self.off_grid_ns.is_some() {
            return Ok(());
        }
        let mut instances = Vec::with_capacity(self.instances.len());
        for (instance, slave) in self.instances.iter_mut().zip(&self.plan.slaves) {
            instances.push(InstanceState {
                name: slave.name.clone(),
                guid: slave.fmu.model_description().guid.clone(),
                state: instance.serialize_state()?,
            });
        }
        self.checkpoint.saved = Some(SavedStates {
            point: self.k,
            sequence: self.k + self.cuts,
            time_ns: self.time_ns(),
            instances,
        });
        Ok(())
    }

    /// Checks saved states against this simulation: the same time grid point, the
    /// same instances, each from an FMU with the same GUID. The message names the
    /// first mismatch.
    pub fn check_saved_states(&self, saved: &SavedStates) -> std::result::Result<(), String> {
        if saved.point > self.plan.grid.steps {
            return Err(format!(
                "the state was saved at point {}, after the scenario's last point {}",
                saved.point, self.plan.grid.steps
            ));
        }
        if self.plan.grid.time_ns(saved.point) != saved.time_ns {
            return Err(format!(
                "the state was saved at t = {} s, but point {} of the scenario is at t = {} s",
                crate::time::format_seconds(saved.time_ns),
                saved.point,
                crate::time::format_seconds(self.plan.grid.time_ns(saved.point))
            ));
        }
        let names = |it: &mut dyn Iterator<Item = &str>| it.collect::<Vec<_>>().join(", ");
        let saved_names = names(&mut saved.instances.iter().map(|i| i.name.as_str()));
        let our_names = names(&mut self.plan.slaves.iter().map(|s| s.name.as_str()));
        if saved_names != our_names {
            return Err(format!(
                "the state file holds instances [{saved_names}], the scenario has [{our_names}]"
            ));
        }
        for (state, slave) in saved.instances.iter().zip(&self.plan.slaves) {
            let guid = &slave.fmu.model_description().guid;
            if &state.guid != guid {
                return Err(format!(
                    "instance `{}` was saved from an FMU with GUID {}, but {} has GUID {guid} \
                     (a different FMU, or another version of it)",
                    state.name,
                    state.guid,
                    slave.fmu.path().display()
                ));
            }
        }
        Ok(())
    }

    /// Like [`run`](Self::run), but from saved states: starts the observers,
    /// instantiates and initializes the FMUs, restores every instance's state
    /// (`fmi2DeSerializeFMUstate`, `fmi2SetFMUstate`) and runs from the saved point
    /// `k` to the stop time. The observers see points `k`, `k + 1`, ... only.
    ///
    /// The states must pass [`check_saved_states`](Self::check_saved_states); an FMU
    /// that refuses its bytes ends the run with its `fmi2Error` and message.
    pub fn run_resumed(
        &mut self,
        observers: &mut [&mut dyn Observer],
        saved: &SavedStates,
    ) -> Result<RunEnd> {
        if self.phase != super::Phase::Loaded {
            return Err(Error::Ended);
        }
        self.check_saved_states(saved)
            .map_err(|message| Error::scenario("resume", message))?;
        self.check_state_support("resuming from a saved state")?;
        self.plan.setup.metadata.insert(
            "resumed_from".to_string(),
            format!(
                "point {} (t = {} s)",
                saved.point,
                crate::time::format_seconds(saved.time_ns)
            ),
        );
        self.run_after(observers, |simulation| simulation.restore(saved))
    }

    /// Restores every instance's state and moves to the saved point.
    fn restore(&mut self, saved: &SavedStates) -> Result<()> {
        let result = self
            .instances
            .iter_mut()
            .zip(&saved.instances)
            .try_for_each(|(instance, state)| instance.restore_serialized_state(&state.state));
        if result.is_err() {
            self.phase = super::Phase::Ended;
        }
        result.map_err(|e| Error::from(e).at_time(saved.time_ns))?;
        // A Model Exchange instance comes back in the mode it was saved in
        // (Continuous-Time Mode, between the record and the step): an event iteration
        // there tells the next event time again, and restarts its solver.
        let t = crate::time::to_seconds(saved.time_ns);
        for (me, instance) in self.me.iter_mut().zip(&mut self.instances) {
            if let Some(me) = me {
                me.restored(instance, t)?;
            }
        }
        self.k = saved.point;
        self.cuts = saved.sequence.saturating_sub(saved.point);
        Ok(())
    }
}

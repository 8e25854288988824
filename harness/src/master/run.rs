//! The loop: instantiation and initialization, then at every communication point
//! exchange, record and step, and the end of the run.

use super::exchange::{
    batched_exchange, check_finite, exchange_one, prepare, read_batches, read_output, set_one,
};
use super::model_exchange::{ContinuousInputs, MeState, StepEnd};
use super::plan::Feed;
use super::{EndedBy, Phase, Simulation};
use crate::error::{Error, Result};
use std::sync::atomic::Ordering;

use crate::import::{Instance, LogMessage, Status, StepResult, Value, ValueKind};
use crate::observer::{EndReason, LogEntry, Observer, Point, RunEnd};
use crate::signals::SignalSource;
use crate::time::to_seconds;

impl Simulation {
    /// Instantiates every FMU, sets the start values, and runs the initialization
    /// mode: `fmi2Instantiate`, `fmi2SetupExperiment`, `fmi2Set*`,
    /// `fmi2EnterInitializationMode` for each, then `fmi2ExitInitializationMode` for
    /// each.
    fn initialize(&mut self) -> Result<()> {
        let start = to_seconds(self.plan.grid.start_ns);
        let stop = to_seconds(self.plan.grid.stop_ns);
        self.open_sources()?;
        let fmu_count = self.plan.slaves.len();
        for (i, slave) in self.plan.slaves.iter().enumerate() {
            // After a reset the instances are there already.
            if self.instances.len() == i {
                let instance =
                    slave
                        .fmu
                        .instantiate(&slave.name, slave.interface, slave.debug_logging)?;
                self.instances.push(instance);
            }
            let fed: Vec<(u32, ValueKind, &Value)> = self
                .plan
                .feeds
                .iter()
                .filter(|f| f.to == i && f.before_initialization)
                .map(|f| {
                    (
                        f.to_vr,
                        f.kind,
                        &self.values[fmu_count + f.source][f.column],
                    )
                })
                .collect();
            // Kept even on failure, so that its log reaches the observers.
            prepare(&mut self.instances[i], slave, &fed, start, stop)?;
        }
        for instance in &mut self.instances {
            instance.exit_initialization_mode()?;
        }
        // Model Exchange instances are in Event Mode now: the first point's exchange
        // is followed by the initial event iteration. (No state at all for a run of
        // Co-Simulation instances only: its loop stays as it is.)
        self.me.clear();
        if self.plan.slaves.iter().all(|slave| slave.solver.is_none()) {
            return Ok(());
        }
        self.me = self
            .plan
            .slaves
            .iter()
            .map(|slave| {
                slave.solver.map(|settings| {
                    MeState::new(&slave.name, slave.fmu.model_description(), settings)
                })
            })
            .collect();
        Ok(())
    }

    /// Opens every signal source's file and reads its values at the start time into
    /// its record row.
    fn open_sources(&mut self) -> Result<()> {
        let fmu_count = self.plan.slaves.len();
        for (s, (source, slot)) in self.plan.sources.iter().zip(&mut self.readers).enumerate() {
            let mut reader = SignalSource::open(&source.header, source.columns.clone())?;
            reader.sample(self.plan.grid.start_ns, &mut self.values[fmu_count + s])?;
            *slot = Some(reader);
        }
        Ok(())
    }

    /// Passes the instances' log messages to the observers, stamped `time_ns`.
    /// Checking that there are none is on the path of every point; the passing is
    /// not.
    #[inline]
    fn forward_logs(&mut self, observers: &mut [&mut dyn Observer], time_ns: i64) -> Result<()> {
        if self.instances.iter().any(Instance::has_log) {
            self.forward_waiting_logs(observers, time_ns)
        } else {
            Ok(())
        }
    }

    #[inline(never)]
    fn forward_waiting_logs(
        &mut self,
        observers: &mut [&mut dyn Observer],
        time_ns: i64,
    ) -> Result<()> {
        for (instance, setup) in self.instances.iter().zip(&self.plan.setup.instances) {
            self.logs.clear();
            instance.drain_log(&mut self.logs);
            for message in &self.logs {
                let entry = LogEntry {
                    time_ns,
                    instance: &setup.name,
                    message,
                };
                for o in observers.iter_mut() {
                    o.log(&entry)?;
                }
            }
        }
        self.logs.clear();
        Ok(())
    }

    /// Starts the observers, then instantiates and initializes the FMUs, passing the
    /// messages they log on to the observers. Called by [`run`](Self::run) and, when
    /// needed, by [`advance`](Self::advance). Errors carry the start time.
    pub fn start(&mut self, observers: &mut [&mut dyn Observer]) -> Result<()> {
        match self.phase {
            Phase::Loaded => {}
            Phase::Running => return Ok(()),
            Phase::Ended => return Err(Error::Ended),
        }
        for o in observers.iter_mut() {
            o.start(&self.plan.setup)?;
        }
        let start_ns = self.plan.grid.start_ns;
        // What loading accepted but is worth saying, as warnings of the instance.
        for slave in &self.plan.slaves {
            for warning in slave.fmu.warnings() {
                let message = LogMessage {
                    status: Status::Warning,
                    category: "cosim".to_string(),
                    message: format!("{}: {warning}", slave.fmu.path().display()),
                };
                let entry = LogEntry {
                    time_ns: start_ns,
                    instance: &slave.name,
                    message: &message,
                };
                for o in observers.iter_mut() {
                    o.log(&entry)?;
                }
            }
        }
        let result = self.initialize();
        if result.is_err() {
            self.phase = Phase::Ended;
        } else {
            self.phase = Phase::Running;
        }
        let logged = self.forward_logs(observers, start_ns);
        result.map_err(|e| at_time(e, start_ns))?;
        logged
    }

    /// Step 1 at `t_k`: what the signal sources give, then every connection, in
    /// dependency order.
    fn exchange(&mut self) -> Result<()> {
        let time_ns = self.time_ns();
        let ended = self.ended.as_ref().map(|e| e.instance);
        if !self.readers.is_empty() {
            self.feed(time_ns, ended)?;
        }
        for g in &mut self.plan.exchanges {
            if ended == Some(g.connections[0].to) {
                // An instance that ended the run takes no more inputs; what feeds
                // it is still read, for the record.
                for e in &g.connections {
                    let (instance, slave) =
                        (&mut self.instances[e.from], &self.plan.slaves[e.from]);
                    read_output(instance, slave, &mut self.values, e, time_ns)?;
                }
                continue;
            }
            if !(g.batched() && batched_exchange(&mut self.instances, &mut self.values, g)?) {
                // One connection at a time: other types, and a batch that read a
                // value that is not finite, which this repeats so that the
                // connections before that one are set and recorded and the error
                // names it, as without batching.
                for e in &g.connections {
                    exchange_one(
                        &mut self.instances,
                        &self.plan.slaves,
                        &mut self.values,
                        e,
                        time_ns,
                    )?;
                }
            }
        }
        Ok(())
    }

    /// Reads every source at `time_ns` into its record row and sets its columns on the
    /// inputs they feed (not on an instance that ended the run).
    #[inline(never)]
    fn feed(&mut self, time_ns: i64, ended: Option<usize>) -> Result<()> {
        let fmu_count = self.plan.slaves.len();
        for (s, reader) in self.readers.iter_mut().enumerate() {
            if let Some(reader) = reader.as_mut() {
                reader.sample(time_ns, &mut self.values[fmu_count + s])?;
            }
        }
        for f in &self.plan.feeds {
            if ended == Some(f.to) {
                continue;
            }
            // A Model Exchange instance takes a discrete input in Event Mode only; out
            // of it (no input event) the value has not changed.
            if !f.continuous
                && self
                    .me
                    .get(f.to)
                    .and_then(Option::as_ref)
                    .is_some_and(|me| !me.in_event_mode())
            {
                continue;
            }
            let (fmus, sources) = self.values.split_at_mut(fmu_count);
            let value = &sources[f.source][f.column];
            set_one(&mut self.instances[f.to], f.to_vr, f.kind, f.array, value)?;
            if let Some(slot) = f.to_slot {
                fmus[f.to][slot].assign(value);
            }
        }
        Ok(())
    }

    /// Step 2 at `t_k`: read the outputs no connection has read, and hand the point
    /// to the observers.
    fn record(&mut self, observers: &mut [&mut dyn Observer]) -> Result<()> {
        if observers.is_empty() {
            return Ok(());
        }
        let time_ns = self.time_ns();
        for ((slave, instance), record) in self
            .plan
            .slaves
            .iter_mut()
            .zip(&mut self.instances)
            .zip(&mut self.values)
        {
            read_batches(instance, slave, record, time_ns)?;
            let r = &slave.reads;
            for &(vr, kind, slot) in &r.others {
                instance.get_value(vr, kind, &mut record[slot])?;
                check_finite(instance, &slave.names, slot, &record[slot], time_ns)?;
            }
        }
        let point = Point {
            index: self.k + self.cuts,
            time_ns,
            values: &self.values,
        };
        for o in observers.iter_mut() {
            o.record(&point)?;
        }
        Ok(())
    }

    /// Step 3: `fmi2DoStep(t_k, step)` on every instance; then `k += 1`. Returns
    /// whether another point follows: not when an instance ended the run at `t_k`
    /// itself.
    #[inline(always)]
    fn step(&mut self) -> Result<bool> {
        let t_k = self.time_ns();
        let next_grid = self.plan.grid.time_ns(self.k + 1);
        if !self.me.is_empty() || self.plan.cut_at_events {
            return self.step_with_events(t_k, next_grid);
        }
        // Co-Simulation instances only, on the grid: the per-point path.
        self.do_steps(t_k, next_grid)?;
        self.k += 1;
        self.off_grid_ns = None;
        Ok(self.after_step(t_k, next_grid))
    }

    /// [`step`](Self::step) with Model Exchange instances or input events to cut the
    /// step at.
    #[inline(never)]
    fn step_with_events(&mut self, t_k: i64, next_grid: i64) -> Result<bool> {
        if self.me.iter().flatten().any(MeState::has_pending) {
            return self.handle_pending_events(t_k);
        }
        let (mut end, input_event) = if self.plan.cut_at_events {
            self.next_input_event(t_k, next_grid)?
        } else {
            (next_grid, false)
        };
        if self.me.is_empty() {
            self.do_steps(t_k, end)?;
        } else {
            let event_end = end;
            end = self.step_mixed(t_k, end)?;
            // The point reached is the sources' input event unless an event of the
            // FMU's own came first.
            self.input_event = input_event && end == event_end;
        }
        if end == next_grid {
            self.k += 1;
            self.off_grid_ns = None;
        } else {
            // A step cut at an input event or a single FMU's event: the next point is
            // off the grid.
            self.cuts += 1;
            self.off_grid_ns = Some(end);
        }
        Ok(self.after_step(t_k, end))
    }

    /// `DoStep` from `t_k` to `end` on every instance (all Co-Simulation).
    #[inline(always)]
    fn do_steps(&mut self, t_k: i64, end: i64) -> Result<()> {
        let (t, h) = (to_seconds(t_k), to_seconds(end - t_k));
        for (i, instance) in self.instances.iter_mut().enumerate() {
            if let StepResult::Ended {
                signal,
                last_successful_time,
                message,
            } = instance.do_step(t, h)?
            {
                let ended = ended_by_fmu(signal, last_successful_time, message, i, t_k, end);
                // The first instance to end the run is the one named.
                self.ended.get_or_insert(ended);
            }
        }
        Ok(())
    }

    /// After a step from `t_k` to `end`: whether another point follows, not when an
    /// instance ended the run at `t_k` itself.
    #[inline]
    fn after_step(&mut self, t_k: i64, end: i64) -> bool {
        let Some(ended) = &mut self.ended else {
            return true;
        };
        if ended.time_ns <= t_k {
            // Nothing was done since the point already recorded.
            ended.point_pending = false;
            return false;
        }
        if ended.time_ns != end {
            self.off_grid_ns = Some(ended.time_ns);
        }
        true
    }

    /// The step from `t_k` to `end` of a run with Model Exchange instances: those step
    /// with their solvers, the others with `DoStep`. Returns where the step ended:
    /// `end`, or a single FMU's event before it.
    fn step_mixed(&mut self, t_k: i64, end: i64) -> Result<i64> {
        let t = to_seconds(t_k);
        let single = self.plan.single_fmu;
        let fmu_count = self.plan.slaves.len();
        let mut reached = end;
        for (i, (instance, me)) in self.instances.iter_mut().zip(&mut self.me).enumerate() {
            let Some(me) = me else {
                if let StepResult::Ended {
                    signal,
                    last_successful_time,
                    message,
                } = instance.do_step(t, to_seconds(end - t_k))?
                {
                    let ended = ended_by_fmu(signal, last_successful_time, message, i, t_k, end);
                    self.ended.get_or_insert(ended);
                }
                continue;
            };
            let mut file_inputs = FileInputs {
                instance: i,
                readers: &mut self.readers,
                feeds: &self.plan.feeds,
                rows: &mut self.values[fmu_count..],
            };
            let interpolated =
                single && self.plan.feeds.iter().any(|f| f.to == i && f.interpolated);
            let inputs: Option<&mut dyn ContinuousInputs> =
                interpolated.then_some(&mut file_inputs as &mut dyn ContinuousInputs);
            match me.step(instance, (t, to_seconds(end), end), inputs, single)? {
                StepEnd::Reached => {}
                StepEnd::Event(time) => reached = reached.min(ns(time).max(t_k)),
                StepEnd::Ended { time, signal } => {
                    let ended =
                        ended_by_fmu(signal, Some(time), ENDED_MESSAGE.to_string(), i, t_k, end);
                    self.ended.get_or_insert(ended);
                }
            }
        }
        Ok(reached)
    }

    /// Handles the events a single FMU's last step stopped at (its point before the
    /// event is recorded): the point after it follows, at the same time.
    fn handle_pending_events(&mut self, t_k: i64) -> Result<bool> {
        for (i, (instance, me)) in self.instances.iter_mut().zip(&mut self.me).enumerate() {
            if let Some(me) = me
                && let Some(StepEnd::Ended { signal, .. }) = me.handle_pending(instance)?
            {
                self.ended.get_or_insert(EndedBy {
                    instance: i,
                    time_ns: t_k,
                    message: ENDED_MESSAGE.to_string(),
                    signal,
                    point_pending: true,
                });
            }
        }
        self.cuts += 1;
        self.off_grid_ns = Some(t_k);
        Ok(true)
    }

    /// Where a step from `t_k` ends when steps are cut at input events: the first
    /// event of any source after `t_k`, if it comes at or before `next_grid`, and
    /// whether there is one there.
    #[inline(never)]
    fn next_input_event(&mut self, t_k: i64, next_grid: i64) -> Result<(i64, bool)> {
        let mut end = next_grid;
        let mut event = false;
        for reader in &mut self.readers {
            if let Some(reader) = reader.as_mut()
                && let Some(at) = reader.next_event(t_k, end)?
            {
                end = end.min(at);
                event = true;
            }
        }
        Ok((end, event))
    }

    /// One communication point: exchange and record at `t_k`, then, unless `t_k` is
    /// the stop time, step to `t_{k+1}`. Returns whether another point follows.
    /// Errors, and the messages the FMUs log meanwhile (also those of the step), carry
    /// the time `t_k`.
    pub fn advance(&mut self, observers: &mut [&mut dyn Observer]) -> Result<bool> {
        match self.phase {
            Phase::Loaded => self.start(observers)?,
            Phase::Running => {}
            Phase::Ended => return Err(Error::Ended),
        }
        if self.last_point_ns == Some(self.plan.grid.stop_ns)
            || self.ended.as_ref().is_some_and(|e| !e.point_pending)
        {
            // The last point is done; only `finish` remains.
            return Ok(false);
        }
        let time_ns = self.time_ns();
        let result = self.advance_inner(observers);
        let logged = self.forward_logs(observers, time_ns);
        if result.is_err() {
            self.phase = Phase::Ended;
        }
        let more = result.map_err(|e| at_time(e, time_ns))?;
        logged?;
        Ok(more)
    }

    fn advance_inner(&mut self, observers: &mut [&mut dyn Observer]) -> Result<bool> {
        if !self.me.is_empty() {
            self.enter_event_modes()?;
        }
        self.exchange()?;
        if !self.me.is_empty() {
            self.leave_event_modes()?;
        }
        self.record(observers)?;
        self.save_if_due()?;
        self.points += 1;
        self.last_point_ns = Some(self.time_ns());
        if let Some(ended) = &mut self.ended {
            ended.point_pending = false;
            return Ok(false);
        }
        let pending = self.me.iter().flatten().any(MeState::has_pending);
        if self.k >= self.plan.grid.steps && !pending {
            return Ok(false);
        }
        self.step()
    }

    /// Before the exchange: Event Mode for the Model Exchange instances whose discrete
    /// inputs may change at this point (every point, for those that have such inputs;
    /// an input event of the signal sources, for all).
    fn enter_event_modes(&mut self) -> Result<()> {
        for ((me, instance), slave) in self
            .me
            .iter_mut()
            .zip(&mut self.instances)
            .zip(&self.plan.slaves)
        {
            if let Some(me) = me
                && (self.input_event || slave.discrete_inputs)
            {
                me.enter_event_mode(instance)?;
            }
        }
        Ok(())
    }

    /// After the exchange: the event iteration of the instances in Event Mode, which
    /// may end the run (at this point, which is then recorded as the last).
    fn leave_event_modes(&mut self) -> Result<()> {
        let time_ns = self.time_ns();
        for (i, (me, instance)) in self.me.iter_mut().zip(&mut self.instances).enumerate() {
            let Some(me) = me else { continue };
            if let Some(StepEnd::Ended { signal, .. }) =
                me.leave_event_mode(instance, to_seconds(time_ns))?
            {
                self.ended.get_or_insert(EndedBy {
                    instance: i,
                    time_ns,
                    message: ENDED_MESSAGE.to_string(),
                    signal,
                    point_pending: true,
                });
            }
        }
        self.input_event = false;
        Ok(())
    }

    fn stop_requested(&self) -> bool {
        self.stop.as_ref().is_some_and(|f| f.load(Ordering::SeqCst))
    }

    /// Runs from the current point to the stop time (or a stop request) and finishes
    /// the observers, whatever happens.
    ///
    /// Returns how the run ended: [`EndReason::Completed`] or
    /// [`EndReason::Interrupted`]. A failed FMI call or an unusable value is an error;
    /// the observers have been told ([`EndReason::Failed`]) and finished by then, so an
    /// MCAP file is complete and readable up to the point of failure.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> Result<RunEnd> {
        self.run_after(observers, |_| Ok(()))
    }

    /// [`start`](Self::start), then `prepare`, then the points to the stop time (or a
    /// stop request), and [`finish`](Self::finish) whatever happened: the body of
    /// [`run`](Self::run) and of resuming from saved states.
    pub(super) fn run_after(
        &mut self,
        observers: &mut [&mut dyn Observer],
        prepare: impl FnOnce(&mut Self) -> Result<()>,
    ) -> Result<RunEnd> {
        let outcome = self
            .start(observers)
            .and_then(|()| prepare(self))
            .and_then(|()| self.run_loop(observers));
        let reason = match &outcome {
            Ok(reason) => reason.clone(),
            Err(e) => EndReason::Failed(e.to_string()),
        };
        let finished = self.finish(observers, reason);
        outcome?;
        finished
    }

    /// The one run loop: points until the stop time, an FMU ends the run, a stop
    /// request, or an observer's stop hook.
    fn run_loop(&mut self, observers: &mut [&mut dyn Observer]) -> Result<EndReason> {
        loop {
            if !self.advance(observers)? {
                return Ok(self.end_reason());
            }
            if self.stop_requested() {
                return Ok(EndReason::Interrupted);
            }
            if observers.iter().any(|o| o.stop_requested()) {
                return Ok(EndReason::StoppedByObserver);
            }
        }
    }

    /// How a run that ran out of points ended: an FMU ended it, or it completed.
    fn end_reason(&self) -> EndReason {
        match &self.ended {
            Some(e) => EndReason::EndedByFmu {
                instance: self.plan.slaves[e.instance].name.clone(),
                signal: e.signal,
                time_ns: self.last_point_ns.unwrap_or(e.time_ns),
                message: e.message.clone(),
            },
            None => EndReason::Completed,
        }
    }

    /// Terminates the instances (unless the run failed), notes how the run ended in
    /// the log, and finishes the observers. Called by [`run`](Self::run). Idempotent.
    pub fn finish(
        &mut self,
        observers: &mut [&mut dyn Observer],
        reason: EndReason,
    ) -> Result<RunEnd> {
        let end = RunEnd {
            reason: reason.clone(),
            points: self.points,
            last_time_ns: self.last_point_ns,
        };
        let note_time_ns = self.last_point_ns.unwrap_or_else(|| self.time_ns());
        if self.finished {
            return Ok(end);
        }
        self.finished = true;
        self.phase = Phase::Ended;
        let mut first_error = None;
        if !matches!(reason, EndReason::Failed(_)) {
            for instance in &mut self.instances {
                if let Err(e) = instance.terminate() {
                    first_error.get_or_insert(e.into());
                }
            }
        }
        if let Err(e) = self.forward_logs(observers, note_time_ns) {
            first_error.get_or_insert(e);
        }
        let note = match &reason {
            EndReason::Completed | EndReason::StoppedByObserver => None,
            EndReason::EndedByFmu { .. } => Some((Status::Ok, format!("run ended: {reason}"))),
            EndReason::Interrupted => Some((
                Status::Warning,
                format!(
                    "interrupted: stopped after t = {} s",
                    crate::time::format_seconds(note_time_ns)
                ),
            )),
            EndReason::Failed(message) => Some((Status::Error, format!("run stopped: {message}"))),
        };
        if let Some((status, message)) = note {
            let message = LogMessage {
                status,
                category: "cosim".to_string(),
                message,
            };
            let entry = LogEntry {
                time_ns: note_time_ns,
                instance: "cosim",
                message: &message,
            };
            for o in observers.iter_mut() {
                if let Err(e) = o.log(&entry) {
                    first_error.get_or_insert(e);
                }
            }
        }
        for o in observers.iter_mut() {
            if let Err(e) = o.finish(&end) {
                first_error.get_or_insert(e);
            }
        }
        match first_error {
            Some(e) => Err(e),
            None => Ok(end),
        }
    }
}

#[cold]
#[inline(never)]
fn at_time(error: Error, time_ns: i64) -> Error {
    error.at_time(time_ns)
}

/// The message of a Model Exchange instance that ends the run.
const ENDED_MESSAGE: &str = "the FMU asked to end the simulation";

/// A time in seconds as whole nanoseconds (saturated beyond the range).
fn ns(t: f64) -> i64 {
    crate::time::nearest_nanos(t).unwrap_or(if t > 0.0 { i64::MAX } else { i64::MIN })
}

/// A single FMU's continuous inputs from its signal files, set at the times its
/// solver evaluates it.
struct FileInputs<'a> {
    instance: usize,
    readers: &'a mut [Option<SignalSource>],
    feeds: &'a [Feed],
    /// The sources' record rows.
    rows: &'a mut [Vec<Value>],
}

impl ContinuousInputs for FileInputs<'_> {
    fn set_at(&mut self, instance: &mut Instance, t: f64) -> Result<()> {
        let t_ns = ns(t);
        let mine = |f: &&Feed| f.to == self.instance && f.interpolated && f.continuous;
        for (s, reader) in self.readers.iter_mut().enumerate() {
            if let Some(reader) = reader
                && self.feeds.iter().filter(mine).any(|f| f.source == s)
            {
                reader.sample(t_ns, &mut self.rows[s])?;
            }
        }
        for f in self.feeds.iter().filter(mine) {
            set_one(
                instance,
                f.to_vr,
                f.kind,
                f.array,
                &self.rows[f.source][f.column],
            )?;
        }
        Ok(())
    }

    fn next_row_ns(&self, t_ns: i64) -> Option<i64> {
        self.readers
            .iter()
            .flatten()
            .filter_map(SignalSource::next_row_ns)
            .filter(|&r| r > t_ns)
            .min()
    }
}

/// The end of the run an FMU asked for in its step from `t_k` to `t_next`: at its
/// last successful time (between the two, within a microsecond of either that point;
/// `t_next` if it cannot say). Off the path of every step.
#[cold]
#[inline(never)]
fn ended_by_fmu(
    signal: &'static str,
    last_successful_time: Option<f64>,
    message: String,
    index: usize,
    t_k: i64,
    t_next: i64,
) -> EndedBy {
    let time_ns = match last_successful_time {
        Some(t) if t.is_finite() => {
            let ns = (t * crate::time::NANOS_PER_SECOND as f64).round();
            // Within a microsecond of a grid point is that point.
            let ns = ns.clamp(t_k as f64, t_next as f64) as i64;
            if t_next - ns < 1_000 {
                t_next
            } else if ns - t_k < 1_000 {
                t_k
            } else {
                ns
            }
        }
        _ => t_next,
    };
    EndedBy {
        instance: index,
        time_ns,
        message,
        signal,
        point_pending: true,
    }
}

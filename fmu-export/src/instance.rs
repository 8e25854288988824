//! One FMU instance: the model, the state machine, the time and the logger.
//!
//! Every method here is safe Rust and returns a [`Result`]; the `ffi` module maps it to
//! an `fmi2Status`. A rejected call changes nothing.

use crate::logging::{Category, Logger};
use crate::snapshot::{Snapshot, StoredValue};
use crate::state::{Function, ModelState, Standard};
use crate::{Failure, FailureStatus, FmuModel, Result, StepError, Success};
use model_description::{Causality, Kind, ScalarVariable, VarType, Variability, format_real};

/// The interface an instance was created for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmuKind {
    ModelExchange,
    CoSimulation,
}

/// `fmi2StatusKind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusKind {
    DoStepStatus,
    PendingStatus,
    LastSuccessfulTime,
    Terminated,
}

impl StatusKind {
    /// Decodes the C enum value.
    pub fn from_raw(raw: i32) -> Option<StatusKind> {
        match raw {
            0 => Some(StatusKind::DoStepStatus),
            1 => Some(StatusKind::PendingStatus),
            2 => Some(StatusKind::LastSuccessfulTime),
            3 => Some(StatusKind::Terminated),
            _ => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            StatusKind::DoStepStatus => "fmi2DoStepStatus",
            StatusKind::PendingStatus => "fmi2PendingStatus",
            StatusKind::LastSuccessfulTime => "fmi2LastSuccessfulTime",
            StatusKind::Terminated => "fmi2Terminated",
        }
    }
}

/// An instance of model `M`.
pub struct Instance<M: FmuModel> {
    name: String,
    standard: Standard,
    kind: FmuKind,
    logger: Logger,
    state: ModelState,
    time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    terminated_by_model: bool,
    model: M,
}

/// Relative tolerance when comparing a communication point with the instance's time.
const TIME_TOLERANCE: f64 = 1e-9;

impl<M: FmuModel> Instance<M> {
    /// A new instance in state `Instantiated`, with every start value applied.
    pub fn new(name: impl Into<String>, kind: FmuKind, logger: Logger) -> Self {
        Self::for_standard(Standard::Fmi2, name, kind, logger)
    }

    /// A new instance created through `standard`'s API.
    pub fn for_standard(
        standard: Standard,
        name: impl Into<String>,
        kind: FmuKind,
        logger: Logger,
    ) -> Self {
        Instance {
            name: name.into(),
            standard,
            kind,
            logger,
            state: ModelState::Instantiated,
            time: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
            terminated_by_model: false,
            model: fresh_model::<M>(),
        }
    }

    /// The instance name given to `fmi2Instantiate`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The standard the instance was created through.
    pub fn standard(&self) -> Standard {
        self.standard
    }

    /// The C name of `function` in the instance's standard, for messages.
    #[inline]
    pub fn name_of(&self, function: Function) -> &'static str {
        function.name_in(self.standard)
    }

    /// The name of a variable type in the instance's standard (`Real` or `Float64`).
    pub fn type_name(&self, ty: VarType) -> &'static str {
        match (self.standard, ty) {
            (Standard::Fmi3, VarType::Real) => "Float64",
            (Standard::Fmi3, VarType::Integer) => "Int32",
            _ => ty.as_str(),
        }
    }

    /// The state machine's current state.
    pub fn state(&self) -> ModelState {
        self.state
    }

    /// The simulation time \[s\]: the end of the last completed step.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The end of the last successful step \[s\] (Co-Simulation).
    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    /// Whether the model asked to end the simulation (a discarded step).
    pub fn terminated_by_model(&self) -> bool {
        self.terminated_by_model
    }

    /// The model, for reading.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The logger.
    #[inline]
    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// Marks the instance unusable after a panic inside the model.
    pub(crate) fn poison(&mut self) {
        self.state = ModelState::Error;
    }

    /// Checks that `function` may be called in the current state.
    #[inline(always)]
    pub fn check_state(&self, function: Function) -> Result<()> {
        if function
            .allowed_in_standard(self.standard)
            .contains(self.state)
        {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "{}: illegal call sequence: not allowed in state {}",
                self.name_of(function),
                self.state.name_in(self.standard)
            )))
        }
    }

    /// Logs a failure under its status category.
    pub fn log_failure(&self, failure: &Failure) {
        let category = match failure.status {
            FailureStatus::Discard => Category::Discard,
            FailureStatus::Error => Category::Error,
        };
        self.logger.log(category, &failure.message);
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result {
        self.logger.set_debug_logging(on, categories).map_err(|e| {
            Failure::error(format!("{}: {e}", self.name_of(Function::SetDebugLogging)))
        })?;
        Ok(Success::Ok)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Result {
        if !start_time.is_finite() {
            return Err(Failure::error(format!(
                "{}: startTime must be finite, got {start_time}",
                self.name_of(Function::SetupExperiment)
            )));
        }
        if let Some(stop) = stop_time
            && (stop.is_nan() || stop < start_time)
        {
            return Err(Failure::error(format!(
                "{}: stopTime {stop} is before startTime {start_time}",
                self.name_of(Function::SetupExperiment)
            )));
        }
        self.time = start_time;
        self.last_successful_time = start_time;
        self.stop_time = stop_time;
        Ok(Success::Ok)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result {
        self.state = ModelState::InitializationMode;
        Ok(Success::Ok)
    }

    /// `fmi2ExitInitializationMode`: the model checks its parameters.
    pub fn exit_initialization_mode(&mut self) -> Result {
        self.model.exit_initialization().map_err(|e| {
            Failure::error(format!(
                "{}: {e}",
                self.name_of(Function::ExitInitializationMode)
            ))
        })?;
        self.state = match self.kind {
            FmuKind::CoSimulation => ModelState::StepComplete,
            FmuKind::ModelExchange => ModelState::EventMode,
        };
        Ok(Success::Ok)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result {
        self.state = ModelState::Terminated;
        Ok(Success::Ok)
    }

    /// `fmi2Reset`: back to `Instantiated` with every start value. The logger keeps its
    /// settings.
    pub fn reset(&mut self) -> Result {
        self.model = fresh_model::<M>();
        self.state = ModelState::Instantiated;
        self.time = 0.0;
        self.stop_time = None;
        self.last_successful_time = 0.0;
        self.terminated_by_model = false;
        Ok(Success::Ok)
    }

    #[inline]
    fn variable(
        &self,
        vr: u32,
        expected: VarType,
        function: Function,
    ) -> Result<&'static ScalarVariable<M>> {
        let variables = M::variables();
        let var = variables.get(vr as usize).ok_or_else(|| {
            Failure::error(format!(
                "{}: unknown value reference {vr} (the model has {} variables, 0 to {})",
                self.name_of(function),
                variables.len(),
                variables.len().saturating_sub(1)
            ))
        })?;
        let actual = var.kind.var_type();
        if actual != expected {
            return Err(Failure::error(format!(
                "{}: value reference {vr} ({}) is {} {}, not {} {}",
                self.name_of(function),
                var.name,
                article(self.type_name(actual)),
                self.type_name(actual),
                article(self.type_name(expected)),
                self.type_name(expected)
            )));
        }
        Ok(var)
    }

    /// Whether the variable may be set in the current state.
    #[inline]
    fn check_settable(&self, vr: u32, var: &ScalarVariable<M>, function: Function) -> Result<()> {
        let refuse = |why: &str| {
            Err(Failure::error(format!(
                "{}: cannot set {} (value reference {vr}): {why}",
                self.name_of(function),
                var.name
            )))
        };
        if !var.kind.is_settable() || var.variability == Variability::Constant {
            return refuse(&format!(
                "it is {} {}, which an importer does not set",
                article(var.causality.as_str()),
                var.causality.as_str()
            ));
        }
        let initializing = matches!(
            self.state,
            ModelState::Instantiated | ModelState::InitializationMode
        );
        if initializing {
            return Ok(());
        }
        match (var.causality, var.variability) {
            (Causality::Input, _) => Ok(()),
            (Causality::Parameter, Variability::Tunable) => Ok(()),
            (Causality::Parameter, Variability::Fixed) => refuse(&format!(
                "it is a fixed parameter, which can only be set before {}",
                self.name_of(Function::ExitInitializationMode)
            )),
            _ => refuse(&format!("not settable in state {}", self.state.name())),
        }
    }

    /// Whether a variable that has a setter may be set now, given whether the
    /// instance is before `fmi2ExitInitializationMode` (`early`): the quick test that
    /// [`check_settable`](Self::check_settable) explains when it fails.
    #[inline(always)]
    fn settable_in(var: &ScalarVariable<M>, early: bool) -> bool {
        var.variability != Variability::Constant
            && (early
                || var.causality == Causality::Input
                || (var.causality == Causality::Parameter
                    && var.variability == Variability::Tunable))
    }

    /// Why `vr` cannot be set now, off the fast path.
    #[cold]
    #[inline(never)]
    fn set_failure(&self, vr: u32, expected: VarType, function: Function) -> Failure {
        match self
            .variable(vr, expected, function)
            .and_then(|var| self.check_settable(vr, var, function))
        {
            Err(failure) => failure,
            Ok(()) => Failure::error(format!(
                "{}: value reference {vr} cannot be set",
                self.name_of(function)
            )),
        }
    }

    /// `fmi2GetReal`. A non-finite value is an error, never returned with `fmi2OK`.
    #[inline]
    pub fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> Result {
        let variables = M::variables();
        for (out, &vr) in values.iter_mut().zip(vrs) {
            let Some(ScalarVariable {
                kind: Kind::Real(real),
                ..
            }) = variables.get(vr as usize)
            else {
                return Err(self.lookup_failure(vr, VarType::Real, Function::GetReal));
            };
            let v = (real.get)(&self.model);
            if !v.is_finite() {
                return Err(non_finite_output(
                    self.name_of(Function::GetReal),
                    vr,
                    variables[vr as usize].name,
                    v,
                ));
            }
            *out = v;
        }
        Ok(Success::Ok)
    }

    /// Why [`variable`](Self::variable) refuses `vr`, off the fast paths.
    #[cold]
    #[inline(never)]
    fn lookup_failure(&self, vr: u32, expected: VarType, function: Function) -> Failure {
        match self.variable(vr, expected, function) {
            Err(failure) => failure,
            Ok(var) => Failure::error(format!(
                "{}: value reference {vr} ({}) cannot be read",
                self.name_of(function),
                var.name
            )),
        }
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&self, vrs: &[u32], values: &mut [i32]) -> Result {
        for (i, &vr) in vrs.iter().enumerate() {
            let var = self.variable(vr, VarType::Integer, Function::GetInteger)?;
            let Kind::Integer(int) = &var.kind else {
                unreachable!()
            };
            values[i] = (int.get)(&self.model);
        }
        Ok(Success::Ok)
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&self, vrs: &[u32], values: &mut [bool]) -> Result {
        for (i, &vr) in vrs.iter().enumerate() {
            let var = self.variable(vr, VarType::Boolean, Function::GetBoolean)?;
            let Kind::Boolean(b) = &var.kind else {
                unreachable!()
            };
            values[i] = (b.get)(&self.model);
        }
        Ok(Success::Ok)
    }

    /// `fmi2GetString`: the models have no String variables, so any value reference is unknown.
    pub fn no_strings(&self, vrs: &[u32], function: Function) -> Result {
        self.no_values(vrs, function, "String")
    }

    /// A getter or setter of a type the model has no variable of (`String`, and in
    /// FMI 3.0 `Float32`, `Int8`, …): refuses the first value reference, naming its
    /// real type; an empty list is fine.
    pub fn no_values(&self, vrs: &[u32], function: Function, type_name: &str) -> Result {
        match vrs.first() {
            None => Ok(Success::Ok),
            Some(&vr) => match M::variables().get(vr as usize) {
                Some(var) => {
                    let actual = self.type_name(var.kind.var_type());
                    Err(Failure::error(format!(
                        "{}: value reference {vr} ({}) is {} {actual}, not {} {type_name}",
                        self.name_of(function),
                        var.name,
                        article(actual),
                        article(type_name)
                    )))
                }
                None => Err(Failure::error(format!(
                    "{}: unknown value reference {vr}",
                    self.name_of(function)
                ))),
            },
        }
    }

    /// Sets `values` on `vrs` for `function`: every value is checked first (the
    /// variable exists, has type `ty`, may be set now, and passes `check`), and only
    /// when all pass are they applied, in order. Nothing is allocated: this runs at
    /// every communication point.
    fn set_all<T: Copy>(
        &mut self,
        function: Function,
        ty: VarType,
        vrs: &[u32],
        values: &[T],
        check: impl Fn(&ScalarVariable<M>, u32, T) -> Result<()>,
        setter: impl Fn(&ScalarVariable<M>) -> Option<fn(&mut M, T)>,
    ) -> Result {
        let variables = M::variables();
        let early = matches!(
            self.state,
            ModelState::Instantiated | ModelState::InitializationMode
        );
        for (&vr, &v) in vrs.iter().zip(values) {
            // A setter of type T means the variable has the type asked for and the
            // table lets the importer set it.
            match variables.get(vr as usize) {
                Some(var) if setter(var).is_some() && Self::settable_in(var, early) => {
                    check(var, vr, v)?
                }
                _ => return Err(self.set_failure(vr, ty, function)),
            }
        }
        for (&vr, &v) in vrs.iter().zip(values) {
            // Checked above: the reference exists and the variable has a setter.
            if let Some(set) = setter(&variables[vr as usize]) {
                set(&mut self.model, v);
            }
        }
        Ok(Success::Ok)
    }

    /// `fmi2SetReal`. All values are checked before any is applied.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result {
        let function = Function::SetReal;
        // The name only for messages: it depends on the instance's standard, so it is
        // looked up on the failure paths alone.
        let standard = self.standard;
        self.set_all(
            function,
            VarType::Real,
            vrs,
            values,
            |var, vr, v| {
                let Kind::Real(real) = &var.kind else {
                    unreachable!("the type was checked")
                };
                if !v.is_finite() {
                    return Err(Failure::error(format!(
                        "{}: {} (value reference {vr}) must be finite, got {v}",
                        function.name_in(standard),
                        var.name
                    )));
                }
                check_range(
                    || function.name_in(standard),
                    var.name,
                    vr,
                    v,
                    real.min,
                    real.max,
                    format_real,
                )
            },
            |var| match &var.kind {
                Kind::Real(real) => real.set,
                _ => None,
            },
        )
    }

    /// `fmi2SetInteger`. All values are checked before any is applied.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result {
        let function = Function::SetInteger;
        let standard = self.standard;
        self.set_all(
            function,
            VarType::Integer,
            vrs,
            values,
            |var, vr, v| {
                let Kind::Integer(int) = &var.kind else {
                    unreachable!("the type was checked")
                };
                check_range(
                    || function.name_in(standard),
                    var.name,
                    vr,
                    v,
                    int.min,
                    int.max,
                    |x| x.to_string(),
                )
            },
            |var| match &var.kind {
                Kind::Integer(int) => int.set,
                _ => None,
            },
        )
    }

    /// `fmi2SetBoolean`. All values are checked before any is applied.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result {
        self.set_all(
            Function::SetBoolean,
            VarType::Boolean,
            vrs,
            values,
            |_, _, _| Ok(()),
            |var| match &var.kind {
                Kind::Boolean(b) => b.set,
                _ => None,
            },
        )
    }

    /// `fmi2DoStep`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result {
        // Written as comparisons that are false for NaN, so that the step of every
        // communication point costs a few instructions; the messages are built off
        // this path.
        if !((h > 0.0) & (h <= f64::MAX) & (t.abs() <= f64::MAX)) {
            return Err(step_arguments_failure(self.name_of(Function::DoStep), t, h));
        }
        // Both are finite here, so a plain comparison is the maximum.
        let larger = if t.abs() > h { t.abs() } else { h };
        let scale = if larger > 1.0 { larger } else { 1.0 };
        let tolerance = TIME_TOLERANCE * scale;
        if (t - self.time).abs() > tolerance {
            return Err(step_time_failure(
                self.name_of(Function::DoStep),
                t,
                self.time,
            ));
        }
        if let Some(stop) = self.stop_time
            && t + h > stop + tolerance
        {
            return Err(step_stop_failure(
                self.name_of(Function::DoStep),
                t + h,
                stop,
                self.name_of(Function::SetupExperiment),
            ));
        }
        match self.model.do_step(t, h) {
            Ok(()) => {
                self.time = t + h;
                self.last_successful_time = self.time;
                Ok(Success::Ok)
            }
            Err(StepError::Error(message)) => Err(Failure::error(format!(
                "{}: {message}",
                self.name_of(Function::DoStep)
            ))),
            Err(StepError::Discard(message)) => {
                self.state = ModelState::StepFailed;
                self.terminated_by_model = true;
                self.last_successful_time = t;
                Err(Failure::discard(format!(
                    "{}: step from t={t} s failed: {message}",
                    self.name_of(Function::DoStep)
                )))
            }
        }
    }

    /// `fmi2GetRealStatus`.
    pub fn real_status(&self, kind: StatusKind) -> Result<f64> {
        self.require_co_simulation(Function::GetRealStatus)?;
        match kind {
            StatusKind::LastSuccessfulTime => Ok(self.last_successful_time),
            other => Err(status_not_available(Function::GetRealStatus, other)),
        }
    }

    /// `fmi2GetBooleanStatus`.
    pub fn boolean_status(&self, kind: StatusKind) -> Result<bool> {
        self.require_co_simulation(Function::GetBooleanStatus)?;
        match kind {
            StatusKind::Terminated => Ok(self.terminated_by_model),
            other => Err(status_not_available(Function::GetBooleanStatus, other)),
        }
    }

    /// `fmi2GetStatus`, `fmi2GetIntegerStatus`, `fmi2GetStringStatus`: nothing to report,
    /// because `fmi2DoStep` always completes synchronously.
    pub fn no_status(&self, function: Function, kind: StatusKind) -> Result {
        self.require_co_simulation(function)?;
        Err(status_not_available(function, kind))
    }

    /// The Co-Simulation status functions are not part of the Model Exchange interface.
    pub(crate) fn require_co_simulation(&self, function: Function) -> Result<()> {
        if self.kind == FmuKind::CoSimulation {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "{}: illegal call sequence: a Co-Simulation function, but this instance was created for Model Exchange",
                self.name_of(function)
            )))
        }
    }
}

/// What `fmi2NewDiscreteStates` reports: these models have no events, so nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
}

impl<M: FmuModel> Instance<M> {
    /// The interface the instance was created for.
    pub fn kind(&self) -> FmuKind {
        self.kind
    }

    /// `fmi2GetFMUstate` and `fmi2SerializeFMUstate`: the whole instance as bytes.
    pub fn save_state(&self) -> Vec<u8> {
        let values = M::variables()
            .iter()
            .filter(|v| v.kind.is_settable())
            .map(|v| match &v.kind {
                Kind::Real(r) => StoredValue::Real((r.get)(&self.model)),
                Kind::Integer(i) => StoredValue::Integer((i.get)(&self.model)),
                Kind::Boolean(b) => StoredValue::Boolean((b.get)(&self.model)),
            })
            .collect();
        Snapshot {
            standard: self.standard,
            guid: crate::model_guid::<M>().to_string(),
            model_identifier: M::info().model_identifier.to_string(),
            state: self.state,
            time: self.time,
            stop_time: self.stop_time,
            last_successful_time: self.last_successful_time,
            terminated_by_model: self.terminated_by_model,
            values,
            internal: self.model.internal_state(),
        }
        .to_bytes()
    }

    /// `fmi2SetFMUstate`: restores what [`save_state`](Self::save_state) wrote. The
    /// bytes are checked completely before anything changes.
    pub fn restore_state(&mut self, bytes: &[u8], function: Function) -> Result {
        let name = self.name_of(function);
        let fail = |why: String| Failure::error(format!("{name}: {why}"));
        let snapshot =
            Snapshot::from_bytes(bytes, crate::model_guid::<M>(), self.standard).map_err(fail)?;
        let settable: Vec<(u32, &ScalarVariable<M>)> = M::variables()
            .iter()
            .enumerate()
            .filter(|(_, v)| v.kind.is_settable())
            .map(|(i, v)| (i as u32, v))
            .collect();
        if settable.len() != snapshot.values.len() {
            return Err(fail(format!(
                "the state holds {} variables, the model has {}",
                snapshot.values.len(),
                settable.len()
            )));
        }
        let mut model = M::new();
        for (&(vr, var), value) in settable.iter().zip(&snapshot.values) {
            // The bytes passed the checksum, but they are still input: each value must
            // be one an importer could have set.
            let out_of_range =
                |e: Failure| fail(format!("the stored value is invalid: {}", e.message));
            match (&var.kind, *value) {
                (Kind::Real(r), StoredValue::Real(x)) if x.is_finite() => {
                    check_range(|| name, var.name, vr, x, r.min, r.max, format_real)
                        .map_err(out_of_range)?;
                    (r.set.expect("settable"))(&mut model, x)
                }
                (Kind::Integer(i), StoredValue::Integer(x)) => {
                    check_range(|| name, var.name, vr, x, i.min, i.max, |x| x.to_string())
                        .map_err(out_of_range)?;
                    (i.set.expect("settable"))(&mut model, x)
                }
                (Kind::Boolean(b), StoredValue::Boolean(x)) => {
                    (b.set.expect("settable"))(&mut model, x)
                }
                _ => {
                    return Err(fail(format!(
                        "the stored value of {} does not fit its type {}",
                        var.name,
                        self.type_name(var.kind.var_type())
                    )));
                }
            }
        }
        model
            .restore_internal_state(&snapshot.internal)
            .map_err(|e| fail(format!("the model's internal state: {e}")))?;
        let kind_state_ok = match self.kind {
            FmuKind::CoSimulation => !matches!(
                snapshot.state,
                ModelState::EventMode | ModelState::ContinuousTimeMode
            ),
            FmuKind::ModelExchange => !matches!(
                snapshot.state,
                ModelState::StepComplete | ModelState::StepFailed | ModelState::StepCanceled
            ),
        };
        if !kind_state_ok {
            return Err(fail(format!(
                "the state was saved in state {}, which a {:?} instance cannot be in",
                snapshot.state.name_in(self.standard),
                self.kind
            )));
        }
        self.model = model;
        self.state = snapshot.state;
        self.time = snapshot.time;
        self.stop_time = snapshot.stop_time;
        self.last_successful_time = snapshot.last_successful_time;
        self.terminated_by_model = snapshot.terminated_by_model;
        Ok(Success::Ok)
    }

    /// `fmi2GetDirectionalDerivative`: `dv_unknown = J dv_known` for the Jacobian of
    /// the unknowns (outputs, state derivatives) with respect to the knowns (inputs, states).
    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result {
        let function = Function::GetDirectionalDerivative;
        self.check_partials(function, unknowns, knowns, dv_known)?;
        for (i, &unknown) in unknowns.iter().enumerate() {
            let mut sum = 0.0;
            for (&known, &dv) in knowns.iter().zip(dv_known) {
                sum += self.partial(function, unknown, known)? * dv;
            }
            dv_unknown[i] = self.finite_sensitivity(function, unknown, sum)?;
        }
        Ok(Success::Ok)
    }

    /// `fmi3GetAdjointDerivative`: `sensitivity = seedᵀ J`, one value per known, for the
    /// same Jacobian as [`directional_derivative`](Self::directional_derivative).
    pub fn adjoint_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result {
        let function = Function::GetAdjointDerivative;
        self.check_partials(function, unknowns, knowns, seed)?;
        for (j, &known) in knowns.iter().enumerate() {
            let mut sum = 0.0;
            for (&unknown, &s) in unknowns.iter().zip(seed) {
                sum += s * self.partial(function, unknown, known)?;
            }
            sensitivity[j] = self.finite_sensitivity(function, known, sum)?;
        }
        Ok(Success::Ok)
    }

    /// The value references are Reals and the seed is finite.
    fn check_partials(
        &self,
        function: Function,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
    ) -> Result<()> {
        for &vr in unknowns.iter().chain(knowns) {
            self.variable(vr, VarType::Real, function)?;
        }
        if let Some(v) = seed.iter().find(|v| !v.is_finite()) {
            return Err(Failure::error(format!(
                "{}: {} must be finite, got {v}",
                self.name_of(function),
                if self.standard == Standard::Fmi3 {
                    "the seed"
                } else {
                    "dvKnown"
                }
            )));
        }
        Ok(())
    }

    /// One Jacobian entry, or why the model does not provide it.
    fn partial(&self, function: Function, unknown: u32, known: u32) -> Result<f64> {
        let name = |vr: u32| M::variables()[vr as usize].name;
        self.model.partial_derivative(unknown, known).ok_or_else(|| {
            Failure::error(format!(
                "{}: the derivative of {} with respect to {} is not provided (unknowns are outputs and state derivatives, knowns are inputs and states)",
                self.name_of(function),
                name(unknown),
                name(known)
            ))
        })
    }

    fn finite_sensitivity(&self, function: Function, vr: u32, sum: f64) -> Result<f64> {
        if sum.is_finite() {
            Ok(sum)
        } else {
            Err(Failure::error(format!(
                "{}: the derivative of {} is not finite at this point",
                self.name_of(function),
                M::variables()[vr as usize].name
            )))
        }
    }

    pub(crate) fn require_model_exchange(&self, function: Function) -> Result<()> {
        if self.kind == FmuKind::ModelExchange {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "{}: a Model Exchange function, but this instance was created for Co-Simulation",
                self.name_of(function)
            )))
        }
    }

    fn check_state_vector_length(&self, function: Function, n: usize) -> Result<()> {
        self.require_model_exchange(function)?;
        if n == M::state_count() {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "{}: nx is {n}, but the model has {} continuous states",
                self.name_of(function),
                M::state_count()
            )))
        }
    }

    /// `fmi2SetTime`.
    pub fn set_time(&mut self, t: f64) -> Result {
        self.require_model_exchange(Function::SetTime)?;
        if !t.is_finite() {
            return Err(Failure::error(format!(
                "{}: time must be finite, got {t}",
                self.name_of(Function::SetTime)
            )));
        }
        self.time = t;
        Ok(Success::Ok)
    }

    /// `fmi2SetContinuousStates`.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result {
        let function = Function::SetContinuousStates;
        self.check_state_vector_length(function, x.len())?;
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Failure::error(format!(
                "{}: x[{i}] must be finite, got {v}",
                self.name_of(function)
            )));
        }
        self.model.set_continuous_states(x);
        Ok(Success::Ok)
    }

    /// `fmi2GetContinuousStates`, `fmi2GetDerivatives`, `fmi2GetNominalsOfContinuousStates`.
    pub fn state_vector(&self, function: Function, out: &mut [f64]) -> Result {
        self.check_state_vector_length(function, out.len())?;
        match function {
            Function::GetContinuousStates => self.model.continuous_states(out),
            Function::GetDerivatives => self.model.state_derivatives(out),
            _ => self.model.state_nominals(out),
        }
        if let Some((i, v)) = out.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Failure::error(format!(
                "{}: element {i} is not finite ({v})",
                self.name_of(function)
            )));
        }
        Ok(Success::Ok)
    }

    /// `fmi2GetEventIndicators`: these models have none.
    pub fn event_indicators(&self, n: usize) -> Result {
        self.require_model_exchange(Function::GetEventIndicators)?;
        if n == 0 {
            Ok(Success::Ok)
        } else {
            Err(Failure::error(format!(
                "{}: {} is {n}, but the model has no event indicators",
                self.name_of(Function::GetEventIndicators),
                if self.standard == Standard::Fmi3 {
                    "nEventIndicators"
                } else {
                    "ni"
                }
            )))
        }
    }

    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> Result {
        self.require_model_exchange(Function::EnterEventMode)?;
        self.state = ModelState::EventMode;
        Ok(Success::Ok)
    }

    /// `fmi2NewDiscreteStates`: no discrete states, no time events.
    pub fn new_discrete_states(&mut self) -> Result<EventInfo> {
        self.require_model_exchange(Function::NewDiscreteStates)?;
        Ok(EventInfo::default())
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Result {
        self.require_model_exchange(Function::EnterContinuousTimeMode)?;
        self.state = ModelState::ContinuousTimeMode;
        Ok(Success::Ok)
    }

    /// `fmi2CompletedIntegratorStep`: never asks for an event or to terminate.
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool)> {
        self.require_model_exchange(Function::CompletedIntegratorStep)?;
        Ok((false, false))
    }
}

fn status_not_available(function: Function, kind: StatusKind) -> Failure {
    Failure::error(format!(
        "{}: {} is not available: this FMU completes every fmi2DoStep synchronously and reports only fmi2LastSuccessfulTime (Real) and fmi2Terminated (Boolean)",
        function.name(),
        kind.name()
    ))
}

/// `a` or `an`, for the word that follows it in a message.
pub(crate) fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u', 'A', 'E', 'I', 'O', 'U']) {
        "an"
    } else {
        "a"
    }
}

#[cold]
#[inline(never)]
fn non_finite_output(function: &str, vr: u32, name: &str, v: f64) -> Failure {
    Failure::error(format!(
        "{function}: {name} (value reference {vr}) is not finite ({v})"
    ))
}

/// The error for a `communicationStepSize` or `currentCommunicationPoint` that
/// `fmi2DoStep` cannot take.
#[cold]
#[inline(never)]
fn step_arguments_failure(function: &str, t: f64, h: f64) -> Failure {
    if h.is_nan() || h <= 0.0 || h.is_infinite() {
        Failure::error(format!(
            "{function}: communicationStepSize must be a finite number > 0, got {h}"
        ))
    } else {
        Failure::error(format!(
            "{function}: currentCommunicationPoint must be finite, got {t}"
        ))
    }
}

#[cold]
#[inline(never)]
fn step_time_failure(function: &str, t: f64, time: f64) -> Failure {
    Failure::error(format!(
        "{function}: currentCommunicationPoint {t} is not the instance's time {time}"
    ))
}

#[cold]
#[inline(never)]
fn step_stop_failure(function: &str, end: f64, stop: f64, given_to: &str) -> Failure {
    Failure::error(format!(
        "{function}: the step to {end} goes beyond the stopTime {stop} given to {given_to}"
    ))
}

/// Checks `min <= v <= max` where the bounds are given; the messages are built in
/// [`range_failure`], off the path of every set.
#[inline(always)]
fn check_range<T: PartialOrd + Copy>(
    function: impl Fn() -> &'static str,
    name: &str,
    vr: u32,
    v: T,
    min: Option<T>,
    max: Option<T>,
    show: impl Fn(T) -> String,
) -> Result<()> {
    if let Some(min) = min
        && v < min
    {
        return Err(range_failure(
            function(),
            name,
            vr,
            show(v),
            "below its minimum",
            show(min),
        ));
    }
    if let Some(max) = max
        && v > max
    {
        return Err(range_failure(
            function(),
            name,
            vr,
            show(v),
            "above its maximum",
            show(max),
        ));
    }
    Ok(())
}

#[cold]
#[inline(never)]
fn range_failure(
    function: &str,
    name: &str,
    vr: u32,
    value: String,
    why: &str,
    bound: String,
) -> Failure {
    Failure::error(format!(
        "{function}: cannot set {name} (value reference {vr}) to {value}: {why} {bound}"
    ))
}

/// A model with every start value of its table applied.
fn fresh_model<M: FmuModel>() -> M {
    let mut model = M::new();
    for var in M::variables() {
        match &var.kind {
            Kind::Real(r) => {
                if let (Some(set), Some(start)) = (r.set, r.start) {
                    set(&mut model, start);
                }
            }
            Kind::Integer(i) => {
                if let (Some(set), Some(start)) = (i.set, i.start) {
                    set(&mut model, start);
                }
            }
            Kind::Boolean(b) => {
                if let (Some(set), Some(start)) = (b.set, b.start) {
                    set(&mut model, start);
                }
            }
        }
    }
    model
}

//! The FMI 2.0 state machine: the states of an instance and, for every function, the
//! states in which it may be called (FMI 2.0.4, sections 3.2.3 and 4.2.4).

/// The state of an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u16)]
pub enum ModelState {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    /// Model Exchange only.
    EventMode = 1 << 2,
    /// Model Exchange only.
    ContinuousTimeMode = 1 << 3,
    /// Co-Simulation: initialized, or the last `fmi2DoStep` succeeded.
    StepComplete = 1 << 4,
    /// Co-Simulation: the last `fmi2DoStep` returned `fmi2Discard`.
    StepFailed = 1 << 5,
    StepCanceled = 1 << 6,
    Terminated = 1 << 7,
    /// A call failed in a way that leaves the instance unusable (a panic inside the
    /// model). Only `fmi2Reset`, `fmi2FreeInstance` and the getters remain.
    Error = 1 << 8,
}

impl ModelState {
    /// The state's name as the standard writes it.
    pub fn name(self) -> &'static str {
        match self {
            ModelState::Instantiated => "Instantiated",
            ModelState::InitializationMode => "InitializationMode",
            ModelState::EventMode => "EventMode",
            ModelState::ContinuousTimeMode => "ContinuousTimeMode",
            ModelState::StepComplete => "StepComplete",
            ModelState::StepFailed => "StepFailed",
            ModelState::StepCanceled => "StepCanceled",
            ModelState::Terminated => "Terminated",
            ModelState::Error => "Error",
        }
    }
}

/// A set of states, as a bit mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateSet(u16);

impl StateSet {
    const fn of(states: &[ModelState]) -> StateSet {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i] as u16;
            i += 1;
        }
        StateSet(bits)
    }

    /// Whether `state` is in the set.
    #[inline]
    pub fn contains(self, state: ModelState) -> bool {
        self.0 & state as u16 != 0
    }
}

use ModelState::*;

const ANY_INSTANTIATED: StateSet = StateSet::of(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
const READABLE: StateSet = StateSet::of(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
const WRITABLE: StateSet = StateSet::of(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
]);
const STATUS_QUERY: StateSet = StateSet::of(&[StepComplete, StepFailed, StepCanceled, Terminated]);

/// Every FMI 2.0 function that takes an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeSerializeFmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
}

impl Function {
    /// The C name of the function.
    pub fn name(self) -> &'static str {
        use Function::*;
        match self {
            SetDebugLogging => "fmi2SetDebugLogging",
            FreeInstance => "fmi2FreeInstance",
            SetupExperiment => "fmi2SetupExperiment",
            EnterInitializationMode => "fmi2EnterInitializationMode",
            ExitInitializationMode => "fmi2ExitInitializationMode",
            Terminate => "fmi2Terminate",
            Reset => "fmi2Reset",
            GetReal => "fmi2GetReal",
            GetInteger => "fmi2GetInteger",
            GetBoolean => "fmi2GetBoolean",
            GetString => "fmi2GetString",
            SetReal => "fmi2SetReal",
            SetInteger => "fmi2SetInteger",
            SetBoolean => "fmi2SetBoolean",
            SetString => "fmi2SetString",
            GetFmuState => "fmi2GetFMUstate",
            SetFmuState => "fmi2SetFMUstate",
            FreeFmuState => "fmi2FreeFMUstate",
            SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            SerializeFmuState => "fmi2SerializeFMUstate",
            DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            DoStep => "fmi2DoStep",
            CancelStep => "fmi2CancelStep",
            GetStatus => "fmi2GetStatus",
            GetRealStatus => "fmi2GetRealStatus",
            GetIntegerStatus => "fmi2GetIntegerStatus",
            GetBooleanStatus => "fmi2GetBooleanStatus",
            GetStringStatus => "fmi2GetStringStatus",
            EnterEventMode => "fmi2EnterEventMode",
            NewDiscreteStates => "fmi2NewDiscreteStates",
            EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            SetTime => "fmi2SetTime",
            SetContinuousStates => "fmi2SetContinuousStates",
            GetDerivatives => "fmi2GetDerivatives",
            GetEventIndicators => "fmi2GetEventIndicators",
            GetContinuousStates => "fmi2GetContinuousStates",
            GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
        }
    }

    /// The states in which the standard allows the call.
    #[inline]
    pub fn allowed_in(self) -> StateSet {
        use Function::*;
        match self {
            SetDebugLogging | FreeInstance | Reset => ANY_INSTANTIATED,
            GetFmuState
            | SetFmuState
            | FreeFmuState
            | SerializedFmuStateSize
            | SerializeFmuState
            | DeSerializeFmuState => ANY_INSTANTIATED,
            SetupExperiment | EnterInitializationMode => StateSet::of(&[Instantiated]),
            ExitInitializationMode => StateSet::of(&[InitializationMode]),
            Terminate => StateSet::of(&[EventMode, ContinuousTimeMode, StepComplete, StepFailed]),
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => READABLE,
            SetReal | SetInteger | SetBoolean | SetString => WRITABLE,
            SetRealInputDerivatives => {
                StateSet::of(&[Instantiated, InitializationMode, StepComplete])
            }
            GetRealOutputDerivatives => {
                StateSet::of(&[StepComplete, StepFailed, StepCanceled, Terminated, Error])
            }
            DoStep => StateSet::of(&[StepComplete]),
            // The standard allows it only while an asynchronous step is in progress,
            // which never happens here; accepting it everywhere lets the call report
            // "not supported" rather than an illegal sequence.
            CancelStep => ANY_INSTANTIATED,
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                STATUS_QUERY
            }
            EnterEventMode => StateSet::of(&[EventMode, ContinuousTimeMode]),
            NewDiscreteStates | EnterContinuousTimeMode => StateSet::of(&[EventMode]),
            CompletedIntegratorStep | SetContinuousStates => StateSet::of(&[ContinuousTimeMode]),
            SetTime => StateSet::of(&[EventMode, ContinuousTimeMode]),
            GetDerivatives => StateSet::of(&[EventMode, ContinuousTimeMode, Terminated, Error]),
            GetEventIndicators | GetContinuousStates => StateSet::of(&[
                InitializationMode,
                EventMode,
                ContinuousTimeMode,
                Terminated,
                Error,
            ]),
            GetNominalsOfContinuousStates => StateSet::of(&[
                Instantiated,
                EventMode,
                ContinuousTimeMode,
                Terminated,
                Error,
            ]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_follow_the_standard() {
        assert!(Function::DoStep.allowed_in().contains(StepComplete));
        assert!(!Function::DoStep.allowed_in().contains(InitializationMode));
        assert!(!Function::GetReal.allowed_in().contains(Instantiated));
        assert!(Function::SetReal.allowed_in().contains(Instantiated));
        assert!(!Function::SetReal.allowed_in().contains(Terminated));
        assert!(Function::GetBooleanStatus.allowed_in().contains(StepFailed));
        assert!(Function::Reset.allowed_in().contains(Error));
        assert!(
            !Function::ExitInitializationMode
                .allowed_in()
                .contains(Instantiated)
        );
    }
}

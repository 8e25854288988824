//! The state machines of FMI 2.0 and 3.0: the states of an instance and, for every
//! function, the states in which it may be called (FMI 2.0.4, sections 3.2.3 and
//! 4.2.4; FMI 3.0, sections 3.2 and 4.2).
//!
//! The two standards share most of their machine. FMI 3.0's Step Mode is FMI 2.0's
//! StepComplete; a step that asked to terminate the simulation leaves FMI 2.0's
//! StepFailed, which in FMI 3.0 is Step Mode with only `fmi3Terminate`, the getters and
//! the FMU-state functions left. These FMUs have no Event Mode in Co-Simulation and no
//! clocks, so FMI 3.0's Configuration, Reconfiguration and Clock Activation modes never
//! occur.

/// The standard an instance was created through: it names the functions, states and
/// types in messages, and it chooses the state rules where the standards differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standard {
    Fmi2,
    Fmi3,
}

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
    /// The state's name as FMI 2.0 writes it.
    pub fn name(self) -> &'static str {
        self.name_in(Standard::Fmi2)
    }

    /// The state's name as `standard` writes it.
    pub fn name_in(self, standard: Standard) -> &'static str {
        if standard == Standard::Fmi3 {
            match self {
                ModelState::StepComplete => return "StepMode",
                ModelState::StepFailed => {
                    return "StepMode after a step that requested termination";
                }
                _ => {}
            }
        }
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

    /// The set without `state`.
    const fn without(self, state: ModelState) -> StateSet {
        StateSet(self.0 & !(state as u16))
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
/// Every state in which values can be read: all but Instantiated.
const READABLE: StateSet = ANY_INSTANTIATED.without(Instantiated);
const WRITABLE: StateSet = StateSet::of(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
]);
const STATUS_QUERY: StateSet = StateSet::of(&[StepComplete, StepFailed, StepCanceled, Terminated]);

/// Every function that takes an instance: FMI 2.0's, and the FMI 3.0 functions that
/// have no FMI 2.0 twin.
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
    // FMI 3.0 only.
    EnterStepMode,
    GetAdjointDerivative,
    GetNumberOfContinuousStates,
    GetNumberOfEventIndicators,
    /// A getter of a type these models have no variable of (`fmi3GetInt8`, …).
    GetOther(&'static str),
    /// A setter of a type these models have no variable of (`fmi3SetInt8`, …).
    SetOther(&'static str),
}

impl Function {
    /// The C name of the function in `standard`.
    #[inline]
    pub fn name_in(self, standard: Standard) -> &'static str {
        match standard {
            Standard::Fmi2 => self.name(),
            Standard::Fmi3 => self.fmi3_name(),
        }
    }

    /// The FMI 3.0 name: the function of FMI 3.0 that does what this one does.
    #[inline]
    fn fmi3_name(self) -> &'static str {
        use Function::*;
        match self {
            SetDebugLogging => "fmi3SetDebugLogging",
            FreeInstance => "fmi3FreeInstance",
            // FMI 3.0 passes the experiment to fmi3EnterInitializationMode.
            SetupExperiment | EnterInitializationMode => "fmi3EnterInitializationMode",
            ExitInitializationMode => "fmi3ExitInitializationMode",
            Terminate => "fmi3Terminate",
            Reset => "fmi3Reset",
            GetReal => "fmi3GetFloat64",
            GetInteger => "fmi3GetInt32",
            GetBoolean => "fmi3GetBoolean",
            GetString => "fmi3GetString",
            SetReal => "fmi3SetFloat64",
            SetInteger => "fmi3SetInt32",
            SetBoolean => "fmi3SetBoolean",
            SetString => "fmi3SetString",
            GetFmuState => "fmi3GetFMUState",
            SetFmuState => "fmi3SetFMUState",
            FreeFmuState => "fmi3FreeFMUState",
            SerializedFmuStateSize => "fmi3SerializedFMUStateSize",
            SerializeFmuState => "fmi3SerializeFMUState",
            DeSerializeFmuState => "fmi3DeserializeFMUState",
            GetDirectionalDerivative => "fmi3GetDirectionalDerivative",
            GetRealOutputDerivatives => "fmi3GetOutputDerivatives",
            DoStep => "fmi3DoStep",
            EnterEventMode => "fmi3EnterEventMode",
            NewDiscreteStates => "fmi3UpdateDiscreteStates",
            EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
            CompletedIntegratorStep => "fmi3CompletedIntegratorStep",
            SetTime => "fmi3SetTime",
            SetContinuousStates => "fmi3SetContinuousStates",
            GetDerivatives => "fmi3GetContinuousStateDerivatives",
            GetEventIndicators => "fmi3GetEventIndicators",
            GetContinuousStates => "fmi3GetContinuousStates",
            GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates",
            // FMI 2.0 functions without an FMI 3.0 twin keep their name.
            SetRealInputDerivatives
            | CancelStep
            | GetStatus
            | GetRealStatus
            | GetIntegerStatus
            | GetBooleanStatus
            | GetStringStatus => self.name(),
            EnterStepMode
            | GetAdjointDerivative
            | GetNumberOfContinuousStates
            | GetNumberOfEventIndicators
            | GetOther(_)
            | SetOther(_) => self.name(),
        }
    }

    /// The C name of the function (FMI 3.0-only functions by their FMI 3.0 name).
    #[inline]
    pub fn name(self) -> &'static str {
        use Function::*;
        match self {
            EnterStepMode => "fmi3EnterStepMode",
            GetAdjointDerivative => "fmi3GetAdjointDerivative",
            GetNumberOfContinuousStates => "fmi3GetNumberOfContinuousStates",
            GetNumberOfEventIndicators => "fmi3GetNumberOfEventIndicators",
            GetOther(name) | SetOther(name) => name,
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

    /// The states in which FMI 2.0 allows the call.
    #[inline]
    pub fn allowed_in(self) -> StateSet {
        self.allowed_in_standard(Standard::Fmi2)
    }

    /// The states in which `standard` allows the call.
    #[inline]
    pub fn allowed_in_standard(self, standard: Standard) -> StateSet {
        use Function::*;
        // FMI 3.0 computes the derivatives in Initialization Mode too.
        if standard == Standard::Fmi3 && self == GetDerivatives {
            return StateSet::of(&[
                InitializationMode,
                EventMode,
                ContinuousTimeMode,
                Terminated,
                Error,
            ]);
        }
        match self {
            // The standard allows it only in Co-Simulation's Event Mode, which these
            // FMUs do not have (fmi3ExitInitializationMode enters Step Mode itself);
            // accepting it everywhere lets the call say so rather than report an
            // illegal sequence.
            EnterStepMode => ANY_INSTANTIATED,
            GetAdjointDerivative | GetOther(_) => READABLE,
            SetOther(_) => WRITABLE,
            GetNumberOfContinuousStates | GetNumberOfEventIndicators => ANY_INSTANTIATED,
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

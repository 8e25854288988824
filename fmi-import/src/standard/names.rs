//! What each standard calls things, side by side: the C function behind each
//! instance method, and the words of its messages.

use crate::{Interface, ValueKind};

/// Declares [`Names`] with one field per row and its two values, [`FMI2_NAMES`] and
/// [`FMI3_NAMES`], so that both standards' names stand in one table.
macro_rules! names {
    ($($(#[doc = $doc:literal])* $field:ident: $t:ty = $fmi2:expr, $fmi3:expr;)*) => {
        /// The names and facts of one standard that the instance uses in calls and
        /// messages; each `&str` field without other documentation is the C function
        /// of the instance method of that name.
        pub(crate) struct Names {
            $( $(#[doc = $doc])* pub $field: $t, )*
        }

        /// FMI 2.0's.
        pub(crate) static FMI2_NAMES: Names = Names { $( $field: $fmi2, )* };

        /// FMI 3.0's.
        pub(crate) static FMI3_NAMES: Names = Names { $( $field: $fmi3, )* };
    };
}

names! {
    /// For messages.
    standard: &'static str = "FMI 2.0", "FMI 3.0";
    /// Whether a variable can be an array.
    has_arrays: bool = false, true;
    /// Whether the types beyond FMI 2.0's four (Float32, Int8, ..., Binary) exist.
    all_types: bool = false, true;
    /// For the refusal after one.
    fatal: &'static str = "fmi2Fatal", "fmi3Fatal";
    /// The capability attributes of FMU state, for messages.
    can_get_and_set_fmu_state: &'static str = "canGetAndSetFMUstate", "canGetAndSetFMUState";
    can_serialize_fmu_state: &'static str = "canSerializeFMUstate", "canSerializeFMUState";
    /// What the instance is created with, for a NUL in it.
    token: &'static str = "GUID", "token";
    instantiate_co_simulation: &'static str = "fmi2Instantiate", "fmi3InstantiateCoSimulation";
    instantiate_model_exchange: &'static str = "fmi2Instantiate", "fmi3InstantiateModelExchange";
    /// The hint for a NULL instance without a log message, Co-Simulation.
    no_instance_co_simulation: &'static str =
        "it returned NULL without a log message; check that the GUID in \
         modelDescription.xml matches the binary",
        "it returned NULL without a log message; check that the instantiationToken \
         in modelDescription.xml matches the binary";
    /// The same for Model Exchange.
    no_instance_model_exchange: &'static str =
        "it returned NULL without a log message; check that the GUID in \
         modelDescription.xml matches the binary",
        "it returned NULL without a log message";
    set_debug_logging: &'static str = "fmi2SetDebugLogging", "fmi3SetDebugLogging";
    /// FMI 3.0 sets the experiment up when entering initialization mode.
    setup_experiment: &'static str = "fmi2SetupExperiment", "fmi3EnterInitializationMode";
    enter_initialization_mode: &'static str =
        "fmi2EnterInitializationMode", "fmi3EnterInitializationMode";
    exit_initialization_mode: &'static str =
        "fmi2ExitInitializationMode", "fmi3ExitInitializationMode";
    terminate: &'static str = "fmi2Terminate", "fmi3Terminate";
    reset: &'static str = "fmi2Reset", "fmi3Reset";
    get_float64: &'static str = "fmi2GetReal", "fmi3GetFloat64";
    set_float64: &'static str = "fmi2SetReal", "fmi3SetFloat64";
    get_int32: &'static str = "fmi2GetInteger", "fmi3GetInt32";
    set_int32: &'static str = "fmi2SetInteger", "fmi3SetInt32";
    get_boolean: &'static str = "fmi2GetBoolean", "fmi3GetBoolean";
    set_boolean: &'static str = "fmi2SetBoolean", "fmi3SetBoolean";
    get_string: &'static str = "fmi2GetString", "fmi3GetString";
    set_string: &'static str = "fmi2SetString", "fmi3SetString";
    /// A get or set of a type FMI 2.0 does not have (it has four).
    get_set: &'static str = "fmi2Get/Set", "fmi3Get/Set";
    /// A value of the wrong type for its variable.
    set: &'static str = "fmi2Set", "fmi3Set";
    do_step: &'static str = "fmi2DoStep", "fmi3DoStep";
    /// How a step that ends the simulation is described.
    step_ended: &'static str =
        "fmi2Discard with fmi2Terminated", "fmi3DoStep with terminateSimulation";
    /// The message of such a step when the FMU logged none.
    step_ended_silently: &'static str =
        "the FMU logged no message", "fmi3DoStep returned terminateSimulation = true";
    get_fmu_state: &'static str = "fmi2GetFMUstate", "fmi3GetFMUState";
    set_fmu_state: &'static str = "fmi2SetFMUstate", "fmi3SetFMUState";
    free_fmu_state: &'static str = "fmi2FreeFMUstate", "fmi3FreeFMUState";
    serialized_fmu_state_size: &'static str =
        "fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize";
    serialize_fmu_state: &'static str = "fmi2SerializeFMUstate", "fmi3SerializeFMUState";
    deserialize_fmu_state: &'static str = "fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState";
    get_directional_derivative: &'static str =
        "fmi2GetDirectionalDerivative", "fmi3GetDirectionalDerivative";
    enter_event_mode: &'static str = "fmi2EnterEventMode", "fmi3EnterEventMode";
    update_discrete_states: &'static str = "fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates";
    enter_continuous_time_mode: &'static str =
        "fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode";
    completed_integrator_step: &'static str =
        "fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep";
    set_time: &'static str = "fmi2SetTime", "fmi3SetTime";
    set_continuous_states: &'static str = "fmi2SetContinuousStates", "fmi3SetContinuousStates";
    get_continuous_states: &'static str = "fmi2GetContinuousStates", "fmi3GetContinuousStates";
    get_derivatives: &'static str = "fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives";
    get_nominals_of_continuous_states: &'static str =
        "fmi2GetNominalsOfContinuousStates", "fmi3GetNominalsOfContinuousStates";
    get_event_indicators: &'static str = "fmi2GetEventIndicators", "fmi3GetEventIndicators";
}

impl Names {
    /// The instantiation function of `interface`, and the hint for its NULL result
    /// without a log message.
    pub(crate) fn instantiate(&self, interface: Interface) -> (&'static str, &'static str) {
        match interface {
            Interface::CoSimulation => (
                self.instantiate_co_simulation,
                self.no_instance_co_simulation,
            ),
            Interface::ModelExchange => (
                self.instantiate_model_exchange,
                self.no_instance_model_exchange,
            ),
        }
    }

    /// The get and set functions of values of `kind`: FMI 2.0's four types by their
    /// names, every other kind as [`get_set`](Self::get_set) in FMI 2.0 and by the
    /// type's name in FMI 3.0.
    pub(crate) fn values(&self, kind: ValueKind) -> (&'static str, &'static str) {
        let only_fmi3 = |get, set| {
            if self.all_types {
                (get, set)
            } else {
                (self.get_set, self.get_set)
            }
        };
        match kind {
            ValueKind::Float64 => (self.get_float64, self.set_float64),
            ValueKind::Int32 => (self.get_int32, self.set_int32),
            ValueKind::Boolean => (self.get_boolean, self.set_boolean),
            ValueKind::String => (self.get_string, self.set_string),
            ValueKind::Float32 => only_fmi3("fmi3GetFloat32", "fmi3SetFloat32"),
            ValueKind::Int8 => only_fmi3("fmi3GetInt8", "fmi3SetInt8"),
            ValueKind::UInt8 => only_fmi3("fmi3GetUInt8", "fmi3SetUInt8"),
            ValueKind::Int16 => only_fmi3("fmi3GetInt16", "fmi3SetInt16"),
            ValueKind::UInt16 => only_fmi3("fmi3GetUInt16", "fmi3SetUInt16"),
            ValueKind::UInt32 => only_fmi3("fmi3GetUInt32", "fmi3SetUInt32"),
            ValueKind::Int64 => only_fmi3("fmi3GetInt64", "fmi3SetInt64"),
            ValueKind::UInt64 => only_fmi3("fmi3GetUInt64", "fmi3SetUInt64"),
            ValueKind::Binary => only_fmi3("fmi3GetBinary", "fmi3SetBinary"),
            ValueKind::Clock => only_fmi3("fmi3GetClock", "fmi3SetClock"),
        }
    }
}

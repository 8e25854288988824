//! Random FMI call sequences, with random and often invalid arguments, through the C ABI
//! of both FMUs, checked against a model of the FMI 2.0 state machines: Co-Simulation
//! for both FMUs and, in part of the plant's sequences, Model Exchange (instantiated with
//! fmuType 0; the controller's sequences try that too and must be refused).
//!
//! Each case instantiates a fresh instance of a library loaded once per test, runs up to
//! 40 calls, and checks every result:
//!
//! - nothing crashes (the test process survives every call);
//! - a call that is illegal in the model's current state returns `fmi2Error` and logs
//!   "illegal call sequence"; a legal call with an invalid argument returns `fmi2Error`
//!   and logs why (when `logStatusError` is on), and changes nothing;
//! - a legal call with valid arguments returns `fmi2OK`; a plant `fmi2DoStep` may instead
//!   return `fmi2Discard` when the state stops being finite, and then the state machine
//!   moves to `StepFailed` with `fmi2Terminated = true` and `fmi2LastSuccessfulTime` = the
//!   step's start; a read of an output, a state derivative or a directional derivative
//!   may fail with `fmi2Error` only because the value is not finite;
//! - values read back equal the values set, the continuous states equal the ones set or
//!   implied by the start values, and no read returns `fmi2OK` with a non-finite Real;
//! - the FMU-state functions work in every state: `fmi2GetFMUstate` into two slots (a
//!   non-NULL slot is overwritten in place), `fmi2SetFMUstate` restores everything the
//!   model tracks (state-machine state, time, stop time, status values, every settable
//!   value, the continuous states), `fmi2FreeFMUstate` sets the slot to NULL, and
//!   serialized bytes deserialize into a state that restores the same, while truncated,
//!   corrupted, re-versioned or garbage bytes, wrong sizes and NULL are refused;
//! - the Model Exchange functions follow the Model Exchange state machine on a Model
//!   Exchange instance and are refused, saying why, on a Co-Simulation one;
//! - every log message belongs to a switched-on category, carries the status of its
//!   category, and is a printf format with no conversion but `%%`.
//!
//! The state model follows `fmu-export/src/state.rs` (the allowed states of every
//! function, FMI 2.0.4 sections 3.2.3 and 4.2.4); the Co-Simulation status functions are
//! refused on a Model Exchange instance, as the Model Exchange functions are on a
//! Co-Simulation one. The cases are drawn from a fixed seed so that the counts printed at the end are reproducible;
//! set `PROPTEST_RNG_SEED` to explore other sequences.

use fmu_tests::reference::crc32;
use fmu_tests::*;
use proptest::prelude::*;
use proptest::sample::select;
use proptest::strategy::{BoxedStrategy, Union};
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use std::cell::Cell;
use std::ffi::CString;
use std::ptr::{null, null_mut};

/// Sequences per FMU.
const CASES: u32 = 512;
/// The longest sequence.
const MAX_CALLS: usize = 40;
/// The default seed ("An&Choi" in ASCII).
const SEED: u64 = 0x0041_6e26_4368_6f69;
/// FMU-state slots per sequence.
const SLOTS: usize = 2;

// -----------------------------------------------------------------------------------------
// The operations
// -----------------------------------------------------------------------------------------

/// Which pointer argument, if any, is NULL.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum NullArg {
    None,
    Vr,
    Value,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StatusGetter {
    Status,
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Debug, Clone, PartialEq)]
enum CategoryArg {
    Declared(&'static str),
    Unknown(&'static str),
    Null,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum TimeArg {
    /// The instance's current time, as the model tracks it.
    Current,
    /// The current time plus an offset.
    Offset(f64),
    /// A fixed value.
    Fixed(f64),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum StepArg {
    /// The controller's current `sample_period` (0.02 for the plant).
    SamplePeriod,
    Fixed(f64),
}

/// The bytes given to `fmi2DeSerializeFMUstate`, made from the bytes serialized so far
/// in the sequence (any of them, chosen by index), or garbage when there are none.
#[derive(Debug, Clone, Copy, PartialEq)]
enum BytesArg {
    Serialized(usize),
    /// Cut to a fraction of their length.
    Truncated(usize, f64),
    /// One byte, at a fraction of the length, XORed with a non-zero mask.
    Flipped(usize, f64, u8),
    /// Another format version, with the checksum made to fit or not.
    Version(usize, u16, bool),
    Garbage(usize),
}

/// Which array of `fmi2GetDirectionalDerivative` is NULL.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DdNull {
    None,
    Unknowns,
    Knowns,
    DvKnown,
    DvUnknown,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StateVector {
    States,
    Derivatives,
    Nominals,
}

#[derive(Debug, Clone, PartialEq)]
enum Op {
    SetupExperiment {
        start: f64,
        stop: Option<f64>,
    },
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal(Vec<u32>, NullArg),
    GetInteger(Vec<u32>, NullArg),
    GetBoolean(Vec<u32>, NullArg),
    GetString(Vec<u32>, NullArg),
    SetReal(Vec<(u32, f64)>, NullArg),
    SetInteger(Vec<(u32, i32)>, NullArg),
    SetBoolean(Vec<(u32, i32)>, NullArg),
    SetString(Vec<u32>, NullArg),
    DoStep {
        t: TimeArg,
        h: StepArg,
    },
    GetStatus {
        getter: StatusGetter,
        kind: i32,
        null_value: bool,
    },
    SetDebugLogging {
        on: bool,
        categories: Vec<CategoryArg>,
        null_array: bool,
    },
    Unsupported(&'static str),
    // --- FMU state ---
    GetFmuState {
        slot: usize,
        null: bool,
    },
    SetFmuState {
        slot: usize,
    },
    FreeFmuState {
        slot: usize,
    },
    SerializedFmuStateSize {
        slot: usize,
        null: bool,
    },
    /// `fmi2SerializedFMUstateSize` (when the slot holds a state), then
    /// `fmi2SerializeFMUstate` with that size plus `size_error`.
    SerializeFmuState {
        slot: usize,
        size_error: i64,
        null_buffer: bool,
    },
    DeSerializeFmuState {
        bytes: BytesArg,
        slot: usize,
        null: NullArg,
    },
    // --- Directional derivatives ---
    GetDirectionalDerivative {
        unknowns: Vec<u32>,
        knowns: Vec<(u32, f64)>,
        null: DdNull,
    },
    // --- Model Exchange ---
    SetTime(TimeArg),
    SetContinuousStates {
        x: Vec<f64>,
        null: bool,
    },
    GetStateVector {
        which: StateVector,
        n: usize,
        null: bool,
    },
    GetEventIndicators {
        n: usize,
        null: bool,
    },
    EnterEventMode,
    NewDiscreteStates {
        null: bool,
    },
    EnterContinuousTimeMode,
    CompletedIntegratorStep {
        null: bool,
    },
}

/// One call: an operation, on the instance or on a NULL component.
#[derive(Debug, Clone, PartialEq)]
struct Call {
    op: Op,
    null_component: bool,
}

/// One case: the interface, `loggingOn` for `fmi2Instantiate`, and the calls.
#[derive(Debug, Clone)]
struct Case {
    model_exchange: bool,
    logging_on: bool,
    calls: Vec<Call>,
}

const CATEGORIES: [&str; 5] = [
    "logCalls",
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
    "logStatusFatal",
];

fn real_value() -> BoxedStrategy<f64> {
    prop_oneof![
        8 => select(vec![0.0, 0.02, 0.1, -0.1, 0.5, 1.0, -1.0, 2.5, 10.0]),
        4 => -3.0..3.0_f64,
        1 => select(vec![1e300, -1e300]),
        2 => select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
    ]
    .boxed()
}

fn integer_value() -> BoxedStrategy<i32> {
    prop_oneof![
        6 => -1..5_i32,
        1 => select(vec![1000, 1001, i32::MIN, i32::MAX]),
    ]
    .boxed()
}

fn boolean_value() -> BoxedStrategy<i32> {
    prop_oneof![8 => 0..2_i32, 1 => select(vec![-1, 2, 255])].boxed()
}

/// Value references: mostly of `var_type` (inputs first), some of any type, some unknown.
fn value_reference(variables: &[Variable], var_type: VarType) -> BoxedStrategy<u32> {
    let n = variables.len() as u32;
    let typed: Vec<u32> = variables
        .iter()
        .filter(|v| v.var_type == var_type)
        .map(|v| v.value_reference)
        .collect();
    let inputs: Vec<u32> = variables
        .iter()
        .filter(|v| v.var_type == var_type && v.causality == "input")
        .map(|v| v.value_reference)
        .collect();
    let unknown = prop_oneof![n..n + 4, Just(u32::MAX)];
    match (typed.is_empty(), inputs.is_empty()) {
        (true, _) => prop_oneof![3 => 0..n, 1 => unknown].boxed(),
        (false, true) => prop_oneof![8 => select(typed), 2 => 0..n, 1 => unknown].boxed(),
        // Inputs are what a master sets at every step: favour them.
        (false, false) => prop_oneof![
            6 => select(inputs),
            6 => select(typed),
            2 => 0..n,
            1 => unknown,
        ]
        .boxed(),
    }
}

fn null_arg() -> BoxedStrategy<NullArg> {
    prop_oneof![
        24 => Just(NullArg::None),
        1 => Just(NullArg::Vr),
        1 => Just(NullArg::Value),
    ]
    .boxed()
}

/// The value references of the variables called `names`.
fn vrs_of(variables: &[Variable], names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .map(|name| {
            variables
                .iter()
                .find(|v| v.name == *name)
                .unwrap_or_else(|| panic!("no variable {name}"))
                .value_reference
        })
        .collect()
}

/// What `fmi2GetDirectionalDerivative` provides: the unknowns and the knowns.
fn derivative_roles(model_identifier: &str) -> (&'static [&'static str], &'static [&'static str]) {
    if model_identifier == PLANT {
        (
            &[
                "theta",
                "theta_dot",
                "z",
                "z_dot",
                "theta_enc",
                "z_enc",
                "der(theta)",
                "der(theta_dot)",
                "der(z)",
                "der(z_dot)",
            ],
            &["u", "theta", "theta_dot", "z", "z_dot"],
        )
    } else {
        (&["u", "theta_dot_est", "z_dot_est"], &["theta", "z"])
    }
}

fn op(variables: &[Variable], model_identifier: &str, model_exchange: bool) -> BoxedStrategy<Op> {
    let vr = |t| value_reference(variables, t);
    let vrs = |t| proptest::collection::vec(vr(t), 0..=3);
    let start = prop_oneof![
        6 => Just(0.0),
        2 => select(vec![1.5, -2.0]),
        1 => select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
    ];
    let stop = prop_oneof![
        4 => Just(None),
        3 => select(vec![0.05, 1.0, 100.0, f64::INFINITY]).prop_map(Some),
        1 => select(vec![-1.0, f64::NAN]).prop_map(Some),
    ];
    let time = || {
        prop_oneof![
            10 => Just(TimeArg::Current),
            1 => select(vec![0.01, -0.5]).prop_map(TimeArg::Offset),
            1 => select(vec![f64::NAN, f64::INFINITY, 1e9]).prop_map(TimeArg::Fixed),
        ]
    };
    let step = prop_oneof![
        6 => Just(StepArg::SamplePeriod),
        4 => select(vec![0.001, 0.02, 0.05, 0.3, 1.0]).prop_map(StepArg::Fixed),
        2 => select(vec![0.0, -0.02, f64::NAN, f64::INFINITY, f64::NEG_INFINITY]).prop_map(StepArg::Fixed),
    ];
    let getter = select(vec![
        StatusGetter::Status,
        StatusGetter::Real,
        StatusGetter::Integer,
        StatusGetter::Boolean,
        StatusGetter::String,
    ]);
    let kind = prop_oneof![8 => 0..4_i32, 1 => select(vec![-1, 4, 99])];
    let category = prop_oneof![
        8 => select(CATEGORIES.to_vec()).prop_map(CategoryArg::Declared),
        1 => select(vec!["logBogus", "log%sCalls%n 100%"]).prop_map(CategoryArg::Unknown),
        1 => Just(CategoryArg::Null),
    ];
    let slot = || 0..SLOTS;
    let index = || 0..8_usize;
    let bytes = prop_oneof![
        12 => index().prop_map(BytesArg::Serialized),
        2 => (index(), 0.0..1.0_f64).prop_map(|(i, f)| BytesArg::Truncated(i, f)),
        2 => (index(), 0.0..1.0_f64, 1..=255_u8).prop_map(|(i, f, m)| BytesArg::Flipped(i, f, m)),
        1 => (index(), select(vec![0_u16, 2, 7, 0xffff]), any::<bool>())
            .prop_map(|(i, v, fix)| BytesArg::Version(i, v, fix)),
        1 => select(vec![0_usize, 5, 64]).prop_map(BytesArg::Garbage),
    ];
    let (unknown_names, known_names) = derivative_roles(model_identifier);
    let dd_unknown = prop_oneof![
        8 => select(vrs_of(variables, unknown_names)),
        2 => vr(VarType::Real),
        1 => vr(VarType::Integer),
    ];
    let dd_known = prop_oneof![
        8 => select(vrs_of(variables, known_names)),
        2 => vr(VarType::Real),
        1 => vr(VarType::Integer),
    ];
    let dd_null = prop_oneof![
        20 => Just(DdNull::None),
        1 => select(vec![DdNull::Unknowns, DdNull::Knowns, DdNull::DvKnown, DdNull::DvUnknown]),
    ];
    let length = || prop_oneof![8 => Just(4_usize), 1 => select(vec![0_usize, 1, 3, 5])];
    let vector = select(vec![
        StateVector::States,
        StateVector::Derivatives,
        StateVector::Nominals,
    ]);
    let rarely = || proptest::bool::weighted(0.05);
    // Model Exchange calls are the point of a Model Exchange sequence; on a
    // Co-Simulation instance a few of them check that they are refused.
    let me = |weight: u32| if model_exchange { weight } else { 1 };
    let cs = |weight: u32| if model_exchange { 1 } else { weight };
    let mut weighted: Vec<(u32, BoxedStrategy<Op>)> = vec![
        (
            2,
            (start, stop)
                .prop_map(|(start, stop)| Op::SetupExperiment { start, stop })
                .boxed(),
        ),
        (3, Just(Op::EnterInitializationMode).boxed()),
        (3, Just(Op::ExitInitializationMode).boxed()),
        (1, Just(Op::Terminate).boxed()),
        (1, Just(Op::Reset).boxed()),
        (
            4,
            (vrs(VarType::Real), null_arg())
                .prop_map(|(v, n)| Op::GetReal(v, n))
                .boxed(),
        ),
        (
            1,
            (vrs(VarType::Integer), null_arg())
                .prop_map(|(v, n)| Op::GetInteger(v, n))
                .boxed(),
        ),
        (
            1,
            (vrs(VarType::Boolean), null_arg())
                .prop_map(|(v, n)| Op::GetBoolean(v, n))
                .boxed(),
        ),
        (
            1,
            (vrs(VarType::String), null_arg())
                .prop_map(|(v, n)| Op::GetString(v, n))
                .boxed(),
        ),
        (
            5,
            (
                proptest::collection::vec((vr(VarType::Real), real_value()), 0..=3),
                null_arg(),
            )
                .prop_map(|(v, n)| Op::SetReal(v, n))
                .boxed(),
        ),
        (
            1,
            (
                proptest::collection::vec((vr(VarType::Integer), integer_value()), 0..=3),
                null_arg(),
            )
                .prop_map(|(v, n)| Op::SetInteger(v, n))
                .boxed(),
        ),
        (
            1,
            (
                proptest::collection::vec((vr(VarType::Boolean), boolean_value()), 0..=3),
                null_arg(),
            )
                .prop_map(|(v, n)| Op::SetBoolean(v, n))
                .boxed(),
        ),
        (
            1,
            (vrs(VarType::String), null_arg())
                .prop_map(|(v, n)| Op::SetString(v, n))
                .boxed(),
        ),
        (
            cs(7),
            (time(), step)
                .prop_map(|(t, h)| Op::DoStep { t, h })
                .boxed(),
        ),
        (
            1,
            (
                any::<bool>(),
                proptest::collection::vec(category, 0..=2),
                proptest::bool::weighted(0.05),
            )
                .prop_map(|(on, categories, null_array)| Op::SetDebugLogging {
                    on,
                    categories,
                    null_array,
                })
                .boxed(),
        ),
        (
            1,
            select(UNSUPPORTED_FUNCTIONS.to_vec())
                .prop_map(Op::Unsupported)
                .boxed(),
        ),
        // --- FMU state ---
        (
            3,
            (slot(), rarely())
                .prop_map(|(slot, null)| Op::GetFmuState { slot, null })
                .boxed(),
        ),
        (3, slot().prop_map(|slot| Op::SetFmuState { slot }).boxed()),
        (1, slot().prop_map(|slot| Op::FreeFmuState { slot }).boxed()),
        (
            1,
            (slot(), rarely())
                .prop_map(|(slot, null)| Op::SerializedFmuStateSize { slot, null })
                .boxed(),
        ),
        (
            3,
            (
                slot(),
                prop_oneof![6 => Just(0_i64), 1 => select(vec![-1_i64, 1, -100, 1000])],
                rarely(),
            )
                .prop_map(|(slot, size_error, null_buffer)| Op::SerializeFmuState {
                    slot,
                    size_error,
                    null_buffer,
                })
                .boxed(),
        ),
        (
            3,
            (bytes, slot(), null_arg())
                .prop_map(|(bytes, slot, null)| Op::DeSerializeFmuState { bytes, slot, null })
                .boxed(),
        ),
        // --- Directional derivatives ---
        (
            2,
            (
                proptest::collection::vec(dd_unknown, 0..=3),
                proptest::collection::vec((dd_known, real_value()), 0..=3),
                dd_null,
            )
                .prop_map(|(unknowns, knowns, null)| Op::GetDirectionalDerivative {
                    unknowns,
                    knowns,
                    null,
                })
                .boxed(),
        ),
        // --- Model Exchange ---
        (me(2), time().prop_map(Op::SetTime).boxed()),
        (
            me(4),
            (
                prop_oneof![
                    8 => proptest::collection::vec(real_value(), 4),
                    1 => proptest::collection::vec(real_value(), 0..=5),
                ],
                rarely(),
            )
                .prop_map(|(x, null)| Op::SetContinuousStates { x, null })
                .boxed(),
        ),
        (
            me(4),
            (vector, length(), rarely())
                .prop_map(|(which, n, null)| Op::GetStateVector { which, n, null })
                .boxed(),
        ),
        (
            me(1),
            (
                prop_oneof![6 => Just(0_usize), 1 => select(vec![1_usize, 4])],
                rarely(),
            )
                .prop_map(|(n, null)| Op::GetEventIndicators { n, null })
                .boxed(),
        ),
        (me(2), Just(Op::EnterEventMode).boxed()),
        (
            me(2),
            rarely()
                .prop_map(|null| Op::NewDiscreteStates { null })
                .boxed(),
        ),
        (me(2), Just(Op::EnterContinuousTimeMode).boxed()),
        (
            me(2),
            rarely()
                .prop_map(|null| Op::CompletedIntegratorStep { null })
                .boxed(),
        ),
    ];
    weighted.push((
        cs(2),
        (getter, kind, proptest::bool::weighted(0.05))
            .prop_map(|(getter, kind, null_value)| Op::GetStatus {
                getter,
                kind,
                null_value,
            })
            .boxed(),
    ));
    Union::new_weighted(weighted).boxed()
}

fn case(variables: &[Variable], model_identifier: &str) -> impl Strategy<Value = Case> + use<> {
    let (variables, id) = (variables.to_vec(), model_identifier.to_string());
    // The plant runs Model Exchange in 40% of the sequences; the controller, which has
    // none, is asked for it in 10% and must refuse (then runs Co-Simulation).
    let me_share = if id == PLANT { 0.4 } else { 0.1 };
    proptest::bool::weighted(me_share).prop_flat_map(move |model_exchange| {
        let runs_me = model_exchange && id == PLANT;
        let call = (
            op(&variables, &id, runs_me),
            proptest::bool::weighted(0.025),
        )
            .prop_map(|(op, null_component)| Call { op, null_component });
        // Half the sequences start by initializing properly, so the later states are
        // visited often; a Model Exchange one then often enters Continuous-Time Mode.
        // The prefix is checked like every other call.
        let stop = prop_oneof![2 => Just(None), 1 => select(vec![0.05, 0.5]).prop_map(Some)];
        (
            any::<bool>(),
            0..3_u8,
            stop,
            proptest::collection::vec(call, 1..=MAX_CALLS - 5),
        )
            .prop_map(move |(logging_on, initialize, stop, mut calls)| {
                if initialize > 0 {
                    let mut prefix = vec![
                        Op::SetupExperiment { start: 0.0, stop },
                        Op::EnterInitializationMode,
                        Op::ExitInitializationMode,
                    ];
                    if runs_me && initialize > 1 {
                        prefix.push(Op::NewDiscreteStates { null: false });
                        prefix.push(Op::EnterContinuousTimeMode);
                    }
                    calls.splice(
                        0..0,
                        prefix.into_iter().map(|op| Call {
                            op,
                            null_component: false,
                        }),
                    );
                }
                Case {
                    model_exchange,
                    logging_on,
                    calls,
                }
            })
    })
}

// -----------------------------------------------------------------------------------------
// The model
// -----------------------------------------------------------------------------------------

/// The states of `fmu-export/src/state.rs`. `Error` is reached only by a panic inside
/// the model, which no call here should cause.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

use State::*;

const ALL_STATES: [State; 8] = [
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
];

/// Whether the standard allows `function` in `state` (the masks of `state.rs`).
fn allowed(function: &str, state: State) -> bool {
    let readable = [
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ];
    let writable = [
        Instantiated,
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        StepComplete,
    ];
    let states: &[State] = match function {
        // fmi2CancelStep is accepted in every state and then reports "not supported",
        // since an asynchronous step, the only state the standard allows it in, never
        // happens.
        "fmi2SetDebugLogging"
        | "fmi2Reset"
        | "fmi2CancelStep"
        | "fmi2GetFMUstate"
        | "fmi2SetFMUstate"
        | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize"
        | "fmi2SerializeFMUstate"
        | "fmi2DeSerializeFMUstate" => &ALL_STATES,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &[Instantiated],
        "fmi2ExitInitializationMode" => &[InitializationMode],
        "fmi2Terminate" => &[EventMode, ContinuousTimeMode, StepComplete, StepFailed],
        "fmi2GetReal"
        | "fmi2GetInteger"
        | "fmi2GetBoolean"
        | "fmi2GetString"
        | "fmi2GetDirectionalDerivative" => &readable,
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => &writable,
        "fmi2SetRealInputDerivatives" => &[Instantiated, InitializationMode, StepComplete],
        "fmi2GetRealOutputDerivatives" => &[StepComplete, StepFailed, Terminated, Error],
        "fmi2DoStep" => &[StepComplete],
        "fmi2GetStatus"
        | "fmi2GetRealStatus"
        | "fmi2GetIntegerStatus"
        | "fmi2GetBooleanStatus"
        | "fmi2GetStringStatus" => &[StepComplete, StepFailed, Terminated],
        "fmi2EnterEventMode" => &[EventMode, ContinuousTimeMode],
        "fmi2NewDiscreteStates" | "fmi2EnterContinuousTimeMode" => &[EventMode],
        "fmi2CompletedIntegratorStep" | "fmi2SetContinuousStates" => &[ContinuousTimeMode],
        "fmi2SetTime" => &[EventMode, ContinuousTimeMode],
        "fmi2GetDerivatives" => &[EventMode, ContinuousTimeMode, Terminated, Error],
        "fmi2GetEventIndicators" | "fmi2GetContinuousStates" => &[
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            Terminated,
            Error,
        ],
        "fmi2GetNominalsOfContinuousStates" => &[
            Instantiated,
            EventMode,
            ContinuousTimeMode,
            Terminated,
            Error,
        ],
        other => panic!("no state mask for {other}"),
    };
    states.contains(&state)
}

fn function_name(op: &Op) -> &'static str {
    match op {
        Op::SetupExperiment { .. } => "fmi2SetupExperiment",
        Op::EnterInitializationMode => "fmi2EnterInitializationMode",
        Op::ExitInitializationMode => "fmi2ExitInitializationMode",
        Op::Terminate => "fmi2Terminate",
        Op::Reset => "fmi2Reset",
        Op::GetReal(..) => "fmi2GetReal",
        Op::GetInteger(..) => "fmi2GetInteger",
        Op::GetBoolean(..) => "fmi2GetBoolean",
        Op::GetString(..) => "fmi2GetString",
        Op::SetReal(..) => "fmi2SetReal",
        Op::SetInteger(..) => "fmi2SetInteger",
        Op::SetBoolean(..) => "fmi2SetBoolean",
        Op::SetString(..) => "fmi2SetString",
        Op::DoStep { .. } => "fmi2DoStep",
        Op::GetStatus { getter, .. } => match getter {
            StatusGetter::Status => "fmi2GetStatus",
            StatusGetter::Real => "fmi2GetRealStatus",
            StatusGetter::Integer => "fmi2GetIntegerStatus",
            StatusGetter::Boolean => "fmi2GetBooleanStatus",
            StatusGetter::String => "fmi2GetStringStatus",
        },
        Op::SetDebugLogging { .. } => "fmi2SetDebugLogging",
        Op::Unsupported(name) => name,
        Op::GetFmuState { .. } => "fmi2GetFMUstate",
        Op::SetFmuState { .. } => "fmi2SetFMUstate",
        Op::FreeFmuState { .. } => "fmi2FreeFMUstate",
        Op::SerializedFmuStateSize { .. } => "fmi2SerializedFMUstateSize",
        Op::SerializeFmuState { .. } => "fmi2SerializeFMUstate",
        Op::DeSerializeFmuState { .. } => "fmi2DeSerializeFMUstate",
        Op::GetDirectionalDerivative { .. } => "fmi2GetDirectionalDerivative",
        Op::SetTime(_) => "fmi2SetTime",
        Op::SetContinuousStates { .. } => "fmi2SetContinuousStates",
        Op::GetStateVector { which, .. } => match which {
            StateVector::States => "fmi2GetContinuousStates",
            StateVector::Derivatives => "fmi2GetDerivatives",
            StateVector::Nominals => "fmi2GetNominalsOfContinuousStates",
        },
        Op::GetEventIndicators { .. } => "fmi2GetEventIndicators",
        Op::EnterEventMode => "fmi2EnterEventMode",
        Op::NewDiscreteStates { .. } => "fmi2NewDiscreteStates",
        Op::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
        Op::CompletedIntegratorStep { .. } => "fmi2CompletedIntegratorStep",
    }
}

fn is_model_exchange_function(function: &str) -> bool {
    MODEL_EXCHANGE_FUNCTIONS.contains(&function)
}

fn is_state_function(function: &str) -> bool {
    FMU_STATE_FUNCTIONS.contains(&function)
}

/// What the model expects of a call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Expect {
    /// `fmi2OK`.
    Ok,
    /// `fmi2Error`; `illegal` when the state forbids the call.
    Error { illegal: bool },
    /// A plant step: `fmi2OK`, or `fmi2Discard` if the state stops being finite.
    StepOkOrDiscard,
    /// A read including outputs, state derivatives or directional derivatives:
    /// `fmi2OK`, or `fmi2Error` if a value is not finite.
    ReadOkOrNonFinite,
}

/// Everything of the model that an FMU state saves.
#[derive(Debug, Clone, PartialEq)]
struct Saved {
    state: State,
    time: f64,
    stop: Option<f64>,
    last_successful_time: f64,
    terminated: bool,
    values: Vec<Option<f64>>,
    x: Option<[f64; 4]>,
    sampled: bool,
}

/// The model of one instance: its state, time, settable values, continuous states,
/// log settings and FMU states.
struct Model<'a> {
    fmu: &'a Fmu,
    model_exchange: bool,
    state: State,
    time: f64,
    stop: Option<f64>,
    last_successful_time: f64,
    terminated: bool,
    /// The value of every settable variable, by value reference (Booleans as 0/1).
    values: Vec<Option<f64>>,
    /// The plant's continuous states when they are known exactly (not after a
    /// Co-Simulation step); always `None` for the controller.
    x: Option<[f64; 4]>,
    /// The controller has a stored sample (its rate estimates are differences).
    sampled: bool,
    /// Which of `CATEGORIES` are switched on.
    enabled: [bool; 5],
    /// What each slot's FMU state holds; `None` for a NULL slot.
    slots: [Option<Saved>; SLOTS],
    /// What each serialized byte vector of the sequence holds.
    serialized: Vec<Saved>,
}

/// Relative tolerance of the time comparisons, as in `fmu-export/src/instance.rs`;
/// the generated times are either exact or far off, so the exact value does not matter.
const TIME_TOLERANCE: f64 = 1e-9;

const STATE_NAMES: [&str; 4] = ["theta", "theta_dot", "z", "z_dot"];
const INITIAL_NAMES: [&str; 4] = ["theta0", "theta_dot0", "z0", "z_dot0"];

impl<'a> Model<'a> {
    fn new(fmu: &'a Fmu, model_exchange: bool, logging_on: bool) -> Model<'a> {
        let mut model = Model {
            fmu,
            model_exchange,
            state: Instantiated,
            time: 0.0,
            stop: None,
            last_successful_time: 0.0,
            terminated: false,
            values: start_values(fmu),
            x: None,
            sampled: false,
            enabled: [logging_on, true, true, true, true],
            slots: [None, None],
            serialized: Vec::new(),
        };
        model.x = model.initial_state();
        model
    }

    fn is_plant(&self) -> bool {
        self.fmu.model_identifier == PLANT
    }

    fn variable(&self, vr: u32) -> Option<&'a Variable> {
        self.fmu.variables.get(vr as usize)
    }

    fn value(&self, name: &str) -> f64 {
        self.values[self.fmu.vr(name) as usize].expect("a settable variable")
    }

    /// The plant's state as its initial-state parameters give it.
    fn initial_state(&self) -> Option<[f64; 4]> {
        self.is_plant()
            .then(|| INITIAL_NAMES.map(|name| self.value(name)))
    }

    fn save(&self) -> Saved {
        Saved {
            state: self.state,
            time: self.time,
            stop: self.stop,
            last_successful_time: self.last_successful_time,
            terminated: self.terminated,
            values: self.values.clone(),
            x: self.x,
            sampled: self.sampled,
        }
    }

    fn restore(&mut self, saved: &Saved) {
        self.state = saved.state;
        self.time = saved.time;
        self.stop = saved.stop;
        self.last_successful_time = saved.last_successful_time;
        self.terminated = saved.terminated;
        self.values = saved.values.clone();
        self.x = saved.x;
        self.sampled = saved.sampled;
    }

    /// The checks of each model's `exit_initialization`.
    fn parameters_valid(&self) -> bool {
        let v = |name| self.value(name);
        if self.is_plant() {
            let (j, m, l) = (v("J"), v("m"), v("l"));
            // The FMU computes the pivot inertia from the equations' J: with
            // inertia_about_pivot that is J - m l^2, and the pivot inertia adds m l^2 back.
            let equations_j = if v("inertia_about_pivot") != 0.0 {
                j - m * l * l
            } else {
                j
            };
            ["M", "m", "l", "integrator_step"]
                .iter()
                .all(|n| v(n) > 0.0)
                && ["J", "c", "F"].iter().all(|n| v(n) >= 0.0)
                && equations_j + m * l * l > 0.0
        } else {
            v("sample_period") > 0.0
                && v("u_limit") >= 0.0
                && !(v("nonlinear") != 0.0 && v("beta") == 0.0)
        }
    }

    fn sample_period(&self) -> f64 {
        if self.is_plant() {
            0.02
        } else {
            self.value("sample_period")
        }
    }

    /// Whether setting `vr` to `value` is valid in the current (legal) state.
    fn settable(&self, vr: u32, var_type: VarType, value: f64) -> bool {
        let Some(var) = self.variable(vr) else {
            return false;
        };
        if var.var_type != var_type || !var.is_settable() {
            return false;
        }
        let initializing = matches!(self.state, Instantiated | InitializationMode);
        if var.is_fixed_parameter() && !initializing {
            return false;
        }
        value.is_finite()
            && var.min.is_none_or(|min| value >= min)
            && var.max.is_none_or(|max| value <= max)
    }

    fn readable(&self, vrs: &[u32], var_type: VarType) -> bool {
        vrs.iter()
            .all(|&vr| self.variable(vr).is_some_and(|v| v.var_type == var_type))
    }

    fn concrete_time(&self, t: TimeArg) -> f64 {
        match t {
            TimeArg::Current => self.time,
            TimeArg::Offset(d) => self.time + d,
            TimeArg::Fixed(t) => t,
        }
    }

    fn concrete_step(&self, t: TimeArg, h: StepArg) -> (f64, f64) {
        let h = match h {
            StepArg::SamplePeriod => self.sample_period(),
            StepArg::Fixed(h) => h,
        };
        (self.concrete_time(t), h)
    }

    fn step_valid(&self, t: f64, h: f64) -> bool {
        if !(h.is_finite() && h > 0.0 && t.is_finite()) {
            return false;
        }
        let scale = t.abs().max(h).max(1.0);
        if (t - self.time).abs() > TIME_TOLERANCE * scale {
            return false;
        }
        if self
            .stop
            .is_some_and(|stop| t + h > stop + TIME_TOLERANCE * scale)
        {
            return false;
        }
        if !self.is_plant() {
            let period = self.sample_period();
            return (h - period).abs() <= 1e-9 * period;
        }
        true
    }

    /// Whether `fmi2GetDirectionalDerivative` provides d unknown / d known.
    fn provides(&self, unknown: u32, known: u32) -> bool {
        let (unknowns, knowns) = derivative_roles(&self.fmu.model_identifier);
        let name = |vr: u32| self.fmu.variables[vr as usize].name.as_str();
        unknowns.contains(&name(unknown)) && knowns.contains(&name(known))
    }

    /// The directional derivative the model can predict exactly: of a plant state
    /// output or encoder without quantization (the identity), of a quantizing encoder
    /// (0), or of a controller rate estimate (`1/sample_period` or 0). `None` for the
    /// others.
    fn exact_derivative(&self, unknown: u32, knowns: &[(u32, f64)]) -> Option<f64> {
        let name = self.fmu.variables[unknown as usize].name.as_str();
        let follows: &str = if self.is_plant() {
            match name {
                "theta_enc" if self.value("theta_resolution") > 0.0 => return Some(0.0),
                "z_enc" if self.value("z_resolution") > 0.0 => return Some(0.0),
                "theta_enc" => "theta",
                "z_enc" => "z",
                n if STATE_NAMES.contains(&n) => n,
                _ => return None,
            }
        } else {
            match name {
                "theta_dot_est" => "theta",
                "z_dot_est" => "z",
                _ => return None,
            }
        };
        let factor = if self.is_plant() {
            1.0
        } else if self.sampled {
            1.0 / self.sample_period()
        } else {
            0.0
        };
        let mut sum = 0.0;
        for &(known, dv) in knowns {
            let partial = if self.fmu.variables[known as usize].name == follows {
                factor
            } else {
                0.0
            };
            sum += partial * dv;
        }
        Some(sum)
    }

    /// The expected outcome of `call` in the current state.
    fn expect(&self, call: &Call, prepared: &Prepared) -> Expect {
        let function = function_name(&call.op);
        if call.null_component {
            return Expect::Error { illegal: false };
        }
        if !allowed(function, self.state) {
            return Expect::Error { illegal: true };
        }
        let valid = |ok: bool| {
            if ok {
                Expect::Ok
            } else {
                Expect::Error { illegal: false }
            }
        };
        if is_model_exchange_function(function) && !self.model_exchange {
            // Legal in this state, but not for a Co-Simulation instance.
            return Expect::Error { illegal: false };
        }
        let status_function = matches!(call.op, Op::GetStatus { .. })
            || matches!(call.op, Op::Unsupported(name) if name.ends_with("Status"));
        if status_function && self.model_exchange {
            // The status functions belong to the Co-Simulation interface only.
            return Expect::Error { illegal: true };
        }
        let pointers_ok = |n: usize, null: NullArg| n == 0 || null == NullArg::None;
        match &call.op {
            Op::SetupExperiment { start, stop } => {
                valid(start.is_finite() && stop.is_none_or(|stop| !stop.is_nan() && stop >= *start))
            }
            Op::EnterInitializationMode | Op::Terminate | Op::Reset => Expect::Ok,
            Op::ExitInitializationMode => valid(self.parameters_valid()),
            Op::GetReal(vrs, null) => {
                if !pointers_ok(vrs.len(), *null) || !self.readable(vrs, VarType::Real) {
                    Expect::Error { illegal: false }
                } else if vrs
                    .iter()
                    .any(|&vr| !self.fmu.variables[vr as usize].is_settable())
                {
                    Expect::ReadOkOrNonFinite
                } else {
                    Expect::Ok
                }
            }
            Op::GetInteger(vrs, null) => {
                valid(pointers_ok(vrs.len(), *null) && self.readable(vrs, VarType::Integer))
            }
            Op::GetBoolean(vrs, null) => {
                valid(pointers_ok(vrs.len(), *null) && self.readable(vrs, VarType::Boolean))
            }
            // The models have no String variables.
            Op::GetString(vrs, _) | Op::SetString(vrs, _) => valid(vrs.is_empty()),
            Op::SetReal(pairs, null) => valid(
                pointers_ok(pairs.len(), *null)
                    && pairs
                        .iter()
                        .all(|&(vr, v)| self.settable(vr, VarType::Real, v)),
            ),
            Op::SetInteger(pairs, null) => valid(
                pointers_ok(pairs.len(), *null)
                    && pairs
                        .iter()
                        .all(|&(vr, v)| self.settable(vr, VarType::Integer, v as f64)),
            ),
            Op::SetBoolean(pairs, null) => valid(
                pointers_ok(pairs.len(), *null)
                    && pairs
                        .iter()
                        .all(|&(vr, _)| self.settable(vr, VarType::Boolean, 0.0)),
            ),
            Op::DoStep { .. } => {
                let (t, h) = prepared.step;
                if !self.step_valid(t, h) {
                    Expect::Error { illegal: false }
                } else if self.is_plant() {
                    Expect::StepOkOrDiscard
                } else {
                    Expect::Ok
                }
            }
            Op::GetStatus {
                getter,
                kind,
                null_value,
            } => valid(
                !null_value
                    && match getter {
                        StatusGetter::Real => *kind == FMI2_LAST_SUCCESSFUL_TIME,
                        StatusGetter::Boolean => *kind == FMI2_TERMINATED,
                        _ => false,
                    },
            ),
            Op::SetDebugLogging {
                categories,
                null_array,
                ..
            } => valid(
                (!*null_array || categories.is_empty())
                    && categories
                        .iter()
                        .all(|c| matches!(c, CategoryArg::Declared(_))),
            ),
            Op::Unsupported(_) => Expect::Error { illegal: false },
            Op::GetFmuState { null, .. } => valid(!null),
            Op::SetFmuState { slot } | Op::FreeFmuState { slot } => {
                valid(matches!(call.op, Op::FreeFmuState { .. }) || self.slots[*slot].is_some())
            }
            Op::SerializedFmuStateSize { slot, null } => {
                valid(!null && self.slots[*slot].is_some())
            }
            Op::SerializeFmuState {
                slot,
                size_error,
                null_buffer,
            } => valid(self.slots[*slot].is_some() && *size_error == 0 && !null_buffer),
            Op::DeSerializeFmuState { null, .. } => valid(
                *null == NullArg::None && prepared.bytes.as_ref().is_some_and(|b| b.1.is_some()),
            ),
            Op::GetDirectionalDerivative {
                unknowns,
                knowns,
                null,
            } => {
                let pointers = match null {
                    DdNull::None => true,
                    DdNull::Unknowns | DdNull::DvUnknown => unknowns.is_empty(),
                    DdNull::Knowns | DdNull::DvKnown => knowns.is_empty(),
                };
                let all_real = unknowns
                    .iter()
                    .chain(knowns.iter().map(|(k, _)| k))
                    .all(|&vr| {
                        self.variable(vr)
                            .is_some_and(|v| v.var_type == VarType::Real)
                    });
                if !pointers || !all_real || knowns.iter().any(|(_, dv)| !dv.is_finite()) {
                    return Expect::Error { illegal: false };
                }
                if unknowns
                    .iter()
                    .any(|&u| knowns.iter().any(|&(k, _)| !self.provides(u, k)))
                {
                    return Expect::Error { illegal: false };
                }
                Expect::ReadOkOrNonFinite
            }
            Op::SetTime(_) => valid(prepared.step.0.is_finite()),
            Op::SetContinuousStates { x, null } => {
                valid(x.len() == 4 && !null && x.iter().all(|v| v.is_finite()))
            }
            Op::GetStateVector { which, n, null } => {
                if *n != 4 || *null {
                    Expect::Error { illegal: false }
                } else if *which == StateVector::Derivatives {
                    Expect::ReadOkOrNonFinite
                } else {
                    Expect::Ok
                }
            }
            Op::GetEventIndicators { n, .. } => valid(*n == 0),
            Op::EnterEventMode | Op::EnterContinuousTimeMode => Expect::Ok,
            Op::NewDiscreteStates { null } | Op::CompletedIntegratorStep { null } => valid(!null),
        }
    }

    /// Applies a call that succeeded (`status` OK or Discard).
    fn apply(&mut self, op: &Op, prepared: &Prepared, status: fmi2Status) {
        match op {
            Op::SetupExperiment { start, stop } => {
                self.time = *start;
                self.last_successful_time = *start;
                self.stop = *stop;
            }
            Op::EnterInitializationMode => self.state = InitializationMode,
            Op::ExitInitializationMode => {
                self.state = if self.model_exchange {
                    EventMode
                } else {
                    StepComplete
                };
                self.x = self.initial_state();
            }
            Op::Terminate => self.state = Terminated,
            Op::Reset => {
                self.state = Instantiated;
                self.time = 0.0;
                self.stop = None;
                self.last_successful_time = 0.0;
                self.terminated = false;
                self.values = start_values(self.fmu);
                self.x = self.initial_state();
                self.sampled = false;
            }
            Op::SetReal(pairs, _) => {
                for &(vr, v) in pairs {
                    self.values[vr as usize] = Some(v);
                }
                self.after_set(pairs.iter().map(|p| p.0));
            }
            Op::SetInteger(pairs, _) => {
                for &(vr, v) in pairs {
                    self.values[vr as usize] = Some(v as f64);
                }
                self.after_set(pairs.iter().map(|p| p.0));
            }
            Op::SetBoolean(pairs, _) => {
                for &(vr, v) in pairs {
                    self.values[vr as usize] = Some(if v != 0 { 1.0 } else { 0.0 });
                }
                self.after_set(pairs.iter().map(|p| p.0));
            }
            Op::DoStep { .. } => {
                let (t, h) = prepared.step;
                if status == FMI2_DISCARD {
                    self.state = StepFailed;
                    self.terminated = true;
                    self.last_successful_time = t;
                } else {
                    self.time = t + h;
                    self.last_successful_time = self.time;
                    // The plant moved; the controller stored its sample.
                    self.x = None;
                    self.sampled = true;
                }
            }
            Op::SetDebugLogging { on, categories, .. } => {
                let selected: Vec<usize> = if categories.is_empty() {
                    if *on { (0..5).collect() } else { vec![0] }
                } else {
                    categories
                        .iter()
                        .filter_map(|c| match c {
                            CategoryArg::Declared(name) => {
                                CATEGORIES.iter().position(|n| n == name)
                            }
                            _ => None,
                        })
                        .collect()
                };
                for i in selected {
                    self.enabled[i] = *on;
                }
            }
            Op::GetFmuState { slot, .. } => self.slots[*slot] = Some(self.save()),
            Op::SetFmuState { slot } => {
                let saved = self.slots[*slot].clone().expect("a state in the slot");
                self.restore(&saved);
            }
            Op::FreeFmuState { slot } => self.slots[*slot] = None,
            Op::SerializeFmuState { slot, .. } => {
                let saved = self.slots[*slot].clone().expect("a state in the slot");
                self.serialized.push(saved);
            }
            Op::DeSerializeFmuState { slot, .. } => {
                let index = prepared
                    .bytes
                    .as_ref()
                    .and_then(|b| b.1)
                    .expect("valid bytes");
                self.slots[*slot] = Some(self.serialized[index].clone());
            }
            Op::SetTime(_) => self.time = prepared.step.0,
            Op::SetContinuousStates { x, .. } => {
                self.x = Some(x.as_slice().try_into().expect("4 states"));
            }
            Op::EnterEventMode => self.state = EventMode,
            Op::EnterContinuousTimeMode => self.state = ContinuousTimeMode,
            _ => {}
        }
    }

    /// After a successful set: the plant's state follows its initial-state parameters;
    /// setting a controller parameter rebuilds it without a stored sample.
    fn after_set(&mut self, vrs: impl Iterator<Item = u32>) {
        for vr in vrs {
            let var = &self.fmu.variables[vr as usize];
            if INITIAL_NAMES.contains(&var.name.as_str()) {
                self.x = self.initial_state();
            }
            if !self.is_plant() && var.causality == "parameter" {
                self.sampled = false;
            }
        }
    }
}

fn start_values(fmu: &Fmu) -> Vec<Option<f64>> {
    fmu.variables
        .iter()
        .map(|v| {
            if v.is_settable() {
                Some(
                    v.start_value()
                        .expect("inputs and parameters have start values"),
                )
            } else {
                None
            }
        })
        .collect()
}

// -----------------------------------------------------------------------------------------
// Running a case
// -----------------------------------------------------------------------------------------

/// The FMU states of a sequence: the two slots, and every byte vector serialized.
struct Handles {
    slots: [fmi2FMUstate; SLOTS],
    serialized: Vec<Vec<u8>>,
}

/// The concrete arguments of a call, from the operation and what the sequence holds.
struct Prepared {
    /// The step of fmi2DoStep, or the time of fmi2SetTime and NaN.
    step: (f64, f64),
    /// The bytes for `fmi2DeSerializeFMUstate`, with the index of the serialized state
    /// they are an exact copy of.
    bytes: Option<(Vec<u8>, Option<usize>)>,
}

fn prepare(op: &Op, model: &Model, handles: &Handles) -> Prepared {
    let step = match *op {
        Op::DoStep { t, h } => model.concrete_step(t, h),
        Op::SetTime(t) => (model.concrete_time(t), f64::NAN),
        _ => (f64::NAN, f64::NAN),
    };
    let bytes = match *op {
        Op::DeSerializeFmuState { bytes, .. } => Some(concrete_bytes(bytes, &handles.serialized)),
        _ => None,
    };
    Prepared { step, bytes }
}

fn concrete_bytes(arg: BytesArg, serialized: &[Vec<u8>]) -> (Vec<u8>, Option<usize>) {
    let pick = |i: usize| (!serialized.is_empty()).then(|| i % serialized.len());
    let garbage = |n: usize| -> Vec<u8> { (0..n).map(|i| (i * 37 + 11) as u8).collect() };
    match arg {
        BytesArg::Serialized(i) => match pick(i) {
            Some(k) => (serialized[k].clone(), Some(k)),
            None => (garbage(16), None),
        },
        BytesArg::Truncated(i, fraction) => match pick(i) {
            Some(k) => {
                let bytes = &serialized[k];
                let len = ((bytes.len() as f64 * fraction) as usize).min(bytes.len() - 1);
                (bytes[..len].to_vec(), None)
            }
            None => (garbage(3), None),
        },
        BytesArg::Flipped(i, fraction, mask) => match pick(i) {
            Some(k) => {
                let mut bytes = serialized[k].clone();
                let at = ((bytes.len() as f64 * fraction) as usize).min(bytes.len() - 1);
                bytes[at] ^= mask;
                (bytes, None)
            }
            None => (garbage(40), None),
        },
        BytesArg::Version(i, version, fix_checksum) => match pick(i) {
            Some(k) => {
                let mut bytes = serialized[k].clone();
                bytes[8..10].copy_from_slice(&version.to_le_bytes());
                if fix_checksum {
                    let body = bytes.len() - 4;
                    let crc = crc32(&bytes[..body]);
                    bytes[body..].copy_from_slice(&crc.to_le_bytes());
                }
                (bytes, None)
            }
            None => (garbage(10), None),
        },
        BytesArg::Garbage(n) => (garbage(n), None),
    }
}

/// What a call returned.
struct Observed {
    status: fmi2Status,
    /// Values read (Integers and Booleans converted), or the status getter's value, or
    /// the flags of fmi2NewDiscreteStates / fmi2CompletedIntegratorStep as 0/1.
    values: Vec<f64>,
    /// Calls made on the side (the size query before a serialization, the free of a
    /// state a deserialization replaces), all of which must return fmi2OK.
    side_calls: u64,
    /// Something wrong that the FMU did and the status alone does not show.
    anomaly: Option<String>,
    /// Bytes serialized by a successful fmi2SerializeFMUstate.
    bytes: Option<Vec<u8>>,
}

fn execute(
    api: &Fmi2Api,
    c: fmi2Component,
    op: &Op,
    prepared: &Prepared,
    handles: &mut Handles,
) -> Observed {
    let vr_ptr = |vrs: &[u32], which: NullArg| {
        if which == NullArg::Vr {
            null()
        } else {
            vrs.as_ptr()
        }
    };
    let mut values = Vec::new();
    let mut side_calls = 0;
    let mut anomaly = None;
    let mut serialized = None;
    // SAFETY: every pointer is NULL on purpose or valid for the length passed; `c` is NULL
    // or the live instance of this case; the FMU states are NULL or live states of it.
    let status = unsafe {
        match op {
            Op::SetupExperiment { start, stop } => (api.fmi2SetupExperiment)(
                c,
                FMI2_TRUE,
                1e-6,
                *start,
                if stop.is_some() {
                    FMI2_TRUE
                } else {
                    FMI2_FALSE
                },
                stop.unwrap_or(f64::NAN),
            ),
            Op::EnterInitializationMode => (api.fmi2EnterInitializationMode)(c),
            Op::ExitInitializationMode => (api.fmi2ExitInitializationMode)(c),
            Op::Terminate => (api.fmi2Terminate)(c),
            Op::Reset => (api.fmi2Reset)(c),
            Op::GetReal(vrs, which) => {
                let mut out = vec![f64::NAN; vrs.len()];
                let p = if *which == NullArg::Value {
                    null_mut()
                } else {
                    out.as_mut_ptr()
                };
                let status = (api.fmi2GetReal)(c, vr_ptr(vrs, *which), vrs.len(), p);
                values = out;
                status
            }
            Op::GetInteger(vrs, which) => {
                let mut out = vec![i32::MIN; vrs.len()];
                let p = if *which == NullArg::Value {
                    null_mut()
                } else {
                    out.as_mut_ptr()
                };
                let status = (api.fmi2GetInteger)(c, vr_ptr(vrs, *which), vrs.len(), p);
                values = out.iter().map(|&v| v as f64).collect();
                status
            }
            Op::GetBoolean(vrs, which) => {
                let mut out = vec![-7; vrs.len()];
                let p = if *which == NullArg::Value {
                    null_mut()
                } else {
                    out.as_mut_ptr()
                };
                let status = (api.fmi2GetBoolean)(c, vr_ptr(vrs, *which), vrs.len(), p);
                values = out.iter().map(|&v| v as f64).collect();
                status
            }
            Op::GetString(vrs, which) => {
                let mut out: Vec<fmi2String> = vec![null(); vrs.len()];
                let p = if *which == NullArg::Value {
                    null_mut()
                } else {
                    out.as_mut_ptr()
                };
                (api.fmi2GetString)(c, vr_ptr(vrs, *which), vrs.len(), p)
            }
            Op::SetReal(pairs, which) => {
                let (vrs, vals): (Vec<u32>, Vec<f64>) = pairs.iter().copied().unzip();
                let p = if *which == NullArg::Value {
                    null()
                } else {
                    vals.as_ptr()
                };
                (api.fmi2SetReal)(c, vr_ptr(&vrs, *which), vrs.len(), p)
            }
            Op::SetInteger(pairs, which) => {
                let (vrs, vals): (Vec<u32>, Vec<i32>) = pairs.iter().copied().unzip();
                let p = if *which == NullArg::Value {
                    null()
                } else {
                    vals.as_ptr()
                };
                (api.fmi2SetInteger)(c, vr_ptr(&vrs, *which), vrs.len(), p)
            }
            Op::SetBoolean(pairs, which) => {
                let (vrs, vals): (Vec<u32>, Vec<i32>) = pairs.iter().copied().unzip();
                let p = if *which == NullArg::Value {
                    null()
                } else {
                    vals.as_ptr()
                };
                (api.fmi2SetBoolean)(c, vr_ptr(&vrs, *which), vrs.len(), p)
            }
            Op::SetString(vrs, which) => {
                let vals: Vec<fmi2String> = vec![c"text".as_ptr(); vrs.len()];
                let p = if *which == NullArg::Value {
                    null()
                } else {
                    vals.as_ptr()
                };
                (api.fmi2SetString)(c, vr_ptr(vrs, *which), vrs.len(), p)
            }
            Op::DoStep { .. } => (api.fmi2DoStep)(c, prepared.step.0, prepared.step.1, FMI2_TRUE),
            Op::GetStatus {
                getter,
                kind,
                null_value,
            } => {
                let mut status_value = -1;
                let mut real = f64::NAN;
                let mut integer = -1;
                let mut string: fmi2String = null();
                let status = match getter {
                    StatusGetter::Status => (api.fmi2GetStatus)(
                        c,
                        *kind,
                        if *null_value {
                            null_mut()
                        } else {
                            &mut status_value
                        },
                    ),
                    StatusGetter::Real => (api.fmi2GetRealStatus)(
                        c,
                        *kind,
                        if *null_value { null_mut() } else { &mut real },
                    ),
                    StatusGetter::Integer => (api.fmi2GetIntegerStatus)(
                        c,
                        *kind,
                        if *null_value {
                            null_mut()
                        } else {
                            &mut integer
                        },
                    ),
                    StatusGetter::Boolean => (api.fmi2GetBooleanStatus)(
                        c,
                        *kind,
                        if *null_value {
                            null_mut()
                        } else {
                            &mut integer
                        },
                    ),
                    StatusGetter::String => (api.fmi2GetStringStatus)(
                        c,
                        *kind,
                        if *null_value { null_mut() } else { &mut string },
                    ),
                };
                values = vec![if *getter == StatusGetter::Real {
                    real
                } else {
                    integer as f64
                }];
                status
            }
            Op::SetDebugLogging {
                on,
                categories,
                null_array,
            } => {
                let owned: Vec<Option<CString>> = categories
                    .iter()
                    .map(|c| match c {
                        CategoryArg::Declared(name) | CategoryArg::Unknown(name) => {
                            Some(CString::new(*name).expect("no NUL"))
                        }
                        CategoryArg::Null => None,
                    })
                    .collect();
                let pointers: Vec<fmi2String> = owned
                    .iter()
                    .map(|c| c.as_ref().map_or(null(), |c| c.as_ptr()))
                    .collect();
                (api.fmi2SetDebugLogging)(
                    c,
                    if *on { FMI2_TRUE } else { FMI2_FALSE },
                    pointers.len(),
                    if *null_array {
                        null()
                    } else {
                        pointers.as_ptr()
                    },
                )
            }
            Op::Unsupported(name) => api.call_by_name(c, name).expect("a function with a status"),
            Op::GetFmuState { slot, null } => {
                let before = handles.slots[*slot];
                let target: *mut fmi2FMUstate = if *null {
                    null_mut()
                } else {
                    &mut handles.slots[*slot]
                };
                let status = (api.fmi2GetFMUstate)(c, target);
                let after = handles.slots[*slot];
                if status == FMI2_OK && (after.is_null() || (!before.is_null() && after != before))
                {
                    anomaly = Some(format!(
                        "fmi2GetFMUstate returned {after:?} for slot {before:?}; a new state must be non-NULL and an existing one overwritten in place"
                    ));
                } else if status != FMI2_OK && after != before {
                    anomaly = Some("a refused fmi2GetFMUstate changed the slot".to_string());
                }
                status
            }
            Op::SetFmuState { slot } => (api.fmi2SetFMUstate)(c, handles.slots[*slot]),
            Op::FreeFmuState { slot } => {
                let status = (api.fmi2FreeFMUstate)(c, &mut handles.slots[*slot]);
                if status == FMI2_OK && !handles.slots[*slot].is_null() {
                    anomaly = Some("fmi2FreeFMUstate left the pointer set".to_string());
                }
                status
            }
            Op::SerializedFmuStateSize { slot, null } => {
                let mut size = usize::MAX;
                let target: *mut usize = if *null { null_mut() } else { &mut size };
                let status = (api.fmi2SerializedFMUstateSize)(c, handles.slots[*slot], target);
                values = vec![size as f64];
                status
            }
            Op::SerializeFmuState {
                slot,
                size_error,
                null_buffer,
            } => {
                let state = handles.slots[*slot];
                let mut size = 64_usize;
                if !c.is_null() && !state.is_null() {
                    side_calls += 1;
                    let status = (api.fmi2SerializedFMUstateSize)(c, state, &mut size);
                    if status != FMI2_OK {
                        anomaly = Some(format!(
                            "fmi2SerializedFMUstateSize of a live state returned {}",
                            status_name(status)
                        ));
                    }
                }
                let exact = size;
                let size = (size as i64 + size_error).max(0) as usize;
                let mut buffer = vec![0_u8; size];
                let pointer = if *null_buffer {
                    null_mut()
                } else {
                    buffer.as_mut_ptr().cast()
                };
                let status = (api.fmi2SerializeFMUstate)(c, state, pointer, size);
                if status == FMI2_OK {
                    if buffer.len() != exact || buffer.get(..8) != Some(b"FMI2STAT".as_slice()) {
                        anomaly = Some(format!(
                            "fmi2SerializeFMUstate wrote {} bytes starting {:?}",
                            buffer.len(),
                            &buffer[..buffer.len().min(8)]
                        ));
                    }
                    serialized = Some(buffer);
                } else if buffer.iter().any(|&b| b != 0) {
                    anomaly = Some("a refused fmi2SerializeFMUstate wrote bytes".to_string());
                }
                status
            }
            Op::DeSerializeFmuState {
                slot, null: which, ..
            } => {
                let (bytes, _) = prepared.bytes.as_ref().expect("prepared bytes");
                let mut state: fmi2FMUstate = null_mut();
                let data = if *which == NullArg::Vr {
                    null()
                } else {
                    bytes.as_ptr().cast()
                };
                let target: *mut fmi2FMUstate = if *which == NullArg::Value {
                    null_mut()
                } else {
                    &mut state
                };
                let status = (api.fmi2DeSerializeFMUstate)(c, data, bytes.len(), target);
                if status == FMI2_OK {
                    if state.is_null() {
                        anomaly = Some("fmi2DeSerializeFMUstate returned OK and NULL".to_string());
                    }
                    // The new state replaces the slot's, which is freed first.
                    let old = &mut handles.slots[*slot];
                    if !old.is_null() {
                        side_calls += 1;
                        let freed = (api.fmi2FreeFMUstate)(c, old);
                        if freed != FMI2_OK {
                            anomaly = Some(format!(
                                "fmi2FreeFMUstate of a live state returned {}",
                                status_name(freed)
                            ));
                        }
                    }
                    *old = state;
                } else if !state.is_null() {
                    anomaly = Some("a refused fmi2DeSerializeFMUstate wrote a state".to_string());
                }
                status
            }
            Op::GetDirectionalDerivative {
                unknowns,
                knowns,
                null: which,
            } => {
                let (known_vrs, dv): (Vec<u32>, Vec<f64>) = knowns.iter().copied().unzip();
                let mut out = vec![f64::NAN; unknowns.len()];
                let pick = |array: DdNull| *which == array;
                let status = (api.fmi2GetDirectionalDerivative)(
                    c,
                    if pick(DdNull::Unknowns) {
                        null()
                    } else {
                        unknowns.as_ptr()
                    },
                    unknowns.len(),
                    if pick(DdNull::Knowns) {
                        null()
                    } else {
                        known_vrs.as_ptr()
                    },
                    known_vrs.len(),
                    if pick(DdNull::DvKnown) {
                        null()
                    } else {
                        dv.as_ptr()
                    },
                    if pick(DdNull::DvUnknown) {
                        null_mut()
                    } else {
                        out.as_mut_ptr()
                    },
                );
                values = out;
                status
            }
            Op::SetTime(_) => (api.fmi2SetTime)(c, prepared.step.0),
            Op::SetContinuousStates { x, null: is_null } => (api.fmi2SetContinuousStates)(
                c,
                if *is_null { null() } else { x.as_ptr() },
                x.len(),
            ),
            Op::GetStateVector { which, n, null } => {
                let function = match which {
                    StateVector::States => api.fmi2GetContinuousStates,
                    StateVector::Derivatives => api.fmi2GetDerivatives,
                    StateVector::Nominals => api.fmi2GetNominalsOfContinuousStates,
                };
                let mut out = vec![f64::NAN; *n];
                let status = function(c, if *null { null_mut() } else { out.as_mut_ptr() }, *n);
                values = out;
                status
            }
            Op::GetEventIndicators { n, null } => {
                let mut out = vec![f64::NAN; *n];
                (api.fmi2GetEventIndicators)(
                    c,
                    if *null { null_mut() } else { out.as_mut_ptr() },
                    *n,
                )
            }
            Op::EnterEventMode => (api.fmi2EnterEventMode)(c),
            Op::EnterContinuousTimeMode => (api.fmi2EnterContinuousTimeMode)(c),
            Op::NewDiscreteStates { null } => {
                let mut info = fmi2EventInfo::unset();
                let status =
                    (api.fmi2NewDiscreteStates)(c, if *null { null_mut() } else { &mut info });
                values = [
                    info.newDiscreteStatesNeeded,
                    info.terminateSimulation,
                    info.nominalsOfContinuousStatesChanged,
                    info.valuesOfContinuousStatesChanged,
                    info.nextEventTimeDefined,
                ]
                .iter()
                .map(|&b| b as f64)
                .collect();
                status
            }
            Op::CompletedIntegratorStep { null } => {
                let (mut event, mut terminate) = (-1, -1);
                let status = (api.fmi2CompletedIntegratorStep)(
                    c,
                    FMI2_TRUE,
                    if *null { null_mut() } else { &mut event },
                    &mut terminate,
                );
                values = vec![event as f64, terminate as f64];
                status
            }
        }
    };
    Observed {
        status,
        values,
        side_calls,
        anomaly,
        bytes: serialized,
    }
}

/// Counts over all cases of one test.
#[derive(Default)]
struct Stats {
    sequences: Cell<u64>,
    me_sequences: Cell<u64>,
    me_refused: Cell<u64>,
    calls: Cell<u64>,
    ok: Cell<u64>,
    error: Cell<u64>,
    illegal: Cell<u64>,
    discard: Cell<u64>,
    non_finite_reads: Cell<u64>,
    steps: Cell<u64>,
    state_calls: Cell<u64>,
    restores: Cell<u64>,
    serialized: Cell<u64>,
    deserialized: Cell<u64>,
    bad_bytes: Cell<u64>,
    me_calls: Cell<u64>,
    me_ok: Cell<u64>,
    derivative_calls: Cell<u64>,
    derivative_ok: Cell<u64>,
    reached: Cell<[u64; 8]>,
}

fn bump(cell: &Cell<u64>) {
    cell.set(cell.get() + 1);
}

fn state_index(state: State) -> usize {
    ALL_STATES
        .iter()
        .position(|s| *s == state)
        .expect("a state")
}

/// `fmi2Instantiate` of `fmu_type` with the case's logger.
fn instantiate(
    api: &Fmi2Api,
    fmu: &Fmu,
    fmu_type: fmi2Type,
    logging_on: bool,
    callbacks: &fmi2CallbackFunctions,
) -> fmi2Component {
    let name = CString::new("random calls").expect("no NUL");
    let guid = CString::new(fmu.guid.as_str()).expect("no NUL");
    // SAFETY: valid strings; `callbacks` and its log outlive the instance.
    unsafe {
        (api.fmi2Instantiate)(
            name.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            null(),
            callbacks,
            FMI2_FALSE,
            if logging_on { FMI2_TRUE } else { FMI2_FALSE },
        )
    }
}

/// Runs one case on a fresh instance, checking every call against the model.
fn run_case(api: &Fmi2Api, fmu: &Fmu, case: &Case, stats: &Stats) -> Result<(), TestCaseError> {
    bump(&stats.sequences);
    let log = LogBook::new();
    let callbacks = log.callbacks();
    let runs_me = case.model_exchange && fmu.model_identifier == PLANT;
    if case.model_exchange && !runs_me {
        // The controller has no Model Exchange interface: NULL, and a message.
        let c = instantiate(api, fmu, FMI2_MODEL_EXCHANGE, case.logging_on, &callbacks);
        bump(&stats.calls);
        bump(&stats.error);
        bump(&stats.me_refused);
        let records = log.take();
        prop_assert!(
            c.is_null(),
            "fmi2Instantiate(ModelExchange) of the controller returned an instance"
        );
        prop_assert!(
            records.iter().any(|r| r.status == FMI2_ERROR
                && r.text()
                    .is_ok_and(|t| t.contains("does not support Model Exchange"))),
            "the refusal of Model Exchange was not logged: {records:?}"
        );
    }
    let fmu_type = if runs_me {
        FMI2_MODEL_EXCHANGE
    } else {
        FMI2_CO_SIMULATION
    };
    let c = instantiate(api, fmu, fmu_type, case.logging_on, &callbacks);
    prop_assert!(!c.is_null(), "fmi2Instantiate failed: {:?}", log.records());
    bump(&stats.calls);
    bump(&stats.ok);
    if runs_me {
        bump(&stats.me_sequences);
    }
    log.take();
    let mut model = Model::new(fmu, runs_me, case.logging_on);
    let mut handles = Handles {
        slots: [null_mut(); SLOTS],
        serialized: Vec::new(),
    };
    let mut outcome = Ok(());
    let mut visited = [false; 8];
    for (index, call) in case.calls.iter().enumerate() {
        visited[state_index(model.state)] = true;
        let prepared = prepare(&call.op, &model, &handles);
        let expect = model.expect(call, &prepared);
        let enabled = model.enabled;
        let target = if call.null_component { null_mut() } else { c };
        let observed = execute(api, target, &call.op, &prepared, &mut handles);
        bump(&stats.calls);
        for _ in 0..observed.side_calls {
            bump(&stats.calls);
            bump(&stats.ok);
        }
        let records = log.take();
        let context = || {
            format!(
                "call {index} {call:?} in state {:?} (time {}, step {:?}): expected {expect:?}, got {}; log {records:?}",
                model.state,
                model.time,
                prepared.step,
                status_name(observed.status)
            )
        };
        if let Err(e) = check_call(&model, call, expect, enabled, &observed, &records) {
            outcome = Err(TestCaseError::fail(format!("{e}\n{}", context())));
            break;
        }
        let function = function_name(&call.op);
        let ok = observed.status == FMI2_OK;
        match observed.status {
            FMI2_OK => bump(&stats.ok),
            FMI2_DISCARD => bump(&stats.discard),
            _ => {
                bump(&stats.error);
                if expect == (Expect::Error { illegal: true }) {
                    bump(&stats.illegal);
                }
                if expect == Expect::ReadOkOrNonFinite {
                    bump(&stats.non_finite_reads);
                }
            }
        }
        if is_state_function(function) {
            bump(&stats.state_calls);
        }
        if is_model_exchange_function(function) {
            bump(&stats.me_calls);
            if ok {
                bump(&stats.me_ok);
            }
        }
        match call.op {
            Op::DoStep { .. } if observed.status != FMI2_ERROR => bump(&stats.steps),
            Op::SetFmuState { .. } if ok => bump(&stats.restores),
            Op::SerializeFmuState { .. } if ok => bump(&stats.serialized),
            Op::DeSerializeFmuState { .. } if ok => bump(&stats.deserialized),
            Op::DeSerializeFmuState { .. }
                if !call.null_component && expect == (Expect::Error { illegal: false }) =>
            {
                bump(&stats.bad_bytes)
            }
            Op::GetDirectionalDerivative { .. } => {
                bump(&stats.derivative_calls);
                if ok {
                    bump(&stats.derivative_ok);
                }
            }
            _ => {}
        }
        if ok || observed.status == FMI2_DISCARD {
            model.apply(&call.op, &prepared, observed.status);
        }
        if let Some(bytes) = observed.bytes {
            handles.serialized.push(bytes);
        }
        if observed.status == FMI2_DISCARD {
            // What FMPy does next: ask why, and read the outputs.
            if let Err(e) = check_after_discard(api, c, &model, &log, stats) {
                outcome = Err(TestCaseError::fail(format!(
                    "after the fmi2Discard of call {index} {call:?}: {e}"
                )));
                break;
            }
        }
    }
    visited[state_index(model.state)] = true;
    let mut reached = stats.reached.get();
    for (count, seen) in reached.iter_mut().zip(visited) {
        *count += u64::from(seen);
    }
    stats.reached.set(reached);
    for slot in &mut handles.slots {
        if !slot.is_null() {
            // SAFETY: a live state of this live instance, freed once.
            let status = unsafe { (api.fmi2FreeFMUstate)(c, slot) };
            bump(&stats.calls);
            bump(&stats.ok);
            if outcome.is_ok() && (status != FMI2_OK || !slot.is_null()) {
                outcome = Err(TestCaseError::fail(format!(
                    "freeing a state at the end returned {}: {:?}",
                    status_name(status),
                    log.take()
                )));
            }
        }
    }
    // SAFETY: the live instance, freed once.
    unsafe { (api.fmi2FreeInstance)(c) };
    outcome
}

/// After `fmi2Discard`: `fmi2Terminated` is true, `fmi2LastSuccessfulTime` is the failed
/// step's start, and every Real still reads as a finite value with `fmi2OK`.
fn check_after_discard(
    api: &Fmi2Api,
    c: fmi2Component,
    model: &Model,
    log: &LogBook,
    stats: &Stats,
) -> Result<(), String> {
    let mut terminated = -1;
    let mut last = f64::NAN;
    let reals: Vec<u32> = model
        .fmu
        .variables
        .iter()
        .filter(|v| v.var_type == VarType::Real)
        .map(|v| v.value_reference)
        .collect();
    // SAFETY: the live instance; every pointer is valid for its length.
    let statuses = unsafe {
        [
            (api.fmi2GetBooleanStatus)(c, FMI2_TERMINATED, &mut terminated),
            (api.fmi2GetRealStatus)(c, FMI2_LAST_SUCCESSFUL_TIME, &mut last),
        ]
    };
    for _ in statuses {
        bump(&stats.calls);
        bump(&stats.ok);
    }
    let records = log.take();
    if statuses != [FMI2_OK; 2] || !records.iter().all(|r| r.status == FMI2_OK) {
        return Err(format!(
            "the status getters returned {statuses:?}; log {records:?}"
        ));
    }
    if terminated != FMI2_TRUE || last != model.last_successful_time {
        return Err(format!(
            "fmi2Terminated = {terminated}, fmi2LastSuccessfulTime = {last}; expected true and {}",
            model.last_successful_time
        ));
    }
    // The state from before the failed step is kept, so it reads as finite values. (A
    // derived output such as an encoder reading or a state derivative of a huge state
    // may overflow; it must then be refused, never returned with fmi2OK.)
    for vr in reals {
        let var = &model.fmu.variables[vr as usize];
        let mut value = f64::NAN;
        // SAFETY: as above.
        let status = unsafe { (api.fmi2GetReal)(c, &vr, 1, &mut value) };
        bump(&stats.calls);
        let records = log.take();
        let refused_as_non_finite = status == FMI2_ERROR
            && !var.is_settable()
            && !STATE_NAMES.contains(&var.name.as_str())
            && records
                .iter()
                .any(|r| r.text().is_ok_and(|t| t.contains("not finite")));
        if refused_as_non_finite {
            bump(&stats.error);
            bump(&stats.non_finite_reads);
        } else if status == FMI2_OK && value.is_finite() {
            bump(&stats.ok);
        } else {
            return Err(format!(
                "fmi2GetReal({}) returned {} with {value}; log {records:?}",
                var.name,
                status_name(status)
            ));
        }
    }
    Ok(())
}

/// Whether a Model Exchange call has a NULL array or flag, which the C layer refuses
/// before the instance looks at the call.
fn null_pointer_first(op: &Op) -> bool {
    match op {
        Op::SetContinuousStates { x, null } => *null && !x.is_empty(),
        Op::GetStateVector { n, null, .. } => *null && *n > 0,
        Op::NewDiscreteStates { null } | Op::CompletedIntegratorStep { null } => *null,
        _ => false,
    }
}

/// Checks one call's status, values and log messages against the model (as it was
/// before the call).
fn check_call(
    model: &Model,
    call: &Call,
    expect: Expect,
    enabled: [bool; 5],
    observed: &Observed,
    records: &[LogRecord],
) -> Result<(), String> {
    let status = observed.status;
    if let Some(anomaly) = &observed.anomaly {
        return Err(anomaly.clone());
    }
    // Every message: a declared, switched-on category with its status, a safe format.
    for record in records {
        let Some(i) = CATEGORIES.iter().position(|c| *c == record.category) else {
            return Err(format!("undeclared log category {:?}", record.category));
        };
        if !enabled[i] {
            return Err(format!(
                "a message in the switched-off category {}",
                record.category
            ));
        }
        if record.status != [FMI2_OK, FMI2_WARNING, FMI2_DISCARD, FMI2_ERROR, FMI2_FATAL][i] {
            return Err(format!(
                "category {} with status {}",
                record.category, record.status
            ));
        }
        if record.instance_name != "random calls" {
            return Err(format!("instance name {:?}", record.instance_name));
        }
        let text = record.text()?;
        if text.contains("panic") {
            return Err(format!("a panic inside the FMU: {text}"));
        }
    }
    let errors: Vec<String> = records
        .iter()
        .filter(|r| r.status == FMI2_ERROR)
        .filter_map(|r| r.text().ok())
        .collect();
    let discards = records.iter().filter(|r| r.status == FMI2_DISCARD).count();
    if call.null_component {
        if status != FMI2_ERROR || !records.is_empty() {
            return Err("a NULL component must return fmi2Error and cannot log".to_string());
        }
        return Ok(());
    }
    let error_logged = |must_mention: Option<&str>| -> Result<(), String> {
        if !enabled[3] {
            return Ok(());
        }
        if errors.is_empty() {
            return Err("fmi2Error without a logged message".to_string());
        }
        if let Some(needle) = must_mention
            && !errors.iter().any(|e| e.contains(needle))
        {
            return Err(format!("the message does not say {needle:?}"));
        }
        Ok(())
    };
    let function = function_name(&call.op);
    match expect {
        Expect::Error { illegal } => {
            if status != FMI2_ERROR {
                return Err("expected fmi2Error".to_string());
            }
            let why = if illegal {
                Some("illegal call sequence")
            } else if is_model_exchange_function(function)
                && !model.model_exchange
                && !null_pointer_first(&call.op)
            {
                Some("this instance was created for Co-Simulation")
            } else {
                None
            };
            error_logged(why)?;
            if !illegal && errors.iter().any(|e| e.contains("illegal call sequence")) {
                return Err("a legal call was reported as an illegal call sequence".to_string());
            }
            return Ok(());
        }
        Expect::Ok | Expect::ReadOkOrNonFinite if status == FMI2_ERROR => {
            if expect == Expect::ReadOkOrNonFinite {
                // Only a non-finite value may make a legal, valid read fail.
                return error_logged(Some("not finite"));
            }
            return Err("expected fmi2OK".to_string());
        }
        Expect::Ok | Expect::ReadOkOrNonFinite if status != FMI2_OK => {
            return Err("expected fmi2OK".to_string());
        }
        Expect::StepOkOrDiscard if status == FMI2_DISCARD => {
            if enabled[2] && discards == 0 {
                return Err("fmi2Discard without a logged message".to_string());
            }
            if !records
                .iter()
                .filter(|r| r.status == FMI2_DISCARD)
                .all(|r| r.text().is_ok_and(|t| t.contains("non-finite")))
            {
                return Err(
                    "the discard message does not say the state became non-finite".to_string(),
                );
            }
            return Ok(());
        }
        Expect::StepOkOrDiscard if status != FMI2_OK => {
            return Err("expected fmi2OK or fmi2Discard".to_string());
        }
        _ => {}
    }
    // fmi2OK: nothing worse than OK was logged, and the values are right.
    if records.iter().any(|r| r.status != FMI2_OK) {
        return Err("fmi2OK with a warning or error logged".to_string());
    }
    let state_index = |vr: u32| {
        STATE_NAMES
            .iter()
            .position(|n| *n == model.fmu.variables[vr as usize].name)
    };
    match &call.op {
        Op::GetReal(vrs, _) | Op::GetInteger(vrs, _) | Op::GetBoolean(vrs, _) => {
            for (&vr, &value) in vrs.iter().zip(&observed.values) {
                if !value.is_finite() {
                    return Err(format!("vr {vr} read as {value} with fmi2OK"));
                }
                if let Some(expected) = model.values[vr as usize]
                    && value.to_bits() != expected.to_bits()
                    && value != expected
                {
                    return Err(format!("vr {vr} reads {value}, but {expected} was set"));
                }
                if matches!(call.op, Op::GetReal(..))
                    && let (Some(i), Some(x)) = (state_index(vr), model.x)
                    && value.to_bits() != x[i].to_bits()
                {
                    return Err(format!(
                        "state {} reads {value}, expected {}",
                        STATE_NAMES[i], x[i]
                    ));
                }
            }
        }
        Op::GetStatus { getter, .. } => {
            let value = observed.values[0];
            let expected = if *getter == StatusGetter::Real {
                model.last_successful_time
            } else if model.terminated {
                1.0
            } else {
                0.0
            };
            if value != expected {
                return Err(format!(
                    "the status getter returned {value}, expected {expected}"
                ));
            }
        }
        Op::SerializedFmuStateSize { .. } => {
            let size = observed.values[0];
            if !(30.0..=4096.0).contains(&size) {
                return Err(format!("a serialized state of {size} bytes"));
            }
        }
        Op::GetDirectionalDerivative {
            unknowns, knowns, ..
        } => {
            for (&unknown, &value) in unknowns.iter().zip(&observed.values) {
                if !value.is_finite() {
                    return Err(format!("a directional derivative of {value} with fmi2OK"));
                }
                if let Some(expected) = model.exact_derivative(unknown, knowns)
                    && value != expected
                {
                    return Err(format!(
                        "the directional derivative of {} is {value}, expected {expected}",
                        model.fmu.variables[unknown as usize].name
                    ));
                }
            }
        }
        Op::GetStateVector { which, .. } => {
            let v = &observed.values;
            if v.iter().any(|x| !x.is_finite()) {
                return Err(format!("{v:?} returned with fmi2OK"));
            }
            match (which, model.x) {
                (StateVector::Nominals, _) if v.iter().any(|&n| n != 1.0) => {
                    return Err(format!("nominals {v:?}, declared 1"));
                }
                (StateVector::States, Some(x)) if v.as_slice() != x.as_slice() => {
                    return Err(format!("the continuous states are {v:?}, expected {x:?}"));
                }
                (StateVector::Derivatives, Some(x)) if v[0] != x[1] || v[2] != x[3] => {
                    return Err(format!(
                        "the derivatives {v:?} do not start with theta_dot and z_dot of {x:?}"
                    ));
                }
                _ => {}
            }
        }
        Op::NewDiscreteStates { .. } | Op::CompletedIntegratorStep { .. }
            if observed.values.iter().any(|&flag| flag != 0.0) =>
        {
            return Err(format!(
                "{function} raised a flag ({:?}), but the model has no events",
                observed.values
            ));
        }
        _ => {}
    }
    Ok(())
}

fn run_property(model_identifier: &str) {
    let fmu = Fmu::unpack(model_identifier);
    let api = fmu.load();
    let stats = Stats::default();
    let defaults = Config::default();
    let config = Config {
        cases: CASES,
        failure_persistence: None,
        rng_seed: match defaults.rng_seed {
            RngSeed::Random => RngSeed::Fixed(SEED),
            chosen => chosen,
        },
        ..defaults
    };
    let seed = config.rng_seed;
    let mut runner = TestRunner::new(config);
    let result = runner.run(&case(&fmu.variables, model_identifier), |case| {
        run_case(&api, &fmu, &case, &stats)
    });
    let reached = stats.reached.get();
    let summary = format!(
        "{model_identifier}: {} random call sequences (seed {seed}; {} Model Exchange, {} Model Exchange instantiations refused), {} FMI calls: {} fmi2OK, {} fmi2Error ({} illegal in their state, {} reads of a non-finite value), {} fmi2Discard; {} steps taken; {} FMU-state calls ({} states restored, {} serialized, {} deserialized, {} bad byte vectors or arguments refused); {} Model Exchange calls ({} fmi2OK); {} directional-derivative calls ({} fmi2OK); sequences reaching Instantiated {}, InitializationMode {}, EventMode {}, ContinuousTimeMode {}, StepComplete {}, StepFailed {}, Terminated {}",
        stats.sequences.get(),
        stats.me_sequences.get(),
        stats.me_refused.get(),
        stats.calls.get(),
        stats.ok.get(),
        stats.error.get(),
        stats.illegal.get(),
        stats.non_finite_reads.get(),
        stats.discard.get(),
        stats.steps.get(),
        stats.state_calls.get(),
        stats.restores.get(),
        stats.serialized.get(),
        stats.deserialized.get(),
        stats.bad_bytes.get(),
        stats.me_calls.get(),
        stats.me_ok.get(),
        stats.derivative_calls.get(),
        stats.derivative_ok.get(),
        reached[0],
        reached[1],
        reached[2],
        reached[3],
        reached[4],
        reached[5],
        reached[6],
    );
    // Written to the real stderr, past the test harness's capture, so that the counts
    // appear in every `cargo test` run.
    {
        use std::io::Write;
        let _ = writeln!(std::io::stderr(), "{summary}");
    }
    if let Err(failure) = result {
        panic!("{failure}\n{summary}");
    }
    api.unload().expect("dlclose");
}

#[test]
fn random_call_sequences_on_the_plant() {
    run_property(PLANT);
}

#[test]
fn random_call_sequences_on_the_controller() {
    run_property(CONTROLLER);
}

//! Random FMI 3.0 call sequences, with random and often invalid arguments, through the
//! C ABI of both FMI 3.0 builds, checked against a model of the FMI 3.0 state machine
//! (FMI 3.0, sections 3.2 and 4.2): Co-Simulation for both FMUs and, in part of the
//! plant's sequences, Model Exchange (the controller must refuse Model Exchange).
//!
//! Every call is checked:
//!
//! - nothing crashes (the test process survives every call);
//! - a call that is illegal in the model's current state returns `fmi3Error` and logs a
//!   message naming the FMI 3.0 function; so does a legal call with an invalid argument,
//!   and it changes nothing (values read back are still the ones set before);
//! - a legal call with valid arguments returns `fmi3OK`; a plant `fmi3DoStep` may
//!   instead return `fmi3Discard` when the state stops being finite, and then it says
//!   `terminateSimulation = true` with `lastSuccessfulTime` at the step's start, and
//!   only `fmi3Terminate`, the getters and the FMU-state functions remain;
//! - `time` reads back the instance's time, inputs read back what was set, and no read
//!   returns `fmi3OK` with a non-finite value;
//! - `fmi3GetFMUState`/`fmi3SetFMUState` restore the state machine and the values;
//! - every message is in a declared category and carries that category's status.
//!
//! The FMI 3.0 types are declared here from `fmi3FunctionTypes.h`, not taken from the
//! workspace's `fmi3` crate, for the reason `src/lib.rs` gives for FMI 2.0. The cases
//! come from a fixed seed; set `PROPTEST_RNG_SEED` to explore others.
#![allow(non_camel_case_types)]

use fmu_tests::{CONTROLLER, PLANT, PLATFORM, attribute, element, elements, fmi3_fmu_path};
use libloading::Library;
use proptest::prelude::*;
use proptest::sample::select;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char, c_void};
use std::path::{Path, PathBuf};
use std::ptr::null_mut;

type Instance = *mut c_void;
type Status = i32;
type Vr = u32;
type LogMessage = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);

const OK: Status = 0;
const DISCARD: Status = 2;
const ERROR: Status = 3;

const CASES: u32 = 384;
const MAX_CALLS: usize = 40;
/// The default seed ("FMI3" and "An&C" in ASCII).
const SEED: u64 = 0x464d_4933_416e_2643;
const CATEGORIES: [(&str, Status); 5] = [
    ("logCalls", OK),
    ("logStatusWarning", 1),
    ("logStatusDiscard", DISCARD),
    ("logStatusError", ERROR),
    ("logStatusFatal", 4),
];

/// The functions the sequences call, bound by their FMI 3.0 signatures.
struct Api {
    _library: Library,
    instantiate_cs: unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        bool,
        bool,
        *const Vr,
        usize,
        *mut c_void,
        Option<LogMessage>,
        *const c_void,
    ) -> Instance,
    instantiate_me: unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        *mut c_void,
        Option<LogMessage>,
    ) -> Instance,
    free: unsafe extern "C" fn(Instance),
    enter_init: unsafe extern "C" fn(Instance, bool, f64, f64, bool, f64) -> Status,
    exit_init: unsafe extern "C" fn(Instance) -> Status,
    terminate: unsafe extern "C" fn(Instance) -> Status,
    reset: unsafe extern "C" fn(Instance) -> Status,
    get_f64: unsafe extern "C" fn(Instance, *const Vr, usize, *mut f64, usize) -> Status,
    set_f64: unsafe extern "C" fn(Instance, *const Vr, usize, *const f64, usize) -> Status,
    get_i8: unsafe extern "C" fn(Instance, *const Vr, usize, *mut i8, usize) -> Status,
    do_step: unsafe extern "C" fn(
        Instance,
        f64,
        f64,
        bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut f64,
    ) -> Status,
    enter_step_mode: unsafe extern "C" fn(Instance) -> Status,
    enter_event_mode: unsafe extern "C" fn(Instance) -> Status,
    update_discrete_states: unsafe extern "C" fn(
        Instance,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut f64,
    ) -> Status,
    enter_continuous_time_mode: unsafe extern "C" fn(Instance) -> Status,
    set_time: unsafe extern "C" fn(Instance, f64) -> Status,
    set_states: unsafe extern "C" fn(Instance, *const f64, usize) -> Status,
    get_derivatives: unsafe extern "C" fn(Instance, *mut f64, usize) -> Status,
    completed_integrator_step: unsafe extern "C" fn(Instance, bool, *mut bool, *mut bool) -> Status,
    get_number_of_states: unsafe extern "C" fn(Instance, *mut usize) -> Status,
    get_state: unsafe extern "C" fn(Instance, *mut *mut c_void) -> Status,
    set_state: unsafe extern "C" fn(Instance, *mut c_void) -> Status,
    free_state: unsafe extern "C" fn(Instance, *mut *mut c_void) -> Status,
    enter_configuration_mode: unsafe extern "C" fn(Instance) -> Status,
}

impl Api {
    fn load(path: &Path) -> Api {
        // SAFETY: loading the FMU binary runs no initializers with preconditions.
        let library = unsafe { Library::new(path) }.unwrap_or_else(|e| panic!("{e}"));
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the symbol has the FMI 3.0 signature of the field it is bound to.
                *unsafe { library.get(concat!($name, "\0").as_bytes()) }
                    .unwrap_or_else(|e| panic!("{}: {e}", $name))
            };
        }
        Api {
            instantiate_cs: sym!("fmi3InstantiateCoSimulation"),
            instantiate_me: sym!("fmi3InstantiateModelExchange"),
            free: sym!("fmi3FreeInstance"),
            enter_init: sym!("fmi3EnterInitializationMode"),
            exit_init: sym!("fmi3ExitInitializationMode"),
            terminate: sym!("fmi3Terminate"),
            reset: sym!("fmi3Reset"),
            get_f64: sym!("fmi3GetFloat64"),
            set_f64: sym!("fmi3SetFloat64"),
            get_i8: sym!("fmi3GetInt8"),
            do_step: sym!("fmi3DoStep"),
            enter_step_mode: sym!("fmi3EnterStepMode"),
            enter_event_mode: sym!("fmi3EnterEventMode"),
            update_discrete_states: sym!("fmi3UpdateDiscreteStates"),
            enter_continuous_time_mode: sym!("fmi3EnterContinuousTimeMode"),
            set_time: sym!("fmi3SetTime"),
            set_states: sym!("fmi3SetContinuousStates"),
            get_derivatives: sym!("fmi3GetContinuousStateDerivatives"),
            completed_integrator_step: sym!("fmi3CompletedIntegratorStep"),
            get_number_of_states: sym!("fmi3GetNumberOfContinuousStates"),
            get_state: sym!("fmi3GetFMUState"),
            set_state: sym!("fmi3SetFMUState"),
            free_state: sym!("fmi3FreeFMUState"),
            enter_configuration_mode: sym!("fmi3EnterConfigurationMode"),
            _library: library,
        }
    }
}

/// An unpacked FMI 3.0 archive: its token, its variables by name, its binary.
struct Fmu {
    _dir: tempfile::TempDir,
    token: String,
    library: PathBuf,
    variables: Vec<(String, Vr, String, String)>,
    model_exchange: bool,
}

impl Fmu {
    fn unpack(model_identifier: &str) -> Fmu {
        let path = fmi3_fmu_path(model_identifier);
        let file = std::fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut archive = zip::ZipArchive::new(file).expect("a zip archive");
        let dir = tempfile::tempdir().expect("a temporary directory");
        let mut read = |name: &str| {
            let mut member = archive
                .by_name(name)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut member, &mut bytes).expect("readable member");
            bytes
        };
        let xml = String::from_utf8(read("modelDescription.xml")).expect("UTF-8");
        let library = dir
            .path()
            .join(format!("{model_identifier}.{}", PLATFORM.library_extension));
        std::fs::write(&library, read(&PLATFORM.fmi3_binary(model_identifier)))
            .expect("writable temporary directory");
        let root = element(&xml, "fmiModelDescription").expect("a root element");
        let token = attribute(root, "instantiationToken").expect("an instantiationToken");
        let mut variables = Vec::new();
        for ty in ["Float64", "Int32", "Boolean"] {
            for tag in elements(&xml, ty) {
                variables.push((
                    attribute(tag, "name").expect("a name"),
                    attribute(tag, "valueReference")
                        .and_then(|v| v.parse().ok())
                        .expect("a valueReference"),
                    ty.to_string(),
                    attribute(tag, "causality").unwrap_or_else(|| "local".to_string()),
                ));
            }
        }
        Fmu {
            _dir: dir,
            token,
            library,
            variables,
            model_exchange: element(&xml, "ModelExchange").is_some(),
        }
    }

    fn vr(&self, name: &str) -> Vr {
        self.variables
            .iter()
            .find(|v| v.0 == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .1
    }
}

// -----------------------------------------------------------------------------------------
// Operations and the state model
// -----------------------------------------------------------------------------------------

#[derive(Debug, Clone)]
enum Op {
    EnterInit { start: f64, stop: Option<f64> },
    ExitInit,
    Terminate,
    Reset,
    GetFloat64 { vr: Vr },
    GetInt8 { vr: Vr },
    SetInput { value: f64 },
    SetParameter { vr: Vr, value: f64 },
    SetOutput { vr: Vr },
    DoStep { h: f64, offset: f64 },
    EnterStepMode,
    EnterEventMode,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    SetTime { t: f64 },
    SetStates { x: [f64; 4] },
    GetDerivatives,
    CompletedIntegratorStep,
    GetNumberOfStates,
    SaveAndRestore,
    EnterConfigurationMode,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(usize)]
enum State {
    Instantiated,
    Init,
    Event,
    Continuous,
    Step,
    /// Step Mode after a step that requested termination.
    StepTerminating,
    Terminated,
}

#[derive(Debug, Clone)]
struct Case {
    model_exchange: bool,
    ops: Vec<Op>,
}

fn value() -> BoxedStrategy<f64> {
    prop_oneof![
        6 => -2.0..2.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e300),
    ]
    .boxed()
}

fn op(fmu: &Fmu) -> BoxedStrategy<Op> {
    let readable: Vec<Vr> = fmu.variables.iter().map(|v| v.1).chain([9999]).collect();
    // Parameters any value in [0, 1) suits: the plant's initial conditions, the
    // controller's gains (others, like the sample period, constrain later calls).
    let parameters: Vec<Vr> = fmu
        .variables
        .iter()
        .filter(|v| {
            v.3 == "parameter"
                && v.2 == "Float64"
                && (v.0.ends_with('0') || v.0.starts_with("kp") || v.0 == "gain_scale")
        })
        .map(|v| v.1)
        .collect();
    let outputs: Vec<Vr> = fmu
        .variables
        .iter()
        .filter(|v| v.3 == "output" && v.2 == "Float64")
        .map(|v| v.1)
        .collect();
    prop_oneof![
        6 => (prop_oneof![Just(0.0), -1.0..1.0f64, Just(f64::NAN)], prop::option::of(prop_oneof![Just(100.0), Just(-5.0)]))
            .prop_map(|(start, stop)| Op::EnterInit { start, stop }),
        6 => Just(Op::ExitInit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        4 => select(readable.clone()).prop_map(|vr| Op::GetFloat64 { vr }),
        1 => select(readable).prop_map(|vr| Op::GetInt8 { vr }),
        3 => value().prop_map(|value| Op::SetInput { value }),
        2 => (select(parameters), 0.0..1.0f64).prop_map(|(vr, value)| Op::SetParameter { vr, value }),
        1 => select(outputs).prop_map(|vr| Op::SetOutput { vr }),
        6 => (prop_oneof![8 => Just(0.02), 1 => Just(-0.02), 1 => Just(f64::NAN)], prop_oneof![8 => Just(0.0), 1 => Just(0.5)])
            .prop_map(|(h, offset)| Op::DoStep { h, offset }),
        1 => Just(Op::EnterStepMode),
        2 => Just(Op::EnterEventMode),
        2 => Just(Op::UpdateDiscreteStates),
        2 => Just(Op::EnterContinuousTimeMode),
        2 => prop_oneof![0.0..1.0f64, Just(f64::NAN)].prop_map(|t| Op::SetTime { t }),
        2 => [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64].prop_map(|x| Op::SetStates { x }),
        2 => Just(Op::GetDerivatives),
        1 => Just(Op::CompletedIntegratorStep),
        1 => Just(Op::GetNumberOfStates),
        2 => Just(Op::SaveAndRestore),
        1 => Just(Op::EnterConfigurationMode),
    ]
    .boxed()
}

fn case(fmu: &Fmu) -> impl Strategy<Value = Case> + use<> {
    let model_exchange = if fmu.model_exchange {
        prop_oneof![2 => Just(false), 1 => Just(true)].boxed()
    } else {
        Just(false).boxed()
    };
    (model_exchange, prop::collection::vec(op(fmu), 1..MAX_CALLS)).prop_map(
        |(model_exchange, ops)| Case {
            model_exchange,
            ops,
        },
    )
}

// -----------------------------------------------------------------------------------------
// Running a case
// -----------------------------------------------------------------------------------------

thread_local! {
    static LOG: RefCell<Vec<(Status, String, String)>> = const { RefCell::new(Vec::new()) };
    /// Calls by returned status (OK, Discard, Error), and calls made in each state.
    static COUNTS: RefCell<([u64; 3], [u64; 7])> = const { RefCell::new(([0; 3], [0; 7])) };
}

fn count(status: Status, state: State) {
    COUNTS.with(|c| {
        let mut c = c.borrow_mut();
        let slot = match status {
            OK => 0,
            DISCARD => 1,
            _ => 2,
        };
        c.0[slot] += 1;
        c.1[state as usize] += 1;
    });
}

unsafe extern "C" fn log_message(
    _env: *mut c_void,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the FMU passes NUL-terminated strings valid for the call.
    let text = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    LOG.with(|log| {
        log.borrow_mut()
            .push((status, text(category), text(message)))
    });
}

fn take_log() -> Vec<(Status, String, String)> {
    LOG.with(|log| std::mem::take(&mut *log.borrow_mut()))
}

/// What the model tracks of one instance.
struct Tracked {
    state: State,
    time: f64,
    input: f64,
    stop: Option<f64>,
}

fn legal(op: &Op, state: State, me: bool) -> bool {
    use State::*;
    let readable = matches!(
        state,
        Init | Event | Continuous | Step | StepTerminating | Terminated
    );
    match op {
        Op::EnterInit { .. } => state == Instantiated,
        Op::ExitInit => state == Init,
        Op::Terminate => matches!(state, Event | Continuous | Step | StepTerminating),
        Op::Reset | Op::SaveAndRestore => true,
        Op::GetFloat64 { .. } | Op::GetInt8 { .. } => readable,
        Op::SetInput { .. } => matches!(state, Instantiated | Init | Event | Continuous | Step),
        Op::SetParameter { .. } => matches!(state, Instantiated | Init),
        Op::SetOutput { .. } | Op::EnterStepMode | Op::EnterConfigurationMode => false,
        Op::DoStep { .. } => !me && state == Step,
        Op::EnterEventMode => me && matches!(state, Event | Continuous),
        Op::UpdateDiscreteStates | Op::EnterContinuousTimeMode => me && state == Event,
        Op::SetTime { .. } => me && matches!(state, Event | Continuous),
        Op::SetStates { .. } | Op::CompletedIntegratorStep => me && state == Continuous,
        Op::GetDerivatives => me && matches!(state, Init | Event | Continuous | Terminated),
        Op::GetNumberOfStates => me,
    }
}

fn run_case(api: &Api, fmu: &Fmu, case: &Case) -> Result<(), TestCaseError> {
    take_log();
    let name = CString::new("sequence").expect("no NUL");
    let token = CString::new(fmu.token.clone()).expect("no NUL");
    // SAFETY: valid strings, a logger that outlives the instance.
    let instance = unsafe {
        if case.model_exchange {
            (api.instantiate_me)(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                null_mut(),
                Some(log_message),
            )
        } else {
            (api.instantiate_cs)(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                null_mut(),
                Some(log_message),
                std::ptr::null(),
            )
        }
    };
    prop_assert!(
        !instance.is_null(),
        "instantiation failed: {:?}",
        take_log()
    );
    let input_vr = fmu
        .variables
        .iter()
        .find(|v| v.3 == "input" && v.2 == "Float64")
        .map(|v| v.1)
        .expect("a Float64 input");
    let time_vr = fmu.vr("time");
    let mut t = Tracked {
        state: State::Instantiated,
        time: 0.0,
        input: 0.0,
        stop: None,
    };
    let result = (|| {
        for op in &case.ops {
            check_call(
                api,
                fmu,
                instance,
                op,
                case.model_exchange,
                &mut t,
                input_vr,
                time_vr,
            )?;
        }
        Ok(())
    })();
    // SAFETY: the instance is live and freed once.
    unsafe { (api.free)(instance) };
    result
}

#[allow(clippy::too_many_arguments)]
fn check_call(
    api: &Api,
    fmu: &Fmu,
    c: Instance,
    op: &Op,
    me: bool,
    t: &mut Tracked,
    input_vr: Vr,
    time_vr: Vr,
) -> Result<(), TestCaseError> {
    let was_legal = legal(op, t.state, me);
    let mut valid = true;
    let mut discarded = None;
    // SAFETY: every pointer passed is valid for the call; `c` is live.
    let status = unsafe {
        match op {
            Op::EnterInit { start, stop } => {
                valid = start.is_finite() && stop.is_none_or(|s| s >= *start);
                (api.enter_init)(c, false, 0.0, *start, stop.is_some(), stop.unwrap_or(0.0))
            }
            Op::ExitInit => (api.exit_init)(c),
            Op::Terminate => (api.terminate)(c),
            Op::Reset => (api.reset)(c),
            Op::GetFloat64 { vr } => {
                valid = fmu.variables.iter().any(|v| v.1 == *vr && v.2 == "Float64");
                let mut out = f64::NAN;
                let status = (api.get_f64)(c, vr, 1, &mut out, 1);
                if status == OK {
                    prop_assert!(
                        out.is_finite(),
                        "fmi3GetFloat64({vr}) returned OK with {out}"
                    );
                    if *vr == time_vr {
                        prop_assert!(
                            (out - t.time).abs() <= 1e-9 * t.time.abs().max(1.0),
                            "time is {out}, expected {}",
                            t.time
                        );
                    }
                    if *vr == input_vr {
                        prop_assert_eq!(out, t.input);
                    }
                } else if was_legal && valid && status == ERROR {
                    // A legal read of a valid Float64 fails only for a non-finite value.
                    let log = take_log();
                    prop_assert!(
                        log.iter().any(|m| m.2.contains("not finite")),
                        "unexpected read error: {log:?}"
                    );
                    return Ok(());
                }
                status
            }
            Op::GetInt8 { vr } => {
                valid = false;
                let mut out = 0i8;
                (api.get_i8)(c, vr, 1, &mut out, 1)
            }
            Op::SetInput { value } => {
                valid = value.is_finite();
                let status = (api.set_f64)(c, &input_vr, 1, value, 1);
                if status == OK {
                    t.input = *value;
                }
                status
            }
            Op::SetParameter { vr, value } => (api.set_f64)(c, vr, 1, value, 1),
            Op::SetOutput { vr } => (api.set_f64)(c, vr, 1, &0.0, 1),
            Op::DoStep { h, offset } => {
                valid = *h > 0.0 && *offset == 0.0 && t.stop.is_none_or(|s| t.time + h <= s + 1e-9);
                let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
                let status = (api.do_step)(
                    c,
                    t.time + offset,
                    *h,
                    false,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut last,
                );
                if status == OK || status == DISCARD {
                    prop_assert!(!event && !early, "eventHandlingNeeded/earlyReturn set");
                    prop_assert_eq!(terminate, status == DISCARD);
                    let expected_last = if status == OK { t.time + h } else { t.time };
                    prop_assert!(
                        (last - expected_last).abs() < 1e-9,
                        "lastSuccessfulTime {last}, expected {expected_last}"
                    );
                    discarded = Some(status == DISCARD);
                }
                status
            }
            Op::EnterStepMode => (api.enter_step_mode)(c),
            Op::EnterEventMode => (api.enter_event_mode)(c),
            Op::UpdateDiscreteStates => {
                let mut flags = [true; 5];
                let mut next = f64::NAN;
                let [a, b, d, e, f] = &mut flags;
                let status = (api.update_discrete_states)(c, a, b, d, e, f, &mut next);
                if status == OK {
                    prop_assert_eq!(flags, [false; 5]);
                }
                status
            }
            Op::EnterContinuousTimeMode => (api.enter_continuous_time_mode)(c),
            Op::SetTime { t: time } => {
                valid = time.is_finite();
                let status = (api.set_time)(c, *time);
                if status == OK {
                    t.time = *time;
                }
                status
            }
            Op::SetStates { x } => (api.set_states)(c, x.as_ptr(), 4),
            Op::GetDerivatives => {
                let mut dx = [f64::NAN; 4];
                let status = (api.get_derivatives)(c, dx.as_mut_ptr(), 4);
                if status == OK {
                    prop_assert!(dx.iter().all(|v| v.is_finite()), "{dx:?}");
                } else if was_legal && status == ERROR {
                    let log = take_log();
                    prop_assert!(log.iter().any(|m| m.2.contains("not finite")), "{log:?}");
                    return Ok(());
                }
                status
            }
            Op::CompletedIntegratorStep => {
                let (mut event, mut terminate) = (true, true);
                let status = (api.completed_integrator_step)(c, true, &mut event, &mut terminate);
                if status == OK {
                    prop_assert!(!event && !terminate);
                }
                status
            }
            Op::GetNumberOfStates => {
                let mut n = 99;
                let status = (api.get_number_of_states)(c, &mut n);
                if status == OK {
                    prop_assert_eq!(n, 4);
                }
                status
            }
            Op::SaveAndRestore => {
                let mut state = null_mut();
                prop_assert_eq!((api.get_state)(c, &mut state), OK, "{:?}", take_log());
                // Change something, then restore: the input comes back.
                let before = t.input;
                let _ = (api.set_f64)(c, &input_vr, 1, &(before + 1.0), 1);
                prop_assert_eq!((api.set_state)(c, state), OK, "{:?}", take_log());
                let mut out = f64::NAN;
                let readable = !matches!(t.state, State::Instantiated);
                if readable {
                    prop_assert_eq!((api.get_f64)(c, &input_vr, 1, &mut out, 1), OK);
                    prop_assert_eq!(out, before);
                }
                prop_assert_eq!((api.free_state)(c, &mut state), OK);
                prop_assert!(state.is_null());
                take_log();
                return Ok(());
            }
            Op::EnterConfigurationMode => (api.enter_configuration_mode)(c),
        }
    };
    count(status, t.state);
    let log = take_log();
    for (status, category, message) in &log {
        let declared = CATEGORIES.iter().find(|(name, _)| name == category);
        prop_assert!(
            declared.is_some(),
            "undeclared category {category}: {message}"
        );
        prop_assert_eq!(declared.map(|d| d.1), Some(*status), "{}", message);
    }
    if !was_legal || !valid {
        prop_assert_eq!(
            status,
            ERROR,
            "{:?} in state {:?} (legal {}, valid {}) returned {}",
            op,
            t.state,
            was_legal,
            valid,
            status
        );
        prop_assert!(
            log.iter().any(|m| m.0 == ERROR && m.2.starts_with("fmi3")),
            "{op:?}: no error message naming the FMI 3.0 function: {log:?}"
        );
        let fixed_parameter_late = matches!(op, Op::SetParameter { .. })
            && matches!(t.state, State::Event | State::Continuous | State::Step);
        if fixed_parameter_late {
            prop_assert!(
                log.iter().any(|m| m.2.contains("fixed parameter")),
                "{log:?}"
            );
        } else if !was_legal
            && !matches!(
                op,
                Op::EnterStepMode
                    | Op::EnterConfigurationMode
                    | Op::GetNumberOfStates
                    | Op::EnterEventMode
                    | Op::SetOutput { .. }
            )
        {
            prop_assert!(
                log.iter().any(|m| m.2.contains("illegal call sequence")
                    || m.2.contains("Model Exchange")
                    || m.2.contains("Co-Simulation")),
                "{op:?} in {:?}: {log:?}",
                t.state
            );
        }
        return Ok(());
    }
    match discarded {
        Some(true) => {
            prop_assert_eq!(status, DISCARD);
            t.state = State::StepTerminating;
            return Ok(());
        }
        Some(false) => {
            t.time += match op {
                Op::DoStep { h, .. } => *h,
                _ => 0.0,
            }
        }
        None => {}
    }
    prop_assert_eq!(status, OK, "{:?} in state {:?}: {:?}", op, t.state, log);
    t.state = match op {
        Op::EnterInit { start, stop } => {
            t.time = *start;
            t.stop = *stop;
            State::Init
        }
        Op::ExitInit if me => State::Event,
        Op::ExitInit => State::Step,
        Op::Terminate => State::Terminated,
        Op::Reset => {
            t.time = 0.0;
            t.input = 0.0;
            t.stop = None;
            State::Instantiated
        }
        Op::EnterEventMode => State::Event,
        Op::EnterContinuousTimeMode => State::Continuous,
        _ => t.state,
    };
    Ok(())
}

fn run_property(model_identifier: &str) {
    let fmu = Fmu::unpack(model_identifier);
    let api = Api::load(&fmu.library);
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
    COUNTS.with(|c| *c.borrow_mut() = ([0; 3], [0; 7]));
    let result = runner.run(&case(&fmu), |case| run_case(&api, &fmu, &case));
    let (statuses, states) = COUNTS.with(|c| *c.borrow());
    let summary = format!(
        "{model_identifier} (FMI 3.0): {CASES} random call sequences (seed {seed}): {} fmi3OK, {} fmi3Discard, {} fmi3Error; calls made in Instantiated {}, InitializationMode {}, EventMode {}, ContinuousTimeMode {}, StepMode {}, StepMode after a terminating step {}, Terminated {}",
        statuses[0],
        statuses[1],
        statuses[2],
        states[0],
        states[1],
        states[2],
        states[3],
        states[4],
        states[5],
        states[6]
    );
    {
        use std::io::Write;
        let _ = writeln!(std::io::stderr(), "{summary}");
    }
    if let Err(failure) = result {
        panic!("{model_identifier}: {failure}\n{summary}");
    }
    // The sequences must reach every state the FMU can be in, or they test little.
    let reachable: &[State] = if fmu.model_exchange {
        &[
            State::Init,
            State::Event,
            State::Continuous,
            State::Step,
            State::StepTerminating,
            State::Terminated,
        ]
    } else {
        &[State::Init, State::Step, State::Terminated]
    };
    for &state in reachable {
        assert!(
            states[state as usize] > 0,
            "no call was made in {state:?}: {summary}"
        );
    }
    assert!(statuses[0] > 0 && statuses[2] > 0, "{summary}");
}

#[test]
fn random_fmi3_call_sequences_on_the_plant() {
    run_property(PLANT);
}

#[test]
fn random_fmi3_call_sequences_on_the_controller() {
    run_property(CONTROLLER);
}

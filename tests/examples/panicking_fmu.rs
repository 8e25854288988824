//! A test-only FMU whose step panics on purpose, to test that a Rust panic inside an
//! FMU built with the workspace's export layer is caught at the C boundary: by
//! `tests/panics.rs`, on Linux and, cross-compiled, on Windows under Wine. No shipped FMU
//! can be made to panic from outside (that would be a bug), so this one exists.
//!
//! It is one library with both standards' exports (an FMU binary proper carries one), so
//! that one fixture serves the FMI 2.0 and FMI 3.0 tests; it is never packaged.
//!
//! The model: `x` (output) counts the completed steps; a step from `t >= panic_at`
//! (parameter, 0.05 s by default) panics with the message `the fixture panics at t = …`.

use fmu_export::{FmuModel, StepError};
use model_description::*;

/// The fixture's state.
pub struct Panicking {
    x: f64,
    panic_at: f64,
}

static VARIABLES: &[ScalarVariable<Panicking>] = &[
    ScalarVariable {
        name: "panic_at",
        description: "the time from which a step panics",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        kind: Kind::Real(RealVar::settable(
            Some("s"),
            0.05,
            |m| m.panic_at,
            |m, v| m.panic_at = v,
        )),
        depends_on: &[],
        initial_depends_on: &[],
    },
    ScalarVariable {
        name: "x",
        description: "the number of completed steps",
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: None,
        kind: Kind::Real(RealVar::output(None, |m| m.x)),
        depends_on: &[],
        initial_depends_on: &[],
    },
];

static INFO: ModelInfo = ModelInfo {
    model_name: "Panicking",
    model_identifier: "panicking_fmu",
    description: "a test fixture whose step panics",
    author: "",
    version: "1.0",
    generation_tool: "fmu-export",
    co_simulation: Some(CoSimulationCaps {
        can_handle_variable_communication_step_size: true,
        can_get_and_set_fmu_state: false,
        can_serialize_fmu_state: false,
        provides_directional_derivative: false,
    }),
    model_exchange: None,
    log_categories: fmu_export::LOG_CATEGORIES,
    default_experiment: None,
    equations_html: "<p>x counts the steps; a step from t = panic_at on panics.</p>",
};

impl FmuModel for Panicking {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [ScalarVariable<Self>] {
        VARIABLES
    }

    fn new() -> Self {
        Panicking {
            x: 0.0,
            panic_at: 0.0,
        }
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        Ok(())
    }

    fn do_step(&mut self, t: f64, _h: f64) -> Result<(), StepError> {
        if t >= self.panic_at {
            panic!("the fixture panics at t = {t}");
        }
        self.x += 1.0;
        Ok(())
    }
}

fmu_export::export_fmi2!(Panicking);
fmu_export::export_fmi3!(Panicking);

/// The GUID (and FMI 3.0 instantiation token) the fixture expects, for the tests.
#[unsafe(no_mangle)]
pub extern "C" fn panicking_fmu_guid() -> *const std::ffi::c_char {
    static GUID: std::sync::OnceLock<std::ffi::CString> = std::sync::OnceLock::new();
    GUID.get_or_init(|| {
        std::ffi::CString::new(fmu_export::model_guid::<Panicking>()).expect("no NUL")
    })
    .as_ptr()
}

//! The variable table of a model, and everything generated from it for FMI 2.0 and
//! FMI 3.0.
//!
//! A model is described once, in Rust, by a [`ModelInfo`] and a slice of
//! [`ScalarVariable`]s. That table is the single source for
//!
//! - the value references (a variable's value reference is its index in the table),
//! - the get/set dispatch of the FMI export layer (each row carries typed accessors),
//! - `modelDescription.xml` ([`model_description_xml_fmi2`]),
//! - the GUID ([`guid`], a UUID v5 of the model name and the table), and
//! - the generated HTML documentation ([`documentation_html`]).
//!
//! The accessors make the table generic over the model type `M`; the generators only
//! read the declarative part of each row.
//!
//! ```
//! use model_description::*;
//!
//! struct Tank { level: f64, inflow: f64 }
//!
//! static VARIABLES: &[ScalarVariable<Tank>] = &[
//!     ScalarVariable {
//!         name: "inflow",
//!         description: "volume flow into the tank",
//!         causality: Causality::Input,
//!         variability: Variability::Continuous,
//!         initial: None,
//!         kind: Kind::Real(RealVar {
//!             unit: Some("m3/s"),
//!             start: Some(0.0),
//!             min: None,
//!             max: None,
//!             nominal: None,
//!             derivative_of: None,
//!             get: |t| t.inflow,
//!             set: Some(|t, v| t.inflow = v),
//!         }),
//!         depends_on: &[],
//!         initial_depends_on: &[],
//!     },
//!     ScalarVariable {
//!         name: "level",
//!         description: "liquid level",
//!         causality: Causality::Output,
//!         variability: Variability::Continuous,
//!         initial: None,
//!         kind: Kind::Real(RealVar::output(Some("m"), |t| t.level)),
//!         depends_on: &[],
//!         initial_depends_on: &[],
//!     },
//! ];
//!
//! let tank = Tank { level: 1.5, inflow: 0.0 };
//! let Kind::Real(level) = &VARIABLES[1].kind else { unreachable!() };
//! assert_eq!((level.get)(&tank), 1.5);
//! ```

mod docs;
mod guid;
mod units;
mod xml;

pub use docs::documentation_html;
pub use guid::guid;
pub use units::{BaseUnit, UnitDefinition, unit_definition};
pub use xml::{TIME_NAME, XmlError, model_description_xml_fmi2, model_description_xml_fmi3};

/// The schema vocabulary (causality, variability, initial, types) and its rules are
/// the shared FMI 2.0 vocabulary's, which the importer's XML reader uses too.
/// `initial: None` in a table row means "not written", which the standard resolves
/// to its default for the causality/variability pair ([`Initial::default_for`]).
pub use fmi2::schema::{Causality, Initial, VarType, Variability};

/// A Real variable: its declared attributes and its accessors on the model `M`.
pub struct RealVar<M> {
    /// Unit name; it must have an entry in [`unit_definition`].
    pub unit: Option<&'static str>,
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub nominal: Option<f64>,
    /// Name of the state this variable is the time derivative of (Model Exchange).
    pub derivative_of: Option<&'static str>,
    pub get: fn(&M) -> f64,
    /// `None` for variables the importer may not set (outputs, locals).
    pub set: Option<fn(&mut M, f64)>,
}

impl<M> RealVar<M> {
    /// A read-only Real with no start value, as used for calculated outputs.
    pub const fn output(unit: Option<&'static str>, get: fn(&M) -> f64) -> Self {
        RealVar {
            unit,
            start: None,
            min: None,
            max: None,
            nominal: None,
            derivative_of: None,
            get,
            set: None,
        }
    }

    /// A settable Real with a start value (a parameter or an input).
    pub const fn settable(
        unit: Option<&'static str>,
        start: f64,
        get: fn(&M) -> f64,
        set: fn(&mut M, f64),
    ) -> Self {
        RealVar {
            unit,
            start: Some(start),
            min: None,
            max: None,
            nominal: None,
            derivative_of: None,
            get,
            set: Some(set),
        }
    }

    /// The same variable with an inclusive lower bound.
    pub const fn with_min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    /// The same variable with an inclusive upper bound.
    pub const fn with_max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }

    /// The same variable with a nominal value.
    pub const fn with_nominal(mut self, nominal: f64) -> Self {
        self.nominal = Some(nominal);
        self
    }
}

/// An Integer variable.
pub struct IntegerVar<M> {
    pub start: Option<i32>,
    pub min: Option<i32>,
    pub max: Option<i32>,
    pub get: fn(&M) -> i32,
    pub set: Option<fn(&mut M, i32)>,
}

impl<M> IntegerVar<M> {
    /// A settable Integer with a start value and an inclusive range.
    pub const fn settable(
        start: i32,
        min: i32,
        max: i32,
        get: fn(&M) -> i32,
        set: fn(&mut M, i32),
    ) -> Self {
        IntegerVar {
            start: Some(start),
            min: Some(min),
            max: Some(max),
            get,
            set: Some(set),
        }
    }
}

/// A Boolean variable.
pub struct BooleanVar<M> {
    pub start: Option<bool>,
    pub get: fn(&M) -> bool,
    pub set: Option<fn(&mut M, bool)>,
}

impl<M> BooleanVar<M> {
    /// A settable Boolean with a start value.
    pub const fn settable(start: bool, get: fn(&M) -> bool, set: fn(&mut M, bool)) -> Self {
        BooleanVar {
            start: Some(start),
            get,
            set: Some(set),
        }
    }
}

/// The type of a scalar variable, with its type-specific attributes and accessors.
pub enum Kind<M> {
    Real(RealVar<M>),
    Integer(IntegerVar<M>),
    Boolean(BooleanVar<M>),
}

impl<M> Kind<M> {
    /// The FMI type of this variable.
    pub fn var_type(&self) -> VarType {
        match self {
            Kind::Real(_) => VarType::Real,
            Kind::Integer(_) => VarType::Integer,
            Kind::Boolean(_) => VarType::Boolean,
        }
    }

    /// Whether the table gives the importer a setter for this variable.
    pub fn is_settable(&self) -> bool {
        match self {
            Kind::Real(r) => r.set.is_some(),
            Kind::Integer(i) => i.set.is_some(),
            Kind::Boolean(b) => b.set.is_some(),
        }
    }

    /// The start value rendered as it appears in the XML, if there is one.
    pub fn start_text(&self) -> Option<String> {
        match self {
            Kind::Real(r) => r.start.map(format_real),
            Kind::Integer(i) => i.start.map(|v| v.to_string()),
            Kind::Boolean(b) => b.start.map(|v| v.to_string()),
        }
    }
}

/// One row of a model's variable table. Its value reference is its index in the table.
pub struct ScalarVariable<M> {
    /// The FMI name; unique within the model.
    pub name: &'static str,
    /// Becomes the XML `description` and the documentation text.
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub kind: Kind<M>,
    /// For outputs (and derivatives): the names of the inputs and states this value
    /// depends on directly at run time. Empty means "depends on none of them".
    pub depends_on: &'static [&'static str],
    /// For initial unknowns: the names of the parameters and inputs the value depends on
    /// during initialization.
    pub initial_depends_on: &'static [&'static str],
}

impl<M> ScalarVariable<M> {
    const fn with(
        name: &'static str,
        description: &'static str,
        causality: Causality,
        variability: Variability,
        kind: Kind<M>,
    ) -> Self {
        ScalarVariable {
            name,
            description,
            causality,
            variability,
            initial: None,
            kind,
            depends_on: &[],
            initial_depends_on: &[],
        }
    }

    /// A fixed parameter: set before initialization, constant afterwards.
    pub const fn parameter(name: &'static str, description: &'static str, kind: Kind<M>) -> Self {
        Self::with(
            name,
            description,
            Causality::Parameter,
            Variability::Fixed,
            kind,
        )
    }

    /// A continuous input.
    pub const fn input(name: &'static str, description: &'static str, kind: Kind<M>) -> Self {
        Self::with(
            name,
            description,
            Causality::Input,
            Variability::Continuous,
            kind,
        )
    }

    /// A continuous output.
    pub const fn output(name: &'static str, description: &'static str, kind: Kind<M>) -> Self {
        Self::with(
            name,
            description,
            Causality::Output,
            Variability::Continuous,
            kind,
        )
    }

    /// The same variable with its run-time dependencies (for outputs and derivatives).
    pub const fn depending_on(mut self, names: &'static [&'static str]) -> Self {
        self.depends_on = names;
        self
    }

    /// The same variable with its dependencies during initialization.
    pub const fn initially_depending_on(mut self, names: &'static [&'static str]) -> Self {
        self.initial_depends_on = names;
        self
    }
}

/// Co-Simulation capabilities written into `<CoSimulation>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CoSimulationCaps {
    pub can_handle_variable_communication_step_size: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

/// Model Exchange capabilities written into `<ModelExchange>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelExchangeCaps {
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

/// `<DefaultExperiment>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    pub tolerance: Option<f64>,
}

/// A log category: its name and what it reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogCategory {
    pub name: &'static str,
    pub description: &'static str,
}

/// Everything about a model that is not a variable.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// Also the binary name: `binaries/linux64/<model_identifier>.so`.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    /// Version of the model; written as `version`.
    pub version: &'static str,
    pub generation_tool: &'static str,
    pub co_simulation: Option<CoSimulationCaps>,
    pub model_exchange: Option<ModelExchangeCaps>,
    pub log_categories: &'static [LogCategory],
    pub default_experiment: Option<DefaultExperiment>,
    /// HTML fragment with the model's equations, placed in `documentation/index.html`.
    pub equations_html: &'static str,
}

/// Formats a Real for the XML and the GUID: the shortest text that parses back to the
/// same `f64`, so regenerating the XML is reproducible.
pub fn format_real(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        format!("{v:.1}")
    } else {
        format!("{v:?}")
    }
}

/// The value reference of the variable called `name` in `variables`, for constants:
/// `const THETA: u32 = value_reference(VARIABLES, "theta");` is checked when the
/// constant is evaluated, so a name that is not in the table fails the build.
///
/// ```
/// use model_description::*;
///
/// struct Pipe { flow: f64 }
///
/// static VARIABLES: &[ScalarVariable<Pipe>] = &[
///     ScalarVariable::input("flow", "", Kind::Real(RealVar::settable(None, 0.0, |p| p.flow, |p, v| p.flow = v))),
///     ScalarVariable::output("twice", "", Kind::Real(RealVar::output(None, |p| 2.0 * p.flow))),
/// ];
///
/// const TWICE: u32 = value_reference(VARIABLES, "twice");
/// assert_eq!(TWICE, 1);
/// assert_eq!(find_variable(VARIABLES, "twice").map(|(vr, _)| vr), Some(TWICE));
/// ```
///
/// # Panics
///
/// If no variable is called `name` (at compile time, in a constant).
pub const fn value_reference<M>(variables: &[ScalarVariable<M>], name: &str) -> u32 {
    let mut i = 0;
    while i < variables.len() {
        if same_str(variables[i].name, name) {
            return i as u32;
        }
        i += 1;
    }
    panic!("no variable of that name in the table");
}

/// `a == b`, in a `const fn`.
const fn same_str(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// Looks a variable up by name; its value reference is the returned index.
pub fn find_variable<'a, M>(
    variables: &'a [ScalarVariable<M>],
    name: &str,
) -> Option<(u32, &'a ScalarVariable<M>)> {
    variables
        .iter()
        .enumerate()
        .find(|(_, v)| v.name == name)
        .map(|(i, v)| (i as u32, v))
}

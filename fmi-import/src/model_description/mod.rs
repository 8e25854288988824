//! `modelDescription.xml` of an FMI 2.0 or FMI 3.0 FMU, parsed with quick-xml (the
//! FMI 3.0 elements in `fmi3.rs`, by the same parser).
//!
//! Only what an importer needs is kept: the model's identity and GUID, its
//! Co-Simulation (and Model Exchange) capabilities, the default experiment, log
//! categories, unit names, the scalar variables with their declared attributes, and
//! the output and state-derivative dependencies from `<ModelStructure>`. Unknown elements (vendor
//! annotations, source file lists, display units) are skipped.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashSet};
use std::path::Path;

use quick_xml::XmlVersion;
use quick_xml::events::attributes::Attributes;
use quick_xml::events::{BytesStart, Event};

use crate::error::{Error, Result};

// The schema vocabulary and its rules are the shared FMI 2.0 vocabulary's, which
// the XML writer uses too; FMI 3.0's structural parameters are parameters here
// ([`Variable::structural`]), as FMI 3.0 rules them.
pub use fmi2::schema::{Causality, Initial, Variability};

pub use crate::types::{Value, ValueKind, VarType};

/// One `<Dimension>` of an FMI 3.0 array variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// `start="n"`: a fixed size.
    Fixed(u64),
    /// `valueReference="vr"`: the size is the value of that variable (a structural
    /// parameter or a constant), given by its index in [`ModelDescription::variables`].
    Variable(usize),
}

/// One variable: an FMI 2.0 `<ScalarVariable>` or an FMI 3.0 typed element.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The unique name.
    pub name: String,
    /// The value reference used at the FMI API.
    pub value_reference: u32,
    /// The description, if any.
    pub description: Option<String>,
    /// Causality (default `local`).
    pub causality: Causality,
    /// Variability (default `continuous`).
    pub variability: Variability,
    /// The `initial` attribute as written, if it was.
    pub initial: Option<Initial>,
    /// The type element.
    pub var_type: VarType,
    /// The `declaredType` attribute, if any.
    pub declared_type: Option<String>,
    /// The unit (from the variable or its declared type), Reals only.
    pub unit: Option<String>,
    /// The start value, typed.
    pub start: Option<Value>,
    /// The `min` attribute as written.
    pub min: Option<String>,
    /// The `max` attribute as written.
    pub max: Option<String>,
    /// For a state derivative, the `derivative` attribute: the index (0-based, into
    /// [`ModelDescription::variables`]) of the state it is the derivative of.
    pub derivative: Option<usize>,
    /// FMI 3.0 `causality="structuralParameter"` (then `causality` is `Parameter`).
    pub structural: bool,
    /// FMI 3.0 `<Dimension>`s, outermost first; empty for a scalar.
    pub dimensions: Vec<Dimension>,
}

impl Variable {
    /// Whether it is an array (has `<Dimension>`s).
    pub fn is_array(&self) -> bool {
        !self.dimensions.is_empty()
    }

    /// The causality as written in its standard (`structuralParameter` included).
    pub fn causality_name(&self) -> &'static str {
        if self.structural {
            "structuralParameter"
        } else {
            self.causality.as_str()
        }
    }
    /// The `initial` attribute, or its default for this causality and variability
    /// (FMI 2.0, section 2.2.7). `None` means the variable has no `initial`.
    pub fn effective_initial(&self) -> Option<Initial> {
        Initial::effective(self.initial, self.causality, self.variability)
    }

    /// Whether an importer may set this variable before initialization: inputs, and
    /// non-constant variables whose `initial` is `exact` or `approx`
    /// ([`fmi2::schema::settable_before_initialization`]).
    pub fn accepts_start_value(&self) -> bool {
        fmi2::schema::settable_before_initialization(self.causality, self.variability, self.initial)
    }
}

/// The `<CoSimulation>` element.
#[derive(Debug, Clone, PartialEq)]
pub struct CoSimulation {
    /// The binary's base name: `binaries/<platform>/<modelIdentifier>.so`.
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: bool,
    /// `canInterpolateInputs`.
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    pub max_output_derivative_order: u32,
    /// `canRunAsynchronuously` (sic, as in the standard).
    pub can_run_asynchronuously: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    pub provides_directional_derivative: bool,
    /// FMI 3.0 `hasEventMode`.
    pub has_event_mode: bool,
    /// FMI 3.0 `providesIntermediateUpdate`.
    pub provides_intermediate_update: bool,
    /// FMI 3.0 `mightReturnEarlyFromDoStep`.
    pub might_return_early_from_do_step: bool,
    /// FMI 3.0 `canReturnEarlyAfterIntermediateUpdate`.
    pub can_return_early_after_intermediate_update: bool,
    /// FMI 3.0 `fixedInternalStepSize`.
    pub fixed_internal_step_size: Option<f64>,
}

/// The `<ModelExchange>` element. The co-simulation master does not run Model
/// Exchange FMUs; `cosim linearize` instantiates them as such.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelExchange {
    /// The binary's base name.
    pub model_identifier: String,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    pub provides_directional_derivative: bool,
    /// Whether `CompletedIntegratorStep` must be called after every integrator step
    /// (FMI 2.0: not `completedIntegratorStepNotNeeded`; FMI 3.0:
    /// `needsCompletedIntegratorStep`).
    pub needs_completed_integrator_step: bool,
}

/// `<DefaultExperiment>`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    /// `startTime`.
    pub start_time: Option<f64>,
    /// `stopTime`.
    pub stop_time: Option<f64>,
    /// `tolerance`.
    pub tolerance: Option<f64>,
    /// `stepSize`.
    pub step_size: Option<f64>,
}

/// A `<Category>` of `<LogCategories>`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogCategory {
    /// The name passed to `fmi2SetDebugLogging`.
    pub name: String,
    /// What it reports.
    pub description: Option<String>,
}

/// An `<Unknown>` of `<ModelStructure><Outputs>`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unknown {
    /// Index into [`ModelDescription::variables`] (0-based; the XML is 1-based).
    pub variable: usize,
    /// 0-based indices of the variables this one depends on directly; `None` when the
    /// attribute is absent, which means "depends on all inputs and states".
    pub dependencies: Option<Vec<usize>>,
}

/// The most elements one FMI 3.0 array variable may have: 2^22 (4 194 304, a
/// 2048 x 2048 matrix), far above the arrays FMUs exchange, far below what would
/// exhaust the machine (the master holds a few copies of each, at 32 bytes per
/// element).
pub const MAX_ARRAY_ELEMENTS: usize = 1 << 22;

/// The most array elements all the instances of one run may have together: 2^23
/// (8 388 608).
pub const MAX_ARRAY_ELEMENTS_IN_TOTAL: usize = 1 << 23;

/// A parsed FMI 2.0 or FMI 3.0 `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelDescription {
    /// `fmiVersion`: `2.0` or `3.0` (or `2.0.x`, `3.0.x`).
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid` (FMI 2.0) or `instantiationToken` (FMI 3.0), passed back to
    /// `fmi2Instantiate` / `fmi3InstantiateCoSimulation`.
    pub guid: String,
    /// `description`.
    pub description: Option<String>,
    /// `author`.
    pub author: Option<String>,
    /// `version`.
    pub version: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// `generationDateAndTime`.
    pub generation_date_and_time: Option<String>,
    /// `variableNamingConvention` (`flat` by default).
    pub variable_naming_convention: Option<String>,
    /// `<CoSimulation>`, if the FMU supports it.
    pub co_simulation: Option<CoSimulation>,
    /// `<ModelExchange>`, if the FMU supports it.
    pub model_exchange: Option<ModelExchange>,
    /// FMI 3.0 `<ScheduledExecution>`: its `modelIdentifier`, if the FMU supports it.
    pub scheduled_execution: Option<String>,
    /// Names of `<UnitDefinitions>`.
    pub unit_definitions: Vec<String>,
    /// `<LogCategories>`.
    pub log_categories: Vec<LogCategory>,
    /// `<DefaultExperiment>`.
    pub default_experiment: Option<DefaultExperiment>,
    /// `<ModelVariables>`, in document order.
    pub variables: Vec<Variable>,
    /// `<ModelStructure><Outputs>`.
    pub outputs: Vec<Unknown>,
    /// `<ModelStructure><Derivatives>`: the state derivatives, in the order of the
    /// continuous-state vector of `fmi2GetContinuousStates`. FMI 3.0:
    /// `<ContinuousStateDerivative>`.
    pub derivatives: Vec<Unknown>,
    /// FMI 3.0 `<InitialUnknown>`s (not read for FMI 2.0).
    pub initial_unknowns: Vec<Unknown>,
    /// FMI 3.0 `<EventIndicator>`s.
    pub event_indicators: Vec<Unknown>,
    /// How many event indicators Model Exchange has: FMI 2.0's
    /// `numberOfEventIndicators`, FMI 3.0's `<EventIndicator>` count.
    pub number_of_event_indicators: usize,
    /// FMI 3.0 `<Alias>` names, each with the index of its variable. A scenario may
    /// name a variable by an alias ([`variable`](Self::variable)); it is recorded
    /// once, under its own name.
    pub aliases: Vec<(String, usize)>,
}

impl ModelDescription {
    /// Parses `modelDescription.xml`. `fmu` names the file in error messages.
    pub fn parse(fmu: &Path, xml: &str) -> Result<ModelDescription> {
        Parser::new(xml).run().map_err(|failure| match failure {
            Failure::Invalid(message) => Error::ModelDescription {
                fmu: fmu.to_owned(),
                message,
            },
            Failure::At(at, message) => Error::ModelDescription {
                fmu: fmu.to_owned(),
                message: format!("line {}: {message}", line_of(xml, at)),
            },
            Failure::Unsupported(reason) => Error::Unsupported {
                fmu: fmu.to_owned(),
                reason,
            },
        })
    }

    /// Whether it is an FMI 3.0 description.
    pub fn is_fmi3(&self) -> bool {
        self.fmi_version.starts_with('3')
    }

    /// The names of the two FMU-state capability attributes in this description's
    /// standard (`canGetAndSetFMUstate` and `canSerializeFMUstate`; FMI 3.0 spells
    /// `State`), for messages.
    pub fn state_capability_attributes(&self) -> [&'static str; 2] {
        let names = if self.is_fmi3() {
            &crate::standard::FMI3_NAMES
        } else {
            &crate::standard::FMI2_NAMES
        };
        [
            names.can_get_and_set_fmu_state,
            names.can_serialize_fmu_state,
        ]
    }

    /// The number of elements of the array variable `index` (its [`shape`](Self::shape)
    /// multiplied out), refused above [`MAX_ARRAY_ELEMENTS`] with a message naming the
    /// variable, its sizes and the limit: a size from a file or an argument never
    /// becomes an allocation the machine cannot make.
    pub fn elements(
        &self,
        index: usize,
        value_of: impl Fn(usize) -> Option<Value>,
    ) -> std::result::Result<usize, String> {
        let shape = self.shape(index, value_of)?;
        let count = shape
            .iter()
            .try_fold(1usize, |n, &d| n.checked_mul(d))
            .filter(|&n| n <= MAX_ARRAY_ELEMENTS);
        count.ok_or_else(|| {
            let sizes: Vec<String> = shape.iter().map(usize::to_string).collect();
            format!(
                "`{}` would have {} elements ({}), more than the limit of {MAX_ARRAY_ELEMENTS} \
                 elements per array variable",
                self.variables[index].name,
                shape
                    .iter()
                    .try_fold(1u128, |n, &d| n.checked_mul(d as u128))
                    .map_or_else(|| "too many".to_string(), |n| n.to_string()),
                sizes.join(" x ")
            )
        })
    }

    /// The element counts of each dimension of variable `index` (empty for a
    /// scalar), with sizes given by structural parameters taken from `value_of` (the
    /// value a scenario sets, or `None` for the parameter's start value).
    pub fn shape(
        &self,
        index: usize,
        value_of: impl Fn(usize) -> Option<Value>,
    ) -> std::result::Result<Vec<usize>, String> {
        let variable = &self.variables[index];
        variable
            .dimensions
            .iter()
            .map(|d| match *d {
                Dimension::Fixed(n) => usize::try_from(n)
                    .map_err(|_| format!("`{}` has a dimension of {n}", variable.name)),
                Dimension::Variable(p) => {
                    let parameter = &self.variables[p];
                    let value = value_of(p).or_else(|| parameter.start.clone());
                    let size = match &value {
                        Some(Value::Int8(v)) => i128::from(*v),
                        Some(Value::UInt8(v)) => i128::from(*v),
                        Some(Value::Int16(v)) => i128::from(*v),
                        Some(Value::UInt16(v)) => i128::from(*v),
                        Some(Value::Integer(v)) => i128::from(*v),
                        Some(Value::UInt32(v)) => i128::from(*v),
                        Some(Value::Int64(v)) => i128::from(*v),
                        Some(Value::UInt64(v)) => i128::from(*v),
                        _ => {
                            return Err(format!(
                                "the size of `{}` is `{}`, which has no integer value",
                                variable.name, parameter.name
                            ));
                        }
                    };
                    usize::try_from(size).map_err(|_| {
                        format!(
                            "the size of `{}` is `{}` = {size}, not a size",
                            variable.name, parameter.name
                        )
                    })
                }
            })
            .collect()
    }

    /// Looks a variable up by name (or FMI 3.0 alias), returning its index and
    /// itself.
    pub fn variable(&self, name: &str) -> Option<(usize, &Variable)> {
        self.variables
            .iter()
            .enumerate()
            .find(|(_, v)| v.name == name)
            .or_else(|| {
                let &(_, index) = self.aliases.iter().find(|(alias, _)| alias == name)?;
                Some((index, &self.variables[index]))
            })
    }

    /// Whether output `output` depends directly on input `input` (both indices into
    /// [`variables`](Self::variables)), i.e. has direct feedthrough from it.
    ///
    /// An output without an `<Unknown>`, or with no `dependencies` attribute, is taken
    /// to depend on every input, as the standard says.
    pub fn output_depends_on(&self, output: usize, input: usize) -> bool {
        match self.outputs.iter().find(|u| u.variable == output) {
            Some(Unknown {
                dependencies: Some(deps),
                ..
            }) => deps.contains(&input),
            _ => true,
        }
    }
}

enum Failure {
    Invalid(String),
    /// Invalid at a byte offset of the document: the message without its line, which
    /// is counted only when the error is reported, so that a large document is never
    /// scanned for line numbers it does not need.
    At(usize, String),
    Unsupported(String),
}

type Parsed<T> = std::result::Result<T, Failure>;

/// Attributes of one element, by name.
struct Attrs<'a> {
    element: Name,
    /// Where the element starts in the document (a byte offset, for [`Failure::At`]).
    at: usize,
    /// In document order; elements have a handful, so a scan beats a map. A value
    /// borrows from the document unless normalizing it changed it (an entity, a
    /// tab or newline).
    map: Vec<(Name, Cow<'a, str>)>,
}

/// The line (from 1) of byte `at` of `xml` (the last line past its end).
fn line_of(xml: &str, at: usize) -> usize {
    let before = &xml.as_bytes()[..at.min(xml.len())];
    1 + memchr::memchr_iter(b'\n', before).count()
}

/// Elements with at most this many attributes are checked for a repeated one pair by
/// pair; larger ones (only a hostile file has them) through a set, so that an element
/// with very many attributes stays linear.
const PAIRWISE_ATTRIBUTES: usize = 16;

/// The first attribute name of `map` that occurs twice.
fn repeated_attribute<'m>(map: &'m [(Name, Cow<'_, str>)]) -> Option<&'m str> {
    if map.len() <= PAIRWISE_ATTRIBUTES {
        map.iter().enumerate().find_map(|(i, (key, _))| {
            map[..i]
                .iter()
                .any(|(earlier, _)| earlier == key)
                .then_some(key.as_ref())
        })
    } else {
        let mut seen = HashSet::with_capacity(map.len());
        map.iter()
            .find(|(key, _)| !seen.insert(key.as_ref()))
            .map(|(key, _)| key.as_ref())
    }
}

/// An element or attribute name: the standard's names are static, any other is kept.
type Name = std::borrow::Cow<'static, str>;

/// The name for `text`, without an allocation when it is one of the standard's.
fn name_of(text: &str) -> Name {
    macro_rules! known {
        ($($known:literal)*) => {
            match text {
                $($known => return Name::Borrowed($known),)*
                _ => {}
            }
        };
    }
    known! {
        "ScalarVariable" "Real" "Integer" "Boolean" "String" "Enumeration" "Float64"
        "Float32" "Int8" "UInt8" "Int16" "UInt16" "Int32" "UInt32" "Int64" "UInt64"
        "Binary" "Clock" "Dimension" "Start" "Alias" "Unknown" "Output"
        "ContinuousStateDerivative" "InitialUnknown" "EventIndicator" "ModelVariables"
        "ModelStructure" "Outputs" "Derivatives" "InitialUnknowns" "Unit" "BaseUnit"
        "DisplayUnit" "SimpleType" "Category" "Item" "name" "valueReference"
        "description" "causality" "variability" "initial" "start" "unit" "min" "max"
        "nominal" "declaredType" "derivative" "dependencies" "dependenciesKind" "index"
        "quantity" "displayUnit" "relativeQuantity" "unbounded" "reinit" "canHandleMultipleSetPerTimeInstant"
        "intermediateUpdate" "previous" "value"
    }
    Name::Owned(text.to_string())
}

impl Attrs<'_> {
    fn get(&self, name: &str) -> Option<&str> {
        self.map
            .iter()
            .find(|(key, _)| key == name)
            .map(|(_, value)| value.as_ref())
    }

    fn string(&self, name: &str) -> Option<String> {
        self.get(name).map(str::to_string)
    }

    fn required(&self, name: &str) -> Parsed<&str> {
        self.get(name).ok_or_else(|| {
            Failure::At(
                self.at,
                format!("<{}> lacks the required attribute `{name}`", self.element),
            )
        })
    }

    fn invalid(&self, name: &str, expected: &str) -> Failure {
        Failure::At(
            self.at,
            format!(
                "<{}> {name}=\"{}\" is not {expected}",
                self.element,
                self.get(name).unwrap_or_default()
            ),
        )
    }

    fn bool(&self, name: &str) -> Parsed<bool> {
        match self.get(name) {
            None => Ok(false),
            Some("true" | "1") => Ok(true),
            Some("false" | "0") => Ok(false),
            Some(_) => Err(self.invalid(name, "a boolean")),
        }
    }

    fn f64(&self, name: &str) -> Parsed<Option<f64>> {
        self.get(name)
            .map(|text| {
                text.trim()
                    .parse::<f64>()
                    .map_err(|_| self.invalid(name, "a number"))
            })
            .transpose()
    }

    fn required_u32(&self, name: &str) -> Parsed<u32> {
        self.required(name)?;
        Ok(self.u32(name)?.unwrap_or_default())
    }

    fn u32(&self, name: &str) -> Parsed<Option<u32>> {
        self.get(name)
            .map(|text| {
                text.trim()
                    .parse::<u32>()
                    .map_err(|_| self.invalid(name, "an unsigned integer"))
            })
            .transpose()
    }
}

/// Reads `attributes` of the element `element` (at byte `at`) into `map`, in document
/// order. A repeated attribute is refused afterwards ([`repeated_attribute`]), in one
/// pass over all of them, rather than by quick-xml's check, which allocates for every
/// element.
fn collect_attributes<'b>(
    mut attributes: Attributes<'b>,
    element: &str,
    at: usize,
    map: &mut Vec<(Name, Cow<'b, str>)>,
) -> Parsed<()> {
    attributes.with_checks(false);
    for attr in attributes {
        let attr =
            attr.map_err(|e| Failure::At(at, format!("<{element}>: malformed attribute ({e})")))?;
        let key = name_of(attr.key.as_ref());
        let value = attr
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|e| Failure::At(at, format!("<{element}> attribute `{key}`: {e}")))?;
        map.push((key, value));
    }
    Ok(())
}

/// A `<ScalarVariable>` whose type element has not been seen yet.
struct PendingVariable<'a> {
    attrs: Attrs<'a>,
    typed: Option<Variable>,
}

struct Parser<'a> {
    xml: &'a str,
    reader: quick_xml::Reader<&'a [u8]>,
    stack: Vec<Name>,
    md: ModelDescription,
    seen_root: bool,
    seen_model_variables: bool,
    pending: Option<PendingVariable<'a>>,
    raw_outputs: Vec<(usize, Option<Vec<usize>>, usize)>,
    raw_derivatives: Vec<(usize, Option<Vec<usize>>, usize)>,
    simple_type_units: BTreeMap<String, String>,
    current_simple_type: Option<String>,
    /// Whether the root says FMI 3.0: then [`Parser::open_fmi3`] reads the elements.
    fmi3: bool,
    /// The FMI 3.0 variable element being read, until it closes.
    pending_fmi3: Option<PendingFmi3<'a>>,
    /// FMI 3.0 `<ModelStructure>` entries, by value reference, resolved in `finish_fmi3`.
    raw_structure_fmi3: Vec<RawUnknownFmi3>,
}

impl<'a> Parser<'a> {
    fn new(xml: &'a str) -> Self {
        let mut reader = quick_xml::Reader::from_str(xml);
        reader.config_mut().check_end_names = true;
        Parser {
            xml,
            reader,
            stack: Vec::new(),
            md: ModelDescription {
                // Every variable has a `valueReference` (and little else does): a
                // cheap count that spares a large model's table its reallocations.
                variables: Vec::with_capacity(
                    memchr::memmem::find_iter(xml.as_bytes(), "valueReference=").count(),
                ),
                ..ModelDescription::default()
            },
            seen_root: false,
            seen_model_variables: false,
            pending: None,
            raw_outputs: Vec::new(),
            raw_derivatives: Vec::new(),
            simple_type_units: BTreeMap::new(),
            current_simple_type: None,
            fmi3: false,
            pending_fmi3: None,
            raw_structure_fmi3: Vec::new(),
        }
    }

    /// `part` as a slice of the document itself, if it is one (the events of a reader
    /// over a `&str` borrow from it), so that what is parsed from it can borrow from
    /// the document too.
    fn in_document(&self, part: &str) -> Option<&'a str> {
        let start = (part.as_ptr() as usize).checked_sub(self.xml.as_ptr() as usize)?;
        self.xml.get(start..start.checked_add(part.len())?)
    }

    fn attrs(&self, element: &BytesStart<'_>, at: usize) -> Parsed<Attrs<'a>> {
        let raw_name = element.name();
        let name = name_of(raw_name.as_ref());
        let name_len = raw_name.as_ref().len();
        let mut map: Vec<(Name, Cow<'a, str>)> = Vec::with_capacity(8);
        // The values borrow from the document, read through the element's own text.
        match self.in_document(element) {
            Some(content) => {
                collect_attributes(Attributes::new(content, name_len), &name, at, &mut map)?
            }
            None => {
                let mut owned = Vec::new();
                collect_attributes(element.attributes(), &name, at, &mut owned)?;
                map.extend(
                    owned
                        .into_iter()
                        .map(|(k, v)| (k, Cow::Owned(v.into_owned()))),
                );
            }
        }
        if let Some(key) = repeated_attribute(&map) {
            return Err(Failure::At(
                at,
                format!("<{name}> has the attribute `{key}` more than once"),
            ));
        }
        Ok(Attrs {
            element: name,
            at,
            map,
        })
    }

    fn run(mut self) -> Parsed<ModelDescription> {
        loop {
            let pos = usize::try_from(self.reader.buffer_position()).unwrap_or(usize::MAX);
            let event = self.reader.read_event().map_err(|e| {
                let at = usize::try_from(self.reader.error_position()).unwrap_or(usize::MAX);
                Failure::At(at, format!("malformed XML ({e})"))
            })?;
            match event {
                Event::Start(e) => {
                    let attrs = self.attrs(&e, pos)?;
                    // The element's name, already looked up by `attrs`.
                    let name = attrs.element.clone();
                    self.open(attrs)?;
                    self.stack.push(name);
                }
                Event::Empty(e) => {
                    let attrs = self.attrs(&e, pos)?;
                    let name = attrs.element.clone();
                    self.open(attrs)?;
                    self.stack.push(name);
                    self.close()?;
                }
                Event::End(_) => self.close()?,
                Event::Eof => break,
                _ => {}
            }
        }
        if let Some(open) = self.stack.last() {
            return Err(Failure::Invalid(format!(
                "unexpected end of file inside <{open}> (the file is truncated)"
            )));
        }
        if !self.seen_root {
            return Err(Failure::Invalid(
                "no <fmiModelDescription> root element".to_string(),
            ));
        }
        if !self.seen_model_variables {
            return Err(Failure::Invalid("no <ModelVariables> element".to_string()));
        }
        self.finish()
    }

    fn parent(&self) -> Option<&str> {
        self.stack.last().map(|name| name.as_ref())
    }

    fn open(&mut self, attrs: Attrs<'a>) -> Parsed<()> {
        let depth = self.stack.len();
        let element: &str = &attrs.element;
        if depth == 0 {
            if element != "fmiModelDescription" {
                return Err(Failure::At(
                    attrs.at,
                    format!("the root element is <{element}>, not <fmiModelDescription>"),
                ));
            }
            return self.root(&attrs);
        }
        let parent = self.stack.last().cloned().unwrap_or_default();
        if self.open_shared(&parent, &attrs)? {
            return Ok(());
        }
        if self.fmi3 {
            return self.open_fmi3(&parent, attrs);
        }
        match (&*parent, element) {
            ("fmiModelDescription", "CoSimulation") => {
                self.md.co_simulation = Some(CoSimulation {
                    model_identifier: attrs.required("modelIdentifier")?.to_string(),
                    needs_execution_tool: attrs.bool("needsExecutionTool")?,
                    can_handle_variable_communication_step_size: attrs
                        .bool("canHandleVariableCommunicationStepSize")?,
                    can_interpolate_inputs: attrs.bool("canInterpolateInputs")?,
                    max_output_derivative_order: attrs
                        .u32("maxOutputDerivativeOrder")?
                        .unwrap_or(0),
                    can_run_asynchronuously: attrs.bool("canRunAsynchronuously")?,
                    can_be_instantiated_only_once_per_process: attrs
                        .bool("canBeInstantiatedOnlyOncePerProcess")?,
                    can_not_use_memory_management_functions: attrs
                        .bool("canNotUseMemoryManagementFunctions")?,
                    can_get_and_set_fmu_state: attrs.bool("canGetAndSetFMUstate")?,
                    can_serialize_fmu_state: attrs.bool("canSerializeFMUstate")?,
                    provides_directional_derivative: attrs.bool("providesDirectionalDerivative")?,
                    has_event_mode: false,
                    provides_intermediate_update: false,
                    might_return_early_from_do_step: false,
                    can_return_early_after_intermediate_update: false,
                    fixed_internal_step_size: None,
                });
            }
            ("fmiModelDescription", "ModelExchange") => {
                self.md.model_exchange = Some(ModelExchange {
                    model_identifier: attrs.required("modelIdentifier")?.to_string(),
                    can_get_and_set_fmu_state: attrs.bool("canGetAndSetFMUstate")?,
                    can_serialize_fmu_state: attrs.bool("canSerializeFMUstate")?,
                    provides_directional_derivative: attrs.bool("providesDirectionalDerivative")?,
                    needs_completed_integrator_step: !attrs
                        .bool("completedIntegratorStepNotNeeded")?,
                });
            }
            ("TypeDefinitions", "SimpleType") => {
                self.current_simple_type = Some(attrs.required("name")?.to_string());
            }
            ("SimpleType", "Real") => {
                if let (Some(name), Some(unit)) =
                    (self.current_simple_type.clone(), attrs.string("unit"))
                {
                    self.simple_type_units.insert(name, unit);
                }
            }
            ("ModelVariables", "ScalarVariable") => {
                self.pending = Some(PendingVariable { attrs, typed: None });
            }
            ("ScalarVariable", "Real" | "Integer" | "Boolean" | "String" | "Enumeration") => {
                self.typed_variable(&attrs)?;
            }
            ("Outputs" | "Derivatives", "Unknown")
                if self.stack.len() >= 2
                    && self.stack[self.stack.len() - 2] == "ModelStructure" =>
            {
                let index = attrs.required_u32("index")?;
                let dependencies = attrs
                    .get("dependencies")
                    .map(|text| {
                        text.split_whitespace()
                            .map(|n| n.parse::<usize>())
                            .collect::<std::result::Result<Vec<_>, _>>()
                            .map_err(|_| attrs.invalid("dependencies", "a list of indices"))
                    })
                    .transpose()?;
                let raw = (index as usize, dependencies, attrs.at);
                if parent == "Outputs" {
                    self.raw_outputs.push(raw);
                } else {
                    self.raw_derivatives.push(raw);
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// The elements both standards write alike; returns whether `attrs` was one.
    fn open_shared(&mut self, parent: &str, attrs: &Attrs) -> Parsed<bool> {
        match (parent, &*attrs.element) {
            ("fmiModelDescription", "DefaultExperiment") => {
                self.md.default_experiment = Some(DefaultExperiment {
                    start_time: attrs.f64("startTime")?,
                    stop_time: attrs.f64("stopTime")?,
                    tolerance: attrs.f64("tolerance")?,
                    step_size: attrs.f64("stepSize")?,
                });
            }
            ("fmiModelDescription", "ModelVariables") => self.seen_model_variables = true,
            ("UnitDefinitions", "Unit") => {
                self.md
                    .unit_definitions
                    .push(attrs.required("name")?.to_string());
            }
            ("LogCategories", "Category") => self.md.log_categories.push(LogCategory {
                name: attrs.required("name")?.to_string(),
                description: attrs.string("description"),
            }),
            _ => return Ok(false),
        }
        Ok(true)
    }

    fn root(&mut self, attrs: &Attrs) -> Parsed<()> {
        self.seen_root = true;
        let version = attrs.required("fmiVersion")?.trim().to_string();
        let is = |major: &str| version == major || version.starts_with(&format!("{major}."));
        if is("3.0") {
            self.fmi3 = true;
        } else if !is("2.0") {
            return Err(Failure::Unsupported(format!(
                "fmiVersion \"{version}\" is not supported (this master imports FMI 2.0 and 3.0)"
            )));
        }
        self.md.fmi_version = version;
        self.md.model_name = attrs.required("modelName")?.to_string();
        self.md.guid = attrs
            .required(if self.fmi3 {
                "instantiationToken"
            } else {
                "guid"
            })?
            .to_string();
        self.md.description = attrs.string("description");
        self.md.author = attrs.string("author");
        self.md.version = attrs.string("version");
        self.md.generation_tool = attrs.string("generationTool");
        self.md.generation_date_and_time = attrs.string("generationDateAndTime");
        self.md.variable_naming_convention = attrs.string("variableNamingConvention");
        if !self.fmi3 {
            self.md.number_of_event_indicators =
                attrs.u32("numberOfEventIndicators")?.unwrap_or(0) as usize;
        }
        Ok(())
    }

    fn typed_variable(&mut self, type_attrs: &Attrs) -> Parsed<()> {
        let Some(pending) = self.pending.as_mut() else {
            return Ok(());
        };
        let sv = &pending.attrs;
        if pending.typed.is_some() {
            return Err(Failure::At(
                type_attrs.at,
                format!(
                    "variable `{}` has more than one type element",
                    sv.get("name").unwrap_or_default()
                ),
            ));
        }
        let name = sv.required("name")?.to_string();
        let value_reference = sv.required_u32("valueReference")?;
        let causality = match sv.get("causality") {
            None => Causality::Local,
            Some(text) => {
                Causality::parse(text).ok_or_else(|| sv.invalid("causality", "a causality"))?
            }
        };
        let variability = match sv.get("variability") {
            None => Variability::Continuous,
            Some(text) => Variability::parse(text)
                .ok_or_else(|| sv.invalid("variability", "a variability"))?,
        };
        let initial = sv
            .get("initial")
            .map(|text| Initial::parse(text).ok_or_else(|| sv.invalid("initial", "an initial")))
            .transpose()?;
        let var_type = VarType::Fmi2(
            fmi2::schema::VarType::parse(&type_attrs.element)
                .unwrap_or(fmi2::schema::VarType::Enumeration),
        );
        let start = type_attrs
            .get("start")
            .map(|text| {
                Value::parse(var_type, text).ok_or_else(|| {
                    Failure::At(
                        type_attrs.at,
                        format!("variable `{name}`: start=\"{text}\" is not a valid {var_type}"),
                    )
                })
            })
            .transpose()?;
        pending.typed = Some(Variable {
            name,
            value_reference,
            description: sv.string("description"),
            causality,
            variability,
            initial,
            var_type,
            declared_type: type_attrs.string("declaredType"),
            unit: type_attrs.string("unit"),
            start,
            min: type_attrs.string("min"),
            max: type_attrs.string("max"),
            // 1-based in the XML; checked against the variable count in `finish`.
            derivative: type_attrs.u32("derivative")?.map(|d| d as usize),
            structural: false,
            dimensions: Vec::new(),
        });
        Ok(())
    }

    fn close(&mut self) -> Parsed<()> {
        let Some(element) = self.stack.pop() else {
            return Ok(());
        };
        if self.fmi3 {
            return self.close_fmi3(&element);
        }
        match &*element {
            "ScalarVariable" if self.parent() == Some("ModelVariables") => {
                if let Some(pending) = self.pending.take() {
                    let variable = pending.typed.ok_or_else(|| {
                        Failure::At(
                            pending.attrs.at,
                            format!(
                                "variable `{}` has no type element (Real, Integer, ...)",
                                pending.attrs.get("name").unwrap_or_default()
                            ),
                        )
                    })?;
                    self.md.variables.push(variable);
                }
            }
            "SimpleType" => self.current_simple_type = None,
            _ => {}
        }
        Ok(())
    }

    fn finish(mut self) -> Parsed<ModelDescription> {
        if self.fmi3 {
            return self.finish_fmi3();
        }
        let mut names = HashSet::with_capacity(self.md.variables.len());
        for variable in &self.md.variables {
            if !names.insert(variable.name.as_str()) {
                return Err(Failure::Invalid(format!(
                    "the variable name `{}` is used twice",
                    variable.name
                )));
            }
        }
        drop(names);
        for variable in &mut self.md.variables {
            if variable.unit.is_none()
                && variable.var_type == VarType::Real
                && let Some(declared) = &variable.declared_type
            {
                variable.unit = self.simple_type_units.get(declared).cloned();
            }
        }
        let count = self.md.variables.len();
        let check = |index: usize, at: usize| {
            if index == 0 || index > count {
                Err(Failure::At(
                    at,
                    format!(
                        "<Unknown> refers to variable index {index}, but there are {count} variables"
                    ),
                ))
            } else {
                Ok(index - 1)
            }
        };
        let unknowns = |raw: Vec<(usize, Option<Vec<usize>>, usize)>| {
            raw.into_iter()
                .map(|(index, dependencies, at)| {
                    let variable = check(index, at)?;
                    let dependencies = dependencies
                        .map(|deps| {
                            deps.into_iter()
                                .map(|d| check(d, at))
                                .collect::<Parsed<Vec<_>>>()
                        })
                        .transpose()?;
                    Ok(Unknown {
                        variable,
                        dependencies,
                    })
                })
                .collect::<Parsed<Vec<_>>>()
        };
        self.md.outputs = unknowns(std::mem::take(&mut self.raw_outputs))?;
        self.md.derivatives = unknowns(std::mem::take(&mut self.raw_derivatives))?;
        for variable in &mut self.md.variables {
            if let Some(state) = variable.derivative {
                if state == 0 || state > count {
                    return Err(Failure::Invalid(format!(
                        "variable `{}` has derivative=\"{state}\", but there are {count} variables",
                        variable.name
                    )));
                }
                variable.derivative = Some(state - 1);
            }
        }
        for unknown in &self.md.derivatives {
            let variable = &self.md.variables[unknown.variable];
            if variable.derivative.is_none() {
                return Err(Failure::Invalid(format!(
                    "<Derivatives> lists `{}`, which has no `derivative` attribute",
                    variable.name
                )));
            }
        }
        Ok(self.md)
    }
}

mod fmi3;
use fmi3::{PendingFmi3, RawUnknownFmi3};

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Gain" guid="{1234}" description="y = k u">
  <CoSimulation modelIdentifier="Gain" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="V"><BaseUnit kg="1"/></Unit></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Voltage"><Real unit="V"/></SimpleType>
  </TypeDefinitions>
  <LogCategories><Category name="logAll" description="everything"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.02"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" description="in &amp; out">
      <Real declaredType="Voltage" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed">
      <Real start="2.5"/>
    </ScalarVariable>
    <ScalarVariable name="on" valueReference="3" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="count" valueReference="4" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1"/>
      <Unknown index="5" dependencies=""/>
    </Outputs>
    <InitialUnknowns><Unknown index="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;

    fn parse(xml: &str) -> Result<ModelDescription> {
        ModelDescription::parse(Path::new("test.fmu"), xml)
    }

    #[test]
    fn a_repeated_attribute_is_refused_by_name_and_line() {
        // Line 14 is the <ScalarVariable> of `y`.
        let xml = XML.replacen(
            r#"name="y" valueReference="1" causality="output""#,
            r#"name="y" valueReference="1" causality="output" name="z""#,
            1,
        );
        let e = parse(&xml).unwrap_err().to_string();
        assert!(
            e.contains("line 14: <ScalarVariable> has the attribute `name` more than once"),
            "{e}"
        );
        // A value that normalizing changes (an entity) is still read and compared.
        let xml = XML.replacen(r#"guid="{1234}""#, r#"guid="{12&amp;34}""#, 1);
        assert_eq!(parse(&xml).unwrap().guid, "{12&34}");
    }

    #[test]
    fn parses_a_complete_description() {
        let md = parse(XML).unwrap();
        assert_eq!(md.model_name, "Gain");
        assert_eq!(md.guid, "{1234}");
        let cs = md.co_simulation.as_ref().unwrap();
        assert_eq!(cs.model_identifier, "Gain");
        assert!(cs.can_handle_variable_communication_step_size);
        assert!(!cs.can_get_and_set_fmu_state);
        assert_eq!(md.default_experiment.unwrap().step_size, Some(0.02));
        assert_eq!(md.unit_definitions, ["V"]);
        assert_eq!(md.log_categories[0].name, "logAll");
        assert_eq!(md.variables.len(), 5);
        let (i, u) = md.variable("u").unwrap();
        assert_eq!(i, 0);
        assert_eq!(u.causality, Causality::Input);
        assert_eq!(u.unit.as_deref(), Some("V"), "unit from the declared type");
        assert_eq!(u.description.as_deref(), Some("in & out"));
        assert_eq!(u.start, Some(Value::Real(0.0)));
        let (_, k) = md.variable("k").unwrap();
        assert_eq!(k.start, Some(Value::Real(2.5)));
        assert!(k.accepts_start_value());
        assert_eq!(
            md.variable("on").unwrap().1.start,
            Some(Value::Boolean(true))
        );
        let (_, y) = md.variable("y").unwrap();
        assert_eq!(y.variability, Variability::Continuous);
        assert_eq!(y.effective_initial(), Some(Initial::Calculated));
        assert!(!y.accepts_start_value());
        assert!(md.output_depends_on(1, 0));
        assert!(!md.output_depends_on(4, 0));
        assert_eq!(md.outputs.len(), 2, "InitialUnknowns are not outputs");
    }

    #[test]
    fn missing_dependencies_means_all() {
        let xml = XML.replace(
            r#"<Unknown index="2" dependencies="1"/>"#,
            r#"<Unknown index="2"/>"#,
        );
        let md = parse(&xml).unwrap();
        assert!(md.output_depends_on(1, 0));
        assert_eq!(md.outputs[0].dependencies, None);
    }

    #[test]
    fn rejects_truncated_xml() {
        let cut = &XML[..XML.find("<ModelStructure>").unwrap()];
        let err = parse(cut).unwrap_err().to_string();
        assert!(err.contains("truncated"), "{err}");
        let cut = &XML[..XML.find("valueReference=\"1\"").unwrap() + 8];
        assert!(parse(cut).is_err());
    }

    #[test]
    fn rejects_other_fmi_versions_and_bad_attributes() {
        let err = parse(&XML.replace("fmiVersion=\"2.0\"", "fmiVersion=\"4.0\"")).unwrap_err();
        assert!(matches!(err, Error::Unsupported { .. }), "{err}");
        let err = parse(&XML.replace("causality=\"input\"", "causality=\"inptu\""))
            .unwrap_err()
            .to_string();
        assert!(err.contains("causality=\"inptu\""), "{err}");
        let err = parse(&XML.replace("<Real start=\"2.5\"/>", "<Real start=\"fast\"/>"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("`k`"), "{err}");
        let err = parse(&XML.replace(" guid=\"{1234}\"", ""))
            .unwrap_err()
            .to_string();
        assert!(err.contains("`guid`"), "{err}");
        let err = parse(&XML.replace("index=\"5\"", "index=\"9\""))
            .unwrap_err()
            .to_string();
        assert!(err.contains("index 9"), "{err}");
        let err = parse(&XML.replace("name=\"count\"", "name=\"k\""))
            .unwrap_err()
            .to_string();
        assert!(err.contains("used twice"), "{err}");
    }

    #[test]
    fn derivatives_and_model_exchange_capabilities() {
        let xml = XML
            .replace(
                r#"<CoSimulation modelIdentifier="Gain" canHandleVariableCommunicationStepSize="true"/>"#,
                r#"<ModelExchange modelIdentifier="Gain" providesDirectionalDerivative="true" canGetAndSetFMUstate="true"/>"#,
            )
            .replace(
                "</ModelVariables>",
                r#"<ScalarVariable name="x" valueReference="5"><Real/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="6"><Real derivative="6"/></ScalarVariable>
  </ModelVariables>"#,
            )
            .replace(
                "<InitialUnknowns>",
                r#"<Derivatives><Unknown index="7" dependencies="1 6"/></Derivatives><InitialUnknowns>"#,
            );
        let md = parse(&xml).unwrap();
        let me = md.model_exchange.as_ref().unwrap();
        assert!(me.provides_directional_derivative && me.can_get_and_set_fmu_state);
        assert!(!me.can_serialize_fmu_state);
        assert_eq!(
            md.derivatives,
            [Unknown {
                variable: 6,
                dependencies: Some(vec![0, 5])
            }]
        );
        assert_eq!(md.variables[6].derivative, Some(5), "0-based: der(x) of x");
        assert_eq!(md.variables[5].derivative, None);
        assert_eq!(md.outputs.len(), 2, "Derivatives are not outputs");

        let err = parse(&xml.replace("derivative=\"6\"", "derivative=\"60\""))
            .unwrap_err()
            .to_string();
        assert!(err.contains("derivative=\"60\""), "{err}");
        let err = parse(&xml.replace(r#" derivative="6""#, ""))
            .unwrap_err()
            .to_string();
        assert!(err.contains("no `derivative` attribute"), "{err}");
    }

    #[test]
    fn model_exchange_only_has_no_co_simulation() {
        let xml = XML.replace(
            r#"<CoSimulation modelIdentifier="Gain" canHandleVariableCommunicationStepSize="true"/>"#,
            r#"<ModelExchange modelIdentifier="Gain"/>"#,
        );
        let md = parse(&xml).unwrap();
        assert!(md.co_simulation.is_none());
        assert_eq!(md.model_exchange.unwrap().model_identifier, "Gain");
    }
}

//! The vocabulary of `modelDescription.xml` (FMI 2.0.4, section 2.2.7) and its rules:
//! which `initial` a causality/variability pair allows, which one it defaults to,
//! and which variables an importer may set before initialization.

/// `causality` of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    /// An independent parameter, set by the importer.
    Parameter,
    /// A parameter computed by the FMU from other parameters.
    CalculatedParameter,
    /// A value the importer feeds in.
    Input,
    /// A value the FMU computes for the importer.
    Output,
    /// A value inside the model, possibly readable.
    Local,
    /// The independent variable (time).
    Independent,
}

/// `variability` of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialization.
    Fixed,
    /// Changes only at events set by the importer.
    Tunable,
    /// Changes only at events.
    Discrete,
    /// May change at any time.
    Continuous,
}

/// `initial` of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    /// Initialized with the start value.
    Exact,
    /// The start value is a guess for an iteration.
    Approx,
    /// Computed during initialization.
    Calculated,
}

/// The type element of a scalar variable. Enumerations are exchanged as Integers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `<Real>`: `fmi2Real` (`f64`).
    Real,
    /// `<Integer>`: `fmi2Integer` (`i32`).
    Integer,
    /// `<Boolean>`: `fmi2Boolean`.
    Boolean,
    /// `<String>`: `fmi2String`.
    String,
    /// `<Enumeration>`: an `fmi2Integer` at the API.
    Enumeration,
}

/// `as_str` and `parse` from one table of (variant, XML text) pairs, so that the
/// writer's and the reader's spelling cannot differ. Exported for the `fmi3` crate's
/// enums, which follow the same pattern.
#[doc(hidden)]
#[macro_export]
macro_rules! xml_names {
    ($type:ident { $($variant:ident => $text:literal),* $(,)? }) => {
        impl $type {
            /// The attribute value (or element name) in `modelDescription.xml`.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($type::$variant => $text,)*
                }
            }

            /// The value for an attribute value (or element name), if it is one.
            pub fn parse(text: &str) -> Option<Self> {
                match text {
                    $($text => Some($type::$variant),)*
                    _ => None,
                }
            }
        }

        impl std::fmt::Display for $type {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

xml_names!(Causality {
    Parameter => "parameter",
    CalculatedParameter => "calculatedParameter",
    Input => "input",
    Output => "output",
    Local => "local",
    Independent => "independent",
});

xml_names!(Variability {
    Constant => "constant",
    Fixed => "fixed",
    Tunable => "tunable",
    Discrete => "discrete",
    Continuous => "continuous",
});

xml_names!(Initial {
    Exact => "exact",
    Approx => "approx",
    Calculated => "calculated",
});

xml_names!(VarType {
    Real => "Real",
    Integer => "Integer",
    Boolean => "Boolean",
    String => "String",
    Enumeration => "Enumeration",
});

/// The values of `initial` the standard allows for a causality/variability pair, the
/// default first. `None`: the pair itself is not allowed. An empty slice: the pair is
/// allowed but `initial` must not be given (inputs, the independent variable).
pub fn allowed_initials(
    causality: Causality,
    variability: Variability,
) -> Option<&'static [Initial]> {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    match (causality, variability) {
        (C::Parameter, V::Fixed | V::Tunable) => Some(&[I::Exact]),
        (C::CalculatedParameter, V::Fixed | V::Tunable) => Some(&[I::Calculated, I::Approx]),
        (C::Input, V::Discrete | V::Continuous) => Some(&[]),
        (C::Output | C::Local, V::Constant) => Some(&[I::Exact]),
        (C::Local, V::Fixed | V::Tunable) => Some(&[I::Calculated, I::Approx]),
        (C::Output | C::Local, V::Discrete | V::Continuous) => {
            Some(&[I::Calculated, I::Exact, I::Approx])
        }
        (C::Independent, V::Continuous) => Some(&[]),
        _ => None,
    }
}

impl Initial {
    /// The `initial` the standard assumes when the attribute is absent: `None` for
    /// inputs and the independent variable (which have no `initial`) and for pairs the
    /// standard does not allow.
    pub fn default_for(causality: Causality, variability: Variability) -> Option<Initial> {
        allowed_initials(causality, variability).and_then(|a| a.first().copied())
    }

    /// The declared `initial`, else the default for the pair.
    pub fn effective(
        declared: Option<Initial>,
        causality: Causality,
        variability: Variability,
    ) -> Option<Initial> {
        declared.or_else(|| Initial::default_for(causality, variability))
    }
}

/// Whether an importer may set a variable with `fmi2Set*` before
/// `fmi2ExitInitializationMode` (FMI 2.0.4, section 3.2.3 and 4.2.4): every input,
/// and every non-constant variable whose `initial` (declared or default) is `exact`
/// or `approx`. The independent variable never.
pub fn settable_before_initialization(
    causality: Causality,
    variability: Variability,
    declared_initial: Option<Initial>,
) -> bool {
    match causality {
        Causality::Input => true,
        Causality::Independent => false,
        _ => {
            variability != Variability::Constant
                && matches!(
                    Initial::effective(declared_initial, causality, variability),
                    Some(Initial::Exact | Initial::Approx)
                )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for c in [
            Causality::Parameter,
            Causality::CalculatedParameter,
            Causality::Input,
            Causality::Output,
            Causality::Local,
            Causality::Independent,
        ] {
            assert_eq!(Causality::parse(c.as_str()), Some(c));
        }
        assert_eq!(Variability::parse("tunable"), Some(Variability::Tunable));
        assert_eq!(Initial::parse("approx"), Some(Initial::Approx));
        assert_eq!(VarType::parse("Enumeration"), Some(VarType::Enumeration));
        assert_eq!(Causality::parse("Output"), None);
        assert_eq!(VarType::Real.to_string(), "Real");
    }

    #[test]
    fn defaults_and_settability_follow_the_standard() {
        use Causality as C;
        use Variability as V;
        assert_eq!(
            Initial::default_for(C::Parameter, V::Fixed),
            Some(Initial::Exact)
        );
        assert_eq!(
            Initial::default_for(C::Output, V::Continuous),
            Some(Initial::Calculated)
        );
        assert_eq!(
            Initial::default_for(C::Local, V::Constant),
            Some(Initial::Exact)
        );
        assert_eq!(Initial::default_for(C::Input, V::Continuous), None);
        // Not an allowed pair: no default.
        assert_eq!(Initial::default_for(C::Parameter, V::Continuous), None);
        assert!(settable_before_initialization(
            C::Input,
            V::Continuous,
            None
        ));
        assert!(settable_before_initialization(
            C::Parameter,
            V::Tunable,
            None
        ));
        assert!(!settable_before_initialization(
            C::Output,
            V::Continuous,
            None
        ));
        assert!(settable_before_initialization(
            C::Output,
            V::Continuous,
            Some(Initial::Exact)
        ));
        assert!(!settable_before_initialization(C::Local, V::Constant, None));
        assert!(!settable_before_initialization(
            C::Independent,
            V::Continuous,
            None
        ));
    }
}

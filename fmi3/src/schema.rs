//! The vocabulary of an FMI 3.0 `modelDescription.xml` (FMI 3.0, section 2.4.7): the
//! variable types, the causalities and the dependency kinds. Variability and
//! `initial` have the same spelling and rules as in FMI 2.0 and are the `fmi2` crate's;
//! FMI 3.0's structural parameters follow the rules of parameters.

pub use fmi2::schema::{Initial, Variability};

/// `causality` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    /// A parameter that changes the structure of the model (an array size).
    StructuralParameter,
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

fmi2::xml_names!(Causality {
    StructuralParameter => "structuralParameter",
    Parameter => "parameter",
    CalculatedParameter => "calculatedParameter",
    Input => "input",
    Output => "output",
    Local => "local",
    Independent => "independent",
});

impl Causality {
    /// The FMI 2.0 causality with the same rules (a structural parameter is a
    /// parameter there).
    pub fn fmi2_rules(self) -> fmi2::schema::Causality {
        use fmi2::schema::Causality as C2;
        match self {
            Causality::StructuralParameter | Causality::Parameter => C2::Parameter,
            Causality::CalculatedParameter => C2::CalculatedParameter,
            Causality::Input => C2::Input,
            Causality::Output => C2::Output,
            Causality::Local => C2::Local,
            Causality::Independent => C2::Independent,
        }
    }

    /// The FMI 3.0 causality of an FMI 2.0 one.
    pub fn from_fmi2(causality: fmi2::schema::Causality) -> Causality {
        use fmi2::schema::Causality as C2;
        match causality {
            C2::Parameter => Causality::Parameter,
            C2::CalculatedParameter => Causality::CalculatedParameter,
            C2::Input => Causality::Input,
            C2::Output => Causality::Output,
            C2::Local => Causality::Local,
            C2::Independent => Causality::Independent,
        }
    }
}

/// The type element of a variable: one per C type of the API, and the clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `<Float32>`: `fmi3Float32`.
    Float32,
    /// `<Float64>`: `fmi3Float64`.
    Float64,
    /// `<Int8>`.
    Int8,
    /// `<UInt8>`.
    UInt8,
    /// `<Int16>`.
    Int16,
    /// `<UInt16>`.
    UInt16,
    /// `<Int32>`.
    Int32,
    /// `<UInt32>`.
    UInt32,
    /// `<Int64>`.
    Int64,
    /// `<UInt64>`.
    UInt64,
    /// `<Boolean>`: `fmi3Boolean` (C `bool`).
    Boolean,
    /// `<String>`.
    String,
    /// `<Binary>`: bytes with a separate length.
    Binary,
    /// `<Enumeration>`: an `fmi3Int64` at the API.
    Enumeration,
    /// `<Clock>`: `fmi3Clock`.
    Clock,
}

fmi2::xml_names!(VarType {
    Float32 => "Float32",
    Float64 => "Float64",
    Int8 => "Int8",
    UInt8 => "UInt8",
    Int16 => "Int16",
    UInt16 => "UInt16",
    Int32 => "Int32",
    UInt32 => "UInt32",
    Int64 => "Int64",
    UInt64 => "UInt64",
    Boolean => "Boolean",
    String => "String",
    Binary => "Binary",
    Enumeration => "Enumeration",
    Clock => "Clock",
});

impl VarType {
    /// Every type, in the order of the standard's getters.
    pub const ALL: [VarType; 15] = [
        VarType::Float32,
        VarType::Float64,
        VarType::Int8,
        VarType::UInt8,
        VarType::Int16,
        VarType::UInt16,
        VarType::Int32,
        VarType::UInt32,
        VarType::Int64,
        VarType::UInt64,
        VarType::Boolean,
        VarType::String,
        VarType::Binary,
        VarType::Enumeration,
        VarType::Clock,
    ];

    /// The integer range of an integer type (Enumeration: `Int64`'s), else `None`.
    pub fn integer_range(self) -> Option<(i128, i128)> {
        Some(match self {
            VarType::Int8 => (i8::MIN.into(), i8::MAX.into()),
            VarType::UInt8 => (0, u8::MAX.into()),
            VarType::Int16 => (i16::MIN.into(), i16::MAX.into()),
            VarType::UInt16 => (0, u16::MAX.into()),
            VarType::Int32 => (i32::MIN.into(), i32::MAX.into()),
            VarType::UInt32 => (0, u32::MAX.into()),
            VarType::Int64 | VarType::Enumeration => (i64::MIN.into(), i64::MAX.into()),
            VarType::UInt64 => (0, u64::MAX.into()),
            _ => return None,
        })
    }

    /// The type element that declares a type of this kind in `<TypeDefinitions>`
    /// (`Float64Type`).
    pub fn type_definition_element(self) -> &'static str {
        match self {
            VarType::Float32 => "Float32Type",
            VarType::Float64 => "Float64Type",
            VarType::Int8 => "Int8Type",
            VarType::UInt8 => "UInt8Type",
            VarType::Int16 => "Int16Type",
            VarType::UInt16 => "UInt16Type",
            VarType::Int32 => "Int32Type",
            VarType::UInt32 => "UInt32Type",
            VarType::Int64 => "Int64Type",
            VarType::UInt64 => "UInt64Type",
            VarType::Boolean => "BooleanType",
            VarType::String => "StringType",
            VarType::Binary => "BinaryType",
            VarType::Enumeration => "EnumerationType",
            VarType::Clock => "ClockType",
        }
    }
}

/// The values of `initial` the standard allows for a causality/variability pair, the
/// default first (FMI 2.0's rules, with structural parameters as parameters).
pub fn allowed_initials(
    causality: Causality,
    variability: Variability,
) -> Option<&'static [Initial]> {
    fmi2::schema::allowed_initials(causality.fmi2_rules(), variability)
}

/// The `dependenciesKind` of a `ModelStructure` entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DependencyKind {
    /// The unknown depends on the known in some way.
    Dependent,
    /// Only through a constant factor.
    Constant,
    /// Through a factor that is fixed after initialization.
    Fixed,
    /// Through a factor that changes only at events set by the importer.
    Tunable,
    /// Through a factor that changes only at events.
    Discrete,
}

fmi2::xml_names!(DependencyKind {
    Dependent => "dependent",
    Constant => "constant",
    Fixed => "fixed",
    Tunable => "tunable",
    Discrete => "discrete",
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for t in VarType::ALL {
            assert_eq!(VarType::parse(t.as_str()), Some(t));
            assert_eq!(
                t.type_definition_element().strip_suffix("Type"),
                Some(t.as_str())
            );
        }
        assert_eq!(
            Causality::parse("structuralParameter"),
            Some(Causality::StructuralParameter)
        );
        assert_eq!(VarType::parse("Real"), None);
        assert_eq!(DependencyKind::parse("fixed"), Some(DependencyKind::Fixed));
    }

    #[test]
    fn structural_parameters_follow_the_parameter_rules() {
        assert_eq!(
            allowed_initials(Causality::StructuralParameter, Variability::Fixed),
            Some(&[Initial::Exact][..])
        );
        assert_eq!(
            allowed_initials(Causality::Parameter, Variability::Continuous),
            None
        );
        assert_eq!(VarType::UInt64.integer_range(), Some((0, u64::MAX as i128)));
        assert_eq!(VarType::Float32.integer_range(), None);
    }
}

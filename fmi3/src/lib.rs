//! The FMI 3.0 vocabulary, on the pattern of the `fmi2` crate and shared the same way
//! by the exporter (`fmu-export`, `modelDescription`) and the importer (`fmi-import`):
//!
//! - [`ffi`]: the C types and constants of `fmi3PlatformTypes.h` and
//!   `fmi3FunctionTypes.h`, the signature of every function as a function-pointer type
//!   named as in the header (`fmi3DoStepTYPE`), and [`fmi3_functions!`], the one list
//!   of all 75 functions with their symbols and signatures, grouped by interface.
//! - [`schema`]: the variable types, causalities and dependency kinds of an FMI 3.0
//!   `modelDescription.xml`. Variability and `initial` are spelled and ruled as in
//!   FMI 2.0, so they are the `fmi2` crate's.

pub mod ffi;
pub mod schema;

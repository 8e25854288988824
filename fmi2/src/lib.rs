//! The FMI 2.0 vocabulary, written once and shared by the exporter (`fmu-export`,
//! `modelDescription`) and the importer (`fmi-import`):
//!
//! - [`ffi`]: the C types and constants of `fmi2TypesPlatform.h` and
//!   `fmi2FunctionTypes.h`, the callback and event-info structs, the signature of
//!   every function as a function-pointer type named as in the header
//!   (`fmi2DoStepTYPE`), and [`fmi2_functions!`], the one list of all 44 functions
//!   with their symbols and signatures. The importer builds its symbol table from that
//!   list; the exporter checks every function it exports against it
//!   ([`assert_exports!`]), so a signature cannot drift on one side only.
//! - [`schema`]: `causality`, `variability`, `initial` and the variable types of
//!   `modelDescription.xml`, with their rules: which `initial` a
//!   causality/variability pair allows and defaults to, and which variables an
//!   importer may set before initialization. The XML writer and the XML reader both
//!   use them.
//!
//! Why a crate of our own and not `fmi-sys`: that crate generates its bindings with
//! bindgen, which needs libclang at build time; the FMI 2.0 ABI is small and fixed,
//! and written here against the standard's headers.

pub mod ffi;
pub mod schema;

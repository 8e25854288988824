//! The sampled controller of An and Choi (1995) as an FMI 2.0 Co-Simulation FMU.
//!
//! [`NonlinearController`] wraps [`pendulum_model::control::SampledController`] in a
//! variable table ([`model::VARIABLES`]); the table generates `modelDescription.xml`,
//! the GUID and the documentation, and drives get/set. The library exports the FMI 2.0
//! C API for it (see `fmu_export::export_fmi2!`).

pub mod model;

pub use model::NonlinearController;

fmu_export::export_fmi2!(model::NonlinearController);

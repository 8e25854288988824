//! The FMI 3.0 build of `controller-fmu`: the same variable table and equations
//! (`controller-fmu/src/model.rs`, compiled into this library too), exported through the
//! FMI 3.0 API (see `fmu_export::export_fmi3!`).
//!
//! Why a crate of its own and not a cargo feature of `controller-fmu`: each archive's
//! binary must export only its own standard's functions, and the FMI 2.0 symbols are
//! defined in `controller-fmu`'s library. Linking that library here would export them
//! from this binary too, and a feature that removed them would be switched on for the
//! FMI 2.0 build as well whenever cargo builds both together (features unify). The
//! model source is therefore included by path, not linked.

#[path = "../../src/model.rs"]
pub mod model;

pub use model::NonlinearController;

fmu_export::export_fmi3!(model::NonlinearController);

//! The FMI 2.0 Co-Simulation instance the FMU benchmarks call through the C ABI,
//! written once and included by path (`#[path = ...] mod`) by each FMU crate's
//! benchmarks, which call the model's own exported `fmi2*` symbols.

use fmu_export::ffi2::{fmi2CallbackFunctions, fmi2Component, fmi2InstantiateTYPE};

/// A Co-Simulation instance named "bench" of the model whose GUID is `guid`, from
/// `instantiate` (the model's `fmi2Instantiate`), with a logger that discards every
/// message: FMI 2.0 requires one, and no call of a benchmark fails. The callbacks
/// live in the returned box, as long as the instance does.
pub fn instantiate(
    instantiate: fmi2InstantiateTYPE,
    guid: &str,
) -> (fmi2Component, Box<fmi2CallbackFunctions>) {
    let guid = std::ffi::CString::new(guid).expect("a GUID has no NUL");
    let callbacks = Box::new(fmi2CallbackFunctions {
        logger: Some(fmu_export::ffi2::discarding_logger()),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    });
    // SAFETY: `instantiate` is an `fmi2Instantiate`; the strings and the callbacks are
    // valid for the call, and the callbacks stay valid as long as the instance.
    let component = unsafe {
        instantiate(
            c"bench".as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            &*callbacks,
            0,
            0,
        )
    };
    assert!(!component.is_null(), "fmi2Instantiate returned NULL");
    (component, callbacks)
}

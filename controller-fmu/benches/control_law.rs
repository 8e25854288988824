//! One evaluation of the controller's `u`: directly on the model, and through the
//! exported C functions (`fmi2SetReal` of theta and z, then `fmi2GetReal` of u).
//!
//! Run: `cargo bench -p controller-fmu --bench control_law`

use controller_fmu::model::VARIABLES;
use criterion::{Criterion, criterion_group, criterion_main};
use model_description::value_reference;
use pendulum_model::control::{ControllerConfig, SampledController};
use std::hint::black_box;

#[path = "../../fmu-export/support/bench_instance.rs"]
mod bench_instance;

fn direct(c: &mut Criterion) {
    let mut controller = SampledController::new(ControllerConfig::default());
    controller.complete_sample(0.3, 0.01);
    c.bench_function("controller u, direct", |b| {
        b.iter(|| black_box(controller.applied_output(black_box(0.29), black_box(0.011))))
    });
}

fn through_c_abi(c: &mut Criterion) {
    use fmu_export::ffi2::FMI2_OK;
    let (component, _callbacks) = bench_instance::instantiate(
        controller_fmu::fmi2Instantiate,
        fmu_export::model_guid::<controller_fmu::NonlinearController>(),
    );
    // SAFETY: the component is used as the standard says and freed at the end.
    unsafe {
        assert_eq!(
            controller_fmu::fmi2EnterInitializationMode(component),
            FMI2_OK
        );
        assert_eq!(
            controller_fmu::fmi2ExitInitializationMode(component),
            FMI2_OK
        );
        let inputs = [
            value_reference(VARIABLES, "theta"),
            value_reference(VARIABLES, "z"),
        ];
        let output = [value_reference(VARIABLES, "u")];
        let first = [0.3, 0.01];
        assert_eq!(
            controller_fmu::fmi2SetReal(component, inputs.as_ptr(), 2, first.as_ptr()),
            FMI2_OK
        );
        assert_eq!(controller_fmu::fmi2DoStep(component, 0.0, 0.02, 1), FMI2_OK);
        let measured = [0.29, 0.011];
        let mut u = [0.0];
        c.bench_function(
            "controller u, through the C ABI (set theta, z; get u)",
            |b| {
                b.iter(|| {
                    controller_fmu::fmi2SetReal(
                        component,
                        inputs.as_ptr(),
                        2,
                        black_box(measured.as_ptr()),
                    );
                    controller_fmu::fmi2GetReal(component, output.as_ptr(), 1, u.as_mut_ptr());
                    black_box(u[0])
                })
            },
        );
        controller_fmu::fmi2FreeInstance(component);
    }
}

criterion_group!(benches, direct, through_c_abi);
criterion_main!(benches);

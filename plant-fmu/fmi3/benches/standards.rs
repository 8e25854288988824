//! One closed-loop exchange of the plant through each standard's C API, in one run:
//! set `u`, one 20 ms step, read the four states, as a master does at every
//! communication point. The FMI 3.0 build should cost what the FMI 2.0 build costs.
//!
//! Run: `cargo bench -p plant-fmu3 --bench standards`

use criterion::{Criterion, criterion_group, criterion_main};
use model_description::value_reference;
use plant_fmu3::model::VARIABLES;
use std::hint::black_box;

#[path = "../../../fmu-export/support/bench_instance.rs"]
mod bench_instance;

const STEP: f64 = 0.02;
/// Value references of the input and of the four states, from the table (the same in
/// both standards).
const U: u32 = value_reference(VARIABLES, "u");
const OUTPUTS: [u32; 4] = [
    value_reference(VARIABLES, "theta"),
    value_reference(VARIABLES, "theta_dot"),
    value_reference(VARIABLES, "z"),
    value_reference(VARIABLES, "z_dot"),
];

fn fmi2(c: &mut Criterion) {
    use fmu_export::ffi2::FMI2_OK;
    let (component, _callbacks) = bench_instance::instantiate(
        plant_fmu::fmi2Instantiate,
        fmu_export::model_guid::<plant_fmu::InvertedPendulum>(),
    );
    // SAFETY: the component is used as the standard says and freed at the end.
    unsafe {
        assert_eq!(
            plant_fmu::fmi2SetupExperiment(component, 0, 0.0, 0.0, 0, 0.0),
            FMI2_OK
        );
        assert_eq!(plant_fmu::fmi2EnterInitializationMode(component), FMI2_OK);
        assert_eq!(plant_fmu::fmi2ExitInitializationMode(component), FMI2_OK);
        let mut k: u64 = 0;
        let mut x = [0.0; 4];
        c.bench_function("plant exchange + 20 ms step, FMI 2.0", |b| {
            b.iter(|| {
                let t = k as f64 * STEP;
                k += 1;
                let u = [black_box(0.0)];
                assert_eq!(
                    plant_fmu::fmi2SetReal(component, [U].as_ptr(), 1, u.as_ptr()),
                    FMI2_OK
                );
                assert_eq!(plant_fmu::fmi2DoStep(component, t, STEP, 1), FMI2_OK);
                assert_eq!(
                    plant_fmu::fmi2GetReal(component, OUTPUTS.as_ptr(), 4, x.as_mut_ptr()),
                    FMI2_OK
                );
                black_box(x)
            })
        });
        plant_fmu::fmi2FreeInstance(component);
    }
}

fn fmi3(c: &mut Criterion) {
    use fmu_export::fmi3::ffi::FMI3_OK;
    let token = std::ffi::CString::new(fmu_export::model_guid::<plant_fmu3::InvertedPendulum>())
        .expect("a token has no NUL");
    // SAFETY: valid strings; the instance is used as the standard says and freed.
    unsafe {
        let instance = plant_fmu3::fmi3InstantiateCoSimulation(
            c"bench".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        );
        assert!(!instance.is_null());
        assert_eq!(
            plant_fmu3::fmi3EnterInitializationMode(instance, false, 0.0, 0.0, false, 0.0),
            FMI3_OK
        );
        assert_eq!(plant_fmu3::fmi3ExitInitializationMode(instance), FMI3_OK);
        let mut k: u64 = 0;
        let mut x = [0.0; 4];
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        c.bench_function("plant exchange + 20 ms step, FMI 3.0", |b| {
            b.iter(|| {
                let t = k as f64 * STEP;
                k += 1;
                let u = [black_box(0.0)];
                assert_eq!(
                    plant_fmu3::fmi3SetFloat64(instance, [U].as_ptr(), 1, u.as_ptr(), 1),
                    FMI3_OK
                );
                assert_eq!(
                    plant_fmu3::fmi3DoStep(
                        instance,
                        t,
                        STEP,
                        true,
                        &mut event,
                        &mut terminate,
                        &mut early,
                        &mut last
                    ),
                    FMI3_OK
                );
                assert_eq!(
                    plant_fmu3::fmi3GetFloat64(instance, OUTPUTS.as_ptr(), 4, x.as_mut_ptr(), 4),
                    FMI3_OK
                );
                black_box(x)
            })
        });
        plant_fmu3::fmi3FreeInstance(instance);
    }
}

criterion_group!(benches, fmi2, fmi3, fmi2, fmi3);
criterion_main!(benches);

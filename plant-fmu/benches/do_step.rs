//! One 20 ms plant step at the default accuracy: called directly on the model, and
//! called through the exported C function `fmi2DoStep`.
//!
//! Run: `cargo bench -p plant-fmu --bench do_step`

use criterion::{Criterion, criterion_group, criterion_main};
use model_description::value_reference;
use pendulum_model::PlantParams;
use pendulum_model::plant::{CartPendulum, State};
use std::hint::black_box;

#[path = "../../fmu-export/support/bench_instance.rs"]
mod bench_instance;

const STEP: f64 = 0.02;
const THETA0: u32 = value_reference(plant_fmu::model::VARIABLES, "theta0");
const U: u32 = value_reference(plant_fmu::model::VARIABLES, "u");

fn direct(c: &mut Criterion) {
    let mut plant = CartPendulum::new(
        PlantParams::TABLE_1,
        State {
            theta: 0.1,
            ..State::default()
        },
    );
    c.bench_function("plant doStep 20 ms, direct", |b| {
        b.iter(|| black_box(plant.advance(black_box(0.5), STEP)))
    });
}

fn through_c_abi(c: &mut Criterion) {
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
        let theta0 = [0.1];
        assert_eq!(
            plant_fmu::fmi2SetReal(component, [THETA0].as_ptr(), 1, theta0.as_ptr()),
            FMI2_OK
        );
        assert_eq!(plant_fmu::fmi2EnterInitializationMode(component), FMI2_OK);
        assert_eq!(plant_fmu::fmi2ExitInitializationMode(component), FMI2_OK);
        let u = [0.5];
        assert_eq!(
            plant_fmu::fmi2SetReal(component, [U].as_ptr(), 1, u.as_ptr()),
            FMI2_OK
        );
        let mut k: u64 = 0;
        c.bench_function("plant doStep 20 ms, through the C ABI", |b| {
            b.iter(|| {
                let t = k as f64 * STEP;
                k += 1;
                let status = plant_fmu::fmi2DoStep(component, black_box(t), STEP, 1);
                assert_eq!(status, FMI2_OK);
            })
        });
        plant_fmu::fmi2FreeInstance(component);
    }
}

criterion_group!(benches, direct, through_c_abi);
criterion_main!(benches);

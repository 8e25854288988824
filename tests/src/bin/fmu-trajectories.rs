//! `fmu-trajectories --fmi2|--fmi3 PLANT.fmu CONTROLLER.fmu`: runs the plant open loop
//! and the plant under the controller through the binaries of the platform it runs on,
//! as `cosim` runs them, and prints every value at every communication point as the
//! bit pattern of the `f64`, so that two runs compare exactly.
//!
//! Built for Linux and, cross-compiled, for Windows: `tests/dist.rs` runs it natively
//! (the `.so` in the archives) and under Wine (the `.dll`) on the same archives and
//! requires identical output.
//!
//! The runs follow `cosim`'s master: a fixed 20 ms communication step on an integer
//! nanosecond grid (`t_k = k * 20 000 000 ns`, turned into seconds only at the call);
//! each instance set up with start and stop time, its start values set, then
//! initialized; at each point the connections in dependency order (plant `theta`, `z`
//! into the controller, the controller's `u` into the plant), the outputs read, and
//! then every instance stepped from `t_k`.
//!
//! - open loop: the plant alone from `theta0 = 0.1` rad with `u = 0`, 10 s;
//! - closed loop: the default scenario, the plant from `theta0 = 1.0` rad under the
//!   nonlinear controller, 10 s.

use fmu_tests::fmi3::{self, Fmi3Api};
use fmu_tests::{FMI2_OK, Fmi2Api, Fmu, Instance, PLATFORM, status_name};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::process::ExitCode;

const STEP_NS: u64 = 20_000_000;
const STEPS: u64 = 500;
const STOP: f64 = 10.0;
/// The plant's outputs recorded at every point.
const PLANT_OUTPUTS: [&str; 4] = ["theta", "theta_dot", "z", "z_dot"];

fn seconds(nanos: u64) -> f64 {
    nanos as f64 / 1e9
}

/// What the runs need of a Co-Simulation instance, in either standard.
trait Slave {
    fn vr(&self, name: &str) -> u32;
    /// Set up the experiment (0 to [`STOP`]), set the start values, initialize.
    fn start(&self, reals: &[(&str, f64)], flags: &[(&str, bool)]);
    fn set(&self, vrs: &[u32], values: &[f64]);
    fn get(&self, vrs: &[u32]) -> Vec<f64>;
    fn step(&self, t: f64, h: f64);
}

struct Fmi2Slave<'a> {
    fmu: &'a Fmu,
    instance: Instance<'a>,
}

#[track_caller]
fn ok2(instance: &Instance, call: &str, status: i32) {
    assert_eq!(
        status,
        FMI2_OK,
        "{}: {call} returned {}; log {:?}",
        instance.name,
        status_name(status),
        instance.log.records()
    );
}

impl Slave for Fmi2Slave<'_> {
    fn vr(&self, name: &str) -> u32 {
        self.fmu.vr(name)
    }

    fn start(&self, reals: &[(&str, f64)], flags: &[(&str, bool)]) {
        let i = &self.instance;
        ok2(
            i,
            "fmi2SetupExperiment",
            i.setup_experiment(0.0, Some(STOP)),
        );
        for (name, value) in reals {
            ok2(i, "fmi2SetReal", i.set_real(&[self.vr(name)], &[*value]));
        }
        for (name, value) in flags {
            ok2(
                i,
                "fmi2SetBoolean",
                i.set_boolean(&[self.vr(name)], &[i32::from(*value)]),
            );
        }
        ok2(
            i,
            "fmi2EnterInitializationMode",
            i.enter_initialization_mode(),
        );
        ok2(
            i,
            "fmi2ExitInitializationMode",
            i.exit_initialization_mode(),
        );
    }

    fn set(&self, vrs: &[u32], values: &[f64]) {
        ok2(
            &self.instance,
            "fmi2SetReal",
            self.instance.set_real(vrs, values),
        );
    }

    fn get(&self, vrs: &[u32]) -> Vec<f64> {
        let (status, values) = self.instance.get_real(vrs);
        ok2(&self.instance, "fmi2GetReal", status);
        values
    }

    fn step(&self, t: f64, h: f64) {
        ok2(&self.instance, "fmi2DoStep", self.instance.do_step(t, h));
    }
}

struct Fmi3Slave<'a> {
    fmu: &'a fmi3::Fmu,
    instance: fmi3::Instance<'a>,
}

impl Slave for Fmi3Slave<'_> {
    fn vr(&self, name: &str) -> u32 {
        self.fmu.vr(name)
    }

    fn start(&self, reals: &[(&str, f64)], flags: &[(&str, bool)]) {
        for (name, value) in reals {
            self.instance.set_float64(&[self.vr(name)], &[*value]);
        }
        for (name, value) in flags {
            self.instance.set_boolean(&[self.vr(name)], &[*value]);
        }
        self.instance.enter_initialization_mode(0.0, STOP);
        self.instance.exit_initialization_mode();
    }

    fn set(&self, vrs: &[u32], values: &[f64]) {
        self.instance.set_float64(vrs, values);
    }

    fn get(&self, vrs: &[u32]) -> Vec<f64> {
        self.instance.get_float64(vrs)
    }

    fn step(&self, t: f64, h: f64) {
        self.instance.do_step(t, h);
    }
}

/// One line: the point's index, then every value as its 16 hex digits.
fn row(out: &mut String, k: u64, values: &[f64]) {
    let _ = write!(out, "{k}");
    for v in values {
        let _ = write!(out, " {:016x}", v.to_bits());
    }
    out.push('\n');
}

/// The plant alone: `t theta theta_dot z z_dot` at every point.
fn open_loop(plant: &dyn Slave, out: &mut String) {
    plant.start(&[("theta0", 0.1)], &[]);
    let outputs: Vec<u32> = PLANT_OUTPUTS.iter().map(|n| plant.vr(n)).collect();
    out.push_str("open loop: t theta theta_dot z z_dot\n");
    for k in 0..=STEPS {
        let t = seconds(k * STEP_NS);
        let mut values = vec![t];
        values.extend(plant.get(&outputs));
        row(out, k, &values);
        if k < STEPS {
            plant.step(t, seconds(STEP_NS));
        }
    }
}

/// The plant under the controller: `t theta theta_dot z z_dot u` at every point.
fn closed_loop(plant: &dyn Slave, controller: &dyn Slave, out: &mut String) {
    plant.start(&[("theta0", 1.0)], &[]);
    controller.start(&[], &[("nonlinear", true)]);
    let outputs: Vec<u32> = PLANT_OUTPUTS.iter().map(|n| plant.vr(n)).collect();
    let measured = [plant.vr("theta"), plant.vr("z")];
    let controller_inputs = [controller.vr("theta"), controller.vr("z")];
    let (u_out, u_in) = (controller.vr("u"), plant.vr("u"));
    out.push_str("closed loop: t theta theta_dot z z_dot u\n");
    for k in 0..=STEPS {
        let t = seconds(k * STEP_NS);
        controller.set(&controller_inputs, &plant.get(&measured));
        let u = controller.get(&[u_out]);
        plant.set(&[u_in], &u);
        let mut values = vec![t];
        values.extend(plant.get(&outputs));
        values.extend(u);
        row(out, k, &values);
        if k < STEPS {
            plant.step(t, seconds(STEP_NS));
            controller.step(t, seconds(STEP_NS));
        }
    }
}

fn run_fmi2(plant_path: &Path, controller_path: &Path) -> Result<String, String> {
    let plant_fmu = Fmu::unpack_file(plant_path)?;
    let controller_fmu = Fmu::unpack_file(controller_path)?;
    let plant_api = Fmi2Api::load(&plant_fmu.library_path)?;
    let controller_api = Fmi2Api::load(&controller_fmu.library_path)?;
    let mut out = String::new();
    let slave = |api, fmu| Fmi2Slave {
        fmu,
        instance: Instance::new(api, fmu, "plant"),
    };
    open_loop(&slave(&plant_api, &plant_fmu), &mut out);
    closed_loop(
        &slave(&plant_api, &plant_fmu),
        &Fmi2Slave {
            fmu: &controller_fmu,
            instance: Instance::new(&controller_api, &controller_fmu, "controller"),
        },
        &mut out,
    );
    Ok(out)
}

fn run_fmi3(plant_path: &Path, controller_path: &Path) -> Result<String, String> {
    let plant_fmu = fmi3::Fmu::unpack_file(plant_path)?;
    let controller_fmu = fmi3::Fmu::unpack_file(controller_path)?;
    let plant_api = Fmi3Api::load(&plant_fmu.library_path)?;
    let controller_api = Fmi3Api::load(&controller_fmu.library_path)?;
    let mut out = String::new();
    let slave = |api, fmu, name| Fmi3Slave {
        fmu,
        instance: fmi3::Instance::co_simulation(api, fmu, name),
    };
    open_loop(&slave(&plant_api, &plant_fmu, "plant"), &mut out);
    closed_loop(
        &slave(&plant_api, &plant_fmu, "plant"),
        &slave(&controller_api, &controller_fmu, "controller"),
        &mut out,
    );
    Ok(out)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.as_slice() {
        [flag, plant, controller] if flag == "--fmi2" => {
            run_fmi2(Path::new(plant), Path::new(controller))
        }
        [flag, plant, controller] if flag == "--fmi3" => {
            run_fmi3(Path::new(plant), Path::new(controller))
        }
        _ => {
            eprintln!("usage: fmu-trajectories --fmi2|--fmi3 PLANT.fmu CONTROLLER.fmu");
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(text) => {
            eprintln!(
                "fmu-trajectories: ran the {} binaries",
                if args[0] == "--fmi2" {
                    PLATFORM.fmi2_binaries
                } else {
                    PLATFORM.fmi3_binaries
                }
            );
            let mut stdout = std::io::stdout().lock();
            match stdout
                .write_all(text.as_bytes())
                .and_then(|()| stdout.flush())
            {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: cannot write the trajectories: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

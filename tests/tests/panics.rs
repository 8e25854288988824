//! A Rust panic inside an FMU is caught at the C boundary, in both standards, on the
//! main thread and on a thread of the importer's: the call returns an error status and
//! logs the panic's message, the instance goes to the Error state (the getters and
//! reset remain), a reset makes it usable again, and another instance of the same
//! library is not disturbed.
//!
//! The shipped FMUs cannot be made to panic from outside, so these tests drive the
//! test-only fixture `examples/panicking_fmu.rs`, built with the same export layer. They
//! run on Linux and, with the rest of these tests cross-compiled for Windows, under Wine
//! (`cargo xtask test`): there the fixture is a DLL built with the same cross toolchain
//! and `panic_unwind` as the Windows FMUs.

use fmu_tests::fmi3::{self, FMI3_ERROR, FMI3_OK, Fmi3Api};
use fmu_tests::*;
use libloading::Library;
use std::ffi::{CStr, CString, c_char};
use std::path::PathBuf;

const H: f64 = 0.02;
/// The fixture's `x` and `panic_at` (value references = table order).
const PANIC_AT: u32 = 0;
const X: u32 = 1;

/// The fixture library, which `cargo test` builds with the examples, beside this test's
/// own directory.
fn fixture_path() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable's path");
    let profile_dir = exe
        .parent()
        .and_then(|deps| deps.parent())
        .expect("the test executable sits in <profile>/deps");
    let path = profile_dir.join("examples").join(format!(
        "{}panicking_fmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    assert!(
        path.is_file(),
        "{} is missing: run these tests with `cargo test -p fmu-tests` (without a target filter), which builds the examples",
        path.display()
    );
    path
}

/// The fixture's GUID, from its own export.
fn fixture_guid() -> String {
    // SAFETY: the fixture's initializers need nothing from the host.
    let library = unsafe { Library::new(fixture_path()) }.expect("the fixture loads");
    // SAFETY: `panicking_fmu_guid` returns a static NUL-terminated string.
    unsafe {
        let guid = library
            .get::<unsafe extern "C" fn() -> *const c_char>(b"panicking_fmu_guid\0")
            .expect("the fixture exports its GUID");
        CStr::from_ptr(guid()).to_string_lossy().into_owned()
    }
}

/// An FMI 2.0 Co-Simulation instance of the fixture with its log.
struct Fixture2<'a> {
    api: &'a Fmi2Api,
    c: fmi2Component,
    log: std::sync::Arc<LogBook>,
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl<'a> Fixture2<'a> {
    fn new(api: &'a Fmi2Api, guid: &str) -> Fixture2<'a> {
        let log = LogBook::new();
        let callbacks = log.callbacks();
        let guid = CString::new(guid).expect("no NUL");
        // SAFETY: valid strings; the callbacks and the book outlive the instance.
        let c = unsafe {
            (api.fmi2Instantiate)(
                c"fixture".as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                c"file:///nowhere".as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate: {:?}", log.records());
        Fixture2 {
            api,
            c,
            log,
            _callbacks: callbacks,
        }
    }

    fn initialize(&self) {
        // SAFETY: plain values on a live instance.
        let statuses = unsafe {
            [
                (self.api.fmi2SetupExperiment)(self.c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
                (self.api.fmi2EnterInitializationMode)(self.c),
                (self.api.fmi2ExitInitializationMode)(self.c),
            ]
        };
        assert_eq!(statuses, [FMI2_OK; 3], "{:?}", self.log.records());
    }

    fn step(&self, t: f64) -> fmi2Status {
        // SAFETY: plain values on a live instance.
        unsafe { (self.api.fmi2DoStep)(self.c, t, H, FMI2_TRUE) }
    }

    fn x(&self) -> (fmi2Status, f64) {
        let mut x = f64::NAN;
        // SAFETY: one value reference, one writable value.
        let status = unsafe { (self.api.fmi2GetReal)(self.c, &X, 1, &mut x) };
        (status, x)
    }

    /// The error messages logged since the last call, as text.
    fn errors(&self) -> String {
        self.log
            .take()
            .iter()
            .filter(|r| r.status == FMI2_ERROR)
            .map(|r| r.text().expect("a well-formed printf format"))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

impl Drop for Fixture2<'_> {
    fn drop(&mut self) {
        // SAFETY: a live instance, freed once.
        unsafe { (self.api.fmi2FreeInstance)(self.c) };
    }
}

/// Steps to t = 0.04 (three steps), then the step from 0.06 panics.
fn panic_in_fmi2_step(instance: &Fixture2) {
    instance.initialize();
    for k in 0..3 {
        assert_eq!(
            instance.step(k as f64 * H),
            FMI2_OK,
            "{:?}",
            instance.log.records()
        );
    }
    assert_eq!(instance.x(), (FMI2_OK, 3.0));
    let status = instance.step(3.0 * H);
    let errors = instance.errors();
    assert_eq!(
        status_name(status),
        "fmi2Error",
        "the panicking step: {errors}"
    );
    for needle in [
        "fmi2DoStep",
        "a Rust panic, now caught",
        "the fixture panics at t = 0.06",
    ] {
        assert!(
            errors.contains(needle),
            "the panic's message lacks {needle:?}: {errors}"
        );
    }
    // Error state: the getters remain, stepping is refused, reset works.
    assert_eq!(instance.x(), (FMI2_OK, 3.0), "{:?}", instance.log.records());
    assert_eq!(instance.step(4.0 * H), FMI2_ERROR);
    let errors = instance.errors();
    assert!(errors.contains("illegal call sequence"), "{errors}");
    // SAFETY: a live instance.
    let reset = unsafe { (instance.api.fmi2Reset)(instance.c) };
    assert_eq!(reset, FMI2_OK, "{:?}", instance.log.records());
    instance.initialize();
    assert_eq!(instance.step(0.0), FMI2_OK, "{:?}", instance.log.records());
    assert_eq!(instance.x(), (FMI2_OK, 1.0));
}

#[test]
fn a_panic_in_an_fmi2_step_is_caught_and_reported() {
    let guid = fixture_guid();
    let api = Fmi2Api::load(&fixture_path()).unwrap_or_else(|e| panic!("{e}"));
    let bystander = Fixture2::new(&api, &guid);
    bystander.initialize();
    let instance = Fixture2::new(&api, &guid);
    panic_in_fmi2_step(&instance);
    // The other instance never saw any of it.
    assert_eq!(bystander.step(0.0), FMI2_OK);
    assert_eq!(bystander.x(), (FMI2_OK, 1.0));
    assert!(bystander.log.is_empty(), "{:?}", bystander.log.records());
}

#[test]
fn a_panic_on_an_importer_thread_is_caught_too() {
    let guid = fixture_guid();
    let api = Fmi2Api::load(&fixture_path()).unwrap_or_else(|e| panic!("{e}"));
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let instance = Fixture2::new(&api, &guid);
            panic_in_fmi2_step(&instance);
        });
        worker
            .join()
            .expect("the importer's thread survives the FMU's panic");
    });
}

#[test]
fn a_panic_in_an_fmi3_step_is_caught_and_reported() {
    let guid = fixture_guid();
    let api = Fmi3Api::load(&fixture_path()).unwrap_or_else(|e| panic!("{e}"));
    let instance = fmi3::Instance::with_token(&api, &guid, "fixture");
    instance.set_float64(&[PANIC_AT], &[0.05]);
    instance.enter_initialization_mode(0.0, 1.0);
    instance.exit_initialization_mode();
    for k in 0..3 {
        instance.do_step(k as f64 * H, H);
    }
    let (status, ..) = instance.try_do_step(3.0 * H, H);
    assert_eq!(status, FMI3_ERROR, "{:?}", instance.messages());
    let messages = instance.messages();
    let (_, category, text) = messages.last().expect("the panic was logged");
    assert_eq!(category, "logStatusError");
    for needle in [
        "fmi3DoStep",
        "a Rust panic, now caught",
        "the fixture panics at t = 0.06",
    ] {
        assert!(
            text.contains(needle),
            "the panic's message lacks {needle:?}: {text}"
        );
    }
    assert_eq!(instance.try_get_float64(&[X]), (FMI3_OK, vec![3.0]));
    assert_eq!(instance.try_do_step(4.0 * H, H).0, FMI3_ERROR);
    assert_eq!(instance.reset(), FMI3_OK, "{:?}", instance.messages());
    instance.enter_initialization_mode(0.0, 1.0);
    instance.exit_initialization_mode();
    instance.do_step(0.0, H);
    assert_eq!(instance.get_float64(&[X]), vec![1.0]);
}

//! Loading and unloading the Windows DLLs of `target/dist/` again and again, in one
//! process: the Windows build of these tests (run under Wine by `cargo xtask test`).
//!
//! Windows has no `-z nodelete`: a DLL that is unloaded and loaded again re-runs the
//! Rust runtime's set-up each time, and the thread-local slots it took are never given
//! back, so an unpinned build aborts ("out of TLS indexes") after a few hundred cycles.
//! The FMU libraries therefore pin themselves on their first instantiation. These
//! tests check that a DLL is pinned exactly then, and that 1 000 cycles of load,
//! instantiate, initialize, step, free and unload of each of the four DLLs run in one
//! process without a crash and without the process's memory growing by more than
//! [`MEMORY_BOUND`].
#![cfg(windows)]

use fmu_tests::fmi3;
use fmu_tests::*;
use std::ffi::c_void;
use std::io::Write;

const CYCLES: usize = 1000;
/// Cycles before the first memory reading: the heap and the loader's tables settle.
const WARM_UP: usize = 10;
/// The most the working set and the private bytes may grow from the end of the warm-up
/// to the last cycle. One cycle of a DLL that stayed mapped costs nothing lasting; a
/// DLL mapped anew each time without being released would add its 1.7 MB per cycle.
const MEMORY_BOUND: usize = 1 << 20;

/// `PROCESS_MEMORY_COUNTERS` (`psapi.h`).
#[repr(C)]
#[derive(Default)]
struct ProcessMemoryCounters {
    cb: u32,
    page_fault_count: u32,
    peak_working_set_size: usize,
    working_set_size: usize,
    quota_peak_paged_pool_usage: usize,
    quota_paged_pool_usage: usize,
    quota_peak_non_paged_pool_usage: usize,
    quota_non_paged_pool_usage: usize,
    pagefile_usage: usize,
    peak_pagefile_usage: usize,
}

const GET_MODULE_HANDLE_EX_FLAG_UNCHANGED_REFCOUNT: u32 = 0x2;
const GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS: u32 = 0x4;

// Three Win32 functions, declared from their headers for these tests alone.
#[link(name = "kernel32")]
unsafe extern "system" {
    fn GetCurrentProcess() -> *mut c_void;
    fn K32GetProcessMemoryInfo(
        process: *mut c_void,
        counters: *mut ProcessMemoryCounters,
        size: u32,
    ) -> i32;
    fn GetModuleHandleExW(flags: u32, name: *const u16, module: *mut *mut c_void) -> i32;
}

/// The process's working set and private bytes (`PagefileUsage`).
fn memory() -> (usize, usize) {
    let mut counters = ProcessMemoryCounters {
        cb: std::mem::size_of::<ProcessMemoryCounters>() as u32,
        ..Default::default()
    };
    // SAFETY: the pseudo-handle of this process and a counters struct of the size given.
    let ok = unsafe { K32GetProcessMemoryInfo(GetCurrentProcess(), &mut counters, counters.cb) };
    assert_ne!(ok, 0, "K32GetProcessMemoryInfo failed");
    (counters.working_set_size, counters.pagefile_usage)
}

/// Whether the module holding code address `address` is loaded.
fn loaded(address: usize) -> bool {
    let mut module = std::ptr::null_mut();
    // SAFETY: with FROM_ADDRESS the name is an address to look up; UNCHANGED_REFCOUNT
    // leaves the module's reference count alone.
    let found = unsafe {
        GetModuleHandleExW(
            GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS | GET_MODULE_HANDLE_EX_FLAG_UNCHANGED_REFCOUNT,
            address as *const u16,
            &mut module,
        )
    };
    found != 0
}

const MIB: f64 = (1 << 20) as f64;

/// Runs `cycle` [`CYCLES`] times, checks the memory bound and prints the figures.
fn cycles(what: &str, mut cycle: impl FnMut(usize)) {
    let mut start = None;
    for round in 0..CYCLES {
        if round == WARM_UP {
            start = Some(memory());
        }
        cycle(round);
    }
    let (working_set_0, private_0) = start.expect("more cycles than the warm-up");
    let (working_set, private) = memory();
    let growth = |now: usize, then: usize| now.saturating_sub(then);
    // Written past the test harness's capture, so that `cargo xtask test` shows it.
    let _ = writeln!(
        std::io::stderr(),
        "{what}: {CYCLES} cycles; from cycle {WARM_UP} on the working set went {:.1} -> {:.1} MiB, private bytes {:.1} -> {:.1} MiB (bound: +{:.0} MiB)",
        working_set_0 as f64 / MIB,
        working_set as f64 / MIB,
        private_0 as f64 / MIB,
        private as f64 / MIB,
        MEMORY_BOUND as f64 / MIB
    );
    assert!(
        growth(working_set, working_set_0) <= MEMORY_BOUND,
        "{what}: the working set grew from {working_set_0} to {working_set} bytes"
    );
    assert!(
        growth(private, private_0) <= MEMORY_BOUND,
        "{what}: the private bytes grew from {private_0} to {private} bytes"
    );
}

/// One test for all four DLLs, so that no other test of this process allocates while
/// the memory is measured.
#[test]
fn each_dll_is_pinned_by_its_first_instantiation_and_survives_1000_loads() {
    fmi2_cycles();
    fmi3_cycles();
}

fn fmi2_cycles() {
    for id in [PLANT, CONTROLLER] {
        // A private copy: a module of its own, which no other test has loaded.
        let fmu = Fmu::unpack_private(id);
        // Loaded and unloaded without an instance, it is really unloaded.
        let api = fmu.load();
        let address = api.fmi2Instantiate as usize;
        assert!(loaded(address));
        api.unload().expect("FreeLibrary");
        assert!(
            !loaded(address),
            "{id}: a DLL that was never instantiated stayed loaded after FreeLibrary"
        );
        let mut first = None;
        cycles(&format!("{id} (FMI 2.0)"), |round| {
            let api = fmu.load();
            let instance = Instance::new(&api, &fmu, &format!("round {round}"));
            instance.initialize(0.0);
            for k in 0..5 {
                assert_eq!(instance.do_step(k as f64 * 0.02, 0.02), FMI2_OK);
            }
            let values = exact_snapshot(&fmu, &instance);
            assert!(instance.free().is_empty());
            let address = api.fmi2Instantiate as usize;
            api.unload()
                .unwrap_or_else(|e| panic!("{id}: round {round}: {e}"));
            assert!(
                loaded(address),
                "{id}: round {round}: the DLL was unloaded although an instance pinned it"
            );
            assert_eq!(
                first.get_or_insert_with(|| values.clone()),
                &values,
                "{id}: round {round} computed other values"
            );
        });
    }
}

fn fmi3_cycles() {
    for id in [PLANT, CONTROLLER] {
        let fmu = fmi3::Fmu::unpack_file(&fmi3_fmu_path(id)).unwrap_or_else(|e| panic!("{e}"));
        let output = if id == PLANT { "theta" } else { "u" };
        let vr = fmu.vr(output);
        let mut first = None;
        cycles(&format!("{id} (FMI 3.0)"), |round| {
            let api = fmu.load();
            let instance = fmi3::Instance::co_simulation(&api, &fmu, &format!("round {round}"));
            instance.enter_initialization_mode(0.0, 1.0);
            instance.exit_initialization_mode();
            for k in 0..5 {
                instance.do_step(k as f64 * 0.02, 0.02);
            }
            let value = instance.get_float64(&[vr])[0].to_bits();
            instance.terminate();
            assert!(instance.messages().is_empty(), "{:?}", instance.messages());
            drop(instance);
            let address = api.code_address();
            api.unload()
                .unwrap_or_else(|e| panic!("{id}: round {round}: {e}"));
            assert!(
                loaded(address),
                "{id}: round {round}: the DLL was unloaded although an instance pinned it"
            );
            assert_eq!(
                *first.get_or_insert(value),
                value,
                "{id}: round {round} computed another {output}"
            );
        });
    }
}

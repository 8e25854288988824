//! SUNDIALS CVODE: the crate's only unsafe code, all of it here.
//!
//! The setup follows fmusim's and FMPy's: `CVodeCreate(CV_BDF)` with the default
//! Newton iteration, a dense matrix and dense linear solver with CVODE's own
//! difference-quotient Jacobian, `CVodeSVtolerances` with a scalar relative tolerance
//! and one absolute tolerance per state, `CVodeRootInit` on all event indicators, and
//! `CVode(..., CV_NORMAL)` to the next stop time, where a found root stops the call.
//! A reset is `CVodeReInit`. One difference, on purpose: `CVodeSetStopTime(t_stop)`
//! before every call, so that CVODE never steps past `t_stop` and interpolates back
//! (fmusim and FMPy let it): a model must not be evaluated beyond an event time.
//!
//! Callbacks from C reach the system through [`Target`], a trait object whose address
//! is CVODE's user data for the length of one `CVode` call. They never unwind into C:
//! the system is called inside `catch_unwind` (in `check`), and the trampolines catch
//! anything else. A failing system gets CVODE a negative (unrecoverable) flag, and its
//! error is kept and returned instead of CVODE's generic "the right-hand side failed".
#![allow(unsafe_code)]

use std::cell::RefCell;
use std::ffi::{CStr, c_char, c_int, c_long, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr::{self, NonNull};

use sundials_sys as sun;

use crate::{
    Crossing, Direction, Integrate, OdeSystem, Outcome, SetupError, SolveError, Solver, Stats,
    check,
};

/// The options of [`Cvode`]. The defaults are fmusim's: no limit on the step size, and
/// CVODE's default of 500 steps per call.
#[derive(Debug, Clone, PartialEq)]
pub struct CvodeOptions {
    /// The relative tolerance (fmusim's default is 1e-4, FMPy's 1e-5).
    pub rtol: f64,
    /// One absolute tolerance per state. fmusim and FMPy use `nominal · rtol`: see
    /// [`CvodeOptions::from_nominals`].
    pub atol: Vec<f64>,
    /// The largest step CVODE may take; `None` for no limit (fmusim). FMPy uses
    /// `(stop − start) / 50`.
    pub max_step: Option<f64>,
    /// The most internal steps one [`Integrate::integrate_to`] may take before giving
    /// up with `CV_TOO_MUCH_WORK` (CVODE's `mxstep`).
    pub max_steps: u32,
}

impl CvodeOptions {
    /// Relative tolerance `rtol` and the absolute tolerances `atol`, one per state.
    pub fn new(rtol: f64, atol: Vec<f64>) -> CvodeOptions {
        CvodeOptions {
            rtol,
            atol,
            max_step: None,
            max_steps: 500,
        }
    }

    /// fmusim's and FMPy's choice: `atol[i] = |nominal[i]| · rtol`, from the nominal
    /// values of the continuous states.
    pub fn from_nominals(rtol: f64, nominals: &[f64]) -> CvodeOptions {
        CvodeOptions::new(rtol, nominals.iter().map(|n| n.abs() * rtol).collect())
    }

    /// With a largest step.
    pub fn with_max_step(mut self, max_step: f64) -> CvodeOptions {
        self.max_step = Some(max_step);
        self
    }

    /// With a limit on the internal steps of one call.
    pub fn with_max_steps(mut self, max_steps: u32) -> CvodeOptions {
        self.max_steps = max_steps;
        self
    }

    fn validate(&self, states: usize) -> Result<(), SetupError> {
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return Err(SetupError::RelativeTolerance(self.rtol));
        }
        if self.atol.len() != states {
            return Err(SetupError::AbsoluteToleranceCount {
                states,
                got: self.atol.len(),
            });
        }
        if let Some((index, &value)) = self
            .atol
            .iter()
            .enumerate()
            .find(|(_, a)| !(a.is_finite() && **a > 0.0))
        {
            return Err(SetupError::AbsoluteTolerance { index, value });
        }
        if let Some(h) = self.max_step
            && !(h.is_finite() && h > 0.0)
        {
            return Err(SetupError::MaxStep(h));
        }
        if self.max_steps == 0 {
            return Err(SetupError::MaxSteps);
        }
        Ok(())
    }
}

/// SUNDIALS CVODE: variable-order, variable-step BDF with Newton iterations and a
/// dense linear solver, locating the roots of the event indicators.
///
/// A system without states gets a dummy state (`x = 1`, `ẋ = 0`, absolute tolerance
/// `rtol`), as in fmusim and FMPy, so that the indicators are still watched;
/// [`Solver::state`] is then empty.
///
/// At a root, [`Integrate::integrate_to`] returns [`Outcome::StateEvent`] with CVODE's
/// root time and the indicators `CVodeGetRootInfo` names, `+1` as
/// [`Direction::Rising`] and `-1` as [`Direction::Falling`]. The state is CVODE's
/// interpolated solution there. CVODE does not report an indicator that is zero at the
/// start point and stays so.
pub struct Cvode {
    raw: Raw,
    rtol: f64,
    states: usize,
    indicators: usize,
    started: bool,
    time: f64,
    roots: Vec<c_int>,
    /// Counters of CVODE's that `CVodeReInit` sets back to zero, summed before each.
    earlier: Stats,
    rhs_evals: u64,
    root_evals: u64,
    resets: u64,
}

impl std::fmt::Debug for Cvode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cvode")
            .field("states", &self.states)
            .field("indicators", &self.indicators)
            .field("time", &self.time)
            .field("state", &self.state())
            .finish_non_exhaustive()
    }
}

/// The SUNDIALS objects, freed in `Drop`. A null pointer is one not made yet (a setup
/// that failed half-way).
struct Raw {
    ctx: sun::SUNContext,
    mem: *mut c_void,
    y: sun::N_Vector,
    abstol: sun::N_Vector,
    matrix: sun::SUNMatrix,
    solver: sun::SUNLinearSolver,
    /// The last message of SUNDIALS' error handler; its address is the handler's user
    /// data, so it lives in a box that outlives the context (fields drop after `drop`).
    last_message: Box<RefCell<Option<String>>>,
    /// Vector length: the number of states, or 1 for the dummy state.
    n: usize,
}

// SAFETY: `Raw` owns every SUNDIALS object it points to (nothing else holds them), and
// serial CVODE keeps no thread-local or thread-bound state (no threads, no TLS in the
// serial vector, dense matrix or dense solver), so the whole set may move to another
// thread. It is not Sync: the message slot is a RefCell, and CVODE is not reentrant.
unsafe impl Send for Raw {}

impl Drop for Raw {
    fn drop(&mut self) {
        // SAFETY: each pointer is null or was returned by its SUNDIALS constructor and
        // not freed since; each is freed once, the solver memory before what it uses,
        // the context last. CVodeFree nulls `mem`; SUNContext_Free nulls `ctx`.
        unsafe {
            if !self.mem.is_null() {
                sun::CVodeFree(&mut self.mem);
            }
            if !self.solver.is_null() {
                sun::SUNLinSolFree(self.solver);
            }
            if !self.matrix.is_null() {
                sun::SUNMatDestroy(self.matrix);
            }
            if !self.y.is_null() {
                sun::N_VDestroy(self.y);
            }
            if !self.abstol.is_null() {
                sun::N_VDestroy(self.abstol);
            }
            if !self.ctx.is_null() {
                sun::SUNContext_Free(&mut self.ctx);
            }
        }
    }
}

impl Raw {
    /// The data of `v`, a serial vector of length `self.n` made by `N_VNew_Serial`.
    fn data_mut(&mut self, v: sun::N_Vector) -> &mut [f64] {
        // SAFETY: `v` is one of this struct's serial vectors of length `n` (made in
        // `Cvode::new` and alive until drop); its data is `n` contiguous f64s that only
        // this struct reaches, and `&mut self` makes the borrow exclusive.
        unsafe { std::slice::from_raw_parts_mut(sun::N_VGetArrayPointer(v), self.n) }
    }

    fn y(&self) -> &[f64] {
        // SAFETY: as in `data_mut`, shared: `&self` keeps CVODE from running while the
        // slice lives (CVODE runs only inside `&mut self` methods).
        unsafe { std::slice::from_raw_parts(sun::N_VGetArrayPointer(self.y), self.n) }
    }

    /// Takes the last message SUNDIALS reported.
    fn take_message(&self) -> Option<String> {
        self.last_message.borrow_mut().take()
    }

    /// A flag < 0 of `function` as an error.
    fn setup_error(&self, function: &'static str, flag: c_int) -> SetupError {
        SetupError::Cvode {
            function,
            flag,
            name: flag_name(flag),
            message: self.take_message(),
        }
    }

    /// Calls a SUNDIALS setter; a negative flag is an error.
    fn call(&self, function: &'static str, flag: c_int) -> Result<(), SetupError> {
        if flag < 0 {
            Err(self.setup_error(function, flag))
        } else {
            Ok(())
        }
    }

    fn counter(&self, get: unsafe extern "C" fn(*mut c_void, *mut c_long) -> c_int) -> u64 {
        let mut n: c_long = 0;
        // SAFETY: `mem` is a live CVODE memory with a linear solver attached (every
        // counter read here is valid for it), `n` a valid out-pointer.
        let flag = unsafe { get(self.mem, &mut n) };
        if flag < 0 { 0 } else { n as u64 }
    }
}

/// A name for CVODE's return flag, from `CVodeGetReturnFlagName`.
fn flag_name(flag: c_int) -> String {
    // SAFETY: CVodeGetReturnFlagName returns a NUL-terminated string it allocated with
    // malloc (or null if that failed); we copy it and free it once with free().
    unsafe {
        let p = sun::CVodeGetReturnFlagName(c_long::from(flag));
        if p.is_null() {
            return format!("flag {flag}");
        }
        let name = CStr::from_ptr(p).to_string_lossy().into_owned();
        libc::free(p.cast());
        name
    }
}

/// SUNDIALS' error handler: keeps the message for the error that follows.
unsafe extern "C" fn error_handler(
    _line: c_int,
    func: *const c_char,
    _file: *const c_char,
    msg: *const c_char,
    _err_code: sun::SUNErrCode,
    user_data: *mut c_void,
    _ctx: sun::SUNContext,
) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let text = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: SUNDIALS passes NUL-terminated strings valid for this call.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        // SAFETY: `user_data` is the address of the `RefCell` boxed in `Raw`, pushed
        // with this handler and alive as long as the context that calls it.
        let slot = unsafe { &*(user_data as *const RefCell<Option<String>>) };
        if let Ok(mut slot) = slot.try_borrow_mut() {
            let (func, msg) = (text(func), text(msg));
            *slot = Some(if func.is_empty() {
                msg
            } else {
                format!("{func}: {msg}")
            });
        }
    }));
}

/// What the callbacks reach during one `CVode` call: the system, behind a trait object
/// so that the C trampolines need not be generic.
trait Target {
    /// The number of event indicators: the length of the root function's output.
    fn indicator_count(&self) -> usize;
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> c_int;
    fn roots(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> c_int;
}

struct Context<'a, S: OdeSystem + ?Sized> {
    sys: &'a mut S,
    /// The root functions given to CVodeRootInit.
    indicators: usize,
    /// False for the dummy state of a system without states.
    has_states: bool,
    error: Option<SolveError<S::Error>>,
    rhs_evals: u64,
    root_evals: u64,
}

/// CVODE's flag for "failed, do not retry".
const UNRECOVERABLE: c_int = -1;

impl<S: OdeSystem + ?Sized> Target for Context<'_, S> {
    fn indicator_count(&self) -> usize {
        self.indicators
    }

    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> c_int {
        if self.error.is_some() {
            return UNRECOVERABLE;
        }
        if !self.has_states {
            dx.fill(0.0);
            return 0;
        }
        self.rhs_evals += 1;
        match check::derivatives(self.sys, t, x, dx) {
            Ok(()) => 0,
            Err(e) => {
                self.error = Some(e);
                UNRECOVERABLE
            }
        }
    }

    fn roots(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> c_int {
        if self.error.is_some() {
            return UNRECOVERABLE;
        }
        let x = if self.has_states { x } else { &[] };
        self.root_evals += 1;
        match check::indicators(self.sys, t, x, z) {
            Ok(()) => 0,
            Err(e) => {
                self.error = Some(e);
                UNRECOVERABLE
            }
        }
    }
}

/// The `Target` behind CVODE's user data, or None outside a `CVode` call.
///
/// # Safety
/// `user_data` must be null or the address of a `&mut dyn Target` that is alive and
/// not otherwise borrowed for the returned lifetime.
unsafe fn target<'a>(user_data: *mut c_void) -> Option<&'a mut dyn Target> {
    // SAFETY: by the caller's contract.
    unsafe { user_data.cast::<&mut dyn Target>().as_mut() }.map(|t| &mut **t)
}

/// The data of a serial vector CVODE passes to a callback.
///
/// # Safety
/// `v` must be a live serial N_Vector of length `n` that nothing else borrows for the
/// returned lifetime.
unsafe fn vector<'a>(v: sun::N_Vector, n: usize) -> &'a mut [f64] {
    // SAFETY: by the caller's contract.
    unsafe { std::slice::from_raw_parts_mut(sun::N_VGetArrayPointer(v), n) }
}

/// CVODE's right-hand side: `ydot = f(t, y)`.
unsafe extern "C" fn rhs_trampoline(
    t: f64,
    y: sun::N_Vector,
    ydot: sun::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: CVODE passes the user data set in `integrate_to` (null outside it),
        // and two distinct live vectors of the problem's length, which it does not
        // touch while the callback runs.
        unsafe {
            let Some(target) = target(user_data) else {
                return UNRECOVERABLE;
            };
            let n = vector_length(y);
            target.rhs(t, vector(y, n), vector(ydot, n))
        }
    }))
    .unwrap_or(UNRECOVERABLE)
}

/// CVODE's root function: `gout = g(t, y)`, `nz` values.
unsafe extern "C" fn roots_trampoline(
    t: f64,
    y: sun::N_Vector,
    gout: *mut f64,
    user_data: *mut c_void,
) -> c_int {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: as in `rhs_trampoline`; `gout` has room for the number of root
        // functions given to CVodeRootInit, which is the Context's `indicators`.
        unsafe {
            let Some(target) = target(user_data) else {
                return UNRECOVERABLE;
            };
            let n = vector_length(y);
            let nz = target.indicator_count();
            target.roots(t, vector(y, n), std::slice::from_raw_parts_mut(gout, nz))
        }
    }))
    .unwrap_or(UNRECOVERABLE)
}

/// The length of a serial vector.
///
/// # Safety
/// `v` must be a live N_Vector.
unsafe fn vector_length(v: sun::N_Vector) -> usize {
    // SAFETY: by the caller's contract.
    unsafe { sun::N_VGetLength(v) as usize }
}

impl Cvode {
    /// A solver for systems of `states` states and `indicators` event indicators.
    /// Refuses invalid options; call [`Solver::reset`] before integrating.
    pub fn new(
        states: usize,
        indicators: usize,
        options: &CvodeOptions,
    ) -> Result<Cvode, SetupError> {
        options.validate(states)?;
        let n = states.max(1);
        let mut raw = Raw {
            ctx: ptr::null_mut(),
            mem: ptr::null_mut(),
            y: ptr::null_mut(),
            abstol: ptr::null_mut(),
            matrix: ptr::null_mut(),
            solver: ptr::null_mut(),
            last_message: Box::new(RefCell::new(None)),
            n,
        };
        let len = n as sun::sunindextype;
        let nz = c_int::try_from(indicators).map_err(|_| SetupError::Cvode {
            function: "CVodeRootInit",
            flag: sun::CV_ILL_INPUT,
            name: "CV_ILL_INPUT".into(),
            message: Some(format!("{indicators} event indicators are too many")),
        })?;

        // SAFETY: every call below gets pointers made just before and checked non-null
        // (`alive`), or out-pointers to fields of `raw`; `raw` frees what was made if a
        // step fails. The error handler's user data is the boxed RefCell in `raw`,
        // which outlives the context.
        unsafe {
            let flag = sun::SUNContext_Create(0, &mut raw.ctx);
            if flag != 0 || raw.ctx.is_null() {
                return Err(SetupError::Cvode {
                    function: "SUNContext_Create",
                    flag,
                    name: format!("SUNErrCode {flag}"),
                    message: None,
                });
            }
            // Messages go into errors, not to stderr.
            raw.call(
                "SUNContext_ClearErrHandlers",
                sun::SUNContext_ClearErrHandlers(raw.ctx),
            )?;
            let slot = ptr::from_ref::<RefCell<Option<String>>>(&raw.last_message);
            raw.call(
                "SUNContext_PushErrHandler",
                sun::SUNContext_PushErrHandler(raw.ctx, Some(error_handler), slot as *mut c_void),
            )?;

            raw.y = sun::N_VNew_Serial(len, raw.ctx);
            raw.abstol = sun::N_VNew_Serial(len, raw.ctx);
            alive(raw.y, "N_VNew_Serial")?;
            alive(raw.abstol, "N_VNew_Serial")?;
            raw.data_mut(raw.y)
                .fill(if states == 0 { 1.0 } else { 0.0 });
            let abstol = raw.abstol;
            if states == 0 {
                raw.data_mut(abstol)[0] = options.rtol;
            } else {
                raw.data_mut(abstol).copy_from_slice(&options.atol);
            }

            raw.mem = sun::CVodeCreate(sun::CV_BDF, raw.ctx);
            alive(raw.mem, "CVodeCreate")?;
            raw.call(
                "CVodeInit",
                sun::CVodeInit(raw.mem, Some(rhs_trampoline), 0.0, raw.y),
            )?;
            raw.call(
                "CVodeSVtolerances",
                sun::CVodeSVtolerances(raw.mem, options.rtol, raw.abstol),
            )?;
            raw.matrix = sun::SUNDenseMatrix(len, len, raw.ctx);
            alive(raw.matrix, "SUNDenseMatrix")?;
            raw.solver = sun::SUNLinSol_Dense(raw.y, raw.matrix, raw.ctx);
            alive(raw.solver, "SUNLinSol_Dense")?;
            raw.call(
                "CVodeSetLinearSolver",
                sun::CVodeSetLinearSolver(raw.mem, raw.solver, raw.matrix),
            )?;
            if nz > 0 {
                raw.call(
                    "CVodeRootInit",
                    sun::CVodeRootInit(raw.mem, nz, Some(roots_trampoline)),
                )?;
                raw.call(
                    "CVodeSetNoInactiveRootWarn",
                    sun::CVodeSetNoInactiveRootWarn(raw.mem),
                )?;
            }
            if let Some(h) = options.max_step {
                raw.call("CVodeSetMaxStep", sun::CVodeSetMaxStep(raw.mem, h))?;
            }
            raw.call(
                "CVodeSetMaxNumSteps",
                sun::CVodeSetMaxNumSteps(raw.mem, c_long::from(options.max_steps)),
            )?;
        }

        Ok(Cvode {
            raw,
            rtol: options.rtol,
            states,
            indicators,
            started: false,
            time: 0.0,
            roots: vec![0; indicators],
            earlier: Stats::default(),
            rhs_evals: 0,
            root_evals: 0,
            resets: 0,
        })
    }

    /// Replaces the absolute tolerances, one per state, keeping the relative one: for an
    /// FMU whose nominal values changed at an event (fmusim and FMPy recompute the
    /// vector there but never hand it to CVODE again, so theirs keep the first ones).
    /// Takes effect from the next step; refused like those of [`CvodeOptions`].
    pub fn set_absolute_tolerances(&mut self, atol: &[f64]) -> Result<(), SetupError> {
        CvodeOptions::new(self.rtol, atol.to_vec()).validate(self.states)?;
        if self.states == 0 {
            return Ok(());
        }
        let abstol = self.raw.abstol;
        self.raw.data_mut(abstol).copy_from_slice(atol);
        // SAFETY: `mem` and `abstol` are live; CVODE copies the vector.
        let flag = unsafe { sun::CVodeSVtolerances(self.raw.mem, self.rtol, self.raw.abstol) };
        self.raw.call("CVodeSVtolerances", flag)
    }

    /// The CVODE counters since the last `CVodeReInit`.
    fn current(&self) -> Stats {
        Stats {
            steps: self.raw.counter(sun::CVodeGetNumSteps),
            jacobian_evals: self.raw.counter(sun::CVodeGetNumJacEvals),
            error_test_failures: self.raw.counter(sun::CVodeGetNumErrTestFails),
            ..Stats::default()
        }
    }

    fn current_time(&self) -> f64 {
        let mut t = self.time;
        // SAFETY: `mem` is a live CVODE memory, `t` a valid out-pointer.
        let flag = unsafe { sun::CVodeGetCurrentTime(self.raw.mem, &mut t) };
        if flag < 0 { self.time } else { t }
    }
}

/// A null pointer from a SUNDIALS constructor as an error.
fn alive<T>(p: *mut T, function: &'static str) -> Result<(), SetupError> {
    match NonNull::new(p) {
        Some(_) => Ok(()),
        None => Err(SetupError::Cvode {
            function,
            flag: sun::CV_MEM_FAIL,
            name: "CV_MEM_FAIL".into(),
            message: Some("out of memory".into()),
        }),
    }
}

impl Solver for Cvode {
    fn reset(&mut self, t0: f64, x0: &[f64]) -> Result<(), SetupError> {
        check::start_point(self.states, t0, x0)?;
        if self.started {
            let current = self.current();
            self.earlier.steps += current.steps;
            self.earlier.jacobian_evals += current.jacobian_evals;
            self.earlier.error_test_failures += current.error_test_failures;
        }
        let y = self.raw.y;
        if self.states == 0 {
            self.raw.data_mut(y)[0] = 1.0;
        } else {
            self.raw.data_mut(y).copy_from_slice(x0);
        }
        // SAFETY: `mem` was set up by CVodeInit in `new`, `y` is its live vector.
        let flag = unsafe { sun::CVodeReInit(self.raw.mem, t0, self.raw.y) };
        self.raw.call("CVodeReInit", flag)?;
        self.time = t0;
        self.started = true;
        self.resets += 1;
        Ok(())
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn state(&self) -> &[f64] {
        &self.raw.y()[..self.states]
    }

    fn stats(&self) -> Stats {
        let current = self.current();
        Stats {
            steps: self.earlier.steps + current.steps,
            rhs_evals: self.rhs_evals,
            root_evals: self.root_evals,
            jacobian_evals: self.earlier.jacobian_evals + current.jacobian_evals,
            error_test_failures: self.earlier.error_test_failures + current.error_test_failures,
            resets: self.resets,
        }
    }
}

impl<S: OdeSystem + ?Sized> Integrate<S> for Cvode {
    fn integrate_to(&mut self, sys: &mut S, t_stop: f64) -> Result<Outcome, SolveError<S::Error>> {
        if !self.started {
            return Err(SolveError::NotStarted);
        }
        check::sizes(sys, self.states, self.indicators)?;
        check::stop_time(self.time, t_stop)?;
        if t_stop == self.time {
            return Ok(Outcome::Reached { time: t_stop });
        }

        // SAFETY: `mem` is live.
        let flag = unsafe { sun::CVodeSetStopTime(self.raw.mem, t_stop) };
        self.raw.call("CVodeSetStopTime", flag)?;

        let mut context = Context {
            sys,
            indicators: self.indicators,
            has_states: self.states > 0,
            error: None,
            rhs_evals: 0,
            root_evals: 0,
        };
        let mut tret = self.time;
        let flag = {
            let mut target: &mut dyn Target = &mut context;
            let user_data = ptr::from_mut(&mut target).cast::<c_void>();
            // SAFETY: `user_data` points at `target`, which lives (and is borrowed by
            // nothing else) until after CVode returns, and is unset before it goes out
            // of scope; CVode calls the trampolines only on this thread, during the
            // call. `y` and `tret` are valid for CVode to write.
            unsafe {
                sun::CVodeSetUserData(self.raw.mem, user_data);
                let flag = sun::CVode(self.raw.mem, t_stop, self.raw.y, &mut tret, sun::CV_NORMAL);
                sun::CVodeSetUserData(self.raw.mem, ptr::null_mut());
                flag
            }
        };
        self.rhs_evals += context.rhs_evals;
        self.root_evals += context.root_evals;

        if let Some(error) = context.error {
            self.time = self.current_time();
            self.raw.take_message();
            return Err(error);
        }
        if flag < 0 {
            self.time = self.current_time();
            return Err(SolveError::Cvode {
                flag,
                name: flag_name(flag),
                t: self.time,
                message: self.raw.take_message(),
            });
        }

        let outcome = if flag == sun::CV_ROOT_RETURN {
            // SAFETY: `roots` has one slot per root function given to CVodeRootInit.
            let flag = unsafe { sun::CVodeGetRootInfo(self.raw.mem, self.roots.as_mut_ptr()) };
            self.raw.call("CVodeGetRootInfo", flag)?;
            let crossings = self
                .roots
                .iter()
                .enumerate()
                .filter_map(|(indicator, &r)| {
                    let direction = match r.signum() {
                        1 => Direction::Rising,
                        -1 => Direction::Falling,
                        _ => return None,
                    };
                    Some(Crossing {
                        indicator,
                        direction,
                    })
                })
                .collect();
            self.time = tret;
            Outcome::StateEvent {
                time: tret,
                crossings,
            }
        } else {
            // CV_TSTOP_RETURN (or CV_SUCCESS, tout being the stop time): exactly there.
            self.time = t_stop;
            Outcome::Reached { time: t_stop }
        };
        if let Some((index, value)) = check::first_non_finite(self.state()) {
            return Err(SolveError::NonFiniteState {
                index,
                value,
                t: self.time,
            });
        }
        Ok(outcome)
    }
}

//! A raw FMI 3.0 Co-Simulation importer, as far as running an FMU goes: unpack the
//! archive, load the binary of this platform, instantiate, initialize, set and get
//! `Float64` and `Boolean` values, step, terminate and free.
//!
//! The C types and signatures are declared here from `fmi3FunctionTypes.h`, for the
//! reason the FMI 2.0 part of this crate gives: an ABI test must not share its
//! declarations with the exporter. `tests/fmi3_call_sequences.rs` binds the rest of the
//! API for itself.

use crate::{PLATFORM, attribute, element, elements};
use libloading::Library;
use std::ffi::{CStr, CString, c_char, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3Status = i32;
pub type fmi3ValueReference = u32;
pub type fmi3String = *const c_char;

pub const FMI3_OK: fmi3Status = 0;
pub const FMI3_ERROR: fmi3Status = 3;

/// `fmi3LogMessageCallback`.
pub type fmi3LogMessageCallback =
    unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);

/// `fmi3IntermediateUpdateCallback` (never passed here: NULL).
type IntermediateUpdate = *const c_void;

/// The FMI 3.0 functions a Co-Simulation run calls, from one loaded binary. Dropping it
/// unloads the library.
pub struct Fmi3Api {
    #[allow(clippy::type_complexity)]
    instantiate_co_simulation: unsafe extern "C" fn(
        fmi3String,
        fmi3String,
        fmi3String,
        bool,
        bool,
        bool,
        bool,
        *const fmi3ValueReference,
        usize,
        fmi3InstanceEnvironment,
        Option<fmi3LogMessageCallback>,
        IntermediateUpdate,
    ) -> fmi3Instance,
    free_instance: unsafe extern "C" fn(fmi3Instance),
    enter_initialization_mode:
        unsafe extern "C" fn(fmi3Instance, bool, f64, f64, bool, f64) -> fmi3Status,
    exit_initialization_mode: unsafe extern "C" fn(fmi3Instance) -> fmi3Status,
    get_float64: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *mut f64,
        usize,
    ) -> fmi3Status,
    set_float64: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *const f64,
        usize,
    ) -> fmi3Status,
    set_boolean: unsafe extern "C" fn(
        fmi3Instance,
        *const fmi3ValueReference,
        usize,
        *const bool,
        usize,
    ) -> fmi3Status,
    #[allow(clippy::type_complexity)]
    do_step: unsafe extern "C" fn(
        fmi3Instance,
        f64,
        f64,
        bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut f64,
    ) -> fmi3Status,
    terminate: unsafe extern "C" fn(fmi3Instance) -> fmi3Status,
    reset: unsafe extern "C" fn(fmi3Instance) -> fmi3Status,
    library: Library,
}

impl Fmi3Api {
    /// Loads `path` and binds the functions, failing on the first one missing.
    pub fn load(path: &Path) -> Result<Fmi3Api, String> {
        // SAFETY: loading an FMU binary runs no initializers with preconditions.
        let library = unsafe { Library::new(path) }
            .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
        macro_rules! bind {
            ($name:literal) => {
                // SAFETY: the symbol is the FMI 3.0 function of that name; the field it
                // is bound to has the signature the FMI 3.0 headers declare for it.
                *unsafe { library.get(concat!($name, "\0").as_bytes()) }
                    .map_err(|e| format!("the FMU does not export {}: {e}", $name))?
            };
        }
        Ok(Fmi3Api {
            instantiate_co_simulation: bind!("fmi3InstantiateCoSimulation"),
            free_instance: bind!("fmi3FreeInstance"),
            enter_initialization_mode: bind!("fmi3EnterInitializationMode"),
            exit_initialization_mode: bind!("fmi3ExitInitializationMode"),
            get_float64: bind!("fmi3GetFloat64"),
            set_float64: bind!("fmi3SetFloat64"),
            set_boolean: bind!("fmi3SetBoolean"),
            do_step: bind!("fmi3DoStep"),
            terminate: bind!("fmi3Terminate"),
            reset: bind!("fmi3Reset"),
            library,
        })
    }

    /// An address inside the loaded library: that of `fmi3InstantiateCoSimulation`.
    pub fn code_address(&self) -> usize {
        self.instantiate_co_simulation as usize
    }

    /// Drops the function table and unloads the library, reporting a failure.
    pub fn unload(self) -> Result<(), String> {
        self.library
            .close()
            .map_err(|e| format!("unloading failed: {e}"))
    }
}

/// One unpacked FMI 3.0 archive: its description and its extracted binary.
pub struct Fmu {
    pub model_identifier: String,
    pub instantiation_token: String,
    /// `(name, value reference)` of every variable.
    pub variables: Vec<(String, fmi3ValueReference)>,
    pub library_path: PathBuf,
    _dir: tempfile::TempDir,
}

impl Fmu {
    /// Extracts `modelDescription.xml` and this platform's binary of the FMI 3.0 `.fmu`
    /// at `path` into a temporary directory deleted on drop.
    pub fn unpack_file(path: &Path) -> Result<Fmu, String> {
        let file = std::fs::File::open(path)
            .map_err(|e| format!("cannot open {}: {e}", path.display()))?;
        let mut archive = zip::ZipArchive::new(file).map_err(|e| e.to_string())?;
        let mut read = |name: &str| -> Result<Vec<u8>, String> {
            let mut member = archive
                .by_name(name)
                .map_err(|e| format!("{} has no {name}: {e}", path.display()))?;
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut member, &mut bytes).map_err(|e| e.to_string())?;
            Ok(bytes)
        };
        let xml = String::from_utf8(read("modelDescription.xml")?)
            .map_err(|_| "modelDescription.xml is not UTF-8".to_string())?;
        let root = element(&xml, "fmiModelDescription")
            .ok_or("modelDescription.xml has no <fmiModelDescription>")?;
        let instantiation_token = attribute(root, "instantiationToken")
            .ok_or("<fmiModelDescription> has no instantiationToken")?;
        let model_identifier = element(&xml, "CoSimulation")
            .and_then(|tag| attribute(tag, "modelIdentifier"))
            .ok_or("modelDescription.xml declares no <CoSimulation modelIdentifier>")?;
        let binary = read(&PLATFORM.fmi3_binary(&model_identifier))?;
        let dir = tempfile::Builder::new()
            .prefix("fmu-tests-fmi3-")
            .tempdir()
            .map_err(|e| e.to_string())?;
        let library_path = dir
            .path()
            .join(format!("{model_identifier}.{}", PLATFORM.library_extension));
        std::fs::write(&library_path, binary).map_err(|e| e.to_string())?;
        let mut variables = Vec::new();
        for ty in ["Float64", "Int32", "Boolean"] {
            for tag in elements(&xml, ty) {
                let name = attribute(tag, "name").ok_or("a variable without a name")?;
                let vr = attribute(tag, "valueReference")
                    .and_then(|v| v.parse().ok())
                    .ok_or_else(|| format!("{name} has no valid valueReference"))?;
                variables.push((name, vr));
            }
        }
        Ok(Fmu {
            model_identifier,
            instantiation_token,
            variables,
            library_path,
            _dir: dir,
        })
    }

    /// Loads the binary; each call is a separate load of the same file.
    pub fn load(&self) -> Fmi3Api {
        Fmi3Api::load(&self.library_path).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The value reference of the variable called `name`.
    pub fn vr(&self, name: &str) -> fmi3ValueReference {
        self.variables
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.model_identifier))
            .1
    }
}

/// The messages an instance logged: `(status, category, message)`.
type Messages = Mutex<Vec<(fmi3Status, String, String)>>;

/// `logMessage`: appends to the instance's [`Messages`].
unsafe extern "C" fn record_message(
    environment: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // A panic must not unwind into the FMU.
    let _ = std::panic::catch_unwind(|| {
        let text = |s: fmi3String| {
            if s.is_null() {
                "<NULL>".to_string()
            } else {
                // SAFETY: NUL-terminated per FMI 3.0.
                unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
            }
        };
        // SAFETY: the environment is the instance's boxed `Messages`, which outlives it.
        let messages = unsafe { &*(environment as *const Messages) };
        messages.lock().unwrap_or_else(|e| e.into_inner()).push((
            status,
            text(category),
            text(message),
        ));
    });
}

/// One FMI 3.0 Co-Simulation instance, freed on drop.
pub struct Instance<'a> {
    api: &'a Fmi3Api,
    instance: fmi3Instance,
    name: String,
    /// Boxed so that its address, the instance environment, stays put.
    messages: Box<Messages>,
}

impl<'a> Instance<'a> {
    /// `fmi3InstantiateCoSimulation` (no event mode, no early return); panics on NULL,
    /// showing the log.
    pub fn co_simulation(api: &'a Fmi3Api, fmu: &Fmu, name: &str) -> Instance<'a> {
        Instance::with_token(api, &fmu.instantiation_token, name)
    }

    /// [`co_simulation`](Self::co_simulation) of a binary known by its token alone.
    pub fn with_token(api: &'a Fmi3Api, token: &str, name: &str) -> Instance<'a> {
        let messages: Box<Messages> = Box::default();
        let c_name = CString::new(name).expect("instance name without NUL");
        let token = CString::new(token).expect("token without NUL");
        // SAFETY: valid strings; the environment (`messages`) and the callback outlive
        // the instance.
        let instance = unsafe {
            (api.instantiate_co_simulation)(
                c_name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                &*messages as *const Messages as *mut c_void,
                Some(record_message),
                std::ptr::null(),
            )
        };
        assert!(
            !instance.is_null(),
            "fmi3InstantiateCoSimulation({name:?}) returned NULL: {:?}",
            messages.lock().unwrap_or_else(|e| e.into_inner())
        );
        Instance {
            api,
            instance,
            name: name.to_string(),
            messages,
        }
    }

    /// The messages logged so far.
    pub fn messages(&self) -> Vec<(fmi3Status, String, String)> {
        self.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    #[track_caller]
    fn check(&self, call: &str, status: fmi3Status) {
        assert_eq!(
            status,
            FMI3_OK,
            "{}: {call} returned {status}; log {:?}",
            self.name,
            self.messages()
        );
    }

    /// `fmi3EnterInitializationMode(start, stop)`, asserting OK.
    pub fn enter_initialization_mode(&self, start: f64, stop: f64) {
        // SAFETY: plain values on a live instance.
        let status = unsafe {
            (self.api.enter_initialization_mode)(self.instance, false, 0.0, start, true, stop)
        };
        self.check("fmi3EnterInitializationMode", status);
    }

    /// `fmi3ExitInitializationMode`, asserting OK.
    pub fn exit_initialization_mode(&self) {
        // SAFETY: a live instance.
        let status = unsafe { (self.api.exit_initialization_mode)(self.instance) };
        self.check("fmi3ExitInitializationMode", status);
    }

    /// `fmi3SetFloat64` of scalars, asserting OK.
    pub fn set_float64(&self, vrs: &[fmi3ValueReference], values: &[f64]) {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays are as long as the counts passed.
        let status = unsafe {
            (self.api.set_float64)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        self.check("fmi3SetFloat64", status);
    }

    /// `fmi3GetFloat64` of scalars, asserting OK.
    pub fn get_float64(&self, vrs: &[fmi3ValueReference]) -> Vec<f64> {
        let (status, values) = self.try_get_float64(vrs);
        self.check("fmi3GetFloat64", status);
        values
    }

    /// `fmi3GetFloat64` of scalars: the status and the values.
    pub fn try_get_float64(&self, vrs: &[fmi3ValueReference]) -> (fmi3Status, Vec<f64>) {
        let mut values = vec![f64::NAN; vrs.len()];
        // SAFETY: both arrays are as long as the counts passed.
        let status = unsafe {
            (self.api.get_float64)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        };
        (status, values)
    }

    /// `fmi3SetBoolean` of scalars, asserting OK.
    pub fn set_boolean(&self, vrs: &[fmi3ValueReference], values: &[bool]) {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays are as long as the counts passed.
        let status = unsafe {
            (self.api.set_boolean)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        self.check("fmi3SetBoolean", status);
    }

    /// `fmi3DoStep(t, h)`, asserting OK and that the step neither ended the run nor
    /// returned early.
    pub fn do_step(&self, t: f64, h: f64) {
        let (status, event, terminate, early) = self.try_do_step(t, h);
        self.check("fmi3DoStep", status);
        assert!(
            !event && !terminate && !early,
            "{}: fmi3DoStep at t = {t} asked for an event ({event}), to terminate ({terminate}) or returned early ({early})",
            self.name
        );
    }

    /// `fmi3DoStep(t, h)`: the status, `eventHandlingNeeded`, `terminateSimulation` and
    /// `earlyReturn`.
    pub fn try_do_step(&self, t: f64, h: f64) -> (fmi3Status, bool, bool, bool) {
        let (mut event, mut terminate, mut early) = (true, true, true);
        let mut last = f64::NAN;
        // SAFETY: the flags and the time are writable locals.
        let status = unsafe {
            (self.api.do_step)(
                self.instance,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        (status, event, terminate, early)
    }

    /// `fmi3Reset`: its status.
    pub fn reset(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { (self.api.reset)(self.instance) }
    }

    /// `fmi3Terminate`, asserting OK.
    pub fn terminate(&self) {
        // SAFETY: a live instance.
        let status = unsafe { (self.api.terminate)(self.instance) };
        self.check("fmi3Terminate", status);
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: a live instance of this library, freed once.
        unsafe { (self.api.free_instance)(self.instance) };
    }
}

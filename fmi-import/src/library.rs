//! A loaded FMU binary: the shared library, opened privately, with its
//! [`Standard`](crate::standard::Standard) (the bound functions of FMI 2.0 or 3.0) and
//! the flag that marks it unusable after a Fatal status.

use std::mem::ManuallyDrop;
use std::path::Path;
use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::Interface;
use crate::standard::fmi2::Fmi2;
use crate::standard::fmi3::Fmi3;
use crate::standard::{Standard, Tables, Uniform, UniformMe};

/// Why a library could not be loaded.
pub(crate) enum LoadFailure {
    /// The dynamic loader refused it.
    Open(libloading::Error),
    /// A function is not exported.
    MissingSymbol(&'static str),
}

/// Opens a shared library with private symbol binding (`RTLD_NOW | RTLD_LOCAL`): two
/// FMUs exporting the same `fmi2*` names never see each other's functions.
pub(crate) fn open_private(path: &Path) -> Result<libloading::Library, libloading::Error> {
    // SAFETY: loading a library runs its initializers. An FMU's binary is trusted
    // to be an FMU: that is the premise of importing it at all.
    #[cfg(unix)]
    let library: libloading::Library = unsafe {
        use libloading::os::unix::{Library as UnixLibrary, RTLD_LOCAL, RTLD_NOW};
        UnixLibrary::open(Some(path), RTLD_NOW | RTLD_LOCAL)
    }?
    .into();
    #[cfg(not(unix))]
    let library = unsafe { libloading::Library::new(path) }?;
    Ok(library)
}

/// A loaded FMU binary with its bound functions.
pub(crate) struct Library {
    standard: Box<dyn Standard>,
    /// The standard's functions of the same signature in both, copied out at load.
    uniform: Uniform,
    /// Their Model Exchange ones, once bound.
    uniform_me: OnceLock<UniformMe>,
    /// The unpacked FMU (resources the FMU may read); removed after the library is
    /// unloaded, because fields drop after `Drop::drop`.
    _directory: Arc<tempfile::TempDir>,
    /// Set after any call returned Fatal: from then on no function of this library is
    /// called, and it is never unloaded.
    fatal: AtomicBool,
    library: ManuallyDrop<libloading::Library>,
}

impl Library {
    /// Opens `path` privately and binds the common functions of its standard (FMI 3.0
    /// if `fmi3`) and, if `co_simulation`, the Co-Simulation ones, failing with the
    /// name of the first missing one, as FMPy does. Model Exchange functions are bound
    /// when an instance is created for it ([`bind`](Self::bind)), so that a binary
    /// without them still loads for Co-Simulation.
    pub(crate) fn load(
        path: &Path,
        directory: Arc<tempfile::TempDir>,
        fmi3: bool,
        co_simulation: bool,
    ) -> Result<Library, LoadFailure> {
        let library = open_private(path).map_err(LoadFailure::Open)?;
        let missing = LoadFailure::MissingSymbol;
        // SAFETY: the symbols are functions of that standard with the declared
        // signatures; the pointers stay valid because `library` is kept alive (and
        // only unloaded after the last instance, which holds an `Arc<Library>`).
        let standard: Box<dyn Standard> = unsafe {
            if fmi3 {
                Box::new(Fmi3(
                    Tables::load(&library, co_simulation).map_err(missing)?,
                ))
            } else {
                Box::new(Fmi2(
                    Tables::load(&library, co_simulation).map_err(missing)?,
                ))
            }
        };
        Ok(Library {
            uniform: standard.uniform(),
            uniform_me: OnceLock::new(),
            standard,
            _directory: directory,
            fatal: AtomicBool::new(false),
            library: ManuallyDrop::new(library),
        })
    }

    /// The standard's functions.
    #[inline]
    pub(crate) fn standard(&self) -> &dyn Standard {
        &*self.standard
    }

    /// The functions both standards declare alike.
    #[inline]
    pub(crate) fn uniform(&self) -> &Uniform {
        &self.uniform
    }

    /// Those of Model Exchange, once bound.
    #[inline]
    pub(crate) fn uniform_me(&self) -> Option<&UniformMe> {
        self.uniform_me.get()
    }

    /// Binds the functions of `interface`, failing with the first missing symbol.
    pub(crate) fn bind(&self, interface: Interface) -> Result<(), &'static str> {
        self.standard.bind(&self.library, interface)?;
        if let Some(uniform) = self.standard.uniform_me() {
            let _ = self.uniform_me.set(uniform);
        }
        Ok(())
    }

    /// Whether a call returned Fatal.
    #[inline]
    pub(crate) fn is_fatal(&self) -> bool {
        self.fatal.load(Ordering::SeqCst)
    }

    /// Marks the library unusable.
    pub(crate) fn set_fatal(&self) {
        self.fatal.store(true, Ordering::SeqCst);
    }
}

impl Drop for Library {
    fn drop(&mut self) {
        if !self.is_fatal() {
            // SAFETY: dropped exactly once, here; no instance is alive (each holds an Arc).
            unsafe { ManuallyDrop::drop(&mut self.library) };
        }
    }
}

//! Link options of the FMU binary: as for the FMI 2.0 build.
fn main() {
    // Importers dlclose the library after fmi3FreeInstance; nodelete keeps its code
    // mapped so that thread-local destructors registered by the Rust runtime stay valid.
    println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
}

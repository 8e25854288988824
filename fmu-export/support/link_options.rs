// The link options every FMU binary of the workspace needs, written once and included
// by the `build.rs` of each FMU crate (FMI 2.0 and 3.0 builds alike).

/// Prints the link options of the FMU binary being built.
///
/// Importers unload the library after freeing its last instance (`fmi2FreeInstance`,
/// `fmi3FreeInstance`); `nodelete` keeps its code mapped so that thread-local
/// destructors registered by the Rust runtime stay valid. It is an ELF linker option
/// (MinGW's ld refuses `-z`): the Windows build pins itself on its first instantiation
/// instead (fmu-export's `ffi2.rs`).
fn print_link_options() {
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let family = std::env::var("CARGO_CFG_TARGET_FAMILY").unwrap_or_default();
    let elf = !matches!(os.as_str(), "windows" | "macos" | "ios" | "uefi") && family != "wasm";
    if elf {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
    }
}

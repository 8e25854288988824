//! Writes `modelDescription.xml` and `documentation/index.html` of the
//! NonlinearController FMU into the directory given as the only argument.
fn main() -> std::process::ExitCode {
    fmu_export::write_fmu_files_main::<controller_fmu::NonlinearController>()
}

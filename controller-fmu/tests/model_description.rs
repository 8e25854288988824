//! The committed FMI 2.0 `modelDescription.xml` is what the variable table generates, and
//! it carries the GUID the binary accepts.

use controller_fmu::NonlinearController;
use fmu_export::Standard;

#[test]
fn committed_model_description_is_current() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let committed = dir.join("modelDescription.xml");
    fmu_export::check_committed_model_description_for::<NonlinearController>(
        Standard::Fmi2,
        &committed,
    )
    .unwrap_or_else(|e| panic!("{e}"));
}

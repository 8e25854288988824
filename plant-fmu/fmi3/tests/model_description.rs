//! The committed FMI 3.0 `modelDescription.xml` is what the variable table generates, and
//! it carries the GUID the binary accepts.

use fmu_export::Standard;
use plant_fmu3::InvertedPendulum;

#[test]
fn committed_model_description_is_current() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let committed = dir.join("modelDescription.xml");
    fmu_export::check_committed_model_description_for::<InvertedPendulum>(
        Standard::Fmi3,
        &committed,
    )
    .unwrap_or_else(|e| panic!("{e}"));
}

//! The committed FMI 3.0 `modelDescription.xml` is what the table generates.

use controller_fmu3::NonlinearController;
use fmu_export::Standard;

#[test]
fn committed_fmi3_model_description_is_current() {
    let committed = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription.xml");
    fmu_export::check_committed_model_description_for::<NonlinearController>(
        Standard::Fmi3,
        &committed,
    )
    .unwrap();
}

//! The committed FMI 2.0 `modelDescription.xml` is what the variable table generates, and
//! it carries the GUID the binary accepts.

use fmu_export::Standard;
use plant_fmu::InvertedPendulum;

#[test]
fn committed_model_description_is_current() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let committed = dir.join("modelDescription.xml");
    fmu_export::check_committed_model_description_for::<InvertedPendulum>(
        Standard::Fmi2,
        &committed,
    )
    .unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn the_guid_is_computed_once_and_is_the_table_hash() {
    use fmu_export::{FmuModel, model_guid};
    let first = model_guid::<InvertedPendulum>();
    // Cached: the same string, not a new one.
    assert!(std::ptr::eq(first, model_guid::<InvertedPendulum>()));
    assert_eq!(
        first,
        model_description::guid(InvertedPendulum::info(), InvertedPendulum::variables())
    );
}

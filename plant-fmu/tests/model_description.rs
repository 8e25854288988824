//! The committed FMI 2.0 `modelDescription.xml` is what the variable table generates, and
//! it carries the GUID the binary accepts.

fmu_export::committed_model_description_test!(
    plant_fmu::InvertedPendulum,
    fmu_export::Standard::Fmi2
);

#[test]
fn the_guid_is_computed_once_and_is_the_table_hash() {
    use fmu_export::{FmuModel, model_guid};
    use plant_fmu::InvertedPendulum;
    let first = model_guid::<InvertedPendulum>();
    // Cached: the same string, not a new one.
    assert!(std::ptr::eq(first, model_guid::<InvertedPendulum>()));
    assert_eq!(
        first,
        model_description::guid(InvertedPendulum::info(), InvertedPendulum::variables())
    );
}

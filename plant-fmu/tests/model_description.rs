//! The committed modelDescription.xml is what the variable table generates, and its
//! GUID is the one the binary accepts.

use fmu_export::{
    FmuModel, check_committed_model_description, model_description_xml_fmi2, model_guid,
};
use plant_fmu::InvertedPendulum;
use std::path::Path;

#[test]
fn committed_model_description_is_current() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription.xml");
    if let Err(e) = check_committed_model_description::<InvertedPendulum>(&committed) {
        panic!("{e}");
    }
}

#[test]
fn xml_carries_the_binary_guid_and_identifier() {
    let xml = model_description_xml_fmi2::<InvertedPendulum>().expect("the table is valid");
    assert!(xml.contains(&format!("guid=\"{}\"", model_guid::<InvertedPendulum>())));
    let identifier = InvertedPendulum::info().model_identifier;
    assert!(xml.contains(&format!("<CoSimulation modelIdentifier=\"{identifier}\"")));
}

#[test]
fn the_guid_is_computed_once_and_is_the_table_hash() {
    let first = model_guid::<InvertedPendulum>();
    // Cached: the same string, not a new one.
    assert!(std::ptr::eq(first, model_guid::<InvertedPendulum>()));
    assert_eq!(
        first,
        model_description::guid(InvertedPendulum::info(), InvertedPendulum::variables())
    );
}

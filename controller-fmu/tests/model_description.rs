//! The committed modelDescription.xml is what the variable table generates, and its
//! GUID is the one the binary accepts.

use controller_fmu::NonlinearController;
use fmu_export::{
    FmuModel, check_committed_model_description, model_description_xml_fmi2, model_guid,
};
use std::path::Path;

#[test]
fn committed_model_description_is_current() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription.xml");
    if let Err(e) = check_committed_model_description::<NonlinearController>(&committed) {
        panic!("{e}");
    }
}

#[test]
fn xml_carries_the_binary_guid_and_identifier() {
    let xml = model_description_xml_fmi2::<NonlinearController>().expect("the table is valid");
    assert!(xml.contains(&format!("guid=\"{}\"", model_guid::<NonlinearController>())));
    let identifier = NonlinearController::info().model_identifier;
    assert!(xml.contains(&format!("<CoSimulation modelIdentifier=\"{identifier}\"")));
}

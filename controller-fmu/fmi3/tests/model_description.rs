//! The committed FMI 3.0 `modelDescription.xml` is what the variable table generates, and
//! it carries the GUID the binary accepts.

fmu_export::committed_model_description_test!(
    controller_fmu3::NonlinearController,
    fmu_export::Standard::Fmi3
);

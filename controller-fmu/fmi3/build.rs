//! Link options of the FMU binary, shared by every FMU crate.
include!("../../fmu-export/support/link_options.rs");

fn main() {
    print_link_options();
}

//! The boundary search gives the same numbers on any number of threads.

use an_choi::sweep::Law;
use report::study::{self, BoundaryRequest};

#[test]
fn boundaries_do_not_depend_on_the_thread_count() {
    let base = an_choi::scenario::builtin_in(&report::workspace_root());
    let configurations = study::main_configurations();
    let rig = configurations
        .iter()
        .position(|c| c.name == study::RIG)
        .unwrap();
    let requests: Vec<BoundaryRequest> = Law::BOTH
        .iter()
        .map(|&law| BoundaryRequest {
            configuration: rig,
            law,
            scan_step: 0.1,
        })
        .collect();
    let found: Vec<_> = [1, 2, 3]
        .into_iter()
        .map(|threads| {
            let engine = study::engine(&base, configurations.clone(), Some(threads)).unwrap();
            study::boundaries(&engine, &requests, report::RESOLUTION).unwrap()
        })
        .collect();
    assert_eq!(found[0], found[1]);
    assert_eq!(found[0], found[2]);
    for b in &found[0] {
        assert!(b.first_failure - b.boundary <= report::RESOLUTION * (1.0 + 1e-9));
        assert!(!b.failure.success());
        assert!(b.boundary > 0.5, "{b:?}");
    }
}

//! The An & Choi (1995) cart-pendulum study, run through the FMUs on the general FMI
//! master ([`harness`]).
//!
//! The master knows nothing of pendulums; everything that does is here:
//!
//! - [`scenario`]: the default scenario (plant and controller in closed loop) and the
//!   `study = "an-choi"` tag that marks the study's scenarios;
//! - [`summary`]: the cart-pendulum lines of a run's summary (fell, settling time,
//!   max |z|, max |u|);
//! - [`sweep`]: the success criterion, the configurations, and regions of attraction
//!   from many runs in parallel (boundaries, grids, shards and merge);
//! - [`design`]: `cosim design`, gains by pole placement and LQR;
//! - [`bench`](mod@bench): `cosim bench`, the cost of the FMI layer and of MCAP
//!   logging against the model code called directly;
//! - [`crosscheck`]: reference results for the FMI cross-check files, and
//!   [`crosscheck_files`], the files themselves (`cargo xtask crosscheck`, through the
//!   `crosscheck-files` binary).
//!
//! The `report` crate builds the reproduction report on this crate; the `cosim`
//! binary wires it and the master together.

pub mod bench;
pub mod crosscheck;
pub mod crosscheck_files;
pub mod design;
pub mod error;
pub mod scenario;
pub mod summary;
pub mod sweep;

pub use error::{Error, Result};
pub use summary::{PendulumSummary, PendulumSummaryObserver};

//! quietwheel-master: the genetic-algorithm master. It owns the optimisation state and the
//! run directory, publishes candidate designs as jobs over Zenoh, collects the workers'
//! results and never computes physics itself (embedded workers run the worker crate's code).

pub mod bench;
pub mod config;
pub mod dispatch;
pub mod front_report;
pub mod ga;
pub mod nsga2;
pub mod optimise;
pub mod perforated_noise_report;
pub mod perforated_report;
pub mod plot;
pub mod progress;
pub mod rng;
pub mod run_summary;
pub mod runner;
pub mod status;
pub mod store;
pub mod study_report;
pub mod surface;
pub mod track_report;
pub mod track_study;
pub mod units;
pub mod wheel_report;

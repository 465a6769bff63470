//! quietwheel-worker: the stateless evaluator. It finds runs through their masters'
//! liveliness tokens, announces itself with a token of its own, grants credits, evaluates
//! the jobs it is sent with `quietwheel_core` and publishes the results. It keeps nothing
//! but a cache of evaluators built from configs fetched by content hash, so it may join or
//! leave at any time. The master binary runs the same code in-process (embedded mode).

pub mod net;
pub mod throttle;
pub mod worker;

pub use net::NetworkArgs;
pub use throttle::Throttle;
pub use worker::{WorkerOptions, default_worker_id, host_name, run_worker};

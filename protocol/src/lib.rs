//! quietwheel-protocol: what master and workers say to each other over Zenoh.
//!
//! * [`messages`]: versioned message types (evaluation config named by content hash, jobs,
//!   results, credits, worker announcements).
//! * [`codec`]: the envelope (magic, protocol version, message kind) around a bincode body;
//!   decoding never panics and rejects oversized, malformed or wrong-version payloads.
//! * [`keys`]: the key expressions, all under `<prefix>/v<version>/<run>/...`, so runs and
//!   protocol versions never cross.

pub mod codec;
pub mod keys;
pub mod messages;

/// Version of the wire protocol; part of every key expression and every envelope.
pub const PROTOCOL_VERSION: u16 = 2;

pub use codec::{DecodeError, WireMessage, decode, encode};
pub use keys::{KeyError, RunKeys};
pub use messages::{
    ConfigHash, ConfigReply, Credit, Job, JobBatch, JobResult, JobsStarted, ResultStatus,
    RunStatus, Timings, WorkerHello, WorkerRefused, WorkerStatus,
};

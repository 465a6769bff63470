//! Message types of the wire protocol.
//!
//! Flow: the master serves the evaluation config on a queryable, named by the SHA-256 of
//! its encoding; a worker announces itself and its limits ([`WorkerHello`]) and grants
//! credits ([`Credit`]); the master sends at most that many jobs, in batches no larger
//! than the worker accepts ([`JobBatch`]), to that worker only; the worker says which jobs
//! it begins to evaluate ([`JobsStarted`], or on the result it sends just before) and
//! answers each job with a [`JobResult`], which also grants new credit.

use crate::codec::{DecodeError, WireMessage};
use quietwheel_core::{EvaluationConfig, Outcome};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fmt;

/// Longest run id or worker id accepted (they are key-expression chunks).
pub const MAX_ID_LEN: usize = 64;
/// Most genes a genome on the wire may have.
pub const MAX_GENES: usize = 1024;
/// Most jobs in one batch.
pub const MAX_BATCH: usize = 4096;

/// SHA-256 of the bincode encoding of an [`EvaluationConfig`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ConfigHash(pub [u8; 32]);

impl ConfigHash {
    pub fn of(config: &EvaluationConfig) -> Self {
        let bytes = bincode::serde::encode_to_vec(config, bincode::config::standard())
            .expect("encoding into memory does not fail");
        Self(Sha256::digest(&bytes).into())
    }

    /// Lower-case hex, as used in key expressions and file names.
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }

    pub fn from_hex(text: &str) -> Option<Self> {
        if text.len() != 64 || !text.is_ascii() {
            return None;
        }
        let mut out = [0u8; 32];
        for (i, byte) in out.iter_mut().enumerate() {
            *byte = u8::from_str_radix(&text[2 * i..2 * i + 2], 16).ok()?;
        }
        Some(Self(out))
    }
}

impl fmt::Debug for ConfigHash {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ConfigHash({})", &self.to_hex()[..16])
    }
}

impl fmt::Display for ConfigHash {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_hex())
    }
}

/// 64-bit FNV-1a, fed as bytes arrive: the genome digests of results, and the run store's
/// row checksums and log seal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fnv64(u64);

impl Default for Fnv64 {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv64 {
    pub fn update(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            self.0 ^= u64::from(byte);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }

    /// The digest of `bytes`.
    pub fn of(bytes: &[u8]) -> Self {
        let mut hash = Self::default();
        hash.update(bytes);
        hash
    }

    pub fn value(self) -> u64 {
        self.0
    }

    /// 16 lower-case hex digits.
    pub fn hex(self) -> String {
        format!("{:016x}", self.0)
    }
}

/// 64-bit FNV-1a digest of a genome's bits: lets the master check that a result answers
/// the genome it sent.
pub fn genome_digest(genome: &[f64]) -> u64 {
    let mut hash = Fnv64::default();
    for value in genome {
        hash.update(&value.to_bits().to_le_bytes());
    }
    hash.value()
}

/// Whether a string may be used as a run id or worker id (one key-expression chunk).
pub fn is_valid_id(id: &str) -> bool {
    !id.is_empty()
        && id.len() <= MAX_ID_LEN
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.'))
}

/// Reply of the master's config queryable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfigReply {
    pub hash: ConfigHash,
    pub config: EvaluationConfig,
}

impl ConfigReply {
    /// Checks that the config really has the hash it is named by.
    pub fn verify(&self) -> Result<(), DecodeError> {
        if ConfigHash::of(&self.config) != self.hash {
            return Err(DecodeError::Invalid(
                "config content does not match its hash".into(),
            ));
        }
        Ok(())
    }
}

impl WireMessage for ConfigReply {
    const KIND: u8 = 1;
    const MAX_BYTES: usize = 16 << 20;
}

/// A worker's announcement when it joins a run, with the limits the master must keep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkerHello {
    pub worker_id: String,
    pub host: String,
    /// Evaluations the worker runs at once.
    pub slots: u32,
    /// Most jobs the worker takes in one batch.
    pub max_batch: u32,
    /// Most jobs the worker holds at once, queued and running (the credit it grants in
    /// all); jobs beyond it are refused.
    pub max_outstanding: u32,
    /// Version of the worker program.
    pub software: String,
    /// Random for each time a worker process joins a run: two live workers announcing
    /// one id are told apart by it.
    pub instance: u64,
}

impl WorkerHello {
    pub fn validate(&self) -> Result<(), DecodeError> {
        if self.max_batch == 0 || self.max_batch as usize > MAX_BATCH {
            return Err(DecodeError::Invalid(format!(
                "max_batch {} outside 1..={MAX_BATCH}",
                self.max_batch
            )));
        }
        if self.max_outstanding == 0 {
            return Err(DecodeError::Invalid("max_outstanding is 0".into()));
        }
        Ok(())
    }
}

impl WireMessage for WorkerHello {
    const KIND: u8 = 2;
    const MAX_BYTES: usize = 4096;
}

/// The master's refusal of a worker that announced an id another live worker of the run
/// uses: the refused instance leaves the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkerRefused {
    pub worker_id: String,
    /// The refused announcement's [`WorkerHello::instance`].
    pub instance: u64,
    pub reason: String,
}

impl WireMessage for WorkerRefused {
    const KIND: u8 = 7;
    const MAX_BYTES: usize = 4096;
}

/// Permission for the master to send `grant` more jobs to this worker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Credit {
    pub worker_id: String,
    pub grant: u32,
}

impl WireMessage for Credit {
    const KIND: u8 = 3;
    const MAX_BYTES: usize = 256;
}

/// One design to evaluate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Job {
    pub run_id: String,
    /// Unique within the run; results are matched by it.
    pub job_id: u64,
    pub generation: u32,
    /// Position of the design in its generation or sweep.
    pub index: u32,
    pub config_hash: ConfigHash,
    pub genome: Vec<f64>,
}

/// Jobs assigned to one worker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JobBatch {
    pub jobs: Vec<Job>,
}

impl JobBatch {
    pub fn validate(&self) -> Result<(), DecodeError> {
        if self.jobs.len() > MAX_BATCH {
            return Err(DecodeError::Invalid(format!(
                "{} jobs in one batch, at most {MAX_BATCH}",
                self.jobs.len()
            )));
        }
        if let Some(job) = self.jobs.iter().find(|j| j.genome.len() > MAX_GENES) {
            return Err(DecodeError::Invalid(format!(
                "job {} has {} genes, at most {MAX_GENES}",
                job.job_id,
                job.genome.len()
            )));
        }
        Ok(())
    }
}

impl WireMessage for JobBatch {
    const KIND: u8 = 4;
    const MAX_BYTES: usize = 1 << 20;
}

/// Wall times measured by the worker, in microseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// From arrival at the worker to the start of the evaluation.
    pub queued_us: u64,
    /// The evaluation itself (config fetch excluded).
    pub evaluation_us: u64,
}

/// What became of a job at the worker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ResultStatus {
    /// The design was evaluated.
    Evaluated(Outcome),
    /// The worker could not evaluate it (config unavailable, shutting down): the master
    /// gives the job to another worker. Not an evaluation result.
    Rejected { reason: String },
}

/// Answer to one job.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JobResult {
    pub run_id: String,
    pub job_id: u64,
    pub worker_id: String,
    /// [`genome_digest`] of the job's genome.
    pub genome_digest: u64,
    pub status: ResultStatus,
    pub timings: Timings,
    /// New credit granted with this result (normally 1: the slot it frees).
    pub credit: u32,
    /// Jobs of the run this worker began to evaluate right after this one (saves a
    /// [`JobsStarted`] message per job).
    pub started: Vec<u64>,
}

impl WireMessage for JobResult {
    const KIND: u8 = 5;
    const MAX_BYTES: usize = 1 << 20;
}

/// Jobs a worker has begun to evaluate (the evaluator built, the evaluation under way):
/// only such a job's loss counts as a failed attempt.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JobsStarted {
    pub run_id: String,
    pub worker_id: String,
    pub job_ids: Vec<u64>,
}

impl WireMessage for JobsStarted {
    const KIND: u8 = 6;
    const MAX_BYTES: usize = 64 << 10;
}

/// One worker of a run as its master sees it (part of [`RunStatus`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkerStatus {
    pub worker_id: String,
    pub host: String,
    /// Evaluations at once, as announced.
    pub slots: u32,
    /// Results taken from it in this master process.
    pub evaluations: u64,
    /// Median evaluation time of its last (at most 256) results [ms].
    pub median_evaluation_ms: Option<f64>,
    /// Seconds since its last message.
    pub last_seen_s: f64,
    /// Jobs it holds now (sent, not answered).
    pub outstanding: u32,
}

/// A running master's answer to a status query on `<run>/status`: its workers, its queue,
/// retries and where the run stands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunStatus {
    pub run_id: String,
    /// The objective the run minimises (the primary one of a multi-objective run).
    pub objective: String,
    /// The generation being evaluated, and the last one the run may reach.
    pub generation: u32,
    pub max_generations: u32,
    /// Best feasible objective so far.
    pub best: Option<f64>,
    /// Designs evaluated in the run so far (all processes of a resumed run).
    pub evaluations: u64,
    /// Jobs of the current batch waiting for a worker, and sent but not answered.
    pub queued: u64,
    pub in_flight: u64,
    /// Jobs put back after a lost worker or a passed deadline, and given up.
    pub requeued_lost_worker: u64,
    pub requeued_deadline: u64,
    pub abandoned: u64,
    /// Messages dropped as malformed, duplicate or from a worker a job was not sent to.
    pub dropped_messages: u64,
    /// Seconds since the master started serving the run.
    pub uptime_s: f64,
    pub workers: Vec<WorkerStatus>,
}

impl WireMessage for RunStatus {
    const KIND: u8 = 8;
    const MAX_BYTES: usize = 1 << 20;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode, encode};
    use proptest::prelude::*;
    use quietwheel_core::analytic::RastriginConfig;
    use quietwheel_core::{GeneSpec, GenomeSchema, Problem};

    fn config() -> EvaluationConfig {
        EvaluationConfig {
            genes: GenomeSchema {
                genes: vec![GeneSpec {
                    name: "x".into(),
                    lower: -1.0,
                    upper: 1.0,
                    integer: false,
                    active_when: None,
                }],
            },
            problem: Problem::ConstrainedRastrigin(RastriginConfig {
                min_sum: 0.5,
                cost_ms: 0,
            }),
        }
    }

    fn job(genome: Vec<f64>) -> Job {
        Job {
            run_id: "run-1".into(),
            job_id: 7 << 32 | 3,
            generation: 7,
            index: 3,
            config_hash: ConfigHash::of(&config()),
            genome,
        }
    }

    #[test]
    fn hash_is_stable_and_content_sensitive() {
        let a = ConfigHash::of(&config());
        assert_eq!(a, ConfigHash::of(&config()));
        let mut other = config();
        other.genes.genes[0].upper = 2.0;
        assert_ne!(a, ConfigHash::of(&other));
        assert_eq!(ConfigHash::from_hex(&a.to_hex()), Some(a));
        assert_eq!(ConfigHash::from_hex("zz"), None);
        assert_eq!(ConfigHash::from_hex(&"é".repeat(32)), None);
    }

    #[test]
    fn config_reply_verifies_its_hash() {
        let mut reply = ConfigReply {
            hash: ConfigHash::of(&config()),
            config: config(),
        };
        let back: ConfigReply = decode(&encode(&reply)).unwrap();
        assert_eq!(back, reply);
        assert!(back.verify().is_ok());
        reply.config.genes.genes[0].lower = -2.0;
        assert!(reply.verify().is_err());
    }

    #[test]
    fn wheel_problem_configs_round_trip_with_every_optional_part() {
        // Every optional field set and unset: bincode is not self-describing, so a field
        // skipped when serialising would break the reply.
        use quietwheel_core::pipeline::wheel_section::WheelProblemConfig;
        use quietwheel_core::track::TrackModel;
        for outline in [None, Some("0 0\n0.1 0\n0.1 0.1\n0 0.1\n".to_string())] {
            let mut problem = WheelProblemConfig::default();
            problem.track.rail_outline = outline;
            problem.track.model = TrackModel::Deformable;
            let config = EvaluationConfig {
                problem: Problem::WheelSection(Box::new(problem)),
                ..config()
            };
            let reply = ConfigReply {
                hash: ConfigHash::of(&config),
                config,
            };
            assert_eq!(decode::<ConfigReply>(&encode(&reply)).unwrap(), reply);
        }
        // The track problem, with and without its optional limits.
        use quietwheel_core::pipeline::track_section::TrackSectionConfig;
        for limit in [None, Some(0.85)] {
            let problem = TrackSectionConfig {
                min_mass_fraction: limit,
                min_vertical_bending_fraction: limit,
                ..TrackSectionConfig::default()
            };
            let config = EvaluationConfig {
                problem: Problem::TrackSection(Box::new(problem)),
                ..config()
            };
            let reply = ConfigReply {
                hash: ConfigHash::of(&config),
                config,
            };
            assert_eq!(decode::<ConfigReply>(&encode(&reply)).unwrap(), reply);
        }
    }

    #[test]
    fn fnv_matches_the_published_test_vectors() {
        // Fowler, Noll, Vo: FNV-1a 64 of "" and of "a".
        assert_eq!(Fnv64::of(b"").value(), 0xcbf2_9ce4_8422_2325);
        assert_eq!(Fnv64::of(b"a").value(), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(Fnv64::of(b"foobar").value(), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn every_message_round_trips() {
        let result = JobResult {
            run_id: "r".into(),
            job_id: 1,
            worker_id: "w".into(),
            genome_digest: genome_digest(&[1.0]),
            status: ResultStatus::Evaluated(Outcome::Infeasible {
                reason: "fatigue".into(),
                margin: -0.25,
                diagnostics: vec![("safety".into(), 0.8)],
            }),
            timings: Timings {
                queued_us: 3,
                evaluation_us: 99,
            },
            credit: 1,
            started: vec![2, 3],
        };
        assert_eq!(decode::<JobResult>(&encode(&result)).unwrap(), result);
        let notice = JobsStarted {
            run_id: "r".into(),
            worker_id: "w".into(),
            job_ids: vec![7],
        };
        assert_eq!(decode::<JobsStarted>(&encode(&notice)).unwrap(), notice);
        let refused = WorkerRefused {
            worker_id: "w".into(),
            instance: 7,
            reason: "duplicate".into(),
        };
        assert_eq!(decode::<WorkerRefused>(&encode(&refused)).unwrap(), refused);
        let batch = JobBatch {
            jobs: vec![job(vec![0.25, -0.0, 1e300]), job(vec![])],
        };
        assert_eq!(decode::<JobBatch>(&encode(&batch)).unwrap(), batch);
        let hello = WorkerHello {
            worker_id: "host-1".into(),
            host: "host".into(),
            slots: 2,
            max_batch: 3,
            max_outstanding: 3,
            software: "0.1.0".into(),
            instance: 42,
        };
        assert_eq!(decode::<WorkerHello>(&encode(&hello)).unwrap(), hello);
        assert!(hello.validate().is_ok());
        let impossible = WorkerHello {
            max_batch: 0,
            ..hello.clone()
        };
        assert!(impossible.validate().is_err());
        let credit = Credit {
            worker_id: "w".into(),
            grant: 4,
        };
        assert_eq!(decode::<Credit>(&encode(&credit)).unwrap(), credit);
        let status = RunStatus {
            run_id: "r".into(),
            objective: "law_dba".into(),
            generation: 3,
            max_generations: 15,
            best: Some(96.5),
            evaluations: 70,
            queued: 4,
            in_flight: 2,
            requeued_lost_worker: 1,
            requeued_deadline: 0,
            abandoned: 0,
            dropped_messages: 5,
            uptime_s: 12.5,
            workers: vec![WorkerStatus {
                worker_id: "w".into(),
                host: "h".into(),
                slots: 2,
                evaluations: 30,
                median_evaluation_ms: Some(412.0),
                last_seen_s: 0.2,
                outstanding: 2,
            }],
        };
        assert_eq!(decode::<RunStatus>(&encode(&status)).unwrap(), status);
        // A status is not a credit: the envelope's kind tells them apart.
        assert!(decode::<Credit>(&encode(&status)).is_err());
    }

    #[test]
    fn envelope_errors_are_reported() {
        let credit = Credit {
            worker_id: "w".into(),
            grant: 4,
        };
        let bytes = encode(&credit);
        assert_eq!(
            decode::<JobBatch>(&bytes),
            Err(DecodeError::WrongKind {
                found: Credit::KIND,
                expected: JobBatch::KIND
            })
        );
        let mut wrong_version = bytes.clone();
        wrong_version[4] = 9;
        assert!(matches!(
            decode::<Credit>(&wrong_version),
            Err(DecodeError::WrongVersion { found: 9, .. })
        ));
        let mut bad_magic = bytes.clone();
        bad_magic[0] = b'X';
        assert_eq!(decode::<Credit>(&bad_magic), Err(DecodeError::BadMagic));
        let mut trailing = bytes.clone();
        trailing.push(0);
        assert_eq!(
            decode::<Credit>(&trailing),
            Err(DecodeError::TrailingBytes(1))
        );
        assert_eq!(decode::<Credit>(&bytes[..3]), Err(DecodeError::TooShort(3)));
        assert!(matches!(
            decode::<Credit>(&bytes[..bytes.len() - 1]),
            Err(DecodeError::Malformed(_))
        ));
        let huge = vec![0u8; Credit::MAX_BYTES + 1];
        assert!(matches!(
            decode::<Credit>(&huge),
            Err(DecodeError::TooLarge { .. })
        ));
    }

    #[test]
    fn hostile_length_prefix_is_rejected_without_allocating() {
        // A JobBatch claiming 2^62 jobs in a handful of bytes.
        let mut bytes = encode(&JobBatch { jobs: vec![] });
        bytes.truncate(7);
        bytes.extend_from_slice(&[0xff, 0, 0, 0, 0, 0, 0, 0, 0x40]);
        assert!(matches!(
            decode::<JobBatch>(&bytes),
            Err(DecodeError::Malformed(_))
        ));
    }

    #[test]
    fn batch_validation_bounds_content() {
        let batch = JobBatch {
            jobs: vec![job(vec![0.0; MAX_GENES + 1])],
        };
        assert!(batch.validate().is_err());
        assert!(
            JobBatch {
                jobs: vec![job(vec![0.0; 4])]
            }
            .validate()
            .is_ok()
        );
    }

    #[test]
    fn ids_are_key_expression_safe() {
        assert!(is_valid_id("lab-pc3_worker.1"));
        for bad in ["", "a/b", "*", "a$b", "a?", "a#b", &"x".repeat(65)] {
            assert!(!is_valid_id(bad), "{bad:?}");
        }
    }

    proptest! {
        #[test]
        fn decoding_arbitrary_bytes_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
            let _ = decode::<JobBatch>(&bytes);
            let _ = decode::<JobResult>(&bytes);
            let _ = decode::<ConfigReply>(&bytes);
            let _ = decode::<Credit>(&bytes);
            let _ = decode::<WorkerHello>(&bytes);
        }

        #[test]
        fn decoding_corrupted_messages_never_panics(
            genome in proptest::collection::vec(any::<f64>(), 0..16),
            flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8),
        ) {
            let mut bytes = encode(&JobBatch { jobs: vec![job(genome)] });
            for (at, value) in flips {
                let n = bytes.len();
                bytes[at % n] ^= value;
            }
            let _ = decode::<JobBatch>(&bytes);
        }

        #[test]
        fn jobs_round_trip_bit_for_bit(genome in proptest::collection::vec(any::<f64>(), 0..64)) {
            let batch = JobBatch { jobs: vec![job(genome.clone())] };
            let back: JobBatch = decode(&encode(&batch)).unwrap();
            let bits = |g: &[f64]| g.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&back.jobs[0].genome), bits(&genome));
        }
    }
}

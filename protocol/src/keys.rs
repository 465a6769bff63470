//! Key expressions. Everything of a run lives under `<prefix>/v<version>/<run>/`:
//!
//! | key | what | who declares |
//! |---|---|---|
//! | `master` | liveliness token of the run's master | master |
//! | `worker/<worker>` | liveliness token of a worker serving the run | worker |
//! | `hello/<worker>` | [`crate::WorkerHello`] | worker puts |
//! | `credit/<worker>` | [`crate::Credit`] | worker puts |
//! | `job/<worker>` | [`crate::JobBatch`] for that worker only | master puts |
//! | `result/<worker>` | [`crate::JobResult`] | worker puts |
//! | `started/<worker>` | [`crate::JobsStarted`] | worker puts |
//! | `refused/<worker>` | [`crate::WorkerRefused`] | master puts |
//! | `config/<hash>` | [`crate::ConfigReply`] | master's queryable |
//! | `status` | [`crate::RunStatus`] | master's queryable |
//!
//! Workers find runs through the master tokens (`<prefix>/v<version>/*/master`).

use crate::PROTOCOL_VERSION;
use crate::messages::{ConfigHash, is_valid_id};
use thiserror::Error;

/// Default key prefix.
pub const DEFAULT_PREFIX: &str = "quietwheel";

#[derive(Debug, Error, PartialEq)]
pub enum KeyError {
    #[error(
        "prefix {0:?} must be one or more '/'-separated chunks of letters, digits, '-', '_' or '.'"
    )]
    BadPrefix(String),
    #[error(
        "id {0:?} must be 1 to 64 letters, digits, '-', '_' or '.' (no '/', '*', '$', '?' or '#')"
    )]
    BadId(String),
}

/// Checks a key prefix (no wildcards, no empty chunks).
pub fn check_prefix(prefix: &str) -> Result<(), KeyError> {
    if prefix.split('/').all(is_valid_id) {
        Ok(())
    } else {
        Err(KeyError::BadPrefix(prefix.to_string()))
    }
}

/// Key expression matching the master tokens of every run under a prefix.
pub fn all_master_tokens(prefix: &str) -> String {
    format!("{prefix}/v{PROTOCOL_VERSION}/*/master")
}

/// Key expression matching the status queryables of every run under a prefix.
pub fn all_run_status(prefix: &str) -> String {
    format!("{prefix}/v{PROTOCOL_VERSION}/*/status")
}

/// Run id of a master-token key, if the key is one.
pub fn run_of_master_token(prefix: &str, key: &str) -> Option<String> {
    let rest = key.strip_prefix(&format!("{prefix}/v{PROTOCOL_VERSION}/"))?;
    let run = rest.strip_suffix("/master")?;
    is_valid_id(run).then(|| run.to_string())
}

/// The keys of one run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunKeys {
    base: String,
    run: String,
}

impl RunKeys {
    pub fn new(prefix: &str, run: &str) -> Result<Self, KeyError> {
        check_prefix(prefix)?;
        if !is_valid_id(run) {
            return Err(KeyError::BadId(run.to_string()));
        }
        Ok(Self {
            base: format!("{prefix}/v{PROTOCOL_VERSION}/{run}"),
            run: run.to_string(),
        })
    }

    pub fn run(&self) -> &str {
        &self.run
    }

    /// `<prefix>/v<version>/<run>`: every key of the run lies under it.
    pub fn base(&self) -> &str {
        &self.base
    }

    pub fn master_token(&self) -> String {
        format!("{}/master", self.base)
    }

    pub fn worker_token(&self, worker: &str) -> String {
        format!("{}/worker/{worker}", self.base)
    }

    pub fn all_worker_tokens(&self) -> String {
        format!("{}/worker/*", self.base)
    }

    pub fn hello(&self, worker: &str) -> String {
        format!("{}/hello/{worker}", self.base)
    }

    pub fn credit(&self, worker: &str) -> String {
        format!("{}/credit/{worker}", self.base)
    }

    pub fn jobs(&self, worker: &str) -> String {
        format!("{}/job/{worker}", self.base)
    }

    pub fn result(&self, worker: &str) -> String {
        format!("{}/result/{worker}", self.base)
    }

    pub fn refused(&self, worker: &str) -> String {
        format!("{}/refused/{worker}", self.base)
    }

    pub fn started(&self, worker: &str) -> String {
        format!("{}/started/{worker}", self.base)
    }

    pub fn config(&self, hash: &ConfigHash) -> String {
        format!("{}/config/{}", self.base, hash.to_hex())
    }

    pub fn status(&self) -> String {
        format!("{}/status", self.base)
    }

    pub fn all_configs(&self) -> String {
        format!("{}/config/*", self.base)
    }

    /// The last chunk of `key` if it lies directly under `<run>/<kind>/` and is a valid id:
    /// the worker id of a token, hello, credit or result key.
    pub fn leaf<'k>(&self, kind: &str, key: &'k str) -> Option<&'k str> {
        let rest = key.strip_prefix(self.base.as_str())?;
        let leaf = rest
            .strip_prefix('/')?
            .strip_prefix(kind)?
            .strip_prefix('/')?;
        is_valid_id(leaf).then_some(leaf)
    }

    /// The config hash named by a config key.
    pub fn config_hash_of(&self, key: &str) -> Option<ConfigHash> {
        ConfigHash::from_hex(self.leaf("config", key)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_carry_version_and_run() {
        let keys = RunKeys::new("lab/quietwheel", "run-7").unwrap();
        assert_eq!(keys.master_token(), "lab/quietwheel/v2/run-7/master");
        assert_eq!(keys.jobs("w1"), "lab/quietwheel/v2/run-7/job/w1");
        assert_eq!(
            keys.leaf("result", "lab/quietwheel/v2/run-7/result/w1"),
            Some("w1")
        );
        assert_eq!(
            keys.leaf("result", "lab/quietwheel/v2/run-8/result/w1"),
            None
        );
        assert_eq!(
            keys.leaf("result", "lab/quietwheel/v2/run-7/credit/w1"),
            None
        );
        assert_eq!(
            keys.leaf("result", "lab/quietwheel/v2/run-7/result/a/b"),
            None
        );
        assert_eq!(
            run_of_master_token("lab/quietwheel", &keys.master_token()).as_deref(),
            Some("run-7")
        );
        assert_eq!(run_of_master_token("other", &keys.master_token()), None);
        assert_eq!(keys.status(), "lab/quietwheel/v2/run-7/status");
        assert_eq!(
            all_run_status("lab/quietwheel"),
            "lab/quietwheel/v2/*/status"
        );
    }

    #[test]
    fn bad_ids_and_prefixes_are_refused() {
        assert!(RunKeys::new("quietwheel", "a/b").is_err());
        assert!(RunKeys::new("quiet*", "a").is_err());
        assert!(RunKeys::new("a//b", "a").is_err());
        assert!(RunKeys::new("", "a").is_err());
    }

    #[test]
    fn config_keys_round_trip() {
        let keys = RunKeys::new(DEFAULT_PREFIX, "r").unwrap();
        let hash = ConfigHash([7; 32]);
        assert_eq!(keys.config_hash_of(&keys.config(&hash)), Some(hash));
        assert_eq!(keys.config_hash_of("quietwheel/v1/r/config/xyz"), None);
    }
}

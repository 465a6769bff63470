//! Starting a run on the network: the Zenoh session, the dispatcher and, in embedded
//! mode, in-process workers on the same session (the worker crate's own code), so that
//! one command runs a whole optimisation with no other process.

use crate::config::RunConfig;
use crate::dispatch::{DispatchOptions, Dispatcher};
use quietwheel_core::EvaluationLimits;
use quietwheel_protocol::RunKeys;
use quietwheel_worker::{NetworkArgs, WorkerOptions, host_name, run_worker};
use std::time::Duration;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tracing::warn;

/// A session with a dispatcher for one run and its local workers.
pub struct RunNetwork {
    pub session: zenoh::Session,
    pub dispatcher: Dispatcher,
    stop_local: watch::Sender<bool>,
    local: Vec<JoinHandle<anyhow::Result<()>>>,
}

/// Default number of local workers: one per core.
pub fn default_local_workers() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

impl RunNetwork {
    pub async fn start(
        network: &NetworkArgs,
        run_id: &str,
        dispatch: DispatchOptions,
        local_workers: usize,
        limits: EvaluationLimits,
    ) -> anyhow::Result<Self> {
        let keys = RunKeys::new(&network.prefix, run_id)?;
        let session = network.open().await?;
        let dispatcher = Dispatcher::start(session.clone(), keys, dispatch).await?;
        let (stop_local, stop_rx) = watch::channel(false);
        let mut local = Vec::new();
        let host = host_name();
        for k in 0..local_workers {
            let mut options = WorkerOptions::new(format!("{host}-{}-local{k}", std::process::id()));
            options.prefix = network.prefix.clone();
            options.run = Some(run_id.to_string());
            options.shutdown_grace = Duration::from_secs(2);
            options.limits = limits;
            local.push(tokio::spawn(run_worker(
                session.clone(),
                options,
                stop_rx.clone(),
            )));
        }
        Ok(Self {
            session,
            dispatcher,
            stop_local,
            local,
        })
    }

    /// Stops the local workers and closes the session.
    pub async fn shutdown(self) {
        let _ = self.stop_local.send(true);
        for handle in self.local {
            match handle.await {
                Ok(Err(e)) => warn!("local worker: {e:#}"),
                Err(e) => warn!("local worker: {e}"),
                Ok(Ok(())) => {}
            }
        }
        drop(self.dispatcher);
        let _ = self.session.close().await;
    }
}

/// Dispatch options from a run config.
pub fn dispatch_options(config: &RunConfig) -> DispatchOptions {
    DispatchOptions {
        job_timeout: Duration::from_secs_f64(config.dispatch.job_timeout_s),
        max_attempts: config.dispatch.max_attempts,
        progress_every: Duration::from_secs(10),
    }
}

/// A run id: the study name, the UTC date and time, and a random suffix.
pub fn new_run_id(name: &str) -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (y, m, d) = civil_date(secs / 86_400);
    let t = secs % 86_400;
    format!(
        "{name}-{y:04}{m:02}{d:02}-{:02}{:02}{:02}-{:04x}",
        t / 3600,
        t / 60 % 60,
        t % 60,
        rand::random::<u16>()
    )
}

/// Gregorian date of a day count since 1970-01-01 (proleptic calendar, era arithmetic).
fn civil_date(days: u64) -> (u64, u64, u64) {
    let z = days + 719_468;
    let era = z / 146_097;
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + u64::from(month <= 2);
    (year, month, day)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates() {
        assert_eq!(civil_date(0), (1970, 1, 1));
        assert_eq!(civil_date(11_016), (2000, 2, 29));
        assert_eq!(civil_date(20_801), (2026, 12, 14));
    }

    #[test]
    fn run_ids_are_valid_key_chunks() {
        let id = new_run_id("rastrigin");
        assert!(quietwheel_protocol::messages::is_valid_id(&id), "{id}");
    }
}

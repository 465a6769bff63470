//! The worker's event loop: join runs, receive jobs, evaluate, answer (see the message flow
//! in `quietwheel_protocol::messages`).

use quietwheel_core::Evaluator;
use quietwheel_protocol::keys::{all_master_tokens, run_of_master_token};
use quietwheel_protocol::messages::{genome_digest, is_valid_id};
use quietwheel_protocol::{
    ConfigHash, ConfigReply, Credit, Job, JobBatch, JobResult, ResultStatus, RunKeys, Timings,
    WorkerHello, decode, encode,
};
use std::collections::HashMap;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::{OnceCell, mpsc, watch};
use tracing::{debug, info, warn};
use zenoh::Session;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::SampleKind;

/// Configs kept built at once; older ones are dropped first.
const MAX_CACHED_CONFIGS: usize = 8;

/// How a worker behaves.
#[derive(Clone, Debug)]
pub struct WorkerOptions {
    /// Unique id on the network (a key-expression chunk).
    pub worker_id: String,
    /// Evaluations run at once.
    pub slots: u32,
    /// Jobs requested beyond the slots, so the next job is at hand when one finishes.
    pub prefetch: u32,
    /// Key prefix.
    pub prefix: String,
    /// Serve only this run (default: every run found).
    pub run: Option<String>,
    /// How long to wait for a config from the master.
    pub config_timeout: Duration,
    /// How long in-flight evaluations may take to finish after a shutdown request.
    pub shutdown_grace: Duration,
}

impl WorkerOptions {
    pub fn new(worker_id: String) -> Self {
        Self {
            worker_id,
            slots: 1,
            prefetch: 1,
            prefix: quietwheel_protocol::keys::DEFAULT_PREFIX.into(),
            run: None,
            config_timeout: Duration::from_secs(10),
            shutdown_grace: Duration::from_secs(30),
        }
    }

    /// Checks the options; errors name the option and the allowed range.
    pub fn check(&self) -> anyhow::Result<()> {
        if !is_valid_id(&self.worker_id) {
            anyhow::bail!(
                "worker id {:?} must be 1 to 64 letters, digits, '-', '_' or '.'",
                self.worker_id
            );
        }
        if self.slots == 0 || self.slots > 1024 {
            anyhow::bail!("--slots must be between 1 and 1024, got {}", self.slots);
        }
        if self.prefetch > 4096 {
            anyhow::bail!(
                "--prefetch must be between 0 and 4096, got {}",
                self.prefetch
            );
        }
        if let Some(run) = &self.run {
            RunKeys::new(&self.prefix, run)?;
        }
        quietwheel_protocol::keys::check_prefix(&self.prefix)?;
        Ok(())
    }
}

/// This machine's host name, reduced to key-expression-safe characters.
pub fn host_name() -> String {
    let raw = std::env::var("HOSTNAME")
        .ok()
        .or_else(|| std::fs::read_to_string("/etc/hostname").ok())
        .unwrap_or_default();
    let clean: String = raw
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .take(40)
        .collect();
    if clean.is_empty() {
        "host".into()
    } else {
        clean
    }
}

/// A fresh worker id: host, process id and a random suffix.
pub fn default_worker_id() -> String {
    format!(
        "{}-{}-{:04x}",
        host_name(),
        std::process::id(),
        rand::random::<u16>()
    )
}

struct QueuedJob {
    run: String,
    epoch: u64,
    job: Job,
    arrived: Instant,
}

/// A run this worker serves; dropping it undeclares the token and the subscriber.
struct JoinedRun {
    epoch: u64,
    keys: RunKeys,
    results: Publisher<'static>,
    _token: LivelinessToken,
    _jobs: Subscriber<()>,
}

type EvaluatorCell = Arc<OnceCell<Arc<dyn Evaluator>>>;

struct Shared {
    session: Session,
    options: WorkerOptions,
    runs: Mutex<HashMap<String, Arc<JoinedRun>>>,
    configs: Mutex<Vec<(ConfigHash, EvaluatorCell)>>,
    shutting_down: AtomicBool,
    queued: Arc<AtomicUsize>,
    busy: AtomicUsize,
    evaluated: AtomicU64,
}

enum MasterEvent {
    Up(String),
    Down(String),
}

/// Runs a worker on `session` until `shutdown` turns true; then rejects what is queued
/// (the master gives it to others), lets running evaluations finish and leaves.
pub async fn run_worker(
    session: Session,
    options: WorkerOptions,
    mut shutdown: watch::Receiver<bool>,
) -> anyhow::Result<()> {
    options.check()?;
    let (job_tx, job_rx) = mpsc::unbounded_channel::<QueuedJob>();
    let shared = Arc::new(Shared {
        session: session.clone(),
        options: options.clone(),
        runs: Mutex::new(HashMap::new()),
        configs: Mutex::new(Vec::new()),
        shutting_down: AtomicBool::new(false),
        queued: Arc::new(AtomicUsize::new(0)),
        busy: AtomicUsize::new(0),
        evaluated: AtomicU64::new(0),
    });

    let job_rx = Arc::new(tokio::sync::Mutex::new(job_rx));
    let mut slots = Vec::new();
    for _ in 0..options.slots {
        let shared = shared.clone();
        let job_rx = job_rx.clone();
        slots.push(tokio::spawn(async move {
            loop {
                let next = job_rx.lock().await.recv().await;
                let Some(queued) = next else { break };
                shared.queued.fetch_sub(1, Ordering::SeqCst);
                shared.busy.fetch_add(1, Ordering::SeqCst);
                shared.process(queued).await;
                shared.busy.fetch_sub(1, Ordering::SeqCst);
            }
        }));
    }

    let (event_tx, mut events) = mpsc::unbounded_channel::<MasterEvent>();
    let prefix = options.prefix.clone();
    let masters_key = match &options.run {
        Some(run) => RunKeys::new(&prefix, run)?.master_token(),
        None => all_master_tokens(&prefix),
    };
    let _masters = session
        .liveliness()
        .declare_subscriber(&masters_key)
        .history(true)
        .callback(move |sample| {
            let Some(run) = run_of_master_token(&prefix, sample.key_expr().as_str()) else {
                warn!(key = %sample.key_expr(), "ignoring a master token with an invalid key");
                return;
            };
            let _ = event_tx.send(match sample.kind() {
                SampleKind::Put => MasterEvent::Up(run),
                SampleKind::Delete => MasterEvent::Down(run),
            });
        })
        .await
        .map_err(|e| anyhow::anyhow!("cannot watch for masters: {e}"))?;
    info!(worker = %options.worker_id, slots = options.slots, "worker ready, waiting for runs");

    let mut next_epoch = 0u64;
    loop {
        tokio::select! {
            event = events.recv() => match event {
                Some(MasterEvent::Up(run)) => {
                    next_epoch += 1;
                    if let Err(e) = shared.join(&run, next_epoch, job_tx.clone()).await {
                        warn!(run = %run, "cannot join run: {e:#}");
                    }
                }
                Some(MasterEvent::Down(run)) => shared.leave(&run),
                None => break,
            },
            changed = shutdown.changed() => {
                if changed.is_err() || *shutdown.borrow() {
                    break;
                }
            }
        }
    }

    // Shutdown: queued jobs are answered `Rejected` by the slots, running ones finish.
    shared.shutting_down.store(true, Ordering::SeqCst);
    let deadline = Instant::now() + options.shutdown_grace;
    while (shared.queued.load(Ordering::SeqCst) > 0 || shared.busy.load(Ordering::SeqCst) > 0)
        && Instant::now() < deadline
    {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    for slot in &slots {
        slot.abort();
    }
    let runs: Vec<String> = shared.runs.lock().unwrap().keys().cloned().collect();
    for run in runs {
        shared.leave(&run);
    }
    info!(
        worker = %options.worker_id,
        evaluated = shared.evaluated.load(Ordering::SeqCst),
        "worker stopped"
    );
    Ok(())
}

impl Shared {
    async fn join(
        &self,
        run: &str,
        epoch: u64,
        job_tx: mpsc::UnboundedSender<QueuedJob>,
    ) -> anyhow::Result<()> {
        if self.runs.lock().unwrap().contains_key(run) {
            return Ok(());
        }
        let worker = self.options.worker_id.clone();
        let keys = RunKeys::new(&self.options.prefix, run)?;
        let zerr = |what: &str, e: zenoh::Error| anyhow::anyhow!("{what}: {e}");

        // Subscribe before announcing, so no job can arrive unheard.
        let run_id = run.to_string();
        let jobs = self
            .session
            .declare_subscriber(keys.jobs(&worker))
            .callback({
                let run_id = run_id.clone();
                let queued = self.queued.clone();
                move |sample| {
                    let bytes = sample.payload().to_bytes();
                    let batch = match decode::<JobBatch>(&bytes).and_then(|b| {
                        b.validate()?;
                        Ok(b)
                    }) {
                        Ok(batch) => batch,
                        Err(e) => {
                            warn!(run = %run_id, "dropping a malformed job batch: {e}");
                            return;
                        }
                    };
                    let arrived = Instant::now();
                    for job in batch.jobs {
                        if job.run_id != run_id {
                            warn!(run = %run_id, job_run = %job.run_id, "dropping a job of another run");
                            continue;
                        }
                        queued.fetch_add(1, Ordering::SeqCst);
                        let _ = job_tx.send(QueuedJob {
                            run: run_id.clone(),
                            epoch,
                            job,
                            arrived,
                        });
                    }
                }
            })
            .await
            .map_err(|e| zerr("cannot subscribe to jobs", e))?;
        let results = self
            .session
            .declare_publisher(keys.result(&worker))
            .congestion_control(CongestionControl::Block)
            .await
            .map_err(|e| zerr("cannot declare the result publisher", e))?;
        let token = self
            .session
            .liveliness()
            .declare_token(keys.worker_token(&worker))
            .await
            .map_err(|e| zerr("cannot declare the worker token", e))?;
        let hello = WorkerHello {
            worker_id: worker.clone(),
            host: host_name(),
            slots: self.options.slots,
            software: env!("CARGO_PKG_VERSION").into(),
        };
        self.put(keys.hello(&worker), encode(&hello)).await?;
        let credit = Credit {
            worker_id: worker.clone(),
            grant: self.options.slots + self.options.prefetch,
        };
        self.runs.lock().unwrap().insert(
            run.to_string(),
            Arc::new(JoinedRun {
                epoch,
                keys: keys.clone(),
                results,
                _token: token,
                _jobs: jobs,
            }),
        );
        self.put(keys.credit(&worker), encode(&credit)).await?;
        info!(run = %run, worker = %worker, "joined run");
        Ok(())
    }

    fn leave(&self, run: &str) {
        if self.runs.lock().unwrap().remove(run).is_some() {
            info!(run = %run, worker = %self.options.worker_id, "left run");
        }
    }

    async fn put(&self, key: String, bytes: Vec<u8>) -> anyhow::Result<()> {
        self.session
            .put(key, bytes)
            .congestion_control(CongestionControl::Block)
            .await
            .map_err(|e| anyhow::anyhow!("put failed: {e}"))
    }

    /// The run the job came for, if the worker still serves it in the same epoch.
    fn current_run(&self, queued: &QueuedJob) -> Option<Arc<JoinedRun>> {
        let runs = self.runs.lock().unwrap();
        runs.get(&queued.run)
            .filter(|r| r.epoch == queued.epoch)
            .cloned()
    }

    async fn process(&self, queued: QueuedJob) {
        let Some(run) = self.current_run(&queued) else {
            debug!(
                job = queued.job.job_id,
                "dropping a job of a run left since"
            );
            return;
        };
        let job = &queued.job;
        let started = Instant::now();
        let queued_us = (started - queued.arrived).as_micros() as u64;
        let (status, evaluation_us) = if self.shutting_down.load(Ordering::SeqCst) {
            (
                ResultStatus::Rejected {
                    reason: "worker shutting down".into(),
                },
                0,
            )
        } else {
            match self.evaluator_for(&run.keys, job.config_hash).await {
                Err(reason) => (ResultStatus::Rejected { reason }, 0),
                Ok(evaluator) => {
                    let genome = job.genome.clone();
                    let t0 = Instant::now();
                    let outcome = tokio::task::spawn_blocking(move || {
                        std::panic::catch_unwind(AssertUnwindSafe(|| evaluator.evaluate(&genome)))
                    })
                    .await;
                    let us = t0.elapsed().as_micros() as u64;
                    let outcome = match outcome {
                        Ok(Ok(outcome)) => outcome,
                        Ok(Err(panic)) => {
                            let what = panic
                                .downcast_ref::<&str>()
                                .map(|s| s.to_string())
                                .or_else(|| panic.downcast_ref::<String>().cloned())
                                .unwrap_or_else(|| "unknown panic".into());
                            quietwheel_core::Outcome::error(format!("evaluation panicked: {what}"))
                        }
                        Err(e) => {
                            quietwheel_core::Outcome::error(format!("evaluation failed: {e}"))
                        }
                    };
                    self.evaluated.fetch_add(1, Ordering::SeqCst);
                    (ResultStatus::Evaluated(outcome), us)
                }
            }
        };
        // Credit only for the run's current epoch and while not shutting down: a result for
        // an earlier master of the run must not inflate the new master's credit count.
        let still_current = self.current_run(&queued).is_some();
        let credit = u32::from(still_current && !self.shutting_down.load(Ordering::SeqCst));
        let result = JobResult {
            run_id: run.keys.run().to_string(),
            job_id: job.job_id,
            worker_id: self.options.worker_id.clone(),
            genome_digest: genome_digest(&job.genome),
            status,
            timings: Timings {
                queued_us,
                evaluation_us,
            },
            credit,
        };
        if let Err(e) = run.results.put(encode(&result)).await {
            warn!(job = job.job_id, "cannot publish a result: {e}");
        }
    }

    async fn evaluator_for(
        &self,
        keys: &RunKeys,
        hash: ConfigHash,
    ) -> Result<Arc<dyn Evaluator>, String> {
        let cell = {
            let mut configs = self.configs.lock().unwrap();
            match configs.iter().position(|(h, _)| *h == hash) {
                Some(i) => configs[i].1.clone(),
                None => {
                    if configs.len() >= MAX_CACHED_CONFIGS {
                        configs.remove(0);
                    }
                    let cell: EvaluatorCell = Arc::new(OnceCell::new());
                    configs.push((hash, cell.clone()));
                    cell
                }
            }
        };
        cell.get_or_try_init(|| self.fetch_evaluator(keys, hash))
            .await
            .cloned()
    }

    async fn fetch_evaluator(
        &self,
        keys: &RunKeys,
        hash: ConfigHash,
    ) -> Result<Arc<dyn Evaluator>, String> {
        let replies = self
            .session
            .get(keys.config(&hash))
            .timeout(self.options.config_timeout)
            .await
            .map_err(|e| format!("cannot ask for config {}: {e}", &hash.to_hex()[..12]))?;
        while let Ok(reply) = replies.recv_async().await {
            let Ok(sample) = reply.result() else { continue };
            let bytes = sample.payload().to_bytes();
            match decode::<ConfigReply>(&bytes).and_then(|r| r.verify().map(|_| r)) {
                Ok(reply) if reply.hash == hash => {
                    let built = tokio::task::spawn_blocking(move || reply.config.build_evaluator())
                        .await
                        .map_err(|e| format!("building the evaluator failed: {e}"))?;
                    return match built {
                        Ok(evaluator) => {
                            info!(config = %&hash.to_hex()[..12], "evaluator built");
                            Ok(Arc::from(evaluator))
                        }
                        Err(e) => Err(format!("config {} is invalid: {e}", &hash.to_hex()[..12])),
                    };
                }
                Ok(_) => warn!("dropping a config reply for another hash"),
                Err(e) => warn!("dropping a malformed config reply: {e}"),
            }
        }
        Err(format!(
            "no valid reply for config {} within {:?}",
            &hash.to_hex()[..12],
            self.options.config_timeout
        ))
    }
}

//! The worker's event loop: join runs, receive jobs, evaluate, answer (see the message flow
//! in `quietwheel_protocol::messages`).

use crate::throttle::Throttle;
use quietwheel_core::{EvaluationLimits, Evaluator};
use quietwheel_protocol::keys::{all_master_tokens, run_of_master_token};
use quietwheel_protocol::messages::MAX_BATCH;
use quietwheel_protocol::messages::{genome_digest, is_valid_id};
use quietwheel_protocol::{
    ConfigHash, ConfigReply, Credit, Job, JobBatch, JobResult, JobsStarted, ResultStatus, RunKeys,
    Timings, WorkerHello, WorkerRefused, decode, encode,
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
    /// How long in-flight evaluations may take to finish after a shutdown request; the
    /// worker leaves after it whatever still runs (the master gives those jobs to others).
    pub shutdown_grace: Duration,
    /// What one evaluation may use on this machine.
    pub limits: EvaluationLimits,
    /// Wall-clock time one evaluation may take: past it the job is answered as an error
    /// with the reason, and the slot takes new work only once the evaluation has ended.
    pub max_evaluation: Duration,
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
            shutdown_grace: Duration::from_secs(2),
            limits: EvaluationLimits::default(),
            max_evaluation: Duration::from_secs(3600),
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
        if !(self.max_evaluation >= Duration::from_millis(10)
            && self.max_evaluation <= Duration::from_secs(7 * 86_400))
        {
            anyhow::bail!(
                "--max-evaluation-s must be between 0.01 and 604800 s, got {}",
                self.max_evaluation.as_secs_f64()
            );
        }
        let mesh = EvaluationLimits::MESH_ELEMENTS;
        if !mesh.contains(&self.limits.max_mesh_elements) {
            anyhow::bail!(
                "--max-mesh-elements must be between {} and {}, got {}",
                mesh.start(),
                mesh.end(),
                self.limits.max_mesh_elements
            );
        }
        if let Some(run) = &self.run {
            RunKeys::new(&self.prefix, run)?;
        }
        quietwheel_protocol::keys::check_prefix(&self.prefix)?;
        Ok(())
    }

    /// Jobs held at once, queued and running: the credit granted in all.
    pub fn max_outstanding(&self) -> u32 {
        self.slots + self.prefetch
    }

    /// Most jobs taken in one batch.
    pub fn max_batch(&self) -> u32 {
        self.max_outstanding().min(MAX_BATCH as u32)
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
    /// The run's count of jobs held (queued or running), released when it is answered.
    held: Arc<AtomicUsize>,
}

impl Drop for QueuedJob {
    fn drop(&mut self) {
        self.held.fetch_sub(1, Ordering::SeqCst);
    }
}

/// An evaluation's blocking thread, still running past the wall-clock limit.
type EvaluationThread = tokio::task::JoinHandle<std::thread::Result<quietwheel_core::Outcome>>;

/// Whether a job taken from the queue can start at once.
enum Readiness {
    Ready(Started),
    /// It needs preparing first (an evaluator to build, a rejection to send).
    NotYet(QueuedJob),
}

/// A job taken by a slot, its evaluator ready.
struct Started {
    queued: QueuedJob,
    run: Arc<JoinedRun>,
    evaluator: Arc<dyn Evaluator>,
}

/// A run this worker serves; dropping it undeclares the token and the subscriber.
struct JoinedRun {
    epoch: u64,
    keys: RunKeys,
    results: Publisher<'static>,
    _token: LivelinessToken,
    _jobs: Subscriber<()>,
    _refused: Subscriber<()>,
}

type EvaluatorCell = Arc<OnceCell<Arc<dyn Evaluator>>>;

/// A job the worker does not take, answered `Rejected` by the refusal task.
struct Refusal {
    results_key: String,
    job: Job,
    reason: String,
    /// Credit returned with the refusal: 1 for a job the master was granted credit for.
    credit: u32,
}

/// Refusals waiting to be published at most; more are dropped (counted in the log).
const MAX_PENDING_REFUSALS: usize = 4096;

static MALFORMED_BATCHES: Throttle = Throttle::new(Duration::from_secs(10));
static REFUSED_JOBS: Throttle = Throttle::new(Duration::from_secs(10));

struct Shared {
    session: Session,
    options: WorkerOptions,
    runs: Mutex<HashMap<String, Arc<JoinedRun>>>,
    configs: Mutex<Vec<(ConfigHash, EvaluatorCell)>>,
    shutting_down: AtomicBool,
    queued: Arc<AtomicUsize>,
    busy: Arc<AtomicUsize>,
    evaluated: AtomicU64,
}

enum MasterEvent {
    Up(String),
    Down(String),
    /// The master of a run refused this worker (its id is in use): leave the run.
    Refused {
        run: String,
        epoch: u64,
        reason: String,
    },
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
        busy: Arc::new(AtomicUsize::new(0)),
        evaluated: AtomicU64::new(0),
    });

    let job_rx = Arc::new(tokio::sync::Mutex::new(job_rx));
    let mut slots = Vec::new();
    for _ in 0..options.slots {
        let shared = shared.clone();
        let job_rx = job_rx.clone();
        slots.push(tokio::spawn(async move { shared.serve_slot(job_rx).await }));
    }
    let (refusal_tx, mut refusals) = mpsc::channel::<Refusal>(MAX_PENDING_REFUSALS);
    let refusing = {
        let shared = shared.clone();
        tokio::spawn(async move {
            while let Some(refusal) = refusals.recv().await {
                shared.refuse(refusal).await;
            }
        })
    };

    let (event_tx, mut events) = mpsc::unbounded_channel::<MasterEvent>();
    let own_tx = event_tx.clone();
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
    let mut flush = tokio::time::interval(Duration::from_secs(10));
    loop {
        tokio::select! {
            _ = flush.tick() => {
                MALFORMED_BATCHES.flush("malformed job batches");
                REFUSED_JOBS.flush("refused jobs");
            }
            event = events.recv() => match event {
                Some(MasterEvent::Up(run)) => {
                    next_epoch += 1;
                    let channels = (job_tx.clone(), refusal_tx.clone(), own_tx.clone());
                    if let Err(e) = shared.join(&run, next_epoch, channels).await {
                        warn!(run = %run, "cannot join run: {e:#}");
                    }
                }
                Some(MasterEvent::Down(run)) => shared.leave(&run),
                Some(MasterEvent::Refused { run, epoch, reason }) => {
                    if shared.runs.lock().unwrap().get(&run).is_some_and(|r| r.epoch == epoch) {
                        tracing::error!(run = %run, "the master refused this worker: {reason}");
                        shared.leave(&run);
                    }
                }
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
    refusing.abort();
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
        (job_tx, refusal_tx, events): (
            mpsc::UnboundedSender<QueuedJob>,
            mpsc::Sender<Refusal>,
            mpsc::UnboundedSender<MasterEvent>,
        ),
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
                // Credit is granted per run, so the bound on jobs held is per run too.
                let held = Arc::new(AtomicUsize::new(0));
                let results_key = keys.result(&worker);
                let max_batch = self.options.max_batch() as usize;
                let max_outstanding = self.options.max_outstanding() as usize;
                move |sample| {
                    let bytes = sample.payload().to_bytes();
                    let batch = match decode::<JobBatch>(&bytes).and_then(|b| {
                        b.validate()?;
                        Ok(b)
                    }) {
                        Ok(batch) => batch,
                        Err(e) => {
                            MALFORMED_BATCHES
                                .warn(|| format!("run {run_id}: dropping a malformed job batch: {e}"));
                            return;
                        }
                    };
                    let refuse = |job: Job, reason: String, credit: u32| {
                        let refusal = Refusal {
                            results_key: results_key.clone(),
                            job,
                            reason,
                            credit,
                        };
                        if refusal_tx.try_send(refusal).is_err() {
                            REFUSED_JOBS.warn(|| {
                                format!("run {run_id}: too many refusals pending, dropping one")
                            });
                        }
                    };
                    let oversized = batch.jobs.len() > max_batch;
                    let arrived = Instant::now();
                    for job in batch.jobs {
                        if job.run_id != run_id {
                            REFUSED_JOBS.warn(|| {
                                format!("run {run_id}: dropping a job of run {}", job.run_id)
                            });
                            continue;
                        }
                        if oversized {
                            // The master spent a credit on each: return it with the refusal.
                            refuse(job, format!("batch larger than the {max_batch} jobs this worker takes"), 1);
                            continue;
                        }
                        if held.load(Ordering::SeqCst) >= max_outstanding {
                            // Beyond the credit granted: nothing to return.
                            REFUSED_JOBS.warn(|| {
                                format!("run {run_id}: refusing jobs beyond the {max_outstanding} this worker holds")
                            });
                            refuse(job, format!("the worker already holds {max_outstanding} jobs"), 0);
                            continue;
                        }
                        queued.fetch_add(1, Ordering::SeqCst);
                        held.fetch_add(1, Ordering::SeqCst);
                        let _ = job_tx.send(QueuedJob {
                            run: run_id.clone(),
                            epoch,
                            job,
                            arrived,
                            held: held.clone(),
                        });
                    }
                }
            })
            .await
            .map_err(|e| zerr("cannot subscribe to jobs", e))?;
        let instance: u64 = rand::random();
        let refused = self
            .session
            .declare_subscriber(keys.refused(&worker))
            .callback({
                let run = run.to_string();
                move |sample| {
                    if let Ok(refusal) = decode::<WorkerRefused>(&sample.payload().to_bytes())
                        && refusal.instance == instance
                    {
                        let _ = events.send(MasterEvent::Refused {
                            run: run.clone(),
                            epoch,
                            reason: refusal.reason,
                        });
                    }
                }
            })
            .await
            .map_err(|e| zerr("cannot subscribe to refusals", e))?;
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
            max_batch: self.options.max_batch(),
            max_outstanding: self.options.max_outstanding(),
            software: env!("CARGO_PKG_VERSION").into(),
            instance,
        };
        self.put(keys.hello(&worker), encode(&hello)).await?;
        let credit = Credit {
            worker_id: worker.clone(),
            grant: self.options.max_outstanding(),
        };
        self.runs.lock().unwrap().insert(
            run.to_string(),
            Arc::new(JoinedRun {
                epoch,
                keys: keys.clone(),
                results,
                _token: token,
                _jobs: jobs,
                _refused: refused,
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

    /// One evaluation slot: takes jobs from the queue until it closes. A job counts as
    /// started once its evaluator is ready and the master has been told; the next job at
    /// hand is announced on the result of the one before, so a busy worker sends one
    /// message per job.
    async fn serve_slot(&self, jobs: Arc<tokio::sync::Mutex<mpsc::UnboundedReceiver<QueuedJob>>>) {
        let mut carried: Option<Started> = None;
        loop {
            let started = match carried.take() {
                Some(started) => started,
                None => {
                    let next = jobs.lock().await.recv().await;
                    let Some(queued) = next else { break };
                    self.take_from_queue();
                    match self.prepare(queued).await {
                        Some(started) => {
                            self.announce_started(&started).await;
                            started
                        }
                        None => continue,
                    }
                }
            };
            let (outcome, timings, overrun) = self.evaluate(&started).await;
            if let Some(still_running) = overrun {
                // Answer now, without the slot's credit; grant it once the thread is free.
                let status = ResultStatus::Evaluated(outcome);
                let run = started.run.clone();
                self.answer(&run, &started.queued, status, timings, Vec::new(), false)
                    .await;
                let _ = still_running.await;
                self.grant_credit(&run).await;
                continue;
            }
            // The next job at hand starts right away if its evaluator is ready.
            let mut announced = Vec::new();
            let mut fresh = None;
            // Never wait for the queue here: another slot may hold it while it waits for a
            // job, and this job's result must go out now.
            let next = jobs
                .try_lock()
                .ok()
                .and_then(|mut queue| queue.try_recv().ok());
            if let Some(queued) = next {
                self.take_from_queue();
                match self.ready(queued) {
                    Readiness::Ready(next) if next.run.epoch == started.run.epoch => {
                        announced.push(next.queued.job.job_id);
                        carried = Some(next);
                    }
                    Readiness::Ready(next) => fresh = Some(next.queued),
                    Readiness::NotYet(queued) => fresh = Some(queued),
                }
            }
            self.answer(
                &started.run,
                &started.queued,
                ResultStatus::Evaluated(outcome),
                timings,
                announced,
                true,
            )
            .await;
            if let Some(queued) = fresh
                && let Some(next) = self.prepare(queued).await
            {
                self.announce_started(&next).await;
                carried = Some(next);
            }
        }
    }

    /// A job leaves the queue for a slot (it stays outstanding until answered).
    fn take_from_queue(&self) {
        self.queued.fetch_sub(1, Ordering::SeqCst);
        self.busy.fetch_add(1, Ordering::SeqCst);
    }

    /// The job with its run and a built evaluator, or `None` once it has been answered
    /// (rejected: run left, shutting down, no config).
    async fn prepare(&self, queued: QueuedJob) -> Option<Started> {
        let Some(run) = self.current_run(&queued) else {
            debug!(
                job = queued.job.job_id,
                "dropping a job of a run left since"
            );
            self.busy.fetch_sub(1, Ordering::SeqCst);
            return None;
        };
        let refusal = if self.shutting_down.load(Ordering::SeqCst) {
            Err("worker shutting down".to_string())
        } else {
            self.evaluator_for(&run.keys, queued.job.config_hash).await
        };
        match refusal {
            Ok(evaluator) => Some(Started {
                queued,
                run,
                evaluator,
            }),
            Err(reason) => {
                let status = ResultStatus::Rejected { reason };
                self.answer(&run, &queued, status, Timings::default(), Vec::new(), true)
                    .await;
                None
            }
        }
    }

    /// The job ready to start now (its evaluator built, the run current, not shutting
    /// down), or the job back when it is not.
    fn ready(&self, queued: QueuedJob) -> Readiness {
        if self.shutting_down.load(Ordering::SeqCst) {
            return Readiness::NotYet(queued);
        }
        let Some(run) = self.current_run(&queued) else {
            return Readiness::NotYet(queued);
        };
        let Some(evaluator) = self.built_evaluator(queued.job.config_hash) else {
            return Readiness::NotYet(queued);
        };
        Readiness::Ready(Started {
            queued,
            run,
            evaluator,
        })
    }

    async fn announce_started(&self, started: &Started) {
        let notice = JobsStarted {
            run_id: started.run.keys.run().to_string(),
            worker_id: self.options.worker_id.clone(),
            job_ids: vec![started.queued.job.job_id],
        };
        let key = started.run.keys.started(&self.options.worker_id);
        if let Err(e) = self.put(key, encode(&notice)).await {
            warn!(
                job = started.queued.job.job_id,
                "cannot announce a job's start: {e:#}"
            );
        }
    }

    /// Runs the evaluation on a blocking thread; a panic becomes an error outcome, and so
    /// does an evaluation past the wall-clock limit, whose still running thread is
    /// returned as well.
    async fn evaluate(
        &self,
        started: &Started,
    ) -> (quietwheel_core::Outcome, Timings, Option<EvaluationThread>) {
        let evaluator = started.evaluator.clone();
        let genome = started.queued.job.genome.clone();
        let t0 = Instant::now();
        let queued_us = (t0 - started.queued.arrived).as_micros() as u64;
        let mut thread = tokio::task::spawn_blocking(move || {
            std::panic::catch_unwind(AssertUnwindSafe(|| evaluator.evaluate(&genome)))
        });
        let limit = self.options.max_evaluation;
        let outcome = match tokio::time::timeout(limit, &mut thread).await {
            Ok(outcome) => outcome,
            Err(_) => {
                let timings = Timings {
                    queued_us,
                    evaluation_us: t0.elapsed().as_micros() as u64,
                };
                let message = format!(
                    "the evaluation took longer than {} s, this worker's --max-evaluation-s",
                    limit.as_secs_f64()
                );
                return (
                    quietwheel_core::Outcome::error(message),
                    timings,
                    Some(thread),
                );
            }
        };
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
            Err(e) => quietwheel_core::Outcome::error(format!("evaluation failed: {e}")),
        };
        self.evaluated.fetch_add(1, Ordering::SeqCst);
        let timings = Timings {
            queued_us,
            evaluation_us: us,
        };
        (outcome, timings, None)
    }

    /// One credit for `run`, given back once a slot held past its answer is free again.
    async fn grant_credit(&self, run: &JoinedRun) {
        if self.shutting_down.load(Ordering::SeqCst) || !self.still_serves(run) {
            return;
        }
        let credit = Credit {
            worker_id: self.options.worker_id.clone(),
            grant: 1,
        };
        let key = run.keys.credit(&self.options.worker_id);
        if let Err(e) = self.put(key, encode(&credit)).await {
            warn!("cannot give back a slot's credit: {e:#}");
        }
    }

    /// Whether the worker still serves `run` in the same epoch.
    fn still_serves(&self, run: &JoinedRun) -> bool {
        self.runs
            .lock()
            .unwrap()
            .get(run.keys.run())
            .is_some_and(|r| r.epoch == run.epoch)
    }

    /// Publishes the answer to a job (which frees its place among the outstanding jobs),
    /// with the slot's credit when `give_credit`.
    async fn answer(
        &self,
        run: &JoinedRun,
        queued: &QueuedJob,
        status: ResultStatus,
        timings: Timings,
        started: Vec<u64>,
        give_credit: bool,
    ) {
        let job = &queued.job;
        // Credit only for the run's current epoch and while not shutting down: a result for
        // an earlier master of the run must not inflate the new master's credit count.
        let still_current = self.current_run(queued).is_some();
        let credit =
            u32::from(give_credit && still_current && !self.shutting_down.load(Ordering::SeqCst));
        let result = JobResult {
            run_id: run.keys.run().to_string(),
            job_id: job.job_id,
            worker_id: self.options.worker_id.clone(),
            genome_digest: genome_digest(&job.genome),
            status,
            timings,
            credit,
            started,
        };
        if let Err(e) = run.results.put(encode(&result)).await {
            warn!(job = job.job_id, "cannot publish a result: {e}");
        }
        self.busy.fetch_sub(1, Ordering::SeqCst);
    }

    /// Answers a job the worker does not take.
    async fn refuse(&self, refusal: Refusal) {
        let result = JobResult {
            run_id: refusal.job.run_id.clone(),
            job_id: refusal.job.job_id,
            worker_id: self.options.worker_id.clone(),
            genome_digest: genome_digest(&refusal.job.genome),
            status: ResultStatus::Rejected {
                reason: refusal.reason,
            },
            timings: Timings::default(),
            credit: refusal.credit,
            started: Vec::new(),
        };
        if let Err(e) = self.put(refusal.results_key, encode(&result)).await {
            REFUSED_JOBS.warn(|| format!("cannot publish a refusal: {e:#}"));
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

    /// The evaluator of `hash` if it is already built.
    fn built_evaluator(&self, hash: ConfigHash) -> Option<Arc<dyn Evaluator>> {
        let configs = self.configs.lock().unwrap();
        configs
            .iter()
            .find(|(h, _)| *h == hash)
            .and_then(|(_, cell)| cell.get().cloned())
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
                    let limits = self.options.limits;
                    let built = tokio::task::spawn_blocking(move || {
                        reply.config.build_evaluator_with(limits)
                    })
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

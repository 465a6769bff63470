//! The dispatcher: hands jobs to workers over Zenoh and collects their results.
//!
//! Pull, not broadcast: a worker announces its limits and grants credits, and the master
//! sends each job to exactly one worker holding credit, round-robin over them, in batches
//! no larger than the worker takes. A worker's liveliness token disappearing, or a job
//! outliving its deadline, puts the job back at the front of the queue. Only an attempt the
//! worker had started (it said so before evaluating) counts: after `max_attempts` started
//! attempts the job is recorded as an error, while jobs lost from a worker's queue go back
//! without counting, so worker churn never changes a result. Every job ends within
//! `job_timeout x max_attempts` of its first assignment (then it is abandoned as an
//! error), whatever the workers do. The first result for a job from a worker it was
//! assigned to wins; duplicates, late answers, results for unknown jobs and results from
//! other workers are dropped (their credit still counts). Results are handed back ordered
//! by job index, never by arrival, which keeps seeded runs reproducible.

use crate::status::StatusBoard;
use quietwheel_core::EvaluationConfig;
use quietwheel_core::Outcome;
use quietwheel_protocol::messages::{MAX_BATCH, genome_digest};
use quietwheel_protocol::{
    ConfigHash, ConfigReply, Credit, Job, JobBatch, JobResult, JobsStarted, ResultStatus, RunKeys,
    Timings, WireMessage, WorkerHello, WorkerRefused, decode, encode,
};
use quietwheel_worker::Throttle;
use std::collections::{HashMap, HashSet, VecDeque};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::mpsc;
use tracing::{debug, info, warn};
use zenoh::Session;
use zenoh::Wait;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::qos::CongestionControl;
use zenoh::query::Queryable;
use zenoh::sample::SampleKind;

/// Dispatch settings.
#[derive(Clone, Debug)]
pub struct DispatchOptions {
    pub job_timeout: Duration,
    pub max_attempts: u32,
    /// How often progress is logged while a batch runs.
    pub progress_every: Duration,
}

/// A finished job.
#[derive(Clone, Debug, PartialEq)]
pub struct Completed {
    pub job: Job,
    pub outcome: Outcome,
    /// Worker whose result was taken (empty when the job was abandoned).
    pub worker_id: String,
    pub timings: Timings,
    /// Assignments the job needed.
    pub attempts: u32,
    /// From the last assignment to the arrival of the result.
    pub round_trip: Duration,
}

/// Counters over the dispatcher's life.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DispatchStats {
    pub assigned: u64,
    pub completed: u64,
    pub requeued_lost_worker: u64,
    pub requeued_deadline: u64,
    pub rejected: u64,
    pub duplicates: u64,
    pub malformed: u64,
    /// Results from a worker the job was never assigned to.
    pub unassigned: u64,
    /// Jobs abandoned at the liveness bound (`job_timeout x max_attempts`).
    pub abandoned_late: u64,
}

enum Event {
    WorkerUp(String),
    WorkerDown(String),
    Hello(WorkerHello),
    Credit(Credit),
    Started(JobsStarted),
    Result(Box<JobResult>, Instant),
    Malformed,
}

/// What a worker's hello said it takes.
#[derive(Clone, Copy, Debug)]
struct Limits {
    max_batch: u32,
    max_outstanding: u32,
}

#[derive(Default)]
struct WorkerState {
    alive: bool,
    credits: u32,
    assigned: HashSet<u64>,
    host: String,
    /// None until the worker's hello arrives: no job is sent before.
    limits: Option<Limits>,
    /// The announcing process's instance: a hello of another instance for the same live
    /// id is refused.
    instance: Option<u64>,
}

struct Slot {
    job: Job,
    digest: u64,
    /// Attempts the assigned workers had started (a lost job that was only queued at a
    /// worker does not count).
    attempts: u32,
    rejections: u32,
    assigned: Option<(String, Instant)>,
    /// Whether the current assignment's worker said it started the job.
    started: bool,
    /// Every worker the job was sent to: only their results are taken.
    sent_to: HashSet<String>,
    /// The first assignment: the job ends within `job_timeout x max_attempts` of it.
    first_assigned: Option<Instant>,
    /// Counts assignments, so a stale deadline entry is recognised.
    serial: u64,
    done: Option<Completed>,
}

/// How often unfinished jobs are checked against the liveness bound.
const LIVENESS_SCAN: Duration = Duration::from_millis(250);

/// Warnings about bad messages: one line per interval, the rest counted.
static BAD_MESSAGES: Throttle = Throttle::new(Duration::from_secs(10));

/// Deadlines in assignment order (the timeout is fixed, so they are sorted):
/// (deadline, job id, assignment serial).
type Deadlines = VecDeque<(Instant, u64, u64)>;

/// A run's connection to its workers. Declares the master token last, after everything
/// workers talk to is in place.
pub struct Dispatcher {
    session: Session,
    keys: RunKeys,
    options: DispatchOptions,
    events: mpsc::UnboundedReceiver<Event>,
    configs: Arc<Mutex<HashMap<ConfigHash, Vec<u8>>>>,
    workers: HashMap<String, WorkerState>,
    stats: DispatchStats,
    /// When the last evaluated result arrived (or the current batch began).
    last_result: Instant,
    /// What a status query sees.
    board: StatusBoard,
    _subscribers: Vec<Subscriber<()>>,
    _queryable: Queryable<()>,
    _status_queryable: Queryable<()>,
    _token: Option<LivelinessToken>,
}

fn zerr(what: &str) -> impl FnOnce(zenoh::Error) -> anyhow::Error + '_ {
    move |e| anyhow::anyhow!("{what}: {e}")
}

impl Dispatcher {
    pub async fn start(
        session: Session,
        keys: RunKeys,
        options: DispatchOptions,
    ) -> anyhow::Result<Self> {
        let (tx, events) = mpsc::unbounded_channel();
        let mut subscribers = Vec::new();

        let k = keys.clone();
        let t = tx.clone();
        subscribers.push(
            session
                .liveliness()
                .declare_subscriber(keys.all_worker_tokens())
                .history(true)
                .callback(move |sample| {
                    let Some(worker) = k.leaf("worker", sample.key_expr().as_str()) else {
                        let _ = t.send(Event::Malformed);
                        return;
                    };
                    let _ = t.send(match sample.kind() {
                        SampleKind::Put => Event::WorkerUp(worker.to_string()),
                        SampleKind::Delete => Event::WorkerDown(worker.to_string()),
                    });
                })
                .await
                .map_err(zerr("cannot watch worker tokens"))?,
        );

        subscribers.push(
            subscribe(
                &session,
                &keys,
                "hello",
                "worker announcement",
                &tx,
                |_, w, hello: WorkerHello| {
                    (hello.worker_id == w && hello.validate().is_ok())
                        .then_some(Event::Hello(hello))
                },
            )
            .await?,
        );
        subscribers.push(
            subscribe(
                &session,
                &keys,
                "credit",
                "credit",
                &tx,
                |_, w, credit: Credit| (credit.worker_id == w).then_some(Event::Credit(credit)),
            )
            .await?,
        );
        subscribers.push(
            subscribe(
                &session,
                &keys,
                "result",
                "result",
                &tx,
                |k, w, result: JobResult| {
                    (result.worker_id == w && result.run_id == k.run())
                        .then(|| Event::Result(Box::new(result), Instant::now()))
                },
            )
            .await?,
        );
        subscribers.push(
            subscribe(
                &session,
                &keys,
                "started",
                "start notice",
                &tx,
                |k, w, notice: JobsStarted| {
                    (notice.worker_id == w && notice.run_id == k.run())
                        .then_some(Event::Started(notice))
                },
            )
            .await?,
        );

        let configs: Arc<Mutex<HashMap<ConfigHash, Vec<u8>>>> = Arc::default();
        let served = configs.clone();
        let k = keys.clone();
        let queryable = session
            .declare_queryable(keys.all_configs())
            .callback(move |query| {
                let Some(hash) = k.config_hash_of(query.key_expr().as_str()) else {
                    debug!(key = %query.key_expr(), "config query for an invalid key");
                    return;
                };
                let bytes = served.lock().unwrap().get(&hash).cloned();
                match bytes {
                    Some(bytes) => {
                        if let Err(e) = query.reply(query.key_expr().clone(), bytes).wait() {
                            warn!("cannot answer a config query: {e}");
                        }
                    }
                    None => debug!(config = %hash, "config query for an unknown hash"),
                }
            })
            .await
            .map_err(zerr("cannot declare the config queryable"))?;

        // Status queries are answered from a snapshot of the board, off the run's task.
        let board = StatusBoard::new(keys.run());
        let shown = board.clone();
        let status_queryable = session
            .declare_queryable(keys.status())
            .callback(move |query| {
                let bytes = encode(&shown.snapshot());
                if let Err(e) = query.reply(query.key_expr().clone(), bytes).wait() {
                    debug!("cannot answer a status query: {e}");
                }
            })
            .await
            .map_err(zerr("cannot declare the status queryable"))?;

        let mut dispatcher = Self {
            session,
            keys,
            options,
            events,
            configs,
            workers: HashMap::new(),
            stats: DispatchStats::default(),
            last_result: Instant::now(),
            board,
            _subscribers: subscribers,
            _queryable: queryable,
            _status_queryable: status_queryable,
            _token: None,
        };
        dispatcher.claim_run().await?;
        Ok(dispatcher)
    }

    /// Refuses to serve a run another master serves, then declares the master token.
    async fn claim_run(&mut self) -> anyhow::Result<()> {
        let replies = self
            .session
            .liveliness()
            .get(self.keys.master_token())
            .timeout(Duration::from_millis(300))
            .await
            .map_err(zerr("cannot look for other masters"))?;
        while let Ok(reply) = replies.recv_async().await {
            if reply.result().is_ok() {
                anyhow::bail!(
                    "run {run} is already served by another master on this network (its liveliness token {token} exists). If that master was stopped a moment ago, its token expires within the Zenoh lease (10 s by default): try again. If another master really serves it, resume or start this run under another id (--run-id). If nobody should hold it, someone on the network is squatting the run id: an open network cannot prevent that; see \"Security\" in the README",
                    run = self.keys.run(),
                    token = self.keys.master_token()
                );
            }
        }
        let token = self
            .session
            .liveliness()
            .declare_token(self.keys.master_token())
            .await
            .map_err(zerr("cannot declare the master token"))?;
        self._token = Some(token);
        info!(run = %self.keys.run(), "master ready for workers");
        Ok(())
    }

    /// Serves `config` to workers; returns its hash for jobs to name.
    pub fn publish_config(&self, config: &EvaluationConfig) -> ConfigHash {
        let hash = ConfigHash::of(config);
        let reply = ConfigReply {
            hash,
            config: config.clone(),
        };
        self.configs.lock().unwrap().insert(hash, encode(&reply));
        hash
    }

    pub fn stats(&self) -> &DispatchStats {
        &self.stats
    }

    /// The run's status as status queries see it (the run loop adds its progress).
    pub fn status_board(&self) -> &StatusBoard {
        &self.board
    }

    /// Workers alive now.
    pub fn live_workers(&self) -> usize {
        self.workers.values().filter(|w| w.alive).count()
    }

    /// Waits until at least `count` workers hold credit (or `timeout` passes).
    pub async fn wait_for_workers(&mut self, count: usize, timeout: Duration) -> usize {
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            let ready = self
                .workers
                .values()
                .filter(|w| w.alive && w.credits > 0 && w.limits.is_some())
                .count();
            if ready >= count {
                return ready;
            }
            match tokio::time::timeout_at(deadline, self.events.recv()).await {
                Ok(Some(event)) => {
                    let mut none = HashMap::new();
                    self.handle(event, &mut none, &mut VecDeque::new(), &mut |_| {});
                }
                _ => return ready,
            }
        }
    }

    /// Evaluates `jobs` (unique job ids) and returns them completed, ordered by index.
    /// `on_complete` sees each job as soon as its result is taken (to record it).
    pub async fn evaluate(
        &mut self,
        jobs: Vec<Job>,
        mut on_complete: impl FnMut(&Completed),
    ) -> anyhow::Result<Vec<Completed>> {
        let mut slots: HashMap<u64, Slot> = HashMap::with_capacity(jobs.len());
        let mut pending: VecDeque<u64> = VecDeque::with_capacity(jobs.len());
        for job in jobs {
            let id = job.job_id;
            pending.push_back(id);
            let slot = Slot {
                digest: genome_digest(&job.genome),
                job,
                attempts: 0,
                rejections: 0,
                assigned: None,
                started: false,
                sent_to: HashSet::new(),
                first_assigned: None,
                serial: 0,
                done: None,
            };
            if slots.insert(id, slot).is_some() {
                anyhow::bail!("job id {id} appears twice in one batch");
            }
        }
        let total = slots.len();
        let mut remaining = total;
        let started = Instant::now();
        let mut last_progress = Instant::now();
        let mut waiting_logged = false;
        let mut deadlines = Deadlines::new();
        let mut last_liveness_scan = Instant::now();
        self.last_result = Instant::now();
        while remaining > 0 {
            self.assign(&mut slots, &mut pending, &mut deadlines).await;
            if !waiting_logged
                && self.live_workers() == 0
                && started.elapsed() > Duration::from_secs(2)
            {
                info!("waiting for workers to join run {}", self.keys.run());
                waiting_logged = true;
            }
            let next_deadline = deadlines.front().map(|(at, _, _)| *at);
            let soon = Instant::now() + Duration::from_secs(1);
            let wake = next_deadline
                .unwrap_or(soon)
                .min(soon)
                .min(Instant::now() + self.options.progress_every);
            let event = tokio::time::timeout_at(wake.into(), self.events.recv()).await;
            match event {
                Ok(Some(event)) => {
                    remaining -= self.handle(event, &mut slots, &mut pending, &mut on_complete);
                    // Drain what is already queued before assigning again.
                    while let Ok(event) = self.events.try_recv() {
                        remaining -= self.handle(event, &mut slots, &mut pending, &mut on_complete);
                    }
                }
                Ok(None) => anyhow::bail!("the Zenoh session closed"),
                Err(_) => {}
            }
            remaining -= self.expire(&mut slots, &mut pending, &mut deadlines, &mut on_complete);
            if last_liveness_scan.elapsed() >= LIVENESS_SCAN {
                remaining -= self.give_up_late(&mut slots, &mut pending, &mut on_complete);
                last_liveness_scan = Instant::now();
            }
            BAD_MESSAGES.flush("bad messages");
            let waiting = pending.len() as u64;
            self.board.set_queue(
                waiting,
                remaining as u64 - waiting.min(remaining as u64),
                &self.stats,
            );
            if last_progress.elapsed() >= self.options.progress_every {
                info!(
                    done = total - remaining,
                    total,
                    workers = self.live_workers(),
                    "evaluating"
                );
                last_progress = Instant::now();
            }
        }
        self.board.set_queue(0, 0, &self.stats);
        let mut done: Vec<Completed> = slots.into_values().filter_map(|s| s.done).collect();
        done.sort_by_key(|c| (c.job.index, c.job.job_id));
        Ok(done)
    }

    /// Sends pending jobs to live workers holding credit, round-robin, one batch each.
    async fn assign(
        &mut self,
        slots: &mut HashMap<u64, Slot>,
        pending: &mut VecDeque<u64>,
        deadlines: &mut Deadlines,
    ) {
        if pending.is_empty() {
            return;
        }
        let mut eligible: Vec<String> = self
            .workers
            .iter()
            .filter(|(_, w)| w.alive && w.credits > 0 && w.limits.is_some())
            .map(|(id, _)| id.clone())
            .collect();
        if eligible.is_empty() {
            return;
        }
        eligible.sort();
        let mut batches: HashMap<String, Vec<Job>> = HashMap::new();
        let now = Instant::now();
        'outer: loop {
            let mut any = false;
            for id in &eligible {
                let worker = self.workers.get_mut(id).expect("eligible worker");
                if worker.credits == 0 {
                    continue;
                }
                let Some(job_id) = pending.pop_front() else {
                    break 'outer;
                };
                let slot = slots.get_mut(&job_id).expect("pending job has a slot");
                worker.credits -= 1;
                worker.assigned.insert(job_id);
                slot.serial += 1;
                slot.started = false;
                slot.assigned = Some((id.clone(), now));
                slot.sent_to.insert(id.clone());
                slot.first_assigned.get_or_insert(now);
                deadlines.push_back((now + self.options.job_timeout, job_id, slot.serial));
                batches
                    .entry(id.clone())
                    .or_default()
                    .push(slot.job.clone());
                any = true;
            }
            if !any {
                break;
            }
        }
        for (worker, jobs) in batches {
            self.stats.assigned += jobs.len() as u64;
            self.board
                .set_outstanding(&worker, self.workers[&worker].assigned.len() as u32);
            let max_batch = self.workers[&worker]
                .limits
                .map_or(1, |l| l.max_batch as usize);
            for batch in split_batches(jobs, max_batch) {
                let put = self
                    .session
                    .put(self.keys.jobs(&worker), encode(&batch))
                    .congestion_control(CongestionControl::Block)
                    .await;
                if let Err(e) = put {
                    // The deadline will put these jobs back in the queue.
                    warn!(worker = %worker, "cannot send jobs: {e}");
                }
            }
        }
    }

    /// Applies one event; returns how many jobs it completed (0 or 1).
    fn handle(
        &mut self,
        event: Event,
        slots: &mut HashMap<u64, Slot>,
        pending: &mut VecDeque<u64>,
        on_complete: &mut impl FnMut(&Completed),
    ) -> usize {
        match event {
            Event::WorkerUp(id) => {
                let worker = self.workers.entry(id.clone()).or_default();
                if !worker.alive {
                    worker.alive = true;
                    debug!(worker = %id, "worker token seen");
                }
                0
            }
            Event::WorkerDown(id) => {
                if let Some(worker) = self.workers.remove(&id) {
                    let mut lost: Vec<u64> = worker
                        .assigned
                        .into_iter()
                        .filter(|j| slots.get(j).is_some_and(|s| s.done.is_none()))
                        .collect();
                    lost.sort_unstable();
                    self.board.worker_left(&id);
                    info!(worker = %id, host = %worker.host, requeued = lost.len(), "worker left");
                    let mut completed = 0;
                    for job_id in lost.into_iter().rev() {
                        self.stats.requeued_lost_worker += 1;
                        completed +=
                            self.requeue(job_id, slots, pending, on_complete, "worker lost");
                    }
                    completed
                } else {
                    0
                }
            }
            Event::Hello(hello) => {
                let known = self.workers.get(&hello.worker_id);
                if let Some(instance) = known.and_then(|w| w.alive.then_some(w.instance).flatten())
                    && instance != hello.instance
                {
                    let host = known.map(|w| w.host.clone()).unwrap_or_default();
                    self.refuse_worker(&hello, &host);
                    return 0;
                }
                info!(worker = %hello.worker_id, host = %hello.host, slots = hello.slots, max_batch = hello.max_batch, max_outstanding = hello.max_outstanding, version = %hello.software, "worker joined");
                self.board
                    .worker_joined(&hello.worker_id, &hello.host, hello.slots);
                let worker = self.workers.entry(hello.worker_id).or_default();
                worker.instance = Some(hello.instance);
                worker.host = hello.host;
                worker.limits = Some(Limits {
                    max_batch: hello.max_batch,
                    max_outstanding: hello.max_outstanding,
                });
                worker.credits = worker.credits.min(hello.max_outstanding);
                0
            }
            Event::Credit(credit) => {
                let worker = self.workers.entry(credit.worker_id.clone()).or_default();
                worker.add_credit(credit.grant);
                let holding = worker.assigned.len() as u32;
                self.board.worker_seen(&credit.worker_id, holding);
                0
            }
            Event::Started(notice) => {
                for job_id in notice.job_ids {
                    mark_started(slots, job_id, &notice.worker_id);
                }
                0
            }
            Event::Malformed => {
                self.stats.malformed += 1;
                0
            }
            Event::Result(result, arrived) => {
                self.take_result(*result, arrived, slots, pending, on_complete)
            }
        }
    }

    fn take_result(
        &mut self,
        result: JobResult,
        arrived: Instant,
        slots: &mut HashMap<u64, Slot>,
        pending: &mut VecDeque<u64>,
        on_complete: &mut impl FnMut(&Completed),
    ) -> usize {
        if let Some(worker) = self.workers.get_mut(&result.worker_id) {
            worker.add_credit(result.credit);
            worker.assigned.remove(&result.job_id);
            self.board
                .worker_seen(&result.worker_id, worker.assigned.len() as u32);
        } else if result.credit > 0 {
            // A result can overtake the token; keep its credit for when the token shows.
            let worker = self.workers.entry(result.worker_id.clone()).or_default();
            worker.add_credit(result.credit);
        }
        for &job_id in result.started.iter().take(MAX_BATCH) {
            mark_started(slots, job_id, &result.worker_id);
        }
        let Some(slot) = slots.get_mut(&result.job_id) else {
            self.stats.duplicates += 1;
            debug!(job = result.job_id, worker = %result.worker_id, "dropping a result for a job not in this batch");
            return 0;
        };
        if slot.done.is_some() {
            self.stats.duplicates += 1;
            debug!(job = result.job_id, "dropping a duplicate result");
            return 0;
        }
        if !slot.sent_to.contains(&result.worker_id) {
            self.stats.unassigned += 1;
            BAD_MESSAGES.warn(|| {
                format!(
                    "dropping a result for job {} from worker {}, which it was not sent to",
                    result.job_id, result.worker_id
                )
            });
            return 0;
        }
        if result.genome_digest != slot.digest {
            self.stats.malformed += 1;
            BAD_MESSAGES.warn(|| {
                format!(
                    "dropping a result for another genome (job {}, worker {})",
                    result.job_id, result.worker_id
                )
            });
            return 0;
        }
        let outcome = match result.status {
            ResultStatus::Rejected { reason } => {
                self.stats.rejected += 1;
                debug!(job = result.job_id, worker = %result.worker_id, "job rejected: {reason}");
                slot.rejections += 1;
                if slot
                    .assigned
                    .as_ref()
                    .is_some_and(|(w, _)| *w == result.worker_id)
                {
                    slot.assigned = None;
                    slot.started = false;
                    if slot.rejections > 100 {
                        return self.finish(
                            result.job_id,
                            Outcome::error(format!(
                                "rejected by workers 100 times, last: {reason}"
                            )),
                            String::new(),
                            Timings::default(),
                            slots,
                            on_complete,
                        );
                    }
                    pending.push_front(result.job_id);
                }
                return 0;
            }
            ResultStatus::Evaluated(outcome) => sanitize(outcome),
        };
        self.last_result = arrived;
        // An evaluated result was started, whether or not its notice came first.
        let current = slot
            .assigned
            .as_ref()
            .is_some_and(|(w, _)| *w == result.worker_id);
        if !(current && slot.started) {
            slot.attempts += 1;
        }
        let round_trip = slot
            .assigned
            .as_ref()
            .filter(|(w, _)| *w == result.worker_id)
            .map(|(_, at)| arrived.saturating_duration_since(*at))
            .unwrap_or_default();
        if slot.assigned.is_none() {
            // It was back in the queue (deadline passed, worker presumed lost).
            pending.retain(|&j| j != result.job_id);
        }
        slot.assigned = None;
        self.board.worker_evaluated(
            &result.worker_id,
            result.timings.evaluation_us as f64 / 1000.0,
        );
        let done = self.finish(
            result.job_id,
            outcome,
            result.worker_id,
            result.timings,
            slots,
            on_complete,
        );
        if let Some(slot) = slots.get_mut(&result.job_id)
            && let Some(done) = slot.done.as_mut()
        {
            done.round_trip = round_trip;
        }
        done
    }

    fn finish(
        &mut self,
        job_id: u64,
        outcome: Outcome,
        worker_id: String,
        timings: Timings,
        slots: &mut HashMap<u64, Slot>,
        on_complete: &mut impl FnMut(&Completed),
    ) -> usize {
        let slot = slots.get_mut(&job_id).expect("finished job has a slot");
        let completed = Completed {
            job: slot.job.clone(),
            outcome,
            worker_id,
            timings,
            attempts: slot.attempts,
            round_trip: Duration::ZERO,
        };
        on_complete(&completed);
        slot.done = Some(completed);
        self.stats.completed += 1;
        self.board.count_evaluation();
        1
    }

    /// Puts a job back in front of the queue, or records it as an error after too many
    /// attempts. Returns 1 when that completed the job.
    fn requeue(
        &mut self,
        job_id: u64,
        slots: &mut HashMap<u64, Slot>,
        pending: &mut VecDeque<u64>,
        on_complete: &mut impl FnMut(&Completed),
        why: &str,
    ) -> usize {
        let slot = slots.get_mut(&job_id).expect("requeued job has a slot");
        slot.assigned = None;
        slot.started = false;
        if slot.attempts >= self.options.max_attempts {
            let message = format!(
                "abandoned after {} started attempts (last: {why})",
                slot.attempts
            );
            warn!(job = job_id, "{message}");
            return self.finish(
                job_id,
                Outcome::error(message),
                String::new(),
                Timings::default(),
                slots,
                on_complete,
            );
        }
        pending.push_front(job_id);
        0
    }

    /// Requeues jobs past their deadline; returns how many were abandoned.
    fn expire(
        &mut self,
        slots: &mut HashMap<u64, Slot>,
        pending: &mut VecDeque<u64>,
        deadlines: &mut Deadlines,
        on_complete: &mut impl FnMut(&Completed),
    ) -> usize {
        let now = Instant::now();
        let mut completed = 0;
        while let Some(&(at, job_id, serial)) = deadlines.front() {
            if at > now {
                break;
            }
            deadlines.pop_front();
            let Some(slot) = slots.get(&job_id) else {
                continue;
            };
            if slot.done.is_some() || slot.serial != serial {
                continue;
            }
            let Some((worker, _)) = slot.assigned.clone() else {
                continue;
            };
            warn!(job = job_id, worker = %worker, timeout = ?self.options.job_timeout, "job past its deadline, giving it to another worker");
            if let Some(w) = self.workers.get_mut(&worker) {
                w.assigned.remove(&job_id);
            }
            self.stats.requeued_deadline += 1;
            completed += self.requeue(job_id, slots, pending, on_complete, "deadline passed");
        }
        completed
    }

    /// Abandons, as errors, the jobs not finished within `job_timeout x max_attempts` of
    /// their first assignment: the bound on every job's life, whatever the workers do
    /// (queued at workers that never start them, refused over and over, no worker with
    /// credit left). Returns how many it abandoned.
    fn give_up_late(
        &mut self,
        slots: &mut HashMap<u64, Slot>,
        pending: &mut VecDeque<u64>,
        on_complete: &mut impl FnMut(&Completed),
    ) -> usize {
        let bound = self.options.job_timeout * self.options.max_attempts.max(1);
        let now = Instant::now();
        // Workers that are there but answer nothing for as long (all stuck, their credit
        // spent) cannot take the jobs still waiting to be sent: those end too. Without
        // any live worker the master waits for workers instead.
        let stalled = self.live_workers() > 0 && now.duration_since(self.last_result) >= bound;
        let mut late: Vec<u64> = slots
            .iter()
            .filter(|(_, s)| {
                s.done.is_none()
                    && match s.first_assigned {
                        Some(t) => now.saturating_duration_since(t) >= bound,
                        None => stalled,
                    }
            })
            .map(|(&id, _)| id)
            .collect();
        if late.is_empty() {
            return 0;
        }
        late.sort_unstable();
        pending.retain(|j| !late.contains(j));
        for &job_id in &late {
            let slot = slots.get_mut(&job_id).expect("late job has a slot");
            if let Some((worker, _)) = slot.assigned.take()
                && let Some(w) = self.workers.get_mut(&worker)
            {
                w.assigned.remove(&job_id);
            }
            let message = if slot.first_assigned.is_some() {
                format!(
                    "abandoned: not finished within {bound:?} (job_timeout x max_attempts) of its first assignment, {} started attempts",
                    slot.attempts
                )
            } else {
                format!(
                    "abandoned: no worker answered anything for {bound:?} (job_timeout x max_attempts) while it waited to be sent"
                )
            };
            warn!(job = job_id, "{message}");
            self.stats.abandoned_late += 1;
            self.finish(
                job_id,
                Outcome::error(message),
                String::new(),
                Timings::default(),
                slots,
                on_complete,
            );
        }
        late.len()
    }
}

impl Dispatcher {
    /// Tells a second live worker announcing an id in use to leave the run.
    fn refuse_worker(&self, hello: &WorkerHello, other_host: &str) {
        let reason = format!(
            "another live worker (on {other_host}) serves run {} under the id {:?}: every worker needs its own --id (the default, host name with process id and a random suffix, is unique)",
            self.keys.run(),
            hello.worker_id
        );
        tracing::error!(worker = %hello.worker_id, host = %hello.host, "refusing a second worker with an id in use: {reason}");
        let refusal = WorkerRefused {
            worker_id: hello.worker_id.clone(),
            instance: hello.instance,
            reason,
        };
        if let Err(e) = self
            .session
            .put(self.keys.refused(&hello.worker_id), encode(&refusal))
            .congestion_control(CongestionControl::Block)
            .wait()
        {
            warn!("cannot send a refusal: {e}");
        }
    }
}

impl WorkerState {
    /// Adds granted credit, never beyond what the worker said it holds.
    fn add_credit(&mut self, grant: u32) {
        let cap = self.limits.map_or(1 << 16, |l| l.max_outstanding);
        self.credits = self.credits.saturating_add(grant).min(cap);
    }
}

/// Marks `job_id` started if it is currently assigned to `worker`; the attempt then counts.
fn mark_started(slots: &mut HashMap<u64, Slot>, job_id: u64, worker: &str) {
    if let Some(slot) = slots.get_mut(&job_id)
        && slot.done.is_none()
        && !slot.started
        && slot.assigned.as_ref().is_some_and(|(w, _)| w == worker)
    {
        slot.started = true;
        slot.attempts += 1;
    }
}

/// Splits a worker's jobs into batches of at most `max_batch` jobs whose encoding fits the
/// batch message's byte limit.
fn split_batches(jobs: Vec<Job>, max_batch: usize) -> Vec<JobBatch> {
    // Envelope and length prefix, then per job at most its fixed fields and 9 bytes a gene.
    const ENVELOPE: usize = 16;
    let job_bytes = |job: &Job| 96 + job.run_id.len() + 9 * job.genome.len();
    let mut batches = Vec::new();
    let mut current = Vec::new();
    let mut bytes = ENVELOPE;
    for job in jobs {
        let size = job_bytes(&job);
        if !current.is_empty()
            && (current.len() >= max_batch.max(1) || bytes + size > JobBatch::MAX_BYTES)
        {
            batches.push(JobBatch {
                jobs: std::mem::take(&mut current),
            });
            bytes = ENVELOPE;
        }
        bytes += size;
        current.push(job);
    }
    if !current.is_empty() {
        batches.push(JobBatch { jobs: current });
    }
    batches
}

/// Subscribes to `<run>/<kind>/*`: each payload is decoded as `M` and turned into an event
/// by `accept` (given the run's keys and the worker id of the key), or dropped and counted
/// as malformed, with a rate-limited warning, when it does not decode or `accept` refuses
/// it (ids that do not match the key, impossible contents).
async fn subscribe<M: WireMessage + Send + 'static>(
    session: &Session,
    keys: &RunKeys,
    kind: &'static str,
    what: &'static str,
    events: &mpsc::UnboundedSender<Event>,
    accept: impl Fn(&RunKeys, &str, M) -> Option<Event> + Send + Sync + 'static,
) -> anyhow::Result<Subscriber<()>> {
    let (k, tx) = (keys.clone(), events.clone());
    session
        .declare_subscriber(format!("{}/{kind}/*", keys.base()))
        .callback(move |sample| {
            let worker = k.leaf(kind, sample.key_expr().as_str());
            let event = match (worker, decode::<M>(&sample.payload().to_bytes())) {
                (Some(w), Ok(message)) => accept(&k, w, message).unwrap_or_else(|| {
                    BAD_MESSAGES.warn(|| {
                        format!(
                            "dropping a {what} whose contents do not match its key {}",
                            sample.key_expr()
                        )
                    });
                    Event::Malformed
                }),
                (None, _) => {
                    BAD_MESSAGES.warn(|| {
                        format!("dropping a {what} on an invalid key {}", sample.key_expr())
                    });
                    Event::Malformed
                }
                (_, Err(e)) => {
                    BAD_MESSAGES.warn(|| format!("dropping a malformed {what}: {e}"));
                    Event::Malformed
                }
            };
            let _ = tx.send(event);
        })
        .await
        .map_err(|e| anyhow::anyhow!("cannot subscribe to {kind} messages: {e}"))
}

/// A feasible outcome with a non-finite objective cannot be ranked: record it as an error.
fn sanitize(outcome: Outcome) -> Outcome {
    match &outcome {
        Outcome::Feasible { objectives, .. } if objectives.iter().any(|v| !v.is_finite()) => {
            Outcome::error(format!("non-finite objective values {objectives:?}"))
        }
        _ => outcome,
    }
}

//! The dispatcher and a worker in one process over loopback Zenoh: bad genomes come back as
//! error outcomes, hostile or malformed messages are dropped without harm, duplicate and
//! stale results are dropped by job id, results from workers a job was not sent to are
//! dropped, rejected jobs go to another worker, batches respect the worker's limits, only
//! started attempts count and every job ends within the liveness bound.

use quietwheel_core::analytic::RastriginConfig;
use quietwheel_core::{EvaluationConfig, GeneSpec, GenomeSchema, Outcome, Problem};
use quietwheel_master::dispatch::{DispatchOptions, Dispatcher};
use quietwheel_protocol::messages::genome_digest;
use quietwheel_protocol::{
    ConfigHash, Credit, Job, JobBatch, JobResult, JobsStarted, ResultStatus, RunKeys, Timings,
    WorkerHello, decode, encode,
};
use quietwheel_worker::{NetworkArgs, WorkerOptions, run_worker};
use std::net::TcpListener;
use std::time::Duration;
use tokio::sync::watch;
use zenoh::qos::CongestionControl;

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn config() -> EvaluationConfig {
    let gene = |name: &str| GeneSpec {
        name: name.into(),
        lower: -5.0,
        upper: 5.0,
        integer: false,
        active_when: None,
    };
    EvaluationConfig {
        genes: GenomeSchema {
            genes: vec![gene("x"), gene("y")],
        },
        problem: Problem::ConstrainedRastrigin(RastriginConfig {
            min_sum: -100.0,
            cost_ms: 0,
        }),
    }
}

fn job(run: &str, hash: ConfigHash, id: u64, genome: Vec<f64>) -> Job {
    Job {
        run_id: run.into(),
        job_id: id,
        generation: 0,
        index: id as u32,
        config_hash: hash,
        genome,
    }
}

fn options() -> DispatchOptions {
    DispatchOptions {
        job_timeout: Duration::from_secs(20),
        max_attempts: 3,
        progress_every: Duration::from_secs(60),
    }
}

/// Waits, as a real worker does, until the run's master token is visible: the master
/// declares it after its subscribers, so from then on puts reach them.
async fn wait_for_master(session: &zenoh::Session, keys: &RunKeys) {
    let tokens = session
        .liveliness()
        .declare_subscriber(keys.master_token())
        .history(true)
        .await
        .unwrap();
    tokio::time::timeout(Duration::from_secs(20), tokens.recv_async())
        .await
        .expect("the master token appears")
        .unwrap();
}

type JobSubscriber =
    zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>;

/// A hand-made worker's presence on the run: its job subscription, its token and its
/// hello (taking batches of up to `max_batch` jobs), made once the master is visible.
async fn fake_worker_with(
    session: &zenoh::Session,
    keys: &RunKeys,
    me: &str,
    max_batch: u32,
) -> (JobSubscriber, zenoh::liveliness::LivelinessToken) {
    wait_for_master(session, keys).await;
    let jobs = session.declare_subscriber(keys.jobs(me)).await.unwrap();
    let token = session
        .liveliness()
        .declare_token(keys.worker_token(me))
        .await
        .unwrap();
    let hello = WorkerHello {
        worker_id: me.into(),
        host: "test".into(),
        slots: 1,
        max_batch,
        max_outstanding: 64,
        software: "test".into(),
        instance: 1,
    };
    session
        .put(keys.hello(me), encode(&hello))
        .congestion_control(CongestionControl::Block)
        .await
        .unwrap();
    (jobs, token)
}

async fn fake_worker(
    session: &zenoh::Session,
    keys: &RunKeys,
    me: &str,
) -> (JobSubscriber, zenoh::liveliness::LivelinessToken) {
    fake_worker_with(session, keys, me, 64).await
}

async fn put(session: &zenoh::Session, key: String, bytes: Vec<u8>) {
    session
        .put(key, bytes)
        .congestion_control(CongestionControl::Block)
        .await
        .unwrap();
}

fn evaluated(job: &Job, worker: &str, value: f64, started: Vec<u64>) -> JobResult {
    JobResult {
        run_id: job.run_id.clone(),
        job_id: job.job_id,
        worker_id: worker.into(),
        genome_digest: genome_digest(&job.genome),
        status: ResultStatus::Evaluated(Outcome::Feasible {
            objectives: vec![value, 0.0],
            diagnostics: vec![],
        }),
        timings: Timings::default(),
        credit: 1,
        started,
    }
}

/// Fails instead of hanging.
async fn within<T>(future: impl std::future::Future<Output = T>) -> T {
    tokio::time::timeout(Duration::from_secs(60), future)
        .await
        .expect("finished within 60 s")
}

async fn sessions() -> (zenoh::Session, zenoh::Session) {
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let master = NetworkArgs::loopback(vec![endpoint.clone()], vec![])
        .open()
        .await
        .unwrap();
    let worker = NetworkArgs::loopback(vec![], vec![endpoint])
        .open()
        .await
        .unwrap();
    (master, worker)
}

type RealWorker = (
    Dispatcher,
    zenoh::Session,
    RunKeys,
    ConfigHash,
    watch::Sender<bool>,
    tokio::task::JoinHandle<anyhow::Result<()>>,
);

/// A dispatcher serving `config` for `run` and a real worker `worker_id` (one slot,
/// prefetch one) on its own session, ready: the dispatcher, the worker's session, the run's
/// keys, the config hash, the worker's stop switch and its task.
async fn with_real_worker(run: &str, worker_id: &str, config: &EvaluationConfig) -> RealWorker {
    let (master_session, worker_session) = sessions().await;
    let keys = RunKeys::new("quietwheel", run).unwrap();
    let mut dispatcher = Dispatcher::start(master_session, keys.clone(), options())
        .await
        .unwrap();
    let hash = dispatcher.publish_config(config);
    let (stop, stop_rx) = watch::channel(false);
    let mut worker_options = WorkerOptions::new(worker_id.into());
    worker_options.run = Some(run.into());
    let worker = tokio::spawn(run_worker(worker_session.clone(), worker_options, stop_rx));
    assert_eq!(
        dispatcher
            .wait_for_workers(1, Duration::from_secs(20))
            .await,
        1
    );
    (dispatcher, worker_session, keys, hash, stop, worker)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_genomes_and_hostile_messages_do_no_harm() {
    let run = "hostile";
    let (mut dispatcher, worker_session, keys, hash, stop, worker) =
        with_real_worker(run, "w-real", &config()).await;

    // Garbage on every key the master and the worker listen to.
    let garbage: Vec<Vec<u8>> = vec![
        vec![],
        b"QWHL".to_vec(),
        vec![0xff; 100_000],
        {
            let mut wrong_version = encode(&Credit {
                worker_id: "w-real".into(),
                grant: 1000,
            });
            wrong_version[4] = 99;
            wrong_version
        },
        encode(&Credit {
            worker_id: "someone-else".into(),
            grant: 5,
        }),
    ];
    for bytes in &garbage {
        for key in [
            keys.result("w-real"),
            keys.credit("w-real"),
            keys.hello("w-real"),
            keys.jobs("w-real"),
            keys.worker_token("w-real"),
        ] {
            worker_session
                .put(key, bytes.clone())
                .congestion_control(CongestionControl::Block)
                .await
                .unwrap();
        }
    }

    let jobs = vec![
        job(run, hash, 1, vec![1.0, 2.0]),
        job(run, hash, 2, vec![f64::NAN, 0.0]),
        job(run, hash, 3, vec![0.5]),
        job(run, hash, 4, vec![9.0, 0.0]),
        job(run, hash, 5, vec![0.0, 0.0]),
    ];
    let done = within(dispatcher.evaluate(jobs, |_| {})).await.unwrap();
    assert_eq!(done.len(), 5);
    assert!(done[0].outcome.is_feasible());
    for bad in &done[1..4] {
        assert!(
            matches!(bad.outcome, Outcome::Error { .. }),
            "{:?}",
            bad.outcome
        );
    }
    match &done[4].outcome {
        Outcome::Feasible { objectives, .. } => assert_eq!(objectives[0], 0.0),
        other => panic!("{other:?}"),
    }
    assert!(
        dispatcher.stats().malformed >= 3,
        "{:?}",
        dispatcher.stats()
    );
    assert!(!worker.is_finished(), "the worker survived");
    stop.send(true).unwrap();
    worker.await.unwrap().unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn duplicates_stale_results_and_rejections_are_handled_by_job_id() {
    let (master_session, fake_session) = sessions().await;
    let run = "fake";
    let keys = RunKeys::new("quietwheel", run).unwrap();
    let mut dispatcher = Dispatcher::start(master_session.clone(), keys.clone(), options())
        .await
        .unwrap();
    let hash = dispatcher.publish_config(&config());

    // A hand-made worker that answers every job twice, adds a result for an unknown job and
    // one for a wrong genome, and rejects each job the first time it sees it.
    let me = "fake-worker";
    let (jobs_sub, _token) = fake_worker(&fake_session, &keys, me).await;
    let put = |key: String, bytes: Vec<u8>| {
        let s = fake_session.clone();
        async move {
            s.put(key, bytes)
                .congestion_control(CongestionControl::Block)
                .await
                .unwrap()
        }
    };
    put(
        keys.credit(me),
        encode(&Credit {
            worker_id: me.into(),
            grant: 2,
        }),
    )
    .await;
    let keys_for_fake = keys.clone();
    let fake = tokio::spawn({
        let session = fake_session.clone();
        async move {
            let mut rejected = std::collections::HashSet::new();
            while let Ok(sample) = jobs_sub.recv_async().await {
                let batch: JobBatch = decode(&sample.payload().to_bytes()).unwrap();
                for job in batch.jobs {
                    let answer =
                        |status: ResultStatus, digest: u64, id: u64, credit: u32| JobResult {
                            run_id: job.run_id.clone(),
                            job_id: id,
                            worker_id: me.into(),
                            genome_digest: digest,
                            status,
                            timings: Timings::default(),
                            credit,
                            started: Vec::new(),
                        };
                    let digest = genome_digest(&job.genome);
                    let mut replies = Vec::new();
                    if rejected.insert(job.job_id) {
                        replies.push(answer(
                            ResultStatus::Rejected {
                                reason: "busy".into(),
                            },
                            digest,
                            job.job_id,
                            1,
                        ));
                    } else {
                        let value = job.genome[0] * 10.0;
                        let outcome = |v: f64| {
                            ResultStatus::Evaluated(Outcome::Feasible {
                                objectives: vec![v, 0.0],
                                diagnostics: vec![],
                            })
                        };
                        replies.push(answer(outcome(-1.0), digest ^ 1, job.job_id, 0));
                        replies.push(answer(outcome(value), digest, job.job_id, 1));
                        replies.push(answer(outcome(-2.0), digest, job.job_id, 0));
                        replies.push(answer(outcome(-3.0), digest, 999_999, 0));
                    }
                    for r in replies {
                        session
                            .put(keys_for_fake.result(me), encode(&r))
                            .congestion_control(CongestionControl::Block)
                            .await
                            .unwrap();
                    }
                }
            }
        }
    });

    let jobs: Vec<Job> = (0..6)
        .map(|i| job(run, hash, i, vec![i as f64 / 10.0, 0.0]))
        .collect();
    let done = within(dispatcher.evaluate(jobs, |_| {})).await.unwrap();
    assert_eq!(done.len(), 6);
    for (i, c) in done.iter().enumerate() {
        assert_eq!(c.job.job_id, i as u64, "ordered by index");
        match &c.outcome {
            Outcome::Feasible { objectives, .. } => {
                assert_eq!(objectives[0], i as f64, "the first valid result won")
            }
            other => panic!("{other:?}"),
        }
    }
    let stats = dispatcher.stats();
    assert_eq!(stats.rejected, 6);
    assert!(stats.duplicates >= 6, "{stats:?}");
    assert!(stats.malformed >= 6, "{stats:?}");
    fake.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_no_worker_finishes_is_abandoned_after_max_attempts() {
    let (master_session, fake_session) = sessions().await;
    let run = "silent";
    let keys = RunKeys::new("quietwheel", run).unwrap();
    let mut opts = options();
    opts.job_timeout = Duration::from_millis(200);
    opts.max_attempts = 2;
    let mut dispatcher = Dispatcher::start(master_session.clone(), keys.clone(), opts)
        .await
        .unwrap();
    let hash = dispatcher.publish_config(&config());
    // A worker that takes jobs and never answers.
    let me = "silent-worker";
    let (_jobs, _token) = fake_worker(&fake_session, &keys, me).await;
    fake_session
        .put(
            keys.credit(me),
            encode(&Credit {
                worker_id: me.into(),
                grant: 10,
            }),
        )
        .congestion_control(CongestionControl::Block)
        .await
        .unwrap();
    let done = within(dispatcher.evaluate(vec![job(run, hash, 1, vec![0.0, 0.0])], |_| {}))
        .await
        .unwrap();
    // It never said it started the job: the deadlines requeue it without counting an
    // attempt, and the liveness bound (2 x 200 ms) ends it.
    match &done[0].outcome {
        Outcome::Error { message } => {
            assert!(message.contains("not finished within"), "{message}");
            assert!(message.contains("0 started attempts"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(done[0].attempts, 0);
    assert!(dispatcher.stats().requeued_deadline >= 1);
    assert_eq!(dispatcher.stats().abandoned_late, 1);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn batches_respect_the_workers_limit_and_only_its_results_count() {
    let (master_session, fake_session) = sessions().await;
    let run = "limits";
    let keys = RunKeys::new("quietwheel", run).unwrap();
    let mut dispatcher = Dispatcher::start(master_session.clone(), keys.clone(), options())
        .await
        .unwrap();
    let hash = dispatcher.publish_config(&config());
    let me = "small-batches";
    let (jobs_sub, _token) = fake_worker_with(&fake_session, &keys, me, 3).await;
    let grant = Credit {
        worker_id: me.into(),
        grant: 10,
    };
    put(&fake_session, keys.credit(me), encode(&grant)).await;
    let answering = tokio::spawn({
        let session = fake_session.clone();
        let keys = keys.clone();
        async move {
            let mut sizes = Vec::new();
            let mut answered = 0;
            while answered < 10 {
                let sample = jobs_sub.recv_async().await.unwrap();
                let batch: JobBatch = decode(&sample.payload().to_bytes()).unwrap();
                sizes.push(batch.jobs.len());
                for job in batch.jobs {
                    // A forger answers first under another worker's id, then the worker.
                    let forged = evaluated(&job, "forger", -12345.0, vec![]);
                    put(&session, keys.result("forger"), encode(&forged)).await;
                    let real = evaluated(&job, me, job.genome[0], vec![]);
                    put(&session, keys.result(me), encode(&real)).await;
                    answered += 1;
                }
            }
            sizes
        }
    });
    let jobs: Vec<Job> = (0..10)
        .map(|i| job(run, hash, i, vec![i as f64, 0.0]))
        .collect();
    let done = within(dispatcher.evaluate(jobs, |_| {})).await.unwrap();
    for (i, c) in done.iter().enumerate() {
        match &c.outcome {
            Outcome::Feasible { objectives, .. } => assert_eq!(objectives[0], i as f64),
            other => panic!("{other:?}"),
        }
        assert_eq!(c.worker_id, me);
    }
    let sizes = answering.await.unwrap();
    assert!(sizes.iter().all(|&n| n <= 3), "{sizes:?}");
    assert_eq!(sizes.iter().sum::<usize>(), 10);
    assert_eq!(dispatcher.stats().unassigned, 10);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_started_attempts_count_when_a_worker_is_lost() {
    let (master_session, fake_session) = sessions().await;
    let run = "churn";
    let keys = RunKeys::new("quietwheel", run).unwrap();
    let mut opts = options();
    opts.max_attempts = 1;
    let mut dispatcher = Dispatcher::start(master_session.clone(), keys.clone(), opts)
        .await
        .unwrap();
    let hash = dispatcher.publish_config(&config());
    // Worker A takes both jobs, says it started job 0 only, then vanishes.
    let a = "worker-a";
    let (a_jobs, a_token) = fake_worker(&fake_session, &keys, a).await;
    let grant = |worker: &str| {
        encode(&Credit {
            worker_id: worker.into(),
            grant: 2,
        })
    };
    put(&fake_session, keys.credit(a), grant(a)).await;
    let jobs: Vec<Job> = (0..2)
        .map(|i| job(run, hash, i, vec![i as f64, 0.0]))
        .collect();
    let session = fake_session.clone();
    let k = keys.clone();
    let scenario = tokio::spawn(async move {
        let mut held = Vec::new();
        while held.len() < 2 {
            let sample = a_jobs.recv_async().await.unwrap();
            let batch: JobBatch = decode(&sample.payload().to_bytes()).unwrap();
            held.extend(batch.jobs);
        }
        let notice = JobsStarted {
            run_id: k.run().into(),
            worker_id: a.into(),
            job_ids: vec![0],
        };
        put(&session, k.started(a), encode(&notice)).await;
        tokio::time::sleep(Duration::from_millis(300)).await;
        drop(a_token);
        // Worker B then answers whatever it is sent.
        let b = "worker-b";
        let (b_jobs, b_token) = fake_worker(&session, &k, b).await;
        put(&session, k.credit(b), grant(b)).await;
        let mut answered = 0;
        while answered < 1 {
            let sample = b_jobs.recv_async().await.unwrap();
            let batch: JobBatch = decode(&sample.payload().to_bytes()).unwrap();
            for job in batch.jobs {
                let result = evaluated(&job, b, 7.0, vec![]);
                put(&session, k.result(b), encode(&result)).await;
                answered += 1;
            }
        }
        b_token
    });
    let done = within(dispatcher.evaluate(jobs, |_| {})).await.unwrap();
    let _b_token = scenario.await.unwrap();
    // Job 0 had started at A: with max_attempts 1 its loss ends it as an error. Job 1 was
    // only queued at A: it went to B and was evaluated there, one attempt.
    match &done[0].outcome {
        Outcome::Error { message } => assert!(message.contains("1 started attempts"), "{message}"),
        other => panic!("{other:?}"),
    }
    assert!(done[1].outcome.is_feasible(), "{:?}", done[1].outcome);
    assert_eq!(done[1].attempts, 1);
    assert_eq!(done[1].worker_id, "worker-b");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_flood_leaves_the_worker_bounded_and_the_run_served() {
    let run = "flood";
    // Evaluations of 20 ms: the worker cannot drain the flood while it arrives.
    let mut slow = config();
    slow.problem = Problem::ConstrainedRastrigin(RastriginConfig {
        min_sum: -100.0,
        cost_ms: 20,
    });
    let (mut dispatcher, worker_session, keys, hash, stop, worker) =
        with_real_worker(run, "w-flooded", &slow).await;
    // Count the worker's answers to the flood as they go out (refused: reason and credit).
    let counts = std::sync::Arc::new(std::sync::Mutex::new((0usize, 0usize, Vec::new())));
    let _answers = worker_session
        .declare_subscriber(keys.result("w-flooded"))
        .callback({
            let counts = counts.clone();
            move |sample| {
                let result: JobResult = decode(&sample.payload().to_bytes()).unwrap();
                if result.job_id < 1_000_000 {
                    return;
                }
                let mut c = counts.lock().unwrap();
                match result.status {
                    ResultStatus::Rejected { reason } => {
                        c.0 += 1;
                        if !reason.contains("already holds 2 jobs") || result.credit != 0 {
                            c.2.push(format!("{reason} (credit {})", result.credit));
                        }
                    }
                    ResultStatus::Evaluated(_) => c.1 += 1,
                }
            }
        })
        .await
        .unwrap();
    // 4000 valid jobs the master never sent, in batches the worker would take: it holds at
    // most slots + prefetch = 2 of them and refuses the rest without credit.
    for b in 0..2000u64 {
        let batch = JobBatch {
            jobs: (0..2)
                .map(|k| job(run, hash, 1_000_000 + 2 * b + k, vec![0.5, 0.5]))
                .collect(),
        };
        put(&worker_session, keys.jobs("w-flooded"), encode(&batch)).await;
    }
    let jobs: Vec<Job> = (0..5)
        .map(|i| job(run, hash, i, vec![i as f64, 0.0]))
        .collect();
    let done = within(dispatcher.evaluate(jobs, |_| {})).await.unwrap();
    assert!(done.iter().all(|c| c.outcome.is_feasible()));
    assert!(done.iter().all(|c| c.worker_id == "w-flooded"));
    // Nearly all of the flood was refused, without credit; only what the worker could hold
    // and evaluate while it arrived was taken. The master drops both kinds of answer.
    let (refused, evaluated, wrong) = counts.lock().unwrap().clone();
    assert!(wrong.is_empty(), "{wrong:?}");
    assert!(refused >= 3000, "{refused} refused, {evaluated} evaluated");
    assert!(
        evaluated <= 1000,
        "{refused} refused, {evaluated} evaluated"
    );
    assert!(
        dispatcher.stats().duplicates >= refused as u64,
        "{:?}",
        dispatcher.stats()
    );
    assert!(!worker.is_finished(), "the worker survived");
    stop.send(true).unwrap();
    worker.await.unwrap().unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_squatted_master_token_is_reported_with_what_to_do() {
    let (master_session, squatter_session) = sessions().await;
    let keys = RunKeys::new("quietwheel", "squatted").unwrap();
    let _squat = squatter_session
        .liveliness()
        .declare_token(keys.master_token())
        .await
        .unwrap();
    // Let the token reach the master's session.
    tokio::time::sleep(Duration::from_millis(500)).await;
    let refused = Dispatcher::start(master_session.clone(), keys.clone(), options()).await;
    let message = format!("{:#}", refused.err().expect("the run is refused"));
    assert!(message.contains("already served"), "{message}");
    assert!(message.contains("--run-id"), "{message}");
    assert!(message.contains("Security"), "{message}");
}

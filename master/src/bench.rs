//! Dispatch benchmark: pushes trivial jobs (constrained Rastrigin, nanoseconds each)
//! through the dispatcher to the workers on the network and measures the throughput of the
//! master and the latency it adds per job (round trip minus the worker's own time).

use crate::dispatch::{DispatchOptions, Dispatcher};
use clap::Args;
use quietwheel_core::analytic::RastriginConfig;
use quietwheel_core::{EvaluationConfig, GeneSpec, GenomeSchema, Problem};
use quietwheel_protocol::{Job, RunKeys};
use quietwheel_worker::NetworkArgs;
use std::time::{Duration, Instant};

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Jobs per measured batch.
    #[arg(long, default_value_t = 100_000)]
    pub jobs: usize,
    /// Worker processes to wait for before measuring.
    #[arg(long, default_value_t = 1)]
    pub workers: usize,
    /// Run id the workers serve.
    #[arg(long, default_value = "bench")]
    pub run_id: String,
    /// Latency probes (one job at a time).
    #[arg(long, default_value_t = 2000)]
    pub probes: usize,
    #[command(flatten)]
    pub network: NetworkArgs,
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn jobs(run: &str, hash: quietwheel_protocol::ConfigHash, start: u64, n: usize) -> Vec<Job> {
    (0..n)
        .map(|i| {
            let x = (i % 1000) as f64 / 1000.0;
            Job {
                run_id: run.to_string(),
                job_id: start + i as u64,
                generation: 0,
                index: i as u32,
                config_hash: hash,
                genome: vec![x, 1.0 - x, 0.5, -0.5],
            }
        })
        .collect()
}

pub async fn run(args: BenchArgs) -> anyhow::Result<()> {
    let session = args.network.open().await?;
    let keys = RunKeys::new(&args.network.prefix, &args.run_id)?;
    let mut dispatcher = Dispatcher::start(
        session.clone(),
        keys,
        DispatchOptions {
            job_timeout: Duration::from_secs(60),
            max_attempts: 3,
            progress_every: Duration::from_secs(3600),
        },
    )
    .await?;
    let gene = |name: &str| GeneSpec {
        name: name.into(),
        lower: -5.12,
        upper: 5.12,
        integer: false,
        active_when: None,
    };
    let config = EvaluationConfig {
        genes: GenomeSchema {
            genes: vec![gene("x1"), gene("x2"), gene("x3"), gene("x4")],
        },
        problem: Problem::ConstrainedRastrigin(RastriginConfig {
            min_sum: 0.0,
            cost_ms: 0,
        }),
    };
    let hash = dispatcher.publish_config(&config);
    let ready = dispatcher
        .wait_for_workers(args.workers, Duration::from_secs(60))
        .await;
    anyhow::ensure!(
        ready >= args.workers,
        "only {ready} of {} workers joined",
        args.workers
    );
    // Warm-up: config fetch and evaluator construction on every worker.
    dispatcher
        .evaluate(
            jobs(&args.run_id, hash, 1 << 40, 200 * args.workers),
            |_| {},
        )
        .await?;

    // Latency: one job at a time, so nothing queues.
    let mut added = Vec::with_capacity(args.probes);
    for p in 0..args.probes {
        let done = dispatcher
            .evaluate(jobs(&args.run_id, hash, (2 << 40) + p as u64, 1), |_| {})
            .await?;
        let c = &done[0];
        let worker_us = (c.timings.evaluation_us + c.timings.queued_us) as f64;
        added.push((c.round_trip.as_secs_f64() * 1e6 - worker_us) / 1000.0);
    }
    added.sort_by(f64::total_cmp);

    // Throughput: one large batch.
    let started = Instant::now();
    let done = dispatcher
        .evaluate(jobs(&args.run_id, hash, 3 << 40, args.jobs), |_| {})
        .await?;
    let seconds = started.elapsed().as_secs_f64();
    anyhow::ensure!(done.len() == args.jobs, "lost jobs");
    let feasible = done.iter().filter(|c| c.outcome.is_feasible()).count();
    anyhow::ensure!(feasible > 0, "no job was evaluated");
    println!(
        "workers {}  jobs {}  seconds {:.3}  jobs/s {:.0}  added latency ms p50 {:.3} p90 {:.3} p99 {:.3}",
        args.workers,
        args.jobs,
        seconds,
        args.jobs as f64 / seconds,
        percentile(&added, 0.5),
        percentile(&added, 0.9),
        percentile(&added, 0.99),
    );
    drop(dispatcher);
    let _ = session.close().await;
    Ok(())
}

//! Liveness and churn, with master and workers as separate OS processes over 127.0.0.1:
//! a kill storm over a wheel run changes nothing, batches larger than a worker takes do
//! not hang a run, a stuck evaluation keeps neither the master nor a worker alive, and a
//! run without a feasible design exits non-zero with the reasons counted.

use quietwheel_tests::*;
use std::path::Path;
use std::time::{Duration, Instant};

const RUN_TIMEOUT: Duration = Duration::from_secs(300);

const CHURN_WHEEL: &str = include_str!("data/churn-wheel.toml");

/// The evaluations of a run as (generation, index) -> status and objective values, the
/// columns a disturbed run must reproduce.
fn outcomes(run_dir: &Path) -> Vec<String> {
    let (header, rows) = evaluations(run_dir);
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    let keep = [
        at("generation"),
        at("index"),
        at("status"),
        at("law_dba"),
        at("obj_nf"),
        at("margin"),
    ];
    let mut lines: Vec<String> = rows
        .iter()
        .map(|r| {
            keep.iter()
                .map(|&k| r[k].as_str())
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    lines.sort();
    lines
}

/// A small deterministic generator for the storm's choices.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self, below: u64) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 33) % below
    }
}

#[test]
fn a_kill_storm_over_a_wheel_run_changes_nothing() {
    let dir = scratch("kill-storm");
    let config = write_config(&dir, "storm", CHURN_WHEEL);
    // The reference: undisturbed, one embedded worker.
    let reference_dir = run_embedded(&dir, "reference", &config, "storm-reference", 1);
    let reference = reproducible_result(&reference_dir);
    let reference_outcomes = outcomes(&reference_dir);

    let mut rng = Lcg(2026);
    let mut kills_of_started_jobs = 0;
    for repetition in 0..5 {
        let port = free_port();
        let run_dir = dir.join(format!("storm-{repetition}"));
        let mut master = start_master(
            &format!("master-{repetition}"),
            &config,
            &run_dir,
            &format!("storm-{repetition}"),
            0,
            loopback(Some(port), &[]),
            &dir,
        );
        let mut started = 0;
        let spawn = |started: &mut usize| {
            *started += 1;
            start_worker(
                &format!("storm-{repetition}-w{started}"),
                loopback(None, &[port]),
                &[],
                &dir,
            )
        };
        let mut workers: Vec<Process> = (0..3).map(|_| spawn(&mut started)).collect();
        let begin = Instant::now();
        let mut kills = 0;
        let mut next_kill = Instant::now() + Duration::from_millis(1000 + rng.next(1000));
        let status = loop {
            if let Ok(Some(status)) = master.child.try_wait() {
                break status;
            }
            assert!(
                begin.elapsed() < RUN_TIMEOUT,
                "repetition {repetition} did not finish: {}",
                tail(&master.log_text(), 40)
            );
            if Instant::now() >= next_kill {
                // kill -9 of a random worker, restarted at once (a cold evaluator build).
                let victim = rng.next(workers.len() as u64) as usize;
                workers[victim].kill();
                workers[victim] = spawn(&mut started);
                kills += 1;
                next_kill = Instant::now() + Duration::from_millis(1000 + rng.next(1000));
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let log = master.log_text();
        assert!(
            status.success(),
            "repetition {repetition}: {}",
            tail(&log, 40)
        );
        assert!(
            kills >= 1,
            "repetition {repetition} finished before any kill"
        );
        assert_eq!(
            reproducible_result(&run_dir),
            reference,
            "repetition {repetition} ({kills} kills)"
        );
        assert_eq!(
            outcomes(&run_dir),
            reference_outcomes,
            "repetition {repetition}"
        );
        assert!(
            !column(&run_dir, "status").iter().any(|s| s == "error"),
            "repetition {repetition}: a design was recorded as an error"
        );
        kills_of_started_jobs += log
            .lines()
            .filter(|l| l.contains("worker left") && !l.contains("requeued=0"))
            .count();
    }
    assert!(
        kills_of_started_jobs > 0,
        "no kill ever took a job away: the storm tested nothing"
    );
}

/// A Rastrigin run with `genes` genes and the given population, one generation.
fn wide_rastrigin(genes: usize, population: usize, cost_ms: u64) -> String {
    let mut config = format!(
        r#"
[run]
name = "wide"
seed = 5
objective = "rastrigin"

[ga]
population = {population}
max_generations = 1

[dispatch]
job_timeout_s = 60
max_attempts = 2

[problem.constrained_rastrigin]
min_sum = -1e9
cost_ms = {cost_ms}
"#
    );
    for g in 0..genes {
        config.push_str(&format!(
            "\n[[genes]]\nname = \"x{g}\"\nlower = -5.12\nupper = 5.12\n"
        ));
    }
    config
}

#[test]
fn batches_larger_than_a_worker_takes_do_not_hang_a_run() {
    for (name, genes, population, flags) in [
        (
            "big-population",
            2,
            5000,
            ["--slots", "8", "--prefetch", "4096"],
        ),
        (
            "many-genes",
            1000,
            300,
            ["--slots", "1", "--prefetch", "200"],
        ),
    ] {
        let dir = scratch(name);
        let port = free_port();
        let config = write_config(&dir, name, &wide_rastrigin(genes, population, 0));
        let run_dir = dir.join(name);
        let mut master = start_master(
            "master",
            &config,
            &run_dir,
            name,
            0,
            loopback(Some(port), &[]),
            &dir,
        );
        let _worker = start_worker("wide-worker", loopback(None, &[port]), &flags, &dir);
        let status = master.wait(RUN_TIMEOUT);
        assert!(status.success(), "{name}: {}", tail(&master.log_text(), 40));
        let statuses = column(&run_dir, "status");
        assert!(statuses.len() >= population, "{name}: {}", statuses.len());
        assert!(statuses.iter().all(|s| s == "feasible"), "{name}");
    }
}

#[test]
fn a_stuck_evaluation_keeps_no_process_alive_and_no_feasible_design_exits_3() {
    let dir = scratch("stuck");
    // Every evaluation sleeps a minute; the deadline gives up on each after 1 s.
    let mut config = wide_rastrigin(2, 4, 60_000);
    config = config.replace(
        "job_timeout_s = 60\nmax_attempts = 2",
        "job_timeout_s = 1\nmax_attempts = 1",
    );
    let config = write_config(&dir, "stuck", &config);
    let run_dir = dir.join("stuck");
    let begin = Instant::now();
    let mut master = start_master(
        "master",
        &config,
        &run_dir,
        "stuck",
        2,
        loopback(Some(free_port()), &[]),
        &dir,
    );
    let status = master.wait(Duration::from_secs(50));
    let log = master.log_text();
    assert_eq!(status.code(), Some(3), "{}", tail(&log, 30));
    // Two jobs per worker, each given up after its deadline and the liveness bound:
    // the process ends within seconds of that, not after the minute-long evaluations.
    assert!(
        begin.elapsed() < Duration::from_secs(30),
        "{:?}",
        begin.elapsed()
    );
    assert!(
        log.contains("no design of the run was feasible"),
        "{}",
        tail(&log, 30)
    );
    assert!(log.contains("error: abandoned"), "{}", tail(&log, 30));

    // An external worker in the middle of a stuck evaluation leaves on SIGTERM.
    let port = free_port();
    let run_dir = dir.join("stuck-external");
    let mut master = start_master(
        "master-external",
        &config,
        &run_dir,
        "stuck-external",
        0,
        loopback(Some(port), &[]),
        &dir,
    );
    let mut worker = start_worker("stuck-worker", loopback(None, &[port]), &[], &dir);
    worker.wait_for_log("evaluator built", RUN_TIMEOUT);
    std::thread::sleep(Duration::from_millis(200));
    worker.signal("TERM");
    let signalled = Instant::now();
    let status = worker.wait(Duration::from_secs(20));
    assert!(
        signalled.elapsed() < Duration::from_secs(5),
        "the worker took {:?} to exit after SIGTERM",
        signalled.elapsed()
    );
    assert!(status.success(), "{}", tail(&worker.log_text(), 20));
    master.kill();
}

#[test]
fn an_evaluation_past_the_workers_wall_clock_limit_is_an_error_with_the_reason() {
    let dir = scratch("wall-clock");
    let port = free_port();
    let config = write_config(&dir, "slow", &wide_rastrigin(2, 2, 3000));
    let run_dir = dir.join("slow");
    let begin = Instant::now();
    let mut master = start_master(
        "master",
        &config,
        &run_dir,
        "wall-clock",
        0,
        loopback(Some(port), &[]),
        &dir,
    );
    let _worker = start_worker(
        "slow-worker",
        loopback(None, &[port]),
        &["--slots", "2", "--max-evaluation-s", "0.5"],
        &dir,
    );
    let status = master.wait(RUN_TIMEOUT);
    let log = master.log_text();
    assert_eq!(status.code(), Some(3), "{}", tail(&log, 30));
    assert!(
        log.contains("the evaluation took longer than"),
        "{}",
        tail(&log, 30)
    );
    let reasons = column(&run_dir, "reason");
    assert!(!reasons.is_empty());
    assert!(
        reasons.iter().all(|r| r.contains("longer than 0.5 s")),
        "{reasons:?}"
    );
    assert!(
        begin.elapsed() < Duration::from_secs(60),
        "{:?}",
        begin.elapsed()
    );
}

#[test]
fn a_second_live_worker_with_the_same_id_refuses_the_run() {
    let dir = scratch("duplicate-id");
    let port = free_port();
    let mut config = wide_rastrigin(2, 10, 10);
    config = config.replace(
        "max_generations = 1",
        "max_generations = 400\nstall_generations = 400",
    );
    let config = write_config(&dir, "dup", &config);
    let run_dir = dir.join("dup");
    let mut master = start_master(
        "master",
        &config,
        &run_dir,
        "duplicate-id",
        0,
        loopback(Some(port), &[]),
        &dir,
    );
    let mut first = start_worker("twin", loopback(None, &[port]), &[], &dir);
    first.wait_for_log("joined run", RUN_TIMEOUT);
    let mut second = Process::start(
        "twin-second",
        &binary("quietwheel-worker"),
        &["--id".to_string(), "twin".to_string()]
            .into_iter()
            .chain(loopback(None, &[port]))
            .collect::<Vec<_>>(),
        &dir,
    );
    // The second announces itself, the master refuses it, it leaves the run.
    second.wait_for_log("the master refused this worker", RUN_TIMEOUT);
    second.wait_for_log("left run", RUN_TIMEOUT);
    let log = second.log_text();
    assert!(log.contains("every worker needs its own --id"), "{log}");
    master.wait_for_log("refusing a second worker with an id in use", RUN_TIMEOUT);
    first.assert_running();
    master.assert_running();
    master.kill();
}

//! Master and workers as separate OS processes over 127.0.0.1 (multicast scouting off):
//! normal runs, workers killed, hung or joining late, a master killed and resumed, two runs
//! side by side. Every distributed run must reproduce, bit for bit, the history and best
//! design of the same seed run embedded with a single local worker.

use quietwheel_tests::*;
use std::collections::HashSet;
use std::path::Path;
use std::sync::OnceLock;
use std::time::Duration;

const RUN_TIMEOUT: Duration = Duration::from_secs(240);

/// A constrained Rastrigin with a layer count gene (variable-length genome) and a
/// simulated evaluation cost, so that generations take long enough to interrupt.
fn rastrigin_config(job_timeout_s: f64) -> String {
    format!(
        r#"
[run]
name = "it"
seed = 7
objective = "rastrigin"

[ga]
population = 20
max_generations = 12

[dispatch]
job_timeout_s = {job_timeout_s}

[[genes]]
name = "layers"
lower = 1
upper = 3
integer = true

[[genes]]
name = "x1"
lower = -5.12
upper = 5.12

[[genes]]
name = "x2"
lower = -5.12
upper = 5.12
active_when = {{ gene = "layers", at_least = 2 }}

[[genes]]
name = "x3"
lower = -5.12
upper = 5.12
active_when = {{ gene = "layers", at_least = 3 }}

[problem.constrained_rastrigin]
min_sum = 1.0
cost_ms = 15
"#
    )
}

const HIMMELBLAU: &str = r#"
[run]
name = "it-himmelblau"
seed = 11
objective = "himmelblau"

[ga]
population = 16
max_generations = 10

[[genes]]
name = "x"
lower = -5
upper = 5

[[genes]]
name = "y"
lower = -5
upper = 5

[problem.constrained_himmelblau]
radius = 3.0
cost_ms = 10
"#;

/// Runs a config embedded with `local` in-process workers and returns the result.
fn embedded_run(dir: &Path, name: &str, config: &str, local: usize) -> String {
    let config = write_config(dir, name, config);
    let run_dir = dir.join(name);
    let mut master = start_master(
        name,
        &config,
        &run_dir,
        name,
        local,
        loopback(Some(free_port()), &[]),
        dir,
    );
    let status = master.wait(RUN_TIMEOUT);
    assert!(status.success(), "{name}: {}", tail(&master.log_text(), 40));
    reproducible_result(&run_dir)
}

/// The reference: the Rastrigin config embedded with one local worker.
fn reference() -> &'static str {
    static REFERENCE: OnceLock<String> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = scratch("reference");
        embedded_run(&dir, "reference", &rastrigin_config(30.0), 1)
    })
}

fn assert_no_design_evaluated_twice(run_dir: &Path) {
    let (header, rows) = evaluations(run_dir);
    let genes: Vec<usize> = ["layers", "x1", "x2", "x3"]
        .iter()
        .map(|g| header.iter().position(|h| h == g).unwrap())
        .collect();
    let designs: HashSet<Vec<String>> = rows
        .iter()
        .map(|r| genes.iter().map(|&k| r[k].clone()).collect())
        .collect();
    assert_eq!(designs.len(), rows.len(), "a design was evaluated twice");
    let ids: HashSet<&String> = rows.iter().map(|r| &r[2]).collect();
    assert_eq!(ids.len(), rows.len(), "a job was recorded twice");
}

#[test]
fn embedded_run_with_four_workers_matches_one_worker() {
    let dir = scratch("embedded4");
    let result = embedded_run(&dir, "four", &rastrigin_config(30.0), 4);
    assert_eq!(result, reference());
    assert!(result.contains("max_generations"), "{result}");
    let workers: HashSet<String> = column(&dir.join("four"), "worker").into_iter().collect();
    assert_eq!(
        workers.len(),
        4,
        "all four local workers took jobs: {workers:?}"
    );
}

#[test]
fn external_workers_reproduce_the_embedded_run() {
    let dir = scratch("external");
    let port = free_port();
    let config = write_config(&dir, "external", &rastrigin_config(30.0));
    let run_dir = dir.join("external");
    let mut master = start_master(
        "master",
        &config,
        &run_dir,
        "external",
        0,
        loopback(Some(port), &[]),
        &dir,
    );
    let _w1 = start_worker("ext-w1", loopback(None, &[port]), &[], &dir);
    let _w2 = start_worker("ext-w2", loopback(None, &[port]), &[], &dir);
    let status = master.wait(RUN_TIMEOUT);
    assert!(status.success(), "{}", tail(&master.log_text(), 40));
    assert_eq!(reproducible_result(&run_dir), reference());
    let workers: HashSet<String> = column(&run_dir, "worker").into_iter().collect();
    assert_eq!(
        workers,
        HashSet::from(["ext-w1".to_string(), "ext-w2".to_string()])
    );
    assert_no_design_evaluated_twice(&run_dir);
}

#[test]
fn status_shows_a_running_masters_workers_and_progress() {
    let dir = scratch("status");
    let port = free_port();
    // Slow enough (0.1 s per design) that the run is still going when it is asked.
    let config = write_config(
        &dir,
        "status",
        &rastrigin_config(30.0).replace("cost_ms = 15", "cost_ms = 100"),
    );
    let run_dir = dir.join("status");
    let mut master = start_master(
        "master",
        &config,
        &run_dir,
        "status-run",
        0,
        loopback(Some(port), &[]),
        &dir,
    );
    let _w1 = start_worker("st-w1", loopback(None, &[port]), &["--slots", "2"], &dir);
    let _w2 = start_worker("st-w2", loopback(None, &[port]), &[], &dir);
    wait_for_generations(&mut master, &run_dir, 2, RUN_TIMEOUT);
    let ask = |extra: &[&str]| {
        let mut args: Vec<String> = vec!["status".into()];
        args.extend(extra.iter().map(|s| s.to_string()));
        args.extend(loopback(None, &[port]));
        std::process::Command::new(binary("quietwheel-master"))
            .args(&args)
            .output()
            .expect("status runs")
    };
    let answer = ask(&["status-run", "--json"]);
    assert!(answer.status.success(), "{answer:?}");
    let runs: serde_json::Value = serde_json::from_slice(&answer.stdout).expect("JSON");
    let run = &runs[0];
    assert_eq!(run["run_id"], "status-run");
    assert_eq!(run["objective"], "rastrigin");
    assert!(run["generation"].as_u64().unwrap() >= 2, "{run}");
    assert_eq!(run["max_generations"], 12);
    // Generation 0 alone evaluated 20 distinct designs.
    assert!(run["evaluations"].as_u64().unwrap() >= 20, "{run}");
    assert!(run["best"].as_f64().is_some(), "{run}");
    let workers: Vec<&str> = run["workers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["worker_id"].as_str().unwrap())
        .collect();
    assert_eq!(workers, ["st-w1", "st-w2"]);
    let first = &run["workers"][0];
    assert_eq!(first["slots"], 2);
    assert!(first["evaluations"].as_u64().unwrap() > 0, "{first}");
    let median = first["median_evaluation_ms"].as_f64().unwrap();
    assert!((100.0..1000.0).contains(&median), "{first}");
    // Every run on the network, as text.
    let text = ask(&[]);
    let text = String::from_utf8_lossy(&text.stdout).to_string();
    assert!(
        text.contains("run status-run: generation") && text.contains("st-w2"),
        "{text}"
    );
    // No answer for a run nobody serves: exit status 1 and a hint.
    let none = ask(&["no-such-run", "--wait-s", "0.5"]);
    assert_eq!(none.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&none.stderr).contains("no master answered"));
    // Asking did not disturb the run.
    let status = master.wait(RUN_TIMEOUT);
    assert!(status.success(), "{}", tail(&master.log_text(), 40));
    assert_eq!(generations_done(&run_dir), 13);
}

#[test]
fn a_worker_killed_mid_run_changes_nothing() {
    let dir = scratch("killed-worker");
    let port = free_port();
    let config = write_config(&dir, "killed", &rastrigin_config(30.0));
    let run_dir = dir.join("killed");
    let mut master = start_master(
        "master",
        &config,
        &run_dir,
        "killed",
        0,
        loopback(Some(port), &[]),
        &dir,
    );
    let mut victim = start_worker("kw-1", loopback(None, &[port]), &[], &dir);
    let _w2 = start_worker("kw-2", loopback(None, &[port]), &[], &dir);
    let _w3 = start_worker("kw-3", loopback(None, &[port]), &[], &dir);
    master.wait_for_log("worker joined worker=kw-1", RUN_TIMEOUT);
    wait_for_generations(&mut master, &run_dir, 3, RUN_TIMEOUT);
    std::thread::sleep(Duration::from_millis(40)); // inside generation 3
    victim.kill();
    let status = master.wait(RUN_TIMEOUT);
    assert!(status.success(), "{}", tail(&master.log_text(), 40));
    assert_eq!(reproducible_result(&run_dir), reference());
    assert!(
        master.log_text().contains("worker left"),
        "the master noticed the lost worker"
    );
    assert_no_design_evaluated_twice(&run_dir);
}

#[test]
fn a_hung_worker_loses_its_jobs_at_the_deadline() {
    let dir = scratch("hung-worker");
    let port = free_port();
    let config = write_config(&dir, "hung", &rastrigin_config(1.0));
    let run_dir = dir.join("hung");
    let mut master = start_master(
        "master",
        &config,
        &run_dir,
        "hung",
        0,
        loopback(Some(port), &[]),
        &dir,
    );
    let hung = start_worker("hw-1", loopback(None, &[port]), &[], &dir);
    let _w2 = start_worker("hw-2", loopback(None, &[port]), &[], &dir);
    master.wait_for_log("worker joined worker=hw-1", RUN_TIMEOUT);
    wait_for_generations(&mut master, &run_dir, 2, RUN_TIMEOUT);
    std::thread::sleep(Duration::from_millis(30));
    hung.signal("STOP");
    let status = master.wait(RUN_TIMEOUT);
    hung.signal("CONT");
    assert!(status.success(), "{}", tail(&master.log_text(), 40));
    assert_eq!(reproducible_result(&run_dir), reference());
    assert!(
        master.log_text().contains("past its deadline"),
        "the stopped worker's jobs went to the other worker by deadline"
    );
}

#[test]
fn a_worker_joining_late_takes_work() {
    let dir = scratch("late-worker");
    let port = free_port();
    let config = write_config(&dir, "late", &rastrigin_config(30.0));
    let run_dir = dir.join("late");
    let mut master = start_master(
        "master",
        &config,
        &run_dir,
        "late",
        0,
        loopback(Some(port), &[]),
        &dir,
    );
    let _early = start_worker("lw-early", loopback(None, &[port]), &[], &dir);
    wait_for_generations(&mut master, &run_dir, 3, RUN_TIMEOUT);
    let _late = start_worker("lw-late", loopback(None, &[port]), &[], &dir);
    let status = master.wait(RUN_TIMEOUT);
    assert!(status.success(), "{}", tail(&master.log_text(), 40));
    assert_eq!(reproducible_result(&run_dir), reference());
    let (header, rows) = evaluations(&run_dir);
    let worker = header.iter().position(|h| h == "worker").unwrap();
    let late_rows: Vec<&Vec<String>> = rows.iter().filter(|r| r[worker] == "lw-late").collect();
    assert!(!late_rows.is_empty(), "the late worker evaluated designs");
    assert!(
        late_rows.iter().all(|r| r[0].parse::<u32>().unwrap() >= 3),
        "the late worker only worked after it joined"
    );
}

/// Runs `config` as `name` with two embedded workers, kills the master (SIGKILL)
/// `delay_ms` into generation `generation`, and resumes it to the end. Returns the number
/// of evaluations logged at the kill, the resume command's arguments and its log.
fn kill_and_resume(
    dir: &Path,
    name: &str,
    config: &str,
    generation: usize,
    delay_ms: u64,
) -> (usize, Vec<String>, String) {
    let config = write_config(dir, name, config);
    let run_dir = dir.join(name);
    let mut master = start_master(
        "master",
        &config,
        &run_dir,
        name,
        2,
        loopback(Some(free_port()), &[]),
        dir,
    );
    wait_for_generations(&mut master, &run_dir, generation, RUN_TIMEOUT);
    std::thread::sleep(Duration::from_millis(delay_ms)); // inside the generation
    master.kill();
    let before = evaluations(&run_dir).1.len();
    assert!(generations_done(&run_dir) < 13, "killed before the end");
    let mut args = vec![
        "resume".to_string(),
        run_dir.display().to_string(),
        "--local-workers".into(),
        "2".into(),
    ];
    args.extend(loopback(Some(free_port()), &[]));
    let mut resumed = Process::start("resumed", &binary("quietwheel-master"), &args, dir);
    let status = resumed.wait(RUN_TIMEOUT);
    let log = resumed.log_text();
    assert!(status.success(), "{}", tail(&log, 40));
    (before, args, log)
}

#[test]
fn a_killed_master_resumes_to_the_uninterrupted_result() {
    let dir = scratch("resume");
    let run_dir = dir.join("resume");
    let (before, args, _) = kill_and_resume(&dir, "resume", &rastrigin_config(30.0), 4, 50);
    assert_eq!(reproducible_result(&run_dir), reference());
    assert!(evaluations(&run_dir).1.len() >= before);
    assert_no_design_evaluated_twice(&run_dir);

    // Resuming a finished run only reports it.
    let mut again = Process::start("again", &binary("quietwheel-master"), &args, &dir);
    assert!(again.wait(RUN_TIMEOUT).success());
    assert_eq!(reproducible_result(&run_dir), reference());
}

/// NSGA-II on Deb's CONSTR (two objectives, two constraints) with a simulated cost.
const CONSTR: &str = r#"
[run]
name = "it-nsga2"
seed = 5
objectives = [{ name = "f1" }, { name = "f2", sense = "minimise" }]

[ga]
algorithm = "nsga2"
population = 20
max_generations = 12

[[genes]]
name = "x1"
lower = 0.1
upper = 1.0

[[genes]]
name = "x2"
lower = 0.0
upper = 5.0

[problem.constr]
cost_ms = 10
"#;

/// What an NSGA-II run must reproduce: the history and every generation's front.
fn reproducible_front(run_dir: &Path) -> String {
    let fronts = std::fs::read_to_string(run_dir.join("fronts.csv")).expect("fronts.csv");
    let front = std::fs::read_to_string(run_dir.join("front.csv")).expect("front.csv");
    format!(
        "{}\nfronts:\n{fronts}\nfront:\n{front}",
        reproducible_result(run_dir)
    )
}

/// Asserts two run results are equal, showing the first line that differs.
fn assert_same_result(found: &str, expected: &str) {
    if found != expected {
        let line = found
            .lines()
            .zip(expected.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(found.lines().count().min(expected.lines().count()));
        panic!(
            "results differ at line {line}: {:?} against {:?}",
            found.lines().nth(line),
            expected.lines().nth(line)
        );
    }
}

#[test]
fn nsga2_fronts_are_the_same_for_any_worker_count_and_after_a_killed_master() {
    let dir = scratch("nsga2");
    let one = {
        embedded_run(&dir, "one", CONSTR, 1);
        reproducible_front(&dir.join("one"))
    };
    let front_lines = one.split("front:\n").nth(1).unwrap().lines().count();
    assert!(front_lines > 5, "a front of several designs: {one}");
    embedded_run(&dir, "three", CONSTR, 3);
    assert_same_result(&reproducible_front(&dir.join("three")), &one);

    let run_dir = dir.join("killed");
    let (_, _, log) = kill_and_resume(&dir, "killed", CONSTR, 5, 40);
    assert!(log.contains("first front:"), "{}", tail(&log, 20));
    assert_same_result(&reproducible_front(&run_dir), &one);
    let report = std::fs::read_to_string(run_dir.join("report/summary.md")).unwrap();
    assert!(report.contains("knee"), "{report}");
    assert!(run_dir.join("report/front.svg").exists());
}

#[test]
fn two_runs_side_by_side_do_not_cross() {
    let dir = scratch("side-by-side");
    let himmelblau_reference = embedded_run(&dir, "himmelblau-ref", HIMMELBLAU, 1);

    let port = free_port();
    let rastrigin = write_config(&dir, "run-a", &rastrigin_config(30.0));
    let himmelblau = write_config(&dir, "run-b", HIMMELBLAU);
    let (dir_a, dir_b) = (dir.join("run-a"), dir.join("run-b"));
    let mut master_a = start_master(
        "master-a",
        &rastrigin,
        &dir_a,
        "run-a",
        0,
        loopback(Some(port), &[]),
        &dir,
    );
    let mut master_b = start_master(
        "master-b",
        &himmelblau,
        &dir_b,
        "run-b",
        0,
        loopback(Some(free_port()), &[port]),
        &dir,
    );
    // Workers serve every run they find.
    let _w1 = start_worker("sw-1", loopback(None, &[port]), &[], &dir);
    let _w2 = start_worker("sw-2", loopback(None, &[port]), &[], &dir);
    assert!(
        master_a.wait(RUN_TIMEOUT).success(),
        "{}",
        tail(&master_a.log_text(), 40)
    );
    assert!(
        master_b.wait(RUN_TIMEOUT).success(),
        "{}",
        tail(&master_b.log_text(), 40)
    );
    assert_eq!(reproducible_result(&dir_a), reference());
    assert_eq!(reproducible_result(&dir_b), himmelblau_reference);
    let (header_b, rows_b) = evaluations(&dir_b);
    assert!(header_b.contains(&"himmelblau".to_string()));
    let objective = header_b.iter().position(|h| h == "himmelblau").unwrap();
    let status = header_b.iter().position(|h| h == "status").unwrap();
    assert!(
        rows_b
            .iter()
            .filter(|r| r[status] == "feasible")
            .all(|r| r[objective].parse::<f64>().is_ok()),
        "run B holds Himmelblau evaluations only"
    );
    assert_no_design_evaluated_twice(&dir_a);
}

#[test]
fn invalid_configs_exit_with_status_2_naming_the_field() {
    let dir = scratch("bad-config");
    let good = rastrigin_config(30.0);
    let cases = [
        (
            "population",
            good.replace("population = 20", "population = 1"),
            "ga.population",
        ),
        (
            "inverted",
            good.replacen(
                "lower = -5.12\nupper = 5.12",
                "lower = 5.12\nupper = -5.12",
                1,
            ),
            "genes[1].upper",
        ),
        (
            "objective",
            good.replace("objective = \"rastrigin\"", "objective = \"loudness\""),
            "run.objective",
        ),
        (
            "fraction",
            good.replace(
                "max_generations = 12",
                "max_generations = 12\ncrossover_fraction = 1.5",
            ),
            "ga.crossover_fraction",
        ),
        (
            "number",
            good.replace("population = 20", "population = \"many\""),
            "population",
        ),
    ];
    for (name, text, field) in cases {
        let config = write_config(&dir, name, &text);
        let args = vec![
            "optimise".to_string(),
            config.display().to_string(),
            "--run-dir".into(),
            dir.join(name).display().to_string(),
            "--local-workers".into(),
            "0".into(),
            "--no-multicast".into(),
        ];
        let mut master = Process::start(name, &binary("quietwheel-master"), &args, &dir);
        let status = master.wait(Duration::from_secs(30));
        let log = master.log_text();
        assert_eq!(status.code(), Some(2), "{name}: {log}");
        assert!(
            log.contains(field),
            "{name}: the message names {field}: {log}"
        );
        assert!(!log.contains("panicked"), "{name}: {log}");
    }
    // The unknown objective lists the allowed ones.
    let log = std::fs::read_to_string(dir.join("objective.log")).unwrap();
    assert!(log.contains("allowed: rastrigin, sum"), "{log}");
}

//! Helpers for the integration tests: locate the built binaries, pick free loopback ports,
//! start masters and workers as separate OS processes, wait on run directories and read
//! the reproducible part of a run's results.

use serde_json::Value;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Directory holding the workspace binaries of the profile the tests were built with.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test-binary>
    exe.parent()
        .and_then(Path::parent)
        .expect("test binary lives in target/<profile>/deps")
        .to_path_buf()
}

/// Path of a workspace binary; panics with the command to build it when missing.
pub fn binary(name: &str) -> PathBuf {
    let path = bin_dir().join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(
        path.exists(),
        "{} is missing: build the binaries first (`cargo build --workspace --bins`, which the README's test command does)",
        path.display()
    );
    path
}

/// A loopback TCP port free at the time of asking.
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

pub fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// A fresh scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quietwheel-it-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

/// A child process killed when dropped.
pub struct Process {
    pub name: String,
    pub child: Child,
    pub log: PathBuf,
}

impl Process {
    pub fn start(name: &str, program: &Path, args: &[String], log_dir: &Path) -> Self {
        let log = log_dir.join(format!("{name}.log"));
        let file = std::fs::File::create(&log).expect("log file");
        let child = Command::new(program)
            .args(args)
            .env("RUST_LOG", "info,zenoh=warn")
            .stdout(Stdio::from(file.try_clone().expect("log file")))
            .stderr(Stdio::from(file))
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", program.display()));
        Self {
            name: name.to_string(),
            child,
            log,
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// SIGKILL: the process dies without any chance to clean up.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    pub fn signal(&self, signal: &str) {
        let status = Command::new("kill")
            .args([format!("-{signal}"), self.pid().to_string()])
            .status()
            .expect("kill command");
        assert!(status.success(), "kill -{signal} failed");
    }

    /// Waits for the process to exit, at most `timeout`.
    pub fn wait(&mut self, timeout: Duration) -> ExitStatus {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait().expect("wait") {
                return status;
            }
            if Instant::now() > deadline {
                let log = std::fs::read_to_string(&self.log).unwrap_or_default();
                self.kill();
                panic!(
                    "{} did not finish within {timeout:?}; its log:\n{}",
                    self.name,
                    tail(&log, 60)
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Panics with the log if the process has exited.
    pub fn assert_running(&mut self) {
        if let Some(status) = self.child.try_wait().expect("wait") {
            panic!(
                "{} exited early ({status}); its log:\n{}",
                self.name,
                tail(&self.log_text(), 40)
            );
        }
    }

    /// Waits until the process's log contains `needle`.
    pub fn wait_for_log(&mut self, needle: &str, timeout: Duration) {
        let deadline = Instant::now() + timeout;
        while !self.log_text().contains(needle) {
            self.assert_running();
            assert!(
                Instant::now() < deadline,
                "{} never logged {needle:?}; its log:\n{}",
                self.name,
                tail(&self.log_text(), 40)
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn tail(text: &str, lines: usize) -> String {
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}

/// Network flags for loopback only, multicast off.
pub fn loopback(listen: Option<u16>, connect: &[u16]) -> Vec<String> {
    let mut args = vec!["--no-multicast".to_string()];
    if let Some(port) = listen {
        args.push("--listen".into());
        args.push(endpoint(port));
    }
    for port in connect {
        args.push("--connect".into());
        args.push(endpoint(*port));
    }
    args
}

/// Starts a master `optimise` process.
pub fn start_master(
    name: &str,
    config: &Path,
    run_dir: &Path,
    run_id: &str,
    local_workers: usize,
    network: Vec<String>,
    log_dir: &Path,
) -> Process {
    let mut args = vec![
        "optimise".to_string(),
        config.display().to_string(),
        "--run-dir".into(),
        run_dir.display().to_string(),
        "--run-id".into(),
        run_id.into(),
        "--local-workers".into(),
        local_workers.to_string(),
    ];
    args.extend(network);
    Process::start(name, &binary("quietwheel-master"), &args, log_dir)
}

/// Starts a worker process.
pub fn start_worker(name: &str, network: Vec<String>, extra: &[&str], log_dir: &Path) -> Process {
    let mut args = vec!["--id".to_string(), name.to_string()];
    args.extend(extra.iter().map(|s| s.to_string()));
    args.extend(network);
    Process::start(name, &binary("quietwheel-worker"), &args, log_dir)
}

/// Number of generations recorded in a run's checkpoint (0 if none yet).
pub fn generations_done(run_dir: &Path) -> usize {
    std::fs::read(run_dir.join("checkpoint.json"))
        .ok()
        .and_then(|b| serde_json::from_slice::<Value>(&b).ok())
        .and_then(|v| v["history"].as_array().map(|h| h.len()))
        .unwrap_or(0)
}

/// Waits until a run, driven by `master`, has recorded at least `count` generations.
pub fn wait_for_generations(master: &mut Process, run_dir: &Path, count: usize, timeout: Duration) {
    let deadline = Instant::now() + timeout;
    while generations_done(run_dir) < count {
        master.assert_running();
        assert!(
            Instant::now() < deadline,
            "{} did not reach generation {count} within {timeout:?}",
            run_dir.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The reproducible result of a run: the convergence history without wall times, and the
/// best design, as exact text.
pub fn reproducible_result(run_dir: &Path) -> String {
    let history = std::fs::read_to_string(run_dir.join("generations.csv"))
        .expect("generations.csv")
        .lines()
        .map(|line| {
            let mut columns: Vec<&str> = line.split(',').collect();
            columns.pop(); // wall_s
            columns.join(",")
        })
        .collect::<Vec<_>>()
        .join("\n");
    let best: Value =
        serde_json::from_slice(&std::fs::read(run_dir.join("best.json")).expect("best.json"))
            .expect("best.json is JSON");
    format!(
        "{history}\nbest: {}\nstopped: {}",
        best["best"], best["stopped"]
    )
}

/// The header and rows of a run's evaluations.csv.
pub fn evaluations(run_dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut reader =
        csv::Reader::from_path(run_dir.join("evaluations.csv")).expect("evaluations.csv");
    let header = reader
        .headers()
        .expect("header")
        .iter()
        .map(str::to_string)
        .collect();
    let rows = reader
        .records()
        .map(|r| r.expect("a CSV row").iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// The values of one column of a run's evaluations.csv.
pub fn column(run_dir: &Path, name: &str) -> Vec<String> {
    let (header, rows) = evaluations(run_dir);
    let k = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.into_iter().map(|r| r[k].clone()).collect()
}

/// Writes a small run config for the tests.
pub fn write_config(dir: &Path, name: &str, body: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, body).expect("config file");
    path
}

/// Runs `config` to its end with `local` embedded workers under `run_id`, in `dir/<name>`;
/// fails the test unless the run succeeds. Returns the run directory.
pub fn run_embedded(dir: &Path, name: &str, config: &Path, run_id: &str, local: usize) -> PathBuf {
    let run_dir = dir.join(name);
    let mut master = start_master(
        name,
        config,
        &run_dir,
        run_id,
        local,
        loopback(Some(free_port()), &[]),
        dir,
    );
    let status = master.wait(Duration::from_secs(300));
    assert!(status.success(), "{name}: {}", tail(&master.log_text(), 40));
    run_dir
}

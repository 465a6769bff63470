//! The live status of a run: the dispatcher and the run loop write what they see into a
//! [`StatusBoard`] (workers with their hosts, slots, evaluations, median evaluation time
//! and last message; queue, in-flight and retry counts; generation and best so far), and
//! the master's queryable on `<run>/status` answers any process on the network with a
//! snapshot ([`RunStatus`]). Answering only copies the board under a short lock: a status
//! query never waits on, or changes, the run. `quietwheel-master status` asks and prints.

use crate::dispatch::DispatchStats;
use quietwheel_protocol::{RunStatus, WorkerStatus};
use std::collections::{HashMap, VecDeque};
use std::fmt::Write;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

/// Results per worker kept for its median evaluation time.
const RECENT_RESULTS: usize = 256;

#[derive(Clone, Debug)]
struct WorkerBoard {
    host: String,
    slots: u32,
    evaluations: u64,
    recent_ms: VecDeque<f64>,
    last_seen: Instant,
    outstanding: u32,
}

#[derive(Clone, Debug)]
struct Board {
    run_id: String,
    objective: String,
    started: Instant,
    generation: u32,
    max_generations: u32,
    best: Option<f64>,
    evaluations: u64,
    queued: u64,
    in_flight: u64,
    stats: DispatchStats,
    workers: HashMap<String, WorkerBoard>,
}

/// Shared between the dispatcher, the run loop and the status queryable.
#[derive(Clone, Debug)]
pub struct StatusBoard {
    board: Arc<Mutex<Board>>,
}

impl StatusBoard {
    pub fn new(run_id: &str) -> Self {
        Self {
            board: Arc::new(Mutex::new(Board {
                run_id: run_id.into(),
                objective: String::new(),
                started: Instant::now(),
                generation: 0,
                max_generations: 0,
                best: None,
                evaluations: 0,
                queued: 0,
                in_flight: 0,
                stats: DispatchStats::default(),
                workers: HashMap::new(),
            })),
        }
    }

    fn with<T>(&self, change: impl FnOnce(&mut Board) -> T) -> T {
        // A panic elsewhere while holding the lock leaves a usable board.
        let mut board = self.board.lock().unwrap_or_else(PoisonError::into_inner);
        change(&mut board)
    }

    /// Where the run stands: set by the run loop at each generation.
    pub fn set_progress(
        &self,
        objective: &str,
        generation: u32,
        max_generations: u32,
        best: Option<f64>,
        evaluations: u64,
    ) {
        self.with(|b| {
            b.objective = objective.into();
            b.generation = generation;
            b.max_generations = max_generations;
            b.best = best;
            b.evaluations = evaluations;
        });
    }

    /// A design of the run was evaluated (anywhere).
    pub fn count_evaluation(&self) {
        self.with(|b| b.evaluations += 1);
    }

    /// The dispatcher's queue and counters.
    pub fn set_queue(&self, queued: u64, in_flight: u64, stats: &DispatchStats) {
        self.with(|b| {
            b.queued = queued;
            b.in_flight = in_flight;
            b.stats = stats.clone();
        });
    }

    /// A worker announced itself.
    pub fn worker_joined(&self, worker: &str, host: &str, slots: u32) {
        self.with(|b| {
            let entry = b
                .workers
                .entry(worker.into())
                .or_insert_with(|| WorkerBoard {
                    host: String::new(),
                    slots: 0,
                    evaluations: 0,
                    recent_ms: VecDeque::new(),
                    last_seen: Instant::now(),
                    outstanding: 0,
                });
            entry.host = host.into();
            entry.slots = slots;
            entry.last_seen = Instant::now();
        });
    }

    /// A message came from a worker; it holds `outstanding` jobs now.
    pub fn worker_seen(&self, worker: &str, outstanding: u32) {
        self.with(|b| {
            if let Some(w) = b.workers.get_mut(worker) {
                w.last_seen = Instant::now();
                w.outstanding = outstanding;
            }
        });
    }

    /// The master sent jobs to a worker: it holds `outstanding` now.
    pub fn set_outstanding(&self, worker: &str, outstanding: u32) {
        self.with(|b| {
            if let Some(w) = b.workers.get_mut(worker) {
                w.outstanding = outstanding;
            }
        });
    }

    /// A worker's result was taken.
    pub fn worker_evaluated(&self, worker: &str, evaluation_ms: f64) {
        self.with(|b| {
            if let Some(w) = b.workers.get_mut(worker) {
                w.evaluations += 1;
                if w.recent_ms.len() == RECENT_RESULTS {
                    w.recent_ms.pop_front();
                }
                w.recent_ms.push_back(evaluation_ms);
                w.last_seen = Instant::now();
            }
        });
    }

    /// A worker's token went away.
    pub fn worker_left(&self, worker: &str) {
        self.with(|b| {
            b.workers.remove(worker);
        });
    }

    /// A snapshot for a status query.
    pub fn snapshot(&self) -> RunStatus {
        self.with(|b| {
            let mut workers: Vec<WorkerStatus> = b
                .workers
                .iter()
                .map(|(id, w)| WorkerStatus {
                    worker_id: id.clone(),
                    host: w.host.clone(),
                    slots: w.slots,
                    evaluations: w.evaluations,
                    median_evaluation_ms: median(w.recent_ms.iter().copied()),
                    last_seen_s: w.last_seen.elapsed().as_secs_f64(),
                    outstanding: w.outstanding,
                })
                .collect();
            workers.sort_by(|a, b| a.worker_id.cmp(&b.worker_id));
            RunStatus {
                run_id: b.run_id.clone(),
                objective: b.objective.clone(),
                generation: b.generation,
                max_generations: b.max_generations,
                best: b.best,
                evaluations: b.evaluations,
                queued: b.queued,
                in_flight: b.in_flight,
                requeued_lost_worker: b.stats.requeued_lost_worker,
                requeued_deadline: b.stats.requeued_deadline,
                abandoned: b.stats.abandoned_late,
                dropped_messages: b.stats.malformed + b.stats.duplicates + b.stats.unassigned,
                uptime_s: b.started.elapsed().as_secs_f64(),
                workers,
            }
        })
    }
}

fn median(values: impl Iterator<Item = f64>) -> Option<f64> {
    let mut sorted: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    Some(if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    })
}

/// A status as text for the terminal.
pub fn status_text(status: &RunStatus) -> String {
    let mut text = String::new();
    let generation = if status.max_generations == 0 {
        "sweep (one batch)".to_string()
    } else {
        format!(
            "generation {} of at most {}",
            status.generation, status.max_generations
        )
    };
    let best = status.best.map_or_else(
        || "no feasible design yet".to_string(),
        |b| format!("best {} {b:.6}", status.objective),
    );
    let _ = writeln!(
        text,
        "run {}: {generation}, {best}, {} designs evaluated, up {}",
        status.run_id,
        status.evaluations,
        crate::progress::duration(status.uptime_s)
    );
    let _ = writeln!(
        text,
        "  queue: {} waiting, {} at workers; retries: {} after a lost worker, {} after a deadline; {} given up; {} messages dropped",
        status.queued,
        status.in_flight,
        status.requeued_lost_worker,
        status.requeued_deadline,
        status.abandoned,
        status.dropped_messages
    );
    let _ = writeln!(text, "  {} workers:", status.workers.len());
    let _ = writeln!(
        text,
        "    {:<28} {:<20} {:>5} {:>11} {:>12} {:>9} {:>10}",
        "id", "host", "slots", "evaluations", "median [ms]", "holding", "last seen"
    );
    for w in &status.workers {
        let _ = writeln!(
            text,
            "    {:<28} {:<20} {:>5} {:>11} {:>12} {:>9} {:>8.1} s",
            w.worker_id,
            w.host,
            w.slots,
            w.evaluations,
            w.median_evaluation_ms
                .map_or_else(|| "-".to_string(), |m| format!("{m:.1}")),
            w.outstanding,
            w.last_seen_s
        );
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_board_counts_workers_and_their_median_time() {
        let board = StatusBoard::new("run-1");
        board.set_progress("law_dba", 2, 15, Some(97.25), 40);
        board.worker_joined("w1", "lab-pc-1", 4);
        for ms in [10.0, 30.0, 20.0, 1000.0] {
            board.worker_evaluated("w1", ms);
        }
        board.worker_joined("w2", "lab-pc-2", 2);
        board.worker_seen("w2", 2);
        board.count_evaluation();
        let stats = DispatchStats {
            requeued_deadline: 3,
            malformed: 1,
            duplicates: 2,
            ..DispatchStats::default()
        };
        board.set_queue(5, 6, &stats);
        let status = board.snapshot();
        assert_eq!(status.evaluations, 41);
        assert_eq!((status.queued, status.in_flight), (5, 6));
        assert_eq!(status.requeued_deadline, 3);
        assert_eq!(status.dropped_messages, 3);
        assert_eq!(status.workers.len(), 2);
        assert_eq!(status.workers[0].worker_id, "w1");
        assert_eq!(status.workers[0].evaluations, 4);
        assert_eq!(status.workers[0].median_evaluation_ms, Some(25.0));
        assert_eq!(status.workers[1].median_evaluation_ms, None);
        assert_eq!(status.workers[1].outstanding, 2);
        let text = status_text(&status);
        assert!(text.contains("generation 2 of at most 15"), "{text}");
        assert!(text.contains("lab-pc-1") && text.contains("25.0"), "{text}");
        board.worker_left("w1");
        assert_eq!(board.snapshot().workers.len(), 1);
    }
}

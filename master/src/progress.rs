//! Progress of a long run: on a terminal, a bar over the designs of the current generation
//! with the generation (k of N), designs per second, the best objective so far and the time
//! left; elsewhere (CI, `nohup`, a pipe) a plain log line every `interval` during a
//! generation besides the per-generation log line. `--quiet` draws nothing.

use crate::store::GenerationRecord;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::time::{Duration, Instant};

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgressMode {
    /// A bar on the terminal (stderr).
    Bar,
    /// Log lines at most every `interval`.
    Log { interval: Duration },
    /// Nothing.
    Hidden,
}

impl ProgressMode {
    /// A bar when stderr is a terminal, log lines every 30 s otherwise; nothing when
    /// `quiet`.
    pub fn detect(quiet: bool) -> Self {
        if quiet {
            Self::Hidden
        } else if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            Self::Bar
        } else {
            Self::Log {
                interval: Duration::from_secs(30),
            }
        }
    }
}

/// The progress of one run, fed by the run loop.
pub struct RunProgress {
    mode: ProgressMode,
    bar: Option<ProgressBar>,
    /// The last generation the run may reach (`ga.max_generations`).
    last_generation: u32,
    generation: u32,
    designs: u64,
    done: u64,
    generation_started: Instant,
    last_line: Instant,
    /// Wall time of the finished generations of this process, for the time left.
    generation_seconds: Vec<f64>,
    best: Option<f64>,
    objective: String,
}

impl RunProgress {
    pub fn new(mode: ProgressMode, objective: &str, last_generation: u32) -> Self {
        Self {
            mode,
            bar: None,
            last_generation,
            generation: 0,
            designs: 0,
            done: 0,
            generation_started: Instant::now(),
            last_line: Instant::now(),
            generation_seconds: Vec::new(),
            best: None,
            objective: objective.into(),
        }
    }

    /// A generation begins: `designs` to evaluate (designs already known are not counted).
    pub fn generation_started(&mut self, generation: u32, designs: usize) {
        self.generation = generation;
        self.designs = designs as u64;
        self.done = 0;
        self.generation_started = Instant::now();
        self.last_line = Instant::now();
        if self.mode == ProgressMode::Bar {
            let (prefix, message) = (self.prefix(), self.message());
            let bar = self.bar.get_or_insert_with(|| {
                let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
                bar.set_style(
                    ProgressStyle::with_template(
                        "{prefix} [{bar:28}] {pos}/{len} designs {per_sec} {msg}",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
                );
                bar.enable_steady_tick(Duration::from_millis(500));
                bar
            });
            bar.set_length(self.designs);
            bar.set_position(0);
            bar.reset_eta();
            bar.set_prefix(prefix);
            bar.set_message(message);
        }
    }

    /// One design of the generation is evaluated; `objective` is its objective when it is
    /// feasible and the run minimises it.
    pub fn evaluation_done(&mut self, objective: Option<f64>) {
        self.done += 1;
        if let Some(value) = objective.filter(|v| v.is_finite()) {
            self.best = Some(self.best.map_or(value, |b| b.min(value)));
        }
        match self.mode {
            ProgressMode::Bar => {
                if let Some(bar) = &self.bar {
                    bar.set_position(self.done);
                    bar.set_message(self.message());
                }
            }
            ProgressMode::Log { interval } => {
                if self.last_line.elapsed() >= interval {
                    self.last_line = Instant::now();
                    let rate = self.done as f64
                        / self.generation_started.elapsed().as_secs_f64().max(1e-9);
                    tracing::info!(
                        "{}: {}/{} designs, {rate:.2} designs/s, {}",
                        self.prefix(),
                        self.done,
                        self.designs,
                        self.message()
                    );
                }
            }
            ProgressMode::Hidden => {}
        }
    }

    /// A generation is scored.
    pub fn generation_done(&mut self, record: &GenerationRecord) {
        self.generation_seconds.push(record.wall_s);
        if record.best_objective.is_some() {
            self.best = record.best_objective;
        }
        // The bar stands for the per-generation log line: one line above it instead.
        if let Some(bar) = &self.bar {
            bar.println(format!(
                "{}: {} feasible of {}, {}, {:.1} s",
                self.prefix(),
                record.feasible,
                record.feasible + record.infeasible + record.errors,
                self.best.map_or_else(
                    || "no feasible design yet".to_string(),
                    |b| format!("best {} {b:.4}", self.objective)
                ),
                record.wall_s
            ));
        }
    }

    /// The run is over: the bar is cleared.
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }

    fn prefix(&self) -> String {
        if self.last_generation == 0 {
            "sweep".into()
        } else {
            format!("generation {}/{}", self.generation, self.last_generation)
        }
    }

    /// Best so far and the time left: this generation's at its rate so far, and the
    /// remaining generations' at the mean of the finished ones (at most: the stall test
    /// may end the run earlier).
    fn message(&self) -> String {
        let best = self.best.map_or_else(
            || "no feasible design yet".to_string(),
            |b| format!("best {} {b:.4}", self.objective),
        );
        let elapsed = self.generation_started.elapsed().as_secs_f64();
        let this = if self.done > 0 {
            elapsed / self.done as f64 * (self.designs - self.done.min(self.designs)) as f64
        } else {
            f64::NAN
        };
        let remaining = self.last_generation.saturating_sub(self.generation) as f64;
        let per_generation = if self.generation_seconds.is_empty() {
            elapsed + this
        } else {
            self.generation_seconds.iter().sum::<f64>() / self.generation_seconds.len() as f64
        };
        let left = this + remaining * per_generation;
        if left.is_finite() {
            format!("{best}, at most {} left", duration(left))
        } else {
            best
        }
    }
}

impl Drop for RunProgress {
    fn drop(&mut self) {
        self.finish();
    }
}

/// Progress over a known number of steps of one command (the track command's table and
/// bands): a bar with the step's name and the time left on a terminal, a log line per
/// `interval` elsewhere.
pub struct StepProgress {
    mode: ProgressMode,
    bar: Option<ProgressBar>,
    what: String,
    steps: u64,
    done: u64,
    started: Instant,
    last_line: Instant,
}

impl StepProgress {
    pub fn new(mode: ProgressMode, what: &str, steps: usize) -> Self {
        let bar = (mode == ProgressMode::Bar).then(|| {
            let bar =
                ProgressBar::with_draw_target(Some(steps as u64), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template("{prefix} [{bar:28}] {pos}/{len} {msg} ({eta} left)")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            bar.set_prefix(what.to_string());
            bar.enable_steady_tick(Duration::from_millis(500));
            bar
        });
        Self {
            mode,
            bar,
            what: what.into(),
            steps: steps as u64,
            done: 0,
            started: Instant::now(),
            last_line: Instant::now(),
        }
    }

    /// The next step begins: `name` says what it is.
    pub fn step(&mut self, name: &str) {
        match self.mode {
            ProgressMode::Bar => {
                if let Some(bar) = &self.bar {
                    bar.set_position(self.done);
                    bar.set_message(name.to_string());
                }
            }
            ProgressMode::Log { interval } => {
                if self.done == 0 || self.last_line.elapsed() >= interval {
                    self.last_line = Instant::now();
                    tracing::info!(
                        "{}: step {} of {} ({name}), {} so far",
                        self.what,
                        self.done + 1,
                        self.steps,
                        duration(self.started.elapsed().as_secs_f64())
                    );
                }
            }
            ProgressMode::Hidden => {}
        }
        self.done += 1;
    }
}

impl Drop for StepProgress {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// "1 h 05 min", "12 min 30 s", "42 s".
pub fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{} h {:02} min", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        format!("{s} s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_left_counts_this_and_the_remaining_generations() {
        let mut progress = RunProgress::new(ProgressMode::Hidden, "law_dba", 10);
        progress.generation_started(0, 20);
        assert!(progress.message().starts_with("no feasible design yet"));
        progress.evaluation_done(Some(98.0));
        progress.evaluation_done(None);
        progress.evaluation_done(Some(97.0));
        assert_eq!(progress.best, Some(97.0));
        assert_eq!(progress.done, 3);
        progress.generation_seconds = vec![60.0, 60.0];
        progress.generation = 8;
        progress.best = Some(96.5);
        assert_eq!(progress.prefix(), "generation 8/10");
        // Nothing evaluated in this generation yet: no estimate at all.
        progress.done = 0;
        let message = progress.message();
        assert_eq!(message, "best law_dba 96.5000");
        // 10 of 20 designs in 30 s: 30 s more for this generation, then the 2 remaining
        // generations at the 60 s mean of the finished ones.
        progress.done = 10;
        progress.generation_started = Instant::now() - Duration::from_secs(30);
        // (150 s; a stalled test thread only adds to it.)
        let message = progress.message();
        assert!(
            message.starts_with("best law_dba 96.5000, at most 2 min 3")
                && message.ends_with(" s left"),
            "{message}"
        );
        assert_eq!(duration(3725.0), "1 h 02 min");
        assert_eq!(duration(750.0), "12 min 30 s");
        assert_eq!(duration(42.4), "42 s");
    }
}

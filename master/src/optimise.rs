//! One optimisation run: the generational loop that joins the GA engines ([`crate::ga`],
//! single objective; [`crate::nsga2`], several), the dispatcher ([`crate::dispatch`]) and
//! the run store ([`crate::store`]).
//!
//! Per generation: designs already evaluated in this run (elites, parents, repeats,
//! results recorded before a restart) are taken from the run's evaluation cache, the others
//! become jobs; the generation is scored in job-index order; for the GA the best design and
//! the stall test are updated, for NSGA-II the parents and offspring are merged, the
//! survivors become the parents and the first front is recorded; the next population is
//! bred from the generation's own random stream; a checkpoint is written. A resumed run therefore repeats exactly what an
//! uninterrupted run does.

use crate::config::{Algorithm, ConfigError, RunConfig, Sense, read_initial_population};
use crate::dispatch::{Completed, Dispatcher};
use crate::ga::{self, GaSettings, Score};
use crate::nsga2::{self, Nsga2Settings, Standing};
use crate::progress::{ProgressMode, RunProgress};
use crate::rng::generation_rng;
use crate::store::{
    BestDesign, Checkpoint, EvaluationRecord, FrontDesign, GenerationRecord, RunMeta, RunStore,
    StopReason, unix_now,
};
use anyhow::{Result, bail};
use quietwheel_core::FieldError;
use quietwheel_core::{GenomeSchema, Outcome};
use quietwheel_protocol::{ConfigHash, Job};
use std::collections::{HashMap, HashSet};
use std::path::Path;
use std::time::Instant;
use tracing::{info, warn};

const CHECKPOINT_FORMAT: u32 = 1;

/// A run being optimised.
pub struct Optimisation {
    config: RunConfig,
    schema: GenomeSchema,
    settings: GaSettings,
    nsga2: Nsga2Settings,
    /// NSGA-II's objectives: position among the problem's and sense.
    selected: Vec<(usize, Sense)>,
    objective: usize,
    objective_names: Vec<String>,
    hash: ConfigHash,
    store: RunStore,
    /// Every design evaluated in this run, by design key: its outcome and the generation
    /// that first asked for it.
    cache: HashMap<Vec<u64>, (Outcome, u32)>,
    checkpoint: Checkpoint,
    /// Progress shown while the run goes (none by default).
    progress: Option<RunProgress>,
}

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct Summary {
    pub run_id: String,
    pub generations: u32,
    pub evaluations: usize,
    pub best: Option<BestDesign>,
    pub stopped: Option<StopReason>,
    /// NSGA-II: the first front, sorted by the primary objective (empty for the
    /// single-objective engine).
    pub front: Vec<FrontDesign>,
    /// NSGA-II: the run's objectives, by name, and the one the front is sorted by.
    pub objectives: Vec<String>,
    pub sorted_by: String,
    pub gene_names: Vec<String>,
}

impl Optimisation {
    /// Creates the run directory and the first population.
    pub fn create(config: RunConfig, dir: &Path, run_id: &str) -> Result<Self> {
        let evaluation = config.evaluation();
        let schema = evaluation.genes.clone();
        let hash = ConfigHash::of(&evaluation);
        let given = match &config.ga.initial_population {
            Some(path) => read_initial_population(path, &schema)?,
            None => Vec::new(),
        };
        if given.len() > config.ga.population {
            return Err(ConfigError::Field(FieldError::new(
                "ga.initial_population",
                format!(
                    "{} genomes for a population of {}",
                    given.len(),
                    config.ga.population
                ),
            ))
            .into());
        }
        let meta = RunMeta {
            run_id: run_id.to_string(),
            config_hash: hash.to_hex(),
            objective: config.run.objective.clone(),
            objective_names: evaluation.objective_names(),
            gene_names: schema.genes.iter().map(|g| g.name.clone()).collect(),
            created_unix_s: unix_now(),
            software: env!("CARGO_PKG_VERSION").into(),
        };
        let store = RunStore::create(dir, &config, meta)?;
        let mut rng = generation_rng(config.run.seed, 0);
        let population = ga::initial_population(&schema, config.ga.population, &given, &mut rng);
        let checkpoint = Checkpoint {
            format: CHECKPOINT_FORMAT,
            run_id: run_id.to_string(),
            config_hash: hash.to_hex(),
            seed: config.run.seed,
            generation: 0,
            population,
            history: Vec::new(),
            best: None,
            stopped: None,
            parents: Vec::new(),
            log: None,
        };
        store.save_checkpoint(&checkpoint)?;
        Ok(Self::assemble(config, store, checkpoint, HashMap::new()))
    }

    /// Opens a run directory to continue it.
    pub fn resume(dir: &Path) -> Result<Self> {
        let (mut store, config) = RunStore::open(dir)?;
        let evaluation = config.evaluation();
        if ConfigHash::of(&evaluation).to_hex() != store.meta().config_hash {
            bail!("run.toml no longer matches the run's config hash; it must not be edited");
        }
        let checkpoint = store.load_checkpoint()?;
        if checkpoint.format != CHECKPOINT_FORMAT {
            bail!(
                "checkpoint format {} is not supported (expected {CHECKPOINT_FORMAT})",
                checkpoint.format
            );
        }
        let schema = evaluation.genes.clone();
        let records = store.load_evaluations(checkpoint.log.as_ref())?;
        check_checkpoint(&checkpoint, &config, &records)
            .map_err(|e| anyhow::anyhow!("checkpoint.json does not fit this run: {e}"))?;
        store.trim_fronts(checkpoint.history.len() as u32)?;
        let mut cache = HashMap::new();
        for record in records {
            let genome: Vec<f64> = record.genome.iter().map(|g| g.unwrap_or(0.0)).collect();
            let mut key = schema.design_key(&genome);
            // Inactive genes were written blank: restore their marker.
            for (k, g) in key.iter_mut().zip(&record.genome) {
                if g.is_none() {
                    *k = u64::MAX;
                }
            }
            cache.insert(key, (record.outcome, record.generation));
        }
        info!(
            run = %checkpoint.run_id,
            generation = checkpoint.generation,
            known = cache.len(),
            "resuming"
        );
        Ok(Self::assemble(config, store, checkpoint, cache))
    }

    fn assemble(
        config: RunConfig,
        store: RunStore,
        checkpoint: Checkpoint,
        cache: HashMap<Vec<u64>, (Outcome, u32)>,
    ) -> Self {
        let evaluation = config.evaluation();
        Self {
            schema: evaluation.genes.clone(),
            settings: config.ga_settings(),
            nsga2: config.nsga2_settings(),
            selected: config.selected_objectives(),
            objective: config.objective_index(),
            objective_names: evaluation.objective_names(),
            hash: ConfigHash::of(&evaluation),
            config,
            store,
            cache,
            checkpoint,
            progress: None,
        }
    }

    pub fn run_id(&self) -> &str {
        &self.checkpoint.run_id
    }

    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    pub fn is_finished(&self) -> bool {
        self.checkpoint.stopped.is_some()
    }

    pub fn summary(&self) -> Summary {
        Summary {
            run_id: self.checkpoint.run_id.clone(),
            generations: self.checkpoint.history.len() as u32,
            evaluations: self.cache.len(),
            best: self.checkpoint.best.clone(),
            stopped: self.checkpoint.stopped.clone(),
            front: self.front(),
            objectives: self
                .config
                .run
                .objectives
                .iter()
                .map(|o| o.name.clone())
                .collect(),
            sorted_by: self.config.run.objective.clone(),
            gene_names: self.schema.genes.iter().map(|g| g.name.clone()).collect(),
        }
    }

    /// Shows progress as `mode` while the run goes.
    pub fn show_progress(&mut self, mode: ProgressMode) {
        self.progress = Some(RunProgress::new(
            mode,
            &self.config.run.objective,
            self.config.ga.max_generations,
        ));
    }

    /// Runs generations until a stop criterion holds.
    pub async fn run(&mut self, dispatcher: &mut Dispatcher) -> Result<Summary> {
        let hash = dispatcher.publish_config(&self.config.evaluation());
        if hash != self.hash {
            bail!("the dispatcher named the config differently");
        }
        while self.checkpoint.stopped.is_none() {
            self.step(dispatcher).await?;
        }
        if let Some(progress) = &mut self.progress {
            progress.finish();
        }
        Ok(self.summary())
    }

    async fn step(&mut self, dispatcher: &mut Dispatcher) -> Result<()> {
        let started = Instant::now();
        let generation = self.checkpoint.generation;
        let population = self.checkpoint.population.clone();
        let keys: Vec<Vec<u64>> = population
            .iter()
            .map(|g| self.schema.design_key(g))
            .collect();

        let mut jobs = Vec::new();
        let mut queued = HashSet::new();
        for (index, (genome, key)) in population.iter().zip(&keys).enumerate() {
            if self.cache.contains_key(key) || !queued.insert(key.clone()) {
                continue;
            }
            jobs.push(Job {
                run_id: self.checkpoint.run_id.clone(),
                job_id: (u64::from(generation) << 32) | index as u64,
                generation,
                index: index as u32,
                config_hash: self.hash,
                genome: genome.clone(),
            });
        }

        if let Some(progress) = &mut self.progress {
            progress.generation_started(generation, jobs.len());
        }
        dispatcher.status_board().set_progress(
            &self.config.run.objective,
            generation,
            self.config.ga.max_generations,
            self.checkpoint.best.as_ref().map(|b| b.objective),
            self.cache.len() as u64,
        );
        // The single-objective engine minimises one objective: its best so far is shown
        // live (NSGA-II's progress shows the best of each scored generation only).
        let live_objective = (self.config.ga.algorithm == Algorithm::Ga).then_some(self.objective);
        let (store, cache, schema, names, progress) = (
            &mut self.store,
            &mut self.cache,
            &self.schema,
            &self.objective_names,
            &mut self.progress,
        );
        let mut store_error = None;
        dispatcher
            .evaluate(jobs, |done: &Completed| {
                let outcome = check_objective_count(done.outcome.clone(), names.len());
                let record = EvaluationRecord {
                    generation: done.job.generation,
                    index: done.job.index,
                    job_id: done.job.job_id,
                    genome: schema.canonical(&done.job.genome),
                    outcome: outcome.clone(),
                    worker: done.worker_id.clone(),
                    evaluation_ms: done.timings.evaluation_us as f64 / 1000.0,
                    queued_ms: done.timings.queued_us as f64 / 1000.0,
                    attempts: done.attempts,
                    completed_unix_s: unix_now(),
                };
                if let Err(e) = store.append_evaluation(&record)
                    && store_error.is_none()
                {
                    store_error = Some(e);
                }
                if let Some(progress) = progress.as_mut() {
                    let value = match (&outcome, live_objective) {
                        (Outcome::Feasible { objectives, .. }, Some(k)) => {
                            objectives.get(k).copied()
                        }
                        _ => None,
                    };
                    progress.evaluation_done(value);
                }
                cache.insert(
                    schema.design_key(&done.job.genome),
                    (outcome, done.job.generation),
                );
            })
            .await?;
        if let Some(e) = store_error {
            return Err(e.context("recording an evaluation failed"));
        }

        // Score in index order. Designs first asked for by this generation count as
        // evaluated by it, also when a resumed run found them recorded already.
        let known: Vec<&(Outcome, u32)> = keys
            .iter()
            .map(|k| self.cache.get(k).expect("every design was evaluated"))
            .collect();
        let evaluated = keys
            .iter()
            .zip(&known)
            .filter(|(_, (_, first))| *first == generation)
            .map(|(k, _)| k)
            .collect::<HashSet<_>>()
            .len();
        let outcomes: Vec<Outcome> = known.iter().map(|(o, _)| o.clone()).collect();
        let feasible = outcomes.iter().filter(|o| o.is_feasible()).count();
        let errors = outcomes
            .iter()
            .filter(|o| matches!(o, Outcome::Error { .. }))
            .count();
        let mut record = GenerationRecord {
            generation,
            best_objective: None,
            generation_best: None,
            mean_objective: None,
            feasible,
            infeasible: population.len() - feasible - errors,
            errors,
            evaluated,
            reused: population.len() - evaluated,
            restarted: false,
            stall_change: None,
            wall_s: 0.0,
            front_size: None,
        };
        match self.config.ga.algorithm {
            Algorithm::Ga => self.select_ga(&population, &outcomes, &mut record),
            Algorithm::Nsga2 => self.select_nsga2(&population, &outcomes, &mut record)?,
        }
        record.wall_s = started.elapsed().as_secs_f64();
        self.checkpoint.history.push(record);
        self.store.save_checkpoint(&self.checkpoint)?;
        let done = self.checkpoint.history.last().expect("just pushed");
        if let Some(progress) = &mut self.progress {
            progress.generation_done(done);
        }
        info!(
            generation,
            best = ?done.best_objective,
            front = ?done.front_size,
            feasible,
            evaluated,
            seconds = format!("{:.3}", done.wall_s),
            "generation done"
        );
        Ok(())
    }

    /// The single-objective engine: best design, stall test, next population.
    fn select_ga(
        &mut self,
        population: &[Vec<f64>],
        outcomes: &[Outcome],
        record: &mut GenerationRecord,
    ) {
        let generation = record.generation;
        let scores: Vec<Score> = outcomes
            .iter()
            .map(|o| match o {
                Outcome::Feasible { objectives, .. } => Some(objectives[self.objective]),
                _ => None,
            })
            .collect();
        let ranked = ga::ranked_feasible(&scores);
        let feasible = ranked.len();
        record.generation_best = ranked.first().map(|&i| scores[i].unwrap());
        record.mean_objective = (feasible > 0)
            .then(|| ranked.iter().map(|&i| scores[i].unwrap()).sum::<f64>() / feasible as f64);
        if let Some(&i) = ranked.first() {
            let value = scores[i].unwrap();
            let improves = self
                .checkpoint
                .best
                .as_ref()
                .is_none_or(|b| value < b.objective);
            if improves
                && let Outcome::Feasible {
                    objectives,
                    diagnostics,
                } = &outcomes[i]
            {
                self.checkpoint.best = Some(BestDesign {
                    generation,
                    genome: population[i].clone(),
                    objective: value,
                    objectives: self.named(objectives),
                    // JSON cannot hold NaN or infinity; the full record is in the log.
                    diagnostics: diagnostics
                        .iter()
                        .filter(|(_, v)| v.is_finite())
                        .cloned()
                        .collect(),
                });
            }
        }
        let best_objective = self.checkpoint.best.as_ref().map(|b| b.objective);
        record.best_objective = best_objective;
        let mut best_series: Vec<Option<f64>> = self
            .checkpoint
            .history
            .iter()
            .map(|h| h.best_objective)
            .collect();
        best_series.push(best_objective);
        let window = self.settings.stall_generations as usize;
        record.stall_change = (best_series.len() > window)
            .then(|| {
                let now = best_series[best_series.len() - 1]?;
                let then = best_series[best_series.len() - 1 - window]?;
                Some((then - now).abs() / now.abs().max(1.0))
            })
            .flatten();

        let stopped = if generation >= self.settings.max_generations {
            Some(StopReason::MaxGenerations)
        } else if ga::stalled(
            &best_series,
            self.settings.stall_generations,
            self.settings.function_tolerance,
        ) {
            Some(StopReason::Stall)
        } else {
            None
        };
        if stopped.is_none() {
            let mut rng = generation_rng(self.checkpoint.seed, generation + 1);
            let breeding = ga::next_generation(
                &self.schema,
                &self.settings,
                population,
                &scores,
                generation + 1,
                &mut rng,
            );
            if breeding.restarted {
                warn!(
                    generation,
                    "no feasible design in this generation: the next population is drawn uniformly again"
                );
            }
            record.restarted = breeding.restarted;
            self.checkpoint.population = breeding.population;
            self.checkpoint.generation = generation + 1;
        }
        self.checkpoint.stopped = stopped;
    }

    /// NSGA-II: survival of parents and offspring, the first front recorded, the next
    /// offspring bred. The run stops after `max_generations`.
    fn select_nsga2(
        &mut self,
        population: &[Vec<f64>],
        outcomes: &[Outcome],
        record: &mut GenerationRecord,
    ) -> Result<()> {
        let generation = record.generation;
        let parents = std::mem::take(&mut self.checkpoint.parents);
        let mut merged: Vec<Vec<f64>> = parents;
        let mut merged_outcomes: Vec<Outcome> =
            merged.iter().map(|g| self.known(g).0.clone()).collect();
        merged.extend(population.iter().cloned());
        merged_outcomes.extend(outcomes.iter().cloned());
        let standings: Vec<Standing> = merged_outcomes
            .iter()
            .map(|o| standing(o, &self.selected))
            .collect();
        let keys: Vec<Vec<u64>> = merged.iter().map(|g| self.schema.design_key(g)).collect();
        let (kept, ranking) = nsga2::distinct_survivors(&standings, &keys, self.nsga2.population);
        let survivors: Vec<Vec<f64>> = kept.iter().map(|&i| merged[i].clone()).collect();
        self.checkpoint.parents = survivors.clone();
        let front = self.front();
        record.front_size = Some(front.len());
        self.store.record_front(generation, &front)?;
        let stopped =
            (generation >= self.nsga2.max_generations).then_some(StopReason::MaxGenerations);
        if stopped.is_none() {
            let mut rng = generation_rng(self.checkpoint.seed, generation + 1);
            self.checkpoint.population = nsga2::offspring(
                &self.schema,
                &self.nsga2,
                &survivors,
                &ranking,
                self.nsga2.population,
                &mut rng,
            );
            self.checkpoint.generation = generation + 1;
        }
        self.checkpoint.stopped = stopped;
        Ok(())
    }

    /// Objective values with their names.
    fn named(&self, objectives: &[f64]) -> Vec<(String, f64)> {
        self.objective_names
            .iter()
            .cloned()
            .zip(objectives.iter().copied())
            .collect()
    }

    /// A design's recorded outcome and the generation that first evaluated it.
    fn known(&self, genome: &[f64]) -> &(Outcome, u32) {
        self.cache
            .get(&self.schema.design_key(genome))
            .expect("a parent was evaluated")
    }

    /// NSGA-II: the feasible non-dominated designs among the parents, sorted by the
    /// primary objective (`run.objective`).
    pub fn front(&self) -> Vec<FrontDesign> {
        let parents = &self.checkpoint.parents;
        let standings: Vec<Standing> = parents
            .iter()
            .map(|g| standing(&self.known(g).0, &self.selected))
            .collect();
        let Some(first) = nsga2::non_dominated_fronts(&standings).into_iter().next() else {
            return Vec::new();
        };
        let mut seen = HashSet::new();
        let mut front: Vec<FrontDesign> = first
            .into_iter()
            // Feasible by the selection's standard (finite selected objectives), once each.
            .filter(|&i| standings[i].objectives().is_some())
            .filter(|&i| seen.insert(self.schema.design_key(&parents[i])))
            .filter_map(|i| match self.known(&parents[i]) {
                (Outcome::Feasible { objectives, .. }, found) => Some(FrontDesign {
                    generation: *found,
                    genome: parents[i].clone(),
                    objectives: self.named(objectives),
                }),
                _ => None,
            })
            .collect();
        let k = self.objective;
        front.sort_by(|a, b| {
            a.objectives[k]
                .1
                .total_cmp(&b.objectives[k].1)
                .then_with(|| {
                    a.genome
                        .iter()
                        .map(|x| x.to_bits())
                        .cmp(b.genome.iter().map(|x| x.to_bits()))
                })
        });
        front
    }
}

/// What NSGA-II's selection knows of an outcome: the selected objectives (maximised ones
/// negated), or the overall constraint violation (minus the margin; infinite for an error
/// or a feasible design with a non-finite objective).
pub fn standing(outcome: &Outcome, selected: &[(usize, Sense)]) -> Standing {
    match outcome {
        Outcome::Feasible { objectives, .. } => {
            let values: Vec<f64> = selected
                .iter()
                .map(|&(i, sense)| match sense {
                    Sense::Minimise => objectives[i],
                    Sense::Maximise => -objectives[i],
                })
                .collect();
            if values.iter().all(|v| v.is_finite()) {
                Standing::Feasible(values)
            } else {
                Standing::Infeasible(f64::INFINITY)
            }
        }
        Outcome::Infeasible { margin, .. } => Standing::Infeasible(if margin.is_nan() {
            f64::INFINITY
        } else {
            (-margin).max(0.0)
        }),
        Outcome::Error { .. } => Standing::Infeasible(f64::INFINITY),
    }
}

/// A feasible outcome must carry one value per objective name.
fn check_objective_count(outcome: Outcome, expected: usize) -> Outcome {
    match &outcome {
        Outcome::Feasible { objectives, .. } if objectives.len() != expected => {
            Outcome::error(format!(
                "{} objective values where the problem defines {expected}",
                objectives.len()
            ))
        }
        _ => outcome,
    }
}

/// Checks a checkpoint against the run's config and its evaluation log: the seed, the
/// population (size, genome lengths, genes within their bounds, integer genes whole), the
/// history (one record per scored generation, in order, the best-so-far never rising) and
/// the best design (the history's best, and a feasible row of the log with that genome
/// and objective value).
pub fn check_checkpoint(
    checkpoint: &Checkpoint,
    config: &RunConfig,
    records: &[EvaluationRecord],
) -> Result<()> {
    let genes = &config.genes;
    if checkpoint.seed != config.run.seed {
        bail!(
            "seed {} differs from run.toml's {}",
            checkpoint.seed,
            config.run.seed
        );
    }
    if checkpoint.population.len() != config.ga.population {
        bail!(
            "a population of {} for ga.population = {}",
            checkpoint.population.len(),
            config.ga.population
        );
    }
    for (i, genome) in checkpoint.population.iter().enumerate() {
        if genome.len() != genes.len() {
            bail!(
                "individual {i} has {} genes, the run has {}",
                genome.len(),
                genes.len()
            );
        }
        for (gene, &value) in genes.iter().zip(genome) {
            let whole = !gene.integer || value.fract() == 0.0;
            if !(value >= gene.lower && value <= gene.upper && whole) {
                bail!(
                    "individual {i}: gene {} = {value} outside its bounds [{}, {}]{}",
                    gene.name,
                    gene.lower,
                    gene.upper,
                    if gene.integer { " or not whole" } else { "" }
                );
            }
        }
    }
    let scored = checkpoint.history.len();
    let parents = match config.ga.algorithm {
        Algorithm::Ga => 0,
        Algorithm::Nsga2 if scored == 0 => 0,
        Algorithm::Nsga2 => config.ga.population,
    };
    if checkpoint.parents.len() != parents {
        bail!(
            "{} parents after {scored} scored generations, expected {parents}",
            checkpoint.parents.len()
        );
    }
    for (i, genome) in checkpoint.parents.iter().enumerate() {
        let evaluated = records.iter().any(|r| {
            r.genome.len() == genome.len()
                && r.genome
                    .iter()
                    .zip(genome)
                    .all(|(g, p)| g.is_none_or(|g| g.to_bits() == p.to_bits()))
        });
        if !evaluated {
            bail!("parent {i} is not among the logged evaluations");
        }
    }
    let expected = checkpoint.generation as usize + usize::from(checkpoint.stopped.is_some());
    if scored != expected {
        bail!(
            "generation {} with {scored} scored generations in its history",
            checkpoint.generation
        );
    }
    let mut best_so_far: Option<f64> = None;
    for (g, record) in checkpoint.history.iter().enumerate() {
        if record.generation as usize != g {
            bail!("history entry {g} is for generation {}", record.generation);
        }
        if let (Some(before), Some(now)) = (best_so_far, record.best_objective)
            && now > before
        {
            bail!("the best objective rises from {before} to {now} in generation {g}");
        }
        if record.best_objective.is_none() && best_so_far.is_some() {
            bail!("generation {g} lost the best objective");
        }
        best_so_far = record.best_objective;
    }
    let objective = config.objective_index();
    match (&checkpoint.best, best_so_far) {
        (None, None) => Ok(()),
        (Some(best), Some(value)) if best.objective.to_bits() == value.to_bits() => {
            let logged = records.iter().any(|r| {
                r.generation == best.generation
                    && r.genome
                        .iter()
                        .zip(&best.genome)
                        .all(|(g, b)| g.is_none_or(|g| g.to_bits() == b.to_bits()))
                    && matches!(&r.outcome, Outcome::Feasible { objectives, .. }
                        if objectives.get(objective).is_some_and(|v| v.to_bits() == value.to_bits()))
            });
            if logged {
                Ok(())
            } else {
                bail!(
                    "its best design (objective {value}, generation {}) is not among the logged evaluations",
                    best.generation
                )
            }
        }
        (best, value) => bail!(
            "its best design ({:?}) is not the history's best objective ({value:?})",
            best.as_ref().map(|b| b.objective)
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcomes_stand_by_objectives_or_violation() {
        let selected = [(1, Sense::Minimise), (0, Sense::Maximise)];
        let feasible = |objectives: Vec<f64>| Outcome::Feasible {
            objectives,
            diagnostics: vec![],
        };
        assert_eq!(
            standing(&feasible(vec![2.0, 5.0, 9.0]), &selected),
            Standing::Feasible(vec![5.0, -2.0])
        );
        // A non-finite selected objective cannot be ranked: an infinite violation.
        assert_eq!(
            standing(&feasible(vec![f64::NAN, 5.0]), &selected),
            Standing::Infeasible(f64::INFINITY)
        );
        let infeasible = |margin: f64| Outcome::Infeasible {
            reason: "check".into(),
            margin,
            diagnostics: vec![],
        };
        assert_eq!(
            standing(&infeasible(-0.25), &selected),
            Standing::Infeasible(0.25)
        );
        assert_eq!(
            standing(&infeasible(0.0), &selected),
            Standing::Infeasible(0.0)
        );
        assert_eq!(
            standing(&infeasible(f64::NAN), &selected),
            Standing::Infeasible(f64::INFINITY)
        );
        assert_eq!(
            standing(&Outcome::error("failed"), &selected),
            Standing::Infeasible(f64::INFINITY)
        );
    }

    #[test]
    fn initial_population_file_seeds_the_first_generation() {
        let dir = std::env::temp_dir().join(format!("qw-optimise-init-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let seeds = dir.join("seeds.csv");
        std::fs::write(&seeds, "x4,x3,x2,x1\n0.25,0.5,0.75,1\n-1,-2,-3,-4\n").unwrap();
        let mut config = crate::config::tests::rastrigin();
        config.ga.initial_population = Some(seeds);
        let run = Optimisation::create(config.clone(), &dir.join("run"), "seeded").unwrap();
        let population = &run.checkpoint.population;
        assert_eq!(population.len(), config.ga.population);
        assert_eq!(population[0], vec![1.0, 0.75, 0.5, 0.25]);
        assert_eq!(population[1], vec![-4.0, -3.0, -2.0, -1.0]);
        assert!(population[2..].iter().all(|g| run.schema.check(g).is_ok()));
        // A resumed run continues from the same state.
        let resumed = Optimisation::resume(&dir.join("run")).unwrap();
        let sealed = resumed.checkpoint.log.clone();
        assert!(sealed.is_some(), "the checkpoint records the log");
        assert_eq!(
            Checkpoint {
                log: None,
                ..resumed.checkpoint
            },
            run.checkpoint
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

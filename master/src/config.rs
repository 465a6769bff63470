//! The run config (TOML): what to optimise and how. Defaults follow the thesis (3.3:
//! population 50, elite 5 %, crossover fraction 0.8, stall 1e-6 over 50 generations, 300
//! generations) for the single-objective engine, and Deb et al. (2002) for NSGA-II
//! (`[ga] algorithm = "nsga2"` with `[run] objectives`). Every error names the field and
//! the allowed values.

use crate::ga::{GaSettings, default_elite_count};
use crate::nsga2::Nsga2Settings;
use quietwheel_core::FieldError;
use quietwheel_core::{EvaluationConfig, GeneSpec, GenomeSchema, Problem};
use quietwheel_protocol::messages::{MAX_GENES, is_valid_id};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The embedded default: what `quietwheel-master optimise` runs with no config file.
pub const DEFAULT_CONFIG: &str = include_str!("../../configs/default.toml");

/// A config problem, with the field it concerns.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error(transparent)]
    Field(#[from] FieldError),
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

fn field_error(field: &str, message: impl Into<String>) -> ConfigError {
    ConfigError::Field(FieldError::new(field, message))
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Name of the study; the run id starts with it.
    #[serde(default = "default_name")]
    pub name: String,
    /// Seed of the genetic algorithm's random numbers.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The objective value minimised, one of the problem's objectives. With NSGA-II it is
    /// optional (default: the first of `objectives`) and names the objective that the
    /// summary sorts the front by.
    #[serde(default)]
    pub objective: String,
    /// NSGA-II only: the objectives of the multi-objective run, each minimised or
    /// maximised.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub objectives: Vec<ObjectiveSpec>,
}

/// One objective of a multi-objective run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// One of the problem's objectives.
    pub name: String,
    #[serde(default)]
    pub sense: Sense,
}

/// Whether an objective is minimised or maximised.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sense {
    #[default]
    Minimise,
    Maximise,
}

/// The optimiser of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// The single-objective genetic algorithm of the thesis (MATLAB `ga`).
    #[default]
    Ga,
    /// NSGA-II, several objectives (Deb et al. 2002).
    Nsga2,
}

impl Algorithm {
    fn is_ga(&self) -> bool {
        *self == Algorithm::Ga
    }
}

/// NSGA-II's variation operators (`[ga.nsga2]`); defaults of Deb et al. (2002).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Nsga2Section {
    /// Probability that a pair of parents is crossed.
    #[serde(default = "default_crossover_probability")]
    pub crossover_probability: f64,
    /// Distribution index of simulated binary crossover.
    #[serde(default = "twenty")]
    pub crossover_eta: f64,
    /// Probability that one gene is mutated (default 1 / number of genes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mutation_probability: Option<f64>,
    /// Distribution index of polynomial mutation.
    #[serde(default = "twenty")]
    pub mutation_eta: f64,
}

fn default_crossover_probability() -> f64 {
    0.9
}
fn twenty() -> f64 {
    20.0
}

impl Default for Nsga2Section {
    fn default() -> Self {
        Self {
            crossover_probability: default_crossover_probability(),
            crossover_eta: twenty(),
            mutation_probability: None,
            mutation_eta: twenty(),
        }
    }
}

fn default_name() -> String {
    "run".into()
}

fn default_seed() -> u64 {
    1
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaSection {
    /// `"ga"` (single objective, the thesis's) or `"nsga2"` (several objectives).
    #[serde(default, skip_serializing_if = "Algorithm::is_ga")]
    pub algorithm: Algorithm,
    #[serde(default = "default_population")]
    pub population: usize,
    /// Default ceil(0.05 population).
    #[serde(default)]
    pub elite_count: Option<usize>,
    #[serde(default = "default_crossover_fraction")]
    pub crossover_fraction: f64,
    /// Generations bred after the initial one; 0 evaluates the initial population only
    /// (a sweep, such as a response surface).
    #[serde(default = "default_max_generations")]
    pub max_generations: u32,
    #[serde(default = "default_stall_generations")]
    pub stall_generations: u32,
    #[serde(default = "default_function_tolerance")]
    pub function_tolerance: f64,
    #[serde(default = "one")]
    pub mutation_scale: f64,
    #[serde(default = "one")]
    pub mutation_shrink: f64,
    /// CSV file of initial genomes (a header row of gene names, one genome per row);
    /// relative paths are relative to the config file. Missing rows are drawn uniformly.
    #[serde(default)]
    pub initial_population: Option<PathBuf>,
    /// NSGA-II's operators; used only with `algorithm = "nsga2"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nsga2: Option<Nsga2Section>,
}

fn default_population() -> usize {
    50
}
fn default_crossover_fraction() -> f64 {
    0.8
}
fn default_max_generations() -> u32 {
    300
}
fn default_stall_generations() -> u32 {
    50
}
fn default_function_tolerance() -> f64 {
    1e-6
}
fn one() -> f64 {
    1.0
}

impl Default for GaSection {
    fn default() -> Self {
        Self {
            population: default_population(),
            elite_count: None,
            crossover_fraction: default_crossover_fraction(),
            max_generations: default_max_generations(),
            stall_generations: default_stall_generations(),
            function_tolerance: default_function_tolerance(),
            mutation_scale: 1.0,
            mutation_shrink: 1.0,
            initial_population: None,
            algorithm: Algorithm::Ga,
            nsga2: None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DispatchSection {
    /// Seconds a job may stay with one worker before it is given to another.
    #[serde(default = "default_job_timeout")]
    pub job_timeout_s: f64,
    /// Started attempts of one job (its worker lost, its deadline passed) before it is
    /// recorded as an error; attempts lost from a worker's queue before they started do
    /// not count. Every job ends within `job_timeout_s x max_attempts` of its first
    /// assignment.
    #[serde(default = "default_max_attempts")]
    pub max_attempts: u32,
    /// Most finite elements of one evaluation's mesh, for the embedded workers and for
    /// `check` (estimated over the genes' bounds); external workers have their own
    /// `--max-mesh-elements`.
    #[serde(default = "default_max_mesh_elements")]
    pub max_mesh_elements: usize,
}

fn default_max_mesh_elements() -> usize {
    quietwheel_core::EvaluationLimits::default().max_mesh_elements
}

fn default_job_timeout() -> f64 {
    120.0
}
fn default_max_attempts() -> u32 {
    5
}

impl Default for DispatchSection {
    fn default() -> Self {
        Self {
            job_timeout_s: default_job_timeout(),
            max_attempts: default_max_attempts(),
            max_mesh_elements: default_max_mesh_elements(),
        }
    }
}

/// A whole run config file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub run: RunSection,
    #[serde(default)]
    pub ga: GaSection,
    #[serde(default)]
    pub dispatch: DispatchSection,
    pub genes: Vec<GeneSpec>,
    pub problem: Problem,
}

impl RunConfig {
    /// Parses and validates a config text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let mut config: RunConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        config.fill_primary_objective();
        config.validate()?;
        Ok(config)
    }

    /// With NSGA-II and no `run.objective`, the first of `run.objectives`.
    fn fill_primary_objective(&mut self) {
        if self.ga.algorithm == Algorithm::Nsga2
            && self.run.objective.is_empty()
            && let Some(first) = self.run.objectives.first()
        {
            self.run.objective = first.name.clone();
        }
    }

    /// Reads a config file; a relative initial-population or wheel outline path is resolved
    /// against it.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut config = Self::parse(&text, &path.display().to_string())?;
        let base = path.parent().unwrap_or(Path::new("."));
        if let Some(file) = &config.ga.initial_population
            && file.is_relative()
        {
            config.ga.initial_population = Some(base.join(file));
        }
        // A fixed wheel outline travels to the workers as text.
        if let Problem::TrackSection(track) = &mut config.problem
            && let Some(wheel) = &mut track.wheel_outline
        {
            let read = |file: &Path| {
                let file = base.join(file);
                std::fs::read_to_string(&file).map_err(|source| ConfigError::Io {
                    path: file.display().to_string(),
                    source,
                })
            };
            if let Some(file) = wheel.outline_file.take() {
                wheel.outline = Some(read(&file)?);
            }
            if let Some(file) = wheel.landmarks_file.take() {
                let origin = base.join(&file).display().to_string();
                wheel.landmarks =
                    Some(
                        toml::from_str(&read(&file)?).map_err(|e| ConfigError::Parse {
                            path: origin,
                            message: e.to_string(),
                        })?,
                    );
            }
            config.validate()?;
        }
        Ok(config)
    }

    /// The embedded default config.
    pub fn embedded_default() -> Self {
        Self::parse(DEFAULT_CONFIG, "embedded default config")
            .expect("the embedded default config is valid")
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a run config serialises to TOML")
    }

    /// What workers need: genes and problem.
    pub fn evaluation(&self) -> EvaluationConfig {
        EvaluationConfig {
            genes: GenomeSchema {
                genes: self.genes.clone(),
            },
            problem: self.problem.clone(),
        }
    }

    /// Position of the minimised objective among the problem's objectives.
    pub fn objective_index(&self) -> usize {
        self.evaluation()
            .objective_names()
            .iter()
            .position(|n| *n == self.run.objective)
            .expect("validated objective")
    }

    /// NSGA-II's objectives: (position among the problem's objectives, sense).
    pub fn selected_objectives(&self) -> Vec<(usize, Sense)> {
        let names = self.evaluation().objective_names();
        self.run
            .objectives
            .iter()
            .map(|o| {
                let index = names
                    .iter()
                    .position(|n| *n == o.name)
                    .expect("validated objective");
                (index, o.sense)
            })
            .collect()
    }

    pub fn nsga2_settings(&self) -> Nsga2Settings {
        let section = self.ga.nsga2.clone().unwrap_or_default();
        Nsga2Settings {
            population: self.ga.population,
            max_generations: self.ga.max_generations,
            crossover_probability: section.crossover_probability,
            crossover_eta: section.crossover_eta,
            mutation_probability: section.mutation_probability,
            mutation_eta: section.mutation_eta,
        }
    }

    pub fn ga_settings(&self) -> GaSettings {
        let ga = &self.ga;
        GaSettings {
            population: ga.population,
            elite_count: ga
                .elite_count
                .unwrap_or_else(|| default_elite_count(ga.population)),
            crossover_fraction: ga.crossover_fraction,
            max_generations: ga.max_generations,
            stall_generations: ga.stall_generations,
            function_tolerance: ga.function_tolerance,
            mutation_scale: ga.mutation_scale,
            mutation_shrink: ga.mutation_shrink,
        }
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        if !is_valid_id(&self.run.name) || self.run.name.len() > 40 {
            return Err(field_error(
                "run.name",
                format!(
                    "{:?} must be 1 to 40 letters, digits, '-', '_' or '.'",
                    self.run.name
                ),
            ));
        }
        let evaluation = self.evaluation();
        evaluation.validate().map_err(ConfigError::Field)?;
        if evaluation.genes.len() > MAX_GENES {
            return Err(field_error(
                "genes",
                format!(
                    "at most {MAX_GENES} genes travel in a job, got {}",
                    evaluation.genes.len()
                ),
            ));
        }
        let names = evaluation.objective_names();
        self.validate_algorithm(&names)?;
        if !names.contains(&self.run.objective) {
            return Err(field_error(
                "run.objective",
                format!(
                    "unknown objective {:?}; allowed: {}",
                    self.run.objective,
                    names.join(", ")
                ),
            ));
        }
        let ga = &self.ga;
        if !(2..=100_000).contains(&ga.population) {
            return Err(field_error(
                "ga.population",
                format!("must be between 2 and 100000, got {}", ga.population),
            ));
        }
        if let Some(elite) = ga.elite_count
            && elite >= ga.population
        {
            return Err(field_error(
                "ga.elite_count",
                format!(
                    "must be between 0 and population - 1 = {}, got {elite}",
                    ga.population - 1
                ),
            ));
        }
        if !(0.0..=1.0).contains(&ga.crossover_fraction) {
            return Err(field_error(
                "ga.crossover_fraction",
                format!("must be between 0 and 1, got {}", ga.crossover_fraction),
            ));
        }
        if ga.max_generations > 1_000_000 {
            return Err(field_error(
                "ga.max_generations",
                format!(
                    "must be between 0 (evaluate the initial population only) and 1000000, got {}",
                    ga.max_generations
                ),
            ));
        }
        if !(1..=1_000_000).contains(&ga.stall_generations) {
            return Err(field_error(
                "ga.stall_generations",
                format!(
                    "must be between 1 and 1000000, got {}",
                    ga.stall_generations
                ),
            ));
        }
        if !(ga.function_tolerance.is_finite() && ga.function_tolerance >= 0.0) {
            return Err(field_error(
                "ga.function_tolerance",
                format!(
                    "must be a finite number >= 0, got {}",
                    ga.function_tolerance
                ),
            ));
        }
        if !(ga.mutation_scale.is_finite() && ga.mutation_scale >= 0.0) {
            return Err(field_error(
                "ga.mutation_scale",
                format!("must be a finite number >= 0, got {}", ga.mutation_scale),
            ));
        }
        if !(ga.mutation_shrink.is_finite() && (0.0..=1.0).contains(&ga.mutation_shrink)) {
            return Err(field_error(
                "ga.mutation_shrink",
                format!("must be between 0 and 1, got {}", ga.mutation_shrink),
            ));
        }
        let d = &self.dispatch;
        if !(d.job_timeout_s.is_finite() && d.job_timeout_s > 0.0 && d.job_timeout_s <= 86_400.0) {
            return Err(field_error(
                "dispatch.job_timeout_s",
                format!("must be > 0 and <= 86400 seconds, got {}", d.job_timeout_s),
            ));
        }
        if !(1..=100).contains(&d.max_attempts) {
            return Err(field_error(
                "dispatch.max_attempts",
                format!("must be between 1 and 100, got {}", d.max_attempts),
            ));
        }
        let mesh_range = quietwheel_core::EvaluationLimits::MESH_ELEMENTS;
        if !mesh_range.contains(&d.max_mesh_elements) {
            return Err(field_error(
                "dispatch.max_mesh_elements",
                format!(
                    "must be in [{}, {}], got {}",
                    mesh_range.start(),
                    mesh_range.end(),
                    d.max_mesh_elements
                ),
            ));
        }
        let estimate = evaluation.largest_mesh_estimate();
        if estimate > d.max_mesh_elements {
            return Err(field_error(
                "problem.wheel_section.modal.max_element_size",
                format!(
                    "designs within the genes' bounds would need meshes of about {estimate} elements, more than dispatch.max_mesh_elements = {} (one analysis of 12 259 elements peaks at 1.57 GB); use larger elements or raise the cap",
                    d.max_mesh_elements
                ),
            ));
        }
        Ok(())
    }
}

impl RunConfig {
    /// The fields that depend on the algorithm: `run.objectives` and `[ga.nsga2]` belong to
    /// NSGA-II, `ga.elite_count` to the single-objective engine.
    fn validate_algorithm(&self, names: &[String]) -> Result<(), ConfigError> {
        match self.ga.algorithm {
            Algorithm::Ga => {
                if !self.run.objectives.is_empty() {
                    return Err(field_error(
                        "run.objectives",
                        "several objectives need ga.algorithm = \"nsga2\"; the single-objective engine minimises run.objective",
                    ));
                }
                if self.ga.nsga2.is_some() {
                    return Err(field_error(
                        "ga.nsga2",
                        "NSGA-II's operators need ga.algorithm = \"nsga2\"",
                    ));
                }
                Ok(())
            }
            Algorithm::Nsga2 => {
                let objectives = &self.run.objectives;
                if !(2..=8).contains(&objectives.len()) {
                    return Err(field_error(
                        "run.objectives",
                        format!(
                            "NSGA-II needs 2 to 8 objectives ({{ name = ..., sense = \"minimise\" or \"maximise\" }}), got {}; allowed names: {}",
                            objectives.len(),
                            names.join(", ")
                        ),
                    ));
                }
                for (k, o) in objectives.iter().enumerate() {
                    if !names.contains(&o.name) {
                        return Err(field_error(
                            &format!("run.objectives[{k}].name"),
                            format!(
                                "unknown objective {:?}; allowed: {}",
                                o.name,
                                names.join(", ")
                            ),
                        ));
                    }
                    if objectives[..k].iter().any(|p| p.name == o.name) {
                        return Err(field_error(
                            &format!("run.objectives[{k}].name"),
                            format!("{:?} is named twice", o.name),
                        ));
                    }
                }
                if !objectives.iter().any(|o| o.name == self.run.objective) {
                    return Err(field_error(
                        "run.objective",
                        format!(
                            "with NSGA-II it must be one of run.objectives ({}), got {:?}",
                            objectives
                                .iter()
                                .map(|o| o.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", "),
                            self.run.objective
                        ),
                    ));
                }
                if self.ga.elite_count.is_some() {
                    return Err(field_error(
                        "ga.elite_count",
                        "NSGA-II keeps its elite by non-dominated sorting; remove elite_count",
                    ));
                }
                // The single-objective engine's operators and stall test: a value other
                // than the default would be silently ignored, so it is refused.
                let defaults = GaSection::default();
                for (field, value, default) in [
                    (
                        "ga.crossover_fraction",
                        self.ga.crossover_fraction,
                        defaults.crossover_fraction,
                    ),
                    (
                        "ga.stall_generations",
                        f64::from(self.ga.stall_generations),
                        f64::from(defaults.stall_generations),
                    ),
                    (
                        "ga.function_tolerance",
                        self.ga.function_tolerance,
                        defaults.function_tolerance,
                    ),
                    (
                        "ga.mutation_scale",
                        self.ga.mutation_scale,
                        defaults.mutation_scale,
                    ),
                    (
                        "ga.mutation_shrink",
                        self.ga.mutation_shrink,
                        defaults.mutation_shrink,
                    ),
                ] {
                    if value != default {
                        return Err(field_error(
                            field,
                            format!(
                                "is not used by NSGA-II (it runs all max_generations; its operators are in [ga.nsga2]); remove it or set it to its default {default}"
                            ),
                        ));
                    }
                }
                let n = self.ga.nsga2.clone().unwrap_or_default();
                if !(n.crossover_probability.is_finite()
                    && (0.0..=1.0).contains(&n.crossover_probability))
                {
                    return Err(field_error(
                        "ga.nsga2.crossover_probability",
                        format!("must be between 0 and 1, got {}", n.crossover_probability),
                    ));
                }
                for (field, eta) in [
                    ("ga.nsga2.crossover_eta", n.crossover_eta),
                    ("ga.nsga2.mutation_eta", n.mutation_eta),
                ] {
                    if !(eta.is_finite() && (0.0..=1000.0).contains(&eta)) {
                        return Err(field_error(
                            field,
                            format!("must be between 0 and 1000, got {eta}"),
                        ));
                    }
                }
                if let Some(p) = n.mutation_probability
                    && !(p.is_finite() && (0.0..=1.0).contains(&p))
                {
                    return Err(field_error(
                        "ga.nsga2.mutation_probability",
                        format!("must be between 0 and 1, got {p}"),
                    ));
                }
                Ok(())
            }
        }
    }
}

/// Reads an initial population: a CSV file whose header names genes of the schema (all
/// of them, any order) and whose rows are genomes; each row is checked against the schema.
pub fn read_initial_population(
    path: &Path,
    schema: &GenomeSchema,
) -> Result<Vec<Vec<f64>>, ConfigError> {
    let origin = format!("ga.initial_population ({})", path.display());
    let bad = |message: String| ConfigError::Field(FieldError::new(origin.clone(), message));
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| bad(e.to_string()))?;
    let header = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
    let mut columns = Vec::new();
    for gene in &schema.genes {
        let Some(k) = header.iter().position(|h| h == gene.name) else {
            return Err(bad(format!(
                "the header has no column {:?}; it must name all genes: {}",
                gene.name,
                schema
                    .genes
                    .iter()
                    .map(|g| g.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        };
        columns.push(k);
    }
    let mut genomes = Vec::new();
    for (row, record) in reader.records().enumerate() {
        let record = record.map_err(|e| bad(e.to_string()))?;
        let mut genome = Vec::with_capacity(columns.len());
        for (&k, gene) in columns.iter().zip(&schema.genes) {
            let text = record.get(k).unwrap_or("");
            let value: f64 = text.parse().map_err(|_| {
                bad(format!(
                    "row {}: {} = {text:?} is not a number",
                    row + 1,
                    gene.name
                ))
            })?;
            genome.push(value);
        }
        schema
            .check(&genome)
            .map_err(|e| bad(format!("row {}: {e}", row + 1)))?;
        genomes.push(genome);
    }
    Ok(genomes)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The analytic example, for tests that need a cheap problem.
    pub(crate) const RASTRIGIN: &str = include_str!("../../configs/rastrigin.toml");

    pub(crate) fn rastrigin() -> RunConfig {
        RunConfig::parse(RASTRIGIN, "rastrigin example").unwrap()
    }

    fn with(edit: &str) -> Result<RunConfig, ConfigError> {
        let text = format!("{RASTRIGIN}\n{edit}");
        RunConfig::parse(&text, "test")
    }

    fn field_of(result: Result<RunConfig, ConfigError>) -> String {
        match result {
            Err(ConfigError::Field(FieldError { field, .. })) => field,
            other => panic!("expected a field error, got {other:?}"),
        }
    }

    #[test]
    fn embedded_default_is_valid() {
        let c = RunConfig::embedded_default();
        assert_eq!(
            c.ga_settings().elite_count,
            default_elite_count(c.ga.population)
        );
    }

    #[test]
    fn meshes_over_the_cap_and_overflowing_ranges_are_refused() {
        let mut c = RunConfig::embedded_default();
        c.dispatch.max_mesh_elements = 100;
        assert_eq!(
            field_of(c.validate().map(|_| c.clone())),
            "problem.wheel_section.modal.max_element_size"
        );
        c.dispatch.max_mesh_elements = 10;
        assert_eq!(
            field_of(c.validate().map(|_| c.clone())),
            "dispatch.max_mesh_elements"
        );
        let mut c = rastrigin();
        c.genes[0].lower = -1.7e308;
        c.genes[0].upper = 1.7e308;
        assert_eq!(field_of(c.validate().map(|_| c.clone())), "genes[0].upper");
    }

    #[test]
    fn errors_name_the_field() {
        let base = rastrigin();
        let mut c = base.clone();
        c.ga.population = 1;
        assert_eq!(field_of(c.validate().map(|_| c.clone())), "ga.population");
        let mut c = base.clone();
        c.run.objective = "loudness".into();
        let err = c.validate().unwrap_err().to_string();
        assert!(err.starts_with("run.objective"), "{err}");
        assert!(err.contains("allowed: rastrigin, sum"), "{err}");
        let mut c = base.clone();
        c.genes[0].lower = 10.0;
        assert_eq!(field_of(c.validate().map(|_| c.clone())), "genes[0].upper");
        let mut c = base.clone();
        c.ga.crossover_fraction = f64::NAN;
        assert_eq!(
            field_of(c.validate().map(|_| c.clone())),
            "ga.crossover_fraction"
        );
        let mut c = base.clone();
        c.dispatch.job_timeout_s = -1.0;
        assert_eq!(
            field_of(c.validate().map(|_| c.clone())),
            "dispatch.job_timeout_s"
        );
        let mut c = base;
        c.ga.elite_count = Some(c.ga.population);
        assert_eq!(field_of(c.validate().map(|_| c.clone())), "ga.elite_count");
    }

    #[test]
    fn multi_objective_fields_are_checked_by_name() {
        // `ga`: keys of [ga], or a [ga.nsga2] table (appended after everything else).
        let nsga2 = |run: &str, ga: &str| {
            let (keys, table) = if ga.starts_with('[') {
                ("", ga)
            } else {
                (ga, "")
            };
            let text = RASTRIGIN
                .replace("objective = \"rastrigin\"", run)
                .replace("[ga]", &format!("[ga]\nalgorithm = \"nsga2\"\n{keys}"))
                + "\n"
                + table;
            RunConfig::parse(&text, "test")
        };
        let both = r#"objectives = [{ name = "rastrigin" }, { name = "sum", sense = "maximise" }]"#;
        let c = nsga2(both, "").unwrap();
        // The primary objective defaults to the first; senses are kept.
        assert_eq!(c.run.objective, "rastrigin");
        assert_eq!(
            c.selected_objectives(),
            vec![(0, Sense::Minimise), (1, Sense::Maximise)]
        );
        assert_eq!(RunConfig::parse(&c.to_toml(), "round trip").unwrap(), c);
        assert_eq!(
            field_of(nsga2(r#"objectives = [{ name = "rastrigin" }]"#, "")),
            "run.objectives"
        );
        assert_eq!(
            field_of(nsga2(
                r#"objectives = [{ name = "rastrigin" }, { name = "loud" }]"#,
                ""
            )),
            "run.objectives[1].name"
        );
        assert_eq!(
            field_of(nsga2(
                r#"objectives = [{ name = "sum" }, { name = "sum" }]"#,
                ""
            )),
            "run.objectives[1].name"
        );
        assert_eq!(
            field_of(nsga2(&format!("{both}\nobjective = \"loud\""), "")),
            "run.objective"
        );
        assert_eq!(field_of(nsga2(both, "elite_count = 2")), "ga.elite_count");
        assert_eq!(
            field_of(nsga2(both, "mutation_scale = 0.5")),
            "ga.mutation_scale"
        );
        assert_eq!(
            field_of(nsga2(both, "[ga.nsga2]\ncrossover_probability = 1.5")),
            "ga.nsga2.crossover_probability"
        );
        assert_eq!(
            field_of(nsga2(both, "[ga.nsga2]\nmutation_eta = -1")),
            "ga.nsga2.mutation_eta"
        );
        let err = nsga2(both, "[ga.nsga2]\nsense = 3")
            .unwrap_err()
            .to_string();
        assert!(err.contains("sense"), "{err}");
        // The single-objective engine refuses NSGA-II's fields.
        assert_eq!(field_of(with("[ga.nsga2]\ncrossover_eta = 10")), "ga.nsga2");
        let text = RASTRIGIN.replace(
            "objective = \"rastrigin\"",
            &format!("objective = \"rastrigin\"\n{both}"),
        );
        assert_eq!(field_of(RunConfig::parse(&text, "test")), "run.objectives");
        let err = RunConfig::parse(
            &RASTRIGIN.replace("[ga]", "[ga]\nalgorithm = \"spea2\""),
            "test",
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("nsga2"), "{err}");
    }

    #[test]
    fn unknown_fields_and_problems_are_parse_errors() {
        let err = RunConfig::parse(&RASTRIGIN.replace("[ga]", "[ga]\npopsize = 3"), "x.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("popsize"), "{err}");
        let err = RunConfig::parse(
            &RASTRIGIN.replace("constrained_rastrigin", "wobbly"),
            "x.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("constrained_himmelblau"), "{err}");
        assert!(with("").is_ok());
    }

    #[test]
    fn toml_round_trip() {
        for c in [RunConfig::embedded_default(), rastrigin()] {
            assert_eq!(RunConfig::parse(&c.to_toml(), "round trip").unwrap(), c);
        }
    }

    #[test]
    fn initial_population_file_is_checked() {
        let dir = std::env::temp_dir().join(format!("qw-init-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let schema = rastrigin().evaluation().genes;
        let names: Vec<&str> = schema.genes.iter().map(|g| g.name.as_str()).collect();
        let good = dir.join("good.csv");
        let mut text = names.iter().rev().cloned().collect::<Vec<_>>().join(",") + "\n";
        text += &vec!["0.5"; names.len()].join(",");
        text += "\n";
        std::fs::write(&good, text).unwrap();
        assert_eq!(
            read_initial_population(&good, &schema).unwrap(),
            vec![vec![0.5; names.len()]]
        );
        let bad = dir.join("bad.csv");
        std::fs::write(
            &bad,
            format!(
                "{}\n{}\n",
                names.join(","),
                vec!["99"; names.len()].join(",")
            ),
        )
        .unwrap();
        let err = read_initial_population(&bad, &schema)
            .unwrap_err()
            .to_string();
        assert!(err.contains("row 1") && err.contains("outside"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_fixed_wheel_outline_is_read_beside_the_config() {
        use quietwheel_core::wheel::{WheelGenes, WheelTemplate};
        let dir = std::env::temp_dir().join(format!("qw-wheel-outline-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("wheel")).unwrap();
        let section = WheelTemplate::default()
            .build(&WheelGenes::REFERENCE)
            .unwrap();
        std::fs::write(dir.join("wheel/section.outline"), section.outline.to_text()).unwrap();
        let landmarks = toml::to_string(&section.landmarks()).unwrap();
        std::fs::write(dir.join("wheel/landmarks.toml"), &landmarks).unwrap();
        let track = include_str!("../../configs/track-section.toml");
        let config_with = |files: &str| {
            let text = format!("{track}\n[problem.track_section.wheel_outline]\n{files}");
            let path = dir.join("run.toml");
            std::fs::write(&path, text).unwrap();
            RunConfig::load(&path)
        };
        let config = config_with(
            "outline_file = \"wheel/section.outline\"\nlandmarks_file = \"wheel/landmarks.toml\"\n",
        )
        .unwrap();
        let Problem::TrackSection(problem) = &config.problem else {
            panic!("{:?}", config.problem);
        };
        let wheel = problem.wheel_outline.as_ref().unwrap();
        assert!(wheel.outline_file.is_none() && wheel.landmarks_file.is_none());
        let read = wheel.section().unwrap();
        assert_eq!(read.landmarks(), section.landmarks());
        assert!((read.volume() - section.volume()).abs() < 1e-9 * section.volume());
        // What the run directory keeps parses again without the files.
        assert_eq!(RunConfig::parse(&config.to_toml(), "kept").unwrap(), config);
        // A missing file is named; landmarks that do not fit the outline name the field.
        let missing = config_with("outline_file = \"nowhere.outline\"\n").unwrap_err();
        assert!(missing.to_string().contains("nowhere.outline"), "{missing}");
        std::fs::write(
            dir.join("wheel/landmarks.toml"),
            landmarks.replace("bore_radius = ", "bore_radius = 0.3 #"),
        )
        .unwrap();
        let misfit = config_with(
            "outline_file = \"wheel/section.outline\"\nlandmarks_file = \"wheel/landmarks.toml\"\n",
        )
        .unwrap_err();
        assert!(
            misfit.to_string().contains("wheel_outline.landmarks_file"),
            "{misfit}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_shipped_run_config_is_valid() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
        let mut checked = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            // Run configs; the others are analysis options for `noise --config`.
            if path.extension().is_some_and(|e| e == "toml") && text.contains("\n[run]\n") {
                RunConfig::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                checked += 1;
            }
        }
        assert!(checked >= 20, "{checked} run configs in {}", dir.display());
    }
}

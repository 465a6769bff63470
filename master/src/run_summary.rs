//! The end of a run in names and units: the best design gene by gene, every recorded
//! objective with its unit and its difference from the reference wheel (thesis Table 3.2's
//! reference section, evaluated through the run's own pipeline), the fatigue margin, the
//! mass, the run directory and the report; as text for the terminal and as JSON
//! (`--json`). A multi-objective run lists its front the same way.

use crate::config::RunConfig;
use crate::optimise::Summary;
use crate::store::{BestDesign, FrontDesign, StopReason};
use crate::units::{gene, quantity};
use quietwheel_core::wheel::WheelGenes;
use quietwheel_core::{Outcome, Problem};
use serde::Serialize;
use std::fmt::Write;
use std::path::Path;

/// One gene of a design.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GeneValue {
    pub name: String,
    /// `None` for a gene its count gene leaves inactive.
    pub value: Option<f64>,
    pub unit: String,
    pub description: String,
}

/// One recorded quantity of a design, beside the reference wheel's.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct QuantityValue {
    pub name: String,
    pub value: f64,
    pub unit: String,
    pub description: String,
    pub reference: Option<f64>,
    pub difference: Option<f64>,
    /// The run optimises this quantity.
    pub optimised: bool,
}

/// A design in names and units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignCard {
    pub generation: u32,
    pub genes: Vec<GeneValue>,
    pub quantities: Vec<QuantityValue>,
    pub fatigue_margin: Option<f64>,
    pub mass_kg: Option<f64>,
}

/// The result of a finished run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunResult {
    pub run_id: String,
    pub run_dir: String,
    pub report_dir: String,
    pub generations: u32,
    pub evaluations: usize,
    pub stopped: Option<StopReason>,
    /// The reference design the differences are taken from, when the problem has one.
    pub reference: Option<String>,
    pub best: Option<DesignCard>,
    /// Multi-objective runs: the first front, sorted by `sorted_by`.
    pub front: Vec<DesignCard>,
    pub sorted_by: Option<String>,
}

/// The reference design's recorded quantities: the thesis's reference section for the
/// wheel section problem, the config's own rail and foundation for the track problem
/// (none for the other problems).
/// The JSON files a single-analysis command wrote into `dir`, as one JSON document on
/// stdout: `{"report_dir": ..., "<file stem>": <its content>, ...}` (`--json`).
pub fn print_report_json(dir: &Path, files: &[&str]) -> anyhow::Result<()> {
    use anyhow::Context;
    let mut document = serde_json::Map::new();
    document.insert(
        "report_dir".into(),
        serde_json::Value::String(dir.display().to_string()),
    );
    for file in files {
        let path = dir.join(file);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let value: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{} is not JSON", path.display()))?;
        let stem = file.trim_end_matches(".json").to_string();
        document.insert(stem, value);
    }
    println!("{}", serde_json::to_string_pretty(&document)?);
    Ok(())
}

fn reference_quantities(config: &RunConfig) -> Option<(String, Vec<(String, f64)>)> {
    let evaluation = config.evaluation();
    let (name, genome) = match &evaluation.problem {
        Problem::WheelSection(_) => (
            "reference wheel (thesis Table 3.2)",
            WheelGenes::REFERENCE.to_genome().to_vec(),
        ),
        Problem::TrackSection(track) => (
            "config's own track (its profile and foundation)",
            track.base_genome(&evaluation.genes),
        ),
        _ => return None,
    };
    let evaluator = evaluation.build_evaluator().ok()?;
    match evaluator.evaluate(&genome) {
        Outcome::Feasible { objectives, .. } => Some((
            name.into(),
            evaluation
                .objective_names()
                .into_iter()
                .zip(objectives)
                .collect(),
        )),
        other => {
            tracing::warn!("the reference wheel did not evaluate: {}", other.status());
            None
        }
    }
}

fn card(
    config: &RunConfig,
    generation: u32,
    genome: &[f64],
    recorded: &[(String, f64)],
    reference: Option<&[(String, f64)]>,
) -> DesignCard {
    let problem = config.evaluation().problem;
    let schema = quietwheel_core::GenomeSchema {
        genes: config.genes.clone(),
    };
    let genes = config
        .genes
        .iter()
        .zip(schema.canonical(genome))
        .map(|(spec, value)| {
            let meaning = gene(&problem, &spec.name);
            GeneValue {
                name: spec.name.clone(),
                value,
                unit: meaning.unit,
                description: meaning.description,
            }
        })
        .collect();
    let optimised: Vec<&str> = if config.run.objectives.is_empty() {
        vec![config.run.objective.as_str()]
    } else {
        config
            .run
            .objectives
            .iter()
            .map(|o| o.name.as_str())
            .collect()
    };
    let find =
        |list: &[(String, f64)], name: &str| list.iter().find(|(n, _)| n == name).map(|(_, v)| *v);
    // The optimised objectives first, then the rest in recorded order.
    let mut ordered: Vec<&(String, f64)> = optimised
        .iter()
        .filter_map(|name| recorded.iter().find(|(n, _)| n == name))
        .collect();
    ordered.extend(
        recorded
            .iter()
            .filter(|(n, _)| !optimised.contains(&n.as_str())),
    );
    let quantities = ordered
        .into_iter()
        .map(|(name, value)| {
            let meaning = quantity(name);
            let reference = reference.and_then(|r| find(r, name));
            QuantityValue {
                name: name.clone(),
                value: *value,
                unit: meaning.as_ref().map_or("-".into(), |m| m.unit.clone()),
                description: meaning.map_or_else(String::new, |m| m.description),
                reference,
                difference: reference.map(|r| value - r),
                optimised: optimised.contains(&name.as_str()),
            }
        })
        .collect();
    DesignCard {
        generation,
        genes,
        quantities,
        fatigue_margin: find(recorded, "fatigue_margin"),
        mass_kg: find(recorded, "mass_kg"),
    }
}

impl RunResult {
    /// The result of a finished run in `dir` (its config is the run's `run.toml`).
    pub fn of(summary: &Summary, config: &RunConfig, dir: &Path) -> Self {
        let reference = reference_quantities(config);
        let reference_values = reference.as_ref().map(|(_, q)| &q[..]);
        let best = summary.best.as_ref().map(|b: &BestDesign| {
            card(
                config,
                b.generation,
                &b.genome,
                &b.objectives,
                reference_values,
            )
        });
        let front = summary
            .front
            .iter()
            .map(|d: &FrontDesign| {
                card(
                    config,
                    d.generation,
                    &d.genome,
                    &d.objectives,
                    reference_values,
                )
            })
            .collect();
        Self {
            run_id: summary.run_id.clone(),
            run_dir: dir.display().to_string(),
            report_dir: dir.join("report").display().to_string(),
            generations: summary.generations,
            evaluations: summary.evaluations,
            stopped: summary.stopped.clone(),
            reference: reference.map(|(name, _)| name),
            best,
            front,
            sorted_by: (!summary.front.is_empty()).then(|| summary.sorted_by.clone()),
        }
    }

    /// The result as text for the terminal.
    pub fn to_text(&self) -> String {
        let mut text = String::new();
        let stopped = match &self.stopped {
            Some(StopReason::Stall) => "the best objective stalled",
            Some(StopReason::MaxGenerations) => "the generation limit",
            None => "no stop reason",
        };
        let _ = writeln!(
            text,
            "run {} finished after {} generations ({stopped}), {} designs evaluated",
            self.run_id, self.generations, self.evaluations
        );
        match &self.best {
            Some(best) => {
                let _ = writeln!(text, "best design (generation {}):", best.generation);
                write_card(&mut text, best, self.reference.as_deref());
            }
            None if !self.front.is_empty() => {
                let _ = writeln!(
                    text,
                    "first front: {} designs (front.csv), sorted by {}; the extremes:",
                    self.front.len(),
                    self.sorted_by.as_deref().unwrap_or("")
                );
                let last = self.front.len() - 1;
                for (label, design) in [("first", &self.front[0]), ("last", &self.front[last])] {
                    let _ = writeln!(text, "{label} (generation {}):", design.generation);
                    write_card(&mut text, design, self.reference.as_deref());
                    if last == 0 {
                        break;
                    }
                }
            }
            None => {
                let _ = writeln!(text, "no feasible design was found");
            }
        }
        let _ = writeln!(text, "results in {}", self.run_dir);
        let _ = writeln!(text, "report in {}", self.report_dir);
        text
    }
}

/// A value for the table: six significant digits at most, exponent form below 0.01.
fn shown(value: f64) -> String {
    if value != 0.0 && value.abs() < 0.01 {
        format!("{value:.4e}")
    } else {
        format!("{value:.4}")
    }
}

fn write_card(text: &mut String, design: &DesignCard, reference: Option<&str>) {
    let width = design
        .genes
        .iter()
        .map(|g| g.name.len())
        .chain(design.quantities.iter().map(|q| q.name.len()))
        .max()
        .unwrap_or(4);
    for g in &design.genes {
        let value = g.value.map_or_else(|| "inactive".to_string(), shown);
        let _ = writeln!(
            text,
            "  {:<width$}  {value:>12} {:<6} {}",
            g.name, g.unit, g.description
        );
    }
    if let Some(reference) = reference {
        let _ = writeln!(text, "  against the {reference}:");
    }
    for q in &design.quantities {
        let mark = if q.optimised { "*" } else { " " };
        let beside = match (q.reference, q.difference) {
            (Some(r), Some(d)) => {
                let d = if d >= 0.0 {
                    format!("+{}", shown(d))
                } else {
                    shown(d)
                };
                format!("  ref {:>10}  {d:>10}", shown(r))
            }
            _ => String::new(),
        };
        let _ = writeln!(
            text,
            " {mark}{:<width$}  {:>12} {:<6}{beside}  {}",
            q.name,
            shown(q.value),
            q.unit,
            q.description
        );
    }
    if design.quantities.iter().any(|q| q.optimised) {
        let _ = writeln!(text, "  (* optimised)");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wheel_design_reads_in_names_and_units_beside_the_reference() {
        let config = RunConfig::embedded_default();
        let recorded: Vec<(String, f64)> = vec![
            ("obj_nf".into(), 4e-4),
            ("law_dba".into(), 96.0),
            ("mass_kg".into(), 260.0),
            ("fatigue_margin".into(), 1.2),
        ];
        let reference: Vec<(String, f64)> =
            vec![("law_dba".into(), 101.0), ("mass_kg".into(), 285.0)];
        let design = card(
            &config,
            7,
            &[0.43, 0.04, 0.05, 0.0],
            &recorded,
            Some(&reference),
        );
        assert_eq!(design.genes[0].unit, "m");
        assert_eq!(design.quantities[0].name, "law_dba");
        assert!(design.quantities[0].optimised);
        assert_eq!(design.quantities[0].difference, Some(-5.0));
        assert_eq!(design.mass_kg, Some(260.0));
        assert_eq!(design.fatigue_margin, Some(1.2));
        let mut text = String::new();
        write_card(&mut text, &design, Some("reference wheel"));
        assert!(text.contains("dB(A)") && text.contains("-5.0000"), "{text}");
        assert!(text.contains("4.0000e-4"), "{text}");
        assert!(
            text.contains("wheel radius at the rolling circle"),
            "{text}"
        );
    }
}

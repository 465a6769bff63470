//! The evaluation config: the genes and the problem with all its parameters. This is the
//! value a master sends to workers (named by its content hash) and from which a worker
//! builds its [`Evaluator`] once.

use crate::analytic::{
    BiObjectives, Constr, ConstrConfig, ConstrainedHimmelblau, ConstrainedRastrigin,
    HimmelblauConfig, HimmelblauObjectives, RastriginConfig, RastriginObjectives, Zdt, ZdtConfig,
};
use crate::evaluation::{EvaluationLimits, Evaluator, Objectives};
use crate::field::FieldError;
use crate::genome::GenomeSchema;
use crate::pipeline::perforated_wheel::{
    PerforatedObjectives, PerforatedProblemConfig, PerforatedWheelEvaluator, check_genes,
};
use crate::pipeline::track_section::{TrackObjectives, TrackSectionConfig, TrackSectionEvaluator};
use crate::pipeline::wheel_section::{WheelObjectives, WheelProblemConfig, WheelSectionEvaluator};
use serde::{Deserialize, Serialize};

/// The problem a run optimises, with its parameters. Externally tagged, so a run config
/// says `[problem.constrained_rastrigin]` and the binary wire format can carry it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Problem {
    ConstrainedRastrigin(RastriginConfig),
    ConstrainedHimmelblau(HimmelblauConfig),
    /// The wheel section x1..x4 (thesis 3.3.2): NF-max and LAW-min objectives, fatigue
    /// death penalty.
    WheelSection(Box<WheelProblemConfig>),
    /// The perforation scheme of a 3D wheel (thesis 3.3.1): n_layer and N, X, R per layer,
    /// L_A,W with radiation efficiency 1; an unbuildable scheme is infeasible.
    PerforatedWheel(Box<PerforatedProblemConfig>),
    /// ZDT1-3, two objectives (multi-objective reference problems).
    Zdt(ZdtConfig),
    /// Deb's CONSTR, two objectives and two constraints.
    Constr(ConstrConfig),
    /// A rail cross-section and foundation for a fixed wheel (thesis 4.5 as a search):
    /// L_A,T and its parts on the deformable track.
    TrackSection(Box<TrackSectionConfig>),
}

/// Where the wheel section problem's table sits in a run config.
const WHEEL_SECTION: &str = "problem.wheel_section";
/// Where the perforation problem's table sits in a run config.
const PERFORATED_WHEEL: &str = "problem.perforated_wheel";
/// Where the track problem's table sits in a run config.
const TRACK_SECTION: &str = "problem.track_section";

/// Everything a worker needs to evaluate genomes of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationConfig {
    pub genes: GenomeSchema,
    pub problem: Problem,
}

impl EvaluationConfig {
    /// The most mesh elements an evaluation of a design within the bounds is expected to
    /// need (0 for problems without a mesh).
    pub fn largest_mesh_estimate(&self) -> usize {
        match &self.problem {
            Problem::WheelSection(c) => c.largest_mesh_estimate(&self.genes),
            _ => 0,
        }
    }

    /// Names of the objective values a feasible outcome carries, in order; a run minimises
    /// one of them and records all.
    pub fn objective_names(&self) -> Vec<String> {
        match &self.problem {
            Problem::ConstrainedRastrigin(_) => RastriginObjectives::names(),
            Problem::ConstrainedHimmelblau(_) => HimmelblauObjectives::names(),
            Problem::WheelSection(_) => WheelObjectives::names(),
            Problem::PerforatedWheel(_) => PerforatedObjectives::names(),
            Problem::Zdt(_) | Problem::Constr(_) => BiObjectives::names(),
            Problem::TrackSection(_) => TrackObjectives::names(),
        }
    }

    /// Checks the config; errors name the field (as a path in the run config file).
    pub fn validate(&self) -> Result<(), FieldError> {
        self.genes.validate()?;
        let field =
            |name: &str, message: String| FieldError::new(format!("problem.{name}"), message);
        match &self.problem {
            Problem::ConstrainedRastrigin(c) => {
                if !c.min_sum.is_finite() {
                    return Err(field("min_sum", "must be a finite number".into()));
                }
            }
            Problem::ConstrainedHimmelblau(c) => {
                if self.genes.len() != 2 {
                    return Err(FieldError::new(
                        "genes",
                        format!(
                            "constrained_himmelblau takes exactly 2 genes, got {}",
                            self.genes.len()
                        ),
                    ));
                }
                if self.genes.genes.iter().any(|g| g.active_when.is_some()) {
                    return Err(FieldError::new(
                        "genes",
                        "constrained_himmelblau has no optional genes",
                    ));
                }
                if !(c.radius.is_finite() && c.radius > 0.0) {
                    return Err(field(
                        "radius",
                        format!("must be a finite number > 0, got {}", c.radius),
                    ));
                }
            }
            Problem::WheelSection(c) => {
                if self.genes.len() != 4 || self.genes.genes.iter().any(|g| g.active_when.is_some())
                {
                    return Err(FieldError::new(
                        "genes",
                        format!(
                            "wheel_section takes the 4 genes x1..x4 (thesis Table 3.2), got {}",
                            self.genes.len()
                        ),
                    ));
                }
                c.validate().map_err(|e| e.within(WHEEL_SECTION))?;
            }
            Problem::PerforatedWheel(c) => {
                check_genes(&self.genes)?;
                c.validate().map_err(|e| e.within(PERFORATED_WHEEL))?;
            }
            Problem::Zdt(c) => {
                if !(1..=3).contains(&c.function) {
                    return Err(field(
                        "zdt.function",
                        format!("must be 1, 2 or 3, got {}", c.function),
                    ));
                }
                if self.genes.len() < 2 || self.genes.genes.iter().any(|g| g.active_when.is_some())
                {
                    return Err(FieldError::new(
                        "genes",
                        format!(
                            "zdt takes at least 2 genes without active_when, got {}",
                            self.genes.len()
                        ),
                    ));
                }
                if let Some(g) = self
                    .genes
                    .genes
                    .iter()
                    .find(|g| g.lower < 0.0 || g.upper > 1.0)
                {
                    return Err(FieldError::new(
                        "genes",
                        format!(
                            "zdt is defined on [0, 1]; gene {} has bounds [{}, {}]",
                            g.name, g.lower, g.upper
                        ),
                    ));
                }
            }
            Problem::TrackSection(c) => {
                c.validate(&self.genes).map_err(|e| {
                    if e.field == "genes" {
                        e
                    } else {
                        e.within(TRACK_SECTION)
                    }
                })?;
            }
            Problem::Constr(_) => {
                let genes = &self.genes.genes;
                if genes.len() != 2 || genes.iter().any(|g| g.active_when.is_some()) {
                    return Err(FieldError::new(
                        "genes",
                        format!("constr takes exactly 2 genes, got {}", genes.len()),
                    ));
                }
                if genes[0].lower <= 0.0 {
                    return Err(FieldError::new(
                        "genes",
                        format!(
                            "constr divides by x1: its lower bound must be > 0, got {}",
                            genes[0].lower
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Builds the evaluator with the default limits.
    pub fn build_evaluator(&self) -> Result<Box<dyn Evaluator>, FieldError> {
        self.build_evaluator_with(EvaluationLimits::default())
    }

    /// Builds the evaluator: the place where candidate-independent work is done once.
    /// `limits` bound what one evaluation may use (a design beyond them is an error).
    pub fn build_evaluator_with(
        &self,
        limits: EvaluationLimits,
    ) -> Result<Box<dyn Evaluator>, FieldError> {
        self.validate()?;
        Ok(match &self.problem {
            Problem::ConstrainedRastrigin(c) => {
                Box::new(ConstrainedRastrigin::new(self.genes.clone(), c.clone()))
            }
            Problem::ConstrainedHimmelblau(c) => {
                Box::new(ConstrainedHimmelblau::new(self.genes.clone(), c.clone()))
            }
            Problem::WheelSection(c) => Box::new(
                WheelSectionEvaluator::new(c.as_ref().clone(), limits)
                    .map_err(|e| e.within(WHEEL_SECTION))?,
            ),
            Problem::PerforatedWheel(c) => Box::new(
                PerforatedWheelEvaluator::new(c.as_ref().clone())
                    .map_err(|e| e.within(PERFORATED_WHEEL))?,
            ),
            Problem::Zdt(c) => Box::new(Zdt::new(self.genes.clone(), c.clone())),
            Problem::Constr(c) => Box::new(Constr::new(self.genes.clone(), c.clone())),
            Problem::TrackSection(c) => Box::new(
                TrackSectionEvaluator::new(c.as_ref().clone(), &self.genes)
                    .map_err(|e| e.within(TRACK_SECTION))?,
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::genome::GeneSpec;

    #[test]
    fn himmelblau_needs_two_genes() {
        let gene = |n: &str| GeneSpec {
            name: n.into(),
            lower: -5.0,
            upper: 5.0,
            integer: false,
            active_when: None,
        };
        let mut config = EvaluationConfig {
            genes: GenomeSchema {
                genes: vec![gene("x"), gene("y"), gene("z")],
            },
            problem: Problem::ConstrainedHimmelblau(HimmelblauConfig {
                radius: 3.0,
                cost_ms: 0,
            }),
        };
        assert_eq!(config.validate().unwrap_err().field, "genes");
        config.genes.genes.pop();
        assert!(config.build_evaluator().is_ok());
        config.problem = Problem::ConstrainedHimmelblau(HimmelblauConfig {
            radius: -1.0,
            cost_ms: 0,
        });
        assert_eq!(config.validate().unwrap_err().field, "problem.radius");
    }
}

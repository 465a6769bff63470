//! The evaluation interface between the genetic algorithm and the physics: one trait,
//! one outcome type. The death penalty of thesis 3.2.2 is expressed by
//! [`Outcome::Infeasible`]: such a design never breeds and is never the best.

use serde::{Deserialize, Serialize};

/// What evaluating one design produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Outcome {
    /// The design satisfies the constraint. `objectives` follow the order of
    /// [`crate::EvaluationConfig::objective_names`] (see [`Objectives`]); `diagnostics` are named extra values worth keeping.
    Feasible {
        objectives: Vec<f64>,
        diagnostics: Vec<(String, f64)>,
    },
    /// The design violates the constraint (for the wheel: the EN 13979-1 fatigue check).
    /// `margin` is the signed constraint value, negative or zero when violated.
    Infeasible {
        reason: String,
        margin: f64,
        diagnostics: Vec<(String, f64)>,
    },
    /// The design could not be evaluated (bad genome, numerical failure). Treated as
    /// infeasible by the genetic algorithm.
    Error { message: String },
}

impl Outcome {
    pub fn is_feasible(&self) -> bool {
        matches!(self, Outcome::Feasible { .. })
    }

    /// Short status word used in result tables.
    pub fn status(&self) -> &'static str {
        match self {
            Outcome::Feasible { .. } => "feasible",
            Outcome::Infeasible { .. } => "infeasible",
            Outcome::Error { .. } => "error",
        }
    }

    pub fn error(message: impl Into<String>) -> Self {
        Outcome::Error {
            message: message.into(),
        }
    }
}

/// What one evaluation may use, set by whoever runs it (a worker's resources), not by the
/// problem: a design beyond it is an error outcome with the reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EvaluationLimits {
    /// Most finite elements of one analysis' mesh (estimated before meshing); at
    /// 12 259 elements one wheel modal analysis peaks at 1.57 GB.
    pub max_mesh_elements: usize,
}

impl EvaluationLimits {
    /// Allowed range of `max_mesh_elements`.
    pub const MESH_ELEMENTS: std::ops::RangeInclusive<usize> = 100..=10_000_000;
}

impl Default for EvaluationLimits {
    fn default() -> Self {
        Self {
            max_mesh_elements: 15_000,
        }
    }
}

/// A problem ready to evaluate designs. Built once per evaluation config (the place for
/// expensive candidate-independent work) and shared by all evaluations on a worker.
pub trait Evaluator: Send + Sync {
    /// Evaluates one design. Must be deterministic: the same genome gives the same outcome,
    /// bit for bit, which the reproducibility of a seeded run relies on. Must not panic on
    /// any genome; invalid ones give [`Outcome::Error`].
    fn evaluate(&self, genome: &[f64]) -> Outcome;
}

/// The objective values of one problem, as a struct whose fields are the objectives: the
/// names and the values come out of one list, so they cannot drift apart. A feasible
/// outcome carries the values in this order; the run's tables use the names.
pub trait Objectives: Default {
    /// (name, value) of every objective, in outcome order.
    fn named(&self) -> Vec<(&'static str, f64)>;

    /// The objective names, in outcome order.
    fn names() -> Vec<String> {
        Self::default()
            .named()
            .into_iter()
            .map(|(name, _)| name.to_string())
            .collect()
    }

    /// The feasible outcome with these objectives and `diagnostics`.
    fn feasible(&self, diagnostics: Vec<(String, f64)>) -> Outcome {
        Outcome::Feasible {
            objectives: self.named().into_iter().map(|(_, value)| value).collect(),
            diagnostics,
        }
    }
}

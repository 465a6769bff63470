//! Analytic test problems with a constraint that plays the role of the fatigue check:
//! they exercise the genetic algorithm and the distributed evaluation with known optima.
//!
//! * Constrained Rastrigin: f(x) = 10 n + sum(x_i^2 - 10 cos(2 pi x_i)) over the active
//!   genes, feasible when sum(x_i) >= `min_sum` (margin: sum(x_i) - min_sum).
//! * Constrained Himmelblau: f(x, y) = (x^2 + y - 11)^2 + (x + y^2 - 7)^2, feasible when
//!   x^2 + y^2 <= `radius`^2 (margin: radius - |(x, y)|). With the default radius 3 all four
//!   unconstrained minima lie outside, so the optimum is on the constraint boundary.
//!
//! * ZDT1, ZDT2, ZDT3 (Zitzler, Deb and Thiele 2000, as used by Deb et al. 2002, Table I):
//!   two objectives over n genes in [0, 1], f1 = x1, g = 1 + 9 sum(x_2..x_n) / (n - 1),
//!   f2 = g h(f1, g) with h = 1 - sqrt(f1/g), 1 - (f1/g)^2 and
//!   1 - sqrt(f1/g) - (f1/g) sin(10 pi f1); the Pareto fronts are g = 1 (x_2..x_n = 0).
//! * CONSTR (Deb et al. 2002, Table V): f1 = x1, f2 = (1 + x2) / x1 over x1 in [0.1, 1],
//!   x2 in [0, 5], feasible when x2 + 9 x1 >= 6 and -x2 + 9 x1 >= 1; an infeasible design's
//!   margin is minus the sum of the violations (Deb's overall constraint violation).
//!
//! `cost_ms` adds a fixed wall time per evaluation to mimic an expensive evaluation in
//! distribution tests; it does not change the values.

use crate::evaluation::{Evaluator, Objectives, Outcome};
use crate::genome::GenomeSchema;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::time::Duration;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RastriginConfig {
    /// Feasible when the sum of the active genes is at least this value.
    #[serde(default = "default_min_sum")]
    pub min_sum: f64,
    /// Simulated evaluation cost in milliseconds (0: none).
    #[serde(default)]
    pub cost_ms: u64,
}

fn default_min_sum() -> f64 {
    1.0
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HimmelblauConfig {
    /// Feasible inside the disc of this radius around the origin.
    #[serde(default = "default_radius")]
    pub radius: f64,
    /// Simulated evaluation cost in milliseconds (0: none).
    #[serde(default)]
    pub cost_ms: u64,
}

fn default_radius() -> f64 {
    3.0
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZdtConfig {
    /// Which ZDT function: 1, 2 or 3.
    pub function: u8,
    /// Simulated evaluation cost in milliseconds (0: none).
    #[serde(default)]
    pub cost_ms: u64,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstrConfig {
    /// Simulated evaluation cost in milliseconds (0: none).
    #[serde(default)]
    pub cost_ms: u64,
}

/// (f1, f2) of ZDT `function` (1, 2 or 3) at `x` (at least two values in [0, 1]).
pub fn zdt(function: u8, x: &[f64]) -> (f64, f64) {
    let f1 = x[0];
    let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64;
    let ratio = f1 / g;
    let h = match function {
        1 => 1.0 - ratio.sqrt(),
        2 => 1.0 - ratio * ratio,
        _ => 1.0 - ratio.sqrt() - ratio * (10.0 * PI * f1).sin(),
    };
    (f1, g * h)
}

/// The Pareto front of ZDT `function`: f2 as a function of f1 where g = 1 (for ZDT3 the
/// curve, of which only the non-dominated pieces are the front).
pub fn zdt_front(function: u8, f1: f64) -> f64 {
    zdt(function, &[f1, 0.0]).1
}

/// CONSTR's objectives and its two constraint values (feasible when both are >= 0).
pub fn constr(x1: f64, x2: f64) -> ((f64, f64), [f64; 2]) {
    (
        (x1, (1.0 + x2) / x1),
        [x2 + 9.0 * x1 - 6.0, -x2 + 9.0 * x1 - 1.0],
    )
}

/// Rastrigin function of the given values.
pub fn rastrigin(values: &[f64]) -> f64 {
    10.0 * values.len() as f64
        + values
            .iter()
            .map(|x| x * x - 10.0 * (2.0 * PI * x).cos())
            .sum::<f64>()
}

/// Himmelblau function.
pub fn himmelblau(x: f64, y: f64) -> f64 {
    (x * x + y - 11.0).powi(2) + (x + y * y - 7.0).powi(2)
}

fn simulate_cost(cost_ms: u64) {
    if cost_ms > 0 {
        std::thread::sleep(Duration::from_millis(cost_ms));
    }
}

/// Objectives of [`ConstrainedRastrigin`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RastriginObjectives {
    pub rastrigin: f64,
    pub sum: f64,
}

impl Objectives for RastriginObjectives {
    fn named(&self) -> Vec<(&'static str, f64)> {
        vec![("rastrigin", self.rastrigin), ("sum", self.sum)]
    }
}

/// Objectives of [`ConstrainedHimmelblau`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HimmelblauObjectives {
    pub himmelblau: f64,
    pub radius: f64,
}

impl Objectives for HimmelblauObjectives {
    fn named(&self) -> Vec<(&'static str, f64)> {
        vec![("himmelblau", self.himmelblau), ("radius", self.radius)]
    }
}

/// Objectives of the two-objective test problems ([`Zdt`], [`Constr`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BiObjectives {
    pub f1: f64,
    pub f2: f64,
}

impl Objectives for BiObjectives {
    fn named(&self) -> Vec<(&'static str, f64)> {
        vec![("f1", self.f1), ("f2", self.f2)]
    }
}

pub struct Zdt {
    schema: GenomeSchema,
    config: ZdtConfig,
}

impl Zdt {
    pub fn new(schema: GenomeSchema, config: ZdtConfig) -> Self {
        Self { schema, config }
    }
}

impl Evaluator for Zdt {
    fn evaluate(&self, genome: &[f64]) -> Outcome {
        if let Err(e) = self.schema.check(genome) {
            return Outcome::error(e.to_string());
        }
        simulate_cost(self.config.cost_ms);
        let (f1, f2) = zdt(self.config.function, genome);
        BiObjectives { f1, f2 }.feasible(vec![])
    }
}

pub struct Constr {
    schema: GenomeSchema,
    config: ConstrConfig,
}

impl Constr {
    pub fn new(schema: GenomeSchema, config: ConstrConfig) -> Self {
        Self { schema, config }
    }
}

impl Evaluator for Constr {
    fn evaluate(&self, genome: &[f64]) -> Outcome {
        if let Err(e) = self.schema.check(genome) {
            return Outcome::error(e.to_string());
        }
        simulate_cost(self.config.cost_ms);
        let ((f1, f2), constraints) = constr(genome[0], genome[1]);
        let violation: f64 = constraints.iter().map(|c| (-c).max(0.0)).sum();
        if violation > 0.0 {
            return Outcome::Infeasible {
                reason: format!(
                    "x2 + 9 x1 - 6 = {}, -x2 + 9 x1 - 1 = {}: both must be >= 0",
                    constraints[0], constraints[1]
                ),
                margin: -violation,
                diagnostics: vec![],
            };
        }
        BiObjectives { f1, f2 }.feasible(vec![])
    }
}

pub struct ConstrainedRastrigin {
    schema: GenomeSchema,
    config: RastriginConfig,
}

impl ConstrainedRastrigin {
    pub fn new(schema: GenomeSchema, config: RastriginConfig) -> Self {
        Self { schema, config }
    }
}

impl Evaluator for ConstrainedRastrigin {
    fn evaluate(&self, genome: &[f64]) -> Outcome {
        if let Err(e) = self.schema.check(genome) {
            return Outcome::error(e.to_string());
        }
        simulate_cost(self.config.cost_ms);
        let active: Vec<f64> = self
            .schema
            .canonical(genome)
            .into_iter()
            .flatten()
            .collect();
        let sum: f64 = active.iter().sum();
        let margin = sum - self.config.min_sum;
        let diagnostics = vec![("active_genes".to_string(), active.len() as f64)];
        if margin < 0.0 {
            return Outcome::Infeasible {
                reason: format!(
                    "sum of genes {sum} is below the minimum {}",
                    self.config.min_sum
                ),
                margin,
                diagnostics,
            };
        }
        RastriginObjectives {
            rastrigin: rastrigin(&active),
            sum,
        }
        .feasible(diagnostics)
    }
}

pub struct ConstrainedHimmelblau {
    schema: GenomeSchema,
    config: HimmelblauConfig,
}

impl ConstrainedHimmelblau {
    pub fn new(schema: GenomeSchema, config: HimmelblauConfig) -> Self {
        Self { schema, config }
    }
}

impl Evaluator for ConstrainedHimmelblau {
    fn evaluate(&self, genome: &[f64]) -> Outcome {
        if let Err(e) = self.schema.check(genome) {
            return Outcome::error(e.to_string());
        }
        simulate_cost(self.config.cost_ms);
        let (x, y) = (genome[0], genome[1]);
        let r = x.hypot(y);
        let margin = self.config.radius - r;
        if margin < 0.0 {
            return Outcome::Infeasible {
                reason: format!(
                    "point lies {r} from the origin, outside the radius {}",
                    self.config.radius
                ),
                margin,
                diagnostics: vec![],
            };
        }
        HimmelblauObjectives {
            himmelblau: himmelblau(x, y),
            radius: r,
        }
        .feasible(vec![])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::genome::GeneSpec;

    fn schema(n: usize, lower: f64, upper: f64) -> GenomeSchema {
        GenomeSchema::new(
            (0..n)
                .map(|i| GeneSpec::continuous(&format!("x{i}"), lower, upper))
                .collect(),
        )
        .unwrap()
    }

    #[test]
    fn rastrigin_known_values() {
        assert_eq!(rastrigin(&[0.0, 0.0, 0.0]), 0.0);
        // At integer points cos(2 pi k) = 1, so f = sum k^2.
        assert!((rastrigin(&[1.0, -2.0]) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn himmelblau_minima_are_zero() {
        for (x, y) in [
            (3.0, 2.0),
            (-2.805118, 3.131312),
            (-3.779310, -3.283186),
            (3.584428, -1.848126),
        ] {
            assert!(
                himmelblau(x, y) < 1e-9,
                "f({x}, {y}) = {}",
                himmelblau(x, y)
            );
        }
    }

    #[test]
    fn constraint_decides_feasibility() {
        let p = ConstrainedRastrigin::new(
            schema(3, -5.12, 5.12),
            RastriginConfig {
                min_sum: 1.0,
                cost_ms: 0,
            },
        );
        assert!(p.evaluate(&[1.0, 0.0, 0.0]).is_feasible());
        match p.evaluate(&[0.0, 0.0, 0.0]) {
            Outcome::Infeasible { margin, .. } => assert_eq!(margin, -1.0),
            other => panic!("expected infeasible, got {other:?}"),
        }
        let h = ConstrainedHimmelblau::new(
            schema(2, -5.0, 5.0),
            HimmelblauConfig {
                radius: 3.0,
                cost_ms: 0,
            },
        );
        assert!(!h.evaluate(&[3.0, 2.0]).is_feasible());
        assert!(h.evaluate(&[2.0, 2.0]).is_feasible());
    }

    #[test]
    fn zdt_and_constr_known_values() {
        // On the front (x_2.. = 0): ZDT1 f2 = 1 - sqrt(f1), ZDT2 1 - f1^2.
        assert_eq!(zdt(1, &[0.25, 0.0, 0.0]), (0.25, 0.5));
        assert_eq!(zdt(2, &[0.5, 0.0]), (0.5, 0.75));
        let (_, f2) = zdt(3, &[0.05, 0.0]);
        let expected = 1.0 - 0.05f64.sqrt() - 0.05 * (0.5 * PI).sin();
        assert!((f2 - expected).abs() < 1e-15);
        // Off the front g = 1 + 9 mean(x_2..): x = (1, 1, 1) gives g = 10.
        let (_, f2) = zdt(1, &[1.0, 1.0, 1.0]);
        assert!((f2 - 10.0 * (1.0 - 0.1f64.sqrt())).abs() < 1e-12);
        let ((f1, f2), c) = constr(0.5, 1.5);
        assert_eq!((f1, f2), (0.5, 5.0));
        assert_eq!(c, [0.0, 2.0]);
        let p = Constr::new(
            GenomeSchema::new(vec![
                GeneSpec::continuous("x1", 0.1, 1.0),
                GeneSpec::continuous("x2", 0.0, 5.0),
            ])
            .unwrap(),
            ConstrConfig::default(),
        );
        assert!(p.evaluate(&[0.5, 1.5]).is_feasible());
        match p.evaluate(&[0.2, 1.0]) {
            // g1 = 1 + 1.8 - 6 = -3.2, g2 = -1 + 1.8 - 1 = -0.2.
            Outcome::Infeasible { margin, .. } => assert!((margin + 3.4).abs() < 1e-12),
            other => panic!("expected infeasible, got {other:?}"),
        }
    }

    #[test]
    fn bad_genomes_give_error_outcomes() {
        let p = ConstrainedRastrigin::new(
            schema(2, -1.0, 1.0),
            RastriginConfig {
                min_sum: 0.0,
                cost_ms: 0,
            },
        );
        for genome in [vec![f64::NAN, 0.0], vec![0.0], vec![3.0, 0.0]] {
            assert!(matches!(p.evaluate(&genome), Outcome::Error { .. }));
        }
    }
}

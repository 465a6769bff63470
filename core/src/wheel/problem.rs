//! The wheel cross-section problem of the genetic algorithm as far as the physics exists:
//! genome x1..x4 (3.5.2.1) -> section -> modal analysis (3.5.2.2, 3.6) -> the NF-max
//! objective of Eq. 3.22, `Obj_NF = 1 / mean of the N_m natural frequencies` (each pair of
//! an n >= 1 mode counted twice, as the thesis's 3D mode count does), with the mean
//! frequency, the mass and the EN 13979-1 fatigue margin also recorded. The fatigue check
//! (3.4) is the death penalty: a wheel whose largest stress range reaches the permissible
//! range is infeasible, as is a genome that gives no buildable wheel. The sound power
//! objectives join this evaluator when they exist.

use crate::axisymmetric::Material;
use crate::evaluation::{Evaluator, Outcome};
use crate::wheel::fatigue::{FatigueConfig, fatigue_check};
use crate::wheel::modal::{ModalOptions, WheelModel};
use crate::wheel::section::{WheelError, WheelGenes, WheelTemplate};
use serde::{Deserialize, Serialize};

/// Objective names of [`WheelNaturalFrequencies`], in order.
pub const WHEEL_NF_OBJECTIVES: [&str; 4] =
    ["obj_nf", "mean_frequency_hz", "mass_kg", "fatigue_margin"];

/// Parameters of the wheel natural-frequency problem (all optional in a run config).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WheelProblemConfig {
    pub wheel: WheelTemplate,
    pub modal: ModalOptions,
    pub material: Option<Material>,
    pub fatigue: FatigueConfig,
}

impl WheelProblemConfig {
    /// Checks ranges; errors are `(field, message)` with the field as a config path.
    pub fn validate(&self) -> Result<(), (String, String)> {
        self.wheel
            .validate()
            .map_err(|m| ("problem.wheel_natural_frequencies.wheel".to_string(), m))?;
        self.modal
            .validate()
            .map_err(|m| ("problem.wheel_natural_frequencies.modal".to_string(), m))?;
        self.fatigue
            .validate()
            .map_err(|m| ("problem.wheel_natural_frequencies.fatigue".to_string(), m))?;
        if let Some(m) = &self.material {
            let ok = m.youngs_modulus.is_finite()
                && m.youngs_modulus > 0.0
                && m.density.is_finite()
                && m.density > 0.0
                && m.poisson_ratio.is_finite()
                && (-0.99..0.499).contains(&m.poisson_ratio);
            if !ok {
                return Err((
                    "problem.wheel_natural_frequencies.material".to_string(),
                    "youngs_modulus and density must be finite and > 0, poisson_ratio in [-0.99, 0.499)".to_string(),
                ));
            }
        }
        Ok(())
    }
}

/// Evaluates genomes `[x1, x2, x3, x4]` by their modal analysis.
pub struct WheelNaturalFrequencies {
    config: WheelProblemConfig,
    material: Material,
}

impl WheelNaturalFrequencies {
    pub fn new(config: WheelProblemConfig) -> Self {
        let material = config.material.unwrap_or_else(Material::steel);
        Self { config, material }
    }
}

impl Evaluator for WheelNaturalFrequencies {
    fn evaluate(&self, genome: &[f64]) -> Outcome {
        let genes = match WheelGenes::from_genome(genome) {
            Ok(genes) => genes,
            Err(e) => {
                return Outcome::Error {
                    message: e.to_string(),
                };
            }
        };
        let section = match self.config.wheel.build(&genes) {
            Ok(section) => section,
            Err(e @ (WheelError::Unbuildable(_) | WheelError::NotFinite { .. })) => {
                // No graded margin exists for geometry: -1 marks "not a wheel".
                return Outcome::Infeasible {
                    reason: e.to_string(),
                    margin: -1.0,
                    diagnostics: Vec::new(),
                };
            }
            Err(e) => {
                return Outcome::Error {
                    message: e.to_string(),
                };
            }
        };
        let mass = self.material.density * section.volume();
        let model = match WheelModel::new(&section, &self.material, &self.config.modal) {
            Ok(model) => model,
            Err(e) => {
                return Outcome::Error {
                    message: format!("modal analysis: {e}"),
                };
            }
        };
        let (solution, mut factors) = match model.solve_keeping_factors() {
            Ok(solved) => solved,
            Err(e) => {
                return Outcome::Error {
                    message: format!("modal analysis: {e}"),
                };
            }
        };
        // The death penalty (3.4), on the modal analysis's factorizations.
        let fatigue = match fatigue_check(&model, &mut factors, &self.config.fatigue) {
            Ok(fatigue) => fatigue,
            Err(e) => {
                return Outcome::Error {
                    message: format!("fatigue check: {e}"),
                };
            }
        };
        if !fatigue.feasible {
            let c = &fatigue.critical;
            return Outcome::Infeasible {
                reason: format!(
                    "EN 13979-1: stress range {:.1} MPa at (z, r) = ({:.4}, {:.4}) m ({}) reaches the permissible {:.0} MPa",
                    fatigue.max_range / 1e6,
                    c.point.0,
                    c.point.1,
                    self.config.fatigue.cases[c.case].name,
                    fatigue.permissible_range / 1e6
                ),
                margin: fatigue.margin - 1.0,
                diagnostics: vec![
                    ("fatigue_margin".into(), fatigue.margin),
                    ("mass_kg".into(), mass),
                ],
            };
        }
        // Mean over the N_m modes counted as in 3D (pairs twice), truncated to N_m.
        let wanted = match self.config.modal.modes {
            crate::wheel::modal::ModeSelection::Lowest { count } => count,
            crate::wheel::modal::ModeSelection::Below { .. } => usize::MAX,
        };
        let mut frequencies = Vec::new();
        for mode in &solution.modes {
            for _ in 0..mode.multiplicity {
                if frequencies.len() < wanted {
                    frequencies.push(mode.frequency_hz);
                }
            }
        }
        if frequencies.is_empty() {
            return Outcome::Error {
                message: "the modal analysis found no modes".into(),
            };
        }
        let mean = frequencies.iter().sum::<f64>() / frequencies.len() as f64;
        Outcome::Feasible {
            objectives: vec![1.0 / mean, mean, mass, fatigue.margin],
            diagnostics: vec![
                ("modes".into(), frequencies.len() as f64),
                ("first_frequency_hz".into(), frequencies[0]),
                ("stress_range_mpa".into(), fatigue.max_range / 1e6),
                ("critical_z_m".into(), fatigue.critical.point.0),
                ("critical_r_m".into(), fatigue.critical.point.1),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wheel::modal::ModeSelection;

    fn coarse() -> WheelNaturalFrequencies {
        WheelNaturalFrequencies::new(WheelProblemConfig {
            modal: ModalOptions {
                max_element_size: 0.014,
                max_harmonic: 8,
                modes: ModeSelection::Lowest { count: 20 },
                ..ModalOptions::default()
            },
            ..WheelProblemConfig::default()
        })
    }

    #[test]
    fn reference_genome_gives_the_nf_objective_and_the_mass() {
        let evaluator = coarse();
        let outcome = evaluator.evaluate(&WheelGenes::REFERENCE.to_genome());
        let Outcome::Feasible { objectives, .. } = &outcome else {
            panic!("{outcome:?}");
        };
        assert!((objectives[0] * objectives[1] - 1.0).abs() < 1e-12);
        assert!((objectives[2] / 285.92 - 1.0).abs() < 0.01);
        // The reference wheel passes EN 13979-1 (thesis: margin 1.03).
        assert!(
            objectives[3] > 1.0 && objectives[3] < 1.3,
            "{}",
            objectives[3]
        );
        // Deterministic: the same genome gives the same bits.
        assert_eq!(
            outcome,
            evaluator.evaluate(&WheelGenes::REFERENCE.to_genome())
        );
        // A smaller, thicker wheel is stiffer: higher mean frequency (the NF-max trend of
        // 4.4.2: x1 to its minimum, x3 to its maximum).
        let Outcome::Feasible {
            objectives: stiff, ..
        } = evaluator.evaluate(&[0.40, 0.0484, 0.1, -0.01])
        else {
            panic!("stiffer wheel infeasible");
        };
        assert!(
            stiff[1] > objectives[1],
            "{} vs {}",
            stiff[1],
            objectives[1]
        );
    }

    #[test]
    fn a_wheel_over_the_permissible_range_is_infeasible() {
        let mut evaluator = coarse();
        evaluator.config.fatigue.permissible_range = 200e6;
        match evaluator.evaluate(&WheelGenes::REFERENCE.to_genome()) {
            Outcome::Infeasible { reason, margin, .. } => {
                assert!(reason.starts_with("EN 13979-1"), "{reason}");
                assert!(margin < 0.0);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unbuildable_and_malformed_genomes_do_not_panic() {
        let evaluator = coarse();
        match evaluator.evaluate(&[0.15, 0.0427, 0.0681, 0.03]) {
            Outcome::Infeasible { reason, margin, .. } => {
                assert!(reason.contains("leaves no web"), "{reason}");
                assert_eq!(margin, -1.0);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(evaluator.evaluate(&[0.45]), Outcome::Error { .. }));
        assert!(matches!(
            evaluator.evaluate(&[f64::NAN, 0.04, 0.0, 0.0]),
            Outcome::Infeasible { .. }
        ));
    }
}

//! The wheel cross-section problem of the genetic algorithm (thesis 3.3.2): genome x1..x4
//! (3.5.2.1) -> section -> modal analysis (3.5.2.2, 3.6) -> EN 13979-1 fatigue check (3.4,
//! the death penalty: a wheel whose largest stress range reaches the permissible range is
//! infeasible, as is a genome that gives no buildable wheel) -> the objectives, all
//! recorded for every feasible design:
//!
//! * `obj_nf`: NF-max, Eq. 3.22, 1 / mean of the N_m natural frequencies [1/Hz] (each pair
//!   of an n >= 1 mode counted twice, as the thesis's 3D mode count does);
//! * `law_dba`: LAW-min, Eq. 3.21, the wheel's A-weighted sound power level on the
//!   config's track (Timoshenko or deformable; `crate::acoustics::wheel_noise`);
//! * `mean_frequency_hz`, `mass_kg`, `fatigue_margin` (Delta A_m / delta_sigma_c);
//! * `lat_dba`, `lar_dba`, `lasl_dba`: the total, rail and sleeper levels (2.6.2), which the
//!   wheel changes through the contact force.
//!
//! The track table, the rail and sleeper radiation forms and the roughness lines are
//! computed once, when the evaluator is built (once per worker and config, and cached per
//! process by track configuration).

use crate::acoustics::roughness::RoughnessSpectrum;
use crate::acoustics::track_noise::{Air, track_radiation};
use crate::acoustics::wheel_noise::{RollingConfig, RollingSetup, WheelNoise, wheel_noise};
use crate::axisymmetric::Material;
use crate::evaluation::{Evaluator, Outcome};
use crate::track::table::TrackError;
use crate::track::{TimoshenkoTrack, TrackConfig, TrackModel, track_table};
use crate::wheel::fatigue::{FatigueConfig, fatigue_check};
use crate::wheel::modal::{
    Factorizations, ModalError, ModalOptions, ModalSolution, Mode, WheelModel,
};
use crate::wheel::section::{WheelError, WheelGenes, WheelSection, WheelTemplate};
use serde::{Deserialize, Serialize};

/// Objective names of [`WheelSectionEvaluator`], in order.
pub const WHEEL_OBJECTIVES: [&str; 8] = [
    "obj_nf",
    "law_dba",
    "mean_frequency_hz",
    "mass_kg",
    "fatigue_margin",
    "lat_dba",
    "lar_dba",
    "lasl_dba",
];

/// Parameters of the wheel section problem (all optional in a run config).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WheelProblemConfig {
    pub wheel: WheelTemplate,
    pub modal: ModalOptions,
    pub material: Option<Material>,
    pub fatigue: FatigueConfig,
    pub track: TrackConfig,
    pub rolling: RollingConfig,
    /// Wheel and rail roughness [(wavelength m, dB re 1 um)]; default: CNOSSOS-EU cast-iron
    /// block-braked wheel and the ISO 3095 rail limit (`crate::acoustics::roughness`).
    pub wheel_roughness: Option<RoughnessSpectrum>,
    pub rail_roughness: Option<RoughnessSpectrum>,
    /// Analysis grid [Hz]: first, last, step (thesis: 50, 5000, 1).
    pub frequency_grid: [f64; 3],
}

impl Default for WheelProblemConfig {
    fn default() -> Self {
        Self {
            wheel: WheelTemplate::default(),
            modal: ModalOptions::default(),
            material: None,
            fatigue: FatigueConfig::default(),
            track: TrackConfig::default(),
            rolling: RollingConfig::default(),
            wheel_roughness: None,
            rail_roughness: None,
            frequency_grid: [50.0, 5000.0, 1.0],
        }
    }
}

impl WheelProblemConfig {
    /// The analysis grid [Hz].
    pub fn grid(&self) -> Vec<f64> {
        let [first, last, step] = self.frequency_grid;
        let n = ((last - first) / step + 1e-9).floor() as usize + 1;
        (0..n).map(|i| first + i as f64 * step).collect()
    }

    /// Checks ranges; errors are `(field, message)` with the field as a config path.
    pub fn validate(&self) -> Result<(), (String, String)> {
        self.wheel
            .validate()
            .map_err(|m| ("problem.wheel_section.wheel".to_string(), m))?;
        self.modal
            .validate()
            .map_err(|m| ("problem.wheel_section.modal".to_string(), m))?;
        self.fatigue
            .validate()
            .map_err(|m| ("problem.wheel_section.fatigue".to_string(), m))?;
        if let Some(m) = &self.material {
            let ok = m.youngs_modulus.is_finite()
                && m.youngs_modulus > 0.0
                && m.density.is_finite()
                && m.density > 0.0
                && m.poisson_ratio.is_finite()
                && (-0.99..0.499).contains(&m.poisson_ratio);
            if !ok {
                return Err((
                    "problem.wheel_section.material".to_string(),
                    "youngs_modulus and density must be finite and > 0, poisson_ratio in [-0.99, 0.499)".to_string(),
                ));
            }
        }
        self.track
            .validate()
            .map_err(|e| (format!("problem.wheel_section.{}", e.field), e.message))?;
        self.rolling
            .validate()
            .map_err(|m| ("problem.wheel_section.rolling".to_string(), m))?;
        for (field, spectrum) in [
            ("wheel_roughness", &self.wheel_roughness),
            ("rail_roughness", &self.rail_roughness),
        ] {
            if let Some(spectrum) = spectrum {
                spectrum
                    .validate()
                    .map_err(|m| (format!("problem.wheel_section.{field}"), m))?;
            }
        }
        let [first, last, step] = self.frequency_grid;
        if !(first.is_finite()
            && first > 0.0
            && last >= first
            && step > 0.0
            && (last - first) / step <= 1e5)
        {
            return Err((
                "problem.wheel_section.frequency_grid".to_string(),
                format!(
                    "[{first}, {last}, {step}]: need 0 < first <= last, step > 0, at most 1e5 lines"
                ),
            ));
        }
        self.track
            .validate()
            .map_err(|e| (format!("problem.wheel_section.{}", e.field), e.message))?;
        // The beam's validity limit matters for the Timoshenko track only.
        if self.track.model == TrackModel::Timoshenko {
            TimoshenkoTrack::new(&self.track)
                .map_err(|e| (format!("problem.wheel_section.{}", e.field), e.message))?
                .check_frequency(last)
                .map_err(|e| {
                    (
                        "problem.wheel_section.frequency_grid".to_string(),
                        e.to_string(),
                    )
                })?;
        }
        Ok(())
    }
}

/// Evaluates genomes `[x1, x2, x3, x4]`.
pub struct WheelSectionEvaluator {
    config: WheelProblemConfig,
    material: Material,
    rolling: RollingSetup,
}

impl WheelSectionEvaluator {
    /// Builds the candidate-independent parts (track table, roughness lines); the config
    /// must have been validated.
    pub fn new(config: WheelProblemConfig) -> Result<Self, (String, String)> {
        config.validate()?;
        let material = config.material.unwrap_or_else(Material::steel);
        let grid = config.grid();
        let blame = |e: TrackError| {
            let field = match e {
                TrackError::Validity(_) => "problem.wheel_section.frequency_grid".to_string(),
                _ => format!("problem.wheel_section.{}", e.field()),
            };
            (field, e.to_string())
        };
        let track = track_table(&config.track, &grid).map_err(blame)?;
        let air = Air {
            density: config.rolling.air_density,
            sound_speed: config.rolling.sound_speed,
        };
        let radiation = track_radiation(&config.track, air, &grid).map_err(blame)?;
        let wheel = config
            .wheel_roughness
            .clone()
            .unwrap_or_else(RoughnessSpectrum::cnossos_cast_iron_wheel);
        let rail = config
            .rail_roughness
            .clone()
            .unwrap_or_else(RoughnessSpectrum::iso3095_rail_limit);
        let rolling = RollingSetup::new(
            config.rolling.clone(),
            track,
            radiation,
            config.track.rail.head_transverse_radius,
            &wheel,
            &rail,
            &material,
        );
        Ok(Self {
            config,
            material,
            rolling,
        })
    }
}

/// A design through its modal analysis: the section, the model, the modes and the
/// factorizations (for the static load cases).
type Analysed = (WheelSection, WheelModel, ModalSolution, Factorizations);

impl WheelSectionEvaluator {
    /// Section and modal analysis of a genome, or the outcome that ends its evaluation
    /// (unbuildable: infeasible; a numerical failure: error).
    fn modal_analysis(&self, genome: &[f64]) -> Result<Analysed, Outcome> {
        let genes = WheelGenes::from_genome(genome).map_err(|e| Outcome::Error {
            message: e.to_string(),
        })?;
        let section = match self.config.wheel.build(&genes) {
            Ok(section) => section,
            Err(e @ (WheelError::Unbuildable(_) | WheelError::NotFinite { .. })) => {
                // No graded margin exists for geometry: -1 marks "not a wheel".
                return Err(Outcome::Infeasible {
                    reason: e.to_string(),
                    margin: -1.0,
                    diagnostics: Vec::new(),
                });
            }
            Err(e) => {
                return Err(Outcome::Error {
                    message: e.to_string(),
                });
            }
        };
        let failed = |e: ModalError| Outcome::Error {
            message: format!("modal analysis: {e}"),
        };
        let model =
            WheelModel::new(&section, &self.material, &self.config.modal).map_err(failed)?;
        let (solution, factors) = model.solve_keeping_factors().map_err(failed)?;
        Ok((section, model, solution, factors))
    }

    /// The wheel's modes and sound power spectrum of a genome (for reports), without the
    /// fatigue check; `Err` carries the reason it has none.
    pub fn wheel_noise_of(
        &self,
        genome: &[f64],
    ) -> Result<(WheelSection, Vec<Mode>, WheelNoise), String> {
        let (section, _, solution, _) =
            self.modal_analysis(genome)
                .map_err(|outcome| match outcome {
                    Outcome::Infeasible { reason, .. } => reason,
                    Outcome::Error { message } => message,
                    Outcome::Feasible { .. } => "feasible".into(),
                })?;
        let noise = wheel_noise(&self.rolling, &section, &solution.modes);
        Ok((section, solution.modes, noise))
    }
}

impl Evaluator for WheelSectionEvaluator {
    fn evaluate(&self, genome: &[f64]) -> Outcome {
        let (section, model, solution, mut factors) = match self.modal_analysis(genome) {
            Ok(analysed) => analysed,
            Err(outcome) => return outcome,
        };
        let mass = self.material.density * section.volume();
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
        let noise = wheel_noise(&self.rolling, &section, &solution.modes);
        if !noise.law.is_finite() {
            return Outcome::Error {
                message: format!("the wheel's sound power is not finite ({})", noise.law),
            };
        }
        Outcome::Feasible {
            objectives: vec![
                1.0 / mean,
                noise.law,
                mean,
                mass,
                fatigue.margin,
                noise.lat,
                noise.lar,
                noise.lasl,
            ],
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

    fn coarse() -> WheelSectionEvaluator {
        WheelSectionEvaluator::new(WheelProblemConfig {
            modal: ModalOptions {
                max_element_size: 0.014,
                max_harmonic: 8,
                modes: ModeSelection::Lowest { count: 20 },
                ..ModalOptions::default()
            },
            ..WheelProblemConfig::default()
        })
        .unwrap()
    }

    #[test]
    fn reference_genome_gives_the_nf_objective_and_the_mass() {
        let evaluator = coarse();
        let outcome = evaluator.evaluate(&WheelGenes::REFERENCE.to_genome());
        let Outcome::Feasible { objectives, .. } = &outcome else {
            panic!("{outcome:?}");
        };
        // obj_nf, law_dba, mean_frequency_hz, mass_kg, fatigue_margin.
        assert!((objectives[0] * objectives[2] - 1.0).abs() < 1e-12);
        // L_A,W near the thesis's 101.29 dB(A) (other roughness: a plausibility band).
        assert!(
            objectives[1] > 90.0 && objectives[1] < 110.0,
            "{}",
            objectives[1]
        );
        assert!((objectives[3] / 285.92 - 1.0).abs() < 0.01);
        // The reference wheel passes EN 13979-1 (thesis: margin 1.03).
        assert!(
            objectives[4] > 1.0 && objectives[4] < 1.3,
            "{}",
            objectives[4]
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
            stiff[2] > objectives[2],
            "{} vs {}",
            stiff[2],
            objectives[2]
        );
        // And quieter, as the thesis's LAW-min designs (small radius, thick web, large
        // fillet, straight web; 4.4.2).
        assert!(
            stiff[1] < objectives[1] - 1.0,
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

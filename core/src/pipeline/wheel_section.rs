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
use crate::acoustics::wheel_noise::{RollingConfig, RollingSetup, WheelNoise};
use crate::evaluation::{EvaluationLimits, Evaluator, Objectives, Outcome};
use crate::fe::material::Material;
use crate::field::FieldError;
use crate::genome::GenomeSchema;
use crate::pipeline::analysis::{ModalAnalysis, WheelAnalysis};
use crate::track::{TimoshenkoTrack, TrackConfig, TrackModel};
use crate::wheel::fatigue::FatigueConfig;
use crate::wheel::modal::{ModalOptions, Mode, ModeSelection};
use crate::wheel::section::{WheelError, WheelGenes, WheelSection, WheelTemplate};
use serde::{Deserialize, Serialize};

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

    /// Checks ranges; errors name the field as a path within the problem's table
    /// (`modal.max_element_size`, `track.rail.density`).
    pub fn validate(&self) -> Result<(), FieldError> {
        self.wheel.validate().map_err(|e| e.within("wheel"))?;
        self.modal.validate().map_err(|e| e.within("modal"))?;
        self.fatigue.validate().map_err(|e| e.within("fatigue"))?;
        if let Some(material) = &self.material {
            material.validate().map_err(|e| e.within("material"))?;
        }
        self.track.validate()?;
        self.rolling.validate().map_err(|e| e.within("rolling"))?;
        for (field, spectrum) in [
            ("wheel_roughness", &self.wheel_roughness),
            ("rail_roughness", &self.rail_roughness),
        ] {
            if let Some(spectrum) = spectrum {
                spectrum.validate().map_err(|e| e.within(field))?;
            }
        }
        let [first, last, step] = self.frequency_grid;
        if !(first.is_finite()
            && first > 0.0
            && last >= first
            && step > 0.0
            && (last - first) / step <= 1e5)
        {
            return Err(FieldError::new(
                "frequency_grid",
                format!(
                    "[{first}, {last}, {step}]: need 0 < first <= last, step > 0, at most 1e5 lines"
                ),
            ));
        }
        // The beam's validity limit matters for the Timoshenko track only.
        if self.track.model == TrackModel::Timoshenko {
            TimoshenkoTrack::new(&self.track)?
                .check_frequency(last)
                .map_err(|e| FieldError::new("frequency_grid", e.to_string()))?;
        }
        Ok(())
    }
}

impl WheelProblemConfig {
    /// The most elements a mesh of any design within the genes' bounds is expected to have:
    /// the largest estimate over the corners and the centre of the bounds that give a
    /// buildable wheel (the reference wheel if none does).
    pub fn largest_mesh_estimate(&self, genes: &GenomeSchema) -> usize {
        let Ok(analysis) = WheelAnalysis::new(self.clone()) else {
            return 0;
        };
        let bounds: Vec<(f64, f64)> = genes.genes.iter().map(|g| (g.lower, g.upper)).collect();
        let mut designs: Vec<Vec<f64>> = vec![WheelGenes::REFERENCE.to_genome().to_vec()];
        if bounds.len() == 4 {
            designs.push(bounds.iter().map(|(l, u)| 0.5 * (l + u)).collect());
            for corner in 0..16 {
                designs.push(
                    (0..4)
                        .map(|k| {
                            if corner >> k & 1 == 1 {
                                bounds[k].1
                            } else {
                                bounds[k].0
                            }
                        })
                        .collect(),
                );
            }
        }
        designs
            .iter()
            .filter_map(|genome| WheelGenes::from_genome(genome).ok())
            .filter_map(|genes| analysis.section(&genes).ok())
            .map(|section| analysis.estimated_elements(&section))
            .max()
            .unwrap_or(0)
    }
}

/// The objectives of a feasible wheel design, named where they are produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelObjectives {
    pub obj_nf: f64,
    pub law_dba: f64,
    pub mean_frequency_hz: f64,
    pub mass_kg: f64,
    pub fatigue_margin: f64,
    pub lat_dba: f64,
    pub lar_dba: f64,
    pub lasl_dba: f64,
}

impl Objectives for WheelObjectives {
    fn named(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("obj_nf", self.obj_nf),
            ("law_dba", self.law_dba),
            ("mean_frequency_hz", self.mean_frequency_hz),
            ("mass_kg", self.mass_kg),
            ("fatigue_margin", self.fatigue_margin),
            ("lat_dba", self.lat_dba),
            ("lar_dba", self.lar_dba),
            ("lasl_dba", self.lasl_dba),
        ]
    }
}

/// Evaluates genomes `[x1, x2, x3, x4]`.
pub struct WheelSectionEvaluator {
    analysis: WheelAnalysis,
    rolling: RollingSetup,
}

impl WheelSectionEvaluator {
    /// Builds the candidate-independent parts (track table, radiation forms, roughness
    /// lines); errors name the field within the problem's table.
    pub fn new(config: WheelProblemConfig, limits: EvaluationLimits) -> Result<Self, FieldError> {
        let analysis = WheelAnalysis::new(config)?.with_limits(limits);
        let rolling = analysis.rolling_setup(&analysis.config().grid())?;
        Ok(Self { analysis, rolling })
    }
}

/// A design through its modal analysis, or the outcome that ends its evaluation.
type Analysed = (WheelSection, ModalAnalysis);

impl WheelSectionEvaluator {
    /// Section and modal analysis of a genome, or the outcome that ends its evaluation
    /// (unbuildable: infeasible; a numerical failure: error).
    fn modal_analysis(&self, genome: &[f64]) -> Result<Analysed, Outcome> {
        let genes = WheelGenes::from_genome(genome).map_err(|e| Outcome::Error {
            message: e.to_string(),
        })?;
        let section = match self.analysis.section(&genes) {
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
        let analysed = self
            .analysis
            .modal_analysis(&section)
            .map_err(|e| Outcome::Error {
                message: format!("modal analysis: {e}"),
            })?;
        Ok((section, analysed))
    }

    /// The wheel's modes and sound power spectrum of a genome (for reports), without the
    /// fatigue check; `Err` carries the reason it has none.
    pub fn wheel_noise_of(
        &self,
        genome: &[f64],
    ) -> Result<(WheelSection, Vec<Mode>, WheelNoise), String> {
        let (section, analysed) = self
            .modal_analysis(genome)
            .map_err(|outcome| match outcome {
                Outcome::Infeasible { reason, .. } => reason,
                Outcome::Error { message } => message,
                Outcome::Feasible { .. } => "feasible".into(),
            })?;
        let modes = analysed.solution.modes;
        let noise = self.analysis.noise(&self.rolling, &section, &modes);
        Ok((section, modes, noise))
    }
}

impl Evaluator for WheelSectionEvaluator {
    fn evaluate(&self, genome: &[f64]) -> Outcome {
        let (section, analysed) = match self.modal_analysis(genome) {
            Ok(analysed) => analysed,
            Err(outcome) => return outcome,
        };
        let ModalAnalysis {
            model,
            solution,
            mut factors,
        } = analysed;
        let mass = self.analysis.mass(&section);
        let config = self.analysis.config();
        // The death penalty (3.4), on the modal analysis's factorizations.
        let fatigue = match self.analysis.fatigue(&model, &mut factors) {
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
                    config.fatigue.cases[c.case].name,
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
        let wanted = match config.modal.modes {
            ModeSelection::Lowest { count } => count,
            ModeSelection::Below { .. } => usize::MAX,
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
        let noise = self
            .analysis
            .noise(&self.rolling, &section, &solution.modes);
        if !noise.law.is_finite() {
            return Outcome::Error {
                message: format!("the wheel's sound power is not finite ({})", noise.law),
            };
        }
        let objectives = WheelObjectives {
            obj_nf: 1.0 / mean,
            law_dba: noise.law,
            mean_frequency_hz: mean,
            mass_kg: mass,
            fatigue_margin: fatigue.margin,
            lat_dba: noise.lat,
            lar_dba: noise.lar,
            lasl_dba: noise.lasl,
        };
        objectives.feasible(vec![
            ("modes".into(), frequencies.len() as f64),
            ("first_frequency_hz".into(), frequencies[0]),
            ("stress_range_mpa".into(), fatigue.max_range / 1e6),
            ("critical_z_m".into(), fatigue.critical.point.0),
            ("critical_r_m".into(), fatigue.critical.point.1),
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coarse_config() -> WheelProblemConfig {
        WheelProblemConfig {
            modal: ModalOptions {
                max_element_size: 0.014,
                max_harmonic: 8,
                modes: ModeSelection::Lowest { count: 20 },
                ..ModalOptions::default()
            },
            ..WheelProblemConfig::default()
        }
    }

    fn coarse() -> WheelSectionEvaluator {
        WheelSectionEvaluator::new(coarse_config(), EvaluationLimits::default()).unwrap()
    }

    #[test]
    fn a_mesh_over_the_element_cap_is_an_error_before_it_is_made() {
        let config = coarse_config();
        let reference = WheelGenes::REFERENCE.to_genome();
        let analysis = WheelAnalysis::new(config.clone()).unwrap();
        let section = analysis.section(&WheelGenes::REFERENCE).unwrap();
        let estimated = analysis.estimated_elements(&section);
        let actual = analysis.model(&section).unwrap().mesh().elements.len();
        // The estimate is a slight overestimate of the mesh the analysis makes.
        assert!(
            estimated >= actual && 10 * estimated < 13 * actual,
            "{estimated} vs {actual}"
        );
        let capped = EvaluationLimits {
            max_mesh_elements: actual / 2,
        };
        let evaluator = WheelSectionEvaluator::new(config.clone(), capped).unwrap();
        match evaluator.evaluate(&reference) {
            Outcome::Error { message } => {
                assert!(message.contains("--max-mesh-elements"), "{message}")
            }
            other => panic!("{other:?}"),
        }
        // Over the genes' bounds the largest design needs at least the reference's mesh.
        let genes = GenomeSchema::new(
            ["x1", "x2", "x3", "x4"]
                .iter()
                .zip([(0.40, 0.50), (0.0364, 0.0484), (-0.1, 0.1), (-0.27, 0.27)])
                .map(|(name, (lower, upper))| crate::genome::GeneSpec {
                    name: name.to_string(),
                    lower,
                    upper,
                    integer: false,
                    active_when: None,
                })
                .collect(),
        )
        .unwrap();
        assert!(config.largest_mesh_estimate(&genes) >= estimated);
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
        let mut config = coarse_config();
        config.fatigue.permissible_range = 200e6;
        let evaluator = WheelSectionEvaluator::new(config, EvaluationLimits::default()).unwrap();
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

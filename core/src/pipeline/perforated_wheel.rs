//! The perforation-scheme problem of the genetic algorithm (thesis 3.3.1, Table 3.1, 4.3):
//! genome `n_layer` + (N_l, X_l, R_l) per layer -> scheme (infeasible with its reason when
//! holes touch each other or come closer than the ligament to the fillets: the death
//! penalty) -> the 3D modal analysis by cyclic symmetry (`crate::perforated`) and, on its
//! factorizations, the EN 13979-1 fatigue check at load positions every 5 degrees
//! (`crate::perforated::fatigue`; a stress range at or above the permissible one is the
//! death penalty, with its point and case) -> the time-domain response to the study's
//! fixed contact force and the sound power with radiation efficiency 1
//! (`crate::acoustics::perforated_noise`) -> the objectives, all recorded for every
//! feasible design:
//!
//! * `law_dba`: L_A,W (Eq. 3.21) of the A-weighted bands 17-37;
//! * `mass_kg`: the perforated wheel's mass;
//! * `modes`: the number of modes below 6 kHz (N_m of 3.3.1, a pair counted twice);
//! * `fatigue_margin`: Delta A_m / delta_sigma_c.
//!
//! and as diagnostics the band levels (`swl_a_<band>`), the three modes with the largest
//! shares (`mode<k>_hz`, `mode<k>_harmonic`, `mode<k>_share`, as Tables 4.4, 4.6) and the
//! fatigue check's critical point (`stress_range_mpa`, `critical_z_m`, `critical_r_m`,
//! `critical_angle_deg`, `critical_load_angle_deg`).
//!
//! The genes, in this order: `n_layer` (integer, 1 to at most 3), then per layer l = 1..
//! the hole count `N_l` (integer), the hole-centre position `X_l` and the hole radius `R_l`
//! [m], each active when `n_layer >= l`. Table 3.1 gives each layer's X band by the number
//! of layers (`crate::perforated::scheme::centre_radius_bounds`); so that one genome spans
//! every layer count, `X_l` is the position within its band, 0 at the inner end and 1 at
//! the outer: `X = X_min + X_l (X_max - X_min)`.
//!
//! The contact force is built once per evaluator (once per worker and config) and cached per
//! process by its inputs, so every worker of a run applies the same signal. With
//! `force.realisations` R > 1 every design is driven by R signals of the same spectrum
//! (phases from seeds `force.seed` to `force.seed + R - 1`) and `law_dba` is the L_A,W of
//! the mean band powers, the expected sound power of a random-phase roughness; each
//! realisation's L_A,W is recorded as `law_dba_seed<s>` and their range as
//! `law_dba_range`. With `force.coupling = "each_design"` the roughness is coupled to each
//! design's own point receptance (its 3D modes, `acoustics::perforated_noise::
//! design_receptance_terms`) instead of the base wheel's, and the design's force is
//! recorded as `force_rms_n`, beside the design's L_A,W under the base wheel's force
//! (`law_dba_base_wheel_force`, its mean; `law_dba_base_wheel_force_seed<s>`, the first
//! realisation's, the thesis's one-signal objective).

use crate::acoustics::contact_force::{
    ContactForce, ContactForceConfig, ContactForceLines, ForceCoupling, contact_force_lines,
};
use crate::acoustics::perforated_noise::{
    PerforatedNoise, PerforatedNoiseOptions, design_receptance_terms, mean_over_realisations,
    perforated_noise,
};
use crate::acoustics::wheel_noise::modal_receptance;
use crate::evaluation::{Evaluator, Objectives, Outcome};
use crate::fe::material::Material;
use crate::field::FieldError;
use crate::genome::GenomeSchema;
use crate::perforated::base::{BaseWeb, BaseWheel};
use crate::perforated::scheme::{
    HOLE_COUNT_BOUNDS, LAYER_BOUNDS, PerforationScheme, centre_radius_bounds,
};
use crate::perforated::{PerforatedError, PerforatedModalOptions, PerforatedModes};
use crate::track::table::ProcessCache;
use crate::wheel::fatigue::FatigueConfig;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Parameters of the perforation problem (all optional in a run config).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerforatedProblemConfig {
    /// The base wheel: `straight` or `curved` web (docs/perforated-wheel.md).
    pub web: BaseWeb,
    pub modal: PerforatedModalOptions,
    pub force: ContactForceConfig,
    pub noise: PerforatedNoiseOptions,
    /// The EN 13979-1 check (thesis 3.4; load positions `position_step_deg` over
    /// `position_span_deg`).
    pub fatigue: FatigueConfig,
    pub material: Option<Material>,
}

impl Default for PerforatedProblemConfig {
    fn default() -> Self {
        Self {
            web: BaseWeb::Straight,
            modal: PerforatedModalOptions::default(),
            force: ContactForceConfig::default(),
            noise: PerforatedNoiseOptions::default(),
            fatigue: FatigueConfig::default(),
            material: None,
        }
    }
}

impl PerforatedProblemConfig {
    /// Checks every table; errors name the field within the problem's table.
    pub fn validate(&self) -> Result<(), FieldError> {
        self.modal.validate().map_err(|e| e.within("modal"))?;
        self.force.validate().map_err(|e| e.within("force"))?;
        self.noise.validate().map_err(|e| e.within("noise"))?;
        self.fatigue.validate().map_err(|e| e.within("fatigue"))?;
        if let Some(m) = &self.material {
            m.validate().map_err(|e| e.within("material"))?;
        }
        Ok(())
    }
}

/// Checks that `genes` are the layout this problem decodes (see the module documentation);
/// errors name the gene as `genes[i].field`.
pub fn check_genes(genes: &GenomeSchema) -> Result<(), FieldError> {
    let gene = |i: usize, field: &str, message: String| {
        FieldError::new(format!("genes[{i}].{field}"), message)
    };
    let Some(count) = genes.genes.first() else {
        return Err(FieldError::new(
            "genes",
            "perforated_wheel needs n_layer and three genes per layer",
        ));
    };
    let most = count.upper.round() as usize;
    if !count.integer
        || count.active_when.is_some()
        || count.lower < LAYER_BOUNDS.0 as f64
        || count.upper > LAYER_BOUNDS.1 as f64
    {
        return Err(gene(
            0,
            "upper",
            format!(
                "the first gene is n_layer: an integer gene within {}..={}, always active",
                LAYER_BOUNDS.0, LAYER_BOUNDS.1
            ),
        ));
    }
    if genes.len() != 1 + 3 * most {
        return Err(FieldError::new(
            "genes",
            format!(
                "perforated_wheel with n_layer up to {most} takes {} genes (n_layer, then N, X, R per layer), got {}",
                1 + 3 * most,
                genes.len()
            ),
        ));
    }
    for l in 0..most {
        for (k, (what, integer, lower, upper)) in [
            (
                "N (hole count)",
                true,
                f64::from(HOLE_COUNT_BOUNDS.0),
                f64::from(HOLE_COUNT_BOUNDS.1),
            ),
            ("X (position in the layer's band)", false, 0.0, 1.0),
            ("R (hole radius, m)", false, 0.0, 0.2),
        ]
        .into_iter()
        .enumerate()
        {
            let i = 1 + 3 * l + k;
            let g = &genes.genes[i];
            if g.integer != integer || g.lower < lower || g.upper > upper {
                return Err(gene(
                    i,
                    "upper",
                    format!(
                        "gene {i} is layer {}'s {what}: {}within {lower}..={upper}",
                        l + 1,
                        if integer { "an integer gene " } else { "" }
                    ),
                ));
            }
            let active = g
                .active_when
                .as_ref()
                .is_some_and(|a| a.gene == count.name && a.at_least == (l + 1) as f64);
            if !active && (l > 0 || g.active_when.is_some()) {
                return Err(gene(
                    i,
                    "active_when",
                    format!(
                        "layer {}'s genes are active when {} >= {}",
                        l + 1,
                        count.name,
                        l + 1
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The scheme of a genome (default phases), or why it has none.
pub fn decode(genome: &[f64]) -> Result<PerforationScheme, String> {
    let Some(&count) = genome.first() else {
        return Err("an empty genome".into());
    };
    let layers = count.round() as usize;
    if !(LAYER_BOUNDS.0..=LAYER_BOUNDS.1).contains(&layers) || genome.len() < 1 + 3 * layers {
        return Err(format!("n_layer = {count} with {} genes", genome.len()));
    }
    let values: Vec<(u32, f64, f64)> = (0..layers)
        .map(|l| {
            let (lo, hi) = centre_radius_bounds(layers, l).expect("a layer within the bounds");
            let g = &genome[1 + 3 * l..4 + 3 * l];
            (g[0].round() as u32, lo + g[1] * (hi - lo), g[2])
        })
        .collect();
    Ok(PerforationScheme::with_default_phases(&values))
}

/// The objectives of a feasible perforated design.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PerforatedObjectives {
    pub law_dba: f64,
    pub mass_kg: f64,
    pub modes: f64,
    pub fatigue_margin: f64,
}

impl Objectives for PerforatedObjectives {
    fn named(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("law_dba", self.law_dba),
            ("mass_kg", self.mass_kg),
            ("modes", self.modes),
            ("fatigue_margin", self.fatigue_margin),
        ]
    }
}

/// A study's force: its lines (to couple to a design) and their realisations on the base
/// wheel.
struct StudyForce {
    lines: ContactForceLines,
    base_wheel: Vec<ContactForce>,
}

/// Forces kept per process (one per study config; 0.5 MB per realisation at the
/// defaults).
static FORCES: ProcessCache<StudyForce> = ProcessCache::new(4);

/// Evaluates perforation genomes.
pub struct PerforatedWheelEvaluator {
    config: PerforatedProblemConfig,
    base: BaseWheel,
    material: Material,
    force: Arc<StudyForce>,
}

impl PerforatedWheelEvaluator {
    /// Builds the base wheel and the contact force; errors name the field within the
    /// problem's table.
    pub fn new(config: PerforatedProblemConfig) -> Result<Self, FieldError> {
        config.validate()?;
        let material = config.material.unwrap_or_else(Material::steel);
        let base =
            BaseWheel::template(config.web).map_err(|e| FieldError::new("web", e.to_string()))?;
        let force = FORCES
            .get_or_compute(
                format!("{:?}|{:?}|{material:?}", config.force, config.web),
                || {
                    contact_force_lines(&config.force, &base.section, &material).map(|lines| {
                        StudyForce {
                            base_wheel: lines.realisations(&config.force),
                            lines,
                        }
                    })
                },
            )
            .map_err(|e| FieldError::new("force", e.to_string()))?;
        Ok(Self {
            config,
            base,
            material,
            force,
        })
    }

    /// The force on the base wheel (the first realisation: the configured seed); every
    /// design's unless `force.coupling = "each_design"`.
    pub fn force(&self) -> &ContactForce {
        &self.force.base_wheel[0]
    }

    /// The sound power of `modes` averaged over `forces` (mean band powers) and each
    /// force's L_A,W; errors as the outcome's message.
    fn mean_noise(
        &self,
        modes: &PerforatedModes,
        forces: &[ContactForce],
    ) -> Result<(PerforatedNoise, Vec<f64>), String> {
        let noises = forces
            .iter()
            .map(|force| perforated_noise(modes, &self.base, force, &self.config.noise))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("sound power: {e}"))?;
        let laws = noises.iter().map(|n| n.law).collect();
        match mean_over_realisations(&noises) {
            Some(noise) if noise.law.is_finite() => Ok((noise, laws)),
            Some(noise) => Err(format!(
                "the wheel's sound power is not finite ({})",
                noise.law
            )),
            None => Err("no realisation of the contact force".into()),
        }
    }
}

impl Evaluator for PerforatedWheelEvaluator {
    fn evaluate(&self, genome: &[f64]) -> Outcome {
        let scheme = match decode(genome) {
            Ok(scheme) => scheme,
            Err(message) => return Outcome::error(message),
        };
        let computed = PerforatedModes::compute_with_fatigue(
            &self.base,
            &scheme,
            &self.material,
            &self.config.modal,
            &self.config.fatigue,
        );
        let (modes, fatigue) = match computed {
            Ok(solved) => solved,
            Err(PerforatedError::Scheme(reason)) => {
                // No graded margin for geometry: -1 marks "not a wheel".
                return Outcome::Infeasible {
                    reason: reason.to_string(),
                    margin: -1.0,
                    diagnostics: Vec::new(),
                };
            }
            Err(e) => return Outcome::error(format!("modal analysis: {e}")),
        };
        let volume = modes.sector.mesh.volume() * f64::from(modes.sector.sectors);
        let mass = volume * self.material.density;
        let critical = &fatigue.critical;
        if !fatigue.feasible {
            return Outcome::Infeasible {
                reason: format!(
                    "EN 13979-1: stress range {:.1} MPa at (z, r) = ({:.4}, {:.4}) m, {:.1} degrees ({}, load at {:.1} degrees) reaches the permissible {:.0} MPa",
                    fatigue.max_range / 1e6,
                    critical.point.0,
                    critical.point.1,
                    critical.angle_deg,
                    self.config.fatigue.cases[critical.case].name,
                    critical.load_angle_deg,
                    fatigue.permissible_range / 1e6
                ),
                margin: fatigue.margin - 1.0,
                diagnostics: vec![
                    ("fatigue_margin".into(), fatigue.margin),
                    ("mass_kg".into(), mass),
                ],
            };
        }
        let design_forces;
        let forces = match self.config.force.coupling {
            ForceCoupling::BaseWheel => &self.force.base_wheel,
            ForceCoupling::EachDesign => {
                let terms = match design_receptance_terms(
                    &modes,
                    &self.base,
                    &self.config.force.wheel_modal.damping,
                ) {
                    Ok(terms) => terms,
                    Err(e) => return Outcome::error(format!("the design's receptance: {e}")),
                };
                design_forces = self
                    .force
                    .lines
                    .coupled_to(|omega| modal_receptance(terms.iter().copied(), omega))
                    .realisations(&self.config.force);
                &design_forces
            }
        };
        let (noise, realised_laws) = match self.mean_noise(&modes, forces) {
            Ok(noise) => noise,
            Err(message) => return Outcome::error(message),
        };
        let count: usize = modes.modes.iter().map(|m| if m.pair { 2 } else { 1 }).sum();
        let objectives = PerforatedObjectives {
            law_dba: noise.law,
            mass_kg: mass,
            modes: count as f64,
            fatigue_margin: fatigue.margin,
        };
        let mut diagnostics: Vec<(String, f64)> = noise
            .bands
            .iter()
            .zip(&noise.swl_a)
            .map(|(b, l)| (format!("swl_a_{b}"), *l))
            .collect();
        for (k, (i, share)) in noise.dominant_modes(3).into_iter().enumerate() {
            let mode = &modes.modes[i];
            diagnostics.push((format!("mode{}_hz", k + 1), mode.frequency_hz));
            diagnostics.push((format!("mode{}_harmonic", k + 1), f64::from(mode.harmonic)));
            diagnostics.push((format!("mode{}_share", k + 1), share));
        }
        if realised_laws.len() > 1 {
            for (r, law) in realised_laws.iter().enumerate() {
                let seed = self.config.force.seed.wrapping_add(r as u64);
                diagnostics.push((format!("law_dba_seed{seed}"), *law));
            }
            let (low, high) = realised_laws
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &l| {
                    (lo.min(l), hi.max(l))
                });
            diagnostics.push(("law_dba_range".into(), high - low));
        }
        if self.config.force.coupling == ForceCoupling::EachDesign {
            diagnostics.push(("force_rms_n".into(), forces[0].rms()));
            // The same design under the base wheel's force, for comparison.
            let (fixed, fixed_laws) = match self.mean_noise(&modes, &self.force.base_wheel) {
                Ok(noise) => noise,
                Err(message) => return Outcome::error(message),
            };
            diagnostics.push(("law_dba_base_wheel_force".into(), fixed.law));
            diagnostics.push((
                format!("law_dba_base_wheel_force_seed{}", self.config.force.seed),
                fixed_laws[0],
            ));
        }
        diagnostics.push(("sectors".into(), f64::from(modes.sector.sectors)));
        diagnostics.extend([
            ("stress_range_mpa".into(), fatigue.max_range / 1e6),
            ("critical_z_m".into(), critical.point.0),
            ("critical_r_m".into(), critical.point.1),
            ("critical_angle_deg".into(), critical.angle_deg),
            ("critical_load_angle_deg".into(), critical.load_angle_deg),
        ]);
        objectives.feasible(diagnostics)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acoustics::contact_force::tests::quick_config;
    use crate::genome::{Activation, GeneSpec};
    use crate::perforated::tests::coarse_options;

    /// The genes of the study configs, up to `layers` layers.
    fn genes(layers: usize) -> GenomeSchema {
        let gene = |name: String, lower: f64, upper: f64, integer: bool, layer: usize| GeneSpec {
            name,
            lower,
            upper,
            integer,
            active_when: (layer > 1).then(|| Activation {
                gene: "n_layer".into(),
                at_least: layer as f64,
            }),
        };
        let mut genes = vec![gene("n_layer".into(), 1.0, layers as f64, true, 0)];
        for l in 1..=layers {
            genes.push(gene(format!("N{l}"), 2.0, 16.0, true, l));
            genes.push(gene(format!("X{l}"), 0.0, 1.0, false, l));
            genes.push(gene(format!("R{l}"), 0.02, 0.045, false, l));
        }
        GenomeSchema { genes }
    }

    #[test]
    fn genomes_decode_into_table_3_1_bands_and_bad_layouts_are_named() {
        let one = decode(&[1.0, 6.0, 0.3, 0.03, 9.0, 0.5, 0.04]).unwrap();
        assert_eq!(one.layers.len(), 1);
        assert!((one.layers[0].centre_radius - 0.26).abs() < 1e-12);
        let two = decode(&[2.0, 8.0, 0.0, 0.03, 14.0, 1.0, 0.034]).unwrap();
        assert_eq!(two.layers[0].centre_radius, 0.2);
        assert_eq!(two.layers[1].centre_radius, 0.4);
        assert_eq!(two.layers[1].count, 14);
        let three = decode(&[3.0, 4.0, 0.5, 0.02, 4.0, 0.5, 0.02, 4.0, 0.5, 0.02]).unwrap();
        assert!((three.layers[1].centre_radius - 0.3005).abs() < 1e-12);
        assert!(decode(&[4.0, 6.0, 0.3, 0.03]).is_err());
        assert!(decode(&[2.0, 6.0, 0.3, 0.03]).is_err());
        for layers in 1..=3 {
            assert!(check_genes(&genes(layers)).is_ok());
        }
        let mut wrong = genes(2);
        wrong.genes.pop();
        assert_eq!(check_genes(&wrong).unwrap_err().field, "genes");
        let mut wrong = genes(2);
        wrong.genes[5].active_when = None;
        assert_eq!(
            check_genes(&wrong).unwrap_err().field,
            "genes[5].active_when"
        );
        let mut wrong = genes(1);
        wrong.genes[2].upper = 1.5;
        assert_eq!(check_genes(&wrong).unwrap_err().field, "genes[2].upper");
    }

    /// The recorded value `name` among `diagnostics`.
    fn diagnostic(diagnostics: &[(String, f64)], name: &str) -> f64 {
        diagnostics
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no diagnostic {name}"))
            .1
    }

    #[test]
    fn a_design_is_evaluated_and_touching_holes_are_infeasible() {
        let config = PerforatedProblemConfig {
            modal: coarse_options(1500.0, true),
            force: quick_config(),
            noise: PerforatedNoiseOptions {
                last_band: 36,
                ..PerforatedNoiseOptions::default()
            },
            ..PerforatedProblemConfig::default()
        };
        // A permissible range between this design's stress range and twice it: a
        // feasible design with its margin; below its range the death penalty, graded.
        let probe = PerforatedWheelEvaluator::new(PerforatedProblemConfig {
            fatigue: FatigueConfig {
                permissible_range: 1e10,
                ..FatigueConfig::default()
            },
            ..config.clone()
        })
        .unwrap();
        let Outcome::Feasible { diagnostics, .. } = probe.evaluate(&[1.0, 6.0, 0.3, 0.03]) else {
            panic!("feasible under any stress");
        };
        let range = diagnostics
            .iter()
            .find(|(n, _)| n == "stress_range_mpa")
            .unwrap()
            .1
            * 1e6;
        assert!((100e6..2000e6).contains(&range), "{range}");
        let with_permissible = |permissible_range: f64| PerforatedProblemConfig {
            fatigue: FatigueConfig {
                permissible_range,
                ..FatigueConfig::default()
            },
            ..config.clone()
        };
        match PerforatedWheelEvaluator::new(with_permissible(0.8 * range))
            .unwrap()
            .evaluate(&[1.0, 6.0, 0.3, 0.03])
        {
            Outcome::Infeasible { reason, margin, .. } => {
                assert!(reason.starts_with("EN 13979-1"), "{reason}");
                assert!((margin + 0.2).abs() < 1e-9, "{margin}");
            }
            other => panic!("{other:?}"),
        }
        let config = with_permissible(1.6 * range);
        let evaluator = PerforatedWheelEvaluator::new(config.clone()).unwrap();
        let unperforated_mass = {
            let base = BaseWheel::template(BaseWeb::Straight).unwrap();
            let mesh = crate::perforated::mesh::sector_mesh(
                &base,
                &PerforationScheme::none(),
                8,
                &config.modal.mesh,
            )
            .unwrap();
            8.0 * mesh.mesh.volume() * 7850.0
        };
        let Outcome::Feasible {
            objectives,
            diagnostics,
        } = evaluator.evaluate(&[1.0, 6.0, 0.3, 0.03])
        else {
            panic!("a feasible design");
        };
        let [law, mass, modes, margin] = objectives[..] else {
            panic!("four objectives");
        };
        assert!((margin - 1.6).abs() < 1e-9, "{margin}");
        assert!(law.is_finite() && law > 60.0, "{law}");
        // Six holes of 30 mm through a web of about 37 mm: about 4.9 kg less.
        let removed = unperforated_mass - mass;
        assert!((4.3..5.5).contains(&removed), "{removed} kg");
        assert!(modes >= 8.0);
        let value = |name: &str| diagnostic(&diagnostics, name);
        assert_eq!(value("sectors"), 6.0);
        assert!(value("mode1_share") >= value("mode2_share"));
        assert_eq!(
            diagnostics
                .iter()
                .filter(|(n, _)| n.starts_with("swl_a_"))
                .count(),
            20
        );
        // Deterministic: the same genome, the same outcome.
        assert_eq!(
            evaluator.evaluate(&[1.0, 6.0, 0.3, 0.03]),
            Outcome::Feasible {
                objectives: objectives.clone(),
                diagnostics: diagnostics.clone()
            }
        );
        // The same design with other force options: its objectives and diagnostics.
        let with_force = |force: ContactForceConfig| {
            let evaluator = PerforatedWheelEvaluator::new(PerforatedProblemConfig {
                force,
                ..config.clone()
            })
            .unwrap();
            match evaluator.evaluate(&[1.0, 6.0, 0.3, 0.03]) {
                Outcome::Feasible {
                    objectives,
                    diagnostics,
                } => (objectives, diagnostics),
                other => panic!("a feasible design: {other:?}"),
            }
        };
        // Two phase realisations: the first is the one-signal design's, and law_dba the
        // energy mean of the two L_A,W (the mean band powers' level).
        let (mean_objectives, mean_diagnostics) = with_force(ContactForceConfig {
            realisations: 2,
            ..config.force.clone()
        });
        let mean_value = |name: &str| diagnostic(&mean_diagnostics, name);
        assert_eq!(mean_value("law_dba_seed1"), law);
        let second = mean_value("law_dba_seed2");
        let energy_mean =
            10.0 * ((10f64.powf(law / 10.0) + 10f64.powf(second / 10.0)) / 2.0).log10();
        assert!(
            (mean_objectives[0] - energy_mean).abs() < 1e-9,
            "{} against {energy_mean}",
            mean_objectives[0]
        );
        assert!((mean_value("law_dba_range") - (law - second).abs()).abs() < 1e-12);
        assert_ne!(law, second, "another seed, another response from rest");
        // Each design's own force: another L_A,W, with the base wheel's force's beside it
        // equal to the one-force evaluator's.
        let (coupled_objectives, coupled_diagnostics) = with_force(ContactForceConfig {
            coupling: ForceCoupling::EachDesign,
            ..config.force.clone()
        });
        let coupled_value = |name: &str| diagnostic(&coupled_diagnostics, name);
        assert_eq!(coupled_value("law_dba_base_wheel_force"), law);
        assert_eq!(coupled_value("law_dba_base_wheel_force_seed1"), law);
        assert_ne!(coupled_objectives[0], law);
        let rms = coupled_value("force_rms_n");
        let base_rms = evaluator.force().rms();
        assert!(
            (rms / base_rms - 1.0).abs() < 0.2,
            "the design's force {rms} N rms, the base wheel's {base_rms}"
        );
        // Sixteen holes of 45 mm on a 0.2 m circle touch: the death penalty with a reason.
        match evaluator.evaluate(&[1.0, 16.0, 0.0, 0.045]) {
            Outcome::Infeasible { reason, margin, .. } => {
                assert!(
                    reason.contains("ligament") || reason.contains("fillet"),
                    "{reason}"
                );
                assert_eq!(margin, -1.0);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(evaluator.evaluate(&[7.0]), Outcome::Error { .. }));
        // A second evaluator of the same config shares the force.
        let again = PerforatedWheelEvaluator::new(config).unwrap();
        assert!(std::ptr::eq(again.force(), evaluator.force()));
    }
}

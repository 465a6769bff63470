//! The `track_section` problem: a rail cross-section and a foundation for a fixed wheel
//! (the thesis's track study, 4.5, turned into a search, its stated next step). Genes, by
//! name, any subset of: the rail's `head_width`, `foot_width`, `web_thickness`,
//! `head_depth` [m] (the parametric UIC54 of `track::rail_profile`; the others keep the
//! config's profile), the vertical `pad_stiffness` and `ballast_stiffness` [N/m^2] (the
//! lateral ones keep the config's lateral/vertical ratio, as Table 4.14 does for the
//! ballast) and the `pad_loss_factor` (both directions). Each design is evaluated on the
//! deformable cross-section track (2.4.3) with the wheel's modes computed once; recorded:
//! L_A,T, the track's own level L_A,R+Sl (`track_dba`, the energy sum of rail and
//! sleeper, the objective when the wheel is not the track engineer's to change), L_A,R,
//! L_A,Sl, L_A,W, the rail's mass per metre and area, and its mass and
//! bending stiffnesses as fractions of UIC54's. A profile that cannot be built is
//! infeasible with the reason, as is one below the optional mass or vertical bending
//! stiffness fractions of UIC54.
//!
//! The fixed wheel is `wheel_genome` (the parametric section of Table 3.2) or, when given,
//! `wheel_outline`: any section outline with its landmarks, as the `modal` command reads
//! them (a run config names the files; the master embeds their text for the workers).
//!
//! With the wheel section genes `x1`..`x4` (thesis Table 3.2) in the genome as well, the
//! wheel is searched together with the track (the thesis's future work): each design's
//! wheel gets its own modal analysis and the EN 13979-1 death penalty (3.4), and the
//! wheel's mass and fatigue margin are recorded too.

use crate::FieldError;
use crate::acoustics::bands::energy_sum;
use crate::evaluation::{Evaluator, Objectives, Outcome};
use crate::genome::GenomeSchema;
use crate::geometry::Outline;
use crate::geometry::outline::SectionProperties;
use crate::pipeline::analysis::WheelAnalysis;
use crate::pipeline::wheel_section::WheelProblemConfig;
use crate::track::TrackModel;
use crate::track::rail_profile::RailProfile;
use crate::wheel::modal::Mode;
use crate::wheel::section::SectionLandmarks;
use crate::wheel::{WheelGenes, WheelSection};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The wheel section genes that make the problem a wheel + track search.
pub const WHEEL_GENES: [&str; 4] = ["x1", "x2", "x3", "x4"];

/// Positions of x1..x4 in `genes` when all four are there (a wheel + track genome).
fn wheel_gene_positions(genes: &GenomeSchema) -> Option<[usize; 4]> {
    match WHEEL_GENES.map(|name| genes.genes.iter().position(|g| g.name == name)) {
        [Some(a), Some(b), Some(c), Some(d)] => Some([a, b, c, d]),
        _ => None,
    }
}

/// Track genes the problem knows.
pub const TRACK_GENES: [&str; 7] = [
    "head_width",
    "foot_width",
    "web_thickness",
    "head_depth",
    "pad_stiffness",
    "pad_loss_factor",
    "ballast_stiffness",
];

/// Parameters of the track section problem.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackSectionConfig {
    /// The wheel (genes x1..x4 of the parametric section; default: the thesis's reference).
    #[serde(default = "reference_wheel")]
    pub wheel_genome: [f64; 4],
    /// A fixed wheel from an outline instead of `wheel_genome`.
    #[serde(default)]
    pub wheel_outline: Option<WheelOutline>,
    /// Wheel, modal, rolling, roughness and base track options; the track model is the
    /// deformable one.
    #[serde(default)]
    pub analysis: WheelProblemConfig,
    /// Designs whose rail is lighter than this fraction of UIC54's are infeasible.
    #[serde(default)]
    pub min_mass_fraction: Option<f64>,
    /// Designs whose vertical bending stiffness is below this fraction of UIC54's are
    /// infeasible.
    #[serde(default)]
    pub min_vertical_bending_fraction: Option<f64>,
}

/// A fixed wheel given by its section outline (format: docs/wheel-geometry.md) and
/// landmarks, as the `modal` command writes and reads them: in a run config by their files
/// (relative to it), which the master reads into `outline` and `landmarks` for the workers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelOutline {
    #[serde(default)]
    pub outline_file: Option<PathBuf>,
    #[serde(default)]
    pub landmarks_file: Option<PathBuf>,
    /// The outline file's text.
    #[serde(default)]
    pub outline: Option<String>,
    /// Bore, radii, rings and contact point of the outline.
    #[serde(default)]
    pub landmarks: Option<SectionLandmarks>,
}

impl WheelOutline {
    /// Whether the files named are still to be read (by the master).
    pub fn unread(&self) -> bool {
        (self.outline.is_none() && self.outline_file.is_some())
            || (self.landmarks.is_none() && self.landmarks_file.is_some())
    }

    /// The section, its outline and landmarks checked against each other.
    pub fn section(&self) -> Result<WheelSection, FieldError> {
        let missing = |field: &str, what: &str| {
            FieldError::new(
                format!("wheel_outline.{field}"),
                format!("names the {what} file (a run config's files are read by the master)"),
            )
        };
        let text = self
            .outline
            .as_deref()
            .ok_or_else(|| missing("outline_file", "outline"))?;
        let landmarks = self
            .landmarks
            .as_ref()
            .ok_or_else(|| missing("landmarks_file", "landmarks"))?;
        let outline = Outline::parse(text)
            .map_err(|e| FieldError::new("wheel_outline.outline_file", e.to_string()))?;
        WheelSection::from_outline(outline, landmarks)
            .map_err(|e| FieldError::new("wheel_outline.landmarks_file", e.to_string()))
    }
}

fn reference_wheel() -> [f64; 4] {
    WheelGenes::REFERENCE.to_genome()
}

impl Default for TrackSectionConfig {
    fn default() -> Self {
        let mut analysis = WheelProblemConfig::default();
        analysis.track.model = TrackModel::Deformable;
        Self {
            wheel_genome: reference_wheel(),
            wheel_outline: None,
            analysis,
            min_mass_fraction: None,
            min_vertical_bending_fraction: None,
        }
    }
}

impl TrackSectionConfig {
    /// Checks the options and the genes; errors name the field.
    pub fn validate(&self, genes: &GenomeSchema) -> Result<(), FieldError> {
        if self.analysis.track.model != TrackModel::Deformable {
            return Err(FieldError::new(
                "analysis.track.model",
                "must be \"deformable\": the rail section genes shape its cross-section",
            ));
        }
        self.analysis.validate().map_err(|e| e.within("analysis"))?;
        for (name, fraction) in [
            ("min_mass_fraction", self.min_mass_fraction),
            (
                "min_vertical_bending_fraction",
                self.min_vertical_bending_fraction,
            ),
        ] {
            if let Some(f) = fraction
                && !(f.is_finite() && (0.0..=2.0).contains(&f))
            {
                return Err(FieldError::new(
                    name,
                    format!("must lie between 0 and 2, got {f}"),
                ));
            }
        }
        let wheel_genes = genes
            .genes
            .iter()
            .filter(|g| WHEEL_GENES.contains(&g.name.as_str()))
            .count();
        if let Some(wheel) = &self.wheel_outline
            && !wheel.unread()
        {
            wheel.section()?;
        }
        if wheel_genes != 0 && self.wheel_outline.is_some() {
            return Err(FieldError::new(
                "wheel_outline",
                "fixes the wheel: give it or the wheel genes x1..x4, not both",
            ));
        }
        if wheel_genes != 0 && wheel_genes != 4 {
            return Err(FieldError::new(
                "genes",
                format!(
                    "the wheel is searched with all four genes x1..x4 or none, got {wheel_genes}"
                ),
            ));
        }
        for gene in genes
            .genes
            .iter()
            .filter(|g| !WHEEL_GENES.contains(&g.name.as_str()))
        {
            if !TRACK_GENES.contains(&gene.name.as_str()) {
                return Err(FieldError::new(
                    "genes",
                    format!(
                        "track_section has no gene {:?}; its genes: {}, and x1..x4 for the wheel",
                        gene.name,
                        TRACK_GENES.join(", ")
                    ),
                ));
            }
            if gene.active_when.is_some() || gene.integer {
                return Err(FieldError::new(
                    "genes",
                    format!(
                        "track_section gene {} is continuous and always active",
                        gene.name
                    ),
                ));
            }
            let positive = gene.lower > 0.0;
            let loss = gene.name == "pad_loss_factor";
            if !positive || (loss && gene.upper > 5.0) {
                return Err(FieldError::new(
                    "genes",
                    format!(
                        "gene {} must stay above 0{} (bounds [{}, {}])",
                        gene.name,
                        if loss { " and at most 5" } else { "" },
                        gene.lower,
                        gene.upper
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl TrackSectionConfig {
    /// The genome of the config's own track (its profile and foundation) and wheel
    /// (`wheel_genome`): the reference a design is compared with.
    pub fn base_genome(&self, genes: &GenomeSchema) -> Vec<f64> {
        let track = &self.analysis.track;
        genes
            .genes
            .iter()
            .map(|g| match g.name.as_str() {
                "x1" => self.wheel_genome[0],
                "x2" => self.wheel_genome[1],
                "x3" => self.wheel_genome[2],
                "x4" => self.wheel_genome[3],
                "head_width" => track.rail_profile.head_width,
                "foot_width" => track.rail_profile.foot_width,
                "web_thickness" => track.rail_profile.web_thickness,
                "head_depth" => track.rail_profile.head_depth,
                "pad_stiffness" => track.foundation.vertical.pad_stiffness,
                "ballast_stiffness" => track.foundation.vertical.ballast_stiffness,
                "pad_loss_factor" => track.foundation.vertical.pad_loss_factor,
                _ => f64::NAN,
            })
            .collect()
    }

    /// The analysis config of `genome` (genes named by `genes`): the base with its track
    /// genes applied.
    pub fn design_config(&self, genes: &GenomeSchema, genome: &[f64]) -> WheelProblemConfig {
        let mut config = self.analysis.clone();
        let track = &mut config.track;
        track.rail_outline = None;
        let vertical = track.foundation.vertical.clone();
        let lateral = track.foundation.lateral.clone();
        for (gene, &value) in genes.genes.iter().zip(genome) {
            match gene.name.as_str() {
                "head_width" => track.rail_profile.head_width = value,
                "foot_width" => track.rail_profile.foot_width = value,
                "web_thickness" => track.rail_profile.web_thickness = value,
                "head_depth" => track.rail_profile.head_depth = value,
                "pad_stiffness" => {
                    track.foundation.vertical.pad_stiffness = value;
                    track.foundation.lateral.pad_stiffness =
                        value * lateral.pad_stiffness / vertical.pad_stiffness;
                }
                "ballast_stiffness" => {
                    track.foundation.vertical.ballast_stiffness = value;
                    track.foundation.lateral.ballast_stiffness =
                        value * lateral.ballast_stiffness / vertical.ballast_stiffness;
                }
                "pad_loss_factor" => {
                    track.foundation.vertical.pad_loss_factor = value;
                    track.foundation.lateral.pad_loss_factor = value;
                }
                _ => {}
            }
        }
        config
    }

    /// The wheel of `genome`: its x1..x4 when the genome holds them, else `wheel_genome`;
    /// `None` for a wheel given by its outline.
    pub fn design_wheel(&self, genes: &GenomeSchema, genome: &[f64]) -> Option<Vec<f64>> {
        match wheel_gene_positions(genes) {
            Some(positions) => Some(positions.map(|k| genome[k]).to_vec()),
            None => self
                .wheel_outline
                .is_none()
                .then(|| self.wheel_genome.to_vec()),
        }
    }
}

/// The objectives of a feasible track design.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackObjectives {
    pub lat_dba: f64,
    /// The track's own level: the energy sum of L_A,R and L_A,Sl.
    pub track_dba: f64,
    pub lar_dba: f64,
    pub lasl_dba: f64,
    pub law_dba: f64,
    pub rail_mass_kg_per_m: f64,
    pub rail_area_m2: f64,
    pub rail_mass_fraction: f64,
    pub vertical_bending_fraction: f64,
    pub lateral_bending_fraction: f64,
    /// The wheel's mass [kg] and EN 13979-1 margin (0 for the fixed wheel, which is not
    /// checked).
    pub wheel_mass_kg: f64,
    pub fatigue_margin: f64,
}

impl Objectives for TrackObjectives {
    fn named(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("lat_dba", self.lat_dba),
            ("track_dba", self.track_dba),
            ("lar_dba", self.lar_dba),
            ("lasl_dba", self.lasl_dba),
            ("law_dba", self.law_dba),
            ("rail_mass_kg_per_m", self.rail_mass_kg_per_m),
            ("rail_area_m2", self.rail_area_m2),
            ("rail_mass_fraction", self.rail_mass_fraction),
            ("vertical_bending_fraction", self.vertical_bending_fraction),
            ("lateral_bending_fraction", self.lateral_bending_fraction),
            ("wheel_mass_kg", self.wheel_mass_kg),
            ("fatigue_margin", self.fatigue_margin),
        ]
    }
}

/// Where a design's wheel comes from.
enum WheelSource {
    /// `wheel_genome`: section, modes and mass computed once.
    Fixed {
        section: WheelSection,
        modes: Vec<Mode>,
        mass: f64,
    },
    /// The genome's x1..x4, at these positions: analysed per design.
    Searched([usize; 4]),
}

/// Evaluates track genomes for a fixed wheel (its section and modes computed once) or
/// wheel + track genomes.
pub struct TrackSectionEvaluator {
    config: TrackSectionConfig,
    genes: GenomeSchema,
    wheel: WheelSource,
    uic54: SectionProperties,
}

impl TrackSectionEvaluator {
    /// The fixed wheel's section and modes (unless the genome holds the wheel); errors
    /// name the field.
    pub fn new(config: TrackSectionConfig, genes: &GenomeSchema) -> Result<Self, FieldError> {
        config.validate(genes)?;
        let wheel = match wheel_gene_positions(genes) {
            Some(positions) => WheelSource::Searched(positions),
            None => {
                let analysis = WheelAnalysis::new(config.analysis.clone())
                    .map_err(|e| e.within("analysis"))?;
                let (section, field) = match &config.wheel_outline {
                    Some(outline) => (outline.section()?, "wheel_outline"),
                    None => {
                        let fixed = WheelGenes::from_genome(&config.wheel_genome)
                            .map_err(|e| FieldError::new("wheel_genome", e.to_string()))?;
                        let section = analysis
                            .section(&fixed)
                            .map_err(|e| FieldError::new("wheel_genome", e.to_string()))?;
                        (section, "wheel_genome")
                    }
                };
                let modes = analysis
                    .model(&section)
                    .and_then(|model| model.solve())
                    .map_err(|e| FieldError::new(field, format!("modal analysis: {e}")))?
                    .modes;
                let mass = analysis.mass(&section);
                WheelSource::Fixed {
                    section,
                    modes,
                    mass,
                }
            }
        };
        let uic54 = RailProfile::uic54()
            .outline()
            .map_err(|e| FieldError::new("analysis.track.rail_profile", e.to_string()))?
            .properties();
        Ok(Self {
            config,
            genes: genes.clone(),
            wheel,
            uic54,
        })
    }

    /// The design's wheel: the fixed one, or the genome's x1..x4 through its modal analysis
    /// and the EN 13979-1 check (an unbuildable or failing wheel ends the evaluation).
    fn wheel(
        &self,
        analysis: &WheelAnalysis,
        genome: &[f64],
    ) -> Result<(WheelSection, Vec<Mode>, f64, f64), Outcome> {
        let positions = match &self.wheel {
            WheelSource::Fixed {
                section,
                modes,
                mass,
            } => return Ok((section.clone(), modes.clone(), *mass, 0.0)),
            WheelSource::Searched(positions) => *positions,
        };
        let genes = WheelGenes::from_genome(&positions.map(|k| genome[k]))
            .map_err(|e| Outcome::error(e.to_string()))?;
        let section = analysis.section(&genes).map_err(|e| Outcome::Infeasible {
            reason: e.to_string(),
            margin: -1.0,
            diagnostics: Vec::new(),
        })?;
        let mass = analysis.mass(&section);
        let mut analysed = analysis
            .modal_analysis(&section)
            .map_err(|e| Outcome::error(format!("modal analysis: {e}")))?;
        let fatigue = analysis
            .fatigue(&analysed.model, &mut analysed.factors)
            .map_err(|e| Outcome::error(format!("fatigue check: {e}")))?;
        if !fatigue.feasible {
            return Err(Outcome::Infeasible {
                reason: format!(
                    "EN 13979-1: stress range {:.1} MPa reaches the permissible {:.0} MPa",
                    fatigue.max_range / 1e6,
                    fatigue.permissible_range / 1e6
                ),
                margin: fatigue.margin - 1.0,
                diagnostics: vec![
                    ("fatigue_margin".into(), fatigue.margin),
                    ("wheel_mass_kg".into(), mass),
                ],
            });
        }
        Ok((section, analysed.solution.modes, mass, fatigue.margin))
    }
}

impl Evaluator for TrackSectionEvaluator {
    fn evaluate(&self, genome: &[f64]) -> Outcome {
        if genome.len() != self.genes.genes.len() {
            return Outcome::error(format!(
                "{} genes for the {} of the problem",
                genome.len(),
                self.genes.genes.len()
            ));
        }
        let config = self.config.design_config(&self.genes, genome);
        let profile = &config.track.rail_profile;
        let properties = match profile.outline() {
            Ok(outline) => outline.properties(),
            Err(e) => {
                return Outcome::Infeasible {
                    reason: format!("rail profile: {e}"),
                    margin: -1.0,
                    diagnostics: Vec::new(),
                };
            }
        };
        let mass_fraction = properties.area / self.uic54.area;
        let vertical_fraction = properties.second_moment_x / self.uic54.second_moment_x;
        let lateral_fraction = properties.second_moment_y / self.uic54.second_moment_y;
        let diagnostics = vec![
            ("rail_mass_fraction".to_string(), mass_fraction),
            ("vertical_bending_fraction".to_string(), vertical_fraction),
        ];
        for (what, actual, required) in [
            ("mass", mass_fraction, self.config.min_mass_fraction),
            (
                "vertical bending stiffness",
                vertical_fraction,
                self.config.min_vertical_bending_fraction,
            ),
        ] {
            if let Some(required) = required
                && actual < required
            {
                return Outcome::Infeasible {
                    reason: format!(
                        "rail {what} {:.1} % of UIC54's, below the required {:.1} %",
                        100.0 * actual,
                        100.0 * required
                    ),
                    margin: actual / required - 1.0,
                    diagnostics,
                };
            }
        }
        let density = config.track.rail.density;
        let analysis = match WheelAnalysis::new(config) {
            Ok(analysis) => analysis,
            Err(e) => return Outcome::error(format!("track config: {e}")),
        };
        // The wheel first: a design whose wheel fails costs no track.
        let (section, modes, wheel_mass, margin) = match self.wheel(&analysis, genome) {
            Ok(wheel) => wheel,
            Err(outcome) => return outcome,
        };
        let setup = match analysis.rolling_setup(&analysis.config().grid()) {
            Ok(setup) => setup,
            Err(e) => return Outcome::error(format!("track: {e}")),
        };
        let noise = analysis.noise(&setup, &section, &modes);
        if !noise.lat.is_finite() {
            return Outcome::error(format!(
                "the total sound power is not finite ({})",
                noise.lat
            ));
        }
        TrackObjectives {
            lat_dba: noise.lat,
            track_dba: energy_sum(&[noise.lar, noise.lasl]),
            lar_dba: noise.lar,
            lasl_dba: noise.lasl,
            law_dba: noise.law,
            rail_mass_kg_per_m: density * properties.area,
            rail_area_m2: properties.area,
            rail_mass_fraction: mass_fraction,
            vertical_bending_fraction: vertical_fraction,
            lateral_bending_fraction: lateral_fraction,
            wheel_mass_kg: wheel_mass,
            fatigue_margin: margin,
        }
        .feasible(Vec::new())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::genome::GeneSpec;

    fn gene(name: &str, lower: f64, upper: f64) -> GeneSpec {
        GeneSpec::continuous(name, lower, upper)
    }

    fn schema() -> GenomeSchema {
        GenomeSchema {
            genes: vec![
                gene("head_width", 0.064, 0.070),
                gene("foot_width", 0.125, 0.140),
                gene("pad_stiffness", 5e8, 7e9),
            ],
        }
    }

    #[test]
    fn genes_apply_to_the_profile_and_the_foundation() {
        let config = TrackSectionConfig::default();
        let genes = schema();
        config.validate(&genes).unwrap();
        let base_lateral = config.analysis.track.foundation.lateral.pad_stiffness
            / config.analysis.track.foundation.vertical.pad_stiffness;
        let evaluator_config = |genome: &[f64]| config.design_config(&genes, genome);
        assert_eq!(config.base_genome(&genes), vec![0.070, 0.140, 2.17e9]);
        let design = evaluator_config(&[0.064, 0.125, 2.28e9]);
        assert_eq!(design.track.rail_profile, RailProfile::uic54_modified());
        assert_eq!(design.track.foundation.vertical.pad_stiffness, 2.28e9);
        let ratio = design.track.foundation.lateral.pad_stiffness
            / design.track.foundation.vertical.pad_stiffness;
        assert!((ratio - base_lateral).abs() < 1e-12);
        // The fixed wheel is the config's, or the genome's x1..x4.
        assert_eq!(
            config.design_wheel(&genes, &[0.064, 0.125, 2.28e9]),
            Some(config.wheel_genome.to_vec())
        );
        let mut with_wheel = genes.clone();
        for name in WHEEL_GENES {
            with_wheel.genes.push(gene(name, -1.0, 1.0));
        }
        assert_eq!(
            config.design_wheel(&with_wheel, &[0.064, 0.125, 2.28e9, 0.4, 0.04, 0.0, 0.01]),
            Some(vec![0.4, 0.04, 0.0, 0.01])
        );
    }

    #[test]
    fn designs_are_evaluated_or_infeasible_with_a_reason() {
        // Coarse meshes, 24 wheel modes and 10 Hz lines (about 10 s).
        let mut config = TrackSectionConfig {
            min_mass_fraction: Some(0.9),
            ..TrackSectionConfig::default()
        };
        config.analysis.modal.max_element_size = 0.03;
        config.analysis.modal.modes = crate::wheel::modal::ModeSelection::Lowest { count: 24 };
        config.analysis.frequency_grid = [50.0, 5000.0, 10.0];
        config.analysis.track.deformable.max_element_size = 0.03;
        config.analysis.track.deformable.basis_modes_per_wavenumber = 8;
        let genes = schema();
        let evaluator = TrackSectionEvaluator::new(config.clone(), &genes).unwrap();
        let names = TrackObjectives::names();
        let at = |name: &str| names.iter().position(|n| n == name).unwrap();
        match evaluator.evaluate(&config.base_genome(&genes)) {
            Outcome::Feasible { objectives, .. } => {
                let total = objectives[at("lat_dba")];
                let parts = [at("lar_dba"), at("lasl_dba"), at("law_dba")]
                    .map(|k| 10f64.powf(objectives[k] / 10.0));
                // The total is the energy sum of its three parts, the track's of two.
                assert!((total - 10.0 * parts.iter().sum::<f64>().log10()).abs() < 1e-9);
                let track = 10.0 * (parts[0] + parts[1]).log10();
                assert!((objectives[at("track_dba")] - track).abs() < 1e-9);
                assert!((objectives[at("rail_mass_fraction")] - 1.0).abs() < 1e-9);
                assert!((objectives[at("rail_mass_kg_per_m")] - 54.43).abs() < 0.1);
                // Catalogue UIC54: 69.34 cm^2 (docs/validation.md).
                assert!((objectives[at("rail_area_m2")] - 69.34e-4).abs() < 1e-6);
            }
            other => panic!("the base track must evaluate: {other:?}"),
        }
        // The modified profile is 91 % of UIC54's mass: fine at 0.9, refused at 0.95.
        let modified = [0.064, 0.125, 2.17e9];
        assert!(evaluator.evaluate(&modified).is_feasible());
        let strict = TrackSectionEvaluator {
            config: TrackSectionConfig {
                min_mass_fraction: Some(0.95),
                ..config
            },
            ..evaluator
        };
        match strict.evaluate(&modified) {
            Outcome::Infeasible { reason, margin, .. } => {
                assert!(
                    reason.contains("mass") && reason.contains("95.0 %"),
                    "{reason}"
                );
                assert!(margin < 0.0 && margin > -0.1, "{margin}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_wheel_and_track_genome_checks_the_wheel_first() {
        let mut config = TrackSectionConfig::default();
        config.analysis.modal.max_element_size = 0.03;
        config.analysis.modal.modes = crate::wheel::modal::ModeSelection::Lowest { count: 24 };
        config.analysis.frequency_grid = [50.0, 5000.0, 10.0];
        config.analysis.track.deformable.max_element_size = 0.03;
        config.analysis.track.deformable.basis_modes_per_wavenumber = 8;
        config.analysis.track.deformable.receptance_points_per_band = Some(6);
        let genes = GenomeSchema {
            genes: vec![
                gene("x1", 0.40, 0.50),
                gene("x2", 0.0364, 0.0484),
                GeneSpec::continuous("x3", -0.1, 0.1),
                GeneSpec::continuous("x4", -0.27, 0.27),
                gene("pad_stiffness", 5e8, 7e9),
            ],
        };
        let evaluator = TrackSectionEvaluator::new(config, &genes).unwrap();
        let names = TrackObjectives::names();
        let at = |name: &str| names.iter().position(|n| n == name).unwrap();
        // The reference wheel passes EN 13979-1 and is evaluated with its own modes.
        match evaluator.evaluate(&[0.45, 0.0427, 0.0681, 0.03, 2.17e9]) {
            Outcome::Feasible { objectives, .. } => {
                assert!(objectives[at("fatigue_margin")] > 1.0);
                assert!((objectives[at("wheel_mass_kg")] - 287.0).abs() < 5.0);
            }
            other => panic!("{other:?}"),
        }
        // A large, thin-webbed wheel fails the fatigue check: infeasible, no track built.
        match evaluator.evaluate(&[0.50, 0.045, -0.1, -0.02, 2.17e9]) {
            Outcome::Infeasible { reason, margin, .. } => {
                assert!(reason.starts_with("EN 13979-1"), "{reason}");
                assert!(margin < 0.0);
            }
            other => panic!("{other:?}"),
        }
        // Three of the four wheel genes are refused.
        let partial = GenomeSchema {
            genes: genes.genes[1..].to_vec(),
        };
        let e = TrackSectionConfig::default()
            .validate(&partial)
            .unwrap_err();
        assert!(e.message.contains("x1..x4"), "{e}");
    }

    #[test]
    fn unknown_genes_and_a_beam_track_are_refused() {
        let config = TrackSectionConfig::default();
        let mut genes = schema();
        genes.genes.push(gene("x1", 0.4, 0.5));
        let e = config.validate(&genes).unwrap_err();
        assert_eq!(e.field, "genes");
        let mut beam = TrackSectionConfig::default();
        beam.analysis.track.model = TrackModel::Timoshenko;
        assert_eq!(
            beam.validate(&schema()).unwrap_err().field,
            "analysis.track.model"
        );
        // A fixed wheel outline and the wheel genes contradict each other.
        let outline = TrackSectionConfig {
            wheel_outline: Some(WheelOutline {
                outline_file: Some("wheel.outline".into()),
                landmarks_file: Some("landmarks.toml".into()),
                outline: None,
                landmarks: None,
            }),
            ..TrackSectionConfig::default()
        };
        let mut searched = schema();
        for name in WHEEL_GENES {
            searched.genes.push(gene(name, -1.0, 1.0));
        }
        assert_eq!(
            outline.validate(&searched).unwrap_err().field,
            "wheel_outline"
        );
        assert!(outline.validate(&schema()).is_ok());
        // Files never read (a problem config not loaded through a run config) are named.
        let unread = outline
            .wheel_outline
            .as_ref()
            .unwrap()
            .section()
            .unwrap_err();
        assert_eq!(unread.field, "wheel_outline.outline_file");
        let strict = TrackSectionConfig {
            min_mass_fraction: Some(3.0),
            ..TrackSectionConfig::default()
        };
        assert_eq!(
            strict.validate(&schema()).unwrap_err().field,
            "min_mass_fraction"
        );
    }
}

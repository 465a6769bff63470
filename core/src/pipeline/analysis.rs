//! The stages of one wheel design's analysis (thesis 3.3.2), built once per problem config
//! and shared by the GA evaluator (`crate::wheel::problem`) and the single-analysis
//! commands (modal, fatigue, noise reports), so that a report and an evaluation of the
//! same design go through the same code: section (3.5.2.1) -> model and modes (3.5.2.2,
//! 3.6) -> EN 13979-1 fatigue check (3.4) -> rolling noise (2.3-2.6) with the
//! candidate-independent track table, rail and sleeper radiation forms and roughness lines
//! of [`WheelAnalysis::rolling_setup`].

use crate::acoustics::roughness::RoughnessSpectrum;
use crate::acoustics::track_noise::{Air, track_radiation};
use crate::acoustics::wheel_noise::{RollingSetup, WheelNoise, wheel_noise};
use crate::evaluation::EvaluationLimits;
use crate::fe::material::Material;
use crate::field::FieldError;
use crate::mesh::estimated_elements;
use crate::pipeline::wheel_section::WheelProblemConfig;
use crate::track::table::TrackError;
use crate::track::track_table;
use crate::wheel::fatigue::{FatigueResult, fatigue_check};
use crate::wheel::modal::{Factorizations, ModalError, ModalSolution, Mode, WheelModel};
use crate::wheel::section::{WheelError, WheelGenes, WheelSection};

/// A checked wheel problem config, the material it implies and the limits of one
/// evaluation.
#[derive(Clone, Debug)]
pub struct WheelAnalysis {
    config: WheelProblemConfig,
    material: Material,
    limits: EvaluationLimits,
}

/// A design through its modal analysis: the model, its modes and the factorizations the
/// static load cases reuse.
pub struct ModalAnalysis {
    pub model: WheelModel,
    pub solution: ModalSolution,
    pub factors: Factorizations,
}

impl WheelAnalysis {
    /// Checks `config`; errors name the field within the problem's table.
    pub fn new(config: WheelProblemConfig) -> Result<Self, FieldError> {
        config.validate()?;
        let material = config.material.unwrap_or_else(Material::steel);
        Ok(Self {
            config,
            material,
            limits: EvaluationLimits::default(),
        })
    }

    /// The same analysis under other limits.
    pub fn with_limits(self, limits: EvaluationLimits) -> Self {
        Self { limits, ..self }
    }

    /// Elements the mesh of `section` is expected to have.
    pub fn estimated_elements(&self, section: &WheelSection) -> usize {
        let modal = &self.config.modal;
        let boundary = section.outline.polygon(0.1 * modal.max_element_size);
        let perimeter = (0..boundary.len())
            .map(|k| {
                let (a, b) = (boundary[k], boundary[(k + 1) % boundary.len()]);
                (b.0 - a.0).hypot(b.1 - a.1)
            })
            .sum();
        estimated_elements(
            section.outline.properties().area,
            perimeter,
            modal.max_element_size,
            modal.element_shape,
        )
    }

    pub fn config(&self) -> &WheelProblemConfig {
        &self.config
    }

    pub fn material(&self) -> &Material {
        &self.material
    }

    /// The parametric section of `genes` on the config's template.
    pub fn section(&self, genes: &WheelGenes) -> Result<WheelSection, WheelError> {
        self.config.wheel.build(genes)
    }

    /// The section's mass [kg].
    pub fn mass(&self, section: &WheelSection) -> f64 {
        self.material.density * section.volume()
    }

    /// Mesh and harmonic-independent matrices of `section`; a mesh expected beyond the
    /// element limit is refused before it is made.
    pub fn model(&self, section: &WheelSection) -> Result<WheelModel, ModalError> {
        let estimated = self.estimated_elements(section);
        let cap = self.limits.max_mesh_elements;
        if estimated > cap {
            return Err(ModalError::MeshTooLarge { estimated, cap });
        }
        WheelModel::new(section, &self.material, &self.config.modal)
    }

    /// The modal analysis of `section`, keeping the factorizations.
    pub fn modal_analysis(&self, section: &WheelSection) -> Result<ModalAnalysis, ModalError> {
        let model = self.model(section)?;
        let (solution, factors) = model.solve_keeping_factors()?;
        Ok(ModalAnalysis {
            model,
            solution,
            factors,
        })
    }

    /// The EN 13979-1 check of a model, on its factorizations (more are made as needed).
    pub fn fatigue(
        &self,
        model: &WheelModel,
        factors: &mut Factorizations,
    ) -> Result<FatigueResult, ModalError> {
        fatigue_check(model, factors, &self.config.fatigue)
    }

    /// The candidate-independent parts of the rolling noise on `frequencies_hz`: the track
    /// table and the rail and sleeper radiation forms (both cached per process by track
    /// configuration and grid) and the roughness lines. Errors name the field; a grid
    /// beyond the Timoshenko beam's validity limit is blamed on `frequency_grid`.
    pub fn rolling_setup(&self, frequencies_hz: &[f64]) -> Result<RollingSetup, FieldError> {
        let config = &self.config;
        let blame = |e: TrackError| FieldError::new(e.field(), e.to_string());
        let track = track_table(&config.track, frequencies_hz).map_err(blame)?;
        let air = Air {
            density: config.rolling.air_density,
            sound_speed: config.rolling.sound_speed,
        };
        let radiation = track_radiation(&config.track, air, frequencies_hz).map_err(blame)?;
        let wheel = config
            .wheel_roughness
            .clone()
            .unwrap_or_else(RoughnessSpectrum::cnossos_cast_iron_wheel);
        let rail = config
            .rail_roughness
            .clone()
            .unwrap_or_else(RoughnessSpectrum::iso3095_rail_limit);
        Ok(RollingSetup::new(
            config.rolling.clone(),
            track,
            radiation,
            config.track.rail.head_transverse_radius,
            &wheel,
            &rail,
            &self.material,
        ))
    }

    /// The rolling noise of a section with its modes.
    pub fn noise(
        &self,
        rolling: &RollingSetup,
        section: &WheelSection,
        modes: &[Mode],
    ) -> WheelNoise {
        wheel_noise(rolling, section, modes)
    }
}

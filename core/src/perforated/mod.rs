//! The perforated wheel of the thesis's first methodology (3.3.1, 3.5.1, 4.3): a base
//! wheel ([`base`]) with a perforation scheme ([`scheme`]), its three-dimensional mesh of
//! quadratic wedges ([`mesh`]), the modal analysis by cyclic symmetry ([`modal`]) and the
//! identification of its modes ([`identify`]), its radiating surface and contact point
//! ([`surface`]), and the EN 13979-1 fatigue check on the modal analysis's factors
//! ([`fatigue`]). [`PerforatedModes`] runs them in turn, and corrects the frequencies for
//! the mesh's error from the base wheel when asked ([`correction`]).

pub mod base;
pub mod correction;
pub mod fatigue;
pub mod identify;
pub mod mesh;
pub mod modal;
pub mod scheme;
pub mod surface;

use crate::fe::material::Material;
use crate::field::FieldError;
use crate::wheel::fatigue::FatigueConfig;
use base::BaseWheel;
use correction::{BaseCorrection, FrequencyCorrectionOptions};
use fatigue::{FatigueLoads, SolidFatigue, fatigue_check};
use identify::{ModeClass, flange_face_line, identify};
use mesh::{SectorMesh, SolidMeshError, SolidMeshOptions, sector_mesh};
use modal::{CyclicError, CyclicSolution, cyclic_modes_and_statics};
use scheme::{PerforationScheme, SchemeError};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;
use std::time::{Duration, Instant};

/// The thesis's limit of the modes of a perforated wheel (N_m below 6 kHz, 3.3.1) [Hz].
pub const MAX_MODE_FREQUENCY: f64 = 6000.0;

/// Options of a perforated wheel's modal analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerforatedModalOptions {
    pub mesh: SolidMeshOptions,
    /// Smallest steel ligament between holes, and between a hole and a fillet [m].
    pub ligament: f64,
    /// Modes up to this frequency [Hz].
    pub max_frequency: f64,
    /// Solve one sector per harmonic where the scheme has a common factor (true), or
    /// always the whole wheel (the reference path).
    pub cyclic_symmetry: bool,
    /// Scale the frequencies by the base wheel's ratio of an axisymmetric reference to
    /// this mesh ([`correction`]); absent: the mesh's own frequencies.
    pub frequency_correction: Option<FrequencyCorrectionOptions>,
}

impl Default for PerforatedModalOptions {
    fn default() -> Self {
        Self {
            mesh: SolidMeshOptions::default(),
            ligament: 0.01,
            max_frequency: MAX_MODE_FREQUENCY,
            cyclic_symmetry: true,
            frequency_correction: None,
        }
    }
}

impl PerforatedModalOptions {
    /// Checks every option; the error names the field (mesh options within `mesh`) and
    /// the allowed range.
    pub fn validate(&self) -> Result<(), FieldError> {
        self.mesh.validate().map_err(|e| e.within("mesh"))?;
        if !(self.ligament.is_finite() && (0.0..=0.1).contains(&self.ligament)) {
            return Err(FieldError::new(
                "ligament",
                format!("must lie between 0 and 0.1 m, got {}", self.ligament),
            ));
        }
        if !(self.max_frequency.is_finite() && (1.0..=20_000.0).contains(&self.max_frequency)) {
            return Err(FieldError::new(
                "max_frequency",
                format!(
                    "must lie between 1 and 20000 Hz, got {}",
                    self.max_frequency
                ),
            ));
        }
        if let Some(correction) = &self.frequency_correction {
            correction
                .validate()
                .map_err(|e| e.within("frequency_correction"))?;
        }
        Ok(())
    }
}

/// One mode of the wheel (a degenerate pair counts once, with `pair` set).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerforatedMode {
    pub frequency_hz: f64,
    /// Sector harmonic k of the cyclic solution.
    pub sector_harmonic: u32,
    /// Dominant circumferential harmonic n of the tyre.
    pub harmonic: u32,
    /// Share of the tyre's motion in harmonic n.
    pub purity: f64,
    pub class: ModeClass,
    /// Nodal circles (sign changes of the axial amplitude up the flange-side face),
    /// where measurable (see [`identify::ModeIdentity::nodal_circles`]).
    pub nodal_circles: Option<u32>,
    /// Whether the mode is one of a degenerate pair (two modes of the wheel).
    pub pair: bool,
}

/// Why a perforated wheel's modal analysis did not give modes.
#[derive(Debug, thiserror::Error)]
pub enum PerforatedError {
    /// The design is infeasible (the death penalty).
    #[error("infeasible perforation scheme: {0}")]
    Scheme(SchemeError),
    #[error(transparent)]
    Mesh(#[from] SolidMeshError),
    #[error(transparent)]
    Solver(#[from] CyclicError),
    #[error("option {0}")]
    Option(FieldError),
    #[error("fatigue check: {0}")]
    Fatigue(String),
    #[error("frequency correction: {0}")]
    Correction(String),
}

// By hand, not `#[from]`: the message carries the reason, and a source besides would
// print it twice in an error chain.
impl From<SchemeError> for PerforatedError {
    fn from(reason: SchemeError) -> Self {
        Self::Scheme(reason)
    }
}

/// Smallest clearance of a sector's sides from the holes, in hole-edge pieces: below it the
/// sides would cut slivers and the solver falls back to fewer sectors.
const SIDE_CLEARANCE: f64 = 0.5;

/// The modal analysis of a perforated wheel.
#[derive(Clone, Debug)]
pub struct PerforatedModes {
    pub sector: SectorMesh,
    pub solution: CyclicSolution,
    /// Every mode below the limit, ascending.
    pub modes: Vec<PerforatedMode>,
    pub mesh_time: Duration,
    pub solve_time: Duration,
}

impl PerforatedModes {
    /// Meshes and solves `scheme` on `base`.
    pub fn compute(
        base: &BaseWheel,
        scheme: &PerforationScheme,
        material: &Material,
        options: &PerforatedModalOptions,
    ) -> Result<Self, PerforatedError> {
        Self::solve(base, scheme, material, options, None).map(|(modes, _)| modes)
    }

    /// [`Self::compute`] and the EN 13979-1 fatigue check ([`fatigue`]) on the same
    /// factorizations.
    pub fn compute_with_fatigue(
        base: &BaseWheel,
        scheme: &PerforationScheme,
        material: &Material,
        options: &PerforatedModalOptions,
        fatigue: &FatigueConfig,
    ) -> Result<(Self, SolidFatigue), PerforatedError> {
        let (modes, fatigue) = Self::solve(base, scheme, material, options, Some(fatigue))?;
        Ok((modes, fatigue.expect("the check was asked for")))
    }

    fn solve(
        base: &BaseWheel,
        scheme: &PerforationScheme,
        material: &Material,
        options: &PerforatedModalOptions,
        fatigue: Option<&FatigueConfig>,
    ) -> Result<(Self, Option<SolidFatigue>), PerforatedError> {
        options.validate().map_err(PerforatedError::Option)?;
        if let Some(config) = fatigue {
            config
                .validate()
                .map_err(|e| PerforatedError::Option(e.within("fatigue")))?;
        }
        scheme.check_fit(
            base.web_inner_radius,
            base.web_outer_radius,
            options.ligament,
        )?;
        let started = Instant::now();
        let sectors = if options.cyclic_symmetry {
            usable_sectors(scheme, &options.mesh)
        } else {
            1
        };
        let sector = sector_mesh(base, scheme, sectors, &options.mesh)?;
        let first_hole = scheme.holes().first().map_or(0.0, |h| h.angle);
        let loads = fatigue
            .map(|config| FatigueLoads::new(&sector, base, first_hole, config))
            .transpose()
            .map_err(PerforatedError::Fatigue)?;
        let mesh_time = started.elapsed();
        let solved = Instant::now();
        let no_loads = Vec::new();
        let (solution, statics) = cyclic_modes_and_statics(
            &sector,
            material,
            options.max_frequency,
            loads.as_ref().map_or(&no_loads, |l| &l.loads),
        )?;
        let check = match (fatigue, &loads) {
            (Some(config), Some(loads)) => Some(
                fatigue_check(&sector, base, material, loads, &statics, config)
                    .map_err(PerforatedError::Fatigue)?,
            ),
            _ => None,
        };
        drop(statics);
        let solve_time = solved.elapsed();
        let mut modes = Self::identified(base, sector, solution);
        modes.mesh_time = mesh_time;
        modes.solve_time = solve_time;
        if let Some(reference) = &options.frequency_correction {
            modes = BaseCorrection::of(base, material, options, reference)?.apply(base, modes);
        }
        Ok((modes, check))
    }

    /// The modes of a solved sector (or whole wheel) of `base`, identified.
    pub fn identified(base: &BaseWheel, sector: SectorMesh, solution: CyclicSolution) -> Self {
        let face = flange_face_line(&sector, base);
        let modes = mode_order(&solution)
            .into_iter()
            .map(|(k, i)| {
                let h = &solution.harmonics[k];
                let identity = identify(&sector, h, i, &face);
                PerforatedMode {
                    frequency_hz: frequency_hz(h.eigenvalues[i]),
                    sector_harmonic: h.harmonic,
                    harmonic: identity.harmonic,
                    purity: identity.purity,
                    class: identity.class,
                    nodal_circles: identity.nodal_circles,
                    pair: h.complex,
                }
            })
            .collect();
        Self {
            sector,
            solution,
            modes,
            mesh_time: Duration::ZERO,
            solve_time: Duration::ZERO,
        }
    }
}

/// Natural frequency [Hz] of an eigenvalue omega^2.
fn frequency_hz(eigenvalue: f64) -> f64 {
    eigenvalue.max(0.0).sqrt() / TAU
}

/// The modes of a cyclic solution in ascending frequency, each as (index into
/// `harmonics`, index of its eigenvalue): the order of [`PerforatedModes::modes`].
pub fn mode_order(solution: &CyclicSolution) -> Vec<(usize, usize)> {
    let mut order: Vec<(usize, usize)> = solution
        .harmonics
        .iter()
        .enumerate()
        .flat_map(|(k, h)| (0..h.eigenvalues.len()).map(move |i| (k, i)))
        .collect();
    let frequency = |&(k, i): &(usize, usize)| frequency_hz(solution.harmonics[k].eigenvalues[i]);
    order.sort_by(|a, b| frequency(a).total_cmp(&frequency(b)));
    order
}

/// The sector count for a scheme: its symmetry order, reduced to a divisor whose sector
/// sides clear the holes (1, the whole wheel, needs no sides). The unperforated wheel
/// uses 8 sectors.
pub fn usable_sectors(scheme: &PerforationScheme, options: &SolidMeshOptions) -> u32 {
    let order = scheme.symmetry_order().unwrap_or(8);
    let holes = scheme.holes();
    (2..=order)
        .rev()
        .filter(|&g| order.is_multiple_of(g))
        .find(|&g| mesh::sector_start(&holes, g).1 >= SIDE_CLEARANCE * options.hole_element_size)
        .unwrap_or(1)
}

#[cfg(test)]
pub(crate) mod tests;

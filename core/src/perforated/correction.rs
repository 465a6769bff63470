//! Correction of a perforated design's natural frequencies for the 3D mesh's error, from
//! its base wheel (a two-fidelity step beyond the thesis, which solved every candidate on
//! one mesh, 3.5.1).
//!
//! The 3D model's discretisation error sits mostly in the web's bending and the revolved
//! sections (`docs/validation.md`, 3.5.1), which the holes change little. The unperforated
//! base wheel is solved twice, once on the design loop's 3D mesh and once by the
//! axisymmetric model (Eq. 2.6's modes) on a fine section mesh, and each of its modes gives
//! a ratio `f_axisymmetric / f_3D` per tyre harmonic n and order within n. Each mode of a
//! design, identified by its dominant harmonic n, is scaled by the ratio of the base
//! wheel's mode of the same n nearest in frequency (its eigenvalue by the ratio squared).
//! For the unperforated base the corrected frequencies are the axisymmetric ones; for a
//! perforated design the correction removes the part of the error the holes leave alone,
//! so a coarse mesh with the correction can stand in for a fine one (measured in
//! `docs/validation.md`). Mode shapes, the fatigue check and the static fields are the
//! coarse mesh's.

use super::base::BaseWheel;
use super::{PerforatedError, PerforatedModalOptions, PerforatedModes};
use crate::fe::material::Material;
use crate::field::FieldError;
use crate::perforated::scheme::PerforationScheme;
use crate::track::table::ProcessCache;
use crate::wheel::modal::{ModalOptions, ModeSelection, WheelModel};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How the base wheel's reference frequencies are computed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrequencyCorrectionOptions {
    /// Element size of the axisymmetric reference model [m] (3 mm: converged to about
    /// 0.01 % below 6 kHz, `docs/validation.md`).
    pub reference_element_size: f64,
    /// Harmonics of the axisymmetric reference model (0 ..= this).
    pub max_harmonic: u32,
}

impl Default for FrequencyCorrectionOptions {
    fn default() -> Self {
        Self {
            reference_element_size: 0.003,
            max_harmonic: 40,
        }
    }
}

impl FrequencyCorrectionOptions {
    /// Checks ranges; errors name the field.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.reference_element_size.is_finite()
            && (0.001..=0.02).contains(&self.reference_element_size))
        {
            return Err(FieldError::new(
                "reference_element_size",
                format!(
                    "must lie between 0.001 and 0.02 m, got {}",
                    self.reference_element_size
                ),
            ));
        }
        if !(1..=100).contains(&self.max_harmonic) {
            return Err(FieldError::new(
                "max_harmonic",
                format!("must lie between 1 and 100, got {}", self.max_harmonic),
            ));
        }
        Ok(())
    }
}

/// The base wheel's ratios: per tyre harmonic n, its 3D modes' frequencies [Hz] ascending
/// (degenerate twins merged) with `f_axisymmetric / f_3D`.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseCorrection {
    by_harmonic: BTreeMap<u32, Vec<(f64, f64)>>,
}

/// Corrections kept per process (one per base wheel, mesh and reference).
static CORRECTIONS: ProcessCache<BaseCorrection> = ProcessCache::new(4);

impl BaseCorrection {
    /// The ratios of `base` for the 3D model of `options` (its `frequency_correction`
    /// gives the reference), cached per process by their inputs.
    pub fn of(
        base: &BaseWheel,
        material: &Material,
        options: &PerforatedModalOptions,
        reference: &FrequencyCorrectionOptions,
    ) -> Result<std::sync::Arc<Self>, PerforatedError> {
        let uncorrected = PerforatedModalOptions {
            frequency_correction: None,
            cyclic_symmetry: true,
            ..options.clone()
        };
        // The base by its section and web band (its finely divided outline follows from
        // them and would make a long key for every design).
        CORRECTIONS.get_or_compute(
            format!(
                "{:?}|{}|{}|{material:?}|{uncorrected:?}|{reference:?}",
                base.section, base.web_inner_radius, base.web_outer_radius
            ),
            || Self::new(base, material, &uncorrected, reference),
        )
    }

    fn new(
        base: &BaseWheel,
        material: &Material,
        options: &PerforatedModalOptions,
        reference: &FrequencyCorrectionOptions,
    ) -> Result<Self, PerforatedError> {
        reference
            .validate()
            .map_err(|e| PerforatedError::Option(e.within("frequency_correction")))?;
        let solid = PerforatedModes::compute(base, &PerforationScheme::none(), material, options)?;
        let axisymmetric = WheelModel::new(
            &base.section,
            material,
            &ModalOptions {
                max_element_size: reference.reference_element_size,
                max_harmonic: reference.max_harmonic,
                modes: ModeSelection::Below {
                    frequency_hz: 1.1 * options.max_frequency,
                },
                ..ModalOptions::default()
            },
        )
        .and_then(|model| model.solve())
        .map_err(|e| PerforatedError::Correction(e.to_string()))?
        .modes;
        let mut reference_hz: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
        for mode in &axisymmetric {
            reference_hz
                .entry(mode.nodal_diameters)
                .or_default()
                .push(mode.frequency_hz);
        }
        let mut solid_hz: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
        for mode in &solid.modes {
            solid_hz
                .entry(mode.harmonic)
                .or_default()
                .push(mode.frequency_hz);
        }
        let mut by_harmonic = BTreeMap::new();
        for (n, mut frequencies) in solid_hz {
            frequencies.sort_by(f64::total_cmp);
            // A harmonic n with 2n a multiple of the sector count is two real modes of
            // (nearly) one frequency in 3D and one pair in the axisymmetric model.
            frequencies.dedup_by(|b, a| (*b / *a - 1.0).abs() < 1e-4);
            let Some(mut targets) = reference_hz.remove(&n) else {
                continue;
            };
            targets.sort_by(f64::total_cmp);
            let ratios: Vec<(f64, f64)> = frequencies
                .iter()
                .zip(&targets)
                .map(|(&solid, &target)| (solid, target / solid))
                .collect();
            if !ratios.is_empty() {
                by_harmonic.insert(n, ratios);
            }
        }
        if by_harmonic.is_empty() {
            return Err(PerforatedError::Correction(
                "the base wheel has no mode below the limit in both models".into(),
            ));
        }
        Ok(Self { by_harmonic })
    }

    /// The ratio for a mode of dominant harmonic `n` at `frequency_hz`: the base wheel's
    /// mode of that harmonic nearest in frequency (of any harmonic if the base has none
    /// of n below the limit).
    pub fn ratio(&self, n: u32, frequency_hz: f64) -> f64 {
        let nearest = |entries: &mut dyn Iterator<Item = &(f64, f64)>| {
            entries
                .min_by(|a, b| {
                    (a.0 - frequency_hz)
                        .abs()
                        .total_cmp(&(b.0 - frequency_hz).abs())
                })
                .map_or(1.0, |&(_, ratio)| ratio)
        };
        match self.by_harmonic.get(&n) {
            Some(entries) => nearest(&mut entries.iter()),
            None => nearest(&mut self.by_harmonic.values().flatten()),
        }
    }

    /// `modes` with every eigenvalue scaled by its ratio squared, identified again (the
    /// order may change).
    pub fn apply(&self, base: &BaseWheel, modes: PerforatedModes) -> PerforatedModes {
        let PerforatedModes {
            sector,
            mut solution,
            modes: identified,
            mesh_time,
            solve_time,
        } = modes;
        for ((k, i), mode) in super::mode_order(&solution).into_iter().zip(&identified) {
            let ratio = self.ratio(mode.harmonic, mode.frequency_hz);
            solution.harmonics[k].eigenvalues[i] *= ratio * ratio;
        }
        let mut corrected = PerforatedModes::identified(base, sector, solution);
        corrected.mesh_time = mesh_time;
        corrected.solve_time = solve_time;
        corrected
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perforated::base::BaseWeb;
    use crate::perforated::mesh::SolidMeshOptions;
    use crate::perforated::tests::{axisymmetric_frequencies, coarse_options};

    /// Every mode of the wheel, a pair twice, ascending [Hz].
    fn spectrum(modes: &PerforatedModes) -> Vec<f64> {
        let mut all: Vec<f64> = modes
            .modes
            .iter()
            .flat_map(|m| std::iter::repeat_n(m.frequency_hz, if m.pair { 2 } else { 1 }))
            .collect();
        all.sort_by(f64::total_cmp);
        all
    }

    /// The largest relative difference of two spectra, mode by mode.
    fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x / y - 1.0).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_corrected_coarse_mesh_is_closer_to_a_fine_mesh_than_the_coarse_mesh() {
        let base = BaseWheel::template(BaseWeb::Straight).unwrap();
        let material = Material::steel();
        let max_frequency = 1500.0;
        let coarse = coarse_options(max_frequency, true);
        let corrected = PerforatedModalOptions {
            frequency_correction: Some(FrequencyCorrectionOptions {
                reference_element_size: 0.005,
                ..FrequencyCorrectionOptions::default()
            }),
            ..coarse.clone()
        };
        // The unperforated base corrected is the axisymmetric reference mode by mode (to
        // the 3D mesh's split of a degenerate pair into two real modes, merged below 1e-4).
        let axisymmetric = axisymmetric_frequencies(&base, 0.005, max_frequency);
        let base_corrected = spectrum(
            &PerforatedModes::compute(&base, &PerforationScheme::none(), &material, &corrected)
                .unwrap(),
        );
        assert_eq!(base_corrected.len(), axisymmetric.len());
        let exact = largest_difference(&base_corrected, &axisymmetric);
        assert!(exact < 1e-4, "{exact}");
        // Four holes: the coarse mesh and the corrected coarse mesh against a finer mesh.
        let scheme = PerforationScheme::with_default_phases(&[(4, 0.3, 0.04)]);
        let fine = PerforatedModalOptions {
            mesh: SolidMeshOptions {
                section_element_size: 0.015,
                hub_element_size: 0.015,
                web_element_size: 0.025,
                hole_element_size: 0.01,
                circumferential_element_size: 0.04,
                web_layers: 2,
                ..SolidMeshOptions::default()
            },
            ..coarse.clone()
        };
        let solve = |options: &PerforatedModalOptions| {
            spectrum(&PerforatedModes::compute(&base, &scheme, &material, options).unwrap())
        };
        let (raw, with_correction, finer) = (solve(&coarse), solve(&corrected), solve(&fine));
        let raw_error = largest_difference(&raw, &finer);
        let corrected_error = largest_difference(&with_correction, &finer);
        assert!(
            corrected_error < 0.5 * raw_error,
            "coarse {:.3} %, corrected {:.3} % from the finer mesh",
            100.0 * raw_error,
            100.0 * corrected_error
        );
    }

    #[test]
    fn a_bad_reference_size_is_named() {
        let options = FrequencyCorrectionOptions {
            reference_element_size: 0.5,
            ..FrequencyCorrectionOptions::default()
        };
        assert_eq!(
            options.validate().unwrap_err().field,
            "reference_element_size"
        );
        let modal = PerforatedModalOptions {
            frequency_correction: Some(options),
            ..PerforatedModalOptions::default()
        };
        assert_eq!(
            modal.validate().unwrap_err().field,
            "frequency_correction.reference_element_size"
        );
    }
}

//! Track configuration. Defaults are the thesis's validation track (Table 4.2, 4.2):
//! UIC54 rail, concrete bibloc sleepers 0.6 m apart, steel with rho = 7850 kg/m^3,
//! E = 2.1e11 N/m^2, nu = 0.3.
//!
//! Table 4.2 gives pad stiffness 2.17e9 (vertical) / 1.67e8 (lateral) N/m^2 and ballast
//! stiffness 1.17e8 / 5.83e7 N/m^2 (per metre of track, per rail). The ballast loss factor
//! reads "2" in the extracted text; it is used as 2.0 (a highly damped ballast, in line with
//! the values TWINS users quote for ballast).

use super::deformable::DeformableOptions;
use super::rail_profile::RailProfile;
use super::table::TrackModel;
use crate::field::FieldError;
use crate::geometry::{Outline, OutlineError};
use serde::{Deserialize, Serialize};

/// Bending properties of the rail in one direction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BendingConfig {
    /// Bending stiffness EI [N m^2].
    pub bending_stiffness: f64,
    /// Timoshenko shear coefficient kappa [-].
    pub shear_coefficient: f64,
}

/// The rail as a beam.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailConfig {
    /// Young's modulus [N/m^2].
    pub youngs_modulus: f64,
    /// Poisson's ratio [-].
    pub poisson_ratio: f64,
    /// Density [kg/m^3].
    pub density: f64,
    /// Mass per unit length rho A [kg/m].
    pub mass_per_length: f64,
    /// Structural loss factor eta_r [-].
    pub loss_factor: f64,
    pub vertical: BendingConfig,
    pub lateral: BendingConfig,
    /// Transverse radius of the rail head r_2^R [m] (for the contact).
    pub head_transverse_radius: f64,
}

/// Pad and ballast in one direction, per unit length of track (per rail).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportConfig {
    /// Rail pad stiffness per unit length k'_p [N/m^2].
    pub pad_stiffness: f64,
    /// Pad loss factor eta_p [-].
    pub pad_loss_factor: f64,
    /// Ballast stiffness per unit length k'_b [N/m^2].
    pub ballast_stiffness: f64,
    /// Ballast loss factor eta_b [-].
    pub ballast_loss_factor: f64,
}

/// The foundation: sleepers between pad and ballast.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FoundationConfig {
    /// Distance between sleepers [m].
    pub sleeper_spacing: f64,
    /// Sleeper mass per unit length of track, per rail, m'_s [kg/m].
    pub sleeper_mass_per_length: f64,
    pub vertical: SupportConfig,
    pub lateral: SupportConfig,
}

/// Sleeper geometry used for its radiation (4.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SleeperGeometry {
    /// Length across the track of the radiating block [m].
    pub length: f64,
    pub height: f64,
    pub width: f64,
}

/// A whole track configuration; a table that gives some fields takes the others from the
/// default (the thesis's Table 4.2 track).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackConfig {
    pub rail: RailConfig,
    pub foundation: FoundationConfig,
    /// Level L_X = 20 log10 |X| of the cross receptance factor of Eq. 2.36-2.37 [dB].
    pub cross_receptance_level_db: f64,
    pub sleeper: SleeperGeometry,
    /// Rail model: `timoshenko` (default) or `deformable`.
    #[serde(default)]
    pub model: TrackModel,
    /// Rail cross-section of the deformable model and of the rail radiation.
    #[serde(default = "RailProfile::uic54")]
    pub rail_profile: RailProfile,
    /// A rail outline in the text format of `crate::geometry::outline` (x lateral, y up,
    /// foot flat at y = 0, contact at the top of x = 0); replaces `rail_profile` when given.
    /// (No `skip_serializing_if`: the config also travels as bincode, which needs every
    /// field.)
    #[serde(default)]
    pub rail_outline: Option<String>,
    /// Options of the deformable model.
    #[serde(default)]
    pub deformable: DeformableOptions,
    /// Options of the rail and sleeper radiation.
    #[serde(default)]
    pub radiation: TrackRadiationOptions,
}

impl Default for TrackConfig {
    fn default() -> Self {
        Self {
            rail: RailConfig {
                youngs_modulus: 2.1e11,
                poisson_ratio: 0.3,
                density: 7850.0,
                mass_per_length: 54.43,
                loss_factor: 0.02,
                vertical: BendingConfig {
                    bending_stiffness: 4.93e6,
                    shear_coefficient: 0.4,
                },
                lateral: BendingConfig {
                    bending_stiffness: 0.87e6,
                    shear_coefficient: 0.4,
                },
                head_transverse_radius: 0.3,
            },
            foundation: FoundationConfig {
                sleeper_spacing: 0.6,
                sleeper_mass_per_length: 203.33,
                vertical: SupportConfig {
                    pad_stiffness: 2.17e9,
                    pad_loss_factor: 0.25,
                    ballast_stiffness: 1.17e8,
                    ballast_loss_factor: 2.0,
                },
                lateral: SupportConfig {
                    pad_stiffness: 1.67e8,
                    pad_loss_factor: 0.25,
                    ballast_stiffness: 5.83e7,
                    ballast_loss_factor: 2.0,
                },
            },
            cross_receptance_level_db: -15.0,
            sleeper: SleeperGeometry {
                length: 0.84,
                height: 0.22,
                width: 0.25,
            },
            model: TrackModel::Timoshenko,
            rail_profile: RailProfile::uic54(),
            rail_outline: None,
            deformable: DeformableOptions::default(),
            radiation: TrackRadiationOptions::default(),
        }
    }
}

fn check(field: &str, value: f64, min: f64, max: f64, open_min: bool) -> Result<(), FieldError> {
    let ok = value.is_finite() && value <= max && if open_min { value > min } else { value >= min };
    if ok {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!(
                "must be {} {min} and <= {max}, got {value}",
                if open_min { ">" } else { ">=" }
            ),
        ))
    }
}

impl TrackConfig {
    /// Checks every parameter against its physical range.
    pub fn validate(&self) -> Result<(), FieldError> {
        let r = &self.rail;
        check(
            "track.rail.youngs_modulus",
            r.youngs_modulus,
            0.0,
            1e13,
            true,
        )?;
        check("track.rail.poisson_ratio", r.poisson_ratio, -1.0, 0.5, true)?;
        if r.poisson_ratio >= 0.5 {
            return Err(FieldError {
                field: "track.rail.poisson_ratio".into(),
                message: format!("must be < 0.5, got {}", r.poisson_ratio),
            });
        }
        check("track.rail.density", r.density, 0.0, 1e5, true)?;
        check(
            "track.rail.mass_per_length",
            r.mass_per_length,
            0.0,
            1e4,
            true,
        )?;
        // Damping selects the outgoing waves of the infinite beam: it must not vanish.
        check("track.rail.loss_factor", r.loss_factor, 0.0, 1.0, true)?;
        for (name, b) in [("vertical", &r.vertical), ("lateral", &r.lateral)] {
            check(
                &format!("track.rail.{name}.bending_stiffness"),
                b.bending_stiffness,
                0.0,
                1e12,
                true,
            )?;
            check(
                &format!("track.rail.{name}.shear_coefficient"),
                b.shear_coefficient,
                0.0,
                1.0,
                true,
            )?;
        }
        check(
            "track.rail.head_transverse_radius",
            r.head_transverse_radius,
            0.0,
            100.0,
            true,
        )?;
        let f = &self.foundation;
        check(
            "track.foundation.sleeper_spacing",
            f.sleeper_spacing,
            0.0,
            10.0,
            true,
        )?;
        check(
            "track.foundation.sleeper_mass_per_length",
            f.sleeper_mass_per_length,
            0.0,
            1e5,
            false,
        )?;
        for (name, s) in [("vertical", &f.vertical), ("lateral", &f.lateral)] {
            let p = format!("track.foundation.{name}");
            check(
                &format!("{p}.pad_stiffness"),
                s.pad_stiffness,
                0.0,
                1e13,
                true,
            )?;
            check(
                &format!("{p}.pad_loss_factor"),
                s.pad_loss_factor,
                0.0,
                10.0,
                false,
            )?;
            check(
                &format!("{p}.ballast_stiffness"),
                s.ballast_stiffness,
                0.0,
                1e13,
                true,
            )?;
            check(
                &format!("{p}.ballast_loss_factor"),
                s.ballast_loss_factor,
                0.0,
                10.0,
                false,
            )?;
        }
        check(
            "track.cross_receptance_level_db",
            self.cross_receptance_level_db,
            -200.0,
            0.0,
            false,
        )?;
        let s = &self.sleeper;
        check("track.sleeper.length", s.length, 0.0, 10.0, true)?;
        check("track.sleeper.height", s.height, 0.0, 10.0, true)?;
        check("track.sleeper.width", s.width, 0.0, 10.0, true)?;
        if let Err(super::deformable::DeformableError::Option(e)) = self.deformable.validate() {
            return Err(e);
        }
        self.radiation
            .validate()
            .map_err(|e| e.within("track.radiation"))?;
        if self.rail_outline.is_some() && self.radiation.rail_sources == SourceLayout::Boxes {
            return Err(FieldError::new(
                "track.radiation.rail_sources",
                "`boxes` needs the parametric rail_profile; use `offset` with rail_outline",
            ));
        }
        self.rail_section().map_err(|e| {
            let field = if self.rail_outline.is_some() {
                "track.rail_outline"
            } else {
                "track.rail_profile"
            };
            FieldError::new(field, e.to_string())
        })?;
        Ok(())
    }

    /// The rail's cross-section: `rail_outline` if given, else the parametric profile.
    pub fn rail_section(&self) -> Result<Outline, OutlineError> {
        match &self.rail_outline {
            Some(text) => Outline::parse(text),
            None => self.rail_profile.outline(),
        }
    }

    /// Rail cross-section area A = (rho A) / rho [m^2].
    pub fn rail_area(&self) -> f64 {
        self.rail.mass_per_length / self.rail.density
    }

    /// Shear modulus G = E / (2 (1 + nu)).
    pub fn shear_modulus(&self) -> f64 {
        self.rail.youngs_modulus / (2.0 * (1.0 + self.rail.poisson_ratio))
    }
}

/// Options of the rail and sleeper radiation.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackRadiationOptions {
    /// Waves summed, the least decaying first (thesis 3.3.3: N_r = 20).
    pub rail_waves: usize,
    /// Points of the radiation grid per one-third-octave band.
    pub points_per_band: usize,
    /// Where the rail's triplets sit: `offset` (default: a curve inside the surface, every
    /// `rail_source_spacing`) or `boxes` (the thesis's centre lines of head, web and foot,
    /// for the parametric profile only; see docs/validation.md for its accuracy).
    pub rail_sources: SourceLayout,
    /// Spacing of the equivalent sources along the rail surface [m].
    pub rail_source_spacing: f64,
    /// Spacing of the equivalent sources along the sleeper surface [m].
    pub sleeper_source_spacing: f64,
}

impl Default for TrackRadiationOptions {
    fn default() -> Self {
        Self {
            rail_waves: 20,
            points_per_band: 2,
            rail_sources: SourceLayout::Offset,
            rail_source_spacing: 0.005,
            sleeper_source_spacing: 0.03,
        }
    }
}

impl TrackRadiationOptions {
    /// Checks the ranges; the error names the field within the `radiation` table.
    pub fn validate(&self) -> Result<(), FieldError> {
        let bad = |field: &str, message: String| Err(FieldError::new(field, message));
        if !(1..=500).contains(&self.rail_waves) {
            return bad(
                "rail_waves",
                format!("must be in 1..=500, got {}", self.rail_waves),
            );
        }
        if !(1..=50).contains(&self.points_per_band) {
            return bad(
                "points_per_band",
                format!("must be in 1..=50, got {}", self.points_per_band),
            );
        }
        if !(self.rail_source_spacing >= 0.001 && self.rail_source_spacing <= 0.05) {
            return bad(
                "rail_source_spacing",
                format!(
                    "must be in [0.001, 0.05] m, got {}",
                    self.rail_source_spacing
                ),
            );
        }
        if !(self.sleeper_source_spacing >= 0.005 && self.sleeper_source_spacing <= 0.2) {
            return bad(
                "sleeper_source_spacing",
                format!(
                    "must be in [0.005, 0.2] m, got {}",
                    self.sleeper_source_spacing
                ),
            );
        }
        Ok(())
    }
}

/// Placement of the rail's equivalent sources.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceLayout {
    #[default]
    Offset,
    Boxes,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_derive_the_documented_section() {
        let t = TrackConfig::default();
        t.validate().unwrap();
        assert!((t.rail_area() - 6.934e-3).abs() < 1e-6);
        assert!(
            (t.rail.vertical.bending_stiffness / t.rail.youngs_modulus - 2.348e-5).abs() < 1e-8
        );
    }

    #[test]
    fn impossible_values_name_the_field() {
        let mut t = TrackConfig::default();
        t.foundation.vertical.pad_stiffness = -1.0;
        assert_eq!(
            t.validate().unwrap_err().field,
            "track.foundation.vertical.pad_stiffness"
        );
        let mut t = TrackConfig::default();
        t.rail.poisson_ratio = 0.5;
        assert_eq!(t.validate().unwrap_err().field, "track.rail.poisson_ratio");
        let mut t = TrackConfig::default();
        t.rail.loss_factor = 0.0;
        assert_eq!(t.validate().unwrap_err().field, "track.rail.loss_factor");
        let mut t = TrackConfig::default();
        t.rail.lateral.shear_coefficient = f64::NAN;
        assert_eq!(
            t.validate().unwrap_err().field,
            "track.rail.lateral.shear_coefficient"
        );
    }
}

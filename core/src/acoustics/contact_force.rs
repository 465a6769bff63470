//! The radial contact-force signal F_c(t) that the perforated-wheel study applies to every
//! candidate (thesis 2.3.4, Fig. 2.13).
//!
//! The thesis takes F_c(t) from another interaction model ([55]) with ISO 3095 roughness,
//! pseudo-random phases and V = 160 km/h, and keeps it fixed over all candidates. Here it
//! comes from this crate's own frequency-domain interaction (Eq. 2.11-2.12): the base
//! wheel's axisymmetric modes (unperforated, Eq. 2.6), the track's receptance (2.4) and
//! the Hertz contact (2.5.2), on lines of width 1 / T over 45 Hz - 6 kHz. Each line's
//! mean-square roughness (each wavelength band's energy spread over its frequency interval,
//! then the contact filter of Eq. 2.90) gets a phase drawn from the config's seed, and the
//! vertical force per unit roughness turns it into a complex force amplitude `A_k`:
//! `F_c(t) = sum_k Re(A_k e^(i 2 pi f_k t))`, periodic in T. The samples come from one
//! inverse FFT (the lines lie on the DFT grid of the record).
//!
//! Defaults: the rail roughness is the ISO 3095:2013 limit and the wheel adds none (the
//! thesis names ISO 3095 only); the deformable track, because the Timoshenko beam's
//! validity ends near 5.5 kHz; 65 536 samples over T = 1 s, so the force's linear
//! interpolation between samples (`crate::numerics::oscillator`) loses at most 0.12 dB at
//! 6 kHz (the factor sinc^2(pi f / f_s)).
//!
//! Everything but the phases is independent of the seed ([`ContactForceLines`]): a study
//! that averages over several phase realisations (`realisations`, seeds `seed`,
//! `seed + 1`, ...) builds the lines once and draws each realisation from them. The lines
//! keep the rail's and the contact's receptance, so the same roughness can be coupled to
//! another wheel's point receptance (`coupling = "each_design"`: every design's own 3D
//! modes instead of the base wheel's, `crate::pipeline::perforated_wheel`).

use crate::acoustics::roughness::{
    RoughnessSpectrum, contact_filter, remington_filter, spread_over_lines,
};
use crate::acoustics::wheel_noise::{
    ContactFilter, ContactReceptance, RollingConfig, unit_roughness_force, wheel_point_receptance,
};
use crate::fe::material::Material;
use crate::field::FieldError;
use crate::numerics::lanczos::SplitMix64;
use crate::track::table::{RailReceptance, TrackError, TrackModel};
use crate::track::{TrackConfig, track_table};
use crate::wheel::modal::{ModalError, ModalOptions, ModeSelection, WheelModel};
use crate::wheel::section::WheelSection;
use num_complex::Complex64;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// How the contact force is built.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactForceConfig {
    /// Speed, load, contact filter (the bands of `rolling` are not used here).
    pub rolling: RollingConfig,
    pub track: TrackConfig,
    /// Rail roughness (default: the ISO 3095:2013 limit).
    pub rail_roughness: Option<RoughnessSpectrum>,
    /// Wheel roughness added in energy (default: none).
    pub wheel_roughness: Option<RoughnessSpectrum>,
    /// Samples per second [Hz] and record length T [s].
    pub sample_rate_hz: f64,
    pub duration_s: f64,
    /// Lines from `lowest_hz` to `highest_hz` [Hz].
    pub lowest_hz: f64,
    pub highest_hz: f64,
    /// Seed of the roughness phases (default 1, independent of the run's GA seed).
    pub seed: u64,
    /// Phase realisations a study averages its sound power over (seeds `seed`, `seed + 1`,
    /// ...; 1: the one fixed signal of the thesis).
    pub realisations: u32,
    /// Whose point receptance the roughness is coupled to (Eq. 2.11-2.12).
    pub coupling: ForceCoupling,
    /// The base wheel's axisymmetric modal analysis (its receptance).
    pub wheel_modal: ModalOptions,
}

impl Default for ContactForceConfig {
    fn default() -> Self {
        Self {
            rolling: RollingConfig {
                speed_kmh: 160.0,
                ..RollingConfig::default()
            },
            track: TrackConfig {
                model: TrackModel::Deformable,
                ..TrackConfig::default()
            },
            rail_roughness: None,
            wheel_roughness: None,
            sample_rate_hz: 65536.0,
            duration_s: 1.0,
            lowest_hz: 45.0,
            highest_hz: 6000.0,
            seed: 1,
            realisations: 1,
            coupling: ForceCoupling::BaseWheel,
            wheel_modal: ModalOptions {
                modes: ModeSelection::Below {
                    frequency_hz: 8000.0,
                },
                max_harmonic: 30,
                ..ModalOptions::default()
            },
        }
    }
}

impl ContactForceConfig {
    /// Samples in the record.
    pub fn samples(&self) -> usize {
        (self.sample_rate_hz * self.duration_s).round() as usize
    }

    /// Checks every field; errors name it and the allowed range.
    pub fn validate(&self) -> Result<(), FieldError> {
        self.rolling.validate().map_err(|e| e.within("rolling"))?;
        self.track.validate().map_err(|e| e.within("track"))?;
        for (field, spectrum) in [
            ("rail_roughness", &self.rail_roughness),
            ("wheel_roughness", &self.wheel_roughness),
        ] {
            if let Some(s) = spectrum {
                s.validate().map_err(|e| e.within(field))?;
            }
        }
        if !(self.duration_s.is_finite() && (0.05..=20.0).contains(&self.duration_s)) {
            return Err(FieldError::new(
                "duration_s",
                format!("must lie between 0.05 and 20 s, got {}", self.duration_s),
            ));
        }
        if !(self.lowest_hz.is_finite() && self.lowest_hz > 0.0 && self.lowest_hz < self.highest_hz)
        {
            return Err(FieldError::new(
                "lowest_hz",
                format!(
                    "must be > 0 and below highest_hz = {}, got {}",
                    self.highest_hz, self.lowest_hz
                ),
            ));
        }
        if !(self.highest_hz.is_finite() && self.highest_hz <= 20_000.0) {
            return Err(FieldError::new(
                "highest_hz",
                format!("must be at most 20000 Hz, got {}", self.highest_hz),
            ));
        }
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz >= 4.0 * self.highest_hz) {
            return Err(FieldError::new(
                "sample_rate_hz",
                format!(
                    "must be at least 4 highest_hz = {} Hz (the linear interpolation of the force loses 10 log10 sinc^2(pi f / f_s) dB), got {}",
                    4.0 * self.highest_hz,
                    self.sample_rate_hz
                ),
            ));
        }
        let samples = self.samples();
        if samples > 1 << 22 || !samples.is_multiple_of(2) {
            return Err(FieldError::new(
                "sample_rate_hz",
                format!(
                    "sample_rate_hz * duration_s must be an even number of samples up to 4194304, got {samples}"
                ),
            ));
        }
        if !(self.lowest_hz * self.duration_s).is_finite() || self.lines().is_empty() {
            return Err(FieldError::new(
                "duration_s",
                format!(
                    "no line of spacing 1 / duration_s = {} Hz lies between lowest_hz and highest_hz",
                    1.0 / self.duration_s
                ),
            ));
        }
        if !(1..=MAX_REALISATIONS).contains(&self.realisations) {
            return Err(FieldError::new(
                "realisations",
                format!(
                    "must lie between 1 and {MAX_REALISATIONS}, got {}",
                    self.realisations
                ),
            ));
        }
        self.wheel_modal
            .validate()
            .map_err(|e| e.within("wheel_modal"))?;
        Ok(())
    }

    /// DFT bins of the lines (bin k is at k / T).
    pub fn lines(&self) -> Vec<usize> {
        let t = self.duration_s;
        let first = (self.lowest_hz * t).ceil().max(1.0) as usize;
        let last = (self.highest_hz * t).floor() as usize;
        (first..=last).collect()
    }
}

/// Most phase realisations of one study.
pub const MAX_REALISATIONS: u32 = 64;

/// The wheel the contact force is computed with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceCoupling {
    /// The unperforated base wheel's axisymmetric receptance, one force for every design
    /// (the thesis: a fixed force from another model).
    BaseWheel,
    /// Each design's own point receptance from its 3D modes (damping ratios of
    /// `wheel_modal.damping`): the force a design meets on the same roughness and track.
    EachDesign,
}

/// The contact force of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactForce {
    pub sample_rate_hz: f64,
    /// F_c(t_j) at t_j = j / f_s over one period [N].
    pub samples: Vec<f64>,
    /// DFT bin of each line (frequency `bin / T`).
    pub bins: Vec<usize>,
    pub frequencies_hz: Vec<f64>,
    /// Complex force amplitude of each line [N].
    pub amplitudes: Vec<Complex64>,
    /// Filtered roughness per line [m rms].
    pub roughness_rms: Vec<f64>,
}

impl ContactForce {
    /// Record length T [s].
    pub fn duration(&self) -> f64 {
        self.samples.len() as f64 / self.sample_rate_hz
    }

    /// Root-mean-square force over the record [N].
    pub fn rms(&self) -> f64 {
        (self.samples.iter().map(|f| f * f).sum::<f64>() / self.samples.len() as f64).sqrt()
    }
}

/// Why the contact force could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ContactForceError {
    #[error("contact force option {0}")]
    Option(FieldError),
    #[error("contact force track: {0}")]
    Track(TrackError),
    #[error("contact force, the base wheel's modes: {0}")]
    Modal(ModalError),
}

/// The seed-independent part of a study's force: per line its frequency, the force per
/// unit roughness times the line's rms roughness (`sqrt 2 rms H`, a complex amplitude
/// before the phase) and the filtered roughness.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactForceLines {
    pub sample_rate_hz: f64,
    pub samples: usize,
    pub bins: Vec<usize>,
    pub frequencies_hz: Vec<f64>,
    /// Complex force amplitude of each line at phase 0 [N].
    pub unphased: Vec<Complex64>,
    /// Filtered roughness per line [m rms].
    pub roughness_rms: Vec<f64>,
    /// The rail's receptance at each line and the contact's.
    rail: Vec<RailReceptance>,
    contact: ContactReceptance,
}

impl ContactForceLines {
    /// The same roughness on the same track coupled to another wheel, whose vertical and
    /// lateral point receptance at the contact is `wheel(omega)`.
    pub fn coupled_to(&self, wheel: impl Fn(f64) -> [[Complex64; 2]; 2]) -> Self {
        let unphased = self
            .frequencies_hz
            .iter()
            .zip(&self.rail)
            .zip(&self.roughness_rms)
            .map(|((&f, rail), &rms)| {
                let omega = TAU * f;
                unit_roughness_force(wheel(omega), rail, &self.contact, omega)[0]
                    * (2f64.sqrt() * rms)
            })
            .collect();
        Self {
            unphased,
            ..self.clone()
        }
    }

    /// Every realisation of `config` (seeds `seed` to `seed + realisations - 1`).
    pub fn realisations(&self, config: &ContactForceConfig) -> Vec<ContactForce> {
        (0..u64::from(config.realisations))
            .map(|r| self.realise(config.seed.wrapping_add(r)))
            .collect()
    }

    /// The force whose roughness phases come from `seed`.
    pub fn realise(&self, seed: u64) -> ContactForce {
        let mut phases = SplitMix64(seed);
        let amplitudes: Vec<Complex64> = self
            .unphased
            .iter()
            .map(|a| a * Complex64::from_polar(1.0, TAU * (phases.next_unit() + 0.5)))
            .collect();
        let n = self.samples;
        let mut spectrum = vec![Complex64::new(0.0, 0.0); n];
        for (&k, &a) in self.bins.iter().zip(&amplitudes) {
            spectrum[k] = a * (0.5 * n as f64);
            spectrum[n - k] = spectrum[k].conj();
        }
        FftPlanner::new().plan_fft_inverse(n).process(&mut spectrum);
        ContactForce {
            sample_rate_hz: self.sample_rate_hz,
            samples: spectrum.iter().map(|z| z.re / n as f64).collect(),
            bins: self.bins.clone(),
            frequencies_hz: self.frequencies_hz.clone(),
            amplitudes,
            roughness_rms: self.roughness_rms.clone(),
        }
    }
}

/// Builds the force for the base wheel `section` of `material` (the seed `config.seed`).
pub fn contact_force(
    config: &ContactForceConfig,
    section: &WheelSection,
    material: &Material,
) -> Result<ContactForce, ContactForceError> {
    Ok(contact_force_lines(config, section, material)?.realise(config.seed))
}

/// Every realisation of `config` (seeds `seed` to `seed + realisations - 1`) for the base
/// wheel `section`.
pub fn contact_forces(
    config: &ContactForceConfig,
    section: &WheelSection,
    material: &Material,
) -> Result<Vec<ContactForce>, ContactForceError> {
    Ok(contact_force_lines(config, section, material)?.realisations(config))
}

/// The lines of the force for the base wheel `section` of `material`.
pub fn contact_force_lines(
    config: &ContactForceConfig,
    section: &WheelSection,
    material: &Material,
) -> Result<ContactForceLines, ContactForceError> {
    config.validate().map_err(ContactForceError::Option)?;
    let t = config.duration_s;
    let bins = config.lines();
    let frequencies: Vec<f64> = bins.iter().map(|&k| k as f64 / t).collect();
    let track = track_table(&config.track, &frequencies).map_err(ContactForceError::Track)?;
    let modes = WheelModel::new(section, material, &config.wheel_modal)
        .and_then(|model| model.solve())
        .map_err(ContactForceError::Modal)?
        .modes;
    let rolling = &config.rolling;
    let contact = ContactReceptance::of_wheel(
        rolling,
        section.wheel_radius,
        config.track.rail.head_transverse_radius,
        material.youngs_modulus,
        material.poisson_ratio,
    );
    let speed = rolling.speed_kmh / 3.6;
    let rail = config
        .rail_roughness
        .clone()
        .unwrap_or_else(RoughnessSpectrum::iso3095_rail_limit);
    let level = |band: i32| -> f64 {
        let rail = 10f64.powf(rail.level(band) / 10.0);
        let wheel = config
            .wheel_roughness
            .as_ref()
            .map_or(0.0, |w| 10f64.powf(w.level(band) / 10.0));
        10.0 * (rail + wheel).log10()
    };
    let mean_squares = spread_over_lines(level, speed, &frequencies, 1.0 / t);
    let roughness_rms = frequencies
        .iter()
        .zip(&mean_squares)
        .map(|(&f, &mean_square)| {
            let wavenumber = TAU * f / speed;
            let filter = match rolling.contact_filter {
                ContactFilter::Simplified => contact_filter(wavenumber, contact.a),
                ContactFilter::Remington { beta } => remington_filter(wavenumber, contact.a, beta),
                ContactFilter::None => 1.0,
            };
            (mean_square * filter).sqrt()
        })
        .collect();
    let uncoupled = ContactForceLines {
        sample_rate_hz: config.sample_rate_hz,
        samples: config.samples(),
        bins,
        frequencies_hz: frequencies,
        unphased: Vec::new(),
        roughness_rms,
        rail: track.receptance.clone(),
        contact,
    };
    Ok(uncoupled.coupled_to(|omega| wheel_point_receptance(&modes, omega)))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::perforated::base::{BaseWeb, BaseWheel};
    use crate::track::TrackModel;

    /// A quick force: Timoshenko track, 4 kHz, 0.25 s, coarse wheel.
    pub(crate) fn quick_config() -> ContactForceConfig {
        ContactForceConfig {
            track: TrackConfig {
                model: TrackModel::Timoshenko,
                ..TrackConfig::default()
            },
            sample_rate_hz: 16384.0,
            duration_s: 0.25,
            highest_hz: 4000.0,
            wheel_modal: ModalOptions {
                max_element_size: 0.02,
                modes: ModeSelection::Below {
                    frequency_hz: 5000.0,
                },
                ..ContactForceConfig::default().wheel_modal
            },
            ..ContactForceConfig::default()
        }
    }

    #[test]
    fn the_signal_holds_each_lines_energy_and_follows_the_seed() {
        let base = BaseWheel::template(BaseWeb::Straight).unwrap();
        let config = quick_config();
        let force = contact_force(&config, &base.section, &Material::steel()).unwrap();
        assert_eq!(force.samples.len(), 4096);
        assert_eq!(force.frequencies_hz[0], 48.0);
        // Parseval: the mean square of the samples is the sum of the lines' |A|^2 / 2.
        let lines: f64 = force.amplitudes.iter().map(|a| 0.5 * a.norm_sqr()).sum();
        assert!((force.rms().powi(2) / lines - 1.0).abs() < 1e-10);
        // The samples are the sum of the lines (direct summation at a few instants).
        for j in [0usize, 17, 1000, 4095] {
            let t = j as f64 / force.sample_rate_hz;
            let direct: f64 = force
                .frequencies_hz
                .iter()
                .zip(&force.amplitudes)
                .map(|(f, a)| (a * Complex64::from_polar(1.0, TAU * f * t)).re)
                .sum();
            assert!(
                (direct - force.samples[j]).abs() < 1e-9 * force.rms(),
                "{j}"
            );
        }
        // Same seed, same signal; another seed, other phases with the same line levels.
        let again = contact_force(&config, &base.section, &Material::steel()).unwrap();
        assert_eq!(again, force);
        let other = contact_force(
            &ContactForceConfig {
                seed: 7,
                ..config.clone()
            },
            &base.section,
            &Material::steel(),
        )
        .unwrap();
        assert_ne!(other.samples, force.samples);
        for (a, b) in other.amplitudes.iter().zip(&force.amplitudes) {
            assert!((a.norm() / b.norm() - 1.0).abs() < 1e-12);
        }
        // Realisations 0 and 1 of a study are the signals of seeds 6 and 7.
        let realised = contact_forces(
            &ContactForceConfig {
                seed: 6,
                realisations: 2,
                ..config.clone()
            },
            &base.section,
            &Material::steel(),
        )
        .unwrap();
        assert_eq!(realised.len(), 2);
        assert_eq!(realised[1], other);
        assert_ne!(realised[0].samples, other.samples);
        // Roughness +6 dB doubles every amplitude.
        let mut louder = RoughnessSpectrum::iso3095_rail_limit();
        for band in &mut louder.bands {
            band.1 += 20.0 * 2f64.log10();
        }
        let doubled = contact_force(
            &ContactForceConfig {
                rail_roughness: Some(louder),
                ..config.clone()
            },
            &base.section,
            &Material::steel(),
        )
        .unwrap();
        for (a, b) in doubled.samples.iter().zip(&force.samples) {
            assert!((a - 2.0 * b).abs() < 1e-9 * force.rms());
        }
    }

    #[test]
    fn options_out_of_range_name_their_field() {
        let bad = |config: ContactForceConfig| config.validate().unwrap_err().to_string();
        let d = ContactForceConfig::default;
        assert!(
            bad(ContactForceConfig {
                sample_rate_hz: 10000.0,
                ..d()
            })
            .contains("sample_rate_hz")
        );
        assert!(
            bad(ContactForceConfig {
                lowest_hz: 7000.0,
                ..d()
            })
            .contains("lowest_hz")
        );
        assert!(
            bad(ContactForceConfig {
                duration_s: 0.0,
                ..d()
            })
            .contains("duration_s")
        );
        let mut rolling = d().rolling;
        rolling.speed_kmh = -1.0;
        assert!(bad(ContactForceConfig { rolling, ..d() }).contains("rolling.speed_kmh"));
        assert!(
            bad(ContactForceConfig {
                realisations: 0,
                ..d()
            })
            .contains("realisations")
        );
        assert!(d().validate().is_ok());
    }
}

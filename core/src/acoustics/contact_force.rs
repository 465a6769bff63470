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

use crate::acoustics::roughness::{
    RoughnessSpectrum, contact_filter, remington_filter, spread_over_lines,
};
use crate::acoustics::wheel_noise::{
    ContactFilter, ContactReceptance, RollingConfig, unit_roughness_force, wheel_point_receptance,
};
use crate::fe::material::Material;
use crate::field::FieldError;
use crate::numerics::lanczos::SplitMix64;
use crate::track::table::{TrackError, TrackModel};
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
    /// Seed of the roughness phases (a study uses its run seed).
    pub seed: u64,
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

/// Builds the force for the base wheel `section` of `material`.
pub fn contact_force(
    config: &ContactForceConfig,
    section: &WheelSection,
    material: &Material,
) -> Result<ContactForce, ContactForceError> {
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
    let mut phases = SplitMix64(config.seed);
    let mut amplitudes = Vec::with_capacity(bins.len());
    let mut roughness_rms = Vec::with_capacity(bins.len());
    for (line, &f) in frequencies.iter().enumerate() {
        let omega = TAU * f;
        let filter = match rolling.contact_filter {
            ContactFilter::Simplified => contact_filter(omega / speed, contact.a),
            ContactFilter::Remington { beta } => remington_filter(omega / speed, contact.a, beta),
            ContactFilter::None => 1.0,
        };
        let rms = (mean_squares[line] * filter).sqrt();
        let hw = wheel_point_receptance(&modes, omega);
        let unit = unit_roughness_force(hw, &track.receptance[line], &contact, omega);
        let phase = TAU * (phases.next_unit() + 0.5);
        amplitudes.push(unit[0] * Complex64::from_polar(2f64.sqrt() * rms, phase));
        roughness_rms.push(rms);
    }
    let n = config.samples();
    let mut spectrum = vec![Complex64::new(0.0, 0.0); n];
    for (&k, &a) in bins.iter().zip(&amplitudes) {
        spectrum[k] = a * (0.5 * n as f64);
        spectrum[n - k] = spectrum[k].conj();
    }
    FftPlanner::new().plan_fft_inverse(n).process(&mut spectrum);
    Ok(ContactForce {
        sample_rate_hz: config.sample_rate_hz,
        samples: spectrum.iter().map(|z| z.re / n as f64).collect(),
        bins,
        frequencies_hz: frequencies,
        amplitudes,
        roughness_rms,
    })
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
        assert!(d().validate().is_ok());
    }
}

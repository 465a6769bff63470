//! The rail as a Timoshenko beam on a continuous pad-sleeper-ballast foundation (thesis
//! 2.4.1-2.4.2): equations of motion Eq. 2.23-2.24 with E~ = E (1 + i eta_r),
//! G~ = G (1 + i eta_r), foundation stiffness Eq. 2.25, free waves Eq. 2.26-2.28, the
//! transfer U/F of Eq. 2.29 with C1-C3 of Eq. 2.30-2.32, and the point receptance as the
//! sum of the residues of the two decaying waves, Eq. 2.33-2.35. The cross receptance is the
//! geometric mean of Eq. 2.36 scaled by X = 10^(L_X / 20), Eq. 2.37.
//!
//! The model holds while rho I omega^2 < G A kappa (2.4.2): beyond, C3 changes sign and the
//! beam theory breaks down; [`TimoshenkoTrack::check_frequency`] reports it.

use super::config::{BendingConfig, SupportConfig, TrackConfig};
use super::table::{RailReceptance, TrackTable};
use crate::field::FieldError;
use num_complex::Complex64;
use std::f64::consts::PI;

/// dB per neper: 20 log10(e).
const DB_PER_NEPER: f64 = 8.685_889_638_065_037;

/// A frequency beyond the Timoshenko beam's validity limit.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error(
    "{direction} Timoshenko beam is not valid at {frequency_hz:.1} Hz: its limit rho I omega^2 = G A kappa lies at {limit_hz:.1} Hz (thesis 2.4.2); use the deformable cross-section model or a lower maximum frequency"
)]
pub struct BeyondValidityLimit {
    pub direction: &'static str,
    pub frequency_hz: f64,
    pub limit_hz: f64,
}

/// One bending direction of the rail with its foundation.
#[derive(Clone, Debug, PartialEq)]
pub struct TimoshenkoBeam {
    /// E~ I [N m^2].
    pub bending_stiffness: Complex64,
    /// G~ A kappa [N].
    pub shear_stiffness: Complex64,
    /// rho A [kg/m].
    pub mass_per_length: f64,
    /// rho I [kg m].
    pub rotary_inertia: f64,
    /// k~'_p [N/m^2].
    pub pad_stiffness: Complex64,
    /// k~'_b [N/m^2].
    pub ballast_stiffness: Complex64,
    /// m'_s [kg/m].
    pub sleeper_mass: f64,
}

/// A free wave of the beam at one frequency: u ~ exp(s z), decaying for z > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wave {
    /// Propagation constant s = -i k (Re s < 0).
    pub propagation: Complex64,
    /// Decay rate -20 log10 |exp(s)| [dB/m].
    pub decay_db_per_m: f64,
}

impl TimoshenkoBeam {
    pub fn new(track: &TrackConfig, bending: &BendingConfig, support: &SupportConfig) -> Self {
        let rail = &track.rail;
        let damping = Complex64::new(1.0, rail.loss_factor);
        let second_moment = bending.bending_stiffness / rail.youngs_modulus;
        Self {
            bending_stiffness: damping * bending.bending_stiffness,
            shear_stiffness: damping
                * (track.shear_modulus() * track.rail_area() * bending.shear_coefficient),
            mass_per_length: rail.mass_per_length,
            rotary_inertia: rail.density * second_moment,
            pad_stiffness: Complex64::new(1.0, support.pad_loss_factor) * support.pad_stiffness,
            ballast_stiffness: Complex64::new(1.0, support.ballast_loss_factor)
                * support.ballast_stiffness,
            sleeper_mass: track.foundation.sleeper_mass_per_length,
        }
    }

    /// Combined foundation stiffness per unit length, Eq. 2.25.
    pub fn foundation_stiffness(&self, omega: f64) -> Complex64 {
        let ballast_and_sleeper = self.ballast_stiffness - self.sleeper_mass * omega * omega;
        self.pad_stiffness * ballast_and_sleeper / (self.pad_stiffness + ballast_and_sleeper)
    }

    /// C1, C2, C3 of Eq. 2.30-2.32.
    pub fn coefficients(&self, omega: f64) -> [Complex64; 3] {
        let w2 = omega * omega;
        let gak = self.shear_stiffness;
        let ei = self.bending_stiffness;
        let rho_i_w2 = self.rotary_inertia * w2;
        let support = self.foundation_stiffness(omega) - self.mass_per_length * w2;
        let c1 = (rho_i_w2 - gak) / ei;
        let c2 = rho_i_w2 / ei - support / gak;
        let c3 = (gak - rho_i_w2) / (gak * ei) * support;
        [c1, c2, c3]
    }

    /// The two waves decaying along +z (roots of s^4 + C2 s^2 + C3 = 0 with Re s < 0),
    /// the less decaying first.
    pub fn waves(&self, omega: f64) -> [Wave; 2] {
        let [_, c2, c3] = self.coefficients(omega);
        // Roots r = s^2 of r^2 + C2 r + C3 = 0, in the cancellation-free form.
        let root = (c2 * c2 - 4.0 * c3).sqrt();
        let root = if (c2.conj() * root).re >= 0.0 {
            root
        } else {
            -root
        };
        let q = -0.5 * (c2 + root);
        let squares = [q, c3 / q];
        let mut waves = squares.map(|r| {
            let s = -r.sqrt();
            Wave {
                propagation: s,
                decay_db_per_m: -DB_PER_NEPER * s.re,
            }
        });
        if waves[1].decay_db_per_m < waves[0].decay_db_per_m {
            waves.swap(0, 1);
        }
        waves
    }

    /// The two waves and their residues: the displacement under a unit force is
    /// u(z) = sum_j R_j exp(s_j |z|) (Eq. 2.34-2.35).
    pub fn residues(&self, omega: f64) -> [(Wave, Complex64); 2] {
        let [c1, c2, _] = self.coefficients(omega);
        self.waves(omega).map(|w| {
            let s = w.propagation;
            (
                w,
                -(s * s + c1) / (self.shear_stiffness * (4.0 * s * s * s + 2.0 * c2 * s)),
            )
        })
    }

    /// Direct point receptance at the load, Eq. 2.34-2.35 [m/N].
    pub fn point_receptance(&self, omega: f64) -> Complex64 {
        self.residues(omega).iter().map(|(_, r)| r).sum()
    }

    /// Sleeper displacement per unit rail displacement of the two-layer foundation:
    /// k~'_p / (k~'_p + k~'_b - m'_s w^2).
    pub fn sleeper_transmission(&self, omega: f64) -> Complex64 {
        self.pad_stiffness
            / (self.pad_stiffness + self.ballast_stiffness - self.sleeper_mass * omega * omega)
    }

    /// The transfer U/F of Eq. 2.29 at real wavenumber k (s = -i k): the integrand of the
    /// wavenumber integral Eq. 2.33, H = (1 / 2 pi) int U/F dk.
    pub fn wavenumber_response(&self, omega: f64, wavenumber: f64) -> Complex64 {
        let [c1, c2, c3] = self.coefficients(omega);
        let k2 = wavenumber * wavenumber;
        -(c1 - k2) / (self.shear_stiffness * (k2 * k2 - c2 * k2 + c3))
    }

    /// Angular frequency of the validity limit rho I omega^2 = G A kappa [rad/s].
    pub fn validity_limit(&self) -> f64 {
        (self.shear_stiffness.re / self.rotary_inertia).sqrt()
    }
}

/// The Timoshenko track: vertical and lateral beams and the cross-receptance factor.
#[derive(Clone, Debug, PartialEq)]
pub struct TimoshenkoTrack {
    pub vertical: TimoshenkoBeam,
    pub lateral: TimoshenkoBeam,
    /// X of Eq. 2.36-2.37.
    pub cross_factor: f64,
}

impl TimoshenkoTrack {
    pub fn new(config: &TrackConfig) -> Result<Self, FieldError> {
        config.validate()?;
        Ok(Self {
            vertical: TimoshenkoBeam::new(
                config,
                &config.rail.vertical,
                &config.foundation.vertical,
            ),
            lateral: TimoshenkoBeam::new(config, &config.rail.lateral, &config.foundation.lateral),
            cross_factor: 10f64.powf(config.cross_receptance_level_db / 20.0),
        })
    }

    /// Receptances at `frequency_hz`.
    pub fn receptance(&self, frequency_hz: f64) -> RailReceptance {
        let omega = 2.0 * PI * frequency_hz;
        let vertical = self.vertical.point_receptance(omega);
        let lateral = self.lateral.point_receptance(omega);
        RailReceptance {
            vertical,
            lateral,
            cross: self.cross_factor * (vertical * lateral).sqrt(),
        }
    }

    /// Receptances and decay rates (the least decaying wave of each direction) on a
    /// frequency grid. Fails if the grid reaches past the validity limit.
    pub fn tabulate(&self, frequencies_hz: &[f64]) -> Result<TrackTable, BeyondValidityLimit> {
        let max = frequencies_hz.iter().copied().fold(0.0, f64::max);
        self.check_frequency(max)?;
        let mut table = TrackTable {
            frequencies_hz: frequencies_hz.to_vec(),
            receptance: Vec::with_capacity(frequencies_hz.len()),
            decay_db_per_m: Vec::with_capacity(frequencies_hz.len()),
        };
        for &f in frequencies_hz {
            let omega = 2.0 * PI * f;
            table.receptance.push(self.receptance(f));
            let least = |waves: [Wave; 2]| waves[0].decay_db_per_m.min(waves[1].decay_db_per_m);
            table.decay_db_per_m.push([
                least(self.vertical.waves(omega)),
                least(self.lateral.waves(omega)),
            ]);
        }
        Ok(table)
    }

    /// Fails when a frequency up to `max_hz` is past either beam's validity limit.
    pub fn check_frequency(&self, max_hz: f64) -> Result<(), BeyondValidityLimit> {
        for (direction, beam) in [("vertical", &self.vertical), ("lateral", &self.lateral)] {
            let limit_hz = beam.validity_limit() / (2.0 * PI);
            if max_hz >= limit_hz {
                return Err(BeyondValidityLimit {
                    direction,
                    frequency_hz: max_hz,
                    limit_hz,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::quadrature::integrate_half_line;

    fn db(x: Complex64) -> f64 {
        20.0 * x.norm().log10()
    }

    fn track() -> TimoshenkoTrack {
        TimoshenkoTrack::new(&TrackConfig::default()).unwrap()
    }

    #[test]
    fn residues_match_the_numerical_wavenumber_integral() {
        // Eq. 2.33 integrated directly along the real wavenumber axis; the integrand is
        // even in k, so H = (1 / pi) int_0^inf U/F dk.
        let t = track();
        for beam in [&t.vertical, &t.lateral] {
            for f in [50.0, 120.0, 300.0, 700.0, 1000.0, 2500.0, 4000.0, 5000.0] {
                let omega = 2.0 * PI * f;
                let residues = beam.point_receptance(omega);
                let scale = beam.waves(omega)[0].propagation.norm();
                let (integral, _) = integrate_half_line(
                    |k| beam.wavenumber_response(omega, k),
                    scale,
                    1e-10,
                    20_000,
                );
                let numerical = integral / PI;
                let level = (db(residues) - db(numerical)).abs();
                let phase = (residues / numerical).arg().abs();
                assert!(level < 0.01, "{f} Hz: {level} dB");
                assert!(phase < 1e-3, "{f} Hz: {phase} rad");
            }
        }
    }

    #[test]
    fn static_limit_matches_the_closed_form() {
        // At omega -> 0, U/F = (1/GAk) (k^2 + GAk/EI) / (k^4 + a k^2 + b) with a = K/GAk,
        // b = K/EI, and int dk/(k^4 + a k^2 + b) = pi / (sqrt(b) sqrt(a + 2 sqrt(b))),
        // int k^2 dk/(...) = pi / sqrt(a + 2 sqrt(b)): undamped, real closed form.
        let mut config = TrackConfig::default();
        config.rail.loss_factor = 1e-9;
        config.foundation.vertical.pad_loss_factor = 0.0;
        config.foundation.vertical.ballast_loss_factor = 0.0;
        let beam = TimoshenkoTrack::new(&config).unwrap().vertical;
        let ei = beam.bending_stiffness.re;
        let gak = beam.shear_stiffness.re;
        let kp = beam.pad_stiffness.re;
        let kb = beam.ballast_stiffness.re;
        let stiffness = kp * kb / (kp + kb);
        let (a, b) = (stiffness / gak, stiffness / ei);
        let root = (a + 2.0 * b.sqrt()).sqrt();
        let closed = 1.0 / (2.0 * gak * root) + 1.0 / (2.0 * ei * b.sqrt() * root);
        let h = beam.point_receptance(1e-3);
        assert!((h.re / closed - 1.0).abs() < 1e-7, "{} vs {closed}", h.re);
        assert!(h.im.abs() < 1e-7 * closed);
        // Shear flexibility (kappa = 0.4) adds about 8 % to the Euler-Bernoulli value
        // 1/(8 EI beta^3) for this rail and foundation.
        let beta = (stiffness / (4.0 * ei)).powf(0.25);
        let euler_bernoulli = 1.0 / (8.0 * ei * beta.powi(3));
        let ratio = closed / euler_bernoulli;
        assert!((1.05..1.10).contains(&ratio), "{ratio}");
    }

    #[test]
    fn euler_bernoulli_limit_matches_its_closed_form() {
        // With G A kappa -> inf and rho I -> 0 the beam is Euler-Bernoulli:
        // H = 1 / (8 E~I beta^3), beta^4 = (K~ - rho A omega^2) / (4 E~I), principal root.
        let mut beam = track().vertical;
        beam.shear_stiffness *= 1e9;
        beam.rotary_inertia = 0.0;
        for f in [10.0, 100.0, 400.0, 1000.0, 3000.0] {
            let omega = 2.0 * PI * f;
            let dynamic = beam.foundation_stiffness(omega) - beam.mass_per_length * omega * omega;
            let beta = (dynamic / (4.0 * beam.bending_stiffness)).powf(0.25);
            let closed = 1.0 / (8.0 * beam.bending_stiffness * beta * beta * beta);
            let h = beam.point_receptance(omega);
            assert!((h / closed - 1.0).norm() < 1e-6, "{f} Hz: {h} vs {closed}");
        }
    }

    #[test]
    fn waves_decay_and_the_validity_limit_is_where_the_thesis_puts_it() {
        let t = track();
        for f in [100.0, 1000.0, 4000.0] {
            for w in t.vertical.waves(2.0 * PI * f) {
                assert!(w.propagation.re < 0.0 && w.decay_db_per_m > 0.0);
            }
        }
        // rho I omega^2 = G A kappa near 5.5 kHz for the vertical UIC54 beam.
        let limit = t.vertical.validity_limit() / (2.0 * PI);
        assert!((5400.0..5700.0).contains(&limit), "{limit}");
        assert!(t.check_frequency(5000.0).is_ok());
        let err = t.check_frequency(6000.0).unwrap_err();
        assert_eq!(err.direction, "vertical");
        assert!(t.tabulate(&[100.0, 6000.0]).is_err());
        let table = t.tabulate(&[100.0, 200.0]).unwrap();
        assert_eq!(table.receptance[1], t.receptance(200.0));
    }

    #[test]
    fn decay_rates_lie_above_the_iso_3095_lower_limits() {
        // Plausibility: ISO 3095:2013 Fig. 3 gives the lowest decay rates a test track may
        // have; the thesis's track is an ordinary ballasted track and should exceed them.
        let t = track();
        let limits = include_str!("../../data/track_decay_iso3095_limit.csv");
        for line in limits.lines().filter(|l| !l.starts_with('#')).skip(1) {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            let omega = 2.0 * PI * v[0];
            let vertical = t.vertical.waves(omega)[0].decay_db_per_m;
            let lateral = t.lateral.waves(omega)[0].decay_db_per_m;
            assert!(
                vertical >= v[1],
                "{} Hz vertical {vertical} < {}",
                v[0],
                v[1]
            );
            assert!(lateral >= v[2], "{} Hz lateral {lateral} < {}", v[0], v[2]);
        }
    }

    #[test]
    fn cross_receptance_is_15_db_below_the_geometric_mean() {
        let t = track();
        let r = t.receptance(800.0);
        let mean = (r.vertical * r.lateral).sqrt();
        assert!((db(r.cross) - db(mean) + 15.0).abs() < 1e-9);
    }
}

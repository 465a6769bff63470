//! Wheel rolling noise on the config's track (thesis 2.3.3, 2.5.2, 2.6.1, 3.7.1): the
//! contact receptances (Eq. 2.83, 2.87-2.88, Kalker's C22 of Table 2.3), the coupled
//! wheel/rail/contact response to a unit vertical roughness per frequency line (Eq.
//! 2.7-2.13), the modal ring and tyre velocities, the radiation efficiencies of Eq.
//! 2.95-2.102, the surfaces of Eq. 2.93-2.94 and 2.103-2.104, the sound power of Eq. 2.92
//! in one-third-octave bands, the A-weighted levels and L_A,W of Eq. 3.20-3.21, and each
//! mode's share of the energy (as the thesis's Tables 4.4 and 4.6).
//!
//! Directions: vertical = the wheel's radial direction at the contact (downwards), lateral
//! = the wheel's axial direction (towards the field side); the rail's vertical, lateral
//! and cross receptances are taken in the same directions. The roughness acts vertically
//! only. The rail's sound power (2.6.2) is not computed here.

use super::track_noise::TrackRadiation;
use crate::acoustics::bands::{
    a_weighted, a_weighting, band_centre, band_of, check_band_range, energy_sum, power_levels,
};
use crate::acoustics::roughness::{
    RoughnessSpectrum, contact_filter, line_mean_squares, remington_filter,
};
use crate::contact::{ContactRadii, HertzContact};
use crate::fe::material::Material;
use crate::field::FieldError;
use crate::track::TrackTable;
use crate::track::table::RailReceptance;
use crate::wheel::modal::Mode;
use crate::wheel::section::WheelSection;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::Arc;

/// The contact filter to apply.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ContactFilter {
    /// Eq. 2.90 (the thesis's choice).
    Simplified,
    /// Remington's integral, Eq. 2.89, with correlation parameter beta.
    Remington { beta: f64 },
    /// No filter.
    None,
}

/// Operating conditions and air.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RollingConfig {
    /// Train speed [km/h] (thesis: 80).
    pub speed_kmh: f64,
    /// Static wheel load on the rail [N] for the Hertz contact (P = 60 kN).
    pub wheel_load: f64,
    /// Transverse radius of the wheel tread [m] (infinite: a conical tread).
    pub wheel_transverse_radius: f64,
    pub contact_filter: ContactFilter,
    /// Air density [kg/m^3] and speed of sound [m/s].
    pub air_density: f64,
    pub sound_speed: f64,
    /// First and last one-third-octave band of L_A,W (17: 50 Hz to 36: 4 kHz, the last full
    /// band of the 50-5000 Hz grid, as in 4.2).
    pub first_band: i32,
    pub last_band: i32,
}

impl Default for RollingConfig {
    fn default() -> Self {
        Self {
            speed_kmh: 80.0,
            wheel_load: 60e3,
            wheel_transverse_radius: f64::INFINITY,
            contact_filter: ContactFilter::Simplified,
            air_density: 1.21,
            sound_speed: 343.0,
            first_band: 17,
            last_band: 36,
        }
    }
}

impl RollingConfig {
    /// Checks ranges; errors name the field within the `rolling` table.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (field, value) in [
            ("speed_kmh", self.speed_kmh),
            ("wheel_load", self.wheel_load),
            ("air_density", self.air_density),
            ("sound_speed", self.sound_speed),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(FieldError::new(
                    field,
                    format!("must be finite and > 0, got {value}"),
                ));
            }
        }
        if self.wheel_transverse_radius.is_nan() || self.wheel_transverse_radius <= 0.0 {
            return Err(FieldError::new(
                "wheel_transverse_radius",
                format!(
                    "must be > 0 (inf for a conical tread), got {}",
                    self.wheel_transverse_radius
                ),
            ));
        }
        if let ContactFilter::Remington { beta } = self.contact_filter
            && !(beta.is_finite() && beta > 0.0)
        {
            return Err(FieldError::new(
                "contact_filter.remington.beta",
                format!("must be > 0, got {beta}"),
            ));
        }
        check_band_range(self.first_band, self.last_band)?;
        Ok(())
    }
}

/// Kalker's non-dimensional creep coefficient C22 from the thesis's Table 2.3 (Kalker, as
/// tabulated there), interpolated linearly in g and in Poisson's ratio (columns 0, 1/4, 1/2).
/// `a` is the semi-axis in the rolling direction, `b` the lateral one.
// The table holds 3.14 as a creep coefficient, not as pi.
#[allow(clippy::approx_constant)]
pub fn creep_c22(a: f64, b: f64, poisson_ratio: f64) -> f64 {
    // (g, [nu = 0, 1/4, 1/2]); b > a uses g = a / b, a > b uses g = b / a.
    const A_OVER_B: [(f64, [f64; 3]); 9] = [
        (0.1, [2.51, 2.52, 2.53]),
        (0.2, [2.59, 2.63, 2.66]),
        (0.3, [2.68, 2.75, 2.81]),
        (0.4, [2.78, 2.88, 2.98]),
        (0.5, [2.88, 3.01, 3.14]),
        (0.6, [2.98, 3.14, 3.31]),
        (0.7, [3.09, 3.28, 3.48]),
        (0.8, [3.19, 3.41, 3.65]),
        (0.9, [3.29, 3.54, 3.82]),
    ];
    // The last row is printed with g = 0.3 in the thesis; it is g = 0.1 (Kalker's table,
    // `core/data/kalker_coefficients_nu025.csv`: 12.8 at nu = 0.25).
    const B_OVER_A: [(f64, [f64; 3]); 10] = [
        (0.1, [10.7, 12.8, 16.0]),
        (0.2, [6.96, 8.14, 9.79]),
        (0.3, [5.57, 6.40, 7.51]),
        (0.4, [4.84, 5.48, 6.31]),
        (0.5, [4.37, 4.90, 5.56]),
        (0.6, [4.06, 4.50, 5.04]),
        (0.7, [3.82, 4.21, 4.67]),
        (0.8, [3.65, 3.99, 4.39]),
        (0.9, [3.51, 3.81, 4.16]),
        (1.0, [3.40, 3.67, 3.98]),
    ];
    let in_nu = |row: &[f64; 3]| {
        let nu = poisson_ratio.clamp(0.0, 0.5);
        if nu <= 0.25 {
            row[0] + (row[1] - row[0]) * nu / 0.25
        } else {
            row[1] + (row[2] - row[1]) * (nu - 0.25) / 0.25
        }
    };
    let in_g = |table: &[(f64, [f64; 3])], g: f64| {
        let g = g.clamp(table[0].0, table[table.len() - 1].0);
        let k = table
            .windows(2)
            .position(|w| g <= w[1].0)
            .unwrap_or(table.len() - 2);
        let (g0, r0) = table[k];
        let (g1, r1) = table[k + 1];
        let (c0, c1) = (in_nu(&r0), in_nu(&r1));
        c0 + (c1 - c0) * (g - g0) / (g1 - g0)
    };
    if a <= b {
        // g = a / b up to 0.9 in part (a); between 0.9 and 1 join part (b)'s g = 1.
        let g = a / b;
        if g <= 0.9 {
            in_g(&A_OVER_B, g)
        } else {
            let c09 = in_g(&A_OVER_B, 0.9);
            let c1 = in_nu(&B_OVER_A[9].1);
            c09 + (c1 - c09) * (g - 0.9) / 0.1
        }
    } else {
        in_g(&B_OVER_A, b / a)
    }
}

/// Contact receptances of a Hertz contact: vertical 1 / K_H (Eq. 2.83) and the lateral
/// stiffness K_L of Eq. 2.88 with the creep term of Eq. 2.87.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactReceptance {
    pub hertz: HertzContact,
    /// Semi-axes in the rolling (a) and lateral (b) directions [m].
    pub a: f64,
    pub b: f64,
    pub lateral_stiffness: f64,
    pub c22: f64,
    shear_modulus: f64,
    speed: f64,
}

impl ContactReceptance {
    pub fn new(hertz: HertzContact, youngs_modulus: f64, poisson_ratio: f64, speed: f64) -> Self {
        let (a, b) = if hertz.major_in_rolling_direction {
            (hertz.major_semi_axis, hertz.minor_semi_axis)
        } else {
            (hertz.minor_semi_axis, hertz.major_semi_axis)
        };
        let nu = poisson_ratio;
        // Eq. 2.88 as printed in the thesis.
        let lateral_stiffness =
            hertz.stiffness / (1.0 + nu / (1.0 - nu) * (0.25 + (a / b).atan() / PI).cbrt());
        Self {
            hertz,
            a,
            b,
            lateral_stiffness,
            c22: creep_c22(a, b, nu),
            shear_modulus: youngs_modulus / (2.0 * (1.0 + nu)),
            speed,
        }
    }

    /// Vertical contact receptance [m/N].
    pub fn vertical(&self) -> Complex64 {
        Complex64::new(1.0 / self.hertz.stiffness, 0.0)
    }

    /// Lateral contact receptance at angular frequency `omega` (Eq. 2.87).
    pub fn lateral(&self, omega: f64) -> Complex64 {
        Complex64::new(
            1.0 / self.lateral_stiffness,
            -self.speed / (self.shear_modulus * self.a * self.b * self.c22 * omega),
        )
    }
}

impl ContactReceptance {
    /// The contact of a wheel of rolling radius `wheel_radius` on a rail head of
    /// transverse radius `rail_transverse_radius` under `config`'s load and speed.
    pub fn of_wheel(
        config: &RollingConfig,
        wheel_radius: f64,
        rail_transverse_radius: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
    ) -> Self {
        let radii = ContactRadii {
            wheel_rolling: wheel_radius,
            wheel_transverse: config.wheel_transverse_radius,
            rail_longitudinal: f64::INFINITY,
            rail_transverse: rail_transverse_radius,
        };
        let hertz = HertzContact::new(&radii, youngs_modulus, poisson_ratio, config.wheel_load);
        Self::new(hertz, youngs_modulus, poisson_ratio, config.speed_kmh / 3.6)
    }
}

/// One mode's term of a wheel point receptance (Eq. 2.6): its natural frequency [rad/s],
/// damping ratio and the products `psi_j psi_k` of its unit-modal-mass amplitudes at the
/// contact (j, k: 0 radial, 1 axial).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReceptanceTerm {
    pub omega: f64,
    pub damping_ratio: f64,
    pub products: [[f64; 2]; 2],
}

/// The vertical (radial) and lateral (axial) point receptance at `omega` of a sum of modal
/// terms (Eq. 2.6).
pub fn modal_receptance(
    terms: impl IntoIterator<Item = ReceptanceTerm>,
    omega: f64,
) -> [[Complex64; 2]; 2] {
    let mut hw = [[Complex64::new(0.0, 0.0); 2]; 2];
    for term in terms {
        let wm = term.omega;
        let factor = Complex64::new(
            wm * wm - omega * omega,
            2.0 * term.damping_ratio * wm * omega,
        )
        .inv();
        for (row, products) in hw.iter_mut().zip(&term.products) {
            for (h, product) in row.iter_mut().zip(products) {
                *h += factor * product;
            }
        }
    }
    hw
}

/// The vertical (radial) and lateral (axial) wheel point receptance at `omega` of modes
/// with unit modal mass (Eq. 2.6).
pub fn wheel_point_receptance(modes: &[Mode], omega: f64) -> [[Complex64; 2]; 2] {
    let terms = modes.iter().map(|m| {
        let psi = [m.contact.radial, m.contact.axial];
        ReceptanceTerm {
            omega: 2.0 * PI * m.frequency_hz,
            damping_ratio: m.damping_ratio,
            products: [
                [psi[0] * psi[0], psi[0] * psi[1]],
                [psi[1] * psi[0], psi[1] * psi[1]],
            ],
        }
    });
    modal_receptance(terms, omega)
}

/// The vertical and lateral contact forces per unit vertical roughness, `F = H_sys^-1 (r,
/// 0)` (Eq. 2.11-2.12), for the wheel point receptance `hw`, the rail's and the contact's.
pub fn unit_roughness_force(
    hw: [[Complex64; 2]; 2],
    rail: &RailReceptance,
    contact: &ContactReceptance,
    omega: f64,
) -> [Complex64; 2] {
    let hsys = [
        [
            hw[0][0] + rail.vertical + contact.vertical(),
            hw[0][1] + rail.cross,
        ],
        [
            hw[1][0] + rail.cross,
            hw[1][1] + rail.lateral + contact.lateral(omega),
        ],
    ];
    let det = hsys[0][0] * hsys[1][1] - hsys[0][1] * hsys[1][0];
    [hsys[1][1] / det, -hsys[1][0] / det]
}

/// Axial radiation efficiency of a mode with `n` nodal diameters (Eq. 2.95-2.97).
pub fn axial_efficiency(n: u32, f: f64, wheel_radius: f64, sound_speed: f64) -> f64 {
    let nf = f64::from(n);
    let l = 1.90 + 1.015 * nf - 0.0189 * nf * nf;
    let f1 = sound_speed * l / (2.0 * PI * wheel_radius);
    1.0 / (1.0 + (f1 / f).powf(2.0 * nf + 4.0))
}

/// Radial radiation efficiency (Eq. 2.98-2.102) with the tyre's outer and inner areas.
pub fn radial_efficiency(n: u32, f: f64, wheel_radius: f64, outer: f64, inner: f64) -> f64 {
    let nf = f64::from(n);
    let scale = (wheel_radius / 0.42).sqrt();
    let f1 = 120.0 * nf / scale;
    let f2 = 800.0 / scale;
    let f3 = (280.0 + 150.0 * nf) / scale;
    let gamma = if f < f3 {
        ((outer - inner) / (outer + inner)).max(0.0).sqrt()
    } else {
        1.0
    };
    let high_pass = 1.0 / (1.0 + (f2 / f).powi(2));
    if n == 0 {
        gamma * high_pass
    } else {
        gamma / (1.0 + (f1 / f).powf(2.0 * nf)) * high_pass
    }
}

/// Per-candidate inputs that do not depend on the candidate: the track table on the
/// analysis grid, the roughness lines and the bands.
#[derive(Clone, Debug)]
pub struct RollingSetup {
    pub config: RollingConfig,
    pub track: Arc<TrackTable>,
    /// Rail and sleeper radiation per unit contact force, on the same lines.
    pub radiation: Arc<TrackRadiation>,
    /// Rail head transverse radius [m].
    pub rail_transverse_radius: f64,
    /// Mean-square combined roughness per 1 Hz line [m^2], unfiltered.
    pub roughness: Vec<f64>,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
}

impl RollingSetup {
    pub fn new(
        config: RollingConfig,
        track: Arc<TrackTable>,
        radiation: Arc<TrackRadiation>,
        rail_transverse_radius: f64,
        wheel_roughness: &RoughnessSpectrum,
        rail_roughness: &RoughnessSpectrum,
        material: &Material,
    ) -> Self {
        let speed = config.speed_kmh / 3.6;
        let roughness = line_mean_squares(
            wheel_roughness,
            rail_roughness,
            speed,
            &track.frequencies_hz,
        );
        Self {
            config,
            track,
            radiation,
            rail_transverse_radius,
            roughness,
            youngs_modulus: material.youngs_modulus,
            poisson_ratio: material.poisson_ratio,
        }
    }
}

/// Sound power of the wheel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WheelNoise {
    /// Band numbers and their A-weighted sound power levels [dB(A) re 1 pW].
    pub bands: Vec<i32>,
    pub swl_a: Vec<f64>,
    /// Unweighted band levels [dB re 1 pW].
    pub swl: Vec<f64>,
    /// L_A,W (Eq. 3.21) [dB(A)].
    pub law: f64,
    /// A-weighted band levels of the rail and the sleeper [dB(A) re 1 pW] (2.6.2).
    pub rail_swl_a: Vec<f64>,
    pub sleeper_swl_a: Vec<f64>,
    /// L_A,R, L_A,Sl and the total L_A,T of wheel, rail and sleeper [dB(A)].
    pub lar: f64,
    pub lasl: f64,
    pub lat: f64,
    /// A-weighted energy share of each mode [0, 1], in the order of the modes given.
    pub mode_shares: Vec<f64>,
    /// Vertical contact force per line [N rms], on the analysis grid.
    pub contact_force_vertical: Vec<f64>,
    pub contact_force_lateral: Vec<f64>,
    /// Contact data.
    pub contact_stiffness: f64,
    pub lateral_contact_stiffness: f64,
    pub rolling_semi_axis: f64,
    pub lateral_semi_axis: f64,
}

/// The wheel's rolling noise for its modes (3.6) on `setup`'s track and roughness.
pub fn wheel_noise(setup: &RollingSetup, section: &WheelSection, modes: &[Mode]) -> WheelNoise {
    let c = &setup.config;
    let speed = c.speed_kmh / 3.6;
    let contact = ContactReceptance::of_wheel(
        c,
        section.wheel_radius,
        setup.rail_transverse_radius,
        setup.youngs_modulus,
        setup.poisson_ratio,
    );
    // Surfaces (Eq. 2.93, 2.103, 2.104).
    let r = &section.ring_radii;
    let ring_areas: Vec<f64> = (0..6)
        .map(|j| 2.0 * PI * (r[j + 1] * r[j + 1] - r[j] * r[j]))
        .collect();
    let outer = 2.0 * PI * section.wheel_radius * section.tyre_width;
    let inner = 2.0 * PI * section.inner_tyre_radius * (section.tyre_width - section.web_width);
    let radial_area = outer + inner;
    let first_band = c.first_band;
    let band_count = (c.last_band - c.first_band + 1) as usize;
    let mut band_power = vec![0.0; band_count];
    let mut rail_power = vec![0.0; band_count];
    let mut sleeper_power = vec![0.0; band_count];
    let mut mode_energy = vec![0.0; modes.len()];
    let frequencies = &setup.track.frequencies_hz;
    let mut force_v = Vec::with_capacity(frequencies.len());
    let mut force_l = Vec::with_capacity(frequencies.len());
    let rho_c = c.air_density * c.sound_speed;
    for (line, &f) in frequencies.iter().enumerate() {
        let omega = 2.0 * PI * f;
        // Wheel point receptance, vertical (radial) and lateral (axial) block, with each
        // mode's modal factor 1 / (omega_m^2 - omega^2 + 2 i xi omega_m omega).
        let factors: Vec<Complex64> = modes
            .iter()
            .map(|m| {
                let wm = 2.0 * PI * m.frequency_hz;
                Complex64::new(wm * wm - omega * omega, 2.0 * m.damping_ratio * wm * omega).inv()
            })
            .collect();
        let hw = wheel_point_receptance(modes, omega);
        let unit_force = unit_roughness_force(hw, &setup.track.receptance[line], &contact, omega);
        let k = omega / speed;
        let filter = match c.contact_filter {
            ContactFilter::Simplified => contact_filter(k, contact.a),
            ContactFilter::Remington { beta } => remington_filter(k, contact.a, beta),
            ContactFilter::None => 1.0,
        };
        let roughness = setup.roughness[line] * filter;
        force_v.push(unit_force[0].norm() * roughness.sqrt());
        force_l.push(unit_force[1].norm() * roughness.sqrt());
        let band = band_of(f);
        if (first_band..=c.last_band).contains(&band) {
            let (rail, sleeper) = setup.radiation.powers(line, unit_force);
            rail_power[(band - first_band) as usize] += rail * roughness;
            sleeper_power[(band - first_band) as usize] += sleeper * roughness;
        }
        let weight = 10f64.powf(a_weighting(band_centre(band)) / 10.0);
        for (index, (m, factor)) in modes.iter().zip(&factors).enumerate() {
            // Modal amplitude per unit roughness, then velocities (Eq. 2.91, 2.13).
            let q = factor * (m.contact.radial * unit_force[0] + m.contact.axial * unit_force[1]);
            let velocity2 = (omega * q.norm()).powi(2) * roughness;
            // Space average of cos^2(n theta) around the ring.
            let spatial = if m.nodal_diameters == 0 { 1.0 } else { 0.5 };
            let sa = axial_efficiency(m.nodal_diameters, f, section.wheel_radius, c.sound_speed);
            let sr = radial_efficiency(m.nodal_diameters, f, section.wheel_radius, outer, inner);
            let axial: f64 = ring_areas
                .iter()
                .zip(m.rings)
                .map(|(s, psi)| s * psi * psi)
                .sum();
            let power = rho_c
                * spatial
                * velocity2
                * (sa * axial + sr * radial_area * m.contact.radial * m.contact.radial);
            if (first_band..=c.last_band).contains(&band) {
                band_power[(band - first_band) as usize] += power;
                mode_energy[index] += power * weight;
            }
        }
    }
    let bands: Vec<i32> = (c.first_band..=c.last_band).collect();
    let swl = power_levels(&band_power);
    let swl_a = a_weighted(&bands, &swl);
    let rail_swl_a = a_weighted(&bands, &power_levels(&rail_power));
    let sleeper_swl_a = a_weighted(&bands, &power_levels(&sleeper_power));
    let law = energy_sum(&swl_a);
    let lar = energy_sum(&rail_swl_a);
    let lasl = energy_sum(&sleeper_swl_a);
    let lat = energy_sum(&[law, lar, lasl]);
    let total: f64 = mode_energy.iter().sum();
    WheelNoise {
        bands,
        swl_a,
        swl,
        law,
        rail_swl_a,
        sleeper_swl_a,
        lar,
        lasl,
        lat,
        mode_shares: mode_energy.iter().map(|e| e / total).collect(),
        contact_force_vertical: force_v,
        contact_force_lateral: force_l,
        contact_stiffness: contact.hertz.stiffness,
        lateral_contact_stiffness: contact.lateral_stiffness,
        rolling_semi_axis: contact.a,
        lateral_semi_axis: contact.b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acoustics::track_noise::{Air, track_radiation};
    use crate::fe::material::Material;
    use crate::track::{TimoshenkoTrack, TrackConfig};
    use crate::wheel::modal::{ModalOptions, WheelModel};
    use crate::wheel::section::{WheelGenes, WheelTemplate};

    #[test]
    #[allow(clippy::approx_constant)]
    fn creep_coefficient_reproduces_table_2_3_and_kalker() {
        // Table 2.3 entries at the tabulated nodes.
        assert!((creep_c22(0.3, 1.0, 0.0) - 2.68).abs() < 1e-12);
        assert!((creep_c22(0.5, 1.0, 0.5) - 3.14).abs() < 1e-12);
        assert!((creep_c22(1.0, 0.2, 0.25) - 8.14).abs() < 1e-12);
        // Kalker's table for nu = 0.25 (an independent transcription).
        let table = include_str!("../../data/kalker_coefficients_nu025.csv");
        for line in table
            .lines()
            .filter(|l| l.starts_with("a_over_b") || l.starts_with("b_over_a"))
        {
            let f: Vec<&str> = line.split(',').collect();
            let g: f64 = f[1].parse().unwrap();
            let c22: f64 = f[3].parse().unwrap();
            let ours = if f[0] == "a_over_b" {
                creep_c22(g, 1.0, 0.25)
            } else {
                creep_c22(1.0, g, 0.25)
            };
            assert!((ours - c22).abs() < 0.011, "{line}: {ours}");
        }
        // Interpolation in nu between the columns.
        let mid = creep_c22(0.5, 1.0, 0.375);
        assert!((mid - 0.5 * (3.01 + 3.14)).abs() < 1e-12);
    }

    #[test]
    fn radiation_efficiencies_have_their_limits() {
        for n in 0..8 {
            assert!((axial_efficiency(n, 1e6, 0.45, 343.0) - 1.0).abs() < 1e-6);
            assert!(axial_efficiency(n, 20.0, 0.45, 343.0) < 1e-3);
            // At the transition frequency f1 the axial efficiency is one half.
            let l = 1.90 + 1.015 * f64::from(n) - 0.0189 * f64::from(n * n);
            let f1 = 343.0 * l / (2.0 * PI * 0.45);
            assert!((axial_efficiency(n, f1, 0.45, 343.0) - 0.5).abs() < 1e-12);
            let (outer, inner) = (0.37, 0.26);
            assert!((radial_efficiency(n, 1e6, 0.45, outer, inner) - 1.0).abs() < 1e-6);
            assert!(radial_efficiency(n, 30.0, 0.45, outer, inner) < 0.01);
        }
    }

    fn reference_noise(filter: ContactFilter, shift_db: f64) -> (WheelNoise, Vec<Mode>) {
        let section = WheelTemplate::default()
            .build(&WheelGenes::REFERENCE)
            .unwrap();
        let options = ModalOptions {
            max_element_size: 0.014,
            ..ModalOptions::default()
        };
        let model = WheelModel::new(&section, &Material::steel(), &options).unwrap();
        let modes = model.solve().unwrap().modes;
        let track = TrackConfig::default();
        let grid: Vec<f64> = (50..=5000).map(f64::from).collect();
        let table = TimoshenkoTrack::new(&track)
            .unwrap()
            .tabulate(&grid)
            .unwrap();
        let mut wheel = RoughnessSpectrum::cnossos_cast_iron_wheel();
        let mut rail = RoughnessSpectrum::iso3095_rail_limit();
        for band in wheel.bands.iter_mut().chain(rail.bands.iter_mut()) {
            band.1 += shift_db;
        }
        let config = RollingConfig {
            contact_filter: filter,
            ..RollingConfig::default()
        };
        let air = Air {
            density: config.air_density,
            sound_speed: config.sound_speed,
        };
        let radiation = track_radiation(&track, air, &grid).unwrap();
        let setup = RollingSetup::new(
            config,
            Arc::new(table),
            radiation,
            0.3,
            &wheel,
            &rail,
            &Material::steel(),
        );
        (wheel_noise(&setup, &section, &modes), modes)
    }

    #[test]
    fn reference_wheel_noise_is_linear_in_roughness_and_filtered() {
        let (noise, modes) = reference_noise(ContactFilter::Simplified, 0.0);
        eprintln!(
            "L_A,W = {:.2} dB(A); bands {:?}",
            noise.law,
            noise
                .swl_a
                .iter()
                .map(|l| (l * 10.0).round() / 10.0)
                .collect::<Vec<_>>()
        );
        assert!(noise.law.is_finite());
        assert!((noise.mode_shares.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert_eq!(noise.mode_shares.len(), modes.len());
        // Roughness +10 dB gives L_A,W + 10 dB exactly.
        let (louder, _) = reference_noise(ContactFilter::Simplified, 10.0);
        assert!((louder.law - noise.law - 10.0).abs() < 1e-9);
        // The contact filter only removes energy.
        let (unfiltered, _) = reference_noise(ContactFilter::None, 0.0);
        assert!(unfiltered.law > noise.law);
        for (a, b) in unfiltered.swl_a.iter().zip(&noise.swl_a) {
            assert!(a >= &(b - 1e-9));
        }
        // Contact: the lateral stiffness is below the vertical one.
        assert!(noise.lateral_contact_stiffness < noise.contact_stiffness);
    }
}

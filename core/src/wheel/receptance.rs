//! Wheel receptance by modal superposition (thesis 2.3.2, Eq. 2.6):
//! `H_jk(omega) = sum over modes psi_j psi_k / (omega_m^2 - omega^2 + 2 i xi omega_m omega)`
//! with unit modal masses. Directions are those of the thesis's Eq. 2.7: 1 radial, 2
//! axial, 3 circumferential (longitudinal at the contact). The point is the contact point
//! at angle 0, where the cos twin of an n >= 1 pair carries the radial and axial motion
//! and the sin twin the circumferential (`u_theta = -U_theta cos n theta`); for n = 0 one
//! mode carries all three. Transfer receptances give the axial response of the inner
//! face at the ring radii r1..r6 (same angle) to a unit contact force.

use crate::wheel::modal::Mode;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Receptances on a frequency grid [m/N].
#[derive(Clone, Debug, PartialEq)]
pub struct WheelReceptance {
    pub frequencies_hz: Vec<f64>,
    /// `point[f][j][k]`: response in direction j to a force in direction k at the contact.
    pub point: Vec<[[Complex64; 3]; 3]>,
    /// `rings[f][j][k]`: axial response at ring radius r_{j+1} to a contact force in
    /// direction k.
    pub rings: Vec<[[Complex64; 3]; 6]>,
}

/// Contact amplitudes (radial, axial, circumferential) and ring amplitudes at angle 0 of
/// each twin of a mode.
type Twins = Vec<([f64; 3], [f64; 6])>;

fn twins(mode: &Mode) -> Twins {
    let c = &mode.contact;
    if mode.nodal_diameters == 0 {
        vec![([c.radial, c.axial, c.circumferential], mode.rings)]
    } else {
        vec![
            ([c.radial, c.axial, 0.0], mode.rings),
            ([0.0, 0.0, -c.circumferential], [0.0; 6]),
        ]
    }
}

/// Eq. 2.6 over the given modes, on any frequency grid [Hz].
pub fn wheel_receptance(modes: &[Mode], frequencies_hz: &[f64]) -> WheelReceptance {
    let shapes: Vec<(f64, f64, Twins)> = modes
        .iter()
        .map(|m| (2.0 * PI * m.frequency_hz, m.damping_ratio, twins(m)))
        .collect();
    let mut point = Vec::with_capacity(frequencies_hz.len());
    let mut rings = Vec::with_capacity(frequencies_hz.len());
    for &f in frequencies_hz {
        let omega = 2.0 * PI * f;
        let mut h = [[Complex64::new(0.0, 0.0); 3]; 3];
        let mut t = [[Complex64::new(0.0, 0.0); 3]; 6];
        for (omega_m, xi, twins) in &shapes {
            let denominator = Complex64::new(
                omega_m * omega_m - omega * omega,
                2.0 * xi * omega_m * omega,
            );
            let inverse = denominator.inv();
            for (contact, ring) in twins {
                for k in 0..3 {
                    if contact[k] == 0.0 {
                        continue;
                    }
                    for j in 0..3 {
                        h[j][k] += inverse * (contact[j] * contact[k]);
                    }
                    for j in 0..6 {
                        t[j][k] += inverse * (ring[j] * contact[k]);
                    }
                }
            }
        }
        point.push(h);
        rings.push(t);
    }
    WheelReceptance {
        frequencies_hz: frequencies_hz.to_vec(),
        point,
        rings,
    }
}

//! Modal identification (thesis 3.6): for a mode of harmonic n, its nodal diameters (n
//! itself), nodal circles (sign changes of the axial amplitude along the inner web face,
//! 3.6.3), class (axial, radial or circumferential from the tyre's motion), damping (Eq.
//! 3.19) and mass-normalised amplitudes at the ring radii (3.6.1) and at the contact point
//! with the rotation of Eq. 3.18 (3.6.2).

use super::model::WheelModel;
use super::{ContactAmplitudes, Mode, ModeClass};
use std::f64::consts::PI;

impl WheelModel {
    /// Modal identification of one mode (3.6).
    pub(super) fn identify(
        &self,
        harmonic: u32,
        eigenvalue: f64,
        shape: &[f64],
        number: usize,
    ) -> Mode {
        let u = |d: usize| move |node: usize| shape[3 * node + d];
        let (radial, circumferential, axial) = (u(0), u(1), u(2));
        let contact = ContactAmplitudes {
            radial: self.contact_probe.value(radial),
            axial: self.contact_probe.value(axial),
            circumferential: self.contact_probe.value(circumferential),
            rotation: self.contact_probe.derivative(radial),
        };
        let rings = self.ring_probes.map(|p| p.value(axial));
        // Nodal circles: sign changes of the axial amplitude up the inner face.
        // The tolerance is relative to the largest motion of the face in any direction,
        // so the numerical noise of an axial amplitude that is zero throughout (torsion,
        // in-plane modes) counts no circles.
        let face: Vec<f64> = self.face_probes.iter().map(|p| p.value(axial)).collect();
        let largest = self.face_probes.iter().fold(0.0f64, |m, p| {
            let motion = (p.value(radial).powi(2)
                + p.value(circumferential).powi(2)
                + p.value(axial).powi(2))
            .sqrt();
            m.max(motion)
        });
        let nodal_circles = sign_changes(face, self.options.nodal_tolerance * largest);
        // Class from the tyre's motion.
        let mut energy = [0.0; 3];
        for &node in &self.tyre_nodes {
            for (d, e) in energy.iter_mut().enumerate() {
                *e += shape[3 * node + d].powi(2);
            }
        }
        let class = ModeClass::dominant(energy);
        Mode {
            number,
            nodal_diameters: harmonic,
            nodal_circles,
            class,
            frequency_hz: eigenvalue.max(0.0).sqrt() / (2.0 * PI),
            damping_ratio: self.options.damping.ratio(harmonic),
            multiplicity: if harmonic == 0 { 1 } else { 2 },
            contact,
            rings,
        }
    }
}

/// Sign changes along `values` (nodal circles along a face), values within `threshold` of
/// zero skipped.
pub(crate) fn sign_changes(values: impl IntoIterator<Item = f64>, threshold: f64) -> usize {
    let mut changes = 0;
    let mut last_sign = 0.0;
    for v in values {
        if v.abs() <= threshold {
            continue;
        }
        let sign = v.signum();
        if last_sign != 0.0 && sign != last_sign {
            changes += 1;
        }
        last_sign = sign;
    }
    changes
}

//! The rail as a beam that bends laterally and twists, on the continuous pad-sleeper-ballast
//! foundation: a second formulation of the lateral rail receptance, independent of the
//! deformable cross-section model (2.4.3) that it checks. The thesis's lateral Timoshenko
//! beam (2.4.1, Eq. 2.23-2.35) loads the beam at its axis and holds the section upright; a
//! lateral force on the head also twists the rail, against the torsional stiffness of the
//! rail and the vertical pad under the foot (the kind of model with torsion and shear-centre
//! eccentricity the thesis's review cites as [72], 2.2.1.2). Here:
//!
//! * lateral Timoshenko bending of the shear-centre line v(x) with bending rotation phi(x)
//!   (E~ I_y, kappa G~ A, rho A, rho I_y as Eq. 2.23-2.24, E~ = E (1 + i eta_r));
//! * twist theta(x) about the shear centre S with Saint-Venant and warping stiffness
//!   G~ J and E~ Gamma, and polar inertia rho I_S about S ([`super::torsion`]);
//! * a rigid cross-section: the lateral displacement at height y is v - theta (y - y_S), so
//!   the inertia couples v and theta through the centroid's height above S;
//! * the lateral pad acting at the foot's bottom (y = 0, lateral displacement v + theta y_S)
//!   on the sleeper's lateral motion, the sleeper on the ballast; the vertical pad, spread
//!   uniformly over the foot width w as in [`super::slice`], resists the twist with
//!   k~'_p,v w^2 / 12 for a flat foot ([`RailSlice::pad_twist_lever`]; the sleeper does not
//!   rotate), in series with the foot's own in-plane
//!   flexibility ([`RailSlice::foot_twist_flexibility`]): the foot bends under the pad's
//!   couple, which a rigid section would not.
//!
//! For waves exp(i (w t - k x)) the energy gives a symmetric 4 x 4 dynamic stiffness D(k)
//! in (v, chi, theta, u_s) with phi = -i chi, and a load f at one point gives the response
//! g^T (1 / 2 pi) int D(k)^-1 f dk, an even integrand integrated numerically on [0, inf).

use super::config::TrackConfig;
use super::deformable::SectionMotion;
use super::slice::{RailSlice, SliceError};
use super::torsion::TorsionProperties;
use crate::numerics::quadrature::integrate_half_line;
use nalgebra::{Matrix4, Vector4};
use num_complex::Complex64;
use std::f64::consts::PI;

/// Relative asymmetry (product moment over the geometric mean of the second moments, and
/// shear centre beside the centroid over the square root of the area) below which a section
/// counts as symmetric about a vertical axis.
const SYMMETRY_TOLERANCE: f64 = 1e-3;

/// Why the beam cannot be built for a rail.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LateralTorsionalError {
    #[error("{0}")]
    Slice(#[from] SliceError),
    #[error(
        "the rail section is not symmetric about a vertical axis (product moment {product_moment:.3e} m^4, shear centre {offset:.3e} m beside the centroid): its lateral and vertical motions couple, which the lateral-torsional beam leaves out"
    )]
    Asymmetric { product_moment: f64, offset: f64 },
}

/// Relative accuracy of the wavenumber integral.
const INTEGRAL_TOLERANCE: f64 = 1e-10;
/// Interval budget of the adaptive quadrature.
const MAX_INTERVALS: usize = 20_000;

/// The beam and its foundation, per unit length of rail.
#[derive(Clone, Debug, PartialEq)]
pub struct LateralTorsionalBeam {
    /// E~ I_y, lateral bending [N m^2].
    pub bending_stiffness: Complex64,
    /// kappa G~ A [N].
    pub shear_stiffness: Complex64,
    /// G~ J [N m^2].
    pub torsion_stiffness: Complex64,
    /// E~ Gamma [N m^4].
    pub warping_stiffness: Complex64,
    /// rho A [kg/m].
    pub mass_per_length: f64,
    /// rho I_y [kg m].
    pub rotary_inertia: f64,
    /// rho I_S, polar about the shear centre [kg m].
    pub polar_inertia: f64,
    /// Height of the centroid above the shear centre, y_c - y_S [m].
    pub centroid_above_shear_centre: f64,
    /// Height of the shear centre above the pad, y_S [m].
    pub shear_centre_height: f64,
    /// Lateral pad k~'_p [N/m^2].
    pub lateral_pad: Complex64,
    /// Twist restraint of the support: the vertical pad's k~'_p,v w^2 / 12 in series with
    /// the foot's flexibility [N m/rad per m].
    pub rotational_pad: Complex64,
    /// Lateral ballast k~'_b [N/m^2].
    pub ballast_stiffness: Complex64,
    /// m'_s [kg/m].
    pub sleeper_mass: f64,
}

impl LateralTorsionalBeam {
    /// The beam of `slice`'s section (its mesh, its foot) with `track`'s material,
    /// lateral shear coefficient and foundation. The section must be symmetric about a
    /// vertical axis (lateral motion uncoupled from vertical), as rails are.
    pub fn of_rail(track: &TrackConfig, slice: &RailSlice) -> Result<Self, LateralTorsionalError> {
        let section = TorsionProperties::of_mesh(&slice.mesh).map_err(SliceError::from)?;
        let offset = section.shear_centre[0] - section.centroid[0];
        let bending =
            (section.second_moment_about_vertical * section.second_moment_about_horizontal).sqrt();
        if section.product_moment.abs() > SYMMETRY_TOLERANCE * bending
            || offset.abs() > SYMMETRY_TOLERANCE * section.area.sqrt()
        {
            return Err(LateralTorsionalError::Asymmetric {
                product_moment: section.product_moment,
                offset,
            });
        }
        let rail = &track.rail;
        let steel = Complex64::new(1.0, rail.loss_factor);
        let shear_modulus = track.shear_modulus();
        let support = |stiffness: f64, loss: f64| Complex64::new(stiffness, stiffness * loss);
        let (vertical, lateral) = (&track.foundation.vertical, &track.foundation.lateral);
        Ok(Self {
            bending_stiffness: steel * rail.youngs_modulus * section.second_moment_about_vertical,
            shear_stiffness: steel * rail.lateral.shear_coefficient * shear_modulus * section.area,
            torsion_stiffness: steel * shear_modulus * section.torsion_constant,
            warping_stiffness: steel * rail.youngs_modulus * section.warping_constant,
            mass_per_length: rail.density * section.area,
            rotary_inertia: rail.density * section.second_moment_about_vertical,
            polar_inertia: rail.density * section.polar_moment_about_shear_centre(),
            centroid_above_shear_centre: section.centroid[1] - section.shear_centre[1],
            shear_centre_height: section.shear_centre[1],
            lateral_pad: support(lateral.pad_stiffness, lateral.pad_loss_factor),
            rotational_pad: 1.0
                / (1.0
                    / (support(vertical.pad_stiffness, vertical.pad_loss_factor)
                        * slice.pad_twist_lever())
                    + slice.foot_twist_flexibility()?),
            ballast_stiffness: support(lateral.ballast_stiffness, lateral.ballast_loss_factor),
            sleeper_mass: track.foundation.sleeper_mass_per_length,
        })
    }

    /// Point receptance u/F [m/N] of a lateral force at `height` above the foot's bottom,
    /// in the plane of symmetry, with the lateral displacement read at the same point.
    pub fn lateral_receptance(&self, omega: f64, height: f64) -> Complex64 {
        let load = self.lateral_load(height);
        self.response(omega, &load, &load)
    }

    /// The beam's own receptance: force through the centroid, response the section's mean
    /// lateral displacement (the quantity of `DeformableTrack::section_receptance`).
    pub fn section_receptance(&self, omega: f64) -> Complex64 {
        let load = self.lateral_load(self.shear_centre_height + self.centroid_above_shear_centre);
        self.response(omega, &load, &load)
    }

    /// The motion of the section under a unit lateral force at `height` above the foot's
    /// bottom: the head's displacement there, the section's mean displacement and its twist
    /// (the section is rigid, so the head's displacement is all rigid motion).
    pub fn head_motion(&self, omega: f64, height: f64) -> SectionMotion {
        let load = self.lateral_load(height);
        let centroid = self.shear_centre_height + self.centroid_above_shear_centre;
        SectionMotion {
            head: self.response(omega, &load, &load),
            mean: self.response(omega, &load, &self.lateral_load(centroid)),
            twist: self.response(omega, &load, &Vector4::new(0.0, 0.0, 1.0, 0.0)),
            head_above_centroid: height - centroid,
        }
    }

    /// Twist per unit torque theta/T [rad/(N m)].
    pub fn twist_receptance(&self, omega: f64) -> Complex64 {
        let torque = Vector4::new(0.0, 0.0, 1.0, 0.0);
        self.response(omega, &torque, &torque)
    }

    /// Generalised load of a unit lateral force at `height` (its virtual work on v and
    /// theta), which is also the read-out of the lateral displacement there.
    fn lateral_load(&self, height: f64) -> Vector4<f64> {
        Vector4::new(1.0, 0.0, -(height - self.shear_centre_height), 0.0)
    }

    /// D(k) at `omega` in (v, chi, theta, u_s).
    fn dynamic_stiffness(&self, omega: f64, k: f64) -> Matrix4<Complex64> {
        let w2 = omega * omega;
        let (kappa_ga, ei) = (self.shear_stiffness, self.bending_stiffness);
        let arm = self.shear_centre_height;
        let pad = self.lateral_pad;
        let mut d = Matrix4::<Complex64>::zeros();
        d[(0, 0)] = kappa_ga * k * k + pad - w2 * self.mass_per_length;
        d[(0, 1)] = -kappa_ga * k;
        d[(1, 1)] = ei * k * k + kappa_ga - w2 * self.rotary_inertia;
        d[(0, 2)] = pad * arm + w2 * self.mass_per_length * self.centroid_above_shear_centre;
        d[(2, 2)] = self.torsion_stiffness * k * k
            + self.warping_stiffness * k.powi(4)
            + pad * arm * arm
            + self.rotational_pad
            - w2 * self.polar_inertia;
        d[(0, 3)] = -pad;
        d[(2, 3)] = -pad * arm;
        d[(3, 3)] = pad + self.ballast_stiffness - w2 * self.sleeper_mass;
        for i in 0..4 {
            for j in 0..i {
                d[(i, j)] = d[(j, i)];
            }
        }
        d
    }

    /// read^T (1 / pi) int_0^inf D(k)^-1 load dk; NaN if D(k) is singular somewhere on the
    /// real axis, which only an undamped track allows.
    fn response(&self, omega: f64, load: &Vector4<f64>, read: &Vector4<f64>) -> Complex64 {
        let load = load.map(Complex64::from);
        let read = read.map(Complex64::from);
        let ei = self.bending_stiffness.norm();
        let bending = (self.mass_per_length * omega * omega / ei).powf(0.25);
        let support = (self.lateral_pad.norm() / ei).powf(0.25);
        let torsion = (self.polar_inertia / self.torsion_stiffness.norm()).sqrt() * omega;
        let scale = bending.max(support).max(torsion);
        let (integral, _) = integrate_half_line(
            |k| {
                self.dynamic_stiffness(omega, k)
                    .lu()
                    .solve(&load)
                    .map_or(Complex64::new(f64::NAN, 0.0), |u| read.dot(&u))
            },
            scale,
            INTEGRAL_TOLERANCE,
            MAX_INTERVALS,
        );
        integral / PI
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::TimoshenkoBeam;
    use crate::track::deformable::{DeformableOptions, DeformableTrack};

    fn db(x: Complex64) -> f64 {
        20.0 * x.norm().log10()
    }

    fn default_beam() -> LateralTorsionalBeam {
        let track = TrackConfig::default();
        let material = crate::fe::material::Material {
            youngs_modulus: track.rail.youngs_modulus,
            poisson_ratio: track.rail.poisson_ratio,
            density: track.rail.density,
        };
        let slice = RailSlice::new(&track.rail_section().unwrap(), 0.01, &material, 0.0).unwrap();
        LateralTorsionalBeam::of_rail(&track, &slice).unwrap()
    }

    #[test]
    fn an_asymmetric_section_is_refused() {
        // A rail-like section whose 70 mm head sits 20 mm to one side of the web.
        let track = TrackConfig::default();
        let corners = [
            (-0.07, 0.0),
            (0.07, 0.0),
            (0.07, 0.012),
            (0.008, 0.03),
            (0.008, 0.115),
            (0.055, 0.12),
            (0.055, 0.16),
            (-0.015, 0.16),
            (-0.015, 0.12),
            (-0.008, 0.115),
            (-0.008, 0.03),
            (-0.07, 0.012),
        ];
        let outline = crate::geometry::Outline::new(
            corners
                .map(|(x, y)| crate::geometry::Vertex::line(x, y))
                .to_vec(),
        )
        .unwrap();
        let material = crate::fe::material::Material {
            youngs_modulus: track.rail.youngs_modulus,
            poisson_ratio: track.rail.poisson_ratio,
            density: track.rail.density,
        };
        let slice = RailSlice::new(&outline, 0.01, &material, 0.02).unwrap();
        match LateralTorsionalBeam::of_rail(&track, &slice) {
            Err(LateralTorsionalError::Asymmetric { .. }) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn with_the_twist_held_it_is_the_lateral_timoshenko_beam() {
        // A rotational pad 1e12 times stiffer holds theta = 0; what is left is Eq. 2.23-2.35,
        // whose receptance the Timoshenko module computes by residues.
        let mut beam = default_beam();
        beam.rotational_pad *= 1e12;
        let timoshenko = TimoshenkoBeam {
            bending_stiffness: beam.bending_stiffness,
            shear_stiffness: beam.shear_stiffness,
            mass_per_length: beam.mass_per_length,
            rotary_inertia: beam.rotary_inertia,
            pad_stiffness: beam.lateral_pad,
            ballast_stiffness: beam.ballast_stiffness,
            sleeper_mass: beam.sleeper_mass,
        };
        for f in [50.0, 150.0, 300.0, 700.0, 1500.0, 3000.0] {
            let omega = 2.0 * PI * f;
            let residues = timoshenko.point_receptance(omega);
            let here = beam.lateral_receptance(omega, 0.159);
            assert!(
                (db(here) - db(residues)).abs() < 0.01,
                "{f} Hz: {here} vs {residues}"
            );
            assert!((here / residues).arg().abs() < 1e-3, "{f} Hz");
        }
    }

    #[test]
    fn twist_alone_matches_the_closed_form_of_a_shaft_on_a_rotational_foundation() {
        // Shear centre on the pad and centroid at the shear centre: theta is uncoupled and
        // G~J theta'' - E~Gamma theta'''' = (k~_t - w^2 rho I_S) theta - T delta(x).
        // Without warping theta/T = 1 / (2 G~J mu), mu^2 = (k~_t - w^2 rho I_S) / G~J with
        // Re mu > 0; statically with warping, int_0^inf dk / (k^4 + a k^2 + b) =
        // pi / (2 sqrt(b) sqrt(a + 2 sqrt(b))), a = GJ / E Gamma, b = k_t / E Gamma.
        let mut beam = default_beam();
        beam.shear_centre_height = 0.0;
        beam.centroid_above_shear_centre = 0.0;
        let warping = beam.warping_stiffness;
        beam.warping_stiffness = Complex64::new(0.0, 0.0);
        for f in [30.0, 200.0, 600.0, 1200.0, 2500.0] {
            let omega = 2.0 * PI * f;
            let foundation = beam.rotational_pad - omega * omega * beam.polar_inertia;
            let mu = (foundation / beam.torsion_stiffness).sqrt();
            let exact = 1.0 / (2.0 * beam.torsion_stiffness * mu);
            let here = beam.twist_receptance(omega);
            assert!(
                (here / exact - 1.0).norm() < 1e-7,
                "{f} Hz: {here} vs {exact}"
            );
        }
        let (e_gamma, gj, kt) = (
            warping.re,
            beam.torsion_stiffness.re,
            beam.rotational_pad.re,
        );
        beam.warping_stiffness = Complex64::new(e_gamma, 0.0);
        beam.torsion_stiffness = Complex64::new(gj, 0.0);
        beam.rotational_pad = Complex64::new(kt, 0.0);
        let (a, b) = (gj / e_gamma, kt / e_gamma);
        let exact = 1.0 / (2.0 * e_gamma * b.sqrt() * (a + 2.0 * b.sqrt()).sqrt());
        let here = beam.twist_receptance(1e-3);
        assert!(
            (here.re / exact - 1.0).abs() < 1e-7 && here.im.abs() < 1e-9 * exact,
            "{here} vs {exact}"
        );
    }

    fn deformable(track: &TrackConfig) -> DeformableTrack {
        let outline = track.rail_section().unwrap();
        DeformableTrack::new(track, &outline, &DeformableOptions::default()).unwrap()
    }

    /// Largest |dB difference| of the head's lateral receptance, mean displacement and
    /// twist between the two models at `frequencies`.
    fn largest_differences(track: &TrackConfig, frequencies: &[f64]) -> [f64; 3] {
        let deformable = deformable(track);
        let beam = LateralTorsionalBeam::of_rail(track, &deformable.slice).unwrap();
        let height = deformable.slice.contact_height();
        let mut worst = [0.0f64; 3];
        for &f in frequencies {
            let d = deformable.lateral_head_motion(f).unwrap();
            let b = beam.head_motion(2.0 * PI * f, height);
            for (w, (x, y)) in
                worst
                    .iter_mut()
                    .zip([(d.head, b.head), (d.mean, b.mean), (d.twist, b.twist)])
            {
                *w = w.max((db(x) - db(y)).abs());
            }
        }
        worst
    }

    #[test]
    fn a_free_rail_twists_and_bends_as_the_deformable_model_does() {
        // No foundation (1 N/m^2 layers): only the section constants (J, Gamma, shear
        // centre, polar inertia) and the beam theory are compared. Above 500 Hz the
        // section's own distortion takes over at the head (docs/validation.md).
        let mut track = TrackConfig::default();
        for support in [
            &mut track.foundation.vertical,
            &mut track.foundation.lateral,
        ] {
            support.pad_stiffness = 1.0;
            support.ballast_stiffness = 1.0;
        }
        let [head, mean, twist] = largest_differences(&track, &[50.0, 100.0, 200.0, 300.0]);
        assert!(
            head < 0.05 && mean < 0.1 && twist < 0.4,
            "{head} {mean} {twist}"
        );
        let [head, mean, twist] = largest_differences(&track, &[500.0]);
        assert!(
            head < 0.5 && mean < 0.2 && twist < 0.4,
            "{head} {mean} {twist}"
        );
    }

    #[test]
    fn head_lateral_receptance_agrees_with_the_deformable_model_below_1_khz() {
        // Table 4.2's track on a 25 Hz grid: within 1 dB from 25 Hz to 1 kHz but for the
        // twist resonance near 550 Hz (up to 2.3 dB in 510-610 Hz, where the section's
        // dynamic distortion shifts it); the section receptance (force through the
        // centroid, mean displacement) within 1.35 dB to 3 kHz, the lateral resonance
        // included. With the vertical pad 100 times stiffer, which leaves the foot's own
        // flexibility as the twist restraint, the head still agrees within 1 dB to 500 Hz.
        let track = TrackConfig::default();
        let model = deformable(&track);
        let beam = LateralTorsionalBeam::of_rail(&track, &model.slice).unwrap();
        let height = model.slice.contact_height();
        let (mut head, mut resonance, mut section) = (0.0f64, 0.0f64, 0.0f64);
        for f in (25..=3000).step_by(25).map(f64::from) {
            let omega = 2.0 * PI * f;
            if f <= 1000.0 {
                let d = model.solve(f).unwrap().receptance.lateral;
                let difference = (db(d) - db(beam.lateral_receptance(omega, height))).abs();
                if (510.0..=610.0).contains(&f) {
                    resonance = resonance.max(difference);
                } else {
                    head = head.max(difference);
                }
            }
            let d = model.section_receptance(f).unwrap().lateral;
            section = section.max((db(d) - db(beam.section_receptance(omega))).abs());
        }
        assert!(head < 1.0, "head: {head:.2} dB");
        assert!(resonance < 2.5, "head near 550 Hz: {resonance:.2} dB");
        // Passive: a point receptance with exp(i w t) dissipates, Im H < 0.
        for f in [10.0, 100.0, 550.0, 2000.0, 5000.0] {
            let omega = 2.0 * PI * f;
            assert!(beam.lateral_receptance(omega, height).im < 0.0, "{f} Hz");
            assert!(beam.twist_receptance(omega).im < 0.0, "{f} Hz");
        }
        assert!(section < 1.35, "section: {section:.2} dB");
        let mut stiff = track.clone();
        stiff.foundation.vertical.pad_stiffness *= 100.0;
        let [head, _, _] = largest_differences(&stiff, &[50.0, 100.0, 200.0, 300.0, 500.0]);
        assert!(head < 1.0, "stiff pad: {head:.2} dB");
    }
}

//! Hertzian wheel/rail contact (thesis 2.5.1-2.5.2, Eq. 2.75-2.86): the contact ellipse's
//! semi-axes and the linearised normal contact stiffness, from the exact elliptic-integral
//! relations (Johnson, Contact Mechanics, 1985, ch. 4) rather than interpolation in the
//! thesis's Tables 2.1-2.2, which the tests reproduce.
//!
//! With relative curvatures A <= B (A + B = 1 / r_e, Eq. 2.77) and
//! cos(Theta) = (B - A) / (A + B) (Eq. 2.78), the ellipse's axis ratio k = b / a solves
//! B / A = (E(e) / k^2 - K(e)) / (K(e) - E(e)), e^2 = 1 - k^2; then
//! mu = (2 E(e) / (pi k^2))^(1/3), sigma = mu k (Eq. 2.79-2.80), and the approach of the
//! bodies is u0 = (xi / (2 r_e)) (3 F r_e / (2 E*))^(2/3) with xi / 2 = 2 K(e) / (pi mu)
//! (Eq. 2.84), so K_H = (2 / xi) (3 E*^2 r_e F / 2)^(1/3) (Eq. 2.86). E* = E / (1 - nu^2).

use std::f64::consts::PI;

/// Complete elliptic integrals K(m) and E(m) of parameter m = e^2 in [0, 1), by the
/// arithmetic-geometric mean.
pub fn elliptic_integrals(m: f64) -> (f64, f64) {
    let mut a = 1.0;
    let mut g = (1.0 - m).sqrt();
    let mut c2_sum = m / 2.0; // 2^(n-1) c_n^2 summed, starting with c_0^2 = m at n = 0
    let mut power = 0.5;
    for _ in 0..40 {
        let next_a = 0.5 * (a + g);
        let c = 0.5 * (a - g);
        power *= 2.0;
        c2_sum += power * c * c;
        g = (a * g).sqrt();
        a = next_a;
        if c.abs() < 1e-17 {
            break;
        }
    }
    let k = PI / (2.0 * a);
    (k, k * (1.0 - c2_sum))
}

/// Radii of curvature of the two bodies at the contact [m]; `f64::INFINITY` for a flat or
/// straight direction.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactRadii {
    /// Wheel rolling radius r_1^W.
    pub wheel_rolling: f64,
    /// Wheel transverse profile radius r_2^W.
    pub wheel_transverse: f64,
    /// Rail longitudinal radius r_1^R (infinite on straight track).
    pub rail_longitudinal: f64,
    /// Rail head transverse radius r_2^R.
    pub rail_transverse: f64,
}

/// The Hertzian contact for one static load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzContact {
    /// Effective radius r_e [m], Eq. 2.77.
    pub effective_radius: f64,
    /// Theta [rad], Eq. 2.78.
    pub theta: f64,
    /// Ellipse coefficients of Eq. 2.75-2.76 (major axis along the smaller curvature).
    pub mu: f64,
    pub sigma: f64,
    /// xi of Eq. 2.84.
    pub xi: f64,
    /// Semi-axis along the direction of smaller relative curvature [m].
    pub major_semi_axis: f64,
    pub minor_semi_axis: f64,
    /// Whether the major axis lies in the rolling direction (a in the thesis's notation).
    pub major_in_rolling_direction: bool,
    /// Linearised normal contact stiffness K_H [N/m], Eq. 2.86.
    pub stiffness: f64,
}

/// Ellipse coefficients (mu, sigma, xi) for Theta in (0, pi/2].
pub fn ellipse_coefficients(theta: f64) -> (f64, f64, f64) {
    let cos = theta.cos().clamp(0.0, 1.0);
    if cos < 1e-12 {
        return (1.0, 1.0, 2.0);
    }
    let ratio = (1.0 + cos) / (1.0 - cos); // B / A
    let residual = |k: f64| {
        let (kk, ee) = elliptic_integrals(1.0 - k * k);
        (ee / (k * k) - kk) / (kk - ee) - ratio
    };
    // The residual falls from +inf (k -> 0) to 1 - ratio (k -> 1): bisect on k.
    let (mut lo, mut hi) = (1e-9f64, 1.0 - 1e-12);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let k = 0.5 * (lo + hi);
    let (kk, ee) = elliptic_integrals(1.0 - k * k);
    let mu = (2.0 * ee / (PI * k * k)).cbrt();
    (mu, mu * k, 4.0 * kk / (PI * mu))
}

impl HertzContact {
    /// The contact under normal load `load` [N] between two bodies of Young's modulus
    /// `youngs_modulus` and Poisson's ratio `poisson_ratio`.
    pub fn new(radii: &ContactRadii, youngs_modulus: f64, poisson_ratio: f64, load: f64) -> Self {
        let curvature = |r: f64| if r.is_infinite() { 0.0 } else { 1.0 / r };
        let rolling = curvature(radii.wheel_rolling) + curvature(radii.rail_longitudinal);
        let transverse = curvature(radii.wheel_transverse) + curvature(radii.rail_transverse);
        let effective_radius = 2.0 / (rolling + transverse);
        let cos = (0.5 * effective_radius * (transverse - rolling))
            .abs()
            .min(1.0);
        let theta = cos.acos();
        let (mu, sigma, xi) = ellipse_coefficients(theta);
        let modulus = youngs_modulus / (1.0 - poisson_ratio * poisson_ratio);
        let scale = (3.0 * load * effective_radius / (2.0 * modulus)).cbrt();
        Self {
            effective_radius,
            theta,
            mu,
            sigma,
            xi,
            major_semi_axis: mu * scale,
            minor_semi_axis: sigma * scale,
            major_in_rolling_direction: rolling <= transverse,
            stiffness: 2.0 / xi * (1.5 * modulus * modulus * effective_radius * load).cbrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elliptic_integrals_known_values() {
        let (k, e) = elliptic_integrals(0.0);
        assert!((k - PI / 2.0).abs() < 1e-15 && (e - PI / 2.0).abs() < 1e-15);
        // Abramowitz & Stegun, Table 17.1: K(0.5) and E(0.5).
        let (k, e) = elliptic_integrals(0.5);
        assert!((k - 1.854_074_677_301_372).abs() < 1e-14, "{k}");
        assert!((e - 1.350_643_881_047_675_5).abs() < 1e-14, "{e}");
        // Legendre's relation at m = 0.3: E K' + E' K - K K' = pi / 2.
        let (k1, e1) = elliptic_integrals(0.3);
        let (k2, e2) = elliptic_integrals(0.7);
        assert!((e1 * k2 + e2 * k1 - k1 * k2 - PI / 2.0).abs() < 1e-14);
    }

    #[test]
    fn thesis_tables_2_1_and_2_2_are_reproduced() {
        // (Theta [deg], mu, sigma, xi / 2), Tables 2.1 and 2.2, three decimals; the tables
        // differ from the exact relations by up to 0.0021 (sigma at 70 degrees).
        let table = [
            (30.0, 2.731, 0.493, 0.727),
            (35.0, 2.397, 0.530, 0.775),
            (40.0, 2.136, 0.567, 0.817),
            (45.0, 1.926, 0.604, 0.855),
            (50.0, 1.754, 0.641, 0.887),
            (55.0, 1.611, 0.678, 0.913),
            (60.0, 1.486, 0.717, 0.938),
            (65.0, 1.378, 0.759, 0.957),
            (70.0, 1.284, 0.802, 0.972),
            (75.0, 1.202, 0.846, 0.985),
            (80.0, 1.128, 0.893, 0.993),
            (85.0, 1.061, 0.944, 0.998),
            (90.0, 1.0, 1.0, 1.0),
        ];
        for (deg, mu, sigma, half_xi) in table {
            let (m, s, xi) = ellipse_coefficients(f64::to_radians(deg));
            assert!((m - mu).abs() < 2.5e-3, "{deg}: mu {m} vs {mu}");
            assert!((s - sigma).abs() < 2.5e-3, "{deg}: sigma {s} vs {sigma}");
            assert!(
                (xi / 2.0 - half_xi).abs() < 2.5e-3,
                "{deg}: xi/2 {} vs {half_xi}",
                xi / 2.0
            );
        }
    }

    #[test]
    fn circular_contact_matches_the_hertz_closed_form() {
        // Two equal spheres' worth of curvature in both directions: a^3 = 3 F R / (4 E'),
        // E' = E / (2 (1 - nu^2)), R = 1 / (sum of curvatures in one direction), and
        // K_H = dF/d(delta) = 2 E' a.
        let radii = ContactRadii {
            wheel_rolling: 0.5,
            wheel_transverse: 0.5,
            rail_longitudinal: f64::INFINITY,
            rail_transverse: f64::INFINITY,
        };
        let (e, nu, f) = (2.1e11, 0.3, 60e3);
        let c = HertzContact::new(&radii, e, nu, f);
        let e_prime = e / (2.0 * (1.0 - nu * nu));
        let a = (3.0 * f * 0.5 / (4.0 * e_prime)).cbrt();
        assert!((c.major_semi_axis / a - 1.0).abs() < 1e-9);
        assert!((c.minor_semi_axis / a - 1.0).abs() < 1e-9);
        assert!((c.stiffness / (2.0 * e_prime * a) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn stiffness_is_the_derivative_of_the_load_approach_relation() {
        // K_H^-1 = d u0 / d F (Eq. 2.85), by a central difference of Eq. 2.84.
        let radii = ContactRadii {
            wheel_rolling: 0.45,
            wheel_transverse: f64::INFINITY,
            rail_longitudinal: f64::INFINITY,
            rail_transverse: 0.3,
        };
        let (e, nu, f) = (2.1e11, 0.3, 60e3);
        let modulus = e / (1.0 - nu * nu);
        let approach = |load: f64| {
            let c = HertzContact::new(&radii, e, nu, load);
            c.xi / (2.0 * c.effective_radius)
                * (3.0 * load * c.effective_radius / (2.0 * modulus)).powf(2.0 / 3.0)
        };
        let h = 1.0;
        let compliance = (approach(f + h) - approach(f - h)) / (2.0 * h);
        let c = HertzContact::new(&radii, e, nu, f);
        assert!((c.stiffness * compliance - 1.0).abs() < 1e-6);
        assert!(c.major_in_rolling_direction);
        assert!(c.major_semi_axis > c.minor_semi_axis);
    }
}

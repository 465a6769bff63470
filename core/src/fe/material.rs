//! The isotropic linear-elastic material of every finite element in the crate: the wheel's
//! axisymmetric elements (thesis 3.5.2.2, steel of 4.2) and the rail slice (2.4.3, the
//! rail steel of Table 4.2). Lame constants and the 6 x 6 elasticity matrix in Voigt
//! order (three normal strains, then three engineering shear strains) are computed here
//! once for both.

use crate::field::FieldError;
use serde::{Deserialize, Serialize};

/// Isotropic linear-elastic material.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub density: f64,
}

/// The thesis's steel.
impl Default for Material {
    fn default() -> Self {
        Self::steel()
    }
}

impl Material {
    /// The thesis's steel: E = 2.1e11 Pa, nu = 0.3, rho = 7850 kg/m^3 (4.2).
    pub fn steel() -> Self {
        Self {
            youngs_modulus: 2.1e11,
            poisson_ratio: 0.3,
            density: 7850.0,
        }
    }

    /// Lame's constants (lambda, mu) [Pa].
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.youngs_modulus, self.poisson_ratio);
        let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        let mu = e / (2.0 * (1.0 + nu));
        (lambda, mu)
    }

    /// Elasticity matrix for three normal strains followed by three engineering shear
    /// strains: (e_r, e_z, e_t, g_rz, g_rt, g_zt) of the axisymmetric element,
    /// (e_xx, e_yy, e_zz, g_xy, g_yz, g_zx) of the rail slice.
    pub fn elasticity(&self) -> [[f64; 6]; 6] {
        let (lambda, mu) = self.lame();
        let mut d = [[0.0; 6]; 6];
        for i in 0..3 {
            d[i][..3].fill(lambda);
            d[i][i] = lambda + 2.0 * mu;
            d[i + 3][i + 3] = mu;
        }
        d
    }

    /// Checks the constants; the error names the field.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.youngs_modulus.is_finite() && self.youngs_modulus > 0.0) {
            return Err(FieldError::new(
                "youngs_modulus",
                "must be a finite modulus > 0 Pa",
            ));
        }
        if !(self.poisson_ratio.is_finite() && (-0.99..0.499).contains(&self.poisson_ratio)) {
            return Err(FieldError::new(
                "poisson_ratio",
                "must lie in [-0.99, 0.499)",
            ));
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return Err(FieldError::new(
                "density",
                "must be a finite density > 0 kg/m^3",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elasticity_gives_the_uniaxial_modulus_and_the_shear_modulus() {
        let steel = Material::steel();
        let d = steel.elasticity();
        // Uniaxial stress: invert the normal block and read 1 / compliance_11 = E.
        let m = nalgebra::Matrix3::from_fn(|i, j| d[i][j]);
        let compliance = m.try_inverse().unwrap();
        assert!((1.0 / compliance[(0, 0)] / steel.youngs_modulus - 1.0).abs() < 1e-12);
        assert!((-compliance[(1, 0)] / compliance[(0, 0)] - steel.poisson_ratio).abs() < 1e-12);
        let g = steel.youngs_modulus / (2.0 * (1.0 + steel.poisson_ratio));
        for (i, row) in d.iter().enumerate().skip(3) {
            assert_eq!(row[i], g);
        }
    }

    #[test]
    fn out_of_range_constants_name_their_field() {
        let bad = Material {
            poisson_ratio: 0.5,
            ..Material::steel()
        };
        assert_eq!(bad.validate().unwrap_err().field, "poisson_ratio");
        let bad = Material {
            density: f64::NAN,
            ..Material::steel()
        };
        assert_eq!(bad.validate().unwrap_err().field, "density");
    }
}

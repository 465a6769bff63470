//! Modal analysis of an axisymmetric wheel section (thesis 3.5.2.2) and the modal
//! identification of 3.6: mesh, harmonic-independent assembly, per harmonic n = 0..N one
//! sparse Cholesky factorization of the shifted stiffness and a shift-invert Lanczos
//! solve, then for each mode the number of nodal diameters n (the harmonic itself), of
//! nodal circles m (sign changes of the axial amplitude along the inner web face, 3.6.3),
//! the class (axial, radial or circumferential from the tyre's motion), the damping of
//! Eq. 3.19 and the mass-normalised amplitudes at the ring radii (3.6.1) and at the
//! contact point, with the rotation of Eq. 3.18 (3.6.2).
//!
//! Amplitudes are those of the section at the angle where the mode's cos(n theta)
//! distribution peaks: for n >= 1 each mode exists twice (cos and sin, the same
//! frequency) and the pair is counted twice in mode numbers, as a 3D analysis does.
//! Modes are normalised to unit modal mass over the full 3D wheel.
//!
//! The work is split by job: `model` meshes the section, assembles the
//! harmonic-independent matrices and solves static load cases on them; `sweep` runs the
//! multi-harmonic eigen-solve (which modes lie below the cut, shift-invert Lanczos per
//! harmonic); `identify` names each mode; [`probes`] are the boundary points the
//! identification and the fatigue check read.

pub(crate) mod identify;
pub(crate) mod model;
pub mod probes;
mod sweep;
#[cfg(test)]
mod tests;

pub use model::WheelModel;
pub use probes::{BoundaryProbe, boundary_crossings, quadratic_edge_crossings};
pub use sweep::{Factorizations, HarmonicModes, ModalSolution};

use crate::field::FieldError;
use crate::mesh::{ElementShape, MeshError};
use crate::numerics::lanczos::LanczosError;
use crate::numerics::sparse::SparseError;
use serde::{Deserialize, Serialize};
use std::time::Duration;
use thiserror::Error;

/// Which modes to extract.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ModeSelection {
    /// The lowest `count` modes, each n >= 1 mode counted twice (N_m, 4.4: 48); a pair
    /// that straddles the count is kept whole.
    Lowest { count: usize },
    /// Every mode below a frequency [Hz].
    Below { frequency_hz: f64 },
}

/// Modal damping ratios of Eq. 3.19 by number of nodal diameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModalDamping {
    /// n = 0 (thesis: 1e-3).
    pub zero_diameters: f64,
    /// n = 1 (thesis: 1e-2).
    pub one_diameter: f64,
    /// n >= 2 (thesis: 1e-4).
    pub more_diameters: f64,
}

impl Default for ModalDamping {
    fn default() -> Self {
        Self {
            zero_diameters: 1e-3,
            one_diameter: 1e-2,
            more_diameters: 1e-4,
        }
    }
}

impl ModalDamping {
    /// Every ratio in [0, 1); the error names the field.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (field, value) in [
            ("zero_diameters", self.zero_diameters),
            ("one_diameter", self.one_diameter),
            ("more_diameters", self.more_diameters),
        ] {
            if !(value.is_finite() && (0.0..1.0).contains(&value)) {
                return Err(FieldError::new(
                    field,
                    format!("must be a damping ratio in [0, 1), got {value}"),
                ));
            }
        }
        Ok(())
    }

    pub fn ratio(&self, harmonic: u32) -> f64 {
        match harmonic {
            0 => self.zero_diameters,
            1 => self.one_diameter,
            _ => self.more_diameters,
        }
    }
}

/// Options of the modal analysis; defaults are the thesis's (3.3.2, 4.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModalOptions {
    /// Largest element size h [m] (7 mm).
    pub max_element_size: f64,
    /// Smallest triangle angle the mesher aims for [degrees].
    pub min_angle_deg: f64,
    /// The elements: "quadrilateral" (8-node quadrilaterals as the thesis's SOLID273,
    /// 6-node triangles where none fits; the default) or "triangle" (6-node triangles).
    pub element_shape: ElementShape,
    /// Harmonics 0..=max_harmonic are analysed (n_f = 12).
    pub max_harmonic: u32,
    pub modes: ModeSelection,
    pub damping: ModalDamping,
    /// Axial amplitudes below this fraction of the face's largest motion are zero when
    /// nodal circles are counted (tol_err of 3.6.3).
    pub nodal_tolerance: f64,
    /// Clamp the bore (3.5.2.2); unclamped only for checks.
    pub clamp_bore: bool,
}

impl Default for ModalOptions {
    fn default() -> Self {
        Self {
            max_element_size: 0.007,
            min_angle_deg: 25.0,
            element_shape: ElementShape::Quadrilateral,
            max_harmonic: 12,
            modes: ModeSelection::Lowest { count: 48 },
            damping: ModalDamping::default(),
            nodal_tolerance: 0.05,
            clamp_bore: true,
        }
    }
}

impl ModalOptions {
    /// Checks ranges; errors name the field within the `modal` table.
    pub fn validate(&self) -> Result<(), FieldError> {
        let h = self.max_element_size;
        if !(h.is_finite() && (1e-4..=0.1).contains(&h)) {
            return Err(FieldError::new(
                "max_element_size",
                format!("must be a length in [0.0001, 0.1] m, got {h}"),
            ));
        }
        if !(self.min_angle_deg.is_finite() && (0.0..=30.0).contains(&self.min_angle_deg)) {
            return Err(FieldError::new(
                "min_angle_deg",
                format!("must be in [0, 30] degrees, got {}", self.min_angle_deg),
            ));
        }
        if self.max_harmonic > 64 {
            return Err(FieldError::new(
                "max_harmonic",
                format!("must be in [0, 64], got {}", self.max_harmonic),
            ));
        }
        match self.modes {
            ModeSelection::Lowest { count } if !(1..=1000).contains(&count) => {
                return Err(FieldError::new(
                    "modes.lowest.count",
                    format!("must be in [1, 1000], got {count}"),
                ));
            }
            ModeSelection::Below { frequency_hz }
                if !(frequency_hz.is_finite() && frequency_hz > 0.0 && frequency_hz <= 1e5) =>
            {
                return Err(FieldError::new(
                    "modes.below.frequency_hz",
                    format!("must be in (0, 100000] Hz, got {frequency_hz}"),
                ));
            }
            _ => {}
        }
        self.damping.validate().map_err(|e| e.within("damping"))?;
        if !(self.nodal_tolerance.is_finite() && (0.0..1.0).contains(&self.nodal_tolerance)) {
            return Err(FieldError::new(
                "nodal_tolerance",
                format!("must be in [0, 1), got {}", self.nodal_tolerance),
            ));
        }
        Ok(())
    }
}

/// Dominant motion of the tyre in a mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeClass {
    Axial,
    Radial,
    Circumferential,
}

impl ModeClass {
    /// The class of the largest of the tyre's motion energies in (radial,
    /// circumferential, axial) order; ties go to circumferential, then axial.
    pub fn dominant(energy: [f64; 3]) -> Self {
        if energy[1] >= energy[0] && energy[1] >= energy[2] {
            Self::Circumferential
        } else if energy[2] >= energy[0] {
            Self::Axial
        } else {
            Self::Radial
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Axial => "axial",
            Self::Radial => "radial",
            Self::Circumferential => "circumferential",
        }
    }
}

/// Mass-normalised amplitudes at the contact point [m/sqrt(kg)] and the rotation about
/// the circumferential axis [rad/sqrt(kg)] (Eq. 3.18: d u_radial / d z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactAmplitudes {
    pub radial: f64,
    pub axial: f64,
    pub circumferential: f64,
    pub rotation: f64,
}

/// One identified mode (for n >= 1, one of a pair).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// 1-based mode number counting n >= 1 modes twice (of the first of the pair).
    pub number: usize,
    /// Nodal diameters n (the harmonic).
    pub nodal_diameters: u32,
    /// Nodal circles m.
    pub nodal_circles: usize,
    pub class: ModeClass,
    pub frequency_hz: f64,
    pub damping_ratio: f64,
    /// 2 for n >= 1 (cos and sin twins), 1 for n = 0.
    pub multiplicity: usize,
    pub contact: ContactAmplitudes,
    /// Axial amplitudes on the inner face at the ring radii r1..r6 [m/sqrt(kg)].
    pub rings: [f64; 6],
}

/// Time spent per stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimings {
    pub mesh: Duration,
    pub assembly: Duration,
    pub factorization: Duration,
    pub eigensolve: Duration,
    pub identification: Duration,
}

impl StageTimings {
    pub fn total(&self) -> Duration {
        self.mesh + self.assembly + self.factorization + self.eigensolve + self.identification
    }
}

/// Why a modal analysis failed.
#[derive(Debug, Error)]
pub enum ModalError {
    #[error("{0}")]
    Options(FieldError),
    #[error(
        "the mesh would have about {estimated} elements, more than the {cap} allowed per evaluation (a worker's --max-mesh-elements, a run's dispatch.max_mesh_elements); use larger elements (modal.max_element_size)"
    )]
    MeshTooLarge { estimated: usize, cap: usize },
    #[error("meshing the section failed: {0}")]
    Mesh(#[from] MeshError),
    #[error("sparse solver: {0}")]
    Sparse(#[from] SparseError),
    #[error("eigen-solver, harmonic {harmonic}: {source}")]
    Eigen { harmonic: u32, source: LanczosError },
    #[error("{0}")]
    Section(String),
}

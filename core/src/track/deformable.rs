//! The deformable cross-section track model (thesis 2.4.3-2.4.4): a slice of rail of length
//! L (default 0.01 m) on a continuous pad, a sleeper degree of freedom in each direction and
//! the ballast, connected end to end into an infinite periodic track.
//!
//! Per frequency: the slice's dynamic stiffness D = (I + iC) K - w^2 M (Eq. 2.38-2.40, with
//! the sleeper condensed onto the foot), the symmetric/antisymmetric split (Eq. 2.46-2.52)
//! and the linear eigenproblem in cosh(s) of Eq. 2.53; the right-going waves (|e^s| < 1),
//! k_n = i s_n / L, their left-going twins (Eq. 2.56-2.57), the point receptance Eq. 2.70,
//! the wave amplitudes A_n for a unit contact force (Eq. 2.69) and the spatially averaged
//! squared amplitudes of Eq. 2.72-2.74.
//!
//! Reduction (the "cross-section modes" of Gry and Gontier, thesis ref. [83]): the face dofs
//! are projected on a frequency-independent basis built once per track: the free waves of the
//! slice at a set of real wavenumbers (Eq. 2.53 with cosh s = cos(kL) is a real symmetric
//! eigenproblem) below a frequency limit (default 10 kHz, twice the analysis range), plus
//! the static responses to the pad loads, split into their in-plane (S) and longitudinal (A)
//! parts so the split of Eq. 2.53 survives the projection. About 70 basis vectors replace
//! the 2355 face dofs of the 10 mm mesh. The basis deliberately leaves out the local,
//! mesh-dependent indentation under a point force (the unreduced model's point receptance
//! grows without bound as the mesh is refined): that deformation is the Hertz contact
//! spring's (2.5.1). The tests compare the reduced and unreduced waves, the basis and mesh
//! convergence, and the Timoshenko beam.

use super::config::{SupportConfig, TrackConfig};
use super::slice::{Direction, RailSlice, SliceError, is_longitudinal};
use super::table::RailReceptance;
use crate::fe::material::Material;
use crate::field::FieldError;
use crate::geometry::Outline;
use crate::numerics::lanczos::{
    Lanczos, LanczosError, LanczosOptions, ShiftedPencil, SparsePencil,
};
use crate::numerics::sparse::SparseError;
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{Mat, c64};
use nalgebra::{DMatrix, SymmetricEigen};
use num_complex::Complex64;
use std::f64::consts::PI;

/// dB per neper: 20 log10(e).
const DB_PER_NEPER: f64 = 8.685_889_638_065_037;
/// Shift of the basis eigenproblems [rad^2/s^2]: the free longitudinal translation at zero
/// wavenumber has zero stiffness.
const BASIS_SHIFT: f64 = -(2.0 * PI * 10.0) * (2.0 * PI * 10.0);
/// Basis vectors whose mass-Gram eigenvalue falls below this fraction of the largest are
/// linearly dependent on the others and dropped.
const BASIS_RANK_TOLERANCE: f64 = 1e-10;

/// Options of the deformable model (the rail profile is given separately).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeformableOptions {
    /// Largest element of the cross-section mesh [m] (at most 10 mm).
    pub max_element_size: f64,
    /// Slice length L [m] (thesis 3.3.3: 0.01 m).
    pub slice_length: f64,
    /// Real wavenumbers [rad/m] at which the basis waves are taken.
    pub basis_wavenumbers: Vec<f64>,
    /// Waves per basis wavenumber (the lowest in frequency).
    pub basis_modes_per_wavenumber: usize,
    /// Basis waves above this frequency are not kept [Hz].
    pub basis_max_frequency_hz: f64,
    /// Lateral position of the wheel contact on the rail head [m] (0 = centre).
    pub contact_lateral_position: f64,
    /// Solve the waves for the track table at this many log-spaced frequencies per
    /// one-third-octave band and interpolate the receptances and decay rates to the
    /// analysis lines (linear in log frequency; `None`: solve on every line).
    pub receptance_points_per_band: Option<usize>,
}

impl Default for DeformableOptions {
    fn default() -> Self {
        Self {
            max_element_size: 0.01,
            slice_length: 0.01,
            basis_wavenumbers: vec![0.0, 4.0, 10.0, 20.0, 35.0, 55.0],
            basis_modes_per_wavenumber: 16,
            basis_max_frequency_hz: 10000.0,
            contact_lateral_position: 0.0,
            receptance_points_per_band: None,
        }
    }
}

/// Why the deformable model could not be built or solved.
#[derive(Debug, thiserror::Error)]
pub enum DeformableError {
    #[error("{0}")]
    Option(FieldError),
    #[error(transparent)]
    Slice(#[from] SliceError),
    #[error("rail basis: {0}")]
    Sparse(#[from] SparseError),
    #[error("rail basis: {0}")]
    Lanczos(#[from] LanczosError),
    #[error("the wave eigenproblem failed at {frequency_hz} Hz")]
    Eigen { frequency_hz: f64 },
}

impl DeformableOptions {
    pub fn validate(&self) -> Result<(), DeformableError> {
        let bad = |field: &str, message: String| {
            Err(DeformableError::Option(
                FieldError::new(field, message).within("track.deformable"),
            ))
        };
        if !(self.max_element_size >= 0.002 && self.max_element_size <= 0.05) {
            return bad(
                "max_element_size",
                format!("must be in [0.002, 0.05] m, got {}", self.max_element_size),
            );
        }
        if !(self.slice_length >= 1e-4 && self.slice_length <= 0.1) {
            return bad(
                "slice_length",
                format!("must be in [1e-4, 0.1] m, got {}", self.slice_length),
            );
        }
        if self.basis_wavenumbers.is_empty()
            || self
                .basis_wavenumbers
                .iter()
                .any(|k| !(*k >= 0.0 && k * self.slice_length < 3.0))
        {
            return bad(
                "basis_wavenumbers",
                "must be a non-empty list of wavenumbers k >= 0 with k L < 3".into(),
            );
        }
        if let Some(n) = self.receptance_points_per_band
            && !(2..=200).contains(&n)
        {
            return bad(
                "receptance_points_per_band",
                format!("must be in 2..=200 (or absent: every line), got {n}"),
            );
        }
        if !(1..=200).contains(&self.basis_modes_per_wavenumber) {
            return bad(
                "basis_modes_per_wavenumber",
                format!(
                    "must be in 1..=200, got {}",
                    self.basis_modes_per_wavenumber
                ),
            );
        }
        if !(self.basis_max_frequency_hz > 0.0 && self.basis_max_frequency_hz <= 1e5) {
            return bad(
                "basis_max_frequency_hz",
                format!(
                    "must be in (0, 1e5] Hz, got {}",
                    self.basis_max_frequency_hz
                ),
            );
        }
        if !self.contact_lateral_position.is_finite() {
            return bad("contact_lateral_position", "must be finite".into());
        }
        Ok(())
    }
}

/// One direction of the foundation with complex stiffnesses per unit length.
#[derive(Clone, Copy, Debug)]
struct Support {
    pad: Complex64,
    ballast: Complex64,
}

impl Support {
    fn new(s: &SupportConfig) -> Self {
        Self {
            pad: Complex64::new(s.pad_stiffness, s.pad_stiffness * s.pad_loss_factor),
            ballast: Complex64::new(
                s.ballast_stiffness,
                s.ballast_stiffness * s.ballast_loss_factor,
            ),
        }
    }
}

/// The reduced slice: every cross-section matrix projected on the basis, m x m, with the
/// in-plane basis vectors first (`in_plane` of them), then the longitudinal ones.
struct ReducedSlice {
    in_plane: usize,
    k0: Mat<f64>,
    k2: Mat<f64>,
    m0: Mat<f64>,
    k1_sym: Mat<f64>,
    k1_skew: Mat<f64>,
    pad: [Mat<f64>; 2],
    pad_distribution: [Vec<f64>; 2],
    contact: [Vec<f64>; 2],
    /// The section loads of [`WaveSolution::section_receptance`], vertical and lateral.
    section: [Vec<f64>; 2],
    /// The least-squares rotation read-out of [`RailSlice::twist_load`].
    twist: Vec<f64>,
}

/// The deformable track, ready to be solved at any frequency.
pub struct DeformableTrack {
    pub slice: RailSlice,
    /// Basis (face dofs x m), in-plane vectors first.
    pub basis: Mat<f64>,
    reduced: ReducedSlice,
    slice_length: f64,
    rail_loss_factor: f64,
    sleeper_mass: f64,
    supports: [Support; 2],
}

/// The waves and responses at one frequency.
#[derive(Clone, Debug)]
pub struct WaveSolution {
    pub frequency_hz: f64,
    /// k_n of the right-going waves (Re k >= 0 propagating to +z, Im k < 0 decaying).
    pub wavenumbers: Vec<Complex64>,
    /// Wave shapes in reduced coordinates (m x waves).
    pub shapes: Mat<c64>,
    /// A_n for a unit contact force, vertical and lateral (Eq. 2.69).
    pub amplitudes: [Vec<Complex64>; 2],
    /// Contact-point displacement of each wave shape, vertical and lateral.
    pub contact_shapes: [Vec<Complex64>; 2],
    /// Sleeper displacement of each wave shape, vertical and lateral.
    pub sleeper_shapes: [Vec<Complex64>; 2],
    /// Point and cross receptances at the contact (Eq. 2.70).
    pub receptance: RailReceptance,
}

/// The right-going waves at one frequency and the factorized force matrix of Eq. 2.69.
struct Waves {
    wavenumbers: Vec<Complex64>,
    shapes: Mat<c64>,
    force: PartialPivLu<c64>,
    /// Sleeper displacement per pad-weighted rail displacement, vertical and lateral.
    sleeper_gain: [c64; 2],
}

impl Waves {
    /// Wave amplitudes for the two reduced load vectors `loads` (m x 2) and the 2 x 2
    /// receptance read with the same vectors (response `loads[r]^T u` to force `loads[f]`).
    fn response(&self, loads: &[Vec<f64>; 2]) -> (Mat<c64>, Vec<Vec<Complex64>>, RailReceptance) {
        let m = self.shapes.nrows();
        let load = Mat::<c64>::from_fn(m, 2, |i, d| c64::from(loads[d][i]));
        let amplitude = self.force.solve(&load);
        let projected: Vec<Vec<Complex64>> = loads
            .iter()
            .map(|g| {
                (0..self.shapes.ncols())
                    .map(|n| (0..m).map(|i| g[i] * self.shapes[(i, n)]).sum())
                    .collect()
            })
            .collect();
        let receptance_of = |out: usize, force: usize| -> Complex64 {
            (0..self.shapes.ncols())
                .map(|n| projected[out][n] * amplitude[(n, force)])
                .sum()
        };
        let receptance = RailReceptance {
            vertical: receptance_of(0, 0),
            lateral: receptance_of(1, 1),
            cross: receptance_of(0, 1),
        };
        (amplitude, projected, receptance)
    }

    /// The responses read with the reduced vectors `reads` to the reduced load `load`.
    fn read<const N: usize>(&self, load: &[f64], reads: [&[f64]; N]) -> [Complex64; N] {
        let m = self.shapes.nrows();
        let load = Mat::<c64>::from_fn(m, 1, |i, _| c64::from(load[i]));
        let amplitude = self.force.solve(&load);
        reads.map(|g| {
            (0..self.shapes.ncols())
                .map(|n| {
                    let shape: c64 = (0..m).map(|i| g[i] * self.shapes[(i, n)]).sum();
                    shape * amplitude[(n, 0)]
                })
                .sum()
        })
    }
}

/// The lateral motion of the loaded section per unit lateral force at the head [m/N, rad/N].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionMotion {
    /// Lateral displacement of the head at the load.
    pub head: Complex64,
    /// Mass-weighted mean lateral displacement of the section.
    pub mean: Complex64,
    /// Rotation of the section (counter-clockwise positive, x lateral, y up).
    pub twist: Complex64,
    /// Height of the load point above the centroid [m].
    pub head_above_centroid: f64,
}

impl SectionMotion {
    /// The head's lateral displacement if the section moved rigidly.
    pub fn rigid_head(&self) -> Complex64 {
        self.mean - self.twist * self.head_above_centroid
    }

    /// What the section's distortion adds at the head.
    pub fn distortion(&self) -> Complex64 {
        self.head - self.rigid_head()
    }
}

impl WaveSolution {
    /// Decay rate of wave n [dB/m].
    pub fn decay_db_per_m(&self, n: usize) -> f64 {
        -DB_PER_NEPER * self.wavenumbers[n].im
    }

    /// Spatially averaged squared amplitude of wave n for a unit force in `force`, over a
    /// length `length` (Eq. 2.74): |A_n|^2 / (delta_n L), delta_n the decay [Np/m].
    pub fn mean_square_amplitude(&self, n: usize, force: Direction, length: f64) -> f64 {
        let a = self.amplitudes[force_index(force)][n];
        a.norm_sqr() / (-self.wavenumbers[n].im * length)
    }

    /// Rail head displacement in `response` at distance `z` >= 0 from a unit contact force
    /// in `force` (Eq. 2.59) [m/N].
    pub fn transfer_receptance(&self, response: Direction, force: Direction, z: f64) -> Complex64 {
        let (r, f) = (force_index(response), force_index(force));
        (0..self.wavenumbers.len())
            .map(|n| {
                self.amplitudes[f][n]
                    * self.contact_shapes[r][n]
                    * (-Complex64::i() * self.wavenumbers[n] * z).exp()
            })
            .sum()
    }

    /// Track decay rate [dB/m] of the rail head response in `direction` for a force in the
    /// same direction: 10 log10(e^2) |u(0)|^2 / int_0^inf |u(z)|^2 dz, the continuous form
    /// of the EN 15461 / ISO 3095 estimate, with u(z) = sum_n A_n Psi_n exp(-i k_n z)
    /// integrated exactly.
    pub fn track_decay_db_per_m(&self, direction: Direction) -> f64 {
        let d = force_index(direction);
        let b: Vec<Complex64> = (0..self.wavenumbers.len())
            .map(|n| self.amplitudes[d][n] * self.contact_shapes[d][n])
            .collect();
        let at_zero: Complex64 = b.iter().sum();
        let mut integral = Complex64::new(0.0, 0.0);
        for (n, bn) in b.iter().enumerate() {
            for (m, bm) in b.iter().enumerate() {
                let dk = self.wavenumbers[n] - self.wavenumbers[m].conj();
                integral += bn * bm.conj() / (Complex64::i() * dk);
            }
        }
        0.5 * DB_PER_NEPER * at_zero.norm_sqr() / integral.re
    }
}

fn force_index(direction: Direction) -> usize {
    match direction {
        Direction::Vertical => 0,
        Direction::Lateral => 1,
    }
}

impl DeformableTrack {
    /// Builds the slice of `outline` and its reduced basis for `track`'s material and
    /// foundation.
    pub fn new(
        track: &TrackConfig,
        outline: &Outline,
        options: &DeformableOptions,
    ) -> Result<Self, DeformableError> {
        Self::build(track, outline, options, true)
    }

    /// The same model without the reduction (every face dof kept): for validation; slow
    /// for fine meshes.
    pub fn unreduced(
        track: &TrackConfig,
        outline: &Outline,
        options: &DeformableOptions,
    ) -> Result<Self, DeformableError> {
        Self::build(track, outline, options, false)
    }

    fn build(
        track: &TrackConfig,
        outline: &Outline,
        options: &DeformableOptions,
        reduced: bool,
    ) -> Result<Self, DeformableError> {
        track.validate().map_err(DeformableError::Option)?;
        options.validate()?;
        let material = Material {
            youngs_modulus: track.rail.youngs_modulus,
            poisson_ratio: track.rail.poisson_ratio,
            density: track.rail.density,
        };
        let slice = RailSlice::new(
            outline,
            options.max_element_size,
            &material,
            options.contact_lateral_position,
        )?;
        let supports = [
            Support::new(&track.foundation.vertical),
            Support::new(&track.foundation.lateral),
        ];
        let basis = if reduced {
            build_basis(&slice, options, &supports)?
        } else {
            identity_basis(&slice)
        };
        let reduced = reduce(&slice, &basis);
        Ok(Self {
            slice,
            basis,
            reduced,
            slice_length: options.slice_length,
            rail_loss_factor: track.rail.loss_factor,
            sleeper_mass: track.foundation.sleeper_mass_per_length,
            supports,
        })
    }

    /// Size of the reduced problem (waves per frequency).
    pub fn reduced_size(&self) -> usize {
        self.basis.ncols()
    }

    /// Dofs of one face of the unreduced slice.
    pub fn full_size(&self) -> usize {
        self.slice.face_dofs()
    }

    /// The waves, receptances and amplitudes at `frequency_hz`.
    pub fn solve(&self, frequency_hz: f64) -> Result<WaveSolution, DeformableError> {
        let waves = self.waves(frequency_hz)?;
        let r = &self.reduced;
        let (amplitude, contact_shapes, receptance) = waves.response(&r.contact);
        let m = self.reduced_size();
        let sleeper_shapes = [0, 1].map(|d| {
            (0..m)
                .map(|n| {
                    let us: c64 = (0..r.in_plane)
                        .map(|i| r.pad_distribution[d][i] * waves.shapes[(i, n)])
                        .sum();
                    waves.sleeper_gain[d] * us
                })
                .collect()
        });
        let amplitudes = [0, 1].map(|d| (0..m).map(|n| amplitude[(n, d)]).collect());
        Ok(WaveSolution {
            frequency_hz,
            wavenumbers: waves.wavenumbers,
            shapes: waves.shapes,
            amplitudes,
            contact_shapes: contact_shapes.try_into().expect("two directions"),
            sleeper_shapes,
            receptance,
        })
    }

    /// The receptances of the section as a beam at `frequency_hz`: the force spread over
    /// the section in proportion to its mass (a resultant through the centroid) and the
    /// response read as the mass-weighted mean displacement, the degree of freedom of a
    /// beam model. Free of the local indentation and of the roll about the foot that a
    /// force on the head adds; for comparisons with the Timoshenko beam.
    pub fn section_receptance(&self, frequency_hz: f64) -> Result<RailReceptance, DeformableError> {
        let waves = self.waves(frequency_hz)?;
        Ok(waves.response(&self.reduced.section).2)
    }

    /// The lateral motion of the section under a unit lateral force at the contact, split
    /// into the rigid motion of the section (its mass-weighted mean displacement and
    /// least-squares twist) and what is left at the head, the section's distortion.
    pub fn lateral_head_motion(&self, frequency_hz: f64) -> Result<SectionMotion, DeformableError> {
        let waves = self.waves(frequency_hz)?;
        let r = &self.reduced;
        let lateral = force_index(Direction::Lateral);
        let [head, mean, twist] = waves.read(
            &r.contact[lateral],
            [&r.contact[lateral], &r.section[lateral], &r.twist],
        );
        Ok(SectionMotion {
            head,
            mean,
            twist,
            head_above_centroid: self.slice.contact_height() - self.slice.centroid()[1],
        })
    }

    /// The right-going waves of Eq. 2.53 at `frequency_hz` and the force matrix of Eq. 2.69.
    fn waves(&self, frequency_hz: f64) -> Result<Waves, DeformableError> {
        let omega = 2.0 * PI * frequency_hz;
        let r = &self.reduced;
        let m = self.reduced_size();
        let l = self.slice_length;
        let h = 0.5 * l;
        let stiffness = c64::new(1.0, self.rail_loss_factor);
        let w2 = omega * omega;
        // Face blocks P (= D_LL without its S-A part) and Q (= D_LR without its S-A part).
        let mut p = Mat::<c64>::from_fn(m, m, |i, j| {
            stiffness * (l / 3.0 * r.k0[(i, j)] + r.k2[(i, j)] / l)
                - c64::from(w2 * l / 3.0 * r.m0[(i, j)])
        });
        let q = Mat::<c64>::from_fn(m, m, |i, j| {
            stiffness * (l / 6.0 * r.k0[(i, j)] - r.k2[(i, j)] / l)
                - c64::from(w2 * l / 6.0 * r.m0[(i, j)])
        });
        // Pad and sleeper, condensed per face: D_ss = h (k_p + k_b - w^2 m_s),
        // D_fs = -h k_p g, added h k_p P_pad - D_fs D_ss^-1 D_sf.
        let mut sleeper_gain = [c64::new(0.0, 0.0); 2];
        for (d, (support, gain)) in self.supports.iter().zip(&mut sleeper_gain).enumerate() {
            let dss = h * (support.pad + support.ballast - w2 * self.sleeper_mass);
            let coupling = h * support.pad;
            *gain = coupling / dss;
            let g = &r.pad_distribution[d];
            for j in 0..m {
                for i in 0..m {
                    p[(i, j)] +=
                        coupling * r.pad[d][(i, j)] - coupling * coupling / dss * g[i] * g[j];
                }
            }
        }
        let mp = r.in_plane;
        let half = stiffness * 0.5;
        // S-A blocks: D_LL^SA = -K1sym/2, D_RR^SA = +K1sym/2, D_LR^SA = +J/2, D_LR^AS = -J^T/2.
        let mut d_ll = p.clone();
        let mut d_rr = p.clone();
        let mut d_lr = q.clone();
        for i in 0..m {
            for j in 0..m {
                if (i < mp) != (j < mp) {
                    let sym = half * r.k1_sym[(i, j)];
                    d_ll[(i, j)] -= sym;
                    d_rr[(i, j)] += sym;
                    let skew = half * r.k1_skew[(i, j)];
                    d_lr[(i, j)] += if i < mp { skew } else { -skew };
                }
            }
        }
        let d_rl = d_lr.transpose().to_owned();
        // Eq. 2.53: (A + cosh(s) B) q' = 0 with A = [D_LL^SS, D_LR^SA; -D_LR^AS, D_LL^AA],
        // B = D_LR; solved as the standard problem -B^-1 A q' = cosh(s) q'.
        let mut a = p;
        for i in 0..m {
            for j in 0..m {
                if (i < mp) != (j < mp) {
                    a[(i, j)] = if i < mp { d_lr[(i, j)] } else { -d_lr[(i, j)] };
                }
            }
        }
        let lu = d_lr.partial_piv_lu();
        let c = -lu.solve(&a);
        let eigen = c
            .eigen()
            .map_err(|_| DeformableError::Eigen { frequency_hz })?;
        let values = eigen.S().column_vector();
        let vectors = eigen.U();
        let one = c64::new(1.0, 0.0);
        let mut wavenumbers = Vec::with_capacity(m);
        let mut steps = Vec::with_capacity(m);
        let mut shapes = Mat::<c64>::zeros(m, m);
        for n in 0..m {
            let lambda = values[n];
            let root = (lambda * lambda - one).sqrt();
            let (r1, r2) = (lambda + root, lambda - root);
            let step = if r1.norm() < r2.norm() { r1 } else { r2 };
            let s = step.ln();
            let sinh = 0.5 * (step - one / step);
            let mut norm = 0.0;
            for i in 0..m {
                let v = vectors[(i, n)] / if i < mp { lambda + one } else { sinh };
                shapes[(i, n)] = v;
                norm += v.norm_sqr();
            }
            let norm = norm.sqrt();
            for i in 0..m {
                shapes[(i, n)] /= c64::from(norm);
            }
            wavenumbers.push(Complex64::i() * s / l);
            steps.push(step);
        }
        // Left-going twins: the longitudinal rows change sign (Eq. 2.56-2.57).
        let mirrored = Mat::<c64>::from_fn(m, m, |i, n| {
            if i < mp {
                shapes[(i, n)]
            } else {
                -shapes[(i, n)]
            }
        });
        let shifted = Mat::<c64>::from_fn(m, m, |i, n| shapes[(i, n)] * steps[n]);
        let mirrored_shifted = Mat::<c64>::from_fn(m, m, |i, n| mirrored[(i, n)] * steps[n]);
        // Eq. 2.69: F = (D_LL Psi + D_LR Psi' + D_RL Psi*' Psi*^-1 Psi + D_RR Psi) A.
        let transfer = mirrored.partial_piv_lu().solve(&shapes);
        let force = &d_ll * &shapes
            + &d_lr * &shifted
            + &d_rl * (&mirrored_shifted * &transfer)
            + &d_rr * &shapes;
        Ok(Waves {
            wavenumbers,
            shapes,
            force: force.partial_piv_lu(),
            sleeper_gain,
        })
    }

    /// Normal displacement at the surface points of [`RailSlice::surface`] per reduced
    /// coordinate (points x m).
    pub fn surface_basis(
        &self,
        interpolation: &[[(usize, f64); 3]],
        normals: &[[f64; 2]],
    ) -> Mat<f64> {
        Mat::<f64>::from_fn(interpolation.len(), self.reduced_size(), |p, j| {
            interpolation[p]
                .iter()
                .map(|&(node, w)| {
                    w * (normals[p][0] * self.basis[(3 * node, j)]
                        + normals[p][1] * self.basis[(3 * node + 1, j)])
                })
                .sum()
        })
    }
}

/// Free waves at the basis wavenumbers and static responses, split into S and A parts and
/// mass-orthonormalised.
fn build_basis(
    slice: &RailSlice,
    options: &DeformableOptions,
    supports: &[Support; 2],
) -> Result<Mat<f64>, DeformableError> {
    let pattern = &slice.pattern;
    let l = options.slice_length;
    let h = 0.5 * l;
    let analysis = pattern.analyse()?;
    let omega_max = 2.0 * PI * options.basis_max_frequency_hz;
    let mut raw: Vec<Vec<f64>> = Vec::new();
    for &k in &options.basis_wavenumbers {
        let (c, s) = ((k * l).cos(), (k * l).sin());
        // Eq. 2.53 at cosh(s) = cos(kL), rows and columns of the longitudinal dofs scaled
        // by tan(kL/2): the symmetric K~ = P + c Q + (sin(kL)/2) J, M~ = L (1/3 + c/6) M0.
        let mut stiffness = pattern.zeros();
        let mut mass = pattern.zeros();
        for i in 0..stiffness.len() {
            stiffness[i] = l / 3.0 * slice.k0[i]
                + slice.k2[i] / l
                + c * (l / 6.0 * slice.k0[i] - slice.k2[i] / l)
                + 0.5 * s * slice.k1_skew[i]
                + h * (supports[0].pad.re * slice.pad_matrix[0][i]
                    + supports[1].pad.re * slice.pad_matrix[1][i]);
            mass[i] = l * (1.0 / 3.0 + c / 6.0) * slice.m0[i];
            stiffness[i] -= BASIS_SHIFT * mass[i];
        }
        let factor = pattern.factorize(&analysis, &stiffness)?;
        let pencil = SparsePencil {
            pattern,
            mass: &mass,
            factor: &factor,
        };
        let mut lanczos = Lanczos::new(BASIS_SHIFT, LanczosOptions::default());
        let pairs = lanczos.smallest(&pencil, options.basis_modes_per_wavenumber)?;
        for (value, vector) in pairs.values.iter().zip(pairs.vectors) {
            if *value <= omega_max * omega_max {
                raw.push(vector);
            }
        }
        for load in &slice.pad_distribution {
            let mut x = load.clone();
            pencil.solve(&mut x);
            raw.push(x);
        }
    }
    let in_plane = orthonormal_part(slice, &raw, false);
    let longitudinal = orthonormal_part(slice, &raw, true);
    let n = slice.face_dofs();
    let m = in_plane.len() + longitudinal.len();
    Ok(Mat::<f64>::from_fn(n, m, |i, j| {
        if j < in_plane.len() {
            in_plane[j][i]
        } else {
            longitudinal[j - in_plane.len()][i]
        }
    }))
}

/// The identity basis, in-plane dofs first: the unreduced model.
fn identity_basis(slice: &RailSlice) -> Mat<f64> {
    let n = slice.face_dofs();
    let order: Vec<usize> = (0..n)
        .filter(|&i| !is_longitudinal(i))
        .chain((0..n).filter(|&i| is_longitudinal(i)))
        .collect();
    Mat::<f64>::from_fn(n, n, |i, j| if order[j] == i { 1.0 } else { 0.0 })
}

/// The in-plane (or longitudinal) parts of `raw`, mass-orthonormalised, dependent ones
/// dropped.
fn orthonormal_part(slice: &RailSlice, raw: &[Vec<f64>], longitudinal: bool) -> Vec<Vec<f64>> {
    let parts: Vec<Vec<f64>> = raw
        .iter()
        .map(|v| {
            v.iter()
                .enumerate()
                .map(|(i, x)| {
                    if is_longitudinal(i) == longitudinal {
                        *x
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    // Each part scaled to unit mass norm first, so that the rank test compares shapes,
    // not the sizes of static displacements and mass-normalised waves.
    let mut scaled = Vec::with_capacity(parts.len());
    let mut mass_parts = Vec::with_capacity(parts.len());
    for mut v in parts {
        let mut y = vec![0.0; v.len()];
        slice.pattern.multiply(&slice.m0, &v, &mut y);
        let norm = dot(&v, &y).sqrt();
        if norm > 0.0 {
            v.iter_mut().for_each(|x| *x /= norm);
            y.iter_mut().for_each(|x| *x /= norm);
            scaled.push(v);
            mass_parts.push(y);
        }
    }
    let parts = scaled;
    if parts.is_empty() {
        return Vec::new();
    }
    let count = parts.len();
    let gram = DMatrix::from_fn(count, count, |i, j| dot(&parts[i], &mass_parts[j]));
    let eigen = SymmetricEigen::new(gram);
    let largest = eigen.eigenvalues.iter().copied().fold(0.0, f64::max);
    let mut basis = Vec::new();
    for (k, &value) in eigen.eigenvalues.iter().enumerate() {
        if value > BASIS_RANK_TOLERANCE * largest {
            let mut v = vec![0.0; parts[0].len()];
            for (j, part) in parts.iter().enumerate() {
                let weight = eigen.eigenvectors[(j, k)] / value.sqrt();
                for (vi, pi) in v.iter_mut().zip(part) {
                    *vi += weight * pi;
                }
            }
            basis.push(v);
        }
    }
    basis
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Projects every cross-section matrix on the basis.
fn reduce(slice: &RailSlice, phi: &Mat<f64>) -> ReducedSlice {
    let (n, m) = (phi.nrows(), phi.ncols());
    let in_plane = (0..m)
        .take_while(|&j| (0..n).all(|i| !is_longitudinal(i) || phi[(i, j)] == 0.0))
        .count();
    let project = |values: &[f64]| -> Mat<f64> {
        let mut product = Mat::<f64>::zeros(n, m);
        let mut x = vec![0.0; n];
        let mut y = vec![0.0; n];
        for j in 0..m {
            for i in 0..n {
                x[i] = phi[(i, j)];
            }
            slice.pattern.multiply(values, &x, &mut y);
            for i in 0..n {
                product[(i, j)] = y[i];
            }
        }
        phi.transpose() * &product
    };
    let project_vector = |v: &[f64]| -> Vec<f64> {
        (0..m)
            .map(|j| (0..n).map(|i| phi[(i, j)] * v[i]).sum())
            .collect()
    };
    ReducedSlice {
        in_plane,
        k0: project(&slice.k0),
        k2: project(&slice.k2),
        m0: project(&slice.m0),
        k1_sym: project(&slice.k1_sym),
        k1_skew: project(&slice.k1_skew),
        pad: [project(&slice.pad_matrix[0]), project(&slice.pad_matrix[1])],
        pad_distribution: [
            project_vector(&slice.pad_distribution[0]),
            project_vector(&slice.pad_distribution[1]),
        ],
        contact: [
            project_vector(&slice.contact_load(Direction::Vertical)),
            project_vector(&slice.contact_load(Direction::Lateral)),
        ],
        section: [
            project_vector(&slice.section_load(Direction::Vertical)),
            project_vector(&slice.section_load(Direction::Lateral)),
        ],
        twist: project_vector(&slice.twist_load()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::TimoshenkoTrack;
    use crate::track::rail_profile::RailProfile;

    fn db(x: Complex64) -> f64 {
        20.0 * x.norm().log10()
    }

    fn model(options: &DeformableOptions) -> DeformableTrack {
        let outline = RailProfile::uic54().outline().unwrap();
        DeformableTrack::new(&TrackConfig::default(), &outline, options).unwrap()
    }

    #[test]
    fn reduced_waves_carry_the_response_of_the_unreduced_model() {
        // The thesis's coarse 40 mm mesh keeps the unreduced problem small (about 700 face
        // dofs). Away from the load only the propagating waves remain, so the transfer
        // receptance 1 m from the force compares the two models without the local
        // indentation under the point force that the reduced basis leaves out.
        let options = DeformableOptions {
            max_element_size: 0.04,
            ..DeformableOptions::default()
        };
        let outline = RailProfile::uic54().outline().unwrap();
        let track = TrackConfig::default();
        let reduced = DeformableTrack::new(&track, &outline, &options).unwrap();
        let full = DeformableTrack::unreduced(&track, &outline, &options).unwrap();
        assert!(reduced.reduced_size() * 5 < full.reduced_size());
        for f in [200.0, 1500.0, 3000.0] {
            let (r, u) = (reduced.solve(f).unwrap(), full.solve(f).unwrap());
            for d in Direction::BOTH {
                let (hr, hu) = (
                    r.transfer_receptance(d, d, 1.0),
                    u.transfer_receptance(d, d, 1.0),
                );
                let diff = db(hr) - db(hu);
                assert!(diff.abs() < 0.5, "{f} Hz {d:?}: {diff:+.2} dB");
            }
        }
    }

    #[test]
    fn vertical_receptance_agrees_with_the_timoshenko_beam_away_from_the_pad_resonance() {
        // Same rail (the profile's E I matches Table 4.2's) and foundation. Between the
        // anti-resonance near 550 Hz and the rail-on-pad resonance near
        // sqrt(k_p / m_r) / 2 pi = 1 kHz the flexible foot softens the pad and the models
        // part by up to 2.7 dB (docs/validation.md); below and above they agree.
        let deformable = model(&DeformableOptions::default());
        let beam = TimoshenkoTrack::new(&TrackConfig::default()).unwrap();
        let mut worst: f64 = 0.0;
        for f in (50..=500)
            .step_by(25)
            .chain((1300..=3000).step_by(100))
            .map(f64::from)
        {
            let diff = db(deformable.solve(f).unwrap().receptance.vertical)
                - db(beam.receptance(f).vertical);
            worst = worst.max(diff.abs());
        }
        assert!(worst < 1.5, "largest difference {worst:.2} dB");
    }

    #[test]
    fn section_receptances_agree_with_the_timoshenko_beam_away_from_the_lateral_resonance() {
        // The beam's degree of freedom: a force spread over the section in proportion to
        // its mass and the mass-weighted mean displacement (no head indentation, no roll
        // from a head force). Vertical: within 1.1 dB from 50 Hz to 3 kHz, the pad
        // resonance included. Lateral: the pad's force at the foot bottom, 77.5 mm below the
        // centroid, still twists the section against the pad and the foot's own
        // flexibility, which lowers the lateral resonance from about 320 Hz (beam) to 240 Hz
        // (the beam that bends and twists follows it, `lateral_torsional`); below 100 Hz
        // and above 540 Hz the two agree within 1.5 dB (docs/validation.md).
        let deformable = model(&DeformableOptions::default());
        let beam = TimoshenkoTrack::new(&TrackConfig::default()).unwrap();
        let (mut vertical, mut lateral): (f64, f64) = (0.0, 0.0);
        for f in (50..=3000).step_by(25).map(f64::from) {
            let section = deformable.section_receptance(f).unwrap();
            let b = beam.receptance(f);
            vertical = vertical.max((db(section.vertical) - db(b.vertical)).abs());
            if !(100.0..540.0).contains(&f) {
                lateral = lateral.max((db(section.lateral) - db(b.lateral)).abs());
            }
        }
        assert!(
            vertical < 1.1,
            "vertical: largest difference {vertical:.2} dB"
        );
        assert!(lateral < 1.5, "lateral: largest difference {lateral:.2} dB");
    }

    #[test]
    fn mesh_and_basis_convergence() {
        let reference = model(&DeformableOptions::default());
        let finer = model(&DeformableOptions {
            max_element_size: 0.007,
            ..DeformableOptions::default()
        });
        let richer = model(&DeformableOptions {
            basis_max_frequency_hz: 14000.0,
            basis_modes_per_wavenumber: 24,
            ..DeformableOptions::default()
        });
        for f in [100.0, 500.0, 1000.0, 2000.0, 3000.0, 4000.0, 5000.0] {
            let r = reference.solve(f).unwrap().receptance;
            let m = finer.solve(f).unwrap().receptance;
            let b = richer.solve(f).unwrap().receptance;
            for (name, x, y, z) in [
                ("vertical", r.vertical, m.vertical, b.vertical),
                ("lateral", r.lateral, m.lateral, b.lateral),
            ] {
                let mesh = db(y) - db(x);
                let basis = db(z) - db(x);
                assert!(mesh.abs() < 0.2, "{f} Hz {name}: mesh {mesh:+.3} dB");
                assert!(basis.abs() < 0.5, "{f} Hz {name}: basis {basis:+.3} dB");
            }
        }
    }

    #[test]
    fn free_rail_bending_wavenumbers_match_beam_theory() {
        // A practically free rail (pad and ballast 1 N/m^2, little damping): at 100 Hz the
        // least decaying in-plane waves are vertical and lateral bending, whose wavenumbers
        // are (rho A w^2 / E I)^(1/4) with the profile's own section properties.
        let mut track = TrackConfig::default();
        track.rail.loss_factor = 1e-4;
        for support in [
            &mut track.foundation.vertical,
            &mut track.foundation.lateral,
        ] {
            support.pad_stiffness = 1.0;
            support.ballast_stiffness = 1.0;
        }
        let outline = RailProfile::uic54().outline().unwrap();
        let props = outline.properties();
        let model = DeformableTrack::new(&track, &outline, &DeformableOptions::default()).unwrap();
        let f = 100.0;
        let waves = model.solve(f).unwrap();
        let omega = 2.0 * PI * f;
        let bending = |i: f64| (7850.0 * props.area * omega * omega / (2.1e11 * i)).powf(0.25);
        for (name, expected) in [
            ("vertical", bending(props.second_moment_x)),
            ("lateral", bending(props.second_moment_y)),
        ] {
            let closest = waves
                .wavenumbers
                .iter()
                .filter(|k| k.im.abs() < 0.01 * k.re.abs())
                .map(|k| k.re.abs())
                .min_by(|a, b| (a - expected).abs().total_cmp(&(b - expected).abs()))
                .unwrap();
            let error = closest / expected - 1.0;
            assert!(
                error.abs() < 0.02,
                "{name}: {closest} vs {expected} ({error:+.4})"
            );
        }
    }

    #[test]
    fn averaged_squared_response_of_eq_2_72_matches_the_exact_integral() {
        // Eq. 2.72-2.74 drop the cross terms between waves; where one wave carries the
        // response (2 kHz, vertical) the sum equals (2 / L) int_0^inf |u|^2 dz.
        let deformable = model(&DeformableOptions::default());
        let w = deformable.solve(2000.0).unwrap();
        let length = 10.0;
        let d = Direction::Vertical;
        let approximate: f64 = (0..w.wavenumbers.len())
            .map(|n| w.contact_shapes[0][n].norm_sqr() * w.mean_square_amplitude(n, d, length))
            .sum();
        // The exact integral from the decay-rate formula: int |u|^2 = 8.686/2 |u(0)|^2 / DR.
        let at_zero = w.receptance.vertical.norm_sqr();
        let exact = 2.0 / length * 0.5 * DB_PER_NEPER * at_zero / w.track_decay_db_per_m(d);
        let diff = 10.0 * (approximate / exact).log10();
        assert!(diff.abs() < 1.0, "{diff:+.2} dB");
    }

    #[test]
    fn symmetric_rail_is_passive_and_has_no_cross_receptance() {
        let deformable = model(&DeformableOptions::default());
        for f in [63.0, 400.0, 1600.0, 4000.0] {
            let w = deformable.solve(f).unwrap();
            let r = w.receptance;
            // The mesh is not exactly mirror-symmetric: the cross term is 60 dB down, not 0.
            assert!(
                r.cross.norm() < 1e-3 * r.vertical.norm(),
                "{f}: {:?}",
                r.cross
            );
            // exp(i w t): a passive point receptance has Im H <= 0.
            assert!(r.vertical.im < 0.0 && r.lateral.im < 0.0, "{f}: {r:?}");
            for d in Direction::BOTH {
                let decay = w.track_decay_db_per_m(d);
                assert!(decay.is_finite() && decay > 0.0, "{f} {d:?}: {decay}");
            }
            // Every kept wave decays away from the load.
            assert!(w.wavenumbers.iter().all(|k| k.im < 0.0));
        }
    }
}

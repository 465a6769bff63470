//! EN 13979-1 high-cycle fatigue check of a wheel section (thesis 3.4, Eq. 3.2): the
//! death-penalty constraint of the optimisation.
//!
//! Three load cases with P the half axle load (60 kN by default): straight track
//! Fz = 1.25 P on the rolling circle; curve Fz = 1.25 P towards the flange and
//! Fy2 = 0.7 P on the flange flank; switches Fz = 1.25 P towards the field side and
//! Fy3 = 0.42 P on the back of the flange. The loads act at angle 0 and are spread over a
//! small patch (uniform over `patch_half_length` each way along the section boundary and
//! along the circumference), then decomposed into circumferential harmonics: harmonic n
//! carries `F sinc(n beta)` with `beta` the patch's half angle. Each harmonic is one static
//! solve on the modal analysis's mesh and factorization, all cases at once; nodal
//! stresses (averaged over the elements sharing a node) are summed over the harmonics at
//! `angles` positions around a full turn.
//!
//! Criterion: at each node of the web (between the hub radius and the inner tyre radius)
//! sigma_max is the largest principal stress over all cases and angles, sigma_min the
//! smallest normal stress in sigma_max's direction over all cases and angles, and
//! delta_sigma = sigma_max - sigma_min (Eq. 3.2). The wheel is feasible when the largest
//! delta_sigma is below the permissible range Delta A_m (360 MPa for a machined web,
//! 290 MPa unmachined); the margin is Delta A_m / delta_sigma_c.

use crate::field::FieldError;
use crate::wheel::modal::{
    BoundaryProbe, Factorizations, ModalError, WheelModel, boundary_crossings,
};
use crate::wheel::section::WheelSection;
use nalgebra::{Matrix3, SymmetricEigen};
use serde::{Deserialize, Serialize};

/// Where a load acts: on the tread at an axial position, or on a flange face at a radius.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum LoadPoint {
    /// On the tread, `z` from the rim's inner face [m]; acts radially inwards.
    Tread { z: f64 },
    /// On the flange flank (field-side face of the flange), `height` above the wheel
    /// radius [m]; acts axially towards the inner face (-z).
    FlangeFlank { height: f64 },
    /// On the back of the flange (the inner face), `height` above the wheel radius [m];
    /// acts axially towards the field side (+z).
    FlangeBack { height: f64 },
}

/// One load of a case: a point and a force as a multiple of P.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Load {
    pub point: LoadPoint,
    /// Force / P.
    pub factor: f64,
}

/// A load case of EN 13979-1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadCase {
    pub name: String,
    pub loads: Vec<Load>,
}

/// Parameters of the fatigue check. Defaults: thesis 3.4 and `docs/fatigue.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FatigueConfig {
    /// Half the axle load P [N] (thesis: 60 kN).
    pub half_axle_load: f64,
    pub cases: Vec<LoadCase>,
    /// Permissible stress range Delta A_m [Pa] (360 MPa machined web, 290 MPa unmachined).
    pub permissible_range: f64,
    /// Harmonics 0..=max_harmonic of the load decomposition.
    pub max_harmonic: u32,
    /// Angular positions over a full turn at which stresses are evaluated.
    pub angles: usize,
    /// Half length of the load patch, along the boundary and the circumference [m].
    pub patch_half_length: f64,
    /// Wheels without rotational symmetry (perforated, `crate::perforated::fatigue`): the
    /// load positions' angular step delta Theta [degrees] (thesis 3.4: 5).
    pub position_step_deg: f64,
    /// ... and the span they cover from the first hole [degrees] (thesis 3.4: a quarter
    /// of the wheel, 90).
    pub position_span_deg: f64,
}

impl Default for FatigueConfig {
    fn default() -> Self {
        let load = |point, factor| Load { point, factor };
        Self {
            half_axle_load: 60e3,
            cases: vec![
                LoadCase {
                    name: "straight track".into(),
                    loads: vec![load(LoadPoint::Tread { z: 0.070 }, 1.25)],
                },
                LoadCase {
                    name: "curve".into(),
                    loads: vec![
                        load(LoadPoint::Tread { z: 0.045 }, 1.25),
                        load(LoadPoint::FlangeFlank { height: 0.010 }, 0.7),
                    ],
                },
                LoadCase {
                    name: "switches".into(),
                    loads: vec![
                        load(LoadPoint::Tread { z: 0.115 }, 1.25),
                        load(LoadPoint::FlangeBack { height: 0.015 }, 0.42),
                    ],
                },
            ],
            permissible_range: 360e6,
            // The convergence test: 8 harmonics reproduce 24 to 2e-7 in the web.
            max_harmonic: 8,
            angles: 72,
            patch_half_length: 0.007,
            position_step_deg: 5.0,
            position_span_deg: 90.0,
        }
    }
}

impl FatigueConfig {
    /// Checks ranges; errors name the field within the `fatigue` table.
    pub fn validate(&self) -> Result<(), FieldError> {
        let positive = [
            ("half_axle_load", self.half_axle_load),
            ("permissible_range", self.permissible_range),
            ("patch_half_length", self.patch_half_length),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(FieldError::new(
                    field,
                    format!("must be finite and > 0, got {value}"),
                ));
            }
        }
        if self.patch_half_length > 0.05 {
            return Err(FieldError::new(
                "patch_half_length",
                format!("must be at most 0.05 m, got {}", self.patch_half_length),
            ));
        }
        if self.max_harmonic > 64 {
            return Err(FieldError::new(
                "max_harmonic",
                format!("must be in [0, 64], got {}", self.max_harmonic),
            ));
        }
        if !(8..=3600).contains(&self.angles) {
            return Err(FieldError::new(
                "angles",
                format!("must be in [8, 3600], got {}", self.angles),
            ));
        }
        if !(self.position_step_deg.is_finite() && (0.5..=45.0).contains(&self.position_step_deg)) {
            return Err(FieldError::new(
                "position_step_deg",
                format!(
                    "must lie between 0.5 and 45 degrees, got {}",
                    self.position_step_deg
                ),
            ));
        }
        if !(self.position_span_deg.is_finite()
            && (self.position_step_deg..=360.0).contains(&self.position_span_deg))
        {
            return Err(FieldError::new(
                "position_span_deg",
                format!(
                    "must lie between position_step_deg ({}) and 360 degrees, got {}",
                    self.position_step_deg, self.position_span_deg
                ),
            ));
        }
        if self.cases.is_empty() {
            return Err(FieldError::new("cases", "at least one load case is needed"));
        }
        for (i, case) in self.cases.iter().enumerate() {
            for (j, load) in case.loads.iter().enumerate() {
                if !load.factor.is_finite() {
                    return Err(FieldError::new(
                        format!("cases[{i}].loads[{j}].factor"),
                        "must be finite",
                    ));
                }
                let value = match load.point {
                    LoadPoint::Tread { z } => z,
                    LoadPoint::FlangeFlank { height } | LoadPoint::FlangeBack { height } => height,
                };
                if !(value.is_finite() && value >= 0.0) {
                    return Err(FieldError::new(
                        format!("cases[{i}].loads[{j}].point"),
                        format!("must be a finite length >= 0, got {value}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Stress range at one node of the web.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NodeRange {
    pub node: usize,
    /// (z, r) [m].
    pub point: (f64, f64),
    pub sigma_max: f64,
    pub sigma_min: f64,
    pub range: f64,
    /// Load case and angle [degrees] of sigma_max.
    pub case: usize,
    pub angle_deg: f64,
}

/// Outcome of the check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FatigueResult {
    /// Largest stress range over the web, delta_sigma_c [Pa].
    pub max_range: f64,
    pub permissible_range: f64,
    /// Delta A_m / delta_sigma_c (thesis: 1.03 for its reference wheel).
    pub margin: f64,
    pub feasible: bool,
    /// The critical node.
    pub critical: NodeRange,
    /// Every evaluated node.
    pub nodes: Vec<NodeRange>,
}

/// Nodal stress amplitudes of one harmonic and case: (s_r, s_z, s_t, t_rz) multiply
/// cos(n theta), (t_rt, t_zt) sin(n theta).
type NodalStress = Vec<[f64; 6]>;

/// The load cases' patches on the section, located once and used for every harmonic.
pub struct LoadCases {
    /// Per case: the loads' patches and forces [N] (signed along the loaded dof).
    cases: Vec<Vec<(Patch, f64)>>,
    beta: Vec<Vec<f64>>,
    dofs: usize,
}

impl LoadCases {
    /// Locates every load's patch on the model's boundary.
    pub fn new(model: &WheelModel, config: &FatigueConfig) -> Result<Self, ModalError> {
        let edges = model.mesh().boundary_edges();
        let a = config.patch_half_length;
        let mut cases = Vec::with_capacity(config.cases.len());
        let mut beta = Vec::with_capacity(config.cases.len());
        for case in &config.cases {
            let mut loads = Vec::with_capacity(case.loads.len());
            let mut angles = Vec::with_capacity(case.loads.len());
            for load in &case.loads {
                let patch = patch_points(model, &edges, load.point, a)?;
                let force = patch.sign * load.factor * config.half_axle_load;
                // Half angle of the patch along the circumference at its radius.
                angles.push(a / patch.points[2].1.point.1);
                loads.push((patch, force));
            }
            cases.push(loads);
            beta.push(angles);
        }
        Ok(Self {
            cases,
            beta,
            dofs: 3 * model.mesh().nodes.len(),
        })
    }

    /// Generalised-force vectors of harmonic `harmonic` (full dof vectors), one per case:
    /// `F sinc(n beta)` spread over each patch.
    pub fn vectors(&self, harmonic: u32) -> Vec<Vec<f64>> {
        let n = f64::from(harmonic);
        self.cases
            .iter()
            .zip(&self.beta)
            .map(|(loads, angles)| {
                let mut f = vec![0.0; self.dofs];
                for ((patch, force), &beta) in loads.iter().zip(angles) {
                    let sinc = if harmonic == 0 {
                        1.0
                    } else {
                        (n * beta).sin() / (n * beta)
                    };
                    for (weight, probe) in &patch.points {
                        for k in 0..3 {
                            f[3 * probe.nodes[k] + patch.dof] +=
                                force * sinc * weight * probe.weights[k];
                        }
                    }
                }
                f
            })
            .collect()
    }
}

/// A load patch: boundary points with their weights, the loaded dof (0 radial, 2 axial)
/// and the force's sign along it.
struct Patch {
    points: Vec<(f64, BoundaryProbe)>,
    dof: usize,
    sign: f64,
}

/// Five boundary points spanning the patch with trapezoid weights.
fn patch_points(
    model: &WheelModel,
    edges: &[[usize; 3]],
    point: LoadPoint,
    half: f64,
) -> Result<Patch, ModalError> {
    let section = model.section();
    let weights = [0.125, 0.25, 0.25, 0.25, 0.125];
    let offsets = [-1.0, -0.5, 0.0, 0.5, 1.0];
    let mut points = Vec::with_capacity(5);
    let (dof, sign) = match point {
        LoadPoint::Tread { .. } => (0, -1.0),
        LoadPoint::FlangeFlank { .. } => (2, -1.0),
        LoadPoint::FlangeBack { .. } => (2, 1.0),
    };
    for (w, o) in weights.iter().zip(offsets) {
        let probe = load_crossing(
            point,
            o * half,
            section,
            |axis, value| boundary_crossings(model.mesh(), edges, axis, value),
            |p| p.point,
        );
        let probe = probe.ok_or_else(|| {
            ModalError::Section(format!(
                "fatigue load point {point:?} (offset {:+.4} m) is not on the section's boundary",
                o * half
            ))
        })?;
        points.push((*w, probe));
    }
    Ok(Patch { points, dof, sign })
}

/// The outline point a load acts at, `offset` along its coordinate (z on the tread, r on
/// the flange), among the crossings `crossings(axis, value)` (axis 0: z, 1: r) of the
/// section's outline, each at `at(crossing)` = (z, r): on the tread the outermost one at
/// that z; on the flange, of its two faces at that radius (flange side of the contact
/// point), the flank the larger z, the back the smaller.
pub(crate) fn load_crossing<T>(
    point: LoadPoint,
    offset: f64,
    section: &WheelSection,
    crossings: impl Fn(usize, f64) -> Vec<T>,
    at: impl Fn(&T) -> (f64, f64),
) -> Option<T> {
    match point {
        LoadPoint::Tread { z } => crossings(0, z + offset)
            .into_iter()
            .max_by(|a, b| at(a).1.total_cmp(&at(b).1)),
        LoadPoint::FlangeFlank { height } | LoadPoint::FlangeBack { height } => {
            let flange = crossings(1, section.wheel_radius + height + offset)
                .into_iter()
                .filter(|p| at(p).0 < section.contact_point.0);
            let by_z = |a: &T, b: &T| at(a).0.total_cmp(&at(b).0);
            if matches!(point, LoadPoint::FlangeFlank { .. }) {
                flange.max_by(by_z)
            } else {
                flange.min_by(by_z)
            }
        }
    }
}

/// The criterion of Eq. 3.2 over a node's stress tensors (every case and position it
/// sees): sigma_max, the largest principal stress, the index of its tensor, and
/// sigma_min, the smallest normal stress in sigma_max's direction.
pub(crate) fn stress_range(tensors: &[Matrix3<f64>]) -> (f64, usize, f64) {
    let mut best = (f64::NEG_INFINITY, 0);
    for (k, tensor) in tensors.iter().enumerate() {
        let largest = largest_eigenvalue(tensor);
        if largest > best.0 {
            best = (largest, k);
        }
    }
    let eigen = SymmetricEigen::new(tensors[best.1]);
    let k = eigen.eigenvalues.imax();
    let direction = eigen.eigenvectors.column(k).into_owned();
    let sigma_min = tensors
        .iter()
        .map(|tensor| (direction.transpose() * tensor * direction)[(0, 0)])
        .fold(f64::INFINITY, f64::min);
    (eigen.eigenvalues[k], best.1, sigma_min)
}

/// Nodal stresses of harmonic `harmonic` from full displacement vectors (averaged over
/// the elements sharing each node), one field per displacement vector.
pub fn nodal_stresses(model: &WheelModel, harmonic: u32, displacement: &[f64]) -> NodalStress {
    let all: Vec<usize> = (0..model.mesh().elements.len()).collect();
    nodal_stresses_of(model, harmonic, &[displacement], &all)
        .pop()
        .expect("one field")
}

/// As [`nodal_stresses`] for several displacement fields, over the given elements only.
fn nodal_stresses_of(
    model: &WheelModel,
    harmonic: u32,
    displacements: &[&[f64]],
    elements: &[usize],
) -> Vec<NodalStress> {
    let mesh = model.mesh();
    let d = model.material().elasticity();
    let n = f64::from(harmonic);
    let mut sums = vec![vec![[0.0; 6]; mesh.nodes.len()]; displacements.len()];
    let mut counts = vec![0usize; mesh.nodes.len()];
    // Each element's stresses at its nodes. (Extrapolating the 8-node quadrilateral's
    // from its 2 x 2 Gauss points instead halves the error of Lame's cylinder below but
    // smooths the fillet's peak on coarse meshes: 303 MPa at 14 mm against 336 MPa here
    // and 331-334 MPa at 5-10 mm, docs/validation.md.)
    for &e in elements {
        let el = &mesh.elements[e];
        for (local, &(xi, eta)) in el.kind().natural_coordinates().iter().enumerate() {
            let mapped = mesh.map_point(e, xi, eta);
            let (shape, dz, dr) = (mapped.shape, mapped.d_first, mapped.d_second);
            let r = mapped.point[1];
            let node = el[local];
            for (field, displacement) in displacements.iter().enumerate() {
                // The strains e_r, e_z, e_t, g_rz, g_rt, g_zt of harmonic n (module
                // `axisymmetric`) written out.
                let mut strain = [0.0; 6];
                for a in 0..el.len() {
                    let ur = displacement[3 * el[a]];
                    let ut = displacement[3 * el[a] + 1];
                    let uz = displacement[3 * el[a] + 2];
                    let nr = shape[a] / r;
                    strain[0] += dr[a] * ur;
                    strain[1] += dz[a] * uz;
                    strain[2] += nr * (ur + n * ut);
                    strain[3] += dz[a] * ur + dr[a] * uz;
                    strain[4] += (dr[a] - nr) * ut - n * nr * ur;
                    strain[5] += dz[a] * ut - n * nr * uz;
                }
                for i in 0..6 {
                    sums[field][node][i] += (0..6).map(|q| d[i][q] * strain[q]).sum::<f64>();
                }
            }
            counts[node] += 1;
        }
    }
    for field in &mut sums {
        for (sum, &count) in field.iter_mut().zip(&counts) {
            if count > 0 {
                for v in sum.iter_mut() {
                    *v /= count as f64;
                }
            }
        }
    }
    sums
}

/// Runs the check on a wheel model, reusing the modal analysis's factorizations.
pub fn fatigue_check(
    model: &WheelModel,
    factors: &mut Factorizations,
    config: &FatigueConfig,
) -> Result<FatigueResult, ModalError> {
    config
        .validate()
        .map_err(|e| ModalError::Options(e.within("fatigue")))?;
    let cases = config.cases.len();
    let section = model.section();
    let web: Vec<usize> = (0..model.mesh().nodes.len())
        .filter(|&i| {
            let r = model.mesh().nodes[i][1];
            r >= section.hub_radius && r <= section.inner_tyre_radius
        })
        .collect();
    // Elements with a node in the web: their nodal stresses are all that is needed.
    let mut in_web = vec![false; model.mesh().nodes.len()];
    for &i in &web {
        in_web[i] = true;
    }
    let elements: Vec<usize> = (0..model.mesh().elements.len())
        .filter(|&e| model.mesh().elements[e].iter().any(|&i| in_web[i]))
        .collect();
    // stress[case][harmonic][web node]
    let mut stress: Vec<Vec<Vec<[f64; 6]>>> = vec![Vec::new(); cases];
    let load_cases = LoadCases::new(model, config)?;
    for harmonic in 0..=config.max_harmonic {
        let loads = load_cases.vectors(harmonic);
        let displacements = model.static_displacements(factors, harmonic, &loads)?;
        let fields: Vec<&[f64]> = displacements.iter().map(Vec::as_slice).collect();
        let nodal = nodal_stresses_of(model, harmonic, &fields, &elements);
        for (case, field) in nodal.iter().enumerate() {
            stress[case].push(web.iter().map(|&i| field[i]).collect());
        }
    }
    let angles: Vec<f64> = (0..config.angles)
        .map(|k| 2.0 * std::f64::consts::PI * k as f64 / config.angles as f64)
        .collect();
    // cos(n theta), sin(n theta) per angle and harmonic.
    let trig: Vec<Vec<(f64, f64)>> = angles
        .iter()
        .map(|&t| {
            (0..=config.max_harmonic)
                .map(|n| {
                    let x = f64::from(n) * t;
                    (x.cos(), x.sin())
                })
                .collect()
        })
        .collect();
    let tensor_at = |case: usize, w: usize, a: usize| -> Matrix3<f64> {
        let mut s = [0.0; 6];
        for (n, &(c, si)) in trig[a].iter().enumerate() {
            let amp = &stress[case][n][w];
            for k in 0..4 {
                s[k] += amp[k] * c;
            }
            s[4] += amp[4] * si;
            s[5] += amp[5] * si;
        }
        // Cylindrical (r, theta, z): s = (s_r, s_z, s_t, t_rz, t_rt, t_zt).
        Matrix3::new(s[0], s[4], s[3], s[4], s[2], s[5], s[3], s[5], s[1])
    };
    let mut nodes = Vec::with_capacity(web.len());
    let mut tensors = Vec::with_capacity(cases * angles.len());
    for (w, &node) in web.iter().enumerate() {
        // The node's stress tensor for every case and angle, built once for both passes.
        tensors.clear();
        for case in 0..cases {
            for a in 0..angles.len() {
                tensors.push(tensor_at(case, w, a));
            }
        }
        let (sigma_max, index, sigma_min) = stress_range(&tensors);
        let (best_case, best_angle) = (index / angles.len(), index % angles.len());
        let [z, r] = model.mesh().nodes[node];
        nodes.push(NodeRange {
            node,
            point: (z, r),
            sigma_max,
            sigma_min,
            range: sigma_max - sigma_min,
            case: best_case,
            angle_deg: angles[best_angle].to_degrees(),
        });
    }
    let critical = *nodes
        .iter()
        .max_by(|a, b| a.range.total_cmp(&b.range))
        .ok_or_else(|| {
            ModalError::Section(
                "the web region (hub radius to inner tyre radius) holds no node".into(),
            )
        })?;
    let margin = config.permissible_range / critical.range;
    Ok(FatigueResult {
        max_range: critical.range,
        permissible_range: config.permissible_range,
        margin,
        feasible: critical.range < config.permissible_range,
        critical,
        nodes,
    })
}

/// Largest eigenvalue of a symmetric 3x3 matrix (trigonometric solution of the
/// characteristic cubic).
fn largest_eigenvalue(m: &Matrix3<f64>) -> f64 {
    let p1 = m[(0, 1)].powi(2) + m[(0, 2)].powi(2) + m[(1, 2)].powi(2);
    let q = (m[(0, 0)] + m[(1, 1)] + m[(2, 2)]) / 3.0;
    let p2 = (m[(0, 0)] - q).powi(2) + (m[(1, 1)] - q).powi(2) + (m[(2, 2)] - q).powi(2) + 2.0 * p1;
    if p2 <= 1e-300 {
        return q;
    }
    let p = (p2 / 6.0).sqrt();
    let b = (m - Matrix3::identity() * q) / p;
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    q + 2.0 * p * (r.acos() / 3.0).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Outline;
    use crate::mesh::ElementShape;
    use crate::wheel::modal::ModalOptions;
    use crate::wheel::section::{WheelGenes, WheelTemplate};

    #[test]
    fn closed_form_largest_eigenvalue_matches_the_eigen_decomposition() {
        let cases = [
            Matrix3::new(3.0, 1.0, 0.5, 1.0, -2.0, 0.2, 0.5, 0.2, 1.0),
            Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
            Matrix3::new(-5.0, 2.0, 0.0, 2.0, -5.0, 0.0, 0.0, 0.0, -9.0),
        ];
        for m in cases {
            let exact = SymmetricEigen::new(m).eigenvalues.max();
            assert!((largest_eigenvalue(&m) - exact).abs() < 1e-12 * exact.abs().max(1.0));
        }
    }

    fn reference_model(h: f64) -> WheelModel {
        let section = WheelTemplate::default()
            .build(&WheelGenes::REFERENCE)
            .unwrap();
        let options = ModalOptions {
            max_element_size: h,
            ..ModalOptions::default()
        };
        WheelModel::new(&section, &crate::fe::material::Material::steel(), &options).unwrap()
    }

    /// Item 4: a thick-walled cylinder with free ends under internal pressure against
    /// Lame's solution, sigma_r = A - B / r^2, sigma_theta = A + B / r^2, sigma_z = 0.
    #[test]
    fn thick_cylinder_under_pressure_matches_lame() {
        // Tolerances at 5 mm and the least error ratio from 10 to 5 mm, per element kind
        // (the 8-node quadrilateral's stresses at its corners converge at second order
        // with a larger constant than the 6-node triangle's).
        for (shape, tolerance, ratio) in [
            (ElementShape::Triangle, 3e-3, 3.0),
            (ElementShape::Quadrilateral, 6e-3, 2.5),
        ] {
            let coarse = lame_error(0.01, shape);
            let fine = lame_error(0.005, shape);
            eprintln!(
                "Lame, {shape:?}: largest nodal stress error {coarse:.2e} p at h = 10 mm, {fine:.2e} p at 5 mm"
            );
            assert!(fine < tolerance, "{shape:?}: {fine}");
            assert!(coarse / fine > ratio, "{shape:?}: {coarse} {fine}");
        }
    }

    fn lame_error(h: f64, element_shape: ElementShape) -> f64 {
        let (a, b, length, p) = (0.1, 0.2, 0.05, 1e6);
        let outline = Outline::from_corners(&[
            (0.0, a, 0.0),
            (length, a, 0.0),
            (length, b, 0.0),
            (0.0, b, 0.0),
        ])
        .unwrap();
        let section = WheelSection {
            outline,
            bore_radius: a,
            hub_radius: 0.11,
            wheel_radius: b,
            inner_tyre_radius: 0.19,
            tyre_width: length,
            web_width: length,
            ring_radii: [0.11, 0.12, 0.13, 0.14, 0.15, 0.16, 0.19],
            contact_point: (0.5 * length, b),
        };
        let options = ModalOptions {
            max_element_size: h,
            element_shape,
            clamp_bore: false,
            ..ModalOptions::default()
        };
        // Symmetry plane z = 0: no axial motion (and no spin) there.
        let model = WheelModel::with_constraints(
            &section,
            &crate::fe::material::Material::steel(),
            &options,
            |[z, _]| [false, z.abs() < 1e-12, z.abs() < 1e-12],
        )
        .unwrap();
        // Pressure on r = a: f_i = 2 pi a p integral of N_i dz over the inner face.
        let mut f = vec![0.0; 3 * model.mesh().nodes.len()];
        for edge in model.mesh().boundary_edges() {
            let [za, zm, zb] = edge.map(|i| model.mesh().nodes[i][0]);
            let on_bore = edge
                .iter()
                .all(|&i| (model.mesh().nodes[i][1] - a).abs() < 1e-12);
            if on_bore {
                let l = (zb - za).abs();
                assert!((zm - 0.5 * (za + zb)).abs() < 1e-12);
                for (node, w) in edge.iter().zip([1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0]) {
                    f[3 * node] += 2.0 * std::f64::consts::PI * a * p * w * l;
                }
            }
        }
        let mut factors = model.no_factorizations();
        let u = model.static_displacements(&mut factors, 0, &[f]).unwrap();
        let stress = nodal_stresses(&model, 0, &u[0]);
        let (big_a, big_b) = (
            p * a * a / (b * b - a * a),
            p * a * a * b * b / (b * b - a * a),
        );
        let mut worst: f64 = 0.0;
        for (node, s) in model.mesh().nodes.iter().zip(&stress) {
            let r = node[1];
            let exact = [big_a - big_b / (r * r), 0.0, big_a + big_b / (r * r), 0.0];
            for k in 0..4 {
                worst = worst.max((s[k] - exact[k]).abs() / p);
            }
        }
        worst
    }

    fn applied_norm(f: &[f64]) -> f64 {
        f.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    /// The tread loads act on the tread at their z (a regression: the rim's inner face,
    /// an edge on z = 0, once counted as a crossing of every z and drew them to the
    /// flange's back): the radial forces' centre is the load's z, their radius the
    /// tread's.
    #[test]
    fn tread_loads_act_on_the_tread_at_their_axial_position() {
        let model = reference_model(0.007);
        let config = FatigueConfig::default();
        let vectors = LoadCases::new(&model, &config).unwrap().vectors(0);
        for (case, v) in config.cases.iter().zip(&vectors) {
            let LoadPoint::Tread { z } = case.loads[0].point else {
                panic!("the first load of every case is on the tread");
            };
            let (mut force, mut moment, mut radius) = (0.0, 0.0, 0.0);
            for (i, &[zi, ri]) in model.mesh().nodes.iter().enumerate() {
                force += v[3 * i];
                moment += zi * v[3 * i];
                radius += ri * v[3 * i];
            }
            assert!((force + 1.25 * 60e3).abs() < 1e-6, "{}: {force}", case.name);
            assert!(
                (moment / force - z).abs() < 1e-4,
                "{}: at z = {}",
                case.name,
                moment / force
            );
            let tread = model.section().wheel_radius;
            assert!(
                (radius / force - tread).abs() < 0.005,
                "{}: at r = {}",
                case.name,
                radius / force
            );
        }
    }

    /// Item 4: the reactions at the clamped bore balance the applied loads: the lateral
    /// resultant of harmonic 1 (radial tread load) and the axial resultant of harmonic 0
    /// (flange load).
    #[test]
    fn reactions_balance_the_applied_loads() {
        let model = reference_model(0.014);
        let config = FatigueConfig::default();
        let mut factors = model.no_factorizations();
        let clamped: Vec<usize> = (0..3 * model.mesh().nodes.len())
            .filter(|&d| model.is_held(d))
            .collect();
        for (harmonic, case) in [(1u32, 0usize), (0, 1), (1, 2)] {
            let loads = LoadCases::new(&model, &config).unwrap().vectors(harmonic);
            let u = model
                .static_displacements(&mut factors, harmonic, &loads[case..=case])
                .unwrap();
            let ku = model.full_stiffness_product(harmonic, &u[0]);
            let f = &loads[case];
            // Free dofs are in equilibrium: K u = f there.
            let residual: f64 = (0..f.len())
                .filter(|&d| !model.is_held(d))
                .map(|d| (ku[d] - f[d]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(residual < 1e-8 * applied_norm(f), "residual {residual}");
            let (applied, reaction) = if harmonic == 0 {
                let z = |v: &[f64], dofs: &mut dyn Iterator<Item = usize>| {
                    dofs.filter(|d| d % 3 == 2).map(|d| v[d]).sum::<f64>()
                };
                (
                    z(f, &mut (0..f.len())),
                    z(&ku, &mut clamped.iter().copied()),
                )
            } else {
                let x = |v: &[f64], dofs: &mut dyn Iterator<Item = usize>| {
                    dofs.map(|d| match d % 3 {
                        0 => v[d],
                        1 => -v[d],
                        _ => 0.0,
                    })
                    .sum::<f64>()
                };
                (
                    x(f, &mut (0..f.len())),
                    x(&ku, &mut clamped.iter().copied()),
                )
            };
            assert!(applied.abs() > 1e3, "case {case}: {applied}");
            // The clamped dofs carry the reaction, equal and opposite to the load.
            assert!(
                (reaction + applied).abs() < 1e-6 * applied.abs(),
                "n = {harmonic}, case {case}: reaction {reaction} vs applied {applied}"
            );
        }
    }

    /// Item 4: convergence of the largest stress range in the number of harmonics and in
    /// the mesh size; prints the reference wheel's margin (thesis: 1.03).
    #[test]
    fn stress_range_converges_in_harmonics_and_mesh() {
        let mut results = Vec::new();
        for (h, harmonics) in [
            (0.014, 2),
            (0.014, 4),
            (0.014, 8),
            (0.014, 16),
            (0.014, 24),
            (0.010, 16),
            (0.007, 16),
            (0.005, 16),
        ] {
            let model = reference_model(h);
            let config = FatigueConfig {
                max_harmonic: harmonics,
                ..FatigueConfig::default()
            };
            let mut factors = model.no_factorizations();
            let result = fatigue_check(&model, &mut factors, &config).unwrap();
            eprintln!(
                "| {} | {harmonics} | {:.1} | {:.3} | ({:.4}, {:.4}) | {} |",
                h * 1e3,
                result.max_range / 1e6,
                result.margin,
                result.critical.point.0,
                result.critical.point.1,
                config.cases[result.critical.case].name
            );
            results.push(result.max_range);
        }
        let change = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(change(results[3], results[4]) < 1e-3, "{results:?}");
        assert!(change(results[6], results[7]) < 0.02, "{results:?}");
    }
}

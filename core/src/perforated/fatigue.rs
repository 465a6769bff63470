//! EN 13979-1 high-cycle fatigue check of a perforated wheel's 3D model (thesis 3.4,
//! Eq. 3.2, Fig. 3.8): the death-penalty constraint of the perforation study.
//!
//! The load cases are the cross-section check's (`crate::wheel::fatigue`: straight track,
//! curve, switches, on the same patches of the tread and flange), applied at the
//! positions C of Fig. 3.8: every `position_step_deg` (delta Theta = 5 degrees) from the
//! first hole over `position_span_deg` (a quarter of the wheel). Each patch is 5 x 5
//! points (trapezoid weights along the section boundary and along the circumference)
//! whose forces go to the nodes of the rim element holding each point by its shape
//! functions. A scheme of g-fold symmetry is solved on one sector (`super::modal`: each
//! load's sector harmonics on the modal analysis's own factors, so the check costs one
//! multi-column solve per harmonic), and its stresses are rebuilt on every copy of the
//! sector: positions one sector angle apart give the same stresses turned by a sector, so
//! positions are taken within one sector angle only, and the copies supply the rest.
//!
//! Nodal stresses are the averages over the elements sharing a node (across the sector's
//! sides too). The criterion, at every node of the web (hub radius to inner tyre radius),
//! is the cross-section check's: sigma_max the largest principal stress over every case
//! and load position the node sees, sigma_min the smallest normal stress in sigma_max's
//! direction over the same, delta_sigma = sigma_max - sigma_min; a node of a sector
//! sees the positions of every copy of itself (for g >= 4 and a sector angle that is a
//! multiple of delta Theta, every position around the turn). The wheel is feasible when
//! the largest delta_sigma is below Delta A_m; the margin is Delta A_m / delta_sigma_c.

use super::base::BaseWheel;
use super::mesh::{Part, SectorMesh};
use super::modal::{HarmonicStatics, NodalForce};
use super::surface::section_edges;
use crate::fe::material::Material;
use crate::fe::solid::{WEDGE_NODES, wedge_node_coordinates, wedge_point, wedge_shape_functions};
use crate::wheel::fatigue::{FatigueConfig, LoadPoint, load_crossing, stress_range};
use crate::wheel::modal::quadratic_edge_crossings;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The load vectors of the check: every case at every position.
#[derive(Clone, Debug)]
pub struct FatigueLoads {
    /// Case-major: load `case * positions + position`.
    pub loads: Vec<Vec<NodalForce>>,
    /// The load positions, angles of the wheel [rad].
    pub positions: Vec<f64>,
    pub cases: usize,
}

/// Trapezoid weights and offsets of a patch's 5 points in each direction.
const PATCH_WEIGHTS: [f64; 5] = [0.125, 0.25, 0.25, 0.25, 0.125];
const PATCH_OFFSETS: [f64; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];

/// Reference-coordinate tolerance of a point inside an element (the revolved faces
/// interpolate their arcs, so a point of the true surface can lie a hair outside).
const INSIDE: f64 = 1e-4;

impl FatigueLoads {
    /// Places every case's patches at every position; positions start at `first_angle`
    /// (the first hole's centre) [rad].
    pub fn new(
        sector: &SectorMesh,
        base: &BaseWheel,
        first_angle: f64,
        config: &FatigueConfig,
    ) -> Result<Self, String> {
        let alpha = TAU / f64::from(sector.sectors);
        let step = config.position_step_deg.to_radians();
        let span = config.position_span_deg.to_radians().min(alpha);
        let count = ((span / step - 1e-9).ceil() as usize).max(1);
        let positions: Vec<f64> = (0..count).map(|j| first_angle + step * j as f64).collect();
        let locator = RimLocator::new(sector);
        let outline = SectionOutline::new(sector);
        let half = config.patch_half_length;
        let mut loads = Vec::with_capacity(config.cases.len() * positions.len());
        for case in &config.cases {
            // Each load's patch points on the section, with weights and force.
            let mut patch = Vec::new();
            for load in &case.loads {
                let force = load.factor * config.half_axle_load;
                for (w, o) in PATCH_WEIGHTS.iter().zip(PATCH_OFFSETS) {
                    let point = outline.load_point(load.point, o * half, base)?;
                    patch.push((load.point, point, w * force));
                }
            }
            for &position in &positions {
                let mut forces = Vec::new();
                for &(kind, (z, r), force) in &patch {
                    let beta = half / r;
                    for (w, o) in PATCH_WEIGHTS.iter().zip(PATCH_OFFSETS) {
                        let angle = position + o * beta;
                        let (copy, local) = sector_copy(sector, angle);
                        let (s, c) = local.sin_cos();
                        let direction = match kind {
                            LoadPoint::Tread { .. } => [-c, -s, 0.0],
                            LoadPoint::FlangeFlank { .. } => [0.0, 0.0, -1.0],
                            LoadPoint::FlangeBack { .. } => [0.0, 0.0, 1.0],
                        };
                        let (element, shape) =
                            locator.locate([r * c, r * s, z]).ok_or_else(|| {
                                format!(
                                    "fatigue load point {kind:?} at (z, r) = ({z:.4}, {r:.4}) m, \
                                     {:.2} degrees, is in no element of the rim",
                                    angle.to_degrees()
                                )
                            })?;
                        for (k, &n) in sector.mesh.elements[element].iter().enumerate() {
                            if shape[k] != 0.0 {
                                let f = w * force * shape[k];
                                forces.push(NodalForce {
                                    copy,
                                    node: n,
                                    force: direction.map(|d| d * f),
                                });
                            }
                        }
                    }
                }
                loads.push(forces);
            }
        }
        Ok(Self {
            loads,
            positions,
            cases: config.cases.len(),
        })
    }
}

/// The copy of the sector holding the wheel angle `angle`, and the angle within the
/// sector mesh.
fn sector_copy(sector: &SectorMesh, angle: f64) -> (u32, f64) {
    let alpha = TAU / f64::from(sector.sectors);
    let turned = (angle - sector.start_angle).rem_euclid(TAU);
    let copy = ((turned / alpha).floor() as u32).min(sector.sectors - 1);
    (copy, sector.start_angle + turned - alpha * f64::from(copy))
}

/// The wheel's section outline as quadratic edges in (z, r), read in the sector's first
/// side plane.
struct SectionOutline {
    edges: Vec<[(f64, f64); 3]>,
}

impl SectionOutline {
    fn new(sector: &SectorMesh) -> Self {
        let nodes = &sector.mesh.nodes;
        let edges = section_edges(sector, sector.start_angle)
            .into_iter()
            .map(|edge| edge.map(|n| (nodes[n][2], nodes[n][0].hypot(nodes[n][1]))))
            .collect();
        Self { edges }
    }

    /// The points (z, r) where the outline crosses `coordinate(axis) = value` (axis 0:
    /// z, 1: r).
    fn crossings(&self, axis: usize, value: f64) -> Vec<(f64, f64)> {
        let mut points = Vec::new();
        for edge in &self.edges {
            let coordinates = edge.map(|p| if axis == 0 { p.0 } else { p.1 });
            for s in quadratic_edge_crossings(coordinates, value) {
                let w = [0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0)];
                let z = (0..3).map(|i| w[i] * edge[i].0).sum();
                let r = (0..3).map(|i| w[i] * edge[i].1).sum();
                points.push((z, r));
            }
        }
        points
    }

    /// The section point of a load, `offset` along its coordinate (the cross-section
    /// check's rule, `crate::wheel::fatigue::load_crossing`).
    fn load_point(
        &self,
        point: LoadPoint,
        offset: f64,
        base: &BaseWheel,
    ) -> Result<(f64, f64), String> {
        load_crossing(
            point,
            offset,
            &base.section,
            |axis, value| self.crossings(axis, value),
            |&p| p,
        )
        .ok_or_else(|| {
            format!(
                "fatigue load point {point:?} (offset {offset:+.4} m) is not on the section's outline"
            )
        })
    }
}

/// Finds the rim element holding a point and the shape functions there.
struct RimLocator<'a> {
    sector: &'a SectorMesh,
    /// Rim elements with their bounding boxes (min, max).
    boxes: Vec<(usize, [f64; 3], [f64; 3])>,
}

impl<'a> RimLocator<'a> {
    fn new(sector: &'a SectorMesh) -> Self {
        let boxes = (0..sector.mesh.elements.len())
            .filter(|&e| sector.mesh.parts[e] == Part::Rim)
            .map(|e| {
                let x = sector.mesh.element_coordinates(e);
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for p in &x {
                    for d in 0..3 {
                        lo[d] = lo[d].min(p[d]);
                        hi[d] = hi[d].max(p[d]);
                    }
                }
                // A curved face bulges past its nodes' box (an arc through the x or y
                // extreme of its circle between two nodes): padded by a tenth of the
                // element's extent; the inverse map decides.
                let pad = 0.1 * (0..3).map(|d| hi[d] - lo[d]).fold(0.0, f64::max) + 1e-6;
                for d in 0..3 {
                    lo[d] -= pad;
                    hi[d] += pad;
                }
                (e, lo, hi)
            })
            .collect();
        Self { sector, boxes }
    }

    fn locate(&self, p: [f64; 3]) -> Option<(usize, [f64; WEDGE_NODES])> {
        for &(e, lo, hi) in &self.boxes {
            if (0..3).any(|d| p[d] < lo[d] || p[d] > hi[d]) {
                continue;
            }
            let x = self.sector.mesh.element_coordinates(e);
            if let Some(reference) = inverse_map(&x, p) {
                let [xi, eta, zeta] = reference;
                let inside = xi >= -INSIDE
                    && eta >= -INSIDE
                    && xi + eta <= 1.0 + INSIDE
                    && zeta.abs() <= 1.0 + INSIDE;
                if inside {
                    return Some((e, wedge_shape_functions(xi, eta, zeta).0));
                }
            }
        }
        None
    }
}

/// The reference point of a wedge that maps to `p` (Newton from the centroid), if the
/// iteration converges.
fn inverse_map(x: &[[f64; 3]; WEDGE_NODES], p: [f64; 3]) -> Option<[f64; 3]> {
    let mut reference = [1.0 / 3.0, 1.0 / 3.0, 0.0];
    for _ in 0..30 {
        let (shape, dn) = wedge_shape_functions(reference[0], reference[1], reference[2]);
        let mut residual = Vector3::from(p);
        let mut jacobian = Matrix3::zeros();
        for (i, xi) in x.iter().enumerate() {
            for d in 0..3 {
                residual[d] -= shape[i] * xi[d];
                for a in 0..3 {
                    jacobian[(d, a)] += dn[a][i] * xi[d];
                }
            }
        }
        let step = jacobian.lu().solve(&residual)?;
        for a in 0..3 {
            reference[a] += step[a];
        }
        if step.norm() < 1e-12 {
            return Some(reference);
        }
        if reference.iter().any(|v| v.abs() > 10.0) {
            return None;
        }
    }
    None
}

/// The critical point of the check.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CriticalPoint {
    /// The node of the sector mesh.
    pub node: usize,
    /// Its section coordinates (z, r) [m] and its angle on the wheel [degrees].
    pub point: (f64, f64),
    pub angle_deg: f64,
    pub sigma_max: f64,
    pub sigma_min: f64,
    pub range: f64,
    /// Load case and load position [degrees] of sigma_max.
    pub case: usize,
    pub load_angle_deg: f64,
}

/// Outcome of the check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolidFatigue {
    /// Largest stress range over the web, delta_sigma_c [Pa].
    pub max_range: f64,
    pub permissible_range: f64,
    /// Delta A_m / delta_sigma_c.
    pub margin: f64,
    pub feasible: bool,
    pub critical: CriticalPoint,
    /// The load positions solved [degrees].
    pub load_angles_deg: Vec<f64>,
    /// Web nodes of the sector evaluated (each on every copy).
    pub web_nodes: usize,
}

/// The stress tensor (xx, yy, zz, yz, zx, xy) from a wedge's nodal displacements.
fn stress(
    gradient: &[[f64; 3]; WEDGE_NODES],
    u: &[[f64; 3]; WEDGE_NODES],
    lame: (f64, f64),
) -> [f64; 6] {
    // Displacement gradient H[i][j] = d u_i / d x_j.
    let mut h = [[0.0; 3]; 3];
    for (g, u) in gradient.iter().zip(u) {
        for i in 0..3 {
            for j in 0..3 {
                h[i][j] += u[i] * g[j];
            }
        }
    }
    let (lambda, mu) = lame;
    let trace = h[0][0] + h[1][1] + h[2][2];
    [
        lambda * trace + 2.0 * mu * h[0][0],
        lambda * trace + 2.0 * mu * h[1][1],
        lambda * trace + 2.0 * mu * h[2][2],
        mu * (h[1][2] + h[2][1]),
        mu * (h[2][0] + h[0][2]),
        mu * (h[0][1] + h[1][0]),
    ]
}

fn tensor(s: &[f64; 6]) -> Matrix3<f64> {
    Matrix3::new(s[0], s[5], s[4], s[5], s[1], s[3], s[4], s[3], s[2])
}

/// The check from the static displacements of every harmonic under `loads`.
pub fn fatigue_check(
    sector: &SectorMesh,
    base: &BaseWheel,
    material: &Material,
    loads: &FatigueLoads,
    statics: &[HarmonicStatics],
    config: &FatigueConfig,
) -> Result<SolidFatigue, String> {
    let mesh = &sector.mesh;
    let nodes = mesh.nodes.len();
    let g = sector.sectors;
    let alpha = TAU / f64::from(g);
    let section = &base.section;
    // Web nodes (the second side's too: their elements' sums join the first side's).
    let mut web_index = vec![usize::MAX; nodes];
    let mut web = Vec::new();
    for (n, p) in mesh.nodes.iter().enumerate() {
        let r = p[0].hypot(p[1]);
        if r >= section.hub_radius && r <= section.inner_tyre_radius {
            web_index[n] = web.len();
            web.push(n);
        }
    }
    let elements: Vec<usize> = (0..mesh.elements.len())
        .filter(|&e| mesh.elements[e].iter().any(|&n| web_index[n] != usize::MAX))
        .collect();
    let fields = loads.loads.len();
    let w_count = web.len();
    // Nodal stress sums per (harmonic, load, web node): real and imaginary parts.
    let mut sums_re = vec![[0.0; 6]; statics.len() * fields * w_count];
    let mut sums_im = sums_re.clone();
    let mut counts = vec![0usize; w_count];
    let lame = material.lame();
    let reference = wedge_node_coordinates();
    for &e in &elements {
        let element = &mesh.elements[e];
        let x = mesh.element_coordinates(e);
        for (local, &node) in element.iter().enumerate() {
            let w = web_index[node];
            if w == usize::MAX {
                continue;
            }
            counts[w] += 1;
            let [xi, eta, zeta] = reference[local];
            let gradient = wedge_point(&x, xi, eta, zeta).gradient;
            for (h, harmonic) in statics.iter().enumerate() {
                for (l, field) in harmonic.displacements.iter().enumerate() {
                    let at = (h * fields + l) * w_count + w;
                    let part = |offset: usize| -> [[f64; 3]; WEDGE_NODES] {
                        element.map(|n| {
                            let i = offset + 3 * n;
                            [field[i], field[i + 1], field[i + 2]]
                        })
                    };
                    let s = stress(&gradient, &part(0), lame);
                    for (sum, v) in sums_re[at].iter_mut().zip(s) {
                        *sum += v;
                    }
                    if harmonic.complex {
                        let s = stress(&gradient, &part(3 * nodes), lame);
                        for (sum, v) in sums_im[at].iter_mut().zip(s) {
                            *sum += v;
                        }
                    }
                }
            }
        }
    }
    // The second-side node of each first-side node.
    let mut second_of = vec![usize::MAX; nodes];
    let mut is_second = vec![false; nodes];
    for &(second, first) in &sector.side_pairs {
        second_of[first] = second;
        is_second[second] = true;
    }
    // Harmonic weights per copy s: (1 / g) m_k e^(i k s alpha), m_k = 2 for the harmonics
    // whose conjugate g - k is not solved.
    let weights: Vec<Vec<(f64, f64)>> = (0..g)
        .map(|s| {
            statics
                .iter()
                .map(|h| {
                    let multiplicity = if h.harmonic == 0 || 2 * h.harmonic == g {
                        1.0
                    } else {
                        2.0
                    };
                    let turns = u64::from(h.harmonic) * u64::from(s) % u64::from(g);
                    let angle = alpha * turns as f64;
                    let scale = multiplicity / f64::from(g);
                    (scale * angle.cos(), -scale * angle.sin())
                })
                .collect()
        })
        .collect();
    let copy_sum = |s: u32, l: usize, w: usize| -> [f64; 6] {
        let mut t = [0.0; 6];
        for (h, &(a, b)) in weights[s as usize].iter().enumerate() {
            let at = (h * fields + l) * w_count + w;
            for i in 0..6 {
                t[i] += a * sums_re[at][i] + b * sums_im[at][i];
            }
        }
        t
    };
    // The rotation from the previous copy's axes into this copy's: by -alpha about z.
    let (c, s) = (alpha.cos(), alpha.sin());
    let back = Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0);
    let positions = loads.positions.len();
    let mut history: Vec<Matrix3<f64>> = Vec::with_capacity(g as usize * fields);
    let mut critical: Option<CriticalPoint> = None;
    let mut evaluated = 0;
    for (w, &node) in web.iter().enumerate() {
        if is_second[node] {
            continue;
        }
        evaluated += 1;
        let partner = second_of[node];
        let partner_w = if partner == usize::MAX {
            usize::MAX
        } else {
            web_index[partner]
        };
        history.clear();
        for copy in 0..g {
            for l in 0..fields {
                let mut t = tensor(&copy_sum(copy, l, w));
                let mut count = counts[w];
                if partner_w != usize::MAX {
                    let previous = (copy + g - 1) % g;
                    let other = tensor(&copy_sum(previous, l, partner_w));
                    t += back * other * back.transpose();
                    count += counts[partner_w];
                }
                history.push(t / count as f64);
            }
        }
        let (sigma_max, index, sigma_min) = stress_range(&history);
        let range = sigma_max - sigma_min;
        if critical.is_none_or(|c| range > c.range) {
            let (copy, l) = (index / fields, index % fields);
            let p = mesh.nodes[node];
            let angle = p[1].atan2(p[0]) + alpha * copy as f64;
            critical = Some(CriticalPoint {
                node,
                point: (p[2], p[0].hypot(p[1])),
                angle_deg: angle.rem_euclid(TAU).to_degrees(),
                sigma_max,
                sigma_min,
                range,
                case: l / positions,
                load_angle_deg: loads.positions[l % positions].rem_euclid(TAU).to_degrees(),
            });
        }
    }
    let critical = critical.ok_or_else(|| {
        "the web region (hub radius to inner tyre radius) holds no node".to_string()
    })?;
    Ok(SolidFatigue {
        max_range: critical.range,
        permissible_range: config.permissible_range,
        margin: config.permissible_range / critical.range,
        feasible: critical.range < config.permissible_range,
        critical,
        load_angles_deg: loads
            .positions
            .iter()
            .map(|a| a.rem_euclid(TAU).to_degrees())
            .collect(),
        web_nodes: evaluated,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::solid::wedge_matrices;
    use crate::perforated::base::BaseWeb;
    use crate::perforated::mesh::sector_mesh;
    use crate::perforated::modal::cyclic_modes_and_statics;
    use crate::perforated::scheme::PerforationScheme;
    use crate::perforated::tests::coarse_options;
    use crate::perforated::{PerforatedModalOptions, PerforatedModes};
    use crate::wheel::modal::{ModalOptions, WheelModel};

    /// The static solutions on the modal factors (shift and modal correction) satisfy
    /// K u = f at the free dofs, and the bore's reactions balance the loads.
    #[test]
    fn static_solutions_are_in_equilibrium() {
        let base = BaseWheel::template(BaseWeb::Straight).unwrap();
        let options = coarse_options(1500.0, false);
        let whole = sector_mesh(&base, &PerforationScheme::none(), 1, &options.mesh).unwrap();
        let config = FatigueConfig {
            position_span_deg: 5.0,
            ..FatigueConfig::default()
        };
        let loads = FatigueLoads::new(&whole, &base, 0.0, &config).unwrap();
        let material = Material::steel();
        let (_, statics) =
            cyclic_modes_and_statics(&whole, &material, 1500.0, &loads.loads).unwrap();
        let mut clamped = vec![false; whole.mesh.nodes.len()];
        for &n in &whole.clamped {
            clamped[n] = true;
        }
        for (case, (forces, u)) in loads
            .loads
            .iter()
            .zip(&statics[0].displacements)
            .enumerate()
        {
            let dofs = 3 * whole.mesh.nodes.len();
            let mut f = vec![0.0; dofs];
            for force in forces {
                for d in 0..3 {
                    f[3 * force.node + d] += force.force[d];
                }
            }
            let mut ku = vec![0.0; dofs];
            for (e, element) in whole.mesh.elements.iter().enumerate() {
                let k = wedge_matrices(&whole.mesh.element_coordinates(e), &material).stiffness;
                let local: Vec<f64> = element
                    .iter()
                    .flat_map(|&n| (0..3).map(move |d| u[3 * n + d]))
                    .collect();
                for (i, row) in k.chunks_exact(local.len()).enumerate() {
                    let dof = 3 * element[i / 3] + i % 3;
                    ku[dof] += row.iter().zip(&local).map(|(a, b)| a * b).sum::<f64>();
                }
            }
            let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let residual: Vec<f64> = (0..dofs)
                .map(|d| if clamped[d / 3] { 0.0 } else { ku[d] - f[d] })
                .collect();
            let relative = norm(&residual) / norm(&f);
            eprintln!("case {case}: relative residual {relative:.2e}");
            assert!(relative < 1e-4, "case {case}: {relative}");
            for d in 0..3 {
                let applied: f64 = f.iter().skip(d).step_by(3).sum();
                let reaction: f64 = (0..whole.mesh.nodes.len())
                    .filter(|&n| clamped[n])
                    .map(|n| ku[3 * n + d])
                    .sum();
                assert!(
                    (applied + reaction).abs() < 1e-4 * 75e3,
                    "case {case}, direction {d}: {applied} vs {reaction}"
                );
            }
        }
    }

    /// Every case at every position of a half-wheel sector (whose revolved faces pass the
    /// circle's x and y extremes between their nodes) is placed, and its forces sum to
    /// the case's loads with their moment about the wheel's centre.
    #[test]
    fn loads_are_placed_at_every_position_with_their_resultants() {
        let base = BaseWheel::template(BaseWeb::Curved).unwrap();
        // The thesis's curved-web best scheme: 2 sectors, whose start is set by the holes.
        let scheme =
            PerforationScheme::with_default_phases(&[(8, 0.22381, 0.0334), (14, 0.39852, 0.03414)]);
        let mesh = crate::perforated::mesh::SolidMeshOptions::default();
        let sector = sector_mesh(&base, &scheme, 2, &mesh).unwrap();
        let config = FatigueConfig {
            position_span_deg: 360.0,
            ..FatigueConfig::default()
        };
        let loads = FatigueLoads::new(&sector, &base, 0.0, &config).unwrap();
        assert_eq!(loads.positions.len(), 36);
        let alpha = TAU / 2.0;
        let outline = SectionOutline::new(&sector);
        for (l, forces) in loads.loads.iter().enumerate() {
            let case = &config.cases[l / loads.positions.len()];
            let position = loads.positions[l % loads.positions.len()];
            let (mut total, mut moment) = ([0.0; 3], 0.0);
            for f in forces {
                let (s, c) = (alpha * f64::from(f.copy)).sin_cos();
                let p = sector.mesh.nodes[f.node];
                let x = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
                let g = [
                    c * f.force[0] - s * f.force[1],
                    s * f.force[0] + c * f.force[1],
                    f.force[2],
                ];
                for d in 0..3 {
                    total[d] += g[d];
                }
                // About the axis in the load's plane: z f_radial - r f_z.
                let radial = x[0] * position.cos() + x[1] * position.sin();
                moment += x[2] * (g[0] * position.cos() + g[1] * position.sin()) - radial * g[2];
            }
            let mut expected_z = 0.0;
            let mut expected_moment = 0.0;
            for load in &case.loads {
                let force = load.factor * config.half_axle_load;
                let (z, r) = outline.load_point(load.point, 0.0, &base).unwrap();
                match load.point {
                    LoadPoint::Tread { .. } => expected_moment -= z * force,
                    LoadPoint::FlangeFlank { .. } => {
                        expected_z -= force;
                        expected_moment += r * force;
                    }
                    LoadPoint::FlangeBack { .. } => {
                        expected_z += force;
                        expected_moment -= r * force;
                    }
                }
            }
            let radial = total[0] * position.cos() + total[1] * position.sin();
            let tangential = -total[0] * position.sin() + total[1] * position.cos();
            assert!((radial + 75e3).abs() < 10.0, "{}: {radial}", case.name);
            assert!(tangential.abs() < 1.0, "{}: {tangential}", case.name);
            assert!((total[2] - expected_z).abs() < 1e-6, "{}", case.name);
            assert!(
                (moment - expected_moment).abs() < 1e-3 * expected_moment.abs().max(1e3),
                "{}: {moment} vs {expected_moment}",
                case.name
            );
        }
    }

    /// Two paths: one sector of a four-hole wheel, every harmonic, positions over one
    /// sector angle; and the whole wheel (the sector turned four times) with the load at
    /// every position around the turn. The same range at the same point.
    #[test]
    fn the_sector_check_equals_the_whole_wheel_check() {
        let base = BaseWheel::template(BaseWeb::Curved).unwrap();
        let scheme = PerforationScheme::with_default_phases(&[(4, 0.3, 0.04)]);
        let material = Material::steel();
        let config = FatigueConfig::default();
        let (sector, fatigue) = PerforatedModes::compute_with_fatigue(
            &base,
            &scheme,
            &material,
            &coarse_options(1500.0, true),
            &config,
        )
        .unwrap();
        assert_eq!(sector.sector.sectors, 4);
        assert_eq!(fatigue.load_angles_deg.len(), 18);
        let (whole, _) = sector.sector.full_wheel(base.section.bore_radius);
        let everywhere = FatigueConfig {
            position_span_deg: 360.0,
            ..FatigueConfig::default()
        };
        let first = scheme.holes()[0].angle;
        let loads = FatigueLoads::new(&whole, &base, first, &everywhere).unwrap();
        assert_eq!(loads.positions.len(), 72);
        let (_, statics) =
            cyclic_modes_and_statics(&whole, &material, 1500.0, &loads.loads).unwrap();
        let reference =
            fatigue_check(&whole, &base, &material, &loads, &statics, &everywhere).unwrap();
        let (a, b) = (&fatigue.critical, &reference.critical);
        eprintln!("sector {a:?}\nwhole wheel {b:?}");
        assert!(
            (a.range / b.range - 1.0).abs() < 1e-5,
            "{} vs {}",
            a.range,
            b.range
        );
        assert!((a.sigma_max / b.sigma_max - 1.0).abs() < 1e-5);
        assert!((a.point.0 - b.point.0).abs() < 1e-9 && (a.point.1 - b.point.1).abs() < 1e-9);
        assert_eq!(a.case, b.case);
    }

    /// The unperforated wheel in 3D against the cross-section model's Fourier check
    /// (`crate::wheel::fatigue`): the largest stress range within 2 %.
    #[test]
    fn the_unperforated_wheel_matches_the_axisymmetric_check() {
        for web in [BaseWeb::Straight, BaseWeb::Curved] {
            let base = BaseWheel::template(web).unwrap();
            let material = Material::steel();
            let config = FatigueConfig::default();
            let (_, solid) = PerforatedModes::compute_with_fatigue(
                &base,
                &PerforationScheme::none(),
                &material,
                &PerforatedModalOptions::default(),
                &config,
            )
            .unwrap();
            let model = WheelModel::new(
                &base.section,
                &material,
                &ModalOptions {
                    max_element_size: 0.005,
                    ..ModalOptions::default()
                },
            )
            .unwrap();
            let mut factors = model.no_factorizations();
            let axisymmetric =
                crate::wheel::fatigue::fatigue_check(&model, &mut factors, &config).unwrap();
            eprintln!(
                "{web:?}: 3D {:.2} MPa at {:?} case {} | axisymmetric {:.2} MPa at {:?} case {}",
                solid.max_range / 1e6,
                solid.critical.point,
                solid.critical.case,
                axisymmetric.max_range / 1e6,
                axisymmetric.critical.point,
                axisymmetric.critical.case
            );
            assert!(
                (solid.max_range / axisymmetric.max_range - 1.0).abs() < 0.02,
                "{web:?}"
            );
        }
    }
}

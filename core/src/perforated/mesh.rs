//! The three-dimensional mesh of a perforated wheel in 15-node quadratic wedges
//! (`crate::fe::solid`), one sector of angle 2 pi / g for a scheme of g-fold symmetry
//! (thesis 3.5.1 meshes the whole wheel in linear tetrahedra; here quadratic elements and
//! cyclic symmetry).
//!
//! Method: the hub and the rim, solid all round, are their sections (meshed in 6-node
//! triangles) revolved through the sector in equal steps; the web band between them is its
//! planform in the wheel's plane, an annular sector with the holes cut out (meshed in
//! 6-node triangles that follow the holes and arcs), swept along the axis from the web's
//! front face to its back face in `web_layers` quadratic layers. The parts share their
//! interfaces node for node: the hub's and rim's sections are divided along the cut at
//! the web's layer positions, and the planform's arcs at the revolved parts' angular
//! steps. The two sides of the sector are radial cuts that miss every hole, divided
//! alike, so the nodes of one side are the other's turned by the sector angle (the cyclic
//! constraint of `super::modal`). Every mesh of a design is built from the same base
//! geometry, so a scheme's full-wheel mesh is its sector mesh turned g times.

use super::base::BaseWheel;
use super::scheme::{Hole, PerforationScheme};
use crate::fe::solid::{WEDGE_NODES, wedge_jacobian_ratio, wedge_volume};
use crate::field::FieldError;
use crate::geometry::Circle;
use crate::mesh::MeshError;
use crate::mesh::region::{BoundaryLoop, mesh_region};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::f64::consts::TAU;

/// How to mesh a perforated wheel. Defaults: `docs/validation.md` (convergence).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolidMeshOptions {
    /// Largest element edge in the rim's section [m].
    pub section_element_size: f64,
    /// Largest element edge in the hub's section [m], finer: the web-to-hub fillet is
    /// where the fatigue check's stress range peaks.
    pub hub_element_size: f64,
    /// Largest element edge of the web's planform away from the holes [m].
    pub web_element_size: f64,
    /// Largest piece of a hole's edge [m]: the refinement around the holes.
    pub hole_element_size: f64,
    /// Largest circumferential step of the revolved hub and rim at the web's edges [m].
    pub circumferential_element_size: f64,
    /// Quadratic element layers through the web's thickness.
    pub web_layers: usize,
    /// Smallest angle the planform and section triangulations aim for [degrees].
    pub min_angle_deg: f64,
}

impl Default for SolidMeshOptions {
    fn default() -> Self {
        Self {
            section_element_size: 0.02,
            hub_element_size: 0.006,
            web_element_size: 0.02,
            hole_element_size: 0.012,
            circumferential_element_size: 0.05,
            web_layers: 3,
            min_angle_deg: 25.0,
        }
    }
}

impl SolidMeshOptions {
    /// Checks every option; the error names the field and the allowed range.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (field, value) in [
            ("section_element_size", self.section_element_size),
            ("hub_element_size", self.hub_element_size),
            ("web_element_size", self.web_element_size),
            ("hole_element_size", self.hole_element_size),
            (
                "circumferential_element_size",
                self.circumferential_element_size,
            ),
        ] {
            if !(value.is_finite() && (0.002..=0.2).contains(&value)) {
                return Err(FieldError::new(
                    field,
                    format!("must lie between 0.002 and 0.2 m, got {value}"),
                ));
            }
        }
        if !(1..=8).contains(&self.web_layers) {
            return Err(FieldError::new(
                "web_layers",
                format!("must lie between 1 and 8, got {}", self.web_layers),
            ));
        }
        if !(self.min_angle_deg.is_finite() && (0.0..=30.0).contains(&self.min_angle_deg)) {
            return Err(FieldError::new(
                "min_angle_deg",
                format!(
                    "must lie between 0 and 30 degrees, got {}",
                    self.min_angle_deg
                ),
            ));
        }
        Ok(())
    }
}

/// Which part of the wheel an element belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Hub,
    Web,
    Rim,
}

/// A mesh of 15-node wedges, Cartesian coordinates (x, y in the wheel's plane, z along the
/// axle from the flange side).
#[derive(Clone, Debug, PartialEq)]
pub struct SolidMesh {
    pub nodes: Vec<[f64; 3]>,
    pub elements: Vec<[usize; WEDGE_NODES]>,
    pub parts: Vec<Part>,
}

impl SolidMesh {
    /// Node coordinates of element `e`.
    pub fn element_coordinates(&self, e: usize) -> [[f64; 3]; WEDGE_NODES] {
        self.elements[e].map(|n| self.nodes[n])
    }

    /// Total volume [m^3] (by the elements' Gauss rules).
    pub fn volume(&self) -> f64 {
        (0..self.elements.len())
            .map(|e| wedge_volume(&self.element_coordinates(e)))
            .sum()
    }
}

/// A sector of a wheel with what the modal analysis needs about it.
#[derive(Clone, Debug)]
pub struct SectorMesh {
    pub mesh: SolidMesh,
    /// g: the sector is 1 / g of the wheel (1: the whole wheel, no sides).
    pub sectors: u32,
    /// Angle of the sector's first side [rad].
    pub start_angle: f64,
    /// Each node of the second side with the node of the first side it is the turned
    /// copy of.
    pub side_pairs: Vec<(usize, usize)>,
    /// Nodes on the bore (clamped).
    pub clamped: Vec<usize>,
    /// Rings of the rim: for each corner node of the rim's section, its nodes at equal
    /// angular steps through the sector (the second side excluded), in angle order.
    pub rim_rings: Vec<Vec<usize>>,
    /// Angles of the ring nodes [rad].
    pub ring_angles: Vec<f64>,
    /// The holes inside the sector.
    pub holes: Vec<Hole>,
    /// The smallest Jacobian ratio of any element (1 for undistorted prisms).
    pub min_jacobian_ratio: f64,
}

/// Nodes identified by position (within 1e-9 m).
struct NodeMerger {
    cells: HashMap<(i64, i64, i64), Vec<usize>>,
    nodes: Vec<[f64; 3]>,
}

const CELL: f64 = 1e-6;
const SAME_POINT: f64 = 1e-9;

impl NodeMerger {
    fn new() -> Self {
        Self {
            cells: HashMap::new(),
            nodes: Vec::new(),
        }
    }

    fn cell(p: [f64; 3]) -> (i64, i64, i64) {
        let c = |x: f64| (x / CELL).floor() as i64;
        (c(p[0]), c(p[1]), c(p[2]))
    }

    fn find(&self, p: [f64; 3]) -> Option<usize> {
        let (i, j, k) = Self::cell(p);
        for di in -1..=1 {
            for dj in -1..=1 {
                for dk in -1..=1 {
                    if let Some(list) = self.cells.get(&(i + di, j + dj, k + dk)) {
                        for &n in list {
                            let q = self.nodes[n];
                            let d = (q[0] - p[0]).abs() + (q[1] - p[1]).abs() + (q[2] - p[2]).abs();
                            if d < SAME_POINT {
                                return Some(n);
                            }
                        }
                    }
                }
            }
        }
        None
    }

    fn insert(&mut self, p: [f64; 3]) -> usize {
        if let Some(n) = self.find(p) {
            return n;
        }
        self.nodes.push(p);
        let n = self.nodes.len() - 1;
        self.cells.entry(Self::cell(p)).or_default().push(n);
        n
    }
}

/// Why a mesh could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolidMeshError {
    #[error("mesh option {0}")]
    Option(FieldError),
    #[error("meshing the {part}: {error}")]
    Region {
        part: &'static str,
        error: MeshError,
    },
    #[error(
        "element {element} of the {part:?} is inverted or degenerate (Jacobian ratio {ratio:.3})"
    )]
    BadElement {
        element: usize,
        part: Part,
        ratio: f64,
    },
}

/// The angle in [0, 2 pi).
fn wrapped(angle: f64) -> f64 {
    angle.rem_euclid(TAU)
}

/// The start angle of a sector of angle `2 pi / g` whose radial sides miss every hole by
/// the most (sampled every 0.05 degrees of the sector), and that clearance [m].
pub fn sector_start(holes: &[Hole], sectors: u32) -> (f64, f64) {
    let angle = TAU / sectors as f64;
    let samples = ((angle.to_degrees() / 0.05).ceil() as usize).max(1);
    let mut best = (0.0, f64::NEG_INFINITY);
    for k in 0..samples {
        let theta = angle * k as f64 / samples as f64;
        let clearance = holes
            .iter()
            .map(|h| {
                let d = theta - h.angle;
                if d.cos() <= 0.0 {
                    f64::INFINITY
                } else {
                    h.centre_radius * d.sin().abs() - h.radius
                }
            })
            .fold(f64::INFINITY, f64::min);
        if clearance > best.1 {
            best = (theta, clearance);
        }
    }
    best
}

/// The wedge over the 6-node triangle `t` from level `lower` to level `lower + 2` of a
/// revolution or a sweep (levels count half steps; `lower + 1` holds the vertical edges'
/// mid nodes), `node(triangle node, level)` being the node there.
fn layered_wedge(
    t: &[usize],
    lower: usize,
    node: &mut impl FnMut(usize, usize) -> usize,
) -> [usize; WEDGE_NODES] {
    let (upper, middle) = (lower + 2, lower + 1);
    [
        node(t[0], lower),
        node(t[1], lower),
        node(t[2], lower),
        node(t[0], upper),
        node(t[1], upper),
        node(t[2], upper),
        node(t[3], lower),
        node(t[4], lower),
        node(t[5], lower),
        node(t[3], upper),
        node(t[4], upper),
        node(t[5], upper),
        node(t[0], middle),
        node(t[1], middle),
        node(t[2], middle),
    ]
}

/// Steps of at most `h` over a length.
fn steps(length: f64, h: f64) -> usize {
    ((length / h).ceil() as usize).max(1)
}

/// The sector mesh of `scheme` on `base`, 1 / `sectors` of the wheel (`sectors` must
/// divide every layer's hole count; 1 for the whole wheel).
pub fn sector_mesh(
    base: &BaseWheel,
    scheme: &PerforationScheme,
    sectors: u32,
    options: &SolidMeshOptions,
) -> Result<SectorMesh, SolidMeshError> {
    options.validate().map_err(SolidMeshError::Option)?;
    let all_holes = scheme.holes();
    let alpha = TAU / sectors as f64;
    let (start, _) = if sectors > 1 {
        sector_start(&all_holes, sectors)
    } else {
        (0.0, f64::INFINITY)
    };
    let (r_a, r_b) = (base.web_inner_radius, base.web_outer_radius);
    let layers = options.web_layers;
    // The arcs are boundary pieces of the planform too; its triangles grade from them to
    // the web's own size.
    let h_theta = options.circumferential_element_size;
    // Angular steps at the web's inner and outer edges.
    let m_a = steps(r_a * alpha, h_theta);
    let m_b = steps(r_b * alpha, h_theta);
    let mut merger = NodeMerger::new();
    let mut elements: Vec<[usize; WEDGE_NODES]> = Vec::new();
    let mut parts: Vec<Part> = Vec::new();

    // Hub and rim: sections revolved.
    let mut rim_rings = Vec::new();
    for (part, cut, inside, m) in [(Part::Hub, r_a, true, m_a), (Part::Rim, r_b, false, m_b)] {
        let (front, back) = base.web_faces(cut);
        let cut_points: Vec<f64> = (0..=layers)
            .map(|k| front + (back - front) * k as f64 / layers as f64)
            .collect();
        let h = if inside {
            options.hub_element_size
        } else {
            options.section_element_size
        };
        let (points, circles) = base.clipped_section(cut, inside, h, &cut_points);
        let section = mesh_region(
            &[BoundaryLoop { points, circles }],
            h,
            options.min_angle_deg,
        )
        .map_err(|error| SolidMeshError::Region {
            part: if inside { "hub section" } else { "rim section" },
            error,
        })?;
        // Node of section node s at half-step q (0..=2m) of the sector.
        let position = |s: usize, q: usize| {
            let [z, r] = section.nodes[s];
            let theta = start + alpha * q as f64 / (2 * m) as f64;
            [r * theta.cos(), r * theta.sin(), z]
        };
        let mut ids: HashMap<(usize, usize), usize> = HashMap::new();
        let mut id = |s: usize, q: usize, merger: &mut NodeMerger| {
            *ids.entry((s, q))
                .or_insert_with(|| merger.insert(position(s, q)))
        };
        for element in &section.elements {
            let n: Vec<usize> = element.iter().copied().collect();
            for j in 0..m {
                let wedge = layered_wedge(&n, 2 * j, &mut |s, q| id(s, q, &mut merger));
                elements.push(wedge);
                parts.push(part);
            }
        }
        if part == Part::Rim {
            let mut corners: Vec<usize> = section
                .elements
                .iter()
                .flat_map(|e| e.corners().to_vec())
                .collect();
            corners.sort_unstable();
            corners.dedup();
            for s in corners {
                rim_rings.push(
                    (0..2 * m)
                        .map(|q| id(s, q, &mut merger))
                        .collect::<Vec<_>>(),
                );
            }
        }
    }
    let ring_angles: Vec<f64> = (0..2 * m_b)
        .map(|q| start + alpha * q as f64 / (2 * m_b) as f64)
        .collect();

    // The web: planform with holes, swept through the thickness.
    let holes: Vec<Hole> = all_holes
        .into_iter()
        .filter(|h| sectors == 1 || wrapped(h.angle - start) < alpha)
        .collect();
    let origin = |radius: f64| Circle {
        centre: (0.0, 0.0),
        radius,
    };
    let mut loops = Vec::new();
    if sectors == 1 {
        loops.push(BoundaryLoop::circle(origin(r_b), m_b, start));
        loops.push(BoundaryLoop::circle(origin(r_a), m_a, start));
    } else {
        // A side may pass a hole at half a hole piece (`super::SIDE_CLEARANCE`): its pieces
        // are kept within twice the hole's so the triangles between stay shaped.
        let n_side = steps(
            r_b - r_a,
            options
                .web_element_size
                .min(options.hole_element_size * 2.0),
        );
        let mut points = Vec::new();
        let mut circles = Vec::new();
        let at = |r: f64, t: f64| [r * t.cos(), r * t.sin()];
        for i in 0..n_side {
            points.push(at(r_a + (r_b - r_a) * i as f64 / n_side as f64, start));
            circles.push(None);
        }
        for j in 0..m_b {
            points.push(at(r_b, start + alpha * j as f64 / m_b as f64));
            circles.push(Some(origin(r_b)));
        }
        for i in 0..n_side {
            points.push(at(
                r_b - (r_b - r_a) * i as f64 / n_side as f64,
                start + alpha,
            ));
            circles.push(None);
        }
        for j in 0..m_a {
            points.push(at(r_a, start + alpha - alpha * j as f64 / m_a as f64));
            circles.push(Some(origin(r_a)));
        }
        loops.push(BoundaryLoop { points, circles });
    }
    for hole in &holes {
        let pieces = steps(TAU * hole.radius, options.hole_element_size).max(8);
        loops.push(BoundaryLoop::circle(
            Circle {
                centre: hole.centre,
                radius: hole.radius,
            },
            pieces,
            hole.angle,
        ));
    }
    let planform =
        mesh_region(&loops, options.web_element_size, options.min_angle_deg).map_err(|error| {
            SolidMeshError::Region {
                part: "web planform",
                error,
            }
        })?;
    // Node of planform node p at half-layer level l (0..=2 layers).
    let mut ids: HashMap<(usize, usize), usize> = HashMap::new();
    let faces: Vec<(f64, f64)> = planform
        .nodes
        .iter()
        .map(|p| base.web_faces(p[0].hypot(p[1])))
        .collect();
    let mut id = |p: usize, l: usize, merger: &mut NodeMerger| {
        *ids.entry((p, l)).or_insert_with(|| {
            let (front, back) = faces[p];
            let z = front + (back - front) * l as f64 / (2 * layers) as f64;
            let [x, y] = planform.nodes[p];
            merger.insert([x, y, z])
        })
    };
    for element in &planform.elements {
        let n: Vec<usize> = element.iter().copied().collect();
        for k in 0..layers {
            let wedge = layered_wedge(&n, 2 * k, &mut |p, l| id(p, l, &mut merger));
            elements.push(wedge);
            parts.push(Part::Web);
        }
    }

    let mesh = SolidMesh {
        nodes: merger.nodes.clone(),
        elements,
        parts,
    };
    let min_jacobian_ratio = check_elements(&mesh)?;
    let side_pairs = if sectors == 1 {
        Vec::new()
    } else {
        let end = start + alpha;
        let (c, s) = (alpha.cos(), alpha.sin());
        let mut pairs = Vec::new();
        for (n, p) in mesh.nodes.iter().enumerate() {
            let r = p[0].hypot(p[1]);
            let on_end = (p[0] * end.sin() - p[1] * end.cos()).abs() < 1e-9 * r.max(1.0)
                && p[0] * end.cos() + p[1] * end.sin() > 0.0;
            if on_end {
                // Turned back by the sector angle onto the first side.
                let back = [c * p[0] + s * p[1], -s * p[0] + c * p[1], p[2]];
                if let Some(first) = merger.find(back) {
                    pairs.push((n, first));
                }
            }
        }
        pairs
    };
    let clamped = clamped_nodes(&mesh, base.section.bore_radius);
    Ok(SectorMesh {
        mesh,
        sectors,
        start_angle: start,
        side_pairs,
        clamped,
        rim_rings,
        ring_angles,
        holes,
        min_jacobian_ratio,
    })
}

fn clamped_nodes(mesh: &SolidMesh, bore: f64) -> Vec<usize> {
    mesh.nodes
        .iter()
        .enumerate()
        .filter(|(_, p)| p[0].hypot(p[1]) <= bore * (1.0 + 1e-9))
        .map(|(n, _)| n)
        .collect()
}

/// The smallest Jacobian ratio of the elements, or the first bad element.
fn check_elements(mesh: &SolidMesh) -> Result<f64, SolidMeshError> {
    let mut smallest = f64::INFINITY;
    for e in 0..mesh.elements.len() {
        let ratio = wedge_jacobian_ratio(&mesh.element_coordinates(e));
        if ratio.is_nan() || ratio <= 0.05 {
            return Err(SolidMeshError::BadElement {
                element: e,
                part: mesh.parts[e],
                ratio,
            });
        }
        smallest = smallest.min(ratio);
    }
    Ok(smallest)
}

impl SectorMesh {
    /// The whole wheel: the sector turned `sectors` times, nodes of touching sides merged;
    /// with, for each copy, the node of the whole wheel of every sector node.
    pub fn full_wheel(&self, bore: f64) -> (SectorMesh, Vec<Vec<usize>>) {
        let g = self.sectors as usize;
        let alpha = TAU / self.sectors as f64;
        let mut merger = NodeMerger::new();
        let mut elements = Vec::with_capacity(g * self.mesh.elements.len());
        let mut parts = Vec::with_capacity(elements.capacity());
        let mut copies: Vec<Vec<usize>> = Vec::with_capacity(g);
        for s in 0..g {
            let (c, sn) = ((alpha * s as f64).cos(), (alpha * s as f64).sin());
            let ids: Vec<usize> = self
                .mesh
                .nodes
                .iter()
                .map(|p| merger.insert([c * p[0] - sn * p[1], sn * p[0] + c * p[1], p[2]]))
                .collect();
            for (e, element) in self.mesh.elements.iter().enumerate() {
                elements.push(element.map(|n| ids[n]));
                parts.push(self.mesh.parts[e]);
            }
            copies.push(ids);
        }
        let rim_rings = self
            .rim_rings
            .iter()
            .map(|ring| {
                copies
                    .iter()
                    .flat_map(|ids| ring.iter().map(|&n| ids[n]))
                    .collect()
            })
            .collect();
        let ring_angles = (0..g)
            .flat_map(|s| self.ring_angles.iter().map(move |a| a + alpha * s as f64))
            .collect();
        let mesh = SolidMesh {
            nodes: merger.nodes,
            elements,
            parts,
        };
        let clamped = clamped_nodes(&mesh, bore);
        let holes = (0..g)
            .flat_map(|s| {
                self.holes.iter().map(move |h| {
                    let angle = h.angle + alpha * s as f64;
                    Hole {
                        centre: (h.centre_radius * angle.cos(), h.centre_radius * angle.sin()),
                        angle,
                        ..*h
                    }
                })
            })
            .collect();
        let full = SectorMesh {
            mesh,
            sectors: 1,
            start_angle: self.start_angle,
            side_pairs: Vec::new(),
            clamped,
            rim_rings,
            ring_angles,
            holes,
            min_jacobian_ratio: self.min_jacobian_ratio,
        };
        (full, copies)
    }
}

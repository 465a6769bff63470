//! Identification of the 3D model's modes (thesis 3.6 and 4.3.1, where it is done by eye):
//! the dominant circumferential harmonic n of the tyre's motion, by a discrete Fourier
//! transform of the displacement around the rim's rings; its purity (the share of the
//! tyre's motion in that harmonic); the mode's class, axial, radial or circumferential,
//! by the cylindrical component that carries most of that harmonic; and its nodal circles,
//! the sign changes of the axial amplitude up the flange-side face from the bore to the
//! tyre along the sector's first side (as the axisymmetric model counts them up its inner
//! face, 3.6.3), where that line carries a standing pattern.
//!
//! A mode of sector harmonic k of a wheel with g sectors contains only the wheel
//! harmonics n = k (mod g): the transform over the whole ring is g times the sum over the
//! sector's ring nodes of `u(theta) e^(-i n theta)` for those n, so only one sector's
//! nodes are read.

use super::base::BaseWheel;
use super::mesh::SectorMesh;
use super::modal::HarmonicSolution;
use crate::wheel::modal::ModalOptions;
pub use crate::wheel::modal::ModeClass;
use crate::wheel::modal::identify::sign_changes;
use crate::wheel::modal::model::FACE_SAMPLES;

/// What the identification says of one mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeIdentity {
    /// Dominant circumferential harmonic n of the tyre.
    pub harmonic: u32,
    /// Share of the tyre's motion in harmonic n (0-1).
    pub purity: f64,
    pub class: ModeClass,
    /// Nodal circles; `None` where not measurable: no sector side (the whole wheel), a
    /// nodal diameter along the side, or no standing pattern along it.
    pub nodal_circles: Option<u32>,
}

/// The side's axial motion must reach this share of the tyre's largest motion.
const MEASURABLE_MOTION: f64 = 0.1;
/// Largest energy share of the axial amplitude out of its dominant phase.
const STANDING_PATTERN: f64 = 0.05;

/// Nodal circles of a sector shape (see [`ModeIdentity::nodal_circles`]).
fn nodal_circles(
    sector: &SectorMesh,
    solution: &HarmonicSolution,
    shape: &[f64],
    face: &[usize],
) -> Option<u32> {
    let nodes = sector.mesh.nodes.len();
    let complex = solution.complex;
    let at = |n: usize, d: usize| -> (f64, f64) {
        let im = if complex {
            shape[3 * nodes + 3 * n + d]
        } else {
            0.0
        };
        (shape[3 * n + d], im)
    };
    let motion = |n: usize| -> f64 {
        (0..3)
            .map(|d| {
                let (a, b) = at(n, d);
                a * a + b * b
            })
            .sum::<f64>()
            .sqrt()
    };
    let axial: Vec<(f64, f64)> = face.iter().map(|&n| at(n, 2)).collect();
    let largest = face.iter().map(|&n| motion(n)).fold(0.0, f64::max);
    if face.len() < 2 {
        return None;
    }
    let tyre = sector
        .rim_rings
        .iter()
        .flatten()
        .map(|&n| motion(n))
        .fold(0.0, f64::max);
    let peak = axial.iter().map(|(a, b)| a.hypot(*b)).fold(0.0, f64::max);
    if peak < MEASURABLE_MOTION * tyre {
        return None;
    }
    // The dominant phase psi of the complex amplitudes; the part out of it must be small.
    let (saa, sbb, sab) = axial.iter().fold((0.0, 0.0, 0.0), |(aa, bb, ab), (a, b)| {
        (aa + a * a, bb + b * b, ab + a * b)
    });
    let psi = 0.5 * (2.0 * sab).atan2(saa - sbb);
    let (c, s) = (psi.cos(), psi.sin());
    let along: Vec<f64> = axial.iter().map(|(a, b)| a * c + b * s).collect();
    let across: f64 = axial.iter().map(|(a, b)| (b * c - a * s).powi(2)).sum();
    if across > STANDING_PATTERN * (saa + sbb) {
        return None;
    }
    // Amplitudes below the axisymmetric model's default share of the side's largest
    // motion count as zero; read at its face samples, linearly between the face nodes, so
    // both count on the same radii.
    let threshold = ModalOptions::default().nodal_tolerance * largest;
    let radius = |n: usize| sector.mesh.nodes[n][0].hypot(sector.mesh.nodes[n][1]);
    let (first, last) = (radius(face[0]), radius(face[face.len() - 1]));
    let mut segment = 0;
    let samples = (1..FACE_SAMPLES).map(|k| {
        let r = first + (last - first) * f64::from(k) / f64::from(FACE_SAMPLES);
        while segment + 2 < face.len() && radius(face[segment + 1]) < r {
            segment += 1;
        }
        let (r0, r1) = (radius(face[segment]), radius(face[segment + 1]));
        let t = ((r - r0) / (r1 - r0)).clamp(0.0, 1.0);
        along[segment] + t * (along[segment + 1] - along[segment])
    });
    let circles = sign_changes(samples, threshold) as u32;
    Some(circles)
}

/// The nodes of the sector's first side on the flange-side face of `base` between the
/// bore and the tyre, one per radius, ascending: the line the nodal circles are counted
/// on (empty for the whole wheel, which has no side).
pub fn flange_face_line(sector: &SectorMesh, base: &BaseWheel) -> Vec<usize> {
    let (bore, tyre) = (base.section.bore_radius, base.section.inner_tyre_radius);
    let mut line: Vec<(f64, usize)> = sector
        .side_pairs
        .iter()
        .map(|&(_, first)| first)
        .filter_map(|n| {
            let [x, y, z] = sector.mesh.nodes[n];
            let r = x.hypot(y);
            let on_face = r > bore && r < tyre && (z - base.web_faces(r).0).abs() < FACE_DISTANCE;
            on_face.then_some((r, n))
        })
        .collect();
    line.sort_by(|a, b| a.0.total_cmp(&b.0));
    line.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-9);
    line.into_iter().map(|(_, n)| n).collect()
}

/// Largest distance of a face node from the outline [m] (the outline's fine polyline is
/// within a micrometre of its arcs).
const FACE_DISTANCE: f64 = 1e-5;

/// Identifies mode `index` of a harmonic solution on its sector mesh; nodal circles are
/// counted on `face` ([`flange_face_line`]).
pub fn identify(
    sector: &SectorMesh,
    solution: &HarmonicSolution,
    index: usize,
    face: &[usize],
) -> ModeIdentity {
    let shape = &solution.shapes[index];
    let nodes = sector.mesh.nodes.len();
    let g = sector.sectors as i64;
    let k = solution.harmonic as i64;
    let samples = sector.ring_angles.len() as i64 * g;
    // Wheel harmonics n = k (mod g) in [-samples / 2, samples / 2).
    let lowest = -samples / 2;
    let first = lowest + (k - lowest).rem_euclid(g);
    let harmonics: Vec<i64> = (0..)
        .map(|j| first + j * g)
        .take_while(|&n| n < samples / 2)
        .collect();
    // energy[h][component]: r, theta, z.
    let mut energy = vec![[0.0f64; 3]; harmonics.len()];
    let imaginary = |n: usize, d: usize| {
        if solution.complex {
            shape[3 * nodes + 3 * n + d]
        } else {
            0.0
        }
    };
    for ring in &sector.rim_rings {
        // Cylindrical components at each ring node: (re, im) of u_r, u_theta, u_z.
        let values: Vec<[(f64, f64); 3]> = ring
            .iter()
            .zip(&sector.ring_angles)
            .map(|(&n, &theta)| {
                let (c, s) = (theta.cos(), theta.sin());
                let cyl = |ux: f64, uy: f64, uz: f64| [c * ux + s * uy, -s * ux + c * uy, uz];
                let re = cyl(shape[3 * n], shape[3 * n + 1], shape[3 * n + 2]);
                let im = cyl(imaginary(n, 0), imaginary(n, 1), imaginary(n, 2));
                [0, 1, 2].map(|d| (re[d], im[d]))
            })
            .collect();
        for (h, &n) in harmonics.iter().enumerate() {
            let mut sum = [(0.0, 0.0); 3];
            for (v, &theta) in values.iter().zip(&sector.ring_angles) {
                let (c, s) = ((n as f64 * theta).cos(), -(n as f64 * theta).sin());
                for d in 0..3 {
                    let (a, b) = v[d];
                    sum[d].0 += a * c - b * s;
                    sum[d].1 += a * s + b * c;
                }
            }
            for d in 0..3 {
                energy[h][d] += sum[d].0 * sum[d].0 + sum[d].1 * sum[d].1;
            }
        }
    }
    // Energy by |n|.
    let max_order = harmonics
        .iter()
        .map(|n| n.unsigned_abs())
        .max()
        .unwrap_or(0) as usize;
    let mut by_order = vec![[0.0f64; 3]; max_order + 1];
    for (h, &n) in harmonics.iter().enumerate() {
        for d in 0..3 {
            by_order[n.unsigned_abs() as usize][d] += energy[h][d];
        }
    }
    let total: f64 = by_order.iter().flatten().sum();
    let (order, parts) = by_order
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.iter().sum::<f64>().total_cmp(&b.1.iter().sum::<f64>()))
        .map(|(o, p)| (o, *p))
        .unwrap_or((0, [0.0; 3]));
    let class = ModeClass::dominant(parts);
    ModeIdentity {
        harmonic: order as u32,
        purity: if total > 0.0 {
            parts.iter().sum::<f64>() / total
        } else {
            0.0
        },
        class,
        nodal_circles: nodal_circles(sector, solution, shape, face),
    }
}

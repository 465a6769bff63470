//! Identification of the 3D model's modes (thesis 3.6 and 4.3.1, where it is done by eye):
//! the dominant circumferential harmonic n of the tyre's motion, by a discrete Fourier
//! transform of the displacement around the rim's rings; its purity (the share of the
//! tyre's motion in that harmonic); and the mode's class, axial, radial or
//! circumferential, by the cylindrical component that carries most of that harmonic.
//!
//! A mode of sector harmonic k of a wheel with g sectors contains only the wheel
//! harmonics n = k (mod g): the transform over the whole ring is g times the sum over the
//! sector's ring nodes of `u(theta) e^(-i n theta)` for those n, so only one sector's
//! nodes are read.

use super::mesh::SectorMesh;
use super::modal::HarmonicSolution;
pub use crate::wheel::modal::ModeClass;

/// What the identification says of one mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeIdentity {
    /// Dominant circumferential harmonic n of the tyre.
    pub harmonic: u32,
    /// Share of the tyre's motion in harmonic n (0-1).
    pub purity: f64,
    pub class: ModeClass,
}

/// Identifies mode `index` of a harmonic solution on its sector mesh.
pub fn identify(sector: &SectorMesh, solution: &HarmonicSolution, index: usize) -> ModeIdentity {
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
    }
}

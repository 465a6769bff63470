//! Saint-Venant torsion of a solid cross-section by finite elements: the warping function,
//! the torsion constant J, the shear centre and the warping constant of a section meshed
//! with 6-node triangles. These are the properties a beam that twists needs; the thesis's
//! lateral Timoshenko beam (2.4.1) has none of them, and the thesis's review points to a
//! model with torsion and shear-centre eccentricity for the lateral rail ([72], 2.2.1.2).
//! Here they feed the lateral-torsional beam of [`super::lateral_torsional`].
//!
//! With the section in the (x, y) plane and the twist rate tau about a pole P, the warping
//! displacement is u_z = tau omega_P(x, y), where omega_P is harmonic with
//! d omega_P / dn = (y - y_P) n_x - (x - x_P) n_y on the boundary (Timoshenko and Goodier,
//! Theory of Elasticity, 3rd ed., 1970, ch. 10). omega minimises
//!
//! ```text
//! int (omega_x - (y - y_P))^2 + (omega_y + (x - x_P))^2 dA     (the shear energy / (G tau^2 / 2))
//! ```
//!
//! whose minimum is J (the same for every pole). Poles differ by a linear function,
//! omega_P = omega_C - y_P x + x_P y (centroidal x, y); the shear centre S is the pole whose
//! warping function is orthogonal to x and y (Trefftz's definition), and the warping
//! constant is Gamma = int omega_S^2 dA with int omega_S dA = 0.

use crate::fe::element::TRIANGLE_GAUSS_6;
use crate::mesh::Mesh;
use crate::numerics::dot;
use crate::numerics::sparse::{SparseError, SymmetricPattern};

/// Section properties of a twisting beam, in the mesh's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorsionProperties {
    /// Area [m^2].
    pub area: f64,
    /// Centroid (x, y) [m].
    pub centroid: [f64; 2],
    /// int (x - x_c)^2 dA: bending about the vertical (y) axis [m^4].
    pub second_moment_about_vertical: f64,
    /// int (y - y_c)^2 dA: bending about the horizontal (x) axis [m^4].
    pub second_moment_about_horizontal: f64,
    /// int (x - x_c)(y - y_c) dA [m^4].
    pub product_moment: f64,
    /// Saint-Venant torsion constant J [m^4].
    pub torsion_constant: f64,
    /// Shear centre (x, y) [m].
    pub shear_centre: [f64; 2],
    /// Warping constant Gamma = int omega_S^2 dA [m^6].
    pub warping_constant: f64,
}

impl TorsionProperties {
    /// Polar second moment about the shear centre, int (x - x_S)^2 + (y - y_S)^2 dA [m^4].
    pub fn polar_moment_about_shear_centre(&self) -> f64 {
        let [dx, dy] = [0, 1].map(|d| self.shear_centre[d] - self.centroid[d]);
        self.second_moment_about_vertical
            + self.second_moment_about_horizontal
            + self.area * (dx * dx + dy * dy)
    }

    /// Computes the properties of `mesh` (one warping solve on its quadratic elements).
    pub fn of_mesh(mesh: &Mesh) -> Result<Self, SparseError> {
        let (area, centroid, [ixx, iyy, ixy]) = moments(mesh);
        // The warping function about the centroid, its value at node 0 held at zero (the
        // Neumann problem fixes omega up to a constant; the load is compatible).
        let nodes = mesh.nodes.len();
        let free: Vec<Option<usize>> = (0..nodes).map(|n| n.checked_sub(1)).collect();
        let pattern =
            SymmetricPattern::new(mesh.elements.len(), |e| mesh.elements[e].to_vec(), &free)?;
        let mut laplacian = pattern.zeros();
        let mut load = vec![0.0; nodes];
        for e in 0..mesh.elements.len() {
            let mut element = [0.0; 36];
            for &(xi, eta, weight) in &TRIANGLE_GAUSS_6 {
                let p = mesh.map_point(e, xi, eta);
                let w = weight * p.jacobian;
                let (x, y) = (p.point[0] - centroid[0], p.point[1] - centroid[1]);
                for a in 0..6 {
                    for b in 0..6 {
                        element[6 * a + b] +=
                            w * (p.d_first[a] * p.d_first[b] + p.d_second[a] * p.d_second[b]);
                    }
                    load[mesh.elements[e][a]] += w * (p.d_first[a] * y - p.d_second[a] * x);
                }
            }
            pattern.add_element([&mut laplacian], e, [&element]);
        }
        let cholesky = pattern.factorize(&pattern.analyse()?, &laplacian)?;
        let mut reduced = load[1..].to_vec();
        cholesky.solve_in_place(&mut reduced);
        let mut warping = Vec::with_capacity(nodes);
        warping.push(0.0);
        warping.extend(reduced);
        let polar = ixx + iyy;
        let torsion_constant = polar - dot(&load, &warping);
        // int omega, int omega x, int omega y (centroidal x, y).
        let [mean, with_x, with_y] = integrate(
            mesh,
            |p, omega| {
                [
                    omega,
                    omega * (p[0] - centroid[0]),
                    omega * (p[1] - centroid[1]),
                ]
            },
            &warping,
        );
        let mean = mean / area;
        // omega_S = omega_C - y_S x + x_S y orthogonal to x and y:
        // [ixy, -ixx; iyy, -ixy] (x_S, y_S) = -(int omega x, int omega y).
        let det = ixx * iyy - ixy * ixy;
        let x_s = (with_x * ixy - with_y * ixx) / det;
        let y_s = (with_x * iyy - with_y * ixy) / det;
        let [warping_constant] = integrate(
            mesh,
            |p, omega| {
                let shifted =
                    omega - mean - y_s * (p[0] - centroid[0]) + x_s * (p[1] - centroid[1]);
                [shifted * shifted]
            },
            &warping,
        );
        Ok(Self {
            area,
            centroid,
            second_moment_about_vertical: ixx,
            second_moment_about_horizontal: iyy,
            product_moment: ixy,
            torsion_constant,
            shear_centre: [centroid[0] + x_s, centroid[1] + y_s],
            warping_constant,
        })
    }
}

/// Area, centroid and centroidal (int x^2, int y^2, int x y) of the mesh.
fn moments(mesh: &Mesh) -> (f64, [f64; 2], [f64; 3]) {
    let none = vec![0.0; mesh.nodes.len()];
    let [area, first_x, first_y] = integrate(mesh, |p, _| [1.0, p[0], p[1]], &none);
    let centroid = [first_x / area, first_y / area];
    let [ixx, iyy, ixy] = integrate(
        mesh,
        |p, _| {
            let (x, y) = (p[0] - centroid[0], p[1] - centroid[1]);
            [x * x, y * y, x * y]
        },
        &none,
    );
    (area, centroid, [ixx, iyy, ixy])
}

/// int f(point, u(point)) dA over the mesh for the nodal field `u`, with the 6-point rule
/// (exact for the products of quadratics with quadratics on straight-sided elements).
fn integrate<const K: usize>(
    mesh: &Mesh,
    f: impl Fn([f64; 2], f64) -> [f64; K],
    field: &[f64],
) -> [f64; K] {
    let mut total = [0.0; K];
    for e in 0..mesh.elements.len() {
        for &(xi, eta, weight) in &TRIANGLE_GAUSS_6 {
            let p = mesh.map_point(e, xi, eta);
            let value: f64 = (0..6)
                .map(|a| p.shape[a] * field[mesh.elements[e][a]])
                .sum();
            for (t, v) in total.iter_mut().zip(f(p.point, value)) {
                *t += weight * p.jacobian * v;
            }
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Outline, Vertex};
    use crate::mesh::{MeshOptions, mesh_outline};
    use std::f64::consts::PI;

    fn properties(vertices: Vec<Vertex>, h: f64) -> TorsionProperties {
        let mesh = mesh_outline(
            &Outline::new(vertices).unwrap(),
            &MeshOptions {
                max_element_size: h,
                ..MeshOptions::default()
            },
        )
        .unwrap();
        TorsionProperties::of_mesh(&mesh).unwrap()
    }

    fn rectangle(x0: f64, y0: f64, width: f64, height: f64) -> Vec<Vertex> {
        [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
            .map(|(a, b)| Vertex::line(x0 + a * width, y0 + b * height))
            .to_vec()
    }

    #[test]
    fn circle_twists_without_warping_about_its_centre() {
        // J = pi r^4 / 2, omega = 0, shear centre at the centre (Timoshenko and Goodier).
        let r = 0.05;
        let (cx, cy) = (0.02, 0.11);
        let circle = [(r, 0.0), (0.0, r), (-r, 0.0), (0.0, -r)]
            .map(|(x, y)| Vertex::arc(cx + x, cy + y, r))
            .to_vec();
        let p = properties(circle, 0.01);
        let exact = PI * r.powi(4) / 2.0;
        assert!((p.torsion_constant / exact - 1.0).abs() < 1e-4, "{p:?}");
        assert!((p.shear_centre[0] - cx).hypot(p.shear_centre[1] - cy) < 1e-6 * r);
        assert!(p.warping_constant < 1e-8 * r.powi(6), "{p:?}");
    }

    #[test]
    fn ellipse_matches_the_closed_form_torsion_and_warping_constants() {
        // Semi-axes a (x), b (y): J = pi a^3 b^3 / (a^2 + b^2), omega = -c x y with
        // c = (a^2 - b^2) / (a^2 + b^2), so Gamma = c^2 int x^2 y^2 dA = c^2 pi a^3 b^3 / 24.
        // The outline is an inscribed 720-gon (area 1.3e-5 below the ellipse's).
        let (a, b) = (0.06, 0.03);
        let ellipse: Vec<Vertex> = (0..720)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / 720.0;
                Vertex::line(a * t.cos(), b * t.sin())
            })
            .collect();
        let p = properties(ellipse, 0.006);
        let j = PI * a.powi(3) * b.powi(3) / (a * a + b * b);
        let c = (a * a - b * b) / (a * a + b * b);
        let gamma = c * c * PI * a.powi(3) * b.powi(3) / 24.0;
        assert!(
            (p.torsion_constant / j - 1.0).abs() < 2e-4,
            "{} {j}",
            p.torsion_constant
        );
        assert!(
            (p.warping_constant / gamma - 1.0).abs() < 2e-4,
            "{} {gamma}",
            p.warping_constant
        );
        assert!(p.shear_centre[0].hypot(p.shear_centre[1]) < 1e-6 * a);
    }

    #[test]
    fn rectangle_matches_saint_venants_series() {
        // Sides a >= b: J = a b^3 / 3 (1 - 192 b / (pi^5 a) sum_{n odd} tanh(n pi a / 2b) / n^5).
        for (a, b, h) in [(0.1, 0.1, 0.01), (0.1, 0.02, 0.004), (0.16, 0.016, 0.004)] {
            let series: f64 = (0..50)
                .map(|i| {
                    let n = (2 * i + 1) as f64;
                    (n * PI * a / (2.0 * b)).tanh() / n.powi(5)
                })
                .sum();
            let exact = a * b.powi(3) / 3.0 * (1.0 - 192.0 * b / (PI.powi(5) * a) * series);
            let p = properties(rectangle(-0.5 * a, 0.0, a, b), h);
            assert!(
                (p.torsion_constant / exact - 1.0).abs() < 2e-4,
                "{a} x {b}: {p:?}"
            );
            assert!(
                p.shear_centre[0].abs() < 1e-6 * a
                    && (p.shear_centre[1] - 0.5 * b).abs() < 1e-6 * a
            );
        }
    }

    #[test]
    fn shear_centre_of_an_unequal_i_section_tends_to_the_thin_walled_value() {
        // Flanges b1 (bottom) and b2 (top) of thickness t, centre lines d apart: thin-walled
        // theory puts the shear centre on the axis at d b2^3 / (b1^3 + b2^3) above the bottom
        // flange's centre line, and J = (b1 + b2 + d) t^3 / 3 (thin-walled beam theory, e.g.
        // Timoshenko and Gere, Theory of Elastic Stability, 2nd ed., 1961, ch. 5). The solid
        // section departs from both by O(t / b).
        let (b1, b2, d, t) = (0.12, 0.06, 0.16, 0.004);
        let half = 0.5 * t;
        let i_section = [
            (-0.5 * b1, -half),
            (0.5 * b1, -half),
            (0.5 * b1, half),
            (half, half),
            (half, d - half),
            (0.5 * b2, d - half),
            (0.5 * b2, d + half),
            (-0.5 * b2, d + half),
            (-0.5 * b2, d - half),
            (-half, d - half),
            (-half, half),
            (-0.5 * b1, half),
        ]
        .map(|(x, y)| Vertex::line(x, y))
        .to_vec();
        let p = properties(i_section, 0.002);
        let thin = d * b2.powi(3) / (b1.powi(3) + b2.powi(3));
        assert!(p.shear_centre[0].abs() < 1e-5 * d);
        assert!(
            (p.shear_centre[1] - thin).abs() < 0.002 * d,
            "{} vs {thin}",
            p.shear_centre[1]
        );
        let j_thin = (b1 + b2 + d) * t.powi(3) / 3.0;
        assert!(
            (p.torsion_constant / j_thin - 1.0).abs() < 0.015,
            "{} vs {j_thin}",
            p.torsion_constant
        );
    }

    #[test]
    fn uic54_constants_converge_with_the_mesh() {
        // No published torsion constants to compare with (the reference table omits them
        // on purpose): the 10 mm mesh of the deformable model against 5 and 2.5 mm.
        let outline = crate::track::rail_profile::RailProfile::uic54()
            .outline()
            .unwrap();
        let at = |h: f64| {
            let mesh = mesh_outline(
                &outline,
                &MeshOptions {
                    max_element_size: h,
                    ..MeshOptions::default()
                },
            )
            .unwrap();
            TorsionProperties::of_mesh(&mesh).unwrap()
        };
        let (coarse, fine, finest) = (at(0.01), at(0.005), at(0.0025));
        for p in [&coarse, &fine] {
            let j = p.torsion_constant / finest.torsion_constant - 1.0;
            let gamma = p.warping_constant / finest.warping_constant - 1.0;
            let height = p.shear_centre[1] - finest.shear_centre[1];
            assert!(
                j.abs() < 2e-3 && gamma.abs() < 5e-3 && height.abs() < 1e-4,
                "{p:?}"
            );
        }
    }
}

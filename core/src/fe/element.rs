//! Reference finite elements of a two-dimensional section (thesis 3.5.2.2: quadratic
//! elements; 2.4.3 for the rail): the 6-node triangle and the 8-node serendipity
//! quadrilateral, their shape functions, nodes in reference coordinates, Gauss rules and
//! the isoparametric map of an element to its nodes' coordinates. Every size that depends
//! on the element follows from [`ElementKind`] ([`MAX_NODES`] is the largest node count).
//!
//! Node order of an element: corners counter-clockwise (0, 1, 2 or 0, 1, 2, 3), then the
//! mid-side nodes of the edges 0-1, 1-2, ... in turn.

/// The largest node count of any element kind (the 8-node quadrilateral).
pub const MAX_NODES: usize = ElementKind::Quadrilateral8.nodes();

const _: () = assert!(ElementKind::Triangle6.nodes() <= MAX_NODES);

/// The kind of one element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementKind {
    /// Quadratic triangle: corners 0-2, mid-side nodes 3-5; reference coordinates (xi, eta)
    /// with xi, eta >= 0 and xi + eta <= 1.
    Triangle6,
    /// Quadratic serendipity quadrilateral: corners 0-3, mid-side nodes 4-7; reference
    /// coordinates in [-1, 1]^2.
    Quadrilateral8,
}

/// Six-point Gauss rule on the reference triangle (degree 4; Dunavant 1985):
/// (xi, eta, weight), weights summing to 1/2.
pub const TRIANGLE_GAUSS_6: [(f64, f64, f64); 6] = [
    (
        0.445_948_490_915_965,
        0.445_948_490_915_965,
        0.111_690_794_839_005,
    ),
    (
        0.108_103_018_168_070,
        0.445_948_490_915_965,
        0.111_690_794_839_005,
    ),
    (
        0.445_948_490_915_965,
        0.108_103_018_168_070,
        0.111_690_794_839_005,
    ),
    (
        0.091_576_213_509_771,
        0.091_576_213_509_771,
        0.054_975_871_827_661,
    ),
    (
        0.816_847_572_980_459,
        0.091_576_213_509_771,
        0.054_975_871_827_661,
    ),
    (
        0.091_576_213_509_771,
        0.816_847_572_980_459,
        0.054_975_871_827_661,
    ),
];

/// 3 x 3 Gauss-Legendre rule on [-1, 1]^2 (exact to degree 5 in each coordinate):
/// (xi, eta, weight), weights summing to 4.
pub const QUADRILATERAL_GAUSS_9: [(f64, f64, f64); 9] = {
    const A: f64 = 0.774_596_669_241_483_4; // sqrt(3/5)
    const W: [f64; 3] = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
    const X: [f64; 3] = [-A, 0.0, A];
    let mut rule = [(0.0, 0.0, 0.0); 9];
    let mut k = 0;
    while k < 9 {
        rule[k] = (X[k % 3], X[k / 3], W[k % 3] * W[k / 3]);
        k += 1;
    }
    rule
};

/// Reference coordinates of the nodes of the 6-node triangle.
pub const TRIANGLE_NODES: [(f64, f64); ElementKind::Triangle6.nodes()] = [
    (0.0, 0.0),
    (1.0, 0.0),
    (0.0, 1.0),
    (0.5, 0.0),
    (0.5, 0.5),
    (0.0, 0.5),
];

/// Reference coordinates of the nodes of the 8-node quadrilateral.
pub const QUADRILATERAL_NODES: [(f64, f64); ElementKind::Quadrilateral8.nodes()] = [
    (-1.0, -1.0),
    (1.0, -1.0),
    (1.0, 1.0),
    (-1.0, 1.0),
    (0.0, -1.0),
    (1.0, 0.0),
    (0.0, 1.0),
    (-1.0, 0.0),
];

impl ElementKind {
    /// Number of nodes.
    pub const fn nodes(self) -> usize {
        match self {
            Self::Triangle6 => 6,
            Self::Quadrilateral8 => 8,
        }
    }

    /// Number of corners (and edges).
    pub const fn corners(self) -> usize {
        match self {
            Self::Triangle6 => 3,
            Self::Quadrilateral8 => 4,
        }
    }

    /// The Gauss rule the element matrices are integrated with.
    pub fn gauss_rule(self) -> &'static [(f64, f64, f64)] {
        match self {
            Self::Triangle6 => &TRIANGLE_GAUSS_6,
            Self::Quadrilateral8 => &QUADRILATERAL_GAUSS_9,
        }
    }

    /// Reference coordinates of the nodes, in node order.
    pub fn natural_coordinates(self) -> &'static [(f64, f64)] {
        match self {
            Self::Triangle6 => &TRIANGLE_NODES,
            Self::Quadrilateral8 => &QUADRILATERAL_NODES,
        }
    }

    /// Shape functions at (xi, eta) and their derivatives with respect to xi and eta
    /// (entries beyond the node count are zero).
    pub fn shape_functions(self, xi: f64, eta: f64) -> ([f64; MAX_NODES], [[f64; MAX_NODES]; 2]) {
        let mut n = [0.0; MAX_NODES];
        let mut d = [[0.0; MAX_NODES]; 2];
        match self {
            Self::Triangle6 => {
                let (values, derivatives) = triangle_shape_functions(xi, eta);
                n[..6].copy_from_slice(&values);
                d[0][..6].copy_from_slice(&derivatives[0]);
                d[1][..6].copy_from_slice(&derivatives[1]);
            }
            Self::Quadrilateral8 => {
                for (k, &(xk, ek)) in QUADRILATERAL_NODES.iter().enumerate() {
                    let (x, e) = (xi * xk, eta * ek);
                    if k < 4 {
                        n[k] = 0.25 * (1.0 + x) * (1.0 + e) * (x + e - 1.0);
                        d[0][k] = 0.25 * xk * (1.0 + e) * (2.0 * x + e);
                        d[1][k] = 0.25 * ek * (1.0 + x) * (x + 2.0 * e);
                    } else if xk == 0.0 {
                        n[k] = 0.5 * (1.0 - xi * xi) * (1.0 + e);
                        d[0][k] = -xi * (1.0 + e);
                        d[1][k] = 0.5 * ek * (1.0 - xi * xi);
                    } else {
                        n[k] = 0.5 * (1.0 + x) * (1.0 - eta * eta);
                        d[0][k] = 0.5 * xk * (1.0 - eta * eta);
                        d[1][k] = -eta * (1.0 + x);
                    }
                }
            }
        }
        (n, d)
    }
}

/// One element: its kind and nodes (corners counter-clockwise, then mid-side nodes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Element {
    kind: ElementKind,
    nodes: [usize; MAX_NODES],
}

impl Element {
    pub fn triangle(nodes: [usize; ElementKind::Triangle6.nodes()]) -> Self {
        let mut all = [0; MAX_NODES];
        all[..nodes.len()].copy_from_slice(&nodes);
        Self {
            kind: ElementKind::Triangle6,
            nodes: all,
        }
    }

    pub fn quadrilateral(nodes: [usize; ElementKind::Quadrilateral8.nodes()]) -> Self {
        Self {
            kind: ElementKind::Quadrilateral8,
            nodes,
        }
    }

    pub fn kind(&self) -> ElementKind {
        self.kind
    }

    /// The corner nodes, counter-clockwise.
    pub fn corners(&self) -> &[usize] {
        &self.nodes[..self.kind.corners()]
    }

    /// The quadratic edges `[corner, mid-side, corner]`, counter-clockwise.
    pub fn edges(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        let c = self.kind.corners();
        (0..c).map(move |k| [self.nodes[k], self.nodes[c + k], self.nodes[(k + 1) % c]])
    }
}

impl Element {
    /// The isoparametric map of this element at (xi, eta), `coordinates` being the
    /// coordinates of the mesh's nodes.
    pub fn map_point(&self, coordinates: &[[f64; 2]], xi: f64, eta: f64) -> MappedPoint {
        let el = self;
        let count = el.len();
        let (shape, d) = el.kind().shape_functions(xi, eta);
        let (mut x_xi, mut y_xi, mut x_eta, mut y_eta) = (0.0, 0.0, 0.0, 0.0);
        let mut point = [0.0; 2];
        for k in 0..count {
            let [x, y] = coordinates[el[k]];
            x_xi += d[0][k] * x;
            y_xi += d[0][k] * y;
            x_eta += d[1][k] * x;
            y_eta += d[1][k] * y;
            point[0] += shape[k] * x;
            point[1] += shape[k] * y;
        }
        let jacobian = x_xi * y_eta - y_xi * x_eta;
        let mut d_first = [0.0; MAX_NODES];
        let mut d_second = [0.0; MAX_NODES];
        for k in 0..count {
            d_first[k] = (y_eta * d[0][k] - y_xi * d[1][k]) / jacobian;
            d_second[k] = (-x_eta * d[0][k] + x_xi * d[1][k]) / jacobian;
        }
        MappedPoint {
            shape,
            d_first,
            d_second,
            point,
            jacobian,
        }
    }
}

impl AsRef<[usize]> for Element {
    fn as_ref(&self) -> &[usize] {
        self
    }
}

/// An element is its node list.
impl std::ops::Deref for Element {
    type Target = [usize];

    fn deref(&self) -> &[usize] {
        &self.nodes[..self.kind.nodes()]
    }
}

/// Shape functions of the 6-node triangle at (xi, eta) and their derivatives.
pub fn triangle_shape_functions(
    xi: f64,
    eta: f64,
) -> (
    [f64; ElementKind::Triangle6.nodes()],
    [[f64; ElementKind::Triangle6.nodes()]; 2],
) {
    let zeta = 1.0 - xi - eta;
    let n = [
        zeta * (2.0 * zeta - 1.0),
        xi * (2.0 * xi - 1.0),
        eta * (2.0 * eta - 1.0),
        4.0 * zeta * xi,
        4.0 * xi * eta,
        4.0 * eta * zeta,
    ];
    let d_xi = [
        1.0 - 4.0 * zeta,
        4.0 * xi - 1.0,
        0.0,
        4.0 * (zeta - xi),
        4.0 * eta,
        -4.0 * eta,
    ];
    let d_eta = [
        1.0 - 4.0 * zeta,
        0.0,
        4.0 * eta - 1.0,
        -4.0 * xi,
        4.0 * xi,
        4.0 * (zeta - eta),
    ];
    (n, [d_xi, d_eta])
}

/// The isoparametric map of one element at one reference point.

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MappedPoint {
    /// Shape function values (the element's node count of them; zero beyond).
    pub shape: [f64; MAX_NODES],
    /// Shape function derivatives with respect to the first and second node coordinate.
    pub d_first: [f64; MAX_NODES],
    pub d_second: [f64; MAX_NODES],
    /// The mapped point (node coordinates interpolated).
    pub point: [f64; 2],
    /// Jacobian determinant of the map.
    pub jacobian: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadrilateral_shape_functions_interpolate_and_sum_to_one() {
        let kind = ElementKind::Quadrilateral8;
        for (j, &(xj, ej)) in QUADRILATERAL_NODES.iter().enumerate() {
            let (n, _) = kind.shape_functions(xj, ej);
            for (k, &value) in n.iter().enumerate() {
                let expected = if k == j { 1.0 } else { 0.0 };
                assert!((value - expected).abs() < 1e-15, "N_{k} at node {j}");
            }
        }
        let step = 1e-6;
        for &(xi, eta) in &[(0.3, -0.7), (-0.2, 0.1), (0.9, 0.9)] {
            let (n, d) = kind.shape_functions(xi, eta);
            assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            assert!(d[0].iter().sum::<f64>().abs() < 1e-14);
            assert!(d[1].iter().sum::<f64>().abs() < 1e-14);
            let (plus, _) = kind.shape_functions(xi + step, eta);
            let (minus, _) = kind.shape_functions(xi - step, eta);
            let (up, _) = kind.shape_functions(xi, eta + step);
            let (down, _) = kind.shape_functions(xi, eta - step);
            for k in 0..kind.nodes() {
                assert!((d[0][k] - (plus[k] - minus[k]) / (2.0 * step)).abs() < 1e-8);
                assert!((d[1][k] - (up[k] - down[k]) / (2.0 * step)).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn gauss_rule_9_integrates_degree_5_exactly() {
        // int over [-1, 1]^2 of xi^a eta^b = (2 / (a + 1)) (2 / (b + 1)) for even a, b.
        let exact_1d = |a: i32| {
            if a % 2 == 1 {
                0.0
            } else {
                2.0 / f64::from(a + 1)
            }
        };
        for (a, b) in [(0, 0), (1, 2), (4, 0), (2, 2), (5, 4), (4, 4)] {
            let rule: f64 = QUADRILATERAL_GAUSS_9
                .iter()
                .map(|&(x, y, w)| w * x.powi(a) * y.powi(b))
                .sum();
            let exact = exact_1d(a) * exact_1d(b);
            assert!((rule - exact).abs() < 1e-14, "{a} {b}: {rule} vs {exact}");
        }
    }

    #[test]
    fn gauss_rule_integrates_degree_4_exactly() {
        // int over the reference triangle of xi^a eta^b = a! b! / (a + b + 2)!.
        let factorial = |n: u32| (1..=n).product::<u32>() as f64;
        for (a, b) in [(0, 0), (1, 0), (2, 1), (4, 0), (2, 2), (0, 3)] {
            let rule: f64 = TRIANGLE_GAUSS_6
                .iter()
                .map(|&(x, y, w)| w * x.powi(a) * y.powi(b))
                .sum();
            let exact = factorial(a as u32) * factorial(b as u32) / factorial((a + b + 2) as u32);
            assert!((rule - exact).abs() < 1e-12, "{a} {b}: {rule} vs {exact}");
        }
    }
}

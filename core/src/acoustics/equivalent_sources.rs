//! Two-dimensional equivalent sources (thesis 2.6.2.3, Eq. 2.113-2.135): the sound power
//! per unit length W' radiated by a long body of uniform cross-section whose surface S
//! vibrates with normal velocity v(s) (time dependence exp(i w t)).
//!
//! Triplets (a monopole and x- and y-dipoles, Hankel functions of the second kind, Eq.
//! 2.115) sit inside the body; their normal pressure gradients gamma (Eq. 2.127-2.129) must
//! reproduce -i w rho v on S (Eq. 2.116-2.117), and the power is W' = 1/2 int_S Re(p v^*) ds
//! (Eq. 2.135) with the source pressures alpha (Eq. 2.123-2.125); here the power is taken
//! through a circle at infinity from the sources' far field, which equals Eq. 2.135 for an
//! exact fit and stays positive (and stable) when the fit is approximate.
//!
//! Two deviations from 2.6.2.3, both forced by numerics and checked in the tests:
//! * The strengths are the least-squares fit of the normal velocity over S (weighted by
//!   the surface length; columns scaled to unit norm, Tikhonov-regularised, by Householder
//!   QR), not the
//!   projection on the source pressures of Eq. 2.130, which is numerically singular for
//!   the 100+ triplets a rail needs (it returned negative powers).
//! * The triplets sit on a curve inside the surface (every few millimetres along it, at
//!   half the local half-thickness), not on the centre lines of four boxes: a centre line
//!   of sources cannot produce the opposite normal velocities of the two faces of a thin
//!   part (a translating 140 x 10 mm strip was fitted with 60 % velocity error and 5-6 dB
//!   too little power whatever the regularisation), while the offset curve converges
//!   (an elliptic cylinder matches the exact low-frequency dipole within 0.5 dB at every
//!   aspect ratio, the rail's powers change by less than 0.5 dB from 5 to 2 mm spacing).

use crate::geometry::{SourceBox, SurfacePoint};
use faer::linalg::solvers::{Qr, SolveLstsq};
use faer::{Mat, c64};
use num_complex::Complex64;

/// Hankel functions of the second kind H_0, H_1, H_2 at x > 0.
pub fn hankel2(x: f64) -> [Complex64; 3] {
    let h0 = Complex64::new(libm::j0(x), -libm::y0(x));
    let h1 = Complex64::new(libm::j1(x), -libm::y1(x));
    let h2 = h1 * (2.0 / x) - h0;
    [h0, h1, h2]
}

/// The thesis's placement (2.6.2.3): triplets along the centre lines of `boxes`, half the
/// box thickness apart, centred so that the end ones keep half a spacing from the box ends.
pub fn box_sources(boxes: &[SourceBox]) -> Vec<[f64; 2]> {
    let mut sources = Vec::new();
    for b in boxes {
        let spacing = 0.5 * b.thickness;
        let length = (b.end[0] - b.start[0]).hypot(b.end[1] - b.start[1]);
        let count = ((length - spacing) / spacing).floor().max(0.0) as usize + 1;
        let used = (count - 1) as f64 * spacing;
        for i in 0..count {
            let t = if length > 0.0 {
                ((length - used) / 2.0 + i as f64 * spacing) / length
            } else {
                0.5
            };
            sources.push([
                b.start[0] + t * (b.end[0] - b.start[0]),
                b.start[1] + t * (b.end[1] - b.start[1]),
            ]);
        }
    }
    sources
}

/// Triplet positions on a curve inside the surface: every `spacing` [m] along the surface
/// (the points must run counter-clockwise, in order), moved inwards by `depth` times the
/// local half thickness (half the distance to the nearest surface point facing the other
/// way), and never deeper than `spacing`.
pub fn offset_sources(surface: &[SurfacePoint], spacing: f64, depth: f64) -> Vec<[f64; 2]> {
    let mut sources = Vec::new();
    let mut travelled = f64::INFINITY;
    for p in surface {
        travelled += p.weight;
        if travelled < spacing {
            continue;
        }
        travelled = 0.0;
        let thickness = surface
            .iter()
            .filter(|q| q.normal[0] * p.normal[0] + q.normal[1] * p.normal[1] < -0.5)
            .map(|q| (q.position[0] - p.position[0]).hypot(q.position[1] - p.position[1]))
            .fold(f64::INFINITY, f64::min);
        let inset = (depth * 0.5 * thickness).min(spacing);
        if inset.is_finite() && inset > 0.0 {
            sources.push([
                p.position[0] - inset * p.normal[0],
                p.position[1] - inset * p.normal[1],
            ]);
        }
    }
    sources
}

/// Surface points of a rectangle `[x0, x1] x [y0, y1]`, each side cut into `per_side`
/// panels (midpoint rule), counter-clockwise from the bottom side.
pub fn rectangle_surface(x: [f64; 2], y: [f64; 2], per_side: usize) -> Vec<SurfacePoint> {
    let corners = [[x[0], y[0]], [x[1], y[0]], [x[1], y[1]], [x[0], y[1]]];
    let mut points = Vec::with_capacity(4 * per_side);
    for side in 0..4 {
        let (a, b) = (corners[side], corners[(side + 1) % 4]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let length = dx.hypot(dy);
        for i in 0..per_side {
            let t = (i as f64 + 0.5) / per_side as f64;
            points.push(SurfacePoint {
                position: [a[0] + t * dx, a[1] + t * dy],
                normal: [dy / length, -dx / length],
                weight: length / per_side as f64,
            });
        }
    }
    points
}

/// Angles of the far-field quadrature (exact for source fields with up to ~100 lobes,
/// i.e. bodies up to about 15 wavelengths across).
const FAR_FIELD_ANGLES: usize = 256;

/// Tikhonov parameter relative to the largest singular value of the (column-scaled) fit.
const REGULARISATION: f64 = 1e-10;

/// The largest singular value of `matrix`, by power iteration on its normal matrix (to
/// 0.1 %: it only sets the regularisation).
fn largest_singular_value(matrix: &Mat<c64>) -> f64 {
    let n = matrix.ncols();
    let mut x = Mat::<c64>::from_fn(n, 1, |i, _| c64::from(1.0 + (i % 7) as f64 / 7.0));
    let mut estimate = 0.0;
    for _ in 0..100 {
        let normal = matrix.adjoint() * (matrix * &x);
        let norm = normal.norm_l2();
        if !(norm.is_finite() && norm > 0.0) {
            return 0.0;
        }
        let next = (norm / x.norm_l2()).sqrt();
        x = Mat::<c64>::from_fn(n, 1, |i, _| normal[(i, 0)] / norm);
        if (next - estimate).abs() <= 1e-3 * next {
            return next;
        }
        estimate = next;
    }
    estimate
}

/// The smallest singular value of the upper triangular `r` (that of the matrix it is the R
/// factor of), by inverse iteration on R^H R (to 1 %: it only decides the regularisation).
fn smallest_singular_value(r: faer::MatRef<'_, c64>) -> f64 {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let n = r.ncols();
    let mut x = Mat::<c64>::from_fn(n, 1, |i, _| c64::from(1.0 + (i % 5) as f64 / 5.0));
    let mut estimate = f64::INFINITY;
    for _ in 0..50 {
        let mut y = x.clone();
        solve_lower_triangular_in_place(r.adjoint(), y.as_mut(), faer::Par::Seq);
        solve_upper_triangular_in_place(r, y.as_mut(), faer::Par::Seq);
        let norm = y.norm_l2();
        if !(norm.is_finite() && norm > 0.0) {
            return 0.0;
        }
        // |(R^H R)^-1 x| / |x| tends to 1 / sigma_min^2.
        let next = (x.norm_l2() / norm).sqrt();
        x = Mat::<c64>::from_fn(n, 1, |i, _| y[(i, 0)] / norm);
        if (next - estimate).abs() <= 1e-2 * next {
            return next;
        }
        estimate = next;
    }
    estimate
}

/// Condition number up to which the fit is solved without the Tikhonov term: at most
/// lambda / sigma_min = 1e-2 there, so no filter factor s^2 / (s^2 + lambda^2) is below
/// 0.9999 and the two solutions agree to 1e-4.
const PLAIN_CONDITION: f64 = 1e8;

/// How the least-squares fit is solved.
enum FitFactors {
    /// QR of the column-scaled gradient matrix A: conditioned well enough that the Tikhonov
    /// term would change nothing.
    Plain(Qr<c64>),
    /// QR of A stacked on lambda I: min |A x - b|^2 + lambda^2 |x|^2 as one least-squares
    /// problem (the SVD's filter s / (s^2 + lambda^2) gives the same strengths at several
    /// times the cost; test `tikhonov_qr_equals_the_filtered_svd`).
    Regularised(Qr<c64>),
}

/// Factors the fit of `gradient` with its columns scaled by `column_scale`.
fn fit_factors(gradient: &Mat<c64>, column_scale: &[f64]) -> FitFactors {
    let (points, unknowns) = (gradient.nrows(), column_scale.len());
    let scaled = Mat::<c64>::from_fn(points, unknowns, |i, j| gradient[(i, j)] * column_scale[j]);
    let largest = largest_singular_value(&scaled);
    if points >= unknowns {
        let plain = scaled.qr();
        let smallest = smallest_singular_value(plain.thin_R());
        if smallest > 0.0 && largest / smallest <= PLAIN_CONDITION {
            return FitFactors::Plain(plain);
        }
    }
    let lambda = REGULARISATION * largest;
    let augmented = Mat::<c64>::from_fn(points + unknowns, unknowns, |i, j| {
        if i < points {
            scaled[(i, j)]
        } else if i - points == j {
            c64::from(lambda)
        } else {
            c64::from(0.0)
        }
    });
    FitFactors::Regularised(augmented.qr())
}

/// The equivalent-source problem of one body at one frequency, decomposed once and solved
/// for any number of surface velocity patterns.
pub struct EquivalentSources {
    /// Normal pressure gradients gamma, rows scaled by the square root of the weight.
    gradient: Mat<c64>,
    weights: Vec<f64>,
    /// The fit's QR factors; `None` for a non-finite matrix.
    factors: Option<FitFactors>,
    /// The unit-norm scaling of the gradient's columns, folded back into the strengths.
    column_scale: Vec<f64>,
    sources: Vec<[f64; 2]>,
    wavenumber: f64,
    omega: f64,
    air_density: f64,
}

impl EquivalentSources {
    /// Sets up the fit for `surface`, triplets at `sources`, angular frequency `omega`.
    pub fn new(
        surface: &[SurfacePoint],
        sources: &[[f64; 2]],
        omega: f64,
        sound_speed: f64,
        air_density: f64,
    ) -> Self {
        let k = omega / sound_speed;
        let (points, unknowns) = (surface.len(), 3 * sources.len());
        let mut gradient = Mat::<c64>::zeros(points, unknowns);
        for (i, p) in surface.iter().enumerate() {
            let root_weight = p.weight.sqrt();
            for (m, s) in sources.iter().enumerate() {
                let (dx, dy) = (p.position[0] - s[0], p.position[1] - s[1]);
                let r = dx.hypot(dy);
                let (cos, sin) = (dx / r, dy / r);
                let [h0, h1, h2] = hankel2(k * r);
                let dot = |v: [f64; 2]| v[0] * p.normal[0] + v[1] * p.normal[1];
                let (n_r, n_t) = (dot([cos, sin]), dot([-sin, cos]));
                // Eq. 2.123-2.129 with d/dr H_1(kr) = k (H_0 - H_2) / 2.
                let d_h1 = (h0 - h2) * (k / 2.0);
                gradient[(i, 3 * m)] = -h1 * (k * n_r * root_weight);
                gradient[(i, 3 * m + 1)] = (d_h1 * cos * n_r - h1 * (sin / r) * n_t) * root_weight;
                gradient[(i, 3 * m + 2)] = (d_h1 * sin * n_r + h1 * (cos / r) * n_t) * root_weight;
            }
        }
        let weights: Vec<f64> = surface.iter().map(|p| p.weight).collect();
        // Columns scaled to unit norm first: monopole and dipole columns differ by orders of
        // magnitude near the surface, and the truncation must compare shapes, not scales.
        let column_scale: Vec<f64> = (0..unknowns)
            .map(|j| {
                let norm = gradient
                    .col(j)
                    .iter()
                    .map(|x| x.norm_sqr())
                    .sum::<f64>()
                    .sqrt();
                if norm > 0.0 { 1.0 / norm } else { 0.0 }
            })
            .collect();
        let finite = (0..unknowns).all(|j| gradient.col(j).iter().all(|x| x.is_finite()));
        let factors = finite.then(|| fit_factors(&gradient, &column_scale));
        Self {
            gradient,
            weights,
            factors,
            column_scale,
            sources: sources.to_vec(),
            wavenumber: k,
            omega,
            air_density,
        }
    }

    /// Whether the fit needed the Tikhonov term (condition number beyond 1e8).
    #[cfg(test)]
    pub(crate) fn is_regularised(&self) -> bool {
        matches!(self.factors, Some(FitFactors::Regularised(_)))
    }

    /// W' [W/m] for each column of `velocities` (normal velocity at the surface points).
    pub fn power(&self, velocities: &Mat<c64>) -> Vec<f64> {
        self.solve(velocities).0
    }

    /// Powers of the sources with strengths `strengths` (columns; A_1, A_2, A_3 per triplet)
    /// through a circle at infinity: with
    /// H_n(kr) ~ sqrt(2 / (pi k r)) exp(-i (kr - n pi / 2 - pi / 4)),
    /// W' = 1 / (2 rho c) (2 / (pi k)) int |sum_m exp(i k r^ . x_m)
    /// (A_1 + i A_2 cos t + i A_3 sin t)|^2 dt; the far-field amplitudes of all columns are
    /// one matrix product.
    fn far_field_powers(&self, strengths: &Mat<c64>) -> Vec<f64> {
        let k = self.wavenumber;
        let sound_speed = self.omega / k;
        let i = c64::new(0.0, 1.0);
        let mut far_field = Mat::<c64>::zeros(FAR_FIELD_ANGLES, 3 * self.sources.len());
        for step in 0..FAR_FIELD_ANGLES {
            let t = 2.0 * std::f64::consts::PI * step as f64 / FAR_FIELD_ANGLES as f64;
            let (sin, cos) = t.sin_cos();
            for (m, s) in self.sources.iter().enumerate() {
                let phase = c64::new(0.0, k * (s[0] * cos + s[1] * sin)).exp();
                far_field[(step, 3 * m)] = phase;
                far_field[(step, 3 * m + 1)] = phase * i * cos;
                far_field[(step, 3 * m + 2)] = phase * i * sin;
            }
        }
        let amplitudes = &far_field * strengths;
        let scale = 2.0 * std::f64::consts::PI
            / FAR_FIELD_ANGLES as f64
            / (2.0 * self.air_density * sound_speed)
            * 2.0
            / (std::f64::consts::PI * k);
        (0..strengths.ncols())
            .map(|j| scale * amplitudes.col(j).iter().map(|a| a.norm_sqr()).sum::<f64>())
            .collect()
    }

    /// The relative rms error of the fitted normal velocity over the surface, per column.
    pub fn fit_error(&self, velocities: &Mat<c64>) -> Vec<f64> {
        self.solve(velocities).1
    }

    /// The triplet strengths fitting the weighted normal pressure gradients `target`.
    fn strengths(&self, target: &Mat<c64>) -> Mat<c64> {
        let (points, unknowns) = (self.gradient.nrows(), self.column_scale.len());
        let solved = |factors: &Qr<c64>, rows: usize| {
            let mut rhs = Mat::<c64>::zeros(rows, target.ncols());
            rhs.as_mut().subrows_mut(0, points).copy_from(target);
            factors.solve_lstsq_in_place(&mut rhs);
            Mat::<c64>::from_fn(unknowns, target.ncols(), |i, j| {
                rhs[(i, j)] * self.column_scale[i]
            })
        };
        match &self.factors {
            Some(FitFactors::Plain(factors)) => solved(factors, points),
            Some(FitFactors::Regularised(factors)) => solved(factors, points + unknowns),
            None => Mat::zeros(unknowns, target.ncols()),
        }
    }

    fn solve(&self, velocities: &Mat<c64>) -> (Vec<f64>, Vec<f64>) {
        let scale = c64::new(0.0, -self.omega * self.air_density);
        let target = Mat::<c64>::from_fn(velocities.nrows(), velocities.ncols(), |i, j| {
            velocities[(i, j)] * (self.weights[i].sqrt() * scale)
        });
        let strengths = self.strengths(&target);
        let fitted = &self.gradient * &strengths;
        let powers = self.far_field_powers(&strengths);
        let errors = (0..velocities.ncols())
            .map(|j| {
                let (mut residual, mut norm) = (0.0, 0.0);
                for i in 0..velocities.nrows() {
                    residual += (fitted[(i, j)] - target[(i, j)]).norm_sqr();
                    norm += target[(i, j)].norm_sqr();
                }
                (residual / norm).sqrt()
            })
            .collect();
        (powers, errors)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const C: f64 = 343.0;
    const RHO: f64 = 1.21;

    fn circle(radius: f64, count: usize) -> Vec<SurfacePoint> {
        (0..count)
            .map(|i| {
                let t = 2.0 * PI * (i as f64 + 0.5) / count as f64;
                SurfacePoint {
                    position: [radius * t.cos(), radius * t.sin()],
                    normal: [t.cos(), t.sin()],
                    weight: 2.0 * PI * radius / count as f64,
                }
            })
            .collect()
    }

    fn ring(radius: f64, count: usize) -> Vec<[f64; 2]> {
        (0..count)
            .map(|i| {
                let t = 2.0 * PI * i as f64 / count as f64;
                [radius * t.cos(), radius * t.sin()]
            })
            .collect()
    }

    /// Exact W' of a cylinder of radius a with v_n = cos(n theta): the field
    /// p = -i rho c H_n(kr) / H_n'(ka) cos(n theta).
    fn exact_power(n: usize, a: f64, omega: f64) -> f64 {
        let k = omega / C;
        let [h0, h1, h2] = hankel2(k * a);
        let (h, dh) = if n == 0 {
            (h0, -h1)
        } else {
            (h1, (h0 - h2) * 0.5)
        };
        let impedance = Complex64::new(0.0, -RHO * C) * h / dh;
        let circumference_mean = if n == 0 { 1.0 } else { 0.5 };
        0.5 * impedance.re * 2.0 * PI * a * circumference_mean
    }

    fn db(x: f64) -> f64 {
        10.0 * x.log10()
    }

    #[test]
    fn hankel_functions_match_tabulated_values() {
        // Abramowitz & Stegun Table 9.1 at x = 1: J0 0.7651976866, Y0 0.0882569642,
        // J1 0.4400505857, Y1 -0.7812128213; J2(1) = 0.1149034849, Y2(1) = -1.6506826068.
        let [h0, h1, h2] = hankel2(1.0);
        for (value, re, im) in [
            (h0, 0.765_197_686_6, -0.088_256_964_2),
            (h1, 0.440_050_585_7, 0.781_212_821_3),
            (h2, 0.114_903_484_9, 1.650_682_606_8),
        ] {
            assert!((value.re - re).abs() < 1e-9 && (value.im - im).abs() < 1e-9);
        }
    }

    #[test]
    fn pulsating_and_oscillating_cylinders_match_the_exact_solution() {
        // Sources on a ring at half the radius; ka from 0.05 to 10.
        let a = 0.1;
        let surface = circle(a, 128);
        let sources = ring(0.5 * a, 12);
        for ka in [0.05, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0] {
            let omega = ka * C / a;
            let esm = EquivalentSources::new(&surface, &sources, omega, C, RHO);
            for n in [0usize, 1] {
                let v = Mat::<c64>::from_fn(surface.len(), 1, |i, _| {
                    let t = surface[i].position[1].atan2(surface[i].position[0]);
                    c64::from((n as f64 * t).cos())
                });
                let power = esm.power(&v)[0];
                let error = db(power) - db(exact_power(n, a, omega));
                assert!(error.abs() < 0.5, "ka {ka}, n {n}: {error:+.3} dB");
            }
        }
    }

    /// Points on an ellipse with semi-axes a (x) and b (y), counter-clockwise.
    fn ellipse(a: f64, b: f64, count: usize) -> Vec<SurfacePoint> {
        (0..count)
            .map(|i| {
                let t = 2.0 * PI * (i as f64 + 0.5) / count as f64;
                let (dx, dy) = (-a * t.sin(), b * t.cos());
                let length = dx.hypot(dy);
                SurfacePoint {
                    position: [a * t.cos(), b * t.sin()],
                    normal: [dy / length, -dx / length],
                    weight: length * 2.0 * PI / count as f64,
                }
            })
            .collect()
    }

    #[test]
    fn tikhonov_qr_equals_the_filtered_svd() {
        // A 140 x 10 mm strip with offset sources every 2.5 mm (a well-conditioned fit,
        // solved by plain QR), and the same sources with a second triplet 1 um beside each
        // (condition number beyond 1e10 after column scaling: QR of A over lambda I).
        // Either way the strengths are those of the SVD filter s / (s^2 + lambda^2): two
        // formulations of the same Tikhonov solution.
        let (w, t) = (0.14, 0.01);
        let surface = rectangle_surface([-w / 2.0, w / 2.0], [-t / 2.0, t / 2.0], 200);
        let patterns = Mat::<c64>::from_fn(surface.len(), 3, |i, j| {
            let p = &surface[i];
            c64::from(match j {
                0 => p.normal[1],
                1 => p.normal[0],
                _ => p.normal[1] * (PI * p.position[0] / w).cos(),
            })
        });
        let offset = offset_sources(&surface, 0.0025, 0.5);
        let doubled: Vec<[f64; 2]> = offset
            .iter()
            .flat_map(|s| [*s, [s[0] + 1e-6, s[1]]])
            .collect();
        for (sources, regularised) in [(offset, false), (doubled, true)] {
            for f in [100.0, 5000.0] {
                let omega = 2.0 * PI * f;
                let esm = EquivalentSources::new(&surface, &sources, omega, C, RHO);
                let scale = c64::new(0.0, -omega * RHO);
                let target = Mat::<c64>::from_fn(surface.len(), 3, |i, j| {
                    patterns[(i, j)] * (esm.weights[i].sqrt() * scale)
                });
                let scaled =
                    Mat::<c64>::from_fn(esm.gradient.nrows(), esm.gradient.ncols(), |i, j| {
                        esm.gradient[(i, j)] * esm.column_scale[j]
                    });
                let svd = scaled.thin_svd().unwrap();
                let singular: Vec<f64> = svd.S().column_vector().iter().map(|s| s.re).collect();
                let condition = singular[0] / singular[singular.len() - 1];
                assert_eq!(
                    esm.is_regularised(),
                    regularised,
                    "{} sources, {f} Hz: condition number {condition:e}",
                    sources.len()
                );
                assert!(
                    (condition > 1e10) == regularised
                        && (condition < PLAIN_CONDITION) != regularised,
                    "{} sources, {f} Hz: condition number {condition:e}",
                    sources.len()
                );
                let lambda = REGULARISATION * singular[0];
                let projected = svd.U().adjoint() * &target;
                let filtered = Mat::<c64>::from_fn(singular.len(), 3, |i, j| {
                    projected[(i, j)] * (singular[i] / (singular[i].powi(2) + lambda * lambda))
                });
                let unscaled = svd.V() * &filtered;
                let by_svd = Mat::<c64>::from_fn(unscaled.nrows(), 3, |i, j| {
                    unscaled[(i, j)] * esm.column_scale[i]
                });
                let (qr, svd) = (
                    esm.far_field_powers(&esm.strengths(&target)),
                    esm.far_field_powers(&by_svd),
                );
                // Where the fit is singular (condition number 1e16), rounding in its null
                // space is amplified up to 1 / lambda differently by the two
                // factorisations: up to 0.19 dB here, against 1e-8 dB when well-conditioned.
                let tolerance = if regularised { 0.25 } else { 1e-6 };
                for j in 0..3 {
                    let difference = 10.0 * (qr[j] / svd[j]).log10();
                    assert!(
                        difference.abs() < tolerance,
                        "{} sources, {f} Hz, pattern {j}: {difference} dB",
                        sources.len()
                    );
                }
            }
        }
    }

    #[test]
    fn centre_line_sources_cannot_fit_a_translating_strip() {
        // Why the offset curve is the default: the thesis's centre-line triplets fit a
        // 140 x 10 mm strip translating normal to itself with 65 % rms velocity error, the
        // offset curve with about half that (what remains sits at the square corners).
        let (w, t) = (0.14, 0.01);
        let surface = rectangle_surface([-w / 2.0, w / 2.0], [-t / 2.0, t / 2.0], 400);
        let v = Mat::<c64>::from_fn(surface.len(), 1, |i, _| c64::from(surface[i].normal[1]));
        let omega = 2.0 * PI * 1000.0;
        let boxes = box_sources(&[SourceBox {
            start: [-w / 2.0, 0.0],
            end: [w / 2.0, 0.0],
            thickness: t,
        }]);
        let centre = EquivalentSources::new(&surface, &boxes, omega, C, RHO).fit_error(&v)[0];
        let offset = EquivalentSources::new(
            &surface,
            &offset_sources(&surface, 0.0025, 0.5),
            omega,
            C,
            RHO,
        )
        .fit_error(&v)[0];
        assert!(
            centre > 0.6 && offset < 0.6 * centre,
            "centre line {centre:.3}, offset {offset:.3}"
        );
    }

    #[test]
    fn translating_elliptic_cylinders_radiate_as_the_exact_dipole() {
        // At low frequency a rigid body translating with velocity amplitude U radiates as a
        // 2D dipole of moment mu = (m_a / rho + A) U (Taylor's added-mass theorem),
        // W' = rho c k^3 mu^2 / 16 (time-averaged; the n = 1 cylinder's limit
        // sigma = pi (ka)^3 / 2). An ellipse translating along b has
        // m_a / rho = pi a^2 and A = pi a b. Aspect ratios up to 7 (the rail foot's).
        let f = 20.0;
        let k = 2.0 * PI * f / C;
        for (a, b) in [(0.05, 0.05), (0.07, 0.02), (0.07, 0.01)] {
            let surface = ellipse(a, b, 600);
            let sources = offset_sources(&surface, 0.004, 0.5);
            let esm = EquivalentSources::new(&surface, &sources, 2.0 * PI * f, C, RHO);
            let v = Mat::<c64>::from_fn(surface.len(), 1, |i, _| c64::from(surface[i].normal[1]));
            let mu = PI * a * (a + b);
            let exact = RHO * C * k.powi(3) * mu * mu / 16.0;
            let error = db(esm.power(&v)[0]) - db(exact);
            assert!(error.abs() < 0.5, "{a} x {b}: {error:+.3} dB");
        }
    }
}

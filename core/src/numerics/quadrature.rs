//! Globally adaptive Gauss-Kronrod quadrature (7-point Gauss, 15-point Kronrod rule, the
//! QUADPACK QK15 nodes and weights; Piessens et al., QUADPACK, Springer 1983) for complex
//! integrands on finite intervals and on [0, inf) through the map k = s t / (1 - t).

use num_complex::Complex64;

const NODES: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const KRONROD: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss weights of the nodes 1, 3, 5 and 7 above.
const GAUSS: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// One rule application: (Kronrod estimate, |Kronrod - Gauss|).
fn rule(f: &mut impl FnMut(f64) -> Complex64, a: f64, b: f64) -> (Complex64, f64) {
    let centre = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let mid = f(centre);
    let mut kronrod = mid * KRONROD[7];
    let mut gauss = mid * GAUSS[3];
    for (j, (&x, &wk)) in NODES[..7].iter().zip(&KRONROD[..7]).enumerate() {
        let pair = f(centre - half * x) + f(centre + half * x);
        kronrod += pair * wk;
        if j % 2 == 1 {
            gauss += pair * GAUSS[j / 2];
        }
    }
    (kronrod * half, ((kronrod - gauss) * half).norm())
}

/// Integral of `f` over [a, b] to a relative accuracy `tolerance`, bisecting the interval
/// with the largest error estimate until the total estimate is small enough or
/// `max_intervals` is reached. Returns (integral, error estimate).
pub fn integrate(
    mut f: impl FnMut(f64) -> Complex64,
    a: f64,
    b: f64,
    tolerance: f64,
    max_intervals: usize,
) -> (Complex64, f64) {
    let (value, error) = rule(&mut f, a, b);
    let mut intervals = vec![(a, b, value, error)];
    loop {
        let total: Complex64 = intervals.iter().map(|i| i.2).sum();
        let total_error: f64 = intervals.iter().map(|i| i.3).sum();
        if total_error <= tolerance * total.norm() || intervals.len() >= max_intervals {
            return (total, total_error);
        }
        let worst = intervals
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.3.total_cmp(&y.1.3))
            .map(|(i, _)| i)
            .expect("at least one interval");
        let (a, b, _, _) = intervals.swap_remove(worst);
        let m = 0.5 * (a + b);
        let (v1, e1) = rule(&mut f, a, m);
        let (v2, e2) = rule(&mut f, m, b);
        intervals.push((a, m, v1, e1));
        intervals.push((m, b, v2, e2));
    }
}

/// Integral of `f` over [0, inf) with the map k = scale t / (1 - t); `scale` should be of
/// the order of where `f` varies. `f` must decay faster than 1/k.
pub fn integrate_half_line(
    mut f: impl FnMut(f64) -> Complex64,
    scale: f64,
    tolerance: f64,
    max_intervals: usize,
) -> (Complex64, f64) {
    integrate(
        |t| {
            if t >= 1.0 {
                return Complex64::new(0.0, 0.0);
            }
            let k = scale * t / (1.0 - t);
            f(k) * (scale / ((1.0 - t) * (1.0 - t)))
        },
        0.0,
        1.0,
        tolerance,
        max_intervals,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_is_exact_for_polynomials_up_to_degree_22() {
        for degree in [0, 5, 13, 22] {
            let (v, _) = rule(&mut |x: f64| Complex64::new(x.powi(degree), 0.0), 0.0, 1.0);
            let exact = 1.0 / f64::from(degree + 1);
            assert!(
                (v.re - exact).abs() < 1e-14,
                "degree {degree}: {} vs {exact}",
                v.re
            );
        }
    }

    #[test]
    fn adaptive_integrals_against_closed_forms() {
        let (v, _) = integrate(
            |x| Complex64::new(x.sin(), x.cos()),
            0.0,
            std::f64::consts::PI,
            1e-12,
            1000,
        );
        assert!((v - Complex64::new(2.0, 0.0)).norm() < 1e-12);
        // A sharp resonance: int_0^inf dk / (k^2 + eps^2) = pi / (2 eps).
        let eps = 1e-3;
        let (v, _) = integrate_half_line(
            |k| Complex64::new(1.0 / (k * k + eps * eps), 0.0),
            1.0,
            1e-11,
            5000,
        );
        let exact = std::f64::consts::FRAC_PI_2 / eps;
        assert!((v.re / exact - 1.0).abs() < 1e-9, "{} vs {exact}", v.re);
        // int_0^inf dk / (k^4 + 1) = pi / (2 sqrt 2).
        let (v, _) = integrate_half_line(
            |k| Complex64::new(1.0 / (k.powi(4) + 1.0), 0.0),
            1.0,
            1e-12,
            1000,
        );
        assert!((v.re - std::f64::consts::PI / (2.0 * 2f64.sqrt())).abs() < 1e-12);
    }
}

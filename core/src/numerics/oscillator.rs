//! Exact time response of one modal coordinate, `q'' + 2 xi w q' + w^2 q = Q(t)` (thesis
//! Eq. 2.14, undamped there; the damping term is the option of Eq. 3.19), to a force
//! sampled at equal steps and linear between the samples.
//!
//! Over each step the force is `Q0 + s tau`; the particular solution of that linear force
//! is `a + b tau` with `b = s / w^2`, `a = (Q0 - 2 xi w b) / w^2`, and what is left is free
//! motion, carried over the step by the oscillator's exact transition matrix. The only
//! approximation is the force's linear interpolation between samples: no time-stepping
//! error, stable for any step. A periodic force (one period of samples, the last joined to
//! the first) may start from the periodic steady state, found from the transition matrix
//! over a whole period, instead of from rest.

/// Where the motion starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// At rest at t = 0 (the thesis).
    Rest,
    /// On the periodic steady state of the periodic force.
    Periodic,
}

/// An oscillator with unit modal mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillator {
    /// Natural angular frequency w [rad/s], > 0.
    pub omega: f64,
    /// Damping ratio xi in [0, 1).
    pub damping_ratio: f64,
}

/// Why a response could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum OscillatorError {
    #[error("natural frequency {0} rad/s is not > 0, or the damping ratio not in [0, 1)")]
    Parameters(f64),
    #[error(
        "an undamped oscillator at {0} rad/s is resonant with the period of the force: no periodic steady state (add damping or start from rest)"
    )]
    Resonant(f64),
}

impl Oscillator {
    /// Transition matrix of the free motion (q, q') over a time `t`.
    fn transition(&self, t: f64) -> [[f64; 2]; 2] {
        let (w, xi) = (self.omega, self.damping_ratio);
        let wd = w * (1.0 - xi * xi).sqrt();
        let decay = (-xi * w * t).exp();
        let (s, c) = (wd * t).sin_cos();
        let ratio = xi * w / wd;
        [
            [decay * (c + ratio * s), decay * s / wd],
            [-decay * w * w / wd * s, decay * (c - ratio * s)],
        ]
    }

    /// Velocities q'(t_j) at `t_j = j step`, j = 0 .. samples, for the force samples
    /// `force[j] = Q(t_j)`, the force after the last sample running linearly back to the
    /// first (one period of a periodic force).
    pub fn velocities(
        &self,
        step: f64,
        force: &[f64],
        start: Start,
    ) -> Result<Vec<f64>, OscillatorError> {
        let (w, xi) = (self.omega, self.damping_ratio);
        if !(w.is_finite() && w > 0.0 && (0.0..1.0).contains(&xi)) {
            return Err(OscillatorError::Parameters(w));
        }
        let phi = self.transition(step);
        let w2 = w * w;
        let n = force.len();
        // One step from state x with the force going from f0 to f1.
        let advance = |x: [f64; 2], f0: f64, f1: f64| -> [f64; 2] {
            let b = (f1 - f0) / (step * w2);
            let a = (f0 - 2.0 * xi * w * b) / w2;
            let y = [x[0] - a, x[1] - b];
            [
                phi[0][0] * y[0] + phi[0][1] * y[1] + a + b * step,
                phi[1][0] * y[0] + phi[1][1] * y[1] + b,
            ]
        };
        let run = |mut x: [f64; 2], mut record: Option<&mut Vec<f64>>| -> [f64; 2] {
            for j in 0..n {
                if let Some(out) = record.as_deref_mut() {
                    out.push(x[1]);
                }
                x = advance(x, force[j], force[(j + 1) % n]);
            }
            x
        };
        let initial = match start {
            Start::Rest => [0.0, 0.0],
            Start::Periodic => {
                // x(T) = Phi(T) x0 + forced(T) = x0.
                let forced = run([0.0, 0.0], None);
                let p = self.transition(step * n as f64);
                let m = [[1.0 - p[0][0], -p[0][1]], [-p[1][0], 1.0 - p[1][1]]];
                let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
                // det = 2 (1 - cos w T) undamped: zero on a resonance with the period.
                if det.abs() < 1e-10 {
                    return Err(OscillatorError::Resonant(w));
                }
                [
                    (m[1][1] * forced[0] - m[0][1] * forced[1]) / det,
                    (m[0][0] * forced[1] - m[1][0] * forced[0]) / det,
                ]
            }
        };
        let mut velocities = Vec::with_capacity(n);
        run(initial, Some(&mut velocities));
        Ok(velocities)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// Steady-state velocity of a damped oscillator under Q = cos(W t):
    /// Re(i W e^(i W t) / (w^2 - W^2 + 2 i xi w W)).
    fn steady_velocity(o: &Oscillator, forcing: f64, t: f64) -> f64 {
        let (w, xi) = (o.omega, o.damping_ratio);
        let d = num_complex::Complex64::new(w * w - forcing * forcing, 2.0 * xi * w * forcing);
        let v = num_complex::Complex64::new(0.0, forcing)
            * num_complex::Complex64::from_polar(1.0, forcing * t)
            / d;
        v.re
    }

    #[test]
    fn a_linear_force_is_integrated_exactly_for_any_step() {
        // Undamped from rest under Q = c t (a ramp): q = c (t - sin(w t) / w) / w^2, so
        // q' = c (1 - cos w t) / w^2. The samples of a ramp are exact for the linear
        // interpolation, so coarse and fine steps give the closed form to rounding.
        let o = Oscillator {
            omega: TAU * 50.0,
            damping_ratio: 0.0,
        };
        let c = 3.0;
        for &n in &[7usize, 100, 2000] {
            let step = 0.1 / n as f64;
            // One ramp over n steps, closed by a drop back to 0 after the last sample.
            let force: Vec<f64> = (0..n).map(|j| c * step * j as f64).collect();
            let v = o.velocities(step, &force, Start::Rest).unwrap();
            for (j, &vj) in v.iter().enumerate() {
                let t = step * j as f64;
                let exact = c * (1.0 - (o.omega * t).cos()) / (o.omega * o.omega);
                assert!((vj - exact).abs() < 1e-12 * c / o.omega, "{n} {j}");
            }
        }
    }

    #[test]
    fn the_periodic_start_is_the_steady_state_of_a_harmonic_force() {
        // Q = cos(W t) with 5 periods in the record; the linear interpolation error falls
        // as step^2, and the periodic start leaves no free vibration.
        let o = Oscillator {
            omega: TAU * 40.0,
            damping_ratio: 0.02,
        };
        let forcing = TAU * 50.0;
        let mut errors = Vec::new();
        for &n in &[1000usize, 2000, 4000] {
            let step = 0.1 / n as f64;
            let force: Vec<f64> = (0..n).map(|j| (forcing * step * j as f64).cos()).collect();
            let v = o.velocities(step, &force, Start::Periodic).unwrap();
            let error = v
                .iter()
                .enumerate()
                .map(|(j, &vj)| (vj - steady_velocity(&o, forcing, step * j as f64)).abs())
                .fold(0.0, f64::max);
            errors.push(error);
        }
        // |W / (w^2 - W^2 + 2 i xi w W)|, the steady velocity's amplitude.
        let amplitude = forcing
            / num_complex::Complex64::new(
                o.omega * o.omega - forcing * forcing,
                2.0 * o.damping_ratio * o.omega * forcing,
            )
            .norm();
        assert!(errors[2] < 1e-4 * amplitude, "{errors:?}");
        // Second order: halving the step divides the error by about 4.
        assert!(
            errors[0] / errors[1] > 3.5 && errors[1] / errors[2] > 3.5,
            "{errors:?}"
        );
    }

    #[test]
    fn damped_motion_from_rest_tends_to_the_periodic_one_and_resonance_is_refused() {
        let o = Oscillator {
            omega: TAU * 33.3,
            damping_ratio: 0.05,
        };
        let n = 800;
        let step = 0.1 / n as f64;
        let force: Vec<f64> = (0..n)
            .map(|j| (TAU * 20.0 * step * j as f64).sin() + 0.3)
            .collect();
        // Twenty periods from rest: the free vibration decays by exp(-xi w 2 s) ~ 1e-9.
        let long: Vec<f64> = force.iter().copied().cycle().take(20 * n).collect();
        let from_rest = o.velocities(step, &long, Start::Rest).unwrap();
        let periodic = o.velocities(step, &force, Start::Periodic).unwrap();
        for j in 0..n {
            assert!((from_rest[19 * n + j] - periodic[j]).abs() < 1e-9, "{j}");
        }
        // Undamped at 10 cycles per period: no periodic steady state.
        let resonant = Oscillator {
            omega: TAU * 100.0,
            damping_ratio: 0.0,
        };
        assert_eq!(
            resonant.velocities(step, &force, Start::Periodic),
            Err(OscillatorError::Resonant(TAU * 100.0))
        );
        assert!(
            Oscillator {
                omega: -1.0,
                damping_ratio: 0.0
            }
            .velocities(step, &force, Start::Rest)
            .is_err()
        );
    }
}

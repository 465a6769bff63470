//! Sound power of the rail and the sleepers (thesis 2.6.2, Eq. 2.107-2.112) as quadratic
//! forms of the contact force: per 1 Hz line, W_r = F^H Q_r F and W_sl = F^H Q_sl F with
//! F = (F_vertical, F_lateral). Q depends only on the track, so it is computed once per
//! track configuration and shared by every wheel.
//!
//! Deformable track: for the N_r least decaying waves n at a frequency, A_n = a_n . F
//! (amplitudes per unit force, Eq. 2.69), the averaged squared amplitude |A_n|^2 /
//! (delta_n L) (Eq. 2.74), W'_r,n from the equivalent sources driven by the wave's normal
//! surface velocity i w Psi_n . n, times the correction C_r of Eq. 2.108-2.111; so
//! Q_r = sum_n C_r W'_r,n / delta_n conj(a_n) a_n^T (Eq. 2.107, L cancels). The sleeper
//! (Eq. 2.112): a block l_sl x h_sl whose top moves with the wave's sleeper dof, radiating
//! W'_sl per unit squared velocity, scaled by b_sl / d_sl.
//!
//! Timoshenko track (the documented equivalent): the section moves rigidly with the beam;
//! each direction's two waves (residues R_j, Eq. 2.34) radiate as rigid translations of the
//! rail section, and the sleeper moves with k~_p / (k~_p + k~_b - m_s w^2) times the rail.
//! The empirical cross receptance (Eq. 2.37) is not used for radiation.
//!
//! The correction C_r and the equivalent sources are evaluated on a grid of a few points
//! per one-third-octave band and Q is interpolated (linearly in log frequency) to the lines.

use super::equivalent_sources::{
    EquivalentSources, box_sources, offset_sources, rectangle_surface,
};
use crate::fe::material::Material;
use crate::geometry::SurfacePoint;
use crate::track::config::{SourceLayout, TrackConfig, TrackRadiationOptions};
use crate::track::dynamics::TrackDynamics;
use crate::track::rail_profile::RailProfile;
use crate::track::slice::RailSlice;
use crate::track::table::{ProcessCache, TrackError};
use faer::{Mat, c64};
use num_complex::Complex64;
use std::f64::consts::PI;
use std::sync::Arc;

/// A 2 x 2 Hermitian form of the contact force (vertical, lateral) [W/N^2].
pub type PowerForm = [[Complex64; 2]; 2];

/// Q_r and Q_sl on the analysis lines.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackRadiation {
    pub frequencies_hz: Vec<f64>,
    pub rail: Vec<PowerForm>,
    pub sleeper: Vec<PowerForm>,
}

impl TrackRadiation {
    /// Rail and sleeper power [W] at line `line` for the contact force `force` [N].
    pub fn powers(&self, line: usize, force: [Complex64; 2]) -> (f64, f64) {
        let form = |q: &PowerForm| -> f64 {
            let mut w = Complex64::new(0.0, 0.0);
            for i in 0..2 {
                for j in 0..2 {
                    w += force[i].conj() * q[i][j] * force[j];
                }
            }
            w.re
        };
        (form(&self.rail[line]), form(&self.sleeper[line]))
    }
}

/// The correction C_r of Eq. 2.108-2.111 for a wave of wavenumber k = delta - i zeta
/// (delta propagating, zeta decaying) at the air wavenumber `k_air`.
pub fn radiation_correction(k: Complex64, k_air: f64) -> f64 {
    let d = k.re.abs() / k_air;
    let z = k.im.abs() / k_air;
    let short_circuit = (1.0 + (1.215 * d).powi(2)).sqrt();
    // Eq. 2.108 / 2.111 (the decay term vanishes for a wave that does not decay).
    let line = if z == 0.0 {
        1.0 / short_circuit
    } else {
        1.0 / (1.215 * z * z / (d * (1.0 + 1.0 / (z * z))) + short_circuit)
    };
    if d >= 0.3 {
        return line;
    }
    let bound = 1.0 / (1.0 - d / 0.8);
    // Eq. 2.109: sin^2(atan(sqrt((1/z)^2 - (1 - d/0.8)^2))) / sqrt(1 + (1.215 d)^2).
    let point = || {
        let argument = (1.0 / (z * z) - (1.0 - d / 0.8).powi(2)).max(0.0).sqrt();
        argument.atan().sin().powi(2) / short_circuit
    };
    if z < 1.0 {
        point()
    } else if z < bound {
        point().max(line)
    } else {
        line
    }
}

/// The air the rail and sleeper radiate into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Air {
    pub density: f64,
    pub sound_speed: f64,
}

/// Radiation tables kept at most.
static RADIATION: ProcessCache<TrackRadiation> = ProcessCache::new(8);

/// Q_r and Q_sl of `config` on the lines `frequencies_hz`, from the cache when computed
/// before in this process.
pub fn track_radiation(
    config: &TrackConfig,
    air: Air,
    frequencies_hz: &[f64],
) -> Result<Arc<TrackRadiation>, TrackError> {
    RADIATION.get_or_compute(format!("{config:?}|{air:?}|{frequencies_hz:?}"), || {
        compute_radiation(config, air, frequencies_hz)
    })
}

/// A log-spaced grid with `per_band` points per one-third octave covering [min, max].
fn radiation_grid(min: f64, max: f64, per_band: usize) -> Vec<f64> {
    let step = 2f64.powf(1.0 / (3.0 * per_band as f64));
    let count = ((max / min).ln() / step.ln()).ceil().max(1.0) as usize;
    let ratio = (max / min).powf(1.0 / count as f64);
    (0..=count).map(|i| min * ratio.powi(i as i32)).collect()
}

/// The equivalent-source powers are time averages for complex amplitudes (1/2 Re p v^*);
/// the interaction works with rms (mean-square) lines, whose power is twice that.
const RMS_POWER: f64 = 2.0;

/// Surface points per source: the fit is over-determined about threefold.
const POINTS_PER_SOURCE: f64 = 4.0;

/// Depth of the sources as a fraction of the local half thickness.
const SOURCE_DEPTH: f64 = 0.5;

/// The sleeper block's W' per unit squared top velocity [W/m / (m/s)^2] at `omega`.
fn sleeper_power(
    config: &TrackConfig,
    options: &TrackRadiationOptions,
    air: Air,
    omega: f64,
) -> f64 {
    let s = &config.sleeper;
    let spacing = options.sleeper_source_spacing;
    let per_side = |length: f64| ((length * POINTS_PER_SOURCE / spacing).ceil() as usize).max(4);
    let surface = rectangle_surface(
        [-0.5 * s.length, 0.5 * s.length],
        [-s.height, 0.0],
        per_side(s.length.max(s.height)),
    );
    let sources = offset_sources(&surface, spacing, SOURCE_DEPTH);
    // The top side (normal +y) moves with unit velocity; the rest is still.
    let velocity = Mat::<c64>::from_fn(surface.len(), 1, |i, _| {
        c64::from(if surface[i].normal[1] > 0.5 { 1.0 } else { 0.0 })
    });
    rms_powers(&surface, &sources, air, omega, &velocity)[0]
}

/// Sleeper power tables kept at most.
static SLEEPER_POWERS: ProcessCache<Vec<f64>> = ProcessCache::new(8);

/// [`sleeper_power`] on every frequency of `grid` [Hz]: it depends on the sleeper block and
/// the air only, so a search over rails and pads computes it once per process.
fn sleeper_powers(
    config: &TrackConfig,
    options: &TrackRadiationOptions,
    air: Air,
    grid: &[f64],
) -> Result<Arc<Vec<f64>>, TrackError> {
    let key = format!(
        "{:?}|{}|{air:?}|{grid:?}",
        config.sleeper, options.sleeper_source_spacing
    );
    SLEEPER_POWERS.get_or_compute(key, || {
        Ok(grid
            .iter()
            .map(|&f| sleeper_power(config, options, air, 2.0 * PI * f))
            .collect())
    })
}

/// Rms powers per unit length [W/m] of the velocity patterns (columns) on `surface`.
fn rms_powers(
    surface: &[SurfacePoint],
    sources: &[[f64; 2]],
    air: Air,
    omega: f64,
    velocities: &Mat<c64>,
) -> Vec<f64> {
    EquivalentSources::new(surface, sources, omega, air.sound_speed, air.density)
        .power(velocities)
        .iter()
        .map(|w| RMS_POWER * w)
        .collect()
}

/// An empty 2 x 2 form.
const ZERO_FORM: PowerForm = [[Complex64::new(0.0, 0.0); 2]; 2];

/// The rail surface of `slice` and its equivalent sources.
fn rail_surface(
    slice: &RailSlice,
    options: &TrackRadiationOptions,
    profile: &RailProfile,
) -> RailSurface {
    let spacing = options.rail_source_spacing;
    let (points, interpolation) = slice.surface(spacing / POINTS_PER_SOURCE);
    let sources = match options.rail_sources {
        SourceLayout::Offset => offset_sources(&points, spacing, SOURCE_DEPTH),
        SourceLayout::Boxes => box_sources(&profile.source_boxes()),
    };
    RailSurface {
        points,
        interpolation,
        sources,
    }
}

struct RailSurface {
    points: Vec<SurfacePoint>,
    interpolation: Vec<[(usize, f64); 3]>,
    sources: Vec<[f64; 2]>,
}

/// Computes Q_r and Q_sl without the radiation cache (the track model and the sleeper's
/// powers still come from theirs).
pub fn compute_radiation(
    config: &TrackConfig,
    air: Air,
    frequencies_hz: &[f64],
) -> Result<TrackRadiation, TrackError> {
    config.validate()?;
    let options = &config.radiation;
    let min = frequencies_hz.iter().copied().fold(f64::INFINITY, f64::min);
    let max = frequencies_hz.iter().copied().fold(0.0, f64::max);
    let grid = if frequencies_hz.is_empty() {
        Vec::new()
    } else {
        radiation_grid(min, max, options.points_per_band)
    };
    let outline = config.rail_section()?;
    let ratio = config.sleeper.width / config.foundation.sleeper_spacing;
    let mut rail = Vec::with_capacity(grid.len());
    let mut sleeper = Vec::with_capacity(grid.len());
    match TrackDynamics::shared(config)?.as_ref() {
        TrackDynamics::Deformable(track) => {
            let RailSurface {
                points: surface,
                interpolation,
                sources,
            } = rail_surface(&track.slice, options, &config.rail_profile);
            let normals: Vec<[f64; 2]> = surface.iter().map(|p| p.normal).collect();
            let real_basis = track.surface_basis(&interpolation, &normals);
            let surface_basis =
                Mat::<c64>::from_fn(real_basis.nrows(), real_basis.ncols(), |i, j| {
                    c64::from(real_basis[(i, j)])
                });
            let sleeper_powers = sleeper_powers(config, options, air, &grid)?;
            for (&f, &w_sleeper) in grid.iter().zip(sleeper_powers.iter()) {
                let omega = 2.0 * PI * f;
                let k_air = omega / air.sound_speed;
                let waves = track.solve(f)?;
                let mut order: Vec<usize> = (0..waves.wavenumbers.len()).collect();
                order.sort_by(|&a, &b| waves.wavenumbers[b].im.total_cmp(&waves.wavenumbers[a].im));
                order.truncate(options.rail_waves);
                let shapes = Mat::<c64>::from_fn(waves.shapes.nrows(), order.len(), |i, j| {
                    waves.shapes[(i, order[j])]
                });
                let displacement = &surface_basis * &shapes;
                let velocity =
                    Mat::<c64>::from_fn(displacement.nrows(), displacement.ncols(), |i, j| {
                        displacement[(i, j)] * c64::new(0.0, omega)
                    });
                let powers = rms_powers(&surface, &sources, air, omega, &velocity);
                let (mut qr, mut qs) = (ZERO_FORM, ZERO_FORM);
                for (j, &n) in order.iter().enumerate() {
                    let k = waves.wavenumbers[n];
                    let decay = -k.im;
                    let a = [waves.amplitudes[0][n], waves.amplitudes[1][n]];
                    let g_rail = radiation_correction(k, k_air) * powers[j] / decay;
                    let sleeper_velocity2 = (omega * waves.sleeper_shapes[0][n].norm()).powi(2);
                    let g_sleeper = ratio * w_sleeper * sleeper_velocity2 / decay;
                    for r in 0..2 {
                        for c in 0..2 {
                            let aa = a[r].conj() * a[c];
                            qr[r][c] += g_rail * aa;
                            qs[r][c] += g_sleeper * aa;
                        }
                    }
                }
                rail.push(qr);
                sleeper.push(qs);
            }
        }
        TrackDynamics::Timoshenko(beams) => {
            let material = Material {
                youngs_modulus: config.rail.youngs_modulus,
                poisson_ratio: config.rail.poisson_ratio,
                density: config.rail.density,
            };
            // The rail surface only; a coarse mesh is enough for the geometry.
            let slice = RailSlice::new(&outline, 0.01, &material, 0.0)?;
            let RailSurface {
                points: surface,
                sources,
                ..
            } = rail_surface(&slice, options, &config.rail_profile);
            let rigid = Mat::<c64>::from_fn(surface.len(), 2, |i, d| {
                // Column 0: vertical (y) translation, column 1: lateral (x).
                c64::from(surface[i].normal[1 - d])
            });
            let sleeper_powers = sleeper_powers(config, options, air, &grid)?;
            for (&f, &w_sleeper) in grid.iter().zip(sleeper_powers.iter()) {
                let omega = 2.0 * PI * f;
                let k_air = omega / air.sound_speed;
                let powers = rms_powers(&surface, &sources, air, omega, &rigid);
                let (mut qr, mut qs) = (ZERO_FORM, ZERO_FORM);
                for (d, beam) in [&beams.vertical, &beams.lateral].into_iter().enumerate() {
                    let transmission = beam.sleeper_transmission(omega).norm_sqr();
                    for (wave, residue) in beam.residues(omega) {
                        let k = Complex64::i() * wave.propagation;
                        let decay = -k.im;
                        let amplitude = residue.norm_sqr() * omega * omega / decay;
                        qr[d][d] += radiation_correction(k, k_air) * powers[d] * amplitude;
                        if d == 0 {
                            qs[0][0] += ratio * w_sleeper * transmission * amplitude;
                        }
                    }
                }
                rail.push(qr);
                sleeper.push(qs);
            }
        }
    }
    Ok(TrackRadiation {
        frequencies_hz: frequencies_hz.to_vec(),
        rail: interpolate(&grid, &rail, frequencies_hz),
        sleeper: interpolate(&grid, &sleeper, frequencies_hz),
    })
}

/// Linear interpolation in log frequency from `grid` to `lines`.
fn interpolate(grid: &[f64], values: &[PowerForm], lines: &[f64]) -> Vec<PowerForm> {
    lines
        .iter()
        .map(|&f| {
            let upper = grid
                .partition_point(|&g| g < f)
                .clamp(1, grid.len().max(2) - 1);
            if grid.len() < 2 {
                return values.first().copied().unwrap_or_default();
            }
            let (g0, g1) = (grid[upper - 1], grid[upper]);
            let t = ((f / g0).ln() / (g1 / g0).ln()).clamp(0.0, 1.0);
            let mut q = ZERO_FORM;
            for r in 0..2 {
                for c in 0..2 {
                    q[r][c] = values[upper - 1][r][c] * (1.0 - t) + values[upper][r][c] * t;
                }
            }
            q
        })
        .collect()
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::TrackModel;

    fn rail_slice(profile: &RailProfile) -> RailSlice {
        let material = Material {
            youngs_modulus: 2.1e11,
            poisson_ratio: 0.3,
            density: 7850.0,
        };
        RailSlice::new(&profile.outline().unwrap(), 0.01, &material, 0.0).unwrap()
    }

    /// Radiation ratios of the rigid rail section translating vertically and laterally:
    /// W' / (rho c <v_n^2> perimeter).
    fn rigid_ratios(slice: &RailSlice, spacing: f64, f: f64) -> [f64; 2] {
        let options = TrackRadiationOptions {
            rail_source_spacing: spacing,
            ..TrackRadiationOptions::default()
        };
        let surface = rail_surface(slice, &options, &RailProfile::uic54());
        let rigid = Mat::<c64>::from_fn(surface.points.len(), 2, |i, d| {
            c64::from(surface.points[i].normal[1 - d])
        });
        let omega = 2.0 * PI * f;
        let esm = EquivalentSources::new(&surface.points, &surface.sources, omega, 343.0, 1.21);
        let powers = esm.power(&rigid);
        [0, 1].map(|d| {
            let mean_square: f64 = surface
                .points
                .iter()
                .map(|p| 0.5 * p.weight * p.normal[1 - d].powi(2))
                .sum();
            powers[d] / (1.21 * 343.0 * mean_square)
        })
    }

    #[test]
    fn the_rails_fits_are_well_conditioned() {
        // Both catalogue profiles at the default 5 mm sources: plain QR, no Tikhonov term
        // (the fast path that a track design's time relies on, docs/performance.md).
        for profile in [RailProfile::uic54(), RailProfile::uic54_modified()] {
            let slice = rail_slice(&profile);
            let surface = rail_surface(&slice, &TrackRadiationOptions::default(), &profile);
            for f in [45.0, 500.0, 5000.0] {
                let esm = EquivalentSources::new(
                    &surface.points,
                    &surface.sources,
                    2.0 * PI * f,
                    343.0,
                    1.21,
                );
                assert!(!esm.is_regularised(), "{profile:?} at {f} Hz");
            }
        }
    }

    #[test]
    fn rail_radiation_converges_with_the_number_of_sources() {
        let slice = rail_slice(&RailProfile::uic54());
        for f in [100.0, 1000.0, 5000.0] {
            let coarse = rigid_ratios(&slice, 0.005, f);
            let fine = rigid_ratios(&slice, 0.0025, f);
            for d in 0..2 {
                let diff = 10.0 * (fine[d] / coarse[d]).log10();
                assert!(diff.abs() < 0.5, "{f} Hz, direction {d}: {diff:+.2} dB");
            }
        }
    }

    #[test]
    fn correction_limits() {
        // No decay, no propagation: the infinite line source, C_r = 1.
        let k_air = 10.0;
        assert!((radiation_correction(Complex64::new(0.0, 0.0), k_air) - 1.0).abs() < 1e-12);
        assert!((radiation_correction(Complex64::new(1.0, -1e-9), k_air) - 1.0).abs() < 0.01);
        // Short waves are short-circuited: 1 / sqrt(1 + (1.215 delta / k)^2).
        let short = radiation_correction(Complex64::new(50.0, 0.0), k_air);
        assert!((short - 1.0 / (1.0 + 6.075f64.powi(2)).sqrt()).abs() < 1e-12);
        // Decay lowers it, monotonically over the branches of Eq. 2.108-2.111.
        let mut last = 1.0;
        for zeta in [0.5, 2.0, 5.0, 9.0, 12.0, 20.0, 50.0] {
            let c = radiation_correction(Complex64::new(1.0, -zeta), k_air);
            assert!(
                c > 0.0 && c <= last + 1e-12,
                "zeta {zeta}: {c} after {last}"
            );
            last = c;
        }
    }

    #[test]
    fn sleeper_radiation_converges_with_the_number_of_sources() {
        let config = TrackConfig::default();
        let air = Air {
            density: 1.21,
            sound_speed: 343.0,
        };
        for f in [100.0, 1000.0, 4000.0] {
            let omega = 2.0 * PI * f;
            let coarse = sleeper_power(&config, &TrackRadiationOptions::default(), air, omega);
            let fine_options = TrackRadiationOptions {
                sleeper_source_spacing: 0.015,
                ..TrackRadiationOptions::default()
            };
            let fine = sleeper_power(&config, &fine_options, air, omega);
            let diff = 10.0 * (fine / coarse).log10();
            assert!(diff.abs() < 0.5, "{f} Hz: {diff:+.2} dB");
        }
    }

    #[test]
    fn power_forms_are_hermitian_and_positive_for_both_track_models() {
        let air = Air {
            density: 1.21,
            sound_speed: 343.0,
        };
        let lines: Vec<f64> = (0..12).map(|i| 100.0 * 1.5f64.powi(i)).collect();
        for model in [TrackModel::Timoshenko, TrackModel::Deformable] {
            let config = TrackConfig {
                model,
                ..TrackConfig::default()
            };
            let radiation = compute_radiation(&config, air, &lines).unwrap();
            for (line, f) in lines.iter().enumerate() {
                for q in [radiation.rail[line], radiation.sleeper[line]] {
                    assert!(
                        (q[0][1] - q[1][0].conj()).norm()
                            <= 1e-9 * q[0][0].norm().max(q[1][1].norm())
                    );
                    assert!(q[0][0].re >= 0.0 && q[1][1].re >= 0.0);
                    assert!(q[0][0].re * q[1][1].re >= q[0][1].norm_sqr() * (1.0 - 1e-9));
                }
                let (rail, sleeper) = radiation.powers(line, [Complex64::new(1.0, 0.0); 2]);
                assert!(
                    rail > 0.0 && sleeper > 0.0,
                    "{model:?} {f}: {rail} {sleeper}"
                );
            }
        }
    }

    #[test]
    fn rail_radiation_ratio_tends_to_one() {
        let slice = rail_slice(&RailProfile::uic54());
        let ratios = rigid_ratios(&slice, 0.005, 20000.0);
        assert!(ratios.iter().all(|r| (r - 1.0).abs() < 0.25), "{ratios:?}");
    }
}

//! The one place where a track configuration's rail model is chosen (thesis 2.4): the
//! Timoshenko beams (2.4.1-2.4.2) or the deformable cross-section (2.4.3), as
//! `track.model` says. The track table (receptances and decay rates) and the rail and
//! sleeper radiation (`crate::acoustics::track_noise`) both build their model here.

use super::config::TrackConfig;
use super::deformable::DeformableTrack;
use super::slice::Direction;
use super::table::{ProcessCache, TrackError, TrackModel, TrackTable};
use super::timoshenko::TimoshenkoTrack;
use std::sync::Arc;

/// A track's rail model, built from a checked configuration.
pub enum TrackDynamics {
    Timoshenko(TimoshenkoTrack),
    Deformable(Box<DeformableTrack>),
}

/// Models kept at most: the table and the radiation of a configuration share one, and two
/// workers of a process may be on two designs.
static MODELS: ProcessCache<TrackDynamics> = ProcessCache::new(4);

impl TrackDynamics {
    /// The model of `config`, built once per configuration and process (for the deformable
    /// model the slice mesh and reduced basis serve both the track table and the radiation).
    pub fn shared(config: &TrackConfig) -> Result<Arc<Self>, TrackError> {
        MODELS.get_or_compute(format!("{config:?}"), || Self::new(config))
    }

    /// Checks `config` and builds the model it names (for the deformable model: meshes the
    /// rail section and integrates its slice matrices).
    pub fn new(config: &TrackConfig) -> Result<Self, TrackError> {
        config.validate()?;
        Ok(match config.model {
            TrackModel::Timoshenko => Self::Timoshenko(TimoshenkoTrack::new(config)?),
            TrackModel::Deformable => {
                let outline = config.rail_section()?;
                Self::Deformable(Box::new(DeformableTrack::new(
                    config,
                    &outline,
                    &config.deformable,
                )?))
            }
        })
    }

    /// Rail receptances at the contact and decay rates on `frequencies_hz`; the deformable
    /// model solves on every line, or with `points_per_band` on a log-spaced sub-grid
    /// interpolated to the lines.
    pub fn tabulate(
        &self,
        frequencies_hz: &[f64],
        points_per_band: Option<usize>,
    ) -> Result<TrackTable, TrackError> {
        match self {
            Self::Timoshenko(beams) => Ok(beams.tabulate(frequencies_hz)?),
            Self::Deformable(track) => {
                let solve = |frequencies: &[f64]| -> Result<TrackTable, TrackError> {
                    let mut table = TrackTable {
                        frequencies_hz: frequencies.to_vec(),
                        receptance: Vec::with_capacity(frequencies.len()),
                        decay_db_per_m: Vec::with_capacity(frequencies.len()),
                    };
                    for &f in frequencies {
                        let waves = track.solve(f)?;
                        table.receptance.push(waves.receptance);
                        table.decay_db_per_m.push([
                            waves.track_decay_db_per_m(Direction::Vertical),
                            waves.track_decay_db_per_m(Direction::Lateral),
                        ]);
                    }
                    Ok(table)
                };
                match (points_per_band, frequencies_hz) {
                    (Some(n), [first, .., last]) if *first > 0.0 && last > first => {
                        let coarse = solve(&log_grid(*first, *last, n))?;
                        Ok(interpolate(&coarse, frequencies_hz))
                    }
                    _ => solve(frequencies_hz),
                }
            }
        }
    }
}

/// Frequencies from `min` to `max` (both included), `per_band` per one-third octave,
/// evenly spaced in log frequency.
fn log_grid(min: f64, max: f64, per_band: usize) -> Vec<f64> {
    let step = 2f64.powf(1.0 / (3.0 * per_band as f64));
    let count = ((max / min).ln() / step.ln()).ceil().max(1.0) as usize;
    let ratio = (max / min).powf(1.0 / count as f64);
    (0..=count)
        .map(|i| {
            if i == count {
                max
            } else {
                min * ratio.powi(i as i32)
            }
        })
        .collect()
}

/// `coarse` interpolated to `frequencies_hz`, linearly in log frequency (real and
/// imaginary parts of the receptances, the decay rates).
fn interpolate(coarse: &TrackTable, frequencies_hz: &[f64]) -> TrackTable {
    let grid = &coarse.frequencies_hz;
    let mut table = TrackTable {
        frequencies_hz: frequencies_hz.to_vec(),
        receptance: Vec::with_capacity(frequencies_hz.len()),
        decay_db_per_m: Vec::with_capacity(frequencies_hz.len()),
    };
    for &f in frequencies_hz {
        let upper = grid.partition_point(|&g| g < f).clamp(1, grid.len() - 1);
        let (lo, hi) = (upper - 1, upper);
        let t = ((f.ln() - grid[lo].ln()) / (grid[hi].ln() - grid[lo].ln())).clamp(0.0, 1.0);
        let (a, b) = (&coarse.receptance[lo], &coarse.receptance[hi]);
        table.receptance.push(super::table::RailReceptance {
            vertical: a.vertical + (b.vertical - a.vertical) * t,
            lateral: a.lateral + (b.lateral - a.lateral) * t,
            cross: a.cross + (b.cross - a.cross) * t,
        });
        let (da, db) = (coarse.decay_db_per_m[lo], coarse.decay_db_per_m[hi]);
        table
            .decay_db_per_m
            .push([da[0] + (db[0] - da[0]) * t, da[1] + (db[1] - da[1]) * t]);
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sub_grid_of_twelve_points_per_band_interpolates_the_receptance() {
        // The deformable UIC54 at 30 mm elements, 100 Hz-1 kHz on 1 Hz lines: the
        // interpolated receptance stays within 0.05 dB of the exact one on every line
        // (the five Table 4.15 cases on the full model move by at most 0.0011 dB(A)).
        let mut config = TrackConfig {
            model: TrackModel::Deformable,
            ..TrackConfig::default()
        };
        config.deformable.max_element_size = 0.03;
        config.deformable.basis_modes_per_wavenumber = 8;
        let track = TrackDynamics::new(&config).unwrap();
        let lines: Vec<f64> = (100..=1000).map(f64::from).collect();
        let exact = track.tabulate(&lines, None).unwrap();
        let fast = track.tabulate(&lines, Some(12)).unwrap();
        assert_eq!(fast.frequencies_hz, lines);
        let db = |x: num_complex::Complex64| 20.0 * x.norm().log10();
        let worst = exact
            .receptance
            .iter()
            .zip(&fast.receptance)
            .map(|(a, b)| {
                (db(a.vertical) - db(b.vertical))
                    .abs()
                    .max((db(a.lateral) - db(b.lateral)).abs())
            })
            .fold(0.0, f64::max);
        assert!(worst < 0.05, "{worst} dB");
        // The sub-grid's end points are the exact values (to rounding).
        let ends = track.tabulate(&[100.0, 1000.0], Some(12)).unwrap();
        let (a, b) = (ends.receptance[1].vertical, exact.receptance[900].vertical);
        assert!((a - b).norm() <= 1e-12 * b.norm(), "{a} {b}");
    }
}

//! The one place where a track configuration's rail model is chosen (thesis 2.4): the
//! Timoshenko beams (2.4.1-2.4.2) or the deformable cross-section (2.4.3), as
//! `track.model` says. The track table (receptances and decay rates) and the rail and
//! sleeper radiation (`crate::acoustics::track_noise`) both build their model here.

use super::config::TrackConfig;
use super::deformable::DeformableTrack;
use super::slice::Direction;
use super::table::{TrackError, TrackModel, TrackTable};
use super::timoshenko::TimoshenkoTrack;

/// A track's rail model, built from a checked configuration.
pub enum TrackDynamics {
    Timoshenko(TimoshenkoTrack),
    Deformable(Box<DeformableTrack>),
}

impl TrackDynamics {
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

    /// Rail receptances at the contact and decay rates on `frequencies_hz`.
    pub fn tabulate(&self, frequencies_hz: &[f64]) -> Result<TrackTable, TrackError> {
        match self {
            Self::Timoshenko(beams) => Ok(beams.tabulate(frequencies_hz)?),
            Self::Deformable(track) => {
                let mut table = TrackTable {
                    frequencies_hz: frequencies_hz.to_vec(),
                    receptance: Vec::with_capacity(frequencies_hz.len()),
                    decay_db_per_m: Vec::with_capacity(frequencies_hz.len()),
                };
                for &f in frequencies_hz {
                    let waves = track.solve(f)?;
                    table.receptance.push(waves.receptance);
                    table.decay_db_per_m.push([
                        waves.track_decay_db_per_m(Direction::Vertical),
                        waves.track_decay_db_per_m(Direction::Lateral),
                    ]);
                }
                Ok(table)
            }
        }
    }
}

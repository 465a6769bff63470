//! Per-track results on the analysis frequency grid (thesis 2.4): the rail receptances at
//! the contact and the track decay rates, from the Timoshenko beam (2.4.1-2.4.2) or the
//! deformable cross-section model (2.4.3). They do not depend on the wheel, so they are
//! computed once per track configuration and grid and kept in a small in-memory cache that
//! every evaluator of the process shares.

use super::config::TrackConfig;
use super::deformable::DeformableError;
use super::dynamics::TrackDynamics;
use super::timoshenko::BeyondValidityLimit;
use crate::field::FieldError;
use num_complex::Complex64;
use std::sync::{Arc, Mutex};

/// Rail receptances at the contact point [m/N]: vertical, lateral and cross.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RailReceptance {
    pub vertical: Complex64,
    pub lateral: Complex64,
    pub cross: Complex64,
}

/// Track results on a frequency grid.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackTable {
    pub frequencies_hz: Vec<f64>,
    pub receptance: Vec<RailReceptance>,
    /// Decay rate [dB/m], vertical and lateral: of the least decaying beam wave
    /// (Timoshenko), or of the rail head response (deformable model).
    pub decay_db_per_m: Vec<[f64; 2]>,
}

/// Which rail model a track uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackModel {
    /// Timoshenko beams, vertical and lateral (2.4.1-2.4.2).
    #[default]
    Timoshenko,
    /// The deformable cross-section of `track.rail_profile` (2.4.3).
    Deformable,
}

/// Why a track table could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    #[error(transparent)]
    Config(#[from] FieldError),
    #[error("{0}")]
    Validity(#[from] BeyondValidityLimit),
    #[error("{0}")]
    Deformable(#[from] DeformableError),
    #[error("the track outline: {0}")]
    Outline(#[from] crate::geometry::OutlineError),
    #[error("{0}")]
    Slice(#[from] super::slice::SliceError),
}

impl TrackError {
    /// The config field to blame, for error messages.
    pub fn field(&self) -> String {
        match self {
            TrackError::Config(e) => e.field.clone(),
            TrackError::Validity(_) => "frequency_grid".into(),
            TrackError::Deformable(DeformableError::Option(e)) => e.field.clone(),
            TrackError::Deformable(_) | TrackError::Outline(_) | TrackError::Slice(_) => {
                "track.rail_profile".into()
            }
        }
    }
}

/// A small in-memory cache of per-track results, shared by the whole process: keyed by the
/// exact inputs' Debug text (f64 Debug output round-trips), oldest entry evicted first.
pub struct ProcessCache<T> {
    entries: Mutex<Vec<(String, Arc<T>)>>,
    capacity: usize,
}

impl<T> ProcessCache<T> {
    pub const fn new(capacity: usize) -> Self {
        Self {
            entries: Mutex::new(Vec::new()),
            capacity,
        }
    }

    /// The value for `key`, computed by `compute` unless cached.
    pub fn get_or_compute<E>(
        &self,
        key: String,
        compute: impl FnOnce() -> Result<T, E>,
    ) -> Result<Arc<T>, E> {
        let lock = || self.entries.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, value)) = lock().iter().find(|(k, _)| *k == key) {
            return Ok(Arc::clone(value));
        }
        let value = Arc::new(compute()?);
        let mut entries = lock();
        if entries.len() >= self.capacity {
            entries.remove(0);
        }
        entries.push((key, Arc::clone(&value)));
        Ok(value)
    }
}

/// Tables kept at most (each about 0.4 MB on the 4951-line grid).
static TABLES: ProcessCache<TrackTable> = ProcessCache::new(8);

/// The track table of `config` on `frequencies_hz`, from the cache when the same
/// configuration and grid were computed before in this process.
pub fn track_table(
    config: &TrackConfig,
    frequencies_hz: &[f64],
) -> Result<Arc<TrackTable>, TrackError> {
    TABLES.get_or_compute(format!("{config:?}|{frequencies_hz:?}"), || {
        compute_table(config, frequencies_hz)
    })
}

/// Computes the table without the table cache (the track model still comes from its own,
/// shared with the radiation forms).
pub fn compute_table(
    config: &TrackConfig,
    frequencies_hz: &[f64],
) -> Result<TrackTable, TrackError> {
    TrackDynamics::shared(config)?
        .tabulate(frequencies_hz, config.deformable.receptance_points_per_band)
}

//! Track dynamics (thesis 2.4): everything about the track is computed once per track
//! configuration and shared by every candidate wheel.
//!
//! * [`config`]: the track parameters, Table 4.2 of the thesis as defaults.
//! * [`timoshenko`]: the rail as a Timoshenko beam on a two-layer (pad, sleeper, ballast)
//!   continuous foundation, vertical and lateral, with the cross receptance of Eq. 2.36.
//! * [`rail_profile`], [`slice`], [`deformable`]: the rail profile, the finite-element
//!   matrices of a slice of it and the deformable cross-section model of 2.4.3.
//! * [`torsion`], [`lateral_torsional`]: the section's torsion constants and a beam that
//!   bends laterally and twists, the second formulation the deformable model's lateral
//!   receptance is checked against.
//! * [`dynamics`]: the rail model a configuration names, the one seam the track table and
//!   the rail radiation build their model through.
//! * [`table`]: the per-track receptance table on the analysis grid, cached by config.

pub mod config;
pub mod deformable;
pub mod dynamics;
pub mod lateral_torsional;
pub mod rail_profile;
pub mod slice;
pub mod table;
pub mod timoshenko;
pub mod torsion;

pub use config::TrackConfig;
pub use table::{RailReceptance, TrackModel, TrackTable, track_table};
pub use timoshenko::{TimoshenkoBeam, TimoshenkoTrack};

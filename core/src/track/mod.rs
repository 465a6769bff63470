//! Track dynamics (thesis 2.4): everything about the track is computed once per track
//! configuration and shared by every candidate wheel.
//!
//! * [`config`]: the track parameters, Table 4.2 of the thesis as defaults.
//! * [`timoshenko`]: the rail as a Timoshenko beam on a two-layer (pad, sleeper, ballast)
//!   continuous foundation, vertical and lateral, with the cross receptance of Eq. 2.36.

pub mod config;
pub mod deformable;
pub mod rail_profile;
pub mod slice;
pub mod table;
pub mod timoshenko;

pub use config::TrackConfig;
pub use table::{RailReceptance, TrackModel, TrackTable, track_table};
pub use timoshenko::{TimoshenkoBeam, TimoshenkoTrack};

//! Acoustics of rolling noise: one-third-octave bands and A-weighting, roughness and the
//! contact filter (thesis 2.5.3), the wheel/rail interaction and the wheel's sound power
//! (2.3.3, 2.6.1, 3.7.1).

pub mod bands;
pub mod equivalent_sources;
pub mod roughness;
pub mod track_noise;
pub mod wheel_noise;

//! Acoustics of rolling noise: one-third-octave bands and A-weighting, roughness and the
//! contact filter (thesis 2.5.3), the wheel/rail interaction and the wheel's sound power
//! (2.3.3, 2.6.1, 3.7.1); for the perforated wheel, the fixed contact-force signal
//! (2.3.4) and the sound power from its time-domain response with unit radiation
//! efficiency (2.6.1.2).

pub mod bands;
pub mod contact_force;
pub mod equivalent_sources;
pub mod perforated_noise;
pub mod roughness;
pub mod track_noise;
pub mod wheel_noise;

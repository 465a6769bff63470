//! One wheel design through the whole pipeline (thesis 3.3.2): [`analysis`] holds the
//! stages (section, modal analysis, fatigue check, rolling noise) on the
//! candidate-independent parts built once per config; [`wheel_section`] is the GA problem
//! on top of them (genome x1..x4, death penalty, the objectives). The single-analysis
//! commands run the same stages, so a report and an evaluation cannot disagree.
//! [`perforated_wheel`] is the perforation-scheme problem (3.3.1) on the 3D model.

pub mod analysis;
pub mod perforated_wheel;
pub mod track_section;
pub mod wheel_section;

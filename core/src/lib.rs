//! quietwheel-core: everything a worker computes for one candidate design.
//!
//! The crate is pure and synchronous: no networking and no files. Its one shared state is
//! a pair of small process-wide caches of candidate-independent results (the track table,
//! `track::table::track_table`, and the rail and sleeper radiation forms,
//! `acoustics::track_noise::track_radiation`), keyed by their exact inputs, so they never
//! change a result. A candidate is a genome (a vector of genes described by a
//! [`genome::GenomeSchema`]); an [`problem::EvaluationConfig`] names the problem and all its
//! parameters; the [`evaluation::Evaluator`] built from it maps a genome to an
//! [`evaluation::Outcome`]: feasible with objective values, infeasible with a reason and a
//! margin (the death penalty of the genetic algorithm, thesis 3.2.2), or an error.
//!
//! Modules from the bottom up, each using only those before it: [`field`] (config errors),
//! [`numerics`], [`geometry`], [`fe`] (elements, meshes of elements, material), [`mesh`]
//! (the mesher), [`contact`], [`track`], [`wheel`] (section, modal analysis, receptance,
//! fatigue), [`perforated`] (the 3D model of a perforated wheel), [`acoustics`], [`genome`], [`evaluation`], [`analytic`] (test problems of the
//! distributed machinery), [`pipeline`] (the stages of one wheel design and its GA problem)
//! and [`problem`].

pub mod acoustics;
pub mod analytic;
pub mod contact;
pub mod evaluation;
pub mod fe;
pub mod field;
pub mod genome;
pub mod geometry;
pub mod mesh;
pub mod numerics;
pub mod perforated;
pub mod pipeline;
pub mod problem;
pub mod track;
pub mod wheel;

pub use evaluation::{EvaluationLimits, Evaluator, Objectives, Outcome};
pub use field::FieldError;
pub use genome::{GeneSpec, GenomeSchema};
pub use problem::{EvaluationConfig, Problem};

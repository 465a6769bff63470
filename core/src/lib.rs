//! quietwheel-core: everything a worker computes for one candidate design.
//!
//! The crate is pure and synchronous: no networking, no files, no global state. A
//! candidate is a genome (a vector of genes described by a [`genome::GenomeSchema`]); an
//! [`problem::EvaluationConfig`] names the problem and all its parameters; the
//! [`evaluation::Evaluator`] built from it maps a genome to an [`evaluation::Outcome`]:
//! feasible with objective values, infeasible with a reason and a margin (the death
//! penalty of the genetic algorithm, thesis 3.2.2), or an error.
//!
//! The analytic test problems of [`analytic`] stand in for the physics pipeline while the
//! distributed machinery is built and tested; the physics plugs in behind the same trait.

pub mod acoustics;
pub mod analytic;
pub mod axisymmetric;
pub mod contact;
pub mod evaluation;
pub mod genome;
pub mod geometry;
pub mod mesh;
pub mod numerics;
pub mod problem;
pub mod track;
pub mod wheel;

pub use evaluation::{Evaluator, Outcome};
pub use genome::{GeneSpec, GenomeSchema};
pub use problem::{EvaluationConfig, Problem};

//! Numerical building blocks shared by the physics stages.

pub mod lanczos;
pub mod quadrature;
pub mod sparse;

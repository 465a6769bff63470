//! Numerical building blocks shared by the physics stages.

pub mod quadrature;

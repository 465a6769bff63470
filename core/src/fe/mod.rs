//! Finite elements (thesis 3.5.2.2 for the wheel, 2.4.3 for the rail): the reference
//! elements of a section with their shape functions and Gauss rules ([`element`]), the
//! [`mesh`] of a section in those elements with its isoparametric maps, the one
//! linear-elastic [`material`], and the element matrices built on them: the axisymmetric
//! Fourier-harmonic solid of the wheel ([`axisymmetric`]) and the extruded rail slice
//! ([`rail_slice`]). Meshing is `crate::mesh`; assembly and solvers are
//! `crate::numerics`.

pub mod axisymmetric;
pub mod element;
pub mod material;
pub mod mesh;
pub mod rail_slice;
pub mod solid;

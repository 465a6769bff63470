//! Plane geometry shared by the wheel and rail cross-sections: closed outlines made of
//! straight segments and circular arcs, their discretisation and section properties.

pub mod outline;

pub use outline::{Circle, Outline, OutlineError, SectionProperties, Vertex};

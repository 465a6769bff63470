//! Plane geometry shared by the wheel and rail cross-sections: closed outlines made of
//! straight segments and circular arcs, their discretisation and section properties, and
//! the radiating surfaces of a section.

pub mod outline;
pub mod surface;

pub use outline::{Circle, Outline, OutlineError, SectionProperties, Vertex};
pub use surface::{SourceBox, SurfacePoint};

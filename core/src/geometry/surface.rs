//! Radiating surfaces of a two-dimensional section (thesis 2.6.2): the quadrature points
//! of a boundary with their outward normals, and the rectangular boxes (head, web, foot)
//! of a rail section on whose centre lines the thesis places equivalent sources.

/// A quadrature point of a radiating surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    pub position: [f64; 2],
    /// Outward unit normal.
    pub normal: [f64; 2],
    /// Length of surface the point stands for [m].
    pub weight: f64,
}

/// A rectangular box of a section: its centre line and thickness (thesis 2.6.2.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SourceBox {
    pub start: [f64; 2],
    pub end: [f64; 2],
    pub thickness: f64,
}

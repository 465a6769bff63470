//! The unperforated base wheel of the perforation study (thesis 3.5.1, Fig. 3.10): a
//! standard monobloc wheel of radius r_c = 0.56 m with a straight or a curved web. The
//! figure is not in the text; both sections are the parametric section of
//! `crate::wheel::section` (its drawing and every dimension: `docs/wheel-geometry.md`),
//! with the values of `docs/perforated-wheel.md`: wheel radius 0.56 m, fillet radius
//! 40 mm, web thickness factor 0, rim depth 50 mm, and a web offset of -10 mm (straight,
//! radial web) or +80 mm (curved web, S-shaped: its inclined part couples axial and radial
//! motion, 4.3.2). Any user outline is accepted as the base too, with the radii where its
//! web's fillets end.
//!
//! The web band is the part of the section between those radii, where every radius cuts
//! the section in one axial interval: the web's faces `z_front(r) < z_back(r)`. The holes
//! go through the band along the axis; the section inside the band's inner radius (hub)
//! and outside its outer radius (rim) is solid all round.

use crate::geometry::Circle;
use crate::wheel::section::{WheelError, WheelGenes, WheelSection, WheelTemplate};
use serde::{Deserialize, Serialize};

/// The two base sections of Fig. 3.10.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BaseWeb {
    Straight,
    Curved,
}

/// A base wheel: its section and the web band.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseWheel {
    pub section: WheelSection,
    /// Radius where the web's hub fillets end [m].
    pub web_inner_radius: f64,
    /// Radius where the web's rim fillets begin [m].
    pub web_outer_radius: f64,
    /// The outline divided finely (0.25 mm pieces, arcs in 0.5 degree pieces): the faces
    /// of the web are read off it.
    fine: Vec<(f64, f64)>,
}

/// Why a base wheel is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BaseError {
    #[error("the base section: {0}")]
    Section(String),
    #[error(
        "the web band {inner} - {outer} m: at r = {radius:.4} m the section is cut in {crossings} points, not 2 (the band must lie in the web, between its fillets)"
    )]
    NotAWeb {
        inner: f64,
        outer: f64,
        radius: f64,
        crossings: usize,
    },
}

impl From<WheelError> for BaseError {
    fn from(e: WheelError) -> Self {
        Self::Section(e.to_string())
    }
}

/// The wheel radius r_c of the base wheels [m].
pub const BASE_WHEEL_RADIUS: f64 = 0.56;

impl BaseWeb {
    /// The template and genes of this base section.
    pub fn design(self) -> (WheelTemplate, WheelGenes) {
        // The reference wheel's web (24 mm at the hub, 28 mm at the rim) fails EN 13979-1
        // on a 0.56 m wheel (margin 0.69 straight, 0.94 curved): thickened to pass it as a
        // standard wheel does (docs/perforated-wheel.md).
        let template = WheelTemplate {
            rim_depth: 0.05,
            web_base_thickness_hub: 0.040,
            web_base_thickness_rim: 0.030,
            ..WheelTemplate::default()
        };
        let genes = WheelGenes {
            wheel_radius: BASE_WHEEL_RADIUS,
            fillet_radius: 0.04,
            web_thickness_factor: 0.0,
            web_offset: match self {
                Self::Straight => -template.web_rim_shift,
                Self::Curved => 0.08,
            },
        };
        (template, genes)
    }
}

impl BaseWheel {
    /// One of the two base wheels.
    pub fn template(web: BaseWeb) -> Result<Self, BaseError> {
        let (template, genes) = web.design();
        let section = template.build(&genes)?;
        let inner = section.hub_radius + genes.fillet_radius;
        let outer = section.inner_tyre_radius - template.rim_fillet_radius;
        Self::new(section, inner, outer)
    }

    /// A base wheel from any section and the radii where its web's fillets end.
    pub fn new(section: WheelSection, inner: f64, outer: f64) -> Result<Self, BaseError> {
        section.validate()?;
        if !(inner.is_finite() && outer.is_finite() && section.bore_radius < inner && inner < outer)
        {
            return Err(BaseError::Section(format!(
                "the web band {inner} - {outer} m must lie between the bore ({} m) and the rim",
                section.bore_radius
            )));
        }
        let (fine, _) = section
            .outline
            .discretise(0.000_25, 0.5f64.to_radians(), true);
        let base = Self {
            section,
            web_inner_radius: inner,
            web_outer_radius: outer,
            fine,
        };
        // The band must be a single interval at every radius.
        let steps = 200;
        for k in 0..=steps {
            let r = inner + (outer - inner) * k as f64 / steps as f64;
            let crossings = base.crossings(r).len();
            if crossings != 2 {
                return Err(BaseError::NotAWeb {
                    inner,
                    outer,
                    radius: r,
                    crossings,
                });
            }
        }
        Ok(base)
    }

    /// Axial positions where the line of radius `r` crosses the outline, ascending.
    fn crossings(&self, r: f64) -> Vec<f64> {
        let points = &self.fine;
        let n = points.len();
        let mut z = Vec::new();
        for i in 0..n {
            let (a, b) = (points[i], points[(i + 1) % n]);
            if (a.1 > r) != (b.1 > r) {
                z.push(a.0 + (r - a.1) * (b.0 - a.0) / (b.1 - a.1));
            }
        }
        z.sort_by(f64::total_cmp);
        z
    }

    /// The web's faces at radius `r` inside the band: `(z_front, z_back)`.
    pub fn web_faces(&self, r: f64) -> (f64, f64) {
        let z = self.crossings(r);
        match z[..] {
            [front, back] => (front, back),
            // Only at radii outside the band (checked on construction): the widest span.
            _ => (
                z.first().copied().unwrap_or(0.0),
                z.last().copied().unwrap_or(0.0),
            ),
        }
    }

    /// The part of the section inside radius `cut` (`inside` true: hub) or outside it
    /// (rim), as a polygon of pieces no longer than `h` with the circle of each piece on an
    /// arc; the piece along the cut is divided at the axial positions `cut_points` (from
    /// the front face to the back face).
    pub fn clipped_section(
        &self,
        cut: f64,
        inside: bool,
        h: f64,
        cut_points: &[f64],
    ) -> (Vec<[f64; 2]>, Vec<Option<Circle>>) {
        let (points, circles) = self.section.outline.discretise(h, 30f64.to_radians(), true);
        let keep = |p: (f64, f64)| if inside { p.1 < cut } else { p.1 > cut };
        let n = points.len();
        // Start at a kept point that follows a dropped one.
        let start = (0..n)
            .find(|&i| keep(points[i]) && !keep(points[(i + n - 1) % n]))
            .unwrap_or(0);
        let mut out: Vec<[f64; 2]> = Vec::new();
        let mut out_circles: Vec<Option<Circle>> = Vec::new();
        for step in 0..n {
            let i = (start + step) % n;
            let (a, b) = (points[i], points[(i + 1) % n]);
            if keep(a) {
                out.push([a.0, a.1]);
                if keep(b) {
                    out_circles.push(circles[i]);
                } else {
                    // Leaving through the cut: the piece to the cut, then the cut itself.
                    out_circles.push(circles[i]);
                    let mut along: Vec<f64> = cut_points.to_vec();
                    let z_exit = a.0 + (cut - a.1) * (b.0 - a.0) / (b.1 - a.1);
                    // The cut runs from the exit point to the re-entry point.
                    if (z_exit - along[0]).abs() > (z_exit - along[along.len() - 1]).abs() {
                        along.reverse();
                    }
                    for (k, &z) in along.iter().enumerate() {
                        out.push([z, cut]);
                        // The last cut point is followed by the piece back into the section.
                        out_circles.push(if k + 1 < along.len() {
                            None
                        } else {
                            circles[i]
                        });
                    }
                }
            } else if keep(b) {
                // Re-entering: the previous cut point already stands on the cut.
                let last = out_circles.len() - 1;
                out_circles[last] = circles[i];
            }
        }
        (out, out_circles)
    }

    /// Volume of the unperforated wheel [m^3] (Pappus).
    pub fn volume(&self) -> f64 {
        let properties = self.section.outline.properties();
        properties.area * 2.0 * std::f64::consts::PI * properties.centroid_y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_templates_build_with_a_web_band() {
        for web in [BaseWeb::Straight, BaseWeb::Curved] {
            let base = BaseWheel::template(web).unwrap();
            assert!((base.section.wheel_radius - 0.56).abs() < 1e-12);
            let (a, b) = base.web_faces(0.3);
            assert!(b - a > 0.02 && b - a < 0.04, "{web:?}: web {a} - {b}");
        }
        // The curved web's mid-plane moves axially along the band; the straight one's not.
        let axial_travel = |web| {
            let base = BaseWheel::template(web).unwrap();
            let mid = |r: f64| {
                let (a, b) = base.web_faces(r);
                0.5 * (a + b)
            };
            (mid(base.web_inner_radius + 0.01) - mid(base.web_outer_radius - 0.01)).abs()
        };
        assert!(axial_travel(BaseWeb::Straight) < 1e-9);
        assert!(axial_travel(BaseWeb::Curved) > 0.05);
    }
}

//! The parametric wheel cross-section of thesis 3.5.2.1 (Fig. 3.12, Table 3.2, Eq. 3.3)
//! and the landmarks the later stages need (ring radii of Table 4.1 and Fig. 2.20, the
//! contact point, tyre and web widths of Eq. 2.94).
//!
//! The thesis gives four genes and a handful of reference dimensions, not the drawing of
//! its "simplified monobloc wheel". Everything else is fixed here, in [`WheelTemplate`],
//! chosen so the reference genome reproduces Table 4.1 and the 285.92 kg of Table 4.8;
//! `docs/wheel-geometry.md` documents every dimension with a drawing.
//!
//! Coordinates are `(z, r)`: axial `z` from the rim's inner (flange-side) face towards
//! the field side, radial `r` from the axle centre line.
//!
//! * x1, wheel radius: radius of the tread at the rolling circle (`z = 70 mm`).
//! * x2, fillet radius: the two fillets where the web meets the hub. (At 90 degrees a
//!   fillet of up to 48.4 mm does not fit beside the web under a 130 mm tyre, so the
//!   web-to-rim fillets have a fixed 20 mm radius.)
//! * x3, web thickness factor: thickness `k_thick (1 + x3)` (Eq. 3.3), measured normal to
//!   the web's centre line, with `k_thick` 28 mm at the rim and 24 mm at the hub.
//! * x4, web offset: axial position of the hub's centre relative to the rim's centre. The
//!   web leaves the rim radially 10 mm flange-side of the rim's centre, bends into a
//!   straight inclined part and enters the hub's centre radially again, so
//!   `x4 = -0.01 m` is the straight (radial) web the thesis's optimal designs approach
//!   (4.4.1) and other values give an S-shaped web; the whole domain of Table 3.2 builds.

use crate::field::FieldError;
use crate::geometry::{Outline, OutlineError};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The four genes of the cross-section (Table 3.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WheelGenes {
    /// x1 [m]: wheel (rolling) radius.
    pub wheel_radius: f64,
    /// x2 [m]: web-to-rim and web-to-hub fillet radius.
    pub fillet_radius: f64,
    /// x3 [-]: web thickness factor of Eq. 3.3.
    pub web_thickness_factor: f64,
    /// x4 [m]: axial offset of the hub centre from the rim centre.
    pub web_offset: f64,
}

impl WheelGenes {
    /// The thesis's reference design (Table 3.2).
    pub const REFERENCE: Self = Self {
        wheel_radius: 0.45,
        fillet_radius: 0.0427,
        web_thickness_factor: 0.0681,
        web_offset: 0.03,
    };
    /// Lower bounds of the design domain (Table 3.2).
    pub const LOWER: Self = Self {
        wheel_radius: 0.40,
        fillet_radius: 0.0364,
        web_thickness_factor: -0.1,
        web_offset: -0.27,
    };
    /// Upper bounds of the design domain (Table 3.2).
    pub const UPPER: Self = Self {
        wheel_radius: 0.50,
        fillet_radius: 0.0484,
        web_thickness_factor: 0.1,
        web_offset: 0.27,
    };

    /// Genes from a genome `[x1, x2, x3, x4]`.
    pub fn from_genome(genome: &[f64]) -> Result<Self, WheelError> {
        match genome {
            &[x1, x2, x3, x4] => Ok(Self {
                wheel_radius: x1,
                fillet_radius: x2,
                web_thickness_factor: x3,
                web_offset: x4,
            }),
            _ => Err(WheelError::GenomeLength(genome.len())),
        }
    }

    pub fn to_genome(self) -> [f64; 4] {
        [
            self.wheel_radius,
            self.fillet_radius,
            self.web_thickness_factor,
            self.web_offset,
        ]
    }
}

/// The fixed dimensions of the parametric wheel [m]. Defaults: see the module
/// documentation and `docs/wheel-geometry.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WheelTemplate {
    /// Axial width of the rim (tyre), Table 4.1: 0.13 m.
    pub tyre_width: f64,
    /// Wheel radius minus the inner tyre radius: 0.45 - 0.41 m (Table 4.1).
    pub rim_depth: f64,
    /// Axial position of the rolling circle from the inner face (EN 13979-1: 70 mm).
    pub rolling_circle_z: f64,
    /// Tread taper (radial drop per axial length towards the field side), 1:20.
    pub tread_taper: f64,
    /// Flange height above the rolling circle (28 mm, as the S1002 profile).
    pub flange_height: f64,
    /// Axial extent of the flange's flat top, from the inner face.
    pub flange_top_width: f64,
    /// Axial position where the flange flank meets the tread.
    pub flange_root_z: f64,
    /// Rounding of the flange's two top corners.
    pub flange_tip_radius: f64,
    /// Fillet between the flange flank and the tread.
    pub flange_root_radius: f64,
    /// Rounding of the rim's other corners and of the hub's corners.
    pub corner_radius: f64,
    /// Axial distance of the web's junction with the rim from the rim's centre, towards
    /// the flange (so `x4 = -web_rim_shift` is a straight web).
    pub web_rim_shift: f64,
    /// Fillet between the web and the rim's underside (x2 is the web-to-hub fillet).
    pub rim_fillet_radius: f64,
    /// Radial straight part of the web below the rim fillet.
    pub web_rim_straight: f64,
    /// Radial straight part of the web above the hub fillet.
    pub web_hub_straight: f64,
    /// Rounding of the two bends of an offset web (reduced where it does not fit).
    pub web_bend_radius: f64,
    /// Smallest radial height of the inclined part of the web.
    pub web_min_inclined_height: f64,
    /// Base web thickness k_thick at the rim and at the hub (Eq. 3.3).
    pub web_base_thickness_rim: f64,
    pub web_base_thickness_hub: f64,
    /// Hub bore radius (clamped).
    pub bore_radius: f64,
    /// Outer radius of the hub, where the web (fillets aside) begins.
    pub hub_outer_radius: f64,
    /// Axial length of the hub.
    pub hub_length: f64,
    /// First ring radius r1 (Table 4.1), on the hub's inner face.
    pub first_ring_radius: f64,
    /// Rings r2..r5 as fractions of the way from r1 to the inner tyre radius r6; the
    /// defaults reproduce Table 4.1 for the reference wheel.
    pub ring_fractions: [f64; 4],
    /// r7 minus the wheel radius (Table 4.1: 0.4614 - 0.45 m).
    pub outer_ring_above_wheel_radius: f64,
}

impl Default for WheelTemplate {
    fn default() -> Self {
        let (r1, r6) = (0.065, 0.41);
        let fraction = |r: f64| (r - r1) / (r6 - r1);
        Self {
            tyre_width: 0.13,
            rim_depth: 0.04,
            rolling_circle_z: 0.07,
            tread_taper: 1.0 / 20.0,
            flange_height: 0.028,
            flange_top_width: 0.024,
            flange_root_z: 0.037,
            flange_tip_radius: 0.009,
            flange_root_radius: 0.015,
            corner_radius: 0.005,
            web_rim_shift: 0.01,
            rim_fillet_radius: 0.02,
            web_rim_straight: 0.02,
            web_hub_straight: 0.02,
            web_bend_radius: 0.05,
            web_min_inclined_height: 0.02,
            web_base_thickness_rim: 0.028,
            web_base_thickness_hub: 0.024,
            bore_radius: 0.06,
            hub_outer_radius: 0.115,
            hub_length: 0.175,
            first_ring_radius: r1,
            ring_fractions: [
                fraction(0.1365),
                fraction(0.2126),
                fraction(0.3045),
                fraction(0.3807),
            ],
            outer_ring_above_wheel_radius: 0.0114,
        }
    }
}

/// A wheel cross-section with the landmarks used by the modal identification, the
/// receptance and the radiation model. Built from genes, or given by a user (outline file
/// plus landmarks).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelSection {
    /// Closed outline, `(z, r)` coordinates.
    #[serde(with = "outline_text")]
    pub outline: Outline,
    /// Bore radius: nodes at this radius are clamped.
    pub bore_radius: f64,
    /// Outer radius of the hub: the web (with its fillets) lies between this radius and
    /// the inner tyre radius; the fatigue criterion is evaluated there.
    pub hub_radius: f64,
    /// Wheel radius r_w.
    pub wheel_radius: f64,
    /// Inner tyre radius r_int (= r6).
    pub inner_tyre_radius: f64,
    /// Tyre width w_tyre.
    pub tyre_width: f64,
    /// Web width w_web (thickness where the web meets the rim).
    pub web_width: f64,
    /// Ring radii r1..r7 of Fig. 2.20 (ascending); amplitudes are taken at r1..r6 on the
    /// inner (flange-side) face.
    pub ring_radii: [f64; 7],
    /// Contact point `(z, r)` on the tread.
    pub contact_point: (f64, f64),
}

/// The landmarks of a user-supplied section (everything of [`WheelSection`] but the
/// outline), read from TOML beside an outline file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionLandmarks {
    pub bore_radius: f64,
    pub hub_radius: f64,
    pub wheel_radius: f64,
    pub inner_tyre_radius: f64,
    pub tyre_width: f64,
    pub web_width: f64,
    pub ring_radii: [f64; 7],
    pub contact_point: (f64, f64),
}

impl WheelSection {
    /// A section from an outline and its landmarks, checked against each other.
    pub fn from_outline(
        outline: Outline,
        landmarks: &SectionLandmarks,
    ) -> Result<Self, WheelError> {
        let section = Self {
            outline,
            bore_radius: landmarks.bore_radius,
            hub_radius: landmarks.hub_radius,
            wheel_radius: landmarks.wheel_radius,
            inner_tyre_radius: landmarks.inner_tyre_radius,
            tyre_width: landmarks.tyre_width,
            web_width: landmarks.web_width,
            ring_radii: landmarks.ring_radii,
            contact_point: landmarks.contact_point,
        };
        section.validate()?;
        Ok(section)
    }

    /// The landmarks of this section.
    pub fn landmarks(&self) -> SectionLandmarks {
        SectionLandmarks {
            bore_radius: self.bore_radius,
            hub_radius: self.hub_radius,
            wheel_radius: self.wheel_radius,
            inner_tyre_radius: self.inner_tyre_radius,
            tyre_width: self.tyre_width,
            web_width: self.web_width,
            ring_radii: self.ring_radii,
            contact_point: self.contact_point,
        }
    }
}

/// Why a design is not a buildable wheel.
#[derive(Debug, Error, PartialEq)]
pub enum WheelError {
    #[error("a wheel genome has 4 genes (x1, x2, x3, x4), got {0}")]
    GenomeLength(usize),
    #[error("{gene} = {value} is not a finite number")]
    NotFinite { gene: &'static str, value: f64 },
    #[error("{0}")]
    Unbuildable(String),
    #[error("the outline is invalid: {0}")]
    Outline(#[from] OutlineError),
    #[error("section landmarks: {0}")]
    Landmarks(String),
}

impl WheelTemplate {
    /// Checks that the fixed dimensions are physically possible; errors name the field
    /// within the `wheel` table.
    pub fn validate(&self) -> Result<(), FieldError> {
        let positive = [
            ("tyre_width", self.tyre_width),
            ("rim_depth", self.rim_depth),
            ("rolling_circle_z", self.rolling_circle_z),
            ("flange_height", self.flange_height),
            ("flange_top_width", self.flange_top_width),
            ("flange_root_z", self.flange_root_z),
            ("web_base_thickness_rim", self.web_base_thickness_rim),
            ("web_base_thickness_hub", self.web_base_thickness_hub),
            ("bore_radius", self.bore_radius),
            ("hub_outer_radius", self.hub_outer_radius),
            ("hub_length", self.hub_length),
            ("first_ring_radius", self.first_ring_radius),
            ("web_rim_straight", self.web_rim_straight),
            ("web_hub_straight", self.web_hub_straight),
            ("web_min_inclined_height", self.web_min_inclined_height),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(FieldError::new(
                    field,
                    format!("must be a finite length > 0, got {value}"),
                ));
            }
        }
        let non_negative = [
            ("tread_taper", self.tread_taper),
            ("flange_tip_radius", self.flange_tip_radius),
            ("flange_root_radius", self.flange_root_radius),
            ("corner_radius", self.corner_radius),
            ("rim_fillet_radius", self.rim_fillet_radius),
            ("web_bend_radius", self.web_bend_radius),
            ("web_rim_shift", self.web_rim_shift.abs()),
            (
                "outer_ring_above_wheel_radius",
                self.outer_ring_above_wheel_radius,
            ),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(FieldError::new(
                    field,
                    format!("must be finite and >= 0, got {value}"),
                ));
            }
        }
        if !(self.flange_top_width < self.flange_root_z
            && self.flange_root_z < self.rolling_circle_z
            && self.rolling_circle_z < self.tyre_width)
        {
            return Err(FieldError::new(
                "flange_root_z",
                format!(
                    "flange_top_width ({}) < flange_root_z ({}) < rolling_circle_z ({}) < tyre_width ({}) must hold",
                    self.flange_top_width,
                    self.flange_root_z,
                    self.rolling_circle_z,
                    self.tyre_width
                ),
            ));
        }
        if self.web_rim_shift.abs() >= 0.5 * self.tyre_width {
            return Err(FieldError::new(
                "web_rim_shift",
                format!(
                    "must be within half the tyre width ({}), got {}",
                    0.5 * self.tyre_width,
                    self.web_rim_shift
                ),
            ));
        }
        if self.bore_radius >= self.hub_outer_radius {
            return Err(FieldError::new(
                "bore_radius",
                format!(
                    "must be below hub_outer_radius ({}), got {}",
                    self.hub_outer_radius, self.bore_radius
                ),
            ));
        }
        if !(self.bore_radius < self.first_ring_radius
            && self.first_ring_radius < self.hub_outer_radius)
        {
            return Err(FieldError::new(
                "first_ring_radius",
                format!(
                    "must lie on the hub face, between the bore ({}) and the hub's outer radius ({}), got {}",
                    self.bore_radius, self.hub_outer_radius, self.first_ring_radius
                ),
            ));
        }
        let mut previous = 0.0;
        for (i, &f) in self.ring_fractions.iter().enumerate() {
            if !(f.is_finite() && f > previous && f < 1.0) {
                return Err(FieldError::new(
                    format!("ring_fractions[{i}]"),
                    format!("must increase strictly within (0, 1), got {f}"),
                ));
            }
            previous = f;
        }
        Ok(())
    }

    /// The cross-section of a design, or the reason it cannot be built.
    pub fn build(&self, genes: &WheelGenes) -> Result<WheelSection, WheelError> {
        self.validate()
            .map_err(|e| WheelError::Unbuildable(e.within("wheel").to_string()))?;
        for (gene, value) in [
            ("x1", genes.wheel_radius),
            ("x2", genes.fillet_radius),
            ("x3", genes.web_thickness_factor),
            ("x4", genes.web_offset),
        ] {
            if !value.is_finite() {
                return Err(WheelError::NotFinite { gene, value });
            }
        }
        let t = self;
        let x1 = genes.wheel_radius;
        let fillet = genes.fillet_radius;
        if fillet < 0.0 {
            return Err(WheelError::Unbuildable(format!(
                "fillet radius x2 = {fillet} m is negative"
            )));
        }
        let factor = 1.0 + genes.web_thickness_factor;
        if factor <= 0.0 {
            return Err(WheelError::Unbuildable(format!(
                "web thickness factor x3 = {} gives no web (1 + x3 <= 0)",
                genes.web_thickness_factor
            )));
        }
        let r_int = x1 - t.rim_depth;
        if r_int <= t.hub_outer_radius {
            return Err(WheelError::Unbuildable(format!(
                "wheel radius x1 = {x1} m leaves no web: the inner tyre radius {r_int:.4} m is not above the hub ({} m)",
                t.hub_outer_radius
            )));
        }
        let rim_centre = 0.5 * t.tyre_width;
        let web_rim_z = rim_centre - t.web_rim_shift;
        let hub_centre = rim_centre + genes.web_offset;
        let t_rim = t.web_base_thickness_rim * factor;
        let t_hub = t.web_base_thickness_hub * factor;
        let cr = t.corner_radius;
        let rim_fillet = t.rim_fillet_radius;
        // Web centre line: radial from the rim, inclined, radial into the hub.
        let hub_straight = fillet + t.web_hub_straight;
        let rim_straight = rim_fillet + t.web_rim_straight;
        let bend_rim = (web_rim_z, r_int - rim_straight);
        let bend_hub = (hub_centre, t.hub_outer_radius + hub_straight);
        if bend_rim.1 - bend_hub.1 < t.web_min_inclined_height {
            return Err(WheelError::Unbuildable(format!(
                "wheel radius x1 = {x1} m and fillet radius x2 = {fillet} m leave {:.4} m for the web between the rim and the hub (at least {} m needed)",
                bend_rim.1 - bend_hub.1,
                t.web_min_inclined_height
            )));
        }
        // Rim junctions and hub junctions must leave room for their fillets.
        let (rim_lo, rim_hi) = (web_rim_z - 0.5 * t_rim, web_rim_z + 0.5 * t_rim);
        if rim_lo - rim_fillet - cr <= 0.0 || rim_hi + rim_fillet + cr >= t.tyre_width {
            return Err(WheelError::Unbuildable(format!(
                "the web ({t_rim:.4} m thick) and its rim fillets do not fit under the tyre ({} m wide)",
                t.tyre_width
            )));
        }
        let hub_lo = hub_centre - 0.5 * t.hub_length;
        let hub_hi = hub_centre + 0.5 * t.hub_length;
        if hub_centre - 0.5 * t_hub - fillet - cr <= hub_lo
            || hub_centre + 0.5 * t_hub + fillet + cr >= hub_hi
        {
            return Err(WheelError::Unbuildable(format!(
                "the web ({t_hub:.4} m thick) and fillets of radius x2 = {fillet} m do not fit on the hub ({} m long)",
                t.hub_length
            )));
        }
        // Offsets of the centre line's bends (miter points) for each face.
        let (dz, dr) = (bend_hub.0 - bend_rim.0, bend_hub.1 - bend_rim.1);
        let length = dz.hypot(dr);
        // Unit normal of the inclined part towards +z, and of the radial parts (+z).
        let normal = (-dr / length, dz / length);
        let miter = {
            let sum = (1.0 + normal.0, normal.1);
            let scale = 1.0 / (1.0 + normal.0);
            (sum.0 * scale, sum.1 * scale)
        };
        let turn = normal.1.atan2(normal.0).abs();
        // Bend rounding: the template radius, reduced to what fits on the straight parts.
        let room = (t.web_rim_straight)
            .min(t.web_hub_straight)
            .min(0.5 * length);
        let bend_radius = if turn < 5f64.to_radians() {
            0.0
        } else {
            t.web_bend_radius.min(0.9 * room / (0.5 * turn).tan())
        };
        let face = |side: f64| {
            let rim_bend = (
                bend_rim.0 + side * 0.5 * t_rim * miter.0,
                bend_rim.1 + side * 0.5 * t_rim * miter.1,
            );
            let hub_bend = (
                bend_hub.0 + side * 0.5 * t_hub * miter.0,
                bend_hub.1 + side * 0.5 * t_hub * miter.1,
            );
            (rim_bend, hub_bend)
        };
        let (field_rim_bend, field_hub_bend) = face(1.0);
        let (inner_rim_bend, inner_hub_bend) = face(-1.0);
        // Tread: cone through the rolling circle.
        let tread_r = |z: f64| x1 - (z - t.rolling_circle_z) * t.tread_taper;
        // Corners, clockwise in (z, r): up the inner face, over the flange and the tread,
        // down the field face, along the rim's underside, down the web's field-side face,
        // around the hub, up the web's flange-side face.
        let corners_with = |bend_radius: f64| {
            [
                (0.0, r_int, cr),
                (0.0, x1 + t.flange_height, t.flange_tip_radius),
                (
                    t.flange_top_width,
                    x1 + t.flange_height,
                    t.flange_tip_radius,
                ),
                (
                    t.flange_root_z,
                    tread_r(t.flange_root_z),
                    t.flange_root_radius,
                ),
                (t.rolling_circle_z, x1, 0.0),
                (t.tyre_width, tread_r(t.tyre_width), cr),
                (t.tyre_width, r_int, cr),
                (rim_hi, r_int, rim_fillet),
                (field_rim_bend.0, field_rim_bend.1, bend_radius),
                (field_hub_bend.0, field_hub_bend.1, bend_radius),
                (hub_centre + 0.5 * t_hub, t.hub_outer_radius, fillet),
                (hub_hi, t.hub_outer_radius, cr),
                (hub_hi, t.bore_radius, cr),
                (hub_lo, t.bore_radius, cr),
                (hub_lo, t.hub_outer_radius, cr),
                (hub_centre - 0.5 * t_hub, t.hub_outer_radius, fillet),
                (inner_hub_bend.0, inner_hub_bend.1, bend_radius),
                (inner_rim_bend.0, inner_rim_bend.1, bend_radius),
                (rim_lo, r_int, rim_fillet),
            ]
        };
        // The bends are rounded as much as fits (a sharper bend is still a wheel); the
        // other roundings are part of the design and must fit.
        const BENDS: [usize; 4] = [8, 9, 16, 17];
        let mut attempt = bend_radius;
        let outline = loop {
            match Outline::from_corners(&corners_with(attempt)) {
                Err(OutlineError::ArcTooSmall { index, .. })
                    if (BENDS.contains(&index) || BENDS.contains(&(index + 1)))
                        && attempt > 0.0 =>
                {
                    attempt = if attempt > 1e-3 { 0.5 * attempt } else { 0.0 };
                }
                other => break other,
            }
        };
        let outline = outline.map_err(|error| match error {
            OutlineError::ArcTooSmall { index, .. } => WheelError::Unbuildable(format!(
                "the rounding at corner {index} ({}) does not fit: fillet radius x2 = {fillet} m, web offset x4 = {} m",
                CORNER_NAMES[index], genes.web_offset
            )),
            OutlineError::SelfIntersection(a, b) => WheelError::Unbuildable(format!(
                "the section overlaps itself (edges {a} and {b}): web offset x4 = {} m, fillet radius x2 = {fillet} m",
                genes.web_offset
            )),
            other => WheelError::Outline(other),
        })?;
        let r1 = t.first_ring_radius;
        let mut ring_radii = [0.0; 7];
        ring_radii[0] = r1;
        for (j, f) in t.ring_fractions.iter().enumerate() {
            ring_radii[j + 1] = r1 + f * (r_int - r1);
        }
        ring_radii[5] = r_int;
        ring_radii[6] = x1 + t.outer_ring_above_wheel_radius;
        let section = WheelSection {
            outline,
            bore_radius: t.bore_radius,
            hub_radius: t.hub_outer_radius,
            wheel_radius: x1,
            inner_tyre_radius: r_int,
            tyre_width: t.tyre_width,
            web_width: t_rim,
            ring_radii,
            contact_point: (t.rolling_circle_z, x1),
        };
        section.validate()?;
        Ok(section)
    }
}

const CORNER_NAMES: [&str; 19] = [
    "rim, inner face, bottom",
    "flange back, top",
    "flange tip",
    "flange root",
    "rolling circle",
    "rim, field face, top",
    "rim, field face, bottom",
    "web to rim, field side",
    "web bend near the rim, field side",
    "web bend near the hub, field side",
    "web to hub, field side",
    "hub, field face, top",
    "bore, field side",
    "bore, inner side",
    "hub, inner face, top",
    "web to hub, inner side",
    "web bend near the hub, inner side",
    "web bend near the rim, inner side",
    "web to rim, inner side",
];

impl WheelSection {
    /// Checks a section's landmarks against its outline (for user-supplied sections).
    pub fn validate(&self) -> Result<(), WheelError> {
        let bad = |m: String| Err(WheelError::Landmarks(m));
        let points = self.outline.discretise(1e-3, 5f64.to_radians(), true).0;
        let (mut r_min, mut r_max) = (f64::INFINITY, f64::NEG_INFINITY);
        for &(_, r) in &points {
            r_min = r_min.min(r);
            r_max = r_max.max(r);
        }
        if r_min.is_nan() || r_min <= 0.0 {
            return bad(format!(
                "the outline reaches r = {r_min}: an axisymmetric section must lie at r > 0"
            ));
        }
        if (self.bore_radius - r_min).abs() > 1e-9 * r_max.max(1.0) {
            return bad(format!(
                "bore_radius = {} differs from the outline's smallest radius {r_min}",
                self.bore_radius
            ));
        }
        if !(self.hub_radius > self.bore_radius && self.hub_radius < self.inner_tyre_radius) {
            return bad(format!(
                "hub_radius = {} must lie between bore_radius ({}) and inner_tyre_radius ({})",
                self.hub_radius, self.bore_radius, self.inner_tyre_radius
            ));
        }
        for (j, pair) in self.ring_radii.windows(2).enumerate() {
            if pair[0].partial_cmp(&pair[1]) != Some(std::cmp::Ordering::Less) {
                return bad(format!(
                    "ring_radii must increase: r{} = {} >= r{} = {}",
                    j + 1,
                    pair[0],
                    j + 2,
                    pair[1]
                ));
            }
        }
        if !(self.ring_radii[0] > r_min && self.ring_radii[5] < r_max) {
            return bad(format!(
                "ring radii r1..r6 must lie within the section's radii ({r_min}, {r_max})"
            ));
        }
        for (name, value) in [
            ("wheel_radius", self.wheel_radius),
            ("inner_tyre_radius", self.inner_tyre_radius),
            ("tyre_width", self.tyre_width),
            ("web_width", self.web_width),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return bad(format!("{name} = {value}: must be a finite length > 0"));
            }
        }
        let (zc, rc) = self.contact_point;
        let nearest = points
            .iter()
            .map(|&(z, r)| (z - zc).hypot(r - rc))
            .fold(f64::INFINITY, f64::min);
        if nearest.is_nan() || nearest >= 2e-3 {
            return bad(format!(
                "contact_point ({zc}, {rc}) is {nearest:.4} m from the outline; it must lie on the tread"
            ));
        }
        Ok(())
    }

    /// Steel volume of the wheel [m^3] (Pappus: area times the centroid's circle).
    pub fn volume(&self) -> f64 {
        let p = self.outline.properties();
        2.0 * std::f64::consts::PI * p.centroid_y * p.area
    }
}

/// (De)serialises an outline as the text format of [`crate::geometry::outline`].
mod outline_text {
    use crate::geometry::Outline;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(outline: &Outline, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&outline.to_text())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Outline, D::Error> {
        let text = String::deserialize(d)?;
        Outline::parse(&text).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_design_matches_table_4_1_and_the_mass() {
        let section = WheelTemplate::default()
            .build(&WheelGenes::REFERENCE)
            .unwrap();
        let table_4_1 = [0.0650, 0.1365, 0.2126, 0.3045, 0.3807, 0.4100, 0.4614];
        for (ours, theirs) in section.ring_radii.iter().zip(table_4_1) {
            assert!((ours - theirs).abs() < 1e-12, "{ours} vs {theirs}");
        }
        assert!((section.wheel_radius - 0.45).abs() < 1e-12);
        assert!((section.inner_tyre_radius - 0.41).abs() < 1e-12);
        assert!((section.tyre_width - 0.13).abs() < 1e-12);
        // Table 4.1: web width 0.0299 m.
        assert!((section.web_width - 0.0299).abs() < 1e-4);
        // Table 4.8: 285.92 kg, within 1 %.
        let mass = 7850.0 * section.volume();
        eprintln!("reference wheel mass {mass} kg");
        assert!((mass / 285.92 - 1.0).abs() < 0.01, "mass {mass} kg");
    }

    #[test]
    fn every_corner_of_the_design_domain_builds() {
        let template = WheelTemplate::default();
        let (lo, hi) = (WheelGenes::LOWER.to_genome(), WheelGenes::UPPER.to_genome());
        for mask in 0..16u32 {
            let genome: Vec<f64> = (0..4)
                .map(|i| if mask & (1 << i) == 0 { lo[i] } else { hi[i] })
                .collect();
            let genes = WheelGenes::from_genome(&genome).unwrap();
            let section = template.build(&genes);
            assert!(section.is_ok(), "{genome:?}: {section:?}");
        }
    }

    #[test]
    fn unbuildable_genomes_give_reasons() {
        let template = WheelTemplate::default();
        let cases = [
            ([0.15, 0.0427, 0.0681, 0.03], "leaves no web"),
            ([0.45, 0.0427, -1.5, 0.03], "gives no web"),
            ([0.45, 0.2, 0.0681, 0.03], "not fit"),
            ([0.45, -0.01, 0.0681, 0.03], "negative"),
            ([0.45, 0.0427, 4.0, 0.03], "not fit"),
            ([f64::NAN, 0.0427, 0.0681, 0.03], "not a finite"),
        ];
        for (genome, reason) in cases {
            let genes = WheelGenes::from_genome(&genome).unwrap();
            let error = template.build(&genes).unwrap_err().to_string();
            assert!(error.contains(reason), "{genome:?}: {error}");
        }
        assert!(WheelGenes::from_genome(&[0.45]).is_err());
    }

    #[test]
    fn sections_round_trip_through_toml() {
        let section = WheelTemplate::default()
            .build(&WheelGenes::REFERENCE)
            .unwrap();
        let text = toml::to_string(&section).unwrap();
        let back: WheelSection = toml::from_str(&text).unwrap();
        back.validate().unwrap();
        assert_eq!(back.ring_radii, section.ring_radii);
        assert!((back.volume() / section.volume() - 1.0).abs() < 1e-9);
    }
}

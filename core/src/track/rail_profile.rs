//! Parametric rail cross-sections (thesis 2.4.3, 4.5): head, web and foot as a filleted
//! polygon. The UIC54 dimensions that catalogues give (height 159 mm, head width 70 mm,
//! web 16 mm, foot 140 mm; EN 13674-1 designation 54E1/UIC54, catalogue section area
//! 69.34 cm^2, I_x 2346 cm^4, I_y 417.5 cm^4, centroid 75.0 mm above the foot) are
//! fixed; the head depth, the foot edge thickness and the foot's slope, which catalogues do
//! not list, were calibrated so that the area and both second moments match the catalogue
//! values (to 1e-3, see the tests; the head's fishing surface is fixed at 1:4). The
//! centroid, not fitted, lies 2.5 mm above the catalogue's 75.0 mm.
//!
//! The head is drawn flat between 13 mm gauge-corner radii: the 300 mm transverse crown
//! radius that matters for the wheel/rail contact (Table 4.2) changes the area by about
//! 1 %, which the calibration absorbs, and does not matter for the rail's bending.

use crate::geometry::SourceBox;
use crate::geometry::{Outline, OutlineError};

/// Dimensions of a rail profile in metres; slopes as rise over run.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailProfile {
    pub height: f64,
    pub head_width: f64,
    /// Depth of the head at its side, from the running surface down.
    pub head_depth: f64,
    /// Fall of the head underside from its side towards the web.
    pub head_underside_slope: f64,
    pub gauge_corner_radius: f64,
    pub head_web_fillet: f64,
    pub web_thickness: f64,
    pub foot_web_fillet: f64,
    pub foot_width: f64,
    pub foot_edge_thickness: f64,
    /// Rise of the foot's upper surface from its edge towards the web.
    pub foot_slope: f64,
    pub foot_edge_radius: f64,
}

impl RailProfile {
    /// UIC54 (54E1-like), calibrated to the catalogue's section properties.
    pub fn uic54() -> Self {
        Self {
            height: 0.159,
            head_width: 0.070,
            head_depth: CALIBRATED[0],
            head_underside_slope: CALIBRATED[1],
            gauge_corner_radius: 0.013,
            head_web_fillet: 0.012,
            web_thickness: 0.016,
            foot_web_fillet: 0.020,
            foot_width: 0.140,
            foot_edge_thickness: CALIBRATED[2],
            foot_slope: CALIBRATED[3],
            foot_edge_radius: 0.002,
        }
    }

    /// The modified UIC54 of thesis 4.5: head 6 mm narrower (73 -> 67 mm between the
    /// EN 13674-1 transition points the thesis uses; 70 -> 64 mm here) and foot
    /// 140 -> 125 mm, everything else as UIC54.
    pub fn uic54_modified() -> Self {
        Self {
            head_width: 0.064,
            foot_width: 0.125,
            ..Self::uic54()
        }
    }

    /// Half widths of head, web and foot, and the heights where the foot's top and the
    /// head's underside meet the web.
    fn key_dimensions(&self) -> KeyDimensions {
        let (hw, tw, fw) = (
            0.5 * self.head_width,
            0.5 * self.web_thickness,
            0.5 * self.foot_width,
        );
        KeyDimensions {
            hw,
            tw,
            fw,
            foot_top: self.foot_edge_thickness + self.foot_slope * (fw - tw),
            head_bottom: self.height - self.head_depth - self.head_underside_slope * (hw - tw),
        }
    }

    /// Corners of the right half, bottom centre first, counter-clockwise.
    fn half_corners(&self) -> Vec<(f64, f64, f64)> {
        let KeyDimensions {
            hw,
            tw,
            fw,
            foot_top,
            head_bottom,
        } = self.key_dimensions();
        vec![
            (fw, 0.0, self.foot_edge_radius),
            (fw, self.foot_edge_thickness, self.foot_edge_radius),
            (tw, foot_top, self.foot_web_fillet),
            (tw, head_bottom, self.head_web_fillet),
            (hw, self.height - self.head_depth, 0.0),
            (hw, self.height, self.gauge_corner_radius),
        ]
    }

    /// The closed outline, symmetric about x = 0, foot at y = 0.
    pub fn outline(&self) -> Result<Outline, OutlineError> {
        let right = self.half_corners();
        let mut corners = right.clone();
        corners.extend(right.iter().rev().map(|&(x, y, r)| (-x, y, r)));
        Outline::from_corners(&corners)
    }
}

impl RailProfile {
    /// The four boxes of thesis 2.6.2.3 (Fig. 2.23) that hold the rail's equivalent
    /// sources: head, web, upper (sloped) part of the foot and the foot plate.
    pub fn source_boxes(&self) -> [SourceBox; 4] {
        let d = self.key_dimensions();
        let head_y = self.height - 0.5 * self.head_depth;
        let plate_y = 0.5 * self.foot_edge_thickness;
        // The sloped part is thickest at the web; its box spans half the foot from the web
        // outwards, where it is still half as thick.
        let upper_thickness = 0.5 * (d.foot_top - self.foot_edge_thickness);
        let upper_y = self.foot_edge_thickness + 0.5 * upper_thickness;
        let upper_x = 0.5 * (d.fw + d.tw);
        [
            SourceBox {
                start: [-d.hw, head_y],
                end: [d.hw, head_y],
                thickness: self.head_depth,
            },
            SourceBox {
                start: [0.0, d.foot_top],
                end: [0.0, d.head_bottom],
                thickness: self.web_thickness,
            },
            SourceBox {
                start: [-upper_x, upper_y],
                end: [upper_x, upper_y],
                thickness: upper_thickness,
            },
            SourceBox {
                start: [-d.fw, plate_y],
                end: [d.fw, plate_y],
                thickness: self.foot_edge_thickness,
            },
        ]
    }
}

/// See [`RailProfile::key_dimensions`].
struct KeyDimensions {
    hw: f64,
    tw: f64,
    fw: f64,
    foot_top: f64,
    head_bottom: f64,
}

/// Head depth, head underside slope, foot edge thickness, foot slope. With the fishing
/// surface under the head fixed at 1:4, the other three were found by Newton's method
/// (finite-difference Jacobian) so that area, I_x and I_y equal the catalogue values.
const CALIBRATED: [f64; 4] = [
    0.040_286_358_345_516_31,
    0.25,
    0.009_561_059_563_368_158,
    0.203_567_518_219_746_47,
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Catalogue values of UIC54: area [m^2], centroid height [m], I_x, I_y [m^4].
    const UIC54: [f64; 4] = [69.34e-4, 0.075, 2346e-8, 417.5e-8];

    fn properties(p: &RailProfile) -> [f64; 4] {
        let s = p.outline().unwrap().properties();
        [s.area, s.centroid_y, s.second_moment_x, s.second_moment_y]
    }

    #[test]
    fn uic54_matches_the_catalogue_section() {
        let v = properties(&RailProfile::uic54());
        for (i, name) in [(0, "area"), (2, "I_x"), (3, "I_y")] {
            let error = v[i] / UIC54[i] - 1.0;
            assert!(error.abs() < 1e-3, "{name}: {error:+.2e}");
        }
        // Not fitted: with straight fishing surfaces the centroid sits 2.5 mm higher than
        // the catalogue's 75.0 mm.
        assert!((v[1] - UIC54[1]).abs() < 0.003, "centroid {}", v[1]);
    }

    #[test]
    fn mass_per_metre_matches_table_4_2() {
        let area = RailProfile::uic54().outline().unwrap().properties().area;
        assert!((area * 7850.0 / 54.43 - 1.0).abs() < 1e-3);
    }

    #[test]
    fn modified_profile_is_lighter_and_keeps_most_of_the_vertical_stiffness() {
        let (reference, modified) = (
            properties(&RailProfile::uic54()),
            properties(&RailProfile::uic54_modified()),
        );
        assert!(modified[0] < reference[0]);
        assert!(
            modified[2] > 0.85 * reference[2],
            "I_x kept: {}",
            modified[2] / reference[2]
        );
        assert!(
            modified[3] < 0.8 * reference[3],
            "I_y drops with the foot width"
        );
        let outline = RailProfile::uic54_modified().outline().unwrap();
        let (min_x, max_x) = outline
            .polygon(1e-3)
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
        assert!((max_x - min_x - 0.125).abs() < 1e-12);
    }

    #[test]
    fn profile_outline_round_trips_through_the_text_format() {
        let outline = RailProfile::uic54().outline().unwrap();
        let reread = Outline::parse(&outline.to_text()).unwrap();
        let (a, b) = (outline.properties(), reread.properties());
        assert!((a.area - b.area).abs() < 1e-15);
    }
}

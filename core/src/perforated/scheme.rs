//! The perforation scheme of thesis 3.3.1 and 3.5.1 (Fig. 3.11, Table 3.1): `n_layer` = 1-3
//! layers of circumferentially equidistant circular holes through the web, layer `l` with
//! `N_l` holes of radius `R_l` whose centres lie at the distance `X_l` from the axis.
//!
//! Table 3.1's bounds depend on `n_layer`. One layer: X_1 0.2-0.4 m. Three layers: X_l in
//! 0.2-0.267, 0.267-0.334 and 0.334-0.4 m. Two layers: X_2 0.3-0.4 m, and X_1's band is
//! garbled in the text; it is taken as 0.2-0.3 m, the rest of the one-layer band, so the
//! two bands tile 0.2-0.4 m as the three-layer ones do. R_l is 0.02-0.045 m and N_l 2-16
//! in every case.
//!
//! Angular phase: the holes of layer `l` are centred at the angles `phase_l + 2 pi j /
//! N_l`. The thesis does not say how layers are placed against each other; by default the
//! first layer starts at 0 and each further layer is turned by half its own pitch
//! (`pi / N_l`), which staggers holes of equal counts. Both are options.
//!
//! A scheme is infeasible, with the reason, when two holes of a layer or of two layers
//! come closer than the ligament, or a hole comes closer than the ligament to the ends of
//! the web's fillets (the web band of [`super::base::BaseWheel`]).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One layer of holes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoleLayer {
    /// N_l: number of holes.
    pub count: u32,
    /// X_l [m]: distance of the hole centres from the axis.
    pub centre_radius: f64,
    /// R_l [m]: hole radius.
    pub radius: f64,
    /// Angle of the first hole's centre [rad].
    pub phase: f64,
}

/// A perforation scheme: its layers, innermost first.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerforationScheme {
    pub layers: Vec<HoleLayer>,
}

/// One hole: centre (x, y) in the wheel's plane and radius [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hole {
    pub layer: usize,
    pub centre: (f64, f64),
    pub radius: f64,
    /// Angle of the centre [rad].
    pub angle: f64,
    /// Distance of the centre from the axis [m].
    pub centre_radius: f64,
}

/// Bounds of one layer's genes (Table 3.1): `(X_min, X_max)`; R and N are common.
pub fn centre_radius_bounds(layers: usize, layer: usize) -> Option<(f64, f64)> {
    match (layers, layer) {
        (1, 0) => Some((0.2, 0.4)),
        (2, 0) => Some((0.2, 0.3)),
        (2, 1) => Some((0.3, 0.4)),
        (3, 0) => Some((0.2, 0.267)),
        (3, 1) => Some((0.267, 0.334)),
        (3, 2) => Some((0.334, 0.4)),
        _ => None,
    }
}

/// Hole radius bounds R_l [m] (Table 3.1).
pub const HOLE_RADIUS_BOUNDS: (f64, f64) = (0.02, 0.045);
/// Hole count bounds N_l (Table 3.1).
pub const HOLE_COUNT_BOUNDS: (u32, u32) = (2, 16);
/// Layer count bounds n_layer (Table 3.1).
pub const LAYER_BOUNDS: (usize, usize) = (1, 3);

/// Why a scheme cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SchemeError {
    #[error("n_layer = {0} is outside 1..=3")]
    LayerCount(usize),
    #[error("layer {layer}: {what}")]
    Value { layer: usize, what: String },
    #[error(
        "layer {layer}: neighbouring holes leave a ligament of {ligament_mm:.1} mm, less than {required_mm:.1} mm"
    )]
    HolesTouch {
        layer: usize,
        ligament_mm: f64,
        required_mm: f64,
    },
    #[error(
        "layers {inner} and {outer}: holes leave a ligament of {ligament_mm:.1} mm, less than {required_mm:.1} mm"
    )]
    LayersTouch {
        inner: usize,
        outer: usize,
        ligament_mm: f64,
        required_mm: f64,
    },
    #[error(
        "layer {layer}: the holes come within {distance_mm:.1} mm of the {fillet} fillet, less than the ligament {required_mm:.1} mm"
    )]
    NearFillet {
        layer: usize,
        fillet: &'static str,
        distance_mm: f64,
        required_mm: f64,
    },
}

impl PerforationScheme {
    /// The unperforated wheel.
    pub fn none() -> Self {
        Self::default()
    }

    /// A scheme from `(N_l, X_l, R_l)` per layer with the default phases (see the module
    /// documentation).
    pub fn with_default_phases(layers: &[(u32, f64, f64)]) -> Self {
        Self {
            layers: layers
                .iter()
                .enumerate()
                .map(|(l, &(count, centre_radius, radius))| HoleLayer {
                    count,
                    centre_radius,
                    radius,
                    phase: if l == 0 || count == 0 {
                        0.0
                    } else {
                        PI / count as f64
                    },
                })
                .collect(),
        }
    }

    /// Every hole of the scheme.
    pub fn holes(&self) -> Vec<Hole> {
        let mut holes = Vec::new();
        for (l, layer) in self.layers.iter().enumerate() {
            for j in 0..layer.count {
                let angle = layer.phase + 2.0 * PI * j as f64 / layer.count as f64;
                holes.push(Hole {
                    layer: l,
                    centre: (
                        layer.centre_radius * angle.cos(),
                        layer.centre_radius * angle.sin(),
                    ),
                    radius: layer.radius,
                    angle,
                    centre_radius: layer.centre_radius,
                });
            }
        }
        holes
    }

    /// The order g of the scheme's rotational symmetry: the greatest common divisor of the
    /// hole counts (`None` for the unperforated wheel, symmetric under every rotation).
    pub fn symmetry_order(&self) -> Option<u32> {
        self.layers
            .iter()
            .map(|l| l.count)
            .reduce(greatest_common_divisor)
    }

    /// Whether every value is a finite, meaningful number and the counts of layers and
    /// holes are in range (not Table 3.1's radius bands: a user may study others).
    pub fn check_values(&self) -> Result<(), SchemeError> {
        if self.layers.len() > LAYER_BOUNDS.1 {
            return Err(SchemeError::LayerCount(self.layers.len()));
        }
        for (l, layer) in self.layers.iter().enumerate() {
            let what = if !(HOLE_COUNT_BOUNDS.0..=HOLE_COUNT_BOUNDS.1).contains(&layer.count) {
                Some(format!("N = {} is outside 2..=16", layer.count))
            } else if !(layer.radius.is_finite() && layer.radius > 0.0) {
                Some(format!("R = {} m is not a radius > 0", layer.radius))
            } else if !(layer.centre_radius.is_finite() && layer.centre_radius > layer.radius) {
                Some(format!(
                    "X = {} m must exceed the hole radius {} m",
                    layer.centre_radius, layer.radius
                ))
            } else if !layer.phase.is_finite() {
                Some("the phase is not finite".to_string())
            } else {
                None
            };
            if let Some(what) = what {
                return Err(SchemeError::Value { layer: l + 1, what });
            }
        }
        Ok(())
    }

    /// Checks the scheme on a web band `[inner, outer]` (radii of the fillets' ends) with
    /// the smallest `ligament` [m] of steel between holes and between a hole and a fillet.
    pub fn check_fit(&self, inner: f64, outer: f64, ligament: f64) -> Result<(), SchemeError> {
        self.check_values()?;
        let mm = |x: f64| 1e3 * x;
        for (l, layer) in self.layers.iter().enumerate() {
            let (x, r) = (layer.centre_radius, layer.radius);
            for (fillet, distance) in [("hub", x - r - inner), ("rim", outer - x - r)] {
                if distance < ligament {
                    return Err(SchemeError::NearFillet {
                        layer: l + 1,
                        fillet,
                        distance_mm: mm(distance),
                        required_mm: mm(ligament),
                    });
                }
            }
            let gap = 2.0 * x * (PI / layer.count as f64).sin() - 2.0 * r;
            if gap < ligament {
                return Err(SchemeError::HolesTouch {
                    layer: l + 1,
                    ligament_mm: mm(gap),
                    required_mm: mm(ligament),
                });
            }
        }
        let holes = self.holes();
        for (i, a) in holes.iter().enumerate() {
            for b in &holes[i + 1..] {
                if a.layer == b.layer {
                    continue;
                }
                let d = (a.centre.0 - b.centre.0).hypot(a.centre.1 - b.centre.1);
                let gap = d - a.radius - b.radius;
                if gap < ligament {
                    return Err(SchemeError::LayersTouch {
                        inner: a.layer.min(b.layer) + 1,
                        outer: a.layer.max(b.layer) + 1,
                        ligament_mm: mm(gap),
                        required_mm: mm(ligament),
                    });
                }
            }
        }
        Ok(())
    }

    /// A compact text form, `N:X:R` per layer joined by `+` (`6:0.26:0.03+8:0.4:0.03`), the
    /// phases the default ones; `none` for the unperforated wheel.
    pub fn parse(text: &str) -> Result<Self, String> {
        let text = text.trim();
        if text.eq_ignore_ascii_case("none") || text.is_empty() {
            return Ok(Self::none());
        }
        let mut layers = Vec::new();
        for (l, part) in text.split('+').enumerate() {
            let fields: Vec<&str> = part.split(':').map(str::trim).collect();
            let [n, x, r] = fields[..] else {
                return Err(format!(
                    "layer {}: expected N:X:R (count, centre radius and hole radius in m), got {part:?}",
                    l + 1
                ));
            };
            let count = n
                .parse::<u32>()
                .map_err(|_| format!("layer {}: N = {n:?} is not a whole number", l + 1))?;
            let number = |s: &str, name: &str| {
                s.parse::<f64>()
                    .map_err(|_| format!("layer {}: {name} = {s:?} is not a number", l + 1))
            };
            layers.push((count, number(x, "X")?, number(r, "R")?));
        }
        let scheme = Self::with_default_phases(&layers);
        scheme.check_values().map_err(|e| e.to_string())?;
        Ok(scheme)
    }
}

fn greatest_common_divisor(a: u32, b: u32) -> u32 {
    if b == 0 {
        a
    } else {
        greatest_common_divisor(b, a % b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetry_order_is_the_common_factor_of_the_counts() {
        let s = PerforationScheme::with_default_phases(&[(8, 0.22, 0.03), (14, 0.4, 0.03)]);
        assert_eq!(s.symmetry_order(), Some(2));
        let s = PerforationScheme::with_default_phases(&[(7, 0.22, 0.03), (8, 0.4, 0.03)]);
        assert_eq!(s.symmetry_order(), Some(1));
        assert_eq!(PerforationScheme::none().symmetry_order(), None);
    }

    #[test]
    fn touching_holes_and_fillets_are_infeasible_with_a_reason() {
        let ok = PerforationScheme::with_default_phases(&[(6, 0.26, 0.03)]);
        assert_eq!(ok.check_fit(0.16, 0.49, 0.01), Ok(()));
        // 16 holes of 45 mm at 0.2 m overlap: pitch 2 * 0.2 * sin(pi / 16) = 78 mm.
        let crowded = PerforationScheme::with_default_phases(&[(16, 0.2, 0.045)]);
        let error = crowded.check_fit(0.1, 0.49, 0.01).unwrap_err();
        assert!(
            matches!(error, SchemeError::HolesTouch { layer: 1, .. }),
            "{error}"
        );
        let near_hub = PerforationScheme::with_default_phases(&[(6, 0.2, 0.045)]);
        let error = near_hub.check_fit(0.16, 0.49, 0.01).unwrap_err();
        assert!(error.to_string().contains("hub fillet"), "{error}");
        let mut layers =
            PerforationScheme::with_default_phases(&[(6, 0.26, 0.04), (6, 0.33, 0.04)]);
        layers.layers[1].phase = 0.0;
        assert!(matches!(
            layers.check_fit(0.16, 0.49, 0.01),
            Err(SchemeError::LayersTouch { .. })
        ));
    }

    #[test]
    fn the_text_form_names_what_is_wrong() {
        let s = PerforationScheme::parse("6:0.26039:0.03031").unwrap();
        assert_eq!(s.layers.len(), 1);
        assert_eq!(s.layers[0].count, 6);
        assert_eq!(
            PerforationScheme::parse("none").unwrap(),
            PerforationScheme::none()
        );
        assert!(
            PerforationScheme::parse("6:0.26")
                .unwrap_err()
                .contains("N:X:R")
        );
        assert!(
            PerforationScheme::parse("40:0.3:0.03")
                .unwrap_err()
                .contains("2..=16")
        );
        assert!(
            PerforationScheme::parse("6:x:0.03")
                .unwrap_err()
                .contains("X")
        );
    }
}

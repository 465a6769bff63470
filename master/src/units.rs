//! Names and units of genes and recorded quantities, for terminal output, JSON and figure
//! axes: the wheel section's x1..x4 (thesis Table 3.2, docs/wheel-geometry.md), the
//! perforation scheme's n_layer, N_l, X_l, R_l (Table 3.1, docs/perforated-wheel.md) and
//! the objectives and diagnostics the pipelines record.

use quietwheel_core::Problem;
use serde::Serialize;

/// What a gene or quantity is and its unit ("-" for a pure number).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Meaning {
    pub description: String,
    pub unit: String,
}

impl Meaning {
    fn new(description: &str, unit: &str) -> Self {
        Self {
            description: description.into(),
            unit: unit.into(),
        }
    }

    /// "name: description [unit]", the form of an axis description.
    pub fn axis(&self, name: &str) -> String {
        format!("{name}: {} [{}]", self.description, self.unit)
    }
}

/// The wheel section genes x1..x4 (thesis Table 3.2).
fn wheel_gene(name: &str) -> Option<Meaning> {
    Some(match name {
        "x1" => Meaning::new("wheel radius at the rolling circle", "m"),
        "x2" => Meaning::new("web-to-hub fillet radius", "m"),
        "x3" => Meaning::new("web thickness factor, thickness (1 + x3) k_thick", "-"),
        "x4" => Meaning::new("axial offset of the hub from the rim", "m"),
        _ => return None,
    })
}

/// The meaning of gene `name` of `problem`.
pub fn gene(problem: &Problem, name: &str) -> Meaning {
    match problem {
        Problem::WheelSection(_) => wheel_gene(name).unwrap_or_else(|| Meaning::new("gene", "-")),
        Problem::PerforatedWheel(_) => {
            let layer = name.get(1..).unwrap_or("");
            match name.chars().next() {
                _ if name == "n_layer" => Meaning::new("number of hole layers", "-"),
                Some('N') => Meaning::new(&format!("holes in layer {layer}"), "-"),
                Some('X') => Meaning::new(
                    &format!("hole-centre radius of layer {layer}, position in its band"),
                    "0-1",
                ),
                Some('R') => Meaning::new(&format!("hole radius of layer {layer}"), "m"),
                _ => Meaning::new("gene", "-"),
            }
        }
        Problem::TrackSection(_) => wheel_gene(name).unwrap_or_else(|| match name {
            "head_width" => Meaning::new("rail head width", "m"),
            "foot_width" => Meaning::new("rail foot width", "m"),
            "web_thickness" => Meaning::new("rail web thickness", "m"),
            "head_depth" => Meaning::new("rail head depth at the side", "m"),
            "pad_stiffness" => Meaning::new("vertical rail pad stiffness per length", "N/m^2"),
            "pad_loss_factor" => Meaning::new("rail pad loss factor", "-"),
            "ballast_stiffness" => Meaning::new("vertical ballast stiffness per length", "N/m^2"),
            _ => Meaning::new("gene", "-"),
        }),
        _ => Meaning::new("decision variable", "-"),
    }
}

/// The meaning of a recorded objective or diagnostic `name`, when known.
pub fn quantity(name: &str) -> Option<Meaning> {
    let (description, unit) = match name {
        "law_dba" => ("wheel sound power level L_A,W", "dB(A)"),
        "lar_dba" => ("rail sound power level L_A,R", "dB(A)"),
        "lasl_dba" => ("sleeper sound power level L_A,Sl", "dB(A)"),
        "lat_dba" => ("total sound power level L_A,T", "dB(A)"),
        "track_dba" => (
            "track sound power level L_A,R+Sl (rail and sleeper)",
            "dB(A)",
        ),
        "obj_nf" => ("NF-max objective, 1 / mean natural frequency", "1/Hz"),
        "mean_frequency_hz" => ("mean natural frequency", "Hz"),
        "mass_kg" => ("mass", "kg"),
        "fatigue_margin" => ("EN 13979-1 fatigue margin, permissible / actual range", "-"),
        "modes" => ("modes in the analysis band", "-"),
        "rail_mass_kg_per_m" => ("rail mass per length", "kg/m"),
        "rail_area_m2" => ("rail cross-section area", "m^2"),
        "wheel_mass_kg" => ("wheel mass", "kg"),
        "rail_mass_fraction" => ("rail mass, fraction of UIC54's", "-"),
        "vertical_bending_fraction" => {
            ("rail vertical bending stiffness, fraction of UIC54's", "-")
        }
        "lateral_bending_fraction" => ("rail lateral bending stiffness, fraction of UIC54's", "-"),
        "f" | "objective" => ("objective", "-"),
        "f1" => ("first objective", "-"),
        "f2" => ("second objective", "-"),
        _ => return None,
    };
    Some(Meaning::new(description, unit))
}

/// A short label with the unit of a recorded quantity ("L_A,W [dB(A)]"), or the name.
pub fn short_label(name: &str) -> String {
    match name {
        "law_dba" => "L_A,W [dB(A)]".into(),
        "lat_dba" => "L_A,T [dB(A)]".into(),
        "lar_dba" => "L_A,R [dB(A)]".into(),
        "lasl_dba" => "L_A,Sl [dB(A)]".into(),
        "track_dba" => "L_A,R+Sl [dB(A)]".into(),
        "mass_kg" => "mass [kg]".into(),
        "mean_frequency_hz" => "mean natural frequency [Hz]".into(),
        "obj_nf" => "Obj_NF [1/Hz]".into(),
        "fatigue_margin" => "fatigue margin [-]".into(),
        other => other.into(),
    }
}

/// An axis description of a recorded quantity: "name: description [unit]", or the name.
pub fn quantity_axis(name: &str) -> String {
    quantity(name).map_or_else(|| name.to_string(), |m| m.axis(name))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RunConfig;

    #[test]
    fn genes_and_quantities_have_units() {
        let config = RunConfig::embedded_default();
        let problem = config.evaluation().problem;
        assert_eq!(gene(&problem, "x1").unit, "m");
        assert_eq!(gene(&problem, "x3").unit, "-");
        assert_eq!(
            gene(&problem, "x1").axis("x1"),
            "x1: wheel radius at the rolling circle [m]"
        );
        assert_eq!(quantity("law_dba").map(|m| m.unit), Some("dB(A)".into()));
        assert_eq!(quantity_axis("unknown"), "unknown");
    }
}

//! The `modal`, `fatigue` and `wheel-sections` commands: the modal analysis of one wheel
//! (thesis 3.5.2, 3.6; a genome or a user's outline file) written as a mode table (CSV,
//! JSON), mode shapes reconstructed in 3D from their harmonic (legacy VTK for ParaView)
//! and the receptances of Eq. 2.6 (CSV, SVG); its EN 13979-1 fatigue check (3.4) as a
//! summary (JSON), the stress range per node (CSV) and maps of the section (SVG, VTK); and
//! drawings of the parametric sections (Fig. 3.12).

use crate::config::ConfigError;
use crate::plot::{LineChart, Series};
use crate::store::write_atomic;
use anyhow::{Context, Result};
use num_complex::Complex64;
use quietwheel_core::FieldError;
use quietwheel_core::acoustics::bands::band_centre;
use quietwheel_core::acoustics::wheel_noise::WheelNoise;
use quietwheel_core::fe::material::Material;
use quietwheel_core::geometry::Outline;
use quietwheel_core::pipeline::analysis::WheelAnalysis;
use quietwheel_core::pipeline::wheel_section::WheelProblemConfig;
use quietwheel_core::wheel::fatigue::FatigueResult;
use quietwheel_core::wheel::modal::{ModalSolution, WheelModel};
use quietwheel_core::wheel::receptance::{WheelReceptance, wheel_receptance};
use quietwheel_core::wheel::{SectionLandmarks, WheelGenes, WheelSection, WheelTemplate};
use std::fmt::Write;
use std::path::Path;

/// Reads and checks the options of a `modal`, `fatigue` or `noise` command: the
/// `[problem.wheel_section]` table of a run config as a file of its own (every table
/// optional); errors name the field.
pub fn load_wheel_config(path: &Path) -> Result<WheelAnalysis, ConfigError> {
    let config: WheelProblemConfig =
        toml::from_str(&read(path)?).map_err(|e| ConfigError::Parse {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
    Ok(WheelAnalysis::new(config)?)
}

/// The wheel analysis of the config at `path`, or of the defaults without one.
pub fn wheel_config_or_default(path: Option<&Path>) -> Result<WheelAnalysis, ConfigError> {
    match path {
        Some(path) => load_wheel_config(path),
        None => Ok(WheelAnalysis::new(WheelProblemConfig::default())?),
    }
}

/// The default options of the single-wheel commands, with the material written out.
pub fn default_wheel_config() -> WheelProblemConfig {
    WheelProblemConfig {
        material: Some(Material::steel()),
        ..WheelProblemConfig::default()
    }
}

fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Parses `x1,x2,x3,x4`.
pub fn parse_genome(text: &str) -> Result<WheelGenes, ConfigError> {
    let bad = |message: String| ConfigError::Field(FieldError::new("--genome", message));
    let values: Vec<f64> = text
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| bad(format!("{text:?}: {e}; expected x1,x2,x3,x4 in m, m, -, m")))?;
    WheelGenes::from_genome(&values).map_err(|e| bad(e.to_string()))
}

/// A user's section: an outline file and a landmarks file.
pub fn load_section(outline: &Path, landmarks: &Path) -> Result<WheelSection, ConfigError> {
    let parsed = Outline::parse(&read(outline)?).map_err(|e| ConfigError::Parse {
        path: outline.display().to_string(),
        message: e.to_string(),
    })?;
    let marks: SectionLandmarks =
        toml::from_str(&read(landmarks)?).map_err(|e| ConfigError::Parse {
            path: landmarks.display().to_string(),
            message: e.to_string(),
        })?;
    WheelSection::from_outline(parsed, &marks).map_err(|e| {
        ConfigError::Field(FieldError::new(
            landmarks.display().to_string(),
            e.to_string(),
        ))
    })
}

/// Runs the modal analysis of `section` and writes the report into `dir`.
pub fn write_modal_report(
    section: &WheelSection,
    analysis: &WheelAnalysis,
    grid: &[f64],
    vtk_slices: usize,
    dir: &Path,
) -> Result<ModalSolution> {
    let model = analysis.model(section)?;
    let solution = model.solve()?;
    write_section_files(section, dir)?;
    write_atomic(dir, "modes.csv", modes_csv(&solution).as_bytes())?;
    let quality = model.mesh().quality();
    let summary = serde_json::json!({
        "section": {
            "wheel_radius_m": section.wheel_radius,
            "mass_kg": analysis.mass(section),
            "ring_radii_m": section.ring_radii,
            "contact_point_m": section.contact_point,
        },
        "mesh": {
            "elements": quality.elements,
            "quadrilaterals": quality.quadrilaterals,
            "nodes": quality.nodes,
            "free_dofs": model.dofs(),
            "min_angle_deg": quality.min_angle_deg,
            "max_angle_deg": quality.max_angle_deg,
            "max_edge_m": quality.max_edge,
            "min_jacobian_ratio": quality.min_jacobian_ratio,
        },
        "options": analysis.config().modal,
        "timings_ms": {
            "mesh": solution.timings.mesh.as_secs_f64() * 1e3,
            "assembly": solution.timings.assembly.as_secs_f64() * 1e3,
            "factorization": solution.timings.factorization.as_secs_f64() * 1e3,
            "eigensolve": solution.timings.eigensolve.as_secs_f64() * 1e3,
            "identification": solution.timings.identification.as_secs_f64() * 1e3,
        },
        "modes": solution.modes,
    });
    write_atomic(
        dir,
        "modes.json",
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    write_atomic(dir, "modes.vtk", &modes_vtk(&model, &solution, vtk_slices))?;
    let receptance = wheel_receptance(&solution.modes, grid);
    write_atomic(
        dir,
        "receptance_point.csv",
        point_csv(&receptance).as_bytes(),
    )?;
    write_atomic(
        dir,
        "receptance_rings.csv",
        rings_csv(&receptance).as_bytes(),
    )?;
    write_atomic(
        dir,
        "receptance.svg",
        receptance_chart(&receptance).to_svg().as_bytes(),
    )?;
    write_atomic(
        dir,
        "section.svg",
        crate::plot::drawing::sections_svg(
            "Wheel cross-section",
            AXIAL,
            RADIAL,
            &[("section", section.outline.polygon(0.5e-3))],
        )
        .as_bytes(),
    )?;
    Ok(solution)
}

fn modes_csv(solution: &ModalSolution) -> String {
    let mut csv = String::from(
        "number,nodal_diameters,nodal_circles,class,frequency_hz,damping_ratio,multiplicity,\
contact_radial,contact_axial,contact_circumferential,contact_rotation,\
ring1_axial,ring2_axial,ring3_axial,ring4_axial,ring5_axial,ring6_axial\n",
    );
    for m in &solution.modes {
        let _ = write!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{}",
            m.number,
            m.nodal_diameters,
            m.nodal_circles,
            m.class.name(),
            m.frequency_hz,
            m.damping_ratio,
            m.multiplicity,
            m.contact.radial,
            m.contact.axial,
            m.contact.circumferential,
            m.contact.rotation
        );
        for r in m.rings {
            let _ = write!(csv, ",{r}");
        }
        csv.push('\n');
    }
    csv
}

/// Axis descriptions of drawings of a wheel section.
pub const AXIAL: &str = "axial z [m]";
pub const RADIAL: &str = "radius r [m]";

const DIRECTIONS: [&str; 3] = ["radial", "axial", "circumferential"];

/// A table of complex values per frequency: `names` give the columns (each as _re, _im).
fn complex_table<'a, R>(h: &WheelReceptance, names: &[String], rows: R) -> String
where
    R: Iterator<Item = Vec<&'a Complex64>>,
{
    let mut csv = String::from("frequency_hz");
    for name in names {
        let _ = write!(csv, ",{name}_re,{name}_im");
    }
    csv.push('\n');
    for (f, values) in h.frequencies_hz.iter().zip(rows) {
        let _ = write!(csv, "{f}");
        for value in values {
            let _ = write!(csv, ",{},{}", value.re, value.im);
        }
        csv.push('\n');
    }
    csv
}

fn point_csv(h: &WheelReceptance) -> String {
    let names: Vec<String> = DIRECTIONS
        .iter()
        .flat_map(|j| DIRECTIONS.iter().map(move |k| format!("{j}_{k}")))
        .collect();
    complex_table(
        h,
        &names,
        h.point.iter().map(|p| p.iter().flatten().collect()),
    )
}

fn rings_csv(h: &WheelReceptance) -> String {
    let names: Vec<String> = (1..=6)
        .flat_map(|ring| {
            DIRECTIONS
                .iter()
                .map(move |k| format!("ring{ring}_axial_per_{k}"))
        })
        .collect();
    complex_table(
        h,
        &names,
        h.rings.iter().map(|r| r.iter().flatten().collect()),
    )
}

/// Creates `dir` and writes the section's outline and landmarks into it, so every report
/// can be re-run on exactly its wheel (`--outline` / `--landmarks`).
pub fn write_section_files(section: &WheelSection, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    write_atomic(dir, "section.outline", section.outline.to_text().as_bytes())?;
    write_atomic(
        dir,
        "landmarks.toml",
        toml::to_string_pretty(&section.landmarks())?.as_bytes(),
    )?;
    Ok(())
}

/// A-weighted band levels of a wheel noise result as a chart series.
pub fn swl_series(name: String, noise: &WheelNoise) -> Series {
    band_series(name, &noise.bands, &noise.swl_a)
}

/// Levels per one-third-octave band as a curve over the band centres.
pub fn band_series(name: String, bands: &[i32], levels: &[f64]) -> Series {
    Series {
        name,
        points: bands
            .iter()
            .zip(levels)
            .map(|(&b, &l)| (band_centre(b), l))
            .collect(),
    }
}

fn receptance_chart(h: &WheelReceptance) -> LineChart {
    let db = |x: Complex64| 20.0 * x.norm().log10();
    let series = |name: &str, j: usize, k: usize| Series {
        name: name.into(),
        points: h
            .frequencies_hz
            .iter()
            .zip(&h.point)
            .map(|(&f, p)| (f, db(p[j][k])))
            .collect(),
    };
    LineChart {
        title: "Wheel point receptance at the contact (Eq. 2.6)".into(),
        x_label: "frequency [Hz]".into(),
        y_label: "|H| [dB re 1 m/N]".into(),
        log_x: true,
        scatter: false,
        series: vec![
            series("radial", 0, 0),
            series("axial", 1, 1),
            series("radial-axial", 0, 1),
            series("circumferential", 2, 2),
        ],
    }
}

/// Legacy VTK (binary, big-endian) unstructured grid: the section's corner nodes revolved
/// into `slices` cells around the axis (wedges from triangles, hexahedra from
/// quadrilaterals), one displacement vector array per mode (the cos twin, reconstructed
/// from the section amplitudes and the harmonic).
fn modes_vtk(model: &WheelModel, solution: &ModalSolution, slices: usize) -> Vec<u8> {
    let mesh = model.mesh();
    let slices = slices.max(3);
    let mut corner = vec![usize::MAX; mesh.nodes.len()];
    let mut corners = Vec::new();
    for el in &mesh.elements {
        for &node in el.corners() {
            if corner[node] == usize::MAX {
                corner[node] = corners.len();
                corners.push(node);
            }
        }
    }
    let per_slice = corners.len();
    let points = per_slice * slices;
    let angle = |s: usize| 2.0 * std::f64::consts::PI * s as f64 / slices as f64;
    let mut out = Vec::new();
    out.extend_from_slice(
        format!("# vtk DataFile Version 3.0\nquietwheel wheel modes\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS {points} float\n").as_bytes(),
    );
    let push = |out: &mut Vec<u8>, v: f64| out.extend_from_slice(&(v as f32).to_be_bytes());
    for s in 0..slices {
        let (sin, cos) = angle(s).sin_cos();
        for &node in &corners {
            let [z, r] = mesh.nodes[node];
            push(&mut out, r * cos);
            push(&mut out, r * sin);
            push(&mut out, z);
        }
    }
    let cells = mesh.elements.len() * slices;
    let list: usize = mesh
        .elements
        .iter()
        .map(|el| 1 + 2 * el.corners().len())
        .sum();
    out.extend_from_slice(format!("\nCELLS {cells} {}\n", list * slices).as_bytes());
    for s in 0..slices {
        let next = (s + 1) % slices;
        for el in &mesh.elements {
            out.extend_from_slice(&(2 * el.corners().len() as i32).to_be_bytes());
            for base in [s, next] {
                for &node in el.corners() {
                    out.extend_from_slice(
                        &((base * per_slice + corner[node]) as i32).to_be_bytes(),
                    );
                }
            }
        }
    }
    out.extend_from_slice(format!("\nCELL_TYPES {cells}\n").as_bytes());
    for _ in 0..slices {
        for el in &mesh.elements {
            // VTK_WEDGE or VTK_HEXAHEDRON.
            let kind: i32 = if el.corners().len() == 3 { 13 } else { 12 };
            out.extend_from_slice(&kind.to_be_bytes());
        }
    }
    out.extend_from_slice(format!("\nPOINT_DATA {points}\n").as_bytes());
    for (mode, shape) in solution.modes.iter().zip(&solution.shapes) {
        let n = f64::from(mode.nodal_diameters);
        out.extend_from_slice(
            format!(
                "VECTORS mode_{:03}_n{}_m{}_{:.1}Hz float\n",
                mode.number, mode.nodal_diameters, mode.nodal_circles, mode.frequency_hz
            )
            .as_bytes(),
        );
        for s in 0..slices {
            let theta = angle(s);
            let (sin, cos) = theta.sin_cos();
            let (radial_factor, circumferential_factor) = if mode.nodal_diameters == 0 {
                (1.0, 1.0)
            } else {
                ((n * theta).cos(), (n * theta).sin())
            };
            for &node in &corners {
                let ur = shape[3 * node] * radial_factor;
                let ut = shape[3 * node + 1] * circumferential_factor;
                let uz = shape[3 * node + 2] * radial_factor;
                push(&mut out, ur * cos - ut * sin);
                push(&mut out, ur * sin + ut * cos);
                push(&mut out, uz);
            }
        }
        out.push(b'\n');
    }
    out
}

/// Writes the reference, lower-bound and upper-bound sections (Table 3.2, as Fig. 3.12)
/// as outline files, a dimension table and a drawing.
pub fn write_wheel_sections(template: &WheelTemplate, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut table = String::from(
        "design,x1_m,x2_m,x3,x4_m,mass_kg,area_m2,inner_tyre_radius_m,web_width_m,r1,r2,r3,r4,r5,r6,r7\n",
    );
    let mut drawn = Vec::new();
    for (name, file, genes) in [
        ("reference", "reference", WheelGenes::REFERENCE),
        ("lower bounds", "lower_bounds", WheelGenes::LOWER),
        ("upper bounds", "upper_bounds", WheelGenes::UPPER),
    ] {
        let section = template.build(&genes)?;
        write_atomic(
            dir,
            &format!("{file}.outline"),
            section.outline.to_text().as_bytes(),
        )?;
        let g = genes.to_genome();
        let _ = write!(
            table,
            "{name},{},{},{},{},{:.2},{:.6},{},{},",
            g[0],
            g[1],
            g[2],
            g[3],
            7850.0 * section.volume(),
            section.outline.properties().area,
            section.inner_tyre_radius,
            section.web_width
        );
        let radii: Vec<String> = section
            .ring_radii
            .iter()
            .map(|r| format!("{r:.4}"))
            .collect();
        let _ = writeln!(table, "{}", radii.join(","));
        drawn.push((name, section.outline.polygon(0.5e-3)));
    }
    write_atomic(dir, "wheel_sections.csv", table.as_bytes())?;
    write_atomic(
        dir,
        "wheel_sections.svg",
        crate::plot::drawing::sections_svg(
            "Wheel sections: reference and Table 3.2 bounds",
            AXIAL,
            RADIAL,
            &drawn,
        )
        .as_bytes(),
    )?;
    Ok(())
}

/// Runs the fatigue check of `section` and writes the report into `dir`.
pub fn write_fatigue_report(
    section: &WheelSection,
    analysis: &WheelAnalysis,
    dir: &Path,
) -> Result<FatigueResult> {
    let model = analysis.model(section)?;
    let mut factors = model.no_factorizations();
    let result = analysis.fatigue(&model, &mut factors)?;
    let config = analysis.config();
    write_section_files(section, dir)?;
    let c = &result.critical;
    let summary = serde_json::json!({
        "feasible": result.feasible,
        "max_stress_range_mpa": result.max_range / 1e6,
        "permissible_range_mpa": result.permissible_range / 1e6,
        "margin": result.margin,
        "critical": {
            "z_m": c.point.0,
            "r_m": c.point.1,
            "sigma_max_mpa": c.sigma_max / 1e6,
            "sigma_min_mpa": c.sigma_min / 1e6,
            "case": config.fatigue.cases[c.case].name,
            "angle_deg": c.angle_deg,
        },
        "config": config.fatigue,
        "mesh_elements": model.mesh().elements.len(),
    });
    write_atomic(
        dir,
        "fatigue.json",
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let mut csv = String::from("node,z_m,r_m,sigma_max_pa,sigma_min_pa,range_pa,case,angle_deg\n");
    for n in &result.nodes {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{}",
            n.node,
            n.point.0,
            n.point.1,
            n.sigma_max,
            n.sigma_min,
            n.range,
            config.fatigue.cases[n.case].name,
            n.angle_deg
        );
    }
    write_atomic(dir, "stress_range.csv", csv.as_bytes())?;
    write_atomic(
        dir,
        "stress_range.svg",
        stress_map_svg(&model, &result).as_bytes(),
    )?;
    write_atomic(
        dir,
        "stress_range.vtk",
        stress_map_vtk(&model, &result).as_bytes(),
    )?;
    Ok(result)
}

/// Range per mesh node (NaN outside the evaluated web).
fn node_ranges(model: &WheelModel, result: &FatigueResult) -> Vec<f64> {
    let mut range = vec![f64::NAN; model.mesh().nodes.len()];
    for n in &result.nodes {
        range[n.node] = n.range;
    }
    range
}

/// The section's elements coloured by the stress range in bands of a colour bar (grey
/// outside the evaluated web), with the critical node marked.
fn stress_map_svg(model: &WheelModel, result: &FatigueResult) -> String {
    use crate::plot::Swatch;
    use crate::plot::contour::ColourBar;
    use crate::plot::drawing::{Drawing, Shape};
    use plotters::style::RGBColor;
    let mesh = model.mesh();
    let range = node_ranges(model, result);
    let bar = ColourBar::nice(
        "range [MPa]",
        0.0,
        result.max_range.max(f64::MIN_POSITIVE) / 1e6,
        14,
    );
    let grey = RGBColor(215, 215, 215);
    let mut shapes: Vec<Shape> = mesh
        .elements
        .iter()
        .map(|el| {
            let values: Vec<f64> = el.corners().iter().map(|&i| range[i]).collect();
            let fill = if values.iter().all(|v| v.is_finite()) {
                bar.colour(values.iter().sum::<f64>() / values.len() as f64 / 1e6)
            } else {
                grey
            };
            Shape::Polygon {
                points: el
                    .corners()
                    .iter()
                    .map(|&i| (mesh.nodes[i][0], mesh.nodes[i][1]))
                    .collect(),
                fill: Some((fill, 1.0)),
                outline: Some((fill, 1)),
            }
        })
        .collect();
    shapes.push(Shape::Marker {
        at: result.critical.point,
        colour: RGBColor(0, 0, 0),
        size: 7,
    });
    Drawing {
        title: format!(
            "EN 13979-1 stress range: max {:.1} MPa, margin {:.3}",
            result.max_range / 1e6,
            result.margin
        ),
        x_label: AXIAL.into(),
        y_label: RADIAL.into(),
        shapes,
        legend: vec![
            ("not evaluated".into(), Swatch::Patch(grey)),
            ("critical node".into(), Swatch::Dot(RGBColor(0, 0, 0))),
        ],
        colour_bar: Some(bar),
        plot_size: 560,
    }
    .to_svg()
}

/// Legacy VTK (ASCII) of the section in the (z, r) plane with the stress range and its
/// parts as point data (zero outside the evaluated web, flagged by `evaluated`).
fn stress_map_vtk(model: &WheelModel, result: &FatigueResult) -> String {
    let mesh = model.mesh();
    let mut fields = vec![[0.0f64; 4]; mesh.nodes.len()];
    for n in &result.nodes {
        fields[n.node] = [n.range, n.sigma_max, n.sigma_min, 1.0];
    }
    let mut vtk = format!(
        "# vtk DataFile Version 3.0\nquietwheel EN 13979-1 stress range (x = z axial, y = r radial)\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS {} double\n",
        mesh.nodes.len()
    );
    for &[z, r] in &mesh.nodes {
        let _ = writeln!(vtk, "{z} {r} 0");
    }
    let list: usize = mesh.elements.iter().map(|el| 1 + el.len()).sum();
    let _ = writeln!(vtk, "CELLS {} {list}", mesh.elements.len());
    for el in &mesh.elements {
        let nodes: Vec<String> = el.iter().map(usize::to_string).collect();
        let _ = writeln!(vtk, "{} {}", el.len(), nodes.join(" "));
    }
    let _ = writeln!(vtk, "CELL_TYPES {}", mesh.elements.len());
    for el in &mesh.elements {
        // VTK_QUADRATIC_TRIANGLE or VTK_QUADRATIC_QUAD (the same node order as ours).
        vtk.push_str(if el.len() == 6 { "22\n" } else { "23\n" });
    }
    let _ = writeln!(vtk, "POINT_DATA {}", mesh.nodes.len());
    for (k, name) in [
        "stress_range_pa",
        "sigma_max_pa",
        "sigma_min_pa",
        "evaluated",
    ]
    .iter()
    .enumerate()
    {
        let _ = writeln!(vtk, "SCALARS {name} double 1\nLOOKUP_TABLE default");
        for f in &fields {
            let _ = writeln!(vtk, "{}", f[k]);
        }
    }
    vtk
}

/// Runs the modal analysis and the wheel rolling noise of `section` on the config's
/// Timoshenko track and writes the report into `dir`.
pub fn write_noise_report(
    section: &WheelSection,
    analysis: &WheelAnalysis,
    grid: &[f64],
    dir: &Path,
) -> Result<WheelNoise> {
    let model = analysis.model(section)?;
    let solution = model.solve()?;
    // The grid comes from the command line: a grid past the beam's validity names its flag.
    let setup = analysis.rolling_setup(grid).map_err(|e| {
        let field = if e.field == "frequency_grid" {
            "--max-hz".to_string()
        } else {
            e.field
        };
        ConfigError::Field(FieldError::new(field, e.message))
    })?;
    let noise = analysis.noise(&setup, section, &solution.modes);
    let config = analysis.config();
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut bands =
        String::from("band,centre_hz,wheel_swl_db,wheel_dba,rail_dba,sleeper_dba,total_dba\n");
    for (i, b) in noise.bands.iter().enumerate() {
        let parts = [noise.swl_a[i], noise.rail_swl_a[i], noise.sleeper_swl_a[i]];
        let total = 10.0
            * parts
                .iter()
                .map(|l| 10f64.powf(l / 10.0))
                .sum::<f64>()
                .log10();
        let _ = writeln!(
            bands,
            "{b},{},{},{},{},{},{total}",
            band_centre(*b),
            noise.swl[i],
            parts[0],
            parts[1],
            parts[2]
        );
    }
    write_atomic(dir, "swl.csv", bands.as_bytes())?;
    let mut shares =
        String::from("number,nodal_diameters,nodal_circles,class,frequency_hz,energy_share\n");
    for (m, share) in solution.modes.iter().zip(&noise.mode_shares) {
        let _ = writeln!(
            shares,
            "{},{},{},{},{},{share}",
            m.number,
            m.nodal_diameters,
            m.nodal_circles,
            m.class.name(),
            m.frequency_hz
        );
    }
    write_atomic(dir, "mode_shares.csv", shares.as_bytes())?;
    let mut force = String::from("frequency_hz,vertical_n_rms,lateral_n_rms\n");
    for ((f, v), l) in setup
        .track
        .frequencies_hz
        .iter()
        .zip(&noise.contact_force_vertical)
        .zip(&noise.contact_force_lateral)
    {
        let _ = writeln!(force, "{f},{v},{l}");
    }
    write_atomic(dir, "contact_force.csv", force.as_bytes())?;
    let summary = serde_json::json!({
        "law_dba": noise.law,
        "lar_dba": noise.lar,
        "lasl_dba": noise.lasl,
        "lat_dba": noise.lat,
        "track_model": config.track.model,
        "contact": {
            "vertical_stiffness_n_per_m": noise.contact_stiffness,
            "lateral_stiffness_n_per_m": noise.lateral_contact_stiffness,
            "rolling_semi_axis_m": noise.rolling_semi_axis,
            "lateral_semi_axis_m": noise.lateral_semi_axis,
        },
        "bands": noise.bands,
        "a_weighted_swl_dba": noise.swl_a,
        "rail_dba": noise.rail_swl_a,
        "sleeper_dba": noise.sleeper_swl_a,
        "rolling": config.rolling,
    });
    write_atomic(
        dir,
        "noise.json",
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let component = |name: &str, levels: &[f64]| Series {
        name: name.into(),
        points: noise
            .bands
            .iter()
            .zip(levels)
            .map(|(&b, &l)| (band_centre(b), l))
            .collect(),
    };
    let chart = LineChart {
        title: format!(
            "Sound power: L_A,W {:.2}, L_A,R {:.2}, L_A,Sl {:.2}, L_A,T {:.2} dB(A)",
            noise.law, noise.lar, noise.lasl, noise.lat
        ),
        x_label: "one-third-octave band centre [Hz]".into(),
        y_label: "SWL [dB(A) re 1 pW]".into(),
        log_x: true,
        scatter: false,
        series: vec![
            swl_series("wheel".into(), &noise),
            component("rail", &noise.rail_swl_a),
            component("sleeper", &noise.sleeper_swl_a),
        ],
    };
    write_atomic(dir, "swl.svg", chart.to_svg().as_bytes())?;
    crate::track_report::write_track_report(
        &config.track,
        grid,
        &dir.join("track"),
        crate::progress::ProgressMode::Hidden,
    )?;
    let receptance = wheel_receptance(&solution.modes, grid);
    write_atomic(
        dir,
        "wheel_receptance_point.csv",
        point_csv(&receptance).as_bytes(),
    )?;
    write_atomic(
        dir,
        "wheel_receptance.svg",
        receptance_chart(&receptance).to_svg().as_bytes(),
    )?;
    let force_chart = LineChart {
        title: "Contact force per 1 Hz line".into(),
        x_label: "frequency [Hz]".into(),
        y_label: "force [dB re 1 N rms]".into(),
        log_x: true,
        scatter: false,
        series: vec![
            Series {
                name: "vertical".into(),
                points: setup
                    .track
                    .frequencies_hz
                    .iter()
                    .zip(&noise.contact_force_vertical)
                    .map(|(&f, &v)| (f, 20.0 * v.log10()))
                    .collect(),
            },
            Series {
                name: "lateral".into(),
                points: setup
                    .track
                    .frequencies_hz
                    .iter()
                    .zip(&noise.contact_force_lateral)
                    .map(|(&f, &v)| (f, 20.0 * v.log10()))
                    .collect(),
            },
        ],
    };
    write_atomic(dir, "contact_force.svg", force_chart.to_svg().as_bytes())?;
    Ok(noise)
}

//! The `perforated-modal` command: the modal analysis of a perforated wheel's 3D model
//! (thesis 3.5.1, 4.3.1; `quietwheel_core::perforated`) written as a mode table (CSV,
//! JSON), the mesh of the whole wheel with the mode shapes as point data (legacy VTK,
//! quadratic wedges, for ParaView) and drawings of the planform with its holes and of the
//! section with its web band (SVG), with the EN 13979-1 fatigue check of the same model
//! (thesis 3.4; `quietwheel_core::perforated::fatigue`) on its factorizations
//! (fatigue.json).

use crate::config::ConfigError;
use crate::plot::Swatch;
use crate::plot::drawing::{Drawing, Shape};
use crate::store::write_atomic;
use anyhow::{Context, Result};
use plotters::style::RGBColor;
use quietwheel_core::FieldError;
use quietwheel_core::fe::material::Material;
use quietwheel_core::perforated::base::{BaseWeb, BaseWheel};
use quietwheel_core::perforated::fatigue::SolidFatigue;
use quietwheel_core::perforated::mesh::SectorMesh;
use quietwheel_core::perforated::modal::HarmonicSolution;
use quietwheel_core::perforated::scheme::PerforationScheme;
use quietwheel_core::perforated::{PerforatedModalOptions, PerforatedModes};
use quietwheel_core::wheel::fatigue::FatigueConfig;
use quietwheel_core::wheel::modal::{ModalOptions, ModeSelection, WheelModel};
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The options file of the command (every table optional).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerforatedModalConfig {
    pub modal: PerforatedModalOptions,
    /// The fatigue check's loads, positions and permissible range.
    pub fatigue: FatigueConfig,
    pub material: Option<Material>,
}

/// The design on the command line: a perforation scheme on a base wheel.
#[derive(clap::Args, Debug)]
pub struct PerforatedDesignArgs {
    /// The perforation scheme, `N:X:R` per layer joined by `+` (hole count, hole-centre
    /// radius and hole radius in m), or `none`.
    #[arg(long, default_value = "none")]
    scheme: String,
    /// The base section: `straight` or `curved` web (Fig. 3.10, docs/perforated-wheel.md).
    #[arg(long, default_value = "straight", value_parser = ["straight", "curved"], conflicts_with = "outline")]
    web: String,
    /// A user section outline file as the base (format: docs/wheel-geometry.md); needs
    /// --landmarks and --web-band.
    #[arg(long, requires_all = ["landmarks", "web_band"])]
    outline: Option<PathBuf>,
    /// Landmarks of the outline (bore, radii, rings, contact point; TOML).
    #[arg(long, requires = "outline")]
    landmarks: Option<PathBuf>,
    /// The web band of the outline, `INNER:OUTER` [m]: the radii where the hub fillet ends
    /// and the rim fillet starts (holes keep the ligament from both).
    #[arg(long, requires = "outline", value_name = "INNER:OUTER")]
    web_band: Option<String>,
}

/// Arguments of `perforated-modal`.
#[derive(clap::Args, Debug)]
pub struct PerforatedModalArgs {
    #[command(flatten)]
    design: PerforatedDesignArgs,
    /// Options file: `[modal]` (mesh sizes, ligament, max_frequency, cyclic_symmetry),
    /// `[fatigue]` and `[material]`.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Mode shapes written to the VTK file (the lowest ones).
    #[arg(long, default_value_t = 12)]
    vtk_modes: usize,
    /// Also solve the axisymmetric model of the same (unperforated) section with elements
    /// of this size [m] and write the two spectra side by side (comparison.csv).
    #[arg(long, value_name = "H")]
    compare_axisymmetric: Option<f64>,
    #[arg(long, default_value = "perforated-modal")]
    out: PathBuf,
    /// Print the results as JSON (the report's JSON files) instead of a line of text.
    #[arg(long)]
    json: bool,
}

impl PerforatedModalArgs {
    pub fn run(self) -> Result<ExitCode> {
        let scheme = self.design.scheme()?;
        let config: PerforatedModalConfig = read_options(self.config.as_deref())?;
        config
            .modal
            .validate()
            .map_err(|e| ConfigError::Field(e.within("modal")))?;
        config
            .fatigue
            .validate()
            .map_err(|e| ConfigError::Field(e.within("fatigue")))?;
        if let Some(h) = self.compare_axisymmetric {
            let refused = |message: String| {
                ConfigError::Field(FieldError::new("--compare-axisymmetric", message))
            };
            if !scheme.layers.is_empty() {
                return Err(refused(
                    "needs --scheme none (a perforated wheel is not axisymmetric)".into(),
                )
                .into());
            }
            if !(h.is_finite() && (0.001..=0.05).contains(&h)) {
                return Err(refused(format!("must lie between 0.001 and 0.05 m, got {h}")).into());
            }
        }
        let material = config.material.unwrap_or_else(Material::steel);
        material
            .validate()
            .map_err(|e| ConfigError::Field(e.within("material")))?;
        let base = self.design.base()?;
        let solved = solve_or_report_infeasible(
            &base,
            &scheme,
            &material,
            &config.modal,
            Some(&config.fatigue),
        )?;
        let Some((modes, Some(fatigue))) = solved else {
            return Ok(ExitCode::from(3));
        };
        std::fs::create_dir_all(&self.out)
            .with_context(|| format!("creating {}", self.out.display()))?;
        write_report(&base, &scheme, &config, &modes, self.vtk_modes, &self.out)?;
        write_fatigue(&fatigue, &config.fatigue, &self.out)?;
        if let Some(h) = self.compare_axisymmetric {
            compare_axisymmetric(&base, &material, &config, &modes, h, &self.out)?;
        }
        if self.json {
            crate::run_summary::print_report_json(&self.out, &["modes.json", "fatigue.json"])?;
            return Ok(ExitCode::SUCCESS);
        }
        let count: usize = modes.modes.iter().map(|m| if m.pair { 2 } else { 1 }).sum();
        println!(
            "{count} modes below {:.0} Hz ({} sectors, {} unknowns in the largest harmonic) in {}: mesh {:.0} ms, solve {:.0} ms",
            config.modal.max_frequency,
            modes.sector.sectors,
            modes.solution.largest_problem,
            self.out.display(),
            modes.mesh_time.as_secs_f64() * 1e3,
            modes.solve_time.as_secs_f64() * 1e3,
        );
        let c = &fatigue.critical;
        println!(
            "EN 13979-1: stress range {:.1} MPa, margin {:.3} ({}) at (z, r) = ({:.4}, {:.4}) m, {:.1} degrees, {} with the load at {:.1} degrees",
            fatigue.max_range / 1e6,
            fatigue.margin,
            if fatigue.feasible {
                "feasible"
            } else {
                "infeasible"
            },
            c.point.0,
            c.point.1,
            c.angle_deg,
            config.fatigue.cases[c.case].name,
            c.load_angle_deg
        );
        Ok(ExitCode::SUCCESS)
    }
}

/// Writes the fatigue check's outcome with the case names (fatigue.json).
fn write_fatigue(fatigue: &SolidFatigue, config: &FatigueConfig, dir: &Path) -> Result<()> {
    let json = serde_json::json!({
        "result": fatigue,
        "critical_case": config.cases[fatigue.critical.case].name,
        "config": config,
    });
    write_atomic(
        dir,
        "fatigue.json",
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    Ok(())
}

/// An options file of a perforated-wheel command (the defaults when none is given).
pub fn read_options<T: Default + serde::de::DeserializeOwned>(
    path: Option<&Path>,
) -> Result<T, ConfigError> {
    let Some(path) = path else {
        return Ok(T::default());
    };
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        path: path.display().to_string(),
        source,
    })?;
    toml::from_str::<T>(&text).map_err(|e| ConfigError::Parse {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The modes of a design (and its fatigue check when `fatigue` is given), or `None` after
/// printing why the scheme is infeasible.
pub fn solve_or_report_infeasible(
    base: &BaseWheel,
    scheme: &PerforationScheme,
    material: &Material,
    options: &PerforatedModalOptions,
    fatigue: Option<&FatigueConfig>,
) -> Result<Option<(PerforatedModes, Option<SolidFatigue>)>> {
    let solved = match fatigue {
        Some(config) => {
            PerforatedModes::compute_with_fatigue(base, scheme, material, options, config)
                .map(|(modes, check)| (modes, Some(check)))
        }
        None => PerforatedModes::compute(base, scheme, material, options).map(|m| (m, None)),
    };
    match solved {
        Ok(solved) => Ok(Some(solved)),
        Err(quietwheel_core::perforated::PerforatedError::Scheme(reason)) => {
            eprintln!("infeasible design: {reason}");
            Ok(None)
        }
        Err(e) => Err(e.into()),
    }
}

impl PerforatedDesignArgs {
    /// The perforation scheme.
    pub fn scheme(&self) -> Result<PerforationScheme, ConfigError> {
        PerforationScheme::parse(&self.scheme)
            .map_err(|e| ConfigError::Field(FieldError::new("--scheme", e)))
    }

    /// The base wheel: a user outline with its web band, or one of the two templates.
    pub fn base(&self) -> Result<BaseWheel, ConfigError> {
        let (Some(outline), Some(landmarks), Some(band)) =
            (&self.outline, &self.landmarks, &self.web_band)
        else {
            let web = if self.web == "curved" {
                BaseWeb::Curved
            } else {
                BaseWeb::Straight
            };
            return BaseWheel::template(web)
                .map_err(|e| ConfigError::Field(FieldError::new("--web", e.to_string())));
        };
        let section = crate::wheel_report::load_section(outline, landmarks)?;
        let band_error =
            |message: String| ConfigError::Field(FieldError::new("--web-band", message));
        let radii: Vec<f64> = band
            .split(':')
            .map(|r| r.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| band_error(format!("expected INNER:OUTER in m, got {band:?} ({e})")))?;
        let [inner, outer] = radii[..] else {
            return Err(band_error(format!(
                "expected two radii INNER:OUTER in m, got {band:?}"
            )));
        };
        BaseWheel::new(section, inner, outer).map_err(|e| band_error(e.to_string()))
    }
}

/// Solves the axisymmetric model of the base section (elements of size `h`, harmonics up
/// to 40, every mode below the limit) and writes both spectra in ascending order, each
/// n >= 1 axisymmetric mode counted twice, with their difference (comparison.csv); prints
/// the largest difference.
fn compare_axisymmetric(
    base: &BaseWheel,
    material: &Material,
    config: &PerforatedModalConfig,
    modes: &PerforatedModes,
    h: f64,
    dir: &Path,
) -> Result<()> {
    let options = ModalOptions {
        max_element_size: h,
        max_harmonic: 40,
        modes: ModeSelection::Below {
            frequency_hz: config.modal.max_frequency,
        },
        ..ModalOptions::default()
    };
    let solution = WheelModel::new(&base.section, material, &options)?.solve()?;
    let mut axisymmetric: Vec<(f64, u32)> = solution
        .modes
        .iter()
        .flat_map(|m| std::iter::repeat_n((m.frequency_hz, m.nodal_diameters), m.multiplicity))
        .collect();
    axisymmetric.sort_by(|a, b| a.0.total_cmp(&b.0));
    let solid = modes.solution.wheel_frequencies();
    let mut csv = String::from(
        "mode,frequency_3d_hz,frequency_axisymmetric_hz,harmonic_axisymmetric,difference_percent\n",
    );
    let mut worst: f64 = 0.0;
    for (i, (f, &(g, n))) in solid.iter().zip(&axisymmetric).enumerate() {
        let difference = 100.0 * (f / g - 1.0);
        worst = worst.max(difference.abs());
        writeln!(csv, "{},{f:.4},{g:.4},{n},{difference:.4}", i + 1)?;
    }
    write_atomic(dir, "comparison.csv", csv.as_bytes())?;
    println!(
        "3D {} modes, axisymmetric (h = {h} m) {} modes below {:.0} Hz; largest difference in order {worst:.3} %",
        solid.len(),
        axisymmetric.len(),
        config.modal.max_frequency
    );
    Ok(())
}

/// Writes modes.csv, modes.json, wheel.vtk, planform.svg, section.svg and the base's
/// section.outline and landmarks.toml (to re-run on it with `--outline`) into `dir`.
pub fn write_report(
    base: &BaseWheel,
    scheme: &PerforationScheme,
    config: &PerforatedModalConfig,
    modes: &PerforatedModes,
    vtk_modes: usize,
    dir: &Path,
) -> Result<()> {
    crate::wheel_report::write_section_files(&base.section, dir)?;
    let mut csv = String::from(
        "frequency_hz,sector_harmonic,harmonic,purity,class,nodal_circles,multiplicity\n",
    );
    for m in &modes.modes {
        writeln!(
            csv,
            "{:.4},{},{},{:.4},{},{},{}",
            m.frequency_hz,
            m.sector_harmonic,
            m.harmonic,
            m.purity,
            m.class.name(),
            m.nodal_circles.map_or(String::new(), |c| c.to_string()),
            if m.pair { 2 } else { 1 }
        )?;
    }
    write_atomic(dir, "modes.csv", csv.as_bytes())?;
    let mesh = &modes.sector.mesh;
    let summary = serde_json::json!({
        "scheme": scheme,
        "web_band_m": [base.web_inner_radius, base.web_outer_radius],
        "options": config.modal,
        "mesh": {
            "sectors": modes.sector.sectors,
            "sector_elements": mesh.elements.len(),
            "sector_nodes": mesh.nodes.len(),
            "largest_problem_unknowns": modes.solution.largest_problem,
            "min_jacobian_ratio": modes.sector.min_jacobian_ratio,
            "wheel_volume_m3": mesh.volume() * modes.sector.sectors as f64,
        },
        "timings_ms": {
            "mesh": modes.mesh_time.as_secs_f64() * 1e3,
            "element_matrices": modes.solution.timings.element_matrices.as_secs_f64() * 1e3,
            "assembly": modes.solution.timings.assembly.as_secs_f64() * 1e3,
            "factorization": modes.solution.timings.factorization.as_secs_f64() * 1e3,
            "lanczos": modes.solution.timings.lanczos.as_secs_f64() * 1e3,
            "fatigue_solves": modes.solution.timings.statics.as_secs_f64() * 1e3,
        },
        "harmonics": modes.solution.harmonics.iter().map(|h| serde_json::json!({
            "sector_harmonic": h.harmonic,
            "complex": h.complex,
            "modes": h.eigenvalues.len(),
            "solves": h.solves,
        })).collect::<Vec<_>>(),
        "modes": modes.modes,
    });
    write_atomic(
        dir,
        "modes.json",
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let whole = modes.sector.full_wheel(base.section.bore_radius);
    write_atomic(
        dir,
        "wheel.vtk",
        wheel_vtk(&whole, modes, vtk_modes).as_bytes(),
    )?;
    write_atomic(
        dir,
        "planform.svg",
        planform_svg(base, &whole.0, modes).as_bytes(),
    )?;
    write_atomic(dir, "section.svg", section_svg(base).as_bytes())?;
    Ok(())
}

/// The whole wheel's mesh (quadratic wedges, VTK cell type 26, whose node order is the
/// element's) with the lowest `count` mode shapes (real part of the cyclic shape on every
/// sector) as point vectors.
fn wheel_vtk(
    (full, copies): &(SectorMesh, Vec<Vec<usize>>),
    modes: &PerforatedModes,
    count: usize,
) -> String {
    let sector = &modes.sector;
    let mesh = &full.mesh;
    let mut out = String::from(
        "# vtk DataFile Version 3.0\nquietwheel perforated wheel\nASCII\nDATASET UNSTRUCTURED_GRID\n",
    );
    let _ = writeln!(out, "POINTS {} double", mesh.nodes.len());
    for p in &mesh.nodes {
        let _ = writeln!(out, "{:.7e} {:.7e} {:.7e}", p[0], p[1], p[2]);
    }
    let _ = writeln!(
        out,
        "CELLS {} {}",
        mesh.elements.len(),
        16 * mesh.elements.len()
    );
    for e in &mesh.elements {
        let ids: Vec<String> = e.iter().map(|n| n.to_string()).collect();
        let _ = writeln!(out, "15 {}", ids.join(" "));
    }
    let _ = writeln!(out, "CELL_TYPES {}", mesh.elements.len());
    for _ in &mesh.elements {
        out.push_str("26\n");
    }
    let _ = writeln!(out, "POINT_DATA {}", mesh.nodes.len());
    // The lowest modes with the harmonic solution each comes from.
    let mut chosen: Vec<(&HarmonicSolution, usize, f64)> = modes
        .solution
        .harmonics
        .iter()
        .flat_map(|h| {
            h.eigenvalues
                .iter()
                .enumerate()
                .map(move |(i, &l)| (h, i, l))
        })
        .collect();
    chosen.sort_by(|a, b| a.2.total_cmp(&b.2));
    let nodes = sector.mesh.nodes.len();
    let alpha = std::f64::consts::TAU / sector.sectors as f64;
    for (number, (harmonic, i, value)) in chosen.into_iter().take(count).enumerate() {
        let shape = &harmonic.shapes[i];
        let mut field = vec![[0.0f64; 3]; mesh.nodes.len()];
        for (s, ids) in copies.iter().enumerate() {
            let turn = alpha * s as f64;
            let phase = harmonic.harmonic as f64 * turn;
            let (c, sn) = (turn.cos(), turn.sin());
            for (n, &target) in ids.iter().enumerate() {
                let re = [shape[3 * n], shape[3 * n + 1], shape[3 * n + 2]];
                let im = if harmonic.complex {
                    [
                        shape[3 * nodes + 3 * n],
                        shape[3 * nodes + 3 * n + 1],
                        shape[3 * nodes + 3 * n + 2],
                    ]
                } else {
                    [0.0; 3]
                };
                let u: Vec<f64> = (0..3)
                    .map(|d| phase.cos() * re[d] - phase.sin() * im[d])
                    .collect();
                field[target] = [c * u[0] - sn * u[1], sn * u[0] + c * u[1], u[2]];
            }
        }
        let _ = writeln!(
            out,
            "VECTORS mode_{:02}_{:.1}Hz double",
            number + 1,
            value.max(0.0).sqrt() / std::f64::consts::TAU
        );
        for u in field {
            let _ = writeln!(out, "{:.6e} {:.6e} {:.6e}", u[0], u[1], u[2]);
        }
    }
    out
}

/// The web's planform to scale: wheel, web band (dashed), bore, holes and the sector's
/// sides.
fn planform_svg(base: &BaseWheel, full: &SectorMesh, modes: &PerforatedModes) -> String {
    let (steel, band, black, red) = (
        RGBColor(217, 217, 217),
        RGBColor(238, 238, 238),
        RGBColor(0, 0, 0),
        RGBColor(204, 0, 0),
    );
    let ring = |radius: f64, fill: RGBColor, outline: RGBColor| Shape::Circle {
        centre: (0.0, 0.0),
        radius,
        fill: Some((fill, 1.0)),
        outline: Some((outline, 1)),
    };
    let dashed = |radius: f64| Shape::Line {
        points: (0..=72)
            .map(|k| {
                let a = std::f64::consts::TAU * f64::from(k) / 72.0;
                (radius * a.cos(), radius * a.sin())
            })
            .collect(),
        colour: RGBColor(85, 85, 85),
        width: 1,
        dashed: true,
    };
    let mut shapes = vec![
        ring(base.section.wheel_radius, steel, black),
        ring(base.web_outer_radius, band, band),
        dashed(base.web_outer_radius),
        ring(base.web_inner_radius, steel, steel),
        dashed(base.web_inner_radius),
        ring(base.section.bore_radius, RGBColor(255, 255, 255), black),
    ];
    for hole in &full.holes {
        shapes.push(Shape::Circle {
            centre: hole.centre,
            radius: hole.radius,
            fill: Some((RGBColor(255, 255, 255), 1.0)),
            outline: Some((black, 1)),
        });
    }
    let mut legend = vec![
        (
            format!(
                "web band {:.3}-{:.3} m",
                base.web_inner_radius, base.web_outer_radius
            ),
            Swatch::Patch(band),
        ),
        (format!("{} holes", full.holes.len()), Swatch::Line(black)),
    ];
    if modes.sector.sectors > 1 {
        for angle in [
            modes.sector.start_angle,
            modes.sector.start_angle + std::f64::consts::TAU / modes.sector.sectors as f64,
        ] {
            let (a, b) = (base.web_inner_radius, base.web_outer_radius);
            shapes.push(Shape::Line {
                points: vec![
                    (a * angle.cos(), a * angle.sin()),
                    (b * angle.cos(), b * angle.sin()),
                ],
                colour: red,
                width: 2,
                dashed: false,
            });
        }
        legend.push((
            format!("modelled sector, 1/{}", modes.sector.sectors),
            Swatch::Line(red),
        ));
    }
    Drawing {
        title: "Perforated wheel: planform".into(),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        shapes,
        legend,
        colour_bar: None,
        plot_size: 560,
    }
    .to_svg()
}

/// The section to scale with every radius of the base; the web band's in red.
fn section_svg(base: &BaseWheel) -> String {
    let section = &base.section;
    let polygon = section.outline.polygon(0.001);
    let (zmin, zmax) = polygon
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (grey, red, blue) = (
        RGBColor(85, 85, 85),
        RGBColor(204, 0, 0),
        RGBColor(0, 102, 204),
    );
    let mut shapes = vec![Shape::Polygon {
        points: polygon,
        fill: Some((RGBColor(217, 217, 217), 1.0)),
        outline: Some((RGBColor(0, 0, 0), 1)),
    }];
    let radii = [
        (section.bore_radius, "bore", grey),
        (section.hub_radius, "hub", grey),
        (base.web_inner_radius, "web band from", red),
        (base.web_outer_radius, "web band to", red),
        (section.inner_tyre_radius, "inner tyre", grey),
        (section.wheel_radius, "rolling circle", grey),
    ];
    for (r, name, colour) in radii {
        shapes.push(Shape::Line {
            points: vec![(zmin - 0.01, r), (zmax + 0.01, r)],
            colour,
            width: 1,
            dashed: true,
        });
        shapes.push(Shape::Text {
            at: (zmax + 0.015, r + 0.008),
            text: format!("{name} {r:.3} m"),
            colour,
        });
    }
    shapes.push(Shape::Marker {
        at: section.contact_point,
        colour: blue,
        size: 4,
    });
    Drawing {
        title: format!(
            "Base section: tyre width {:.3} m, web width at the rim {:.3} m",
            section.tyre_width, section.web_width
        ),
        x_label: "axial z from the flange side [m]".into(),
        y_label: crate::wheel_report::RADIAL.into(),
        shapes,
        legend: vec![
            ("web band radii".into(), Swatch::Line(red)),
            ("contact point".into(), Swatch::Dot(blue)),
        ],
        colour_bar: None,
        plot_size: 620,
    }
    .to_svg()
}

//! The `perforated-noise` command: one perforated design's sound power under the study's
//! fixed contact force (thesis 2.3.4, 2.6.1.2, Fig. 2.13; `quietwheel_core::acoustics::
//! contact_force` and `perforated_noise`), written as band levels (CSV, SVG), L_A,W, the
//! modes' shares, the force as time signal and line spectrum (CSV, SVG), the rms normal
//! velocity of the whole wheel's surface (legacy VTK, for ParaView) and, beside them, the
//! design's modal report (`perforated_report`). With `force.realisations` R > 1 the levels
//! are those of the mean band powers over R phase realisations (the study's objective), each
//! realisation's L_A,W is listed, and the force and surface velocity are the first's; with
//! `force.coupling = "each_design"` the force is the design's own (the roughness coupled to
//! its 3D modes' point receptance) instead of the base wheel's.

use crate::config::ConfigError;
use crate::perforated_report::{
    PerforatedDesignArgs, PerforatedModalConfig, read_options, solve_or_report_infeasible,
    write_report,
};
use crate::plot::{LineChart, Series};
use crate::store::write_atomic;
use crate::wheel_report::band_series;
use anyhow::{Context, Result};
use quietwheel_core::acoustics::bands::band_centre;
use quietwheel_core::acoustics::contact_force::{
    ContactForce, ContactForceConfig, ForceCoupling, contact_force_lines,
};
use quietwheel_core::acoustics::perforated_noise::{
    PerforatedNoise, PerforatedNoiseOptions, SurfaceVelocity, design_receptance_terms,
    mean_over_realisations, perforated_noise, surface_velocity,
};
use quietwheel_core::acoustics::wheel_noise::modal_receptance;
use quietwheel_core::fe::material::Material;
use quietwheel_core::perforated::{PerforatedModalOptions, PerforatedModes};
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The options file of the command (every table optional).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerforatedNoiseConfig {
    pub modal: PerforatedModalOptions,
    pub material: Option<Material>,
    /// The contact force (speed, track, roughness, record, seed).
    pub force: ContactForceConfig,
    /// Damping, start of the response, bands, air.
    pub noise: PerforatedNoiseOptions,
}

/// Arguments of `perforated-noise`.
#[derive(clap::Args, Debug)]
pub struct PerforatedNoiseArgs {
    #[command(flatten)]
    design: PerforatedDesignArgs,
    /// Options file: `[modal]`, `[material]`, `[force]` (with `[force.rolling]`,
    /// `[force.track]`, `[force.wheel_modal]`) and `[noise]`.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Seed of the roughness phases (overrides `force.seed`).
    #[arg(long)]
    seed: Option<u64>,
    #[arg(long, default_value = "perforated-noise")]
    out: PathBuf,
    /// Print the results as JSON (the report's JSON files) instead of a line of text.
    #[arg(long)]
    json: bool,
}

impl PerforatedNoiseArgs {
    pub fn run(self) -> Result<ExitCode> {
        let scheme = self.design.scheme()?;
        let mut config: PerforatedNoiseConfig = read_options(self.config.as_deref())?;
        if let Some(seed) = self.seed {
            config.force.seed = seed;
        }
        let field =
            |e: quietwheel_core::FieldError, table: &str| ConfigError::Field(e.within(table));
        config.modal.validate().map_err(|e| field(e, "modal"))?;
        config.force.validate().map_err(|e| field(e, "force"))?;
        config.noise.validate().map_err(|e| field(e, "noise"))?;
        let material = config.material.unwrap_or_else(Material::steel);
        material.validate().map_err(|e| field(e, "material"))?;
        let base = self.design.base()?;
        let started = Instant::now();
        let Some((modes, _)) =
            solve_or_report_infeasible(&base, &scheme, &material, &config.modal, None)?
        else {
            return Ok(ExitCode::from(3));
        };
        let modal_time = started.elapsed();
        let started = Instant::now();
        let base_lines = contact_force_lines(&config.force, &base.section, &material)?;
        let (lines, base_wheel_forces) = match config.force.coupling {
            ForceCoupling::BaseWheel => (base_lines, None),
            ForceCoupling::EachDesign => {
                let terms =
                    design_receptance_terms(&modes, &base, &config.force.wheel_modal.damping)?;
                let coupled =
                    base_lines.coupled_to(|omega| modal_receptance(terms.iter().copied(), omega));
                (coupled, Some(base_lines.realisations(&config.force)))
            }
        };
        let forces = lines.realisations(&config.force);
        let force = &forces[0];
        let force_time = started.elapsed();
        let started = Instant::now();
        let mean_noise = |forces: &[ContactForce]| -> Result<(PerforatedNoise, Vec<f64>)> {
            let realised = forces
                .iter()
                .map(|f| perforated_noise(&modes, &base, f, &config.noise))
                .collect::<Result<Vec<_>, _>>()?;
            let laws = realised.iter().map(|n| n.law).collect();
            Ok((
                mean_over_realisations(&realised).context("no force realisation")?,
                laws,
            ))
        };
        let (noise, realised_laws) = mean_noise(&forces)?;
        // With the design's own force: the same design under the base wheel's, beside it.
        let base_wheel_law = match &base_wheel_forces {
            Some(forces) => Some(mean_noise(forces)?.0.law),
            None => None,
        };
        let response_time = started.elapsed();
        let dir = &self.out;
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let modal_config = PerforatedModalConfig {
            modal: config.modal.clone(),
            material: config.material,
            ..PerforatedModalConfig::default()
        };
        write_report(&base, &scheme, &modal_config, &modes, 0, dir)?;
        write_force(force, dir)?;
        let field = surface_velocity(&modes, &base, force, &config.noise)?;
        write_atomic(dir, "surface_velocity.vtk", surface_vtk(&field).as_bytes())?;
        write_noise(
            &modes,
            &noise,
            force,
            (&realised_laws, base_wheel_law),
            &config,
            dir,
            [modal_time, force_time, response_time],
        )?;
        if self.json {
            crate::run_summary::print_report_json(dir, &["noise.json", "modes.json"])?;
            return Ok(ExitCode::SUCCESS);
        }
        let dominant = noise.dominant_modes(3);
        let realisations = if realised_laws.len() > 1 {
            format!(
                " over {} phase realisations (seeds {}..: {})",
                realised_laws.len(),
                config.force.seed,
                realised_laws
                    .iter()
                    .map(|l| format!("{l:.2}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            String::new()
        };
        let realisations = match base_wheel_law {
            Some(law) => format!("{realisations}, {law:.2} under the base wheel's force"),
            None => realisations,
        };
        println!(
            "L_A,W = {:.2} dB(A){realisations} ({} sectors, force {:.1} N rms); modes {}; report in {}; modal {:.1} s, force {:.1} s, response and sound power {:.2} s",
            noise.law,
            modes.sector.sectors,
            force.rms(),
            dominant
                .iter()
                .map(|&(i, share)| format!(
                    "{:.0} Hz (n = {}, {}) {:.0} %",
                    modes.modes[i].frequency_hz,
                    modes.modes[i].harmonic,
                    modes.modes[i].class.name(),
                    100.0 * share
                ))
                .collect::<Vec<_>>()
                .join(", "),
            dir.display(),
            modal_time.as_secs_f64(),
            force_time.as_secs_f64(),
            response_time.as_secs_f64(),
        );
        Ok(ExitCode::SUCCESS)
    }
}

/// The force as samples (CSV), lines (CSV) and the two charts of Fig. 2.13 (SVG).
pub fn write_force(force: &ContactForce, dir: &Path) -> Result<()> {
    let mut samples = String::from("time_s,force_n\n");
    for (j, f) in force.samples.iter().enumerate() {
        writeln!(samples, "{:.8},{f:.6}", j as f64 / force.sample_rate_hz)?;
    }
    write_atomic(dir, "contact_force.csv", samples.as_bytes())?;
    let mut lines = String::from("frequency_hz,force_rms_n,phase_rad,roughness_rms_um\n");
    for ((f, a), r) in force
        .frequencies_hz
        .iter()
        .zip(&force.amplitudes)
        .zip(&force.roughness_rms)
    {
        writeln!(
            lines,
            "{f},{:.6e},{:.6},{:.6e}",
            a.norm() / 2f64.sqrt(),
            a.arg(),
            r * 1e6
        )?;
    }
    write_atomic(dir, "contact_force_lines.csv", lines.as_bytes())?;
    // The first 50 ms of the record.
    let shown = ((0.05 * force.sample_rate_hz) as usize).min(force.samples.len());
    let time = LineChart {
        title: format!(
            "Contact force F_c(t), first 50 ms of {:.2} s ({:.1} N rms)",
            force.duration(),
            force.rms()
        ),
        x_label: "time [s]".into(),
        y_label: "F_c [N]".into(),
        log_x: false,
        scatter: false,
        series: vec![Series {
            name: "F_c".into(),
            points: (0..shown)
                .map(|j| (j as f64 / force.sample_rate_hz, force.samples[j]))
                .collect(),
        }],
    };
    write_atomic(dir, "contact_force_time.svg", time.to_svg().as_bytes())?;
    let spectrum = LineChart {
        title: "Contact force lines (rms per line)".into(),
        x_label: "frequency [Hz]".into(),
        y_label: "F_c [dB re 1 N]".into(),
        log_x: true,
        scatter: false,
        series: vec![Series {
            name: format!("lines every {} Hz", 1.0 / force.duration()),
            points: force
                .frequencies_hz
                .iter()
                .zip(&force.amplitudes)
                .map(|(&f, a)| (f, 20.0 * (a.norm() / 2f64.sqrt()).log10()))
                .collect(),
        }],
    };
    write_atomic(
        dir,
        "contact_force_spectrum.svg",
        spectrum.to_svg().as_bytes(),
    )?;
    Ok(())
}

/// Band levels (CSV, SVG), mode shares (CSV) and the summary (JSON).
fn write_noise(
    modes: &PerforatedModes,
    noise: &PerforatedNoise,
    force: &ContactForce,
    (realised_laws, base_wheel_law): (&[f64], Option<f64>),
    config: &PerforatedNoiseConfig,
    dir: &Path,
    [modal, force_time, response]: [std::time::Duration; 3],
) -> Result<()> {
    let mut csv = String::from("band,centre_hz,power_w,swl_db,swl_dba\n");
    for (i, &b) in noise.bands.iter().enumerate() {
        writeln!(
            csv,
            "{b},{:.1},{:.6e},{:.3},{:.3}",
            band_centre(b),
            noise.band_power_w[i],
            noise.swl[i],
            noise.swl_a[i]
        )?;
    }
    write_atomic(dir, "noise.csv", csv.as_bytes())?;
    let mut shares = String::from("frequency_hz,harmonic,class,nodal_circles,multiplicity,share\n");
    for (m, share) in modes.modes.iter().zip(&noise.mode_shares) {
        writeln!(
            shares,
            "{:.4},{},{},{},{},{share:.6}",
            m.frequency_hz,
            m.harmonic,
            m.class.name(),
            m.nodal_circles.map_or(String::new(), |c| c.to_string()),
            if m.pair { 2 } else { 1 }
        )?;
    }
    write_atomic(dir, "mode_shares.csv", shares.as_bytes())?;
    let chart = LineChart {
        title: format!(
            "Sound power, radiation efficiency 1: L_A,W {:.2} dB(A)",
            noise.law
        ),
        x_label: "one-third-octave band centre [Hz]".into(),
        y_label: "SWL [dB re 1 pW]".into(),
        log_x: true,
        scatter: false,
        series: vec![
            band_series("A-weighted [dB(A)]".into(), &noise.bands, &noise.swl_a),
            band_series("unweighted [dB]".into(), &noise.bands, &noise.swl),
        ],
    };
    write_atomic(dir, "noise.svg", chart.to_svg().as_bytes())?;
    let dominant: Vec<_> = noise
        .dominant_modes(10)
        .into_iter()
        .map(|(i, share)| serde_json::json!({"mode": modes.modes[i], "share": share}))
        .collect();
    let summary = serde_json::json!({
        "law_dba": noise.law,
        "law_dba_by_realisation": realised_laws,
        "law_dba_base_wheel_force": base_wheel_law,
        "bands": noise.bands,
        "band_power_w": noise.band_power_w,
        "swl_db": noise.swl,
        "swl_dba": noise.swl_a,
        "surface_area_m2": noise.surface_area,
        "sector_triangles": noise.sector_triangles,
        "contact_miss_m": noise.contact_miss,
        "force_rms_n": force.rms(),
        "dominant_modes": dominant,
        "options": {"force": config.force, "noise": config.noise},
        "timings_ms": {
            "modal": modal.as_secs_f64() * 1e3,
            "force": force_time.as_secs_f64() * 1e3,
            "response_and_sound_power": response.as_secs_f64() * 1e3,
        },
    });
    write_atomic(
        dir,
        "noise.json",
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    Ok(())
}

/// The whole wheel's surface triangles (VTK cell type 5, three points each) with their rms
/// normal velocity as cell data.
fn surface_vtk(field: &SurfaceVelocity) -> String {
    let mut vtk = String::from(
        "# vtk DataFile Version 3.0\nperforated wheel: rms normal surface velocity [m/s]\nASCII\nDATASET UNSTRUCTURED_GRID\n",
    );
    let count = field.triangles.len();
    let _ = writeln!(vtk, "POINTS {} double", 3 * count);
    for t in &field.triangles {
        for p in t {
            let _ = writeln!(vtk, "{:.6} {:.6} {:.6}", p[0], p[1], p[2]);
        }
    }
    let _ = writeln!(vtk, "CELLS {count} {}", 4 * count);
    for i in 0..count {
        let _ = writeln!(vtk, "3 {} {} {}", 3 * i, 3 * i + 1, 3 * i + 2);
    }
    let _ = writeln!(vtk, "CELL_TYPES {count}");
    for _ in 0..count {
        vtk.push_str("5\n");
    }
    let _ = writeln!(
        vtk,
        "CELL_DATA {count}\nSCALARS rms_normal_velocity double 1\nLOOKUP_TABLE default"
    );
    for v in &field.rms {
        let _ = writeln!(vtk, "{v:.6e}");
    }
    vtk
}

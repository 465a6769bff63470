//! The `report` command: figures and a summary of a finished run (thesis 4.4): convergence
//! of the best and mean objective, every evaluated design's NF-max objective against its
//! LAW-min objective (the correlation study of 4.4.4), and for the
//! wheel section problem the best design against the reference (cross-sections, band
//! spectra, natural-frequency distributions, levels, mass) beside the thesis's reported
//! results; for the perforation problem, the study's contact force. A multi-objective run's
//! report is its front ([`crate::front_report`]).

use crate::config::{Algorithm, RunConfig};
use crate::front_report::{Mark, write_front_report};
use crate::plot::drawing::sections_svg;
use crate::plot::{LineChart, Series};
use crate::store::write_atomic;
use crate::wheel_report::swl_series;
use anyhow::{Context, Result};
use quietwheel_core::Problem;
use quietwheel_core::pipeline::perforated_wheel::PerforatedWheelEvaluator;
use quietwheel_core::pipeline::wheel_section::WheelSectionEvaluator;
use quietwheel_core::wheel::WheelGenes;
use std::fmt::Write;
use std::path::Path;

/// Pearson's correlation coefficient.
fn correlation(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for &(x, y) in points {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx) * (x - mx);
        syy += (y - my) * (y - my);
    }
    sxy / (sxx * syy).sqrt()
}

/// Writes `<run dir>/report/`: convergence.svg, correlation.svg (when the run records
/// both objectives), and for the wheel section problem sections.svg, swl.svg,
/// frequencies.svg and summary.md.
pub fn write_run_report(run_dir: &Path) -> Result<()> {
    write_run_report_marking(run_dir, &[])
}

/// [`write_run_report`]; a multi-objective run's front figure also marks the best designs
/// of the runs in `marks` (crate::front_report).
pub fn write_run_report_marking(run_dir: &Path, marks: &[Mark]) -> Result<()> {
    let config = RunConfig::load(&run_dir.join("run.toml"))?;
    let out = run_dir.join("report");
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut summary = format!("# Run report: {}\n\n", config.run.name);
    if config.ga.algorithm == Algorithm::Nsga2 {
        write_front_report(run_dir, &config, &out, marks, &mut summary)?;
        write_atomic(&out, "summary.md", summary.as_bytes())?;
        return Ok(());
    }
    // Convergence.
    let mut reader = csv::Reader::from_path(run_dir.join("generations.csv"))?;
    let headers = reader.headers()?.clone();
    let col = |h: &csv::StringRecord, name: &str| h.iter().position(|c| c == name);
    let (g, best, mean) = (
        col(&headers, "generation").context("generation column")?,
        col(&headers, "best_objective").context("best_objective column")?,
        col(&headers, "mean_objective").context("mean_objective column")?,
    );
    let (mut best_series, mut mean_series) = (Vec::new(), Vec::new());
    for record in reader.records() {
        let record = record?;
        let generation: f64 = record[g].parse()?;
        if let Ok(v) = record[best].parse::<f64>() {
            best_series.push((generation, v));
        }
        if let Ok(v) = record[mean].parse::<f64>() {
            mean_series.push((generation, v));
        }
    }
    let convergence = LineChart {
        title: format!("Convergence of {}", config.run.objective),
        x_label: "generation".into(),
        y_label: config.run.objective.clone(),
        log_x: false,
        scatter: false,
        series: vec![
            Series {
                name: "best feasible".into(),
                points: best_series.clone(),
            },
            Series {
                name: "generation mean (feasible)".into(),
                points: mean_series,
            },
        ],
    };
    write_atomic(&out, "convergence.svg", convergence.to_svg().as_bytes())?;
    let best_value = best_series.last().map_or(f64::NAN, |p| p.1);
    let shown = if best_value.abs() < 0.01 {
        format!("{best_value:.5e}")
    } else {
        format!("{best_value:.4}")
    };
    let _ = writeln!(
        summary,
        "{} generations; best {} = {shown}.\n",
        best_series.len(),
        config.run.objective
    );
    // Correlation of the NF-max and LAW-min objectives over every feasible design.
    let mut reader = csv::Reader::from_path(run_dir.join("evaluations.csv"))?;
    let headers = reader.headers()?.clone();
    if let (Some(nf), Some(law), Some(status)) = (
        col(&headers, "obj_nf"),
        col(&headers, "law_dba"),
        col(&headers, "status"),
    ) {
        let mut points = Vec::new();
        for record in reader.records() {
            let record = record?;
            if &record[status] == "feasible" {
                points.push((record[nf].parse::<f64>()?, record[law].parse::<f64>()?));
            }
        }
        if points.len() > 2 {
            let r = correlation(&points);
            let chart = LineChart {
                title: format!(
                    "NF-max objective against L_A,W, {} designs (r = {r:.3})",
                    points.len()
                ),
                x_label: "Obj_NF = 1 / mean natural frequency [1/Hz]".into(),
                y_label: "L_A,W [dB(A)]".into(),
                log_x: false,
                scatter: true,
                series: vec![Series {
                    name: "evaluated designs".into(),
                    points: points.clone(),
                }],
            };
            write_atomic(&out, "correlation.svg", chart.to_svg().as_bytes())?;
            let _ = writeln!(
                summary,
                "Correlation of Obj_NF and L_A,W over the {} feasible designs: r = {r:.3} (the thesis \
                 reports a positive correlation, 4.4.4).\n",
                points.len()
            );
        }
    }
    // The wheel: best against reference.
    let evaluation = config.evaluation();
    if let Problem::WheelSection(problem) = &evaluation.problem {
        let best: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run_dir.join("best.json"))?)?;
        let genome: Option<Vec<f64>> = best["best"]["genome"]
            .as_array()
            .and_then(|a| a.iter().map(serde_json::Value::as_f64).collect());
        if let Some(genome) = genome {
            let limits = quietwheel_core::EvaluationLimits {
                max_mesh_elements: config.dispatch.max_mesh_elements,
            };
            let evaluator = WheelSectionEvaluator::new(problem.as_ref().clone(), limits)
                .map_err(|e| e.within("problem.wheel_section"))?;
            let reference = WheelGenes::REFERENCE.to_genome();
            let (ref_section, ref_modes, ref_noise) = evaluator
                .wheel_noise_of(&reference)
                .map_err(|e| anyhow::anyhow!("reference wheel: {e}"))?;
            let (best_section, best_modes, best_noise) = evaluator
                .wheel_noise_of(&genome)
                .map_err(|e| anyhow::anyhow!("best design: {e}"))?;
            write_atomic(
                &out,
                "sections.svg",
                sections_svg(
                    "Best design and reference wheel",
                    crate::wheel_report::AXIAL,
                    crate::wheel_report::RADIAL,
                    &[
                        ("reference", ref_section.outline.polygon(0.5e-3)),
                        ("best", best_section.outline.polygon(0.5e-3)),
                    ],
                )
                .as_bytes(),
            )?;
            let spectrum =
                |name: &str, noise: &quietwheel_core::acoustics::wheel_noise::WheelNoise| {
                    swl_series(format!("{name} ({:.2} dB(A))", noise.law), noise)
                };
            let chart = LineChart {
                title: "Wheel sound power: best design and reference".into(),
                x_label: "one-third-octave band centre [Hz]".into(),
                y_label: "SWL [dB(A) re 1 pW]".into(),
                log_x: true,
                scatter: false,
                series: vec![
                    spectrum("reference", &ref_noise),
                    spectrum("best", &best_noise),
                ],
            };
            write_atomic(&out, "swl.svg", chart.to_svg().as_bytes())?;
            // Natural-frequency distribution (thesis Fig. 4.20-4.21): frequency against the
            // 3D mode number, pairs counted twice.
            let distribution = |name: &str, modes: &[quietwheel_core::wheel::Mode]| {
                let mean = modes
                    .iter()
                    .map(|m| m.frequency_hz * m.multiplicity as f64)
                    .sum::<f64>()
                    / modes.iter().map(|m| m.multiplicity as f64).sum::<f64>();
                Series {
                    name: format!("{name} (mean {mean:.0} Hz)"),
                    points: modes
                        .iter()
                        .flat_map(|m| {
                            (0..m.multiplicity)
                                .map(move |k| ((m.number + k) as f64, m.frequency_hz))
                        })
                        .collect(),
                }
            };
            let chart = LineChart {
                title: "Natural frequencies: best design and reference".into(),
                x_label: "mode number (pairs counted twice)".into(),
                y_label: "frequency [Hz]".into(),
                log_x: false,
                scatter: true,
                series: vec![
                    distribution("reference", &ref_modes),
                    distribution("best", &best_modes),
                ],
            };
            write_atomic(&out, "frequencies.svg", chart.to_svg().as_bytes())?;
            let density = problem.material.map_or(7850.0, |m| m.density);
            let _ = writeln!(
                summary,
                "| | x1 [m] | x2 [m] | x3 | x4 [m] | L_A,W [dB(A)] | dL_A,W | L_A,R | L_A,Sl | L_A,T | dL_A,T | mass [kg] |"
            );
            let _ = writeln!(
                summary,
                "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
            );
            for (name, g, section, noise) in [
                ("reference", &reference[..], &ref_section, &ref_noise),
                ("best", &genome[..], &best_section, &best_noise),
            ] {
                let _ = writeln!(
                    summary,
                    "| {name} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2} | {:+.2} | {:.2} | {:.2} | {:.2} | {:+.2} | {:.2} |",
                    g[0],
                    g[1],
                    g[2],
                    g[3],
                    noise.law,
                    noise.law - ref_noise.law,
                    noise.lar,
                    noise.lasl,
                    noise.lat,
                    noise.lat - ref_noise.lat,
                    density * section.volume()
                );
            }
            let _ = writeln!(
                summary,
                "\nThesis (4.4, Tables 4.8-4.12 as far as readable): reference L_A,W 101.29 dB(A), \
                 285.92 kg, margin 1.03; all four genes free: LAW-min dL_A,W = -4.96 dB(A) \
                 (x1 = 0.4222 m), NF-max -2.03 dB(A) (x1 = 0.40 m, 247.04 kg, margin 1.84); \
                 fixed radius: LAW-min -3.94, NF-max -1.11 dB(A); reference rail 98.65, sleeper \
                 93.92, total 104.16 dB(A). Ours use the config's track model and the \
                 CNOSSOS-EU/ISO 3095 roughness (docs/validation.md)."
            );
        }
    }
    // The perforation study: the contact force every design was driven with (Fig. 2.13),
    // from the problem's config (the process cache holds it after an embedded run).
    if let Problem::PerforatedWheel(problem) = &evaluation.problem {
        let evaluator = PerforatedWheelEvaluator::new(problem.as_ref().clone())
            .map_err(|e| e.within("problem.perforated_wheel"))?;
        crate::perforated_noise_report::write_force(evaluator.force(), &out)?;
        let _ = writeln!(
            summary,
            "\nContact force of the study: {:.1} N rms over {:.2} s, lines every {} Hz \
             (contact_force.csv, contact_force_lines.csv, contact_force_time.svg, \
             contact_force_spectrum.svg).",
            evaluator.force().rms(),
            evaluator.force().duration(),
            1.0 / evaluator.force().duration()
        );
    }
    write_atomic(&out, "summary.md", summary.as_bytes())?;
    Ok(())
}

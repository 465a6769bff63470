//! The thesis's track study (4.5, Tables 4.14-4.15, Figs. 4.28-4.29): the reference wheel
//! on UIC54 with the reference foundation, and an optimised wheel on the modified UIC54
//! profile (head 64 mm, foot 125 mm wide, `RailProfile::uic54_modified`) with the
//! reference foundation and Foundations 1-3, all on the deformable cross-section track at
//! the config's speed (80 km/h by default) with the contact filter; per case the band
//! sound power of wheel, rail and sleeper and L_A,W, L_A,R, L_A,Sl, L_A,T with their
//! differences from the reference case.
//!
//! Table 4.14 prints the stiffnesses of Table 4.2 under swapped headers (the reference
//! foundation's "lateral" pad stiffness, 2.17e9 N/m^2, is Table 4.2's vertical one): every
//! foundation here takes Table 4.2's assignment, the larger value vertical.
//!
//! Further cases: the best designs of `track_section` runs (their wheel, rail profile and
//! foundation), computed with the same options beside the thesis's five.

use crate::config::RunConfig;
use crate::plot::{LineChart, Series};
use crate::progress::{ProgressMode, StepProgress};
use crate::store::write_atomic;
use crate::wheel_report::{band_series, write_noise_report};
use anyhow::{Context, Result};
use quietwheel_core::Problem;
use quietwheel_core::acoustics::wheel_noise::WheelNoise;
use quietwheel_core::pipeline::analysis::WheelAnalysis;
use quietwheel_core::pipeline::wheel_section::WheelProblemConfig;
use quietwheel_core::track::TrackModel;
use quietwheel_core::track::config::SupportConfig;
use quietwheel_core::track::rail_profile::RailProfile;
use quietwheel_core::wheel::WheelGenes;
use std::fmt::Write;
use std::path::Path;

/// One foundation of Table 4.14 (per unit length, Table 4.2's vertical/lateral
/// assignment): pad and ballast stiffness [N/m^2] vertical and lateral, their loss factors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Foundation {
    /// Its name in Table 4.14 (empty for a run's design).
    pub name: &'static str,
    pub pad_vertical: f64,
    pub pad_lateral: f64,
    pub pad_loss_factor: f64,
    pub ballast_vertical: f64,
    pub ballast_lateral: f64,
    pub ballast_loss_factor: f64,
}

/// Table 4.14's four foundations.
pub const FOUNDATIONS: [Foundation; 4] = [
    Foundation {
        name: "reference foundation",
        pad_vertical: 2.17e9,
        pad_lateral: 1.67e8,
        pad_loss_factor: 0.25,
        ballast_vertical: 1.17e8,
        ballast_lateral: 5.83e7,
        ballast_loss_factor: 2.0,
    },
    Foundation {
        name: "Foundation 1",
        pad_vertical: 6.83e8,
        pad_lateral: 5.27e7,
        pad_loss_factor: 0.5,
        ballast_vertical: 1.67e8,
        ballast_lateral: 8.30e7,
        ballast_loss_factor: 2.0,
    },
    Foundation {
        name: "Foundation 2",
        pad_vertical: 2.28e9,
        pad_lateral: 1.75e8,
        pad_loss_factor: 0.5,
        ballast_vertical: 1.67e8,
        ballast_lateral: 8.30e7,
        ballast_loss_factor: 2.0,
    },
    Foundation {
        name: "Foundation 3",
        pad_vertical: 6.83e9,
        pad_lateral: 5.27e8,
        pad_loss_factor: 0.5,
        ballast_vertical: 1.67e8,
        ballast_lateral: 8.30e7,
        ballast_loss_factor: 2.0,
    },
];

/// Table 4.15 as printed: L_A,R, L_A,Sl, L_A,W, L_A,T [dB(A)] per case.
pub const THESIS_TABLE_4_15: [[f64; 4]; 5] = [
    [96.13, 98.21, 100.93, 103.65],
    [93.26, 97.05, 94.79, 100.09],
    [97.08, 92.05, 95.87, 100.24],
    [90.13, 95.72, 94.75, 98.89],
    [85.86, 98.57, 94.30, 100.11],
];

impl Foundation {
    fn apply(&self, vertical: &mut SupportConfig, lateral: &mut SupportConfig) {
        vertical.pad_stiffness = self.pad_vertical;
        vertical.pad_loss_factor = self.pad_loss_factor;
        vertical.ballast_stiffness = self.ballast_vertical;
        vertical.ballast_loss_factor = self.ballast_loss_factor;
        lateral.pad_stiffness = self.pad_lateral;
        lateral.pad_loss_factor = self.pad_loss_factor;
        lateral.ballast_stiffness = self.ballast_lateral;
        lateral.ballast_loss_factor = self.ballast_loss_factor;
    }
}

/// One case of the study: its label, wheel, rail profile and foundation.
pub struct Case {
    pub label: String,
    pub directory: String,
    pub genes: WheelGenes,
    pub rail: RailProfile,
    pub foundation: Foundation,
}

/// The five cases of Table 4.15: the reference wheel on UIC54 with the reference
/// foundation, then `best` on the modified profile with each foundation.
pub fn cases(best: WheelGenes) -> Vec<Case> {
    let mut cases = vec![Case {
        label: "reference".into(),
        directory: "reference".into(),
        genes: WheelGenes::REFERENCE,
        rail: RailProfile::uic54(),
        foundation: FOUNDATIONS[0],
    }];
    for (k, foundation) in FOUNDATIONS.iter().enumerate() {
        cases.push(Case {
            label: format!("modified profile + {}", foundation.name),
            directory: format!("modified_foundation_{k}"),
            genes: best,
            rail: RailProfile::uic54_modified(),
            foundation: *foundation,
        });
    }
    cases
}

/// The best design of the `track_section` run in `run_dir` as a case labelled `label`:
/// its wheel (genome or the config's `wheel_genome`), rail profile and foundation.
pub fn run_case(label: &str, run_dir: &Path, index: usize) -> Result<Case> {
    let config = RunConfig::load(&run_dir.join("run.toml"))
        .with_context(|| format!("{label}: the run config in {}", run_dir.display()))?;
    let Problem::TrackSection(problem) = &config.problem else {
        anyhow::bail!("{label}: {} is not a track_section run", run_dir.display());
    };
    let genome = crate::front_report::best_genome(run_dir)?;
    let genes = config.evaluation().genes;
    let wheel = problem.design_wheel(&genes, &genome).ok_or_else(|| {
        anyhow::anyhow!("{label}: the run's wheel is an outline; track-study takes wheel genes")
    })?;
    let design = problem.design_config(&genes, &genome);
    let (vertical, lateral) = (
        &design.track.foundation.vertical,
        &design.track.foundation.lateral,
    );
    // A case's foundation has one pad and one ballast loss factor for both directions.
    if vertical.pad_loss_factor != lateral.pad_loss_factor
        || vertical.ballast_loss_factor != lateral.ballast_loss_factor
    {
        anyhow::bail!(
            "{label}: the run's vertical and lateral loss factors differ (pad {} / {}, \
             ballast {} / {}); track-study cases take one per layer",
            vertical.pad_loss_factor,
            lateral.pad_loss_factor,
            vertical.ballast_loss_factor,
            lateral.ballast_loss_factor
        );
    }
    Ok(Case {
        label: label.to_string(),
        directory: format!("design_{index}"),
        genes: WheelGenes::from_genome(&wheel).map_err(|e| anyhow::anyhow!("{label}: {e}"))?,
        rail: design.track.rail_profile.clone(),
        foundation: Foundation {
            name: "",
            pad_vertical: vertical.pad_stiffness,
            pad_lateral: lateral.pad_stiffness,
            pad_loss_factor: vertical.pad_loss_factor,
            ballast_vertical: vertical.ballast_stiffness,
            ballast_lateral: lateral.ballast_stiffness,
            ballast_loss_factor: vertical.ballast_loss_factor,
        },
    })
}

/// The levels of one computed case.
pub struct CaseResult {
    pub label: String,
    pub noise: WheelNoise,
}

/// The analysis config of `case` from `base`: the deformable track, the case's rail
/// profile (no outline file) and foundation; everything else as in `base`.
pub fn case_config(base: &WheelProblemConfig, case: &Case) -> WheelProblemConfig {
    let mut config = base.clone();
    config.track.model = TrackModel::Deformable;
    config.track.rail_profile = case.rail.clone();
    config.track.rail_outline = None;
    let foundation = &mut config.track.foundation;
    case.foundation
        .apply(&mut foundation.vertical, &mut foundation.lateral);
    config
}

/// Runs the five cases and then `designs` (each with its own noise report in
/// `out/<case>/`) and writes
/// `table_4_15.csv`, `table_4_15.md` and the figures `rail_swl.svg`, `sleeper_swl.svg`,
/// `total_swl.svg` (Figs. 4.28a, 4.28b, 4.29) into `out`.
pub fn write_track_study(
    base: &WheelProblemConfig,
    best: WheelGenes,
    designs: Vec<Case>,
    out: &Path,
    progress: ProgressMode,
) -> Result<Vec<CaseResult>> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut cases = cases(best);
    cases.extend(designs);
    let mut steps = StepProgress::new(progress, "track study", cases.len());
    let mut results = Vec::new();
    for case in &cases {
        steps.step(&case.label);
        let config = case_config(base, case);
        let grid = config.grid();
        let analysis = WheelAnalysis::new(config)
            .map_err(|e| crate::config::ConfigError::Field(e.within(&case.label)))?;
        let section = analysis
            .section(&case.genes)
            .map_err(|e| anyhow::anyhow!("{}: {e}", case.label))?;
        let noise = write_noise_report(&section, &analysis, &grid, &out.join(&case.directory))
            .with_context(|| case.label.clone())?;
        results.push(CaseResult {
            label: case.label.clone(),
            noise,
        });
    }
    write_atomic(out, "table_4_15.csv", table_csv(&results).as_bytes())?;
    write_atomic(out, "table_4_15.md", table_markdown(&results).as_bytes())?;
    for (file, title, levels) in [
        (
            "rail_swl.svg",
            "Rail sound power per case (Fig. 4.28a)",
            (|n: &WheelNoise| n.rail_swl_a.clone()) as fn(&WheelNoise) -> Vec<f64>,
        ),
        (
            "sleeper_swl.svg",
            "Sleeper sound power per case (Fig. 4.28b)",
            |n: &WheelNoise| n.sleeper_swl_a.clone(),
        ),
        (
            "total_swl.svg",
            "Total sound power of wheel, rail and sleeper per case (Fig. 4.29)",
            total_bands,
        ),
    ] {
        let chart = LineChart {
            title: title.into(),
            x_label: "one-third-octave band centre [Hz]".into(),
            y_label: "SWL [dB(A) re 1 pW]".into(),
            log_x: true,
            scatter: false,
            series: results
                .iter()
                .map(|r| band_series(r.label.clone(), &r.noise.bands, &levels(&r.noise)))
                .collect::<Vec<Series>>(),
        };
        write_atomic(out, file, chart.to_svg().as_bytes())?;
    }
    Ok(results)
}

/// The energy sum of wheel, rail and sleeper per band [dB(A)].
fn total_bands(noise: &WheelNoise) -> Vec<f64> {
    (0..noise.bands.len())
        .map(|i| {
            10.0 * [noise.swl_a[i], noise.rail_swl_a[i], noise.sleeper_swl_a[i]]
                .iter()
                .map(|l| 10f64.powf(l / 10.0))
                .sum::<f64>()
                .log10()
        })
        .collect()
}

fn levels(noise: &WheelNoise) -> [f64; 4] {
    [noise.lar, noise.lasl, noise.law, noise.lat]
}

/// Per case: its label, our four levels, their differences from the first case, and the
/// thesis's four levels of the same case.
struct Row {
    label: String,
    ours: [f64; 4],
    differences: [f64; 4],
    thesis: [f64; 4],
}

fn rows(results: &[CaseResult]) -> Vec<Row> {
    let reference = results.first().map_or([f64::NAN; 4], |r| levels(&r.noise));
    results
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let ours = levels(&r.noise);
            Row {
                label: r.label.clone(),
                ours,
                differences: std::array::from_fn(|i| ours[i] - reference[i]),
                thesis: THESIS_TABLE_4_15.get(k).copied().unwrap_or([f64::NAN; 4]),
            }
        })
        .collect()
}

fn table_csv(results: &[CaseResult]) -> String {
    let mut csv = String::from(
        "case,lar_dba,d_lar,lasl_dba,d_lasl,law_dba,d_law,lat_dba,d_lat,thesis_lar,thesis_lasl,thesis_law,thesis_lat\n",
    );
    for row in rows(results) {
        let _ = write!(csv, "{}", row.label);
        for (v, d) in row.ours.iter().zip(&row.differences) {
            let _ = write!(csv, ",{v:?},{d:?}");
        }
        for v in row.thesis {
            let _ = write!(csv, ",{v:?}");
        }
        csv.push('\n');
    }
    csv
}

fn table_markdown(results: &[CaseResult]) -> String {
    let mut md = String::from(
        "| case | L_A,R | dL_A,R | L_A,Sl | dL_A,Sl | L_A,W | dL_A,W | L_A,T | dL_A,T | thesis L_A,T | thesis dL_A,T |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for row in rows(results) {
        let _ = write!(md, "| {} |", row.label);
        for (v, d) in row.ours.iter().zip(&row.differences) {
            let _ = write!(md, " {v:.2} | {d:+.2} |");
        }
        if row.thesis[3].is_finite() {
            let _ = writeln!(
                md,
                " {:.2} | {:+.2} |",
                row.thesis[3],
                row.thesis[3] - THESIS_TABLE_4_15[0][3]
            );
        } else {
            let _ = writeln!(md, " | |");
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cases_follow_table_4_14_with_table_4_2_assignment() {
        let base = WheelProblemConfig::default();
        let cases = cases(WheelGenes::REFERENCE);
        assert_eq!(cases.len(), 5);
        let reference = case_config(&base, &cases[0]);
        assert_eq!(reference.track.model, TrackModel::Deformable);
        // The reference foundation is Table 4.2's, vertical stiffer than lateral.
        assert_eq!(
            reference.track.foundation,
            quietwheel_core::track::TrackConfig::default().foundation
        );
        let stiff = case_config(&base, &cases[4]);
        assert_eq!(stiff.track.foundation.vertical.pad_stiffness, 6.83e9);
        assert_eq!(stiff.track.foundation.lateral.pad_stiffness, 5.27e8);
        assert_eq!(stiff.track.rail_profile, RailProfile::uic54_modified());
        for f in FOUNDATIONS {
            assert!(f.pad_vertical > f.pad_lateral && f.ballast_vertical > f.ballast_lateral);
            // The ballast keeps the reference's vertical/lateral ratio (4.5).
            assert!((f.ballast_vertical / f.ballast_lateral - 2.0).abs() < 0.02);
        }
    }
}

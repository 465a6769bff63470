//! The report of a multi-objective (NSGA-II) run: the first front against every feasible
//! design evaluated, with the reference wheel and other runs' best designs marked
//! (`front.svg`); the hypervolume of each generation's front (`convergence.svg`); and in
//! `summary.md` the front's extreme designs, its knee and the trade-off rates between
//! them.
//!
//! Knee (two objectives): the front design farthest from the straight line through the two
//! extremes, on the side of the ideal point, in objectives normalised by the front's
//! ranges (Das 1999; Branke et al. 2004). With more objectives: the design nearest the
//! ideal point in the same normalisation. Hypervolume: of the first two objectives, in
//! minimisation form, normalised by the range of all recorded fronts, up to (1.1, 1.1).

use crate::config::{RunConfig, Sense};
use crate::nsga2::hypervolume_2d;
use crate::plot::{LineChart, Series};
use crate::store::{BestDesign, BestReport, FRONT, FRONTS, write_atomic};
use anyhow::{Context, Result, bail};
use quietwheel_core::pipeline::wheel_section::WheelSectionEvaluator;
use quietwheel_core::wheel::WheelGenes;
use quietwheel_core::{Evaluator, Outcome, Problem};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Another run's best design to mark on the front: a label and its run directory.
#[derive(Clone, Debug)]
pub struct Mark {
    pub label: String,
    pub run_dir: PathBuf,
}

impl std::str::FromStr for Mark {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let (label, dir) = text
            .split_once('=')
            .ok_or_else(|| format!("{text:?}: expected LABEL=RUN_DIR"))?;
        if label.is_empty() || dir.is_empty() {
            return Err(format!("{text:?}: expected LABEL=RUN_DIR"));
        }
        Ok(Self {
            label: label.to_string(),
            run_dir: PathBuf::from(dir),
        })
    }
}

/// The best feasible design of a finished run (its `best.json`).
pub fn best_design(run_dir: &Path) -> Result<BestDesign> {
    let path = run_dir.join("best.json");
    let best: BestReport = serde_json::from_slice(
        &std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?,
    )
    .with_context(|| format!("{} is damaged", path.display()))?;
    best.best
        .with_context(|| format!("{}: that run has no feasible best design", path.display()))
}

/// The genome of a finished run's best feasible design.
pub fn best_genome(run_dir: &Path) -> Result<Vec<f64>> {
    Ok(best_design(run_dir)?.genome)
}

/// A CSV file as named columns of numbers (blank or non-numeric cells as NaN).
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
    text: Vec<Vec<String>>,
}

impl Table {
    fn read(path: &Path) -> Result<Self> {
        let mut reader = csv::Reader::from_path(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let header: Vec<String> = reader.headers()?.iter().map(str::to_string).collect();
        let (mut rows, mut text) = (Vec::new(), Vec::new());
        for record in reader.records() {
            let record = record?;
            rows.push(
                record
                    .iter()
                    .map(|c| c.parse().unwrap_or(f64::NAN))
                    .collect(),
            );
            text.push(record.iter().map(str::to_string).collect());
        }
        Ok(Self { header, rows, text })
    }

    fn column(&self, name: &str) -> Result<usize> {
        self.header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("no column {name:?}"))
    }
}

/// Writes front.svg and convergence.svg and appends the front's tables to `summary`.
pub fn write_front_report(
    run_dir: &Path,
    config: &RunConfig,
    out: &Path,
    marks: &[Mark],
    summary: &mut String,
) -> Result<()> {
    let objectives = &config.run.objectives;
    if objectives.len() < 2 {
        bail!("a multi-objective run needs two objectives");
    }
    let names: Vec<&str> = objectives.iter().map(|o| o.name.as_str()).collect();
    let signs: Vec<f64> = objectives
        .iter()
        .map(|o| match o.sense {
            Sense::Minimise => 1.0,
            Sense::Maximise => -1.0,
        })
        .collect();
    let front_path = run_dir.join(FRONT);
    if !front_path.exists() {
        let _ = writeln!(summary, "No generation has been scored yet: no front.\n");
        return Ok(());
    }
    let front = Table::read(&front_path)?;
    let columns: Vec<usize> = names
        .iter()
        .map(|n| front.column(n))
        .collect::<Result<_>>()?;
    let gene_names: Vec<String> = config.genes.iter().map(|g| g.name.clone()).collect();
    let gene_columns: Vec<usize> = gene_names
        .iter()
        .map(|n| front.column(n))
        .collect::<Result<_>>()?;
    let points: Vec<Vec<f64>> = front
        .rows
        .iter()
        .map(|r| columns.iter().map(|&c| r[c]).collect())
        .collect();

    // Every feasible design evaluated.
    let evaluations = Table::read(&run_dir.join("evaluations.csv"))?;
    let status = evaluations.column("status")?;
    let (ex, ey) = (evaluations.column(names[0])?, evaluations.column(names[1])?);
    let evaluated: Vec<(f64, f64)> = evaluations
        .rows
        .iter()
        .zip(&evaluations.text)
        .filter(|(_, t)| t[status] == "feasible")
        .map(|(r, _)| (r[ex], r[ey]))
        .collect();

    // Designs to mark: the reference wheel, other runs' bests.
    let mut marked: Vec<(String, Vec<f64>)> = Vec::new();
    if let Problem::WheelSection(problem) = &config.problem {
        let limits = quietwheel_core::EvaluationLimits {
            max_mesh_elements: config.dispatch.max_mesh_elements,
        };
        let evaluator = WheelSectionEvaluator::new(problem.as_ref().clone(), limits)
            .map_err(|e| e.within("problem.wheel_section"))?;
        if let Outcome::Feasible { objectives, .. } =
            evaluator.evaluate(&WheelGenes::REFERENCE.to_genome())
        {
            let all = config.evaluation().objective_names();
            let values: Vec<f64> = names
                .iter()
                .map(|n| objectives[all.iter().position(|a| a == n).expect("named")])
                .collect();
            marked.push(("reference wheel".into(), values));
        }
    }
    for mark in marks {
        let path = mark.run_dir.join("best.json");
        let best = best_design(&mark.run_dir)?;
        let values: Vec<f64> = names
            .iter()
            .map(|n| {
                best.objectives
                    .iter()
                    .find(|(name, _)| name == n)
                    .map(|(_, v)| *v)
                    .with_context(|| format!("{}: no objective {n:?}", path.display()))
            })
            .collect::<Result<_>>()?;
        marked.push((mark.label.clone(), values));
    }

    let mut series = vec![
        Series {
            name: format!("evaluated ({})", evaluated.len()),
            points: evaluated,
        },
        Series {
            name: format!("first front ({})", points.len()),
            points: points.iter().map(|p| (p[0], p[1])).collect(),
        },
    ];
    for (label, values) in &marked {
        series.push(Series {
            name: label.clone(),
            points: vec![(values[0], values[1])],
        });
    }
    let chart = LineChart {
        title: format!(
            "First front: {} against {}",
            crate::units::short_label(names[1]),
            crate::units::short_label(names[0])
        ),
        x_label: crate::units::short_label(names[0]),
        y_label: crate::units::short_label(names[1]),
        log_x: false,
        scatter: true,
        series,
    };
    write_atomic(out, "front.svg", chart.to_svg().as_bytes())?;

    // Hypervolume of each generation's front.
    let fronts = Table::read(&run_dir.join(FRONTS))?;
    let generation = fronts.column("generation")?;
    let (fx, fy) = (fronts.column(names[0])?, fronts.column(names[1])?);
    let minimised: Vec<(u32, [f64; 2])> = fronts
        .rows
        .iter()
        .map(|r| (r[generation] as u32, [signs[0] * r[fx], signs[1] * r[fy]]))
        .collect();
    let bounds = |k: usize| {
        minimised
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, p)| {
                (lo.min(p[k]), hi.max(p[k]))
            })
    };
    let (b0, b1) = (bounds(0), bounds(1));
    let scale = |v: f64, (lo, hi): (f64, f64)| (v - lo) / (hi - lo).max(f64::MIN_POSITIVE);
    let mut by_generation: BTreeMap<u32, Vec<[f64; 2]>> = BTreeMap::new();
    for (g, p) in &minimised {
        by_generation
            .entry(*g)
            .or_default()
            .push([scale(p[0], b0), scale(p[1], b1)]);
    }
    let volumes: Vec<(f64, f64)> = by_generation
        .iter()
        .map(|(g, p)| (f64::from(*g), hypervolume_2d(p, [1.1, 1.1])))
        .collect();
    let chart = LineChart {
        title: format!(
            "Hypervolume of the first front ({} x {}, normalised)",
            names[0], names[1]
        ),
        x_label: "generation".into(),
        y_label: "hypervolume up to (1.1, 1.1)".into(),
        log_x: false,
        scatter: false,
        series: vec![Series {
            name: "first front".into(),
            points: volumes.clone(),
        }],
    };
    write_atomic(out, "convergence.svg", chart.to_svg().as_bytes())?;

    // Extremes, knee, trade-off rates.
    let _ = writeln!(
        summary,
        "NSGA-II over {} generations; first front of {} feasible designs (front.csv; every \
         generation's in fronts.csv); hypervolume of the last front {:.4} (normalised, up to \
         (1.1, 1.1); convergence.svg).\n",
        volumes.len(),
        points.len(),
        volumes.last().map_or(f64::NAN, |v| v.1)
    );
    let picks = extremes_and_knee(&points, &names, &signs);
    let mut header = vec!["design".to_string()];
    header.extend(names.iter().map(|n| crate::units::short_label(n)));
    header.extend(gene_names.iter().cloned());
    let _ = writeln!(summary, "| {} |", header.join(" | "));
    let _ = writeln!(summary, "|{}", "---|".repeat(header.len()));
    for (label, i) in &picks {
        let mut row = vec![label.clone()];
        row.extend(points[*i].iter().map(|v| format!("{v:.4}")));
        row.extend(
            gene_columns
                .iter()
                .map(|&c| format!("{:.5}", front.rows[*i][c])),
        );
        let _ = writeln!(summary, "| {} |", row.join(" | "));
    }
    for (label, values) in &marked {
        let mut row = vec![label.clone()];
        row.extend(values.iter().map(|v| format!("{v:.4}")));
        row.extend(gene_names.iter().map(|_| String::new()));
        let _ = writeln!(summary, "| {} |", row.join(" | "));
    }
    let _ = writeln!(summary);
    // Trade-off: change of the second objective per unit of the first between neighbours
    // of the table (the front sorted by the first objective).
    let mut sorted: Vec<usize> = picks.iter().map(|(_, i)| *i).collect();
    sorted.sort_by(|&a, &b| points[a][0].total_cmp(&points[b][0]));
    sorted.dedup();
    for pair in sorted.windows(2) {
        let (a, b) = (&points[pair[0]], &points[pair[1]]);
        let _ = writeln!(
            summary,
            "From {} = {:.3} to {:.3}: {} changes by {:.3} per unit of {} ({:+.3} in all).",
            names[0],
            a[0],
            b[0],
            names[1],
            (b[1] - a[1]) / (b[0] - a[0]),
            names[0],
            b[1] - a[1]
        );
    }
    let _ = writeln!(summary);
    Ok(())
}

/// Indices into `points` (values of the objectives `names`, `signs` +1 minimised, -1
/// maximised) of the best design of each objective and of the knee, labelled.
pub fn extremes_and_knee(
    points: &[Vec<f64>],
    names: &[&str],
    signs: &[f64],
) -> Vec<(String, usize)> {
    if points.is_empty() {
        return Vec::new();
    }
    let m = signs.len();
    let minimised: Vec<Vec<f64>> = points
        .iter()
        .map(|p| p.iter().zip(signs).map(|(v, s)| v * s).collect())
        .collect();
    let mut picks = Vec::new();
    let mut best = vec![0; m];
    for (k, b) in best.iter_mut().enumerate() {
        *b = (0..points.len())
            .min_by(|&a, &c| minimised[a][k].total_cmp(&minimised[c][k]).then(a.cmp(&c)))
            .expect("non-empty");
        let extreme = if signs[k] > 0.0 { "lowest" } else { "highest" };
        picks.push((format!("{extreme} {}", names[k]), *b));
    }
    let (lo, hi): (Vec<f64>, Vec<f64>) = (0..m)
        .map(|k| {
            minimised
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                    (l.min(p[k]), h.max(p[k]))
                })
        })
        .unzip();
    let normalised: Vec<Vec<f64>> = minimised
        .iter()
        .map(|p| {
            (0..m)
                .map(|k| (p[k] - lo[k]) / (hi[k] - lo[k]).max(f64::MIN_POSITIVE))
                .collect()
        })
        .collect();
    let knee = if m == 2 {
        // Distance from the line through the extremes towards the ideal point: the
        // extremes lie at (0, 1) and (1, 0), the ideal point on the positive side.
        let (a, b) = (&normalised[best[0]], &normalised[best[1]]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let length = dx.hypot(dy);
        (length > 0.0)
            .then(|| {
                (0..points.len())
                    .map(|i| {
                        let p = &normalised[i];
                        ((p[0] - a[0]) * dy - (p[1] - a[1]) * dx) / length
                    })
                    .enumerate()
                    .filter(|(_, d)| *d > 0.0)
                    .max_by(|x, y| x.1.total_cmp(&y.1).then(y.0.cmp(&x.0)))
                    .map(|(i, _)| i)
            })
            .flatten()
    } else {
        (0..points.len()).min_by(|&a, &c| {
            let norm = |i: usize| normalised[i].iter().map(|v| v * v).sum::<f64>();
            norm(a).total_cmp(&norm(c)).then(a.cmp(&c))
        })
    };
    if let Some(k) = knee {
        picks.push(("knee".into(), k));
    }
    picks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knee_of_a_convex_front() {
        // f2 = 1/f1 over [0.2, 5]: the knee (farthest below the chord) is near f1 = 1 in
        // normalised terms, where the slope is that of the chord.
        let points: Vec<Vec<f64>> = (0..=48)
            .map(|k| {
                let f1 = 0.2 + 0.1 * k as f64;
                vec![f1, 1.0 / f1]
            })
            .collect();
        let picks = extremes_and_knee(&points, &["f1", "f2"], &[1.0, 1.0]);
        assert_eq!(picks[0].0, "lowest f1");
        assert_eq!(picks[0].1, 0);
        assert_eq!(picks[1].1, 48);
        // Both objectives span 4.8: the curve's normalised slope -1/f1^2 equals the
        // chord's, -1, at f1 = 1.
        let knee = points[picks[2].1][0];
        assert!((knee - 1.0).abs() < 0.051, "{knee}");
        // Maximising the second objective of the negated front picks the same designs.
        let flipped: Vec<Vec<f64>> = points.iter().map(|p| vec![p[0], -p[1]]).collect();
        let flipped_picks = extremes_and_knee(&flipped, &["f1", "f2"], &[1.0, -1.0]);
        assert_eq!(flipped_picks[1].0, "highest f2");
        let indices = |p: &[(String, usize)]| p.iter().map(|x| x.1).collect::<Vec<_>>();
        assert_eq!(indices(&flipped_picks), indices(&picks));
    }

    #[test]
    fn marks_parse() {
        let mark: Mark = "LAW-min=runs/law".parse().unwrap();
        assert_eq!(mark.label, "LAW-min");
        assert_eq!(mark.run_dir, PathBuf::from("runs/law"));
        assert!("no-equals".parse::<Mark>().is_err());
        assert!("=dir".parse::<Mark>().is_err());
    }
}

//! Response surfaces (thesis 4.4.3, Fig. 4.24-4.25, Table 4.13): for pairs of genes, a
//! square grid over their bounds with the other genes fixed at a centre design (for the
//! thesis, the LAW-min best design), evaluated through the same workers as an
//! optimisation: all grids form the initial population of one run with
//! `ga.max_generations = 0`, so dispatch, de-duplication, the run store and resume work
//! unchanged. Afterwards each grid is written as a CSV table and an SVG map with its
//! minimum marked.

use crate::config::{ConfigError, RunConfig};
use crate::store::write_atomic;
use anyhow::{Context, Result, bail};
use quietwheel_core::FieldError;
use std::collections::HashMap;
use std::fmt::Write;
use std::path::Path;

/// One response surface: genes `a` and `b` (indices into the genome).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    pub a: usize,
    pub b: usize,
}

/// Every pair of genes, in order (six for four genes).
pub fn all_pairs(genes: usize) -> Vec<Pair> {
    let mut pairs = Vec::new();
    for a in 0..genes {
        for b in a + 1..genes {
            pairs.push(Pair { a, b });
        }
    }
    pairs
}

/// Parses `x1:x3,x2:x4` against the gene names.
pub fn parse_pairs(text: &str, names: &[String]) -> Result<Vec<Pair>, ConfigError> {
    let bad = |message: String| ConfigError::Field(FieldError::new("--pairs", message));
    let index = |name: &str| {
        names.iter().position(|n| n == name).ok_or_else(|| {
            bad(format!(
                "unknown gene {name:?}; genes: {}",
                names.join(", ")
            ))
        })
    };
    text.split(',')
        .map(|pair| {
            let (a, b) = pair
                .split_once(':')
                .ok_or_else(|| bad(format!("{pair:?}: expected gene:gene")))?;
            let (a, b) = (index(a.trim())?, index(b.trim())?);
            if a == b {
                return Err(bad(format!("{pair:?}: two different genes are needed")));
            }
            Ok(Pair { a, b })
        })
        .collect()
}

/// The grid values of gene `i`: `points` values from its lower to its upper bound.
fn axis(config: &RunConfig, gene: usize, points: usize) -> Vec<f64> {
    let spec = &config.genes[gene];
    (0..points)
        .map(|k| spec.lower + (spec.upper - spec.lower) * k as f64 / (points - 1) as f64)
        .collect()
}

/// The run config of the sweep and its population (grid after grid, row-major in b).
pub fn sweep_config(
    base: &RunConfig,
    centre: &[f64],
    pairs: &[Pair],
    points: usize,
    population_file: &Path,
) -> Result<(RunConfig, Vec<Vec<f64>>), ConfigError> {
    let bad = |field: &str, message: String| ConfigError::Field(FieldError::new(field, message));
    if !(2..=200).contains(&points) {
        return Err(bad(
            "--points",
            format!("must be in [2, 200], got {points}"),
        ));
    }
    if centre.len() != base.genes.len() {
        return Err(bad(
            "--centre",
            format!("{} values for {} genes", centre.len(), base.genes.len()),
        ));
    }
    for (value, gene) in centre.iter().zip(&base.genes) {
        if !(value.is_finite() && *value >= gene.lower && *value <= gene.upper) {
            return Err(bad(
                "--centre",
                format!(
                    "{} = {value} is outside [{}, {}]",
                    gene.name, gene.lower, gene.upper
                ),
            ));
        }
    }
    let mut population = Vec::with_capacity(pairs.len() * points * points);
    for pair in pairs {
        let (xa, xb) = (axis(base, pair.a, points), axis(base, pair.b, points));
        for &va in &xa {
            for &vb in &xb {
                let mut genome = centre.to_vec();
                genome[pair.a] = va;
                genome[pair.b] = vb;
                population.push(genome);
            }
        }
    }
    let mut config = base.clone();
    config.run.name = format!("{}-surfaces", base.run.name);
    config.ga.population = population.len().max(2);
    config.ga.max_generations = 0;
    config.ga.elite_count = None;
    config.ga.initial_population = Some(population_file.to_path_buf());
    Ok((config, population))
}

/// Writes the population as the initial-population CSV of the sweep.
pub fn write_population(path: &Path, config: &RunConfig, population: &[Vec<f64>]) -> Result<()> {
    let text = population_text(config, population);
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .context("population file name")?;
    write_atomic(dir, name, text.as_bytes())
}

/// The initial-population CSV of a sweep: a header of gene names, one genome per row.
pub fn population_text(config: &RunConfig, population: &[Vec<f64>]) -> String {
    let mut text: String = config
        .genes
        .iter()
        .map(|g| g.name.clone())
        .collect::<Vec<_>>()
        .join(",");
    text.push('\n');
    for genome in population {
        let row: Vec<String> = genome.iter().map(|v| format!("{v:?}")).collect();
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}

/// The minimum of one surface.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceMinimum {
    pub pair: Pair,
    pub genome: Vec<f64>,
    pub objective: f64,
    pub infeasible: usize,
}

/// Reads the sweep's evaluations and writes, for each pair, `surface_<a>_<b>.csv` and
/// `.svg` into `out`, and `surfaces.csv` with the minima.
pub fn write_surfaces(
    run_dir: &Path,
    config: &RunConfig,
    centre: &[f64],
    pairs: &[Pair],
    points: usize,
    out: &Path,
) -> Result<Vec<SurfaceMinimum>> {
    let mut reader = csv::Reader::from_path(run_dir.join("evaluations.csv"))
        .with_context(|| format!("cannot read {}", run_dir.join("evaluations.csv").display()))?;
    let headers = reader.headers()?.clone();
    let column = |name: &str| headers.iter().position(|h| h == name);
    let objective = column(&config.run.objective).context("objective column")?;
    let status = column("status").context("status column")?;
    let genes: Vec<usize> = config
        .genes
        .iter()
        .map(|g| column(&g.name).context("gene column"))
        .collect::<Result<_>>()?;
    // Designs are keyed by their active genes (the store leaves inactive ones blank).
    let schema = quietwheel_core::GenomeSchema {
        genes: config.genes.clone(),
    };
    let bits = |genes: Vec<Option<f64>>| -> Vec<Option<u64>> {
        genes.into_iter().map(|v| v.map(f64::to_bits)).collect()
    };
    let key = |genome: &[f64]| bits(schema.canonical(genome));
    let mut results: HashMap<Vec<Option<u64>>, Option<f64>> = HashMap::new();
    for record in reader.records() {
        let record = record?;
        let genome: Vec<Option<f64>> = genes
            .iter()
            .map(|&i| match &record[i] {
                "" => Ok(None),
                cell => cell.parse::<f64>().map(Some),
            })
            .collect::<Result<_, _>>()?;
        let value = if &record[status] == "feasible" {
            Some(record[objective].parse::<f64>()?)
        } else {
            None
        };
        results.insert(bits(genome), value);
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let names: Vec<&str> = config.genes.iter().map(|g| g.name.as_str()).collect();
    let mut minima = Vec::new();
    let mut summary = format!("gene_a,gene_b,{},infeasible", config.run.objective);
    for name in &names {
        let _ = write!(summary, ",{name}");
    }
    summary.push('\n');
    for pair in pairs {
        let (xa, xb) = (axis(config, pair.a, points), axis(config, pair.b, points));
        let mut grid = vec![vec![None; points]; points];
        let mut csv = format!(
            "{},{},{}\n",
            names[pair.a], names[pair.b], config.run.objective
        );
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut infeasible = 0;
        for (i, &va) in xa.iter().enumerate() {
            for (j, &vb) in xb.iter().enumerate() {
                let mut genome = centre.to_vec();
                genome[pair.a] = va;
                genome[pair.b] = vb;
                let Some(value) = results.get(&key(&genome)) else {
                    bail!("the sweep has no result for {genome:?}: is the run finished?");
                };
                grid[i][j] = *value;
                match value {
                    Some(v) => {
                        let _ = writeln!(csv, "{va:?},{vb:?},{v:?}");
                        if best.as_ref().is_none_or(|(b, _)| v < b) {
                            best = Some((*v, genome.clone()));
                        }
                    }
                    None => {
                        infeasible += 1;
                        let _ = writeln!(csv, "{va:?},{vb:?},");
                    }
                }
            }
        }
        let stem = format!("surface_{}_{}", names[pair.a], names[pair.b]);
        write_atomic(out, &format!("{stem}.csv"), csv.as_bytes())?;
        let (objective, genome) = best.unwrap_or((f64::NAN, centre.to_vec()));
        write_atomic(
            out,
            &format!("{stem}.svg"),
            heat_map(
                &xa,
                &xb,
                &grid,
                names[pair.a],
                names[pair.b],
                &config.run.objective,
                &genome,
                pair,
            )
            .as_bytes(),
        )?;
        let _ = write!(
            summary,
            "{},{},{objective:?},{infeasible}",
            names[pair.a], names[pair.b]
        );
        for v in &genome {
            let _ = write!(summary, ",{v:?}");
        }
        summary.push('\n');
        minima.push(SurfaceMinimum {
            pair: *pair,
            genome,
            objective,
            infeasible,
        });
    }
    write_atomic(out, "surfaces.csv", summary.as_bytes())?;
    Ok(minima)
}

/// A heat map of one grid (infeasible cells hatched grey), the minimum marked "M".
#[allow(clippy::too_many_arguments)]
fn heat_map(
    xa: &[f64],
    xb: &[f64],
    grid: &[Vec<Option<f64>>],
    name_a: &str,
    name_b: &str,
    objective: &str,
    minimum: &[f64],
    pair: &Pair,
) -> String {
    let values: Vec<f64> = grid.iter().flatten().flatten().copied().collect();
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let span = if hi > lo { hi - lo } else { 1.0 };
    let (left, top, size) = (70.0, 40.0, 440.0);
    let (na, nb) = (xa.len(), xb.len());
    let (cw, ch) = (size / na as f64, size / nb as f64);
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="700" height="540" viewBox="0 0 700 540" font-family="sans-serif" font-size="12"><rect width="100%" height="100%" fill="white"/>"#
    );
    let _ = writeln!(
        svg,
        r#"<text x="{left}" y="24" font-size="15">Response surface of {objective}: {name_a} and {name_b}</text>"#
    );
    for (i, row) in grid.iter().enumerate() {
        for (j, cell) in row.iter().enumerate() {
            let fill = match cell {
                Some(v) => {
                    let t = (v - lo) / span;
                    let r = (40.0 + 215.0 * t) as u8;
                    let b = (255.0 - 215.0 * t) as u8;
                    format!(
                        "rgb({r},{},{b})",
                        (80.0 + 80.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8
                    )
                }
                None => "rgb(200,200,200)".into(),
            };
            let _ = writeln!(
                svg,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{fill}"/>"#,
                left + i as f64 * cw,
                top + size - (j + 1) as f64 * ch,
                cw + 0.3,
                ch + 0.3
            );
        }
    }
    let (ma, mb) = (minimum[pair.a], minimum[pair.b]);
    let fx = |v: f64| left + (v - xa[0]) / (xa[na - 1] - xa[0]) * (size - cw) + 0.5 * cw;
    let fy = |v: f64| top + size - (v - xb[0]) / (xb[nb - 1] - xb[0]) * (size - ch) - 0.5 * ch;
    let _ = writeln!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-size="16" font-weight="bold" text-anchor="middle" dominant-baseline="middle">M</text>"#,
        fx(ma),
        fy(mb)
    );
    let _ = writeln!(
        svg,
        r#"<text x="{:.0}" y="{:.0}" text-anchor="middle">{name_a}: {:.4} to {:.4}</text><text x="20" y="{:.0}" transform="rotate(-90 20 {:.0})" text-anchor="middle">{name_b}: {:.4} to {:.4}</text>"#,
        left + 0.5 * size,
        top + size + 30.0,
        xa[0],
        xa[na - 1],
        top + 0.5 * size,
        top + 0.5 * size,
        xb[0],
        xb[nb - 1]
    );
    let _ = writeln!(
        svg,
        r#"<text x="540" y="80">blue: {lo:.3}</text><text x="540" y="100">red: {hi:.3}</text><text x="540" y="120">grey: infeasible</text><text x="540" y="140">M: minimum</text>"#
    );
    svg.push_str("</svg>\n");
    svg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_and_grids() {
        assert_eq!(all_pairs(4).len(), 6);
        let names: Vec<String> = ["x1", "x2", "x3", "x4"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let pairs = parse_pairs("x1:x3, x2:x4", &names).unwrap();
        assert_eq!(pairs, vec![Pair { a: 0, b: 2 }, Pair { a: 1, b: 3 }]);
        assert!(parse_pairs("x1:x1", &names).is_err());
        assert!(parse_pairs("x1:y", &names).is_err());
        let base = RunConfig::embedded_default();
        let centre = [0.45, 0.0427, 0.0681, 0.03];
        let (config, population) =
            sweep_config(&base, &centre, &pairs, 26, Path::new("grid.csv")).unwrap();
        assert_eq!(population.len(), 2 * 26 * 26);
        assert_eq!(config.ga.population, population.len());
        assert_eq!(config.ga.max_generations, 0);
        config.validate().unwrap();
        // The grids span the bounds and keep the other genes at the centre.
        assert_eq!(population[0], vec![0.40, 0.0427, -0.1, 0.03]);
        assert_eq!(population[26 * 26 - 1], vec![0.50, 0.0427, 0.1, 0.03]);
        assert!(sweep_config(&base, &[0.45, 0.0427, 0.0681], &pairs, 26, Path::new("g")).is_err());
        assert!(
            sweep_config(
                &base,
                &[0.9, 0.0427, 0.0681, 0.03],
                &pairs,
                26,
                Path::new("g")
            )
            .is_err()
        );
        assert!(sweep_config(&base, &centre, &pairs, 1, Path::new("g")).is_err());
    }
}

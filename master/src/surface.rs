//! Response surfaces (thesis 4.4.3, Fig. 4.24-4.25, Table 4.13): for pairs of genes, a
//! square grid over their bounds with the other genes fixed at a centre design (for the
//! thesis, the LAW-min best design), evaluated through the same workers as an
//! optimisation: all grids form the initial population of one run with
//! `ga.max_generations = 0`, so dispatch, de-duplication, the run store and resume work
//! unchanged. Afterwards each grid is written as a CSV table and a filled contour map
//! (SVG) with its minimum and the centre design marked.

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
/// `.svg` (with `marks` shown) into `out`, and `surfaces.csv` with the minima.
pub fn write_surfaces(
    run_dir: &Path,
    config: &RunConfig,
    centre: &[f64],
    pairs: &[Pair],
    points: usize,
    marks: &[SurfaceMark],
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
        write_atomic(
            out,
            &format!("{stem}.svg"),
            contour_map(
                config,
                &xa,
                &xb,
                &grid,
                best.as_ref().map(|(v, g)| (*v, &g[..])),
                marks,
                pair,
            )
            .as_bytes(),
        )?;
        let (objective, genome) = best.unwrap_or((f64::NAN, centre.to_vec()));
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
    write_atomic(out, MARKS, marks_text(marks).as_bytes())?;
    Ok(minima)
}

/// The designs marked on the surfaces, beside them, so the maps can be drawn again.
const MARKS: &str = "marks.csv";

fn marks_text(marks: &[SurfaceMark]) -> String {
    let mut text = String::from("label,genome\n");
    for mark in marks {
        let genome: Vec<String> = mark.genome.iter().map(|v| format!("{v:?}")).collect();
        let _ = writeln!(
            text,
            "{},{}",
            mark.label.replace(',', ";"),
            genome.join(" ")
        );
    }
    text
}

fn read_marks(text: &str, genes: usize) -> Vec<SurfaceMark> {
    text.lines()
        .skip(1)
        .filter_map(|line| {
            let (label, genome) = line.split_once(',')?;
            let genome: Vec<f64> = genome
                .split_whitespace()
                .map(str::parse)
                .collect::<Result<_, _>>()
                .ok()?;
            (genome.len() == genes).then(|| SurfaceMark {
                label: label.to_string(),
                genome,
            })
        })
        .collect()
}

/// Draws the maps of a finished sweep again from its `surfaces/surface_<a>_<b>.csv`
/// tables (the `report` command): the grid minimum and the marks written with them (none
/// for sweeps written before the marks were kept). Returns how many maps were drawn.
pub fn redraw_surfaces(run_dir: &Path, config: &RunConfig) -> Result<usize> {
    let out = run_dir.join("surfaces");
    let names: Vec<&str> = config.genes.iter().map(|g| g.name.as_str()).collect();
    let marks = std::fs::read_to_string(out.join(MARKS))
        .map(|text| read_marks(&text, names.len()))
        .unwrap_or_default();
    let mut drawn = 0;
    for a in 0..names.len() {
        for b in 0..names.len() {
            let stem = format!("surface_{}_{}", names[a], names[b]);
            let path = out.join(format!("{stem}.csv"));
            if a == b || !path.is_file() {
                continue;
            }
            let mut reader = csv::Reader::from_path(&path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            let mut rows: Vec<(f64, f64, Option<f64>)> = Vec::new();
            for record in reader.records() {
                let record = record?;
                let number = |k: usize| -> Result<f64> {
                    record
                        .get(k)
                        .context("a short row")?
                        .parse::<f64>()
                        .with_context(|| format!("{}: not a number", path.display()))
                };
                let value = record.get(2).and_then(|v| v.parse::<f64>().ok());
                rows.push((number(0)?, number(1)?, value));
            }
            let values = |column: fn(&(f64, f64, Option<f64>)) -> f64| {
                let mut v: Vec<f64> = rows.iter().map(column).collect();
                v.sort_by(f64::total_cmp);
                v.dedup();
                v
            };
            let (xa, xb) = (values(|r| r.0), values(|r| r.1));
            let mut grid = vec![vec![None; xb.len()]; xa.len()];
            let mut best: Option<(f64, Vec<f64>)> = None;
            let base = marks
                .first()
                .map_or_else(|| vec![f64::NAN; names.len()], |m| m.genome.clone());
            for &(va, vb, value) in &rows {
                let i = xa.partition_point(|x| *x < va);
                let j = xb.partition_point(|x| *x < vb);
                grid[i][j] = value;
                if let Some(v) = value
                    && best.as_ref().is_none_or(|(b, _)| v < *b)
                {
                    let mut genome = base.clone();
                    genome[a] = va;
                    genome[b] = vb;
                    best = Some((v, genome));
                }
            }
            let svg = contour_map(
                config,
                &xa,
                &xb,
                &grid,
                best.as_ref().map(|(v, g)| (*v, &g[..])),
                &marks,
                &Pair { a, b },
            );
            write_atomic(&out, &format!("{stem}.svg"), svg.as_bytes())?;
            drawn += 1;
        }
    }
    Ok(drawn)
}

/// A design marked on every surface (projected onto each pair's genes).
#[derive(Clone, Debug)]
pub struct SurfaceMark {
    pub label: String,
    pub genome: Vec<f64>,
}

/// The filled contour map of one grid: contour lines, colour bar, infeasible designs
/// grey and hatched, the grid minimum and the `marks` shown.
#[allow(clippy::too_many_arguments)]
fn contour_map(
    config: &RunConfig,
    xa: &[f64],
    xb: &[f64],
    grid: &[Vec<Option<f64>>],
    minimum: Option<(f64, &[f64])>,
    marks: &[SurfaceMark],
    pair: &Pair,
) -> String {
    use crate::plot::contour::{ContourMap, Mark};
    use plotters::style::RGBColor;
    let problem = config.evaluation().problem;
    let (name_a, name_b) = (&config.genes[pair.a].name, &config.genes[pair.b].name);
    let objective = &config.run.objective;
    let mut shown = Vec::new();
    if let Some((value, genome)) = minimum {
        shown.push(Mark {
            label: format!(
                "grid minimum {value:.2} at ({:.4}, {:.4})",
                genome[pair.a], genome[pair.b]
            ),
            at: (genome[pair.a], genome[pair.b]),
            colour: RGBColor(214, 39, 40),
        });
    }
    for (k, mark) in marks.iter().enumerate() {
        shown.push(Mark {
            label: format!(
                "{} ({:.4}, {:.4})",
                mark.label, mark.genome[pair.a], mark.genome[pair.b]
            ),
            at: (mark.genome[pair.a], mark.genome[pair.b]),
            colour: [
                RGBColor(0, 0, 0),
                RGBColor(255, 127, 14),
                RGBColor(227, 119, 194),
            ][k % 3],
        });
    }
    ContourMap {
        title: format!(
            "{}: response surface over {name_a} and {name_b}",
            crate::units::short_label(objective)
        ),
        x_label: crate::units::gene(&problem, name_a).axis(name_a),
        y_label: crate::units::gene(&problem, name_b).axis(name_b),
        value_label: crate::units::short_label(objective),
        xs: xa.to_vec(),
        ys: xb.to_vec(),
        values: grid.to_vec(),
        marks: shown,
    }
    .to_svg()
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

    #[test]
    fn marks_are_kept_beside_the_surfaces() {
        let marks = vec![SurfaceMark {
            label: "centre: best of runs/a,b".into(),
            genome: vec![0.45, 0.0427, 0.0681, 0.03],
        }];
        let back = read_marks(&marks_text(&marks), 4);
        assert_eq!(back.len(), 1);
        assert_eq!(back[0].genome, marks[0].genome);
        assert_eq!(back[0].label, "centre: best of runs/a;b");
        assert!(read_marks(&marks_text(&marks), 3).is_empty());
    }
}

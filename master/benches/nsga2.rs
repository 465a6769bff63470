//! Benchmark of NSGA-II's selection at the population sizes of large studies: the
//! non-dominated sort, crowding distances and survival of 2N merged designs, and breeding
//! N offspring, for N = 100 and 1000 with two and three objectives (points uniform in the
//! unit cube, 10 % infeasible). Run with `cargo bench -p quietwheel-master --bench nsga2`.

use quietwheel_core::{GeneSpec, GenomeSchema};
use quietwheel_master::ga::random_genome;
use quietwheel_master::nsga2::{Nsga2Settings, Standing, distinct_survivors, offspring};
use quietwheel_master::rng::generation_rng;
use std::time::Instant;

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() {
    let schema = GenomeSchema::new(
        (0..4)
            .map(|i| GeneSpec::continuous(&format!("x{i}"), 0.0, 1.0))
            .collect(),
    )
    .expect("genes");
    for population in [100, 1000] {
        for objectives in [2, 3] {
            let mut rng = generation_rng(1, 0);
            let merged: Vec<Vec<f64>> = (0..2 * population)
                .map(|_| random_genome(&schema, &mut rng))
                .collect();
            let standings: Vec<Standing> = merged
                .iter()
                .map(|g| {
                    if g[3] < 0.1 {
                        Standing::Infeasible(g[3])
                    } else {
                        Standing::Feasible(g[..objectives].to_vec())
                    }
                })
                .collect();
            let keys: Vec<Vec<u64>> = merged
                .iter()
                .map(|g| g.iter().map(|x| x.to_bits()).collect())
                .collect();
            let settings = Nsga2Settings::with_population(population);
            let (mut selection, mut breeding) = (Vec::new(), Vec::new());
            for run in 0..7 {
                let start = Instant::now();
                let (kept, ranking) = distinct_survivors(&standings, &keys, population);
                selection.push(start.elapsed().as_secs_f64() * 1e3);
                let parents: Vec<Vec<f64>> = kept.iter().map(|&i| merged[i].clone()).collect();
                let mut rng = generation_rng(1, run + 1);
                let start = Instant::now();
                let children =
                    offspring(&schema, &settings, &parents, &ranking, population, &mut rng);
                breeding.push(start.elapsed().as_secs_f64() * 1e3);
                assert_eq!(children.len(), population);
            }
            println!(
                "population {population}, {objectives} objectives: survival of {} designs (sort, crowding) {:.2} ms, {population} offspring {:.3} ms (median of 7)",
                2 * population,
                median(selection),
                median(breeding)
            );
        }
    }
}

//! The genetic algorithm (thesis 3.2.2 and 3.3; MATLAB `ga` semantics), as pure functions
//! of a population, its scores and a random stream.
//!
//! One generation, as MATLAB's `ga` builds it:
//! * rank fitness scaling: the i-th best feasible individual gets expectation
//!   proportional to 1/sqrt(i), scaled so expectations sum to the number of parents;
//! * stochastic uniform selection of `2 n_crossover + n_mutation` parents (one random
//!   start, equal steps along the cumulative expectation), then shuffled;
//! * `elite_count` best individuals pass unchanged (default ceil(0.05 N));
//! * `n_crossover = round(crossover_fraction (N - elite))` children by scattered crossover
//!   (each gene from either parent with probability 1/2);
//! * the rest by Gaussian mutation, standard deviation
//!   `scale (1 - shrink k / max_generations) (upper - lower)` at generation k.
//!
//! Death penalty: an infeasible individual (score `None`) has zero expectation, so it is
//! never a parent, and it is never an elite. When fewer feasible individuals exist than
//! elites, only the feasible ones are elites. A generation with no feasible individual at
//! all cannot breed: the next population is drawn uniformly in the bounds again
//! ([`Breeding::restarted`]), and the caller logs it.
//!
//! Bounds: a mutated gene outside [lower, upper] is folded back by reflection at the bounds
//! (repeatedly, as a triangle wave, so any step lands inside); integer genes are then
//! rounded to the nearest whole number, which stays within their whole-number bounds.
//! Crossover takes whole genes, so it keeps bounds and integrality. Genes inactive in a
//! genome (a layer count too small) are still carried and bred, so a later change of the
//! count gene revives them.

use crate::rng::GaRng;
use quietwheel_core::GenomeSchema;

/// Settings of the genetic algorithm (MATLAB `optimoptions('ga', ...)` names in brackets).
#[derive(Clone, Debug, PartialEq)]
pub struct GaSettings {
    /// [PopulationSize]
    pub population: usize,
    /// [EliteCount]
    pub elite_count: usize,
    /// [CrossoverFraction]
    pub crossover_fraction: f64,
    /// [MaxGenerations]
    pub max_generations: u32,
    /// [MaxStallGenerations]
    pub stall_generations: u32,
    /// [FunctionTolerance]
    pub function_tolerance: f64,
    /// Scale of `mutationgaussian`.
    pub mutation_scale: f64,
    /// Shrink of `mutationgaussian`.
    pub mutation_shrink: f64,
}

impl GaSettings {
    /// MATLAB's defaults for a population of `population`.
    pub fn with_population(population: usize) -> Self {
        Self {
            population,
            elite_count: default_elite_count(population),
            crossover_fraction: 0.8,
            max_generations: 300,
            stall_generations: 50,
            function_tolerance: 1e-6,
            mutation_scale: 1.0,
            mutation_shrink: 1.0,
        }
    }
}

/// MATLAB's default elite count, ceil(0.05 N).
pub fn default_elite_count(population: usize) -> usize {
    population.div_ceil(20)
}

/// Objective value of a feasible individual, `None` for an infeasible one.
pub type Score = Option<f64>;

/// A uniformly random genome within the bounds (integer genes uniform over their values).
pub fn random_genome(schema: &GenomeSchema, rng: &mut GaRng) -> Vec<f64> {
    schema
        .genes
        .iter()
        .map(|g| {
            if g.integer {
                let count = (g.upper - g.lower) as u64 + 1;
                g.lower + rng.below(count) as f64
            } else {
                g.lower + rng.uniform() * (g.upper - g.lower)
            }
        })
        .collect()
}

/// The first population: the given genomes (already checked against the schema) first,
/// then uniform random ones up to `size`.
pub fn initial_population(
    schema: &GenomeSchema,
    size: usize,
    given: &[Vec<f64>],
    rng: &mut GaRng,
) -> Vec<Vec<f64>> {
    let mut population: Vec<Vec<f64>> = given.iter().take(size).cloned().collect();
    while population.len() < size {
        population.push(random_genome(schema, rng));
    }
    population
}

/// How the next population was made.
#[derive(Clone, Debug, PartialEq)]
pub struct Breeding {
    pub population: Vec<Vec<f64>>,
    pub elites: usize,
    pub crossover_children: usize,
    pub mutation_children: usize,
    /// No feasible parent existed: the population was drawn uniformly again.
    pub restarted: bool,
}

/// Indices of the feasible individuals, best first (ties by position).
pub fn ranked_feasible(scores: &[Score]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..scores.len())
        .filter(|&i| scores[i].is_some_and(f64::is_finite))
        .collect();
    order.sort_by(|&a, &b| {
        scores[a]
            .unwrap()
            .total_cmp(&scores[b].unwrap())
            .then(a.cmp(&b))
    });
    order
}

/// Rank scaling: expectation per individual, summing to `n_parents`, zero for infeasible.
pub fn rank_expectation(scores: &[Score], n_parents: usize) -> Vec<f64> {
    let ranked = ranked_feasible(scores);
    let mut expectation = vec![0.0; scores.len()];
    let raw: Vec<f64> = (1..=ranked.len())
        .map(|r| 1.0 / (r as f64).sqrt())
        .collect();
    let total: f64 = raw.iter().sum();
    for (&i, &e) in ranked.iter().zip(&raw) {
        expectation[i] = n_parents as f64 * e / total;
    }
    expectation
}

/// Stochastic uniform selection of `n_parents` indices along the cumulative expectation.
pub fn stochastic_uniform(expectation: &[f64], n_parents: usize, rng: &mut GaRng) -> Vec<usize> {
    if n_parents == 0 {
        return Vec::new();
    }
    let mut wheel = Vec::with_capacity(expectation.len());
    let mut sum = 0.0;
    for e in expectation {
        sum += e;
        wheel.push(sum / n_parents as f64);
    }
    let last_positive = expectation
        .iter()
        .rposition(|&e| e > 0.0)
        .expect("selection needs at least one individual with positive expectation");
    let step = 1.0 / n_parents as f64;
    let mut position = rng.uniform() * step;
    let mut lowest = 0;
    let mut parents = Vec::with_capacity(n_parents);
    for _ in 0..n_parents {
        // Rounding can leave the wheel's end a hair below 1: fall back to the last
        // individual with positive expectation.
        let chosen = (lowest..wheel.len())
            .find(|&j| position < wheel[j])
            .unwrap_or(last_positive);
        parents.push(chosen);
        lowest = chosen;
        position += step;
    }
    parents
}

/// Scattered crossover of two parents.
pub fn scattered_crossover(first: &[f64], second: &[f64], rng: &mut GaRng) -> Vec<f64> {
    first
        .iter()
        .zip(second)
        .map(|(&a, &b)| if rng.uniform() > 0.5 { a } else { b })
        .collect()
}

/// Reflects `x` into [lower, upper] (triangle-wave folding).
pub fn fold_into_bounds(x: f64, lower: f64, upper: f64) -> f64 {
    let range = upper - lower;
    if range <= 0.0 {
        return lower;
    }
    if (lower..=upper).contains(&x) {
        return x;
    }
    let t = (x - lower).rem_euclid(2.0 * range);
    let folded = if t <= range {
        lower + t
    } else {
        lower + 2.0 * range - t
    };
    folded.clamp(lower, upper)
}

/// Gaussian mutation of one parent at generation `generation` of `max_generations`.
pub fn gaussian_mutation(
    schema: &GenomeSchema,
    parent: &[f64],
    settings: &GaSettings,
    generation: u32,
    rng: &mut GaRng,
) -> Vec<f64> {
    let progress = if settings.max_generations == 0 {
        1.0
    } else {
        f64::from(generation) / f64::from(settings.max_generations)
    };
    let scale = (settings.mutation_scale * (1.0 - settings.mutation_shrink * progress)).max(0.0);
    schema
        .genes
        .iter()
        .zip(parent)
        .map(|(gene, &x)| {
            let step = scale * (gene.upper - gene.lower) * rng.normal();
            let y = fold_into_bounds(x + step, gene.lower, gene.upper);
            if gene.integer {
                y.round().clamp(gene.lower, gene.upper)
            } else {
                y
            }
        })
        .collect()
}

/// Breeds the population of generation `generation` from the scored previous one.
pub fn next_generation(
    schema: &GenomeSchema,
    settings: &GaSettings,
    population: &[Vec<f64>],
    scores: &[Score],
    generation: u32,
    rng: &mut GaRng,
) -> Breeding {
    let size = settings.population;
    let ranked = ranked_feasible(scores);
    if ranked.is_empty() {
        return Breeding {
            population: (0..size).map(|_| random_genome(schema, rng)).collect(),
            elites: 0,
            crossover_children: 0,
            mutation_children: 0,
            restarted: true,
        };
    }
    let elites = settings.elite_count.min(ranked.len()).min(size);
    let n_crossover = (settings.crossover_fraction * (size - elites) as f64).round() as usize;
    let n_crossover = n_crossover.min(size - elites);
    let n_mutation = size - elites - n_crossover;
    let n_parents = 2 * n_crossover + n_mutation;

    let expectation = rank_expectation(scores, n_parents);
    let selected = stochastic_uniform(&expectation, n_parents, rng);
    let shuffle = rng.permutation(selected.len());
    let parents: Vec<usize> = shuffle.into_iter().map(|k| selected[k]).collect();

    let mut next = Vec::with_capacity(size);
    next.extend(ranked[..elites].iter().map(|&i| population[i].clone()));
    for pair in parents[..2 * n_crossover].chunks_exact(2) {
        next.push(scattered_crossover(
            &population[pair[0]],
            &population[pair[1]],
            rng,
        ));
    }
    for &p in &parents[2 * n_crossover..] {
        next.push(gaussian_mutation(
            schema,
            &population[p],
            settings,
            generation,
            rng,
        ));
    }
    Breeding {
        population: next,
        elites,
        crossover_children: n_crossover,
        mutation_children: n_mutation,
        restarted: false,
    }
}

/// The stall test: with `best[g]` the best feasible objective found up to generation g,
/// the run has stalled when the relative change over the last `window` generations,
/// `|best[g - window] - best[g]| / max(1, |best[g]|)`, is below `tolerance`. Generations
/// before the first feasible design do not count.
pub fn stalled(best: &[Option<f64>], window: u32, tolerance: f64) -> bool {
    let window = window as usize;
    if window == 0 || best.len() <= window {
        return false;
    }
    let (Some(now), Some(then)) = (best[best.len() - 1], best[best.len() - 1 - window]) else {
        return false;
    };
    (then - now).abs() / now.abs().max(1.0) < tolerance
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::generation_rng;
    use quietwheel_core::genome::Activation;
    use quietwheel_core::{GeneSpec, GenomeSchema};

    fn schema() -> GenomeSchema {
        GenomeSchema::new(vec![
            GeneSpec {
                name: "x".into(),
                lower: -1.0,
                upper: 2.0,
                integer: false,
                active_when: None,
            },
            GeneSpec {
                name: "layers".into(),
                lower: 1.0,
                upper: 3.0,
                integer: true,
                active_when: None,
            },
            GeneSpec {
                name: "r3".into(),
                lower: 0.0,
                upper: 1.0,
                integer: false,
                active_when: Some(Activation {
                    gene: "layers".into(),
                    at_least: 3.0,
                }),
            },
        ])
        .unwrap()
    }

    #[test]
    fn matlab_default_counts() {
        let s = GaSettings::with_population(50);
        assert_eq!(s.elite_count, 3);
        assert_eq!(default_elite_count(20), 1);
        assert_eq!(default_elite_count(21), 2);
        let population: Vec<Vec<f64>> = (0..50).map(|i| vec![0.0, 1.0, i as f64 / 50.0]).collect();
        let scores: Vec<Score> = (0..50).map(|i| Some(i as f64)).collect();
        let b = next_generation(
            &schema(),
            &s,
            &population,
            &scores,
            1,
            &mut generation_rng(1, 1),
        );
        // round(0.8 * 47) = 38 crossover children, 9 mutation children.
        assert_eq!(
            (b.elites, b.crossover_children, b.mutation_children),
            (3, 38, 9)
        );
        assert_eq!(b.population.len(), 50);
        assert_eq!(&b.population[..3], &population[..3]);
    }

    #[test]
    fn rank_scaling_follows_inverse_square_root_of_rank() {
        let scores = vec![Some(3.0), None, Some(1.0), Some(2.0)];
        let e = rank_expectation(&scores, 10);
        let raw = [1.0, 1.0 / 2f64.sqrt(), 1.0 / 3f64.sqrt()];
        let total: f64 = raw.iter().sum();
        assert!((e[2] - 10.0 * raw[0] / total).abs() < 1e-12);
        assert!((e[3] - 10.0 * raw[1] / total).abs() < 1e-12);
        assert!((e[0] - 10.0 * raw[2] / total).abs() < 1e-12);
        assert_eq!(e[1], 0.0);
        assert!((e.iter().sum::<f64>() - 10.0).abs() < 1e-12);
    }

    #[test]
    fn stochastic_uniform_is_proportional_and_never_picks_zero_expectation() {
        let expectation = vec![2.0, 0.0, 1.0, 0.0, 1.0];
        for seed in 0..200 {
            let parents = stochastic_uniform(&expectation, 4, &mut generation_rng(seed, 0));
            let count = |i| parents.iter().filter(|&&p| p == i).count();
            // Equal steps: every individual gets floor or ceil of its expectation.
            assert_eq!(
                (count(0), count(1), count(2), count(3), count(4)),
                (2, 0, 1, 0, 1)
            );
        }
    }

    #[test]
    fn infeasible_individuals_never_breed_nor_are_elite() {
        let s = GaSettings::with_population(20);
        let schema = schema();
        // Marker genomes: feasible ones have x in {0.5, 1.5}, infeasible x = -1 (lower bound).
        let mut population = Vec::new();
        let mut scores = Vec::new();
        for i in 0..20 {
            if i % 7 == 0 {
                population.push(vec![if i == 0 { 0.5 } else { 1.5 }, 2.0, 0.5]);
                scores.push(Some(i as f64));
            } else {
                population.push(vec![-1.0, 1.0, 0.0]);
                scores.push(None);
            }
        }
        for seed in 0..50 {
            let mut settings = s.clone();
            settings.mutation_scale = 0.0; // mutation copies the parent
            let b = next_generation(
                &schema,
                &settings,
                &population,
                &scores,
                1,
                &mut generation_rng(seed, 1),
            );
            assert_eq!(b.elites, 1);
            assert_eq!(b.population[0], population[0]);
            assert!(b.population.iter().all(|g| g[0] != -1.0), "seed {seed}");
        }
    }

    #[test]
    fn no_feasible_individual_restarts_uniformly() {
        let s = GaSettings::with_population(10);
        let population = vec![vec![0.0, 1.0, 0.0]; 10];
        let scores = vec![None; 10];
        let b = next_generation(
            &schema(),
            &s,
            &population,
            &scores,
            4,
            &mut generation_rng(9, 4),
        );
        assert!(b.restarted);
        assert_eq!(b.population.len(), 10);
        assert!(b.population.iter().all(|g| schema().check(g).is_ok()));
    }

    #[test]
    fn mutation_respects_bounds_and_integers() {
        let schema = schema();
        let mut settings = GaSettings::with_population(10);
        settings.mutation_scale = 5.0; // steps of several ranges
        let mut rng = generation_rng(5, 1);
        for _ in 0..10_000 {
            let child = gaussian_mutation(&schema, &[2.0, 3.0, 0.0], &settings, 1, &mut rng);
            assert!(schema.check(&child).is_ok(), "{child:?}");
        }
    }

    #[test]
    fn mutation_shrinks_to_zero_at_the_last_generation() {
        let schema = schema();
        let settings = GaSettings::with_population(10);
        let parent = vec![0.3, 2.0, 0.4];
        let child = gaussian_mutation(
            &schema,
            &parent,
            &settings,
            settings.max_generations,
            &mut generation_rng(1, 1),
        );
        assert_eq!(child, parent);
        // Standard deviation at generation k: scale (1 - k / 300) range; a small scale keeps
        // the parent (0.3, range 3) far from the bounds, so no step is folded.
        let mut settings = settings;
        settings.mutation_scale = 0.01;
        let mut rng = generation_rng(2, 2);
        let n = 50_000;
        let steps: Vec<f64> = (0..n)
            .map(|_| gaussian_mutation(&schema, &parent, &settings, 150, &mut rng)[0] - 0.3)
            .collect();
        let mean = steps.iter().sum::<f64>() / n as f64;
        let std = (steps.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        let expected = 0.01 * 0.5 * 3.0;
        assert!((std / expected - 1.0).abs() < 0.01, "{std} vs {expected}");
        assert!(
            mean.abs() < 3.0 * expected / (n as f64).sqrt() * 2.0,
            "{mean}"
        );
    }

    #[test]
    fn folding_reflects_at_both_bounds() {
        assert_eq!(fold_into_bounds(1.2, 0.0, 1.0), 0.8);
        assert!((fold_into_bounds(-0.3, 0.0, 1.0) - 0.3).abs() < 1e-15);
        assert!((fold_into_bounds(2.25, 0.0, 1.0) - 0.25).abs() < 1e-15);
        assert_eq!(fold_into_bounds(5.0, 2.0, 2.0), 2.0);
    }

    #[test]
    fn scattered_crossover_takes_whole_genes_from_either_parent() {
        let mut rng = generation_rng(3, 3);
        let a = vec![1.0; 64];
        let b = vec![2.0; 64];
        let child = scattered_crossover(&a, &b, &mut rng);
        let from_a = child.iter().filter(|&&v| v == 1.0).count();
        assert!(child.iter().all(|&v| v == 1.0 || v == 2.0));
        assert!((16..48).contains(&from_a), "{from_a}");
    }

    #[test]
    fn stall_test() {
        let flat = vec![Some(1.0); 52];
        assert!(stalled(&flat, 50, 1e-6));
        assert!(!stalled(&flat[..50], 50, 1e-6));
        let mut improving = flat.clone();
        *improving.last_mut().unwrap() = Some(0.99);
        assert!(!stalled(&improving, 50, 1e-6));
        let mut late_start = vec![None; 10];
        late_start.extend(vec![Some(2.0); 45]);
        assert!(!stalled(&late_start, 50, 1e-6));
    }

    /// Runs the engine alone (no dispatch) on the constrained Himmelblau problem.
    fn optimise_himmelblau(seed: u64, generations: u32, radius: f64) -> f64 {
        use quietwheel_core::Evaluator;
        use quietwheel_core::analytic::{ConstrainedHimmelblau, HimmelblauConfig};
        let gene = |n: &str| GeneSpec {
            name: n.into(),
            lower: -5.0,
            upper: 5.0,
            integer: false,
            active_when: None,
        };
        let schema = GenomeSchema::new(vec![gene("x"), gene("y")]).unwrap();
        let problem =
            ConstrainedHimmelblau::new(schema.clone(), HimmelblauConfig { radius, cost_ms: 0 });
        let mut settings = GaSettings::with_population(50);
        settings.max_generations = generations;
        let mut population = initial_population(&schema, 50, &[], &mut generation_rng(seed, 0));
        let mut best = f64::INFINITY;
        for g in 0..generations {
            let scores: Vec<Score> = population
                .iter()
                .map(|genome| match problem.evaluate(genome) {
                    quietwheel_core::Outcome::Feasible { objectives, .. } => Some(objectives[0]),
                    _ => None,
                })
                .collect();
            best = scores.iter().flatten().fold(best, |a, &b| a.min(b));
            population = next_generation(
                &schema,
                &settings,
                &population,
                &scores,
                g + 1,
                &mut generation_rng(seed, g + 1),
            )
            .population;
        }
        best
    }

    #[test]
    fn finds_the_constrained_himmelblau_optimum() {
        // Independent reference: the optimum lies on the circle of radius 3 (all four
        // unconstrained minima are outside it); a dense search along the circle finds it.
        let reference = (0..2_000_000)
            .map(|k| {
                let t = k as f64 / 2_000_000.0 * std::f64::consts::TAU;
                quietwheel_core::analytic::himmelblau(3.0 * t.cos(), 3.0 * t.sin())
            })
            .fold(f64::INFINITY, f64::min);
        // The death penalty makes the approach to an active constraint slow: 1000
        // generations bring the best within 0.5 % of the optimum.
        for seed in 1..=3 {
            let found = optimise_himmelblau(seed, 1000, 3.0);
            assert!(
                found >= reference - 1e-9 && found - reference < 0.005 * reference,
                "seed {seed}: found {found}, optimum {reference}"
            );
        }
        // Without an active constraint, 200 generations reach a global minimum (f = 0).
        for seed in 1..=3 {
            let found = optimise_himmelblau(seed, 200, 10.0);
            assert!(found < 0.05, "seed {seed}: found {found}");
        }
    }

    #[test]
    fn initial_population_uses_given_genomes_first() {
        let given = vec![vec![0.0, 2.0, 0.5]];
        let p = initial_population(&schema(), 5, &given, &mut generation_rng(1, 0));
        assert_eq!(p.len(), 5);
        assert_eq!(p[0], given[0]);
        assert!(p.iter().all(|g| schema().check(g).is_ok()));
    }
}

//! NSGA-II (Deb, Pratap, Agarwal and Meyarivan, IEEE Trans. Evol. Comput. 6(2), 2002) as
//! pure functions of a population, its standings and a random stream: the multi-objective
//! engine beside the single-objective [`crate::ga`].
//!
//! * Constraint domination (the paper's section VI): a feasible design dominates every
//!   infeasible one; of two infeasible designs the one with the smaller overall violation
//!   dominates; two feasible designs compare by Pareto dominance of their objectives (all
//!   minimised; a maximised objective enters negated). An evaluation error counts as an
//!   infinite violation. So the EN 13979-1 death penalty keeps its meaning: an infeasible
//!   design is never in the front and is never chosen over a feasible one; it survives only
//!   while fewer feasible designs than the population exist, least violated first.
//! * Fast non-dominated sorting (section III-A) of the feasible designs, then the
//!   infeasible ones in fronts of equal violation; crowding distance (III-B) per front,
//!   objectives normalised by the front's range, the front's extremes infinite.
//! * Elitist survival (III-C): parents and offspring merged, fronts taken whole while they
//!   fit, the last one by decreasing crowding distance. A design bred again (the same
//!   design key as one already in the merged set) takes no second place unless too few
//!   distinct designs exist (a deviation from the paper, which keeps copies: they cost a
//!   place of the population and, with integer genes, crowd the front with repeats).
//! * Offspring: binary tournaments by the crowded comparison (rank, then crowding
//!   distance, then a fair coin), every parent in two tournaments per generation (two
//!   random permutations, as the authors' code); simulated binary crossover (Deb and
//!   Agrawal 1995) with probability `crossover_probability` per pair, each gene exchanged
//!   with probability 1/2, spread respecting the bounds; polynomial mutation with
//!   probability `mutation_probability` per gene (default 1/n), also bounded. Integer
//!   genes are rounded after both; genes with equal bounds never change.
//!
//! Ties everywhere break by position, and powers use `libm`, so a seed gives the same
//! front on every platform, for any number of workers.

use crate::ga::random_genome;
use crate::rng::GaRng;
use quietwheel_core::GenomeSchema;
use std::cmp::Ordering;

/// Settings of NSGA-II; the defaults are the paper's (population 100, 250 generations, SBX
/// probability 0.9, distribution indices 20, mutation probability 1/n).
#[derive(Clone, Debug, PartialEq)]
pub struct Nsga2Settings {
    pub population: usize,
    /// Generations bred after the initial one.
    pub max_generations: u32,
    pub crossover_probability: f64,
    /// Distribution index of simulated binary crossover (eta_c).
    pub crossover_eta: f64,
    /// Probability of mutating one gene; `None`: 1 / number of genes.
    pub mutation_probability: Option<f64>,
    /// Distribution index of polynomial mutation (eta_m).
    pub mutation_eta: f64,
}

impl Nsga2Settings {
    pub fn with_population(population: usize) -> Self {
        Self {
            population,
            max_generations: 250,
            crossover_probability: 0.9,
            crossover_eta: 20.0,
            mutation_probability: None,
            mutation_eta: 20.0,
        }
    }
}

/// What selection knows of one evaluated design.
#[derive(Clone, Debug, PartialEq)]
pub enum Standing {
    /// Objective values, all to be minimised.
    Feasible(Vec<f64>),
    /// Overall constraint violation, > 0 or infinite (an evaluation error).
    Infeasible(f64),
}

impl Standing {
    pub fn objectives(&self) -> Option<&[f64]> {
        match self {
            Standing::Feasible(f) => Some(f),
            Standing::Infeasible(_) => None,
        }
    }
}

/// Pareto dominance of minimised objectives: `a` no worse in every objective and better in
/// one.
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    let mut better = false;
    for (x, y) in a.iter().zip(b) {
        if x > y {
            return false;
        }
        better |= x < y;
    }
    better
}

/// Deb's constraint domination.
pub fn constrained_dominates(a: &Standing, b: &Standing) -> bool {
    match (a, b) {
        (Standing::Feasible(x), Standing::Feasible(y)) => dominates(x, y),
        (Standing::Feasible(_), Standing::Infeasible(_)) => true,
        (Standing::Infeasible(_), Standing::Feasible(_)) => false,
        (Standing::Infeasible(u), Standing::Infeasible(v)) => u < v,
    }
}

/// The fronts of constraint domination, best first, each in increasing index order: the
/// fast non-dominated sort of the feasible designs, then the infeasible ones grouped by
/// equal violation, smallest first.
pub fn non_dominated_fronts(standings: &[Standing]) -> Vec<Vec<usize>> {
    let feasible: Vec<usize> = (0..standings.len())
        .filter(|&i| standings[i].objectives().is_some())
        .collect();
    let objectives: Vec<&[f64]> = feasible
        .iter()
        .map(|&i| standings[i].objectives().expect("feasible"))
        .collect();
    let n = feasible.len();
    // dominated[p]: the designs p dominates; count[q]: how many dominate q.
    let mut dominated: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut count = vec![0u32; n];
    for p in 0..n {
        for q in p + 1..n {
            if dominates(objectives[p], objectives[q]) {
                dominated[p].push(q as u32);
                count[q] += 1;
            } else if dominates(objectives[q], objectives[p]) {
                dominated[q].push(p as u32);
                count[p] += 1;
            }
        }
    }
    let mut fronts: Vec<Vec<usize>> = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&p| count[p] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &p in &current {
            for &q in &dominated[p] {
                count[q as usize] -= 1;
                if count[q as usize] == 0 {
                    next.push(q as usize);
                }
            }
        }
        next.sort_unstable();
        fronts.push(current.iter().map(|&p| feasible[p]).collect());
        current = next;
    }
    let mut infeasible: Vec<(f64, usize)> = standings
        .iter()
        .enumerate()
        .filter_map(|(i, s)| match s {
            Standing::Infeasible(v) => Some((*v, i)),
            Standing::Feasible(_) => None,
        })
        .collect();
    infeasible.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (k, &(violation, i)) in infeasible.iter().enumerate() {
        if k > 0 && infeasible[k - 1].0.total_cmp(&violation) == Ordering::Equal {
            fronts.last_mut().expect("a front").push(i);
        } else {
            fronts.push(vec![i]);
        }
    }
    fronts
}

/// Crowding distance of each member of `front` (in its order): per objective, the
/// normalised gap between the two neighbours, summed; the extremes infinite. Infeasible
/// members (no objectives) get 0.
pub fn crowding_distances(front: &[usize], standings: &[Standing]) -> Vec<f64> {
    let mut distance = vec![0.0; front.len()];
    let Some(m) = front
        .first()
        .and_then(|&i| standings[i].objectives())
        .map(<[f64]>::len)
    else {
        return distance;
    };
    if front.len() <= 2 {
        return vec![f64::INFINITY; front.len()];
    }
    let value = |k: usize, j: usize| standings[front[k]].objectives().expect("feasible")[j];
    let mut order: Vec<usize> = (0..front.len()).collect();
    for j in 0..m {
        order.sort_by(|&a, &b| value(a, j).total_cmp(&value(b, j)).then(a.cmp(&b)));
        let (first, last) = (order[0], order[order.len() - 1]);
        distance[first] = f64::INFINITY;
        distance[last] = f64::INFINITY;
        let range = value(last, j) - value(first, j);
        if range.is_nan() || range <= 0.0 {
            continue;
        }
        for w in order.windows(3) {
            distance[w[1]] += (value(w[2], j) - value(w[0], j)) / range;
        }
    }
    distance
}

/// Rank (front number, 0 best) and crowding distance of every design.
#[derive(Clone, Debug, PartialEq)]
pub struct Ranking {
    pub rank: Vec<usize>,
    pub crowding: Vec<f64>,
}

impl Ranking {
    pub fn of(standings: &[Standing]) -> Self {
        let mut rank = vec![0; standings.len()];
        let mut crowding = vec![0.0; standings.len()];
        for (r, front) in non_dominated_fronts(standings).iter().enumerate() {
            for (&i, d) in front.iter().zip(crowding_distances(front, standings)) {
                rank[i] = r;
                crowding[i] = d;
            }
        }
        Self { rank, crowding }
    }

    /// The crowded comparison: lower rank, then larger crowding distance.
    fn better(&self, a: usize, b: usize) -> Ordering {
        self.rank[a]
            .cmp(&self.rank[b])
            .then(self.crowding[b].total_cmp(&self.crowding[a]))
    }
}

/// Survivors of `standings` (parents then offspring): indices, best first, at most `size`;
/// with their rank and crowding distance (from the sort of all of `standings`).
pub fn survivors(standings: &[Standing], size: usize) -> (Vec<usize>, Ranking) {
    let ranking = Ranking::of(standings);
    let mut order: Vec<usize> = (0..standings.len()).collect();
    order.sort_by(|&a, &b| ranking.better(a, b).then(a.cmp(&b)));
    order.truncate(size);
    let kept = Ranking {
        rank: order.iter().map(|&i| ranking.rank[i]).collect(),
        crowding: order.iter().map(|&i| ranking.crowding[i]).collect(),
    };
    (order, kept)
}

/// [`survivors`] of the distinct designs of `standings` (the first of equal `keys`): a
/// design found twice does not take two places of the population. Only when fewer
/// distinct designs than `size` exist are repeats taken, after all distinct ones, as the
/// worst rank.
pub fn distinct_survivors<K: Eq + std::hash::Hash>(
    standings: &[Standing],
    keys: &[K],
    size: usize,
) -> (Vec<usize>, Ranking) {
    let mut seen = std::collections::HashSet::new();
    let (distinct, repeats): (Vec<usize>, Vec<usize>) =
        (0..standings.len()).partition(|&i| seen.insert(&keys[i]));
    let subset: Vec<Standing> = distinct.iter().map(|&i| standings[i].clone()).collect();
    let (kept, mut ranking) = survivors(&subset, size);
    let mut chosen: Vec<usize> = kept.iter().map(|&k| distinct[k]).collect();
    let worst = ranking.rank.iter().max().map_or(0, |r| r + 1);
    for &i in repeats.iter().take(size.saturating_sub(chosen.len())) {
        chosen.push(i);
        ranking.rank.push(worst);
        ranking.crowding.push(0.0);
    }
    (chosen, ranking)
}

/// Offspring of `parents` (ranked by `ranking`, in the same order): `size` children by
/// tournaments, simulated binary crossover and polynomial mutation.
pub fn offspring(
    schema: &GenomeSchema,
    settings: &Nsga2Settings,
    parents: &[Vec<f64>],
    ranking: &Ranking,
    size: usize,
    rng: &mut GaRng,
) -> Vec<Vec<f64>> {
    if parents.is_empty() {
        return (0..size).map(|_| random_genome(schema, rng)).collect();
    }
    let mut pool: Vec<usize> = Vec::new();
    let mut next = 0;
    let mut draw = |rng: &mut GaRng| {
        if next == pool.len() {
            pool = rng.permutation(parents.len());
            next = 0;
        }
        next += 1;
        pool[next - 1]
    };
    let mut tournament = |rng: &mut GaRng| {
        let (a, b) = (draw(rng), draw(rng));
        match ranking.better(a, b) {
            Ordering::Less => a,
            Ordering::Greater => b,
            Ordering::Equal => {
                if rng.uniform() < 0.5 {
                    a
                } else {
                    b
                }
            }
        }
    };
    let mutation_probability = settings
        .mutation_probability
        .unwrap_or(1.0 / schema.genes.len().max(1) as f64);
    let mut children = Vec::with_capacity(size + 1);
    while children.len() < size {
        let (first, second) = (tournament(rng), tournament(rng));
        let (mut a, mut b) = simulated_binary_crossover(
            schema,
            &parents[first],
            &parents[second],
            settings.crossover_probability,
            settings.crossover_eta,
            rng,
        );
        for child in [&mut a, &mut b] {
            polynomial_mutation(
                schema,
                child,
                mutation_probability,
                settings.mutation_eta,
                rng,
            );
        }
        children.push(a);
        children.push(b);
    }
    children.truncate(size);
    children
}

/// Rounds integer genes and keeps every gene within its bounds.
fn settle(schema: &GenomeSchema, genome: &mut [f64]) {
    for (x, gene) in genome.iter_mut().zip(&schema.genes) {
        if gene.integer {
            *x = x.round();
        }
        *x = x.clamp(gene.lower, gene.upper);
    }
}

/// Simulated binary crossover of two parents, bounded (the spread factor's distribution is
/// cut at the bounds, so children stay inside without clipping in most draws).
pub fn simulated_binary_crossover(
    schema: &GenomeSchema,
    first: &[f64],
    second: &[f64],
    probability: f64,
    eta: f64,
    rng: &mut GaRng,
) -> (Vec<f64>, Vec<f64>) {
    let mut a = first.to_vec();
    let mut b = second.to_vec();
    if rng.uniform() >= probability {
        return (a, b);
    }
    let exponent = 1.0 / (eta + 1.0);
    for (j, gene) in schema.genes.iter().enumerate() {
        if rng.uniform() >= 0.5 {
            continue;
        }
        let (low, high) = if first[j] <= second[j] {
            (first[j], second[j])
        } else {
            (second[j], first[j])
        };
        if high - low <= 1e-14 {
            continue;
        }
        let u = rng.uniform();
        let spread = |room: f64| {
            let beta = 1.0 + 2.0 * room / (high - low);
            let alpha = 2.0 - libm::pow(beta, -(eta + 1.0));
            if u <= 1.0 / alpha {
                libm::pow(u * alpha, exponent)
            } else {
                libm::pow(1.0 / (2.0 - u * alpha), exponent)
            }
        };
        let mid = 0.5 * (low + high);
        let lower_child = mid - 0.5 * spread(low - gene.lower) * (high - low);
        let upper_child = mid + 0.5 * spread(gene.upper - high) * (high - low);
        if rng.uniform() < 0.5 {
            (a[j], b[j]) = (upper_child, lower_child);
        } else {
            (a[j], b[j]) = (lower_child, upper_child);
        }
    }
    settle(schema, &mut a);
    settle(schema, &mut b);
    (a, b)
}

/// Polynomial mutation, bounded: each gene with probability `probability`.
pub fn polynomial_mutation(
    schema: &GenomeSchema,
    genome: &mut [f64],
    probability: f64,
    eta: f64,
    rng: &mut GaRng,
) {
    let exponent = 1.0 / (eta + 1.0);
    for (x, gene) in genome.iter_mut().zip(&schema.genes) {
        if rng.uniform() >= probability {
            continue;
        }
        let width = gene.upper - gene.lower;
        if width.is_nan() || width <= 0.0 {
            continue;
        }
        let below = (*x - gene.lower) / width;
        let above = (gene.upper - *x) / width;
        let u = rng.uniform();
        let step = if u < 0.5 {
            let v = 2.0 * u + (1.0 - 2.0 * u) * libm::pow(1.0 - below, eta + 1.0);
            libm::pow(v, exponent) - 1.0
        } else {
            let v = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * libm::pow(1.0 - above, eta + 1.0);
            1.0 - libm::pow(v, exponent)
        };
        *x += step * width;
    }
    settle(schema, genome);
}

/// Hypervolume of a two-objective front (minimised) up to `reference`: the area dominated
/// by the front and dominating the reference point. Points not dominating the reference
/// count nothing.
pub fn hypervolume_2d(points: &[[f64; 2]], reference: [f64; 2]) -> f64 {
    let mut inside: Vec<[f64; 2]> = points
        .iter()
        .copied()
        .filter(|p| p[0] < reference[0] && p[1] < reference[1])
        .collect();
    inside.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut area = 0.0;
    let mut ceiling = reference[1];
    for p in inside {
        if p[1] < ceiling {
            area += (reference[0] - p[0]) * (ceiling - p[1]);
            ceiling = p[1];
        }
    }
    area
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::generation_rng;
    use quietwheel_core::analytic::{constr, zdt, zdt_front};
    use quietwheel_core::{GeneSpec, GenomeSchema};

    fn feasible(f: &[f64]) -> Standing {
        Standing::Feasible(f.to_vec())
    }

    #[test]
    fn fronts_follow_constraint_domination() {
        let standings = vec![
            feasible(&[1.0, 4.0]),     // 0: front 0
            feasible(&[2.0, 2.0]),     // 1: front 0
            feasible(&[2.0, 3.0]),     // 2: dominated by 1
            Standing::Infeasible(0.5), // 3
            feasible(&[4.0, 1.0]),     // 4: front 0
            feasible(&[3.0, 3.0]),     // 5: dominated by 1 and 2
            Standing::Infeasible(0.1), // 6
            Standing::Infeasible(0.5), // 7: same violation as 3
            Standing::Infeasible(f64::INFINITY),
            feasible(&[1.0, 4.0]), // 9: duplicate of 0, same front
        ];
        let fronts = non_dominated_fronts(&standings);
        assert_eq!(
            fronts,
            vec![
                vec![0, 1, 4, 9],
                vec![2],
                vec![5],
                vec![6],
                vec![3, 7],
                vec![8]
            ]
        );
        // Every design of a later front is dominated by one of the front before; none
        // within a front dominates another.
        for pair in fronts.windows(2) {
            for &q in &pair[1] {
                assert!(
                    pair[0]
                        .iter()
                        .any(|&p| constrained_dominates(&standings[p], &standings[q]))
                );
            }
        }
        for front in &fronts {
            for &p in front {
                for &q in front {
                    assert!(!constrained_dominates(&standings[p], &standings[q]));
                }
            }
        }
    }

    #[test]
    fn crowding_distance_of_a_line() {
        // Points on f2 = 3 - f1 at f1 = 0, 1, 1.5, 3: ranges 3; interior distances
        // (1.5 - 0)/3 * 2 and (3 - 1)/3 * 2.
        let standings: Vec<Standing> = [0.0, 1.0, 1.5, 3.0]
            .iter()
            .map(|&x| feasible(&[x, 3.0 - x]))
            .collect();
        let d = crowding_distances(&[0, 1, 2, 3], &standings);
        assert_eq!(d[0], f64::INFINITY);
        assert_eq!(d[3], f64::INFINITY);
        assert!((d[1] - 1.0).abs() < 1e-15);
        assert!((d[2] - 4.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn survivors_take_whole_fronts_then_the_least_crowded() {
        let standings: Vec<Standing> = [0.0, 1.0, 1.5, 3.0]
            .iter()
            .map(|&x| feasible(&[x, 3.0 - x]))
            .chain([feasible(&[5.0, 5.0]), Standing::Infeasible(1.0)])
            .collect();
        let (kept, ranking) = survivors(&standings, 3);
        // Front 0 has 4 members: the extremes, then the larger interior distance (index 2).
        assert_eq!(kept, vec![0, 3, 2]);
        assert_eq!(ranking.rank, vec![0, 0, 0]);
        let (kept, _) = survivors(&standings, 6);
        assert_eq!(kept, vec![0, 3, 2, 1, 4, 5]);
        // A repeat of design 1 (key 1) takes a place only when nothing distinct is left.
        let mut repeated = standings.clone();
        repeated.push(standings[1].clone());
        let keys = [0, 1, 2, 3, 4, 5, 1];
        let (kept, ranking) = distinct_survivors(&repeated, &keys, 6);
        assert_eq!(kept, vec![0, 3, 2, 1, 4, 5]);
        let (kept, ranking_all) = distinct_survivors(&repeated, &keys, 7);
        assert_eq!(kept, vec![0, 3, 2, 1, 4, 5, 6]);
        assert_eq!(ranking.rank, ranking_all.rank[..6]);
        assert_eq!(ranking_all.rank[6], 3);
    }

    #[test]
    fn hypervolume_of_known_fronts() {
        let points = [[0.0, 1.0], [0.5, 0.5], [1.0, 0.0], [0.7, 0.9]];
        // Up to (1, 1) only (0.5, 0.5) counts (the others touch the reference's edges, and
        // (0.7, 0.9) is dominated): 0.5 x 0.5. Up to (2, 2): strips of widths 0.5, 0.5, 1
        // and heights 1, 1.5, 2 from the left: 0.5 + 0.75 + 2.
        assert!((hypervolume_2d(&points, [1.0, 1.0]) - 0.25).abs() < 1e-15);
        assert!((hypervolume_2d(&points, [2.0, 2.0]) - 3.25).abs() < 1e-12);
        assert_eq!(hypervolume_2d(&[[3.0, 0.0]], [2.0, 2.0]), 0.0);
    }

    fn unit_genes(n: usize) -> GenomeSchema {
        GenomeSchema::new(
            (0..n)
                .map(|i| GeneSpec::continuous(&format!("x{i}"), 0.0, 1.0))
                .collect(),
        )
        .unwrap()
    }

    #[test]
    fn variation_keeps_bounds_and_integers() {
        let schema = GenomeSchema::new(vec![
            GeneSpec::continuous("x", -1.0, 2.0),
            GeneSpec {
                name: "n".into(),
                lower: 2.0,
                upper: 16.0,
                integer: true,
                active_when: None,
            },
            GeneSpec::continuous("fixed", 0.5, 0.5),
        ])
        .unwrap();
        let mut rng = generation_rng(7, 1);
        for _ in 0..2000 {
            let p = random_genome(&schema, &mut rng);
            let q = random_genome(&schema, &mut rng);
            let (mut a, b) = simulated_binary_crossover(&schema, &p, &q, 1.0, 2.0, &mut rng);
            polynomial_mutation(&schema, &mut a, 1.0, 2.0, &mut rng);
            for child in [&a, &b] {
                assert!(schema.check(child).is_ok(), "{child:?}");
                assert_eq!(child[1].fract(), 0.0);
                assert_eq!(child[2], 0.5);
            }
        }
    }

    #[test]
    fn simulated_binary_crossover_keeps_the_parents_mean() {
        // Unbounded in effect (parents far from the bounds): the children are symmetric
        // about the parents' mean for every exchanged gene.
        let schema = GenomeSchema::new(vec![GeneSpec::continuous("x", -1e6, 1e6)]).unwrap();
        let mut rng = generation_rng(3, 0);
        for _ in 0..200 {
            let (a, b) = simulated_binary_crossover(&schema, &[0.2], &[0.9], 1.0, 20.0, &mut rng);
            assert!((a[0] + b[0] - 1.1).abs() < 1e-9, "{a:?} {b:?}");
        }
    }

    /// Runs NSGA-II (survival of distinct designs, as the run loop) on a two-objective
    /// function of the genome and returns the final first front's objective values.
    fn solve(
        schema: &GenomeSchema,
        settings: &Nsga2Settings,
        seed: u64,
        evaluate: impl Fn(&[f64]) -> Standing,
    ) -> Vec<[f64; 2]> {
        let mut rng = generation_rng(seed, 0);
        let mut population: Vec<Vec<f64>> = (0..settings.population)
            .map(|_| random_genome(schema, &mut rng))
            .collect();
        let mut parents: Vec<(Vec<f64>, Standing)> = Vec::new();
        for generation in 0..=settings.max_generations {
            let mut merged = parents.clone();
            merged.extend(population.iter().map(|g| (g.clone(), evaluate(g))));
            let standings: Vec<Standing> = merged.iter().map(|m| m.1.clone()).collect();
            let keys: Vec<Vec<u64>> = merged
                .iter()
                .map(|m| m.0.iter().map(|x| x.to_bits()).collect())
                .collect();
            let (kept, ranking) = distinct_survivors(&standings, &keys, settings.population);
            parents = kept.iter().map(|&i| merged[i].clone()).collect();
            let genomes: Vec<Vec<f64>> = parents.iter().map(|p| p.0.clone()).collect();
            let mut rng = generation_rng(seed, generation + 1);
            population = offspring(
                schema,
                settings,
                &genomes,
                &ranking,
                settings.population,
                &mut rng,
            );
        }
        let standings: Vec<Standing> = parents.iter().map(|p| p.1.clone()).collect();
        non_dominated_fronts(&standings)[0]
            .iter()
            .filter_map(|&i| standings[i].objectives().map(|f| [f[0], f[1]]))
            .collect()
    }

    /// Deb's convergence metric (2002, section V-A): mean Euclidean distance of each
    /// obtained point to the nearest of `reference`; and the inverted generational
    /// distance (mean distance of each reference point to the nearest obtained one).
    fn convergence_and_igd(front: &[[f64; 2]], reference: &[[f64; 2]]) -> (f64, f64) {
        let distance = |a: &[f64; 2], b: &[f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        let nearest = |p: &[f64; 2], set: &[[f64; 2]]| {
            set.iter()
                .map(|q| distance(p, q))
                .fold(f64::INFINITY, f64::min)
        };
        let upsilon = front.iter().map(|p| nearest(p, reference)).sum::<f64>() / front.len() as f64;
        let igd = reference.iter().map(|r| nearest(r, front)).sum::<f64>() / reference.len() as f64;
        (upsilon, igd)
    }

    /// `count` points of the ZDT front, uniformly spaced in f1, the dominated pieces of
    /// ZDT3's curve removed.
    fn zdt_reference(function: u8, count: usize) -> Vec<[f64; 2]> {
        let fine: Vec<[f64; 2]> = (0..20 * count)
            .map(|k| {
                let f1 = k as f64 / (20 * count - 1) as f64;
                [f1, zdt_front(function, f1)]
            })
            .collect();
        let standings: Vec<Standing> = fine.iter().map(|p| feasible(p)).collect();
        let front: Vec<[f64; 2]> = non_dominated_fronts(&standings)[0]
            .iter()
            .map(|&i| fine[i])
            .collect();
        let step = front.len() as f64 / count as f64;
        (0..count)
            .map(|k| front[((k as f64 * step) as usize).min(front.len() - 1)])
            .collect()
    }

    /// ZDT1-3 with the paper's settings (30 genes, population 100, 250 generations,
    /// eta_c = eta_m = 20, p_c = 0.9, p_m = 1/30), three seeds each. Deb et al. (2002,
    /// Table II) report the convergence metric of real-coded NSGA-II over 500 front points
    /// as 0.033482 (ZDT1), 0.072391 (ZDT2) and 0.114500 (ZDT3), means of ten runs: every
    /// run here must reach it. The inverted generational distance over the same 500 points
    /// must be below 0.01 (a front of 100 points spread evenly over ZDT1's arc of length
    /// 1.48 has neighbours about 0.015 apart, so its IGD is near 0.004), and the
    /// hypervolume up to (1, 1) at least 99 % of that of 100 points evenly spaced in f1 on
    /// the analytic front (the most a front of this size holds, nearly: 0.6616 of the
    /// continuous front's 2/3 for ZDT1).
    fn zdt_front_meets_the_published_convergence(function: u8) {
        let schema = unit_genes(30);
        let settings = Nsga2Settings::with_population(100);
        let reference = zdt_reference(function, 500);
        let even = hypervolume_2d(&zdt_reference(function, 100), [1.0, 1.0]);
        let published = [0.033482, 0.072391, 0.114500][function as usize - 1];
        for seed in 1..=3 {
            let front = solve(&schema, &settings, seed, |x| {
                let (f1, f2) = zdt(function, x);
                feasible(&[f1, f2])
            });
            let (upsilon, igd) = convergence_and_igd(&front, &reference);
            let volume = hypervolume_2d(&front, [1.0, 1.0]);
            eprintln!(
                "ZDT{function} seed {seed}: {} points, convergence {upsilon:.5}, IGD {igd:.5}, hypervolume {volume:.5} ({even:.5} for 100 even points)",
                front.len()
            );
            assert!(upsilon < published, "ZDT{function}: {upsilon}");
            assert!(igd < 0.01, "ZDT{function}: IGD {igd}");
            assert!(volume > 0.99 * even, "ZDT{function}: {volume} of {even}");
        }
    }

    #[test]
    fn zdt1_front_meets_the_published_convergence() {
        zdt_front_meets_the_published_convergence(1);
    }

    #[test]
    fn zdt2_front_meets_the_published_convergence() {
        zdt_front_meets_the_published_convergence(2);
    }

    #[test]
    fn zdt3_front_meets_the_published_convergence() {
        zdt_front_meets_the_published_convergence(3);
    }

    /// Deb's CONSTR (2002, Table V), population 100 and 250 generations: the front lies
    /// on the boundary of the first constraint, f2 = (7 - 9 f1) / f1 for f1 in [7/18, 2/3],
    /// then on x2 = 0, f2 = 1 / f1 for f1 in [2/3, 1]. In objectives normalised by that
    /// front's ranges (f1 over [7/18, 1], f2 over [1, 9]), every obtained point is within
    /// 0.02 of the curve (2000 points) and the IGD over 500 curve points is below 0.01 (an
    /// even spread of 100 points along the curve, length about 1.5, gives about 0.004).
    #[test]
    fn constr_front_lies_on_the_constraint_boundary() {
        let schema = GenomeSchema::new(vec![
            GeneSpec::continuous("x1", 0.1, 1.0),
            GeneSpec::continuous("x2", 0.0, 5.0),
        ])
        .unwrap();
        let settings = Nsga2Settings::with_population(100);
        let low = 7.0 / 18.0;
        let normalised = |f1: f64, f2: f64| [(f1 - low) / (1.0 - low), (f2 - 1.0) / 8.0];
        let curve = |count: usize| -> Vec<[f64; 2]> {
            (0..count)
                .map(|k| {
                    let f1 = low + (1.0 - low) * k as f64 / (count - 1) as f64;
                    let f2 = if f1 < 2.0 / 3.0 {
                        (7.0 - 9.0 * f1) / f1
                    } else {
                        1.0 / f1
                    };
                    normalised(f1, f2)
                })
                .collect()
        };
        let (fine, reference) = (curve(2000), curve(500));
        for seed in 1..=3 {
            let front = solve(&schema, &settings, seed, |x| {
                let ((f1, f2), c) = constr(x[0], x[1]);
                let violation: f64 = c.iter().map(|c| (-c).max(0.0)).sum();
                if violation > 0.0 {
                    Standing::Infeasible(violation)
                } else {
                    feasible(&[f1, f2])
                }
            });
            let front: Vec<[f64; 2]> = front.iter().map(|p| normalised(p[0], p[1])).collect();
            let worst = front
                .iter()
                .map(|p| convergence_and_igd(&[*p], &fine).0)
                .fold(0.0, f64::max);
            let (_, igd) = convergence_and_igd(&front, &reference);
            eprintln!(
                "CONSTR seed {seed}: {} points, largest deviation {worst:.5}, IGD {igd:.5}",
                front.len()
            );
            assert!(worst < 0.02, "{worst}");
            assert!(igd < 0.01, "{igd}");
        }
    }
}

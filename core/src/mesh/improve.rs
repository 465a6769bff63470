//! Mesh improvement after the refinement (thesis 3.5.2.2 asks for quadratic elements of
//! maximum size h; this pass meets the same limits with fewer of them). The refined
//! Delaunay triangulation leaves a strip of small triangles between the boundary points and
//! the interior lattice. Collapses of short interior edges remove vertices, edge flips and
//! smoothing then raise the angles again. Every accepted change keeps all triangles
//! counter-clockwise, every edge at most h long, every area within the limit and the
//! smallest angle of the changed triangles at least the angle limit (or, where the
//! refinement could not reach it, no lower than before). Boundary vertices and edges are
//! left exactly as refined: the fatigue check reads stresses at the fillets' surface nodes,
//! whose convergence with h the boundary's resolution governs.
//!
//! Angles are compared through the squared sine of a triangle's smallest angle, which is
//! monotonic because that angle never exceeds 60 degrees.

use super::CornerNumbering;

/// Edges shorter than this fraction of h are collapsed where the result passes the checks.
const COLLAPSE_FRACTION: f64 = 0.75;
/// Upper bound on the rounds of collapses, each followed by flips and smoothing.
const MAX_ROUNDS: usize = 10;
/// Smoothing sweeps after the last round.
const FINAL_SMOOTHING_SWEEPS: usize = 3;

/// The limits every changed triangle keeps.
#[derive(Clone, Copy, Debug)]
pub(super) struct Limits {
    pub max_edge: f64,
    pub max_area: f64,
    pub min_angle_deg: f64,
}

/// The triangles around each vertex, in one array.
struct Stars {
    start: Vec<usize>,
    triangles: Vec<usize>,
}

impl Stars {
    fn of(&self, v: usize) -> &[usize] {
        &self.triangles[self.start[v]..self.start[v + 1]]
    }
}

struct Triangulation {
    points: Vec<[f64; 2]>,
    /// Whether each vertex is interior (boundary vertices never change).
    interior: Vec<bool>,
    /// Counter-clockwise corner triples; `None` once removed.
    triangles: Vec<Option<[usize; 3]>>,
    max_edge_squared: f64,
    max_area: f64,
    /// Squared sine of the angle limit.
    min_quality: f64,
}

/// Improves the triangles (corner coordinates, any orientation) of a region.
pub(super) fn improve(triangles: &[[[f64; 2]; 3]], limits: Limits) -> Vec<[[f64; 2]; 3]> {
    let mut mesh = Triangulation::new(triangles, limits);
    let short = COLLAPSE_FRACTION * limits.max_edge;
    for _ in 0..MAX_ROUNDS {
        let collapsed = mesh.collapse_short_edges(short);
        while mesh.flip_edges() > 0 {}
        mesh.smooth();
        if collapsed == 0 {
            break;
        }
    }
    for _ in 0..FINAL_SMOOTHING_SWEEPS {
        mesh.smooth();
        while mesh.flip_edges() > 0 {}
    }
    mesh.triangles
        .iter()
        .flatten()
        .map(|t| t.map(|i| mesh.points[i]))
        .collect()
}

fn signed_area(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
}

fn length_squared(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// Squared sine of the smallest angle (the one opposite the shortest edge); negative for
/// a clockwise triangle.
fn quality(p: [[f64; 2]; 3]) -> f64 {
    let area = signed_area(p[0], p[1], p[2]);
    let mut l = [
        length_squared(p[0], p[1]),
        length_squared(p[1], p[2]),
        length_squared(p[2], p[0]),
    ];
    l.sort_by(f64::total_cmp);
    let sine_squared = 4.0 * area * area / (l[1] * l[2]);
    if area > 0.0 { sine_squared } else { -1.0 }
}

/// Sorted, deduplicated.
fn sorted(mut v: Vec<usize>) -> Vec<usize> {
    v.sort_unstable();
    v.dedup();
    v
}

impl Triangulation {
    fn new(triangles: &[[[f64; 2]; 3]], limits: Limits) -> Self {
        let corners = CornerNumbering::of(triangles);
        let mut interior = vec![true; corners.points.len()];
        for (&(a, b), &count) in &corners.edge_count {
            if count == 1 {
                interior[a] = false;
                interior[b] = false;
            }
        }
        Self {
            points: corners.points,
            interior,
            triangles: corners.triangles.into_iter().map(Some).collect(),
            max_edge_squared: limits.max_edge * limits.max_edge,
            max_area: limits.max_area,
            min_quality: limits.min_angle_deg.to_radians().sin().powi(2),
        }
    }

    fn corners(&self, t: usize) -> [usize; 3] {
        self.triangles[t].expect("live triangle")
    }

    fn quality_of(&self, c: [usize; 3]) -> f64 {
        quality(c.map(|i| self.points[i]))
    }

    /// The triangles around each vertex.
    fn stars(&self) -> Stars {
        let mut start = vec![0usize; self.points.len() + 1];
        for c in self.triangles.iter().flatten() {
            for &v in c {
                start[v + 1] += 1;
            }
        }
        for v in 0..self.points.len() {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut triangles = vec![0usize; start[self.points.len()]];
        for (t, corners) in self.triangles.iter().enumerate() {
            if let Some(c) = corners {
                for &v in c {
                    triangles[fill[v]] = t;
                    fill[v] += 1;
                }
            }
        }
        Stars { start, triangles }
    }

    /// The vertices joined to `v` by an edge of its star.
    fn neighbours(&self, v: usize, star: &[usize]) -> Vec<usize> {
        sorted(
            star.iter()
                .flat_map(|&t| self.corners(t))
                .filter(|&w| w != v)
                .collect(),
        )
    }

    /// Whether a triangle with corners at `p` keeps the limits; `floor` is the quality it
    /// must reach where the limit itself was not reached before.
    fn acceptable(&self, p: [[f64; 2]; 3], floor: f64) -> bool {
        let area = signed_area(p[0], p[1], p[2]);
        area > 0.0
            && area <= self.max_area
            && (0..3).all(|k| length_squared(p[k], p[(k + 1) % 3]) <= self.max_edge_squared)
            && quality(p) >= floor.min(self.min_quality)
    }

    fn worst_quality(&self, triangles: &[usize]) -> f64 {
        triangles
            .iter()
            .map(|&t| self.quality_of(self.corners(t)))
            .fold(f64::INFINITY, f64::min)
    }

    /// One pass over the edges between interior vertices shorter than `short`, shortest
    /// first; a vertex takes part in at most one collapse per pass. Returns the number of
    /// collapses.
    fn collapse_short_edges(&mut self, short: f64) -> usize {
        let stars = self.stars();
        let mut edges: Vec<(f64, usize, usize)> = Vec::new();
        for c in self.triangles.iter().flatten() {
            for k in 0..3 {
                let (a, b) = (c[k], c[(k + 1) % 3]);
                let l = length_squared(self.points[a], self.points[b]);
                // Such an edge lies inside, so it appears twice: keep one copy.
                if l < short * short && a < b && self.interior[a] && self.interior[b] {
                    edges.push((l, a, b));
                }
            }
        }
        edges.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut touched = vec![false; self.points.len()];
        let mut collapses = 0;
        for (_, a, b) in edges {
            if touched[a] || touched[b] {
                continue;
            }
            for (removed, kept) in [(a, b), (b, a)] {
                if let Some(changed) = self.try_collapse(removed, kept, &stars) {
                    for t in changed {
                        for v in self.corners(t) {
                            touched[v] = true;
                        }
                    }
                    touched[removed] = true;
                    collapses += 1;
                    break;
                }
            }
        }
        collapses
    }

    /// Whether live triangle `t` has the directed edge `a -> b`.
    fn shares(&self, t: usize, a: usize, b: usize) -> bool {
        self.triangles[t].is_some_and(|c| (0..3).any(|k| c[k] == a && c[(k + 1) % 3] == b))
    }

    /// Merges interior vertex `removed` into interior vertex `kept` if the result passes the
    /// checks; `kept` may stay or move to the edge's midpoint or to the mean of the merged
    /// neighbours. Returns the triangles that changed.
    fn try_collapse(&mut self, removed: usize, kept: usize, stars: &Stars) -> Option<Vec<usize>> {
        let shared: Vec<usize> = stars
            .of(removed)
            .iter()
            .copied()
            .filter(|&t| self.corners(t).contains(&kept))
            .collect();
        if shared.len() != 2 {
            return None;
        }
        // Link condition: the two vertices share no neighbour but the apexes of the shared
        // triangles, so the collapse folds nothing.
        let removed_ring = self.neighbours(removed, stars.of(removed));
        let kept_ring = self.neighbours(kept, stars.of(kept));
        let common = removed_ring
            .iter()
            .filter(|w| kept_ring.binary_search(w).is_ok())
            .count();
        if common != shared.len() {
            return None;
        }
        let moved = sorted(
            stars
                .of(removed)
                .iter()
                .chain(stars.of(kept))
                .copied()
                .filter(|t| !shared.contains(t))
                .collect(),
        );
        let floor = self
            .worst_quality(stars.of(removed))
            .min(self.worst_quality(stars.of(kept)));
        let (pa, pb) = (self.points[removed], self.points[kept]);
        let ring: Vec<usize> = sorted(
            removed_ring
                .iter()
                .chain(&kept_ring)
                .copied()
                .filter(|&w| w != removed && w != kept)
                .collect(),
        );
        let n = ring.len() as f64;
        let ring_mean = ring.iter().fold([0.0, 0.0], |s, &w| {
            [s[0] + self.points[w][0] / n, s[1] + self.points[w][1] / n]
        });
        let targets = [
            pb,
            [0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1])],
            ring_mean,
        ];
        let place = |i: usize, target: [f64; 2]| {
            if i == removed || i == kept {
                target
            } else {
                self.points[i]
            }
        };
        let target = targets.into_iter().find(|&target| {
            moved
                .iter()
                .all(|&t| self.acceptable(self.corners(t).map(|i| place(i, target)), floor))
        })?;
        for &t in &shared {
            self.triangles[t] = None;
        }
        for &t in &moved {
            let c = self.corners(t).map(|i| if i == removed { kept } else { i });
            self.triangles[t] = Some(c);
        }
        self.points[kept] = target;
        Some(moved)
    }

    /// Flips interior edges where the two new triangles have a larger smallest angle than
    /// the two old ones. Returns the number of flips.
    fn flip_edges(&mut self) -> usize {
        let stars = self.stars();
        // The quality of every triangle the pass has not changed (the points stay put).
        let qualities: Vec<f64> = self
            .triangles
            .iter()
            .map(|c| c.map_or(0.0, |c| self.quality_of(c)))
            .collect();
        let mut touched = vec![false; self.triangles.len()];
        let mut flips = 0;
        for t in 0..self.triangles.len() {
            let Some(c) = self.triangles[t] else { continue };
            for k in 0..3 {
                if touched[t] {
                    break;
                }
                let (a, b, apex) = (c[k], c[(k + 1) % 3], c[(k + 2) % 3]);
                // The untouched triangle across a -> b (unchanged since the stars were made).
                let Some(&u) = stars
                    .of(a)
                    .iter()
                    .find(|&&u| u != t && !touched[u] && self.shares(u, b, a))
                else {
                    continue;
                };
                let other = self.corners(u);
                let d = other
                    .into_iter()
                    .find(|&w| w != a && w != b)
                    .expect("triangle apex");
                let new = [[apex, a, d], [d, b, apex]];
                let before = qualities[t].min(qualities[u]);
                let after = self.quality_of(new[0]).min(self.quality_of(new[1]));
                if after > before * (1.0 + 1e-9)
                    && new
                        .iter()
                        .all(|&n| self.acceptable(n.map(|i| self.points[i]), before))
                {
                    self.triangles[t] = Some(new[0]);
                    self.triangles[u] = Some(new[1]);
                    touched[t] = true;
                    touched[u] = true;
                    flips += 1;
                }
            }
        }
        flips
    }

    /// Moves each interior vertex to the mean of its neighbours where that does not lower
    /// the smallest angle around it.
    fn smooth(&mut self) {
        let stars = self.stars();
        for v in 0..self.points.len() {
            if !self.interior[v] || stars.of(v).is_empty() {
                continue;
            }
            let ring = self.neighbours(v, stars.of(v));
            let n = ring.len() as f64;
            let mean = ring.iter().fold([0.0, 0.0], |s, &w| {
                [s[0] + self.points[w][0] / n, s[1] + self.points[w][1] / n]
            });
            let before = self.worst_quality(stars.of(v));
            let old = self.points[v];
            self.points[v] = mean;
            let keeps = stars.of(v).iter().all(|&t| {
                let p = self.corners(t).map(|i| self.points[i]);
                self.acceptable(p, before) && quality(p) >= before
            });
            if !keeps {
                self.points[v] = old;
            }
        }
    }
}

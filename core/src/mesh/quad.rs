//! Quadrilateral-dominant meshes (thesis 3.5.2.2: SOLID273 elements are 8-node
//! quadrilaterals on the section plane, with triangles only where the region is irregular).
//! Seeds on a square lattice of spacing h give, after the constrained Delaunay refinement,
//! pairs of right triangles; pairs that form a convex quadrilateral with every side at most
//! h and every corner angle within `MAX_CORNER_DEVIATION_DEG` of 90 degrees are merged,
//! the best shaped first. Triangles left unpaired keep the refinement's quality; the
//! diagonals of the lattice are longer than h, so a left-over triangle with an edge longer
//! than h has it split at its midpoint, with its neighbour across (also left over: merged
//! sides are at most h and boundary pieces are too) until no element edge exceeds h.

use super::CornerNumbering;
use std::collections::HashMap;

/// Largest deviation of a merged quadrilateral's corner angle from 90 degrees.
const MAX_CORNER_DEVIATION_DEG: f64 = 45.0;

/// Corner coordinates of the elements of a quadrilateral-dominant mesh, counter-clockwise.
pub(super) struct CornerSoup {
    pub quadrilaterals: Vec<[[f64; 2]; 4]>,
    pub triangles: Vec<[[f64; 2]; 3]>,
}

/// The interior angle at corner `b` of the path a -> b -> c [degrees], for a
/// counter-clockwise polygon (above 180 for a reflex corner).
fn corner_angle_deg(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let (u, v) = ([a[0] - b[0], a[1] - b[1]], [c[0] - b[0], c[1] - b[1]]);
    let cross = v[0] * u[1] - v[1] * u[0];
    let dot = u[0] * v[0] + u[1] * v[1];
    let angle = cross.atan2(dot).to_degrees();
    if angle < 0.0 { angle + 360.0 } else { angle }
}

fn length(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// The largest deviation of a counter-clockwise quadrilateral's corner angles from 90
/// degrees, or `None` when a side is longer than `max_edge` or a corner is reflex or too
/// sharp.
fn quadrilateral_deviation(p: [[f64; 2]; 4], max_edge: f64) -> Option<f64> {
    let mut worst: f64 = 0.0;
    for k in 0..4 {
        if length(p[k], p[(k + 1) % 4]) > max_edge {
            return None;
        }
        let angle = corner_angle_deg(p[(k + 3) % 4], p[k], p[(k + 1) % 4]);
        worst = worst.max((angle - 90.0).abs());
    }
    (worst <= MAX_CORNER_DEVIATION_DEG).then_some(worst)
}

/// Merges pairs of the triangles (any orientation) into quadrilaterals and splits the long
/// edges of those left over; every side of the result is at most `max_edge`.
pub(super) fn merge_into_quadrilaterals(soup: &[[[f64; 2]; 3]], max_edge: f64) -> CornerSoup {
    let corners = CornerNumbering::of(soup);
    let points = corners.points;
    let triangles = corners.triangles;
    // The two triangles of every interior edge.
    let mut sides: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
    for (t, ids) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (ids[k], ids[(k + 1) % 3]);
            sides.entry((a.min(b), a.max(b))).or_default().push(t);
        }
    }
    let mut candidates: Vec<(f64, usize, usize, [usize; 4])> = Vec::new();
    for (&(a, b), around) in &sides {
        if let &[t1, t2] = around.as_slice() {
            let (first, second) = (triangles[t1], triangles[t2]);
            // `first` runs through the edge as p -> q, its third corner is c; `second`
            // has the third corner d on the other side: the quadrilateral is p, d, q, c.
            let k = (0..3)
                .find(|&k| {
                    let (p, q) = (first[k], first[(k + 1) % 3]);
                    (p.min(q), p.max(q)) == (a, b)
                })
                .expect("the edge belongs to the triangle");
            let (p, q, c) = (first[k], first[(k + 1) % 3], first[(k + 2) % 3]);
            let d = *second
                .iter()
                .find(|&&v| v != p && v != q)
                .expect("two triangles on an edge have distinct third corners");
            let quad = [p, d, q, c];
            if let Some(deviation) = quadrilateral_deviation(quad.map(|i| points[i]), max_edge) {
                candidates.push((deviation, t1.min(t2), t1.max(t2), quad));
            }
        }
    }
    candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut used = vec![false; triangles.len()];
    let mut quadrilaterals = Vec::new();
    for (_, t1, t2, quad) in candidates {
        if !used[t1] && !used[t2] {
            used[t1] = true;
            used[t2] = true;
            quadrilaterals.push(quad.map(|i| points[i]));
        }
    }
    let left: Vec<[[f64; 2]; 3]> = triangles
        .iter()
        .zip(&used)
        .filter(|(_, used)| !**used)
        .map(|(ids, _)| ids.map(|i| points[i]))
        .collect();
    CornerSoup {
        quadrilaterals,
        triangles: split_long_edges(left, max_edge),
    }
}

/// Splits, longest first, every edge longer than `max_edge` of the counter-clockwise
/// triangles at its midpoint, in both triangles that share it.
fn split_long_edges(mut triangles: Vec<[[f64; 2]; 3]>, max_edge: f64) -> Vec<[[f64; 2]; 3]> {
    let key = |p: [f64; 2]| (p[0].to_bits(), p[1].to_bits());
    loop {
        let mut longest: Option<(f64, [f64; 2], [f64; 2])> = None;
        for t in &triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let l = length(a, b);
                let (a, b) = if key(a) < key(b) { (a, b) } else { (b, a) };
                if l > max_edge && longest.is_none_or(|(best, ..)| l > best) {
                    longest = Some((l, a, b));
                }
            }
        }
        let Some((_, a, b)) = longest else {
            return triangles;
        };
        let m = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        let mut split = Vec::with_capacity(triangles.len() + 2);
        for t in triangles {
            let k = (0..3).find(|&k| {
                let (p, q) = (key(t[k]), key(t[(k + 1) % 3]));
                (p == key(a) && q == key(b)) || (p == key(b) && q == key(a))
            });
            match k {
                Some(k) => {
                    let (p, q, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                    split.push([p, m, c]);
                    split.push([m, q, c]);
                }
                None => split.push(t),
            }
        }
        triangles = split;
    }
}

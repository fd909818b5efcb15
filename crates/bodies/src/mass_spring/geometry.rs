//! The network's layout: random node positions with a minimum spacing, their Delaunay
//! triangulation (Bowyer–Watson; de Berg et al., *Computational Geometry*, 3rd ed., §9.3) and
//! their convex hull (Andrew's monotone chain), as Hauser et al. 2011 §4 build their networks.

use somalab_core::{Error, Rng};

/// A point in the plane, m.
pub type P2 = [f64; 2];

/// `n` points uniform in the square [0, size]², each at least `spacing` from the others
/// (rejection sampling; gives up with an error after many misses).
pub fn scatter(n: usize, size: f64, spacing: f64, rng: &mut Rng) -> Result<Vec<P2>, Error> {
    let mut pts: Vec<P2> = Vec::with_capacity(n);
    let mut tries = 0usize;
    while pts.len() < n {
        tries += 1;
        if tries > 10_000 * n {
            return Err(Error::BadValue {
                key: "body.nodes".into(),
                value: n.to_string(),
                expected: format!(
                    "fewer nodes: {} of them do not fit {spacing:.3} m apart in a {size} m square",
                    n
                ),
            });
        }
        let p = [size * rng.uniform(), size * rng.uniform()];
        if pts
            .iter()
            .all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) >= spacing)
        {
            pts.push(p);
        }
    }
    Ok(pts)
}

/// Twice the signed area of the triangle (a, b, c): > 0 when counter-clockwise.
fn orient(a: P2, b: P2, c: P2) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether `p` lies strictly inside the circumcircle of the counter-clockwise triangle (a, b, c).
fn in_circumcircle(a: P2, b: P2, c: P2, p: P2) -> bool {
    let (ax, ay) = (a[0] - p[0], a[1] - p[1]);
    let (bx, by) = (b[0] - p[0], b[1] - p[1]);
    let (cx, cy) = (c[0] - p[0], c[1] - p[1]);
    let det = (ax * ax + ay * ay) * (bx * cy - cx * by) - (bx * bx + by * by) * (ax * cy - cx * ay)
        + (cx * cx + cy * cy) * (ax * by - bx * ay);
    det > 0.0
}

/// The Delaunay triangles of `pts` (indices, counter-clockwise), by Bowyer–Watson insertion into a
/// super-triangle that holds every point.
pub fn delaunay(pts: &[P2]) -> Vec<[usize; 3]> {
    let n = pts.len();
    if n < 3 {
        return Vec::new();
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
    let mid = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let mut all = pts.to_vec();
    all.push([mid[0] - 20.0 * span, mid[1] - span]);
    all.push([mid[0] + 20.0 * span, mid[1] - span]);
    all.push([mid[0], mid[1] + 20.0 * span]);
    let mut tris: Vec<[usize; 3]> = vec![[n, n + 1, n + 2]];
    for i in 0..n {
        let p = all[i];
        let (bad, good): (Vec<[usize; 3]>, Vec<[usize; 3]>) = tris
            .into_iter()
            .partition(|t| in_circumcircle(all[t[0]], all[t[1]], all[t[2]], p));
        // The cavity's boundary: edges of exactly one bad triangle.
        let mut edges: Vec<[usize; 2]> = Vec::new();
        for t in &bad {
            for e in [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]] {
                let shared = bad.iter().any(|u| {
                    u != t && [[u[0], u[1]], [u[1], u[2]], [u[2], u[0]]].contains(&[e[1], e[0]])
                });
                if !shared {
                    edges.push(e);
                }
            }
        }
        tris = good;
        for e in edges {
            tris.push([e[0], e[1], i]);
        }
    }
    tris.retain(|t| t.iter().all(|&v| v < n));
    // Sliver triangles of collinear points carry no area; keep only proper ones.
    tris.retain(|t| orient(pts[t[0]], pts[t[1]], pts[t[2]]).abs() > 1e-12);
    tris
}

/// The distinct edges of the triangles, each as (smaller index, larger), sorted.
pub fn edges(tris: &[[usize; 3]]) -> Vec<[usize; 2]> {
    let mut e: Vec<[usize; 2]> = tris
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    e.sort_unstable();
    e.dedup();
    e
}

/// Indices of the convex hull's vertices, counter-clockwise (collinear points on it left out).
pub fn convex_hull(pts: &[P2]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..pts.len()).collect();
    idx.sort_by(|&a, &b| {
        pts[a][0]
            .total_cmp(&pts[b][0])
            .then(pts[a][1].total_cmp(&pts[b][1]))
    });
    if idx.len() < 3 {
        return idx;
    }
    let mut hull: Vec<usize> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let order: Box<dyn Iterator<Item = &usize>> = if pass == 0 {
            Box::new(idx.iter())
        } else {
            Box::new(idx.iter().rev())
        };
        for &i in order {
            while hull.len() >= start + 2
                && orient(pts[hull[hull.len() - 2]], pts[hull[hull.len() - 1]], pts[i]) <= 0.0
            {
                hull.pop();
            }
            hull.push(i);
        }
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(n: usize, seed: u64) -> Vec<P2> {
        scatter(n, 1.0, 0.5 / (n as f64).sqrt(), &mut Rng::derive(seed, 1)).unwrap()
    }

    #[test]
    fn no_point_lies_inside_any_delaunay_circumcircle() {
        for seed in 1..6 {
            let pts = layout(25, seed);
            let tris = delaunay(&pts);
            for t in &tris {
                let (a, b, c) = (pts[t[0]], pts[t[1]], pts[t[2]]);
                assert!(orient(a, b, c) > 0.0, "counter-clockwise");
                for (i, p) in pts.iter().enumerate() {
                    if !t.contains(&i) {
                        assert!(!in_circumcircle(a, b, c, *p), "seed {seed}: {i} in {t:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_triangulation_has_eulers_counts() {
        // A triangulation of n points with h on the hull has 2n − 2 − h triangles and
        // 3n − 3 − h edges (Euler's formula for planar graphs).
        for seed in 1..6 {
            let pts = layout(30, seed);
            let h = convex_hull(&pts).len();
            let tris = delaunay(&pts);
            assert_eq!(tris.len(), 2 * 30 - 2 - h, "seed {seed}");
            assert_eq!(edges(&tris).len(), 3 * 30 - 3 - h, "seed {seed}");
        }
    }

    #[test]
    fn the_hull_holds_every_point() {
        let pts = layout(40, 7);
        let hull = convex_hull(&pts);
        for k in 0..hull.len() {
            let (a, b) = (pts[hull[k]], pts[hull[(k + 1) % hull.len()]]);
            for p in &pts {
                assert!(orient(a, b, *p) >= -1e-12);
            }
        }
    }

    #[test]
    fn points_keep_their_spacing_and_too_many_are_refused() {
        let pts = layout(20, 3);
        for i in 0..pts.len() {
            for j in 0..i {
                let d = (pts[i][0] - pts[j][0]).hypot(pts[i][1] - pts[j][1]);
                assert!(d >= 0.5 / 20f64.sqrt());
            }
        }
        let e = scatter(50, 1.0, 0.5, &mut Rng::derive(1, 1)).unwrap_err();
        assert!(e.to_string().contains("body.nodes"), "{e}");
    }
}

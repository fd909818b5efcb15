//! Path planning on a map's graph (review §6; docs/model/som.md §2.10): each node has a position `w_in`
//! (workspace or sensor space) and the graph comes from a SOM lattice or TRN/ITM edges.
//! Greedy neighbour descent (Zeller et al., eq. 17) and diffusion (Ritter & Schulten; Zeller
//! et al., eq. 18) with obstacle nodes removed; and the SO-BoS potential field with a VITE
//! virtual target (Morasso & Sanguineti, eqs. 19–20) in [`vite`].

pub mod vite;

use std::collections::VecDeque;

/// An undirected graph over nodes with positions.
#[derive(Debug, Clone, PartialEq)]
pub struct MapGraph {
    /// Node positions, `n × dim` row-major.
    pub positions: Vec<f64>,
    /// Position dimension.
    pub dim: usize,
    /// Adjacency lists (kept symmetric).
    pub neighbours: Vec<Vec<usize>>,
    /// Nodes removed by obstacles.
    pub blocked: Vec<bool>,
}

/// Why a planner found no path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PlanError {
    /// Greedy descent reached a node with no unvisited neighbour closer to the goal.
    Stuck {
        /// Nodes visited before getting stuck.
        visited: Vec<usize>,
    },
    /// The start cannot reach the goal (diffusion found no ascent).
    Disconnected,
    /// Start or goal is blocked by an obstacle.
    Blocked,
}

impl std::fmt::Display for PlanError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlanError::Stuck { visited } => {
                write!(f, "greedy descent stuck after {} nodes", visited.len())
            }
            PlanError::Disconnected => write!(f, "the start is not connected to the goal"),
            PlanError::Blocked => write!(f, "start or goal lies inside an obstacle"),
        }
    }
}

impl MapGraph {
    /// A graph with the given positions and undirected edges.
    pub fn new(positions: Vec<f64>, dim: usize, edges: &[(usize, usize)]) -> Self {
        let n = positions.len() / dim;
        let mut neighbours = vec![Vec::new(); n];
        for &(a, b) in edges {
            if a != b && !neighbours[a].contains(&b) {
                neighbours[a].push(b);
                neighbours[b].push(a);
            }
        }
        Self {
            positions,
            dim,
            neighbours,
            blocked: vec![false; n],
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.blocked.len()
    }

    /// True without nodes.
    pub fn is_empty(&self) -> bool {
        self.blocked.is_empty()
    }

    /// Position of node `i`.
    pub fn position(&self, i: usize) -> &[f64] {
        &self.positions[i * self.dim..(i + 1) * self.dim]
    }

    fn dist(&self, i: usize, j: usize) -> f64 {
        self.position(i)
            .iter()
            .zip(self.position(j))
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt()
    }

    /// Blocks every node for which `inside(position)` holds.
    pub fn block(&mut self, inside: impl Fn(&[f64]) -> bool) {
        for i in 0..self.len() {
            if inside(self.position(i)) {
                self.blocked[i] = true;
            }
        }
    }

    /// Open neighbours of `i`.
    fn open(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        self.neighbours[i]
            .iter()
            .copied()
            .filter(|&j| !self.blocked[j])
    }

    /// Greedy neighbour descent: step to the unvisited open neighbour closest to the goal,
    /// while it is closer than the current node; at most `max_steps` moves.
    pub fn greedy(
        &self,
        start: usize,
        goal: usize,
        max_steps: usize,
    ) -> Result<Vec<usize>, PlanError> {
        if self.blocked[start] || self.blocked[goal] {
            return Err(PlanError::Blocked);
        }
        let mut path = vec![start];
        let mut visited = vec![false; self.len()];
        visited[start] = true;
        let mut here = start;
        while here != goal && path.len() <= max_steps {
            let next = self
                .open(here)
                .filter(|&j| !visited[j])
                .min_by(|&a, &b| self.dist(a, goal).total_cmp(&self.dist(b, goal)));
            match next {
                Some(j) if self.dist(j, goal) < self.dist(here, goal) => {
                    visited[j] = true;
                    path.push(j);
                    here = j;
                }
                _ => return Err(PlanError::Stuck { visited: path }),
            }
        }
        if here == goal {
            Ok(path)
        } else {
            Err(PlanError::Stuck { visited: path })
        }
    }

    /// The diffusion field: `f_goal = 1`, `f_i ← Σ_{j∈F_i} f_j / (N_i + 1)` (Jacobi sweeps until
    /// the largest relative change is below 1e-9, and at least as many sweeps as nodes on a
    /// shortest path could need). Blocked nodes hold 0.
    pub fn diffusion_field(&self, goal: usize) -> Vec<f64> {
        let n = self.len();
        let mut f = vec![0.0; n];
        f[goal] = 1.0;
        let mut next = f.clone();
        for sweep in 0..100_000 {
            let mut change: f64 = 0.0;
            for i in 0..n {
                if i == goal || self.blocked[i] {
                    continue;
                }
                let (mut s, mut k) = (0.0, 0usize);
                for j in self.open(i) {
                    s += f[j];
                    k += 1;
                }
                next[i] = s / (k as f64 + 1.0);
                if next[i] > 0.0 {
                    change = change.max((next[i] - f[i]).abs() / next[i]);
                }
            }
            std::mem::swap(&mut f, &mut next);
            if sweep > n.min(2000) && change < 1e-9 {
                break;
            }
        }
        f
    }

    /// Diffusion planning: ascend the field from `start`.
    pub fn diffusion(&self, start: usize, goal: usize) -> Result<Vec<usize>, PlanError> {
        if self.blocked[start] || self.blocked[goal] {
            return Err(PlanError::Blocked);
        }
        let f = self.diffusion_field(goal);
        let mut path = vec![start];
        let mut here = start;
        while here != goal {
            let best = self.open(here).max_by(|&a, &b| f[a].total_cmp(&f[b]));
            match best {
                Some(j) if f[j] > f[here] => {
                    path.push(j);
                    here = j;
                }
                _ => return Err(PlanError::Disconnected),
            }
            if path.len() > self.len() {
                return Err(PlanError::Disconnected);
            }
        }
        Ok(path)
    }

    /// Hop count of a shortest open path (breadth-first), for checking planners.
    pub fn shortest_hops(&self, start: usize, goal: usize) -> Option<usize> {
        let mut depth = vec![usize::MAX; self.len()];
        let mut queue = VecDeque::from([start]);
        depth[start] = 0;
        while let Some(i) = queue.pop_front() {
            if i == goal {
                return Some(depth[i]);
            }
            for j in self.open(i) {
                if depth[j] == usize::MAX {
                    depth[j] = depth[i] + 1;
                    queue.push_back(j);
                }
            }
        }
        None
    }

    /// Length of a node path through the positions.
    pub fn path_length(&self, path: &[usize]) -> f64 {
        path.windows(2).map(|w| self.dist(w[0], w[1])).sum()
    }
}

/// The graph of a `rows × cols` 4-connected grid with nodes at integer positions `(a, b)`.
pub fn grid(rows: usize, cols: usize) -> MapGraph {
    let mut positions = Vec::with_capacity(rows * cols * 2);
    let mut edges = Vec::new();
    for a in 0..rows {
        for b in 0..cols {
            positions.extend([a as f64, b as f64]);
            let i = a * cols + b;
            if a + 1 < rows {
                edges.push((i, i + cols));
            }
            if b + 1 < cols {
                edges.push((i, i + 1));
            }
        }
    }
    MapGraph::new(positions, 2, &edges)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/model/som.md §2.10's check: a 20×20 grid with a wall and a U-shaped pocket.
    fn maze() -> MapGraph {
        let mut g = grid(20, 20);
        g.block(|p| {
            let (a, b) = (p[0], p[1]);
            // A U opening towards the start (low a): bottom at a = 14, arms along b = 6 and 13.
            let u = (a == 14.0 && (6.0..=13.0).contains(&b))
                || ((b == 6.0 || b == 13.0) && (8.0..=14.0).contains(&a));
            // A wall at b = 3 with a gap at the top.
            let wall = b == 3.0 && a >= 2.0;
            u || wall
        });
        g
    }

    #[test]
    fn diffusion_finds_a_shortest_path_around_obstacles() {
        let g = maze();
        let (start, goal) = (10 * 20 + 9, 19 * 20 + 9); // inside the U, goal behind its bottom
        let path = g.diffusion(start, goal).unwrap();
        assert_eq!(path.len() - 1, g.shortest_hops(start, goal).unwrap());
        assert!(path.iter().all(|&i| !g.blocked[i]));
        for w in path.windows(2) {
            assert!(g.neighbours[w[0]].contains(&w[1]));
        }
    }

    #[test]
    fn greedy_gets_stuck_in_the_pocket_but_not_in_the_open() {
        let g = maze();
        let err = g.greedy(10 * 20 + 9, 19 * 20 + 9, 1000).unwrap_err();
        assert!(matches!(err, PlanError::Stuck { .. }));
        let free = grid(10, 10);
        let p = free.greedy(0, 99, 1000).unwrap();
        assert_eq!(p.len() - 1, 18);
    }

    #[test]
    fn disconnected_and_blocked_are_reported() {
        let mut g = grid(5, 5);
        g.block(|p| p[1] == 2.0);
        assert_eq!(g.diffusion(0, 4), Err(PlanError::Disconnected));
        assert_eq!(g.diffusion(2, 4), Err(PlanError::Blocked));
    }
}

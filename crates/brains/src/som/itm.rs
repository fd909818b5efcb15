//! The Instantaneous Topological Map (Jockusch & Ritter 1999; review §4.2; docs/model/som.md §2.5), made
//! for temporally correlated streams: nodes are inserted where a sample falls outside the Thales
//! sphere of the two nearest nodes and farther than `e_max` from the winner, and edges are cut
//! when the second-nearest node lies inside the Thales sphere of the winner and a neighbour.
//! Node ids are slots that stay stable when others are removed.

/// `z` lies strictly inside the Thales sphere with diameter `a b`: `(a − z)·(b − z) < 0`.
pub fn inside_thales(a: &[f64], b: &[f64], z: &[f64]) -> bool {
    a.iter()
        .zip(b)
        .zip(z)
        .map(|((a, b), z)| (a - z) * (b - z))
        .sum::<f64>()
        < 0.0
}

fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// An ITM.
#[derive(Debug, Clone)]
pub struct Itm {
    dim: usize,
    /// Insertion resolution e_max.
    pub e_max: f64,
    /// Winner adaptation rate ε (may be 0).
    pub epsilon: f64,
    nodes: Vec<Option<Vec<f64>>>,
    edges: Vec<Vec<usize>>,
    free: Vec<usize>,
    // Scratch copies so that a step allocates nothing once the map has grown.
    w1: Vec<f64>,
    w2: Vec<f64>,
    around: Vec<usize>,
}

impl Itm {
    /// An empty map; the first sample and the first one farther than `e_max` from it become
    /// two connected nodes.
    pub fn new(dim: usize, e_max: f64, epsilon: f64) -> Self {
        Self {
            dim,
            e_max,
            epsilon,
            nodes: Vec::new(),
            edges: Vec::new(),
            free: Vec::new(),
            w1: vec![0.0; dim],
            w2: vec![0.0; dim],
            around: Vec::new(),
        }
    }

    fn add_node(&mut self, w: &[f64]) -> usize {
        match self.free.pop() {
            Some(i) => {
                self.nodes[i] = Some(w.to_vec());
                self.edges[i].clear();
                i
            }
            None => {
                self.nodes.push(Some(w.to_vec()));
                self.edges.push(Vec::new());
                self.nodes.len() - 1
            }
        }
    }

    fn connect(&mut self, i: usize, j: usize) {
        if i != j && !self.edges[i].contains(&j) {
            self.edges[i].push(j);
            self.edges[j].push(i);
        }
    }

    fn disconnect(&mut self, i: usize, j: usize) {
        self.edges[i].retain(|&k| k != j);
        self.edges[j].retain(|&k| k != i);
    }

    fn remove_node(&mut self, i: usize) {
        for j in std::mem::take(&mut self.edges[i]) {
            self.edges[j].retain(|&k| k != i);
        }
        self.nodes[i] = None;
        self.free.push(i);
    }

    /// Live node ids.
    pub fn ids(&self) -> Vec<usize> {
        (0..self.nodes.len())
            .filter(|&i| self.nodes[i].is_some())
            .collect()
    }

    /// Node `i`'s reference vector.
    pub fn node(&self, i: usize) -> Option<&[f64]> {
        self.nodes.get(i)?.as_deref()
    }

    /// Neighbours of node `i`.
    pub fn neighbours(&self, i: usize) -> &[usize] {
        &self.edges[i]
    }

    fn two_nearest(&self, x: &[f64]) -> (usize, usize) {
        let mut best = [(f64::INFINITY, usize::MAX); 2];
        for (i, w) in self.nodes.iter().enumerate() {
            if let Some(w) = w {
                let d = dist2(w, x);
                if d < best[0].0 {
                    best[1] = best[0];
                    best[0] = (d, i);
                } else if d < best[1].0 {
                    best[1] = (d, i);
                }
            }
        }
        (best[0].1, best[1].1)
    }

    /// One ITM step for sample `x` (docs/model/som.md §2.5, steps 1–4).
    pub fn step(&mut self, x: &[f64]) {
        debug_assert_eq!(x.len(), self.dim);
        match self.nodes.len() - self.free.len() {
            // The first sample is the first node; the second node is the first sample farther
            // than e_max from it (the insertion rule with a single node), so that the start pair
            // is not removed at once by the ½ e_max rule.
            0 => {
                self.add_node(x);
                return;
            }
            1 => {
                let only = self.nodes.iter().position(Option::is_some).unwrap_or(0);
                let far = self
                    .node(only)
                    .is_some_and(|w| dist2(w, x).sqrt() > self.e_max);
                if far {
                    let n = self.add_node(x);
                    self.connect(n, only);
                }
                return;
            }
            _ => {}
        }
        let (m1, m2) = self.two_nearest(x);
        if self.epsilon > 0.0 {
            if let Some(w) = self.nodes[m1].as_mut() {
                for (wj, xj) in w.iter_mut().zip(x) {
                    *wj += self.epsilon * (xj - *wj);
                }
            }
        }
        self.connect(m1, m2);
        let (Some(a), Some(b)) = (self.nodes[m1].as_deref(), self.nodes[m2].as_deref()) else {
            return;
        };
        self.w1.copy_from_slice(a);
        self.w2.copy_from_slice(b);
        let (w1, w2) = (std::mem::take(&mut self.w1), std::mem::take(&mut self.w2));
        let mut around = std::mem::take(&mut self.around);
        around.clear();
        around.extend_from_slice(&self.edges[m1]);
        for &j in &around {
            if j == m2 {
                continue;
            }
            let inside = self.nodes[j]
                .as_deref()
                .is_some_and(|wj| inside_thales(&w1, wj, &w2));
            if inside {
                self.disconnect(m1, j);
                if self.edges[j].is_empty() {
                    self.remove_node(j);
                }
            }
        }
        let far = dist2(x, &w1).sqrt() > self.e_max;
        if !inside_thales(&w1, &w2, x) && far {
            let n = self.add_node(x);
            self.connect(n, m1);
        }
        if dist2(&w1, &w2).sqrt() < 0.5 * self.e_max && self.nodes[m2].is_some() {
            self.remove_node(m2);
        }
        self.w1 = w1;
        self.w2 = w2;
        self.around = around;
    }

    /// Number of connected components of the graph.
    pub fn components(&self) -> usize {
        let mut seen = vec![false; self.nodes.len()];
        let mut count = 0;
        for s in self.ids() {
            if seen[s] {
                continue;
            }
            count += 1;
            let mut stack = vec![s];
            seen[s] = true;
            while let Some(i) = stack.pop() {
                for &j in &self.edges[i] {
                    if !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        count
    }
}

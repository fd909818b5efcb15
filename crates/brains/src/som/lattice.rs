//! Map lattices (docs/model/som.md §1): rectangular, MiniSom-compatible hexagonal, optionally toroidal.

use somalab_core::Error;

/// The most nodes a lattice may have: 16 million (a 4000 × 4000 map), far beyond the maps of
/// the seed papers, and the size where indices and weights stay addressable on any machine.
pub const MAX_NODES: usize = 16_000_000;

/// Lattice geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topology {
    /// Square grid, `r_i = (a, b)`.
    Rectangular,
    /// Hexagonal grid in MiniSom's layout: `r_i = (a − ½·[(cols−1−b) even], b·√3/2)`.
    Hexagonal,
}

/// A `rows × cols` lattice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    /// Rows (MiniSom's `x`).
    pub rows: usize,
    /// Columns (MiniSom's `y`).
    pub cols: usize,
    /// Geometry.
    pub topology: Topology,
    /// Wrap both axes (a torus).
    pub toroidal: bool,
    /// Layers of a 3-D lattice (1 for a map); layers stack along a third axis at unit spacing
    /// and are never wrapped.
    pub layers: usize,
}

/// Row spacing of the hexagonal layout.
pub const HEX_Y: f64 = 0.866_025_403_784_438_6; // √3/2, as MiniSom's Y_HEX_CONV_FACTOR

impl Lattice {
    /// A checked lattice: at least one node; a hexagonal torus needs an even number of columns.
    pub fn new(
        rows: usize,
        cols: usize,
        topology: Topology,
        toroidal: bool,
    ) -> Result<Self, Error> {
        // Sizes are checked before anything is allocated (issue 18, class 1).
        if rows == 0 || cols == 0 {
            return Err(Error::BadValue {
                key: "rows × cols".into(),
                value: format!("{rows} × {cols}"),
                expected: "at least one row and one column".into(),
            });
        }
        if rows.checked_mul(cols).is_none_or(|n| n > MAX_NODES) {
            return Err(Error::BadValue {
                key: "rows × cols".into(),
                value: format!("{rows} × {cols}"),
                expected: format!("at most {MAX_NODES} nodes"),
            });
        }
        if toroidal && topology == Topology::Hexagonal && cols % 2 == 1 {
            return Err(Error::BadValue {
                key: "cols".into(),
                value: cols.to_string(),
                expected: "an even number of columns for a hexagonal torus".into(),
            });
        }
        Ok(Self {
            rows,
            cols,
            topology,
            toroidal,
            layers: 1,
        })
    }

    /// A rectangular 3-D lattice of `rows × cols × layers` nodes (the visuomotor lattices of
    /// Ritter, Martinetz & Schulten); node `i = l·rows·cols + a·cols + b`.
    pub fn new_3d(rows: usize, cols: usize, layers: usize) -> Result<Self, Error> {
        if layers == 0 {
            return Err(Error::BadValue {
                key: "layers".into(),
                value: "0".into(),
                expected: "at least one layer".into(),
            });
        }
        let mut l = Self::new(rows, cols, Topology::Rectangular, false)?;
        if (rows * cols)
            .checked_mul(layers)
            .is_none_or(|n| n > MAX_NODES)
        {
            return Err(Error::BadValue {
                key: "rows × cols × layers".into(),
                value: format!("{rows} × {cols} × {layers}"),
                expected: format!("at most {MAX_NODES} nodes"),
            });
        }
        l.layers = layers;
        Ok(l)
    }

    /// Layer of node `i`.
    pub fn layer(&self, i: usize) -> usize {
        i / (self.rows * self.cols)
    }

    /// Layer difference `l_i − l_c`.
    pub fn layer_delta(&self, i: usize, c: usize) -> f64 {
        self.layer(i) as f64 - self.layer(c) as f64
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.rows * self.cols * self.layers
    }

    /// True for a lattice without nodes (never, once checked).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Grid indices `(a, b)` of node `i` within its layer.
    pub fn index(&self, i: usize) -> (usize, usize) {
        let i = i % (self.rows * self.cols);
        (i / self.cols, i % self.cols)
    }

    /// Euclidean lattice coordinates `r_i`.
    pub fn coords(&self, i: usize) -> (f64, f64) {
        let (a, b) = self.index(i);
        match self.topology {
            Topology::Rectangular => (a as f64, b as f64),
            Topology::Hexagonal => {
                let shift = if (self.cols - 1 - b) % 2 == 0 {
                    0.5
                } else {
                    0.0
                };
                (a as f64 - shift, b as f64 * HEX_Y)
            }
        }
    }

    /// Per-axis coordinate differences `r_i − r_c`, wrapped on a torus.
    pub fn delta(&self, i: usize, c: usize) -> (f64, f64) {
        let (xi, yi) = self.coords(i);
        let (xc, yc) = self.coords(c);
        let (mut dx, mut dy) = (xi - xc, yi - yc);
        if self.toroidal {
            let px = self.rows as f64;
            let py = match self.topology {
                Topology::Rectangular => self.cols as f64,
                Topology::Hexagonal => self.cols as f64 * HEX_Y,
            };
            dx -= px * (dx / px).round();
            dy -= py * (dy / py).round();
        }
        (dx, dy)
    }

    /// Per-axis grid-index differences `(a_i − a_c, b_i − b_c)`, wrapped on a torus.
    pub fn index_delta(&self, i: usize, c: usize) -> (f64, f64) {
        let (ai, bi) = self.index(i);
        let (ac, bc) = self.index(c);
        let (mut da, mut db) = (ai as f64 - ac as f64, bi as f64 - bc as f64);
        if self.toroidal {
            da -= self.rows as f64 * (da / self.rows as f64).round();
            db -= self.cols as f64 * (db / self.cols as f64).round();
        }
        (da, db)
    }

    /// Lattice distance ‖r_i − r_c‖ (layers included).
    pub fn distance(&self, i: usize, c: usize) -> f64 {
        let (dx, dy) = self.delta(i, c);
        let dl = self.layer_delta(i, c);
        (dx * dx + dy * dy + dl * dl).sqrt()
    }
}

/// Which nodes count as neighbours for the topographic error (docs/model/som.md §6.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Adjacency {
    /// Rectangular 4-connectivity (lattice distance 1).
    Four,
    /// Rectangular 8-connectivity (distance ≤ √2), MiniSom's rectangular TE.
    Eight,
    /// Hexagonal 6-neighbourhood (distance 1), MiniSom's hexagonal TE.
    Hex,
}

impl Lattice {
    /// Whether nodes `i` and `j` are neighbours under `adj`.
    pub fn adjacent(&self, i: usize, j: usize, adj: Adjacency) -> bool {
        let d = self.distance(i, j);
        match adj {
            Adjacency::Four | Adjacency::Hex => (d - 1.0).abs() <= 1e-8 + 1e-5,
            Adjacency::Eight => d > 0.0 && d <= 1.42,
        }
    }

    /// The natural adjacency of the lattice: 8 for rectangular (MiniSom's), 6 for hexagonal.
    pub fn default_adjacency(&self) -> Adjacency {
        match self.topology {
            Topology::Rectangular => Adjacency::Eight,
            Topology::Hexagonal => Adjacency::Hex,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hexagonal_nodes_have_six_neighbours_at_unit_distance() {
        let l = Lattice::new(7, 6, Topology::Hexagonal, false).unwrap();
        // An interior node.
        let c = 3 * 6 + 2;
        let n = (0..l.len())
            .filter(|&j| j != c && l.adjacent(c, j, Adjacency::Hex))
            .count();
        assert_eq!(n, 6);
        // The last hex row (b = cols−1) is shifted by −½ (MiniSom's `_xx[::-2] -= 0.5`).
        assert_eq!(l.coords(5), (-0.5, 5.0 * HEX_Y));
        assert_eq!(l.coords(4), (0.0, 4.0 * HEX_Y));
    }

    #[test]
    fn torus_wraps() {
        let l = Lattice::new(5, 4, Topology::Rectangular, true).unwrap();
        assert!((l.distance(0, 4 * 4) - 1.0).abs() < 1e-12); // (0,0) and (4,0)
        assert!(Lattice::new(0, 3, Topology::Rectangular, false).is_err());
        assert!(Lattice::new(4, 3, Topology::Hexagonal, true).is_err());
    }

    #[test]
    fn rectangular_adjacency_conventions() {
        let l = Lattice::new(3, 3, Topology::Rectangular, false).unwrap();
        assert!(l.adjacent(4, 1, Adjacency::Four));
        assert!(!l.adjacent(4, 0, Adjacency::Four));
        assert!(l.adjacent(4, 0, Adjacency::Eight));
        assert!(!l.adjacent(0, 8, Adjacency::Eight));
    }
}

//! The Cartesian → muscle-pressure mapping (docs/model/reservoir.md §3, reconstructing [E18]'s missing
//! Fig. 5): muscle i at φᵢ ∈ {90°, 210°, 330°} needs a contraction proportional to the
//! projection uᵢ = x cos φᵢ + y sin φᵢ; the pressures are shifted, scaled and clipped into
//! [p_min, p_max]. The clipping is part of the system.

use somalab_core::Error;

/// Muscle angles φᵢ, degrees.
pub const ANGLES_DEG: [f64; 3] = [90.0, 210.0, 330.0];

/// Which reconstruction of the mapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapKind {
    /// A1: Mᵢ = p_mid + g (Δp/2) uᵢ (the default; mean pressure independent of direction).
    Projection,
    /// A2: Mᵢ = p_min + g Δp max(0, uᵢ) (at most two muscles work).
    Rectified,
    /// A3: Mᵢ = p_min + g Δp (uᵢ − minⱼ uⱼ)/√3 (one muscle always at p_min).
    MinShift,
}

impl MapKind {
    /// `a1`/`projection`, `a2`/`rectified`, `a3`/`min_shift`.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        Ok(match name {
            "a1" | "projection" => MapKind::Projection,
            "a2" | "rectified" => MapKind::Rectified,
            "a3" | "min_shift" => MapKind::MinShift,
            other => {
                return Err(Error::BadValue {
                    key: "task.mapping".into(),
                    value: format!("\"{other}\""),
                    expected: "a1 (projection), a2 (rectified) or a3 (min_shift)".into(),
                })
            }
        })
    }
}

/// A mapping with its pressure range and gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandMap {
    /// Reconstruction.
    pub kind: MapKind,
    /// Lowest pressure, bar.
    pub p_min: f64,
    /// Highest pressure, bar.
    pub p_max: f64,
    /// Gain g.
    pub gain: f64,
}

impl Default for CommandMap {
    fn default() -> Self {
        Self {
            kind: MapKind::Projection,
            p_min: 1.0,
            p_max: 3.0,
            gain: 1.0,
        }
    }
}

impl CommandMap {
    /// The projections uᵢ(x, y).
    pub fn projections(xy: [f64; 2]) -> [f64; 3] {
        ANGLES_DEG.map(|d| {
            let p = d.to_radians();
            xy[0] * p.cos() + xy[1] * p.sin()
        })
    }

    /// Pressures for the output (x, y) and whether any of them was clipped. A non-finite
    /// output commands the range centre and counts as clipped.
    pub fn map(&self, xy: [f64; 2]) -> ([f64; 3], bool) {
        let mid = 0.5 * (self.p_min + self.p_max);
        if !(xy[0].is_finite() && xy[1].is_finite()) {
            return ([mid; 3], true);
        }
        let u = Self::projections(xy);
        let span = self.p_max - self.p_min;
        let umin = u.iter().cloned().fold(f64::INFINITY, f64::min);
        let raw = u.map(|ui| match self.kind {
            MapKind::Projection => mid + self.gain * 0.5 * span * ui,
            MapKind::Rectified => self.p_min + self.gain * span * ui.max(0.0),
            MapKind::MinShift => self.p_min + self.gain * span * (ui - umin) / 3f64.sqrt(),
        });
        let mut clipped = false;
        let m = raw.map(|p| {
            let c = p.clamp(self.p_min, self.p_max);
            clipped |= c != p;
            c
        });
        (m, clipped)
    }

    /// Inverse of A1 while nothing is clipped: x = (2/3) Σ uᵢ cos φᵢ, y = (2/3) Σ uᵢ sin φᵢ.
    pub fn inverse_projection(&self, m: [f64; 3]) -> [f64; 2] {
        let mid = 0.5 * (self.p_min + self.p_max);
        let half = self.gain * 0.5 * (self.p_max - self.p_min);
        let mut xy = [0.0; 2];
        for (mi, d) in m.iter().zip(ANGLES_DEG) {
            let u = (mi - mid) / half;
            let p = d.to_radians();
            xy[0] += 2.0 / 3.0 * u * p.cos();
            xy[1] += 2.0 / 3.0 * u * p.sin();
        }
        xy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a1_uses_the_whole_range_on_the_unit_circle() {
        let m = CommandMap::default();
        // Pointing at muscle 1 (90°): 3 bar there, 1.5 bar at the others.
        let (p, clipped) = m.map([0.0, 1.0]);
        assert!(!clipped);
        assert!(
            (p[0] - 3.0).abs() < 1e-12 && (p[1] - 1.5).abs() < 1e-12 && (p[2] - 1.5).abs() < 1e-12
        );
        let (p, _) = m.map([0.0, -1.0]);
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 2.5).abs() < 1e-12);
        // The mean pressure does not depend on the direction.
        for k in 0..12 {
            let a = k as f64 * 0.5;
            let (p, _) = m.map([a.cos(), a.sin()]);
            assert!(((p[0] + p[1] + p[2]) / 3.0 - 2.0).abs() < 1e-12);
            let back = m.inverse_projection(p);
            assert!((back[0] - a.cos()).abs() < 1e-12 && (back[1] - a.sin()).abs() < 1e-12);
        }
        let (p, clipped) = m.map([0.0, 2.0]);
        assert!(clipped && p[0] == 3.0);
    }

    #[test]
    fn a2_and_a3_keep_pressures_positive_and_in_range() {
        for kind in [MapKind::Rectified, MapKind::MinShift] {
            let m = CommandMap {
                kind,
                ..Default::default()
            };
            for k in 0..24 {
                let a = k as f64 * 0.3;
                let (p, _) = m.map([a.cos(), a.sin()]);
                assert!(p.iter().all(|&v| (1.0..=3.0).contains(&v)));
                // A3 always has one muscle at p_min; A2 at least one.
                assert!(p.iter().any(|&v| (v - 1.0).abs() < 1e-12));
            }
        }
        assert!(MapKind::from_name("a4").is_err());
    }
}

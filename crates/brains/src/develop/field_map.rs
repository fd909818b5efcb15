//! Field maps (docs/model/developmental.md §2): a square sheet [0, L]² of circular, regularly spaced,
//! overlapping fields of diameter d on a lattice of spacing s = d/2, created on demand, with a
//! linked motor sheet. A field stores its stimulus, the motor extent that led to it, and the
//! novelty ν, touch salience σ and habituation h whose product e = (ν + σ)·h is its excitation.

use std::collections::BTreeMap;

use somalab_core::Error;

/// How a field came to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldKind {
    /// Reached by a reflex move (the body area).
    Body,
    /// An action end at a joint limit without contact.
    Boundary,
    /// An action stopped by contact inside the workspace.
    Internal,
}

/// One sensory field.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Trial of creation.
    pub born_trial: u32,
    /// Kind at creation.
    pub kind: FieldKind,
    /// Mean stimulus (sheet coordinates) over visits.
    pub s_mean: [f64; 2],
    /// Whether the last visit touched something.
    pub touch: bool,
    /// Visits.
    pub visits: u32,
    /// Trial of the last visit.
    pub last_visit: u32,
    /// Linked motor site.
    pub motor_link: (u32, u32),
    /// The exact motor extent of the last visit.
    pub extent: [f64; 2],
    /// Novelty ν ∈ [0, 1].
    pub nu: f64,
    /// Touch salience σ.
    pub sigma: f64,
    /// Habituation h ∈ (0, 1] (1: fresh).
    pub h: f64,
}

impl Field {
    /// Excitation e = (ν + σ)·h.
    pub fn excitation(&self) -> f64 {
        (self.nu + self.sigma) * self.h
    }
}

/// One motor field: the mean extent that its sensory links were reached with.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorField {
    /// Mean extent.
    pub extent_mean: [f64; 2],
    /// Links made.
    pub n: u32,
}

/// A sensory sheet with its linked motor sheet, at one scale.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldMap {
    /// Field diameter d.
    pub diameter: f64,
    /// Lattice spacing s.
    pub spacing: f64,
    /// Sheet side L.
    pub sheet: f64,
    /// Motor extent that maps onto the far side of the motor sheet (per axis).
    pub motor_range: f64,
    /// Populated sensory fields by lattice site.
    pub sensory: BTreeMap<(u32, u32), Field>,
    /// Populated motor fields by lattice site.
    pub motor: BTreeMap<(u32, u32), MotorField>,
}

impl FieldMap {
    /// An empty map; errors name the offending value.
    pub fn new(diameter: f64, spacing: f64, sheet: f64, motor_range: f64) -> Result<Self, Error> {
        if !(diameter.is_finite() && diameter > 0.0) {
            return Err(Error::BadValue {
                key: "task.field_sizes".into(),
                value: diameter.to_string(),
                expected: "field diameters > 0".into(),
            });
        }
        if !(spacing > 0.0 && spacing <= sheet) {
            return Err(Error::BadValue {
                key: "task.spacing_ratio".into(),
                value: spacing.to_string(),
                expected: format!("a spacing in (0, {sheet}], the sheet side"),
            });
        }
        Ok(Self {
            diameter,
            spacing,
            sheet,
            motor_range,
            sensory: BTreeMap::new(),
            motor: BTreeMap::new(),
        })
    }

    /// Lattice sites per axis.
    pub fn sites_per_axis(&self) -> u32 {
        (self.sheet / self.spacing).floor() as u32 + 1
    }

    /// Centre of a site.
    pub fn centre(&self, site: (u32, u32)) -> [f64; 2] {
        [site.0 as f64 * self.spacing, site.1 as f64 * self.spacing]
    }

    /// The nearest lattice site to `p` (ties go to the lower index).
    pub fn winner(&self, p: [f64; 2]) -> (u32, u32) {
        let n = self.sites_per_axis() as f64 - 1.0;
        let idx = |v: f64| (v / self.spacing - 0.5).ceil().clamp(0.0, n) as u32;
        (idx(p[0]), idx(p[1]))
    }

    /// Motor-sheet coordinates of an extent.
    pub fn motor_point(&self, extent: [f64; 2]) -> [f64; 2] {
        extent.map(|e| e / self.motor_range * self.sheet)
    }

    /// The motor extent at a motor site's centre (what a field-centre replay aims at).
    pub fn motor_centre_extent(&self, site: (u32, u32)) -> [f64; 2] {
        self.centre(site).map(|c| c / self.sheet * self.motor_range)
    }

    /// Populated sensory fields within d/2 of `p` (the support set).
    pub fn support(&self, p: [f64; 2]) -> Vec<(u32, u32)> {
        let r = 0.5 * self.diameter;
        let reach = (r / self.spacing).ceil() as i64 + 1;
        let w = self.winner(p);
        let mut out = Vec::new();
        for di in -reach..=reach {
            for dj in -reach..=reach {
                let (i, j) = (w.0 as i64 + di, w.1 as i64 + dj);
                if i < 0 || j < 0 {
                    continue;
                }
                let site = (i as u32, j as u32);
                if self.sensory.contains_key(&site) {
                    let c = self.centre(site);
                    if (c[0] - p[0]).hypot(c[1] - p[1]) <= r {
                        out.push(site);
                    }
                }
            }
        }
        out
    }

    /// Links sensory site `s` to the motor winner of `extent`, updating the motor mean.
    pub fn link(&mut self, s: (u32, u32), extent: [f64; 2]) -> (u32, u32) {
        let m = self.winner(self.motor_point(extent));
        let mf = self.motor.entry(m).or_insert(MotorField {
            extent_mean: extent,
            n: 0,
        });
        mf.n += 1;
        let k = mf.n as f64;
        for a in 0..2 {
            mf.extent_mean[a] += (extent[a] - mf.extent_mean[a]) / k;
        }
        if let Some(f) = self.sensory.get_mut(&s) {
            f.motor_link = m;
        }
        m
    }

    /// Fields of a kind.
    pub fn count(&self, kind: FieldKind) -> usize {
        self.sensory.values().filter(|f| f.kind == kind).count()
    }

    /// Σ e over the populated fields (the global excitation G).
    pub fn global_excitation(&self) -> f64 {
        self.sensory.values().map(Field::excitation).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winner_is_the_nearest_site_and_ties_go_low() {
        let m = FieldMap::new(20.0, 10.0, 320.0, 2.0).unwrap();
        assert_eq!(m.sites_per_axis(), 33);
        assert_eq!(m.winner([0.0, 0.0]), (0, 0));
        assert_eq!(m.winner([14.9, 25.1]), (1, 3));
        assert_eq!(m.winner([15.0, 5.0]), (1, 0));
        assert_eq!(m.winner([400.0, -3.0]), (32, 0));
    }

    #[test]
    fn support_is_every_populated_field_within_half_a_diameter() {
        let mut m = FieldMap::new(20.0, 10.0, 320.0, 2.0).unwrap();
        for site in [(5, 5), (6, 5), (5, 6), (6, 6), (7, 5), (8, 8)] {
            m.sensory.insert(
                site,
                Field {
                    born_trial: 0,
                    kind: FieldKind::Boundary,
                    s_mean: m.centre(site),
                    touch: false,
                    visits: 1,
                    last_visit: 0,
                    motor_link: (0, 0),
                    extent: [0.0; 2],
                    nu: 1.0,
                    sigma: 0.0,
                    h: 1.0,
                },
            );
        }
        // From (55, 55): the four sites around it are 7.07 away, (7, 5) is 15.8 away.
        let mut s = m.support([55.0, 55.0]);
        s.sort();
        assert_eq!(s, vec![(5, 5), (5, 6), (6, 5), (6, 6)]);
        assert!((m.global_excitation() - 6.0).abs() < 1e-12);
    }

    #[test]
    fn bad_sizes_are_rejected_by_name() {
        assert!(FieldMap::new(-10.0, 5.0, 320.0, 2.0)
            .unwrap_err()
            .to_string()
            .contains("field_sizes"));
        assert!(FieldMap::new(10.0, 400.0, 320.0, 2.0)
            .unwrap_err()
            .to_string()
            .contains("spacing"));
    }
}

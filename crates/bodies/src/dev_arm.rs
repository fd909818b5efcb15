//! The planar 2-link arm of Lee, Meng & Chao 2007 (docs/model/developmental.md §1): it moves a few
//! centimetres above a table, driven by the paper's abstract motor model (drive Mᵢ sets the
//! joint speed), with joint encoders and a downward proximity probe at the fingertip. Cylinders
//! stand on the table: those lower than the arm–table gap pass under the arm and can be sensed;
//! taller ones are pushed by the fingertip and leave the table when pushed off it. Units are
//! table units (1 unit = 1 cm). The arm moves slowly, so its joints follow the drive
//! kinematically (§1.2). The table and the objects are physical by default: a rapier slab,
//! cylinders under gravity with Coulomb friction, pushed by a kinematic fingertip rod and
//! falling off the edge ([`TablePhysics::Rapier`]); [`TablePhysics::Geometric`] keeps a pushed
//! object exactly touching the probe instead.

use std::f64::consts::{FRAC_PI_2, PI};

use somalab_core::Error;

pub mod body;

use crate::backend::table::RapierTable;

/// How the table and its objects are simulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TablePhysics {
    /// rapier3d-f64: a table slab, cylinders with friction and gravity, a fingertip rod.
    Rapier,
    /// Geometry only: a pushed object stays exactly touching the probe (docs/model/developmental.md §1.5).
    Geometric,
}

/// Geometry, speed and table of the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct DevArmConfig {
    /// Upper-arm length.
    pub l1: f64,
    /// Forearm length.
    pub l2: f64,
    /// Upper joint limit of both joints, rad (the lower one is 0, the rest posture).
    pub limit: f64,
    /// Joint speed at |M| = 1, rad/s (45°/s: a full range in 2 s).
    pub speed: f64,
    /// Integration step, s.
    pub dt: f64,
    /// Radius of the fingertip probe.
    pub probe_radius: f64,
    /// Gap between the arm and the table: taller objects are pushed.
    pub gap: f64,
    /// How far beyond the reachable hand area the table extends.
    pub table_margin: f64,
    /// Table simulation.
    pub physics: TablePhysics,
}

impl Default for DevArmConfig {
    fn default() -> Self {
        Self {
            l1: 20.0,
            l2: 20.0,
            limit: FRAC_PI_2,
            speed: FRAC_PI_2 / 2.0,
            dt: 0.01,
            probe_radius: 0.5,
            gap: 1.0,
            table_margin: 1.0,
            physics: TablePhysics::Rapier,
        }
    }
}

/// A cylinder on the table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableObject {
    /// Centre on the table.
    pub centre: [f64; 2],
    /// Radius.
    pub radius: f64,
    /// Height.
    pub height: f64,
    /// False once pushed off the table.
    pub on_table: bool,
}

/// What one integration step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepEvents {
    /// The object under the probe, if sensing is on.
    pub touched: Option<usize>,
    /// Objects pushed this step.
    pub pushed: Option<usize>,
    /// An object left the table this step.
    pub removed: Option<usize>,
}

/// The arm, its table and the objects on it.
pub struct DevArm {
    /// Configuration.
    pub cfg: DevArmConfig,
    /// Joint angles (q₁ shoulder from the lateral direction, q₂ elbow).
    pub q: [f64; 2],
    /// Objects (indices stay valid when objects leave the table).
    pub objects: Vec<TableObject>,
    /// Simulated time, s.
    pub time: f64,
    reach: Vec<[f64; 2]>,
    table: Option<RapierTable>,
}

impl DevArm {
    /// At rest, q = (0, 0), with an empty table.
    pub fn new(cfg: DevArmConfig) -> Result<Self, Error> {
        for (k, v) in [
            ("l1", cfg.l1),
            ("l2", cfg.l2),
            ("limit", cfg.limit),
            ("speed", cfg.speed),
            ("dt", cfg.dt),
            ("probe_radius", cfg.probe_radius),
            ("gap", cfg.gap),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::BadValue {
                    key: format!("task.{k}"),
                    value: v.to_string(),
                    expected: "a finite number > 0".into(),
                });
            }
        }
        let n = 90;
        let mut arm = Self {
            q: [0.0, 0.0],
            objects: Vec::new(),
            time: 0.0,
            reach: Vec::new(),
            table: None,
            cfg,
        };
        arm.reach = (0..=n)
            .flat_map(|i| (0..=n).map(move |j| (i, j)))
            .map(|(i, j)| {
                arm.hand_at([
                    arm.cfg.limit * i as f64 / n as f64,
                    arm.cfg.limit * j as f64 / n as f64,
                ])
            })
            .collect();
        if arm.cfg.physics == TablePhysics::Rapier {
            // The table: the reachable hand area, dilated by the margin (its convex hull).
            let lim = arm.cfg.limit;
            let mut outline = Vec::new();
            for k in 0..=90 {
                let v = lim * k as f64 / 90.0;
                for q in [[lim, v], [v, lim], [0.0, v], [v, 0.0]] {
                    let h = arm.hand_at(q);
                    for d in 0..16 {
                        let a = std::f64::consts::TAU * d as f64 / 16.0;
                        outline.push([
                            h[0] + arm.cfg.table_margin * a.cos(),
                            h[1] + arm.cfg.table_margin * a.sin(),
                        ]);
                    }
                }
            }
            arm.table = Some(
                RapierTable::new(&outline, arm.cfg.gap, arm.cfg.probe_radius, arm.cfg.dt).map_err(
                    |reason| Error::Numerical {
                        what: "building the table in rapier".into(),
                        reason,
                    },
                )?,
            );
        }
        Ok(arm)
    }

    /// Hand position at joint angles `q` (docs/model/developmental.md §1.1, θ₁ = π − q₁, θ₂ = q₂).
    pub fn hand_at(&self, q: [f64; 2]) -> [f64; 2] {
        let (t1, t2) = (PI - q[0], q[1]);
        [
            self.cfg.l1 * t1.cos() + self.cfg.l2 * (t1 - t2).cos(),
            self.cfg.l1 * t1.sin() + self.cfg.l2 * (t1 - t2).sin(),
        ]
    }

    /// The hand now.
    pub fn hand(&self) -> [f64; 2] {
        self.hand_at(self.q)
    }

    /// Whether both joints are at their rest stops.
    pub fn at_rest(&self) -> bool {
        self.q[0] <= 0.0 && self.q[1] <= 0.0
    }

    /// Distance from `p` to the nearest reachable hand position (sampled every degree).
    pub fn distance_to_reach(&self, p: [f64; 2]) -> f64 {
        self.reach
            .iter()
            .map(|r| (r[0] - p[0]).hypot(r[1] - p[1]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Places a cylinder under the hand position of joint angles `q_deg` (degrees); it must lie
    /// on the table.
    pub fn place(&mut self, q_deg: [f64; 2], radius: f64, height: f64) -> Result<usize, Error> {
        let centre = self.checked_centre(q_deg, radius, height)?;
        if let Some(t) = self.table.as_mut() {
            t.add_object(centre, radius, height);
        }
        self.objects.push(TableObject {
            centre,
            radius,
            height,
            on_table: true,
        });
        Ok(self.objects.len() - 1)
    }

    /// Moves object `id` under the hand position of `q_deg` (back onto the table if it left).
    pub fn move_object(&mut self, id: usize, q_deg: [f64; 2]) -> Result<(), Error> {
        let (r, h) = match self.objects.get(id) {
            Some(o) => (o.radius, o.height),
            None => {
                return Err(Error::BadValue {
                    key: "object".into(),
                    value: id.to_string(),
                    expected: format!("one of the {} placed objects", self.objects.len()),
                })
            }
        };
        let c = self.checked_centre(q_deg, r, h)?;
        if let Some(t) = self.table.as_mut() {
            t.move_object(id, c, h);
        }
        self.objects[id].centre = c;
        self.objects[id].on_table = true;
        Ok(())
    }

    fn checked_centre(&self, q_deg: [f64; 2], radius: f64, height: f64) -> Result<[f64; 2], Error> {
        let lim = self.cfg.limit.to_degrees();
        if !(q_deg
            .iter()
            .all(|v| v.is_finite() && (0.0..=lim).contains(v)))
        {
            return Err(Error::BadValue {
                key: "task.objects".into(),
                value: format!("({}, {}) degrees", q_deg[0], q_deg[1]),
                expected: format!(
                    "joint angles in [0, {lim}]°: objects are placed under a reachable hand position, on the table"
                ),
            });
        }
        if !(radius > 0.0 && height > 0.0 && radius.is_finite() && height.is_finite()) {
            return Err(Error::BadValue {
                key: "task.objects".into(),
                value: format!("radius {radius}, height {height}"),
                expected: "a radius and a height > 0".into(),
            });
        }
        Ok(self.hand_at(q_deg.map(f64::to_radians)))
    }

    /// The object under the probe, if any (the probe disc overlaps its footprint).
    pub fn under_probe(&self) -> Option<usize> {
        let h = self.hand();
        if let Some(t) = &self.table {
            return t.sensed(h);
        }
        self.objects.iter().position(|o| {
            o.on_table
                && (o.centre[0] - h[0]).hypot(o.centre[1] - h[1])
                    <= o.radius + self.cfg.probe_radius
        })
    }

    /// One step of drive `m` (joint speeds m·speed, clamped at the stops). Tall objects in the
    /// probe's way are pushed unless `sensing` is on (then they stop the hand as contacts
    /// instead); low ones pass under the arm.
    pub fn step(&mut self, m: [f64; 2], sensing: bool) -> StepEvents {
        let mut ev = StepEvents::default();
        for k in 0..2 {
            let v = m[k].clamp(-1.0, 1.0) * self.cfg.speed * self.cfg.dt;
            self.q[k] = (self.q[k] + v).clamp(0.0, self.cfg.limit);
        }
        self.time += self.cfg.dt;
        let h = self.hand();
        if self.table.is_some() {
            return self.step_rapier(h, sensing);
        }
        let reach = self.cfg.probe_radius;
        for id in 0..self.objects.len() {
            let o = &self.objects[id];
            if !o.on_table {
                continue;
            }
            let (dx, dy) = (o.centre[0] - h[0], o.centre[1] - h[1]);
            let d = dx.hypot(dy);
            let r = o.radius + reach;
            if d > r {
                continue;
            }
            if sensing {
                ev.touched = Some(id);
                continue;
            }
            if o.height > self.cfg.gap {
                // Keep the object exactly touching the probe, on its side of the probe.
                let (ux, uy) = if d > 1e-12 {
                    (dx / d, dy / d)
                } else {
                    (1.0, 0.0)
                };
                let c = [h[0] + ux * r, h[1] + uy * r];
                self.objects[id].centre = c;
                ev.pushed = Some(id);
                if self.distance_to_reach(c) > self.cfg.table_margin {
                    self.objects[id].on_table = false;
                    ev.removed = Some(id);
                }
            }
        }
        ev
    }
}

impl DevArm {
    fn step_rapier(&mut self, h: [f64; 2], sensing: bool) -> StepEvents {
        let mut ev = StepEvents::default();
        let Some(table) = self.table.as_mut() else {
            return ev;
        };
        table.step(h);
        for (id, o) in self.objects.iter_mut().enumerate() {
            if !o.on_table {
                continue;
            }
            let Some((c, y)) = table.object(id) else {
                continue;
            };
            if (c[0] - o.centre[0]).hypot(c[1] - o.centre[1]) > 1e-6 {
                ev.pushed = Some(id);
            }
            o.centre = c;
            if y < -o.height {
                o.on_table = false;
                table.remove(id);
                ev.removed = Some(id);
            }
        }
        if sensing {
            ev.touched = table.sensed(h);
        }
        ev
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_drive_reaches_the_far_corner_in_two_seconds() {
        let mut arm = DevArm::new(DevArmConfig::default()).unwrap();
        let mut t = 0;
        while arm.q[0] < FRAC_PI_2 {
            arm.step([1.0, 1.0], false);
            t += 1;
        }
        assert!((200..=201).contains(&t), "{t} steps");
        let h = arm.hand();
        assert!((h[0] - 20.0).abs() < 1e-9 && (h[1] - 20.0).abs() < 1e-9);
    }

    #[test]
    fn a_low_object_is_sensed_and_never_moved() {
        for cfg in both() {
            low_object_is_sensed(cfg);
        }
    }

    fn low_object_is_sensed(cfg: DevArmConfig) {
        let mut arm = DevArm::new(cfg).unwrap();
        let id = arm.place([45.0, 45.0], 1.5, 0.5).unwrap();
        let c = arm.objects[id].centre;
        let mut touched = false;
        for _ in 0..200 {
            let ev = arm.step([1.0, 1.0], true);
            touched |= ev.touched == Some(id);
        }
        assert!(touched);
        assert!((arm.objects[id].centre[0] - c[0]).hypot(arm.objects[id].centre[1] - c[1]) < 1e-6);
    }

    fn both() -> [DevArmConfig; 2] {
        [
            DevArmConfig::default(),
            DevArmConfig {
                physics: TablePhysics::Geometric,
                ..Default::default()
            },
        ]
    }

    #[test]
    fn a_tall_object_is_pushed_off_the_table() {
        for cfg in both() {
            tall_object_is_pushed_off(cfg);
        }
    }

    fn tall_object_is_pushed_off(cfg: DevArmConfig) {
        // Straight forward along the upper arm's sweep: q₂ = 0, q₁ rising; the object sits on
        // the path near the far end and is pushed past the reachable area, off the table.
        let mut arm = DevArm::new(cfg.clone()).unwrap();
        // The return stroke heads for the rest posture at the table's lateral edge: an object
        // near rest on the way is swept over the edge.
        for _ in 0..50 {
            arm.step([1.0, 1.0], false);
        }
        let id = arm.place([5.0, 5.0], 1.5, 2.0).unwrap();
        let mut pushed = false;
        let mut removed = false;
        for _ in 0..200 {
            let ev = arm.step([-1.0, -1.0], false);
            pushed |= ev.pushed == Some(id);
            removed |= ev.removed == Some(id);
        }
        for _ in 0..200 {
            let ev = arm.step([0.0, 0.0], false);
            removed |= ev.removed == Some(id);
        }
        assert!(
            pushed && removed,
            "{:?}: pushed {pushed}, removed {removed}, at {:?}",
            cfg.physics,
            arm.objects[id].centre
        );
        assert!(!arm.objects[id].on_table);
        // Contact sensing on, the object is sensed the moment the probe reaches it.
        let mut arm = DevArm::new(cfg).unwrap();
        let id = arm.place([80.0, 24.0], 1.5, 2.0).unwrap();
        let c = arm.objects[id].centre;
        let first = (0..200).find_map(|_| arm.step([1.0, 0.3], true).touched);
        assert_eq!(first, Some(id));
        assert!((arm.objects[id].centre[0] - c[0]).hypot(arm.objects[id].centre[1] - c[1]) < 0.2);
    }

    #[test]
    fn objects_off_the_table_are_rejected() {
        let mut arm = DevArm::new(DevArmConfig::default()).unwrap();
        let e = arm.place([120.0, 10.0], 1.5, 0.5).unwrap_err();
        assert!(e.to_string().contains("task.objects"), "{e}");
        assert!(arm.place([10.0, 10.0], -1.0, 0.5).is_err());
    }
}

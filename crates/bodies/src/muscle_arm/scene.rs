//! How the arm draws itself from a probe row: the bones from the recorded joint angles through
//! the analytic forward kinematics (geometry.rs, the same frames the physics is built from),
//! each muscle's path with its recorded tension, and the attached object from its own probes.

use somalab_core::{Role, Scene, Shape};

use super::bottle::{LENGTH, RADIUS};
use super::geometry::{link, point_at};
use super::{MuscleArm, TIP};

impl MuscleArm {
    fn probe_at(&self, probes: &[f64], name: &str) -> Option<f64> {
        let i = self.probes.iter().position(|c| c.name == name)?;
        probes.get(i).copied()
    }

    fn probe3(&self, probes: &[f64], prefix: &str) -> Option<[f64; 3]> {
        Some([
            self.probe_at(probes, &format!("{prefix}_x"))?,
            self.probe_at(probes, &format!("{prefix}_y"))?,
            self.probe_at(probes, &format!("{prefix}_z"))?,
        ])
    }

    /// The scene of the arm at the probe row `probes` (see [`somalab_core::Body::scene`]).
    pub(super) fn draw(&self, probes: &[f64], out: &mut Scene) {
        out.clear();
        let n = self.muscles.len();
        if probes.len() != self.probes.len() {
            return;
        }
        let q = [
            probes[2 * n],
            probes[2 * n + 1],
            probes[2 * n + 2],
            probes[2 * n + 3],
        ];
        let shoulder = point_at(&q, link::TORSO, [0.0; 3]);
        let elbow = point_at(&q, link::FORE, [0.0; 3]);
        let tip = point_at(&q, link::FORE, TIP);
        // The torso: a post behind the shoulder and the shoulder girdle.
        out.push(Shape::Rod {
            a: [-0.02, 0.12, 0.08],
            b: [-0.02, 0.12, -0.35],
            radius: 0.02,
            role: Role::Base,
        });
        out.push(Shape::Rod {
            a: [-0.02, 0.12, 0.05],
            b: shoulder,
            radius: 0.02,
            role: Role::Base,
        });
        // Full colour at twice the largest pretension: the range the modes swing through.
        let scale = 2.0 * self.initial_tensions.iter().fold(1.0f64, |a, t| a.max(*t));
        for (i, m) in self.muscles.iter().enumerate() {
            let tension = probes[n + i];
            out.push(Shape::Cable {
                points: m.path.iter().map(|(l, p)| point_at(&q, *l, *p)).collect(),
                load: (tension / scale).clamp(0.0, 1.0),
                slack: tension <= 0.0,
            });
        }
        out.push(Shape::Rod {
            a: shoulder,
            b: elbow,
            radius: 0.022,
            role: Role::Link,
        });
        out.push(Shape::Rod {
            a: elbow,
            b: tip,
            radius: 0.018,
            role: Role::Link,
        });
        if let Some(bob) = self.probe3(probes, "bob") {
            out.push(Shape::String { a: tip, b: bob });
            out.push(Shape::Ball {
                center: bob,
                radius: 0.035,
                role: Role::Object,
            });
        }
        if let (Some(k), Some(hand)) =
            (self.probe_at(probes, "hand_k"), self.probe3(probes, "hand"))
        {
            if k > 0.0 {
                // The hand's point and the spring from it to the tip.
                out.push(Shape::String { a: hand, b: tip });
                out.push(Shape::Ball {
                    center: hand,
                    radius: 0.03,
                    role: Role::Marker,
                });
            }
        }
        if let (Some(w), Some(angle)) = (&self.wheel, self.probe_at(probes, "wheel_angle")) {
            // The axle sits the crank radius above where the tip started (wheel.rs).
            let axle = w.axle.unwrap_or_else(|| {
                let t0 = self.tip();
                [t0[0], t0[1], t0[2] + w.radius]
            });
            let v = if w.parallel {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            };
            let at = |a: f64| {
                let (c, s) = (a.cos(), a.sin());
                [0, 1, 2].map(|k| axle[k] + w.radius * (c * [0.0, 0.0, -1.0][k] + s * v[k]))
            };
            let rim: Vec<[f64; 3]> = (0..=32)
                .map(|k| at(k as f64 / 32.0 * std::f64::consts::TAU))
                .collect();
            for pair in rim.windows(2) {
                out.push(Shape::Rod {
                    a: pair[0],
                    b: pair[1],
                    radius: 0.008,
                    role: Role::Object,
                });
            }
            out.push(Shape::Rod {
                a: axle,
                b: at(angle),
                radius: 0.01,
                role: Role::Object,
            });
            out.push(Shape::String {
                a: at(angle),
                b: tip,
            });
        }
        if let Some(head) = self.probe3(probes, "brush") {
            out.push(Shape::Rod {
                a: tip,
                b: head,
                radius: 0.012,
                role: Role::Object,
            });
            if let Some(z) = self.probe_at(probes, "table_z") {
                let rest = self.tip();
                out.push(Shape::Slab {
                    center: [rest[0], rest[1], z],
                    half: [0.25, 0.25],
                });
            }
        }
        if let Some(b) = &self.bottle {
            let c = b.fixed.1;
            let half = 0.5 * LENGTH;
            let ends = [-half, half].map(|s| [0, 1, 2].map(|k| c[k] + s * b.axis_f[k]));
            out.push(Shape::Rod {
                a: point_at(&q, link::FORE, ends[0]),
                b: point_at(&q, link::FORE, ends[1]),
                radius: RADIUS,
                role: Role::Object,
            });
        }
        if let (Some(v), Some(roll)) = (&self.vision, self.probe_at(probes, "camera_roll")) {
            let [eye, corners @ ..] = v.frustum(roll.to_radians(), 0.12);
            let rod = |a, b| Shape::Rod {
                a,
                b,
                radius: 0.002,
                role: Role::Marker,
            };
            for (k, c) in corners.iter().enumerate() {
                out.push(rod(eye, *c));
                out.push(rod(*c, corners[(k + 1) % 4]));
            }
        }
    }
}

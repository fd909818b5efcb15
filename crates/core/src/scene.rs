//! Scenes: what a body looks like at one instant, as a few engine-free shapes in world
//! coordinates (metres, Z up). A body draws itself from a row of its own probes
//! ([`crate::Body::scene`]), so a viewer draws a live body and a renderer draws a recorded run
//! the same way, and neither reads a physics engine.

/// What a shape stands for, so that a renderer can colour it consistently.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// A rigid link of the body (bone, segment).
    Link,
    /// A fixed base or support (torso, table top).
    Base,
    /// An attached object (pendulum bob, bottle, wheel, brush).
    Object,
    /// A marker, target or sensor (camera, fingertip, target point).
    Marker,
}

/// One drawable shape.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A rigid rod from `a` to `b`.
    Rod {
        /// One end, m.
        a: [f64; 3],
        /// The other end, m.
        b: [f64; 3],
        /// Drawn thickness, m.
        radius: f64,
        /// What it is.
        role: Role,
    },
    /// A muscle or tendon path through `points`, with its load as a share of its largest
    /// tension in [0, 1]; `slack` when it carries no tension at all.
    Cable {
        /// Path points, origin first, m.
        points: Vec<[f64; 3]>,
        /// Tension share in [0, 1].
        load: f64,
        /// True when the tendon is slack.
        slack: bool,
    },
    /// A ball.
    Ball {
        /// Centre, m.
        center: [f64; 3],
        /// Radius, m.
        radius: f64,
        /// What it is.
        role: Role,
    },
    /// A horizontal rectangle (a table top) at height `center[2]`.
    Slab {
        /// Centre, m.
        center: [f64; 3],
        /// Half extents along x and y, m.
        half: [f64; 2],
    },
    /// A thin string between two points (a pendulum's string).
    String {
        /// One end, m.
        a: [f64; 3],
        /// The other end, m.
        b: [f64; 3],
    },
}

/// The shapes of one instant.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Shapes in drawing order.
    pub shapes: Vec<Shape>,
}

impl Scene {
    /// Removes every shape, keeping the storage.
    pub fn clear(&mut self) {
        self.shapes.clear();
    }

    /// Adds a shape.
    pub fn push(&mut self, s: Shape) {
        self.shapes.push(s);
    }

    /// The axis-aligned box around every point of the scene, `(min, max)`; `None` when empty.
    pub fn bounds(&self) -> Option<([f64; 3], [f64; 3])> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut any = false;
        let mut take = |p: &[f64; 3], r: f64| {
            any = true;
            for k in 0..3 {
                lo[k] = lo[k].min(p[k] - r);
                hi[k] = hi[k].max(p[k] + r);
            }
        };
        for s in &self.shapes {
            match s {
                Shape::Rod { a, b, radius, .. } => {
                    take(a, *radius);
                    take(b, *radius);
                }
                Shape::Cable { points, .. } => points.iter().for_each(|p| take(p, 0.0)),
                Shape::Ball { center, radius, .. } => take(center, *radius),
                Shape::Slab { center, half } => {
                    take(&[center[0] - half[0], center[1] - half[1], center[2]], 0.0);
                    take(&[center[0] + half[0], center[1] + half[1], center[2]], 0.0);
                }
                Shape::String { a, b } => {
                    take(a, 0.0);
                    take(b, 0.0);
                }
            }
        }
        any.then_some((lo, hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_cover_every_shape_with_its_radius() {
        let mut s = Scene::default();
        assert_eq!(s.bounds(), None);
        s.push(Shape::Rod {
            a: [0.0, 0.0, 0.0],
            b: [0.0, 0.0, -0.3],
            radius: 0.02,
            role: Role::Link,
        });
        s.push(Shape::Ball {
            center: [0.5, 0.1, -0.6],
            radius: 0.05,
            role: Role::Object,
        });
        let (lo, hi) = s.bounds().unwrap();
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-15);
        assert!(close(lo, [-0.02, -0.02, -0.65]), "{lo:?}");
        assert!(close(hi, [0.55, 0.15, 0.02]), "{hi:?}");
    }
}

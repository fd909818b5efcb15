//! A table world in rapier3d-f64 for the developmental arm (docs/model/developmental.md §1.5): a fixed
//! table slab, a kinematic fingertip rod that clears the table by the arm's gap, and upright
//! cylinders that stand on the table under gravity, slide with Coulomb friction when the rod
//! pushes them, and fall when pushed over the edge. Rapier's y axis is vertical here; the
//! table plane (x, y) of the arm is rapier's (x, z).

use rapier3d_f64::prelude::*;

/// Height of the fingertip rod above its lower end.
const ROD_LENGTH: f64 = 10.0;
/// Standard gravity in table units (1 unit = 1 cm).
const GRAVITY: f64 = 981.0;

/// The table, the rod and the objects.
pub(crate) struct RapierTable {
    world: PhysicsWorld,
    rod: RigidBodyHandle,
    objects: Vec<(RigidBodyHandle, ColliderHandle, bool)>,
    gap: f64,
    probe_radius: f64,
}

impl RapierTable {
    /// A table whose top (height 0) covers the convex hull of `outline`, a rod of radius
    /// `probe_radius` whose lower end sits `gap` above it.
    pub(crate) fn new(
        outline: &[[f64; 2]],
        gap: f64,
        probe_radius: f64,
        dt: f64,
    ) -> Result<Self, String> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, -GRAVITY, 0.0);
        world.integration_parameters.dt = dt;
        let pts: Vec<Vector> = outline
            .iter()
            .flat_map(|p| [Vector::new(p[0], 0.0, p[1]), Vector::new(p[0], -2.0, p[1])])
            .collect();
        let slab = ColliderBuilder::convex_hull(&pts)
            .ok_or("the table outline has no area")?
            .friction(0.4)
            .build();
        world.insert_collider(slab, None);
        let rod = world.insert_body(
            RigidBodyBuilder::kinematic_position_based()
                .translation(Vector::new(0.0, gap + 0.5 * ROD_LENGTH, 0.0))
                .build(),
        );
        world.insert_collider(
            ColliderBuilder::cylinder(0.5 * ROD_LENGTH, probe_radius)
                .friction(0.0)
                .build(),
            Some(rod),
        );
        Ok(Self {
            world,
            rod,
            objects: Vec::new(),
            gap,
            probe_radius,
        })
    }

    /// Stands a cylinder of `radius` and `height` at table point `c`; returns its index.
    pub(crate) fn add_object(&mut self, c: [f64; 2], radius: f64, height: f64) -> usize {
        let body = self.world.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(c[0], 0.5 * height, c[1]))
                .lock_rotations()
                .linear_damping(2.0)
                .can_sleep(false)
                .build(),
        );
        let col = self.world.insert_collider(
            ColliderBuilder::cylinder(0.5 * height, radius)
                .density(1.0)
                .friction(0.4)
                .build(),
            Some(body),
        );
        self.objects.push((body, col, true));
        self.objects.len() - 1
    }

    /// Puts object `id` back on the table at `c`, at rest.
    pub(crate) fn move_object(&mut self, id: usize, c: [f64; 2], height: f64) {
        if let Some((b, _, on)) = self.objects.get_mut(id) {
            if let Some(rb) = self.world.bodies.get_mut(*b) {
                rb.set_translation(Vector::new(c[0], 0.5 * height, c[1]), true);
                rb.set_linvel(Vector::ZERO, true);
            }
            *on = true;
        }
    }

    /// One step with the rod moving to the hand at `hand`.
    pub(crate) fn step(&mut self, hand: [f64; 2]) {
        if let Some(rb) = self.world.bodies.get_mut(self.rod) {
            rb.set_next_kinematic_translation(Vector::new(
                hand[0],
                self.gap + 0.5 * ROD_LENGTH,
                hand[1],
            ));
        }
        self.world.step();
    }

    /// Object centre on the table plane and its height above the table top (negative once it
    /// has fallen off).
    pub(crate) fn object(&self, id: usize) -> Option<([f64; 2], f64)> {
        let (b, _, _) = self.objects.get(id)?;
        let t = self.world.bodies.get(*b)?.translation();
        Some(([t.x, t.z], t.y))
    }

    /// Takes object `id` out of the world (it fell off the table).
    pub(crate) fn remove(&mut self, id: usize) {
        if let Some((b, _, on)) = self.objects.get_mut(id) {
            if let Some(rb) = self.world.bodies.get_mut(*b) {
                rb.set_enabled(false);
            }
            *on = false;
        }
    }

    /// The downward proximity sensor: the object, if any, inside the column between the table
    /// and the fingertip, under the probe's disc.
    pub(crate) fn sensed(&self, hand: [f64; 2]) -> Option<usize> {
        let column = Cylinder::new(0.5 * self.gap, self.probe_radius);
        let pose = Pose::from_translation(Vector::new(hand[0], 0.5 * self.gap, hand[1]));
        let hits: Vec<ColliderHandle> = self
            .world
            .intersect_shape(pose, &column, QueryFilter::default())
            .map(|(h, _)| h)
            .collect();
        self.objects
            .iter()
            .position(|(_, c, on)| *on && hits.contains(c))
    }
}

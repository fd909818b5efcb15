//! The muscle arm's parameters: body, objects, hand and camera (docs/model/muscle-arm.md §§1–4).

use somalab_core::Registry;

use super::vision;

somalab_core::typed_params! {
    /// Parameters of the muscle arm.
    pub struct MuscleArmParams in "body" {
        kind: String = choice("muscle_arm", &["muscle_arm"]), "body kind";
        object: String = choice("pendulum", &[
                "none",
                "pendulum",
                "bottle_horizontal",
                "bottle_across",
                "bottle_vertical",
                "brush",
                "wheel_frontal",
                "wheel_parallel",
            ]), "what hangs from the tip (a pendulum, or a half-filled bottle along the forearm, across it or upright, §4.2), a brush on a table (§4.4), or the crank wheel the tip is joined to (§4.3)";
        wheel_inertia: f64 = num(0.02, 1e-4, 10.0, "kg·m²"), "wheel inertia about its axle";
        crank_radius: f64 = num(0.08, 0.01, 0.5, "m"), "crank pin distance from the axle";
        wheel_friction: f64 = num(0.005, 0.0, 10.0, "N·m·s/rad"), "viscous axle friction";
        wheel_coulomb: f64 = num(0.02, 0.0, 10.0, "N·m"), "Coulomb axle friction";
        crank_stiffness: f64 = num(2000.0, 1.0, 1e6, "N/m"), "spring joining the tip to the crank pin";
        crank_damping: f64 = num(20.0, 0.0, 1e4, "N·s/m"), "damping of that spring";
        wheel_torque: f64 = num(0.0, -100.0, 100.0, "N·m"), "external torque on the axle (the direction hint; settable during a run)";
        wheel_guide_speed: f64 = num(0.0, -100.0, 100.0, "rad/s"), "speed a hand on the wheel turns it towards while wheel_guide_gain > 0 (a direction hint by hand; settable during a run)";
        wheel_guide_gain: f64 = num(0.0, 0.0, 1000.0, "N·m·s/rad"), "that hand's gain: it adds wheel_guide_gain × (wheel_guide_speed − speed) to the axle torque; 0 lets go (settable during a run)";
        slosh: bool = flag(true), "the bottle's water sloshes (false: the same masses held rigidly, a control for the slosh's effect)";
        slosh_zeta: f64 = num(0.05, 0.0, 1.0, "1"), "damping ratio of the bottle's slosh modes (docs/model/muscle-arm.md §4.2; larger for breaking waves)";
        slosh_contact_zeta: f64 = num(0.456, 0.0, 1.0, "1"), "damping ratio where the water hits the bottle's walls and caps: restitution exp(−ζπ/√(1−ζ²)), 0.456 gives 0.2, 1 no rebound (a plastic impact)";
        table_height: f64 = num(0.05, -0.05, 0.2, "m"), "table top above the brush head's rest height, once raised";
        table_rise: f64 = num(2.0, 0.0, 60.0, "s"), "time the table takes to rise from below the brush";
        table_friction: f64 = num(0.5, 0.0, 2.0, "1"), "Coulomb friction coefficient μ of bristles on the table";
        camera: bool = flag(false), "a camera in front watching a marker on the tip: three more sensors (x, y, size-based z), docs/model/muscle-arm.md §4.6";
        camera_roll: f64 = num(0.0, -360.0, 360.0, "deg"), "camera roll about its optical axis (settable during a run: the camera turns there at camera_roll_rate)";
        camera_roll_rate: f64 = num(30.0, 0.1, 1e4, "deg/s"), "how fast the camera rolls to a new angle";
        camera_covered: bool = flag(false), "the marker is covered: the vision sensors hold their last values (settable during a run)";
        dummy: String = choice("none", vision::DUMMIES), "a dummy marker in place of the tip's, replaying its last path: learned, reversed, or unrelated (turned 90° in the image); settable during a run";
        camera_noise: f64 = num(0.5, 0.0, 50.0, "px"), "Gaussian noise on the marker's centroid";
        camera_area_noise: f64 = num(0.02, 0.0, 1.0, "1"), "relative Gaussian noise on the marker's pixel area";
        dummy_memory: f64 = num(10.0, 1.0, 600.0, "s"), "how much of the marker's path a dummy replays";
        pendulum_length: f64 = num(0.3, 0.05, 2.0, "m"), "string length, tip to bob centre";
        pendulum_mass: f64 = num(0.5, 0.01, 5.0, "kg"), "bob mass";
        pendulum_damping: f64 = num(0.002, 0.0, 1.0, "N·m·s/rad"), "damping of the pendulum's joint";
        stiffness: f64 = num(6000.0, 100.0, 1e6, "N/m"), "tendon spring rate k";
        tendon_damping: f64 = num(300.0, 0.0, 1e4, "N·s/m"), "tendon damping c (spring, cable and backdriven gear); see docs/dep-pendulum.md";
        travel: f64 = num(0.03, 1e-3, 0.5, "m"), "spring travel normaliser S";
        stroke: f64 = num(0.03, 1e-3, 0.5, "m"), "motor stroke Δℓ: target ℓ_ref + Δℓ·y";
        rho: f64 = num(0.1, 0.0, 0.9, "1"), "pretension share ρ: pretension force k ρ S";
        beta: f64 = num(1.0, 0.0, 10.0, "1"), "force weight β in x = l + β f";
        hand_stiffness: f64 = num(0.0, 0.0, 1e5, "N/m"), "a hand holding the tip through a spring (the handshake; 0: no hand, settable during a run to release)";
        hand_damping: f64 = num(10.0, 0.0, 1e4, "N·s/m"), "damping of the hand's spring";
        hand_amplitude: f64 = num(0.05, 0.0, 0.5, "m"), "amplitude of the hand's periodic motion (settable during a run; 0 holds the tip where the hand took it)";
        hand_frequency: f64 = num(0.8, 0.01, 10.0, "Hz"), "frequency of the hand's motion, x = A sin(2π f t) along hand_axis (settable during a run)";
        hand_axis: String = choice("y", &["x", "y", "z"]), "direction of the hand's motion (settable during a run)";
        bob_hold: f64 = num(0.0, 0.0, 1e4, "N·s/m"), "viscous hold of the pendulum bob relative to the tip (a hand stopping it; settable during a run)";
        servo_tau: f64 = num(0.02, 1e-3, 1.0, "s"), "motor position servo time constant";
        servo_vmax: f64 = num(0.3, 1e-3, 10.0, "m/s"), "motor speed limit";
        stall: f64 = num(300.0, 1.0, 1e5, "N"), "motor stall force";
        joint_damping: f64 = num(0.05, 0.0, 10.0, "N·m·s/rad"), "bearing friction of each arm joint";
        elbow_rest: f64 = num(90.0, 0.0, 137.0, "deg"), "elbow angle of the rest pose";
        connect_all: bool = flag(false), "connect the two shoulder muscles the paper disconnected";
        rotator_lever: f64 = num(1.0, 0.25, 3.0, "1"), "scale of the internal and external rotators' insertion offset on the upper arm (3 cm fore and aft): their humeral-rotation moment arm, 2.9 cm at rest, and so the arm's sideways stiffness scale with it (docs/dep-pendulum.md, the shoulder's moment arms)";
        backend: String = choice("rapier", &["rapier", "mujoco"]), "physics engine of the links and joints: rapier3d-f64 (built in), or MuJoCo 3.3.5 (a build with --features mujoco, docs/mujoco.md); tendons, motors and objects are the same code on both";
        physics_dt: f64 = num(0.001, 1e-4, 0.01, "s"), "physics time step";
        solver_iterations: i64 = int(4, 1, 64, "1"), "rapier's constraint-solver iterations per physics step; fewer are faster (2 halve the step's cost) but move multistable outcomes such as the wheel's direction (a model change)";
        gravity: f64 = num(9.81, 0.0, 30.0, "m/s²"), "gravity along −Z";
    }
}

/// The parameters' registry (see [`MuscleArmParams`]).
pub fn registry() -> Registry {
    MuscleArmParams::registry()
}

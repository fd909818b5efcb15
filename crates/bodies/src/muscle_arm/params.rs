//! The muscle arm's parameters: body, objects, hand and camera (docs/model/muscle-arm.md §§1–4).

use somalab_core::{ParamSpec, Registry};

use super::vision;

/// Parameters of the muscle arm.
pub fn registry() -> Registry {
    Registry::new("body")
        .with(ParamSpec::choice(
            "kind",
            "muscle_arm",
            &["muscle_arm"],
            "body kind",
        ))
        .with(ParamSpec::choice(
            "object",
            "pendulum",
            &[
                "none",
                "pendulum",
                "bottle_horizontal",
                "bottle_vertical",
                "brush",
                "wheel_frontal",
                "wheel_parallel",
            ],
            "what hangs from the tip (a pendulum, or a half-filled bottle along the forearm or upright, §4.2), a brush on a table (§4.4), or the crank wheel the tip is joined to (§4.3)",
        ))
        .with(ParamSpec::num("wheel_inertia", 0.02, 1e-4, 10.0, "kg·m²", "wheel inertia about its axle"))
        .with(ParamSpec::num("crank_radius", 0.08, 0.01, 0.5, "m", "crank pin distance from the axle"))
        .with(ParamSpec::num("wheel_friction", 0.005, 0.0, 10.0, "N·m·s/rad", "viscous axle friction"))
        .with(ParamSpec::num("wheel_coulomb", 0.02, 0.0, 10.0, "N·m", "Coulomb axle friction"))
        .with(ParamSpec::num("crank_stiffness", 2000.0, 1.0, 1e6, "N/m", "spring joining the tip to the crank pin"))
        .with(ParamSpec::num("crank_damping", 20.0, 0.0, 1e4, "N·s/m", "damping of that spring"))
        .with(ParamSpec::num("wheel_torque", 0.0, -100.0, 100.0, "N·m", "external torque on the axle (the direction hint; settable during a run)"))
        .with(ParamSpec::flag("slosh", true, "the bottle's water sloshes (false: the same masses held rigidly, a control for the slosh's effect)"))
        .with(ParamSpec::num("table_height", 0.05, -0.05, 0.2, "m", "table top above the brush head's rest height, once raised"))
        .with(ParamSpec::num("table_rise", 2.0, 0.0, 60.0, "s", "time the table takes to rise from below the brush"))
        .with(ParamSpec::num("table_friction", 0.5, 0.0, 2.0, "1", "Coulomb friction coefficient μ of bristles on the table"))
        .with(ParamSpec::flag("camera", false, "a camera in front watching a marker on the tip: three more sensors (x, y, size-based z), docs/model/muscle-arm.md §4.6"))
        .with(ParamSpec::num("camera_roll", 0.0, -360.0, 360.0, "deg", "camera roll about its optical axis (settable during a run: the camera turns there at camera_roll_rate)"))
        .with(ParamSpec::num("camera_roll_rate", 30.0, 0.1, 1e4, "deg/s", "how fast the camera rolls to a new angle"))
        .with(ParamSpec::flag("camera_covered", false, "the marker is covered: the vision sensors hold their last values (settable during a run)"))
        .with(ParamSpec::choice("dummy", "none", vision::DUMMIES, "a dummy marker in place of the tip's, replaying its last path: learned, reversed, or unrelated (turned 90° in the image); settable during a run"))
        .with(ParamSpec::num("camera_noise", 0.5, 0.0, 50.0, "px", "Gaussian noise on the marker's centroid"))
        .with(ParamSpec::num("camera_area_noise", 0.02, 0.0, 1.0, "1", "relative Gaussian noise on the marker's pixel area"))
        .with(ParamSpec::num("dummy_memory", 10.0, 1.0, 600.0, "s", "how much of the marker's path a dummy replays"))
        .with(ParamSpec::num(
            "pendulum_length",
            0.3,
            0.05,
            2.0,
            "m",
            "string length, tip to bob centre",
        ))
        .with(ParamSpec::num(
            "pendulum_mass",
            0.5,
            0.01,
            5.0,
            "kg",
            "bob mass",
        ))
        .with(ParamSpec::num(
            "pendulum_damping",
            0.002,
            0.0,
            1.0,
            "N·m·s/rad",
            "damping of the pendulum's joint",
        ))
        .with(ParamSpec::num(
            "stiffness",
            6000.0,
            100.0,
            1e6,
            "N/m",
            "tendon spring rate k",
        ))
        .with(ParamSpec::num(
            "tendon_damping",
            300.0,
            0.0,
            1e4,
            "N·s/m",
            "tendon damping c (spring, cable and backdriven gear); see docs/dep-pendulum.md",
        ))
        .with(ParamSpec::num(
            "travel",
            0.03,
            1e-3,
            0.5,
            "m",
            "spring travel normaliser S",
        ))
        .with(ParamSpec::num(
            "stroke",
            0.03,
            1e-3,
            0.5,
            "m",
            "motor stroke Δℓ: target ℓ_ref + Δℓ·y",
        ))
        .with(ParamSpec::num(
            "rho",
            0.1,
            0.0,
            0.9,
            "1",
            "pretension share ρ: pretension force k ρ S",
        ))
        .with(ParamSpec::num(
            "beta",
            1.0,
            0.0,
            10.0,
            "1",
            "force weight β in x = l + β f",
        ))
        .with(ParamSpec::num(
            "hand_stiffness",
            0.0,
            0.0,
            1e5,
            "N/m",
            "a hand holding the tip through a spring (the handshake; 0: no hand, settable during a run to release)",
        ))
        .with(ParamSpec::num(
            "hand_damping",
            10.0,
            0.0,
            1e4,
            "N·s/m",
            "damping of the hand's spring",
        ))
        .with(ParamSpec::num(
            "hand_amplitude",
            0.05,
            0.0,
            0.5,
            "m",
            "amplitude of the hand's periodic motion (settable during a run; 0 holds the tip where the hand took it)",
        ))
        .with(ParamSpec::num(
            "hand_frequency",
            0.8,
            0.01,
            10.0,
            "Hz",
            "frequency of the hand's motion, x = A sin(2π f t) along hand_axis (settable during a run)",
        ))
        .with(ParamSpec::choice(
            "hand_axis",
            "y",
            &["x", "y", "z"],
            "direction of the hand's motion (settable during a run)",
        ))
        .with(ParamSpec::num(
            "bob_hold",
            0.0,
            0.0,
            1e4,
            "N·s/m",
            "viscous hold of the pendulum bob relative to the tip (a hand stopping it; settable during a run)",
        ))
        .with(ParamSpec::num(
            "servo_tau",
            0.02,
            1e-3,
            1.0,
            "s",
            "motor position servo time constant",
        ))
        .with(ParamSpec::num(
            "servo_vmax",
            0.3,
            1e-3,
            10.0,
            "m/s",
            "motor speed limit",
        ))
        .with(ParamSpec::num(
            "stall",
            300.0,
            1.0,
            1e5,
            "N",
            "motor stall force",
        ))
        .with(ParamSpec::num(
            "joint_damping",
            0.05,
            0.0,
            10.0,
            "N·m·s/rad",
            "bearing friction of each arm joint",
        ))
        .with(ParamSpec::num(
            "elbow_rest",
            90.0,
            0.0,
            137.0,
            "deg",
            "elbow angle of the rest pose",
        ))
        .with(ParamSpec::flag(
            "connect_all",
            false,
            "connect the two shoulder muscles the paper disconnected",
        ))
        .with(ParamSpec::num(
            "physics_dt",
            0.001,
            1e-4,
            0.01,
            "s",
            "physics time step",
        ))
        .with(ParamSpec::num(
            "gravity",
            9.81,
            0.0,
            30.0,
            "m/s²",
            "gravity along −Z",
        ))
}

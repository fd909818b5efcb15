//! Physics tests of the muscle arm against analytic results (docs/model/muscle-arm.md §8).

use std::collections::BTreeMap;

use super::*;

fn arm(extra: &[(&str, Value)]) -> MuscleArm {
    let mut g = BTreeMap::new();
    for (k, v) in extra {
        g.insert(k.to_string(), v.clone());
    }
    MuscleArm::new(&registry().resolve(&g).unwrap(), 1).unwrap()
}

/// The rest pose of model/muscle-arm.md: the tip 0.28 m ahead and 0.30 m below the shoulder,
/// the bob 0.3 m below the tip.
fn assert_rest_pose(a: &MuscleArm) {
    let tip = a.tip();
    for (x, e) in tip.iter().zip([0.28, 0.0, -0.30]) {
        assert!((x - e).abs() < 1e-9, "{tip:?}");
    }
    let bob = a.bob().unwrap();
    for (x, e) in bob.iter().zip([0.28, 0.0, -0.60]) {
        assert!((x - e).abs() < 1e-9, "{bob:?}");
    }
}

#[test]
fn rapier_pose_matches_analytic_kinematics() {
    let a = arm(&[]);
    assert_rest_pose(&a);
    let q = a.joint_angles();
    assert!((q[3] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
}

#[test]
fn start_up_tensions_match_spec() {
    // docs/model/muscle-arm.md §3.5: 41.7, 18, 21.1, 18, 28.2, 18, 18, 18, 56.3 N with the 0.5 kg pendulum.
    // Our inertia and mass layout is the spec's, so the statics agree to the table's rounding
    // (0.1 N) plus the finite-difference error of the moment arms (< 0.01 N).
    let a = arm(&[]);
    let expect = [41.7, 18.0, 21.1, 18.0, 28.2, 18.0, 18.0, 18.0, 56.3];
    for (f, e) in a.initial_tensions.iter().zip(expect) {
        assert!(f >= &(18.0 - 1e-9), "below pretension: {f}");
        assert!((f - e).abs() < 0.1, "{:?}", a.initial_tensions);
    }
}

#[test]
fn force_closure_of_active_set() {
    // Every joint torque direction can be produced with all tendons at ≥ 1 N (positive null
    // vector of the moment-arm matrix): NNLS finds F = 1 + G, G ≥ 0, with zero residual.
    for q in [
        [0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2],
        [0.5, 0.3, 0.4, 1.0],
        [-0.4, -0.2, -0.5, 2.0],
    ] {
        let ms: Vec<_> = muscles().into_iter().filter(|m| m.active).collect();
        let paths: Vec<&[(usize, V3)]> = ms.iter().map(|m| m.path.as_slice()).collect();
        let r = geometry::moment_arms(&q, &paths);
        let a = DMatrix::from_fn(4, 9, |j, i| r[i][j]);
        for j in 0..4 {
            for s in [-1.0, 1.0] {
                let mut tau = DVector::zeros(4);
                tau[j] = s;
                let rhs = tau - &a * DVector::from_element(9, 1.0);
                let g = nnls(&a, &rhs, 100);
                assert!((&a * &g - &rhs).norm() < 1e-9, "q {q:?} dof {j} sign {s}");
            }
        }
    }
}

/// With y = 0 after tensioning the arm must stay put: joints within 1e-3 rad over 1 s.
fn assert_holds_still(a: &mut MuscleArm) {
    let q0 = a.joint_angles();
    a.set_motors(&[0.0; 9]);
    for _ in 0..100 {
        a.step(0.01).unwrap();
    }
    let q = a.joint_angles();
    for j in 0..4 {
        assert!(
            (q[j] - q0[j]).abs() < 1e-3,
            "joint {j}: {} → {}",
            q0[j],
            q[j]
        );
    }
}

#[test]
fn static_tendon_equilibrium_holds() {
    let mut a = arm(&[]);
    assert_holds_still(&mut a);
    // And the tensions stay near their start-up values.
    for (f, f0) in a.tensions().iter().zip(&a.initial_tensions) {
        assert!((f - f0).abs() < 2.0, "{f} vs {f0}");
    }
}

#[test]
fn bit_identical_reruns() {
    let run = || {
        let mut a = arm(&[]);
        a.push("bob", [1.0, 0.5, 0.0], 0.1).unwrap();
        for k in 0..200 {
            let y: Vec<f64> = (0..9)
                .map(|i| 0.3 * ((k + i) as f64 * 0.05).sin())
                .collect();
            a.set_motors(&y);
            a.step(0.01).unwrap();
        }
        a.state()
    };
    let (s1, s2) = (run(), run());
    assert_eq!(s1.len(), s2.len());
    for (a, b) in s1.iter().zip(&s2) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
}

/// `solver_iterations` reaches rapier: two iterations give another trajectory (a model change),
/// yet the same motion to well within its size (2 s of an arm driven at 0.3 of the stroke with a
/// pushed pendulum, whose joints move by tenths of a radian: every joint angle within 0.01 rad
/// of the default's at every tick).
#[test]
fn fewer_solver_iterations_change_the_trajectory_but_not_the_motion() {
    let probes = arm(&[]).probes().to_vec();
    let angles = [
        "shoulder_flexion",
        "shoulder_abduction",
        "humeral_rotation",
        "elbow_flexion",
    ];
    let idx: Vec<usize> = angles
        .iter()
        .map(|n| probes.iter().position(|c| c.name == *n).unwrap())
        .collect();
    let mut a4 = arm(&[("solver_iterations", Value::Num(4.0))]);
    let mut a2 = arm(&[("solver_iterations", Value::Num(2.0))]);
    for a in [&mut a4, &mut a2] {
        a.push("bob", [1.0, 0.5, 0.0], 0.1).unwrap();
    }
    let (mut p4, mut p2) = (vec![0.0; probes.len()], vec![0.0; probes.len()]);
    let mut moved = false;
    for k in 0..200 {
        let y: Vec<f64> = (0..9)
            .map(|i| 0.3 * ((k + i) as f64 * 0.05).sin())
            .collect();
        for a in [&mut a4, &mut a2] {
            a.set_motors(&y);
            a.step(0.01).unwrap();
        }
        a4.read_probes(&mut p4);
        a2.read_probes(&mut p2);
        for &j in &idx {
            moved |= p4[j] != p2[j];
            assert!(
                (p4[j] - p2[j]).abs() < 0.01,
                "tick {k}, {}: {} vs {}",
                probes[j].name,
                p4[j],
                p2[j]
            );
        }
    }
    assert!(moved, "the setting had no effect");
    // The default is 4: the same state bit for bit.
    let mut d = arm(&[]);
    d.push("bob", [1.0, 0.5, 0.0], 0.1).unwrap();
    for k in 0..200 {
        let y: Vec<f64> = (0..9)
            .map(|i| 0.3 * ((k + i) as f64 * 0.05).sin())
            .collect();
        d.set_motors(&y);
        d.step(0.01).unwrap();
    }
    assert_eq!(d.state(), a4.state());
}

#[test]
fn unknown_push_part_is_an_error() {
    let mut a = arm(&[("object", Value::Text("none".into()))]);
    let e = a.push("bob", [1.0, 0.0, 0.0], 0.1).unwrap_err().to_string();
    assert!(e.contains("tip or elbow"), "{e}");
}

#[test]
fn slosh_modes_match_the_spec_table() {
    // docs/model/muscle-arm.md §4.2: upright ω = 21.3 rad/s with share 0.18 at h = 0.10 m (the exact
    // h = 0.0995 m gives 21.25); the shallow layer (πR/4 deep, 0.25 m long) ω = 6.8 rad/s with
    // share 0.77.
    let h = 0.5 / (1000.0 * std::f64::consts::PI * 0.04f64.powi(2));
    assert!((h - 0.0995).abs() < 1e-3, "{h}");
    assert!((bottle::upright_lateral_omega(9.81, h) - 21.3).abs() < 0.1);
    assert!((bottle::upright_lateral_share(h) - 0.18).abs() < 0.005);
    let shallow = std::f64::consts::PI * 0.04 / 4.0;
    assert!((bottle::shallow_axial_omega(9.81, shallow, 0.25) - 6.8).abs() < 0.05);
    assert!((bottle::shallow_axial_share(shallow, 0.25) - 0.77).abs() < 0.01);
}

fn slosh_after_push(object: &str, force: [f64; 3], seconds: f64) -> (MuscleArm, Vec<Vec<f64>>) {
    let mut a = arm(&[("object", Value::Text(object.into()))]);
    let n = a.probes().len();
    let first = a.probes().iter().position(|c| c.name == "slosh0").unwrap();
    let mut out = vec![0.0; n];
    let mut rows = Vec::new();
    a.push("tip", force, 0.05).unwrap();
    for _ in 0..(seconds * 100.0) as usize {
        a.step(0.01).unwrap();
        a.read_probes(&mut out);
        rows.push(out[first..first + a.bottle.as_ref().unwrap().dofs.len()].to_vec());
    }
    (a, rows)
}

#[test]
fn bottles_rest_where_they_start() {
    // The start-up tensions balance the bottle: left alone, the tip stays within 1 mm and the
    // upright bottle's free water sinks m g / k_c = 0.2 mm into the bottom's contact spring.
    for object in ["bottle_horizontal", "bottle_across", "bottle_vertical"] {
        let (a, rows) = slosh_after_push(object, [0.0; 3], 2.0);
        let tip = a.tip();
        for (x, e) in tip.iter().zip([0.28, 0.0, -0.30]) {
            assert!((x - e).abs() < 1e-3, "{object}: tip {tip:?}");
        }
        for s in rows.last().unwrap() {
            assert!(s.abs() < 1e-3, "{object}: slosh {:?}", rows.last());
        }
    }
}

#[test]
fn horizontal_slosh_rings_near_its_mode() {
    // A 50 ms, 20 N shove along the bottle axis: the axial mass swings near the 1.1 Hz first
    // mode (the arm's own compliance and the stops shift it by a few per cent at most).
    let (_, rows) = slosh_after_push("bottle_horizontal", [20.0, 0.0, 0.0], 6.0);
    let s: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let crossings: Vec<usize> = (1..s.len())
        .filter(|&k| s[k - 1] < 0.0 && s[k] >= 0.0)
        .collect();
    assert!(crossings.len() >= 4, "{crossings:?}");
    let period = (crossings[crossings.len() - 1] - crossings[0]) as f64 * 0.01
        / (crossings.len() - 1) as f64;
    let f = 1.0 / period;
    assert!((f / 1.08 - 1.0).abs() < 0.1, "{f} Hz");
}

#[test]
fn a_bottle_across_the_forearm_sloshes_across_it() {
    // The same bottle turned a quarter about the vertical: its axial mass (slosh0) now takes a
    // sideways shove (world y) and rings near the 1.1 Hz mode, and the fore–aft shove that
    // rang it along the forearm moves it less than a fifth as much.
    let peak = |object: &str, force: [f64; 3]| {
        let (_, rows) = slosh_after_push(object, force, 3.0);
        rows.iter().map(|r| r[0].abs()).fold(0.0, f64::max)
    };
    let along = peak("bottle_horizontal", [20.0, 0.0, 0.0]);
    let across_sideways = peak("bottle_across", [0.0, 20.0, 0.0]);
    let across_fore_aft = peak("bottle_across", [20.0, 0.0, 0.0]);
    assert!(across_sideways > 0.005, "{across_sideways} m");
    assert!(
        across_fore_aft < across_sideways / 5.0,
        "{across_fore_aft} vs {across_sideways}"
    );
    assert!(along > 0.005, "{along} m");
}

#[test]
fn frozen_water_keeps_its_channels_at_rest() {
    // slosh = false holds the same masses rigidly; the record keeps the slosh columns (at 0),
    // so a scenario's figures and analyses run unchanged on the control.
    for object in ["bottle_horizontal", "bottle_across", "bottle_vertical"] {
        let live = arm(&[("object", Value::Text(object.into()))]);
        let mut frozen = arm(&[
            ("object", Value::Text(object.into())),
            ("slosh", Value::Bool(false)),
        ]);
        let names = |a: &MuscleArm| {
            a.probes()
                .iter()
                .map(|c| c.name.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(names(&live), names(&frozen), "{object}");
        frozen.push("tip", [20.0, 0.0, 0.0], 0.05).unwrap();
        let mut out = vec![0.0; frozen.probes().len()];
        for _ in 0..50 {
            frozen.step(0.01).unwrap();
            frozen.read_probes(&mut out);
            for (c, v) in frozen.probes().iter().zip(&out) {
                if c.name.starts_with("slosh") {
                    assert_eq!(*v, 0.0, "{object}: {}", c.name);
                }
            }
        }
    }
}

#[test]
fn the_rising_table_lifts_the_arm_onto_the_brush() {
    // docs/model/muscle-arm.md §4.4: the table rises over 2 s to 5 cm above the resting brush head and
    // lifts the arm, which then rests on it with part of its weight: the bristles are pressed
    // by less than their 1 cm travel and the normal force is below the whole arm's weight.
    let mut a = arm(&[("object", Value::Text("brush".into()))]);
    let rest = a.brush_head().unwrap()[2];
    for _ in 0..400 {
        a.step(0.01).unwrap();
    }
    let head = a.brush_head().unwrap()[2];
    let table = rest + 0.05;
    assert!(
        head < table && head > table - 0.01,
        "head {head}, table {table}"
    );
    let b = a.brush.as_ref().unwrap();
    let weight = (1.6 + 1.2 + 0.1) * 9.81;
    assert!(
        b.normal > 0.5 && b.normal < weight,
        "normal force {} N",
        b.normal
    );
    assert!(b.friction[0].hypot(b.friction[1]) <= 0.5 * b.normal + 1e-9);
}

#[test]
fn objects_and_camera_are_deterministic_for_a_seed() {
    // Same parameters, seed and commands: bit-identical states and sensors; another seed
    // changes only the camera's noise.
    let run = |object: &str, seed: u64| {
        let mut g = BTreeMap::new();
        g.insert("object".to_string(), Value::Text(object.into()));
        g.insert("camera".to_string(), Value::Bool(true));
        let mut a = MuscleArm::new(&registry().resolve(&g).unwrap(), seed).unwrap();
        let n = a.sensors().len();
        let mut x = vec![0.0; n];
        let mut out = Vec::new();
        for k in 0..150 {
            let y: Vec<f64> = (0..9)
                .map(|i| 0.3 * ((k + i) as f64 * 0.07).sin())
                .collect();
            a.set_motors(&y);
            a.step(0.01).unwrap();
            a.read_sensors(&mut x);
            out.extend(x.iter().map(|v| v.to_bits()));
        }
        out.extend(a.state().iter().map(|v| v.to_bits()));
        out
    };
    for object in ["bottle_horizontal", "bottle_vertical", "brush"] {
        assert_eq!(run(object, 7), run(object, 7), "{object}");
    }
    assert_ne!(run("brush", 7), run("brush", 8));
}

#[test]
fn a_stiff_still_hand_holds_the_tip() {
    // docs/model/muscle-arm.md §4.5 hold(): the hand freezes where it takes the tip (k_h = 2000 N/m).
    // With the motors swinging ±0.5 at 0.8 Hz, the held tip moves a small fraction of the free
    // one. In statics an arm of tip stiffness k_a against a hand of k_h keeps k_a / (k_a + k_h)
    // of its motion; the bound 0.3 allows any k_a below 850 N/m.
    let spread = |hold: bool| {
        let mut a = arm(&[("object", Value::Text("none".into()))]);
        if hold {
            a.set_param("hand_amplitude", &Value::Num(0.0)).unwrap();
            a.set_param("hand_stiffness", &Value::Num(2000.0)).unwrap();
        }
        let mut ys = Vec::new();
        for k in 0..400 {
            let y: Vec<f64> = (0..9)
                .map(|i| 0.5 * (std::f64::consts::TAU * 0.8 * k as f64 * 0.01 + i as f64).sin())
                .collect();
            a.set_motors(&y);
            a.step(0.01).unwrap();
            if k >= 200 {
                ys.push(a.tip());
            }
        }
        let n = ys.len() as f64;
        (0..3)
            .map(|c| {
                let m = ys.iter().map(|p| p[c]).sum::<f64>() / n;
                ys.iter().map(|p| (p[c] - m).powi(2)).sum::<f64>() / n
            })
            .sum::<f64>()
            .sqrt()
    };
    let (free, held) = (spread(false), spread(true));
    assert!(held < 0.3 * free, "held {held} m, free {free} m");
}

#[test]
fn the_scene_drawn_from_the_probes_puts_the_forearm_end_at_the_physical_tip() {
    // The scene uses the analytic forward kinematics of the recorded joint angles; the tip
    // probe is rapier's. They must agree to the joint solver's drift, well under a millimetre.
    use somalab_core::{Role, Scene, Shape};
    let mut arm = arm(&[("object", Value::Text("pendulum".into()))]);
    let y: Vec<f64> = (0..arm.motors().len())
        .map(|i| 0.6 * ((i % 3) as f64 - 1.0))
        .collect();
    arm.set_motors(&y);
    for _ in 0..100 {
        arm.step(0.01).unwrap();
    }
    let mut p = vec![0.0; arm.probes().len()];
    arm.read_probes(&mut p);
    let mut scene = Scene::default();
    arm.scene(&p, &mut scene);
    let tip = arm.tip();
    let forearm_end = scene
        .shapes
        .iter()
        .rev()
        .filter_map(|s| match s {
            Shape::Rod {
                b,
                role: Role::Link,
                ..
            } => Some(*b),
            _ => None,
        })
        .next()
        .unwrap();
    let d = (0..3)
        .map(|k| (forearm_end[k] - tip[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(d < 1e-4, "forearm end {forearm_end:?}, tip {tip:?}");
    let cables = scene
        .shapes
        .iter()
        .filter(|s| matches!(s, Shape::Cable { .. }))
        .count();
    assert_eq!(cables, arm.motors().len());
    assert!(
        scene.shapes.iter().any(|s| matches!(s, Shape::Ball { .. })),
        "no bob"
    );
}

#[test]
fn the_hand_is_recorded_and_drawn_where_it_pulls() {
    // docs/model/muscle-arm.md §4.5: the hand's point is where it took the tip plus
    // A sin(2π f t) along its axis; the probes carry it (and its stiffness, 0 without a hand)
    // so that a recording draws the hand and its spring to the tip.
    use somalab_core::{Role, Scene, Shape};
    let mut a = arm(&[("object", Value::Text("none".into()))]);
    let probe = |a: &MuscleArm, name: &str| {
        let mut p = vec![0.0; a.probes().len()];
        a.read_probes(&mut p);
        p[a.probes().iter().position(|c| c.name == name).unwrap()]
    };
    let hands = |a: &MuscleArm| {
        let mut p = vec![0.0; a.probes().len()];
        a.read_probes(&mut p);
        let mut scene = Scene::default();
        a.scene(&p, &mut scene);
        scene
            .shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Ball {
                    center,
                    role: Role::Marker,
                    ..
                } => Some(*center),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    a.step(0.01).unwrap();
    assert_eq!(probe(&a, "hand_k"), 0.0);
    assert_eq!(probe(&a, "hand_z"), a.tip()[2], "no hand: the tip");
    assert!(hands(&a).is_empty());
    let start = a.tip();
    for (k, v) in [
        ("hand_axis", Value::Text("z".into())),
        ("hand_amplitude", Value::Num(0.05)),
        ("hand_frequency", Value::Num(0.5)),
        ("hand_stiffness", Value::Num(300.0)),
    ] {
        a.set_param(k, &v).unwrap();
    }
    for _ in 0..50 {
        a.step(0.01).unwrap();
    }
    // Taken at the tip where it was (one physics step after `start`, which moves it by far
    // less than a millimetre at rest); at t = 0.51 s the point is 0.05 sin(π · 0.51) up.
    let lift = 0.05 * (std::f64::consts::PI * a.time()).sin();
    assert_eq!(probe(&a, "hand_k"), 300.0);
    assert!((probe(&a, "hand_x") - start[0]).abs() < 1e-3);
    assert!((probe(&a, "hand_z") - (start[2] + lift)).abs() < 1e-3);
    let drawn = hands(&a);
    assert_eq!(drawn.len(), 1);
    assert_eq!(drawn[0][2], probe(&a, "hand_z"));
    a.set_param("hand_stiffness", &Value::Num(0.0)).unwrap();
    a.step(0.01).unwrap();
    assert!(hands(&a).is_empty(), "a released hand is not drawn");
}

/// The same arm with its links and joints in MuJoCo (`body.backend = "mujoco"`): the rest pose,
/// the statics and the determinism hold, and a driven run follows the rapier one.
#[cfg(feature = "mujoco")]
mod on_mujoco {
    use super::*;

    fn mj(extra: &[(&str, Value)]) -> MuscleArm {
        let mut all = vec![("backend", Value::Text("mujoco".into()))];
        all.extend(extra.iter().cloned());
        arm(&all)
    }

    #[test]
    fn the_rest_pose_and_the_statics_are_the_rapier_arms() {
        let a = mj(&[]);
        assert_rest_pose(&a);
        // The pretension solve is the body's, so the start-up tensions are identical.
        assert_eq!(a.initial_tensions, arm(&[]).initial_tensions);
        let mut a = a;
        assert_holds_still(&mut a);
    }

    #[test]
    fn a_driven_arm_follows_the_rapier_arm_and_reruns_bit_for_bit() {
        // 3 s of the same commands (±0.3 of the stroke) and a push on the bob: the tips stay
        // within 2 mm of each other while they move by centimetres (the engines' integrators
        // and joint limits differ at the solver's tolerance, not in the model).
        let drive = |a: &mut MuscleArm| {
            a.push("bob", [1.0, 0.5, 0.0], 0.1).unwrap();
            let mut path = Vec::new();
            for k in 0..300 {
                let y: Vec<f64> = (0..9)
                    .map(|i| 0.3 * ((k + 7 * i) as f64 * 0.05).sin())
                    .collect();
                a.set_motors(&y);
                a.step(0.01).unwrap();
                path.push(a.tip());
            }
            (path, a.state())
        };
        let (on_mj, s1) = drive(&mut mj(&[]));
        let (_, s2) = drive(&mut mj(&[]));
        assert_eq!(
            s1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            s2.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        let (on_rapier, _) = drive(&mut arm(&[]));
        let (mut worst, mut moved) = (0.0f64, 0.0f64);
        for (a, b) in on_mj.iter().zip(&on_rapier) {
            let d = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
            worst = worst.max(d);
            moved = moved.max(
                (0..3)
                    .map(|k| (a[k] - on_mj[0][k]).powi(2))
                    .sum::<f64>()
                    .sqrt(),
            );
        }
        assert!(moved > 0.01, "the tip moved {moved} m");
        assert!(
            worst < 0.002,
            "the tips parted by {worst} m (moved {moved} m)"
        );
    }
}

/// A hand on the frontal wheel (`wheel_guide_speed`, `wheel_guide_gain`) turns it at its speed:
/// the wheel lags the hand by the axle's load over the gain, I ω̇ = g (ω* − ω) − load, so ten
/// times the gain leaves a tenth of the lag (the load, the idle arm dragged round
/// through the crank spring, is the same in both). The implicit step keeps the stiffer hand,
/// beyond the explicit limit 2 I/h (40 N·m·s/rad with 1 ms physics steps), stable; letting
/// go leaves the wheel to its friction.
#[test]
fn a_guiding_hand_turns_the_wheel_at_its_speed() {
    let mut a = arm(&[("object", Value::Text("wheel_frontal".into()))]);
    let at = a
        .probes()
        .iter()
        .position(|c| c.name == "wheel_speed")
        .unwrap();
    let mut out = vec![0.0; a.probes().len()];
    let mut lag_over = |a: &mut MuscleArm, seconds: f64| {
        let mut worst = 0.0f64;
        let mut last = 0.0;
        for k in 0..(seconds * 100.0) as usize {
            a.step(0.01).unwrap();
            a.read_probes(&mut out);
            last = out[at];
            if k >= 100 {
                worst = worst.max((last + 3.0).abs());
            }
        }
        (worst, last)
    };
    a.set_param("wheel_guide_speed", &Value::Num(-3.0)).unwrap();
    a.set_param("wheel_guide_gain", &Value::Num(100.0)).unwrap();
    let (soft, _) = lag_over(&mut a, 3.0);
    a.set_param("wheel_guide_gain", &Value::Num(1000.0))
        .unwrap();
    let (stiff, _) = lag_over(&mut a, 3.0);
    assert!(
        soft > 0.0 && soft < 0.05,
        "lag at 100 N·m·s/rad: {soft} rad/s"
    );
    assert!(
        stiff < soft / 5.0,
        "lag {stiff} at 1000 against {soft} at 100"
    );
    a.set_param("wheel_guide_gain", &Value::Num(0.0)).unwrap();
    let (_, free) = lag_over(&mut a, 3.0);
    assert!(
        free.abs() < 2.0,
        "let go, the wheel still turns at {free} rad/s"
    );
    // Not on a body without the wheel, and never a negative gain.
    assert!(a.set_param("wheel_guide_gain", &Value::Num(-1.0)).is_err());
    assert!(a
        .set_param("wheel_guide_speed", &Value::Num(f64::NAN))
        .is_err());
    let mut bare = arm(&[("object", Value::Text("none".into()))]);
    assert!(bare
        .set_param("wheel_guide_speed", &Value::Num(1.0))
        .is_err());
}

#[test]
fn the_rotators_lever_scales_their_moment_arm_and_the_arm_still_holds() {
    // Doubling the rotators' insertion offset about doubles their humeral-rotation moment arm
    // (a lever about the upper arm's axis; the line of pull turns a little as the insertion
    // moves away from the origin on the torso, so slightly less than twice), and the start-up
    // tensioning still finds taut tendons that hold the arm still.
    let q = [0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2];
    let rotation_arm = |lever: f64| {
        let m = muscles()
            .into_iter()
            .find(|m| m.name == "internal_rotator")
            .map(|m| geometry::with_rotator_lever(m, lever))
            .unwrap();
        geometry::moment_arms(&q, &[m.path.as_slice()])[0][2]
    };
    let (one, two) = (rotation_arm(1.0), rotation_arm(2.0));
    assert!((1.9..2.0).contains(&(two / one)), "{one} m → {two} m");
    let mut a = arm(&[("rotator_lever", Value::Num(2.0))]);
    assert_holds_still(&mut a);
}

//! The simulator validation tests of docs/model/reservoir.md §4.5 (i)–(vi), the energy check that makes
//! dropping the velocity-product terms admissible, and the statics against a hand estimate.

use super::*;

fn quiet(cfg: SoftArmConfig) -> SoftArm {
    SoftArm::new(SoftArmConfig {
        heterogeneity: 0.0,
        sensor_noise: 0.0,
        ..cfg
    })
    .unwrap()
}

/// Mapping A1 of docs/model/reservoir.md §3.1 with g = 1 on [1, 3] bar (repeated here: bodies do not
/// depend on the readout crate).
fn a1(x: f64, y: f64) -> [f64; 3] {
    let mut m = [0.0; 3];
    for (i, deg) in MUSCLE_ANGLES_DEG.iter().enumerate() {
        let phi = deg.to_radians();
        m[i] = (2.0 + x * phi.cos() + y * phi.sin()).clamp(1.0, 3.0);
    }
    m
}

fn settle(arm: &mut SoftArm, seconds: f64) {
    for _ in 0..(seconds / arm.config().control_dt).round() as usize {
        arm.advance().unwrap();
    }
}

#[test]
fn equal_pressures_hang_straight_and_symmetric() {
    let mut arm = quiet(SoftArmConfig::default());
    settle(&mut arm, 3.0);
    for s in arm.q().chunks(3) {
        assert!(s[0].hypot(s[1]) < 1e-6, "bend {s:?}");
    }
    let tip = arm.tip();
    assert!(tip.x.abs() < 1e-9 && tip.y.abs() < 1e-9);
    // Hanging: the tip is below the base by about the total length.
    assert!((tip.z + 1.05).abs() < 0.02, "tip z {}", tip.z);
    let ext: Vec<f64> = arm.q().chunks(3).map(|s| s[2]).collect();
    // Upper segments carry more weight, so they extend more.
    assert!(ext.windows(2).all(|w| w[0] >= w[1]), "{ext:?}");
}

#[test]
fn a_command_towards_x_bends_every_segment_towards_x_by_the_estimated_amount() {
    let mut arm = quiet(SoftArmConfig::default());
    arm.command(a1(1.0, 0.0));
    settle(&mut arm, 6.0);
    let tip = arm.tip();
    assert!(tip.x > 0.05, "tip {tip:?}");
    // The muscles are mirror-symmetric about y only, so a command along x bends along x to
    // first order; the quadratic terms of the force law leave a few per cent across.
    assert!(tip.y.abs() < 0.05 * tip.x, "tip {tip:?}");
    // A rotation about −y tilts towards +x: b < 0, a = 0 for every segment.
    let cfg = arm.config().clone();
    let bends: Vec<f64> = arm.q().chunks(3).map(|s| -s[1]).collect();
    for (s, q) in arm.q().chunks(3).enumerate() {
        assert!(
            q[1] < 0.0 && q[0].abs() < 0.1 * q[1].abs(),
            "segment {s}: {q:?}"
        );
    }
    // Hand estimate of the bend of one segment: moment of the pressure differences over the
    // small-angle bending stiffness of springs and muscles (1.5 k r² each), plus the gravity
    // moment of the plates below. Terms of the line tensions' geometry are left out, and they
    // nearly cancel (muscles pull and springs push about equally hard at rest), so the
    // simulation should agree to about 20 %.
    let l0 = cfg.chord();
    let area = std::f64::consts::PI * cfg.pam_radius.powi(2);
    let alpha = cfg.pam_braid_deg.to_radians();
    let (a, b) = (3.0 / alpha.tan().powi(2), 1.0 / alpha.sin().powi(2));
    let r = cfg.muscle_radius;
    let moment: f64 = MUSCLE_ANGLES_DEG
        .iter()
        .zip(a1(1.0, 0.0))
        .map(|(deg, p)| (p - 2.0) * 1e5 * area * (a - b) * r * deg.to_radians().cos())
        .sum();
    let muscle_k = 2.0 * 1e5 * area * 2.0 * a / l0;
    let stiffness = 1.5 * cfg.spring_stiffness * cfg.spring_radius.powi(2) + 1.5 * muscle_k * r * r;
    let last = bends[3];
    let estimate = moment / (stiffness + cfg.plate_mass * G * l0 / 2.0);
    assert!(
        (last / estimate - 1.0).abs() < 0.2,
        "tip segment bends {last:.4} rad, estimate {estimate:.4} rad"
    );
    // Segments nearer the base carry the weight of more plates, which straightens them.
    assert!(bends.windows(2).all(|w| w[0] <= w[1] + 1e-9), "{bends:?}");
}

#[test]
fn a_command_along_the_mirror_axis_bends_exactly_along_it() {
    let mut arm = quiet(SoftArmConfig::default());
    arm.command(a1(0.0, 1.0));
    settle(&mut arm, 3.0);
    let tip = arm.tip();
    assert!(tip.y > 0.05 && tip.x.abs() < 1e-9, "tip {tip:?}");
}

#[test]
fn the_step_response_is_smooth_and_low_pass() {
    let mut arm = quiet(SoftArmConfig::default());
    arm.command(a1(1.0, 0.0));
    let mut xs = Vec::new();
    for _ in 0..80 {
        arm.advance().unwrap();
        xs.push(arm.tip().x);
    }
    let last = *xs.last().unwrap();
    let overshoot = xs.iter().cloned().fold(f64::MIN, f64::max) / last - 1.0;
    assert!(overshoot < 0.1, "overshoot {overshoot}");
    // The pressure lag alone delays the 63 % point to τ_p = 0.3 s; the body adds to it.
    let t63 = xs.iter().position(|&x| x >= 0.632 * last).unwrap() as f64 * 0.1 + 0.1;
    assert!(t63 >= 0.3, "63 % rise at {t63} s");
}

#[test]
fn the_imu_reads_one_g_up_and_no_rotation_at_rest() {
    let mut arm = quiet(SoftArmConfig::default());
    settle(&mut arm, 8.0);
    let s = arm.sense();
    assert_eq!(s.len(), 48);
    for seg in 0..4 {
        let acc = &s[12 * seg + 6..12 * seg + 9];
        let gyro = &s[12 * seg + 9..12 * seg + 12];
        assert!((acc[2] - 1.0).abs() < 1e-6 && acc[0].abs() < 1e-6 && acc[1].abs() < 1e-6);
        assert!(gyro.iter().all(|g| g.abs() < 1e-6));
        // Pressures are the commanded 2 bar; stretch is ten times the muscle length in m.
        assert!(s[12 * seg + 3..12 * seg + 6]
            .iter()
            .all(|p| (p - 2.0).abs() < 1e-9));
        assert!((s[12 * seg] - 10.0 * arm.muscle_length(seg, 0)).abs() < 1e-12);
    }
    let names = arm.sensor_names();
    assert_eq!(names[0], "s1.stretch1");
    assert_eq!(names[3], "s1.pressure1");
    assert_eq!(names[6], "s1.acc_x");
    assert_eq!(names[11], "s1.gyro_z");
    assert_eq!(names[47], "s4.gyro_z");
}

#[test]
fn a_payload_lowers_the_static_deflection() {
    let deflection = |payload: f64| {
        let mut arm = quiet(SoftArmConfig {
            payload,
            ..Default::default()
        });
        arm.command(a1(1.0, 0.0));
        settle(&mut arm, 6.0);
        arm.tip().x
    };
    let (free, loaded) = (deflection(0.0), deflection(0.25));
    // Hanging, the payload's weight adds a restoring moment at every segment.
    assert!(loaded < free && loaded > 0.8 * free, "{free} → {loaded}");
}

#[test]
fn the_unforced_arm_loses_energy_monotonically() {
    let mut arm = quiet(SoftArmConfig::default());
    arm.q = DVector::from_vec(vec![
        0.2, -0.1, 0.01, -0.1, 0.15, 0.0, 0.05, 0.1, -0.01, 0.1, 0.0, 0.005,
    ]);
    arm.kinematics();
    let mut last = arm.energy();
    let start = last;
    for _ in 0..30 {
        arm.advance().unwrap();
        let e = arm.energy();
        assert!(e <= last + 1e-6 * start.abs(), "{last} → {e}");
        last = e;
    }
}

#[test]
fn one_seed_gives_a_bitwise_identical_trace() {
    let trace = |seed| {
        let mut arm = SoftArm::new(SoftArmConfig {
            seed,
            ..Default::default()
        })
        .unwrap();
        let mut out = Vec::new();
        for t in 0..20 {
            let phase = t as f64 * std::f64::consts::TAU / 75.0;
            arm.command(a1(-phase.sin(), phase.cos()));
            arm.advance().unwrap();
            out.extend(arm.sense());
        }
        out
    };
    let a = trace(3);
    assert_eq!(
        a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        trace(3).iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert_ne!(a, trace(4));
}

#[test]
fn bad_parameters_are_rejected_by_name() {
    let e = SoftArm::new(SoftArmConfig {
        tau_p: -0.1,
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("tau_p"), "{e}");
    let e = SoftArm::new(SoftArmConfig {
        p_max: 0.5,
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("p_max"), "{e}");
}

#[test]
fn plate_jacobians_match_differences_of_the_whole_chain() {
    // A bent, stretched pose, away from the straight arm's symmetries.
    let mut arm = quiet(SoftArmConfig::default());
    let n = arm.config().segments;
    for (k, v) in arm.q.iter_mut().enumerate() {
        *v = [0.3, -0.2, 0.004][k % 3] * (1.0 + 0.37 * (k / 3) as f64);
    }
    arm.kinematics();
    let q: Vec<f64> = arm.q.iter().copied().collect();
    let (mut plus, mut minus) = (Vec::new(), Vec::new());
    // Central differences of `forward` with a larger step than the arm's own: the two agree
    // to the truncation error, O(h²) of the poses' curvature (≈ 1e-8 at h = 1e-5).
    let h = 1e-5;
    for j in 0..3 * n {
        let mut qp = q.clone();
        qp[j] += h;
        geometry::forward(&qp, arm.chord, &arm.base, &mut plus);
        qp[j] -= 2.0 * h;
        geometry::forward(&qp, arm.chord, &arm.base, &mut minus);
        for b in 0..n {
            let dv = (plus[b].0 - minus[b].0) / (2.0 * h);
            let w = (plus[b].1 - minus[b].1) / (2.0 * h) * arm.poses[b].1.transpose();
            let dw = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
            for k in 0..3 {
                assert!(
                    (arm.jv[b][(k, j)] - dv[k]).abs() < 1e-7,
                    "J_v plate {b} q{j} row {k}: {} against {}",
                    arm.jv[b][(k, j)],
                    dv[k]
                );
                assert!(
                    (arm.jw[b][(k, j)] - dw[k]).abs() < 1e-6,
                    "J_ω plate {b} q{j} row {k}: {} against {}",
                    arm.jw[b][(k, j)],
                    dw[k]
                );
            }
        }
    }
}

#[test]
fn the_mass_matrix_is_the_plates_kinetic_energy() {
    // M from its definition, Σ_b m_b J_vᵀJ_v + J_ωᵀ (R I Rᵀ) J_ω with full products, at a bent
    // pose with a payload on the tip plate.
    let mut arm = quiet(SoftArmConfig {
        payload: 0.05,
        ..SoftArmConfig::default()
    });
    for (k, v) in arm.q.iter_mut().enumerate() {
        *v = [0.25, 0.4, -0.002][k % 3] * (1.0 - 0.2 * (k / 3) as f64);
    }
    arm.kinematics();
    let (r, mp) = (arm.cfg.plate_radius, arm.cfg.plate_mass);
    let inertia = Matrix3::from_diagonal(&Vector3::new(
        mp * r * r / 4.0,
        mp * r * r / 4.0,
        mp * r * r / 2.0,
    ));
    let dof = 3 * arm.cfg.segments;
    let mut expected = DMatrix::<f64>::zeros(dof, dof);
    for b in 0..arm.cfg.segments {
        let rot = arm.poses[b].1;
        let iw = DMatrix::from_column_slice(3, 3, (rot * inertia * rot.transpose()).as_slice());
        expected += arm.body_mass(b) * arm.jv[b].transpose() * &arm.jv[b]
            + arm.jw[b].transpose() * iw * &arm.jw[b];
    }
    let m = arm.mass_matrix();
    assert!(
        (&m - &expected).norm() < 1e-12 * expected.norm(),
        "{m} against {expected}"
    );
    assert_eq!(m, m.transpose());
}

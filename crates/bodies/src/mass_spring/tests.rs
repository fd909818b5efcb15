use std::collections::BTreeMap;

use super::*;

fn net(sets: &[(&str, f64)], seed: u64) -> MassSpring {
    let mut g = BTreeMap::new();
    for (k, v) in sets {
        g.insert(k.to_string(), Value::Num(*v));
    }
    MassSpring::new(&registry().resolve(&g).unwrap(), seed).unwrap()
}

fn lengths(b: &MassSpring) -> Vec<f64> {
    let mut out = vec![0.0; b.sensors().len()];
    b.read_sensors(&mut out);
    out
}

#[test]
fn at_rest_without_input_every_spring_keeps_its_rest_length() {
    let mut b = net(&[], 1);
    let rest: Vec<f64> = b.springs().iter().map(|s| s.rest).collect();
    assert_eq!(lengths(&b), rest);
    for _ in 0..100 {
        b.step(0.01).unwrap();
    }
    assert_eq!(lengths(&b), rest, "no force, no motion");
    // Delaunay edges of 20 points: 3n − 3 − h sensors.
    let h = b.fixed().iter().filter(|f| **f).count();
    assert_eq!(b.sensors().len(), 3 * 20 - 3 - h);
}

#[test]
fn without_damping_a_pushed_network_keeps_its_energy() {
    // Semi-implicit Euler is symplectic: the energy error stays bounded, of order h·ω_max
    // (ω_max² ≲ Σ k₁ of a node's springs / m ≈ 6 · 80 / 1, so ω_max ≈ 22 rad/s; at h = 1e-4 s
    // the bound is ≈ 0.2 %). We allow 1 %.
    let mut b = net(
        &[
            ("d1_min", 0.0),
            ("d1_max", 0.0),
            ("d3_max", 0.0),
            ("max_step", 1e-4),
        ],
        2,
    );
    let node = (0..20).find(|&i| !b.fixed()[i]).unwrap();
    b.push(&format!("node{node}"), [3.0, -2.0, 0.0], 0.05)
        .unwrap();
    for _ in 0..10 {
        b.step(0.01).unwrap();
    }
    let e0 = b.energy();
    assert!(e0 > 1e-4, "the push put energy in: {e0}");
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        b.step(0.01).unwrap();
        worst = worst.max((b.energy() / e0 - 1.0).abs());
    }
    assert!(worst < 0.01, "energy drift {worst}");
}

#[test]
fn with_damping_the_energy_only_falls_and_the_network_comes_to_rest() {
    // dE/dt = −Σ (d₁ l̇² + d₃ l̇⁴) ≤ 0 when no input acts.
    let mut b = net(&[], 3);
    let node = (0..20).find(|&i| !b.fixed()[i]).unwrap();
    b.push(&format!("node{node}"), [5.0, 0.0, 0.0], 0.05)
        .unwrap();
    for _ in 0..10 {
        b.step(0.01).unwrap();
    }
    let start = b.energy();
    let mut last = start;
    for _ in 0..3000 {
        b.step(0.01).unwrap();
        let e = b.energy();
        assert!(e <= last * (1.0 + 1e-3) + 1e-12, "energy rose {last} → {e}");
        last = e;
    }
    assert!(last < 1e-6 * start, "still moving: {last} J of {start} J");
}

#[test]
fn under_a_constant_input_the_hull_takes_up_the_whole_input_force() {
    // Newton's third law: at equilibrium the free nodes carry no net force, so the springs'
    // pull on the fixed hull nodes balances the sum of the input forces. After 40 s the
    // slowest mode (decay time ≲ 2m/d₁_min = 4 s) leaves at most e⁻¹⁰ ≈ 5e-5 of the ≈ 4 N
    // input unbalanced: 1e-3 N is the tolerance.
    let mut b = net(&[], 4);
    b.set_motors(&[0.8]);
    for _ in 0..4000 {
        b.step(0.01).unwrap();
    }
    b.forces();
    let input: f64 = b
        .input_nodes()
        .iter()
        .map(|i| b.gain * i.weight * 0.8)
        .sum();
    let mut on_hull = [0.0, 0.0];
    for i in 0..b.positions().len() {
        if b.fixed()[i] {
            on_hull[0] += b.force[i][0];
            on_hull[1] += b.force[i][1];
        } else {
            let f = b.force[i];
            assert!(
                f[0].hypot(f[1]) < 1e-3,
                "free node {i} not in equilibrium: {f:?}"
            );
        }
    }
    // Inputs act on free nodes only, so the hull's forces are spring forces alone.
    assert!((on_hull[0] - input).abs() < 1e-3, "{on_hull:?} vs {input}");
    assert!(on_hull[1].abs() < 1e-3);
    assert!(input.abs() > 0.1, "the input did act");
}

#[test]
fn one_seed_one_network_and_bad_input_is_named() {
    let (a, b, c) = (net(&[], 5), net(&[], 5), net(&[], 6));
    assert_eq!(a.springs(), b.springs());
    assert_eq!(a.input_nodes(), b.input_nodes());
    assert_ne!(a.rest_positions(), c.rest_positions());
    let mut g = BTreeMap::new();
    g.insert("k1_min".into(), Value::Num(90.0));
    let e = MassSpring::new(&registry().resolve(&g).unwrap(), 1)
        .err()
        .unwrap();
    assert!(e.to_string().contains("body.k1_max"), "{e}");
    let mut a = a;
    let hull = (0..20).find(|&i| a.fixed()[i]).unwrap();
    let e = a.push(&format!("node{hull}"), [1.0; 3], 0.1).unwrap_err();
    assert!(e.to_string().contains("fixed"), "{e}");
    assert!(a.push("elbow", [1.0; 3], 0.1).is_err());
}

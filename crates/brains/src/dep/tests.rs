//! Open-loop tests with exact answers (docs/model/dep.md §9.1).

use super::*;

fn run_open_loop(dep: &mut Dep, n: usize, mut x: impl FnMut(usize) -> Vec<f64>) -> Vec<f64> {
    let mut y = vec![0.0; dep.n_outputs()];
    for t in 0..n {
        dep.step(&x(t), &mut y);
    }
    y
}

/// U1: circular input converges to Ĉ = κ R(ωθ), eigenvalues κ e^{±iωθ}.
#[test]
fn u1_circular_input_gives_rotation() {
    let omega = 2.0 * std::f64::consts::PI / 100.0;
    for theta in [1usize, 8, 25] {
        let kappa = 0.7;
        let mut dep = Dep::new(DepConfig::canonical(2, kappa, 1000, theta)).unwrap();
        run_open_loop(&mut dep, 20_000, |t| {
            let a = omega * t as f64;
            vec![a.cos(), a.sin()]
        });
        let phi = omega * theta as f64;
        let expect = [
            kappa * phi.cos(),
            -kappa * phi.sin(),
            kappa * phi.sin(),
            kappa * phi.cos(),
        ];
        // χ vᵀ for x = (cos, sin) is 2 sin²(ω/2) R(ωθ) exactly per period; the EMA over τ = 1000
        // ticks with a 100-tick period leaves a ripple of order 1/(2π·10) of the amplitude's
        // harmonic, which the spec measured below 0.006.
        for (a, b) in dep.c_hat().iter().zip(expect) {
            assert!(
                (a - b).abs() < 0.006,
                "theta {theta}: {:?} vs {expect:?}",
                dep.c_hat()
            );
        }
        let c00 = dep.c()[0];
        let predicted = 2.0 * (omega / 2.0).sin().powi(2) * phi.cos();
        assert!((c00 - predicted).abs() < 0.01 * 2.0 * (omega / 2.0).sin().powi(2));
        let ev = dep.eigenvalues();
        assert!((ev[0].0.hypot(ev[0].1) - kappa).abs() < 0.006);
        assert!((ev[0].1.abs().atan2(ev[0].0) - phi).abs() < 0.01);
    }
}

/// U2: a 1-D sinusoid gives Ĉ = κ·sign(cos ωθ).
#[test]
fn u2_one_d_sinusoid_sign() {
    let omega = 2.0 * std::f64::consts::PI / 100.0;
    for (theta, sign) in [(10usize, 1.0), (40, -1.0)] {
        let mut dep = Dep::new(DepConfig::canonical(1, 0.5, 500, theta)).unwrap();
        run_open_loop(&mut dep, 5000, |t| vec![(omega * t as f64).sin()]);
        assert!(
            (dep.c_hat()[0] - 0.5 * sign).abs() < 1e-6,
            "{}",
            dep.c_hat()[0]
        );
    }
}

/// U3: a delay pair with M = [1, −1] gives κ(1/√2, −1/√2) under per-neuron norm 4.1, and
/// κ(½, −½) under 4.2.
#[test]
fn u3_delay_pair() {
    let omega = 2.0 * std::f64::consts::PI / 100.0;
    for (norm, a) in [
        (Normalization::PerNeuron, std::f64::consts::FRAC_1_SQRT_2),
        (Normalization::PerNeuronLpz, 0.5),
    ] {
        let mut cfg = DepConfig::canonical(1, 1.0, 1000, 8);
        cfg.delay = 50;
        cfg.normalization = norm;
        let mut dep = Dep::new(cfg).unwrap();
        assert_eq!(dep.m(), &[1.0, -1.0]);
        run_open_loop(&mut dep, 20_000, |t| vec![(omega * t as f64).cos()]);
        let ch = dep.c_hat();
        assert!(
            (ch[0] - a).abs() < 0.01 && (ch[1] + a).abs() < 0.01,
            "{norm:?}: {ch:?}"
        );
    }
}

/// U4: ramp input: first update at t = θ+1, then C₀₀ = 1 − (1−u)^{t−θ}.
#[test]
fn u4_start_and_latency() {
    let theta = 5;
    let tau = 10;
    let u = 1.0 / tau as f64;
    let mut dep = Dep::new(DepConfig::canonical(1, 1.0, tau, theta)).unwrap();
    let mut y = [0.0];
    for t in 0..30usize {
        dep.step(&[t as f64], &mut y);
        let expect = if t > theta {
            1.0 - (1.0 - u).powi((t - theta) as i32)
        } else {
            0.0
        };
        assert!(
            (dep.c()[0] - expect).abs() < 1e-12,
            "t {t}: {} vs {expect}",
            dep.c()[0]
        );
    }
}

/// U5: constant input makes C decay as (1−u)^t, and Ĉ → 0 once ‖C‖ ≪ ε.
#[test]
fn u5_decay() {
    let mut cfg = DepConfig::canonical(1, 1.0, 10, 0);
    cfg.c0 = 1.0;
    cfg.epsilon = 1e-6;
    let mut dep = Dep::new(cfg).unwrap();
    run_open_loop(&mut dep, 200, |_| vec![0.3]);
    let expected = (0.9f64).powi(199);
    assert!((dep.c()[0] - expected).abs() < 1e-15);
    assert!(dep.c_hat()[0].abs() < 1e-3);
}

/// U6: with Ĉ fixed and y held at c, h steps by −clip(ε_h c, ±0.05) − 0.001 h and approaches
/// −clip(ε_h c)/0.001 (docs/model/dep.md §6).
#[test]
fn u6_bias_integrator() {
    // τ of 10⁹ ticks keeps C at c0 = 1, so Ĉ = 1; the input is chosen so that y = c exactly.
    let mut cfg = DepConfig::canonical(1, 1.0, 1_000_000_000, 0);
    cfg.bias_rate = 0.05;
    cfg.c0 = 1.0;
    let mut dep = Dep::new(cfg).unwrap();
    let c = 0.4f64;
    let mut y = [0.0];
    let mut y_prev = 0.0f64;
    for t in 0..20_000 {
        let h = dep.h()[0];
        let h_next = if t >= 1 {
            h - (0.05 * y_prev).clamp(-0.05, 0.05) - 0.001 * h
        } else {
            h
        };
        dep.step(&[c.atanh() - h_next], &mut y);
        assert!((dep.h()[0] - h_next).abs() < 1e-12, "t {t}");
        assert!((y[0] - c).abs() < 1e-9, "t {t}: y {}", y[0]);
        y_prev = y[0];
    }
    let limit = -(0.05 * c) / 0.001;
    assert!(
        (dep.h()[0] - limit).abs() / limit.abs() < 1e-6,
        "{}",
        dep.h()[0]
    );
}

/// U7: after a passive kick, DEP develops C ≠ 0 while plain DHL stays at exactly 0 (y ≡ 0).
#[test]
fn u7_dep_versus_dhl() {
    let kick = |t: usize| {
        let a = if t < 200 {
            (t as f64 * 0.1).sin() * (-(t as f64) / 50.0).exp()
        } else {
            0.0
        };
        vec![a, 0.5 * a]
    };
    let mut dep = Dep::new(DepConfig::canonical(2, 0.5, 100, 8)).unwrap();
    run_open_loop(&mut dep, 300, kick);
    assert!(dep.c().iter().any(|c| c.abs() > 1e-6));
    let mut cfg = DepConfig::canonical(2, 0.5, 100, 8);
    cfg.rule = Rule::Dhl;
    let mut dhl = Dep::new(cfg).unwrap();
    let y = run_open_loop(&mut dhl, 300, kick);
    assert!(dhl.c().iter().all(|c| *c == 0.0));
    assert!(y.iter().all(|v| *v == 0.0));
}

/// U8: scaling all sensors leaves Ĉ unchanged.
#[test]
fn u8_scale_invariance() {
    let omega = 0.07;
    let sig = |s: f64| {
        move |t: usize| {
            vec![
                s * (omega * t as f64).sin(),
                s * (1.3 * omega * t as f64).cos(),
            ]
        }
    };
    let mut a = Dep::new(DepConfig::canonical(2, 0.8, 50, 3)).unwrap();
    let mut b = Dep::new(DepConfig::canonical(2, 0.8, 50, 3)).unwrap();
    run_open_loop(&mut a, 1000, sig(1.0));
    run_open_loop(&mut b, 1000, sig(7.5));
    for (p, q) in a.c_hat().iter().zip(b.c_hat()) {
        assert!((p - q).abs() < 1e-9);
    }
}

/// The per-neuron gain: every row of Ĉ has norm κ once C ≠ 0.
#[test]
fn rows_have_norm_kappa() {
    let mut dep = Dep::new(DepConfig::canonical(3, 0.3, 20, 2)).unwrap();
    run_open_loop(&mut dep, 500, |t| {
        let a = t as f64 * 0.05;
        vec![a.sin(), (2.0 * a).cos(), (0.5 * a).sin()]
    });
    for i in 0..3 {
        let n: f64 = dep.c_hat()[i * 3..i * 3 + 3]
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt();
        assert!((n - 0.3).abs() < 1e-9);
    }
}

/// DEP-RL compatibility: the output vector's pre-activation has norm κ (before tanh).
#[test]
fn deprl_mode_has_unit_q_norm() {
    let mut cfg = DepConfig::canonical(2, 0.2, 40, 5);
    cfg.memory = Memory::Window;
    cfg.output_l2 = true;
    cfg.normalization = Normalization::PerNeuronLpz;
    let mut dep = Dep::new(cfg).unwrap();
    let y = run_open_loop(&mut dep, 300, |t| {
        let a = t as f64 * 0.06;
        vec![a.sin(), a.cos()]
    });
    let q: f64 = y.iter().map(|v| v.atanh().powi(2)).sum::<f64>().sqrt();
    assert!((q - 0.2).abs() < 1e-9, "{q}");
}

/// Snapshots restore the learned state exactly, and refuse other shapes.
#[test]
fn snapshot_roundtrip() {
    let mut a = Dep::new(DepConfig::canonical(2, 0.5, 20, 2)).unwrap();
    run_open_loop(&mut a, 200, |t| {
        vec![(t as f64 * 0.1).sin(), (t as f64 * 0.1).cos()]
    });
    let s = a.snapshot();
    let text = s.to_json();
    let back = Snapshot::from_json(&text, "s.json").unwrap();
    let mut b = Dep::new(DepConfig::canonical(2, 0.5, 20, 2)).unwrap();
    b.restore(&back).unwrap();
    assert_eq!(a.c_hat(), b.c_hat());
    // Frozen, the restored brain acts as the stored one, bit for bit (three sensors: the
    // response then sums products in an order that a restored Ĉ alone would change).
    let x = |t: usize| {
        let a = t as f64;
        vec![(a * 0.07).sin(), (a * 0.05).cos(), 0.3 * (a * 0.11).sin()]
    };
    let mut a = Dep::new(DepConfig::canonical(3, 0.7, 40, 3)).unwrap();
    run_open_loop(&mut a, 250, x);
    let mut b = Dep::new(DepConfig::canonical(3, 0.7, 40, 3)).unwrap();
    b.restore(&a.snapshot()).unwrap();
    a.set_learning(false);
    b.set_learning(false);
    assert_eq!(run_open_loop(&mut a, 250, x), run_open_loop(&mut b, 250, x));
    let mut c = Dep::new(DepConfig::canonical(3, 0.5, 20, 2)).unwrap();
    assert!(c.restore(&back).is_err());
}

/// Aliases: LpzRobots' synboost and urate translate as documented.
#[test]
fn lpz_aliases_translate() {
    let mut g = BTreeMap::new();
    g.insert("synboost".to_string(), Value::Num(5.0));
    g.insert("urate".to_string(), Value::Num(0.05));
    g.insert("indnorm".to_string(), Value::Num(1.0));
    let cfg = DepConfig::from_table(&g, 4, 0.01).unwrap();
    assert!((cfg.kappa - 1.5).abs() < 1e-12);
    assert_eq!(cfg.tau, 20);
    assert_eq!(cfg.normalization, Normalization::PerNeuronLpz);
    g.insert("kappa".to_string(), Value::Num(1.0));
    assert!(DepConfig::from_table(&g, 4, 0.01).is_err());
}

/// The eigenvalue inspectables follow R = Ĉ Mᵀ when enabled.
#[test]
fn eigen_inspectables() {
    let omega = 2.0 * std::f64::consts::PI / 100.0;
    let mut cfg = DepConfig::canonical(2, 0.7, 1000, 25);
    cfg.eigen_every = 10;
    let mut dep = Dep::new(cfg).unwrap();
    run_open_loop(&mut dep, 20_000, |t| {
        let a = omega * t as f64;
        vec![a.cos(), a.sin()]
    });
    let Some(Inspection::Vector(im)) = dep.inspect("eig_im") else {
        panic!("eig_im")
    };
    let phi = omega * 25.0;
    assert!((im[0].abs() - 0.7 * phi.sin()).abs() < 0.01, "{im:?}");
    let Some(Inspection::Vector(l)) = dep.inspect("ln_abs_eig") else {
        panic!("ln")
    };
    assert!((l[0] - 0.7f64.ln()).abs() < 0.01);
}

/// Vision columns (sensors without a motor) weigh `extra_gain` before the per-neuron
/// normalisation (paper §3.8): each Ĉ row still has norm κ, and a vision entry of C equal to a
/// proprioceptive one acts `extra_gain` times as strongly.
#[test]
fn extra_gain_weighs_sensors_without_motors() {
    let mut cfg = DepConfig::canonical(3, 0.5, 20, 2);
    cfg.n_motors = 2;
    cfg.extra_gain = 3.0;
    let mut d = Dep::new(cfg).unwrap();
    let mut s = d.snapshot();
    s.arrays.get_mut("C").unwrap().data = vec![1.0, 0.0, 1.0, 0.0, 2.0, 0.0];
    d.restore(&s).unwrap();
    d.set_kappa(0.5);
    let ch = d.c_hat();
    // Row 0: weighted (1, 0, 3), norm √10.
    let g = 0.5 / 10f64.sqrt();
    assert!(
        (ch[0] - g).abs() < 1e-12 && (ch[2] - 3.0 * g).abs() < 1e-12,
        "{ch:?}"
    );
    assert!(
        (ch[3] - 0.0).abs() < 1e-12 && (ch[4] - 0.5).abs() < 1e-12,
        "{ch:?}"
    );
}

#[test]
fn blocked_row_sums_are_bit_for_bit_the_plain_sums() {
    // Seven rows (a block of four and three left over), with signed zeros, tiny and large
    // values: each row's sum must equal `Iterator::sum` in column order exactly.
    let n = 5;
    let a: Vec<f64> = (0..7 * n)
        .map(|k| match k % 6 {
            0 => -0.0,
            1 => 1e-300 * k as f64,
            2 => -(k as f64).sqrt(),
            3 => 1e16,
            4 => 0.1 * k as f64,
            _ => -1e16,
        })
        .collect();
    let w: Vec<f64> = (0..n).map(|j| 1.0 + 0.5 * j as f64).collect();
    let mut out = vec![0.0; 7];
    super::row_sums(&a, n, &mut out, |j, x| w[j] * x);
    for (i, o) in out.iter().enumerate() {
        let plain: f64 = a[i * n..(i + 1) * n]
            .iter()
            .zip(&w)
            .map(|(x, wj)| wj * x)
            .sum();
        assert_eq!(o.to_bits(), plain.to_bits(), "row {i}");
    }
    // A row of negative zeros sums to −0.0, as the plain sum does.
    let zeros = vec![-0.0; 4 * n];
    let mut out = vec![1.0; 4];
    super::row_sums(&zeros, n, &mut out, |_, x| x);
    assert!(out.iter().all(|v| v.to_bits() == (-0.0f64).to_bits()));
}

/// The paper's tick written plainly, pass after pass (docs/model/dep.md §2.2; EMA memory,
/// per-neuron normalisation, no delay copies, no smoothing), in the tick's own order of
/// operations when `fused` (the EMA step as a blend, each product and sum one fused
/// multiply-add, Ĉ x as g ∘ (C (w ∘ x)), the tick's own tanh) or as the textbook formulas read
/// otherwise (with libm's tanh).
struct PlainDep {
    c: Vec<f64>,
    hist: Vec<Vec<f64>>,
    t: usize,
    fused: bool,
}

impl PlainDep {
    fn new(n_m: usize, n_s: usize, fused: bool) -> Self {
        Self {
            c: vec![0.0; n_m * n_s],
            hist: Vec::new(),
            t: 0,
            fused,
        }
    }

    fn tick(&mut self, cfg: &DepConfig, w: &[f64], s: &[f64], y: &mut [f64]) {
        let (n_s, n_m, theta) = (cfg.n_raw, cfg.n_motors, cfg.theta);
        self.hist.insert(0, s.to_vec());
        if self.t == 0 {
            self.hist = vec![s.to_vec(); theta + 2];
        }
        self.hist.truncate(theta + 2);
        if self.t > theta {
            let chi: Vec<f64> = (0..n_s)
                .map(|j| self.hist[0][j] - self.hist[1][j])
                .collect();
            let v: Vec<f64> = (0..n_s)
                .map(|j| self.hist[theta][j] - self.hist[theta + 1][j])
                .collect();
            let u = 1.0 / cfg.tau as f64;
            for i in 0..n_m {
                let mu = chi[i];
                for j in 0..n_s {
                    let c = &mut self.c[i * n_s + j];
                    *c = if self.fused {
                        (u * mu).mul_add(v[j], (1.0 - u) * *c)
                    } else {
                        *c + u * (mu * v[j] - *c)
                    };
                }
            }
        }
        for i in 0..n_m {
            let row = &self.c[i * n_s..(i + 1) * n_s];
            let q = if self.fused {
                let norm = row
                    .iter()
                    .zip(w)
                    .fold(-0.0, |n, (c, wj)| (wj * wj * c).mul_add(*c, n));
                let g = cfg.kappa / (norm.sqrt() + cfg.epsilon);
                let d = row
                    .iter()
                    .zip(w.iter().zip(s))
                    .fold(-0.0, |d, (c, (wj, sj))| c.mul_add(wj * sj, d));
                g * d
            } else {
                let norm: f64 = row.iter().zip(w).map(|(c, wj)| (wj * c).powi(2)).sum();
                let g = cfg.kappa / (norm.sqrt() + cfg.epsilon);
                (0..n_s).map(|j| g * w[j] * row[j] * s[j]).sum()
            };
            y[i] = if self.fused {
                super::tanh::tanh(q)
            } else {
                q.tanh()
            };
        }
        self.t += 1;
    }
}

/// 19 sensors and 17 motors (a strip of twelve rows, one of four and a single row); two sensors
/// without a motor carry the extra gain.
fn strips_case() -> (DepConfig, Vec<f64>, impl Fn(usize) -> Vec<f64>) {
    let mut cfg = DepConfig::canonical(19, 0.9, 40, 3);
    cfg.n_motors = 17;
    cfg.extra_gain = 3.0;
    let w: Vec<f64> = (0..19).map(|j| if j >= 17 { 3.0 } else { 1.0 }).collect();
    let input = |t: usize| -> Vec<f64> {
        (0..19)
            .map(|j| (0.07 * t as f64 * (1.0 + j as f64 * 0.13)).sin() + 0.01 * j as f64)
            .collect()
    };
    (cfg, w, input)
}

#[test]
fn the_fused_tick_equals_the_plain_passes_bit_for_bit() {
    let (cfg, w, input) = strips_case();
    let mut dep = Dep::new(cfg.clone()).unwrap();
    let mut plain = PlainDep::new(17, 19, true);
    let (mut y, mut y_ref) = (vec![0.0; 17], vec![0.0; 17]);
    for t in 0..400 {
        let s = input(t);
        dep.step(&s, &mut y);
        plain.tick(&cfg, &w, &s, &mut y_ref);
        for i in 0..17 {
            assert_eq!(y[i].to_bits(), y_ref[i].to_bits(), "tick {t}, motor {i}");
        }
    }
    assert!(
        y.iter().any(|v| v.abs() > 0.1),
        "the test should act: {y:?}"
    );
    for (a, b) in dep.c().iter().zip(&plain.c) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    // Ĉ read after the tick is g_i w_j C_ij with the tick's gain.
    let n = plain.c[..19]
        .iter()
        .zip(&w)
        .fold(-0.0, |n, (c, wj)| (wj * wj * c).mul_add(*c, n));
    let g = 0.9 / (n.sqrt() + cfg.epsilon);
    assert_eq!(dep.c_hat()[18].to_bits(), (g * 3.0 * plain.c[18]).to_bits());
    // With learning off the tick acts through the same g ∘ (C (w ∘ x)).
    dep.set_learning(false);
    let s = input(400);
    dep.step(&s, &mut y);
    let row = &plain.c[..19];
    let d = row
        .iter()
        .zip(w.iter().zip(&s))
        .fold(-0.0, |d, (c, (wj, sj))| c.mul_add(wj * sj, d));
    assert_eq!(y[0].to_bits(), super::tanh::tanh(g * d).to_bits());
}

/// The tick's order of operations is only a rounding away from the formulas as written: each
/// tick adds a few units in the last place per row sum (19 terms, |y| ≤ 1), and the EMA, a
/// contraction by 1 − 1/τ per tick, keeps at most τ ticks' worth of them, about
/// 40 × 19 × 2.2e-16 ≈ 2e-13. The test allows 1e-12.
#[test]
fn the_fused_tick_is_the_textbook_formulas_to_rounding() {
    let (cfg, w, input) = strips_case();
    let mut dep = Dep::new(cfg.clone()).unwrap();
    let mut textbook = PlainDep::new(17, 19, false);
    let (mut y, mut y_ref) = (vec![0.0; 17], vec![0.0; 17]);
    let mut worst = 0.0f64;
    for t in 0..400 {
        let s = input(t);
        dep.step(&s, &mut y);
        textbook.tick(&cfg, &w, &s, &mut y_ref);
        for i in 0..17 {
            worst = worst.max((y[i] - y_ref[i]).abs());
        }
    }
    assert!(worst < 1e-12, "largest difference {worst:e}");
    assert!(
        worst > 0.0,
        "the two orders should round differently somewhere"
    );
}

/// τ of the EMA memory changes during a run (in s, through the control period) and the live
/// parameters report it; a window's length, which sizes its buffer, does not.
#[test]
fn tau_of_the_ema_is_live_and_a_window_is_not() {
    let mut g = BTreeMap::new();
    g.insert("tau".to_string(), Value::Num(1.0));
    let mut dep = Dep::new(DepConfig::from_table(&g, 4, 0.02).unwrap()).unwrap();
    assert_eq!(dep.config().tau, 50);
    dep.set_param("tau", &Value::Num(3.0)).unwrap();
    assert_eq!(dep.config().tau, 150, "3 s at 20 ms per tick");
    let live = dep.live_params();
    let tau = live.iter().find(|s| s.name == "tau").unwrap();
    assert_eq!(tau.default, Value::Num(3.0));
    assert!(live.iter().any(|s| s.name == "kappa"));
    g.insert("mode".to_string(), Value::Text("deprl".into()));
    let mut window = Dep::new(DepConfig::from_table(&g, 4, 0.02).unwrap()).unwrap();
    assert!(window.set_param("tau", &Value::Num(3.0)).is_err());
    assert!(window.live_params().iter().all(|s| s.name != "tau"));
}

/// Growing a history keeps every entry in order and fills the new, older places with the
/// oldest entry; later pushes overwrite the oldest first.
#[test]
fn a_history_grows_without_losing_its_order() {
    let mut h = History::new(1, 4);
    h.fill(&[0.0]);
    for v in 1..=6 {
        h.push(&[v as f64]);
    }
    assert_eq!(h.real, 4);
    h.grow(7);
    let back = |h: &History| (0..7).map(|b| h.get(b)[0]).collect::<Vec<_>>();
    assert_eq!(back(&h), [6.0, 5.0, 4.0, 3.0, 3.0, 3.0, 3.0]);
    assert_eq!(h.real, 4, "the copies are not real inputs");
    for v in 7..=10 {
        h.push(&[v as f64]);
    }
    assert_eq!(back(&h), [10.0, 9.0, 8.0, 7.0, 6.0, 5.0, 4.0]);
    assert_eq!(h.real, 7);
    h.grow(3);
    assert_eq!(h.cap, 7, "a history never shrinks");
}

/// The time distance θ changes during a run: set before the first tick it is the configured
/// θ bit for bit; grown mid-run, learning waits until the history reaches back θ + 1 ticks
/// (C untouched meanwhile), and circular input then converges to the rotation by ωθ of the
/// new θ (U1).
#[test]
fn time_dist_is_live_and_the_learned_rotation_follows_it() {
    let omega = 2.0 * std::f64::consts::PI / 100.0;
    let circle = |t: usize| {
        let a = omega * t as f64;
        vec![a.cos(), a.sin()]
    };
    let mut set = Dep::new(DepConfig::canonical(2, 0.7, 1000, 8)).unwrap();
    set.set_param("time_dist", &Value::Num(0.25)).unwrap();
    let mut configured = Dep::new(DepConfig::canonical(2, 0.7, 1000, 25)).unwrap();
    let (mut ya, mut yb) = ([0.0; 2], [0.0; 2]);
    for t in 0..3000 {
        set.step(&circle(t), &mut ya);
        configured.step(&circle(t), &mut yb);
        assert_eq!(ya.map(f64::to_bits), yb.map(f64::to_bits), "tick {t}");
    }

    let mut dep = Dep::new(DepConfig::canonical(2, 0.7, 1000, 8)).unwrap();
    let mut t = 0;
    let mut y = [0.0; 2];
    while t < 20_000 {
        dep.step(&circle(t), &mut y);
        t += 1;
    }
    let phase = |d: &Dep| {
        let ev = d.eigenvalues();
        ev[0].1.abs().atan2(ev[0].0)
    };
    assert!((phase(&dep) - omega * 8.0).abs() < 0.01);
    dep.set_param("time_dist", &Value::Num(0.25)).unwrap();
    let live = dep.live_params();
    let td = live.iter().find(|s| s.name == "time_dist").unwrap();
    assert_eq!(td.default, Value::Num(0.25));
    // The history held θ + 2 = 10 inputs; θ = 25 needs 27: 17 more ticks.
    let before = dep.c().to_vec();
    for k in 1..=17 {
        dep.step(&circle(t), &mut y);
        t += 1;
        let same = dep.c() == before.as_slice();
        assert_eq!(same, k < 17, "tick {k} after the change");
    }
    while t < 40_000 {
        dep.step(&circle(t), &mut y);
        t += 1;
    }
    assert!(
        (phase(&dep) - omega * 25.0).abs() < 0.01,
        "{} vs {}",
        phase(&dep),
        omega * 25.0
    );
}

/// The lag of the delay copies changes during a run: the copy then reads the sensors d ticks
/// back (the oldest held until the history reaches that far); a brain without delay copies,
/// or a lag of 0, is refused.
#[test]
fn the_delay_lag_is_live_where_delay_copies_exist() {
    let mut cfg = DepConfig::canonical(1, 1.0, 1000, 8);
    cfg.delay = 10;
    let mut dep = Dep::new(cfg).unwrap();
    let mut y = [0.0];
    let s = |t: usize| t as f64;
    for t in 0..100 {
        dep.step(&[s(t)], &mut y);
    }
    assert_eq!(dep.x_raw[1], s(99 - 10));
    dep.set_param("delay", &Value::Num(0.3)).unwrap();
    for t in 100..200 {
        dep.step(&[s(t)], &mut y);
        // Held: 10 ticks back from tick 99; reaching 30 back from tick 119 on.
        let expect = if t < 120 { s(89) } else { s(t - 30) };
        assert_eq!(dep.x_raw[1], expect, "tick {t}");
    }
    assert!(dep.live_params().iter().any(|p| p.name == "delay"));
    let err = dep.set_param("delay", &Value::Num(0.0)).unwrap_err();
    assert!(
        err.to_string().contains("at least one control period"),
        "{err}"
    );
    let mut plain = Dep::new(DepConfig::canonical(1, 1.0, 1000, 8)).unwrap();
    assert!(plain.set_param("delay", &Value::Num(0.1)).is_err());
    assert!(plain.live_params().iter().all(|p| p.name != "delay"));
}

//! `somalab brain run` against an independent implementation of docs/model/dep.md §2.2, written here from
//! the text alone: delay copies use s_0 before tick d, learning starts at tick θ+1, C is an EMA
//! of (M χ) vᵀ with rate 1/τ, Ĉ_i = κ C_i/(‖C_i‖ + ε), y = tanh(Ĉ x).

use std::process::Command;

fn reference(
    s: &[Vec<f64>],
    kappa: f64,
    tau: usize,
    theta: usize,
    d: usize,
    eps: f64,
) -> Vec<Vec<f64>> {
    let n = s[0].len();
    let ns = 2 * n;
    let x: Vec<Vec<f64>> = (0..s.len())
        .map(|t| {
            let old = if t >= d { &s[t - d] } else { &s[0] };
            s[t].iter().chain(old.iter()).copied().collect()
        })
        .collect();
    let mut m = vec![vec![0.0; ns]; n];
    for i in 0..n {
        m[i][i] = 1.0;
        m[i][n + i] = -1.0;
    }
    let mut c = vec![vec![0.0; ns]; n];
    let mut ch = vec![vec![0.0; ns]; n];
    let mut out = Vec::new();
    for t in 0..s.len() {
        if t > theta {
            let chi: Vec<f64> = (0..ns).map(|j| x[t][j] - x[t - 1][j]).collect();
            let v: Vec<f64> = (0..ns)
                .map(|j| x[t - theta][j] - x[t - theta - 1][j])
                .collect();
            for i in 0..n {
                let mu: f64 = (0..ns).map(|j| m[i][j] * chi[j]).sum();
                for j in 0..ns {
                    c[i][j] += (mu * v[j] - c[i][j]) / tau as f64;
                }
                let norm = c[i].iter().map(|a| a * a).sum::<f64>().sqrt();
                for j in 0..ns {
                    ch[i][j] = kappa * c[i][j] / (norm + eps);
                }
            }
        }
        out.push(
            (0..n)
                .map(|i| (0..ns).map(|j| ch[i][j] * x[t][j]).sum::<f64>().tanh())
                .collect(),
        );
    }
    out
}

#[test]
fn open_loop_matches_independent_reference() {
    let d = std::env::temp_dir().join(format!("somalab-brainrun-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let brain = d.join("dep.toml");
    std::fs::write(
        &brain,
        "[run]\ncontrol_hz = 100\n[brain]\nkind = \"dep\"\nkappa = 0.7\ntau = 0.3\ntime_dist = 0.05\ndelay = 0.2\nepsilon = 1e-12\nnormalization = \"per_neuron\"\n",
    )
    .unwrap();
    // Three raw channels of a wandering, quasi-periodic signal.
    let s: Vec<Vec<f64>> = (0..1500)
        .map(|t| {
            let a = t as f64 * 0.01;
            vec![
                (2.1 * a).sin() + 0.3 * (7.3 * a).cos(),
                (1.3 * a).cos() * (0.4 * a).sin(),
                0.5 * (3.7 * a + 0.2).sin(),
            ]
        })
        .collect();
    let mut csv = String::from("l0,l1,l2\n");
    for r in &s {
        csv.push_str(&format!("{},{},{}\n", r[0], r[1], r[2]));
    }
    let input = d.join("in.csv");
    std::fs::write(&input, csv).unwrap();
    let out = d.join("out.csv");
    let status = Command::new(env!("CARGO_BIN_EXE_somalab"))
        .args([
            "brain",
            "run",
            "--brain",
            brain.to_str().unwrap(),
            "--sensors",
            input.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "y0,y1,y2");
    // θ = 5 ticks, τ = 30 ticks, d = 20 ticks (seconds rounded to ticks at 100 Hz).
    let expect = reference(&s, 0.7, 30, 5, 20, 1e-12);
    let mut rows = 0;
    for (line, e) in lines.zip(&expect) {
        for (v, w) in line.split(',').map(|v| v.parse::<f64>().unwrap()).zip(e) {
            assert!((v - w).abs() < 1e-9, "row {rows}: {v} vs {w}");
        }
        rows += 1;
    }
    assert_eq!(rows, s.len());
    assert!(
        expect[1499].iter().any(|y| y.abs() > 0.1),
        "the test must exercise learning"
    );
    let _ = std::fs::remove_dir_all(&d);
}

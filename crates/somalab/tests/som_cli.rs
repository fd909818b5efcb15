//! `somalab som train` / `eval` as a user runs them: MiniSom conformance through the command
//! line, and bad input answered with file, line and column (exit code 2).

mod support;
use support::*;

use std::path::PathBuf;

const FIX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../brains/tests/data/minisom");

fn numbers(path: &std::path::Path) -> Vec<f64> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .flat_map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn train_reproduces_minisom_through_the_cli() {
    let d = tmp("conformance");
    let out = d.join("w.csv");
    let metrics = d.join("m.json");
    let figs = d.join("figs");
    let (code, stdout, err) = run(&[
        "som",
        "train",
        "--data",
        &format!("{FIX}/tr.csv"),
        "--rows",
        "6",
        "--cols",
        "5",
        "--sigma",
        "2",
        "--topology",
        "rectangular",
        "--decay",
        "linear_decay_to_zero",
        "--sigma-decay",
        "linear_decay_to_one",
        "--init",
        &format!("{FIX}/init-rectangular-lin.csv"),
        "--order",
        &format!("{FIX}/order.txt"),
        "--out",
        out.to_str().unwrap(),
        "--metrics",
        metrics.to_str().unwrap(),
        "--figures",
        figs.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("\"te_8\""));
    let w = numbers(&out);
    let e = numbers(&PathBuf::from(format!("{FIX}/final-rectangular-lin.csv")));
    let worst = w
        .iter()
        .zip(&e)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-12, "{worst:e}");
    for f in ["lattice.png", "u_matrix.png", "training.png"] {
        assert!(figs.join(f).exists(), "{f}");
    }
    // eval on the stored codebook gives the same metrics.
    let (code, stdout, err) = run(&[
        "som",
        "eval",
        "--data",
        &format!("{FIX}/tr.csv"),
        "--codebook",
        out.to_str().unwrap(),
        "--rows",
        "6",
        "--cols",
        "5",
    ]);
    assert_eq!(code, 0, "{err}");
    let m: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let stored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert_eq!(m["quantization_error"], stored["quantization_error"]);
    assert!((m["quantization_error"].as_f64().unwrap() - 0.5973433265384255).abs() < 1e-9);
}

#[test]
fn same_seed_same_codebook() {
    let d = tmp("seed");
    let mut books = Vec::new();
    for k in 0..2 {
        let out = d.join(format!("w{k}.csv"));
        let (code, _, err) = run(&[
            "som",
            "train",
            "--data",
            &format!("{FIX}/tr.csv"),
            "--rows",
            "4",
            "--cols",
            "4",
            "--iterations",
            "500",
            "--seed",
            "9",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        books.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(books[0], books[1]);
}

#[test]
fn bad_input_names_file_line_and_column() {
    let d = tmp("bad");
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let train = |data: &str, extra: &[&str]| {
        let out = d.join("w.csv");
        let mut args = vec![
            "som",
            "train",
            "--data",
            data,
            "--rows",
            "3",
            "--cols",
            "3",
            "--iterations",
            "10",
            "--out",
        ];
        let o = out.to_str().unwrap().to_string();
        args.push(&o);
        args.extend_from_slice(extra);
        run(&args
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>())
    };
    let ragged = write("ragged.csv", "a,b\n1,2\n3\n");
    let (code, _, err) = train(&ragged, &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("ragged.csv") && err.contains("line 3") && err.contains("1 values"),
        "{err}"
    );
    let word = write("word.csv", "a,b\n1,2\n3,x\n");
    let (code, _, err) = train(&word, &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("line 3, column `b`") && err.contains("`x` is not a number"),
        "{err}"
    );
    let nan = write("nan.csv", "a,b\n1,2\nNaN,4\n");
    let (code, _, err) = train(&nan, &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("line 3, column `a`") && err.contains("not finite"),
        "{err}"
    );
    let good = write("good.csv", "a,b\n1,2\n3,4\n5,6\n");
    let wide = write("init.csv", "a,b,c\n1,2,3\n");
    let (code, _, err) = train(&good, &["--init", &wide]);
    assert_eq!(code, 2);
    assert!(
        err.contains("init.csv") && err.contains("3 columns, the data 2"),
        "{err}"
    );
    let order = write("order.txt", "0\n1\n7\n");
    let (code, _, err) = train(&good, &["--order", &order]);
    assert_eq!(code, 2);
    assert!(
        err.contains("order.txt") && err.contains("line 3") && err.contains("out of range"),
        "{err}"
    );
    let out = d.join("w.csv");
    let (code, _, err) = run(&[
        "som",
        "train",
        "--data",
        &good,
        "--rows",
        "0",
        "--cols",
        "3",
        "--iterations",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("0 × 3") && err.contains("at least one row"),
        "{err}"
    );
    let (code, _, err) = train(&good, &["--decay", "linear"]);
    assert_eq!(code, 2);
    assert!(err.contains("linear_decay_to_zero"), "{err}");
}

#[test]
fn a_diverging_map_writes_no_codebook() {
    // Issue 18, class 3: a rate that blows the weights up is an error (exit 1) naming the
    // weight, and no NaN codebook is left behind.
    let d = tmp("diverge");
    let out = d.join("w.csv");
    let (code, _, err) = run(&[
        "som",
        "train",
        "--data",
        &format!("{FIX}/tr.csv"),
        "--rows",
        "3",
        "--cols",
        "3",
        "--learning-rate",
        "1e300",
        "--iterations",
        "200",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("diverged") && err.contains("node"), "{err}");
    assert!(!out.exists());
}

//! Properties of DEP that hold for any input (docs/model/dep.md §4.1, §9.1 U8).

use proptest::prelude::*;
use somalab_brains::{Dep, DepConfig};
use somalab_core::Brain;

fn drive(dep: &mut Dep, xs: &[Vec<f64>]) -> Vec<f64> {
    let mut y = vec![0.0; dep.n_outputs()];
    for x in xs {
        dep.step(x, &mut y);
    }
    y
}

proptest! {
    /// Every row of Ĉ has norm κ once it has learned anything, and outputs stay in (−1, 1).
    #[test]
    fn rows_have_gain_kappa(
        kappa in 0.01f64..5.0,
        seq in prop::collection::vec(prop::collection::vec(-3.0f64..3.0, 3), 20..80),
    ) {
        let mut dep = Dep::new(DepConfig::canonical(3, kappa, 10, 2)).unwrap();
        let y = drive(&mut dep, &seq);
        prop_assert!(y.iter().all(|v| v.abs() < 1.0 || (v.abs() - 1.0).abs() < 1e-15));
        for i in 0..3 {
            let row = &dep.c()[i * 3..i * 3 + 3];
            let n_c: f64 = row.iter().map(|v| v * v).sum::<f64>().sqrt();
            if n_c > 1e-6 {
                let n: f64 = dep.c_hat()[i * 3..i * 3 + 3].iter().map(|v| v * v).sum::<f64>().sqrt();
                prop_assert!((n - kappa).abs() < 1e-9 * kappa.max(1.0));
            }
        }
    }

    /// Scaling every sensor by s > 0 leaves Ĉ unchanged (U8).
    #[test]
    fn scale_invariance(
        s in 0.01f64..100.0,
        seq in prop::collection::vec(prop::collection::vec(-1.0f64..1.0, 2), 30..60),
    ) {
        let mut a = Dep::new(DepConfig::canonical(2, 0.5, 20, 3)).unwrap();
        let mut b = Dep::new(DepConfig::canonical(2, 0.5, 20, 3)).unwrap();
        drive(&mut a, &seq);
        let scaled: Vec<Vec<f64>> = seq.iter().map(|x| x.iter().map(|v| v * s).collect()).collect();
        drive(&mut b, &scaled);
        for (p, q) in a.c_hat().iter().zip(b.c_hat()) {
            prop_assert!((p - q).abs() < 1e-7, "{} vs {}", p, q);
        }
    }
}

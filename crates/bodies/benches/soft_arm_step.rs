//! One 0.1 s control period of the 4-segment soft arm (100 substeps of 1 ms, each with the
//! finite-difference plate Jacobians, the 12×12 mass matrix and its Cholesky solve), driven
//! along the circle; and the same period at 25 substeps (4 ms, the coarsest the config allows)
//! as the reference for the cost per substep.

use criterion::{criterion_group, criterion_main, Criterion};
use somalab_bodies::soft_arm::{SoftArm, SoftArmConfig};

fn soft_arm_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("soft_arm_period_100ms");
    for substeps in [100usize, 25] {
        let mut arm = SoftArm::new(SoftArmConfig {
            substeps,
            ..Default::default()
        })
        .expect("valid arm");
        let mut t = 0usize;
        group.bench_function(format!("substeps_{substeps}"), |b| {
            b.iter(|| {
                let w = std::f64::consts::TAU * t as f64 / 75.0;
                let (x, y) = (-w.sin(), w.cos());
                let m = [90f64, 210.0, 330.0].map(|d| {
                    let p = d.to_radians();
                    2.0 + x * p.cos() + y * p.sin()
                });
                arm.command(m);
                arm.advance().expect("stable");
                t += 1;
                arm.sense()
            })
        });
    }
    group.finish();
}

// criterion's macro generates an undocumented function.
#[allow(missing_docs)]
mod group {
    use super::*;
    criterion_group!(benches, soft_arm_step);
}
criterion_main!(group::benches);

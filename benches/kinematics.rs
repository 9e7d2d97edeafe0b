//! Kinematics benchmarks: the synthesis hot path (21-point objective of D112), the
//! 720-sample feasibility sweep and one full motion (velocities and accelerations).
//!
//! `cargo bench --bench kinematics`

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use exolink::analysis::evaluate::{Evaluator, Scratch};
use exolink::linkage::kinematics::Motion;
use exolink::linkage::sweep::sweep;
use exolink::{Design, Gait};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let d = Design::thesis();
    let gait = Gait::thesis();
    let ev = Evaluator::new(&gait, &d.linkage).unwrap();
    let mut scratch = Scratch::new(&d.linkage);
    c.bench_function("objective_d112_21_points", |b| {
        b.iter(|| {
            let p = d.linkage.prepare(black_box(&d.values)).unwrap();
            ev.objective(&p, &mut scratch).unwrap()
        })
    });
    let p = d.prepare();
    c.bench_function("objective_d112_21_points_prepared", |b| {
        b.iter(|| ev.objective(black_box(&p), &mut scratch).unwrap())
    });
    c.bench_function("sweep_d112_720_samples", |b| b.iter(|| sweep(black_box(&p), 720)));
    let mut m = Motion::default();
    c.bench_function("motion_d112_one_instant", |b| {
        b.iter(|| p.motion(black_box(3.7), -5.85, 0.0, &mut m).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches, parts_group);

fn parts(c: &mut Criterion) {
    let d = Design::thesis();
    let p = d.prepare();
    let mut pos = vec![exolink::Vec2::ZERO; d.linkage.joints.len()];
    let dirs: Vec<exolink::Vec2> = (0..21)
        .map(|i| exolink::Vec2::from_angle(3.7 - std::f64::consts::TAU * i as f64 / 20.0))
        .collect();
    c.bench_function("positions_only_21", |b| {
        b.iter(|| {
            for &u in &dirs {
                p.positions_dir(black_box(u), &mut pos).unwrap();
            }
            pos[9]
        })
    });
    let mut out = vec![0.0; 2];
    c.bench_function("outputs_only_21", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for _ in 0..21 {
                p.outputs(black_box(&pos), &mut out);
                s += out[0] + out[1];
            }
            s
        })
    });
}
criterion_group!(parts_group, parts);

//! Dynamics benchmarks: one inverse-dynamics cycle and the four-case spring
//! optimisation for D112 (thesis Table 7.2 masses, quarter speed).
//!
//! `cargo bench --bench dynamics`

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use exolink::Design;
use exolink::dynamics::{
    DynamicsSettings, MassModel, SpringKind, SpringStudy, THESIS_RELEASE_SHARPNESS, inverse_dynamics, thesis_cases,
};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    let settings = DynamicsSettings::default();
    c.bench_function("inverse_dynamics_d112_720_samples", |b| {
        b.iter(|| inverse_dynamics(black_box(&p), &mass, &settings).unwrap().samples.len())
    });
    let study = SpringStudy::of_linkage(&p, &mass, &settings).unwrap();
    let mut g = c.benchmark_group("springs");
    g.sample_size(10);
    g.bench_function("four_thesis_cases_clutched", |b| {
        b.iter(|| {
            thesis_cases(
                black_box(&study),
                SpringKind::Clutched {
                    smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
                },
                100.0,
            )
            .unwrap()
            .len()
        })
    });
    g.bench_function("predictive_dynamics_both_springs_multistart", |b| {
        b.iter(|| {
            exolink::dynamics::predictive::predictive_dynamics(
                black_box(&p),
                &mass,
                &exolink::dynamics::predictive::PdSettings {
                    springs: vec!["hip".into(), "knee".into()],
                    ..exolink::dynamics::predictive::PdSettings::default()
                },
            )
            .unwrap()
            .energy_j
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

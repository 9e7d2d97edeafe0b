//! Type synthesis benchmarks: enumerating and compiling every design.
//!
//! `cargo bench --bench type_synthesis`

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use exolink::type_synthesis::{dedup_isomorphic, leg_family, successive};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    c.bench_function("enumerate_3_outputs_120_designs_compiled", |b| {
        b.iter(|| {
            let types = successive(black_box(3));
            let mut n = 0;
            for t in &types {
                for code in t.configurations() {
                    n += t.design(&code).unwrap().steps.len();
                }
            }
            n
        })
    });
    c.bench_function("enumerate_3_outputs_with_isomorphism_check", |b| {
        b.iter(|| dedup_isomorphic(successive(black_box(3))).0.len())
    });
    c.bench_function("enumerate_leg_family_54_designs_compiled", |b| {
        b.iter(|| {
            let mut n = 0;
            for t in &leg_family() {
                for code in t.configurations() {
                    n += t.design(&code).unwrap().steps.len();
                }
            }
            n
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

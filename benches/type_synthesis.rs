//! Type synthesis benchmarks: enumerating and compiling every design.
//!
//! `cargo bench --bench type_synthesis`

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use exolink::structure::{dedup_isomorphic, leg_family, successive};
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

/// The leg atlas: chains, ground choices, leg assignments and Assur decompositions of
/// every 6-, 8- and 10-link chain; compiling every solvable eight-link leg; and the
/// placement of a four-loop leg at 360 crank positions.
fn atlas(c: &mut Criterion) {
    let mut g = c.benchmark_group("atlas");
    g.sample_size(10);
    for n in [6, 8, 10] {
        g.bench_function(format!("census_{n}_links"), |b| {
            b.iter(|| exolink::structure::atlas::census(black_box(n)).unwrap().legs)
        });
    }
    g.bench_function("compile_288_eight_link_legs", |b| {
        let chains = exolink::structure::atlas::chains(8, false).unwrap();
        let legs = exolink::structure::atlas::assignments(8).unwrap();
        b.iter(|| {
            legs.iter()
                .filter_map(|a| exolink::structure::atlas::compile::compile(&chains[a.chain], a).ok())
                .count()
        })
    });
    g.finish();
    let (graph, a) = exolink::structure::atlas::describe::leg("6-4".parse().unwrap()).unwrap();
    let lk = exolink::structure::atlas::compile::compile(&graph, &a).unwrap();
    let v = exolink::structure::find_assembling_values(&lk, 3, 20_000, 360, 1.0).unwrap();
    let p = lk.prepare(&v).unwrap();
    c.bench_function("four_loop_leg_sweep_360", |b| {
        b.iter(|| exolink::linkage::sweep::sweep(&p, black_box(360)).assembled)
    });
}

criterion_group!(benches, bench, atlas);
criterion_main!(benches);

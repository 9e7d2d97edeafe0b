//! Gait import benchmarks: heel strikes from the kinematics (walking, and a drifting
//! recording that is the search's worst case) and a whole OpenSim import of a 1 kHz
//! recording with 10⁴, 10⁵ and 10⁶ rows (10 s to 17 minutes of walking, strides of
//! 1.1 s with measurement noise).
//!
//! `cargo bench --bench gait_import`

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use exolink::gait::import::{ImportOptions, from_opensim, kinematic_heel_strikes};
use std::hint::black_box;

/// A fixed sequence of ±0.2° of measurement noise (rad), the same every run.
fn noise() -> impl FnMut() -> f64 {
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state as f64 / u64::MAX as f64 - 0.5) * 0.4_f64.to_radians()
    }
}

/// Time (s), hip and knee flexion (rad) of `n` samples at 1 kHz. Walking: a smooth
/// gait-like cycle of 1.1 s with noise. Drifting: the hip sweeping once from 40° to
/// −40° over the whole recording with noise (a recording that is not walking, the
/// search's worst case: every noise peak's nearest higher sample lies far behind it).
fn recording(n: usize, walking: bool) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut noise = noise();
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let w = std::f64::consts::TAU / 1.1;
    let span = n as f64 * 1e-3;
    let hip = t
        .iter()
        .map(|&s| {
            let clean = if walking {
                0.35 * (w * s).cos() + 0.1
            } else {
                40f64.to_radians() * (1.0 - 2.0 * s / span)
            };
            clean + noise()
        })
        .collect();
    let knee = t
        .iter()
        .map(|&s| {
            let clean = if walking {
                0.55 - 0.45 * (w * s - 0.6).cos() + 0.2 * (2.0 * w * s).sin()
            } else {
                0.3
            };
            clean + noise()
        })
        .collect();
    (t, hip, knee)
}

/// The recording as an OpenSim motion file in degrees (knee negative in flexion).
fn mot(n: usize) -> String {
    let (t, hip, knee) = recording(n, true);
    let mut s = format!(
        "recording\nversion=1\nnRows={n}\nnColumns=3\ninDegrees=yes\nendheader\ntime\thip_flexion_r\tknee_angle_r\n"
    );
    for i in 0..n {
        s += &format!(
            "{:.4}\t{:.5}\t{:.5}\n",
            t[i],
            hip[i].to_degrees(),
            -knee[i].to_degrees()
        );
    }
    s
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("gait_import");
    g.sample_size(10);
    for n in [10_000, 100_000, 1_000_000] {
        for (name, walking) in [("heel_strikes_walking", true), ("heel_strikes_drifting", false)] {
            let (t, hip, knee) = recording(n, walking);
            g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| kinematic_heel_strikes(black_box(&t), &hip, &knee, None).len())
            });
        }
        let text = mot(n);
        g.bench_with_input(BenchmarkId::new("opensim_import", n), &n, |b, _| {
            b.iter(|| {
                from_opensim(black_box(&text), "bench.mot", &ImportOptions::default())
                    .unwrap()
                    .1
                    .strides
                    .len()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

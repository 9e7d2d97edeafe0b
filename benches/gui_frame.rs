//! One UI frame of the desktop app, as egui_kittest runs it: layout of every panel and
//! plot, the linkage solved and its scene built, and egui's tessellation — with the
//! animation running, and with a parameter edit that re-solves the whole cycle
//! (analysis, plots, dynamics) in the same frame. The GPU's share (lavapipe here) is
//! measured separately by `exolink render --repeat`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use egui_kittest::Harness;
use exolink::app::{AppOptions, Clock, ExolinkApp};
use exolink::study::Command;

fn harness(dir: &std::path::Path) -> Harness<'static, ExolinkApp> {
    let opts = AppOptions {
        design_path: None,
        data_dir: Some(dir.to_path_buf()),
        clock: Clock::Fixed(0.0),
        persist: false,
        dialogs: exolink::app::Dialogs::Native,
    };
    Harness::builder()
        .with_size(egui::vec2(1400.0, 900.0))
        .wgpu()
        .build_eframe(move |cc| ExolinkApp::new(cc, opts))
}

fn frame(h: &mut Harness<'static, ExolinkApp>) -> usize {
    h.step();
    let shapes = h.output().shapes.clone();
    let ppp = h.ctx.pixels_per_point();
    h.ctx.tessellate(shapes, ppp).len()
}

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join("exolink-bench-gui");
    let mut h = harness(&dir);
    h.run();
    h.state_mut().anim.playing = true;
    c.bench_function("ui frame, animation running", |b| b.iter(|| frame(&mut h)));
    h.state_mut().anim.playing = false;
    let i = h.state().doc().design.linkage.param_id("l3").unwrap();
    let mut k = 0u32;
    c.bench_function("ui frame with a parameter edit (whole cycle re-solved)", |b| {
        b.iter(|| {
            k += 1;
            let value = 87.72 + 0.01 * f64::from(k % 50);
            h.state_mut().edit(Command::SetParam { index: i, value }, Some(1));
            frame(&mut h)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

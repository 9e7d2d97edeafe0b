//! `exolink render`: a design drawn off screen to PNG.

use super::*;

/// `exolink render`.
#[cfg(feature = "gui")]
pub(crate) fn render(design: Option<&Path>, phase: f64, (w, h): (u32, u32), out: &Path, repeat: usize) -> Result<()> {
    let design = load_study(design)?.design;
    let t0 = std::time::Instant::now();
    let gpu = exolink::render::Gpu::new()?;
    let setup = t0.elapsed();
    let (scene, view) = exolink::render::design_scene(&design, phase, w, h)?;
    let mut times = Vec::new();
    let mut rgba = Vec::new();
    for _ in 0..repeat {
        let t = std::time::Instant::now();
        rgba = exolink::render::render_rgba(&gpu, &scene, &view, w, h)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let png = exolink::render::encode_png(&rgba, w, h).map_err(|e| anyhow::anyhow!("PNG encoding: {e}"))?;
    exolink::files::write_atomic(out, &png).with_context(|| format!("cannot write {}", out.display()))?;
    times.sort_by(f64::total_cmp);
    println!(
        "wrote {} ({w}×{h}, {} shapes) on {}; device setup {:.0} ms, frame {:.1} ms (median of {})",
        out.display(),
        scene.shapes.len(),
        gpu.adapter_name,
        setup.as_secs_f64() * 1e3,
        times[times.len() / 2],
        times.len()
    );
    Ok(())
}

#[cfg(not(feature = "gui"))]
pub(crate) fn render(_: Option<&Path>, _: f64, _: (u32, u32), _: &Path, _: usize) -> Result<()> {
    anyhow::bail!("this exolink was built without the `gui` feature, which has the renderer")
}

//! `exolink export`: exports.

use super::*;

/// Options of `exolink export`.
#[derive(clap::Args, Debug)]
pub(crate) struct ExportArgs {
    /// Project or design file (default: the thesis design D112); a project brings its
    /// gait, subject and speed.
    design: Option<PathBuf>,
    /// What to write.
    /// `bom` is the bill of materials (CSV): each link's hole-centre distances,
    /// outline, material and mass, then pins and bearings.
    #[arg(long, value_parser = ["json", "csv", "svg", "dxf", "bom", "gif", "report"])]
    format: String,
    /// DXF: `parts` (every link flat with its holes, labelled, packed on sheets: for the
    /// laser cutter) or `assembly` (the links in their pose at --phase).
    #[arg(long, default_value = "parts", value_parser = ["parts", "assembly"])]
    layout: String,
    /// DXF parts: sheet size WxH (mm).
    #[arg(long, value_name = "WxH", default_value = "600x400", value_parser = parse_size_mm)]
    sheet: (f64, f64),
    /// Gait phase (0–1) for drawings.
    #[arg(long, default_value_t = 0.0, value_parser = real(0.0, 1.0, ""))]
    phase: f64,
    /// Speed (fraction of normal walking) for dynamics in the CSV, GIF and report;
    /// default: the study's (0.25 for a design file).
    #[arg(long, value_parser = speed)]
    speed: Option<f64>,
    /// Samples per cycle in the CSV.
    #[arg(long, default_value_t = 360, value_parser = count(exolink::io::export::CSV_SAMPLES.0, exolink::io::export::CSV_SAMPLES.1))]
    samples: usize,
    /// DXF: width of each link outline (mm).
    #[arg(long, default_value_t = 20.0, value_parser = real(1.0, 200.0, "mm"))]
    link_width: f64,
    /// DXF and BOM: another hole diameter at one joint, JOINT=MM (e.g. a bearing seat
    /// `A=10`); repeatable.
    #[arg(long = "hole-at", value_name = "JOINT=MM", value_parser = parse_hole_at)]
    hole_at: Vec<(String, f64)>,
    /// DXF: hole diameter at the joints (mm); default: the study's hardware bore (the
    /// bushings' outer diameter, 8 mm).
    #[arg(long, value_parser = real(0.5, 100.0, "mm"))]
    hole: Option<f64>,
    /// GIF: frames per cycle.
    #[arg(long, default_value_t = 48, value_parser = count(exolink::io::export::GIF_FRAMES.0, exolink::io::export::GIF_FRAMES.1))]
    frames: usize,
    /// GIF size WIDTHxHEIGHT in pixels.
    #[arg(long, default_value = "480x400", value_parser = pixels(exolink::io::export::GIF_SIDE_PX.0, exolink::io::export::GIF_SIDE_PX.1))]
    size: (u32, u32),
    /// Reference gait replacing the study's (a table, an `exolink-gait` file or a lab
    /// file), for the report and the cycle CSV.
    #[arg(long)]
    gait: Option<PathBuf>,
    /// Output file.
    #[arg(long)]
    out: PathBuf,
}

/// `exolink export`.
pub(crate) fn export(a: &ExportArgs) -> Result<()> {
    use exolink::io::export::{DxfLayout, DxfOptions, cycle_csv, drawing_svg, dxf, gif, report_html};
    let mut doc = load_study_with_gait(a.design.as_deref(), a.gait.as_deref())?;
    if let Some(v) = a.speed {
        doc.settings.speed_fraction = v;
    }
    let design = doc.design.clone();
    let bytes: Vec<u8> = match a.format.as_str() {
        "json" => design.to_json().into_bytes(),
        "csv" => cycle_csv(&doc, a.samples)?.into_bytes(),
        "svg" => drawing_svg(&design, a.phase)?.into_bytes(),
        "dxf" => dxf(
            &design,
            a.phase,
            &DxfOptions {
                link_width_mm: a.link_width,
                hole_diameter_mm: a.hole.unwrap_or(doc.settings.hardware.bore_mm),
                hole_at: a.hole_at.clone(),
                layout: if a.layout == "assembly" {
                    DxfLayout::Assembly
                } else {
                    DxfLayout::Parts
                },
                sheet_mm: a.sheet,
                adjustable: doc.gait_set.adjustable.clone(),
                ..DxfOptions::default()
            },
        )?,
        "bom" => {
            let material = exolink::dynamics::LinkMaterial {
                width_mm: a.link_width,
                ..exolink::dynamics::LinkMaterial::default()
            };
            let bom = exolink::io::parts::bom_csv(&design, &material, &doc.settings.hardware, &a.hole_at)?;
            if doc.gait_set.is_single() {
                bom.into_bytes()
            } else {
                // A machine for a gait set lists its adjustables and each gait's settings.
                let report = doc
                    .measure_set(&doc.gait_set_cases(), &doc.gait_set.adjustable)
                    .map_err(anyhow::Error::msg)?;
                exolink::io::parts::bom_settings_rows(
                    &bom,
                    &design,
                    &doc.gait_set.adjustable,
                    &report,
                    a.hole.unwrap_or(doc.settings.hardware.bore_mm),
                    &a.hole_at,
                )
                .into_bytes()
            }
        }
        "gif" => gif(&design, a.frames, a.size.0, a.size.1, doc.settings.speed_fraction)?,
        _ => report_html(&doc)?.into_bytes(),
    };
    exolink::files::write_atomic(&a.out, &bytes).with_context(|| format!("cannot write {}", a.out.display()))?;
    println!("wrote {} ({} bytes)", a.out.display(), bytes.len());
    Ok(())
}

/// `JOINT=MM`: a joint's name and a hole diameter in (0, 100] mm.
fn parse_hole_at(s: &str) -> Result<(String, f64), String> {
    let bad = || format!("`{s}` is not JOINT=MM with a diameter above 0 and at most 100 mm (e.g. A=10)");
    let (j, d) = s.split_once('=').ok_or_else(bad)?;
    let d: f64 = d.trim().parse().map_err(|_| bad())?;
    let j = j.trim();
    if j.is_empty() || !(d.is_finite() && d > 0.0 && d <= 100.0) {
        return Err(bad());
    }
    Ok((j.to_string(), d))
}

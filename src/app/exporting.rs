//! Exports from the app: the file dialog for each kind, writing in the background (the
//! PNG through the renderer), and the bytes of each kind.

use super::ExolinkApp;
use super::dialogs::FilePurpose;
use super::file_browser::BrowseKind;
use super::{jobs, panels};
use crate::study::Document;
use std::path::Path;

impl ExolinkApp {
    pub(super) fn export(&mut self, what: panels::Export) {
        use panels::Export;
        let d = self.good.clone();
        let (ext, label) = match what {
            Export::Png => ("png", "PNG image"),
            Export::Json => ("json", "exolink design"),
            Export::Csv => ("csv", "cycle CSV"),
            Export::Svg => ("svg", "SVG drawing"),
            Export::Dxf => ("dxf", "DXF outlines"),
            Export::Gif => ("gif", "GIF animation"),
            Export::Html => ("html", "HTML report"),
        };
        let name = format!("{}.{ext}", d.name.replace(['/', '\\'], "_"));
        self.ask_file(FilePurpose::Export(what), BrowseKind::Save, &name, &[(label, &[ext])]);
    }

    /// Writes an export of the last good design to `path` (atomically).
    pub fn export_to(&self, what: panels::Export, path: &Path) -> Result<(), String> {
        if what == panels::Export::Png {
            return self.export_png(path);
        }
        let bytes = export_bytes(what, &self.good_study(), self.anim.phase)?;
        crate::files::write_atomic(path, &bytes).map_err(|e| e.to_string())
    }

    /// Writes an export to `path` on a thread named `export` (a GIF takes seconds; the
    /// UI goes on), saying so when it is written; the PNG, which needs the renderer,
    /// at once.
    pub(super) fn export_in_background(&mut self, what: panels::Export, path: &Path) {
        // A finished export says so before another takes its place.
        if self.poll_export() {
            self.toast_error("An export is still being written: export again once it is done");
            return;
        }
        if what == panels::Export::Png {
            match self.export_to(what, path) {
                Ok(()) => self.toast(format!("Exported {}", path.display())),
                Err(e) => self.toast_error(format!("Export failed: {e}")),
            }
            return;
        }
        let (study, phase, path) = (self.good_study(), self.anim.phase, path.to_path_buf());
        self.exporting = Some(jobs::Task::spawn("export", move |_, status| {
            status(format!("writing {}", path.display()));
            let bytes = export_bytes(what, &study, phase)?;
            crate::files::write_atomic(&path, &bytes).map_err(|e| e.to_string())?;
            Ok(path)
        }));
    }

    /// Says when a background export is written; true while one runs.
    pub(super) fn poll_export(&mut self) -> bool {
        let Some(t) = &mut self.exporting else { return false };
        let Some(r) = t.poll().cloned() else { return true };
        self.exporting = None;
        match r {
            Ok(p) => self.toast(format!("Exported {}", p.display())),
            Err(e) => self.toast_error(format!("Export failed: {e}")),
        }
        false
    }

    /// True while an export is being written in the background.
    pub fn exporting(&self) -> bool {
        self.exporting.as_ref().is_some_and(|t| t.running())
    }

    /// The canvas as a PNG at twice its on-screen size, drawn by the same renderer.
    pub(super) fn export_png(&self, path: &Path) -> Result<(), String> {
        let rs = self.render_state.as_ref().ok_or("no graphics device")?;
        let gpu = crate::render::Gpu {
            device: rs.device.clone(),
            queue: rs.queue.clone(),
            adapter_name: rs.adapter.get_info().name,
        };
        let (rect, view) = self.last_canvas.ok_or("the canvas has not been drawn yet")?;
        let (w, h) = ((rect.width() * 2.0) as u32, (rect.height() * 2.0) as u32);
        let mut v = view;
        v.scale *= 2.0;
        let pose = self
            .good
            .prepare()
            .pose_at_phase(self.anim.phase)
            .map_err(|e| e.to_string())?;
        let scene = self.scene_at(&pose, None);
        let rgba = crate::render::render_rgba(&gpu, &scene, &v, w, h).map_err(|e| e.to_string())?;
        let png = crate::render::encode_png(&rgba, w, h)?;
        crate::files::write_atomic(path, &png).map_err(|e| e.to_string())
    }
}

/// The bytes of export `what` (not the PNG, which needs the renderer) of `study` (its
/// last good design) at gait phase `phase`.
pub(super) fn export_bytes(what: panels::Export, study: &Document, phase: f64) -> Result<Vec<u8>, String> {
    use panels::Export;
    let d = &study.design;
    let e = |e: crate::io::export::ExportError| e.to_string();
    Ok(match what {
        Export::Png => return Err("a PNG needs the renderer".into()),
        Export::Json => d.to_json().into_bytes(),
        Export::Csv => crate::io::export::cycle_csv(study, 360).map_err(e)?.into_bytes(),
        Export::Svg => crate::io::export::drawing_svg(d, phase).map_err(e)?.into_bytes(),
        Export::Dxf => {
            // The study's bore, and its adjustables as slots and rows of holes.
            let opts = crate::io::export::DxfOptions {
                hole_diameter_mm: study.settings.hardware.bore_mm,
                adjustable: study.gait_set.adjustable.clone(),
                ..Default::default()
            };
            crate::io::export::dxf(d, phase, &opts).map_err(e)?
        }
        Export::Gif => crate::io::export::gif(d, 60, 640, 480, study.settings.speed_fraction).map_err(e)?,
        Export::Html => crate::io::export::report_html(study).map_err(e)?.into_bytes(),
    })
}

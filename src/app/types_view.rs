//! The type picker window: the thesis's leg family with thumbnails, the whole atlas and
//! a screen's results (their tabs are `atlas_view.rs` and `screen_view.rs`).
use super::ExolinkApp;
use super::panels::*;
use super::sketch::{Sketch, draw_thumb};
use crate::linkage::design::Design;
use crate::structure::{LinkageType, find_assembling_values, leg_family};
use crate::study::Command;

impl ExolinkApp {
    pub(super) fn types_window(&mut self, ctx: &egui::Context) {
        if !self.panels.show_types {
            return;
        }
        let mut open = true;
        let mut chosen: Option<(LinkageType, String)> = None;
        let mut opened = false;
        egui::Window::new("Linkage types")
            .open(&mut open)
            .default_width(560.0)
            .show(ctx, |ui| {
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut self.panels.picker_tab, PickerTab::Family, "Leg family");
                    ui.selectable_value(&mut self.panels.picker_tab, PickerTab::Atlas, "Atlas");
                    ui.selectable_value(&mut self.panels.picker_tab, PickerTab::Screen, "Screen");
                });
                if self.panels.picker_tab == PickerTab::Screen {
                    opened = self.screen_tab(ui);
                    return;
                }
                if self.panels.picker_tab == PickerTab::Atlas {
                    ui.label(
                        "Every hip-and-knee leg of the six- and eight-link one-DOF chains, with the Assur groups it needs.",
                    );
                    opened = self.atlas_tab(ui);
                    return;
                }
                ui.label(
                    "Types from the Assur-group synthesis; the five the thesis counts are marked as thesis types.",
                );
                let Some(task) = &mut self.panels.types else { return };
                let thumbs = match task.poll() {
                    None => {
                        ui.spinner();
                        return;
                    }
                    Some(Err(e)) => {
                        ui.label(e.clone());
                        return;
                    }
                    Some(Ok(t)) => t,
                };
                egui::ScrollArea::vertical().max_height(480.0).show(ui, |ui| {
                    egui::Grid::new("types").num_columns(4).show(ui, |ui| {
                        for (i, t) in thumbs.iter().enumerate() {
                            ui.vertical(|ui| {
                                let (rect, resp) =
                                    ui.allocate_exact_size(egui::vec2(120.0, 90.0), egui::Sense::click());
                                draw_thumb(ui, rect, &t.sketch, resp.hovered());
                                let name = format!("type {}", t.ty.display_name());
                                resp.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, name.clone()));
                                ui.label(format!(
                                    "{}{}",
                                    t.ty.display_name(),
                                    if t.ty.in_thesis_count { " (thesis)" } else { "" }
                                ));
                                ui.horizontal_wrapped(|ui| {
                                    for c in t.ty.configurations() {
                                        if ui.small_button(format!("{}{c}", t.ty.display_name())).clicked() {
                                            chosen = Some((t.ty.clone(), c));
                                        }
                                    }
                                });
                                if resp.on_hover_text(&t.ty.description).clicked()
                                    && let Some(c) = t.ty.configurations().first()
                                {
                                    chosen = Some((t.ty.clone(), c.clone()));
                                }
                            });
                            if i % 4 == 3 {
                                ui.end_row();
                            }
                        }
                    });
                });
            });
        if let Some((t, code)) = chosen {
            match design_of_type(&t, &code) {
                Ok(d) => {
                    self.edit(Command::ReplaceDesign(d), None);
                    self.framing.request_fit();
                    self.toast(format!(
                        "{}{code}: dimensions that assemble; run synthesis to fit the gait",
                        t.display_name()
                    ));
                    open = false;
                }
                Err(e) => self.toast_error(e),
            }
        }
        if opened {
            open = false;
        }
        self.panels.show_types = open;
    }
}

/// A design of type `t` in configuration `code` with dimensions that assemble.
pub(super) fn design_of_type(t: &LinkageType, code: &str) -> Result<Design, String> {
    let lk = t.design(code).map_err(|e| e.to_string())?;
    let values = find_assembling_values(&lk, 1, 20_000, 360, 3.0)
        .ok_or_else(|| format!("{}{code}: no assembling dimensions found", t.display_name()))?;
    Design::new(
        &format!("{}{code}", t.display_name()),
        t.display_name(),
        &t.description,
        lk,
        values,
    )
    .map_err(|e| e.to_string())
}

/// Thumbnails of the leg family (computed off the UI thread).
pub(super) fn thumbnails() -> Vec<TypeThumb> {
    leg_family()
        .into_iter()
        .filter_map(|ty| {
            let sketch = Sketch::of(&ty.linkage().ok()?)?;
            Some(TypeThumb { ty, sketch })
        })
        .collect()
}

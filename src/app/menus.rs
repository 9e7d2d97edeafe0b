//! The menu bar, the keyboard shortcuts (handled in one place), the status bar and the
//! animation timeline.

use super::*;

impl ExolinkApp {
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context) {
        let typing = ctx.egui_wants_keyboard_input();
        let pressed = |s: &egui::KeyboardShortcut| ctx.input_mut(|i| i.consume_shortcut(s));
        if pressed(&keys::REDO) || pressed(&keys::REDO_Y) {
            self.redo();
        }
        if pressed(&keys::UNDO) {
            self.undo();
        }
        if pressed(&keys::NEW) {
            self.request(Pending::New);
        }
        if pressed(&keys::OPEN) {
            self.request(Pending::Open(None));
        }
        if pressed(&keys::SAVE_AS) {
            self.save_as();
        }
        if pressed(&keys::SAVE) {
            self.save();
        }
        if pressed(&keys::QUIT) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        if typing {
            return;
        }
        if pressed(&keys::PLAY) {
            self.anim.playing = !self.anim.playing;
        }
        if pressed(&keys::STEP_BACK) {
            self.step_frame(-1);
        }
        if pressed(&keys::STEP_FORWARD) {
            self.step_frame(1);
        }
        if pressed(&keys::FIT) {
            self.framing.request_fit();
        }
    }

    pub(super) fn menu_bar(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui
                    .add(egui::Button::new("New").shortcut_text(ctx.format_shortcut(&keys::NEW)))
                    .clicked()
                    && first_pass(ui)
                {
                    self.request(Pending::New);
                }
                if ui
                    .add(egui::Button::new("Open…").shortcut_text(ctx.format_shortcut(&keys::OPEN)))
                    .clicked()
                    && first_pass(ui)
                {
                    self.request(Pending::Open(None));
                }
                ui.menu_button("Open recent", |ui| {
                    if self.prefs.recent.is_empty() {
                        ui.label("(none)");
                    }
                    for p in self.prefs.recent.clone() {
                        if ui.button(p.display().to_string()).clicked() && first_pass(ui) {
                            self.request(Pending::Open(Some(p)));
                        }
                    }
                });
                ui.separator();
                if ui
                    .add(egui::Button::new("Save").shortcut_text(ctx.format_shortcut(&keys::SAVE)))
                    .clicked()
                    && first_pass(ui)
                {
                    self.save();
                }
                if ui
                    .add(egui::Button::new("Save as…").shortcut_text(ctx.format_shortcut(&keys::SAVE_AS)))
                    .clicked()
                    && first_pass(ui)
                {
                    self.save_as();
                }
                if ui.button("Import gait…").clicked() && first_pass(ui) {
                    self.import_gait_dialog();
                }
                if ui.button("Import gait with options…").clicked() && first_pass(ui) {
                    self.import_gait_with_options_dialog();
                }
                ui.menu_button("Export", |ui| {
                    for (e, label) in panels::Export::ALL {
                        if ui.button(label).clicked() && first_pass(ui) {
                            self.export(e);
                        }
                    }
                });
                self.dialogs_menu(ui);
                ui.separator();
                if ui
                    .add(egui::Button::new("Quit").shortcut_text(ctx.format_shortcut(&keys::QUIT)))
                    .clicked()
                    && first_pass(ui)
                {
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("Edit", |ui| {
                let undo = self.history.undo_label().map(|l| format!("Undo {l}"));
                if ui
                    .add_enabled(
                        undo.is_some(),
                        egui::Button::new(undo.unwrap_or_else(|| "Undo".into()))
                            .shortcut_text(ctx.format_shortcut(&keys::UNDO)),
                    )
                    .clicked()
                    && first_pass(ui)
                {
                    self.undo();
                }
                let redo = self.history.redo_label().map(|l| format!("Redo {l}"));
                if ui
                    .add_enabled(
                        redo.is_some(),
                        egui::Button::new(redo.unwrap_or_else(|| "Redo".into()))
                            .shortcut_text(ctx.format_shortcut(&keys::REDO)),
                    )
                    .clicked()
                    && first_pass(ui)
                {
                    self.redo();
                }
            });
            ui.menu_button("View", |ui| {
                if ui
                    .add(egui::Button::new("Fit linkage").shortcut_text(ctx.format_shortcut(&keys::FIT)))
                    .clicked()
                    && first_pass(ui)
                {
                    self.framing.request_fit();
                }
                if ui.button("Reset layout").clicked() && first_pass(ui) {
                    self.reset_layout = true;
                    self.framing.request_fit();
                }
                ui.checkbox(&mut self.prefs.traces, "Joint traces");
                ui.checkbox(&mut self.prefs.leg, "Leg overlay");
                ui.checkbox(&mut self.prefs.coms, "Centres of mass");
                ui.separator();
                if ui.checkbox(&mut self.prefs.dark, "Dark theme").changed() {
                    self.apply_theme(&ctx);
                }
            });
            ui.menu_button("Run", |ui| {
                if ui.button("Dimensional synthesis").clicked() && first_pass(ui) {
                    self.start_synthesis();
                }
                if ui.button("Spring optimisation").clicked() && first_pass(ui) {
                    self.start_springs();
                    // Its results where the user is looking: the Energy tab's bars.
                    self.prefs.plot_tab = plots::PlotTab::Energy;
                }
                if ui.button("Predictive dynamics").clicked() && first_pass(ui) {
                    self.start_pd();
                }
                if ui.button("Design procedure (all thesis types)").clicked() && first_pass(ui) {
                    self.start_procedure();
                }
                if ui.button("Co-design (Pareto front)").clicked() && first_pass(ui) {
                    self.start_codesign(false);
                }
                if ui
                    .button("Co-design: better than this design on every figure")
                    .clicked()
                    && first_pass(ui)
                {
                    self.start_codesign(true);
                }
            });
        });
    }

    pub(super) fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let d = &self.history.doc().design;
            let name = self
                .session
                .path
                .as_ref()
                .map_or_else(|| "unsaved".to_string(), |p| p.display().to_string());
            let dirty = if self.history.is_dirty() { " •" } else { "" };
            ui.label(format!("{} — {}{dirty}", d.name, name));
            ui.separator();
            match &self.invalid {
                Some(e) => {
                    ui.colored_label(ui.visuals().error_fg_color, format!("does not assemble: {e}"));
                }
                None => {
                    if let Some(a) = &self.analysis {
                        let j = a
                            .evaluation
                            .objective_j
                            .map_or_else(|| "—".to_string(), |j| format!("{j:.6}"));
                        ui.label(format!("J = {j}"));
                        ui.separator();
                        ui.label(format!("min margin {:.1} mm", a.evaluation.sweep.min_margin_mm()));
                    }
                }
            }
            ui.separator();
            ui.label(format!("gait {:.1} %", self.anim.phase * 100.0));
            if let Some(h) = self.hover
                && let Ok(pose) = self.good.prepare().pose_at_phase(self.anim.phase)
            {
                ui.separator();
                ui.label(format!(
                    "{} ({:.1}, {:.1}) mm",
                    self.good.linkage.joints[h], pose[h].x, pose[h].y
                ));
            }
        });
    }

    pub(super) fn timeline(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let label = if self.anim.playing { "Pause" } else { "Play" };
            if ui
                .add(egui::Button::new(label).shortcut_text(ui.ctx().format_shortcut(&keys::PLAY)))
                .on_hover_text("Play or pause the gait cycle")
                .clicked()
                && first_pass(ui)
            {
                self.anim.playing = !self.anim.playing;
            }
            if ui
                .button("-1 frame")
                .on_hover_text("One frame (1/360 of the cycle) back: Left arrow")
                .clicked()
                && first_pass(ui)
            {
                self.step_frame(-1);
            }
            if ui
                .button("+1 frame")
                .on_hover_text("One frame forward: Right arrow")
                .clicked()
                && first_pass(ui)
            {
                self.step_frame(1);
            }
            ui.checkbox(&mut self.anim.looping, "Loop");
            let l = ui.label("Speed");
            ui.add(
                egui::DragValue::new(&mut self.prefs.anim_speed)
                    .range(0.05..=2.0)
                    .speed(0.01)
                    .fixed_decimals(2)
                    .suffix(" × walking"),
            )
            .labelled_by(l.id)
            .on_hover_text("Fraction of normal walking speed (cycle 1.074 s at 1.0)");
            ui.separator();
            let mut pct = self.anim.phase * 100.0;
            // The phase in a fixed-width label of one decimal (the slider's own value
            // would show 3, 4 or 5 decimals from frame to frame, and fixed decimals there
            // would round the running phase and report it as a user change), its name,
            // then the slider in what is left, so that nothing is cut off.
            ui.label(egui::RichText::new(format!("{pct:5.1}")).monospace());
            let name = ui.label("gait %");
            let w = (ui.available_width() - 4.0).max(100.0);
            ui.spacing_mut().slider_width = w;
            if ui
                .add(egui::Slider::new(&mut pct, 0.0..=100.0).show_value(false))
                .labelled_by(name.id)
                .changed()
            {
                self.anim.phase = (pct / 100.0).clamp(0.0, 1.0) % 1.0;
                self.anim.playing = false;
                // The status line above was drawn with the old phase.
                ui.ctx().request_repaint();
            }
        });
    }
}

//! The left design panel (type, configuration, parameters, subject, springs), the
//! background-job section and the type picker window.

use super::ExolinkApp;
use super::jobs::{SynthesisJob, Task, start_pd, start_procedure, start_springs};
use super::preview::Preview;
use super::sketch::{Sketch, draw_thumb};
use crate::dynamics::SpringCase;
use crate::dynamics::predictive::PdResult;
use crate::linkage::design::Design;
use crate::linkage::leg::Role;
use crate::linkage::model::Unit;
use crate::structure::{LinkageType, find_assembling_values, find_type, leg_family};
use crate::study::{Command, SpringJoint, SpringSetting};
use crate::synthesis::procedure::{Candidates, ProcedureResult, ProcedureSettings};
use crate::synthesis::{Method, ProblemSettings, Settings};
use std::time::Duration;

/// What the Export menu writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Export {
    /// The canvas, drawn by the wgpu renderer.
    Png,
    /// The design file.
    Json,
    /// One cycle of kinematics and dynamics.
    Csv,
    /// A dimensioned drawing.
    Svg,
    /// Link outlines for manufacture.
    Dxf,
    /// The animation.
    Gif,
    /// A full report.
    Html,
}

impl Export {
    /// Every export with its menu label.
    pub const ALL: [(Export, &'static str); 7] = [
        (Export::Png, "Canvas as PNG…"),
        (Export::Json, "Design JSON…"),
        (Export::Csv, "Cycle data CSV…"),
        (Export::Svg, "Drawing SVG…"),
        (Export::Dxf, "Outlines DXF…"),
        (Export::Gif, "Animation GIF…"),
        (Export::Html, "Report HTML…"),
    ];
}

/// A type shown in the picker: its name, configurations and a pose for the thumbnail.
pub struct TypeThumb {
    ty: LinkageType,
    sketch: Sketch,
}

/// Synthesis settings as the panel edits them.
#[derive(Clone, Debug)]
pub struct SynthUi {
    /// Show the best-so-far on the canvas while it runs.
    pub preview: bool,
}

/// State of the panels and the background jobs.
pub struct PanelState {
    preview: Option<Preview>,
    /// The co-design run and its front.
    pub codesign: Option<super::codesign::CodesignState>,
    /// Synthesis settings.
    pub synth_ui: SynthUi,
    /// The synthesis job.
    pub synth: Option<SynthesisJob>,
    /// The finished synthesis's best design's figures (its own gait), before it is
    /// applied.
    synth_figures: Option<Result<crate::analysis::metrics::Metrics, String>>,
    /// The synthesis's own time (stands still while paused).
    synth_clock: super::jobs::Stopwatch,
    /// Spring optimisation: clutched springs.
    pub springs_clutched: bool,
    /// Spring optimisation: largest stiffness (N·m/rad).
    pub k_max: f64,
    /// Spring optimisation job.
    pub springs: Option<Task<Vec<SpringCase>>>,
    /// What the spring optimisation was run for ([`ExolinkApp::dynamics_inputs`]).
    springs_for: Option<DynamicsInputs>,
    /// Predictive-dynamics job.
    pub pd: Option<Task<PdResult>>,
    /// What the predictive dynamics were run for.
    pd_for: Option<DynamicsInputs>,
    /// Design-procedure job.
    pub procedure: Option<Task<ProcedureResult>>,
    /// What the procedure was run for: the gait set and its settings.
    procedure_for: Option<(crate::gait::set::GaitSet, ProcedureSettings)>,
    /// Type picker open.
    pub show_types: bool,
    types: Option<Task<Vec<TypeThumb>>>,
    /// The type picker's tab.
    pub picker_tab: PickerTab,
    /// The type picker's Atlas tab.
    pub atlas: super::atlas_view::AtlasBrowser,
    /// The type picker's Screen tab.
    pub screen: super::screen_view::ScreenBrowser,
    /// Gesture of the widget being dragged: (widget key, gesture id).
    drag_gesture: Option<(u64, u64)>,
    /// The gait-set section.
    pub gait_set: super::gait_set_view::GaitSetView,
}

/// The type picker's tabs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PickerTab {
    /// The leg family's types.
    Family,
    /// The atlas legs.
    Atlas,
    /// An atlas screen's results.
    Screen,
}

impl Default for PanelState {
    fn default() -> Self {
        PanelState {
            preview: None,
            codesign: None,
            synth_ui: SynthUi { preview: true },
            synth: None,
            synth_clock: super::jobs::Stopwatch::default(),
            synth_figures: None,
            springs_clutched: true,
            k_max: 200.0,
            springs: None,
            springs_for: None,
            pd: None,
            pd_for: None,
            procedure: None,
            procedure_for: None,
            show_types: false,
            types: None,
            picker_tab: PickerTab::Family,
            atlas: Default::default(),
            screen: Default::default(),
            drag_gesture: None,
            gait_set: Default::default(),
        }
    }
}

impl PanelState {
    /// The synthesis's best so far, while it runs and preview is on.
    pub fn preview(&self) -> Option<&Preview> {
        let running = self.synth.as_ref().is_some_and(|j| j.running());
        let synth = self.preview.as_ref().filter(|_| running && self.synth_ui.preview);
        synth.or_else(|| self.codesign.as_ref().and_then(|c| c.hover_preview()))
    }

    /// Polls every job; true when one of them just finished.
    pub fn poll_jobs(&mut self) -> bool {
        let mut done = false;
        if let Some(c) = &mut self.codesign {
            done |= c.poll();
        }
        if let Some(j) = &mut self.synth {
            done |= j.poll();
            // Re-solve the preview only when the best candidate changed.
            match j.best().filter(|_| j.running() && self.synth_ui.preview) {
                Some(best) if self.preview.as_ref().is_none_or(|p| !p.shows(&best.values)) => {
                    let design = j.design_of(&best);
                    self.preview = Preview::keyed(best.values, design);
                }
                Some(_) => {}
                None => self.preview = None,
            }
        }
        if let Some(t) = &mut self.springs {
            t.poll();
        }
        if let Some(t) = &mut self.pd {
            t.poll();
        }
        if let Some(t) = &mut self.procedure {
            t.poll();
        }
        if let Some(t) = &mut self.types {
            t.poll();
        }
        done
    }

    /// True while a job makes progress (the UI keeps repainting to show it).
    pub fn any_running(&self) -> bool {
        // A paused synthesis needs no repaint until it is resumed.
        self.synth.as_ref().is_some_and(|j| j.running() && !j.is_paused())
            || self.codesign.as_ref().is_some_and(|c| c.running())
            || self.springs.as_ref().is_some_and(|t| t.running())
            || self.pd.as_ref().is_some_and(|t| t.running())
            || self.procedure.as_ref().is_some_and(|t| t.running())
            || self.types.as_ref().is_some_and(|t| t.running())
    }

    /// Cancels every job (the window is closing).
    pub fn cancel_all(&mut self) {
        if let Some(j) = &self.synth {
            j.cancel();
        }
        self.codesign = None;
        self.springs = None;
        self.pd = None;
        self.procedure = None;
        self.types = None;
    }
}

/// A job's start button, with a spinner and its status while it runs; true when clicked
/// (on the frame's first pass only).
fn start_row<T: Send + 'static>(ui: &mut egui::Ui, label: &str, task: Option<&Task<T>>) -> bool {
    let running = task.is_some_and(|t| t.running());
    let mut clicked = false;
    ui.horizontal(|ui| {
        clicked = ui.add_enabled(!running, egui::Button::new(label)).clicked() && super::first_pass(ui);
        if let (true, Some(t)) = (running, task) {
            ui.spinner();
            ui.label(t.status());
        }
    });
    clicked
}

/// What a spring optimisation or predictive-dynamics result depends on: the design,
/// the subject, the crank speed (fraction of normal walking) and the hardware.
type DynamicsInputs = (
    crate::linkage::design::Design,
    crate::study::SubjectSetting,
    f64,
    crate::dynamics::Hardware,
);

/// Says that a result shown below was computed for other inputs, when `stale`.
fn stale_line(ui: &mut egui::Ui, stale: bool, why: &str) {
    if stale {
        ui.colored_label(ui.visuals().warn_fg_color, format!("Stale: {why}."));
    }
}

/// A finished task's result; its error is shown in red. `None` while it runs or when
/// there is none (or it failed).
fn finished<T: Clone + Send + 'static>(ui: &mut egui::Ui, task: Option<&mut Task<T>>) -> Option<T> {
    match task?.poll()? {
        Ok(r) => Some(r.clone()),
        Err(e) => {
            ui.colored_label(ui.visuals().error_fg_color, format!("Failed: {e}"));
            None
        }
    }
}

/// One undo step per drag of a widget: the gesture id while `r` is dragged.
fn gesture_for(app: &mut ExolinkApp, key: u64, r: &egui::Response) -> Option<u64> {
    if r.dragged() || r.drag_started() {
        if let Some((k, g)) = app.panels.drag_gesture
            && k == key
        {
            return Some(g);
        }
        let g = app.new_gesture();
        app.panels.drag_gesture = Some((key, g));
        Some(g)
    } else {
        None
    }
}

fn end_drag(app: &mut ExolinkApp, r: &egui::Response) {
    if r.drag_stopped() {
        app.panels.drag_gesture = None;
        app.end_gesture();
    }
}

impl ExolinkApp {
    pub(super) fn design_panel(&mut self, ui: &mut egui::Ui) {
        ui.add_space(4.0);
        self.type_section(ui);
        ui.separator();
        self.summary_section(ui);
        ui.separator();
        egui::CollapsingHeader::new("Dimensions")
            .default_open(true)
            .show(ui, |ui| self.parameter_section(ui));
        egui::CollapsingHeader::new("Gait")
            .default_open(true)
            .show(ui, |ui| self.gait_section(ui));
        egui::CollapsingHeader::new("Gait set")
            .default_open(false)
            .show(ui, |ui| self.gait_set_section(ui));
        egui::CollapsingHeader::new("Subject and speed")
            .default_open(true)
            .show(ui, |ui| self.subject_section(ui));
        egui::CollapsingHeader::new("Springs")
            .default_open(true)
            .show(ui, |ui| self.spring_section(ui));
        egui::CollapsingHeader::new("Background jobs")
            .default_open(true)
            .show(ui, |ui| self.jobs_section(ui));
    }

    /// The study's reference gait and, for an imported one, its import report.
    fn gait_section(&mut self, ui: &mut egui::Ui) {
        let g = self.doc().gait.clone();
        ui.label(format!("Reference: {}", g.gait.source));
        if let Some(r) = &g.report {
            ui.label(format!(
                "{} · {} / {} · {}",
                r.format, r.columns[1], r.columns[2], r.stride_from
            ));
            ui.label(format!(
                "{} stride(s) used, first {:.3}–{:.3}{}",
                r.strides.len().max(1),
                r.stride[0],
                r.stride[1],
                if r.excluded_strides.is_empty() {
                    String::new()
                } else {
                    format!(", {} set aside", r.excluded_strides.len())
                }
            ));
            for w in &r.warnings {
                ui.colored_label(ui.visuals().warn_fg_color, format!("warning: {w}"));
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Import a lab file…").clicked() && super::first_pass(ui) {
                self.import_gait_dialog();
            }
            let thesis = crate::study::GaitSetting::default();
            if ui.add_enabled(g != thesis, egui::Button::new("Thesis gait")).clicked() {
                self.edit(Command::SetGait(Box::new(thesis)), None);
            }
        });
    }

    fn type_section(&mut self, ui: &mut egui::Ui) {
        let d = self.doc().design.clone();
        // Wrapped within the panel: a long name (an atlas leg's) ran under the scroll bar.
        ui.add(egui::Label::new(egui::RichText::new(&d.name).heading()).wrap());
        ui.horizontal(|ui| {
            ui.label("Type");
            ui.strong(if d.type_name.is_empty() { "—" } else { &d.type_name });
            if ui.button("Choose type…").clicked() {
                self.panels.show_types = true;
                if self.panels.types.is_none() {
                    self.panels.types = Some(Task::spawn("type thumbnails", |_, _| Ok(thumbnails())));
                }
            }
        });
        let current = d.linkage.configuration_code();
        let family = find_type(&d.type_name).ok();
        let configs = family
            .as_ref()
            .map(|t| t.configurations())
            .unwrap_or_else(|| d.linkage.configurations());
        ui.horizontal(|ui| {
            ui.label("Configuration");
            egui::ComboBox::from_id_salt("configuration")
                .selected_text(format!("{}{current}", d.type_name))
                .show_ui(ui, |ui| {
                    for c in &configs {
                        if ui
                            .selectable_label(*c == current, format!("{}{c}", d.type_name))
                            .clicked()
                            && *c != current
                        {
                            match d.linkage.with_configuration(c) {
                                Ok(lk) => {
                                    let mut nd = d.clone();
                                    nd.linkage = lk;
                                    if family.is_some() {
                                        nd.name = format!("{}{c}", d.type_name);
                                    }
                                    self.edit(Command::ReplaceDesign(nd), None);
                                }
                                Err(e) => self.toast_error(format!("Configuration {c}: {e}")),
                            }
                        }
                    }
                })
                .response
                .on_hover_text(
                    "Assembly mode of each group: for a dyad 1 = '+' root, 2 = '−' root (thesis eq. 3.2); for a triad or four-loop group the assembly's index (1–6) in the solver's scan",
                );
        });
    }

    fn summary_section(&mut self, ui: &mut egui::Ui) {
        if let Some(e) = self.invalid.clone() {
            egui::Frame::group(ui.style())
                .fill(ui.visuals().error_fg_color.gamma_multiply(0.15))
                .show(ui, |ui| {
                    ui.colored_label(ui.visuals().error_fg_color, "The linkage does not assemble");
                    ui.label(e);
                    ui.label(
                        "The canvas and plots show the last design that did. Undo (Ctrl+Z) or change the value back.",
                    );
                });
            return;
        }
        let Some(a) = self.analysis.clone() else { return };
        let ev = &a.evaluation;
        egui::Grid::new("summary").num_columns(2).show(ui, |ui| {
            ui.label("Objective J");
            ui.label(ev.objective_j.map_or_else(|| "—".into(), |j| format!("{j:.6} rad²")));
            ui.end_row();
            for o in &ev.outputs {
                ui.label(format!("{} max error", o.name));
                ui.label(format!(
                    "{:.4} rad ({:.2}°)",
                    o.max_error_rad,
                    o.max_error_rad.to_degrees()
                ));
                ui.end_row();
            }
            ui.label("Min singularity margin");
            ui.label(format!("{:.2} mm", ev.sweep.min_margin_mm()));
            ui.end_row();
            // The thesis's feasibility, at the study's ξ; the buildable limits follow.
            let xi = self.doc().settings.xi_mm;
            ui.label(format!("Thesis problem (ξ {} mm)", crate::text::num(xi)));
            let why = infeasible_because(ev, xi);
            one_line(
                ui,
                why.map_or_else(|| "feasible".into(), |w| format!("infeasible: {w}")),
                None,
            );
            ui.end_row();
        });
        if let Some(m) = &a.metrics {
            engineering_rows(ui, m, a.reference.as_ref());
            limit_rows(ui, m, self.doc());
        }
    }

    fn parameter_section(&mut self, ui: &mut egui::Ui) {
        let d = self.doc().design.clone();
        egui::Grid::new("params").num_columns(3).striped(true).show(ui, |ui| {
            for (i, (p, &v)) in d.linkage.params.iter().zip(&d.values).enumerate() {
                let mut x = v;
                let (unit, speed) = match p.unit {
                    Unit::Millimetre => (" mm", 0.2),
                    Unit::Radian => (" rad", 0.002),
                };
                let bounds = match p.unit {
                    Unit::Millimetre => format!("{:.1} – {:.1} mm", p.lower, p.upper),
                    Unit::Radian => format!(
                        "{:.4} – {:.4} rad ({:.1}° – {:.1}°)",
                        p.lower,
                        p.upper,
                        p.lower.to_degrees(),
                        p.upper.to_degrees()
                    ),
                };
                let label = ui.label(&p.name).on_hover_text(format!(
                    "{}\nbounds {bounds}{}\nslider: hold Shift for a tenth of the motion",
                    p.meaning,
                    if p.fixed { "\nfixed (measured on the user)" } else { "" }
                ));
                let key = i as u64;
                let r1 = ui
                    .add(
                        egui::DragValue::new(&mut x)
                            .speed(speed)
                            .fixed_decimals(if p.unit == Unit::Millimetre { 2 } else { 4 })
                            .suffix(unit),
                    )
                    .labelled_by(label.id);
                let mut y = x;
                let r2 = ui
                    .add(egui::Slider::new(&mut y, p.lower..=p.upper).show_value(false))
                    .labelled_by(label.id);
                // Shift: the slider moves a tenth as far (its whole range is many
                // times a length's useful change).
                // With Shift, the pointer's motion counts a tenth and a click does not
                // jump to where it lands.
                let y = if ui.input(|i| i.modifiers.shift) && r2.changed() {
                    let per_point = (p.upper - p.lower) / f64::from(r2.rect.width().max(1.0));
                    (v + 0.1 * per_point * f64::from(r2.drag_delta().x)).clamp(p.lower, p.upper)
                } else {
                    y
                };
                for (r, val) in [(&r1, x), (&r2, y)] {
                    if r.changed() && val != v {
                        let g = gesture_for(self, key, r);
                        self.edit(Command::SetParam { index: i, value: val }, g);
                    }
                    end_drag(self, r);
                }
                ui.end_row();
            }
        });
    }

    fn subject_section(&mut self, ui: &mut egui::Ui) {
        let d = self.doc().design.clone();
        if let Some(i) = d
            .linkage
            .params
            .iter()
            .position(|p| p.fixed && p.unit == Unit::Millimetre)
        {
            ui.horizontal(|ui| {
                let l = ui.label("Thigh length (measured)");
                let mut x = d.values[i];
                let r = ui
                    .add(
                        egui::DragValue::new(&mut x)
                            .speed(0.5)
                            .range(200.0..=600.0)
                            .suffix(" mm"),
                    )
                    .labelled_by(l.id);
                if r.changed() {
                    let g = gesture_for(self, 10_000, &r);
                    self.edit(Command::SetParam { index: i, value: x }, g);
                }
                end_drag(self, &r);
            });
        }
        ui.horizontal(|ui| {
            let l = ui.label("Dynamics speed");
            let speed = self.doc().settings.speed_fraction;
            let mut s = speed;
            let r = ui
                .add(
                    egui::DragValue::new(&mut s)
                        .range(0.05..=1.0)
                        .speed(0.005)
                        .fixed_decimals(3)
                        .suffix(" × walking"),
                )
                .labelled_by(l.id);
            if r.changed() && s != speed {
                let mut st = self.doc().settings.clone();
                st.speed_fraction = s;
                let g = gesture_for(self, 10_001, &r);
                self.edit(Command::SetSettings(st), g);
            }
            end_drag(self, &r);
        });
        ui.label(format!(
            "Cycle {:.3} s at this speed.",
            crate::dynamics::NORMAL_CYCLE_S / self.doc().settings.speed_fraction
        ));
        let sub = self.doc().subject.clone();
        let mut n = sub.clone();
        let r1 = ui
            .checkbox(&mut n.thesis_masses, "Thesis masses")
            .on_hover_text("The thesis subject (Table 4.4); Table 7.2 exactly for D112 at its own dimensions, links from their dimensions (aluminium flat bar 20 × 5 mm) otherwise");
        let r2 = ui
            .add_enabled_ui(!n.thesis_masses, |ui| {
                ui.horizontal(|ui| {
                    let l = ui.label("Body mass");
                    ui.add(
                        egui::DragValue::new(&mut n.body_mass_kg)
                            .range(20.0..=250.0)
                            .speed(0.2)
                            .suffix(" kg"),
                    )
                    .labelled_by(l.id)
                    .on_hover_text("Thigh and shank from de Leva (1996); links from their dimensions (aluminium flat bar 20 × 5 mm)")
                })
                .inner
            })
            .inner;
        let mut h = n.height_m.unwrap_or(0.0);
        let r3 = ui
            .horizontal(|ui| {
                let l = ui.label("Height");
                ui.add(
                    egui::DragValue::new(&mut h)
                        .range(0.0..=2.5)
                        .speed(0.005)
                        .custom_formatter(|v, _| {
                            if v < 0.5 {
                                "not given".into()
                            } else {
                                format!("{v:.3} m")
                            }
                        })
                        .custom_parser(|t| {
                            let t = t.trim().trim_end_matches('m').trim();
                            if t.is_empty() || t == "not given" {
                                Some(0.0)
                            } else {
                                t.parse().ok()
                            }
                        }),
                )
                .labelled_by(l.id)
                .on_hover_text("Recorded with the study (below 0.5 m: not given)")
            })
            .inner;
        n.height_m = (h >= 0.5).then_some(h);
        if n != sub {
            let g = if r1.changed() {
                None
            } else if r3.changed() {
                gesture_for(self, 11_001, &r3)
            } else {
                gesture_for(self, 11_000, &r2)
            };
            self.edit(Command::SetSubject(n), g);
        }
        end_drag(self, &r2);
        end_drag(self, &r3);
        self.hardware_section(ui);
    }

    /// The buildable-limits switch and the hardware the mass model and the bill of
    /// materials count, each edit one undo step (a drag: one step).
    fn hardware_section(&mut self, ui: &mut egui::Ui) {
        let st = self.doc().settings.clone();
        let mut n = st.clone();
        let mut buildable = st.hole_limit || st.min_transmission_deg > 0.0;
        let r0 = ui.checkbox(&mut buildable, "Buildable limits").on_hover_text(format!(
            "Every dyad's transmission angle ≥ {}° and hole centres ≥ {} mm apart (the bore plus two webs); off: the thesis's problem",
            crate::study::BUILDABLE_TRANSMISSION_DEG,
            crate::text::num(st.hardware.min_hole_distance_mm())
        ));
        if r0.changed() {
            n.set_limits(if buildable {
                crate::study::Limits::Buildable
            } else {
                crate::study::Limits::Thesis
            });
        }
        let mut drags = Vec::new();
        egui::CollapsingHeader::new("Hardware")
            .id_salt("hardware")
            .show(ui, |ui| {
                let h = &mut n.hardware;
                let fields: [(&str, &mut f64, f64, f64, &str); 6] = [
                    ("Pin", &mut h.pin_kg, 0.0, 5.0, " kg each"),
                    ("Bushing", &mut h.bushing_kg, 0.0, 5.0, " kg each"),
                    ("Thigh cuff", &mut h.thigh_cuff_kg, 0.0, 20.0, " kg"),
                    ("Shank cuff", &mut h.shank_cuff_kg, 0.0, 20.0, " kg"),
                    ("Bore", &mut h.bore_mm, 0.0, 19.0, " mm"),
                    ("Least web", &mut h.min_web_mm, 0.0, 20.0, " mm"),
                ];
                for (k, (label, v, lo, hi, unit)) in fields.into_iter().enumerate() {
                    ui.horizontal(|ui| {
                        let l = ui.label(label);
                        let r = ui
                            .add(egui::DragValue::new(v).range(lo..=hi).speed(0.001).suffix(unit))
                            .labelled_by(l.id);
                        drags.push((12_000 + k as u64, r));
                    });
                }
            });
        if n != st {
            let g = drags
                .iter()
                .find(|(_, r)| r.changed())
                .and_then(|(key, r)| gesture_for(self, *key, r));
            self.edit(Command::SetSettings(n), g);
        }
        for (_, r) in &drags {
            end_drag(self, r);
        }
    }

    fn spring_section(&mut self, ui: &mut egui::Ui) {
        for (joint, label, key) in [
            (SpringJoint::Hip, "Hip", 20_000u64),
            (SpringJoint::Knee, "Knee", 21_000),
        ] {
            let s = match joint {
                SpringJoint::Hip => self.doc().hip_spring.clone(),
                SpringJoint::Knee => self.doc().knee_spring.clone(),
            };
            let mut n = s.clone();
            let mut rs = Vec::new();
            ui.horizontal(|ui| {
                rs.push(ui.checkbox(&mut n.enabled, format!("{label} spring")));
                rs.push(ui.checkbox(&mut n.clutched, "clutched"));
            });
            ui.add_enabled_ui(n.enabled, |ui| {
                ui.horizontal(|ui| {
                    if n.clutched {
                        let l = ui.label(format!("{label} on"));
                        rs.push(
                            ui.add(
                                egui::DragValue::new(&mut n.t_on_percent)
                                    .range(0.0..=100.0)
                                    .speed(0.2)
                                    .max_decimals(1)
                                    .suffix(" %"),
                            )
                            .labelled_by(l.id),
                        );
                        let l = ui.label("off");
                        rs.push(
                            ui.add(
                                egui::DragValue::new(&mut n.t_off_percent)
                                    .range(0.0..=100.0)
                                    .speed(0.2)
                                    .max_decimals(1)
                                    .suffix(" %"),
                            )
                            .labelled_by(l.id),
                        );
                    } else {
                        let l = ui.label(format!("{label} rest angle"));
                        rs.push(
                            ui.add(egui::DragValue::new(&mut n.rest_rad).speed(0.005).suffix(" rad"))
                                .labelled_by(l.id),
                        );
                    }
                });
                if n.clutched {
                    // Always there (nothing moves), on a line of its own that wraps (in
                    // the row it was cut off at the panel's edge): how long it holds,
                    // also when its window runs through the cycle's end.
                    let held = (n.t_off_percent - n.t_on_percent).rem_euclid(100.0);
                    let wraps = if n.t_off_percent < n.t_on_percent {
                        ", through the cycle's end"
                    } else {
                        ""
                    };
                    ui.add(
                        egui::Label::new(
                            egui::RichText::new(format!("engaged {held:.1} % of the cycle{wraps}")).weak(),
                        )
                        .wrap(),
                    );
                }
                ui.horizontal(|ui| {
                    let kl = ui.label(format!("{label} k"));
                    rs.push(
                        ui.add(
                            egui::DragValue::new(&mut n.k_nm_per_rad)
                                .range(0.0..=1000.0)
                                .speed(0.2)
                                .suffix(" N·m/rad"),
                        )
                        .labelled_by(kl.id),
                    );
                    rs.push(
                        ui.add(egui::Slider::new(&mut n.k_nm_per_rad, 0.0..=200.0).show_value(false))
                            .labelled_by(kl.id),
                    );
                });
            });
            if n != s {
                let r = rs.iter().find(|r| r.changed()).cloned();
                let g = r.as_ref().and_then(|r| gesture_for(self, key, r));
                self.edit(Command::SetSpring(joint, n), g);
            }
            for r in &rs {
                end_drag(self, r);
            }
        }
        if let Some(Ok(drive)) = self.analysis.as_ref().map(|a| &a.drive) {
            let e = &drive.energy_cases_j;
            if let (Some(none), Some(both)) = (e.first(), e.last()) {
                ui.label(format!(
                    "Motor energy per cycle: {:.2} J without springs, {:.2} J with these ({:+.1} %)",
                    none.1,
                    both.1,
                    100.0 * (both.1 - none.1) / none.1.max(1e-12)
                ));
            }
        }
    }

    fn jobs_section(&mut self, ui: &mut egui::Ui) {
        ui.strong("Dimensional synthesis");
        let before = self.doc().settings.clone();
        let mut st = before.clone();
        let (su, xi) = (&mut st.synthesis, &mut st.xi_mm);
        let mut drags: Vec<egui::Response> = Vec::new();
        egui::Grid::new("synth settings").num_columns(2).show(ui, |ui| {
            let l = ui.label("Time budget");
            let budget = egui::DragValue::new(&mut su.budget_s).range(1.0..=3600.0).suffix(" s");
            drags.push(ui.add(budget).labelled_by(l.id));
            ui.end_row();
            let l = ui.label("Seed");
            drags.push(ui.add(egui::DragValue::new(&mut su.seed)).labelled_by(l.id));
            ui.end_row();
            let l = ui.label("Singularity margin ξ");
            let margin = egui::DragValue::new(xi).range(0.0..=100.0).suffix(" mm");
            drags.push(ui.add(margin).labelled_by(l.id));
            ui.end_row();
            let l = ui.label("Largest link (0 = none)");
            let link = egui::DragValue::new(&mut su.max_link_mm)
                .range(0.0..=2000.0)
                .suffix(" mm");
            drags.push(ui.add(link).labelled_by(l.id));
            ui.end_row();
            ui.label("Method");
            let mut genetic = su.method == Method::Genetic;
            ui.checkbox(&mut genetic, "genetic algorithm (else JADE)");
            su.method = if genetic {
                Method::Genetic
            } else {
                Method::DifferentialEvolution
            };
            ui.end_row();
        });
        if st != before {
            // Settings are part of the study (saved with it); one drag is one undo step.
            let g = drags
                .iter()
                .enumerate()
                .find(|(_, r)| r.changed())
                .and_then(|(k, r)| gesture_for(self, 30_000 + k as u64, r));
            self.edit(Command::SetSettings(st), g);
        }
        for r in &drags {
            end_drag(self, r);
        }
        ui.checkbox(
            &mut self.panels.synth_ui.preview,
            "Preview the best so far on the canvas",
        );
        let running = self.panels.synth.as_ref().is_some_and(|j| j.running());
        ui.horizontal(|ui| {
            if ui.add_enabled(!running, egui::Button::new("Start synthesis")).clicked() && super::first_pass(ui) {
                self.start_synthesis();
            }
            if ui.add_enabled(running, egui::Button::new("Stop synthesis")).clicked()
                && let Some(j) = &self.panels.synth
            {
                j.cancel();
            }
        });
        if self.panels.synth.is_some() {
            let cancelled = self.panels.synth.as_ref().is_some_and(SynthesisJob::cancelled);
            let state = match (running, cancelled) {
                (true, _) => "running",
                (false, true) => "cancelled",
                (false, false) => "finished",
            };
            if ui
                .link(format!(
                    "Synthesis {state}: progress, result and convergence in the Synthesis tab"
                ))
                .clicked()
            {
                self.prefs.plot_tab = super::plots::PlotTab::Synthesis;
            }
        }
        ui.separator();
        ui.strong("Springs (thesis cases)");
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.panels.springs_clutched, "clutched");
            let l = ui.label("largest k");
            ui.add(
                egui::DragValue::new(&mut self.panels.k_max)
                    .range(1.0..=5000.0)
                    .suffix(" N·m/rad"),
            )
            .labelled_by(l.id);
        });
        if start_row(ui, "Optimise springs", self.panels.springs.as_ref()) {
            self.start_springs();
        }
        self.springs_result(ui);
        ui.separator();
        ui.strong("Predictive dynamics (both springs)");
        if start_row(ui, "Run predictive dynamics", self.panels.pd.as_ref()) {
            self.start_pd();
        }
        self.pd_result(ui);
        ui.separator();
        ui.strong("Design procedure (thesis types)");
        let running = self.panels.procedure.as_ref().is_some_and(|t| t.running());
        ui.horizontal(|ui| {
            if ui.add_enabled(!running, egui::Button::new("Run procedure")).clicked() && super::first_pass(ui) {
                self.start_procedure();
            }
            if running {
                if ui.button("Cancel").clicked()
                    && let Some(t) = &self.panels.procedure
                {
                    t.cancel();
                }
                ui.spinner();
                ui.label(self.panels.procedure.as_ref().map(|t| t.status()).unwrap_or_default());
            }
        });
        self.procedure_result(ui);
    }

    pub(super) fn synthesis_status(&mut self, ui: &mut egui::Ui) {
        // The run's own time: it stands still while paused and stops when the job
        // ends, so time and rate stay those of the work.
        let now = self.clock.now();
        if let Some(job) = &self.panels.synth {
            self.panels.synth_clock.observe(now, job.running(), job.is_paused());
        }
        let Some(job) = &self.panels.synth else { return };
        let elapsed = self.panels.synth_clock.elapsed(now);
        let progress = job.progress();
        let cancelled = job.cancelled();
        // The budget's share from the run's own clock, which stops while it is paused.
        let frac = match (job.generations, job.budget_s, &progress) {
            _ if !job.running() && !cancelled => 1.0,
            (Some(g), _, Some(p)) => p.generation as f64 / g.max(1) as f64,
            (_, Some(b), Some(p)) => p.elapsed_s / b.max(1e-9),
            _ => 0.0,
        }
        .clamp(0.0, 1.0);
        let paused = job.is_paused();
        let text = match (job.running(), paused) {
            (true, true) => "paused",
            (true, false) => "running",
            _ if cancelled => "cancelled",
            _ => "finished",
        };
        let running = job.running();
        ui.horizontal(|ui| {
            ui.add(
                egui::ProgressBar::new(frac as f32)
                    .desired_width(260.0)
                    .text(format!("synthesis {text} {:.0} %", frac * 100.0)),
            );
            if running && paused && ui.button("Resume").clicked() {
                job.resume();
            }
            if running && !paused && ui.button("Pause").clicked() {
                job.pause();
            }
            if running && ui.button("Cancel synthesis").clicked() {
                job.cancel();
            }
        });
        let Some(job) = &self.panels.synth else { return };
        if let Some(p) = progress {
            // Rate and time from the app's clock (fixed in tests, so snapshots are stable).
            let rate = if elapsed > 0.0 {
                format!("{:.0}", p.evaluations as f64 / elapsed)
            } else {
                "—".into()
            };
            ui.label(format!(
                "generation {}, {} evaluations, {rate} evaluations/s, {:.1} s",
                p.generation,
                p.evaluations,
                elapsed.max(0.0)
            ));
            // The best is the run's best so far; the feasible share is the current
            // population's (a restart's fresh one can hold none), said only while it runs.
            let best = format!(
                "best J {} ({})",
                if p.best.j.is_finite() {
                    format!("{:.6}", p.best.j)
                } else {
                    "—".into()
                },
                if p.best.feasible() { "feasible" } else { "infeasible" },
            );
            ui.label(if job.running() {
                format!("{best} · this generation {:.0} % feasible", 100.0 * p.feasible_fraction)
            } else {
                best
            });
        }
        if let Some(e) = &job.error {
            ui.colored_label(ui.visuals().error_fg_color, format!("Failed: {e}"));
        }
        let outcome = job
            .outcome
            .as_ref()
            .map(|o| (o.feasible, o.best.fitness.j, o.diagnosis.clone()));
        if let Some((feasible, j, diagnosis)) = outcome {
            if feasible {
                let figures = match &self.panels.synth_figures {
                    Some(Ok(m)) => format!(
                        "; {:.3} J per cycle, peak torque {:.3} N·m{}",
                        m.energy_j,
                        m.peak_torque_nm,
                        m.min_transmission_deg
                            .map_or(String::new(), |t| format!(", transmission ≥ {t:.1}°"))
                    ),
                    Some(Err(e)) => format!("; no dynamics: {e}"),
                    None => String::new(),
                };
                ui.label(format!("Result: feasible, J = {j:.6}{figures}"));
            } else {
                ui.colored_label(
                    ui.visuals().warn_fg_color,
                    format!(
                        "No feasible design found{}",
                        diagnosis.map(|d| format!(": {d}")).unwrap_or_default()
                    ),
                );
            }
            // Once the study's design is the result, there is nothing left to apply
            // (an Undo brings the button back).
            let applied = feasible && self.synthesis_applied();
            let (label, hover) = if applied {
                (
                    "Result applied",
                    "The design holds this result; Undo brings back the one before",
                )
            } else {
                (
                    "Apply result",
                    "Replace the design's dimensions with the result (one undo step)",
                )
            };
            if ui
                .add_enabled(feasible && !applied, egui::Button::new(label))
                .on_hover_text(hover)
                .on_disabled_hover_text(hover)
                .clicked()
            {
                self.apply_synthesis();
            }
        }
    }

    /// Starts dimensional synthesis of the current design's type with the panel's
    /// settings (one synthesis at a time).
    pub fn start_synthesis(&mut self) {
        let st = &self.doc().settings;
        let (problem, settings) = (st.problem_settings(), st.synthesis_settings());
        self.start_synthesis_with(problem, settings, None);
    }

    /// Starts synthesis with explicit settings; with `pause_after`, the run holds itself
    /// after that generation (Resume goes on).
    pub fn start_synthesis_with(&mut self, problem: ProblemSettings, settings: Settings, pause_after: Option<usize>) {
        if self.panels.synth.as_ref().is_some_and(|j| j.running()) {
            self.toast_error("A synthesis is already running");
            return;
        }
        let doc = self.good_document();
        let problem = ProblemSettings {
            adjustable: doc.gait_set.adjustable.clone(),
            set_objective: doc.gait_set.objective,
            ..problem
        };
        match SynthesisJob::start(&self.good, &doc.gait_set_cases(), problem, settings, pause_after) {
            Ok(j) => {
                self.panels.synth = Some(j);
                self.panels.synth_figures = None;
                self.panels.synth_clock = super::jobs::Stopwatch::start(self.clock.now());
                self.prefs.plot_tab = super::plots::PlotTab::Synthesis;
            }
            Err(e) => self.toast_error(format!("Cannot start synthesis: {e}")),
        }
    }

    /// True while the canvas shows the running synthesis's best so far.
    pub fn previewing(&self) -> bool {
        self.panels.preview().is_some()
    }

    /// What the canvas's preview is, as it labels it.
    pub fn preview_label(&self) -> Option<&str> {
        self.panels.preview().map(|p| p.what.as_str())
    }

    /// The synthesis's latest progress and whether it is paused.
    pub fn synthesis_progress(&self) -> Option<(crate::synthesis::Progress, bool)> {
        let j = self.panels.synth.as_ref()?;
        Some((j.progress()?, j.is_paused()))
    }

    /// True while the synthesis runs.
    pub fn synthesis_running(&self) -> bool {
        self.panels.synth.as_ref().is_some_and(|j| j.running())
    }

    /// The document with the last design that assembles (what the jobs work on).
    fn good_document(&self) -> crate::study::Document {
        crate::study::Document {
            design: self.good.clone(),
            ..self.doc().clone()
        }
    }

    /// What the spring optimisation and the predictive dynamics depend on: the last
    /// good design, the subject, the speed and the hardware (not the study's own
    /// springs, which both find, nor settings they do not read).
    fn dynamics_inputs(&self) -> DynamicsInputs {
        let d = self.doc();
        (
            self.good.clone(),
            d.subject.clone(),
            d.settings.speed_fraction,
            d.settings.hardware.clone(),
        )
    }

    /// Whether the spring optimisation's result is for other inputs than the study's now.
    pub fn springs_stale(&self) -> bool {
        self.panels
            .springs_for
            .as_ref()
            .is_some_and(|d| *d != self.dynamics_inputs())
    }

    /// True when the finished synthesis found a feasible design.
    pub fn synthesis_feasible(&self) -> bool {
        self.panels
            .synth
            .as_ref()
            .and_then(|j| j.outcome.as_ref())
            .is_some_and(|o| o.feasible)
    }

    /// True when the study's design is the finished synthesis's result.
    fn synthesis_applied(&self) -> bool {
        let Some(d) = self.panels.synth.as_ref().and_then(|j| j.result_design()) else {
            return false;
        };
        let now = &self.doc().design;
        now.linkage == d.linkage && now.values == d.values
    }

    /// Replaces the design by the synthesis result (one undo step).
    pub fn apply_synthesis(&mut self) {
        let Some(job) = &self.panels.synth else { return };
        let Some(o) = &job.outcome else { return };
        if !o.feasible {
            self.toast_error("The synthesis found no feasible design; nothing applied");
            return;
        }
        let Some(d) = job.result_design().cloned() else { return };
        self.edit(Command::ReplaceDesign(d), None);
        self.framing.request_fit();
    }

    pub(super) fn collect_job_results(&mut self) {
        if self.panels.synth_figures.is_none()
            && let Some(j) = &self.panels.synth
            && let Some(o) = j.outcome.as_ref().filter(|o| o.feasible)
        {
            let doc = crate::study::Document {
                design: j.design_of(&o.best),
                ..self.doc().clone()
            };
            self.panels.synth_figures = Some(doc.metrics());
        }
        if let Some(j) = self.panels.synth.as_mut().filter(|j| !j.announced && j.error.is_some()) {
            j.announced = true;
            let e = j.error.clone().unwrap_or_default();
            self.toast_error(format!("Synthesis failed: {e}"));
        }
        if let Some(j) = self.panels.synth.as_mut().filter(|j| !j.announced)
            && let Some(o) = &j.outcome
        {
            j.announced = true;
            let how = if j.cancelled() { "cancelled" } else { "finished" };
            let msg = if o.feasible {
                format!(
                    "Synthesis {how}: J = {:.6} after {} generations{}",
                    o.best.fitness.j,
                    o.generations,
                    if how == "cancelled" { " (the best so far)" } else { "" }
                )
            } else {
                format!("Synthesis {how} without a feasible design")
            };
            self.toast(msg);
        }
    }

    /// Starts the spring optimisation of the last good design.
    pub fn start_springs(&mut self) {
        if self.panels.springs.as_ref().is_some_and(|t| t.running()) {
            return;
        }
        let mass = match self.good_document().mass_model() {
            Ok(m) => m,
            Err(e) => return self.toast_error(format!("Spring optimisation: {e}")),
        };
        self.panels.springs = Some(start_springs(
            &self.good,
            mass,
            self.doc().settings.speed_fraction,
            self.panels.springs_clutched,
            self.panels.k_max,
        ));
        self.panels.springs_for = Some(self.dynamics_inputs());
    }

    fn springs_result(&mut self, ui: &mut egui::Ui) {
        let Some(cases) = finished(ui, self.panels.springs.as_mut()) else {
            return;
        };
        let stale = self.springs_stale();
        stale_line(
            ui,
            stale,
            "the design, subject, speed or hardware changed since: optimise again",
        );
        let mut apply = None;
        egui::Grid::new("spring cases")
            .num_columns(4)
            .striped(true)
            .show(ui, |ui| {
                ui.strong("case");
                ui.strong("energy");
                ui.strong("saving");
                ui.label("");
                ui.end_row();
                for (i, c) in cases.iter().enumerate() {
                    ui.label(&c.case);
                    ui.label(format!("{:.2} J", c.energy_j));
                    ui.label(format!("{:.1} %", c.saving_percent));
                    if c.springs.is_empty() {
                        ui.label("");
                    } else if ui
                        .add_enabled(!stale, egui::Button::new("Apply"))
                        .on_hover_text(spring_text(c))
                        .on_disabled_hover_text("Optimised for other inputs: optimise again")
                        .clicked()
                    {
                        apply = Some(i);
                    }
                    ui.end_row();
                }
            });
        if let Some(i) = apply {
            let (h, k) = self.doc().spring_settings_of(&cases[i]);
            self.edit(Command::SetSprings(h, k), None);
        }
    }

    /// Starts predictive dynamics with clutched springs at hip and knee.
    pub fn start_pd(&mut self) {
        if self.panels.pd.as_ref().is_some_and(|t| t.running()) {
            return;
        }
        let outs: Vec<String> = self.good.linkage.leg_outputs().into_iter().map(String::from).collect();
        let mass = match self.good_document().mass_model() {
            Ok(m) => m,
            Err(e) => return self.toast_error(format!("Predictive dynamics: {e}")),
        };
        let speed = self.doc().settings.speed_fraction;
        self.panels.pd = Some(start_pd(&self.good, mass, speed, outs));
        self.panels.pd_for = Some(self.dynamics_inputs());
    }

    fn pd_result(&mut self, ui: &mut egui::Ui) {
        let Some(r) = finished(ui, self.panels.pd.as_mut()) else {
            return;
        };
        let stale = self
            .panels
            .pd_for
            .as_ref()
            .is_some_and(|d| *d != self.dynamics_inputs());
        stale_line(
            ui,
            stale,
            "the design, subject, speed or hardware changed since: run again",
        );
        ui.label(format!(
            "Energy {:.2} J per cycle; timing error {:.2} % of the cycle",
            r.energy_j,
            100.0 * r.max_timing_error
        ));
        for (o, on, off, k) in &r.springs {
            ui.label(format!("{o}: k = {k:.2} N·m/rad, {}", window_text(*on, *off)));
        }
        if !r.springs.is_empty()
            && ui
                .add_enabled(!stale, egui::Button::new("Apply these springs"))
                .clicked()
        {
            let doc = self.doc().clone();
            let mut h = doc.hip_spring.clone();
            let mut kn = doc.knee_spring.clone();
            let lk = &self.good.linkage;
            for (o, on, off, k) in &r.springs {
                let s = match lk.output_role(o) {
                    Some(Role::Hip) => &mut h,
                    Some(Role::Knee) => &mut kn,
                    None => continue,
                };
                *s = SpringSetting {
                    enabled: true,
                    clutched: true,
                    t_on_percent: on * 100.0,
                    t_off_percent: off * 100.0,
                    k_nm_per_rad: *k,
                    rest_rad: 0.0,
                };
            }
            self.edit(Command::SetSprings(h, kn), None);
        }
    }

    /// Starts the design procedure over the thesis's candidate types.
    pub fn start_procedure(&mut self) {
        if self.panels.procedure.as_ref().is_some_and(|t| t.running()) {
            return;
        }
        let settings = ProcedureSettings {
            candidates: Candidates::Thesis,
            hip_budget: Duration::from_secs(3),
            candidate_budget: Duration::from_secs(5),
            ..self.doc().procedure_settings()
        };
        let set = self.doc().gait_set_cases();
        self.panels.procedure = Some(start_procedure(&set, settings.clone()));
        self.panels.procedure_for = Some((set, settings));
    }

    fn procedure_result(&mut self, ui: &mut egui::Ui) {
        let Some(r) = finished(ui, self.panels.procedure.as_mut()) else {
            return;
        };
        let now = (self.doc().gait_set_cases(), self.doc().procedure_settings());
        let stale = self
            .panels
            .procedure_for
            .as_ref()
            .is_some_and(|(set, st)| *set != now.0 || st.problem != now.1.problem || st.seed != now.1.seed);
        stale_line(ui, stale, "the gaits or the limits changed since: run again");
        let mut open = None;
        egui::Grid::new("procedure")
            .num_columns(3)
            .striped(true)
            .show(ui, |ui| {
                for (i, row) in r.table.iter().enumerate() {
                    ui.label(&row.design);
                    ui.label(row.objective_j.map_or_else(|| "—".into(), |j| format!("J {j:.4}")));
                    if ui
                        .add_enabled(
                            row.feasible,
                            egui::Button::new(if row.acceptable { "Open (acceptable)" } else { "Open" }),
                        )
                        .clicked()
                    {
                        open = Some(i);
                    }
                    ui.end_row();
                }
            });
        if let Some(i) = open {
            self.edit(Command::ReplaceDesign(r.table[i].result.clone()), None);
            self.framing.request_fit();
        }
    }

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

/// A clutched spring's window from `on` to `off` (fractions of the cycle), said so
/// that one that wraps past the cycle's end reads as such.
fn window_text(on: f64, off: f64) -> String {
    let held = 100.0 * (off - on).rem_euclid(1.0);
    if off >= on {
        format!(
            "on {:.1} %, off {:.1} % ({held:.1} % of the cycle)",
            100.0 * on,
            100.0 * off
        )
    } else {
        format!(
            "on {:.1} % through the cycle's end, off {:.1} % ({held:.1} % of the cycle)",
            100.0 * on,
            100.0 * off
        )
    }
}

fn spring_text(c: &SpringCase) -> String {
    c.springs
        .iter()
        .map(|s| {
            format!(
                "{}: k {:.2} N·m/rad{}",
                s.spring.output,
                s.spring.k_nm_per_rad,
                match (s.t_on, s.t_off) {
                    (Some(a), Some(b)) => format!(", {}", window_text(a, b)),
                    _ => String::new(),
                }
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// A design of type `t` in configuration `code` with dimensions that assemble.
fn design_of_type(t: &LinkageType, code: &str) -> Result<Design, String> {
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
fn thumbnails() -> Vec<TypeThumb> {
    leg_family()
        .into_iter()
        .filter_map(|ty| {
            let sketch = Sketch::of(&ty.linkage().ok()?)?;
            Some(TypeThumb { ty, sketch })
        })
        .collect()
}

/// The study's transmission and hole-distance limits against the design, one line
/// each whether met or not (so that nothing below moves when one stops being met).
fn limit_rows(ui: &mut egui::Ui, m: &crate::analysis::metrics::Metrics, doc: &crate::study::Document) {
    let warn = ui.visuals().warn_fg_color;
    let limits = doc.settings.problem_settings();
    let [mu_short, hole_short] = doc.short_of_limits(m);
    let line = |ui: &mut egui::Ui, set: Option<f64>, key: &str, short: Option<String>, met: String| {
        match (set, short) {
            (None, _) => one_line(ui, format!("No {key} limit (the thesis's problem)"), None),
            (Some(_), Some(s)) => one_line(ui, format!("Limit: {s}"), Some(warn)),
            (Some(_), None) => one_line(ui, met, None),
        };
    };
    line(
        ui,
        limits.min_transmission_deg,
        "transmission",
        mu_short,
        format!(
            "Transmission limit {}°: met",
            crate::text::num(limits.min_transmission_deg.unwrap_or(0.0))
        ),
    );
    line(
        ui,
        limits.min_hole_distance_mm,
        "hole",
        hole_short,
        format!(
            "Hole centres ≥ {} mm apart: met (closest {:.1} mm, {})",
            crate::text::num(limits.min_hole_distance_mm.unwrap_or(0.0)),
            m.closest_holes_mm,
            m.closest_holes
        ),
    );
}

/// Energy, torque, transmission and footprint lines of the summary, each marked where
/// the design is worse than the thesis design D112 (`reference`).
fn engineering_rows(
    ui: &mut egui::Ui,
    m: &crate::analysis::metrics::Metrics,
    reference: Option<&crate::analysis::metrics::Metrics>,
) {
    let warn = ui.visuals().warn_fg_color;
    // Plain lines, not a grid: a grid re-lays itself out (and repaints) whenever a
    // figure's width changes during a drag.
    let row = |ui: &mut egui::Ui, label: &str, text: String, worse: Option<String>| {
        match worse {
            Some(w) => one_line(ui, format!("{label}: {text} — worse than D112 ({w})"), Some(warn)),
            None => one_line(ui, format!("{label}: {text}"), None),
        };
    };
    let r = reference;
    // Worse only where it shows: not at a figure that prints as D112's own.
    let worse = |bad: bool, v: String, mine: &str| (bad && mine != v).then_some(v);
    let energy = format!("{:.3} J", m.energy_j);
    row(
        ui,
        "Motor energy per cycle",
        energy.clone(),
        r.and_then(|r| worse(m.energy_j > r.energy_j, format!("{:.3} J", r.energy_j), &energy)),
    );
    let torque = format!("{:.3} N·m", m.peak_torque_nm);
    row(
        ui,
        "Peak motor torque",
        torque.clone(),
        r.and_then(|r| {
            worse(
                m.peak_torque_nm > r.peak_torque_nm,
                format!("{:.3} N·m", r.peak_torque_nm),
                &torque,
            )
        }),
    );
    let deg = |t: Option<f64>| t.map_or("not measured (no group closes a loop)".into(), |t| format!("{t:.1}°"));
    let mu = deg(m.min_transmission_deg);
    row(
        ui,
        "Worst transmission",
        match m.min_transmission_deg {
            Some(_) => format!("{mu} ({})", m.worst_group),
            None => mu.clone(),
        },
        r.and_then(|r| {
            let (Some(t), Some(rt)) = (m.min_transmission_deg, r.min_transmission_deg) else {
                return None;
            };
            worse(t < rt, deg(Some(rt)), &mu)
        }),
    );
    let footprint = format!("{:.0} × {:.0} mm", m.footprint_mm[0], m.footprint_mm[1]);
    row(
        ui,
        "Footprint",
        footprint.clone(),
        r.and_then(|r| {
            let bad = m.footprint_mm[0] > r.footprint_mm[0] || m.footprint_mm[1] > r.footprint_mm[1];
            worse(
                bad,
                format!("{:.0} × {:.0} mm", r.footprint_mm[0], r.footprint_mm[1]),
                &footprint,
            )
        }),
    );
}

/// A summary line that never wraps, so that the widgets below stay put while it
/// changes (a warning coming and going moved them under the pointer): cut to the
/// panel's width, the whole line on hover.
fn one_line(ui: &mut egui::Ui, text: String, colour: Option<egui::Color32>) {
    let rich = egui::RichText::new(text.as_str());
    let rich = match colour {
        Some(c) => rich.color(c),
        None => rich,
    };
    ui.add(egui::Label::new(rich).truncate()).on_hover_text(text);
}

/// Why evaluation `ev` is not feasible at margin `xi_mm` (the first reason), or `None`.
fn infeasible_because(ev: &crate::analysis::evaluate::Evaluation, xi_mm: f64) -> Option<String> {
    if !ev.sweep.assembles() || ev.objective_j.is_none() {
        return Some("it does not close over the whole cycle".into());
    }
    let m = ev.sweep.min_margin_mm();
    if m < xi_mm {
        return Some(format!("singularity margin {m:.2} mm is under {xi_mm} mm"));
    }
    if let Some(f) = ev.four_bars.iter().find(|f| !f.crank_shortest_coupler_longest) {
        return Some(format!("four-bar {} is not a crank-rocker", f.name));
    }
    ev.outputs
        .iter()
        .find(|o| !o.within_limits)
        .map(|o| format!("{} leaves its joint limits", o.name))
}

//! The left design panel: its layout and the state of its sections and jobs
//! ([`PanelState`]), the gait, type, summary and parameter sections, and the helpers the
//! other sections share (`subject_view.rs`: subject, hardware, springs; `run_view.rs`:
//! the Run section and its jobs; `types_view.rs`: the type picker).

use super::ExolinkApp;
use super::jobs::{SynthesisJob, Task};
use super::preview::Preview;
use super::sketch::Sketch;
use super::types_view::thumbnails;
use crate::dynamics::SpringCase;
use crate::dynamics::predictive::PdResult;
use crate::linkage::model::Unit;
use crate::structure::{LinkageType, find_type};
use crate::study::Command;
use crate::synthesis::procedure::{ProcedureResult, ProcedureSettings};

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
    pub(super) ty: LinkageType,
    pub(super) sketch: Sketch,
}

/// Synthesis settings as the panel edits them.
#[derive(Clone, Debug)]
pub struct SynthUi {
    /// Show the best-so-far on the canvas while it runs.
    pub preview: bool,
}

/// State of the panels and the background jobs.
pub struct PanelState {
    pub(super) preview: Option<Preview>,
    /// The co-design run and its front.
    pub codesign: Option<super::codesign::CodesignState>,
    /// Synthesis settings.
    pub synth_ui: SynthUi,
    /// The synthesis job.
    pub synth: Option<SynthesisJob>,
    /// The finished synthesis's best design's figures (its own gait), before it is
    /// applied.
    pub(super) synth_figures: Option<Result<crate::analysis::metrics::Metrics, String>>,
    /// The synthesis's own time (stands still while paused).
    pub(super) synth_clock: super::jobs::Stopwatch,
    /// Spring optimisation: clutched springs.
    pub springs_clutched: bool,
    /// Spring optimisation: largest stiffness (N·m/rad).
    pub k_max: f64,
    /// Spring optimisation job.
    pub springs: Option<Task<Vec<SpringCase>>>,
    /// What the spring optimisation was run for ([`ExolinkApp::dynamics_inputs`]).
    pub(super) springs_for: Option<DynamicsInputs>,
    /// Predictive-dynamics job.
    pub pd: Option<Task<PdResult>>,
    /// What the predictive dynamics were run for.
    pub(super) pd_for: Option<DynamicsInputs>,
    /// Design-procedure job.
    pub procedure: Option<Task<ProcedureResult>>,
    /// What the procedure was run for: the gait set and its settings.
    pub(super) procedure_for: Option<(crate::gait::set::GaitSet, ProcedureSettings)>,
    /// Type picker open.
    pub show_types: bool,
    pub(super) types: Option<Task<Vec<TypeThumb>>>,
    /// The type picker's tab.
    pub picker_tab: PickerTab,
    /// The type picker's Atlas tab.
    pub atlas: super::atlas_view::AtlasBrowser,
    /// The type picker's Screen tab.
    pub screen: super::screen_view::ScreenBrowser,
    /// Gesture of the widget being dragged: (widget key, gesture id).
    pub(super) drag_gesture: Option<(u64, u64)>,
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
pub(super) fn start_row<T: Send + 'static>(ui: &mut egui::Ui, label: &str, task: Option<&Task<T>>) -> bool {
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
pub(super) fn stale_line(ui: &mut egui::Ui, stale: bool, why: &str) {
    if stale {
        ui.colored_label(ui.visuals().warn_fg_color, format!("Stale: {why}."));
    }
}

/// A finished task's result; its error is shown in red. `None` while it runs or when
/// there is none (or it failed).
pub(super) fn finished<T: Clone + Send + 'static>(ui: &mut egui::Ui, task: Option<&mut Task<T>>) -> Option<T> {
    match task?.poll()? {
        Ok(r) => Some(r.clone()),
        Err(e) => {
            ui.colored_label(ui.visuals().error_fg_color, format!("Failed: {e}"));
            None
        }
    }
}

/// One undo step per drag of a widget: the gesture id while `r` is dragged.
pub(super) fn gesture_for(app: &mut ExolinkApp, key: u64, r: &egui::Response) -> Option<u64> {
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

pub(super) fn end_drag(app: &mut ExolinkApp, r: &egui::Response) {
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
    pub(super) fn gait_section(&mut self, ui: &mut egui::Ui) {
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

    pub(super) fn type_section(&mut self, ui: &mut egui::Ui) {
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

    pub(super) fn summary_section(&mut self, ui: &mut egui::Ui) {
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

    pub(super) fn parameter_section(&mut self, ui: &mut egui::Ui) {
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

    /// The document with the last design that assembles (what the jobs work on).
    pub(super) fn good_document(&self) -> crate::study::Document {
        crate::study::Document {
            design: self.good.clone(),
            ..self.doc().clone()
        }
    }

    /// What the spring optimisation and the predictive dynamics depend on: the last
    /// good design, the subject, the speed and the hardware (not the study's own
    /// springs, which both find, nor settings they do not read).
    pub(super) fn dynamics_inputs(&self) -> DynamicsInputs {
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
}

/// The study's transmission and hole-distance limits against the design, one line
/// each whether met or not (so that nothing below moves when one stops being met).
pub(super) fn limit_rows(ui: &mut egui::Ui, m: &crate::analysis::metrics::Metrics, doc: &crate::study::Document) {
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
pub(super) fn engineering_rows(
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
pub(super) fn one_line(ui: &mut egui::Ui, text: String, colour: Option<egui::Color32>) {
    let rich = egui::RichText::new(text.as_str());
    let rich = match colour {
        Some(c) => rich.color(c),
        None => rich,
    };
    ui.add(egui::Label::new(rich).truncate()).on_hover_text(text);
}

/// Why evaluation `ev` is not feasible at margin `xi_mm` (the first reason), or `None`.
pub(super) fn infeasible_because(ev: &crate::analysis::evaluate::Evaluation, xi_mm: f64) -> Option<String> {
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

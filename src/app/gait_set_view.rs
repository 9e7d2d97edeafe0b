//! The study's gait set in the app: the other gaits (speeds, patients) the machine must
//! serve, its adjustable parameters and the set objective — each edit one undo step —
//! the design measured over the set on a background thread (each gait's J, settings,
//! energy and peak torque, marked stale once the study changes), and the plot of every
//! gait's hip and knee with its fit.

use super::ExolinkApp;
use super::jobs::Task;
use crate::analysis::evaluate::Evaluator;
use crate::linkage::model::Unit;
use crate::study::{Command, Document, GaitSetSetting, SetReport};
use crate::synthesis::{Adjustable, CurvePoint, SetObjective};
use egui_plot::{Legend, Line, Plot, PlotPoints};

/// One gait's curves at its measured settings (rad), at its reference phases.
#[derive(Clone, Debug)]
pub struct GaitCurves {
    /// The gait.
    pub name: String,
    /// Phases (0–1).
    pub phases: Vec<f64>,
    /// Hip and knee reference.
    pub reference: [Vec<f64>; 2],
    /// Hip and knee of the machine at this gait's settings.
    pub fit: [Vec<f64>; 2],
}

/// A finished measurement of a study over its set.
#[derive(Clone, Debug)]
pub struct Measured {
    /// Per-gait figures with the worst and mean.
    pub report: SetReport,
    /// Per-gait curves.
    pub curves: Vec<GaitCurves>,
}

/// The gait-set section's state.
#[derive(Default)]
pub struct GaitSetView {
    /// The measurement running or done.
    pub measure: Option<Task<Measured>>,
    /// The study the measurement is of (stale once it differs from the current one).
    measured: Option<Document>,
    /// The adjustable parameter being added: parameter index, lower, upper, step (0 =
    /// a slot).
    adding: Option<(usize, f64, f64, f64)>,
    /// The curve "adjustables against worst-case J", running or done.
    pub curve: Option<Task<Vec<CurvePoint>>>,
}

/// Measures `doc` over its gait set and follows each gait's curves.
pub fn measure(doc: &Document) -> Result<Measured, String> {
    let set = doc.gait_set_cases();
    let report = doc.measure_set(&set, &doc.gait_set.adjustable)?;
    let mut curves = Vec::with_capacity(report.gaits.len());
    for (case, g) in set.cases.iter().zip(&report.gaits) {
        let lk = &doc.design.linkage;
        let ev = Evaluator::new(&case.gait, lk).map_err(|e| e.to_string())?;
        let p = lk.prepare(&g.values).map_err(|e| format!("gait `{}`: {e}", g.name))?;
        let rows = ev.sample_outputs(&p).map_err(|e| format!("gait `{}`: {e}", g.name))?;
        let column = |k: usize| {
            rows.iter()
                .map(|r| r.get(k).copied().unwrap_or(f64::NAN))
                .collect::<Vec<_>>()
        };
        let reference = |name: &str| {
            case.gait
                .joint_index(name)
                .map_or_else(Vec::new, |j| case.gait.joints[j].values_rad.clone())
        };
        curves.push(GaitCurves {
            name: g.name.clone(),
            phases: case.gait.phases.clone(),
            reference: [reference("hip"), reference("knee")],
            fit: [column(0), column(1)],
        });
    }
    Ok(Measured { report, curves })
}

impl ExolinkApp {
    /// The finished curve of worst-case J against adjustables, if one has finished.
    pub fn gait_set_curve(&mut self) -> Option<Vec<CurvePoint>> {
        match self.panels.gait_set.curve.as_mut()?.poll() {
            Some(Ok(p)) => Some(p.clone()),
            _ => None,
        }
    }

    /// The "Gait set" section of the design panel.
    pub(super) fn gait_set_section(&mut self, ui: &mut egui::Ui) {
        let doc = self.doc().clone();
        let set = doc.gait_set.clone();
        ui.label(format!(
            "The machine serves {} gait(s): the study's and {} more",
            set.others.len() + 1,
            set.others.len()
        ));
        let mut edited: Option<GaitSetSetting> = None;
        for (i, c) in set.others.iter().enumerate() {
            ui.horizontal(|ui| {
                let cycle = c
                    .cycle_s
                    .map_or("normal cycle".to_string(), |t| format!("cycle {t:.3} s"));
                ui.label(format!("{} · weight {} · {cycle}", c.name, crate::text::num(c.weight)));
                if ui.small_button("Remove").clicked() {
                    let mut s = set.clone();
                    s.others.remove(i);
                    edited = Some(s);
                }
            });
        }
        ui.horizontal(|ui| {
            if ui
                .button("Add gaits…")
                .on_hover_text("Gait files, a long table (a subject or speed column) or an exolink-gait-set file")
                .clicked()
                && super::first_pass(ui)
            {
                self.ask_file(
                    super::FilePurpose::AddGaits,
                    super::BrowseKind::Open,
                    "",
                    super::GAIT_SET_FILTERS,
                );
            }
            if ui
                .add_enabled(!set.others.is_empty(), egui::Button::new("Clear"))
                .clicked()
            {
                let mut s = set.clone();
                s.others.clear();
                edited = Some(s);
            }
        });
        ui.horizontal(|ui| {
            ui.label("Objective");
            for (o, label) in [(SetObjective::Worst, "worst J"), (SetObjective::Mean, "mean J")] {
                if ui.selectable_label(set.objective == o, label).clicked() && set.objective != o {
                    let mut s = set.clone();
                    s.objective = o;
                    edited = Some(s);
                }
            }
        });
        self.adjustable_rows(ui, &doc, &set, &mut edited);
        if let Some(s) = edited {
            self.edit(Command::SetGaitSet(Box::new(s)), None);
        }
        self.measure_rows(ui, &doc);
        self.curve_rows(ui, &doc);
    }

    /// Adds the gaits of file `p` (gait files, long tables, set files) to the study's
    /// set, one undo step; a file that cannot be read is reported and changes nothing.
    pub fn add_gaits_from(&mut self, p: &std::path::Path) {
        match crate::io::project::load_gait_cases(p) {
            Ok(cases) => {
                let mut s = self.doc().gait_set.clone();
                s.others.extend(cases);
                self.edit(Command::SetGaitSet(Box::new(s)), None);
            }
            Err(e) => self.toast_error(format!("Cannot add gaits from {}: {e}", p.display())),
        }
    }

    /// "Adjustables curve": one synthesis per number of adjustables (the study's
    /// synthesis budget each), in the background, and its table and plot.
    fn curve_rows(&mut self, ui: &mut egui::Ui, doc: &Document) {
        let view = &mut self.panels.gait_set;
        let running = view.curve.as_ref().is_some_and(|t| t.running());
        let enabled = !running && !doc.gait_set.adjustable.is_empty();
        let button = ui
            .add_enabled(enabled, egui::Button::new("Adjustables curve"))
            .on_hover_text("Synthesise the machine with none, the first, the first two, … adjustables (each the study's synthesis budget), each from the one before: worst-case J against adjustables");
        if button.clicked() {
            let (d, settings) = (doc.clone(), doc.settings.synthesis_settings());
            view.curve = Some(Task::spawn("adjustables curve", move |cancel, status| {
                d.adjustables_curve(&settings, cancel, |p| {
                    status(format!(
                        "{} adjustable(s): worst J {:.5}",
                        p.adjustable.len(),
                        p.worst_j
                    ));
                })
                .map_err(|e| e.to_string())
            }));
        }
        let Some(task) = view.curve.as_mut() else {
            return;
        };
        let status = task.status();
        match task.poll() {
            None => {
                ui.label(format!("curve running… {status}"));
                ui.ctx().request_repaint_after(std::time::Duration::from_millis(200));
            }
            Some(Err(e)) => {
                ui.colored_label(ui.visuals().error_fg_color, e.clone());
            }
            Some(Ok(points)) => curve_view(ui, points),
        }
    }

    /// The adjustable parameters: one line each, and a line to add one.
    fn adjustable_rows(
        &mut self,
        ui: &mut egui::Ui,
        doc: &Document,
        set: &GaitSetSetting,
        edited: &mut Option<GaitSetSetting>,
    ) {
        let lk = &doc.design.linkage;
        for (i, a) in set.adjustable.iter().enumerate() {
            ui.horizontal(|ui| {
                let unit = lk.param_id(&a.name).map_or(Unit::Millimetre, |k| lk.params[k].unit);
                let show = |v: f64| {
                    if unit == Unit::Radian {
                        format!("{:.1}°", v.to_degrees())
                    } else {
                        format!("{v:.1} mm")
                    }
                };
                let holes = a
                    .step
                    .map_or("slot".to_string(), |s| format!("holes every {}", show(s)));
                ui.label(format!(
                    "Adjustable {}: {} … {} ({holes})",
                    a.name,
                    show(a.lower),
                    show(a.upper)
                ));
                if ui.small_button("Remove").clicked() {
                    let mut s = set.clone();
                    s.adjustable.remove(i);
                    *edited = Some(s);
                }
            });
        }
        let free: Vec<usize> = (0..lk.params.len())
            .filter(|&k| !lk.params[k].fixed && lk.params[k].unit == Unit::Millimetre)
            .collect();
        let Some(&first) = free.first() else {
            return;
        };
        // Holes closer than the bore and two webs would run into each other.
        let pitch = doc.settings.hardware.min_hole_distance_mm().ceil();
        let (mut k, mut lo, mut hi, mut step) = self
            .panels
            .gait_set
            .adding
            .unwrap_or_else(|| around(first, doc.design.values[first], pitch));
        ui.horizontal(|ui| {
            egui::ComboBox::new("adjustable param", "adjust")
                .selected_text(lk.params.get(k).map_or("", |p| p.name.as_str()).to_string())
                .show_ui(ui, |ui| {
                    for &f in &free {
                        if ui.selectable_label(k == f, &lk.params[f].name).clicked() && k != f {
                            (k, lo, hi, step) = around(f, doc.design.values[f], pitch);
                        }
                    }
                });
            ui.add(egui::DragValue::new(&mut lo).range(0.1..=5000.0).suffix(" mm"));
            ui.label("…");
            ui.add(egui::DragValue::new(&mut hi).range(0.1..=5000.0).suffix(" mm"));
            ui.add(
                egui::DragValue::new(&mut step)
                    .range(0.0..=500.0)
                    .prefix("step ")
                    .suffix(" mm"),
            )
            .on_hover_text("Hole pitch; 0 = a slot");
            if ui.button("Add adjustable").clicked() {
                let mut s = set.clone();
                s.adjustable.retain(|a| a.name != lk.params[k].name);
                s.adjustable.push(Adjustable {
                    name: lk.params[k].name.clone(),
                    lower: lo.min(hi),
                    upper: hi.max(lo),
                    step: (step > 0.0).then_some(step),
                });
                *edited = Some(s);
            }
        });
        self.panels.gait_set.adding = Some((k, lo, hi, step));
    }

    /// "Measure over the set", its progress and its per-gait table; the last set
    /// synthesis's per-gait settings.
    fn measure_rows(&mut self, ui: &mut egui::Ui, doc: &Document) {
        if let Some(o) = self
            .panels
            .synth
            .as_ref()
            .and_then(|j| j.outcome.as_ref())
            .filter(|o| !o.gaits.is_empty())
        {
            ui.label(format!(
                "Last synthesis: worst J {:.5} over {} gaits",
                o.best.fitness.j,
                o.gaits.len()
            ));
            egui::Grid::new("set synthesis").striped(true).show(ui, |ui| {
                for g in &o.gaits {
                    ui.label(&g.name);
                    ui.label(format!("{:.5}", g.j));
                    ui.label(settings_text(&g.settings));
                    ui.end_row();
                }
            });
        }
        let view = &mut self.panels.gait_set;
        let running = view.measure.as_ref().is_some_and(|t| t.running());
        if ui
            .add_enabled(!running, egui::Button::new("Measure over the set"))
            .clicked()
        {
            let d = doc.clone();
            view.measure = Some(Task::spawn("gait set", move |_, _| measure(&d)));
            view.measured = Some(doc.clone());
        }
        let stale = view.measured.as_ref().is_some_and(|m| m != doc);
        let Some(task) = view.measure.as_mut() else {
            return;
        };
        match task.poll() {
            None => {
                ui.label("measuring…");
                ui.ctx().request_repaint();
            }
            Some(Err(e)) => {
                ui.colored_label(ui.visuals().error_fg_color, e.clone());
            }
            Some(Ok(m)) => {
                if stale {
                    ui.colored_label(
                        ui.visuals().warn_fg_color,
                        "stale: the study changed since (measure again)",
                    );
                }
                set_table(ui, &m.report);
            }
        }
    }

    /// The Gait set plot tab: every gait's hip and knee with its fit.
    pub(super) fn gait_set_plot(&mut self, ui: &mut egui::Ui, h: f32) {
        // Borrowed, not cloned: this runs every frame the tab shows.
        let Some(Some(Ok(m))) = self.panels.gait_set.measure.as_mut().map(|t| t.poll()) else {
            ui.label("Measure the design over its gait set (Gait set, in the design panel) to plot every gait.");
            return;
        };
        ui.columns(2, |cols| {
            for (j, (col, joint)) in cols.iter_mut().zip(["hip", "knee"]).enumerate() {
                Plot::new(format!("set {joint}"))
                    .height(h)
                    .legend(Legend::default())
                    .x_axis_label("gait cycle (%)")
                    .y_axis_label(format!("{joint} (°)"))
                    .show(col, |pui| {
                        for (i, c) in m.curves.iter().enumerate() {
                            let colour =
                                egui::epaint::Hsva::new(i as f32 / m.curves.len().max(1) as f32, 0.8, 0.8, 1.0);
                            let pts = |v: &[f64]| {
                                PlotPoints::new(
                                    c.phases
                                        .iter()
                                        .zip(v)
                                        .map(|(&s, &y)| [100.0 * s, y.to_degrees()])
                                        .collect(),
                                )
                            };
                            pui.line(
                                Line::new(format!("{} machine", c.name), pts(&c.fit[j]))
                                    .color(colour)
                                    .width(1.5),
                            );
                            pui.line(
                                Line::new(format!("{} reference", c.name), pts(&c.reference[j]))
                                    .color(egui::Color32::from(colour).gamma_multiply(0.6))
                                    .style(egui_plot::LineStyle::dashed_loose()),
                            );
                        }
                    });
            }
        });
    }
}

/// The per-gait table with the worst and mean.
fn set_table(ui: &mut egui::Ui, r: &SetReport) {
    let opt = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.3}"));
    egui::Grid::new("gait set table").striped(true).show(ui, |ui| {
        for h in ["gait", "J", "feasible", "energy J", "peak N·m", "settings"] {
            ui.strong(h);
        }
        ui.end_row();
        for g in &r.gaits {
            ui.label(&g.name);
            ui.label(format!("{:.5}", g.objective_j));
            ui.label(if g.feasible { "yes" } else { "no" });
            ui.label(opt(g.energy_j));
            ui.label(opt(g.peak_torque_nm));
            ui.label(settings_text(&g.settings));
            ui.end_row();
        }
    });
    ui.label(format!(
        "J worst {:.5}, mean {:.5}, median {:.5}",
        r.worst_j, r.mean_j, r.median_j
    ));
    ui.label(format!(
        "energy worst {} J, mean {} J; peak torque worst {} N·m, mean {} N·m",
        opt(r.worst_energy_j),
        opt(r.mean_energy_j),
        opt(r.worst_peak_torque_nm),
        opt(r.mean_peak_torque_nm)
    ));
}

/// A gait's settings as `beta 3.71, l10 405` (each in its unit: mm, rad).
fn settings_text(settings: &[(String, f64)]) -> String {
    let s: Vec<String> = settings
        .iter()
        .map(|(n, v)| format!("{n} {}", crate::text::num(*v)))
        .collect();
    s.join(", ")
}

/// The curve as a table and a plot of worst and median J against adjustables.
fn curve_view(ui: &mut egui::Ui, points: &[CurvePoint]) {
    egui::Grid::new("adjustables curve").striped(true).show(ui, |ui| {
        for h in ["adjustables", "worst J", "median J", "added"] {
            ui.strong(h);
        }
        ui.end_row();
        for p in points {
            ui.label(p.adjustable.len().to_string());
            ui.label(format!("{:.5}", p.worst_j));
            ui.label(format!("{:.5}", p.median_j));
            ui.label(p.adjustable.last().map_or("–", String::as_str));
            ui.end_row();
        }
    });
    let line =
        |f: fn(&CurvePoint) -> f64| PlotPoints::new(points.iter().map(|p| [p.adjustable.len() as f64, f(p)]).collect());
    Plot::new("adjustables curve plot")
        .height(140.0)
        .legend(Legend::default())
        .x_axis_label("adjustable links")
        .y_axis_label("J (rad²)")
        .show(ui, |pui| {
            pui.line(Line::new("worst J", line(|p| p.worst_j)).width(2.0));
            pui.line(Line::new("median J", line(|p| p.median_j)));
        });
}

/// A first guess at an adjustable length `v` (mm), parameter `k`: about ±10 % of it,
/// as a row of holes `pitch` mm apart (the closest the hardware lets two holes be) with
/// one on `v` itself, so that the design as it is stays one of the settings; a slot
/// (step 0) where that range holds no hole either side of `v`.
fn around(k: usize, v: f64, pitch: f64) -> (usize, f64, f64, f64) {
    let n = if pitch > 0.0 { (0.1 * v / pitch).round() } else { 0.0 };
    if n >= 1.0 {
        (k, v - n * pitch, v + n * pitch, pitch)
    } else {
        (k, 0.9 * v, 1.1 * v, 0.0)
    }
}

//! The design panel's Run section: dimensional synthesis with its status and preview,
//! spring optimisation, predictive dynamics and the thesis's procedure — each started
//! off the UI thread, its result shown (stale once its inputs change) and applied as
//! one edit.
use super::ExolinkApp;
use super::jobs::{SynthesisJob, start_pd, start_procedure, start_springs};
use super::panels::*;
use super::subject_view::{spring_text, window_text};
use crate::linkage::leg::Role;
use crate::study::{Command, SpringSetting};
use crate::synthesis::procedure::{Candidates, ProcedureSettings};
use crate::synthesis::{Method, ProblemSettings, Settings};
use std::time::Duration;

impl ExolinkApp {
    pub(super) fn jobs_section(&mut self, ui: &mut egui::Ui) {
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
            let why = "0: a co-design stops at the time budget. Otherwise it stops after the generation that \
                       reaches this many evaluations, with no time budget: the same front on any machine.";
            let l = ui.label("Co-design evaluations").on_hover_text(why);
            let evals = egui::DragValue::new(&mut su.codesign_evaluations)
                .range(0..=crate::study::MAX_CODESIGN_EVALUATIONS)
                .speed(100.0);
            drags.push(ui.add(evals).labelled_by(l.id).on_hover_text(why));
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

    /// True when the finished synthesis found a feasible design.
    pub fn synthesis_feasible(&self) -> bool {
        self.panels
            .synth
            .as_ref()
            .and_then(|j| j.outcome.as_ref())
            .is_some_and(|o| o.feasible)
    }

    /// True when the study's design is the finished synthesis's result.
    pub(super) fn synthesis_applied(&self) -> bool {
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

    pub(super) fn springs_result(&mut self, ui: &mut egui::Ui) {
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

    pub(super) fn pd_result(&mut self, ui: &mut egui::Ui) {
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

    pub(super) fn procedure_result(&mut self, ui: &mut egui::Ui) {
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
}

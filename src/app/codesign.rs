//! Run → Co-design: the Pareto search in the background, its front as a plot (J against
//! motor energy, colour for peak torque, filters for torque and footprint, the thesis
//! design as a reference), hovering a point previews that design on the canvas,
//! clicking applies it (one undo step).

use super::ExolinkApp;
use super::preview::Preview;
use crate::analysis::metrics::Metrics;
use crate::study::Command;
use crate::synthesis::pareto::{Job, ParetoSettings, Point};
use egui_plot::{Legend, Plot, PlotPoints, Points};

/// A co-design run and what the plot shows of it.
pub struct CodesignState {
    job: Job,
    problem: crate::synthesis::Problem,
    /// The front so far.
    pub front: Vec<Point>,
    /// D112's figures for the study (the better of Table 7.2 and the material model).
    pub reference: Option<Metrics>,
    /// Largest peak torque shown (N·m).
    pub max_torque: f64,
    /// Largest extent shown (mm).
    pub max_extent: f64,
    hovered: Option<(usize, Preview)>,
    finished: bool,
    /// Where the plot drew the front last frame (screen from plot coordinates).
    transform: Option<egui_plot::PlotTransform>,
    /// The run's progress (generation, evaluations) when the front was last taken.
    taken_at: Option<(usize, u64)>,
}

impl CodesignState {
    /// True while the search runs.
    pub fn running(&self) -> bool {
        !self.finished
    }

    /// Takes the latest front; true when the run just finished.
    pub fn poll(&mut self) -> bool {
        let done = !self.finished && self.job.is_finished();
        // The front is copied when the run has moved on, not every frame.
        let at = self.job.progress().map(|p| (p.generation, p.evaluations));
        if done || at != self.taken_at {
            self.front = self.job.front();
            self.front.sort_by(|a, b| a.objectives[0].total_cmp(&b.objectives[0]));
            self.taken_at = at;
        }
        self.finished |= done;
        done
    }

    /// The hovered design, solved for the canvas.
    pub fn hover_preview(&self) -> Option<&Preview> {
        self.hovered.as_ref().map(|h| &h.1)
    }

    /// The front points the filters let through, with their index.
    fn shown(&self) -> Vec<(usize, &Point)> {
        self.front
            .iter()
            .enumerate()
            .filter(|(_, p)| p.objectives[2] <= self.max_torque && p.objectives[3] <= self.max_extent)
            .collect()
    }
}

impl ExolinkApp {
    /// Starts a co-design of the current design's type for the study's gait, subject,
    /// speed and limits, with the synthesis budget and seed, from the current design
    /// and random starts. With `dominate`, only designs at least as good as the
    /// current one on every figure (J, energy, peak torque, footprint, transmission)
    /// are kept: its figures become constraints ("improve mine").
    pub fn start_codesign(&mut self, dominate: bool) {
        let doc = self.good_study();
        let st = &doc.settings;
        // Held to this design's figures: over a gait set, measured with each gait's
        // settings fitted, which the search then also starts from.
        let (bar, fits) = if dominate {
            match doc.codesign_reference() {
                Ok((m, fits)) => (Some(m), fits),
                Err(e) => return self.toast_error(format!("Co-design: this design cannot be measured: {e}")),
            }
        } else {
            (None, Vec::new())
        };
        let request = crate::synthesis::pareto::CoDesignRequest {
            limits: st.problem_settings(),
            max_j: 0.1,
            dominate: bar,
            springs: crate::synthesis::pareto::SpringMode::None,
        };
        let co = match doc.codesign(request) {
            Ok(c) => c,
            Err(e) => return self.toast_error(format!("Co-design: {e}")),
        };
        let problem = co.problem.clone();
        // D112's figures are of one gait: no marker for a set's combined figures.
        let reference = doc
            .thesis_reference()
            .map(|r| r.same_model)
            .filter(|_| doc.gait_set.is_single());
        let settings = ParetoSettings {
            // A plain front also holds designs at least as good as D112 where found.
            reference: if dominate { None } else { reference.clone() },
            gene_starts: co.problem.genes_of_gaits(&fits).into_iter().collect(),
            ..st.pareto_settings(dominate, vec![doc.design.values.clone()])
        };
        self.panels.codesign = Some(CodesignState {
            job: Job::spawn(co, settings),
            problem,
            front: Vec::new(),
            reference,
            max_torque: 20.0,
            max_extent: 2000.0,
            hovered: None,
            finished: false,
            transform: None,
            taken_at: None,
        });
        self.prefs.plot_tab = super::plots::PlotTab::Codesign;
    }

    /// The co-design's front so far and whether it still runs.
    pub fn codesign_front(&self) -> Option<(&[Point], bool)> {
        self.panels.codesign.as_ref().map(|c| (c.front.as_slice(), c.running()))
    }

    /// Applies front design `k` (one undo step).
    pub fn apply_codesign(&mut self, k: usize) -> bool {
        let Some(p) = self.panels.codesign.as_ref().and_then(|c| c.front.get(k)) else {
            return false;
        };
        let d = &self.doc().design;
        let design = codesign_design(d, p, k);
        self.edit(Command::ReplaceDesign(design), None);
        true
    }

    /// The co-design tab: status, filters and the front.
    pub(super) fn codesign_plot(&mut self, ui: &mut egui::Ui, height: f64) {
        let Some(c) = self.panels.codesign.as_mut() else {
            ui.label("Run > Co-design searches designs over tracking, motor energy, peak torque and footprint.");
            return;
        };
        ui.horizontal(|ui| {
            let progress = c.job.progress().map(|p| (p.generation, p.evaluations));
            ui.label(front_status(c.front.len(), progress, c.running()));
            ui.add(egui::Slider::new(&mut c.max_torque, 0.5..=20.0).text("peak torque ≤ N·m"));
            ui.add(egui::Slider::new(&mut c.max_extent, 200.0..=2000.0).text("extent ≤ mm"));
            if c.running() && ui.button("Stop co-design").clicked() {
                c.job.cancel();
            }
        });
        let shown: Vec<(usize, [f64; 2], f64)> = c
            .shown()
            .iter()
            .map(|(k, p)| (*k, [p.objectives[1], p.objectives[0]], p.objectives[2]))
            .collect();
        let reference = c.reference.clone();
        // Colour for peak torque: green (low) to red (high) over the shown range.
        let (lo, hi) = shown
            .iter()
            .fold((f64::INFINITY, 0.0f64), |a, s| (a.0.min(s.2), a.1.max(s.2)));
        torque_scale(ui, lo, hi);
        // One line, always there (no widget below it moves): the hovered design's
        // figures, or what hovering does.
        let line = c
            .hovered
            .as_ref()
            .and_then(|h| c.front.get(h.0).map(|p| figures_line(h.0, p)));
        ui.label(line.unwrap_or_else(|| "Hover a point for its figures; click it to apply that design.".into()));
        // Room above the highest point for the legend, so it hides no marker.
        let ys = shown
            .iter()
            .map(|s| s.1[1])
            .chain(reference.iter().map(|r| r.objective_j));
        let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |a, y| (a.0.min(y), a.1.max(y)));
        let headroom = if y1 > y0 { y1 + 0.35 * (y1 - y0) } else { y1 * 1.35 };
        let response = Plot::new("pareto")
            .height(super::plots::plot_height(ui, height as f32))
            .legend(Legend::default().position(egui_plot::Corner::RightTop))
            .include_y(if headroom.is_finite() { headroom } else { 0.0 })
            .x_axis_label("motor energy per cycle (J)")
            .y_axis_label("J (rad²)")
            .show(ui, |pui| {
                for (_, xy, tau) in &shown {
                    let color = torque_colour(tau_share(*tau, lo, hi));
                    pui.points(
                        Points::new("front (colour: peak torque)", PlotPoints::new(vec![*xy]))
                            .radius(4.0)
                            .color(color),
                    );
                }
                if let Some(r) = &reference {
                    pui.points(
                        Points::new("thesis D112", PlotPoints::new(vec![[r.energy_j, r.objective_j]]))
                            .radius(6.0)
                            .shape(egui_plot::MarkerShape::Diamond)
                            .color(egui::Color32::from_rgb(40, 110, 190)),
                    );
                }
                (
                    pui.pointer_coordinate().map(|p| (p, pui.plot_bounds())),
                    *pui.transform(),
                )
            });
        let (at, transform) = response.inner;
        c.transform = Some(transform);
        let hovered = at.and_then(|(p, bounds)| nearest(&shown, p, &bounds));
        // The thesis design's marker, under the pointer and no nearer than any front
        // design hovered: its figures instead.
        let pointer = response.response.hover_pos();
        let screen_distance = |x: f64, y: f64| {
            let at = transform.position_from_point(&egui_plot::PlotPoint::new(x, y));
            pointer.map_or(f32::INFINITY, |p| p.distance(at))
        };
        let to_reference = reference
            .as_ref()
            .map_or(f32::INFINITY, |r| screen_distance(r.energy_j, r.objective_j));
        let to_hovered = hovered
            .and_then(|k| c.front.get(k))
            .map_or(f32::INFINITY, |p| screen_distance(p.objectives[1], p.objectives[0]));
        let on_reference = to_reference <= 8.0 && to_reference <= to_hovered;
        let hovered = hovered.filter(|_| !on_reference);
        let clicked = response.response.clicked();
        if let Some(k) = hovered
            && let Some(p) = c.front.get(k)
        {
            // At once, not after egui's hover delay: the point is what is hovered, and
            // the plot under it keeps moving the pointer's coordinates.
            egui::Popup::from_response(&response.response)
                .kind(egui::PopupKind::Tooltip)
                .at_pointer()
                .gap(12.0)
                .open(true)
                .show(|ui| point_tooltip(ui, k, p));
        }
        if on_reference && let Some(r) = &reference {
            egui::Popup::from_response(&response.response)
                .kind(egui::PopupKind::Tooltip)
                .at_pointer()
                .gap(12.0)
                .open(true)
                .show(|ui| reference_tooltip(ui, r));
        }
        self.codesign_hover(hovered);
        if clicked && let Some(k) = hovered {
            self.apply_codesign(k);
        }
    }

    /// Where the thesis design's marker was drawn last frame (points), if shown.
    pub fn codesign_reference_pos(&self) -> Option<egui::Pos2> {
        let c = self.panels.codesign.as_ref()?;
        let r = c.reference.as_ref()?;
        let t = c.transform.as_ref()?;
        Some(t.position_from_point(&egui_plot::PlotPoint::new(r.energy_j, r.objective_j)))
    }

    /// Where front design `k` was drawn on the screen last frame (points).
    pub fn codesign_point_pos(&self, k: usize) -> Option<egui::Pos2> {
        let c = self.panels.codesign.as_ref()?;
        let p = c.front.get(k)?;
        let t = c.transform.as_ref()?;
        Some(t.position_from_point(&egui_plot::PlotPoint::new(p.objectives[1], p.objectives[0])))
    }

    /// Solves the hovered design for the canvas (once per newly hovered point).
    fn codesign_hover(&mut self, hovered: Option<usize>) {
        let Some(c) = self.panels.codesign.as_mut() else { return };
        match hovered {
            None => c.hovered = None,
            Some(k) if c.hovered.as_ref().is_some_and(|h| h.0 == k) => {}
            Some(k) => {
                let p = &c.front[k];
                let design = c.problem.design(&p.values, "co-design preview");
                let what = format!(
                    "co-design front #{} (J {:.4}, {:.2} J, {:.2} N·m)",
                    k + 1,
                    p.objectives[0],
                    p.objectives[1],
                    p.objectives[2]
                );
                c.hovered = Preview::of(design).map(|mut pv| {
                    pv.what = what;
                    (k, pv)
                });
            }
        }
    }
}

/// Where peak torque `tau` lies between `lo` and `hi` (0–1; 0 when they coincide).
fn tau_share(tau: f64, lo: f64, hi: f64) -> f32 {
    if hi > lo { ((tau - lo) / (hi - lo)) as f32 } else { 0.0 }
}

/// The front's colour at share `u` of the peak-torque range: green to red.
fn torque_colour(u: f32) -> egui::Color32 {
    egui::Color32::from_rgb((60.0 + 190.0 * u) as u8, (190.0 - 130.0 * u) as u8, 70)
}

/// What the co-design tab says of its front: how many designs (in words that count
/// right) and, while it searches, how far it has got.
pub(super) fn front_status(designs: usize, progress: Option<(usize, u64)>, running: bool) -> String {
    let count = match designs {
        0 if running => "no design on the front yet".to_string(),
        0 => "no design on the front".to_string(),
        1 => "1 design on the front".to_string(),
        n => format!("{n} designs on the front"),
    };
    match (running, progress) {
        (true, Some((g, e))) => format!("{count} · searching: generation {g}, {e} evaluations"),
        (true, None) => format!("{count} · searching: starting"),
        (false, _) => count,
    }
}

/// The peak torques (N·m) the colour scale labels, `lo` to `hi`: five steps, or one
/// where the front's torques are all one value to the label's two decimals.
pub(super) fn scale_steps(lo: f64, hi: f64) -> Vec<(f32, f64)> {
    if (hi - lo).abs() < 0.005 {
        return vec![(0.0, lo)];
    }
    (0..5)
        .map(|i| {
            let u = i as f32 / 4.0;
            (u, lo + f64::from(u) * (hi - lo))
        })
        .collect()
}

/// The colour scale of the front's peak torque, `lo` to `hi` N·m ([`scale_steps`]).
fn torque_scale(ui: &mut egui::Ui, lo: f64, hi: f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return;
    }
    ui.horizontal(|ui| {
        ui.label("colour: peak torque");
        for (u, tau) in scale_steps(lo, hi) {
            let (swatch, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
            ui.painter().rect_filled(swatch, 2.0, torque_colour(u));
            ui.label(format!("{tau:.2}"));
        }
        ui.label("N·m");
    });
}

/// Front design `k`'s figures on one line.
fn figures_line(k: usize, p: &Point) -> String {
    let [j, e, t, x] = p.objectives;
    format!(
        "Front design #{}: J {j:.5} rad², {e:.3} J per cycle, peak torque {t:.3} N·m, extent {x:.0} mm, transmission ≥ {:.1}°",
        k + 1,
        p.min_transmission_deg
    )
}

/// The thesis design's figures, measured as the front's designs are (this study's
/// subject, speed, mass model and hardware), under the pointer.
fn reference_tooltip(ui: &mut egui::Ui, r: &Metrics) {
    ui.strong("thesis D112 (measured in this study)");
    ui.label(format!("J {:.5} rad²", r.objective_j));
    ui.label(format!("motor energy {:.3} J per cycle", r.energy_j));
    ui.label(format!("peak torque {:.3} N·m", r.peak_torque_nm));
    ui.label(format!("extent {:.0} mm", r.extent_mm));
}

/// The figures of front design `k` (`p`), under the pointer.
fn point_tooltip(ui: &mut egui::Ui, k: usize, p: &Point) {
    ui.strong(format!("front design #{}", k + 1));
    let [j, e, t, x] = p.objectives;
    ui.label(format!("J {j:.5} rad²"));
    ui.label(format!("motor energy {e:.3} J per cycle"));
    ui.label(format!("peak torque {t:.3} N·m"));
    ui.label(format!(
        "extent {x:.1} mm; footprint {:.0} × {:.0} mm",
        p.footprint_mm[0], p.footprint_mm[1]
    ));
    ui.label(format!("worst transmission angle {:.1}°", p.min_transmission_deg));
    ui.weak("click to apply it to the study");
}

/// The shown point nearest to the pointer, within 3 % of the plot's size.
fn nearest(shown: &[(usize, [f64; 2], f64)], p: egui_plot::PlotPoint, b: &egui_plot::PlotBounds) -> Option<usize> {
    let (w, h) = (b.width().max(1e-12), b.height().max(1e-12));
    shown
        .iter()
        .map(|(k, xy, _)| (*k, ((xy[0] - p.x) / w).hypot((xy[1] - p.y) / h)))
        .filter(|(_, d)| *d < 0.03)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

/// Front design `k` of a co-design of `from` as a design named for what it is: the
/// type's code, its place on the front and its figures.
fn codesign_design(from: &crate::Design, p: &Point, k: usize) -> crate::Design {
    let [j, energy, torque, _] = p.objectives;
    let code = from.code();
    crate::Design {
        name: format!("{code} co-design #{} (J {j:.4}, {energy:.2} J, {torque:.2} N·m)", k + 1),
        description: format!(
            "Co-designed by exolink from {}: J {j:.4} rad², motor energy {energy:.2} J per cycle, peak torque {torque:.2} N·m, footprint {:.0} × {:.0} mm, worst transmission {:.1}°.",
            from.name, p.footprint_mm[0], p.footprint_mm[1], p.min_transmission_deg
        ),
        values: p.values.clone(),
        ..from.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::{front_status, scale_steps};

    #[test]
    fn the_front_is_counted_in_right_english_with_its_progress_while_it_searches() {
        assert_eq!(front_status(1, None, false), "1 design on the front");
        assert_eq!(front_status(3, None, false), "3 designs on the front");
        assert_eq!(
            front_status(0, None, true),
            "no design on the front yet · searching: starting"
        );
        assert_eq!(
            front_status(1, Some((12, 4820)), true),
            "1 design on the front · searching: generation 12, 4820 evaluations"
        );
    }

    #[test]
    fn one_torque_is_one_step_of_the_scale_not_five_equal_labels() {
        assert_eq!(scale_steps(4.2, 4.2), vec![(0.0, 4.2)]);
        let five = scale_steps(2.0, 4.0);
        assert_eq!(five.len(), 5);
        assert_eq!((five[0].1, five[4].1), (2.0, 4.0));
        let labels: Vec<String> = five.iter().map(|(_, t)| format!("{t:.2}")).collect();
        let mut distinct = labels.clone();
        distinct.dedup();
        assert_eq!(distinct, labels, "five different labels");
    }
}

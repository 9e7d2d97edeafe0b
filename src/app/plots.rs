//! The plots under the canvas (egui_plot): joint angles against the reference gait,
//! dyad margins and transmission angles, motor torque and power, energy per spring case
//! and synthesis convergence. Every plot over the cycle has a cursor at the animation's
//! phase.

use super::ExolinkApp;
use super::analysis::Analysis;
use egui_plot::{Bar, BarChart, Legend, Line, Plot, PlotPoints, Points, VLine};

/// Which plot is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum PlotTab {
    /// Hip and knee against the reference.
    Angles,
    /// Singularity margins and transmission angles.
    Margins,
    /// Motor torque and power.
    Motor,
    /// Energy per spring case.
    Energy,
    /// Best J per generation.
    Synthesis,
    /// The co-design's Pareto front.
    Codesign,
    /// Every gait of the study's set with its fit.
    GaitSet,
}

const TABS: [(PlotTab, &str); 7] = [
    (PlotTab::Angles, "Joint angles"),
    (PlotTab::Margins, "Dyad margins"),
    (PlotTab::Motor, "Motor torque & power"),
    (PlotTab::Energy, "Energy"),
    (PlotTab::Synthesis, "Synthesis"),
    (PlotTab::Codesign, "Co-design"),
    (PlotTab::GaitSet, "Every gait"),
];

fn series(xs: &[f64], ys: &[f64], scale: f64) -> PlotPoints<'static> {
    PlotPoints::new(xs.iter().zip(ys).map(|(&x, &y)| [x * 100.0, y * scale]).collect())
}

impl ExolinkApp {
    pub(super) fn plots_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            for (tab, label) in TABS {
                ui.selectable_value(&mut self.prefs.plot_tab, tab, label);
            }
        });
        let Some(a) = self.analysis.clone() else {
            ui.label("No analysis.");
            return;
        };
        let h = (ui.available_height() - 8.0).max(80.0);
        let cursor = self.anim.phase * 100.0;
        match self.prefs.plot_tab {
            PlotTab::Angles => angles_plot(ui, &a, h, cursor),
            PlotTab::Margins => margins_plot(ui, &a, h, cursor),
            PlotTab::Motor => motor_plot(ui, &a, h, cursor),
            PlotTab::Energy => self.energy_plot(ui, &a, h),
            PlotTab::Codesign => self.codesign_plot(ui, f64::from(h)),
            PlotTab::Synthesis => self.synthesis_plot(ui, h),
            PlotTab::GaitSet => self.gait_set_plot(ui, h),
        }
    }

    /// Motor energy per cycle for each spring case: this design's springs, and the
    /// optimised thesis cases once computed.
    fn energy_plot(&mut self, ui: &mut egui::Ui, a: &Analysis, h: f32) {
        let mut bars = Vec::new();
        let mut labels: Vec<([f64; 2], String)> = Vec::new();
        let mut springs_off = false;
        if let Ok(d) = &a.drive {
            let e0 = d.energy_cases_j.first().map_or(0.0, |c| c.1);
            // With every spring off the four cases are one number: one bar.
            springs_off = d.energy_cases_j.iter().all(|c| (c.1 - e0).abs() <= 1e-9 * e0.max(1.0));
            for (i, (name, e)) in d
                .energy_cases_j
                .iter()
                .enumerate()
                .take(if springs_off { 1 } else { 4 })
            {
                bars.push(
                    Bar::new(i as f64, *e)
                        .name(format!("{name} (these springs)"))
                        .width(0.35),
                );
                labels.push(([i as f64, *e], format!("{e:.2} J")));
            }
        }
        let mut opt = Vec::new();
        let stale = self.springs_stale();
        if let Some(Some(Ok(cases))) = self.panels.springs.as_mut().map(|t| t.poll().cloned()) {
            for (i, c) in cases.iter().enumerate() {
                opt.push(
                    Bar::new(i as f64 + 0.4, c.energy_j)
                        .name(format!(
                            "{} (optimised{})",
                            c.case,
                            if stale { " for other inputs: stale" } else { "" }
                        ))
                        .width(0.35),
                );
                labels.push(([i as f64 + 0.4, c.energy_j], format!("{:.2} J", c.energy_j)));
            }
        }
        if springs_off {
            ui.label("This design's springs are off: every case is the same energy. Optimise springs (Run menu) to compare the cases.");
        } else if let Ok(d) = &a.drive {
            // The numbers as text too (readable and selectable), beside the bars.
            let line: Vec<String> = d.energy_cases_j.iter().map(|(n, e)| format!("{n} {e:.2} J")).collect();
            ui.label(format!(
                "Motor energy per cycle with these springs: {}",
                line.join(" · ")
            ));
        }
        Plot::new("energy")
            .height(plot_height(ui, h))
            .legend(Legend::default())
            .y_axis_label("motor energy per cycle (J)")
            .x_axis_formatter(|m, _| {
                ["none", "hip", "knee", "both"]
                    .get(m.value.round() as usize)
                    .filter(|_| (m.value - m.value.round()).abs() < 1e-9)
                    .map_or(String::new(), |s| s.to_string())
            })
            .include_y(0.0)
            // Always the four cases' slots, however many bars there are.
            .include_x(-0.5)
            .include_x(3.9)
            .show(ui, |pui| {
                pui.bar_chart(BarChart::new("these springs", bars));
                if !opt.is_empty() {
                    pui.bar_chart(BarChart::new("optimised (thesis cases)", opt));
                }
                // Each bar's value above it.
                for (at, text) in labels {
                    pui.text(
                        // No name: values are not legend entries.
                        egui_plot::Text::new("", egui_plot::PlotPoint::new(at[0], at[1]), text)
                            .anchor(egui::Align2::CENTER_BOTTOM),
                    );
                }
            });
    }

    /// Best feasible J per generation of the synthesis (log scale), under its status.
    fn synthesis_plot(&mut self, ui: &mut egui::Ui, h: f32) {
        let hist = self.panels.synth.as_ref().map(|j| j.history()).unwrap_or_default();
        // J spans decades: plot log10 J, labelled in J.
        let pts: Vec<[f64; 2]> = hist
            .iter()
            .enumerate()
            .filter_map(|(g, j)| j.filter(|j| *j > 0.0).map(|j| [g as f64 + 1.0, j.log10()]))
            .collect();
        if pts.is_empty() && self.panels.synth.is_none() {
            ui.label("Run a synthesis (Run > Dimensional synthesis) to see its convergence here.");
        }
        self.synthesis_status(ui);
        // Before any point: a hundred generations and J from 0.001 to 1, not egui's
        // unit box about nothing.
        let (x1, (y0, y1)) = if pts.is_empty() {
            (100.0, (-3.0, 0.0))
        } else {
            (1.0, (pts[0][1], pts[0][1]))
        };
        Plot::new("convergence")
            .height(plot_height(ui, h))
            .include_x(0.0)
            .include_x(x1)
            .include_y(y0)
            .include_y(y1)
            .x_axis_label("generation")
            // Short enough to fit beside a low plot (a long rotated label ran
            // over the status lines above it).
            .y_axis_label("best J (log)")
            .y_axis_formatter(|m, _| {
                let decade = m.value.round();
                if (m.value - decade).abs() < 1e-6 {
                    format!("{}", 10f64.powf(decade))
                } else {
                    String::new()
                }
            })
            .show(ui, |pui| {
                pui.line(Line::new("best J", PlotPoints::new(pts)).width(2.0));
            });
    }
}

/// The height (points) for a plot below what its tab drew above it: what is left of
/// the panel, at most the tab's `h`. Never more than is left, or the panel would grow
/// to fit it, the plot with it, every frame.
pub(super) fn plot_height(ui: &egui::Ui, h: f32) -> f32 {
    (ui.available_height() - 8.0).min(h).max(20.0)
}

/// The plot cursor at the animation's phase (% of the cycle).
fn cursor_line(cursor: f64) -> VLine {
    VLine::new("now", cursor).color(egui::Color32::from_rgb(120, 120, 120))
}

/// Hip and knee of the exoskeleton against the reference (with its ± SD band, error
/// and sample points).
fn angles_plot(ui: &mut egui::Ui, a: &Analysis, h: f32, cursor: f64) {
    let colors = [
        egui::Color32::from_rgb(214, 120, 40),
        egui::Color32::from_rgb(40, 110, 190),
    ];
    Plot::new("angles")
        .height(h)
        .legend(Legend::default())
        .x_axis_label("gait cycle (%)")
        .y_axis_label("angle (°)")
        .show(ui, |pui| {
            for (o, c) in a.outputs.iter().zip(colors.iter().cycle()) {
                pui.line(
                    Line::new(
                        format!("{} exoskeleton", o.name),
                        series(&a.phases, &o.exo_rad, 57.29578),
                    )
                    .color(*c)
                    .width(2.0),
                );
                if let (Some(r), Some(sd)) = (&o.reference_rad, &o.reference_sd_rad) {
                    // The patient's mean ± SD as a band, one convex quad per
                    // step (egui fills convex polygons only).
                    let name = format!("{} reference ± SD", o.name);
                    let at = |k: usize| (a.phases[k] * 100.0, r[k].to_degrees(), sd[k].to_degrees());
                    for k in 1..a.phases.len() {
                        let ((x0, m0, d0), (x1, m1, d1)) = (at(k - 1), at(k));
                        let quad = vec![[x0, m0 - d0], [x1, m1 - d1], [x1, m1 + d1], [x0, m0 + d0]];
                        pui.polygon(
                            egui_plot::Polygon::new(name.clone(), PlotPoints::new(quad))
                                .fill_color(c.gamma_multiply(0.15))
                                .stroke(egui::Stroke::NONE),
                        );
                    }
                }
                if let Some(r) = &o.reference_rad {
                    pui.line(
                        Line::new(format!("{} reference", o.name), series(&a.phases, r, 57.29578))
                            .color(c.gamma_multiply(0.6))
                            .style(egui_plot::LineStyle::dashed_loose()),
                    );
                    let err: Vec<f64> = r.iter().zip(&o.exo_rad).map(|(r, e)| r - e).collect();
                    pui.line(
                        Line::new(format!("{} error", o.name), series(&a.phases, &err, 57.29578))
                            .color(c.gamma_multiply(0.4))
                            .width(1.0),
                    );
                }
                let pts: Vec<[f64; 2]> = o
                    .reference_points
                    .iter()
                    .map(|p| [p[0] * 100.0, p[1].to_degrees()])
                    .collect();
                pui.points(
                    Points::new(format!("{} reference", o.name), PlotPoints::new(pts))
                        .radius(3.0)
                        .color(*c),
                );
            }
            pui.vline(cursor_line(cursor));
        });
}

/// Every dyad's singularity margin and transmission angle over the cycle.
fn margins_plot(ui: &mut egui::Ui, a: &Analysis, h: f32, cursor: f64) {
    ui.columns(2, |cols| {
        Plot::new("margins")
            .height(h - 10.0)
            .legend(Legend::default())
            .x_axis_label("gait cycle (%)")
            .y_axis_label("singularity margin (mm)")
            .include_y(0.0)
            .show(&mut cols[0], |pui| {
                for d in &a.dyads {
                    pui.line(Line::new(d.name.clone(), series(&a.phases, &d.margin_mm, 1.0)));
                }
                pui.hline(egui_plot::HLine::new("ξ = 5 mm", 5.0).color(egui::Color32::RED));
                pui.vline(cursor_line(cursor));
            });
        Plot::new("transmission")
            .height(h - 10.0)
            .legend(Legend::default())
            .x_axis_label("gait cycle (%)")
            .y_axis_label("transmission angle (°)")
            .include_y(0.0)
            .include_y(180.0)
            .show(&mut cols[1], |pui| {
                for d in &a.dyads {
                    pui.line(Line::new(
                        d.name.clone(),
                        series(&a.phases, &d.transmission_rad, 57.29578),
                    ));
                }
                pui.vline(cursor_line(cursor));
            });
    });
}

/// Motor torque and power over the cycle, with and without the springs.
fn motor_plot(ui: &mut egui::Ui, a: &Analysis, h: f32, cursor: f64) {
    match &a.drive {
        Err(e) => {
            ui.label(format!("Dynamics unavailable: {e}"));
        }
        Ok(d) => {
            ui.columns(2, |cols| {
                Plot::new("torque")
                    .height(h - 10.0)
                    .legend(Legend::default())
                    .x_axis_label("gait cycle (%)")
                    .y_axis_label("motor torque (N·m)")
                    .show(&mut cols[0], |pui| {
                        pui.line(Line::new("no springs", series(&d.phases, &d.torque_nm, 1.0)).width(2.0));
                        pui.line(Line::new("with springs", series(&d.phases, &d.torque_springs_nm, 1.0)).width(2.0));
                        pui.vline(cursor_line(cursor));
                    });
                Plot::new("power")
                    .height(h - 10.0)
                    .legend(Legend::default())
                    .x_axis_label("gait cycle (%)")
                    .y_axis_label("motor power (W)")
                    .show(&mut cols[1], |pui| {
                        pui.line(Line::new("no springs", series(&d.phases, &d.power_w, 1.0)));
                        pui.line(Line::new("with springs", series(&d.phases, &d.power_springs_w, 1.0)));
                        pui.vline(cursor_line(cursor));
                    });
            });
        }
    }
}

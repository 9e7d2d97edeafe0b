//! The design panel's subject, hardware and springs sections: who wears the machine,
//! what it is built from, and the springs at hip and knee.
use super::ExolinkApp;
use super::panels::*;
use crate::dynamics::SpringCase;
use crate::linkage::model::Unit;
use crate::study::{Command, SpringJoint};

impl ExolinkApp {
    pub(super) fn subject_section(&mut self, ui: &mut egui::Ui) {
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
    pub(super) fn hardware_section(&mut self, ui: &mut egui::Ui) {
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

    pub(super) fn spring_section(&mut self, ui: &mut egui::Ui) {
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
}

/// A clutched spring's window from `on` to `off` (fractions of the cycle), said so
/// that one that wraps past the cycle's end reads as such.
pub(super) fn window_text(on: f64, off: f64) -> String {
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

pub(super) fn spring_text(c: &SpringCase) -> String {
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

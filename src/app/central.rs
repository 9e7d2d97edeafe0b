//! The canvas in the central panel: the scene drawn through the renderer, hovering and
//! dragging joints (one edit gesture per drag), and the palette that follows the theme.

use super::*;

impl ExolinkApp {
    pub(super) fn central(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        let size = [rect.width(), rect.height()];
        let preview = self.panels.preview().cloned();
        let phase = self.anim.phase;
        let design_for_pose = preview.as_ref().map_or(&self.good, |p| &p.design);
        let pose = design_for_pose.prepare().pose_at_phase(phase).ok();
        let joint_names = design_for_pose.linkage.joints.clone();
        let fallback = self.analysis.as_ref().and_then(|a| a.traces.bounds());
        let mut view = self.framing.frame(design_for_pose, preview.is_some(), size, fallback);
        // Zoom about the pointer, pan with the secondary or middle button or on empty space.
        if response.hovered() {
            let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            if let Some(at) = response.hover_pos() {
                let factor = f64::from(zoom) * (f64::from(scroll) / 200.0).exp();
                if (factor - 1.0).abs() > 1e-6 {
                    view.zoom_at(factor, [at.x - rect.min.x, at.y - rect.min.y], size);
                    self.framing.moved = true;
                }
            }
        }
        let pointer = response.hover_pos().or(response.interact_pointer_pos());

        self.hover = match (&pose, pointer, preview.is_none()) {
            (Some(p), Some(at), true) if self.drag.is_none() => canvas::joint_at(p, &view, rect, at, 9.0),
            _ => None,
        };
        // The joint under the button where it went down: a fast drag is recognised
        // only once the pointer has left it.
        let pressed_on = ui.input(|i| i.pointer.press_origin());
        let picked = match (&pose, pressed_on, preview.is_none()) {
            (Some(p), Some(at), true) => canvas::joint_at(p, &view, rect, at, 9.0),
            _ => None,
        };
        if response.drag_started_by(egui::PointerButton::Primary)
            && let (Some(j), Some(p)) = (picked, &pose)
        {
            let gesture = self.new_gesture();
            self.drag = Some(JointDrag {
                joint: j,
                gesture,
                pose: p.clone(),
                design: self.good.clone(),
                phase,
                warned: false,
            });
            self.anim.playing = false;
        }
        if response.dragged() {
            match self.drag.clone() {
                Some(drag) => {
                    if let Some(at) = response.interact_pointer_pos() {
                        self.drag_joint(&drag, canvas::world_at(&view, rect, at));
                    }
                }
                None => {
                    let d = response.drag_delta();
                    self.framing.moved |= d != egui::Vec2::ZERO;
                    view.center = Vec2::new(
                        view.center.x - f64::from(d.x) / view.scale,
                        view.center.y + f64::from(d.y) / view.scale,
                    );
                }
            }
        }
        if response.drag_stopped() {
            self.drag = None;
            self.end_gesture();
        }
        if response.double_clicked() {
            self.framing.request_fit();
        }
        self.framing.view = Some(view);
        self.last_canvas = Some((rect, view));
        let scene = Arc::new(match &pose {
            Some(p) => self.scene_at(p, preview.as_ref()),
            None => Scene::default(),
        });
        let painter = ui.painter_at(rect);
        if self.render_state.is_some() {
            canvas::paint_scene(&painter, rect, scene, view);
        } else {
            painter.rect_filled(rect, 0.0, ui.visuals().extreme_bg_color);
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no wgpu device: the canvas needs the wgpu renderer",
                egui::FontId::proportional(14.0),
                ui.visuals().error_fg_color,
            );
        }
        // Labels over the GPU drawing: hovered joint, preview, failure.
        if let (Some(h), Some(p)) = (self.hover.or(self.drag.as_ref().map(|d| d.joint)), &pose) {
            let s = view.to_screen(p[h], size);
            let at = egui::pos2(rect.min.x + s[0] + 10.0, rect.min.y + s[1] - 10.0);
            let text = format!("{}  ({:.1}, {:.1}) mm", joint_names[h], p[h].x, p[h].y);
            painter.text(
                at,
                egui::Align2::LEFT_BOTTOM,
                text,
                egui::FontId::proportional(13.0),
                ui.visuals().strong_text_color(),
            );
        }
        if let Some(p) = &preview {
            painter.text(
                rect.left_top() + egui::vec2(10.0, 10.0),
                egui::Align2::LEFT_TOP,
                format!("preview: {}", p.what),
                egui::FontId::proportional(14.0),
                ui.visuals().warn_fg_color,
            );
        }
        if self.invalid.is_some() {
            painter.text(
                rect.left_top() + egui::vec2(10.0, 30.0),
                egui::Align2::LEFT_TOP,
                "The edit does not assemble (see the design panel); showing the last design that does.",
                egui::FontId::proportional(14.0),
                ui.visuals().error_fg_color,
            );
        }
    }

    /// Moves joint `drag.joint` to `to` (mm) and refits the parameters to the new pose
    /// (one undo step for the whole drag).
    pub(super) fn drag_joint(&mut self, drag: &JointDrag, to: Vec2) {
        let mut pose = drag.pose.clone();
        pose[drag.joint] = to;
        let lk = &drag.design.linkage;
        match lk.fit_pose(&pose, &drag.design.values) {
            Ok((linkage, mut values)) => {
                // fit_pose reads β as the crank angle of the pose; the pose is at phase
                // `drag.phase`, where the crank is at β − 2π·phase.
                let (.., beta) = linkage.crank();
                values[beta] += std::f64::consts::TAU * drag.phase;
                let spec = &linkage.params[beta];
                while values[beta] > spec.upper && values[beta] - std::f64::consts::TAU >= spec.lower {
                    values[beta] -= std::f64::consts::TAU;
                }
                while values[beta] < spec.lower && values[beta] + std::f64::consts::TAU <= spec.upper {
                    values[beta] += std::f64::consts::TAU;
                }
                let cmd = if linkage == *lk {
                    Command::SetValues(values)
                } else {
                    let mut d = drag.design.clone();
                    d.linkage = linkage;
                    d.values = values;
                    Command::ReplaceDesign(d)
                };
                self.edit(cmd, Some(drag.gesture));
            }
            Err(e) => {
                if !drag.warned {
                    self.toast_error(format!("Cannot move {}: {e}", lk.joints[drag.joint]));
                    if let Some(d) = self.drag.as_mut() {
                        d.warned = true;
                    }
                }
            }
        }
    }

    /// The scene of the last good design in `pose` — or of the synthesis's best so far
    /// when `preview` is given (its pose, then).
    pub(super) fn scene_at(&self, pose: &[Vec2], preview: Option<&preview::Preview>) -> Scene {
        let (design, traces) = match preview {
            Some(p) => (&p.design, Some(&p.traces)),
            None => (&self.good, self.analysis.as_ref().map(|a| &a.traces)),
        };
        let coms = match (&self.analysis, preview, self.prefs.coms) {
            (Some(a), None, true) => a.mass.as_ref().map(|m| coms(m, pose)).unwrap_or_default(),
            _ => Vec::new(),
        };
        let opt = SceneOptions {
            palette: self.palette(),
            traces: self.prefs.traces,
            leg: self.prefs.leg,
            coms,
            highlight: self.drag.as_ref().map(|d| d.joint).or(self.hover),
        };
        Scene::linkage(design, pose, traces, &opt)
    }

    pub(super) fn palette(&self) -> Palette {
        if self.dark_visuals {
            Palette::DARK
        } else {
            Palette::LIGHT
        }
    }
}

/// Centres of mass (mm) of the mass elements at `pose`.
fn coms(mass: &crate::dynamics::MassModel, pose: &[Vec2]) -> Vec<Vec2> {
    mass.elements
        .iter()
        .filter_map(|e| {
            let (a, b) = (*pose.get(e.com.from)?, *pose.get(e.com.toward)?);
            let d = b - a;
            let n = d.norm();
            if !(n > 0.0) {
                return None;
            }
            let (c, s) = (e.com.gamma_rad.cos(), e.com.gamma_rad.sin());
            Some(a + (1000.0 * e.com.r_m / n) * d.rotate_cs(c, s))
        })
        .collect()
}

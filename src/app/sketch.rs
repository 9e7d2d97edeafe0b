//! Thumbnails of linkages: a pose with schematic dimensions and the egui drawing of it
//! (the type picker's cards and the atlas's tooltips).

use crate::Vec2;
use crate::structure::find_schematic_values;

/// What a thumbnail draws: a pose and which joints are on each link and the ground.
#[derive(Clone, Debug)]
pub struct Sketch {
    /// Joint positions for the drawing (mm).
    pub pose: Vec<Vec2>,
    /// Link joint lists.
    pub links: Vec<Vec<usize>>,
    /// Ground joints.
    pub ground: Vec<usize>,
}

impl Sketch {
    /// A linkage drawn with schematic dimensions (joints spread out) at phase 0; `None`
    /// when none are found.
    pub fn of(lk: &crate::Linkage) -> Option<Sketch> {
        Self::posed(lk, &find_schematic_values(lk, 1)?)
    }

    /// A linkage drawn with its own dimensions `values` at phase 0; `None` when it does
    /// not assemble there.
    pub fn posed(lk: &crate::Linkage, values: &[f64]) -> Option<Sketch> {
        let pose = lk.prepare(values).ok()?.pose_at_phase(0.0).ok()?;
        Some(Sketch {
            links: lk.links.iter().map(|l| l.joints.clone()).collect(),
            ground: lk.ground_joints.clone(),
            pose,
        })
    }
}

/// Draws a sketch into `rect` (highlighted when hovered).
pub fn draw_thumb(ui: &egui::Ui, rect: egui::Rect, t: &Sketch, hovered: bool) {
    let painter = ui.painter_at(rect);
    let v = ui.visuals();
    painter.rect_filled(
        rect,
        4.0,
        if hovered {
            v.widgets.hovered.bg_fill
        } else {
            v.extreme_bg_color
        },
    );
    let Some((lo, hi)) = crate::render::scene::bounds(t.pose.iter().copied()) else {
        return;
    };
    let view = crate::render::View::fit(lo, hi, [rect.width(), rect.height()], 8.0);
    let to = |p: Vec2| {
        let s = view.to_screen(p, [rect.width(), rect.height()]);
        egui::pos2(rect.min.x + s[0], rect.min.y + s[1])
    };
    let stroke = egui::Stroke::new(2.0, v.text_color());
    for l in &t.links {
        if l.len() >= 3 {
            let world: Vec<Vec2> = l.iter().map(|&j| t.pose[j]).collect();
            let plate = crate::linkage::geometry::plate(&world).unwrap_or_default();
            let pts = plate_outline(plate.into_iter().map(to));
            if pts.len() < 3 {
                // A sliver: its bars draw it. (egui's anti-aliased fill of a polygon with
                // coincident or collinear corners extrudes spikes to the thumbnail's edge.)
            } else {
                painter.add(egui::Shape::convex_polygon(
                    pts,
                    v.selection.bg_fill.gamma_multiply(0.5),
                    egui::Stroke::NONE,
                ));
            }
        }
        for (i, &a) in l.iter().enumerate() {
            for &b in &l[i + 1..] {
                painter.line_segment([to(t.pose[a]), to(t.pose[b])], stroke);
            }
        }
    }
    for &g in &t.ground {
        let c = to(t.pose[g]);
        painter.add(egui::Shape::convex_polygon(
            vec![c, c + egui::vec2(-5.0, 8.0), c + egui::vec2(5.0, 8.0)],
            v.text_color(),
            egui::Stroke::NONE,
        ));
    }
    for &p in &t.pose {
        painter.circle(to(p), 2.5, v.extreme_bg_color, egui::Stroke::new(1.2, v.text_color()));
    }
}

/// A plate's screen outline fit for egui's convex fill: corners closer than a pixel
/// merged, and nothing (an empty list) when what is left has no area to speak of.
pub fn plate_outline(pts: impl Iterator<Item = egui::Pos2>) -> Vec<egui::Pos2> {
    let mut out: Vec<egui::Pos2> = Vec::new();
    for p in pts {
        if out.last().is_none_or(|q| q.distance(p) >= 1.0) {
            out.push(p);
        }
    }
    while out.len() > 1 && out[0].distance(out[out.len() - 1]) < 1.0 {
        out.pop();
    }
    let area2: f32 = (0..out.len())
        .map(|i| {
            let (a, b) = (out[i], out[(i + 1) % out.len()]);
            a.x * b.y - b.x * a.y
        })
        .sum();
    let perimeter: f32 = (0..out.len()).map(|i| out[i].distance(out[(i + 1) % out.len()])).sum();
    // Thinner than about a pixel on average: a line, not a plate.
    if out.len() < 3 || area2.abs() < perimeter {
        return Vec::new();
    }
    out
}

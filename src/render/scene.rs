//! What the linkage renderer draws, as plain data: a list of [`Shape`]s in world
//! millimetres built from a design at one gait phase, and the [`View`] that maps them to
//! pixels. Neither names wgpu nor egui, so scenes can be built and checked anywhere.

use crate::geom::Vec2;
use crate::linkage::design::Design;
use crate::linkage::geometry;
use crate::linkage::kinematics::KinematicsError;
use crate::linkage::model::{Direction, Linkage};

/// An RGBA colour, components 0–1 in sRGB ("gamma") space, not premultiplied.
pub type Rgba = [f32; 4];

/// One drawable primitive, laid out as the shader's instance attributes.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Shape {
    /// First point (mm).
    pub p0: [f32; 2],
    /// Second point (mm).
    pub p1: [f32; 2],
    /// Third corner of a triangle (mm); unused by capsules.
    pub p2: [f32; 2],
    /// Outer radius (mm, or px with [`Shape::PIXEL`]) and stroke width (px).
    pub size: [f32; 2],
    /// Fill colour.
    pub fill: Rgba,
    /// Stroke colour (the outermost `size[1]` pixels).
    pub stroke: Rgba,
    /// [`Shape::TRIANGLE`], [`Shape::PIXEL`].
    pub flags: u32,
}

impl Shape {
    /// The shape is the triangle p0 p1 p2 (rounded by the radius), not a capsule.
    pub const TRIANGLE: u32 = 1;
    /// The radius is in screen pixels, so the shape keeps its size when zooming.
    pub const PIXEL: u32 = 2;

    /// A capsule (a segment with round ends) of radius `r_mm`; a circle when a = b.
    pub fn capsule(a: Vec2, b: Vec2, r_mm: f64, fill: Rgba, stroke: Rgba, stroke_px: f32) -> Shape {
        Shape {
            p0: pt(a),
            p1: pt(b),
            p2: pt(b),
            size: [r_mm as f32, stroke_px],
            fill,
            stroke,
            flags: 0,
        }
    }

    /// A line of constant on-screen width `width_px`.
    pub fn line_px(a: Vec2, b: Vec2, width_px: f32, color: Rgba) -> Shape {
        Shape {
            p0: pt(a),
            p1: pt(b),
            p2: pt(b),
            size: [0.5 * width_px, 0.0],
            fill: color,
            stroke: color,
            flags: Shape::PIXEL,
        }
    }

    /// A disc of constant on-screen radius `r_px`.
    pub fn dot_px(c: Vec2, r_px: f32, fill: Rgba, stroke: Rgba, stroke_px: f32) -> Shape {
        Shape {
            p0: pt(c),
            p1: pt(c),
            p2: pt(c),
            size: [r_px, stroke_px],
            fill,
            stroke,
            flags: Shape::PIXEL,
        }
    }

    /// A triangle rounded outward by `r_mm`.
    pub fn triangle(a: Vec2, b: Vec2, c: Vec2, r_mm: f64, fill: Rgba) -> Shape {
        Shape {
            p0: pt(a),
            p1: pt(b),
            p2: pt(c),
            size: [r_mm as f32, 0.0],
            fill,
            stroke: fill,
            flags: Shape::TRIANGLE,
        }
    }

    /// Corner points of the shape's bounding box in mm, ignoring its radius.
    fn points(&self) -> [[f32; 2]; 3] {
        [self.p0, self.p1, self.p2]
    }
}

fn pt(v: Vec2) -> [f32; 2] {
    [v.x as f32, v.y as f32]
}

/// How world millimetres map to the pixels of a viewport: the world point at the centre
/// and the zoom. y points up in the world and down on screen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// World point (mm) shown at the viewport centre.
    pub center: Vec2,
    /// Zoom (pixels per mm), positive.
    pub scale: f64,
}

impl View {
    /// The view that fits the box `lo`–`hi` (mm) into `size` pixels with `margin_px` left
    /// free on every side.
    pub fn fit(lo: Vec2, hi: Vec2, size: [f32; 2], margin_px: f32) -> View {
        let w = f64::from((size[0] - 2.0 * margin_px).max(1.0));
        let h = f64::from((size[1] - 2.0 * margin_px).max(1.0));
        let span = Vec2::new((hi.x - lo.x).max(1.0), (hi.y - lo.y).max(1.0));
        View {
            center: Vec2::new(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y)),
            scale: (w / span.x).min(h / span.y),
        }
    }

    /// Screen position (px from the viewport's top-left corner) of a world point.
    pub fn to_screen(&self, p: Vec2, size: [f32; 2]) -> [f32; 2] {
        [
            (f64::from(size[0]) * 0.5 + (p.x - self.center.x) * self.scale) as f32,
            (f64::from(size[1]) * 0.5 - (p.y - self.center.y) * self.scale) as f32,
        ]
    }

    /// World point under a screen position.
    pub fn to_world(&self, s: [f32; 2], size: [f32; 2]) -> Vec2 {
        Vec2::new(
            self.center.x + f64::from(s[0] - 0.5 * size[0]) / self.scale,
            self.center.y - f64::from(s[1] - 0.5 * size[1]) / self.scale,
        )
    }

    /// Zooms by `factor` keeping the world point under screen position `at` fixed.
    pub fn zoom_at(&mut self, factor: f64, at: [f32; 2], size: [f32; 2]) {
        let before = self.to_world(at, size);
        self.scale = (self.scale * factor).clamp(1e-3, 1e3);
        let after = self.to_world(at, size);
        self.center = Vec2::new(self.center.x + before.x - after.x, self.center.y + before.y - after.y);
    }
}

/// Colours of a scene, for light and dark backgrounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Palette {
    /// Clear colour.
    pub background: Rgba,
    /// Ordinary links.
    pub link: Rgba,
    /// Links an output angle is measured on (thigh, shank).
    pub output_link: Rgba,
    /// Ternary plates.
    pub plate: Rgba,
    /// Joint fill.
    pub joint: Rgba,
    /// Outlines and ground hatching.
    pub ink: Rgba,
    /// Joint traces.
    pub trace: Rgba,
    /// The translucent leg.
    pub leg: Rgba,
    /// The hovered or dragged joint.
    pub highlight: Rgba,
    /// Centres of mass.
    pub com: Rgba,
}

impl Palette {
    /// For a light background.
    pub const LIGHT: Palette = Palette {
        background: [0.97, 0.97, 0.96, 1.0],
        link: [0.35, 0.42, 0.49, 1.0],
        output_link: [0.84, 0.47, 0.16, 1.0],
        plate: [0.62, 0.68, 0.74, 0.85],
        joint: [1.0, 1.0, 1.0, 1.0],
        ink: [0.10, 0.10, 0.12, 1.0],
        trace: [0.55, 0.60, 0.68, 0.55],
        leg: [0.93, 0.72, 0.60, 0.35],
        highlight: [0.10, 0.55, 0.95, 1.0],
        com: [0.75, 0.10, 0.45, 1.0],
    };
    /// For a dark background.
    pub const DARK: Palette = Palette {
        background: [0.11, 0.11, 0.12, 1.0],
        link: [0.62, 0.70, 0.78, 1.0],
        output_link: [0.95, 0.60, 0.25, 1.0],
        plate: [0.36, 0.42, 0.50, 0.85],
        joint: [0.16, 0.16, 0.18, 1.0],
        ink: [0.88, 0.88, 0.90, 1.0],
        trace: [0.55, 0.62, 0.72, 0.45],
        leg: [0.93, 0.72, 0.60, 0.22],
        highlight: [0.35, 0.70, 1.0, 1.0],
        com: [0.95, 0.35, 0.65, 1.0],
    };
}

/// What to draw besides the links and joints.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneOptions {
    /// Colours.
    pub palette: Palette,
    /// Draw each joint's path over the cycle.
    pub traces: bool,
    /// Draw the translucent human leg along thigh and shank.
    pub leg: bool,
    /// Centres of mass (mm) to mark.
    pub coms: Vec<Vec2>,
    /// Joint to highlight (hovered or dragged).
    pub highlight: Option<usize>,
}

impl Default for SceneOptions {
    fn default() -> Self {
        SceneOptions {
            palette: Palette::LIGHT,
            traces: true,
            leg: true,
            coms: Vec::new(),
            highlight: None,
        }
    }
}

/// Bar half-width of links (mm).
pub const LINK_RADIUS_MM: f64 = 5.0;
/// Joint circle radius (screen px: joints stay visible and easy to grab at any zoom).
pub const JOINT_RADIUS_PX: f32 = 4.5;
/// Samples per cycle of the joint traces.
pub const TRACE_SAMPLES: usize = 240;

/// The joint paths of a design over one cycle: `paths[joint][k]` at phase k/n.
#[derive(Clone, Debug, PartialEq)]
pub struct Traces {
    /// One closed path per joint (mm).
    pub paths: Vec<Vec<Vec2>>,
}

impl Traces {
    /// Solves the design at `n` phases; fails where it cannot assemble.
    pub fn of(design: &Design, n: usize) -> Result<Traces, KinematicsError> {
        let p = design.prepare();
        let mut paths = vec![Vec::with_capacity(n); design.linkage.joints.len()];
        for k in 0..n {
            let pose = p.pose_at_phase(k as f64 / n as f64)?;
            for (path, q) in paths.iter_mut().zip(pose) {
                path.push(q);
            }
        }
        Ok(Traces { paths })
    }

    /// Bounding box (mm) of every path, or `None` when there are none.
    pub fn bounds(&self) -> Option<(Vec2, Vec2)> {
        bounds(self.paths.iter().flatten().copied())
    }
}

/// Bounding box of points.
pub fn bounds(pts: impl Iterator<Item = Vec2>) -> Option<(Vec2, Vec2)> {
    let mut it = pts.peekable();
    it.peek()?;
    let (mut lo, mut hi) = (
        Vec2::new(f64::INFINITY, f64::INFINITY),
        Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for q in it {
        lo = Vec2::new(lo.x.min(q.x), lo.y.min(q.y));
        hi = Vec2::new(hi.x.max(q.x), hi.y.max(q.y));
    }
    Some((lo, hi))
}

/// The shapes to draw, back to front.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Shapes in drawing order.
    pub shapes: Vec<Shape>,
    /// Clear colour.
    pub background: Rgba,
}

impl Scene {
    /// Bounding box (mm) of the shapes' defining points.
    pub fn bounds(&self) -> Option<(Vec2, Vec2)> {
        bounds(
            self.shapes
                .iter()
                .flat_map(|s| s.points())
                .map(|p| Vec2::new(f64::from(p[0]), f64::from(p[1]))),
        )
    }

    /// The linkage of `design` in pose `pose` (one position per joint, mm) with the
    /// optional traces, leg and markers.
    pub fn linkage(design: &Design, pose: &[Vec2], traces: Option<&Traces>, opt: &SceneOptions) -> Scene {
        let lk = &design.linkage;
        let pal = &opt.palette;
        let mut s = Vec::new();
        if opt.leg {
            leg_overlay(design, pose, pal, &mut s);
        }
        if let (true, Some(tr)) = (opt.traces, traces) {
            for (j, path) in tr.paths.iter().enumerate() {
                if lk.ground_joints.contains(&j) || path.len() < 2 {
                    continue;
                }
                for k in 0..path.len() {
                    s.push(Shape::line_px(path[k], path[(k + 1) % path.len()], 1.3, pal.trace));
                }
            }
        }
        for &g in &lk.ground_joints {
            ground_symbol(pose[g], pal, &mut s);
        }
        let outputs = geometry::output_links(lk);
        // Plates first, bars over them.
        for l in &lk.links {
            let pts: Vec<Vec2> = l.joints.iter().map(|&j| pose[j]).collect();
            if let Some(hull) = geometry::plate(&pts) {
                for k in 1..hull.len().saturating_sub(1) {
                    s.push(Shape::triangle(
                        hull[0],
                        hull[k],
                        hull[k + 1],
                        LINK_RADIUS_MM,
                        pal.plate,
                    ));
                }
            }
        }
        for (li, l) in lk.links.iter().enumerate() {
            let color = if outputs.contains(&li) {
                pal.output_link
            } else {
                pal.link
            };
            for (i, &a) in l.joints.iter().enumerate() {
                for &b in &l.joints[i + 1..] {
                    s.push(Shape::capsule(pose[a], pose[b], LINK_RADIUS_MM, color, pal.ink, 1.0));
                }
            }
        }
        for (j, &q) in pose.iter().enumerate() {
            let hl = opt.highlight == Some(j);
            let (fill, r) = if hl {
                (pal.highlight, JOINT_RADIUS_PX * 1.6)
            } else {
                (pal.joint, JOINT_RADIUS_PX)
            };
            s.push(Shape::dot_px(q, r, fill, pal.ink, 1.5));
        }
        for &c in &opt.coms {
            s.push(Shape::dot_px(c, 4.0, pal.com, pal.joint, 1.5));
        }
        Scene {
            shapes: s,
            background: pal.background,
        }
    }
}

/// A hatched ground pivot: a triangle under the joint, a base line and hatching.
fn ground_symbol(q: Vec2, pal: &Palette, s: &mut Vec<Shape>) {
    let h = 20.0;
    let w = 14.0;
    let base = q.y - h;
    let mut fill = pal.ink;
    fill[3] = 0.18;
    s.push(Shape::triangle(
        q,
        Vec2::new(q.x - w, base),
        Vec2::new(q.x + w, base),
        0.5,
        fill,
    ));
    s.push(Shape::capsule(
        Vec2::new(q.x - w - 5.0, base),
        Vec2::new(q.x + w + 5.0, base),
        0.8,
        pal.ink,
        pal.ink,
        0.0,
    ));
    for k in 0..6 {
        let x = q.x - w - 2.0 + k as f64 * 6.5;
        s.push(Shape::capsule(
            Vec2::new(x, base),
            Vec2::new(x - 5.0, base - 5.0),
            0.5,
            pal.ink,
            pal.ink,
            0.0,
        ));
    }
}

/// Translucent thigh and shank along the hip and knee outputs, when the design has them
/// (its leg roles: hip and knee joints, the knee output).
fn leg_overlay(design: &Design, pose: &[Vec2], pal: &Palette, s: &mut Vec<Shape>) {
    let lk: &Linkage = &design.linkage;
    let Some(leg) = lk.leg else {
        return;
    };
    // Without a knee the thigh is drawn along the hip output's direction.
    let (h, k) = match (leg.knee, lk.outputs[leg.hip_output].direction) {
        (Some(k), _) => (leg.hip, k),
        (None, Direction::Joints(a, b)) => (a, b),
        (None, Direction::GroundX) => return,
    };
    let p = design.prepare();
    let mut out = vec![0.0; lk.outputs.len()];
    p.outputs(pose, &mut out);
    let (hq, kq) = (pose[h], pose[k]);
    let thigh = Vec2::new(kq.x - hq.x, kq.y - hq.y);
    let len = thigh.norm();
    if !(len > 1.0) {
        return;
    }
    s.push(Shape::capsule(hq, kq, 0.13 * len, pal.leg, pal.leg, 0.0));
    if let Some(ki) = leg.knee_output {
        // Knee flexion turns the shank backwards from the thigh's line.
        let dir = thigh.angle() - out[ki];
        let ankle = Vec2::new(kq.x + len * dir.cos(), kq.y + len * dir.sin());
        s.push(Shape::capsule(kq, ankle, 0.095 * len, pal.leg, pal.leg, 0.0));
        // The foot, at right angles to the shank, pointing forward.
        let foot_dir = dir + std::f64::consts::FRAC_PI_2;
        let toe = Vec2::new(
            ankle.x + 0.55 * len * foot_dir.cos(),
            ankle.y + 0.55 * len * foot_dir.sin(),
        );
        s.push(Shape::capsule(ankle, toe, 0.06 * len, pal.leg, pal.leg, 0.0));
    }
}

//! Exports for real workflows: a full cycle as CSV, drawings (SVG with dimensions, DXF
//! outlines for laser cutting and CAD), an animated GIF of one cycle and an HTML report.

use crate::analysis::evaluate::{Evaluator, evaluate};
use crate::analysis::report::{Block, Report, Table, evaluation_blocks};
use crate::dynamics::{DynamicsSettings, SpringKind, SpringStudy, THESIS_RELEASE_SHARPNESS, thesis_cases};
use crate::gait::Gait;
use crate::geom::Vec2;
use crate::io::schematic::{self, Style, xml_escape};
use crate::linkage::design::Design;
use crate::linkage::kinematics::Motion;
use crate::linkage::sweep::DEFAULT_SWEEP_SAMPLES;
use crate::study::Document;
use std::fmt::Write;

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The design does not assemble where it must be drawn.
    #[error("{0}")]
    Kinematics(#[from] crate::linkage::kinematics::KinematicsError),
    /// Dynamics failed.
    #[error("{0}")]
    Dynamics(#[from] crate::dynamics::DynamicsError),
    /// The DXF writer failed.
    #[error("DXF: {0}")]
    Dxf(String),
    /// The GIF encoder or rasteriser failed.
    #[error("GIF: {0}")]
    Gif(String),
    /// Bad settings.
    #[error("export: {0}")]
    Settings(String),
}

/// Samples per cycle a cycle CSV takes (inclusive range).
pub const CSV_SAMPLES: (usize, usize) = (8, 100_000);
/// Frames per cycle a GIF takes (inclusive range).
pub const GIF_FRAMES: (usize, usize) = (2, 360);
/// Width and height of a GIF in pixels (inclusive range, each side).
pub const GIF_SIDE_PX: (u32, u32) = (16, 2000);
/// Most pixels a whole GIF may hold (frames × width × height): about ten seconds of
/// drawing and encoding on one core (100 frames of 1000 × 1000 take 10 s here).
pub const GIF_MAX_PIXELS: u64 = 100_000_000;

/// One cycle as CSV at `samples` instants and speed `speed` (fraction of normal
/// walking): time, phase, crank angle, every output angle, every joint position, and
/// motor torque and power without springs and with the optimal clutched springs on
/// every output that has one (the thesis's hip and knee). The design, speed and mass
/// model are the study's (`doc`).
pub fn cycle_csv(doc: &Document, samples: usize) -> Result<String, ExportError> {
    if !(CSV_SAMPLES.0..=CSV_SAMPLES.1).contains(&samples) {
        return Err(ExportError::Settings(format!(
            "CSV samples must be {} to {}, got {samples}",
            CSV_SAMPLES.0, CSV_SAMPLES.1
        )));
    }
    let design = &doc.design;
    let speed = doc.settings.speed_fraction;
    let p = design.prepare();
    let lk = &design.linkage;
    let mass = doc.mass_model().map_err(ExportError::Settings)?;
    let settings = DynamicsSettings {
        crank: crate::dynamics::CrankMotion::Constant { speed_fraction: speed },
        samples,
        ..DynamicsSettings::default()
    };
    let study = SpringStudy::of_linkage(&p, &mass, &settings)?;
    let spring_outputs = lk.leg_outputs();
    let kind = SpringKind::Clutched {
        smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
    };
    let springs = study.optimise("springs", &spring_outputs, kind, 100.0)?;
    let spring_list: Vec<_> = springs.springs.iter().map(|s| s.spring.clone()).collect();
    let tau_s = study.torque(&spring_list);
    let n = study.tau0.len();
    let mut header: Vec<String> = vec!["time_s".into(), "phase".into(), "crank_rad".into()];
    header.extend(lk.outputs.iter().map(|o| format!("{}_rad", o.name)));
    header.extend(
        lk.joints
            .iter()
            .flat_map(|j| [format!("{j}_x_mm"), format!("{j}_y_mm")]),
    );
    header.extend(["torque_nm", "power_w", "torque_with_springs_nm", "power_with_springs_w"].map(String::from));
    let mut t = crate::text::CsvTable::new(header);
    let mut m = Motion::default();
    for k in 0..n {
        let phase = k as f64 / n as f64;
        let phi = p.crank_angle(phase);
        p.motion(phi, study.omega[k], 0.0, &mut m)
            .map_err(|f| p.describe(f, phase))?;
        let mut row = vec![
            format!("{:.6}", study.period_s * phase),
            format!("{phase:.6}"),
            format!("{phi:.9}"),
        ];
        row.extend((0..lk.outputs.len()).map(|o| format!("{:.9}", study.theta[o][k])));
        row.extend(
            m.pos
                .iter()
                .flat_map(|q| [format!("{:.6}", q.x), format!("{:.6}", q.y)]),
        );
        let w = study.omega[k];
        row.extend([study.tau0[k], study.tau0[k] * w, tau_s[k], tau_s[k] * w].map(|v| format!("{v:.9}")));
        t.row(row);
    }
    Ok(t.finish())
}

/// An SVG drawing of the design at `phase`: the schematic with joint letters and each
/// link's and ground distance's length written along it (mm).
pub fn drawing_svg(design: &Design, phase: f64) -> Result<String, ExportError> {
    let lk = &design.linkage;
    let pos = design.prepare().pose_at_phase(phase)?;
    let style = Style {
        width: 900.0,
        height: 700.0,
        labels: true,
    };
    let title = format!("{} at {:.0} % of the gait cycle", design.name, phase * 100.0);
    let base =
        schematic::svg(lk, &design.values, phase, &title, "lengths in mm", &style).map_err(ExportError::Settings)?;
    // Same fit as the schematic, to place the dimension texts.
    let to = schematic::fit(&pos, &style, schematic::HEADER);
    let mut placer = LabelPlacer::new(&base, pos.iter().map(|&q| to(q)));
    let mut dims = String::new();
    let mut pairs: Vec<(Vec2, Vec2, &str)> = Vec::new();
    for l in &lk.links {
        for (i, &a) in l.joints.iter().enumerate() {
            for &b in &l.joints[i + 1..] {
                pairs.push((pos[a], pos[b], "#1f4e79"));
            }
        }
    }
    let g = &lk.ground_joints;
    for (i, &a) in g.iter().enumerate() {
        for &b in &g[i + 1..] {
            pairs.push((pos[a], pos[b], "#7a3b00"));
        }
    }
    for (a, b, colour) in pairs {
        placer.dimension(&mut dims, to(a), to(b), &format!("{:.1}", (b - a).norm()), colour);
    }
    Ok(base.replace("</svg>\n", &format!("{dims}</svg>\n")))
}

/// Font size (px) of the drawing's dimension texts.
pub const DIMENSION_FONT_PX: f64 = 10.0;

/// Width of a text of `chars` characters at `size` px, generously (digits and capitals
/// of a sans-serif font are at most 0.62 em wide).
pub fn text_width(chars: usize, size: f64) -> f64 {
    0.62 * size * chars as f64
}

/// Axis-aligned box (lo, hi) round a `w` × `h` text centred at `c` and turned by `angle`
/// (rad): what a dimension text covers, for overlap tests.
pub fn text_box(c: Vec2, w: f64, h: f64, angle: f64) -> (Vec2, Vec2) {
    let (cs, sn) = (angle.cos().abs(), angle.sin().abs());
    let half = Vec2::new(0.5 * (w * cs + h * sn), 0.5 * (w * sn + h * cs));
    (c - half, c + half)
}

fn boxes_overlap(a: (Vec2, Vec2), b: (Vec2, Vec2)) -> bool {
    a.0.x < b.1.x && b.0.x < a.1.x && a.0.y < b.1.y && b.0.y < a.1.y
}

/// Places dimension texts where they overlap neither each other, the joint letters nor
/// the joints: along the link (middle first, then towards the ends, either side), else
/// out on a leader line.
struct LabelPlacer {
    taken: Vec<(Vec2, Vec2)>,
}

impl LabelPlacer {
    /// Obstacles: the schematic's 11 px joint letters (from its SVG) and a 10 px square
    /// round every joint.
    fn new(svg: &str, joints: impl Iterator<Item = Vec2>) -> Self {
        let mut taken: Vec<(Vec2, Vec2)> = joints
            .map(|q| (q - Vec2::new(5.0, 5.0), q + Vec2::new(5.0, 5.0)))
            .collect();
        for line in svg
            .lines()
            .filter(|l| l.starts_with("<text") && l.contains(r#"font-size="11""#))
        {
            let attr = |name: &str| -> Option<f64> {
                let rest = line.split(&format!(r#" {name}=""#)).nth(1)?;
                rest.split('"').next()?.parse().ok()
            };
            let chars = line
                .split('>')
                .nth(1)
                .map_or(1, |t| t.split('<').next().unwrap_or("").chars().count());
            if let (Some(x), Some(y)) = (attr("x"), attr("y")) {
                taken.push((Vec2::new(x, y - 11.0), Vec2::new(x + text_width(chars, 11.0), y + 3.0)));
            }
        }
        Self { taken }
    }

    fn dimension(&mut self, out: &mut String, pa: Vec2, pb: Vec2, text: &str, colour: &str) {
        let d = pb - pa;
        let len = d.norm().max(1e-9);
        let mut ang = d.y.atan2(d.x);
        if ang.abs() > std::f64::consts::FRAC_PI_2 {
            ang += std::f64::consts::PI;
        }
        let normal = Vec2::new(-d.y / len, d.x / len);
        let (w, h) = (
            text_width(text.chars().count(), DIMENSION_FONT_PX),
            DIMENSION_FONT_PX + 2.0,
        );
        let off = 0.5 * h + 4.0;
        let along = [0.5, 0.32, 0.68, 0.18, 0.82];
        let on_link = along
            .iter()
            .flat_map(|&t| [1.0, -1.0].map(|side| (pa + t * d + (side * off) * normal, None)));
        let mid = pa + 0.5 * d;
        let leader = (1..=8).flat_map(|k| {
            let r = off + 14.0 * f64::from(k);
            [1.0, -1.0].map(|side| (mid + (side * r) * normal, Some(mid)))
        });
        let chosen = on_link
            .chain(leader)
            .find(|(c, _)| !self.taken.iter().any(|t| boxes_overlap(*t, text_box(*c, w, h, ang))));
        let (c, from) = chosen.unwrap_or((mid + (off + 126.0) * normal, Some(mid)));
        self.taken.push(text_box(c, w, h, ang));
        if let Some(m) = from {
            let _ = writeln!(
                out,
                r#"<line class="leader" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="0.6"/>"#,
                m.x, m.y, c.x, c.y
            );
        }
        let _ = writeln!(
            out,
            r#"<text class="dim" x="{:.1}" y="{:.1}" font-size="{DIMENSION_FONT_PX}" fill="{colour}" text-anchor="middle" dominant-baseline="central" transform="rotate({:.1} {:.1} {:.1})">{text}</text>"#,
            c.x,
            c.y,
            ang.to_degrees(),
            c.x,
            c.y
        );
    }
}

/// What a DXF holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DxfLayout {
    /// Every link flat with its holes, labelled, packed onto sheets: what a laser
    /// cutter needs.
    #[default]
    Parts,
    /// The links in their assembled pose, on top of each other.
    Assembly,
}

/// DXF options.
#[derive(Clone, Debug, PartialEq)]
pub struct DxfOptions {
    /// Width of each link's outline (mm).
    pub link_width_mm: f64,
    /// Hole diameter at each joint (mm): the bore the bushing is pressed into.
    pub hole_diameter_mm: f64,
    /// Other diameters at named joints (mm), e.g. a bearing seat at the crank pivot.
    pub hole_at: Vec<(String, f64)>,
    /// Parts sheet or assembly.
    pub layout: DxfLayout,
    /// Sheet size (width, height) for the parts layout (mm).
    pub sheet_mm: (f64, f64),
    /// Gap between parts and round the sheet's edge (mm).
    pub gap_mm: f64,
    /// Stock, for each part's label (its name and thickness).
    pub material: crate::dynamics::LinkMaterial,
    /// Parameters the machine adjusts (a gait set's): on the parts, each moving hole
    /// becomes a slot or a row of holes over its range ([`crate::io::parts::adjustments`]).
    pub adjustable: Vec<crate::synthesis::Adjustable>,
}

impl Default for DxfOptions {
    fn default() -> Self {
        Self {
            link_width_mm: 20.0,
            hole_diameter_mm: crate::dynamics::Hardware::default().bore_mm,
            hole_at: Vec::new(),
            layout: DxfLayout::Parts,
            sheet_mm: (600.0, 400.0),
            gap_mm: 5.0,
            material: crate::dynamics::LinkMaterial::default(),
            adjustable: Vec::new(),
        }
    }
}

impl DxfOptions {
    /// The hole diameter (mm) at joint `name`.
    pub fn hole_for(&self, name: &str) -> f64 {
        self.hole_at
            .iter()
            .find(|(j, _)| j == name)
            .map_or(self.hole_diameter_mm, |h| h.1)
    }

    fn check(&self, design: &Design) -> Result<(), ExportError> {
        crate::io::parts::check_holes(design, self.link_width_mm, self.hole_diameter_mm, &self.hole_at)
            .map_err(|e| ExportError::Settings(e.to_string()))
    }
}

/// The layer of link `name`'s entities.
pub fn link_layer(name: &str) -> String {
    format!("LINK_{name}")
}

/// Closed outline (x, y, bulge) of a link with joints `pts`: the convex hull offset by
/// `r`, with round ends (arcs as bulges).
fn outline(pts: &[Vec2], r: f64) -> Vec<(f64, f64, f64)> {
    let mut hull = crate::linkage::geometry::hull(pts.to_vec());
    if hull.len() < 2 {
        hull = pts.to_vec();
    }
    let m = hull.len();
    let normal = |i: usize| {
        let d = hull[(i + 1) % m] - hull[i];
        let n = d.norm();
        // Outward for a counter-clockwise hull: to the right of the edge.
        Vec2::new(d.y / n, -d.x / n)
    };
    let mut v = Vec::with_capacity(2 * m);
    for i in 0..m {
        let (ni, nj) = (normal(i), normal((i + 1) % m));
        let a = hull[i] + r * ni;
        let b = hull[(i + 1) % m] + r * ni;
        // Arc around the next vertex from n_i to n_{i+1}: bulge = tan(θ/4).
        let theta = ni.cross(nj).atan2(ni.dot(nj));
        let theta = if m == 2 { std::f64::consts::PI } else { theta };
        v.push((a.x, a.y, 0.0));
        v.push((b.x, b.y, (theta / 4.0).tan()));
    }
    v
}

/// A DXF drawing for manufacture, true scale in mm (R2000, `$INSUNITS` millimetres).
/// Parts (the default): every link flat in its own frame, one layer per link (closed
/// outline with round ends, ternary links as plates, a hole at each joint), a `LABELS`
/// layer with each part's name and its material and thickness, and a `SHEET` layer
/// with the sheets' edges; parts packed without overlap ([`crate::io::parts::pack`]).
/// Assembly: the links at `phase` on top of each other, with a `GROUND` layer (the
/// ground pivots' holes) and a `CENTERLINES` layer.
pub fn dxf(design: &Design, phase: f64, opts: &DxfOptions) -> Result<Vec<u8>, ExportError> {
    opts.check(design)?;
    let mut d = DxfWriter::new();
    match opts.layout {
        DxfLayout::Assembly => dxf_assembly(&mut d, design, phase, opts)?,
        DxfLayout::Parts => dxf_parts(&mut d, design, opts)?,
    }
    d.finish()
}

fn dxf_assembly(d: &mut DxfWriter, design: &Design, phase: f64, opts: &DxfOptions) -> Result<(), ExportError> {
    let lk = &design.linkage;
    let pos = design.prepare().pose_at_phase(phase)?;
    let r_hole = |j: usize| 0.5 * opts.hole_for(&lk.joints[j]);
    for l in &lk.links {
        let layer = link_layer(&l.name);
        let pts: Vec<Vec2> = l.joints.iter().map(|&j| pos[j]).collect();
        d.polyline(&layer, &outline(&pts, 0.5 * opts.link_width_mm));
        for &j in &l.joints {
            d.circle(&layer, pos[j], r_hole(j));
        }
        for p in &pts[1..] {
            d.line("CENTERLINES", pts[0], *p);
        }
    }
    for &g in &lk.ground_joints {
        d.circle("GROUND", pos[g], r_hole(g));
    }
    Ok(())
}

fn dxf_parts(d: &mut DxfWriter, design: &Design, opts: &DxfOptions) -> Result<(), ExportError> {
    use crate::io::parts::{adjustments, flat_parts, pack};
    let parts = flat_parts(design, opts.link_width_mm).map_err(|e| ExportError::Settings(e.to_string()))?;
    let (adjust, not_drawn) = adjustments(design, &opts.adjustable);
    if let Some(name) = not_drawn.first() {
        return Err(ExportError::Settings(format!(
            "adjustable {name} is not a hole distance on one moving link (an angle or a ground pivot's place): a flat part cannot show it"
        )));
    }
    let m = &opts.material;
    let stock = format!("{}, {} mm", m.name, m.thickness_mm);
    let text_h = 4.0;
    // Each part's place: its outline (over its adjustments' ranges) with a band below
    // for two lines of label and one per adjustment, as wide as the longest line
    // (about 0.6 of the height per character).
    let notes: Vec<Vec<String>> = parts
        .iter()
        .map(|p| {
            (adjust.iter().filter(|a| a.part == p.name))
                .map(|a| adjustment_note(a, opts.hole_for(&a.at)))
                .collect()
        })
        .collect();
    let slots: Vec<crate::io::parts::Part> = parts
        .iter()
        .zip(&notes)
        .map(|(p, notes)| {
            let mut slot = p.with_adjustments(&adjust, opts.link_width_mm);
            let chars = (notes.iter().chain([&stock, &p.name]))
                .map(|l| l.chars().count())
                .max()
                .unwrap_or(0) as f64;
            slot.bounds.0.y -= (2.6 + notes.len() as f64) * text_h;
            slot.bounds.1.x = slot.bounds.1.x.max(slot.bounds.0.x + 0.6 * 0.7 * text_h * chars);
            slot
        })
        .collect();
    let places = pack(&slots, opts.sheet_mm, opts.gap_mm).map_err(|e| ExportError::Settings(e.to_string()))?;
    let (w, h) = opts.sheet_mm;
    let sheets = places.iter().map(|p| p.0 + 1).max().unwrap_or(1);
    // Sheets side by side, 50 mm apart.
    let sheet_origin = |k: usize| Vec2::new(k as f64 * (w + 50.0), 0.0);
    for k in 0..sheets {
        let o = sheet_origin(k);
        let corners = [o, o + Vec2::new(w, 0.0), o + Vec2::new(w, h), o + Vec2::new(0.0, h)];
        d.polyline("SHEET", &corners.map(|c| (c.x, c.y, 0.0)));
    }
    for (((part, slot), notes), &(sheet, off)) in parts.iter().zip(&slots).zip(&notes).zip(&places) {
        let shift = sheet_origin(sheet) + off;
        let layer = link_layer(&part.name);
        let mine: Vec<&crate::io::parts::Adjustment> = adjust.iter().filter(|a| a.part == part.name).collect();
        let ends: Vec<(Vec2, Vec2)> = mine
            .iter()
            .filter_map(|a| part.adjustment_ends(a))
            .map(|(lo, hi)| (lo + shift, hi + shift))
            .collect();
        let pts: Vec<Vec2> = part.hole_points().into_iter().map(|p| p + shift).collect();
        let hull: Vec<Vec2> = pts
            .iter()
            .copied()
            .chain(ends.iter().flat_map(|e| [e.0, e.1]))
            .collect();
        d.polyline(&layer, &outline(&hull, 0.5 * opts.link_width_mm));
        for (p, (joint, _)) in pts.iter().zip(&part.holes) {
            // A moving hole is drawn as its slot or row.
            if !mine.iter().any(|a| a.at == *joint) {
                d.circle(&layer, *p, 0.5 * opts.hole_for(joint));
            }
        }
        for (a, &(lo, hi)) in mine.iter().zip(&ends) {
            draw_adjustment(d, &layer, a, (lo, hi), 0.5 * opts.hole_for(&a.at));
        }
        let corner = slot.bounds.0 + shift;
        let n = notes.len() as f64;
        d.text(
            "LABELS",
            corner + Vec2::new(0.0, (1.4 + n) * text_h),
            text_h,
            &part.name,
        );
        d.text(
            "LABELS",
            corner + Vec2::new(0.0, (0.2 + n) * text_h),
            0.7 * text_h,
            &stock,
        );
        for (k, note) in notes.iter().enumerate() {
            let y = (0.2 + n - 1.0 - k as f64) * text_h;
            d.text("LABELS", corner + Vec2::new(0.0, y), 0.7 * text_h, note);
        }
    }
    Ok(())
}

/// The label line of adjustment `a` with holes of diameter `hole_mm`, e.g.
/// `l10: 380–420 mm from K, 9 holes every 5 mm`.
fn adjustment_note(a: &crate::io::parts::Adjustment, hole_mm: f64) -> String {
    use crate::text::num;
    let range = format!(
        "{}: {}–{} mm from {}",
        a.param,
        num(a.lower_mm),
        num(a.upper_mm),
        a.from
    );
    match a.holes_mm.as_slice() {
        [] => format!("{range}, slot"),
        [_] => format!("{range}, 1 hole"),
        h if crate::io::parts::cut_as_slot(&a.holes_mm, hole_mm) => {
            format!("{range}, slot (holes every {} mm would overlap)", num(h[1] - h[0]))
        }
        h => format!("{range}, {} holes every {} mm", h.len(), num(h[1] - h[0])),
    }
}

/// Draws adjustment `a` between centres `lo` and `hi` with holes of radius `r`: a
/// row of circles, or a slot (a closed outline round both ends).
fn draw_adjustment(d: &mut DxfWriter, layer: &str, a: &crate::io::parts::Adjustment, (lo, hi): (Vec2, Vec2), r: f64) {
    if !crate::io::parts::cut_as_slot(&a.holes_mm, 2.0 * r) {
        let u = (1.0 / (hi - lo).norm()) * (hi - lo);
        for &h in &a.holes_mm {
            d.circle(layer, lo + (h - a.lower_mm) * u, r);
        }
        return;
    }
    d.polyline(layer, &outline(&[lo, hi], r));
}

/// A small DXF R2000 writer over the `dxf` crate that CAD readers open without
/// repairs: entities carry no transparency code (R2004's group 440, written as 0,
/// draws everything invisible in some readers) and every symbol-table head gets a
/// handle (the crate writes none; readers then report "invalid table head handle").
/// The DXF header's creation and update dates: `SOURCE_DATE_EPOCH` (seconds since
/// 1970, the reproducible-builds convention) where set, else the epoch itself — never
/// the clock, so that one design always gives the same bytes (a sharded screen's merge
/// and one run agree file for file). The dates carry no part of the design.
fn set_dates(h: &mut dxf::Header) {
    use chrono::TimeZone;
    let secs = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<i64>().ok())
        .unwrap_or(0);
    let Some(utc) = chrono::Utc.timestamp_opt(secs, 0).single() else {
        return;
    };
    // The "local" dates are the same wall-clock reading, whatever the machine's zone.
    let Some(local) = chrono::Local.from_local_datetime(&utc.naive_utc()).earliest() else {
        return;
    };
    h.creation_date = local;
    h.update_date = local;
    h.creation_date_universal = utc;
    h.update_date_universal = utc;
}

struct DxfWriter {
    d: dxf::Drawing,
    layers: Vec<String>,
}

impl DxfWriter {
    fn new() -> Self {
        let mut d = dxf::Drawing::new();
        // R2000: LWPOLYLINE and $INSUNITS exist, transparency (R2004) does not.
        d.header.version = dxf::enums::AcadVersion::R2000;
        d.header.default_drawing_units = dxf::enums::Units::Millimeters;
        set_dates(&mut d.header);
        Self { d, layers: Vec::new() }
    }

    fn put(&mut self, layer: &str, t: dxf::entities::EntityType) {
        if !self.layers.iter().any(|l| l == layer) {
            self.layers.push(layer.to_string());
            self.d.add_layer(dxf::tables::Layer {
                name: layer.into(),
                ..dxf::tables::Layer::default()
            });
        }
        let mut e = dxf::entities::Entity::new(t);
        e.common.layer = layer.into();
        self.d.add_entity(e);
    }

    fn polyline(&mut self, layer: &str, v: &[(f64, f64, f64)]) {
        let mut poly = dxf::entities::LwPolyline {
            vertices: v
                .iter()
                .map(|&(x, y, bulge)| dxf::LwPolylineVertex {
                    x,
                    y,
                    bulge,
                    ..dxf::LwPolylineVertex::default()
                })
                .collect(),
            ..dxf::entities::LwPolyline::default()
        };
        poly.set_is_closed(true);
        self.put(layer, dxf::entities::EntityType::LwPolyline(poly));
    }

    fn circle(&mut self, layer: &str, c: Vec2, r: f64) {
        let e = dxf::entities::Circle::new(dxf::Point::new(c.x, c.y, 0.0), r);
        self.put(layer, dxf::entities::EntityType::Circle(e));
    }

    fn line(&mut self, layer: &str, a: Vec2, b: Vec2) {
        let e = dxf::entities::Line::new(dxf::Point::new(a.x, a.y, 0.0), dxf::Point::new(b.x, b.y, 0.0));
        self.put(layer, dxf::entities::EntityType::Line(e));
    }

    fn text(&mut self, layer: &str, at: Vec2, height: f64, value: &str) {
        let e = dxf::entities::Text {
            location: dxf::Point::new(at.x, at.y, 0.0),
            text_height: height,
            value: value.to_string(),
            ..dxf::entities::Text::default()
        };
        self.put(layer, dxf::entities::EntityType::Text(e));
    }

    fn finish(mut self) -> Result<Vec<u8>, ExportError> {
        // The drawing's GUIDs (dxf draws them at random) from its content: one drawing,
        // one set of bytes.
        self.d.header.fingerprint_guid = uuid::Uuid::nil();
        self.d.header.version_guid = uuid::Uuid::nil();
        let bytes = self.save()?;
        let (a, b) = (
            crate::files::fnv1a64(&bytes, crate::files::FNV_BASIS),
            crate::files::fnv1a64(&bytes, 0x84222325cbf29ce4),
        );
        self.d.header.fingerprint_guid = uuid::Uuid::from_u64_pair(a, b);
        self.d.header.version_guid = uuid::Uuid::from_u64_pair(b, a);
        self.save()
    }

    fn save(&self) -> Result<Vec<u8>, ExportError> {
        let mut out = Vec::new();
        self.d.save(&mut out).map_err(|e| ExportError::Dxf(e.to_string()))?;
        let text = String::from_utf8(out).map_err(|e| ExportError::Dxf(e.to_string()))?;
        Ok(table_head_handles(&text).into_bytes())
    }
}

/// Gives every `TABLE` head a handle (group 5) and owner (330 = 0) after its name,
/// numbered from the drawing's `$HANDSEED` on, and moves `$HANDSEED` past them.
fn table_head_handles(text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let seed_at = lines
        .windows(2)
        .position(|w| w[0].trim() == "9" && w[1].trim() == "$HANDSEED");
    let mut next = seed_at
        .and_then(|i| lines.get(i + 3))
        .and_then(|h| u64::from_str_radix(h.trim(), 16).ok())
        .unwrap_or(0x1000);
    let mut out: Vec<String> = Vec::with_capacity(lines.len() + 64);
    let mut i = 0;
    while i < lines.len() {
        out.push(lines[i].to_string());
        let head = lines[i].trim() == "0" && lines.get(i + 1).is_some_and(|l| l.trim() == "TABLE");
        if head && lines.get(i + 2).is_some_and(|l| l.trim() == "2") && i + 3 < lines.len() {
            out.extend([lines[i + 1], lines[i + 2], lines[i + 3]].map(String::from));
            out.extend([
                "  5".to_string(),
                format!("{next:X}"),
                "330".to_string(),
                "0".to_string(),
            ]);
            next += 1;
            i += 4;
            continue;
        }
        i += 1;
    }
    if let Some(k) = seed_at {
        out[k + 3] = format!("{next:X}");
    }
    let mut s = out.join("\r\n");
    s.push_str("\r\n");
    s
}

/// An animated GIF of one cycle: `frames` frames of `width`×`height` pixels, links as
/// round bars (output links in orange), joints as circles, the joints' traces.
pub fn gif(design: &Design, frames: usize, width: u32, height: u32, speed: f64) -> Result<Vec<u8>, ExportError> {
    use tiny_skia::{Color, FillRule, LineCap, Paint, PathBuilder, Pixmap, Stroke, Transform};
    let side = GIF_SIDE_PX.0..=GIF_SIDE_PX.1;
    let pixels = frames as u64 * u64::from(width) * u64::from(height);
    if !side.contains(&width) || !side.contains(&height) || !(GIF_FRAMES.0..=GIF_FRAMES.1).contains(&frames) {
        return Err(ExportError::Settings(format!(
            "GIF {width}×{height} px, {frames} frames: each side must be {}–{} px and frames {}–{}",
            GIF_SIDE_PX.0, GIF_SIDE_PX.1, GIF_FRAMES.0, GIF_FRAMES.1
        )));
    }
    if pixels > GIF_MAX_PIXELS {
        return Err(ExportError::Settings(format!(
            "GIF {width}×{height} px × {frames} frames is {pixels} pixels, more than {GIF_MAX_PIXELS}: fewer frames or a smaller size"
        )));
    }
    let p = design.prepare();
    let lk = &design.linkage;
    let poses: Vec<Vec<Vec2>> = (0..frames)
        .map(|k| p.pose_at_phase(k as f64 / frames as f64))
        .collect::<Result<_, _>>()?;
    let (mut lo, mut hi) = (
        Vec2::new(f64::INFINITY, f64::INFINITY),
        Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for q in poses.iter().flatten() {
        lo = Vec2::new(lo.x.min(q.x), lo.y.min(q.y));
        hi = Vec2::new(hi.x.max(q.x), hi.y.max(q.y));
    }
    let (w, h) = (f64::from(width), f64::from(height));
    let margin = 20.0;
    let span = Vec2::new((hi.x - lo.x).max(1.0), (hi.y - lo.y).max(1.0));
    let scale = ((w - 2.0 * margin) / span.x).min((h - 2.0 * margin) / span.y);
    let ox = 0.5 * (w - scale * span.x);
    let oy = 0.5 * (h - scale * span.y);
    let to = |q: Vec2| ((ox + scale * (q.x - lo.x)) as f32, (oy + scale * (hi.y - q.y)) as f32);
    let outputs = crate::linkage::geometry::output_links(lk);
    let mut buf = Vec::new();
    {
        let mut enc = ::gif::Encoder::new(&mut buf, width as u16, height as u16, &[])
            .map_err(|e| ExportError::Gif(e.to_string()))?;
        enc.set_repeat(::gif::Repeat::Infinite)
            .map_err(|e| ExportError::Gif(e.to_string()))?;
        let period = crate::dynamics::NORMAL_CYCLE_S / speed.max(1e-3);
        let delay = ((100.0 * period / frames as f64).round() as u16).max(2);
        for pose in &poses {
            let mut pm =
                Pixmap::new(width, height).ok_or_else(|| ExportError::Gif("cannot allocate the frame".into()))?;
            pm.fill(Color::WHITE);
            let mut paint = Paint {
                anti_alias: true,
                ..Paint::default()
            };
            // Traces of every joint over the cycle.
            paint.set_color_rgba8(190, 190, 190, 255);
            for j in 0..lk.joints.len() {
                let mut pb = PathBuilder::new();
                for (k, ps) in poses.iter().enumerate() {
                    let (x, y) = to(ps[j]);
                    if k == 0 { pb.move_to(x, y) } else { pb.line_to(x, y) }
                }
                pb.close();
                if let Some(path) = pb.finish() {
                    pm.stroke_path(
                        &path,
                        &paint,
                        &Stroke {
                            width: 1.0,
                            ..Stroke::default()
                        },
                        Transform::identity(),
                        None,
                    );
                }
            }
            // Plates under the bars, as every drawing does (`schematic::plate`).
            for l in &lk.links {
                let pts: Vec<Vec2> = l.joints.iter().map(|&j| pose[j]).collect();
                if let Some(h) = crate::linkage::geometry::plate(&pts) {
                    let mut pb = PathBuilder::new();
                    for (k, q) in h.iter().enumerate() {
                        let (x, y) = to(*q);
                        if k == 0 { pb.move_to(x, y) } else { pb.line_to(x, y) }
                    }
                    pb.close();
                    paint.set_color_rgba8(201, 211, 222, 190);
                    if let Some(path) = pb.finish() {
                        pm.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
                    }
                }
            }
            for (li, l) in lk.links.iter().enumerate() {
                if outputs.contains(&li) {
                    paint.set_color_rgba8(214, 120, 40, 255);
                } else {
                    paint.set_color_rgba8(90, 107, 125, 255);
                }
                let stroke = Stroke {
                    width: 6.0,
                    line_cap: LineCap::Round,
                    ..Stroke::default()
                };
                for (i, &a) in l.joints.iter().enumerate() {
                    for &b in &l.joints[i + 1..] {
                        let mut pb = PathBuilder::new();
                        let (ax, ay) = to(pose[a]);
                        let (bx, by) = to(pose[b]);
                        pb.move_to(ax, ay);
                        pb.line_to(bx, by);
                        if let Some(path) = pb.finish() {
                            pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
                        }
                    }
                }
            }
            for (j, q) in pose.iter().enumerate() {
                let (x, y) = to(*q);
                let ground = lk.ground_joints.contains(&j);
                paint.set_color_rgba8(20, 20, 20, 255);
                if let Some(c) = PathBuilder::from_circle(x, y, if ground { 6.0 } else { 4.0 }) {
                    pm.fill_path(&c, &paint, FillRule::Winding, Transform::identity(), None);
                }
                paint.set_color_rgba8(255, 255, 255, 255);
                if let Some(c) = PathBuilder::from_circle(x, y, 2.0) {
                    pm.fill_path(&c, &paint, FillRule::Winding, Transform::identity(), None);
                }
            }
            let mut rgba = pm.data().to_vec();
            let mut frame = ::gif::Frame::from_rgba_speed(width as u16, height as u16, &mut rgba, 10);
            frame.delay = delay;
            enc.write_frame(&frame).map_err(|e| ExportError::Gif(e.to_string()))?;
        }
    }
    Ok(buf)
}

/// An SVG plot of each output against the reference gait over the cycle.
fn gait_plot(design: &Design, gait: &Gait) -> Result<String, ExportError> {
    let p = design.prepare();
    let lk = &design.linkage;
    let n = 200;
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(n + 1);
    let mut out = vec![0.0; lk.outputs.len()];
    for k in 0..=n {
        let pose = p.pose_at_phase(k as f64 / n as f64 % 1.0)?;
        p.outputs(&pose, &mut out);
        if let Some(prev) = rows.last() {
            for (v, &q) in out.iter_mut().zip(prev) {
                *v = crate::geom::unwrap_near(*v, q);
            }
        }
        rows.push(out.clone());
    }
    let (w, h, m) = (640.0, 260.0, 40.0);
    let mut s = String::new();
    for (oi, o) in lk.outputs.iter().enumerate() {
        let Some(gj) = gait.joint_index(&o.name) else { continue };
        let refs: Vec<(f64, f64)> = gait
            .phases
            .iter()
            .zip(&gait.joints[gj].values_rad)
            .map(|(&a, &b)| (a, b))
            .collect();
        let all: Vec<f64> = rows.iter().map(|r| r[oi]).chain(refs.iter().map(|r| r.1)).collect();
        let (lo, hi) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let pad = 0.1 * (hi - lo).max(0.1);
        let (lo, hi) = (lo - pad, hi + pad);
        let x = |ph: f64| m + (w - 2.0 * m) * ph;
        let y = |v: f64| h - m - (h - 2.0 * m) * (v - lo) / (hi - lo);
        let _ = writeln!(
            s,
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif"><rect width="100%" height="100%" fill="#fff"/>"##
        );
        let _ = writeln!(
            s,
            r##"<text x="{m}" y="20" font-size="14">{} (rad) over the gait cycle: exoskeleton (line) and reference (dots)</text>"##,
            xml_escape(&o.name)
        );
        let _ = writeln!(
            s,
            r##"<line x1="{m}" y1="{}" x2="{}" y2="{}" stroke="#999"/>"##,
            h - m,
            w - m,
            h - m
        );
        let pts: Vec<String> = rows
            .iter()
            .enumerate()
            .map(|(k, r)| format!("{:.1},{:.1}", x(k as f64 / n as f64), y(r[oi])))
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#c0661a" stroke-width="2"/>"##,
            pts.join(" ")
        );
        for (ph, v) in refs {
            let _ = writeln!(
                s,
                r##"<circle cx="{:.1}" cy="{:.1}" r="3" fill="#1f4e79"/>"##,
                x(ph),
                y(v)
            );
        }
        for tick in 0..=4 {
            let ph = tick as f64 / 4.0;
            let _ = writeln!(
                s,
                r##"<text x="{:.1}" y="{}" font-size="10" text-anchor="middle">{:.0} %</text>"##,
                x(ph),
                h - m + 14.0,
                ph * 100.0
            );
        }
        let _ = writeln!(
            s,
            r##"<text x="4" y="{:.1}" font-size="10">{hi:.2}</text><text x="4" y="{:.1}" font-size="10">{lo:.2}</text></svg>"##,
            y(hi) + 10.0,
            y(lo)
        );
    }
    Ok(s)
}

/// One HTML report of a design: parameters, schematic, gait fit plots, errors, constraint
/// margins, four-bar classes, dynamics at the study's speed and the spring cases, for
/// the study's gait and subject.
pub fn report_html(doc: &Document) -> Result<String, ExportError> {
    let (design, gait) = (&doc.design, &doc.gait.gait);
    let p = design.prepare();
    let ev = Evaluator::new(gait, &design.linkage).map_err(|e| ExportError::Settings(e.to_string()))?;
    let e = evaluate(&ev, &p, DEFAULT_SWEEP_SAMPLES);
    let mut blocks = vec![
        Block::Line(format!(
            "Type {} configuration {} — {}",
            design.type_name,
            design.linkage.configuration_code(),
            design.description
        )),
        Block::Figure(
            schematic::svg(
                &design.linkage,
                &design.values,
                0.0,
                "",
                "",
                &Style {
                    width: 520.0,
                    height: 420.0,
                    labels: true,
                },
            )
            .map_err(ExportError::Settings)?,
        ),
        Block::Heading("Parameters".into()),
        Block::Table(parameter_table(design)),
    ];
    let mut fit = evaluation_blocks(design, gait, &e, doc.settings.xi_mm);
    // The gait plot goes under the gait fit's heading, before its figures.
    fit.insert(1, Block::Figure(gait_plot(design, gait)?));
    blocks.extend(fit);
    if e.sweep.assembles() {
        blocks.extend(dynamics_blocks(doc, &p)?);
    }
    let report = Report {
        title: design.name.clone(),
        blocks,
    };
    let mut h = String::new();
    let _ = writeln!(
        h,
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>{}</title>",
        xml_escape(&design.name)
    );
    h.push_str("<style>body{font-family:sans-serif;max-width:980px;margin:24px auto;color:#222} table{border-collapse:collapse;margin:8px 0} td,th{border:1px solid #ccc;padding:3px 8px;text-align:right} th{background:#f3f3f3} td:first-child,th:first-child{text-align:left}</style></head><body>\n");
    h.push_str(&report.html_body());
    h.push_str("<p style=\"color:#777\">Generated by exolink.</p></body></html>\n");
    Ok(h)
}

/// Every parameter with its value, unit, bounds and meaning.
fn parameter_table(design: &Design) -> Table {
    let mut t = Table::new(&["name", "value", "unit", "bounds", "meaning"]);
    for (ps, v) in design.linkage.params.iter().zip(&design.values) {
        t.row(vec![
            ps.name.clone(),
            format!("{v:.4}"),
            ps.unit.symbol().to_string(),
            format!(
                "{:.3} … {:.3}{}",
                ps.lower,
                ps.upper,
                if ps.fixed { " (fixed)" } else { "" }
            ),
            ps.meaning.clone(),
        ]);
    }
    t
}

/// Dynamics at the study's speed and, for a linkage that drives hip and knee, the
/// thesis's four clutched-spring cases.
fn dynamics_blocks(doc: &Document, p: &crate::linkage::kinematics::Prepared<'_>) -> Result<Vec<Block>, ExportError> {
    let speed = doc.settings.speed_fraction;
    let mass = doc.mass_model().map_err(ExportError::Settings)?;
    let settings = DynamicsSettings {
        crank: crate::dynamics::CrankMotion::Constant { speed_fraction: speed },
        ..DynamicsSettings::default()
    };
    let z = crate::dynamics::inverse_dynamics(p, &mass, &settings)?.sizing();
    let mut b = vec![
        Block::Heading(format!("Dynamics at {speed} × normal speed")),
        Block::Line(format!(
            "Moving mass {:.3} kg. Cycle {:.3} s, crank {:.2} RPM. Motor energy per cycle {:.4} J; peak torque {:.3} N·m; RMS torque {:.3} N·m; peak power {:.3} W.",
            mass.total_kg(),
            z.period_s,
            z.crank_rpm,
            z.energy_j,
            z.peak_torque_nm,
            z.rms_torque_nm,
            z.peak_power_w
        )),
    ];
    if doc.design.linkage.leg_outputs().len() < 2 {
        return Ok(b);
    }
    let study = SpringStudy::of_linkage(p, &mass, &settings)?;
    let kind = SpringKind::Clutched {
        smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
    };
    let mut t = Table::new(&["case", "energy (J)", "saving", "peak torque (N·m)", "springs"]);
    for c in &thesis_cases(&study, kind, 100.0)? {
        let springs: Vec<String> = c
            .springs
            .iter()
            .map(|s| {
                format!(
                    "{} k {:.2} N·m/rad, on {:.1} % off {:.1} %",
                    s.spring.output,
                    s.spring.k_nm_per_rad,
                    100.0 * s.t_on.unwrap_or(0.0),
                    100.0 * s.t_off.unwrap_or(0.0)
                )
            })
            .collect();
        t.row(vec![
            c.case.clone(),
            format!("{:.4}", c.energy_j),
            format!("{:.2} %", c.saving_percent),
            format!("{:.3}", c.peak_torque_nm),
            springs.join("; "),
        ]);
    }
    b.push(Block::Heading("Clutched springs (optimised)".into()));
    b.push(Block::Table(t));
    Ok(b)
}

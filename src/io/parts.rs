//! The links as parts to cut: each laid flat in its own frame with its holes, packed
//! without overlap onto sheets, and the bill of materials. The outline is the one the
//! mass model uses ([`crate::dynamics::MassModel::of_material`]): the convex hull of the
//! link's joints offset by half the bar width, so the BOM's masses are the dynamics'.

use crate::dynamics::{LinkMaterial, MassModel};
use crate::geom::Vec2;
use crate::linkage::design::Design;

/// One link laid flat: first joint at the origin, second on +x.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The link's name (its joints' letters, e.g. `CHK`).
    pub name: String,
    /// Hole centres (mm) with the joint each is for.
    pub holes: Vec<(String, Vec2)>,
    /// Lower-left and upper-right corners of the outline (mm): the holes' box grown by
    /// half the bar width.
    pub bounds: (Vec2, Vec2),
}

impl Part {
    /// Width and height of the outline (mm).
    pub fn size(&self) -> Vec2 {
        self.bounds.1 - self.bounds.0
    }

    /// Hole centres (mm).
    pub fn hole_points(&self) -> Vec<Vec2> {
        self.holes.iter().map(|h| h.1).collect()
    }

    /// Distances between every pair of hole centres (mm), as `A–B 26.48`.
    pub fn centre_distances(&self) -> Vec<(String, f64)> {
        let mut out = Vec::new();
        for (i, (a, p)) in self.holes.iter().enumerate() {
            for (b, q) in &self.holes[i + 1..] {
                out.push((format!("{a}–{b}"), (*q - *p).norm()));
            }
        }
        out
    }
}

/// Why parts could not be laid out.
#[derive(Debug, thiserror::Error)]
pub enum PartsError {
    /// The design does not assemble.
    #[error("{0}")]
    Kinematics(#[from] crate::linkage::kinematics::KinematicsError),
    /// The mass model failed.
    #[error("{0}")]
    Dynamics(#[from] crate::dynamics::DynamicsError),
    /// A part is larger than the sheet, or the settings make no sense.
    #[error("{0}")]
    Layout(String),
}

/// Every moving link of `design` flat, with outlines `width_mm` wide.
pub fn flat_parts(design: &Design, width_mm: f64) -> Result<Vec<Part>, PartsError> {
    let lk = &design.linkage;
    let pos = design.prepare().pose_at_phase(0.0)?;
    let r = 0.5 * width_mm;
    Ok(lk
        .links
        .iter()
        .map(|l| {
            let (o, t) = (pos[l.joints[0]], pos[l.joints[1]]);
            let a = (t - o).angle();
            let (c, s) = (a.cos(), a.sin());
            let local = |p: Vec2| {
                let d = p - o;
                Vec2::new(c * d.x + s * d.y, -s * d.x + c * d.y)
            };
            let holes: Vec<(String, Vec2)> = l
                .joints
                .iter()
                .map(|&j| (lk.joints[j].clone(), local(pos[j])))
                .collect();
            let lo = holes.iter().fold(Vec2::new(f64::INFINITY, f64::INFINITY), |m, h| {
                Vec2::new(m.x.min(h.1.x), m.y.min(h.1.y))
            });
            let hi = holes
                .iter()
                .fold(Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY), |m, h| {
                    Vec2::new(m.x.max(h.1.x), m.y.max(h.1.y))
                });
            Part {
                name: l.name.clone(),
                holes,
                bounds: (lo - Vec2::new(r, r), hi + Vec2::new(r, r)),
            }
        })
        .collect())
}

/// An adjustable length drawn on its part: the hole `at` moves along the line from
/// hole `from` (a slot, or a row of holes), between `lower_mm` and `upper_mm` from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Adjustment {
    /// The adjustable parameter.
    pub param: String,
    /// The part (link name) it is on.
    pub part: String,
    /// The hole that stays put.
    pub from: String,
    /// The hole that moves: a slot or a row of holes replaces it.
    pub at: String,
    /// Nearest and farthest centre distance from `from` (mm).
    pub lower_mm: f64,
    /// Farthest centre distance (mm).
    pub upper_mm: f64,
    /// The centre distances of a row of holes (mm); empty: a slot.
    pub holes_mm: Vec<f64>,
}

/// Smallest web (mm) between two holes of a row; closer holes are cut as a slot.
pub const MIN_ROW_WEB_MM: f64 = 1.0;

/// Whether a row of holes at centre distances `holes_mm` (empty: a slot) of diameter
/// `hole_mm` is cut as one slot: it is a slot, or two of its holes would leave less
/// than [`MIN_ROW_WEB_MM`] between them.
pub fn cut_as_slot(holes_mm: &[f64], hole_mm: f64) -> bool {
    holes_mm.is_empty() || holes_mm.windows(2).any(|w| w[1] - w[0] < hole_mm + MIN_ROW_WEB_MM)
}

/// Change of a parameter (mm) by which [`adjustments`] tells which holes it moves.
const PROBE_MM: f64 = 0.5;

/// Where each of `adjustable` sits on `design`'s parts: the pair of holes on one moving
/// link whose centre distance is the parameter — found by changing it by
/// half a millimetre and seeing which distance follows — and which of the two moves (the
/// one whose distances to the link's other holes change with it). Also the names of
/// the adjustables that are no hole distance on one part (an angle, a ground pivot's
/// place), which a flat part cannot show.
pub fn adjustments(design: &Design, adjustable: &[crate::synthesis::Adjustable]) -> (Vec<Adjustment>, Vec<String>) {
    let (mut found, mut not) = (Vec::new(), Vec::new());
    let Ok(here) = design.prepare().pose_at_phase(0.0) else {
        return (found, adjustable.iter().map(|a| a.name.clone()).collect());
    };
    for a in adjustable {
        match adjustment(design, &here, a) {
            Some(x) => found.push(x),
            None => not.push(a.name.clone()),
        }
    }
    (found, not)
}

/// [`adjustments`] for one adjustable, `here` the design's pose at phase 0.
fn adjustment(design: &Design, here: &[Vec2], a: &crate::synthesis::Adjustable) -> Option<Adjustment> {
    let lk = &design.linkage;
    let id = lk.param_id(&a.name)?;
    if lk.params[id].unit != crate::linkage::model::Unit::Millimetre {
        return None;
    }
    let v = design.values[id];
    let probe = [PROBE_MM, -PROBE_MM].into_iter().find_map(|d| {
        let mut moved = design.clone();
        moved.values[id] = v + d;
        moved.prepare().pose_at_phase(0.0).ok().map(|p| (d, p))
    });
    let (d, there) = probe?;
    let dist = |p: &[Vec2], i: usize, j: usize| (p[i] - p[j]).norm();
    for l in &lk.links {
        for (x, &i) in l.joints.iter().enumerate() {
            for &j in &l.joints[x + 1..] {
                let follows = (dist(here, i, j) - v).abs() < 1e-6 && (dist(&there, i, j) - v - d).abs() < 1e-6;
                if !follows {
                    continue;
                }
                // The hole that moves keeps none of its distances to the others.
                let changes = |k: usize| {
                    l.joints
                        .iter()
                        .filter(|&&o| o != i && o != j)
                        .any(|&o| (dist(here, k, o) - dist(&there, k, o)).abs() > 1e-6)
                };
                let (from, at) = match (changes(i), changes(j)) {
                    (false, _) => (i, j),
                    (true, false) => (j, i),
                    (true, true) => return None,
                };
                return Some(Adjustment {
                    param: a.name.clone(),
                    part: l.name.clone(),
                    from: lk.joints[from].clone(),
                    at: lk.joints[at].clone(),
                    lower_mm: a.lower,
                    upper_mm: a.upper,
                    holes_mm: a.holes(),
                });
            }
        }
    }
    None
}

impl Part {
    /// The centres (mm, in the part's frame) of the nearest and farthest place of
    /// adjustment `adj`'s moving hole; `None` when it is not on this part.
    pub fn adjustment_ends(&self, adj: &Adjustment) -> Option<(Vec2, Vec2)> {
        let hole = |n: &str| self.holes.iter().find(|h| h.0 == n).map(|h| h.1);
        let (o, t) = (hole(&adj.from)?, hole(&adj.at)?);
        let d = t - o;
        let u = (1.0 / d.norm()) * d;
        Some((o + adj.lower_mm * u, o + adj.upper_mm * u))
    }

    /// This part with its outline grown over the range of each of `adj` on it.
    pub fn with_adjustments(&self, adj: &[Adjustment], width_mm: f64) -> Part {
        let r = 0.5 * width_mm;
        let mut p = self.clone();
        for (lo, hi) in adj.iter().filter_map(|a| self.adjustment_ends(a)) {
            for q in [lo, hi] {
                p.bounds.0 = Vec2::new(p.bounds.0.x.min(q.x - r), p.bounds.0.y.min(q.y - r));
                p.bounds.1 = Vec2::new(p.bounds.1.x.max(q.x + r), p.bounds.1.y.max(q.y + r));
            }
        }
        p
    }
}

/// Where each part goes: (sheet index, offset to add to the part's own coordinates).
pub type Placement = (usize, Vec2);

/// Shelf packing: parts by decreasing height, left to right in rows `gap_mm` apart
/// on sheets of `sheet_mm` (width, height); a new sheet when one is full. A part
/// larger than the sheet is an error naming it.
pub fn pack(parts: &[Part], sheet_mm: (f64, f64), gap_mm: f64) -> Result<Vec<Placement>, PartsError> {
    let (w, h) = sheet_mm;
    if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 && gap_mm >= 0.0) {
        return Err(PartsError::Layout(format!("sheet {w} × {h} mm is not usable")));
    }
    for p in parts {
        let s = p.size();
        if s.x + 2.0 * gap_mm > w || s.y + 2.0 * gap_mm > h {
            return Err(PartsError::Layout(format!(
                "part {} is {:.1} × {:.1} mm, larger than the {w} × {h} mm sheet with {gap_mm} mm margins",
                p.name, s.x, s.y
            )));
        }
    }
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by(|&a, &b| parts[b].size().y.total_cmp(&parts[a].size().y).then(a.cmp(&b)));
    let mut out = vec![(0, Vec2::ZERO); parts.len()];
    let (mut sheet, mut x, mut y, mut row_h) = (0, gap_mm, gap_mm, 0.0f64);
    for i in order {
        let s = parts[i].size();
        if x + s.x + gap_mm > w {
            (x, y, row_h) = (gap_mm, y + row_h + gap_mm, 0.0);
        }
        if y + s.y + gap_mm > h {
            (sheet, x, y, row_h) = (sheet + 1, gap_mm, gap_mm, 0.0);
        }
        out[i] = (sheet, Vec2::new(x, y) - parts[i].bounds.0);
        x += s.x + gap_mm;
        row_h = row_h.max(s.y);
    }
    Ok(out)
}

/// Checks the holes a drawing or a bill of materials makes: every named joint exists,
/// every diameter is positive and finite, and every hole is narrower than the links
/// (`width_mm`) it is drilled in. The DXF and the bill of materials both call it, so
/// neither lists a part the other refuses.
pub fn check_holes(design: &Design, width_mm: f64, pin_mm: f64, hole_at: &[(String, f64)]) -> Result<(), PartsError> {
    use crate::text::num;
    let diameter = |d: f64| d.is_finite() && d > 0.0;
    if !(width_mm.is_finite() && width_mm > 0.0 && diameter(pin_mm)) {
        return Err(PartsError::Layout(format!(
            "link width {} mm and pin hole Ø{} mm must be positive",
            num(width_mm),
            num(pin_mm)
        )));
    }
    if pin_mm >= width_mm {
        return Err(PartsError::Layout(format!(
            "the pin hole (Ø{} mm) must be narrower than the links ({} mm wide)",
            num(pin_mm),
            num(width_mm)
        )));
    }
    for (j, d) in hole_at {
        if design.linkage.joint_id(j).is_none() {
            return Err(PartsError::Layout(format!(
                "hole at {j}: {} has no such joint",
                design.name
            )));
        }
        if !diameter(*d) || *d >= width_mm {
            return Err(PartsError::Layout(format!(
                "hole at {j}: Ø{} mm must be a positive diameter narrower than the links ({} mm wide)",
                num(*d),
                num(width_mm)
            )));
        }
    }
    Ok(())
}

/// The bill of materials' columns.
const BOM_COLUMNS: [&str; 9] = [
    "item",
    "name",
    "quantity",
    "hole_centres_mm",
    "outline_width_mm",
    "outline_height_mm",
    "material",
    "thickness_mm",
    "mass_kg",
];

/// The bill of materials as CSV: one row per link (hole-centre distances, outline
/// size, material, thickness, mass from [`MassModel::of_material`] with its bores),
/// then the `hardware`'s pins (one per joint shared by two links or a link and the
/// ground) and bushings (one per hole in a moving link), each row's mass the whole
/// row's. `hole_at` names joints whose holes have another diameter than the bore
/// (bearing seats, counted per diameter, their mass not known here).
pub fn bom_csv(
    design: &Design,
    material: &LinkMaterial,
    hardware: &crate::dynamics::Hardware,
    hole_at: &[(String, f64)],
) -> Result<String, PartsError> {
    check_holes(design, material.width_mm, hardware.bore_mm, hole_at)?;
    let pin_mm = hardware.pin_diameter_mm;
    let bore_mm = hardware.bore_mm;
    let parts = flat_parts(design, material.width_mm)?;
    let mass = MassModel::of_material(&design.linkage, &design.prepare(), material, hardware, None)?;
    let mut t = crate::text::CsvTable::new(BOM_COLUMNS);
    for p in &parts {
        let m = mass
            .elements
            .iter()
            .find(|e| e.name == format!("link {}", p.name))
            .map_or(0.0, |e| e.mass_kg);
        let centres: Vec<String> = p
            .centre_distances()
            .iter()
            .map(|(n, d)| format!("{n} {d:.2}"))
            .collect();
        let size = p.size();
        t.row([
            "link".to_string(),
            p.name.clone(),
            "1".into(),
            centres.join("; "),
            format!("{:.1}", size.x),
            format!("{:.1}", size.y),
            material.name.clone(),
            material.thickness_mm.to_string(),
            format!("{m:.4}"),
        ]);
    }
    let lk = &design.linkage;
    let pins = (0..lk.joints.len())
        .filter(|&j| {
            let links = lk.links.iter().filter(|l| l.joints.contains(&j)).count();
            links >= 2 || (links == 1 && lk.ground_joints.contains(&j))
        })
        .count();
    let other = |item: &str, name: String, n: usize, material: &str, kg: Option<f64>| {
        [
            item.to_string(),
            name,
            n.to_string(),
            String::new(),
            String::new(),
            String::new(),
            material.into(),
            String::new(),
            kg.map_or(String::new(), |kg| format!("{:.4}", kg * n as f64)),
        ]
    };
    t.row(other(
        "pin",
        format!("Ø{pin_mm} mm shoulder pin"),
        pins,
        "steel",
        Some(hardware.pin_kg),
    ));
    // Holes by diameter: bushings in the bore, bearings at any other.
    let mut by_size: Vec<(f64, usize)> = Vec::new();
    for (joint, _) in parts.iter().flat_map(|p| &p.holes) {
        let d = hole_at.iter().find(|h| &h.0 == joint).map_or(bore_mm, |h| h.1);
        match by_size.iter_mut().find(|b| b.0 == d) {
            Some(b) => b.1 += 1,
            None => by_size.push((d, 1)),
        }
    }
    by_size.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (d, n) in by_size {
        let (name, kg) = if d == bore_mm {
            (format!("Ø{pin_mm}/{d} mm flanged bushing"), Some(hardware.bushing_kg))
        } else {
            (format!("Ø{d} mm bearing seat"), None)
        };
        t.row(other("bearing", name, n, "", kg));
    }
    Ok(t.finish())
}

/// Rows appended to a bill of materials ([`bom_csv`], same columns) for a machine that
/// adjusts between gaits: each adjustable parameter (`adjustable`: its range and hole
/// pitch, with the number of holes), then each gait's setting of every per-gait
/// parameter (`setting`: the gait, the parameter and its value in mm, or degrees for an
/// angle such as the crank's start). A row of holes too close to leave a web between
/// them is listed as cut as one slot ([`cut_as_slot`]), as the drawing cuts it: holes
/// of diameter `hole_mm`, or the one `hole_at` gives the joint that moves.
pub fn bom_settings_rows(
    bom: &str,
    design: &Design,
    adjustable: &[crate::synthesis::Adjustable],
    report: &crate::study::SetReport,
    hole_mm: f64,
    hole_at: &[(String, f64)],
) -> String {
    let (moving, _) = adjustments(design, adjustable);
    let bore = |name: &str| {
        moving
            .iter()
            .find(|m| m.param == name)
            .and_then(|m| hole_at.iter().find(|h| h.0 == m.at))
            .map_or(hole_mm, |h| h.1)
    };
    let mut t = crate::text::CsvTable::new(BOM_COLUMNS);
    let row = |item: &str, name: String, n: String, value: String| {
        [
            item.to_string(),
            name,
            n,
            value,
            String::new(),
            String::new(),
            String::new(),
            String::new(),
            String::new(),
        ]
    };
    for a in adjustable {
        let (kind, n) = match a.step {
            Some(s) if cut_as_slot(&a.holes(), bore(&a.name)) => (
                format!(
                    "row of holes every {} mm, cut as one slot (Ø{} mm holes would overlap)",
                    crate::text::num(s),
                    crate::text::num(bore(&a.name))
                ),
                a.hole_count(),
            ),
            Some(s) => (format!("row of holes every {} mm", crate::text::num(s)), a.hole_count()),
            None => ("slot".to_string(), 1),
        };
        t.row(row(
            "adjustable",
            format!(
                "{} {} … {} mm, {kind}",
                a.name,
                crate::text::num(a.lower),
                crate::text::num(a.upper)
            ),
            n.to_string(),
            String::new(),
        ));
    }
    let lk = &design.linkage;
    for g in &report.gaits {
        for (name, v) in &g.settings {
            let angle = lk
                .param_id(name)
                .is_some_and(|i| lk.params[i].unit == crate::linkage::model::Unit::Radian);
            let (v, unit) = if angle { (v.to_degrees(), "deg") } else { (*v, "mm") };
            t.row(row(
                "setting",
                format!("{}: {name} ({unit})", g.name),
                String::new(),
                format!("{v:.2}"),
            ));
        }
    }
    // The new rows without their header, after the bill's own rows.
    let rows = t.finish();
    let body = rows.split_once('\n').map_or("", |(_, b)| b);
    format!("{bom}{body}")
}

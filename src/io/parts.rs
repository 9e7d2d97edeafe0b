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
/// angle such as the crank's start).
pub fn bom_settings_rows(
    bom: &str,
    design: &Design,
    adjustable: &[crate::synthesis::Adjustable],
    report: &crate::study::SetReport,
) -> String {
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
            Some(s) => (
                format!("row of holes every {} mm", crate::text::num(s)),
                ((a.upper - a.lower) / s + 1e-9).floor() as usize + 1,
            ),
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

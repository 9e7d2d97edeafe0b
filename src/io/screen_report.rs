//! An atlas screen's outputs: the ranking as CSV and JSON, the machine to build (its
//! project, drawing, DXF parts and bill of materials), one project file per best
//! machine, one design file per ranked leg, and the HTML report: the machine to build
//! against the study's design, the best machine per class, the seed spread of the
//! cut-group legs, the best machines' fronts and the ranking. Every output is a
//! function of the leg files only (no times; the DXF's creation date aside), so a
//! merged screen writes exactly what one run writes.

use super::schematic::{Style, svg, xml_escape};
use super::screen_folder::{ScreenDir, ScreenDirError};
use crate::files::write_atomic;
use crate::screen::{LegResult, MachineToBuild, best_per_class, change_percent, leg_design};
use std::fmt::Write as _;

/// The ranking's columns (lengths in mm, angles in deg, J in rad², energy in J, torque
/// in N·m, mass in kg): the leg, its J stage's best design, then its best machine.
const COLUMNS: [&str; 24] = [
    "rank",
    "leg",
    "links",
    "needs",
    "groups",
    "modes",
    "modes_assembled",
    "mode",
    "feasible",
    "objective_j",
    "energy_j",
    "peak_torque_nm",
    "min_transmission_deg",
    "footprint_w_mm",
    "footprint_h_mm",
    "moving_mass_kg",
    "evaluations",
    "seed_j_min",
    "seed_j_max",
    "machine_front",
    "machine_energy_j",
    "machine_peak_torque_nm",
    "machine_objective_j",
    "machine_min_transmission_deg",
];

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or(String::new(), |v| format!("{v:.decimals$}"))
}

/// The ranking as CSV, one row per leg, best machine first.
pub fn ranking_csv(ranked: &[LegResult]) -> String {
    let mut t = crate::text::CsvTable::new(COLUMNS);
    for (i, l) in ranked.iter().enumerate() {
        let b = l.best.as_ref();
        let f = b.and_then(|b| b.figures.as_ref());
        let m = l.machine();
        let spread = l.seed_spread();
        t.row([
            (i + 1).to_string(),
            l.id.clone(),
            l.links.to_string(),
            l.needs.clone(),
            l.groups.join(" "),
            l.modes.to_string(),
            l.assembled.len().to_string(),
            b.map_or(String::new(), |b| b.mode.clone()),
            b.is_some_and(|b| b.feasible).to_string(),
            opt(b.and_then(|b| b.objective_j), 6),
            opt(f.map(|f| f.energy_j), 4),
            opt(f.map(|f| f.peak_torque_nm), 4),
            opt(f.and_then(|f| f.min_transmission_deg), 2),
            opt(f.map(|f| f.footprint_mm[0]), 1),
            opt(f.map(|f| f.footprint_mm[1]), 1),
            opt(f.map(|f| f.mass_kg), 3),
            l.evaluations.to_string(),
            opt(spread.map(|s| s.0), 6),
            opt(spread.map(|s| s.1), 6),
            l.machines.as_ref().map_or(String::new(), |m| m.front.len().to_string()),
            opt(m.map(|m| m.energy_j), 4),
            opt(m.map(|m| m.peak_torque_nm), 4),
            opt(m.map(|m| m.objective_j), 6),
            opt(m.map(|m| m.min_transmission_deg), 2),
        ]);
    }
    t.finish()
}

impl ScreenDir {
    /// Writes the ranking, the machine to build, the best machines' project files,
    /// every leg's design and the report; returns the machine to build.
    pub(super) fn write_outputs(&self, ranked: &[LegResult]) -> Result<Option<MachineToBuild>, ScreenDirError> {
        let build = MachineToBuild::of(ranked, &self.doc)?;
        write_atomic(&self.dir.join("ranking.csv"), ranking_csv(ranked).as_bytes())?;
        let mut json = serde_json::json!({ "ranking": ranked, "machine_to_build": build });
        // Times vary from run to run; the ranking is what the results are.
        if let Some(items) = json["ranking"].as_array_mut() {
            items.iter_mut().filter_map(|i| i.as_object_mut()).for_each(|o| {
                o.remove("seconds");
            });
        }
        let text = serde_json::to_string_pretty(&json).unwrap_or_default() + "\n";
        write_atomic(&self.dir.join("ranking.json"), text.as_bytes())?;
        self.write_survivors(ranked)?;
        if let Some(b) = &build {
            self.write_machine(b)?;
        }
        self.write_designs(ranked)?;
        write_atomic(
            &self.dir.join("report.html"),
            report_html(self, ranked, build.as_ref()).as_bytes(),
        )?;
        Ok(build)
    }

    /// The best machines (the first [`crate::screen::ScreenSettings::survivors`] legs
    /// with one) as project files `survivors/NN-ID.exoproj`.
    fn write_survivors(&self, ranked: &[LegResult]) -> Result<(), ScreenDirError> {
        let folder = self.dir.join("survivors");
        make_dir(&folder)?;
        let best = ranked.iter().filter(|l| l.machine().is_some());
        for (k, leg) in best.take(self.settings.survivors).enumerate() {
            let (Some(b), Some(m)) = (&leg.best, leg.machine()) else {
                continue;
            };
            let id = leg.id.parse().map_err(|e: String| ScreenDirError::Study(e))?;
            let mut doc = self.doc.clone();
            doc.design = leg_design(id, &b.mode, m.values.clone())?;
            doc.design.name = format!("atlas leg {} mode {} (machine {}, co-designed)", leg.id, b.mode, k + 1);
            let path = folder.join(format!("{:02}-{}.exoproj", k + 1, leg.id));
            super::project::save(&doc, &path).map_err(|e| ScreenDirError::Study(e.to_string()))?;
        }
        Ok(())
    }

    /// The machine to build in `machine/`: its project file, its drawing at heel
    /// strike (SVG), its parts for cutting (DXF) and its bill of materials (CSV).
    fn write_machine(&self, b: &MachineToBuild) -> Result<(), ScreenDirError> {
        use crate::io::export::{DxfOptions, drawing_svg, dxf};
        let folder = self.dir.join("machine");
        make_dir(&folder)?;
        let id = b.id.parse().map_err(|e: String| ScreenDirError::Study(e))?;
        let mut doc = self.doc.clone();
        doc.design = leg_design(id, &b.mode, b.values.clone())?;
        doc.design.name = format!("atlas leg {} mode {} (the machine to build)", b.id, b.mode);
        let design = &doc.design;
        let failed = |what: &str, e: String| ScreenDirError::Study(format!("the machine to build's {what}: {e}"));
        let hardware = &self.doc.settings.hardware;
        let svg = drawing_svg(design, 0.0).map_err(|e| failed("drawing", e.to_string()))?;
        let options = DxfOptions {
            hole_diameter_mm: hardware.bore_mm,
            ..DxfOptions::default()
        };
        let parts = dxf(design, 0.0, &options).map_err(|e| failed("parts", e.to_string()))?;
        let bom = crate::io::parts::bom_csv(design, &crate::dynamics::LinkMaterial::default(), hardware, &[])
            .map_err(|e| failed("bill of materials", e.to_string()))?;
        write_atomic(&folder.join("drawing.svg"), svg.as_bytes())?;
        write_atomic(&folder.join("parts.dxf"), &parts)?;
        write_atomic(&folder.join("bom.csv"), bom.as_bytes())?;
        super::project::save(&doc, &folder.join("machine.exoproj")).map_err(|e| failed("project", e.to_string()))?;
        Ok(())
    }

    /// Every ranked leg's synthesised design as a design file `designs/ID.json`, for
    /// `analyze`, `dynamics`, `synth --design` and the app.
    fn write_designs(&self, ranked: &[LegResult]) -> Result<(), ScreenDirError> {
        let folder = self.dir.join("designs");
        make_dir(&folder)?;
        for (k, leg) in ranked.iter().enumerate() {
            let Some(best) = &leg.best else { continue };
            let id = leg.id.parse().map_err(|e: String| ScreenDirError::Study(e))?;
            let mut design = leg_design(id, &best.mode, best.values.clone())?;
            design.name = format!("atlas leg {} mode {} (screen rank {})", leg.id, best.mode, k + 1);
            write_atomic(&folder.join(format!("{}.json", leg.id)), design.to_json().as_bytes())?;
        }
        Ok(())
    }
}

fn make_dir(folder: &std::path::Path) -> Result<(), ScreenDirError> {
    std::fs::create_dir_all(folder).map_err(|e| {
        ScreenDirError::File(crate::files::FileError::Io {
            path: folder.to_path_buf(),
            error: e,
        })
    })
}

/// A small drawing of a leg's best design at heel strike, or a note why there is none.
fn thumbnail(leg: &LegResult) -> String {
    let Some(b) = &leg.best else {
        return "<em>no assembling dimensions found</em>".into();
    };
    let style = Style {
        width: 180.0,
        height: 140.0,
        labels: false,
    };
    leg.id
        .parse()
        .map_err(|e: String| e)
        .and_then(|id| leg_design(id, &b.mode, b.values.clone()).map_err(|e| e.to_string()))
        .and_then(|d| svg(&d.linkage, &d.values, 0.0, "", "", &style))
        .unwrap_or_else(|e| format!("<em>{}</em>", xml_escape(&e)))
}

/// Round tick values spanning `[lo, hi]` (about five).
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Decimals that show `step` apart values as different.
fn decimals_for(step: f64) -> usize {
    (-step.log10().floor()).clamp(0.0, 6.0) as usize
}

/// A labelled scatter plot of a front: axes with round ticks and their names and
/// units, the front's designs, the leg's best machine ringed and the study's design
/// (same model) marked in red.
struct Plot<'a> {
    points: Vec<(f64, f64)>,
    best: Option<(f64, f64)>,
    reference: Option<(f64, f64)>,
    x_label: &'a str,
    y_label: &'a str,
}

impl Plot<'_> {
    fn svg(&self) -> String {
        let (w, h, left, bottom, top, right) = (380.0, 260.0, 62.0, 42.0, 14.0, 14.0);
        let all: Vec<(f64, f64)> = self.points.iter().copied().chain(self.reference).collect();
        if all.is_empty() {
            return String::new();
        }
        let range = |f: fn(&(f64, f64)) -> f64| {
            let lo = all.iter().map(f).fold(f64::INFINITY, f64::min);
            let hi = all.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
            let pad = ((hi - lo) * 0.08).max(hi.abs().max(1e-9) * 0.02);
            (lo - pad, hi + pad)
        };
        let ((x0, x1), (y0, y1)) = (range(|p| p.0), range(|p| p.1));
        let sx = |x: f64| left + (w - left - right) * (x - x0) / (x1 - x0);
        let sy = |y: f64| h - bottom - (h - bottom - top) * (y - y0) / (y1 - y0);
        let mut o = format!(
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="11"><rect width="100%" height="100%" fill="#fff"/><line x1="{left}" y1="{b}" x2="{r}" y2="{b}" stroke="#444"/><line x1="{left}" y1="{top}" x2="{left}" y2="{b}" stroke="#444"/>"##,
            b = h - bottom,
            r = w - right
        );
        let xt = ticks(x0, x1);
        let xd = decimals_for(xt.get(1).map_or(1.0, |t| t - xt[0]));
        for t in &xt {
            let _ = write!(
                o,
                r##"<line x1="{x:.1}" y1="{b}" x2="{x:.1}" y2="{b2}" stroke="#444"/><text x="{x:.1}" y="{ty}" text-anchor="middle">{t:.xd$}</text>"##,
                x = sx(*t),
                b = h - bottom,
                b2 = h - bottom + 4.0,
                ty = h - bottom + 15.0
            );
        }
        let yt = ticks(y0, y1);
        let yd = decimals_for(yt.get(1).map_or(1.0, |t| t - yt[0]));
        for t in &yt {
            let _ = write!(
                o,
                r##"<line x1="{l2}" y1="{y:.1}" x2="{left}" y2="{y:.1}" stroke="#444"/><text x="{tx}" y="{y4:.1}" text-anchor="end">{t:.yd$}</text>"##,
                l2 = left - 4.0,
                y = sy(*t),
                y4 = sy(*t) + 4.0,
                tx = left - 6.0
            );
        }
        let _ = write!(
            o,
            r##"<text x="{cx}" y="{by}" text-anchor="middle">{}</text><text x="12" y="{cy}" text-anchor="middle" transform="rotate(-90 12 {cy})">{}</text>"##,
            xml_escape(self.x_label),
            xml_escape(self.y_label),
            cx = left + (w - left - right) / 2.0,
            by = h - 6.0,
            cy = top + (h - bottom - top) / 2.0
        );
        for &(x, y) in &self.points {
            let _ = write!(
                o,
                r##"<circle cx="{:.1}" cy="{:.1}" r="3" fill="#1f77b4"/>"##,
                sx(x),
                sy(y)
            );
        }
        if let Some((x, y)) = self.best {
            let _ = write!(
                o,
                r##"<circle cx="{:.1}" cy="{:.1}" r="7" fill="none" stroke="#2ca02c" stroke-width="2"/><text x="{:.1}" y="{:.1}" fill="#2ca02c">best machine</text>"##,
                sx(x),
                sy(y),
                sx(x) + 9.0,
                sy(y) + 14.0
            );
        }
        if let Some((x, y)) = self.reference {
            let _ = write!(
                o,
                r##"<rect x="{:.1}" y="{:.1}" width="8" height="8" fill="#d62728"/><text x="{:.1}" y="{:.1}" fill="#d62728" text-anchor="end">study's design (same model)</text>"##,
                sx(x) - 4.0,
                sy(y) - 4.0,
                sx(x) - 6.0,
                sy(y) - 6.0
            );
        }
        o + "</svg>"
    }
}

/// A leg's front in two plots: J against energy, and peak torque against energy.
fn front_plots(leg: &LegResult, reference: Option<&crate::screen::MachineFigures>) -> String {
    let Some(m) = &leg.machines else {
        return String::new();
    };
    let best = m.best();
    let j = Plot {
        points: m.front.iter().map(|p| (p.energy_j, p.objective_j)).collect(),
        best: best.map(|b| (b.energy_j, b.objective_j)),
        reference: reference.map(|r| (r.energy_j, r.objective_j)),
        x_label: "motor energy per cycle (J)",
        y_label: "J, gait tracking error (rad²)",
    };
    let t = Plot {
        points: m.front.iter().map(|p| (p.energy_j, p.peak_torque_nm)).collect(),
        best: best.map(|b| (b.energy_j, b.peak_torque_nm)),
        reference: reference.map(|r| (r.energy_j, r.peak_torque_nm)),
        x_label: "motor energy per cycle (J)",
        y_label: "peak motor torque (N·m)",
    };
    j.svg() + &t.svg()
}

/// The change from `r` to `v` (%), or nothing where either is missing.
fn change(v: Option<f64>, r: Option<f64>) -> String {
    match (v, r) {
        (Some(v), Some(r)) if r != 0.0 => format!("{:+.1} %", change_percent(v, r)),
        _ => String::new(),
    }
}

/// `v` with `d` decimals and its change from `r` (%), as two table cells.
fn with_change(v: Option<f64>, r: Option<f64>, d: usize) -> String {
    format!("<td>{}</td><td>{}</td>", opt(v, d), change(v, r))
}

/// The report's opening: the machine to build against the study's design in the same
/// model and against the prototype's measured figures.
fn build_section(b: Option<&MachineToBuild>, ranked: &[LegResult]) -> String {
    let Some(b) = b else {
        let passed = ranked.iter().filter(|l| l.machines.is_some()).count();
        return format!(
            "<h2>The machine to build</h2><p>None: {passed} of {} legs passed the J stage (a feasible design with J no worse than the study's design's) and no co-design of theirs met the machine limits (footprint within the study's design's, every group's transmission and hole spacing within the study's limits).</p>\n",
            ranked.len()
        );
    };
    let (f, r) = (&b.figures, &b.reference);
    let drawing =
        b.id.parse()
            .map_err(|e: String| e)
            .and_then(|id| leg_design(id, &b.mode, b.values.clone()).map_err(|e| e.to_string()))
            .and_then(|d| {
                let style = Style {
                    width: 420.0,
                    height: 320.0,
                    labels: true,
                };
                svg(
                    &d.linkage,
                    &d.values,
                    0.0,
                    &format!("leg {} mode {}", b.id, b.mode),
                    "at heel strike",
                    &style,
                )
            })
            .unwrap_or_else(|e| format!("<em>{}</em>", xml_escape(&e)));
    let t72 = b.table_7_2.as_ref();
    // Each figure: this machine, the study's design in the same model and the change,
    // then (for D112) the prototype's measured figure and the change from it.
    let row = |name: &str, v: Option<f64>, rv: Option<f64>, pv: Option<f64>, d: usize| {
        let prototype = if t72.is_some() {
            format!("<td>{}</td><td>{}</td>", opt(pv, d), change(v, pv))
        } else {
            String::new()
        };
        format!(
            "<tr><td>{name}</td><td>{}</td><td>{}</td><td>{}</td>{prototype}</tr>",
            opt(v, d),
            opt(rv, d),
            change(v, rv)
        )
    };
    let mut o = format!(
        "<h2>The machine to build: leg {} ({}), mode {}</h2>\n{drawing}\n<table><tr><th>figure</th><th>this machine</th><th>the study's design, same model ({})</th><th>change</th>{}</tr>\n",
        xml_escape(&b.id),
        xml_escape(&b.needs),
        xml_escape(&b.mode),
        xml_escape(&b.reference_name),
        if t72.is_some() {
            "<th>the prototype's measured masses (thesis Table 7.2, the thesis's subject)</th><th>change</th>"
        } else {
            ""
        }
    );
    let rows = [
        row("J (rad²)", Some(f.objective_j), Some(r.objective_j), None, 5),
        row(
            "motor energy per cycle (J)",
            Some(f.energy_j),
            Some(r.energy_j),
            t72.map(|p| p.energy_j),
            3,
        ),
        row(
            "peak motor torque (N·m)",
            Some(f.peak_torque_nm),
            Some(r.peak_torque_nm),
            t72.map(|p| p.peak_torque_nm),
            3,
        ),
        row(
            "energy with optimal springs at hip and knee (J)",
            f.springs_energy_j,
            r.springs_energy_j,
            None,
            3,
        ),
        row(
            "peak torque with those springs (N·m)",
            f.springs_peak_torque_nm,
            r.springs_peak_torque_nm,
            None,
            3,
        ),
        row(
            "worst transmission angle, every group (°)",
            f.min_transmission_deg,
            r.min_transmission_deg,
            None,
            1,
        ),
        row(
            "footprint width (mm)",
            Some(f.footprint_mm[0]),
            Some(r.footprint_mm[0]),
            None,
            0,
        ),
        row(
            "footprint height (mm)",
            Some(f.footprint_mm[1]),
            Some(r.footprint_mm[1]),
            None,
            0,
        ),
        row("moving mass (kg)", Some(f.mass_kg), Some(r.mass_kg), None, 3),
    ];
    for r in rows {
        o.push_str(&r);
        o.push('\n');
    }
    o.push_str("</table>");
    o.push_str("<p>Files: <code>machine/machine.exoproj</code> (open in exolink), <code>machine/drawing.svg</code>, <code>machine/parts.dxf</code> (parts to cut), <code>machine/bom.csv</code> (bill of materials).</p>\n");
    o
}

/// The last cells of a leg's row in the report's tables: its best machine's J,
/// transmission and footprint, and why it has no machine where it has none.
fn machine_tail(l: &LegResult) -> String {
    let m = l.machine();
    format!(
        "<td>{}</td><td>{}</td><td>{}</td><td>{}</td>",
        opt(m.map(|m| m.objective_j), 5),
        opt(m.map(|m| m.min_transmission_deg), 1),
        m.map_or(String::new(), |m| format!(
            "{:.0}×{:.0}",
            m.footprint_mm[0], m.footprint_mm[1]
        )),
        xml_escape(l.machine_note.as_deref().unwrap_or(""))
    )
}

/// The best machine of each class of leg, against the study's design.
fn class_section(ranked: &[LegResult], reference: Option<&crate::screen::MachineFigures>) -> String {
    let mut o = String::from(
        "<h2>The best machine per class</h2><table><tr><th>class</th><th>leg</th><th>rank</th><th>energy (J)</th><th>change</th><th>peak torque (N·m)</th><th>change</th><th>J (rad²)</th><th>transmission (°)</th><th>footprint (mm)</th><th>note</th></tr>\n",
    );
    for l in best_per_class(ranked) {
        let rank = ranked.iter().position(|x| x.id == l.id).map_or(0, |i| i + 1);
        let m = l.machine();
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td>{}</td><td>{rank}</td>{}{}{}</tr>",
            xml_escape(&l.needs),
            xml_escape(&l.id),
            with_change(m.map(|m| m.energy_j), reference.map(|r| r.energy_j), 3),
            with_change(m.map(|m| m.peak_torque_nm), reference.map(|r| r.peak_torque_nm), 3),
            machine_tail(l)
        );
    }
    o + "</table>\n"
}

/// The J of each J stage of the cut-group legs, and their spread.
fn seed_section(ranked: &[LegResult]) -> String {
    let legs: Vec<&LegResult> = ranked.iter().filter(|l| !l.seed_runs.is_empty()).collect();
    if legs.is_empty() {
        return String::new();
    }
    let mut o = String::from(
        "<h2>Seed spread of the cut-group legs</h2><p>Each leg with a triad or four-loop group ran its J stage from several unrelated seeds; the best is kept.</p><table><tr><th>leg</th><th>needs</th><th>J of each seed (rad²)</th><th>least</th><th>largest</th></tr>\n",
    );
    for l in legs {
        let each: Vec<String> = l
            .seed_runs
            .iter()
            .map(|r| {
                r.objective_j.map_or("does not close".into(), |j| {
                    format!("{j:.5}{}", if r.feasible { "" } else { " (infeasible)" })
                })
            })
            .collect();
        let spread = l.seed_spread();
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            xml_escape(&l.id),
            xml_escape(&l.needs),
            each.join(", "),
            opt(spread.map(|s| s.0), 5),
            opt(spread.map(|s| s.1), 5)
        );
    }
    o + "</table>\n"
}

/// The HTML report: the machine to build, the best per class, the seed spread, the
/// best machines' fronts, the ranking with thumbnails.
fn report_html(dir: &ScreenDir, ranked: &[LegResult], build: Option<&MachineToBuild>) -> String {
    let s = &dir.settings;
    let mut o = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>exolink atlas screen</title><style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 6px;font-size:13px}svg{margin:4px}</style></head><body>\n<h1>Atlas screen</h1>\n",
    );
    o.push_str(&build_section(build, ranked));
    let reference = build.map(|b| &b.reference);
    let _ = writeln!(
        o,
        "<h2>How it was screened</h2><p>{} legs of {} links on the study's gait ({}); seed {}. J stage: population {}, first round {} generations (×{} per halving round), {} random poses per mode, {} polish evaluations; {} J stages from unrelated seeds for a leg with a cut group. Every leg whose best design is feasible with J no worse than the study's design's is co-designed ({} × {} generations) under the machine limits: J no worse and footprint within the study's design's, the study's transmission limit on every Assur group and its hole spacing. Legs rank by their best machine: the least energy, peak torque on ties.</p>",
        ranked.len(),
        s.links.iter().map(usize::to_string).collect::<Vec<_>>().join(" and "),
        xml_escape(&dir.doc.gait.gait.source),
        s.seed,
        s.population,
        s.generations,
        crate::screen::ETA,
        s.poses,
        s.polish,
        s.seeds,
        s.codesign_population,
        s.codesign_generations
    );
    o.push_str(&class_section(ranked, reference));
    o.push_str("<h2>The best machines' fronts</h2>\n");
    for (k, l) in ranked
        .iter()
        .filter(|l| l.machine().is_some())
        .take(s.survivors)
        .enumerate()
    {
        let _ = writeln!(
            o,
            "<h3>{}. leg {} ({})</h3><p>{} designs on its front; project file <code>survivors/{:02}-{}.exoproj</code>.</p>{}",
            k + 1,
            xml_escape(&l.id),
            xml_escape(&l.needs),
            l.machines.as_ref().map_or(0, |m| m.front.len()),
            k + 1,
            xml_escape(&l.id),
            front_plots(l, reference)
        );
    }
    o.push_str(&seed_section(ranked));
    o.push_str(&ranking_table(ranked));
    o + "</body></html>\n"
}

/// Every leg, best machine first, with its J stage's design and its best machine.
fn ranking_table(ranked: &[LegResult]) -> String {
    let mut o = String::from(
        "<h2>Ranking</h2><table><tr><th>rank</th><th>leg</th><th>drawing</th><th>needs</th><th>mode</th><th>J stage: J (rad²)</th><th>machine: energy (J)</th><th>peak torque (N·m)</th><th>J (rad²)</th><th>transmission (°)</th><th>footprint (mm)</th><th>note</th></tr>\n",
    );
    for (i, l) in ranked.iter().enumerate() {
        let b = l.best.as_ref();
        let m = l.machine();
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}{}</td><td>{}</td><td>{}</td>{}</tr>",
            i + 1,
            xml_escape(&l.id),
            thumbnail(l),
            xml_escape(&l.needs),
            b.map_or(String::new(), |b| b.mode.clone()),
            opt(b.and_then(|b| b.objective_j), 5),
            if b.is_some_and(|b| b.feasible) {
                ""
            } else {
                " (infeasible)"
            },
            opt(m.map(|m| m.energy_j), 3),
            opt(m.map(|m| m.peak_torque_nm), 3),
            machine_tail(l)
        );
    }
    o + "</table>\n"
}

//! An atlas screen's outputs: the ranking as CSV and JSON, one project file per
//! survivor, one design file per ranked leg, and the HTML report with a thumbnail of every ranked leg and the front of
//! every survivor. Every output is a function of the leg and survivor files only (no
//! times), so a merged screen writes exactly what one run writes.

use super::schematic::{Style, svg, xml_escape};
use super::screen::{ScreenDir, ScreenDirError};
use crate::files::write_atomic;
use crate::screen::{LegResult, SurvivorResult, leg_design};
use std::fmt::Write as _;

/// The ranking's columns (lengths in mm, angles in deg, J in rad², energy in J, torque
/// in N·m, mass in kg).
const COLUMNS: [&str; 21] = [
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
    "codesign",
    "codesign_front",
    "codesign_least_energy_j",
    "codesign_least_energy_design_j",
];

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or(String::new(), |v| format!("{v:.decimals$}"))
}

/// The ranking as CSV, one row per leg, best first.
pub fn ranking_csv(ranked: &[LegResult], survivors: &[SurvivorResult]) -> String {
    let mut t = crate::text::CsvTable::new(COLUMNS);
    for (i, l) in ranked.iter().enumerate() {
        let b = l.best.as_ref();
        let f = b.and_then(|b| b.figures.as_ref());
        let s = survivors.iter().find(|s| s.id == l.id);
        let pick = s.and_then(SurvivorResult::picked);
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
            s.map_or(String::new(), |s| {
                if s.front.is_empty() {
                    "none found".into()
                } else if s.dominates_reference {
                    "dominates the study's design".into()
                } else {
                    "plain front".into()
                }
            }),
            s.map_or(String::new(), |s| s.front.len().to_string()),
            opt(pick.map(|p| p.energy_j), 4),
            opt(pick.map(|p| p.objective_j), 6),
        ]);
    }
    t.finish()
}

impl ScreenDir {
    /// Writes the ranking, the survivors' project files and the report.
    pub(super) fn write_outputs(&self, ranked: &[LegResult], co: &[SurvivorResult]) -> Result<(), ScreenDirError> {
        write_atomic(&self.dir.join("ranking.csv"), ranking_csv(ranked, co).as_bytes())?;
        let mut json = serde_json::json!({ "ranking": ranked, "survivors": co });
        // Times vary from run to run; the ranking is what the results are.
        for list in ["ranking", "survivors"] {
            if let Some(items) = json[list].as_array_mut() {
                items.iter_mut().filter_map(|i| i.as_object_mut()).for_each(|o| {
                    o.remove("seconds");
                });
            }
        }
        let text = serde_json::to_string_pretty(&json).unwrap_or_default() + "\n";
        write_atomic(&self.dir.join("ranking.json"), text.as_bytes())?;
        let folder = self.dir.join("survivors");
        std::fs::create_dir_all(&folder).map_err(|e| crate::files::FileError::Io {
            path: folder.clone(),
            error: e,
        })?;
        for (k, s) in co.iter().enumerate() {
            let Some(leg) = ranked.iter().find(|l| l.id == s.id) else {
                continue;
            };
            let Some(best) = &leg.best else { continue };
            let values = s.picked().map_or_else(|| best.values.clone(), |p| p.values.clone());
            let id = leg.id.parse().map_err(|e: String| ScreenDirError::Study(e))?;
            let mut design = leg_design(id, &best.mode, values)?;
            design.name = format!("atlas leg {} mode {} (screen survivor {})", leg.id, best.mode, k + 1);
            let mut doc = self.doc.clone();
            doc.design = design;
            let path = folder.join(format!("{:02}-{}.exoproj", k + 1, leg.id));
            super::project::save(&doc, &path).map_err(|e| ScreenDirError::Study(e.to_string()))?;
        }
        self.write_designs(ranked)?;
        write_atomic(&self.dir.join("report.html"), report_html(self, ranked, co).as_bytes())?;
        Ok(())
    }

    /// Every ranked leg's synthesised design as a design file `designs/ID.json`, for
    /// `analyze`, `dynamics`, `synth --design` and the app.
    fn write_designs(&self, ranked: &[LegResult]) -> Result<(), ScreenDirError> {
        let folder = self.dir.join("designs");
        std::fs::create_dir_all(&folder).map_err(|e| crate::files::FileError::Io {
            path: folder.clone(),
            error: e,
        })?;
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

/// A survivor's front: J against motor energy, the study's design marked.
fn front_svg(s: &SurvivorResult, reference: Option<(f64, f64)>) -> String {
    let (w, h, m) = (360.0, 240.0, 40.0);
    let pts: Vec<(f64, f64)> = s
        .front
        .iter()
        .map(|p| (p.objective_j, p.energy_j))
        .chain(reference)
        .collect();
    if pts.is_empty() {
        return String::new();
    }
    let lo = |f: fn(&(f64, f64)) -> f64| pts.iter().map(f).fold(f64::INFINITY, f64::min);
    let hi = |f: fn(&(f64, f64)) -> f64| pts.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1, y0, y1) = (lo(|p| p.0), hi(|p| p.0), lo(|p| p.1), hi(|p| p.1));
    let sx = |x: f64| m + (w - 1.5 * m) * (x - x0) / (x1 - x0).max(1e-12);
    let sy = |y: f64| h - m - (h - 1.5 * m) * (y - y0) / (y1 - y0).max(1e-12);
    let mut o = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="11">"#
    );
    let _ = write!(
        o,
        r##"<rect width="100%" height="100%" fill="#fff"/><line x1="{m}" y1="{b}" x2="{r}" y2="{b}" stroke="#444"/><line x1="{m}" y1="{t}" x2="{m}" y2="{b}" stroke="#444"/><text x="{cx}" y="{ty}" text-anchor="middle">J (rad²) {x0:.4}–{x1:.4}</text><text x="4" y="14">energy (J) {y0:.2}–{y1:.2}</text>"##,
        b = h - m,
        r = w - m / 2.0,
        t = m / 2.0,
        cx = w / 2.0,
        ty = h - 8.0
    );
    for p in &s.front {
        let _ = write!(
            o,
            r##"<circle cx="{:.1}" cy="{:.1}" r="3" fill="#1f77b4"/>"##,
            sx(p.objective_j),
            sy(p.energy_j)
        );
    }
    if let Some((x, y)) = reference {
        let _ = write!(
            o,
            r##"<rect x="{:.1}" y="{:.1}" width="8" height="8" fill="#d62728"/><text x="{:.1}" y="{:.1}" fill="#d62728">study's design</text>"##,
            sx(x) - 4.0,
            sy(y) - 4.0,
            sx(x) + 6.0,
            sy(y) - 6.0
        );
    }
    o + "</svg>"
}

/// The HTML report: settings, the ranking with thumbnails, the survivors' fronts.
fn report_html(dir: &ScreenDir, ranked: &[LegResult], co: &[SurvivorResult]) -> String {
    let reference = dir.doc.candidate_metrics().ok();
    let s = &dir.settings;
    let mut o = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>exolink atlas screen</title><style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 6px;font-size:13px}</style></head><body>\n",
    );
    let _ = writeln!(
        o,
        "<h1>Atlas screen</h1><p>{} legs of {:?} links on the study's gait ({}); seed {}, population {}, first round {} generations (×{} per halving round), {} random poses per mode; {} survivors co-designed for {} generations.</p>",
        ranked.len(),
        s.links,
        xml_escape(&dir.doc.gait.gait.source),
        s.seed,
        s.population,
        s.generations,
        crate::screen::ETA,
        s.poses,
        co.len(),
        s.codesign_generations
    );
    if let Some(r) = &reference {
        let _ = writeln!(
            o,
            "<p>The study's design ({}), weighed as every candidate is (links from their dimensions, the study's subject and hardware): J {:.5} rad², {:.2} J, {:.2} N·m, transmission {}, footprint {:.0}×{:.0} mm.</p>",
            xml_escape(&dir.doc.design.name),
            r.objective_j,
            r.energy_j,
            r.peak_torque_nm,
            r.min_transmission_deg
                .map_or("not measured (no group closes a loop)".into(), |t| format!("{t:.1}°")),
            r.footprint_mm[0],
            r.footprint_mm[1]
        );
    }
    if let Some(t) = dir.doc.thesis_reference() {
        let _ = writeln!(
            o,
            "<p>Beside it, not compared with: D112 with the prototype's measured masses (thesis Table 7.2, at the thesis's subject): {:.2} J, {:.2} N·m.</p>",
            t.table_7_2.energy_j, t.table_7_2.peak_torque_nm
        );
    }
    o.push_str(&survivor_sections(
        ranked,
        co,
        reference.as_ref().map(|r| (r.objective_j, r.energy_j)),
    ));
    o.push_str("<h2>Ranking</h2><table><tr><th>rank</th><th>leg</th><th>drawing</th><th>needs</th><th>mode</th><th>feasible</th><th>J (rad²)</th><th>energy (J)</th><th>peak torque (N·m)</th><th>transmission (°)</th><th>footprint (mm)</th></tr>\n");
    for (i, l) in ranked.iter().enumerate() {
        let b = l.best.as_ref();
        let f = b.and_then(|b| b.figures.as_ref());
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            i + 1,
            xml_escape(&l.id),
            thumbnail(l),
            xml_escape(&l.needs),
            b.map_or(String::new(), |b| b.mode.clone()),
            if b.is_some_and(|b| b.feasible) { "yes" } else { "no" },
            opt(b.and_then(|b| b.objective_j), 5),
            opt(f.map(|f| f.energy_j), 2),
            opt(f.map(|f| f.peak_torque_nm), 2),
            opt(f.and_then(|f| f.min_transmission_deg), 1),
            f.map_or(String::new(), |f| format!(
                "{:.0}×{:.0}",
                f.footprint_mm[0], f.footprint_mm[1]
            ))
        );
    }
    o + "</table></body></html>\n"
}

fn survivor_sections(ranked: &[LegResult], co: &[SurvivorResult], reference: Option<(f64, f64)>) -> String {
    let mut o = String::from("<h2>Survivors</h2>\n");
    for (k, s) in co.iter().enumerate() {
        let rank = ranked.iter().position(|l| l.id == s.id).map_or(0, |i| i + 1);
        let what = if s.front.is_empty() {
            format!(
                "no feasible co-design found ({})",
                xml_escape(s.diagnosis.as_deref().unwrap_or(""))
            )
        } else if s.dominates_reference {
            format!(
                "{} designs at least as good as the study's design on every figure",
                s.front.len()
            )
        } else {
            format!(
                "none at least as good as the study's design; the plain front of {} designs",
                s.front.len()
            )
        };
        let _ = writeln!(
            o,
            "<h3>{}. leg {} (rank {rank}), mode {}</h3><p>{what}; project file <code>survivors/{:02}-{}.exoproj</code>.</p>{}",
            k + 1,
            xml_escape(&s.id),
            xml_escape(&s.mode),
            k + 1,
            xml_escape(&s.id),
            front_svg(s, reference)
        );
    }
    o
}

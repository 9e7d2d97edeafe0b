//! Reports of a design's evaluation: the JSON object (`analyze --json`), and the report
//! as data ([`Report`]) that `analyze` prints as text and the HTML export renders as a
//! page, so the two always say the same.

use crate::analysis::evaluate::Evaluation;
use crate::analysis::metrics::Metrics;
use crate::gait::Gait;
use crate::linkage::design::Design;
use crate::text::xml_escape;
use serde_json::{Map, Value, json};

/// The `analyze --json` object. With the design's [`Metrics`] it also carries
/// `min_transmission_deg` (the worst transmission angle over every closing group and
/// the cycle; `null` for a linkage that closes no loop), `worst_transmission_group`, `extent_mm` (largest side of the bounding box of every
/// joint over the cycle), `footprint_mm` ([width, height]), and the study's
/// `energy_j`, `peak_torque_nm` and `mass_kg` (no springs). When they cannot be
/// computed, those fields are `null` and `metrics_error` says why: a figure is never
/// left out without a word.
pub fn report_json(design: &Design, gait: &Gait, e: &Evaluation, m: Result<&Metrics, &str>) -> Value {
    let per_output = |f: fn(&crate::analysis::evaluate::OutputFit) -> f64| {
        Value::Object(
            e.outputs
                .iter()
                .map(|o| (o.name.clone(), json!(f(o))))
                .collect::<Map<_, _>>(),
        )
    };
    let names: Vec<&str> = design.linkage.outputs.iter().map(|o| o.name.as_str()).collect();
    let samples: Vec<Value> = e
        .samples
        .iter()
        .map(|s| {
            let mut m = Map::new();
            m.insert("phase".into(), json!(s.phase));
            for (k, n) in names.iter().enumerate() {
                m.insert(format!("{n}_rad"), json!(s.exo_rad[k]));
                m.insert(format!("{n}_reference_rad"), json!(s.reference_rad[k]));
            }
            Value::Object(m)
        })
        .collect();
    let margin = e.sweep.min_margin_mm();
    let mut v = json!({
        "design": design.name,
        "type": design.type_name,
        "configuration": design.linkage.configuration_code(),
        "branches": design.linkage.branch_code(),
        "gait": gait.source,
        "objective_j": e.objective_j,
        "max_error_rad": per_output(|o| o.max_error_rad),
        "rms_error_rad": per_output(|o| o.rms_error_rad),
        "outputs": e.outputs,
        "assembles": e.sweep.assembles(),
        "sweep_samples": e.sweep.samples,
        "assembled_samples": e.sweep.assembled,
        "first_failure": e.sweep.first_failure.as_ref().map(|f| f.to_string()),
        "min_singularity_margin_mm": margin.is_finite().then_some(margin),
        "dyads": e.sweep.dyads,
        "grashof": e.four_bars,
        "samples": samples,
    });
    let figures = [
        "min_transmission_deg",
        "worst_transmission_group",
        "extent_mm",
        "footprint_mm",
        "energy_j",
        "peak_torque_nm",
        "mass_kg",
    ];
    let values = match m {
        Ok(m) => [
            json!(m.min_transmission_deg),
            json!(m.worst_group),
            json!(m.extent_mm),
            json!(m.footprint_mm),
            json!(m.energy_j),
            json!(m.peak_torque_nm),
            json!(m.mass_kg),
        ],
        Err(_) => std::array::from_fn(|_| Value::Null),
    };
    if let Some(o) = v.as_object_mut() {
        for (k, x) in figures.into_iter().zip(values) {
            o.insert(k.into(), x);
        }
        o.insert("metrics_error".into(), m.err().map_or(Value::Null, |e| json!(e)));
    }
    v
}

/// A report as data: a title and blocks in order, rendered as text ([`Report::text`])
/// or HTML ([`Report::html_body`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// The report's title.
    pub title: String,
    /// Its contents in order.
    pub blocks: Vec<Block>,
}

/// One piece of a report.
#[derive(Clone, Debug, PartialEq)]
pub enum Block {
    /// A section heading.
    Heading(String),
    /// A sentence or a short paragraph.
    Line(String),
    /// A table of figures.
    Table(Table),
    /// Markup only the HTML rendering shows (a drawing, a plot).
    Figure(String),
}

/// A table: column heads and rows of cells, every row as long as the heads.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column heads (units in them: `max error (rad)`).
    pub head: Vec<String>,
    /// The rows.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these heads and no rows yet.
    pub fn new(head: &[&str]) -> Table {
        Table {
            head: head.iter().map(|h| (*h).to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row.
    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    /// Monospaced columns: the first left-aligned, the others right-aligned, each as
    /// wide as its widest cell.
    fn text(&self) -> String {
        let width = |c: usize| {
            std::iter::once(&self.head)
                .chain(&self.rows)
                .filter_map(|r| r.get(c))
                .map(|x| x.chars().count())
                .max()
                .unwrap_or(0)
        };
        let widths: Vec<usize> = (0..self.head.len()).map(width).collect();
        // Figures right-aligned (so their digits line up), words left-aligned.
        let figure = |x: &str| x.starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '+');
        let right: Vec<bool> = (0..self.head.len())
            .map(|c| c > 0 && self.rows.iter().all(|r| r.get(c).is_none_or(|x| figure(x))))
            .collect();
        let line = |r: &Vec<String>| {
            let cells: Vec<String> = r
                .iter()
                .zip(widths.iter().zip(&right))
                .map(|(x, (&w, &right))| if right { format!("{x:>w$}") } else { format!("{x:<w$}") })
                .collect();
            cells.join("  ").trim_end().to_string()
        };
        let mut out = line(&self.head) + "\n";
        for r in &self.rows {
            out += &(line(r) + "\n");
        }
        out
    }

    fn html(&self) -> String {
        let cells = |r: &Vec<String>, tag: &str| -> String {
            r.iter().map(|x| format!("<{tag}>{}</{tag}>", xml_escape(x))).collect()
        };
        let mut out = format!("<table><tr>{}</tr>\n", cells(&self.head, "th"));
        for r in &self.rows {
            out += &format!("<tr>{}</tr>\n", cells(r, "td"));
        }
        out + "</table>\n"
    }
}

impl Report {
    /// The report as plain text: the title, then each block (a heading after a blank
    /// line); figures are left out.
    pub fn text(&self) -> String {
        let mut s = format!("{}\n", self.title);
        for b in &self.blocks {
            match b {
                Block::Heading(h) => s += &format!("\n{h}\n"),
                Block::Line(l) => s += &format!("{l}\n"),
                Block::Table(t) => s += &t.text(),
                Block::Figure(_) => {}
            }
        }
        s
    }

    /// The report as the body of an HTML page: the title as `h1`, headings as `h2`,
    /// lines as paragraphs, text escaped; figures as they are.
    pub fn html_body(&self) -> String {
        let mut h = format!("<h1>{}</h1>\n", xml_escape(&self.title));
        for b in &self.blocks {
            match b {
                Block::Heading(x) => h += &format!("<h2>{}</h2>\n", xml_escape(x)),
                Block::Line(x) => h += &format!("<p>{}</p>\n", xml_escape(x)),
                Block::Table(t) => h += &t.html(),
                Block::Figure(f) => h += f,
            }
        }
        h
    }
}

/// The design's evaluation on `gait` as report blocks — the gait fit, assembly and each
/// group's margins, the four-bar loops, the angles at the reference points, and whether
/// it is feasible for the thesis's problem at margin `xi` (mm) — as `analyze` prints
/// them and the HTML report holds them.
pub fn evaluation_blocks(design: &Design, gait: &Gait, e: &Evaluation, xi: f64) -> Vec<Block> {
    let mut b = vec![Block::Heading("Gait fit".into())];
    b.push(Block::Line(format!(
        "Gait {} ({} reference points)",
        gait.source,
        gait.phases.len()
    )));
    b.push(Block::Line(e.objective_j.map_or_else(
        || "Objective J unavailable: the linkage does not close at every reference point".into(),
        |j| format!("Objective J = {j:.6} rad²"),
    )));
    if !e.outputs.is_empty() {
        b.push(Block::Table(output_table(e)));
    }
    b.push(Block::Heading("Constraint margins".into()));
    let sw = &e.sweep;
    b.push(Block::Line(format!(
        "Assembly: {} of {} crank positions close{}",
        sw.assembled,
        sw.samples,
        sw.first_failure
            .as_ref()
            .map_or(String::new(), |f| format!(" — first failure: {f}"))
    )));
    b.push(Block::Table(group_table(e)));
    if !e.four_bars.is_empty() {
        b.push(Block::Heading("Four-bar loops".into()));
        b.push(Block::Table(four_bar_table(e)));
    }
    if !e.samples.is_empty() {
        b.push(Block::Heading("Angles at the reference points".into()));
        b.push(Block::Table(sample_table(design, e)));
    }
    b.push(Block::Line(format!(
        "Feasible for the thesis's problem (closes everywhere, margin ≥ {xi} mm, crank-rocker loops, joints within limits): {}",
        if e.feasible(xi) { "yes" } else { "no" }
    )));
    b
}

fn output_table(e: &Evaluation) -> Table {
    let mut t = Table::new(&[
        "output",
        "weight",
        "max error (rad)",
        "(°)",
        "RMS error (rad)",
        "(°)",
        "range over cycle (rad)",
        "limits (rad)",
        "within",
    ]);
    for o in &e.outputs {
        t.row(vec![
            o.name.clone(),
            format!("{:.4}", o.weight),
            format!("{:.4}", o.max_error_rad),
            format!("{:.1}", o.max_error_rad.to_degrees()),
            format!("{:.4}", o.rms_error_rad),
            format!("{:.1}", o.rms_error_rad.to_degrees()),
            o.range_rad.map_or("-".into(), |r| format!("{:.3} … {:.3}", r[0], r[1])),
            format!("{:.2} … {:.2}", o.limits_rad[0], o.limits_rad[1]),
            (if o.within_limits { "ok" } else { "VIOLATED" }).into(),
        ]);
    }
    t
}

/// Every group's margin and worst transmission; a dyad's span and the angle at its
/// middle joint (notions of a dyad alone, so "-" for the other groups).
fn group_table(e: &Evaluation) -> Table {
    let mut t = Table::new(&[
        "group",
        "min margin (mm)",
        "at",
        "worst transmission (°)",
        "at",
        "span range (mm)",
        "angle at middle joint (°)",
    ]);
    let pct = |p: f64| format!("{:.0} %", p * 100.0);
    for d in &e.sweep.dyads {
        let (worst, at) = d.min_transmission_rad.map_or(("not closed".into(), "-".into()), |m| {
            (format!("{:.1}", m.to_degrees()), pct(d.min_transmission_phase))
        });
        let (span, angle) = if d.is_dyad() {
            let [a, b] = d.transmission_angle_range_rad.map(f64::to_degrees);
            (
                format!("{:.1} … {:.1}", d.span_range_mm[0], d.span_range_mm[1]),
                format!("{a:.1} … {b:.1}"),
            )
        } else {
            ("-".into(), "-".into())
        };
        t.row(vec![
            d.dyad.clone(),
            format!("{:.2}", d.min_margin_mm),
            pct(d.min_margin_phase),
            worst,
            at,
            span,
            angle,
        ]);
    }
    t
}

fn four_bar_table(e: &Evaluation) -> Table {
    let mut t = Table::new(&[
        "loop",
        "ground (mm)",
        "input (mm)",
        "coupler (mm)",
        "output (mm)",
        "class",
    ]);
    for f in &e.four_bars {
        t.row(vec![
            f.name.clone(),
            format!("{:.2}", f.ground_mm),
            format!("{:.2}", f.input_mm),
            format!("{:.2}", f.coupler_mm),
            format!("{:.2}", f.output_mm),
            format!(
                "{}{}",
                f.class,
                if f.crank_shortest_coupler_longest {
                    ", crank shortest and coupler longest"
                } else {
                    ""
                }
            ),
        ]);
    }
    t
}

fn sample_table(design: &Design, e: &Evaluation) -> Table {
    let mut head = vec!["phase".to_string()];
    for o in &design.linkage.outputs {
        head.push(format!("{} exo (rad)", o.name));
        head.push("reference (rad)".into());
    }
    let mut t = Table { head, rows: Vec::new() };
    for p in &e.samples {
        let mut row = vec![format!("{:.0} %", p.phase * 100.0)];
        for (x, r) in p.exo_rad.iter().zip(&p.reference_rad) {
            row.push(format!("{x:.4}"));
            row.push(format!("{r:.4}"));
        }
        t.row(row);
    }
    t
}

/// The design's title line: its name, type, configuration and dyad branches.
pub fn design_title(design: &Design) -> String {
    format!(
        "Design {} (type {}, configuration {}; dyad branches {})",
        design.name,
        if design.type_name.is_empty() {
            "-"
        } else {
            &design.type_name
        },
        design.linkage.configuration_code(),
        design.linkage.branch_code()
    )
}

/// The readable `analyze` report: [`evaluation_blocks`] under the design's title.
pub fn report_text(design: &Design, gait: &Gait, e: &Evaluation, xi: f64) -> String {
    Report {
        title: design_title(design),
        blocks: evaluation_blocks(design, gait, e, xi),
    }
    .text()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_table_lines_up_figures_right_and_words_left_and_html_escapes() {
        let mut t = Table::new(&["group", "margin (mm)", "class"]);
        t.row(vec!["B–C–H".into(), "38.20".into(), "crank–rocker".into()]);
        t.row(vec!["<four-loop>".into(), "-1.5".into(), "x & y".into()]);
        let r = Report {
            title: "T".into(),
            blocks: vec![
                Block::Heading("H".into()),
                Block::Table(t),
                Block::Figure("<svg/>".into()),
            ],
        };
        let text = r.text();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[..3], ["T", "", "H"]);
        assert_eq!(lines[3], "group        margin (mm)  class");
        assert_eq!(lines[4], "B–C–H              38.20  crank–rocker");
        assert_eq!(lines[5], "<four-loop>         -1.5  x & y");
        assert!(!text.contains("svg"), "figures are HTML only");
        let html = r.html_body();
        assert!(html.contains("<td>&lt;four-loop&gt;</td>") && html.contains("<td>x &amp; y</td>"));
        assert!(html.starts_with("<h1>T</h1>\n<h2>H</h2>\n<table>") && html.contains("<svg/>"));
    }

    /// `analyze`'s text and the HTML report render the same blocks: every line and
    /// every table cell of the thesis design's evaluation is in both.
    #[test]
    fn the_text_and_the_html_say_the_same() {
        let design = Design::thesis();
        let gait = Gait::thesis();
        let ev = crate::analysis::evaluate::Evaluator::new(&gait, &design.linkage).unwrap();
        let e = crate::analysis::evaluate::evaluate(&ev, &design.prepare(), 720);
        let r = Report {
            title: design_title(&design),
            blocks: evaluation_blocks(&design, &gait, &e, 5.0),
        };
        let (text, html) = (r.text(), r.html_body());
        let mut said = 0;
        for b in &r.blocks {
            let pieces: Vec<&String> = match b {
                Block::Line(l) | Block::Heading(l) => vec![l],
                Block::Table(t) => t.head.iter().chain(t.rows.iter().flatten()).collect(),
                Block::Figure(_) => vec![],
            };
            for p in pieces {
                assert!(text.contains(p.as_str()), "text lacks {p}");
                assert!(html.contains(&xml_escape(p)), "html lacks {p}");
                said += 1;
            }
        }
        assert!(said > 100, "{said}");
        assert!(text.contains(&format!("Objective J = {:.6} rad²", e.objective_j.unwrap())));
    }
}

//! The `exolink` command: the desktop app (with no arguments) and headless subcommands.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use exolink::evaluate::{DEFAULT_SWEEP_SAMPLES, Evaluation, Evaluator, evaluate};
use exolink::{Design, Gait};
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};

/// Design tool for one-degree-of-freedom planar linkages that drive several joints from
/// one motor, above all hip–knee leg exoskeletons for gait rehabilitation.
#[derive(Parser, Debug)]
#[command(name = "exolink", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Evaluate a design against a reference gait: objective J, joint errors, limits,
    /// Grashof class of each four-bar loop, assembly and singularity margins.
    Analyze {
        /// Design file (JSON); the embedded thesis design D112 when omitted.
        design: Option<PathBuf>,
        /// Reference gait as CSV (phase %, then one column per joint in 1e-2 rad);
        /// the embedded thesis gait (Bovi et al. 2011) when omitted.
        #[arg(long)]
        gait: Option<PathBuf>,
        /// Crank positions in the whole-revolution sweep.
        #[arg(long, default_value_t = DEFAULT_SWEEP_SAMPLES)]
        samples: usize,
        /// Print one JSON object instead of the readable report.
        #[arg(long)]
        json: bool,
    },
    /// List candidate linkage types from type synthesis: the leg family (thesis Fig.
    /// 4.6) and the successive-output family (thesis Figs. 3.1–3.3).
    Types {
        /// Successive-output types with this many outputs.
        #[arg(long, conflicts_with = "leg")]
        outputs: Option<usize>,
        /// The leg family only.
        #[arg(long)]
        leg: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Write one schematic SVG per type and an `index.html` catalogue into DIR.
        #[arg(long, value_name = "DIR")]
        svg: Option<PathBuf>,
    },
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // One line per cause, no backtrace: these are users' errors, not ours.
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => {
            use clap::CommandFactory;
            Cli::command().print_help()?;
            println!();
            Ok(())
        }
        Some(Command::Analyze {
            design,
            gait,
            samples,
            json,
        }) => analyze(design.as_deref(), gait.as_deref(), samples, json),
        Some(Command::Types {
            outputs,
            leg,
            json,
            svg,
        }) => types(outputs, leg, json, svg.as_deref()),
    }
}

/// Loads the design at `path`, or the embedded thesis design.
fn load_design(path: Option<&Path>) -> Result<Design> {
    match path {
        None => Ok(Design::thesis()),
        Some(p) => Design::load(p).with_context(|| format!("cannot open design {}", p.display())),
    }
}

/// Loads a gait CSV, or the embedded thesis gait.
fn load_gait(path: Option<&Path>) -> Result<Gait> {
    match path {
        None => Ok(Gait::thesis()),
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("cannot read gait {}", p.display()))?;
            Gait::from_csv(&text, &p.display().to_string()).with_context(|| format!("cannot use gait {}", p.display()))
        }
    }
}

fn analyze(design: Option<&Path>, gait: Option<&Path>, samples: usize, as_json: bool) -> Result<()> {
    anyhow::ensure!(
        (8..=1_000_000).contains(&samples),
        "--samples must be between 8 and 1000000, got {samples}"
    );
    let design = load_design(design)?;
    let gait = load_gait(gait)?;
    let ev = Evaluator::new(&gait, &design.linkage)?;
    let result = evaluate(&ev, &design.prepare(), samples);
    if as_json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report_json(&design, &gait, &result))?
        );
    } else {
        print!("{}", report_text(&design, &gait, &result));
    }
    Ok(())
}

/// The `analyze --json` object.
fn report_json(design: &Design, gait: &Gait, e: &Evaluation) -> Value {
    let per_output = |f: fn(&exolink::evaluate::OutputFit) -> f64| {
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
    json!({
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
    })
}

/// The readable `analyze` report.
fn report_text(design: &Design, gait: &Gait, e: &Evaluation) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let deg = |r: f64| r.to_degrees();
    let _ = writeln!(
        s,
        "Design {} (type {}, configuration {}; dyad branches {})",
        design.name,
        if design.type_name.is_empty() {
            "-"
        } else {
            &design.type_name
        },
        design.linkage.configuration_code(),
        design.linkage.branch_code()
    );
    let _ = writeln!(s, "Gait   {} ({} reference points)", gait.source, gait.phases.len());
    match e.objective_j {
        Some(j) => {
            let _ = writeln!(s, "\nObjective J = {j:.6} rad²");
        }
        None => {
            let _ = writeln!(
                s,
                "\nObjective J unavailable: the linkage does not close at every reference point"
            );
        }
    }
    if !e.outputs.is_empty() {
        let _ = writeln!(
            s,
            "\n{:<8} {:>7} {:>16} {:>16} {:>22} {:>20}",
            "output", "weight", "max error", "RMS error", "range over cycle", "limits"
        );
        for o in &e.outputs {
            let range = o
                .range_rad
                .map_or("-".to_string(), |r| format!("{:.3} … {:.3} rad", r[0], r[1]));
            let _ = writeln!(
                s,
                "{:<8} {:>7.4} {:>7.4} rad {:>4.1}° {:>7.4} rad {:>4.1}° {:>22} {:>6.2} … {:.2} {}",
                o.name,
                o.weight,
                o.max_error_rad,
                deg(o.max_error_rad),
                o.rms_error_rad,
                deg(o.rms_error_rad),
                range,
                o.limits_rad[0],
                o.limits_rad[1],
                if o.within_limits { "ok" } else { "VIOLATED" }
            );
        }
    }
    let sw = &e.sweep;
    let _ = writeln!(
        s,
        "\nAssembly: {} of {} crank positions close{}",
        sw.assembled,
        sw.samples,
        sw.first_failure
            .as_ref()
            .map_or(String::new(), |f| format!(" — first failure: {f}"))
    );
    let _ = writeln!(
        s,
        "{:<10} {:>16} {:>18} {:>26}",
        "dyad", "min margin", "span range", "transmission angle"
    );
    for d in &sw.dyads {
        let _ = writeln!(
            s,
            "{:<10} {:>8.2} mm @{:>3.0}% {:>7.1} … {:<7.1} mm {:>8.1}° … {:.1}°",
            d.dyad,
            d.min_margin_mm,
            d.min_margin_phase * 100.0,
            d.span_range_mm[0],
            d.span_range_mm[1],
            deg(d.transmission_angle_range_rad[0]),
            deg(d.transmission_angle_range_rad[1])
        );
    }
    if !e.four_bars.is_empty() {
        let _ = writeln!(s, "\nFour-bar loops (ground, input, coupler, output in mm):");
        for f in &e.four_bars {
            let _ = writeln!(
                s,
                "  {:<12} {:>7.2} {:>7.2} {:>7.2} {:>7.2}  {:?}{}",
                f.name,
                f.ground_mm,
                f.input_mm,
                f.coupler_mm,
                f.output_mm,
                f.class,
                if f.crank_shortest_coupler_longest {
                    ", crank shortest and coupler longest"
                } else {
                    ""
                }
            );
        }
    }
    if !e.samples.is_empty() {
        let _ = write!(s, "\n{:>6}", "phase");
        for o in &design.linkage.outputs {
            let _ = write!(s, " {:>10} {:>10}", format!("{} exo", o.name), "reference");
        }
        let _ = writeln!(s, "   (rad)");
        for p in &e.samples {
            let _ = write!(s, "{:>5.0}%", p.phase * 100.0);
            for (x, r) in p.exo_rad.iter().zip(&p.reference_rad) {
                let _ = write!(s, " {x:>10.4} {r:>10.4}");
            }
            let _ = writeln!(s);
        }
    }
    let _ = writeln!(
        s,
        "\nFeasible (closes everywhere, margin > 5 mm, crank-rocker loops, joints within limits): {}",
        if e.feasible(5.0) { "yes" } else { "no" }
    );
    s
}

/// `exolink types`.
fn types(outputs: Option<usize>, leg: bool, as_json: bool, svg_dir: Option<&Path>) -> Result<()> {
    use exolink::type_synthesis::{self as ts, Family};
    let groups: Vec<(String, Vec<ts::LinkageType>)> = match outputs {
        Some(n) => {
            anyhow::ensure!((1..=5).contains(&n), "--outputs must be 1 to 5, got {n}");
            vec![(format!("successive outputs, {n}"), ts::successive(n))]
        }
        None if leg => vec![("leg (thesis Fig. 4.6)".into(), ts::leg_family())],
        None => {
            let mut g = vec![("leg (thesis Fig. 4.6)".into(), ts::leg_family())];
            for n in 2..=3 {
                g.push((format!("successive outputs, {n}"), ts::successive(n)));
            }
            g
        }
    };
    if let Some(dir) = svg_dir {
        write_catalogue(dir, &groups)?;
    }
    let all: Vec<&ts::LinkageType> = groups.iter().flat_map(|g| g.1.iter()).collect();
    let design_count: usize = all.iter().map(|t| t.designs().len()).sum();
    if as_json {
        let types: Vec<Value> = all
            .iter()
            .map(|t| {
                let lk = t.linkage().ok();
                json!({
                    "name": t.display_name(),
                    "stable_name": t.name,
                    "thesis_name": t.thesis_name,
                    "family": t.family,
                    "outputs": t.outputs,
                    "loops": t.loops(),
                    "description": t.description,
                    "in_thesis_count": t.in_thesis_count,
                    "designs": t.designs(),
                    "parameters": lk.as_ref().map(|l| l.params.iter().map(|p| p.name.clone()).collect::<Vec<_>>()),
                    "constraints": lk.as_ref().map(ts::constraint_set),
                })
            })
            .collect();
        let leg: Vec<&&ts::LinkageType> = all
            .iter()
            .filter(|t| t.family == Family::Leg && t.in_thesis_count)
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "type_count": all.len(),
                "design_count": design_count,
                "thesis_leg_subset": {
                    "type_count": leg.len(),
                    "design_count": leg.iter().map(|t| t.designs().len()).sum::<usize>(),
                },
                "types": types,
            }))?
        );
        return Ok(());
    }
    for (title, ts_) in &groups {
        let n: usize = ts_.iter().map(|t| t.designs().len()).sum();
        println!("{title}: {} types, {n} designs", ts_.len());
        for t in ts_ {
            let designs = t.designs();
            let shown = if designs.len() > 8 {
                format!("{} … ({} designs)", designs[..8].join(" "), designs.len())
            } else {
                designs.join(" ")
            };
            println!(
                "  {:<5} {:<5} {} loops  {}\n        {}",
                t.display_name(),
                if t.thesis_name.is_some() { t.name.as_str() } else { "" },
                t.loops(),
                t.description,
                shown
            );
        }
        if ts_.iter().any(|t| t.family == Family::Leg) {
            let sub: Vec<_> = ts_.iter().filter(|t| t.in_thesis_count).collect();
            println!(
                "  thesis count (four-bar fixed, auxiliary dyad only on crank and ground): {} types, {} designs",
                sub.len(),
                sub.iter().map(|t| t.designs().len()).sum::<usize>()
            );
        }
        println!();
    }
    println!("total: {} types, {design_count} designs", all.len());
    Ok(())
}

/// Writes `<type>.svg` per type (dimensions found by search, configuration 1) and an
/// `index.html` that shows them side by side.
fn write_catalogue(dir: &Path, groups: &[(String, Vec<exolink::type_synthesis::LinkageType>)]) -> Result<()> {
    use exolink::schematic::{Style, svg, xml_escape};
    use exolink::type_synthesis::find_schematic_values;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut html = String::from(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>exolink linkage types</title>\n<style>body{font-family:sans-serif;margin:20px} .grid{display:flex;flex-wrap:wrap;gap:12px} figure{margin:0;border:1px solid #ccc;padding:6px;width:320px} figcaption{font-size:12px;color:#333}</style></head><body>\n<h1>exolink linkage types</h1>\n",
    );
    for (title, types) in groups {
        html.push_str(&format!("<h2>{}</h2>\n<div class=\"grid\">\n", xml_escape(title)));
        for t in types {
            // The thesis's own design where there is one; else configuration 1 with
            // dimensions found by search.
            let thesis = Design::thesis();
            let (code, lk, values) = match t.design("112") {
                Ok(lk) if lk.same_structure(&thesis.linkage).is_ok() => ("112".to_string(), lk, thesis.values.clone()),
                _ => {
                    let code = t.configurations().into_iter().next().unwrap_or_default();
                    let lk = t.design(&code)?;
                    let v = find_schematic_values(&lk, 1)
                        .with_context(|| format!("type {}: no dimensions found that assemble", t.name))?;
                    (code, lk, v)
                }
            };
            let title_text = match &t.thesis_name {
                Some(n) => format!("{n}{code} ({})", t.name),
                None => format!("{}{code}", t.name),
            };
            let doc = svg(&lk, &values, 0.0, &title_text, &t.description, &Style::default())
                .map_err(|e| anyhow::anyhow!("type {}: {e}", t.name))?;
            let file = format!("{}.svg", t.name);
            exolink::design::write_atomic(&dir.join(&file), doc.as_bytes())?;
            html.push_str(&format!(
                "<figure><img src=\"{file}\" width=\"320\" alt=\"{}\"><figcaption><b>{}</b> {} — {}</figcaption></figure>\n",
                xml_escape(&t.name),
                xml_escape(t.display_name()),
                xml_escape(&t.description),
                xml_escape(&t.designs().join(" "))
            ));
        }
        html.push_str("</div>\n");
    }
    html.push_str("</body></html>\n");
    exolink::design::write_atomic(&dir.join("index.html"), html.as_bytes())?;
    eprintln!(
        "wrote {} schematics and index.html to {}",
        groups.iter().map(|g| g.1.len()).sum::<usize>(),
        dir.display()
    );
    Ok(())
}

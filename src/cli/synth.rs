//! `exolink synth`: dimensional synthesis.

use super::*;

/// Options of `exolink synth`.
#[derive(clap::Args, Debug)]
pub(crate) struct SynthArgs {
    /// A design code from `exolink types` (e.g. D112), a design file, or a project
    /// file (its gait, subject and last synthesis and analysis settings are the
    /// defaults of the options below).
    #[arg(long, default_value = "D112")]
    design: String,
    /// Optimiser: `de` (differential evolution) or `ga` (genetic algorithm); default:
    /// the study's (`de`).
    #[arg(long, value_enum)]
    method: Option<exolink::synthesis::Method>,
    /// Random seed; the same seed gives the same result on any number of threads;
    /// default: the study's (1).
    #[arg(long)]
    seed: Option<u64>,
    /// Time budget, e.g. 30s, 500ms, 2m; default: the study's (30 s; a project: its
    /// last budget).
    #[arg(long, value_parser = parse_duration)]
    budget: Option<std::time::Duration>,
    /// Stop after this many generations (also).
    #[arg(long, value_parser = count(0, exolink::synthesis::MAX_GENERATIONS))]
    generations: Option<usize>,
    /// Population size.
    #[arg(long, default_value_t = Settings::default().population, value_parser = count(exolink::synthesis::POPULATION.0, exolink::synthesis::POPULATION.1))]
    population: usize,
    /// Stop once a feasible design reaches this J (rad²).
    #[arg(long, value_parser = real(0.0, 1000.0, "rad²"))]
    target: Option<f64>,
    /// Singularity margin ξ (mm); default: the study's (5).
    #[arg(long, value_parser = xi_mm)]
    xi: Option<f64>,
    /// Largest link length (mm); default: the study's, if any.
    #[arg(long, value_parser = length_mm)]
    max_link: Option<f64>,
    /// Largest extent of the moving linkage in x or y (mm).
    #[arg(long, value_parser = length_mm)]
    max_extent: Option<f64>,
    /// Footprint limit WxH (mm): the bounding box of every joint over the cycle.
    #[arg(long, value_name = "WxH", value_parser = parse_size_mm)]
    max_footprint: Option<(f64, f64)>,
    /// Engineering limits: `buildable` (every Assur group's transmission angle at least 30°,
    /// hole centres on one part at least the hardware's bore plus two webs apart) or
    /// `thesis` (the thesis's problem, without those two); default: the study's (a new
    /// study, a design code or a design file: buildable).
    #[arg(long, value_parser = ["buildable", "thesis"])]
    problem: Option<String>,
    /// Smallest transmission angle every Assur group keeps (deg; on a dyad min(μ, 180° − μ)); default:
    /// the study's limit, if any.
    #[arg(long, value_parser = transmission_deg)]
    min_transmission: Option<f64>,
    /// The user's thigh length (mm), for leg designs.
    #[arg(long, value_parser = real(100.0, 1000.0, "mm"))]
    thigh: Option<f64>,
    /// Bounds override for one parameter, in its unit: NAME=LOW:HIGH (repeatable).
    #[arg(long = "bound", value_name = "NAME=LOW:HIGH", value_parser = parse_bound)]
    bounds: Vec<(String, f64, f64)>,
    /// Reference gait replacing the study's: a table, an `exolink-gait` file or a lab
    /// file (C3D, .mot/.sto, CSV); default: the study's, else thesis Table 4.1.
    /// Repeat it, give a long table (a `subject` or `speed` column) or an
    /// `exolink-gait-set` file for one machine serving several gaits.
    #[arg(long)]
    gait: Vec<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    /// Start from an earlier result: a `synth --json` output (for a gait set, each
    /// gait's settings by name) or a design file of this type; it joins the first
    /// population.
    #[arg(long)]
    start: Option<PathBuf>,
    /// For a gait set with adjustable parameters: the curve "adjustables against
    /// worst-case J" — one synthesis (each of the budget and generations given) with
    /// none, the first, the first two, … of the --adjustable parameters, each starting
    /// from the one before; prints the curve (no --out).
    #[arg(long, conflicts_with_all = ["out", "settings_out"])]
    curve: bool,
    /// For a gait set: write each gait's settings (the per-gait parameters, J) as CSV.
    #[arg(long)]
    settings_out: Option<PathBuf>,
    /// Polish evaluations at the end, for each of constrained Gauss–Newton and
    /// Nelder–Mead (0 = none).
    #[arg(long, default_value_t = Settings::default().polish_evaluations, value_parser = count(0, 1_000_000))]
    polish: usize,
    /// Polish the population's best with constrained Gauss–Newton every N generations (0 = never).
    #[arg(long, default_value_t = Settings::default().local_search_every, value_parser = count(0, exolink::synthesis::MAX_GENERATIONS))]
    local_search_every: usize,
    /// Restart the population after N generations without improvement (0 = never).
    #[arg(long, default_value_t = Settings::default().restart_after, value_parser = count(0, exolink::synthesis::MAX_GENERATIONS))]
    restart_after: usize,
    /// Write the result as a design file. A result that is infeasible, or worse than a
    /// feasible design already in that file, goes to `NAME.infeasible.json` or
    /// `NAME.worse.json` beside it instead (unless --force).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Let --out be replaced by any result, infeasible or worse.
    #[arg(long)]
    force: bool,
    /// Print the result as JSON instead of the report.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// `exolink synth`.
pub(crate) fn synth(a: &SynthArgs) -> Result<()> {
    use exolink::synthesis::{Problem, ProblemSettings, run};
    let study = with_problem(study_from_arg(&a.design)?, a.problem.as_deref())?;
    let design = study.design.clone();
    let set = gait_set(&a.gait)?;
    let gait = set
        .as_ref()
        .map_or_else(|| study.gait.gait.clone(), |s| s.cases[0].gait.clone());
    // A gait file may carry the user's thigh length.
    let gait_thigh = match a.gait.as_slice() {
        [one] => exolink::io::project::gait_file_subject(one).and_then(|s| s.thigh_length_mm),
        _ => None,
    };
    let thigh = a.thigh.or(gait_thigh);
    if a.thigh.is_some() && design.linkage.thigh_param().is_none() {
        anyhow::bail!("--thigh: this design has no fixed thigh length");
    }
    let of_study = study.settings.problem_settings();
    let xi = a.xi.unwrap_or(of_study.xi_mm);
    let problem_settings = ProblemSettings {
        xi_mm: xi,
        max_link_mm: a.max_link.or(of_study.max_link_mm),
        max_extent_mm: a.max_extent,
        max_footprint_mm: a.max_footprint,
        min_transmission_deg: a.min_transmission.or(of_study.min_transmission_deg),
        min_hole_distance_mm: of_study.min_hole_distance_mm,
        bounds: a.bounds.clone(),
        fixed: Vec::new(),
        thigh_mm: thigh,
        adjustable: if a.set.adjustable.is_empty() {
            study.gait_set.adjustable.clone()
        } else {
            a.set.adjustable.clone()
        },
        set_objective: a.set.set_objective.unwrap_or(study.gait_set.objective),
    };
    let set = set.unwrap_or_else(|| study.gait_set_cases());
    let problem = Problem::for_set(&design, &set, problem_settings.clone())?;
    let is_set = problem.gait_count() > 1 || !problem.per_gait_params().is_empty();
    anyhow::ensure!(
        is_set || a.settings_out.is_none(),
        "--settings-out: one gait without adjustable parameters has no per-gait settings"
    );
    let of_study = study.settings.synthesis_settings();
    let budget = a
        .budget
        .or(of_study.budget)
        .unwrap_or_else(|| std::time::Duration::from_secs_f64(exolink::synthesis::DEFAULT_BUDGET_S));
    let settings = Settings {
        method: a.method.unwrap_or(of_study.method),
        population: a.population,
        generations: a.generations,
        budget: Some(budget),
        target_j: a.target,
        seed: a.seed.unwrap_or(of_study.seed),
        polish_evaluations: a.polish,
        local_search_every: a.local_search_every,
        restart_after: a.restart_after,
        ..of_study
    };
    settings.check().map_err(anyhow::Error::msg)?;
    let mut settings = settings;
    if let Some(p) = &a.start {
        let gaits = start_values(p)?;
        let x = problem
            .genes_of_gaits(&gaits)
            .with_context(|| format!("--start {}: not a result of this design's type", p.display()))?;
        settings.starts.push(x);
    }
    if a.curve {
        return print_curve(&design, &set, &problem_settings, &settings, a.json);
    }
    check_outputs(a, is_set)?;
    let bar = if a.quiet || a.json {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new((budget.as_secs_f64() * 1000.0) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    };
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let outcome = run(&problem, &settings, &cancel, |p, _| {
        bar.set_position((p.elapsed_s * 1000.0) as u64);
        let errs: Vec<String> = p.best_max_errors.iter().map(|(n, e)| format!("{n} {e:.3}")).collect();
        bar.set_message(format!(
            "gen {} | best J {} | max err {} | feasible {:.0} % | {:.0} k eval/s",
            p.generation,
            if p.best.feasible() {
                format!("{:.5}", p.best.j)
            } else {
                format!("- (violation {:.2})", p.best.violation)
            },
            errs.join(", "),
            100.0 * p.feasible_fraction,
            p.evaluations_per_second / 1000.0
        ));
    });
    bar.finish_and_clear();
    let name = format!("{} (synthesised, seed {})", design.name, settings.seed);
    let result = problem.design(&outcome.best.values, &name);
    if let Some(p) = &a.settings_out {
        exolink::files::write_atomic(p, settings_csv(&problem, &outcome.gaits).as_bytes())
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    let written = match &a.out {
        Some(out) => Some(
            exolink::io::project::save_result(&problem, &result, outcome.best.fitness, out, a.force)
                .with_context(|| format!("cannot write {}", out.display()))?,
        ),
        None => None,
    };
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "settings": {
                    "method": settings.method.code(),
                    "seed": settings.seed,
                    "budget_s": budget.as_secs_f64(),
                    "xi_mm": xi,
                    "max_link_mm": problem_settings.max_link_mm,
                    "min_transmission_deg": problem_settings.min_transmission_deg,
                    "min_hole_distance_mm": problem_settings.min_hole_distance_mm,
                },
                "feasible": outcome.feasible,
                "objective_j": outcome.best.fitness.j,
                "violation": outcome.best.fitness.violation,
                "generations": outcome.generations,
                "evaluations": outcome.evaluations,
                "elapsed_s": outcome.elapsed_s,
                "stopped": outcome.stopped,
                "diagnosis": outcome.diagnosis,
                "written_to": written.as_ref().map(|w| w.path.display().to_string()),
                "history": outcome.history,
                "gaits": gaits_json(&problem, &outcome.gaits),
                "design": serde_json::from_str::<Value>(&result.to_json())?,
            }))?
        );
    } else {
        println!(
            "{} generations ({} restarts), {} evaluations in {:.2} s ({:.0} evaluations/s); stopped by {}",
            outcome.generations,
            outcome.restarts,
            outcome.evaluations,
            outcome.elapsed_s,
            outcome.evaluations as f64 / outcome.elapsed_s.max(1e-9),
            outcome.stopped
        );
        if let Some(d) = &outcome.diagnosis {
            println!("{d}");
        }
        if is_set {
            print!(
                "\n{}",
                gaits_text(&problem, &outcome.gaits, problem_settings.set_objective)
            );
        }
        let ev = Evaluator::new(&gait, &result.linkage)?;
        print!(
            "\n{}",
            report_text(
                &result,
                &gait,
                &evaluate(&ev, &result.prepare(), DEFAULT_SWEEP_SAMPLES),
                xi
            )
        );
    }
    if let Some(w) = &written {
        eprintln!("{}", w.message);
    }
    anyhow::ensure!(
        outcome.feasible,
        "{}",
        outcome.diagnosis.unwrap_or_else(|| "no feasible design found".into())
    );
    if let Some(w) = written.filter(|w| !w.replaced_as_asked) {
        anyhow::bail!("{}", w.message);
    }
    Ok(())
}

/// A set's per-gait settings with their units: the per-gait parameters' names and, per
/// gait, (value in display units, unit) — degrees for angles.
/// Checks `--out` and `--settings-out` before the search: an hour's run must not end by
/// refusing its output path.
fn check_outputs(a: &SynthArgs, is_set: bool) -> Result<()> {
    if let Some(out) = &a.out {
        if is_set && out.exists() && !a.force {
            anyhow::bail!(
                "{} exists: a gait set's result cannot be scored against it from a design alone; give another name or --force",
                out.display()
            );
        }
        exolink::files::check_output_file(out)?;
        // A result that would not replace the file goes beside it.
        if out.exists() {
            for tag in ["worse", "infeasible"] {
                exolink::files::check_output_file(&exolink::linkage::design::sibling_path(out, tag))?;
            }
        }
    }
    if let Some(p) = &a.settings_out {
        exolink::files::check_output_file(p)?;
    }
    Ok(())
}

fn shown(problem: &exolink::synthesis::Problem, v: f64, name: &str) -> (f64, &'static str) {
    let angle = problem
        .linkage
        .param_id(name)
        .is_some_and(|i| problem.linkage.params[i].unit == exolink::linkage::model::Unit::Radian);
    if angle { (v.to_degrees(), "deg") } else { (v, "mm") }
}

/// Each gait's settings and J as CSV: `gait,J,<param>_<unit>…`.
pub(crate) fn settings_csv(problem: &exolink::synthesis::Problem, gaits: &[exolink::synthesis::CaseOutcome]) -> String {
    let names = problem.per_gait_params();
    let mut header = vec!["gait".to_string(), "j_rad2".into(), "feasible".into()];
    header.extend(names.iter().map(|n| format!("{n}_{}", shown(problem, 0.0, n).1)));
    let mut t = exolink::text::CsvTable::new(header);
    for g in gaits {
        let mut row = vec![g.name.clone(), format!("{:.6}", g.j), (g.violation == 0.0).to_string()];
        row.extend(
            g.settings
                .iter()
                .map(|(n, v)| format!("{:.4}", shown(problem, *v, n).0)),
        );
        t.row(row);
    }
    t.finish()
}

/// Each gait's settings and J for `--json`.
pub(crate) fn gaits_json(problem: &exolink::synthesis::Problem, gaits: &[exolink::synthesis::CaseOutcome]) -> Value {
    gaits
        .iter()
        .map(|g| {
            let settings: serde_json::Map<String, Value> = g
                .settings
                .iter()
                .map(|(n, v)| (n.clone(), json!(v)))
                .collect();
            json!({"name": g.name, "objective_j": g.j, "violation": g.violation, "feasible": g.violation == 0.0,
                   "settings": settings, "design_values": g.values, "settings_units": problem.per_gait_params().iter().map(|n| shown(problem, 0.0, n).1).collect::<Vec<_>>()})
        })
        .collect()
}

/// The per-gait table of a set's result, with the worst and mean J.
pub(crate) fn gaits_text(
    problem: &exolink::synthesis::Problem,
    gaits: &[exolink::synthesis::CaseOutcome],
    objective: exolink::synthesis::SetObjective,
) -> String {
    use std::fmt::Write;
    let names = problem.per_gait_params();
    let mut s = format!("{:<16} {:>10}  {}", "gait", "J", "feasible");
    for n in &names {
        let _ = write!(s, " {:>12}", format!("{n} ({})", shown(problem, 0.0, n).1));
    }
    s.push('\n');
    for g in gaits {
        let _ = write!(
            s,
            "{:<16} {:>10.6}  {:<8}",
            g.name,
            g.j,
            if g.violation == 0.0 { "yes" } else { "no" }
        );
        for (n, v) in &g.settings {
            let _ = write!(s, " {:>12.3}", shown(problem, *v, n).0);
        }
        s.push('\n');
    }
    let js: Vec<f64> = gaits.iter().map(|g| g.j).collect();
    let worst = js.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let _ = writeln!(
        s,
        "worst J {:.6}, weighted mean J {:.6} (objective: {})",
        worst,
        exolink::synthesis::SetObjective::Mean.combine(&js, &problem.gait_weights()),
        objective
    );
    s
}

/// Each gait's full parameter vector in an earlier result: a `synth --json` output's
/// `gaits` (by name), else its `design`, else a design file.
fn start_values(p: &Path) -> Result<Vec<(String, Vec<f64>)>> {
    let text = exolink::files::read_text_capped(p, exolink::io::project::MAX_PROJECT_BYTES, "results")
        .map_err(|e| anyhow::anyhow!("--start {}: {}", p.display(), e.reason()))?;
    let v: Value = serde_json::from_str(&text).with_context(|| format!("--start {}", p.display()))?;
    let gaits: Vec<(String, Vec<f64>)> = v["gaits"]
        .as_array()
        .map(|gs| {
            gs.iter()
                .filter_map(|g| {
                    let values: Option<Vec<f64>> = g["design_values"].as_array()?.iter().map(Value::as_f64).collect();
                    Some((g["name"].as_str()?.to_string(), values?))
                })
                .collect()
        })
        .unwrap_or_default();
    if !gaits.is_empty() {
        return Ok(gaits);
    }
    let design = if v.get("design").is_some_and(Value::is_object) {
        exolink::linkage::design::Design::from_json(&v["design"].to_string())
            .with_context(|| format!("--start {}: design", p.display()))?
    } else {
        design_from_arg(&p.display().to_string())?
    };
    Ok(vec![(String::new(), design.values)])
}

/// `synth --curve`: worst-case J against the number of adjustable parameters.
fn print_curve(
    design: &Design,
    set: &exolink::gait::set::GaitSet,
    problem: &exolink::synthesis::ProblemSettings,
    settings: &Settings,
    as_json: bool,
) -> Result<()> {
    anyhow::ensure!(
        !problem.adjustable.is_empty(),
        "--curve: give the adjustable parameters (--adjustable), in the order to add them"
    );
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let points = exolink::synthesis::adjustables_curve(design, set, problem, settings, &cancel, |p| {
        if !as_json {
            eprintln!(
                "{} adjustable: worst J {:.5}, median {:.5}{}",
                p.adjustable.len(),
                p.worst_j,
                p.median_j,
                if p.feasible { "" } else { " (infeasible)" }
            );
        }
    })?;
    if as_json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({ "gaits": set.cases.len(), "curve": points }))?
        );
        return Ok(());
    }
    println!(
        "{:>11}  {:>10}  {:>10}  {:>8}  {:>11}  adjustable",
        "adjustables", "worst J", "median J", "feasible", "evaluations"
    );
    for p in &points {
        println!(
            "{:>11}  {:>10.5}  {:>10.5}  {:>8}  {:>11}  {}",
            p.adjustable.len(),
            p.worst_j,
            p.median_j,
            if p.feasible { "yes" } else { "no" },
            p.evaluations,
            if p.adjustable.is_empty() {
                "-".to_string()
            } else {
                p.adjustable.join(", ")
            }
        );
    }
    Ok(())
}

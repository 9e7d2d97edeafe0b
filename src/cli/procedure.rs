//! `exolink procedure`: the thesis design procedure.

use super::*;

/// Options of `exolink procedure`.
#[derive(clap::Args, Debug)]
pub(crate) struct ProcedureArgs {
    /// Outputs to synthesise: `hip` (the four-bar only) or `hip,knee`.
    #[arg(long, default_value = "hip,knee")]
    outputs: String,
    /// Try the whole leg family (54 designs) instead of the thesis's 14.
    #[arg(long)]
    all: bool,
    /// Stop at the first acceptable design instead of running every candidate.
    #[arg(long)]
    first: bool,
    /// Time for the hip four-bar.
    #[arg(long, default_value = "5s", value_parser = parse_duration)]
    hip_budget: std::time::Duration,
    /// Time per knee candidate.
    #[arg(long, default_value = "10s", value_parser = parse_duration)]
    budget: std::time::Duration,
    /// Largest acceptable max error of the hip (rad).
    #[arg(long, default_value_t = 0.1, value_parser = positive(std::f64::consts::PI, "rad"))]
    max_hip_error: f64,
    /// Largest acceptable max error of the knee (rad).
    #[arg(long, default_value_t = 0.15, value_parser = positive(std::f64::consts::PI, "rad"))]
    max_knee_error: f64,
    /// A project file: its gait, thigh length (from its design), ξ, transmission
    /// limit, largest link and seed are the defaults of the options below.
    #[arg(long)]
    study: Option<PathBuf>,
    /// Engineering limits: `buildable` (every Assur group's transmission angle at least 30°,
    /// hole centres on one part at least the hardware's bore plus two webs apart) or
    /// `thesis` (the thesis's problem, without those two); default: the study's (a new
    /// study, a design code or a design file: buildable).
    #[arg(long, value_parser = ["buildable", "thesis"])]
    problem: Option<String>,
    /// Singularity margin ξ (mm); default: the study's (5).
    #[arg(long, value_parser = xi_mm)]
    xi: Option<f64>,
    /// Largest link length (mm); default: the study's, if any.
    #[arg(long, value_parser = length_mm)]
    max_link: Option<f64>,
    /// The user's thigh length (mm); default: the study design's.
    #[arg(long, value_parser = real(100.0, 1000.0, "mm"))]
    thigh: Option<f64>,
    /// Reference gait replacing the study's: a table, an `exolink-gait` file or a lab
    /// file (C3D, .mot/.sto, CSV); default: the study's gait or set, else thesis Table
    /// 4.1. Repeat it, give a long table or an `exolink-gait-set` file for candidates
    /// that each serve several gaits (each gait at its own phase offset).
    #[arg(long)]
    gait: Vec<PathBuf>,
    /// How a set's gaits make each candidate's objective: `worst` (min–max) or `mean`;
    /// default: the study's (worst).
    #[arg(long, value_enum)]
    set_objective: Option<exolink::synthesis::SetObjective>,
    /// Random seed; default: the study's (1).
    #[arg(long)]
    seed: Option<u64>,
    /// Write `results.csv` and one design file per candidate into DIR.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the table as JSON.
    #[arg(long)]
    json: bool,
    /// Let a row replace its file in --out even when it is infeasible or worse than
    /// the feasible design already there (else it goes beside it, e.g.
    /// `D112.infeasible.json`).
    #[arg(long)]
    force: bool,
}

/// Saves one row's design with [`exolink::io::project::save_result`], judged under the
/// procedure's constraints.
fn save_row(
    r: &exolink::synthesis::procedure::Row,
    set: &exolink::gait::set::GaitSet,
    problem: &exolink::synthesis::ProblemSettings,
    out: &Path,
    force: bool,
) -> Result<exolink::io::project::Saved> {
    if !r.gaits.is_empty() && out.exists() && !force {
        // A design file holds no per-gait settings: the one there cannot be scored
        // over the set, so it is kept and the row goes beside it.
        let path = exolink::linkage::design::sibling_path(out, "set");
        r.result.save(&path)?;
        return Ok(exolink::io::project::Saved {
            message: format!(
                "{} exists and a gait set's result cannot be scored against a design alone: it is kept and the row was written to {} (--force replaces it)",
                out.display(),
                path.display()
            ),
            path,
            replaced_as_asked: false,
        });
    }
    let p = exolink::synthesis::Problem::new(&r.result, &set.cases[0].gait, problem.clone())?;
    // The row's own verdict where its values are not this problem's (a fixed thigh).
    let fitness = p.fitness_of(&r.result.values).unwrap_or(exolink::synthesis::Fitness {
        violation: if r.feasible { 0.0 } else { 1.0 },
        j: r.objective_j.unwrap_or(f64::INFINITY),
    });
    exolink::io::project::save_result(&p, &r.result, fitness, out, force)
        .with_context(|| format!("cannot write {}", out.display()))
}

/// `exolink procedure`.
pub(crate) fn procedure(a: &ProcedureArgs) -> Result<()> {
    use exolink::synthesis::ProblemSettings;
    use exolink::synthesis::procedure::{Candidates, ProcedureSettings, run_procedure, table_csv};
    let hip_only = match a.outputs.replace(' ', "").as_str() {
        "hip" => true,
        "hip,knee" | "knee,hip" => false,
        other => anyhow::bail!("--outputs must be `hip` or `hip,knee`, got `{other}`"),
    };
    let study = with_problem(load_study(a.study.as_deref())?, a.problem.as_deref())?;
    let only = SetArgs {
        adjustable: Vec::new(),
        set_objective: a.set_objective,
    };
    let study = study_with_set(study, &a.gait, &only)?;
    if !study.gait_set.adjustable.is_empty() {
        eprintln!(
            "note: the study's adjustable parameters are its design's; the procedure's candidates are other types and adjust only each gait's phase"
        );
    }
    let set = study.gait_set_cases();
    let base = study.procedure_settings();
    let settings = ProcedureSettings {
        hip_budget: a.hip_budget,
        candidate_budget: a.budget,
        generations: None,
        candidates: if a.all { Candidates::All } else { Candidates::Thesis },
        stop_at_first_acceptable: a.first,
        max_error_rad: vec![("hip".into(), a.max_hip_error), ("knee".into(), a.max_knee_error)],
        problem: ProblemSettings {
            xi_mm: a.xi.unwrap_or(base.problem.xi_mm),
            max_link_mm: a.max_link.or(base.problem.max_link_mm),
            thigh_mm: a.thigh.or(base.problem.thigh_mm),
            ..base.problem.clone()
        },
        seed: a.seed.unwrap_or(base.seed),
        hip_only,
    };
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let quiet = a.json;
    let settings = ProcedureSettings {
        problem: ProblemSettings {
            set_objective: study.gait_set.objective,
            ..settings.problem
        },
        ..settings
    };
    if let Some(dir) = &a.out {
        // Before the search: a run must not end by refusing its folder.
        exolink::files::check_output_dir(dir)?;
    }
    let result = run_procedure(&set, &settings, &cancel, |r| {
        if !quiet {
            eprintln!(
                "  {:<8} {} J {}",
                r.design,
                if r.acceptable {
                    "acceptable"
                } else if r.feasible {
                    "feasible  "
                } else {
                    "infeasible"
                },
                r.objective_j.map_or("-".into(), |j| format!("{j:.5}"))
            );
        }
    })?;
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        exolink::files::write_atomic(&dir.join("results.csv"), table_csv(&result).as_bytes())?;
        for r in std::iter::once(&result.hip).chain(&result.table) {
            let out = dir.join(format!("{}.json", r.design));
            let saved = save_row(r, &set, &settings.problem, &out, a.force)?;
            if !saved.replaced_as_asked {
                eprintln!("{}: {}", r.design, saved.message);
            }
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
        return Ok(());
    }
    println!(
        "\n{:<8} {:<5} {:>10} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9}  status",
        "design", "type", "J", "hip max", "hip RMS", "knee max", "knee RMS", "margin mm", "largest"
    );
    for r in std::iter::once(&result.hip).chain(&result.table) {
        let e = |n: &str| {
            r.errors
                .iter()
                .find(|e| e.name == n)
                .map_or(("-".to_string(), "-".to_string()), |e| {
                    (format!("{:.4}", e.max_rad), format!("{:.4}", e.rms_rad))
                })
        };
        let (hm, hr) = e("hip");
        let (km, kr) = e("knee");
        println!(
            "{:<8} {:<5} {:>10} {hm:>9} {hr:>9} {km:>9} {kr:>9} {:>10} {:>9.1}  {}",
            r.design,
            r.type_name,
            r.objective_j.map_or("-".into(), |j| format!("{j:.5}")),
            r.min_margin_mm.map_or("-".into(), |m| format!("{m:.2}")),
            r.largest_link_mm,
            if r.acceptable {
                "acceptable"
            } else if r.feasible {
                "feasible"
            } else {
                "infeasible"
            }
        );
    }
    if !result.skipped.is_empty() {
        println!(
            "not run (an acceptable design was found first): {}",
            result.skipped.join(" ")
        );
    }
    if let Some(dir) = &a.out {
        println!("wrote {}", dir.display());
    }
    Ok(())
}

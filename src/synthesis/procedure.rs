//! The thesis's design procedure (Fig. 3.5): synthesise the driving four-bar for the
//! hip alone, then every knee candidate from type synthesis (seeded with that
//! four-bar), and rank them in a results table like thesis Table 4.3.

use crate::analysis::evaluate::{Evaluator, evaluate};
use crate::gait::Gait;
use crate::linkage::design::Design;
use crate::linkage::model::Unit;
use crate::structure::{LinkageType, leg_family, leg_fourbar};
use crate::synthesis::{Outcome, Problem, ProblemSettings, Settings, SynthError, run};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Which knee candidates to try.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Candidates {
    /// The thesis's five types (14 designs).
    Thesis,
    /// The whole leg family (54 designs).
    All,
}

/// Settings of a procedure run.
#[derive(Clone, Debug, PartialEq)]
pub struct ProcedureSettings {
    /// Time for the hip four-bar.
    pub hip_budget: Duration,
    /// Time per knee candidate.
    pub candidate_budget: Duration,
    /// Generations for the hip four-bar and for each candidate instead of the time
    /// budgets: a result that is the same on any machine and load.
    pub generations: Option<(usize, usize)>,
    /// Which candidates.
    pub candidates: Candidates,
    /// Stop after the first batch that yields an acceptable design (candidates are
    /// tried in order, as many at once as there are threads), or run them all.
    pub stop_at_first_acceptable: bool,
    /// Largest acceptable max error per output (rad), e.g. hip 0.1, knee 0.15.
    pub max_error_rad: Vec<(String, f64)>,
    /// Constraint settings (ξ, largest link, thigh length, …).
    pub problem: ProblemSettings,
    /// Base seed; candidate k uses seed + k.
    pub seed: u64,
    /// Hip only: stop after the four-bar.
    pub hip_only: bool,
}

impl Default for ProcedureSettings {
    fn default() -> Self {
        Self {
            hip_budget: Duration::from_secs(5),
            candidate_budget: Duration::from_secs(10),
            generations: None,
            candidates: Candidates::Thesis,
            stop_at_first_acceptable: false,
            max_error_rad: vec![("hip".into(), 0.1), ("knee".into(), 0.15)],
            problem: ProblemSettings::default(),
            seed: 1,
            hip_only: false,
        }
    }
}

/// Per-output errors of a result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OutputErrors {
    /// Output name.
    pub name: String,
    /// Max |error| (rad).
    pub max_rad: f64,
    /// RMS error (rad).
    pub rms_rad: f64,
}

/// One row of the results table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Design code, e.g. `D112`.
    pub design: String,
    /// The stable type name.
    pub type_name: String,
    /// All constraints met.
    pub feasible: bool,
    /// Feasible and every max error under its threshold.
    pub acceptable: bool,
    /// Objective J (rad²), when it closes at every reference point.
    pub objective_j: Option<f64>,
    /// Errors per output.
    pub errors: Vec<OutputErrors>,
    /// Smallest singularity margin of any dyad (mm); `None` when not evaluated.
    pub min_margin_mm: Option<f64>,
    /// Longest free link length (mm).
    pub largest_link_mm: f64,
    /// Seconds spent.
    pub elapsed_s: f64,
    /// For an infeasible result: why.
    pub diagnosis: Option<String>,
    /// The synthesised design.
    #[serde(skip)]
    pub result: Design,
}

/// The whole procedure's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProcedureResult {
    /// Step one: the hip four-bar.
    pub hip: Row,
    /// Knee candidates, best first (acceptable, then feasible, then by J).
    pub table: Vec<Row>,
    /// Candidates not run because an acceptable design was found first.
    pub skipped: Vec<String>,
}

fn row(
    problem: &Problem,
    gait: &Gait,
    out: &Outcome,
    code: &str,
    t: &LinkageType,
    thresholds: &[(String, f64)],
) -> Row {
    let design = problem.design(&out.best.values, code);
    let ev = Evaluator::new(gait, &design.linkage).ok();
    let e = ev
        .as_ref()
        .map(|ev| evaluate(ev, &design.prepare(), crate::linkage::sweep::DEFAULT_SWEEP_SAMPLES));
    let errors: Vec<OutputErrors> = e
        .as_ref()
        .map(|e| {
            e.outputs
                .iter()
                .map(|o| OutputErrors {
                    name: o.name.clone(),
                    max_rad: o.max_error_rad,
                    rms_rad: o.rms_error_rad,
                })
                .collect()
        })
        .unwrap_or_default();
    let acceptable = out.feasible
        && errors.iter().all(|o| {
            thresholds
                .iter()
                .find(|(n, _)| *n == o.name)
                .is_none_or(|(_, th)| o.max_rad <= *th)
        });
    let largest = design
        .linkage
        .params
        .iter()
        .zip(&design.values)
        .filter(|(p, _)| p.unit == Unit::Millimetre && !p.fixed)
        .map(|(_, &v)| v)
        .fold(0.0, f64::max);
    Row {
        design: code.into(),
        type_name: t.name.clone(),
        feasible: out.feasible,
        acceptable,
        objective_j: e.as_ref().and_then(|e| e.objective_j),
        errors,
        min_margin_mm: e.as_ref().map(|e| e.sweep.min_margin_mm()).filter(|m| m.is_finite()),
        largest_link_mm: largest,
        elapsed_s: out.elapsed_s,
        diagnosis: out.diagnosis.clone(),
        result: design,
    }
}

fn blank_design(t: &LinkageType, code: &str) -> Result<Design, SynthError> {
    t.blank_design(code).map_err(|e| SynthError::Settings(e.to_string()))
}

/// Runs the procedure. `on_row` is called as each candidate finishes.
pub fn run_procedure(
    gait: &Gait,
    settings: &ProcedureSettings,
    cancel: &AtomicBool,
    on_row: impl Fn(&Row) + Sync,
) -> Result<ProcedureResult, SynthError> {
    // 1. The driving four-bar for the hip alone.
    let fourbar = leg_fourbar();
    let code = "K1";
    let hip_design = blank_design(&fourbar, "1")?;
    let mut hip_problem_settings = settings.problem.clone();
    hip_problem_settings
        .fixed
        .retain(|(n, _)| hip_design.linkage.param_id(n).is_some());
    let hip_problem = Problem::new(&hip_design, gait, hip_problem_settings)?;
    let hip_settings = Settings {
        budget: settings.generations.is_none().then_some(settings.hip_budget),
        generations: settings.generations.map(|g| g.0),
        seed: settings.seed,
        ..Settings::default()
    };
    let hip_out = run(&hip_problem, &hip_settings, cancel, |_, _| {});
    let hip = row(&hip_problem, gait, &hip_out, code, &fourbar, &settings.max_error_rad);
    on_row(&hip);
    if settings.hip_only || cancel.load(Ordering::Relaxed) {
        return Ok(ProcedureResult {
            hip,
            table: Vec::new(),
            skipped: Vec::new(),
        });
    }
    // The four-bar's values seed every candidate (same parameter names).
    let hints: Vec<(String, f64)> = hip_problem
        .linkage
        .params
        .iter()
        .zip(&hip_out.best.values)
        .map(|(p, &v)| (p.name.clone(), v))
        .collect();

    // 2. Knee candidates in order, as many at once as there are threads.
    let types: Vec<LinkageType> = leg_family()
        .into_iter()
        .filter(|t| settings.candidates == Candidates::All || t.in_thesis_count)
        .collect();
    let jobs: Vec<(LinkageType, String)> = types
        .iter()
        .flat_map(|t| t.configurations().into_iter().map(move |c| (t.clone(), c)))
        .collect();
    let width = rayon::current_num_threads().max(1);
    let mut table = Vec::new();
    let mut skipped = Vec::new();
    for (bi, batch) in jobs.chunks(width).enumerate() {
        if cancel.load(Ordering::Relaxed)
            || (settings.stop_at_first_acceptable && table.iter().any(|r: &Row| r.acceptable))
        {
            skipped.extend(batch.iter().map(|(t, c)| format!("{}{c}", t.display_name())));
            continue;
        }
        let rows: Vec<Result<Row, SynthError>> = batch
            .par_iter()
            .enumerate()
            .map(|(k, (t, c))| {
                let name = format!("{}{c}", t.display_name());
                let design = blank_design(t, c)?;
                let problem = Problem::new(&design, gait, settings.problem.clone())?;
                let s = Settings {
                    budget: settings.generations.is_none().then_some(settings.candidate_budget),
                    generations: settings.generations.map(|g| g.1),
                    seed: settings.seed + (bi * width + k) as u64 + 1,
                    hints: hints.clone(),
                    ..Settings::default()
                };
                let out = run(&problem, &s, cancel, |_, _| {});
                let r = row(&problem, gait, &out, &name, t, &settings.max_error_rad);
                on_row(&r);
                Ok(r)
            })
            .collect();
        for r in rows {
            table.push(r?);
        }
    }
    table.sort_by(|a, b| {
        let key = |r: &Row| (!r.acceptable, !r.feasible);
        key(a).cmp(&key(b)).then(
            a.objective_j
                .unwrap_or(f64::INFINITY)
                .total_cmp(&b.objective_j.unwrap_or(f64::INFINITY)),
        )
    });
    Ok(ProcedureResult { hip, table, skipped })
}

/// The results table as CSV (one row per design; errors in rad, lengths in mm).
pub fn table_csv(result: &ProcedureResult) -> String {
    let mut t = crate::text::CsvTable::new([
        "design",
        "type",
        "feasible",
        "acceptable",
        "objective_j",
        "hip_max_error_rad",
        "hip_rms_error_rad",
        "knee_max_error_rad",
        "knee_rms_error_rad",
        "min_margin_mm",
        "largest_link_mm",
        "elapsed_s",
    ]);
    for r in std::iter::once(&result.hip).chain(&result.table) {
        let err = |n: &str| {
            r.errors
                .iter()
                .find(|e| e.name == n)
                .map_or((String::new(), String::new()), |e| {
                    (format!("{:.6}", e.max_rad), format!("{:.6}", e.rms_rad))
                })
        };
        let (hm, hr) = err("hip");
        let (km, kr) = err("knee");
        t.row([
            r.design.clone(),
            r.type_name.clone(),
            r.feasible.to_string(),
            r.acceptable.to_string(),
            r.objective_j.map_or(String::new(), |j| format!("{j:.6}")),
            hm,
            hr,
            km,
            kr,
            r.min_margin_mm.map_or(String::new(), |m| format!("{m:.3}")),
            format!("{:.3}", r.largest_link_mm),
            format!("{:.2}", r.elapsed_s),
        ]);
    }
    t.finish()
}

//! The thesis's design procedure (Fig. 3.5): synthesise the driving four-bar for the
//! hip alone, then every knee candidate from type synthesis (seeded with that
//! four-bar), and rank them in a results table like thesis Table 4.3. Over a gait set
//! every candidate is one machine for all its gaits, each gait at its own phase
//! offset ([`Problem::for_set`]), ranked by the set's objective and its worst errors.

use crate::analysis::evaluate::{Evaluator, evaluate};
use crate::gait::set::GaitSet;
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
    /// Over a gait set: each gait's settings, J and violation (empty for one gait).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub gaits: Vec<crate::synthesis::CaseOutcome>,
    /// The synthesised design (over a gait set, at the first gait's settings).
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

/// One gait's evaluation of a result: per-output errors, J and the smallest margin.
fn evaluate_gait(gait: &crate::gait::Gait, design: &Design) -> Option<crate::analysis::evaluate::Evaluation> {
    let ev = Evaluator::new(gait, &design.linkage).ok()?;
    Some(evaluate(
        &ev,
        &design.prepare(),
        crate::linkage::sweep::DEFAULT_SWEEP_SAMPLES,
    ))
}

/// The errors of every gait at its own settings folded into one row's: each output's
/// largest max and RMS error over the gaits, J combined by the set's objective (the
/// single gait's J without a set), the smallest margin.
fn set_errors(
    problem: &Problem,
    set: &GaitSet,
    out: &Outcome,
    design: &Design,
) -> (Vec<OutputErrors>, Option<f64>, Option<f64>) {
    let values: Vec<&[f64]> = if out.gaits.is_empty() {
        vec![&out.best.values]
    } else {
        out.gaits.iter().map(|g| g.values.as_slice()).collect()
    };
    let mut errors: Vec<OutputErrors> = Vec::new();
    let (mut js, mut margin) = (Vec::new(), None::<f64>);
    for (case, v) in set.cases.iter().zip(values) {
        let at = Design {
            values: v.to_vec(),
            ..design.clone()
        };
        let Some(e) = evaluate_gait(&case.gait, &at) else {
            js.push(None);
            continue;
        };
        js.push(e.objective_j);
        let m = e.sweep.min_margin_mm();
        margin = Some(margin.map_or(m, |x| x.min(m)));
        for o in &e.outputs {
            match errors.iter_mut().find(|x| x.name == o.name) {
                Some(x) => {
                    x.max_rad = x.max_rad.max(o.max_error_rad);
                    x.rms_rad = x.rms_rad.max(o.rms_error_rad);
                }
                None => errors.push(OutputErrors {
                    name: o.name.clone(),
                    max_rad: o.max_error_rad,
                    rms_rad: o.rms_error_rad,
                }),
            }
        }
    }
    let js: Option<Vec<f64>> = js.into_iter().collect();
    let j = js.map(|js| problem.settings().set_objective.combine(&js, &problem.gait_weights()));
    (errors, j, margin.filter(|m| m.is_finite()))
}

fn row(
    problem: &Problem,
    set: &GaitSet,
    out: &Outcome,
    code: &str,
    t: &LinkageType,
    thresholds: &[(String, f64)],
) -> Row {
    let design = problem.design(&out.best.values, code);
    let (errors, objective_j, min_margin_mm) = set_errors(problem, set, out, &design);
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
        objective_j,
        errors,
        min_margin_mm,
        largest_link_mm: largest,
        elapsed_s: out.elapsed_s,
        diagnosis: out.diagnosis.clone(),
        gaits: out.gaits.clone(),
        result: design,
    }
}

fn blank_design(t: &LinkageType, code: &str) -> Result<Design, SynthError> {
    t.blank_design(code).map_err(|e| SynthError::Settings(e.to_string()))
}

/// Runs the procedure over `set` (one gait: [`GaitSet::single`]). `on_row` is called
/// as each candidate finishes. A set's adjustable parameters
/// ([`ProblemSettings::adjustable`]) are the study design's, so none carries over to
/// the candidates, which are other types: each gait gets its own phase offset.
pub fn run_procedure(
    set: &GaitSet,
    settings: &ProcedureSettings,
    cancel: &AtomicBool,
    on_row: impl Fn(&Row) + Sync,
) -> Result<ProcedureResult, SynthError> {
    // 1. The driving four-bar for the hip alone.
    let fourbar = leg_fourbar();
    let code = "K1";
    let hip_design = blank_design(&fourbar, "1")?;
    let mut hip_problem_settings = settings.problem.clone();
    hip_problem_settings.adjustable.clear();
    hip_problem_settings
        .fixed
        .retain(|(n, _)| hip_design.linkage.param_id(n).is_some());
    let hip_problem = Problem::for_set(&hip_design, set, hip_problem_settings)?;
    let hip_settings = Settings {
        budget: settings.generations.is_none().then_some(settings.hip_budget),
        generations: settings.generations.map(|g| g.0),
        seed: settings.seed,
        ..Settings::default()
    };
    let hip_out = run(&hip_problem, &hip_settings, cancel, |_, _| {});
    let hip = row(&hip_problem, set, &hip_out, code, &fourbar, &settings.max_error_rad);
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
                let candidate = ProblemSettings {
                    adjustable: Vec::new(),
                    ..settings.problem.clone()
                };
                let problem = Problem::for_set(&design, set, candidate)?;
                let s = Settings {
                    budget: settings.generations.is_none().then_some(settings.candidate_budget),
                    generations: settings.generations.map(|g| g.1),
                    seed: settings.seed + (bi * width + k) as u64 + 1,
                    hints: hints.clone(),
                    ..Settings::default()
                };
                let out = run(&problem, &s, cancel, |_, _| {});
                let r = row(&problem, set, &out, &name, t, &settings.max_error_rad);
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

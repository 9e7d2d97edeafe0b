//! Synthesis for a gait set: one machine for several gaits (speeds, patients). The
//! shared parameters are one set of genes; each per-gait parameter — the crank's start,
//! so each gait's phase offset is free, and every adjustable one (a slot or a row of
//! holes) — has one gene per gait. The objective is the worst J over the set or the
//! weighted mean, and every gait's constraints must hold at its own settings.

use super::{EvalScratch, Fitness, Problem, ProblemSettings, SynthError, loop_violation};
use crate::analysis::evaluate::Evaluator;
use crate::gait::set::GaitSet;
use crate::linkage::design::Design;
use crate::linkage::model::{ParamId, ParamSpec, Unit};
use serde::{Deserialize, Serialize};

/// A parameter the built machine can change between gaits: a slot (any value in its
/// range) or a row of holes (`lower`, `lower + step`, … up to `upper`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adjustable {
    /// The parameter.
    pub name: String,
    /// Smallest setting (the parameter's unit: mm or rad).
    pub lower: f64,
    /// Largest setting.
    pub upper: f64,
    /// Hole pitch (same unit), or `None` for a slot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
}

/// How a gait set's J values make one objective.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum SetObjective {
    /// The worst J over the set (min–max: every gait served).
    #[default]
    Worst,
    /// The weighted mean J.
    Mean,
}

impl std::fmt::Display for SetObjective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SetObjective::Worst => "the worst gait's J",
            SetObjective::Mean => "the weighted mean J",
        })
    }
}

impl SetObjective {
    /// The objective of per-gait `js` with normalised `weights`.
    pub fn combine(self, js: &[f64], weights: &[f64]) -> f64 {
        match self {
            SetObjective::Worst => js.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            SetObjective::Mean => js.iter().zip(weights).map(|(j, w)| j * w).sum(),
        }
    }
}

impl Adjustable {
    /// Parses `NAME=LO..HI` (a slot) or `NAME=LO..HI/STEP` (a row of holes), in the
    /// parameter's unit (mm, or rad for angles).
    pub fn parse(spec: &str) -> Result<Adjustable, String> {
        let bad = || format!("`{spec}`: expected NAME=LO..HI or NAME=LO..HI/STEP (e.g. l5=80..120/5)");
        let (name, range) = spec.split_once('=').ok_or_else(bad)?;
        let (range, step) = match range.split_once('/') {
            Some((r, st)) => (r, Some(st.trim().parse::<f64>().map_err(|_| bad())?)),
            None => (range, None),
        };
        let (lo, hi) = range.split_once("..").ok_or_else(bad)?;
        let num = |t: &str| t.trim().parse::<f64>().map_err(|_| bad());
        Ok(Adjustable {
            name: name.trim().to_string(),
            lower: num(lo)?,
            upper: num(hi)?,
            step,
        })
    }

    /// A range inside what the parameter can be, on a free parameter.
    pub(super) fn check(&self, p: &ParamSpec) -> Result<(), SynthError> {
        let bad = |message: String| {
            Err(SynthError::BadBounds {
                name: self.name.clone(),
                message,
            })
        };
        if p.fixed {
            return bad("is fixed (a measured input) and cannot be adjustable".into());
        }
        if !(self.lower.is_finite() && self.upper.is_finite() && self.lower < self.upper) {
            return bad(format!(
                "adjustable range {} .. {} is not usable",
                self.lower, self.upper
            ));
        }
        if p.unit == Unit::Millimetre && self.lower <= 0.0 {
            return bad(format!(
                "a length's adjustable range must be positive, got {}",
                self.lower
            ));
        }
        if let Some(st) = self.step
            && !(st.is_finite() && st > 0.0 && (self.upper - self.lower) / st <= 10_000.0)
        {
            return bad(format!(
                "hole pitch must be > 0 and give at most 10 000 holes, got {st}"
            ));
        }
        Ok(())
    }

    /// The setting nearest `v`: itself in a slot, the nearest hole in a row.
    pub fn settle(&self, v: f64) -> f64 {
        match self.step {
            None => v.clamp(self.lower, self.upper),
            Some(st) => {
                let n = self.hole_count().saturating_sub(1) as f64;
                let k = ((v - self.lower) / st).round().clamp(0.0, n);
                self.lower + k * st
            }
        }
    }

    /// Holes in a row (`lower`, `lower + step`, … not past `upper`); 1 for a slot.
    pub fn hole_count(&self) -> usize {
        self.step
            .map_or(1, |st| ((self.upper - self.lower) / st + 1e-9).floor() as usize + 1)
    }

    /// The settings a row of holes offers, in order; empty for a slot.
    pub fn holes(&self) -> Vec<f64> {
        self.step.map_or_else(Vec::new, |st| {
            (0..self.hole_count()).map(|k| self.lower + k as f64 * st).collect()
        })
    }
}

/// A parameter set per gait: its id, its gene among the free ones (the first gait's),
/// and its holes where it is a row of them.
#[derive(Clone, Debug)]
pub(super) struct PerGait {
    pub(super) id: ParamId,
    pub(super) gene: usize,
    pub(super) adjustable: Option<Adjustable>,
}

/// One gait of the set, prepared.
#[derive(Clone, Debug)]
pub(super) struct Case {
    pub(super) name: String,
    /// Normalised weight.
    pub(super) weight: f64,
    pub(super) evaluator: Evaluator,
    /// Parameters this gait sets whatever the genes (the patient's thigh); every gait
    /// lists the same ids.
    pub(super) fixed: Vec<(ParamId, f64)>,
}

/// The gaits of a set and what varies between them.
#[derive(Clone, Debug)]
pub(super) struct Cases {
    pub(super) list: Vec<Case>,
    pub(super) per_gait: Vec<PerGait>,
    pub(super) objective: SetObjective,
    /// Each gait's normalised weight, in order (kept, not rebuilt per evaluation).
    pub(super) weights: Vec<f64>,
}

/// One gait's part of a set's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaseOutcome {
    /// The gait.
    pub name: String,
    /// The machine's full parameter vector for this gait.
    pub values: Vec<f64>,
    /// J against this gait (rad²); infinite where it cannot close.
    pub j: f64,
    /// This gait's constraint violation (0: feasible at its settings).
    pub violation: f64,
    /// This gait's settings of the per-gait parameters: (name, value in its unit).
    pub settings: Vec<(String, f64)>,
}

impl Problem {
    /// Synthesis of one machine for every gait of `set`: `settings.adjustable` and the
    /// crank's start are set per gait, a gait's subject thigh sets the thigh for it, and
    /// `settings.set_objective` combines the gaits' J. A set of one gait without
    /// adjustables or subject is [`Problem::new`]'s problem.
    pub fn for_set(design: &Design, set: &GaitSet, settings: ProblemSettings) -> Result<Problem, SynthError> {
        set.check().map_err(|e| SynthError::Settings(e.to_string()))?;
        let objective = settings.set_objective;
        let adjustable = settings.adjustable.clone();
        let mut problem = Problem::new(design, &set.cases[0].gait, settings)?;
        let thigh = problem.linkage.thigh_param();
        let sized = thigh.is_some() && set.cases.iter().any(|c| c.subject.thigh_mm.is_some());
        if set.cases.len() == 1 && adjustable.is_empty() && !sized {
            return Ok(problem);
        }
        let (_, _, _, _, start) = problem.linkage.crank();
        let mut per_gait = Vec::new();
        if let Some(gene) = problem.free.iter().position(|&f| f == start) {
            per_gait.push(PerGait {
                id: start,
                gene,
                adjustable: None,
            });
        }
        for a in adjustable {
            let id = problem
                .linkage
                .param_id(&a.name)
                .ok_or_else(|| SynthError::UnknownParameter(a.name.clone()))?;
            if id == start {
                continue;
            }
            let gene = problem
                .free
                .iter()
                .position(|&f| f == id)
                .ok_or_else(|| SynthError::BadBounds {
                    name: a.name.clone(),
                    message: "is not free".into(),
                })?;
            per_gait.push(PerGait {
                id,
                gene,
                adjustable: Some(a),
            });
        }
        let weights = set.normalised_weights();
        let mut list = Vec::with_capacity(set.cases.len());
        for (c, w) in set.cases.iter().zip(weights) {
            let fixed = match (thigh, sized) {
                (Some(t), true) => vec![(t, c.subject.thigh_mm.unwrap_or(problem.base[t]))],
                _ => Vec::new(),
            };
            list.push(Case {
                name: c.name.clone(),
                weight: w,
                evaluator: Evaluator::new(&c.gait, &problem.linkage)?,
                fixed,
            });
        }
        for _ in 1..list.len() {
            for g in &per_gait {
                let (lo, hi, per) = (problem.lower[g.gene], problem.upper[g.gene], problem.periodic[g.gene]);
                problem.lower.push(lo);
                problem.upper.push(hi);
                problem.periodic.push(per);
            }
        }
        problem.cases = Some(Cases {
            weights: list.iter().map(|c| c.weight).collect(),
            list,
            per_gait,
            objective,
        });
        Ok(problem)
    }

    /// The design vector holding each gait's values of a set's earlier result (by gait
    /// name: each gait's full parameter vector): the shared genes from the first gait's,
    /// each gait's per-gait genes from its own (a gait missing there takes the first's).
    pub fn genes_of_gaits(&self, gaits: &[(String, Vec<f64>)]) -> Option<Vec<f64>> {
        let n = self.linkage.params.len();
        let first = gaits.first().filter(|g| g.1.len() == n)?;
        let mut x: Vec<f64> = self.free.iter().map(|&i| first.1[i]).collect();
        let Some(c) = &self.cases else {
            return Some(x);
        };
        let of = |k: usize| {
            gaits
                .iter()
                .find(|g| g.0 == c.list[k].name && g.1.len() == n)
                .map_or(&first.1, |g| &g.1)
        };
        for g in &c.per_gait {
            x[g.gene] = of(0)[g.id];
        }
        for k in 1..c.list.len() {
            x.extend(c.per_gait.iter().map(|g| of(k)[g.id]));
        }
        Some(x)
    }

    /// Gaits this problem serves (1 without a set).
    pub fn gait_count(&self) -> usize {
        self.cases.as_ref().map_or(1, |c| c.list.len())
    }

    /// The gaits' normalised weights (one 1 without a set).
    pub fn gait_weights(&self) -> Vec<f64> {
        self.cases.as_ref().map_or_else(|| vec![1.0], |c| c.weights.clone())
    }

    /// The parameters set per gait, by name (empty without a set).
    pub fn per_gait_params(&self) -> Vec<String> {
        self.cases.as_ref().map_or_else(Vec::new, |c| {
            c.per_gait
                .iter()
                .map(|g| self.linkage.params[g.id].name.clone())
                .collect()
        })
    }

    /// Writes gait `k`'s parameter values for design vector `x` into `values` (every
    /// parameter this gait's settings touch).
    fn load_case(&self, c: &Cases, x: &[f64], k: usize, values: &mut [f64]) {
        for (&i, &xi) in self.free.iter().zip(x) {
            values[i] = xi;
        }
        let nf = self.free.len();
        let np = c.per_gait.len();
        for (m, g) in c.per_gait.iter().enumerate() {
            let v = if k == 0 { x[g.gene] } else { x[nf + (k - 1) * np + m] };
            values[g.id] = g.adjustable.as_ref().map_or(v, |a| a.settle(v));
        }
        for &(id, v) in &c.list[k].fixed {
            values[id] = v;
        }
    }

    /// Prepares the linkage at gait `k`'s values for design vector `x` (in
    /// `s.prepared`); false where it cannot be.
    fn prepare_case<'s>(&'s self, c: &Cases, x: &[f64], k: usize, s: &mut EvalScratch<'s>) -> bool {
        self.load_case(c, x, k, &mut s.values);
        self.prepare_values(s)
    }

    /// Prepares gait `k`'s linkage for design vector `x` in `s` (its settings of a
    /// gait set's per-gait parameters); false where it cannot be prepared, or without a
    /// set.
    pub(super) fn prepare_gait<'s>(&'s self, x: &[f64], k: usize, s: &mut EvalScratch<'s>) -> bool {
        self.cases
            .as_ref()
            .is_some_and(|c| k < c.list.len() && self.prepare_case(c, x, k, s))
    }

    /// The design vector of a synthesis result over this problem: each gait's settings
    /// from its [`Outcome::gaits`](super::Outcome::gaits) where it has them, else the
    /// best candidate's values for every gait.
    pub fn genes_of_outcome(&self, out: &super::Outcome) -> Vec<f64> {
        let gaits: Vec<(String, Vec<f64>)> = out.gaits.iter().map(|g| (g.name.clone(), g.values.clone())).collect();
        self.genes_of_gaits(&gaits)
            .unwrap_or_else(|| self.genes(&out.best.values))
    }

    /// Gait `k`'s full parameter vector for design vector `x`.
    pub(super) fn case_values(&self, c: &Cases, x: &[f64], k: usize) -> Vec<f64> {
        let mut v = self.base.clone();
        self.load_case(c, x, k, &mut v);
        v
    }

    /// A set's fitness: every gait's constraints at its settings (violations summed), J
    /// combined by the set's objective. With a `threshold`, as [`Problem::evaluate`].
    pub(super) fn evaluate_set<'s>(
        &'s self,
        c: &Cases,
        x: &[f64],
        threshold: Option<&Fitness>,
        s: &mut EvalScratch<'s>,
    ) -> (Fitness, bool) {
        s.case_j.clear();
        let mut grashof = 0.0;
        let worst_bound = threshold.filter(|t| t.feasible() && c.objective == SetObjective::Worst);
        for (k, case) in c.list.iter().enumerate() {
            let ok = self.prepare_case(c, x, k, s);
            let Some(p) = s.prepared.as_ref().filter(|_| ok) else {
                return (Fitness::WORST, true);
            };
            p.rigid_positions_into(p.crank_angle(0.0), &mut s.rigid);
            let g: f64 = self.loops.iter().map(|l| loop_violation(p, l, &s.rigid)).sum();
            grashof += g;
            let j = case.evaluator.objective(p, &mut s.scratch).unwrap_or(f64::INFINITY);
            s.case_j.push(j);
            // The worst J can only grow with the gaits still to come.
            if let Some(t) = worst_bound
                && (g > 0.0 || j >= t.j)
            {
                return (Fitness { violation: grashof, j }, false);
            }
        }
        let j = c.objective.combine(&s.case_j, &c.weights);
        let cheap = Fitness { violation: grashof, j };
        if cheap.cannot_beat(threshold) {
            return (cheap, false);
        }
        s.slacks.clear();
        let mut v = grashof;
        for (k, case) in c.list.iter().enumerate() {
            let ok = self.prepare_case(c, x, k, s);
            let Some(p) = s.prepared.as_ref().filter(|_| ok) else {
                return (Fitness::WORST, true);
            };
            case.evaluator.feasibility(p, &mut s.scratch, &mut s.feasibility);
            let from = s.slacks.len();
            self.sweep_slacks(&s.feasibility, &mut s.slacks);
            v += s.slacks[from..].iter().map(|&g| (-g).max(0.0)).sum::<f64>();
            fold_worst(&mut s.set_worst, &s.feasibility, k == 0);
        }
        std::mem::swap(&mut s.feasibility, &mut s.set_worst);
        if !j.is_finite() && v == 0.0 {
            v = f64::MIN_POSITIVE;
        }
        (Fitness { violation: v, j }, true)
    }

    /// Each gait's part of design vector `x`: its full values, J, violation and
    /// settings. One entry, the whole problem's, without a set.
    pub fn case_outcomes(&self, x: &[f64]) -> Vec<CaseOutcome> {
        let Some(c) = &self.cases else {
            let (f, _) = self.evaluate(x, None, &mut self.scratch());
            return vec![CaseOutcome {
                name: self.evaluator.gait().source.clone(),
                values: self.values(x),
                j: f.j,
                violation: f.violation,
                settings: Vec::new(),
            }];
        };
        let mut s = self.scratch();
        (0..c.list.len())
            .map(|k| {
                let f = self.gait_fitness(c, x, k, &mut s);
                let values = self.case_values(c, x, k);
                CaseOutcome {
                    name: c.list[k].name.clone(),
                    settings: c
                        .per_gait
                        .iter()
                        .map(|g| (self.linkage.params[g.id].name.clone(), values[g.id]))
                        .collect(),
                    values,
                    j: f.j,
                    violation: f.violation,
                }
            })
            .collect()
    }

    /// What is still violated for the set's gait that violates most, by name.
    pub(super) fn diagnose_set(&self, x: &[f64]) -> Option<String> {
        let c = self.cases.as_ref()?;
        let outcomes = self.case_outcomes(x);
        let (k, worst) = outcomes
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.violation.total_cmp(&b.1.violation))?;
        let v = self.violations_against(&c.list[k].evaluator, &worst.values);
        Some(format!(
            "gait `{}`: {}",
            worst.name,
            super::restarts::describe(self, &v)
        ))
    }

    /// The gaits' weights in a local polish's residuals at `x`: the set's weights for
    /// the mean; for the worst case, weights that grow steeply with each gait's J
    /// (J/J_max to the 8th), so the polish works on the gaits that set the worst J.
    pub(super) fn polish_weights(&self, x: &[f64], s: &mut EvalScratch<'_>) -> Vec<f64> {
        let Some(c) = &self.cases else {
            return Vec::new();
        };
        let weights = c.weights.clone();
        if c.objective == SetObjective::Mean {
            return weights;
        }
        let js: Vec<f64> = (0..c.list.len())
            .map(|k| {
                self.load_case(c, x, k, &mut s.values);
                self.linkage
                    .prepare(&s.values)
                    .ok()
                    .and_then(|p| c.list[k].evaluator.objective(&p, &mut s.scratch).ok())
                    .unwrap_or(f64::INFINITY)
            })
            .collect();
        let top = js.iter().copied().fold(0.0, f64::max);
        if !(top.is_finite() && top > 0.0) {
            return weights;
        }
        let raw: Vec<f64> = js.iter().map(|j| (j / top).powi(8)).collect();
        let total: f64 = raw.iter().sum();
        raw.iter().map(|r| r / total).collect()
    }

    /// A set's residuals (each gait's weighted by √λ) and every gait's slacks at `x`,
    /// for the local polish; `None` where a gait does not close.
    pub(super) fn set_residuals_and_slacks<'p>(
        &'p self,
        x: &[f64],
        s: &mut EvalScratch<'p>,
        r: &mut Vec<f64>,
        g: &mut Vec<f64>,
    ) -> Option<()> {
        let c = self.cases.as_ref()?;
        r.clear();
        g.clear();
        let mut one = Vec::new();
        for (k, case) in c.list.iter().enumerate() {
            self.load_case(c, x, k, &mut s.values);
            let p = self.linkage.prepare(&s.values).ok()?;
            case.evaluator.residuals(&p, &mut s.scratch, &mut one).ok()?;
            let w = s.case_lambda.get(k).copied().unwrap_or(case.weight).sqrt();
            r.extend(one.iter().map(|v| v * w));
            p.rigid_positions_into(p.crank_angle(0.0), &mut s.rigid);
            case.evaluator.feasibility(&p, &mut s.scratch, &mut s.feasibility);
            for l in &self.loops {
                g.extend(super::loop_slacks(&p, l, &s.rigid));
            }
            self.sweep_slacks(&s.feasibility, g);
        }
        Some(())
    }
}

/// The settings that serve `case` best with every shared parameter of `design` held:
/// the crank's start (the gait's phase offset) and each of `settings.adjustable`
/// within its range, found by a small seeded search (population 16, 150 generations,
/// the design's own values a hint) and polished. The fit minimises J under closure, ξ
/// and the gait's joint limits; the returned violation is under all of `settings`.
pub fn fit_gait(
    design: &Design,
    case: &crate::gait::set::GaitCase,
    settings: &ProblemSettings,
) -> Result<CaseOutcome, SynthError> {
    let lk = &design.linkage;
    let (_, _, _, _, start) = lk.crank();
    let start_name = lk.params[start].name.clone();
    let per: Vec<&str> = std::iter::once(start_name.as_str())
        .chain(settings.adjustable.iter().map(|a| a.name.as_str()))
        .collect();
    let fixed: Vec<(String, f64)> = lk
        .params
        .iter()
        .zip(&design.values)
        .filter(|(p, _)| !p.fixed && !per.contains(&p.name.as_str()))
        .map(|(p, &v)| (p.name.clone(), v))
        .collect();
    let one = GaitSet {
        cases: vec![crate::gait::set::GaitCase {
            name: case.name.clone(),
            ..case.clone()
        }],
    };
    let fit_settings = ProblemSettings {
        fixed,
        bounds: settings
            .bounds
            .iter()
            .filter(|b| per.contains(&b.0.as_str()))
            .cloned()
            .collect(),
        min_transmission_deg: None,
        min_hole_distance_mm: None,
        max_extent_mm: None,
        max_footprint_mm: None,
        ..settings.clone()
    };
    let fit = Problem::for_set(design, &one, fit_settings.clone())?;
    let run = super::Settings {
        population: 16,
        generations: Some(150),
        budget: None,
        polish_evaluations: 400,
        local_search_every: 0,
        restart_after: 40,
        hints: per
            .iter()
            .filter_map(|n| lk.param_id(n).map(|i| (n.to_string(), design.values[i])))
            .collect(),
        ..super::Settings::default()
    };
    let out = super::run(&fit, &run, &std::sync::atomic::AtomicBool::new(false), |_, _| {});
    let mut best = fit
        .case_outcomes(&fit.genes(&out.best.values))
        .into_iter()
        .next()
        .ok_or(SynthError::NothingFree)?;
    if best.settings.is_empty() {
        best.settings = per
            .iter()
            .filter_map(|n| lk.param_id(n).map(|i| (n.to_string(), best.values[i])))
            .collect();
    }
    best.name = case.name.clone();
    let full = Problem::for_set(
        design,
        &one,
        ProblemSettings {
            fixed: fit_settings.fixed,
            ..settings.clone()
        },
    )?;
    best.violation = full.fitness_of(&best.values).map_or(f64::INFINITY, |f| f.violation);
    Ok(best)
}

/// One point of the curve "adjustable parameters against worst-case J".
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CurvePoint {
    /// The parameters adjustable at this point (the first k of the settings').
    pub adjustable: Vec<String>,
    /// The synthesised machine's worst J over the set (rad²).
    pub worst_j: f64,
    /// Its median J (the upper of the two middle ones for an even count).
    pub median_j: f64,
    /// Whether every gait's constraints hold.
    pub feasible: bool,
    /// Evaluations the synthesis made.
    pub evaluations: u64,
    /// Each gait's settings and J.
    pub gaits: Vec<CaseOutcome>,
}

/// One machine synthesised over `set` with none, the first, the first two, … of
/// `problem.adjustable`, each run of `run` starting from the previous one's machine
/// and settings (so adding an adjustable starts where fewer ended; the first from
/// `design`'s values), every adjustable's range bounding its link while it is still
/// fixed: worst-case J against the number of adjustables. With slots each point is no
/// worse than the one before; a row of holes moves the handed-on value to the nearest
/// hole (up to half a pitch). `on_point`
/// sees each point as it is found; a cancel ends the curve after the current point.
pub fn adjustables_curve(
    design: &Design,
    set: &GaitSet,
    problem: &ProblemSettings,
    run: &super::Settings,
    cancel: &std::sync::atomic::AtomicBool,
    mut on_point: impl FnMut(&CurvePoint),
) -> Result<Vec<CurvePoint>, SynthError> {
    let all = &problem.adjustable;
    let mut points: Vec<CurvePoint> = Vec::with_capacity(all.len() + 1);
    for k in 0..=all.len() {
        // Each point's budget covers its set-up too (fitting the start to every gait).
        let began = std::time::Instant::now();
        // A link not yet adjustable is still built within its slot's range, so the
        // machine one point hands on is one the next can be.
        let mut bounds = problem.bounds.clone();
        bounds.extend(all[k..].iter().map(|a| (a.name.clone(), a.lower, a.upper)));
        let p = Problem::for_set(
            design,
            set,
            ProblemSettings {
                adjustable: all[..k].to_vec(),
                bounds,
                ..problem.clone()
            },
        )?;
        let start = points.last().map_or_else(
            || vec![(String::new(), design.values.clone())],
            |q| q.gaits.iter().map(|g| (g.name.clone(), g.values.clone())).collect(),
        );
        let mut settings = run.clone();
        settings.starts.extend(p.genes_of_gaits(&start));
        settings.budget = run.budget.map(|b| b.saturating_sub(began.elapsed()));
        let out = super::run(&p, &settings, cancel, |_, _| {});
        let gaits = if out.gaits.is_empty() {
            p.case_outcomes(&p.genes(&out.best.values))
        } else {
            out.gaits
        };
        let mut js: Vec<f64> = gaits.iter().map(|g| g.j).collect();
        js.sort_by(f64::total_cmp);
        let point = CurvePoint {
            adjustable: all[..k].iter().map(|a| a.name.clone()).collect(),
            worst_j: js.last().copied().unwrap_or(out.best.fitness.j),
            median_j: js.get(js.len() / 2).copied().unwrap_or(out.best.fitness.j),
            feasible: out.feasible,
            evaluations: out.evaluations,
            gaits,
        };
        on_point(&point);
        points.push(point);
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            break;
        }
    }
    Ok(points)
}

/// Compass steps a per-gait refit starts with, as a fraction of each gene's range.
const REFIT_STEP: f64 = 0.05;

impl Problem {
    /// The genes gait `k`'s per-gait parameters take in a design vector.
    fn gait_genes(&self, c: &Cases, k: usize) -> Vec<usize> {
        let (nf, np) = (self.free.len(), c.per_gait.len());
        (0..np)
            .map(|m| {
                if k == 0 {
                    c.per_gait[m].gene
                } else {
                    nf + (k - 1) * np + m
                }
            })
            .collect()
    }

    /// Gait `k` alone at design vector `x`: its constraints (violation, as in
    /// [`Problem::evaluate`]) and its own J.
    fn gait_fitness<'s>(&'s self, c: &Cases, x: &[f64], k: usize, s: &mut EvalScratch<'s>) -> Fitness {
        let ok = self.prepare_case(c, x, k, s);
        let Some(p) = s.prepared.as_ref().filter(|_| ok) else {
            return Fitness::WORST;
        };
        let ev = &c.list[k].evaluator;
        p.rigid_positions_into(p.crank_angle(0.0), &mut s.rigid);
        let grashof: f64 = self.loops.iter().map(|l| loop_violation(p, l, &s.rigid)).sum();
        let j = ev.objective(p, &mut s.scratch).unwrap_or(f64::INFINITY);
        ev.feasibility(p, &mut s.scratch, &mut s.feasibility);
        s.slacks.clear();
        self.sweep_slacks(&s.feasibility, &mut s.slacks);
        let mut v = grashof + s.slacks.iter().map(|&g| (-g).max(0.0)).sum::<f64>();
        if !j.is_finite() && v == 0.0 {
            v = f64::MIN_POSITIVE;
        }
        Fitness { violation: v, j }
    }

    /// The per-gait refit of a set's design vector `x` (fitness `f`): each gait's own
    /// settings (its phase offset and adjustables) improved by a compass search on that
    /// gait alone, the shared dimensions held — the part of a set's problem that
    /// separates by gait, which an evolutionary step over all the genes at once rarely
    /// improves for the gaits that tie for the worst J. At most `per_gait` evaluations
    /// of one gait each; returns the better vector and fitness (the old ones when no
    /// gain) and the evaluations made, in gait evaluations.
    pub fn refit_gaits(
        &self,
        x: &[f64],
        f: Fitness,
        per_gait: usize,
        cancel: &std::sync::atomic::AtomicBool,
    ) -> (Vec<f64>, Fitness, u64) {
        let Some(c) = &self.cases else {
            return (x.to_vec(), f, 0);
        };
        let mut y = x.to_vec();
        let mut s = self.scratch();
        let mut evals = 0u64;
        for k in 0..c.list.len() {
            if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                break;
            }
            let genes = self.gait_genes(c, k);
            let mut best = self.gait_fitness(c, &y, k, &mut s);
            evals += 1;
            let mut steps: Vec<f64> = genes
                .iter()
                .map(|&g| REFIT_STEP * (self.upper[g] - self.lower[g]))
                .collect();
            let mut used = 1;
            while used < per_gait
                && steps
                    .iter()
                    .zip(&genes)
                    .any(|(st, &g)| *st > 1e-7 * (self.upper[g] - self.lower[g]))
            {
                let mut gained = false;
                for (m, &g) in genes.iter().enumerate() {
                    for dir in [1.0, -1.0] {
                        let mut z = y.clone();
                        z[g] += dir * steps[m];
                        self.repair(&mut z, &y);
                        let fz = self.gait_fitness(c, &z, k, &mut s);
                        used += 1;
                        if fz.better_than(&best) {
                            (y, best, gained) = (z, fz, true);
                            break;
                        }
                    }
                }
                if !gained {
                    steps.iter_mut().for_each(|st| *st *= 0.5);
                }
            }
            evals += used as u64;
        }
        let (fy, _) = self.evaluate(&y, None, &mut s);
        evals += c.list.len() as u64;
        if fy.better_than(&f) {
            (y, fy, evals)
        } else {
            (x.to_vec(), f, evals)
        }
    }
}

/// Folds one gait's whole-revolution figures `f` into `acc`, each figure the worst over
/// the gaits so far (`first`: `acc` becomes `f`): the set's figures a co-design ranks.
fn fold_worst(
    acc: &mut crate::analysis::evaluate::Feasibility,
    f: &crate::analysis::evaluate::Feasibility,
    first: bool,
) {
    if first {
        acc.clone_from(f);
        return;
    }
    let min_each = |a: &mut Vec<f64>, b: &[f64]| a.iter_mut().zip(b).for_each(|(a, &b)| *a = a.min(b));
    min_each(&mut acc.dyad_margins_mm, &f.dyad_margins_mm);
    min_each(&mut acc.limit_slack_rad, &f.limit_slack_rad);
    min_each(&mut acc.transmission_rad, &f.transmission_rad);
    acc.extent_mm = acc.extent_mm.max(f.extent_mm);
    acc.footprint_mm = [0, 1].map(|i| acc.footprint_mm[i].max(f.footprint_mm[i]));
    acc.closest_holes_mm = acc.closest_holes_mm.min(f.closest_holes_mm);
}

//! What a run does between generations besides its optimiser: the memetic polish of
//! the best member, restarts after stagnation (fresh draws, hints, niches of earlier
//! local optima), ranking and parallel evaluation.

use super::*;
use crate::structure::find_assembling_values;
use rayon::prelude::*;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// Memetic step: constrained Gauss–Newton on the population's best feasible member,
/// put back when it gains; returns the evaluations made.
pub(super) fn polish_best(problem: &Problem, pop: &mut [Member], cancel: &AtomicBool) -> u64 {
    let bi = best_index(pop);
    // A gait set's settings first: each gait's own, with the shared dimensions held.
    let (x, f, mut n) = problem.refit_gaits(&pop[bi].x, pop[bi].f, REFIT_EVALUATIONS, cancel);
    pop[bi] = Member { x, f };
    if !pop[bi].f.feasible() {
        return n;
    }
    let (x, f, m) = constrained_gauss_newton(problem, &pop[bi].x, pop[bi].f, 400, cancel);
    n += m;
    if f.better_than(&pop[bi].f) {
        pop[bi] = Member { x, f };
    }
    n
}

/// Evaluations of one gait a memetic step's per-gait refit may spend on each gait of a
/// set.
pub(super) const REFIT_EVALUATIONS: usize = 60;

/// The hints as (gene index, value clamped to its bounds); unknown or fixed names are
/// skipped.
pub(super) fn hint_genes(problem: &Problem, hints: &[(String, f64)]) -> Vec<(usize, f64)> {
    hints
        .iter()
        .filter_map(|(n, v)| {
            let id = problem.linkage.param_id(n)?;
            let k = problem.free.iter().position(|&f| f == id)?;
            Some((k, v.clamp(problem.lower[k], problem.upper[k])))
        })
        .collect()
}

/// `n` fresh starting vectors ([`initial_population`]), every fourth taking the hints.
pub(super) fn draw(problem: &Problem, n: usize, hints: &[(usize, f64)], rng: &mut Rng) -> Vec<Vec<f64>> {
    let mut xs = initial_population(problem, n, rng);
    for x in xs.iter_mut().step_by(4) {
        for &(k, v) in hints {
            x[k] = v;
        }
    }
    xs
}

/// The members for `xs`, evaluated, and the evaluations made.
pub(super) fn evaluated(problem: &Problem, xs: Vec<Vec<f64>>) -> (Vec<Member>, u64) {
    let fit = evaluate_all(problem, &xs, None);
    let n = xs.len() as u64;
    (xs.into_iter().zip(fit).map(|(x, (f, _))| Member { x, f }).collect(), n)
}

/// A fresh population after a restart: the best `np` of `times` × `np` draws (see
/// [`OVERSAMPLE`]), then the hints put into every fourth of them; and the evaluations
/// made. The hints go in after the selection: hinted draws usually rank best, so
/// hinting before it gave every kept member the same hinted genes (in the procedure,
/// one hip four-bar for the whole population, which held the A-family candidates in a
/// worse basin).
pub(super) fn fresh_restart(
    problem: &Problem,
    np: usize,
    times: usize,
    hints: &[(usize, f64)],
    rng: &mut Rng,
) -> (Vec<Member>, u64) {
    let (mut pop, mut n) = evaluated(problem, draw(problem, times.max(1) * np, &[], rng));
    keep_best(&mut pop, np);
    if hints.is_empty() {
        return (pop, n);
    }
    let mut xs: Vec<Vec<f64>> = pop.iter().step_by(4).map(|m| m.x.clone()).collect();
    for x in &mut xs {
        for &(k, v) in hints {
            x[k] = v;
        }
    }
    let (hinted, m) = evaluated(problem, xs);
    n += m;
    for (member, h) in pop.iter_mut().step_by(4).zip(hinted) {
        *member = h;
    }
    (pop, n)
}

/// Keeps the `np` best members (Deb's rules; ties keep the earlier).
pub(super) fn keep_best(pop: &mut Vec<Member>, np: usize) {
    if pop.len() > np {
        pop.sort_by(|a, b| rank(&a.f, &b.f));
        pop.truncate(np);
    }
}

/// The best distinct local optima found by the runs so far, each a niche that later
/// runs search around.
pub(super) struct Niches {
    /// Each local optimum with the number of runs around it since it last improved.
    pub(super) members: Vec<(Member, u32)>,
    pub(super) cap: usize,
    /// The best ever offered: a retired niche is not lost.
    pub(super) best: Option<Member>,
}

impl Niches {
    pub(super) fn new(cap: usize) -> Self {
        Self {
            members: Vec::new(),
            cap: cap.max(1),
            best: None,
        }
    }

    /// The better of the best ever and `m`.
    pub(super) fn best_with<'a>(&'a self, m: &'a Member) -> &'a Member {
        match &self.best {
            Some(b) if b.f.better_than(&m.f) => b,
            _ => m,
        }
    }

    /// The niche for the k-th run around one (cycling over their ranks) and the spread
    /// to draw with (doubled per failure); None while there is none.
    pub(super) fn pick(&mut self, k: usize) -> Option<(usize, f64)> {
        self.members.sort_by(|a, b| rank(&a.0.f, &b.0.f));
        if self.members.is_empty() {
            return None;
        }
        let i = k % self.members.len();
        Some((i, NICHE_SPREAD * 2f64.powi(self.members[i].1 as i32)))
    }

    /// Offers a run's best: it replaces the niche the run started around (`origin`) or
    /// one it lies next to (within 1 % of every range) when better, else takes a free
    /// place or replaces the worst niche when better. A niche whose run ended no better
    /// counts a failure; after [`NICHE_TRIES`] it is retired (the best ever is kept).
    pub(super) fn offer(&mut self, m: Member, origin: Option<usize>, problem: &Problem) {
        if self.best.as_ref().is_none_or(|b| m.f.better_than(&b.f)) {
            self.best = Some(m.clone());
        }
        let near = |a: &Member| {
            a.x.iter()
                .zip(&m.x)
                .enumerate()
                .all(|(k, (p, q))| ((p - q) / (problem.upper[k] - problem.lower[k]).max(1e-12)).abs() < 1e-2)
        };
        let slot = origin.or_else(|| self.members.iter().position(|n| near(&n.0)));
        match slot {
            Some(i) if i < self.members.len() => {
                if m.f.better_than(&self.members[i].0.f) {
                    self.members[i] = (m, 0);
                } else if origin.is_some() {
                    self.members[i].1 += 1;
                    if self.members[i].1 >= NICHE_TRIES {
                        self.members.swap_remove(i);
                    }
                }
            }
            _ if self.members.len() < self.cap => self.members.push((m, 0)),
            _ => {
                let w = (0..self.members.len()).max_by(|&a, &b| rank(&self.members[a].0.f, &self.members[b].0.f));
                if let Some(w) = w
                    && m.f.better_than(&self.members[w].0.f)
                {
                    self.members[w] = (m, 0);
                }
            }
        }
    }
}

/// Whether `now` gained at least [`STAGNATION_GAIN`] on `then`: in J when both are
/// feasible, in violation when both are not; becoming feasible is a gain.
pub(super) fn gained(now: Fitness, then: Fitness) -> bool {
    let g = 1.0 - STAGNATION_GAIN;
    match (now.feasible(), then.feasible()) {
        (true, true) => now.j <= then.j * g,
        (true, false) => true,
        (false, true) => false,
        (false, false) => now.violation <= then.violation * g,
    }
}

/// Deb's rules as an ordering (better first).
pub(super) fn rank(a: &Fitness, b: &Fitness) -> std::cmp::Ordering {
    if a.better_than(b) {
        std::cmp::Ordering::Less
    } else if b.better_than(a) {
        std::cmp::Ordering::Greater
    } else {
        std::cmp::Ordering::Equal
    }
}

/// `np` vectors around `x` (itself the first): Gaussian with standard deviation `sig`
/// of each bound's range, clamped to the bounds.
pub(super) fn around(problem: &Problem, x: &[f64], np: usize, sig: f64, rng: &mut Rng) -> Vec<Vec<f64>> {
    let mut xs = vec![x.to_vec()];
    while xs.len() < np {
        xs.push(
            x.iter()
                .enumerate()
                .map(|(k, &v)| {
                    let w = problem.upper[k] - problem.lower[k];
                    (v + sig * w * rng.normal()).clamp(problem.lower[k], problem.upper[k])
                })
                .collect(),
        );
    }
    xs
}

/// Initial population: half from random poses that assemble at phase 0 (built from
/// the topology, no thesis values), half uniform in the bounds.
/// `np` starting vectors: half posed to assemble, the rest uniform in the bounds.
pub(crate) fn initial_population(problem: &Problem, np: usize, rng: &mut Rng) -> Vec<Vec<f64>> {
    let d = problem.dimension();
    let mut xs: Vec<Vec<f64>> = Vec::with_capacity(np);
    let seeds: Vec<u64> = (0..np / 2).map(|_| rng.next_u64()).collect();
    let posed: Vec<Option<Vec<f64>>> = seeds
        .par_iter()
        .map(|&s| find_assembling_values(&problem.linkage, s, 400, 90, 0.0).map(|v| problem.genes(&v)))
        .collect();
    xs.extend(posed.into_iter().flatten());
    while xs.len() < np {
        xs.push(
            (0..d)
                .map(|k| problem.lower[k] + rng.uniform() * (problem.upper[k] - problem.lower[k]))
                .collect(),
        );
    }
    xs
}

/// Names the worst violated constraint of an infeasible candidate.
pub(crate) fn diagnose(problem: &Problem, values: &[f64]) -> String {
    describe(problem, &problem.violations(values))
}

/// What `v` says is violated, worst first, for people.
pub(super) fn describe(problem: &Problem, v: &super::Violations) -> String {
    let mut items: Vec<(f64, String)> = Vec::new();
    for (n, x) in &v.grashof_mm {
        if *x > 0.0 {
            items.push((
                *x,
                format!(
                    "four-bar {n} is {x:.2} mm from a crank-rocker with the crank shortest and the coupler longest"
                ),
            ));
        }
    }
    for (n, x) in &v.margin_mm {
        if *x > 0.0 {
            let xi = problem.settings.xi_mm;
            items.push((
                *x,
                format!(
                    "dyad {n} comes within {:.2} mm of a singularity (ξ = {xi} mm) or cannot close",
                    xi - x
                ),
            ));
        }
    }
    for (n, x) in &v.limits_rad {
        if *x > 0.0 {
            items.push((RAD_TO_MM * x, format!("output {n} leaves its limits by {x:.3} rad")));
        }
    }
    if v.extent_mm > 0.0 {
        items.push((v.extent_mm, format!("the linkage is {:.1} mm too large", v.extent_mm)));
    }
    let [w, h] = v.footprint_mm;
    if w + h > 0.0 {
        items.push((
            w + h,
            format!("the footprint is {w:.1} mm too wide and {h:.1} mm too tall"),
        ));
    }
    for (n, x) in &v.transmission_rad {
        if *x > 0.0 {
            let limit = problem.settings.min_transmission_deg.unwrap_or(0.0);
            items.push((
                RAD_TO_MM * x,
                format!(
                    "{n}'s transmission angle falls to {:.1}° (limit {limit}°)",
                    limit - x.to_degrees()
                ),
            ));
        }
    }
    if v.hole_distance_mm > 0.0 {
        let limit = problem.settings.min_hole_distance_mm.unwrap_or(0.0);
        items.push((
            v.hole_distance_mm,
            format!(
                "two hole centres on one part are {:.1} mm apart (limit {limit} mm)",
                limit - v.hole_distance_mm
            ),
        ));
    }
    items.sort_by(|a, b| b.0.total_cmp(&a.0));
    if items.is_empty() {
        "no feasible design found".into()
    } else {
        format!(
            "no feasible design found; the best candidate still violates: {}",
            items.into_iter().map(|i| i.1).collect::<Vec<_>>().join("; ")
        )
    }
}

pub(super) fn best_index(pop: &[Member]) -> usize {
    let mut b = 0;
    for (i, m) in pop.iter().enumerate().skip(1) {
        if m.f.better_than(&pop[b].f) {
            b = i;
        }
    }
    b
}

pub(super) fn best_member(pop: &[Member]) -> &Member {
    &pop[best_index(pop)]
}

pub(super) fn progress_of(
    problem: &Problem,
    pop: &[Member],
    best: &Member,
    generation: usize,
    evaluations: u64,
    elapsed: Duration,
) -> Progress {
    let values = problem.values(&best.x);
    let errors = problem
        .linkage
        .prepare(&values)
        .ok()
        .and_then(|p| problem.evaluator.sample_outputs(&p).ok())
        .map(|rows| {
            let g = problem.evaluator.gait();
            problem
                .linkage
                .outputs
                .iter()
                .enumerate()
                .filter_map(|(k, o)| {
                    // The evaluator was built only where every output has a gait column
                    // (`UnmatchedOutput` otherwise), so none is skipped here; never column 0.
                    let gj = g.joint_index(&o.name)?;
                    let e = rows
                        .iter()
                        .zip(&g.joints[gj].values_rad)
                        .map(|(r, &h)| crate::geom::wrap_pi(h - r[k]).abs())
                        .fold(0.0, f64::max);
                    Some((o.name.clone(), e))
                })
                .collect()
        })
        .unwrap_or_default();
    let elapsed = elapsed.as_secs_f64();
    Progress {
        generation,
        evaluations,
        best: best.f,
        best_max_errors: errors,
        feasible_fraction: pop.iter().filter(|m| m.f.feasible()).count() as f64 / pop.len() as f64,
        evaluations_per_second: if elapsed > 0.0 {
            evaluations as f64 / elapsed
        } else {
            0.0
        },
        elapsed_s: elapsed,
    }
}

/// Evaluates every candidate in parallel; `thresholds[i]` allows skipping the expensive
/// check for candidate i.
pub(super) fn evaluate_all(problem: &Problem, xs: &[Vec<f64>], thresholds: Option<&[Fitness]>) -> Vec<(Fitness, bool)> {
    xs.par_iter()
        .enumerate()
        .map_init(
            || problem.scratch(),
            |s, (i, x)| problem.evaluate(x, thresholds.map(|t| &t[i]), s),
        )
        .collect()
}

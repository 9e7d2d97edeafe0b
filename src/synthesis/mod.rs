//! Dimensional synthesis: constrained evolutionary optimisation of a design's
//! parameters so its outputs follow a reference gait (thesis §3.2.3, §4.3.2).
//!
//! Objective J (thesis eq. 3.5) at the gait's reference points. Constraints, each as a
//! graded violation in millimetres so the search has a gradient toward feasibility:
//! every crank-driven four-bar a Grashof crank-rocker with the crank shortest and the
//! coupler longest (4.18–4.19); every dyad closing over the **whole** revolution
//! (720 crank positions, so no design can hop branches between samples) with a
//! singularity margin ξ (4.20–4.21, 4.23); every output inside its limits over the
//! whole revolution (4.22); bounds (4.24) by construction; an optional limit on the
//! moving linkage's extent. Candidates compare by Deb's feasibility rules: feasible
//! beats infeasible, feasible ones by J, infeasible ones by violation.
//!
//! Optimisers: differential evolution (JADE: current-to-pbest/1 with an archive and
//! self-adapting F and CR), a real-coded genetic algorithm (the thesis's method:
//! tournaments, SBX crossover, polynomial mutation, elitism), each memetic: every few
//! generations the population's best is polished by a constrained Gauss–Newton method
//! that moves along the constraints it is pressed against (module `local`); restarts on
//! stagnation keep the best distinct local optima as niches.
//! Each generation's candidates are evaluated in parallel (rayon); every random number
//! is drawn on the driving thread, so a seed gives the same result on any number of
//! threads. Expensive whole-revolution checks run only for candidates that could win
//! their comparison.

use crate::job::{Clock, WallClock};
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

mod cases;
mod ga;
mod jade;
mod problem;
mod restarts;

pub use cases::{Adjustable, CaseOutcome, CurvePoint, SetObjective, adjustables_curve, fit_gait};
use ga::ga_generation;
use jade::Jade;
pub use problem::*;
use restarts::*;

pub use crate::rng::Rng;

mod local;
pub mod pareto;
pub mod procedure;
pub(crate) use local::{constrained_gauss_newton, nelder_mead};
pub(crate) use restarts::diagnose;

// ---- Runs ----

/// Which optimiser: one type for the run settings, the study, the project file and
/// the command line (`de`, `ga` in files and flags).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize, clap::ValueEnum)]
pub enum Method {
    /// Differential evolution (JADE).
    #[default]
    #[serde(rename = "de")]
    #[value(name = "de")]
    DifferentialEvolution,
    /// Real-coded genetic algorithm (the thesis's method).
    #[serde(rename = "ga")]
    #[value(name = "ga")]
    Genetic,
}

impl Method {
    /// The name files and flags use: `de` or `ga`.
    pub fn code(self) -> &'static str {
        match self {
            Method::DifferentialEvolution => "de",
            Method::Genetic => "ga",
        }
    }

    /// The method a name (`de`, `ga`) stands for.
    pub fn from_code(code: &str) -> Option<Method> {
        [Method::DifferentialEvolution, Method::Genetic]
            .into_iter()
            .find(|m| m.code() == code)
    }
}

/// The synthesis time budget (s) when none is given, for the app and the command line
/// alike.
pub const DEFAULT_BUDGET_S: f64 = 30.0;

/// Population sizes a run takes (inclusive): a population beyond this makes one
/// generation outlast any sensible budget.
pub const POPULATION: (usize, usize) = (8, 20_000);
/// The most generations (and generation intervals) a run takes.
pub const MAX_GENERATIONS: usize = 10_000_000;

/// A run restarts when its best J gained less than this fraction over
/// [`Settings::restart_after`] generations. A smaller gain (the old rule was 1e-6) lets the
/// memetic polish keep a collapsed population creeping along an active constraint
/// for the whole budget; a shorter window (50) cuts runs that were still descending.
pub(super) const STAGNATION_GAIN: f64 = 0.01;

/// Local optima kept as niches (the best distinct ones); some restarts draw a
/// population around one ([`NICHE_EVERY`]). One niche (only the best) misses deep
/// basins that lie next to a run that ended worse.
pub(super) const NICHES: usize = 5;

/// Spread (standard deviation, fraction of each bound's range) of a population drawn
/// around a niche; it doubles with each run around it that found nothing better.
pub(super) const NICHE_SPREAD: f64 = 0.02;

/// Every this many restarts, one starts around a niche; the others draw afresh. With
/// the constrained polish a run already ends at its basin's floor, so runs around a
/// niche mostly refine it, and fresh draws find the other basins (measured at 10 s,
/// seeds 1–10, links ≤ 400 mm: median J 0.00463 against 0.00682 with every other
/// restart around a niche; links ≤ 600 mm: median 0.00388 against 0.00386).
pub(super) const NICHE_EVERY: usize = 4;

/// Runs around a niche without a gain before it is retired, freeing its place for a
/// new basin (measured at 30 s, seeds 1–10: worst J 0.00575 against 0.00610 without).
pub(super) const NICHE_TRIES: u32 = 3;

/// Every other fresh draw at a restart takes the best `np` of this many times `np`
/// candidates: those runs start nearer the good basins (measured: median J at 10 s
/// 0.0057 against 0.0065 without) and find D112's long-link optimum (J 0.0038 at links
/// ≤ 600 mm) fastest. The others are plain draws of `np`: under a tight constraint (a
/// transmission-angle limit) only a few draws are feasible, the selection keeps just
/// those and the run converges on them (transmission ≥ 30°, seed 1: fresh runs ended at
/// a median J of 0.12, against 0.011 from plain draws); plain draws also find the
/// small-four-bar basin (J 0.0046, the optimum at links ≤ 400 mm) more often. The first population is not oversampled, which
/// would double the time to a first usable design.
pub(super) const OVERSAMPLE: usize = 4;

/// Candidates evaluated between two looks at the clock and the cancel flag while the
/// first population is evaluated (a large population must not outlast the budget).
pub(super) const CHUNK: usize = 256;

/// Run settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The optimiser.
    pub method: Method,
    /// Population size.
    pub population: usize,
    /// Stop after this many generations.
    pub generations: Option<usize>,
    /// Stop after this much wall time (checked between generations, and every few
    /// hundred candidates of the first population).
    pub budget: Option<Duration>,
    /// Stop as soon as a feasible design with J at or below this is found.
    pub target_j: Option<f64>,
    /// Random seed.
    pub seed: u64,
    /// Polish the best feasible design at the end: constrained Gauss–Newton (moving
    /// along active constraints) then Nelder–Mead, each with this many evaluations
    /// (0 = no polish).
    pub polish_evaluations: usize,
    /// Memetic search: every this many generations, polish the population's best
    /// feasible member with constrained Gauss–Newton and put it back (0 = never).
    pub local_search_every: usize,
    /// Stagnation window (generations): a run whose best J gained less than 1 % over
    /// this many generations ends; its best joins the niches (the best distinct local
    /// optima so far) and a new run starts, from a fresh draw or (every fourth) around
    /// a niche (0 = one run, never restarted).
    pub restart_after: usize,
    /// Known good values for some parameters (e.g. a driving four-bar already
    /// synthesised for the hip): a quarter of the initial population takes them.
    pub hints: Vec<(String, f64)>,
    /// Whole design vectors (e.g. a gait set's earlier result,
    /// [`Problem::genes_of_gaits`]) that replace the first members of the first
    /// population.
    pub starts: Vec<Vec<f64>>,
}

impl Settings {
    /// Checks the sizes: the population in [`POPULATION`], generations and intervals
    /// at most [`MAX_GENERATIONS`].
    pub fn check(&self) -> Result<(), String> {
        if !(POPULATION.0..=POPULATION.1).contains(&self.population) {
            return Err(format!(
                "population must be {} to {}, got {}",
                POPULATION.0, POPULATION.1, self.population
            ));
        }
        for (name, v) in [
            ("generations", self.generations.unwrap_or(0)),
            ("local search interval", self.local_search_every),
            ("restart interval", self.restart_after),
        ] {
            if v > MAX_GENERATIONS {
                return Err(format!("{name} must be at most {MAX_GENERATIONS}, got {v}"));
            }
        }
        Ok(())
    }
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            method: Method::DifferentialEvolution,
            population: 48,
            generations: None,
            budget: Some(Duration::from_secs(30)),
            target_j: None,
            seed: 1,
            polish_evaluations: 3000,
            local_search_every: 100,
            restart_after: 100,
            hints: Vec::new(),
            starts: Vec::new(),
        }
    }
}

/// A candidate: full parameter vector and fitness.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    /// One value per linkage parameter.
    pub values: Vec<f64>,
    /// Its fitness.
    pub fitness: Fitness,
}

/// Progress of a run, reported once per generation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Progress {
    /// Generations done.
    pub generation: usize,
    /// Candidate evaluations so far (cheap and full).
    pub evaluations: u64,
    /// Best fitness so far.
    pub best: Fitness,
    /// Max |error| per output of the best (rad), when it closes at every reference point.
    pub best_max_errors: Vec<(String, f64)>,
    /// Fraction of the population that is feasible.
    pub feasible_fraction: f64,
    /// Evaluations per second since the start.
    pub evaluations_per_second: f64,
    /// Seconds since the start.
    pub elapsed_s: f64,
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The generation limit.
    Generations,
    /// The time budget.
    Budget,
    /// The evaluation budget.
    Evaluations,
    /// The target J was reached.
    Target,
    /// Cancelled.
    Cancelled,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            StopReason::Generations => "the generation limit",
            StopReason::Budget => "the time budget",
            StopReason::Evaluations => "the evaluation limit",
            StopReason::Target => "the target J, reached",
            StopReason::Cancelled => "cancelled",
        })
    }
}

/// The result of a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Outcome {
    /// The best candidate (feasible if `feasible`).
    pub best: Candidate,
    /// Whether it meets every constraint.
    pub feasible: bool,
    /// Best J of a feasible candidate after each generation (None before the first).
    pub history: Vec<Option<f64>>,
    /// Generations run.
    pub generations: usize,
    /// Evaluations made.
    pub evaluations: u64,
    /// Seconds.
    pub elapsed_s: f64,
    /// Why it stopped.
    pub stopped: StopReason,
    /// Population restarts after stagnation.
    pub restarts: usize,
    /// For an infeasible result: what is still violated, for people.
    pub diagnosis: Option<String>,
    /// For a gait set: each gait's settings, J and violation (empty for one gait).
    pub gaits: Vec<CaseOutcome>,
}

/// What a running synthesis publishes: its latest progress, best candidate, and the
/// best feasible J after each generation.
#[derive(Debug, Default)]
pub struct Snapshot {
    /// Latest progress.
    pub progress: Option<Progress>,
    /// Best candidate so far.
    pub best: Option<Candidate>,
    /// Best feasible J after each generation so far.
    pub history: Vec<Option<f64>>,
}

/// A synthesis on a background thread ([`crate::job::Job`]): progress, best so far,
/// pause (between generations; paused time is not budget) and cancel.
pub type Job = crate::job::Job<Snapshot, Outcome>;

impl Job {
    /// Starts `settings` on `problem` on a new thread (the population is evaluated on
    /// rayon's pool).
    pub fn spawn(problem: Problem, settings: Settings) -> Job {
        Job::spawn_pausing_after(problem, settings, None)
    }

    /// As [`Job::spawn`], pausing by itself once generation `pause_after` is done (a
    /// deterministic point to inspect a running job; [`Job::resume`] goes on). The time
    /// budget is wall time less the time spent paused: a paused run's budget waits.
    pub fn spawn_pausing_after(problem: Problem, settings: Settings, pause_after: Option<usize>) -> Job {
        Job::spawn_with_clock(problem, settings, pause_after, Arc::new(WallClock::start()))
    }

    /// As [`Job::spawn_pausing_after`], with the budget measured on `clock` (less the
    /// time spent paused, measured on the same clock).
    pub fn spawn_with_clock(
        problem: Problem,
        settings: Settings,
        pause_after: Option<usize>,
        clock: Arc<dyn Clock + Send>,
    ) -> Job {
        Job::launch("synthesis", Snapshot::default(), clock, pause_after, move |c| {
            run_with_clock(&problem, &settings, c.cancel_flag(), c, |p, best| {
                c.update(|g| {
                    g.history.push(p.best.feasible().then_some(p.best.j));
                    g.progress = Some(p.clone());
                    g.best = Some(best.clone());
                });
                c.checkpoint(p.generation);
            })
        })
    }

    /// Latest progress.
    pub fn progress(&self) -> Option<Progress> {
        self.snapshot(|s| s.progress.clone()).flatten()
    }

    /// Best candidate so far.
    pub fn best(&self) -> Option<Candidate> {
        self.snapshot(|s| s.best.clone()).flatten()
    }

    /// Best feasible J after each generation so far.
    pub fn history(&self) -> Vec<Option<f64>> {
        self.snapshot(|s| s.history.clone()).unwrap_or_default()
    }
}

/// One member of a population.
#[derive(Clone, Debug)]
pub(super) struct Member {
    x: Vec<f64>,
    f: Fitness,
}

/// Runs `settings` on `problem` on this thread (evaluating in parallel), calling
/// `on_generation` after each generation with the progress and best candidate.
pub fn run(
    problem: &Problem,
    settings: &Settings,
    cancel: &AtomicBool,
    on_generation: impl FnMut(&Progress, &Candidate),
) -> Outcome {
    run_with_clock(problem, settings, cancel, &WallClock::start(), on_generation)
}

/// Share of a time budget kept for the final polish (when there is one): the search
/// stops at the rest, and the polish, which reads no clock, is stopped at the budget.
pub const POLISH_SHARE: f64 = 0.15;

/// As [`run`], with the budget measured on `clock`. The budget is a cap: every phase
/// (the first population, the search, the polishes and refits) ends by it, give or
/// take one evaluation batch.
pub fn run_with_clock(
    problem: &Problem,
    settings: &Settings,
    cancel: &AtomicBool,
    clock: &dyn Clock,
    on_generation: impl FnMut(&Progress, &Candidate),
) -> Outcome {
    crate::job::with_deadline(cancel, clock, settings.budget, |stop| {
        search_and_polish(problem, settings, (cancel, stop), clock, on_generation)
    })
}

/// The search's share of the budget: all of it, less [`POLISH_SHARE`] with a polish.
fn search_budget(settings: &Settings) -> Option<Duration> {
    settings.budget.map(|b| {
        if settings.polish_evaluations > 0 {
            b.mul_f64(1.0 - POLISH_SHARE)
        } else {
            b
        }
    })
}

/// [`run_with_clock`]'s work: `cancel` is the user's (a cancelled run skips the final
/// polish), `stop` is also raised at the budget (for the phases that read no clock).
fn search_and_polish(
    problem: &Problem,
    settings: &Settings,
    (cancel, stop): (&AtomicBool, &AtomicBool),
    clock: &dyn Clock,
    mut on_generation: impl FnMut(&Progress, &Candidate),
) -> Outcome {
    let mut rng = Rng::new(settings.seed);
    // Invariant: a population under 8 cannot run JADE; `Settings::check` refuses it.
    let np = settings.population.clamp(POPULATION.0, POPULATION.1);
    let budget = search_budget(settings);
    let out_of_time = || stop.load(Ordering::Relaxed) || budget.is_some_and(|b| clock.elapsed() >= b);
    let mut evaluations: u64 = 0;
    let mut history = Vec::new();

    let hints = hint_genes(problem, &settings.hints);
    let mut xs = draw(problem, np, &hints, &mut rng);
    for (x, start) in xs
        .iter_mut()
        .zip(settings.starts.iter().filter(|s| s.len() == problem.dimension()))
    {
        x.clone_from(start);
        problem.repair(x, start);
    }
    let mut pop: Vec<Member> = Vec::with_capacity(xs.len());
    for chunk in xs.chunks(CHUNK) {
        let fit = evaluate_all(problem, chunk, None);
        evaluations += chunk.len() as u64;
        pop.extend(chunk.iter().zip(fit).map(|(x, (f, _))| Member { x: x.clone(), f }));
        if out_of_time() {
            // Best so far of the members evaluated; the loop below stops at once.
            break;
        }
    }

    let mut generation = 0;
    let stopped;
    let mut jade = Jade::new();
    let mut restarts = 0usize;
    let mut niches = Niches::new(NICHES);
    // The niche the current run started around (None: a fresh draw).
    let mut origin: Option<(usize, f64)> = None;
    // The run's best and the generation it was taken, for the stagnation rule.
    let mut mark = (best_member(&pop).f, 0usize);
    // Fresh restarts so far (every other one oversampled).
    let mut fresh = 0usize;
    loop {
        let best = niches.best_with(best_member(&pop));
        history.push(best.f.feasible().then_some(best.f.j));
        let progress = progress_of(problem, &pop, best, generation, evaluations, clock.elapsed());
        on_generation(
            &progress,
            &Candidate {
                values: problem.values(&best.x),
                fitness: best.f,
            },
        );
        let target_reached = settings.target_j.is_some_and(|t| best.f.feasible() && best.f.j <= t);
        if let Some(reason) = stop_reason(cancel, target_reached, generation, settings.generations, budget, clock) {
            stopped = reason;
            break;
        }
        evaluations += match settings.method {
            Method::DifferentialEvolution => jade.generation(problem, &mut pop, &mut rng),
            Method::Genetic => ga_generation(problem, &mut pop, &mut rng),
        };
        generation += 1;
        let due = settings.local_search_every > 0 && generation % settings.local_search_every == 0;
        if due && !stop.load(Ordering::Relaxed) {
            evaluations += polish_best(problem, &mut pop, stop);
        }
        if settings.restart_after == 0 || generation - mark.1 < settings.restart_after {
            continue;
        }
        let now = best_member(&pop).f;
        if gained(now, mark.0) || cancel.load(Ordering::Relaxed) {
            mark = (now, generation);
            continue;
        }
        // Stagnation: the run's best joins the niches and a new run starts, every
        // NICHE_EVERY-th around a niche (cycling over their ranks), the others afresh.
        niches.offer(best_member(&pop).clone(), origin.map(|o| o.0), problem);
        restarts += 1;
        origin = if restarts.is_multiple_of(NICHE_EVERY) {
            niches.pick(restarts / NICHE_EVERY)
        } else {
            None
        };
        let n;
        (pop, n) = match origin {
            Some((i, spread)) => evaluated(problem, around(problem, &niches.members[i].0.x, np, spread, &mut rng)),
            None => {
                fresh += 1;
                let times = if fresh.is_multiple_of(2) { OVERSAMPLE } else { 1 };
                fresh_restart(problem, np, times, &hints, &mut rng)
            }
        };
        evaluations += n;
        jade = Jade::new();
        mark = (best_member(&pop).f, generation);
    }
    let mut best = niches.best_with(best_member(&pop)).clone();
    if best.f.feasible() && settings.polish_evaluations > 0 && stopped != StopReason::Cancelled {
        let (x, f, n) = constrained_gauss_newton(problem, &best.x, best.f, settings.polish_evaluations, stop);
        evaluations += n;
        if f.better_than(&best.f) {
            best = Member { x, f };
        }
        let (x, f, n) = nelder_mead(problem, &best.x, best.f, settings.polish_evaluations, stop);
        evaluations += n;
        if f.better_than(&best.f) {
            best = Member { x, f };
        }
        let (x, f, n) = problem.refit_gaits(&best.x, best.f, settings.polish_evaluations / 10, stop);
        evaluations += n;
        best = Member { x, f };
        history.push(Some(best.f.j));
    }
    let values = problem.values(&best.x);
    let diagnosis = (!best.f.feasible()).then(|| {
        problem
            .diagnose_set(&best.x)
            .unwrap_or_else(|| diagnose(problem, &values))
    });
    Outcome {
        gaits: if problem.gait_count() > 1 || !problem.per_gait_params().is_empty() {
            problem.case_outcomes(&best.x)
        } else {
            Vec::new()
        },
        best: Candidate {
            values,
            fitness: best.f,
        },
        feasible: best.f.feasible(),
        history,
        generations: generation,
        evaluations,
        elapsed_s: clock.elapsed().as_secs_f64(),
        stopped,
        restarts,
        diagnosis,
    }
}

/// Why a run stops now, if it does: cancelled, its target reached, its generation
/// limit or its budget on `clock` spent — the one stop rule of synthesis and co-design.
pub(crate) fn stop_reason(
    cancel: &AtomicBool,
    target_reached: bool,
    generation: usize,
    generations: Option<usize>,
    budget: Option<Duration>,
    clock: &dyn Clock,
) -> Option<StopReason> {
    if cancel.load(Ordering::Relaxed) {
        Some(StopReason::Cancelled)
    } else if target_reached {
        Some(StopReason::Target)
    } else if generations.is_some_and(|g| generation >= g) {
        Some(StopReason::Generations)
    } else if budget.is_some_and(|b| clock.elapsed() >= b) {
        Some(StopReason::Budget)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::gait::Gait;
    use crate::linkage::design::Design;

    #[test]
    fn a_restart_hints_every_fourth_member_and_keeps_the_rest_diverse() {
        // D112 with its first four genes hinted at the thesis's values: hinted draws
        // rank best, so hinting before the oversampled selection kept them all.
        let thesis = Design::thesis();
        let problem = Problem::new(&thesis, &Gait::thesis(), ProblemSettings::default()).unwrap();
        let genes = problem.genes(&thesis.values);
        let hints: Vec<(usize, f64)> = (0..4).map(|k| (k, genes[k])).collect();
        let np = 48;
        let (pop, n) = fresh_restart(&problem, np, OVERSAMPLE, &hints, &mut Rng::new(7));
        assert_eq!(pop.len(), np);
        let hinted = |m: &Member| hints.iter().all(|&(k, v)| m.x[k] == v);
        assert_eq!(pop.iter().filter(|m| hinted(m)).count(), np / 4);
        assert_eq!(n, (OVERSAMPLE * np + np / 4) as u64);
        for (i, m) in pop.iter().enumerate() {
            assert_eq!(hinted(m), i % 4 == 0, "member {i}");
            // Each member's fitness is its own vector's.
            let (f, _) = problem.evaluate(&m.x, None, &mut problem.scratch());
            assert_eq!(m.f, f, "member {i}");
        }
        // A plain draw (every other fresh restart) is hinted alike.
        let (plain, n) = fresh_restart(&problem, np, 1, &hints, &mut Rng::new(7));
        assert_eq!(n, (np + np / 4) as u64);
        assert_eq!(plain.iter().filter(|m| hinted(m)).count(), np / 4);
        // Without hints a restart is the oversampled selection alone.
        let (plain, n) = fresh_restart(&problem, np, OVERSAMPLE, &[], &mut Rng::new(7));
        assert_eq!(n, (OVERSAMPLE * np) as u64);
        assert!(plain.iter().all(|m| !hinted(m)));
    }
}

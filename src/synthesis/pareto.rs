//! Co-design: synthesis of the whole machine, not only of its curve. A Pareto front
//! over tracking (J), motor energy per cycle, peak motor torque and footprint, under
//! the synthesis constraints (closure over the revolution, Grashof crank-rockers,
//! singularity margin ξ, joint limits, bounds) and the engineering ones (transmission
//! angle, footprint box, largest link) of [`ProblemSettings`](crate::synthesis::ProblemSettings).
//!
//! The search is generalised differential evolution (GDE3: Kukkonen and Lampinen,
//! "GDE3: the third evolution step of generalized differential evolution", IEEE CEC
//! 2005): DE/rand/1/bin trials, a trial replaces its parent when it dominates it, both
//! stay when neither dominates, and the population is cut back by non-dominated
//! sorting and crowding distance (Deb et al.'s NSGA-II). Domination is constrained
//! (Deb's rules: feasible beats infeasible; two infeasible by violation). Every
//! feasible candidate is offered to an archive of non-dominated designs, the front so
//! far. Trials are made on one thread from the seed and evaluated in parallel, so a
//! run is the same for a seed on any number of threads.
//!
//! Each feasible candidate gets its own mass model from its dimensions
//! ([`MassModel::of_material`]) and an inverse-dynamics cycle at the chosen speed.

use crate::dynamics::{CrankMotion, DynamicsPlan, DynamicsSettings, Hardware, LinkMaterial, MassModel, Subject};
use crate::job::{Clock, WallClock};
use crate::rng::Rng;
use crate::synthesis::{EvalScratch, Problem, StopReason};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// The objectives, in [`Point::objectives`] order, all minimised.
pub const OBJECTIVES: [&str; 4] = ["objective_j", "energy_j", "peak_torque_nm", "extent_mm"];

/// Samples per cycle of the inverse dynamics inside the search. The figures a front
/// reports are re-measured at 720 samples ([`crate::analysis::metrics`]); `tests/pareto.rs`
/// bounds the difference.
pub const SEARCH_DYNAMICS_SAMPLES: usize = 180;

/// What a co-design evaluates: the synthesis problem (constraints and J) and the
/// dynamics model of every candidate.
#[derive(Clone, Debug)]
pub struct CoDesign {
    /// Constraints, bounds and the gait.
    pub problem: Problem,
    /// Bar stock of the links.
    pub material: LinkMaterial,
    /// Pins, bushings and cuffs on the links.
    pub hardware: Hardware,
    /// The user's thigh and shank.
    pub subject: Subject,
    /// Crank speed (fraction of normal walking).
    pub speed_fraction: f64,
    /// Inverse-dynamics samples per cycle.
    pub dynamics_samples: usize,
    /// Largest acceptable J (rad²): a machine that does not follow the gait is not a
    /// design, however little energy it needs (moving the leg less always costs less).
    pub max_j: f64,
    /// Upper limits on the dynamics figures, e.g. a reference design's ("at least as
    /// good as mine"); `None`: unbounded.
    pub caps: Option<Caps>,
    /// Whether energy and torque count the optimal springs of each front design.
    pub springs: SpringMode,
    /// The inverse-dynamics plan of `problem`'s linkage ([`DynamicsPlan::new`]), made
    /// once for every candidate.
    pub dynamics: DynamicsPlan,
    /// Over a gait set ([`CoDesign::for_set`]): each gait's subject and crank speed, in
    /// the set's order; empty for one gait, worn by `subject` at `speed_fraction`.
    pub set_loads: Vec<GaitLoad>,
}

/// Who wears the machine for one gait of a set, and how fast it runs.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitLoad {
    /// The subject (body mass and segment masses).
    pub subject: Subject,
    /// Crank speed for this gait (fraction of normal walking).
    pub speed_fraction: f64,
}

/// What a co-design asks of its study beyond the study itself.
#[derive(Clone, Debug)]
pub struct CoDesignRequest {
    /// The constraints: the study's ([`crate::study::StudySettings::problem_settings`])
    /// with any the user overrides.
    pub limits: crate::synthesis::ProblemSettings,
    /// Largest acceptable J (rad²).
    pub max_j: f64,
    /// A reference to be at least as good as on every figure ([`dominate`]).
    pub dominate: Option<crate::analysis::metrics::Metrics>,
    /// Springs in the energy objective.
    pub springs: SpringMode,
}

impl CoDesign {
    /// The co-design of `design`'s type for `gait`, worn by `subject` at
    /// `speed_fraction` of normal walking speed. A reference to dominate tightens the
    /// limits and caps the dynamics figures.
    pub fn new(
        design: &crate::Design,
        gait: &crate::Gait,
        subject: Subject,
        speed_fraction: f64,
        req: CoDesignRequest,
    ) -> Result<CoDesign, String> {
        CoDesign::assemble(req, subject, speed_fraction, |limits| {
            Problem::new(design, gait, limits)
        })
    }

    /// The co-design of `design`'s type for every gait of `set`: one machine, its shared
    /// dimensions for all gaits, the crank's start and `req.limits.adjustable` set per
    /// gait ([`Problem::for_set`]); gait k worn by `loads[k].subject` at
    /// `loads[k].speed_fraction`. J, energy and peak torque are each combined over the
    /// gaits by the set's objective (the worst, or the weighted mean); the footprint,
    /// extent and transmission angle are each the worst over the gaits. A reference to
    /// dominate gives figures over the same set.
    pub fn for_set(
        design: &crate::Design,
        set: &crate::gait::set::GaitSet,
        loads: Vec<GaitLoad>,
        req: CoDesignRequest,
    ) -> Result<CoDesign, String> {
        if loads.len() != set.cases.len() {
            return Err(format!("{} gait loads for {} gaits", loads.len(), set.cases.len()));
        }
        let first = loads.first().ok_or("the gait set is empty")?.clone();
        let springs = req.springs;
        let mut co = CoDesign::assemble(req, first.subject, first.speed_fraction, |limits| {
            Problem::for_set(design, set, limits)
        })?;
        if co.problem.cases.is_some() {
            if springs == SpringMode::Both {
                return Err("springs in a co-design over a gait set are not built (one spring window would have to serve every gait); use --springs none".into());
            }
            co.set_loads = loads;
        }
        Ok(co)
    }

    /// The co-design of the problem `problem_of` builds under the request's limits
    /// (tightened by a reference to dominate), for one gait.
    fn assemble(
        req: CoDesignRequest,
        subject: Subject,
        speed_fraction: f64,
        problem_of: impl FnOnce(crate::synthesis::ProblemSettings) -> Result<Problem, crate::synthesis::SynthError>,
    ) -> Result<CoDesign, String> {
        let mut limits = req.limits;
        let held = req.dominate.as_ref().map(|m| dominate(&mut limits, req.max_j, m));
        let problem = problem_of(limits).map_err(|e| e.to_string())?;
        Ok(CoDesign {
            dynamics: DynamicsPlan::new(&problem.linkage).map_err(|e| e.to_string())?,
            problem,
            material: LinkMaterial::default(),
            hardware: Hardware::default(),
            subject,
            speed_fraction,
            dynamics_samples: SEARCH_DYNAMICS_SAMPLES,
            max_j: held.map_or(req.max_j, |h| h.0),
            caps: held.map(|h| h.1),
            springs: req.springs,
            set_loads: Vec::new(),
        })
    }
}

impl CoDesign {
    /// The same co-design held to reference figures `r` ("at least as good as it",
    /// [`dominate`]): its limits tightened, its J limit and caps set.
    pub fn dominating(&self, r: &crate::analysis::metrics::Metrics) -> Result<CoDesign, String> {
        let mut limits = self.problem.settings().clone();
        let (max_j, caps) = dominate(&mut limits, self.max_j, r);
        Ok(CoDesign {
            problem: self.problem.with_settings(limits).map_err(|e| e.to_string())?,
            max_j,
            caps: Some(caps),
            ..self.clone()
        })
    }
}

/// Springs in the co-design's energy objective.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub enum SpringMode {
    /// The bare machine.
    #[default]
    None,
    /// Optimal clutched springs at hip and knee (one window per cycle, the thesis's
    /// smooth release, stiffness ≤ 100 N·m/rad; thesis case "both") for each design on
    /// the front. Optimising springs takes about 10⁴ times an evaluation, so the search
    /// runs on the bare machines for [`1 − SPRING_SHARE`](SPRING_SHARE) of the budget;
    /// then every front design gets its springs and the front is cut back to those
    /// that stay non-dominated with them.
    Both,
}

/// Largest spring stiffness of the spring stage (N·m/rad; thesis eq. 6.13).
const SPRING_K_MAX: f64 = 100.0;

/// Share of the budget kept for the spring stage of [`SpringMode::Both`].
pub const SPRING_SHARE: f64 = 0.15;

/// Upper limits on a candidate's dynamics figures, as constraints.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Caps {
    /// Motor energy per cycle (J).
    pub energy_j: f64,
    /// Peak motor torque (N·m).
    pub peak_torque_nm: f64,
}

/// Holds a search to a reference design's figures `m` ("at least as good as it"):
/// tightens `limits`' transmission angle and footprint to its own (never loosens
/// them) and returns the J limit (the tighter of `max_j` and its J) and the caps on
/// energy and peak torque.
pub fn dominate(
    limits: &mut crate::synthesis::ProblemSettings,
    max_j: f64,
    m: &crate::analysis::metrics::Metrics,
) -> (f64, Caps) {
    if let Some(t) = m.min_transmission_deg {
        limits.min_transmission_deg = Some(limits.min_transmission_deg.unwrap_or(0.0).max(t));
    }
    let [w, h] = m.footprint_mm;
    limits.max_footprint_mm = Some(limits.max_footprint_mm.map_or((w, h), |(a, b)| (a.min(w), b.min(h))));
    let caps = Caps {
        energy_j: m.energy_j,
        peak_torque_nm: m.peak_torque_nm,
    };
    (max_j.min(m.objective_j), caps)
}

/// Violation per unit of relative excess over a cap (mm-equivalent: 10 % over counts
/// as 10 mm beyond a geometric limit).
const CAP_TO_MM: f64 = 100.0;

/// How much the search's caps are loosened (relative): its dynamics at
/// [`SEARCH_DYNAMICS_SAMPLES`] differ from the reported ones by less than this (see
/// `tests/codesign.rs`), and a design enters the front only when within the exact caps
/// at the reported sample count ([`CoDesign::within_caps_as_reported`]).
const SEARCH_CAP_SLACK: f64 = 0.01;

impl Caps {
    /// The caps the search applies to its own, coarser dynamics.
    fn for_search(&self) -> Caps {
        Caps {
            energy_j: self.energy_j * (1.0 + SEARCH_CAP_SLACK),
            peak_torque_nm: self.peak_torque_nm * (1.0 + SEARCH_CAP_SLACK),
        }
    }

    /// How far (mm-equivalent) `energy_j` and `peak_torque_nm` exceed the caps; 0
    /// when within both.
    pub fn violation(&self, energy_j: f64, peak_torque_nm: f64) -> f64 {
        let over = |v: f64, cap: f64| (v / cap - 1.0).max(0.0);
        CAP_TO_MM * (over(energy_j, self.energy_j) + over(peak_torque_nm, self.peak_torque_nm))
    }
}

/// Violation per rad² of J above [`CoDesign::max_j`] (mm-equivalent).
const J_TO_MM: f64 = 100.0;

/// One evaluated candidate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Point {
    /// Full parameter vector (over a gait set, the first gait's).
    pub values: Vec<f64>,
    /// The design vector ([`Problem::genes`]): over a gait set it holds every gait's
    /// settings ([`Problem::case_outcomes`] lists them).
    pub genes: Vec<f64>,
    /// J (rad²), energy per cycle (J), peak torque (N·m), extent (mm); infinite when
    /// infeasible.
    pub objectives: [f64; 4],
    /// Constraint violation (0 = feasible) against the J limit and caps in force.
    pub violation: f64,
    /// The geometric part of the violation (closure, Grashof, ξ, limits, footprint,
    /// transmission) and undefined dynamics, without the J limit and the caps.
    pub geometric_violation: f64,
    /// J (rad²), also where it is above the limit.
    pub j_rad2: f64,
    /// Worst transmission angle over every Assur group and the cycle (deg; on a dyad
    /// min(μ, 180° − μ)); infinite for a linkage that closes no loop.
    pub min_transmission_deg: f64,
    /// Bounding box of every joint over the cycle, width and height (mm).
    pub footprint_mm: [f64; 2],
    /// With [`SpringMode::Both`], once the front's springs are optimised: the optimal
    /// clutched springs; energy and peak torque in [`Point::objectives`] are then those
    /// with these springs.
    pub springs: Option<crate::dynamics::SpringCase>,
}

impl Point {
    /// All constraints hold.
    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Constrained domination: feasible beats infeasible, two infeasible by violation,
    /// two feasible by Pareto dominance.
    pub fn dominates(&self, o: &Point) -> bool {
        match (self.feasible(), o.feasible()) {
            (true, false) => true,
            (false, true) => false,
            (false, false) => self.violation < o.violation,
            (true, true) => {
                let (a, b) = (&self.objectives, &o.objectives);
                (0..4).all(|k| a[k] <= b[k]) && (0..4).any(|k| a[k] < b[k])
            }
        }
    }
}

impl CoDesign {
    /// Evaluates design vector `x`.
    pub fn evaluate<'s>(&'s self, x: &[f64], s: &mut EvalScratch<'s>) -> Point {
        let (f, _) = self.problem.evaluate(x, None, s);
        let values = self.problem.values(x);
        let fe = s.feasibility();
        let mut point = Point {
            values,
            genes: x.to_vec(),
            objectives: [f64::INFINITY; 4],
            violation: f.violation,
            geometric_violation: f.violation,
            j_rad2: f.j,
            min_transmission_deg: fe
                .transmission_rad
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
                .to_degrees(),
            footprint_mm: fe.footprint_mm,
            springs: None,
        };
        if !f.feasible() {
            return point;
        }
        let extent = fe.extent_mm;
        match self.sizing(x, s, self.dynamics_samples) {
            Some((energy, torque)) => point.objectives = [f.j, energy, torque, extent],
            // Dynamics undefined (a singular pose): not a design to build.
            None => point.geometric_violation = f64::MIN_POSITIVE,
        }
        rescore(&mut point, &self.final_limits());
        point
    }

    /// Motor energy per cycle (J) and peak |torque| (N·m) of design vector `x`, whose
    /// evaluation left its linkage prepared in `s`, at `samples` per cycle; over a gait
    /// set, each gait's at its own settings, subject and speed, combined by the set's
    /// objective. `None` where the dynamics are undefined.
    fn sizing<'s>(&'s self, x: &[f64], s: &mut EvalScratch<'s>, samples: usize) -> Option<(f64, f64)> {
        let Some(c) = self.problem.cases.as_ref().filter(|_| !self.set_loads.is_empty()) else {
            return self.sizing_at(s.prepared()?, &self.subject, self.speed_fraction, samples);
        };
        // Combined as they come (no buffers per evaluation), as SetObjective::combine
        // combines: the largest, or the weighted sum in the set's order.
        use crate::synthesis::SetObjective::{Mean, Worst};
        let start = match c.objective {
            Worst => f64::NEG_INFINITY,
            Mean => 0.0,
        };
        let (mut energy, mut torque) = (start, start);
        for (k, (load, &w)) in self.set_loads.iter().zip(&c.weights).enumerate() {
            if !self.problem.prepare_gait(x, k, s) {
                return None;
            }
            let (e, t) = self.sizing_at(s.prepared()?, &load.subject, load.speed_fraction, samples)?;
            (energy, torque) = match c.objective {
                Worst => (energy.max(e), torque.max(t)),
                Mean => (energy + e * w, torque + t * w),
            };
        }
        Some((energy, torque))
    }

    /// Energy and peak torque of prepared linkage `p` worn by `subject` at
    /// `speed_fraction`, with its material-model masses.
    fn sizing_at(
        &self,
        p: &crate::linkage::kinematics::Prepared<'_>,
        subject: &Subject,
        speed_fraction: f64,
        samples: usize,
    ) -> Option<(f64, f64)> {
        let settings = self.dynamics_at(speed_fraction, samples);
        let z = MassModel::of_material(&self.problem.linkage, p, &self.material, &self.hardware, Some(subject))
            .and_then(|m| self.dynamics.cycle(p, &m, &settings))
            .ok()?
            .sizing();
        (z.energy_j.is_finite() && z.peak_torque_nm.is_finite()).then_some((z.energy_j, z.peak_torque_nm))
    }

    /// Inverse-dynamics settings at crank speed `speed_fraction` with `samples` per
    /// cycle.
    fn dynamics_at(&self, speed_fraction: f64, samples: usize) -> DynamicsSettings {
        DynamicsSettings {
            crank: CrankMotion::Constant { speed_fraction },
            samples,
            ..DynamicsSettings::default()
        }
    }

    /// True without caps; with them, whether `p`'s design keeps within them when its
    /// dynamics are computed as they are reported ([`crate::analysis::metrics::METRIC_SAMPLES`]
    /// per cycle, not the search's [`CoDesign::dynamics_samples`]), so that a front
    /// design re-measured by `exolink dynamics` is within them too.
    pub fn within_caps_as_reported(&self, p: &Point) -> bool {
        let Some(c) = &self.caps else { return true };
        let mut s = self.problem.scratch();
        let (f, _) = self.problem.evaluate(&p.genes, None, &mut s);
        f.feasible()
            && self
                .sizing(&p.genes, &mut s, crate::analysis::metrics::METRIC_SAMPLES)
                .is_some_and(|(e, t)| c.violation(e, t) == 0.0)
    }

    /// The optimal springs of design `values` (thesis case "both" on the outputs the
    /// design has), at the search's dynamics samples; `None` where the dynamics are
    /// undefined.
    pub fn optimal_springs(&self, values: &[f64]) -> Option<crate::dynamics::SpringCase> {
        use crate::dynamics::{SpringGeometry, SpringKind, SpringStudy, THESIS_RELEASE_SHARPNESS};
        let design = self.problem.design(values, "candidate");
        let prepared = design.prepare();
        let settings = self.dynamics_at(self.speed_fraction, self.dynamics_samples);
        let mass = MassModel::of_material(
            &self.problem.linkage,
            &prepared,
            &self.material,
            &self.hardware,
            Some(&self.subject),
        )
        .ok()?;
        let study = SpringStudy::of_linkage(&prepared, &mass, &settings).ok()?;
        let outputs: Vec<&str> = study.roles.iter().map(|(_, n)| n.as_str()).collect();
        let kind = SpringKind::Clutched {
            smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
        };
        study
            .optimise_with("both", &outputs, kind, &|_| SpringGeometry::Torsional, SPRING_K_MAX)
            .ok()
    }

    fn evaluate_all(&self, xs: &[Vec<f64>]) -> Vec<Point> {
        xs.par_iter()
            .map_init(|| self.problem.scratch(), |s, x| self.evaluate(x, s))
            .collect()
    }
}

/// How to search.
#[derive(Clone, Debug, PartialEq)]
pub struct ParetoSettings {
    /// Seed of the run.
    pub seed: u64,
    /// Population size.
    pub population: usize,
    /// Wall-clock budget.
    pub budget: Option<Duration>,
    /// Generation limit.
    pub generations: Option<usize>,
    /// Evaluation limit: the run stops after the generation that reaches it. With a
    /// generation or evaluation limit and no time budget a run is the same on any
    /// machine, however loaded.
    pub evaluations: Option<u64>,
    /// Most designs kept on the front (the most crowded are dropped).
    pub archive: usize,
    /// Full parameter vectors to start from besides random ones ("improve mine").
    pub starts: Vec<Vec<f64>>,
    /// Design vectors ([`Problem::genes`]'s layout, e.g. an earlier front's
    /// [`Point::genes`]) to start from before `starts`: over a gait set they keep each
    /// gait's settings, which a full parameter vector cannot hold.
    pub gene_starts: Vec<Vec<f64>>,
    /// Tracking starts: this many single-objective syntheses (together at most half the
    /// budget) (JADE with its
    /// constrained Gauss–Newton polish, from random starts, seeds derived from `seed`) put
    /// well-tracking designs into the first population, which a search over four
    /// objectives from random starts finds slowly.
    pub tracking_starts: usize,
    /// Generations of each tracking start.
    pub tracking_generations: usize,
    /// A reference design's figures (e.g. D112's) that a plain search (no caps, no
    /// springs) also looks for designs at least as good as: see [`run_with_clock`].
    pub reference: Option<crate::analysis::metrics::Metrics>,
}

impl Default for ParetoSettings {
    fn default() -> Self {
        ParetoSettings {
            seed: 1,
            population: 64,
            budget: Some(Duration::from_secs(60)),
            generations: None,
            evaluations: None,
            archive: 100,
            starts: Vec::new(),
            gene_starts: Vec::new(),
            tracking_starts: 4,
            tracking_generations: 5000,
            reference: None,
        }
    }
}

impl ParetoSettings {
    /// Checks the ranges; the message names the setting.
    pub fn check(&self) -> Result<(), String> {
        if !(8..=10_000).contains(&self.population) {
            return Err(format!("population must be 8 to 10000, got {}", self.population));
        }
        if !(1..=100_000).contains(&self.archive) {
            return Err(format!("archive must be 1 to 100000, got {}", self.archive));
        }
        if self.budget.is_none() && self.generations.is_none() && self.evaluations.is_none() {
            return Err("give a time budget, a generation limit or an evaluation limit".into());
        }
        Ok(())
    }
}

/// Where a run stands.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Progress {
    /// Generations done.
    pub generation: usize,
    /// Candidates evaluated.
    pub evaluations: u64,
    /// Seconds since the start.
    pub elapsed_s: f64,
    /// Designs on the front.
    pub front: usize,
    /// Feasible members of the population.
    pub feasible: usize,
    /// Best J on the front.
    pub best_j: Option<f64>,
}

/// The end of a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Outcome {
    /// Non-dominated feasible designs, by increasing J.
    pub front: Vec<Point>,
    /// Candidates evaluated.
    pub evaluations: u64,
    /// Seconds.
    pub elapsed_s: f64,
    /// Generations.
    pub generations: usize,
    /// Why it stopped.
    pub stopped: StopReason,
    /// With an empty front: what the candidate closest to feasible still violates.
    pub diagnosis: Option<String>,
}

/// What the candidate of `pop` closest to feasible still violates, by name: the
/// geometric constraints, J above its limit, dynamics over the caps.
fn diagnose(co: &CoDesign, pop: &[Point]) -> String {
    let Some(p) = pop.iter().min_by(|a, b| a.violation.total_cmp(&b.violation)) else {
        return "no candidate was evaluated".into();
    };
    if p.geometric_violation > 0.0 {
        return crate::synthesis::diagnose(&co.problem, &p.values);
    }
    let mut why = Vec::new();
    if !(p.j_rad2 <= co.max_j) {
        why.push(format!("J = {:.5} rad² is above the limit {:.5}", p.j_rad2, co.max_j));
    }
    if let Some(c) = &co.caps
        && p.objectives[1].is_finite()
    {
        let [_, e, t, _] = p.objectives;
        if e > c.energy_j {
            why.push(format!("motor energy {e:.3} J is above the cap {:.3} J", c.energy_j));
        }
        if t > c.peak_torque_nm {
            why.push(format!(
                "peak torque {t:.3} N·m is above the cap {:.3} N·m",
                c.peak_torque_nm
            ));
        }
    }
    if why.is_empty() {
        // Within the search's limits, not within the caps at the reported samples.
        return "no design within the caps when its dynamics are computed as reported".into();
    }
    format!("no design within the limits; the closest: {}", why.join("; "))
}

/// Added to a geometric violation so that it outranks any excess of J or the caps.
const GEOMETRY_FIRST: f64 = 1e9;

/// The limits a candidate's figures are held to at one point of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Limits {
    /// Largest J (rad²).
    max_j: f64,
    /// Caps on energy and peak torque, as the search applies them (loosened by
    /// [`SEARCH_CAP_SLACK`]).
    caps: Option<Caps>,
}

impl CoDesign {
    /// The limits at the end of a run: what the front is held to.
    fn final_limits(&self) -> Limits {
        Limits {
            max_j: self.max_j,
            caps: self.caps.as_ref().map(Caps::for_search),
        }
    }
}

/// Sets `p`'s violation: its geometric violation where it has one (then J and the
/// dynamics do not count), else J above its limit and energy and torque over the caps.
fn rescore(p: &mut Point, lim: &Limits) {
    p.violation = if p.geometric_violation > 0.0 {
        // Geometry first: a machine that does not work is worse than any that does,
        // however far over J or the caps that one is.
        GEOMETRY_FIRST + p.geometric_violation
    } else {
        let j = if p.j_rad2 <= lim.max_j {
            0.0
        } else {
            J_TO_MM * (p.j_rad2 - lim.max_j).max(f64::MIN_POSITIVE)
        };
        let caps = lim.caps.map_or(0.0, |c| c.violation(p.objectives[1], p.objectives[2]));
        j + caps
    };
}

/// Offers `p` to the non-dominated archive: only designs meeting every constraint and
/// the final J limit, and, under [`Caps`], within them also at the reported
/// [`crate::analysis::metrics::METRIC_SAMPLES`] ([`CoDesign::within_caps_as_reported`]).
fn offer(co: &CoDesign, archive: &mut Vec<Point>, p: &Point, cap: usize) {
    let mut p = p.clone();
    rescore(&mut p, &co.final_limits());
    if !p.feasible() || archive.iter().any(|a| a.dominates(&p) || a.objectives == p.objectives) {
        return;
    }
    if !co.within_caps_as_reported(&p) {
        return;
    }
    archive.retain(|a| !p.dominates(a));
    archive.push(p);
    while archive.len() > cap {
        let d = crowding(archive, &(0..archive.len()).collect::<Vec<_>>());
        // Never drop an extreme (infinite distance); drop the most crowded.
        let (i, _) = d
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .unwrap_or((0, &0.0));
        archive.swap_remove(i);
    }
}

/// Crowding distance of the members `idx` of `pop` (NSGA-II), over the objectives
/// normalised by their range.
fn crowding(pop: &[Point], idx: &[usize]) -> Vec<f64> {
    let n = idx.len();
    let mut d = vec![0.0; n];
    for k in 0..4 {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| pop[idx[a]].objectives[k].total_cmp(&pop[idx[b]].objectives[k]));
        let (lo, hi) = (pop[idx[order[0]]].objectives[k], pop[idx[order[n - 1]]].objectives[k]);
        d[order[0]] = f64::INFINITY;
        d[order[n - 1]] = f64::INFINITY;
        let span = hi - lo;
        if !(span > 0.0 && span.is_finite()) {
            continue;
        }
        for w in 1..n.saturating_sub(1) {
            let (a, b) = (
                pop[idx[order[w - 1]]].objectives[k],
                pop[idx[order[w + 1]]].objectives[k],
            );
            d[order[w]] += (b - a) / span;
        }
    }
    d
}

/// Keeps the `np` best of `pop`: non-dominated fronts in order, the last front cut by
/// crowding distance (infeasible members, which never dominate feasible ones, come
/// last and by violation).
fn truncate(pop: Vec<Point>, np: usize) -> Vec<Point> {
    if pop.len() <= np {
        return pop;
    }
    let n = pop.len();
    let mut dominated_by = vec![0usize; n];
    let mut dominates: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..n {
            if i != j && pop[i].dominates(&pop[j]) {
                dominates[i].push(j);
                dominated_by[j] += 1;
            }
        }
    }
    let mut front: Vec<usize> = (0..n).filter(|&i| dominated_by[i] == 0).collect();
    let mut keep: Vec<usize> = Vec::with_capacity(np);
    while !front.is_empty() && keep.len() < np {
        if keep.len() + front.len() <= np {
            keep.extend(&front);
        } else {
            let d = crowding(&pop, &front);
            let mut order: Vec<usize> = (0..front.len()).collect();
            order.sort_by(|&a, &b| d[b].total_cmp(&d[a]).then(a.cmp(&b)));
            keep.extend(order.iter().take(np - keep.len()).map(|&o| front[o]));
            break;
        }
        let mut next = Vec::new();
        for &i in &front {
            for &j in &dominates[i] {
                dominated_by[j] -= 1;
                if dominated_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        front = next;
    }
    keep.sort_unstable();
    let mut slots: Vec<Option<Point>> = pop.into_iter().map(Some).collect();
    keep.into_iter().filter_map(|i| slots[i].take()).collect()
}

/// A DE/rand/1/bin trial for member `i` (scale factor dithered in [0.4, 0.9],
/// crossover rate 0.1 or 0.9 at random, so the search both moves along single
/// parameters and whole directions).
fn trial(co: &CoDesign, xs: &[Vec<f64>], i: usize, rng: &mut Rng) -> Vec<f64> {
    let n = xs.len();
    let pick = |rng: &mut Rng, not: &[usize]| loop {
        let r = rng.below(n);
        if !not.contains(&r) {
            return r;
        }
    };
    let r1 = pick(rng, &[i]);
    let r2 = pick(rng, &[i, r1]);
    let r3 = pick(rng, &[i, r1, r2]);
    let f = rng.range(0.4, 0.9);
    let cr = if rng.uniform() < 0.5 { 0.1 } else { 0.9 };
    let d = xs[i].len();
    let jrand = rng.below(d);
    let mut u = xs[i].clone();
    for k in 0..d {
        if k == jrand || rng.uniform() < cr {
            u[k] = xs[r1][k] + f * (xs[r2][k] - xs[r3][k]);
        }
    }
    co.problem.repair(&mut u, &xs[i]);
    u
}

/// The limits at the start: J at the median of the first population's geometrically
/// feasible members, and, under caps, energy and peak torque at the largest among
/// those within that J (never tighter than the final limits), so that the
/// well-tracking starts, which often need too much energy, are feasible at first. They
/// then tighten linearly to the final ones over the first half of the run (an
/// ε-constraint schedule), so that the search spreads over energy, torque and
/// footprint while J comes down, instead of first minimising J alone.
fn initial_limits(co: &CoDesign, pop: &[Point]) -> Limits {
    let working: Vec<&Point> = pop
        .iter()
        .filter(|p| p.geometric_violation == 0.0 && p.objectives.iter().all(|v| v.is_finite()))
        .collect();
    let mut js: Vec<f64> = working.iter().map(|p| p.objectives[0]).collect();
    js.sort_by(f64::total_cmp);
    let fin = co.final_limits();
    let max_j = js.get(js.len() / 2).copied().unwrap_or(fin.max_j).max(fin.max_j);
    let largest = |k: usize, at_least: f64| {
        working
            .iter()
            .filter(|p| p.objectives[0] <= max_j)
            .map(|p| p.objectives[k])
            .fold(at_least, f64::max)
    };
    Limits {
        max_j,
        caps: fin.caps.map(|c| Caps {
            energy_j: largest(1, c.energy_j),
            peak_torque_nm: largest(2, c.peak_torque_nm),
        }),
    }
}

/// The limits at `progress` (0–1 of the run), from `relaxed` to `fin`.
fn limits_at(fin: &Limits, relaxed: &Limits, progress: f64) -> Limits {
    let w = (1.0 - 2.0 * progress).max(0.0);
    let at = |f: f64, r: f64| f + (r - f) * w;
    Limits {
        max_j: at(fin.max_j, relaxed.max_j),
        caps: fin.caps.zip(relaxed.caps).map(|(f, r)| Caps {
            energy_j: at(f.energy_j, r.energy_j),
            peak_torque_nm: at(f.peak_torque_nm, r.peak_torque_nm),
        }),
    }
}

/// How far the run is (0–1): by generations or evaluations when limited (the further
/// of the two), else by time.
fn search_progress(settings: &ParetoSettings, generation: usize, evaluations: u64, elapsed: Duration) -> f64 {
    let by_gen = settings.generations.map(|g| generation as f64 / g.max(1) as f64);
    let by_evals = settings.evaluations.map(|e| evaluations as f64 / e.max(1) as f64);
    let by_time = settings
        .budget
        .map(|b| elapsed.as_secs_f64() / b.as_secs_f64().max(1e-9));
    match (by_gen, by_evals, by_time) {
        (None, None, Some(t)) => t.min(1.0),
        (None, None, None) => 1.0,
        (g, e, _) => g.unwrap_or(0.0).max(e.unwrap_or(0.0)).min(1.0),
    }
}

/// Generations between two local polishes of J.
const POLISH_EVERY: usize = 5;

/// Memetic step: constrained Gauss–Newton on J (keeping every constraint) from one member —
/// the best tracker, or every other time a random member — and the result offered to
/// the population and the front. Returns the evaluations used.
fn polish(
    co: &CoDesign,
    pop: &mut Vec<Point>,
    archive: &mut Vec<Point>,
    (cap, limit): (usize, &Limits),
    rng: &mut Rng,
    cancel: &AtomicBool,
) -> u64 {
    let key = |p: &Point| {
        if p.feasible() {
            p.objectives[0]
        } else {
            1e6 + p.violation
        }
    };
    let i = if rng.uniform() < 0.5 {
        (0..pop.len())
            .min_by(|&a, &b| key(&pop[a]).total_cmp(&key(&pop[b])))
            .unwrap_or(0)
    } else {
        rng.below(pop.len())
    };
    let x = pop[i].genes.clone();
    let mut s = co.problem.scratch();
    let (f0, _) = co.problem.evaluate(&x, None, &mut s);
    if !f0.feasible() {
        return 1;
    }
    let (x, _, n) = crate::synthesis::constrained_gauss_newton(&co.problem, &x, f0, 300, cancel);
    let mut p = co.evaluate(&x, &mut s);
    offer(co, archive, &p, cap);
    rescore(&mut p, limit);
    pop.push(p);
    n + 2
}

/// The search's share of the budget: all of it, less [`SPRING_SHARE`] with springs.
fn search_budget(co: &CoDesign, settings: &ParetoSettings) -> Option<Duration> {
    settings.budget.map(|b| match co.springs {
        SpringMode::None => b,
        SpringMode::Both => b.mul_f64(1.0 - SPRING_SHARE),
    })
}

/// Gives every front design its optimal springs (in parallel, best J first), counts
/// energy and peak torque with them, and keeps the designs that stay non-dominated. A
/// design whose springs cannot be optimised keeps its bare figures and no springs. Once
/// `stop` is raised (the budget is spent) no further design is sized, and those left
/// unsized leave the front — unless none was sized, when the bare front stays whole.
fn spring_stage(
    co: &CoDesign,
    archive: &mut Vec<Point>,
    stop: &AtomicBool,
    left: impl Fn() -> Option<Duration> + Sync,
) {
    use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
    archive.sort_by(|a, b| a.objectives[0].total_cmp(&b.objectives[0]));
    // The longest sizing so far (ns): one is not started when less time than that is left.
    let longest = AtomicU64::new(0);
    let size = |p: &Point| {
        let t = std::time::Instant::now();
        let c = co.optimal_springs(&p.values);
        longest.fetch_max(u64::try_from(t.elapsed().as_nanos()).unwrap_or(u64::MAX), Relaxed);
        c
    };
    let in_time = || !stop.load(Relaxed) && left().is_none_or(|l| l.as_nanos() >= u128::from(longest.load(Relaxed)));
    // None: not reached in time; Some(None): its springs cannot be optimised.
    let cases: Vec<Option<Option<crate::dynamics::SpringCase>>> =
        archive.par_iter().map(|p| in_time().then(|| size(p))).collect();
    if cases.iter().any(Option::is_some) {
        let sized = std::mem::take(archive).into_iter().zip(cases);
        *archive = sized
            .filter_map(|(mut p, c)| {
                if let Some(c) = c.as_ref()? {
                    p.objectives[1] = c.energy_j;
                    p.objectives[2] = c.peak_torque_nm;
                    p.springs = Some(c.clone());
                }
                Some(p)
            })
            .collect();
    }
    let all = std::mem::take(archive);
    for (i, p) in all.iter().enumerate() {
        let dominated = all
            .iter()
            .enumerate()
            .any(|(j, q)| j != i && (q.dominates(p) || (q.objectives == p.objectives && j < i)));
        if !dominated {
            archive.push(p.clone());
        }
    }
}

/// Well-tracking designs from short single-objective syntheses (design vectors, each
/// gait's settings kept over a gait set), and the evaluations they took.
fn tracking_starts(
    co: &CoDesign,
    settings: &ParetoSettings,
    rng: &mut Rng,
    cancel: &AtomicBool,
    mut found_one: impl FnMut(&[f64], u64),
) -> (Vec<Vec<f64>>, u64) {
    let mut found = Vec::new();
    let mut evaluations = 0;
    let starts = settings.tracking_starts.max(1) as u64;
    let population = crate::synthesis::Settings::default().population.max(1) as u64;
    // Under an evaluation limit, together about half of it (a generation evaluates
    // about a population).
    let generations = settings.evaluations.map_or(settings.tracking_generations, |e| {
        let g = (e / (2 * starts * population)).max(1);
        settings
            .tracking_generations
            .min(usize::try_from(g).unwrap_or(usize::MAX))
    });
    for _ in 0..settings.tracking_starts {
        let s = crate::synthesis::Settings {
            seed: rng.next_u64(),
            generations: Some(generations),
            budget: settings
                .budget
                .map(|b| b / (2 * settings.tracking_starts.max(1) as u32)),
            polish_evaluations: 500,
            ..crate::synthesis::Settings::default()
        };
        let out = crate::synthesis::run(&co.problem, &s, cancel, |_, _| {});
        evaluations += out.evaluations;
        // Kept even above the J limit: the search takes them on from there.
        if out.feasible {
            let x = co.problem.genes_of_outcome(&out);
            found_one(&x, evaluations);
            found.push(x);
        }
    }
    (found, evaluations)
}

/// Runs the co-design search on this thread (evaluating in parallel); after every
/// generation `on_generation` sees the progress and the front so far.
pub fn run(
    co: &CoDesign,
    settings: &ParetoSettings,
    cancel: &AtomicBool,
    on_generation: impl FnMut(&Progress, &[Point]),
) -> Outcome {
    run_with_clock(co, settings, cancel, &WallClock::start(), on_generation)
}

/// [`run`] with the budget measured on `clock`. With a [`ParetoSettings::reference`]
/// and no caps or springs, in two stages: a first one under the reference's figures,
/// then the plain search from its front (see [`REFERENCE_SHARE`]).
pub fn run_with_clock(
    co: &CoDesign,
    settings: &ParetoSettings,
    cancel: &AtomicBool,
    clock: &dyn Clock,
    on_generation: impl FnMut(&Progress, &[Point]),
) -> Outcome {
    // A reference's figures are of one gait: not a bar for a set's combined figures.
    let plain = co.caps.is_none() && co.springs == SpringMode::None && co.set_loads.is_empty();
    if let Some(r) = settings.reference.as_ref().filter(|_| plain) {
        // Tighter limits of a problem that was built are accepted; if not, the plain
        // search alone.
        if let Ok(beat) = co.dominating(r) {
            return run_with_reference(co, &beat, r, settings, cancel, clock, on_generation);
        }
    }
    search(co, settings, cancel, clock, on_generation)
}

/// One co-design search (GDE3 with tracking starts and polish). Its budget is a cap:
/// the phases that read no clock (tracking starts, polishes, the spring stage) are
/// stopped at it.
fn search(
    co: &CoDesign,
    settings: &ParetoSettings,
    cancel: &AtomicBool,
    clock: &dyn Clock,
    on_generation: impl FnMut(&Progress, &[Point]),
) -> Outcome {
    crate::job::with_deadline(cancel, clock, settings.budget, |stop| {
        search_until(co, settings, (cancel, stop), clock, on_generation)
    })
}

/// [`search`]'s work: `cancel` decides the stop reason, `stop` (also raised at the
/// budget) ends the phases that read no clock.
fn search_until(
    co: &CoDesign,
    settings: &ParetoSettings,
    (cancel, stop): (&AtomicBool, &AtomicBool),
    clock: &dyn Clock,
    mut on_generation: impl FnMut(&Progress, &[Point]),
) -> Outcome {
    let mut rng = Rng::new(settings.seed);
    let np = settings.population.max(8);
    let mut xs = crate::synthesis::initial_population(&co.problem, np, &mut rng);
    let mut archive: Vec<Point> = Vec::new();
    // Each tracking start's design goes onto the front as soon as it is found, so that
    // the front so far is never empty for long.
    let (tracked, mut evaluations) = tracking_starts(co, settings, &mut rng, stop, |x, evaluations| {
        let mut s = co.problem.scratch();
        let p = co.evaluate(x, &mut s);
        offer(co, &mut archive, &p, settings.archive);
        let progress = Progress {
            generation: 0,
            evaluations,
            elapsed_s: clock.elapsed().as_secs_f64(),
            front: archive.len(),
            feasible: 0,
            best_j: archive.iter().map(|p| p.objectives[0]).reduce(f64::min),
        };
        on_generation(&progress, &archive);
    });
    let dimension = co.problem.dimension();
    let starts = (settings.gene_starts.iter().filter(|x| x.len() == dimension).cloned())
        .chain(settings.starts.iter().map(|v| co.problem.genes(v)))
        .chain(tracked);
    for (x, s) in xs.iter_mut().zip(starts) {
        *x = s;
    }
    let mut pop = co.evaluate_all(&xs);
    evaluations += pop.len() as u64;
    for p in &pop {
        offer(co, &mut archive, p, settings.archive);
    }
    let relaxed = initial_limits(co, &pop);
    let fin = co.final_limits();
    let mut generation = 0;
    let stopped = loop {
        let progress = Progress {
            generation,
            evaluations,
            elapsed_s: clock.elapsed().as_secs_f64(),
            front: archive.len(),
            feasible: pop.iter().filter(|p| p.feasible()).count(),
            best_j: archive.iter().map(|p| p.objectives[0]).reduce(f64::min),
        };
        on_generation(&progress, &archive);
        let budget = search_budget(co, settings);
        if let Some(r) = crate::synthesis::stop_reason(cancel, false, generation, settings.generations, budget, clock) {
            break r;
        }
        if settings.evaluations.is_some_and(|e| evaluations >= e) {
            break StopReason::Evaluations;
        }
        let limit = limits_at(
            &fin,
            &relaxed,
            search_progress(settings, generation, evaluations, clock.elapsed()),
        );
        for p in &mut pop {
            rescore(p, &limit);
        }
        let genes: Vec<Vec<f64>> = pop.iter().map(|p| p.genes.clone()).collect();
        let trials: Vec<Vec<f64>> = (0..pop.len()).map(|i| trial(co, &genes, i, &mut rng)).collect();
        let mut evaluated = co.evaluate_all(&trials);
        for p in &mut evaluated {
            rescore(p, &limit);
        }
        evaluations += evaluated.len() as u64;
        let mut next = Vec::with_capacity(2 * pop.len());
        for (parent, child) in pop.into_iter().zip(evaluated) {
            offer(co, &mut archive, &child, settings.archive);
            if child.dominates(&parent) {
                next.push(child);
            } else if parent.dominates(&child) {
                next.push(parent);
            } else {
                next.push(parent);
                next.push(child);
            }
        }
        if generation % POLISH_EVERY == 0 {
            evaluations += polish(co, &mut next, &mut archive, (settings.archive, &limit), &mut rng, stop);
        }
        pop = truncate(next, np);
        generation += 1;
    };
    if co.springs == SpringMode::Both && stopped != StopReason::Cancelled {
        let left = || settings.budget.map(|b| b.saturating_sub(clock.elapsed()));
        spring_stage(co, &mut archive, stop, left);
    }
    archive.sort_by(|a, b| a.objectives[0].total_cmp(&b.objectives[0]));
    Outcome {
        diagnosis: archive.is_empty().then(|| diagnose(co, &pop)),
        front: archive,
        evaluations,
        elapsed_s: clock.elapsed().as_secs_f64(),
        generations: generation,
        stopped,
    }
}

/// Share of the budget (time, generations, evaluations) that the first stage of a
/// plain co-design with a [`ParetoSettings::reference`], the search under the
/// reference's figures, may take; it ends at its first generation holding a design at
/// least as good as the reference, and the plain search then starts from its front.
pub const REFERENCE_SHARE: f64 = 1.0 / 3.0;

/// Whether `p` is at least as good as `r` on every figure: J, energy, peak torque, both
/// footprint sides and the worst transmission angle (the search's own figures).
pub fn at_least_as_good(p: &Point, r: &crate::analysis::metrics::Metrics) -> bool {
    let [j, e, t, _] = p.objectives;
    j <= r.objective_j
        && e <= r.energy_j
        && t <= r.peak_torque_nm
        && p.footprint_mm[0] <= r.footprint_mm[0]
        && p.footprint_mm[1] <= r.footprint_mm[1]
        && r.min_transmission_deg.is_none_or(|t| p.min_transmission_deg >= t)
}

/// A plain co-design (no caps) whose front also holds designs at least as good as
/// `reference` on every figure, where the search finds them ([`run_with_clock`] with
/// [`ParetoSettings::reference`]): a first stage searches
/// with the reference's figures as constraints ([`dominate`], no tracking starts) for
/// at most [`REFERENCE_SHARE`] of the budget, ending at its first generation with such
/// a design on its front; the plain search then starts from that front besides its own
/// starts, and the final front keeps every first-stage design that no design of the
/// plain front at least as good as the reference dominates. Plain searches from random
/// starts reach that corner of the front for few seeds: it is small, and the search
/// spreads over the whole front.
fn run_with_reference(
    co: &CoDesign,
    beat: &CoDesign,
    reference: &crate::analysis::metrics::Metrics,
    settings: &ParetoSettings,
    cancel: &AtomicBool,
    clock: &dyn Clock,
    mut on_generation: impl FnMut(&Progress, &[Point]),
) -> Outcome {
    let share = |x: f64| (x * REFERENCE_SHARE).ceil();
    let first_settings = ParetoSettings {
        budget: settings.budget.map(|b| b.mul_f64(REFERENCE_SHARE)),
        generations: settings.generations.map(|g| share(g as f64) as usize),
        evaluations: settings.evaluations.map(|e| share(e as f64) as u64),
        tracking_starts: 0,
        ..settings.clone()
    };
    use std::sync::atomic::Ordering::Relaxed;
    // Stops at a cancel (seen once a generation) or at the first such design.
    let stop = AtomicBool::new(false);
    let first = search(beat, &first_settings, &stop, clock, |p, front| {
        on_generation(p, front);
        if cancel.load(Relaxed) || front.iter().any(|q| at_least_as_good(q, reference)) {
            stop.store(true, Relaxed);
        }
    });
    if cancel.load(Relaxed) {
        return Outcome {
            stopped: StopReason::Cancelled,
            ..first
        };
    }
    let used = |total: Option<usize>, part: usize| total.map(|t| t.saturating_sub(part).max(1));
    let mut rest = ParetoSettings {
        generations: used(settings.generations, first.generations),
        evaluations: settings.evaluations.map(|e| e.saturating_sub(first.evaluations).max(1)),
        ..settings.clone()
    };
    rest.gene_starts.extend(
        first
            .front
            .iter()
            .take(settings.population / 2)
            .map(|p| p.genes.clone()),
    );
    let mut out = search(co, &rest, cancel, clock, |p, front| {
        let whole = Progress {
            generation: p.generation + first.generations,
            evaluations: p.evaluations + first.evaluations,
            ..p.clone()
        };
        on_generation(&whole, front);
    });
    out.evaluations += first.evaluations;
    out.generations += first.generations;
    for p in first.front {
        let covered = out
            .front
            .iter()
            .any(|q| at_least_as_good(q, reference) && q.dominates(&p));
        if !covered && !out.front.iter().any(|q| q.objectives == p.objectives) {
            out.front.push(p);
        }
    }
    out.front.sort_by(|a, b| a.objectives[0].total_cmp(&b.objectives[0]));
    out
}

/// The fraction (0–1) of the box between `ideal` and `reference` that the front
/// dominates, estimated with `samples` points of a fixed quasi-random (Halton) sequence
/// so that it is the same for the same front. Objectives are compared after scaling
/// each to the box.
pub fn hypervolume(front: &[[f64; 4]], ideal: [f64; 4], reference: [f64; 4], samples: usize) -> f64 {
    let halton = |mut i: usize, b: usize| {
        let (mut f, mut r) = (1.0, 0.0);
        while i > 0 {
            f /= b as f64;
            r += f * (i % b) as f64;
            i /= b;
        }
        r
    };
    let pts: Vec<[f64; 4]> = front
        .iter()
        .map(|p| std::array::from_fn(|k| (p[k] - ideal[k]) / (reference[k] - ideal[k])))
        .filter(|q: &[f64; 4]| q.iter().all(|&v| v < 1.0))
        .collect();
    let hit = (1..=samples)
        .filter(|&i| {
            let z = [halton(i, 2), halton(i, 3), halton(i, 5), halton(i, 7)];
            pts.iter().any(|q| (0..4).all(|k| q[k] <= z[k]))
        })
        .count();
    hit as f64 / samples.max(1) as f64
}

/// What a running co-design publishes: its latest progress and the front so far.
#[derive(Debug, Default)]
pub struct Snapshot {
    /// Latest progress.
    pub progress: Option<Progress>,
    /// The front so far.
    pub front: Vec<Point>,
}

/// A co-design on a background thread ([`crate::job::Job`]): progress, the front so
/// far, pause (between generations; paused time is not budget) and cancel.
pub type Job = crate::job::Job<Snapshot, Outcome>;

impl Job {
    /// Starts `co` with `settings`.
    pub fn spawn(co: CoDesign, settings: ParetoSettings) -> Job {
        Job::spawn_with_clock(co, settings, None, Arc::new(WallClock::start()))
    }

    /// As [`Job::spawn`], the budget measured on `clock` (less the time spent paused),
    /// pausing by itself once generation `pause_after` is done.
    pub fn spawn_with_clock(
        co: CoDesign,
        settings: ParetoSettings,
        pause_after: Option<usize>,
        clock: Arc<dyn Clock + Send>,
    ) -> Job {
        Job::launch("co-design", Snapshot::default(), clock, pause_after, move |c| {
            run_with_clock(&co, &settings, c.cancel_flag(), c, |p, front| {
                c.update(|g| {
                    g.progress = Some(p.clone());
                    g.front = front.to_vec();
                });
                c.checkpoint(p.generation);
            })
        })
    }

    /// Latest progress.
    pub fn progress(&self) -> Option<Progress> {
        self.snapshot(|s| s.progress.clone()).flatten()
    }

    /// The front so far.
    pub fn front(&self) -> Vec<Point> {
        self.snapshot(|s| s.front.clone()).unwrap_or_default()
    }
}

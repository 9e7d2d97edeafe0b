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

use crate::analysis::evaluate::{Evaluator, Feasibility, Scratch, UnmatchedOutput};
use crate::gait::Gait;
use crate::geom::Vec2;
use crate::job::{Clock, WallClock};
use crate::linkage::design::Design;
use crate::linkage::model::{Linkage, ParamId, Unit};
use crate::structure::find_assembling_values;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Problem settings beyond the design's own bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct ProblemSettings {
    /// Singularity margin ξ (mm) every dyad must keep over the whole revolution.
    pub xi_mm: f64,
    /// Upper bound for every free length (mm), e.g. 400 for a compact device.
    pub max_link_mm: Option<f64>,
    /// Largest extent (mm) in x or y of all joints (ground pivots included) over the
    /// revolution.
    pub max_extent_mm: Option<f64>,
    /// Footprint limit W × H (mm): the bounding box of every joint over the revolution.
    pub max_footprint_mm: Option<(f64, f64)>,
    /// Smallest transmission quality min(μ, 180° − μ) (deg) every dyad must keep over
    /// the revolution (practice asks 30–40°).
    pub min_transmission_deg: Option<f64>,
    /// Bounds overrides: (parameter, lower, upper) in its unit.
    pub bounds: Vec<(String, f64, f64)>,
    /// Fixed inputs overrides: (parameter, value).
    pub fixed: Vec<(String, f64)>,
    /// The user's thigh length (mm): sets the design's fixed thigh parameter, whatever
    /// it is called in this type; ignored by designs without one.
    pub thigh_mm: Option<f64>,
}

impl Default for ProblemSettings {
    fn default() -> Self {
        Self {
            xi_mm: 5.0,
            max_link_mm: None,
            max_extent_mm: None,
            max_footprint_mm: None,
            min_transmission_deg: None,
            bounds: Vec::new(),
            fixed: Vec::new(),
            thigh_mm: None,
        }
    }
}

/// Why synthesis cannot start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SynthError {
    /// A setting names a parameter the design does not have.
    #[error("no parameter `{0}` in this design")]
    UnknownParameter(String),
    /// Bounds that are not finite or inverted, or a non-positive length.
    #[error("parameter `{name}`: {message}")]
    BadBounds {
        /// The parameter.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// The design's outputs do not match the gait.
    #[error(transparent)]
    Gait(#[from] UnmatchedOutput),
    /// Nothing to optimise.
    #[error("every parameter is fixed")]
    NothingFree,
    /// Settings out of range.
    #[error("settings: {0}")]
    Settings(String),
}

/// A crank-driven four-bar loop: lengths come from the rigid part of the linkage.
#[derive(Clone, Debug)]
struct Loop {
    pivot: usize,
    crank_joint: usize,
    ground_joint: usize,
    /// Dyad step; `crank_first`: its first known joint is on the crank.
    step: usize,
    crank_first: bool,
}

/// How good a candidate is: violation (mm-equivalent, 0 = feasible) and J (rad²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Fitness {
    /// Total constraint violation; 0 when every constraint holds.
    pub violation: f64,
    /// Objective J; infinite when the linkage cannot close at a reference point.
    pub j: f64,
}

impl Fitness {
    /// The worst possible value.
    pub const WORST: Fitness = Fitness {
        violation: f64::INFINITY,
        j: f64::INFINITY,
    };

    /// All constraints hold.
    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Deb's rules: feasible beats infeasible; feasible by J; infeasible by violation.
    pub fn better_than(&self, o: &Fitness) -> bool {
        match (self.feasible(), o.feasible()) {
            (true, true) => self.j < o.j,
            (true, false) => true,
            (false, true) => false,
            (false, false) => self.violation < o.violation,
        }
    }

    fn not_worse_than(&self, o: &Fitness) -> bool {
        !o.better_than(self)
    }
}

/// The optimisation problem for one design and gait.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The topology, with bounds and fixed values as the settings make them.
    pub linkage: Linkage,
    /// A full parameter vector: fixed parameters take their values from it.
    pub base: Vec<f64>,
    /// Indices of the free parameters: the design vector.
    pub free: Vec<ParamId>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    periodic: Vec<bool>,
    evaluator: Evaluator,
    loops: Vec<Loop>,
    settings: ProblemSettings,
    /// Design name and type for results.
    name: String,
    type_name: String,
}

/// Reusable per-thread buffers.
#[derive(Clone, Debug)]
pub struct EvalScratch<'a> {
    /// This problem's linkage with the last candidate's values (updated in place).
    prepared: Option<crate::linkage::kinematics::Prepared<'a>>,
    values: Vec<f64>,
    scratch: Scratch,
    feasibility: Feasibility,
    rigid: Vec<Vec2>,
    /// The whole-revolution constraints' slacks of the last full evaluation.
    slacks: Vec<f64>,
}

impl EvalScratch<'_> {
    /// The whole-revolution figures of the last candidate fully evaluated.
    pub fn feasibility(&self) -> &Feasibility {
        &self.feasibility
    }

    /// The prepared linkage of the last candidate evaluated.
    pub fn prepared(&self) -> Option<&crate::linkage::kinematics::Prepared<'_>> {
        self.prepared.as_ref()
    }
}

/// Violations of one candidate, by constraint, for reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Violations {
    /// Per crank-rocker loop (name, mm).
    pub grashof_mm: Vec<(String, f64)>,
    /// Per dyad (name, ξ − margin where positive, mm).
    pub margin_mm: Vec<(String, f64)>,
    /// Per output (name, rad beyond the limits).
    pub limits_rad: Vec<(String, f64)>,
    /// Extent beyond the limit (mm).
    pub extent_mm: f64,
    /// Footprint beyond the limit, width and height (mm).
    pub footprint_mm: [f64; 2],
    /// Per dyad (name, rad below the transmission limit where positive).
    pub transmission_rad: Vec<(String, f64)>,
}

/// Outputs must stay this far (rad, 0.006°) inside their limits: a synthesised design
/// sits on an active limit, and a clearance keeps it inside at any sampling.
pub const LIMIT_CLEARANCE_RAD: f64 = 1e-4;

/// Violations in radians count this many mm each.
const RAD_TO_MM: f64 = 100.0;

impl Problem {
    /// Sets up synthesis of `design`'s parameters against `gait`.
    pub fn new(design: &Design, gait: &Gait, settings: ProblemSettings) -> Result<Problem, SynthError> {
        if !(settings.xi_mm.is_finite() && settings.xi_mm >= 0.0) {
            return Err(SynthError::Settings(format!(
                "ξ must be ≥ 0 mm, got {}",
                settings.xi_mm
            )));
        }
        settings_check(&settings)?;
        let mut linkage = design.linkage.clone();
        let mut base = design.values.clone();
        // Fixed parameters are held at their values whatever their stored bounds say.
        for (p, v) in linkage.params.iter_mut().zip(&base) {
            if p.fixed {
                p.lower = *v;
                p.upper = *v;
            }
        }
        let find = |lk: &Linkage, n: &str| lk.param_id(n).ok_or_else(|| SynthError::UnknownParameter(n.into()));
        let thigh = settings
            .thigh_mm
            .and_then(|t| linkage.thigh_param().map(|i| (linkage.params[i].name.clone(), t)));
        for (name, v) in settings.fixed.iter().chain(thigh.iter()) {
            let i = find(&linkage, name)?;
            let p = &mut linkage.params[i];
            if !v.is_finite() || (p.unit == Unit::Millimetre && *v <= 0.0) {
                return Err(SynthError::BadBounds {
                    name: name.clone(),
                    message: format!("fixed value {v} is not usable"),
                });
            }
            p.fixed = true;
            p.lower = *v;
            p.upper = *v;
            base[i] = *v;
        }
        if let Some(m) = settings.max_link_mm {
            if !(m.is_finite() && m >= 1.0) {
                return Err(SynthError::Settings(format!(
                    "largest link must be at least 1 mm, got {}",
                    crate::text::num(m)
                )));
            }
            for p in linkage
                .params
                .iter_mut()
                .filter(|p| p.unit == Unit::Millimetre && !p.fixed)
            {
                p.upper = p.upper.min(m);
                p.lower = p.lower.min(p.upper);
            }
        }
        for (name, lo, hi) in &settings.bounds {
            let i = find(&linkage, name)?;
            let p = &mut linkage.params[i];
            if p.fixed {
                return Err(SynthError::BadBounds {
                    name: name.clone(),
                    message: "is fixed (a measured input); set its value instead".into(),
                });
            }
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) || (p.unit == Unit::Millimetre && *lo <= 0.0) {
                return Err(SynthError::BadBounds {
                    name: name.clone(),
                    message: format!("bounds [{lo}, {hi}] are not usable"),
                });
            }
            p.lower = *lo;
            p.upper = *hi;
        }
        let free: Vec<ParamId> = (0..linkage.params.len())
            .filter(|&i| !linkage.params[i].fixed)
            .collect();
        if free.is_empty() {
            return Err(SynthError::NothingFree);
        }
        for &i in &free {
            let p = &linkage.params[i];
            if p.unit == Unit::Millimetre && p.lower <= 0.0 {
                return Err(SynthError::BadBounds {
                    name: p.name.clone(),
                    message: format!("a length's lower bound must be positive, got {}", p.lower),
                });
            }
        }
        let lower: Vec<f64> = free.iter().map(|&i| linkage.params[i].lower).collect();
        let upper: Vec<f64> = free.iter().map(|&i| linkage.params[i].upper).collect();
        let periodic = free
            .iter()
            .map(|&i| {
                let p = &linkage.params[i];
                p.unit == Unit::Radian && p.upper - p.lower >= std::f64::consts::TAU - 1e-9
            })
            .collect();
        let evaluator = Evaluator::new(gait, &linkage)?;
        let loops = crank_loops(&linkage);
        Ok(Problem {
            base,
            free,
            lower,
            upper,
            periodic,
            evaluator,
            loops,
            settings,
            name: design.name.clone(),
            type_name: design.type_name.clone(),
            linkage,
        })
    }

    /// Number of free parameters.
    pub fn dimension(&self) -> usize {
        self.free.len()
    }

    /// Bounds of the design vector.
    pub fn bounds(&self) -> (&[f64], &[f64]) {
        (&self.lower, &self.upper)
    }

    /// The settings.
    pub fn settings(&self) -> &ProblemSettings {
        &self.settings
    }

    /// The evaluator (gait, weights).
    pub fn evaluator(&self) -> &Evaluator {
        &self.evaluator
    }

    /// Buffers for [`Problem::evaluate`].
    pub fn scratch(&self) -> EvalScratch<'_> {
        EvalScratch {
            prepared: None,
            values: self.base.clone(),
            scratch: Scratch::new(&self.linkage),
            feasibility: Feasibility::default(),
            rigid: vec![Vec2::ZERO; self.linkage.joints.len()],
            slacks: Vec::new(),
        }
    }

    /// The full parameter vector for design vector `x`.
    pub fn values(&self, x: &[f64]) -> Vec<f64> {
        let mut v = self.base.clone();
        for (&i, &xi) in self.free.iter().zip(x) {
            v[i] = xi;
        }
        v
    }

    /// The design vector of a full parameter vector.
    pub fn genes(&self, values: &[f64]) -> Vec<f64> {
        self.free.iter().map(|&i| values[i]).collect()
    }

    /// Fitness of design vector `x`. With a `threshold`, the whole-revolution check is
    /// skipped when the cheap part already shows `x` cannot beat it; the returned
    /// fitness is then a lower bound and the flag is false.
    pub fn evaluate<'s>(&'s self, x: &[f64], threshold: Option<&Fitness>, s: &mut EvalScratch<'s>) -> (Fitness, bool) {
        for (&i, &xi) in self.free.iter().zip(x) {
            s.values[i] = xi;
        }
        // Reuse the prepared linkage's memory from the last candidate.
        let ok = match &mut s.prepared {
            Some(p) if std::ptr::eq(p.linkage(), &self.linkage) => p.update(&s.values).is_ok(),
            slot => match self.linkage.prepare(&s.values) {
                Ok(p) => {
                    *slot = Some(p);
                    true
                }
                Err(_) => false,
            },
        };
        let Some(p) = s.prepared.as_ref().filter(|_| ok) else {
            return (Fitness::WORST, true);
        };
        p.rigid_positions_into(p.crank_angle(0.0), &mut s.rigid);
        let grashof: f64 = self.loops.iter().map(|l| loop_violation(p, l, &s.rigid)).sum();
        let j = self.evaluator.objective(p, &mut s.scratch).unwrap_or(f64::INFINITY);
        let cheap = Fitness { violation: grashof, j };
        if let Some(t) = threshold {
            let hopeless = if t.feasible() {
                grashof > 0.0 || j >= t.j
            } else {
                grashof >= t.violation
            };
            if hopeless {
                return (cheap, false);
            }
        }
        self.evaluator.feasibility(p, &mut s.scratch, &mut s.feasibility);
        s.slacks.clear();
        self.sweep_slacks(&s.feasibility, &mut s.slacks);
        let mut v = grashof + s.slacks.iter().map(|&g| (-g).max(0.0)).sum::<f64>();
        // A closing failure at a reference point always shows as a negative margin;
        // keep such a candidate infeasible even at ξ = 0.
        if !j.is_finite() && v == 0.0 {
            v = f64::MIN_POSITIVE;
        }
        (Fitness { violation: v, j }, true)
    }

    /// The whole-revolution constraints as signed slacks (≥ 0 when met; mm, radians
    /// counted as [`RAD_TO_MM`] mm each) appended to `out`: every dyad's margin over ξ, every
    /// output's distance inside its limits less the clearance, then the extent,
    /// footprint and transmission limits that are set. A candidate's violation is the
    /// Grashof part plus the sum of the negative ones.
    fn sweep_slacks(&self, f: &Feasibility, out: &mut Vec<f64>) {
        let set = &self.settings;
        out.extend(f.dyad_margins_mm.iter().map(|m| m - set.xi_mm));
        out.extend(
            f.limit_slack_rad
                .iter()
                .map(|sl| RAD_TO_MM * (sl - LIMIT_CLEARANCE_RAD)),
        );
        if let Some(e) = set.max_extent_mm {
            out.push(e - f.extent_mm);
        }
        if let Some((w, h)) = set.max_footprint_mm {
            out.extend([w - f.footprint_mm[0], h - f.footprint_mm[1]]);
        }
        if let Some(mu) = set.min_transmission_deg {
            let mu = mu.to_radians();
            out.extend(f.transmission_rad.iter().map(|t| RAD_TO_MM * (t - mu)));
        }
    }

    /// Fitness of a whole design's values under this problem, or `None` when they are
    /// not this problem's (another type, or other fixed values such as the thigh).
    pub fn fitness_of(&self, values: &[f64]) -> Option<Fitness> {
        if values.len() != self.linkage.params.len() {
            return None;
        }
        let x = self.genes(values);
        let same = self
            .values(&x)
            .iter()
            .zip(values)
            .all(|(a, b)| (a - b).abs() <= 1e-9 * (1.0 + b.abs()));
        if !same {
            return None;
        }
        let mut s = self.scratch();
        Some(self.evaluate(&x, None, &mut s).0)
    }

    /// The violation of each constraint for a full parameter vector.
    pub fn violations(&self, values: &[f64]) -> Violations {
        let mut s = self.scratch();
        s.values.copy_from_slice(values);
        let Ok(p) = self.linkage.prepare(values) else {
            return Violations {
                grashof_mm: Vec::new(),
                margin_mm: Vec::new(),
                limits_rad: Vec::new(),
                extent_mm: 0.0,
                footprint_mm: [0.0; 2],
                transmission_rad: Vec::new(),
            };
        };
        p.rigid_positions_into(p.crank_angle(0.0), &mut s.rigid);
        self.evaluator.feasibility(&p, &mut s.scratch, &mut s.feasibility);
        let lk = &self.linkage;
        // Transmission angles are a dyad's: one per dyad, in solve order.
        let names: Vec<String> = lk
            .dyad_steps()
            .filter(|(_, st)| st.as_dyad().is_some())
            .map(|(i, _)| lk.dyad_name(i))
            .collect();
        let f = &s.feasibility;
        let (w, h) = self.settings.max_footprint_mm.unwrap_or((f64::INFINITY, f64::INFINITY));
        let mu = self.settings.min_transmission_deg.map_or(0.0, f64::to_radians);
        Violations {
            footprint_mm: [(f.footprint_mm[0] - w).max(0.0), (f.footprint_mm[1] - h).max(0.0)],
            transmission_rad: names
                .iter()
                .zip(&f.transmission_rad)
                .map(|(n, &t)| (n.clone(), (mu - t).max(0.0)))
                .collect(),
            grashof_mm: self
                .loops
                .iter()
                .map(|l| (loop_name(lk, l), loop_violation(&p, l, &s.rigid)))
                .collect(),
            margin_mm: names
                .into_iter()
                .zip(&s.feasibility.dyad_margins_mm)
                .map(|(n, &m)| (n, (self.settings.xi_mm - m).max(0.0)))
                .collect(),
            limits_rad: lk
                .outputs
                .iter()
                .zip(&s.feasibility.limit_slack_rad)
                .map(|(o, &sl)| (o.name.clone(), (LIMIT_CLEARANCE_RAD - sl).max(0.0)))
                .collect(),
            extent_mm: self
                .settings
                .max_extent_mm
                .map_or(0.0, |e| (s.feasibility.extent_mm - e).max(0.0)),
        }
    }

    /// A design with the given full parameter vector.
    pub fn design(&self, values: &[f64], name: &str) -> Design {
        // Invariant: candidates stay inside the bounds (`repair`), whose length bounds
        // `Problem::new` checked to be positive, so the values fit the linkage.
        Design {
            name: name.into(),
            type_name: self.type_name.clone(),
            description: format!("Synthesised from {} by exolink.", self.name),
            linkage: self.linkage.clone(),
            values: values.to_vec(),
        }
    }

    /// Puts `x[k]` back inside its bounds: periodic angles wrap, others move halfway
    /// back from the parent value `from` (keeps the search's direction).
    pub(crate) fn repair(&self, x: &mut [f64], from: &[f64]) {
        for k in 0..x.len() {
            let (lo, hi) = (self.lower[k], self.upper[k]);
            if self.periodic[k] {
                let w = hi - lo;
                x[k] = lo + (x[k] - lo).rem_euclid(w);
            } else if x[k] < lo {
                x[k] = 0.5 * (lo + from[k].clamp(lo, hi));
            } else if x[k] > hi {
                x[k] = 0.5 * (hi + from[k].clamp(lo, hi));
            }
            if !x[k].is_finite() {
                x[k] = 0.5 * (lo + hi);
            }
        }
    }
}

/// The engineering limits are finite and in range (a NaN limit would switch its
/// constraint off without a word).
fn settings_check(s: &ProblemSettings) -> Result<(), SynthError> {
    let bad = |m: String| Err(SynthError::Settings(m));
    if let Some(e) = s.max_extent_mm
        && !(e.is_finite() && e > 0.0)
    {
        return bad(format!("largest extent must be a positive length, got {e}"));
    }
    if let Some((w, h)) = s.max_footprint_mm
        && !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0)
    {
        return bad(format!("footprint must be positive W × H mm, got {w} × {h}"));
    }
    if let Some(mu) = s.min_transmission_deg
        && !(mu.is_finite() && (0.0..90.0).contains(&mu))
    {
        return bad(format!("transmission limit must be 0–90°, got {mu}"));
    }
    Ok(())
}

fn crank_loops(lk: &Linkage) -> Vec<Loop> {
    let (crank_link, pivot, ..) = lk.crank();
    let on_crank = |j: usize| j != pivot && lk.links[crank_link].joints.contains(&j);
    let ground = |j: usize| lk.ground_joints.contains(&j);
    lk.dyad_steps()
        .filter_map(|(st, s)| s.as_dyad().map(|d| (st, d)))
        .filter_map(|(st, &crate::linkage::groups::Dyad { first, second, .. })| match () {
            () if on_crank(first) && ground(second) => Some(Loop {
                pivot,
                crank_joint: first,
                ground_joint: second,
                step: st,
                crank_first: true,
            }),
            () if on_crank(second) && ground(first) => Some(Loop {
                pivot,
                crank_joint: second,
                ground_joint: first,
                step: st,
                crank_first: false,
            }),
            _ => None,
        })
        .collect()
}

fn loop_name(lk: &Linkage, l: &Loop) -> String {
    let mid = lk.steps[l.step].placed()[0];
    format!(
        "{}–{}–{}–{}",
        lk.joints[l.pivot], lk.joints[l.crank_joint], lk.joints[mid], lk.joints[l.ground_joint]
    )
}

/// Crank-rocker violation (mm) of a loop: crank shortest, coupler longest, Grashof.
fn loop_violation(p: &crate::linkage::kinematics::Prepared<'_>, l: &Loop, rigid: &[Vec2]) -> f64 {
    loop_slacks(p, l, rigid).iter().map(|s| (-s).max(0.0)).sum()
}

/// Signed slacks (mm, ≥ 0 when met) of a loop's conditions: crank shortest, coupler
/// longest, Grashof (s + l ≤ p + q).
fn loop_slacks(p: &crate::linkage::kinematics::Prepared<'_>, l: &Loop, rigid: &[Vec2]) -> [f64; 3] {
    let Some((a, b)) = p.dyad_lengths(l.step) else {
        return [0.0; 3];
    };
    let (coupler, output) = if l.crank_first { (a, b) } else { (b, a) };
    let ground = (rigid[l.ground_joint] - rigid[l.pivot]).norm();
    let input = (rigid[l.crank_joint] - rigid[l.pivot]).norm();
    let ls = [ground, input, coupler, output];
    let s = ls.iter().copied().fold(f64::INFINITY, f64::min);
    let big = ls.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    [
        ground.min(coupler).min(output) - input,
        coupler - ground.max(output),
        ls.iter().sum::<f64>() - 2.0 * (s + big),
    ]
}

pub use crate::rng::Rng;

mod local;
pub mod pareto;
pub mod procedure;
pub(crate) use local::{constrained_gauss_newton, nelder_mead};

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
const STAGNATION_GAIN: f64 = 0.01;

/// Local optima kept as niches (the best distinct ones); some restarts draw a
/// population around one ([`NICHE_EVERY`]). One niche (only the best) misses deep
/// basins that lie next to a run that ended worse.
const NICHES: usize = 5;

/// Spread (standard deviation, fraction of each bound's range) of a population drawn
/// around a niche; it doubles with each run around it that found nothing better.
const NICHE_SPREAD: f64 = 0.02;

/// Every this many restarts, one starts around a niche; the others draw afresh. With
/// the constrained polish a run already ends at its basin's floor, so runs around a
/// niche mostly refine it, and fresh draws find the other basins (measured at 10 s,
/// seeds 1–10, links ≤ 400 mm: median J 0.00463 against 0.00682 with every other
/// restart around a niche; links ≤ 600 mm: median 0.00388 against 0.00386).
const NICHE_EVERY: usize = 4;

/// Runs around a niche without a gain before it is retired, freeing its place for a
/// new basin (measured at 30 s, seeds 1–10: worst J 0.00575 against 0.00610 without).
const NICHE_TRIES: u32 = 3;

/// Every other fresh draw at a restart takes the best `np` of this many times `np`
/// candidates: those runs start nearer the good basins (measured: median J at 10 s
/// 0.0057 against 0.0065 without) and find D112's long-link optimum (J 0.0038 at links
/// ≤ 600 mm) fastest. The others are plain draws of `np`: under a tight constraint (a
/// transmission-angle limit) only a few draws are feasible, the selection keeps just
/// those and the run converges on them (transmission ≥ 30°, seed 1: fresh runs ended at
/// a median J of 0.12, against 0.011 from plain draws); plain draws also find the
/// small-four-bar basin (J 0.0046, the optimum at links ≤ 400 mm) more often. The first population is not oversampled, which
/// would double the time to a first usable design.
const OVERSAMPLE: usize = 4;

/// Candidates evaluated between two looks at the clock and the cancel flag while the
/// first population is evaluated (a large population must not outlast the budget).
const CHUNK: usize = 256;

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
    /// The target J was reached.
    Target,
    /// Cancelled.
    Cancelled,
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
struct Member {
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

/// As [`run`], with the budget measured on `clock`.
pub fn run_with_clock(
    problem: &Problem,
    settings: &Settings,
    cancel: &AtomicBool,
    clock: &dyn Clock,
    mut on_generation: impl FnMut(&Progress, &Candidate),
) -> Outcome {
    let mut rng = Rng::new(settings.seed);
    // Invariant: a population under 8 cannot run JADE; `Settings::check` refuses it.
    let np = settings.population.clamp(POPULATION.0, POPULATION.1);
    let out_of_time = || cancel.load(Ordering::Relaxed) || settings.budget.is_some_and(|b| clock.elapsed() >= b);
    let mut evaluations: u64 = 0;
    let mut history = Vec::new();

    let hints = hint_genes(problem, &settings.hints);
    let xs = draw(problem, np, &hints, &mut rng);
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
        if let Some(reason) = stop_reason(settings, best, generation, cancel, clock) {
            stopped = reason;
            break;
        }
        evaluations += match settings.method {
            Method::DifferentialEvolution => jade.generation(problem, &mut pop, &mut rng),
            Method::Genetic => ga_generation(problem, &mut pop, &mut rng),
        };
        generation += 1;
        let due = settings.local_search_every > 0 && generation % settings.local_search_every == 0;
        if due && !cancel.load(Ordering::Relaxed) {
            evaluations += polish_best(problem, &mut pop, cancel);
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
        let (x, f, n) = constrained_gauss_newton(problem, &best.x, best.f, settings.polish_evaluations, cancel);
        evaluations += n;
        if f.better_than(&best.f) {
            best = Member { x, f };
        }
        let (x, f, n) = nelder_mead(problem, &best.x, best.f, settings.polish_evaluations, cancel);
        evaluations += n;
        if f.better_than(&best.f) {
            best = Member { x, f };
        }
        history.push(Some(best.f.j));
    }
    let values = problem.values(&best.x);
    let diagnosis = (!best.f.feasible()).then(|| diagnose(problem, &values));
    Outcome {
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

/// Why the run stops now, if it does.
fn stop_reason(
    settings: &Settings,
    best: &Member,
    generation: usize,
    cancel: &AtomicBool,
    clock: &dyn Clock,
) -> Option<StopReason> {
    if cancel.load(Ordering::Relaxed) {
        Some(StopReason::Cancelled)
    } else if settings.target_j.is_some_and(|t| best.f.feasible() && best.f.j <= t) {
        Some(StopReason::Target)
    } else if settings.generations.is_some_and(|g| generation >= g) {
        Some(StopReason::Generations)
    } else if settings.budget.is_some_and(|b| clock.elapsed() >= b) {
        Some(StopReason::Budget)
    } else {
        None
    }
}

/// Memetic step: constrained Gauss–Newton on the population's best feasible member,
/// put back when it gains; returns the evaluations made.
fn polish_best(problem: &Problem, pop: &mut [Member], cancel: &AtomicBool) -> u64 {
    let bi = best_index(pop);
    if !pop[bi].f.feasible() {
        return 0;
    }
    let (x, f, n) = constrained_gauss_newton(problem, &pop[bi].x, pop[bi].f, 400, cancel);
    if f.better_than(&pop[bi].f) {
        pop[bi] = Member { x, f };
    }
    n
}

/// The hints as (gene index, value clamped to its bounds); unknown or fixed names are
/// skipped.
fn hint_genes(problem: &Problem, hints: &[(String, f64)]) -> Vec<(usize, f64)> {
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
fn draw(problem: &Problem, n: usize, hints: &[(usize, f64)], rng: &mut Rng) -> Vec<Vec<f64>> {
    let mut xs = initial_population(problem, n, rng);
    for x in xs.iter_mut().step_by(4) {
        for &(k, v) in hints {
            x[k] = v;
        }
    }
    xs
}

/// The members for `xs`, evaluated, and the evaluations made.
fn evaluated(problem: &Problem, xs: Vec<Vec<f64>>) -> (Vec<Member>, u64) {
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
fn fresh_restart(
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
fn keep_best(pop: &mut Vec<Member>, np: usize) {
    if pop.len() > np {
        pop.sort_by(|a, b| rank(&a.f, &b.f));
        pop.truncate(np);
    }
}

/// The best distinct local optima found by the runs so far, each a niche that later
/// runs search around.
struct Niches {
    /// Each local optimum with the number of runs around it since it last improved.
    members: Vec<(Member, u32)>,
    cap: usize,
    /// The best ever offered: a retired niche is not lost.
    best: Option<Member>,
}

impl Niches {
    fn new(cap: usize) -> Self {
        Self {
            members: Vec::new(),
            cap: cap.max(1),
            best: None,
        }
    }

    /// The better of the best ever and `m`.
    fn best_with<'a>(&'a self, m: &'a Member) -> &'a Member {
        match &self.best {
            Some(b) if b.f.better_than(&m.f) => b,
            _ => m,
        }
    }

    /// The niche for the k-th run around one (cycling over their ranks) and the spread
    /// to draw with (doubled per failure); None while there is none.
    fn pick(&mut self, k: usize) -> Option<(usize, f64)> {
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
    fn offer(&mut self, m: Member, origin: Option<usize>, problem: &Problem) {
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
fn gained(now: Fitness, then: Fitness) -> bool {
    let g = 1.0 - STAGNATION_GAIN;
    match (now.feasible(), then.feasible()) {
        (true, true) => now.j <= then.j * g,
        (true, false) => true,
        (false, true) => false,
        (false, false) => now.violation <= then.violation * g,
    }
}

/// Deb's rules as an ordering (better first).
fn rank(a: &Fitness, b: &Fitness) -> std::cmp::Ordering {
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
fn around(problem: &Problem, x: &[f64], np: usize, sig: f64, rng: &mut Rng) -> Vec<Vec<f64>> {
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
    let v = problem.violations(values);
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
                    "dyad {n}'s transmission angle falls to {:.1}° (limit {limit}°)",
                    limit - x.to_degrees()
                ),
            ));
        }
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

fn best_index(pop: &[Member]) -> usize {
    let mut b = 0;
    for (i, m) in pop.iter().enumerate().skip(1) {
        if m.f.better_than(&pop[b].f) {
            b = i;
        }
    }
    b
}

fn best_member(pop: &[Member]) -> &Member {
    &pop[best_index(pop)]
}

fn progress_of(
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
                .map(|(k, o)| {
                    let gj = g.joint_index(&o.name).unwrap_or(0);
                    let e = rows
                        .iter()
                        .zip(&g.joints[gj].values_rad)
                        .map(|(r, &h)| crate::geom::wrap_pi(h - r[k]).abs())
                        .fold(0.0, f64::max);
                    (o.name.clone(), e)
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
fn evaluate_all(problem: &Problem, xs: &[Vec<f64>], thresholds: Option<&[Fitness]>) -> Vec<(Fitness, bool)> {
    xs.par_iter()
        .enumerate()
        .map_init(
            || problem.scratch(),
            |s, (i, x)| problem.evaluate(x, thresholds.map(|t| &t[i]), s),
        )
        .collect()
}

/// JADE state: adaptive means of F and CR, and the archive of replaced parents.
struct Jade {
    mu_f: f64,
    mu_cr: f64,
    archive: Vec<Vec<f64>>,
}

impl Jade {
    fn new() -> Self {
        Self {
            mu_f: 0.5,
            mu_cr: 0.5,
            archive: Vec::new(),
        }
    }

    /// One generation of current-to-pbest/1/bin; returns evaluations made.
    fn generation(&mut self, problem: &Problem, pop: &mut [Member], rng: &mut Rng) -> u64 {
        let np = pop.len();
        let d = problem.dimension();
        // Rank for p-best: the top 10 % (at least two).
        let mut order: Vec<usize> = (0..np).collect();
        order.sort_by(|&a, &b| rank(&pop[a].f, &pop[b].f).then(a.cmp(&b)));
        let top = (np / 10).max(2);
        let mut trials = Vec::with_capacity(np);
        let mut params = Vec::with_capacity(np);
        for i in 0..np {
            let cr = (self.mu_cr + 0.1 * rng.normal()).clamp(0.0, 1.0);
            let mut f = self.mu_f + 0.1 * rng.cauchy();
            while f <= 0.0 {
                f = self.mu_f + 0.1 * rng.cauchy();
            }
            let f = f.min(1.0);
            let pb = order[rng.below(top)];
            let r1 = loop {
                let r = rng.below(np);
                if r != i {
                    break r;
                }
            };
            let pool = np + self.archive.len();
            let r2 = loop {
                let r = rng.below(pool);
                if r != i && r != r1 {
                    break r;
                }
            };
            let x2 = if r2 < np { &pop[r2].x } else { &self.archive[r2 - np] };
            let xi = &pop[i].x;
            let jrand = rng.below(d);
            let mut u = xi.clone();
            for k in 0..d {
                if k == jrand || rng.uniform() < cr {
                    u[k] = xi[k] + f * (pop[pb].x[k] - xi[k]) + f * (pop[r1].x[k] - x2[k]);
                }
            }
            problem.repair(&mut u, xi);
            trials.push(u);
            params.push((f, cr));
        }
        let thresholds: Vec<Fitness> = pop.iter().map(|m| m.f).collect();
        let fits = evaluate_all(problem, &trials, Some(&thresholds));
        let (mut sf, mut scr) = (Vec::new(), Vec::new());
        for (i, ((u, (fit, full)), (f, cr))) in trials.into_iter().zip(fits).zip(params).enumerate() {
            // A lower-bound score (the whole-revolution check skipped) never replaces.
            if full && fit.not_worse_than(&pop[i].f) {
                if fit.better_than(&pop[i].f) {
                    sf.push(f);
                    scr.push(cr);
                    self.archive.push(std::mem::take(&mut pop[i].x));
                }
                pop[i] = Member { x: u, f: fit };
            }
        }
        while self.archive.len() > np {
            let k = rng.below(self.archive.len());
            self.archive.swap_remove(k);
        }
        if !sf.is_empty() {
            let c = 0.1;
            self.mu_cr = (1.0 - c) * self.mu_cr + c * scr.iter().sum::<f64>() / scr.len() as f64;
            let lehmer = sf.iter().map(|f| f * f).sum::<f64>() / sf.iter().sum::<f64>();
            self.mu_f = (1.0 - c) * self.mu_f + c * lehmer;
        }
        np as u64
    }
}

/// One generation of the real-coded GA: binary tournaments (Deb's rules), SBX
/// crossover, polynomial mutation, then the best of parents and children survive.
fn ga_generation(problem: &Problem, pop: &mut Vec<Member>, rng: &mut Rng) -> u64 {
    let np = pop.len();
    let d = problem.dimension();
    let (eta_c, eta_m, p_c) = (15.0, 20.0, 0.9);
    let p_m = 1.0 / d as f64;
    let pick = |rng: &mut Rng, pop: &[Member]| {
        let (a, b) = (rng.below(pop.len()), rng.below(pop.len()));
        if pop[a].f.better_than(&pop[b].f) { a } else { b }
    };
    let mut children: Vec<Vec<f64>> = Vec::with_capacity(np);
    while children.len() < np {
        let (pa, pb) = (pick(rng, pop), pick(rng, pop));
        let (mut c1, mut c2) = (pop[pa].x.clone(), pop[pb].x.clone());
        if rng.uniform() < p_c {
            for k in 0..d {
                if rng.uniform() < 0.5 {
                    continue;
                }
                let u = rng.uniform();
                let beta = if u <= 0.5 {
                    (2.0 * u).powf(1.0 / (eta_c + 1.0))
                } else {
                    (1.0 / (2.0 * (1.0 - u))).powf(1.0 / (eta_c + 1.0))
                };
                let (x1, x2) = (c1[k], c2[k]);
                c1[k] = 0.5 * ((1.0 + beta) * x1 + (1.0 - beta) * x2);
                c2[k] = 0.5 * ((1.0 - beta) * x1 + (1.0 + beta) * x2);
            }
        }
        for c in [&mut c1, &mut c2] {
            for k in 0..d {
                if rng.uniform() < p_m {
                    let u = rng.uniform();
                    let delta = if u < 0.5 {
                        (2.0 * u).powf(1.0 / (eta_m + 1.0)) - 1.0
                    } else {
                        1.0 - (2.0 * (1.0 - u)).powf(1.0 / (eta_m + 1.0))
                    };
                    c[k] += delta * (problem.upper[k] - problem.lower[k]);
                }
            }
        }
        problem.repair(&mut c1, &pop[pa].x);
        problem.repair(&mut c2, &pop[pb].x);
        children.push(c1);
        if children.len() < np {
            children.push(c2);
        }
    }
    // A child must beat the population's worst member to survive.
    let worst = pop
        .iter()
        .map(|m| m.f)
        .fold(None::<Fitness>, |w, f| match w {
            Some(w) if w.better_than(&f) => Some(f),
            Some(w) => Some(w),
            None => Some(f),
        })
        .unwrap_or(Fitness::WORST);
    let thresholds = vec![worst; children.len()];
    let fits = evaluate_all(problem, &children, Some(&thresholds));
    let mut all: Vec<Member> = std::mem::take(pop);
    for (x, (f, full)) in children.into_iter().zip(fits) {
        if full {
            all.push(Member { x, f });
        }
    }
    // Stable sort by Deb's rules keeps the result independent of thread timing.
    all.sort_by(|a, b| {
        if a.f.better_than(&b.f) {
            std::cmp::Ordering::Less
        } else if b.f.better_than(&a.f) {
            std::cmp::Ordering::Greater
        } else {
            std::cmp::Ordering::Equal
        }
    });
    all.truncate(np);
    *pop = all;
    np as u64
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

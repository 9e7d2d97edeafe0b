//! The dimensional-synthesis problem: a design's free parameters as genes within their
//! bounds, the objective J and the constraints (closure, limits, transmission, lengths)
//! as one fitness, and what is still violated, by name.

use super::cases::{Adjustable, SetObjective};
use crate::analysis::evaluate::{Evaluator, Feasibility, Scratch, UnmatchedOutput};
use crate::gait::Gait;
use crate::geom::Vec2;
use crate::linkage::design::Design;
use crate::linkage::model::{Linkage, ParamId, Unit};
use serde::Serialize;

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
    /// Smallest transmission angle (deg) every Assur group must keep over the revolution
    /// (on a dyad min(μ, 180° − μ); see [`crate::linkage::groups::Group::transmission`]) (practice asks 30–40°).
    pub min_transmission_deg: Option<f64>,
    /// Smallest distance between two hole centres on one part (mm), e.g. the
    /// hardware's bore plus two webs ([`crate::dynamics::Hardware::min_hole_distance_mm`]).
    pub min_hole_distance_mm: Option<f64>,
    /// Bounds overrides: (parameter, lower, upper) in its unit.
    pub bounds: Vec<(String, f64, f64)>,
    /// Fixed inputs overrides: (parameter, value).
    pub fixed: Vec<(String, f64)>,
    /// The user's thigh length (mm): sets the design's fixed thigh parameter, whatever
    /// it is called in this type; ignored by designs without one.
    pub thigh_mm: Option<f64>,
    /// Parameters the built machine can change between gaits of a set (a slot or a
    /// row of holes): each takes its own value per gait, within its range.
    pub adjustable: Vec<Adjustable>,
    /// How a gait set's J values make the objective.
    pub set_objective: SetObjective,
}

impl Default for ProblemSettings {
    fn default() -> Self {
        Self {
            xi_mm: 5.0,
            max_link_mm: None,
            max_extent_mm: None,
            max_footprint_mm: None,
            min_transmission_deg: None,
            min_hole_distance_mm: None,
            bounds: Vec::new(),
            fixed: Vec::new(),
            thigh_mm: None,
            adjustable: Vec::new(),
            set_objective: SetObjective::default(),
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
pub(super) struct Loop {
    pub(super) pivot: usize,
    pub(super) crank_joint: usize,
    pub(super) ground_joint: usize,
    /// Dyad step; `crank_first`: its first known joint is on the crank.
    pub(super) step: usize,
    pub(super) crank_first: bool,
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

    pub(super) fn not_worse_than(&self, o: &Fitness) -> bool {
        !o.better_than(self)
    }

    /// Whether a candidate whose cheap part (Grashof violation, J) is `self` cannot
    /// beat `threshold`: the whole-revolution constraints only add violation.
    pub(super) fn cannot_beat(&self, threshold: Option<&Fitness>) -> bool {
        threshold.is_some_and(|t| {
            if t.feasible() {
                self.violation > 0.0 || self.j >= t.j
            } else {
                self.violation >= t.violation
            }
        })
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
    pub(super) lower: Vec<f64>,
    pub(super) upper: Vec<f64>,
    pub(super) periodic: Vec<bool>,
    pub(super) evaluator: Evaluator,
    pub(super) loops: Vec<Loop>,
    pub(super) settings: ProblemSettings,
    /// The gaits of a set beyond one, with the parameters set per gait (`None`: one
    /// gait, [`Problem::evaluator`]'s).
    pub(super) cases: Option<super::cases::Cases>,
    /// Design name and type for results.
    pub(super) name: String,
    pub(super) type_name: String,
}

/// Reusable per-thread buffers.
#[derive(Clone, Debug)]
pub struct EvalScratch<'a> {
    /// This problem's linkage with the last candidate's values (updated in place).
    pub(super) prepared: Option<crate::linkage::kinematics::Prepared<'a>>,
    pub(super) values: Vec<f64>,
    pub(super) scratch: Scratch,
    pub(super) feasibility: Feasibility,
    pub(super) rigid: Vec<Vec2>,
    /// The whole-revolution constraints' slacks of the last full evaluation.
    pub(super) slacks: Vec<f64>,
    /// A gait set's J per gait of the last evaluation.
    pub(super) case_j: Vec<f64>,
    /// A gait set's figures folded over its gaits during an evaluation.
    pub(super) set_worst: Feasibility,
    /// A gait set's weight per gait in a local polish's residuals.
    pub(super) case_lambda: Vec<f64>,
}

impl EvalScratch<'_> {
    /// The whole-revolution figures of the last candidate fully evaluated; over a gait
    /// set, each figure's worst over the gaits at their own settings.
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
    /// Per closing group (name, rad below the transmission limit where positive).
    pub transmission_rad: Vec<(String, f64)>,
    /// How far the closest two hole centres on one part fall short of the hole limit
    /// (mm).
    pub hole_distance_mm: f64,
}

/// Outputs must stay this far (rad, 0.006°) inside their limits: a synthesised design
/// sits on an active limit, and a clearance keeps it inside at any sampling.
pub const LIMIT_CLEARANCE_RAD: f64 = 1e-4;

/// Violations in radians count this many mm each.
pub(super) const RAD_TO_MM: f64 = 100.0;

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
        for a in &settings.adjustable {
            let i = find(&linkage, &a.name)?;
            a.check(&linkage.params[i])?;
            let p = &mut linkage.params[i];
            p.lower = a.lower;
            p.upper = a.upper;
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
            cases: None,
            name: design.name.clone(),
            type_name: design.type_name.clone(),
            linkage,
        })
    }

    /// The same design and gait under other `settings`.
    pub fn with_settings(&self, settings: ProblemSettings) -> Result<Problem, SynthError> {
        Problem::new(&self.design(&self.base, &self.name), self.evaluator.gait(), settings)
    }

    /// Number of genes: the free parameters, then for each gait of a set after the
    /// first its own values of the per-gait parameters.
    pub fn dimension(&self) -> usize {
        self.lower.len()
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
            case_j: Vec::new(),
            case_lambda: Vec::new(),
            set_worst: Feasibility::default(),
        }
    }

    /// The full parameter vector for design vector `x` (of a set's first gait).
    pub fn values(&self, x: &[f64]) -> Vec<f64> {
        match &self.cases {
            Some(c) => self.case_values(c, x, 0),
            None => {
                let mut v = self.base.clone();
                for (&i, &xi) in self.free.iter().zip(x) {
                    v[i] = xi;
                }
                v
            }
        }
    }

    /// The design vector of a full parameter vector (every gait of a set given its
    /// per-gait values).
    pub fn genes(&self, values: &[f64]) -> Vec<f64> {
        let mut x: Vec<f64> = self.free.iter().map(|&i| values[i]).collect();
        if let Some(c) = &self.cases {
            for _ in 1..c.list.len() {
                x.extend(c.per_gait.iter().map(|g| values[g.id]));
            }
        }
        x
    }

    /// Fitness of design vector `x`. With a `threshold`, the whole-revolution check is
    /// skipped when the cheap part already shows `x` cannot beat it; the returned
    /// fitness is then a lower bound and the flag is false.
    pub fn evaluate<'s>(&'s self, x: &[f64], threshold: Option<&Fitness>, s: &mut EvalScratch<'s>) -> (Fitness, bool) {
        if let Some(cases) = &self.cases {
            return self.evaluate_set(cases, x, threshold, s);
        }
        for (&i, &xi) in self.free.iter().zip(x) {
            s.values[i] = xi;
        }
        let ok = self.prepare_values(s);
        let Some(p) = s.prepared.as_ref().filter(|_| ok) else {
            return (Fitness::WORST, true);
        };
        p.rigid_positions_into(p.crank_angle(0.0), &mut s.rigid);
        let grashof: f64 = self.loops.iter().map(|l| loop_violation(p, l, &s.rigid)).sum();
        let j = self.evaluator.objective(p, &mut s.scratch).unwrap_or(f64::INFINITY);
        let cheap = Fitness { violation: grashof, j };
        if cheap.cannot_beat(threshold) {
            return (cheap, false);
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

    /// Prepares the linkage at `s.values`, reusing the last candidate's memory; false
    /// where it cannot be prepared.
    pub(super) fn prepare_values<'s>(&'s self, s: &mut EvalScratch<'s>) -> bool {
        match &mut s.prepared {
            Some(p) if std::ptr::eq(p.linkage(), &self.linkage) => p.update(&s.values).is_ok(),
            slot => match self.linkage.prepare(&s.values) {
                Ok(p) => {
                    *slot = Some(p);
                    true
                }
                Err(_) => false,
            },
        }
    }

    /// The whole-revolution constraints as signed slacks (≥ 0 when met; mm, radians
    /// counted as [`RAD_TO_MM`] mm each) appended to `out`: every dyad's margin over ξ, every
    /// output's distance inside its limits less the clearance, then the extent,
    /// footprint and transmission limits that are set. A candidate's violation is the
    /// Grashof part plus the sum of the negative ones.
    pub(super) fn sweep_slacks(&self, f: &Feasibility, out: &mut Vec<f64>) {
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
        if let Some(d) = set.min_hole_distance_mm {
            out.push(f.closest_holes_mm - d);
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
        self.violations_against(&self.evaluator, values)
    }

    /// As [`Problem::violations`], against `evaluator`'s gait.
    pub(super) fn violations_against(&self, evaluator: &Evaluator, values: &[f64]) -> Violations {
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
                hole_distance_mm: 0.0,
            };
        };
        p.rigid_positions_into(p.crank_angle(0.0), &mut s.rigid);
        evaluator.feasibility(&p, &mut s.scratch, &mut s.feasibility);
        let lk = &self.linkage;
        // Margins and transmission angles: one per closing group, in solve order.
        let names: Vec<String> = lk.dyad_steps().map(|(i, _)| lk.dyad_name(i)).collect();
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
            hole_distance_mm: self
                .settings
                .min_hole_distance_mm
                .map_or(0.0, |d| (d - s.feasibility.closest_holes_mm).max(0.0)),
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
pub(super) fn settings_check(s: &ProblemSettings) -> Result<(), SynthError> {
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
    if let Some(d) = s.min_hole_distance_mm
        && !(d.is_finite() && (0.0..=200.0).contains(&d))
    {
        return bad(format!("hole-centre distance limit must be 0–200 mm, got {d}"));
    }
    Ok(())
}

pub(super) fn crank_loops(lk: &Linkage) -> Vec<Loop> {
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

pub(super) fn loop_name(lk: &Linkage, l: &Loop) -> String {
    let mid = lk.steps[l.step].placed()[0];
    format!(
        "{}–{}–{}–{}",
        lk.joints[l.pivot], lk.joints[l.crank_joint], lk.joints[mid], lk.joints[l.ground_joint]
    )
}

/// Crank-rocker violation (mm) of a loop: crank shortest, coupler longest, Grashof.
pub(super) fn loop_violation(p: &crate::linkage::kinematics::Prepared<'_>, l: &Loop, rigid: &[Vec2]) -> f64 {
    loop_slacks(p, l, rigid).iter().map(|s| (-s).max(0.0)).sum()
}

/// Signed slacks (mm, ≥ 0 when met) of a loop's conditions: crank shortest, coupler
/// longest, Grashof (s + l ≤ p + q).
pub(super) fn loop_slacks(p: &crate::linkage::kinematics::Prepared<'_>, l: &Loop, rigid: &[Vec2]) -> [f64; 3] {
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

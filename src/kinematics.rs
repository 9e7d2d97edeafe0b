//! Exact position, velocity and acceleration analysis of a [`Linkage`].
//!
//! Positions use the trigonometry-free RRR dyad construction: with known joints P1, P2
//! at distance d and link lengths a, b, the new joint is
//! `P1 + λ·(P2−P1) ± h·perp(P2−P1)` with `λ = (a² − b² + d²)/(2d²)` and
//! `h = √(a²/d² − λ²)`. The only transcendental call per cycle sample is the crank's
//! unit vector (and, on fixed sample grids, not even that: see
//! [`Prepared::positions_dir`]). Velocities and accelerations come from differentiating
//! the two circle constraints, a 2×2 linear solve per dyad — analytic, not finite
//! differences.

use crate::geom::{Vec2, wrap_pi};
use crate::model::{Direction, GroundAt, JointId, LinkId, Linkage, ParamError, ParamId, Step};
use std::f64::consts::TAU;

/// Per-step constants derived from a parameter vector once, so the per-sample loop does
/// no trigonometry and no lookups.
#[derive(Clone, Copy, Debug)]
enum StepConst {
    Ground(Vec2),
    Crank {
        r: f64,
    },
    /// `kc`, `ks`: cos and sin scaled by len/|reference|, valid when `known` (the
    /// reference pair's distance is a parameter, so no norm is needed per sample).
    Point {
        len: f64,
        cos: f64,
        sin: f64,
        kc: f64,
        ks: f64,
        known: bool,
    },
    /// `half_diff` = (a² − b²)/2.
    Dyad {
        a2: f64,
        half_diff: f64,
        sign: f64,
        a: f64,
        b: f64,
    },
}

/// A linkage with one parameter vector applied: ready to solve at any crank angle.
#[derive(Clone, Debug)]
pub struct Prepared<'a> {
    linkage: &'a Linkage,
    consts: Vec<StepConst>,
    /// Row of each joint in a [`Batch`]: the index of the step that places it.
    rows: Vec<usize>,
    output_offsets: Vec<f64>,
    start_angle: f64,
    /// Scratch for [`Prepared::update`]: ground pivot positions and joint pairs whose
    /// distance is a parameter.
    ground: Vec<Vec2>,
    known_len: Vec<(JointId, JointId, f64)>,
}

/// Why the solver stopped at a sample: the failing step and by how much (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveFailure {
    /// Index into [`Linkage::steps`] of the dyad that failed.
    pub step: usize,
    /// The dyad's span |P1P2| (mm).
    pub span_mm: f64,
    /// Signed singularity margin (mm): negative when the dyad cannot close.
    pub margin_mm: f64,
    /// True when positions closed but the dyad is exactly at a singularity, so
    /// velocities are unbounded.
    pub singular: bool,
}

/// A failure in [`Prepared::positions_batch`]: the first sample at which a dyad did
/// not close.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatchFailure {
    /// Sample index in the batch.
    pub sample: usize,
    /// What failed.
    pub failure: SolveFailure,
}

/// Reusable structure-of-arrays storage for [`Prepared::positions_batch`].
#[derive(Clone, Debug, Default)]
pub struct Batch {
    n: usize,
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Batch {
    /// Empty storage; it grows to fit on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Samples in the last solve.
    pub fn samples(&self) -> usize {
        self.n
    }
}

/// A kinematic failure with names and the gait phase, for people.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// A dyad's two links cannot reach between its known joints.
    #[error(
        "dyad {dyad} cannot assemble at {percent:.1} % of the gait cycle: its joints are {span_mm:.3} mm apart but the links {reach}",
        percent = phase * 100.0
    )]
    CannotAssemble {
        /// Dyad name, e.g. `I–J–K`.
        dyad: String,
        /// Gait phase in [0, 1).
        phase: f64,
        /// Distance between the dyad's known joints (mm).
        span_mm: f64,
        /// Human-readable reach, e.g. "reach only 487.170 mm (396.350 + 90.820)".
        reach: String,
    },
    /// A dyad is exactly at a singular (aligned) configuration; velocities are unbounded.
    #[error("dyad {dyad} is singular (links aligned) at {percent:.1} % of the gait cycle", percent = phase * 100.0)]
    Singular {
        /// Dyad name.
        dyad: String,
        /// Gait phase in [0, 1).
        phase: f64,
    },
}

/// Positions, velocities and accelerations of every joint, and angular velocity and
/// acceleration of every link, at one instant. Lengths in mm, time in s.
#[derive(Clone, Debug, Default)]
pub struct Motion {
    /// Joint positions (mm).
    pub pos: Vec<Vec2>,
    /// Joint velocities (mm/s).
    pub vel: Vec<Vec2>,
    /// Joint accelerations (mm/s²).
    pub acc: Vec<Vec2>,
    /// Link angular velocities (rad/s), by [`LinkId`].
    pub omega: Vec<f64>,
    /// Link angular accelerations (rad/s²), by [`LinkId`].
    pub alpha: Vec<f64>,
}

impl Linkage {
    /// Applies a parameter vector (checked: length, finiteness, positive lengths).
    pub fn prepare(&self, values: &[f64]) -> Result<Prepared<'_>, ParamError> {
        let mut p = Prepared {
            linkage: self,
            consts: Vec::with_capacity(self.steps.len()),
            rows: vec![0; self.joints.len()],
            output_offsets: Vec::with_capacity(self.outputs.len()),
            start_angle: 0.0,
            ground: vec![Vec2::ZERO; self.joints.len()],
            known_len: Vec::with_capacity(2 * self.steps.len()),
        };
        p.update(values)?;
        Ok(p)
    }
}

impl<'a> Prepared<'a> {
    /// Applies a new parameter vector to the same linkage, reusing this value's memory:
    /// the synthesis hot path prepares once per thread and updates per candidate.
    pub fn update(&mut self, values: &[f64]) -> Result<(), ParamError> {
        let lk = self.linkage;
        lk.check_values(values)?;
        let Prepared {
            consts,
            rows,
            output_offsets,
            ground,
            known_len,
            ..
        } = self;
        consts.clear();
        // Distances between joint pairs fixed by a parameter, for points measured along
        // such a pair.
        known_len.clear();
        let mut start_angle = 0.0;
        for (i, step) in lk.steps.iter().enumerate() {
            rows[step.placed_joint()] = i;
            let c = match *step {
                Step::Ground { joint, at } => {
                    let p = match at {
                        GroundAt::Fixed { x_mm, y_mm } => Vec2::new(x_mm, y_mm),
                        GroundAt::Polar { from, length, angle } => {
                            ground[from] + values[length] * Vec2::from_angle(values[angle])
                        }
                    };
                    ground[joint] = p;
                    StepConst::Ground(p)
                }
                Step::Crank {
                    pivot,
                    tip,
                    length,
                    start_angle: s,
                    ..
                } => {
                    start_angle = values[s];
                    known_len.push((pivot, tip, values[length]));
                    StepConst::Crank { r: values[length] }
                }
                Step::Point {
                    joint,
                    origin,
                    reference: (r0, r1),
                    length,
                    angle,
                    ..
                } => {
                    let a = angle.offset_rad + angle.param.map_or(0.0, |p| values[p]);
                    let (sin, cos) = a.sin_cos();
                    let len = values[length];
                    let reference = known_len
                        .iter()
                        .find(|&&(p, q, _)| (p, q) == (r0, r1) || (q, p) == (r0, r1))
                        .map(|k| k.2);
                    known_len.push((origin, joint, len));
                    let scale = reference.map_or(0.0, |r| len / r);
                    StepConst::Point {
                        len,
                        cos,
                        sin,
                        kc: cos * scale,
                        ks: sin * scale,
                        known: reference.is_some(),
                    }
                }
                Step::Dyad {
                    first,
                    joint,
                    second,
                    first_length,
                    second_length,
                    branch,
                    ..
                } => {
                    let (a, b) = (values[first_length], values[second_length]);
                    known_len.push((first, joint, a));
                    known_len.push((second, joint, b));
                    StepConst::Dyad {
                        a2: a * a,
                        half_diff: 0.5 * (a * a - b * b),
                        sign: branch.sign(),
                        a,
                        b,
                    }
                }
            };
            consts.push(c);
        }
        output_offsets.clear();
        output_offsets.extend(
            lk.outputs
                .iter()
                .map(|o| o.offset_rad + o.offset_params.iter().map(|&(p, k)| k * values[p]).sum::<f64>()),
        );
        self.start_angle = start_angle;
        Ok(())
    }
}

impl<'a> Prepared<'a> {
    /// The linkage this was prepared from.
    pub fn linkage(&self) -> &'a Linkage {
        self.linkage
    }

    /// Crank angle φ1 (rad) at gait phase `s`: β − 2π·s (clockwise crank).
    #[inline]
    pub fn crank_angle(&self, phase: f64) -> f64 {
        self.start_angle - TAU * phase
    }

    /// Gait phase in [0, 1) at crank angle `phi` (inverse of [`Prepared::crank_angle`]).
    pub fn phase_of(&self, phi: f64) -> f64 {
        let s = ((self.start_angle - phi) / TAU).rem_euclid(1.0);
        if s >= 1.0 { 0.0 } else { s }
    }

    /// Joint positions (mm) with the crank along unit vector `crank_dir`
    /// (= (cos φ1, sin φ1)). `pos` must hold one entry per joint. The hot path of the
    /// objective: no allocation and no trigonometry.
    #[inline]
    pub fn positions_dir(&self, crank_dir: Vec2, pos: &mut [Vec2]) -> Result<(), SolveFailure> {
        debug_assert_eq!(pos.len(), self.linkage.joints.len());
        for (i, (step, c)) in self.linkage.steps.iter().zip(&self.consts).enumerate() {
            match (*step, *c) {
                (Step::Ground { joint, .. }, StepConst::Ground(p)) => pos[joint] = p,
                (Step::Crank { pivot, tip, .. }, StepConst::Crank { r }) => {
                    pos[tip] = pos[pivot] + r * crank_dir;
                }
                (
                    Step::Point {
                        joint,
                        origin,
                        reference,
                        ..
                    },
                    StepConst::Point {
                        len,
                        cos,
                        sin,
                        kc,
                        ks,
                        known,
                    },
                ) => {
                    let d = pos[reference.1] - pos[reference.0];
                    pos[joint] = pos[origin]
                        + if known {
                            d.rotate_cs(kc, ks)
                        } else {
                            (len / d.norm()) * d.rotate_cs(cos, sin)
                        };
                }
                (
                    Step::Dyad {
                        first, joint, second, ..
                    },
                    StepConst::Dyad {
                        a2,
                        half_diff,
                        sign,
                        a,
                        b,
                    },
                ) => {
                    let p1 = pos[first];
                    let d = pos[second] - p1;
                    let dd = d.norm2();
                    let inv = 1.0 / dd;
                    let lambda = 0.5 + half_diff * inv;
                    let h2 = a2 * inv - lambda * lambda;
                    // `!(h2 >= 0)` also catches NaN from coincident known joints (dd = 0).
                    if !(h2 >= 0.0) || !(dd > 0.0) {
                        let span = dd.sqrt();
                        return Err(SolveFailure {
                            step: i,
                            span_mm: span,
                            margin_mm: (span - (a - b).abs()).min(a + b - span),
                            singular: false,
                        });
                    }
                    pos[joint] = p1 + lambda * d + (sign * h2.sqrt()) * d.perp();
                }
                // Invariant: `consts` is built from `steps` in `prepare`, entry by entry.
                _ => unreachable!("step constants out of sync with steps"),
            }
        }
        Ok(())
    }

    /// Joint positions (mm) at many crank positions at once: sample `k` has the crank
    /// along `(dir_x[k], dir_y[k])`, a unit vector. Results are stored by solve step,
    /// then sample (structure of arrays), so each step is one tight loop over all
    /// samples that the compiler vectorises; read them with [`Prepared::batch_joint`] or
    /// [`Prepared::batch_rows`]. The same arithmetic as [`Prepared::positions_dir`].
    pub fn positions_batch(&self, dir_x: &[f64], dir_y: &[f64], b: &mut Batch) -> Result<(), BatchFailure> {
        let n = dir_x.len().min(dir_y.len());
        let rows = self.linkage.steps.len();
        b.n = n;
        b.x.resize(rows * n, 0.0);
        b.y.resize(rows * n, 0.0);
        let (dir_x, dir_y) = (&dir_x[..n], &dir_y[..n]);
        for (i, (step, c)) in self.linkage.steps.iter().zip(&self.consts).enumerate() {
            let (done_x, rest_x) = b.x.split_at_mut(i * n);
            let (done_y, rest_y) = b.y.split_at_mut(i * n);
            let (out_x, out_y) = (&mut rest_x[..n], &mut rest_y[..n]);
            let row = |j: JointId| self.rows[j] * n..self.rows[j] * n + n;
            match (*step, *c) {
                (Step::Ground { .. } | Step::Crank { .. } | Step::Point { .. }, _) => {
                    self.batch_rigid_step(step, c, (done_x, done_y), (out_x, out_y), (dir_x, dir_y), n);
                }
                (
                    Step::Dyad { first, second, .. },
                    StepConst::Dyad {
                        a2,
                        half_diff,
                        sign,
                        a,
                        b,
                    },
                ) => {
                    let (fx, fy) = (&done_x[row(first)], &done_y[row(first)]);
                    let (sx, sy) = (&done_x[row(second)], &done_y[row(second)]);
                    let mut ok = true;
                    for k in 0..n {
                        let (dx, dy) = (sx[k] - fx[k], sy[k] - fy[k]);
                        let inv = 1.0 / (dx * dx + dy * dy);
                        let lambda = 0.5 + half_diff * inv;
                        let h2 = a2 * inv - lambda * lambda;
                        // Also false for NaN (coincident known joints).
                        ok &= h2 >= 0.0;
                        let h = sign * h2.max(0.0).sqrt();
                        out_x[k] = fx[k] + lambda * dx - h * dy;
                        out_y[k] = fy[k] + lambda * dy + h * dx;
                    }
                    if !ok {
                        // Rare path: find the first sample that failed.
                        for k in 0..n {
                            let (dx, dy) = (sx[k] - fx[k], sy[k] - fy[k]);
                            let dd = dx * dx + dy * dy;
                            let inv = 1.0 / dd;
                            let lambda = 0.5 + half_diff * inv;
                            if !(a2 * inv - lambda * lambda >= 0.0) {
                                let span = dd.sqrt();
                                return Err(BatchFailure {
                                    sample: k,
                                    failure: SolveFailure {
                                        step: i,
                                        span_mm: span,
                                        margin_mm: (span - (a - b).abs()).min(a + b - span),
                                        singular: false,
                                    },
                                });
                            }
                        }
                    }
                }
                // Invariant: `consts` is built from `steps` in `prepare`, entry by entry.
                _ => unreachable!("step constants out of sync with steps"),
            }
        }
        Ok(())
    }

    /// Like [`Prepared::positions_batch`] but never stops: a dyad that cannot close puts
    /// its middle joint on the line between its known joints (h = 0), so later dyads
    /// still get positions that move continuously with the parameters. `margins` gets,
    /// per dyad in solve order, the smallest singularity margin
    /// min(d − |a − b|, a + b − d) (mm) over all samples — negative where it cannot
    /// close — refined between samples by a parabola, the samples being taken to cover
    /// one revolution evenly. For constraint handling in synthesis: the margins give the search a
    /// gradient toward feasibility.
    pub fn positions_batch_relaxed(&self, dir_x: &[f64], dir_y: &[f64], b: &mut Batch, margins: &mut Vec<f64>) {
        let n = dir_x.len().min(dir_y.len());
        let rows = self.linkage.steps.len();
        b.n = n;
        b.x.resize(rows * n, 0.0);
        b.y.resize(rows * n, 0.0);
        margins.clear();
        let (dir_x, dir_y) = (&dir_x[..n], &dir_y[..n]);
        for (i, (step, c)) in self.linkage.steps.iter().zip(&self.consts).enumerate() {
            let (done_x, rest_x) = b.x.split_at_mut(i * n);
            let (done_y, rest_y) = b.y.split_at_mut(i * n);
            let (out_x, out_y) = (&mut rest_x[..n], &mut rest_y[..n]);
            let row = |j: JointId| self.rows[j] * n..self.rows[j] * n + n;
            match (*step, *c) {
                (Step::Ground { .. } | Step::Crank { .. } | Step::Point { .. }, _) => {
                    self.batch_rigid_step(step, c, (done_x, done_y), (out_x, out_y), (dir_x, dir_y), n);
                }
                (
                    Step::Dyad { first, second, .. },
                    StepConst::Dyad {
                        a2,
                        half_diff,
                        sign,
                        a,
                        b,
                    },
                ) => {
                    let (fx, fy) = (&done_x[row(first)], &done_y[row(first)]);
                    let (sx, sy) = (&done_x[row(second)], &done_y[row(second)]);
                    let (lo, hi) = ((a - b).abs(), a + b);
                    let mut worst = f64::INFINITY;
                    let mut worst_k = 0;
                    for k in 0..n {
                        let (dx, dy) = (sx[k] - fx[k], sy[k] - fy[k]);
                        let dd = dx * dx + dy * dy;
                        let d = dd.sqrt();
                        let m = (d - lo).min(hi - d);
                        if m < worst {
                            worst = m;
                            worst_k = k;
                        }
                        // dd = 0 only if the known joints coincide; keep finite.
                        let inv = if dd > 0.0 { 1.0 / dd } else { 0.0 };
                        let lambda = 0.5 + half_diff * inv;
                        let h = sign * (a2 * inv - lambda * lambda).max(0.0).sqrt();
                        out_x[k] = fx[k] + lambda * dx - h * dy;
                        out_y[k] = fy[k] + lambda * dy + h * dx;
                    }
                    // The samples cover one revolution evenly: the true minimum can fall
                    // between two, so refine it with a parabola through the neighbours.
                    if n >= 3 {
                        let m_at = |k: usize| {
                            let d = ((sx[k] - fx[k]).powi(2) + (sy[k] - fy[k]).powi(2)).sqrt();
                            (d - lo).min(hi - d)
                        };
                        let (a, c) = (m_at((worst_k + n - 1) % n), m_at((worst_k + 1) % n));
                        worst = worst.min(parabola_min(a, worst, c));
                    }
                    margins.push(worst);
                }
                // Invariant: `consts` is built from `steps` in `prepare`, entry by entry.
                _ => unreachable!("step constants out of sync with steps"),
            }
        }
    }

    /// Batch solve of a step that places a joint rigidly (ground, crank, point on a
    /// link) at every sample; shared by the strict and relaxed batch solvers.
    #[inline(always)]
    fn batch_rigid_step(
        &self,
        step: &Step,
        c: &StepConst,
        (done_x, done_y): (&[f64], &[f64]),
        (out_x, out_y): (&mut [f64], &mut [f64]),
        (dir_x, dir_y): (&[f64], &[f64]),
        n: usize,
    ) {
        let row = |j: JointId| self.rows[j] * n..self.rows[j] * n + n;
        match (*step, *c) {
            (Step::Ground { .. }, StepConst::Ground(p)) => {
                out_x.fill(p.x);
                out_y.fill(p.y);
            }
            (Step::Crank { pivot, .. }, StepConst::Crank { r }) => {
                let (px, py) = (&done_x[row(pivot)], &done_y[row(pivot)]);
                for k in 0..n {
                    out_x[k] = px[k] + r * dir_x[k];
                    out_y[k] = py[k] + r * dir_y[k];
                }
            }
            (
                Step::Point {
                    origin,
                    reference: (r0, r1),
                    ..
                },
                StepConst::Point {
                    len,
                    cos,
                    sin,
                    kc,
                    ks,
                    known,
                },
            ) => {
                let (ox, oy) = (&done_x[row(origin)], &done_y[row(origin)]);
                let (ax, ay) = (&done_x[row(r0)], &done_y[row(r0)]);
                let (bx, by) = (&done_x[row(r1)], &done_y[row(r1)]);
                for k in 0..n {
                    let (dx, dy) = (bx[k] - ax[k], by[k] - ay[k]);
                    let (c, s) = if known {
                        (kc, ks)
                    } else {
                        let d2 = dx * dx + dy * dy;
                        // A relaxed solve can collapse a reference pair; keep finite.
                        let f = if d2 > 0.0 { len / d2.sqrt() } else { 0.0 };
                        (cos * f, sin * f)
                    };
                    out_x[k] = ox[k] + (c * dx - s * dy);
                    out_y[k] = oy[k] + (s * dx + c * dy);
                }
            }
            // Invariant: callers pass only rigid steps with their own constants.
            _ => unreachable!("not a rigid step"),
        }
    }

    /// Position (mm) of `joint` at sample `k` of a batch solved by
    /// [`Prepared::positions_batch`].
    #[inline]
    pub fn batch_joint(&self, b: &Batch, joint: JointId, k: usize) -> Vec2 {
        let i = self.rows[joint] * b.n + k;
        Vec2::new(b.x[i], b.y[i])
    }

    /// The x and y coordinates (mm) of `joint` at every sample of a batch.
    #[inline]
    pub fn batch_rows<'b>(&self, b: &'b Batch, joint: JointId) -> (&'b [f64], &'b [f64]) {
        let r = self.rows[joint] * b.n..(self.rows[joint] + 1) * b.n;
        (&b.x[r.clone()], &b.y[r])
    }

    /// Output offsets (rad): the constant plus parameter terms of each output.
    pub fn output_offsets(&self) -> &[f64] {
        &self.output_offsets
    }

    /// Joint positions (mm) at crank angle `phi` (rad).
    pub fn positions_at(&self, phi: f64, pos: &mut [Vec2]) -> Result<(), SolveFailure> {
        self.positions_dir(Vec2::from_angle(phi), pos)
    }

    /// Joint positions at gait phase `phase`, as a fresh vector, with a named error.
    pub fn pose_at_phase(&self, phase: f64) -> Result<Vec<Vec2>, KinematicsError> {
        let mut pos = vec![Vec2::ZERO; self.linkage.joints.len()];
        self.positions_at(self.crank_angle(phase), &mut pos)
            .map_err(|f| self.describe(f, phase))?;
        Ok(pos)
    }

    /// Full motion at crank angle `phi` (rad), crank speed `omega` (rad/s) and crank
    /// acceleration `alpha` (rad/s²). `m` is resized as needed and reused.
    pub fn motion(&self, phi: f64, omega: f64, alpha: f64, m: &mut Motion) -> Result<(), SolveFailure> {
        let nj = self.linkage.joints.len();
        let nl = self.linkage.links.len();
        m.pos.resize(nj, Vec2::ZERO);
        m.vel.resize(nj, Vec2::ZERO);
        m.acc.resize(nj, Vec2::ZERO);
        m.omega.resize(nl, 0.0);
        m.alpha.resize(nl, 0.0);
        self.positions_at(phi, &mut m.pos)?;
        let u = Vec2::from_angle(phi);
        for (i, (step, c)) in self.linkage.steps.iter().zip(&self.consts).enumerate() {
            match (*step, *c) {
                (Step::Ground { joint, .. }, _) => {
                    m.vel[joint] = Vec2::ZERO;
                    m.acc[joint] = Vec2::ZERO;
                }
                (Step::Crank { link, tip, .. }, StepConst::Crank { r }) => {
                    m.vel[tip] = (r * omega) * u.perp();
                    m.acc[tip] = (r * alpha) * u.perp() - (r * omega * omega) * u;
                    m.omega[link] = omega;
                    m.alpha[link] = alpha;
                }
                (
                    Step::Point {
                        joint, link, origin, ..
                    },
                    _,
                ) => {
                    let r = m.pos[joint] - m.pos[origin];
                    let (w, al) = (m.omega[link], m.alpha[link]);
                    m.vel[joint] = m.vel[origin] + w * r.perp();
                    m.acc[joint] = m.acc[origin] + al * r.perp() - (w * w) * r;
                }
                (
                    Step::Dyad {
                        first,
                        joint,
                        second,
                        first_link,
                        second_link,
                        ..
                    },
                    StepConst::Dyad { a, b, .. },
                ) => {
                    let q = m.pos[joint];
                    let r1 = q - m.pos[first];
                    let r2 = q - m.pos[second];
                    let det = r1.cross(r2);
                    // |det| = a·b·sin(transmission angle): zero only when aligned.
                    if det.abs() <= 1e-12 * a * b {
                        let span = (m.pos[second] - m.pos[first]).norm();
                        return Err(SolveFailure {
                            step: i,
                            span_mm: span,
                            margin_mm: (span - (a - b).abs()).min(a + b - span),
                            singular: true,
                        });
                    }
                    let solve =
                        |b1: f64, b2: f64| Vec2::new((r2.y * b1 - r1.y * b2) / det, (r1.x * b2 - r2.x * b1) / det);
                    let (v1, v2) = (m.vel[first], m.vel[second]);
                    let v = solve(r1.dot(v1), r2.dot(v2));
                    let (dv1, dv2) = (v - v1, v - v2);
                    let acc = solve(r1.dot(m.acc[first]) - dv1.norm2(), r2.dot(m.acc[second]) - dv2.norm2());
                    m.vel[joint] = v;
                    m.acc[joint] = acc;
                    m.omega[first_link] = r1.cross(dv1) / r1.norm2();
                    m.alpha[first_link] = r1.cross(acc - m.acc[first]) / r1.norm2();
                    m.omega[second_link] = r2.cross(dv2) / r2.norm2();
                    m.alpha[second_link] = r2.cross(acc - m.acc[second]) / r2.norm2();
                }
                _ => unreachable!("step constants out of sync with steps"),
            }
        }
        Ok(())
    }

    /// Output angles (rad) from joint positions, each wrapped to (−π, π].
    #[inline]
    pub fn outputs(&self, pos: &[Vec2], out: &mut [f64]) {
        for ((o, off), val) in self
            .linkage
            .outputs
            .iter()
            .zip(&self.output_offsets)
            .zip(out.iter_mut())
        {
            let u = direction_vec(o.direction, pos);
            let w = direction_vec(o.relative_to, pos);
            *val = wrap_pi(w.cross(u).atan2(w.dot(u)) + off);
        }
    }

    /// Output angular velocities (rad/s) and accelerations (rad/s²) from a [`Motion`].
    pub fn output_rates(&self, m: &Motion, rate: &mut [f64], accel: &mut [f64]) {
        for ((o, r), a) in self.linkage.outputs.iter().zip(rate.iter_mut()).zip(accel.iter_mut()) {
            let (w1, a1) = direction_rates(o.direction, m);
            let (w0, a0) = direction_rates(o.relative_to, m);
            *r = w1 - w0;
            *a = a1 - a0;
        }
    }

    /// Position, velocity and acceleration of a point fixed on `link` at `local`
    /// (mm, in the link's frame: origin at `frame.0`, x toward `frame.1`).
    pub fn link_point(&self, m: &Motion, link: LinkId, local: Vec2) -> (Vec2, Vec2, Vec2) {
        let (o, t) = self.linkage.links[link].frame;
        let d = m.pos[t] - m.pos[o];
        let n = d.norm();
        let e = (1.0 / n) * d;
        let r = local.x * e + local.y * e.perp();
        let (w, al) = (m.omega[link], m.alpha[link]);
        (
            m.pos[o] + r,
            m.vel[o] + w * r.perp(),
            m.acc[o] + al * r.perp() - (w * w) * r,
        )
    }

    /// Angle (rad, from +x) of a link's frame direction.
    pub fn link_angle(&self, pos: &[Vec2], link: LinkId) -> f64 {
        let (o, t) = self.linkage.links[link].frame;
        (pos[t] - pos[o]).angle()
    }

    /// Turns a [`SolveFailure`] into an error that names the dyad and phase.
    pub fn describe(&self, f: SolveFailure, phase: f64) -> KinematicsError {
        let dyad = self.linkage.dyad_name(f.step);
        if f.singular {
            return KinematicsError::Singular { dyad, phase };
        }
        let (a, b) = match self.consts.get(f.step) {
            Some(StepConst::Dyad { a, b, .. }) => (*a, *b),
            _ => (f64::NAN, f64::NAN),
        };
        let reach = if f.span_mm > a + b {
            format!("reach only {:.3} mm ({a:.3} + {b:.3})", a + b)
        } else {
            format!("cannot fold closer than {:.3} mm (|{a:.3} − {b:.3}|)", (a - b).abs())
        };
        KinematicsError::CannotAssemble {
            dyad,
            phase,
            span_mm: f.span_mm,
            reach,
        }
    }

    /// Lengths (mm) `(first, second)` of the dyad at step `step`, if it is one.
    pub fn dyad_lengths(&self, step: usize) -> Option<(f64, f64)> {
        match self.consts.get(step) {
            Some(StepConst::Dyad { a, b, .. }) => Some((*a, *b)),
            _ => None,
        }
    }

    /// Positions (mm) of the ground pivots and of the joints on the crank with the crank
    /// at angle `phi`: the part of the linkage that always assembles (for Grashof checks
    /// on a design that does not close). Other joints are left at zero.
    pub fn rigid_positions(&self, phi: f64) -> Vec<Vec2> {
        let mut pos = vec![Vec2::ZERO; self.linkage.joints.len()];
        self.rigid_positions_into(phi, &mut pos);
        pos
    }

    /// [`Prepared::rigid_positions`] into a caller's buffer (one entry per joint).
    pub fn rigid_positions_into(&self, phi: f64, pos: &mut [Vec2]) {
        let (crank_link, ..) = self.linkage.crank();
        let u = Vec2::from_angle(phi);
        for (step, c) in self.linkage.steps.iter().zip(&self.consts) {
            match (*step, *c) {
                (Step::Ground { joint, .. }, StepConst::Ground(p)) => pos[joint] = p,
                (Step::Crank { pivot, tip, .. }, StepConst::Crank { r }) => pos[tip] = pos[pivot] + r * u,
                (
                    Step::Point {
                        joint,
                        link,
                        origin,
                        reference,
                        ..
                    },
                    StepConst::Point { len, cos, sin, .. },
                ) if link == crank_link => {
                    let d = pos[reference.1] - pos[reference.0];
                    pos[joint] = pos[origin] + (len / d.norm()) * d.rotate_cs(cos, sin);
                }
                _ => {}
            }
        }
    }
}

#[inline]
fn direction_vec(d: Direction, pos: &[Vec2]) -> Vec2 {
    match d {
        Direction::GroundX => Vec2::new(1.0, 0.0),
        Direction::Joints(a, b) => pos[b] - pos[a],
    }
}

/// Angular velocity and acceleration of a direction between two joints of one rigid
/// link: ω = (d × ḋ)/|d|², α = (d × d̈)/|d|² (|d| is constant on a rigid link).
fn direction_rates(d: Direction, m: &Motion) -> (f64, f64) {
    match d {
        Direction::GroundX => (0.0, 0.0),
        Direction::Joints(a, b) => {
            let r = m.pos[b] - m.pos[a];
            let n2 = r.norm2();
            (r.cross(m.vel[b] - m.vel[a]) / n2, r.cross(m.acc[b] - m.acc[a]) / n2)
        }
    }
}

/// Joint ids of a dyad step: (first, joint, second).
pub fn dyad_joints(step: &Step) -> Option<(JointId, JointId, JointId)> {
    match *step {
        Step::Dyad {
            first, joint, second, ..
        } => Some((first, joint, second)),
        _ => None,
    }
}

/// Lowest value of the parabola through (−1, a), (0, b), (1, c) when b is the least of
/// the three (else b): a sampled minimum refined to between its samples.
pub fn parabola_min(a: f64, b: f64, c: f64) -> f64 {
    let curv = a - 2.0 * b + c;
    if curv > 0.0 && b <= a && b <= c {
        b - (a - c) * (a - c) / (8.0 * curv)
    } else {
        b
    }
}

/// Why a pose cannot be turned into parameter values.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// The pose has the wrong number of joints or a non-finite coordinate.
    #[error("pose: {0}")]
    Malformed(String),
    /// A fixed parameter (e.g. the thigh length) would have to change.
    #[error("parameter `{param}` is fixed at {fixed}, the pose needs {wanted:.6}")]
    Fixed {
        /// The parameter.
        param: String,
        /// Its fixed value.
        fixed: f64,
        /// The value the pose implies.
        wanted: f64,
    },
    /// A joint fixed to the ground by coordinates was moved.
    #[error("joint `{joint}` is fixed at ({x:.3}, {y:.3}) mm")]
    FixedJoint {
        /// The joint.
        joint: String,
        /// Its x (mm).
        x: f64,
        /// Its y (mm).
        y: f64,
    },
    /// Two steps share a parameter and the pose gives it two values.
    #[error("parameter `{param}` is used twice and the pose gives {a:.6} and {b:.6}")]
    Inconsistent {
        /// The parameter.
        param: String,
        /// First value.
        a: f64,
        /// Second value.
        b: f64,
    },
    /// A length would be zero (two joints of one link at one place).
    #[error("joints `{a}` and `{b}` coincide")]
    Coincident {
        /// One joint.
        a: String,
        /// The other.
        b: String,
    },
}

impl Linkage {
    /// Parameter values (and dyad branches) that put every joint where `pose` has it
    /// with the crank at gait phase 0 — the inverse of solving. Lengths, angles and β
    /// are measured from the pose; parameters a pose does not determine (output
    /// offsets) keep their value from `base`. Angles are moved by whole turns into
    /// their bounds where that is possible. Fails, naming the parameter, when a fixed
    /// parameter would change.
    pub fn fit_pose(&self, pose: &[Vec2], base: &[f64]) -> Result<(Linkage, Vec<f64>), PoseError> {
        if pose.len() != self.joints.len() || base.len() != self.params.len() {
            return Err(PoseError::Malformed(format!(
                "{} joints and {} values given, the linkage has {} and {}",
                pose.len(),
                base.len(),
                self.joints.len(),
                self.params.len()
            )));
        }
        if let Some(j) = pose.iter().position(|p| !p.is_finite()) {
            return Err(PoseError::Malformed(format!(
                "joint `{}` is not finite",
                self.joints[j]
            )));
        }
        let mut values = base.to_vec();
        let mut set = vec![false; self.params.len()];
        let mut out = self.clone();
        let mut assign = |p: ParamId, v: f64| -> Result<(), PoseError> {
            let spec = &self.params[p];
            let v = if spec.unit == crate::model::Unit::Radian {
                let mut a = wrap_pi(v);
                // Whole turns into the bounds where possible.
                if a < spec.lower {
                    a += TAU * ((spec.lower - a) / TAU).ceil();
                }
                if a > spec.upper {
                    a -= TAU * ((a - spec.upper) / TAU).ceil();
                }
                if a < spec.lower { wrap_pi(v) } else { a }
            } else {
                v
            };
            let tol = 1e-9 * (1.0 + v.abs());
            if spec.fixed && (v - base[p]).abs() > 1e-6 * (1.0 + v.abs()) {
                return Err(PoseError::Fixed {
                    param: spec.name.clone(),
                    fixed: base[p],
                    wanted: v,
                });
            }
            if set[p] && (values[p] - v).abs() > tol {
                return Err(PoseError::Inconsistent {
                    param: spec.name.clone(),
                    a: values[p],
                    b: v,
                });
            }
            if !spec.fixed {
                values[p] = v;
            }
            set[p] = true;
            Ok(())
        };
        let dist = |a: JointId, b: JointId| -> Result<f64, PoseError> {
            let d = (pose[b] - pose[a]).norm();
            if d > 0.0 {
                Ok(d)
            } else {
                Err(PoseError::Coincident {
                    a: self.joints[a].clone(),
                    b: self.joints[b].clone(),
                })
            }
        };
        for (i, step) in self.steps.iter().enumerate() {
            match *step {
                Step::Ground { joint, at } => match at {
                    GroundAt::Fixed { x_mm, y_mm } => {
                        if (pose[joint] - Vec2::new(x_mm, y_mm)).norm() > 1e-9 * (1.0 + x_mm.abs() + y_mm.abs()) {
                            return Err(PoseError::FixedJoint {
                                joint: self.joints[joint].clone(),
                                x: x_mm,
                                y: y_mm,
                            });
                        }
                    }
                    GroundAt::Polar { from, length, angle } => {
                        assign(length, dist(from, joint)?)?;
                        assign(angle, (pose[joint] - pose[from]).angle())?;
                    }
                },
                Step::Crank {
                    pivot,
                    tip,
                    length,
                    start_angle,
                    ..
                } => {
                    assign(length, dist(pivot, tip)?)?;
                    assign(start_angle, (pose[tip] - pose[pivot]).angle())?;
                }
                Step::Point {
                    joint,
                    origin,
                    reference,
                    length,
                    angle,
                    ..
                } => {
                    assign(length, dist(origin, joint)?)?;
                    let r = pose[reference.1] - pose[reference.0];
                    let a = (pose[joint] - pose[origin]).angle() - r.angle() - angle.offset_rad;
                    match angle.param {
                        Some(p) => assign(p, a)?,
                        None => {
                            if wrap_pi(a).abs() > 1e-9 {
                                return Err(PoseError::Malformed(format!(
                                    "joint `{}` must lie at a fixed angle on its link; the pose turns it by {a:.6} rad",
                                    self.joints[joint]
                                )));
                            }
                        }
                    }
                }
                Step::Dyad {
                    first,
                    joint,
                    second,
                    first_length,
                    second_length,
                    ..
                } => {
                    assign(first_length, dist(first, joint)?)?;
                    assign(second_length, dist(second, joint)?)?;
                    let side = (pose[second] - pose[first]).cross(pose[joint] - pose[first]);
                    if let Step::Dyad { branch, .. } = &mut out.steps[i] {
                        if side > 0.0 {
                            *branch = crate::model::Branch::Left;
                        } else if side < 0.0 {
                            *branch = crate::model::Branch::Right;
                        }
                    }
                }
            }
        }
        Ok((out, values))
    }
}

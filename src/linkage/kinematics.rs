//! Exact position, velocity and acceleration analysis of a [`Linkage`].
//!
//! The solver walks the linkage's steps in order; each step is a group kind in
//! [`crate::linkage::groups`] that places its joints from joints already placed. The
//! only transcendental call per cycle sample is the crank's unit vector (and, on fixed
//! sample grids, not even that: see [`Prepared::positions_dir`]). Velocities and
//! accelerations are analytic (differentiated constraints), not finite differences.

use super::groups::{BatchIo, Constants, CrankState, GroupFailure, PoseFit, Solver};
use crate::geom::{Vec2, wrap_pi};
use crate::linkage::model::{Direction, JointId, LinkId, Linkage, ParamError};
use std::f64::consts::TAU;

/// A linkage with one parameter vector applied: ready to solve at any crank angle.
#[derive(Clone, Debug)]
pub struct Prepared<'a> {
    linkage: &'a Linkage,
    /// The steps with their constants, in solve order.
    solvers: Vec<Solver>,
    /// Row of each joint in a [`Batch`]: joints in the order the steps place them.
    rows: Vec<usize>,
    /// First row of each step, and the number of rows after the last (so step i's rows
    /// are `first_row[i]..first_row[i + 1]`).
    first_row: Vec<usize>,
    output_offsets: Vec<f64>,
    start_angle: f64,
    /// Scratch for [`Prepared::update`]: ground pivot positions and joint pairs whose
    /// distance is a parameter.
    ground: Vec<Vec2>,
    known_len: Vec<(JointId, JointId, f64)>,
    /// Some group follows its assembly by continuity (more than two modes): placement
    /// passes it the previous pose.
    follows: bool,
}

/// Why the solver stopped at a sample: the failing step and by how much (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveFailure {
    /// Index into [`Linkage::steps`] of the group that failed.
    pub step: usize,
    /// The dyad's span |P1P2| (mm).
    pub span_mm: f64,
    /// Signed singularity margin (mm): negative when the dyad cannot close.
    pub margin_mm: f64,
    /// True when positions closed but the dyad is exactly at a singularity, so
    /// velocities are unbounded.
    pub singular: bool,
}

impl SolveFailure {
    fn at(step: usize, f: GroupFailure) -> Self {
        Self {
            step,
            span_mm: f.span_mm,
            margin_mm: f.margin_mm,
            singular: f.singular,
        }
    }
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

    /// Makes this batch the samples `picks` (indices into `from`'s samples, in that
    /// order) of every joint row of `from`.
    pub fn select_from(&mut self, from: &Batch, picks: &[usize]) {
        let rows = from.x.len().checked_div(from.n).unwrap_or(0);
        self.n = picks.len();
        self.x.clear();
        self.y.clear();
        for r in 0..rows {
            let base = r * from.n;
            self.x.extend(picks.iter().map(|&k| from.x[base + k]));
            self.y.extend(picks.iter().map(|&k| from.y[base + k]));
        }
    }
}

/// A kinematic failure with names and the gait phase, for people.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// A group cannot close between its known joints: a dyad's two links cannot reach,
    /// or a higher group has no assembly there.
    #[error(
        "{}{dyad} cannot assemble at {percent:.1} % of the gait cycle: {reach}",
        if *is_dyad { "dyad " } else { "" },
        percent = phase * 100.0
    )]
    CannotAssemble {
        /// Group name, e.g. `I–J–K` for a dyad, `four-loop KBDE`.
        dyad: String,
        /// True for a dyad, whose name is its joints (a higher group's names its kind).
        is_dyad: bool,
        /// Gait phase in [0, 1).
        phase: f64,
        /// Distance between the dyad's known joints (mm).
        span_mm: f64,
        /// Why it cannot close, for people, as the group's [`crate::linkage::groups::Group::reach`]
        /// says it: e.g. "its joints are 490.000 mm apart but the links reach only
        /// 487.170 mm (396.350 + 90.820)".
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
    /// A group that follows its assembly by continuity (a triad, a four-loop group)
    /// reaches a turning point: the assembly it follows meets another and ends, so the
    /// linkage would lock there.
    #[error(
        "{group} reaches a turning point at {percent:.1} % of the gait cycle: the assembly it follows ends there (the linkage would lock)",
        percent = phase * 100.0
    )]
    TurningPoint {
        /// Group name, e.g. `triad DEF`.
        group: String,
        /// Gait phase in [0, 1).
        phase: f64,
    },
    /// Followed through one crank turn, the linkage comes back in another assembly: it
    /// would need more than one turn per gait cycle.
    #[error(
        "the linkage does not come back to its assembly after one crank turn (joint {joint} ends {jump_mm:.3} mm from where it started): a gait cycle would need more than one turn"
    )]
    NotPeriodic {
        /// The joint that moved furthest.
        joint: String,
        /// How far (mm).
        jump_mm: f64,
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
        let mut rows = vec![0; self.joints.len()];
        let mut first_row = Vec::with_capacity(self.steps.len());
        let mut next = 0;
        for step in &self.steps {
            first_row.push(next);
            for &j in step.placed() {
                rows[j] = next;
                next += 1;
            }
        }
        first_row.push(next);
        let mut p = Prepared {
            linkage: self,
            solvers: Vec::with_capacity(self.steps.len()),
            rows,
            first_row,
            output_offsets: Vec::with_capacity(self.outputs.len()),
            start_angle: 0.0,
            ground: vec![Vec2::ZERO; self.joints.len()],
            known_len: Vec::with_capacity(2 * self.steps.len()),
            follows: self.steps.iter().any(|s| s.modes() > 2),
        };
        p.update(values)?;
        Ok(p)
    }
}

/// One assembly of a linkage at a crank angle.
#[derive(Clone, Debug, PartialEq)]
pub struct Assembly {
    /// Its configuration digits (as [`Linkage::configuration_code`] prints them).
    pub configuration: String,
    /// Joint positions (mm), in the linkage's joint order.
    pub joints: Vec<Vec2>,
}

impl Linkage {
    /// Every assembly of the linkage at crank angle `phi` (rad): one per combination of
    /// its groups' assembly modes that closes there, each solved afresh (not followed
    /// from another crank position), in configuration order.
    pub fn assemblies(&self, values: &[f64], phi: f64) -> Result<Vec<Assembly>, ParamError> {
        let mut out = Vec::new();
        for code in self.configurations() {
            let Ok(lk) = self.with_configuration(&code) else {
                continue;
            };
            let p = lk.prepare(values)?;
            let mut pos = vec![Vec2::new(f64::NAN, f64::NAN); self.joints.len()];
            if p.positions_at(phi, &mut pos).is_ok() {
                out.push(Assembly {
                    configuration: code,
                    joints: pos,
                });
            }
        }
        Ok(out)
    }
}

impl<'a> Prepared<'a> {
    /// Applies a new parameter vector to the same linkage, reusing this value's memory:
    /// the synthesis hot path prepares once per thread and updates per candidate.
    pub fn update(&mut self, values: &[f64]) -> Result<(), ParamError> {
        let lk = self.linkage;
        lk.check_values(values)?;
        self.solvers.clear();
        // Distances between joint pairs fixed by a parameter, for points measured along
        // such a pair.
        self.known_len.clear();
        let mut start_angle = 0.0;
        let mut cx = Constants {
            values,
            ground: &mut self.ground,
            known: &mut self.known_len,
            start_angle: &mut start_angle,
        };
        self.solvers.extend(lk.steps.iter().map(|s| s.solver(&mut cx)));
        self.output_offsets.clear();
        self.output_offsets.extend(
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
        // Groups that follow their assembly by continuity see the whole previous pose:
        // its known joints let them follow the step from there.
        if self.follows {
            // The previous pose copied on the stack (no allocation per sample) for
            // linkages up to 32 joints, which covers every atlas leg up to ten links.
            let mut stack = [Vec2::default(); 32];
            let heap;
            let before: &[Vec2] = if pos.len() <= stack.len() {
                stack[..pos.len()].copy_from_slice(pos);
                &stack[..pos.len()]
            } else {
                heap = pos.to_vec();
                &heap
            };
            for (step, s) in self.solvers.iter().enumerate() {
                s.place_after(crank_dir, pos, before)
                    .map_err(|f| SolveFailure::at(step, f))?;
            }
            return Ok(());
        }
        for (step, s) in self.solvers.iter().enumerate() {
            s.place(crank_dir, pos).map_err(|f| SolveFailure::at(step, f))?;
        }
        Ok(())
    }

    /// Runs `each` on every step with its share of the batch: the rows before it and
    /// its own rows.
    fn for_each_batch_step<E>(
        &self,
        (dir_x, dir_y): (&[f64], &[f64]),
        b: &mut Batch,
        mut each: impl FnMut(usize, &Solver, &mut BatchIo<'_>) -> Result<(), E>,
    ) -> Result<(), E> {
        let n = dir_x.len().min(dir_y.len());
        let rows = self.linkage.joints.len();
        b.n = n;
        b.x.resize(rows * n, 0.0);
        b.y.resize(rows * n, 0.0);
        let (dir_x, dir_y) = (&dir_x[..n], &dir_y[..n]);
        for (i, s) in self.solvers.iter().enumerate() {
            let (start, placed) = (self.first_row[i] * n, (self.first_row[i + 1] - self.first_row[i]) * n);
            let (done_x, rest_x) = b.x.split_at_mut(start);
            let (done_y, rest_y) = b.y.split_at_mut(start);
            let out = (&mut rest_x[..placed], &mut rest_y[..placed]);
            let mut io = BatchIo::new(n, &self.rows, (done_x, done_y), out, (dir_x, dir_y));
            each(i, s, &mut io)?;
        }
        Ok(())
    }

    /// Joint positions (mm) at many crank positions at once: sample `k` has the crank
    /// along `(dir_x[k], dir_y[k])`, a unit vector. Results are stored by joint, then
    /// sample (structure of arrays), so each step is one tight loop over all samples
    /// that the compiler vectorises; read them with [`Prepared::batch_joint`] or
    /// [`Prepared::batch_rows`]. The same arithmetic as [`Prepared::positions_dir`].
    pub fn positions_batch(&self, dir_x: &[f64], dir_y: &[f64], b: &mut Batch) -> Result<(), BatchFailure> {
        self.for_each_batch_step((dir_x, dir_y), b, |step, s, io| {
            s.place_batch(io).map_err(|(sample, f)| BatchFailure {
                sample,
                failure: SolveFailure::at(step, f),
            })
        })
    }

    /// Like [`Prepared::positions_batch`] but never stops: a group that cannot close
    /// takes nearby positions (a dyad puts its middle joint on the line between its
    /// known joints), so later groups still get positions that move continuously with
    /// the parameters. `margins` gets, per closing group in solve order (as
    /// [`Linkage::dyad_steps`] lists them), the smallest singularity margin (mm) over
    /// all samples — negative where it cannot close — refined between samples, the
    /// samples being taken to cover one revolution evenly. For constraint handling in
    /// synthesis: the margins give the search a gradient toward feasibility.
    pub fn positions_batch_relaxed(&self, dir_x: &[f64], dir_y: &[f64], b: &mut Batch, margins: &mut Vec<f64>) {
        margins.clear();
        let _ = self.for_each_batch_step::<()>((dir_x, dir_y), b, |_, s, io| {
            margins.extend(s.place_batch_relaxed(io));
            Ok(())
        });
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
    /// A linkage with groups that follow their assembly mode by continuity (triads) is
    /// solved from phase 0 to `phase` in steps of at most a sweep's
    /// ([`DEFAULT_SWEEP_SAMPLES`](crate::linkage::sweep::DEFAULT_SWEEP_SAMPLES) per
    /// cycle), so every phase gets the mode continued from phase 0 as a sweep continues
    /// it: a longer step beside a near turning point can take the other assembly's side.
    pub fn pose_at_phase(&self, phase: f64) -> Result<Vec<Vec2>, KinematicsError> {
        let mut pos = vec![Vec2::ZERO; self.linkage.joints.len()];
        if self.follows {
            let per_cycle = crate::linkage::sweep::DEFAULT_SWEEP_SAMPLES as f64;
            let steps = (phase.abs() * per_cycle).ceil().max(1.0) as usize;
            for k in 0..steps {
                let s = phase * k as f64 / steps as f64;
                self.positions_at(self.crank_angle(s), &mut pos)
                    .map_err(|f| self.describe(f, s))?;
            }
        }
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
        let crank = CrankState {
            dir: Vec2::from_angle(phi),
            omega,
            alpha,
        };
        for (step, s) in self.solvers.iter().enumerate() {
            s.rates(crank, m).map_err(|f| SolveFailure::at(step, f))?;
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

    /// Turns a [`SolveFailure`] into an error that names the group and phase.
    pub fn describe(&self, f: SolveFailure, phase: f64) -> KinematicsError {
        let dyad = self.linkage.dyad_name(f.step);
        if f.singular {
            return match self.linkage.steps.get(f.step) {
                Some(st) if st.modes() > 2 => KinematicsError::TurningPoint { group: dyad, phase },
                _ => KinematicsError::Singular { dyad, phase },
            };
        }
        let reach = match self.solvers.get(f.step) {
            Some(s) => s.reach(f.span_mm),
            None => format!("it cannot close across {:.3} mm", f.span_mm),
        };
        KinematicsError::CannotAssemble {
            dyad,
            is_dyad: self.linkage.steps.get(f.step).is_some_and(|s| s.as_dyad().is_some()),
            phase,
            span_mm: f.span_mm,
            reach,
        }
    }

    /// Lengths (mm) `(first, second)` of the dyad at step `step`, if it is one.
    pub fn dyad_lengths(&self, step: usize) -> Option<(f64, f64)> {
        match self.solvers.get(step) {
            Some(Solver::Dyad(_, c)) => Some((c.a, c.b)),
            _ => None,
        }
    }

    /// Singularity margin (mm) of the group at step `step` in a solved pose; `None` for
    /// steps that always close.
    pub fn group_margin(&self, step: usize, pos: &[Vec2]) -> Option<f64> {
        self.solvers.get(step).and_then(|s| s.margin(pos))
    }

    /// Transmission index (see [`crate::linkage::groups::Group::transmission`]) of the
    /// group at step `step` in a solved pose; `None` for steps that close no loop.
    pub fn group_transmission(&self, step: usize, pos: &[Vec2]) -> Option<f64> {
        self.solvers.get(step).and_then(|s| s.transmission(pos))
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
        let crank_link = self.linkage.crank_step().link;
        let u = Vec2::from_angle(phi);
        for s in &self.solvers {
            s.place_rigid(crank_link, u, pos);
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
pub fn dyad_joints(step: &crate::linkage::model::Step) -> Option<(JointId, JointId, JointId)> {
    step.as_dyad().map(|d| (d.first, d.joint, d.second))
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
        let mut out = self.clone();
        let mut fit = PoseFit::new(self, pose, base);
        for step in &mut out.steps {
            step.fit_pose(&mut fit)?;
        }
        Ok((out, fit.values))
    }
}

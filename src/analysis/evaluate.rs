//! Evaluation of a design against a reference gait: objective J (thesis eq. 3.5),
//! per-joint errors, range-of-motion limits, Grashof class of each four-bar loop, and a
//! whole-revolution assemblability sweep with every dyad's singularity margin and
//! transmission angle.

use crate::gait::Gait;
use crate::geom::{Vec2, unwrap_near, wrap_pi};
use crate::linkage::kinematics::{Batch, KinematicsError, Prepared, SolveFailure};
use crate::linkage::model::{Direction, Linkage};
use crate::linkage::sweep::{DEFAULT_SWEEP_SAMPLES, Sweep, sweep};
use serde::Serialize;
use std::f64::consts::TAU;

/// Precomputed evaluation of linkages against one gait: the sample grid's crank
/// rotations, the output-to-gait mapping and the range-of-motion weights.
#[derive(Clone, Debug)]
pub struct Evaluator {
    gait: Gait,
    /// For each reference sample: rotation (cos, sin) of −2π·phase, applied to e^{iβ}.
    rotations: Vec<(f64, f64)>,
    /// For each linkage output: the gait joint it tracks.
    map: Vec<usize>,
    /// For each output, for each sample: (cos, sin) of the reference angle.
    reference_dirs: Vec<Vec<(f64, f64)>>,
    /// Rotations (cos, sin) of −2π·k/n for the whole-revolution check.
    sweep_rotations: Vec<(f64, f64)>,
    /// Per output: the middle of its limits and their half-width (rad).
    windows: Vec<(f64, f64)>,
    /// Weight r_j / Σr of each output (thesis eq. 3.5, typo of eq. 4.17 corrected).
    weights: Vec<f64>,
    /// The path from phase 0 through every reference sample in phase order, for
    /// linkages whose groups follow their assembly by continuity: every
    /// [`FOLLOW_EVERY`]th crank position of the sweep's grid before each sample, then
    /// the sample; (phase, rotation) per step.
    path: Vec<PathStep>,
    /// Index in `path` of each reference sample.
    path_index: Vec<usize>,
}

/// One step of [`Evaluator`]'s path: the phase and the rotation (cos, sin) of −2π·phase.
type PathStep = (f64, (f64, f64));

/// The reference samples of a linkage whose groups follow their assembly by continuity
/// are reached along the crank's own path through every this many crank positions of
/// the sweep's grid (2° steps, each walked in shorter ones where needed): so a figure
/// at a gait phase is the one the sweep finds there, whatever the gait's spacing.
const FOLLOW_EVERY: usize = 4;

/// The path of [`Evaluator`]'s `path` for reference `phases` (in increasing order in
/// [0, 1)).
fn follow_path(phases: &[f64]) -> (Vec<PathStep>, Vec<usize>) {
    let rot = |s: f64| {
        let (sn, c) = (-TAU * s).sin_cos();
        (c, sn)
    };
    let grid = DEFAULT_SWEEP_SAMPLES / FOLLOW_EVERY;
    let (mut path, mut index) = (Vec::new(), Vec::with_capacity(phases.len()));
    let mut k = 0;
    for &s in phases {
        while k < grid && (k as f64 / grid as f64) < s {
            path.push((k as f64 / grid as f64, rot(k as f64 / grid as f64)));
            k += 1;
        }
        index.push(path.len());
        path.push((s, rot(s)));
        // A grid point on the sample itself is the sample.
        if k < grid && (k as f64 / grid as f64) <= s {
            k += 1;
        }
    }
    (path, index)
}

/// A linkage output that the gait has no column for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("output `{output}` has no matching joint in the gait ({available})")]
pub struct UnmatchedOutput {
    /// The output's name.
    pub output: String,
    /// The gait's joints, comma separated.
    pub available: String,
}

/// Reusable buffers for [`Evaluator::objective`], sized for one linkage.
#[derive(Clone, Debug)]
pub struct Scratch {
    batch: Batch,
    dir_x: Vec<f64>,
    dir_y: Vec<f64>,
    t: Vec<f64>,
    /// One sample's pose, for groups whose figures need the whole pose.
    pose: Vec<Vec2>,
    /// The crank's path to the reference samples (see [`Evaluator::place_samples`]).
    path: Batch,
}

impl Scratch {
    /// Buffers for `linkage` (they grow to fit whatever they are used with).
    pub fn new(linkage: &Linkage) -> Self {
        let _ = linkage;
        Self {
            batch: Batch::new(),
            dir_x: Vec::new(),
            dir_y: Vec::new(),
            t: Vec::new(),
            pose: Vec::new(),
            path: Batch::new(),
        }
    }
}

/// x and y coordinates of one joint over a batch.
type Rows<'b> = (&'b [f64], &'b [f64]);

/// The crank's direction at each grid sample: e^{iβ} turned by each rotation.
#[inline]
fn crank_dirs(p: &Prepared<'_>, rotations: &[(f64, f64)], dir_x: &mut Vec<f64>, dir_y: &mut Vec<f64>) {
    let e0 = Vec2::from_angle(p.crank_angle(0.0));
    dir_x.clear();
    dir_y.clear();
    for &(c, s) in rotations {
        let u = e0.rotate_cs(c, s);
        dir_x.push(u.x);
        dir_y.push(u.y);
    }
}

/// The two joints' rows of a direction in a batch (`None`: the ground's +x axis).
#[inline]
fn direction_rows<'b>(p: &Prepared<'_>, batch: &'b Batch, d: Direction) -> Option<(Rows<'b>, Rows<'b>)> {
    match d {
        Direction::GroundX => None,
        Direction::Joints(a, b) => Some((p.batch_rows(batch, a), p.batch_rows(batch, b))),
    }
}

/// The direction vector at sample `i`.
#[inline(always)]
fn vec_at(d: &Option<(Rows<'_>, Rows<'_>)>, i: usize) -> (f64, f64) {
    match d {
        None => (1.0, 0.0),
        Some(((ax, ay), (bx, by))) => (bx[i] - ax[i], by[i] - ay[i]),
    }
}

/// An output's angle error θ_exo − θ_ref at sample `i` as the unnormalised complex
/// number (x, y) whose argument it is: u · conj(w) · g · conj(q), with u the measured
/// direction, w the one it is measured from, g = e^{i·offset} and q the reference
/// direction. The one kernel of J, its residuals and its fast path.
#[inline(always)]
fn error_at(
    u: &Option<(Rows<'_>, Rows<'_>)>,
    w: &Option<(Rows<'_>, Rows<'_>)>,
    g: Vec2,
    q: (f64, f64),
    i: usize,
) -> (f64, f64) {
    let (ux, uy) = vec_at(u, i);
    let (wx, wy) = vec_at(w, i);
    let (zx, zy) = (ux * wx + uy * wy, uy * wx - ux * wy);
    let (qx, qy) = q;
    let (mx, my) = (g.x * qx + g.y * qy, g.y * qx - g.x * qy);
    (zx * mx - zy * my, zx * my + zy * mx)
}

/// Whole-revolution constraint values of one design, from
/// [`Evaluator::feasibility`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Feasibility {
    /// Per dyad in solve order: smallest singularity margin over the revolution (mm);
    /// negative where it cannot close.
    pub dyad_margins_mm: Vec<f64>,
    /// Per output: the signed distance (rad) of its whole-cycle range from the nearer
    /// limit; negative when it leaves them.
    pub limit_slack_rad: Vec<f64>,
    /// Largest extent (mm) in x or y of all joints, ground pivots included, over the
    /// revolution.
    pub extent_mm: f64,
    /// Footprint: width (x) and height (y) of the bounding box of every joint over the
    /// revolution (mm).
    pub footprint_mm: [f64; 2],
    /// Per closing group in solve order (as `dyad_margins_mm`): the worst transmission
    /// angle over the revolution (rad), asin of the group's transmission index
    /// ([`crate::linkage::groups::Group::transmission`]); on a dyad min(μ, π − μ), μ the
    /// angle between its two links at its middle joint; 0 at a turning point.
    pub transmission_rad: Vec<f64>,
    /// The smallest distance between two hole centres on one part (a moving link or
    /// the ground frame's pivots, mm; [`crate::linkage::geometry::closest_holes`]).
    pub closest_holes_mm: f64,
}

/// |tan(e/2)| up to which [`atan_small`] is used: |e| ≤ 0.298 rad (17°).
const FAST_ATAN_LIMIT: f64 = 0.15;

/// atan(t) for |t| ≤ [`FAST_ATAN_LIMIT`] by its Taylor series to t¹⁹: the first omitted
/// term is below 2e-18·|t|, under half an ulp of the result. Vectorises, unlike libm.
#[inline]
fn atan_small(t: f64) -> f64 {
    const C: [f64; 10] = [
        1.0,
        -1.0 / 3.0,
        1.0 / 5.0,
        -1.0 / 7.0,
        1.0 / 9.0,
        -1.0 / 11.0,
        1.0 / 13.0,
        -1.0 / 15.0,
        1.0 / 17.0,
        -1.0 / 19.0,
    ];
    let s = t * t;
    let mut p = C[9];
    for c in C[..9].iter().rev() {
        p = c + s * p;
    }
    t * p
}

/// Per closing group in solve order, its worst transmission angle asin(index) over
/// the `n` samples of `batch` (rad; see [`crate::linkage::groups::Group::transmission`]),
/// into `out`. A sample where the group does not close counts as singular (0).
fn transmissions(p: &Prepared<'_>, batch: &Batch, n: usize, pose: &mut Vec<Vec2>, out: &mut Vec<f64>) {
    let lk = p.linkage();
    out.clear();
    for (st, step) in lk.dyad_steps() {
        let worst = match step.as_dyad() {
            Some(d) => dyad_worst_cos(p, batch, n, [d.first, d.joint, d.second])
                .min(1.0)
                .acos(),
            None => {
                pose.resize(lk.joints.len(), Vec2::ZERO);
                // Only the group's own joints are read.
                let mut joints = step.needs();
                joints.extend_from_slice(step.placed());
                let mut least = 1.0f64;
                for i in 0..n {
                    for &j in &joints {
                        pose[j] = p.batch_joint(batch, j, i);
                    }
                    least = least.min(p.group_transmission(st, pose).unwrap_or(0.0));
                }
                least.clamp(0.0, 1.0).asin()
            }
        };
        out.push(worst);
    }
}

/// The largest |cos μ| over a batch of the dyad `[first, joint, second]`, μ the angle
/// at its middle joint: the worst transmission with no trigonometry per sample; a NaN
/// position (the dyad did not close) counts as singular (1).
fn dyad_worst_cos(p: &Prepared<'_>, batch: &Batch, n: usize, [first, joint, second]: [usize; 3]) -> f64 {
    let ((ax, ay), (mx, my), (bx, by)) = (
        p.batch_rows(batch, first),
        p.batch_rows(batch, joint),
        p.batch_rows(batch, second),
    );
    let mut worst = 0.0f64;
    for i in 0..n {
        let (ux, uy) = (ax[i] - mx[i], ay[i] - my[i]);
        let (vx, vy) = (bx[i] - mx[i], by[i] - my[i]);
        let d = ((ux * ux + uy * uy) * (vx * vx + vy * vy)).sqrt();
        let c = if d > 0.0 { ((ux * vx + uy * vy) / d).abs() } else { 1.0 };
        worst = if c.is_nan() { 1.0 } else { worst.max(c) };
    }
    worst
}

/// A failed solve at a reference sample, by index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleFailure {
    /// The reference sample.
    pub sample: usize,
    /// The gait phase there.
    pub phase: f64,
    /// What failed.
    pub failure: SolveFailure,
}

impl Evaluator {
    /// Matches every output of `linkage` to a gait joint of the same name.
    pub fn new(gait: &Gait, linkage: &Linkage) -> Result<Self, UnmatchedOutput> {
        let mut map = Vec::with_capacity(linkage.outputs.len());
        for o in &linkage.outputs {
            let j = gait.joint_index(&o.name).ok_or_else(|| UnmatchedOutput {
                output: o.name.clone(),
                available: gait
                    .joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
            map.push(j);
        }
        let total: f64 = map.iter().map(|&j| gait.range_of_motion(j)).sum();
        let weights = map
            .iter()
            .map(|&j| {
                if total > 0.0 {
                    gait.range_of_motion(j) / total
                } else {
                    1.0 / map.len() as f64
                }
            })
            .collect();
        let reference_dirs = map
            .iter()
            .map(|&j| {
                gait.joints[j]
                    .values_rad
                    .iter()
                    .map(|&v| {
                        let (sn, c) = v.sin_cos();
                        (c, sn)
                    })
                    .collect()
            })
            .collect();
        let rotations = gait
            .phases
            .iter()
            .map(|&s| {
                let (sn, c) = (-TAU * s).sin_cos();
                (c, sn)
            })
            .collect();
        let sweep_rotations = (0..DEFAULT_SWEEP_SAMPLES)
            .map(|k| {
                let (sn, c) = (-TAU * k as f64 / DEFAULT_SWEEP_SAMPLES as f64).sin_cos();
                (c, sn)
            })
            .collect();
        let windows = map
            .iter()
            .map(|&j| {
                let (lo, hi) = gait.joints[j].limits_rad;
                (0.5 * (lo + hi), 0.5 * (hi - lo))
            })
            .collect();
        let (path, path_index) = follow_path(&gait.phases);
        Ok(Self {
            gait: gait.clone(),
            rotations,
            map,
            reference_dirs,
            weights,
            sweep_rotations,
            windows,
            path,
            path_index,
        })
    }

    /// The gait.
    pub fn gait(&self) -> &Gait {
        &self.gait
    }

    /// Weight of each output in J.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Every reference sample solved into `scratch`'s batch: in one batch where each
    /// group places its joints at a crank position by itself (dyads: the branch), and
    /// along the crank's path from phase 0 ([`FOLLOW_EVERY`]) where a group follows its
    /// assembly by continuity, so that the assembly at every sample is the sweep's.
    fn place_samples(&self, p: &Prepared<'_>, scratch: &mut Scratch) -> Result<(), SampleFailure> {
        let Scratch {
            batch,
            path,
            dir_x,
            dir_y,
            ..
        } = scratch;
        if !p.linkage().steps.iter().any(|s| s.modes() > 2) {
            crank_dirs(p, &self.rotations, dir_x, dir_y);
            return p.positions_batch(dir_x, dir_y, batch).map_err(|f| SampleFailure {
                sample: f.sample,
                phase: self.gait.phases[f.sample],
                failure: f.failure,
            });
        }
        let e0 = Vec2::from_angle(p.crank_angle(0.0));
        dir_x.clear();
        dir_y.clear();
        for &(_, (c, s)) in &self.path {
            let u = e0.rotate_cs(c, s);
            dir_x.push(u.x);
            dir_y.push(u.y);
        }
        p.positions_batch(dir_x, dir_y, path).map_err(|f| SampleFailure {
            // The first reference sample at or after where the path failed.
            sample: self
                .path_index
                .partition_point(|&i| i < f.sample)
                .min(self.path_index.len() - 1),
            phase: self.path[f.sample].0,
            failure: f.failure,
        })?;
        batch.select_from(path, &self.path_index);
        Ok(())
    }

    /// Objective J (rad²): Σ_j w_j Σ_i e_ij², e_ij = θ_ref − θ_exo wrapped to (−π, π],
    /// over the gait's samples. The hot path of synthesis: every sample is solved in one
    /// structure-of-arrays batch, no allocation once `scratch` has grown, no
    /// trigonometry per sample (the grid's rotations and the reference directions are
    /// precomputed; each error angle comes from a complex product and a short series).
    pub fn objective(&self, p: &Prepared<'_>, scratch: &mut Scratch) -> Result<f64, SampleFailure> {
        self.place_samples(p, scratch)?;
        let Scratch { batch, t, .. } = scratch;
        let n = self.rotations.len();
        t.resize(n, 0.0);
        let lk = p.linkage();
        let mut j_sum = 0.0;
        for (k, o) in lk.outputs.iter().enumerate() {
            // θ_exo − θ_ref = arg(error_at(…)).
            let g = Vec2::from_angle(p.output_offsets()[k]);
            let q = &self.reference_dirs[k];
            let (u, w) = (
                direction_rows(p, batch, o.direction),
                direction_rows(p, batch, o.relative_to),
            );
            let mut sum = 0.0;
            let mut slow = false;
            for i in 0..n {
                let (x, y) = error_at(&u, &w, g, q[i], i);
                // tan(e/2) = y / (|z| + x): well conditioned for any |e| < π.
                let th = y / ((x * x + y * y).sqrt() + x);
                t[i] = th;
                let fast = th.abs() <= FAST_ATAN_LIMIT;
                slow |= !fast;
                let e = 2.0 * atan_small(th);
                sum += if fast { e * e } else { 0.0 };
            }
            if slow {
                // Large errors (early in a search): exact atan2 where the series is not
                // valid.
                for i in 0..n {
                    if !(t[i].abs() <= FAST_ATAN_LIMIT) {
                        let (x, y) = error_at(&u, &w, g, q[i], i);
                        let e = y.atan2(x);
                        sum += e * e;
                    }
                }
            }
            j_sum += self.weights[k] * sum;
        }
        Ok(j_sum)
    }

    /// Weighted residuals √w_j · (θ_exo − θ_ref) (rad), output by output, sample by
    /// sample: J is their sum of squares. For least-squares polishing.
    pub fn residuals(&self, p: &Prepared<'_>, scratch: &mut Scratch, out: &mut Vec<f64>) -> Result<(), SampleFailure> {
        self.place_samples(p, scratch)?;
        let batch = &scratch.batch;
        out.clear();
        let n = self.rotations.len();
        for (k, o) in p.linkage().outputs.iter().enumerate() {
            let g = Vec2::from_angle(p.output_offsets()[k]);
            let q = &self.reference_dirs[k];
            let sw = self.weights[k].sqrt();
            let (u, w) = (
                direction_rows(p, batch, o.direction),
                direction_rows(p, batch, o.relative_to),
            );
            for i in 0..n {
                let (x, y) = error_at(&u, &w, g, q[i], i);
                out.push(sw * y.atan2(x));
            }
        }
        Ok(())
    }

    /// Constraint values over the whole revolution at [`DEFAULT_SWEEP_SAMPLES`] crank
    /// positions: every dyad's smallest singularity margin (from a relaxed solve that
    /// never stops, so the values change continuously with the parameters), how far each
    /// output leaves its limits, and the linkage's extent. Batched like
    /// [`Evaluator::objective`]: no trigonometry per sample except one `acos` per output.
    pub fn feasibility(&self, p: &Prepared<'_>, scratch: &mut Scratch, out: &mut Feasibility) {
        let Scratch {
            batch,
            dir_x,
            dir_y,
            pose,
            ..
        } = scratch;
        crank_dirs(p, &self.sweep_rotations, dir_x, dir_y);
        p.positions_batch_relaxed(dir_x, dir_y, batch, &mut out.dyad_margins_mm);
        let n = dir_x.len();
        let lk = p.linkage();
        out.limit_slack_rad.clear();
        for (k, o) in lk.outputs.iter().enumerate() {
            let (mid, half) = self.windows[k];
            // arg(u · conj(w) · e^{i(offset − mid)}) is the output's angle from the middle
            // of its limits: inside them exactly when its cosine is at least cos(half).
            let g = Vec2::from_angle(p.output_offsets()[k] - mid);
            let (u, w) = (
                direction_rows(p, batch, o.direction),
                direction_rows(p, batch, o.relative_to),
            );
            let cos_at = |i: usize| {
                let (ux, uy) = vec_at(&u, i);
                let (wx, wy) = vec_at(&w, i);
                let (zx, zy) = (ux * wx + uy * wy, uy * wx - ux * wy);
                let x = zx * g.x - zy * g.y;
                let y = zx * g.y + zy * g.x;
                let r = (x * x + y * y).sqrt();
                if r > 0.0 { x / r } else { -1.0 }
            };
            let (mut worst, mut worst_i) = (1.0f64, 0);
            for i in 0..n {
                let c = cos_at(i);
                if c < worst {
                    worst = c;
                    worst_i = i;
                }
            }
            // The output's extreme can fall between samples: refine it.
            if n >= 3 {
                let (a, c) = (cos_at((worst_i + n - 1) % n), cos_at((worst_i + 1) % n));
                worst = worst.min(crate::linkage::kinematics::parabola_min(a, worst, c));
            }
            let slack = half - worst.clamp(-1.0, 1.0).acos();
            out.limit_slack_rad.push(slack);
        }
        // Extent of the moving linkage (all joints over all samples).
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for j in 0..lk.joints.len() {
            let (xs, ys) = p.batch_rows(batch, j);
            for (&x, &y) in xs.iter().zip(ys) {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        out.extent_mm = (x1 - x0).max(y1 - y0);
        out.footprint_mm = [x1 - x0, y1 - y0];
        // At the first sample, read in place (no copy per evaluation).
        let first = |j: usize| {
            let (xs, ys) = p.batch_rows(batch, j);
            Vec2::new(
                xs.first().copied().unwrap_or(f64::NAN),
                ys.first().copied().unwrap_or(f64::NAN),
            )
        };
        out.closest_holes_mm = crate::linkage::geometry::closest_holes(lk, first).map_or(f64::INFINITY, |c| c.0);
        transmissions(p, batch, n, pose, &mut out.transmission_rad);
    }

    /// Output angles (rad) at each reference sample, followed continuously, with a
    /// named error on failure.
    pub fn sample_outputs(&self, p: &Prepared<'_>) -> Result<Vec<Vec<f64>>, KinematicsError> {
        let lk = p.linkage();
        let mut scratch = Scratch::new(lk);
        // The same placement as J's, so the angles are those J measures.
        self.place_samples(p, &mut scratch)
            .map_err(|f| p.describe(f.failure, f.phase))?;
        let mut pos = vec![Vec2::ZERO; lk.joints.len()];
        let mut out = vec![0.0; lk.outputs.len()];
        let mut rows: Vec<Vec<f64>> = Vec::with_capacity(self.rotations.len());
        for i in 0..self.rotations.len() {
            for (j, q) in pos.iter_mut().enumerate() {
                *q = p.batch_joint(&scratch.batch, j, i);
            }
            p.outputs(&pos, &mut out);
            if let Some(last) = rows.last() {
                for (v, &pv) in out.iter_mut().zip(last) {
                    *v = unwrap_near(*v, pv);
                }
            } else {
                for (v, &gj) in out.iter_mut().zip(&self.map) {
                    *v = unwrap_near(*v, self.gait.joints[gj].values_rad[0]);
                }
            }
            rows.push(out.clone());
        }
        Ok(rows)
    }
}

/// Grashof class of a four-bar loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GrashofClass {
    /// Grashof, shortest link is the input: the input turns fully, the output rocks.
    CrankRocker,
    /// Grashof, shortest link is the ground: both side links turn fully.
    DoubleCrank,
    /// Grashof, shortest link is the coupler: both side links rock.
    DoubleRocker,
    /// Grashof, shortest link is the output: the output turns fully, the input rocks.
    RockerCrank,
    /// s + l = p + q: the linkage can fold flat (change point).
    ChangePoint,
    /// s + l > p + q: no link turns fully.
    NonGrashof,
}

impl std::fmt::Display for GrashofClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            GrashofClass::CrankRocker => "crank–rocker",
            GrashofClass::DoubleCrank => "double crank",
            GrashofClass::DoubleRocker => "double rocker",
            GrashofClass::RockerCrank => "rocker–crank",
            GrashofClass::ChangePoint => "change point",
            GrashofClass::NonGrashof => "non-Grashof",
        })
    }
}

/// A four-bar loop in the linkage (a dyad between a point on the crank and a ground
/// pivot) and its Grashof classification.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FourBar {
    /// Loop name, e.g. `A–B–C–H`.
    pub name: String,
    /// Ground, input (crank), coupler and output lengths (mm).
    pub ground_mm: f64,
    /// Input link length (mm): crank pivot to the dyad's joint on the crank.
    pub input_mm: f64,
    /// Coupler length (mm).
    pub coupler_mm: f64,
    /// Output (rocker) length (mm).
    pub output_mm: f64,
    /// Classification.
    pub class: GrashofClass,
    /// Thesis eqs. 4.18–4.19: crank-rocker with the input shortest and the coupler longest.
    pub crank_shortest_coupler_longest: bool,
}

/// Classifies a four-bar with the given link lengths.
pub fn grashof(ground: f64, input: f64, coupler: f64, output: f64) -> GrashofClass {
    let l = [ground, input, coupler, output];
    let (si, s) = l
        .iter()
        .copied()
        .enumerate()
        .fold((0, f64::INFINITY), |a, (i, v)| if v < a.1 { (i, v) } else { a });
    let lmax = l.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let sum: f64 = l.iter().sum();
    let pq = sum - s - lmax;
    let tol = 1e-9 * sum;
    if (s + lmax - pq).abs() <= tol {
        GrashofClass::ChangePoint
    } else if s + lmax > pq {
        GrashofClass::NonGrashof
    } else {
        match si {
            0 => GrashofClass::DoubleCrank,
            1 => GrashofClass::CrankRocker,
            2 => GrashofClass::DoubleRocker,
            _ => GrashofClass::RockerCrank,
        }
    }
}

/// Finds and classifies every four-bar loop: a dyad with one known joint on the crank
/// and the other a ground pivot.
pub fn four_bars(p: &Prepared<'_>) -> Vec<FourBar> {
    let lk = p.linkage();
    let (crank_link, pivot, ..) = lk.crank();
    let pos = p.rigid_positions(p.crank_angle(0.0));
    let on_crank = |j: usize| j != pivot && lk.links[crank_link].joints.contains(&j);
    let mut found = Vec::new();
    for (st, step) in lk.dyad_steps() {
        let Some(&crate::linkage::groups::Dyad {
            first, joint, second, ..
        }) = step.as_dyad()
        else {
            continue;
        };
        let Some((a, b)) = p.dyad_lengths(st) else { continue };
        let (crank_j, ground_j, coupler, output) = if on_crank(first) && lk.ground_joints.contains(&second) {
            (first, second, a, b)
        } else if on_crank(second) && lk.ground_joints.contains(&first) {
            (second, first, b, a)
        } else {
            continue;
        };
        let ground = (pos[ground_j] - pos[pivot]).norm();
        let input = (pos[crank_j] - pos[pivot]).norm();
        let class = grashof(ground, input, coupler, output);
        let shortest = input < ground && input < coupler && input < output;
        let longest = coupler > ground && coupler > output;
        found.push(FourBar {
            name: format!(
                "{}–{}–{}–{}",
                lk.joints[pivot], lk.joints[crank_j], lk.joints[joint], lk.joints[ground_j]
            ),
            ground_mm: ground,
            input_mm: input,
            coupler_mm: coupler,
            output_mm: output,
            class,
            crank_shortest_coupler_longest: class == GrashofClass::CrankRocker && shortest && longest,
        });
    }
    found
}

/// Per-output fit to the gait.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct OutputFit {
    /// Output name.
    pub name: String,
    /// Weight in J (r_j / Σr).
    pub weight: f64,
    /// Reference range of motion (rad).
    pub reference_rom_rad: f64,
    /// Largest |θ_ref − θ_exo| over the reference samples (rad).
    pub max_error_rad: f64,
    /// RMS of θ_ref − θ_exo over the reference samples (rad).
    pub rms_error_rad: f64,
    /// The exoskeleton's range over the assembled samples of the sweep (rad); `None`
    /// when no sample assembled.
    pub range_rad: Option<[f64; 2]>,
    /// The safety limits (rad).
    pub limits_rad: [f64; 2],
    /// True when the whole-cycle range lies strictly inside the limits.
    pub within_limits: bool,
}

/// One reference sample.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SamplePoint {
    /// Gait phase in [0, 1].
    pub phase: f64,
    /// Exoskeleton output angles (rad), in output order.
    pub exo_rad: Vec<f64>,
    /// Reference angles (rad), in output order.
    pub reference_rad: Vec<f64>,
}

/// Everything `exolink analyze` reports about a design.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Evaluation {
    /// Objective J (rad²); `None` when the linkage fails at a reference sample.
    pub objective_j: Option<f64>,
    /// Per-output fit (empty when J is unavailable).
    pub outputs: Vec<OutputFit>,
    /// Reference samples (empty when J is unavailable).
    pub samples: Vec<SamplePoint>,
    /// The whole-revolution sweep.
    pub sweep: Sweep,
    /// Four-bar loops and their Grashof class.
    pub four_bars: Vec<FourBar>,
}

impl Evaluation {
    /// True when the linkage closes over the whole cycle, every four-bar satisfies the
    /// thesis's crank-rocker conditions and every output stays inside its limits.
    pub fn feasible(&self, min_margin_mm: f64) -> bool {
        self.objective_j.is_some()
            && self.sweep.assembles()
            && self.sweep.min_margin_mm() >= min_margin_mm
            && self.four_bars.iter().all(|f| f.crank_shortest_coupler_longest)
            && self.outputs.iter().all(|o| o.within_limits)
    }
}

/// Full evaluation of a prepared design against a gait.
pub fn evaluate(ev: &Evaluator, p: &Prepared<'_>, sweep_samples: usize) -> Evaluation {
    let sw = sweep(p, sweep_samples);
    let four = four_bars(p);
    let gait = ev.gait();
    let Ok(rows) = ev.sample_outputs(p) else {
        return Evaluation {
            objective_j: None,
            outputs: Vec::new(),
            samples: Vec::new(),
            sweep: sw,
            four_bars: four,
        };
    };
    let mut j_total = 0.0;
    let mut outputs = Vec::new();
    for (k, o) in p.linkage().outputs.iter().enumerate() {
        let gj = &gait.joints[ev.map[k]];
        let errs: Vec<f64> = rows
            .iter()
            .zip(&gj.values_rad)
            .map(|(r, &h)| wrap_pi(h - r[k]))
            .collect();
        let sq: f64 = errs.iter().map(|e| e * e).sum();
        j_total += ev.weights[k] * sq;
        let range = sw.output_ranges.get(k).map(|r| r.1).filter(|r| r[0] <= r[1]);
        let (lo, hi) = gj.limits_rad;
        outputs.push(OutputFit {
            name: o.name.clone(),
            weight: ev.weights[k],
            reference_rom_rad: gait.range_of_motion(ev.map[k]),
            max_error_rad: errs.iter().fold(0.0, |m, e| m.max(e.abs())),
            rms_error_rad: (sq / errs.len() as f64).sqrt(),
            range_rad: range,
            limits_rad: [lo, hi],
            within_limits: sw.assembles() && range.is_some_and(|r| r[0] > lo && r[1] < hi),
        });
    }
    let samples = rows
        .iter()
        .enumerate()
        .map(|(i, r)| SamplePoint {
            phase: gait.phases[i],
            exo_rad: r.clone(),
            reference_rad: ev.map.iter().map(|&gj| gait.joints[gj].values_rad[i]).collect(),
        })
        .collect();
    Evaluation {
        objective_j: Some(j_total),
        outputs,
        samples,
        sweep: sw,
        four_bars: four,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_atan_matches_libm_to_an_ulp() {
        for i in -3000..=3000 {
            let t = FAST_ATAN_LIMIT * f64::from(i) / 3000.0;
            let (a, b) = (atan_small(t), t.atan());
            assert!((a - b).abs() <= 2.0 * f64::EPSILON * b.abs(), "t = {t}: {a} vs {b}");
        }
    }
}

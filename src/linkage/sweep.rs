//! The assembly sweep: a linkage driven through one whole crank turn, where it fails to
//! close, how close its dyads come to their limits, and whether it comes back to where
//! it started.

use crate::geom::{Vec2, unwrap_near};
use crate::linkage::kinematics::{KinematicsError, Prepared};
use serde::Serialize;

/// Default number of crank positions in the feasibility sweep (one every 0.5°).
pub const DEFAULT_SWEEP_SAMPLES: usize = 720;

/// Extremes of one dyad over the sweep.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DyadSweep {
    /// Dyad name, e.g. `I–J–K`.
    pub dyad: String,
    /// Link lengths (mm) of the dyad's first and second link.
    pub lengths_mm: [f64; 2],
    /// Smallest and largest span |P1P2| seen (mm).
    pub span_range_mm: [f64; 2],
    /// Minimum singularity margin min(d − |a−b|, a + b − d) over the cycle (mm);
    /// negative where the dyad cannot close.
    pub min_margin_mm: f64,
    /// Phase of the minimum margin.
    pub min_margin_phase: f64,
    /// Smallest and largest transmission angle (rad) — the angle between the dyad's two
    /// links at its middle joint; π/2 is ideal, 0 or π is singular.
    pub transmission_angle_range_rad: [f64; 2],
    /// Samples at which this dyad was reached (earlier dyads closed).
    pub samples_reached: usize,
    /// The group's worst transmission angle over the samples where it closed (rad):
    /// asin of its transmission index ([`crate::linkage::groups::Group::transmission`]),
    /// on a dyad min(μ, π − μ); `None` where it closed at no sample.
    pub min_transmission_rad: Option<f64>,
    /// Phase of that worst transmission angle.
    pub min_transmission_phase: f64,
}

/// Result of sweeping the crank through a whole revolution.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Sweep {
    /// Crank positions sampled.
    pub samples: usize,
    /// Samples at which the whole linkage assembled.
    pub assembled: usize,
    /// First failure in phase order, with names.
    #[serde(serialize_with = "ser_failure")]
    pub first_failure: Option<KinematicsError>,
    /// Per dyad extremes.
    pub dyads: Vec<DyadSweep>,
    /// Per output: (name, min, max) in rad over the assembled samples.
    pub output_ranges: Vec<(String, [f64; 2])>,
}

fn ser_failure<S: serde::Serializer>(f: &Option<KinematicsError>, s: S) -> Result<S::Ok, S::Error> {
    match f {
        Some(e) => s.serialize_some(&e.to_string()),
        None => s.serialize_none(),
    }
}

impl DyadSweep {
    /// True for a dyad (span, lengths and transmission angle are a dyad's figures;
    /// higher groups report their margin only).
    pub fn is_dyad(&self) -> bool {
        self.lengths_mm[0] > 0.0
    }
}

impl Sweep {
    /// True when every sample assembled.
    pub fn assembles(&self) -> bool {
        self.assembled == self.samples && self.first_failure.is_none()
    }

    /// Minimum singularity margin over all dyads (mm).
    pub fn min_margin_mm(&self) -> f64 {
        self.dyads.iter().map(|d| d.min_margin_mm).fold(f64::INFINITY, f64::min)
    }
}

/// For linkages whose groups follow their assembly mode by continuity (triads): the
/// pose at phase 0 reached from `last` (the last sample of a sweep) must be the pose
/// phase 0 starts from; `None` when it is, or when no group can change modes.
fn not_periodic(p: &Prepared<'_>, last: &[Vec2]) -> Option<KinematicsError> {
    if !p.linkage().steps.iter().any(|s| s.modes() > 2) {
        return None;
    }
    let start = p.pose_at_phase(0.0).ok()?;
    let mut again = last.to_vec();
    p.positions_at(p.crank_angle(0.0), &mut again).ok()?;
    let (j, jump) = jump_beyond_tolerance(&start, &again)?;
    Some(KinematicsError::NotPeriodic {
        joint: p.linkage().joints[j].clone(),
        jump_mm: jump,
    })
}

/// The joint that moved most between two poses of one phase and how far (mm), when it
/// moved more than 1e-6 of the pose's size.
fn jump_beyond_tolerance(start: &[Vec2], again: &[Vec2]) -> Option<(usize, f64)> {
    let (j, jump) = (0..start.len())
        .map(|j| (j, (again[j] - start[j]).norm()))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let scale = start.iter().map(|q| q.norm()).fold(1.0, f64::max);
    (jump > 1e-6 * scale).then_some((j, jump))
}

/// True when `p` closes at `n` evenly spaced crank positions, each followed from the
/// last, and comes back after the turn to the pose it started from — what [`sweep`]
/// checks, stopping at the first failure (a quick screen for searches).
pub fn closes_at_every(p: &Prepared<'_>, n: usize) -> bool {
    let n = n.max(1);
    let mut pos = vec![Vec2::ZERO; p.linkage().joints.len()];
    for k in 0..=n {
        if p.positions_at(p.crank_angle(k as f64 / n as f64), &mut pos).is_err() {
            return false;
        }
    }
    p.pose_at_phase(0.0)
        .is_ok_and(|start| jump_beyond_tolerance(&start, &pos).is_none())
}

/// Sweeps the crank through one revolution at `n` evenly spaced phases.
pub fn sweep(p: &Prepared<'_>, n: usize) -> Sweep {
    let lk = p.linkage();
    let n = n.max(1);
    let dyad_steps: Vec<usize> = lk.dyad_steps().map(|(i, _)| i).collect();
    let mut span = vec![[f64::INFINITY, f64::NEG_INFINITY]; dyad_steps.len()];
    let mut worst = vec![(f64::INFINITY, 0.0); dyad_steps.len()];
    let mut reached = vec![0usize; dyad_steps.len()];
    let mut least: Vec<Option<(f64, f64)>> = vec![None; dyad_steps.len()];
    let mut ranges = vec![[f64::INFINITY, f64::NEG_INFINITY]; lk.outputs.len()];
    let mut pos = vec![Vec2::ZERO; lk.joints.len()];
    let mut out = vec![0.0; lk.outputs.len()];
    let mut prev: Option<Vec<f64>> = None;
    let mut assembled = 0;
    let mut first_failure = None;
    for k in 0..n {
        let phase = k as f64 / n as f64;
        let res = p.positions_at(p.crank_angle(phase), &mut pos);
        let failed_step = res.err().map(|f| f.step);
        for (di, &st) in dyad_steps.iter().enumerate() {
            if failed_step.is_some_and(|fs| st > fs) {
                break;
            }
            reached[di] += 1;
            let failed = res.err().filter(|f| f.step == st);
            let d = match (failed, lk.steps[st].as_dyad()) {
                (Some(f), _) => f.span_mm,
                (None, Some(d)) => (pos[d.second] - pos[d.first]).norm(),
                (None, None) => f64::NAN,
            };
            if !d.is_nan() {
                span[di][0] = span[di][0].min(d);
                span[di][1] = span[di][1].max(d);
            }
            let m = match failed {
                Some(f) => f.margin_mm,
                None => p.group_margin(st, &pos).unwrap_or(f64::INFINITY),
            };
            if m < worst[di].0 {
                worst[di] = (m, phase);
            }
            if failed.is_none()
                && let Some(t) = p.group_transmission(st, &pos)
                && least[di].is_none_or(|l| t < l.0)
            {
                least[di] = Some((t, phase));
            }
        }
        match res {
            Ok(()) => {
                assembled += 1;
                p.outputs(&pos, &mut out);
                if let Some(pv) = &prev {
                    for (v, &q) in out.iter_mut().zip(pv) {
                        *v = unwrap_near(*v, q);
                    }
                }
                for (r, &v) in ranges.iter_mut().zip(&out) {
                    r[0] = r[0].min(v);
                    r[1] = r[1].max(v);
                }
                prev = Some(out.clone());
            }
            Err(f) => {
                prev = None;
                if first_failure.is_none() {
                    first_failure = Some(p.describe(f, phase));
                }
            }
        }
    }
    let dyads = dyad_steps
        .iter()
        .enumerate()
        .map(|(di, &st)| {
            let (a, b) = p.dyad_lengths(st).unwrap_or((0.0, 0.0));
            let mu = |d: f64| ((a * a + b * b - d * d) / (2.0 * a * b)).clamp(-1.0, 1.0).acos();
            let [dmin, dmax] = span[di];
            DyadSweep {
                dyad: lk.dyad_name(st),
                lengths_mm: [a, b],
                span_range_mm: [dmin, dmax],
                min_margin_mm: worst[di].0,
                min_margin_phase: worst[di].1,
                // μ grows with the span d, so the extremes of d give those of μ.
                transmission_angle_range_rad: [mu(dmin), mu(dmax)],
                samples_reached: reached[di],
                min_transmission_rad: least[di].map(|l| l.0.clamp(0.0, 1.0).asin()),
                min_transmission_phase: least[di].map_or(0.0, |l| l.1),
            }
        })
        .collect();
    if assembled == n && first_failure.is_none() {
        first_failure = not_periodic(p, &pos);
    }
    Sweep {
        samples: n,
        assembled,
        first_failure,
        dyads,
        output_ranges: lk
            .outputs
            .iter()
            .zip(ranges)
            .map(|(o, r)| (o.name.clone(), r))
            .collect(),
    }
}

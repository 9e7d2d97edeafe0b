//! Finding dimensions that assemble: random well-conditioned poses on the linkage's
//! own branches, read back into parameter values.

use super::*;
use crate::geom::Vec2;
use crate::linkage::groups::{PoseRanges, PoseSampler};
use crate::linkage::model::Linkage;
use crate::linkage::sweep::sweep;

/// Searches for parameter values (within the bounds) with which `linkage` assembles at
/// every one of `samples` crank positions with every dyad at least `margin_mm` from a
/// singularity. Builds random poses with a short crank and well-conditioned dyads on
/// the linkage's own branches, then reads the parameters off each pose
/// ([`Linkage::fit_pose`]). Deterministic for a seed; `None` after `tries` poses.
pub fn find_assembling_values(
    linkage: &Linkage,
    seed: u64,
    tries: usize,
    samples: usize,
    margin_mm: f64,
) -> Option<Vec<f64>> {
    search_assembling(linkage, seed, tries, samples, margin_mm, &COMPACT, 1)
        .into_iter()
        .next()
}

/// Dimensions for a schematic drawing: among assembling candidates (see
/// [`find_assembling_values`]), the one whose joints are spread out most evenly (the
/// largest smallest distance between two joints, relative to the drawing's size).
pub fn find_schematic_values(linkage: &Linkage, seed: u64) -> Option<Vec<f64>> {
    let found = search_assembling(linkage, seed, 20_000, 360, 3.0, &DRAWING, 40);
    let score = |v: &Vec<f64>| -> f64 {
        let Ok(p) = linkage.prepare(v) else { return 0.0 };
        let Ok(pos) = p.pose_at_phase(0.0) else { return 0.0 };
        let mut min_d = f64::INFINITY;
        let mut extent: f64 = 0.0;
        for (i, a) in pos.iter().enumerate() {
            for b in &pos[i + 1..] {
                let d = (*a - *b).norm();
                min_d = min_d.min(d);
                extent = extent.max(d);
            }
        }
        if extent > 0.0 { min_d / extent } else { 0.0 }
    };
    found.into_iter().max_by(|a, b| score(a).total_cmp(&score(b)))
}

/// Random poses with a short crank: they assemble easily.
pub(super) const COMPACT: PoseRanges = PoseRanges {
    crank: (15.0, 35.0),
    ground: (90.0, 260.0),
    point: (50.0, 160.0),
    length: LENGTH_BOUNDS_MM,
};
/// A longer crank and spread-out joints, for drawings.
pub(super) const DRAWING: PoseRanges = PoseRanges {
    crank: (35.0, 70.0),
    ground: (140.0, 300.0),
    point: (80.0, 180.0),
    length: LENGTH_BOUNDS_MM,
};

pub(super) fn search_assembling(
    linkage: &Linkage,
    seed: u64,
    tries: usize,
    samples: usize,
    margin_mm: f64,
    ranges: &PoseRanges,
    wanted: usize,
) -> Vec<Vec<f64>> {
    let mut found = Vec::new();
    let mut rng = crate::rng::Rng::new(seed);
    let base = middle_values(linkage);
    for _ in 0..tries {
        let Some(values) = fitted_pose(linkage, &base, &mut rng, ranges) else {
            continue;
        };
        if assembles_well(linkage, &values, samples, margin_mm) {
            found.push(values);
            if found.len() >= wanted {
                break;
            }
        }
    }
    found
}

/// [`find_assembling_values`] for each of `configurations` (one linkage in its
/// configurations, e.g. from [`Linkage::with_configuration`]), drawing the poses once
/// for all configurations that share their dyads' branches: a pose is drawn on those
/// branches and fitted once, and its values are tried in each such configuration not
/// yet given some (a triad or general group fits a pose in whichever mode is nearest,
/// so each of its modes has the same chance from every pose). Up to `tries` poses per
/// set of dyad branches; `None` for a configuration none of them assembled. Stops
/// early, with what it has, once `cancel` is set.
pub fn find_assembling_values_each(
    configurations: &[Linkage],
    seed: u64,
    (tries, samples, margin_mm): (usize, usize, f64),
    cancel: &std::sync::atomic::AtomicBool,
) -> Vec<Option<Vec<f64>>> {
    let mut found: Vec<Option<Vec<f64>>> = vec![None; configurations.len()];
    let codes: Vec<String> = configurations.iter().map(Linkage::branch_code).collect();
    for (first, code) in codes.iter().enumerate() {
        if codes[..first].contains(code) {
            continue;
        }
        let mut rng = crate::rng::Rng::new(crate::rng::derive_seed(seed, &[first as u64]));
        let share: Vec<usize> = (first..codes.len()).filter(|&k| codes[k] == *code).collect();
        let base = middle_values(&configurations[first]);
        for _ in 0..tries {
            if share.iter().all(|&k| found[k].is_some()) || cancel.load(std::sync::atomic::Ordering::Relaxed) {
                break;
            }
            let Some(values) = fitted_pose(&configurations[first], &base, &mut rng, &COMPACT) else {
                continue;
            };
            for &k in &share {
                if found[k].is_none() && assembles_well(&configurations[k], &values, samples, margin_mm) {
                    found[k] = Some(values.clone());
                }
            }
        }
    }
    found
}

/// Each parameter's fixed value, or the middle of its bounds: where a pose fit starts.
fn middle_values(linkage: &Linkage) -> Vec<f64> {
    linkage
        .params
        .iter()
        .map(|p| if p.fixed { p.lower } else { 0.5 * (p.lower + p.upper) })
        .collect()
}

/// A random pose on `linkage`'s dyad branches read back into parameter values within
/// its bounds (the fit starting from `base`), or `None` where the pose cannot be drawn
/// or fitted.
fn fitted_pose(linkage: &Linkage, base: &[f64], rng: &mut crate::rng::Rng, ranges: &PoseRanges) -> Option<Vec<f64>> {
    let mut sampler = PoseSampler {
        lk: linkage,
        rng,
        ranges,
        pose: vec![Vec2::ZERO; linkage.joints.len()],
    };
    if !linkage.steps.iter().all(|s| s.sample_pose(&mut sampler)) {
        return None;
    }
    let pose = sampler.pose;
    let (fitted, values) = linkage.fit_pose(&pose, base).ok()?;
    if fitted.branch_code() != linkage.branch_code() {
        return None;
    }
    let in_bounds = linkage
        .params
        .iter()
        .zip(&values)
        .all(|(p, &v)| v >= p.lower - 1e-9 && v <= p.upper + 1e-9);
    in_bounds.then_some(values)
}

/// Whether `linkage` with `values` assembles at every one of `samples` crank positions
/// with every dyad at least `margin_mm` from a singularity.
fn assembles_well(linkage: &Linkage, values: &[f64], samples: usize, margin_mm: f64) -> bool {
    let Ok(p) = linkage.prepare(values) else { return false };
    // Groups that follow their mode by continuity (triads) must follow the same
    // mode at four times the resolution too: near a turning point a coarse sweep can
    // step onto another assembly and still come round. Their placement is costly,
    // so a 72-position sweep weeds out most candidates first.
    let multimode = linkage.steps.iter().any(|s| s.modes() > 2);
    if multimode && !crate::linkage::sweep::closes_at_every(&p, 72) {
        return false;
    }
    let sw = sweep(&p, samples);
    sw.assembles()
        && sw.min_margin_mm() >= margin_mm
        && (!multimode || crate::linkage::sweep::closes_at_every(&p, 4 * samples))
}

//! What the Assur groups solved by cutting them open at one angle share: the triad and
//! the class IV order-2 group.
//!
//! A kind describes its cut ([`Cut`]): at cut angle φ and on one branch of an inner
//! dyad its joints follow in closed form, and the group closes where one scalar residual
//! f(φ) vanishes. This file finds every assembly by scanning f over a full turn on both
//! branches — sign changes bracketed and bisected, a dip of |f| between samples searched
//! for a pair of close roots, the end of a branch (where the inner dyad stops closing and
//! the branches meet) searched for a root beside it — follows one assembly by Newton
//! continuation from the previous pose, measures the distance to a turning point, and
//! gets velocities and accelerations from the group's distance constraints.

use super::{BatchIo, GroupFailure};
use crate::geom::Vec2;
use crate::linkage::kinematics::Motion;
use crate::linkage::model::JointId;
use std::f64::consts::TAU;

/// Assembly modes a cut group can have (numbered 0 to 5 in scan order): a triad and a
/// four-loop group close in at most six ways.
pub(super) const MODES: usize = 6;

/// The [`super::Group`] mode methods of a cut group, which keeps its mode in a `mode`
/// field.
macro_rules! cut_modes {
    () => {
        fn modes(&self) -> usize {
            super::cut::MODES
        }
        fn mode(&self) -> usize {
            self.mode
        }
        fn set_mode(&mut self, mode: usize) {
            self.mode = mode.min(super::cut::MODES - 1);
        }
    };
}
pub(super) use cut_modes;

/// Refuses a design-file mode past [`MODES`], naming the group (`what`: "a triad").
pub(super) fn check_mode(ctx: &str, what: &str, mode: usize) -> Result<(), crate::linkage::model::ModelError> {
    if mode < MODES {
        Ok(())
    } else {
        Err(crate::linkage::model::invalid(
            ctx,
            format!("{what} has at most {MODES} assembly modes (0 to {})", MODES - 1),
        ))
    }
}

/// Scan points per branch when every assembly is bracketed.
pub(super) const SCAN: usize = 720;
/// Scan points per branch in the relaxed solve synthesis runs on every candidate:
/// coarser, as a pair of roots closer than its step only hides a mode the search then
/// does not take (dips are still searched).
pub(super) const COARSE: usize = 120;

/// One distance constraint of a group: two joints (indices below N are the group's placed
/// joints in order, from N its known joints) and their distance (mm).
pub(super) type Pair = (usize, usize, f64);

/// A group cut open at one angle; `K` known joints, `N` placed joints.
pub(super) trait Cut<const K: usize, const N: usize> {
    /// The placed joints at cut angle `phi` (rad) on inner branch `sign` (±1) and the
    /// residual (mm), zero where the group closes; `None` where the inner dyad does not.
    fn at(&self, a: &[Vec2; K], phi: f64, sign: f64) -> Option<([Vec2; N], f64)>;
    /// Where the scan starts (rad): the order of modes is counted from here.
    fn start(&self, a: &[Vec2; K]) -> f64;
    /// The cut angle (rad) and inner branch of a pose.
    fn cut_of(&self, a: &[Vec2; K], pts: &[Vec2; N]) -> (f64, f64);
    /// Radius (mm) of the circle the cut angle moves the first joint on.
    fn radius(&self) -> f64;
    /// The inner dyad's singularity margin (mm) at cut angle `phi`.
    fn inner_margin(&self, a: &[Vec2; K], phi: f64) -> f64;
    /// Distance constraint `r` of the 2N that define the group.
    fn pair(&self, r: usize) -> Pair;
    /// A distance (mm) across the group, reported when it cannot close.
    fn span(&self, a: &[Vec2; K]) -> f64;
}

/// One assembly: the cut angle, the inner branch and the placed joints.
#[derive(Clone, Copy, Debug)]
pub(super) struct Root<const N: usize> {
    pub phi: f64,
    pub sign: f64,
    pub pts: [Vec2; N],
}

/// The longest constraint (mm): the group's size for tolerances.
fn size<const K: usize, const N: usize>(g: &impl Cut<K, N>) -> f64 {
    (0..2 * N).fold(0.0, |s, r| s.max(g.pair(r).2))
}

fn residual<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K], phi: f64, sign: f64) -> Option<f64> {
    g.at(a, phi, sign).map(|x| x.1)
}

/// A root of `f` between `lo` and `hi` (f(lo) = `flo`, signs differ) by bisection.
fn bisect(f: &impl Fn(f64) -> Option<f64>, mut lo: f64, mut hi: f64, mut flo: f64) -> f64 {
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        match f(mid) {
            Some(0.0) => return mid,
            Some(fm) if (fm < 0.0) == (flo < 0.0) => {
                lo = mid;
                flo = fm;
            }
            Some(_) => hi = mid,
            None => return mid,
        }
        if (hi - lo).abs() < 1e-13 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The point of `[lo, hi]` where `s·f` is smallest, by golden-section search (f
/// undefined counts as +∞).
fn dip(f: &impl Fn(f64) -> Option<f64>, s: f64, mut lo: f64, mut hi: f64) -> (f64, f64) {
    const G: f64 = 0.618_033_988_749_894_8;
    let v = |x: f64| f(x).map_or(f64::INFINITY, |y| s * y);
    let (mut x1, mut x2) = (hi - G * (hi - lo), lo + G * (hi - lo));
    let (mut f1, mut f2) = (v(x1), v(x2));
    for _ in 0..48 {
        if f1 <= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - G * (hi - lo);
            f1 = v(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + G * (hi - lo);
            f2 = v(x2);
        }
    }
    if f1 <= f2 { (x1, f1) } else { (x2, f2) }
}

/// Where a branch ends between `inside` (defined) and `outside` (not), by bisection.
fn edge(f: &impl Fn(f64) -> Option<f64>, mut inside: f64, mut outside: f64) -> (f64, f64) {
    let mut last = f(inside).unwrap_or(0.0);
    for _ in 0..60 {
        let mid = 0.5 * (inside + outside);
        match f(mid) {
            Some(y) => {
                inside = mid;
                last = y;
            }
            None => outside = mid,
        }
        if (outside - inside).abs() < 1e-14 {
            break;
        }
    }
    (inside, last)
}

/// The roots of `f` between two points beside a branch's end: one where the signs
/// differ, two where |f| dips through zero between them, else none.
fn between(f: &impl Fn(f64) -> Option<f64>, (x0, f0): (f64, f64), (x1, f1): (f64, f64)) -> Vec<f64> {
    if f0 == 0.0 || f0 * f1 < 0.0 {
        return vec![bisect(f, x0, x1, f0)];
    }
    let sg = f0.signum();
    let (xm, vm) = dip(f, sg, x0.min(x1), x0.max(x1));
    if vm < 0.0 {
        let (lo, hi) = (x0.min(x1), x0.max(x1));
        let flo = f(lo).unwrap_or(f0);
        vec![bisect(f, lo, xm, flo), bisect(f, xm, hi, vm * sg)]
    } else {
        Vec::new()
    }
}

/// The roots of `f` on one branch from `n` samples starting at `start`, in increasing
/// angle, and the sample with the smallest |f|.
fn branch_roots(f: &impl Fn(f64) -> Option<f64>, start: f64, n: usize) -> (Vec<f64>, (f64, f64)) {
    let step = TAU / n as f64;
    let x = |k: usize| start + step * k as f64;
    let s: Vec<Option<f64>> = (0..n).map(|k| f(x(k))).collect();
    let at = |k: usize| s[k % n];
    let mut out = Vec::new();
    let mut best = (f64::INFINITY, start);
    for k in 0..n {
        let (x0, x1) = (x(k), x(k + 1));
        match (at(k), at(k + 1)) {
            (Some(f0), Some(f1)) => {
                if f0.abs() < best.0 {
                    best = (f0.abs(), x0);
                }
                if f0 == 0.0 || f0 * f1 < 0.0 {
                    out.push(bisect(f, x0, x1, f0));
                } else if let Some(f2) = at(k + 2)
                    && f1 * f2 > 0.0
                    && f1.abs() < f0.abs()
                    && f1.abs() <= f2.abs()
                {
                    // |f| dips at sample k+1 without a sign change: two close roots
                    // may hide between the samples either side.
                    let sg = f1.signum();
                    let (xm, vm) = dip(f, sg, x0, x(k + 2));
                    if vm < 0.0 {
                        out.push(bisect(f, x0, xm, f0));
                        out.push(bisect(f, xm, x(k + 2), vm * sg));
                    }
                }
            }
            (Some(f0), None) => {
                let (xe, fe) = edge(f, x0, x1);
                out.extend(between(f, (x0, f0), (xe, fe)));
            }
            (None, Some(f1)) => {
                let (xe, fe) = edge(f, x1, x0);
                out.extend(between(f, (xe, fe), (x1, f1)));
            }
            (None, None) => {}
        }
    }
    (out, best)
}

/// Every assembly found at `n` cut angles per branch (branch +1 first, each in increasing
/// angle from [`Cut::start`]) and the smallest miss |f| (mm) seen with its joints: how
/// far the group is from closing when it cannot.
pub(super) fn scan<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    a: &[Vec2; K],
    n: usize,
) -> (Vec<Root<N>>, (f64, [Vec2; N])) {
    let start = g.start(a);
    let mut out = Vec::new();
    let mut miss = (f64::INFINITY, [a[0]; N]);
    for sign in [1.0, -1.0] {
        let f = |phi: f64| residual(g, a, phi, sign);
        let (roots, best) = branch_roots(&f, start, n);
        if best.0 < miss.0
            && let Some((p, _)) = g.at(a, best.1, sign)
        {
            miss = (best.0, p);
        }
        out.extend(roots.into_iter().filter_map(|phi| {
            g.at(a, phi, sign).map(|(pts, _)| Root {
                phi,
                sign,
                pts: polish(g, a, pts),
            })
        }));
    }
    (out, miss)
}

/// True when `pts` keep every distance among the placed joints: a pose of this group,
/// so continuity can follow it.
pub(super) fn is_pose<const K: usize, const N: usize>(g: &impl Cut<K, N>, pts: &[Vec2; N]) -> bool {
    pts.iter().all(|p| p.is_finite())
        && (0..2 * N)
            .map(|r| g.pair(r))
            .filter(|p| p.0 < N && p.1 < N)
            .all(|(i, j, l)| ((pts[i] - pts[j]).norm() - l).abs() <= 1e-6 * (1.0 + l))
}

/// The assembly continued from `previous` (a pose at a nearby crank position): Newton's
/// method on the residual from the previous cut angle on the previous branch, accepted
/// when it converges within a small turn and no joint moves farther than `reach` (mm);
/// `None` sends the caller to a shorter step or the full scan.
fn follow<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    a: &[Vec2; K],
    previous: &[Vec2; N],
    reach: f64,
) -> Option<(Root<N>, f64)> {
    let (phi0, sign) = g.cut_of(a, previous);
    let f = |phi: f64| residual(g, a, phi, sign);
    let h = 1e-6;
    let mut phi = phi0;
    // Newton's steps until the angle stops moving (quadratic convergence takes it to
    // rounding), then accepted if the residual vanished.
    for _ in 0..30 {
        let (fp, fm, f0) = (f(phi + h)?, f(phi - h)?, f(phi)?);
        let slope = (fp - fm) / (2.0 * h);
        if slope == 0.0 {
            return None;
        }
        let step = (f0 / slope).clamp(-0.05, 0.05);
        phi -= step;
        if (phi - phi0).abs() > 0.5 {
            return None;
        }
        if step.abs() <= 1e-14 {
            break;
        }
    }
    let (pts, r) = g.at(a, phi, sign)?;
    let near = (0..N).all(|i| (pts[i] - previous[i]).norm() <= reach);
    (r.abs() <= 1e-9 * (1.0 + size(g)) && near).then(|| {
        let pts = polish(g, a, pts);
        (Root { phi, sign, pts }, local_margin(g, a, phi, sign))
    })
}

/// A local singularity margin (mm) at an assembly: the inner dyad's margin, and the
/// distance along the cut circle to where the residual turns (two assemblies meeting),
/// estimated from its slope and curvature, |f′/f″|·r.
fn local_margin<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K], phi: f64, sign: f64) -> f64 {
    let h = 1e-4;
    let f = |x: f64| residual(g, a, x, sign);
    let turn = match (f(phi - h), f(phi), f(phi + h)) {
        (Some(fm), Some(f0), Some(fp)) => {
            let (d1, d2) = ((fp - fm) / (2.0 * h), (fp - 2.0 * f0 + fm) / (h * h));
            if d2.abs() > 0.0 {
                (d1 / d2).abs() * g.radius()
            } else {
                f64::INFINITY
            }
        }
        _ => 0.0,
    };
    turn.min(g.inner_margin(a, phi)).min(4.0 * g.radius())
}

/// Half the distance (mm) from root `k`'s first joint to the nearest other root's: where
/// two assemblies meet the group is at a turning point (capped at two cut radii when it
/// has no other assembly).
fn margin_among<const N: usize>(roots: &[Root<N>], k: usize, radius: f64) -> f64 {
    let me = roots[k].pts[0];
    let gap = (0..roots.len())
        .filter(|&i| i != k)
        .map(|i| (roots[i].pts[0] - me).norm())
        .fold(4.0 * radius, f64::min);
    0.5 * gap
}

/// The root nearest `pts` (sum of squared joint distances).
pub(super) fn nearest<const N: usize>(roots: &[Root<N>], pts: &[Vec2; N]) -> Option<usize> {
    let d = |r: &Root<N>| (0..N).map(|i| (r.pts[i] - pts[i]).norm2()).sum::<f64>();
    (0..roots.len()).min_by(|&x, &y| d(&roots[x]).total_cmp(&d(&roots[y])))
}

/// Singularity margin (mm) of the assembly nearest `pts`.
pub(super) fn margin<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    a: &[Vec2; K],
    pts: &[Vec2; N],
) -> Option<f64> {
    let roots = scan(g, a, SCAN).0;
    let k = nearest(&roots, pts)?;
    Some(margin_among(&roots, k, g.radius()).min(local_margin(g, a, roots[k].phi, roots[k].sign)))
}

/// The assembly to take — continued from the previous pose, else nearest it, else mode
/// `mode` in scan order — and its singularity margin. On failure, the joints where the
/// group comes nearest to closing come with it.
pub(super) fn choose<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    a: &[Vec2; K],
    previous: &[Vec2; N],
    mode: usize,
    n: usize,
) -> Result<(Root<N>, f64), (GroupFailure, [Vec2; N])> {
    let continued = is_pose(g, previous);
    if continued && let Some(found) = follow(g, a, previous, 0.2 * (g.radius() + size(g))) {
        return Ok(found);
    }
    let (roots, miss) = scan(g, a, n);
    let pick = if continued {
        nearest(&roots, previous)
    } else {
        (mode < roots.len()).then_some(mode)
    };
    match pick {
        Some(k) => {
            let r = roots[k];
            Ok((
                r,
                margin_among(&roots, k, g.radius()).min(local_margin(g, a, r.phi, r.sign)),
            ))
        }
        None => Err((
            GroupFailure {
                span_mm: g.span(a),
                margin_mm: if roots.is_empty() { -miss.0 } else { 0.0 },
                singular: false,
            },
            miss.1,
        )),
    }
}

/// The known joints at sample `k` of a batch.
fn known_at<const K: usize>(rows: &[(&[f64], &[f64]); K], k: usize) -> [Vec2; K] {
    std::array::from_fn(|i| Vec2::new(rows[i].0[k], rows[i].1[k]))
}

fn write_sample<const N: usize>(io: &mut BatchIo<'_>, k: usize, pts: &[Vec2; N]) {
    let n = io.n;
    for (i, p) in pts.iter().enumerate() {
        (io.out_x[i * n + k], io.out_y[i * n + k]) = (p.x, p.y);
    }
}

/// How much faster (mm per mm) a group's joints may move than its known joints while it
/// is followed from one sample to the next. Near a turning point the ratio grows without
/// bound: past this the step is halved, and where halving does not help the assembly
/// followed ends there (the linkage would lock) rather than jump to another one.
const MAX_SPEED_RATIO: f64 = 25.0;
/// Slack (a fraction of the group's size) a joint may move beyond the speed ratio in one
/// step: where the known joints barely move (a lever pivoted near one of them) the ratio
/// alone would call a smooth motion a jump.
const SLACK: f64 = 0.005;
/// Halvings of a step before the followed assembly is declared ended (a 64th of it).
const MAX_HALVINGS: u32 = 6;

/// The assembly followed from `previous` (a pose with known joints `a0`) to known joints
/// `a1` along the straight path between them (known joints interpolated): a whole step
/// first, halved where Newton's method does not converge close by (at most
/// [`MAX_HALVINGS`] times), doubled again after a success; `None` when the smallest step
/// fails.
fn walk<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    (a0, a1): (&[Vec2; K], &[Vec2; K]),
    previous: &[Vec2; N],
) -> Option<(Root<N>, f64)> {
    let at = |t: f64| -> [Vec2; K] { std::array::from_fn(|i| a0[i] + t * (a1[i] - a0[i])) };
    let limit = 0.2 * (g.radius() + size(g));
    let smallest = 1.0 / f64::from(1u32 << MAX_HALVINGS);
    let (mut t, mut h) = (0.0f64, 1.0f64);
    let (mut from, mut pts) = (*a0, *previous);
    loop {
        let t1 = (t + h).min(1.0);
        let to = if t1 >= 1.0 { *a1 } else { at(t1) };
        let moved = (0..K).map(|i| (to[i] - from[i]).norm()).fold(0.0, f64::max);
        let reach = (MAX_SPEED_RATIO * moved + SLACK * (g.radius() + size(g))).min(limit);
        match follow(g, &to, &pts, reach) {
            Some(found) if t1 >= 1.0 => return Some(found),
            Some((root, _)) => {
                (t, from, pts) = (t1, to, root.pts);
                h = (2.0 * h).min(1.0);
            }
            None if h <= smallest => return None,
            None => h *= 0.5,
        }
    }
}

/// Sample `k` of a batch: the first by mode, later ones followed from the sample before;
/// where the followed assembly ends, a failure whose margin is minus the distance (mm)
/// to the nearest other assembly, with that assembly's joints (or the nearest miss).
fn batch_sample<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    a: &[Vec2; K],
    before: Option<(&[Vec2; K], &[Vec2; N])>,
    mode: usize,
    n: usize,
) -> Result<(Root<N>, f64), (GroupFailure, [Vec2; N])> {
    let Some((a0, previous)) = before else {
        return choose(g, a, &[Vec2::new(f64::NAN, f64::NAN); N], mode, n);
    };
    if is_pose(g, previous)
        && let Some(found) = walk(g, (a0, a), previous)
    {
        return Ok(found);
    }
    let (roots, miss) = scan(g, a, n);
    // With other assemblies left, the one followed has met one of them and ended: a
    // turning point (singular); with none, the group cannot close at all.
    let (margin, pts, singular) = match nearest(&roots, previous) {
        Some(k) => {
            let jump = (0..N)
                .map(|i| (roots[k].pts[i] - previous[i]).norm())
                .fold(0.0, f64::max);
            (-jump, roots[k].pts, true)
        }
        None => (-miss.0, miss.1, false),
    };
    Err((
        GroupFailure {
            span_mm: g.span(a),
            margin_mm: margin,
            singular,
        },
        pts,
    ))
}

/// Places the group's `joints` in `pos` from its `known` joints there: followed from
/// `before` (the whole pose at a nearby crank position) where that is a pose of the
/// group, else continued from the joints' previous positions in `pos`, else by mode.
pub(super) fn place<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    (joints, known): (&[JointId; N], &[JointId; K]),
    mode: usize,
    pos: &mut [Vec2],
    before: Option<&[Vec2]>,
) -> Result<(), GroupFailure> {
    let a = known.map(|j| pos[j]);
    let previous = joints.map(|j| pos[j]);
    let pts = match before {
        Some(b) => {
            let a0 = known.map(|j| b[j]);
            let from = (a0.iter().all(|p| p.is_finite()) && is_pose(g, &previous)).then_some((&a0, &previous));
            batch_sample(g, &a, from, mode, SCAN).map_err(|e| e.0)?.0.pts
        }
        None => choose(g, &a, &previous, mode, SCAN).map_err(|e| e.0)?.0.pts,
    };
    for (j, p) in joints.iter().zip(pts) {
        pos[*j] = p;
    }
    Ok(())
}

/// A group's joints' positions, velocities and accelerations at one instant: the known
/// ones (`a`, `va`, `aa`) and the placed ones (`p`, `v`, `acc`), in mm, mm/s, mm/s².
pub(super) struct JointRates<const K: usize, const N: usize> {
    pub a: [Vec2; K],
    pub va: [Vec2; K],
    pub aa: [Vec2; K],
    pub p: [Vec2; N],
    pub v: [Vec2; N],
    pub acc: [Vec2; N],
}

/// The placed joints' velocities and accelerations written into `m` (see [`rates`]),
/// returned with the known joints' for the links' rates; a singular failure when the
/// constraints do not fix them.
pub(super) fn joint_rates<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    (joints, known): (&[JointId; N], &[JointId; K]),
    m: &mut Motion,
) -> Result<JointRates<K, N>, GroupFailure> {
    let p = joints.map(|j| m.pos[j]);
    let (a, va, aa) = (
        known.map(|j| m.pos[j]),
        known.map(|j| m.vel[j]),
        known.map(|j| m.acc[j]),
    );
    let (v, acc) = rates(g, &p, (&a, &va, &aa)).ok_or(GroupFailure {
        span_mm: g.span(&a),
        margin_mm: 0.0,
        singular: true,
    })?;
    for i in 0..N {
        (m.vel[joints[i]], m.acc[joints[i]]) = (v[i], acc[i]);
    }
    Ok(JointRates { a, va, aa, p, v, acc })
}

/// Every sample of a batch, each followed from the last; the failure names the sample.
pub(super) fn place_batch<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    known: [JointId; K],
    mode: usize,
    io: &mut BatchIo<'_>,
) -> Result<(), (usize, GroupFailure)> {
    let rows = known.map(|j| io.known(j));
    let mut before: Option<([Vec2; K], [Vec2; N])> = None;
    for k in 0..io.n {
        let a = known_at(&rows, k);
        let (root, _) = batch_sample(g, &a, before.as_ref().map(|(x, y)| (x, y)), mode, SCAN).map_err(|e| (k, e.0))?;
        write_sample(io, k, &root.pts);
        before = Some((a, root.pts));
    }
    Ok(())
}

/// Every sample of a batch without failing (a sample where the group cannot close, or
/// where the assembly followed ends, takes the joints of its nearest miss or nearest
/// other assembly); returns the smallest margin (mm), negative at such a sample or when
/// the group, followed past the last sample, does not come back to the first sample's
/// assembly (a cycle would need two turns).
pub(super) fn place_batch_relaxed<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    known: [JointId; K],
    mode: usize,
    io: &mut BatchIo<'_>,
) -> f64 {
    let rows = known.map(|j| io.known(j));
    let n = io.n;
    let mut before: Option<([Vec2; K], [Vec2; N])> = None;
    let mut worst = f64::INFINITY;
    for k in 0..n {
        let a = known_at(&rows, k);
        let (pts, m) = match batch_sample(g, &a, before.as_ref().map(|(x, y)| (x, y)), mode, COARSE) {
            Ok((r, m)) => (r.pts, m),
            Err((f, near)) => (near, f.margin_mm),
        };
        worst = worst.min(m);
        write_sample(io, k, &pts);
        before = Some((a, pts));
    }
    if n >= 2
        && let Some((a_last, last)) = before
    {
        let first: [Vec2; N] = std::array::from_fn(|i| Vec2::new(io.out_x[i * n], io.out_y[i * n]));
        let a0 = known_at(&rows, 0);
        let again = match batch_sample(g, &a0, Some((&a_last, &last)), mode, COARSE) {
            Ok((r, _)) => r.pts,
            Err((_, near)) => near,
        };
        let jump = (0..N).map(|i| (again[i] - first[i]).norm()).fold(0.0, f64::max);
        if jump > 1e-6 * (1.0 + g.radius() + size(g)) {
            worst = worst.min(-jump);
        }
    }
    worst
}

/// Velocities and accelerations (mm/s, mm/s²) of the placed joints from the group's
/// distance constraints: each pair keeps (pᵢ − pⱼ)·(vᵢ − vⱼ) = 0 and its derivative, one
/// 2N×2N linear solve each; `None` when the group is singular. `p` are the placed
/// joints, `a`, `va`, `aa` the known joints' positions, velocities and accelerations.
pub(super) fn rates<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    p: &[Vec2; N],
    (a, va, aa): (&[Vec2; K], &[Vec2; K], &[Vec2; K]),
) -> Option<([Vec2; N], [Vec2; N])> {
    let d = 2 * N;
    let pairs: [(usize, usize); 8] = std::array::from_fn(|r| if r < d { (g.pair(r).0, g.pair(r).1) } else { (0, 0) });
    let pos = |i: usize| if i < N { p[i] } else { a[i - N] };
    let m = jacobian(g, p, a);
    // The known joints' terms move to the right-hand side; `extra` adds −|vᵢ − vⱼ|².
    let rhs = |known: &[Vec2; K], extra: &dyn Fn(usize, usize) -> f64| {
        let mut b = [0.0; 8];
        for (r, &(i, j)) in pairs.iter().enumerate().take(d) {
            let v = pos(i) - pos(j);
            let term = |k: usize, s: f64| if k >= N { -s * v.dot(known[k - N]) } else { 0.0 };
            b[r] = term(i, 1.0) + term(j, -1.0) + extra(i, j);
        }
        b
    };
    let scale = size(g).powi(2);
    let vel = solve(m, rhs(va, &|_, _| 0.0), d, scale)?;
    let v: [Vec2; N] = std::array::from_fn(|i| Vec2::new(vel[2 * i], vel[2 * i + 1]));
    let speed = |i: usize| if i < N { v[i] } else { va[i - N] };
    let acc = solve(m, rhs(aa, &|i, j| -(speed(i) - speed(j)).norm2()), d, scale)?;
    Some((v, std::array::from_fn(|i| Vec2::new(acc[2 * i], acc[2 * i + 1]))))
}

/// Half the Jacobian of the squared distance constraints with respect to the placed
/// joints' coordinates: row r holds ±(pᵢ − pⱼ) at the columns of the placed joints of
/// pair r.
fn jacobian<const K: usize, const N: usize>(g: &impl Cut<K, N>, p: &[Vec2; N], a: &[Vec2; K]) -> [[f64; 8]; 8] {
    let pos = |i: usize| if i < N { p[i] } else { a[i - N] };
    let mut m = [[0.0; 8]; 8];
    for (r, row) in m.iter_mut().enumerate().take(2 * N) {
        let (i, j, _) = g.pair(r);
        let v = pos(i) - pos(j);
        for (k, s) in [(i, 1.0), (j, -1.0)] {
            if k < N {
                (row[2 * k], row[2 * k + 1]) = (s * v.x, s * v.y);
            }
        }
    }
    m
}

/// An assembly refined by Newton's method on all 2N distance constraints, so its
/// accuracy is the mechanism's own rather than the cut's (a cut near its inner dyad's
/// turning point amplifies the rounding in the cut angle). Two steps from a bisected
/// root reach rounding; the unrefined joints are kept if a step is singular.
fn polish<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K], mut p: [Vec2; N]) -> [Vec2; N] {
    let scale = size(g).powi(2);
    for _ in 0..2 {
        let pos = |i: usize| if i < N { p[i] } else { a[i - N] };
        let mut b = [0.0; 8];
        for (r, x) in b.iter_mut().enumerate().take(2 * N) {
            let (i, j, l) = g.pair(r);
            *x = -0.5 * ((pos(i) - pos(j)).norm2() - l * l);
        }
        let Some(dx) = solve(jacobian(g, &p, a), b, 2 * N, scale) else {
            return p;
        };
        for (i, q) in p.iter_mut().enumerate() {
            *q += Vec2::new(dx[2 * i], dx[2 * i + 1]);
        }
    }
    p
}

/// Solves the leading `d`×`d` block of `m·x = b` by Gaussian elimination with partial
/// pivoting; `None` when singular relative to `scale`.
fn solve(mut m: [[f64; 8]; 8], mut b: [f64; 8], d: usize, scale: f64) -> Option<[f64; 8]> {
    for col in 0..d {
        let piv = (col..d).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[piv][col].abs() <= 1e-12 * scale {
            return None;
        }
        m.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..d {
            let f = m[r][col] / m[col][col];
            for k in col..d {
                m[r][k] -= f * m[col][k];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; 8];
    for r in (0..d).rev() {
        let s: f64 = (r + 1..d).map(|k| m[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / m[r][r];
    }
    Some(x)
}

/// Angular velocity and acceleration (rad/s, rad/s²) of a link from two of its joints'
/// positions, velocities and accelerations.
pub(super) fn link_rates(p: (Vec2, Vec2), v: (Vec2, Vec2), acc: (Vec2, Vec2)) -> (f64, f64) {
    let r = p.1 - p.0;
    let n2 = r.norm2();
    (r.cross(v.1 - v.0) / n2, r.cross(acc.1 - acc.0) / n2)
}

/// The inner dyad: the joint at distance `l_from` from `from` and `l_known` from `known`,
/// on side `sign` of from→known; `None` when the two circles do not meet.
pub(super) fn inner_dyad(from: Vec2, known: Vec2, l_from: f64, l_known: f64, sign: f64) -> Option<Vec2> {
    let d = known - from;
    let dd = d.norm2();
    let lambda = 0.5 + 0.5 * (l_from * l_from - l_known * l_known) / dd;
    let h2 = l_from * l_from / dd - lambda * lambda;
    (h2 >= 0.0 && dd > 0.0).then(|| from + lambda * d + (sign * h2.sqrt()) * d.perp())
}

/// The inner dyad's margin (mm): how far the distance |from − known| is from the two
/// circles' touching.
pub(super) fn inner_dyad_margin(from: Vec2, known: Vec2, l_from: f64, l_known: f64) -> f64 {
    let d = (known - from).norm();
    (d - (l_from - l_known).abs()).min(l_from + l_known - d)
}

//! What the Assur groups solved by cutting them open at one angle share: the triad and
//! the class IV order-2 group.
//!
//! A kind describes its cut ([`Cut`]): at cut angle φ and on one branch of an inner
//! dyad its joints follow in closed form, and the group closes where one scalar residual
//! f(φ) vanishes. This file finds every assembly by scanning f over a full turn on both
//! branches — sign changes bracketed and refined, a dip of |f| between samples searched
//! for a pair of close roots, the end of a branch (where the inner dyad stops closing and
//! the branches meet, found in closed form) searched for a root beside it — follows one
//! assembly by secant continuation from the previous pose, measures the distance to a
//! turning point, and gets velocities and accelerations from the group's distance
//! constraints.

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

/// The inner dyad of a cut group: the cut angle turns its first joint on a circle
/// (`center`, `radius`, mm) and the dyad joins it to the known joint `known` by two
/// links (`l_from` from the turned joint, `l_known` from `known`, mm).
#[derive(Clone, Copy, Debug)]
pub(super) struct Inner {
    pub center: Vec2,
    pub radius: f64,
    pub known: Vec2,
    pub l_from: f64,
    pub l_known: f64,
}

/// A group cut open at one angle; `K` known joints, `N` placed joints.
pub(super) trait Cut<const K: usize, const N: usize> {
    /// The placed joints where the cut direction is the unit vector `u` (the cut angle's
    /// cosine and sine), on inner branch `sign` (±1), and the residual (mm), zero where
    /// the group closes; `None` where the inner dyad ([`Cut::inner`]) does not close.
    fn at_dir(&self, a: &[Vec2; K], u: Vec2, sign: f64) -> Option<([Vec2; N], f64)>;
    /// [`Cut::at_dir`] at cut angle `phi` (rad).
    fn at(&self, a: &[Vec2; K], phi: f64, sign: f64) -> Option<([Vec2; N], f64)> {
        self.at_dir(a, Vec2::from_angle(phi), sign)
    }
    /// Where the scan starts (rad): the order of modes is counted from here.
    fn start(&self, a: &[Vec2; K]) -> f64;
    /// The cut angle (rad) and inner branch of a pose.
    fn cut_of(&self, a: &[Vec2; K], pts: &[Vec2; N]) -> (f64, f64);
    /// Radius (mm) of the circle the cut angle moves the first joint on.
    fn radius(&self) -> f64;
    /// The inner dyad [`Cut::at_dir`] solves.
    fn inner(&self, a: &[Vec2; K]) -> Inner;
    /// Distance constraint `r` of the 2N that define the group.
    fn pair(&self, r: usize) -> Pair;
    /// A distance (mm) across the group, reported when it cannot close.
    fn span(&self, a: &[Vec2; K]) -> f64;
}

impl Inner {
    /// The singularity margin (mm) at cut direction `u`: how far the turned joint's
    /// distance to the known one is from where the two circles touch.
    fn margin(&self, u: Vec2) -> f64 {
        inner_dyad_margin(self.center + self.radius * u, self.known, self.l_from, self.l_known)
    }

    /// The cut angles (rad, in no order) where the inner dyad's two circles touch — the
    /// ends of its branches: where the turned joint's distance d to the known joint is
    /// l_from + l_known or |l_from − l_known|, d² = D² + r² + 2rD·cos(φ − θ) with D, θ
    /// the known-to-centre vector's length and angle.
    fn ends(&self) -> Vec<f64> {
        let w = self.center - self.known;
        let (dd, r) = (w.norm(), self.radius);
        let mut out = Vec::new();
        if dd <= 0.0 || r <= 0.0 {
            return out;
        }
        let theta = w.angle();
        for t in [self.l_from + self.l_known, (self.l_from - self.l_known).abs()] {
            let c = (t * t - dd * dd - r * r) / (2.0 * r * dd);
            if c.abs() <= 1.0 {
                let g = c.acos();
                out.extend([theta + g, theta - g]);
            }
        }
        out
    }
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

/// A root of `f` between `lo` and `hi`, where its values `flo` and `fhi` differ in sign
/// (or one is zero), by the Illinois variant of false position: bracketing like
/// bisection, converging superlinearly; an undefined value ends the search there.
fn bracketed_root(
    f: &impl Fn(f64) -> Option<f64>,
    (mut lo, mut flo): (f64, f64),
    (mut hi, mut fhi): (f64, f64),
) -> f64 {
    if flo == 0.0 {
        return lo;
    }
    if fhi == 0.0 {
        return hi;
    }
    // Which end moved last: the other end's value is halved when the same end moves
    // twice in a row, so neither end can stall.
    let mut moved = 0i8;
    // No step is measured before the first point (NaN compares false).
    let mut x = f64::NAN;
    for _ in 0..100 {
        let mut next = (lo * fhi - hi * flo) / (fhi - flo);
        if !(next > lo.min(hi) && next < lo.max(hi)) {
            next = 0.5 * (lo + hi);
        }
        let step = (next - x).abs();
        x = next;
        let Some(fx) = f(x) else { return x };
        if fx == 0.0 {
            return x;
        }
        if (fx < 0.0) == (fhi < 0.0) {
            (hi, fhi) = (x, fx);
            if moved == -1 {
                flo *= 0.5;
            }
            moved = -1;
        } else {
            (lo, flo) = (x, fx);
            if moved == 1 {
                fhi *= 0.5;
            }
            moved = 1;
        }
        if (hi - lo).abs() < 1e-13 || step < 1e-15 {
            break;
        }
    }
    x
}

/// The point of `[lo, hi]` where `s·f` is smallest (f undefined counts as +∞), by
/// Brent's method — golden section steps with parabolic ones where the parabola through
/// the best three points is trusted — from `first` (a point inside and its s·f). It
/// returns as soon as s·f < 0 is seen: callers only need a point where f changed sign.
fn dip(f: &impl Fn(f64) -> Option<f64>, s: f64, (mut lo, mut hi): (f64, f64), first: Option<(f64, f64)>) -> (f64, f64) {
    const C: f64 = 0.381_966_011_250_105_1;
    // About the square root of the rounding: a minimum's place is no better defined.
    const TOL: f64 = 1e-9;
    let v = |x: f64| f(x).map_or(f64::INFINITY, |y| s * y);
    let (mut x, mut fx) = first.unwrap_or_else(|| {
        let x = lo + C * (hi - lo);
        (x, v(x))
    });
    let ((mut w, mut fw), (mut u2, mut fu2)) = ((x, fx), (x, fx));
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if fx < 0.0 || (x - mid).abs() <= 2.0 * TOL - 0.5 * (hi - lo) {
            break;
        }
        let golden = |x: f64| if x >= mid { lo - x } else { hi - x };
        let previous = e;
        e = d;
        // The parabola's vertex relative to x: p/q.
        let r = (x - w) * (fx - fu2);
        let q = (x - u2) * (fx - fw);
        let (mut p, mut q) = ((x - u2) * q - (x - w) * r, 2.0 * (q - r));
        if q > 0.0 {
            p = -p;
        }
        q = q.abs();
        if previous.abs() > TOL && p.abs() < (0.5 * q * previous).abs() && p > q * (lo - x) && p < q * (hi - x) {
            d = p / q;
            if x + d - lo < 2.0 * TOL || hi - (x + d) < 2.0 * TOL {
                d = TOL.copysign(mid - x);
            }
        } else {
            e = golden(x);
            d = C * e;
        }
        let u = x + if d.abs() >= TOL { d } else { TOL.copysign(d) };
        let fu = v(u);
        if fu <= fx {
            if u < x {
                hi = x;
            } else {
                lo = x;
            }
            ((u2, fu2), (w, fw), (x, fx)) = ((w, fw), (x, fx), (u, fu));
        } else {
            if u < x {
                lo = u;
            } else {
                hi = u;
            }
            if fu <= fw || w == x {
                ((u2, fu2), (w, fw)) = ((w, fw), (u, fu));
            } else if fu <= fu2 || u2 == x || u2 == w {
                (u2, fu2) = (u, fu);
            }
        }
    }
    (x, fx)
}

/// Where a branch ends between `inside` (defined) and `outside` (not): the end of the
/// inner dyad's branch among `ends` (see [`Inner::ends`]) nearest `inside`, moved
/// inside by rounding if need be; by bisection if none of them is found there.
fn edge(f: &impl Fn(f64) -> Option<f64>, ends: &[f64], inside: f64, outside: f64) -> (f64, f64) {
    let (lo, hi) = (inside.min(outside), inside.max(outside));
    let mut best: Option<f64> = None;
    for &e in ends {
        let x = lo + (e - lo).rem_euclid(TAU);
        if x <= hi && best.is_none_or(|b| (x - inside).abs() < (b - inside).abs()) {
            best = Some(x);
        }
    }
    if let Some(x) = best {
        for t in [0.0, 1e-12, 1e-9, 1e-6] {
            let y = x + t * (inside - x);
            if let Some(v) = f(y) {
                return (y, v);
            }
        }
    }
    edge_by_bisection(f, inside, outside)
}

fn edge_by_bisection(f: &impl Fn(f64) -> Option<f64>, mut inside: f64, mut outside: f64) -> (f64, f64) {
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
        return vec![bracketed_root(f, (x0, f0), (x1, f1))];
    }
    let sg = f0.signum();
    let ((lo, flo), (hi, fhi)) = if x0 <= x1 {
        ((x0, f0), (x1, f1))
    } else {
        ((x1, f1), (x0, f0))
    };
    let (xm, vm) = dip(f, sg, (lo, hi), None);
    if vm < 0.0 {
        vec![
            bracketed_root(f, (lo, flo), (xm, vm * sg)),
            bracketed_root(f, (xm, vm * sg), (hi, fhi)),
        ]
    } else {
        Vec::new()
    }
}

/// The roots of `f` on one branch from its values `s` at `s.len()` cut angles evenly
/// spaced from `start`, in increasing angle, and the sample with the smallest |f|;
/// `ends` are the inner dyad's branch ends.
fn branch_roots(
    f: &impl Fn(f64) -> Option<f64>,
    start: f64,
    s: &[Option<f64>],
    ends: &[f64],
) -> (Vec<f64>, (f64, f64)) {
    let n = s.len();
    let step = TAU / n as f64;
    let x = |k: usize| start + step * k as f64;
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
                    out.push(bracketed_root(f, (x0, f0), (x1, f1)));
                } else if let Some(f2) = at(k + 2)
                    && f1 * f2 > 0.0
                    && f1.abs() < f0.abs()
                    && f1.abs() <= f2.abs()
                {
                    // |f| dips at sample k+1 without a sign change: two close roots
                    // may hide between the samples either side.
                    let sg = f1.signum();
                    let (xm, vm) = dip(f, sg, (x0, x(k + 2)), Some((x1, sg * f1)));
                    if vm < 0.0 {
                        out.push(bracketed_root(f, (x0, f0), (xm, vm * sg)));
                        out.push(bracketed_root(f, (xm, vm * sg), (x(k + 2), f2)));
                    }
                }
            }
            (Some(f0), None) => {
                let (xe, fe) = edge(f, ends, x0, x1);
                out.extend(between(f, (x0, f0), (xe, fe)));
            }
            (None, Some(f1)) => {
                let (xe, fe) = edge(f, ends, x1, x0);
                out.extend(between(f, (xe, fe), (x1, f1)));
            }
            (None, None) => {}
        }
    }
    (out, best)
}

/// The unit vectors of `n` cut angles evenly spaced from `start` (rad): each the one
/// before turned by a step, exact again every 16 steps so rounding cannot build up.
fn grid_dirs(start: f64, n: usize) -> Vec<Vec2> {
    let step = TAU / n as f64;
    let (s, c) = step.sin_cos();
    let mut u = Vec2::from_angle(start);
    (0..n)
        .map(|k| {
            if k % 16 == 0 {
                u = Vec2::from_angle(start + step * k as f64);
            }
            let here = u;
            u = u.rotate_cs(c, s);
            here
        })
        .collect()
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
    let ends = g.inner(a).ends();
    let dirs = grid_dirs(start, n);
    let mut out = Vec::new();
    let mut miss = (f64::INFINITY, [a[0]; N]);
    for sign in [1.0, -1.0] {
        let f = |phi: f64| residual(g, a, phi, sign);
        let samples: Vec<Option<f64>> = dirs.iter().map(|&u| g.at_dir(a, u, sign).map(|x| x.1)).collect();
        let (roots, best) = branch_roots(&f, start, &samples, &ends);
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

/// The assembly continued from `previous` (a pose at a nearby crank position): secant
/// steps on the residual from the previous cut angle on the previous branch, accepted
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
    let done = 1e-13 * (1.0 + size(g));
    // A forward-difference Newton step, then secant steps (superlinear, one residual
    // each) until the residual is at rounding or the angle stops moving: the other
    // constraints hold by construction, so the joints need no polish. (Near the inner
    // dyad's turning point rounding may keep the residual above that, within the
    // acceptance tolerance below.)
    let (mut x0, mut f0) = (phi0, f(phi0)?);
    // The first probe on the side where the branch goes on (a pose beside its end).
    let (mut phi, mut f1) = match f(phi0 + 1e-6) {
        Some(v) => (phi0 + 1e-6, v),
        None => (phi0 - 1e-6, f(phi0 - 1e-6)?),
    };
    for _ in 0..30 {
        if f1.abs() <= done {
            break;
        }
        let slope = (f1 - f0) / (phi - x0);
        if slope == 0.0 || !slope.is_finite() {
            return None;
        }
        let step = (f1 / slope).clamp(-0.05, 0.05);
        (x0, f0) = (phi, f1);
        phi -= step;
        if (phi - phi0).abs() > 0.5 {
            return None;
        }
        f1 = f(phi)?;
        if step.abs() <= 1e-15 {
            break;
        }
    }
    let (pts, r) = g.at(a, phi, sign)?;
    let near = (0..N).all(|i| (pts[i] - previous[i]).norm() <= reach);
    (r.abs() <= 1e-9 * (1.0 + size(g)) && near).then(|| (Root { phi, sign, pts }, local_margin(g, a, phi, sign)))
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
    turn.min(g.inner(a).margin(Vec2::from_angle(phi))).min(4.0 * g.radius())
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

/// Singularity margin (mm) of the assembly nearest `pts`, among the assemblies a scan at
/// [`COARSE`] cut angles finds (dips searched) — at [`SCAN`] where that scan does not
/// find the pose's own assembly.
pub(super) fn margin<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    a: &[Vec2; K],
    pts: &[Vec2; N],
) -> Option<f64> {
    let close =
        |roots: &[Root<N>], k: usize| (0..N).all(|i| (roots[k].pts[i] - pts[i]).norm() <= 1e-6 * (1.0 + size(g)));
    let mut roots = scan(g, a, COARSE).0;
    if nearest(&roots, pts).is_none_or(|k| !close(&roots, k)) {
        // The pose's own assembly not among them (a close pair the coarse scan missed):
        // the fine scan.
        roots = scan(g, a, SCAN).0;
    }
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
/// first, halved where the secant steps do not converge close by (at most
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

/// Cut angles per branch of the quick look [`skim`] takes at a sample of a relaxed batch
/// while the group cannot close.
const SKIM: usize = 24;
/// In a run of samples of a relaxed batch where the group cannot close, every this many
/// samples get the full scan however the quick look turns out, so an assembly that
/// reappears where the look cannot see it is found within this many samples.
const RESCAN: usize = 8;

/// A quick look at whether the group can close: the residual at [`SKIM`] cut angles per
/// branch and at the ends of the inner dyad's branches. `None` when it may close — the
/// residual changes sign on a stretch where the inner dyad closes (both branches
/// together where it has ends, as they meet there) or between a sample and the branch
/// end beside it, a minimum of |f| refined by a parabola reaches zero, a stretch where
/// the inner dyad closes is too short to hold a sample, or no sample is defined; else
/// how far it misses (mm, estimated) and the joints there.
fn skim<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K]) -> Option<(f64, [Vec2; N])> {
    let (start, step) = (g.start(a), TAU / SKIM as f64);
    let inner = g.inner(a);
    let ends = inner.ends();
    if short_stretch(&inner, &ends, step) {
        return None;
    }
    let dirs = grid_dirs(start, SKIM);
    let glued = !ends.is_empty();
    let branch = |sign: f64| -> Vec<Option<([Vec2; N], f64)>> { dirs.iter().map(|&u| g.at_dir(a, u, sign)).collect() };
    let s = [branch(1.0), branch(-1.0)];
    let f = |b: usize, k: usize| s[b][k % SKIM].as_ref().map(|x| x.1);
    let x = |k: usize| start + step * k as f64;
    let mut best = (f64::INFINITY, [a[0]; N]);
    for (b, sign) in [(0, 1.0), (1, -1.0)] {
        for k in 0..SKIM {
            let Some(f0) = f(b, k) else { continue };
            // A sign change to the next sample, or (glued) to the other branch anywhere
            // on this stretch: the other branch's sample here stands for the stretch.
            let other = if glued { f(1 - b, k) } else { None };
            if f0 == 0.0 || f(b, k + 1).is_some_and(|f1| f0 * f1 < 0.0) || other.is_some_and(|f1| f0 * f1 < 0.0) {
                return None;
            }
            let mut candidates = Vec::new();
            match (f(b, k + SKIM - 1), f(b, k + 1)) {
                (Some(fa), Some(fc)) => candidates.push((
                    crate::linkage::kinematics::parabola_min(fa.abs(), f0.abs(), fc.abs()),
                    s[b][k].map(|q| q.0),
                )),
                (before, after) => {
                    candidates.push((f0.abs(), s[b][k].map(|q| q.0)));
                    // Beside a branch end: the residual there, where both branches meet.
                    let r = |phi: f64| residual(g, a, phi, sign);
                    for (gone, outside) in [(before.is_none(), x(k) - step), (after.is_none(), x(k + 1))] {
                        if gone {
                            let (xe, fe) = edge(&r, &ends, x(k), outside);
                            if fe == 0.0 || fe * f0 < 0.0 {
                                return None;
                            }
                            candidates.push((fe.abs(), g.at(a, xe, sign).map(|q| q.0)));
                        }
                    }
                }
            }
            for (miss, pts) in candidates {
                if miss <= 0.0 {
                    return None;
                }
                if miss < best.0
                    && let Some(pts) = pts
                {
                    best = (miss, pts);
                }
            }
        }
    }
    best.0.is_finite().then_some(best)
}

/// True when the inner dyad closes on a stretch of cut angles shorter than `step` (rad)
/// between two of its branch ends: a grid of that step may have no sample there.
fn short_stretch(inner: &Inner, ends: &[f64], step: f64) -> bool {
    let mut e: Vec<f64> = ends.iter().map(|x| x.rem_euclid(TAU)).collect();
    e.sort_by(f64::total_cmp);
    (0..e.len()).any(|i| {
        let (lo, hi) = (e[i], if i + 1 < e.len() { e[i + 1] } else { e[0] + TAU });
        hi - lo < step && inner.margin(Vec2::from_angle(0.5 * (lo + hi))) >= 0.0
    })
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
/// assembly (a cycle would need two turns). Where the group could not close at the
/// sample before, a quick look ([`skim`]) stands for the scan unless it sees that the
/// group may close, and every [`RESCAN`]th sample of such a run is scanned anyway; the
/// miss it measures is a parabola's estimate from its coarser samples, so in such a run
/// the margin can step between looked and scanned samples.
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
    // Samples in a row, up to this one, where the group could not close at all.
    let mut apart = 0usize;
    for k in 0..n {
        let a = known_at(&rows, k);
        let looked = (!apart.is_multiple_of(RESCAN)).then(|| skim(g, &a)).flatten();
        let (pts, m, closes) = match looked {
            Some((miss, pts)) => (pts, -miss, false),
            None => match batch_sample(g, &a, before.as_ref().map(|(x, y)| (x, y)), mode, COARSE) {
                Ok((r, m)) => (r.pts, m, true),
                // Other assemblies (singular), or no mode of that number: it closes.
                Err((f, near)) => (near, f.margin_mm, f.singular || f.margin_mm >= 0.0),
            },
        };
        apart = if closes { 0 } else { apart + 1 };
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
/// turning point amplifies the rounding in the cut angle). Two steps from a bracketed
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift) for the random inner dyads.
    fn rand(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Against a brute-force walk of a fine grid: every place where the inner dyad
    /// starts or stops closing is within a grid step of one of the computed ends, and at
    /// every end the two circles touch.
    #[test]
    fn the_inner_dyads_branch_ends_are_where_it_starts_and_stops_closing() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut transitions = 0;
        for _ in 0..500 {
            let mut r = || rand(&mut s);
            let inner = Inner {
                center: Vec2::new(200.0 * r() - 100.0, 200.0 * r() - 100.0),
                radius: 10.0 + 90.0 * r(),
                known: Vec2::new(200.0 * r() - 100.0, 200.0 * r() - 100.0),
                l_from: 10.0 + 120.0 * r(),
                l_known: 10.0 + 120.0 * r(),
            };
            let ends = inner.ends();
            let closes = |phi: f64| {
                let p = inner.center + inner.radius * Vec2::from_angle(phi);
                inner_dyad(p, inner.known, inner.l_from, inner.l_known, 1.0).is_some()
            };
            for &e in &ends {
                let d = (inner.center + inner.radius * Vec2::from_angle(e) - inner.known).norm();
                let touch = [inner.l_from + inner.l_known, (inner.l_from - inner.l_known).abs()];
                assert!(
                    touch.iter().any(|t| (d - t).abs() < 1e-9 * (1.0 + t)),
                    "{inner:?}: end {e}"
                );
            }
            let n = 20_000;
            let step = TAU / n as f64;
            for k in 0..n {
                let (x0, x1) = (step * k as f64, step * (k + 1) as f64);
                if closes(x0) != closes(x1) {
                    transitions += 1;
                    let near = ends.iter().any(|&e| {
                        let x = x0 + (e - x0).rem_euclid(TAU);
                        x <= x1 + 1e-12 || (x - TAU - x0).abs() < 1e-12
                    });
                    assert!(near, "{inner:?}: closing changes in [{x0}, {x1}], ends {ends:?}");
                }
            }
        }
        assert!(transitions > 200, "only {transitions} transitions seen");
    }
}

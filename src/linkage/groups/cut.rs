//! What the Assur groups solved by cutting them open at one angle share: the triad and
//! the class IV order-2 group.
//!
//! A kind describes its cut ([`Cut`]): at cut angle φ and on one branch of an inner
//! dyad its joints follow in closed form, and the group closes where one scalar residual
//! f(φ) vanishes. This file finds every assembly by scanning f over a full turn on both
//! branches — sign changes bracketed and refined, a dip of |f| between samples searched
//! for a pair of close roots, the end of a branch (where the inner dyad stops closing and
//! the branches meet, found in closed form) searched for a root beside it — follows one
//! assembly by continuation from the previous pose (secant and inverse quadratic steps),
//! measures the distance to a turning point, and gets velocities and accelerations from
//! the group's distance constraints.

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

/// Scan points per branch when every assembly is bracketed (the residual is computed at
/// all of them only where the [`COARSE`] grid leaves doubt: see [`fine_samples`]).
pub(super) const SCAN: usize = 720;
/// Scan points per branch in the relaxed solve synthesis runs on every candidate:
/// coarser, as a pair of roots closer than its step only hides a mode the search then
/// does not take (dips are still searched).
pub(super) const COARSE: usize = 120;

/// Whether a placement measures the singularity margin of the assembly it takes
/// (relaxed batches, for constraints) or only places the joints (strict placement,
/// whose margin nobody reads; [`Margin::Skip`] gives an infinite one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Margin {
    Measure,
    Skip,
}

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
    /// [`Cut::at_dir`] on both inner branches (+1, then −1) at once; a kind whose inner
    /// dyad can share its work between the branches overrides this.
    fn at_dir_both(&self, a: &[Vec2; K], u: Vec2) -> [Option<([Vec2; N], f64)>; 2] {
        [self.at_dir(a, u, 1.0), self.at_dir(a, u, -1.0)]
    }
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
    /// The constraints (indices into [`Cut::pair`]) that are two-force members: binary
    /// links, which carry force only along the line between their joints (the sides of
    /// a ternary link are not: see [`transmission`]); the general form's, in tests.
    #[cfg(test)]
    fn members(&self) -> &'static [usize];
    /// The group's transmission index at placed joints `p` ([`super::Group::transmission`];
    /// `None` where `p` is no pose of the group).
    fn transmission_index(&self, a: &[Vec2; K], p: &[Vec2; N]) -> Option<f64>;
    /// A distance (mm) across the group, reported when it cannot close.
    fn span(&self, a: &[Vec2; K]) -> f64;
}

impl Inner {
    /// The singularity margin (mm) at cut direction `u`: how far the turned joint's
    /// distance to the known one is from where the two circles touch.
    fn margin(&self, u: Vec2) -> f64 {
        inner_dyad_margin(self.center + self.radius * u, self.known, self.l_from, self.l_known)
    }

    /// How far (mm) the inner dyad is from closing at any cut angle: the gap between
    /// the distances the turned joint can have to the known one, from |D − r| to D + r,
    /// and those at which the two links meet, from |l_from − l_known| to l_from +
    /// l_known; zero where it closes somewhere.
    fn shortfall(&self) -> f64 {
        let (dd, r) = ((self.center - self.known).norm(), self.radius);
        let (near, far) = ((self.l_from - self.l_known).abs(), self.l_from + self.l_known);
        (near - (dd + r)).max((dd - r).abs() - far).max(0.0)
    }

    /// The cut angles (rad, in no order) where the inner dyad's two circles touch — the
    /// ends of its branches: where the turned joint's distance d to the known joint is
    /// l_from + l_known or |l_from − l_known|, d² = D² + r² + 2rD·cos(φ − θ) with D, θ
    /// the known-to-centre vector's length and angle.
    fn ends(&self) -> Ends {
        let w = self.center - self.known;
        let (dd, r) = (w.norm(), self.radius);
        let mut out = Ends { at: [0.0; 4], len: 0 };
        if dd <= 0.0 || r <= 0.0 {
            return out;
        }
        let theta = w.angle();
        for t in [self.l_from + self.l_known, (self.l_from - self.l_known).abs()] {
            let c = (t * t - dd * dd - r * r) / (2.0 * r * dd);
            if c.abs() <= 1.0 {
                let g = c.acos();
                out.at[out.len] = theta + g;
                out.at[out.len + 1] = theta - g;
                out.len += 2;
            }
        }
        out
    }
}

/// The ends of an inner dyad's branches (rad, in no order): at most four, two where
/// each of its circles' touchings can happen.
#[derive(Clone, Copy, Debug)]
struct Ends {
    at: [f64; 4],
    len: usize,
}

impl std::ops::Deref for Ends {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.at[..self.len]
    }
}

/// A cut's placed joints and its residual (mm), as [`Cut::at_dir`] gives them.
type Placed<const N: usize> = ([Vec2; N], f64);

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
/// the best three points is trusted — from `first` (a point inside and its s·f), to
/// within `tol`. It returns as soon as s·f < 0 is seen (callers only need a point where
/// f changed sign), or once a parabolic step shows the minimum positive to within 1 %.
fn dip(
    f: &impl Fn(f64) -> Option<f64>,
    s: f64,
    (mut lo, mut hi): (f64, f64),
    first: Option<(f64, f64)>,
    tol: f64,
) -> (f64, f64) {
    const C: f64 = 0.381_966_011_250_105_1;
    let v = |x: f64| f(x).map_or(f64::INFINITY, |y| s * y);
    let (mut x, mut fx) = first.unwrap_or_else(|| {
        let x = lo + C * (hi - lo);
        (x, v(x))
    });
    let ((mut w, mut fw), (mut u2, mut fu2)) = ((x, fx), (x, fx));
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if fx < 0.0 || (x - mid).abs() <= 2.0 * tol - 0.5 * (hi - lo) {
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
        // How far below s·f(x) the parabola puts its minimum, where the step is the
        // parabola's.
        let mut gain = f64::NAN;
        if previous.abs() > tol && p.abs() < (0.5 * q * previous).abs() && p > q * (lo - x) && p < q * (hi - x) {
            d = p / q;
            gain = curvature(x, (w, fw), (u2, fu2), fx) * d * d;
            if x + d - lo < 2.0 * tol || hi - (x + d) < 2.0 * tol {
                d = tol.copysign(mid - x);
            }
        } else {
            e = golden(x);
            d = C * e;
        }
        let u = x + if d.abs() >= tol { d } else { tol.copysign(d) };
        let fu = v(u);
        if fu > 0.0 && fu <= fx && gain <= 1e-2 * fu && fx - fu <= 1e-2 * fu {
            // A parabolic step that both promised and gained under 1 % of the value: the
            // minimum is known to about that and is positive, so f keeps its sign here.
            return (u, fu);
        }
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

/// The second divided difference of the values `fx` at `x` and `fw`, `fv` at `w`, `v`:
/// half the curvature of the parabola through the three points (NaN where two coincide).
fn curvature(x: f64, (w, fw): (f64, f64), (v, fv): (f64, f64), fx: f64) -> f64 {
    ((fw - fx) / (w - x) - (fv - fx) / (v - x)) / (w - v)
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

/// The roots of `f` between a point `x` (value `fx`) and the branch end `xe` (value
/// `fe`) beside it: one where the signs differ, two where |f| dips through zero between
/// them, else none. Beside an end the inner dyad's joint moves as the square root of
/// the distance to it, so the search runs in s with φ = xe + (x − xe)·s², s in [0, 1],
/// where f is smooth. The roots come in increasing angle.
fn between(f: &impl Fn(f64) -> Option<f64>, (x, fx): (f64, f64), (xe, fe): (f64, f64)) -> Vec<f64> {
    let phi = |s: f64| xe + (x - xe) * s * s;
    let g = |s: f64| f(phi(s));
    let mut out = if fx == 0.0 || fx * fe < 0.0 {
        vec![phi(bracketed_root(&g, (0.0, fe), (1.0, fx)))]
    } else {
        let sg = fx.signum();
        // A pair of roots closer than 1e-6 in s (about 1e-7 rad) is a turning point
        // to rounding.
        let (sm, vm) = dip(&g, sg, (0.0, 1.0), None, 1e-6);
        if vm < 0.0 {
            vec![
                phi(bracketed_root(&g, (0.0, fe), (sm, vm * sg))),
                phi(bracketed_root(&g, (sm, vm * sg), (1.0, fx))),
            ]
        } else {
            Vec::new()
        }
    };
    out.sort_by(f64::total_cmp);
    out
}

/// The roots of `f` on one branch from its values `s` at `s.len()` cut angles evenly
/// spaced from `start`, in increasing angle, and the smallest |f| seen (at a sample or a
/// branch end) with its cut angle; `ends` are the inner dyad's branch ends.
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
    let slivers = sliver_steps(start, n, ends);
    let mut best = (f64::INFINITY, start);
    let mut seen = |v: f64, x: f64| {
        if v.abs() < best.0 {
            best = (v.abs(), x);
        }
    };
    for k in 0..n {
        let (x0, x1) = (x(k), x(k + 1));
        match (at(k), at(k + 1)) {
            (Some(f0), Some(f1)) => {
                seen(f0, x0);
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
                    // A tolerance of about the square root of the rounding: a minimum's place is
                    // no better defined.
                    let (xm, vm) = dip(f, sg, (x0, x(k + 2)), Some((x1, sg * f1)), 1e-9);
                    if vm < 0.0 {
                        out.push(bracketed_root(f, (x0, f0), (xm, vm * sg)));
                        out.push(bracketed_root(f, (xm, vm * sg), (x(k + 2), f2)));
                    }
                }
            }
            (Some(f0), None) => {
                seen(f0, x0);
                let (xe, fe) = edge(f, ends, x0, x1);
                seen(fe, xe);
                out.extend(between(f, (x0, f0), (xe, fe)));
            }
            (None, Some(f1)) => {
                let (xe, fe) = edge(f, ends, x1, x0);
                seen(fe, xe);
                out.extend(between(f, (x1, f1), (xe, fe)));
            }
            (None, None) if slivers.contains(&Some(k)) => {
                if let Some((lo, hi)) = sliver(f, ends, x0, step) {
                    seen(lo.1, lo.0);
                    seen(hi.1, hi.0);
                    out.extend(sliver_roots(f, lo, hi));
                }
            }
            (None, None) => {}
        }
    }
    (out, best)
}

/// The stretch between two branch ends that lies wholly between grid points `x0` and
/// `x0 + step` (where the inner dyad does not close) and where the inner dyad closes,
/// with the residual just inside each end: a grid misses it otherwise.
fn sliver(f: &impl Fn(f64) -> Option<f64>, ends: &[f64], x0: f64, step: f64) -> Option<((f64, f64), (f64, f64))> {
    let mut inside = [0.0; 4];
    let mut m = 0;
    for &e in ends {
        let y = x0 + (e - x0).rem_euclid(TAU);
        if y < x0 + step {
            inside[m] = y;
            m += 1;
        }
    }
    if m < 2 {
        return None;
    }
    inside[..m].sort_by(f64::total_cmp);
    let (lo, hi) = (inside[0], inside[1]);
    let mid = 0.5 * (lo + hi);
    f(mid)?;
    Some((edge(f, ends, mid, lo), edge(f, ends, mid, hi)))
}

/// Whether two of the branch ends `ends` fall in the same step of a grid of `n` steps
/// from `start` (rad): only there can a sliver hide.
fn sliver_steps(start: f64, n: usize, ends: &[f64]) -> [Option<usize>; 2] {
    let step = TAU / n as f64;
    let mut k = [0usize; 4];
    for (ki, e) in k.iter_mut().zip(ends) {
        *ki = (((e - start).rem_euclid(TAU) / step) as usize).min(n - 1);
    }
    let m = ends.len().min(4);
    let mut out = [None; 2];
    let mut found = 0;
    for i in 0..m {
        if (i + 1..m).any(|j| k[j] == k[i]) && !out.contains(&Some(k[i])) && found < 2 {
            out[found] = Some(k[i]);
            found += 1;
        }
    }
    out
}

/// The roots of `f` on a sliver (see [`sliver`]) with its values just inside its ends
/// `lo` and `hi`, through its middle.
fn sliver_roots(f: &impl Fn(f64) -> Option<f64>, lo: (f64, f64), hi: (f64, f64)) -> Vec<f64> {
    let mid = 0.5 * (lo.0 + hi.0);
    let Some(fm) = f(mid) else { return Vec::new() };
    let mut out = between(f, (mid, fm), lo);
    out.extend(between(f, (mid, fm), hi));
    out
}

/// The unit vectors of the angles 2πk/n, k = 0‥n − 1: computed once for the grids the
/// scans use.
fn circle(n: usize) -> std::borrow::Cow<'static, [Vec2]> {
    use std::sync::OnceLock;
    static TABLES: [OnceLock<Vec<Vec2>>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    let make = |n: usize| {
        (0..n)
            .map(|k| Vec2::from_angle(TAU * k as f64 / n as f64))
            .collect::<Vec<_>>()
    };
    match [SKIM, COARSE, SCAN].iter().position(|&m| m == n) {
        Some(i) => std::borrow::Cow::Borrowed(TABLES[i].get_or_init(|| make(n)).as_slice()),
        None => std::borrow::Cow::Owned(make(n)),
    }
}

/// The unit vector at angle `start` + 2πk/n (rad) from the table of [`circle`]: one
/// complex product, as exact as the table.
#[inline]
fn grid_dir(first: Vec2, table: &[Vec2], k: usize) -> Vec2 {
    table[k].rotate_cs(first.x, first.y)
}

/// Every assembly found at `n` (at most [`SCAN`]) cut angles per branch (branch +1
/// first, each in increasing angle from [`Cut::start`]) and the smallest miss |f| (mm)
/// seen with its joints: how far the group is from closing when it cannot.
pub(super) fn scan<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    a: &[Vec2; K],
    n: usize,
) -> (Vec<Root<N>>, (f64, [Vec2; N])) {
    debug_assert!(n <= SCAN);
    let n = n.min(SCAN);
    let inner = g.inner(a);
    let gap = inner.shortfall();
    if gap > 1e-9 * (1.0 + size(g)) {
        // The inner dyad closes at no cut angle: no sample would be defined.
        return (Vec::new(), (gap, [a[0]; N]));
    }
    let start = g.start(a);
    let samples = if n == SCAN {
        fine_samples(g, a, start)
    } else {
        samples_at(g, a, start, n)
    };
    roots_from(g, a, start, &samples, n)
}

/// [`scan`]'s roots and miss from the residual `samples` at `n` cut angles from `start`.
fn roots_from<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    a: &[Vec2; K],
    start: f64,
    samples: &Samples,
    n: usize,
) -> (Vec<Root<N>>, (f64, [Vec2; N])) {
    let ends = g.inner(a).ends();
    let mut out = Vec::new();
    // Where the inner dyad closes nowhere, how far it is from closing stands for the
    // miss (the joints are then the first known joint's).
    let mut miss = (no_miss(g, a), [a[0]; N]);
    for (b, sign) in [(0, 1.0), (1, -1.0)] {
        let f = |phi: f64| residual(g, a, phi, sign);
        let (roots, best) = branch_roots(&f, start, &samples[b][..n], &ends);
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

type Samples = [[Option<f64>; SCAN]; 2];

/// The residual of both branches at `n` (at most [`SCAN`]) cut angles evenly spaced from
/// `start` (rad).
fn samples_at<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K], start: f64, n: usize) -> Samples {
    let (first, table) = (Vec2::from_angle(start), circle(n));
    let mut s = [[None; SCAN]; 2];
    for k in 0..n.min(SCAN) {
        sample_into(g, a, grid_dir(first, &table, k), &mut s, k);
    }
    s
}

/// Both branches' residuals at cut direction `u` written into sample `k` of `s`.
fn sample_into<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K], u: Vec2, s: &mut Samples, k: usize) {
    let [p, m] = g.at_dir_both(a, u);
    (s[0][k], s[1][k]) = (p.map(|x| x.1), m.map(|x| x.1));
}

/// Cut angles of the [`SCAN`] grid per step of the [`COARSE`] one.
const FINE: usize = SCAN / COARSE;

/// The residual at the [`SCAN`] cut angles from `start`, computed where the [`COARSE`]
/// grid leaves any doubt and interpolated elsewhere: a coarse step is filled in where
/// either branch is undefined at it or beside it, changes sign on it, has a coarse local
/// minimum of |f| at one of its ends, or comes within four coarse steps' change of zero
/// there. Elsewhere f keeps its sign and has no minimum of |f| inside (to the coarse
/// grid's sight), so the full scan would find no root there either; the straight line
/// between the ends keeps both true for the roots' search.
fn fine_samples<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K], start: f64) -> Samples {
    let (first, table) = (Vec2::from_angle(start), circle(SCAN));
    let mut s = [[None; SCAN]; 2];
    let at = |s: &mut Samples, k: usize| sample_into(g, a, grid_dir(first, &table, k), s, k);
    for i in 0..COARSE {
        at(&mut s, i * FINE);
    }
    for i in 0..COARSE {
        let c: [[Option<f64>; 4]; 2] =
            std::array::from_fn(|b| std::array::from_fn(|d| s[b][((i + COARSE + d - 1) % COARSE) * FINE]));
        if doubtful(c[0]) || doubtful(c[1]) {
            for k in i * FINE + 1..(i + 1) * FINE {
                at(&mut s, k);
            }
        } else {
            for (b, v) in c.iter().enumerate() {
                if let [_, Some(f0), Some(f1), _] = *v {
                    for j in 1..FINE {
                        s[b][i * FINE + j] = Some(f0 + (f1 - f0) * j as f64 / FINE as f64);
                    }
                }
            }
        }
    }
    s
}

/// True when the coarse step between the middle two of four consecutive coarse samples
/// must be filled in (see [`fine_samples`]).
fn doubtful(v: [Option<f64>; 4]) -> bool {
    let [Some(h), Some(f0), Some(f1), Some(k)] = v else {
        return true;
    };
    let change = (f1 - f0).abs().max((f0 - h).abs()).max((k - f1).abs());
    let (a0, a1) = (f0.abs(), f1.abs());
    f0 * f1 <= 0.0 || a0.min(a1) <= 4.0 * change || (a0 <= h.abs() && a0 <= a1) || (a1 <= a0 && a1 <= k.abs())
}

/// The miss (mm) to report where no cut angle is defined: the inner dyad's
/// [`Inner::shortfall`] when it closes nowhere, else ∞ (a miss is then always seen).
fn no_miss<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K]) -> f64 {
    let gap = g.inner(a).shortfall();
    if gap > 0.0 { gap } else { f64::INFINITY }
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
) -> Option<Followed<N>> {
    let (phi0, sign) = g.cut_of(a, previous);
    let u0 = Vec2::from_angle(phi0);
    // The steps are taken in t = tan(Δφ/2), where the cut direction turned by Δφ is
    // rational in t: no trigonometry per residual.
    let f = |t: f64| g.at_dir(a, turned(u0, t), sign);
    let done = 1e-13 * (1.0 + size(g));
    // A forward-difference Newton step, then inverse quadratic steps through the last
    // three points (secant steps where those stray), one residual each, until the
    // residual is at rounding or the angle stops moving: the other constraints hold by
    // construction, so the joints need no polish. (Near the inner dyad's turning point
    // rounding may keep the residual above that, within the acceptance tolerance below.)
    let (mut x0, mut f0) = (0.0, f(0.0)?.1);
    // The first probe (a turn of 1e-6 rad) on the side where the branch goes on (a
    // pose beside its end).
    let (mut t, mut last) = match f(5e-7) {
        Some(v) => (5e-7, v),
        None => (-5e-7, f(-5e-7)?),
    };
    let mut older = None;
    for _ in 0..30 {
        let f1 = last.1;
        if f1.abs() <= done {
            break;
        }
        let slope = (f1 - f0) / (t - x0);
        if slope == 0.0 || !slope.is_finite() {
            return None;
        }
        let secant = f1 / slope;
        let step = older
            .map(|p| t - inverse_quadratic(p, (x0, f0), (t, f1)))
            .filter(|s| (s - secant).abs() <= 0.5 * secant.abs())
            .unwrap_or(secant)
            // At most about 0.05 rad a step, 0.5 rad in all.
            .clamp(-0.025, 0.025);
        older = Some((x0, f0));
        (x0, f0) = (t, f1);
        t -= step;
        if t.abs() > 0.2553 {
            return None;
        }
        last = f(t)?;
        if step.abs() <= 5e-16 {
            break;
        }
    }
    let (pts, r) = last;
    let near = (0..N).all(|i| (pts[i] - previous[i]).norm() <= reach);
    let phi = phi0 + 2.0 * t.atan();
    (r.abs() <= 1e-9 * (1.0 + size(g)) && near).then_some(Followed {
        root: Root { phi, sign, pts },
        u: turned(u0, t),
    })
}

/// Where the parabola x(f) through three points `(x, f)` meets f = 0 (inverse quadratic
/// interpolation), as the newest point `c` plus Lagrange-weighted offsets from it.
fn inverse_quadratic((xa, fa): (f64, f64), (xb, fb): (f64, f64), (xc, fc): (f64, f64)) -> f64 {
    xc + (xa - xc) * fb * fc / ((fa - fb) * (fa - fc)) + (xb - xc) * fa * fc / ((fb - fa) * (fb - fc))
}

/// An assembly [`follow`] found, with its cut direction.
struct Followed<const N: usize> {
    root: Root<N>,
    u: Vec2,
}

impl<const N: usize> Followed<N> {
    /// The assembly and its [`local_margin`]; beside the end of an inner-dyad branch,
    /// where there is none, the distance to the nearest other assembly
    /// ([`among_by_scan`]).
    fn with_margin<const K: usize>(self, g: &impl Cut<K, N>, a: &[Vec2; K], want: Margin) -> (Root<N>, f64) {
        if want == Margin::Skip {
            return (self.root, f64::INFINITY);
        }
        let m = local_margin(g, a, self.u, self.root.sign);
        let pts = self.root.pts;
        (self.root, m.unwrap_or_else(|| among_by_scan(g, a, &pts).1))
    }
}

/// The unit vector `u` turned by 2·atan(t) counter-clockwise: ((1 − t²)·u + 2t·u⊥) / (1 + t²).
#[inline]
fn turned(u: Vec2, t: f64) -> Vec2 {
    let q = 1.0 / (1.0 + t * t);
    ((1.0 - t * t) * q) * u + (2.0 * t * q) * u.perp()
}

/// A local singularity margin (mm) at an assembly: how far the group's joints move
/// (the Euclidean norm over all its placed joints, so in the group's own motion, not
/// the cut's) before the residual turns — two assemblies meeting, a turning point of
/// the group — estimated from the residual's slope and curvature along that motion,
/// |f′/f″|, capped at four cut radii. The residual and the joints at cut angles ±h
/// give the motion's length between them; in the cut angle itself the estimate would
/// shrink toward the end of an inner-dyad branch (where the inner dyad folds and the
/// residual grows like a square root of the angle) whether or not the group turns.
/// `None` within h of a branch end (the caller then measures the distance to the
/// nearest other assembly).
fn local_margin<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K], u: Vec2, sign: f64) -> Option<f64> {
    // Turns of ±h, h = 2·atan(5e-5) ≈ 1e-4 rad.
    let at = |t: f64| g.at_dir(a, turned(u, t), sign);
    let (m, z, p) = (at(-5e-5)?, at(0.0)?, at(5e-5)?);
    let apart = |x: &[Vec2; N], y: &[Vec2; N]| (0..N).map(|i| (x[i] - y[i]).norm2()).sum::<f64>().sqrt();
    let (sp, sm) = (apart(&p.0, &z.0), -apart(&z.0, &m.0));
    if !(sp > 0.0 && sm < 0.0) {
        return None;
    }
    // The parabola through (s−, f−), (0, f0), (s+, f+): its slope and curvature at 0.
    let (d_plus, d_minus) = ((p.1 - z.1) / sp, (m.1 - z.1) / sm);
    let f2 = 2.0 * (d_plus - d_minus) / (sp - sm);
    let f1 = d_plus - 0.5 * f2 * sp;
    let turn = if f2.abs() > 0.0 { (f1 / f2).abs() } else { f64::INFINITY };
    Some(turn.min(4.0 * g.radius()))
}

/// Half the distance (mm) from root `k` to the nearest other root, the farthest any of
/// their joints lie apart: where two assemblies meet, every joint of theirs coincides and
/// the group is at a turning point; two that share only some joints (the cut joint, with
/// the inner dyad mirrored) are apart (capped at two cut radii when it has no other
/// assembly).
fn margin_among<const N: usize>(roots: &[Root<N>], k: usize, radius: f64) -> f64 {
    let me = &roots[k].pts;
    let apart = |r: &Root<N>| (0..N).map(|j| (r.pts[j] - me[j]).norm()).fold(0.0, f64::max);
    let gap = (0..roots.len())
        .filter(|&i| i != k)
        .map(|i| apart(&roots[i]))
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
    let (root, among) = among_by_scan(g, a, pts);
    let r = root?;
    Some(among.min(local_margin(g, a, Vec2::from_angle(r.phi), r.sign).unwrap_or(f64::INFINITY)))
}

/// The assembly nearest `pts` among those a scan at [`COARSE`] cut angles finds (dips
/// searched; at [`SCAN`] where that scan does not find the pose's own assembly), and
/// its [`margin_among`] the others (mm; 0 with no assembly).
fn among_by_scan<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    a: &[Vec2; K],
    pts: &[Vec2; N],
) -> (Option<Root<N>>, f64) {
    let close =
        |roots: &[Root<N>], k: usize| (0..N).all(|i| (roots[k].pts[i] - pts[i]).norm() <= 1e-6 * (1.0 + size(g)));
    let mut roots = scan(g, a, COARSE).0;
    if nearest(&roots, pts).is_none_or(|k| !close(&roots, k)) {
        // The pose's own assembly not among them (a close pair the coarse scan missed):
        // the fine scan.
        roots = scan(g, a, SCAN).0;
    }
    match nearest(&roots, pts) {
        Some(k) => (Some(roots[k]), margin_among(&roots, k, g.radius())),
        None => (None, 0.0),
    }
}

/// The assembly to take — continued from the previous pose, else nearest it, else mode
/// `mode` in scan order — and its singularity margin. On failure, the joints where the
/// group comes nearest to closing come with it.
pub(super) fn choose<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    a: &[Vec2; K],
    previous: &[Vec2; N],
    mode: usize,
    (n, want): (usize, Margin),
) -> Result<(Root<N>, f64), (GroupFailure, [Vec2; N])> {
    let continued = is_pose(g, previous);
    if continued && let Some(found) = follow(g, a, previous, 0.2 * (g.radius() + size(g))) {
        return Ok(found.with_margin(g, a, want));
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
            let m = match want {
                Margin::Skip => f64::INFINITY,
                Margin::Measure => margin_among(&roots, k, g.radius())
                    .min(local_margin(g, a, Vec2::from_angle(r.phi), r.sign).unwrap_or(f64::INFINITY)),
            };
            Ok((r, m))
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
    want: Margin,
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
            Some(found) if t1 >= 1.0 => return Some(found.with_margin(g, &to, want)),
            Some(found) => {
                (t, from, pts) = (t1, to, found.root.pts);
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
const RESCAN: usize = 16;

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
    let (first, table) = (Vec2::from_angle(start), circle(SKIM));
    let mut s: [[Option<Placed<N>>; SKIM]; 2] = [[None; SKIM]; 2];
    for k in 0..SKIM {
        [s[0][k], s[1][k]] = g.at_dir_both(a, grid_dir(first, &table, k));
    }
    let glued = !ends.is_empty();
    if !glued && s.iter().flatten().all(Option::is_none) {
        // The inner dyad closes nowhere: the group cannot close.
        let gap = inner.shortfall();
        return (gap > 0.0).then_some((gap, [a[0]; N]));
    }
    let f = |b: usize, k: usize| s[b][k % SKIM].as_ref().map(|x| x.1);
    let x = |k: usize| start + step * k as f64;
    let mut best = (f64::INFINITY, [a[0]; N]);
    let mut take = |miss: f64, pts: Option<[Vec2; N]>| {
        if let Some(pts) = pts
            && miss < best.0
        {
            best = (miss, pts);
        }
    };
    for (b, sign) in [(0, 1.0), (1, -1.0)] {
        for k in 0..SKIM {
            let Some(f0) = f(b, k) else { continue };
            // A sign change to the next sample, or (glued) to the other branch anywhere
            // on this stretch: the other branch's sample here stands for the stretch.
            let other = if glued { f(1 - b, k) } else { None };
            if f0 == 0.0 || f(b, k + 1).is_some_and(|f1| f0 * f1 < 0.0) || other.is_some_and(|f1| f0 * f1 < 0.0) {
                return None;
            }
            let here = s[b][k].map(|q| q.0);
            match (f(b, k + SKIM - 1), f(b, k + 1)) {
                (Some(fa), Some(fc)) => {
                    let miss = crate::linkage::kinematics::parabola_min(fa.abs(), f0.abs(), fc.abs());
                    if miss <= 0.0 {
                        return None;
                    }
                    take(miss, here);
                }
                (before, after) => {
                    take(f0.abs(), here);
                    // Beside a branch end: the residual there, where both branches meet.
                    let r = |phi: f64| residual(g, a, phi, sign);
                    for (gone, outside) in [(before.is_none(), x(k) - step), (after.is_none(), x(k + 1))] {
                        if gone {
                            let (xe, fe) = edge(&r, &ends, x(k), outside);
                            if fe == 0.0 || fe * f0 < 0.0 {
                                return None;
                            }
                            take(fe.abs(), g.at(a, xe, sign).map(|q| q.0));
                        }
                    }
                }
            }
        }
    }
    best.0.is_finite().then_some(best)
}

/// True when the inner dyad closes on a stretch of cut angles shorter than `step` (rad)
/// between two of its branch ends: a grid of that step may have no sample there.
fn short_stretch(inner: &Inner, ends: &[f64], step: f64) -> bool {
    let mut e = [0.0; 4];
    let n = ends.len().min(4);
    for (x, end) in e.iter_mut().zip(ends) {
        *x = end.rem_euclid(TAU);
    }
    e[..n].sort_by(f64::total_cmp);
    (0..n).any(|i| {
        let (lo, hi) = (e[i], if i + 1 < n { e[i + 1] } else { e[0] + TAU });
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
    (n, want): (usize, Margin),
) -> Result<(Root<N>, f64), (GroupFailure, [Vec2; N])> {
    let Some((a0, previous)) = before else {
        return choose(g, a, &[Vec2::new(f64::NAN, f64::NAN); N], mode, (n, want));
    };
    if is_pose(g, previous)
        && let Some(found) = walk(g, (a0, a), previous, want)
    {
        return Ok(found);
    }
    let (roots, miss) = scan(g, a, n);
    if let Some(found) = across_inner_fold(g, (a0, a), previous, &roots, want) {
        return Ok(found);
    }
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

/// The assembly the group moves on to where the walk from `previous` (known joints
/// `a0`) to known joints `a1` ended only because of the cut, not the group: beside the
/// end of an inner-dyad branch (where the two inner branches meet and the group's own
/// motion goes on smoothly onto the other one, or where the secant steps leave the
/// branch before they reach a root just inside it). Taken when the group's closure is
/// regular both before and after ([`transmission`] at least [`REGULAR_INDEX`]: no
/// turning point of the group's own) and the scan's root nearest the pose before lies
/// within the distance the group may move in the step ([`MAX_SPEED_RATIO`], [`SLACK`]);
/// where the followed assembly truly ends, the group is singular there.
fn across_inner_fold<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    (a0, a1): (&[Vec2; K], &[Vec2; K]),
    previous: &[Vec2; N],
    roots: &[Root<N>],
    want: Margin,
) -> Option<(Root<N>, f64)> {
    let k = nearest(roots, previous)?;
    let r = roots[k];
    let moved = (0..K).map(|i| (a1[i] - a0[i]).norm()).fold(0.0, f64::max);
    let reach = (MAX_SPEED_RATIO * moved + SLACK * (g.radius() + size(g))).min(0.2 * (g.radius() + size(g)));
    let jump = (0..N).map(|i| (r.pts[i] - previous[i]).norm()).fold(0.0, f64::max);
    let regular = |p: &[Vec2; N], a: &[Vec2; K]| g.transmission_index(a, p).is_some_and(|t| t >= REGULAR_INDEX);
    (jump <= reach && regular(previous, a0) && regular(&r.pts, a1)).then(|| {
        if want == Margin::Skip {
            return (r, f64::INFINITY);
        }
        let local = local_margin(g, a1, Vec2::from_angle(r.phi), r.sign);
        let m = margin_among(roots, k, g.radius()).min(local.unwrap_or(f64::INFINITY));
        (r, m)
    })
}

/// The smallest transmission index at which a group's closure counts as regular when
/// its followed assembly is carried across the cut's inner fold (sin 0.5°).
const REGULAR_INDEX: f64 = 0.0087;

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
            batch_sample(g, &a, from, mode, (SCAN, Margin::Skip))
                .map_err(|e| e.0)?
                .0
                .pts
        }
        None => {
            choose(g, &a, &previous, mode, (SCAN, Margin::Skip))
                .map_err(|e| e.0)?
                .0
                .pts
        }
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
        let (root, _) = batch_sample(g, &a, before.as_ref().map(|(x, y)| (x, y)), mode, (SCAN, Margin::Skip))
            .map_err(|e| (k, e.0))?;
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
/// group may close, every other sample of such a run takes the miss and joints of the
/// one before (the worst miss of a run is then off by at most one sample's change), and
/// every [`RESCAN`]th sample of it is scanned anyway; the miss the look measures is a
/// parabola's estimate from its coarser samples, so in such a run the margin can step
/// between looked and scanned samples.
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
    // Samples in a row, up to this one, where the group could not close at all, and the
    // margin at the sample before.
    let (mut apart, mut m_before) = (0usize, 0.0);
    for k in 0..n {
        let a = known_at(&rows, k);
        let looked = if apart.is_multiple_of(RESCAN) {
            None
        } else if apart.is_multiple_of(2)
            && let Some((_, pts)) = before
        {
            // Every other sample of the run takes the miss and joints of the one before.
            Some((-m_before, pts))
        } else {
            skim(g, &a)
        };
        let (pts, m, closes) = match looked {
            Some((miss, pts)) => (pts, -miss, false),
            None => match batch_sample(
                g,
                &a,
                before.as_ref().map(|(x, y)| (x, y)),
                mode,
                (COARSE, Margin::Measure),
            ) {
                Ok((r, m)) => (r.pts, m, true),
                // Other assemblies (singular), or no mode of that number: it closes.
                Err((f, near)) => (near, f.margin_mm, f.singular || f.margin_mm >= 0.0),
            },
        };
        apart = if closes { 0 } else { apart + 1 };
        m_before = m;
        worst = worst.min(m);
        write_sample(io, k, &pts);
        before = Some((a, pts));
    }
    if n >= 2
        && let Some((a_last, last)) = before
    {
        let first: [Vec2; N] = std::array::from_fn(|i| Vec2::new(io.out_x[i * n], io.out_y[i * n]));
        let a0 = known_at(&rows, 0);
        let again = match batch_sample(g, &a0, Some((&a_last, &last)), mode, (COARSE, Margin::Measure)) {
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

/// True when placed joints `p` (known joints `a`) keep every distance constraint of
/// the group to 1e-6·(1 + l): a pose of it.
pub(super) fn closes<const K: usize, const N: usize>(g: &impl Cut<K, N>, p: &[Vec2; N], a: &[Vec2; K]) -> bool {
    let pos = |i: usize| if i < N { p[i] } else { a[i - N] };
    // |d² − l²| = |d − l|·(d + l): within 1e-6·(1 + l) of the length, without a root.
    p.iter().chain(a).all(|q| q.is_finite())
        && (0..2 * N).all(|r| {
            let (i, j, l) = g.pair(r);
            ((pos(i) - pos(j)).norm2() - l * l).abs() <= 2e-6 * (1.0 + l) * l
        })
}

/// The group's transmission index at placed joints `p` (known joints `a`; see
/// [`super::Group::transmission`]) in its general form: for each two-force member k of
/// [`Cut::members`], the motion the group gains when k alone is taken out is column k
/// of the closure Jacobian's inverse (it keeps every other constraint and stretches k),
/// and cos α_k = |d·w| / (|d|·|w|), d the member's line and w its ends' relative
/// velocity in that motion. The smallest over the members; 0 where the Jacobian is
/// singular, `None` where `p` does not close the group. The kinds solve the same in
/// their rigid bodies' few coordinates (3 for the triad's plate, 2 for the four-loop
/// group's rotations), which the tests check against this.
#[cfg(test)]
pub(super) fn transmission<const K: usize, const N: usize>(
    g: &impl Cut<K, N>,
    p: &[Vec2; N],
    a: &[Vec2; K],
) -> Option<f64> {
    let pos = |i: usize| if i < N { p[i] } else { a[i - N] };
    if !closes(g, p, a) {
        return None;
    }
    let Some(lu) = Lu::new(jacobian(g, p, a), 2 * N, size(g).powi(2)) else {
        return Some(0.0);
    };
    let mut worst = 1.0f64;
    for &k in g.members() {
        let mut e = [0.0; 8];
        e[k] = 1.0;
        let x = lu.solve(e);
        let rate = |i: usize| {
            if i < N {
                Vec2::new(x[2 * i], x[2 * i + 1])
            } else {
                Vec2::ZERO
            }
        };
        let (i, j, _) = g.pair(k);
        let (d, w) = (pos(i) - pos(j), rate(i) - rate(j));
        let (nd, nw) = (d.norm(), w.norm());
        if nd > 0.0 && nw > 0.0 {
            worst = worst.min((d.dot(w) / (nd * nw)).abs());
        }
    }
    Some(worst)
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

/// The LU factors (partial pivoting) of the leading `d`×`d` block of a matrix, for
/// several right-hand sides.
#[cfg(test)]
struct Lu {
    m: [[f64; 8]; 8],
    perm: [usize; 8],
    d: usize,
}

#[cfg(test)]
impl Lu {
    /// `None` when singular relative to `scale` (as [`solve`]).
    fn new(mut m: [[f64; 8]; 8], d: usize, scale: f64) -> Option<Self> {
        let mut perm: [usize; 8] = std::array::from_fn(|i| i);
        for col in 0..d {
            let mut piv = col;
            for i in col + 1..d {
                if m[i][col].abs() > m[piv][col].abs() {
                    piv = i;
                }
            }
            // Also refuses a NaN pivot.
            if !(m[piv][col].abs() > 1e-12 * scale) {
                return None;
            }
            m.swap(col, piv);
            perm.swap(col, piv);
            for r in col + 1..d {
                let f = m[r][col] / m[col][col];
                m[r][col] = f;
                for k in col + 1..d {
                    m[r][k] -= f * m[col][k];
                }
            }
        }
        Some(Self { m, perm, d })
    }

    /// x with m·x = b.
    fn solve(&self, b: [f64; 8]) -> [f64; 8] {
        let (m, d) = (&self.m, self.d);
        let mut y = [0.0; 8];
        for r in 0..d {
            y[r] = b[self.perm[r]] - (0..r).map(|k| m[r][k] * y[k]).sum::<f64>();
        }
        let mut x = [0.0; 8];
        for r in (0..d).rev() {
            x[r] = (y[r] - (r + 1..d).map(|k| m[r][k] * x[k]).sum::<f64>()) / m[r][r];
        }
        x
    }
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

/// [`inner_dyad`] on both branches (+1, then −1): one square root for the two.
pub(super) fn inner_dyad_both(from: Vec2, known: Vec2, l_from: f64, l_known: f64) -> Option<[Vec2; 2]> {
    let d = known - from;
    let dd = d.norm2();
    let lambda = 0.5 + 0.5 * (l_from * l_from - l_known * l_known) / dd;
    let h2 = l_from * l_from / dd - lambda * lambda;
    (h2 >= 0.0 && dd > 0.0).then(|| {
        let (base, off) = (from + lambda * d, h2.sqrt() * d.perp());
        [base + off, base - off]
    })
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
    use crate::linkage::groups::four_loop::FourLoopConst;
    use crate::linkage::groups::triad::TriadConst;
    use crate::rng::Rng;

    /// A triad with random lengths (20–200 mm) and angle at its ternary link.
    fn random_triad(r: &mut Rng) -> TriadConst {
        TriadConst::new(
            [r.range(20.0, 200.0), r.range(20.0, 200.0), r.range(20.0, 200.0)],
            r.range(20.0, 200.0),
            r.range(20.0, 200.0),
            r.range(-3.0, 3.0),
        )
    }

    /// A four-loop group with random lengths (20–200 mm) and angles at its ternary links.
    fn random_four_loop(r: &mut Rng) -> FourLoopConst {
        FourLoopConst::new(
            std::array::from_fn(|_| r.range(20.0, 200.0)),
            r.range(-3.0, 3.0),
            r.range(-3.0, 3.0),
        )
    }

    fn random_inner(r: &mut Rng) -> Inner {
        Inner {
            center: Vec2::new(r.range(-100.0, 100.0), r.range(-100.0, 100.0)),
            radius: r.range(10.0, 100.0),
            known: Vec2::new(r.range(-100.0, 100.0), r.range(-100.0, 100.0)),
            l_from: r.range(10.0, 130.0),
            l_known: r.range(10.0, 130.0),
        }
    }

    /// Against a brute-force walk of a fine grid: every place where the inner dyad
    /// starts or stops closing is within a grid step of one of the computed ends, and at
    /// every end the two circles touch.
    #[test]
    fn the_inner_dyads_branch_ends_are_where_it_starts_and_stops_closing() {
        let mut r = Rng::new(7);
        let mut transitions = 0;
        for _ in 0..500 {
            let inner = random_inner(&mut r);
            let ends = inner.ends();
            let closes = |phi: f64| {
                let p = inner.center + inner.radius * Vec2::from_angle(phi);
                inner_dyad(p, inner.known, inner.l_from, inner.l_known, 1.0).is_some()
            };
            for &e in ends.iter() {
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
                    assert!(near, "{inner:?}: closing changes in [{x0}, {x1}], ends {:?}", &*ends);
                }
            }
        }
        assert!(transitions > 200, "only {transitions} transitions seen");
    }

    /// Against a fine grid: the shortfall is the smallest distance by which the turned
    /// joint misses the range where the two links meet, and zero exactly where the inner
    /// dyad closes somewhere.
    #[test]
    fn the_inner_dyads_shortfall_is_how_far_it_is_from_closing() {
        let mut r = Rng::new(11);
        let (mut apart, mut closing) = (0, 0);
        for _ in 0..2000 {
            let mut inner = random_inner(&mut r);
            // Short and long links both, so that many never close.
            inner.l_known *= r.range(0.05, 1.5);
            let (near, far) = ((inner.l_from - inner.l_known).abs(), inner.l_from + inner.l_known);
            let n = 20_000;
            let brute = (0..n)
                .map(|k| {
                    let u = Vec2::from_angle(TAU * k as f64 / n as f64);
                    let d = (inner.center + inner.radius * u - inner.known).norm();
                    (near - d).max(d - far).max(0.0)
                })
                .fold(f64::INFINITY, f64::min);
            let got = inner.shortfall();
            // The grid's own error: the turned joint moves r·2π/n between samples.
            let tol = inner.radius * TAU / n as f64 + 1e-9;
            assert!(
                got <= brute + 1e-9 && got >= brute - tol,
                "{inner:?}: {got} against {brute}"
            );
            if got > 0.0 {
                apart += 1;
            } else {
                closing += 1;
            }
        }
        assert!(apart > 200 && closing > 200, "{apart} apart, {closing} closing");
    }

    /// Both branches at once give exactly what each branch alone gives, for random
    /// triads and four-loop groups at random cut directions.
    #[test]
    fn both_branches_at_once_are_each_branch_alone() {
        let mut r = Rng::new(3);
        let v = |r: &mut Rng| Vec2::new(r.range(-150.0, 150.0), r.range(-150.0, 150.0));
        let (mut defined, mut undefined) = (0, 0);
        for _ in 0..300 {
            let t = random_triad(&mut r);
            let ta = [v(&mut r), v(&mut r), v(&mut r)];
            let f = random_four_loop(&mut r);
            let fa = [v(&mut r), v(&mut r)];
            for _ in 0..20 {
                let u = Vec2::from_angle(r.range(0.0, TAU));
                let both = t.at_dir_both(&ta, u);
                assert_eq!(both, [t.at_dir(&ta, u, 1.0), t.at_dir(&ta, u, -1.0)]);
                let both4 = f.at_dir_both(&fa, u);
                assert_eq!(both4, [f.at_dir(&fa, u, 1.0), f.at_dir(&fa, u, -1.0)]);
                for x in both {
                    if x.is_some() {
                        defined += 1;
                    } else {
                        undefined += 1;
                    }
                }
            }
        }
        assert!(
            defined > 1000 && undefined > 1000,
            "{defined} defined, {undefined} undefined"
        );
    }

    /// A triad whose inner dyad closes only on an arc narrower than the coarse scan's
    /// step, lying between two of its cut angles, with an assembly built on that arc:
    /// the coarse scan still finds it (between the arc's two ends).
    #[test]
    fn a_scan_finds_an_assembly_on_an_arc_between_its_cut_angles() {
        let step = TAU / COARSE as f64;
        // The turned joint's distance to A2 on a circle of radius 50 round A1, A2 150 mm
        // away: at cut angle φ it is d(φ)² = 150² + 50² − 2·150·50·cos φ.
        let phi = 22.5 * step;
        let d = (150.0f64 * 150.0 + 2500.0 - 15000.0 * phi.cos()).sqrt();
        // A2's arm 0.3 mm long: the dyad closes where d is within 0.3 mm of |P1 P2|,
        // about 0.7° round φ.
        let (a1, a2) = (Vec2::new(0.0, 0.0), Vec2::new(150.0, 0.0));
        let p1 = a1 + 50.0 * Vec2::from_angle(phi);
        let p2 = inner_dyad(p1, a2, d, 0.3, 1.0).unwrap();
        let (d13, angle) = (60.0, 0.7);
        let (s, c) = f64::sin_cos(angle);
        let p3 = p1 + ((d13 / d) * (p2 - p1)).rotate_cs(c, s);
        let a3 = p3 + 80.0 * Vec2::from_angle(1.0);
        let t = TriadConst::new([50.0, 0.3, 80.0], d, d13, angle);
        let a = [a1, a2, a3];
        // No cut angle of the coarse grid is on the arc.
        let first = Vec2::from_angle(t.start(&a));
        let table = circle(COARSE);
        assert!((0..COARSE).all(|k| t.at_dir_both(&a, grid_dir(first, &table, k)) == [None, None]));
        let (roots, _) = scan(&t, &a, COARSE);
        let pose = [p1, p2, p3];
        assert!(
            roots.iter().any(|r| (0..3).all(|i| (r.pts[i] - pose[i]).norm() < 1e-6)),
            "{roots:?}"
        );
    }

    /// The fine scan, which fills in the coarse grid only where it leaves doubt, finds
    /// the assemblies (and the miss) that sampling all of its cut angles finds, for random
    /// triads and four-loop groups.
    #[test]
    fn the_fine_scan_finds_what_sampling_every_angle_finds() {
        fn same<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K]) -> usize {
            let (roots, miss) = scan(g, a, SCAN);
            let start = g.start(a);
            let (all, all_miss) = roots_from(g, a, start, &samples_at(g, a, start, SCAN), SCAN);
            assert_eq!(roots.len(), all.len(), "{roots:?} against {all:?}");
            for (r, q) in roots.iter().zip(&all) {
                assert!(
                    r.sign == q.sign && (0..N).all(|i| (r.pts[i] - q.pts[i]).norm() < 1e-9),
                    "{r:?} against {q:?}"
                );
            }
            assert!(
                (miss.0 - all_miss.0).abs() <= 1e-9 * (1.0 + miss.0),
                "miss {} against {}",
                miss.0,
                all_miss.0
            );
            roots.len()
        }
        let mut r = Rng::new(11);
        let v = |r: &mut Rng| Vec2::new(r.range(-150.0, 150.0), r.range(-150.0, 150.0));
        let (mut roots, mut closing) = (0, 0);
        for _ in 0..1500 {
            let t = random_triad(&mut r);
            let f = random_four_loop(&mut r);
            let n = same(&t, &[v(&mut r), v(&mut r), v(&mut r)]) + same(&f, &[v(&mut r), v(&mut r)]);
            roots += n;
            closing += usize::from(n > 0);
        }
        assert!(
            roots > 1500 && closing > 500,
            "{roots} assemblies in {closing} closing groups"
        );
    }

    /// A triad with two assemblies at the same cut angle, its inner dyad mirrored: they
    /// share the cut joint but no other, so neither is near a turning point and the
    /// singularity margin is not the cut joints' (zero) distance.
    #[test]
    fn assemblies_sharing_only_the_cut_joint_are_not_a_turning_point() {
        let (a1, a2) = (Vec2::new(0.0, 0.0), Vec2::new(150.0, 0.0));
        let (r1, l2, d12, d13, angle) = (60.0, 70.0, 120.0, 90.0, 0.5);
        let p1 = a1 + r1 * Vec2::from_angle(1.0);
        let (s, c) = f64::sin_cos(angle);
        let pose = |sign: f64| {
            let p2 = inner_dyad(p1, a2, d12, l2, sign).unwrap();
            [p1, p2, p1 + ((d13 / d12) * (p2 - p1)).rotate_cs(c, s)]
        };
        let (plus, minus) = (pose(1.0), pose(-1.0));
        // A3 on the perpendicular bisector of the two P3s closes both.
        let w = minus[2] - plus[2];
        let a3 = plus[2] + 0.5 * w + (100.0 / w.norm()) * w.perp();
        let t = TriadConst::new([r1, l2, (a3 - plus[2]).norm()], d12, d13, angle);
        let a = [a1, a2, a3];
        let roots = scan(&t, &a, SCAN).0;
        let has = |q: &[Vec2; 3]| roots.iter().any(|r| (0..3).all(|i| (r.pts[i] - q[i]).norm() < 1e-6));
        assert!(has(&plus) && has(&minus), "{roots:?}");
        let apart = (plus[1] - minus[1]).norm().max((plus[2] - minus[2]).norm());
        for q in [plus, minus] {
            let m = margin(&t, &a, &q).unwrap();
            assert!(
                m > 1.0 && m <= 0.5 * apart + 1e-9,
                "margin {m} mm, assemblies {apart} mm apart"
            );
        }
    }

    /// A random triad's parameters: arms, sides |P1P2| and |P1P3|, angle at P1.
    type TriadParams = ([f64; 3], f64, f64, f64);
    /// A random four-loop group's parameters: six lengths, the angles at A and B.
    type FourLoopParams = ([f64; 6], f64, f64);

    fn triad_params(r: &mut Rng) -> TriadParams {
        (
            std::array::from_fn(|_| r.range(20.0, 200.0)),
            r.range(20.0, 200.0),
            r.range(20.0, 200.0),
            r.range(-3.0, 3.0),
        )
    }

    fn four_loop_params(r: &mut Rng) -> FourLoopParams {
        (
            std::array::from_fn(|_| r.range(20.0, 200.0)),
            r.range(-3.0, 3.0),
            r.range(-3.0, 3.0),
        )
    }

    /// The triad with the length of its member `m` (arm m) moved by `delta` (mm).
    fn triad_with(p: TriadParams, m: usize, delta: f64) -> TriadConst {
        let mut arms = p.0;
        arms[m] += delta;
        TriadConst::new(arms, p.1, p.2, p.3)
    }

    /// The four-loop group with member `m` (coupler Y, then W) moved by `delta` (mm).
    fn four_loop_with(p: FourLoopParams, m: usize, delta: f64) -> FourLoopConst {
        let mut l = p.0;
        l[4 + m] += delta;
        FourLoopConst::new(l, p.1, p.2)
    }

    /// The worst cos α over a group's members by finite differences of its own solver:
    /// each member in turn lengthened and shortened by h, the assembly nearest the pose
    /// found by a full scan, and α the angle between the member's line and its ends'
    /// relative displacement. `None` where a moved group has no assembly beside the pose.
    fn transmission_by_differences<const K: usize, const N: usize, G: Cut<K, N>>(
        make: &impl Fn(usize, f64) -> G,
        a: &[Vec2; K],
        pts: &[Vec2; N],
    ) -> Option<f64> {
        let g = make(0, 0.0);
        let at = |p: &[Vec2; N], i: usize| if i < N { p[i] } else { a[i - N] };
        let mut worst = 1.0f64;
        for (m, &k) in g.members().iter().enumerate() {
            let (i, j, l) = g.pair(k);
            let h = 1e-6 * l;
            let moved = |s: f64| {
                let roots = scan(&make(m, s * h), a, SCAN).0;
                let q = roots[nearest(&roots, pts)?].pts;
                (0..N).all(|n| (q[n] - pts[n]).norm() < 1e-2).then_some(q)
            };
            let (p, q) = (moved(1.0)?, moved(-1.0)?);
            let w = (0.5 / h) * ((at(&p, i) - at(&q, i)) - (at(&p, j) - at(&q, j)));
            let d = at(pts, i) - at(pts, j);
            worst = worst.min((d.dot(w) / (d.norm() * w.norm())).abs());
        }
        Some(worst)
    }

    /// Each kind's transmission index in its rigid bodies' coordinates is the general
    /// form's (the 2N×2N closure Jacobian), to 1e-9, at every assembly of random triads
    /// and four-loop groups.
    #[test]
    fn each_kinds_transmission_index_is_the_general_forms() {
        let mut r = Rng::new(8);
        let v = |r: &mut Rng| Vec2::new(r.range(-150.0, 150.0), r.range(-150.0, 150.0));
        fn same<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K]) -> usize {
            let roots = scan(g, a, SCAN).0;
            for root in &roots {
                let (own, general) = (g.transmission_index(a, &root.pts), transmission(g, &root.pts, a));
                assert!(
                    (own.unwrap() - general.unwrap()).abs() < 1e-9,
                    "{own:?} against {general:?}"
                );
            }
            roots.len()
        }
        let mut compared = 0;
        for _ in 0..300 {
            let (t, ta) = (random_triad(&mut r), [v(&mut r), v(&mut r), v(&mut r)]);
            compared += same(&t, &ta);
            let (f, fa) = (random_four_loop(&mut r), [v(&mut r), v(&mut r)]);
            compared += same(&f, &fa);
        }
        assert!(compared > 300, "{compared}");
    }

    /// Against finite differences of the group's own placement, for random triads and
    /// four-loop groups at every assembly a scan finds: the transmission index is the
    /// worst member's cos α (the member's pressure angle) to 1e-5.
    #[test]
    fn the_transmission_index_is_each_members_pressure_angle_by_finite_differences() {
        let mut r = Rng::new(21);
        let v = |r: &mut Rng| Vec2::new(r.range(-150.0, 150.0), r.range(-150.0, 150.0));
        let mut compared = [0usize; 2];
        fn check<const K: usize, const N: usize, G: Cut<K, N>>(
            make: &impl Fn(usize, f64) -> G,
            a: &[Vec2; K],
            compared: &mut usize,
        ) {
            let g = make(0, 0.0);
            for root in scan(&g, a, SCAN).0 {
                let got = transmission(&g, &root.pts, a).unwrap();
                // Beside a turning point differences of width h are no reference.
                if got < 0.05 {
                    continue;
                }
                if let Some(fd) = transmission_by_differences(make, a, &root.pts) {
                    assert!((got - fd).abs() < 1e-5, "index {got}, by differences {fd}");
                    *compared += 1;
                }
            }
        }
        for _ in 0..300 {
            let (tp, ta) = (triad_params(&mut r), [v(&mut r), v(&mut r), v(&mut r)]);
            check(&|m, d| triad_with(tp, m, d), &ta, &mut compared[0]);
            let (fp, fa) = (four_loop_params(&mut r), [v(&mut r), v(&mut r)]);
            check(&|m, d| four_loop_with(fp, m, d), &fa, &mut compared[1]);
        }
        assert!(compared.iter().all(|&c| c > 100), "compared {compared:?}");
    }

    /// The closing member's length at which a group closes at cut angle φ on branch
    /// `sign`: its residual plus that length (the closing distance).
    fn closing_distance<const K: usize, const N: usize>(
        g: &impl Cut<K, N>,
        a: &[Vec2; K],
        phi: f64,
        sign: f64,
    ) -> Option<f64> {
        let closing = g.pair(2 * N - 1).2;
        g.at(a, phi, sign).map(|(_, f)| f + closing)
    }

    /// Turning points built on purpose: where the closing distance c(φ) is extremal, a
    /// closing member of length c(φ*) makes two assemblies meet at φ* — the group's
    /// closure is singular and its transmission index is 0, and beside it (φ* + δ) the
    /// index falls in proportion to δ. Where only the cut's inner dyad folds (the end
    /// of a branch, a closing member of the closing distance there) the group is
    /// regular: its index stays well above 0 although the inner dyad's margin is 0.
    #[test]
    fn the_transmission_index_vanishes_at_turning_points_and_not_where_the_inner_dyad_folds() {
        fn extrema<const K: usize, const N: usize>(g: &impl Cut<K, N>, a: &[Vec2; K], sign: f64) -> Vec<f64> {
            let n = 2000;
            let c = |k: usize| closing_distance(g, a, TAU * k as f64 / n as f64, sign);
            let mut out = Vec::new();
            for k in 1..n - 1 {
                let (Some(x), Some(y), Some(z)) = (c(k - 1), c(k), c(k + 1)) else {
                    continue;
                };
                if (y - x) * (z - y) < 0.0 {
                    // Golden-section search for the extremum within the bracket.
                    let s = if y > x { -1.0 } else { 1.0 };
                    let f = |phi: f64| closing_distance(g, a, phi, sign).map_or(f64::INFINITY, |d| s * d);
                    let (mut lo, mut hi) = (TAU * (k - 1) as f64 / n as f64, TAU * (k + 1) as f64 / n as f64);
                    for _ in 0..80 {
                        let (m1, m2) = (hi - 0.618 * (hi - lo), lo + 0.618 * (hi - lo));
                        if f(m1) < f(m2) { hi = m2 } else { lo = m1 }
                    }
                    out.push(0.5 * (lo + hi));
                }
            }
            out
        }
        fn at_turning<const K: usize, const N: usize, G: Cut<K, N>>(
            make: &impl Fn(usize, f64) -> G,
            a: &[Vec2; K],
            counts: &mut [usize; 3],
        ) {
            let g = make(0, 0.0);
            let last = g.members().len() - 1;
            let closing = g.pair(2 * N - 1).2;
            // The closing member is the last member: the group with it set to close at φ.
            let closed_at = |phi: f64, sign: f64| {
                let len = closing_distance(&g, a, phi, sign)?;
                let h = make(last, len - closing);
                let (pts, f) = h.at(a, phi, sign)?;
                (f.abs() < 1e-9).then(|| transmission(&h, &pts, a).unwrap())
            };
            for sign in [1.0, -1.0] {
                for phi in extrema(&g, a, sign) {
                    let Some(t0) = closed_at(phi, sign) else { continue };
                    assert!(t0 < 1e-5, "index {t0} at a turning point");
                    let near: Vec<f64> = [1e-4, 1e-5]
                        .iter()
                        .filter_map(|&d| closed_at(phi + d, sign).map(|t| t / d))
                        .collect();
                    if let [a1, a2] = near[..] {
                        assert!(a1 > 0.0 && (a1 / a2 - 1.0).abs() < 0.2, "index / δ: {a1} and {a2}");
                    }
                    counts[0] += 1;
                }
                for &e in g.inner(a).ends().iter() {
                    // Just inside the branch: the inner dyad all but folded.
                    let phi = [e + 1e-9, e - 1e-9].into_iter().find(|&p| g.at(a, p, sign).is_some());
                    let Some(t) = phi.and_then(|p| closed_at(p, sign)) else {
                        continue;
                    };
                    counts[1] += 1;
                    if t > 1e-2 {
                        counts[2] += 1;
                    }
                }
            }
        }
        let mut r = Rng::new(5);
        let v = |r: &mut Rng| Vec2::new(r.range(-150.0, 150.0), r.range(-150.0, 150.0));
        let (mut triads, mut loops) = ([0usize; 3], [0usize; 3]);
        for _ in 0..150 {
            let (tp, ta) = (triad_params(&mut r), [v(&mut r), v(&mut r), v(&mut r)]);
            at_turning(&|m, d| triad_with(tp, m, d), &ta, &mut triads);
            let (fp, fa) = (four_loop_params(&mut r), [v(&mut r), v(&mut r)]);
            at_turning(&|m, d| four_loop_with(fp, m, d), &fa, &mut loops);
        }
        for (what, c) in [("triads", triads), ("four-loop groups", loops)] {
            assert!(c[0] > 50 && c[1] > 50, "{what}: {c:?}");
            // Regular where the inner dyad folds: all but the odd pose that happens to
            // lie near a turning point too.
            assert!(c[2] as f64 >= 0.9 * c[1] as f64, "{what}: {c:?}");
        }
    }
}

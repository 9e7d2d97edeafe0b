//! Every assembly of a general group at one pose of its known joints (a scan over its
//! cut angles, polished by Newton's method), one assembly followed as the known joints
//! move, and the nearest miss where the group cannot close.

use super::closure::{self, Joints, Lu};
use super::plan::{MAX_CUTS, MAX_DYADS, Opened, Plan};
use super::{GeneralConst, MAX_KNOWN, MAX_ROWS, Topology};
use crate::geom::Vec2;
use std::cell::RefCell;
use std::collections::HashMap;
use std::f64::consts::TAU;

/// A two- or three-cut grid of one branch combination: each point opened, the cut
/// angles of a point, points per angle, and the roots polished from points so far.
struct Grid<'a> {
    values: &'a [Option<Node>],
    angle: &'a dyn Fn(usize) -> [f64; MAX_CUTS],
    n: usize,
    memo: &'a RefCell<HashMap<usize, Option<Root>>>,
}

/// One assembly: its joints (mm), placed and known.
#[derive(Clone, Copy, Debug)]
pub(super) struct Root {
    pub joints: Joints,
}

/// What the scan keeps of the group opened at a grid point: the residuals, the miss
/// and each dyad's slack (see [`Opened`]), not the joints (reopened where a root is
/// polished from the point).
#[derive(Clone, Copy, Debug)]
struct Node {
    residuals: [f64; MAX_CUTS],
    miss: f64,
    slack: [f64; MAX_DYADS],
}

impl From<Opened> for Node {
    fn from(o: Opened) -> Self {
        Node {
            residuals: o.residuals,
            miss: o.miss,
            slack: o.slack,
        }
    }
}

/// Scans this thread keeps, newest last: a scan is a pure function of the group's
/// topology, shapes and known joints, so one asked again with exactly the same inputs
/// (bit for bit) is answered from here. Synthesis asks twice per candidate — its
/// feasibility sweep and its objective both start from the first pose — and finding
/// dimensions asks once for each of three sweeps from the same pose.
const REMEMBERED: usize = 8;

/// What a scan was asked: the topology, the shapes' and known joints' bits.
#[derive(PartialEq)]
struct Asked {
    t: Topology,
    shapes: [u64; MAX_ROWS],
    size: u64,
    known: [(u64, u64); MAX_KNOWN],
}

thread_local! {
    static SCANS: RefCell<Vec<(Asked, Vec<Root>)>> = const { RefCell::new(Vec::new()) };
}

/// The roots `scan` gives for `t`, `c` and `known`, from this thread's recent scans
/// where it asked the same before (see [`REMEMBERED`]).
pub(super) fn remembered(t: &Topology, c: &GeneralConst, known: &[Vec2], scan: impl FnOnce() -> Vec<Root>) -> Vec<Root> {
    let mut bits = [(0, 0); MAX_KNOWN];
    for (b, k) in bits.iter_mut().zip(known) {
        *b = (k.x.to_bits(), k.y.to_bits());
    }
    let asked = Asked {
        t: *t,
        shapes: c.v.map(f64::to_bits),
        size: c.size.to_bits(),
        known: bits,
    };
    if let Some(r) = SCANS.with_borrow(|m| m.iter().find(|(a, _)| *a == asked).map(|(_, r)| r.clone())) {
        return r;
    }
    let roots = scan();
    SCANS.with_borrow_mut(|m| {
        if m.len() == REMEMBERED {
            m.remove(0);
        }
        m.push((asked, roots.clone()));
    });
    roots
}

/// Grid points per cut angle for one, two and three cuts. One cut samples every half
/// degree as the triad's scan does; two and three take coarser grids, as each cell's
/// roots are found by Newton's method from the cell rather than bracketed. One grid for
/// every use, so that a mode numbers the same assembly wherever it is read.
fn grid(cuts: usize) -> usize {
    match cuts {
        1 => 720,
        2 => 96,
        _ => 32,
    }
}

/// Where the grid starts: the direction from the first known joint to the second, so
/// that turning the whole group turns its scan with it.
fn start(known: &[Vec2]) -> f64 {
    match known {
        [a, b, ..] => (*b - *a).angle(),
        _ => 0.0,
    }
}

/// The scan's context: the group, its shapes, its plan and its known joints.
pub(super) struct Scan<'a> {
    pub t: &'a Topology,
    pub c: &'a GeneralConst,
    pub plan: &'a Plan,
    pub known: &'a [Vec2],
}

impl Scan<'_> {
    /// The group opened with every dyad closing.
    fn open(&self, phis: &[f64], signs: u32) -> Option<Opened> {
        self.relaxed(phis, signs).filter(|o| o.miss == 0.0)
    }
    /// The group opened, dyads that do not close taking their nearest miss.
    fn relaxed(&self, phis: &[f64], signs: u32) -> Option<Opened> {
        self.plan.open(self.t, self.c, self.known, phis, signs)
    }
    fn tolerance(&self) -> f64 {
        1e-6 * (1.0 + self.c.size)
    }

    /// Every assembly, in scan order: by dyad branches, then by cut angles from
    /// [`start`] (so the order does not depend on the grid).
    pub fn roots(&self) -> Vec<Root> {
        let (cuts, n) = (self.plan.cuts, grid(self.plan.cuts));
        let mut roots: Vec<Root> = Vec::new();
        if cuts == 0 {
            if let Some(r) = self.open(&[], 0).and_then(|o| self.polish(o.joints)) {
                roots.push(r);
            }
            return roots;
        }
        let s0 = start(self.known);
        let nodes = n.pow(cuts as u32);
        let angle = |node: usize| -> [f64; MAX_CUTS] {
            let mut phis = [0.0; MAX_CUTS];
            let mut rest = node;
            for p in phis.iter_mut().take(cuts) {
                *p = s0 + TAU * (rest % n) as f64 / n as f64;
                rest /= n;
            }
            phis
        };
        for signs in 0..1u32 << self.plan.dyads {
            let values: Vec<Option<Node>> = (0..nodes)
                .map(|k| self.relaxed(&angle(k)[..cuts], signs).map(Node::from))
                .collect();
            let found = if cuts == 1 {
                self.one_cut(&values, (s0, TAU / n as f64), signs)
            } else {
                // A grid point is a corner of 2^cuts cells: its polish is kept for each.
                let memo = RefCell::new(HashMap::new());
                let grid = Grid { values: &values, angle: &angle, n, memo: &memo };
                (0..nodes)
                    .flat_map(|cell| self.cell_roots(&grid, &corners(cell, n, cuts)[..1 << cuts], signs))
                    .collect()
            };
            for r in found {
                self.add(&mut roots, r);
            }
        }
        self.sorted(roots)
    }

    /// Adds a root unless it is one already found; of two finds of one root, the one
    /// that closes better stays (Newton's method from a far start near a turning point
    /// stops a little short of rounding).
    fn add(&self, roots: &mut Vec<Root>, r: Root) {
        let tol = self.tolerance();
        match roots.iter_mut().find(|q| same(self.t, &q.joints, &r.joints, tol)) {
            Some(q) => {
                if closure::error(self.t, self.c, &r.joints) < closure::error(self.t, self.c, &q.joints) {
                    *q = r;
                }
            }
            None => roots.push(r),
        }
    }

    fn sorted(&self, mut roots: Vec<Root>) -> Vec<Root> {
        let s0 = start(self.known);
        let key = |r: &Root| {
            let (phis, signs) = self.plan.cut_of(self.t, &r.joints);
            let wrapped = phis.map(|p| (p - s0).rem_euclid(TAU));
            (signs, wrapped)
        };
        roots.sort_by(|a, b| {
            let (ka, kb) = (key(a), key(b));
            ka.0.cmp(&kb.0).then_with(|| {
                ka.1.iter()
                    .zip(&kb.1)
                    .map(|(x, y)| x.total_cmp(y))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
        });
        roots
    }

    /// The roots a grid cell holds on two or three cuts. Where every corner closes its
    /// dyads and every residual changes sign over them, by Newton's method on the cut
    /// angles from the cell's middle. Where some corners close and some do not (a dyad
    /// folds inside the cell, and beside a fold the residuals change too fast for the
    /// corners to bracket a root), by Newton's method on the closure from the closing
    /// corner nearest to closing the group and from the other corner nearest to it.
    /// Where none closes but the residuals of their nearest misses change sign, from the
    /// corner that misses least, if it misses by less than the cell could change (a
    /// stretch where the dyads close, too thin for the grid).
    fn cell_roots(&self, grid: &Grid, corners: &[usize], signs: u32) -> Vec<Root> {
        let (cuts, angle) = (self.plan.cuts, grid.angle);
        let h = TAU / grid.n as f64;
        let opened: Vec<(usize, &Node)> =
            corners.iter().filter_map(|&k| grid.values[k].as_ref().map(|o| (k, o))).collect();
        let off = |o: &Node| o.miss + o.residuals[..cuts].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let best = |closing: bool| {
            opened
                .iter()
                .filter(|(_, o)| (o.miss == 0.0) == closing)
                .min_by(|a, b| off(a.1).total_cmp(&off(b.1)))
                .copied()
        };
        let from = |(k, o): (usize, &Node)| {
            if let Some(r) = grid.memo.borrow().get(&k) {
                return *r;
            }
            let r = (o.miss <= 4.0 * h * (1.0 + self.c.size))
                .then(|| self.relaxed(&angle(k)[..cuts], signs).and_then(|q| self.polish(q.joints)))
                .flatten();
            grid.memo.borrow_mut().insert(k, r);
            r
        };
        let closing = opened.iter().filter(|(_, o)| o.miss == 0.0).count();
        if closing > 0 && closing < corners.len() {
            return [best(true), best(false)].into_iter().flatten().filter_map(from).collect();
        }
        // Each residual changes sign over the corners, or keeps it but comes within a
        // tenth of what the cell could change of zero (its zero curve folds inside the
        // cell: a close pair of roots, all corners on one side).
        let reach = 0.1 * h * (1.0 + self.c.size);
        let (mut changes, mut dip) = (!opened.is_empty(), false);
        for i in 0..cuts {
            let lo = opened.iter().map(|(_, o)| o.residuals[i]).fold(f64::INFINITY, f64::min);
            let hi = opened.iter().map(|(_, o)| o.residuals[i]).fold(f64::NEG_INFINITY, f64::max);
            if !(lo <= 0.0 && hi >= 0.0) {
                let near = lo.abs().min(hi.abs()) <= reach;
                changes &= near;
                dip |= near;
            }
        }
        if !changes {
            return Vec::new();
        }
        if dip && closing == corners.len() {
            let mut out: Vec<Root> = opened.iter().copied().filter_map(from).collect();
            out.extend(self.bracketed((angle(corners[0]), h), signs));
            return out;
        }
        if closing == corners.len() {
            // Beside a fold the residuals bend sharply, and Newton's method on the cut
            // angles can leave the cell: the corner nearest closing is tried as well.
            let from_corner = best(true).and_then(from);
            return self.bracketed((angle(corners[0]), h), signs).into_iter().chain(from_corner).collect();
        }
        best(false).and_then(from).into_iter().collect()
    }

    /// The root of a cell whose corners all open (lowest corner `a`, side `h`), by
    /// Newton's method on the cut angles from its middle.
    fn bracketed(&self, (a, h): ([f64; MAX_CUTS], f64), signs: u32) -> Option<Root> {
        let mut mid = a;
        for p in mid.iter_mut().take(self.plan.cuts) {
            *p += 0.5 * h;
        }
        self.cut_newton(mid, h, signs)
    }

    /// On one cut, every root of one branch combination: the grid's stretches searched
    /// ([`Scan::stretch`]); round each sample where the dyads' slack comes nearest zero
    /// without changing sign between samples (a dyad may fold and unfold between them,
    /// opening or closing a stretch too short for the grid), the slack taken to its
    /// extreme by golden sections and, where that crosses zero, the stretches on either
    /// side of it searched up to their ends; and close pairs of roots by [`Scan::dips`].
    fn one_cut(&self, values: &[Option<Node>], (s0, h): (f64, f64), signs: u32) -> Vec<Root> {
        let n = values.len();
        let mut out = self.stretch(values, (s0, h), signs);
        // Beside a stretch where the dyads do not close, stretches too short for the
        // grid: 32 finer samples on each step with an end that misses closing by less
        // than the step could change.
        let miss = |k: usize| values[k % n].as_ref().map_or(f64::INFINITY, |o| o.miss);
        let near = 4.0 * h * (1.0 + self.c.size);
        for k in 0..n {
            let (a, b) = (miss(k), miss(k + 1));
            if (a > 0.0 || b > 0.0) && a.min(b) <= near {
                let x = s0 + h * k as f64;
                let fine: Vec<Option<Node>> = (0..=32)
                    .map(|i| self.relaxed(&[x + h * i as f64 / 32.0], signs).map(Node::from))
                    .collect();
                out.extend(self.stretch(&fine, (x, h / 32.0), signs));
            }
        }
        // Each dyad's slack, and the least of them (where every dyad closes).
        for d in 0..=self.plan.dyads {
            let slack = |k: usize| values[k % n].as_ref().map_or(f64::NAN, |o| self.slack(o, d));
            for k in 0..n {
                let (a, b, c) = (slack(k + n - 1), slack(k), slack(k + 1));
                let same = (a > 0.0) == (b > 0.0) && (b > 0.0) == (c > 0.0);
                if same && b.abs() <= a.abs() && b.abs() <= c.abs() {
                    out.extend(self.fold_pair(s0 + h * k as f64, h, (d, b.signum()), signs));
                }
            }
        }
        out.extend(self.dips(values, (s0, h), signs));
        out
    }

    /// Dyad `d`'s slack, or the least over the dyads for `d` past the last.
    fn slack(&self, o: &Node, d: usize) -> f64 {
        let all = &o.slack[..self.plan.dyads.min(o.slack.len())];
        all.get(d).copied().unwrap_or_else(|| all.iter().copied().fold(f64::INFINITY, f64::min))
    }

    /// Round a sample `x` where dyad `d`'s slack (of sign `s` there) comes nearest zero:
    /// the slack taken to its extreme by golden sections and, where that crosses zero
    /// (the dyad folds twice between samples), the stretches on either side of it
    /// searched up to their ends.
    fn fold_pair(&self, x: f64, h: f64, (d, s): (usize, f64), signs: u32) -> Vec<Root> {
        let g = |y: f64| self.relaxed(&[y], signs).map(|o| s * self.slack(&Node::from(o), d));
        let Some((y, m)) = golden(&g, x - h, x + h) else { return Vec::new() };
        if m > 0.0 {
            return Vec::new();
        }
        let mut out = Vec::new();
        if s < 0.0 {
            // A stretch where the dyad closes round y: both halves up to its ends.
            out.extend(self.to_edge(y, x - h, signs));
            out.extend(self.to_edge(y, x + h, signs));
        } else {
            // A gap round y: each side's stretch up to it.
            out.extend(self.to_edge(x - h, y, signs));
            out.extend(self.to_edge(x + h, y, signs));
        }
        out
    }

    /// The roots on samples `values` at `s0 + k·h` (the last one joined to the first when
    /// they go round the circle): sign changes of the residual between samples where the
    /// dyads close bisected, and between such a sample and the end of its stretch.
    fn stretch(&self, values: &[Option<Node>], (s0, h): (f64, f64), signs: u32) -> Vec<Root> {
        let n = values.len();
        let round = (h * n as f64 - TAU).abs() < 1e-9;
        let f = |k: usize| values[k % n].as_ref().filter(|o| o.miss == 0.0).map(|o| o.residuals[0]);
        let mut out = Vec::new();
        for k in 0..if round { n } else { n - 1 } {
            let x = s0 + h * k as f64;
            match (f(k), f(k + 1)) {
                (Some(a), Some(b)) if (a <= 0.0) != (b <= 0.0) || a == 0.0 => out.extend(self.bisect((x, a), h, signs)),
                (Some(_), None) => out.extend(self.to_edge(x, x + h, signs)),
                (None, Some(_)) => out.extend(self.to_edge(x + h, x, signs)),
                _ => {}
            }
        }
        out
    }

    /// The roots between a sample `x` where the dyads close and the end of that stretch
    /// towards `outside`: f sampled at 32 points packed towards the end (where a dyad
    /// folds, f changes like the square root of the distance), each sign change bisected,
    /// and the end itself where f vanishes there.
    fn to_edge(&self, x: f64, outside: f64, signs: u32) -> Vec<Root> {
        let e = self.edge(outside, x, signs);
        let k = 32;
        let at = |i: usize| {
            let u = 1.0 - i as f64 / k as f64;
            x + (e - x) * (1.0 - u * u)
        };
        let f = |y: f64| self.open(&[y], signs).map(|o| o.residuals[0]);
        let mut out = Vec::new();
        let mut before = f(x).map(|v| (x, v));
        for i in 1..=k {
            let y = at(i);
            let now = f(y).map(|v| (y, v));
            if let (Some((ya, fa)), Some((yb, fb))) = (before, now)
                && ((fa <= 0.0) != (fb <= 0.0) || fb == 0.0)
            {
                out.extend(self.bisect((ya, fa), yb - ya, signs));
            }
            before = now;
        }
        out
    }

    /// On one cut, the pairs of roots closer than the grid: where |f| has a minimum at a
    /// sample between two of the same sign (or beside the end of the stretch where the
    /// dyads close, found by bisection), f is minimised (golden sections) between them,
    /// and where it changes sign there both roots are bisected.
    fn dips(&self, values: &[Option<Node>], (s0, h): (f64, f64), signs: u32) -> Vec<Root> {
        let n = values.len();
        let f = |k: usize| values[k % n].as_ref().filter(|o| o.miss == 0.0).map(|o| o.residuals[0]);
        let mut out = Vec::new();
        for k in 0..n {
            let Some(b) = f(k) else { continue };
            let x = s0 + h * k as f64;
            let below = |v: Option<f64>| v.is_none_or(|v| (v > 0.0) == (b > 0.0) && b.abs() < v.abs());
            let (before, after) = (f(k + n - 1), f(k + 1));
            if !(below(before) && below(after)) || (before.is_none() && after.is_none()) {
                continue;
            }
            let s = b.signum();
            let g = |x: f64| self.open(&[x], signs).map(|o| s * o.residuals[0]);
            let lo = if before.is_some() { x - h } else { self.edge(x - h, x, signs) };
            let hi = if after.is_some() { x + h } else { self.edge(x + h, x, signs) };
            let (Some(glo), Some(ghi)) = (g(lo), g(hi)) else { continue };
            let Some((xm, fm)) = golden(&g, lo, hi) else { continue };
            if fm < 0.0 {
                out.extend(self.bisect((lo, s * glo), xm - lo, signs));
                out.extend(self.bisect((xm, s * fm), hi - xm, signs));
            } else if glo < 0.0 || ghi < 0.0 {
                out.extend(self.bisect((lo, s * glo), hi - lo, signs));
            }
        }
        out
    }

    /// Where the dyads first stop closing going from `inside` (they close) towards
    /// `outside` (they do not): the first of 16 steps that fails, then bisection to
    /// 1e-13 rad; on the side where they close.
    fn edge(&self, outside: f64, inside: f64, signs: u32) -> f64 {
        let closes = |y: f64| self.open(&[y], signs).is_some();
        let (mut a, mut b) = (inside, outside);
        for i in 1..=16 {
            let y = inside + (outside - inside) * i as f64 / 16.0;
            if !closes(y) {
                b = y;
                break;
            }
            a = y;
        }
        for _ in 0..60 {
            let mid = 0.5 * (a + b);
            if closes(mid) {
                a = mid;
            } else {
                b = mid;
            }
            if (a - b).abs() <= 1e-13 {
                break;
            }
        }
        a
    }

    /// The root between φ and φ + h (f(φ) = `f0`, opposite in sign to f(φ + h)), by the
    /// Illinois method, polished.
    fn bisect(&self, (x0, f0): (f64, f64), h: f64, signs: u32) -> Option<Root> {
        let f = |x: f64| self.open(&[x], signs).map(|o| o.residuals[0]);
        let (mut a, mut fa, mut b, mut fb) = (x0, f0, x0 + h, f(x0 + h)?);
        let mut side = 0;
        for _ in 0..100 {
            let x = if fa == fb { 0.5 * (a + b) } else { (a * fb - b * fa) / (fb - fa) };
            let fx = f(x)?;
            if fx == 0.0 || (b - a).abs() <= 1e-15 {
                a = x;
                break;
            }
            if (fx < 0.0) == (fb < 0.0) {
                (b, fb) = (x, fx);
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            } else {
                (a, fa) = (x, fx);
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            }
        }
        self.polish(self.open(&[a], signs)?.joints)
    }

    /// Newton's method on the cut angles (finite-difference Jacobian) from `x`, steps at
    /// most two grid cells, halved where they leave the angles at which the dyads close;
    /// polished when the residuals vanish.
    fn cut_newton(&self, mut x: [f64; MAX_CUTS], h: f64, signs: u32) -> Option<Root> {
        let cuts = self.plan.cuts;
        let done = 1e-10 * (1.0 + self.c.size);
        for _ in 0..30 {
            let o = self.open(&x[..cuts], signs)?;
            let f = o.residuals;
            if f[..cuts].iter().all(|v| v.abs() <= done) {
                return self.polish(o.joints);
            }
            let mut jac = [[0.0; MAX_ROWS]; MAX_ROWS];
            for i in 0..cuts {
                let mut y = x;
                let mut d = 1e-7;
                y[i] += d;
                let g = match self.open(&y[..cuts], signs) {
                    Some(g) => g.residuals,
                    None => {
                        d = -1e-7;
                        y[i] = x[i] + d;
                        self.open(&y[..cuts], signs)?.residuals
                    }
                };
                for r in 0..cuts {
                    jac[r][i] = (g[r] - f[r]) / d;
                }
            }
            let mut rhs = [0.0; MAX_ROWS];
            rhs[..cuts].copy_from_slice(&f[..cuts]);
            let dx = Lu::new(jac, cuts)?.solve(&rhs);
            let big = dx[..cuts].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut damp = if big > 2.0 * h { 2.0 * h / big } else { 1.0 };
            let mut y = x;
            for _ in 0..20 {
                for i in 0..cuts {
                    y[i] = x[i] - damp * dx[i];
                }
                if self.open(&y[..cuts], signs).is_some() {
                    break;
                }
                damp *= 0.5;
            }
            x = y;
        }
        None
    }

    /// Newton's method on the closure from `joints` (a few steps): the root it reaches.
    fn polish(&self, mut joints: Joints) -> Option<Root> {
        closure::newton(self.t, self.c, &mut joints, 30)?;
        Some(Root { joints })
    }
}

/// The minimum of `g` on [lo, hi] by golden sections (to 1e-15 rad): its place and value.
fn golden(g: &dyn Fn(f64) -> Option<f64>, mut lo: f64, mut hi: f64) -> Option<(f64, f64)> {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut f1, mut f2) = (g(x1)?, g(x2)?);
    for _ in 0..80 {
        if f1 < 0.0 || f2 < 0.0 || hi - lo <= 1e-15 {
            break;
        }
        if f1 < f2 {
            (hi, x2, f2) = (x2, x1, f1);
            x1 = hi - r * (hi - lo);
            f1 = g(x1)?;
        } else {
            (lo, x1, f1) = (x1, x2, f2);
            x2 = lo + r * (hi - lo);
            f2 = g(x2)?;
        }
    }
    Some(if f1 < f2 { (x1, f1) } else { (x2, f2) })
}

/// The grid nodes at the corners of cell `cell` (its lowest corner), wrapping round.
fn corners(cell: usize, n: usize, cuts: usize) -> [usize; 8] {
    let mut digits = [0usize; MAX_CUTS];
    let mut rest = cell;
    for d in digits.iter_mut().take(cuts) {
        *d = rest % n;
        rest /= n;
    }
    std::array::from_fn(|bits| {
        let mut node = 0;
        for i in (0..cuts).rev() {
            let d = (digits[i] + (bits >> i & 1)) % n;
            node = node * n + d;
        }
        node
    })
}

/// True when two poses put every placed joint within `tol` (mm).
pub(super) fn same(t: &Topology, a: &Joints, b: &Joints, tol: f64) -> bool {
    (0..t.placed()).all(|j| (a[j] - b[j]).norm() <= tol)
}

/// The largest distance (mm) a placed joint moves between two poses.
pub(super) fn apart(t: &Topology, a: &Joints, b: &Joints) -> f64 {
    (0..t.placed()).map(|j| (a[j] - b[j]).norm()).fold(0.0, f64::max)
}

/// The index of the root nearest `p` (sum of squared joint distances).
pub(super) fn nearest(t: &Topology, roots: &[Root], p: &Joints) -> Option<usize> {
    let d = |r: &Root| (0..t.placed()).map(|j| (r.joints[j] - p[j]).norm2()).sum::<f64>();
    (0..roots.len()).min_by(|&a, &b| d(&roots[a]).total_cmp(&d(&roots[b])))
}

/// How much faster (mm per mm) the placed joints may move than the known joints in one
/// step of [`follow`]: past it the step is halved, and where halving does not help the
/// followed assembly ends (the linkage would lock) rather than jump to another.
const MAX_SPEED_RATIO: f64 = 25.0;
/// Slack (a fraction of the group's size) a joint may move beyond the speed ratio in one
/// step, for levers pivoted near a known joint that barely moves.
const SLACK: f64 = 0.005;
/// Halvings of a step before the followed assembly is declared ended (a 64th of it).
const MAX_HALVINGS: u32 = 6;

/// The assembly `from` (closed with known joints `a0`) followed to known joints `a1`
/// along the straight path between them, by Newton's method on the closure: a whole
/// step first, halved where Newton's method does not converge close by or converges
/// with the determinant's sign changed (past a turning point, onto another assembly),
/// doubled again after a success. `None` when the smallest step fails.
pub(super) fn follow(t: &Topology, c: &GeneralConst, (a0, a1): (&[Vec2], &[Vec2]), from: &Joints) -> Option<Root> {
    let sign = Lu::new(closure::jacobian(t, c, from), t.rows())?.sign;
    let size = 1.0 + c.size;
    let smallest = 1.0 / f64::from(1u32 << MAX_HALVINGS);
    let (mut at, mut h, mut pts) = (0.0f64, 1.0f64, *from);
    loop {
        let to = (at + h).min(1.0);
        let mut next = pts;
        let mut moved = 0.0f64;
        for i in 0..t.known() {
            let k = a0[i] + to * (a1[i] - a0[i]);
            moved = moved.max((k - pts[t.placed() + i]).norm());
            next[t.placed() + i] = k;
        }
        let reach = (MAX_SPEED_RATIO * moved + SLACK * size).min(0.2 * size);
        let ok = closure::newton(t, c, &mut next, 12).is_some_and(|s| s == sign) && apart(t, &next, &pts) <= reach;
        if ok && to >= 1.0 {
            return Some(Root { joints: next });
        }
        if ok {
            (at, pts) = (to, next);
            h = (2.0 * h).min(1.0);
        } else if h <= smallest {
            return None;
        } else {
            h *= 0.5;
        }
    }
}

/// The pose nearest to closing from `from` (at most `iterations` Levenberg–Marquardt
/// steps on the closure rows, known joints kept, ending where a step gains less than
/// 1e-6 of the squared error) and its largest row error (mm): where the group cannot
/// close, joints that move continuously with the parameters. A warm start (the sample
/// before's miss) needs few steps.
pub(super) fn nearest_miss(t: &Topology, c: &GeneralConst, from: &Joints, iterations: usize) -> (Joints, f64) {
    let n = t.rows();
    let mut p = *from;
    let mut lambda = 1e-3;
    let cost = |p: &Joints| closure::rows(t, c, p)[..n].iter().map(|x| x * x).sum::<f64>();
    let mut now = cost(&p);
    for _ in 0..iterations {
        let (r, jac) = (closure::rows(t, c, &p), closure::jacobian(t, c, &p));
        let mut normal = [[0.0; MAX_ROWS]; MAX_ROWS];
        let mut g = [0.0; MAX_ROWS];
        for i in 0..n {
            for j in 0..n {
                normal[i][j] = (0..n).map(|k| jac[k][i] * jac[k][j]).sum();
            }
            g[i] = (0..n).map(|k| jac[k][i] * r[k]).sum();
        }
        let mut damped = normal;
        for i in 0..n {
            damped[i][i] += lambda * (1.0 + normal[i][i]);
        }
        let Some(lu) = Lu::new(damped, n) else { break };
        let dx = lu.solve(&g);
        let mut q = p;
        for j in 0..t.placed() {
            q[j] = p[j] - Vec2::new(dx[2 * j], dx[2 * j + 1]);
        }
        let next = cost(&q);
        let gain = now - next;
        if next < now {
            (p, now) = (q, next);
            lambda *= 0.3;
        } else {
            lambda *= 10.0;
        }
        // At rounding, stuck, or barely moving (a warm start from the sample before is
        // already at its minimum).
        if now <= 1e-26 * (1.0 + c.size).powi(2) || lambda > 1e12 || (gain > 0.0 && gain <= 1e-6 * now) {
            break;
        }
    }
    (p, closure::error(t, c, &p))
}

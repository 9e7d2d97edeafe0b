//! How a general group is cut open: which link angles to set so that the rest follows
//! by dyads in closed form, and the residuals that vanish where the group closes.
//!
//! With some links positioned and some joints known, three moves position more:
//! - a link with two known joints is positioned by them; the base line's length then
//!   gives a residual (their distance against the link's),
//! - a joint on two unpositioned links that each have one known joint closes a dyad
//!   (two branches) and positions both,
//! - a link with one known joint is cut: its angle becomes a variable.
//!
//! A joint a newly positioned link puts where another link already put it gives two
//! residuals (its coordinates' mismatch). The plan takes the fewest cuts, then the
//! fewest dyads; with no degree of freedom the residuals number the cuts.

use super::closure::Joints;
use super::{GeneralConst, MAX_JOINTS, MAX_LINKS, Topology, cdiv, cmul};
use crate::geom::Vec2;

/// The most cut angles a plan may take.
pub(super) const MAX_CUTS: usize = 3;
/// The most dyads a plan may take (each positions two links).
pub(super) const MAX_DYADS: usize = MAX_LINKS / 2;

/// One move of a plan (see the module's text).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Move {
    /// Link `link` turned about its known joint `pivot` by the next cut angle.
    Cut { link: u8, pivot: u8 },
    /// Joint `joint` from link `u`'s known joint `ku` and link `v`'s `kv`, on the next
    /// branch.
    Dyad { joint: u8, u: u8, ku: u8, v: u8, kv: u8 },
    /// Link `link` positioned by its known joints `a` and `b`.
    Fix { link: u8, a: u8, b: u8 },
}

/// A way to cut a group open: its moves in order, its cut angles and its dyads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Plan {
    moves: [Option<Move>; MAX_LINKS],
    /// Cut angles (the scan's dimensions).
    pub cuts: usize,
    /// Dyads (each doubles the branches scanned).
    pub dyads: usize,
}

/// What is known while a plan is drawn up.
#[derive(Clone, Copy, Debug)]
struct State {
    known: u32,
    positioned: u16,
    residuals: usize,
    plan: Plan,
    next: usize,
}

impl State {
    fn push(&mut self, m: Move) {
        self.plan.moves[self.next] = Some(m);
        self.next += 1;
    }
    /// Positions link `l`, `used` its joints the move placed it by.
    fn position(&mut self, t: &Topology, l: usize, used: u32) {
        for &m in t.members(l) {
            let bit = 1u32 << m;
            if self.known & bit != 0 && used & bit == 0 {
                self.residuals += 2;
            }
            self.known |= bit;
        }
        self.positioned |= 1 << l;
    }
    fn known_on<'t>(&self, t: &'t Topology, l: usize) -> impl Iterator<Item = u8> + 't {
        let known = self.known;
        t.member[l][..t.degree[l] as usize]
            .iter()
            .copied()
            .filter(move |&m| known >> m & 1 == 1)
    }
    fn is_positioned(&self, l: usize) -> bool {
        self.positioned >> l & 1 == 1
    }
    /// Takes every fix and dyad there is.
    fn propagate(&mut self, t: &Topology) {
        loop {
            if let Some((l, a, b)) = self.fixable(t) {
                self.push(Move::Fix { link: l as u8, a, b });
                self.residuals += 1;
                self.position(t, l, 1 << a | 1 << b);
            } else if let Some(m @ Move::Dyad { joint, u, ku, v, kv }) = self.dyad(t) {
                self.push(m);
                self.plan.dyads += 1;
                self.known |= 1 << joint;
                self.position(t, u as usize, 1 << ku | 1 << joint);
                self.position(t, v as usize, 1 << kv | 1 << joint);
            } else {
                return;
            }
        }
    }
    fn fixable(&self, t: &Topology) -> Option<(usize, u8, u8)> {
        (0..t.links()).filter(|&l| !self.is_positioned(l)).find_map(|l| {
            let mut k = self.known_on(t, l);
            Some((l, k.next()?, k.next()?))
        })
    }
    fn dyad(&self, t: &Topology) -> Option<Move> {
        (0..t.placed()).filter(|&j| self.known >> j & 1 == 0).find_map(|j| {
            let mut on = t.links_of(j);
            let (u, v) = (on.next()?, on.next()?);
            if self.is_positioned(u) || self.is_positioned(v) {
                return None;
            }
            let one = |l: usize| {
                let mut k = self.known_on(t, l);
                let first = k.next()?;
                k.next().is_none().then_some(first)
            };
            Some(Move::Dyad {
                joint: j as u8,
                u: u as u8,
                ku: one(u)?,
                v: v as u8,
                kv: one(v)?,
            })
        })
    }
}

/// The plan with the fewest cuts, then the fewest dyads (the first such in link
/// order); `None` when no plan of at most [`MAX_CUTS`] cuts positions every link with
/// as many residuals as cuts.
pub(super) fn plan(t: &Topology) -> Option<Plan> {
    let mut start = State {
        known: ((1u32 << t.known()) - 1) << t.placed(),
        positioned: 0,
        residuals: 0,
        plan: Plan {
            moves: [None; MAX_LINKS],
            cuts: 0,
            dyads: 0,
        },
        next: 0,
    };
    start.propagate(t);
    let mut best: Option<Plan> = None;
    search(t, start, &mut best);
    best
}

fn search(t: &Topology, s: State, best: &mut Option<Plan>) {
    let all = (1u16 << t.links()) - 1;
    if s.positioned == all {
        let better = best.is_none_or(|b| (s.plan.cuts, s.plan.dyads) < (b.cuts, b.dyads));
        if s.residuals == s.plan.cuts && better {
            *best = Some(s.plan);
        }
        return;
    }
    if s.plan.cuts == MAX_CUTS || best.is_some_and(|b| b.cuts <= s.plan.cuts) {
        return;
    }
    for l in (0..t.links()).filter(|&l| !s.is_positioned(l)) {
        let Some(pivot) = s.known_on(t, l).next() else { continue };
        let mut next = s;
        next.push(Move::Cut { link: l as u8, pivot });
        next.plan.cuts += 1;
        next.position(t, l, 1 << pivot);
        next.propagate(t);
        search(t, next, best);
    }
}

/// A link's pose: joint number k at `origin + rot·c_k` (complex product).
#[derive(Clone, Copy, Debug)]
struct Frame {
    origin: Vec2,
    rot: Vec2,
}

/// The joints and residuals of a cut-open group.
pub(super) struct Opened {
    /// Every joint (mm).
    pub joints: Joints,
    /// The residuals (mm), `cuts` of them.
    pub residuals: [f64; MAX_CUTS],
    /// How far (mm) the dyads that do not close miss closing, summed: 0 where every
    /// dyad closes. Such a dyad takes its joint on the line between its known joints'
    /// circles' nearest points, so the opened group is a start for Newton's method
    /// beside a stretch of cut angles too short for the grid to sample.
    pub miss: f64,
    /// Each dyad's closure slack (mm): how far the distance between its known joints is
    /// inside the range its links can span, negative where it does not close.
    /// Continuous in the cut angles, so its zeros (where the dyad folds) can be
    /// bracketed as the residuals' are.
    pub slack: [f64; MAX_DYADS],
}

/// What evaluating a plan fills in.
struct Work<'a> {
    t: &'a Topology,
    c: &'a GeneralConst,
    p: Joints,
    known: u32,
    res: [f64; MAX_CUTS],
    nres: usize,
    miss: f64,
    slack: [f64; MAX_DYADS],
    dyads: usize,
}

impl Work<'_> {
    fn put(&mut self, l: usize, f: Frame, used: u32) {
        let t = self.t;
        for (k, &m) in t.members(l).iter().enumerate() {
            let q = f.origin + cmul(f.rot, self.c.local(t, l, k));
            let bit = 1u32 << m;
            if self.known & bit != 0 {
                if used & bit == 0 {
                    let d = q - self.p[m as usize];
                    self.residual(d.x);
                    self.residual(d.y);
                }
            } else {
                self.p[m as usize] = q;
                self.known |= bit;
            }
        }
    }
    fn residual(&mut self, x: f64) {
        if self.nres < MAX_CUTS {
            self.res[self.nres] = x;
        }
        self.nres += 1;
    }
    /// Link `l`'s frame with its joint number `ka` at `pa` and its base line turned so
    /// that joint number `kb` lies towards `pb`.
    fn frame_by(&self, l: usize, (ka, pa): (usize, Vec2), (kb, pb): (usize, Vec2)) -> Option<Frame> {
        let (ca, cb) = (self.c.local(self.t, l, ka), self.c.local(self.t, l, kb));
        let turn = cdiv(pb - pa, cb - ca)?;
        let rot = (1.0 / turn.norm()) * turn;
        Some(Frame {
            origin: pa - cmul(rot, ca),
            rot,
        })
    }
}

impl Plan {
    /// The group opened at cut angles `phis` (rad) with dyad branches `signs` (bit i set:
    /// dyad i on its negative side) and known joints `known` (mm); a dyad that does not
    /// close takes its nearest miss (see [`Opened::miss`]). `None` where a dyad's known
    /// joints coincide.
    pub fn open(&self, t: &Topology, c: &GeneralConst, known: &[Vec2], phis: &[f64], signs: u32) -> Option<Opened> {
        let mut w = Work {
            t,
            c,
            p: [Vec2::ZERO; MAX_JOINTS],
            known: 0,
            res: [0.0; MAX_CUTS],
            nres: 0,
            miss: 0.0,
            slack: [f64::INFINITY; MAX_DYADS],
            dyads: 0,
        };
        for (i, &a) in known.iter().enumerate() {
            w.p[t.placed() + i] = a;
            w.known |= 1 << (t.placed() + i);
        }
        let (mut cut, mut dyad) = (0, 0);
        for m in self.moves.iter().flatten() {
            match *m {
                Move::Cut { link, pivot } => {
                    let l = link as usize;
                    let k = t.index_on(l, pivot as usize)?;
                    let rot = Vec2::from_angle(phis[cut]);
                    cut += 1;
                    let f = Frame {
                        origin: w.p[pivot as usize] - cmul(rot, c.local(t, l, k)),
                        rot,
                    };
                    w.put(l, f, 1 << pivot);
                }
                Move::Dyad { joint, u, ku, v, kv } => {
                    let sign = if signs >> dyad & 1 == 0 { 1.0 } else { -1.0 };
                    dyad += 1;
                    w.dyad(joint as usize, (u as usize, ku as usize), (v as usize, kv as usize), sign)?;
                }
                Move::Fix { link, a, b } => {
                    let l = link as usize;
                    let (ka, kb) = (t.index_on(l, a as usize)?, t.index_on(l, b as usize)?);
                    let (pa, pb) = (w.p[a as usize], w.p[b as usize]);
                    w.residual((pb - pa).norm() - (c.local(t, l, kb) - c.local(t, l, ka)).norm());
                    let f = w.frame_by(l, (ka, pa), (kb, pb))?;
                    w.put(l, f, 1 << a | 1 << b);
                }
            }
        }
        (w.nres == self.cuts).then_some(Opened {
            joints: w.p,
            residuals: w.res,
            miss: w.miss,
            slack: w.slack,
        })
    }

    /// The cut angles and dyad branches at which [`Plan::open`] gives the closed pose
    /// `p`: each cut link's base-line angle, each dyad's side.
    pub fn cut_of(&self, t: &Topology, p: &Joints) -> ([f64; MAX_CUTS], u32) {
        let (mut phis, mut signs, mut cut, mut dyad) = ([0.0; MAX_CUTS], 0u32, 0, 0);
        for m in self.moves.iter().flatten() {
            match *m {
                Move::Cut { link, .. } => {
                    let l = link as usize;
                    let mm = t.members(l);
                    let along = p[mm[1] as usize] - p[mm[0] as usize];
                    phis[cut] = along.angle();
                    cut += 1;
                }
                Move::Dyad { joint, ku, kv, .. } => {
                    let (a, b) = (p[ku as usize], p[kv as usize]);
                    if (b - a).cross(p[joint as usize] - a) < 0.0 {
                        signs |= 1 << dyad;
                    }
                    dyad += 1;
                }
                Move::Fix { .. } => {}
            }
        }
        (phis, signs)
    }
}

impl Work<'_> {
    /// Joint `j` at its distances from `u`'s known joint and `v`'s (on the left of the
    /// line from the first to the second for sign +1), and both links positioned.
    fn dyad(&mut self, j: usize, (u, ku): (usize, usize), (v, kv): (usize, usize), sign: f64) -> Option<()> {
        let t = self.t;
        let (iu, ju) = (t.index_on(u, ku)?, t.index_on(u, j)?);
        let (iv, jv) = (t.index_on(v, kv)?, t.index_on(v, j)?);
        let ru = (self.c.local(t, u, ju) - self.c.local(t, u, iu)).norm();
        let rv = (self.c.local(t, v, jv) - self.c.local(t, v, iv)).norm();
        let (a, b) = (self.p[ku], self.p[kv]);
        let e = b - a;
        let d2 = e.norm2();
        if !(d2 > 0.0) {
            return None;
        }
        let x = (ru * ru - rv * rv + d2) / (2.0 * d2);
        let h2 = ru * ru / d2 - x * x;
        let d = d2.sqrt();
        let slack = (ru + rv - d).min(d - (ru - rv).abs());
        if self.dyads < MAX_DYADS {
            self.slack[self.dyads] = slack;
        }
        self.dyads += 1;
        if !(h2 >= 0.0) {
            self.miss += (-slack).max(0.0);
        }
        let q = a + x * e + (sign * h2.max(0.0).sqrt()) * e.perp();
        self.p[j] = q;
        self.known |= 1 << j;
        let fu = self.frame_by(u, (iu, a), (ju, q))?;
        self.put(u, fu, 1 << ku | 1 << j);
        let fv = self.frame_by(v, (iv, b), (jv, q))?;
        self.put(v, fv, 1 << kv | 1 << j);
        Some(())
    }
}

//! The class IV order-2 Assur group: four links in a closed loop X–Y–Z–W, the two
//! opposite links X and Z each carrying one outer joint to a known joint (A on X, B on
//! Z). X holds A, P (to Y) and Q (to W); Z holds B, R (to Y) and S (to W); the
//! couplers are Y = P–R and W = Q–S.
//!
//! Solved by cutting it open at X's angle (see the `cut` module): φ turns X about A
//! and gives P and Q, a dyad (P, B) gives R on one of its branches, the rigid link Z
//! gives S, and the group closes where |S − Q| equals W's length. Like the triad it has
//! up to six assembly modes, chosen and followed the same way. Velocities and
//! accelerations come from its eight distance constraints (three on each ternary link,
//! the two couplers).

use super::assur::{AssurKind, LegBuild, bits, misshapen};
use super::cut::{self, Cut, JointRates, Pair, SCAN};
use super::{BatchIo, Constants, CrankState, Group, GroupFailure, Matching, PoseFit, PoseSampler, Step};
use crate::geom::Vec2;
use crate::linkage::kinematics::{Motion, PoseError};
use crate::linkage::model::{JointId, LinkId, Linkage, LinkageBuilder, ModelError, ParamId, Unit, invalid};
use serde::{Deserialize, Serialize};

/// A class IV order-2 group.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FourLoop {
    /// The joints it places: P, Q (on X), R, S (on Z).
    pub joints: [JointId; 4],
    /// The known joints A (on X) and B (on Z).
    pub known: [JointId; 2],
    /// The links X, Z (each with an outer joint), then the couplers Y = P–R, W = Q–S.
    pub links: [LinkId; 4],
    /// |A P|, |A Q| (mm): X's sides at A.
    pub x_sides: [ParamId; 2],
    /// Angle at A from A→P to A→Q (rad, counter-clockwise).
    pub x_angle: ParamId,
    /// |B R|, |B S| (mm): Z's sides at B.
    pub z_sides: [ParamId; 2],
    /// Angle at B from B→R to B→S (rad, counter-clockwise).
    pub z_angle: ParamId,
    /// |P R|, |Q S| (mm): the couplers' lengths.
    pub couplers: [ParamId; 2],
    /// The assembly mode: index of the root, in scan order, at the first position
    /// solved without a previous pose.
    pub mode: usize,
}

/// A class IV order-2 group in a design file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FourLoopEntry {
    /// P, Q, R, S.
    pub joints: [String; 4],
    /// A, B.
    pub known: [String; 2],
    /// X, Z, Y, W.
    pub links: [String; 4],
    /// Parameters |AP|, |AQ|.
    pub x_sides: [String; 2],
    /// Parameter of the angle at A.
    pub x_angle: String,
    /// Parameters |BR|, |BS|.
    pub z_sides: [String; 2],
    /// Parameter of the angle at B.
    pub z_angle: String,
    /// Parameters |PR|, |QS|.
    pub couplers: [String; 2],
    /// Assembly mode (0-based root index).
    #[serde(default)]
    pub mode: usize,
}

/// Lengths (mm) and the two ternary links' shapes.
#[derive(Clone, Copy, Debug)]
pub struct FourLoopConst {
    /// |AP|, |AQ|, |BR|, |BS|, |PR|, |QS|.
    l: [f64; 6],
    /// cos and sin of the angles at A and B.
    x_rot: (f64, f64),
    z_rot: (f64, f64),
    /// |PQ| and |RS|.
    pq: f64,
    rs: f64,
}

impl FourLoopConst {
    /// The transmission index ([`super::Group::transmission`]) at placed joints
    /// `[P, Q, R, S]`, known joints `[A, B]`, in the rotations (ω_X, ω_Z) of X about A
    /// and Z about B: coupler Y's rate is ω_X·((P − A) × y) − ω_Z·((R − B) × y), y its
    /// unit line from R to P, and W's likewise with w from S to Q; taking one coupler
    /// out and stretching it at unit rate is a column of that 2×2 matrix's inverse, and
    /// cos α = 1/|v(P) − v(R)| (or |v(Q) − v(S)|) there. The smaller of the two; 0
    /// where the matrix is singular (a turning point).
    pub(super) fn transmission_at(&self, a: &[Vec2; 2], pts: &[Vec2; 4]) -> Option<f64> {
        if !cut::closes(self, pts, a) {
            return None;
        }
        let [p, q, r, s] = *pts;
        let (pa, qa, rb, sb) = (p - a[0], q - a[0], r - a[1], s - a[1]);
        let (y, w) = ((1.0 / self.l[4]) * (p - r), (1.0 / self.l[5]) * (q - s));
        let m = [[pa.cross(y), -rb.cross(y)], [qa.cross(w), -sb.cross(w)]];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let scale = self.l.iter().fold(0.0f64, |x, &l| x.max(l));
        if !(det.abs() > 1e-12 * scale * scale) {
            return Some(0.0);
        }
        // Columns of the inverse: (m11, −m10)/det stretches Y, (−m01, m00)/det W.
        let mut worst = 1.0f64;
        for (wx, wz, (e1, e2)) in [(m[1][1], -m[1][0], (pa, rb)), (-m[0][1], m[0][0], (qa, sb))] {
            let rel = (wx / det) * e1.perp() - (wz / det) * e2.perp();
            let speed = rel.norm();
            if speed > 0.0 {
                worst = worst.min(1.0 / speed);
            }
        }
        Some(worst.min(1.0))
    }

    pub(super) fn new(l: [f64; 6], x_angle: f64, z_angle: f64) -> Self {
        let side = |a: f64, b: f64, g: f64| (a * a + b * b - 2.0 * a * b * g.cos()).max(0.0).sqrt();
        let (xs, xc) = x_angle.sin_cos();
        let (zs, zc) = z_angle.sin_cos();
        Self {
            l,
            x_rot: (xc, xs),
            z_rot: (zc, zs),
            pq: side(l[0], l[1], x_angle),
            rs: side(l[2], l[3], z_angle),
        }
    }
}

impl Cut<2, 4> for FourLoopConst {
    fn at_dir(&self, a: &[Vec2; 2], u: Vec2, sign: f64) -> Option<([Vec2; 4], f64)> {
        let [ap, aq, br, bs, pr, qs] = self.l;
        let p = a[0] + ap * u;
        let q = a[0] + (aq * u).rotate_cs(self.x_rot.0, self.x_rot.1);
        let r = cut::inner_dyad(p, a[1], pr, br, sign)?;
        let s = a[1] + ((bs / br) * (r - a[1])).rotate_cs(self.z_rot.0, self.z_rot.1);
        Some(([p, q, r, s], (s - q).norm() - qs))
    }
    fn at_dir_both(&self, a: &[Vec2; 2], u: Vec2) -> [Option<([Vec2; 4], f64)>; 2] {
        let [ap, aq, br, bs, pr, qs] = self.l;
        let p = a[0] + ap * u;
        let q = a[0] + (aq * u).rotate_cs(self.x_rot.0, self.x_rot.1);
        let Some(both) = cut::inner_dyad_both(p, a[1], pr, br) else {
            return [None, None];
        };
        both.map(|r| {
            let s = a[1] + ((bs / br) * (r - a[1])).rotate_cs(self.z_rot.0, self.z_rot.1);
            Some(([p, q, r, s], (s - q).norm() - qs))
        })
    }
    fn start(&self, a: &[Vec2; 2]) -> f64 {
        (a[1] - a[0]).angle()
    }
    fn cut_of(&self, a: &[Vec2; 2], p: &[Vec2; 4]) -> (f64, f64) {
        let sign = if (a[1] - p[0]).cross(p[2] - p[0]) >= 0.0 { 1.0 } else { -1.0 };
        ((p[0] - a[0]).angle(), sign)
    }
    fn radius(&self) -> f64 {
        self.l[0]
    }
    fn inner(&self, a: &[Vec2; 2]) -> cut::Inner {
        cut::Inner {
            center: a[0],
            radius: self.l[0],
            known: a[1],
            l_from: self.l[4],
            l_known: self.l[2],
        }
    }
    /// Joints P, Q, R, S are 0–3, A and B 4 and 5: X's three sides, Z's, the couplers.
    fn pair(&self, r: usize) -> Pair {
        match r {
            0 => (0, 4, self.l[0]),
            1 => (1, 4, self.l[1]),
            2 => (0, 1, self.pq),
            3 => (2, 5, self.l[2]),
            4 => (3, 5, self.l[3]),
            5 => (2, 3, self.rs),
            6 => (0, 2, self.l[4]),
            _ => (1, 3, self.l[5]),
        }
    }
    /// The couplers Y and W (X and Z are ternary links).
    fn transmission_index(&self, a: &[Vec2; 2], p: &[Vec2; 4]) -> Option<f64> {
        self.transmission_at(a, p)
    }
    #[cfg(test)]
    fn members(&self) -> &'static [usize] {
        &[6, 7]
    }
    fn span(&self, a: &[Vec2; 2]) -> f64 {
        (a[1] - a[0]).norm()
    }
}

impl FourLoop {
    fn known_at(&self, pos: &[Vec2]) -> [Vec2; 2] {
        self.known.map(|j| pos[j])
    }

    fn consts(&self, v: &[f64]) -> FourLoopConst {
        let [ap, aq] = self.x_sides.map(|p| v[p]);
        let [br, bs] = self.z_sides.map(|p| v[p]);
        let [pr, qs] = self.couplers.map(|p| v[p]);
        FourLoopConst::new([ap, aq, br, bs, pr, qs], v[self.x_angle], v[self.z_angle])
    }

    /// The joint pairs of the six length parameters, in the constants' order.
    fn length_pairs(&self) -> [(JointId, JointId, ParamId); 6] {
        let ([p, q, r, s], [a, b]) = (self.joints, self.known);
        [
            (a, p, self.x_sides[0]),
            (a, q, self.x_sides[1]),
            (b, r, self.z_sides[0]),
            (b, s, self.z_sides[1]),
            (p, r, self.couplers[0]),
            (q, s, self.couplers[1]),
        ]
    }
}

impl Group for FourLoop {
    type Const = FourLoopConst;
    type Entry = FourLoopEntry;
    const KIND: &'static str = "four-loop";
    const ASSUR: Option<AssurKind> = Some(AssurKind {
        name: "four-loop",
        called: "a four-loop group",
        links: 4,
        // Class IV, order 2: four links in one loop, two outer joints.
        recognise: |s| s.links == 4 && s.inner_joints == 4,
        closed_form: false,
        build: atlas_four_loop,
    });

    fn placed(&self) -> &[JointId] {
        &self.joints
    }
    fn needs(&self) -> Vec<JointId> {
        self.known.to_vec()
    }
    fn positions_links(&self) -> Vec<LinkId> {
        self.links.to_vec()
    }
    fn fixes(&self, link: LinkId, j: JointId) -> bool {
        let ([p, q, r, s], [a, b]) = (self.joints, self.known);
        let on: [&[JointId]; 4] = [&[a, p, q], &[b, r, s], &[p, r], &[q, s]];
        (0..4).any(|i| link == self.links[i] && on[i].contains(&j))
    }
    fn lengths(&self) -> Vec<(JointId, JointId, ParamId)> {
        self.length_pairs().to_vec()
    }
    fn closes(&self) -> bool {
        true
    }
    fn name(&self, lk: &Linkage) -> String {
        let j = |x: JointId| lk.joints[x].as_str();
        format!("four-loop {}{}{}{}", j(self.joints[0]), j(self.joints[1]), j(self.joints[2]), j(self.joints[3]))
    }
    fn constants(&self, cx: &mut Constants<'_>) -> FourLoopConst {
        for (a, b, p) in self.length_pairs() {
            cx.known.push((a, b, cx.values[p]));
        }
        self.consts(cx.values)
    }
    fn place(&self, c: &FourLoopConst, _dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
        cut::place(c, (&self.joints, &self.known), self.mode, pos, None)
    }
    fn place_after(&self, c: &FourLoopConst, _dir: Vec2, pos: &mut [Vec2], before: &[Vec2]) -> Result<(), GroupFailure> {
        cut::place(c, (&self.joints, &self.known), self.mode, pos, Some(before))
    }
    fn place_batch(&self, c: &FourLoopConst, io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
        cut::place_batch(c, self.known, self.mode, io)
    }
    fn place_batch_relaxed(&self, c: &FourLoopConst, io: &mut BatchIo<'_>) -> Option<f64> {
        Some(cut::place_batch_relaxed(c, self.known, self.mode, io))
    }
    fn rates(&self, c: &FourLoopConst, _crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
        let JointRates { a, va, aa, p, v, acc } = cut::joint_rates(c, (&self.joints, &self.known), m)?;
        // X from A→P, Z from B→R, Y from P→R, W from Q→S.
        let frames = [
            ((a[0], p[0]), (va[0], v[0]), (aa[0], acc[0])),
            ((a[1], p[2]), (va[1], v[2]), (aa[1], acc[2])),
            ((p[0], p[2]), (v[0], v[2]), (acc[0], acc[2])),
            ((p[1], p[3]), (v[1], v[3]), (acc[1], acc[3])),
        ];
        for (link, (x, y, z)) in self.links.iter().zip(frames) {
            (m.omega[*link], m.alpha[*link]) = cut::link_rates(x, y, z);
        }
        Ok(())
    }
    fn reach(&self, _c: &FourLoopConst, _span_mm: f64) -> String {
        "it has no assembly: its loop cannot close".into()
    }
    fn margin(&self, c: &FourLoopConst, pos: &[Vec2]) -> Option<f64> {
        cut::margin(c, &self.known_at(pos), &self.joints.map(|j| pos[j]))
    }
    fn transmission(&self, c: &FourLoopConst, pos: &[Vec2]) -> Option<f64> {
        c.transmission_at(&self.known_at(pos), &self.joints.map(|j| pos[j]))
    }
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        for (a, b, p) in self.length_pairs() {
            let d = fit.dist(a, b)?;
            fit.assign(p, d)?;
        }
        let pose = fit.pose;
        let ([p, q, r, s], [a, b]) = (self.joints.map(|j| pose[j]), self.known_at(pose));
        fit.assign(self.x_angle, (q - a).angle() - (p - a).angle())?;
        fit.assign(self.z_angle, (s - b).angle() - (r - b).angle())?;
        let c = self.consts(&fit.values);
        let roots = cut::scan(&c, &[a, b], SCAN).0;
        if let Some(k) = cut::nearest(&roots, &[p, q, r, s]) {
            self.mode = k;
        }
        Ok(())
    }
    fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool {
        let [a, b] = self.known_at(&s.pose);
        let centre = 0.5 * (a + b);
        let half = 0.5 * (b - a).norm().max(1.0);
        // Each joint between its ternary link's known joint and the middle, jittered;
        // a fixed length (the user's thigh) puts the joint on its circle instead.
        for (k, &(from, j, param)) in self.length_pairs().iter().take(4).enumerate() {
            let base = if k < 2 { a } else { b };
            let spec = &s.lk.params[param];
            let towards = (centre - base).angle() + s.rng.range(-1.2, 1.2);
            let len = if spec.fixed { spec.lower } else { s.rng.range(0.4, 1.3) * half };
            s.pose[j] = s.pose[from] + len * Vec2::from_angle(towards);
        }
        for &(from, j, param) in &self.length_pairs()[4..] {
            let spec = &s.lk.params[param];
            if spec.fixed {
                let towards = (centre - s.pose[from]).angle() + s.rng.range(-1.2, 1.2);
                s.pose[j] = s.pose[from] + spec.lower * Vec2::from_angle(towards);
            }
        }
        let ok = |l: f64| (s.ranges.length.0..=s.ranges.length.1).contains(&l);
        let fixed_ok = |&(x, y, p): &(JointId, JointId, ParamId)| {
            let spec = &s.lk.params[p];
            !spec.fixed || ((s.pose[x] - s.pose[y]).norm() - spec.lower).abs() <= 1e-9 * spec.lower
        };
        self.length_pairs()
            .iter()
            .all(|pr| ok((s.pose[pr.0] - s.pose[pr.1]).norm()) && fixed_ok(pr))
    }
    fn to_entry(&self, lk: &Linkage) -> FourLoopEntry {
        let j = |x: JointId| lk.joints[x].clone();
        let p = |x: ParamId| lk.params[x].name.clone();
        FourLoopEntry {
            joints: self.joints.map(j),
            known: self.known.map(j),
            links: self.links.map(|x| lk.links[x].name.clone()),
            x_sides: self.x_sides.map(p),
            x_angle: p(self.x_angle),
            z_sides: self.z_sides.map(p),
            z_angle: p(self.z_angle),
            couplers: self.couplers.map(p),
            mode: self.mode,
        }
    }
    fn add_entry(e: &FourLoopEntry, b: &mut LinkageBuilder) -> Result<(), ModelError> {
        b.four_loop(e)
    }
    fn same_structure(&self, o: &Self, m: &mut Matching<'_>) -> bool {
        (0..4).all(|i| m.joint(self.joints[i], o.joints[i]) && m.link(self.links[i], o.links[i]))
            && (0..2).all(|i| {
                m.joint(self.known[i], o.known[i])
                    && m.param(self.x_sides[i], o.x_sides[i])
                    && m.param(self.z_sides[i], o.z_sides[i])
                    && m.param(self.couplers[i], o.couplers[i])
            })
            && m.param(self.x_angle, o.x_angle)
            && m.param(self.z_angle, o.z_angle)
            && self.mode == o.mode
    }
    super::cut::cut_modes!();
}

impl LinkageBuilder {
    /// Adds a class IV order-2 group (names as in its design-file entry).
    pub fn four_loop(&mut self, e: &FourLoopEntry) -> Result<(), ModelError> {
        let ctx = format!("four-loop {}", e.joints.concat());
        super::cut::check_mode(&ctx, "a four-loop group", e.mode)?;
        let known = [self.placed_joint(&ctx, &e.known[0])?, self.placed_joint(&ctx, &e.known[1])?];
        let mut links = [0; 4];
        for (l, n) in links.iter_mut().zip(&e.links) {
            *l = self.link_of(&ctx, n)?;
        }
        if (0..4).any(|i| (i + 1..4).any(|k| links[i] == links[k])) {
            return Err(invalid(ctx, "its four links must differ"));
        }
        if (0..4).any(|i| (i + 1..4).any(|k| e.joints[i] == e.joints[k])) {
            return Err(invalid(ctx, "its four joints must differ"));
        }
        let mm = |b: &Self, n: &String| b.param_of(&ctx, n, Unit::Millimetre);
        let (x_sides, z_sides, couplers) = (
            [mm(self, &e.x_sides[0])?, mm(self, &e.x_sides[1])?],
            [mm(self, &e.z_sides[0])?, mm(self, &e.z_sides[1])?],
            [mm(self, &e.couplers[0])?, mm(self, &e.couplers[1])?],
        );
        let x_angle = self.param_of(&ctx, &e.x_angle, Unit::Radian)?;
        let z_angle = self.param_of(&ctx, &e.z_angle, Unit::Radian)?;
        let mut joints = [0; 4];
        for (j, n) in joints.iter_mut().zip(&e.joints) {
            *j = self.new_joint(&ctx, n)?;
        }
        let ([p, q, r, s], [a, b]) = (joints, known);
        let on: [&[JointId]; 4] = [&[a, p, q], &[b, r, s], &[p, r], &[q, s]];
        for (link, js) in links.iter().zip(on) {
            for &j in js {
                self.require_on_link(&ctx, *link, j)?;
            }
            self.set_frame(&ctx, *link, (js[0], js[1]))?;
        }
        self.push_step(Step::FourLoop(FourLoop {
            joints,
            known,
            links,
            x_sides,
            x_angle,
            z_sides,
            z_angle,
            couplers,
            mode: e.mode,
        }))
    }
}

/// The class IV order-2 group of links `links` (a loop of four) in an atlas leg: X and
/// Z the two links with a joint to a placed link (opposite in the loop), Y and W the
/// couplers; the outer joints made known first; assembly mode 0.
fn atlas_four_loop(w: &mut dyn LegBuild, links: u16) -> Result<(), ModelError> {
    let bad = |m: &str| misshapen("four-loop group", m);
    let known = w.placed_links();
    let ends: Vec<(usize, usize)> = bits(links)
        .filter_map(|v| bits(w.neighbours(v) & known).next().map(|k| (v, k)))
        .collect();
    let [(x, kx), (z, kz)] = ends[..] else {
        return Err(bad("a four-loop group has two links with outer joints"));
    };
    let adj = |u: usize, v: usize| w.neighbours(u) & (1 << v) != 0;
    let mut couplers = bits(links & !(1 << x) & !(1 << z));
    let (Some(y), Some(wl)) = (couplers.next(), couplers.next()) else {
        return Err(bad("a four-loop group has two couplers"));
    };
    if adj(x, z) || ![y, wl].iter().all(|&c| adj(c, x) && adj(c, z)) {
        return Err(bad("the links with outer joints must be opposite in the loop"));
    }
    let (a, b) = (w.joint(x, kx), w.joint(z, kz));
    let (p, q, r, s) = (w.joint(x, y), w.joint(x, wl), w.joint(z, y), w.joint(z, wl));
    w.on_link(&a, kx)?;
    w.on_link(&b, kz)?;
    let x_sides = [w.length(&a, &p)?, w.length(&a, &q)?];
    let x_angle = w.angle(&format!("angle at {a} from {a}{p} to {a}{q}"))?;
    let z_sides = [w.length(&b, &r)?, w.length(&b, &s)?];
    let z_angle = w.angle(&format!("angle at {b} from {b}{r} to {b}{s}"))?;
    let couplers = [w.length(&p, &r)?, w.length(&q, &s)?];
    let entry = FourLoopEntry {
        joints: [p.clone(), q.clone(), r.clone(), s.clone()],
        known: [a.clone(), b.clone()],
        links: [w.link_name(x), w.link_name(z), w.link_name(y), w.link_name(wl)],
        x_sides,
        x_angle,
        z_sides,
        z_angle,
        couplers,
        mode: 0,
    };
    w.builder().four_loop(&entry)?;
    w.positioned(x, &a, &p);
    w.positioned(z, &b, &r);
    w.positioned(y, &p, &r);
    w.positioned(wl, &q, &s);
    Ok(())
}

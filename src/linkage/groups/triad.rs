//! The triad (class III Assur group): a ternary link carrying joints P1, P2, P3, each
//! joined by a binary link to a known joint A1, A2, A3.
//!
//! Solved by cutting the group open at one angle: the first binary link's angle φ puts
//! P1 on its circle, a dyad (P1, A2) then gives P2 on one of its two branches, the rigid
//! ternary link gives P3, and the group closes where the residual
//! f(φ) = |P3 − A3|² − L3² vanishes. Every assembly mode (up to six) is a root of f on
//! one branch; roots are bracketed by a full scan in φ on both branches and refined by
//! bisection. The mode is chosen by continuity: the root nearest the joints' previous
//! positions when those are a pose of this group (a batch solved sample after sample,
//! a sweep reusing its buffer), else the root with the stored index in the scan's order.
//! Velocities and accelerations come from differentiating the six distance constraints
//! (three binary links, three sides of the ternary link): one 6×6 linear solve.

use super::{BatchIo, Constants, CrankState, Group, GroupFailure, Matching, PoseFit, PoseSampler, Step};
use crate::geom::Vec2;
use crate::linkage::kinematics::{Motion, PoseError};
use crate::linkage::model::{JointId, LinkId, Linkage, LinkageBuilder, ModelError, ParamId, Unit, invalid};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Scan points per branch when the roots of the cut residual are bracketed.
const SCAN: usize = 720;
/// Scan points per branch in the relaxed solve synthesis runs on every candidate:
/// coarser, as a pair of roots closer than its step only hides a mode the search then
/// does not take.
const COARSE: usize = 120;

/// A class III triad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triad {
    /// The ternary link's joints P1, P2, P3, placed by this group.
    pub joints: [JointId; 3],
    /// The known joints A1, A2, A3 the binary links start from.
    pub known: [JointId; 3],
    /// The ternary link.
    pub ternary: LinkId,
    /// The binary links Ai–Pi.
    pub binaries: [LinkId; 3],
    /// Lengths |Ai Pi| (mm).
    pub arms: [ParamId; 3],
    /// Sides |P1 P2| and |P1 P3| of the ternary link (mm).
    pub sides: [ParamId; 2],
    /// Angle at P1 from P1→P2 to P1→P3 (rad, counter-clockwise).
    pub angle: ParamId,
    /// The assembly mode: index of the root, in scan order, at the first position
    /// solved without a previous pose.
    pub mode: usize,
}

/// A triad in a design file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TriadEntry {
    /// P1, P2, P3.
    pub joints: [String; 3],
    /// A1, A2, A3.
    pub known: [String; 3],
    /// The ternary link.
    pub ternary: String,
    /// The binary links A1P1, A2P2, A3P3.
    pub binaries: [String; 3],
    /// Length parameters of the binary links.
    pub arms: [String; 3],
    /// Side parameters |P1P2|, |P1P3|.
    pub sides: [String; 2],
    /// Angle parameter at P1.
    pub angle: String,
    /// Assembly mode (0-based root index).
    #[serde(default)]
    pub mode: usize,
}

/// Lengths (mm) and the ternary link's shape.
#[derive(Clone, Copy, Debug)]
pub struct TriadConst {
    l: [f64; 3],
    d12: f64,
    d13: f64,
    cos: f64,
    sin: f64,
}

/// One assembly: the cut angle, the branch of the inner dyad and the three joints.
#[derive(Clone, Copy, Debug)]
struct Root {
    phi: f64,
    sign: f64,
    pts: [Vec2; 3],
}

impl TriadConst {
    /// The joints at cut angle `phi` on branch `sign` (±1), if the inner dyad closes.
    fn at(&self, a: [Vec2; 3], phi: f64, sign: f64) -> Option<[Vec2; 3]> {
        let p1 = a[0] + self.l[0] * Vec2::from_angle(phi);
        let d = a[1] - p1;
        let dd = d.norm2();
        let lambda = 0.5 + 0.5 * (self.d12 * self.d12 - self.l[1] * self.l[1]) / dd;
        let h2 = self.d12 * self.d12 / dd - lambda * lambda;
        if !(h2 >= 0.0 && dd > 0.0) {
            return None;
        }
        let p2 = p1 + lambda * d + (sign * h2.sqrt()) * d.perp();
        let u = (self.d13 / self.d12) * (p2 - p1);
        Some([p1, p2, p1 + u.rotate_cs(self.cos, self.sin)])
    }

    /// The cut residual |P3 − A3| − L3 (mm).
    fn residual(&self, a: [Vec2; 3], phi: f64, sign: f64) -> Option<f64> {
        self.at(a, phi, sign).map(|p| (p[2] - a[2]).norm() - self.l[2])
    }

    /// Every assembly, branch +1 first, each in increasing φ from the direction A1→A2.
    fn roots(&self, a: [Vec2; 3]) -> Vec<Root> {
        self.scan(a, SCAN).0
    }

    /// The assemblies found by bracketing the residual's sign changes at `n` cut angles
    /// per branch, and the smallest miss |f| (mm) seen with its joints: how far the
    /// group is from closing when it cannot.
    fn scan(&self, a: [Vec2; 3], n: usize) -> (Vec<Root>, (f64, [Vec2; 3])) {
        let start = (a[1] - a[0]).angle();
        let mut out = Vec::new();
        let mut miss = (f64::INFINITY, a);
        for sign in [1.0, -1.0] {
            let f = |phi: f64| self.residual(a, phi, sign);
            let mut prev = (start, f(start));
            for k in 1..=n {
                let phi = start + TAU * k as f64 / n as f64;
                let cur = (phi, f(phi));
                if let Some(f1) = cur.1
                    && f1.abs() < miss.0
                    && let Some(p) = self.at(a, phi, sign)
                {
                    miss = (f1.abs(), p);
                }
                if let (Some(f0), Some(f1)) = (prev.1, cur.1)
                    && (f0 == 0.0 || f0 * f1 < 0.0)
                {
                    let r = bisect(&f, prev.0, cur.0, f0);
                    if let Some(pts) = self.at(a, r, sign) {
                        out.push(Root { phi: r, sign, pts });
                    }
                }
                prev = cur;
            }
        }
        (out, miss)
    }

    /// The assembly continued from `previous` (a pose of this triad at a nearby crank
    /// position): Newton's method on the residual from the previous cut angle on the
    /// previous branch, accepted when it converges within a small turn; `None` sends
    /// the caller to the full scan.
    fn follow(&self, a: [Vec2; 3], previous: [Vec2; 3]) -> Option<(Root, f64)> {
        let phi0 = (previous[0] - a[0]).angle();
        let sign = if (a[1] - previous[0]).cross(previous[1] - previous[0]) >= 0.0 { 1.0 } else { -1.0 };
        let f = |phi: f64| self.residual(a, phi, sign);
        let h = 1e-6;
        let mut phi = phi0;
        // Newton's steps until the angle stops moving (quadratic convergence takes
        // it to rounding), then accepted if the residual vanished.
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
        if f(phi)?.abs() > 1e-9 * (1.0 + self.l[2]) {
            return None;
        }
        let pts = self.at(a, phi, sign)?;
        let near = (0..3).all(|i| (pts[i] - previous[i]).norm() <= 0.2 * (self.l[0] + self.d12));
        near.then(|| (Root { phi, sign, pts }, self.local_margin(a, phi, sign)))
    }

    /// A local singularity margin (mm) at an assembly: the inner dyad's margin, and
    /// the distance along the first arm's circle to where the residual turns (two
    /// assemblies meeting), estimated from its slope and curvature, |f′/f″|·L1.
    fn local_margin(&self, a: [Vec2; 3], phi: f64, sign: f64) -> f64 {
        let h = 1e-4;
        let f = |x: f64| self.residual(a, x, sign);
        let turn = match (f(phi - h), f(phi), f(phi + h)) {
            (Some(fm), Some(f0), Some(fp)) => {
                let (d1, d2) = ((fp - fm) / (2.0 * h), (fp - 2.0 * f0 + fm) / (h * h));
                if d2.abs() > 0.0 { (d1 / d2).abs() * self.l[0] } else { f64::INFINITY }
            }
            _ => 0.0,
        };
        let p1 = a[0] + self.l[0] * Vec2::from_angle(phi);
        let d = (a[1] - p1).norm();
        let inner = (d - (self.d12 - self.l[1]).abs()).min(self.d12 + self.l[1] - d);
        turn.min(inner).min(4.0 * self.l[0])
    }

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
        if hi - lo < 1e-13 {
            break;
        }
    }
    0.5 * (lo + hi)
}

impl Triad {
    fn known_at(&self, pos: &[Vec2]) -> [Vec2; 3] {
        self.known.map(|j| pos[j])
    }

    /// True when `pts` (the joints' previous positions) are a pose of this triad: the
    /// ternary link has its shape, so continuity can follow it.
    fn is_pose(&self, c: &TriadConst, pts: [Vec2; 3]) -> bool {
        let close = |a: Vec2, b: Vec2, l: f64| ((a - b).norm() - l).abs() <= 1e-6 * (1.0 + l);
        pts.iter().all(|p| p.is_finite()) && close(pts[0], pts[1], c.d12) && close(pts[0], pts[2], c.d13)
    }

    /// The assembly to take — nearest the previous pose, else the mode's index — and
    /// its singularity margin.
    /// On failure, the joints where the group comes nearest to closing come with it.
    fn choose(
        &self,
        c: &TriadConst,
        a: [Vec2; 3],
        previous: [Vec2; 3],
        n: usize,
    ) -> Result<(Root, f64), (GroupFailure, [Vec2; 3])> {
        let continued = self.is_pose(c, previous);
        if continued && let Some(found) = c.follow(a, previous) {
            return Ok(found);
        }
        let (roots, miss) = c.scan(a, n);
        let pick = if continued {
            let dist = |r: &Root| (0..3).map(|i| (r.pts[i] - previous[i]).norm2()).sum::<f64>();
            (0..roots.len()).min_by(|&x, &y| dist(&roots[x]).total_cmp(&dist(&roots[y])))
        } else {
            (self.mode < roots.len()).then_some(self.mode)
        };
        match pick {
            Some(k) => Ok((roots[k], margin_among(&roots, k, c).min(c.local_margin(a, roots[k].phi, roots[k].sign)))),
            None => Err((
                GroupFailure {
                    span_mm: (a[2] - a[0]).norm(),
                    margin_mm: if roots.is_empty() { -miss.0 } else { 0.0 },
                    singular: false,
                },
                miss.1,
            )),
        }
    }

    fn write(&self, pos: &mut [Vec2], pts: [Vec2; 3]) {
        for (j, p) in self.joints.iter().zip(pts) {
            pos[*j] = p;
        }
    }
}

/// Half the distance (mm) from root `k`'s first joint to the nearest other root's:
/// where two assemblies meet the group is at a turning point (capped at two arm
/// lengths when it has no other assembly).
fn margin_among(roots: &[Root], k: usize, c: &TriadConst) -> f64 {
    let me = roots[k].pts[0];
    let gap = (0..roots.len())
        .filter(|&i| i != k)
        .map(|i| (roots[i].pts[0] - me).norm())
        .fold(4.0 * c.l[0], f64::min);
    0.5 * gap
}

/// Solves the 6×6 system `m·x = b` by Gaussian elimination with partial pivoting;
/// `None` when singular relative to `scale`.
fn solve6(mut m: [[f64; 6]; 6], mut b: [f64; 6], scale: f64) -> Option<[f64; 6]> {
    for col in 0..6 {
        let piv = (col..6).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[piv][col].abs() <= 1e-12 * scale {
            return None;
        }
        m.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..6 {
            let f = m[r][col] / m[col][col];
            for k in col..6 {
                m[r][k] -= f * m[col][k];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; 6];
    for r in (0..6).rev() {
        let s: f64 = (r + 1..6).map(|k| m[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / m[r][r];
    }
    Some(x)
}

impl Group for Triad {
    type Const = TriadConst;
    type Entry = TriadEntry;
    const KIND: &'static str = "triad";

    fn placed(&self) -> &[JointId] {
        &self.joints
    }
    fn needs(&self) -> Vec<JointId> {
        self.known.to_vec()
    }
    fn positions_links(&self) -> Vec<LinkId> {
        let mut v = vec![self.ternary];
        v.extend(self.binaries);
        v
    }
    fn fixes(&self, link: LinkId, j: JointId) -> bool {
        (link == self.ternary && self.joints.contains(&j))
            || (0..3).any(|i| link == self.binaries[i] && (j == self.known[i] || j == self.joints[i]))
    }
    fn lengths(&self) -> Vec<(JointId, JointId, ParamId)> {
        let [p1, p2, p3] = self.joints;
        let mut v: Vec<_> = (0..3).map(|i| (self.known[i], self.joints[i], self.arms[i])).collect();
        v.extend([(p1, p2, self.sides[0]), (p1, p3, self.sides[1])]);
        v
    }
    fn closes(&self) -> bool {
        true
    }
    fn name(&self, lk: &Linkage) -> String {
        let j = |x: JointId| lk.joints[x].as_str();
        format!("triad {}{}{}", j(self.joints[0]), j(self.joints[1]), j(self.joints[2]))
    }
    fn constants(&self, cx: &mut Constants<'_>) -> TriadConst {
        let v = cx.values;
        let [p1, p2, p3] = self.joints;
        for i in 0..3 {
            cx.known.push((self.known[i], self.joints[i], v[self.arms[i]]));
        }
        cx.known.push((p1, p2, v[self.sides[0]]));
        cx.known.push((p1, p3, v[self.sides[1]]));
        let (sin, cos) = v[self.angle].sin_cos();
        TriadConst {
            l: self.arms.map(|p| v[p]),
            d12: v[self.sides[0]],
            d13: v[self.sides[1]],
            cos,
            sin,
        }
    }
    fn place(&self, c: &TriadConst, _dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
        let previous = self.joints.map(|j| pos[j]);
        let (root, _) = self.choose(c, self.known_at(pos), previous, SCAN).map_err(|e| e.0)?;
        self.write(pos, root.pts);
        Ok(())
    }
    fn place_batch(&self, c: &TriadConst, io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
        let known = self.known.map(|j| io.known(j));
        let n = io.n;
        let mut previous = [Vec2::new(f64::NAN, f64::NAN); 3];
        for k in 0..n {
            let a = known.map(|(x, y)| Vec2::new(x[k], y[k]));
            let (root, _) = self.choose(c, a, previous, SCAN).map_err(|e| (k, e.0))?;
            for (i, p) in root.pts.iter().enumerate() {
                (io.out_x[i * n + k], io.out_y[i * n + k]) = (p.x, p.y);
            }
            previous = root.pts;
        }
        Ok(())
    }
    fn place_batch_relaxed(&self, c: &TriadConst, io: &mut BatchIo<'_>) -> Option<f64> {
        let known = self.known.map(|j| io.known(j));
        let n = io.n;
        let mut previous = [Vec2::new(f64::NAN, f64::NAN); 3];
        let mut worst = f64::INFINITY;
        for k in 0..n {
            let a = known.map(|(x, y)| Vec2::new(x[k], y[k]));
            let (pts, m) = match self.choose(c, a, previous, COARSE) {
                Ok((r, m)) => (r.pts, m),
                Err((f, near)) => (near, f.margin_mm),
            };
            worst = worst.min(m);
            for (i, p) in pts.iter().enumerate() {
                (io.out_x[i * n + k], io.out_y[i * n + k]) = (p.x, p.y);
            }
            previous = pts;
        }
        // The samples cover one turn: continued past the last, the group must come
        // back to the first sample's assembly, or a cycle would need two turns.
        if n >= 2 {
            let a0 = known.map(|(x, y)| Vec2::new(x[0], y[0]));
            let first: [Vec2; 3] = std::array::from_fn(|i| Vec2::new(io.out_x[i * n], io.out_y[i * n]));
            if let Ok((again, _)) = self.choose(c, a0, previous, COARSE) {
                let jump = (0..3).map(|i| (again.pts[i] - first[i]).norm()).fold(0.0, f64::max);
                if jump > 1e-6 * (1.0 + c.l[0] + c.d12) {
                    worst = worst.min(-jump);
                }
            }
        }
        Some(worst)
    }
    fn rates(&self, c: &TriadConst, _crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
        let p = self.joints.map(|j| m.pos[j]);
        let a = self.known.map(|j| m.pos[j]);
        let (va, aa) = (self.known.map(|j| m.vel[j]), self.known.map(|j| m.acc[j]));
        // Rows: the three arms (Pi − Ai)·(Vi − VAi) = 0, then the sides P1P2, P1P3, P2P3.
        let pairs = [(0usize, 1usize), (0, 2), (1, 2)];
        let mut mat = [[0.0; 6]; 6];
        for i in 0..3 {
            let r = p[i] - a[i];
            (mat[i][2 * i], mat[i][2 * i + 1]) = (r.x, r.y);
        }
        for (k, &(i, j)) in pairs.iter().enumerate() {
            let r = p[i] - p[j];
            (mat[3 + k][2 * i], mat[3 + k][2 * i + 1]) = (r.x, r.y);
            (mat[3 + k][2 * j], mat[3 + k][2 * j + 1]) = (-r.x, -r.y);
        }
        let scale = c.l.iter().chain([c.d12, c.d13].iter()).fold(0.0f64, |s, &l| s.max(l)).powi(2);
        let singular = || GroupFailure {
            span_mm: (a[2] - a[0]).norm(),
            margin_mm: 0.0,
            singular: true,
        };
        let b: [f64; 6] = std::array::from_fn(|r| if r < 3 { (p[r] - a[r]).dot(va[r]) } else { 0.0 });
        let x = solve6(mat, b, scale).ok_or_else(singular)?;
        let v: [Vec2; 3] = std::array::from_fn(|i| Vec2::new(x[2 * i], x[2 * i + 1]));
        let b2: [f64; 6] = std::array::from_fn(|r| {
            if r < 3 {
                (p[r] - a[r]).dot(aa[r]) - (v[r] - va[r]).norm2()
            } else {
                let (i, j) = pairs[r - 3];
                -(v[i] - v[j]).norm2()
            }
        });
        let y = solve6(mat, b2, scale).ok_or_else(singular)?;
        let acc: [Vec2; 3] = std::array::from_fn(|i| Vec2::new(y[2 * i], y[2 * i + 1]));
        for i in 0..3 {
            (m.vel[self.joints[i]], m.acc[self.joints[i]]) = (v[i], acc[i]);
            let r = p[i] - a[i];
            m.omega[self.binaries[i]] = r.cross(v[i] - va[i]) / r.norm2();
            m.alpha[self.binaries[i]] = r.cross(acc[i] - aa[i]) / r.norm2();
        }
        let r = p[1] - p[0];
        m.omega[self.ternary] = r.cross(v[1] - v[0]) / r.norm2();
        m.alpha[self.ternary] = r.cross(acc[1] - acc[0]) / r.norm2();
        Ok(())
    }
    fn reach(&self, _c: &TriadConst, _span_mm: f64) -> String {
        "has no assembly: its third arm cannot reach".into()
    }
    fn margin(&self, c: &TriadConst, pos: &[Vec2]) -> Option<f64> {
        let (a, pts) = (self.known_at(pos), self.joints.map(|j| pos[j]));
        let roots = c.roots(a);
        let k = (0..roots.len()).min_by(|&x, &y| {
            let d = |r: &Root| (r.pts[0] - pts[0]).norm2() + (r.pts[1] - pts[1]).norm2();
            d(&roots[x]).total_cmp(&d(&roots[y]))
        })?;
        Some(margin_among(&roots, k, c))
    }
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        for (a, b, p) in self.lengths() {
            let d = fit.dist(a, b)?;
            fit.assign(p, d)?;
        }
        let pose = fit.pose;
        let [p1, p2, p3] = self.joints.map(|j| pose[j]);
        fit.assign(self.angle, (p3 - p1).angle() - (p2 - p1).angle())?;
        let v = &fit.values;
        let (sin, cos) = v[self.angle].sin_cos();
        let c = TriadConst {
            l: self.arms.map(|p| v[p]),
            d12: v[self.sides[0]],
            d13: v[self.sides[1]],
            cos,
            sin,
        };
        let roots = c.roots(self.known_at(pose));
        let dist = |r: &Root| (r.pts[0] - p1).norm2() + (r.pts[1] - p2).norm2();
        if let Some(k) = (0..roots.len()).min_by(|&x, &y| dist(&roots[x]).total_cmp(&dist(&roots[y]))) {
            self.mode = k;
        }
        Ok(())
    }
    fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool {
        let a = self.known_at(&s.pose);
        let centre = (1.0 / 3.0) * (a[0] + a[1] + a[2]);
        let size = ((a[0] - centre).norm() + (a[1] - centre).norm() + (a[2] - centre).norm()) / 3.0;
        // The ternary link's joints between the centre and each known joint, or on its
        // arm's circle when the arm's length is fixed (the user's thigh).
        for i in 0..3 {
            let t = s.rng.range(0.35, 0.7);
            let jitter = s.rng.range(-0.2, 0.2) * size;
            let d = a[i] - centre;
            let spec = &s.lk.params[self.arms[i]];
            s.pose[self.joints[i]] = if spec.fixed {
                let towards = (centre - a[i]).angle() + s.rng.range(-0.6, 0.6);
                a[i] + spec.lower * Vec2::from_angle(towards)
            } else {
                centre + t * d + (jitter / d.norm().max(1e-9)) * d.perp()
            };
        }
        let ok = |l: f64| (s.ranges.length.0..=s.ranges.length.1).contains(&l);
        self.lengths().iter().all(|&(x, y, _)| ok((s.pose[x] - s.pose[y]).norm()))
    }
    fn to_entry(&self, lk: &Linkage) -> TriadEntry {
        let j = |x: JointId| lk.joints[x].clone();
        let l = |x: LinkId| lk.links[x].name.clone();
        let p = |x: ParamId| lk.params[x].name.clone();
        TriadEntry {
            joints: self.joints.map(j),
            known: self.known.map(j),
            ternary: l(self.ternary),
            binaries: self.binaries.map(l),
            arms: self.arms.map(p),
            sides: self.sides.map(p),
            angle: p(self.angle),
            mode: self.mode,
        }
    }
    fn add_entry(e: &TriadEntry, b: &mut LinkageBuilder) -> Result<(), ModelError> {
        b.triad(e)
    }
    fn same_structure(&self, o: &Self, m: &mut Matching<'_>) -> bool {
        (0..3).all(|i| {
            m.joint(self.joints[i], o.joints[i])
                && m.joint(self.known[i], o.known[i])
                && m.link(self.binaries[i], o.binaries[i])
                && m.param(self.arms[i], o.arms[i])
        }) && m.link(self.ternary, o.ternary)
            && m.param(self.sides[0], o.sides[0])
            && m.param(self.sides[1], o.sides[1])
            && m.param(self.angle, o.angle)
            && self.mode == o.mode
    }
    fn modes(&self) -> usize {
        6
    }
    fn mode(&self) -> usize {
        self.mode
    }
    fn set_mode(&mut self, mode: usize) {
        self.mode = mode.min(5);
    }
}

impl LinkageBuilder {
    /// Adds a class III triad (names as in its design-file entry).
    pub fn triad(&mut self, e: &TriadEntry) -> Result<(), ModelError> {
        let ctx = format!("triad {}{}{}", e.joints[0], e.joints[1], e.joints[2]);
        if e.mode > 5 {
            return Err(invalid(ctx, "a triad has at most six assembly modes (0 to 5)"));
        }
        let mut known = [0; 3];
        for (k, n) in known.iter_mut().zip(&e.known) {
            *k = self.placed_joint(&ctx, n)?;
        }
        let ternary = self.link_of(&ctx, &e.ternary)?;
        let mut binaries = [0; 3];
        for (b, n) in binaries.iter_mut().zip(&e.binaries) {
            *b = self.link_of(&ctx, n)?;
        }
        if binaries.contains(&ternary) || binaries[0] == binaries[1] || binaries[1] == binaries[2] || binaries[0] == binaries[2] {
            return Err(invalid(ctx, "the ternary and the three binary links must differ"));
        }
        let mut arms = [0; 3];
        for (a, n) in arms.iter_mut().zip(&e.arms) {
            *a = self.param_of(&ctx, n, Unit::Millimetre)?;
        }
        let sides = [
            self.param_of(&ctx, &e.sides[0], Unit::Millimetre)?,
            self.param_of(&ctx, &e.sides[1], Unit::Millimetre)?,
        ];
        let angle = self.param_of(&ctx, &e.angle, Unit::Radian)?;
        if e.joints[0] == e.joints[1] || e.joints[1] == e.joints[2] || e.joints[0] == e.joints[2] {
            return Err(invalid(ctx, "the ternary link's three joints must differ"));
        }
        let mut joints = [0; 3];
        for (j, n) in joints.iter_mut().zip(&e.joints) {
            *j = self.new_joint(&ctx, n)?;
        }
        for i in 0..3 {
            self.require_on_link(&ctx, ternary, joints[i])?;
            self.require_on_link(&ctx, binaries[i], joints[i])?;
            self.require_on_link(&ctx, binaries[i], known[i])?;
            self.set_frame(&ctx, binaries[i], (known[i], joints[i]))?;
        }
        self.set_frame(&ctx, ternary, (joints[0], joints[1]))?;
        self.push_step(Step::Triad(Triad {
            joints,
            known,
            ternary,
            binaries,
            arms,
            sides,
            angle,
            mode: e.mode,
        }))
    }
}

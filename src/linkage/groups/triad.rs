//! The triad (class III Assur group): a ternary link carrying joints P1, P2, P3, each
//! joined by a binary link to a known joint A1, A2, A3.
//!
//! Solved by cutting the group open at the first arm's angle (see the `cut` module):
//! P1 on its circle, a dyad (P1, A2) gives P2, the rigid ternary link gives P3, and the
//! group closes where |P3 − A3| = L3. Every assembly mode (up to six) is a root on one
//! branch of the inner dyad. The mode is chosen by continuity: the assembly continued
//! from the joints' previous positions when those are a pose of this group (a batch
//! solved sample after sample, a sweep reusing its buffer), else the root with the stored
//! index in the scan's order. Velocities and accelerations come from differentiating the
//! six distance constraints (three binary links, three sides of the ternary link).

use super::assur::{AssurKind, LegBuild, bits, misshapen};
use super::cut::{self, Cut, Pair, SCAN};
use super::{BatchIo, Constants, CrankState, Group, GroupFailure, Matching, PoseFit, PoseSampler, Step};
use crate::geom::Vec2;
use crate::linkage::kinematics::{Motion, PoseError};
use crate::linkage::model::{JointId, LinkId, Linkage, LinkageBuilder, ModelError, ParamId, Unit, invalid};
use serde::{Deserialize, Serialize};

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
    /// |P2 P3| (mm).
    d23: f64,
}

impl TriadConst {
    pub(super) fn new(l: [f64; 3], d12: f64, d13: f64, angle: f64) -> Self {
        let (sin, cos) = angle.sin_cos();
        let d23 = (d12 * d12 + d13 * d13 - 2.0 * d12 * d13 * cos).max(0.0).sqrt();
        Self { l, d12, d13, cos, sin, d23 }
    }
}

impl TriadConst {
    /// The transmission index ([`super::Group::transmission`]) at placed joints `p`,
    /// known joints `a`, in the ternary plate's twist (v, ω): arm i's rate is
    /// uᵢ·v + ω·(rᵢ × uᵢ), uᵢ its unit line from Aᵢ to Pᵢ and rᵢ = Pᵢ − P1; taking arm k
    /// out and stretching it at unit rate is column k of that 3×3 matrix's inverse, and
    /// cos α_k = 1/|v(P_k)| there (u_k·v(P_k) = 1). The smallest over the arms; 0 where
    /// the matrix is singular (the arms' lines meet in one point: a turning point).
    pub(super) fn transmission_at(&self, a: &[Vec2; 3], p: &[Vec2; 3]) -> Option<f64> {
        if !cut::closes(self, p, a) {
            return None;
        }
        let u: [Vec2; 3] = std::array::from_fn(|i| (1.0 / self.l[i]) * (p[i] - a[i]));
        let r: [Vec2; 3] = std::array::from_fn(|i| p[i] - p[0]);
        let m: [[f64; 3]; 3] = std::array::from_fn(|i| [u[i].x, u[i].y, r[i].cross(u[i])]);
        // Column k of the inverse is the cross product of the other two rows over the
        // determinant.
        let cross3 = |x: [f64; 3], y: [f64; 3]| {
            [
                x[1] * y[2] - x[2] * y[1],
                x[2] * y[0] - x[0] * y[2],
                x[0] * y[1] - x[1] * y[0],
            ]
        };
        let c0 = cross3(m[1], m[2]);
        let det = m[0][0] * c0[0] + m[0][1] * c0[1] + m[0][2] * c0[2];
        let scale = self.d12.max(self.d13).max(self.d23);
        if !(det.abs() > 1e-12 * scale) {
            return Some(0.0);
        }
        let mut worst = 1.0f64;
        for k in 0..3 {
            let c = cross3(m[(k + 1) % 3], m[(k + 2) % 3]);
            let (v, w) = (Vec2::new(c[0] / det, c[1] / det), c[2] / det);
            let speed = (v + w * r[k].perp()).norm();
            if speed > 0.0 {
                worst = worst.min(1.0 / speed);
            }
        }
        Some(worst.min(1.0))
    }
}

/// Cut at the first arm's angle φ: P1 on its circle, a dyad (P1, A2) gives P2 on one of
/// its branches, the rigid ternary link gives P3, and the residual is |P3 − A3| − L3.
impl Cut<3, 3> for TriadConst {
    fn at_dir(&self, a: &[Vec2; 3], u: Vec2, sign: f64) -> Option<([Vec2; 3], f64)> {
        let p1 = a[0] + self.l[0] * u;
        let p2 = cut::inner_dyad(p1, a[1], self.d12, self.l[1], sign)?;
        let p3 = p1 + ((self.d13 / self.d12) * (p2 - p1)).rotate_cs(self.cos, self.sin);
        Some(([p1, p2, p3], (p3 - a[2]).norm() - self.l[2]))
    }
    fn at_dir_both(&self, a: &[Vec2; 3], u: Vec2) -> [Option<([Vec2; 3], f64)>; 2] {
        let p1 = a[0] + self.l[0] * u;
        let Some(both) = cut::inner_dyad_both(p1, a[1], self.d12, self.l[1]) else {
            return [None, None];
        };
        both.map(|p2| {
            let p3 = p1 + ((self.d13 / self.d12) * (p2 - p1)).rotate_cs(self.cos, self.sin);
            Some(([p1, p2, p3], (p3 - a[2]).norm() - self.l[2]))
        })
    }
    fn start(&self, a: &[Vec2; 3]) -> f64 {
        (a[1] - a[0]).angle()
    }
    fn cut_of(&self, a: &[Vec2; 3], p: &[Vec2; 3]) -> (f64, f64) {
        let sign = if (a[1] - p[0]).cross(p[1] - p[0]) >= 0.0 { 1.0 } else { -1.0 };
        ((p[0] - a[0]).angle(), sign)
    }
    fn radius(&self) -> f64 {
        self.l[0]
    }
    fn inner(&self, a: &[Vec2; 3]) -> cut::Inner {
        cut::Inner {
            center: a[0],
            radius: self.l[0],
            known: a[1],
            l_from: self.d12,
            l_known: self.l[1],
        }
    }
    /// The arms Pi–Ai (joints 0–2 placed, 3–5 known), then the three sides.
    fn pair(&self, r: usize) -> Pair {
        match r {
            0..3 => (r, r + 3, self.l[r]),
            3 => (0, 1, self.d12),
            4 => (0, 2, self.d13),
            _ => (1, 2, self.d23),
        }
    }
    /// The three arms (the sides belong to the rigid ternary link).
    fn transmission_index(&self, a: &[Vec2; 3], p: &[Vec2; 3]) -> Option<f64> {
        self.transmission_at(a, p)
    }
    #[cfg(test)]
    fn members(&self) -> &'static [usize] {
        &[0, 1, 2]
    }
    fn span(&self, a: &[Vec2; 3]) -> f64 {
        (a[2] - a[0]).norm()
    }
}

impl Triad {
    fn known_at(&self, pos: &[Vec2]) -> [Vec2; 3] {
        self.known.map(|j| pos[j])
    }
}

impl Group for Triad {
    type Const = TriadConst;
    type Entry = TriadEntry;
    const KIND: &'static str = "triad";
    const ASSUR: Option<AssurKind> = Some(AssurKind {
        name: "triad",
        called: "a triad",
        links: 4,
        // Class III: a ternary link and three binary arms, three joints inside.
        recognise: |s| s.links == 4 && s.inner_joints == 3,
        closed_form: false,
        build: atlas_triad,
    });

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
        TriadConst::new(self.arms.map(|p| v[p]), v[self.sides[0]], v[self.sides[1]], v[self.angle])
    }
    fn place(&self, c: &TriadConst, _dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
        cut::place(c, (&self.joints, &self.known), self.mode, pos, None)
    }
    fn place_after(&self, c: &TriadConst, _dir: Vec2, pos: &mut [Vec2], before: &[Vec2]) -> Result<(), GroupFailure> {
        cut::place(c, (&self.joints, &self.known), self.mode, pos, Some(before))
    }
    fn place_batch(&self, c: &TriadConst, io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
        cut::place_batch(c, self.known, self.mode, io)
    }
    fn place_batch_relaxed(&self, c: &TriadConst, io: &mut BatchIo<'_>) -> Option<f64> {
        Some(cut::place_batch_relaxed(c, self.known, self.mode, io))
    }
    fn rates(&self, c: &TriadConst, _crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
        let r = cut::joint_rates(c, (&self.joints, &self.known), m)?;
        for i in 0..3 {
            (m.omega[self.binaries[i]], m.alpha[self.binaries[i]]) =
                cut::link_rates((r.a[i], r.p[i]), (r.va[i], r.v[i]), (r.aa[i], r.acc[i]));
        }
        (m.omega[self.ternary], m.alpha[self.ternary]) =
            cut::link_rates((r.p[0], r.p[1]), (r.v[0], r.v[1]), (r.acc[0], r.acc[1]));
        Ok(())
    }
    fn reach(&self, _c: &TriadConst, _span_mm: f64) -> String {
        "it has no assembly: its third arm cannot reach".into()
    }
    fn margin(&self, c: &TriadConst, pos: &[Vec2]) -> Option<f64> {
        cut::margin(c, &self.known_at(pos), &self.joints.map(|j| pos[j]))
    }
    fn transmission(&self, c: &TriadConst, pos: &[Vec2]) -> Option<f64> {
        c.transmission_at(&self.known_at(pos), &self.joints.map(|j| pos[j]))
    }
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        for (a, b, p) in self.lengths() {
            let d = fit.dist(a, b)?;
            fit.assign(p, d)?;
        }
        let pose = fit.pose;
        let pts = self.joints.map(|j| pose[j]);
        fit.assign(self.angle, (pts[2] - pts[0]).angle() - (pts[1] - pts[0]).angle())?;
        let v = &fit.values;
        let c = TriadConst::new(self.arms.map(|p| v[p]), v[self.sides[0]], v[self.sides[1]], v[self.angle]);
        let roots = cut::scan(&c, &self.known_at(pose), SCAN).0;
        if let Some(k) = cut::nearest(&roots, &pts) {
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
    super::cut::cut_modes!();
}

impl LinkageBuilder {
    /// Adds a class III triad (names as in its design-file entry).
    pub fn triad(&mut self, e: &TriadEntry) -> Result<(), ModelError> {
        let ctx = format!("triad {}{}{}", e.joints[0], e.joints[1], e.joints[2]);
        super::cut::check_mode(&ctx, "a triad", e.mode)?;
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

/// The triad of links `links` (four) in an atlas leg: the ternary link's joints P1–P3
/// to the binary arms, each arm's joint Ai to a placed link made known first; assembly
/// mode 0.
fn atlas_triad(w: &mut dyn LegBuild, links: u16) -> Result<(), ModelError> {
    let inner = |v: usize| (w.neighbours(v) & links).count_ones();
    let Some(centre) = bits(links).find(|&v| inner(v) == 3) else {
        return Err(misshapen("triad", "no ternary link joined to the three others"));
    };
    let known = w.placed_links();
    let mut arms = Vec::new();
    for v in bits(links & !(1 << centre)) {
        let Some(k) = bits(w.neighbours(v) & known).next() else {
            return Err(misshapen("triad", "an arm has no joint to a placed link"));
        };
        arms.push((v, k, w.joint(v, k), w.joint(v, centre)));
    }
    let [a1, a2, a3] = &arms[..] else {
        return Err(misshapen("triad", "a triad has three arms"));
    };
    for (_, k, a, _) in &arms {
        w.on_link(a, *k)?;
    }
    let lengths = [w.length(&a1.2, &a1.3)?, w.length(&a2.2, &a2.3)?, w.length(&a3.2, &a3.3)?];
    let (p1, p2, p3) = (a1.3.clone(), a2.3.clone(), a3.3.clone());
    let sides = [w.length(&p1, &p2)?, w.length(&p1, &p3)?];
    let angle = w.angle(&format!("angle at {p1} from {p1}{p2} to {p1}{p3}"))?;
    let entry = TriadEntry {
        joints: [p1.clone(), p2.clone(), p3],
        known: [a1.2.clone(), a2.2.clone(), a3.2.clone()],
        ternary: w.link_name(centre),
        binaries: [w.link_name(a1.0), w.link_name(a2.0), w.link_name(a3.0)],
        arms: lengths,
        sides,
        angle,
        mode: 0,
    };
    w.builder().triad(&entry)?;
    for (v, _, a, p) in &arms {
        w.positioned(*v, a, p);
    }
    w.positioned(centre, &p1, &p2);
    Ok(())
}

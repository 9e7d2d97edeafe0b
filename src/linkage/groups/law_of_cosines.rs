//! A test-only group kind: the RRR dyad solved a second, independent way (law of
//! cosines for positions, link angular rates for velocities and accelerations). It
//! exists to show that a new kind is this one file plus one line in the `groups!` list,
//! and its tests check it against the built-in [`super::Dyad`] on the thesis design.

use super::{BatchIo, Constants, CrankState, Group, GroupFailure, Matching, PoseFit, PoseSampler, Step};
use crate::geom::Vec2;
use crate::linkage::kinematics::{Motion, PoseError};
use crate::linkage::model::{JointId, LinkId, Linkage, LinkageBuilder, ModelError, ParamId, Unit, invalid};
use serde::{Deserialize, Serialize};

/// Two links `first–joint` (length a) and `second–joint` (length b); the first link's
/// angle is that of P1→P2 turned by ±acos((a² + d² − b²)/(2ad)), + when `left`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CosineDyad {
    first: JointId,
    joint: JointId,
    second: JointId,
    first_link: LinkId,
    second_link: LinkId,
    a: ParamId,
    b: ParamId,
    left: bool,
}

/// Its design-file entry.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CosineDyadEntry {
    /// Known joints and the placed one: [first, joint, second].
    pub joints: [String; 3],
    /// [first link, second link].
    pub links: [String; 2],
    /// [first length, second length] parameters.
    pub lengths: [String; 2],
    /// Middle joint to the left of first → second.
    pub left: bool,
}

fn margin(a: f64, b: f64, d: f64) -> f64 {
    (d - (a - b).abs()).min(a + b - d)
}

impl CosineDyad {
    /// The middle joint from the known ones, or the failure.
    fn solve(&self, (a, b): (f64, f64), p1: Vec2, p2: Vec2) -> Result<Vec2, GroupFailure> {
        let d = (p2 - p1).norm();
        let cos = (a * a + d * d - b * b) / (2.0 * a * d);
        if !(d > 0.0 && cos.abs() <= 1.0) {
            return Err(GroupFailure {
                span_mm: d,
                margin_mm: margin(a, b, d),
                singular: false,
            });
        }
        let turn = if self.left { cos.acos() } else { -cos.acos() };
        Ok(p1 + a * Vec2::from_angle((p2 - p1).angle() + turn))
    }
}

impl Group for CosineDyad {
    type Const = (f64, f64);
    type Entry = CosineDyadEntry;
    const KIND: &'static str = "cosine dyad";

    fn placed(&self) -> &[JointId] {
        std::slice::from_ref(&self.joint)
    }
    fn needs(&self) -> Vec<JointId> {
        vec![self.first, self.second]
    }
    fn positions_links(&self) -> Vec<LinkId> {
        vec![self.first_link, self.second_link]
    }
    fn lengths(&self) -> Vec<(JointId, JointId, ParamId)> {
        vec![(self.first, self.joint, self.a), (self.second, self.joint, self.b)]
    }
    fn fixes(&self, link: LinkId, j: JointId) -> bool {
        (link == self.first_link && (j == self.first || j == self.joint))
            || (link == self.second_link && (j == self.second || j == self.joint))
    }
    fn closes(&self) -> bool {
        true
    }
    fn constants(&self, cx: &mut Constants<'_>) -> (f64, f64) {
        let (a, b) = (cx.values[self.a], cx.values[self.b]);
        cx.known.push((self.first, self.joint, a));
        cx.known.push((self.second, self.joint, b));
        (a, b)
    }
    fn place(&self, c: &(f64, f64), _dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
        pos[self.joint] = self.solve(*c, pos[self.first], pos[self.second])?;
        Ok(())
    }
    fn place_batch(&self, c: &(f64, f64), io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
        let ((fx, fy), (sx, sy)) = (io.known(self.first), io.known(self.second));
        for k in 0..io.n {
            let q = self
                .solve(*c, Vec2::new(fx[k], fy[k]), Vec2::new(sx[k], sy[k]))
                .map_err(|f| (k, f))?;
            (io.out_x[k], io.out_y[k]) = (q.x, q.y);
        }
        Ok(())
    }
    fn place_batch_relaxed(&self, c: &(f64, f64), io: &mut BatchIo<'_>) -> Option<f64> {
        let ((fx, fy), (sx, sy)) = (io.known(self.first), io.known(self.second));
        let mut worst = f64::INFINITY;
        for k in 0..io.n {
            let (p1, p2) = (Vec2::new(fx[k], fy[k]), Vec2::new(sx[k], sy[k]));
            worst = worst.min(margin(c.0, c.1, (p2 - p1).norm()));
            let q = self.solve(*c, p1, p2).unwrap_or(0.5 * (p1 + p2));
            (io.out_x[k], io.out_y[k]) = (q.x, q.y);
        }
        Some(worst)
    }
    fn rates(&self, c: &(f64, f64), _crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
        // v1 + ω1·perp(r1) = v2 + ω2·perp(r2): two equations in ω1, ω2 (and the same for
        // accelerations with the centripetal terms moved right).
        let q = m.pos[self.joint];
        let (r1, r2) = (q - m.pos[self.first], q - m.pos[self.second]);
        let (p1, p2) = (r1.perp(), r2.perp());
        let det = -p1.x * p2.y + p2.x * p1.y;
        if det.abs() <= 1e-12 * c.0 * c.1 {
            let d = (m.pos[self.second] - m.pos[self.first]).norm();
            return Err(GroupFailure {
                span_mm: d,
                margin_mm: margin(c.0, c.1, d),
                singular: true,
            });
        }
        // Solves w1·p1 − w2·p2 = rhs.
        let solve = |rhs: Vec2| ((-rhs.x * p2.y + p2.x * rhs.y) / det, (p1.x * rhs.y - p1.y * rhs.x) / det);
        let (w1, w2) = solve(m.vel[self.second] - m.vel[self.first]);
        let rhs = m.acc[self.second] - m.acc[self.first] + (w1 * w1) * r1 - (w2 * w2) * r2;
        let (a1, a2) = solve(rhs);
        m.vel[self.joint] = m.vel[self.first] + w1 * p1;
        m.acc[self.joint] = m.acc[self.first] + a1 * p1 - (w1 * w1) * r1;
        (m.omega[self.first_link], m.alpha[self.first_link]) = (w1, a1);
        (m.omega[self.second_link], m.alpha[self.second_link]) = (w2, a2);
        Ok(())
    }
    fn margin(&self, c: &(f64, f64), pos: &[Vec2]) -> Option<f64> {
        Some(margin(c.0, c.1, (pos[self.second] - pos[self.first]).norm()))
    }
    fn transmission(&self, c: &(f64, f64), pos: &[Vec2]) -> Option<f64> {
        super::two_link_transmission(pos, [self.first, self.joint, self.second], *c)
    }
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        let (a, b) = (fit.dist(self.first, self.joint)?, fit.dist(self.second, self.joint)?);
        fit.assign(self.a, a)?;
        fit.assign(self.b, b)?;
        let p = fit.pose;
        self.left = (p[self.second] - p[self.first]).cross(p[self.joint] - p[self.first]) > 0.0;
        Ok(())
    }
    fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool {
        let (p1, p2) = (s.pose[self.first], s.pose[self.second]);
        let off = if self.left { 0.5 } else { -0.5 };
        s.pose[self.joint] = 0.5 * (p1 + p2) + off * (p2 - p1).perp();
        true
    }
    fn to_entry(&self, lk: &Linkage) -> CosineDyadEntry {
        let j = |x: JointId| lk.joints[x].clone();
        CosineDyadEntry {
            joints: [j(self.first), j(self.joint), j(self.second)],
            links: [self.first_link, self.second_link].map(|l| lk.links[l].name.clone()),
            lengths: [self.a, self.b].map(|p| lk.params[p].name.clone()),
            left: self.left,
        }
    }
    fn add_entry(e: &CosineDyadEntry, b: &mut LinkageBuilder) -> Result<(), ModelError> {
        let ctx = format!("cosine dyad placing `{}`", e.joints[1]);
        let (f, s) = (b.placed_joint(&ctx, &e.joints[0])?, b.placed_joint(&ctx, &e.joints[2])?);
        let (fl, sl) = (b.link_of(&ctx, &e.links[0])?, b.link_of(&ctx, &e.links[1])?);
        if f == s || fl == sl {
            return Err(invalid(ctx, "needs two known joints and two links"));
        }
        let (pa, pb) = (
            b.param_of(&ctx, &e.lengths[0], Unit::Millimetre)?,
            b.param_of(&ctx, &e.lengths[1], Unit::Millimetre)?,
        );
        let j = b.new_joint(&ctx, &e.joints[1])?;
        for (link, known) in [(fl, f), (fl, j), (sl, s), (sl, j)] {
            b.require_on_link(&ctx, link, known)?;
        }
        b.set_frame(&ctx, fl, (f, j))?;
        b.set_frame(&ctx, sl, (s, j))?;
        b.push_step(Step::CosineDyad(CosineDyad {
            first: f,
            joint: j,
            second: s,
            first_link: fl,
            second_link: sl,
            a: pa,
            b: pb,
            left: e.left,
        }))
    }
    fn same_structure(&self, o: &Self, m: &mut Matching<'_>) -> bool {
        m.joint(self.first, o.first)
            && m.joint(self.joint, o.joint)
            && m.joint(self.second, o.second)
            && m.link(self.first_link, o.first_link)
            && m.link(self.second_link, o.second_link)
            && m.param(self.a, o.a)
            && m.param(self.b, o.b)
            && self.left == o.left
    }
    fn modes(&self) -> usize {
        2
    }
    fn mode(&self) -> usize {
        usize::from(!self.left)
    }
    fn set_mode(&mut self, mode: usize) {
        self.left = mode == 0;
    }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use crate::linkage::design::{Design, DesignFile};
    use crate::geom::Vec2;
    use crate::linkage::groups::StepEntry;
    use crate::linkage::kinematics::Motion;

    /// D112 with every dyad written as a cosine dyad (same joints, links, lengths, side).
    fn d112_as_cosine_dyads() -> (Design, Design) {
        let d = Design::thesis();
        let mut file: DesignFile = d.to_file();
        for s in &mut file.steps {
            if let StepEntry::Dyad(e) = &*s {
                let left = e.branch == crate::linkage::groups::dyad::BranchEntry::Left;
                *s = StepEntry::CosineDyad(super::CosineDyadEntry {
                    joints: [e.first.clone(), e.joint.clone(), e.second.clone()],
                    links: [e.first_link.clone(), e.second_link.clone()],
                    lengths: [e.first_length.clone(), e.second_length.clone()],
                    left,
                });
            }
        }
        let json = serde_json::to_string(&file).expect("serialises");
        (d, Design::from_json(&json).expect("a design with cosine dyads loads"))
    }

    #[test]
    fn a_new_group_kind_solves_the_thesis_design_like_the_built_in_dyad() {
        let (d, c) = d112_as_cosine_dyads();
        assert!(c.linkage.steps.iter().any(|s| s.kind() == "cosine dyad"));
        let (pd, pc) = (d.prepare(), c.prepare());
        let (mut md, mut mc) = (Motion::default(), Motion::default());
        for k in 0..72 {
            let phi = pd.crank_angle(k as f64 / 72.0);
            pd.motion(phi, 2.1, -0.7, &mut md).expect("D112 solves");
            pc.motion(phi, 2.1, -0.7, &mut mc).expect("the cosine form solves");
            for j in 0..md.pos.len() {
                let tol = |v: Vec2| 1e-9 * (1.0 + v.norm());
                assert!((md.pos[j] - mc.pos[j]).norm() < tol(md.pos[j]), "position of joint {j} at {k}");
                assert!((md.vel[j] - mc.vel[j]).norm() < tol(md.vel[j]), "velocity of joint {j} at {k}");
                assert!((md.acc[j] - mc.acc[j]).norm() < tol(md.acc[j]), "acceleration of joint {j} at {k}");
            }
            for l in 0..md.omega.len() {
                assert!((md.omega[l] - mc.omega[l]).abs() < 1e-9 * (1.0 + md.omega[l].abs()), "ω of link {l}");
                assert!((md.alpha[l] - mc.alpha[l]).abs() < 1e-9 * (1.0 + md.alpha[l].abs()), "α of link {l}");
            }
        }
        // The batch solvers, the margins and the objective agree too.
        let gait = crate::gait::Gait::thesis();
        let ev = crate::analysis::evaluate::Evaluator::new(&gait, &d.linkage).expect("hip and knee are in the gait");
        let (ed, ec) = (
            crate::analysis::evaluate::evaluate(&ev, &pd, 360),
            crate::analysis::evaluate::evaluate(&ev, &pc, 360),
        );
        let (jd, jc) = (ed.objective_j.expect("D112 has J"), ec.objective_j.expect("so has its twin"));
        assert!((jd - jc).abs() < 1e-12 * jd, "J {jd} vs {jc}");
        assert!(ec.sweep.assembles(), "the twin assembles over the whole cycle");
        let (md, mc) = (ed.sweep.min_margin_mm(), ec.sweep.min_margin_mm());
        assert!((md - mc).abs() < 1e-9, "margins {md} vs {mc}");
        // One assembly-mode digit per closing group, whatever its kind.
        assert_eq!(pc.linkage().configuration_code().len(), 3);
    }

    #[test]
    fn a_new_group_kind_has_its_file_entry_structure_and_pose_fit() {
        let (d, c) = d112_as_cosine_dyads();
        let again = Design::from_json(&c.to_json()).expect("reads back");
        assert_eq!(again.linkage, c.linkage, "the file round trip keeps the linkage");
        assert!(again.linkage.same_structure(&c.linkage).is_ok());
        let err = c.linkage.same_structure(&d.linkage).expect_err("a different kind is a different structure");
        assert!(err.contains("cosine dyad"), "{err}");
        let pose = c.prepare().pose_at_phase(0.0).expect("assembles");
        let (fitted, values) = c.linkage.fit_pose(&pose, &c.values).expect("fits its own pose");
        for (v, w) in values.iter().zip(&c.values) {
            assert!((v - w).abs() < 1e-6 * (1.0 + w.abs()), "{v} vs {w}");
        }
        assert_eq!(fitted.configuration_code(), c.linkage.configuration_code());
    }

    #[test]
    fn adding_the_kind_took_one_file_and_one_registration_line() {
        let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut mentions = Vec::new();
        let mut stack = vec![src];
        while let Some(dir) = stack.pop() {
            for e in std::fs::read_dir(&dir).expect("src is readable").flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") && !p.ends_with("law_of_cosines.rs") {
                    let text = std::fs::read_to_string(&p).expect("readable");
                    let n = text.matches("CosineDyad").count() + text.matches("law_of_cosines").count();
                    if n > 0 {
                        mentions.push((p.display().to_string(), n));
                    }
                }
            }
        }
        assert_eq!(mentions.len(), 1, "only the group list names the kind: {mentions:?}");
        assert!(mentions[0].0.ends_with("groups/mod.rs") && mentions[0].1 == 2, "{mentions:?}");
    }
}

//! The general group as a solve step: its joints, links and parameters in a linkage,
//! its design-file entry, and how the atlas adds one to a leg.

use super::closure::{self, Joints};
use super::plan::{Plan, plan};
use super::scan::{self, Root, Scan};
use super::{GeneralConst, MAX_JOINTS, MAX_KNOWN, MAX_LINKS, MAX_PLACED, MAX_ROWS, MODES, Topology};
use crate::geom::Vec2;
use crate::linkage::groups::assur::{AssurKind, LegBuild, bits};
use crate::linkage::groups::{BatchIo, Constants, CrankState, Group, GroupFailure, Matching, PoseFit, PoseSampler, Step};
use crate::linkage::kinematics::{Motion, PoseError};
use crate::linkage::model::{JointId, LinkId, Linkage, LinkageBuilder, ModelError, ParamId, Unit, invalid};
use serde::{Deserialize, Serialize};

/// A general Assur group in a linkage (see the module's text).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct General {
    topology: Topology,
    /// The joints it places, in local order.
    joints: [JointId; MAX_PLACED],
    /// Its known joints, in local order.
    known: [u16; MAX_KNOWN],
    /// Its links.
    links: [u16; MAX_LINKS],
    /// Its shape parameters in the closure's layout: per link the base length, then for
    /// each further joint its distance from the first joint and its angle there.
    params: [u16; MAX_ROWS],
    /// The assembly mode: index of the root, in scan order, at the first position
    /// solved without a previous pose.
    mode: usize,
}

/// One link of a general group in a design file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeneralLink {
    /// The link.
    pub link: String,
    /// Its joints in the group: the base line's two first.
    pub joints: Vec<String>,
    /// Its shape: the base length, then for each further joint its distance from the
    /// first joint (mm) and its angle there from the base line (rad).
    pub params: Vec<String>,
}

/// A general Assur group in a design file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeneralEntry {
    /// The joints it places.
    pub joints: Vec<String>,
    /// Its known joints (placed by earlier steps).
    pub known: Vec<String>,
    /// Its links.
    pub links: Vec<GeneralLink>,
    /// Assembly mode (0-based root index in scan order).
    #[serde(default)]
    pub mode: usize,
}

impl General {
    fn joint(&self, local: usize) -> JointId {
        let np = self.topology.placed();
        if local < np { self.joints[local] } else { self.known[local - np] as JointId }
    }
    fn known_ids(&self) -> impl Iterator<Item = JointId> + '_ {
        self.known[..self.topology.known()].iter().map(|&j| j as JointId)
    }
    fn placed_ids(&self) -> &[JointId] {
        &self.joints[..self.topology.placed()]
    }
    fn consts(&self, v: &[f64]) -> GeneralConst {
        let values: Vec<f64> = self.params[..self.topology.rows()].iter().map(|&p| v[p as usize]).collect();
        GeneralConst::new(&self.topology, &values)
    }
    /// The group's joints gathered from a whole pose.
    fn gather(&self, pos: &[Vec2]) -> Joints {
        let mut p = [Vec2::ZERO; MAX_JOINTS];
        for local in 0..self.topology.placed() + self.topology.known() {
            p[local] = pos[self.joint(local)];
        }
        p
    }
    fn known_of(&self, p: &Joints) -> Vec<Vec2> {
        p[self.topology.placed()..self.topology.placed() + self.topology.known()].to_vec()
    }
    fn write(&self, r: &Joints, pos: &mut [Vec2]) {
        for (local, &j) in self.placed_ids().iter().enumerate() {
            pos[j] = r[local];
        }
    }
    fn plan(&self) -> Option<Plan> {
        plan(&self.topology)
    }
    /// Every assembly with the known joints of `p`.
    fn roots(&self, c: &GeneralConst, p: &Joints) -> Vec<Root> {
        let Some(plan) = self.plan() else { return Vec::new() };
        let known = self.known_of(p);
        scan::remembered(&self.topology, c, &known, || {
            Scan {
                t: &self.topology,
                c,
                plan: &plan,
                known: &known,
            }
            .roots()
        })
    }
    /// The largest distance (mm) between two known joints: what the group spans.
    fn span(&self, p: &Joints) -> f64 {
        let k = self.known_of(p);
        let mut s = 0.0f64;
        for i in 0..k.len() {
            for j in i + 1..k.len() {
                s = s.max((k[i] - k[j]).norm());
            }
        }
        s
    }
    /// The length parameters and the joints they span.
    fn length_pairs(&self) -> Vec<(JointId, JointId, ParamId)> {
        let t = &self.topology;
        let mut out = Vec::new();
        for l in 0..t.links() {
            let (o, m) = (t.offset(l), t.members(l));
            let j = |k: usize| self.joint(m[k] as usize);
            out.push((j(0), j(1), self.params[o] as ParamId));
            for k in 2..m.len() {
                out.push((j(0), j(k), self.params[o + 2 * k - 3] as ParamId));
            }
        }
        out
    }
}

/// Where a placement failed: why, and the joints it came nearest with (boxed: failures
/// are rare and the joints are large).
type Failed = Box<(GroupFailure, Joints)>;

impl General {
    fn failure(&self, p: &Joints, margin_mm: f64, singular: bool) -> GroupFailure {
        GroupFailure {
            span_mm: self.span(p),
            margin_mm,
            singular,
        }
    }

    /// Placed joints spread round the known joints' middle: a start for the nearest
    /// miss where there is no pose to start from.
    fn spread(&self, c: &GeneralConst, p: &Joints) -> Joints {
        let known = self.known_of(p);
        let mid = (1.0 / known.len() as f64) * known.iter().fold(Vec2::ZERO, |s, &k| s + k);
        let mut q = *p;
        for j in 0..self.topology.placed() {
            q[j] = mid + (0.3 * c.size) * Vec2::from_angle(2.4 * j as f64 + 0.5);
        }
        q
    }

    /// The joints of `from` with the known joints of `p`.
    fn moved_to(&self, from: &Joints, p: &Joints) -> Joints {
        let mut q = *from;
        let np = self.topology.placed();
        q[np..np + self.topology.known()].copy_from_slice(&p[np..np + self.topology.known()]);
        q
    }

    /// One sample: followed from `before` (a closed pose with other known joints) where
    /// given, else assembly number `mode` of the scan.
    fn sample(&self, c: &GeneralConst, p: &Joints, before: Option<&Joints>) -> Result<Root, Failed> {
        let t = &self.topology;
        if let Some(b) = before.filter(|b| closure::closes(t, c, b)) {
            let (a0, a1) = (self.known_of(b), self.known_of(p));
            if let Some(r) = scan::follow(t, c, (&a0, &a1), b) {
                return Ok(r);
            }
            return Err(self.ended(c, p, b, &self.roots(c, p)));
        }
        let roots = self.roots(c, p);
        match roots.get(self.mode) {
            Some(r) => Ok(*r),
            None if roots.is_empty() => {
                let (q, miss) = scan::nearest_miss(t, c, &self.spread(c, p), 40);
                Err(Box::new((self.failure(p, -miss, false), q)))
            }
            None => Err(Box::new((self.failure(p, 0.0, false), roots[roots.len() - 1].joints))),
        }
    }

    /// Why the assembly followed from `b` ended at `p`: with other assemblies left it met
    /// one of them (a turning point; the margin minus the jump to the nearest), with
    /// none the group cannot close (minus the nearest miss).
    fn ended(&self, c: &GeneralConst, p: &Joints, b: &Joints, roots: &[Root]) -> Failed {
        let t = &self.topology;
        match scan::nearest(t, roots, b) {
            Some(k) => Box::new((self.failure(p, -scan::apart(t, &roots[k].joints, b), true), roots[k].joints)),
            None => {
                let (q, miss) = scan::nearest_miss(t, c, &self.moved_to(b, p), 12);
                Box::new((self.failure(p, -miss, false), q))
            }
        }
    }

    /// Placement at one pose from the joints' previous positions in `p` where they
    /// nearly close the group with its known joints there (within a twentieth of its
    /// size: a pose at a nearby crank position), continued by Newton's method where it
    /// converges nearby, else the scan's assembly nearest them; by mode otherwise (the
    /// previous positions are another design's, or none).
    fn place_from(&self, c: &GeneralConst, p: &Joints) -> Result<Root, Failed> {
        let t = &self.topology;
        let near = (0..t.placed()).all(|j| p[j].is_finite()) && closure::error(t, c, p) <= 0.05 * (1.0 + c.size);
        if near {
            let mut q = *p;
            if closure::newton(t, c, &mut q, 12).is_some() && scan::apart(t, &q, p) <= 0.2 * (1.0 + c.size) {
                return Ok(Root { joints: q });
            }
            let roots = self.roots(c, p);
            return match scan::nearest(t, &roots, p) {
                Some(k) => Ok(roots[k]),
                None => {
                    let (q, miss) = scan::nearest_miss(t, c, p, 40);
                    Err(Box::new((self.failure(p, -miss, false), q)))
                }
            };
        }
        self.sample(c, p, None)
    }

    fn rows_of<'a>(&self, io: &BatchIo<'a>) -> Vec<(&'a [f64], &'a [f64])> {
        self.known_ids().map(|j| io.known(j)).collect()
    }

    fn at_sample(&self, rows: &[(&[f64], &[f64])], k: usize) -> Joints {
        let mut p = [Vec2::new(f64::NAN, f64::NAN); MAX_JOINTS];
        let np = self.topology.placed();
        for (i, r) in rows.iter().enumerate() {
            p[np + i] = Vec2::new(r.0[k], r.1[k]);
        }
        p
    }

    fn write_sample(&self, io: &mut BatchIo<'_>, k: usize, r: &Joints) {
        let n = io.n;
        for i in 0..self.topology.placed() {
            (io.out_x[i * n + k], io.out_y[i * n + k]) = (r[i].x, r[i].y);
        }
    }
}

impl Group for General {
    type Const = GeneralConst;
    type Entry = GeneralEntry;
    const KIND: &'static str = "general";
    const ASSUR: Option<AssurKind> = Some(AssurKind {
        name: "general group",
        called: "a general Assur group",
        links: 0,
        // Every group of six links or more: the special kinds (dyad, triad, four-loop)
        // come first in the registry and keep the smaller ones.
        recognise: |s| s.links >= 6,
        closed_form: false,
        build: atlas_general,
    });

    fn placed(&self) -> &[JointId] {
        self.placed_ids()
    }
    fn needs(&self) -> Vec<JointId> {
        self.known_ids().collect()
    }
    fn positions_links(&self) -> Vec<LinkId> {
        self.links[..self.topology.links()].iter().map(|&l| l as LinkId).collect()
    }
    fn fixes(&self, link: LinkId, j: JointId) -> bool {
        let t = &self.topology;
        (0..t.links())
            .any(|l| self.links[l] as LinkId == link && t.members(l).iter().any(|&m| self.joint(m as usize) == j))
    }
    fn lengths(&self) -> Vec<(JointId, JointId, ParamId)> {
        self.length_pairs()
    }
    fn closes(&self) -> bool {
        true
    }
    fn name(&self, lk: &Linkage) -> String {
        let names: String = self.placed_ids().iter().map(|&j| lk.joints[j].as_str()).collect();
        format!("{}-link group {names}", self.topology.links())
    }
    fn constants(&self, cx: &mut Constants<'_>) -> GeneralConst {
        for (a, b, p) in self.length_pairs() {
            cx.known.push((a, b, cx.values[p]));
        }
        self.consts(cx.values)
    }
    fn place(&self, c: &GeneralConst, _dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
        let r = self.place_from(c, &self.gather(pos)).map_err(|e| e.0)?;
        self.write(&r.joints, pos);
        Ok(())
    }
    fn place_after(&self, c: &GeneralConst, _dir: Vec2, pos: &mut [Vec2], before: &[Vec2]) -> Result<(), GroupFailure> {
        let (p, b) = (self.gather(pos), self.gather(before));
        let r = if closure::closes(&self.topology, c, &b) {
            self.sample(c, &p, Some(&b))
        } else {
            self.place_from(c, &p)
        }
        .map_err(|e| e.0)?;
        self.write(&r.joints, pos);
        Ok(())
    }
    fn place_batch(&self, c: &GeneralConst, io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
        let rows = self.rows_of(io);
        let mut before: Option<Joints> = None;
        for k in 0..io.n {
            let p = self.at_sample(&rows, k);
            let r = self.sample(c, &p, before.as_ref()).map_err(|e| (k, e.0))?;
            self.write_sample(io, k, &r.joints);
            before = Some(r.joints);
        }
        Ok(())
    }
    fn place_batch_relaxed(&self, c: &GeneralConst, io: &mut BatchIo<'_>) -> Option<f64> {
        Some(self.relaxed(c, io))
    }
    fn rates(&self, c: &GeneralConst, _crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
        let t = &self.topology;
        let (p, v, a) = (self.gather(&m.pos), self.gather(&m.vel), self.gather(&m.acc));
        let (vel, acc) = closure::rates(t, c, &p, &v, &a).ok_or(self.failure(&p, 0.0, true))?;
        for (local, &j) in self.placed_ids().iter().enumerate() {
            (m.vel[j], m.acc[j]) = (vel[local], acc[local]);
        }
        for l in 0..t.links() {
            let mm = t.members(l);
            let (i, j) = (mm[0] as usize, mm[1] as usize);
            (m.omega[self.links[l] as usize], m.alpha[self.links[l] as usize]) =
                super::super::cut::link_rates((p[i], p[j]), (vel[i], vel[j]), (acc[i], acc[j]));
        }
        Ok(())
    }
    fn reach(&self, _c: &GeneralConst, _span_mm: f64) -> String {
        "it has no assembly: its loops cannot close".into()
    }
    fn margin(&self, c: &GeneralConst, pos: &[Vec2]) -> Option<f64> {
        let p = self.gather(pos);
        closure::closes(&self.topology, c, &p).then(|| closure::margin(&self.topology, c, &p))
    }
    fn transmission(&self, c: &GeneralConst, pos: &[Vec2]) -> Option<f64> {
        closure::transmission(&self.topology, c, &self.gather(pos))
    }
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        self.fit(fit)
    }
    fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool {
        self.draw(s)
    }
    fn to_entry(&self, lk: &Linkage) -> GeneralEntry {
        let t = &self.topology;
        let j = |x: JointId| lk.joints[x].clone();
        let links = (0..t.links())
            .map(|l| {
                let o = t.offset(l);
                GeneralLink {
                    link: lk.links[self.links[l] as usize].name.clone(),
                    joints: t.members(l).iter().map(|&m| j(self.joint(m as usize))).collect(),
                    params: (o..o + 2 * t.members(l).len() - 3)
                        .map(|r| lk.params[self.params[r] as usize].name.clone())
                        .collect(),
                }
            })
            .collect();
        GeneralEntry {
            joints: self.placed_ids().iter().map(|&x| j(x)).collect(),
            known: self.known_ids().map(j).collect(),
            links,
            mode: self.mode,
        }
    }
    fn add_entry(e: &GeneralEntry, b: &mut LinkageBuilder) -> Result<(), ModelError> {
        b.general(e)
    }
    fn same_structure(&self, o: &Self, m: &mut Matching<'_>) -> bool {
        let t = &self.topology;
        t == &o.topology
            && self.mode == o.mode
            && (0..t.placed() + t.known()).all(|j| m.joint(self.joint(j), o.joint(j)))
            && (0..t.links()).all(|l| m.link(self.links[l] as LinkId, o.links[l] as LinkId))
            && (0..t.rows()).all(|r| m.param(self.params[r] as ParamId, o.params[r] as ParamId))
    }
    fn modes(&self) -> usize {
        MODES
    }
    fn mode(&self) -> usize {
        self.mode
    }
    fn set_mode(&mut self, mode: usize) {
        self.mode = mode.min(MODES - 1);
    }
}

/// In a relaxed batch, a sample where the group cannot close is scanned again this
/// often while it stays open; in between, the nearest miss is continued from the sample
/// before, which closes the group again where an assembly reappears beside it, and an
/// assembly that reappears elsewhere is found within this many samples.
const RESCAN: usize = 90;

impl General {
    /// Every sample without failing (see [`Group::place_batch_relaxed`]): each closed
    /// sample followed from the one before, its margin [`closure::margin`]; where the
    /// group cannot close, the nearest miss and minus its error; where the followed
    /// assembly ends, the nearest other assembly and minus the jump; and minus the jump
    /// where the assembly, followed past the last sample, does not come back to the
    /// first.
    fn relaxed(&self, c: &GeneralConst, io: &mut BatchIo<'_>) -> f64 {
        let t = &self.topology;
        let rows = self.rows_of(io);
        let (mut worst, mut before, mut open_run) = (f64::INFINITY, None::<(Joints, bool)>, 0usize);
        for k in 0..io.n {
            let p = self.at_sample(&rows, k);
            let (joints, m, closed) = match before {
                Some((b, false)) if !open_run.is_multiple_of(RESCAN) => {
                    let (q, miss) = scan::nearest_miss(t, c, &self.moved_to(&b, &p), 8);
                    let closed = closure::closes(t, c, &q);
                    (q, if closed { closure::margin(t, c, &q) } else { -miss }, closed)
                }
                // Where the followed assembly ended at another (a turning point), the
                // batch goes on from that one: the group still closes.
                _ => match self.sample(c, &p, before.as_ref().filter(|b| b.1).map(|b| &b.0)) {
                    Ok(r) => (r.joints, closure::margin(t, c, &r.joints), true),
                    Err(e) => (e.1, e.0.margin_mm.min(0.0), e.0.singular),
                },
            };
            open_run = if closed { 0 } else { open_run + 1 };
            worst = worst.min(m);
            self.write_sample(io, k, &joints);
            before = Some((joints, closed));
        }
        if let Some((last, true)) = before
            && io.n >= 2
        {
            let first = self.gather_sample(io, &rows, 0);
            let (a0, a1) = (self.known_of(&last), self.known_of(&first));
            let back = scan::follow(t, c, (&a0, &a1), &last);
            let jump = back.map_or(f64::INFINITY, |r| scan::apart(t, &r.joints, &first));
            if jump > 1e-6 * (1.0 + c.size) {
                worst = worst.min(-jump.min(c.size));
            }
        }
        worst
    }

    /// Sample `k` of a batch as solved: its known and placed joints.
    fn gather_sample(&self, io: &BatchIo<'_>, rows: &[(&[f64], &[f64])], k: usize) -> Joints {
        let mut p = self.at_sample(rows, k);
        let n = io.n;
        for i in 0..self.topology.placed() {
            p[i] = Vec2::new(io.out_x[i * n + k], io.out_y[i * n + k]);
        }
        p
    }

    /// [`Group::fit_pose`]: every length and angle read off the pose, the mode the
    /// pose's assembly's number in the scan.
    fn fit(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        let t = self.topology;
        for (a, b, p) in self.length_pairs() {
            let d = fit.dist(a, b)?;
            fit.assign(p, d)?;
        }
        let p = self.gather(fit.pose);
        for l in 0..t.links() {
            let (o, m) = (t.offset(l), t.members(l));
            let base = (p[m[1] as usize] - p[m[0] as usize]).angle();
            for k in 2..m.len() {
                let a = (p[m[k] as usize] - p[m[0] as usize]).angle() - base;
                fit.assign(self.params[o + 2 * k - 2] as ParamId, a)?;
            }
        }
        let c = self.consts(&fit.values);
        let roots = self.roots(&c, &p);
        match scan::nearest(&t, &roots, &p) {
            Some(k) if k < MODES && scan::apart(&t, &roots[k].joints, &p) <= 1e-6 * (1.0 + c.size) => {
                self.mode = k;
                Ok(())
            }
            _ => Err(PoseError::Malformed(format!(
                "the pose's assembly of the {}-link group is not among its first {MODES} in scan order",
                t.links()
            ))),
        }
    }

    /// [`Group::sample_pose`]: each placed joint drawn round the known joints' middle,
    /// on its circle where a fixed length (the user's thigh) ties it to a joint already
    /// drawn; false unless every length lands in the ranges and every fixed one holds.
    fn draw(&self, s: &mut PoseSampler<'_>) -> bool {
        let p = self.gather(&s.pose);
        let known = self.known_of(&p);
        let mid = (1.0 / known.len() as f64) * known.iter().fold(Vec2::ZERO, |a, &k| a + k);
        let half = known.iter().map(|k| (*k - mid).norm()).fold(1.0f64, f64::max);
        let pairs = self.length_pairs();
        for &j in self.placed_ids() {
            let fixed = pairs.iter().find_map(|&(a, b, q)| {
                let other = if b == j { a } else if a == j { b } else { return None };
                let spec = &s.lk.params[q];
                (spec.fixed && s.pose[other].is_finite() && other != j).then_some((other, spec.lower))
            });
            s.pose[j] = match fixed {
                Some((other, len)) => {
                    let towards = (mid - s.pose[other]).angle() + s.rng.range(-1.2, 1.2);
                    s.pose[other] + len * Vec2::from_angle(towards)
                }
                None => mid + (s.rng.range(0.2, 1.1) * half) * Vec2::from_angle(s.rng.range(0.0, std::f64::consts::TAU)),
            };
        }
        let ok = |l: f64| (s.ranges.length.0..=s.ranges.length.1).contains(&l);
        pairs.iter().all(|&(a, b, q)| {
            let (d, spec) = ((s.pose[a] - s.pose[b]).norm(), &s.lk.params[q]);
            ok(d) && (!spec.fixed || (d - spec.lower).abs() <= 1e-9 * spec.lower)
        })
    }
}

impl LinkageBuilder {
    /// Adds a general Assur group (names as in its design-file entry).
    pub fn general(&mut self, e: &GeneralEntry) -> Result<(), ModelError> {
        let ctx = format!("general group {}", e.joints.concat());
        if e.mode >= MODES {
            return Err(invalid(&ctx, format!("a general group has at most {MODES} assembly modes (0 to {})", MODES - 1)));
        }
        let names: Vec<&String> = e.joints.iter().chain(&e.known).collect();
        let local = |n: &String| names.iter().position(|m| *m == n);
        let mut members = Vec::new();
        for l in &e.links {
            let m: Option<Vec<usize>> = l.joints.iter().map(local).collect();
            members.push(m.ok_or_else(|| invalid(&ctx, format!("link `{}` names a joint not in the group", l.link)))?);
        }
        let topology = Topology::new(e.joints.len(), e.known.len(), &members).map_err(|m| invalid(&ctx, m))?;
        if plan(&topology).is_none() {
            return Err(invalid(&ctx, "it cannot be cut open at three link angles or fewer"));
        }
        let mut known = [0u16; MAX_KNOWN];
        for (k, n) in known.iter_mut().zip(&e.known) {
            *k = self.placed_joint(&ctx, n)? as u16;
        }
        let (links, params) = self.general_links(&ctx, e, &topology)?;
        let mut joints = [0; MAX_PLACED];
        for (j, n) in joints.iter_mut().zip(&e.joints) {
            *j = self.new_joint(&ctx, n)?;
        }
        let g = General {
            topology,
            joints,
            known,
            links,
            params,
            mode: e.mode,
        };
        for l in 0..topology.links() {
            let m = topology.members(l);
            for &j in m {
                self.require_on_link(&ctx, links[l] as LinkId, g.joint(j as usize))?;
            }
            self.set_frame(&ctx, links[l] as LinkId, (g.joint(m[0] as usize), g.joint(m[1] as usize)))?;
        }
        self.push_step(Step::General(g))
    }

    /// A general group's links (distinct) and its parameters in the closure's layout.
    fn general_links(
        &self,
        ctx: &str,
        e: &GeneralEntry,
        t: &Topology,
    ) -> Result<([u16; MAX_LINKS], [u16; MAX_ROWS]), ModelError> {
        let (mut links, mut params) = ([0u16; MAX_LINKS], [0u16; MAX_ROWS]);
        for (l, entry) in e.links.iter().enumerate() {
            links[l] = self.link_of(ctx, &entry.link)? as u16;
            if links[..l].contains(&links[l]) {
                return Err(invalid(ctx, format!("link `{}` is named twice", entry.link)));
            }
            let want = 2 * t.members(l).len() - 3;
            if entry.params.len() != want {
                return Err(invalid(
                    ctx,
                    format!("link `{}` needs {want} parameters (its base length, then a length and an angle per further joint)", entry.link),
                ));
            }
            let o = t.offset(l);
            for (i, name) in entry.params.iter().enumerate() {
                let unit = if i > 0 && i % 2 == 0 { Unit::Radian } else { Unit::Millimetre };
                params[o + i] = self.param_of(ctx, name, unit)? as u16;
            }
        }
        Ok((links, params))
    }
}

/// The group of links `links` (six or more) in an atlas leg: each link's joints with
/// its outer joint (if any) first, then its joints to the group's other links; the
/// outer joints made known first; assembly mode 0.
fn atlas_general(w: &mut dyn LegBuild, links: u16) -> Result<(), ModelError> {
    let placed_links = w.placed_links();
    let (mut inner, mut outer, mut members) = (Vec::new(), Vec::new(), Vec::new());
    for v in bits(links) {
        let mut js = Vec::new();
        for k in bits(w.neighbours(v) & placed_links) {
            let name = w.joint(v, k);
            w.on_link(&name, k)?;
            outer.push(name.clone());
            js.push(name);
        }
        for u in bits(w.neighbours(v) & links) {
            let name = w.joint(v, u);
            if !inner.contains(&name) {
                inner.push(name.clone());
            }
            js.push(name);
        }
        members.push((v, js));
    }
    let mut entry_links = Vec::new();
    for (v, js) in &members {
        let (j0, j1) = (&js[0], &js[1]);
        let mut params = vec![w.length(j0, j1)?];
        for jk in &js[2..] {
            params.push(w.length(j0, jk)?);
            params.push(w.angle(&format!("angle at {j0} from {j0}{j1} to {j0}{jk}"))?);
        }
        entry_links.push(GeneralLink {
            link: w.link_name(*v),
            joints: js.clone(),
            params,
        });
    }
    let entry = GeneralEntry {
        joints: inner,
        known: outer,
        links: entry_links,
        mode: 0,
    };
    w.builder().general(&entry)?;
    for (v, js) in &members {
        w.positioned(*v, &js[0], &js[1]);
    }
    Ok(())
}

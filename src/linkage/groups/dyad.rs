//! The RRR dyad (class II Assur group): two links meeting at a new joint.
//!
//! Positions use the trigonometry-free construction: with known joints P1, P2 at
//! distance d and link lengths a, b, the new joint is `P1 + λ·(P2−P1) ± h·perp(P2−P1)`
//! with `λ = (a² − b² + d²)/(2d²)` and `h = √(a²/d² − λ²)`. Velocities and accelerations
//! come from differentiating the two circle constraints: a 2×2 linear solve.

use super::assur::{AssurKind, LegBuild, bits, misshapen};
use super::{BatchIo, Constants, CrankState, Group, GroupFailure, Matching, PoseFit, PoseSampler, Step};
use crate::geom::Vec2;
use crate::linkage::kinematics::{Motion, PoseError, parabola_min};
use crate::linkage::model::{Branch, JointId, LinkId, Linkage, LinkageBuilder, ModelError, ParamId, Unit, invalid};
use serde::{Deserialize, Serialize};

/// An RRR dyad: two links `first–joint` and `second–joint` meeting at the new joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dyad {
    /// Known joint at the far end of `first_link`.
    pub first: JointId,
    /// The joint placed (the dyad's middle joint).
    pub joint: JointId,
    /// Known joint at the far end of `second_link`.
    pub second: JointId,
    /// Link carrying `first` and `joint`; its angle is that of `first → joint`.
    pub first_link: LinkId,
    /// Length `first–joint` (mm).
    pub first_length: ParamId,
    /// Link carrying `second` and `joint`; its angle is that of `second → joint`.
    pub second_link: LinkId,
    /// Length `second–joint` (mm).
    pub second_length: ParamId,
    /// Assembly branch.
    pub branch: Branch,
    /// The link whose angle the thesis's eq. 3.2 solves for in this loop (its loop's
    /// output link); it fixes how `branch` reads as a configuration digit.
    pub solved: DyadSide,
}

/// One of a dyad's two links.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DyadSide {
    /// The link from the first known joint to the middle joint.
    First,
    /// The link from the second known joint to the middle joint.
    Second,
}

/// A dyad in a design file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DyadEntry {
    /// Known joint on the first link.
    pub first: String,
    /// Joint placed.
    pub joint: String,
    /// Known joint on the second link.
    pub second: String,
    /// First link.
    pub first_link: String,
    /// First link's length parameter.
    pub first_length: String,
    /// Second link.
    pub second_link: String,
    /// Second link's length parameter.
    pub second_length: String,
    /// `left` or `right` of first → second.
    pub branch: BranchEntry,
    /// Which link (`first` or `second`, default `second`) is the loop's solved output
    /// link, for the thesis's configuration digits.
    #[serde(default = "default_solved", skip_serializing_if = "is_second")]
    pub solved_link: SideEntry,
}

/// Dyad side spelling in files.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SideEntry {
    /// See [`DyadSide::First`].
    First,
    /// See [`DyadSide::Second`].
    Second,
}

fn default_solved() -> SideEntry {
    SideEntry::Second
}

fn is_second(s: &SideEntry) -> bool {
    *s == SideEntry::Second
}

/// Branch spelling in files.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum BranchEntry {
    /// See [`Branch::Left`].
    Left,
    /// See [`Branch::Right`].
    Right,
}

/// A dyad's constants: lengths `a`, `b` (mm), `a2` = a², `half_diff` = (a² − b²)/2 and
/// the branch's sign.
#[derive(Clone, Copy, Debug)]
pub struct DyadConst {
    /// Length first–joint (mm).
    pub a: f64,
    /// Length second–joint (mm).
    pub b: f64,
    a2: f64,
    half_diff: f64,
    sign: f64,
}

impl DyadConst {
    /// Singularity margin min(d − |a − b|, a + b − d) (mm) at span `d`.
    #[inline]
    pub fn margin(&self, d: f64) -> f64 {
        (d - (self.a - self.b).abs()).min(self.a + self.b - d)
    }

    fn failure(&self, dd: f64, singular: bool) -> GroupFailure {
        let span = dd.sqrt();
        GroupFailure {
            span_mm: span,
            margin_mm: self.margin(span),
            singular,
        }
    }
}

/// Configuration digit (1 or 2) of a dyad with `branch` whose solved link is `solved`.
fn digit_for(branch: Branch, solved: DyadSide) -> u8 {
    match (solved, branch) {
        (DyadSide::Second, Branch::Left) | (DyadSide::First, Branch::Right) => 1,
        _ => 2,
    }
}

impl Group for Dyad {
    type Const = DyadConst;
    type Entry = DyadEntry;
    const KIND: &'static str = "dyad";
    const ASSUR: Option<AssurKind> = Some(AssurKind {
        name: "dyad",
        called: "a dyad",
        links: 2,
        // The only Assur group of two links (class II).
        recognise: |s| s.links == 2,
        closed_form: true,
        build: atlas_dyad,
    });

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
        vec![(self.first, self.joint, self.first_length), (self.second, self.joint, self.second_length)]
    }
    fn fixes(&self, link: LinkId, j: JointId) -> bool {
        (link == self.first_link && (j == self.first || j == self.joint))
            || (link == self.second_link && (j == self.second || j == self.joint))
    }
    fn closes(&self) -> bool {
        true
    }
    fn name(&self, lk: &Linkage) -> String {
        let j = &lk.joints;
        format!("{}–{}–{}", j[self.first], j[self.joint], j[self.second])
    }
    fn constants(&self, cx: &mut Constants<'_>) -> DyadConst {
        let (a, b) = (cx.values[self.first_length], cx.values[self.second_length]);
        cx.known.push((self.first, self.joint, a));
        cx.known.push((self.second, self.joint, b));
        DyadConst {
            a,
            b,
            a2: a * a,
            half_diff: 0.5 * (a * a - b * b),
            sign: self.branch.sign(),
        }
    }
    #[inline(always)]
    fn place(&self, c: &DyadConst, _crank_dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
        let p1 = pos[self.first];
        let d = pos[self.second] - p1;
        let dd = d.norm2();
        let inv = 1.0 / dd;
        let lambda = 0.5 + c.half_diff * inv;
        let h2 = c.a2 * inv - lambda * lambda;
        // `!(h2 >= 0)` also catches NaN from coincident known joints (dd = 0).
        if !(h2 >= 0.0) || !(dd > 0.0) {
            return Err(c.failure(dd, false));
        }
        pos[self.joint] = p1 + lambda * d + (c.sign * h2.sqrt()) * d.perp();
        Ok(())
    }
    fn place_batch(&self, c: &DyadConst, io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
        let (fx, fy) = io.known(self.first);
        let (sx, sy) = io.known(self.second);
        let (out_x, out_y) = (&mut io.out_x[..io.n], &mut io.out_y[..io.n]);
        let mut ok = true;
        for k in 0..out_x.len() {
            let (dx, dy) = (sx[k] - fx[k], sy[k] - fy[k]);
            let inv = 1.0 / (dx * dx + dy * dy);
            let lambda = 0.5 + c.half_diff * inv;
            let h2 = c.a2 * inv - lambda * lambda;
            // Also false for NaN (coincident known joints).
            ok &= h2 >= 0.0;
            let h = c.sign * h2.max(0.0).sqrt();
            out_x[k] = fx[k] + lambda * dx - h * dy;
            out_y[k] = fy[k] + lambda * dy + h * dx;
        }
        if ok {
            return Ok(());
        }
        // Rare path: find the first sample that failed.
        for k in 0..io.n {
            let (dx, dy) = (sx[k] - fx[k], sy[k] - fy[k]);
            let dd = dx * dx + dy * dy;
            let lambda = 0.5 + c.half_diff / dd;
            if !(c.a2 / dd - lambda * lambda >= 0.0) {
                return Err((k, c.failure(dd, false)));
            }
        }
        Ok(())
    }
    fn place_batch_relaxed(&self, c: &DyadConst, io: &mut BatchIo<'_>) -> Option<f64> {
        let (fx, fy) = io.known(self.first);
        let (sx, sy) = io.known(self.second);
        let n = io.n;
        let (out_x, out_y) = (&mut io.out_x[..n], &mut io.out_y[..n]);
        let mut worst = f64::INFINITY;
        let mut worst_k = 0;
        for k in 0..n {
            let (dx, dy) = (sx[k] - fx[k], sy[k] - fy[k]);
            let dd = dx * dx + dy * dy;
            let m = c.margin(dd.sqrt());
            if m < worst {
                worst = m;
                worst_k = k;
            }
            // dd = 0 only if the known joints coincide; keep finite.
            let inv = if dd > 0.0 { 1.0 / dd } else { 0.0 };
            let lambda = 0.5 + c.half_diff * inv;
            let h = c.sign * (c.a2 * inv - lambda * lambda).max(0.0).sqrt();
            out_x[k] = fx[k] + lambda * dx - h * dy;
            out_y[k] = fy[k] + lambda * dy + h * dx;
        }
        // The samples cover one revolution evenly: the true minimum can fall between
        // two, so refine it with a parabola through the neighbours.
        if n >= 3 {
            let m_at = |k: usize| c.margin(((sx[k] - fx[k]).powi(2) + (sy[k] - fy[k]).powi(2)).sqrt());
            let (a, b) = (m_at((worst_k + n - 1) % n), m_at((worst_k + 1) % n));
            worst = worst.min(parabola_min(a, worst, b));
        }
        Some(worst)
    }
    fn rates(&self, c: &DyadConst, _crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
        let (first, second) = (self.first, self.second);
        let q = m.pos[self.joint];
        let r1 = q - m.pos[first];
        let r2 = q - m.pos[second];
        let det = r1.cross(r2);
        // |det| = a·b·sin(transmission angle): zero only when aligned.
        if det.abs() <= 1e-12 * c.a * c.b {
            return Err(c.failure((m.pos[second] - m.pos[first]).norm2(), true));
        }
        let solve = |b1: f64, b2: f64| Vec2::new((r2.y * b1 - r1.y * b2) / det, (r1.x * b2 - r2.x * b1) / det);
        let (v1, v2) = (m.vel[first], m.vel[second]);
        let v = solve(r1.dot(v1), r2.dot(v2));
        let (dv1, dv2) = (v - v1, v - v2);
        let acc = solve(r1.dot(m.acc[first]) - dv1.norm2(), r2.dot(m.acc[second]) - dv2.norm2());
        m.vel[self.joint] = v;
        m.acc[self.joint] = acc;
        m.omega[self.first_link] = r1.cross(dv1) / r1.norm2();
        m.alpha[self.first_link] = r1.cross(acc - m.acc[first]) / r1.norm2();
        m.omega[self.second_link] = r2.cross(dv2) / r2.norm2();
        m.alpha[self.second_link] = r2.cross(acc - m.acc[second]) / r2.norm2();
        Ok(())
    }
    fn reach(&self, c: &DyadConst, span_mm: f64) -> String {
        let (a, b) = (c.a, c.b);
        let apart = format!("its joints are {span_mm:.3} mm apart but the links");
        if span_mm > a + b {
            format!("{apart} reach only {:.3} mm ({a:.3} + {b:.3})", a + b)
        } else {
            format!("{apart} cannot fold closer than {:.3} mm (|{a:.3} − {b:.3}|)", (a - b).abs())
        }
    }
    fn margin(&self, c: &DyadConst, pos: &[Vec2]) -> Option<f64> {
        Some(c.margin((pos[self.second] - pos[self.first]).norm()))
    }
    fn transmission(&self, c: &DyadConst, pos: &[Vec2]) -> Option<f64> {
        super::two_link_transmission(pos, [self.first, self.joint, self.second], (c.a, c.b))
    }
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        let (a, b) = (fit.dist(self.first, self.joint)?, fit.dist(self.second, self.joint)?);
        fit.assign(self.first_length, a)?;
        fit.assign(self.second_length, b)?;
        let pose = fit.pose;
        let side = (pose[self.second] - pose[self.first]).cross(pose[self.joint] - pose[self.first]);
        if side > 0.0 {
            self.branch = Branch::Left;
        } else if side < 0.0 {
            self.branch = Branch::Right;
        }
        Ok(())
    }
    fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool {
        let (p1, p2) = (s.pose[self.first], s.pose[self.second]);
        let d = p2 - p1;
        let dn = d.norm();
        if dn < 20.0 {
            return false;
        }
        let fixed = |p: ParamId| s.lk.params[p].fixed.then_some(s.lk.params[p].lower);
        let turn = |v: Vec2, t: f64| v.rotate_cs(t.cos(), t.sin());
        let q = match (fixed(self.first_length), fixed(self.second_length)) {
            // A fixed length (the user's thigh) puts the joint on its circle, on the
            // wanted side.
            (Some(a), None) => p1 + a * turn((1.0 / dn) * d, self.branch.sign() * s.rng.range(0.6, 2.5)),
            (None, Some(b)) => p2 - b * turn((1.0 / dn) * d, -self.branch.sign() * s.rng.range(0.6, 2.5)),
            (Some(a), Some(b)) => {
                let c = DyadConst {
                    a,
                    b,
                    a2: a * a,
                    half_diff: 0.5 * (a * a - b * b),
                    sign: self.branch.sign(),
                };
                let mut pos = s.pose.clone();
                if self.place(&c, Vec2::ZERO, &mut pos).is_err() {
                    return false;
                }
                pos[self.joint]
            }
            // A middle joint off the line on the wanted side: a well-conditioned triangle.
            (None, None) => {
                let along = s.rng.range(0.25, 0.75);
                let off = s.rng.range(0.35, 0.9) * dn.max(80.0);
                p1 + along * d + (self.branch.sign() * off / dn) * d.perp()
            }
        };
        let (a, b) = ((q - p1).norm(), (q - p2).norm());
        let ok = |l: f64| (s.ranges.length.0..=s.ranges.length.1).contains(&l);
        s.pose[self.joint] = q;
        ok(a) && ok(b)
    }
    fn to_entry(&self, lk: &Linkage) -> DyadEntry {
        let jn = |j: JointId| lk.joints[j].clone();
        DyadEntry {
            first: jn(self.first),
            joint: jn(self.joint),
            second: jn(self.second),
            first_link: lk.links[self.first_link].name.clone(),
            first_length: lk.params[self.first_length].name.clone(),
            second_link: lk.links[self.second_link].name.clone(),
            second_length: lk.params[self.second_length].name.clone(),
            branch: match self.branch {
                Branch::Left => BranchEntry::Left,
                Branch::Right => BranchEntry::Right,
            },
            solved_link: match self.solved {
                DyadSide::First => SideEntry::First,
                DyadSide::Second => SideEntry::Second,
            },
        }
    }
    fn add_entry(d: &DyadEntry, b: &mut LinkageBuilder) -> Result<(), ModelError> {
        let branch = match d.branch {
            BranchEntry::Left => Branch::Left,
            BranchEntry::Right => Branch::Right,
        };
        b.dyad(
            &d.first,
            &d.joint,
            &d.second,
            &d.first_link,
            &d.first_length,
            &d.second_link,
            &d.second_length,
            branch,
        )?;
        match d.solved_link {
            SideEntry::First => b.dyad_solved_link(&d.joint, DyadSide::First),
            SideEntry::Second => Ok(()),
        }
    }
    fn same_structure(&self, o: &Self, m: &mut Matching<'_>) -> bool {
        m.joint(self.first, o.first)
            && m.joint(self.joint, o.joint)
            && m.joint(self.second, o.second)
            && m.link(self.first_link, o.first_link)
            && m.link(self.second_link, o.second_link)
            && m.param(self.first_length, o.first_length)
            && m.param(self.second_length, o.second_length)
            && self.branch == o.branch
            && self.solved == o.solved
    }
    fn modes(&self) -> usize {
        2
    }
    fn mode(&self) -> usize {
        usize::from(digit_for(self.branch, self.solved) - 1)
    }
    fn set_mode(&mut self, mode: usize) {
        if self.mode() != mode.min(1) {
            self.branch = self.branch.flipped();
        }
    }
    fn branch_char(&self) -> Option<char> {
        Some(match self.branch {
            Branch::Left => 'L',
            Branch::Right => 'R',
        })
    }
}

impl Step {
    /// The dyad this step is, if it is one.
    pub fn as_dyad(&self) -> Option<&Dyad> {
        match self {
            Step::Dyad(d) => Some(d),
            _ => None,
        }
    }
}

impl LinkageBuilder {
    /// Adds an RRR dyad `first – joint – second`.
    #[allow(clippy::too_many_arguments)]
    pub fn dyad(
        &mut self,
        first: &str,
        joint: &str,
        second: &str,
        first_link: &str,
        first_length: &str,
        second_link: &str,
        second_length: &str,
        branch: Branch,
    ) -> Result<(), ModelError> {
        let ctx = format!("dyad {first}–{joint}–{second}");
        let f = self.placed_joint(&ctx, first)?;
        let s = self.placed_joint(&ctx, second)?;
        if f == s {
            return Err(invalid(ctx, "the two known joints must differ"));
        }
        let fl = self.link_of(&ctx, first_link)?;
        let sl = self.link_of(&ctx, second_link)?;
        if fl == sl {
            return Err(invalid(ctx, "the two dyad links must differ"));
        }
        let a = self.param_of(&ctx, first_length, Unit::Millimetre)?;
        let b = self.param_of(&ctx, second_length, Unit::Millimetre)?;
        let j = self.new_joint(&ctx, joint)?;
        for (link, known) in [(fl, f), (fl, j), (sl, s), (sl, j)] {
            self.require_on_link(&ctx, link, known)?;
        }
        self.set_frame(&ctx, fl, (f, j))?;
        self.set_frame(&ctx, sl, (s, j))?;
        self.push_step(Step::Dyad(Dyad {
            first: f,
            joint: j,
            second: s,
            first_link: fl,
            first_length: a,
            second_link: sl,
            second_length: b,
            branch,
            solved: DyadSide::Second,
        }))
    }

    /// Marks which link of the dyad placing `joint` is its loop's solved (output) link,
    /// for configuration digits (see [`Linkage::configuration_code`]). The default is
    /// [`DyadSide::Second`].
    pub fn dyad_solved_link(&mut self, joint: &str, side: DyadSide) -> Result<(), ModelError> {
        let ctx = format!("dyad placing `{joint}`");
        let j = self.placed_joint(&ctx, joint)?;
        match self.step_placing_mut(j) {
            Some(Step::Dyad(d)) => {
                d.solved = side;
                Ok(())
            }
            _ => Err(invalid(ctx, "no dyad places this joint")),
        }
    }
}

/// The dyad of links `links` (two) in an atlas leg: their joints to placed links made
/// known first, then the middle joint; configuration left.
fn atlas_dyad(w: &mut dyn LegBuild, links: u16) -> Result<(), ModelError> {
    let mut it = bits(links);
    let (Some(x), Some(y)) = (it.next(), it.next()) else {
        return Err(misshapen("dyad", "a dyad has two links"));
    };
    let known = w.placed_links();
    let outer = |v: usize| bits(w.neighbours(v) & known).next();
    let (Some(kx), Some(ky)) = (outer(x), outer(y)) else {
        return Err(misshapen("dyad", "a dyad link has no joint to a placed link"));
    };
    let (jx, jy, mid) = (w.joint(x, kx), w.joint(y, ky), w.joint(x, y));
    w.on_link(&jx, kx)?;
    w.on_link(&jy, ky)?;
    let la = w.length(&jx, &mid)?;
    let lb = w.length(&jy, &mid)?;
    let (nx, ny) = (w.link_name(x), w.link_name(y));
    w.builder().dyad(&jx, &mid, &jy, &nx, &la, &ny, &lb, Branch::Left)?;
    w.positioned(x, &jx, &mid);
    w.positioned(y, &jy, &mid);
    Ok(())
}

//! The input crank.

use super::{BatchIo, Constants, CrankState, Group, GroupFailure, Matching, PoseFit, PoseSampler};
use crate::geom::Vec2;
use crate::linkage::kinematics::{Motion, PoseError};
use crate::linkage::model::{JointId, LinkId, Linkage, LinkageBuilder, ModelError, ParamId, Unit, invalid};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The input crank: `tip = pivot + length·e^{iφ1}`, φ1 = start − 2π·phase (the crank
/// turns clockwise, one turn per gait cycle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crank {
    /// The crank link; its angle is φ1.
    pub link: LinkId,
    /// Ground pivot.
    pub pivot: JointId,
    /// The joint placed.
    pub tip: JointId,
    /// Crank length parameter (mm).
    pub length: ParamId,
    /// Crank angle at phase 0 (rad), the thesis's β.
    pub start_angle: ParamId,
}

/// The crank in a design file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CrankEntry {
    /// Crank link.
    pub link: String,
    /// Ground pivot.
    pub pivot: String,
    /// Joint placed.
    pub tip: String,
    /// Length parameter.
    pub length: String,
    /// Start-angle parameter (β).
    pub start_angle: String,
}

impl Group for Crank {
    /// The crank length (mm).
    type Const = f64;
    type Entry = CrankEntry;
    const KIND: &'static str = "crank";

    fn placed(&self) -> &[JointId] {
        std::slice::from_ref(&self.tip)
    }
    fn needs(&self) -> Vec<JointId> {
        vec![self.pivot]
    }
    fn positions_links(&self) -> Vec<LinkId> {
        vec![self.link]
    }
    fn lengths(&self) -> Vec<(JointId, JointId, ParamId)> {
        vec![(self.pivot, self.tip, self.length)]
    }
    fn fixes(&self, link: LinkId, joint: JointId) -> bool {
        link == self.link && (joint == self.pivot || joint == self.tip)
    }
    fn constants(&self, cx: &mut Constants<'_>) -> f64 {
        let r = cx.values[self.length];
        *cx.start_angle = cx.values[self.start_angle];
        cx.known.push((self.pivot, self.tip, r));
        r
    }
    #[inline(always)]
    fn place(&self, r: &f64, crank_dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
        pos[self.tip] = pos[self.pivot] + *r * crank_dir;
        Ok(())
    }
    fn place_batch(&self, r: &f64, io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
        let (px, py) = io.known(self.pivot);
        for k in 0..io.n {
            io.out_x[k] = px[k] + r * io.dir_x[k];
            io.out_y[k] = py[k] + r * io.dir_y[k];
        }
        Ok(())
    }
    fn place_batch_relaxed(&self, r: &f64, io: &mut BatchIo<'_>) -> Option<f64> {
        let _ = self.place_batch(r, io);
        None
    }
    fn place_rigid(&self, r: &f64, _crank_link: LinkId, crank_dir: Vec2, pos: &mut [Vec2]) {
        pos[self.tip] = pos[self.pivot] + *r * crank_dir;
    }
    fn rates(&self, r: &f64, crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
        let (u, w, al) = (crank.dir, crank.omega, crank.alpha);
        m.vel[self.tip] = (r * w) * u.perp();
        m.acc[self.tip] = (r * al) * u.perp() - (r * w * w) * u;
        m.omega[self.link] = w;
        m.alpha[self.link] = al;
        Ok(())
    }
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        let d = fit.dist(self.pivot, self.tip)?;
        fit.assign(self.length, d)?;
        fit.assign(self.start_angle, (fit.pose[self.tip] - fit.pose[self.pivot]).angle())
    }
    fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool {
        let r = s.rng.range(s.ranges.crank.0, s.ranges.crank.1);
        let dir = Vec2::from_angle(s.rng.range(0.0, TAU));
        s.pose[self.tip] = s.pose[self.pivot] + r * dir;
        true
    }
    fn to_entry(&self, lk: &Linkage) -> CrankEntry {
        CrankEntry {
            link: lk.links[self.link].name.clone(),
            pivot: lk.joints[self.pivot].clone(),
            tip: lk.joints[self.tip].clone(),
            length: lk.params[self.length].name.clone(),
            start_angle: lk.params[self.start_angle].name.clone(),
        }
    }
    fn add_entry(e: &CrankEntry, b: &mut LinkageBuilder) -> Result<(), ModelError> {
        b.crank(&e.link, &e.pivot, &e.tip, &e.length, &e.start_angle)
    }
    fn same_structure(&self, o: &Self, m: &mut Matching<'_>) -> bool {
        m.link(self.link, o.link)
            && m.joint(self.pivot, o.pivot)
            && m.joint(self.tip, o.tip)
            && m.param(self.length, o.length)
            && m.param(self.start_angle, o.start_angle)
    }
}

impl LinkageBuilder {
    /// Adds the input crank.
    pub fn crank(&mut self, link: &str, pivot: &str, tip: &str, length: &str, start_angle: &str) -> Result<(), ModelError> {
        let ctx = format!("crank `{link}`");
        if self.has_step(Crank::KIND) {
            return Err(invalid(ctx, "a linkage has exactly one crank"));
        }
        let l = self.link_of(&ctx, link)?;
        let p = self.placed_joint(&ctx, pivot)?;
        if !self.is_ground(p) {
            return Err(invalid(&ctx, format!("pivot `{pivot}` is not a ground pivot")));
        }
        let length = self.param_of(&ctx, length, Unit::Millimetre)?;
        let start_angle = self.param_of(&ctx, start_angle, Unit::Radian)?;
        let t = self.new_joint(&ctx, tip)?;
        self.require_on_link(&ctx, l, p)?;
        self.require_on_link(&ctx, l, t)?;
        self.set_frame(&ctx, l, (p, t))?;
        self.push_step(super::Step::Crank(Crank {
            link: l,
            pivot: p,
            tip: t,
            length,
            start_angle,
        }))
    }
}

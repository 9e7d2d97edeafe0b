//! A ground pivot at a distance and direction from another ground pivot.

use super::{BatchIo, Constants, CrankState, Group, GroupFailure, Matching, PoseFit, PoseSampler};
use crate::geom::Vec2;
use crate::linkage::kinematics::{Motion, PoseError};
use crate::linkage::model::{JointId, LinkId, Linkage, LinkageBuilder, ModelError, ParamId, Unit, invalid};
use serde::{Deserialize, Serialize};

/// A ground pivot at `from + length·e^{i·angle}`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundPolar {
    /// The joint placed.
    pub joint: JointId,
    /// The ground pivot it is measured from.
    pub from: JointId,
    /// Distance parameter (mm).
    pub length: ParamId,
    /// Direction parameter (rad, from +x).
    pub angle: ParamId,
}

/// A ground pivot placed from another in a design file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GroundPolarEntry {
    /// Joint placed.
    pub joint: String,
    /// Ground joint measured from.
    pub from: String,
    /// Length parameter.
    pub length: String,
    /// Angle parameter.
    pub angle: String,
}

impl Group for GroundPolar {
    /// Its position (mm).
    type Const = Vec2;
    type Entry = GroundPolarEntry;
    const KIND: &'static str = "ground";

    fn placed(&self) -> &[JointId] {
        std::slice::from_ref(&self.joint)
    }
    fn needs(&self) -> Vec<JointId> {
        vec![self.from]
    }
    fn positions_links(&self) -> Vec<LinkId> {
        Vec::new()
    }
    fn lengths(&self) -> Vec<(JointId, JointId, ParamId)> {
        vec![(self.from, self.joint, self.length)]
    }
    fn fixes(&self, _link: LinkId, _joint: JointId) -> bool {
        false
    }
    fn constants(&self, cx: &mut Constants<'_>) -> Vec2 {
        let p = cx.ground[self.from] + cx.values[self.length] * Vec2::from_angle(cx.values[self.angle]);
        cx.ground[self.joint] = p;
        p
    }
    fn place(&self, c: &Vec2, _crank_dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
        pos[self.joint] = *c;
        Ok(())
    }
    fn place_batch(&self, c: &Vec2, io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
        io.out_x.fill(c.x);
        io.out_y.fill(c.y);
        Ok(())
    }
    fn place_batch_relaxed(&self, c: &Vec2, io: &mut BatchIo<'_>) -> Option<f64> {
        let _ = self.place_batch(c, io);
        None
    }
    fn place_rigid(&self, c: &Vec2, _crank_link: LinkId, _crank_dir: Vec2, pos: &mut [Vec2]) {
        pos[self.joint] = *c;
    }
    fn rates(&self, _c: &Vec2, _crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
        m.vel[self.joint] = Vec2::ZERO;
        m.acc[self.joint] = Vec2::ZERO;
        Ok(())
    }
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        let d = fit.dist(self.from, self.joint)?;
        fit.assign(self.length, d)?;
        fit.assign(self.angle, (fit.pose[self.joint] - fit.pose[self.from]).angle())
    }
    fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool {
        let a = &s.lk.params[self.angle];
        let r = s.rng.range(s.ranges.ground.0, s.ranges.ground.1);
        let dir = Vec2::from_angle(s.rng.range(a.lower, a.upper));
        s.pose[self.joint] = s.pose[self.from] + r * dir;
        true
    }
    fn to_entry(&self, lk: &Linkage) -> GroundPolarEntry {
        GroundPolarEntry {
            joint: lk.joints[self.joint].clone(),
            from: lk.joints[self.from].clone(),
            length: lk.params[self.length].name.clone(),
            angle: lk.params[self.angle].name.clone(),
        }
    }
    fn add_entry(e: &GroundPolarEntry, b: &mut LinkageBuilder) -> Result<(), ModelError> {
        b.ground_polar(&e.joint, &e.from, &e.length, &e.angle)
    }
    fn same_structure(&self, o: &Self, m: &mut Matching<'_>) -> bool {
        m.joint(self.joint, o.joint) && m.joint(self.from, o.from) && m.param(self.length, o.length) && m.param(self.angle, o.angle)
    }
}

impl LinkageBuilder {
    /// Places a ground pivot at `length`·e^{i·angle} from another ground pivot.
    pub fn ground_polar(&mut self, joint: &str, from: &str, length: &str, angle: &str) -> Result<(), ModelError> {
        let ctx = format!("ground pivot `{joint}`");
        let f = self.placed_joint(&ctx, from)?;
        if !self.is_ground(f) {
            return Err(invalid(&ctx, format!("`{from}` is not a ground pivot")));
        }
        let length = self.param_of(&ctx, length, Unit::Millimetre)?;
        let angle = self.param_of(&ctx, angle, Unit::Radian)?;
        let j = self.new_joint(&ctx, joint)?;
        self.add_ground_joint(j);
        self.push_step(super::Step::GroundPolar(GroundPolar {
            joint: j,
            from: f,
            length,
            angle,
        }))
    }
}

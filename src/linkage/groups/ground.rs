//! A ground pivot at fixed coordinates.

use super::{BatchIo, Constants, CrankState, Group, GroupFailure, Matching, PoseFit, PoseSampler};
use crate::geom::Vec2;
use crate::linkage::kinematics::{Motion, PoseError};
use crate::linkage::model::{JointId, LinkId, Linkage, LinkageBuilder, ModelError, invalid};
use serde::{Deserialize, Serialize};

/// A pivot on the ground (frame) link at fixed coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    /// The joint placed.
    pub joint: JointId,
    /// x (mm).
    pub x_mm: f64,
    /// y (mm).
    pub y_mm: f64,
}

/// A fixed ground pivot in a design file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GroundEntry {
    /// Joint placed.
    pub joint: String,
    /// x (mm).
    pub x_mm: f64,
    /// y (mm).
    pub y_mm: f64,
}

impl Ground {
    fn at(&self) -> Vec2 {
        Vec2::new(self.x_mm, self.y_mm)
    }
}

impl Group for Ground {
    type Const = ();
    type Entry = GroundEntry;
    const KIND: &'static str = "ground";

    fn placed(&self) -> &[JointId] {
        std::slice::from_ref(&self.joint)
    }
    fn needs(&self) -> Vec<JointId> {
        Vec::new()
    }
    fn positions_links(&self) -> Vec<LinkId> {
        Vec::new()
    }
    fn lengths(&self) -> Vec<(JointId, JointId, crate::linkage::model::ParamId)> {
        Vec::new()
    }
    fn fixes(&self, _link: LinkId, _joint: JointId) -> bool {
        // A ground pivot on a moving link is fixed on it by that link's own step.
        false
    }
    fn constants(&self, cx: &mut Constants<'_>) {
        cx.ground[self.joint] = self.at();
    }
    fn place(&self, _c: &(), _crank_dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
        pos[self.joint] = self.at();
        Ok(())
    }
    fn place_batch(&self, _c: &(), io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
        io.out_x.fill(self.x_mm);
        io.out_y.fill(self.y_mm);
        Ok(())
    }
    fn place_batch_relaxed(&self, c: &(), io: &mut BatchIo<'_>) -> Option<f64> {
        let _ = self.place_batch(c, io);
        None
    }
    fn place_rigid(&self, _c: &(), _crank_link: LinkId, _crank_dir: Vec2, pos: &mut [Vec2]) {
        pos[self.joint] = self.at();
    }
    fn rates(&self, _c: &(), _crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
        m.vel[self.joint] = Vec2::ZERO;
        m.acc[self.joint] = Vec2::ZERO;
        Ok(())
    }
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        let scale = 1.0 + self.x_mm.abs() + self.y_mm.abs();
        if (fit.pose[self.joint] - self.at()).norm() > 1e-9 * scale {
            return Err(PoseError::FixedJoint {
                joint: fit.lk.joints[self.joint].clone(),
                x: self.x_mm,
                y: self.y_mm,
            });
        }
        Ok(())
    }
    fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool {
        s.pose[self.joint] = self.at();
        true
    }
    fn to_entry(&self, lk: &Linkage) -> GroundEntry {
        GroundEntry {
            joint: lk.joints[self.joint].clone(),
            x_mm: self.x_mm,
            y_mm: self.y_mm,
        }
    }
    fn add_entry(e: &GroundEntry, b: &mut LinkageBuilder) -> Result<(), ModelError> {
        b.ground_fixed(&e.joint, e.x_mm, e.y_mm)
    }
    fn same_structure(&self, other: &Self, m: &mut Matching<'_>) -> bool {
        m.joint(self.joint, other.joint) && self.x_mm == other.x_mm && self.y_mm == other.y_mm
    }
}

impl LinkageBuilder {
    /// Places a ground pivot at fixed coordinates (mm).
    pub fn ground_fixed(&mut self, joint: &str, x_mm: f64, y_mm: f64) -> Result<(), ModelError> {
        let ctx = format!("ground pivot `{joint}`");
        if !(x_mm.is_finite() && y_mm.is_finite()) {
            return Err(invalid(ctx, "coordinates must be finite"));
        }
        let j = self.new_joint(&ctx, joint)?;
        self.add_ground_joint(j);
        self.push_step(super::Step::Ground(Ground { joint: j, x_mm, y_mm }))
    }
}

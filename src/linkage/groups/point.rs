//! A point fixed on an already positioned link.

use super::{BatchIo, Constants, CrankState, Group, GroupFailure, Matching, PoseFit, PoseSampler};
use crate::geom::{Vec2, wrap_pi};
use crate::linkage::kinematics::{Motion, PoseError};
use crate::linkage::model::{AngleRef, JointId, LinkId, Linkage, LinkageBuilder, ModelError, Unit, invalid};
use serde::{Deserialize, Serialize};

/// A point fixed on an already placed link: `joint = origin + length·R(angle)·û`, û the
/// unit vector from `reference.0` to `reference.1` (both on `link`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// The joint placed.
    pub joint: JointId,
    /// The rigid link it belongs to.
    pub link: LinkId,
    /// Joint the offset is measured from.
    pub origin: JointId,
    /// Direction on the link the angle is measured from.
    pub reference: (JointId, JointId),
    /// Distance parameter (mm).
    pub length: crate::linkage::model::ParamId,
    /// Angle from the reference direction (rad, counter-clockwise).
    pub angle: AngleRef,
}

/// A point on a link in a design file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PointEntry {
    /// Joint placed.
    pub joint: String,
    /// Link it is fixed on.
    pub link: String,
    /// Joint the offset starts from.
    pub origin: String,
    /// Direction the angle is measured from.
    pub reference: [String; 2],
    /// Length parameter.
    pub length: String,
    /// Angle parameter, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle: Option<String>,
    /// Constant angle added (rad).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub angle_offset_rad: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// A point's constants: `kc`, `ks` are cos and sin scaled by len/|reference|, valid when
/// `known` (the reference pair's distance is a parameter, so no norm per sample).
#[derive(Clone, Copy, Debug)]
pub struct PointConst {
    len: f64,
    cos: f64,
    sin: f64,
    kc: f64,
    ks: f64,
    known: bool,
}

impl Group for Point {
    type Const = PointConst;
    type Entry = PointEntry;
    const KIND: &'static str = "point";

    fn placed(&self) -> &[JointId] {
        std::slice::from_ref(&self.joint)
    }
    fn needs(&self) -> Vec<JointId> {
        vec![self.origin, self.reference.0, self.reference.1]
    }
    fn positions_links(&self) -> Vec<LinkId> {
        Vec::new()
    }
    fn lengths(&self) -> Vec<(JointId, JointId, crate::linkage::model::ParamId)> {
        vec![(self.origin, self.joint, self.length)]
    }
    fn fixes(&self, link: LinkId, joint: JointId) -> bool {
        link == self.link && joint == self.joint
    }
    fn constants(&self, cx: &mut Constants<'_>) -> PointConst {
        let a = self.angle.offset_rad + self.angle.param.map_or(0.0, |p| cx.values[p]);
        let (sin, cos) = a.sin_cos();
        let len = cx.values[self.length];
        let reference = cx.known_length(self.reference.0, self.reference.1);
        cx.known.push((self.origin, self.joint, len));
        let scale = reference.map_or(0.0, |r| len / r);
        PointConst {
            len,
            cos,
            sin,
            kc: cos * scale,
            ks: sin * scale,
            known: reference.is_some(),
        }
    }
    #[inline(always)]
    fn place(&self, c: &PointConst, _crank_dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
        let d = pos[self.reference.1] - pos[self.reference.0];
        pos[self.joint] = pos[self.origin]
            + if c.known {
                d.rotate_cs(c.kc, c.ks)
            } else {
                (c.len / d.norm()) * d.rotate_cs(c.cos, c.sin)
            };
        Ok(())
    }
    fn place_batch(&self, c: &PointConst, io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
        let (ox, oy) = io.known(self.origin);
        let (ax, ay) = io.known(self.reference.0);
        let (bx, by) = io.known(self.reference.1);
        for k in 0..io.n {
            let (dx, dy) = (bx[k] - ax[k], by[k] - ay[k]);
            let (cs, sn) = if c.known {
                (c.kc, c.ks)
            } else {
                let d2 = dx * dx + dy * dy;
                // A relaxed solve can collapse a reference pair; keep finite.
                let f = if d2 > 0.0 { c.len / d2.sqrt() } else { 0.0 };
                (c.cos * f, c.sin * f)
            };
            io.out_x[k] = ox[k] + (cs * dx - sn * dy);
            io.out_y[k] = oy[k] + (sn * dx + cs * dy);
        }
        Ok(())
    }
    fn place_batch_relaxed(&self, c: &PointConst, io: &mut BatchIo<'_>) -> Option<f64> {
        let _ = self.place_batch(c, io);
        None
    }
    fn place_rigid(&self, c: &PointConst, crank_link: LinkId, _crank_dir: Vec2, pos: &mut [Vec2]) {
        if self.link == crank_link {
            let d = pos[self.reference.1] - pos[self.reference.0];
            pos[self.joint] = pos[self.origin] + (c.len / d.norm()) * d.rotate_cs(c.cos, c.sin);
        }
    }
    fn rates(&self, _c: &PointConst, _crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
        let r = m.pos[self.joint] - m.pos[self.origin];
        let (w, al) = (m.omega[self.link], m.alpha[self.link]);
        m.vel[self.joint] = m.vel[self.origin] + w * r.perp();
        m.acc[self.joint] = m.acc[self.origin] + al * r.perp() - (w * w) * r;
        Ok(())
    }
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
        let d = fit.dist(self.origin, self.joint)?;
        fit.assign(self.length, d)?;
        let (pose, (r0, r1)) = (fit.pose, self.reference);
        let r = pose[r1] - pose[r0];
        let a = (pose[self.joint] - pose[self.origin]).angle() - r.angle() - self.angle.offset_rad;
        match self.angle.param {
            Some(p) => fit.assign(p, a),
            None if wrap_pi(a).abs() > 1e-9 => Err(PoseError::Malformed(format!(
                "joint `{}` must lie at a fixed angle on its link; the pose turns it by {a:.6} rad",
                fit.lk.joints[self.joint]
            ))),
            None => Ok(()),
        }
    }
    fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool {
        let p = &s.lk.params[self.length];
        // A point on the crank turns with it all the way round: drawn as far out as
        // the crank's own tip, so that what it drives can follow a whole revolution.
        let range = if self.link == s.lk.crank().0 { s.ranges.crank } else { s.ranges.point };
        let l = if p.fixed { p.lower } else { s.rng.range(range.0, range.1) };
        let a = self.angle.offset_rad
            + self.angle.param.map_or(0.0, |q| {
                let spec = &s.lk.params[q];
                s.rng.range(spec.lower, spec.upper)
            });
        let r = s.pose[self.reference.1] - s.pose[self.reference.0];
        s.pose[self.joint] = s.pose[self.origin] + (l / r.norm()) * r.rotate_cs(a.cos(), a.sin());
        true
    }
    fn to_entry(&self, lk: &Linkage) -> PointEntry {
        let jn = |j: JointId| lk.joints[j].clone();
        PointEntry {
            joint: jn(self.joint),
            link: lk.links[self.link].name.clone(),
            origin: jn(self.origin),
            reference: [jn(self.reference.0), jn(self.reference.1)],
            length: lk.params[self.length].name.clone(),
            angle: self.angle.param.map(|p| lk.params[p].name.clone()),
            angle_offset_rad: self.angle.offset_rad,
        }
    }
    fn add_entry(e: &PointEntry, b: &mut LinkageBuilder) -> Result<(), ModelError> {
        let reference = (e.reference[0].as_str(), e.reference[1].as_str());
        b.point(&e.joint, &e.link, &e.origin, reference, &e.length, e.angle.as_deref(), e.angle_offset_rad)
    }
    fn same_structure(&self, o: &Self, m: &mut Matching<'_>) -> bool {
        m.joint(self.joint, o.joint)
            && m.link(self.link, o.link)
            && m.joint(self.origin, o.origin)
            && m.joint(self.reference.0, o.reference.0)
            && m.joint(self.reference.1, o.reference.1)
            && m.param(self.length, o.length)
            && self.angle.offset_rad == o.angle.offset_rad
            && match (self.angle.param, o.angle.param) {
                (Some(x), Some(y)) => m.param(x, y),
                (None, None) => true,
                _ => false,
            }
    }
}

impl LinkageBuilder {
    /// Adds a point fixed on an already positioned link.
    #[allow(clippy::too_many_arguments)]
    pub fn point(
        &mut self,
        joint: &str,
        link: &str,
        origin: &str,
        reference: (&str, &str),
        length: &str,
        angle_param: Option<&str>,
        angle_offset_rad: f64,
    ) -> Result<(), ModelError> {
        let ctx = format!("point `{joint}`");
        if !angle_offset_rad.is_finite() {
            return Err(invalid(ctx, "angle_offset_rad must be finite"));
        }
        let l = self.link_of(&ctx, link)?;
        if !self.is_positioned(l) {
            return Err(invalid(
                &ctx,
                format!("link `{link}` is not positioned yet (its crank or dyad step must come first)"),
            ));
        }
        let o = self.placed_joint(&ctx, origin)?;
        let r0 = self.placed_joint(&ctx, reference.0)?;
        let r1 = self.placed_joint(&ctx, reference.1)?;
        if r0 == r1 {
            return Err(invalid(&ctx, "the reference direction needs two different joints"));
        }
        let length = self.param_of(&ctx, length, Unit::Millimetre)?;
        let param = match angle_param {
            Some(a) => Some(self.param_of(&ctx, a, Unit::Radian)?),
            None => None,
        };
        let j = self.new_joint(&ctx, joint)?;
        for id in [o, r0, r1, j] {
            self.require_on_link(&ctx, l, id)?;
        }
        self.push_step(super::Step::Point(Point {
            joint: j,
            link: l,
            origin: o,
            reference: (r0, r1),
            length,
            angle: AngleRef {
                param,
                offset_rad: angle_offset_rad,
            },
        }))
    }
}

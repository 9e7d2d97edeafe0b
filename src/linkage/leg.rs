//! Leg roles: which parts of a linkage are the user's thigh and shank, decided once
//! when the linkage is built and kept on it (and in its design file), so that every
//! user of "the thigh" — project files, subject data, dynamics, drawings — reads the
//! same answer.

use super::model::{Direction, JointId, LinkId, Linkage, ModelError, ParamId, Unit, invalid};
use serde::{Deserialize, Serialize};

/// The leg a linkage moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Leg {
    /// The output that is the hip angle (matched to the gait's `hip` column).
    pub hip_output: usize,
    /// The output that is the knee angle, if the linkage drives a knee.
    pub knee_output: Option<usize>,
    /// The link the thigh is strapped to: it turns with the hip angle.
    pub thigh: LinkId,
    /// The hip joint: the thigh's pivot on the frame.
    pub hip: JointId,
    /// The knee joint on the thigh, if the linkage drives a knee.
    pub knee: Option<JointId>,
    /// The link the shank is strapped to, if the linkage drives a knee.
    pub shank: Option<LinkId>,
    /// The fixed parameter that is the user's thigh length (hip to knee, mm), if one
    /// sets that distance.
    pub thigh_length: Option<ParamId>,
}

/// A joint of the user's leg that an output of the linkage drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Role {
    /// The hip: the thigh's angle from hanging down.
    Hip,
    /// The knee: the shank's angle from the thigh's line.
    Knee,
}

impl Role {
    /// Both roles, hip first.
    pub const BOTH: [Role; 2] = [Role::Hip, Role::Knee];

    /// The joint's name in messages and as a gait column (`"hip"`).
    pub fn name(self) -> &'static str {
        match self {
            Role::Hip => "hip",
            Role::Knee => "knee",
        }
    }
}

impl Leg {
    /// The output that drives `role`, if the linkage drives that joint.
    pub fn output(&self, role: Role) -> Option<usize> {
        match role {
            Role::Hip => Some(self.hip_output),
            Role::Knee => self.knee_output,
        }
    }
}

impl Linkage {
    /// The name of the output that drives `role`, if the linkage has leg roles and
    /// drives that joint.
    pub fn role_output(&self, role: Role) -> Option<&str> {
        let i = self.leg?.output(role)?;
        self.outputs.get(i).map(|o| o.name.as_str())
    }

    /// The role the output named `name` drives, if any.
    pub fn output_role(&self, name: &str) -> Option<Role> {
        Role::BOTH.into_iter().find(|&r| self.role_output(r) == Some(name))
    }

    /// The names of the outputs that drive the leg's joints, hip first.
    pub fn leg_outputs(&self) -> Vec<&str> {
        Role::BOTH.into_iter().filter_map(|r| self.role_output(r)).collect()
    }
}

/// Leg roles in a design file, by name.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LegEntry {
    /// Hip output.
    pub hip_output: String,
    /// Knee output.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knee_output: Option<String>,
    /// Thigh link.
    pub thigh: String,
    /// Hip joint.
    pub hip: String,
    /// Knee joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knee: Option<String>,
    /// Shank link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shank: Option<String>,
    /// Thigh-length parameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thigh_length: Option<String>,
}

impl Leg {
    /// The roles a linkage's structure gives: the thigh is the link of the `hip`
    /// output's direction, the hip its ground pivot; the knee is the joint the `knee`
    /// output's two directions share, the shank the link of its reference direction;
    /// the thigh length is the fixed length parameter between hip and knee. `None` when
    /// the linkage has no `hip` output on a link pivoted on the frame.
    pub fn find(lk: &Linkage) -> Option<Leg> {
        let hip_output = lk.outputs.iter().position(|o| o.name == "hip")?;
        let Direction::Joints(a, b) = lk.outputs[hip_output].direction else {
            return None;
        };
        let thigh = link_with(lk, a, b)?;
        let hip = [a, b].into_iter().find(|j| lk.ground_joints.contains(j))?;
        let knee_output = lk.outputs.iter().position(|o| o.name == "knee");
        let (knee, shank) = match knee_output.map(|k| (lk.outputs[k].direction, lk.outputs[k].relative_to)) {
            Some((Direction::Joints(p, q), Direction::Joints(r, s))) => {
                let knee = [p, q].into_iter().find(|j| *j == r || *j == s);
                (knee, link_with(lk, r, s))
            }
            _ => (None, None),
        };
        let mut leg = Leg {
            hip_output,
            knee_output,
            thigh,
            hip,
            knee,
            shank,
            thigh_length: None,
        };
        leg.thigh_length = leg.length_param(lk);
        Some(leg)
    }

    /// The fixed millimetre parameter that sets the distance hip–knee, if any.
    fn length_param(&self, lk: &Linkage) -> Option<ParamId> {
        let knee = self.knee?;
        let pair = |a: JointId, b: JointId| (a, b) == (self.hip, knee) || (b, a) == (self.hip, knee);
        lk.steps
            .iter()
            .flat_map(|s| s.lengths())
            .find(|&(a, b, _)| pair(a, b))
            .map(|(.., p)| p)
            .filter(|&p| lk.params[p].fixed && lk.params[p].unit == Unit::Millimetre)
    }

    /// Checks roles against the linkage: the thigh carries hip and knee, the hip is on
    /// the frame, the shank carries the knee, the outputs exist.
    pub fn check(&self, lk: &Linkage) -> Result<(), ModelError> {
        let ctx = "leg roles";
        let on = |l: LinkId, j: JointId| lk.links.get(l).is_some_and(|x| x.joints.contains(&j));
        if self.hip_output >= lk.outputs.len() || self.knee_output.is_some_and(|k| k >= lk.outputs.len()) {
            return Err(invalid(ctx, "an output is missing"));
        }
        if !on(self.thigh, self.hip) || !lk.ground_joints.contains(&self.hip) {
            return Err(invalid(ctx, "the hip must be a ground pivot on the thigh link"));
        }
        if let Some(k) = self.knee
            && (!on(self.thigh, k) || self.shank.is_some_and(|s| !on(s, k)))
        {
            return Err(invalid(ctx, "the knee must be on the thigh and on the shank"));
        }
        if let Some(p) = self.thigh_length
            && !(lk.params.get(p).is_some_and(|q| q.fixed && q.unit == Unit::Millimetre))
        {
            return Err(invalid(ctx, "the thigh length must be a fixed length parameter"));
        }
        Ok(())
    }

    /// The design-file entry.
    pub fn to_entry(&self, lk: &Linkage) -> LegEntry {
        LegEntry {
            hip_output: lk.outputs[self.hip_output].name.clone(),
            knee_output: self.knee_output.map(|k| lk.outputs[k].name.clone()),
            thigh: lk.links[self.thigh].name.clone(),
            hip: lk.joints[self.hip].clone(),
            knee: self.knee.map(|k| lk.joints[k].clone()),
            shank: self.shank.map(|s| lk.links[s].name.clone()),
            thigh_length: self.thigh_length.map(|p| lk.params[p].name.clone()),
        }
    }

    /// Roles from a design-file entry, checked against the linkage.
    pub fn from_entry(e: &LegEntry, lk: &Linkage) -> Result<Leg, ModelError> {
        let unknown = |kind: &'static str, name: &str| ModelError::Unknown {
            context: "leg roles".into(),
            kind,
            name: name.into(),
        };
        let output = |n: &str| {
            lk.outputs
                .iter()
                .position(|o| o.name == n)
                .ok_or_else(|| unknown("output", n))
        };
        let joint = |n: &str| lk.joint_id(n).ok_or_else(|| unknown("joint", n));
        let link = |n: &str| lk.link_id(n).ok_or_else(|| unknown("link", n));
        let leg = Leg {
            hip_output: output(&e.hip_output)?,
            knee_output: e.knee_output.as_deref().map(output).transpose()?,
            thigh: link(&e.thigh)?,
            hip: joint(&e.hip)?,
            knee: e.knee.as_deref().map(joint).transpose()?,
            shank: e.shank.as_deref().map(link).transpose()?,
            thigh_length: match e.thigh_length.as_deref() {
                Some(n) => Some(lk.param_id(n).ok_or_else(|| unknown("parameter", n))?),
                None => None,
            },
        };
        leg.check(lk)?;
        Ok(leg)
    }
}

/// The link carrying both `a` and `b`.
fn link_with(lk: &Linkage, a: JointId, b: JointId) -> Option<LinkId> {
    lk.links
        .iter()
        .position(|l| l.joints.contains(&a) && l.joints.contains(&b))
}

impl Linkage {
    /// The parameter that is the user's thigh length (hip to knee, mm), from the leg
    /// roles: the one rule project files, gait files' subject data, synthesis and the
    /// command line read.
    pub fn thigh_param(&self) -> Option<ParamId> {
        self.leg.and_then(|l| l.thigh_length)
    }

    /// The same linkage with other leg roles, checked.
    pub fn with_leg(&self, leg: Option<Leg>) -> Result<Linkage, ModelError> {
        if let Some(l) = &leg {
            l.check(self)?;
        }
        Ok(Linkage { leg, ..self.clone() })
    }
}

//! Linkage model: a topology compiled once into an ordered list of solve steps over
//! one flat, named parameter vector.
//!
//! A [`Linkage`] is data, not code. Every type — the thesis's type D and every type the
//! type synthesis generates — is a list of [`Step`]s: ground pivots, one crank, points
//! fixed on already-placed links, and RRR dyads with an explicit [`Branch`]. The solver
//! in [`crate::linkage::kinematics`] walks the steps in order; there are no per-type loop
//! equations anywhere.
//!
//! Build a linkage with [`LinkageBuilder`], which checks names, solve order, link
//! membership and the degree of freedom (Grübler) as it goes.

use std::collections::HashMap;
use std::fmt;

/// Largest number of parameters, joints, links or outputs a linkage may have. Guards
/// against hostile files; real designs have a few dozen.
pub const MAX_ITEMS: usize = 512;

/// Index of a joint (a named point) in [`Linkage::joints`].
pub type JointId = usize;
/// Index of a moving link in [`Linkage::links`].
pub type LinkId = usize;
/// Index of a parameter in [`Linkage::params`] and in the flat parameter vector.
pub type ParamId = usize;

/// Physical unit of a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// A length in millimetres (must be positive).
    Millimetre,
    /// An angle in radians.
    Radian,
}

impl Unit {
    /// Short unit symbol used in reports and field names.
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::Millimetre => "mm",
            Unit::Radian => "rad",
        }
    }
}

/// One entry of the flat parameter vector: its name, unit, meaning and default bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    /// Unique name, e.g. `l1` or `alpha3`.
    pub name: String,
    /// Unit of the value and of the bounds.
    pub unit: Unit,
    /// What the parameter is, e.g. "crank AB".
    pub meaning: String,
    /// Default lower bound for synthesis (same unit).
    pub lower: f64,
    /// Default upper bound for synthesis (same unit).
    pub upper: f64,
    /// A fixed input (e.g. the thigh length measured on the user): never optimised.
    pub fixed: bool,
}

/// Which of the two circle intersections an RRR dyad takes: the side of the line from
/// the dyad's `first` known joint to its `second` known joint on which the new joint
/// lies. Constant for the whole cycle — the solver never guesses from the last frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Branch {
    /// New joint to the left of `first → second` (counter-clockwise side).
    Left,
    /// New joint to the right of `first → second`.
    Right,
}

impl Branch {
    /// +1 for left, −1 for right: the sign of the perpendicular offset.
    #[inline]
    pub fn sign(self) -> f64 {
        match self {
            Branch::Left => 1.0,
            Branch::Right => -1.0,
        }
    }

    /// The other branch.
    pub fn flipped(self) -> Branch {
        match self {
            Branch::Left => Branch::Right,
            Branch::Right => Branch::Left,
        }
    }

    /// Lower-case name used in design files.
    pub fn as_str(self) -> &'static str {
        match self {
            Branch::Left => "left",
            Branch::Right => "right",
        }
    }
}

/// An angle made of an optional parameter plus a constant (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleRef {
    /// Parameter added to the offset, if any.
    pub param: Option<ParamId>,
    /// Constant part (rad).
    pub offset_rad: f64,
}

pub use super::groups::{DyadSide, Step};

/// A direction on a link, from one of its joints to another; or the ground's +x axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// The frame's +x axis (angle 0).
    GroundX,
    /// From the first joint to the second (both on one link).
    Joints(JointId, JointId),
}

/// A named output angle: `angle(direction) − angle(relative_to) + offset`, wrapped to
/// (−π, π] at the start of a cycle and followed continuously through it.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Name, matched against the gait's columns (`hip`, `knee`).
    pub name: String,
    /// The measured direction.
    pub direction: Direction,
    /// The direction it is measured from.
    pub relative_to: Direction,
    /// Constant offset (rad).
    pub offset_rad: f64,
    /// Parameters added with a coefficient, e.g. −α5 for the knee.
    pub offset_params: Vec<(ParamId, f64)>,
}

/// A moving link: a rigid body carrying two or more joints.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    /// Unique name, e.g. `CHK`.
    pub name: String,
    /// Its joints, in the order given.
    pub joints: Vec<JointId>,
    /// The direction that defines the link's angle (set by the crank or dyad step that
    /// places the link).
    pub frame: (JointId, JointId),
}

/// A compiled linkage topology: names, the flat parameter list, and the solve order.
#[derive(Clone, Debug, PartialEq)]
pub struct Linkage {
    /// Parameter specs; a design's values are a `Vec<f64>` of the same length.
    pub params: Vec<ParamSpec>,
    /// Joint names; index = [`JointId`].
    pub joints: Vec<String>,
    /// Moving links (the ground link is implicit).
    pub links: Vec<LinkSpec>,
    /// Solve steps in order; each joint is placed by exactly one.
    pub steps: Vec<Step>,
    /// Named output angles.
    pub outputs: Vec<Output>,
    /// Joints on the ground link.
    pub ground_joints: Vec<JointId>,
    /// Which parts are the user's thigh and shank (`None` for a linkage that is not a
    /// leg), decided when the linkage is built.
    pub leg: Option<super::leg::Leg>,
}

/// A link being declared: name, joints, frame once a step sets it.
type PendingLink = (String, Vec<JointId>, Option<(JointId, JointId)>);

/// A structural problem with a linkage definition, naming the element at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A name is used twice.
    #[error("{kind} `{name}` is defined twice")]
    Duplicate {
        /// "parameter", "joint", "link" or "output".
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A reference to a name that does not exist (yet).
    #[error("{context}: unknown {kind} `{name}`")]
    Unknown {
        /// Where the reference appears.
        context: String,
        /// What kind of thing was expected.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A reference to a joint that is not placed by an earlier step.
    #[error("{context}: joint `{name}` is used before a step places it")]
    NotYetPlaced {
        /// Where.
        context: String,
        /// The joint.
        name: String,
    },
    /// Anything else structurally wrong.
    #[error("{context}: {message}")]
    Invalid {
        /// Where.
        context: String,
        /// What.
        message: String,
    },
}

pub(crate) fn invalid(context: impl Into<String>, message: impl Into<String>) -> ModelError {
    ModelError::Invalid {
        context: context.into(),
        message: message.into(),
    }
}

/// Builds a [`Linkage`] by name, checking each element as it is added.
///
/// Steps must be added in solve order. [`LinkageBuilder::build`] checks the whole:
/// every joint placed once, every link's angle fixed by one step, one crank, and one
/// degree of freedom by Grübler's count.
#[derive(Debug, Default)]
pub struct LinkageBuilder {
    params: Vec<ParamSpec>,
    param_ids: HashMap<String, ParamId>,
    joints: Vec<String>,
    joint_ids: HashMap<String, JointId>,
    links: Vec<PendingLink>,
    link_ids: HashMap<String, LinkId>,
    steps: Vec<Step>,
    placed: Vec<bool>,
    outputs: Vec<Output>,
    ground_joints: Vec<JointId>,
}

impl LinkageBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Declares a parameter. Bounds must be finite with `lower <= upper`.
    pub fn param(
        &mut self,
        name: &str,
        unit: Unit,
        meaning: &str,
        bounds: (f64, f64),
        fixed: bool,
    ) -> Result<ParamId, ModelError> {
        if self.param_ids.contains_key(name) {
            return Err(ModelError::Duplicate {
                kind: "parameter",
                name: name.into(),
            });
        }
        check_name("parameter", name)?;
        let (lower, upper) = bounds;
        if !(lower.is_finite() && upper.is_finite() && lower <= upper) {
            return Err(invalid(
                format!("parameter `{name}`"),
                format!("bounds must be finite with lower <= upper, got [{lower}, {upper}]"),
            ));
        }
        if unit == Unit::Millimetre && lower < 0.0 {
            return Err(invalid(
                format!("parameter `{name}`"),
                format!(
                    "a length's lower bound cannot be negative, got {}",
                    crate::text::num(lower)
                ),
            ));
        }
        limit(self.params.len(), "parameters")?;
        let id = self.params.len();
        self.params.push(ParamSpec {
            name: name.into(),
            unit,
            meaning: meaning.into(),
            lower,
            upper,
            fixed,
        });
        self.param_ids.insert(name.into(), id);
        Ok(id)
    }

    /// Declares a moving link by its joints (which may be declared by later steps).
    pub fn link(&mut self, name: &str, joints: &[&str]) -> Result<LinkId, ModelError> {
        if self.link_ids.contains_key(name) {
            return Err(ModelError::Duplicate {
                kind: "link",
                name: name.into(),
            });
        }
        check_name("link", name)?;
        limit(self.links.len(), "links")?;
        if joints.len() < 2 {
            return Err(invalid(format!("link `{name}`"), "a link needs at least two joints"));
        }
        let mut ids = Vec::with_capacity(joints.len());
        for j in joints {
            let id = self.joint_id_or_declare(j)?;
            if ids.contains(&id) {
                return Err(invalid(
                    format!("link `{name}`"),
                    format!("joint `{j}` is listed twice"),
                ));
            }
            ids.push(id);
        }
        let id = self.links.len();
        self.links.push((name.into(), ids, None));
        self.link_ids.insert(name.into(), id);
        Ok(id)
    }

    fn joint_id_or_declare(&mut self, name: &str) -> Result<JointId, ModelError> {
        if let Some(&id) = self.joint_ids.get(name) {
            return Ok(id);
        }
        check_name("joint", name)?;
        limit(self.joints.len(), "joints")?;
        let id = self.joints.len();
        self.joints.push(name.into());
        self.placed.push(false);
        self.joint_ids.insert(name.into(), id);
        Ok(id)
    }

    pub(crate) fn param_of(&self, ctx: &str, name: &str, unit: Unit) -> Result<ParamId, ModelError> {
        let id = *self.param_ids.get(name).ok_or_else(|| ModelError::Unknown {
            context: ctx.into(),
            kind: "parameter",
            name: name.into(),
        })?;
        if self.params[id].unit != unit {
            return Err(invalid(
                ctx,
                format!(
                    "parameter `{name}` is in {} but {} is needed here",
                    self.params[id].unit.symbol(),
                    unit.symbol()
                ),
            ));
        }
        Ok(id)
    }

    pub(crate) fn placed_joint(&self, ctx: &str, name: &str) -> Result<JointId, ModelError> {
        let id = *self.joint_ids.get(name).ok_or_else(|| ModelError::Unknown {
            context: ctx.into(),
            kind: "joint",
            name: name.into(),
        })?;
        if !self.placed[id] {
            return Err(ModelError::NotYetPlaced {
                context: ctx.into(),
                name: name.into(),
            });
        }
        Ok(id)
    }

    pub(crate) fn new_joint(&mut self, ctx: &str, name: &str) -> Result<JointId, ModelError> {
        let id = self.joint_id_or_declare(name)?;
        if self.placed[id] {
            return Err(invalid(
                ctx,
                format!("joint `{name}` is already placed by an earlier step"),
            ));
        }
        Ok(id)
    }

    pub(crate) fn link_of(&self, ctx: &str, name: &str) -> Result<LinkId, ModelError> {
        self.link_ids.get(name).copied().ok_or_else(|| ModelError::Unknown {
            context: ctx.into(),
            kind: "link",
            name: name.into(),
        })
    }

    pub(crate) fn require_on_link(&self, ctx: &str, link: LinkId, joint: JointId) -> Result<(), ModelError> {
        if self.links[link].1.contains(&joint) {
            Ok(())
        } else {
            Err(invalid(
                ctx,
                format!("joint `{}` is not on link `{}`", self.joints[joint], self.links[link].0),
            ))
        }
    }

    pub(crate) fn set_frame(&mut self, ctx: &str, link: LinkId, frame: (JointId, JointId)) -> Result<(), ModelError> {
        if self.links[link].2.is_some() {
            return Err(invalid(
                ctx,
                format!(
                    "link `{}` is already positioned by an earlier step (a link is placed by exactly one crank or dyad)",
                    self.links[link].0
                ),
            ));
        }
        self.links[link].2 = Some(frame);
        Ok(())
    }

    pub(crate) fn push_step(&mut self, step: Step) -> Result<(), ModelError> {
        limit(self.steps.len(), "steps")?;
        for &j in step.placed() {
            self.placed[j] = true;
        }
        self.steps.push(step);
        Ok(())
    }

    /// Records a joint as a ground pivot.
    pub(crate) fn add_ground_joint(&mut self, j: JointId) {
        self.ground_joints.push(j);
    }

    /// True when `j` is a ground pivot.
    pub(crate) fn is_ground(&self, j: JointId) -> bool {
        self.ground_joints.contains(&j)
    }

    /// True when an earlier step fixed the angle of `link`.
    pub(crate) fn is_positioned(&self, link: LinkId) -> bool {
        self.links[link].2.is_some()
    }

    /// True when a step of this kind was added.
    pub(crate) fn has_step(&self, kind: &str) -> bool {
        self.steps.iter().any(|s| s.kind() == kind)
    }

    /// The step that places `j`, to amend it.
    pub(crate) fn step_placing_mut(&mut self, j: JointId) -> Option<&mut Step> {
        self.steps.iter_mut().find(|s| s.placed().contains(&j))
    }

    fn direction(&self, ctx: &str, d: Option<(&str, &str)>) -> Result<Direction, ModelError> {
        let Some((a, b)) = d else {
            return Ok(Direction::GroundX);
        };
        let ja = self.placed_joint(ctx, a)?;
        let jb = self.placed_joint(ctx, b)?;
        if ja == jb {
            return Err(invalid(ctx, "a direction needs two different joints"));
        }
        let on_one_link = self.links.iter().any(|l| l.1.contains(&ja) && l.1.contains(&jb))
            || (self.ground_joints.contains(&ja) && self.ground_joints.contains(&jb));
        if !on_one_link {
            return Err(invalid(
                ctx,
                format!("`{a}` and `{b}` are not on one link, so `{a}→{b}` is not a link direction"),
            ));
        }
        Ok(Direction::Joints(ja, jb))
    }

    /// Adds a named output angle `angle(direction) − angle(relative_to) + offset`;
    /// `None` for `relative_to` means the ground's +x axis.
    pub fn output(
        &mut self,
        name: &str,
        direction: (&str, &str),
        relative_to: Option<(&str, &str)>,
        offset_rad: f64,
        offset_params: &[(&str, f64)],
    ) -> Result<(), ModelError> {
        let ctx = format!("output `{name}`");
        check_name("output", name)?;
        if self.outputs.iter().any(|o| o.name == name) {
            return Err(ModelError::Duplicate {
                kind: "output",
                name: name.into(),
            });
        }
        limit(self.outputs.len(), "outputs")?;
        if !offset_rad.is_finite() {
            return Err(invalid(ctx, "offset_rad must be finite"));
        }
        let direction = self.direction(&ctx, Some(direction))?;
        let relative_to = self.direction(&ctx, relative_to)?;
        let mut params = Vec::with_capacity(offset_params.len());
        for &(p, c) in offset_params {
            if !c.is_finite() {
                return Err(invalid(&ctx, format!("coefficient of `{p}` must be finite")));
            }
            params.push((self.param_of(&ctx, p, Unit::Radian)?, c));
        }
        self.outputs.push(Output {
            name: name.into(),
            direction,
            relative_to,
            offset_rad,
            offset_params: params,
        });
        Ok(())
    }

    /// Checks the whole and returns the compiled linkage.
    pub fn build(self) -> Result<Linkage, ModelError> {
        for (i, placed) in self.placed.iter().enumerate() {
            if !placed {
                return Err(invalid(
                    format!("joint `{}`", self.joints[i]),
                    "is listed on a link but no step places it",
                ));
            }
        }
        let mut links = Vec::with_capacity(self.links.len());
        for (name, joints, frame) in self.links {
            let Some(frame) = frame else {
                return Err(invalid(format!("link `{name}`"), "no crank or dyad step positions it"));
            };
            links.push(LinkSpec { name, joints, frame });
        }
        if !self
            .steps
            .iter()
            .any(|s| s.kind() == <super::groups::Crank as super::groups::Group>::KIND)
        {
            return Err(invalid("linkage", "has no crank"));
        }
        if self.outputs.is_empty() {
            return Err(invalid("linkage", "has no outputs"));
        }
        // Points placed on a link must belong to it, and every joint of a link must be
        // placed by a step that knows the link; otherwise the link is not rigid.
        for (li, l) in links.iter().enumerate() {
            for &j in &l.joints {
                let placed_on_link = self.steps.iter().any(|s| s.fixes(li, j));
                if !placed_on_link {
                    return Err(invalid(
                        format!("link `{}`", l.name),
                        format!(
                            "joint `{}` is listed on it but no step fixes it on this link (add a point step or remove it)",
                            self.joints[j]
                        ),
                    ));
                }
            }
        }
        let linkage = Linkage {
            params: self.params,
            joints: self.joints,
            links,
            steps: self.steps,
            outputs: self.outputs,
            ground_joints: self.ground_joints,
            leg: None,
        };
        let linkage = Linkage {
            leg: super::leg::Leg::find(&linkage),
            ..linkage
        };
        let dof = linkage.grubler_dof();
        if dof != 1 {
            return Err(invalid(
                "linkage",
                format!("has {dof} degrees of freedom by Grübler's count; exolink models 1-DOF linkages"),
            ));
        }
        Ok(linkage)
    }
}

fn check_name(kind: &'static str, name: &str) -> Result<(), ModelError> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(invalid(
            format!("{kind} name {name:?}"),
            "names are 1–64 letters, digits, `_`, `-` or `.`",
        ))
    }
}

fn limit(n: usize, what: &str) -> Result<(), ModelError> {
    if n >= MAX_ITEMS {
        Err(invalid("linkage", format!("more than {MAX_ITEMS} {what}")))
    } else {
        Ok(())
    }
}

impl Linkage {
    /// Number of bodies (ground included) meeting at each joint, minus one, summed:
    /// the number of revolute pairs.
    pub fn revolute_pairs(&self) -> usize {
        (0..self.joints.len())
            .map(|j| {
                let bodies = self.links.iter().filter(|l| l.joints.contains(&j)).count()
                    + usize::from(self.ground_joints.contains(&j));
                bodies.saturating_sub(1)
            })
            .sum()
    }

    /// Grübler's count 3(n−1) − 2j with n bodies (ground included) and j revolute pairs.
    pub fn grubler_dof(&self) -> i64 {
        let n = self.links.len() as i64 + 1;
        3 * (n - 1) - 2 * self.revolute_pairs() as i64
    }

    /// Looks up a parameter by name.
    pub fn param_id(&self, name: &str) -> Option<ParamId> {
        self.params.iter().position(|p| p.name == name)
    }

    /// Looks up a joint by name.
    pub fn joint_id(&self, name: &str) -> Option<JointId> {
        self.joints.iter().position(|j| j == name)
    }

    /// Looks up a link by name.
    pub fn link_id(&self, name: &str) -> Option<LinkId> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Indices into [`Linkage::steps`] of the groups that can fail to close (dyads and
    /// every higher Assur group), in solve order.
    pub fn dyad_steps(&self) -> impl Iterator<Item = (usize, &Step)> {
        self.steps.iter().enumerate().filter(|(_, s)| s.closes())
    }

    /// A group's display name, e.g. `I–J–K` for a dyad.
    pub fn dyad_name(&self, step: usize) -> String {
        match self.steps.get(step) {
            Some(s) => s.name(self),
            None => format!("step {step}"),
        }
    }

    /// The crank step.
    pub fn crank_step(&self) -> &super::groups::Crank {
        for s in &self.steps {
            if let Step::Crank(c) = s {
                return c;
            }
        }
        // Invariant: `LinkageBuilder::build` rejects a linkage without a crank.
        unreachable!("a built Linkage always has a crank")
    }

    /// The crank step's fields: (link, pivot, tip, length, start angle).
    pub fn crank(&self) -> (LinkId, JointId, JointId, ParamId, ParamId) {
        let c = self.crank_step();
        (c.link, c.pivot, c.tip, c.length, c.start_angle)
    }

    /// The configuration as one letter per group with a side: `L` (left) or `R`
    /// (right) of the line from a dyad's first to its second known joint.
    pub fn branch_code(&self) -> String {
        self.steps.iter().filter_map(Step::branch_char).collect()
    }

    /// The configuration in the thesis's notation (Fig. 3.4): one digit per group with
    /// more than one assembly mode, in solve order. For a dyad, digit 1 means the
    /// positive square root of eq. 3.2 for the loop's solved link, which works out to:
    /// the dyad's middle joint lies to the **left** of the line from the other link's
    /// known joint to the solved link's known joint (type D112: C left of B→H, E left
    /// of G→D, J right of I→K).
    pub fn configuration_code(&self) -> String {
        self.steps
            .iter()
            .filter(|s| s.modes() > 1)
            .filter_map(|s| char::from_digit(s.mode() as u32 + 1, 36))
            .collect()
    }

    /// Every configuration code: each combination of the groups' assembly modes, in
    /// order (`11`, `12`, `21`, `22` for two dyads).
    pub fn configurations(&self) -> Vec<String> {
        let modes: Vec<usize> = self.steps.iter().filter(|s| s.modes() > 1).map(|s| s.modes()).collect();
        let total: usize = modes.iter().product();
        (0..total)
            .map(|k| {
                let mut rest = k;
                let mut code = Vec::with_capacity(modes.len());
                for m in modes.iter().rev() {
                    code.push(char::from_digit((rest % m) as u32 + 1, 36).unwrap_or('?'));
                    rest /= m;
                }
                code.iter().rev().collect()
            })
            .collect()
    }

    /// The same linkage with each group's assembly mode set from configuration digits
    /// (one per group with several modes, in solve order, as
    /// [`Linkage::configuration_code`] prints them).
    pub fn with_configuration(&self, code: &str) -> Result<Linkage, ModelError> {
        let mut out = self.clone();
        let digits: Vec<char> = code.chars().collect();
        let groups: Vec<&mut Step> = out.steps.iter_mut().filter(|s| s.modes() > 1).collect();
        let fits = |(c, s): (&char, &&mut Step)| c.to_digit(36).is_some_and(|d| d >= 1 && (d as usize) <= s.modes());
        if digits.len() != groups.len() || !digits.iter().zip(&groups).all(fits) {
            let modes: Vec<String> = groups.iter().map(|s| format!("1–{}", s.modes())).collect();
            return Err(invalid(
                format!("configuration `{code}`"),
                format!("needs {} digits, each in {}", groups.len(), modes.join(", ")),
            ));
        }
        for (s, c) in groups.into_iter().zip(digits) {
            s.set_mode(c.to_digit(36).map_or(0, |d| d as usize - 1));
        }
        Ok(out)
    }

    /// Checks a parameter vector: right length, finite, lengths positive.
    pub fn check_values(&self, values: &[f64]) -> Result<(), ParamError> {
        if values.len() != self.params.len() {
            return Err(ParamError::Count {
                expected: self.params.len(),
                got: values.len(),
            });
        }
        for (p, &v) in self.params.iter().zip(values) {
            if !v.is_finite() {
                return Err(ParamError::NotFinite { name: p.name.clone() });
            }
            if p.unit == Unit::Millimetre && v <= 0.0 {
                return Err(ParamError::NonPositiveLength {
                    name: p.name.clone(),
                    value: v,
                });
            }
        }
        Ok(())
    }
}

/// A parameter vector that does not fit its linkage.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// Wrong number of values.
    #[error("expected {expected} parameter values, got {got}")]
    Count {
        /// Parameters the linkage declares.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// NaN or infinite.
    #[error("parameter `{name}` is not a finite number")]
    NotFinite {
        /// Parameter name.
        name: String,
    },
    /// A length that is zero or negative.
    #[error("length `{name}` must be positive, got {} mm", crate::text::num(*value))]
    NonPositiveLength {
        /// Parameter name.
        name: String,
        /// The value (mm).
        value: f64,
    },
}

impl fmt::Display for Branch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Linkage {
    /// Checks that `other` is the same linkage up to the names of joints, links and
    /// parameters: the same solve steps in the same order, the same branches, units,
    /// fixed parameters and outputs. Returns the first difference.
    pub fn same_structure(&self, other: &Linkage) -> Result<(), String> {
        if self.steps.len() != other.steps.len() {
            return Err(format!("{} steps vs {}", self.steps.len(), other.steps.len()));
        }
        if self.params.len() != other.params.len() || self.links.len() != other.links.len() {
            return Err("different numbers of parameters or links".into());
        }
        let mut m = super::groups::Matching::new(self, other);
        for (i, (sa, sb)) in self.steps.iter().zip(&other.steps).enumerate() {
            let ok = sa.same_structure(sb, &mut m);
            if !ok {
                return Err(format!(
                    "step {i} differs: {} vs {}",
                    self.step_label(i),
                    other.step_label(i)
                ));
            }
        }
        for (la, lb) in self
            .links
            .iter()
            .enumerate()
            .map(|(i, x)| (x, &other.links[m.link_of(i).unwrap_or(i)]))
        {
            let mut mapped: Vec<usize> = la.joints.iter().filter_map(|&x| m.joint_of(x)).collect();
            let mut theirs = lb.joints.clone();
            mapped.sort_unstable();
            theirs.sort_unstable();
            if mapped != theirs {
                return Err(format!("link {} vs {} carry different joints", la.name, lb.name));
            }
        }
        if self.outputs.len() != other.outputs.len() {
            return Err("different numbers of outputs".into());
        }
        let dir = |d: Direction, m: &super::groups::Matching<'_>| match d {
            Direction::GroundX => Some(Direction::GroundX),
            Direction::Joints(a, b) => Some(Direction::Joints(m.joint_of(a)?, m.joint_of(b)?)),
        };
        for (oa, ob) in self.outputs.iter().zip(&other.outputs) {
            // Output-only parameters (offsets) pair up here.
            let terms_match = oa.offset_params.len() == ob.offset_params.len()
                && oa
                    .offset_params
                    .iter()
                    .zip(&ob.offset_params)
                    .all(|(&(qa, ca), &(qb, cb))| ca == cb && m.param(qa, qb));
            let same = oa.name == ob.name
                && dir(oa.direction, &m) == Some(ob.direction)
                && dir(oa.relative_to, &m) == Some(ob.relative_to)
                && oa.offset_rad == ob.offset_rad
                && terms_match;
            if !same {
                return Err(format!("output {} differs", oa.name));
            }
        }
        Ok(())
    }

    fn step_label(&self, i: usize) -> String {
        let s = &self.steps[i];
        format!("{} placing {}", s.kind(), self.joints[s.placed()[0]])
    }
}

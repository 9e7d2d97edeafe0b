//! Linkage model: a topology compiled once into an ordered list of solve steps over
//! one flat, named parameter vector.
//!
//! A [`Linkage`] is data, not code. Every type — the thesis's type D and every type the
//! type synthesis generates — is a list of [`Step`]s: ground pivots, one crank, points
//! fixed on already-placed links, and RRR dyads with an explicit [`Branch`]. The solver
//! in [`crate::kinematics`] walks the steps in order; there are no per-type loop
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

/// How a ground pivot is placed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GroundAt {
    /// Fixed coordinates (mm).
    Fixed {
        /// x (mm).
        x_mm: f64,
        /// y (mm).
        y_mm: f64,
    },
    /// At `length` (mm parameter) and `angle` (rad parameter, from +x) from another
    /// ground joint — the thesis's H = l4·e^{iα1}.
    Polar {
        /// The ground joint measured from.
        from: JointId,
        /// Distance parameter.
        length: ParamId,
        /// Direction parameter.
        angle: ParamId,
    },
}

/// An angle made of an optional parameter plus a constant (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleRef {
    /// Parameter added to the offset, if any.
    pub param: Option<ParamId>,
    /// Constant part (rad).
    pub offset_rad: f64,
}

/// One solve step; each places exactly one joint (and for cranks and dyads, fixes the
/// angle of one or two links).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// A pivot on the ground (frame) link.
    Ground {
        /// The joint placed.
        joint: JointId,
        /// Where.
        at: GroundAt,
    },
    /// The input crank: `tip = pivot + length·e^{iφ1}`, φ1 = start − 2π·phase (the crank
    /// turns clockwise, one turn per gait cycle).
    Crank {
        /// The crank link; its angle is φ1.
        link: LinkId,
        /// Ground pivot.
        pivot: JointId,
        /// The joint placed.
        tip: JointId,
        /// Crank length parameter (mm).
        length: ParamId,
        /// Crank angle at phase 0 (rad), the thesis's β.
        start_angle: ParamId,
    },
    /// A point fixed on an already placed link: `joint = origin + length·R(angle)·û`,
    /// û the unit vector from `reference.0` to `reference.1` (both on `link`).
    Point {
        /// The joint placed.
        joint: JointId,
        /// The rigid link it belongs to.
        link: LinkId,
        /// Joint the offset is measured from.
        origin: JointId,
        /// Direction on the link the angle is measured from.
        reference: (JointId, JointId),
        /// Distance parameter (mm).
        length: ParamId,
        /// Angle from the reference direction (rad, counter-clockwise).
        angle: AngleRef,
    },
    /// An RRR dyad: two links `first–joint` and `second–joint` meeting at the new joint.
    Dyad {
        /// Known joint at the far end of `first_link`.
        first: JointId,
        /// The joint placed (the dyad's middle joint).
        joint: JointId,
        /// Known joint at the far end of `second_link`.
        second: JointId,
        /// Link carrying `first` and `joint`; its angle is that of `first → joint`.
        first_link: LinkId,
        /// Length `first–joint` (mm).
        first_length: ParamId,
        /// Link carrying `second` and `joint`; its angle is that of `second → joint`.
        second_link: LinkId,
        /// Length `second–joint` (mm).
        second_length: ParamId,
        /// Assembly branch.
        branch: Branch,
        /// The link whose angle the thesis's eq. 3.2 solves for in this loop (its loop's
        /// output link); it fixes how `branch` reads as a configuration digit.
        solved: DyadSide,
    },
}

/// One of a dyad's two links.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DyadSide {
    /// The link from the first known joint to the middle joint.
    First,
    /// The link from the second known joint to the middle joint.
    Second,
}

impl Step {
    /// The joint this step places.
    pub fn placed_joint(&self) -> JointId {
        match *self {
            Step::Ground { joint, .. } | Step::Point { joint, .. } | Step::Dyad { joint, .. } => joint,
            Step::Crank { tip, .. } => tip,
        }
    }
}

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

fn invalid(context: impl Into<String>, message: impl Into<String>) -> ModelError {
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

    fn param_of(&self, ctx: &str, name: &str, unit: Unit) -> Result<ParamId, ModelError> {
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

    fn placed_joint(&self, ctx: &str, name: &str) -> Result<JointId, ModelError> {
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

    fn new_joint(&mut self, ctx: &str, name: &str) -> Result<JointId, ModelError> {
        let id = self.joint_id_or_declare(name)?;
        if self.placed[id] {
            return Err(invalid(
                ctx,
                format!("joint `{name}` is already placed by an earlier step"),
            ));
        }
        Ok(id)
    }

    fn link_of(&self, ctx: &str, name: &str) -> Result<LinkId, ModelError> {
        self.link_ids.get(name).copied().ok_or_else(|| ModelError::Unknown {
            context: ctx.into(),
            kind: "link",
            name: name.into(),
        })
    }

    fn require_on_link(&self, ctx: &str, link: LinkId, joint: JointId) -> Result<(), ModelError> {
        if self.links[link].1.contains(&joint) {
            Ok(())
        } else {
            Err(invalid(
                ctx,
                format!("joint `{}` is not on link `{}`", self.joints[joint], self.links[link].0),
            ))
        }
    }

    fn set_frame(&mut self, ctx: &str, link: LinkId, frame: (JointId, JointId)) -> Result<(), ModelError> {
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

    fn push_step(&mut self, step: Step) -> Result<(), ModelError> {
        limit(self.steps.len(), "steps")?;
        self.placed[step.placed_joint()] = true;
        self.steps.push(step);
        Ok(())
    }

    /// Places a ground pivot at fixed coordinates (mm).
    pub fn ground_fixed(&mut self, joint: &str, x_mm: f64, y_mm: f64) -> Result<(), ModelError> {
        let ctx = format!("ground pivot `{joint}`");
        if !(x_mm.is_finite() && y_mm.is_finite()) {
            return Err(invalid(ctx, "coordinates must be finite"));
        }
        let j = self.new_joint(&ctx, joint)?;
        self.ground_joints.push(j);
        self.push_step(Step::Ground {
            joint: j,
            at: GroundAt::Fixed { x_mm, y_mm },
        })
    }

    /// Places a ground pivot at `length`·e^{i·angle} from another ground pivot.
    pub fn ground_polar(&mut self, joint: &str, from: &str, length: &str, angle: &str) -> Result<(), ModelError> {
        let ctx = format!("ground pivot `{joint}`");
        let f = self.placed_joint(&ctx, from)?;
        if !self.ground_joints.contains(&f) {
            return Err(invalid(&ctx, format!("`{from}` is not a ground pivot")));
        }
        let length = self.param_of(&ctx, length, Unit::Millimetre)?;
        let angle = self.param_of(&ctx, angle, Unit::Radian)?;
        let j = self.new_joint(&ctx, joint)?;
        self.ground_joints.push(j);
        self.push_step(Step::Ground {
            joint: j,
            at: GroundAt::Polar { from: f, length, angle },
        })
    }

    /// Adds the input crank.
    pub fn crank(
        &mut self,
        link: &str,
        pivot: &str,
        tip: &str,
        length: &str,
        start_angle: &str,
    ) -> Result<(), ModelError> {
        let ctx = format!("crank `{link}`");
        if self.steps.iter().any(|s| matches!(s, Step::Crank { .. })) {
            return Err(invalid(ctx, "a linkage has exactly one crank"));
        }
        let l = self.link_of(&ctx, link)?;
        let p = self.placed_joint(&ctx, pivot)?;
        if !self.ground_joints.contains(&p) {
            return Err(invalid(&ctx, format!("pivot `{pivot}` is not a ground pivot")));
        }
        let length = self.param_of(&ctx, length, Unit::Millimetre)?;
        let start_angle = self.param_of(&ctx, start_angle, Unit::Radian)?;
        let t = self.new_joint(&ctx, tip)?;
        self.require_on_link(&ctx, l, p)?;
        self.require_on_link(&ctx, l, t)?;
        self.set_frame(&ctx, l, (p, t))?;
        self.push_step(Step::Crank {
            link: l,
            pivot: p,
            tip: t,
            length,
            start_angle,
        })
    }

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
        if self.links[l].2.is_none() {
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
        self.push_step(Step::Point {
            joint: j,
            link: l,
            origin: o,
            reference: (r0, r1),
            length,
            angle: AngleRef {
                param,
                offset_rad: angle_offset_rad,
            },
        })
    }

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
        self.require_on_link(&ctx, fl, f)?;
        self.require_on_link(&ctx, fl, j)?;
        self.require_on_link(&ctx, sl, s)?;
        self.require_on_link(&ctx, sl, j)?;
        self.set_frame(&ctx, fl, (f, j))?;
        self.set_frame(&ctx, sl, (s, j))?;
        self.push_step(Step::Dyad {
            first: f,
            joint: j,
            second: s,
            first_link: fl,
            first_length: a,
            second_link: sl,
            second_length: b,
            branch,
            solved: DyadSide::Second,
        })
    }

    /// Marks which link of the dyad placing `joint` is its loop's solved (output) link,
    /// for configuration digits (see [`Linkage::configuration_code`]). The default is
    /// [`DyadSide::Second`].
    pub fn dyad_solved_link(&mut self, joint: &str, side: DyadSide) -> Result<(), ModelError> {
        let ctx = format!("dyad placing `{joint}`");
        let j = self.placed_joint(&ctx, joint)?;
        match self.steps.iter_mut().find(|s| s.placed_joint() == j) {
            Some(Step::Dyad { solved, .. }) => {
                *solved = side;
                Ok(())
            }
            _ => Err(invalid(ctx, "no dyad places this joint")),
        }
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
        if !self.steps.iter().any(|s| matches!(s, Step::Crank { .. })) {
            return Err(invalid("linkage", "has no crank"));
        }
        if self.outputs.is_empty() {
            return Err(invalid("linkage", "has no outputs"));
        }
        // Points placed on a link must belong to it, and every joint of a link must be
        // placed by a step that knows the link; otherwise the link is not rigid.
        for (li, l) in links.iter().enumerate() {
            for &j in &l.joints {
                let placed_on_link = self.steps.iter().any(|s| match *s {
                    // A ground pivot on a moving link is fixed on it by that link's crank or dyad step.
                    Step::Ground { .. } => false,
                    Step::Crank { link, pivot, tip, .. } => link == li && (j == pivot || j == tip),
                    Step::Point { joint, link, .. } => link == li && joint == j,
                    Step::Dyad {
                        first,
                        joint,
                        second,
                        first_link,
                        second_link,
                        ..
                    } => {
                        (first_link == li && (j == first || j == joint))
                            || (second_link == li && (j == second || j == joint))
                    }
                });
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

    /// The parameter that is the user's thigh length (hip to knee, mm): the fixed
    /// length whose meaning names the thigh, as type synthesis and the thesis design
    /// write it ("thigh HK, measured on the user"). The one rule that project files,
    /// gait files' subject data, synthesis and the command line read.
    pub fn thigh_param(&self) -> Option<ParamId> {
        self.params
            .iter()
            .position(|p| p.fixed && p.unit == Unit::Millimetre && p.meaning.starts_with("thigh"))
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

    /// Indices into [`Linkage::steps`] of the dyads, in solve order.
    pub fn dyad_steps(&self) -> impl Iterator<Item = (usize, &Step)> {
        self.steps
            .iter()
            .enumerate()
            .filter(|(_, s)| matches!(s, Step::Dyad { .. }))
    }

    /// A dyad's display name `first–joint–second`, e.g. `I–J–K`.
    pub fn dyad_name(&self, step: usize) -> String {
        match self.steps.get(step) {
            Some(Step::Dyad {
                first, joint, second, ..
            }) => format!(
                "{}–{}–{}",
                self.joints[*first], self.joints[*joint], self.joints[*second]
            ),
            _ => format!("step {step}"),
        }
    }

    /// The crank step's fields: (link, pivot, tip, length, start angle).
    pub fn crank(&self) -> (LinkId, JointId, JointId, ParamId, ParamId) {
        for s in &self.steps {
            if let Step::Crank {
                link,
                pivot,
                tip,
                length,
                start_angle,
            } = *s
            {
                return (link, pivot, tip, length, start_angle);
            }
        }
        // Invariant: `LinkageBuilder::build` rejects a linkage without a crank.
        unreachable!("a built Linkage always has a crank")
    }

    /// The configuration as one letter per dyad: `L` (left) or `R` (right) of the line
    /// from its first to its second known joint.
    pub fn branch_code(&self) -> String {
        self.steps
            .iter()
            .filter_map(|s| match s {
                Step::Dyad { branch, .. } => Some(match branch {
                    Branch::Left => 'L',
                    Branch::Right => 'R',
                }),
                _ => None,
            })
            .collect()
    }

    /// The configuration in the thesis's notation (Fig. 3.4): one digit per loop, in
    /// solve order. Digit 1 means the positive square root of eq. 3.2 for the loop's
    /// solved link, which works out to: the dyad's middle joint lies to the **left** of
    /// the line from the other link's known joint to the solved link's known joint
    /// (type D112: C left of B→H, E left of G→D, J right of I→K).
    pub fn configuration_code(&self) -> String {
        self.steps
            .iter()
            .filter_map(|s| match *s {
                Step::Dyad { branch, solved, .. } => Some(if digit_for(branch, solved) == 1 { '1' } else { '2' }),
                _ => None,
            })
            .collect()
    }

    /// The same linkage with each dyad's branch set from configuration digits (`1`/`2`,
    /// one per dyad in solve order, as [`Linkage::configuration_code`] prints them).
    pub fn with_configuration(&self, code: &str) -> Result<Linkage, ModelError> {
        let dyads = self.dyad_steps().count();
        let digits: Vec<char> = code.chars().collect();
        if digits.len() != dyads || digits.iter().any(|c| !matches!(c, '1' | '2')) {
            return Err(invalid(
                format!("configuration `{code}`"),
                format!("needs {dyads} digits, each 1 or 2"),
            ));
        }
        let mut out = self.clone();
        let mut k = 0;
        for s in &mut out.steps {
            if let Step::Dyad { branch, solved, .. } = s {
                let want = if digits[k] == '1' { 1 } else { 2 };
                if digit_for(*branch, *solved) != want {
                    *branch = branch.flipped();
                }
                k += 1;
            }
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

/// Configuration digit (1 or 2) of a dyad with `branch` whose solved link is `solved`.
fn digit_for(branch: Branch, solved: DyadSide) -> u8 {
    match (solved, branch) {
        (DyadSide::Second, Branch::Left) | (DyadSide::First, Branch::Right) => 1,
        _ => 2,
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

/// A one-to-one correspondence being built between the names of two linkages.
struct Correspondence {
    forward: HashMap<usize, usize>,
    backward: HashMap<usize, usize>,
}

impl Correspondence {
    fn new() -> Self {
        Self {
            forward: HashMap::new(),
            backward: HashMap::new(),
        }
    }

    fn pair(&mut self, a: usize, b: usize) -> bool {
        match (self.forward.get(&a), self.backward.get(&b)) {
            (None, None) => {
                self.forward.insert(a, b);
                self.backward.insert(b, a);
                true
            }
            (Some(&x), Some(&y)) => x == b && y == a,
            _ => false,
        }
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
        let (mut j, mut l, mut p) = (Correspondence::new(), Correspondence::new(), Correspondence::new());
        let param = |p: &mut Correspondence, a: ParamId, b: ParamId| {
            let (x, y) = (&self.params[a], &other.params[b]);
            p.pair(a, b) && x.unit == y.unit && x.fixed == y.fixed
        };
        for (i, (sa, sb)) in self.steps.iter().zip(&other.steps).enumerate() {
            let ok = match (*sa, *sb) {
                (Step::Ground { joint: ja, at: aa }, Step::Ground { joint: jb, at: ab }) => {
                    j.pair(ja, jb)
                        && match (aa, ab) {
                            (GroundAt::Fixed { x_mm: x1, y_mm: y1 }, GroundAt::Fixed { x_mm: x2, y_mm: y2 }) => {
                                x1 == x2 && y1 == y2
                            }
                            (
                                GroundAt::Polar {
                                    from: f1,
                                    length: l1,
                                    angle: a1,
                                },
                                GroundAt::Polar {
                                    from: f2,
                                    length: l2,
                                    angle: a2,
                                },
                            ) => j.pair(f1, f2) && param(&mut p, l1, l2) && param(&mut p, a1, a2),
                            _ => false,
                        }
                }
                (
                    Step::Crank {
                        link: l1,
                        pivot: p1,
                        tip: t1,
                        length: n1,
                        start_angle: s1,
                    },
                    Step::Crank {
                        link: l2,
                        pivot: p2,
                        tip: t2,
                        length: n2,
                        start_angle: s2,
                    },
                ) => {
                    l.pair(l1, l2) && j.pair(p1, p2) && j.pair(t1, t2) && param(&mut p, n1, n2) && param(&mut p, s1, s2)
                }
                (
                    Step::Point {
                        joint: j1,
                        link: l1,
                        origin: o1,
                        reference: r1,
                        length: n1,
                        angle: a1,
                    },
                    Step::Point {
                        joint: j2,
                        link: l2,
                        origin: o2,
                        reference: r2,
                        length: n2,
                        angle: a2,
                    },
                ) => {
                    j.pair(j1, j2)
                        && l.pair(l1, l2)
                        && j.pair(o1, o2)
                        && j.pair(r1.0, r2.0)
                        && j.pair(r1.1, r2.1)
                        && param(&mut p, n1, n2)
                        && a1.offset_rad == a2.offset_rad
                        && match (a1.param, a2.param) {
                            (Some(x), Some(y)) => param(&mut p, x, y),
                            (None, None) => true,
                            _ => false,
                        }
                }
                (
                    Step::Dyad {
                        first: f1,
                        joint: j1,
                        second: s1,
                        first_link: fl1,
                        first_length: fa1,
                        second_link: sl1,
                        second_length: sb1,
                        branch: b1,
                        solved: v1,
                    },
                    Step::Dyad {
                        first: f2,
                        joint: j2,
                        second: s2,
                        first_link: fl2,
                        first_length: fa2,
                        second_link: sl2,
                        second_length: sb2,
                        branch: b2,
                        solved: v2,
                    },
                ) => {
                    j.pair(f1, f2)
                        && j.pair(j1, j2)
                        && j.pair(s1, s2)
                        && l.pair(fl1, fl2)
                        && l.pair(sl1, sl2)
                        && param(&mut p, fa1, fa2)
                        && param(&mut p, sb1, sb2)
                        && b1 == b2
                        && v1 == v2
                }
                _ => false,
            };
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
            .map(|(i, x)| (x, &other.links[l.forward.get(&i).copied().unwrap_or(i)]))
        {
            let mut mapped: Vec<usize> = la.joints.iter().filter_map(|x| j.forward.get(x).copied()).collect();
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
        let dir = |d: Direction, j: &Correspondence| match d {
            Direction::GroundX => Some(Direction::GroundX),
            Direction::Joints(a, b) => Some(Direction::Joints(*j.forward.get(&a)?, *j.forward.get(&b)?)),
        };
        for (oa, ob) in self.outputs.iter().zip(&other.outputs) {
            // Output-only parameters (offsets) pair up here.
            let terms_match = oa.offset_params.len() == ob.offset_params.len()
                && oa
                    .offset_params
                    .iter()
                    .zip(&ob.offset_params)
                    .all(|(&(qa, ca), &(qb, cb))| ca == cb && param(&mut p, qa, qb));
            let same = oa.name == ob.name
                && dir(oa.direction, &j) == Some(ob.direction)
                && dir(oa.relative_to, &j) == Some(ob.relative_to)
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
        let kind = match s {
            Step::Ground { .. } => "ground",
            Step::Crank { .. } => "crank",
            Step::Point { .. } => "point",
            Step::Dyad { .. } => "dyad",
        };
        format!("{kind} placing {}", self.joints[s.placed_joint()])
    }
}

//! Assur groups and the other solve steps: the units a linkage is solved by, one file
//! per kind.
//!
//! A kind is a type implementing [`Group`]: its placement (scalar and batch, strict and
//! relaxed), velocities and accelerations, singularity margin, pose fitting and random
//! poses, its design-file entry, its builder method and its structural comparison all
//! live in its own file. The `groups!` list at the end of this file registers it; the
//! list generates [`Step`] (one variant per kind), the prepared form the solver runs
//! ([`Solver`]) and the design-file entry ([`StepEntry`]). A new kind is one new file
//! and one line in that list.

pub mod assur;
mod cut;

use super::kinematics::{Motion, PoseError};
use super::model::{JointId, LinkId, Linkage, LinkageBuilder, ModelError, ParamId, Unit};
use crate::geom::{Vec2, wrap_pi};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::f64::consts::TAU;
use std::fmt::Debug;

/// Why a group could not be placed at one crank position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupFailure {
    /// The distance the group had to span (mm): for a dyad, between its known joints.
    pub span_mm: f64,
    /// Signed singularity margin (mm): negative when the group cannot close.
    pub margin_mm: f64,
    /// True when positions closed but the group is exactly singular, so velocities
    /// are unbounded.
    pub singular: bool,
}

/// The crank's state at one instant: direction (unit vector), speed (rad/s) and
/// acceleration (rad/s²).
#[derive(Clone, Copy, Debug)]
pub struct CrankState {
    /// (cos φ1, sin φ1).
    pub dir: Vec2,
    /// dφ1/dt (rad/s).
    pub omega: f64,
    /// d²φ1/dt² (rad/s²).
    pub alpha: f64,
}

/// One solve step's view of the linkage: a kind of Assur group (or a rigid step: ground
/// pivot, crank, point on a link). Implemented once per kind, in its own file.
pub trait Group: Copy + Debug + PartialEq {
    /// Numbers derived from a parameter vector once, so placement does no lookups.
    type Const: Copy + Debug;
    /// The step's entry in a design file (the variant's content under its kind name).
    type Entry: Serialize + DeserializeOwned + Clone + Debug + PartialEq;
    /// Name of the kind in messages (`"dyad"`).
    const KIND: &'static str;
    /// How the leg atlas recognises and compiles this kind, for the Assur groups it
    /// decomposes legs into; `None` for other steps.
    const ASSUR: Option<assur::AssurKind> = None;

    /// The joints this step places, in order (one for every current kind).
    fn placed(&self) -> &[JointId];
    /// The joints it reads, placed by earlier steps.
    fn needs(&self) -> Vec<JointId>;
    /// The moving links whose angle this step fixes.
    fn positions_links(&self) -> Vec<LinkId>;
    /// True when this step fixes `joint` on `link` (makes it part of the rigid link).
    fn fixes(&self, link: LinkId, joint: JointId) -> bool;
    /// Joint pairs whose distance a length parameter sets: (a, b, parameter).
    fn lengths(&self) -> Vec<(JointId, JointId, ParamId)>;
    /// True for groups that can fail to close (they report a singularity margin).
    fn closes(&self) -> bool {
        false
    }
    /// A display name, e.g. `I–J–K` for a dyad.
    fn name(&self, lk: &Linkage) -> String {
        format!("{} placing {}", Self::KIND, lk.joints[self.placed()[0]])
    }

    /// Constants for a parameter vector.
    fn constants(&self, cx: &mut Constants<'_>) -> Self::Const;
    /// Positions of the placed joints (mm) with the crank along `crank_dir`.
    fn place(&self, c: &Self::Const, crank_dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure>;
    /// Positions continued from `before`, the whole pose at a nearby crank position
    /// (the placed joints' previous positions are also in `pos`): groups that follow
    /// their assembly by continuity use its known joints to follow the step; others
    /// place as [`Group::place`] does.
    fn place_after(
        &self,
        c: &Self::Const,
        crank_dir: Vec2,
        pos: &mut [Vec2],
        _before: &[Vec2],
    ) -> Result<(), GroupFailure> {
        self.place(c, crank_dir, pos)
    }
    /// Positions at every sample of a batch; the failure names the first failing sample.
    fn place_batch(&self, c: &Self::Const, io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)>;
    /// Positions at every sample that never fail (a group that cannot close takes
    /// nearby positions that move continuously with the parameters); returns the
    /// smallest singularity margin (mm) over the samples for groups that close.
    fn place_batch_relaxed(&self, c: &Self::Const, io: &mut BatchIo<'_>) -> Option<f64>;
    /// Places the joint where it is on the ground or the crank (the part of a linkage
    /// that always assembles); other steps do nothing.
    fn place_rigid(&self, _c: &Self::Const, _crank_link: LinkId, _crank_dir: Vec2, _pos: &mut [Vec2]) {}
    /// Velocities and accelerations of the placed joints and of the links this step
    /// positions, from those of the joints it needs (positions already solved).
    fn rates(&self, c: &Self::Const, crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure>;
    /// Why a failed placement could not reach, for people: the clause that follows the
    /// group's name in a message ("it cannot close across 12.000 mm").
    fn reach(&self, _c: &Self::Const, span_mm: f64) -> String {
        format!("it cannot close across {span_mm:.3} mm")
    }
    /// Singularity margin (mm) at a solved pose; `None` for steps that always close.
    fn margin(&self, _c: &Self::Const, _pos: &[Vec2]) -> Option<f64> {
        None
    }
    /// Transmission index at a solved pose, in [0, 1]: the sine of the group's worst
    /// transmission angle. At each of its two-force members (a link that carries force
    /// only along the line between its two joints) the force acts along that line, and
    /// the member's pressure angle α is the angle between the line and the relative
    /// velocity of its two ends in the motion the group gains when that member alone is
    /// taken out (Balli & Chand, "Transmission angle in mechanisms", Mech. Mach. Theory
    /// 37, 2002); cos α is Sutherland & Roth's transmission index (ASME J. Eng. Ind. 95,
    /// 1973), the power the member's force delivers over the most it could. The group's
    /// index is the smallest cos α over its members: on a dyad |sin μ|, μ the angle
    /// between its links at the middle joint, so the transmission angle asin(index) is
    /// min(μ, 180° − μ); 0 where the group's closure is singular (a turning point).
    /// `None` for steps that close no loop, and on a pose that does not close.
    fn transmission(&self, _c: &Self::Const, _pos: &[Vec2]) -> Option<f64> {
        None
    }

    /// Sets the parameters (and the assembly mode) this step reads so that it puts its
    /// joints where the pose has them.
    fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError>;
    /// Draws random positions for the placed joints; false when this attempt should be
    /// abandoned.
    fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool;

    /// The design-file entry.
    fn to_entry(&self, lk: &Linkage) -> Self::Entry;
    /// Adds the step an entry describes to a linkage being built.
    fn add_entry(e: &Self::Entry, b: &mut LinkageBuilder) -> Result<(), ModelError>;
    /// True when `other` is the same step up to names, recording the names it pairs.
    fn same_structure(&self, other: &Self, m: &mut Matching<'_>) -> bool;

    /// Number of assembly modes (2 for a dyad; 1 for rigid steps).
    fn modes(&self) -> usize {
        1
    }
    /// The current assembly mode, in `0..modes()`, as the thesis's configuration digit
    /// minus one.
    fn mode(&self) -> usize {
        0
    }
    /// Chooses an assembly mode in `0..modes()`.
    fn set_mode(&mut self, _mode: usize) {}
    /// One letter for the geometric side of the assembly mode (`L`/`R` for a dyad).
    fn branch_char(&self) -> Option<char> {
        None
    }
}

/// The transmission index |sin μ| of two links meeting at `joints[1]` from `joints[0]`
/// and `joints[2]` with lengths `(a, b)` (mm): μ the angle between them at the middle
/// joint ([`Group::transmission`] on a dyad). `None` where the pose does not keep the
/// lengths (a relaxed pose of a dyad that cannot close).
pub fn two_link_transmission(pos: &[Vec2], joints: [JointId; 3], (a, b): (f64, f64)) -> Option<f64> {
    let (u, v) = (pos[joints[0]] - pos[joints[1]], pos[joints[2]] - pos[joints[1]]);
    let (nu, nv) = (u.norm(), v.norm());
    let keeps = |n: f64, l: f64| (n - l).abs() <= 1e-6 * (1.0 + l);
    (keeps(nu, a) && keeps(nv, b) && nu > 0.0 && nv > 0.0).then(|| (u.cross(v) / (nu * nv)).abs().min(1.0))
}

/// What a step reads and records while its constants are computed.
pub struct Constants<'a> {
    /// The parameter vector.
    pub values: &'a [f64],
    /// Ground pivot positions (mm) placed so far, by joint.
    pub ground: &'a mut [Vec2],
    /// Joint pairs whose distance a parameter fixes: (a, b, mm).
    pub known: &'a mut Vec<(JointId, JointId, f64)>,
    /// The crank angle at phase 0 (rad), set by the crank.
    pub start_angle: &'a mut f64,
}

impl Constants<'_> {
    /// The distance (mm) between `a` and `b` if an earlier step fixed it by a parameter.
    pub fn known_length(&self, a: JointId, b: JointId) -> Option<f64> {
        self.known
            .iter()
            .find(|&&(p, q, _)| (p, q) == (a, b) || (q, p) == (a, b))
            .map(|k| k.2)
    }
}

/// One step's share of a structure-of-arrays batch solve: the rows of the joints placed
/// before it, its own rows (one per placed joint, `n` samples each) and the crank's
/// direction per sample.
pub struct BatchIo<'a> {
    /// Samples.
    pub n: usize,
    rows: &'a [usize],
    done_x: &'a [f64],
    done_y: &'a [f64],
    /// x of the placed joints, joint after joint, `n` values each (mm).
    pub out_x: &'a mut [f64],
    /// y of the placed joints (mm).
    pub out_y: &'a mut [f64],
    /// Crank direction x per sample.
    pub dir_x: &'a [f64],
    /// Crank direction y per sample.
    pub dir_y: &'a [f64],
}

impl<'a> BatchIo<'a> {
    /// A step's view of a batch: `done` holds the rows before it, `out` its own.
    pub(crate) fn new(
        n: usize,
        rows: &'a [usize],
        (done_x, done_y): (&'a [f64], &'a [f64]),
        (out_x, out_y): (&'a mut [f64], &'a mut [f64]),
        (dir_x, dir_y): (&'a [f64], &'a [f64]),
    ) -> Self {
        Self {
            n,
            rows,
            done_x,
            done_y,
            out_x,
            out_y,
            dir_x,
            dir_y,
        }
    }

    /// The x and y rows (mm) of a joint placed by an earlier step.
    #[inline]
    pub fn known(&self, j: JointId) -> (&'a [f64], &'a [f64]) {
        let r = self.rows[j] * self.n..self.rows[j] * self.n + self.n;
        let (x, y) = (self.done_x, self.done_y);
        (&x[r.clone()], &y[r])
    }
}

/// A pose being turned into parameter values: what [`Group::fit_pose`] works with.
pub struct PoseFit<'a> {
    /// The linkage (before fitting).
    pub lk: &'a Linkage,
    /// Joint positions (mm), crank at phase 0.
    pub pose: &'a [Vec2],
    base: &'a [f64],
    /// The values found so far (the base values elsewhere).
    pub values: Vec<f64>,
    set: Vec<bool>,
}

impl<'a> PoseFit<'a> {
    /// Starts from `base` values.
    pub fn new(lk: &'a Linkage, pose: &'a [Vec2], base: &'a [f64]) -> Self {
        Self {
            lk,
            pose,
            base,
            values: base.to_vec(),
            set: vec![false; base.len()],
        }
    }

    /// Sets parameter `p` to `v` (angles wrapped into their bounds by whole turns where
    /// possible); refuses a change to a fixed parameter and two different values for
    /// one parameter.
    pub fn assign(&mut self, p: ParamId, v: f64) -> Result<(), PoseError> {
        let spec = &self.lk.params[p];
        let v = if spec.unit == Unit::Radian {
            into_bounds(v, spec.lower, spec.upper)
        } else {
            v
        };
        let tol = 1e-9 * (1.0 + v.abs());
        if spec.fixed && (v - self.base[p]).abs() > 1e-6 * (1.0 + v.abs()) {
            return Err(PoseError::Fixed {
                param: spec.name.clone(),
                fixed: self.base[p],
                wanted: v,
            });
        }
        if self.set[p] && (self.values[p] - v).abs() > tol {
            return Err(PoseError::Inconsistent {
                param: spec.name.clone(),
                a: self.values[p],
                b: v,
            });
        }
        if !spec.fixed {
            self.values[p] = v;
        }
        self.set[p] = true;
        Ok(())
    }

    /// Distance (mm) between two joints of the pose; refuses coincident joints.
    pub fn dist(&self, a: JointId, b: JointId) -> Result<f64, PoseError> {
        let d = (self.pose[b] - self.pose[a]).norm();
        if d > 0.0 {
            Ok(d)
        } else {
            Err(PoseError::Coincident {
                a: self.lk.joints[a].clone(),
                b: self.lk.joints[b].clone(),
            })
        }
    }
}

/// `v` (rad) moved by whole turns into [lower, upper] where that is possible.
fn into_bounds(v: f64, lower: f64, upper: f64) -> f64 {
    let mut a = wrap_pi(v);
    if a < lower {
        a += TAU * ((lower - a) / TAU).ceil();
    }
    if a > upper {
        a -= TAU * ((a - upper) / TAU).ceil();
    }
    if a < lower { wrap_pi(v) } else { a }
}

/// Ranges (mm) random poses are drawn from.
#[derive(Clone, Copy, Debug)]
pub struct PoseRanges {
    /// Crank length.
    pub crank: (f64, f64),
    /// Distance between ground pivots.
    pub ground: (f64, f64),
    /// Offset of a point on a link.
    pub point: (f64, f64),
    /// Any link length a group may take.
    pub length: (f64, f64),
}

/// A random pose being drawn, step by step: what [`Group::sample_pose`] works with.
pub struct PoseSampler<'a> {
    /// The linkage.
    pub lk: &'a Linkage,
    /// The random numbers.
    pub rng: &'a mut crate::rng::Rng,
    /// What to draw from.
    pub ranges: &'a PoseRanges,
    /// Joint positions drawn so far (mm).
    pub pose: Vec<Vec2>,
}

/// A one-to-one pairing of the joints, links and parameters of two linkages, built
/// while their steps are compared.
pub struct Matching<'a> {
    a: &'a Linkage,
    b: &'a Linkage,
    joints: Correspondence,
    links: Correspondence,
    params: Correspondence,
}

impl<'a> Matching<'a> {
    /// An empty pairing of `a`'s names with `b`'s.
    pub fn new(a: &'a Linkage, b: &'a Linkage) -> Self {
        Self {
            a,
            b,
            joints: Correspondence::default(),
            links: Correspondence::default(),
            params: Correspondence::default(),
        }
    }

    /// Pairs joint `x` of the first linkage with `y` of the second; false on a clash.
    pub fn joint(&mut self, x: JointId, y: JointId) -> bool {
        self.joints.pair(x, y)
    }

    /// Pairs two links.
    pub fn link(&mut self, x: LinkId, y: LinkId) -> bool {
        self.links.pair(x, y)
    }

    /// Pairs two parameters, which must also agree in unit and in being fixed.
    pub fn param(&mut self, x: ParamId, y: ParamId) -> bool {
        let (p, q) = (&self.a.params[x], &self.b.params[y]);
        self.params.pair(x, y) && p.unit == q.unit && p.fixed == q.fixed
    }

    /// The second linkage's joint paired with `x`, if any.
    pub fn joint_of(&self, x: JointId) -> Option<JointId> {
        self.joints.forward.get(&x).copied()
    }

    /// The second linkage's link paired with `x`, if any.
    pub fn link_of(&self, x: LinkId) -> Option<LinkId> {
        self.links.forward.get(&x).copied()
    }
}

#[derive(Default)]
struct Correspondence {
    forward: HashMap<usize, usize>,
    backward: HashMap<usize, usize>,
}

impl Correspondence {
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

/// Registers the kinds: `file::Kind` per line (attributes such as `#[cfg(test)]`
/// allowed). Generates the step enum, the prepared solver enum and the file entry.
macro_rules! groups {
    ($($(#[$attr:meta])* $file:ident :: $kind:ident),* $(,)?) => {
        $($(#[$attr])* pub mod $file;)*
        $($(#[$attr])* pub use $file::$kind;)*

        /// Each registered kind's atlas entry, in the list's order.
        static REGISTERED_ASSUR: &[Option<assur::AssurKind>] = &[$($(#[$attr])* <$kind as Group>::ASSUR,)*];

        /// One solve step: a kind of group and its joints, links and parameters.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum Step {
            $($(#[$attr])* #[doc = concat!("See [`", stringify!($kind), "`].")] $kind($kind),)*
        }

        /// A step with its constants for one parameter vector: what the solver runs.
        #[derive(Clone, Copy, Debug)]
        pub enum Solver {
            $($(#[$attr])* #[doc = concat!("See [`", stringify!($kind), "`].")] $kind($kind, <$kind as Group>::Const),)*
        }

        /// One solve step in a design file (externally tagged: `{"dyad": {...}}`).
        // Entries live only while a file is read or written: size is no concern.
        #[allow(clippy::large_enum_variant)]
        #[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
        #[serde(rename_all = "snake_case")]
        pub enum StepEntry {
            $($(#[$attr])* #[doc = concat!("See [`", stringify!($kind), "`].")] $kind(<$kind as Group>::Entry),)*
        }

        impl Step {
            /// The joints this step places.
            pub fn placed(&self) -> &[JointId] {
                match self { $($(#[$attr])* Step::$kind(g) => g.placed(),)* }
            }
            /// The joints it reads.
            pub fn needs(&self) -> Vec<JointId> {
                match self { $($(#[$attr])* Step::$kind(g) => g.needs(),)* }
            }
            /// The links whose angle it fixes.
            pub fn positions_links(&self) -> Vec<LinkId> {
                match self { $($(#[$attr])* Step::$kind(g) => g.positions_links(),)* }
            }
            /// True when it fixes `joint` on `link`.
            pub fn fixes(&self, link: LinkId, joint: JointId) -> bool {
                match self { $($(#[$attr])* Step::$kind(g) => g.fixes(link, joint),)* }
            }
            /// Joint pairs whose distance a length parameter sets.
            pub fn lengths(&self) -> Vec<(JointId, JointId, ParamId)> {
                match self { $($(#[$attr])* Step::$kind(g) => g.lengths(),)* }
            }
            /// True for groups that can fail to close.
            pub fn closes(&self) -> bool {
                match self { $($(#[$attr])* Step::$kind(g) => g.closes(),)* }
            }
            /// The kind's name.
            pub fn kind(&self) -> &'static str {
                match self { $($(#[$attr])* Step::$kind(_) => <$kind as Group>::KIND,)* }
            }
            /// A display name.
            pub fn name(&self, lk: &Linkage) -> String {
                match self { $($(#[$attr])* Step::$kind(g) => g.name(lk),)* }
            }
            /// Number of assembly modes.
            pub fn modes(&self) -> usize {
                match self { $($(#[$attr])* Step::$kind(g) => g.modes(),)* }
            }
            /// The assembly mode.
            pub fn mode(&self) -> usize {
                match self { $($(#[$attr])* Step::$kind(g) => g.mode(),)* }
            }
            /// Chooses an assembly mode.
            pub fn set_mode(&mut self, mode: usize) {
                match self { $($(#[$attr])* Step::$kind(g) => g.set_mode(mode),)* }
            }
            /// The side letter of the assembly mode, if it has one.
            pub fn branch_char(&self) -> Option<char> {
                match self { $($(#[$attr])* Step::$kind(g) => g.branch_char(),)* }
            }
            /// See [`Group::fit_pose`].
            pub fn fit_pose(&mut self, fit: &mut PoseFit<'_>) -> Result<(), PoseError> {
                match self { $($(#[$attr])* Step::$kind(g) => g.fit_pose(fit),)* }
            }
            /// See [`Group::sample_pose`].
            pub fn sample_pose(&self, s: &mut PoseSampler<'_>) -> bool {
                match self { $($(#[$attr])* Step::$kind(g) => g.sample_pose(s),)* }
            }
            /// The design-file entry.
            pub fn to_entry(&self, lk: &Linkage) -> StepEntry {
                match self { $($(#[$attr])* Step::$kind(g) => StepEntry::$kind(g.to_entry(lk)),)* }
            }
            /// Same step up to names (see [`Group::same_structure`]).
            pub fn same_structure(&self, other: &Step, m: &mut Matching<'_>) -> bool {
                match (self, other) {
                    $($(#[$attr])* (Step::$kind(a), Step::$kind(b)) => a.same_structure(b, m),)*
                    #[allow(unreachable_patterns)]
                    _ => false,
                }
            }
            /// With its constants for a parameter vector.
            pub fn solver(&self, cx: &mut Constants<'_>) -> Solver {
                match self { $($(#[$attr])* Step::$kind(g) => Solver::$kind(*g, g.constants(cx)),)* }
            }
        }

        impl StepEntry {
            /// Adds the step to a linkage being built.
            pub fn add_to(&self, b: &mut LinkageBuilder) -> Result<(), ModelError> {
                match self { $($(#[$attr])* StepEntry::$kind(e) => <$kind as Group>::add_entry(e, b),)* }
            }
        }

        impl Solver {
            /// See [`Group::place`].
            #[inline(always)]
            pub fn place(&self, crank_dir: Vec2, pos: &mut [Vec2]) -> Result<(), GroupFailure> {
                match self { $($(#[$attr])* Solver::$kind(g, c) => g.place(c, crank_dir, pos),)* }
            }
            /// See [`Group::place_after`].
            pub fn place_after(&self, crank_dir: Vec2, pos: &mut [Vec2], before: &[Vec2]) -> Result<(), GroupFailure> {
                match self { $($(#[$attr])* Solver::$kind(g, c) => g.place_after(c, crank_dir, pos, before),)* }
            }
            /// See [`Group::place_batch`].
            pub fn place_batch(&self, io: &mut BatchIo<'_>) -> Result<(), (usize, GroupFailure)> {
                match self { $($(#[$attr])* Solver::$kind(g, c) => g.place_batch(c, io),)* }
            }
            /// See [`Group::place_batch_relaxed`].
            pub fn place_batch_relaxed(&self, io: &mut BatchIo<'_>) -> Option<f64> {
                match self { $($(#[$attr])* Solver::$kind(g, c) => g.place_batch_relaxed(c, io),)* }
            }
            /// See [`Group::place_rigid`].
            pub fn place_rigid(&self, crank_link: LinkId, crank_dir: Vec2, pos: &mut [Vec2]) {
                match self { $($(#[$attr])* Solver::$kind(g, c) => g.place_rigid(c, crank_link, crank_dir, pos),)* }
            }
            /// See [`Group::rates`].
            pub fn rates(&self, crank: CrankState, m: &mut Motion) -> Result<(), GroupFailure> {
                match self { $($(#[$attr])* Solver::$kind(g, c) => g.rates(c, crank, m),)* }
            }
            /// See [`Group::reach`].
            pub fn reach(&self, span_mm: f64) -> String {
                match self { $($(#[$attr])* Solver::$kind(g, c) => g.reach(c, span_mm),)* }
            }
            /// See [`Group::margin`].
            pub fn margin(&self, pos: &[Vec2]) -> Option<f64> {
                match self { $($(#[$attr])* Solver::$kind(g, c) => g.margin(c, pos),)* }
            }
            /// See [`Group::transmission`].
            pub fn transmission(&self, pos: &[Vec2]) -> Option<f64> {
                match self { $($(#[$attr])* Solver::$kind(g, c) => g.transmission(c, pos),)* }
            }
            /// The step this solves.
            pub fn step(&self) -> Step {
                match self { $($(#[$attr])* Solver::$kind(g, _) => Step::$kind(*g),)* }
            }
        }
    };
}

groups! {
    ground::Ground,
    ground_polar::GroundPolar,
    crank::Crank,
    point::Point,
    dyad::Dyad,
    triad::Triad,
    four_loop::FourLoop,
    general::General,
    #[cfg(test)] law_of_cosines::CosineDyad,
}

pub use dyad::{DyadConst, DyadSide};

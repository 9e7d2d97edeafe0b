//! What the leg atlas needs of a kind of Assur group: how it is recognised in a
//! decomposition of a chain, and how it is added to an atlas leg being compiled.
//!
//! A kind opts in with [`Group::ASSUR`](super::Group::ASSUR); the `groups!` list then
//! registers it, and the atlas, its census, the screen and the app's filters read the
//! registered kinds from [`assur_kinds`]. Chains are graphs whose vertices are links
//! (indices below 16) and whose edges are joints; a set of links is a `u16` bit mask.

use crate::linkage::model::{LinkageBuilder, ModelError};

/// An Assur group of a decomposition before it has a kind: its size and joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape {
    /// Links in the group.
    pub links: usize,
    /// Joints between two links of the group.
    pub inner_joints: usize,
    /// Joints from a link of the group to a link placed before it.
    pub outer_joints: usize,
}

/// An atlas leg being compiled, as a group kind's builder sees it. Links are the
/// chain's vertices; joints are named by the links they join.
pub trait LegBuild {
    /// The links joined to `link`, as a mask.
    fn neighbours(&self, link: usize) -> u16;
    /// The links placed so far, the ground included, as a mask.
    fn placed_links(&self) -> u16;
    /// The ground link.
    fn ground(&self) -> usize;
    /// The name of the joint between links `a` and `b`.
    fn joint(&self, a: usize, b: usize) -> String;
    /// The name of link `link` in the linkage.
    fn link_name(&self, link: usize) -> String;
    /// Makes `joint` known as a point on the already positioned `link` (nothing to do
    /// on the ground, or for a joint already placed).
    fn on_link(&mut self, joint: &str, link: usize) -> Result<(), ModelError>;
    /// A new free length parameter for the distance from joint `from` to `to` (the
    /// user's thigh where that pair is hip and knee); returns its name.
    fn length(&mut self, from: &str, to: &str) -> Result<String, ModelError>;
    /// A new free angle parameter that means `what`; returns its name.
    fn angle(&mut self, what: &str) -> Result<String, ModelError>;
    /// The linkage builder, to add the group's step.
    fn builder(&mut self) -> &mut LinkageBuilder;
    /// Records that `link` is positioned, its angle fixed by the joints `from` and `to`
    /// (both now placed).
    fn positioned(&mut self, link: usize, from: &str, to: &str);
}

/// Adds a group of the links in a mask to a leg being compiled.
pub type BuildFn = fn(&mut dyn LegBuild, u16) -> Result<(), ModelError>;

/// A kind of Assur group that the leg atlas decomposes legs into and compiles.
#[derive(Clone, Copy, Debug)]
pub struct AssurKind {
    /// Its short name in sheets, censuses and rankings (`"four-loop"`).
    pub name: &'static str,
    /// Its name with an article in sentences (`"a four-loop group"`).
    pub called: &'static str,
    /// Links in a group of this kind (2 for the dyad, the atlas's plain case); 0 for a
    /// kind that solves groups of several sizes (named by their size: "6-link group").
    pub links: usize,
    /// True when this kind's decomposition shape is `shape`.
    pub recognise: fn(&Shape) -> bool,
    /// True when its joints follow in closed form at each crank angle; false for kinds
    /// that scan and continue along the cycle (they can lose an assembly, so a screen
    /// gives their legs several seeds).
    pub closed_form: bool,
    /// Adds a group of this kind to an atlas leg.
    pub build: BuildFn,
}

impl AssurKind {
    /// True when `name` (a group's name in a sheet or a ranking) is a group of this
    /// kind: its name, or for a kind of several sizes "N-link group".
    pub fn names(&self, name: &str) -> bool {
        name == self.name
            || (self.links == 0
                && name
                    .strip_suffix("-link group")
                    .is_some_and(|n| n.parse::<usize>().is_ok()))
    }

    /// Its name in the plural with no article (`"four-loop groups"`).
    pub fn plural(&self) -> String {
        let bare = self.called.strip_prefix("a ").unwrap_or(self.called);
        format!("{bare}s")
    }
}

/// Every registered kind the atlas decomposes legs into, in the `groups!` list's order
/// (simplest first: the atlas ranks groups of one size by this order).
pub fn assur_kinds() -> &'static [AssurKind] {
    static KINDS: std::sync::OnceLock<Vec<AssurKind>> = std::sync::OnceLock::new();
    KINDS.get_or_init(|| super::REGISTERED_ASSUR.iter().flatten().copied().collect())
}

/// The vertices in a mask, lowest first.
pub fn bits(mask: u16) -> impl Iterator<Item = usize> {
    (0..16).filter(move |&v| mask >> v & 1 == 1)
}

/// The error a builder returns on a group that is not the shape it recognised (a bug:
/// the atlas hands a builder only groups its kind recognised).
pub fn misshapen(kind: &str, message: &str) -> ModelError {
    ModelError::Invalid {
        context: format!("atlas {kind}"),
        message: message.into(),
    }
}

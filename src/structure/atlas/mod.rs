//! The leg atlas: every planar one-degree-of-freedom chain of revolute joints with 6, 8
//! or 10 links, every way to make it a hip-and-knee leg, and the Assur groups each leg
//! is solved by.
//!
//! A chain is a graph: links are vertices, joints are edges. It has one degree of
//! freedom by Grübler's count 3(n − 1) − 2j = 1, and it is **non-degenerate** when no
//! sub-chain of k ≥ 2 links is rigid or overconstrained, i.e. every vertex set S with
//! |S| ≥ 2 spans at most (3|S| − 4)/2 edges. A **leg assignment** picks the ground G,
//! the crank C and the thigh T (both pivoted on the ground, C ≠ T) and the shank S
//! (jointed to the thigh, not to the ground), up to the chain's symmetries.
//!
//! Chains are enumerated by adding one link at a time: every connected chain has a
//! link whose removal leaves it connected, and the sparsity condition is inherited by
//! every sub-chain, so growing all connected sparse graphs one vertex at a time, with
//! isomorphic copies merged by their canonical form ([`graph::Graph::canonical`]),
//! reaches every chain exactly once.

pub mod compile;
pub mod describe;
pub mod graph;

use crate::linkage::groups::assur::{AssurKind, Shape, assur_kinds};
use graph::{Canonical, Graph, bits, full};
use std::collections::HashSet;

/// Why an atlas cannot be made.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum AtlasError {
    /// The number of links is not one the atlas covers.
    #[error("an atlas has 4 to 12 links, an even number; got {0}")]
    Links(usize),
    /// A leg id past the end of its atlas.
    #[error("there is no atlas leg {id}: that atlas has legs 0 to {}", count.saturating_sub(1))]
    NoLeg {
        /// The id asked for.
        id: String,
        /// Legs in that atlas.
        count: usize,
    },
    /// A leg that does not compile to a linkage (its groups are not all solvable).
    #[error("atlas leg {id}: {message}")]
    Compile {
        /// The leg.
        id: String,
        /// Why.
        message: String,
    },
    /// No dimensions that assemble were found.
    #[error("atlas leg {id}: no dimensions that assemble in {poses} random poses (try another seed)")]
    NoDimensions {
        /// The leg.
        id: String,
        /// Random poses tried.
        poses: usize,
    },
    /// The search was cancelled.
    #[error("atlas leg {0}: cancelled")]
    Cancelled(String),
}

/// The joints of a one-DOF chain with `n` links: (3n − 4)/2.
pub fn joints_of(n: usize) -> usize {
    (3 * n).saturating_sub(4) / 2
}

fn check_links(n: usize) -> Result<(), AtlasError> {
    if n % 2 == 1 || !(4..=12).contains(&n) {
        Err(AtlasError::Links(n))
    } else {
        Ok(())
    }
}

/// Every one-DOF chain with `n` links up to isomorphism: connected, each link carrying
/// at least two joints, (3n − 4)/2 joints, and — unless `degenerate` — no rigid or
/// overconstrained sub-chain. Ordered by canonical form.
pub fn chains(n: usize, degenerate: bool) -> Result<Vec<Graph>, AtlasError> {
    check_links(n)?;
    let m = joints_of(n);
    // A link of a one-DOF chain of n links carries at most n/2 joints.
    let max_degree = n / 2;
    let mut level = vec![Graph::from_edges(2, &[(0, 1)])];
    for k in 2..n {
        let mut seen: HashSet<Canonical> = HashSet::new();
        let mut next = Vec::new();
        for g in &level {
            for s in 1..full(k) + 1 {
                let Some(h) = grow(g, s, k, (n, m, max_degree), degenerate) else {
                    continue;
                };
                if seen.insert(h.canonical()) {
                    next.push(h);
                }
            }
        }
        level = next;
    }
    let mut out: Vec<(Canonical, Graph)> = level
        .into_iter()
        .filter(|g| g.edges() == m && (0..n).all(|v| g.degree(v) >= 2))
        .map(|g| (g.canonical(), g))
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out.into_iter().map(|x| x.1).collect())
}

/// `g` (on `k` vertices) with vertex `k` joined to the vertices in `s`, if the result
/// can still grow into a chain of `n` links and `m` joints.
fn grow(g: &Graph, s: u16, k: usize, (n, m, max_degree): (usize, usize, usize), degenerate: bool) -> Option<Graph> {
    let d = s.count_ones() as usize;
    let e = g.edges() + d;
    // Each link still to come brings at most `max_degree` joints.
    if d > max_degree || e > m || e + max_degree * (n - k - 1) < m {
        return None;
    }
    if bits(s).any(|v| g.degree(v) + 1 > max_degree) {
        return None;
    }
    let mut h = Graph::empty(k + 1);
    for (a, b) in g.edge_list() {
        h.add_edge(a, b);
    }
    for v in bits(s) {
        h.add_edge(k, v);
    }
    // Degenerate chains may hold rigid sub-chains (zero degrees of freedom) but no
    // overconstrained ones.
    if !sparse_with(&h, k, if degenerate { 3 } else { 4 }) {
        return None;
    }
    Some(h)
}

/// True when every vertex set containing `v` (the others being checked already) with
/// at least two vertices spans at most (3|S| − `slack`)/2 edges.
fn sparse_with(g: &Graph, v: usize, slack: usize) -> bool {
    let others = full(g.n()) & !(1 << v);
    // Enumerate the subsets of `others` (with v added).
    let mut t = others;
    loop {
        let s = t | 1 << v;
        let size = s.count_ones() as usize;
        if size >= 2 && 2 * g.edges_within(s) + slack > 3 * size {
            return false;
        }
        if t == 0 {
            return true;
        }
        t = (t - 1) & others;
    }
}

/// One way to make a chain a leg: ground, crank, thigh and shank links.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Assignment {
    /// Index of the chain in [`chains`]'s list.
    pub chain: usize,
    /// The ground (frame) link.
    pub ground: usize,
    /// The crank, pivoted on the ground.
    pub crank: usize,
    /// The thigh, pivoted on the ground at the hip.
    pub thigh: usize,
    /// The shank, jointed to the thigh at the knee and not to the ground.
    pub shank: usize,
    /// The Assur groups in solve order, given ground and crank.
    pub groups: Vec<AssurGroup>,
}

/// The class of an Assur group: a kind registered in `linkage::groups` (see
/// [`assur_kinds`]), or a group no registered kind recognises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum GroupClass {
    /// The registered kind at this index of [`assur_kinds`], with its links.
    Solved {
        /// Index into [`assur_kinds`].
        kind: usize,
        /// Links in the group.
        links: usize,
    },
    /// A group of this many links that no registered kind solves.
    Larger(usize),
}

impl GroupClass {
    /// The class of a group of this shape: the first registered kind that recognises
    /// it, else [`GroupClass::Larger`].
    pub fn of(shape: &Shape) -> GroupClass {
        assur_kinds()
            .iter()
            .position(|k| (k.recognise)(shape))
            .map_or(GroupClass::Larger(shape.links), |kind| GroupClass::Solved {
                kind,
                links: shape.links,
            })
    }

    /// The registered kind, for a group exolink solves.
    pub fn kind(self) -> Option<&'static AssurKind> {
        match self {
            GroupClass::Solved { kind, .. } => assur_kinds().get(kind),
            GroupClass::Larger(_) => None,
        }
    }

    /// True when a registered kind solves it.
    pub fn solvable(self) -> bool {
        self.kind().is_some()
    }

    /// Links in the group.
    pub fn links(self) -> usize {
        match self {
            GroupClass::Solved { links, .. } | GroupClass::Larger(links) => links,
        }
    }

    /// True for the dyad, the one Assur group of two links: the atlas's plain case
    /// ("dyads only").
    pub fn is_dyad(self) -> bool {
        self.links() == 2
    }

    /// True when its joints follow in closed form at each crank angle (see
    /// [`AssurKind::closed_form`]).
    pub fn closed_form(self) -> bool {
        self.kind().is_some_and(|k| k.closed_form)
    }

    /// Its name in sheets and censuses (`"triad"`, `"6-link group"`).
    pub fn name(self) -> String {
        match self.kind() {
            Some(k) if k.links > 0 => k.name.to_string(),
            _ => format!("{}-link group", self.links()),
        }
    }

    /// Its name with an article in sentences (`"a triad"`, `"a 6-link Assur group"`).
    pub fn called(self) -> String {
        match self.kind() {
            Some(k) if k.links > 0 => k.called.to_string(),
            _ => format!("a {}-link Assur group", self.links()),
        }
    }
}

/// One Assur group of a decomposition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AssurGroup {
    /// Its links (a bitmask of chain vertices).
    pub links: u16,
    /// Its class.
    pub class: GroupClass,
}

/// The minimal Assur groups of `g` with `known` links placed (ground and crank), in
/// solve order: repeatedly the smallest set X of unplaced links whose joints among
/// themselves and to placed links number 3|X|/2 (zero degrees of freedom). `None` when
/// the chain does not decompose (not one degree of freedom with this driver).
pub fn assur_groups(g: &Graph, mut known: u16) -> Option<Vec<AssurGroup>> {
    let all = full(g.n());
    let mut out = Vec::new();
    while known != all {
        let unknown = all & !known;
        let x = smallest_group(g, known, unknown)?;
        let shape = Shape {
            links: x.count_ones() as usize,
            inner_joints: g.edges_within(x),
            outer_joints: bits(x).map(|v| (g.neighbours(v) & known).count_ones() as usize).sum(),
        };
        out.push(AssurGroup {
            links: x,
            class: GroupClass::of(&shape),
        });
        known |= x;
    }
    Some(out)
}

/// The smallest nonempty X ⊆ `unknown` with 2·(joints inside X and from X to `known`)
/// = 3|X|, lowest mask first among equals.
fn smallest_group(g: &Graph, known: u16, unknown: u16) -> Option<u16> {
    let mut best: Option<u16> = None;
    let mut t = unknown;
    while t != 0 {
        let size = t.count_ones();
        if best.is_none_or(|b| size < b.count_ones() || (size == b.count_ones() && t < b)) {
            let joints = g.edges_within(t)
                + bits(t)
                    .map(|v| (g.neighbours(v) & known).count_ones() as usize)
                    .sum::<usize>();
            if 2 * joints == 3 * size as usize {
                best = Some(t);
            }
        }
        t = (t - 1) & unknown;
    }
    best
}

/// Every distinct choice of ground link, up to symmetry, over all non-degenerate
/// chains of `n` links: (chain index, ground).
pub fn ground_choices(n: usize) -> Result<Vec<(usize, usize)>, AtlasError> {
    let chains = chains(n, false)?;
    let mut out = Vec::new();
    for (i, g) in chains.iter().enumerate() {
        let mut seen = HashSet::new();
        for v in 0..g.n() {
            let mut colours = vec![0u8; g.n()];
            colours[v] = 1;
            if seen.insert(g.canonical_coloured(&colours)) {
                out.push((i, v));
            }
        }
    }
    Ok(out)
}

/// Every leg assignment of the non-degenerate chains of `n` links, up to symmetry,
/// with its Assur decomposition.
pub fn assignments(n: usize) -> Result<Vec<Assignment>, AtlasError> {
    let chains = chains(n, false)?;
    let mut out = Vec::new();
    for (i, g) in chains.iter().enumerate() {
        let mut seen = HashSet::new();
        for (ground, crank, thigh, shank) in roles(g) {
            let mut colours = vec![0u8; g.n()];
            for (v, c) in [(ground, 1), (crank, 2), (thigh, 3), (shank, 4)] {
                colours[v] = c;
            }
            if !seen.insert(g.canonical_coloured(&colours)) {
                continue;
            }
            let groups = assur_groups(g, 1 << ground | 1 << crank).unwrap_or_default();
            out.push(Assignment {
                chain: i,
                ground,
                crank,
                thigh,
                shank,
                groups,
            });
        }
    }
    Ok(out)
}

/// Every (ground, crank, thigh, shank) of a chain, symmetric copies included.
fn roles(g: &Graph) -> Vec<(usize, usize, usize, usize)> {
    let mut out = Vec::new();
    for ground in 0..g.n() {
        let pivoted = g.neighbours(ground);
        for crank in bits(pivoted) {
            for thigh in bits(pivoted & !(1 << crank)) {
                let shanks = g.neighbours(thigh) & !pivoted & !(1 << ground);
                out.extend(bits(shanks).map(|shank| (ground, crank, thigh, shank)));
            }
        }
    }
    out
}

impl Assignment {
    /// The largest group's class (ties broken by registration order, later kinds
    /// larger); `None` for a leg with no groups.
    pub fn largest(&self) -> Option<GroupClass> {
        self.groups.iter().map(|g| g.class).max_by_key(|c| (c.links(), *c))
    }

    /// True when a registered kind solves every group it needs.
    pub fn solvable(&self) -> bool {
        self.groups.iter().all(|g| g.class.solvable())
    }

    /// How many groups of `class` it needs.
    pub fn count(&self, class: GroupClass) -> usize {
        self.groups.iter().filter(|g| g.class == class).count()
    }
}

/// The atlas of one link count in numbers.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Census {
    /// Links per chain.
    pub links: usize,
    /// Non-degenerate chains.
    pub chains: usize,
    /// Distinct choices of the ground link.
    pub grounds: usize,
    /// Leg assignments.
    pub legs: usize,
    /// Legs by the groups beyond dyads they need (`"dyads only"`, `"1 triad"`,
    /// `"1 triad + 1 four-loop"`, `"1 six-link group"`, ...).
    pub by_groups: std::collections::BTreeMap<String, usize>,
    /// Legs by the class of their largest group (`"dyad"`, `"triad"`, `"four-loop"`,
    /// `"6-link group"`, ...): the registered kinds and the groups none solves.
    pub by_class: std::collections::BTreeMap<String, usize>,
    /// Legs every one of whose groups a registered kind solves.
    pub solvable: usize,
}

/// Counts chains, grounds and legs of `n` links, and the legs by the Assur groups they
/// need.
pub fn census(n: usize) -> Result<Census, AtlasError> {
    let legs = assignments(n)?;
    let mut by_groups = std::collections::BTreeMap::new();
    let mut by_class = std::collections::BTreeMap::new();
    for a in &legs {
        *by_groups.entry(a.needs()).or_insert(0) += 1;
        if let Some(c) = a.largest() {
            *by_class.entry(c.name()).or_insert(0) += 1;
        }
    }
    Ok(Census {
        links: n,
        chains: chains(n, false)?.len(),
        grounds: ground_choices(n)?.len(),
        legs: legs.len(),
        by_groups,
        by_class,
        solvable: legs.iter().filter(|a| a.solvable()).count(),
    })
}

impl Assignment {
    /// The groups beyond dyads it needs, in words (`"dyads only"` when none).
    pub fn needs(&self) -> String {
        let mut counts: std::collections::BTreeMap<GroupClass, usize> = std::collections::BTreeMap::new();
        for g in self.groups.iter().filter(|g| !g.class.is_dyad()) {
            *counts.entry(g.class).or_insert(0) += 1;
        }
        if counts.is_empty() {
            return "dyads only".into();
        }
        let words: Vec<String> = counts
            .iter()
            .map(|(c, k)| format!("{k} {}{}", c.name(), if *k > 1 { "s" } else { "" }))
            .collect();
        words.join(" + ")
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The census's classes are the registered kinds, the general one named by its
    /// groups' size: the eight-link atlas holds every kind, its 58 legs with a six-link
    /// group go to the general solver, and every leg is solvable.
    #[test]
    fn the_census_classes_are_the_registered_kinds_and_every_leg_is_solvable() {
        let c = census(8).unwrap();
        let mut want: Vec<String> = assur_kinds()
            .iter()
            .filter(|k| k.links > 0)
            .map(|k| k.name.to_string())
            .collect();
        want.push("6-link group".into());
        want.sort();
        assert_eq!(c.by_class.keys().cloned().collect::<Vec<_>>(), want);
        assert_eq!(c.by_class.values().sum::<usize>(), c.legs);
        assert_eq!(c.by_class["6-link group"], 58);
        assert_eq!((c.legs, c.solvable), (346, 346));
        let six = census(6).unwrap();
        assert_eq!(six.solvable, six.legs, "every six-link leg is solvable");
    }

    /// A shape no registered kind recognises is a larger group, named by its size.
    #[test]
    fn an_unrecognised_shape_is_a_larger_group() {
        // Five links cannot make an Assur group (3·5 is odd): no kind claims it.
        let odd = Shape {
            links: 5,
            inner_joints: 5,
            outer_joints: 3,
        };
        let c = GroupClass::of(&odd);
        assert_eq!(c, GroupClass::Larger(5));
        assert!(!c.solvable() && !c.closed_form());
        assert_eq!(
            (c.name(), c.called()),
            ("5-link group".into(), "a 5-link Assur group".into())
        );
        // Six links and more go to the general solver, named by their size.
        let six = GroupClass::of(&Shape {
            links: 6,
            inner_joints: 6,
            outer_joints: 3,
        });
        assert!(six.solvable() && !six.closed_form());
        assert_eq!(
            (six.name(), six.called()),
            ("6-link group".into(), "a 6-link Assur group".into())
        );
        let dyad = GroupClass::of(&Shape {
            links: 2,
            inner_joints: 1,
            outer_joints: 2,
        });
        assert!(dyad.is_dyad() && dyad.closed_form() && dyad.name() == "dyad");
    }
}

//! The general Assur group: any group of rigid links and revolute joints that has no
//! degree of freedom once its outer joints are known — the six- and eight-link groups
//! the leg atlas decomposes its larger legs into, which the dyad, triad and four-loop
//! solvers do not cover.
//!
//! Each link is a rigid body carrying two or more of the group's joints: its first two
//! joints span its base line, and every further joint sits at a fixed length and angle
//! from the first. The group closes where every link keeps its shape. Its closure is
//! written in the placed joints' coordinates, one row per degree of freedom
//! (`closure.rs`): per link, the base line's length, and for each further joint the two
//! coordinates of `p_k − p_0 − z_k·(p_1 − p_0)`, `z_k` the joint's place on the link as
//! a complex number relative to the base line. The rows are square (an Assur group has
//! as many as its joints have coordinates), keep each link's handedness (a ternary link
//! is never mirrored), and are linear except for the base lengths.
//!
//! Every assembly at a pose is found by cutting the group open at one to three link
//! angles (`plan.rs`): with those angles set, the rest follows in closed form by dyads
//! (two branches each), and the group closes where as many scalar residuals vanish. A
//! scan over the cut angles on every branch brackets the roots, which Newton's method on
//! the closure then polishes to rounding (`scan.rs`). This generalises the one-angle cut
//! exolink's triad and four-loop solvers use; the homotopy continuation of Wampler
//! ("Solving the kinematics of planar mechanisms", ASME J. Mech. Des. 121, 1999) would
//! bound the count of assemblies rigorously, at the price of a polynomial formulation
//! per group. Along the cycle one assembly is followed by Newton's method on the closure
//! with the known joints moved in halved steps where needed (`scan.rs`); the sign of
//! the closure's Jacobian determinant changes exactly where the followed assembly meets
//! another (a turning point), so a step across one is refused rather than taken onto
//! another assembly.

mod closure;
mod plan;
mod scan;
mod step;

pub use step::{General, GeneralEntry, GeneralLink};

/// Most links in a general group (an eight-link Assur group).
pub const MAX_LINKS: usize = 8;
/// Most joints a general group places (its inner joints).
pub const MAX_PLACED: usize = 10;
/// Most known (outer) joints of a general group.
pub const MAX_KNOWN: usize = 8;
/// Most joints on one link of a general group.
pub const MAX_DEGREE: usize = 5;
/// Assembly modes a general group can be set to, numbered in scan order at the first
/// pose solved (a mode past the count found there does not assemble). Each mode is a
/// configuration a leg screen tries, so the count is a cost: a pose fitted to an
/// assembly numbered past it is refused.
pub const MODES: usize = 16;
/// Joints of a group, placed then known.
const MAX_JOINTS: usize = MAX_PLACED + MAX_KNOWN;
/// Rows of the closure: two per placed joint.
const MAX_ROWS: usize = 2 * MAX_PLACED;

/// The links of a general group and the joints on each: joints `0..placed` are the
/// ones it places, `placed..placed + known` its known joints in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Topology {
    links: u8,
    placed: u8,
    known: u8,
    degree: [u8; MAX_LINKS],
    member: [[u8; MAX_DEGREE]; MAX_LINKS],
    /// Each link's first closure row (see [`Topology::offset`]), and the count at the end.
    offsets: [u8; MAX_LINKS + 1],
}

impl Topology {
    /// A group of `placed` placed and `known` known joints whose links carry the joints
    /// `links[l]` (local indices, the base line's two first). Refused, with the reason,
    /// unless it is a group of zero degrees of freedom with each placed joint on two of
    /// its links, each known joint on one, at most one known joint per link, and sizes
    /// within the `MAX_` limits.
    pub fn new(placed: usize, known: usize, links: &[Vec<usize>]) -> Result<Self, String> {
        if links.len() > MAX_LINKS || placed > MAX_PLACED || known > MAX_KNOWN || links.len() < 2 || known == 0 {
            return Err(format!(
                "a general group has 2 to {MAX_LINKS} links, at most {MAX_PLACED} placed and 1 to {MAX_KNOWN} known joints"
            ));
        }
        let mut t = Topology {
            links: links.len() as u8,
            placed: placed as u8,
            known: known as u8,
            degree: [0; MAX_LINKS],
            member: [[0; MAX_DEGREE]; MAX_LINKS],
            offsets: [0; MAX_LINKS + 1],
        };
        for (l, js) in links.iter().enumerate() {
            if !(2..=MAX_DEGREE).contains(&js.len()) {
                return Err(format!("link {} has {} joints (2 to {MAX_DEGREE})", l + 1, js.len()));
            }
            if js.iter().any(|&j| j >= placed + known) || (0..js.len()).any(|i| js[i + 1..].contains(&js[i])) {
                return Err(format!("link {} names a joint twice or one outside the group", l + 1));
            }
            if js.iter().filter(|&&j| j >= placed).count() > 1 {
                return Err(format!("link {} has two known joints", l + 1));
            }
            t.degree[l] = js.len() as u8;
            for (k, &j) in js.iter().enumerate() {
                t.member[l][k] = j as u8;
            }
            t.offsets[l + 1] = t.offsets[l] + 2 * js.len() as u8 - 3;
        }
        for j in 0..placed + known {
            let on = t.links_of(j).count();
            let want = if j < placed { 2 } else { 1 };
            if on != want {
                return Err(format!("joint {} is on {on} of its links, not {want}", j + 1));
            }
        }
        if t.rows() != 2 * placed {
            return Err(format!(
                "its links' shapes fix {} coordinates, not the {} of its placed joints: not an Assur group",
                t.rows(),
                2 * placed
            ));
        }
        Ok(t)
    }

    /// Links.
    pub fn links(&self) -> usize {
        self.links as usize
    }
    /// Joints placed.
    pub fn placed(&self) -> usize {
        self.placed as usize
    }
    /// Known joints.
    pub fn known(&self) -> usize {
        self.known as usize
    }
    /// The joints on link `l` (local indices), base line first.
    pub fn members(&self, l: usize) -> &[u8] {
        &self.member[l][..self.degree[l] as usize]
    }
    /// The links carrying joint `j`.
    fn links_of(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.links()).filter(move |&l| self.members(l).contains(&(j as u8)))
    }
    /// The first closure row (and parameter) of link `l`: each link has 2·degree − 3.
    pub fn offset(&self, l: usize) -> usize {
        self.offsets[l] as usize
    }
    /// Rows of the closure (and shape parameters): 2·degree − 3 per link.
    pub fn rows(&self) -> usize {
        self.offset(self.links())
    }
    /// The position of joint `j` among link `l`'s joints.
    fn index_on(&self, l: usize, j: usize) -> Option<usize> {
        self.members(l).iter().position(|&m| m as usize == j)
    }
}

/// The shapes of a general group's links for one parameter vector, laid out as the
/// closure rows: per link its base length (mm), then for each further joint its
/// coordinates (mm) in the link's frame (origin at the first joint, x along the base).
#[derive(Clone, Copy, Debug)]
pub struct GeneralConst {
    v: [f64; MAX_ROWS],
    /// The largest length in the group (mm): the scale of its tolerances.
    size: f64,
}

impl GeneralConst {
    /// From the parameter values in the closure's layout: per link its base length, then
    /// for each further joint its distance from the first joint (mm) and its angle there
    /// from the base line (rad, counter-clockwise).
    pub fn new(t: &Topology, values: &[f64]) -> Self {
        let mut v = [0.0; MAX_ROWS];
        let mut size = 0.0f64;
        for l in 0..t.links() {
            let o = t.offset(l);
            v[o] = values[o];
            size = size.max(values[o].abs());
            for k in 2..t.members(l).len() {
                let (r, a) = (values[o + 2 * k - 3], values[o + 2 * k - 2]);
                let p = r * Vec2::from_angle(a);
                (v[o + 2 * k - 3], v[o + 2 * k - 2]) = (p.x, p.y);
                size = size.max(r.abs());
            }
        }
        Self { v, size }
    }

    /// Where joint number `k` of link `l` lies in the link's frame (mm).
    fn local(&self, t: &Topology, l: usize, k: usize) -> Vec2 {
        let o = t.offset(l);
        match k {
            0 => Vec2::ZERO,
            1 => Vec2::new(self.v[o], 0.0),
            _ => Vec2::new(self.v[o + 2 * k - 3], self.v[o + 2 * k - 2]),
        }
    }

    /// The base length of link `l` (mm).
    fn base(&self, t: &Topology, l: usize) -> f64 {
        self.v[t.offset(l)]
    }
}

/// The product of two complex numbers.
fn cmul(a: Vec2, b: Vec2) -> Vec2 {
    Vec2::new(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x)
}

/// The quotient a / b of two complex numbers; `None` for b = 0.
fn cdiv(a: Vec2, b: Vec2) -> Option<Vec2> {
    let n = b.norm2();
    (n > 0.0).then(|| (1.0 / n) * Vec2::new(a.x * b.x + a.y * b.y, a.y * b.x - a.x * b.y))
}

use crate::geom::Vec2;

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests;

//! What dimensional synthesis must enforce on a design, read off its topology, and the
//! structural checks of a linkage.

use crate::linkage::groups::Dyad;
use crate::linkage::model::{Linkage, Step};
use serde::Serialize;

/// What dimensional synthesis must enforce on a design, read off its topology.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConstraintSet {
    /// Four-bar loops (a dyad between a crank point and a ground pivot) that must be
    /// Grashof crank-rockers with the crank shortest and the coupler longest (4.18–4.19).
    pub crank_rocker_loops: Vec<String>,
    /// Dyads that must close over the whole revolution (4.20–4.21) with a singularity
    /// margin (4.23).
    pub dyads: Vec<String>,
    /// Outputs whose whole-cycle range is limited (4.22), by name.
    pub limited_outputs: Vec<String>,
    /// Parameters held fixed (measured on the user), by name.
    pub fixed: Vec<String>,
    /// Parameters the synthesis varies, by name, with bounds (4.24).
    pub free: Vec<(String, [f64; 2])>,
}

/// The constraint set and design vector of a linkage (any topology).
pub fn constraint_set(linkage: &Linkage) -> ConstraintSet {
    let (crank_link, pivot, ..) = linkage.crank();
    let on_crank = |j: usize| j != pivot && linkage.links[crank_link].joints.contains(&j);
    let mut loops = Vec::new();
    let mut dyads = Vec::new();
    for (st, s) in linkage.dyad_steps() {
        dyads.push(linkage.dyad_name(st));
        if let Some(&Dyad {
            first, joint, second, ..
        }) = s.as_dyad()
        {
            let g = |j: usize| linkage.ground_joints.contains(&j);
            if (on_crank(first) && g(second)) || (on_crank(second) && g(first)) {
                let (c, gr) = if on_crank(first) {
                    (first, second)
                } else {
                    (second, first)
                };
                loops.push(format!(
                    "{}–{}–{}–{}",
                    linkage.joints[pivot], linkage.joints[c], linkage.joints[joint], linkage.joints[gr]
                ));
            }
        }
    }
    ConstraintSet {
        crank_rocker_loops: loops,
        dyads,
        limited_outputs: linkage.outputs.iter().map(|o| o.name.clone()).collect(),
        fixed: linkage
            .params
            .iter()
            .filter(|p| p.fixed)
            .map(|p| p.name.clone())
            .collect(),
        free: linkage
            .params
            .iter()
            .filter(|p| !p.fixed)
            .map(|p| (p.name.clone(), [p.lower, p.upper]))
            .collect(),
    }
}

/// Structural checks every generated design must pass: one degree of freedom by
/// Grübler's count 3(n−1) − 2j = 1 over all links (ground included) and revolute joints,
/// every joint placed by exactly one step after the joints it depends on, every moving
/// link positioned by a crank or dyad step before any point is placed on it.
pub fn check_structure(linkage: &Linkage) -> Result<(), String> {
    let n = linkage.links.len() + 1;
    let j = linkage.revolute_pairs();
    let dof = 3 * (n as i64 - 1) - 2 * j as i64;
    if dof != 1 {
        return Err(format!("Grübler: 3({n} − 1) − 2·{j} = {dof}, not 1"));
    }
    let mut placed = vec![false; linkage.joints.len()];
    let mut positioned = vec![false; linkage.links.len()];
    for s in &linkage.steps {
        if let Step::Point(pt) = s
            && !positioned[pt.link]
        {
            return Err(format!(
                "a point is placed on link {} before it is positioned",
                linkage.links[pt.link].name
            ));
        }
        for l in s.positions_links() {
            positioned[l] = true;
        }
        let needs = s.needs();
        if let Some(&m) = needs.iter().find(|&&m| !placed[m]) {
            return Err(format!("joint {} is used before it is placed", linkage.joints[m]));
        }
        for &p in s.placed() {
            if placed[p] {
                return Err(format!("joint {} is placed twice", linkage.joints[p]));
            }
            placed[p] = true;
        }
    }
    if let Some(j) = placed.iter().position(|p| !p) {
        return Err(format!("joint {} is never placed", linkage.joints[j]));
    }
    if let Some(l) = positioned.iter().position(|p| !p) {
        return Err(format!("link {} is never positioned", linkage.links[l].name));
    }
    Ok(())
}

//! An atlas leg as a linkage: its Assur groups as solve steps over named parameters,
//! with hip and knee outputs and leg roles.
//!
//! Joints are the chain's edges: `A` the crank pivot (origin), `H` the hip, `K` the
//! knee, the others lettered in solve order. A joint is placed by the step that
//! positions the later of its two links: the middle joint of a dyad, or a point on an
//! already positioned link when a group reaches it from outside. The hip output is the
//! thigh direction H→K plus 90° (0 with the thigh hanging down, as in the thesis); the
//! knee output is the angle from the shank direction K→(its other joint) to K→H, less a
//! free offset — the thesis's convention for type D.

use super::Assignment;
use super::graph::{Graph, bits};
use crate::linkage::groups::assur::{LegBuild, assur_kinds};
use crate::linkage::model::{Linkage, LinkageBuilder, ModelError, Unit};
use crate::structure::{LENGTH_BOUNDS_MM, THIGH_MM};
use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_2, TAU};

/// The registered kinds in words: "dyads, triads and four-loop groups".
fn solved_kinds() -> String {
    let names: Vec<String> = assur_kinds().iter().map(|k| k.plural()).collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => names.concat(),
    }
}

/// Why an atlas leg cannot be compiled.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CompileError {
    /// It needs a group kind exolink does not solve yet.
    #[error("this leg needs {0}, which exolink does not solve yet (it solves {solved})", solved = solved_kinds())]
    Unsupported(String),
    /// The linkage model refused a step (a bug: compiled legs are checked by tests).
    #[error("{0}")]
    Model(#[from] ModelError),
}

/// The chain with its joints named.
pub(super) struct Names {
    joint: HashMap<(usize, usize), String>,
}

impl Names {
    /// The name of the joint between links `a` and `b` (`?` if they share none).
    pub(super) fn of(&self, a: usize, b: usize) -> &str {
        self.joint.get(&(a.min(b), a.max(b))).map_or("?", String::as_str)
    }
}

/// Letters for joints other than A, H and K, in solve order.
fn letters() -> impl Iterator<Item = String> {
    let single = ('B'..='Z')
        .filter(|c| !matches!(c, 'A' | 'H' | 'K' | 'I' | 'O'))
        .map(String::from);
    single.chain((1..).map(|i| format!("J{i}")))
}

/// The solve order of the bodies: ground, crank, then each group's links.
fn body_order(a: &Assignment) -> Vec<usize> {
    let mut order = vec![a.ground, a.crank];
    for g in &a.groups {
        order.extend(bits(g.links));
    }
    order
}

/// Joint names: A the crank pivot, H the hip, K the knee, the rest lettered in solve
/// order.
pub(super) fn name_joints(g: &Graph, a: &Assignment) -> Names {
    let mut joint = HashMap::new();
    let key = |x: usize, y: usize| (x.min(y), x.max(y));
    joint.insert(key(a.ground, a.crank), "A".to_string());
    joint.insert(key(a.ground, a.thigh), "H".to_string());
    joint.insert(key(a.thigh, a.shank), "K".to_string());
    let order = body_order(a);
    let rank = |v: usize| order.iter().position(|&w| w == v).unwrap_or(usize::MAX);
    let mut edges = g.edge_list();
    edges.sort_by_key(|&(x, y)| (rank(x).max(rank(y)), rank(x).min(rank(y))));
    let mut free = letters();
    for (x, y) in edges {
        joint
            .entry(key(x, y))
            .or_insert_with(|| free.next().unwrap_or_default());
    }
    Names { joint }
}

/// Builds the linkage of leg `a` of chain `g`.
struct Build<'a> {
    g: &'a Graph,
    a: &'a Assignment,
    names: Names,
    b: LinkageBuilder,
    /// Per body: the two joints that fix its angle, once positioned.
    frame: HashMap<usize, (String, String)>,
    placed: Vec<String>,
    lengths: usize,
    angles: usize,
}

/// A link's name: its joints' names, sorted, run together.
pub(super) fn link_name(g: &Graph, names: &Names, v: usize) -> String {
    let mut js: Vec<&str> = bits(g.neighbours(v)).map(|w| names.of(v, w)).collect();
    js.sort_unstable();
    js.concat()
}

impl Build<'_> {
    fn link_name(&self, v: usize) -> String {
        link_name(self.g, &self.names, v)
    }

    fn length(&mut self, meaning: &str, fixed: Option<f64>) -> Result<String, ModelError> {
        self.lengths += 1;
        let name = format!("l{}", self.lengths);
        let bounds = fixed.map_or(LENGTH_BOUNDS_MM, |v| (v, v));
        self.b
            .param(&name, Unit::Millimetre, meaning, bounds, fixed.is_some())?;
        Ok(name)
    }

    fn angle(&mut self, meaning: &str) -> Result<String, ModelError> {
        self.angles += 1;
        let name = format!("alpha{}", self.angles);
        self.b.param(&name, Unit::Radian, meaning, (0.0, TAU), false)?;
        Ok(name)
    }

    /// The distance parameter for a new joint at `j` measured from `from`: the user's
    /// thigh when the pair is hip and knee.
    fn length_between(&mut self, from: &str, j: &str) -> Result<String, ModelError> {
        if matches!((from, j), ("H", "K") | ("K", "H")) {
            self.length("thigh HK, measured on the user", Some(THIGH_MM))
        } else {
            self.length(&format!("{from}{j}"), None)
        }
    }

    /// Places joint `j` (between positioned body `on` and another) as a point on `on`.
    fn point(&mut self, j: &str, on: usize) -> Result<(), ModelError> {
        if self.placed.iter().any(|p| p == j) {
            return Ok(());
        }
        let (o, r) = self.frame.get(&on).cloned().unwrap_or_default();
        let len = self.length_between(&o, j)?;
        let ang = self.angle(&format!("angle of {o}{j} from {o}{r}"))?;
        let link = self.link_name(on);
        self.b.point(j, &link, &o, (&o, &r), &len, Some(&ang), 0.0)?;
        self.placed.push(j.to_string());
        Ok(())
    }
}

/// The linkage of leg `a` of chain `g`, every length and angle free within the type
/// synthesis bounds but the thigh (fixed at the thesis's subject). Legs needing groups
/// of six or more links are refused.
pub fn compile(g: &Graph, a: &Assignment) -> Result<Linkage, CompileError> {
    if let Some(grp) = a.groups.iter().find(|x| !x.class.solvable()) {
        return Err(CompileError::Unsupported(grp.class.called()));
    }
    let mut w = Build {
        g,
        a,
        names: name_joints(g, a),
        b: LinkageBuilder::new(),
        frame: HashMap::new(),
        placed: Vec::new(),
        lengths: 0,
        angles: 0,
    };
    let moving: Vec<usize> = body_order(a).into_iter().filter(|&v| v != a.ground).collect();
    for &v in &moving {
        let name = w.link_name(v);
        let joints: Vec<String> = bits(g.neighbours(v)).map(|u| w.names.of(v, u).to_string()).collect();
        let refs: Vec<&str> = joints.iter().map(String::as_str).collect();
        w.b.link(&name, &refs)?;
    }
    grounds(&mut w)?;
    crank(&mut w)?;
    for grp in &a.groups {
        if let Some(kind) = grp.class.kind() {
            (kind.build)(&mut w, grp.links)?;
        }
    }
    outputs(&mut w)?;
    Ok(w.b.build()?)
}

/// The ground pivots: A at the origin, the others at a distance and direction from A.
fn grounds(w: &mut Build<'_>) -> Result<(), ModelError> {
    w.b.ground_fixed("A", 0.0, 0.0)?;
    w.placed.push("A".into());
    let (g, crank) = (w.a.ground, w.a.crank);
    for u in bits(w.g.neighbours(g)).filter(|&u| u != crank) {
        let j = w.names.of(g, u).to_string();
        let len = w.length(&format!("ground A{j}"), None)?;
        let ang = w.angle(&format!("direction of ground pivot {j} from A"))?;
        w.b.ground_polar(&j, "A", &len, &ang)?;
        w.placed.push(j);
    }
    Ok(())
}

/// The crank A→tip (its first other joint in solve order) and its other joints.
fn crank(w: &mut Build<'_>) -> Result<(), ModelError> {
    let (g, c) = (w.a.ground, w.a.crank);
    let mut others: Vec<String> = bits(w.g.neighbours(c))
        .filter(|&u| u != g)
        .map(|u| w.names.of(c, u).to_string())
        .collect();
    others.sort();
    let tip = others.first().cloned().unwrap_or_default();
    let len = w.length(&format!("crank A{tip}"), None)?;
    w.b.param(
        "beta",
        Unit::Radian,
        "crank angle at 0 % of the gait cycle",
        (0.0, TAU),
        false,
    )?;
    let link = w.link_name(c);
    w.b.crank(&link, "A", &tip, &len, "beta")?;
    w.placed.push(tip.clone());
    w.frame.insert(c, ("A".into(), tip));
    Ok(())
}

/// Hip and knee outputs, the knee offset a free angle.
fn outputs(w: &mut Build<'_>) -> Result<(), ModelError> {
    w.b.output("hip", ("H", "K"), None, FRAC_PI_2, &[])?;
    let s = w.a.shank;
    let (o, r) = w.frame.get(&s).cloned().unwrap_or_default();
    let other = if o == "K" { r } else { o };
    let off = w.angle("angle of the shank from the knee's shank direction (knee offset)")?;
    w.b.output("knee", ("K", "H"), Some((&other, "K")), 0.0, &[(&off, -1.0)])?;
    Ok(())
}

impl LegBuild for Build<'_> {
    fn neighbours(&self, link: usize) -> u16 {
        self.g.neighbours(link)
    }
    fn placed_links(&self) -> u16 {
        self.frame.keys().fold(1 << self.a.ground, |m, &v| m | 1 << v)
    }
    fn ground(&self) -> usize {
        self.a.ground
    }
    fn joint(&self, a: usize, b: usize) -> String {
        self.names.of(a, b).to_string()
    }
    fn link_name(&self, link: usize) -> String {
        Build::link_name(self, link)
    }
    fn on_link(&mut self, joint: &str, link: usize) -> Result<(), ModelError> {
        if link == self.a.ground {
            return Ok(());
        }
        self.point(joint, link)
    }
    fn length(&mut self, from: &str, to: &str) -> Result<String, ModelError> {
        self.length_between(from, to)
    }
    fn angle(&mut self, what: &str) -> Result<String, ModelError> {
        Build::angle(self, what)
    }
    fn builder(&mut self) -> &mut LinkageBuilder {
        &mut self.b
    }
    fn positioned(&mut self, link: usize, from: &str, to: &str) {
        for j in [from, to] {
            if !self.placed.iter().any(|p| p == j) {
                self.placed.push(j.to_string());
            }
        }
        self.frame.insert(link, (from.to_string(), to.to_string()));
    }
}

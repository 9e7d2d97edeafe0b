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

use super::graph::{Graph, bits};
use super::{Assignment, GroupClass};
use crate::linkage::model::{Branch, Linkage, LinkageBuilder, ModelError, Unit};
use crate::structure::{LENGTH_BOUNDS_MM, THIGH_MM};
use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_2, TAU};

/// Why an atlas leg cannot be compiled.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CompileError {
    /// It needs a group kind exolink does not solve yet.
    #[error("this leg needs {0}, which exolink does not solve yet (dyads, triads and four-loop groups so far)")]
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
    if let Some(grp) = a.groups.iter().find(|x| matches!(x.class, GroupClass::Larger(_))) {
        return Err(CompileError::Unsupported(a.needs_of(grp.class)));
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
        match grp.class {
            GroupClass::Triad => triad(&mut w, grp.links)?,
            GroupClass::FourLoop => four_loop(&mut w, grp.links)?,
            _ => dyad(&mut w, grp.links)?,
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

/// The dyad of links `links` (two): their joints to placed links first, then the
/// middle joint; configuration left.
fn dyad(w: &mut Build<'_>, links: u16) -> Result<(), ModelError> {
    let (x, y) = {
        let mut it = bits(links);
        (it.next().unwrap_or_default(), it.next().unwrap_or_default())
    };
    let known: Vec<usize> = w.frame.keys().copied().chain([w.a.ground]).collect();
    let outer = |v: usize| bits(w.g.neighbours(v)).find(|u| known.contains(u));
    let (Some(kx), Some(ky)) = (outer(x), outer(y)) else {
        return Err(ModelError::Invalid {
            context: "atlas dyad".into(),
            message: "a dyad link has no joint to a placed link".into(),
        });
    };
    let (jx, jy, mid) = (
        w.names.of(x, kx).to_string(),
        w.names.of(y, ky).to_string(),
        w.names.of(x, y).to_string(),
    );
    for (j, k) in [(jx.clone(), kx), (jy.clone(), ky)] {
        if k != w.a.ground {
            w.point(&j, k)?;
        }
    }
    let la = w.length_between(&jx, &mid)?;
    let lb = w.length_between(&jy, &mid)?;
    let (nx, ny) = (w.link_name(x), w.link_name(y));
    w.b.dyad(&jx, &mid, &jy, &nx, &la, &ny, &lb, Branch::Left)?;
    w.placed.push(mid.clone());
    w.frame.insert(x, (jx, mid.clone()));
    w.frame.insert(y, (jy, mid));
    Ok(())
}

/// The triad of links `links` (four): the ternary link's joints P1–P3 to the binary
/// arms, each arm's joint Ai to a placed link placed first; assembly mode 0.
fn triad(w: &mut Build<'_>, links: u16) -> Result<(), ModelError> {
    let inner = |v: usize| (w.g.neighbours(v) & links).count_ones();
    let Some(centre) = bits(links).find(|&v| inner(v) == 3) else {
        return Err(ModelError::Invalid {
            context: "atlas triad".into(),
            message: "no ternary link joined to the three others".into(),
        });
    };
    let known: Vec<usize> = w.frame.keys().copied().chain([w.a.ground]).collect();
    let mut arms = Vec::new();
    for v in bits(links & !(1 << centre)) {
        let Some(k) = bits(w.g.neighbours(v)).find(|u| known.contains(u)) else {
            return Err(ModelError::Invalid {
                context: "atlas triad".into(),
                message: "an arm has no joint to a placed link".into(),
            });
        };
        arms.push((v, k, w.names.of(v, k).to_string(), w.names.of(v, centre).to_string()));
    }
    for (_, k, a, _) in &arms {
        if *k != w.a.ground {
            w.point(a, *k)?;
        }
    }
    let mut arm_len = Vec::new();
    for (_, _, a, p) in &arms {
        arm_len.push(w.length_between(a, p)?);
    }
    let (p1, p2, p3) = (arms[0].3.clone(), arms[1].3.clone(), arms[2].3.clone());
    let sides = [w.length_between(&p1, &p2)?, w.length_between(&p1, &p3)?];
    let angle = w.angle(&format!("angle at {p1} from {p1}{p2} to {p1}{p3}"))?;
    let entry = crate::linkage::groups::triad::TriadEntry {
        joints: [p1.clone(), p2.clone(), p3],
        known: [arms[0].2.clone(), arms[1].2.clone(), arms[2].2.clone()],
        ternary: w.link_name(centre),
        binaries: [w.link_name(arms[0].0), w.link_name(arms[1].0), w.link_name(arms[2].0)],
        arms: [arm_len[0].clone(), arm_len[1].clone(), arm_len[2].clone()],
        sides,
        angle,
        mode: 0,
    };
    w.b.triad(&entry)?;
    for (v, _, a, p) in &arms {
        w.placed.push(p.clone());
        w.frame.insert(*v, (a.clone(), p.clone()));
    }
    w.frame.insert(centre, (p1, p2));
    Ok(())
}

/// The class IV order-2 group of links `links` (a loop of four): X and Z the two links
/// with a joint to a placed link (opposite in the loop), Y and W the couplers; the outer
/// joints placed first; assembly mode 0.
fn four_loop(w: &mut Build<'_>, links: u16) -> Result<(), ModelError> {
    let bad = |m: &str| ModelError::Invalid {
        context: "atlas four-loop group".into(),
        message: m.into(),
    };
    let known: Vec<usize> = w.frame.keys().copied().chain([w.a.ground]).collect();
    let outer = |v: usize| bits(w.g.neighbours(v)).find(|u| known.contains(u));
    let ends: Vec<(usize, usize)> = bits(links).filter_map(|v| outer(v).map(|k| (v, k))).collect();
    let [(x, kx), (z, kz)] = ends[..] else {
        return Err(bad("a four-loop group has two links with outer joints"));
    };
    let adj = |u: usize, v: usize| w.g.neighbours(u) & (1 << v) != 0;
    let mut couplers = bits(links & !(1 << x) & !(1 << z));
    let (Some(y), Some(wl)) = (couplers.next(), couplers.next()) else {
        return Err(bad("a four-loop group has two couplers"));
    };
    if adj(x, z) || ![y, wl].iter().all(|&c| adj(c, x) && adj(c, z)) {
        return Err(bad("the links with outer joints must be opposite in the loop"));
    }
    let n = |u: usize, v: usize| w.names.of(u, v).to_string();
    let (a, b) = (n(x, kx), n(z, kz));
    let (p, q, r, s) = (n(x, y), n(x, wl), n(z, y), n(z, wl));
    for (j, k) in [(a.clone(), kx), (b.clone(), kz)] {
        if k != w.a.ground {
            w.point(&j, k)?;
        }
    }
    let x_sides = [w.length_between(&a, &p)?, w.length_between(&a, &q)?];
    let x_angle = w.angle(&format!("angle at {a} from {a}{p} to {a}{q}"))?;
    let z_sides = [w.length_between(&b, &r)?, w.length_between(&b, &s)?];
    let z_angle = w.angle(&format!("angle at {b} from {b}{r} to {b}{s}"))?;
    let couplers = [w.length_between(&p, &r)?, w.length_between(&q, &s)?];
    let entry = crate::linkage::groups::four_loop::FourLoopEntry {
        joints: [p.clone(), q.clone(), r.clone(), s.clone()],
        known: [a.clone(), b.clone()],
        links: [w.link_name(x), w.link_name(z), w.link_name(y), w.link_name(wl)],
        x_sides,
        x_angle,
        z_sides,
        z_angle,
        couplers,
        mode: 0,
    };
    w.b.four_loop(&entry)?;
    w.placed.extend([p.clone(), q.clone(), r.clone(), s.clone()]);
    w.frame.insert(x, (a, p.clone()));
    w.frame.insert(z, (b, r.clone()));
    w.frame.insert(y, (p, r));
    w.frame.insert(wl, (q, s));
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

impl Assignment {
    fn needs_of(&self, class: GroupClass) -> String {
        match class {
            GroupClass::Dyad => "a dyad".into(),
            GroupClass::Triad => "a triad (class III)".into(),
            GroupClass::FourLoop => "a four-loop group (class IV, order 2)".into(),
            GroupClass::Larger(n) => format!("a {n}-link Assur group"),
        }
    }
}

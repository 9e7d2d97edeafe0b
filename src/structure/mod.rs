//! Type synthesis: complete, duplicate-free enumeration of candidate linkage types built
//! from a driving four-bar plus RRR dyads (Assur groups), thesis §3.2.2 and Fig. 4.6.
//!
//! Two families:
//! - [`Family::Successive`] (thesis Fig. 3.1): output k+1 comes from a dyad whose first
//!   joint sits on output link k and whose far joint sits on any earlier link except
//!   output link k. 2 outputs: 3 types, 12 designs; 3 outputs: 15 types, 120 designs.
//! - [`Family::Leg`] (thesis Fig. 4.6): hip and knee, the thigh pinned at the hip. The
//!   knee dyad joins the thigh at the knee K to ground, crank or coupler (one extra loop),
//!   or to a link of one auxiliary dyad between two earlier links (two extra loops).
//!
//! A type is data ([`LinkageType`]: which link each dyad's known joints sit on); it
//! compiles to a [`Linkage`] with parameters numbered in loop order as the thesis does
//! (type D gives exactly the thesis's l1…l12, α1…α5, β). A design is a type plus one
//! configuration digit per loop (thesis Fig. 3.4, e.g. `D112`), see
//! [`Linkage::configuration_code`].

pub mod atlas;

use crate::geom::Vec2;
use crate::linkage::groups::{Dyad, PoseRanges, PoseSampler};
use crate::linkage::model::{Branch, DyadSide, Linkage, LinkageBuilder, ModelError, Step, Unit};
use crate::linkage::sweep::sweep;
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Thigh length (mm) of the thesis's subject, the default fixed input of leg types.
pub const THIGH_MM: f64 = 370.0;

/// Link length bounds (mm), thesis eq. 4.24.
pub const LENGTH_BOUNDS_MM: (f64, f64) = (10.0, 600.0);

/// Which enumeration a type belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// Successive outputs (thesis Fig. 3.1–3.3).
    Successive,
    /// Hip and knee of a leg, thigh pinned at the hip (thesis Fig. 4.6).
    Leg,
}

/// One RRR dyad added after the driving four-bar: the links its two known joints sit on
/// (indices into [`LinkageType::links`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct DyadSpec {
    /// Link carrying the first known joint.
    pub first_on: usize,
    /// Link carrying the second known joint.
    pub second_on: usize,
    /// True when the dyad's first link is its loop's solved (output) link; otherwise
    /// the second link is.
    pub solved_first: bool,
    /// The output number (1-based) whose output link this dyad creates, if any.
    pub output: Option<usize>,
}

/// What a link does in a type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "role", content = "output")]
pub enum Role {
    /// The frame.
    Ground,
    /// The input crank.
    Crank,
    /// The driving four-bar's coupler.
    Coupler,
    /// Output link k (1-based): output k is its angle relative to output link k−1
    /// (the ground for k = 1).
    Output(usize),
    /// Any other link.
    Auxiliary,
}

/// A linkage type: the driving four-bar plus dyads, as data.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LinkageType {
    /// Stable name: letters only, so a design is the name plus digits.
    pub name: String,
    /// The thesis's name for this type, where the text identifies it.
    pub thesis_name: Option<String>,
    /// The family.
    pub family: Family,
    /// Number of angular outputs.
    pub outputs: usize,
    /// Dyads after the four-bar, in solve order.
    pub dyads: Vec<DyadSpec>,
    /// One line for people.
    pub description: String,
    /// Leg family: one of the five types the thesis counts (5 types / 14 designs).
    pub in_thesis_count: bool,
}

/// Why a type or design name cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TypeError {
    /// The name is not of any enumerated type.
    #[error("unknown linkage type `{0}` (see `exolink types`)")]
    UnknownType(String),
    /// A design code with the wrong digits.
    #[error("design `{code}`: type {type_name} has {loops} loops, so it needs {loops} configuration digits (1 or 2)")]
    BadConfiguration {
        /// What was given.
        code: String,
        /// The type.
        type_name: String,
        /// Loops.
        loops: usize,
    },
    /// The type failed to compile (a bug: enumerated types are checked by tests).
    #[error("type {type_name}: {error}")]
    Model {
        /// The type.
        type_name: String,
        /// Why.
        error: ModelError,
    },
}

impl LinkageType {
    /// Links in index order: ground, crank, coupler, output link 1, then two per dyad
    /// (its first link, then its second link).
    pub fn links(&self) -> Vec<Role> {
        let mut roles = vec![Role::Ground, Role::Crank, Role::Coupler, Role::Output(1)];
        for d in &self.dyads {
            let (f, s) = match (d.output, d.solved_first) {
                (Some(k), true) => (Role::Output(k), Role::Auxiliary),
                (Some(k), false) => (Role::Auxiliary, Role::Output(k)),
                (None, _) => (Role::Auxiliary, Role::Auxiliary),
            };
            roles.push(f);
            roles.push(s);
        }
        roles
    }

    /// Number of independent loops (one per dyad, the four-bar's included).
    pub fn loops(&self) -> usize {
        1 + self.dyads.len()
    }

    /// Configuration codes of every design of this type. The leg family keeps the
    /// driving four-bar in its one usable configuration (digit 1, thesis §4.3).
    pub fn configurations(&self) -> Vec<String> {
        let free = match self.family {
            Family::Leg => self.loops() - 1,
            Family::Successive => self.loops(),
        };
        (0..1usize << free)
            .map(|bits| {
                let digits: String = (0..free)
                    .map(|i| if bits >> (free - 1 - i) & 1 == 0 { '1' } else { '2' })
                    .collect();
                match self.family {
                    Family::Leg => format!("1{digits}"),
                    Family::Successive => digits,
                }
            })
            .collect()
    }

    /// Design names: the display name plus each configuration code.
    pub fn designs(&self) -> Vec<String> {
        self.configurations()
            .iter()
            .map(|c| format!("{}{c}", self.display_name()))
            .collect()
    }

    /// The thesis's name where known, else the stable name.
    pub fn display_name(&self) -> &str {
        self.thesis_name.as_deref().unwrap_or(&self.name)
    }

    /// Compiles the type with every loop in configuration 1.
    pub fn linkage(&self) -> Result<Linkage, TypeError> {
        let model = |error| TypeError::Model {
            type_name: self.name.clone(),
            error,
        };
        compile(self).map_err(model)
    }

    /// Compiles one design of this type (`code`: one digit 1/2 per loop).
    pub fn design(&self, code: &str) -> Result<Linkage, TypeError> {
        let bad = || TypeError::BadConfiguration {
            code: code.into(),
            type_name: self.display_name().into(),
            loops: self.loops(),
        };
        if code.len() != self.loops() {
            return Err(bad());
        }
        self.linkage()?.with_configuration(code).map_err(|_| bad())
    }

    /// A design of this type ready for synthesis: free parameters at the middle of their
    /// bounds (a search starts from random designs anyway), fixed ones at their value.
    pub fn blank_design(&self, code: &str) -> Result<crate::linkage::design::Design, TypeError> {
        let linkage = self.design(code)?;
        let values = linkage
            .params
            .iter()
            .map(|p| if p.fixed { p.lower } else { 0.5 * (p.lower + p.upper) })
            .collect();
        crate::linkage::design::Design::new(
            &format!("{}{code}", self.display_name()),
            self.display_name(),
            &self.description,
            linkage,
            values,
        )
        .map_err(|e| TypeError::Model {
            type_name: self.name.clone(),
            error: ModelError::Invalid {
                context: "default values".into(),
                message: e.to_string(),
            },
        })
    }

    /// A colour-preserving canonical form of the link graph (links as vertices,
    /// joints as edges; ground, crank and each output link coloured): two types are
    /// isomorphic exactly when their forms are equal.
    pub fn canonical_form(&self) -> Vec<u8> {
        canonical_graph_form(&self.links(), &self.edges())
    }

    /// Joints as edges between the links they connect.
    pub fn edges(&self) -> Vec<(usize, usize)> {
        // Four-bar: crank pivot, crank–coupler, coupler–rocker, rocker pivot.
        let mut e = vec![(1, 0), (2, 1), (2, 3), (3, 0)];
        for (d, spec) in self.dyads.iter().enumerate() {
            let (f, s) = (4 + 2 * d, 5 + 2 * d);
            e.push((f, spec.first_on));
            e.push((f, s));
            e.push((s, spec.second_on));
        }
        e
    }
}

/// Types of the successive-output family with `outputs` angular outputs (≥ 1).
/// Names: `S` plus, per added dyad, the letter of the link its far joint sits on
/// (links lettered A ground, B crank, C coupler, D output link 1, then two letters per
/// dyad: its output link, its other link). `SA`, `SB`, `SC` are the thesis's a₀, b₀, c₀.
pub fn successive(outputs: usize) -> Vec<LinkageType> {
    let mut found = Vec::new();
    let outputs = outputs.max(1);
    let mut dyads = Vec::new();
    successive_rec(outputs, 1, &mut dyads, &mut String::from("S"), &mut found);
    found
}

fn link_letter(i: usize) -> char {
    (b'A' + i as u8) as char
}

fn successive_rec(outputs: usize, k: usize, dyads: &mut Vec<DyadSpec>, name: &mut String, out: &mut Vec<LinkageType>) {
    if k == outputs {
        let letters = &name[1..];
        out.push(LinkageType {
            name: name.clone(),
            thesis_name: None,
            family: Family::Successive,
            outputs,
            dyads: dyads.clone(),
            description: if letters.is_empty() {
                "driving four-bar alone: one output".into()
            } else {
                format!(
                    "{outputs} outputs; dyad far joints on links {}",
                    letters.chars().map(String::from).collect::<Vec<_>>().join(", ")
                )
            },
            in_thesis_count: true,
        });
        return;
    }
    let links = 4 + 2 * dyads.len();
    // Output link k: the rocker for k = 1, else the first link of dyad k − 1.
    let out_k = if k == 1 { 3 } else { 4 + 2 * (k - 2) };
    for target in (0..links).filter(|&l| l != out_k) {
        dyads.push(DyadSpec {
            first_on: out_k,
            second_on: target,
            solved_first: true,
            output: Some(k + 1),
        });
        name.push(link_letter(target));
        successive_rec(outputs, k + 1, dyads, name, out);
        name.pop();
        dyads.pop();
    }
}

/// Leg link letters for type names: G ground, C crank, U coupler, T thigh.
const LEG_LETTERS: [char; 4] = ['G', 'C', 'U', 'T'];

/// The leg family (thesis Fig. 4.6), complete: the knee dyad K–J–X on ground, crank or
/// coupler (`KG`, `KC`, `KU`), and one auxiliary dyad between two earlier links X, Y
/// with the knee dyad on the auxiliary link at X (`KXY`, X ≠ Y among G, C, U, T).
/// The thesis's type D is `KCG`.
pub fn leg_family() -> Vec<LinkageType> {
    let mut types = Vec::new();
    let names = ["ground", "crank", "coupler", "thigh"];
    let _ = &names;
    // The thesis lists its one-loop types A, B, C without drawings. B is the knee dyad
    // on the crank: its Table 4.3 values give J = 0.169 as KC12 here and nothing close
    // as any other type. A and C follow the thesis's own option order (base, crank,
    // coupler, §3.2.2); their Table 4.3 values fit best as KG12 and KU12 but poorly
    // (J ≈ 1.2 and 1.5), so their letters rest on that order.
    let one_loop = [
        (
            "A",
            "knee dyad between the thigh and the ground (thesis A, by its option order)",
        ),
        (
            "B",
            "knee dyad between the thigh and the crank (thesis B: its Table 4.3 values fit, J = 0.169)",
        ),
        (
            "C",
            "knee dyad between the thigh and the coupler (thesis C, by its option order)",
        ),
    ];
    for (x, (letter, description)) in one_loop.iter().enumerate() {
        types.push(LinkageType {
            name: format!("K{}", LEG_LETTERS[x]),
            thesis_name: Some((*letter).to_string()),
            family: Family::Leg,
            outputs: 2,
            dyads: vec![knee_dyad(x)],
            description: (*description).to_string(),
            in_thesis_count: true,
        });
    }
    for x in 0..4 {
        for y in (0..4).filter(|&y| y != x) {
            let thesis = match (x, y) {
                (1, 0) => Some("D".to_string()),
                _ => None,
            };
            types.push(LinkageType {
                name: format!("K{}{}", LEG_LETTERS[x], LEG_LETTERS[y]),
                thesis_name: thesis,
                family: Family::Leg,
                outputs: 2,
                dyads: vec![
                    DyadSpec {
                        first_on: x,
                        second_on: y,
                        solved_first: true,
                        output: None,
                    },
                    knee_dyad(4),
                ],
                description: format!(
                    "auxiliary dyad between the {} and the {}; knee dyad on its link at the {}{}",
                    names[x],
                    names[y],
                    names[x],
                    match (x, y) {
                        (1, 0) => " (thesis D: auxiliary dyad D–E–G on crank and ground, knee dyad on DEI)",
                        (0, 1) => " (taken as the thesis's E: the other moving link of the same auxiliary four-bar)",
                        _ => "",
                    }
                ),
                // The thesis's two-loop types are taken as the auxiliary four-bar on
                // crank and ground, the knee on either of its moving links (D and E).
                in_thesis_count: matches!((x, y), (1, 0) | (0, 1)),
            });
        }
    }
    types
}

fn knee_dyad(on: usize) -> DyadSpec {
    DyadSpec {
        first_on: on,
        second_on: 3,
        solved_first: false,
        output: Some(2),
    }
}

/// The leg's driving four-bar alone (hip only): step one of the thesis's design
/// procedure (Fig. 3.5, Table 4.2). Its parameters carry the same names (l1–l4, α1, β)
/// as in every leg type, so its result seeds the knee candidates.
pub fn leg_fourbar() -> LinkageType {
    LinkageType {
        name: "K".into(),
        thesis_name: None,
        family: Family::Leg,
        outputs: 1,
        dyads: Vec::new(),
        description: "driving four-bar of the leg: crank, coupler and thigh (hip only)".into(),
        in_thesis_count: false,
    }
}

/// Every enumerated type of both families up to `max_outputs` successive outputs.
pub fn all_types(max_outputs: usize) -> Vec<LinkageType> {
    let mut t = leg_family();
    for n in 1..=max_outputs {
        t.extend(successive(n));
    }
    t
}

/// Finds a type by stable or thesis name (e.g. `KCG` or `D`).
pub fn find_type(name: &str) -> Result<LinkageType, TypeError> {
    // Successive types up to 5 outputs (945 types); longer names are not enumerated.
    let outputs = if name.starts_with('S') && name.len() <= 5 {
        name.len().max(1)
    } else {
        0
    };
    let mut pool = leg_family();
    if outputs > 0 {
        pool.extend(successive(outputs));
    }
    pool.into_iter()
        .find(|t| t.name == name || t.thesis_name.as_deref() == Some(name))
        .ok_or_else(|| TypeError::UnknownType(name.into()))
}

/// Splits a design code like `D112` into its type and compiles it.
pub fn parse_design(code: &str) -> Result<(LinkageType, Linkage), TypeError> {
    let split = code.find(|c: char| c.is_ascii_digit()).unwrap_or(code.len());
    let (name, digits) = code.split_at(split);
    let t = find_type(name)?;
    let lk = t.design(digits)?;
    Ok((t, lk))
}

/// Removes types whose coloured link graphs are isomorphic to an earlier one; returns
/// the kept types and the number removed.
pub fn dedup_isomorphic(types: Vec<LinkageType>) -> (Vec<LinkageType>, usize) {
    let mut seen: Vec<Vec<u8>> = Vec::new();
    let mut kept = Vec::new();
    let mut removed = 0;
    for t in types {
        let f = t.canonical_form();
        if seen.contains(&f) {
            removed += 1;
        } else {
            seen.push(f);
            kept.push(t);
        }
    }
    (kept, removed)
}

/// Canonical form of a link graph (`roles[i]` colours vertex i; `edges` are joints):
/// the lexicographically smallest adjacency matrix over all vertex orders that keep the
/// coloured vertices (ground, crank, outputs) in colour order. Equal forms ⟺
/// colour-preserving isomorphic graphs (exhaustive over the uncoloured vertices, which
/// number at most a handful here).
pub fn canonical_graph_form(roles: &[Role], edges: &[(usize, usize)]) -> Vec<u8> {
    let n = roles.len();
    let colour = |r: Role| match r {
        Role::Ground => 0,
        Role::Crank => 1,
        Role::Output(k) => 1 + k,
        Role::Coupler | Role::Auxiliary => usize::MAX,
    };
    let mut fixed: Vec<usize> = (0..n).filter(|&i| colour(roles[i]) != usize::MAX).collect();
    fixed.sort_by_key(|&i| colour(roles[i]));
    let free: Vec<usize> = (0..n).filter(|&i| colour(roles[i]) == usize::MAX).collect();
    let mut adj = vec![vec![0u8; n]; n];
    for &(a, b) in edges {
        adj[a][b] += 1;
        adj[b][a] += 1;
    }
    let mut best: Option<Vec<u8>> = None;
    let mut perm = free.clone();
    permute(&mut perm, 0, &mut |p| {
        let order: Vec<usize> = fixed.iter().chain(p.iter()).copied().collect();
        let mut form: Vec<u8> = fixed.iter().map(|&i| colour(roles[i]) as u8).collect();
        form.push(u8::MAX);
        for &a in &order {
            for &b in &order {
                form.push(adj[a][b]);
            }
        }
        if best.as_ref().is_none_or(|b| form < *b) {
            best = Some(form);
        }
    });
    best.unwrap_or_default()
}

fn permute(v: &mut Vec<usize>, k: usize, f: &mut impl FnMut(&[usize])) {
    if k == v.len() {
        f(v);
        return;
    }
    for i in k..v.len() {
        v.swap(k, i);
        permute(v, k + 1, f);
        v.swap(k, i);
    }
}

// ---- Compiling a type into a linkage ----

#[derive(Clone, Copy, PartialEq)]
enum AngleGroup {
    Ground,
    Point,
    Offset,
}

/// A parameter in the making: lengths are numbered in creation (loop) order, angles by
/// group (ground directions, then points on links, then output offsets), β last.
struct Slot {
    unit: Unit,
    group: AngleGroup,
    meaning: String,
    bounds: (f64, f64),
    fixed: bool,
}

enum Plan {
    GroundFixed {
        joint: usize,
    },
    GroundPolar {
        joint: usize,
        length: usize,
        angle: usize,
    },
    Crank {
        tip: usize,
        length: usize,
    },
    Point {
        joint: usize,
        link: usize,
        origin: usize,
        reference: (usize, usize),
        length: usize,
        angle: Option<usize>,
    },
    Dyad {
        first: usize,
        joint: usize,
        second: usize,
        fl: usize,
        sl: usize,
        a: usize,
        b: usize,
        solved_first: bool,
    },
}

/// The linkage being laid out: joints, parameter slots and solve plans.
struct Layout {
    leg: bool,
    joints: Vec<String>,
    slots: Vec<Slot>,
    grounds: Vec<Plan>,
    steps: Vec<Plan>,
    /// Joint lists of the links, by link index (0 = ground, unused).
    link_joints: Vec<Vec<usize>>,
    frames: Vec<(usize, usize)>,
    letters: Box<dyn Iterator<Item = String>>,
    /// Hip pivot and four-bar middle joint (leg family: H, C).
    pivot: usize,
    c: usize,
}

impl Layout {
    fn joint(&mut self, name: Option<&str>) -> usize {
        let n = match name {
            Some(s) => s.to_string(),
            None => self.letters.next().unwrap_or_else(|| format!("P{}", self.joints.len())),
        };
        self.joints.push(n);
        self.joints.len() - 1
    }

    fn slot(&mut self, unit: Unit, group: AngleGroup, meaning: String, bounds: (f64, f64)) -> usize {
        self.slots.push(Slot {
            unit,
            group,
            meaning,
            bounds,
            fixed: false,
        });
        self.slots.len() - 1
    }

    fn len(&mut self, meaning: String) -> usize {
        self.slot(Unit::Millimetre, AngleGroup::Point, meaning, LENGTH_BOUNDS_MM)
    }

    /// A new joint on `link` for a dyad to sit on; `knee` makes the thigh's knee point.
    fn attach(&mut self, link: usize, knee: bool) -> usize {
        if knee {
            let k = self.joint(Some("K"));
            let l = self.len("thigh HK, measured on the user".into());
            self.slots[l].bounds = (THIGH_MM, THIGH_MM);
            self.slots[l].fixed = true;
            self.link_joints[3].push(k);
            self.steps.push(Plan::Point {
                joint: k,
                link: 3,
                origin: self.pivot,
                reference: (self.c, self.pivot),
                length: l,
                angle: None,
            });
            return k;
        }
        let j = self.joint(None);
        let name = self.joints[j].clone();
        if link == 0 {
            let l = self.len(format!("ground A{name}"));
            let bounds = if self.leg { (-FRAC_PI_2, FRAC_PI_2) } else { (0.0, TAU) };
            let ang = self.slot(
                Unit::Radian,
                AngleGroup::Ground,
                format!("direction of ground pivot {name} from A"),
                bounds,
            );
            self.grounds.push(Plan::GroundPolar {
                joint: j,
                length: l,
                angle: ang,
            });
            return j;
        }
        let (o, r) = self.frames[link];
        let (on, rn) = (self.joints[o].clone(), self.joints[r].clone());
        let l = self.len(format!("{on}{name} on link {{{link}}}"));
        let bounds = if self.leg && link == 1 {
            (FRAC_PI_2, TAU)
        } else {
            (0.0, TAU)
        };
        let ang = self.slot(
            Unit::Radian,
            AngleGroup::Point,
            format!("angle of {on}{name} from {on}{rn} on link {{{link}}}"),
            bounds,
        );
        self.link_joints[link].push(j);
        self.steps.push(Plan::Point {
            joint: j,
            link,
            origin: o,
            reference: (o, r),
            length: l,
            angle: Some(ang),
        });
        j
    }
}

fn compile(t: &LinkageType) -> Result<Linkage, ModelError> {
    let leg = t.family == Family::Leg;
    let nl = 4 + 2 * t.dyads.len();
    let mut lay = Layout {
        leg,
        joints: Vec::new(),
        slots: Vec::new(),
        grounds: Vec::new(),
        steps: Vec::new(),
        link_joints: vec![Vec::new(); nl],
        frames: vec![(0, 0); nl],
        letters: Box::new(letter_pool(leg)),
        pivot: 0,
        c: 0,
    };
    let full_turn = (0.0, TAU);

    // Driving four-bar: leg A, H, B (crank tip), C; successive A, B (rocker pivot), D, C.
    let (pivot_name, tip_name) = if leg { ("H", "B") } else { ("B", "D") };
    let a = lay.joint(Some("A"));
    let pivot = lay.joint(Some(pivot_name));
    let tip = lay.joint(Some(tip_name));
    let c = lay.joint(Some("C"));
    lay.pivot = pivot;
    lay.c = c;
    let crank_len = lay.len(format!("crank A{tip_name}"));
    let coupler_len = lay.len(format!("coupler {tip_name}C"));
    let rocker_len = lay.len(if leg {
        format!("thigh arm C{pivot_name}")
    } else {
        format!("rocker C{pivot_name}")
    });
    let ground_len = lay.len(format!("ground A{pivot_name}"));
    let ground_dir = lay.slot(
        Unit::Radian,
        AngleGroup::Ground,
        format!("direction of ground pivot {pivot_name} from A"),
        full_turn,
    );
    lay.grounds.push(Plan::GroundFixed { joint: a });
    lay.grounds.push(Plan::GroundPolar {
        joint: pivot,
        length: ground_len,
        angle: ground_dir,
    });
    lay.link_joints[1] = vec![a, tip];
    lay.link_joints[2] = vec![tip, c];
    lay.link_joints[3] = vec![c, pivot];
    lay.frames[1] = (a, tip);
    lay.frames[2] = (tip, c);
    lay.frames[3] = (pivot, c);
    lay.steps.push(Plan::Crank { tip, length: crank_len });
    lay.steps.push(Plan::Dyad {
        first: tip,
        joint: c,
        second: pivot,
        fl: 2,
        sl: 3,
        a: coupler_len,
        b: rocker_len,
        solved_first: false,
    });
    let mut knee_joint = None;
    let mut knee_middle = None;

    for (d, spec) in t.dyads.iter().enumerate() {
        let (fl, sl) = (4 + 2 * d, 5 + 2 * d);
        let is_knee = leg && spec.output == Some(2);
        let first = lay.attach(spec.first_on, false);
        let middle = lay.joint(None);
        let (f_name, m_name) = (lay.joints[first].clone(), lay.joints[middle].clone());
        let a_len = lay.len(format!("{f_name}{m_name} on link {{{fl}}}"));
        // The second link's length is declared before its far joint exists (loop
        // order); its meaning is filled in below.
        let b_len = lay.len(String::new());
        let second = lay.attach(spec.second_on, is_knee);
        lay.slots[b_len].meaning = format!("{}{m_name} on link {{{sl}}}", lay.joints[second]);
        lay.link_joints[fl] = vec![first, middle];
        lay.link_joints[sl] = vec![second, middle];
        lay.frames[fl] = (first, middle);
        lay.frames[sl] = (second, middle);
        lay.steps.push(Plan::Dyad {
            first,
            joint: middle,
            second,
            fl,
            sl,
            a: a_len,
            b: b_len,
            solved_first: spec.solved_first,
        });
        if is_knee {
            knee_joint = Some(second);
            knee_middle = Some(middle);
        }
    }
    let Layout {
        joints,
        mut slots,
        grounds,
        steps,
        link_joints,
        frames,
        ..
    } = lay;
    let slot = |slots: &mut Vec<Slot>, unit: Unit, group: AngleGroup, meaning: String, bounds: (f64, f64)| {
        slots.push(Slot {
            unit,
            group,
            meaning,
            bounds,
            fixed: false,
        });
        slots.len() - 1
    };

    // Output offsets.
    let mut output_slots = Vec::new();
    if leg {
        output_slots.push(None);
        if !t.dyads.is_empty() {
            let s = slot(
                &mut slots,
                Unit::Radian,
                AngleGroup::Offset,
                "angle of the shank from KJ (knee offset)".into(),
                full_turn,
            );
            output_slots.push(Some(s));
        }
    } else {
        for k in 1..=t.outputs {
            let s = slot(
                &mut slots,
                Unit::Radian,
                AngleGroup::Offset,
                format!("offset of output theta{k}"),
                full_turn,
            );
            output_slots.push(Some(s));
        }
    }
    let beta = slot(
        &mut slots,
        Unit::Radian,
        AngleGroup::Offset,
        "crank angle at 0 % of the gait cycle".into(),
        full_turn,
    );

    // Names: lengths l1… in creation order; angles α1… by group; β.
    let link_name = |l: usize, link_joints: &[Vec<usize>]| -> String {
        let mut v: Vec<&str> = link_joints[l].iter().map(|&j| joints[j].as_str()).collect();
        v.sort_unstable();
        v.concat()
    };
    let mut names = vec![String::new(); slots.len()];
    let mut order: Vec<usize> = Vec::new();
    let mut n_len = 0;
    for (i, s) in slots.iter().enumerate() {
        if s.unit == Unit::Millimetre {
            n_len += 1;
            names[i] = format!("l{n_len}");
            order.push(i);
        }
    }
    let mut n_ang = 0;
    for g in [AngleGroup::Ground, AngleGroup::Point, AngleGroup::Offset] {
        for (i, s) in slots.iter().enumerate() {
            if s.unit == Unit::Radian && s.group == g && i != beta {
                n_ang += 1;
                names[i] = format!("alpha{n_ang}");
                order.push(i);
            }
        }
    }
    names[beta] = "beta".into();
    order.push(beta);

    let mut b = LinkageBuilder::new();
    for &i in &order {
        let s = &slots[i];
        let mut meaning = s.meaning.clone();
        for (l, _) in link_joints.iter().enumerate().skip(1) {
            meaning = meaning.replace(&format!("{{{l}}}"), &link_name(l, &link_joints));
        }
        b.param(&names[i], s.unit, &meaning, s.bounds, s.fixed)?;
    }
    for l in 1..link_joints.len() {
        let js: Vec<&str> = link_joints[l].iter().map(|&j| joints[j].as_str()).collect();
        b.link(&link_name(l, &link_joints), &js)?;
    }
    let lname = |l: usize| link_name(l, &link_joints);
    for p in grounds.iter().chain(steps.iter()) {
        match *p {
            Plan::GroundFixed { joint } => b.ground_fixed(&joints[joint], 0.0, 0.0)?,
            Plan::GroundPolar { joint, length, angle } => {
                b.ground_polar(&joints[joint], "A", &names[length], &names[angle])?
            }
            Plan::Crank { tip, length } => b.crank(&lname(1), "A", &joints[tip], &names[length], "beta")?,
            Plan::Point {
                joint,
                link,
                origin,
                reference,
                length,
                angle,
            } => b.point(
                &joints[joint],
                &lname(link),
                &joints[origin],
                (&joints[reference.0], &joints[reference.1]),
                &names[length],
                angle.map(|a| names[a].as_str()),
                0.0,
            )?,
            Plan::Dyad {
                first,
                joint,
                second,
                fl,
                sl,
                a,
                b: bl,
                solved_first,
            } => {
                // Configuration 1 everywhere: left of the other link's known joint →
                // the solved link's known joint.
                let branch = if solved_first { Branch::Right } else { Branch::Left };
                b.dyad(
                    &joints[first],
                    &joints[joint],
                    &joints[second],
                    &lname(fl),
                    &names[a],
                    &lname(sl),
                    &names[bl],
                    branch,
                )?;
                if solved_first {
                    b.dyad_solved_link(&joints[joint], DyadSide::First)?;
                }
            }
        }
    }
    if leg && t.dyads.is_empty() {
        // The driving four-bar alone: the hip from the thigh arm C→H (the thigh's
        // direction H→K).
        b.output(
            "hip",
            (joints[c].as_str(), joints[pivot].as_str()),
            None,
            FRAC_PI_2,
            &[],
        )?;
    } else if leg {
        let (k, m) = match (knee_joint, knee_middle) {
            (Some(k), Some(m)) => (k, m),
            _ => {
                return Err(ModelError::Invalid {
                    context: format!("type {}", t.name),
                    message: "a leg type needs a knee dyad".into(),
                });
            }
        };
        b.output(
            "hip",
            (joints[pivot].as_str(), joints[k].as_str()),
            None,
            FRAC_PI_2,
            &[],
        )?;
        let alpha = output_slots[1].map(|s| names[s].clone()).unwrap_or_default();
        b.output(
            "knee",
            (joints[k].as_str(), joints[pivot].as_str()),
            Some((joints[m].as_str(), joints[k].as_str())),
            0.0,
            &[(alpha.as_str(), -1.0)],
        )?;
    } else {
        // θ1: rocker vs ground; θk: output link k vs output link k−1, each + offset.
        let roles = t.links();
        let out_link = |k: usize| roles.iter().position(|r| *r == Role::Output(k)).unwrap_or(3);
        for k in 1..=t.outputs {
            let (o, r) = frames[out_link(k)];
            let rel = (k > 1).then(|| frames[out_link(k - 1)]);
            let off = output_slots[k - 1].map(|s| names[s].clone()).unwrap_or_default();
            b.output(
                &format!("theta{k}"),
                (&joints[o], &joints[r]),
                rel.map(|(p, q)| (joints[p].as_str(), joints[q].as_str())),
                0.0,
                &[(off.as_str(), 1.0)],
            )?;
        }
    }
    b.build()
}

/// Joint letters after the four-bar's: the thesis's D, E, G, I, J for type D (F is the
/// foot, H the hip, K the knee).
fn letter_pool(leg: bool) -> impl Iterator<Item = String> {
    let skip: &[char] = if leg {
        &['A', 'B', 'C', 'F', 'H', 'K']
    } else {
        &['A', 'B', 'C', 'D']
    };
    ('A'..='Z')
        .filter(move |c| !skip.contains(c))
        .map(String::from)
        .chain((1..).map(|i| format!("P{i}")))
}

// ---- Finding dimensions that assemble ----

/// Searches for parameter values (within the bounds) with which `linkage` assembles at
/// every one of `samples` crank positions with every dyad at least `margin_mm` from a
/// singularity. Builds random poses with a short crank and well-conditioned dyads on
/// the linkage's own branches, then reads the parameters off each pose
/// ([`Linkage::fit_pose`]). Deterministic for a seed; `None` after `tries` poses.
pub fn find_assembling_values(
    linkage: &Linkage,
    seed: u64,
    tries: usize,
    samples: usize,
    margin_mm: f64,
) -> Option<Vec<f64>> {
    search_assembling(linkage, seed, tries, samples, margin_mm, &COMPACT, 1)
        .into_iter()
        .next()
}

/// Dimensions for a schematic drawing: among assembling candidates (see
/// [`find_assembling_values`]), the one whose joints are spread out most evenly (the
/// largest smallest distance between two joints, relative to the drawing's size).
pub fn find_schematic_values(linkage: &Linkage, seed: u64) -> Option<Vec<f64>> {
    let found = search_assembling(linkage, seed, 20_000, 360, 3.0, &DRAWING, 40);
    let score = |v: &Vec<f64>| -> f64 {
        let Ok(p) = linkage.prepare(v) else { return 0.0 };
        let Ok(pos) = p.pose_at_phase(0.0) else { return 0.0 };
        let mut min_d = f64::INFINITY;
        let mut extent: f64 = 0.0;
        for (i, a) in pos.iter().enumerate() {
            for b in &pos[i + 1..] {
                let d = (*a - *b).norm();
                min_d = min_d.min(d);
                extent = extent.max(d);
            }
        }
        if extent > 0.0 { min_d / extent } else { 0.0 }
    };
    found.into_iter().max_by(|a, b| score(a).total_cmp(&score(b)))
}

/// Random poses with a short crank: they assemble easily.
const COMPACT: PoseRanges = PoseRanges {
    crank: (15.0, 35.0),
    ground: (90.0, 260.0),
    point: (50.0, 160.0),
    length: LENGTH_BOUNDS_MM,
};
/// A longer crank and spread-out joints, for drawings.
const DRAWING: PoseRanges = PoseRanges {
    crank: (35.0, 70.0),
    ground: (140.0, 300.0),
    point: (80.0, 180.0),
    length: LENGTH_BOUNDS_MM,
};

fn search_assembling(
    linkage: &Linkage,
    seed: u64,
    tries: usize,
    samples: usize,
    margin_mm: f64,
    ranges: &PoseRanges,
    wanted: usize,
) -> Vec<Vec<f64>> {
    let mut found = Vec::new();
    let mut rng = crate::rng::Rng::new(seed);
    let base: Vec<f64> = linkage
        .params
        .iter()
        .map(|p| if p.fixed { p.lower } else { 0.5 * (p.lower + p.upper) })
        .collect();
    'attempt: for _ in 0..tries {
        let mut sampler = PoseSampler {
            lk: linkage,
            rng: &mut rng,
            ranges,
            pose: vec![Vec2::ZERO; linkage.joints.len()],
        };
        if !linkage.steps.iter().all(|s| s.sample_pose(&mut sampler)) {
            continue 'attempt;
        }
        let pose = sampler.pose;
        let Ok((fitted, values)) = linkage.fit_pose(&pose, &base) else {
            continue;
        };
        if fitted.branch_code() != linkage.branch_code() {
            continue;
        }
        let in_bounds = linkage
            .params
            .iter()
            .zip(&values)
            .all(|(p, &v)| v >= p.lower - 1e-9 && v <= p.upper + 1e-9);
        if !in_bounds {
            continue;
        }
        let Ok(p) = linkage.prepare(&values) else { continue };
        // Groups that follow their mode by continuity (triads) must follow the same
        // mode at four times the resolution too: near a turning point a coarse sweep can
        // step onto another assembly and still come round. Their placement is costly,
        // so a 72-position sweep weeds out most candidates first.
        let multimode = linkage.steps.iter().any(|s| s.modes() > 2);
        if multimode && !closes_at_every(&p, 72) {
            continue;
        }
        let sw = sweep(&p, samples);
        if sw.assembles() && sw.min_margin_mm() >= margin_mm && (!multimode || sweep(&p, 4 * samples).assembles()) {
            found.push(values);
            if found.len() >= wanted {
                break;
            }
        }
    }
    found
}

/// True when the design closes at `n` evenly spaced crank positions, each followed from
/// the last, and comes back to its first pose after the turn; stops at the first failure.
fn closes_at_every(p: &crate::linkage::kinematics::Prepared<'_>, n: usize) -> bool {
    let mut pos = vec![Vec2::ZERO; p.linkage().joints.len()];
    for k in 0..=n {
        if p.positions_at(p.crank_angle(k as f64 / n as f64), &mut pos).is_err() {
            return false;
        }
    }
    let mut first = vec![Vec2::ZERO; pos.len()];
    p.positions_at(p.crank_angle(0.0), &mut first).is_ok()
        && pos
            .iter()
            .zip(&first)
            .all(|(a, b)| (*a - *b).norm() <= 1e-6 * (1.0 + a.norm()))
}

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
    let _ = PI;
    Ok(())
}

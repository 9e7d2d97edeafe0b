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
mod canonical;
mod check;
mod compile;
mod dimensions;

pub use canonical::*;
pub use check::*;
use compile::compile;
pub use dimensions::*;

use crate::linkage::model::{Linkage, ModelError};
use serde::Serialize;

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

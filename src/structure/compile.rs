//! Compiling a type into a linkage: the driving four-bar, then each dyad, with
//! parameters numbered in loop order as the thesis numbers them.

use super::*;
use crate::linkage::model::{Branch, DyadSide, Linkage, LinkageBuilder, ModelError, Unit};
use std::f64::consts::{FRAC_PI_2, TAU};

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

pub(super) fn compile(t: &LinkageType) -> Result<Linkage, ModelError> {
    let (lay, knee) = lay_out(t);
    let Layout {
        leg,
        joints,
        mut slots,
        grounds,
        steps,
        link_joints,
        frames,
        pivot,
        c,
        ..
    } = lay;
    let (output_slots, beta) = offset_slots(t, leg, &mut slots);
    let (names, order) = param_names(&slots, beta);
    let n = Named {
        joints: &joints,
        names: &names,
        link_joints: &link_joints,
    };
    let mut b = LinkageBuilder::new();
    for &i in &order {
        let s = &slots[i];
        let mut meaning = s.meaning.clone();
        for l in 1..link_joints.len() {
            meaning = meaning.replace(&format!("{{{l}}}"), &n.link(l));
        }
        b.param(&names[i], s.unit, &meaning, s.bounds, s.fixed)?;
    }
    for l in 1..link_joints.len() {
        let js: Vec<&str> = link_joints[l].iter().map(|&j| joints[j].as_str()).collect();
        b.link(&n.link(l), &js)?;
    }
    for p in grounds.iter().chain(steps.iter()) {
        place(&mut b, p, &n)?;
    }
    let outputs = Outputs {
        pivot,
        c,
        knee,
        frames: &frames,
        slots: &output_slots,
    };
    add_outputs(&mut b, t, &n, &outputs)?;
    b.build()
}

/// The knee joint K and the knee dyad's middle joint of a leg type.
type Knee = Option<(usize, usize)>;

/// The driving four-bar and every dyad laid out: joints, length slots, links, plans.
fn lay_out(t: &LinkageType) -> (Layout, Knee) {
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
    let mut knee = None;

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
            knee = Some((second, middle));
        }
    }
    (lay, knee)
}

/// Adds the output offsets (leg: the knee offset; successive: one per output) and β;
/// returns the offsets' slots by output and β's slot.
fn offset_slots(t: &LinkageType, leg: bool, slots: &mut Vec<Slot>) -> (Vec<Option<usize>>, usize) {
    let full_turn = (0.0, TAU);
    let mut slot = |meaning: String| {
        slots.push(Slot {
            unit: Unit::Radian,
            group: AngleGroup::Offset,
            meaning,
            bounds: full_turn,
            fixed: false,
        });
        slots.len() - 1
    };
    let mut output_slots = Vec::new();
    if leg {
        output_slots.push(None);
        if !t.dyads.is_empty() {
            output_slots.push(Some(slot("angle of the shank from KJ (knee offset)".into())));
        }
    } else {
        for k in 1..=t.outputs {
            output_slots.push(Some(slot(format!("offset of output theta{k}"))));
        }
    }
    let beta = slot("crank angle at 0 % of the gait cycle".into());
    (output_slots, beta)
}

/// Parameter names — lengths l1… in creation order, angles α1… by group, then β —
/// and the order the parameters are declared in.
fn param_names(slots: &[Slot], beta: usize) -> (Vec<String>, Vec<usize>) {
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
    (names, order)
}

/// The names a compiled type's plans refer to.
struct Named<'a> {
    joints: &'a [String],
    names: &'a [String],
    link_joints: &'a [Vec<usize>],
}

impl Named<'_> {
    /// A link's name: its joints' letters in order.
    fn link(&self, l: usize) -> String {
        let mut v: Vec<&str> = self.link_joints[l].iter().map(|&j| self.joints[j].as_str()).collect();
        v.sort_unstable();
        v.concat()
    }
}

/// One planned ground pivot or solve step, given to the builder.
fn place(b: &mut LinkageBuilder, p: &Plan, n: &Named<'_>) -> Result<(), ModelError> {
    let (joints, names) = (n.joints, n.names);
    let lname = |l: usize| n.link(l);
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
    Ok(())
}

/// Where a compiled type's outputs are measured.
struct Outputs<'a> {
    /// The hip pivot H and the four-bar's middle joint C.
    pivot: usize,
    c: usize,
    knee: Knee,
    frames: &'a [(usize, usize)],
    slots: &'a [Option<usize>],
}

/// The outputs: leg types the hip (and the knee); successive types θ1…θn.
fn add_outputs(b: &mut LinkageBuilder, t: &LinkageType, n: &Named<'_>, o: &Outputs<'_>) -> Result<(), ModelError> {
    let (joints, names, leg) = (n.joints, n.names, t.family == Family::Leg);
    let (pivot, c, frames, output_slots) = (o.pivot, o.c, o.frames, o.slots);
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
        let (k, m) = match o.knee {
            Some(km) => km,
            None => {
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
    Ok(())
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

//! Dynamics: mass model, inverse dynamics by Newton–Euler equations assembled from the
//! topology, motor energy and sizing, clutched torsional springs (CSMs) and their
//! global optimisation, and the thesis's pendulum-leg study (Chapters 4.4, 6, 7).
//!
//! Units: SI (m, kg, s, N, N·m) throughout; lengths from the kinematics (mm) are
//! converted here, once. Gravity 9.81 m/s² along −y.
//!
//! Inverse dynamics: Newton–Euler equations assembled from any topology (see
//! [`DynamicsPlan`]).

use crate::geom::Vec2;
use crate::linkage::kinematics::{KinematicsError, Motion, Prepared};
use crate::linkage::model::{Direction, JointId, LinkId, Linkage};
use serde::Serialize;
use std::f64::consts::TAU;

mod inverse;
pub mod predictive;
pub use inverse::{DynamicsPlan, inverse_dynamics};

/// The index of each named output of `lk`; an error names the first it lacks.
pub(crate) fn output_indices<'a>(
    lk: &Linkage,
    names: impl IntoIterator<Item = &'a str>,
) -> Result<Vec<usize>, DynamicsError> {
    names
        .into_iter()
        .map(|n| {
            lk.outputs
                .iter()
                .position(|o| o.name == n)
                .ok_or_else(|| DynamicsError::Settings(format!("no output `{n}` for a spring")))
        })
        .collect()
}

/// Gravitational acceleration (m/s²), along −y.
pub const GRAVITY: f64 = 9.81;
/// Duration (s) of the normal gait cycle (thesis: 1.074 s).
pub const NORMAL_CYCLE_S: f64 = 1.074;
/// Default speed: a quarter of normal walking, as the thesis's prototype.
pub const DEFAULT_SPEED_FRACTION: f64 = 0.25;
/// The speeds (fraction of normal walking) a study and the command line take: from a
/// hundredth of normal walking (a 107 s cycle) to twice it.
pub const SPEED_FRACTION_RANGE: (f64, f64) = (0.01, 2.0);

/// `Ok` for a speed fraction the dynamics can compute with: positive, with a finite
/// cycle time and a crank speed whose square is a normal number (a subnormal speed such
/// as 1e-320 would give an infinite cycle and NaN figures). Studies are held to the
/// narrower [`SPEED_FRACTION_RANGE`]; the library also takes quasi-static speeds.
pub fn check_speed_fraction(f: f64) -> Result<(), DynamicsError> {
    let omega = TAU * f / NORMAL_CYCLE_S;
    if f.is_finite() && f > 0.0 && (NORMAL_CYCLE_S / f).is_finite() && (omega * omega).is_normal() {
        Ok(())
    } else {
        Err(DynamicsError::Settings(format!(
            "speed fraction {} gives no finite cycle time and crank speed",
            crate::text::num(f)
        )))
    }
}

/// The thesis's switching sharpness (eq. 6.14), per second.
pub const THESIS_RELEASE_SHARPNESS: f64 = 300.0;

/// The thesis's Table 7.2 (type D link masses with thigh and shank included).
pub const THESIS_MASS_CSV: &str = include_str!("../../assets/link_mass_table7_2.csv");

/// Why dynamics cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// The mass model names a link or joint the linkage lacks.
    #[error("mass model: {0}")]
    MassModel(String),
    /// The linkage does not assemble somewhere in the cycle.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The equations are singular at an instant (the linkage is at a singularity).
    #[error("the equations of motion are singular at {percent:.1} % of the cycle", percent = phase * 100.0)]
    Singular {
        /// Gait phase.
        phase: f64,
    },
    /// A setting out of range.
    #[error("dynamics settings: {0}")]
    Settings(String),
    /// The computation was cancelled before it finished.
    #[error("cancelled")]
    Cancelled,
}

/// Where a mass element's centre of mass sits on its link: `r_m` from joint `from`, at
/// `gamma_rad` counter-clockwise from the direction `from → toward` (thesis Fig. 7.2).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComSpec {
    /// Joint the arm starts at.
    pub from: JointId,
    /// Joint giving the reference direction.
    pub toward: JointId,
    /// Arm length (m).
    pub r_m: f64,
    /// Arm angle from `from → toward` (rad).
    pub gamma_rad: f64,
}

/// A rigid mass carried by one link (a link's own mass, or a human segment on it).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MassElement {
    /// What it is, e.g. `link CHK` or `thigh`.
    pub name: String,
    /// The link carrying it.
    pub link: LinkId,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Moment of inertia about its own centre of mass (kg·m²).
    pub inertia_kgm2: f64,
    /// Its centre of mass.
    pub com: ComSpec,
}

/// The masses of a linkage (and of the user's leg segments on it).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MassModel {
    /// Elements, any number per link.
    pub elements: Vec<MassElement>,
}

/// The user, for the human-segment model (de Leva 1996 proportions).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Subject {
    /// Body mass (kg).
    pub body_mass_kg: f64,
    /// Shank length, knee to ankle (m).
    pub shank_length_m: f64,
    /// Measured thigh mass (kg), overriding the de Leva fraction of the body mass.
    pub thigh_kg: Option<f64>,
    /// Measured shank-and-foot mass (kg), overriding the de Leva fraction.
    pub shank_kg: Option<f64>,
}

impl Default for Subject {
    /// The thesis's subject: thigh 8.682 kg and shank 3.540 kg (Table 4.4), 60 kg
    /// (§6.3.1), shank 0.42 m (0.246 × 1.71 m).
    fn default() -> Self {
        Self {
            body_mass_kg: 60.0,
            shank_length_m: 0.246 * 1.71,
            thigh_kg: Some(8.682),
            shank_kg: Some(3.540),
        }
    }
}

impl Subject {
    /// A subject known only by body mass (de Leva fractions for the segments).
    pub fn of_body_mass(kg: f64) -> Subject {
        Subject {
            body_mass_kg: kg,
            thigh_kg: None,
            shank_kg: None,
            ..Subject::default()
        }
    }
}

/// de Leva (1996), male: segment mass fraction, COM from the proximal joint (fraction of
/// the segment length), radius of gyration about the COM (fraction of the length).
/// Shank including the foot (the thesis assumes no motion between them).
const THIGH: (f64, f64, f64) = (0.1416, 0.4095, 0.329);
const SHANK_FOOT: (f64, f64, f64) = (0.0433 + 0.0137, 0.4459, 0.255);

impl MassModel {
    /// Thesis Table 7.2 for a type-D linkage (links ABD, BC, CHK, DEI, EG, IJ and the
    /// shank JK(F)), which already include the user's thigh and shank. COM arms follow
    /// thesis eq. 7.3: from the link's first joint along its first side.
    pub fn thesis_d112(lk: &Linkage) -> Result<MassModel, DynamicsError> {
        // (table name, link name here, from, toward) per eq. 7.3.
        let map = [
            ("ABD", "ABD", "A", "B"),
            ("BC", "BC", "B", "C"),
            ("CHK", "CHK", "C", "H"),
            ("DEI", "DEI", "D", "E"),
            ("EG", "EG", "E", "G"),
            ("IJ", "IJ", "I", "J"),
            ("JKF", "JK", "J", "K"),
        ];
        let mut elements = Vec::new();
        for line in THESIS_MASS_CSV.lines().filter(|l| !l.starts_with('#')).skip(1) {
            let f: Vec<&str> = line.split(',').map(str::trim).collect();
            if f.len() < 6 {
                continue;
            }
            let Some(&(_, link, from, toward)) = map.iter().find(|m| m.0 == f[1]) else {
                continue;
            };
            let num = |i: usize| {
                f[i].parse::<f64>()
                    .map_err(|_| DynamicsError::MassModel(format!("bad number `{}` in Table 7.2", f[i])))
            };
            let id = |kind: &str, v: Option<usize>, n: &str| {
                v.ok_or_else(|| {
                    DynamicsError::MassModel(format!("the linkage has no {kind} `{n}` (Table 7.2 is for type D)"))
                })
            };
            elements.push(MassElement {
                name: format!("link {link}"),
                link: id("link", lk.link_id(link), link)?,
                mass_kg: num(2)?,
                inertia_kgm2: num(3)? * 1e-3,
                com: ComSpec {
                    from: id("joint", lk.joint_id(from), from)?,
                    toward: id("joint", lk.joint_id(toward), toward)?,
                    r_m: num(4)?,
                    gamma_rad: num(5)?,
                },
            });
        }
        if elements.len() != map.len() {
            return Err(DynamicsError::MassModel("Table 7.2 asset is incomplete".into()));
        }
        Ok(MassModel { elements })
    }

    /// Every link as a uniform bar or plate of `kg_per_m` along its joints (COM at the
    /// joints' centroid, inertia of its joints' spread), plus the user's thigh and shank
    /// (de Leva 1996) on the links that carry the `hip` and `knee` outputs, when the
    /// linkage has them. A coarse model; [`MassModel::of_material`] is the one the
    /// app and the command line use.
    pub fn estimate(
        lk: &Linkage,
        p: &Prepared<'_>,
        kg_per_m: f64,
        subject: Option<&Subject>,
    ) -> Result<MassModel, DynamicsError> {
        let pos = p.pose_at_phase(0.0)?;
        let mut elements = Vec::new();
        for (li, l) in lk.links.iter().enumerate() {
            let pts: Vec<Vec2> = l.joints.iter().map(|&j| 1e-3 * pos[j]).collect();
            let c = (1.0 / pts.len() as f64) * pts.iter().fold(Vec2::ZERO, |a, &b| a + b);
            // Length of the bar(s): the perimeter through the joints, halved for a
            // closed plate outline.
            let len: f64 = if pts.len() == 2 {
                (pts[1] - pts[0]).norm()
            } else {
                0.5 * (0..pts.len())
                    .map(|i| (pts[(i + 1) % pts.len()] - pts[i]).norm())
                    .sum::<f64>()
            };
            let m = kg_per_m * len;
            // A uniform bar: m·L²/12 = m·mean|q − c|²/3; a uniform triangular plate:
            // m·(a² + b² + c²)/36 = m·mean|q − c|²/4 (used for all plates).
            let spread = pts.iter().map(|q| (*q - c).norm2()).sum::<f64>() / pts.len() as f64;
            let inertia = m * spread / if pts.len() == 2 { 3.0 } else { 4.0 };
            elements.push(link_element(li, l, &pos, c, m, inertia));
        }
        if let Some(s) = subject {
            human_segments(lk, p, &pos, s, &mut elements)?;
        }
        Ok(MassModel { elements })
    }

    /// Links made of `material`: each link is the outline a workshop cuts — the convex
    /// hull of its joints offset by half the bar width (a stadium for a binary link, a
    /// rounded plate for a ternary one), of the material's thickness and density — so
    /// that masses, centres of mass and inertias follow the dimensions. Plus the
    /// subject's thigh and shank (de Leva 1996, or the thesis subject's measured
    /// masses) on the links that carry the `hip` and `knee` outputs.
    pub fn of_material(
        lk: &Linkage,
        p: &Prepared<'_>,
        material: &LinkMaterial,
        subject: Option<&Subject>,
    ) -> Result<MassModel, DynamicsError> {
        material.check()?;
        let pos = p.pose_at_phase(0.0)?;
        let r = 0.5e-3 * material.width_mm;
        let t = 1e-3 * material.thickness_mm;
        let mut elements = Vec::new();
        for (li, l) in lk.links.iter().enumerate() {
            let pts: Vec<Vec2> = l.joints.iter().map(|&j| 1e-3 * pos[j]).collect();
            let (area, perimeter, c, spread) = outline(&pts);
            // A convex outline offset by r: area A + P·r + π r² (Steiner's formula).
            let m = material.density_kg_m3 * t * (area + perimeter * r + std::f64::consts::PI * r * r);
            // Inertia about the centroid: the joints' spread (bar m·L²/12, plate about
            // m·mean|q − c|²/4) plus the width's share (a disc-like r²/2 term).
            let inertia = m * (spread + 0.5 * r * r);
            elements.push(link_element(li, l, &pos, c, m, inertia));
        }
        if let Some(s) = subject {
            human_segments(lk, p, &pos, s, &mut elements)?;
        }
        Ok(MassModel { elements })
    }

    /// Total mass (kg).
    pub fn total_kg(&self) -> f64 {
        self.elements.iter().map(|e| e.mass_kg).sum()
    }
}

/// Bar stock the links are cut from, for [`MassModel::of_material`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LinkMaterial {
    /// What it is, for reports (e.g. `aluminium 6061 flat bar`).
    pub name: String,
    /// Density (kg/m³).
    pub density_kg_m3: f64,
    /// Bar width, which is also the rim round a plate's joints (mm).
    pub width_mm: f64,
    /// Thickness (mm).
    pub thickness_mm: f64,
}

impl Default for LinkMaterial {
    /// Aluminium 6061 flat bar 20 × 5 mm (2700 kg/m³): 0.27 kg/m of straight bar, near
    /// the 0.23–0.28 kg/m of the thesis prototype's binary links (Table 7.2: BC, EG,
    /// IJ).
    fn default() -> Self {
        LinkMaterial {
            name: "aluminium 6061 flat bar".into(),
            density_kg_m3: 2700.0,
            width_mm: 20.0,
            thickness_mm: 5.0,
        }
    }
}

impl LinkMaterial {
    /// Checks the ranges; the message names the field.
    pub fn check(&self) -> Result<(), DynamicsError> {
        for (name, v, lo, hi) in [
            ("density (kg/m³)", self.density_kg_m3, 100.0, 25_000.0),
            ("width (mm)", self.width_mm, 1.0, 200.0),
            ("thickness (mm)", self.thickness_mm, 0.5, 100.0),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(DynamicsError::MassModel(format!(
                    "material {name} must be {lo}–{hi}, got {}",
                    crate::text::num(v)
                )));
            }
        }
        Ok(())
    }
}

/// Area (m²), perimeter (m), centroid and mean squared distance of the points from
/// the centroid (m²) of the convex hull of a link's joints (m): a segment for two
/// joints (area 0, perimeter twice its length), a polygon for more.
fn outline(pts: &[Vec2]) -> (f64, f64, Vec2, f64) {
    let hull = crate::linkage::geometry::hull(pts.to_vec());
    let n = hull.len();
    let mean = (1.0 / pts.len() as f64) * pts.iter().fold(Vec2::ZERO, |a, &b| a + b);
    if n < 3 {
        let len = if n == 2 { (hull[1] - hull[0]).norm() } else { 0.0 };
        // A uniform bar: mean squared distance L²/12.
        return (0.0, 2.0 * len, mean, len * len / 12.0);
    }
    let (mut a2, mut cx, mut cy, mut per) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        let (p, q) = (hull[i], hull[(i + 1) % n]);
        let cr = p.cross(q);
        a2 += cr;
        cx += (p.x + q.x) * cr;
        cy += (p.y + q.y) * cr;
        per += (q - p).norm();
    }
    let area = 0.5 * a2.abs();
    if !(area > 1e-12) {
        let len = 0.5 * per;
        return (0.0, per, mean, len * len / 12.0);
    }
    let c = Vec2::new(cx / (3.0 * a2), cy / (3.0 * a2));
    // A uniform triangle: its area's mean squared distance from the centroid is
    // (a² + b² + c²)/36, a quarter of its vertices' (a² + b² + c²)/9; used for plates.
    let spread = pts.iter().map(|q| (*q - c).norm2()).sum::<f64>() / pts.len() as f64;
    (area, per, c, 0.25 * spread)
}

/// The mass element of link `li` with its COM at `c` (m).
fn link_element(
    li: usize,
    l: &crate::linkage::model::LinkSpec,
    pos: &[Vec2],
    c: Vec2,
    m: f64,
    inertia: f64,
) -> MassElement {
    let (o, t) = l.frame;
    let arm = c - 1e-3 * pos[o];
    let dir = 1e-3 * (pos[t] - pos[o]);
    MassElement {
        name: format!("link {}", l.name),
        link: li,
        mass_kg: m,
        inertia_kgm2: inertia,
        com: ComSpec {
            from: o,
            toward: t,
            r_m: arm.norm(),
            gamma_rad: if arm.norm() > 0.0 {
                dir.cross(arm).atan2(dir.dot(arm))
            } else {
                0.0
            },
        },
    }
}

/// The subject's thigh and shank-and-foot on the links that carry the `hip` and
/// `knee` outputs (nothing when the linkage lacks either output).
fn human_segments(
    lk: &Linkage,
    p: &Prepared<'_>,
    pos: &[Vec2],
    s: &Subject,
    elements: &mut Vec<MassElement>,
) -> Result<(), DynamicsError> {
    let Some(leg) = lk.leg else { return Ok(()) };
    let (Some(kj), Some(shank), Some(knee_output)) = (leg.knee, leg.shank, leg.knee_output) else {
        return Ok(());
    };
    let (hj, thigh) = (leg.hip, leg.thigh);
    // The shank axis is measured from the knee along the knee output's reference.
    let Direction::Joints(jj, kk) = lk.outputs[knee_output].relative_to else {
        return Err(DynamicsError::MassModel(
            "the knee output is not measured from a link".into(),
        ));
    };
    let thigh_len = 1e-3 * (pos[kj] - pos[hj]).norm();
    let (fm, fc, fr) = THIGH;
    let m = s.thigh_kg.unwrap_or(fm * s.body_mass_kg);
    elements.push(MassElement {
        name: "thigh".into(),
        link: thigh,
        mass_kg: m,
        inertia_kgm2: m * (fr * thigh_len).powi(2),
        com: ComSpec {
            from: hj,
            toward: kj,
            r_m: fc * thigh_len,
            gamma_rad: 0.0,
        },
    });
    // The shank axis is at the knee offset from K→J (knee = 0 when thigh and shank are
    // aligned).
    let offset = p.output_offsets()[knee_output];
    let (fm, fc, fr) = SHANK_FOOT;
    let m = s.shank_kg.unwrap_or(fm * s.body_mass_kg);
    let l = s.shank_length_m;
    elements.push(MassElement {
        name: "shank and foot".into(),
        link: shank,
        mass_kg: m,
        inertia_kgm2: m * (fr * l).powi(2),
        com: ComSpec {
            from: kk,
            toward: jj,
            r_m: fc * l,
            gamma_rad: -offset,
        },
    });
    Ok(())
}

/// How a torsional spring engages.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Engagement {
    /// Always on: torque −k·(θ − θ_rest).
    Unclutched {
        /// Rest angle (rad).
        rest_rad: f64,
    },
    /// Clutched: on in each window [t_on, t_off] (fractions of the cycle; a window may
    /// wrap past the cycle's end), storing from the angle at engagement.
    Clutched {
        /// Engagement windows.
        windows: Vec<(f64, f64)>,
        /// Release: `Some(s)` smooths switching off as 1/(1 + e^{s·(t − t_off)}) with t in
        /// seconds (thesis eq. 6.14, s = 300/s); `None` is an exact step.
        smooth_per_s: Option<f64>,
    },
}

/// A torsional spring acting across a named output angle (`hip`: ground–thigh,
/// `knee`: thigh–shank).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spring {
    /// The output it spans.
    pub output: String,
    /// Stiffness: N·m/rad for a torsional spring, N/m for a linear one.
    pub k_nm_per_rad: f64,
    /// When it acts.
    pub engagement: Engagement,
    /// Torsional, or a linear extension spring on a strap-on frame.
    pub geometry: SpringGeometry,
}

/// How a spring turns the joint angle into torque.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum SpringGeometry {
    /// Torque −k·Δθ.
    Torsional,
    /// An extension spring between points at `r1_m` and `r2_m` from the joint on the
    /// two segments (thesis Chapter 5, Fig. 5.1): its length is
    /// d(θ) = √(r1² + r2² − 2·r1·r2·cos(c0 + sense·θ)) (the thesis's eqs. 5.3–5.5 with
    /// their missing square root); it pulls only while stretched beyond its length at
    /// engagement, with torque −k·Δl·dd/dθ.
    Linear {
        /// Arm on the proximal segment (m).
        r1_m: f64,
        /// Arm on the distal segment (m).
        r2_m: f64,
        /// Angle offset (rad).
        c0_rad: f64,
        /// +1 or −1: how the joint angle opens the spring's angle.
        sense: f64,
    },
}

impl SpringGeometry {
    /// Thesis Table 5.1 hip spring: l1 = 172.62 mm, l2 = 244.00 mm, α1 = 1.40,
    /// α2 = 0.36 (eq. 5.5: cos(π − θ_hip − α1 − α2)).
    pub const THESIS_HIP: SpringGeometry = SpringGeometry::Linear {
        r1_m: 0.17262,
        r2_m: 0.244,
        c0_rad: std::f64::consts::PI - 1.40 - 0.36,
        sense: -1.0,
    };
    /// Thesis Table 5.1 knee spring: l3 = 242.00 mm, l4 = 150.91 mm, α3 = 0.51,
    /// α4 = 0.58 (eq. 5.4: cos(π + θ_knee − α3 − α4)).
    pub const THESIS_KNEE: SpringGeometry = SpringGeometry::Linear {
        r1_m: 0.242,
        r2_m: 0.15091,
        c0_rad: std::f64::consts::PI - 0.51 - 0.58,
        sense: 1.0,
    };

    /// Spring length (m) at joint angle θ (linear springs; θ itself for torsional).
    pub fn length(&self, theta: f64) -> f64 {
        match *self {
            SpringGeometry::Torsional => theta,
            SpringGeometry::Linear {
                r1_m,
                r2_m,
                c0_rad,
                sense,
            } => (r1_m * r1_m + r2_m * r2_m - 2.0 * r1_m * r2_m * (c0_rad + sense * theta).cos())
                .max(0.0)
                .sqrt(),
        }
    }

    /// Torque per unit stiffness at θ for a spring engaged at θ_ref.
    pub fn unit_torque(&self, theta: f64, theta_ref: f64) -> f64 {
        match *self {
            SpringGeometry::Torsional => -(theta - theta_ref),
            SpringGeometry::Linear {
                r1_m,
                r2_m,
                c0_rad,
                sense,
            } => {
                let d = self.length(theta);
                let stretch = (d - self.length(theta_ref)).max(0.0);
                if d <= 0.0 || stretch == 0.0 {
                    return 0.0;
                }
                let dd = r1_m * r2_m * sense * (c0_rad + sense * theta).sin() / d;
                -stretch * dd
            }
        }
    }
}

/// Joint friction, the same at every revolute pair (default: none).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Friction {
    /// Viscous torque per relative angular speed (N·m·s/rad).
    pub viscous_nms: f64,
    /// Coulomb torque magnitude (N·m), smoothed near zero speed.
    pub coulomb_nm: f64,
}

/// The crank's motion over one cycle.
#[derive(Clone, Debug, PartialEq)]
pub enum CrankMotion {
    /// Constant speed at this fraction of normal walking (cycle T/f).
    Constant {
        /// Speed fraction f.
        speed_fraction: f64,
    },
    /// Any prescribed motion: crank angle (rad), speed (rad/s) and acceleration
    /// (rad/s²) at each sample; `period_s` is the cycle's duration.
    Prescribed {
        /// Cycle duration (s).
        period_s: f64,
        /// (φ, φ̇, φ̈) at times k·period/n.
        samples: Vec<(f64, f64, f64)>,
    },
}

/// Dynamics settings.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicsSettings {
    /// The crank's motion.
    pub crank: CrankMotion,
    /// Samples per cycle (for constant speed).
    pub samples: usize,
    /// Springs.
    pub springs: Vec<Spring>,
    /// Joint friction.
    pub friction: Friction,
}

impl Default for DynamicsSettings {
    fn default() -> Self {
        Self {
            crank: CrankMotion::Constant {
                speed_fraction: DEFAULT_SPEED_FRACTION,
            },
            samples: 720,
            springs: Vec::new(),
            friction: Friction::default(),
        }
    }
}

/// One instant of an inverse-dynamics cycle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DynSample {
    /// Time (s) from the cycle's start.
    pub time_s: f64,
    /// Gait phase.
    pub phase: f64,
    /// Crank angle (rad).
    pub crank_rad: f64,
    /// Crank speed (rad/s).
    pub crank_speed: f64,
    /// Motor torque on the crank (N·m).
    pub torque_nm: f64,
    /// Motor power τ·ω (W).
    pub power_w: f64,
    /// Kinetic energy (J).
    pub kinetic_j: f64,
    /// Gravitational potential energy (J), zero at y = 0.
    pub potential_j: f64,
    /// Power the springs put into the linkage (W).
    pub spring_power_w: f64,
    /// Power lost in joint friction (W, ≥ 0).
    pub friction_power_w: f64,
    /// Torque of each spring (N·m), in spring order.
    pub spring_torque_nm: Vec<f64>,
    /// Reaction force at each revolute pair (N): on the pair's second body from its
    /// first, in [`Cycle::pairs`] order.
    pub reactions_n: Vec<Vec2>,
}

/// Result of one inverse-dynamics cycle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Cycle {
    /// Cycle duration (s).
    pub period_s: f64,
    /// Revolute pairs: (joint, first body, second body); body `None` is the ground.
    pub pairs: Vec<(String, Option<String>, Option<String>)>,
    /// The samples, evenly spaced in time.
    pub samples: Vec<DynSample>,
}

/// Energy and sizing figures of a cycle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sizing {
    /// Motor mechanical energy per cycle ∫|τ·ω| dt (J).
    pub energy_j: f64,
    /// Net motor work ∫τ·ω dt (J).
    pub net_work_j: f64,
    /// Peak |torque| (N·m).
    pub peak_torque_nm: f64,
    /// RMS torque (N·m).
    pub rms_torque_nm: f64,
    /// Peak |power| (W).
    pub peak_power_w: f64,
    /// Mean crank speed (RPM).
    pub crank_rpm: f64,
    /// Cycle duration (s).
    pub period_s: f64,
}

impl Cycle {
    /// Energy and sizing figures (trapezoid rule over the periodic samples).
    pub fn sizing(&self) -> Sizing {
        let n = self.samples.len().max(1);
        let dt = self.period_s / n as f64;
        let energy: f64 = self.samples.iter().map(|s| s.power_w.abs()).sum::<f64>() * dt;
        let net: f64 = self.samples.iter().map(|s| s.power_w).sum::<f64>() * dt;
        Sizing {
            energy_j: energy,
            net_work_j: net,
            peak_torque_nm: self.samples.iter().map(|s| s.torque_nm.abs()).fold(0.0, f64::max),
            rms_torque_nm: (self.samples.iter().map(|s| s.torque_nm * s.torque_nm).sum::<f64>() / n as f64).sqrt(),
            peak_power_w: self.samples.iter().map(|s| s.power_w.abs()).fold(0.0, f64::max),
            crank_rpm: 60.0 / self.period_s,
            period_s: self.period_s,
        }
    }

    /// Hours a battery of `capacity_wh` lasts, with a drivetrain of `efficiency`
    /// (0–1] that cannot recover energy (motor energy per cycle / efficiency).
    pub fn battery_hours(&self, capacity_wh: f64, efficiency: f64) -> Option<f64> {
        let s = self.sizing();
        if !(efficiency > 0.0 && efficiency <= 1.0 && capacity_wh > 0.0) || s.energy_j <= 0.0 {
            return None;
        }
        let watts = s.energy_j / efficiency / s.period_s;
        Some(capacity_wh / watts)
    }
}

/// Crank angle (rad), speed (rad/s) and acceleration (rad/s²).
type CrankState = (f64, f64, f64);

/// Crank angle, speed and acceleration at each sample.
fn crank_samples(p: &Prepared<'_>, crank: &CrankMotion, n: usize) -> Result<(f64, Vec<CrankState>), DynamicsError> {
    match crank {
        CrankMotion::Constant { speed_fraction } => {
            check_speed_fraction(*speed_fraction)?;
            let period = NORMAL_CYCLE_S / speed_fraction;
            // Clockwise crank: φ = β − 2π·t/T.
            let omega = -TAU / period;
            Ok((
                period,
                (0..n)
                    .map(|k| (p.crank_angle(k as f64 / n as f64), omega, 0.0))
                    .collect(),
            ))
        }
        CrankMotion::Prescribed { period_s, samples } => {
            if !(period_s.is_finite() && *period_s > 0.0) || samples.is_empty() {
                return Err(DynamicsError::Settings(
                    "a prescribed crank motion needs a positive period and samples".into(),
                ));
            }
            Ok((*period_s, samples.clone()))
        }
    }
}

/// Per-sample output angles, unwrapped through the cycle, and their rates.
struct OutputTrack {
    angle: Vec<Vec<f64>>,
    rate: Vec<Vec<f64>>,
}

/// Spring torques (N·m) at every sample, from the output angle histories.
fn spring_torques(springs: &[Spring], out_index: &[usize], track: &OutputTrack, period: f64) -> Vec<Vec<f64>> {
    let n = track.angle.len();
    springs
        .iter()
        .zip(out_index)
        .map(|(s, &oi)| {
            let theta: Vec<f64> = (0..n).map(|k| track.angle[k][oi]).collect();
            spring_torque_series(s, &theta, period)
        })
        .collect()
}

/// Torque (N·m, in the output's positive sense) of spring `s` at each of `theta.len()`
/// evenly spaced instants of a cycle of `period` seconds.
pub fn spring_torque_series(s: &Spring, theta: &[f64], period: f64) -> Vec<f64> {
    (0..theta.len())
        .map(|k| spring_torque_at(s, theta, period, k))
        .collect()
}

/// [`spring_torque_series`] at sample `k` only.
pub fn spring_torque_at(s: &Spring, theta: &[f64], period: f64, k: usize) -> f64 {
    let n = theta.len();
    match &s.engagement {
        Engagement::Unclutched { rest_rad } => s.k_nm_per_rad * s.geometry.unit_torque(theta[k], *rest_rad),
        Engagement::Clutched { windows, smooth_per_s } => {
            let mut tau = 0.0;
            let t = k as f64 / n as f64;
            for &(on, off) in windows {
                let len = (off - on).rem_euclid(1.0);
                let k_on = ((on.rem_euclid(1.0)) * n as f64).round() as usize % n.max(1);
                // Time since engagement, within [0, 1).
                let since = (t - on).rem_euclid(1.0);
                let gate = match smooth_per_s {
                    // On from t_on; released by the sigmoid around t_off (eq. 6.14).
                    Some(sharp) => {
                        if since > len + 0.5 * (1.0 - len) {
                            0.0
                        } else {
                            1.0 / (1.0 + (sharp * period * (since - len)).exp())
                        }
                    }
                    None => {
                        if since < len {
                            1.0
                        } else {
                            0.0
                        }
                    }
                };
                if gate > 0.0 {
                    // Stored from the angle at engagement. The angle history is periodic,
                    // so a window that wraps past the cycle's end measures its deflection
                    // the same way.
                    tau += s.k_nm_per_rad * s.geometry.unit_torque(theta[k], theta[k_on]) * gate;
                }
            }
            tau
        }
    }
}

// ---- Spring optimisation ----

/// Motor torque with springs, decomposed for fast spring studies: with the motion
/// prescribed, τ(t) = τ₀(t) − Σ_s T_s(t)·θ̇_s(t)/ω(t) exactly (power balance: nothing else
/// in the equations depends on the springs), so a spring set is scored in O(samples).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpringStudy {
    /// Cycle duration (s).
    pub period_s: f64,
    /// Crank (or driven joint) speed at each sample (rad/s).
    pub omega: Vec<f64>,
    /// Motor torque without springs (N·m).
    pub tau0: Vec<f64>,
    /// Output names the springs may span.
    pub outputs: Vec<String>,
    /// Per output: its angle at each sample (rad).
    pub theta: Vec<Vec<f64>>,
    /// Per output: θ̇/ω at each sample.
    pub ratio: Vec<Vec<f64>>,
}

/// One optimised spring.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpringChoice {
    /// The spring (stiffness, engagement).
    pub spring: Spring,
    /// Engagement and release as fractions of the cycle (clutched springs).
    pub t_on: Option<f64>,
    /// See `t_on`.
    pub t_off: Option<f64>,
}

/// Result of one spring case.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpringCase {
    /// `none`, `hip`, `knee` or `both`.
    pub case: String,
    /// Motor energy per cycle (J).
    pub energy_j: f64,
    /// Saving against no springs (%).
    pub saving_percent: f64,
    /// Peak |torque| (N·m).
    pub peak_torque_nm: f64,
    /// The springs.
    pub springs: Vec<SpringChoice>,
    /// For `both`: the energies reached from each start (they agree when the search is
    /// global).
    pub starts_energy_j: Vec<f64>,
}

/// How springs may engage in an optimisation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpringKind {
    /// One clutched window per cycle, released smoothly (thesis eq. 6.14) or exactly.
    Clutched {
        /// Smooth release sharpness (1/s), `None` for an exact step.
        smooth_per_s: Option<f64>,
    },
    /// Always engaged, rest angle optimised.
    Unclutched,
}

impl SpringStudy {
    /// The study of a linkage with a mass model and a crank motion (no springs).
    pub fn of_linkage(
        p: &Prepared<'_>,
        mass: &MassModel,
        settings: &DynamicsSettings,
    ) -> Result<SpringStudy, DynamicsError> {
        let mut s = settings.clone();
        s.springs.clear();
        let cycle = inverse_dynamics(p, mass, &s)?;
        let lk = p.linkage();
        let n = cycle.samples.len();
        let no = lk.outputs.len();
        let mut theta = vec![Vec::with_capacity(n); no];
        let mut ratio = vec![Vec::with_capacity(n); no];
        let mut m = Motion::default();
        let mut prev: Option<Vec<f64>> = None;
        for (k, smp) in cycle.samples.iter().enumerate() {
            p.motion(smp.crank_rad, smp.crank_speed, 0.0, &mut m)
                .map_err(|f| p.describe(f, k as f64 / n as f64))?;
            let mut ang = vec![0.0; no];
            p.outputs(&m.pos, &mut ang);
            if let Some(pv) = &prev {
                for (v, &q) in ang.iter_mut().zip(pv) {
                    *v = crate::geom::unwrap_near(*v, q);
                }
            }
            let (mut rate, mut acc) = (vec![0.0; no], vec![0.0; no]);
            p.output_rates(&m, &mut rate, &mut acc);
            for o in 0..no {
                theta[o].push(ang[o]);
                ratio[o].push(if smp.crank_speed != 0.0 {
                    rate[o] / smp.crank_speed
                } else {
                    0.0
                });
            }
            prev = Some(ang);
        }
        Ok(SpringStudy {
            period_s: cycle.period_s,
            omega: cycle.samples.iter().map(|s| s.crank_speed).collect(),
            tau0: cycle.samples.iter().map(|s| s.torque_nm).collect(),
            outputs: lk.outputs.iter().map(|o| o.name.clone()).collect(),
            theta,
            ratio,
        })
    }

    /// Motor torque at each sample with `springs`.
    pub fn torque(&self, springs: &[Spring]) -> Vec<f64> {
        let mut tau = self.tau0.clone();
        for s in springs {
            let Some(o) = self.outputs.iter().position(|n| *n == s.output) else {
                continue;
            };
            let t = spring_torque_series(s, &self.theta[o], self.period_s);
            for k in 0..tau.len() {
                tau[k] -= t[k] * self.ratio[o][k];
            }
        }
        tau
    }

    /// Motor energy per cycle ∫|τω| dt (J) with `springs`.
    pub fn energy(&self, springs: &[Spring]) -> f64 {
        let dt = self.period_s / self.omega.len().max(1) as f64;
        self.torque(springs)
            .iter()
            .zip(&self.omega)
            .map(|(t, w)| (t * w).abs())
            .sum::<f64>()
            * dt
    }

    /// Motor energy per cycle (J) for the thesis's four spring cases made of `springs`:
    /// none, the hip's alone, the knee's alone, and all of them (the cases of thesis
    /// Table 7.4). The app's energy tab and `exolink dynamics` both show these.
    pub fn energy_cases(&self, springs: &[Spring]) -> Vec<(String, f64)> {
        let only = |name: &str| -> Vec<Spring> { springs.iter().filter(|s| s.output == name).cloned().collect() };
        vec![
            ("none".to_string(), self.energy(&[])),
            ("hip".to_string(), self.energy(&only("hip"))),
            ("knee".to_string(), self.energy(&only("knee"))),
            ("both".to_string(), self.energy(springs)),
        ]
    }

    /// The best spring on output `o` given a fixed background torque `base` (N·m):
    /// exhaustive over engagement windows on a grid of `grid` steps per cycle, then
    /// refined on the sample grid; the stiffness for each window is the exact
    /// minimiser (a weighted median, E being convex and piecewise linear in k).
    fn best_single(
        &self,
        o: usize,
        base: &[f64],
        kind: SpringKind,
        geometry: SpringGeometry,
        k_max: f64,
        grid: usize,
    ) -> (Spring, f64, Option<(f64, f64)>) {
        let n = self.omega.len();
        let dt = self.period_s / n as f64;
        let w: Vec<f64> = self.omega.iter().map(|x| x.abs() * dt).collect();
        let name = self.outputs[o].clone();
        // E(k) = Σ w_i |base_i + k·h_i| with h_i the torque change per unit stiffness.
        let solve = |h: &[f64], step: usize| -> (f64, f64) {
            let mut pts: Vec<(f64, f64)> = Vec::new();
            for i in (0..n).step_by(step) {
                if h[i] != 0.0 {
                    pts.push((-base[i] / h[i], w[i] * h[i].abs()));
                }
            }
            let k = weighted_median(&mut pts).clamp(0.0, k_max);
            let e: f64 = (0..n)
                .step_by(step)
                .map(|i| w[i] * (base[i] + k * h[i]).abs())
                .sum::<f64>()
                * step as f64;
            (k, e)
        };
        // Torque change per unit stiffness, at every `step`-th sample (others 0).
        let h_step = |sp: &Spring, step: usize| -> Vec<f64> {
            let unit = Spring {
                k_nm_per_rad: 1.0,
                ..sp.clone()
            };
            let mut h = vec![0.0; n];
            for i in (0..n).step_by(step) {
                h[i] = -spring_torque_at(&unit, &self.theta[o], self.period_s, i) * self.ratio[o][i];
            }
            h
        };
        let h_for = |sp: &Spring| h_step(sp, 1);
        match kind {
            SpringKind::Unclutched => {
                let (lo, hi) = self.theta[o]
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| (a.min(t), b.max(t)));
                let mut best = (f64::INFINITY, 0.0, lo);
                for g in 0..=grid {
                    let rest = lo + (hi - lo) * g as f64 / grid as f64;
                    let sp = Spring {
                        output: name.clone(),
                        k_nm_per_rad: 1.0,
                        engagement: Engagement::Unclutched { rest_rad: rest },
                        geometry,
                    };
                    let (k, e) = solve(&h_for(&sp), 1);
                    if e < best.0 {
                        best = (e, k, rest);
                    }
                }
                (
                    Spring {
                        output: name,
                        k_nm_per_rad: best.1,
                        engagement: Engagement::Unclutched { rest_rad: best.2 },
                        geometry,
                    },
                    best.0,
                    None,
                )
            }
            SpringKind::Clutched { smooth_per_s } => {
                let make = |on: f64, off: f64| Spring {
                    output: name.clone(),
                    k_nm_per_rad: 1.0,
                    engagement: Engagement::Clutched {
                        windows: vec![(on, off)],
                        smooth_per_s,
                    },
                    geometry,
                };
                let coarse = (n / grid).max(1);
                let mut best = (f64::INFINITY, 0.0, 0usize, 1usize);
                for a in 0..grid {
                    for len in 1..grid {
                        let (on, off) = (a as f64 / grid as f64, ((a + len) % grid) as f64 / grid as f64);
                        let (k, e) = solve(&h_step(&make(on, off), coarse), coarse);
                        if e < best.0 {
                            // The grid step's sample on the full grid (rounded).
                            let on_i = (a * n + grid / 2) / grid % n;
                            let len_i = ((len * n + grid / 2) / grid).clamp(1, n - 1);
                            best = (e, k, on_i, len_i);
                        }
                    }
                }
                // Refine on the sample grid: pattern search over (on, length).
                let (mut on_i, mut len_i) = (best.2, best.3);
                let eval = |on_i: usize, len_i: usize| {
                    let (on, off) = (on_i as f64 / n as f64, ((on_i + len_i) % n) as f64 / n as f64);
                    solve(&h_for(&make(on, off)), 1)
                };
                let (mut k_best, mut e_best) = eval(on_i, len_i);
                let mut step = (n / grid).max(1);
                while step >= 1 {
                    let mut moved = false;
                    for (d_on, d_len) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)] {
                        let no = (on_i as i64 + d_on * step as i64).rem_euclid(n as i64) as usize;
                        let nl = len_i as i64 + d_len * step as i64;
                        if nl < 1 || nl >= n as i64 {
                            continue;
                        }
                        let (k, e) = eval(no, nl as usize);
                        if e < e_best - 1e-15 {
                            (on_i, len_i, k_best, e_best) = (no, nl as usize, k, e);
                            moved = true;
                        }
                    }
                    if !moved {
                        step /= 2;
                    }
                }
                let (on, off) = (on_i as f64 / n as f64, ((on_i + len_i) % n) as f64 / n as f64);
                let mut sp = make(on, off);
                sp.k_nm_per_rad = k_best;
                (sp, e_best, Some((on, off)))
            }
        }
    }

    /// Optimises springs on `outputs` (empty: no springs) for minimum motor energy.
    /// One spring: exhaustive window search with exact stiffness. Several: block
    /// coordinate descent, each block that exhaustive search, from several starts; the
    /// energies from every start are reported.
    pub fn optimise(
        &self,
        case: &str,
        outputs: &[&str],
        kind: SpringKind,
        k_max: f64,
    ) -> Result<SpringCase, DynamicsError> {
        self.optimise_with(case, outputs, kind, &|_| SpringGeometry::Torsional, k_max)
    }

    /// [`SpringStudy::optimise`] with each output's spring geometry (e.g. the thesis's
    /// strap-on linear springs, [`SpringGeometry::THESIS_HIP`]). An output named twice
    /// gets two springs (two engagement windows per cycle).
    pub fn optimise_with(
        &self,
        case: &str,
        outputs: &[&str],
        kind: SpringKind,
        geometry: &dyn Fn(&str) -> SpringGeometry,
        k_max: f64,
    ) -> Result<SpringCase, DynamicsError> {
        if !(k_max.is_finite() && k_max > 0.0) {
            return Err(DynamicsError::Settings(format!(
                "largest stiffness must be positive, got {}",
                crate::text::num(k_max)
            )));
        }
        let idx: Vec<usize> = outputs
            .iter()
            .map(|n| {
                self.outputs
                    .iter()
                    .position(|o| o == n)
                    .ok_or_else(|| DynamicsError::Settings(format!("no output `{n}`")))
            })
            .collect::<Result<_, _>>()?;
        let e0 = self.energy(&[]);
        let grid = 90;
        let finish = |springs: Vec<Spring>, starts: Vec<f64>| {
            let tau = self.torque(&springs);
            let e = self.energy(&springs);
            SpringCase {
                case: case.into(),
                energy_j: e,
                saving_percent: if e0 > 0.0 { 100.0 * (e0 - e) / e0 } else { 0.0 },
                peak_torque_nm: tau.iter().map(|t| t.abs()).fold(0.0, f64::max),
                springs: springs
                    .into_iter()
                    .map(|s| {
                        let (t_on, t_off) = match &s.engagement {
                            Engagement::Clutched { windows, .. } => (Some(windows[0].0), Some(windows[0].1)),
                            Engagement::Unclutched { .. } => (None, None),
                        };
                        SpringChoice { spring: s, t_on, t_off }
                    })
                    .collect(),
                starts_energy_j: starts,
            }
        };
        match idx.len() {
            0 => Ok(finish(Vec::new(), Vec::new())),
            1 => {
                let (s, _, _) = self.best_single(idx[0], &self.tau0, kind, geometry(outputs[0]), k_max, grid);
                Ok(finish(vec![s], Vec::new()))
            }
            _ => {
                // Starts: each spring alone first, in each order, and no springs.
                let mut results: Vec<(f64, Vec<Spring>)> = Vec::new();
                let orders: Vec<Vec<usize>> = vec![(0..idx.len()).collect(), (0..idx.len()).rev().collect()];
                for order in orders {
                    let mut springs: Vec<Option<Spring>> = vec![None; idx.len()];
                    let mut last = f64::INFINITY;
                    for _round in 0..8 {
                        for &b in &order {
                            let others: Vec<Spring> = springs
                                .iter()
                                .enumerate()
                                .filter(|(i, _)| *i != b)
                                .filter_map(|(_, s)| s.clone())
                                .collect();
                            let base = self.torque(&others);
                            let (s, _, _) = self.best_single(idx[b], &base, kind, geometry(outputs[b]), k_max, grid);
                            springs[b] = Some(s);
                        }
                        let all: Vec<Spring> = springs.iter().flatten().cloned().collect();
                        let e = self.energy(&all);
                        if e >= last - 1e-9 * last.abs() {
                            break;
                        }
                        last = e;
                    }
                    let all: Vec<Spring> = springs.into_iter().flatten().collect();
                    results.push((self.energy(&all), all));
                }
                let starts = results.iter().map(|r| r.0).collect();
                let best = results
                    .into_iter()
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|r| r.1)
                    .unwrap_or_default();
                Ok(finish(best, starts))
            }
        }
    }
}

/// Weighted median of (value, weight ≥ 0) pairs: a minimiser of Σ wᵢ|k − vᵢ|.
fn weighted_median(pts: &mut [(f64, f64)]) -> f64 {
    if pts.is_empty() {
        return 0.0;
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = pts.iter().map(|p| p.1).sum();
    let mut acc = 0.0;
    for p in pts.iter() {
        acc += p.1;
        if acc >= 0.5 * total {
            return p.0;
        }
    }
    pts[pts.len() - 1].0
}

/// The four thesis cases (none, hip, knee, both) with clutched springs.
pub fn thesis_cases(study: &SpringStudy, kind: SpringKind, k_max: f64) -> Result<Vec<SpringCase>, DynamicsError> {
    thesis_cases_with(study, kind, &|_| SpringGeometry::Torsional, k_max)
}

/// [`thesis_cases`] with each output's spring geometry.
pub fn thesis_cases_with(
    study: &SpringStudy,
    kind: SpringKind,
    geometry: &dyn Fn(&str) -> SpringGeometry,
    k_max: f64,
) -> Result<Vec<SpringCase>, DynamicsError> {
    let mut out = Vec::new();
    for (case, outs) in [
        ("none", vec![]),
        ("hip", vec!["hip"]),
        ("knee", vec!["knee"]),
        ("both", vec!["hip", "knee"]),
    ] {
        out.push(study.optimise_with(case, &outs, kind, geometry, k_max)?);
    }
    Ok(out)
}

// ---- Pendulum-leg study (thesis Chapter 6) ----

/// The thesis's pendulum leg (Table 6.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Pendulum {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Moment of inertia about the hip (kg·m²).
    pub inertia_kgm2: f64,
    /// Length (m); the COM is at half of it.
    pub length_m: f64,
}

impl Default for Pendulum {
    fn default() -> Self {
        Self {
            mass_kg: 11.916,
            inertia_kgm2: 0.6677,
            length_m: 0.82,
        }
    }
}

/// The pendulum following the exoskeleton's thigh angle q (= φ3, from +x) at speed
/// fraction `speed`: τ = I q̈ + m g (l/2) cos q (+ spring), eq. 6.8.
pub fn pendulum_study(
    p: &Prepared<'_>,
    pend: &Pendulum,
    speed: f64,
    samples: usize,
) -> Result<SpringStudy, DynamicsError> {
    let lk = p.linkage();
    let hip = lk
        .outputs
        .iter()
        .position(|o| o.name == "hip")
        .ok_or_else(|| DynamicsError::Settings("the pendulum study needs a `hip` output".into()))?;
    check_speed_fraction(speed)?;
    let n = samples.max(8);
    let period = NORMAL_CYCLE_S / speed;
    let omega = -TAU / period;
    let mut m = Motion::default();
    let (mut q, mut qd, mut tau0) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    let mut prev: Option<f64> = None;
    for k in 0..n {
        let phase = k as f64 / n as f64;
        p.motion(p.crank_angle(phase), omega, 0.0, &mut m)
            .map_err(|f| p.describe(f, phase))?;
        let mut ang = vec![0.0; lk.outputs.len()];
        p.outputs(&m.pos, &mut ang);
        let (mut rate, mut acc) = (vec![0.0; lk.outputs.len()], vec![0.0; lk.outputs.len()]);
        p.output_rates(&m, &mut rate, &mut acc);
        // q = φ3 = θ_hip − π/2.
        let mut qi = ang[hip] - std::f64::consts::FRAC_PI_2;
        if let Some(pq) = prev {
            qi = crate::geom::unwrap_near(qi, pq);
        }
        prev = Some(qi);
        q.push(qi);
        qd.push(rate[hip]);
        tau0.push(pend.inertia_kgm2 * acc[hip] + pend.mass_kg * GRAVITY * 0.5 * pend.length_m * qi.cos());
    }
    Ok(SpringStudy {
        period_s: period,
        omega: qd,
        tau0,
        outputs: vec!["hip".into()],
        theta: vec![q],
        ratio: vec![vec![1.0; n]],
    })
}

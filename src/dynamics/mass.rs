//! The mass model: link masses, centres of mass and inertias (thesis Table 7.2, or from
//! the link material and outline), and the user's thigh and shank (Winter's segment
//! fractions).

use super::section::Section;
use super::*;
use crate::geom::Vec2;
use crate::linkage::kinematics::Prepared;
use crate::linkage::model::{Direction, JointId, LinkId, Linkage};
use serde::Serialize;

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
pub(super) const THIGH: (f64, f64, f64) = (0.1416, 0.4095, 0.329);
pub(super) const SHANK_FOOT: (f64, f64, f64) = (0.0433 + 0.0137, 0.4459, 0.255);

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
            human_segments(lk, p, &pos, s, &Hardware::none(), &mut elements)?;
        }
        Ok(MassModel { elements })
    }

    /// Links made of `material`: each link is the outline a workshop cuts — the convex
    /// hull of its joints grown by half the bar width (a stadium for a binary link or
    /// joints in line, a rounded plate otherwise) less the `hardware`'s bore at each
    /// joint, of the material's thickness and density — so that masses, centres of mass
    /// and inertias follow the dimensions; the hardware's pins and bushings on the links
    /// that carry them. With a `subject`, also their thigh and shank (de Leva 1996, or
    /// the thesis subject's measured masses) and the hardware's cuffs at the segments'
    /// centres of mass, on the links that carry the `hip` and `knee` outputs.
    pub fn of_material(
        lk: &Linkage,
        p: &Prepared<'_>,
        material: &LinkMaterial,
        hardware: &Hardware,
        subject: Option<&Subject>,
    ) -> Result<MassModel, DynamicsError> {
        material.check()?;
        hardware.check(material.width_mm)?;
        let pos = p.pose_at_phase(0.0)?;
        let r = 0.5e-3 * material.width_mm;
        let per_m2 = material.density_kg_m3 * 1e-3 * material.thickness_mm;
        let mut elements = Vec::new();
        for (li, l) in lk.links.iter().enumerate() {
            // About the link's first joint: the moments stay well conditioned.
            let o = 1e-3 * pos[l.joints[0]];
            let pts: Vec<Vec2> = l.joints.iter().map(|&j| 1e-3 * pos[j] - o).collect();
            let s = Section::of_link(&pts, r, 1e-3 * hardware.bore_mm);
            let (Some(c), Some(own)) = (s.centroid(), s.polar_at_centroid()) else {
                return Err(DynamicsError::MassModel(format!("link {} has no area", l.name)));
            };
            elements.push(link_element(li, l, &pos, c + o, per_m2 * s.area, per_m2 * own));
        }
        hardware_elements(lk, &pos, hardware, &mut elements);
        if let Some(s) = subject {
            human_segments(lk, p, &pos, s, hardware, &mut elements)?;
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

/// The mass element of link `li` with its COM at `c` (m).
pub(super) fn link_element(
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
/// `knee` outputs, each with the hardware's cuff (a point mass at the segment's centre
/// of mass); nothing when the linkage lacks either output.
pub(super) fn human_segments(
    lk: &Linkage,
    p: &Prepared<'_>,
    pos: &[Vec2],
    s: &Subject,
    hardware: &Hardware,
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
    let com = ComSpec {
        from: hj,
        toward: kj,
        r_m: fc * thigh_len,
        gamma_rad: 0.0,
    };
    elements.extend(cuff("thigh cuff", thigh, hardware.thigh_cuff_kg, &com));
    elements.push(MassElement {
        name: "thigh".into(),
        link: thigh,
        mass_kg: m,
        inertia_kgm2: m * (fr * thigh_len).powi(2),
        com,
    });
    // The shank axis is at the knee offset from K→J (knee = 0 when thigh and shank are
    // aligned).
    let offset = p.output_offsets()[knee_output];
    let (fm, fc, fr) = SHANK_FOOT;
    let m = s.shank_kg.unwrap_or(fm * s.body_mass_kg);
    let l = s.shank_length_m;
    let com = ComSpec {
        from: kk,
        toward: jj,
        r_m: fc * l,
        gamma_rad: -offset,
    };
    elements.extend(cuff("shank cuff", shank, hardware.shank_cuff_kg, &com));
    elements.push(MassElement {
        name: "shank and foot".into(),
        link: shank,
        mass_kg: m,
        inertia_kgm2: m * (fr * l).powi(2),
        com,
    });
    Ok(())
}

/// A cuff of `kg` at `com` on `link`, as a point mass; none without mass.
fn cuff(name: &str, link: LinkId, kg: f64, com: &ComSpec) -> Option<MassElement> {
    (kg > 0.0).then(|| MassElement {
        name: name.into(),
        link,
        mass_kg: kg,
        inertia_kgm2: 0.0,
        com: com.clone(),
    })
}

/// One element per moving link for the hardware it carries: a bushing in each of its
/// holes, and the pin of each of its joints that is pinned (shared with another link
/// or the ground) and has no earlier link to carry it. Pins and bushings are small
/// cylinders on the joint axes: m·d²/8 about their own axes (a ring: m·(d₁² + d₂²)/8).
fn hardware_elements(lk: &Linkage, pos: &[Vec2], hw: &Hardware, elements: &mut Vec<MassElement>) {
    let pinned =
        |j: JointId| lk.links.iter().filter(|l| l.joints.contains(&j)).count() >= 2 || lk.ground_joints.contains(&j);
    let (dp, db) = (1e-3 * hw.pin_diameter_mm, 1e-3 * hw.bore_mm);
    let bushing_own = hw.bushing_kg * (dp * dp + db * db) / 8.0;
    let pin_own = hw.pin_kg * dp * dp / 8.0;
    for (li, l) in lk.links.iter().enumerate() {
        // (position m, mass kg, own inertia kg·m²) of each piece on this link.
        let mut pieces: Vec<(Vec2, f64, f64)> = Vec::new();
        for &j in &l.joints {
            let at = 1e-3 * pos[j];
            pieces.push((at, hw.bushing_kg, bushing_own));
            let first_owner = lk.links.iter().position(|k| k.joints.contains(&j)) == Some(li);
            if pinned(j) && first_owner {
                pieces.push((at, hw.pin_kg, pin_own));
            }
        }
        let m: f64 = pieces.iter().map(|p| p.1).sum();
        if !(m > 0.0) {
            continue;
        }
        let c = (1.0 / m) * pieces.iter().fold(Vec2::ZERO, |a, p| a + p.1 * p.0);
        let inertia = pieces.iter().map(|p| p.2 + p.1 * (p.0 - c).norm2()).sum();
        let mut e = link_element(li, l, pos, c, m, inertia);
        e.name = format!("hardware on {}", l.name);
        elements.push(e);
    }
}

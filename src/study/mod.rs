//! The one path every edit takes: a [`Command`] applied to a [`Document`] through a
//! [`History`] that keeps undo and redo. The GUI's widgets, shortcuts, canvas drags,
//! job results and file opening all go through here, and so do the tests. A gesture
//! (a slider drag, a joint drag) carries one id; consecutive commands with the same id
//! merge into one undo step. Undo history lives in memory only, never in files.

mod gaits;
mod runs;
pub use gaits::{GaitFigures, SetReport};

use crate::dynamics::{
    Engagement, Hardware, LinkMaterial, MassModel, Spring, SpringGeometry, Subject, THESIS_RELEASE_SHARPNESS,
};
use crate::gait::Gait;
use crate::gait::import::ImportReport;
use crate::linkage::design::Design;
use crate::linkage::leg::Role;
use crate::linkage::model::ParamError;

/// One clutched-spring mechanism as the user sets it (also its form in project files).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSetting {
    /// The spring acts at all.
    pub enabled: bool,
    /// Clutched (engaged only between t_on and t_off) or always on.
    pub clutched: bool,
    /// Engagement, percent of the gait cycle (0–100).
    pub t_on_percent: f64,
    /// Release, percent of the gait cycle (0–100; may be below t_on to wrap).
    pub t_off_percent: f64,
    /// Torsional stiffness (N·m/rad), ≥ 0.
    pub k_nm_per_rad: f64,
    /// Rest angle of an always-on spring (rad).
    pub rest_rad: f64,
}

impl SpringSetting {
    /// An inactive spring with the thesis's order of magnitude as a starting stiffness.
    pub fn off() -> SpringSetting {
        SpringSetting {
            enabled: false,
            clutched: true,
            t_on_percent: 0.0,
            t_off_percent: 50.0,
            k_nm_per_rad: 20.0,
            rest_rad: 0.0,
        }
    }

    /// The dynamics model's spring across `output`, or `None` when disabled.
    pub fn spring(&self, output: &str) -> Option<Spring> {
        if !self.enabled {
            return None;
        }
        let engagement = if self.clutched {
            Engagement::Clutched {
                windows: vec![(self.t_on_percent / 100.0, self.t_off_percent / 100.0)],
                smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
            }
        } else {
            Engagement::Unclutched {
                rest_rad: self.rest_rad,
            }
        };
        Some(Spring {
            output: output.into(),
            k_nm_per_rad: self.k_nm_per_rad,
            engagement,
            geometry: SpringGeometry::Torsional,
        })
    }

    /// Checks ranges; the message names the field.
    pub fn check(&self) -> Result<(), String> {
        for (name, v) in [("t_on", self.t_on_percent), ("t_off", self.t_off_percent)] {
            if !(v.is_finite() && (0.0..=100.0).contains(&v)) {
                return Err(format!(
                    "{name} must be 0–100 % of the cycle, got {}",
                    crate::text::num(v)
                ));
            }
        }
        if !(self.k_nm_per_rad.is_finite() && self.k_nm_per_rad >= 0.0) {
            return Err(format!(
                "stiffness must be ≥ 0 N·m/rad, got {}",
                crate::text::num(self.k_nm_per_rad)
            ));
        }
        if !self.rest_rad.is_finite() {
            return Err("rest angle must be finite".into());
        }
        Ok(())
    }
}

/// Whose masses the dynamics use.
#[derive(Clone, Debug, PartialEq)]
pub struct SubjectSetting {
    /// The thesis's subject (thigh 8.682 kg, shank 3.540 kg, thesis Table 4.4), and
    /// Table 7.2 exactly for the thesis design at its own dimensions.
    pub thesis_masses: bool,
    /// The user's body mass (kg) when not using the thesis subject: thigh and shank
    /// from de Leva's fractions.
    pub body_mass_kg: f64,
    /// The user's height (m), recorded with the study (not used by the mass model).
    pub height_m: Option<f64>,
}

impl Default for SubjectSetting {
    fn default() -> Self {
        SubjectSetting {
            thesis_masses: true,
            body_mass_kg: 60.0,
            height_m: None,
        }
    }
}

impl SubjectSetting {
    /// Checks the ranges; the message names the field.
    pub fn check(&self) -> Result<(), String> {
        if !(self.body_mass_kg.is_finite() && (20.0..=250.0).contains(&self.body_mass_kg)) {
            return Err(format!(
                "body mass must be 20–250 kg, got {}",
                crate::text::num(self.body_mass_kg)
            ));
        }
        if let Some(h) = self.height_m
            && !(h.is_finite() && (0.5..=2.5).contains(&h))
        {
            return Err(format!("height must be 0.5–2.5 m, got {}", crate::text::num(h)));
        }
        Ok(())
    }

    /// The user's subject (de Leva segments for the body mass), or the thesis's.
    pub fn subject(&self) -> Subject {
        if self.thesis_masses {
            Subject::default()
        } else {
            Subject::of_body_mass(self.body_mass_kg)
        }
    }
}

/// The one mass-model choice, used by the app, the command line, the exports and the
/// optimisers. Thesis Table 7.2 (a measurement of the prototype, links with the thesis
/// subject's thigh and shank) only where it applies: the thesis subject and the thesis
/// design's own dimensions. Everything else — other dimensions, other types, the
/// user's body mass — gets links that follow their dimensions
/// ([`MassModel::of_material`], aluminium flat bar by default) carrying the subject's
/// thigh and shank.
pub fn mass_model(design: &Design, subject: &SubjectSetting, hardware: &Hardware) -> Result<MassModel, String> {
    if uses_table_7_2(design, subject)
        && let Ok(m) = MassModel::thesis_d112(&design.linkage)
    {
        return Ok(m);
    }
    material_model(design, subject, hardware)
}

/// `design`'s links from their dimensions ([`MassModel::of_material`], aluminium flat
/// bar by default) with `hardware`, carrying `subject`'s thigh and shank: the model
/// every design but the thesis design itself is weighed in, and every candidate of a
/// co-design or screen.
pub fn material_model(design: &Design, subject: &SubjectSetting, hardware: &Hardware) -> Result<MassModel, String> {
    let p = design.linkage.prepare(&design.values).map_err(|e| e.to_string())?;
    MassModel::of_material(
        &design.linkage,
        &p,
        &LinkMaterial::default(),
        hardware,
        Some(&subject.subject()),
    )
    .map_err(|e| e.to_string())
}

/// True where [`mass_model`] weighs `design` with thesis Table 7.2: the thesis design
/// itself, at its own dimensions, with the thesis's masses.
pub fn uses_table_7_2(design: &Design, subject: &SubjectSetting) -> bool {
    let thesis = Design::thesis();
    subject.thesis_masses && design.values == thesis.values && design.linkage.same_structure(&thesis.linkage).is_ok()
}

/// The gait a study designs for, with its import report.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitSetting {
    /// The reference gait (mean, with its SD band when averaged from strides).
    pub gait: Gait,
    /// What the importer did, when the gait was imported from a lab file.
    pub report: Option<ImportReport>,
}

impl Default for GaitSetting {
    fn default() -> Self {
        GaitSetting {
            gait: Gait::thesis(),
            report: None,
        }
    }
}

/// The last dimensional-synthesis settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthesisSetting {
    /// Time budget (s).
    pub budget_s: f64,
    /// Seed.
    pub seed: u64,
    /// Largest link (mm); 0 = no limit.
    pub max_link_mm: f64,
    /// The optimiser.
    pub method: crate::synthesis::Method,
    /// A co-design stops after the generation that reaches this many evaluations, with
    /// no time budget: the same front on any machine, however loaded. 0: it stops at the
    /// time budget instead.
    pub codesign_evaluations: u64,
}

/// The most evaluations a co-design of a study may be given.
pub const MAX_CODESIGN_EVALUATIONS: u64 = 1_000_000_000;

/// Analysis settings saved with the study.
#[derive(Clone, Debug, PartialEq)]
pub struct StudySettings {
    /// Dynamics speed as a fraction of normal walking (cycle 1.074 s at 1).
    pub speed_fraction: f64,
    /// Singularity margin ξ (mm) for the analysis and synthesis.
    pub xi_mm: f64,
    /// Smallest transmission angle (deg) every Assur group must keep; 0 = none. New studies
    /// ask [`BUILDABLE_TRANSMISSION_DEG`]; the thesis's problem none.
    pub min_transmission_deg: f64,
    /// Whether two hole centres on one part must be at least the hardware's
    /// [`Hardware::min_hole_distance_mm`] apart (new studies: yes; the thesis's
    /// problem: no).
    pub hole_limit: bool,
    /// The last synthesis settings.
    pub synthesis: SynthesisSetting,
    /// The pins, bushings and cuffs the built device carries: in the mass model, the
    /// bill of materials and the smallest hole-centre distance.
    pub hardware: Hardware,
}

impl Default for StudySettings {
    fn default() -> Self {
        StudySettings {
            speed_fraction: crate::dynamics::DEFAULT_SPEED_FRACTION,
            xi_mm: 5.0,
            min_transmission_deg: BUILDABLE_TRANSMISSION_DEG,
            hole_limit: true,
            synthesis: SynthesisSetting {
                budget_s: crate::synthesis::DEFAULT_BUDGET_S,
                seed: 1,
                max_link_mm: 0.0,
                method: crate::synthesis::Method::default(),
                codesign_evaluations: 0,
            },
            hardware: Hardware::default(),
        }
    }
}

/// The smallest transmission angle (deg) a new study asks of every Assur group: 30°, the
/// usual lower limit for a linkage that runs smoothly (Norton, *Design of Machinery*,
/// 5th ed., §3.3; practice asks 30–40°).
pub const BUILDABLE_TRANSMISSION_DEG: f64 = 30.0;

/// The engineering limits a study designs under.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limits {
    /// What a device must meet to be made: transmission angles of at least
    /// [`BUILDABLE_TRANSMISSION_DEG`] and hole centres the hardware's distance apart.
    Buildable,
    /// The thesis's problem (Grashof loops, closure, ξ, joint limits and bounds only).
    Thesis,
}

impl Limits {
    /// `buildable` or `thesis`.
    pub fn from_code(code: &str) -> Option<Limits> {
        match code {
            "buildable" => Some(Limits::Buildable),
            "thesis" => Some(Limits::Thesis),
            _ => None,
        }
    }
}

impl StudySettings {
    /// Sets the transmission and hole limits of `limits` (ξ and the rest kept).
    pub fn set_limits(&mut self, limits: Limits) {
        let buildable = limits == Limits::Buildable;
        self.min_transmission_deg = if buildable { BUILDABLE_TRANSMISSION_DEG } else { 0.0 };
        self.hole_limit = buildable;
    }

    /// Checks the ranges; the message names the field.
    pub fn check(&self) -> Result<(), String> {
        let s = &self.synthesis;
        for (name, v, lo, hi) in [
            (
                "speed",
                self.speed_fraction,
                crate::dynamics::SPEED_FRACTION_RANGE.0,
                crate::dynamics::SPEED_FRACTION_RANGE.1,
            ),
            ("ξ (mm)", self.xi_mm, 0.0, 100.0),
            ("transmission limit (deg)", self.min_transmission_deg, 0.0, 89.0),
            ("synthesis budget (s)", s.budget_s, 0.1, 86_400.0),
            ("largest link (mm)", s.max_link_mm, 0.0, 10_000.0),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(format!("{name} must be {lo}–{hi}, got {}", crate::text::num(v)));
            }
        }
        if s.codesign_evaluations > MAX_CODESIGN_EVALUATIONS {
            return Err(format!(
                "co-design evaluations must be 0 (the time budget) to {MAX_CODESIGN_EVALUATIONS}, got {}",
                s.codesign_evaluations
            ));
        }
        self.hardware
            .check_buildable(LinkMaterial::default().width_mm)
            .map_err(|e| e.to_string())?;
        if s.max_link_mm > 0.0 && s.max_link_mm < 1.0 {
            return Err(format!(
                "largest link (mm) must be 0 (none) or at least 1 mm, got {}",
                crate::text::num(s.max_link_mm)
            ));
        }
        Ok(())
    }
}

/// Everything the user edits and saves as one study: the design, the gait it is made
/// for, the subject, the spring section and the settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Document {
    /// The linkage design. It may fail to assemble after an edit; the app shows why
    /// and keeps drawing the last design that did.
    pub design: Design,
    /// The reference gait.
    pub gait: GaitSetting,
    /// Hip spring (ground–thigh).
    pub hip_spring: SpringSetting,
    /// Knee spring (thigh–shank).
    pub knee_spring: SpringSetting,
    /// Whose masses the dynamics use.
    pub subject: SubjectSetting,
    /// Analysis and synthesis settings.
    pub settings: StudySettings,
    /// Further gaits the machine must serve besides [`Document::gait`], and what it may
    /// adjust between them (empty: one gait).
    pub gait_set: GaitSetSetting,
}

/// The gaits a study serves beyond its own, the adjustable parameters and the set
/// objective.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GaitSetSetting {
    /// The other gaits (speeds, patients), after the study's own.
    pub others: Vec<crate::gait::set::GaitCase>,
    /// Parameters set per gait (a slot or a row of holes).
    pub adjustable: Vec<crate::synthesis::Adjustable>,
    /// Worst-case or weighted-mean J.
    pub objective: crate::synthesis::SetObjective,
    /// How the study's own gait enters the set.
    pub own: OwnGait,
}

/// The study's own gait as a member of its gait set: its name, weight, full-speed
/// cycle and subject (its curves are [`Document::gait`]'s).
#[derive(Clone, Debug, PartialEq)]
pub struct OwnGait {
    /// Its name in per-gait reports (`study` by default).
    pub name: String,
    /// Weight in the mean objective.
    pub weight: f64,
    /// Cycle time at full speed (s); `None`: the normal cycle.
    pub cycle_s: Option<f64>,
    /// Its subject's size, where known.
    pub subject: crate::gait::set::CaseSubject,
}

impl Default for OwnGait {
    fn default() -> Self {
        OwnGait {
            name: "study".into(),
            weight: 1.0,
            cycle_s: None,
            subject: Default::default(),
        }
    }
}

impl OwnGait {
    /// The own gait's part of a set case `c` (its curves aside).
    pub fn of_case(c: &crate::gait::set::GaitCase) -> OwnGait {
        OwnGait {
            name: c.name.clone(),
            weight: c.weight,
            cycle_s: c.cycle_s,
            subject: c.subject.clone(),
        }
    }

    /// The set case of this own gait with curves `gait`.
    pub fn case(&self, gait: &crate::Gait) -> crate::gait::set::GaitCase {
        crate::gait::set::GaitCase {
            name: self.name.clone(),
            gait: gait.clone(),
            weight: self.weight,
            cycle_s: self.cycle_s,
            subject: self.subject.clone(),
        }
    }
}

impl GaitSetSetting {
    /// True when the study serves one gait, adjusts nothing and gives its own gait
    /// nothing beyond the defaults.
    pub fn is_single(&self) -> bool {
        self.others.is_empty() && self.adjustable.is_empty() && self.own == OwnGait::default()
    }

    /// The setting of a whole gait set `set` (its first gait the study's own, whose
    /// curves the caller puts into [`Document::gait`]).
    pub fn of_set(
        set: &crate::gait::set::GaitSet,
        adjustable: Vec<crate::synthesis::Adjustable>,
        objective: crate::synthesis::SetObjective,
    ) -> GaitSetSetting {
        GaitSetSetting {
            own: set.cases.first().map(OwnGait::of_case).unwrap_or_default(),
            others: set.cases.iter().skip(1).cloned().collect(),
            adjustable,
            objective,
        }
    }
}

impl Document {
    /// The study's gait set: its own gait ([`GaitSetSetting::own`], by default named
    /// `study`, weight 1) first, then the others.
    pub fn gait_set_cases(&self) -> crate::gait::set::GaitSet {
        let mut cases = vec![self.gait_set.own.case(&self.gait.gait)];
        cases.extend(self.gait_set.others.iter().cloned());
        crate::gait::set::GaitSet { cases }
    }

    /// The synthesis problem of this study: its design over its gait set under its
    /// limits, adjustable parameters and set objective.
    pub fn synthesis_problem(&self) -> Result<crate::synthesis::Problem, crate::synthesis::SynthError> {
        let settings = crate::synthesis::ProblemSettings {
            adjustable: self.gait_set.adjustable.clone(),
            set_objective: self.gait_set.objective,
            ..self.settings.problem_settings()
        };
        crate::synthesis::Problem::for_set(&self.design, &self.gait_set_cases(), settings)
    }

    /// A document holding `design` for the thesis gait, with both springs off and the
    /// default settings.
    pub fn new(design: Design) -> Document {
        Document {
            design,
            gait: GaitSetting::default(),
            hip_spring: SpringSetting::off(),
            knee_spring: SpringSetting::off(),
            subject: SubjectSetting::default(),
            settings: StudySettings::default(),
            gait_set: GaitSetSetting::default(),
        }
    }

    /// The mass model of the design carrying this subject's leg ([`mass_model`]).
    pub fn mass_model(&self) -> Result<MassModel, String> {
        mass_model(&self.design, &self.subject, &self.settings.hardware)
    }

    /// The hip and knee spring settings an optimised spring case stands for: its
    /// springs' stiffness and engagement, the springs it leaves out turned off (their
    /// other settings kept). A spring is the hip's or the knee's by the output it spans
    /// and the design's leg roles; one on an output that drives neither is left out
    /// (the study holds only those two springs).
    pub fn spring_settings_of(&self, c: &crate::dynamics::SpringCase) -> (SpringSetting, SpringSetting) {
        let mut h = SpringSetting {
            enabled: false,
            ..self.hip_spring.clone()
        };
        let mut k = SpringSetting {
            enabled: false,
            ..self.knee_spring.clone()
        };
        let lk = &self.design.linkage;
        for s in &c.springs {
            let target = match lk.output_role(&s.spring.output) {
                Some(Role::Hip) => &mut h,
                Some(Role::Knee) => &mut k,
                None => continue,
            };
            target.enabled = true;
            target.k_nm_per_rad = s.spring.k_nm_per_rad;
            match (&s.spring.engagement, s.t_on, s.t_off) {
                (Engagement::Clutched { .. }, Some(a), Some(b)) => {
                    target.clutched = true;
                    target.t_on_percent = (a * 100.0).clamp(0.0, 100.0);
                    target.t_off_percent = (b * 100.0).clamp(0.0, 100.0);
                }
                (Engagement::Unclutched { rest_rad }, ..) => {
                    target.clutched = false;
                    target.rest_rad = *rest_rad;
                }
                _ => {}
            }
        }
        (h, k)
    }

    /// The enabled springs, on the outputs the design has.
    pub fn springs(&self) -> Vec<Spring> {
        let lk = &self.design.linkage;
        [(Role::Hip, &self.hip_spring), (Role::Knee, &self.knee_spring)]
            .into_iter()
            .filter_map(|(r, s)| s.spring(lk.role_output(r)?))
            .collect()
    }
}

/// Which spring a command edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpringJoint {
    /// The hip spring.
    Hip,
    /// The knee spring.
    Knee,
}

/// An edit.
// A whole design per replace is fine: edits are made one at a time, by people.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Set parameter `index` (value in its unit).
    SetParam {
        /// Index into the design's parameter vector.
        index: usize,
        /// New value (mm or rad).
        value: f64,
    },
    /// Set every parameter value at once (a canvas drag, a synthesis result).
    SetValues(Vec<f64>),
    /// Replace the whole design (a new type or configuration, a synthesis result, New,
    /// Open).
    ReplaceDesign(Design),
    /// Set one spring.
    SetSpring(SpringJoint, SpringSetting),
    /// Set both springs (an optimisation result).
    SetSprings(SpringSetting, SpringSetting),
    /// Set whose masses the dynamics use.
    SetSubject(SubjectSetting),
    /// Replace the reference gait (an import).
    SetGait(Box<GaitSetting>),
    /// Set the analysis and synthesis settings.
    SetSettings(StudySettings),
    /// Replace the whole study (a recovered autosave).
    ReplaceDocument(Box<Document>),
    /// Set the other gaits, the adjustable parameters and the set objective.
    SetGaitSet(Box<GaitSetSetting>),
}

impl Command {
    /// A short description for menus ("Undo set l3").
    pub fn describe(&self, doc: &Document) -> String {
        match self {
            Command::SetParam { index, .. } => format!(
                "set {}",
                doc.design
                    .linkage
                    .params
                    .get(*index)
                    .map_or("parameter", |p| p.name.as_str())
            ),
            Command::SetValues(_) => "edit dimensions".into(),
            Command::ReplaceDesign(d) => format!("load {}", d.name),
            Command::SetSpring(SpringJoint::Hip, _) => "edit hip spring".into(),
            Command::SetSpring(SpringJoint::Knee, _) => "edit knee spring".into(),
            Command::SetSprings(..) => "set springs".into(),
            Command::SetSubject(_) => "edit subject".into(),
            Command::SetGait(_) => "import gait".into(),
            Command::SetSettings(_) => "edit settings".into(),
            Command::ReplaceDocument(_) => "recover study".into(),
            Command::SetGaitSet(_) => "edit gait set".into(),
        }
    }
}

/// Why a command was refused (the document is unchanged).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    /// A value the linkage cannot use (non-finite, non-positive length, wrong count).
    #[error("{0}")]
    Param(#[from] ParamError),
    /// A spring setting out of range.
    #[error("spring: {0}")]
    Spring(String),
    /// A subject setting out of range.
    #[error("subject: {0}")]
    Subject(String),
    /// A setting out of range.
    #[error("settings: {0}")]
    Settings(String),
}

/// Applies a command to a document, returning the edited copy.
pub fn apply(doc: &Document, cmd: &Command) -> Result<Document, EditError> {
    let mut d = doc.clone();
    match cmd {
        Command::SetParam { index, value } => d.design.set_value(*index, *value)?,
        Command::SetValues(v) => {
            d.design.linkage.check_values(v)?;
            d.design.values = v.clone();
        }
        Command::ReplaceDesign(new) => d.design = new.clone(),
        Command::SetSpring(j, s) => {
            s.check().map_err(EditError::Spring)?;
            match j {
                SpringJoint::Hip => d.hip_spring = s.clone(),
                SpringJoint::Knee => d.knee_spring = s.clone(),
            }
        }
        Command::SetSprings(h, k) => {
            h.check().map_err(|e| EditError::Spring(format!("hip: {e}")))?;
            k.check().map_err(|e| EditError::Spring(format!("knee: {e}")))?;
            d.hip_spring = h.clone();
            d.knee_spring = k.clone();
        }
        Command::SetSubject(sub) => {
            sub.check().map_err(EditError::Subject)?;
            d.subject = sub.clone();
        }
        Command::SetGait(g) => d.gait = (**g).clone(),
        Command::ReplaceDocument(new) => d = (**new).clone(),
        Command::SetSettings(st) => {
            st.check().map_err(EditError::Settings)?;
            d.settings = st.clone();
        }
        Command::SetGaitSet(g) => {
            let set = crate::gait::set::GaitSet {
                cases: std::iter::once(g.own.case(&d.gait.gait))
                    .chain(g.others.iter().cloned())
                    .collect(),
            };
            set.check().map_err(|e| EditError::Settings(e.to_string()))?;
            d.gait_set = (**g).clone();
            let problem = crate::synthesis::ProblemSettings {
                adjustable: g.adjustable.clone(),
                ..d.settings.problem_settings()
            };
            crate::synthesis::Problem::new(&d.design, &d.gait.gait, problem)
                .map_err(|e| EditError::Settings(e.to_string()))?;
        }
    }
    Ok(d)
}

/// Largest number of undo steps kept.
pub const MAX_UNDO: usize = 500;

/// The current document with its undo and redo stacks.
#[derive(Clone, Debug)]
pub struct History {
    current: Document,
    /// Earlier states: the document, the step's label and the state's id.
    undo: Vec<(Document, String, u64)>,
    /// Undone states, the same way.
    redo: Vec<(Document, String, u64)>,
    /// Gesture id of the last step, while it may still merge.
    open_gesture: Option<u64>,
    /// The current state's id: every edit makes a new one, undo and redo bring back
    /// the id of the state they return to, so undoing to the saved state is clean.
    revision: u64,
    /// The last id given out.
    last_id: u64,
    saved_revision: u64,
}

impl History {
    /// A history starting at `doc`, with nothing to undo.
    pub fn new(doc: Document) -> History {
        History {
            current: doc,
            undo: Vec::new(),
            redo: Vec::new(),
            open_gesture: None,
            revision: 0,
            last_id: 0,
            saved_revision: 0,
        }
    }

    /// The current document.
    pub fn doc(&self) -> &Document {
        &self.current
    }

    /// Applies `cmd`. With `gesture = Some(id)`, commands carrying the same id as the
    /// previous one merge into its undo step (one step per slider or canvas drag).
    /// A refused command changes nothing. Returns whether the document changed.
    pub fn apply(&mut self, cmd: Command, gesture: Option<u64>) -> Result<bool, EditError> {
        let next = apply(&self.current, &cmd)?;
        if next == self.current {
            return Ok(false);
        }
        let merge = gesture.is_some() && gesture == self.open_gesture && !self.undo.is_empty();
        if !merge {
            let label = cmd.describe(&self.current);
            self.undo.push((self.current.clone(), label, self.revision));
            if self.undo.len() > MAX_UNDO {
                self.undo.remove(0);
            }
        }
        self.open_gesture = gesture;
        self.redo.clear();
        self.current = next;
        self.last_id += 1;
        self.revision = self.last_id;
        Ok(true)
    }

    /// Ends the current gesture so the next command starts a new undo step.
    pub fn end_gesture(&mut self) {
        self.open_gesture = None;
    }

    /// Undoes the last step; false when there is none.
    pub fn undo(&mut self) -> bool {
        let Some((prev, label, id)) = self.undo.pop() else {
            return false;
        };
        self.redo
            .push((std::mem::replace(&mut self.current, prev), label, self.revision));
        self.open_gesture = None;
        self.revision = id;
        true
    }

    /// Redoes the last undone step; false when there is none.
    pub fn redo(&mut self) -> bool {
        let Some((next, label, id)) = self.redo.pop() else {
            return false;
        };
        self.undo
            .push((std::mem::replace(&mut self.current, next), label, self.revision));
        self.open_gesture = None;
        self.revision = id;
        true
    }

    /// What Undo would undo.
    pub fn undo_label(&self) -> Option<&str> {
        self.undo.last().map(|(_, l, _)| l.as_str())
    }

    /// What Redo would redo.
    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|(_, l, _)| l.as_str())
    }

    /// Number of undo steps.
    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    /// Starts afresh at `doc` (New, Open): nothing to undo, nothing unsaved.
    pub fn reset(&mut self, doc: Document) {
        *self = History::new(doc);
    }

    /// Marks the current document as saved.
    pub fn mark_saved(&mut self) {
        self.saved_revision = self.revision;
    }

    /// The current state's id: it changes with every edit, undo and redo, and comes
    /// back with the state (what was autosaved is known by it).
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// True when the document is not the state last loaded or saved (undoing back to
    /// that state makes it clean again).
    pub fn is_dirty(&self) -> bool {
        self.revision != self.saved_revision
    }
}

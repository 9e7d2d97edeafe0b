//! The project file (`exolink-project`, schema version 1): one study — the design, the
//! gait it is made for (its data, SD band and where it came from), the subject, the
//! springs, the analysis settings and the last synthesis settings — saved atomically
//! and read back identically. The app and the command line both open and save studies
//! through here; a plain design file opens as a study with default settings.

use crate::gait::Gait;
use crate::gait::import::{GaitFileJoint, ImportReport};
use crate::linkage::design::{Design, DesignError, DesignFile};
use crate::study::{Document, GaitSetting, SpringSetting, StudySettings, SubjectSetting, SynthesisSetting};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `format` of a project file.
pub const PROJECT_FORMAT: &str = "exolink-project";
/// The schema version this build writes and reads.
pub const PROJECT_SCHEMA_VERSION: u32 = 1;
/// Largest project file read (bytes).
pub const MAX_PROJECT_BYTES: u64 = 32 * 1024 * 1024;
/// The usual file extension.
pub const PROJECT_EXTENSION: &str = "exoproj";

/// Why a study cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ProjectError {
    /// File trouble.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What happened.
        message: String,
    },
    /// Bad contents; `field` is the JSON path of the problem.
    #[error("{path}: {field}: {message}")]
    Field {
        /// The file.
        path: PathBuf,
        /// JSON path, e.g. `subject.body_mass_kg`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The embedded design is bad.
    #[error("{path}: design: {error}")]
    Design {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        error: DesignError,
    },
}

/// The gait section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitEntry {
    /// Where it came from (a file path, or the thesis table).
    pub source: String,
    /// Phases in [0, 1], first 0.
    pub phases: Vec<f64>,
    /// Joints with their mean and SD band (rad).
    pub joints: Vec<GaitFileJoint>,
    /// The import report, when imported from a lab file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<ImportReport>,
}

/// The subject section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubjectEntry {
    /// Thigh length (mm), hip to knee; the design's measured thigh parameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thigh_length_mm: Option<f64>,
    /// The thesis's masses (Table 7.2 for type D) instead of the body mass.
    pub thesis_masses: bool,
    /// Body mass (kg).
    pub body_mass_kg: f64,
    /// Height (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
}

/// The springs section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringsEntry {
    /// Ground–thigh spring.
    pub hip: SpringSetting,
    /// Thigh–shank spring.
    pub knee: SpringSetting,
}

/// The analysis section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisEntry {
    /// Speed as a fraction of normal walking.
    pub speed_fraction: f64,
    /// Singularity margin ξ (mm).
    pub xi_mm: f64,
    /// Transmission-angle limit (deg), 0 = none.
    pub min_transmission_deg: f64,
    /// Whether hole centres must be the hardware's distance apart (files written before
    /// it was saved: no).
    #[serde(default)]
    pub hole_limit: bool,
}

/// The synthesis section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthesisEntry {
    /// `de` (JADE) or `ga` ([`crate::synthesis::Method::code`]); read as text so that
    /// an unknown one is reported with its field.
    pub method: String,
    /// Seed.
    pub seed: u64,
    /// Time budget (s).
    pub budget_s: f64,
    /// Largest link (mm), 0 = none.
    pub max_link_mm: f64,
    /// Evaluations a co-design stops at (0 or absent: at the time budget).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub codesign_evaluations: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// The whole file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectFile {
    /// Always `exolink-project`.
    pub format: String,
    /// Schema version.
    pub schema_version: u32,
    /// The design, as in a design file.
    pub design: DesignFile,
    /// The reference gait.
    pub gait: GaitEntry,
    /// The subject.
    pub subject: SubjectEntry,
    /// The springs.
    pub springs: SpringsEntry,
    /// Analysis settings.
    pub analysis: AnalysisEntry,
    /// Last synthesis settings.
    pub synthesis: SynthesisEntry,
    /// The pins, bushings and cuffs the device carries (the defaults in files written
    /// before it was saved).
    #[serde(default)]
    pub hardware: crate::dynamics::Hardware,
    /// The other gaits the machine serves, its adjustable parameters and the set
    /// objective (absent: one gait).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gait_set: Option<GaitSetEntry>,
}

/// One further gait of a study's set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetGaitEntry {
    /// Its name.
    pub name: String,
    /// Weight in the mean objective.
    pub weight: f64,
    /// Cycle time at full speed (s), where known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycle_s: Option<f64>,
    /// The subject's size, where known.
    #[serde(default)]
    pub subject: crate::gait::set::CaseSubject,
    /// The curves.
    pub gait: GaitEntry,
}

/// The gait-set section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitSetEntry {
    /// The other gaits, after the study's own.
    #[serde(default)]
    pub others: Vec<SetGaitEntry>,
    /// Parameters set per gait.
    #[serde(default)]
    pub adjustable: Vec<crate::synthesis::Adjustable>,
    /// `worst` or `mean`.
    #[serde(default)]
    pub objective: crate::synthesis::SetObjective,
    /// The study's own gait's name, weight, cycle and subject, where not the defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub own: Option<OwnGaitEntry>,
}

/// The study's own gait as a member of its set (its curves are the study's gait).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OwnGaitEntry {
    /// Its name.
    pub name: String,
    /// Weight in the mean objective.
    pub weight: f64,
    /// Cycle time at full speed (s), where known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycle_s: Option<f64>,
    /// The subject's size, where known.
    #[serde(default)]
    pub subject: crate::gait::set::CaseSubject,
}

fn gait_entry(g: &Gait, report: Option<ImportReport>) -> GaitEntry {
    GaitEntry {
        source: g.source.clone(),
        phases: g.phases.clone(),
        joints: crate::gait::import::GaitFile::new(g, Default::default(), None).joints,
        report,
    }
}

fn entry_gait(e: &GaitEntry) -> Result<Gait, crate::gait::import::ImportError> {
    crate::gait::import::GaitFile {
        format: "exolink-gait".into(),
        schema_version: 1,
        source: e.source.clone(),
        phases: e.phases.clone(),
        joints: e.joints.clone(),
        subject: Default::default(),
        report: None,
    }
    .to_gait("gait")
}

/// Index of the design's measured thigh length ([`crate::linkage::model::Linkage::thigh_param`]).
pub fn thigh_param(design: &Design) -> Option<usize> {
    design.linkage.thigh_param()
}

impl ProjectFile {
    /// The file for a study.
    pub fn of(doc: &Document) -> ProjectFile {
        let g = &doc.gait.gait;
        let st = &doc.settings;
        ProjectFile {
            format: PROJECT_FORMAT.into(),
            schema_version: PROJECT_SCHEMA_VERSION,
            design: doc.design.to_file(),
            gait: gait_entry(g, doc.gait.report.clone()),
            subject: SubjectEntry {
                thigh_length_mm: thigh_param(&doc.design).map(|i| doc.design.values[i]),
                thesis_masses: doc.subject.thesis_masses,
                body_mass_kg: doc.subject.body_mass_kg,
                height_m: doc.subject.height_m,
            },
            springs: SpringsEntry {
                hip: doc.hip_spring.clone(),
                knee: doc.knee_spring.clone(),
            },
            analysis: AnalysisEntry {
                speed_fraction: st.speed_fraction,
                xi_mm: st.xi_mm,
                min_transmission_deg: st.min_transmission_deg,
                hole_limit: st.hole_limit,
            },
            synthesis: SynthesisEntry {
                method: st.synthesis.method.code().into(),
                seed: st.synthesis.seed,
                budget_s: st.synthesis.budget_s,
                max_link_mm: st.synthesis.max_link_mm,
                codesign_evaluations: st.synthesis.codesign_evaluations,
            },
            hardware: st.hardware.clone(),
            gait_set: (!doc.gait_set.is_single()).then(|| GaitSetEntry {
                others: doc
                    .gait_set
                    .others
                    .iter()
                    .map(|c| SetGaitEntry {
                        name: c.name.clone(),
                        weight: c.weight,
                        cycle_s: c.cycle_s,
                        subject: c.subject.clone(),
                        gait: gait_entry(&c.gait, None),
                    })
                    .collect(),
                adjustable: doc.gait_set.adjustable.clone(),
                objective: doc.gait_set.objective,
                own: {
                    let o = &doc.gait_set.own;
                    (*o != crate::study::OwnGait::default()).then(|| OwnGaitEntry {
                        name: o.name.clone(),
                        weight: o.weight,
                        cycle_s: o.cycle_s,
                        subject: o.subject.clone(),
                    })
                },
            }),
        }
    }

    /// Pretty JSON, newline-terminated.
    pub fn to_json(&self) -> String {
        // Invariant: plain data of strings and finite numbers always serialises.
        serde_json::to_string_pretty(self).map_or_else(|e| unreachable!("project serialisation: {e}"), |s| s + "\n")
    }

    /// The study, fully checked (the design assembles, the gait and every setting are
    /// in range). `path` names the file in errors.
    pub fn to_document(&self, path: &Path) -> Result<Document, ProjectError> {
        let field = |f: &str, m: String| ProjectError::Field {
            path: path.to_path_buf(),
            field: f.into(),
            message: m,
        };
        let design = self.design.to_design().map_err(|error| ProjectError::Design {
            path: path.to_path_buf(),
            error,
        })?;
        design
            .check_assembly(crate::linkage::sweep::DEFAULT_SWEEP_SAMPLES)
            .map_err(|error| ProjectError::Design {
                path: path.to_path_buf(),
                error,
            })?;
        if let (Some(t), Some(i)) = (self.subject.thigh_length_mm, thigh_param(&design))
            && t != design.values[i]
        {
            return Err(field(
                "subject.thigh_length_mm",
                format!(
                    "{} mm differs from the design's thigh parameter {} = {} mm",
                    crate::text::num(t),
                    design.linkage.params[i].name,
                    crate::text::num(design.values[i])
                ),
            ));
        }
        let gait: Gait = entry_gait(&self.gait).map_err(|e| field("gait", e.to_string()))?;
        let subject = SubjectSetting {
            thesis_masses: self.subject.thesis_masses,
            body_mass_kg: self.subject.body_mass_kg,
            height_m: self.subject.height_m,
        };
        subject.check().map_err(|m| field("subject", m))?;
        let (hip, knee) = (self.springs.hip.clone(), self.springs.knee.clone());
        hip.check().map_err(|m| field("springs.hip", m))?;
        knee.check().map_err(|m| field("springs.knee", m))?;
        let method = crate::synthesis::Method::from_code(&self.synthesis.method).ok_or_else(|| {
            field(
                "synthesis.method",
                format!("`{}` is not `de` or `ga`", self.synthesis.method),
            )
        })?;
        let settings = StudySettings {
            speed_fraction: self.analysis.speed_fraction,
            xi_mm: self.analysis.xi_mm,
            min_transmission_deg: self.analysis.min_transmission_deg,
            hole_limit: self.analysis.hole_limit,
            synthesis: SynthesisSetting {
                budget_s: self.synthesis.budget_s,
                seed: self.synthesis.seed,
                max_link_mm: self.synthesis.max_link_mm,
                method,
                codesign_evaluations: self.synthesis.codesign_evaluations,
            },
            hardware: self.hardware.clone(),
        };
        settings.check().map_err(|m| field("analysis/synthesis", m))?;
        let doc = Document {
            design,
            gait: GaitSetting {
                gait,
                report: self.gait.report.clone(),
            },
            hip_spring: hip,
            knee_spring: knee,
            subject,
            settings,
            gait_set: Default::default(),
        };
        let Some(set) = &self.gait_set else {
            return Ok(doc);
        };
        // A section that says nothing (`[]`, `{}`, `others: []`) was meant as a set and
        // lost its gaits: loading it as one gait would hide that.
        if set.others.is_empty() && set.adjustable.is_empty() && set.own.is_none() {
            return Err(field(
                "gait_set",
                "an empty gait set (no further gaits under `others`, no adjustable parameters); \
                 list the set's other gaits under `others`, or remove the section for one gait"
                    .into(),
            ));
        }
        let mut others = Vec::with_capacity(set.others.len());
        for (i, o) in set.others.iter().enumerate() {
            let gait = entry_gait(&o.gait).map_err(|e| field(&format!("gait_set.others[{i}].gait"), e.to_string()))?;
            others.push(crate::gait::set::GaitCase {
                name: o.name.clone(),
                gait,
                weight: o.weight,
                cycle_s: o.cycle_s,
                subject: o.subject.clone(),
            });
        }
        let setting = crate::study::GaitSetSetting {
            others,
            adjustable: set.adjustable.clone(),
            objective: set.objective,
            own: set
                .own
                .as_ref()
                .map_or_else(Default::default, |o| crate::study::OwnGait {
                    name: o.name.clone(),
                    weight: o.weight,
                    cycle_s: o.cycle_s,
                    subject: o.subject.clone(),
                }),
        };
        crate::study::apply(&doc, &crate::study::Command::SetGaitSet(Box::new(setting)))
            .map_err(|e| field("gait_set", e.to_string()))
    }
}

/// What a JSON file claims to be, from its `format` field (`exolink-project`,
/// `exolink-design`, `exolink-gait`).
pub fn format_of(text: &str) -> Option<String> {
    let v: serde_json::Value = serde_json::from_str(text).ok()?;
    v.get("format")?.as_str().map(str::to_string)
}

/// Opens a study: a project file, or a design file (then the thesis gait, subject
/// and default settings). Everything is checked before anything is returned.
pub fn load(path: &Path) -> Result<Document, ProjectError> {
    let io = |m: String| ProjectError::Io {
        path: path.to_path_buf(),
        message: m,
    };
    let text = crate::files::read_text_capped(path, MAX_PROJECT_BYTES, "project files").map_err(|e| io(e.reason()))?;
    from_json(&text, path)
}

/// A study from JSON text (a project or a design file); `path` names it in errors.
pub fn from_json(text: &str, path: &Path) -> Result<Document, ProjectError> {
    // A `.exoproj` is a project whatever its text: a broken one gets the project
    // reader's error, not the design reader's.
    let named_project = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("exoproj"));
    match format_of(text).as_deref() {
        Some(PROJECT_FORMAT) => {}
        _ if named_project => {}
        _ => {
            return Design::from_json(text)
                .map(Document::new)
                .map_err(|error| ProjectError::Design {
                    path: path.to_path_buf(),
                    error,
                });
        }
    }
    let f: ProjectFile = serde_json::from_str(text).map_err(|e| ProjectError::Field {
        path: path.to_path_buf(),
        field: format!("line {}, column {}", e.line(), e.column()),
        message: e.to_string().split(" at line ").next().unwrap_or_default().to_string(),
    })?;
    if f.format != PROJECT_FORMAT {
        return Err(ProjectError::Field {
            path: path.to_path_buf(),
            field: "format".into(),
            message: format!("`{}` is not `{PROJECT_FORMAT}`", f.format),
        });
    }
    if f.schema_version != PROJECT_SCHEMA_VERSION {
        return Err(ProjectError::Field {
            path: path.to_path_buf(),
            field: "schema_version".into(),
            message: format!(
                "{} is not supported (this build reads {PROJECT_SCHEMA_VERSION})",
                f.schema_version
            ),
        });
    }
    f.to_document(path)
}

/// Saves a study atomically (a temporary file renamed over `path`): a reader sees the
/// old file or the new one, never half of one.
pub fn save(doc: &Document, path: &Path) -> Result<(), ProjectError> {
    crate::files::write_atomic(path, ProjectFile::of(doc).to_json().as_bytes()).map_err(|e| ProjectError::Io {
        path: path.to_path_buf(),
        message: e.reason(),
    })
}

/// Loads a reference gait for a study: a thesis-style table
/// (`gait_cycle_percent,<joint>_<unit>,…` with plain joint names) as it is, an `exolink-gait` file, or any lab
/// file the importer reads (CSV, OpenSim `.mot`/`.sto`, C3D, GCD, spreadsheets) with its
/// import report.
pub fn load_gait(path: &Path) -> Result<GaitSetting, crate::gait::import::ImportError> {
    load_gait_with(path, &crate::gait::import::ImportOptions::default())
}

/// [`load_gait`] read as `opts` say (side, sheet, group, force plates): a thesis-style
/// table is read as it is only under the default options.
pub fn load_gait_with(
    path: &Path,
    opts: &crate::gait::import::ImportOptions,
) -> Result<GaitSetting, crate::gait::import::ImportError> {
    let r = crate::gait::import::read(path, opts)?;
    Ok(GaitSetting {
        gait: r.gait,
        report: r.report,
    })
}

/// The gaits of one `--gait` argument: every gait of an `exolink-gait-set` file (its
/// files relative to it), one per subject of a long table (a `subject` or `speed`
/// column), or the one gait of any other gait file ([`load_gait`]), named by the
/// file's stem.
pub fn load_gait_cases(path: &Path) -> Result<Vec<crate::gait::set::GaitCase>, crate::gait::set::SetError> {
    use crate::gait::import::{FileKind, ImportOptions, Source};
    use crate::gait::set::{GaitCase, SetFile, is_long_table, split_long_table};
    let src = Source::open(path)?;
    let opts = ImportOptions::default();
    match src.kind {
        FileKind::GaitSet => {
            let f = SetFile::parse(src.text()?, &src.name)?;
            let dir = path.parent().unwrap_or(Path::new("."));
            let mut cases = Vec::new();
            for e in &f.gaits {
                let inner = dir.join(&e.file);
                // A set's entries are gaits, never sets (no loops of sets).
                let read = if inner.extension().is_some_and(|x| x.eq_ignore_ascii_case("json")) {
                    let g = load_gait(&inner)?;
                    vec![GaitCase::new(&stem(&inner), g.gait)]
                } else {
                    load_gait_cases(&inner)?
                };
                cases.extend(e.apply(read, &src.name)?);
            }
            return Ok(cases);
        }
        FileKind::Table if matches!(src.ext.as_str(), "csv" | "txt") && src.text().is_ok_and(is_long_table) => {
            return split_long_table(src.text()?, &src.name, &opts);
        }
        FileKind::Workbook | FileKind::TextNamedWorkbook => {
            // A workbook of several groups (speeds, conditions) is one gait per group.
            let groups = crate::gait::import::spreadsheet_groups(src.bytes(), &src.name, &opts).unwrap_or_default();
            if groups.len() > 1 {
                return groups
                    .iter()
                    .map(|g| {
                        let one = ImportOptions {
                            group: Some(g.clone()),
                            ..opts.clone()
                        };
                        let (gait, _) =
                            crate::gait::import::from_spreadsheet(src.bytes(), &format!("{} ({g})", src.name), &one)?;
                        Ok(GaitCase::new(g, gait))
                    })
                    .collect();
            }
        }
        _ => {}
    }
    Ok(vec![GaitCase::new(&stem(path), src.gait(&opts)?.gait)])
}

/// Whether `path` is an `exolink-gait-set` file (a `.json` that says so).
pub fn is_gait_set_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"))
        && crate::files::read_text_capped(path, crate::gait::import::MAX_GAIT_BYTES, "gait files")
            .is_ok_and(|t| t.contains("\"exolink-gait-set\""))
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into_owned())
}

/// The subject data a gait file carries: an `exolink-gait` file written by
/// `exolink gait import --thigh/--body-mass/--height` (other formats carry none).
pub fn gait_file_subject(path: &Path) -> Option<crate::gait::import::SubjectData> {
    crate::gait::import::Source::open(path).ok()?.subject()
}

/// `doc` with the gait of `path` ([`load_gait`]) and the subject data the file carries
/// ([`gait_file_subject`]): body mass (the de Leva segments then replace the thesis
/// subject), height and thigh length (the design's fixed thigh parameter). Returns the
/// study and a line per subject value taken; a value the study cannot take is an error
/// naming it, and nothing is changed.
pub fn with_gait_file(doc: &Document, path: &Path) -> Result<(Document, Vec<String>), String> {
    with_gait_file_read(doc, path, &crate::gait::import::ImportOptions::default())
}

/// [`with_gait_file`] with the file read as `opts` say ([`load_gait_with`]).
pub fn with_gait_file_read(
    doc: &Document,
    path: &Path,
    opts: &crate::gait::import::ImportOptions,
) -> Result<(Document, Vec<String>), String> {
    let named = |m: String| format!("{}: {m}", path.display());
    let mut out = doc.clone();
    // One read: the gait and the subject it carries.
    let read = crate::gait::import::read(path, opts).map_err(|e| e.to_string())?;
    out.gait = GaitSetting {
        gait: read.gait,
        report: read.report,
    };
    let mut taken = Vec::new();
    let Some(s) = read.subject else {
        return Ok((out, taken));
    };
    if let Some(kg) = s.body_mass_kg {
        out.subject.thesis_masses = false;
        out.subject.body_mass_kg = kg;
        taken.push(format!("body mass {kg} kg"));
    }
    if let Some(m) = s.height_m {
        out.subject.height_m = Some(m);
        taken.push(format!("height {m} m"));
    }
    out.subject.check().map_err(named)?;
    if let Some(mm) = s.thigh_length_mm {
        let i = thigh_param(&out.design)
            .ok_or_else(|| named(format!("thigh length {mm} mm: this design has no fixed thigh length")))?;
        out.design
            .set_value(i, mm)
            .map_err(|e| named(format!("thigh length {mm} mm: {e}")))?;
        taken.push(format!("thigh length {mm} mm"));
    }
    Ok((out, taken))
}

/// Where [`save_result`] put a result, and what to tell the user.
#[derive(Clone, Debug, PartialEq)]
pub struct Saved {
    /// The file now holding the result.
    pub path: std::path::PathBuf,
    /// False when the result went beside the asked-for file instead of into it.
    pub replaced_as_asked: bool,
    /// One sentence for people: where it went and why.
    pub message: String,
}

/// Saves a synthesis `result` (fitness `fitness` under `problem`) to `out`, unless that would
/// replace a file with something worse: an infeasible result, or a feasible one with a
/// higher J than the feasible design already in `out` (compared under `problem`).
/// Such a result goes beside `out` (`mine.infeasible.json`, `mine.worse.json`) and
/// `out` is kept; `force` replaces `out` whatever the result.
pub fn save_result(
    problem: &crate::synthesis::Problem,
    result: &Design,
    fitness: crate::synthesis::Fitness,
    out: &std::path::Path,
    force: bool,
) -> Result<Saved, crate::linkage::design::DesignError> {
    let existing = out
        .exists()
        .then(|| load(out).ok())
        .flatten()
        .and_then(|doc| problem.fitness_of(&doc.design.values));
    let divert = if force {
        None
    } else if !fitness.feasible() {
        out.exists().then_some("infeasible")
    } else {
        existing.filter(|e| e.feasible() && e.j < fitness.j).map(|_| "worse")
    };
    let path = match divert {
        Some(tag) => crate::linkage::design::sibling_path(out, tag),
        None => out.to_path_buf(),
    };
    result.save(&path)?;
    let (o, p) = (out.display(), path.display());
    let message = match (divert, existing) {
        (Some("worse"), Some(e)) => format!(
            "the result (J = {:.6}) is worse than the feasible design in {o} (J = {:.6}): that file is kept and the result was written to {p} (--force replaces it)",
            fitness.j, e.j
        ),
        (Some(_), _) => format!(
            "the result is infeasible: {o} is kept as it was and the result was written to {p} (--force replaces it)"
        ),
        (None, _) => format!("wrote {p}"),
    };
    Ok(Saved {
        path,
        replaced_as_asked: divert.is_none(),
        message,
    })
}

//! Designs and their JSON files.
//!
//! A [`Design`] is a linkage topology plus one value per parameter. On disk it is JSON
//! with a format name and schema version, units in the field names (`length_mm`,
//! `angle_rad`, `bounds_mm`, ...), and the topology spelled out as named steps so that
//! any generated type can be saved. Reading checks syntax, fields (no missing or extra
//! ones), names, solve order, degree of freedom, values, and that the linkage assembles
//! over the whole cycle; every error names the field, element, dyad or phase. Saving
//! writes a temporary file beside the target and renames it over the target.

use crate::linkage::kinematics::{KinematicsError, Prepared};
use crate::linkage::model::{Direction, Linkage, LinkageBuilder, ModelError, ParamError, Unit};
use crate::linkage::sweep::{DEFAULT_SWEEP_SAMPLES, sweep};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `format` string every design file carries.
pub const FORMAT_NAME: &str = "exolink-design";
/// The schema version this build reads and writes.
pub const SCHEMA_VERSION: u32 = 1;
/// Largest design file accepted (bytes).
pub const MAX_FILE_BYTES: u64 = 4 * 1024 * 1024;
/// The embedded default: the thesis's type D in configuration D112.
pub const THESIS_DESIGN_JSON: &str = include_str!("../../assets/designs/thesis_d112.json");
/// A second embedded example: the thesis's driving four-bar for the hip alone.
pub const FOURBAR_HIP_JSON: &str = include_str!("../../assets/designs/fourbar_hip.json");

/// A linkage design: topology, parameter values and descriptive text.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// Display name.
    pub name: String,
    /// Linkage type name (e.g. `D`), empty if none.
    pub type_name: String,
    /// Free text.
    pub description: String,
    /// The topology.
    pub linkage: Linkage,
    /// One value per [`Linkage::params`] entry, in its unit (mm or rad).
    pub values: Vec<f64>,
}

/// Why a design could not be read, written or used.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// The file could not be read or written, or is larger than [`MAX_FILE_BYTES`].
    #[error(transparent)]
    File(#[from] crate::files::FileError),
    /// JSON syntax or schema error (missing, extra or mistyped field, unknown element).
    #[error("design file, line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// serde's description.
        message: String,
    },
    /// Not an exolink design, or a schema version this build does not read.
    #[error("design file: {0}")]
    Format(String),
    /// A field with a bad value.
    #[error("design file, {field}: {message}")]
    Field {
        /// JSON path, e.g. `parameters[3].length_mm`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The topology is inconsistent.
    #[error("design file, {field}: {error}")]
    Model {
        /// JSON path of the element.
        field: String,
        /// The problem.
        error: ModelError,
    },
    /// The parameter values do not fit the topology.
    #[error("design file: {0}")]
    Params(ParamError),
    /// The linkage cannot assemble somewhere in the cycle.
    #[error("design `{design}`: {error}")]
    Assembly {
        /// The design's name.
        design: String,
        /// Which dyad and where.
        error: KinematicsError,
    },
}

impl From<ParamError> for DesignError {
    fn from(e: ParamError) -> Self {
        DesignError::Params(e)
    }
}

// ---- On-disk schema (strings, units in field names) ----

/// On-disk form of a design (schema version 1).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    /// Always [`FORMAT_NAME`].
    pub format: String,
    /// Always [`SCHEMA_VERSION`] for this build.
    pub schema_version: u32,
    /// Display name.
    pub name: String,
    /// Linkage type name.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub type_name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The flat parameter vector, in order.
    pub parameters: Vec<ParamEntry>,
    /// Moving links.
    pub links: Vec<LinkEntry>,
    /// Solve steps, in order.
    pub steps: Vec<StepEntry>,
    /// Output angles.
    pub outputs: Vec<OutputEntry>,
    /// Which parts are the user's thigh and shank; absent, they follow from the
    /// structure (see [`crate::linkage::leg::Leg::find`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg: Option<crate::linkage::leg::LegEntry>,
}

/// One parameter: exactly one of `length_mm` / `angle_rad`, with matching bounds.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParamEntry {
    /// Unique name.
    pub name: String,
    /// Value of a length parameter (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_mm: Option<f64>,
    /// Value of an angle parameter (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_rad: Option<f64>,
    /// Synthesis bounds of a length (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds_mm: Option<[f64; 2]>,
    /// Synthesis bounds of an angle (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds_rad: Option<[f64; 2]>,
    /// A fixed input (never optimised).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub fixed: bool,
    /// What it is.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub meaning: String,
}

/// A moving link.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LinkEntry {
    /// Unique name.
    pub name: String,
    /// Its joints.
    pub joints: Vec<String>,
}

pub use crate::linkage::groups::StepEntry;

/// An output angle.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputEntry {
    /// Name (matched to gait columns).
    pub name: String,
    /// Measured direction (two joints on one link).
    pub direction: [String; 2],
    /// Reference direction; absent = the ground's +x axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_to: Option<[String; 2]>,
    /// Constant offset (rad).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub offset_rad: f64,
    /// Parameters added with coefficients.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub offset_params: Vec<OffsetParamEntry>,
}

/// A parameter term of an output offset.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OffsetParamEntry {
    /// Angle parameter.
    pub param: String,
    /// Coefficient.
    pub coefficient: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn field_err(field: String, message: impl Into<String>) -> DesignError {
    DesignError::Field {
        field,
        message: message.into(),
    }
}

impl DesignFile {
    /// Parses JSON text (syntax and schema only).
    pub fn parse(text: &str) -> Result<DesignFile, DesignError> {
        // Check the format header first so a foreign JSON file gets a plain answer.
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(text) {
            match v.get("format").and_then(|f| f.as_str()) {
                Some(FORMAT_NAME) => {}
                Some(other) => {
                    return Err(DesignError::Format(format!(
                        "format is `{other}`, expected `{FORMAT_NAME}`"
                    )));
                }
                None if v.is_object() => {
                    return Err(DesignError::Format(format!(
                        "no `format` field; not an {FORMAT_NAME} file"
                    )));
                }
                None => return Err(DesignError::Format("the top level must be a JSON object".into())),
            }
            match v.get("schema_version").and_then(|s| s.as_u64()) {
                Some(n) if n == u64::from(SCHEMA_VERSION) => {}
                Some(n) => {
                    return Err(DesignError::Format(format!(
                        "schema_version {n} is not supported (this build reads {SCHEMA_VERSION})"
                    )));
                }
                None => {}
            }
        }
        serde_json::from_str(text).map_err(|e| DesignError::Syntax {
            line: e.line(),
            column: e.column(),
            message: e.to_string().split(" at line ").next().unwrap_or_default().to_string(),
        })
    }

    /// Pretty JSON text, newline-terminated.
    pub fn to_json(&self) -> String {
        // Invariant: these plain structs of strings, finite floats and vectors always
        // serialise.
        match serde_json::to_string_pretty(self) {
            Ok(mut s) => {
                s.push('\n');
                s
            }
            Err(e) => unreachable!("design file serialisation cannot fail: {e}"),
        }
    }

    /// Compiles into a [`Design`], checking every element (the `format` and
    /// `schema_version` too, wherever the file was read from: alone or inside a
    /// project); does not check assembly.
    pub fn to_design(&self) -> Result<Design, DesignError> {
        if self.format != FORMAT_NAME || self.schema_version != SCHEMA_VERSION {
            return Err(DesignError::Format(format!(
                "format `{}` version {} is not {FORMAT_NAME} version {SCHEMA_VERSION}",
                self.format, self.schema_version
            )));
        }
        let mut b = LinkageBuilder::new();
        let mut values = Vec::with_capacity(self.parameters.len());
        for (i, p) in self.parameters.iter().enumerate() {
            let at = |f: &str| format!("parameters[{i}] (`{}`).{f}", p.name);
            let (unit, value, bounds) = match (p.length_mm, p.angle_rad) {
                (Some(v), None) => {
                    if p.bounds_rad.is_some() {
                        return Err(field_err(at("bounds_rad"), "a length takes bounds_mm"));
                    }
                    if !(v.is_finite() && v > 0.0) {
                        return Err(field_err(
                            at("length_mm"),
                            format!("must be a positive finite length, got {}", crate::text::num(v)),
                        ));
                    }
                    (Unit::Millimetre, v, p.bounds_mm.unwrap_or([10.0, 600.0]))
                }
                (None, Some(v)) => {
                    if p.bounds_mm.is_some() {
                        return Err(field_err(at("bounds_mm"), "an angle takes bounds_rad"));
                    }
                    if !v.is_finite() {
                        return Err(field_err(at("angle_rad"), "must be finite"));
                    }
                    (Unit::Radian, v, p.bounds_rad.unwrap_or([0.0, std::f64::consts::TAU]))
                }
                (Some(_), Some(_)) => {
                    return Err(field_err(
                        at("length_mm"),
                        "give either length_mm or angle_rad, not both",
                    ));
                }
                (None, None) => {
                    return Err(field_err(
                        format!("parameters[{i}] (`{}`)", p.name),
                        "needs a value: length_mm or angle_rad",
                    ));
                }
            };
            b.param(&p.name, unit, &p.meaning, (bounds[0], bounds[1]), p.fixed)
                .map_err(|error| DesignError::Model {
                    field: format!("parameters[{i}]"),
                    error,
                })?;
            values.push(value);
        }
        for (i, l) in self.links.iter().enumerate() {
            let joints: Vec<&str> = l.joints.iter().map(String::as_str).collect();
            b.link(&l.name, &joints).map_err(|error| DesignError::Model {
                field: format!("links[{i}]"),
                error,
            })?;
        }
        for (i, s) in self.steps.iter().enumerate() {
            let r = s.add_to(&mut b);
            r.map_err(|error| DesignError::Model {
                field: format!("steps[{i}]"),
                error,
            })?;
        }
        for (i, o) in self.outputs.iter().enumerate() {
            let terms: Vec<(&str, f64)> = o
                .offset_params
                .iter()
                .map(|t| (t.param.as_str(), t.coefficient))
                .collect();
            b.output(
                &o.name,
                (&o.direction[0], &o.direction[1]),
                o.relative_to.as_ref().map(|r| (r[0].as_str(), r[1].as_str())),
                o.offset_rad,
                &terms,
            )
            .map_err(|error| DesignError::Model {
                field: format!("outputs[{i}]"),
                error,
            })?;
        }
        let linkage = b.build().map_err(|error| DesignError::Model {
            field: "topology".into(),
            error,
        })?;
        let linkage = match &self.leg {
            None => linkage,
            Some(e) => {
                let leg = crate::linkage::leg::Leg::from_entry(e, &linkage).map_err(|error| DesignError::Model {
                    field: "leg".into(),
                    error,
                })?;
                linkage.with_leg(Some(leg)).map_err(|error| DesignError::Model {
                    field: "leg".into(),
                    error,
                })?
            }
        };
        linkage.check_values(&values)?;
        Ok(Design {
            name: self.name.clone(),
            type_name: self.type_name.clone(),
            description: self.description.clone(),
            linkage,
            values,
        })
    }
}

impl Design {
    /// The design's code: its type and one configuration digit per loop, as the thesis
    /// writes them (Fig. 3.4: `D112`); `atlas8-14 mode 21` where the type name ends in
    /// a digit.
    pub fn code(&self) -> String {
        let modes = self.linkage.configuration_code();
        if self.type_name.ends_with(|c: char| c.is_ascii_digit()) {
            format!("{} mode {modes}", self.type_name)
        } else {
            format!("{}{modes}", self.type_name)
        }
    }

    /// The embedded thesis design (type D, configuration D112).
    pub fn thesis() -> Design {
        embedded(THESIS_DESIGN_JSON)
    }

    /// The embedded hip-only four-bar example (thesis Table 4.2).
    pub fn fourbar_hip() -> Design {
        embedded(FOURBAR_HIP_JSON)
    }

    /// Parses, compiles and checks a design, including assembly over the whole cycle
    /// at [`DEFAULT_SWEEP_SAMPLES`] crank positions.
    pub fn from_json(text: &str) -> Result<Design, DesignError> {
        let d = DesignFile::parse(text)?.to_design()?;
        d.check_assembly(DEFAULT_SWEEP_SAMPLES)?;
        Ok(d)
    }

    /// Reads a design file (at most [`MAX_FILE_BYTES`]) and checks it fully.
    pub fn load(path: &Path) -> Result<Design, DesignError> {
        let text = crate::files::read_text_capped(path, MAX_FILE_BYTES, "design files")?;
        Design::from_json(&text)
    }

    /// Writes the design atomically: a temporary file in the same directory, flushed to
    /// disk, then renamed over `path`. On failure the old file is untouched.
    pub fn save(&self, path: &Path) -> Result<(), DesignError> {
        Ok(crate::files::write_atomic(path, self.to_file().to_json().as_bytes())?)
    }

    /// The design as JSON text.
    pub fn to_json(&self) -> String {
        self.to_file().to_json()
    }

    /// A design from a topology and values, checked (count, finiteness, positive
    /// lengths) — the way to build one outside this module.
    pub fn new(
        name: &str,
        type_name: &str,
        description: &str,
        linkage: Linkage,
        values: Vec<f64>,
    ) -> Result<Design, DesignError> {
        linkage.check_values(&values)?;
        Ok(Design {
            name: name.into(),
            type_name: type_name.into(),
            description: description.into(),
            linkage,
            values,
        })
    }

    /// Applies the values to the topology. The values must fit the linkage, as every
    /// constructor here ([`Design::new`], files, [`Design::set_value`]) ensures; a
    /// `Design` assembled field by field with bad values breaks that invariant.
    pub fn prepare(&self) -> Prepared<'_> {
        // Invariant: `values` were checked against `linkage` when the design was built,
        // and `set_value` keeps them valid.
        match self.linkage.prepare(&self.values) {
            Ok(p) => p,
            Err(e) => unreachable!("design values were validated: {e}"),
        }
    }

    /// Sets one parameter, refusing values the linkage cannot use (non-finite, or a
    /// non-positive length). Assembly is not checked here.
    pub fn set_value(&mut self, param: usize, value: f64) -> Result<(), ParamError> {
        let mut v = self.values.clone();
        let Some(slot) = v.get_mut(param) else {
            return Err(ParamError::Count {
                expected: self.values.len(),
                got: param + 1,
            });
        };
        *slot = value;
        self.linkage.check_values(&v)?;
        self.values = v;
        Ok(())
    }

    /// Value of the parameter called `name`.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.linkage.param_id(name).map(|i| self.values[i])
    }

    /// Checks that every dyad closes at `samples` evenly spaced phases; the error names
    /// the first failing dyad and phase.
    pub fn check_assembly(&self, samples: usize) -> Result<(), DesignError> {
        let sw = sweep(&self.prepare(), samples);
        match sw.first_failure {
            None => Ok(()),
            Some(error) => Err(DesignError::Assembly {
                design: self.name.clone(),
                error,
            }),
        }
    }

    /// The on-disk form.
    pub fn to_file(&self) -> DesignFile {
        let lk = &self.linkage;
        let jn = |j: usize| lk.joints[j].clone();
        let pn = |p: usize| lk.params[p].name.clone();
        let parameters = lk
            .params
            .iter()
            .zip(&self.values)
            .map(|(p, &v)| {
                let len = p.unit == Unit::Millimetre;
                ParamEntry {
                    name: p.name.clone(),
                    length_mm: len.then_some(v),
                    angle_rad: (!len).then_some(v),
                    bounds_mm: len.then_some([p.lower, p.upper]),
                    bounds_rad: (!len).then_some([p.lower, p.upper]),
                    fixed: p.fixed,
                    meaning: p.meaning.clone(),
                }
            })
            .collect();
        let links = lk
            .links
            .iter()
            .map(|l| LinkEntry {
                name: l.name.clone(),
                joints: l.joints.iter().map(|&j| jn(j)).collect(),
            })
            .collect();
        let steps = lk.steps.iter().map(|s| s.to_entry(lk)).collect();
        let dir = |d: Direction| match d {
            Direction::GroundX => None,
            Direction::Joints(a, b) => Some([jn(a), jn(b)]),
        };
        let outputs = lk
            .outputs
            .iter()
            .map(|o| OutputEntry {
                name: o.name.clone(),
                direction: dir(o.direction).unwrap_or_default(),
                relative_to: dir(o.relative_to),
                offset_rad: o.offset_rad,
                offset_params: o
                    .offset_params
                    .iter()
                    .map(|&(p, c)| OffsetParamEntry {
                        param: pn(p),
                        coefficient: c,
                    })
                    .collect(),
            })
            .collect();
        DesignFile {
            format: FORMAT_NAME.into(),
            schema_version: SCHEMA_VERSION,
            name: self.name.clone(),
            type_name: self.type_name.clone(),
            description: self.description.clone(),
            parameters,
            links,
            steps,
            outputs,
            leg: lk.leg.map(|l| l.to_entry(lk)),
        }
    }
}

fn embedded(text: &str) -> Design {
    // Invariant: embedded designs are valid; `tests/design_files.rs` loads each one.
    match Design::from_json(text) {
        Ok(d) => d,
        Err(e) => unreachable!("embedded design is invalid: {e}"),
    }
}

/// `path` with `tag` before its extension (`mine.json` → `mine.infeasible.json`):
/// where a result goes that must not replace the file at `path`.
pub fn sibling_path(path: &Path, tag: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(e) => format!("{stem}.{tag}.{}", e.to_string_lossy()),
        None => format!("{stem}.{tag}"),
    };
    path.with_file_name(name)
}

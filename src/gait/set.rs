//! Gait sets: the several reference gaits one machine must serve — walking speeds, or
//! patients — each with a name, a weight, its own cycle time and its subject's size.
//!
//! A set comes from a set file (`exolink-gait-set`, JSON: one entry per gait file), from
//! several gait files, or from one long table whose rows carry a subject (or speed)
//! column, such as the fda package's 39 boys (Olshen et al. 1989): one gait per value
//! of that column, in the order they first appear.

use super::Gait;
use super::import::{ImportError, ImportOptions, from_csv, split_cells};
use serde::{Deserialize, Serialize};

/// Columns that name the gait a row of a long table belongs to.
pub const GROUP_COLUMNS: [&str; 6] = ["subject", "name", "speed", "group", "trial", "patient"];

/// The most gaits a set holds: every gait multiplies the cost of an evaluation.
pub const MAX_GAITS: usize = 200;

/// Body size of the subject a gait was recorded from, where known.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSubject {
    /// Thigh length, hip to knee (mm): the machine's thigh is set to it for this gait.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thigh_mm: Option<f64>,
    /// Shank length, knee to ankle (mm), for the de Leva segments.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shank_mm: Option<f64>,
    /// Body mass (kg), for the de Leva segments.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_mass_kg: Option<f64>,
}

/// One gait of a set.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitCase {
    /// Its name in reports (a file's stem, a subject, a speed).
    pub name: String,
    /// The reference curves.
    pub gait: Gait,
    /// Weight in the mean objective (> 0).
    pub weight: f64,
    /// Duration of this gait's cycle at full speed (s), where the data or the user give
    /// it; the normal cycle otherwise.
    pub cycle_s: Option<f64>,
    /// The subject's size, where known.
    pub subject: CaseSubject,
}

/// Several gaits one machine must serve.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitSet {
    /// The gaits, in order; the first is the nominal one (the design's own values).
    pub cases: Vec<GaitCase>,
}

/// A set that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetError {
    /// A gait could not be read.
    #[error(transparent)]
    Import(#[from] ImportError),
    /// The set file is malformed.
    #[error("gait set {source_name}: {message}")]
    File {
        /// The file.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// A value of a gait is out of range.
    #[error("gait set, gait `{gait}`: {message}")]
    Case {
        /// The gait's name.
        gait: String,
        /// What is wrong.
        message: String,
    },
}

impl GaitCase {
    /// A gait with weight 1, no cycle time and no subject.
    pub fn new(name: &str, gait: Gait) -> GaitCase {
        GaitCase {
            name: name.into(),
            gait,
            weight: 1.0,
            cycle_s: None,
            subject: CaseSubject::default(),
        }
    }
}

impl GaitSet {
    /// A set of one gait.
    pub fn single(name: &str, gait: Gait) -> GaitSet {
        GaitSet {
            cases: vec![GaitCase::new(name, gait)],
        }
    }

    /// Checks names (unique, not empty), weights (finite, > 0), cycle times (0.2–20 s)
    /// and subject sizes (thigh and shank 100–800 mm, mass 5–300 kg).
    pub fn check(&self) -> Result<(), SetError> {
        if self.cases.is_empty() || self.cases.len() > MAX_GAITS {
            return Err(SetError::File {
                source_name: "(set)".into(),
                message: format!("a set holds 1 to {MAX_GAITS} gaits, got {}", self.cases.len()),
            });
        }
        for (i, c) in self.cases.iter().enumerate() {
            let bad = |message: String| {
                Err(SetError::Case {
                    gait: c.name.clone(),
                    message,
                })
            };
            if c.name.trim().is_empty() {
                return bad("has no name".into());
            }
            if self.cases[..i].iter().any(|o| o.name == c.name) {
                return bad("is named twice".into());
            }
            if !(c.weight.is_finite() && c.weight > 0.0 && c.weight <= 1e6) {
                return bad(format!("weight must be > 0, got {}", c.weight));
            }
            let ranges = [
                ("cycle time (s)", c.cycle_s, 0.2, 20.0),
                ("thigh (mm)", c.subject.thigh_mm, 100.0, 800.0),
                ("shank (mm)", c.subject.shank_mm, 100.0, 800.0),
                ("body mass (kg)", c.subject.body_mass_kg, 5.0, 300.0),
            ];
            for (what, v, lo, hi) in ranges {
                if let Some(v) = v
                    && !(v.is_finite() && (lo..=hi).contains(&v))
                {
                    return bad(format!("{what} must be {lo}–{hi}, got {v}"));
                }
            }
        }
        Ok(())
    }

    /// The weights, normalised to sum 1.
    pub fn normalised_weights(&self) -> Vec<f64> {
        let total: f64 = self.cases.iter().map(|c| c.weight).sum();
        self.cases.iter().map(|c| c.weight / total).collect()
    }
}

/// The group column of a long table's header and its index, if it has one.
fn group_column(header: &str) -> Option<usize> {
    split_cells(header.trim())
        .iter()
        .position(|c| GROUP_COLUMNS.contains(&c.trim_matches('"').to_ascii_lowercase().as_str()))
}

/// Whether a CSV table holds several gaits: its header has a [`GROUP_COLUMNS`] column.
pub fn is_long_table(text: &str) -> bool {
    text.lines()
        .find(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .and_then(group_column)
        .is_some()
}

/// Splits a long table (a header with a [`GROUP_COLUMNS`] column, rows of several
/// gaits) into one gait per value of that column, each imported as a table of its own
/// (its phase and angle columns, units from the header as for any table).
pub fn split_long_table(text: &str, source: &str, opts: &ImportOptions) -> Result<Vec<GaitCase>, SetError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let file_error = |message: String| SetError::File {
        source_name: source.into(),
        message,
    };
    let (_, header) = lines.next().ok_or_else(|| file_error("no header row".into()))?;
    let g = group_column(header).ok_or_else(|| file_error(format!("no column named {}", GROUP_COLUMNS.join(", "))))?;
    let keep = |cells: &[&str]| -> String {
        cells
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != g)
            .map(|(_, c)| *c)
            .collect::<Vec<_>>()
            .join(",")
    };
    let head = keep(&split_cells(header.trim()));
    let mut groups: Vec<(String, String)> = Vec::new();
    for (ln, l) in lines {
        let cells = split_cells(l.trim());
        let Some(name) = cells.get(g).map(|c| c.trim_matches('"').to_string()) else {
            return Err(file_error(format!("line {}: no {} cell", ln + 1, GROUP_COLUMNS[0])));
        };
        let at = match groups.iter().position(|(n, _)| *n == name) {
            Some(i) => i,
            None => {
                if groups.len() == MAX_GAITS {
                    return Err(file_error(format!("more than {MAX_GAITS} gaits")));
                }
                groups.push((name, format!("{head}\n")));
                groups.len() - 1
            }
        };
        groups[at].1.push_str(&keep(&cells));
        groups[at].1.push('\n');
    }
    if groups.is_empty() {
        return Err(file_error("no rows".into()));
    }
    groups
        .into_iter()
        .map(|(name, table)| {
            let (gait, _) = from_csv(&table, &format!("{source} ({name})"), opts)?;
            Ok(GaitCase::new(&name, gait))
        })
        .collect()
}

/// One entry of a set file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetEntry {
    /// The gait file, relative to the set file (any format a study reads).
    pub file: String,
    /// The name (default: the file's stem, or each subject of a long table).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Only this subject of a long table (default: every subject, one gait each).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subject: Option<String>,
    /// Weight in the mean objective (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight: Option<f64>,
    /// Cycle time at full speed (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycle_s: Option<f64>,
    /// The subject's size.
    #[serde(default, flatten)]
    pub size: CaseSubject,
}

/// The `exolink-gait-set` file (schema version 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetFile {
    /// Always `exolink-gait-set`.
    pub format: String,
    /// Schema version (1).
    pub schema_version: u32,
    /// The gaits.
    pub gaits: Vec<SetEntry>,
}

impl SetFile {
    /// Parses and checks the header of a set file.
    pub fn parse(text: &str, source: &str) -> Result<SetFile, SetError> {
        let f: SetFile = serde_json::from_str(text).map_err(|e| SetError::File {
            source_name: source.into(),
            message: e.to_string(),
        })?;
        if f.format != "exolink-gait-set" || f.schema_version != 1 {
            return Err(SetError::File {
                source_name: source.into(),
                message: format!(
                    "format `{}` version {} is not exolink-gait-set version 1",
                    f.format, f.schema_version
                ),
            });
        }
        if f.gaits.is_empty() {
            return Err(SetError::File {
                source_name: source.into(),
                message: "no gaits".into(),
            });
        }
        Ok(f)
    }
}

impl SetEntry {
    /// `cases` (read from this entry's file) with the entry's name, subject pick,
    /// weight, cycle time and size applied.
    pub fn apply(&self, mut cases: Vec<GaitCase>, source: &str) -> Result<Vec<GaitCase>, SetError> {
        if let Some(s) = &self.subject {
            cases.retain(|c| &c.name == s);
            if cases.is_empty() {
                return Err(SetError::File {
                    source_name: source.into(),
                    message: format!("no subject `{s}` in {}", self.file),
                });
            }
        }
        let one = cases.len() == 1;
        for c in &mut cases {
            if let (Some(n), true) = (&self.name, one) {
                c.name = n.clone();
            }
            c.weight = self.weight.unwrap_or(1.0);
            c.cycle_s = self.cycle_s;
            c.subject = self.size.clone();
        }
        Ok(cases)
    }
}

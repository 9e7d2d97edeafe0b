//! Gait import: CSV tables, OpenSim motion/storage files (`.mot`, `.sto`) and C3D
//! files with joint angles, cut to one stride, resampled to a phase grid and checked;
//! and the `exolink-gait` JSON file that carries a gait with its subject data.

use crate::gait::{Gait, GaitJoint, thesis_limits};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;

mod across;
mod gcd;
pub mod grf;
mod read;
mod sheet;
mod strides;
pub use gcd::from_gcd;
pub use read::{FileKind, GaitRead, Source, read};
pub use sheet::{from_spreadsheet, sheet_names, spreadsheet_groups};
use strides::{Averaged, lerp, mean_sd, outliers, periodic_curve, sample_stride};
pub use strides::{KINEMATIC_STRIKE_ERROR, StrikeError, kinematic_heel_strikes};

/// Largest gait file read (bytes).
pub const MAX_GAIT_BYTES: u64 = 64 * 1024 * 1024;

/// Which leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// The right leg (the thesis's exoskeleton).
    #[default]
    Right,
    /// The left leg.
    Left,
}

/// Angle unit of the source.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AngleUnit {
    /// Degrees.
    Degrees,
    /// Radians.
    Radians,
    /// Hundredths of a radian (thesis Table 4.1).
    CentiRadians,
}

impl std::fmt::Display for AngleUnit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            AngleUnit::Degrees => "degrees",
            AngleUnit::Radians => "radians",
            AngleUnit::CentiRadians => "hundredths of a radian",
        })
    }
}

impl AngleUnit {
    fn to_rad(self) -> f64 {
        match self {
            AngleUnit::Degrees => PI / 180.0,
            AngleUnit::Radians => 1.0,
            AngleUnit::CentiRadians => 0.01,
        }
    }
}

/// What the first column measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeBase {
    /// Time in seconds.
    Seconds,
    /// Gait phase in percent (0–100).
    Percent,
    /// Gait phase as a fraction (0–1).
    Fraction,
}

impl std::fmt::Display for TimeBase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TimeBase::Seconds => "seconds",
            TimeBase::Percent => "percent of the cycle",
            TimeBase::Fraction => "fraction of the cycle",
        })
    }
}

/// How to read a source.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ImportOptions {
    /// Leg to take (picks `_r`/`_l` columns and C3D labels).
    pub side: Side,
    /// Hip column name (default: found by name).
    pub hip: Option<String>,
    /// Knee column name (default: found by name).
    pub knee: Option<String>,
    /// Unit of the angles (default: from the header, else detected by magnitude).
    pub units: Option<AngleUnit>,
    /// One stride: start and end in the source's own time base (s, %, or fraction).
    /// Default for recordings: every stride between consecutive heel strikes of the
    /// side (from the file's events, else from the kinematics), averaged; for tables:
    /// the whole table as one cycle.
    pub stride: Option<(f64, f64)>,
    /// Phase points of the result (default 21: 0, 5, …, 100 %; 4 to 10 000).
    pub points: Option<usize>,
    /// Which group of mean/SD columns a long-layout spreadsheet gives (e.g. a speed such
    /// as `Free`; default: the only one).
    pub group: Option<String>,
    /// Which sheet of a workbook, by name or by number from 1 (default: the first that
    /// holds hip and knee).
    pub sheet: Option<String>,
    /// Ground reactions that place the heel strikes of a recording without events: an
    /// OpenSim `.mot`/`.sto` of forces, or its external-loads `.xml` ([`grf`]).
    pub grf: Option<std::path::PathBuf>,
    /// Vertical force (N) whose rising crossing is a heel strike (default
    /// [`grf::DEFAULT_THRESHOLD_N`]).
    pub contact_threshold_n: Option<f64>,
    /// Heel strikes (s) of the side from another source, with what they are (set by
    /// [`import_path`] from [`ImportOptions::grf`]); they replace the kinematic estimate.
    pub strikes: Option<(String, Vec<f64>)>,
}

/// What the importer did, to show before the gait is used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImportReport {
    /// Source format.
    pub format: String,
    /// Columns used: time/phase, hip, knee.
    pub columns: [String; 3],
    /// First column's meaning.
    pub time_base: TimeBase,
    /// Unit of the angles and whether it was detected (not stated).
    pub units: AngleUnit,
    /// True when the unit was detected from magnitudes.
    pub units_detected: bool,
    /// True when the knee was negated (OpenSim's knee is negative in flexion).
    pub knee_negated: bool,
    /// The (first) stride used, in the source's time base.
    pub stride: [f64; 2],
    /// How the stride was chosen.
    pub stride_from: String,
    /// Every stride averaged into the gait, in the source's time base.
    #[serde(default)]
    pub strides: Vec<[f64; 2]>,
    /// Strides set aside, each with its start and end and why.
    #[serde(default)]
    pub excluded_strides: Vec<String>,
    /// Columns of the SD band (hip, knee), when a table gave them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sd_columns: Option<[String; 2]>,
    /// Source samples inside the (first) stride.
    pub samples_in_stride: usize,
    /// End-minus-start angle (rad) per joint over the stride (0 for perfect periodicity).
    pub periodicity_gap_rad: [f64; 2],
    /// Problems worth a look.
    pub warnings: Vec<String>,
    /// The sheet of a workbook that was read, and why that one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sheet: Option<String>,
}

/// Why a gait cannot be imported.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportError {
    /// File trouble.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What happened.
        message: String,
    },
    /// A problem at a line (1-based) and column (1-based; 0 = the whole line).
    #[error("{source_name}, line {line}, column {column}: {message}")]
    At {
        /// The source.
        source_name: String,
        /// Line.
        line: usize,
        /// Column.
        column: usize,
        /// What.
        message: String,
    },
    /// A problem with the data as a whole.
    #[error("{source_name}: {message}")]
    Data {
        /// The source.
        source_name: String,
        /// What.
        message: String,
    },
}

/// A table of numbers with named columns and the line each row came from.
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
    lines: Vec<usize>,
}

pub(crate) fn split_cells(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else if line.contains('\t') {
        line.split('\t').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// Parses a header row and numeric rows from `lines` (line numbers 1-based).
fn parse_table<'a>(src: &str, mut lines: impl Iterator<Item = (usize, &'a str)>) -> Result<Table, ImportError> {
    let at = |line: usize, column: usize, message: String| ImportError::At {
        source_name: src.into(),
        line,
        column,
        message,
    };
    let (hline, header) = lines
        .by_ref()
        .find(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .ok_or_else(|| ImportError::Data {
            source_name: src.into(),
            message: "no header row".into(),
        })?;
    let names: Vec<String> = split_cells(header.trim())
        .iter()
        .map(|s| s.trim_matches('"').to_string())
        .collect();
    if names.len() < 2 {
        return Err(at(hline, 0, "need a header with at least two columns".into()));
    }
    let mut rows = Vec::new();
    let mut line_nos = Vec::new();
    for (ln, l) in lines {
        let t = l.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        if rows.len() >= 1_000_000 {
            return Err(at(ln, 0, "more than 1 000 000 rows".into()));
        }
        let cells = split_cells(t);
        if cells.len() != names.len() {
            return Err(at(
                ln,
                0,
                format!("expected {} columns, found {}", names.len(), cells.len()),
            ));
        }
        let mut row = Vec::with_capacity(cells.len());
        for (ci, c) in cells.iter().enumerate() {
            let v: f64 = c
                .parse()
                .map_err(|_| at(ln, ci + 1, format!("`{c}` is not a number")))?;
            if !v.is_finite() {
                return Err(at(ln, ci + 1, "value is not finite".into()));
            }
            row.push(v);
        }
        rows.push(row);
        line_nos.push(ln);
    }
    if rows.len() < 4 {
        return Err(ImportError::Data {
            source_name: src.into(),
            message: format!("need at least 4 data rows, found {}", rows.len()),
        });
    }
    Ok(Table {
        names,
        rows,
        lines: line_nos,
    })
}

/// The unit a column name states, and the name without it.
fn unit_of(name: &str) -> (String, Option<AngleUnit>) {
    let lower = name.to_lowercase();
    for (suffix, unit) in [
        ("_1e-2rad", AngleUnit::CentiRadians),
        ("_deg", AngleUnit::Degrees),
        ("(deg)", AngleUnit::Degrees),
        ("_rad", AngleUnit::Radians),
        ("(rad)", AngleUnit::Radians),
    ] {
        if let Some(stem) = lower.strip_suffix(suffix) {
            return (stem.trim().to_string(), Some(unit));
        }
    }
    // A unit word anywhere else in the name (`hip_angle_deg_mean`).
    let units = [
        ("1e-2rad", AngleUnit::CentiRadians),
        ("deg", AngleUnit::Degrees),
        ("degrees", AngleUnit::Degrees),
        ("rad", AngleUnit::Radians),
        ("radians", AngleUnit::Radians),
    ];
    let tokens: Vec<&str> = lower
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
        .filter(|w| !w.is_empty())
        .collect();
    for (word, unit) in units {
        if tokens.contains(&word) {
            let stem: Vec<&str> = tokens.iter().copied().filter(|w| *w != word).collect();
            return (stem.join("_"), Some(unit));
        }
    }
    (lower, None)
}

/// A unit that a column name states and that is not an angle (`hip_furlongs`,
/// `knee (mm)`): such a column is not a joint angle, whatever its values.
fn foreign_unit(name: &str) -> Option<String> {
    const NOT_ANGLES: [&str; 24] = [
        "mm", "cm", "m", "km", "in", "inch", "inches", "ft", "feet", "furlong", "furlongs", "n", "nm", "w", "j", "s",
        "ms", "kg", "g", "hz", "mps", "pct", "percent", "v",
    ];
    let lower = name.trim().to_lowercase();
    let bracketed = ['(', '['].iter().find_map(|&open| {
        let close = if open == '(' { ')' } else { ']' };
        let inner = lower.strip_suffix(close)?.rsplit_once(open)?.1.trim();
        Some(inner.to_string())
    });
    let last = bracketed.or_else(|| lower.rsplit_once('_').map(|(_, w)| w.trim().to_string()))?;
    NOT_ANGLES.contains(&last.as_str()).then_some(last)
}

/// The words of a column name (split at anything not a letter or digit).
fn words(stem: &str) -> Vec<&str> {
    stem.split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .collect()
}

/// True for a spread column (`sd`, `std`, `stdev`, `sem`) rather than an angle.
fn is_spread(stem: &str) -> bool {
    words(stem)
        .iter()
        .any(|w| matches!(*w, "sd" | "std" | "stdev" | "stddev" | "sem" | "se"))
}

/// The coordinate an OpenSim model-path column holds: `/jointset/hip_r/hip_flexion_r/value`
/// (as OpenSim 4 and Moco name them) is `hip_flexion_r`; a name without `/` is itself.
/// `None` for a path to anything but a coordinate's value (its `/speed`, `/accel`,
/// a `/forceset/…` or `/controls/…` column): those are never an angle.
fn model_coordinate(name: &str) -> Option<&str> {
    if !name.contains('/') {
        return Some(name);
    }
    let parts: Vec<&str> = name.split('/').map(str::trim).filter(|p| !p.is_empty()).collect();
    let first = parts.first()?.to_lowercase();
    if !matches!(first.as_str(), "jointset" | "coordinateset") && name.trim_start().starts_with('/') {
        return None;
    }
    match parts.as_slice() {
        [.., coordinate, last] if last.eq_ignore_ascii_case("value") => Some(coordinate),
        [.., last] if first == "jointset" || first == "coordinateset" => {
            let l = last.to_lowercase();
            (!matches!(l.as_str(), "speed" | "accel" | "acceleration" | "lambda" | "gamma")).then_some(last)
        }
        _ => None,
    }
}

/// How well column `name` fits `joint` on `side` (≤ 0: not at all).
fn column_score(name: &str, joint: &str, side: Side) -> i32 {
    let (own, other) = match side {
        Side::Right => (["_r", "right", "r_"], ["_l", "left", "l_"]),
        Side::Left => (["_l", "left", "l_"], ["_r", "right", "r_"]),
    };
    let Some(coordinate) = model_coordinate(name) else {
        return -1;
    };
    let (stem, _) = unit_of(coordinate);
    if !stem.contains(joint) {
        return -1;
    }
    // OpenSim's own coordinate names win over look-alikes (`knee_angle_r_beta`).
    let tag = if side == Side::Right { 'r' } else { 'l' };
    let exact = if joint == "hip" { "hip_flexion_" } else { "knee_angle_" };
    let mut s = if stem == format!("{exact}{tag}") { 11 } else { 1 };
    // Plug-in Gait and CGM put the side first: `RHipAngles`, `LKneeAngles`.
    let other_tag = if side == Side::Right { 'l' } else { 'r' };
    let prefixed = |t: char| stem.strip_prefix(t).is_some_and(|rest| rest.starts_with(joint));
    if own
        .iter()
        .any(|o| stem.ends_with(o) || stem.starts_with(o) || stem.contains(o))
        || prefixed(tag)
    {
        s += 4;
    }
    if other.iter().any(|o| stem.ends_with(o)) || prefixed(other_tag) {
        s -= 3;
    }
    if stem.contains("flex") || stem.contains("angle") {
        s += 1;
    }
    if words(&stem).iter().any(|w| matches!(*w, "mean" | "avg" | "average")) {
        s += 1;
    }
    if ["adduct", "rot", "moment", "vel", "power", "force"]
        .iter()
        .any(|w| stem.contains(w))
    {
        s -= 5;
    }
    s
}

/// Finds the angle column for `joint` (`hip` or `knee`) on `side`, and its SD column
/// when the table has one. Spread columns (SD, SEM) are never taken as angles; two
/// equally good candidates are an error that lists them.
fn find_column(
    names: &[String],
    joint: &str,
    side: Side,
    given: Option<&str>,
) -> Result<(usize, Option<usize>), String> {
    let best = |spread: bool| -> Result<Option<usize>, String> {
        let mut scored: Vec<(i32, usize)> = names
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, n)| is_spread(&unit_of(n).0) == spread)
            .map(|(i, n)| (column_score(n, joint, side), i))
            .filter(|s| s.0 > 0)
            .collect();
        scored.sort_by_key(|s| std::cmp::Reverse(s.0));
        match scored.as_slice() {
            [] => Ok(None),
            [a, b, ..] if a.0 == b.0 && !spread => {
                let tied: Vec<&str> = scored
                    .iter()
                    .filter(|s| s.0 == a.0)
                    .map(|s| names[s.1].as_str())
                    .collect();
                Err(format!(
                    "several columns could be the {joint}: {}; name one with --{joint}",
                    tied.join(", ")
                ))
            }
            [a, ..] => Ok(Some(a.1)),
        }
    };
    let angle = match given {
        Some(g) => names
            .iter()
            .position(|n| n == g)
            .ok_or_else(|| format!("no column `{g}` (columns: {})", names.join(", ")))?,
        None => best(false)?.ok_or_else(|| {
            format!(
                "no {joint} column (columns: {}); name one with --{joint}",
                names.join(", ")
            )
        })?,
    };
    Ok((angle, best(true)?))
}

/// A joint-angle recording or table in radians with its time base.
struct Series {
    format: String,
    columns: [String; 3],
    time_base: TimeBase,
    units: AngleUnit,
    units_detected: bool,
    knee_negated: bool,
    t: Vec<f64>,
    hip: Vec<f64>,
    knee: Vec<f64>,
    /// SD columns of a table (rad), with their names.
    sd: Option<([String; 2], Vec<f64>, Vec<f64>)>,
    /// Posterior pelvic tilt (rad), for finding heel strikes from the kinematics.
    pelvis: Option<Vec<f64>>,
    /// Heel strikes (s) of the chosen side from the file's events or a force plate,
    /// with what they are (`Right Foot Strike events`, `force-plate heel strikes (…)`).
    events: Option<(String, Vec<f64>)>,
    /// True when the events came from outside the file (a force plate): too few of
    /// them inside the data is then an error, not a fall-back to the kinematics.
    events_given: bool,
    /// Long stretches of missing data, bridged; strides overlapping one are set aside.
    gaps: Vec<Gap>,
    /// What the reader already noticed.
    warnings: Vec<String>,
}

/// A stated unit of radians over values that can only be degrees (beyond ±2π yet
/// within ±360) is a contradiction, reported with where the unit was stated.
fn stated_unit_fits(name: &str, unit: AngleUnit, values: &[f64], by_flag: bool, by_name: bool) -> Result<(), String> {
    let max = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if unit != AngleUnit::Radians || max <= std::f64::consts::TAU || max > 360.0 {
        return Ok(());
    }
    let stated = if by_flag {
        "--units says radians"
    } else if by_name {
        "its name says radians"
    } else {
        "the file's header says radians (inDegrees=no)"
    };
    Err(format!(
        "column `{name}`: {stated}, but its values reach {max:.1}, which only degrees can be; state the unit that is true (--units deg)"
    ))
}

/// Detects the unit from magnitudes: no human hip or knee moves more than ±3.5 rad,
/// so smaller values are radians; larger ones are degrees only when the source can
/// hold nothing else (`degrees_or_radians`), else unknown.
fn detect_units(values: &[f64], degrees_or_radians: bool) -> Option<AngleUnit> {
    let m = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if m <= 3.5 {
        Some(AngleUnit::Radians)
    } else {
        degrees_or_radians.then_some(AngleUnit::Degrees)
    }
}

/// The first column's meaning from its name (and, for a bare `phase`, its values).
fn time_base_of(src: &str, table: &Table, warnings: &mut Vec<String>) -> Result<TimeBase, ImportError> {
    let t_name = unit_of(&table.names[0]).0;
    if t_name.contains("time") {
        return Ok(TimeBase::Seconds);
    }
    if t_name.contains("percent") || t_name.contains('%') || t_name.contains("pct") {
        let max = table.rows.iter().map(|r| r[0]).fold(f64::NEG_INFINITY, f64::max);
        if max <= 1.0 + 1e-9 {
            warnings.push(format!(
                "`{}` says percent but runs 0–{max}: read as fractions of the cycle",
                table.names[0]
            ));
            return Ok(TimeBase::Fraction);
        }
        return Ok(TimeBase::Percent);
    }
    if t_name.contains("phase") || t_name.contains("cycle") {
        let max = table.rows.iter().map(|r| r[0]).fold(f64::NEG_INFINITY, f64::max);
        return Ok(if max > 1.5 {
            TimeBase::Percent
        } else {
            TimeBase::Fraction
        });
    }
    Err(ImportError::At {
        source_name: src.into(),
        line: 0,
        column: 1,
        message: format!(
            "first column `{}` must be time (s) or gait phase (% or fraction)",
            table.names[0]
        ),
    })
}

fn series_from_table(
    src: &str,
    format: &str,
    table: Table,
    opts: &ImportOptions,
    header_units: Option<AngleUnit>,
) -> Result<Series, ImportError> {
    let data = |m: String| ImportError::Data {
        source_name: src.into(),
        message: m,
    };
    let mut warnings = Vec::new();
    let time_base = time_base_of(src, &table, &mut warnings)?;
    if opts.strikes.is_some() && time_base != TimeBase::Seconds {
        warnings.push("the force-plate heel strikes are not used: a phase table is one cycle already".into());
    }
    let (hi, hsd) = find_column(&table.names, "hip", opts.side, opts.hip.as_deref()).map_err(data)?;
    let (ki, ksd) = find_column(&table.names, "knee", opts.side, opts.knee.as_deref()).map_err(data)?;
    if hi == ki {
        return Err(data(format!(
            "the hip and the knee would both be column `{}`: name two different columns",
            table.names[hi]
        )));
    }
    if let Some(&i) = [hi, ki].iter().find(|&&i| i == 0) {
        return Err(data(format!(
            "`{}` is the {} column, not a joint angle",
            table.names[i],
            if time_base == TimeBase::Seconds {
                "time"
            } else {
                "phase"
            }
        )));
    }
    let col = |i: usize| -> Vec<f64> { table.rows.iter().map(|r| r[i]).collect() };
    let (raw_h, raw_k) = (col(hi), col(ki));
    for i in [hi, ki] {
        if let Some(u) = foreign_unit(&table.names[i]) {
            return Err(data(format!(
                "column `{}` is in `{u}`, not an angle unit (deg, rad or 1e-2rad)",
                table.names[i]
            )));
        }
    }
    // Each column's unit: stated by the user, its name, the header, or detected. Only
    // OpenSim files are detected past radians' range: OpenSim writes degrees or radians,
    // while a table in degrees cannot be told from one in 1e-2 rad by its values.
    let unit_for = |name: &str, values: &[f64]| match opts.units.or(unit_of(name).1).or(header_units) {
        Some(u) => stated_unit_fits(name, u, values, opts.units.is_some(), unit_of(name).1.is_some())
            .map(|()| (u, false))
            .map_err(data),
        None => detect_units(values, format == "opensim")
            .map(|u| (u, true))
            .ok_or_else(|| {
                data(format!(
                    "column `{name}` states no unit and its values (up to {:.1}) are too large for radians: \
                 degrees or 1e-2 rad? Say which with --units deg, --units 1e-2rad, or a column suffix \
                 (_deg, _rad, _1e-2rad)",
                    values.iter().fold(0.0f64, |a, v| a.max(v.abs()))
                ))
            }),
    };
    let (hip_unit, hip_detected) = unit_for(&table.names[hi], &raw_h)?;
    let (knee_unit, knee_detected) = unit_for(&table.names[ki], &raw_k)?;
    let mut knee: Vec<f64> = raw_k.iter().map(|v| v * knee_unit.to_rad()).collect();
    // OpenSim's knee is negative in flexion; a knee that is mostly negative is flipped.
    let negate = knee.iter().sum::<f64>() < 0.0;
    if negate {
        knee.iter_mut().for_each(|v| *v = -*v);
    }
    let t = col(0);
    if let Some(i) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
        return Err(ImportError::At {
            source_name: src.into(),
            line: table.lines[i],
            column: 1,
            message: format!("{} must increase ({} after {})", table.names[0], t[i], t[i - 1]),
        });
    }
    let sd = match (hsd, ksd) {
        (Some(a), Some(b)) => Some((
            [table.names[a].clone(), table.names[b].clone()],
            col(a).iter().map(|v| v.abs() * hip_unit.to_rad()).collect(),
            col(b).iter().map(|v| v.abs() * knee_unit.to_rad()).collect(),
        )),
        _ => None,
    };
    let pelvis = table
        .names
        .iter()
        .position(|n| model_coordinate(n).is_some_and(|c| unit_of(c).0 == "pelvis_tilt"))
        .map(|i| col(i).iter().map(|v| v * hip_unit.to_rad()).collect());
    Ok(Series {
        format: format.into(),
        columns: [table.names[0].clone(), table.names[hi].clone(), table.names[ki].clone()],
        time_base,
        units: hip_unit,
        units_detected: hip_detected || knee_detected,
        knee_negated: negate,
        hip: raw_h.iter().map(|v| v * hip_unit.to_rad()).collect(),
        t,
        knee,
        sd,
        pelvis,
        events: opts.strikes.clone().filter(|_| time_base == TimeBase::Seconds),
        events_given: opts.strikes.is_some(),
        gaps: Vec::new(),
        warnings,
    })
}

/// Hip and knee range of motion (rad) below both of which a recording without events
/// is not walking and no strides are looked for in it: a static trial moves a fraction
/// of a degree, while even half a stride moves the hip some 35° (and a stiff-knee gait
/// keeps more than 15° at the knee). The same bounds make an imported stride's range
/// "very small".
const STILL_HIP_RAD: f64 = 0.1;
/// See [`STILL_HIP_RAD`].
const STILL_KNEE_RAD: f64 = 0.2;

/// Largest minus smallest value.
fn range_of(v: &[f64]) -> f64 {
    v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) - v.iter().fold(f64::INFINITY, |a, &b| a.min(b))
}

/// The strides of a recording and how they were found.
struct Strides {
    list: Vec<(f64, f64)>,
    from: String,
    /// One closed cycle read periodically (its length), rotated to its heel strike.
    period: Option<f64>,
}

/// Heel strikes from the events, else from the kinematics; a closed single cycle.
fn find_strides(src: &str, s: &Series, warnings: &mut Vec<String>) -> Result<Strides, ImportError> {
    let (first, last) = (s.t[0], s.t[s.t.len() - 1]);
    let inside = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .copied()
            .filter(|&h| h >= first - 1e-9 && h <= last + 1e-9)
            .collect()
    };
    let pairs = |hs: &[f64]| hs.windows(2).map(|w| (w[0], w[1])).collect::<Vec<_>>();
    if let Some((name, ev)) = &s.events {
        let hs = inside(ev);
        if hs.len() >= 2 {
            return Ok(Strides {
                list: pairs(&hs),
                from: format!("between {name}"),
                period: None,
            });
        }
        if s.events_given {
            let all: Vec<String> = ev.iter().map(|h| format!("{} s", crate::text::fixed(*h, 3))).collect();
            return Err(ImportError::Data {
                source_name: src.into(),
                message: format!(
                    "{} of the {name} heel strikes ({}) lie inside the motion's {}–{} s: a stride needs two; is it the force file of this trial?",
                    hs.len(),
                    if all.is_empty() {
                        "none".to_string()
                    } else {
                        all.join(", ")
                    },
                    crate::text::fixed(first, 3),
                    crate::text::fixed(last, 3)
                ),
            });
        }
        warnings.push(format!(
            "{} of the {name} inside the data: heel strikes found from the kinematics instead",
            hs.len()
        ));
    }
    let (hip_rom, knee_rom) = (range_of(&s.hip), range_of(&s.knee));
    if hip_rom < STILL_HIP_RAD && knee_rom < STILL_KNEE_RAD {
        return Err(ImportError::Data {
            source_name: src.into(),
            message: format!(
                "no heel-strike events and no gait-like motion: the hip moves {:.1}° and the knee {:.1}° over the whole recording (walking moves each tens of degrees); a static or non-walking trial? Give --stride T0:T1 to use it anyway",
                hip_rom.to_degrees(),
                knee_rom.to_degrees()
            ),
        });
    }
    let pelvis = s.pelvis.as_deref();
    let hs = kinematic_heel_strikes(&s.t, &s.hip, &s.knee, pelvis);
    // A closed recording whose heel strikes all lie within 10 % of its ends is one
    // cycle (the peak of the foot-forward signal can fall a few samples from the end).
    let near_end = |h: f64| (h - first).min(last - h) <= 0.1 * (last - first);
    if closes(s) && hs.iter().all(|&h| near_end(h)) {
        return closed_cycle(src, s, &hs, warnings);
    }
    if hs.len() >= 2 {
        say_kinematic_error(warnings);
        return Ok(Strides {
            list: pairs(&hs),
            from: "heel strikes from the kinematics (foot furthest forward, Zeni et al. 2008)".into(),
            period: None,
        });
    }
    closed_cycle(src, s, &hs, warnings)
}

/// Adds the kinematic estimate's measured error to `warnings`, once.
fn say_kinematic_error(warnings: &mut Vec<String>) {
    let sentence = KINEMATIC_STRIKE_ERROR.sentence();
    if !warnings.contains(&sentence) {
        warnings.push(sentence);
    }
}

/// True when the recording ends where it starts (hip and knee within 0.1 rad) and lasts
/// as long as one human stride can (0.5–4 s).
fn closes(s: &Series) -> bool {
    let n = s.t.len();
    let duration = s.t[n - 1] - s.t[0];
    (s.hip[n - 1] - s.hip[0]).abs() < 0.1 && (s.knee[n - 1] - s.knee[0]).abs() < 0.1 && (0.5..=4.0).contains(&duration)
}

/// A recording that is exactly one closed cycle: imported as that cycle, rotated to
/// start at its heel strike when that lies more than 5 % of the cycle from the start.
fn closed_cycle(src: &str, s: &Series, hs: &[f64], warnings: &mut Vec<String>) -> Result<Strides, ImportError> {
    let n = s.t.len();
    let (first, last) = (s.t[0], s.t[n - 1]);
    let duration = last - first;
    if !closes(s) {
        let found: Vec<String> = hs.iter().map(|h| format!("{} s", crate::text::fixed(*h, 3))).collect();
        return Err(ImportError::Data {
            source_name: src.into(),
            message: format!(
                "shorter than one stride: {} heel strike(s) found from the kinematics ({}) in {} s, and the recording is not one closed cycle; give --stride T0:T1",
                hs.len(),
                if found.is_empty() {
                    "none".to_string()
                } else {
                    found.join(", ")
                },
                crate::text::fixed(duration, 3)
            ),
        });
    }
    let k = strides::foot_forward_argmax(&s.hip, &s.knee, s.pelvis.as_deref());
    let u = (s.t[k] - first) / duration;
    if u.min(1.0 - u) <= 0.05 {
        return Ok(Strides {
            list: vec![(first, last)],
            from: "the whole file: one closed cycle starting at a heel strike".into(),
            period: None,
        });
    }
    say_kinematic_error(warnings);
    Ok(Strides {
        list: vec![(s.t[k], s.t[k] + duration)],
        from: format!(
            "the whole file: one closed cycle, rotated to start at its heel strike ({:.1} % into the file)",
            100.0 * u
        ),
        period: Some(duration),
    })
}

/// The result grid: `points` phases 0..=1.
fn grid(src: &str, opts: &ImportOptions) -> Result<Vec<f64>, ImportError> {
    let points = opts.points.unwrap_or(21);
    if !(4..=10_000).contains(&points) {
        return Err(ImportError::Data {
            source_name: src.into(),
            message: format!("--points must be 4 to 10000, got {points}"),
        });
    }
    // Multiply before dividing so the grid meets the source samples exactly
    // (55 % is 100·11/20, not 100·0.55).
    Ok((0..points).map(|k| k as f64 / (points - 1) as f64).collect())
}

/// Curves cut from the series.
struct Curves {
    hip: Vec<f64>,
    knee: Vec<f64>,
    hip_sd: Option<Vec<f64>>,
    knee_sd: Option<Vec<f64>>,
    strides: Vec<[f64; 2]>,
    excluded: Vec<String>,
    from: String,
}

/// A phase table: the whole table is one cycle, its phase column honoured as given.
fn table_curves(src: &str, s: &Series, grid: &[f64]) -> Result<Curves, ImportError> {
    let scale = if s.time_base == TimeBase::Percent { 0.01 } else { 1.0 };
    let ph: Vec<f64> = s.t.iter().map(|v| v * scale).collect();
    let (p0, p1) = (ph[0], ph[ph.len() - 1]);
    if p0 < -1e-9 || p1 > 1.0 + 1e-9 {
        return Err(ImportError::Data {
            source_name: src.into(),
            message: format!(
                "the phase column runs {:.1}–{:.1} %, outside 0–100 %",
                100.0 * p0,
                100.0 * p1
            ),
        });
    }
    let full = p0 == 0.0 && p1 == 1.0;
    // A table spanning 0–100 % is read in its own unit, the grid point k of n computed
    // as top·k/(n − 1) so that it meets the table's rows exactly (55 % is 100·11/20).
    let top = if s.time_base == TimeBase::Percent { 100.0 } else { 1.0 };
    let last = (grid.len() - 1) as f64;
    let curve = |v: &[f64]| -> Vec<f64> {
        (0..grid.len())
            .map(|k| {
                if full {
                    lerp(&s.t, v, top * k as f64 / last)
                } else {
                    periodic_curve(&ph, v, grid[k])
                }
            })
            .collect()
    };
    if !full {
        let mut steps: Vec<f64> = ph.windows(2).map(|w| w[1] - w[0]).collect();
        steps.sort_by(f64::total_cmp);
        let wrap = 1.0 - p1 + p0;
        if wrap > 2.5 * steps[steps.len() / 2] + 1e-9 {
            return Err(ImportError::Data {
                source_name: src.into(),
                message: format!(
                    "the table covers only {:.1}–{:.1} % of the gait cycle: a whole cycle is needed",
                    100.0 * p0,
                    100.0 * p1
                ),
            });
        }
    }
    Ok(Curves {
        hip: curve(&s.hip),
        knee: curve(&s.knee),
        hip_sd: s.sd.as_ref().map(|sd| curve(&sd.1)),
        knee_sd: s.sd.as_ref().map(|sd| curve(&sd.2)),
        strides: vec![[s.t[0], s.t[s.t.len() - 1]]],
        excluded: Vec::new(),
        from: if full {
            "the whole table".into()
        } else {
            "the whole table, read periodically (it does not span 0–100 %)".into()
        },
    })
}

/// A recording: every stride cut and time-normalised, outliers set aside, averaged.
fn recording_curves(
    src: &str,
    s: &Series,
    grid: &[f64],
    opts: &ImportOptions,
    warnings: &mut Vec<String>,
) -> Result<Curves, ImportError> {
    let st = match opts.stride {
        Some((a, b)) => Strides {
            list: vec![(a, b)],
            from: "given".into(),
            period: None,
        },
        None => find_strides(src, s, warnings)?,
    };
    let (first, last) = (s.t[0], s.t[s.t.len() - 1]);
    for &(t0, t1) in &st.list {
        let beyond = st.period.is_none() && (t0 < first - 1e-9 || t1 > last + 1e-9);
        if !(t0 < t1) || beyond {
            return Err(ImportError::Data {
                source_name: src.into(),
                message: format!("stride [{t0}, {t1}] is not inside the data [{first}, {last}]"),
            });
        }
    }
    let cut = |v: &[f64]| -> Vec<Vec<f64>> {
        st.list
            .iter()
            .map(|&(a, b)| sample_stride(&s.t, v, a, b, grid, st.period))
            .collect()
    };
    let (hips, knees) = (cut(&s.hip), cut(&s.knee));
    let mut excluded = Vec::new();
    // Strides over a long stretch of missing data are set aside first; the rest are
    // checked for outliers among themselves.
    let gap_in = |&(a, b): &(f64, f64)| s.gaps.iter().find(|g| g.t0 <= b && g.t1 >= a);
    let whole: Vec<usize> = (0..st.list.len()).filter(|&i| gap_in(&st.list[i]).is_none()).collect();
    for stride in &st.list {
        if let Some(g) = gap_in(stride) {
            excluded.push(format!("{:.3}–{:.3} s: {}", stride.0, stride.1, g.what));
        }
    }
    if whole.is_empty() {
        let what: Vec<&str> = s.gaps.iter().map(|g| g.what.as_str()).collect();
        return Err(ImportError::Data {
            source_name: src.into(),
            message: format!(
                "every stride holds missing data: {} — fill it in the lab software or give --stride round it",
                what.join("; ")
            ),
        });
    }
    for g in &s.gaps {
        if !st.list.iter().any(|&(a, b)| g.t0 <= b && g.t1 >= a) {
            warnings.push(format!("{}; no stride used lies over it", g.what));
        }
    }
    let pick_all = |c: &[Vec<f64>]| whole.iter().map(|&i| c[i].clone()).collect::<Vec<_>>();
    let durations: Vec<f64> = whole.iter().map(|&i| st.list[i].1 - st.list[i].0).collect();
    let why = outliers(&durations, &pick_all(&hips), &pick_all(&knees));
    let mut keep = Vec::new();
    for (w, &i) in why.iter().zip(&whole) {
        let (a, b) = st.list[i];
        match w {
            Some(w) if why.iter().filter(|x| x.is_none()).count() > 0 => excluded.push(format!("{a:.3}–{b:.3} s: {w}")),
            _ => keep.push(i),
        }
    }
    let pick = |c: &[Vec<f64>]| -> Averaged { mean_sd(&keep.iter().map(|&i| &c[i]).collect::<Vec<_>>()) };
    let (h, k) = (pick(&hips), pick(&knees));
    Ok(Curves {
        hip: h.mean,
        knee: k.mean,
        hip_sd: h.sd,
        knee_sd: k.sd,
        strides: keep.iter().map(|&i| [st.list[i].0, st.list[i].1]).collect(),
        excluded,
        from: if keep.len() > 1 {
            format!("{}; mean of {} strides", st.from, keep.len())
        } else {
            st.from
        },
    })
}

/// Cuts the cycle, resamples it and checks it.
fn finish(src: &str, mut s: Series, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
    let data = |m: String| ImportError::Data {
        source_name: src.into(),
        message: m,
    };
    let grid = grid(src, opts)?;
    let mut warnings = std::mem::take(&mut s.warnings);
    let c = match (opts.stride, s.time_base) {
        (None, TimeBase::Percent | TimeBase::Fraction) => table_curves(src, &s, &grid)?,
        _ => recording_curves(src, &s, &grid, opts, &mut warnings)?,
    };
    let [t0, t1] = c.strides[0];
    let inside = s.t.iter().filter(|&&x| x >= t0 - 1e-9 && x <= t1 + 1e-9).count();
    if inside < 8 && s.time_base == TimeBase::Seconds {
        return Err(data(format!(
            "only {inside} samples inside the stride [{}, {}] s; need at least 8",
            crate::text::fixed(t0, 3),
            crate::text::fixed(t1, 3)
        )));
    }
    let n = grid.len();
    let gaps = [c.hip[n - 1] - c.hip[0], c.knee[n - 1] - c.knee[0]];
    for (name, g) in ["hip", "knee"].iter().zip(gaps) {
        if g.abs() > 0.05 {
            warnings.push(format!(
                "the {name} does not return to its start over the stride ({g:+.3} rad)"
            ));
        }
    }
    for e in &c.excluded {
        warnings.push(format!("stride set aside: {e}"));
    }
    if range_of(&c.knee) < STILL_KNEE_RAD || range_of(&c.hip) < STILL_HIP_RAD {
        warnings.push("very small range of motion: check the columns and units".into());
    }
    let joint = |name: &str, values_rad: Vec<f64>, sd_rad: Option<Vec<f64>>| GaitJoint {
        name: name.into(),
        values_rad,
        limits_rad: thesis_limits(name).unwrap_or((-PI, PI)),
        sd_rad,
    };
    let joints = vec![joint("hip", c.hip, c.hip_sd), joint("knee", c.knee, c.knee_sd)];
    let gait = Gait::new(src, grid, joints).map_err(|e| data(e.to_string()))?;
    warnings.extend(gait.limit_excursions());
    let report = ImportReport {
        format: s.format,
        columns: s.columns,
        time_base: s.time_base,
        units: s.units,
        units_detected: s.units_detected,
        knee_negated: s.knee_negated,
        stride: [t0, t1],
        stride_from: c.from,
        strides: c.strides,
        excluded_strides: c.excluded,
        sd_columns: s.sd.map(|sd| sd.0),
        samples_in_stride: inside,
        periodicity_gap_rad: gaps,
        warnings,
        sheet: None,
    };
    Ok((gait, report))
}

/// Imports a CSV (or tab/space separated) table: a header row, a first column of time
/// (`time`, s) or phase (`gait_cycle_percent`, `phase` in % or 0–1), hip and knee
/// columns found by name (units from `_deg`/`_rad`/`_1e-2rad` suffixes or detected).
/// A table with mean and SD columns gives the mean as the gait and the SD as its
/// band. A phase table is one cycle, read as given: where it does not start at 0 %
/// or end at 100 % (e.g. 2.5 %, 7.5 %, …, 97.5 %) it is interpolated periodically.
pub fn from_csv(text: &str, source: &str, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
    let table = parse_table(source, text.lines().enumerate().map(|(i, l)| (i + 1, l)))?;
    let s = series_from_table(source, "csv", table, opts, None)?;
    finish(source, s, opts)
}

/// Imports an OpenSim motion or storage file: header lines up to `endheader`
/// (`inDegrees=yes|no`), a column-name row with `time`, then rows. The knee column
/// (`knee_angle_r`) is negative in flexion in OpenSim's gait models and is negated.
/// Such files carry no events: heel strikes are found from the kinematics
/// ([`kinematic_heel_strikes`], with `pelvis_tilt` where present), every stride is
/// cut and the strides averaged; a file that is exactly one closed cycle is that
/// cycle.
pub fn from_opensim(text: &str, source: &str, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let mut units = None;
    let mut found_end = false;
    for (_, l) in lines.by_ref() {
        let t = l.trim().to_lowercase();
        if let Some(v) = t.strip_prefix("indegrees=") {
            units = Some(if v.trim() == "yes" {
                AngleUnit::Degrees
            } else {
                AngleUnit::Radians
            });
        }
        if t == "endheader" {
            found_end = true;
            break;
        }
    }
    if !found_end {
        return Err(ImportError::Data {
            source_name: source.into(),
            message: "no `endheader` line: not an OpenSim .mot/.sto file".into(),
        });
    }
    let table = parse_table(source, lines)?;
    if unit_of(&table.names[0]).0 != "time" {
        return Err(ImportError::At {
            source_name: source.into(),
            line: 0,
            column: 1,
            message: format!("the first column must be `time`, found `{}`", table.names[0]),
        });
    }
    // Old (SIMM-style) headers have no `inDegrees` line: the unit is then detected.
    let mut s = series_from_table(source, "opensim", table, opts, units)?;
    // OpenSim's pelvis_tilt is positive backwards already; OpenSim files never carry
    // SD columns.
    s.sd = None;
    finish(source, s, opts)
}

/// Longest gap (s) in an angle channel that is filled by linear interpolation.
pub const MAX_FILLED_GAP_S: f64 = 0.1;

/// An interior stretch of a channel longer than [`MAX_FILLED_GAP_S`]: bridged by a
/// straight line so the recording stays continuous, and every stride that overlaps it
/// is set aside.
#[derive(Clone, Debug)]
struct Gap {
    /// Time of the first and last missing frame (s).
    t0: f64,
    t1: f64,
    /// Says which channel, how many frames and where.
    what: String,
}

/// Fills interior gaps of `v` linearly: a short one with a warning, a long one recorded
/// in `long` (strides overlapping it are set aside). Leading and trailing gaps are left
/// as `None` for the caller to trim.
fn fill_gaps(
    label: &str,
    t: &[f64],
    v: &mut [Option<f64>],
    rate: f64,
    warnings: &mut Vec<String>,
    long: &mut Vec<Gap>,
) -> Result<(), String> {
    let max_frames = ((MAX_FILLED_GAP_S * rate).floor() as usize).max(1);
    let (Some(a), Some(b)) = (v.iter().position(Option::is_some), v.iter().rposition(Option::is_some)) else {
        return Err(format!("{label} holds no valid sample"));
    };
    let mut i = a;
    while i < b {
        if v[i + 1].is_some() {
            i += 1;
            continue;
        }
        let end = (i + 1..=b).find(|&k| v[k].is_some()).unwrap_or(b);
        let len = end - i - 1;
        let (y0, y1) = (v[i].unwrap_or_default(), v[end].unwrap_or_default());
        for k in i + 1..end {
            let u = (k - i) as f64 / (end - i) as f64;
            v[k] = Some(y0 + u * (y1 - y0));
        }
        if len > max_frames {
            long.push(Gap {
                t0: t[i + 1],
                t1: t[end - 1],
                what: format!(
                    "{label} has a gap of {len} frames ({:.3}–{:.3} s); at most {max_frames} frames ({MAX_FILLED_GAP_S} s) are filled",
                    t[i + 1],
                    t[end - 1]
                ),
            });
        } else {
            warnings.push(format!(
                "{label}: filled a gap of {len} frame(s) at {:.3} s by interpolation",
                t[i + 1]
            ));
        }
        i = end;
    }
    Ok(())
}

/// The point channel for a joint: the one named with `--hip`/`--knee`, else `default`
/// (`RHipAngles`), else the only channel whose name begins with it (a vendor suffix
/// such as `RHipAnglesV`, taken with a warning). Otherwise the error lists the angle
/// channels the file has and the flag that picks one.
fn c3d_channel(
    c3d: &crate::gait::c3d::C3d,
    given: Option<&str>,
    default: &str,
    joint: &str,
    warnings: &mut Vec<String>,
) -> Result<usize, String> {
    let angles: Vec<&str> = c3d
        .labels
        .iter()
        .filter(|l| l.to_lowercase().contains("angle"))
        .map(String::as_str)
        .collect();
    let listed = || {
        if angles.is_empty() {
            "no angle channels: a file of markers only needs its model outputs (Plug-in Gait or CGM) computed first"
                .to_string()
        } else {
            format!(
                "angle channels in the file: {}; name the {joint} channel with --{joint}",
                angles.join(", ")
            )
        }
    };
    if let Some(g) = given {
        return c3d.find_label(g).ok_or_else(|| format!("no {g} channel; {}", listed()));
    }
    if let Some(i) = c3d.find_label(default) {
        return Ok(i);
    }
    let stem = default.to_lowercase();
    let bare = |l: &str| l.rsplit(':').next().unwrap_or(l).to_lowercase();
    let candidates: Vec<usize> = (0..c3d.labels.len())
        .filter(|&i| bare(&c3d.labels[i]).starts_with(&stem))
        .collect();
    match candidates.as_slice() {
        [one] => {
            warnings.push(format!(
                "no {default} channel: took {}, the only channel whose name begins so (name another with --{joint})",
                c3d.labels[*one]
            ));
            Ok(*one)
        }
        _ => Err(format!("no {default} channel; {}", listed())),
    }
}

/// Imports joint angles from a C3D file ([`crate::gait::c3d`]): the point channels
/// `RHipAngles`/`RKneeAngles` (or `L…`, or as named; a subject prefix such as
/// `Matt:RHipAngles` is accepted), flexion in their x component, in degrees (Plug-in
/// Gait and CGM convention). Heel strikes are the side's `Foot Strike` events of the
/// `EVENT` group, else found from the kinematics (with `RPelvisAngles`' tilt where
/// present); every stride between two is cut and the strides are averaged. Short
/// gaps (≤ [`MAX_FILLED_GAP_S`]) are filled with a warning; the data are trimmed to
/// the frames where both channels are valid.
pub fn from_c3d(bytes: &[u8], source: &str, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
    let data = |m: String| ImportError::Data {
        source_name: source.into(),
        message: m,
    };
    let c3d = crate::gait::c3d::C3d::parse(bytes).map_err(|e| data(format!("not a readable C3D file: {e}")))?;
    let prefix = if opts.side == Side::Right { 'R' } else { 'L' };
    let mut warnings = c3d.warnings.clone();
    let (hi, ki) = (
        c3d_channel(
            &c3d,
            opts.hip.as_deref(),
            &format!("{prefix}HipAngles"),
            "hip",
            &mut warnings,
        )
        .map_err(data)?,
        c3d_channel(
            &c3d,
            opts.knee.as_deref(),
            &format!("{prefix}KneeAngles"),
            "knee",
            &mut warnings,
        )
        .map_err(data)?,
    );
    if hi >= c3d.channels() || ki >= c3d.channels() {
        return Err(data(format!(
            "channels {} and {} are listed but the file holds only {} point columns",
            c3d.labels[hi],
            c3d.labels[ki],
            c3d.channels()
        )));
    }
    let scale = opts.units.unwrap_or(AngleUnit::Degrees).to_rad();
    let t: Vec<f64> = (0..c3d.frames).map(|i| c3d.frame_time(i)).collect();
    for ch in [hi, ki] {
        if let Some(&n) = c3d.zeroed.get(ch).filter(|&&n| n > 0) {
            warnings.push(format!(
                "{}: {n} frame(s) hold exactly (0, 0, 0), read as missing data",
                c3d.labels[ch]
            ));
        }
    }
    let mut gaps = Vec::new();
    // With --stride only its frames (and one either side) count: a gap elsewhere in
    // the recording neither needs filling nor stops the import.
    let dt = 1.0 / c3d.rate.max(1e-9);
    let in_window = |k: usize| opts.stride.is_none_or(|(t0, t1)| t[k] >= t0 - dt && t[k] <= t1 + dt);
    let mut chan = |ch: usize| -> Result<Vec<Option<f64>>, ImportError> {
        let mut v: Vec<Option<f64>> = c3d
            .channel(ch, 0)
            .iter()
            .enumerate()
            .map(|(k, x)| x.filter(|_| in_window(k)).map(|a| a * scale))
            .collect();
        fill_gaps(&c3d.labels[ch], &t, &mut v, c3d.rate, &mut warnings, &mut gaps).map_err(data)?;
        Ok(v)
    };
    let (hip, knee) = (chan(hi)?, chan(ki)?);
    let pelvis: Option<Vec<Option<f64>>> = c3d
        .find_label(&format!("{prefix}PelvisAngles"))
        .filter(|&p| p < c3d.channels())
        .map(|p| c3d.channel(p, 0).iter().map(|x| x.map(|a| -a * scale)).collect());
    // The frames where hip and knee are both valid (gaps at the ends trimmed).
    let valid: Vec<usize> = (0..t.len())
        .filter(|&i| hip[i].is_some() && knee[i].is_some())
        .collect();
    let (Some(&a), Some(&b)) = (valid.first(), valid.last()) else {
        return Err(data("the angle channels hold no common valid frame".into()));
    };
    if b - a + 1 < 8 {
        return Err(data(format!("only {} valid frames", b - a + 1)));
    }
    if a > 0 || b + 1 < t.len() {
        warnings.push(format!(
            "angles valid only in {:.3}–{:.3} s of {:.3}–{:.3} s; the rest is not used",
            t[a],
            t[b],
            t[0],
            t[t.len() - 1]
        ));
    }
    let span = a..=b;
    let pick = |v: &[Option<f64>]| -> Vec<f64> { v[span.clone()].iter().map(|x| x.unwrap_or_default()).collect() };
    let pelvis = pelvis
        .filter(|p| p[span.clone()].iter().all(Option::is_some))
        .map(|p| pick(&p));
    let side_name = if opts.side == Side::Right { "Right" } else { "Left" };
    let strikes: Vec<f64> = c3d
        .events
        .iter()
        .filter(|e| e.context.eq_ignore_ascii_case(side_name) && e.label.to_lowercase().contains("strike"))
        .map(|e| e.time_s)
        .collect();
    let has_events = c3d.events.iter().any(|e| e.context.eq_ignore_ascii_case(side_name));
    let (t, hip, knee) = (t[span.clone()].to_vec(), pick(&hip), pick(&knee));
    // No events of the side: the force platforms place the strikes where the foot
    // hit one, the kinematics the rest.
    let plated = (opts.strikes.is_none() && strikes.is_empty())
        .then(|| {
            let threshold = opts.contact_threshold_n.unwrap_or(grf::DEFAULT_THRESHOLD_N);
            grf::plated_strikes(&c3d, threshold, (&t, &hip, &knee, pelvis.as_deref()), &mut warnings)
        })
        .flatten();
    if plated.as_ref().is_some_and(|p| p.kinematic > 0) {
        warnings.push(KINEMATIC_STRIKE_ERROR.sentence());
    }
    let plated = plated.map(|p| (p.description, p.strikes_s));
    let series = Series {
        format: "c3d".into(),
        columns: ["frame time".into(), c3d.labels[hi].clone(), c3d.labels[ki].clone()],
        time_base: TimeBase::Seconds,
        units: opts.units.unwrap_or(AngleUnit::Degrees),
        units_detected: false,
        knee_negated: false,
        t,
        hip,
        knee,
        sd: None,
        pelvis,
        events: match (&opts.strikes, plated) {
            (Some(given), _) => Some(given.clone()),
            (None, Some(p)) => Some(p),
            (None, None) => {
                (has_events || !strikes.is_empty()).then(|| (format!("{side_name} Foot Strike events"), strikes))
            }
        },
        events_given: opts.strikes.is_some(),
        gaps,
        warnings,
    };
    finish(source, series, opts)
}

/// Imports a gait file by its kind: `.csv`/`.txt`, `.mot`/`.sto`, `.c3d`, `.gcd` (or
/// any text starting `#!DST`), a spreadsheet (`.xlsx`, `.xlsm`, `.xlsb`, `.xls`,
/// `.ods`; a text file under such a name, as OrthoTrak writes `.xls`, is read as the
/// text table it is), or `.json` (an `exolink-gait` file), reading it once
/// ([`Source`]). With [`ImportOptions::grf`], the heel strikes come from that force
/// file.
pub fn import_path(path: &Path, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
    Source::open(path)?.import(opts)
}

/// True for the first bytes of a workbook: a ZIP archive (`.xlsx`, `.xlsm`, `.xlsb`,
/// `.ods`) or an OLE compound file (`.xls`).
pub fn is_workbook(bytes: &[u8]) -> bool {
    bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(&[0xD0, 0xCF, 0x11, 0xE0, 0xA1, 0xB1, 0x1A, 0xE1])
}

/// An `exolink-gait` file and its stored report (or one saying so).
fn exolink_gait(text: &str, name: &str) -> Result<(Gait, ImportReport, SubjectData), ImportError> {
    let f = GaitFile::parse(text, name)?;
    let report = f.report.clone().unwrap_or(ImportReport {
        format: "exolink-gait".into(),
        columns: ["phase".into(), "hip".into(), "knee".into()],
        time_base: TimeBase::Fraction,
        units: AngleUnit::Radians,
        units_detected: false,
        knee_negated: false,
        stride: [0.0, 1.0],
        stride_from: "the file".into(),
        strides: vec![[0.0, 1.0]],
        excluded_strides: Vec::new(),
        sd_columns: None,
        samples_in_stride: f.phases.len(),
        periodicity_gap_rad: [0.0, 0.0],
        warnings: Vec::new(),
        sheet: None,
    });
    Ok((f.to_gait(name)?, report, f.subject.clone()))
}

impl ImportError {
    /// The same error with `note` before its message.
    fn noted(self, note: &str) -> ImportError {
        match self {
            ImportError::At {
                source_name,
                line,
                column,
                message,
            } => ImportError::At {
                source_name,
                line,
                column,
                message: format!("{note}: {message}"),
            },
            ImportError::Data { source_name, message } => ImportError::Data {
                source_name,
                message: format!("{note}: {message}"),
            },
            ImportError::Io { path, message } => ImportError::Io {
                path,
                message: format!("{note}: {message}"),
            },
        }
    }
}

/// Subject data that travels with a gait.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubjectData {
    /// Thigh length, hip to knee (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thigh_length_mm: Option<f64>,
    /// Body mass (kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_mass_kg: Option<f64>,
    /// Height (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
}

/// One joint in a gait file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitFileJoint {
    /// Name (`hip`, `knee`).
    pub name: String,
    /// Angle at each phase (rad).
    pub values_rad: Vec<f64>,
    /// Safety limits (rad).
    pub limits_rad: [f64; 2],
    /// SD band across strides (rad), when the gait is a mean.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sd_rad: Option<Vec<f64>>,
}

/// The `exolink-gait` JSON file (schema version 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitFile {
    /// Always `exolink-gait`.
    pub format: String,
    /// Schema version (1).
    pub schema_version: u32,
    /// Where it came from.
    pub source: String,
    /// Phases in [0, 1].
    pub phases: Vec<f64>,
    /// Joints.
    pub joints: Vec<GaitFileJoint>,
    /// The subject.
    #[serde(default)]
    pub subject: SubjectData,
    /// The import report, when imported.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<ImportReport>,
}

impl GaitFile {
    /// A file for `gait`.
    pub fn new(gait: &Gait, subject: SubjectData, report: Option<ImportReport>) -> GaitFile {
        GaitFile {
            format: "exolink-gait".into(),
            schema_version: 1,
            source: gait.source.clone(),
            phases: gait.phases.clone(),
            joints: gait
                .joints
                .iter()
                .map(|j| GaitFileJoint {
                    name: j.name.clone(),
                    values_rad: j.values_rad.clone(),
                    limits_rad: [j.limits_rad.0, j.limits_rad.1],
                    sd_rad: j.sd_rad.clone(),
                })
                .collect(),
            subject,
            report,
        }
    }

    /// Parses and checks a gait file.
    pub fn parse(text: &str, source: &str) -> Result<GaitFile, ImportError> {
        let f: GaitFile = serde_json::from_str(text).map_err(|e| ImportError::At {
            source_name: source.into(),
            line: e.line(),
            column: e.column(),
            message: e.to_string().split(" at line ").next().unwrap_or_default().to_string(),
        })?;
        if f.format != "exolink-gait" || f.schema_version != 1 {
            return Err(ImportError::Data {
                source_name: source.into(),
                message: format!(
                    "format `{}` version {} is not exolink-gait version 1",
                    f.format, f.schema_version
                ),
            });
        }
        Ok(f)
    }

    /// The gait (checked).
    pub fn to_gait(&self, source: &str) -> Result<Gait, ImportError> {
        let joints = self
            .joints
            .iter()
            .map(|j| GaitJoint {
                name: j.name.clone(),
                values_rad: j.values_rad.clone(),
                limits_rad: (j.limits_rad[0], j.limits_rad[1]),
                sd_rad: j.sd_rad.clone(),
            })
            .collect();
        Gait::new(&self.source, self.phases.clone(), joints).map_err(|e| ImportError::Data {
            source_name: source.into(),
            message: e.to_string(),
        })
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        // Invariant: plain data of strings and finite numbers always serialises.
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }
}

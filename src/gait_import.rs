//! Gait import: CSV tables, OpenSim motion/storage files (`.mot`, `.sto`) and C3D
//! files with joint angles, cut to one stride, resampled to a phase grid and checked;
//! and the `exolink-gait` JSON file that carries a gait with its subject data.

use crate::gait::{Gait, GaitJoint, thesis_limits};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;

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
    /// Default: between the first two heel strikes
    /// when the source has them, else one period found by autocorrelation.
    pub stride: Option<(f64, f64)>,
    /// Phase points of the result (default 21: 0, 5, …, 100 %).
    pub points: Option<usize>,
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
    /// The stride used, in the source's time base.
    pub stride: [f64; 2],
    /// How the stride was chosen.
    pub stride_from: String,
    /// Source samples inside the stride.
    pub samples_in_stride: usize,
    /// End-minus-start angle (rad) per joint over the stride (0 for perfect periodicity).
    pub periodicity_gap_rad: [f64; 2],
    /// Problems worth a look.
    pub warnings: Vec<String>,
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

fn split_cells(line: &str) -> Vec<&str> {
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
    let names: Vec<String> = split_cells(header)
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
    (lower, None)
}

/// Finds the column for `joint` (`hip` or `knee`) on `side`.
fn find_column(names: &[String], joint: &str, side: Side, given: Option<&str>) -> Option<usize> {
    if let Some(g) = given {
        return names.iter().position(|n| n == g);
    }
    let (own, other) = match side {
        Side::Right => (["_r", "right", "r_"], ["_l", "left", "l_"]),
        Side::Left => (["_l", "left", "l_"], ["_r", "right", "r_"]),
    };
    let score = |n: &str| -> i32 {
        let (stem, _) = unit_of(n);
        if !stem.contains(joint) {
            return -1;
        }
        let mut s = 1;
        if own
            .iter()
            .any(|o| stem.ends_with(o) || stem.starts_with(o) || stem.contains(o))
        {
            s += 4;
        }
        if other.iter().any(|o| stem.ends_with(o)) {
            s -= 3;
        }
        if stem.contains("flex") || stem.contains("angle") {
            s += 1;
        }
        if stem.contains("adduct") || stem.contains("rot") || stem.contains("moment") || stem.contains("vel") {
            s -= 5;
        }
        s
    };
    let best = names.iter().enumerate().map(|(i, n)| (score(n), i)).max()?;
    (best.0 > 0).then_some(best.1)
}

/// A joint-angle series in radians with its time base.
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
    /// Heel strikes (s) of the chosen side, if the source has events.
    heel_strikes: Vec<f64>,
}

/// Detects degrees vs radians: no human hip or knee moves more than ±3.5 rad.
fn detect_units(values: &[f64]) -> AngleUnit {
    let m = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if m > 3.5 {
        AngleUnit::Degrees
    } else {
        AngleUnit::Radians
    }
}

fn series_from_table(
    src: &str,
    format: &str,
    table: Table,
    opts: &ImportOptions,
    header_units: Option<AngleUnit>,
    negate_knee: Option<bool>,
) -> Result<Series, ImportError> {
    let data = |m: String| ImportError::Data {
        source_name: src.into(),
        message: m,
    };
    let t_name = unit_of(&table.names[0]).0;
    let time_base = if t_name.contains("time") {
        TimeBase::Seconds
    } else if t_name.contains("percent") || t_name.contains('%') {
        TimeBase::Percent
    } else {
        let max = table.rows.iter().map(|r| r[0]).fold(f64::NEG_INFINITY, f64::max);
        if t_name.contains("phase") || t_name.contains("cycle") {
            if max > 1.5 {
                TimeBase::Percent
            } else {
                TimeBase::Fraction
            }
        } else {
            return Err(ImportError::At {
                source_name: src.into(),
                line: 0,
                column: 1,
                message: format!(
                    "first column `{}` must be time (s) or gait phase (% or fraction)",
                    table.names[0]
                ),
            });
        }
    };
    let hi = find_column(&table.names, "hip", opts.side, opts.hip.as_deref()).ok_or_else(|| {
        data(format!(
            "no hip column (columns: {}); name one with --hip",
            table.names.join(", ")
        ))
    })?;
    let ki = find_column(&table.names, "knee", opts.side, opts.knee.as_deref()).ok_or_else(|| {
        data(format!(
            "no knee column (columns: {}); name one with --knee",
            table.names.join(", ")
        ))
    })?;
    let raw_h: Vec<f64> = table.rows.iter().map(|r| r[hi]).collect();
    let raw_k: Vec<f64> = table.rows.iter().map(|r| r[ki]).collect();
    // Each column's unit: stated by the user, its name, the header, or detected.
    let unit_for = |name: &str, values: &[f64]| match opts.units.or(unit_of(name).1).or(header_units) {
        Some(u) => (u, false),
        None => (detect_units(values), true),
    };
    let (hip_unit, hip_detected) = unit_for(&table.names[hi], &raw_h);
    let (knee_unit, knee_detected) = unit_for(&table.names[ki], &raw_k);
    let (units, detected) = (hip_unit, hip_detected || knee_detected);
    let mut knee: Vec<f64> = raw_k.iter().map(|v| v * knee_unit.to_rad()).collect();
    // OpenSim's knee is negative in flexion; a knee that is mostly negative is flipped.
    let mean = knee.iter().sum::<f64>() / knee.len() as f64;
    let negate = negate_knee.unwrap_or(mean < 0.0);
    if negate {
        for v in &mut knee {
            *v = -*v;
        }
    }
    let t: Vec<f64> = table.rows.iter().map(|r| r[0]).collect();
    if let Some(i) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
        return Err(ImportError::At {
            source_name: src.into(),
            line: table.lines[i],
            column: 1,
            message: format!("{} must increase ({} after {})", table.names[0], t[i], t[i - 1]),
        });
    }
    Ok(Series {
        format: format.into(),
        columns: [table.names[0].clone(), table.names[hi].clone(), table.names[ki].clone()],
        time_base,
        units,
        units_detected: detected,
        knee_negated: negate,
        t,
        hip: raw_h.iter().map(|v| v * hip_unit.to_rad()).collect(),
        knee,
        heel_strikes: Vec::new(),
    })
}

/// Linear interpolation of (t, v) at `x` (t increasing, x within its range).
fn lerp(t: &[f64], v: &[f64], x: f64) -> f64 {
    let n = t.len();
    if x >= t[n - 1] {
        return v[n - 1];
    }
    let i = t.partition_point(|&ti| ti <= x).clamp(1, n - 1);
    let (t0, t1) = (t[i - 1], t[i]);
    let u = if t1 > t0 { (x - t0) / (t1 - t0) } else { 0.0 };
    // Exactly the sample where the grid meets one.
    if u == 0.0 {
        v[i - 1]
    } else {
        v[i - 1] + u * (v[i] - v[i - 1])
    }
}

/// One period (s) of a signal sampled at `t` by autocorrelation (0.4–3 s).
fn period_by_autocorrelation(t: &[f64], v: &[f64]) -> Option<f64> {
    let n = t.len();
    if n < 16 {
        return None;
    }
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let mean = v.iter().sum::<f64>() / n as f64;
    let x: Vec<f64> = v.iter().map(|a| a - mean).collect();
    let (lo, hi) = ((0.4 / dt) as usize, ((3.0 / dt) as usize).min(n * 2 / 3));
    let mut best: Option<(f64, usize)> = None;
    for lag in lo.max(2)..=hi {
        let m = n - lag;
        let r: f64 = (0..m).map(|i| x[i] * x[i + lag]).sum::<f64>() / m as f64;
        if best.is_none_or(|b| r > b.0) {
            best = Some((r, lag));
        }
    }
    best.filter(|b| b.0 > 0.0).map(|b| b.1 as f64 * dt)
}

/// Cuts one stride, resamples it and checks it.
fn finish(src: &str, s: Series, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
    let data = |m: String| ImportError::Data {
        source_name: src.into(),
        message: m,
    };
    let mut warnings = Vec::new();
    let (t0, t1, from) = match (opts.stride, s.time_base) {
        (Some((a, b)), _) => (a, b, "given".to_string()),
        (None, TimeBase::Seconds) => {
            let hs: Vec<f64> = s
                .heel_strikes
                .iter()
                .copied()
                .filter(|&h| h >= s.t[0] && h <= s.t[s.t.len() - 1])
                .collect();
            if hs.len() >= 2 {
                (hs[0], hs[1], "between the first two heel strikes".into())
            } else {
                let p = period_by_autocorrelation(&s.t, &s.knee)
                    .ok_or_else(|| data("cannot find one stride: give --stride T0:T1".into()))?;
                warnings.push("no heel-strike events: one period found by autocorrelation, starting at the first sample — phase 0 may not be a heel strike (give --stride)".into());
                (s.t[0], s.t[0] + p, "autocorrelation".into())
            }
        }
        (None, _) => (s.t[0], s.t[s.t.len() - 1], "the whole table".into()),
    };
    let (first, last) = (s.t[0], s.t[s.t.len() - 1]);
    if !(t0 < t1) || t0 < first - 1e-9 || t1 > last + 1e-9 {
        return Err(data(format!(
            "stride [{t0}, {t1}] is not inside the data [{first}, {last}]"
        )));
    }
    let inside = s.t.iter().filter(|&&x| x >= t0 && x <= t1).count();
    if inside < 8 {
        return Err(data(format!(
            "only {inside} samples inside the stride [{t0}, {t1}]; need at least 8"
        )));
    }
    // Gaps: a step over 3× the median step inside the stride.
    let mut steps: Vec<f64> =
        s.t.windows(2)
            .filter(|w| w[0] >= t0 && w[1] <= t1)
            .map(|w| w[1] - w[0])
            .collect();
    steps.sort_by(f64::total_cmp);
    if let Some(&med) = steps.get(steps.len() / 2)
        && let Some(w) =
            s.t.windows(2)
                .find(|w| w[0] >= t0 && w[1] <= t1 && w[1] - w[0] > 3.0 * med)
    {
        warnings.push(format!("gap in the data between {} and {}", w[0], w[1]));
    }
    let points = opts.points.unwrap_or(21).clamp(4, 10_000);
    let phases: Vec<f64> = (0..points).map(|k| k as f64 / (points - 1) as f64).collect();
    let whole = from == "the whole table";
    let mut hip = Vec::with_capacity(points);
    let mut knee = Vec::with_capacity(points);
    for k in 0..points {
        // Multiply before dividing so the grid meets the source samples exactly
        // (55 % is 100·11/20, not 100·0.55).
        let (kf, nf) = (k as f64, (points - 1) as f64);
        let x = match (s.time_base, whole) {
            (TimeBase::Percent, true) => 100.0 * kf / nf,
            (TimeBase::Fraction, true) => kf / nf,
            _ => t0 + (t1 - t0) * kf / nf,
        }
        .clamp(first, last);
        hip.push(lerp(&s.t, &s.hip, x));
        knee.push(lerp(&s.t, &s.knee, x));
    }
    let gaps = [hip[points - 1] - hip[0], knee[points - 1] - knee[0]];
    for (name, g) in ["hip", "knee"].iter().zip(gaps) {
        if g.abs() > 0.05 {
            warnings.push(format!(
                "the {name} does not return to its start over the stride ({g:+.3} rad)"
            ));
        }
    }
    let rom =
        |v: &[f64]| v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) - v.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    if rom(&knee) < 0.2 || rom(&hip) < 0.1 {
        warnings.push("very small range of motion: check the columns and units".into());
    }
    let joint = |name: &str, values_rad: Vec<f64>| GaitJoint {
        name: name.into(),
        values_rad,
        limits_rad: thesis_limits(name).unwrap_or((-PI, PI)),
    };
    let gait = Gait::new(src, phases, vec![joint("hip", hip), joint("knee", knee)]).map_err(|e| data(e.to_string()))?;
    Ok((
        gait,
        ImportReport {
            format: s.format,
            columns: s.columns,
            time_base: s.time_base,
            units: s.units,
            units_detected: s.units_detected,
            knee_negated: s.knee_negated,
            stride: [t0, t1],
            stride_from: from,
            samples_in_stride: inside,
            periodicity_gap_rad: gaps,
            warnings,
        },
    ))
}

/// Imports a CSV (or tab/space separated) table: a header row, a first column of time
/// (`time`, s) or phase (`gait_cycle_percent`, `phase` in % or 0–1), hip and knee
/// columns found by name (units from `_deg`/`_rad`/`_1e-2rad` suffixes or detected).
pub fn from_csv(text: &str, source: &str, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
    let table = parse_table(source, text.lines().enumerate().map(|(i, l)| (i + 1, l)))?;
    let s = series_from_table(source, "csv", table, opts, None, None)?;
    finish(source, s, opts)
}

/// Imports an OpenSim motion or storage file: header lines up to `endheader`
/// (`inDegrees=yes|no`), a column-name row with `time`, then rows. The knee column
/// (`knee_angle_r`) is negative in flexion in OpenSim's gait models and is negated.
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
    let s = series_from_table(source, "opensim", table, opts, units.or(Some(AngleUnit::Radians)), None)?;
    finish(source, s, opts)
}

/// Imports joint angles from a C3D file (through `c3dio`): the point channels
/// `RHipAngles`/`RKneeAngles` (or `L…`, or as named), flexion in their x component,
/// in degrees (Plug-in Gait convention); heel strikes from `Foot Strike` events of the
/// side.
pub fn from_c3d(bytes: &[u8], source: &str, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
    let data = |m: String| ImportError::Data {
        source_name: source.into(),
        message: m,
    };
    // c3dio can panic on hostile input; keep that from reaching the user as a crash.
    let parsed = std::panic::catch_unwind(|| c3dio::C3d::from_bytes(bytes).map_err(Box::new));
    let c3d = match parsed {
        Ok(Ok(c)) => c,
        Ok(Err(e)) => return Err(data(format!("not a readable C3D file: {e:?}"))),
        Err(_) => return Err(data("not a readable C3D file (the reader gave up)".into())),
    };
    let labels: Vec<String> = c3d.points.labels.iter().map(|l| l.trim().to_string()).collect();
    let prefix = if opts.side == Side::Right { 'R' } else { 'L' };
    let find = |given: Option<&str>, stem: &str| -> Option<usize> {
        match given {
            Some(g) => labels.iter().position(|l| l == g),
            None => labels
                .iter()
                .position(|l| l.eq_ignore_ascii_case(&format!("{prefix}{stem}"))),
        }
    };
    let hi = find(opts.hip.as_deref(), "HipAngles").ok_or_else(|| {
        data(format!(
            "no {prefix}HipAngles channel (channels: {})",
            labels.join(", ")
        ))
    })?;
    let ki = find(opts.knee.as_deref(), "KneeAngles").ok_or_else(|| {
        data(format!(
            "no {prefix}KneeAngles channel (channels: {})",
            labels.join(", ")
        ))
    })?;
    let rate = f64::from(c3d.points.frame_rate);
    if !(rate.is_finite() && rate > 0.0) {
        return Err(data(format!("point frame rate {rate} is not usable")));
    }
    let frames = c3d.points.rows();
    // Labels and the point grid are read separately: a hostile file can disagree.
    if hi >= c3d.points.cols() || ki >= c3d.points.cols() {
        return Err(data(format!(
            "channels {} and {} are listed but the file holds only {} point columns",
            labels[hi],
            labels[ki],
            c3d.points.cols()
        )));
    }
    let units = opts.units.unwrap_or(AngleUnit::Degrees);
    let s = units.to_rad();
    let first = f64::from(c3d.points.first_frame.max(1)) - 1.0;
    let t: Vec<f64> = (0..frames).map(|f| (first + f as f64) / rate).collect();
    let hip: Vec<f64> = (0..frames)
        .map(|f| f64::from(c3d.points[(f, hi)].point[0]) * s)
        .collect();
    let knee: Vec<f64> = (0..frames)
        .map(|f| f64::from(c3d.points[(f, ki)].point[0]) * s)
        .collect();
    if hip.iter().chain(&knee).any(|v| !v.is_finite()) {
        return Err(data("angle data are not finite".into()));
    }
    if frames < 8 {
        return Err(data(format!("only {frames} frames")));
    }
    let side_name = if opts.side == Side::Right { "right" } else { "left" };
    let mut hs: Vec<f64> = c3d
        .events
        .iter()
        .filter(|e| e.context.trim().eq_ignore_ascii_case(side_name) && e.label.to_lowercase().contains("strike"))
        .map(|e| f64::from(e.time))
        .collect();
    hs.sort_by(f64::total_cmp);
    let series = Series {
        format: "c3d".into(),
        columns: ["frame time".into(), labels[hi].clone(), labels[ki].clone()],
        time_base: TimeBase::Seconds,
        units,
        units_detected: false,
        knee_negated: false,
        t,
        hip,
        knee,
        heel_strikes: hs,
    };
    finish(source, series, opts)
}

/// Imports a gait file by its extension: `.csv`/`.txt`, `.mot`/`.sto`, `.c3d`, or
/// `.json` (an `exolink-gait` file).
pub fn import_path(path: &Path, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
    let io = |m: String| ImportError::Io {
        path: path.display().to_string(),
        message: m,
    };
    let meta = std::fs::metadata(path).map_err(|e| io(e.to_string()))?;
    if meta.len() > MAX_GAIT_BYTES {
        return Err(io(format!(
            "{} bytes; gait files are at most {MAX_GAIT_BYTES} bytes",
            meta.len()
        )));
    }
    let name = path.display().to_string();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "c3d" => {
            let bytes = std::fs::read(path).map_err(|e| io(e.to_string()))?;
            from_c3d(&bytes, &name, opts)
        }
        _ => {
            let text = std::fs::read_to_string(path).map_err(|e| io(e.to_string()))?;
            match ext.as_str() {
                "mot" | "sto" => from_opensim(&text, &name, opts),
                "json" => {
                    let f = GaitFile::parse(&text, &name)?;
                    let report = f.report.clone().unwrap_or(ImportReport {
                        format: "exolink-gait".into(),
                        columns: ["phase".into(), "hip".into(), "knee".into()],
                        time_base: TimeBase::Fraction,
                        units: AngleUnit::Radians,
                        units_detected: false,
                        knee_negated: false,
                        stride: [0.0, 1.0],
                        stride_from: "the file".into(),
                        samples_in_stride: f.phases.len(),
                        periodicity_gap_rad: [0.0, 0.0],
                        warnings: Vec::new(),
                    });
                    Ok((f.to_gait(&name)?, report))
                }
                _ => from_csv(&text, &name, opts),
            }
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

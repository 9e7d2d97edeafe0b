//! Spreadsheet gait tables (`.xlsx`, `.xlsm`, `.xls`, `.ods`, read with calamine): the
//! first sheet holding a table, either wide (a header row, a time or phase column,
//! hip and knee columns as in a CSV) or long (one column naming the angle, one the
//! phase, then mean and SD columns per group, e.g. `Free_mean`, `Free_sd`).

use super::{
    ImportError, ImportOptions, ImportReport, Table, column_score, finish, is_spread, series_from_table, unit_of,
};
use crate::gait::Gait;
use calamine::{Data, Reader};

/// One cell as the importer sees it.
#[derive(Clone, Debug, PartialEq)]
enum Cell {
    Num(f64),
    Text(String),
    Empty,
}

fn cell(d: &Data) -> Cell {
    match d {
        Data::Int(i) => Cell::Num(*i as f64),
        Data::Float(f) => Cell::Num(*f),
        Data::String(s) if s.trim().is_empty() => Cell::Empty,
        Data::String(s) => match s.trim().parse::<f64>() {
            Ok(v) => Cell::Num(v),
            Err(_) => Cell::Text(s.trim().to_string()),
        },
        Data::Empty => Cell::Empty,
        other => Cell::Text(other.to_string()),
    }
}

/// Rows of cells, each with its row number (1-based, as the spreadsheet shows it).
type Rows = Vec<(usize, Vec<Cell>)>;

/// The first sheet with at least a header and one data row: its name and rows.
fn first_table(bytes: &[u8], src: &str) -> Result<(String, Rows), ImportError> {
    let data = |m: String| ImportError::Data {
        source_name: src.into(),
        message: m,
    };
    let mut book = calamine::open_workbook_auto_from_rs(std::io::Cursor::new(bytes))
        .map_err(|e| data(format!("not a readable spreadsheet: {e}")))?;
    for name in book.sheet_names() {
        let range = book
            .worksheet_range(&name)
            .map_err(|e| data(format!("sheet `{name}`: {e}")))?;
        let top = range.start().map_or(0, |(r, _)| r as usize);
        let rows: Rows = range
            .rows()
            .enumerate()
            .map(|(i, r)| (top + i + 1, r.iter().map(cell).collect::<Vec<_>>()))
            .filter(|(_, r)| r.iter().any(|c| *c != Cell::Empty))
            .collect();
        if rows.len() >= 2 {
            return Ok((name, rows));
        }
    }
    Err(data("no sheet holds a table (a header row and data rows)".into()))
}

/// Imports a spreadsheet gait table.
pub fn from_spreadsheet(bytes: &[u8], source: &str, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
    let (sheet, rows) = first_table(bytes, source)?;
    let src = format!("{source}, sheet `{sheet}`");
    let at = |line: usize, column: usize, message: String| ImportError::At {
        source_name: src.clone(),
        line,
        column,
        message,
    };
    let (_, header) = &rows[0];
    let names: Vec<String> = header
        .iter()
        .map(|c| match c {
            Cell::Text(t) => t.clone(),
            Cell::Num(v) => v.to_string(),
            Cell::Empty => String::new(),
        })
        .collect();
    let width = names.iter().rposition(|n| !n.is_empty()).map_or(0, |i| i + 1);
    if width < 2 {
        return Err(at(rows[0].0, 0, "need a header row with at least two columns".into()));
    }
    let body = &rows[1..];
    for (line, r) in body {
        if let Some(i) = (0..width).find(|&i| r.get(i).is_none_or(|c| *c == Cell::Empty)) {
            return Err(at(*line, i + 1, format!("empty cell under `{}`", names[i])));
        }
    }
    let text_cols: Vec<usize> = (0..width)
        .filter(|&i| body.iter().any(|(_, r)| matches!(r[i], Cell::Text(_))))
        .collect();
    let table = match text_cols.as_slice() {
        [] => Table {
            names: names[..width].to_vec(),
            rows: body
                .iter()
                .map(|(_, r)| {
                    r[..width]
                        .iter()
                        .map(|c| if let Cell::Num(v) = c { *v } else { 0.0 })
                        .collect()
                })
                .collect(),
            lines: body.iter().map(|(l, _)| *l).collect(),
        },
        [angle] => long_to_wide(&src, &names[..width], *angle, body, opts)?,
        many => {
            let listed: Vec<&str> = many.iter().map(|&i| names[i].as_str()).collect();
            return Err(ImportError::Data {
                source_name: src.clone(),
                message: format!(
                    "columns {} hold text: a table has numbers only, or (long layout) one column naming the angle",
                    listed.join(", ")
                ),
            });
        }
    };
    if table.rows.len() < 4 {
        return Err(ImportError::Data {
            source_name: src,
            message: format!("need at least 4 data rows, found {}", table.rows.len()),
        });
    }
    // The long layout's wide table names its own hip and knee columns.
    let named = if text_cols.is_empty() {
        opts.clone()
    } else {
        ImportOptions {
            hip: table.names.get(1).cloned(),
            knee: table.names.get(2).cloned(),
            ..opts.clone()
        }
    };
    let s = series_from_table(&src, "spreadsheet", table, &named, None)?;
    finish(&src, s, opts)
}

/// What a value column of the long layout is: its group (the name less the mean or
/// SD word and the unit, e.g. `Free` of `Free mean (deg)`) and whether it is the SD.
fn group_of(name: &str) -> (String, bool) {
    const NOT_GROUP: [&str; 18] = [
        "mean", "avg", "average", "sd", "std", "stdev", "stddev", "sem", "se", "deg", "degrees", "rad", "radians",
        "1e", "2rad", "1e-2rad", "value", "values",
    ];
    let group: Vec<&str> = name
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty() && !NOT_GROUP.contains(&w.to_lowercase().as_str()))
        .collect();
    (group.join("_"), is_spread(&unit_of(name).0))
}

/// The long layout turned into a wide table: phase, hip mean, knee mean and, where the
/// group has them, hip and knee SD.
fn long_to_wide(
    src: &str,
    names: &[String],
    angle: usize,
    body: &[(usize, Vec<Cell>)],
    opts: &ImportOptions,
) -> Result<Table, ImportError> {
    let data = |m: String| ImportError::Data {
        source_name: src.into(),
        message: m,
    };
    let is_phase = |n: &str| {
        let s = unit_of(n).0;
        ["phase", "cycle", "%", "pct", "percent"].iter().any(|w| s.contains(w))
    };
    let phase = (0..names.len())
        .find(|&i| i != angle && is_phase(&names[i]))
        .ok_or_else(|| {
            data(format!(
                "long layout (angles named in `{}`): no phase column",
                names[angle]
            ))
        })?;
    let values: Vec<usize> = (0..names.len()).filter(|&i| i != angle && i != phase).collect();
    let mut groups: Vec<String> = Vec::new();
    for &i in &values {
        let g = group_of(&names[i]).0;
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let group = match (&opts.group, groups.as_slice()) {
        (Some(g), _) => groups
            .iter()
            .find(|x| x.eq_ignore_ascii_case(g))
            .cloned()
            .ok_or_else(|| data(format!("no group `{g}` (groups: {})", groups.join(", "))))?,
        (None, [one]) => one.clone(),
        (None, _) => {
            return Err(data(format!(
                "several groups of mean/SD columns: {}; name one with --group",
                groups.join(", ")
            )));
        }
    };
    let col = |sd: bool| {
        values
            .iter()
            .copied()
            .find(|&i| group_of(&names[i]) == (group.clone(), sd))
    };
    let mean = col(false).ok_or_else(|| data(format!("group `{group}` has no mean column")))?;
    let sd = col(true);
    let text = |r: &[Cell]| {
        if let Cell::Text(t) = &r[angle] {
            t.clone()
        } else {
            String::new()
        }
    };
    let mut angles: Vec<String> = Vec::new();
    for (_, r) in body {
        let a = text(r);
        if !angles.contains(&a) {
            angles.push(a);
        }
    }
    let choose = |joint: &str, given: Option<&str>| -> Result<String, ImportError> {
        if let Some(g) = given {
            return angles
                .iter()
                .find(|a| a.eq_ignore_ascii_case(g))
                .cloned()
                .ok_or_else(|| data(format!("no angle `{g}` in `{}` ({})", names[angle], angles.join(", "))));
        }
        let mut scored: Vec<(i32, &String)> = angles
            .iter()
            .map(|a| (column_score(a, joint, opts.side), a))
            .filter(|s| s.0 > 0)
            .collect();
        scored.sort_by_key(|s| std::cmp::Reverse(s.0));
        match scored.as_slice() {
            [a, b, ..] if a.0 == b.0 => Err(data(format!(
                "several angles could be the {joint}: {}, {}; name one with --{joint}",
                a.1, b.1
            ))),
            [a, ..] => Ok(a.1.clone()),
            [] => Err(data(format!(
                "no {joint} angle in `{}` ({}); name one with --{joint}",
                names[angle],
                angles.join(", ")
            ))),
        }
    };
    let (hip, knee) = (
        choose("hip", opts.hip.as_deref())?,
        choose("knee", opts.knee.as_deref())?,
    );
    let num = |r: &[Cell], i: usize| if let Cell::Num(v) = r[i] { v } else { f64::NAN };
    let curve = |name: &str| -> Vec<(usize, f64, f64, f64)> {
        let mut c: Vec<(usize, f64, f64, f64)> = body
            .iter()
            .filter(|(_, r)| text(r) == name)
            .map(|(l, r)| (*l, num(r, phase), num(r, mean), sd.map_or(0.0, |s| num(r, s))))
            .collect();
        c.sort_by(|a, b| a.1.total_cmp(&b.1));
        c
    };
    let (h, k) = (curve(&hip), curve(&knee));
    if h.len() != k.len() || h.iter().zip(&k).any(|(a, b)| a.1 != b.1) {
        return Err(data(format!(
            "`{hip}` and `{knee}` are not given at the same phases ({} and {} rows)",
            h.len(),
            k.len()
        )));
    }
    let label = |a: &str, i: usize| format!("{a} {}", names[i]);
    let mut wide = vec![names[phase].clone(), label(&hip, mean), label(&knee, mean)];
    if let Some(s) = sd {
        wide.extend([label(&hip, s), label(&knee, s)]);
    }
    Ok(Table {
        names: wide,
        rows: h
            .iter()
            .zip(&k)
            .map(|(a, b)| {
                let mut r = vec![a.1, a.2, b.2];
                if sd.is_some() {
                    r.extend([a.3, b.3]);
                }
                r
            })
            .collect(),
        lines: h.iter().map(|a| a.0).collect(),
    })
}

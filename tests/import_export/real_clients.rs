//! Exports opened by a tool no one here wrote: the DXF read, audited and drawn by
//! ezdxf (`tests/clients/dxf_check.py`; `scripts/test` installs ezdxf and pillow and
//! names the interpreter in `EXOLINK_PYTHON`). The
//! expected geometry comes from the hand solution of D112 in `tests/common`.

use super::common;

use serde_json::Value;
use std::path::Path;
use std::process::Command;

use common::exolink_in as exolink;

/// What ezdxf sees in `file`.
fn ezdxf(file: &Path) -> Value {
    let script = std::fs::canonicalize("tests/clients/dxf_check.py").unwrap();
    // scripts/test installs ezdxf and pillow into a virtual environment and names it here.
    let python = std::env::var_os("EXOLINK_PYTHON").unwrap_or_else(|| "python3".into());
    let out = Command::new(&python)
        .arg(script)
        .arg(file)
        .output()
        .unwrap_or_else(|e| {
            panic!("{python:?} does not run ({e}): scripts/test installs Python with ezdxf and pillow")
        });
    assert!(
        out.status.success(),
        "ezdxf could not read {}: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// A clean file: nothing repaired, nothing wrong, millimetres, drawn visibly.
fn assert_clean(r: &Value) {
    assert_eq!(r["fixes"], serde_json::json!([]), "ezdxf repaired the file");
    assert_eq!(r["errors"], serde_json::json!([]), "ezdxf found errors");
    assert_eq!(r["insunits"], 4, "units are not millimetres");
    assert_eq!(r["version"], "AC1015");
    let entities: usize = r["layers"]
        .as_object()
        .unwrap()
        .values()
        .map(|l| l["circles"].as_array().unwrap().len() + l["polylines"].as_array().unwrap().len())
        .sum();
    assert!(r["rendered_paths"].as_u64().unwrap() as usize >= entities, "{r}");
    for o in r["rendered_opacities"].as_array().unwrap() {
        assert!(
            o.as_str().unwrap().parse::<f64>().unwrap() > 0.99,
            "drawn transparent: {o}"
        );
    }
}

/// The D112 links (by their joints' letters) with the hand solution's distances.
fn hand_links() -> Vec<(&'static str, Vec<f64>)> {
    let p = common::joints(0.0);
    let at = |c: char| p.iter().find(|q| q.0.starts_with(c)).unwrap().1;
    ["ABD", "BC", "CHK", "DEI", "EG", "IJ", "JK"]
        .into_iter()
        .map(|name| {
            let pts: Vec<(f64, f64)> = name.chars().map(at).collect();
            let mut d = Vec::new();
            for i in 0..pts.len() {
                for q in &pts[i + 1..] {
                    d.push(((q.0 - pts[i].0).powi(2) + (q.1 - pts[i].1).powi(2)).sqrt());
                }
            }
            d.sort_by(f64::total_cmp);
            (name, d)
        })
        .collect()
}

fn centre_distances(circles: &[Value]) -> Vec<f64> {
    let c: Vec<(f64, f64)> = circles
        .iter()
        .map(|c| (c[0].as_f64().unwrap(), c[1].as_f64().unwrap()))
        .collect();
    let mut d = Vec::new();
    for i in 0..c.len() {
        for q in &c[i + 1..] {
            d.push(((q.0 - c[i].0).powi(2) + (q.1 - c[i].1).powi(2)).sqrt());
        }
    }
    d.sort_by(f64::total_cmp);
    d
}

#[test]
fn the_parts_dxf_opens_clean_in_ezdxf_with_every_link_flat_apart_and_labelled() {
    let dir = tempfile::tempdir().unwrap();
    let out = exolink(dir.path(), &["export", "--format", "dxf", "--out", "parts.dxf"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = ezdxf(&dir.path().join("parts.dxf"));
    assert_clean(&r);
    let layers = r["layers"].as_object().unwrap();
    let mut boxes = Vec::new();
    for (name, want) in hand_links() {
        let l = &layers[&format!("LINK_{name}")];
        let circles = l["circles"].as_array().unwrap();
        assert_eq!(circles.len(), name.len(), "{name}: one hole per joint");
        assert!(
            circles.iter().all(|c| (c[2].as_f64().unwrap() - 4.0).abs() < 1e-9),
            "{name}: Ø8 mm bores"
        );
        // Laid flat, the holes keep the link's true centre distances.
        for (a, b) in centre_distances(circles).iter().zip(&want) {
            assert!(approx::abs_diff_eq!(a, b, epsilon = 1e-6), "{name}: {a} vs hand {b}");
        }
        let polys = l["polylines"].as_array().unwrap();
        assert_eq!(polys.len(), 1, "{name}");
        assert_eq!(polys[0]["closed"], true);
        boxes.push((name, polys[0].clone()));
    }
    // No two parts overlap, and each lies on a sheet.
    let corner = |p: &Value, k: &str| (p[k][0].as_f64().unwrap(), p[k][1].as_f64().unwrap());
    for (i, (a, pa)) in boxes.iter().enumerate() {
        for (b, pb) in &boxes[i + 1..] {
            let (amin, amax, bmin, bmax) = (
                corner(pa, "min"),
                corner(pa, "max"),
                corner(pb, "min"),
                corner(pb, "max"),
            );
            let apart = amax.0 <= bmin.0 || bmax.0 <= amin.0 || amax.1 <= bmin.1 || bmax.1 <= amin.1;
            assert!(apart, "parts {a} and {b} overlap");
        }
    }
    let sheets = layers["SHEET"]["polylines"].as_array().unwrap();
    for (name, p) in &boxes {
        let (lo, hi) = (corner(p, "min"), corner(p, "max"));
        assert!(
            sheets.iter().any(|s| {
                let (smin, smax) = (corner(s, "min"), corner(s, "max"));
                lo.0 >= smin.0 && lo.1 >= smin.1 && hi.0 <= smax.0 && hi.1 <= smax.1
            }),
            "{name} is off every sheet"
        );
    }
    let texts: Vec<&str> = layers["LABELS"]["texts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    for (name, _) in &boxes {
        assert!(texts.contains(name), "no label {name}: {texts:?}");
    }
    assert!(
        texts.iter().any(|t| t.contains("aluminium") && t.contains("5 mm")),
        "{texts:?}"
    );
}

#[test]
fn the_assembly_dxf_opens_clean_with_holes_where_the_joints_are() {
    let dir = tempfile::tempdir().unwrap();
    let out = exolink(
        dir.path(),
        &["export", "--format", "dxf", "--layout", "assembly", "--out", "a.dxf"],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = ezdxf(&dir.path().join("a.dxf"));
    assert_clean(&r);
    let crank = r["layers"]["LINK_ABD"]["circles"].as_array().unwrap();
    for (name, (x, y)) in common::joints(0.0).into_iter().filter(|j| "ABD".contains(j.0)) {
        assert!(
            crank
                .iter()
                .any(|c| (c[0].as_f64().unwrap() - x).abs() < 1e-6 && (c[1].as_f64().unwrap() - y).abs() < 1e-6),
            "no hole at {name}"
        );
    }
}

#[test]
fn a_part_larger_than_the_sheet_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = exolink(
        dir.path(),
        &["export", "--format", "dxf", "--sheet", "300x200", "--out", "p.dxf"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("CHK") && err.contains("300"),
        "{err}"
    );
    assert!(!dir.path().join("p.dxf").exists());
}

#[test]
fn the_bill_of_materials_lists_every_link_with_masses_from_its_geometry() {
    let dir = tempfile::tempdir().unwrap();
    let out = exolink(dir.path(), &["export", "--format", "bom", "--out", "bom.csv"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(dir.path().join("bom.csv")).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let links: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == "link").collect();
    assert_eq!(links.len(), 7, "{text}");
    // Binary links: a 20 × 5 mm aluminium bar with round ends and two Ø8 mm bores,
    // m = ρ t (2 r L + π r² − 2 π (d/2)²).
    let (rho, t, r, d) = (2700.0, 0.005, 0.010, 0.008);
    for (name, want) in hand_links().into_iter().filter(|l| l.0.len() == 2) {
        let row = links.iter().find(|x| x[1] == name).unwrap();
        let mass: f64 = row[8].parse().unwrap();
        let expect = rho * t * (2.0 * r * want[0] * 1e-3 + std::f64::consts::PI * (r * r - 0.5 * d * d));
        assert!(
            approx::abs_diff_eq!(mass, expect, epsilon = 1e-4),
            "{name}: {mass} kg vs {expect}"
        );
        assert!(row[3].contains(&format!("{:.2}", want[0])), "{row:?}");
    }
    // One pin per joint between two bodies (10 in D112), one bushing per hole (17).
    let qty = |item: &str| rows.iter().find(|r| r[0] == item).unwrap()[2].parse::<usize>().unwrap();
    assert_eq!(qty("pin"), 10);
    let holes: usize = hand_links().iter().map(|l| l.0.len()).sum();
    assert_eq!(qty("bearing"), holes);
    // Their masses: 12 g a pin, 2 g a bushing (the default hardware).
    let kg = |item: &str| rows.iter().find(|r| r[0] == item).unwrap()[8].parse::<f64>().unwrap();
    approx::assert_abs_diff_eq!(kg("pin"), 10.0 * 0.012, epsilon = 1e-9);
    approx::assert_abs_diff_eq!(kg("bearing"), holes as f64 * 0.002, epsilon = 1e-9);
}

#[test]
fn bearing_seats_get_their_own_diameter_in_the_dxf_and_the_bom() {
    // Bearings at the three ground pivots (A crank, G, H hip), Ø10 mm; Ø8 bores for
    // the bushings elsewhere.
    let dir = tempfile::tempdir().unwrap();
    let seats = ["--hole-at", "A=10", "--hole-at", "G=10", "--hole-at", "H=10"];
    let mut args = vec!["export", "--format", "dxf", "--out", "p.dxf"];
    args.extend(seats);
    let out = exolink(dir.path(), &args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = ezdxf(&dir.path().join("p.dxf"));
    assert_clean(&r);
    let radii = |layer: &str| -> Vec<f64> {
        let mut v: Vec<f64> = r["layers"][layer]["circles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c[2].as_f64().unwrap())
            .collect();
        v.sort_by(f64::total_cmp);
        v
    };
    assert_eq!(radii("LINK_ABD"), [4.0, 4.0, 5.0]);
    assert_eq!(radii("LINK_CHK"), [4.0, 4.0, 5.0]);
    assert_eq!(radii("LINK_EG"), [4.0, 5.0]);
    assert_eq!(radii("LINK_IJ"), [4.0, 4.0]);
    let mut args = vec!["export", "--format", "bom", "--out", "bom.csv"];
    args.extend(seats);
    let out = exolink(dir.path(), &args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(dir.path().join("bom.csv")).unwrap();
    assert!(text.contains("Ø10 mm bearing seat,3,"), "{text}");
    assert!(text.contains("Ø6/8 mm flanged bushing,14,"), "{text}");
    // A joint the design does not have is named.
    let out = exolink(
        dir.path(),
        &["export", "--format", "dxf", "--hole-at", "Z=10", "--out", "z.dxf"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("Z"), "{err}");
    assert!(!dir.path().join("z.dxf").exists());
}

#[test]
fn adjustable_links_are_cut_as_slots_and_rows_of_holes_over_their_range() {
    use exolink::study::{Command as Edit, Document, GaitSetSetting, apply};
    use exolink::synthesis::Adjustable;
    let dir = tempfile::tempdir().unwrap();
    let doc = Document::new(exolink::Design::thesis());
    let setting = GaitSetSetting {
        // l10 (link IJ) in a row of holes every 10 mm, l3 (thigh arm CH) in a slot.
        adjustable: vec![
            Adjustable::parse("l10=380..420/10").unwrap(),
            Adjustable::parse("l3=80..100").unwrap(),
        ],
        ..GaitSetSetting::default()
    };
    let doc = apply(&doc, &Edit::SetGaitSet(Box::new(setting.clone()))).unwrap();
    exolink::io::project::save(&doc, &dir.path().join("adj.exoproj")).unwrap();
    let out = exolink(
        dir.path(),
        &["export", "adj.exoproj", "--format", "dxf", "--out", "parts.dxf"],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = ezdxf(&dir.path().join("parts.dxf"));
    assert_clean(&r);
    let layers = r["layers"].as_object().unwrap();
    let centre = |c: &Value| (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
    let dist = |a: (f64, f64), b: (f64, f64)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    // IJ: I's hole and five holes 380, 390, … 420 mm from it on one line.
    let ij = layers["LINK_IJ"]["circles"].as_array().unwrap();
    assert_eq!(ij.len(), 1 + 5, "{ij:?}");
    let holes: Vec<(f64, f64)> = ij.iter().map(centre).collect();
    let i = *holes
        .iter()
        .find(|&&h| holes.iter().all(|&o| o == h || dist(h, o) > 300.0))
        .unwrap();
    let mut from_i: Vec<f64> = holes.iter().filter(|&&h| h != i).map(|&h| dist(i, h)).collect();
    from_i.sort_by(f64::total_cmp);
    for (k, d) in from_i.iter().enumerate() {
        assert!((d - (380.0 + 10.0 * k as f64)).abs() < 1e-6, "{from_i:?}");
    }
    // The outline covers the farthest hole with its half width.
    let ij_outline = &layers["LINK_IJ"]["polylines"].as_array().unwrap()[0];
    let (lo, hi) = (&ij_outline["min"], &ij_outline["max"]);
    for h in &holes {
        assert!(h.0 - 10.0 >= lo[0].as_f64().unwrap() - 1e-6 && h.0 + 10.0 <= hi[0].as_f64().unwrap() + 1e-6);
    }
    // CHK: the holes at H and K, C's hole replaced by a slot 80–100 mm from H on the
    // line K → H → C (D112's K lies on the line CH, beyond H).
    let chk = &layers["LINK_CHK"];
    let c: Vec<(f64, f64)> = chk["circles"].as_array().unwrap().iter().map(centre).collect();
    assert_eq!(c.len(), 2);
    let (h, k) = if (dist(c[0], c[1]) - 370.0).abs() < 1e-6 {
        (c[0], c[1])
    } else {
        panic!("{c:?}")
    };
    let at_h = |hk: ((f64, f64), (f64, f64))| {
        // The hole among the two whose slot ends are 80 and 100 mm from it.
        let (a, b) = hk;
        let u = ((a.0 - b.0) / 370.0, (a.1 - b.1) / 370.0);
        (a, u)
    };
    let polys = chk["polylines"].as_array().unwrap();
    assert_eq!(polys.len(), 2, "the outline and the slot");
    let slot = polys
        .iter()
        .min_by(|p, q| {
            let w = |p: &Value| p["max"][0].as_f64().unwrap() - p["min"][0].as_f64().unwrap();
            w(p).total_cmp(&w(q))
        })
        .unwrap();
    let fits = |(o, u): ((f64, f64), (f64, f64))| {
        let ends = [80.0, 100.0].map(|t| (o.0 + t * u.0, o.1 + t * u.1));
        let want_min = (ends[0].0.min(ends[1].0) - 4.0, ends[0].1.min(ends[1].1) - 4.0);
        let want_max = (ends[0].0.max(ends[1].0) + 4.0, ends[0].1.max(ends[1].1) + 4.0);
        let got = |k: &str, i: usize| slot[k][i].as_f64().unwrap();
        [
            (got("min", 0), want_min.0),
            (got("min", 1), want_min.1),
            (got("max", 0), want_max.0),
            (got("max", 1), want_max.1),
        ]
        .iter()
        .all(|(g, w)| (g - w).abs() < 1e-3)
    };
    // Whichever of the two circles is H, the slot runs from it away from K.
    assert!(fits(at_h((h, k))) || fits(at_h((k, h))), "{slot} from {h:?} {k:?}");
    let texts: Vec<&str> = (layers["LABELS"]["texts"].as_array().unwrap().iter())
        .map(|t| t.as_str().unwrap())
        .collect();
    assert!(
        texts.contains(&"l10: 380–420 mm from I, 5 holes every 10 mm"),
        "{texts:?}"
    );
    assert!(texts.contains(&"l3: 80–100 mm from H, slot"), "{texts:?}");
    // Ø8 mm holes every 5 mm would run into each other: that row is cut as a slot and
    // labelled so.
    let close = GaitSetSetting {
        adjustable: vec![Adjustable::parse("l10=380..420/5").unwrap()],
        ..setting.clone()
    };
    let close = apply(&doc, &Edit::SetGaitSet(Box::new(close))).unwrap();
    exolink::io::project::save(&close, &dir.path().join("close.exoproj")).unwrap();
    let out = exolink(
        dir.path(),
        &["export", "close.exoproj", "--format", "dxf", "--out", "close.dxf"],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = ezdxf(&dir.path().join("close.dxf"));
    let ij = &r["layers"]["LINK_IJ"];
    assert_eq!(ij["circles"].as_array().unwrap().len(), 1);
    assert_eq!(ij["polylines"].as_array().unwrap().len(), 2);
    assert!(
        r["layers"]["LABELS"]["texts"]
            .as_array()
            .unwrap()
            .iter()
            .any(|t| t == "l10: 380–420 mm from I, slot (holes every 5 mm would overlap)"),
        "{}",
        r["layers"]["LABELS"]
    );
    // Ø4 mm holes at J (--hole-at) leave their web every 5 mm: a row, in the drawing
    // and in the bill of materials alike.
    let out = exolink(
        dir.path(),
        &[
            "export",
            "close.exoproj",
            "--format",
            "dxf",
            "--hole-at",
            "J=4",
            "--out",
            "row.dxf",
        ],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = ezdxf(&dir.path().join("row.dxf"));
    assert_eq!(r["layers"]["LINK_IJ"]["circles"].as_array().unwrap().len(), 1 + 9);
    let out = exolink(
        dir.path(),
        &[
            "export",
            "close.exoproj",
            "--format",
            "bom",
            "--hole-at",
            "J=4",
            "--out",
            "row.csv",
        ],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bom = std::fs::read_to_string(dir.path().join("row.csv")).unwrap();
    let line = bom.lines().find(|l| l.starts_with("adjustable,")).unwrap();
    assert!(
        line.contains("row of holes every 5 mm\"") && !line.contains("slot"),
        "{line}"
    );
    // A ground dimension is no part's hole distance: refused by name, nothing written.
    let ground = GaitSetSetting {
        adjustable: vec![Adjustable::parse("l4=140..160").unwrap()],
        ..setting
    };
    let doc = apply(&doc, &Edit::SetGaitSet(Box::new(ground))).unwrap();
    exolink::io::project::save(&doc, &dir.path().join("ground.exoproj")).unwrap();
    let out = exolink(
        dir.path(),
        &["export", "ground.exoproj", "--format", "dxf", "--out", "g.dxf"],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("l4"));
    assert!(!dir.path().join("g.dxf").exists());
}

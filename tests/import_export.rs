//! Gait import (CSV, OpenSim, C3D) and design/data export (JSON, CSV, SVG, DXF, GIF,
//! report), with real files.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
#[path = "import_export/real_clients.rs"]
mod real_clients;

use exolink::Gait;
use exolink::gait::import::{GaitFile, ImportError, ImportOptions, SubjectData, from_csv, from_opensim, import_path};
use proptest::prelude::*;

const TABLE_4_1: &str = "gait_cycle_percent,hip_1e-2rad,knee_1e-2rad
0,57.79,12.71
5,56.32,24.78
10,51.89,32.04
15,44.18,32.51
20,34.21,28.73
25,23.50,23.20
30,13.14,17.89
35,3.60,13.69
40,-4.86,12.54
45,-11.45,16.35
50,-14.52,24.88
55,-12.14,40.34
60,-3.24,65.83
65,11.31,93.66
70,28.47,109.49
75,44.05,109.08
80,54.44,95.26
85,58.31,67.42
90,57.26,32.52
95,55.08,10.44
100,56.12,11.27
";

#[test]
fn the_thesis_table_imports_to_exactly_the_embedded_gait() {
    let (g, report) = from_csv(TABLE_4_1, "table.csv", &ImportOptions::default()).unwrap();
    let thesis = Gait::thesis();
    assert_eq!(g.phases, thesis.phases);
    for j in 0..2 {
        assert_eq!(
            g.joints[j].values_rad, thesis.joints[j].values_rad,
            "{}",
            g.joints[j].name
        );
        assert_eq!(g.joints[j].limits_rad, thesis.joints[j].limits_rad);
    }
    assert_eq!(report.stride_from, "the whole table");
    assert!(!report.knee_negated);
}

#[test]
fn a_csv_without_a_unit_beyond_radians_is_an_error_until_the_unit_is_given() {
    // The thesis gait in degrees: knee peak 62.7°, which could as well be 0.627 rad in
    // 1e-2 rad. Guessing either one silently is a wrong answer half the time.
    let thesis = Gait::thesis();
    let mut text = String::from("phase,hip_flexion_right,knee_flexion_right\n");
    for (i, p) in thesis.phases.iter().enumerate() {
        text += &format!(
            "{},{},{}\n",
            p,
            thesis.joints[0].values_rad[i].to_degrees(),
            thesis.joints[1].values_rad[i].to_degrees()
        );
    }
    let e = from_csv(&text, "deg.csv", &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("hip_flexion_right") && e.contains("--units"), "{e}");
    let opts = ImportOptions {
        units: Some(exolink::gait::import::AngleUnit::Degrees),
        ..ImportOptions::default()
    };
    let (g, report) = from_csv(&text, "deg.csv", &opts).unwrap();
    assert!(!report.units_detected);
    for j in 0..2 {
        for (a, b) in g.joints[j].values_rad.iter().zip(&thesis.joints[j].values_rad) {
            approx::assert_abs_diff_eq!(a, b, epsilon = 1e-12);
        }
    }
    // The same table in 1e-2 rad, said so by the header, reads back the thesis values.
    let centi = text
        .replace(
            "hip_flexion_right,knee_flexion_right",
            "hip_flexion_right_1e-2rad,knee_flexion_right_1e-2rad",
        )
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return l.to_string();
            }
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            format!("{},{},{}", v[0], v[1].to_radians() * 100.0, v[2].to_radians() * 100.0)
        })
        .collect::<Vec<_>>()
        .join("\n");
    let (g, _) = from_csv(&centi, "centi.csv", &ImportOptions::default()).unwrap();
    approx::assert_abs_diff_eq!(
        g.joints[1].values_rad[16],
        thesis.joints[1].values_rad[16],
        epsilon = 1e-12
    );
}

#[test]
fn a_column_in_a_unit_that_is_no_angle_is_refused() {
    let text = "gait_cycle_percent,hip_furlongs,knee_furlongs\n0,1,2\n25,3,2\n50,2,3\n75,2,1\n100,1,2\n";
    let e = from_csv(text, "furlongs.csv", &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("hip_furlongs") && e.contains("not an angle unit"), "{e}");
    let text = "pct,Hip flexion (mm),Knee flexion (mm)\n0,1,2\n25,3,2\n50,2,3\n75,2,1\n100,1,2\n";
    let e = from_csv(text, "mm.csv", &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("`mm`"), "{e}");
}

/// Two strides of the thesis gait at 200 Hz as an OpenSim motion file (degrees, knee
/// negative in flexion, left-leg and distracting columns included).
fn opensim_file() -> String {
    let thesis = Gait::thesis();
    let period = 1.074;
    let mut s = String::from(
        "Coordinates\nversion=1\nnRows=431\nnColumns=6\ninDegrees=yes\n\nUnits are S.I. units (second, meters, Newtons, ...)\nendheader\n",
    );
    s += "time\tpelvis_tilt\thip_flexion_r\thip_adduction_r\tknee_angle_r\thip_flexion_l\n";
    for i in 0..=430 {
        let t = i as f64 / 200.0;
        let ph = t / period;
        let hip = thesis.interpolate(0, ph).to_degrees();
        let knee = thesis.interpolate(1, ph).to_degrees();
        let other = thesis.interpolate(0, ph + 0.5).to_degrees();
        s += &format!("{t:.6}\t3.0\t{hip:.9}\t2.0\t{:.9}\t{other:.9}\n", -knee);
    }
    s
}

#[test]
fn an_opensim_motion_file_gives_the_stride_with_opensim_conventions() {
    let text = opensim_file();
    let opts = ImportOptions {
        stride: Some((0.0, 1.074)),
        ..ImportOptions::default()
    };
    let (g, report) = from_opensim(&text, "walk.mot", &opts).unwrap();
    assert_eq!(report.columns[1], "hip_flexion_r");
    assert_eq!(report.columns[2], "knee_angle_r");
    assert!(report.knee_negated, "OpenSim's knee is negative in flexion");
    assert_eq!(report.units, exolink::gait::import::AngleUnit::Degrees);
    let thesis = Gait::thesis();
    for i in 0..20 {
        for j in 0..2 {
            let want = thesis.joints[j].values_rad[i];
            assert!(
                approx::abs_diff_eq!(g.joints[j].values_rad[i], want, epsilon = 2e-4),
                "phase {i} joint {j}"
            );
        }
    }
    // Without a stride or events the heel strikes come from the kinematics: strides of
    // the file's period, starting within 4 % of the cycle of the table's 0 % (a heel
    // strike in Bovi et al.'s data).
    let (_, r) = from_opensim(&text, "walk.mot", &ImportOptions::default()).unwrap();
    assert!(r.stride_from.contains("kinematics"), "{}", r.stride_from);
    assert!((r.stride[1] - r.stride[0] - 1.074).abs() < 0.01, "{:?}", r.stride);
    let u = (r.stride[0] / 1.074).rem_euclid(1.0);
    assert!(u.min(1.0 - u) < 0.04, "heel strike at {:.1} % of the cycle", 100.0 * u);
}

#[test]
fn a_gait_file_round_trips_and_feeds_the_tools() {
    let dir = tempfile::tempdir().unwrap();
    let mot = dir.path().join("walk.mot");
    std::fs::write(&mot, opensim_file()).unwrap();
    let (g, report) = import_path(
        &mot,
        &ImportOptions {
            stride: Some((0.0, 1.074)),
            ..ImportOptions::default()
        },
    )
    .unwrap();
    let file = GaitFile::new(
        &g,
        SubjectData {
            thigh_length_mm: Some(380.0),
            ..SubjectData::default()
        },
        Some(report),
    );
    let path = dir.path().join("gait.json");
    std::fs::write(&path, file.to_json()).unwrap();
    let (back, _) = import_path(&path, &ImportOptions::default()).unwrap();
    assert_eq!(back, g);
    assert_eq!(GaitFile::parse(&file.to_json(), "x").unwrap(), file);
    // The CLI uses it.
    let out = common::exolink(&["analyze", "--json", "--gait", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn bad_gait_files_name_line_and_column() {
    let e = from_csv(
        "time,hip_deg,knee_deg\n0,1,2\n0.1,x,3\n0.2,1,2\n0.3,1,2\n0.4,1,2\n",
        "bad.csv",
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, ImportError::At { line: 3, column: 2, .. }), "{e}");
    let e = from_csv(
        "time,hip_deg,ankle_deg\n0,1,2\n0.1,1,3\n0.2,1,2\n0.3,1,2\n",
        "bad.csv",
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("knee"), "{e}");
    let e = from_csv("time,hip_deg,knee_deg\n0,1,2\n", "short.csv", &ImportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("at least 4"), "{e}");
    let e = from_csv(
        "time,hip,knee\n0,1,2\n0.2,1,3\n0.1,1,2\n0.3,1,2\n0.4,1,2\n",
        "order.csv",
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, ImportError::At { line: 4, .. }), "{e}");
    let e = from_opensim(
        "no header here\ntime\thip_flexion_r\n",
        "x.mot",
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("endheader"));
    // Too large: refused before reading.
    let dir = tempfile::tempdir().unwrap();
    let huge = dir.path().join("huge.csv");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len(exolink::gait::import::MAX_GAIT_BYTES + 1)
        .unwrap();
    let e = import_path(&huge, &ImportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("at most"), "{e}");
    // Not a C3D file.
    let fake = dir.path().join("fake.c3d");
    std::fs::write(&fake, b"definitely not c3d").unwrap();
    assert!(import_path(&fake, &ImportOptions::default()).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn mutated_gait_files_never_panic(edits in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..4, any::<u8>()), 1..10)) {
        for base in [TABLE_4_1.to_string(), opensim_file()] {
            let mut bytes = base.into_bytes();
            for (at, kind, b) in &edits {
                let i = at.index(bytes.len().max(1));
                match kind {
                    0 if !bytes.is_empty() => { bytes.remove(i.min(bytes.len() - 1)); }
                    1 => bytes.insert(i.min(bytes.len()), *b),
                    2 if !bytes.is_empty() => { let j = i.min(bytes.len() - 1); bytes[j] = *b; }
                    _ => bytes.truncate(i),
                }
            }
            let text = String::from_utf8_lossy(&bytes);
            if let Ok((g, _)) = from_csv(&text, "m.csv", &ImportOptions::default()) {
                prop_assert!(g.joints.iter().all(|j| j.values_rad.iter().all(|v| v.is_finite())));
            }
            let _ = from_opensim(&text, "m.mot", &ImportOptions::default());
            let _ = exolink::gait::import::from_c3d(&bytes, "m.c3d", &ImportOptions::default());
        }
    }
}

#[test]
fn one_design_gives_one_dxf_byte_for_byte_with_no_clock_in_it() {
    // The dxf crate stamps the clock and random GUIDs into every header: a sharded
    // screen's merge then differed from one run in `machine/parts.dxf` alone.
    use exolink::io::export::{DxfOptions, dxf};
    let d = exolink::Design::thesis();
    let a = dxf(&d, 0.0, &DxfOptions::default()).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1100));
    assert!(
        a == dxf(&d, 0.0, &DxfOptions::default()).unwrap(),
        "two exports of one design differ"
    );
    let mut longer = d.clone();
    let i = longer.linkage.param_id("l10").unwrap();
    longer.set_value(i, 420.0).unwrap();
    let b = dxf(&longer, 0.0, &DxfOptions::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let read = |bytes: &[u8], name: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        ::dxf::Drawing::load_file(&path).unwrap().header
    };
    let (ha, hb) = (read(&a, "a.dxf"), read(&b, "b.dxf"));
    // Another drawing, another fingerprint; no clock: the Unix epoch (to the second a
    // Julian-day double holds).
    assert_ne!(ha.fingerprint_guid, hb.fingerprint_guid);
    assert_ne!(ha.fingerprint_guid, ::uuid::Uuid::nil());
    assert!(ha.creation_date_universal.timestamp().abs() <= 1);
    assert!(ha.update_date_universal.timestamp().abs() <= 1);
}

#[test]
fn the_assembly_dxf_has_a_layer_per_link_closed_outlines_and_holes_at_the_joints() {
    use exolink::io::export::{DxfLayout, DxfOptions, dxf, link_layer};
    let d = exolink::Design::thesis();
    let assembly = DxfOptions {
        layout: DxfLayout::Assembly,
        ..DxfOptions::default()
    };
    for phase in [0.0, 0.37] {
        let bytes = dxf(&d, phase, &assembly).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.dxf");
        std::fs::write(&path, &bytes).unwrap();
        let drawing = ::dxf::Drawing::load_file(&path).unwrap();
        let layers: Vec<String> = drawing.layers().map(|l| l.name.clone()).collect();
        for l in &d.linkage.links {
            assert!(layers.contains(&link_layer(&l.name)), "{layers:?}");
        }
        assert!(layers.contains(&"CENTERLINES".to_string()) && layers.contains(&"GROUND".to_string()));
        assert_eq!(drawing.header.default_drawing_units, ::dxf::enums::Units::Millimeters);
        let pose = d.prepare().pose_at_phase(phase).unwrap();
        for l in &d.linkage.links {
            let layer = link_layer(&l.name);
            let circles: Vec<(f64, f64, f64)> = drawing
                .entities()
                .filter(|e| e.common.layer == layer)
                .filter_map(|e| match &e.specific {
                    ::dxf::entities::EntityType::Circle(c) => Some((c.center.x, c.center.y, c.radius)),
                    _ => None,
                })
                .collect();
            assert_eq!(circles.len(), l.joints.len(), "{}", l.name);
            for &j in &l.joints {
                let q = pose[j];
                assert!(
                    circles.iter().any(|c| (c.0 - q.x).abs() < 1e-6
                        && (c.1 - q.y).abs() < 1e-6
                        && (c.2 - 0.5 * assembly.hole_diameter_mm).abs() < 1e-12),
                    "hole for {} on {}",
                    d.linkage.joints[j],
                    l.name
                );
            }
            let outlines: Vec<&::dxf::entities::LwPolyline> = drawing
                .entities()
                .filter(|e| e.common.layer == layer)
                .filter_map(|e| match &e.specific {
                    ::dxf::entities::EntityType::LwPolyline(p) => Some(p),
                    _ => None,
                })
                .collect();
            assert_eq!(outlines.len(), 1);
            assert!(outlines[0].is_closed());
            // Every joint lies inside the outline, at least half the width from its edge
            // (checked on the straight edges' lines).
            let v = &outlines[0].vertices;
            assert!(v.len() >= 4);
            for &j in &l.joints {
                let q = pose[j];
                for k in (0..v.len()).step_by(2) {
                    let (a, b) = (v[k], v[(k + 1) % v.len()]);
                    let (ex, ey) = (b.x - a.x, b.y - a.y);
                    let n = (ex * ex + ey * ey).sqrt();
                    if n < 1e-9 {
                        continue;
                    }
                    // Signed distance to the left of the edge (inside for a CCW outline).
                    let dist = (ex * (q.y - a.y) - ey * (q.x - a.x)) / n;
                    assert!(dist >= 10.0 - 1e-6, "{} {dist}", l.name);
                }
            }
        }
    }
}

#[test]
fn svg_drawings_parse_as_xml_and_the_other_exports_are_real() {
    use exolink::io::export::{cycle_csv, drawing_svg, gif, report_html};
    let d = exolink::Design::thesis();
    let svg = drawing_svg(&d, 0.25).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let texts: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .collect();
    assert!(texts.contains(&"K") && texts.contains(&"370.0"), "{texts:?}");
    // CSV: a header and one row per sample; its no-spring torque is inverse dynamics'.
    let study = exolink::study::Document::new(d.clone());
    let csv = cycle_csv(&study, 120).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 121);
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header.len(), 3 + 2 + 2 * d.linkage.joints.len() + 4);
    let mass = exolink::dynamics::MassModel::thesis_d112(&d.linkage).unwrap();
    let id = exolink::dynamics::inverse_dynamics(
        &d.prepare(),
        &mass,
        &exolink::dynamics::DynamicsSettings {
            samples: 120,
            ..exolink::dynamics::DynamicsSettings::default()
        },
    )
    .unwrap();
    let ti = header.iter().position(|h| *h == "torque_nm").unwrap();
    for (k, line) in lines[1..].iter().enumerate() {
        let v: f64 = line.split(',').nth(ti).unwrap().parse().unwrap();
        approx::assert_abs_diff_eq!(v, id.samples[k].torque_nm, epsilon = 1e-6);
    }
    // GIF: decodes to the frames asked for.
    let bytes = gif(&d, 12, 200, 160, 0.25).unwrap();
    let mut opts = ::gif::DecodeOptions::new();
    opts.set_color_output(::gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(bytes.as_slice()).unwrap();
    let mut frames = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (200, 160));
        frames += 1;
    }
    assert_eq!(frames, 12);
    // Report: every section, with the numbers analyze gives.
    let html = report_html(&study).unwrap();
    for s in [
        "Parameters",
        "Gait fit",
        "Constraint margins",
        "Dynamics",
        "Clutched springs",
        &format!("{:.6}", common::d112_j()),
    ] {
        assert!(html.contains(s), "report lacks {s}");
    }
}

#[test]
fn export_cli_writes_files_atomically() {
    let dir = tempfile::tempdir().unwrap();
    for (fmt, name) in [
        ("json", "d.json"),
        ("svg", "d.svg"),
        ("dxf", "d.dxf"),
        ("report", "d.html"),
    ] {
        let out = dir.path().join(name);
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_exolink"))
            .args([
                "export",
                "--format",
                fmt,
                "--phase",
                "0.5",
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{fmt}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(std::fs::metadata(&out).unwrap().len() > 100);
        // Again, failing half way (a 512-byte file-size limit): the first file stays
        // whole and no temporary file is left.
        let before = std::fs::read(&out).unwrap();
        let o = std::process::Command::new("sh")
            .arg("-c")
            .arg("trap '' XFSZ; ulimit -f 1; exec \"$0\" export --format \"$1\" --phase 0.25 --out \"$2\"")
            .arg(env!("CARGO_BIN_EXE_exolink"))
            .args([fmt, out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(!o.status.success(), "{fmt}: a write past the limit succeeded");
        assert_eq!(std::fs::read(&out).unwrap(), before, "{fmt}: the old file changed");
    }
    // The exported design JSON is the design.
    let back = exolink::Design::load(&dir.path().join("d.json")).unwrap();
    assert_eq!(back, exolink::Design::thesis());
    let leftovers = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".tmp"))
        .count();
    assert_eq!(leftovers, 0);
    let bad = dir.path().join("x.svg");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_exolink"))
        .args([
            "export",
            "--format",
            "svg",
            "--phase",
            "2",
            "--out",
            bad.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--phase"));
    assert!(!bad.exists());
}

/// A C3D file with Plug-in-Gait-style angle channels (flexion in x, degrees) for both
/// legs, written with c3dio.
fn write_c3d(path: &std::path::Path) {
    let thesis = Gait::thesis();
    let mut c = c3dio::C3d::new();
    for g in [
        "POINT",
        "ANALOG",
        "EVENT",
        "FORCE_PLATFORM",
        "TRIAL",
        "SUBJECTS",
        "MANUFACTURER",
        "SEG",
        "EVENT_CONTEXT",
    ] {
        c.parameters.insert_group(g, String::new());
    }
    let (rate, frames) = (100.0f32, 216usize);
    c.points.points = grid::Grid::new(frames, 4);
    for f in 0..frames {
        let ph = f as f64 / f64::from(rate) / 1.074;
        let vals = [
            thesis.interpolate(0, ph).to_degrees(),
            thesis.interpolate(1, ph).to_degrees(),
            thesis.interpolate(0, ph + 0.5).to_degrees(),
            thesis.interpolate(1, ph + 0.5).to_degrees(),
        ];
        for (k, v) in vals.iter().enumerate() {
            let p = &mut c.points.points[(f, k)];
            p.point = [*v as f32, 1.0, 2.0];
            p.residual = 1.0;
            p.cameras = [true; 7];
        }
    }
    c.points.labels = ["RHipAngles", "RKneeAngles", "LHipAngles", "LKneeAngles"]
        .map(String::from)
        .to_vec();
    c.points.descriptions = vec![String::new(); 4];
    c.points.frame_rate = rate;
    c.points.scale_factor = 1.0;
    c.points.format = c3dio::DataFormat::Float;
    c.points.first_frame = 1;
    c.points.last_frame = frames as u16;
    c.write_path(path.to_path_buf()).unwrap();
}

#[test]
fn a_c3d_file_written_by_the_test_imports_per_side() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("walk.c3d");
    write_c3d(&path);
    let thesis = Gait::thesis();
    for (side, shift) in [
        (exolink::gait::import::Side::Right, 0.0),
        (exolink::gait::import::Side::Left, 0.5),
    ] {
        let (g, report) = import_path(
            &path,
            &ImportOptions {
                side,
                stride: Some((0.0, 1.074)),
                ..ImportOptions::default()
            },
        )
        .unwrap();
        assert_eq!(report.format, "c3d");
        for i in 0..20 {
            let ph = g.phases[i];
            // Table 4.1 does not close (0 % and 100 % differ): skip the jump.
            let wrapped = (ph + shift).fract();
            if !(0.03..0.97).contains(&wrapped) {
                continue;
            }
            for j in 0..2 {
                let want = thesis.interpolate(j, ph + shift);
                // Float32 storage and 100 Hz linear resampling.
                assert!(
                    approx::abs_diff_eq!(g.joints[j].values_rad[i], want, epsilon = 3e-3),
                    "{side:?} phase {ph} joint {j}"
                );
            }
        }
    }
    // Asking for a channel that is not there names the ones that are.
    let e = import_path(
        &path,
        &ImportOptions {
            hip: Some("RHipAngle".into()),
            stride: Some((0.0, 1.0)),
            ..ImportOptions::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("RHipAngles"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 150, ..ProptestConfig::default() })]

    #[test]
    fn mutated_c3d_files_never_panic(edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..12), cut in any::<prop::sample::Index>()) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("w.c3d");
        write_c3d(&path);
        let mut bytes = std::fs::read(&path).unwrap();
        for (at, b) in &edits {
            let i = at.index(bytes.len());
            bytes[i] = *b;
        }
        if cut.index(4) == 0 {
            let n = cut.index(bytes.len());
            bytes.truncate(n);
        }
        let opts = ImportOptions { stride: Some((0.0, 1.0)), ..ImportOptions::default() };
        if let Ok((g, _)) = exolink::gait::import::from_c3d(&bytes, "m.c3d", &opts) {
            prop_assert!(g.joints.iter().all(|j| j.values_rad.iter().all(|v| v.is_finite())));
        }
    }
}

#[test]
fn svg_dimension_labels_never_overlap_each_other_or_the_joint_letters() {
    use exolink::Vec2;
    use exolink::io::export::{DIMENSION_FONT_PX, drawing_svg, text_box, text_width};
    for phase in [0.0, 0.1, 0.25, 0.4, 0.55, 0.7, 0.85] {
        let svg = drawing_svg(&exolink::Design::thesis(), phase).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let num = |n: &roxmltree::Node, a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
        let mut boxes: Vec<(String, (Vec2, Vec2))> = Vec::new();
        for n in doc.descendants().filter(|n| n.has_tag_name("text")) {
            let text = n.text().unwrap_or("").to_string();
            if n.attribute("class") == Some("dim") {
                let (x, y) = (num(&n, "x"), num(&n, "y"));
                let t = n.attribute("transform").unwrap();
                let ang: f64 = t["rotate(".len()..].split(' ').next().unwrap().parse().unwrap();
                let w = text_width(text.chars().count(), DIMENSION_FONT_PX);
                boxes.push((
                    text,
                    text_box(Vec2::new(x, y), w, DIMENSION_FONT_PX + 2.0, ang.to_radians()),
                ));
            } else if n.attribute("font-size") == Some("11") {
                let (x, y) = (num(&n, "x"), num(&n, "y"));
                let w = text_width(text.chars().count(), 11.0);
                boxes.push((
                    format!("joint {text}"),
                    (Vec2::new(x, y - 11.0), Vec2::new(x + w, y + 3.0)),
                ));
            }
        }
        let dims = boxes.iter().filter(|b| !b.0.starts_with("joint")).count();
        // 13 link dimensions (pairs of joints on each link) and 3 between ground pivots.
        assert_eq!(dims, 16, "at {phase}");
        for (i, (a, ba)) in boxes.iter().enumerate() {
            for (b, bb) in &boxes[i + 1..] {
                if a.starts_with("joint") && b.starts_with("joint") {
                    continue; // the schematic's own letters
                }
                let apart = ba.1.x <= bb.0.x || bb.1.x <= ba.0.x || ba.1.y <= bb.0.y || bb.1.y <= ba.0.y;
                assert!(apart, "at {phase}: {a} overlaps {b}");
            }
        }
    }
}

#[test]
fn a_link_is_a_plate_only_when_its_joints_enclose_an_area() {
    use exolink::Vec2;
    use exolink::linkage::geometry::plate;
    let tri = [Vec2::new(0.0, 0.0), Vec2::new(100.0, 0.0), Vec2::new(30.0, 40.0)];
    assert_eq!(plate(&tri).map(|h| h.len()), Some(3));
    // In line, or off the line by a hair: bars, not a plate.
    for off in [0.0, 1e-9, 1e-5] {
        let sliver = [Vec2::new(0.0, 0.0), Vec2::new(40.0, off), Vec2::new(100.0, 0.0)];
        assert!(plate(&sliver).is_none(), "{off}");
    }
    // Two joints in the same place.
    let twin = [Vec2::new(0.0, 0.0), Vec2::new(0.0, 0.0), Vec2::new(100.0, 0.0)];
    assert!(plate(&twin).is_none());
    // A GIF of a design with a ternary plate fills it: the plate colour appears.
    let g = exolink::io::export::gif(&exolink::Design::thesis(), 2, 240, 200, 0.25).unwrap();
    let mut dec = ::gif::DecodeOptions::new();
    dec.set_color_output(::gif::ColorOutput::RGBA);
    let mut r = dec.read_info(g.as_slice()).unwrap();
    let f = r.read_next_frame().unwrap().unwrap();
    let plate_px = f
        .buffer
        .chunks(4)
        .filter(|p| (i32::from(p[0]) - 201).abs() < 40 && (i32::from(p[2]) - 222).abs() < 40 && p[1] > 150)
        .count();
    assert!(plate_px > 200, "{plate_px} plate pixels");
}

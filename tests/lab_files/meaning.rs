//! Gait data checked for meaning, not only for form: a corrupt value, a stated unit the
//! values contradict, one column given as both joints, the time given as a joint. Each
//! imported with exit 0 and a wrong answer before.

use super::lab;
use crate::common::normative;
use exolink::gait::import::{ImportOptions, from_csv, from_opensim};

#[test]
fn one_corrupt_cell_is_refused_not_scored_as_a_perfect_fit() {
    let text = std::fs::read_to_string(normative("schwartz2008_Free_sagittal_hip_knee.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[9].split(',').map(str::to_string).collect();
    cells[1] = "1e308".into();
    lines[9] = cells.join(",");
    let e = from_csv(&lines.join("\n"), "corrupt.csv", &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joint `hip`") && e.contains("±180°") && e.contains("corrupt.csv"),
        "{e}"
    );
    // The number is printed short, not as 309 digits.
    assert!(e.len() < 300, "{e}");
    // A thesis-style table goes through the same check.
    let thesis = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/gait_bovi2011.csv")).unwrap();
    let row = thesis.lines().nth(3).unwrap();
    let hip = row.split(',').nth(1).unwrap();
    let bad = thesis.replacen(row, &row.replacen(hip, "1e300", 1), 1);
    assert!(bad != thesis);
    let e = exolink::Gait::from_csv(&bad, "table.csv").unwrap_err().to_string();
    assert!(e.contains("±180°"), "{e}");
}

#[test]
fn a_header_saying_radians_over_degrees_is_refused_naming_both() {
    let text = std::fs::read_to_string(lab("normal_gait.mot")).unwrap();
    assert!(text.contains("inDegrees=yes"));
    let wrong = text.replacen("inDegrees=yes", "inDegrees=no", 1);
    let e = from_opensim(&wrong, "wrong.mot", &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("inDegrees=no") && e.contains("only degrees"), "{e}");
    // Stated as the truth, it imports.
    let deg = ImportOptions {
        units: Some(exolink::gait::import::AngleUnit::Degrees),
        ..ImportOptions::default()
    };
    assert!(from_opensim(&wrong, "wrong.mot", &deg).is_ok());
}

#[test]
fn the_hip_and_knee_are_two_columns_and_neither_is_the_time() {
    let text = std::fs::read_to_string(lab("subject01_walk1_ik.mot")).unwrap();
    let same = ImportOptions {
        knee: Some("hip_flexion_r".into()),
        ..ImportOptions::default()
    };
    let e = from_opensim(&text, "s.mot", &same).unwrap_err().to_string();
    assert!(e.contains("both be column `hip_flexion_r`"), "{e}");
    let time = ImportOptions {
        hip: Some("time".into()),
        ..ImportOptions::default()
    };
    let e = from_opensim(&text, "s.mot", &time).unwrap_err().to_string();
    assert!(e.contains("`time` is the time column"), "{e}");
    // Without the flags the file imports.
    assert!(from_opensim(&text, "s.mot", &ImportOptions::default()).is_ok());
}

mod fuzzed {
    use exolink::gait::import::{ImportOptions, from_csv};
    use proptest::prelude::*;

    /// The thesis table (Table 4.1 in 1e-2 rad) with `edits` applied: a cell set to a
    /// value, or the rows from one on dropped.
    fn edited(edits: &[(prop::sample::Index, prop::sample::Index, f64)], cut: Option<usize>) -> String {
        let mut rows: Vec<[f64; 3]> = crate::common::TABLE_4_1.iter().map(|r| [r.0, r.1, r.2]).collect();
        for (r, c, v) in edits {
            let (r, c) = (r.index(rows.len()), c.index(3));
            rows[r][c] = *v;
        }
        if let Some(n) = cut {
            rows.truncate(n.max(1));
        }
        let mut s = String::from("gait_cycle_percent,hip_1e-2rad,knee_1e-2rad\n");
        for r in rows {
            s += &format!("{},{},{}\n", r[0], r[1], r[2]);
        }
        s
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

        /// The audit's gait-table fuzzer: any gait either reader accepts is one a
        /// design can be scored on — finite, within ±180°, covering the whole cycle.
        #[test]
        fn an_accepted_gait_table_is_finite_physiological_and_whole(
            edits in proptest::collection::vec((
                any::<prop::sample::Index>(),
                any::<prop::sample::Index>(),
                prop_oneof![Just(1e308), Just(-1e300), Just(1e-320), Just(400.0), Just(-400.0), -200.0f64..200.0],
            ), 0..3),
            cut in proptest::option::of(1usize..21),
        ) {
            let text = edited(&edits, cut);
            let accepted = [
                exolink::gait::Gait::from_csv(&text, "t.csv").ok(),
                from_csv(&text, "t.csv", &ImportOptions::default()).ok().map(|(g, _)| g),
            ];
            for g in accepted.into_iter().flatten() {
                for j in &g.joints {
                    prop_assert!(j.values_rad.iter().all(|v| v.is_finite() && v.abs() <= std::f64::consts::PI), "{text}");
                }
                prop_assert!(exolink::gait::check_coverage(&g.phases).is_ok(), "{text}");
                let widest = g.phases.windows(2).map(|w| w[1] - w[0]).chain([1.0 - g.phases[g.phases.len() - 1]]).fold(0.0, f64::max);
                prop_assert!(widest <= 0.25 + 1e-9, "a gap of {widest} in {text}");
            }
        }
    }
}

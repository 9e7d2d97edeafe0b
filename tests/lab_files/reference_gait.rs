//! The reference gait: the embedded thesis table, interpolation, ranges of motion,
//! limits and errors on malformed tables.

use super::common;

use approx::assert_abs_diff_eq;
use exolink::Gait;
use exolink::gait::GaitError;

#[test]
fn embedded_gait_is_thesis_table_4_1() {
    let g = Gait::thesis();
    assert_eq!(g.phases.len(), 21);
    // Thesis Table 4.1 as printed (`tests/common`): gait %, hip and knee in 1e-2 rad.
    let rows: Vec<[f64; 3]> = common::TABLE_4_1.iter().map(|&(a, b, c)| [a, b, c]).collect();
    for (i, r) in rows.iter().enumerate() {
        assert_abs_diff_eq!(g.phases[i], r[0] / 100.0, epsilon = 1e-15);
        assert_abs_diff_eq!(g.joints[0].values_rad[i], r[1] / 100.0, epsilon = 1e-15);
        assert_abs_diff_eq!(g.joints[1].values_rad[i], r[2] / 100.0, epsilon = 1e-15);
    }
    assert_eq!(g.joints[0].name, "hip");
    assert_eq!(g.joints[1].name, "knee");
    assert_eq!(g.joints[0].limits_rad, (-0.52, 1.92));
    assert_eq!(g.joints[1].limits_rad, (0.09, 2.53));
}

#[test]
fn ranges_of_motion_and_weights() {
    let g = Gait::thesis();
    // Hip: max 58.31 (85 %), min −14.52 (50 %); knee: max 109.49 (70 %), min 10.44 (95 %).
    assert_abs_diff_eq!(g.range_of_motion(0), 0.5831 + 0.1452, epsilon = 1e-12);
    assert_abs_diff_eq!(g.range_of_motion(1), 1.0949 - 0.1044, epsilon = 1e-12);
    assert_abs_diff_eq!(g.periodicity_gap(0).unwrap(), 0.5612 - 0.5779, epsilon = 1e-12);
}

#[test]
fn interpolation_is_exact_at_samples_smooth_and_periodic() {
    let g = Gait::thesis();
    for j in 0..2 {
        for i in 0..20 {
            assert_abs_diff_eq!(
                g.interpolate(j, g.phases[i]),
                g.joints[j].values_rad[i],
                epsilon = 1e-12
            );
        }
        // Periodic in phase.
        for s in [0.013, 0.37, 0.5, 0.9121] {
            assert_abs_diff_eq!(g.interpolate(j, s), g.interpolate(j, s + 1.0), epsilon = 1e-12);
            assert_abs_diff_eq!(g.interpolate(j, s), g.interpolate(j, s - 2.0), epsilon = 1e-12);
        }
        // C1 inside the stride: one-sided slopes agree at an interior knot.
        let h = 1e-7;
        let knot = 0.35;
        let left = (g.interpolate(j, knot) - g.interpolate(j, knot - h)) / h;
        let right = (g.interpolate(j, knot + h) - g.interpolate(j, knot)) / h;
        assert!(
            approx::abs_diff_eq!(left, right, epsilon = 1e-4 * (1.0 + left.abs())),
            "{left} vs {right}"
        );
        // Between samples it stays near them (no overshoot beyond the neighbours' span
        // by more than a little).
        let mid = g.interpolate(j, 0.725);
        let (a, b) = (g.joints[j].values_rad[14], g.joints[j].values_rad[15]);
        assert!(mid > a.min(b) - 0.05 && mid < a.max(b) + 0.05);
    }
}

#[test]
fn malformed_tables_name_line_and_column() {
    let bad_number = "gait_cycle_percent,hip_rad,knee_rad\n0,0.1,0.2\n50,abc,0.3\n100,0.1,0.2\n";
    match Gait::from_csv(bad_number, "t") {
        Err(GaitError::At { line, column, .. }) => assert_eq!((line, column), (3, 2)),
        other => panic!("{other:?}"),
    }
    let short_row = "gait_cycle_percent,hip_rad,knee_rad\n0,0.1,0.2\n50,0.3\n100,0.1,0.2\n";
    match Gait::from_csv(short_row, "t") {
        Err(GaitError::At { line, .. }) => assert_eq!(line, 3),
        other => panic!("{other:?}"),
    }
    let unsorted = "gait_cycle_percent,hip_rad\n0,0.1\n60,0.2\n40,0.3\n";
    let e = Gait::from_csv(unsorted, "t").unwrap_err().to_string();
    assert!(e.contains("line 4"), "{e}");
    let bad_unit = "gait_cycle_percent,hip_furlongs\n0,0.1\n50,0.2\n";
    let e = Gait::from_csv(bad_unit, "t").unwrap_err().to_string();
    assert!(e.contains("furlongs"), "{e}");
    assert!(Gait::from_csv("", "t").is_err());
    assert!(Gait::from_csv("gait_cycle_percent,hip_rad\n", "t").is_err());
    let nan = "gait_cycle_percent,hip_rad\n0,NaN\n25,0.1\n50,0.2\n75,0.3\n";
    match Gait::from_csv(nan, "t") {
        Err(GaitError::At { line, column, message }) => {
            assert_eq!((line, column), (2, 2));
            assert!(
                message.contains("not finite") || message.contains("not a number"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn degrees_and_radians_columns_agree() {
    let rad = "gait_cycle_percent,hip_rad,knee_rad\n0,0.5,0.1\n40,-0.1,0.2\n70,0.3,0.9\n100,0.5,0.1\n";
    let deg = format!(
        "gait_cycle_percent,hip_deg,knee_deg\n0,{},{}\n40,{},{}\n70,{},{}\n100,{},{}\n",
        0.5f64.to_degrees(),
        0.1f64.to_degrees(),
        (-0.1f64).to_degrees(),
        0.2f64.to_degrees(),
        0.3f64.to_degrees(),
        0.9f64.to_degrees(),
        0.5f64.to_degrees(),
        0.1f64.to_degrees()
    );
    let a = Gait::from_csv(rad, "r").unwrap();
    let b = Gait::from_csv(&deg, "d").unwrap();
    for j in 0..2 {
        for (x, y) in a.joints[j].values_rad.iter().zip(&b.joints[j].values_rad) {
            assert_abs_diff_eq!(x, y, epsilon = 1e-12);
        }
    }
}

//! Dynamics against physics: energy balance, a pendulum-equivalent linkage, the spring
//! decomposition against full inverse dynamics, and the thesis's spring savings.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use exolink::dynamics::*;
use exolink::structure::{find_assembling_values, parse_design};
use exolink::{Design, Vec2};

/// d/dt by central differences over a periodic series sampled every `dt`.
fn ddt(x: &[f64], dt: f64) -> Vec<f64> {
    // Sixth-order central differences on the periodic cycle: truncation O(dt⁶), so the
    // balance below is judged at the level the dynamics achieve, not the stencil's.
    let n = x.len();
    let at = |k: usize, o: isize| x[(k as isize + o).rem_euclid(n as isize) as usize];
    (0..n)
        .map(|k| (45.0 * (at(k, 1) - at(k, -1)) - 9.0 * (at(k, 2) - at(k, -2)) + (at(k, 3) - at(k, -3))) / (60.0 * dt))
        .collect()
}

/// Checks P_motor + P_springs − P_friction = d/dt(KE + PE) at every sample, and
/// returns the largest mismatch relative to the largest power.
fn energy_balance(c: &Cycle) -> f64 {
    let n = c.samples.len();
    let dt = c.period_s / n as f64;
    let e: Vec<f64> = c.samples.iter().map(|s| s.kinetic_j + s.potential_j).collect();
    let de = ddt(&e, dt);
    let scale = c.samples.iter().map(|s| s.power_w.abs()).fold(1e-9, f64::max);
    c.samples
        .iter()
        .zip(&de)
        .map(|(s, d)| (s.power_w + s.spring_power_w - s.friction_power_w - d).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn energy_balances_for_several_designs_speeds_springs_and_friction() {
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    let springs = vec![
        Spring {
            output: "hip".into(),
            geometry: SpringGeometry::Torsional,
            k_nm_per_rad: 8.0,
            engagement: Engagement::Unclutched { rest_rad: 0.2 },
        },
        Spring {
            output: "knee".into(),
            geometry: SpringGeometry::Torsional,
            k_nm_per_rad: 30.0,
            engagement: Engagement::Clutched {
                windows: vec![(0.1, 0.6)],
                smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
            },
        },
    ];
    for speed in [0.25, 0.5, 1.0] {
        for (springs, friction) in [
            (vec![], Friction::default()),
            (springs.clone(), Friction::default()),
            (
                vec![],
                Friction {
                    viscous_nms: 0.02,
                    coulomb_nm: 0.0,
                },
            ),
            (
                vec![],
                Friction {
                    viscous_nms: 0.0,
                    coulomb_nm: 0.05,
                },
            ),
        ] {
            let settings = DynamicsSettings {
                crank: CrankMotion::Constant { speed_fraction: speed },
                samples: 2880,
                springs: springs.clone(),
                friction,
            };
            let c = inverse_dynamics(&p, &mass, &settings).unwrap();
            let err = energy_balance(&c);
            // Sixth-order differences at 2880 samples leave about 4e-12 of the power
            // scale here: the balance holds to round-off.
            assert!(
                err < 1e-9,
                "speed {speed}, {} springs: balance off by {err}",
                springs.len()
            );
            let z = c.sizing();
            if springs.is_empty() && friction == Friction::default() {
                // A periodic motion without losses needs no net work.
                assert!(z.net_work_j.abs() < 1e-9 * z.energy_j.max(1.0), "net {}", z.net_work_j);
            }
        }
    }
    // Another topology with estimated masses and the human leg attached.
    let (_, lk) = parse_design("KGC122").unwrap();
    let v = find_assembling_values(&lk, 5, 5000, 360, 2.0).unwrap();
    let p = lk.prepare(&v).unwrap();
    let mass = MassModel::estimate(&lk, &p, 0.25, Some(&Subject::default())).unwrap();
    assert!(
        mass.elements.iter().any(|e| e.name == "thigh") && mass.elements.iter().any(|e| e.name == "shank and foot")
    );
    for speed in [0.25, 1.0] {
        let c = inverse_dynamics(
            &p,
            &mass,
            &DynamicsSettings {
                crank: CrankMotion::Constant { speed_fraction: speed },
                samples: 2880,
                ..DynamicsSettings::default()
            },
        )
        .unwrap();
        assert!(energy_balance(&c) < 1e-9);
        assert!(c.sizing().net_work_j.abs() < 1e-8 * c.sizing().energy_j.max(1.0));
    }
}

#[test]
fn a_linkage_with_all_mass_on_the_thigh_drives_a_pendulum() {
    // Only the thigh CHK has mass: the motor must supply exactly the torque of a
    // pendulum about the fixed hip H, transmitted by virtual work: τ·ω = τ_pend·q̇.
    let d = Design::thesis();
    let p = d.prepare();
    let lk = &d.linkage;
    let thigh = lk.link_id("CHK").unwrap();
    let (m, ic, r) = (9.0, 0.15, 0.2);
    let mass = MassModel {
        elements: vec![MassElement {
            name: "pendulum".into(),
            link: thigh,
            mass_kg: m,
            inertia_kgm2: ic,
            com: ComSpec {
                from: lk.joint_id("H").unwrap(),
                toward: lk.joint_id("K").unwrap(),
                r_m: r,
                gamma_rad: 0.0,
            },
        }],
    };
    let c = inverse_dynamics(&p, &mass, &DynamicsSettings::default()).unwrap();
    let ps = pendulum_study(
        &p,
        &Pendulum {
            mass_kg: m,
            inertia_kgm2: ic + m * r * r,
            length_m: 2.0 * r,
        },
        DEFAULT_SPEED_FRACTION,
        720,
    )
    .unwrap();
    for (k, s) in c.samples.iter().enumerate() {
        let expected = ps.tau0[k] * ps.omega[k] / s.crank_speed;
        assert!(
            approx::abs_diff_eq!(s.torque_nm, expected, epsilon = 1e-9 * (1.0 + expected.abs())),
            "sample {k}: {} vs {expected}",
            s.torque_nm
        );
    }
}

#[test]
fn ground_reactions_carry_the_weight_over_a_cycle() {
    // Σ (forces from the ground) = Σ m (a − g); over a periodic cycle the mean COM
    // acceleration vanishes, so the ground carries exactly the total weight.
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    for speed in [0.25, 1.0] {
        let c = inverse_dynamics(
            &p,
            &mass,
            &DynamicsSettings {
                crank: CrankMotion::Constant { speed_fraction: speed },
                ..DynamicsSettings::default()
            },
        )
        .unwrap();
        let ground: Vec<usize> = (0..c.pairs.len()).filter(|&i| c.pairs[i].1.is_none()).collect();
        assert_eq!(ground.len(), 3, "A, H and G");
        let n = c.samples.len() as f64;
        let mean = c
            .samples
            .iter()
            .map(|s| ground.iter().fold(Vec2::ZERO, |a, &i| a + s.reactions_n[i]))
            .fold(Vec2::ZERO, |a, b| a + b);
        let mean = (1.0 / n) * mean;
        let weight = mass.total_kg() * GRAVITY;
        assert!(
            mean.x.abs() < 1e-6 * weight && (mean.y - weight).abs() < 1e-6 * weight,
            "{mean:?} vs {weight}"
        );
    }
}

#[test]
fn a_static_thigh_is_held_by_the_torque_the_weight_needs() {
    // Extremely slow: inertia vanishes and τ = −(∂V/∂φ) = m g ẏ_com / ω.
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    let slow = DynamicsSettings {
        crank: CrankMotion::Constant { speed_fraction: 1e-4 },
        samples: 360,
        ..DynamicsSettings::default()
    };
    let c = inverse_dynamics(&p, &mass, &slow).unwrap();
    let n = c.samples.len();
    let dphi = std::f64::consts::TAU / n as f64;
    for k in 0..n {
        // dV/dφ by differences of the potential energy along the (clockwise) crank.
        let dv = (c.samples[(k + 1) % n].potential_j - c.samples[(k + n - 1) % n].potential_j) / (2.0 * -dphi);
        let tau = c.samples[k].torque_nm;
        assert!(
            approx::abs_diff_eq!(tau, dv, epsilon = 1e-3 * (1.0 + dv.abs())),
            "sample {k}: τ {tau} vs dV/dφ {dv}"
        );
    }
}

#[test]
fn the_spring_decomposition_matches_full_inverse_dynamics() {
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    let study = SpringStudy::of_linkage(&p, &mass, &DynamicsSettings::default()).unwrap();
    let springs = vec![
        Spring {
            output: "hip".into(),
            geometry: SpringGeometry::Torsional,
            k_nm_per_rad: 11.0,
            engagement: Engagement::Clutched {
                windows: vec![(0.8, 0.3)],
                smooth_per_s: None,
            },
        },
        Spring {
            output: "knee".into(),
            geometry: SpringGeometry::Torsional,
            k_nm_per_rad: 25.0,
            engagement: Engagement::Unclutched { rest_rad: 0.5 },
        },
    ];
    let full = inverse_dynamics(
        &p,
        &mass,
        &DynamicsSettings {
            springs: springs.clone(),
            ..DynamicsSettings::default()
        },
    )
    .unwrap();
    let tau = study.torque(&springs);
    for (a, s) in tau.iter().zip(&full.samples) {
        approx::assert_abs_diff_eq!(*a, s.torque_nm, epsilon = 1e-9 * (1.0 + a.abs()));
    }
    approx::assert_abs_diff_eq!(study.energy(&springs), full.sizing().energy_j, epsilon = 1e-9);
}

#[test]
fn clutched_springs_meet_or_beat_the_thesis_savings() {
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    let study = SpringStudy::of_linkage(&p, &mass, &DynamicsSettings::default()).unwrap();
    let kind = SpringKind::Clutched {
        smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
    };
    let cases = thesis_cases(&study, kind, 100.0).unwrap();
    let saving = |c: &str| cases.iter().find(|x| x.case == c).unwrap().saving_percent;
    assert_eq!(saving("none"), 0.0);
    assert!(saving("hip") >= 17.59, "hip {}", saving("hip"));
    assert!(saving("knee") >= 15.26, "knee {}", saving("knee"));
    assert!(saving("both") >= 30.85, "both {}", saving("both"));
    // Each optimum is what a full inverse-dynamics run with those springs gives.
    for c in &cases {
        let springs: Vec<Spring> = c.springs.iter().map(|s| s.spring.clone()).collect();
        let full = inverse_dynamics(
            &p,
            &mass,
            &DynamicsSettings {
                springs,
                ..DynamicsSettings::default()
            },
        )
        .unwrap();
        assert!(
            approx::abs_diff_eq!(full.sizing().energy_j, c.energy_j, epsilon = 1e-9),
            "{}",
            c.case
        );
    }
    // Both springs: every start ends at the same energy.
    let both = cases.iter().find(|x| x.case == "both").unwrap();
    assert!(both.starts_energy_j.len() >= 2);
    for e in &both.starts_energy_j {
        assert!(
            approx::abs_diff_eq!(*e, both.energy_j, epsilon = 1e-3 * both.energy_j),
            "{:?}",
            both.starts_energy_j
        );
    }
    // The window search is global: no random window does better than the optimum.
    let hip = cases.iter().find(|x| x.case == "hip").unwrap();
    let mut seed = 12345u64;
    for _ in 0..300 {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let a = (seed >> 11) as f64 / (1u64 << 53) as f64;
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let b = (seed >> 11) as f64 / (1u64 << 53) as f64;
        for k in [2.0, 5.0, 10.0, 20.0, 40.0] {
            let s = Spring {
                output: "hip".into(),
                geometry: SpringGeometry::Torsional,
                k_nm_per_rad: k,
                engagement: Engagement::Clutched {
                    windows: vec![(a, b)],
                    smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
                },
            };
            assert!(study.energy(&[s]) >= hip.energy_j - 1e-9);
        }
    }
}

#[test]
fn the_pendulum_study_shows_the_speed_trend() {
    let d = Design::thesis();
    let p = d.prepare();
    let mut last_saving = -1.0;
    for speed in [0.25, 0.5, 0.75, 1.0] {
        let ps = pendulum_study(&p, &Pendulum::default(), speed, 720).unwrap();
        let u = ps.optimise("hip", &["hip"], SpringKind::Unclutched, 100.0).unwrap();
        let c = ps
            .optimise(
                "hip",
                &["hip"],
                SpringKind::Clutched {
                    smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
                },
                100.0,
            )
            .unwrap();
        // A clutch can always be left on, so clutched springs save at least as much
        // (up to the release's smoothing), and unclutched springs help more at speed.
        assert!(
            c.energy_j <= u.energy_j * (1.0 + 1e-3),
            "{speed}: {} vs {}",
            c.energy_j,
            u.energy_j
        );
        assert!(u.saving_percent >= last_saving - 1e-9, "{speed}");
        last_saving = u.saving_percent;
    }
    let bad = pendulum_study(&p, &Pendulum::default(), 0.0, 720);
    assert!(matches!(bad, Err(DynamicsError::Settings(_))));
}

#[test]
fn bad_mass_models_are_named() {
    let (_, lk) = parse_design("B12").unwrap();
    let e = MassModel::thesis_d112(&lk).unwrap_err();
    assert!(e.to_string().contains("type D"), "{e}");
}

#[test]
fn the_reduced_model_is_the_newton_euler_solution() {
    // τ = M φ̈ + ½ M′ φ̇² + V′ from kinematics alone must equal the Newton–Euler motor
    // torque: two independent derivations of the same dynamics.
    use exolink::dynamics::predictive::reduced_at;
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    for speed in [0.25, 1.0] {
        let c = inverse_dynamics(
            &p,
            &mass,
            &DynamicsSettings {
                crank: CrankMotion::Constant { speed_fraction: speed },
                ..DynamicsSettings::default()
            },
        )
        .unwrap();
        let mut m = exolink::linkage::kinematics::Motion::default();
        for s in &c.samples {
            let r = reduced_at(&p, &mass, s.crank_rad, &mut m).unwrap();
            let tau = 0.5 * r.dm * s.crank_speed * s.crank_speed + r.dv;
            assert!(
                approx::abs_diff_eq!(tau, s.torque_nm, epsilon = 1e-9 * (1.0 + tau.abs())),
                "{tau} vs {}",
                s.torque_nm
            );
        }
    }
}

#[test]
fn predictive_dynamics_reproduces_inverse_dynamics_and_finds_savings() {
    use exolink::dynamics::predictive::{BSpline, PdSettings, predictive_dynamics};
    // The B-spline basis: partition of unity, derivatives against differences.
    let b = BSpline::clamped_uniform(21, 4, 0.0, 2.0);
    let q: Vec<f64> = (0..21).map(|i| (i as f64 * 0.7).sin()).collect();
    for k in 0..50 {
        let t = 2.0 * k as f64 / 49.0;
        let sum: f64 = b.basis(t).iter().map(|x| x[0]).sum();
        approx::assert_abs_diff_eq!(sum, 1.0, epsilon = 1e-12);
        if (0.01..1.99).contains(&t) {
            let h = 1e-5;
            let [f, d1, d2] = b.eval(&q, t);
            let (fp, fm) = (b.eval(&q, t + h)[0], b.eval(&q, t - h)[0]);
            approx::assert_abs_diff_eq!(d1, (fp - fm) / (2.0 * h), epsilon = 1e-6 * (1.0 + d1.abs()));
            let (dp, dm) = (b.eval(&q, t + h)[1], b.eval(&q, t - h)[1]);
            approx::assert_abs_diff_eq!(d2, (dp - dm) / (2.0 * h), epsilon = 1e-4 * (1.0 + d2.abs()));
            // The value and its derivatives are the basis functions' sums, weighted.
            let basis = b.basis(t);
            for (m, got) in [f, d1, d2].into_iter().enumerate() {
                let want: f64 = basis.iter().zip(&q).map(|(x, qi)| x[m] * qi).sum();
                assert!(
                    approx::abs_diff_eq!(got, want, epsilon = 1e-12 * (1.0 + want.abs())),
                    "derivative {m} at {t}"
                );
            }
        }
    }
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    let id = inverse_dynamics(&p, &mass, &DynamicsSettings::default())
        .unwrap()
        .sizing()
        .energy_j;
    // No springs, the thesis's equality constraints: the same energy as ID (< 0.1 %).
    let pd = predictive_dynamics(&p, &mass, &PdSettings::default()).unwrap();
    assert!(
        approx::abs_diff_eq!(pd.energy_j, id, epsilon = 1e-3 * id),
        "PD {} vs ID {id}",
        pd.energy_j
    );
    assert!(pd.max_timing_error < 1e-9);
    // A hip spring: PD's SQP with multistart lands where the exhaustive ID search does
    // (PD windows cannot wrap past the cycle's end, so allow a little).
    let hip = predictive_dynamics(
        &p,
        &mass,
        &PdSettings {
            springs: vec!["hip".into()],
            ..PdSettings::default()
        },
    )
    .unwrap();
    let study = SpringStudy::of_linkage(&p, &mass, &DynamicsSettings::default()).unwrap();
    let global = study
        .optimise(
            "hip",
            &["hip"],
            SpringKind::Clutched {
                smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
            },
            100.0,
        )
        .unwrap();
    assert!(
        hip.energy_j <= 1.02 * global.energy_j,
        "PD {} vs global {}",
        hip.energy_j,
        global.energy_j
    );
    assert!(100.0 * (id - hip.energy_j) / id >= 17.59);
    // Both springs, as the thesis's Chapter 7 PD: at least its 30.85 %.
    let both = predictive_dynamics(
        &p,
        &mass,
        &PdSettings {
            springs: vec!["hip".into(), "knee".into()],
            ..PdSettings::default()
        },
    )
    .unwrap();
    assert!(100.0 * (id - both.energy_j) / id >= 30.85, "{}", both.energy_j);
    // Beyond the thesis: a variable-speed crank within 3 % timing error saves energy.
    let var = predictive_dynamics(
        &p,
        &mass,
        &PdSettings {
            timing_tolerance: Some(0.03),
            starts: 1,
            ..PdSettings::default()
        },
    )
    .unwrap();
    assert!(var.max_timing_error <= 0.03 + 1e-6, "{}", var.max_timing_error);
    assert!(var.energy_j < 0.99 * id, "{} vs {id}", var.energy_j);
    // Its motion is a real cycle: inverse dynamics with that prescribed crank motion
    // gives the same energy.
    let n = var.trajectory.len() - 1;
    let spline = BSpline::clamped_uniform(21, 4, 0.0, var.trajectory[n][0]);
    let samples: Vec<(f64, f64, f64)> = (0..n)
        .map(|k| {
            let t = var.trajectory[n][0] * k as f64 / n as f64;
            let [a, b, c] = spline.eval(&var.control_points, t);
            (a, b, c)
        })
        .collect();
    let check = inverse_dynamics(
        &p,
        &mass,
        &DynamicsSettings {
            crank: CrankMotion::Prescribed {
                period_s: var.trajectory[n][0],
                samples,
            },
            ..DynamicsSettings::default()
        },
    )
    .unwrap();
    let e = check.sizing().energy_j;
    assert!(
        approx::abs_diff_eq!(e, var.energy_j, epsilon = 2e-3 * e),
        "ID {e} vs PD {}",
        var.energy_j
    );
}

#[test]
fn linear_strap_on_springs_have_the_right_geometry_and_balance_energy() {
    // Table 5.1 knee spring: attachment points 242 mm up the thigh and 150.91 mm down
    // the shank, at α3 and α4 off the segment axes; the distance between them, built
    // point by point, is the spring length of eq. 5.4 (with its square root).
    let g = SpringGeometry::THESIS_KNEE;
    let (a3, a4) = (0.51f64, 0.58f64);
    for knee in [0.0, 0.3, 0.8, 1.2] {
        // Thigh axis up from the knee (angle π/2), shank axis down rotated by the knee.
        let thigh_dir = std::f64::consts::FRAC_PI_2;
        let shank_dir = -std::f64::consts::FRAC_PI_2 - knee;
        let p1 = 0.242 * Vec2::from_angle(thigh_dir - a3);
        let p2 = 0.15091 * Vec2::from_angle(shank_dir + a4);
        assert!(
            approx::abs_diff_eq!((p2 - p1).norm(), g.length(knee), epsilon = 1e-12),
            "knee {knee}"
        );
        // Torque is −k·Δl·dd/dθ: by virtual work, the derivative of the stored energy.
        let (t, h) = (g.unit_torque(knee, 0.0), 1e-6);
        let e = |x: f64| 0.5 * (g.length(x) - g.length(0.0)).max(0.0).powi(2);
        assert!((t + (e(knee + h) - e(knee - h)) / (2.0 * h)).abs() < 1e-6);
    }
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    let springs = vec![
        Spring {
            output: "hip".into(),
            geometry: SpringGeometry::THESIS_HIP,
            k_nm_per_rad: 4150.0,
            engagement: Engagement::Clutched {
                windows: vec![(0.2, 0.7)],
                smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
            },
        },
        Spring {
            output: "knee".into(),
            geometry: SpringGeometry::THESIS_KNEE,
            k_nm_per_rad: 7350.0,
            engagement: Engagement::Clutched {
                windows: vec![(0.5, 0.95), (0.05, 0.3)],
                smooth_per_s: None,
            },
        },
    ];
    let c = inverse_dynamics(
        &p,
        &mass,
        &DynamicsSettings {
            samples: 2880,
            springs: springs.clone(),
            ..DynamicsSettings::default()
        },
    )
    .unwrap();
    assert!(energy_balance(&c) < 1e-9);
    let study = SpringStudy::of_linkage(&p, &mass, &DynamicsSettings::default()).unwrap();
    let full = inverse_dynamics(
        &p,
        &mass,
        &DynamicsSettings {
            springs: springs.clone(),
            ..DynamicsSettings::default()
        },
    )
    .unwrap();
    // The fast decomposition holds for linear springs as well.
    approx::assert_abs_diff_eq!(study.energy(&springs), full.sizing().energy_j, epsilon = 1e-9);
    // Optimised linear springs save energy too, and two windows do at least as well as one.
    let geom = |o: &str| {
        if o == "hip" {
            SpringGeometry::THESIS_HIP
        } else {
            SpringGeometry::THESIS_KNEE
        }
    };
    let kind = SpringKind::Clutched {
        smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
    };
    let one = study.optimise_with("knee", &["knee"], kind, &geom, 20_000.0).unwrap();
    let two = study
        .optimise_with("knee", &["knee", "knee"], kind, &geom, 20_000.0)
        .unwrap();
    assert!(one.saving_percent > 1.0, "{}", one.saving_percent);
    assert!(two.energy_j <= one.energy_j + 1e-9);
}

#[test]
fn estimated_masses_have_the_inertia_of_uniform_bars() {
    // A two-joint link of length L and mass m is a uniform bar: I = m·L²/12.
    let (_, lk) = parse_design("B12").unwrap();
    let v = find_assembling_values(&lk, 5, 5000, 360, 2.0).unwrap();
    let p = lk.prepare(&v).unwrap();
    let mass = MassModel::estimate(&lk, &p, 0.25, None).unwrap();
    let pose = p.pose_at_phase(0.0).unwrap();
    let mut bars = 0;
    for e in mass.elements.iter().filter(|e| e.name.starts_with("link")) {
        let l = &lk.links[e.link];
        if l.joints.len() == 2 {
            let len = 1e-3 * (pose[l.joints[1]] - pose[l.joints[0]]).norm();
            approx::assert_abs_diff_eq!(e.mass_kg, 0.25 * len, epsilon = 1e-12);
            assert!(
                approx::abs_diff_eq!(e.inertia_kgm2, e.mass_kg * len * len / 12.0, epsilon = 1e-12),
                "{}",
                l.name
            );
            bars += 1;
        }
    }
    assert!(bars >= 3);
}

#[test]
fn spring_windows_are_global_on_grids_that_do_not_divide_the_samples() {
    // 100 samples against the 90-step window grid.
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    let study = SpringStudy::of_linkage(
        &p,
        &mass,
        &DynamicsSettings {
            samples: 100,
            ..DynamicsSettings::default()
        },
    )
    .unwrap();
    let kind = SpringKind::Clutched { smooth_per_s: None };
    let best = study.optimise("knee", &["knee"], kind, 100.0).unwrap();
    for on in 0..100 {
        for len in (1..100).step_by(7) {
            for k in [5.0, 20.0, 40.0, 80.0] {
                let s = Spring {
                    output: "knee".into(),
                    geometry: SpringGeometry::Torsional,
                    k_nm_per_rad: k,
                    engagement: Engagement::Clutched {
                        windows: vec![(on as f64 / 100.0, ((on + len) % 100) as f64 / 100.0)],
                        smooth_per_s: None,
                    },
                };
                assert!(
                    study.energy(&[s]) >= best.energy_j - 1e-9,
                    "window {on}+{len} k {k} beats the optimum"
                );
            }
        }
    }
    assert!(matches!(
        study.optimise("knee", &["knee"], kind, f64::NAN),
        Err(DynamicsError::Settings(_))
    ));
}

/// Motor energy with clutched torsional springs `(output, on, off, k)`, from the
/// study's energy of whole springs (checked against full inverse dynamics above).
fn clutched_energy(study: &SpringStudy, springs: &[(&str, f64, f64, f64)]) -> f64 {
    let springs: Vec<Spring> = springs
        .iter()
        .map(|&(o, on, off, k)| Spring {
            output: o.into(),
            geometry: SpringGeometry::Torsional,
            k_nm_per_rad: k,
            engagement: Engagement::Clutched {
                windows: vec![(on, off)],
                smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
            },
        })
        .collect();
    study.energy(&springs)
}

/// Golden-section minimum of a convex function on [0, hi].
fn golden_min(f: impl Fn(f64) -> f64, hi: f64) -> (f64, f64) {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (0.0, hi);
    for _ in 0..40 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if f(c) < f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let k = 0.5 * (a + b);
    (k, f(k))
}

/// The best spring on `output` with the other springs `others` fixed, by brute force:
/// every window on a grid of `steps` per cycle, then every window within 1.5 coarse
/// steps of the best on a grid four times finer; the stiffness by golden section.
/// Independent of the library's search (weighted medians and a pattern search).
fn brute_spring<'a>(
    study: &SpringStudy,
    output: &'a str,
    others: &[(&'a str, f64, f64, f64)],
    steps: usize,
) -> ((&'a str, f64, f64, f64), f64) {
    let energy_of = |on: f64, off: f64| {
        golden_min(
            |k| {
                let mut all = others.to_vec();
                all.push((output, on, off, k));
                clutched_energy(study, &all)
            },
            100.0,
        )
    };
    // Every window of the coarse grid, in parallel; then the fine neighbourhood.
    let best_of = |windows: Vec<(f64, f64)>| {
        use rayon::prelude::*;
        windows
            .into_par_iter()
            .map(|(on, len)| {
                let off = (on + len).rem_euclid(1.0);
                let (k, e) = energy_of(on, off);
                ((output, on, off, k), e)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("windows to try")
    };
    let coarse: Vec<(f64, f64)> = (0..steps)
        .flat_map(|a| (1..steps).map(move |l| (a as f64 / steps as f64, l as f64 / steps as f64)))
        .collect();
    let best = best_of(coarse);
    let (on0, off0) = (best.0.1, best.0.2);
    let len0 = (off0 - on0).rem_euclid(1.0);
    let fine = (4 * steps) as f64;
    let near: Vec<(f64, f64)> = (-6i32..=6)
        .flat_map(|da| (-6i32..=6).map(move |dl| (da, dl)))
        .map(|(da, dl)| {
            (
                (on0 + f64::from(da) / fine).rem_euclid(1.0),
                len0 + f64::from(dl) / fine,
            )
        })
        .filter(|&(_, len)| len > 0.0 && len < 1.0)
        .collect();
    let refined = best_of(near);
    if refined.1 < best.1 { refined } else { best }
}

#[test]
fn the_spring_savings_agree_with_an_independent_brute_force_search_from_above_and_below() {
    // The lower bounds (the thesis's savings) say the optimiser finds enough; this says
    // it does not claim more than exists: a brute-force search of its own reaches the
    // same optimum, so no saving comes from a flaw in the search or its shortcuts.
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    let study = SpringStudy::of_linkage(&p, &mass, &DynamicsSettings::default()).unwrap();
    let kind = SpringKind::Clutched {
        smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
    };
    let cases = thesis_cases(&study, kind, 100.0).unwrap();
    let e0 = clutched_energy(&study, &[]);
    let saving = |e: f64| 100.0 * (e0 - e) / e0;
    let lib = |c: &str| cases.iter().find(|x| x.case == c).unwrap().saving_percent;
    let (_, e_hip) = brute_spring(&study, "hip", &[], 25);
    let (knee, e_knee) = brute_spring(&study, "knee", &[], 25);
    for (case, e) in [("hip", e_hip), ("knee", e_knee)] {
        let (ours, brute) = (lib(case), saving(e));
        assert!(
            // The brute force's finest step is 1 % of the cycle, the optimiser's one
            // sample (0.14 %): it may gain a little, never much.
            ours <= brute + 0.1 && ours >= brute - 0.1,
            "{case}: optimiser {ours:.3} % vs brute force {brute:.3} %"
        );
    }
    // Both: alternate the brute force between the joints from the single optima.
    let (mut k, mut e_both) = (knee, f64::INFINITY);
    for _ in 0..2 {
        let (h, _) = brute_spring(&study, "hip", &[k], 25);
        (k, e_both) = brute_spring(&study, "knee", &[h], 25);
    }
    let (ours, brute) = (lib("both"), saving(e_both));
    assert!(
        ours <= brute + 0.15 && ours >= brute - 0.15,
        "both: optimiser {ours:.3} % vs brute force {brute:.3} %"
    );
    eprintln!(
        "brute force: hip {:.3} %, knee {:.3} %, both {brute:.3} %; optimiser {:.3} / {:.3} / {ours:.3} %",
        saving(e_hip),
        saving(e_knee),
        lib("hip"),
        lib("knee")
    );
}

#[test]
fn one_dynamics_plan_serves_every_design_of_its_topology_and_refuses_another() {
    // The plan is made once for D112's topology; two designs of that topology with
    // different dimensions and mass models solve exactly as a fresh plan each does.
    let d = Design::thesis();
    let plan = DynamicsPlan::new(&d.linkage).unwrap();
    let settings = DynamicsSettings::default();
    let thesis = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    assert_eq!(
        plan.cycle(&thesis, &mass, &settings).unwrap(),
        inverse_dynamics(&thesis, &mass, &settings).unwrap()
    );
    let mut longer = d.clone();
    longer.values[1] *= 1.01;
    let p = longer.prepare();
    let mass = MassModel::of_material(
        &longer.linkage,
        &p,
        &LinkMaterial::default(),
        &Hardware::default(),
        Some(&Subject::default()),
    )
    .unwrap();
    assert_eq!(
        plan.cycle(&p, &mass, &settings).unwrap(),
        inverse_dynamics(&p, &mass, &settings).unwrap()
    );
    // Another topology: refused, not solved with the wrong pairs.
    let (_, lk) = parse_design("KGC122").unwrap();
    let v = find_assembling_values(&lk, 5, 5000, 360, 2.0).unwrap();
    let other = lk.prepare(&v).unwrap();
    let mass = MassModel::estimate(&lk, &other, 0.25, Some(&Subject::default())).unwrap();
    let e = plan.cycle(&other, &mass, &settings).unwrap_err();
    assert!(e.to_string().contains("another linkage topology"), "{e}");
    assert!(DynamicsPlan::new(&lk).unwrap().cycle(&other, &mass, &settings).is_ok());
}

#[test]
fn predictive_dynamics_stops_when_cancelled() {
    use exolink::dynamics::predictive::{PdSettings, predictive_dynamics, predictive_dynamics_until};
    use std::sync::atomic::{AtomicBool, Ordering};
    let d = Design::thesis();
    let p = d.prepare();
    let mass = MassModel::thesis_d112(&d.linkage).unwrap();
    let settings = PdSettings {
        springs: vec!["hip".into(), "knee".into()],
        ..PdSettings::default()
    };
    let cancel = AtomicBool::new(true);
    let e = predictive_dynamics_until(&p, &mass, &settings, &cancel).unwrap_err();
    assert_eq!(e, DynamicsError::Cancelled);
    // Cancelled while it runs, from another thread as the app's Cancel is: the whole
    // multistart (three SQP problems, each several starts) takes far longer than the
    // 20 ms after which the flag is set, and the run ends `Cancelled`, not with a result.
    let never = AtomicBool::new(false);
    let whole = predictive_dynamics_until(&p, &mass, &settings, &never).unwrap();
    assert!(whole.energy_j.is_finite());
    let cancel = AtomicBool::new(false);
    let result = std::thread::scope(|s| {
        let run = s.spawn(|| predictive_dynamics_until(&p, &mass, &settings, &cancel));
        std::thread::sleep(std::time::Duration::from_millis(20));
        cancel.store(true, Ordering::Relaxed);
        run.join().unwrap()
    });
    assert_eq!(result.unwrap_err(), DynamicsError::Cancelled);
    // Not cancelled, the same settings finish (and equal the plain call).
    assert_eq!(whole, predictive_dynamics(&p, &mass, &settings).unwrap());
}

/// Inverse dynamics of a leg solved by a triad (an atlas six-link leg): the motor's
/// power is the rate of change of kinetic and potential energy at every sample, with
/// the user's leg attached, so the triad's link rates are right to round-off.
#[test]
fn energy_balances_on_a_triad_leg() {
    energy_balances_on_the_leg_needing(6, "1 triad");
}

/// The same energy balance on the six-link leg solved by a class IV order-2 group.
#[test]
fn energy_balances_on_a_four_loop_leg() {
    energy_balances_on_the_leg_needing(6, "1 four-loop");
}

/// The same energy balance on the first eight-link leg solved by a six-link Assur
/// group (the general solver's).
#[test]
fn energy_balances_on_a_leg_with_a_six_link_group() {
    energy_balances_on_the_leg_needing(8, "1 6-link group");
}

fn energy_balances_on_the_leg_needing(links: usize, needs: &str) {
    use exolink::structure::atlas::{assignments, chains, compile::compile};
    let chains = chains(links, false).unwrap();
    let a = assignments(links)
        .unwrap()
        .into_iter()
        .find(|a| a.needs() == needs)
        .unwrap();
    let lk = compile(&chains[a.chain], &a).unwrap();
    let v = find_assembling_values(&lk, 3, 20_000, 360, 1.0).unwrap();
    let p = lk.prepare(&v).unwrap();
    let mass = MassModel::estimate(&lk, &p, 0.25, Some(&Subject::default())).unwrap();
    assert!(
        mass.elements.iter().any(|e| e.name == "thigh"),
        "the user's thigh rides on the leg"
    );
    let settings = DynamicsSettings {
        crank: CrankMotion::Constant { speed_fraction: 0.5 },
        samples: 2880,
        springs: vec![],
        friction: Friction::default(),
    };
    // The mode followed through one turn comes back to itself: the motion is periodic.
    let mut pos = p.pose_at_phase(0.0).unwrap();
    let start = pos.clone();
    for k in 1..=720 {
        p.positions_at(p.crank_angle(k as f64 / 720.0), &mut pos).unwrap();
    }
    let jump = pos
        .iter()
        .zip(&start)
        .map(|(a, b)| (*a - *b).norm())
        .fold(0.0, f64::max);
    assert!(
        jump < 1e-6,
        "after one turn the group is {jump} mm from where it started"
    );
    let c = inverse_dynamics(&p, &mass, &settings).unwrap();
    let err = energy_balance(&c);
    assert!(err < 1e-7, "balance off by {err}");
    assert!(c.sizing().net_work_j.abs() < 1e-7 * c.sizing().energy_j.max(1.0));
}

/// Area, centroid and polar second moment about the centroid of the region within `r`
/// of the convex polygon `ccw` (counter-clockwise; two points for a segment) less discs
/// of diameter `bore` at `holes`, by the midpoint rule on a grid of step `h` (mm).
fn brute_force_section(ccw: &[Vec2], holes: &[Vec2], r: f64, bore: f64, h: f64) -> (f64, Vec2, f64) {
    let seg_dist = |p: Vec2, a: Vec2, b: Vec2| {
        let e = b - a;
        let t = ((p - a).dot(e) / e.norm2()).clamp(0.0, 1.0);
        (p - (a + t * e)).norm()
    };
    let n = ccw.len();
    let inside_polygon = |p: Vec2| n >= 3 && (0..n).all(|i| (ccw[(i + 1) % n] - ccw[i]).cross(p - ccw[i]) >= 0.0);
    let in_region = |p: Vec2| {
        let near = inside_polygon(p) || (0..n).any(|i| seg_dist(p, ccw[i], ccw[(i + 1) % n]) <= r);
        near && holes.iter().all(|&c| (p - c).norm() > 0.5 * bore)
    };
    let lo = ccw.iter().fold(Vec2::new(f64::MAX, f64::MAX), |a, p| {
        Vec2::new(a.x.min(p.x), a.y.min(p.y))
    });
    let hi = ccw.iter().fold(Vec2::new(f64::MIN, f64::MIN), |a, p| {
        Vec2::new(a.x.max(p.x), a.y.max(p.y))
    });
    let (nx, ny) = (
        ((hi.x - lo.x + 2.0 * r) / h).ceil() as usize,
        ((hi.y - lo.y + 2.0 * r) / h).ceil() as usize,
    );
    let (mut a, mut s, mut j) = (0.0, Vec2::ZERO, 0.0);
    for ix in 0..nx {
        for iy in 0..ny {
            let p = Vec2::new(lo.x - r + (ix as f64 + 0.5) * h, lo.y - r + (iy as f64 + 0.5) * h);
            if in_region(p) {
                a += h * h;
                s += (h * h) * p;
                j += h * h * p.norm2();
            }
        }
    }
    let c = (1.0 / a) * s;
    (a, c, j - a * c.norm2())
}

#[test]
fn link_outlines_have_the_area_moments_of_a_brute_force_integral() {
    use exolink::dynamics::section::Section;
    // (what, joints in mm, counter-clockwise hull of them): a binary bar, a ternary
    // link with its joints in line (the middle one off-centre), a thin plate, a wide
    // plate and a four-joint plate; 20 mm wide, 8 mm bores.
    let v = Vec2::new;
    let shapes: Vec<(&str, Vec<Vec2>, Vec<Vec2>)> = vec![
        (
            "binary",
            vec![v(0.0, 0.0), v(80.0, 30.0)],
            vec![v(0.0, 0.0), v(80.0, 30.0)],
        ),
        (
            "collinear ternary",
            vec![v(0.0, 0.0), v(20.0, 10.0), v(100.0, 50.0)],
            vec![v(0.0, 0.0), v(100.0, 50.0)],
        ),
        (
            "thin plate",
            vec![v(0.0, 0.0), v(100.0, 0.0), v(30.0, 3.0)],
            vec![v(0.0, 0.0), v(100.0, 0.0), v(30.0, 3.0)],
        ),
        (
            "wide plate",
            vec![v(0.0, 0.0), v(60.0, 10.0), v(20.0, 70.0)],
            vec![v(0.0, 0.0), v(60.0, 10.0), v(20.0, 70.0)],
        ),
        (
            "four-joint plate",
            vec![v(0.0, 0.0), v(50.0, -10.0), v(70.0, 40.0), v(10.0, 30.0)],
            vec![v(0.0, 0.0), v(50.0, -10.0), v(70.0, 40.0), v(10.0, 30.0)],
        ),
    ];
    let (r, bore, h) = (10.0, 8.0, 0.05);
    for (what, joints, ccw) in shapes {
        let s = Section::of_link(&joints, r, bore);
        let (area, c, polar) = brute_force_section(&ccw, &joints, r, bore, h);
        let (sc, sj) = (s.centroid().unwrap(), s.polar_at_centroid().unwrap());
        assert!((s.area / area - 1.0).abs() < 1e-3, "{what}: area {} vs {area}", s.area);
        assert!((sc - c).norm() < 0.02, "{what}: centroid {sc:?} vs {c:?}");
        assert!((sj / polar - 1.0).abs() < 2e-3, "{what}: polar {sj} vs {polar}");
        // The joints' mean is not the centroid of a grown outline unless symmetric.
        let mean = (1.0 / joints.len() as f64) * joints.iter().fold(Vec2::ZERO, |a, &b| a + b);
        if what == "collinear ternary" {
            assert!(
                (mean - c).norm() > 10.0,
                "{what}: the bar's centre, not the joints' mean"
            );
        }
    }
}

/// Hip and knee are the linkage's leg roles, not its output names: the thesis design
/// with its outputs renamed (and its roles naming them) gets the same four spring
/// cases, with each spring on the output its role names, and the same pendulum study.
#[test]
fn springs_follow_the_leg_roles_whatever_the_outputs_are_called() {
    let d = Design::thesis();
    let mut file: serde_json::Value = serde_json::from_str(&d.to_json()).unwrap();
    for (i, name) in ["thigh_swing", "shank_swing"].into_iter().enumerate() {
        file["outputs"][i]["name"] = name.into();
    }
    file["leg"]["hip_output"] = "thigh_swing".into();
    file["leg"]["knee_output"] = "shank_swing".into();
    let renamed = Design::from_json(&file.to_string()).unwrap();
    assert!(
        renamed
            .linkage
            .outputs
            .iter()
            .all(|o| o.name != "hip" && o.name != "knee")
    );
    let kind = SpringKind::Clutched {
        smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
    };
    let cases_of = |d: &Design| {
        let p = d.prepare();
        let mass = MassModel::thesis_d112(&d.linkage).unwrap();
        let study = SpringStudy::of_linkage(&p, &mass, &DynamicsSettings::default()).unwrap();
        thesis_cases(&study, kind, 100.0).unwrap()
    };
    let (before, after) = (cases_of(&d), cases_of(&renamed));
    for (b, a) in before.iter().zip(&after) {
        assert_eq!(b.case, a.case);
        approx::assert_abs_diff_eq!(b.energy_j, a.energy_j, epsilon = 1e-9);
        let outs: Vec<&str> = a.springs.iter().map(|s| s.spring.output.as_str()).collect();
        let want: &[&str] = match a.case.as_str() {
            "none" => &[],
            "hip" => &["thigh_swing"],
            "knee" => &["shank_swing"],
            _ => &["thigh_swing", "shank_swing"],
        };
        assert_eq!(outs, want, "{}", a.case);
    }
    let pend = |d: &Design| {
        let st = pendulum_study(&d.prepare(), &Pendulum::default(), 0.5, 360).unwrap();
        st.optimise("hip", &[st.outputs[0].as_str()], SpringKind::Unclutched, 100.0)
            .unwrap()
            .energy_j
    };
    approx::assert_abs_diff_eq!(pend(&d), pend(&renamed), epsilon = 1e-9);
}

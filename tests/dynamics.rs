//! Dynamics against physics: energy balance, a pendulum-equivalent linkage, the spring
//! decomposition against full inverse dynamics, and the thesis's spring savings.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use exolink::dynamics::*;
use exolink::type_synthesis::{find_assembling_values, parse_design};
use exolink::{Design, Vec2};

/// d/dt by central differences over a periodic series sampled every `dt`.
fn ddt(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| (x[(k + 1) % n] - x[(k + n - 1) % n]) / (2.0 * dt))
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
            k_nm_per_rad: 8.0,
            engagement: Engagement::Unclutched { rest_rad: 0.2 },
        },
        Spring {
            output: "knee".into(),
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
        ] {
            let settings = DynamicsSettings {
                crank: CrankMotion::Constant { speed_fraction: speed },
                samples: 2880,
                springs: springs.clone(),
                friction,
            };
            let c = inverse_dynamics(&p, &mass, &settings).unwrap();
            let err = energy_balance(&c);
            // Central differences at 2880 samples: O(dt²) ≈ 1e-5 of the power scale;
            // the spring's smooth release is the sharpest feature.
            assert!(
                err < 2e-3,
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
        assert!(energy_balance(&c) < 2e-3);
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
            (s.torque_nm - expected).abs() < 1e-9 * (1.0 + expected.abs()),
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
            (tau - dv).abs() < 1e-3 * (1.0 + dv.abs()),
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
            k_nm_per_rad: 11.0,
            engagement: Engagement::Clutched {
                windows: vec![(0.8, 0.3)],
                smooth_per_s: None,
            },
        },
        Spring {
            output: "knee".into(),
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
        assert!((a - s.torque_nm).abs() < 1e-9 * (1.0 + a.abs()));
    }
    assert!((study.energy(&springs) - full.sizing().energy_j).abs() < 1e-9);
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
        assert!((full.sizing().energy_j - c.energy_j).abs() < 1e-9, "{}", c.case);
    }
    // Both springs: every start ends at the same energy.
    let both = cases.iter().find(|x| x.case == "both").unwrap();
    assert!(both.starts_energy_j.len() >= 2);
    for e in &both.starts_energy_j {
        assert!(
            (e - both.energy_j).abs() < 1e-3 * both.energy_j,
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

//! `exolink dynamics`: inverse dynamics and sizing.

use super::*;

/// Options shared by the dynamics commands.
#[derive(clap::Args, Debug)]
pub(crate) struct DynamicsArgs {
    /// Project or design file (default: the thesis design D112 with thesis Table 7.2
    /// masses); a project brings its subject and speed.
    pub(crate) design: Option<PathBuf>,
    /// Crank speed as a fraction of normal walking (normal cycle 1.074 s); default: the
    /// study's (0.25 for a design file).
    #[arg(long, value_parser = speed)]
    pub(crate) speed: Option<f64>,
    /// Samples per cycle.
    #[arg(long, default_value_t = 720, value_parser = count(8, 1_000_000))]
    pub(crate) samples: usize,
    /// Viscous friction at every joint (N·m·s/rad).
    #[arg(long, default_value_t = 0.0, value_parser = real(0.0, 1000.0, "N·m·s/rad"))]
    viscous: f64,
    /// Coulomb friction torque at every joint (N·m).
    #[arg(long, default_value_t = 0.0, value_parser = real(0.0, 1000.0, "N·m"))]
    coulomb: f64,
    /// Body mass (kg): links estimated from the design plus the user's thigh and shank
    /// (de Leva) instead of the study's subject (default for a design file: the
    /// thesis's masses, Table 7.2 for type D).
    #[arg(long, value_parser = real(20.0, 250.0, "kg"))]
    body_mass: Option<f64>,
    /// Battery capacity (W·h) for a runtime estimate.
    #[arg(long, value_parser = positive(100_000.0, "W·h"))]
    battery_wh: Option<f64>,
    /// Drivetrain efficiency (0–1] for the runtime estimate.
    #[arg(long, default_value_t = 0.7, value_parser = positive(1.0, ""))]
    efficiency: f64,
    /// Gaits the device serves (repeatable; a long table or an `exolink-gait-set` file
    /// too): energy and peak torque per gait at its own speed (the gait's cycle time
    /// scales --speed) and body mass, each gait at its own phase offset and adjustable
    /// settings, with the worst and mean.
    #[arg(long)]
    pub(crate) gait: Vec<PathBuf>,
    #[command(flatten)]
    pub(crate) set: SetArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub(crate) json: bool,
}

/// What a dynamics command works on: the study with the command's overrides, its mass
/// model ([`exolink::study::mass_model`], the same choice as the app's), the dynamics
/// settings and the study's springs.
pub(crate) struct Setup {
    pub(crate) design: Design,
    pub(crate) mass: exolink::dynamics::MassModel,
    pub(crate) settings: exolink::dynamics::DynamicsSettings,
    /// Crank speed (fraction of normal walking).
    pub(crate) speed: f64,
    /// The study's enabled springs (none for a design file).
    pub(crate) springs: Vec<exolink::dynamics::Spring>,
}

/// The [`Setup`] of a dynamics command.
pub(crate) fn dynamics_setup(a: &DynamicsArgs) -> Result<Setup> {
    use exolink::dynamics::{CrankMotion, DynamicsSettings, Friction};
    anyhow::ensure!(
        a.gait.is_empty() && a.set.adjustable.is_empty(),
        "--gait and --adjustable are for `exolink dynamics` over a gait set; springs and predictive dynamics work on one study's design"
    );
    let doc = study_for_dynamics(a)?;
    let mass = doc.mass_model().map_err(anyhow::Error::msg)?;
    let springs = doc.springs();
    let settings = DynamicsSettings {
        crank: CrankMotion::Constant {
            speed_fraction: doc.settings.speed_fraction,
        },
        samples: a.samples,
        springs: Vec::new(),
        friction: Friction {
            viscous_nms: a.viscous,
            coulomb_nm: a.coulomb,
        },
    };
    Ok(Setup {
        speed: doc.settings.speed_fraction,
        design: doc.design,
        mass,
        settings,
        springs,
    })
}

/// `exolink dynamics`.
pub(crate) fn dynamics(a: &DynamicsArgs) -> Result<()> {
    use exolink::dynamics::inverse_dynamics;
    if let Some(set) = gait_set(&a.gait)? {
        anyhow::ensure!(
            a.viscous == 0.0 && a.coulomb == 0.0 && a.battery_wh.is_none(),
            "--gait: a gait set's dynamics are frictionless and without a battery estimate; leave out --viscous, --coulomb and --battery-wh"
        );
        return analyze::print_set(&study_for_dynamics(a)?, &set, &a.set, a.json);
    }
    let Setup {
        design,
        mass,
        settings,
        speed,
        springs,
    } = dynamics_setup(a)?;
    let prepared = design.prepare();
    let cycle = inverse_dynamics(&prepared, &mass, &settings)?;
    let z = cycle.sizing();
    // The study's springs, as the app's energy tab shows them (friction aside: the
    // spring study is the frictionless motor torque).
    let cases = if springs.is_empty() {
        None
    } else {
        let study = exolink::dynamics::SpringStudy::of_linkage(&prepared, &mass, &settings)?;
        Some((study.energy_cases(&springs), study.torque(&springs)))
    };
    let hours = a.battery_wh.and_then(|c| cycle.battery_hours(c, a.efficiency));
    if a.json {
        let samples: Vec<Value> = cycle
            .samples
            .iter()
            .map(|s| json!({"phase": s.phase, "time_s": s.time_s, "torque_nm": s.torque_nm, "power_w": s.power_w}))
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "design": design.name,
                "speed_fraction": speed,
                "mass_kg": mass.total_kg(),
                "energy_j": z.energy_j,
                "net_work_j": z.net_work_j,
                "peak_torque_nm": z.peak_torque_nm,
                "rms_torque_nm": z.rms_torque_nm,
                "peak_power_w": z.peak_power_w,
                "crank_rpm": z.crank_rpm,
                "period_s": z.period_s,
                "battery_hours": hours,
                "springs": cases.as_ref().map(|(c, t)| json!({
                    "springs": springs,
                    "energy_cases_j": c.iter().map(|(n, e)| (n.clone(), json!(e))).collect::<serde_json::Map<_, _>>(),
                    "peak_torque_nm": t.iter().fold(0.0_f64, |m, v| m.max(v.abs())),
                })),
                "samples": samples,
            }))?
        );
        return Ok(());
    }
    println!(
        "Design {} — {:.3} kg moving ({} mass elements)",
        design.name,
        mass.total_kg(),
        mass.elements.len()
    );
    println!(
        "Speed {:.3} × normal: cycle {:.3} s, crank {:.2} RPM",
        speed, z.period_s, z.crank_rpm
    );
    println!(
        "Motor energy per cycle   {:.4} J   (net work {:.2e} J)",
        z.energy_j, z.net_work_j
    );
    println!(
        "Peak / RMS torque        {:.3} / {:.3} N·m",
        z.peak_torque_nm, z.rms_torque_nm
    );
    println!("Peak power               {:.3} W", z.peak_power_w);
    if let Some((c, t)) = &cases {
        let line: Vec<String> = c.iter().map(|(n, e)| format!("{n} {e:.3} J")).collect();
        println!("With the study's springs {}", line.join(" · "));
        println!(
            "Peak torque, springs     {:.3} N·m",
            t.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
        );
    }
    if let Some(h) = hours {
        println!(
            "Battery {:.0} W·h at {:.0} % efficiency: {h:.1} h",
            a.battery_wh.unwrap_or(0.0),
            100.0 * a.efficiency
        );
    }
    println!("\n phase   torque N·m   power W");
    let step = (cycle.samples.len() / 20).max(1);
    for s in cycle.samples.iter().step_by(step) {
        println!("{:>5.0}%   {:>9.3}   {:>8.3}", s.phase * 100.0, s.torque_nm, s.power_w);
    }
    Ok(())
}

/// The study of a dynamics command with `--speed` and `--body-mass` applied.
pub(crate) fn study_for_dynamics(a: &DynamicsArgs) -> Result<exolink::study::Document> {
    let mut doc = load_study(a.design.as_deref())?;
    if let Some(v) = a.speed {
        doc.settings.speed_fraction = v;
    }
    if let Some(kg) = a.body_mass {
        doc.subject.thesis_masses = false;
        doc.subject.body_mass_kg = kg;
        doc.subject.check().map_err(|e| anyhow::anyhow!("--body-mass: {e}"))?;
    }
    Ok(doc)
}

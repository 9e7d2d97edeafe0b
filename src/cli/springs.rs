//! `exolink springs`: spring optimisation.

use super::*;
use exolink::linkage::leg::Role;

/// Options of `exolink springs`.
#[derive(clap::Args, Debug)]
pub(crate) struct SpringsArgs {
    #[command(flatten)]
    dynamics: DynamicsArgs,
    /// Which case: none, hip, knee, both or all.
    #[arg(long, default_value = "all", value_parser = ["none", "hip", "knee", "both", "all"])]
    case: String,
    /// Unclutched (always engaged) springs instead of clutched ones.
    #[arg(long)]
    unclutched: bool,
    /// Release clutched springs with an exact step instead of the thesis's smooth one.
    #[arg(long)]
    step: bool,
    /// Largest stiffness (N·m/rad for torsional, N/m for linear springs; default 100 N·m/rad, thesis eq. 6.13, or 20 000 N/m).
    #[arg(long, value_parser = positive(1e7, "N·m/rad or N/m"))]
    k_max: Option<f64>,
    /// Linear extension springs on the strap-on frame of thesis Table 5.1 instead of
    /// torsional springs.
    #[arg(long)]
    linear: bool,
    /// Clutched springs per joint (engagement windows per cycle): 1 or 2.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    windows: u8,
}

/// `exolink springs`.
pub(crate) fn springs(a: &SpringsArgs) -> Result<()> {
    use exolink::dynamics::{SpringGeometry, SpringKind, SpringStudy, THESIS_RELEASE_SHARPNESS};
    let Setup {
        design,
        mass,
        settings,
        speed,
        ..
    } = dynamics_setup(&a.dynamics)?;
    let study = SpringStudy::of_linkage(&design.prepare(), &mass, &settings)?;
    let kind = if a.unclutched {
        SpringKind::Unclutched
    } else {
        SpringKind::Clutched {
            smooth_per_s: (!a.step).then_some(THESIS_RELEASE_SHARPNESS),
        }
    };
    let geometry = |o: &str| match (a.linear, study.role_of(o)) {
        (true, Some(Role::Hip)) => SpringGeometry::THESIS_HIP,
        (true, _) => SpringGeometry::THESIS_KNEE,
        (false, _) => SpringGeometry::Torsional,
    };
    let k_max = a.k_max.unwrap_or(if a.linear { 20_000.0 } else { 100.0 });
    let t = std::time::Instant::now();
    let mut cases = Vec::new();
    let w = usize::from(a.windows);
    for (case, roles) in [
        ("none", &[][..]),
        ("hip", &[Role::Hip][..]),
        ("knee", &[Role::Knee][..]),
        ("both", &Role::BOTH[..]),
    ] {
        if a.case == "all" || a.case == case || case == "none" {
            // Each role's spring `--windows` times: one per engagement window.
            let outs: Vec<&str> = study
                .role_outputs(roles)?
                .into_iter()
                .flat_map(|o| vec![o; w])
                .collect();
            cases.push(study.optimise_with(case, &outs, kind, &geometry, k_max)?);
        }
    }
    let elapsed = t.elapsed().as_secs_f64();
    if a.case != "all" {
        cases.retain(|c| c.case == a.case);
    }
    let unit = if a.linear { "N/m" } else { "N·m/rad" };
    // The field names the stiffness's unit: a linear spring's is N/m.
    let k_key = if a.linear { "k_n_per_m" } else { "k_nm_per_rad" };
    if a.dynamics.json {
        let out: Vec<Value> = cases
            .iter()
            .map(|c| {
                json!({
                    "case": c.case,
                    "energy_j": c.energy_j,
                    "saving_percent": c.saving_percent,
                    "peak_torque_nm": c.peak_torque_nm,
                    "springs": c.springs.iter().map(|s| json!({
                        "output": s.spring.output,
                        k_key: s.spring.k_nm_per_rad,
                        "t_on": s.t_on,
                        "t_off": s.t_off,
                        "engagement": s.spring.engagement,
                    })).collect::<Vec<_>>(),
                    "starts_energy_j": c.starts_energy_j,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({"design": design.name, "speed_fraction": speed, "kind": kind, "cases": out, "elapsed_s": elapsed})
            )?
        );
        return Ok(());
    }
    println!(
        "Design {} at {:.3} × normal speed, {} springs (optimised in {:.2} s)",
        design.name, speed, kind, elapsed
    );
    println!(
        "{:<6} {:>10} {:>9} {:>10}  springs (k {unit}, on–off % of cycle)",
        "case", "energy J", "saving", "peak N·m"
    );
    for c in &cases {
        let springs: Vec<String> = c
            .springs
            .iter()
            .map(|s| match (s.t_on, s.t_off) {
                (Some(on), Some(off)) => format!(
                    "{} k {:.2} {:.1}–{:.1} %",
                    s.spring.output,
                    s.spring.k_nm_per_rad,
                    100.0 * on,
                    100.0 * off
                ),
                _ => format!("{} k {:.2} always on", s.spring.output, s.spring.k_nm_per_rad),
            })
            .collect();
        println!(
            "{:<6} {:>10.4} {:>8.2}% {:>10.3}  {}",
            c.case,
            c.energy_j,
            c.saving_percent,
            c.peak_torque_nm,
            springs.join("; ")
        );
    }
    Ok(())
}

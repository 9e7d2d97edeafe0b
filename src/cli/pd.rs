//! `exolink pd`: predictive dynamics.

use super::*;
use exolink::linkage::leg::Role;

/// Options of `exolink pd`.
#[derive(clap::Args, Debug)]
pub(crate) struct PdArgs {
    #[command(flatten)]
    dynamics: DynamicsArgs,
    /// Springs: none, hip, knee or both.
    #[arg(long, default_value = "none", value_parser = ["none", "hip", "knee", "both"])]
    case: String,
    /// Let the linkage run ahead or behind the reference timing by up to this fraction
    /// of the cycle (a variable-speed motor); default: the thesis's exact timing.
    #[arg(long, value_parser = real(0.0, 0.24, "of the cycle"))]
    timing_tolerance: Option<f64>,
    /// SQP starts.
    #[arg(long, default_value_t = 6, value_parser = count(1, 100))]
    starts: usize,
}

/// `exolink pd`.
pub(crate) fn pd(a: &PdArgs) -> Result<()> {
    use exolink::dynamics::inverse_dynamics;
    use exolink::dynamics::predictive::{PdSettings, predictive_dynamics};
    let Setup {
        design,
        mass,
        settings,
        speed,
        ..
    } = dynamics_setup(&a.dynamics)?;
    let p = design.prepare();
    let id = inverse_dynamics(&p, &mass, &settings)?.sizing();
    let roles: &[Role] = match a.case.as_str() {
        "hip" => &[Role::Hip],
        "knee" => &[Role::Knee],
        "both" => &Role::BOTH,
        _ => &[],
    };
    let lk = &design.linkage;
    let springs = roles
        .iter()
        .map(|&r| {
            lk.role_output(r)
                .map(String::from)
                .with_context(|| format!("--case {}: the design drives no {}", a.case, r.name()))
        })
        .collect::<Result<Vec<String>>>()?;
    let t0 = std::time::Instant::now();
    let r = predictive_dynamics(
        &p,
        &mass,
        &PdSettings {
            speed_fraction: speed,
            springs,
            timing_tolerance: a.timing_tolerance,
            starts: a.starts,
            ..PdSettings::default()
        },
    )?;
    let elapsed = t0.elapsed().as_secs_f64();
    let saving = 100.0 * (id.energy_j - r.energy_j) / id.energy_j;
    if a.dynamics.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "design": design.name,
                "case": a.case,
                "energy_j": r.energy_j,
                "inverse_dynamics_energy_j": id.energy_j,
                "saving_percent": saving,
                "springs": r.springs.iter().map(|(o, on, off, k)| json!({"output": o, "t_on": on, "t_off": off, "k_nm_per_rad": k})).collect::<Vec<_>>(),
                "max_timing_error": r.max_timing_error,
                "starts_energy_j": r.starts_energy_j,
                "control_points_rad": r.control_points,
                "elapsed_s": elapsed,
            }))?
        );
        return Ok(());
    }
    println!(
        "Predictive dynamics of {} at {:.3} × normal speed ({} starts, {:.2} s)",
        design.name,
        speed,
        r.starts_energy_j.len(),
        elapsed
    );
    println!(
        "energy {:.4} J (inverse dynamics, no springs, constant speed: {:.4} J): {saving:.2} % saved",
        r.energy_j, id.energy_j
    );
    for (o, on, off, k) in &r.springs {
        println!(
            "  {o} spring: k {k:.2} N·m/rad, on {:.1} % – off {:.1} % of the cycle",
            100.0 * on,
            100.0 * off
        );
    }
    println!("largest timing error: {:.2} % of the cycle", 100.0 * r.max_timing_error);
    let energies: Vec<String> = r.starts_energy_j.iter().map(|e| format!("{e:.4}")).collect();
    println!("energies from each start (J): {}", energies.join(", "));
    Ok(())
}

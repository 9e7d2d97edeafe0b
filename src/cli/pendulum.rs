//! `exolink pendulum`: the thesis pendulum-leg study.

use super::*;

/// `exolink pendulum`.
pub(crate) fn pendulum(as_json: bool) -> Result<()> {
    use exolink::dynamics::{Pendulum, SpringKind, THESIS_RELEASE_SHARPNESS, pendulum_study};
    let d = Design::thesis();
    let p = d.prepare();
    let pend = Pendulum::default();
    let mut rows = Vec::new();
    for speed in [0.25, 0.5, 0.75, 1.0] {
        let st = pendulum_study(&p, &pend, speed, 720)?;
        let none = st.energy(&[]);
        let u = st.optimise("hip", &["hip"], SpringKind::Unclutched, 100.0)?;
        let c = st.optimise(
            "hip",
            &["hip"],
            SpringKind::Clutched {
                smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
            },
            100.0,
        )?;
        rows.push((speed, none, u, c));
    }
    if as_json {
        let out: Vec<Value> = rows
            .iter()
            .map(|(speed, none, u, c)| {
                json!({
                    "speed_fraction": speed,
                    "energy_j": none,
                    "unclutched": {"energy_j": u.energy_j, "saving_percent": u.saving_percent, "k_nm_per_rad": u.springs[0].spring.k_nm_per_rad, "engagement": u.springs[0].spring.engagement},
                    "clutched": {"energy_j": c.energy_j, "saving_percent": c.saving_percent, "k_nm_per_rad": c.springs[0].spring.k_nm_per_rad, "t_on": c.springs[0].t_on, "t_off": c.springs[0].t_off},
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({"pendulum": pend, "rows": out}))?
        );
        return Ok(());
    }
    println!(
        "Pendulum leg (thesis Table 6.1: {} kg, {} kg·m², {} m) following the D112 hip",
        pend.mass_kg, pend.inertia_kgm2, pend.length_m
    );
    println!(
        "{:>6} {:>10} | {:>10} {:>7} {:>8} | {:>10} {:>7} {:>8} {:>13}",
        "speed", "E none J", "E UCSM J", "saving", "k", "E CSM J", "saving", "k", "on–off %"
    );
    for (speed, none, u, c) in &rows {
        println!(
            "{:>6.2} {:>10.4} | {:>10.4} {:>6.1}% {:>8.2} | {:>10.4} {:>6.1}% {:>8.2} {:>6.1}–{:.1}",
            speed,
            none,
            u.energy_j,
            u.saving_percent,
            u.springs[0].spring.k_nm_per_rad,
            c.energy_j,
            c.saving_percent,
            c.springs[0].spring.k_nm_per_rad,
            100.0 * c.springs[0].t_on.unwrap_or(0.0),
            100.0 * c.springs[0].t_off.unwrap_or(0.0)
        );
    }
    Ok(())
}

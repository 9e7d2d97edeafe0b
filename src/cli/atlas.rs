//! `exolink atlas`: the leg atlas in numbers.

use super::*;

/// Parses `--links`: 6, 8 or 10.
pub(crate) fn atlas_links(s: &str) -> std::result::Result<usize, String> {
    match s.trim() {
        "6" => Ok(6),
        "8" => Ok(8),
        "10" => Ok(10),
        _ => Err(format!("`{s}`: the atlas has 6, 8 or 10 links")),
    }
}

/// `exolink atlas --links N`: chains, ground choices, legs and the Assur groups they
/// need.
pub(crate) fn atlas(links: usize, as_json: bool) -> Result<()> {
    let t = std::time::Instant::now();
    let c = exolink::atlas::census(links)?;
    let secs = t.elapsed().as_secs_f64();
    if as_json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({ "census": c, "seconds": secs }))?
        );
        return Ok(());
    }
    println!("{links}-link one-DOF chains with revolute joints");
    println!("  chains (no rigid sub-chain): {}", c.chains);
    println!("  ground choices:              {}", c.grounds);
    println!("  hip-and-knee legs:           {}", c.legs);
    println!("  legs by the Assur groups they need beyond dyads:");
    for (k, v) in &c.by_groups {
        println!("    {k:<28} {v}");
    }
    println!("  ({secs:.2} s)");
    Ok(())
}

/// `exolink atlas --list`: every leg with the groups it needs.
pub(crate) fn atlas_list(links: usize, as_json: bool) -> Result<()> {
    let legs = exolink::atlas::assignments(links)?;
    if as_json {
        let rows: Vec<Value> = legs
            .iter()
            .enumerate()
            .map(|(i, a)| {
                json!({
                    "leg": i, "chain": a.chain, "ground": a.ground, "crank": a.crank,
                    "thigh": a.thigh, "shank": a.shank, "needs": a.needs(),
                    "groups": a.groups.iter().map(|g| g.links.count_ones()).collect::<Vec<_>>(),
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({ "links": links, "legs": rows }))?
        );
        return Ok(());
    }
    println!(
        "{:>6} {:>5}  {:>6} {:>5} {:>5} {:>5}  needs",
        "leg", "chain", "ground", "crank", "thigh", "shank"
    );
    for (i, a) in legs.iter().enumerate() {
        println!(
            "{i:>6} {:>5}  {:>6} {:>5} {:>5} {:>5}  {}",
            a.chain,
            a.ground,
            a.crank,
            a.thigh,
            a.shank,
            a.needs()
        );
    }
    Ok(())
}

/// `exolink atlas --leg N --out FILE`: the leg as a design with dimensions that
/// assemble over the whole cycle.
pub(crate) fn atlas_leg(links: usize, n: usize, out: &Path, seed: u64) -> Result<()> {
    let legs = exolink::atlas::assignments(links)?;
    let Some(a) = legs.get(n) else {
        anyhow::bail!(
            "--leg {n}: the {links}-link atlas has legs 0 to {}",
            legs.len().saturating_sub(1)
        );
    };
    let chains = exolink::atlas::chains(links, false)?;
    let lk = exolink::atlas::compile::compile(&chains[a.chain], a).with_context(|| format!("{links}-link leg {n}"))?;
    let values = exolink::type_synthesis::find_assembling_values(&lk, seed, 20_000, 360, 1.0).with_context(|| {
        format!("{links}-link leg {n}: no dimensions that assemble found in 20 000 random poses (try another --seed)")
    })?;
    let name = format!("atlas {links}-link leg {n}");
    let description = format!(
        "atlas leg {n} of the {links}-link chains (chain {}, {}); dimensions that assemble, not yet synthesised",
        a.chain,
        a.needs()
    );
    let code = lk.configuration_code();
    let design = Design::new(&name, &format!("atlas{links}-{n}"), &description, lk, values)?;
    design.save(out).with_context(|| format!("writing {}", out.display()))?;
    println!("{name} (configuration {code}) written to {}", out.display());
    Ok(())
}

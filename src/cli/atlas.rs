//! `exolink atlas`: the leg atlas in numbers.

use super::*;
use exolink::structure::atlas::describe::LegId;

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
    let c = exolink::structure::atlas::census(links)?;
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
    println!("  legs by their largest group:");
    for (k, v) in &c.by_class {
        println!("    {k:<28} {v}");
    }
    println!(
        "  solvable (every group of a kind exolink solves): {} of {}",
        c.solvable, c.legs
    );
    println!("  ({secs:.2} s)");
    Ok(())
}

/// `exolink atlas --list`: every leg with the groups it needs.
pub(crate) fn atlas_list(links: usize, as_json: bool) -> Result<()> {
    let legs = exolink::structure::atlas::assignments(links)?;
    let types = exolink::structure::atlas::describe::type_map();
    let type_of = |i: usize| {
        types
            .get(&LegId { links, index: i })
            .map(|t| t.join(", "))
            .unwrap_or_default()
    };
    if as_json {
        let rows: Vec<Value> = legs
            .iter()
            .enumerate()
            .map(|(i, a)| {
                json!({
                    "id": format!("{links}-{i}"), "leg": i, "chain": a.chain, "ground": a.ground, "crank": a.crank,
                    "thigh": a.thigh, "shank": a.shank, "needs": a.needs(), "type": type_of(i),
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
        "{:>8} {:>5}  {:>6} {:>5} {:>5} {:>5}  {:<24} exolink type",
        "id", "chain", "ground", "crank", "thigh", "shank", "needs"
    );
    for (i, a) in legs.iter().enumerate() {
        println!(
            "{:>8} {:>5}  {:>6} {:>5} {:>5} {:>5}  {:<24} {}",
            format!("{links}-{i}"),
            a.chain,
            a.ground,
            a.crank,
            a.thigh,
            a.shank,
            a.needs(),
            type_of(i)
        );
    }
    Ok(())
}

/// `exolink atlas show ID`: the leg's links, roles and groups.
pub(crate) fn atlas_show(id: LegId, as_json: bool) -> Result<()> {
    let sheet = exolink::structure::atlas::describe::describe(id)?;
    if as_json {
        println!("{}", serde_json::to_string_pretty(&sheet)?);
        return Ok(());
    }
    println!(
        "atlas leg {} (chain {} of the {}-link chains): {}",
        sheet.id, sheet.chain, sheet.links, sheet.needs
    );
    println!(
        "  ground {}, crank {}, thigh {}, shank {}; hip H, knee K",
        sheet.ground, sheet.crank, sheet.thigh, sheet.shank
    );
    println!("  links (joints):");
    for b in &sheet.bodies {
        println!("    {:<10} {}", b.name, b.joints.join(" "));
    }
    println!("  Assur groups in solve order after the crank:");
    for g in &sheet.groups {
        println!("    {:<14} {}", g.class, g.links.join(", "));
    }
    if !sheet.types.is_empty() {
        println!("  exolink leg type {}", sheet.types.join(", "));
    }
    if !sheet.solvable {
        println!("  not yet solvable: exolink solves dyads, triads and four-loop groups");
    }
    Ok(())
}

/// `exolink atlas design ID --out FILE`: the leg as a design with dimensions that
/// assemble over the whole cycle.
pub(crate) fn atlas_design(id: LegId, out: &Path, seed: u64, force: bool) -> Result<()> {
    if out.exists() && !force {
        anyhow::bail!("{} exists: pass --force to replace it", out.display());
    }
    let never = std::sync::atomic::AtomicBool::new(false);
    let design = exolink::structure::atlas::describe::design(id, seed..=seed, 20_000, &never)?;
    let (name, code) = (design.name.clone(), design.linkage.configuration_code());
    design.save(out).with_context(|| format!("writing {}", out.display()))?;
    println!("{name} (configuration {code}) written to {}", out.display());
    Ok(())
}

//! `exolink types`: type synthesis.

use super::*;

/// `exolink types`.
pub(crate) fn types(outputs: Option<usize>, leg: bool, as_json: bool, svg_dir: Option<&Path>) -> Result<()> {
    use exolink::structure::{self as ts, Family};
    let groups: Vec<(String, Vec<ts::LinkageType>)> = match outputs {
        Some(n) => {
            vec![(format!("successive outputs, {n}"), ts::successive(n))]
        }
        None if leg => vec![("leg (thesis Fig. 4.6)".into(), ts::leg_family())],
        None => {
            let mut g = vec![("leg (thesis Fig. 4.6)".into(), ts::leg_family())];
            for n in 2..=3 {
                g.push((format!("successive outputs, {n}"), ts::successive(n)));
            }
            g
        }
    };
    if let Some(dir) = svg_dir {
        write_catalogue(dir, &groups)?;
    }
    let all: Vec<&ts::LinkageType> = groups.iter().flat_map(|g| g.1.iter()).collect();
    let design_count: usize = all.iter().map(|t| t.designs().len()).sum();
    if as_json {
        let types: Vec<Value> = all
            .iter()
            .map(|t| {
                let lk = t.linkage().ok();
                json!({
                    "name": t.display_name(),
                    "stable_name": t.name,
                    "thesis_name": t.thesis_name,
                    "family": t.family,
                    "outputs": t.outputs,
                    "loops": t.loops(),
                    "description": t.description,
                    "in_thesis_count": t.in_thesis_count,
                    "designs": t.designs(),
                    "parameters": lk.as_ref().map(|l| l.params.iter().map(|p| p.name.clone()).collect::<Vec<_>>()),
                    "constraints": lk.as_ref().map(ts::constraint_set),
                })
            })
            .collect();
        let leg: Vec<&&ts::LinkageType> = all
            .iter()
            .filter(|t| t.family == Family::Leg && t.in_thesis_count)
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "type_count": all.len(),
                "design_count": design_count,
                "thesis_leg_subset": {
                    "type_count": leg.len(),
                    "design_count": leg.iter().map(|t| t.designs().len()).sum::<usize>(),
                },
                "types": types,
            }))?
        );
        return Ok(());
    }
    for (title, ts_) in &groups {
        let n: usize = ts_.iter().map(|t| t.designs().len()).sum();
        println!("{title}: {} types, {n} designs", ts_.len());
        for t in ts_ {
            let designs = t.designs();
            let shown = if designs.len() > 8 {
                format!("{} … ({} designs)", designs[..8].join(" "), designs.len())
            } else {
                designs.join(" ")
            };
            println!(
                "  {:<5} {:<5} {} loops  {}\n        {}",
                t.display_name(),
                if t.thesis_name.is_some() { t.name.as_str() } else { "" },
                t.loops(),
                t.description,
                shown
            );
        }
        if ts_.iter().any(|t| t.family == Family::Leg) {
            let sub: Vec<_> = ts_.iter().filter(|t| t.in_thesis_count).collect();
            println!(
                "  thesis count (four-bar fixed, auxiliary dyad only on crank and ground): {} types, {} designs",
                sub.len(),
                sub.iter().map(|t| t.designs().len()).sum::<usize>()
            );
        }
        println!();
    }
    println!("total: {} types, {design_count} designs", all.len());
    Ok(())
}

/// Writes `<type>.svg` per type (dimensions found by search, configuration 1) and an
/// `index.html` that shows them side by side.
pub(crate) fn write_catalogue(dir: &Path, groups: &[(String, Vec<exolink::structure::LinkageType>)]) -> Result<()> {
    use exolink::io::schematic::{Style, svg, xml_escape};
    use exolink::structure::find_schematic_values;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut html = String::from(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>exolink linkage types</title>\n<style>body{font-family:sans-serif;margin:20px} .grid{display:flex;flex-wrap:wrap;gap:12px} figure{margin:0;border:1px solid #ccc;padding:6px;width:320px} figcaption{font-size:12px;color:#333}</style></head><body>\n<h1>exolink linkage types</h1>\n",
    );
    for (title, types) in groups {
        html.push_str(&format!("<h2>{}</h2>\n<div class=\"grid\">\n", xml_escape(title)));
        for t in types {
            // The thesis's own design where there is one; else configuration 1 with
            // dimensions found by search.
            let thesis = Design::thesis();
            let (code, lk, values) = match t.design("112") {
                Ok(lk) if lk.same_structure(&thesis.linkage).is_ok() => ("112".to_string(), lk, thesis.values.clone()),
                _ => {
                    let code = t.configurations().into_iter().next().unwrap_or_default();
                    let lk = t.design(&code)?;
                    let v = find_schematic_values(&lk, 1)
                        .with_context(|| format!("type {}: no dimensions found that assemble", t.name))?;
                    (code, lk, v)
                }
            };
            let title_text = match &t.thesis_name {
                Some(n) => format!("{n}{code} ({})", t.name),
                None => format!("{}{code}", t.name),
            };
            let doc = svg(&lk, &values, 0.0, &title_text, &t.description, &Style::default())
                .map_err(|e| anyhow::anyhow!("type {}: {e}", t.name))?;
            let file = format!("{}.svg", t.name);
            exolink::files::write_atomic(&dir.join(&file), doc.as_bytes())?;
            html.push_str(&format!(
                "<figure><img src=\"{file}\" width=\"320\" alt=\"{}\"><figcaption><b>{}</b> {} — {}</figcaption></figure>\n",
                xml_escape(&t.name),
                xml_escape(t.display_name()),
                xml_escape(&t.description),
                xml_escape(&t.designs().join(" "))
            ));
        }
        html.push_str("</div>\n");
    }
    html.push_str("</body></html>\n");
    exolink::files::write_atomic(&dir.join("index.html"), html.as_bytes())?;
    eprintln!(
        "wrote {} schematics and index.html to {}",
        groups.iter().map(|g| g.1.len()).sum::<usize>(),
        dir.display()
    );
    Ok(())
}

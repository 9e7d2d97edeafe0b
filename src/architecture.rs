//! Checks that the modules import only what `ARCHITECTURE.md` allows, and that the
//! table itself has no circle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The table of `ARCHITECTURE.md`: module → the modules it may import.
fn allowed(text: &str) -> BTreeMap<String, BTreeSet<String>> {
    let mut out = BTreeMap::new();
    for line in text.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let name = cells[1].trim_matches('`').trim_end_matches('/').to_string();
        let may: BTreeSet<String> = cells[3]
            .split(',')
            .map(|c| c.trim().trim_matches('`').to_string())
            .filter(|c| !c.is_empty())
            .collect();
        out.insert(name, may);
    }
    out
}

/// The source files of each top-level module (`main.rs` counts as `cli`).
fn modules(src: &Path) -> BTreeMap<String, Vec<PathBuf>> {
    let mut out: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
    for e in std::fs::read_dir(src).into_iter().flatten().flatten() {
        let p = e.path();
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        if p.is_dir() {
            out.entry(stem).or_default().extend(rust_files(&p));
        } else if stem == "main" {
            out.entry("cli".into()).or_default().push(p);
        } else if !matches!(stem.as_str(), "lib" | "architecture") {
            out.entry(stem).or_default().push(p);
        }
    }
    out
}

/// Every `.rs` file under `dir`, at any depth.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for p in std::fs::read_dir(dir).into_iter().flatten().flatten().map(|e| e.path()) {
        if p.is_dir() {
            out.extend(rust_files(&p));
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out
}

/// The modules `text` names as `crate::m` or `exolink::m`, outside comments and
/// outside its test module.
fn imports(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        if line.starts_with("#[cfg(test)]") {
            break;
        }
        let code = line.split("//").next().unwrap_or_default();
        for prefix in ["crate::", "exolink::"] {
            for (i, _) in code.match_indices(prefix) {
                let rest = &code[i + prefix.len()..];
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if name.chars().next().is_some_and(|c| c.is_ascii_lowercase()) {
                    out.insert(name);
                }
            }
        }
    }
    out
}

/// True when following `may` from `from` comes back to `from`.
fn reaches_itself(may: &BTreeMap<String, BTreeSet<String>>, from: &str) -> bool {
    let mut seen = BTreeSet::new();
    let mut stack: Vec<&String> = may.get(from).into_iter().flatten().collect();
    while let Some(m) = stack.pop() {
        if m == from {
            return true;
        }
        if seen.insert(m.clone()) {
            stack.extend(may.get(m).into_iter().flatten());
        }
    }
    false
}

#[test]
#[allow(clippy::unwrap_used)]
fn every_module_imports_only_what_architecture_md_allows() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let may = allowed(&std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap());
    let mods = modules(&root.join("src"));
    assert!(mods.len() > 12, "found only {:?}", mods.keys());
    let mut wrong = Vec::new();
    for (m, files) in &mods {
        let Some(ok) = may.get(m) else {
            wrong.push(format!("`{m}` is not in ARCHITECTURE.md"));
            continue;
        };
        for f in files {
            let text = std::fs::read_to_string(f).unwrap();
            for i in imports(&text) {
                // `crate::Design` and re-exports at the root are the crate itself.
                if i != *m && mods.contains_key(&i) && !ok.contains(&i) {
                    wrong.push(format!("{} imports `{i}`, which `{m}` may not", f.display()));
                }
            }
        }
    }
    for m in may.keys().filter(|m| !mods.contains_key(*m)) {
        wrong.push(format!("ARCHITECTURE.md lists `{m}`, which is not a module"));
    }
    for m in may.keys().filter(|m| reaches_itself(&may, m)) {
        wrong.push(format!("`{m}` is on an import circle of ARCHITECTURE.md"));
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// True when code in `text` (outside comments and tests) names one of `crates`.
fn names_any(text: &str, crates: &[&str]) -> bool {
    text.lines()
        .take_while(|l| !l.starts_with("#[cfg(test)]"))
        .map(|l| l.split("//").next().unwrap_or_default())
        .any(|code| crates.iter().any(|c| code.contains(&format!("{c}::"))))
}

#[test]
#[allow(clippy::unwrap_used)]
fn the_core_never_names_the_gui_and_the_renderer_never_names_egui() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut wrong = Vec::new();
    for (m, files) in modules(&root.join("src")) {
        let banned: &[&str] = match m.as_str() {
            "app" | "cli" => &[],
            "render" => &["egui", "eframe", "egui_wgpu"],
            _ => &["egui", "eframe", "egui_wgpu", "wgpu"],
        };
        for f in files {
            if names_any(&std::fs::read_to_string(&f).unwrap(), banned) {
                wrong.push(format!("{} names one of {banned:?}", f.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn the_checker_sees_an_import_and_ignores_comments_and_tests() {
    let text = "use crate::gait::Gait;\n// crate::app is only mentioned\nfn f() { exolink::text::num(1.0); }\n#[cfg(test)]\nmod tests { use crate::render; }\n";
    let got: Vec<String> = imports(text).into_iter().collect();
    assert_eq!(got, vec!["gait".to_string(), "text".to_string()]);
    let may = allowed("| `a` | x | `b` |\n| `b` | y | `a` |\n| `c` | z | |\n");
    assert!(reaches_itself(&may, "a") && !reaches_itself(&may, "c"));
    assert!(names_any("let x = egui::Ui;", &["egui"]) && !names_any("// egui::Ui", &["egui"]));
}

/// Code in `text` (outside comments and tests) that names a string in `names`
/// quoted: `"triad"`.
fn quotes_any<'a>(text: &str, names: &[&'a str]) -> Vec<&'a str> {
    let code: Vec<&str> = text
        .lines()
        .take_while(|l| !l.starts_with("#[cfg(test)]"))
        .map(|l| l.split("//").next().unwrap_or_default())
        .collect();
    names
        .iter()
        .copied()
        .filter(|n| code.iter().any(|c| c.contains(&format!("\"{n}\""))))
        .collect()
}

/// A kind of Assur group is its file in `linkage/groups/`: no code elsewhere picks a
/// kind out by name (the atlas, the screen and the app read the registered kinds), so
/// a new kind needs no edit outside its file and the `groups!` line.
#[test]
#[allow(clippy::unwrap_used)]
fn no_code_outside_the_group_files_picks_a_group_kind_by_name() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let names: Vec<&str> = crate::linkage::groups::assur::assur_kinds()
        .iter()
        .map(|k| k.name)
        .collect();
    assert_eq!(
        names,
        ["dyad", "triad", "four-loop", "general group"],
        "the registered kinds"
    );
    let groups = root.join("linkage").join("groups");
    let mut wrong = Vec::new();
    // This file is a test module as a whole.
    let this = root.join("architecture.rs");
    for f in rust_files(&root)
        .into_iter()
        .filter(|f| !f.starts_with(&groups) && *f != this)
    {
        let found = quotes_any(&std::fs::read_to_string(&f).unwrap(), &names);
        if !found.is_empty() {
            wrong.push(format!("{} names {found:?}", f.display()));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert_eq!(quotes_any("if g == \"triad\" {}", &names), ["triad"]);
    assert!(quotes_any("// \"triad\"\n#[cfg(test)]\nx == \"dyad\"", &names).is_empty());
}

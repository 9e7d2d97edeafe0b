//! The `exolink` binary, run as a user would.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::process::Command;

use common::exolink;

#[test]
fn analyze_json_reports_the_thesis_design() {
    let out = exolink(&["analyze", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let j = v["objective_j"].as_f64().unwrap();
    assert!(approx::abs_diff_eq!(j, common::d112_j(), epsilon = 1e-9), "{j}");
    // J, max and RMS errors again from the reported samples and weights (eq. 3.5).
    let samples = v["samples"].as_array().unwrap();
    let mut j_again = 0.0;
    for (k, key) in ["hip", "knee"].into_iter().enumerate() {
        let e: Vec<f64> = samples
            .iter()
            .map(|s| s[format!("{key}_reference_rad")].as_f64().unwrap() - s[format!("{key}_rad")].as_f64().unwrap())
            .collect();
        let w = v["outputs"][k]["weight"].as_f64().unwrap();
        j_again += w * e.iter().map(|x| x * x).sum::<f64>();
        let max = e.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        assert!(
            approx::abs_diff_eq!(v["max_error_rad"][key].as_f64().unwrap(), max, epsilon = 1e-12),
            "{key}"
        );
        assert!(
            approx::abs_diff_eq!(v["rms_error_rad"][key].as_f64().unwrap(), rms, epsilon = 1e-12),
            "{key}"
        );
    }
    assert!(approx::abs_diff_eq!(j_again, j, epsilon = 1e-12), "{j_again} vs {j}");
    assert!(v["min_singularity_margin_mm"].as_f64().unwrap() > 5.0);
    let loops = v["grashof"].as_array().unwrap();
    assert_eq!(loops.len(), 2);
    assert!(loops.iter().all(|l| l["class"] == "crank-rocker"));
    assert_eq!(samples.len(), 21);
    assert_eq!(samples[0]["phase"].as_f64(), Some(0.0));
    let (hip0, knee0) = common::angles(0.0);
    approx::assert_abs_diff_eq!(samples[0]["hip_rad"].as_f64().unwrap(), hip0, epsilon = 1e-9);
    approx::assert_abs_diff_eq!(samples[0]["knee_rad"].as_f64().unwrap(), knee0, epsilon = 1e-9);
    // The reference is thesis Table 4.1 as printed.
    approx::assert_abs_diff_eq!(
        samples[14]["knee_reference_rad"].as_f64().unwrap(),
        common::TABLE_4_1[14].2 / 100.0,
        epsilon = 1e-12
    );
    assert!(samples[20]["knee_rad"].is_number());
}

#[test]
fn analyze_text_and_another_design() {
    let out = exolink(&["analyze", "assets/designs/fourbar_hip.json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Objective J") && text.contains("hip"), "{text}");
    assert!(!text.contains("knee exo"));
}

#[test]
fn bad_design_files_fail_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cut.json");
    std::fs::write(&p, &exolink::linkage::design::THESIS_DESIGN_JSON[..300]).unwrap();
    let out = exolink(&["analyze", p.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cut.json") && err.contains("line"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn no_arguments_prints_help_or_runs_the_app() {
    if cfg!(feature = "gui") {
        // The bare command opens the app: with no display to open it on, it says so and
        // exits, rather than panicking or printing help.
        let out = Command::new(env!("CARGO_BIN_EXE_exolink"))
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .env_remove("WAYLAND_SOCKET")
            .output()
            .expect("runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("cannot open the window") && !err.contains("panicked"),
            "{err}"
        );
    } else {
        // Without the GUI feature the bare command prints help.
        let out = exolink::<&str>(&[]);
        assert!(out.status.success());
        assert!(String::from_utf8_lossy(&out.stdout).contains("analyze"));
    }
    let out = exolink(&["--help"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("analyze"));
}

#[test]
fn a_file_given_as_the_command_opens_in_the_app_and_typos_are_refused() {
    // `exolink FILE` (a desktop's "Open with") loads the file, then opens the app:
    // with no display it gets as far as the window.
    let open = |file: &str| {
        Command::new(env!("CARGO_BIN_EXE_exolink"))
            .arg(file)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .env_remove("WAYLAND_SOCKET")
            .output()
            .expect("runs")
    };
    let err = |o: &std::process::Output| String::from_utf8_lossy(&o.stderr).into_owned();
    let out = open("assets/designs/thesis_d112.json");
    assert_eq!(out.status.code(), Some(1), "{}", err(&out));
    if cfg!(feature = "gui") {
        assert!(err(&out).contains("cannot open the window"), "{}", err(&out));
    } else {
        assert!(err(&out).contains("without the `gui` feature"), "{}", err(&out));
    }
    // A file that is not a design is refused in the terminal, naming it.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("notes.exoproj");
    std::fs::write(&bad, "not json").unwrap();
    let out = open(bad.to_str().unwrap());
    assert_eq!(out.status.code(), Some(1));
    assert!(
        err(&out).contains("notes.exoproj") && !err(&out).contains("cannot open the window"),
        "{}",
        err(&out)
    );
    // A missing file, and a mistyped command with the commands listed.
    let out = open("missing/study.exoproj");
    assert!(err(&out).contains("no such file"), "{}", err(&out));
    let out = open("analyse");
    assert!(!out.status.success());
    assert!(
        err(&out).contains("`analyse` is neither a command nor a file") && err(&out).contains("analyze"),
        "{}",
        err(&out)
    );
}

#[test]
fn types_json_has_the_thesis_counts() {
    let out = exolink(&["types", "--outputs", "3", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["type_count"], 15);
    assert_eq!(v["design_count"], 120);
    let types = v["types"].as_array().unwrap();
    assert!(
        types
            .iter()
            .all(|t| t["name"].is_string() && t["designs"].as_array().unwrap().len() == 8)
    );
    let out = exolink(&["types", "--leg", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["type_count"], 15);
    assert_eq!(v["design_count"], 54);
    assert_eq!(v["thesis_leg_subset"]["type_count"], 5);
    assert_eq!(v["thesis_leg_subset"]["design_count"], 14);
    let d = v["types"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == "D")
        .unwrap();
    assert!(d["designs"].as_array().unwrap().iter().any(|x| x == "D112"));
}

#[test]
fn types_svg_writes_a_catalogue() {
    let dir = tempfile::tempdir().unwrap();
    let out = exolink(&["types", "--outputs", "2", "--svg", dir.path().to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let index = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    for name in ["SA", "SB", "SC"] {
        let svg = std::fs::read_to_string(dir.path().join(format!("{name}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        // Three ground pivots' hatching or more, a plate or bar per link, joint letters.
        assert!(svg.matches("<circle").count() >= 7, "{name}");
        assert!(index.contains(&format!("{name}.svg")));
    }
}

#[test]
fn synth_writes_a_design_that_analyze_reads() {
    let dir = tempfile::tempdir().unwrap();
    let out_file = dir.path().join("d112.json");
    let out = exolink(&[
        "synth",
        "--design",
        "D112",
        "--seed",
        "3",
        "--generations",
        "400",
        "--budget",
        "60s",
        "--quiet",
        "--json",
        "--out",
        out_file.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["feasible"], true);
    let j = v["objective_j"].as_f64().unwrap();
    let a = exolink(&["analyze", out_file.to_str().unwrap(), "--json"]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let av: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    approx::assert_abs_diff_eq!(av["objective_j"].as_f64().unwrap(), j, epsilon = 1e-9);
    assert!(av["min_singularity_margin_mm"].as_f64().unwrap() >= 5.0 - 1e-6);
}

#[test]
fn synth_that_cannot_succeed_says_why() {
    let out = exolink(&[
        "synth",
        "--max-link",
        "60",
        "--generations",
        "30",
        "--quiet",
        "--polish",
        "0",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no feasible design") && err.contains("I–J–K"), "{err}");
    let out = exolink(&["synth", "--budget", "soon"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("soon"));
}

#[test]
fn dynamics_springs_and_pendulum_json() {
    let out = exolink(&["dynamics", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // Energy and peak torque again from the reported samples: E = Σ |P| Δt over the
    // cycle, peak = max |τ|; the cycle lasts 1.074 s / 0.25 (thesis timing).
    let samples = v["samples"].as_array().unwrap();
    let period = v["period_s"].as_f64().unwrap();
    assert!(approx::abs_diff_eq!(period, 1.074 / 0.25, epsilon = 1e-9), "{period}");
    let dt = period / samples.len() as f64;
    let energy: f64 = samples.iter().map(|s| s["power_w"].as_f64().unwrap().abs() * dt).sum();
    let peak = samples
        .iter()
        .map(|s| s["torque_nm"].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    assert!(
        approx::abs_diff_eq!(v["energy_j"].as_f64().unwrap(), energy, epsilon = 1e-9 * energy),
        "{energy}"
    );
    assert!(
        approx::abs_diff_eq!(v["peak_torque_nm"].as_f64().unwrap(), peak, epsilon = 1e-9 * peak),
        "{peak}"
    );
    // Power is torque times the crank's speed, 2π per cycle.
    for s in samples {
        let p = s["torque_nm"].as_f64().unwrap() * std::f64::consts::TAU / period;
        approx::assert_abs_diff_eq!(
            s["power_w"].as_f64().unwrap().abs(),
            p.abs(),
            epsilon = 1e-9 * (1.0 + p.abs())
        );
    }
    let out = exolink(&["springs", "--case", "both", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let c = &v["cases"][0];
    assert_eq!(c["case"], "both");
    assert!(c["saving_percent"].as_f64().unwrap() > 30.85);
    for s in c["springs"].as_array().unwrap() {
        assert!(s["k_nm_per_rad"].as_f64().unwrap() > 0.0);
        let (on, off) = (s["t_on"].as_f64().unwrap(), s["t_off"].as_f64().unwrap());
        assert!((0.0..1.0).contains(&on) && (0.0..1.0).contains(&off));
    }
    // A linear spring's stiffness is N/m, and its field says so.
    let out = exolink(&["springs", "--case", "hip", "--linear", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &v["cases"][0]["springs"][0];
    assert!(
        s["k_n_per_m"].as_f64().unwrap() > 0.0 && s.get("k_nm_per_rad").is_none(),
        "{s}"
    );
    let out = exolink(&["pendulum", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["rows"].as_array().unwrap().len(), 4);
    let out = exolink(&["dynamics", "--speed", "0"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("speed"));
}

/// `atlas show ID --json`: every link as its joints, each joint on exactly two bodies,
/// the roles where the leg's definition puts them (crank and thigh on the ground, the
/// shank on the thigh and not on the ground), and the groups covering every moving link
/// but the crank exactly once, in an order where each group reaches placed links.
#[test]
fn atlas_show_describes_every_link_role_and_group() {
    for id in ["6-4", "8-0", "8-200", "10-5000"] {
        let v = common::exolink_json(&["atlas", "show", id, "--json"]);
        let links: usize = id.split('-').next().unwrap().parse().unwrap();
        let bodies = v["bodies"].as_array().unwrap();
        assert_eq!(bodies.len(), links, "{id}");
        let joints_of = |name: &str| -> Vec<String> {
            let b = bodies
                .iter()
                .find(|b| b["name"] == name)
                .unwrap_or_else(|| panic!("{id}: body {name}"));
            b["joints"]
                .as_array()
                .unwrap()
                .iter()
                .map(|j| j.as_str().unwrap().to_string())
                .collect()
        };
        let mut count = std::collections::HashMap::new();
        for b in bodies {
            for j in b["joints"].as_array().unwrap() {
                *count.entry(j.as_str().unwrap().to_string()).or_insert(0) += 1;
            }
        }
        assert_eq!(count.len(), (3 * links - 4) / 2, "{id}: one DOF by Grübler");
        assert!(count.values().all(|&c| c == 2), "{id}: every joint joins two bodies");
        let shares = |a: &str, b: &str| joints_of(a).iter().any(|j| joints_of(b).contains(j));
        let (g, c, t, s) = (
            v["ground"].as_str().unwrap(),
            v["crank"].as_str().unwrap(),
            v["thigh"].as_str().unwrap(),
            v["shank"].as_str().unwrap(),
        );
        assert!(
            shares(g, c) && shares(g, t) && shares(t, s) && !shares(g, s) && c != t,
            "{id}: roles"
        );
        assert!(
            joints_of(t).contains(&"H".into()) && joints_of(t).contains(&"K".into()),
            "{id}: hip and knee on the thigh"
        );
        let mut placed = vec![g.to_string(), c.to_string()];
        for grp in v["groups"].as_array().unwrap() {
            let members: Vec<String> = grp["links"]
                .as_array()
                .unwrap()
                .iter()
                .map(|l| l.as_str().unwrap().to_string())
                .collect();
            assert!(
                members.iter().all(|m| !placed.contains(m)),
                "{id}: a link in two groups"
            );
            assert!(
                members.iter().any(|m| placed.iter().any(|p| shares(m, p))),
                "{id}: a group reaches placed links"
            );
            placed.extend(members);
        }
        assert_eq!(placed.len(), links, "{id}: the groups cover every link");
    }
    let out = exolink(&["atlas", "show", "8-346"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("legs 0 to 345"));
}

/// `atlas design ID` then `analyze --modes --json` on a four-loop leg: every assembly
/// mode keeps every link's joint distances of the current one (the same machine
/// assembled otherwise), the modes are distinct, and one is the design's.
#[test]
fn atlas_design_and_its_assembly_modes() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("leg.json");
    let f = file.to_str().unwrap();
    let out = exolink(&["atlas", "design", "6-4", "--out", f]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let again = exolink(&["atlas", "design", "6-4", "--out", f]);
    assert!(
        !again.status.success(),
        "an existing file is not replaced without --force"
    );
    let sheet = common::exolink_json(&["atlas", "show", "6-4", "--json"]);
    let v = common::exolink_json(&["analyze", f, "--modes", "--json"]);
    let modes = v["modes"].as_array().unwrap();
    assert!(
        modes.len() >= 2 && modes.len().is_multiple_of(2),
        "{} modes",
        modes.len()
    );
    let current: Vec<&serde_json::Value> = modes.iter().filter(|m| m["current"] == true).collect();
    assert_eq!(current.len(), 1);
    let at =
        |m: &serde_json::Value, j: &str| (m["joints"][j][0].as_f64().unwrap(), m["joints"][j][1].as_f64().unwrap());
    let dist = |m: &serde_json::Value, a: &str, b: &str| {
        let (p, q) = (at(m, a), at(m, b));
        (p.0 - q.0).hypot(p.1 - q.1)
    };
    for m in modes {
        for b in sheet["bodies"].as_array().unwrap() {
            let js: Vec<&str> = b["joints"]
                .as_array()
                .unwrap()
                .iter()
                .map(|j| j.as_str().unwrap())
                .collect();
            for (i, a) in js.iter().enumerate() {
                for c in &js[i + 1..] {
                    let (d0, d1) = (dist(current[0], a, c), dist(m, a, c));
                    assert!(
                        (d0 - d1).abs() < 1e-7 * (1.0 + d0),
                        "body {}: |{a}{c}| {d0} vs {d1}",
                        b["name"]
                    );
                }
            }
        }
    }
    for (i, m) in modes.iter().enumerate() {
        for n in &modes[i + 1..] {
            let apart = m["joints"].as_object().unwrap().keys().any(|j| {
                let (p, q) = (at(m, j), at(n, j));
                (p.0 - q.0).hypot(p.1 - q.1) > 1e-6
            });
            assert!(
                apart,
                "modes {} and {} are distinct",
                m["configuration"], n["configuration"]
            );
        }
    }
}

#[test]
fn the_desktop_entry_opens_project_files_with_exolink() {
    // The launcher runs `exolink FILE` for the MIME type that the shipped type
    // definition gives `*.exoproj`.
    let desktop = std::fs::read_to_string("assets/linux/exolink.desktop").unwrap();
    let mime = std::fs::read_to_string("assets/linux/exolink-mime.xml").unwrap();
    let key = |k: &str| {
        desktop
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{k}=")))
            .unwrap_or_else(|| panic!("no {k} in the desktop entry"))
            .to_string()
    };
    assert_eq!(key("Type"), "Application");
    assert_eq!(key("Exec"), "exolink %f");
    let types: Vec<String> = key("MimeType")
        .split(';')
        .filter(|t| !t.is_empty())
        .map(String::from)
        .collect();
    assert_eq!(types, ["application/x-exolink-project"]);
    assert!(
        mime.contains(r#"<mime-type type="application/x-exolink-project">"#),
        "{mime}"
    );
    assert!(mime.contains(r#"<glob pattern="*.exoproj"/>"#), "{mime}");
}

/// Whether `text` holds Rust debug formatting: `Some(…)`, `None` as a word, or a
/// struct's `Name { field: … }`.
fn debug_formatting(text: &str) -> Option<String> {
    let words: Vec<&str> = text.split(|c: char| !c.is_alphanumeric() && c != '_').collect();
    if text.contains("Some(") || words.contains(&"None") {
        return text
            .lines()
            .find(|l| l.contains("Some(") || l.contains("None"))
            .map(str::to_string);
    }
    text.lines()
        .find(|l| {
            l.match_indices(" { ").any(|(i, _)| {
                let before = l[..i].chars().last().is_some_and(char::is_alphanumeric);
                let after = &l[i + 3..];
                before && after.split_whitespace().next().is_some_and(|w| w.ends_with(':'))
            })
        })
        .map(str::to_string)
}

#[test]
fn no_command_prints_rust_debug_formatting() {
    // `springs` used to print "Clutched { smooth_per_s: Some(300.0) } springs".
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let bovi = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/gait_bovi2011.csv");
    let set = common::shared_data()
        .join("normative/fda_gait_39boys_mean.csv")
        .display()
        .to_string();
    let (g, p, x) = (d("g.json"), d("p"), d("x.json"));
    let runs: Vec<Vec<&str>> = vec![
        vec!["analyze"],
        vec!["dynamics"],
        vec!["springs"],
        vec!["springs", "--linear"],
        vec!["pendulum"],
        vec!["types"],
        vec!["atlas", "--links", "6"],
        vec!["atlas", "show", "8-86"],
        vec!["gait", "import", bovi, "--out", &g],
        vec!["synth", "--generations", "3", "--seed", "1", "--out", &x, "--force"],
        vec![
            "synth",
            "--gait",
            bovi,
            "--gait",
            bovi,
            "--generations",
            "2",
            "--seed",
            "1",
        ],
        vec!["analyze", "--gait", &set],
        vec!["pareto", "--generations", "3", "--seed", "1", "--out", &p],
        vec!["pd", "--starts", "1"],
    ];
    for args in runs {
        let out = exolink(&args);
        for (stream, text) in [("stdout", &out.stdout), ("stderr", &out.stderr)] {
            let text = String::from_utf8_lossy(text);
            if let Some(line) = debug_formatting(&text) {
                panic!("`exolink {}` {stream}: {line}", args.join(" "));
            }
        }
    }
    // The scanner itself finds what it is for.
    assert!(debug_formatting("Design D, Clutched { smooth_per_s: Some(300.0) } springs").is_some());
    assert!(debug_formatting("objective: None").is_some());
    assert!(debug_formatting("Springs { k: 3 }").is_some());
    assert!(debug_formatting("J 0.05 (feasible), none left; {braces} ok").is_none());
}

#[test]
fn scripts_install_puts_man_pages_and_completions_in_a_clean_home() {
    // The install step a newcomer runs, into an empty HOME, for the binary under test.
    let home = tempfile::tempdir().unwrap();
    let out = Command::new("bash")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/install"))
        .arg("--no-build")
        .env("HOME", home.path())
        .env_remove("XDG_DATA_HOME")
        .env_remove("XDG_CONFIG_HOME")
        .env("EXOLINK", env!("CARGO_BIN_EXE_exolink"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let data = home.path().join(".local/share");
    // A page per command and subcommand, each a man page of that command.
    for (page, says) in [
        ("exolink.1", "exolink"),
        ("exolink-analyze.1", "Evaluate a design against a reference gait"),
        ("exolink-atlas-screen.1", "\\-\\-seeds"),
        ("exolink-gait-import.1", "\\-\\-stride"),
    ] {
        let text = std::fs::read_to_string(data.join("man/man1").join(page)).unwrap_or_else(|e| panic!("{page}: {e}"));
        assert!(
            text.contains(".TH ") && text.contains(says),
            "{page}: {}",
            &text[..text.len().min(300)]
        );
    }
    // man itself renders one, where it is installed.
    if let Ok(o) = Command::new("man")
        .arg("-l")
        .arg(data.join("man/man1/exolink-synth.1"))
        .env("MANPAGER", "cat")
        .env("PAGER", "cat")
        .output()
    {
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("--budget"), "man -l: {text}");
    }
    // bash completes a subcommand from its first letters.
    let bash = data.join("bash-completion/completions/exolink");
    let script = format!(
        "source {}; COMP_WORDS=(exolink an); COMP_CWORD=1; _exolink exolink an exolink; echo \"${{COMPREPLY[@]}}\"",
        bash.display()
    );
    let o = Command::new("bash").args(["-c", &script]).output().unwrap();
    let words = String::from_utf8_lossy(&o.stdout);
    assert!(
        words.split_whitespace().any(|w| w == "analyze"),
        "{words}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    for f in [
        data.join("zsh/site-functions/_exolink"),
        home.path().join(".config/fish/completions/exolink.fish"),
        data.join("applications/exolink.desktop"),
        data.join("mime/packages/exolink-mime.xml"),
    ] {
        assert!(f.is_file(), "{} missing", f.display());
    }
}

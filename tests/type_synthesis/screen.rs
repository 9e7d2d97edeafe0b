//! The atlas screen on the command line: shards run as separate processes and merged
//! give exactly the single run's result; a run killed mid-way resumes to it; a folder
//! of another screen, an incomplete merge and a damaged result file are handled.

use super::common::exolink;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A small screen of four 6-link legs (dyads only and one with a triad).
static SCREEN: std::sync::LazyLock<Vec<&'static str>> = std::sync::LazyLock::new(|| {
    let mut v = vec!["atlas", "screen", "--legs", "6-1,6-3,6-6,6-13"];
    v.extend(super::common::SMALL_SCREEN);
    v
});

/// [`SCREEN`] with `extra` options: one [`SCREEN`] has takes the new value.
fn run(extra: &[&str], out: &Path) -> std::process::Output {
    let mut args: Vec<String> = SCREEN.iter().map(|s| s.to_string()).collect();
    for pair in extra.chunks(2) {
        match args.iter().position(|a| a == pair[0]) {
            Some(i) => args[i + 1] = pair[1].to_string(),
            None => args.extend(pair.iter().map(|s| s.to_string())),
        }
    }
    args.extend(["--quiet".into(), "--out".into(), out.display().to_string()]);
    exolink(&args)
}

fn ok(o: &std::process::Output, what: &str) -> String {
    assert!(o.status.success(), "{what}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{}/{name}: {e}", dir.display()))
}

/// The outputs a screen folder ends with, by name (the survivors' project files, the
/// legs' design files and the machine to build's files too).
fn outputs(dir: &Path) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = ["ranking.csv", "ranking.json", "report.html"]
        .iter()
        .map(|n| (n.to_string(), read(dir, n)))
        .collect();
    let mut projects: Vec<PathBuf> = ["survivors", "designs", "machine"]
        .iter()
        .filter(|d| dir.join(d).is_dir())
        .flat_map(|d| std::fs::read_dir(dir.join(d)).unwrap())
        .map(|e| e.unwrap().path())
        .collect();
    projects.sort();
    for p in projects {
        v.push((
            p.file_name().unwrap().to_string_lossy().into_owned(),
            std::fs::read_to_string(&p).unwrap(),
        ));
    }
    v
}

/// The uninterrupted single run, shared by the tests that compare against it.
fn single() -> &'static (tempfile::TempDir, PathBuf) {
    &single_timed().0
}

/// [`single`] and the wall time it took.
fn single_timed() -> &'static ((tempfile::TempDir, PathBuf), std::time::Duration) {
    static SINGLE: OnceLock<((tempfile::TempDir, PathBuf), std::time::Duration)> = OnceLock::new();
    SINGLE.get_or_init(|| {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("single");
        let start = std::time::Instant::now();
        ok(&run(&[], &out), "single run");
        ((t, out), start.elapsed())
    })
}

/// Every hidden file or folder under `dir` (a temporary file or a staging folder).
fn hidden_under(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().map(|e| e.unwrap()) {
        let path = e.path();
        if e.file_name().to_string_lossy().starts_with('.') {
            found.push(path);
        } else if path.is_dir() {
            found.extend(hidden_under(&path));
        }
    }
    found
}

#[test]
fn three_shards_as_separate_processes_merge_into_exactly_the_single_run() {
    let (_, one) = single();
    let t = tempfile::tempdir().unwrap();
    let shards: Vec<PathBuf> = (1..=3).map(|k| t.path().join(format!("shard{k}"))).collect();
    let children: Vec<_> = shards
        .iter()
        .enumerate()
        .map(|(k, dir)| {
            let mut args: Vec<String> = SCREEN.iter().map(|s| s.to_string()).collect();
            args.extend([
                "--shard".into(),
                format!("{}/3", k + 1),
                "--quiet".into(),
                "--out".into(),
                dir.display().to_string(),
            ]);
            std::process::Command::new(env!("CARGO_BIN_EXE_exolink"))
                .args(&args)
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for (k, c) in children.into_iter().enumerate() {
        let stdout = ok(&c.wait_with_output().unwrap(), &format!("shard {}/3", k + 1));
        assert!(stdout.contains("merge the shards"), "{stdout}");
        // A shard ranks nothing on its own.
        assert!(!shards[k].join("ranking.csv").exists());
    }
    // Four legs over three shards: 2, 1 and 1 leg files.
    let count = |d: &Path| std::fs::read_dir(d.join("legs")).map_or(0, |r| r.count());
    assert_eq!(shards.iter().map(|d| count(d)).collect::<Vec<_>>(), [2, 1, 1]);
    let merged = t.path().join("merged");
    let mut args = vec!["atlas".to_string(), "merge".into()];
    args.extend(shards.iter().map(|d| d.display().to_string()));
    args.extend(["--quiet".into(), "--out".into(), merged.display().to_string()]);
    ok(&exolink(&args), "merge");
    assert_eq!(outputs(&merged), outputs(one));
}

#[test]
fn a_screen_killed_mid_run_resumes_to_the_single_runs_result() {
    let (_, one) = single();
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("killed");
    let mut args: Vec<String> = SCREEN.iter().map(|s| s.to_string()).collect();
    args.extend(["--quiet".into(), "--out".into(), out.display().to_string()]);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_exolink"))
        .args(&args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it (SIGKILL: no clean-up) as soon as its first leg is saved.
    let legs = out.join("legs");
    let start = std::time::Instant::now();
    while std::fs::read_dir(&legs).map_or(0, |r| {
        r.filter(|e| {
            e.as_ref()
                .is_ok_and(|e| !e.file_name().to_string_lossy().starts_with('.'))
        })
        .count()
    }) == 0
    {
        assert!(start.elapsed().as_secs() < 600, "no leg saved in 10 minutes");
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        !out.join("ranking.csv").exists(),
        "the run finished before it could be killed"
    );
    // Resuming needs no option but the folder.
    let again = exolink(&["atlas", "screen", "--quiet", "--out", &out.display().to_string()]);
    let stdout = ok(&again, "resume");
    assert!(stdout.contains("computed in this run"), "{stdout}");
    assert_eq!(outputs(&out), outputs(one));
    // Run once more: nothing is left to compute and nothing changes.
    let third = ok(
        &exolink(&["atlas", "screen", "--quiet", "--out", &out.display().to_string()]),
        "third run",
    );
    assert!(third.contains("(0 computed in this run"), "{third}");
    assert_eq!(outputs(&out), outputs(one));
}

#[test]
fn a_screen_killed_at_random_moments_and_resumed_each_time_ends_as_the_single_run() {
    let ((_, one), took) = single_timed();
    // Random moments, reproducible: the seed is printed, and EXOLINK_KILL_SEED replays it.
    let seed: u64 = std::env::var("EXOLINK_KILL_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .subsec_nanos()
                .into()
        });
    eprintln!("kill moments from EXOLINK_KILL_SEED={seed}");
    let mut state = seed | 1;
    let mut uniform = move || {
        // xorshift64*: enough for spreading kill times.
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    };
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("killed");
    let mut args: Vec<String> = SCREEN.iter().map(|s| s.to_string()).collect();
    args.extend(["--quiet".into(), "--out".into(), out.display().to_string()]);
    let mut kills = 0;
    for _ in 0..5 {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_exolink"))
            .args(&args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Anywhere in the first 60 % of a whole run: before the folder exists, while a
        // leg or the manifest is half-written, during the report.
        std::thread::sleep(took.mul_f64(0.6 * uniform()));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            kills += 1;
        }
        let o = child.wait_with_output().unwrap();
        assert!(
            o.status.success() || o.status.code().is_none(),
            "a run between kills failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // The last run goes to the end: the full options, as the folder may hold no
    // manifest yet when the first kill came early.
    ok(&exolink(&args), "the run after the kills");
    assert_eq!(outputs(&out), outputs(one), "{kills} kills (EXOLINK_KILL_SEED={seed})");
    // What the killed runs left (temporary files, staging folders) is gone.
    assert_eq!(hidden_under(&out), Vec::<PathBuf>::new(), "EXOLINK_KILL_SEED={seed}");
    assert!(
        hidden_under(t.path()).is_empty(),
        "beside the folder: {:?}",
        hidden_under(t.path())
    );
}

#[test]
fn a_screen_stopped_by_its_budget_in_the_middle_of_a_leg_ends_there_and_counts_it_as_not_done() {
    // 8-112 (a triad leg) takes its default J stage well over a minute on two cores; a
    // 2-second budget stops it inside that leg, which is then neither saved nor counted.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let t = std::time::Instant::now();
    let o = exolink(&[
        "atlas",
        "screen",
        "--legs",
        "8-112",
        "--budget",
        "2s",
        "--quiet",
        "--out",
        &out.display().to_string(),
    ]);
    let secs = t.elapsed().as_secs_f64();
    let said = ok(&o, "budgeted screen");
    assert!(said.contains("1 legs, 0 computed in this run"), "{said}");
    assert!(said.contains("stopped before the end"), "{said}");
    assert!(
        !out.join("legs").join("8-112.json").exists(),
        "a leg cut short was saved"
    );
    // Generous: the leg itself runs for over a minute, a cap ends the run near 2 s.
    assert!(secs < 30.0, "the 2 s budget ended after {secs:.1} s");
}

#[test]
fn another_screens_folder_an_incomplete_merge_and_a_damaged_leg_file_are_handled() {
    let t = tempfile::tempdir().unwrap();
    let s1 = t.path().join("s1");
    ok(&run(&["--shard", "1/3"], &s1), "shard 1/3");
    // Other settings, or another shard, in the same folder: refused, naming the difference.
    let o = run(&["--shard", "1/3", "--generations", "4"], &s1);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("other settings") && err.contains("generations 10 there, 4 here"),
        "{err}"
    );
    // Only what was given is compared: one option, not every default besides it.
    let folder = s1.display().to_string();
    let o = exolink(&[
        "atlas", "screen", "--shard", "1/3", "--seed", "9", "--quiet", "--out", &folder,
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("seed 5 there, 9 here") && !err.contains("generations"),
        "{err}"
    );
    // A resume that gives one of the folder's own settings goes on.
    let o = exolink(&[
        "atlas", "screen", "--shard", "1/3", "--seed", "5", "--quiet", "--out", &folder,
    ]);
    ok(&o, "resume giving the folder's own seed");
    let o = run(&["--shard", "2/3"], &s1);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard 1/3 there, shard 2/3 here"));
    // Merging one shard of three: refused, naming what is missing; nothing ranked.
    let merged = t.path().join("merged");
    let o = exolink(&[
        "atlas",
        "merge",
        &s1.display().to_string(),
        "--quiet",
        "--out",
        &merged.display().to_string(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("2 of 4 legs are in none of the folders"), "{err}");
    assert!(!merged.join("ranking.csv").exists());
    // A damaged leg file: set aside (not deleted) and the leg redone to the same result.
    let leg = std::fs::read_dir(s1.join("legs"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let good = std::fs::read_to_string(&leg).unwrap();
    std::fs::write(&leg, &good[..good.len() / 2]).unwrap();
    let stdout = ok(&run(&["--shard", "1/3"], &s1), "redo");
    assert!(stdout.contains("1 computed in this run"), "{stdout}");
    let redone: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&leg).unwrap()).unwrap();
    let mut was: serde_json::Value = serde_json::from_str(&good).unwrap();
    was["leg"]["seconds"] = redone["leg"]["seconds"].clone();
    was["checksum"] = redone["checksum"].clone();
    assert_eq!(redone, was);
    assert!(leg.with_extension("json.unreadable").exists());
    // A folder that holds files of yours does not take a screen (its outputs would
    // replace them); the file is untouched.
    let yours = t.path().join("yours");
    std::fs::create_dir(&yours).unwrap();
    std::fs::write(yours.join("report.html"), "mine").unwrap();
    let o = run(&[], &yours);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("holds `report.html` and no screen"));
    assert_eq!(std::fs::read_to_string(yours.join("report.html")).unwrap(), "mine");
    assert_eq!(std::fs::read_dir(&yours).unwrap().count(), 1);
    // A folder that is not a screen's cannot be resumed or merged.
    let empty = t.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = exolink(&[
        "atlas",
        "merge",
        &empty.display().to_string(),
        "--out",
        &merged.display().to_string(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("not an atlas screen folder"));
}

/// Reads `--json` output of an exolink command.
fn json(args: &[&str]) -> serde_json::Value {
    super::common::exolink_json(args)
}

#[test]
fn the_ranking_is_by_machine_and_the_machine_to_build_re_measured_is_what_the_report_says() {
    let (_, one) = single();
    let ranking: serde_json::Value = serde_json::from_str(&read(one, "ranking.json")).unwrap();
    let legs = ranking["ranking"].as_array().unwrap();
    let study = SCREEN[SCREEN.iter().position(|a| *a == "--study").unwrap() + 1];
    let reference = json(&["analyze", study, "--json"]);
    let ref_j = reference["objective_j"].as_f64().unwrap();
    // Every leg whose J stage passed (feasible, J no worse than the study's design's)
    // was co-designed, and no other.
    for l in legs {
        let best = &l["best"];
        let passed = best["feasible"] == true && best["objective_j"].as_f64().is_some_and(|j| j <= ref_j);
        assert_eq!(l["machines"].is_object(), passed, "{}: {}", l["id"], l["machine_note"]);
    }
    // Legs with a machine come first, by its energy.
    let energy = |l: &serde_json::Value| {
        let m = &l["machines"];
        m["best"]
            .as_u64()
            .map(|i| m["front"][i as usize]["energy_j"].as_f64().unwrap())
    };
    let with: Vec<f64> = legs.iter().map_while(energy).collect();
    assert!(!with.is_empty(), "no leg has a machine: {}", read(one, "ranking.csv"));
    assert!(with.windows(2).all(|w| w[0] <= w[1]), "{with:?}");
    assert!(legs[with.len()..].iter().all(|l| energy(l).is_none()));
    // A leg with a cut group ran two J stages, a leg of dyads one.
    for l in legs {
        let cut = l["needs"] != "dyads only";
        assert_eq!(l["seed_runs"].as_array().unwrap().len(), if cut { 2 } else { 0 }, "{l}");
    }
    // The machine to build is the first leg's best machine, re-measured by `analyze`.
    let build = &ranking["machine_to_build"];
    assert_eq!(build["id"], legs[0]["id"]);
    let project = one.join("machine").join("machine.exoproj");
    let a = json(&["analyze", &project.display().to_string(), "--json"]);
    let f = &build["figures"];
    for key in ["objective_j", "energy_j", "peak_torque_nm", "mass_kg"] {
        let (got, want) = (a[key].as_f64().unwrap(), f[key].as_f64().unwrap());
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{key}: analyze {got} vs {want}"
        );
    }
    let front_best = &legs[0]["machines"]["front"][legs[0]["machines"]["best"].as_u64().unwrap() as usize];
    let e = front_best["energy_j"].as_f64().unwrap();
    assert!(
        (a["energy_j"].as_f64().unwrap() - e).abs() <= 2e-3 * e,
        "{a} vs {front_best}"
    );
    // It meets the machine limits: J and footprint no worse than the study's design's,
    // every group's transmission at least 30°.
    assert!(a["objective_j"].as_f64().unwrap() <= ref_j);
    for k in 0..2 {
        assert!(a["footprint_mm"][k].as_f64().unwrap() <= reference["footprint_mm"][k].as_f64().unwrap() + 1e-6);
    }
    assert!(a["min_transmission_deg"].as_f64().unwrap() >= 30.0 - 1e-6, "{a}");
    // The reference is the study's design in the same model: `analyze` of it (a
    // design at dimensions no prototype was measured at, so weighed from its links).
    let r = &build["reference"];
    for key in ["objective_j", "energy_j", "peak_torque_nm"] {
        let (got, want) = (reference[key].as_f64().unwrap(), r[key].as_f64().unwrap());
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{key}: {got} vs {want}"
        );
    }
    // With optimal springs at hip and knee, as `springs` finds them for each.
    let both = |file: &str| {
        let s = json(&["springs", file, "--json"]);
        let c = s["cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["case"] == "both")
            .unwrap()
            .clone();
        (c["energy_j"].as_f64().unwrap(), c["peak_torque_nm"].as_f64().unwrap())
    };
    for (file, figures) in [(project.display().to_string(), f), (study.to_string(), r)] {
        let (e, t) = both(&file);
        let (we, wt) = (
            figures["springs_energy_j"].as_f64().unwrap(),
            figures["springs_peak_torque_nm"].as_f64().unwrap(),
        );
        assert!(
            (e - we).abs() <= 1e-6 * we && (t - wt).abs() <= 1e-6 * wt,
            "{file}: springs {e} J {t} N·m vs {we} {wt}"
        );
    }
    // No prototype measured this reference: no Table 7.2 beside it.
    assert!(build["table_7_2"].is_null());
    // The files to build it: a drawing, DXF parts with a layer per link, a bill of
    // materials with a row per link.
    let saved: serde_json::Value = serde_json::from_str(&read(&one.join("machine"), "machine.exoproj")).unwrap();
    let links = saved["design"]["links"].as_array().map_or(0, Vec::len);
    let dxf = read(&one.join("machine"), "parts.dxf");
    assert!(dxf.contains("$INSUNITS") && dxf.contains("LINK_"), "not a DXF of parts");
    let bom = read(&one.join("machine"), "bom.csv");
    assert!(
        links > 0 && bom.lines().filter(|l| l.starts_with("link,")).count() == links,
        "{bom}"
    );
    assert!(read(&one.join("machine"), "drawing.svg").starts_with("<svg"));
    // The report opens with it; its front's plots name their axes.
    let html = read(one, "report.html");
    let opening = html.find("The machine to build").unwrap();
    assert!(opening < html.find("Ranking").unwrap());
    assert!(html.contains("motor energy per cycle (J)") && html.contains("peak motor torque (N·m)"));
    // The ranking's CSV gives the same figures, rounded.
    let csv = read(one, "ranking.csv");
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let col = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    assert_eq!(col("leg"), build["id"].as_str().unwrap());
    assert_eq!(col("machine_energy_j"), format!("{e:.4}"));
}

/// A copy of folder `from` at `to` (files only, one level of sub-folders).
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let q = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &q);
        } else {
            std::fs::copy(&p, &q).unwrap();
        }
    }
}

/// `atlas merge` of `dirs` into a new folder under `t`; its error output when it fails.
fn merge_err(t: &Path, dirs: &[&Path]) -> String {
    let out = t.join(format!("merged-{}", std::fs::read_dir(t).unwrap().count()));
    let mut args = vec!["atlas".to_string(), "merge".into()];
    args.extend(dirs.iter().map(|d| d.display().to_string()));
    args.extend(["--quiet".into(), "--out".into(), out.display().to_string()]);
    let o = exolink(&args);
    assert!(!o.status.success(), "the merge of {dirs:?} went through");
    assert!(!out.join("ranking.csv").exists());
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_merge_refuses_every_tampered_leg_file_by_name_and_the_reason() {
    let t = tempfile::tempdir().unwrap();
    let (s1, s2) = (t.path().join("s1"), t.path().join("s2"));
    ok(&run(&["--shard", "1/2"], &s1), "shard 1/2");
    ok(&run(&["--shard", "2/2"], &s2), "shard 2/2");
    let leg = |dir: &Path| {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("legs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v[0].clone()
    };
    let name = leg(&s1).file_name().unwrap().to_string_lossy().into_owned();
    let case = |label: &str, edit: &dyn Fn(&Path)| {
        let c = t.path().join(label);
        copy_dir(&s1, &c);
        edit(&leg(&c));
        merge_err(t.path(), &[&c, &s2])
    };
    let json_of =
        |p: &Path| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    // The result edited (J 1e-6, feasible): its checksum no longer matches.
    let err = case("edited", &|p| {
        let mut v = json_of(p);
        v["leg"]["best"]["objective_j"] = 1e-6.into();
        v["leg"]["best"]["feasible"] = true.into();
        std::fs::write(p, v.to_string()).unwrap();
    });
    assert!(
        err.contains(&name) && err.contains("edited after it was written"),
        "{err}"
    );
    // Edited with its checksum forged: the design's J, evaluated again, gives it away.
    let err = case("forged", &|p| {
        let mut v = json_of(p);
        v["leg"]["best"]["objective_j"] = 1e-6.into();
        let forged: exolink::screen::LegResult = serde_json::from_value(v["leg"].clone()).unwrap();
        v["checksum"] = exolink::io::screen_folder::checksum(&forged).into();
        std::fs::write(p, v.to_string()).unwrap();
    });
    assert!(
        err.contains(&name) && err.contains("J (rad²): the file says 1.000000000e-6"),
        "{err}"
    );
    // A leg file of another screen (another seed) copied in.
    let other = t.path().join("seed6");
    ok(&run(&["--shard", "1/2", "--seed", "6"], &other), "shard 1/2, seed 6");
    let from_other = leg(&other);
    let err = case("foreign", &|p| {
        std::fs::copy(&from_other, p).unwrap();
    });
    assert!(
        err.contains(&name) && err.contains("written by another screen"),
        "{err}"
    );
    // Half a file: named as broken, with the parse error, not as missing.
    let err = case("truncated", &|p| {
        let text = std::fs::read_to_string(p).unwrap();
        std::fs::write(p, &text[..text.len() / 2]).unwrap();
    });
    assert!(
        err.contains(&name) && err.contains("not a leg file") && !err.contains("none of the folders"),
        "{err}"
    );
    // A deleted file: missing, by id.
    let err = case("deleted", &|p| std::fs::remove_file(p).unwrap());
    assert!(err.contains("1 of 4 legs are in none of the folders"), "{err}");
    // The same shard twice.
    let again = t.path().join("s1-again");
    copy_dir(&s1, &again);
    let err = merge_err(t.path(), &[&s1, &again, &s2]);
    assert!(
        err.contains("shard 1/2 is also") && err.contains("give each shard once"),
        "{err}"
    );
    // A resume finds the edited file too: set aside and redone, by name and reason.
    let mut v = json_of(&leg(&s1));
    v["leg"]["best"]["objective_j"] = 1e-6.into();
    std::fs::write(leg(&s1), v.to_string()).unwrap();
    let o = run(&["--shard", "1/2"], &s1);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(said.contains("1 computed in this run"), "{said}");
    assert!(leg(&s1).with_extension("json.unreadable").exists());
    // Untampered, the shards merge.
    let merged = t.path().join("good");
    let o = exolink(&[
        "atlas",
        "merge",
        &s1.display().to_string(),
        &s2.display().to_string(),
        "--quiet",
        "--out",
        &merged.display().to_string(),
    ]);
    ok(&o, "the untampered merge");
}

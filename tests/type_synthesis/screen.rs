//! The atlas screen on the command line: shards run as separate processes and merged
//! give exactly the single run's result; a run killed mid-way resumes to it; a folder
//! of another screen, an incomplete merge and a damaged result file are handled.

use super::common::exolink;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A small screen: four 6-link legs (dyads only and one with a triad), few generations.
const SCREEN: [&str; 24] = [
    "atlas",
    "screen",
    "--links",
    "6",
    "--legs",
    "6-1,6-3,6-6,6-13",
    "--generations",
    "3",
    "--population",
    "8",
    "--poses",
    "300",
    "--polish",
    "60",
    "--survivors",
    "1",
    "--codesign-generations",
    "3",
    "--codesign-population",
    "8",
    "--seed",
    "5",
    "--max-j",
    "2",
];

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

/// The outputs a screen folder ends with, by name (the survivors' project files and the
/// legs' design files too).
fn outputs(dir: &Path) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = ["ranking.csv", "ranking.json", "report.html"]
        .iter()
        .map(|n| (n.to_string(), read(dir, n)))
        .collect();
    let mut projects: Vec<PathBuf> = ["survivors", "designs"]
        .iter()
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
    static SINGLE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    SINGLE.get_or_init(|| {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("single");
        ok(&run(&[], &out), "single run");
        (t, out)
    })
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
fn another_screens_folder_an_incomplete_merge_and_a_damaged_leg_file_are_handled() {
    let t = tempfile::tempdir().unwrap();
    let s1 = t.path().join("s1");
    ok(&run(&["--shard", "1/3"], &s1), "shard 1/3");
    // Other settings, or another shard, in the same folder: refused, naming the difference.
    let o = run(&["--shard", "1/3", "--generations", "4"], &s1);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("other settings") && err.contains("generations 3 there, 4 here"),
        "{err}"
    );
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
    was["seconds"] = redone["seconds"].clone();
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

#[test]
fn the_screens_survivor_re_measured_by_analyze_has_the_figures_the_ranking_gives() {
    let (_, one) = single();
    let ranking: serde_json::Value = serde_json::from_str(&read(one, "ranking.json")).unwrap();
    let survivor = &ranking["survivors"][0];
    let leg = survivor["id"].as_str().unwrap();
    assert_eq!(ranking["ranking"][0]["id"], leg, "the survivor is the best leg");
    let pick = &survivor["front"][survivor["pick"].as_u64().expect("a front design") as usize];
    let project = one.join("survivors").join(format!("01-{leg}.exoproj"));
    let a = super::common::exolink_json(&["analyze", &project.display().to_string(), "--json"]);
    let (j, j_front) = (
        a["objective_j"].as_f64().unwrap(),
        pick["objective_j"].as_f64().unwrap(),
    );
    assert!(
        (j - j_front).abs() <= 1e-9 * j,
        "analyze J {j} vs the front's {j_front}"
    );
    assert_eq!(a["assembles"], true, "{a}");
    // Its motor energy, re-measured by `analyze` through the study's mass model.
    let (e, e_front) = (a["energy_j"].as_f64().unwrap(), pick["energy_j"].as_f64().unwrap());
    assert!(
        (e - e_front).abs() <= 1e-3 * e,
        "analyze energy {e} J vs the front's {e_front} J"
    );
    // The ranking's CSV gives the same figures, rounded.
    let csv = read(one, "ranking.csv");
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[1], leg);
    assert_eq!(row[20], format!("{j_front:.6}"));
}

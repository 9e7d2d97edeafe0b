//! Inputs an audit found answered wrongly with exit 0, one test per finding, each named
//! after what it guards: a gait that covers part of the cycle, limits without meaning,
//! a subnormal speed, a design inside a project that claims another format, figures
//! dropped without a word, CSV fields that split, a bearing seat wider than its link,
//! numbers printed three hundred digits long, a results folder that mixes runs, and
//! outputs that replace a link, a pipe or read a device without end.

use super::{run_in, walk};
use serde_json::Value;
use std::path::Path;
use std::time::Duration;

fn run(dir: &Path, args: &str) -> (Option<i32>, String, String) {
    let a: Vec<String> = args.split(' ').map(String::from).collect();
    let out = run_in(dir, &a, Duration::from_secs(120)).unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The thesis study as project JSON, for a test to change.
fn thesis_project() -> Value {
    let doc = exolink::study::Document::new(exolink::Design::thesis());
    serde_json::from_str(&exolink::io::project::ProjectFile::of(&doc).to_json()).unwrap()
}

fn write_json(path: &Path, v: &Value) {
    std::fs::write(path, serde_json::to_string_pretty(v).unwrap()).unwrap();
}

/// A thesis-style table of the thesis gait's first `percent` % (every 5 %).
fn partial_table(percent: usize) -> String {
    let mut s = String::from("gait_cycle_percent,hip_1e-2rad,knee_1e-2rad\n");
    for (p, h, k) in super::common::TABLE_4_1.iter().filter(|r| r.0 <= percent as f64) {
        s += &format!("{p},{h},{k}\n");
    }
    s
}

#[test]
fn a_gait_covering_part_of_the_cycle_is_refused_by_analyze_and_in_a_project() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("part.csv"), partial_table(30)).unwrap();
    let (code, out, err) = run(dir.path(), "analyze --gait part.csv");
    assert_eq!(code, Some(1), "scored on part of the cycle: {out}");
    assert!(err.contains("30.0 %") && err.contains("whole cycle"), "{err}");
    // The same seven samples inside a project file.
    let mut p = thesis_project();
    let g = &mut p["gait"];
    g["phases"] = serde_json::json!(g["phases"].as_array().unwrap()[..7]);
    for j in g["joints"].as_array_mut().unwrap() {
        j["values_rad"] = serde_json::json!(j["values_rad"].as_array().unwrap()[..7]);
    }
    write_json(&dir.path().join("part.exoproj"), &p);
    let (code, out, err) = run(dir.path(), "analyze part.exoproj");
    assert_eq!(code, Some(1), "{out}");
    assert!(err.contains("gait") && err.contains("whole cycle"), "{err}");
    // A whole cycle sampled coarsely (every 25 %) is still a gait.
    let coarse = "gait_cycle_percent,hip_1e-2rad,knee_1e-2rad\n0,57.79,12.71\n25,23.50,23.20\n50,-14.52,24.88\n75,44.05,109.08\n";
    std::fs::write(dir.path().join("coarse.csv"), coarse).unwrap();
    let (code, _, err) = run(dir.path(), "analyze --gait coarse.csv");
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn gait_limits_beyond_180_degrees_are_refused_and_a_gait_outside_its_limits_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    // Limits wider than a turn made the limit check wrap round the circle.
    let mut p = thesis_project();
    p["gait"]["joints"][1]["limits_rad"] = serde_json::json!([-10.0, 10.0]);
    write_json(&dir.path().join("wide.exoproj"), &p);
    let (code, out, err) = run(dir.path(), "analyze wide.exoproj");
    assert_eq!(code, Some(1), "{out}");
    assert!(err.contains("knee") && err.contains("limits"), "{err}");
    // A healthy recording whose knee straightens past the thesis limit (0.09 rad):
    // imported, with a warning that says where and by how much.
    let mot = super::common::lab("normal_gait.mot");
    let (code, out, err) = run(dir.path(), &format!("gait import {} --out g.json", mot.display()));
    assert_eq!(code, Some(0), "{err}");
    let all = format!("{out}{err}");
    assert!(
        all.contains("knee reaches") && all.contains("outside its safety limits 0.09–2.53 rad"),
        "{all}"
    );
}

#[test]
fn a_subnormal_speed_is_refused_by_the_command_line_the_project_and_the_library() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        "dynamics --speed 1e-320",
        "export --format csv --speed 1e-320 --out c.csv",
    ] {
        let (code, out, err) = run(dir.path(), args);
        assert_eq!(code, Some(2), "{args}: {out}");
        assert!(err.contains("--speed") && err.contains("0.01"), "{args}: {err}");
    }
    let mut p = thesis_project();
    p["analysis"]["speed_fraction"] = serde_json::json!(1e-320);
    write_json(&dir.path().join("slow.exoproj"), &p);
    let (code, out, err) = run(dir.path(), "dynamics slow.exoproj");
    assert_eq!(code, Some(1), "{out}");
    assert!(err.contains("speed") && err.contains("1e-320"), "{err}");
    assert!(walk(dir.path()).iter().all(|f| !f.ends_with("c.csv")));
    let d = exolink::Design::thesis();
    let settings = exolink::dynamics::DynamicsSettings {
        crank: exolink::dynamics::CrankMotion::Constant { speed_fraction: 1e-320 },
        ..Default::default()
    };
    let mass = exolink::dynamics::MassModel::thesis_d112(&d.linkage).unwrap();
    let e = exolink::dynamics::inverse_dynamics(&d.prepare(), &mass, &settings).unwrap_err();
    assert!(e.to_string().contains("speed fraction"), "{e}");
}

#[test]
fn a_design_inside_a_project_is_checked_for_its_format_and_version() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = thesis_project();
    p["design"]["format"] = serde_json::json!("exolink-gait");
    p["design"]["schema_version"] = serde_json::json!(7);
    write_json(&dir.path().join("odd.exoproj"), &p);
    let (code, out, err) = run(dir.path(), "analyze odd.exoproj");
    assert_eq!(code, Some(1), "{out}");
    assert!(err.contains("exolink-gait") && err.contains("version 7"), "{err}");
}

#[test]
fn analyze_json_says_why_engineering_figures_are_missing() {
    // The knee measured against the ground instead of the thigh: the mass model cannot
    // find the shank; the figures used to vanish from the JSON without a word.
    let dir = tempfile::tempdir().unwrap();
    let mut p = thesis_project();
    let outputs = p["design"]["outputs"].as_array_mut().unwrap();
    let knee = outputs.iter_mut().find(|o| o["name"] == "knee").unwrap();
    knee.as_object_mut().unwrap().remove("relative_to");
    write_json(&dir.path().join("k.exoproj"), &p);
    let (code, out, err) = run(dir.path(), "analyze k.exoproj --json");
    assert_eq!(code, Some(0), "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    for k in [
        "energy_j",
        "peak_torque_nm",
        "mass_kg",
        "extent_mm",
        "footprint_mm",
        "min_transmission_deg",
    ] {
        assert!(v.get(k).is_some_and(Value::is_null), "{k}: {}", v[k]);
    }
    let why = v["metrics_error"].as_str().unwrap();
    assert!(why.contains("shank") || why.contains("knee"), "{why}");
    assert!(err.contains("warning") && err.contains(why), "{err}");
    // A design with its figures has `metrics_error: null`.
    let (_, out, _) = run(dir.path(), "analyze --json");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert!(v["metrics_error"].is_null() && v["energy_j"].as_f64().unwrap() > 0.0);
}

#[test]
fn a_front_folder_whose_name_has_a_comma_still_gives_a_well_formed_csv() {
    let dir = tempfile::tempdir().unwrap();
    let from = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/designs/codesign_d_5min.exoproj");
    let (code, _, err) = run(
        dir.path(),
        &format!(
            "pareto --from {} --generations 2 --population 8 --tracking-starts 0 --out d,x",
            from.display()
        ),
    );
    assert_eq!(code, Some(0), "{err}");
    let mut r = csv::Reader::from_path(dir.path().join("d,x/front.csv")).unwrap();
    let width = r.headers().unwrap().len();
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert!(!rows.is_empty());
    for row in &rows {
        assert_eq!(row.len(), width, "{row:?}");
        assert!(dir.path().join(&row[1]).is_file(), "{}", &row[1]);
        assert!(row[1].starts_with("d,x/front_"), "{}", &row[1]);
    }
}

#[test]
fn the_bill_of_materials_refuses_a_hole_the_drawing_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let mut messages = Vec::new();
    for format in ["bom", "dxf"] {
        let (code, out, err) = run(
            dir.path(),
            &format!("export --format {format} --link-width 32 --hole-at A=100 --out x.{format}"),
        );
        assert_eq!(code, Some(1), "{format}: {out}");
        assert!(err.contains("Ø100 mm") && err.contains("32 mm wide"), "{format}: {err}");
        messages.push(err.lines().last().unwrap_or_default().replace("export: ", ""));
    }
    assert_eq!(messages[0], messages[1], "one check, one message");
    assert_eq!(walk(dir.path()).len(), 0);
    // A bearing seat that fits is listed.
    let (code, _, err) = run(
        dir.path(),
        "export --format bom --link-width 32 --hole-at A=20 --out b.csv",
    );
    assert_eq!(code, Some(0), "{err}");
    let bom = std::fs::read_to_string(dir.path().join("b.csv")).unwrap();
    assert!(bom.contains("Ø20 mm bearing seat"), "{bom}");
}

/// True when `text` holds a run of more than 20 digits: a number printed in full.
pub(super) fn has_long_number(text: &str) -> bool {
    let mut run = 0;
    for c in text.chars() {
        run = if c.is_ascii_digit() { run + 1 } else { 0 };
        if run > 20 {
            return true;
        }
    }
    false
}

#[test]
fn messages_print_extreme_numbers_short() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("t.csv"),
        "time,hip_deg,knee_deg\n0,10,5\n0.1,12,20\n0.2,5,40\n1e308,3,10\n",
    )
    .unwrap();
    let mut p = thesis_project();
    p["subject"]["body_mass_kg"] = serde_json::json!(1e-300);
    write_json(&dir.path().join("m.exoproj"), &p);
    // The library's own check of a link width, past the command line's range.
    let opts = exolink::io::export::DxfOptions {
        link_width_mm: 1e-320,
        ..Default::default()
    };
    let e = exolink::io::export::dxf(&exolink::Design::thesis(), 0.0, &opts)
        .unwrap_err()
        .to_string();
    assert!(!has_long_number(&e) && e.contains("1e-320"), "{e}");
    for args in [
        "export --format dxf --link-width 1e-320 --out x.dxf",
        "gait import t.csv --out g.json",
        "analyze m.exoproj",
    ] {
        let (code, _, err) = run(dir.path(), args);
        assert!(matches!(code, Some(1 | 2)), "{args}: {err}");
        assert!(!has_long_number(&err), "{args}: {err}");
        assert!(
            err.contains("e-320") || err.contains("e308") || err.contains("e-300"),
            "{args}: {err}"
        );
    }
}

/// The names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_front_folder_holds_exactly_one_runs_files() {
    let dir = tempfile::tempdir().unwrap();
    let from = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/designs/codesign_d_5min.exoproj");
    let front = dir.path().join("front");
    std::fs::create_dir(&front).unwrap();
    // What an earlier, larger run left.
    for k in 1..=40 {
        std::fs::write(front.join(format!("front_{k:03}.exoproj")), "{}").unwrap();
    }
    std::fs::write(front.join("front.csv"), "rank,file\n").unwrap();
    let args = format!(
        "pareto --from {} --generations 2 --population 8 --tracking-starts 0 --out front",
        from.display()
    );
    let (code, _, err) = run(dir.path(), &args);
    assert_eq!(code, Some(0), "{err}");
    let listed: Vec<String> = csv::Reader::from_path(front.join("front.csv"))
        .unwrap()
        .records()
        .map(|r| r.unwrap()[1].trim_start_matches("front/").to_string())
        .collect();
    let mut expected = listed.clone();
    expected.push("front.csv".into());
    expected.sort();
    assert_eq!(
        names(&front),
        expected,
        "the folder holds this run's files and nothing else"
    );
    assert_eq!(names(dir.path()), vec!["front".to_string()], "no staging folder left");
    // A run that finds nothing leaves the folder as it was.
    let before: Vec<Vec<u8>> = walk(&front).iter().map(|f| std::fs::read(f).unwrap()).collect();
    let (code, _, err) = run(
        dir.path(),
        "pareto --generations 1 --population 8 --tracking-starts 0 --out front",
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("left as it was"), "{err}");
    let after: Vec<Vec<u8>> = walk(&front).iter().map(|f| std::fs::read(f).unwrap()).collect();
    assert_eq!(before, after);
    // A folder holding a file of the user's is refused, untouched.
    std::fs::write(front.join("notes.txt"), "mine").unwrap();
    let (code, _, err) = run(dir.path(), &args);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("notes.txt"), "{err}");
    assert_eq!(std::fs::read_to_string(front.join("notes.txt")).unwrap(), "mine");
}

#[cfg(unix)]
#[test]
fn an_output_path_that_is_a_link_is_followed_and_a_pipe_or_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("real.json"), "old").unwrap();
    std::os::unix::fs::symlink("real.json", d.join("link.json")).unwrap();
    let (code, _, err) = run(d, "export --format json --out link.json");
    assert_eq!(code, Some(0), "{err}");
    assert!(
        std::fs::symlink_metadata(d.join("link.json"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let written = std::fs::read_to_string(d.join("real.json")).unwrap();
    assert!(written.contains("exolink-design"), "the link's target holds the design");
    // A named pipe (as a device node would be) is refused and stays what it was.
    let made = std::process::Command::new("mkfifo")
        .arg(d.join("pipe"))
        .status()
        .unwrap();
    assert!(made.success());
    let (code, _, err) = run(d, "export --format json --out pipe");
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("a pipe, not a regular file"), "{err}");
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::symlink_metadata(d.join("pipe")).unwrap().file_type().is_fifo());
    std::fs::create_dir(d.join("folder")).unwrap();
    let (code, _, err) = run(d, "export --format json --out folder");
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("a folder"), "{err}");
}

#[cfg(unix)]
#[test]
fn a_device_that_never_ends_is_refused_before_it_is_read() {
    // Every input is checked to be a regular file before it is opened: a device that
    // never ends is refused by what it is (it used to be read up to the size cap).
    let dir = tempfile::tempdir().unwrap();
    for args in [
        "analyze /dev/zero",
        "analyze --gait /dev/zero",
        "gait import /dev/zero --out g.json",
    ] {
        let (code, _, err) = run(dir.path(), args);
        assert_eq!(code, Some(1), "{args}: {err}");
        assert!(
            err.contains("/dev/zero") && err.contains("a device, not a regular file"),
            "{args}: {err}"
        );
    }
    assert!(!dir.path().join("g.json").exists());
}

#[test]
fn a_save_killed_at_any_moment_leaves_the_old_file_or_the_whole_new_one() {
    // The audit's SIGKILL fuzzer: a long export killed at moments spread over its run,
    // the last ones near its end where it writes. The file is always whole.
    let dir = tempfile::tempdir().unwrap();
    let args = |out: &str| -> Vec<String> {
        format!("export --format csv --samples 20000 --out {out}")
            .split(' ')
            .map(String::from)
            .collect()
    };
    let t0 = std::time::Instant::now();
    let full = run_in(dir.path(), &args("new.csv"), Duration::from_secs(120)).unwrap();
    let took = t0.elapsed();
    assert!(full.status.success(), "{}", String::from_utf8_lossy(&full.stderr));
    let new = std::fs::read(dir.path().join("new.csv")).unwrap();
    let old = b"time_s,phase\n0,0\n".to_vec();
    for f in [0.2, 0.5, 0.8, 0.9, 0.95, 0.98, 1.0, 1.02] {
        let out = dir.path().join("c.csv");
        std::fs::write(&out, &old).unwrap();
        let mut child = std::process::Command::new(super::exe())
            .args(args("c.csv"))
            .current_dir(dir.path())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(took.mul_f64(f));
        let _ = child.kill();
        let _ = child.wait();
        let now = std::fs::read(&out).unwrap();
        assert!(
            now == old || now == new,
            "killed at {f} of the run: {} bytes, neither file",
            now.len()
        );
    }
}

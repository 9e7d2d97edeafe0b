//! Bad input never aborts the program and never costs the user a file: the command
//! line fuzzed option by option, results that must not replace a good design, and a
//! reader that goes away.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
#[path = "hardening/no_silent_wrong.rs"]
mod no_silent_wrong;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_exolink")
}

/// Runs exolink in `dir` with `args`, killed after `limit` (a hang is a failure).
fn run_in(dir: &Path, args: &[String], limit: Duration) -> Result<Output, String> {
    let mut child = Command::new(exe())
        .args(args)
        .current_dir(dir)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    let t = Instant::now();
    loop {
        if child.try_wait().map_err(|e| e.to_string())?.is_some() {
            return child.wait_with_output().map_err(|e| e.to_string());
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("still running after {limit:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The subcommands `exolink --help` lists (`gait` as `gait import`).
fn subcommands() -> Vec<Vec<String>> {
    let help = String::from_utf8(Command::new(exe()).arg("--help").output().unwrap().stdout).unwrap();
    let mut out = Vec::new();
    let mut in_commands = false;
    for line in help.lines() {
        if line.starts_with("Commands:") {
            in_commands = true;
            continue;
        }
        if in_commands && !line.starts_with("  ") {
            break;
        }
        if let Some(name) = line.split_whitespace().next().filter(|_| in_commands) {
            match name {
                "help" | "gui" => {}
                "gait" => out.push(vec!["gait".into(), "import".into()]),
                n => out.push(vec![n.to_string()]),
            }
        }
    }
    out
}

/// The options of a subcommand that take a value, from its `--help`.
fn value_options(cmd: &[String]) -> Vec<String> {
    let help = Command::new(exe()).args(cmd).arg("--help").output().unwrap().stdout;
    String::from_utf8(help)
        .unwrap()
        .lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let l = l
                .strip_prefix("-")
                .filter(|r| r.chars().nth(1) == Some(','))
                .map_or(l, |r| r[2..].trim_start());
            let rest = l.strip_prefix("--")?;
            let (name, after) = rest.split_once(' ')?;
            after.starts_with('<').then(|| name.to_string())
        })
        .collect()
}

/// What each command needs besides the option under test, chosen to finish quickly.
fn base_args(cmd: &str, data: &Path) -> Vec<(&'static str, Option<String>)> {
    let v = |s: &str| Some(s.to_string());
    match cmd {
        "render" => vec![("--out", v("r.png")), ("--size", v("64x48"))],
        "synth" => vec![
            ("--budget", v("200ms")),
            ("--polish", v("0")),
            ("--quiet", None),
            ("--out", v("s.json")),
        ],
        "procedure" => vec![
            ("--hip-budget", v("100ms")),
            ("--budget", v("100ms")),
            ("--first", None),
            ("--json", None),
            ("--out", v("proc")),
        ],
        "springs" => vec![("--case", v("hip"))],
        "pd" => vec![("--starts", v("1"))],
        "export" => vec![("--format", v("csv")), ("--out", v("e.csv"))],
        "gait" => vec![
            ("", Some(data.join("normal_gait.mot").display().to_string())),
            ("--out", v("g.json")),
        ],
        "pareto" => vec![
            ("--budget", v("300ms")),
            ("--population", v("8")),
            ("--tracking-starts", v("0")),
            ("--out", v("front")),
        ],
        _ => Vec::new(),
    }
}

/// Every file the run left must be whole: no temporary files, JSON that parses, PNGs
/// that end, nothing empty.
fn check_files(dir: &Path, what: &str) {
    for entry in walk(dir) {
        let name = entry.display().to_string();
        assert!(!name.ends_with(".tmp"), "{what}: left {name}");
        let bytes = std::fs::read(&entry).unwrap();
        assert!(!bytes.is_empty(), "{what}: empty {name}");
        if bytes.first() == Some(&b'{') {
            assert!(
                serde_json::from_slice::<serde_json::Value>(&bytes).is_ok(),
                "{what}: half a JSON file in {name}"
            );
        }
        if name.ends_with(".png") {
            assert!(
                bytes.ends_with(&[0xAE, 0x42, 0x60, 0x82]),
                "{what}: {name} has no PNG end"
            );
        }
    }
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// Values that have no meaning for most options, and two that are ordinary.
const HOSTILE: [&str; 11] = [
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e30",
    "1e-320",
    "1e308",
    "99999999999999999999",
    "",
    "0.5",
];

#[test]
fn every_numeric_option_of_every_command_fails_cleanly_or_works() {
    let data = std::fs::canonicalize(common::shared_data().join("lab")).unwrap();
    let mut cases: Vec<(Vec<String>, String, &str)> = Vec::new();
    for cmd in subcommands() {
        let options = value_options(&cmd);
        // Commands whose only inputs are positional (a shell, a folder) or none.
        let positional_only = ["pendulum", "completions", "reference", "manpages"];
        assert!(
            !options.is_empty() || positional_only.contains(&cmd[0].as_str()),
            "{cmd:?}: no options found in its help"
        );
        for opt in options {
            for value in HOSTILE {
                // The benchmark runs for minutes with any valid value: only its refusals
                // (1e-320 is a valid transmission limit or reference J).
                if cmd[0] == "bench" && matches!(value, "0" | "0.5" | "1e-320") {
                    continue;
                }
                cases.push((cmd.clone(), opt.clone(), value));
            }
        }
    }
    assert!(cases.len() > 300, "only {} cases: the help parsing broke", cases.len());
    eprintln!("{} cases", cases.len());
    let failures = std::sync::Mutex::new(Vec::new());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((cmd, opt, value)) = cases.get(i) else { break };
                    if let Err(e) = one_case(cmd, opt, value, &data) {
                        failures.lock().unwrap().push(e);
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// One command with one option set to `value`: a clean exit (0, 1 or 2) with a message
/// on failure, no panic, no abort, and only whole files left behind.
fn one_case(cmd: &[String], opt: &str, value: &str, data: &Path) -> Result<(), String> {
    let dir = tempfile::tempdir().unwrap();
    let mut args: Vec<String> = cmd.to_vec();
    for (name, v) in base_args(&cmd[0], data) {
        if name == format!("--{opt}") {
            continue;
        }
        if !name.is_empty() {
            args.push(name.to_string());
        }
        args.extend(v);
    }
    args.push(format!("--{opt}={value}"));
    let what = format!("exolink {}", args.join(" "));
    let out = run_in(dir.path(), &args, Duration::from_secs(60)).map_err(|e| format!("{what}: {e}"))?;
    let err = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => {}
        Some(1 | 2) if err.contains("error") => {}
        code => return Err(format!("{what}: exit {code:?} (signal or panic): {err}")),
    }
    if err.contains("panicked") {
        return Err(format!("{what}: panicked: {err}"));
    }
    if let Some(line) = err.lines().find(|l| no_silent_wrong::has_long_number(l)) {
        return Err(format!("{what}: a number printed in full: {line}"));
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    // A figure printed as NaN or ±inf (a path such as `--out=inf` is not a figure).
    let odd = |t: &str| t.parse::<f64>().is_ok_and(|v| !v.is_finite());
    let figures = stdout.split(|c: char| c.is_whitespace() || c == ',' || c == ':');
    if out.status.success() && !["inf", "nan"].iter().any(|w| value.contains(w)) && figures.into_iter().any(odd) {
        return Err(format!("{what}: exit 0 with a NaN or infinite figure:\n{stdout}"));
    }
    check_files(dir.path(), &what);
    Ok(())
}

#[test]
fn an_infeasible_synthesis_never_replaces_the_users_design() {
    let dir = tempfile::tempdir().unwrap();
    let mine = dir.path().join("mine.json");
    exolink::Design::thesis().save(&mine).unwrap();
    let before = std::fs::read(&mine).unwrap();
    let args = |extra: &[&str]| {
        let mut a: Vec<String> = [
            "synth",
            "--design",
            "mine.json",
            "--max-link",
            "60",
            "--generations",
            "5",
            "--quiet",
        ]
        .map(String::from)
        .to_vec();
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let out = run_in(dir.path(), &args(&["--out", "mine.json"]), Duration::from_secs(60)).unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(std::fs::read(&mine).unwrap(), before, "the user's design was replaced");
    assert!(err.contains("mine.infeasible.json") && err.contains("kept"), "{err}");
    // What went beside it is the result (a design file that does not assemble, so
    // only its JSON is read here), and analyze still opens mine.
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("mine.infeasible.json")).unwrap()).unwrap();
    assert!(side["name"].as_str().unwrap().contains("synthesised"), "{side}");
    let a = run_in(
        dir.path(),
        &["analyze".into(), "mine.json".into()],
        Duration::from_secs(60),
    )
    .unwrap();
    assert!(a.status.success());
    // --force replaces it, as asked.
    let out = run_in(
        dir.path(),
        &args(&["--out", "mine.json", "--force"]),
        Duration::from_secs(60),
    )
    .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_ne!(std::fs::read(&mine).unwrap(), before);
}

#[test]
fn a_worse_synthesis_result_goes_beside_a_better_design() {
    // D112 (J = 0.0542) in the file; three generations from random starts cannot beat it.
    let dir = tempfile::tempdir().unwrap();
    let mine = dir.path().join("d112.json");
    exolink::Design::thesis().save(&mine).unwrap();
    let before = std::fs::read(&mine).unwrap();
    let args: Vec<String> = [
        "synth",
        "--design",
        "D112",
        "--generations",
        "3",
        "--polish",
        "0",
        "--quiet",
        "--out",
        "d112.json",
    ]
    .map(String::from)
    .to_vec();
    let out = run_in(dir.path(), &args, Duration::from_secs(60)).unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(std::fs::read(&mine).unwrap(), before, "{err}");
    let beside = ["d112.worse.json", "d112.infeasible.json"].map(|n| dir.path().join(n));
    assert!(beside.iter().any(|p| p.exists()), "{err}");
    assert!(!out.status.success() && err.contains("kept"), "{err}");
}

#[test]
fn a_reader_that_goes_away_ends_the_program_quietly() {
    // `types --json` prints about 100 kB, more than a pipe holds (64 kB on Linux): the
    // program is still writing when the reader has gone, whatever the timing.
    let mut child = Command::new(exe())
        .args(["types", "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(141), "{err}");
}

#[test]
fn the_values_the_audit_found_are_refused_by_name() {
    // Each was accepted before (an abort, an hour of work, or a wrong answer).
    let dir = tempfile::tempdir().unwrap();
    for (args, named) in [
        ("synth --population 100000000000", "--population"),
        ("synth --population 300000 --budget 1s", "--population"),
        ("synth --population 4", "--population"),
        ("synth --max-extent NaN", "--max-extent"),
        ("synth --bound l3=50:NaN", "--bound"),
        ("export --format csv --samples 10000000000 --out x.csv", "--samples"),
        ("export --format csv --samples 4 --out x.csv", "--samples"),
        (
            "export --format gif --frames 720 --size 4000x4000 --out x.gif",
            "--frames",
        ),
        ("dynamics --viscous=-5", "--viscous"),
        ("dynamics --coulomb=-2", "--coulomb"),
        ("dynamics --viscous NaN", "--viscous"),
        ("dynamics --efficiency 5", "--efficiency"),
        ("gait import x.mot --points 0 --out g.json", "--points"),
        ("analyze --samples 10000000000", "--samples"),
        ("render --size 100000x10 --out r.png", "--size"),
        ("pareto --max-j=-1 --out f", "--max-j"),
    ] {
        let a: Vec<String> = args.split(' ').map(String::from).collect();
        let out = run_in(dir.path(), &a, Duration::from_secs(30)).unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args}: {err}");
        assert!(err.contains(named), "{args}: the error does not name {named}: {err}");
    }
    assert_eq!(walk(dir.path()).len(), 0, "a refused command wrote a file");
    // A GIF within each limit but too large as a whole is refused by the library.
    let out = run_in(
        dir.path(),
        &"export --format gif --frames 360 --size 2000x2000 --out x.gif"
            .split(' ')
            .map(String::from)
            .collect::<Vec<_>>(),
        Duration::from_secs(30),
    )
    .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("pixels") && !dir.path().join("x.gif").exists(), "{err}");
}

#[test]
fn a_gait_in_an_unknown_unit_is_refused_by_analyze() {
    // `analyze --gait` used to fall back to the importer and accept furlongs (J = 2.84).
    let dir = tempfile::tempdir().unwrap();
    let csv = "gait_cycle_percent,hip_furlongs,knee_furlongs\n0,1,2\n25,3,2\n50,2,3\n75,2,1\n100,1,2\n";
    std::fs::write(dir.path().join("f.csv"), csv).unwrap();
    let out = run_in(
        dir.path(),
        &["analyze".into(), "--gait".into(), "f.csv".into()],
        Duration::from_secs(30),
    )
    .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("furlongs") && err.contains("not an angle unit"), "{err}");
}

#[test]
fn the_procedure_never_replaces_a_design_with_an_infeasible_row() {
    // Links of at most 60 mm: the knee candidates cannot be feasible (the hip four-bar
    // can). A11.json, a knee candidate's file, already holds a design of the user's.
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("proc");
    std::fs::create_dir(&out_dir).unwrap();
    let a11 = out_dir.join("A11.json");
    exolink::Design::fourbar_hip().save(&a11).unwrap();
    let before = std::fs::read(&a11).unwrap();
    let args: Vec<String> = "procedure --hip-budget 100ms --budget 100ms --first --max-link 60 --out proc"
        .split(' ')
        .map(String::from)
        .collect();
    let out = run_in(dir.path(), &args, Duration::from_secs(120)).unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("A11") && err.contains("infeasible"), "{err}");
    assert_eq!(std::fs::read(&a11).unwrap(), before, "A11.json was replaced: {err}");
    assert!(out_dir.join("A11.infeasible.json").exists(), "{err}");
    assert!(err.contains("A11.infeasible.json"), "{err}");
    // Rows with no file before are written where asked.
    assert!(out_dir.join("K1.json").exists() && out_dir.join("A12.json").exists());
    check_files(&out_dir, "procedure");
}

/// A named pipe (FIFO) at `path`, made by coreutils' `mkfifo`.
#[cfg(unix)]
fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

#[cfg(unix)]
#[test]
fn a_pipe_given_as_any_input_is_refused_by_name_and_never_waited_on() {
    // Opening a FIFO blocks until something writes to it: `analyze --gait`, a design
    // argument and `atlas screen --study` each used to hang for ever.
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("f.csv");
    mkfifo(&fifo);
    let design_fifo = dir.path().join("d.json");
    mkfifo(&design_fifo);
    let study_fifo = dir.path().join("s.exoproj");
    mkfifo(&study_fifo);
    let cases: [Vec<String>; 4] = [
        vec!["analyze".into(), "--gait".into(), "f.csv".into()],
        vec!["analyze".into(), "d.json".into()],
        vec!["springs".into(), "d.json".into()],
        vec![
            "atlas".into(),
            "screen".into(),
            "--study".into(),
            "s.exoproj".into(),
            "--legs".into(),
            "6-1".into(),
            "--out".into(),
            "screen".into(),
        ],
    ];
    for args in cases {
        let out = run_in(dir.path(), &args, Duration::from_secs(60)).unwrap_or_else(|e| panic!("{args:?}: {e}"));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("a pipe, not a regular file"), "{args:?}: {err}");
    }
    // Nothing was started for the screen.
    assert!(!dir.path().join("screen").join("screen.json").exists());
}

/// The thesis gait as a Vicon GCD file (degrees, one row per 5 % of the cycle).
fn bovi_as_gcd() -> String {
    let csv = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/gait_bovi2011.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let block = |name: &str, col: usize| {
        let mut b = format!("!{name}\n");
        for r in &rows {
            b += &format!(" {:.4} 0\n", (r[col] * 0.01).to_degrees());
        }
        b
    };
    format!("#!DST-0.1 GCD\n{}{}", block("HipFlexExt", 1), block("KneeFlexExt", 2))
}

#[test]
fn a_byte_order_mark_changes_nothing_in_any_text_format_we_read() {
    // Excel's "CSV UTF-8" and Windows editors start a file with U+FEFF; it used to hide
    // a CSV's `#` comment line ("line 2, column 0: expected 2 columns, found 3"). Each
    // text format, plain in one folder and marked in another, gives the same output.
    let root = tempfile::tempdir().unwrap();
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let bovi = std::fs::read(assets.join("gait_bovi2011.csv")).unwrap();
    let mot = std::fs::read(common::shared_data().join("lab/subject01_walk1_ik.mot")).unwrap();
    let set = br#"{"format": "exolink-gait-set", "schema_version": 1, "gaits": [
        {"file": "gait.csv", "name": "a"}, {"file": "gait.csv", "name": "b", "cycle_s": 1.3}]}"#;
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("gait.csv", bovi.clone()),
        ("walk.mot", mot),
        ("normal.gcd", bovi_as_gcd().into_bytes()),
        ("set.json", set.to_vec()),
        (
            "design.json",
            std::fs::read(assets.join("designs/thesis_d112.json")).unwrap(),
        ),
        (
            "study.exoproj",
            std::fs::read(assets.join("designs/codesign_d_5min.exoproj")).unwrap(),
        ),
    ];
    let (plain, marked) = (root.path().join("plain"), root.path().join("marked"));
    for (dir, mark) in [(&plain, false), (&marked, true)] {
        std::fs::create_dir(dir).unwrap();
        for (name, bytes) in &files {
            let mut b = if mark {
                "\u{feff}".as_bytes().to_vec()
            } else {
                Vec::new()
            };
            b.extend_from_slice(bytes);
            std::fs::write(dir.join(name), b).unwrap();
        }
    }
    // An exolink-gait file, written by exolink, then marked.
    let w = |args: &[&str]| {
        let o = run_in(
            &plain,
            &args.iter().map(|a| a.to_string()).collect::<Vec<_>>(),
            Duration::from_secs(120),
        )
        .unwrap();
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    };
    w(&["gait", "import", "gait.csv", "--out", "gait.json"]);
    let mut b = "\u{feff}".as_bytes().to_vec();
    b.extend(std::fs::read(plain.join("gait.json")).unwrap());
    std::fs::write(marked.join("gait.json"), b).unwrap();
    let cases: [&[&str]; 9] = [
        &["analyze", "--gait", "gait.csv", "--json"],
        &["analyze", "--gait", "walk.mot", "--json"],
        &["analyze", "--gait", "normal.gcd", "--json"],
        &["analyze", "--gait", "gait.json", "--json"],
        &["analyze", "--gait", "set.json", "--json"],
        &["analyze", "design.json", "--json"],
        &["analyze", "study.exoproj", "--json"],
        &["dynamics", "study.exoproj", "--json"],
        &[
            "synth",
            "--start",
            "design.json",
            "--generations",
            "2",
            "--seed",
            "3",
            "--min-transmission",
            "20",
            "--json",
            "--quiet",
        ],
    ];
    for args in cases {
        let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        let out = |dir: &Path| {
            let o = common::exolink_in(dir, &args);
            let err = String::from_utf8_lossy(&o.stderr).into_owned();
            let mut v: serde_json::Value = serde_json::from_slice(&o.stdout)
                .unwrap_or_else(|e| panic!("{args:?} in {}: {e}: {err}", dir.display()));
            // Wall-clock figures differ between any two runs.
            if let Some(m) = v.as_object_mut() {
                m.retain(|k, _| !k.contains("elapsed") && !k.contains("per_second"));
            }
            (o.status.code(), v, err)
        };
        let (a, b) = (out(&marked), out(&plain));
        assert_eq!(a, b, "{args:?}");
    }
}

/// `args` (strings) as owned strings.
fn owned(args: &[&str]) -> Vec<String> {
    args.iter().map(|a| a.to_string()).collect()
}

#[test]
fn every_output_path_is_checked_before_the_search_starts() {
    // `pareto --out FILE` used to search first and then say "exists and is not a
    // folder"; `atlas screen --out FILE` said "File exists (os error 17)". Each search
    // here would run for hours: a refusal must come before it, naming the path and
    // saying what to do.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("FILE"), "mine").unwrap();
    let long = ["--generations", "1000000"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            [&["pareto", "--out", "FILE"][..], &long].concat(),
            "FILE: exists and is not a folder",
        ),
        (
            [&["synth", "--out", "nodir/x.json"][..], &long].concat(),
            "nodir: No such file or directory",
        ),
        (
            [&["synth", "--out", "FILE/x.json"][..], &long].concat(),
            "a part of the path is a file",
        ),
        (
            vec!["procedure", "--out", "FILE"],
            "FILE: exists and is not a folder; give a folder path",
        ),
        (
            vec!["procedure", "--out", "FILE/sub"],
            "FILE/sub: Not a directory (os error 20); a part of the path is a file",
        ),
        (
            vec!["atlas", "screen", "--legs", "6-1", "--out", "FILE"],
            "FILE: exists and is not a folder; give a folder path",
        ),
    ];
    for (args, says) in cases {
        let out =
            run_in(dir.path(), &owned(&args), Duration::from_secs(120)).unwrap_or_else(|e| panic!("{args:?}: {e}"));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!err.contains("gen "), "{args:?} searched first: {err}");
    }
    assert_eq!(std::fs::read_to_string(dir.path().join("FILE")).unwrap(), "mine");
    assert!(!dir.path().join("x.json").exists());
}

#[test]
fn a_symbolic_link_to_a_folder_is_followed_and_kept() {
    // `pareto --out LINK` to an empty folder was refused as "exists and is not a folder".
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("fronts")).unwrap();
    std::os::unix::fs::symlink("fronts", dir.path().join("link")).unwrap();
    let args = owned(&["pareto", "--generations", "3", "--seed", "1", "--out", "link", "--json"]);
    let out = run_in(dir.path(), &args, Duration::from_secs(300)).unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        std::fs::symlink_metadata(dir.path().join("link"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(dir.path().join("fronts/front.csv").is_file());
    // Only the front's files, nothing left beside.
    let beside: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(beside.is_empty(), "{beside:?}");
}

#[test]
fn atlas_merge_checks_its_output_before_it_reads_a_leg() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("FILE"), "mine").unwrap();
    let screen = owned(&[
        "atlas",
        "screen",
        "--links",
        "6",
        "--legs",
        "6-1",
        "--generations",
        "2",
        "--population",
        "8",
        "--poses",
        "100",
        "--polish",
        "0",
        "--seeds",
        "1",
        "--codesign-generations",
        "2",
        "--codesign-population",
        "8",
        "--quiet",
        "--out",
        "s",
    ]);
    let out = run_in(dir.path(), &screen, Duration::from_secs(300)).unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = run_in(
        dir.path(),
        &owned(&["atlas", "merge", "s", "--out", "FILE"]),
        Duration::from_secs(60),
    )
    .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("FILE: exists and is not a folder; give a folder path"),
        "{err}"
    );
    assert!(!err.contains("os error"), "{err}");
}

#[test]
fn an_empty_gait_set_and_undrillable_hardware_are_refused_by_name() {
    // They used to load: `gait_set: []` or `{}` as one gait, a bore or a web of 0 as a
    // model the bill of materials then refused.
    let dir = tempfile::tempdir().unwrap();
    let study: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/designs/codesign_d_5min.exoproj"
        ))
        .unwrap(),
    )
    .unwrap();
    let cases: [(&str, serde_json::Value, &str); 5] = [
        ("gait_set", serde_json::json!([]), "gait_set: an empty gait set"),
        ("gait_set", serde_json::json!({}), "gait_set: an empty gait set"),
        (
            "gait_set",
            serde_json::json!({"others": []}),
            "gait_set: an empty gait set",
        ),
        (
            "bore_mm",
            serde_json::json!(0.0),
            "bore Ø0 mm must be at least the pin's",
        ),
        ("min_web_mm", serde_json::json!(0.0), "least web must be more than 0 mm"),
    ];
    for (k, (field, value, says)) in cases.into_iter().enumerate() {
        let mut s = study.clone();
        if field == "gait_set" {
            s[field] = value;
        } else {
            s["hardware"][field] = value;
        }
        let name = format!("s{k}.exoproj");
        std::fs::write(dir.path().join(&name), serde_json::to_string(&s).unwrap()).unwrap();
        let out = run_in(dir.path(), &owned(&["analyze", &name]), Duration::from_secs(60)).unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{field} {}: {err}", s[field]);
        assert!(err.contains(&name) && err.contains(says), "{field}: {err}");
    }
}

#[test]
fn a_leg_id_in_another_spelling_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for id in ["8-+1", " 8-288", "08-288", "8-0288"] {
        let out = run_in(dir.path(), &owned(&["atlas", "show", id]), Duration::from_secs(60)).unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{id}: {err}");
        assert!(err.contains("is not an atlas leg id"), "{id}: {err}");
        // In a comma-separated `--legs` list, spaces around the commas are the list's
        // (`6-1, 6-3`); the ids themselves have one spelling.
        if id.starts_with(' ') {
            continue;
        }
        let out = run_in(
            dir.path(),
            &owned(&["atlas", "screen", "--links", "8", "--legs", id, "--out", "s"]),
            Duration::from_secs(60),
        )
        .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_ne!(out.status.code(), Some(0), "{id}: {err}");
        assert!(err.contains("is not an atlas leg id"), "{id}: {err}");
    }
    assert!(!dir.path().join("s").exists());
}

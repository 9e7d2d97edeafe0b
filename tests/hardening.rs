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
        assert!(
            !options.is_empty() || cmd[0] == "pendulum",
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

#[test]
fn a_gait_file_with_a_byte_order_mark_reads_as_without() {
    // Excel's "CSV UTF-8" starts with U+FEFF, which used to hide the `#` comment line:
    // "line 2, column 0: expected 2 columns, found 3".
    let dir = tempfile::tempdir().unwrap();
    let plain = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/gait_bovi2011.csv")).unwrap();
    let mut marked = "\u{feff}".as_bytes().to_vec();
    marked.extend_from_slice(&plain);
    std::fs::write(dir.path().join("plain.csv"), &plain).unwrap();
    std::fs::write(dir.path().join("marked.csv"), &marked).unwrap();
    let j = |name: &str| {
        let out = run_in(
            dir.path(),
            &["analyze".into(), "--gait".into(), name.into(), "--json".into()],
            Duration::from_secs(60),
        )
        .unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["objective_j"].as_f64().unwrap()
    };
    assert_eq!(j("marked.csv"), j("plain.csv"));
}

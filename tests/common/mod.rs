//! Independent references for the tests: the thesis design D112 solved by hand-written
//! circle intersections (no `exolink` code), thesis Table 4.1 as printed, and the
//! objective J of thesis eq. 3.5 computed from them. Golden numbers in the tests come
//! from here, not from the program's own output.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::path::{Path, PathBuf};

/// Runs the exolink binary under test with `args` in the test's working directory.
pub fn exolink<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> std::process::Output {
    exolink_in(Path::new("."), args)
}

/// Runs the exolink binary under test with `args` in `dir`.
pub fn exolink_in<S: AsRef<std::ffi::OsStr>>(dir: &Path, args: &[S]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_exolink"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("the exolink binary does not run: {e}"))
}

/// What `exolink ARGS` prints as JSON (a failure names the command and its stderr).
pub fn exolink_json<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(args: &[S]) -> serde_json::Value {
    let out = exolink(args);
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", String::from_utf8_lossy(&out.stderr)))
}

/// The folder of third-party test data (lab recordings, normative tables): the variable
/// `EXOLINK_TEST_DATA` where set, else `../shared/data` beside the repository. Those files
/// come from other public repositories and are never committed here;
/// `scripts/fetch-test-data` downloads them at their pinned commits.
pub fn shared_data() -> PathBuf {
    let dir = std::env::var_os("EXOLINK_TEST_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    assert!(
        dir.join("lab").is_dir(),
        "third-party test data not found at {} (no lab/ folder): run scripts/fetch-test-data, \
         or set EXOLINK_TEST_DATA to a folder holding lab/ and normative/",
        dir.display()
    );
    dir
}

/// A public lab recording, e.g. `lab("normal_gait.mot")`.
pub fn lab(name: &str) -> PathBuf {
    shared_data().join("lab").join(name)
}

/// A published normative table, e.g. `normative("fda_gait_39boys_mean.csv")`.
pub fn normative(name: &str) -> PathBuf {
    shared_data().join("normative").join(name)
}

/// A file made in this project about the lab recordings (expected values read with
/// independent tools; `tests/data/lab/SOURCES.md` says how).
pub fn derived(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/lab").join(name)
}

/// Thesis Table 4.1: gait %, hip and knee angle in 1e-2 rad (Bovi et al. 2011).
pub const TABLE_4_1: [(f64, f64, f64); 21] = [
    (0., 57.79, 12.71),
    (5., 56.32, 24.78),
    (10., 51.89, 32.04),
    (15., 44.18, 32.51),
    (20., 34.21, 28.73),
    (25., 23.50, 23.20),
    (30., 13.14, 17.89),
    (35., 3.60, 13.69),
    (40., -4.86, 12.54),
    (45., -11.45, 16.35),
    (50., -14.52, 24.88),
    (55., -12.14, 40.34),
    (60., -3.24, 65.83),
    (65., 11.31, 93.66),
    (70., 28.47, 109.49),
    (75., 44.05, 109.08),
    (80., 54.44, 95.26),
    (85., 58.31, 67.42),
    (90., 57.26, 32.52),
    (95., 55.08, 10.44),
    (100., 56.12, 11.27),
];

/// Thesis Table 4.3, type D (mm and rad): l1…l12, α1…α5, β.
pub mod d112 {
    pub const L: [f64; 12] = [
        26.48, 171.86, 87.72, 148.82, 66.73, 184.93, 167.46, 152.51, 127.80, 396.35, 90.82, 370.0,
    ];
    pub const ALPHA: [f64; 5] = [0.25, -0.05, 2.96, 1.61, 1.20];
    pub const BETA: f64 = 3.70;
}

type P = (f64, f64);

fn polar(r: f64, a: f64) -> P {
    (r * a.cos(), r * a.sin())
}

fn add(a: P, b: P) -> P {
    (a.0 + b.0, a.1 + b.1)
}

fn angle(from: P, to: P) -> f64 {
    (to.1 - from.1).atan2(to.0 - from.0)
}

/// The point at distance `ra` from `a` and `rb` from `b`, to the left (`left`) or the
/// right of the direction a → b.
fn circles(a: P, ra: f64, b: P, rb: f64, left: bool) -> P {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let d = (dx * dx + dy * dy).sqrt();
    let along = (ra * ra - rb * rb + d * d) / (2.0 * d);
    let h = (ra * ra - along * along).sqrt();
    let (ux, uy) = (dx / d, dy / d);
    let s = if left { 1.0 } else { -1.0 };
    (a.0 + along * ux - s * h * uy, a.1 + along * uy + s * h * ux)
}

/// Wraps an angle into (−π, π].
pub fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Joint positions of D112 at gait phase `s` (mm): A B C D E G H I J K.
pub fn joints(s: f64) -> [(&'static str, P); 10] {
    joints_at(d112::BETA, s)
}

/// Joint positions of D112 with crank start `beta` (rad) at gait phase `s` (mm).
pub fn joints_at(beta: f64, s: f64) -> [(&'static str, P); 10] {
    let (l, a) = (d112::L, d112::ALPHA);
    let phi1 = beta - TAU * s; // the crank turns clockwise
    let o = (0.0, 0.0);
    let b = polar(l[0], phi1);
    let d = polar(l[4], phi1 + a[2]);
    let h = polar(l[3], a[0]);
    let g = polar(l[7], a[1]);
    let c = circles(b, l[1], h, l[2], true);
    let k = add(h, polar(l[11], angle(c, h)));
    let e = circles(d, l[5], g, l[6], false);
    let i = add(d, polar(l[8], angle(d, e) + a[3]));
    let j = circles(i, l[9], k, l[10], false);
    [
        ("A", o),
        ("B", b),
        ("C", c),
        ("D", d),
        ("E", e),
        ("G", g),
        ("H", h),
        ("I", i),
        ("J", j),
        ("K", k),
    ]
}

/// Hip and knee angle of D112 at phase `s` (rad): hip = thigh H→K from straight down,
/// knee = thigh direction minus shank direction minus α5, both flexion positive.
pub fn angles(s: f64) -> (f64, f64) {
    angles_at(d112::BETA, s)
}

/// Hip and knee angle of D112 with crank start `beta` at phase `s` (rad).
pub fn angles_at(beta: f64, s: f64) -> (f64, f64) {
    let p = joints_at(beta, s);
    let at = |n: &str| p.iter().find(|q| q.0 == n).expect("joint").1;
    let (h, j, k) = (at("H"), at("J"), at("K"));
    let hip = wrap(angle(h, k) + FRAC_PI_2);
    let knee = wrap(angle(k, h) - angle(j, k) - d112::ALPHA[4]);
    (hip, knee)
}

/// J of thesis eq. 3.5 for D112 against Table 4.1: Σ_j (r_j / Σ r) Σ_i (θ_ref − θ)²,
/// with r_j the reference's range of motion.
pub fn d112_j() -> f64 {
    let range = |f: fn(&(f64, f64, f64)) -> f64| {
        let v: Vec<f64> = TABLE_4_1.iter().map(f).collect();
        (v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)) / 100.0
    };
    let (rh, rk) = (range(|r| r.1), range(|r| r.2));
    let (wh, wk) = (rh / (rh + rk), rk / (rh + rk));
    TABLE_4_1
        .iter()
        .map(|&(pct, hip, knee)| {
            let (h, k) = angles(pct / 100.0);
            wh * wrap(hip / 100.0 - h).powi(2) + wk * wrap(knee / 100.0 - k).powi(2)
        })
        .sum()
}

/// The mechanical energy (J) of `mass` at crank angle `phi` turning at `omega` (rad/s):
/// ½ Σ (m |ċ|² + I θ̇²) + g Σ m c_y, with every centre of mass placed from its arm and
/// its velocity and the links' rates by central differences of the poses.
pub fn mechanical_energy(
    p: &exolink::linkage::kinematics::Prepared<'_>,
    mass: &exolink::dynamics::MassModel,
    phi: f64,
    omega: f64,
) -> f64 {
    let pose = |phi: f64| {
        let mut pos = vec![exolink::Vec2::ZERO; p.linkage().joints.len()];
        p.positions_at(phi, &mut pos).unwrap();
        pos
    };
    let com = |pos: &[exolink::Vec2], e: &exolink::dynamics::MassElement| {
        let (a, b) = (1e-3 * pos[e.com.from], 1e-3 * pos[e.com.toward]);
        let u = (1.0 / (b - a).norm()) * (b - a);
        a + e.com.r_m * u.rotate_cs(e.com.gamma_rad.cos(), e.com.gamma_rad.sin())
    };
    let angle = |pos: &[exolink::Vec2], link: usize| {
        let (o, t) = p.linkage().links[link].frame;
        (pos[t] - pos[o]).angle()
    };
    let h = 1e-5;
    let (here, ahead, behind) = (pose(phi), pose(phi + h), pose(phi - h));
    mass.elements
        .iter()
        .map(|e| {
            let v = (omega / (2.0 * h)) * (com(&ahead, e) - com(&behind, e));
            let dth = exolink::geom::wrap_pi(angle(&ahead, e.link) - angle(&behind, e.link));
            let w = omega * dth / (2.0 * h);
            0.5 * e.mass_kg * v.norm2() + 0.5 * e.inertia_kgm2 * w * w + e.mass_kg * 9.81 * com(&here, e).y
        })
        .sum()
}

/// A small atlas screen's options (after `atlas screen`, with `--links 6`, before any
/// `--legs`): few generations against a weak reference, D112 with a 45 mm crank
/// (J ≈ 0.70 rad²), that so few generations can clear, so that some legs have machines.
pub const SMALL_SCREEN: [&str; 24] = [
    "--links",
    "6",
    "--study",
    concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/d112_long_crank.json"),
    "--generations",
    "10",
    "--population",
    "12",
    "--poses",
    "300",
    "--polish",
    "100",
    "--survivors",
    "2",
    "--codesign-generations",
    "40",
    "--codesign-population",
    "16",
    "--seeds",
    "2",
    "--seed",
    "5",
    "--max-j",
    "2",
];

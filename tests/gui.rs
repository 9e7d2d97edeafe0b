//! The desktop app and the wgpu renderer, rendered for real (a GPU, or Mesa's lavapipe
//! on CI). There is no skipping: without a graphics adapter these tests fail, naming
//! the missing driver. Golden images live in `screenshots/`; run with
//! `UPDATE_SNAPSHOTS=1` to rewrite them after a deliberate change of the look.
#![cfg(feature = "gui")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::lab;
use egui_kittest::{Harness, SnapshotOptions, kittest::NodeT, kittest::Queryable};
use exolink::Design;
use exolink::app::{AppOptions, Clock, ExolinkApp};
use exolink::render::{self, Gpu, View};
use exolink::study::{Command, SpringJoint, SpringSetting};
use std::path::{Path, PathBuf};

// ---- Tolerances, with their reasons, in one place ----

/// Per-pixel colour tolerance of app snapshots (kittest's YIQ distance): text and
/// antialiased edges differ slightly between lavapipe builds and GPUs.
const APP_PIXEL_THRESHOLD: f32 = 2.0;
/// Pixels allowed to differ beyond that in an app snapshot: glyph rasterisation and
/// plot-line feathering vary by a few hundred pixels between renderers.
const APP_MAX_FAILED_PIXELS: usize = 800;
/// Largest per-channel difference (of 255) in an off-screen render: the SDF coverage
/// is computed in f32, which rounds differently across drivers only at edges.
const RENDER_CHANNEL_TOLERANCE: u8 = 24;
/// Fraction of off-screen pixels allowed beyond that (edge pixels only).
const RENDER_MAX_FAILED_FRACTION: f64 = 0.002;

fn app_snapshot_options() -> SnapshotOptions {
    SnapshotOptions::new()
        .threshold(APP_PIXEL_THRESHOLD)
        .max_failed_pixels(APP_MAX_FAILED_PIXELS)
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn gpu() -> Gpu {
    match Gpu::new() {
        Ok(g) => g,
        Err(e) => panic!(
            "GUI tests need a graphics adapter (scripts/test installs Mesa's lavapipe, mesa-vulkan-drivers): {e}"
        ),
    }
}

/// Compares an RGBA image with `screenshots/NAME.png`; writes `NAME.new.png` beside it
/// on a mismatch, or replaces the golden image when `UPDATE_SNAPSHOTS` is set.
fn check_render(name: &str, rgba: &[u8], w: u32, h: u32) {
    let golden = root().join("screenshots").join(format!("{name}.png"));
    let png = render::encode_png(rgba, w, h).unwrap();
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(&golden, &png).unwrap();
        return;
    }
    let Ok(want) = tiny_skia::Pixmap::load_png(&golden) else {
        std::fs::write(golden.with_extension("new.png"), &png).unwrap();
        panic!(
            "missing golden image {} (run with UPDATE_SNAPSHOTS=1 to create it)",
            golden.display()
        );
    };
    assert_eq!((want.width(), want.height()), (w, h), "{name}: size changed");
    let failed = want
        .data()
        .chunks(4)
        .zip(rgba.chunks(4))
        .filter(|(a, b)| {
            a.iter()
                .zip(b.iter())
                .any(|(x, y)| x.abs_diff(*y) > RENDER_CHANNEL_TOLERANCE)
        })
        .count();
    let allowed = (RENDER_MAX_FAILED_FRACTION * f64::from(w * h)) as usize;
    if failed > allowed {
        std::fs::write(golden.with_extension("new.png"), &png).unwrap();
        panic!(
            "{name}: {failed} pixels differ from {} (allowed {allowed})",
            golden.display()
        );
    }
}

// ---- Shaders ----

#[test]
fn every_wgsl_file_validates_with_naga() {
    use wgpu::naga;
    let dir = root().join("shaders");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no WGSL files in {}", dir.display());
    for f in &files {
        let src = std::fs::read_to_string(f).unwrap();
        let module = naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|e| panic!("{}: {}", f.display(), e.emit_to_string(&src)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {e:?}", f.display()));
    }
    // Every file on disk is one the renderer embeds.
    let embedded: Vec<&str> = render::SHADERS.iter().map(|(n, _)| *n).collect();
    for f in &files {
        let name = f.file_name().unwrap().to_str().unwrap();
        assert!(embedded.contains(&name), "{name} is not used by the renderer");
    }
}

// ---- Off-screen renderer ----

#[test]
fn offscreen_d112_at_quarter_phases_matches_golden_images() {
    let gpu = gpu();
    let d = Design::thesis();
    for (pct, phase) in [(0, 0.0), (25, 0.25), (50, 0.5), (75, 0.75)] {
        let (scene, view) = render::design_scene(&d, phase, 800, 600).unwrap();
        let rgba = render::render_rgba(&gpu, &scene, &view, 800, 600).unwrap();
        check_render(&format!("render_d112_{pct:02}"), &rgba, 800, 600);
    }
}

/// The renderer puts every joint where the kinematics says: the pixel at each joint's
/// projected position is the joint fill, and the pixel between the two ends of the
/// coupler BC is link colour, while far from the linkage is background.
#[test]
fn offscreen_pixels_land_where_the_kinematics_puts_the_joints() {
    let gpu = gpu();
    let d = Design::thesis();
    let (w, h) = (640u32, 480u32);
    let pose = d.prepare().pose_at_phase(0.4).unwrap();
    let opt = render::SceneOptions {
        traces: false,
        leg: false,
        ..Default::default()
    };
    let scene = render::Scene::linkage(&d, &pose, None, &opt);
    let (lo, hi) = scene.bounds().unwrap();
    let view = View::fit(lo, hi, [w as f32, h as f32], 40.0);
    let rgba = render::render_rgba(&gpu, &scene, &view, w, h).unwrap();
    let px = |s: [f32; 2]| {
        let (x, y) = (s[0].round() as usize, s[1].round() as usize);
        let i = 4 * (y * w as usize + x);
        [rgba[i], rgba[i + 1], rgba[i + 2]]
    };
    let white = [255u8, 255, 255];
    for (j, name) in d.linkage.joints.iter().enumerate() {
        let c = px(view.to_screen(pose[j], [w as f32, h as f32]));
        assert_eq!(c, white, "joint {name}: pixel {c:?} is not the joint fill");
    }
    let lk = &d.linkage;
    let (b, c) = (pose[lk.joint_id("B").unwrap()], pose[lk.joint_id("C").unwrap()]);
    let mid = exolink::Vec2::new(0.5 * (b.x + c.x), 0.5 * (b.y + c.y));
    let link = render::Palette::LIGHT.link.map(|v| (v * 255.0).round() as u8);
    let got = px(view.to_screen(mid, [w as f32, h as f32]));
    for k in 0..3 {
        assert!(
            got[k].abs_diff(link[k]) <= 2,
            "middle of BC is {got:?}, link colour {link:?}"
        );
    }
    let bg = render::Palette::LIGHT.background.map(|v| (v * 255.0).round() as u8);
    assert_eq!(px([2.0, 2.0]), [bg[0], bg[1], bg[2]], "corner is not background");
}

#[test]
fn render_command_writes_a_png_and_rejects_bad_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d112.png");
    let bin = env!("CARGO_BIN_EXE_exolink");
    let st = std::process::Command::new(bin)
        .args(["render", "--phase", "0.25", "--size", "320x240", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let img = tiny_skia::Pixmap::load_png(&out).unwrap();
    assert_eq!((img.width(), img.height()), (320, 240));
    let bad = std::process::Command::new(bin)
        .args(["render", "--size", "0x240", "--out"])
        .arg(dir.path().join("x.png"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("--size") && err.contains("16 to 8192 pixels"), "{err}");
    assert!(!dir.path().join("x.png").exists(), "a failed render left a file");
}

// ---- The app ----

fn options(data: &Path) -> AppOptions {
    AppOptions {
        design_path: None,
        data_dir: Some(data.to_path_buf()),
        clock: Clock::Fixed(0.0),
        persist: false,
        dialogs: exolink::app::Dialogs::Native,
    }
}

fn harness(data: &Path) -> Harness<'static, ExolinkApp> {
    harness_with(options(data))
}

fn harness_with(opts: AppOptions) -> Harness<'static, ExolinkApp> {
    Harness::builder()
        .with_size(egui::vec2(1400.0, 900.0))
        .wgpu()
        .build_eframe(move |cc| ExolinkApp::new(cc, opts))
}

#[test]
fn default_window_shows_the_thesis_design() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let app = h.state();
    assert_eq!(app.doc().design.name, Design::thesis().name);
    assert!(app.invalid().is_none());
    let j = app.analysis().unwrap().evaluation.objective_j.unwrap();
    let hand = common::d112_j();
    assert!(approx::abs_diff_eq!(j, hand, epsilon = 1e-9), "J = {j}, by hand {hand}");
    h.get_by_label("Choose type…");
    h.get_by_label_contains(&format!("J = {hand:.6}"));
    h.snapshot_options("app_default", &app_snapshot_options());
}

#[test]
fn an_edit_that_breaks_assembly_is_shown_and_the_last_good_design_kept() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let good = h.state().good_design().clone();
    let l10 = good.linkage.param_id("l10").unwrap();
    h.state_mut().edit(
        Command::SetParam {
            index: l10,
            value: 60.0,
        },
        None,
    );
    h.run();
    let app = h.state();
    let why = app.invalid().expect("a 60 mm l10 cannot close the knee loop");
    assert!(why.contains("I–J–K"), "the error names the dyad: {why}");
    assert!(
        why.contains('%') || why.contains("phase"),
        "the error names where: {why}"
    );
    assert_eq!(app.good_design(), &good, "the last good design was lost");
    assert_eq!(app.doc().design.values[l10], 60.0, "the user's value was dropped");
    h.get_by_label("The linkage does not assemble");
    h.snapshot_options("app_invalid_edit", &app_snapshot_options());
    // Saving an unusable design is refused with a reason, and nothing is written.
    let path = dir.path().join("bad.json");
    assert!(!h.state_mut().save_to(&path));
    assert!(!path.exists());
    assert!(
        h.state()
            .toasts()
            .iter()
            .any(|t| t.error && t.text.contains("does not assemble"))
    );
    // Undo brings the good design back.
    assert!(h.state_mut().undo());
    h.run();
    assert!(h.state().invalid().is_none());
}

/// Starts a synthesis that holds itself after generation `after` (the app's clock set
/// to `clock` s once it has started, where given) and steps the app until it has.
fn start_synthesis_paused_at(
    h: &mut Harness<'static, ExolinkApp>,
    settings: exolink::synthesis::Settings,
    after: usize,
    clock: Option<f64>,
) {
    h.state_mut()
        .start_synthesis_with(exolink::synthesis::ProblemSettings::default(), settings, Some(after));
    if let Some(c) = clock {
        h.state_mut().set_clock(Clock::Fixed(c));
    }
    let t = std::time::Instant::now();
    loop {
        h.step();
        if let Some((p, true)) = h.state().synthesis_progress() {
            assert_eq!(p.generation, after);
            return;
        }
        assert!(
            t.elapsed().as_secs() < 120,
            "synthesis did not reach generation {after}"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn synthesis_runs_in_the_background_with_progress_and_applies_as_one_step() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let settings = exolink::synthesis::Settings {
        generations: Some(60),
        budget: None,
        seed: 7,
        polish_evaluations: 0,
        ..Default::default()
    };
    // The run holds itself after generation 30: a deterministic running state (seeded,
    // and the same whatever the thread count), shown with the clock mocked.
    start_synthesis_paused_at(&mut h, settings, 30, None);
    h.run();
    assert!(h.state().synthesis_running());
    h.get_by_label_contains("synthesis paused 50 %");
    h.snapshot_options("app_synthesis_running", &app_snapshot_options());
    h.get_by_label("Resume").click();
    let t = std::time::Instant::now();
    while h.state().synthesis_running() {
        assert!(
            t.elapsed().as_secs() < 120,
            "synthesis of 60 generations did not finish"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    h.run();
    assert_eq!(h.state().synthesis_progress().unwrap().0.generation, 60);
    // Done is 100 %, never more.
    h.get_by_label_contains("synthesis finished 100 %");
    // A finished run's time and rate stay put while the app's clock moves on.
    let status = |h: &Harness<'static, ExolinkApp>| {
        use egui_kittest::kittest::NodeT;
        h.get_by_label_contains("evaluations/s")
            .accesskit_node()
            .value()
            .unwrap_or_default()
    };
    let before = status(&h);
    assert!(before.contains("generation 60"), "{before}");
    h.state_mut().set_clock(Clock::Fixed(500.0));
    h.run();
    assert_eq!(status(&h), before, "the finished run's clock kept running");
    let undo_before = h.state().history().undo_len();
    assert!(
        h.state().synthesis_feasible(),
        "60 generations found no feasible design"
    );
    // The result's energy and torque before it is applied, as the study will have
    // them after.
    let line = h
        .get_by_label_contains("Result: feasible")
        .accesskit_node()
        .value()
        .unwrap_or_default();
    assert!(line.contains("J per cycle") && line.contains("peak torque"), "{line}");
    h.get_by_label("Apply result").scroll_to_me();
    h.run();
    h.get_by_label("Apply result").click();
    h.run();
    assert_eq!(h.state().history().undo_len(), undo_before + 1);
    assert!(h.state().doc().design.name.contains("synthesised"));
    // Applied, there is nothing left to apply; Undo brings the button back.
    assert!(h.query_by_label("Apply result").is_none());
    assert!(h.get_by_label("Result applied").accesskit_node().is_disabled());
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert!(!h.get_by_label("Apply result").accesskit_node().is_disabled());
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
    h.run();
    let m = h.state().doc().metrics().unwrap();
    assert!(
        line.contains(&format!(
            "{:.3} J per cycle, peak torque {:.3} N·m",
            m.energy_j, m.peak_torque_nm
        )),
        "{line}"
    );
    assert!(h.state().invalid().is_none());
}

#[test]
fn springs_change_the_motor_torque_plot() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let spring = |k, on, off| SpringSetting {
        enabled: true,
        clutched: true,
        t_on_percent: on,
        t_off_percent: off,
        k_nm_per_rad: k,
        rest_rad: 0.0,
    };
    h.state_mut()
        .edit(Command::SetSpring(SpringJoint::Hip, spring(40.0, 10.0, 45.0)), None);
    h.state_mut()
        .edit(Command::SetSpring(SpringJoint::Knee, spring(8.0, 55.0, 75.0)), None);
    h.get_by_label("Motor torque & power").click();
    h.run();
    // Show the spring section of the design panel beside the plot.
    h.get_by_role_and_label(egui::accesskit::Role::SpinButton, "Knee k")
        .scroll_to_me();
    h.run();
    h.remove_cursor();
    h.run();
    let drive = h.state().analysis().unwrap().drive.clone().unwrap();
    let differ = drive
        .torque_nm
        .iter()
        .zip(&drive.torque_springs_nm)
        .any(|(a, b)| (a - b).abs() > 1e-3);
    assert!(differ, "the springs did not change the torque");
    h.snapshot_options("app_springs", &app_snapshot_options());
}

#[test]
fn play_scrub_and_step_move_the_animation() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    assert_eq!(h.state().anim.phase, 0.0);
    h.get_by_label_contains("Play").click();
    h.run_steps(1);
    assert!(h.state().anim.playing, "Play did not start the animation");
    h.run_steps(5);
    assert!(h.state().anim.playing);
    assert!(h.state().anim.phase > 0.0, "playing did not advance the phase");
    h.get_by_label_contains("Pause").click();
    h.run_steps(1);
    h.run();
    assert!(!h.state().anim.playing);
    let before = h.state().anim.phase;
    h.run_steps(3);
    assert_eq!(h.state().anim.phase, before, "paused animation moved");
    // Scrub with the slider through accesskit, then step one frame with the arrow key.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "gait %")
        .set_value_accesskit(50.0);
    h.run();
    assert!(
        approx::abs_diff_eq!(h.state().anim.phase, 0.5, epsilon = 1e-9),
        "{}",
        h.state().anim.phase
    );
    h.key_press(egui::Key::ArrowRight);
    h.run();
    approx::assert_abs_diff_eq!(h.state().anim.phase, (0.5 + 1.0 / 360.0), epsilon = 1e-9);
}

#[test]
fn editing_a_value_then_undo_and_redo_through_the_keyboard() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let l3 = h.state().doc().design.linkage.param_id("l3").unwrap();
    let orig = h.state().doc().design.values[l3];
    h.get_by_role_and_label(egui::accesskit::Role::SpinButton, "l3")
        .set_value_accesskit(90.0);
    h.run();
    assert_eq!(h.state().doc().design.values[l3], 90.0);
    assert_eq!(h.state().history().undo_len(), 1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert_eq!(h.state().doc().design.values[l3], orig, "Ctrl+Z did not undo");
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
    h.run();
    assert_eq!(h.state().doc().design.values[l3], 90.0, "Ctrl+Shift+Z did not redo");
}

#[test]
fn dragging_a_ground_pivot_edits_its_parameters_in_one_undo_step() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let d = h.state().doc().design.clone();
    let g = d.linkage.joint_id("G").unwrap();
    let start = h.state().joint_screen_pos(g).expect("G is on the canvas");
    h.hover_at(start);
    h.run();
    h.drag_at(start);
    h.run();
    for k in 1..=6 {
        h.hover_at(start + egui::vec2(2.0 * k as f32, 0.0));
        h.run();
    }
    h.drop_at(start + egui::vec2(12.0, 0.0));
    h.run();
    let after = h.state().doc().design.clone();
    assert_ne!(after.values, d.values, "the drag changed nothing");
    assert_eq!(h.state().history().undo_len(), 1, "one drag must be one undo step");
    // G moved right on screen: its x grew, and the solver still closes the linkage.
    let x = |d: &Design| d.prepare().pose_at_phase(0.0).unwrap()[g].x;
    assert!(x(&after) > x(&d) + 1.0, "G x {} → {}", x(&d), x(&after));
    assert!(h.state().invalid().is_none());
    h.state_mut().undo();
    assert_eq!(h.state().doc().design.values, d.values);
}

#[test]
fn opening_files_from_a_path_good_and_bad() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let good = dir.path().join("hip.json");
    Design::fourbar_hip().save(&good).unwrap();
    assert!(h.state_mut().open_path(&good));
    h.run();
    assert_eq!(h.state().doc().design, Design::fourbar_hip());
    assert_eq!(
        h.state().history().undo_len(),
        0,
        "opening a file is not an undoable edit"
    );
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{ \"format\": \"exolink-design\", ").unwrap();
    assert!(!h.state_mut().open_path(&bad));
    h.run();
    assert_eq!(
        h.state().doc().design,
        Design::fourbar_hip(),
        "a bad file replaced the design"
    );
    assert!(h.state().toasts().iter().any(|t| t.error && t.text.contains("line")));
}

#[test]
fn autosave_is_offered_for_recovery_on_the_next_start() {
    let dir = tempfile::tempdir().unwrap();
    let mut d = Design::thesis();
    d.name = "crashed work".into();
    // The autosave of an instance whose process is gone (no process has pid 4000000000).
    let mut doc = exolink::study::Document::new(d);
    doc.settings.speed_fraction = 0.5;
    exolink::io::project::save(&doc, &dir.path().join("autosave-4000000000-0.exoproj")).unwrap();
    let mut h = harness(dir.path());
    h.run();
    h.get_by_label("Recover").click();
    h.run();
    assert_eq!(h.state().doc().design.name, "crashed work");
    assert_eq!(
        h.state().doc().settings.speed_fraction,
        0.5,
        "the whole study is recovered"
    );
    assert_eq!(h.state().history().undo_len(), 1);
}

#[test]
fn a_discarded_autosave_is_gone_and_not_offered_again() {
    let dir = tempfile::tempdir().unwrap();
    let orphan = dir.path().join("autosave-4000000000-0.exoproj");
    let mut d = Design::thesis();
    d.name = "crashed work".into();
    exolink::io::project::save(&exolink::study::Document::new(d), &orphan).unwrap();
    let mut h = harness(dir.path());
    h.run();
    h.get_by_label("Discard").click();
    h.run();
    assert!(!orphan.exists(), "Discard removes the orphaned autosave");
    assert_ne!(h.state().doc().design.name, "crashed work");
    drop(h);
    let mut again = harness(dir.path());
    again.run();
    assert!(
        again.query_by_label("Recover").is_none(),
        "a discarded autosave is not offered at the next start"
    );
}

#[test]
fn the_type_picker_shows_the_leg_family_and_switches_type_as_one_step() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    h.get_by_label("Choose type…").click();
    let t = std::time::Instant::now();
    loop {
        h.step();
        if h.query_by_label("D (thesis)").is_some() {
            break;
        }
        assert!(t.elapsed().as_secs() < 300, "type thumbnails did not appear");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // All five types the thesis counts are offered.
    let thesis = h.query_all_by_label_contains("(thesis)").count();
    assert_eq!(thesis, 5, "thesis types shown: {thesis}");
    // The thumbnail sheet: plates as plates, slivers as bars, nothing reaching the edge.
    h.run();
    h.snapshot_options("app_type_picker", &app_snapshot_options());
    // Type C (thesis name) in its first configuration: dimensions that assemble.
    let before = h.state().history().undo_len();
    h.get_by_label("C12").click();
    h.run_steps(3);
    let app = h.state();
    assert_eq!(app.doc().design.type_name, "C");
    assert_eq!(app.doc().design.name, "C12");
    assert!(
        app.invalid().is_none(),
        "the new type must assemble: {:?}",
        app.invalid()
    );
    assert_eq!(app.history().undo_len(), before + 1);
}

/// The type picker's Atlas tab: the six-link legs filtered to the one needing a
/// four-loop group, opened as one undo step with dimensions that assemble.
#[test]
fn the_type_picker_browses_the_atlas_and_opens_a_four_loop_leg() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    h.get_by_label("Choose type…").click();
    h.run_steps(2);
    h.get_by_label("Atlas").click();
    h.run_steps(2);
    h.get_by_label("6").click();
    let wait =
        |h: &mut Harness<'static, ExolinkApp>, what: &str, done: &dyn Fn(&Harness<'static, ExolinkApp>) -> bool| {
            let t = std::time::Instant::now();
            while !done(h) {
                assert!(t.elapsed().as_secs() < 300, "{what} did not happen");
                std::thread::sleep(std::time::Duration::from_millis(50));
                h.step();
            }
        };
    wait(&mut h, "the atlas list", &|h| h.query_by_label("6-4").is_some());
    assert!(
        h.query_by_label("14 of the 14 6-link legs").is_some(),
        "every six-link leg is solvable"
    );
    // The picker's other background work (the leg-family thumbnails) repaints until it
    // ends, which on a loaded machine takes longer than one `run`.
    let t = std::time::Instant::now();
    while h.try_run().is_err() {
        assert!(t.elapsed().as_secs() < 300, "the app never settled");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    h.snapshot_options("app_atlas_picker", &app_snapshot_options());
    h.get_by_label("with a four-loop group").click();
    h.run_steps(2);
    assert!(h.query_by_label("1 of the 14 6-link legs").is_some());
    // Hovering Open draws the leg in its tooltip, computed off the UI thread.
    h.get_by_label("Open atlas leg 6-4").hover();
    wait(&mut h, "the leg's thumbnail", &|h| {
        h.query_by_label("A design of atlas leg 6-4 with dimensions that assemble")
            .is_some()
            && h.query_by_label("drawing…").is_none()
    });
    assert!(h.query_by_label("(no drawing found)").is_none());
    let before = h.state().history().undo_len();
    h.get_by_label("Open atlas leg 6-4").click();
    wait(&mut h, "the leg's design", &|h| {
        h.state().doc().design.name == "atlas leg 6-4"
    });
    h.run_steps(3);
    let app = h.state();
    assert!(app.invalid().is_none(), "the leg must assemble: {:?}", app.invalid());
    assert_eq!(app.history().undo_len(), before + 1);
    assert!(app.doc().design.linkage.steps.iter().any(|s| s.kind() == "four-loop"));
}

/// Steps the app until `done` holds (at most five minutes).
fn wait_until(h: &mut Harness<'static, ExolinkApp>, what: &str, done: &dyn Fn(&Harness<'static, ExolinkApp>) -> bool) {
    let t = std::time::Instant::now();
    while !done(h) {
        assert!(t.elapsed().as_secs() < 300, "{what} did not happen");
        std::thread::sleep(std::time::Duration::from_millis(50));
        h.step();
    }
}

/// The type picker's Screen tab: a screen folder chosen, the screen run from the app in
/// the background, its ranking shown with a drawing of each machine and filtered, and
/// the survivor opened with its co-designed dimensions as one undo step.
#[test]
fn the_type_picker_runs_an_atlas_screen_and_opens_its_survivor() {
    use exolink::io::screen_folder::{ScreenDir, load_results};
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("screen");
    // A small screen set up in the folder (two six-link legs, few generations, against
    // a weak reference that so few generations can clear), not run.
    let settings = exolink::screen::ScreenSettings {
        links: vec![6],
        only: vec!["6-1".into(), "6-6".into()],
        generations: 10,
        population: 12,
        poses: 300,
        polish: 100,
        survivors: 1,
        codesign_generations: 40,
        codesign_population: 16,
        max_j: 2.0,
        ..Default::default()
    };
    let study = exolink::io::project::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/d112_long_crank.json"
    )))
    .unwrap();
    ScreenDir::open(&folder, Some((study, settings)), None).unwrap();
    let mut h = scripted(dir.path(), vec![folder.clone()]);
    h.run();
    h.get_by_label("Choose type…").click();
    h.run_steps(2);
    h.get_by_label("Screen").click();
    h.run_steps(2);
    h.get_by_label("Choose folder…").click();
    h.run_steps(2);
    // Not finished yet: the tab says so with the screen's settings, and Run screen
    // resumes it in the background.
    wait_until(&mut h, "the unfinished screen's message", &|h| {
        h.query_by_label_contains("has 0 of 2 legs: Run screen resumes it")
            .is_some()
    });
    h.get_by_label_contains("seed 1, 10 generations of 12");
    h.get_by_label("Run screen").click();
    wait_until(&mut h, "the screen's ranking", &|h| {
        h.query_by_label("2 of the 2 legs screened").is_some()
    });
    h.get_by_label_contains("Settings: seed 1, 10 generations of 12");
    // Each ranked machine that is feasible is drawn in its row (computed in the
    // background).
    let results = load_results(&folder).unwrap();
    let drawings: Vec<String> = results
        .ranking
        .iter()
        .filter(|l| l.best.as_ref().is_some_and(|b| b.feasible))
        .map(|l| format!("Drawing of screened leg {}", l.id))
        .collect();
    assert!(!drawings.is_empty(), "no feasible leg in the ranking");
    wait_until(&mut h, "the ranked machines' drawings", &|h| {
        drawings.iter().all(|d| h.query_by_label(d).is_some())
    });
    // This accesskit click is at times not delivered (2 runs in 3, since the tab
    // reloads its folder after a run; the cause is not found yet): repeated until the
    // filter shows, so the test checks the filter, not the delivery.
    for _ in 0..20 {
        h.get_by_label("with a triad").click();
        h.run_steps(2);
        if h.query_by_label("0 of the 2 legs screened").is_some() {
            break;
        }
    }
    assert!(h.query_by_label("0 of the 2 legs screened").is_some());
    h.get_by_label("all groups").click();
    h.run_steps(2);
    let build = results.machine_to_build.as_ref().expect("a machine to build");
    assert!(
        h.query_by_label_contains(&format!("The machine to build: leg {}", build.id))
            .is_some()
    );
    let survivor = &results.ranking[0];
    assert_eq!(survivor.id, build.id);
    let pick = survivor.machine().expect("the first leg has a machine");
    let before = h.state().history().undo_len();
    h.get_by_label(&format!("Open screened leg {}", survivor.id)).click();
    h.run_steps(3);
    let app = h.state();
    assert_eq!(app.doc().design.values, pick.values);
    assert!(
        app.doc().design.name.contains("co-designed"),
        "{}",
        app.doc().design.name
    );
    assert!(
        app.invalid().is_none(),
        "the survivor must assemble: {:?}",
        app.invalid()
    );
    assert_eq!(app.history().undo_len(), before + 1);
}

#[test]
fn a_running_synthesis_previews_its_best_on_the_canvas_and_cancels() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let settings = exolink::synthesis::Settings {
        budget: Some(std::time::Duration::from_secs(60)),
        seed: 3,
        ..Default::default()
    };
    h.state_mut()
        .start_synthesis_with(exolink::synthesis::ProblemSettings::default(), settings, None);
    let t = std::time::Instant::now();
    while !h.state().previewing() {
        assert!(h.state().synthesis_running(), "the run ended before any preview");
        assert!(t.elapsed().as_secs() < 30, "no best-so-far preview within 30 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    // The Synthesis tab (shown when a run starts) has the progress bar and Cancel.
    h.get_by_label("Cancel synthesis").click();
    let t = std::time::Instant::now();
    while h.state().synthesis_running() {
        assert!(t.elapsed().as_secs() < 30, "cancel did not stop the run");
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    h.step();
    assert!(!h.state().previewing(), "the preview outlived the run");
    // A cancelled run says so (it used to read "finished 100 %").
    h.get_by_label_contains("synthesis cancelled");
    // The document is untouched until the result is applied.
    assert_eq!(h.state().history().undo_len(), 0);
    assert_eq!(h.state().doc().design, Design::thesis());
}

#[test]
fn exports_write_files_through_the_same_renderer() {
    use exolink::app::Export;
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let png = dir.path().join("canvas.png");
    h.state().export_to(Export::Png, &png).unwrap();
    let img = tiny_skia::Pixmap::load_png(&png).unwrap();
    // Twice the canvas size, and not blank: the linkage's link colour appears.
    assert!(
        img.width() > 1000 && img.height() > 600,
        "{}×{}",
        img.width(),
        img.height()
    );
    let link = render::Palette::DARK.link.map(|v| (v * 255.0).round() as u8);
    let light = render::Palette::LIGHT.link.map(|v| (v * 255.0).round() as u8);
    let has_link = img.data().chunks(4).any(|p| {
        [p[0], p[1], p[2]] == [link[0], link[1], link[2]] || [p[0], p[1], p[2]] == [light[0], light[1], light[2]]
    });
    assert!(has_link, "the exported canvas has no link pixels");
    let json = dir.path().join("d.json");
    h.state().export_to(Export::Json, &json).unwrap();
    assert_eq!(Design::load(&json).unwrap(), Design::thesis());
    let svg = dir.path().join("d.svg");
    h.state().export_to(Export::Svg, &svg).unwrap();
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
}

#[test]
fn new_with_unsaved_changes_asks_first() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    h.state_mut().open_path(&{
        let p = dir.path().join("hip.json");
        Design::fourbar_hip().save(&p).unwrap();
        p
    });
    h.run();
    let l1 = h.state().doc().design.linkage.param_id("l1").unwrap();
    let v = h.state().doc().design.values[l1];
    h.state_mut().edit(
        Command::SetParam {
            index: l1,
            value: v + 1.0,
        },
        None,
    );
    h.run();
    assert!(h.state().history().is_dirty());
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::N);
    h.run();
    h.get_by_label("Unsaved changes");
    // Cancel keeps everything.
    h.get_by_label("Cancel").click();
    h.run();
    assert_eq!(h.state().doc().design.values[l1], v + 1.0);
    // Discard starts afresh with the thesis design.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::N);
    h.run();
    h.get_by_label("Discard").click();
    h.run();
    assert_eq!(h.state().doc().design, Design::thesis());
    assert!(!h.state().history().is_dirty());
}

fn scripted(data: &Path, paths: Vec<PathBuf>) -> Harness<'static, ExolinkApp> {
    let mut opts = options(data);
    opts.dialogs = exolink::app::Dialogs::Scripted(std::sync::Arc::new(std::sync::Mutex::new(paths.into())));
    harness_with(opts)
}

#[test]
fn a_gait_imported_through_the_file_menu_changes_the_plots_and_survives_save_and_reopen() {
    let dir = tempfile::tempdir().unwrap();
    let saved = dir.path().join("study.exoproj");
    let mut h = scripted(dir.path(), vec![lab("subject01_walk1_ik.mot"), saved.clone()]);
    h.run();
    let before = h.state().analysis().unwrap().outputs[1].reference_rad.clone().unwrap();
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Import gait…").click();
    h.run();
    let doc = h.state().doc().clone();
    let report = doc.gait.report.as_ref().expect("an import report");
    assert!(report.stride_from.contains("kinematics"), "{}", report.stride_from);
    assert_eq!(h.state().history().undo_len(), 1, "the import is one undo step");
    let a = h.state().analysis().unwrap();
    let after = a.outputs[1].reference_rad.clone().unwrap();
    let moved = before
        .iter()
        .zip(&after)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.05, "the knee reference did not change ({moved} rad)");
    assert!(
        a.outputs[1].reference_sd_rad.is_some(),
        "the SD band of the averaged strides"
    );
    // Save As (the scripted dialog answers the second path), then reopen.
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::S);
    h.run();
    assert!(!h.state().history().is_dirty());
    let mut h2 = harness(dir.path());
    h2.run();
    assert!(h2.state_mut().open_path(&saved));
    h2.run();
    assert_eq!(h2.state().doc(), &doc, "the reopened study differs");
    assert_eq!(
        exolink::io::project::load(&saved).unwrap(),
        doc,
        "the CLI's loader reads the same study"
    );
}

#[test]
fn a_lab_file_dropped_on_the_window_is_imported_and_a_study_opened() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    /// A file as the windowing layer hands it over (egui-winit's is a path too).
    #[derive(Debug)]
    struct Dropped(PathBuf);
    impl egui::DroppedFile for Dropped {
        fn path(&self) -> &Path {
            &self.0
        }
        fn bytes(&self) -> Result<Vec<u8>, String> {
            std::fs::read(&self.0).map_err(|e| e.to_string())
        }
    }
    let drop = |h: &mut Harness<'static, ExolinkApp>, p: PathBuf| {
        h.input_mut().dropped_files.push(std::sync::Arc::new(Dropped(p)));
        h.run();
    };
    // A C3D with events: imported as the gait, with its report, in one undo step.
    drop(&mut h, lab("PiG_Motion-FlatFoot-One.c3d"));
    let report = h.state().doc().gait.report.clone().expect("an import report");
    assert_eq!(report.columns[1], "RHipAngles");
    assert!(report.stride_from.contains("Foot Strike"), "{}", report.stride_from);
    assert_eq!(h.state().history().undo_len(), 1);
    // A study file: opened (the work so far is unsaved, so the app asks first).
    let study = dir.path().join("other.exoproj");
    let mut d = Design::thesis();
    d.name = "dropped study".into();
    exolink::io::project::save(&exolink::study::Document::new(d), &study).unwrap();
    drop(&mut h, study);
    h.get_by_label("Discard").click();
    h.run();
    assert_eq!(h.state().doc().design.name, "dropped study");
}

#[test]
fn an_autosave_of_a_second_instance_survives_the_first_ones_clean_exit() {
    let dir = tempfile::tempdir().unwrap();
    let mut opts = options(dir.path());
    opts.clock = Clock::Fixed(100.0);
    let mut first = harness(dir.path());
    first.run();
    let mut second = harness_with(opts);
    second.run();
    let i = second
        .state()
        .doc()
        .design
        .linkage
        .params
        .iter()
        .position(|p| p.name == "l3")
        .unwrap();
    second
        .state_mut()
        .edit(exolink::study::Command::SetParam { index: i, value: 88.5 }, None);
    second.run();
    // Autosaved once the edits pause.
    second.state_mut().set_clock(Clock::Fixed(102.5));
    second.step();
    let autosaves = || -> Vec<PathBuf> {
        std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.to_string_lossy().contains("autosave-"))
            .collect()
    };
    assert_eq!(autosaves().len(), 1, "the second instance autosaved its edit");
    eframe::App::on_exit(first.state_mut());
    drop(first);
    assert_eq!(
        autosaves().len(),
        1,
        "the first instance's clean exit removed the other's autosave"
    );
    // A third instance does not recover a file a running instance holds …
    let mut third = harness(dir.path());
    third.run();
    assert!(
        third.query_by_label("Recover").is_none(),
        "offered to recover a running instance's work"
    );
    drop(third);
    // … but does once that instance is gone without a clean exit.
    drop(second);
    let mut fourth = harness(dir.path());
    fourth.run();
    fourth.get_by_label("Recover").click();
    fourth.run();
    assert_eq!(fourth.state().doc().design.value("l3"), Some(88.5));
}

/// Steps the app until its co-design has finished (two minutes at most).
fn wait_for_codesign(h: &mut Harness<'static, ExolinkApp>) {
    let t = std::time::Instant::now();
    loop {
        h.step();
        if h.state().codesign_front().is_some_and(|(_, running)| !running) {
            return;
        }
        assert!(t.elapsed().as_secs() < 120, "co-design did not finish");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

#[test]
fn co_design_runs_from_the_run_menu_and_a_front_design_applies_as_one_step() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let mut st = h.state().doc().settings.clone();
    // An evaluation count, not a time budget: the same front however loaded the
    // machine (at a 3 s budget the front came back empty in about one suite run of
    // three while the other GUI tests shared the two cores).
    st.synthesis.codesign_evaluations = 60_000;
    h.state_mut().edit(exolink::study::Command::SetSettings(st), None);
    h.run();
    h.get_by_label("Run").click();
    h.run();
    h.get_by_label("Co-design (Pareto front)").click();
    wait_for_codesign(&mut h);
    h.run();
    let front = h.state().codesign_front().unwrap().0.to_vec();
    assert!(!front.is_empty(), "the front is empty");
    assert!(front.iter().all(|p| p.feasible()));
    let count = if front.len() == 1 {
        "1 design on the front".to_string()
    } else {
        format!("{} designs on the front", front.len())
    };
    h.get_by_label(&count);
    // The colour scale of the peak torque, and D112's marker clear of the legend.
    h.get_by_label("colour: peak torque");
    let d112 = h.state().codesign_reference_pos().expect("the D112 marker");
    for entry in h.query_all_by_label_contains("thesis D112") {
        assert!(
            !entry.rect().expand(6.0).contains(d112),
            "the legend covers D112's marker"
        );
    }
    // Hovering D112's marker gives its figures, as the study measures them.
    h.hover_at(d112);
    for _ in 0..10 {
        h.step();
    }
    h.run();
    h.get_by_label("thesis D112 (measured in this study)");
    h.hover_at(egui::pos2(1.0, 1.0));
    h.run();
    // Hovering a point: its figures (on the plot's line and in a tooltip), and its
    // preview on the canvas named as a co-design's.
    // The front design drawn farthest from any other (several can share a pixel).
    let pos: Vec<egui::Pos2> = (0..front.len())
        .map(|k| h.state().codesign_point_pos(k).expect("every front design is drawn"))
        .collect();
    // (D112's marker counts as another: hovered there, its figures show.)
    let apart = |k: usize| {
        (0..pos.len())
            .filter(|&o| o != k)
            .map(|o| pos[k].distance(pos[o]))
            .fold(pos[k].distance(d112), f32::min)
    };
    let k = (0..pos.len()).max_by(|&a, &b| apart(a).total_cmp(&apart(b))).unwrap();
    h.hover_at(pos[k]);
    // The tooltip shows once the pointer rests.
    for _ in 0..60 {
        h.step();
    }
    h.run();
    let line = format!("Front design #{}: J {:.5} rad²", k + 1, front[k].objectives[0]);
    h.get_by_label_contains(&line);
    h.get_by_label(&format!("front design #{}", k + 1));
    h.get_by_label("click to apply it to the study");
    assert!(
        h.state()
            .preview_label()
            .is_some_and(|l| l.starts_with(&format!("co-design front #{}", k + 1))),
        "{:?}",
        h.state().preview_label()
    );
    h.hover_at(egui::pos2(5.0, 5.0));
    h.run();
    h.get_by_label_contains("Hover a point for its figures");
    let steps = h.state().history().undo_len();
    assert!(h.state_mut().apply_codesign(0));
    h.run();
    assert_eq!(h.state().doc().design.values, front[0].values);
    assert_eq!(h.state().history().undo_len(), steps + 1);
    // The applied design is named for what it is, not still "Thesis … D112".
    let d = &h.state().doc().design;
    let j = format!("J {:.4}", front[0].objectives[0]);
    assert!(
        d.name.starts_with("D112 co-design #1") && d.name.contains(&j),
        "{}",
        d.name
    );
    assert!(
        !d.name.contains("Thesis") && d.description.starts_with("Co-designed by exolink from"),
        "{d:?}"
    );
    // The panel shows the new name.
    assert!(h.query_all_by_label_contains("D112 co-design #1").count() >= 1);
}

#[test]
fn co_design_better_than_this_design_keeps_only_designs_that_are() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    assert!(
        h.state_mut()
            .open_path(&root().join("assets/designs/codesign_d_5min.exoproj"))
    );
    let mut st = h.state().doc().settings.clone();
    st.synthesis.budget_s = 3.0;
    h.state_mut().edit(exolink::study::Command::SetSettings(st), None);
    h.run();
    let mine = h.state().doc().clone();
    let bar = mine.metrics().unwrap();
    h.get_by_label("Run").click();
    h.run();
    h.get_by_label("Co-design: better than this design on every figure")
        .click();
    wait_for_codesign(&mut h);
    let front = h.state().codesign_front().unwrap().0.to_vec();
    assert!(!front.is_empty(), "this design itself is at least as good as itself");
    for p in &front {
        let mut doc = mine.clone();
        doc.design.values = p.values.clone();
        let m = doc.metrics().unwrap();
        assert!(m.at_least_as_good_as(&bar), "{m:?}\nvs\n{bar:?}");
    }
}

#[test]
fn a_rigid_link_covers_the_same_area_at_every_orientation() {
    // Thin ternary plates (three joints almost in line, like CHK of a synthesised
    // design), turned through a full revolution about the image centre: the pixels each
    // covers must not change with its orientation and must be its true area (a
    // triangle degenerate in f32 once filled its whole bounding box).
    use exolink::Vec2;
    use exolink::render::scene::{Scene, Shape};
    let gpu = gpu();
    let (w, h, r) = (320u32, 320u32, 12.0);
    let view = View {
        center: Vec2::new(0.0, 0.0),
        scale: 0.5,
    };
    // The middle joint 1e-9 mm off the line (a triangle in f64, a line in f32), 0.4 mm
    // and 3 mm off.
    for off in [1e-9, 0.4, 3.0] {
        let local = [Vec2::new(-250.0, 0.0), Vec2::new(-150.0, off), Vec2::new(250.0, 0.0)];
        // Steiner: the plate is the hull grown by r, area A + P·r + π r² (mm²).
        let side = |a: Vec2, b: Vec2| (b - a).norm();
        let perimeter = side(local[0], local[1]) + side(local[1], local[2]) + side(local[2], local[0]);
        let hull_area = 0.5 * 500.0 * off;
        let expected = (hull_area + perimeter * r + std::f64::consts::PI * r * r) * view.scale * view.scale;
        for k in 0..72 {
            let a = k as f64 * std::f64::consts::TAU / 72.0;
            let (c, s) = (a.cos(), a.sin());
            let p: Vec<Vec2> = local
                .iter()
                .map(|q| Vec2::new(c * q.x - s * q.y, s * q.x + c * q.y))
                .collect();
            let scene = Scene {
                shapes: vec![Shape::triangle(p[0], p[1], p[2], r, [1.0, 1.0, 1.0, 1.0])],
                background: [0.0, 0.0, 0.0, 1.0],
            };
            let rgba = render::render_rgba(&gpu, &scene, &view, w, h).unwrap();
            let covered: f64 = rgba.chunks(4).map(|px| f64::from(px[0]) / 255.0).sum();
            assert!(
                approx::abs_diff_eq!(covered / expected, 1.0, epsilon = 0.02),
                "offset {off} mm at {}°: {covered:.0} px, expected {expected:.0}",
                k * 5
            );
        }
    }
    // Golden sheet: the 1e-9 mm sliver at every 30°, one per cell.
    let mut shapes = Vec::new();
    for k in 0..12 {
        let a = k as f64 * std::f64::consts::TAU / 12.0;
        let centre = Vec2::new(-600.0 + 400.0 * (k % 4) as f64, 300.0 - 300.0 * (k / 4) as f64);
        let (c, s) = (a.cos(), a.sin());
        let p: Vec<Vec2> = [Vec2::new(-150.0, 0.0), Vec2::new(-90.0, 1e-9), Vec2::new(150.0, 0.0)]
            .iter()
            .map(|q| centre + Vec2::new(c * q.x - s * q.y, s * q.x + c * q.y))
            .collect();
        shapes.push(Shape::triangle(p[0], p[1], p[2], r, [0.8, 0.85, 0.95, 1.0]));
    }
    let scene = Scene {
        shapes,
        background: [0.1, 0.1, 0.12, 1.0],
    };
    let view = View {
        center: Vec2::new(0.0, 0.0),
        scale: 0.3,
    };
    let rgba = render::render_rgba(&gpu, &scene, &view, 540, 300).unwrap();
    let img = image::RgbaImage::from_raw(540, 300, rgba).unwrap();
    egui_kittest::image_snapshot_options(&img, "rigid_link_orientations", &app_snapshot_options());
}

#[test]
fn the_layout_survives_a_resize_and_the_linkage_stays_in_view() {
    // Shrink to 1024 × 700 and back: the canvas keeps a usable share of the window and
    // the linkage (every joint) stays on it; the panels do not grow over it.
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let in_view = |h: &Harness<'static, ExolinkApp>| {
        let app = h.state();
        let rect = app.canvas_rect().unwrap();
        (0..app.good_design().linkage.joints.len()).all(|j| rect.contains(app.joint_screen_pos(j).unwrap()))
    };
    for (w, hgt) in [(1024.0, 700.0), (1400.0, 900.0), (1024.0, 700.0), (1400.0, 900.0)] {
        h.set_size(egui::vec2(w, hgt));
        for _ in 0..4 {
            h.run();
        }
        let rect = h.state().canvas_rect().unwrap();
        assert!(
            rect.height() >= 0.35 * hgt && rect.width() >= 0.4 * w,
            "at {w}×{hgt} the canvas is {:.0}×{:.0}",
            rect.width(),
            rect.height()
        );
        assert!(in_view(&h), "at {w}×{hgt} the linkage is not all on the canvas");
    }
    h.set_size(egui::vec2(1024.0, 700.0));
    for _ in 0..4 {
        h.run();
    }
    h.snapshot_options("app_1024x700_after_resizes", &app_snapshot_options());
}

/// The canvas's screen box (points) of every joint of the drawn design over the cycle.
fn drawn_screen_box(h: &mut Harness<'static, ExolinkApp>) -> egui::Rect {
    let mut b = egui::Rect::NOTHING;
    for k in 0..24 {
        h.state_mut().anim.phase = f64::from(k) / 24.0;
        let app = h.state();
        for j in 0..app.good_design().linkage.joints.len() {
            b.extend_with(app.joint_screen_pos(j).unwrap());
        }
    }
    h.state_mut().anim.phase = 0.0;
    b
}

#[test]
fn the_canvas_frames_a_design_that_replaces_the_one_shown_and_the_one_an_undo_brings_back() {
    // A result applied, an atlas leg opened and an undo all replace the design drawn; the
    // view then frames the new one (every joint over the cycle on the canvas, and not
    // shrunk to a corner of it) without the user pressing F.
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let framed = |h: &mut Harness<'static, ExolinkApp>, what: &str| {
        h.run();
        let b = drawn_screen_box(h);
        let rect = h.state().canvas_rect().unwrap();
        assert!(
            rect.contains_rect(b),
            "{what}: the linkage {b:?} is not all on the canvas {rect:?}"
        );
        assert!(
            b.width() >= 0.4 * rect.width() || b.height() >= 0.4 * rect.height(),
            "{what}: the linkage {b:?} is shrunk to a corner of the canvas {rect:?}"
        );
    };
    framed(&mut h, "D112 at start");
    // D112 at twice its size (every length doubled): a design no longer in the view.
    let mut big = Design::thesis();
    for (p, v) in big.linkage.params.iter().zip(big.values.iter_mut()) {
        if p.unit == exolink::linkage::model::Unit::Millimetre {
            *v *= 2.0;
        }
    }
    h.state_mut().edit(Command::ReplaceDesign(big), None);
    framed(&mut h, "D112 doubled, replacing D112");
    assert!(h.state_mut().undo());
    framed(&mut h, "D112 again after the undo");
    // An atlas leg as the Atlas tab opens it (its own random dimensions).
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let leg = exolink::structure::atlas::describe::design("8-37".parse().unwrap(), 1..=8, 2_500, &cancel).unwrap();
    h.state_mut().edit(Command::ReplaceDesign(leg), None);
    framed(&mut h, "atlas leg 8-37");
}

#[test]
fn reset_layout_brings_back_the_default_panels() {
    let dir = tempfile::tempdir().unwrap();
    let mut fresh = harness(dir.path());
    fresh.run();
    let want = fresh.state().canvas_rect().unwrap();
    let mut h = harness(dir.path());
    h.run();
    h.set_size(egui::vec2(1024.0, 700.0));
    h.run();
    h.set_size(egui::vec2(1400.0, 900.0));
    h.run();
    h.get_by_label("View").click();
    h.run();
    h.get_by_label("Reset layout").click();
    for _ in 0..4 {
        h.run();
    }
    let got = h.state().canvas_rect().unwrap();
    assert!(
        (got.width() - want.width()).abs() < 2.0 && (got.height() - want.height()).abs() < 2.0,
        "{got:?} vs {want:?}"
    );
}

#[test]
fn the_energy_tab_labels_its_bars_and_says_when_every_case_is_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    h.get_by_label("Energy").click();
    h.run();
    // The thesis design's springs are off: one bar, labelled, and a note why.
    let e0 = h.state().analysis().unwrap().drive.as_ref().unwrap().energy_cases_j[0].1;
    h.get_by_label_contains("springs are off");
    assert!(e0 > 0.0);
    h.snapshot_options("app_energy_springs_off", &app_snapshot_options());
    // With a knee spring, the four cases differ and each bar carries its number.
    h.state_mut().edit(
        Command::SetSpring(
            SpringJoint::Knee,
            SpringSetting {
                enabled: true,
                clutched: true,
                t_on_percent: 55.0,
                t_off_percent: 75.0,
                k_nm_per_rad: 8.0,
                rest_rad: 0.0,
            },
        ),
        None,
    );
    h.run();
    assert!(h.query_by_label_contains("springs are off").is_none());
    let cases = h
        .state()
        .analysis()
        .unwrap()
        .drive
        .as_ref()
        .unwrap()
        .energy_cases_j
        .clone();
    let line = {
        use egui_kittest::kittest::NodeT;
        h.get_by_label_contains("with these springs:")
            .accesskit_node()
            .value()
            .unwrap_or_default()
    };
    for (name, e) in &cases {
        assert!(line.contains(&format!("{name} {e:.2} J")), "{line}");
    }
    // A knee spring changes the knee and both cases, not the others.
    assert!(
        (cases[0].1 - cases[1].1).abs() < 1e-9 && (cases[2].1 - cases[0].1).abs() > 1e-3,
        "{cases:?}"
    );
}

/// The Gait set section: gaits added from a set file as one undo step, the design
/// measured over them in the background (the library's figures, each gait's phase
/// fitted), every gait plotted with its fit, and the set saved with the study.
#[test]
fn a_gait_set_is_added_measured_plotted_and_saved_with_the_study() {
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("speeds.json");
    let speed = |s: &str| {
        common::normative(&format!("schwartz2008_{s}_sagittal_hip_knee.csv"))
            .display()
            .to_string()
    };
    std::fs::write(
        &set,
        format!(
            r#"{{"format": "exolink-gait-set", "schema_version": 1, "gaits": [
                {{"file": "{}", "name": "slow", "cycle_s": 1.3}},
                {{"file": "{}", "name": "fast", "cycle_s": 0.95}}]}}"#,
            speed("Slow"),
            speed("Fast")
        ),
    )
    .unwrap();
    let saved = dir.path().join("set.exoproj");
    let mut opts = options(dir.path());
    opts.dialogs = exolink::app::Dialogs::Scripted(std::sync::Arc::new(std::sync::Mutex::new(
        vec![set, saved.clone()].into(),
    )));
    // Tall enough that the side panel's Gait set section is in view without scrolling.
    let mut h = Harness::builder()
        .with_size(egui::vec2(1400.0, 1600.0))
        .wgpu()
        .build_eframe(move |cc| ExolinkApp::new(cc, opts));
    h.run();
    h.get_by_label("Gait set").click();
    h.run();
    h.get_by_label("Add gaits…").click();
    h.run();
    let doc = h.state().doc().clone();
    let names: Vec<&str> = doc.gait_set.others.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["slow", "fast"]);
    assert_eq!(h.state().history().undo_len(), 1, "adding the gaits is one undo step");
    h.get_by_label_contains("serves 3 gait(s)");
    h.get_by_label("Measure over the set").click();
    wait_until(&mut h, "the measurement", &|h| {
        h.query_by_label_contains("J worst").is_some()
    });
    h.run();
    let r = doc.measure_set(&doc.gait_set_cases(), &[]).unwrap();
    for g in &r.gaits {
        h.get_by_label(&format!("{:.5}", g.objective_j));
    }
    h.get_by_label_contains(&format!("J worst {:.5}", r.worst_j));
    h.get_by_label("Every gait").click();
    h.run();
    h.snapshot_options("app_gait_set", &app_snapshot_options());
    // Save As, reopen: the set comes back with the study.
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::S);
    h.run();
    assert_eq!(
        exolink::io::project::load(&saved).unwrap(),
        doc,
        "the saved study differs"
    );
    // An adjustable link added from the panel (the first length, about ±10 %: a slot,
    // since l1's range holds no hole of the hardware's pitch either side of it),
    // then the curve of worst-case J against adjustables, 1 s of synthesis per point.
    let mut st = doc.settings.clone();
    st.synthesis.budget_s = 1.0;
    h.state_mut().edit(Command::SetSettings(st), None);
    h.run();
    h.get_by_label("Add adjustable").click();
    h.run();
    let adj = h.state().doc().gait_set.adjustable.clone();
    assert_eq!(adj.len(), 1);
    assert_eq!((adj[0].name.as_str(), adj[0].step), ("l1", None));
    let v = h.state().doc().design.values[0];
    assert_eq!(adj[0].settle(v), v, "the design's own l1 is in the slot");
    assert!((adj[0].lower - 0.9 * v).abs() < 1e-9 && (adj[0].upper - 1.1 * v).abs() < 1e-9);
    h.get_by_label_contains("Adjustable l1:");
    h.get_by_label("Adjustables curve").click();
    wait_until(&mut h, "the curve", &|h| {
        h.query_all_by_label("median J").next().is_some()
    });
    h.run();
    let points = h.state_mut().gait_set_curve().expect("the curve");
    assert_eq!(points.len(), 2, "none, then l1 adjustable");
    assert!(points.iter().all(|p| p.worst_j.is_finite() && p.gaits.len() == 3));
    assert!(h.query_all_by_label(&format!("{:.5}", points[1].worst_j)).count() >= 1);
}

/// Replaces the text of the text field labelled `label` with `text` (select all, type,
/// Enter).
fn retype(h: &mut Harness<'static, ExolinkApp>, label: &str, text: &str) {
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, label).focus();
    h.run();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, label)
        .type_text(text);
    h.run();
    h.key_press(egui::Key::Enter);
    h.run();
}

/// App options that use exolink's own file browser, and a folder `lab` under `dir`
/// holding one real OpenSim motion file, `walk.mot`.
fn in_app_browser(dir: &Path) -> (PathBuf, AppOptions) {
    let lab_dir = dir.join("lab");
    std::fs::create_dir(&lab_dir).unwrap();
    std::fs::copy(lab("subject01_walk1_ik.mot"), lab_dir.join("walk.mot")).unwrap();
    let mut opts = options(dir);
    opts.dialogs = exolink::app::Dialogs::InApp;
    (lab_dir, opts)
}

#[test]
fn exolinks_own_file_browser_imports_saves_and_refuses_what_is_not_there() {
    let dir = tempfile::tempdir().unwrap();
    let (lab_dir, opts) = in_app_browser(dir.path());
    std::fs::write(lab_dir.join("notes.txt"), "not a gait").unwrap();
    let mut h = harness_with(opts);
    h.run();
    // File → Import gait…: the browser opens inside the app (no system dialog).
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Import gait…").click();
    h.run();
    assert!(h.state().dialog_open());
    h.get_by_label("Import a gait");
    retype(&mut h, "Folder", lab_dir.to_str().unwrap());
    // Only the gait kinds are listed; the gait is picked by a click and opened.
    assert!(h.query_by_label("notes.txt").is_none(), "a text file among the gaits");
    h.get_by_label("walk.mot").click();
    h.run();
    h.get_by_label("Open").click();
    h.run();
    assert!(!h.state().dialog_open());
    assert!(h.state().doc().gait.report.is_some(), "the gait was not imported");
    assert_eq!(h.state().history().undo_len(), 1);
    // A file that is not there is refused in the browser, which stays open; Cancel
    // changes nothing.
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Import gait…").click();
    h.run();
    retype(&mut h, "Folder", lab_dir.to_str().unwrap());
    retype(&mut h, "File name", "missing.mot");
    h.get_by_label("Open").click();
    h.run();
    assert!(h.state().dialog_open());
    h.get_by_label_contains("is not a file");
    h.get_by_label("Cancel").click();
    h.run();
    assert!(!h.state().dialog_open());
    assert_eq!(h.state().history().undo_len(), 1);
    // Save As into a folder typed in, under the suggested name.
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::S);
    h.run();
    h.get_by_label("Save the study as");
    retype(&mut h, "Folder", dir.path().to_str().unwrap());
    h.get_by_label("Save").click();
    h.run();
    assert!(!h.state().dialog_open());
    assert!(!h.state().history().is_dirty());
    let saved: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "exoproj"))
        .collect();
    assert_eq!(saved.len(), 1, "{saved:?}");
    assert_eq!(&exolink::io::project::load(&saved[0]).unwrap(), h.state().doc());
}

#[test]
fn without_a_system_file_dialog_the_app_says_so_and_opens_its_own() {
    // What a Linux desktop without an xdg-desktop-portal or zenity gives (as on CI):
    // the system dialog answers nothing at once. Elsewhere a real dialog would open
    // and wait for a person, so there is nothing to check here.
    let zenity = std::env::var_os("PATH").is_some_and(|p| std::env::split_paths(&p).any(|d| d.join("zenity").exists()));
    if std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some() || zenity || !cfg!(target_os = "linux") {
        eprintln!("a system file dialog may be here: not checked");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Import gait…").click();
    wait_until(&mut h, "exolink's own browser", &|h| {
        h.query_by_label("Import a gait").is_some()
    });
    assert!(
        h.state()
            .toasts()
            .iter()
            .any(|t| t.text.contains("exolink's own file browser")),
        "no word of the fallback"
    );
    // The rest of the session uses exolink's own at once.
    h.get_by_label("Cancel").click();
    h.run();
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::S);
    h.run();
    h.get_by_label("Save the study as");
}

#[test]
fn the_plots_panel_keeps_its_height_while_the_pointer_moves_on_every_tab() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let tabs = [
        "Joint angles",
        "Dyad margins",
        "Motor torque & power",
        "Energy",
        "Synthesis",
        "Co-design",
        "Every gait",
    ];
    // The tab strip's top: it moves when the panel below the canvas grows.
    let top = |h: &Harness<'static, ExolinkApp>| h.get_by_label("Joint angles").rect().min.y;
    let start = top(&h);
    for tab in tabs {
        h.get_by_label(tab).click();
        h.run();
        let before = top(&h);
        for k in 0..200 {
            // Across the canvas and over the plot, as a user's mouse goes.
            let t = k as f32 / 200.0;
            h.hover_at(egui::pos2(400.0 + 600.0 * t, 150.0 + 650.0 * t));
            h.step();
        }
        h.run();
        assert_eq!(top(&h), before, "the plots panel moved on the {tab} tab");
        assert_eq!(before, start, "the {tab} tab resized the panel");
    }
}

#[test]
fn a_fast_drag_edits_the_joint_it_started_on_and_a_stuck_joint_says_so_once() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let d = h.state().doc().design.clone();
    let g = d.linkage.joint_id("G").unwrap();
    let start = h.state().joint_screen_pos(g).expect("G is on the canvas");
    // The button goes down on G and the pointer is 30 px away by the next frame, as at
    // a normal speed: the drag is recognised only there, off the joint.
    h.drag_at(start);
    h.hover_at(start + egui::vec2(30.0, 0.0));
    h.run();
    for k in 1..=4 {
        h.hover_at(start + egui::vec2(30.0 + 2.0 * k as f32, 0.0));
        h.run();
    }
    h.drop_at(start + egui::vec2(38.0, 0.0));
    h.run();
    let x = |d: &Design| d.prepare().pose_at_phase(0.0).unwrap()[g].x;
    let after = h.state().doc().design.clone();
    assert!(
        x(&after) > x(&d) + 5.0,
        "G x {} → {}: the drag panned instead",
        x(&d),
        x(&after)
    );
    assert_eq!(h.state().history().undo_len(), 1);
    // The thigh K–H is the user's, measured: K cannot leave its circle about H. One
    // drag, one word of it, however many frames.
    let k = d.linkage.joint_id("K").unwrap();
    let at = h.state().joint_screen_pos(k).unwrap();
    let before = h.state().toasts().len();
    h.drag_at(at);
    h.run();
    for step in 1..=30 {
        h.hover_at(at + egui::vec2(0.0, -3.0 * step as f32));
        h.run();
    }
    h.drop_at(at + egui::vec2(0.0, -90.0));
    h.run();
    let said: Vec<&str> = h.state().toasts()[before..]
        .iter()
        .filter(|t| t.error)
        .map(|t| t.text.as_str())
        .collect();
    assert_eq!(said.len(), 1, "{said:?}");
}

#[test]
fn results_computed_for_other_inputs_are_marked_stale() {
    let dir = tempfile::tempdir().unwrap();
    let opts = options(dir.path());
    let mut h = Harness::builder()
        .with_size(egui::vec2(1400.0, 1600.0))
        .wgpu()
        .build_eframe(move |cc| ExolinkApp::new(cc, opts));
    h.run();
    // Room for the jobs at the bottom of the side panel.
    h.get_by_label("Dimensions").click();
    h.run();
    h.get_by_label("Optimise springs").click();
    h.step();
    wait_until(&mut h, "the spring cases", &|h| h.query_by_label("saving").is_some());
    h.run();
    assert!(h.query_by_label_contains("Stale:").is_none());
    assert!(!h.state().springs_stale());
    // The springs themselves are what the optimisation finds: turning one on changes
    // none of its inputs.
    let mut hip = h.state().doc().hip_spring.clone();
    hip.enabled = true;
    let knee = h.state().doc().knee_spring.clone();
    h.state_mut().edit(Command::SetSprings(hip, knee), None);
    h.run();
    assert!(!h.state().springs_stale());
    // Nor does a setting it does not read, such as the synthesis budget.
    let mut st = h.state().doc().settings.clone();
    st.synthesis.budget_s = 7.0;
    h.state_mut().edit(Command::SetSettings(st), None);
    h.run();
    assert!(!h.state().springs_stale());
    // Another body mass: the result is marked stale and cannot be applied.
    let mut subject = h.state().doc().subject.clone();
    subject.thesis_masses = false;
    subject.body_mass_kg = 90.0;
    h.state_mut().edit(Command::SetSubject(subject), None);
    h.run();
    assert!(h.state().springs_stale());
    h.get_by_label_contains("Stale: the design, subject, speed or hardware changed");
    let apply: Vec<_> = h.query_all_by_label("Apply").collect();
    assert!(!apply.is_empty() && apply.iter().all(|b| b.accesskit_node().is_disabled()));
    // Back to the inputs it was computed for: no longer stale.
    h.state_mut().undo();
    h.run();
    assert!(!h.state().springs_stale());
    assert!(h.query_by_label_contains("Stale:").is_none());
}

#[test]
fn warnings_in_the_summary_move_no_widget_below_them() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let mass_y = |h: &Harness<'static, ExolinkApp>| {
        h.get_by_role_and_label(egui::accesskit::Role::SpinButton, "Body mass")
            .rect()
            .min
            .y
    };
    let y0 = mass_y(&h);
    let l10 = h.state().doc().design.linkage.param_id("l10").unwrap();
    let v = h.state().doc().design.values[l10];
    // Lengths either side of D112's: its figures turn worse and better than D112's
    // (the orange lines come and go), the widgets below stay where they were.
    let mut warned = 0;
    for dv in [-12.0, -6.0, 6.0, 12.0, 0.0] {
        h.state_mut().edit(
            Command::SetParam {
                index: l10,
                value: v + dv,
            },
            None,
        );
        h.run();
        warned += usize::from(h.query_all_by_label_contains("worse than D112").next().is_some());
        assert_eq!(mass_y(&h), y0, "Body mass moved at l10 {:+}", dv);
    }
    assert!(warned > 0, "no edit made a figure worse than D112's");
    // The feasibility line says why.
    h.state_mut().edit(Command::SetParam { index: l10, value: v }, None);
    h.run();
    h.get_by_label("feasible");
}

#[test]
fn an_idle_edit_is_autosaved_without_input_and_recovers_still_linked_to_its_file() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir(&data).unwrap();
    let study = dir.path().join("mine.exoproj");
    exolink::io::project::save(&exolink::study::Document::new(Design::thesis()), &study).unwrap();
    let mut opts = options(&data);
    opts.design_path = Some(study.clone());
    let mut h = harness_with(opts);
    h.run();
    assert_eq!(h.state().window_title_text(), "mine.exoproj — exolink");
    let l3 = h.state().doc().design.linkage.param_id("l3").unwrap();
    h.state_mut().edit(Command::SetParam { index: l3, value: 88.5 }, None);
    h.run();
    assert_eq!(h.state().window_title_text(), "mine.exoproj • — exolink");
    let autosaves = || -> Vec<PathBuf> {
        std::fs::read_dir(&data)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "exoproj"))
            .collect()
    };
    assert!(autosaves().is_empty(), "autosaved at once");
    // Nothing else will repaint: the app has asked for the frame its autosave needs.
    let delay = h.output().viewport_output[&egui::ViewportId::ROOT].repaint_delay;
    assert!(
        delay > std::time::Duration::ZERO && delay <= std::time::Duration::from_secs(2),
        "{delay:?}"
    );
    // That frame, 2.5 s later and with no input: the edit is autosaved.
    h.state_mut().set_clock(Clock::Fixed(2.5));
    h.step();
    assert_eq!(autosaves().len(), 1);
    // Undo back to the saved state: nothing unsaved, and the title says so.
    h.state_mut().undo();
    h.run();
    assert!(!h.state().history().is_dirty());
    assert_eq!(h.state().window_title_text(), "mine.exoproj — exolink");
    h.state_mut().redo();
    h.run();
    // The instance goes without a clean exit; the next recovers the work, still the
    // study of mine.exoproj (unsaved).
    drop(h);
    let mut next = harness(&data);
    next.run();
    next.get_by_label("Recover").click();
    next.run();
    assert_eq!(next.state().doc().design.value("l3"), Some(88.5));
    assert!(next.state().history().is_dirty());
    assert_eq!(next.state().window_title_text(), "mine.exoproj • — exolink");
    assert!(
        next.state().toasts().iter().any(|t| t.text.contains("mine.exoproj")),
        "the recovery does not name the file"
    );
}

#[test]
fn the_animation_keeps_real_time_the_scrub_shows_at_once_and_a_gif_exports_in_the_background() {
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("cycle.gif");
    let mut opts = options(dir.path());
    opts.dialogs =
        exolink::app::Dialogs::Scripted(std::sync::Arc::new(std::sync::Mutex::new(vec![gif.clone()].into())));
    // Six frames a second, as on a software renderer.
    let mut h = Harness::builder()
        .with_size(egui::vec2(1400.0, 900.0))
        .with_step_dt(1.0 / 6.0)
        .wgpu()
        .build_eframe(move |cc| ExolinkApp::new(cc, opts));
    h.run();
    h.get_by_label_contains("Play").click();
    h.run_steps(1);
    let p0 = h.state().anim.phase;
    h.run_steps(3);
    let p1 = h.state().anim.phase;
    // Half a second at 1.00 × walking: 0.5 s of the 1.074 s cycle.
    approx::assert_abs_diff_eq!((p1 - p0).rem_euclid(1.0), 0.5 / 1.074, epsilon = 1e-6);
    h.get_by_label_contains("Pause").click();
    h.run();
    // The status line shows where the scrub left the phase, without another input.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "gait %")
        .set_value_accesskit(25.0);
    h.run();
    h.get_by_label("gait 25.0 %");
    // The height not given reads so, not 0.000 m.
    let height = h.get_by_role_and_label(egui::accesskit::Role::SpinButton, "Height");
    assert_eq!(height.accesskit_node().value().as_deref(), Some("not given"));
    // File → Export → GIF: written on a thread of its own, then said.
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Export").click();
    h.run();
    h.get_by_label_contains("GIF").click();
    h.step();
    wait_until(&mut h, "the GIF", &|h| !h.state().exporting());
    h.run();
    assert!(
        h.state()
            .toasts()
            .iter()
            .any(|t| t.text.starts_with("Exported") && !t.error)
    );
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
}

#[test]
fn shift_makes_a_parameter_slider_fine() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let l3 = h.state().doc().design.linkage.param_id("l3").unwrap();
    let drag = |h: &mut Harness<'static, ExolinkApp>, shift: bool| {
        let v = h.state().doc().design.values[l3];
        let slider = h.get_by_role_and_label(egui::accesskit::Role::Slider, "l3").rect();
        let at = slider.center();
        let held = if shift {
            egui::Modifiers::SHIFT
        } else {
            egui::Modifiers::NONE
        };
        h.event(egui::Event::ModifiersChanged(held));
        h.drag_at(at);
        h.run();
        h.hover_at(at + egui::vec2(20.0, 0.0));
        h.run();
        h.drop_at(at + egui::vec2(20.0, 0.0));
        h.run();
        h.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
        h.run();
        h.state().doc().design.values[l3] - v
    };
    // With Shift, 20 px of motion is a tenth of 20 px of the slider's range, with no
    // jump to where the button went down.
    let fine = drag(&mut h, true);
    let p = &h.state().doc().design.linkage.params[l3];
    let width = f64::from(
        h.get_by_role_and_label(egui::accesskit::Role::Slider, "l3")
            .rect()
            .width(),
    );
    let want = 0.1 * 20.0 * (p.upper - p.lower) / width;
    assert!(
        (fine - want).abs() < 0.25 * want,
        "with Shift {fine} mm against {want} mm"
    );
    // Without: the slider's own motion, ten times as far or more.
    h.state_mut().undo();
    h.run();
    let coarse = drag(&mut h, false);
    assert!(coarse.abs() > 5.0 * fine, "{coarse} mm against {fine} mm with Shift");
}

#[test]
fn save_in_the_unsaved_changes_box_carries_on_once_the_file_is_chosen() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir(&data).unwrap();
    let mut opts = options(&data);
    opts.dialogs = exolink::app::Dialogs::InApp;
    let mut h = harness_with(opts);
    h.run();
    let l3 = h.state().doc().design.linkage.param_id("l3").unwrap();
    h.state_mut().edit(Command::SetParam { index: l3, value: 88.5 }, None);
    h.run();
    // Autosaved after its pause, so there is an autosave for New to clear.
    h.state_mut().set_clock(Clock::Fixed(3.0));
    h.step();
    let autosaves = || std::fs::read_dir(&data).unwrap().count();
    assert_eq!(autosaves(), 1);
    // New asks; Save opens the browser (the study has no file yet), whose answer comes
    // frames later: the New waits for it.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::N);
    h.run();
    h.get_by_label("Unsaved changes");
    h.get_by_label("Save").click();
    h.run();
    h.get_by_label("Save the study as");
    retype(&mut h, "Folder", dir.path().to_str().unwrap());
    // Enter in the name saves (as the Save button does); the file kind is added, and
    // the New then happens.
    retype(&mut h, "File name", "kept");
    h.run();
    let kept = dir.path().join("kept.exoproj");
    assert_eq!(
        exolink::io::project::load(&kept).unwrap().design.value("l3"),
        Some(88.5)
    );
    assert_eq!(h.state().doc(), &exolink::study::Document::new(Design::thesis()));
    assert!(!h.state().history().is_dirty());
    assert_eq!(autosaves(), 0, "the saved work's autosave is left behind");
    // Saving onto an existing file asks for a second Save.
    h.state_mut().edit(Command::SetParam { index: l3, value: 90.0 }, None);
    h.run();
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::S);
    h.run();
    retype(&mut h, "Folder", dir.path().to_str().unwrap());
    // (Enter in the name is the first Save.)
    retype(&mut h, "File name", "kept.exoproj");
    h.get_by_label_contains("exists: Save again to replace it");
    assert_eq!(
        exolink::io::project::load(&kept).unwrap().design.value("l3"),
        Some(88.5)
    );
    h.get_by_label("Save").click();
    h.run();
    assert_eq!(
        exolink::io::project::load(&kept).unwrap().design.value("l3"),
        Some(90.0)
    );
}

/// The Schwartz et al. (2008) free-speed means (phase %, hip °, knee °), parsed here.
fn schwartz_means(speed: &str) -> Vec<[f64; 3]> {
    let path = common::normative(&format!("schwartz2008_{speed}_sagittal_hip_knee.csv"));
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.trim().parse().unwrap()).collect();
            [v[0], v[1], v[3]]
        })
        .collect()
}

#[test]
fn a_failed_import_opens_the_choices_and_the_group_chosen_there_imports() {
    use rust_xlsxwriter::Workbook;
    let dir = tempfile::tempdir().unwrap();
    let book_path = dir.path().join("normative.xlsx");
    let speeds = ["Slow", "Free", "Fast"];
    let mut book = Workbook::new();
    let sheet = book.add_worksheet();
    let phases: Vec<f64> = schwartz_means("Free").iter().map(|r| r[0]).collect();
    for (c, h) in ["Label", "Context", "Axis", "StatType", "Condition"].iter().enumerate() {
        sheet.write_string(0, c as u16, *h).unwrap();
    }
    for (c, p) in phases.iter().enumerate() {
        sheet.write_number(0, 5 + c as u16, *p).unwrap();
    }
    let mut r = 1;
    for s in speeds {
        let t = schwartz_means(s);
        for (label, j) in [("HipAngles", 1), ("KneeAngles", 2)] {
            for (c, k) in [label, "Overall", "X", "mean", s].iter().enumerate() {
                sheet.write_string(r, c as u16, *k).unwrap();
            }
            for (c, row) in t.iter().enumerate() {
                sheet.write_number(r, 5 + c as u16, row[j]).unwrap();
            }
            r += 1;
        }
    }
    book.save(&book_path).unwrap();
    let mut h = scripted(dir.path(), vec![book_path.clone()]);
    h.run();
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Import gait…").click();
    h.run();
    h.run();
    // The plain import fails (three groups): the window says why and offers them.
    h.get_by_label("Import a gait: choices");
    assert!(
        h.query_all_by_label_contains("several groups").count() >= 2,
        "the reason is shown in the toast and the window"
    );
    h.get_by_label("Free").click();
    h.run();
    h.get_by_label("Import").click();
    h.run();
    h.run();
    assert!(
        h.query_by_label("Import a gait: choices").is_none(),
        "the window closes once imported"
    );
    let doc = h.state().doc().clone();
    let free = schwartz_means("Free");
    let g = &doc.gait.gait;
    for (k, ph) in g.phases.iter().enumerate() {
        if let Some(row) = free.iter().find(|r| (r[0] - 100.0 * ph).abs() < 1e-9) {
            assert!(
                (g.joints[0].values_rad[k] - row[1].to_radians()).abs() < 1e-9,
                "hip at {ph}"
            );
            assert!(
                (g.joints[1].values_rad[k] - row[2].to_radians()).abs() < 1e-9,
                "knee at {ph}"
            );
        }
    }
    assert_eq!(h.state().history().undo_len(), 1, "one undo step");
}

#[test]
fn force_plates_chosen_in_the_import_window_place_the_strides() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = scripted(
        dir.path(),
        vec![lab("subject01_walk1_ik.mot"), lab("subject01_walk1_grf.mot")],
    );
    h.run();
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Import gait with options…").click();
    h.run();
    h.get_by_label("Import a gait: choices");
    h.get_by_label("Choose force file…").click();
    h.run();
    h.run();
    assert!(
        h.query_by_label_contains("force plates in subject01_walk1_grf.mot")
            .is_some()
    );
    h.get_by_label("Import").click();
    h.run();
    let report = h.state().doc().gait.report.clone().expect("an import report");
    assert!(report.stride_from.contains("force-plate"), "{}", report.stride_from);
    assert!((report.stride[0] - 0.618).abs() < 0.002, "{:?}", report.stride);
}

#[test]
fn a_paused_synthesis_time_stands_still_and_a_finished_one_says_no_population_share() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    let settings = exolink::synthesis::Settings {
        generations: Some(20),
        budget: None,
        seed: 3,
        polish_evaluations: 0,
        ..Default::default()
    };
    start_synthesis_paused_at(&mut h, settings, 10, Some(3.8));
    let status = |h: &Harness<'static, ExolinkApp>| {
        h.get_by_label_contains("evaluations/s")
            .accesskit_node()
            .value()
            .unwrap_or_default()
    };
    h.run();
    assert!(status(&h).ends_with(", 3.8 s"), "{}", status(&h));
    // Fourteen seconds paused: the time shown does not move.
    h.state_mut().set_clock(Clock::Fixed(18.1));
    h.run();
    assert!(status(&h).ends_with(", 3.8 s"), "paused time counted: {}", status(&h));
    assert!(
        h.query_by_label_contains("this generation").is_some(),
        "a running run's population share"
    );
    h.get_by_label("Resume").click();
    h.step();
    let t = std::time::Instant::now();
    while h.state().synthesis_running() {
        assert!(t.elapsed().as_secs() < 120, "synthesis did not finish");
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    h.run();
    // The app's clock stood at 18.1 s from the pause to the end: the run's time is the
    // 3.8 s before the pause, not the 18.1 s since the start.
    assert!(status(&h).ends_with(", 3.8 s"), "{}", status(&h));
    assert!(
        h.query_by_label_contains("% feasible").is_none(),
        "a finished run shows no population share"
    );
    h.get_by_label_contains("best J");
}

#[test]
fn the_scrub_bar_shows_its_phase_with_one_decimal_and_its_label_whole_at_1024_wide() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.set_size(egui::vec2(1024.0, 700.0));
    h.run();
    for (value, shown) in [(12.3456, " 12.3"), (50.0, " 50.0"), (7.25, "  7.2")] {
        h.get_by_role_and_label(egui::accesskit::Role::Slider, "gait %")
            .set_value_accesskit(value);
        h.run();
        h.get_by_label(shown);
    }
    // The slider's text lies wholly inside the window.
    // Its name and the slider lie wholly inside the window.
    let slider = h.get_by_role_and_label(egui::accesskit::Role::Slider, "gait %").rect();
    assert!(
        slider.max.x <= 1024.0,
        "the slider runs past the window's edge: {slider:?}"
    );
    // The phase and the slider's name come before it, on its row.
    let phase = h.get_by_label("  7.2").rect();
    assert!(
        phase.max.x <= slider.min.x && phase.center().y > slider.min.y && phase.center().y < slider.max.y,
        "{phase:?} {slider:?}"
    );
}

#[test]
fn an_empty_screen_folder_invites_a_run_and_a_cancelled_screen_says_how_to_resume() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("empty");
    std::fs::create_dir(&folder).unwrap();
    let mut h = scripted(dir.path(), vec![folder.clone()]);
    h.run();
    h.get_by_label("Choose type…").click();
    h.run_steps(2);
    h.get_by_label("Screen").click();
    h.run_steps(2);
    h.get_by_label("Choose folder…").click();
    wait_until(&mut h, "the empty folder's invitation", &|h| {
        h.query_by_label_contains("No screen in this folder yet: Run screen")
            .is_some()
    });
    assert!(h.query_by_label_contains("not an atlas screen folder").is_none());
    h.get_by_label("Run screen").click();
    h.run_steps(2);
    // Running: legs of the plan and how long, never the folder's old state.
    wait_until(&mut h, "the screen's progress", &|h| {
        h.query_by_label_contains("of 360 legs").is_some()
    });
    assert!(h.query_by_label_contains("No screen in this folder yet").is_none());
    h.get_by_label("Cancel screen").click();
    wait_until(&mut h, "the cancelled screen's word", &|h| {
        h.state()
            .toasts()
            .iter()
            .any(|t| t.text.contains("Screen cancelled after") && t.text.contains("Run screen resumes it"))
    });
    wait_until(&mut h, "the folder's state after the cancel", &|h| {
        h.query_by_label_contains("of 360 legs: Run screen resumes it")
            .is_some()
    });
}

#[test]
fn spring_optimisation_from_the_run_menu_shows_its_results_in_the_energy_tab() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.run();
    h.get_by_label("Run").click();
    h.run();
    h.get_by_label("Spring optimisation").click();
    h.step();
    // The Energy tab comes forward and says the optimisation runs…
    assert_eq!(h.state().plot_tab(), exolink::app::PlotTab::Energy);
    h.get_by_label_contains("Optimising springs");
    // …then shows the optimised cases as bars of their own.
    wait_until(&mut h, "the optimised cases", &|h| {
        h.query_by_label_contains("Optimising springs").is_none()
            && h.query_all_by_label_contains("optimised (thesis cases)").count() >= 1
    });
}

#[test]
fn in_exolinks_own_browser_enter_in_the_name_and_a_double_click_choose_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (lab_dir, opts) = in_app_browser(dir.path());
    std::fs::copy(lab("subject01_walk_IK.mot"), lab_dir.join("other.mot")).unwrap();
    // Frames 50 ms apart, as a real display's are at most: two clicks a frame apart
    // are then a double-click (the default 0.25 s steps are too slow for one).
    let mut h = Harness::builder()
        .with_size(egui::vec2(1400.0, 900.0))
        .with_step_dt(0.05)
        .wgpu()
        .build_eframe(move |cc| ExolinkApp::new(cc, opts));
    h.run();
    let import = |h: &mut Harness<'static, ExolinkApp>| {
        h.get_by_label("File").click();
        h.run();
        h.get_by_label("Import gait…").click();
        h.run();
        assert!(h.state().dialog_open());
        retype(h, "Folder", lab_dir.to_str().unwrap());
    };
    // The name typed, then Enter (what `retype` ends with): chosen.
    import(&mut h);
    retype(&mut h, "File name", "walk.mot");
    assert!(!h.state().dialog_open(), "Enter in the file name did not choose it");
    assert_eq!(h.state().history().undo_len(), 1);
    // A double-click on another file: chosen.
    import(&mut h);
    let at = h.get_by_label("other.mot").rect().center();
    h.hover_at(at);
    h.step();
    // Two clicks a frame apart.
    for _ in 0..2 {
        for pressed in [true, false] {
            h.event(egui::Event::PointerButton {
                pos: at,
                button: egui::PointerButton::Primary,
                pressed,
                modifiers: egui::Modifiers::NONE,
            });
        }
        h.step();
    }
    h.run();
    assert!(!h.state().dialog_open(), "a double-click on the file did not choose it");
    assert_eq!(h.state().history().undo_len(), 2);
}

#[test]
fn a_clutched_springs_window_and_a_long_design_name_stay_inside_the_design_panel() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path());
    h.set_size(egui::vec2(1024.0, 700.0));
    h.run();
    let mut d = h.state().doc().design.clone();
    d.name = "atlas leg 8-119 mode 0101 (screen rank 4, co-designed) with a name longer than any panel".into();
    h.state_mut().edit(Command::ReplaceDesign(d), None);
    h.state_mut().edit(
        Command::SetSpring(
            SpringJoint::Knee,
            SpringSetting {
                enabled: true,
                clutched: true,
                t_on_percent: 75.0,
                t_off_percent: 25.0,
                k_nm_per_rad: 8.0,
                rest_rad: 0.0,
            },
        ),
        None,
    );
    h.run();
    let edge = h.state().canvas_rect().unwrap().min.x;
    h.query_all_by_label_contains("engaged 50.0 % of the cycle, through the cycle's end")
        .last()
        .unwrap()
        .scroll_to_me();
    h.run();
    let lines: Vec<egui::Rect> = h
        .query_all_by_label_contains("engaged 50.0 % of the cycle, through the cycle's end")
        .map(|n| n.rect())
        .collect();
    assert!(!lines.is_empty());
    for r in lines {
        assert!(
            r.max.x <= edge,
            "the springs' line runs past the panel: {r:?} (panel ends at {edge})"
        );
    }
    // The panel's heading (the status bar at the foot names the design too).
    let title = h
        .query_all_by_label_contains("with a name longer than any panel")
        .map(|n| n.rect())
        .min_by(|a, b| a.min.y.total_cmp(&b.min.y))
        .unwrap();
    assert!(
        title.max.x <= edge,
        "the title runs past the panel: {title:?} (panel ends at {edge})"
    );
}

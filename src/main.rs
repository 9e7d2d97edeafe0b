//! The `exolink` command: the desktop app (with no arguments) and headless subcommands.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use exolink::evaluate::{DEFAULT_SWEEP_SAMPLES, Evaluation, Evaluator, evaluate};
use exolink::synthesis::Settings;
use exolink::{Design, Gait};
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};

/// Design tool for one-degree-of-freedom planar linkages that drive several joints from
/// one motor, above all hip–knee leg exoskeletons for gait rehabilitation.
#[derive(Parser, Debug)]
#[command(name = "exolink", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Open the desktop app (what `exolink` with no arguments does).
    Gui {
        /// Design file to open; the thesis design D112 when omitted.
        design: Option<PathBuf>,
    },
    /// Render a design at a gait phase to a PNG with exolink's wgpu renderer, without a
    /// window (a GPU, or Mesa's lavapipe on machines without one).
    Render {
        /// Design file (JSON); the thesis design D112 when omitted.
        design: Option<PathBuf>,
        /// Gait phase in [0, 1).
        #[arg(long, default_value_t = 0.0)]
        phase: f64,
        /// Image size WIDTHxHEIGHT in pixels.
        #[arg(long, default_value = "800x600")]
        size: String,
        /// Output PNG file.
        #[arg(long)]
        out: PathBuf,
        /// Render this many times and report the time per frame.
        #[arg(long, default_value_t = 1)]
        repeat: usize,
    },
    /// Evaluate a design against a reference gait: objective J, joint errors, limits,
    /// Grashof class of each four-bar loop, assembly and singularity margins.
    Analyze {
        /// Design file (JSON); the embedded thesis design D112 when omitted.
        design: Option<PathBuf>,
        /// Reference gait as CSV (phase %, then one column per joint in 1e-2 rad);
        /// the embedded thesis gait (Bovi et al. 2011) when omitted.
        #[arg(long)]
        gait: Option<PathBuf>,
        /// Crank positions in the whole-revolution sweep.
        #[arg(long, default_value_t = DEFAULT_SWEEP_SAMPLES)]
        samples: usize,
        /// Singularity margin ξ (mm) for the feasibility verdict.
        #[arg(long, default_value_t = 5.0)]
        xi: f64,
        /// Print one JSON object instead of the readable report.
        #[arg(long)]
        json: bool,
    },
    /// List candidate linkage types from type synthesis: the leg family (thesis Fig.
    /// 4.6) and the successive-output family (thesis Figs. 3.1–3.3).
    Types {
        /// Successive-output types with this many outputs.
        #[arg(long, conflicts_with = "leg")]
        outputs: Option<usize>,
        /// The leg family only.
        #[arg(long)]
        leg: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Write one schematic SVG per type and an `index.html` catalogue into DIR.
        #[arg(long, value_name = "DIR")]
        svg: Option<PathBuf>,
    },
    /// Dimensional synthesis of one design against a reference gait.
    Synth(SynthArgs),
    /// The thesis's design procedure: the hip four-bar first, then every knee
    /// candidate from type synthesis, ranked like thesis Table 4.3.
    Procedure(ProcedureArgs),
    /// Inverse dynamics over one cycle: motor torque, energy and actuator sizing.
    Dynamics(DynamicsArgs),
    /// Optimise clutched springs at hip and knee for minimum motor energy (thesis
    /// cases none, hip, knee, both).
    Springs(SpringsArgs),
    /// Export a design: design JSON, a full cycle as CSV, an SVG drawing, a DXF for
    /// manufacture, an animated GIF of one cycle, or an HTML report.
    Export(ExportArgs),
    /// Reference gaits: import from CSV, OpenSim (.mot/.sto) or C3D.
    #[command(subcommand)]
    Gait(GaitCommand),
    /// Predictive dynamics (thesis Chapters 6–7): B-spline crank motion and spring
    /// parameters optimised together by SQP with multistart.
    Pd(PdArgs),
    /// The thesis's pendulum-leg study (Chapter 6) at 1/4, 1/2, 3/4 and 1 × speed.
    Pendulum {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Benchmarks of the synthesis (evaluation rate, time to the thesis's J, best J in
    /// a budget).
    Bench(BenchArgs),
}

/// Options of `exolink procedure`.
#[derive(clap::Args, Debug)]
struct ProcedureArgs {
    /// Outputs to synthesise: `hip` (the four-bar only) or `hip,knee`.
    #[arg(long, default_value = "hip,knee")]
    outputs: String,
    /// Try the whole leg family (54 designs) instead of the thesis's 14.
    #[arg(long)]
    all: bool,
    /// Stop at the first acceptable design instead of running every candidate.
    #[arg(long)]
    first: bool,
    /// Time for the hip four-bar.
    #[arg(long, default_value = "5s", value_parser = parse_duration)]
    hip_budget: std::time::Duration,
    /// Time per knee candidate.
    #[arg(long, default_value = "10s", value_parser = parse_duration)]
    budget: std::time::Duration,
    /// Largest acceptable max error of the hip (rad).
    #[arg(long, default_value_t = 0.1)]
    max_hip_error: f64,
    /// Largest acceptable max error of the knee (rad).
    #[arg(long, default_value_t = 0.15)]
    max_knee_error: f64,
    /// Singularity margin ξ (mm).
    #[arg(long, default_value_t = 5.0)]
    xi: f64,
    /// Largest link length (mm).
    #[arg(long)]
    max_link: Option<f64>,
    /// The user's thigh length (mm).
    #[arg(long)]
    thigh: Option<f64>,
    /// Reference gait CSV.
    #[arg(long)]
    gait: Option<PathBuf>,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write `results.csv` and one design file per candidate into DIR.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the table as JSON.
    #[arg(long)]
    json: bool,
}

/// Options of `exolink export`.
#[derive(clap::Args, Debug)]
struct ExportArgs {
    /// Design file (default: the thesis design D112).
    design: Option<PathBuf>,
    /// What to write.
    #[arg(long, value_parser = ["json", "csv", "svg", "dxf", "gif", "report"])]
    format: String,
    /// Gait phase (0–1) for drawings.
    #[arg(long, default_value_t = 0.0)]
    phase: f64,
    /// Speed (fraction of normal walking) for dynamics in the CSV, GIF and report.
    #[arg(long, default_value_t = 0.25)]
    speed: f64,
    /// Samples per cycle in the CSV.
    #[arg(long, default_value_t = 360)]
    samples: usize,
    /// DXF: width of each link outline (mm).
    #[arg(long, default_value_t = 20.0)]
    link_width: f64,
    /// DXF: hole diameter at the joints (mm).
    #[arg(long, default_value_t = 6.0)]
    hole: f64,
    /// GIF: frames per cycle.
    #[arg(long, default_value_t = 48)]
    frames: usize,
    /// GIF size WIDTHxHEIGHT in pixels.
    #[arg(long, default_value = "480x400")]
    size: String,
    /// Reference gait for the report.
    #[arg(long)]
    gait: Option<PathBuf>,
    /// Output file.
    #[arg(long)]
    out: PathBuf,
}

/// `exolink gait …`.
#[derive(Subcommand, Debug)]
enum GaitCommand {
    /// Read joint angles, cut one stride, resample to the phase grid, check, show what
    /// was done, and write an `exolink-gait` JSON file for `analyze`/`synth --gait`.
    Import {
        /// CSV (time or phase column, hip and knee columns), .mot/.sto or .c3d.
        file: PathBuf,
        /// Which leg.
        #[arg(long, default_value = "right", value_parser = ["right", "left"])]
        side: String,
        /// Hip column (default: found by name).
        #[arg(long)]
        hip: Option<String>,
        /// Knee column (default: found by name).
        #[arg(long)]
        knee: Option<String>,
        /// Angle unit (default: stated in the file or detected).
        #[arg(long, value_parser = ["deg", "rad"])]
        units: Option<String>,
        /// One stride T0:T1 in the file's time (s).
        #[arg(long, value_name = "T0:T1")]
        stride: Option<String>,
        /// Phase points (21 = every 5 %).
        #[arg(long, default_value_t = 21)]
        points: usize,
        /// The subject's thigh length (mm), kept with the gait.
        #[arg(long)]
        thigh: Option<f64>,
        /// The subject's body mass (kg).
        #[arg(long)]
        body_mass: Option<f64>,
        /// The subject's height (m).
        #[arg(long)]
        height: Option<f64>,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Options shared by the dynamics commands.
#[derive(clap::Args, Debug)]
struct DynamicsArgs {
    /// Design file (default: the thesis design D112 with thesis Table 7.2 masses).
    design: Option<PathBuf>,
    /// Crank speed as a fraction of normal walking (normal cycle 1.074 s).
    #[arg(long, default_value_t = 0.25)]
    speed: f64,
    /// Samples per cycle.
    #[arg(long, default_value_t = 720)]
    samples: usize,
    /// Viscous friction at every joint (N·m·s/rad).
    #[arg(long, default_value_t = 0.0)]
    viscous: f64,
    /// Coulomb friction torque at every joint (N·m).
    #[arg(long, default_value_t = 0.0)]
    coulomb: f64,
    /// Body mass (kg) for the human-segment model (de Leva) of designs without Table 7.2
    /// masses; default: the thesis's subject (Table 4.4 thigh and shank masses).
    #[arg(long)]
    body_mass: Option<f64>,
    /// Battery capacity (W·h) for a runtime estimate.
    #[arg(long)]
    battery_wh: Option<f64>,
    /// Drivetrain efficiency (0–1] for the runtime estimate.
    #[arg(long, default_value_t = 0.7)]
    efficiency: f64,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Options of `exolink springs`.
#[derive(clap::Args, Debug)]
struct SpringsArgs {
    #[command(flatten)]
    dynamics: DynamicsArgs,
    /// Which case: none, hip, knee, both or all.
    #[arg(long, default_value = "all", value_parser = ["none", "hip", "knee", "both", "all"])]
    case: String,
    /// Unclutched (always engaged) springs instead of clutched ones.
    #[arg(long)]
    unclutched: bool,
    /// Release clutched springs with an exact step instead of the thesis's smooth one.
    #[arg(long)]
    step: bool,
    /// Largest stiffness (N·m/rad for torsional, N/m for linear springs; default 100 N·m/rad, thesis eq. 6.13, or 20 000 N/m).
    #[arg(long)]
    k_max: Option<f64>,
    /// Linear extension springs on the strap-on frame of thesis Table 5.1 instead of
    /// torsional springs.
    #[arg(long)]
    linear: bool,
    /// Clutched springs per joint (engagement windows per cycle): 1 or 2.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    windows: u8,
}

/// Options of `exolink pd`.
#[derive(clap::Args, Debug)]
struct PdArgs {
    #[command(flatten)]
    dynamics: DynamicsArgs,
    /// Springs: none, hip, knee or both.
    #[arg(long, default_value = "none", value_parser = ["none", "hip", "knee", "both"])]
    case: String,
    /// Let the linkage run ahead or behind the reference timing by up to this fraction
    /// of the cycle (a variable-speed motor); default: the thesis's exact timing.
    #[arg(long)]
    timing_tolerance: Option<f64>,
    /// SQP starts.
    #[arg(long, default_value_t = 6)]
    starts: usize,
}

/// Options of `exolink bench`.
#[derive(clap::Args, Debug)]
struct BenchArgs {
    /// Seeds for the time-to-target measurement.
    #[arg(long, default_value_t = 5)]
    seeds: u64,
    /// Budget for the best-J measurement.
    #[arg(long, default_value = "30s", value_parser = parse_duration)]
    budget: std::time::Duration,
    /// Also run the best-J measurement with links ≤ 400 mm.
    #[arg(long)]
    compact: bool,
}

/// Options of `exolink synth`.
#[derive(clap::Args, Debug)]
struct SynthArgs {
    /// A design code from `exolink types` (e.g. D112) or a design file.
    #[arg(long, default_value = "D112")]
    design: String,
    /// Optimiser: `de` (differential evolution) or `ga` (genetic algorithm).
    #[arg(long, default_value = "de", value_parser = ["de", "ga"])]
    method: String,
    /// Random seed; the same seed gives the same result on any number of threads.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Time budget, e.g. 30s, 500ms, 2m.
    #[arg(long, default_value = "30s", value_parser = parse_duration)]
    budget: std::time::Duration,
    /// Stop after this many generations (also).
    #[arg(long)]
    generations: Option<usize>,
    /// Population size.
    #[arg(long, default_value_t = 48)]
    population: usize,
    /// Stop once a feasible design reaches this J (rad²).
    #[arg(long)]
    target: Option<f64>,
    /// Singularity margin ξ (mm).
    #[arg(long, default_value_t = 5.0)]
    xi: f64,
    /// Largest link length (mm).
    #[arg(long)]
    max_link: Option<f64>,
    /// Largest extent of the moving linkage in x or y (mm).
    #[arg(long)]
    max_extent: Option<f64>,
    /// The user's thigh length (mm), for leg designs.
    #[arg(long)]
    thigh: Option<f64>,
    /// Bounds override for one parameter, in its unit: NAME=LOW:HIGH (repeatable).
    #[arg(long = "bound", value_name = "NAME=LOW:HIGH", value_parser = parse_bound)]
    bounds: Vec<(String, f64, f64)>,
    /// Reference gait CSV (default: thesis Table 4.1).
    #[arg(long)]
    gait: Option<PathBuf>,
    /// Nelder–Mead polish evaluations at the end (0 = none).
    #[arg(long, default_value_t = 3000)]
    polish: usize,
    /// Polish the population's best with Levenberg–Marquardt every N generations (0 = never).
    #[arg(long, default_value_t = Settings::default().local_search_every)]
    local_search_every: usize,
    /// Restart the population after N generations without improvement (0 = never).
    #[arg(long, default_value_t = Settings::default().restart_after)]
    restart_after: usize,
    /// Write the result as a design file.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the result as JSON instead of the report.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn parse_bound(s: &str) -> Result<(String, f64, f64), String> {
    let err = || format!("`{s}` is not NAME=LOW:HIGH (e.g. l10=100:400)");
    let (name, range) = s.split_once('=').ok_or_else(err)?;
    let (lo, hi) = range.split_once(':').ok_or_else(err)?;
    let lo: f64 = lo.trim().parse().map_err(|_| err())?;
    let hi: f64 = hi.trim().parse().map_err(|_| err())?;
    Ok((name.trim().to_string(), lo, hi))
}

fn parse_duration(s: &str) -> Result<std::time::Duration, String> {
    let s = s.trim();
    let (num, unit) = match s.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => s.split_at(i),
        None => (s, "s"),
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a duration like 30s, 500ms or 2m"))?;
    let secs = match unit {
        "ms" => v / 1000.0,
        "s" => v,
        "m" | "min" => v * 60.0,
        "h" => v * 3600.0,
        _ => return Err(format!("unknown unit `{unit}` in `{s}` (use ms, s, m or h)")),
    };
    if !(secs.is_finite() && secs >= 0.0) {
        return Err(format!("`{s}` is not a usable duration"));
    }
    std::time::Duration::try_from_secs_f64(secs).map_err(|_| format!("`{s}` is too long a duration"))
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // One line per cause, no backtrace: these are users' errors, not ours.
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None if cfg!(feature = "gui") => gui(None),
        None => {
            // A build without the app: the bare command explains itself.
            use clap::CommandFactory;
            Cli::command().print_help()?;
            println!();
            Ok(())
        }
        Some(Command::Gui { design }) => gui(design),
        Some(Command::Render {
            design,
            phase,
            size,
            out,
            repeat,
        }) => render(design.as_deref(), phase, &size, &out, repeat),
        Some(Command::Analyze {
            design,
            gait,
            samples,
            xi,
            json,
        }) => analyze(design.as_deref(), gait.as_deref(), samples, xi, json),
        Some(Command::Types {
            outputs,
            leg,
            json,
            svg,
        }) => types(outputs, leg, json, svg.as_deref()),
        Some(Command::Synth(a)) => synth(&a),
        Some(Command::Procedure(a)) => procedure(&a),
        Some(Command::Bench(a)) => bench(&a),
        Some(Command::Dynamics(a)) => dynamics(&a),
        Some(Command::Springs(a)) => springs(&a),
        Some(Command::Pd(a)) => pd(&a),
        Some(Command::Gait(g)) => gait_command(g),
        Some(Command::Export(a)) => export(&a),
        Some(Command::Pendulum { json }) => pendulum(json),
    }
}

/// Loads the design at `path`, or the embedded thesis design.
/// Opens the desktop app.
#[cfg(feature = "gui")]
fn gui(design: Option<PathBuf>) -> Result<()> {
    use exolink::app::{APP_ID, AppOptions, ExolinkApp};
    if let Some(p) = &design {
        // Fail here, in the terminal, rather than in a window that cannot open it.
        load_design(Some(p))?;
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("exolink")
            .with_app_id(APP_ID)
            .with_inner_size([1400.0, 900.0])
            .with_min_inner_size([800.0, 560.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        APP_ID,
        options,
        Box::new(move |cc| {
            Ok(Box::new(ExolinkApp::new(
                cc,
                AppOptions {
                    design_path: design,
                    ..AppOptions::default()
                },
            )))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}

#[cfg(not(feature = "gui"))]
fn gui(_design: Option<PathBuf>) -> Result<()> {
    anyhow::bail!("this exolink was built without the `gui` feature; run a subcommand (see --help)")
}

/// `exolink render`.
#[cfg(feature = "gui")]
fn render(design: Option<&Path>, phase: f64, size: &str, out: &Path, repeat: usize) -> Result<()> {
    anyhow::ensure!(phase.is_finite(), "--phase must be a number");
    let (w, h) = size
        .split_once('x')
        .context("--size must be WIDTHxHEIGHT, e.g. 800x600")?;
    let (w, h): (u32, u32) = (
        w.trim().parse().context("--size width")?,
        h.trim().parse().context("--size height")?,
    );
    let design = load_design(design)?;
    let t0 = std::time::Instant::now();
    let gpu = exolink::render::Gpu::new()?;
    let setup = t0.elapsed();
    let (scene, view) = exolink::render::design_scene(&design, phase, w, h)?;
    let mut times = Vec::new();
    let mut rgba = Vec::new();
    for _ in 0..repeat.max(1) {
        let t = std::time::Instant::now();
        rgba = exolink::render::render_rgba(&gpu, &scene, &view, w, h)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let png = exolink::render::encode_png(&rgba, w, h).map_err(|e| anyhow::anyhow!("PNG encoding: {e}"))?;
    exolink::design::write_atomic(out, &png).with_context(|| format!("cannot write {}", out.display()))?;
    times.sort_by(f64::total_cmp);
    println!(
        "wrote {} ({w}×{h}, {} shapes) on {}; device setup {:.0} ms, frame {:.1} ms (median of {})",
        out.display(),
        scene.shapes.len(),
        gpu.adapter_name,
        setup.as_secs_f64() * 1e3,
        times[times.len() / 2],
        times.len()
    );
    Ok(())
}

#[cfg(not(feature = "gui"))]
fn render(_: Option<&Path>, _: f64, _: &str, _: &Path, _: usize) -> Result<()> {
    anyhow::bail!("this exolink was built without the `gui` feature, which has the renderer")
}

fn load_design(path: Option<&Path>) -> Result<Design> {
    match path {
        None => Ok(Design::thesis()),
        Some(p) => Design::load(p).with_context(|| format!("cannot open design {}", p.display())),
    }
}

/// Loads a gait: the embedded thesis gait, a thesis-style table (`gait_cycle_percent,…`),
/// an `exolink-gait` JSON file, or any file the importer reads (CSV, .mot/.sto, .c3d).
fn load_gait(path: Option<&Path>) -> Result<Gait> {
    let Some(p) = path else { return Ok(Gait::thesis()) };
    let is_csv = p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if is_csv {
        let text = std::fs::read_to_string(p).with_context(|| format!("cannot read gait {}", p.display()))?;
        if let Ok(g) = Gait::from_csv(&text, &p.display().to_string()) {
            return Ok(g);
        }
    }
    let (gait, report) = exolink::gait_import::import_path(p, &exolink::gait_import::ImportOptions::default())
        .with_context(|| format!("cannot use gait {}", p.display()))?;
    for w in &report.warnings {
        eprintln!("warning: {}: {w}", p.display());
    }
    Ok(gait)
}

fn analyze(design: Option<&Path>, gait: Option<&Path>, samples: usize, xi: f64, as_json: bool) -> Result<()> {
    anyhow::ensure!(xi.is_finite() && xi >= 0.0, "--xi must be ≥ 0 mm, got {xi}");
    anyhow::ensure!(
        (8..=1_000_000).contains(&samples),
        "--samples must be between 8 and 1000000, got {samples}"
    );
    let design = load_design(design)?;
    let gait = load_gait(gait)?;
    let ev = Evaluator::new(&gait, &design.linkage)?;
    let result = evaluate(&ev, &design.prepare(), samples);
    if as_json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report_json(&design, &gait, &result))?
        );
    } else {
        print!("{}", report_text(&design, &gait, &result, xi));
    }
    Ok(())
}

/// The `analyze --json` object.
fn report_json(design: &Design, gait: &Gait, e: &Evaluation) -> Value {
    let per_output = |f: fn(&exolink::evaluate::OutputFit) -> f64| {
        Value::Object(
            e.outputs
                .iter()
                .map(|o| (o.name.clone(), json!(f(o))))
                .collect::<Map<_, _>>(),
        )
    };
    let names: Vec<&str> = design.linkage.outputs.iter().map(|o| o.name.as_str()).collect();
    let samples: Vec<Value> = e
        .samples
        .iter()
        .map(|s| {
            let mut m = Map::new();
            m.insert("phase".into(), json!(s.phase));
            for (k, n) in names.iter().enumerate() {
                m.insert(format!("{n}_rad"), json!(s.exo_rad[k]));
                m.insert(format!("{n}_reference_rad"), json!(s.reference_rad[k]));
            }
            Value::Object(m)
        })
        .collect();
    let margin = e.sweep.min_margin_mm();
    json!({
        "design": design.name,
        "type": design.type_name,
        "configuration": design.linkage.configuration_code(),
        "branches": design.linkage.branch_code(),
        "gait": gait.source,
        "objective_j": e.objective_j,
        "max_error_rad": per_output(|o| o.max_error_rad),
        "rms_error_rad": per_output(|o| o.rms_error_rad),
        "outputs": e.outputs,
        "assembles": e.sweep.assembles(),
        "sweep_samples": e.sweep.samples,
        "assembled_samples": e.sweep.assembled,
        "first_failure": e.sweep.first_failure.as_ref().map(|f| f.to_string()),
        "min_singularity_margin_mm": margin.is_finite().then_some(margin),
        "dyads": e.sweep.dyads,
        "grashof": e.four_bars,
        "samples": samples,
    })
}

/// The readable `analyze` report.
fn report_text(design: &Design, gait: &Gait, e: &Evaluation, xi: f64) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let deg = |r: f64| r.to_degrees();
    let _ = writeln!(
        s,
        "Design {} (type {}, configuration {}; dyad branches {})",
        design.name,
        if design.type_name.is_empty() {
            "-"
        } else {
            &design.type_name
        },
        design.linkage.configuration_code(),
        design.linkage.branch_code()
    );
    let _ = writeln!(s, "Gait   {} ({} reference points)", gait.source, gait.phases.len());
    match e.objective_j {
        Some(j) => {
            let _ = writeln!(s, "\nObjective J = {j:.6} rad²");
        }
        None => {
            let _ = writeln!(
                s,
                "\nObjective J unavailable: the linkage does not close at every reference point"
            );
        }
    }
    if !e.outputs.is_empty() {
        let _ = writeln!(
            s,
            "\n{:<8} {:>7} {:>16} {:>16} {:>22} {:>20}",
            "output", "weight", "max error", "RMS error", "range over cycle", "limits"
        );
        for o in &e.outputs {
            let range = o
                .range_rad
                .map_or("-".to_string(), |r| format!("{:.3} … {:.3} rad", r[0], r[1]));
            let _ = writeln!(
                s,
                "{:<8} {:>7.4} {:>7.4} rad {:>4.1}° {:>7.4} rad {:>4.1}° {:>22} {:>6.2} … {:.2} {}",
                o.name,
                o.weight,
                o.max_error_rad,
                deg(o.max_error_rad),
                o.rms_error_rad,
                deg(o.rms_error_rad),
                range,
                o.limits_rad[0],
                o.limits_rad[1],
                if o.within_limits { "ok" } else { "VIOLATED" }
            );
        }
    }
    let sw = &e.sweep;
    let _ = writeln!(
        s,
        "\nAssembly: {} of {} crank positions close{}",
        sw.assembled,
        sw.samples,
        sw.first_failure
            .as_ref()
            .map_or(String::new(), |f| format!(" — first failure: {f}"))
    );
    let _ = writeln!(
        s,
        "{:<10} {:>16} {:>18} {:>26}",
        "dyad", "min margin", "span range", "transmission angle"
    );
    for d in &sw.dyads {
        let _ = writeln!(
            s,
            "{:<10} {:>8.2} mm @{:>3.0}% {:>7.1} … {:<7.1} mm {:>8.1}° … {:.1}°",
            d.dyad,
            d.min_margin_mm,
            d.min_margin_phase * 100.0,
            d.span_range_mm[0],
            d.span_range_mm[1],
            deg(d.transmission_angle_range_rad[0]),
            deg(d.transmission_angle_range_rad[1])
        );
    }
    if !e.four_bars.is_empty() {
        let _ = writeln!(s, "\nFour-bar loops (ground, input, coupler, output in mm):");
        for f in &e.four_bars {
            let _ = writeln!(
                s,
                "  {:<12} {:>7.2} {:>7.2} {:>7.2} {:>7.2}  {:?}{}",
                f.name,
                f.ground_mm,
                f.input_mm,
                f.coupler_mm,
                f.output_mm,
                f.class,
                if f.crank_shortest_coupler_longest {
                    ", crank shortest and coupler longest"
                } else {
                    ""
                }
            );
        }
    }
    if !e.samples.is_empty() {
        let _ = write!(s, "\n{:>6}", "phase");
        for o in &design.linkage.outputs {
            let _ = write!(s, " {:>10} {:>10}", format!("{} exo", o.name), "reference");
        }
        let _ = writeln!(s, "   (rad)");
        for p in &e.samples {
            let _ = write!(s, "{:>5.0}%", p.phase * 100.0);
            for (x, r) in p.exo_rad.iter().zip(&p.reference_rad) {
                let _ = write!(s, " {x:>10.4} {r:>10.4}");
            }
            let _ = writeln!(s);
        }
    }
    let _ = writeln!(
        s,
        "\nFeasible (closes everywhere, margin ≥ {xi} mm, crank-rocker loops, joints within limits): {}",
        if e.feasible(xi) { "yes" } else { "no" }
    );
    s
}

/// `exolink types`.
fn types(outputs: Option<usize>, leg: bool, as_json: bool, svg_dir: Option<&Path>) -> Result<()> {
    use exolink::type_synthesis::{self as ts, Family};
    let groups: Vec<(String, Vec<ts::LinkageType>)> = match outputs {
        Some(n) => {
            anyhow::ensure!((1..=5).contains(&n), "--outputs must be 1 to 5, got {n}");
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
fn write_catalogue(dir: &Path, groups: &[(String, Vec<exolink::type_synthesis::LinkageType>)]) -> Result<()> {
    use exolink::schematic::{Style, svg, xml_escape};
    use exolink::type_synthesis::find_schematic_values;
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
            exolink::design::write_atomic(&dir.join(&file), doc.as_bytes())?;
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
    exolink::design::write_atomic(&dir.join("index.html"), html.as_bytes())?;
    eprintln!(
        "wrote {} schematics and index.html to {}",
        groups.iter().map(|g| g.1.len()).sum::<usize>(),
        dir.display()
    );
    Ok(())
}

/// A design from a code (`D112`, via type synthesis) or a file.
fn design_from_arg(arg: &str) -> Result<Design> {
    let path = Path::new(arg);
    if path.exists() || arg.ends_with(".json") {
        return load_design(Some(path));
    }
    let split = arg.find(|c: char| c.is_ascii_digit()).unwrap_or(arg.len());
    let t = exolink::type_synthesis::find_type(&arg[..split])?;
    Ok(t.blank_design(&arg[split..])?)
}

/// `exolink synth`.
fn synth(a: &SynthArgs) -> Result<()> {
    use exolink::synthesis::{Method, Problem, ProblemSettings, run};
    let design = design_from_arg(&a.design)?;
    let gait = load_gait(a.gait.as_deref())?;
    // A gait file may carry the user's thigh length.
    let gait_thigh = a
        .gait
        .as_deref()
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")))
        .and_then(|p| std::fs::read_to_string(p).ok())
        .and_then(|t| exolink::gait_import::GaitFile::parse(&t, "gait").ok())
        .and_then(|f| f.subject.thigh_length_mm);
    let thigh = a.thigh.or(gait_thigh);
    if a.thigh.is_some()
        && !design
            .linkage
            .params
            .iter()
            .any(|p| p.fixed && p.meaning.contains("thigh"))
    {
        anyhow::bail!("--thigh: this design has no fixed thigh length");
    }
    let problem = Problem::new(
        &design,
        &gait,
        ProblemSettings {
            xi_mm: a.xi,
            max_link_mm: a.max_link,
            max_extent_mm: a.max_extent,
            bounds: a.bounds.clone(),
            fixed: Vec::new(),
            thigh_mm: thigh,
        },
    )?;
    let settings = Settings {
        method: if a.method == "ga" {
            Method::Genetic
        } else {
            Method::DifferentialEvolution
        },
        population: a.population,
        generations: a.generations,
        budget: Some(a.budget),
        target_j: a.target,
        seed: a.seed,
        polish_evaluations: a.polish,
        local_search_every: a.local_search_every,
        restart_after: a.restart_after,
        hints: Vec::new(),
    };
    let bar = if a.quiet || a.json {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new((a.budget.as_secs_f64() * 1000.0) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    };
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let outcome = run(&problem, &settings, &cancel, |p, _| {
        bar.set_position((p.elapsed_s * 1000.0) as u64);
        let errs: Vec<String> = p.best_max_errors.iter().map(|(n, e)| format!("{n} {e:.3}")).collect();
        bar.set_message(format!(
            "gen {} | best J {} | max err {} | feasible {:.0} % | {:.0} k eval/s",
            p.generation,
            if p.best.feasible() {
                format!("{:.5}", p.best.j)
            } else {
                format!("- (violation {:.2})", p.best.violation)
            },
            errs.join(", "),
            100.0 * p.feasible_fraction,
            p.evaluations_per_second / 1000.0
        ));
    });
    bar.finish_and_clear();
    let name = format!("{} (synthesised, seed {})", design.name, a.seed);
    let result = problem.design(&outcome.best.values, &name);
    if let Some(out) = &a.out {
        result
            .save(out)
            .with_context(|| format!("cannot write {}", out.display()))?;
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "feasible": outcome.feasible,
                "objective_j": outcome.best.fitness.j,
                "violation": outcome.best.fitness.violation,
                "generations": outcome.generations,
                "evaluations": outcome.evaluations,
                "elapsed_s": outcome.elapsed_s,
                "stopped": outcome.stopped,
                "diagnosis": outcome.diagnosis,
                "history": outcome.history,
                "design": serde_json::from_str::<Value>(&result.to_json())?,
            }))?
        );
    } else {
        println!(
            "{} generations ({} restarts), {} evaluations in {:.2} s ({:.0} evaluations/s); stopped: {:?}",
            outcome.generations,
            outcome.restarts,
            outcome.evaluations,
            outcome.elapsed_s,
            outcome.evaluations as f64 / outcome.elapsed_s.max(1e-9),
            outcome.stopped
        );
        if let Some(d) = &outcome.diagnosis {
            println!("{d}");
        }
        let ev = Evaluator::new(&gait, &result.linkage)?;
        print!(
            "\n{}",
            report_text(
                &result,
                &gait,
                &evaluate(&ev, &result.prepare(), DEFAULT_SWEEP_SAMPLES),
                a.xi
            )
        );
        if let Some(out) = &a.out {
            println!("\nwrote {}", out.display());
        }
    }
    anyhow::ensure!(
        outcome.feasible,
        "{}",
        outcome.diagnosis.unwrap_or_else(|| "no feasible design found".into())
    );
    Ok(())
}

/// `exolink procedure`.
fn procedure(a: &ProcedureArgs) -> Result<()> {
    use exolink::procedure::{Candidates, ProcedureSettings, run_procedure, table_csv};
    use exolink::synthesis::ProblemSettings;
    let hip_only = match a.outputs.replace(' ', "").as_str() {
        "hip" => true,
        "hip,knee" | "knee,hip" => false,
        other => anyhow::bail!("--outputs must be `hip` or `hip,knee`, got `{other}`"),
    };
    let gait = load_gait(a.gait.as_deref())?;
    let settings = ProcedureSettings {
        hip_budget: a.hip_budget,
        candidate_budget: a.budget,
        candidates: if a.all { Candidates::All } else { Candidates::Thesis },
        stop_at_first_acceptable: a.first,
        max_error_rad: vec![("hip".into(), a.max_hip_error), ("knee".into(), a.max_knee_error)],
        problem: ProblemSettings {
            xi_mm: a.xi,
            max_link_mm: a.max_link,
            thigh_mm: a.thigh,
            ..ProblemSettings::default()
        },
        seed: a.seed,
        hip_only,
    };
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let quiet = a.json;
    let result = run_procedure(&gait, &settings, &cancel, |r| {
        if !quiet {
            eprintln!(
                "  {:<8} {} J {}",
                r.design,
                if r.acceptable {
                    "acceptable"
                } else if r.feasible {
                    "feasible  "
                } else {
                    "infeasible"
                },
                r.objective_j.map_or("-".into(), |j| format!("{j:.5}"))
            );
        }
    })?;
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        exolink::design::write_atomic(&dir.join("results.csv"), table_csv(&result).as_bytes())?;
        for r in std::iter::once(&result.hip).chain(&result.table) {
            r.result.save(&dir.join(format!("{}.json", r.design)))?;
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
        return Ok(());
    }
    println!(
        "\n{:<8} {:<5} {:>10} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9}  status",
        "design", "type", "J", "hip max", "hip RMS", "knee max", "knee RMS", "margin mm", "largest"
    );
    for r in std::iter::once(&result.hip).chain(&result.table) {
        let e = |n: &str| {
            r.errors
                .iter()
                .find(|e| e.name == n)
                .map_or(("-".to_string(), "-".to_string()), |e| {
                    (format!("{:.4}", e.max_rad), format!("{:.4}", e.rms_rad))
                })
        };
        let (hm, hr) = e("hip");
        let (km, kr) = e("knee");
        println!(
            "{:<8} {:<5} {:>10} {hm:>9} {hr:>9} {km:>9} {kr:>9} {:>10} {:>9.1}  {}",
            r.design,
            r.type_name,
            r.objective_j.map_or("-".into(), |j| format!("{j:.5}")),
            r.min_margin_mm.map_or("-".into(), |m| format!("{m:.2}")),
            r.largest_link_mm,
            if r.acceptable {
                "acceptable"
            } else if r.feasible {
                "feasible"
            } else {
                "infeasible"
            }
        );
    }
    if !result.skipped.is_empty() {
        println!(
            "not run (an acceptable design was found first): {}",
            result.skipped.join(" ")
        );
    }
    if let Some(dir) = &a.out {
        println!("wrote {}", dir.display());
    }
    Ok(())
}

/// `exolink bench`: synthesis figures for D112 from random starts.
fn bench(a: &BenchArgs) -> Result<()> {
    anyhow::ensure!(a.seeds >= 1, "--seeds must be at least 1");
    use exolink::synthesis::{Problem, ProblemSettings, run};
    use std::sync::atomic::AtomicBool;
    let design = design_from_arg("D112")?;
    let gait = Gait::thesis();
    let problem = Problem::new(&design, &gait, ProblemSettings::default())?;
    println!("threads: {}", rayon::current_num_threads());
    // Raw evaluation rate: full (whole-revolution) evaluations and cheap ones.
    let mut s = problem.scratch();
    let x = problem.genes(&Design::thesis().values);
    let n = 20_000;
    let t = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(problem.evaluate(std::hint::black_box(&x), None, &mut s));
    }
    let full = n as f64 / t.elapsed().as_secs_f64();
    let xs: Vec<Vec<f64>> = (0..n).map(|_| x.clone()).collect();
    let t = std::time::Instant::now();
    use rayon::prelude::*;
    let _: Vec<_> = xs
        .par_iter()
        .map_init(|| problem.scratch(), |s, x| problem.evaluate(x, None, s))
        .collect();
    let full_par = n as f64 / t.elapsed().as_secs_f64();
    println!("full evaluations (J + 720-sample check): {full:.0}/s on 1 thread, {full_par:.0}/s on all threads");
    let cancel = AtomicBool::new(false);
    let mut times = Vec::new();
    for seed in 1..=a.seeds {
        let out = run(
            &problem,
            &Settings {
                budget: Some(std::time::Duration::from_secs(20)),
                target_j: Some(0.0542),
                seed,
                polish_evaluations: 0,
                ..Settings::default()
            },
            &cancel,
            |_, _| {},
        );
        println!(
            "seed {seed}: J {:.5} feasible {} after {:.3} s, {} generations, {:.0} evaluations/s",
            out.best.fitness.j,
            out.feasible,
            out.elapsed_s,
            out.generations,
            out.evaluations as f64 / out.elapsed_s
        );
        times.push(if out.feasible && out.best.fitness.j <= 0.0542 {
            out.elapsed_s
        } else {
            f64::INFINITY
        });
    }
    times.sort_by(f64::total_cmp);
    println!("median time to a feasible J ≤ 0.0542: {:.3} s", times[times.len() / 2]);
    let mut budgets = vec![(None, "links ≤ 600 mm")];
    if a.compact {
        budgets.push((Some(400.0), "links ≤ 400 mm"));
    }
    for (max_link, label) in budgets {
        let p = Problem::new(
            &design,
            &gait,
            ProblemSettings {
                max_link_mm: max_link,
                ..ProblemSettings::default()
            },
        )?;
        let out = run(
            &p,
            &Settings {
                budget: Some(a.budget),
                seed: 1,
                ..Settings::default()
            },
            &cancel,
            |_, _| {},
        );
        println!(
            "best in {:.0} s ({label}, ξ = 5 mm): J {:.6} feasible {} ({} generations, {} restarts, {:.0} evaluations/s)",
            a.budget.as_secs_f64(),
            out.best.fitness.j,
            out.feasible,
            out.generations,
            out.restarts,
            out.evaluations as f64 / out.elapsed_s
        );
    }
    Ok(())
}

/// The design and its mass model: thesis Table 7.2 where the topology is type D's,
/// else links as bars plus the user's thigh and shank (de Leva).
fn dynamics_setup(
    a: &DynamicsArgs,
) -> Result<(
    Design,
    exolink::dynamics::MassModel,
    exolink::dynamics::DynamicsSettings,
)> {
    use exolink::dynamics::{CrankMotion, DynamicsSettings, Friction, MassModel, Subject};
    anyhow::ensure!(
        (8..=1_000_000).contains(&a.samples),
        "--samples must be 8 to 1000000, got {}",
        a.samples
    );
    anyhow::ensure!(
        a.speed.is_finite() && a.speed > 0.0,
        "--speed must be positive, got {}",
        a.speed
    );
    let design = load_design(a.design.as_deref())?;
    let mass = match MassModel::thesis_d112(&design.linkage) {
        Ok(m) if design.linkage.same_structure(&Design::thesis().linkage).is_ok() => m,
        _ => MassModel::estimate(
            &design.linkage,
            &design.prepare(),
            0.25,
            Some(&match a.body_mass {
                Some(kg) => Subject::of_body_mass(kg),
                None => Subject::default(),
            }),
        )?,
    };
    let settings = DynamicsSettings {
        crank: CrankMotion::Constant {
            speed_fraction: a.speed,
        },
        samples: a.samples,
        springs: Vec::new(),
        friction: Friction {
            viscous_nms: a.viscous,
            coulomb_nm: a.coulomb,
        },
    };
    Ok((design, mass, settings))
}

/// `exolink dynamics`.
fn dynamics(a: &DynamicsArgs) -> Result<()> {
    use exolink::dynamics::inverse_dynamics;
    let (design, mass, settings) = dynamics_setup(a)?;
    let cycle = inverse_dynamics(&design.prepare(), &mass, &settings)?;
    let z = cycle.sizing();
    let hours = a.battery_wh.and_then(|c| cycle.battery_hours(c, a.efficiency));
    if a.json {
        let samples: Vec<Value> = cycle
            .samples
            .iter()
            .map(|s| json!({"phase": s.phase, "time_s": s.time_s, "torque_nm": s.torque_nm, "power_w": s.power_w}))
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "design": design.name,
                "speed_fraction": a.speed,
                "mass_kg": mass.total_kg(),
                "energy_j": z.energy_j,
                "net_work_j": z.net_work_j,
                "peak_torque_nm": z.peak_torque_nm,
                "rms_torque_nm": z.rms_torque_nm,
                "peak_power_w": z.peak_power_w,
                "crank_rpm": z.crank_rpm,
                "period_s": z.period_s,
                "battery_hours": hours,
                "samples": samples,
            }))?
        );
        return Ok(());
    }
    println!(
        "Design {} — {:.3} kg moving ({} mass elements)",
        design.name,
        mass.total_kg(),
        mass.elements.len()
    );
    println!(
        "Speed {:.3} × normal: cycle {:.3} s, crank {:.2} RPM",
        a.speed, z.period_s, z.crank_rpm
    );
    println!(
        "Motor energy per cycle   {:.4} J   (net work {:.2e} J)",
        z.energy_j, z.net_work_j
    );
    println!(
        "Peak / RMS torque        {:.3} / {:.3} N·m",
        z.peak_torque_nm, z.rms_torque_nm
    );
    println!("Peak power               {:.3} W", z.peak_power_w);
    if let Some(h) = hours {
        println!(
            "Battery {:.0} W·h at {:.0} % efficiency: {h:.1} h",
            a.battery_wh.unwrap_or(0.0),
            100.0 * a.efficiency
        );
    }
    println!("\n phase   torque N·m   power W");
    let step = (cycle.samples.len() / 20).max(1);
    for s in cycle.samples.iter().step_by(step) {
        println!("{:>5.0}%   {:>9.3}   {:>8.3}", s.phase * 100.0, s.torque_nm, s.power_w);
    }
    Ok(())
}

/// `exolink springs`.
fn springs(a: &SpringsArgs) -> Result<()> {
    use exolink::dynamics::{SpringGeometry, SpringKind, SpringStudy, THESIS_RELEASE_SHARPNESS};
    let (design, mass, settings) = dynamics_setup(&a.dynamics)?;
    let study = SpringStudy::of_linkage(&design.prepare(), &mass, &settings)?;
    let kind = if a.unclutched {
        SpringKind::Unclutched
    } else {
        SpringKind::Clutched {
            smooth_per_s: (!a.step).then_some(THESIS_RELEASE_SHARPNESS),
        }
    };
    let geometry = |o: &str| match (a.linear, o) {
        (true, "hip") => SpringGeometry::THESIS_HIP,
        (true, _) => SpringGeometry::THESIS_KNEE,
        (false, _) => SpringGeometry::Torsional,
    };
    let k_max = a.k_max.unwrap_or(if a.linear { 20_000.0 } else { 100.0 });
    anyhow::ensure!(
        k_max.is_finite() && k_max > 0.0,
        "--k-max must be positive, got {k_max}"
    );
    let t = std::time::Instant::now();
    let mut cases = Vec::new();
    let w = usize::from(a.windows);
    for (case, outs) in [
        ("none", vec![]),
        ("hip", vec!["hip"; w]),
        ("knee", vec!["knee"; w]),
        ("both", [vec!["hip"; w], vec!["knee"; w]].concat()),
    ] {
        if a.case == "all" || a.case == case || case == "none" {
            cases.push(study.optimise_with(case, &outs, kind, &geometry, k_max)?);
        }
    }
    let elapsed = t.elapsed().as_secs_f64();
    if a.case != "all" {
        cases.retain(|c| c.case == a.case);
    }
    let unit = if a.linear { "N/m" } else { "N·m/rad" };
    if a.dynamics.json {
        let out: Vec<Value> = cases
            .iter()
            .map(|c| {
                json!({
                    "case": c.case,
                    "energy_j": c.energy_j,
                    "saving_percent": c.saving_percent,
                    "peak_torque_nm": c.peak_torque_nm,
                    "springs": c.springs.iter().map(|s| json!({
                        "output": s.spring.output,
                        "k_nm_per_rad": s.spring.k_nm_per_rad,
                        "t_on": s.t_on,
                        "t_off": s.t_off,
                        "engagement": s.spring.engagement,
                    })).collect::<Vec<_>>(),
                    "starts_energy_j": c.starts_energy_j,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({"design": design.name, "speed_fraction": a.dynamics.speed, "kind": kind, "cases": out, "elapsed_s": elapsed})
            )?
        );
        return Ok(());
    }
    println!(
        "Design {} at {:.3} × normal speed, {:?} springs (optimised in {:.2} s)",
        design.name, a.dynamics.speed, kind, elapsed
    );
    println!(
        "{:<6} {:>10} {:>9} {:>10}  springs (k {unit}, on–off % of cycle)",
        "case", "energy J", "saving", "peak N·m"
    );
    for c in &cases {
        let springs: Vec<String> = c
            .springs
            .iter()
            .map(|s| match (s.t_on, s.t_off) {
                (Some(on), Some(off)) => format!(
                    "{} k {:.2} {:.1}–{:.1} %",
                    s.spring.output,
                    s.spring.k_nm_per_rad,
                    100.0 * on,
                    100.0 * off
                ),
                _ => format!("{} k {:.2} always on", s.spring.output, s.spring.k_nm_per_rad),
            })
            .collect();
        println!(
            "{:<6} {:>10.4} {:>8.2}% {:>10.3}  {}",
            c.case,
            c.energy_j,
            c.saving_percent,
            c.peak_torque_nm,
            springs.join("; ")
        );
    }
    Ok(())
}

/// `exolink pendulum`.
fn pendulum(as_json: bool) -> Result<()> {
    use exolink::dynamics::{Pendulum, SpringKind, THESIS_RELEASE_SHARPNESS, pendulum_study};
    let d = Design::thesis();
    let p = d.prepare();
    let pend = Pendulum::default();
    let mut rows = Vec::new();
    for speed in [0.25, 0.5, 0.75, 1.0] {
        let st = pendulum_study(&p, &pend, speed, 720)?;
        let none = st.energy(&[]);
        let u = st.optimise("hip", &["hip"], SpringKind::Unclutched, 100.0)?;
        let c = st.optimise(
            "hip",
            &["hip"],
            SpringKind::Clutched {
                smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
            },
            100.0,
        )?;
        rows.push((speed, none, u, c));
    }
    if as_json {
        let out: Vec<Value> = rows
            .iter()
            .map(|(speed, none, u, c)| {
                json!({
                    "speed_fraction": speed,
                    "energy_j": none,
                    "unclutched": {"energy_j": u.energy_j, "saving_percent": u.saving_percent, "k_nm_per_rad": u.springs[0].spring.k_nm_per_rad, "engagement": u.springs[0].spring.engagement},
                    "clutched": {"energy_j": c.energy_j, "saving_percent": c.saving_percent, "k_nm_per_rad": c.springs[0].spring.k_nm_per_rad, "t_on": c.springs[0].t_on, "t_off": c.springs[0].t_off},
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({"pendulum": pend, "rows": out}))?
        );
        return Ok(());
    }
    println!(
        "Pendulum leg (thesis Table 6.1: {} kg, {} kg·m², {} m) following the D112 hip",
        pend.mass_kg, pend.inertia_kgm2, pend.length_m
    );
    println!(
        "{:>6} {:>10} | {:>10} {:>7} {:>8} | {:>10} {:>7} {:>8} {:>13}",
        "speed", "E none J", "E UCSM J", "saving", "k", "E CSM J", "saving", "k", "on–off %"
    );
    for (speed, none, u, c) in &rows {
        println!(
            "{:>6.2} {:>10.4} | {:>10.4} {:>6.1}% {:>8.2} | {:>10.4} {:>6.1}% {:>8.2} {:>6.1}–{:.1}",
            speed,
            none,
            u.energy_j,
            u.saving_percent,
            u.springs[0].spring.k_nm_per_rad,
            c.energy_j,
            c.saving_percent,
            c.springs[0].spring.k_nm_per_rad,
            100.0 * c.springs[0].t_on.unwrap_or(0.0),
            100.0 * c.springs[0].t_off.unwrap_or(0.0)
        );
    }
    Ok(())
}

/// `exolink pd`.
fn pd(a: &PdArgs) -> Result<()> {
    use exolink::dynamics::inverse_dynamics;
    use exolink::predictive::{PdSettings, predictive_dynamics};
    let (design, mass, settings) = dynamics_setup(&a.dynamics)?;
    let p = design.prepare();
    let id = inverse_dynamics(&p, &mass, &settings)?.sizing();
    let springs: Vec<String> = match a.case.as_str() {
        "hip" => vec!["hip".into()],
        "knee" => vec!["knee".into()],
        "both" => vec!["hip".into(), "knee".into()],
        _ => Vec::new(),
    };
    if let Some(t) = a.timing_tolerance {
        anyhow::ensure!(
            (0.0..0.25).contains(&t),
            "--timing-tolerance must be in [0, 0.25), got {t}"
        );
    }
    let t0 = std::time::Instant::now();
    let r = predictive_dynamics(
        &p,
        &mass,
        &PdSettings {
            speed_fraction: a.dynamics.speed,
            springs,
            timing_tolerance: a.timing_tolerance,
            starts: a.starts,
            ..PdSettings::default()
        },
    )?;
    let elapsed = t0.elapsed().as_secs_f64();
    let saving = 100.0 * (id.energy_j - r.energy_j) / id.energy_j;
    if a.dynamics.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "design": design.name,
                "case": a.case,
                "energy_j": r.energy_j,
                "inverse_dynamics_energy_j": id.energy_j,
                "saving_percent": saving,
                "springs": r.springs.iter().map(|(o, on, off, k)| json!({"output": o, "t_on": on, "t_off": off, "k_nm_per_rad": k})).collect::<Vec<_>>(),
                "max_timing_error": r.max_timing_error,
                "starts_energy_j": r.starts_energy_j,
                "control_points_rad": r.control_points,
                "elapsed_s": elapsed,
            }))?
        );
        return Ok(());
    }
    println!(
        "Predictive dynamics of {} at {:.3} × normal speed ({} starts, {:.2} s)",
        design.name,
        a.dynamics.speed,
        r.starts_energy_j.len(),
        elapsed
    );
    println!(
        "energy {:.4} J (inverse dynamics, no springs, constant speed: {:.4} J): {saving:.2} % saved",
        r.energy_j, id.energy_j
    );
    for (o, on, off, k) in &r.springs {
        println!(
            "  {o} spring: k {k:.2} N·m/rad, on {:.1} % – off {:.1} % of the cycle",
            100.0 * on,
            100.0 * off
        );
    }
    println!("largest timing error: {:.2} % of the cycle", 100.0 * r.max_timing_error);
    println!(
        "energies from each start: {:?}",
        r.starts_energy_j
            .iter()
            .map(|e| (e * 1e4).round() / 1e4)
            .collect::<Vec<_>>()
    );
    Ok(())
}

/// `exolink gait import`.
fn gait_command(g: GaitCommand) -> Result<()> {
    use exolink::gait_import::{AngleUnit, GaitFile, ImportOptions, Side, SubjectData, import_path};
    let GaitCommand::Import {
        file,
        side,
        hip,
        knee,
        units,
        stride,
        points,
        thigh,
        body_mass,
        height,
        out,
    } = g;
    let stride = match stride {
        Some(s) => {
            let (a, b) = s.split_once(':').context("--stride must be T0:T1")?;
            Some((
                a.trim().parse::<f64>().context("--stride T0")?,
                b.trim().parse::<f64>().context("--stride T1")?,
            ))
        }
        None => None,
    };
    let opts = ImportOptions {
        side: if side == "left" { Side::Left } else { Side::Right },
        hip,
        knee,
        units: units.map(|u| {
            if u == "deg" {
                AngleUnit::Degrees
            } else {
                AngleUnit::Radians
            }
        }),
        stride,
        points: Some(points),
    };
    let (gait, report) = import_path(&file, &opts).with_context(|| format!("cannot import {}", file.display()))?;
    println!("Imported {} ({})", file.display(), report.format);
    println!(
        "  columns: {} | {} | {}",
        report.columns[0], report.columns[1], report.columns[2]
    );
    println!(
        "  units: {:?}{}; knee {}",
        report.units,
        if report.units_detected { " (detected)" } else { "" },
        if report.knee_negated {
            "negated (flexion was negative)"
        } else {
            "as is"
        }
    );
    println!(
        "  stride: {} … {} ({:?}, {}), {} samples",
        report.stride[0], report.stride[1], report.time_base, report.stride_from, report.samples_in_stride
    );
    println!(
        "  periodicity gap: hip {:+.4} rad, knee {:+.4} rad",
        report.periodicity_gap_rad[0], report.periodicity_gap_rad[1]
    );
    for w in &report.warnings {
        println!("  warning: {w}");
    }
    print!("\n phase ");
    for j in &gait.joints {
        print!(" {:>10}", format!("{} rad", j.name));
    }
    println!();
    for (i, ph) in gait.phases.iter().enumerate() {
        print!("{:>5.1}% ", 100.0 * ph);
        for j in &gait.joints {
            print!(" {:>10.4}", j.values_rad[i]);
        }
        println!();
    }
    let subject = SubjectData {
        thigh_length_mm: thigh,
        body_mass_kg: body_mass,
        height_m: height,
    };
    let f = GaitFile::new(&gait, subject, Some(report));
    exolink::design::write_atomic(&out, f.to_json().as_bytes())?;
    println!("\nwrote {}", out.display());
    Ok(())
}

/// `exolink export`.
fn export(a: &ExportArgs) -> Result<()> {
    use exolink::export::{DxfOptions, cycle_csv, drawing_svg, dxf, gif, report_html};
    anyhow::ensure!(
        (0.0..=1.0).contains(&a.phase),
        "--phase must be in [0, 1], got {}",
        a.phase
    );
    anyhow::ensure!(
        a.speed > 0.0 && a.speed.is_finite(),
        "--speed must be positive, got {}",
        a.speed
    );
    let design = load_design(a.design.as_deref())?;
    let bytes: Vec<u8> = match a.format.as_str() {
        "json" => design.to_json().into_bytes(),
        "csv" => cycle_csv(&design, a.speed, a.samples)?.into_bytes(),
        "svg" => drawing_svg(&design, a.phase)?.into_bytes(),
        "dxf" => dxf(
            &design,
            a.phase,
            &DxfOptions {
                link_width_mm: a.link_width,
                hole_diameter_mm: a.hole,
            },
        )?,
        "gif" => {
            let (w, h) = a
                .size
                .split_once('x')
                .context("--size must be WIDTHxHEIGHT, e.g. 480x400")?;
            gif(
                &design,
                a.frames,
                w.trim().parse().context("--size width")?,
                h.trim().parse().context("--size height")?,
                a.speed,
            )?
        }
        _ => report_html(&design, &load_gait(a.gait.as_deref())?, a.speed)?.into_bytes(),
    };
    exolink::design::write_atomic(&a.out, &bytes).with_context(|| format!("cannot write {}", a.out.display()))?;
    println!("wrote {} ({} bytes)", a.out.display(), bytes.len());
    Ok(())
}

//! `exolink bench`: synthesis benchmarks.

use super::*;

/// Options of `exolink bench`.
#[derive(clap::Args, Debug)]
pub(crate) struct BenchArgs {
    /// Seeds for the time-to-target measurement.
    #[arg(long, default_value_t = 5, value_parser = count(1, 100))]
    seeds: usize,
    /// Budget for the best-J measurement.
    #[arg(long, default_value = "30s", value_parser = parse_duration)]
    budget: std::time::Duration,
    /// Also run the best-J measurement with links ≤ 400 mm.
    #[arg(long)]
    compact: bool,
    /// Co-design instead (under a new study's buildable limits): inverse-dynamics
    /// evaluations per second, and the front's hypervolume at a sixth, a half and all
    /// of --budget for each seed, then the evaluations and seconds until a front first
    /// holds a design at least as good as D112 on every figure, plain and with
    /// `pareto --dominate thesis`.
    #[arg(long)]
    pareto: bool,
    /// With --pareto: only the evaluations to a design at least as good as D112.
    #[arg(long)]
    beat_only: bool,
    /// Robustness of the synthesis instead: for each seed, J at 1, 3, 10 and 30 s (or
    /// the fractions 1/30, 1/10, 1/3 and all of --budget) and the time to the thesis's
    /// J (0.0542) and to 0.0104 (scipy's differential evolution after 2 million
    /// evaluations); with --compact links ≤ 400 mm.
    #[arg(long)]
    robust: bool,
    /// With --robust: the optimiser (de or ga).
    #[arg(long, value_enum, default_value_t = exolink::synthesis::Method::DifferentialEvolution)]
    method: exolink::synthesis::Method,
    /// With --robust or --pareto: the first seed (seeds run from it on).
    #[arg(long, default_value_t = 1, value_parser = count(0, 1_000_000))]
    first_seed: usize,
    /// With --robust: a transmission-angle limit (deg) every Assur group keeps (on a dyad min(μ, 180° − μ)).
    #[arg(long, value_parser = real(0.0, 89.0, "deg"))]
    min_transmission: Option<f64>,
    /// With --robust: the best J known for this problem (a long run's); the summary
    /// counts the seeds within 10 % of it at each mark.
    #[arg(long, value_parser = positive(1e3, "rad²"))]
    reference: Option<f64>,
}

/// `exolink bench`: synthesis figures for D112 from random starts.
pub(crate) fn bench(a: &BenchArgs) -> Result<()> {
    if a.pareto {
        return bench_pareto(a);
    }
    if a.robust {
        return bench_robust(a);
    }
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
    cancel_latency(&problem, a.seeds);
    let cancel = AtomicBool::new(false);
    let mut times = Vec::new();
    for seed in 1..=a.seeds as u64 {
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

/// The hypervolume box of the co-design benchmark (fixed, so that runs compare): from
/// J 0, 5 J, 1 N·m, 300 mm to J 0.1 rad² (the default J limit), 20 J, 6 N·m, 900 mm.
const HV_IDEAL: [f64; 4] = [0.0, 5.0, 1.0, 300.0];
const HV_REFERENCE: [f64; 4] = [0.1, 20.0, 6.0, 900.0];

/// `exolink bench --pareto`: D112's type from random starts, ¼ speed, thesis subject.
fn bench_pareto(a: &BenchArgs) -> Result<()> {
    use exolink::synthesis::Problem;
    use exolink::synthesis::pareto::{CoDesign, ParetoSettings, SEARCH_DYNAMICS_SAMPLES, hypervolume, run};
    // The default (buildable) limits of a new study.
    let limits = exolink::study::Document::new(Design::thesis())
        .settings
        .problem_settings();
    let problem = Problem::new(&Design::thesis(), &Gait::thesis(), limits)?;
    let co = CoDesign {
        dynamics: exolink::dynamics::DynamicsPlan::new(&problem.linkage)?,
        problem,
        material: exolink::dynamics::LinkMaterial::default(),
        hardware: exolink::dynamics::Hardware::default(),
        subject: exolink::dynamics::Subject::default(),
        speed_fraction: exolink::dynamics::DEFAULT_SPEED_FRACTION,
        dynamics_samples: SEARCH_DYNAMICS_SAMPLES,
        max_j: 0.1,
        caps: None,
        springs: exolink::synthesis::pareto::SpringMode::None,
        set_loads: Vec::new(),
    };
    // Evaluations per second of one feasible candidate (kinematics, mass model and
    // inverse dynamics), on one thread.
    let mut s = co.problem.scratch();
    let x = co.problem.genes(&Design::thesis().values);
    let n = 2000;
    let t = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(co.evaluate(std::hint::black_box(&x), &mut s));
    }
    println!(
        "threads: {}; co-design evaluations of a feasible design (with inverse dynamics, {SEARCH_DYNAMICS_SAMPLES} samples): {:.0}/s on one thread",
        rayon::current_num_threads(),
        n as f64 / t.elapsed().as_secs_f64()
    );
    if a.beat_only {
        return evaluations_to_beat_the_thesis(&co, a);
    }
    let marks = [a.budget / 6, a.budget / 2, a.budget];
    println!("hypervolume (fraction of the box {HV_IDEAL:?} … {HV_REFERENCE:?}) at {marks:?}:");
    for seed in a.first_seed as u64..(a.first_seed + a.seeds) as u64 {
        let mut at: Vec<f64> = Vec::new();
        let settings = ParetoSettings {
            seed,
            budget: Some(a.budget),
            ..ParetoSettings::default()
        };
        let cancel = std::sync::atomic::AtomicBool::new(false);
        let out = run(&co, &settings, &cancel, |p, front| {
            while at.len() < marks.len() && p.elapsed_s >= marks[at.len()].as_secs_f64() {
                let objs: Vec<[f64; 4]> = front.iter().map(|q| q.objectives).collect();
                at.push(hypervolume(&objs, HV_IDEAL, HV_REFERENCE, 20_000));
            }
        });
        while at.len() < marks.len() {
            let objs: Vec<[f64; 4]> = out.front.iter().map(|q| q.objectives).collect();
            at.push(hypervolume(&objs, HV_IDEAL, HV_REFERENCE, 20_000));
        }
        println!(
            "seed {seed}: {} | front {} | {} evaluations | best J {}",
            at.iter().map(|h| format!("{h:.4}")).collect::<Vec<_>>().join(" "),
            out.front.len(),
            out.evaluations,
            out.front
                .first()
                .map_or("-".into(), |p| format!("{:.5}", p.objectives[0]))
        );
    }
    evaluations_to_beat_the_thesis(&co, a)
}

/// Per seed (from --first-seed), the evaluations and seconds until a front first holds
/// a design at least as good as D112 on every figure (J, energy, peak torque, both
/// footprint sides, transmission angle; the search's own figures), for the plain front
/// (the default tracking starts) and for `pareto --dominate thesis` (D112's figures as
/// constraints, no tracking starts), each under the default buildable limits.
fn evaluations_to_beat_the_thesis(co: &exolink::synthesis::pareto::CoDesign, a: &BenchArgs) -> Result<()> {
    use exolink::synthesis::pareto::ParetoSettings;
    let r = exolink::analysis::metrics::thesis_reference(&Gait::thesis(), &co.subject, &co.hardware, co.speed_fraction)
        .map_err(anyhow::Error::msg)?
        .same_model;
    let beat = co.dominating(&r).map_err(anyhow::Error::msg)?;
    for (what, co, tracking) in [
        ("plain front", co, ParetoSettings::default().tracking_starts),
        ("--dominate thesis", &beat, 0),
    ] {
        println!(
            "{what}: evaluations (and seconds) to a design at least as good as D112, budget {:.0} s:",
            a.budget.as_secs_f64()
        );
        let mut found = Vec::new();
        for seed in a.first_seed as u64..(a.first_seed + a.seeds) as u64 {
            let settings = ParetoSettings {
                seed,
                budget: Some(a.budget),
                tracking_starts: tracking,
                ..ParetoSettings::default()
            };
            let first = first_beating(co, &settings, &r, tracking > 0);
            match first {
                Some((e, t)) => println!("seed {seed}: {e} evaluations ({t:.1} s)"),
                None => println!("seed {seed}: none within the budget"),
            }
            found.extend(first.map(|f| f.0));
        }
        found.sort_unstable();
        println!(
            "{what}: {} of {} seeds; median {} evaluations, most {}",
            found.len(),
            a.seeds,
            found.get(found.len() / 2).map_or("-".into(), |e| e.to_string()),
            found.last().map_or("-".into(), |e| e.to_string())
        );
    }
    Ok(())
}

/// The evaluations and seconds at the end of the first generation whose front holds a
/// design at least as good as `r` on every figure (the run stops there); `None` within
/// the budget.
fn first_beating(
    co: &exolink::synthesis::pareto::CoDesign,
    settings: &exolink::synthesis::pareto::ParetoSettings,
    r: &exolink::analysis::metrics::Metrics,
    plain: bool,
) -> Option<(u64, f64)> {
    use exolink::synthesis::pareto::{ParetoSettings, at_least_as_good, run};
    let mut first: Option<(u64, f64)> = None;
    let stop = std::sync::atomic::AtomicBool::new(false);
    let on_generation = |p: &exolink::synthesis::pareto::Progress, front: &[exolink::synthesis::pareto::Point]| {
        if first.is_none() && front.iter().any(|q| at_least_as_good(q, r)) {
            first = Some((p.evaluations, p.elapsed_s));
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    };
    // A plain front as `exolink pareto` runs one of D112's type.
    let settings = ParetoSettings {
        reference: plain.then(|| r.clone()),
        ..settings.clone()
    };
    run(co, &settings, &stop, on_generation);
    first
}

/// How long a running synthesis takes to stop after a cancel (the app's Cancel button):
/// one job per seed, cancelled after 300 ms, median and worst.
fn cancel_latency(problem: &exolink::synthesis::Problem, seeds: usize) {
    use exolink::synthesis::{Job, Settings};
    let mut waits: Vec<f64> = (1..=seeds as u64)
        .map(|seed| {
            let job = Job::spawn(
                problem.clone(),
                Settings {
                    seed,
                    budget: None,
                    ..Settings::default()
                },
            );
            std::thread::sleep(std::time::Duration::from_millis(300));
            let t = std::time::Instant::now();
            job.cancel();
            let _ = job.join();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    waits.sort_by(f64::total_cmp);
    println!(
        "cancel latency over {seeds} seeds: median {:.1} ms, worst {:.1} ms",
        waits[waits.len() / 2],
        waits[waits.len() - 1]
    );
}

/// `exolink bench --robust`: the trajectory of best J over time for each seed.
fn bench_robust(a: &BenchArgs) -> Result<()> {
    use exolink::synthesis::{Problem, ProblemSettings, run};
    let design = design_from_arg("D112")?;
    let gait = Gait::thesis();
    let problem = Problem::new(
        &design,
        &gait,
        ProblemSettings {
            max_link_mm: a.compact.then_some(400.0),
            min_transmission_deg: a.min_transmission,
            ..ProblemSettings::default()
        },
    )?;
    let total = a.budget.as_secs_f64();
    let marks: Vec<f64> = if (total - 30.0).abs() < 1e-9 {
        vec![1.0, 3.0, 10.0, 30.0]
    } else {
        vec![total / 30.0, total / 10.0, total / 3.0, total]
    };
    let defaults = Settings::default();
    println!(
        "D112, ξ = 5 mm, links ≤ {} mm{}, {}, {} threads",
        if a.compact { 400 } else { 600 },
        a.min_transmission
            .map_or(String::new(), |m| format!(", transmission ≥ {m}°")),
        a.method.code(),
        rayon::current_num_threads()
    );
    let head: Vec<String> = marks.iter().map(|m| format!("J@{m:.1}s")).collect();
    println!("seed  {}  t(≤0.0542)  t(≤0.0104)", head.join("  "));
    let cancel = std::sync::atomic::AtomicBool::new(false);
    // Per seed: J at each mark and the times to the two targets, for the summary.
    let mut table: Vec<SeedRow> = Vec::new();
    for seed in a.first_seed..a.first_seed + a.seeds {
        let mut trace: Vec<(f64, f64)> = Vec::new();
        let settings = Settings {
            method: a.method,
            seed: seed as u64,
            budget: Some(a.budget),
            polish_evaluations: 0,
            ..defaults.clone()
        };
        let out = run(&problem, &settings, &cancel, |p, _| {
            if p.best.feasible() {
                trace.push((p.elapsed_s, p.best.j));
            }
        });
        let at = |t: f64| trace.iter().take_while(|x| x.0 <= t).last().map(|x| x.1);
        let first = |j: f64| trace.iter().find(|x| x.1 <= j).map(|x| x.0);
        let cells: Vec<String> = marks
            .iter()
            .map(|&m| at(m).map_or("      -".into(), |j| format!("{j:>7.5}")))
            .collect();
        table.push((marks.iter().map(|&m| at(m)).collect(), first(0.0542), first(0.0104)));
        let t = |j: f64| first(j).map_or("         -".into(), |t| format!("{t:>8.2} s"));
        println!(
            "{seed:>4}  {}  {}  {}  ({} generations, {} restarts)",
            cells.join("  "),
            t(0.0542),
            t(0.0104),
            out.generations,
            out.restarts
        );
    }
    robust_summary(&marks, &table, a.reference);
    Ok(())
}

/// One seed of `bench --robust`: J at each mark (None: nothing feasible yet), and the
/// times (s) to J ≤ 0.0542 and to J ≤ 0.0104.
type SeedRow = (Vec<Option<f64>>, Option<f64>, Option<f64>);

/// Summary lines of `bench --robust`: per mark the worst, median and best J and how
/// many seeds are at or below 0.0104; the slowest times to the two targets.
fn robust_summary(marks: &[f64], table: &[SeedRow], reference: Option<f64>) {
    for (k, m) in marks.iter().enumerate() {
        let mut js: Vec<f64> = table.iter().map(|r| r.0[k].unwrap_or(f64::INFINITY)).collect();
        js.sort_by(f64::total_cmp);
        let ok = js.iter().filter(|&&j| j <= 0.0104).count();
        let near = reference.map_or(String::new(), |r| {
            let n = js.iter().filter(|&&j| j <= 1.1 * r).count();
            format!("; {n} within 10 % of {r}")
        });
        println!(
            "at {m:.1} s: worst {:.5}, median {:.5}, best {:.5}; {ok} of {} seeds ≤ 0.0104{near}",
            js[js.len() - 1],
            js[js.len() / 2],
            js[0],
            js.len()
        );
    }
    let slowest = |f: fn(&SeedRow) -> Option<f64>| {
        let ts: Vec<Option<f64>> = table.iter().map(f).collect();
        let missed = ts.iter().filter(|t| t.is_none()).count();
        let worst = ts.iter().flatten().fold(0.0_f64, |a, &b| a.max(b));
        format!("slowest {worst:.2} s, {missed} seeds never")
    };
    println!(
        "time to J ≤ 0.0542: {}; to J ≤ 0.0104: {}",
        slowest(|r| r.1),
        slowest(|r| r.2)
    );
}

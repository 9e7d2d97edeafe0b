//! Dimensional synthesis: reaching the thesis's J from random starts with every
//! constraint met (checked independently), determinism across thread counts, cancel,
//! and infeasible setups.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use exolink::analysis::evaluate::{Evaluator, evaluate};
use exolink::synthesis::{Job, Method, Problem, ProblemSettings, Settings, StopReason, SynthError, run};
use exolink::{Design, Gait};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// D112's topology with no thesis values: free parameters at the middle of their
/// bounds (the search starts from random designs anyway).
fn d112_blank() -> Design {
    exolink::structure::find_type("D").unwrap().blank_design("112").unwrap()
}

/// Checks a result against the constraints with the independent evaluation code path
/// (scalar sweep, Grashof classification, output ranges).
fn assert_feasible(design: &Design, xi: f64) -> f64 {
    let gait = Gait::thesis();
    let ev = Evaluator::new(&gait, &design.linkage).unwrap();
    let e = evaluate(&ev, &design.prepare(), 1440);
    assert!(e.sweep.assembles(), "{:?}", e.sweep.first_failure);
    assert!(
        e.sweep.min_margin_mm() >= xi - 1e-6,
        "margin {}",
        e.sweep.min_margin_mm()
    );
    assert!(
        !e.four_bars.is_empty() && e.four_bars.iter().all(|f| f.crank_shortest_coupler_longest),
        "{:?}",
        e.four_bars
    );
    assert!(e.outputs.iter().all(|o| o.within_limits), "{:?}", e.outputs);
    for (p, v) in design.linkage.params.iter().zip(&design.values) {
        assert!(
            *v >= p.lower - 1e-9 && *v <= p.upper + 1e-9,
            "{} = {v} outside [{}, {}]",
            p.name,
            p.lower,
            p.upper
        );
    }
    e.objective_j.unwrap()
}

fn short(method: Method, seed: u64) -> Settings {
    Settings {
        method,
        population: 48,
        generations: Some(6000),
        budget: None,
        target_j: Some(0.0542),
        seed,
        polish_evaluations: 0,
        ..Settings::default()
    }
}

#[test]
fn de_reaches_the_thesis_j_from_random_starts() {
    let gait = Gait::thesis();
    let problem = Problem::new(&d112_blank(), &gait, ProblemSettings::default()).unwrap();
    let out = run(
        &problem,
        &short(Method::DifferentialEvolution, 1),
        &AtomicBool::new(false),
        |_, _| {},
    );
    assert_eq!(out.stopped, StopReason::Target, "{out:?}");
    assert!(out.feasible && out.best.fitness.j <= 0.0542);
    let j = assert_feasible(&problem.design(&out.best.values, "r"), 5.0);
    assert!(
        approx::abs_diff_eq!(j, out.best.fitness.j, epsilon = 1e-9),
        "{j} vs {}",
        out.best.fitness.j
    );
}

#[test]
fn ga_reaches_the_thesis_j_from_random_starts() {
    let gait = Gait::thesis();
    let problem = Problem::new(&d112_blank(), &gait, ProblemSettings::default()).unwrap();
    let out = run(&problem, &short(Method::Genetic, 2), &AtomicBool::new(false), |_, _| {});
    assert_eq!(out.stopped, StopReason::Target, "{:?}", out.diagnosis);
    assert!(out.feasible && out.best.fitness.j <= 0.0542);
    assert_feasible(&problem.design(&out.best.values, "r"), 5.0);
}

#[test]
fn the_same_seed_gives_the_same_result_on_one_or_two_threads() {
    let gait = Gait::thesis();
    let problem = Problem::new(&d112_blank(), &gait, ProblemSettings::default()).unwrap();
    // The thesis's hip four-bar as hints (as the procedure gives), so that the hinted
    // fresh restarts are covered too.
    let thesis = Design::thesis();
    let hints: Vec<(String, f64)> = thesis.linkage.params[..4]
        .iter()
        .zip(&thesis.values)
        .map(|(p, &v)| (p.name.clone(), v))
        .collect();
    for method in [Method::DifferentialEvolution, Method::Genetic] {
        let settings = Settings {
            hints: hints.clone(),
            method,
            generations: Some(1500),
            budget: None,
            target_j: None,
            polish_evaluations: 300,
            seed: 7,
            // Short windows so that fresh and niche restarts both happen in the run.
            restart_after: 30,
            ..Settings::default()
        };
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| run(&problem, &settings, &AtomicBool::new(false), |_, _| {}))
        };
        let (a, b) = (on(1), on(2));
        assert!(
            a.restarts >= 2,
            "{method:?}: {} restarts, the niche path is not exercised",
            a.restarts
        );
        assert_eq!(a.restarts, b.restarts);
        assert_eq!(a.best.values, b.best.values, "{method:?}");
        assert_eq!(a.history, b.history);
        assert_eq!(a.evaluations, b.evaluations);
    }
}

#[test]
fn restarts_never_lose_the_best_and_improve_on_a_single_run() {
    // A run restarts from scratch (or around a kept optimum) when it stagnates; the
    // best reported must never get worse across restarts, and the restarted search
    // must do at least as well as one run given the same generations.
    let gait = Gait::thesis();
    let problem = Problem::new(&d112_blank(), &gait, ProblemSettings::default()).unwrap();
    let base = Settings {
        generations: Some(3000),
        budget: None,
        target_j: None,
        polish_evaluations: 0,
        seed: 5,
        ..Settings::default()
    };
    let mut bests = Vec::new();
    let restarted = run(
        &problem,
        &Settings {
            restart_after: 60,
            ..base.clone()
        },
        &AtomicBool::new(false),
        |p, c| {
            bests.push((p.best, c.fitness));
        },
    );
    assert!(restarted.restarts >= 5, "{} restarts", restarted.restarts);
    for w in bests.windows(2) {
        assert!(
            !w[0].0.better_than(&w[1].0),
            "the best got worse: {:?} then {:?}",
            w[0].0,
            w[1].0
        );
        assert_eq!(w[1].0, w[1].1, "progress and candidate disagree");
    }
    let single = run(
        &problem,
        &Settings {
            restart_after: 0,
            ..base
        },
        &AtomicBool::new(false),
        |_, _| {},
    );
    assert_eq!(single.restarts, 0);
    assert!(restarted.feasible);
    assert!(
        !single.best.fitness.better_than(&restarted.best.fitness),
        "restarts J {} worse than one run's {}",
        restarted.best.fitness.j,
        single.best.fitness.j
    );
    let j = assert_feasible(&problem.design(&restarted.best.values, "r"), 5.0);
    approx::assert_abs_diff_eq!(j, restarted.best.fitness.j, epsilon = 1e-9);
}

#[test]
fn a_cancelled_job_returns_the_best_so_far() {
    // Deterministic: the job pauses by itself after generation 4, is read while it
    // waits, and is cancelled there (how fast a cancel lands is a benchmark's business,
    // not a unit test's).
    let gait = Gait::thesis();
    let problem = Problem::new(&d112_blank(), &gait, ProblemSettings::default()).unwrap();
    let settings = Settings {
        budget: None,
        generations: None,
        ..Settings::default()
    };
    let job = Job::spawn_pausing_after(problem.clone(), settings.clone(), Some(4));
    let t = Instant::now();
    while !job.is_paused() {
        assert!(t.elapsed() < Duration::from_secs(120), "never paused");
        std::thread::sleep(Duration::from_millis(2));
    }
    let seen = job.best().expect("best-so-far is readable while running");
    assert_eq!(seen.values.len(), 18);
    assert_eq!(job.progress().unwrap().generation, 4);
    job.cancel();
    let out = job.join().unwrap();
    assert_eq!(out.stopped, StopReason::Cancelled);
    assert_eq!(out.generations, 4);
    // The best so far is what the job showed, not polished further after the cancel.
    assert_eq!(out.best, seen);
}

#[test]
fn the_budget_holds_during_the_first_population() {
    // 20 000 candidates take about a second here; a clock that moves 1 ms per read and
    // a 3 ms budget stop the first population after a few hundred, with the best of
    // those (a wall-clock-free version of `synth --population 20000 --budget 1ms`).
    use exolink::job::StepClock;
    use exolink::synthesis::run_with_clock;
    let gait = Gait::thesis();
    let problem = Problem::new(&d112_blank(), &gait, ProblemSettings::default()).unwrap();
    let settings = Settings {
        population: 20_000,
        budget: Some(Duration::from_millis(3)),
        ..Settings::default()
    };
    let clock = StepClock::new(Duration::from_millis(1));
    let out = run_with_clock(&problem, &settings, &AtomicBool::new(false), &clock, |_, _| {});
    assert_eq!(out.stopped, StopReason::Budget);
    assert_eq!(out.generations, 0);
    assert!(out.evaluations < 2_000, "{} evaluations", out.evaluations);
    assert_eq!(out.best.values.len(), 18);
    // Generation-level budgets are exact counts of clock reads: the same run twice.
    let budgeted = Settings {
        budget: Some(Duration::from_millis(40)),
        polish_evaluations: 0,
        ..Settings::default()
    };
    let a = run_with_clock(
        &problem,
        &budgeted,
        &AtomicBool::new(false),
        &StepClock::new(Duration::from_millis(1)),
        |_, _| {},
    );
    let b = run_with_clock(
        &problem,
        &budgeted,
        &AtomicBool::new(false),
        &StepClock::new(Duration::from_millis(1)),
        |_, _| {},
    );
    assert_eq!(a.stopped, StopReason::Budget);
    assert!(a.generations > 5, "{}", a.generations);
    assert_eq!((a.generations, a.best.values.clone()), (b.generations, b.best.values));
    // Out-of-range sizes are refused by name.
    let e = Settings {
        population: 300_000,
        ..Settings::default()
    }
    .check()
    .unwrap_err();
    assert!(e.contains("population") && e.contains("20000"), "{e}");
}

#[test]
fn a_job_pauses_at_a_generation_resumes_to_the_same_result_and_cancels_while_paused() {
    let gait = Gait::thesis();
    let problem = Problem::new(&d112_blank(), &gait, ProblemSettings::default()).unwrap();
    let settings = Settings {
        generations: Some(30),
        budget: None,
        polish_evaluations: 0,
        seed: 11,
        ..Settings::default()
    };
    let reference = run(&problem, &settings, &AtomicBool::new(false), |_, _| {});
    let job = Job::spawn_pausing_after(problem.clone(), settings.clone(), Some(12));
    let t = Instant::now();
    while !job.is_paused() {
        assert!(t.elapsed() < Duration::from_secs(60), "never paused");
        std::thread::sleep(Duration::from_millis(2));
    }
    let at = job.progress().unwrap();
    assert_eq!(at.generation, 12);
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(job.progress().unwrap(), at, "a paused job moved on");
    assert!(!job.is_finished());
    job.resume();
    let out = job.join().unwrap();
    // Pausing changes nothing in the result.
    assert_eq!(out.best.values, reference.best.values);
    assert_eq!(out.history, reference.history);
    assert_eq!(out.generations, 30);
    // Cancel wakes a paused job at once.
    let job = Job::spawn_pausing_after(problem, settings, Some(3));
    while !job.is_paused() {
        std::thread::sleep(Duration::from_millis(2));
    }
    job.cancel();
    let out = job.join().unwrap();
    assert_eq!(out.stopped, StopReason::Cancelled);
    assert_eq!(out.generations, 3);
}

#[test]
fn an_infeasible_setup_ends_with_a_clear_message() {
    let gait = Gait::thesis();
    // With every link at most 60 mm the knee dyad can never reach the knee, 370 mm down
    // the thigh.
    let settings = ProblemSettings {
        max_link_mm: Some(60.0),
        ..ProblemSettings::default()
    };
    let problem = Problem::new(&d112_blank(), &gait, settings).unwrap();
    let out = run(
        &problem,
        &Settings {
            generations: Some(60),
            budget: None,
            ..Settings::default()
        },
        &AtomicBool::new(false),
        |_, _| {},
    );
    assert_eq!(out.stopped, StopReason::Generations);
    assert!(!out.feasible);
    let msg = out.diagnosis.unwrap();
    assert!(msg.contains("no feasible design") && msg.contains("I–J–K"), "{msg}");

    // Settings that name what does not exist, or make no sense, fail at once.
    let bad = |s: ProblemSettings| Problem::new(&d112_blank(), &gait, s).unwrap_err();
    let e = bad(ProblemSettings {
        bounds: vec![("l99".into(), 10.0, 20.0)],
        ..ProblemSettings::default()
    });
    assert_eq!(e, SynthError::UnknownParameter("l99".into()));
    let e = bad(ProblemSettings {
        bounds: vec![("l3".into(), 50.0, 20.0)],
        ..ProblemSettings::default()
    });
    assert!(e.to_string().contains("l3"));
    let e = bad(ProblemSettings {
        xi_mm: f64::NAN,
        ..ProblemSettings::default()
    });
    assert!(matches!(e, SynthError::Settings(_)));
}

#[test]
fn another_thigh_and_another_gait_are_used() {
    // A user with a 400 mm thigh and a gait with 10 % more knee flexion.
    let mut gait = Gait::thesis();
    for v in &mut gait.joints[1].values_rad {
        *v *= 1.1;
    }
    let settings = ProblemSettings {
        fixed: vec![("l12".into(), 400.0)],
        ..ProblemSettings::default()
    };
    let problem = Problem::new(&d112_blank(), &gait, settings).unwrap();
    let out = run(
        &problem,
        &Settings {
            generations: Some(400),
            budget: None,
            seed: 3,
            ..Settings::default()
        },
        &AtomicBool::new(false),
        |_, _| {},
    );
    assert!(out.feasible, "{:?}", out.diagnosis);
    let d = problem.design(&out.best.values, "r");
    assert_eq!(d.value("l12"), Some(400.0));
    let ev = Evaluator::new(&gait, &d.linkage).unwrap();
    let e = evaluate(&ev, &d.prepare(), 720);
    approx::assert_abs_diff_eq!(e.objective_j.unwrap(), out.best.fitness.j, epsilon = 1e-9);
}

#[test]
fn the_design_procedure_ranks_candidates_and_can_stop_at_the_first_acceptable() {
    use exolink::synthesis::procedure::{Candidates, ProcedureSettings, run_procedure, table_csv};
    let gait = Gait::thesis();
    let settings = ProcedureSettings {
        // Generation counts, not milliseconds: the same table on a loaded machine.
        generations: Some((150, 150)),
        candidates: Candidates::Thesis,
        stop_at_first_acceptable: true,
        max_error_rad: vec![("hip".into(), 0.12), ("knee".into(), 0.2)],
        ..ProcedureSettings::default()
    };
    let seen = std::sync::Mutex::new(Vec::new());
    let r = run_procedure(
        &exolink::gait::set::GaitSet::single("thesis", gait.clone()),
        &settings,
        &AtomicBool::new(false),
        |row| seen.lock().unwrap().push(row.design.clone()),
    )
    .unwrap();
    // Step one: a hip-only four-bar that follows the hip.
    assert_eq!(r.hip.design, "K1");
    assert!(
        r.hip.feasible && r.hip.errors.len() == 1 && r.hip.errors[0].max_rad < 0.12,
        "{:?}",
        r.hip
    );
    // Candidates ran in thesis order until one was acceptable; the rest were skipped.
    assert!(
        r.table.iter().any(|row| row.acceptable),
        "{:?}",
        r.table.iter().map(|x| (&x.design, x.objective_j)).collect::<Vec<_>>()
    );
    assert_eq!(r.table.len() + r.skipped.len(), 14);
    assert!(!r.skipped.is_empty());
    assert!(r.table[0].acceptable);
    for w in r.table.windows(2) {
        if w[0].acceptable == w[1].acceptable && w[0].feasible == w[1].feasible {
            assert!(w[0].objective_j.unwrap_or(f64::INFINITY) <= w[1].objective_j.unwrap_or(f64::INFINITY));
        }
    }
    assert_eq!(seen.lock().unwrap().len(), 1 + r.table.len());
    // Every acceptable row is a real, feasible design.
    for row in r.table.iter().filter(|x| x.acceptable) {
        assert_feasible(&row.result, 5.0);
    }
    let csv = table_csv(&r);
    assert!(csv.starts_with("design,type,feasible"));
    assert_eq!(csv.lines().count(), 2 + r.table.len());
}

#[test]
fn the_thigh_length_reaches_every_leg_type() {
    // The thigh is l8 in one-loop types and l12 in two-loop ones; both get the value.
    let gait = Gait::thesis();
    for code in ["B12", "D112"] {
        let (t, digits) = code.split_at(code.find(|c: char| c.is_ascii_digit()).unwrap());
        let design = exolink::structure::find_type(t).unwrap().blank_design(digits).unwrap();
        let problem = Problem::new(
            &design,
            &gait,
            ProblemSettings {
                thigh_mm: Some(402.0),
                ..ProblemSettings::default()
            },
        )
        .unwrap();
        let thigh = problem
            .linkage
            .params
            .iter()
            .position(|p| p.fixed && p.meaning.contains("thigh"))
            .unwrap();
        assert_eq!(problem.base[thigh], 402.0, "{code}");
        assert_eq!(
            (problem.linkage.params[thigh].lower, problem.linkage.params[thigh].upper),
            (402.0, 402.0)
        );
    }
    // Bounds on a fixed input are refused.
    let e = Problem::new(
        &d112_blank(),
        &gait,
        ProblemSettings {
            bounds: vec![("l12".into(), 300.0, 400.0)],
            ..ProblemSettings::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("fixed"), "{e}");
}

/// A clock the test sets by hand (ms).
struct HandClock(std::sync::atomic::AtomicU64);

impl exolink::job::Clock for HandClock {
    fn elapsed(&self) -> Duration {
        Duration::from_millis(self.0.load(std::sync::atomic::Ordering::Relaxed))
    }
}

#[test]
fn time_spent_paused_is_not_budget() {
    // Paused after generation 2 of a 1 s budget while 5 s pass: resumed, the run still
    // has its budget and reaches its generation limit (it used to end at once, the
    // pause having used the budget up).
    let gait = Gait::thesis();
    let problem = Problem::new(&d112_blank(), &gait, ProblemSettings::default()).unwrap();
    let settings = Settings {
        generations: Some(10),
        budget: Some(Duration::from_secs(1)),
        polish_evaluations: 0,
        ..Settings::default()
    };
    let clock = std::sync::Arc::new(HandClock(std::sync::atomic::AtomicU64::new(0)));
    let job = Job::spawn_with_clock(problem, settings, Some(2), clock.clone());
    let t = Instant::now();
    while !job.is_paused() {
        assert!(t.elapsed() < Duration::from_secs(120), "never paused");
        std::thread::sleep(Duration::from_millis(2));
    }
    clock.0.store(5_000, std::sync::atomic::Ordering::Relaxed);
    job.resume();
    let out = job.join().unwrap();
    assert_eq!(out.stopped, StopReason::Generations);
    assert_eq!(out.generations, 10);
    assert!(out.elapsed_s < 1.0, "{} s of budget counted", out.elapsed_s);
}

#[test]
fn the_final_polish_ends_at_the_budget_it_does_not_read() {
    // The polish (Gauss–Newton, Nelder–Mead, the per-gait refit) reads no clock: a
    // 3 s budget used to end after seconds more of polish (10.9 s), as many as its
    // evaluation count took. The clock here jumps to the budget at generation 3;
    // the polish of a million evaluations must then stop at once.
    let gait = Gait::thesis();
    let d112 = Design::thesis();
    let problem = Problem::new(&d112, &gait, ProblemSettings::default()).unwrap();
    // From D112 (feasible in the thesis's problem): the best is feasible, so it is polished.
    let settings = Settings {
        budget: Some(Duration::from_secs(1)),
        polish_evaluations: 1_000_000,
        local_search_every: 0,
        starts: vec![problem.genes(&d112.values)],
        ..Settings::default()
    };
    let clock = HandClock(std::sync::atomic::AtomicU64::new(0));
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|s| {
        s.spawn(|| {
            let mut searched = 0;
            let out =
                exolink::synthesis::run_with_clock(&problem, &settings, &AtomicBool::new(false), &clock, |p, _| {
                    if p.generation == 3 {
                        clock.0.store(1_000, std::sync::atomic::Ordering::Relaxed);
                        searched = p.evaluations;
                        // Time for the watcher to see the clock (it looks every 5 ms).
                        std::thread::sleep(Duration::from_millis(100));
                    }
                });
            let _ = tx.send((out, searched));
        });
        let (out, searched) = rx
            .recv_timeout(Duration::from_secs(300))
            .expect("the polish ran on past the budget");
        assert_eq!(out.stopped, StopReason::Budget);
        assert_eq!(out.generations, 3);
        assert!(out.feasible);
        // The search's evaluations and at most a step of each polish, where the polish
        // to convergence takes thousands.
        assert!(
            out.evaluations - searched <= 50,
            "{} polish evaluations",
            out.evaluations - searched
        );
    });
}

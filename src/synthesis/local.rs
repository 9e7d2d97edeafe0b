//! Local searches from one feasible design: a constrained Gauss–Newton method that
//! moves along active constraints, and a Nelder–Mead polish.
//!
//! A synthesised design sits against its constraints: an output on its limit, a dyad
//! at the singularity margin ξ, a four-bar's coupler as long as its rocker, a length
//! at its bound. An evolutionary search crawls along such an edge, and a barrier
//! method cannot move there at all (the barrier's gradient pushes it off the edge,
//! where J is worse). Measured on D112 (ξ = 5 mm, links ≤ 600 mm): ten 30 s runs ended
//! at J = 0.0048–0.0058 pressed against the knee's lower limit; from each of them the
//! method here reaches J = 0.0038–0.0039 within 20 000 evaluations (under a second).
//!
//! The method is sequential quadratic programming with a Gauss–Newton model: each
//! step minimises ‖r + J_r·d‖² + λ‖D·d‖² (Levenberg–Marquardt damping) subject to every
//! constraint linearised, g + J_g·d ≥ 0, and the bounds, by a small active-set
//! solve; a step that leaves a curved constraint is brought back by second-order
//! corrections (Nocedal & Wright, *Numerical Optimization*, 2nd ed., §15.6 and
//! §18.3). Derivatives are forward differences.

use super::{EvalScratch, Fitness, Problem, loop_slacks};
use nalgebra::{DMatrix, DVector};
use std::sync::atomic::{AtomicBool, Ordering};

/// Slacks below this (mm, radians counted as [`RAD_TO_MM`](super::RAD_TO_MM) mm each) start a step's
/// active set: the constraints the design is pressed against.
const TIGHT_MM: f64 = 1e-3;

/// A step keeps this much slack (mm-equivalent) on its linearised constraints, so
/// their curvature does not carry the result just outside.
const KEEP_MM: f64 = 1e-5;

/// Second-order corrections tried on a step that leaves a curved constraint.
const SOC_TRIES: usize = 3;

/// Forward-difference step, as a fraction of each bound's range.
const DIFF_STEP: f64 = 1e-7;

/// Every constraint of `x` as a signed slack (≥ 0 when met; mm, radians counted as
/// [`RAD_TO_MM`](super::RAD_TO_MM) mm) into `g`, and the weighted residuals (J = Σ r²) into `r`; `None`
/// when the linkage does not close at a reference point. The slacks are exactly those
/// [`Problem::evaluate`] counts as violation where negative (the same
/// each loop's Grashof slacks, then `Problem::sweep_slacks`).
fn residuals_and_slacks<'p>(
    problem: &'p Problem,
    x: &[f64],
    s: &mut EvalScratch<'p>,
    r: &mut Vec<f64>,
    g: &mut Vec<f64>,
) -> Option<()> {
    if problem.cases.is_some() {
        return problem.set_residuals_and_slacks(x, s, r, g);
    }
    for (&i, &xi) in problem.free.iter().zip(x) {
        s.values[i] = xi;
    }
    let p = problem.linkage.prepare(&s.values).ok()?;
    problem.evaluator.residuals(&p, &mut s.scratch, r).ok()?;
    p.rigid_positions_into(p.crank_angle(0.0), &mut s.rigid);
    problem.evaluator.feasibility(&p, &mut s.scratch, &mut s.feasibility);
    g.clear();
    for l in &problem.loops {
        g.extend(loop_slacks(&p, l, &s.rigid));
    }
    problem.sweep_slacks(&s.feasibility, g);
    Some(())
}

/// The linear model of the residuals and slacks at a point, in coordinates scaled by
/// the bounds' ranges.
struct Model {
    /// Residuals and slacks at the point.
    r: Vec<f64>,
    g: Vec<f64>,
    /// ∂r/∂x (m × d) and one ∂g_i/∂x per slack.
    jr: DMatrix<f64>,
    jg: Vec<DVector<f64>>,
}

/// The model at `x` (whose residuals and slacks are `r`, `g`) by forward differences,
/// backward where the forward point does not close; `None` where neither does.
fn model<'p>(
    problem: &'p Problem,
    x: &[f64],
    r: Vec<f64>,
    g: Vec<f64>,
    s: &mut EvalScratch<'p>,
    evals: &mut u64,
) -> Option<Model> {
    let (d, m, nc) = (x.len(), r.len(), g.len());
    let mut jr = DMatrix::<f64>::zeros(m, d);
    let mut jg = vec![DVector::<f64>::zeros(d); nc];
    let (mut r2, mut g2, mut xp) = (Vec::new(), Vec::new(), x.to_vec());
    for k in 0..d {
        let w = problem.upper[k] - problem.lower[k];
        let mut closes = |h: f64, s: &mut EvalScratch<'p>, r2: &mut Vec<f64>, g2: &mut Vec<f64>| {
            xp[k] = x[k] + h * w;
            residuals_and_slacks(problem, &xp, s, r2, g2).is_some() && r2.len() == m && g2.len() == nc
        };
        *evals += 1;
        let h = if closes(DIFF_STEP, s, &mut r2, &mut g2) {
            DIFF_STEP
        } else {
            *evals += 1;
            if !closes(-DIFF_STEP, s, &mut r2, &mut g2) {
                return None;
            }
            -DIFF_STEP
        };
        xp[k] = x[k];
        for i in 0..m {
            jr[(i, k)] = (r2[i] - r[i]) / h;
        }
        for i in 0..nc {
            jg[i][k] = (g2[i] - g[i]) / h;
        }
    }
    Some(Model { r, g, jr, jg })
}

/// The step's linear constraints `C·d ≥ e`: every slack's model g + J_g·d ≥ min(g,
/// [`KEEP_MM`]), then each bounded coordinate's two bounds; and the rows to start the
/// active set from (slacks within [`TIGHT_MM`], coordinates on a bound).
fn constraint_rows(problem: &Problem, x: &[f64], m: &Model) -> (Vec<DVector<f64>>, Vec<f64>, Vec<usize>) {
    let d = x.len();
    let mut rows = m.jg.clone();
    let mut e: Vec<f64> = m.g.iter().map(|&gi| KEEP_MM.min(gi) - gi).collect();
    let mut start: Vec<usize> = (0..m.g.len()).filter(|&i| m.g[i] <= TIGHT_MM).collect();
    for k in (0..d).filter(|&k| !problem.periodic[k]) {
        let w = problem.upper[k] - problem.lower[k];
        let unit = DVector::<f64>::from_fn(d, |q, _| if q == k { 1.0 } else { 0.0 });
        let lo = (problem.lower[k] - x[k]) / w;
        let hi = (problem.upper[k] - x[k]) / w;
        for (row, bound) in [(unit.clone(), lo), (-unit, -hi)] {
            if bound.abs() <= 1e-12 {
                start.push(rows.len());
            }
            rows.push(row);
            e.push(bound.min(0.0));
        }
    }
    (rows, e, start)
}

/// The step `d` minimising ½dᵀAd + bᵀd subject to `C·d ≥ e` (rows of `c`, `e`), by a
/// small active-set loop started from the rows in `start`: solve the equality problem
/// on the working set, release the row with the most negative multiplier, take in the
/// most violated row; `None` when the systems are singular.
fn active_set_step(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    c: &[DVector<f64>],
    e: &[f64],
    start: Vec<usize>,
) -> Option<DVector<f64>> {
    let d = b.len();
    let mut work = start;
    let mut best = None;
    for _ in 0..(2 * c.len() + 4) {
        let w = work.len();
        let mut k = DMatrix::<f64>::zeros(d + w, d + w);
        k.view_mut((0, 0), (d, d)).copy_from(a);
        let mut rhs = DVector::<f64>::zeros(d + w);
        rhs.rows_mut(0, d).copy_from(&(-b));
        for (j, &i) in work.iter().enumerate() {
            for q in 0..d {
                k[(d + j, q)] = c[i][q];
                k[(q, d + j)] = -c[i][q];
            }
            // A tiny softening: a constraint counted twice (a Grashof slack that is
            // also a dyad's margin) would make the system singular.
            k[(d + j, d + j)] = 1e-12;
            rhs[d + j] = e[i];
        }
        let sol = k.lu().solve(&rhs)?;
        let step = sol.rows(0, d).into_owned();
        let release = (0..w)
            .filter(|&j| sol[d + j] < 0.0)
            .min_by(|&p, &q| sol[d + p].total_cmp(&sol[d + q]));
        if let Some(j) = release {
            work.swap_remove(j);
            continue;
        }
        let violated = (0..c.len())
            .filter(|i| !work.contains(i))
            .map(|i| (i, c[i].dot(&step) - e[i]))
            .filter(|&(_, v)| v < -1e-12)
            .min_by(|p, q| p.1.total_cmp(&q.1));
        best = Some(step);
        match violated {
            Some((i, _)) => work.push(i),
            None => break,
        }
    }
    best
}

/// `x + d` in design coordinates (`d` scaled by the bounds' ranges), inside the
/// bounds (periodic angles wrapped).
fn moved(problem: &Problem, x: &[f64], d: &DVector<f64>) -> Vec<f64> {
    let mut xn: Vec<f64> = (0..x.len())
        .map(|k| x[k] + d[k] * (problem.upper[k] - problem.lower[k]))
        .collect();
    for (k, v) in xn.iter_mut().enumerate() {
        if !problem.periodic[k] {
            *v = v.clamp(problem.lower[k], problem.upper[k]);
        }
    }
    problem.repair(&mut xn, x);
    xn
}

/// `xn` moved back onto the constraints it violates (`g` its slacks, `rows` their
/// gradients at the step's start): the least-norm move that restores [`KEEP_MM`] on
/// their linearisation.
fn corrected(problem: &Problem, xn: &[f64], g: &[f64], rows: &[DVector<f64>]) -> Option<Vec<f64>> {
    let v: Vec<usize> = (0..g.len()).filter(|&i| g[i] < 0.0).collect();
    let c = DMatrix::from_fn(v.len(), xn.len(), |i, k| rows[v[i]][k]);
    let need = DVector::from_iterator(v.len(), v.iter().map(|&i| KEEP_MM - g[i]));
    let mut cct = &c * c.transpose();
    for i in 0..v.len() {
        cct[(i, i)] += 1e-12;
    }
    let y = cct.lu().solve(&need)?;
    Some(moved(problem, xn, &(c.transpose() * y)))
}

/// A trial point's residuals and slacks once it is feasible (after up to
/// [`SOC_TRIES`] corrections), with the point itself.
struct Trial {
    x: Vec<f64>,
    r: Vec<f64>,
    g: Vec<f64>,
}

/// Evaluates `x + step`, correcting it back onto constraints it leaves; `None` when it
/// stays infeasible or does not close.
fn trial<'p>(
    problem: &'p Problem,
    x: &[f64],
    step: &DVector<f64>,
    rows: &[DVector<f64>],
    s: &mut EvalScratch<'p>,
    evals: &mut u64,
) -> Option<Trial> {
    let (mut r, mut g) = (Vec::new(), Vec::new());
    let mut xn = moved(problem, x, step);
    for _ in 0..=SOC_TRIES {
        *evals += 1;
        residuals_and_slacks(problem, &xn, s, &mut r, &mut g)?;
        if g.iter().all(|&v| v >= 0.0) {
            return Some(Trial { x: xn, r, g });
        }
        xn = corrected(problem, &xn, &g, rows)?;
    }
    None
}

/// Constrained Gauss–Newton on J from a feasible `x0` (fitness `f0`), with at most
/// `budget` evaluations: see the module's notes. Returns the best feasible point, its
/// fitness (by [`Problem::evaluate`]) and the evaluations used; `x0` itself when no
/// step gains.
pub(crate) fn constrained_gauss_newton(
    problem: &Problem,
    x0: &[f64],
    f0: Fitness,
    budget: usize,
    cancel: &AtomicBool,
) -> (Vec<f64>, Fitness, u64) {
    let mut s = problem.scratch();
    s.case_lambda = problem.polish_weights(x0, &mut s);
    let mut evals = 1u64;
    let mut best = (x0.to_vec(), f0);
    let (mut r, mut g) = (Vec::new(), Vec::new());
    if !f0.feasible() || residuals_and_slacks(problem, x0, &mut s, &mut r, &mut g).is_none() {
        return (best.0, best.1, evals);
    }
    let mut x = x0.to_vec();
    let mut lambda = 1e-3;
    while (evals as usize) < budget && !cancel.load(Ordering::Relaxed) {
        let Some(m) = model(
            problem,
            &x,
            std::mem::take(&mut r),
            std::mem::take(&mut g),
            &mut s,
            &mut evals,
        ) else {
            break;
        };
        let (rows, e, start) = constraint_rows(problem, &x, &m);
        let jtj = m.jr.transpose() * &m.jr;
        let grad = m.jr.transpose() * DVector::from_column_slice(&m.r);
        let cost: f64 = m.r.iter().map(|v| v * v).sum();
        let mut taken = None;
        while taken.is_none() && lambda <= 1e12 && (evals as usize) < budget {
            let mut a = jtj.clone();
            for k in 0..x.len() {
                a[(k, k)] += lambda * (jtj[(k, k)] + 1e-12);
            }
            taken = active_set_step(&a, &grad, &rows, &e, start.clone())
                .and_then(|step| trial(problem, &x, &step, &rows, &mut s, &mut evals))
                .filter(|t| t.r.iter().map(|v| v * v).sum::<f64>() < cost);
            lambda = if taken.is_some() {
                (lambda / 3.0).max(1e-9)
            } else {
                lambda * 4.0
            };
        }
        let Some(t) = taken else {
            break;
        };
        let gain = (cost - t.r.iter().map(|v| v * v).sum::<f64>()) / cost.max(1e-300);
        (x, r, g) = (t.x, t.r, t.g);
        evals += 1;
        let (fx, _) = problem.evaluate(&x, None, &mut s);
        if fx.feasible() && fx.j < best.1.j {
            best = (x.clone(), fx);
        }
        if gain < 1e-12 {
            break;
        }
    }
    (best.0, best.1, evals)
}

/// Nelder–Mead on J over feasible designs (infeasible points count as worse than any
/// feasible one), in coordinates scaled by the bounds. Returns the best point, its
/// fitness and the evaluations made.
pub(crate) fn nelder_mead<'p>(
    problem: &'p Problem,
    x0: &[f64],
    f0: Fitness,
    budget: usize,
    cancel: &AtomicBool,
) -> (Vec<f64>, Fitness, u64) {
    let d = x0.len();
    let scale: Vec<f64> = (0..d).map(|k| problem.upper[k] - problem.lower[k]).collect();
    let mut s = problem.scratch();
    let evals = std::cell::Cell::new(0u64);
    let eval = |x: &mut Vec<f64>, from: &[f64], s: &mut EvalScratch<'p>| {
        problem.repair(x, from);
        evals.set(evals.get() + 1);
        problem.evaluate(x, None, s).0
    };
    let mut simplex: Vec<(Vec<f64>, Fitness)> = vec![(x0.to_vec(), f0)];
    for k in 0..d {
        let mut x = x0.to_vec();
        x[k] += 0.02 * scale[k];
        let f = eval(&mut x, x0, &mut s);
        simplex.push((x, f));
    }
    let key = |f: &Fitness| if f.feasible() { f.j } else { f64::INFINITY };
    while (evals.get() as usize) < budget && !cancel.load(Ordering::Relaxed) {
        simplex.sort_by(|a, b| key(&a.1).total_cmp(&key(&b.1)));
        let (fb, fw) = (key(&simplex[0].1), key(&simplex[d].1));
        if fw.is_finite() && fw - fb <= 1e-12 * (1.0 + fb.abs()) {
            break;
        }
        let centroid: Vec<f64> = (0..d)
            .map(|k| simplex[..d].iter().map(|p| p.0[k]).sum::<f64>() / d as f64)
            .collect();
        let worst = simplex[d].0.clone();
        let at = |t: f64| -> Vec<f64> { (0..d).map(|k| centroid[k] + t * (worst[k] - centroid[k])).collect() };
        let mut xr = at(-1.0);
        let fr = eval(&mut xr, &centroid, &mut s);
        if key(&fr) < key(&simplex[0].1) {
            let mut xe = at(-2.0);
            let fe = eval(&mut xe, &centroid, &mut s);
            simplex[d] = if key(&fe) < key(&fr) { (xe, fe) } else { (xr, fr) };
        } else if key(&fr) < key(&simplex[d - 1].1) {
            simplex[d] = (xr, fr);
        } else {
            let mut xc = at(0.5);
            let fc = eval(&mut xc, &centroid, &mut s);
            if key(&fc) < key(&simplex[d].1) {
                simplex[d] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for p in simplex.iter_mut().skip(1) {
                    let mut x: Vec<f64> = (0..d).map(|k| best[k] + 0.5 * (p.0[k] - best[k])).collect();
                    let f = eval(&mut x, &best, &mut s);
                    *p = (x, f);
                }
            }
        }
    }
    simplex.sort_by(|a, b| key(&a.1).total_cmp(&key(&b.1)));
    let (x, f) = simplex.swap_remove(0);
    (x, f, evals.get())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::analysis::evaluate::{Evaluator, evaluate};
    use crate::gait::Gait;
    use crate::linkage::design::Design;
    use crate::synthesis::{ProblemSettings, Settings, run};

    #[test]
    fn the_active_set_step_solves_a_small_qp_as_worked_by_hand() {
        // min ½|d|² − (2, 1)·d  subject to  −d₀ − d₁ ≥ −1,  d₁ ≥ 0.2,  d₀ ≥ −5.
        // By hand (KKT): both first constraints active, d = (0.8, 0.2) with multipliers
        // 1.2 and 0.4; the third, started in the working set, must be released.
        let a = DMatrix::<f64>::identity(2, 2);
        let b = DVector::from_vec(vec![-2.0, -1.0]);
        let c = vec![
            DVector::from_vec(vec![-1.0, -1.0]),
            DVector::from_vec(vec![0.0, 1.0]),
            DVector::from_vec(vec![1.0, 0.0]),
        ];
        let e = [-1.0, 0.2, -5.0];
        for start in [vec![], vec![2], vec![0, 1, 2]] {
            let d = active_set_step(&a, &b, &c, &e, start.clone()).unwrap();
            assert!(
                (d[0] - 0.8).abs() < 1e-9 && (d[1] - 0.2).abs() < 1e-9,
                "from {start:?}: {d}"
            );
        }
        // Without the constraints: the unconstrained minimiser −b.
        let d = active_set_step(&a, &b, &[], &[], vec![]).unwrap();
        assert!((d[0] - 2.0).abs() < 1e-12 && (d[1] - 1.0).abs() < 1e-12);
    }

    /// D112 at ξ = 5 mm, links ≤ 600 mm, and a design a plain evolutionary run left
    /// pressed against its constraints.
    fn pressed() -> (Problem, Vec<f64>, Fitness) {
        let settings = ProblemSettings {
            max_link_mm: Some(600.0),
            ..ProblemSettings::default()
        };
        let problem = Problem::new(&Design::thesis(), &Gait::thesis(), settings).unwrap();
        let out = run(
            &problem,
            &Settings {
                generations: Some(1500),
                budget: None,
                local_search_every: 0,
                restart_after: 0,
                polish_evaluations: 0,
                seed: 1,
                ..Settings::default()
            },
            &AtomicBool::new(false),
            |_, _| {},
        );
        assert!(out.feasible);
        // Nelder–Mead goes on until the simplex collapses against the constraints.
        let x = problem.genes(&out.best.values);
        let (x, f, _) = nelder_mead(&problem, &x, out.best.fitness, 20_000, &AtomicBool::new(false));
        (problem, x, f)
    }

    #[test]
    fn a_design_pressed_against_its_constraints_slides_along_them() {
        let (problem, x0, f0) = pressed();
        let (mut s, mut r, mut g) = (problem.scratch(), Vec::new(), Vec::new());
        residuals_and_slacks(&problem, &x0, &mut s, &mut r, &mut g).unwrap();
        let tight = g.iter().filter(|&&v| v <= TIGHT_MM).count();
        let cancel = AtomicBool::new(false);
        let (_, f_nm, _) = nelder_mead(&problem, &x0, f0, 5000, &cancel);
        let (x, f, n) = constrained_gauss_newton(&problem, &x0, f0, 5000, &cancel);
        println!(
            "start J {} ({tight} constraints within {TIGHT_MM} mm), Nelder–Mead {}, constrained Gauss–Newton {} in {n} evaluations",
            f0.j, f_nm.j, f.j
        );
        assert!(tight >= 1, "the start is not against a constraint: {g:?}");
        assert!(f.feasible() && n <= 5000 + 64);
        assert!(
            f.j < 0.9 * f0.j && f.j < f_nm.j,
            "J {} from {} (Nelder–Mead {})",
            f.j,
            f0.j,
            f_nm.j
        );
        // The independent evaluation (scalar sweep at twice the samples) agrees that
        // every constraint holds, and on J.
        let design = problem.design(&problem.values(&x), "polished");
        let ev = Evaluator::new(&Gait::thesis(), &design.linkage).unwrap();
        let e = evaluate(&ev, &design.prepare(), 1440);
        assert!(
            e.sweep.assembles() && e.sweep.min_margin_mm() >= 5.0 - 1e-6,
            "margin {}",
            e.sweep.min_margin_mm()
        );
        assert!(
            e.four_bars.iter().all(|b| b.crank_shortest_coupler_longest),
            "{:?}",
            e.four_bars
        );
        assert!(e.outputs.iter().all(|o| o.within_limits), "{:?}", e.outputs);
        assert!((e.objective_j.unwrap() - f.j).abs() < 1e-9);
    }

    #[test]
    fn no_feasible_coordinate_move_improves_on_a_converged_result() {
        // First-order check at the method's end point: along each coordinate, at
        // several step sizes, every feasible neighbour is worse.
        let (problem, x0, f0) = pressed();
        let (x, f, _) = constrained_gauss_newton(&problem, &x0, f0, 40_000, &AtomicBool::new(false));
        let mut s = problem.scratch();
        let (lo, hi) = problem.bounds();
        for k in 0..x.len() {
            for step in [-1e-3, -1e-5, 1e-5, 1e-3] {
                let mut y = x.clone();
                y[k] += step * (hi[k] - lo[k]);
                if y[k] < lo[k] || y[k] > hi[k] {
                    continue;
                }
                let fy = problem.evaluate(&y, None, &mut s).0;
                assert!(
                    !(fy.feasible() && fy.j < f.j * (1.0 - 1e-9)),
                    "coordinate {k} by {step}: J {} < {}",
                    fy.j,
                    f.j
                );
            }
        }
    }
}

//! The thesis's real-coded genetic algorithm: binary tournaments under Deb's rules,
//! SBX crossover and polynomial mutation.

use super::*;

/// One generation of the real-coded GA: binary tournaments (Deb's rules), SBX
/// crossover, polynomial mutation, then the best of parents and children survive.
pub(super) fn ga_generation(problem: &Problem, pop: &mut Vec<Member>, rng: &mut Rng) -> u64 {
    let np = pop.len();
    let d = problem.dimension();
    let (eta_c, eta_m, p_c) = (15.0, 20.0, 0.9);
    let p_m = 1.0 / d as f64;
    let pick = |rng: &mut Rng, pop: &[Member]| {
        let (a, b) = (rng.below(pop.len()), rng.below(pop.len()));
        if pop[a].f.better_than(&pop[b].f) { a } else { b }
    };
    let mut children: Vec<Vec<f64>> = Vec::with_capacity(np);
    while children.len() < np {
        let (pa, pb) = (pick(rng, pop), pick(rng, pop));
        let (mut c1, mut c2) = (pop[pa].x.clone(), pop[pb].x.clone());
        if rng.uniform() < p_c {
            for k in 0..d {
                if rng.uniform() < 0.5 {
                    continue;
                }
                let u = rng.uniform();
                let beta = if u <= 0.5 {
                    (2.0 * u).powf(1.0 / (eta_c + 1.0))
                } else {
                    (1.0 / (2.0 * (1.0 - u))).powf(1.0 / (eta_c + 1.0))
                };
                let (x1, x2) = (c1[k], c2[k]);
                c1[k] = 0.5 * ((1.0 + beta) * x1 + (1.0 - beta) * x2);
                c2[k] = 0.5 * ((1.0 - beta) * x1 + (1.0 + beta) * x2);
            }
        }
        for c in [&mut c1, &mut c2] {
            for k in 0..d {
                if rng.uniform() < p_m {
                    let u = rng.uniform();
                    let delta = if u < 0.5 {
                        (2.0 * u).powf(1.0 / (eta_m + 1.0)) - 1.0
                    } else {
                        1.0 - (2.0 * (1.0 - u)).powf(1.0 / (eta_m + 1.0))
                    };
                    c[k] += delta * (problem.upper[k] - problem.lower[k]);
                }
            }
        }
        problem.repair(&mut c1, &pop[pa].x);
        problem.repair(&mut c2, &pop[pb].x);
        children.push(c1);
        if children.len() < np {
            children.push(c2);
        }
    }
    // A child must beat the population's worst member to survive.
    let worst = pop
        .iter()
        .map(|m| m.f)
        .fold(None::<Fitness>, |w, f| match w {
            Some(w) if w.better_than(&f) => Some(f),
            Some(w) => Some(w),
            None => Some(f),
        })
        .unwrap_or(Fitness::WORST);
    let thresholds = vec![worst; children.len()];
    let fits = evaluate_all(problem, &children, Some(&thresholds));
    let mut all: Vec<Member> = std::mem::take(pop);
    for (x, (f, full)) in children.into_iter().zip(fits) {
        if full {
            all.push(Member { x, f });
        }
    }
    // Stable sort by Deb's rules keeps the result independent of thread timing.
    all.sort_by(|a, b| {
        if a.f.better_than(&b.f) {
            std::cmp::Ordering::Less
        } else if b.f.better_than(&a.f) {
            std::cmp::Ordering::Greater
        } else {
            std::cmp::Ordering::Equal
        }
    });
    all.truncate(np);
    *pop = all;
    np as u64
}

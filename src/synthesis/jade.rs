//! JADE (Zhang & Sanderson 2009): differential evolution with current-to-pbest
//! mutation, self-adapting F and CR, and an archive of replaced parents.

use super::*;

/// JADE state: adaptive means of F and CR, and the archive of replaced parents.
pub(super) struct Jade {
    pub(super) mu_f: f64,
    pub(super) mu_cr: f64,
    pub(super) archive: Vec<Vec<f64>>,
}

impl Jade {
    pub(super) fn new() -> Self {
        Self {
            mu_f: 0.5,
            mu_cr: 0.5,
            archive: Vec::new(),
        }
    }

    /// One generation of current-to-pbest/1/bin; returns evaluations made.
    pub(super) fn generation(&mut self, problem: &Problem, pop: &mut [Member], rng: &mut Rng) -> u64 {
        let np = pop.len();
        let d = problem.dimension();
        // Rank for p-best: the top 10 % (at least two).
        let mut order: Vec<usize> = (0..np).collect();
        order.sort_by(|&a, &b| rank(&pop[a].f, &pop[b].f).then(a.cmp(&b)));
        let top = (np / 10).max(2);
        let mut trials = Vec::with_capacity(np);
        let mut params = Vec::with_capacity(np);
        for i in 0..np {
            let cr = (self.mu_cr + 0.1 * rng.normal()).clamp(0.0, 1.0);
            let mut f = self.mu_f + 0.1 * rng.cauchy();
            while f <= 0.0 {
                f = self.mu_f + 0.1 * rng.cauchy();
            }
            let f = f.min(1.0);
            let pb = order[rng.below(top)];
            let r1 = loop {
                let r = rng.below(np);
                if r != i {
                    break r;
                }
            };
            let pool = np + self.archive.len();
            let r2 = loop {
                let r = rng.below(pool);
                if r != i && r != r1 {
                    break r;
                }
            };
            let x2 = if r2 < np { &pop[r2].x } else { &self.archive[r2 - np] };
            let xi = &pop[i].x;
            let jrand = rng.below(d);
            let mut u = xi.clone();
            for k in 0..d {
                if k == jrand || rng.uniform() < cr {
                    u[k] = xi[k] + f * (pop[pb].x[k] - xi[k]) + f * (pop[r1].x[k] - x2[k]);
                }
            }
            problem.repair(&mut u, xi);
            trials.push(u);
            params.push((f, cr));
        }
        let thresholds: Vec<Fitness> = pop.iter().map(|m| m.f).collect();
        let fits = evaluate_all(problem, &trials, Some(&thresholds));
        let (mut sf, mut scr) = (Vec::new(), Vec::new());
        for (i, ((u, (fit, full)), (f, cr))) in trials.into_iter().zip(fits).zip(params).enumerate() {
            // A lower-bound score (the whole-revolution check skipped) never replaces.
            if full && fit.not_worse_than(&pop[i].f) {
                if fit.better_than(&pop[i].f) {
                    sf.push(f);
                    scr.push(cr);
                    self.archive.push(std::mem::take(&mut pop[i].x));
                }
                pop[i] = Member { x: u, f: fit };
            }
        }
        while self.archive.len() > np {
            let k = rng.below(self.archive.len());
            self.archive.swap_remove(k);
        }
        if !sf.is_empty() {
            let c = 0.1;
            self.mu_cr = (1.0 - c) * self.mu_cr + c * scr.iter().sum::<f64>() / scr.len() as f64;
            let lehmer = sf.iter().map(|f| f * f).sum::<f64>() / sf.iter().sum::<f64>();
            self.mu_f = (1.0 - c) * self.mu_f + c * lehmer;
        }
        np as u64
    }
}

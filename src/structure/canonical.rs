//! Canonical forms of coloured link graphs: types that are the same mechanism up to
//! relabelling are found and removed.

use super::*;

/// Removes types whose coloured link graphs are isomorphic to an earlier one; returns
/// the kept types and the number removed.
pub fn dedup_isomorphic(types: Vec<LinkageType>) -> (Vec<LinkageType>, usize) {
    let mut seen: Vec<Vec<u8>> = Vec::new();
    let mut kept = Vec::new();
    let mut removed = 0;
    for t in types {
        let f = t.canonical_form();
        if seen.contains(&f) {
            removed += 1;
        } else {
            seen.push(f);
            kept.push(t);
        }
    }
    (kept, removed)
}

/// Canonical form of a link graph (`roles[i]` colours vertex i; `edges` are joints):
/// the lexicographically smallest adjacency matrix over all vertex orders that keep the
/// coloured vertices (ground, crank, outputs) in colour order. Equal forms ⟺
/// colour-preserving isomorphic graphs (exhaustive over the uncoloured vertices, which
/// number at most a handful here).
pub fn canonical_graph_form(roles: &[Role], edges: &[(usize, usize)]) -> Vec<u8> {
    let n = roles.len();
    let colour = |r: Role| match r {
        Role::Ground => 0,
        Role::Crank => 1,
        Role::Output(k) => 1 + k,
        Role::Coupler | Role::Auxiliary => usize::MAX,
    };
    let mut fixed: Vec<usize> = (0..n).filter(|&i| colour(roles[i]) != usize::MAX).collect();
    fixed.sort_by_key(|&i| colour(roles[i]));
    let free: Vec<usize> = (0..n).filter(|&i| colour(roles[i]) == usize::MAX).collect();
    let mut adj = vec![vec![0u8; n]; n];
    for &(a, b) in edges {
        adj[a][b] += 1;
        adj[b][a] += 1;
    }
    let mut best: Option<Vec<u8>> = None;
    let mut perm = free.clone();
    permute(&mut perm, 0, &mut |p| {
        let order: Vec<usize> = fixed.iter().chain(p.iter()).copied().collect();
        let mut form: Vec<u8> = fixed.iter().map(|&i| colour(roles[i]) as u8).collect();
        form.push(u8::MAX);
        for &a in &order {
            for &b in &order {
                form.push(adj[a][b]);
            }
        }
        if best.as_ref().is_none_or(|b| form < *b) {
            best = Some(form);
        }
    });
    best.unwrap_or_default()
}

pub(super) fn permute(v: &mut Vec<usize>, k: usize, f: &mut impl FnMut(&[usize])) {
    if k == v.len() {
        f(v);
        return;
    }
    for i in k..v.len() {
        v.swap(k, i);
        permute(v, k + 1, f);
        v.swap(k, i);
    }
}

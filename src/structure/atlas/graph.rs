//! Small simple graphs (at most [`MAX_VERTICES`] vertices) as adjacency bitmasks, with an
//! exact canonical form for vertex-coloured graphs.
//!
//! The canonical form is found by individualisation and refinement, the method of
//! McKay's nauty (McKay & Piperno, "Practical graph isomorphism, II", J. Symbolic
//! Computation 60, 2014): the colour partition is refined until equitable (every vertex
//! of a cell has the same number of neighbours in each cell), a vertex of the first
//! non-trivial cell is individualised, and so on down to discrete partitions; the
//! canonical form is the smallest adjacency code over those leaves. Two coloured graphs
//! are isomorphic exactly when their forms are equal.

/// Largest number of vertices a [`Graph`] holds.
pub const MAX_VERTICES: usize = 16;

/// A simple undirected graph on vertices `0..n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Graph {
    n: usize,
    adj: [u16; MAX_VERTICES],
}

/// A canonical form: the vertex count, the colours in canonical order and the upper
/// triangle of the canonically relabelled adjacency matrix.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Canonical {
    n: usize,
    colours: Vec<u8>,
    code: u128,
}

impl Graph {
    /// `n` vertices, no edges (`n` ≤ [`MAX_VERTICES`], larger values are cut there).
    pub fn empty(n: usize) -> Self {
        Graph {
            n: n.min(MAX_VERTICES),
            adj: [0; MAX_VERTICES],
        }
    }

    /// A graph from its edge list; edges outside `0..n` and loops are ignored.
    pub fn from_edges(n: usize, edges: &[(usize, usize)]) -> Self {
        let mut g = Graph::empty(n);
        for &(a, b) in edges {
            g.add_edge(a, b);
        }
        g
    }

    /// Number of vertices.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Adds the edge `a–b` (ignored when out of range or a loop).
    pub fn add_edge(&mut self, a: usize, b: usize) {
        if a < self.n && b < self.n && a != b {
            self.adj[a] |= 1 << b;
            self.adj[b] |= 1 << a;
        }
    }

    /// Neighbours of `v` as a bitmask.
    pub fn neighbours(&self, v: usize) -> u16 {
        self.adj[v]
    }

    /// True when `a` and `b` are adjacent.
    pub fn has_edge(&self, a: usize, b: usize) -> bool {
        self.adj[a] >> b & 1 == 1
    }

    /// Degree of `v`.
    pub fn degree(&self, v: usize) -> usize {
        self.adj[v].count_ones() as usize
    }

    /// Number of edges.
    pub fn edges(&self) -> usize {
        self.adj[..self.n]
            .iter()
            .map(|a| a.count_ones() as usize)
            .sum::<usize>()
            / 2
    }

    /// The edges `(a, b)` with `a < b`.
    pub fn edge_list(&self) -> Vec<(usize, usize)> {
        (0..self.n)
            .flat_map(|a| {
                (a + 1..self.n)
                    .filter(move |&b| self.has_edge(a, b))
                    .map(move |b| (a, b))
            })
            .collect()
    }

    /// Number of edges with both ends in the vertex set `s` (a bitmask).
    pub fn edges_within(&self, s: u16) -> usize {
        (0..self.n)
            .filter(|&v| s >> v & 1 == 1)
            .map(|v| (self.adj[v] & s).count_ones() as usize)
            .sum::<usize>()
            / 2
    }

    /// True when every vertex can reach every other.
    pub fn connected(&self) -> bool {
        if self.n == 0 {
            return true;
        }
        let all = full(self.n);
        let mut seen = 1u16;
        let mut frontier = 1u16;
        while frontier != 0 {
            let mut next = 0;
            for v in bits(frontier) {
                next |= self.adj[v];
            }
            frontier = next & !seen & all;
            seen |= frontier;
        }
        seen == all
    }

    /// The canonical form with every vertex the same colour.
    pub fn canonical(&self) -> Canonical {
        self.canonical_coloured(&vec![0; self.n])
    }

    /// The canonical form with vertex `v` coloured `colours[v]`: equal for two coloured
    /// graphs exactly when an isomorphism maps each vertex to one of its colour.
    pub fn canonical_coloured(&self, colours: &[u8]) -> Canonical {
        let mut cells: Vec<Vec<usize>> = Vec::new();
        let mut order: Vec<u8> = colours.iter().copied().take(self.n).collect();
        order.sort_unstable();
        order.dedup();
        for &c in &order {
            cells.push((0..self.n).filter(|&v| colours.get(v) == Some(&c)).collect());
        }
        let mut best: Option<(u128, Vec<usize>)> = None;
        self.search(cells, &mut best);
        let code = best.map_or(0, |b| b.0);
        let mut sorted: Vec<u8> = colours.iter().copied().take(self.n).collect();
        sorted.sort_unstable();
        Canonical {
            n: self.n,
            colours: sorted,
            code,
        }
    }

    /// The search tree of individualisation and refinement below `cells`.
    fn search(&self, cells: Vec<Vec<usize>>, best: &mut Option<(u128, Vec<usize>)>) {
        let cells = self.refine(cells);
        let Some(target) = cells.iter().position(|c| c.len() > 1) else {
            let labelling: Vec<usize> = cells.iter().map(|c| c[0]).collect();
            let code = self.code(&labelling);
            if best.as_ref().is_none_or(|b| code < b.0) {
                *best = Some((code, labelling));
            }
            return;
        };
        for &v in &cells[target] {
            let mut next = cells.clone();
            let rest: Vec<usize> = next[target].iter().copied().filter(|&w| w != v).collect();
            next[target] = vec![v];
            next.insert(target + 1, rest);
            self.search(next, best);
        }
    }

    /// The coarsest equitable refinement of an ordered partition: cells split by the
    /// number of neighbours in each cell, pieces ordered by that count, until stable.
    /// The result depends only on the graph and the partition, not on vertex labels.
    fn refine(&self, mut cells: Vec<Vec<usize>>) -> Vec<Vec<usize>> {
        loop {
            let masks: Vec<u16> = cells.iter().map(|c| c.iter().fold(0, |m, &v| m | 1 << v)).collect();
            let mut out = Vec::with_capacity(cells.len());
            for cell in &cells {
                let key = |v: usize| -> Vec<u32> { masks.iter().map(|m| (self.adj[v] & m).count_ones()).collect() };
                let mut keyed: Vec<(Vec<u32>, usize)> = cell.iter().map(|&v| (key(v), v)).collect();
                keyed.sort();
                let mut piece: Vec<usize> = Vec::new();
                for (i, (k, v)) in keyed.iter().enumerate() {
                    if i > 0 && *k != keyed[i - 1].0 {
                        out.push(std::mem::take(&mut piece));
                    }
                    piece.push(*v);
                }
                out.push(piece);
            }
            if out.len() == cells.len() {
                return out;
            }
            cells = out;
        }
    }

    /// Upper triangle of the adjacency matrix relabelled so that `labelling[i]` becomes
    /// vertex `i`, read row by row into bits (most significant first).
    fn code(&self, labelling: &[usize]) -> u128 {
        let mut code = 0u128;
        for i in 0..self.n {
            for j in i + 1..self.n {
                code = code << 1 | u128::from(self.has_edge(labelling[i], labelling[j]));
            }
        }
        code
    }
}

/// The bitmask of vertices `0..n`.
pub fn full(n: usize) -> u16 {
    if n >= 16 { u16::MAX } else { (1u16 << n) - 1 }
}

/// The set bits of a mask, lowest first (one definition, shared with the group kinds'
/// atlas builders).
pub use crate::linkage::groups::assur::bits;

#[cfg(test)]
mod tests {
    use super::*;

    /// Every relabelling of a graph: the brute-force reference for small graphs.
    fn relabel(g: &Graph, perm: &[usize]) -> Graph {
        let edges: Vec<(usize, usize)> = g.edge_list().iter().map(|&(a, b)| (perm[a], perm[b])).collect();
        Graph::from_edges(g.n(), &edges)
    }

    fn permutations(n: usize) -> Vec<Vec<usize>> {
        if n == 0 {
            return vec![vec![]];
        }
        let mut out = Vec::new();
        for p in permutations(n - 1) {
            for i in 0..n {
                let mut q = p.clone();
                q.insert(i, n - 1);
                out.push(q);
            }
        }
        out
    }

    #[test]
    fn the_canonical_form_is_the_same_for_every_relabelling_and_tells_graphs_apart() {
        // The 3-prism and the utility graph K3,3: both 3-regular on six vertices.
        let prism = Graph::from_edges(
            6,
            &[(0, 1), (1, 2), (2, 0), (3, 4), (4, 5), (5, 3), (0, 3), (1, 4), (2, 5)],
        );
        let k33 = Graph::from_edges(
            6,
            &[(0, 3), (0, 4), (0, 5), (1, 3), (1, 4), (1, 5), (2, 3), (2, 4), (2, 5)],
        );
        assert_ne!(prism.canonical(), k33.canonical());
        for p in permutations(6) {
            assert_eq!(relabel(&prism, &p).canonical(), prism.canonical());
            assert_eq!(relabel(&k33, &p).canonical(), k33.canonical());
        }
    }

    #[test]
    fn colours_count_and_a_brute_force_search_agrees_on_all_graphs_of_five_vertices() {
        // Every graph on five labelled vertices, classed by brute force (the least edge
        // code over all 120 relabellings) and by the canonical form: the same classes,
        // and 34 of them (the number of graphs on five vertices, OEIS A000088).
        let pairs: Vec<(usize, usize)> = (0..5).flat_map(|a| (a + 1..5).map(move |b| (a, b))).collect();
        let perms = permutations(5);
        let mut brute = std::collections::BTreeMap::new();
        let mut ours = std::collections::BTreeMap::new();
        for mask in 0u32..1 << pairs.len() {
            let edges: Vec<(usize, usize)> = (0..pairs.len())
                .filter(|i| mask >> i & 1 == 1)
                .map(|i| pairs[i])
                .collect();
            let g = Graph::from_edges(5, &edges);
            let key = perms.iter().map(|p| relabel(&g, p).code(&[0, 1, 2, 3, 4])).min();
            let b = brute.len();
            let bc = *brute.entry(key).or_insert(b);
            let o = ours.len();
            let oc = *ours.entry(g.canonical()).or_insert(o);
            assert_eq!(bc, oc, "graph {edges:?} classed differently");
        }
        assert_eq!((brute.len(), ours.len()), (34, 34));
        // A path with one end coloured differs from it with the middle coloured.
        let path = Graph::from_edges(3, &[(0, 1), (1, 2)]);
        assert_ne!(path.canonical_coloured(&[1, 0, 0]), path.canonical_coloured(&[0, 1, 0]));
        assert_eq!(path.canonical_coloured(&[1, 0, 0]), path.canonical_coloured(&[0, 0, 1]));
    }
}

//! An atlas leg in words: its stable id, every link as the list of its joints, which
//! link is ground, crank, thigh and shank, and its Assur groups in solve order — the
//! names the compiled linkage uses.

use super::compile::{link_name, name_joints};
use super::graph::bits;
use super::{Assignment, AtlasError, assignments, chains};
use serde::Serialize;

/// An atlas leg's id, `"<links>-<number>"` (e.g. `8-123`): the number is the leg's place
/// in [`assignments`]' order, which follows the chains' canonical forms and so does not
/// depend on how the enumeration ran.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LegId {
    /// Links per chain.
    pub links: usize,
    /// Index in [`assignments`].
    pub index: usize,
}

impl std::fmt::Display for LegId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}-{}", self.links, self.index)
    }
}

impl std::str::FromStr for LegId {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not an atlas leg id such as 8-123 (links-number)");
        let (l, i) = s.split_once('-').ok_or_else(bad)?;
        // Only the canonical spelling: an id names a file (`legs/8-123.json`) and a row,
        // so `08-123`, `8-+123` or ` 8-123` would be a second name for one leg.
        let canonical =
            |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()) && (t == "0" || !t.starts_with('0'));
        if !canonical(l) || !canonical(i) {
            return Err(bad());
        }
        let links: usize = l.parse().map_err(|_| bad())?;
        let index: usize = i.parse().map_err(|_| bad())?;
        if !matches!(links, 6 | 8 | 10) {
            return Err(format!("`{s}`: the atlas has 6-, 8- and 10-link legs"));
        }
        Ok(LegId { links, index })
    }
}

/// One body of a leg: its name and joints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Body {
    /// `ground`, else the link's joints' names run together (`BCD`).
    pub name: String,
    /// Its joints.
    pub joints: Vec<String>,
}

/// One Assur group of a leg.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroupSheet {
    /// `dyad`, `triad`, `four-loop` or `N-link group`.
    pub class: String,
    /// Its links' names.
    pub links: Vec<String>,
}

/// An atlas leg described.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LegSheet {
    /// Its id.
    pub id: String,
    /// Links per chain (the ground included).
    pub links: usize,
    /// Index of its chain in [`chains`].
    pub chain: usize,
    /// Every body, the ground first.
    pub bodies: Vec<Body>,
    /// The roles' link names.
    pub ground: String,
    /// The driven link.
    pub crank: String,
    /// The thigh (pivoted on the ground at the hip H, jointed to the shank at the knee K).
    pub thigh: String,
    /// The shank.
    pub shank: String,
    /// The groups in solve order after the crank.
    pub groups: Vec<GroupSheet>,
    /// The groups beyond dyads it needs, in words.
    pub needs: String,
    /// True when exolink solves every group it needs.
    pub solvable: bool,
    /// exolink's leg types that are this leg (`KCG (thesis D)`), if any.
    pub types: Vec<String>,
}

/// The assignment an id names, with its chain.
pub fn leg(id: LegId) -> Result<(super::graph::Graph, Assignment), AtlasError> {
    let atlas = enumerated(id.links)?;
    let (chains, legs) = (&atlas.0, &atlas.1);
    let a = legs.get(id.index).cloned().ok_or(AtlasError::NoLeg {
        id: id.to_string(),
        count: legs.len(),
    })?;
    let g = chains.get(a.chain).copied().ok_or(AtlasError::NoLeg {
        id: id.to_string(),
        count: legs.len(),
    })?;
    Ok((g, a))
}

/// Every chain of a link count and every leg made of them.
type Enumerated = (Vec<super::graph::Graph>, Vec<Assignment>);

/// The chains and legs of `links` links, enumerated once per process (10 links take
/// seconds, and a screen asks for a leg once per assembly mode).
fn enumerated(links: usize) -> Result<std::sync::Arc<Enumerated>, AtlasError> {
    type Cache = std::sync::Mutex<std::collections::HashMap<usize, std::sync::Arc<Enumerated>>>;
    static CACHE: std::sync::OnceLock<Cache> = std::sync::OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    if let Some(hit) = cache.lock().ok().and_then(|m| m.get(&links).cloned()) {
        return Ok(hit);
    }
    let made = std::sync::Arc::new((chains(links, false)?, assignments(links)?));
    if let Ok(mut m) = cache.lock() {
        m.insert(links, made.clone());
    }
    Ok(made)
}

/// The sheet of leg `id`.
pub fn describe(id: LegId) -> Result<LegSheet, AtlasError> {
    let (g, a) = leg(id)?;
    let names = name_joints(&g, &a);
    let name_of = |v: usize| {
        if v == a.ground {
            "ground".to_string()
        } else {
            link_name(&g, &names, v)
        }
    };
    let mut order = vec![a.ground, a.crank];
    order.extend(a.groups.iter().flat_map(|x| bits(x.links)));
    let bodies = order
        .iter()
        .map(|&v| {
            let mut joints: Vec<String> = bits(g.neighbours(v)).map(|u| names.of(v, u).to_string()).collect();
            joints.sort();
            Body {
                name: name_of(v),
                joints,
            }
        })
        .collect();
    Ok(LegSheet {
        id: id.to_string(),
        links: id.links,
        chain: a.chain,
        bodies,
        ground: name_of(a.ground),
        crank: name_of(a.crank),
        thigh: name_of(a.thigh),
        shank: name_of(a.shank),
        groups: a
            .groups
            .iter()
            .map(|x| GroupSheet {
                class: x.class.name(),
                links: bits(x.links).map(name_of).collect(),
            })
            .collect(),
        needs: a.needs(),
        solvable: a.solvable(),
        types: type_names(id),
    })
}

/// The atlas leg a linkage with leg roles is: its bodies (the ground and every link)
/// joined where they share a joint, coloured by role, matched by canonical form. `None`
/// for a linkage without a shank role or of a size the atlas does not cover.
pub fn locate(lk: &crate::Linkage) -> Option<LegId> {
    locate_in(lk, &mut Atlases::default())
}

/// Chains and leg assignments by link count, each enumerated once for many lookups.
#[derive(Default)]
struct Atlases(std::collections::HashMap<usize, (Vec<super::graph::Graph>, Vec<Assignment>)>);

impl Atlases {
    fn of(&mut self, n: usize) -> Option<&(Vec<super::graph::Graph>, Vec<Assignment>)> {
        if let std::collections::hash_map::Entry::Vacant(e) = self.0.entry(n) {
            e.insert((chains(n, false).ok()?, assignments(n).ok()?));
        }
        self.0.get(&n)
    }
}

/// [`locate`] with the atlases enumerated so far.
fn locate_in(lk: &crate::Linkage, atlases: &mut Atlases) -> Option<LegId> {
    let leg = lk.leg?;
    let bodies: Vec<&[usize]> = std::iter::once(lk.ground_joints.as_slice())
        .chain(lk.links.iter().map(|l| l.joints.as_slice()))
        .collect();
    let n = bodies.len();
    let mut g = super::graph::Graph::empty(n);
    for a in 0..n {
        for b in a + 1..n {
            if bodies[a].iter().any(|j| bodies[b].contains(j)) {
                g.add_edge(a, b);
            }
        }
    }
    let mut colours = vec![0u8; n];
    for (v, k) in [(0, 1), (1 + lk.crank().0, 2), (1 + leg.thigh, 3), (1 + leg.shank?, 4)] {
        colours[v] = k;
    }
    let form = g.canonical_coloured(&colours);
    let (chains, legs) = atlases.of(n)?;
    let index = legs.iter().position(|a| {
        let mut c = vec![0u8; n];
        for (v, k) in [(a.ground, 1), (a.crank, 2), (a.thigh, 3), (a.shank, 4)] {
            c[v] = k;
        }
        chains[a.chain].canonical_coloured(&c) == form
    })?;
    Some(LegId { links: n, index })
}

/// exolink's leg types (type synthesis on the thesis's driving four-bar) by the atlas
/// leg each is, named with the thesis's letter where it has one (`KCG (thesis D)`).
pub fn type_map() -> std::collections::BTreeMap<LegId, Vec<String>> {
    let mut out: std::collections::BTreeMap<LegId, Vec<String>> = std::collections::BTreeMap::new();
    let mut atlases = Atlases::default();
    for t in crate::structure::leg_family() {
        let Some(code) = t.configurations().first().cloned() else {
            continue;
        };
        let Some(id) = t.design(&code).ok().and_then(|d| locate_in(&d, &mut atlases)) else {
            continue;
        };
        out.entry(id).or_default().push(match &t.thesis_name {
            Some(l) => format!("{} (thesis {l})", t.name),
            None => t.name.clone(),
        });
    }
    out
}

/// The names of exolink's leg types that are atlas leg `id` (see [`type_map`]).
pub fn type_names(id: LegId) -> Vec<String> {
    type_map().remove(&id).unwrap_or_default()
}

/// A design of leg `id` with dimensions that assemble (not yet synthesised): random
/// poses, `poses_per_seed` for each seed of `seeds` in turn, `cancel` honoured between
/// seeds. Named `atlas leg ID`, type `atlasID`.
pub fn design(
    id: LegId,
    seeds: std::ops::RangeInclusive<u64>,
    poses_per_seed: usize,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<crate::Design, AtlasError> {
    let (g, a) = leg(id)?;
    let lk = super::compile::compile(&g, &a).map_err(|e| AtlasError::Compile {
        id: id.to_string(),
        message: e.to_string(),
    })?;
    let mut poses = 0;
    for seed in seeds {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(AtlasError::Cancelled(id.to_string()));
        }
        poses += poses_per_seed;
        if let Some(values) = crate::structure::find_assembling_values(&lk, seed, poses_per_seed, 360, 1.0) {
            let description = format!(
                "atlas leg {id} (chain {} of the {}-link chains, {}); dimensions that assemble, not yet synthesised",
                a.chain,
                id.links,
                a.needs()
            );
            let name = format!("atlas leg {id}");
            return crate::Design::new(&name, &format!("atlas{id}"), &description, lk, values).map_err(|e| {
                AtlasError::Compile {
                    id: id.to_string(),
                    message: e.to_string(),
                }
            });
        }
    }
    Err(AtlasError::NoDimensions {
        id: id.to_string(),
        poses,
    })
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::LegId;

    #[test]
    fn a_leg_id_has_one_spelling() {
        assert_eq!("8-123".parse::<LegId>(), Ok(LegId { links: 8, index: 123 }));
        assert_eq!("6-0".parse::<LegId>(), Ok(LegId { links: 6, index: 0 }));
        assert_eq!("10-7".parse::<LegId>(), Ok(LegId { links: 10, index: 7 }));
        for bad in [
            "8-+1", " 8-288", "8-288 ", "08-288", "8-0288", "8--1", "8-", "-1", "8", "8-1-2", "８-1",
        ] {
            let e = bad.parse::<LegId>().expect_err(bad);
            assert!(e.contains("is not an atlas leg id"), "{bad}: {e}");
        }
        assert!(
            "7-1"
                .parse::<LegId>()
                .expect_err("7 links")
                .contains("6-, 8- and 10-link")
        );
    }
}

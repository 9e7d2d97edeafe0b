//! Type synthesis: counts, the thesis's type D, structural checks, isomorphism; the atlas
//! screen on the command line (`type_synthesis/screen.rs`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
#[path = "type_synthesis/screen.rs"]
mod screen;

use exolink::Design;
use exolink::structure::{
    Family, check_structure, dedup_isomorphic, find_assembling_values, leg_family, parse_design, successive,
};

fn counts(types: &[exolink::structure::LinkageType]) -> (usize, usize) {
    (types.len(), types.iter().map(|t| t.designs().len()).sum())
}

#[test]
fn successive_family_reproduces_the_thesis_counts() {
    assert_eq!(counts(&successive(1)), (1, 2));
    assert_eq!(counts(&successive(2)), (3, 12));
    assert_eq!(counts(&successive(3)), (15, 120));
    assert_eq!(counts(&successive(4)), (105, 1680));
    // No two are isomorphic (coloured link graphs).
    for n in 1..=4 {
        let (kept, removed) = dedup_isomorphic(successive(n));
        assert_eq!(removed, 0, "{n} outputs");
        assert_eq!(kept.len(), successive(n).len());
    }
    let names: Vec<String> = successive(2).iter().map(|t| t.name.clone()).collect();
    assert_eq!(names, ["SA", "SB", "SC"]);
    assert_eq!(successive(3)[4].name, "SAF");
}

#[test]
fn leg_family_is_complete_and_contains_thesis_d() {
    let fam = leg_family();
    let (kept, removed) = dedup_isomorphic(fam.clone());
    assert_eq!(removed, 0);
    assert_eq!(counts(&kept), (15, 54));
    let thesis: Vec<_> = fam.iter().filter(|t| t.in_thesis_count).cloned().collect();
    assert_eq!(counts(&thesis), (5, 14));
    let d = fam.iter().find(|t| t.thesis_name.as_deref() == Some("D")).unwrap();
    assert_eq!(d.name, "KCG");
    assert!(d.designs().contains(&"D112".to_string()));
}

#[test]
fn enumerated_d112_is_the_embedded_thesis_design() {
    let (t, lk) = parse_design("D112").unwrap();
    assert_eq!(t.family, Family::Leg);
    let embedded = Design::thesis();
    lk.same_structure(&embedded.linkage).unwrap();
    // Same parameter names in the same order as the thesis (l1…l12, α1…α5, β).
    let names: Vec<&str> = lk.params.iter().map(|p| p.name.as_str()).collect();
    let thesis: Vec<&str> = embedded.linkage.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, thesis);
    assert_eq!(lk.configuration_code(), "112");
    // The other names parse too, and other configurations differ.
    parse_design("KCG112")
        .unwrap()
        .1
        .same_structure(&embedded.linkage)
        .unwrap();
    assert!(
        parse_design("D122")
            .unwrap()
            .1
            .same_structure(&embedded.linkage)
            .is_err()
    );
}

#[test]
fn every_design_passes_the_structural_checks() {
    let mut all = leg_family();
    for n in 1..=3 {
        all.extend(successive(n));
    }
    for t in &all {
        for code in t.configurations() {
            let lk = t.design(&code).unwrap();
            check_structure(&lk).unwrap_or_else(|e| panic!("{}{code}: {e}", t.name));
            assert_eq!(lk.grubler_dof(), 1);
            assert_eq!(lk.configuration_code(), code);
        }
    }
}

#[test]
fn every_leg_and_two_output_design_has_dimensions_that_assemble() {
    let mut all = leg_family();
    all.extend(successive(2));
    for t in &all {
        for code in t.configurations() {
            let lk = t.design(&code).unwrap();
            let v = find_assembling_values(&lk, 7, 4000, 360, 1.0)
                .unwrap_or_else(|| panic!("{}{code}: no assembling dimensions found", t.name));
            let p = lk.prepare(&v).unwrap();
            assert!(exolink::linkage::sweep::sweep(&p, 720).assembles(), "{}{code}", t.name);
        }
    }
}

#[test]
fn canonical_form_is_invariant_under_relabelling_and_tells_graphs_apart() {
    use exolink::structure::{Role, canonical_graph_form};
    for t in successive(3).iter().chain(leg_family().iter()) {
        let roles = t.links();
        let edges = t.edges();
        let n = roles.len();
        // A fixed, non-trivial relabelling: reverse the order of the vertices.
        let map = |i: usize| n - 1 - i;
        let mut roles2 = vec![Role::Auxiliary; n];
        for (i, r) in roles.iter().enumerate() {
            roles2[map(i)] = *r;
        }
        let edges2: Vec<(usize, usize)> = edges.iter().map(|&(a, b)| (map(b), map(a))).collect();
        assert_eq!(
            canonical_graph_form(&roles, &edges),
            canonical_graph_form(&roles2, &edges2),
            "{}",
            t.name
        );
    }
    // The same mechanism described the other way round (auxiliary dyad written from
    // the ground, knee on its second link) is recognised as a duplicate of D.
    let d = leg_family().into_iter().find(|t| t.name == "KCG").unwrap();
    let mut mirrored = d.clone();
    mirrored.name = "KCGm".into();
    mirrored.dyads[0].first_on = 0;
    mirrored.dyads[0].second_on = 1;
    mirrored.dyads[1].first_on = 5;
    assert_eq!(d.canonical_form(), mirrored.canonical_form());
    let (kept, removed) = dedup_isomorphic(vec![d.clone(), mirrored]);
    assert_eq!((kept.len(), removed), (1, 1));
    // …while a genuinely different type is not.
    let e = leg_family().into_iter().find(|t| t.name == "KGC").unwrap();
    assert_ne!(d.canonical_form(), e.canonical_form());
}

#[test]
fn design_codes_parse_and_print_both_ways() {
    for code in ["D112", "KCG112", "B12", "KC12", "SA12", "SAF121", "KTU122"] {
        let (t, lk) = parse_design(code).unwrap();
        let printed = format!("{}{}", t.display_name(), lk.configuration_code());
        let (t2, lk2) = parse_design(&printed).unwrap();
        assert_eq!(t, t2);
        lk.same_structure(&lk2).unwrap();
        assert!(code.ends_with(&lk.configuration_code()));
    }
    for bad in ["D11", "D1121", "D113", "Q12", "", "112", "SZ12"] {
        assert!(parse_design(bad).is_err(), "{bad}");
    }
    let e = parse_design("D11").unwrap_err().to_string();
    assert!(e.contains("3 loops"), "{e}");
}

#[test]
fn all_120_three_output_designs_assemble_with_found_dimensions() {
    let mut designs = 0;
    for t in successive(3) {
        for code in t.configurations() {
            let lk = t.design(&code).unwrap();
            assert!(
                find_assembling_values(&lk, 3, 20_000, 360, 1.0).is_some(),
                "{}{code}",
                t.name
            );
            designs += 1;
        }
    }
    assert_eq!(designs, 120);
}

#[test]
fn constraint_sets_follow_the_topology() {
    let (_, lk) = parse_design("D112").unwrap();
    let c = exolink::structure::constraint_set(&lk);
    assert_eq!(c.crank_rocker_loops, ["A–B–C–H", "A–D–E–G"]);
    assert_eq!(c.dyads, ["B–C–H", "D–E–G", "I–J–K"]);
    assert_eq!(c.fixed, ["l12"]);
    assert_eq!(c.free.len(), 17);
    assert_eq!(c.limited_outputs, ["hip", "knee"]);
}

/// Leg roles are decided from the structure once: on every leg type they agree with
/// how type synthesis names its parts (the thigh link carries the hip pivot, the
/// thigh-length parameter is the fixed one type synthesis calls the thigh), and a
/// linkage that is not a leg has none.
#[test]
fn every_leg_type_has_its_thigh_shank_hip_and_knee_decided_once() {
    for t in leg_family() {
        for code in t.configurations() {
            let lk = t.design(&code).unwrap();
            let leg = lk.leg.unwrap_or_else(|| panic!("{}{code} has no leg roles", t.name));
            let name = |j: usize| lk.joints[j].as_str();
            assert!(
                lk.ground_joints.contains(&leg.hip),
                "{}{code}: hip {} on the frame",
                t.name,
                name(leg.hip)
            );
            assert!(lk.links[leg.thigh].joints.contains(&leg.hip));
            let by_meaning = lk.params.iter().position(|p| p.fixed && p.meaning.starts_with("thigh"));
            if t.dyads.is_empty() {
                assert_eq!(leg.knee, None, "{}: a four-bar alone has no knee", t.name);
                continue;
            }
            let (knee, shank) = (leg.knee.unwrap(), leg.shank.unwrap());
            assert!(lk.links[leg.thigh].joints.contains(&knee) && lk.links[shank].joints.contains(&knee));
            assert_ne!(leg.thigh, shank);
            assert_eq!(leg.thigh_length, by_meaning, "{}{code}: the thigh length", t.name);
            assert!(leg.thigh_length.is_some(), "{}{code}", t.name);
        }
    }
    for t in successive(2) {
        let lk = t.design(&t.configurations()[0]).unwrap();
        assert_eq!(lk.leg, None, "{}: not a leg", t.name);
    }
}

mod atlas {
    use exolink::structure::atlas::{assignments, chains, ground_choices};
    use std::collections::BTreeMap;

    /// Counts from the literature and the atlas issue's independent reproduction: 2 and
    /// 16 non-degenerate chains of six and eight links (Watt and Stephenson; Tsai,
    /// "Mechanism design: enumeration of kinematic structures", 2001, table 4.5), 5 and
    /// 71 ground choices, 14 and 346 hip-and-knee leg assignments.
    #[test]
    fn six_and_eight_link_chains_grounds_and_legs_number_as_counted_independently() {
        assert_eq!(chains(6, false).unwrap().len(), 2);
        assert_eq!(chains(8, false).unwrap().len(), 16);
        // Kept with rigid sub-chains (but none overconstrained): the non-degenerate ones
        // are exactly those where no proper sub-chain is rigid, checked here by brute
        // force over every vertex subset.
        let all = chains(8, true).unwrap();
        let rigid = |g: &exolink::structure::atlas::graph::Graph| {
            (1u16..(1 << 8) - 1)
                .any(|s| s.count_ones() >= 2 && 2 * g.edges_within(s) + 3 >= 3 * s.count_ones() as usize)
        };
        let free: Vec<_> = all.iter().filter(|g| !rigid(g)).map(|g| g.canonical()).collect();
        let plain: Vec<_> = chains(8, false).unwrap().iter().map(|g| g.canonical()).collect();
        assert_eq!(free, plain);
        assert!(all.len() > plain.len());
        assert_eq!(ground_choices(6).unwrap().len(), 5);
        assert_eq!(ground_choices(8).unwrap().len(), 71);
        assert_eq!(assignments(6).unwrap().len(), 14);
        assert_eq!(assignments(8).unwrap().len(), 346);
        for n in [6, 8] {
            for g in chains(n, false).unwrap() {
                assert_eq!(g.edges(), (3 * n - 4) / 2, "Grübler: one degree of freedom");
                assert!(g.connected() && (0..n).all(|v| g.degree(v) >= 2));
            }
        }
        assert!(chains(7, false).is_err() && chains(14, false).is_err());
    }

    /// How many legs need which Assur groups: six links 11 with dyads only, 2 with a
    /// triad, 1 with a four-loop group; eight links 182 / 73 / 33 and 58 needing a
    /// six-link group. Every decomposition covers every link once, and each group has
    /// zero degrees of freedom relative to what is placed before it.
    #[test]
    fn legs_decompose_into_assur_groups_in_the_counted_proportions() {
        for (n, want) in [
            (6, vec![(0, 11), (1, 2), (2, 1)]),
            (8, vec![(0, 182), (1, 73), (2, 33), (3, 58)]),
        ] {
            let mut got: BTreeMap<usize, usize> = BTreeMap::new();
            let chains = chains(n, false).unwrap();
            for a in assignments(n).unwrap() {
                let key = match a.largest().map(|c| c.name()).as_deref() {
                    Some("dyad") => 0,
                    Some("triad") => 1,
                    Some("four-loop") => 2,
                    _ => 3,
                };
                *got.entry(key).or_default() += 1;
                let g = &chains[a.chain];
                let mut known: u16 = 1 << a.ground | 1 << a.crank;
                for grp in &a.groups {
                    assert_eq!(grp.links & known, 0, "a link in two groups");
                    let k = grp.links.count_ones() as usize;
                    let joints = g
                        .edge_list()
                        .iter()
                        .filter(|&&(p, q)| {
                            let (ip, iq) = (grp.links >> p & 1 == 1, grp.links >> q & 1 == 1);
                            (ip && (iq || known >> q & 1 == 1)) || (iq && known >> p & 1 == 1)
                        })
                        .count();
                    assert_eq!(3 * k, 2 * joints, "a group with zero degrees of freedom");
                    known |= grp.links;
                }
                assert_eq!(known.count_ones() as usize, n, "every link placed");
            }
            assert_eq!(got, want.into_iter().collect::<BTreeMap<_, _>>(), "{n} links");
        }
    }

    /// The fifteen leg types type synthesis builds (on the thesis's driving four-bar)
    /// are fifteen different atlas legs: 3 of the 14 six-link ones and 12 of the 346
    /// eight-link ones, as the atlas issue counts them.
    #[test]
    fn the_existing_leg_types_are_distinct_atlas_legs() {
        use exolink::structure::atlas::graph::Graph;
        let mut found = std::collections::BTreeMap::<usize, std::collections::BTreeSet<_>>::new();
        let mut forms = std::collections::BTreeMap::new();
        for t in super::leg_family() {
            let code = t.configurations()[0].clone();
            let lk = t.design(&code).unwrap();
            let leg = lk.leg.unwrap();
            // Bodies: 0 the ground, 1 + i the moving links; an edge per pair of bodies
            // sharing a joint.
            let bodies: Vec<Vec<usize>> = std::iter::once(lk.ground_joints.clone())
                .chain(lk.links.iter().map(|l| l.joints.clone()))
                .collect();
            let mut g = Graph::empty(bodies.len());
            for a in 0..bodies.len() {
                for b in a + 1..bodies.len() {
                    if bodies[a].iter().any(|j| bodies[b].contains(j)) {
                        g.add_edge(a, b);
                    }
                }
            }
            let mut colours = vec![0u8; bodies.len()];
            colours[0] = 1;
            colours[1 + lk.crank().0] = 2;
            colours[1 + leg.thigh] = 3;
            colours[1 + leg.shank.unwrap()] = 4;
            let n = bodies.len();
            let atlas = forms.entry(n).or_insert_with(|| {
                let chains = chains(n, false).unwrap();
                assignments(n)
                    .unwrap()
                    .into_iter()
                    .map(|a| {
                        let mut c = vec![0u8; n];
                        for (v, k) in [(a.ground, 1), (a.crank, 2), (a.thigh, 3), (a.shank, 4)] {
                            c[v] = k;
                        }
                        chains[a.chain].canonical_coloured(&c)
                    })
                    .collect::<Vec<_>>()
            });
            let form = g.canonical_coloured(&colours);
            let at = atlas.iter().position(|f| *f == form);
            assert!(at.is_some(), "{} is not an atlas leg", t.name);
            // The library finds the same leg, and names the type on its sheet.
            let id = exolink::structure::atlas::describe::locate(&lk).unwrap();
            assert_eq!((id.links, Some(id.index)), (n, at), "{}", t.name);
            assert!(
                exolink::structure::atlas::describe::type_names(id)
                    .iter()
                    .any(|x| x.starts_with(&t.name))
            );
            assert!(
                found.entry(n).or_default().insert(at),
                "{} is the same leg as another type",
                t.name
            );
        }
        let counts: Vec<(usize, usize)> = found.iter().map(|(n, s)| (*n, s.len())).collect();
        assert_eq!(counts, vec![(6, 3), (8, 12)]);
    }
}

mod atlas_ten {
    /// Ten links, against the atlas issue's independent count: 230 chains, 1,834
    /// ground choices, 12,595 legs; 4,233 solved by dyads alone, 2,578 needing a triad
    /// (146 two), 1,000 a four-loop group (22 two, 119 with a triad as well), 2,725 a
    /// six-link group and 1,772 an eight-link group.
    #[test]
    fn ten_link_chains_grounds_legs_and_their_assur_groups_number_as_counted_independently() {
        let c = exolink::structure::atlas::census(10).unwrap();
        assert_eq!((c.chains, c.grounds, c.legs), (230, 1834, 12_595));
        let want = [
            ("dyads only", 4233),
            ("1 triad", 2578),
            ("2 triads", 146),
            ("1 four-loop", 1000),
            ("2 four-loops", 22),
            ("1 triad + 1 four-loop", 119),
            ("1 6-link group", 2725),
            ("1 8-link group", 1772),
        ];
        let want: std::collections::BTreeMap<String, usize> = want.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        assert_eq!(c.by_groups, want);
    }
}

mod atlas_legs {
    use exolink::structure::atlas::{assignments, chains, compile::compile};
    use exolink::structure::{check_structure, find_assembling_values};

    /// Every six- and eight-link leg becomes a linkage: one degree of freedom, every
    /// joint placed after what it needs, the thigh and shank the links the assignment
    /// names, one configuration digit per group. Every dyad leg, every six-link leg and
    /// every leg with a six-link group (the general solver's) gets dimensions that
    /// assemble over the whole cycle (a random pose fitted, then swept), and its links
    /// stay rigid as it moves.
    #[test]
    fn every_leg_of_six_and_eight_links_compiles_and_assembles() {
        let mut compiled = [0usize; 2];
        for (slot, n) in [(0, 6), (1, 8)] {
            let chains = chains(n, false).unwrap();
            for (i, a) in assignments(n).unwrap().iter().enumerate() {
                let g = &chains[a.chain];
                let lk = compiled_leg(g, a, n, i);
                compiled[slot] += 1;
                // Dimensions for every dyad leg, the six-link legs and the legs with a
                // six-link group (a random search for the eight-link legs with triads
                // and four-loop groups takes minutes: not a unit test's job).
                let cut = a.groups.iter().any(|x| !x.class.is_dyad() && x.class.links() < 6);
                if !cut || n == 6 {
                    let v = find_assembling_values(&lk, 3, 20_000, 360, 1.0)
                        .unwrap_or_else(|| panic!("{n}-link leg {i}: no assembling dimensions"));
                    let p = lk.prepare(&v).unwrap();
                    assert!(exolink::linkage::sweep::sweep(&p, 720).assembles());
                    let pos = p.pose_at_phase(0.37).unwrap();
                    for l in &lk.links {
                        for (ai, &ja) in l.joints.iter().enumerate() {
                            for &jb in &l.joints[ai + 1..] {
                                let p0 = p.pose_at_phase(0.0).unwrap();
                                let (d0, d1) = ((p0[ja] - p0[jb]).norm(), (pos[ja] - pos[jb]).norm());
                                assert!((d0 - d1).abs() < 1e-7 * (1.0 + d0), "link {} is rigid", l.name);
                            }
                        }
                    }
                }
            }
        }
        // Dyads, triads and four-loop groups: 11 + 2 + 1 six-link legs; 182 + 73 + 33
        // eight-link ones and 58 with a six-link group.
        assert_eq!(compiled, [14, 346]);
    }

    /// One pass of random poses gives dimensions to several assembly modes of each
    /// six-link leg with a triad or four-loop group, each assembling over the whole
    /// cycle in its own mode (swept at 1,440 positions, every joint rigid between two
    /// of them); a cancelled pass gives none.
    #[test]
    fn one_pass_of_poses_gives_each_mode_of_a_cut_group_its_own_dimensions() {
        use std::sync::atomic::AtomicBool;
        let chains = chains(6, false).unwrap();
        let mut legs = 0;
        for (i, a) in assignments(6).unwrap().iter().enumerate() {
            if a.groups.iter().all(|x| x.class.is_dyad()) {
                continue;
            }
            legs += 1;
            let lk = compiled_leg(&chains[a.chain], a, 6, i);
            let modes = lk.configurations();
            let each: Vec<exolink::Linkage> = modes.iter().map(|m| lk.with_configuration(m).unwrap()).collect();
            let found =
                exolink::structure::find_assembling_values_each(&each, 5, (2000, 360, 1.0), &AtomicBool::new(false));
            assert_eq!(found.len(), modes.len());
            let given: Vec<&String> = modes
                .iter()
                .zip(&found)
                .filter(|(_, v)| v.is_some())
                .map(|(m, _)| m)
                .collect();
            assert!(
                given.len() >= 2,
                "six-link leg {i}: only {given:?} of {modes:?} got dimensions"
            );
            for ((m, v), one) in modes.iter().zip(&found).zip(&each) {
                let Some(v) = v else { continue };
                let p = one.prepare(v).unwrap();
                assert_eq!(&one.configuration_code(), m);
                assert!(
                    exolink::linkage::sweep::closes_at_every(&p, 1440),
                    "six-link leg {i} mode {m}"
                );
                let (p0, p1) = (p.pose_at_phase(0.0).unwrap(), p.pose_at_phase(0.61).unwrap());
                for l in &one.links {
                    for (ai, &ja) in l.joints.iter().enumerate() {
                        for &jb in &l.joints[ai + 1..] {
                            let (d0, d1) = ((p0[ja] - p0[jb]).norm(), (p1[ja] - p1[jb]).norm());
                            assert!(
                                (d0 - d1).abs() < 1e-7 * (1.0 + d0),
                                "leg {i} mode {m}: link {} is rigid",
                                l.name
                            );
                        }
                    }
                }
            }
            let none =
                exolink::structure::find_assembling_values_each(&each, 5, (2000, 360, 1.0), &AtomicBool::new(true));
            assert!(none.iter().all(Option::is_none));
        }
        assert_eq!(legs, 3, "two triad legs and one four-loop leg of six links");
    }

    /// Leg `i` of `n` links compiled and checked: solvable, one degree of freedom with
    /// every joint placed after what it needs, `n` links, one configuration digit per
    /// group, the thigh and shank the links the assignment names, the thigh's length the
    /// user's.
    fn compiled_leg(
        g: &exolink::structure::atlas::graph::Graph,
        a: &exolink::structure::atlas::Assignment,
        n: usize,
        i: usize,
    ) -> exolink::Linkage {
        assert!(a.solvable(), "{n}-link leg {i} needs {}", a.needs());
        let lk = compile(g, a).unwrap_or_else(|e| panic!("{n}-link leg {i}: {e}"));
        check_structure(&lk).unwrap_or_else(|e| panic!("{n}-link leg {i}: {e}"));
        assert_eq!(lk.links.len() + 1, n);
        assert_eq!(lk.configuration_code().len(), a.groups.len(), "{n}-link leg {i}");
        let leg = lk.leg.expect("a leg");
        let carries = |l: usize, v: usize| {
            lk.links[l].joints.len() == exolink::structure::atlas::graph::bits(g.neighbours(v)).count()
        };
        assert!(
            carries(leg.thigh, a.thigh) && carries(leg.shank.unwrap(), a.shank),
            "{n}-link leg {i}"
        );
        assert!(
            leg.thigh_length.is_some(),
            "{n}-link leg {i}: the thigh length is fixed"
        );
        lk
    }

    /// Every one of the 12,595 ten-link legs compiles into a linkage with one
    /// configuration digit per Assur group, its thigh and shank the links the
    /// assignment names, and every joint placed after what it needs; the groups of six
    /// and eight links by the general solver.
    ///
    /// With `EXOLINK_TEN_LINK_SAMPLE=K`, K legs of each class of the census (evenly
    /// spaced through it) also get dimensions that assemble over the whole cycle (a
    /// random pose fitted, then swept), each timed: the stratified sample the ten-link
    /// screen is projected from. Minutes for the legs with an eight-link group.
    #[test]
    fn every_ten_link_leg_compiles() {
        let chains = chains(10, false).unwrap();
        let legs = assignments(10).unwrap();
        assert_eq!(legs.len(), 12_595);
        let mut by_class: std::collections::BTreeMap<String, Vec<usize>> = Default::default();
        for (i, a) in legs.iter().enumerate() {
            compiled_leg(&chains[a.chain], a, 10, i);
            by_class.entry(a.needs()).or_default().push(i);
        }
        assert_eq!(by_class.len(), 8);
        let per: usize = std::env::var("EXOLINK_TEN_LINK_SAMPLE")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0);
        if per == 0 {
            return;
        }
        let (mut failed, never) = (Vec::new(), std::sync::atomic::AtomicBool::new(false));
        for (class, ids) in &by_class {
            for s in 0..per.min(ids.len()) {
                let i = ids[s * ids.len() / per.min(ids.len())];
                let clock = std::time::Instant::now();
                // As `exolink atlas design --seed S` does it, for S = 1, 2, 3 in turn.
                let id = exolink::structure::atlas::describe::LegId { links: 10, index: i };
                let found = exolink::structure::atlas::describe::design(id, 1..=3, 20_000, &never);
                let ok = found.is_ok_and(|d| {
                    exolink::linkage::sweep::sweep(&d.linkage.prepare(&d.values).unwrap(), 720).assembles()
                });
                eprintln!(
                    "10-{i:<6} {class:<24} {:>8.1} s  {}",
                    clock.elapsed().as_secs_f64(),
                    if ok { "assembles" } else { "no dimensions" }
                );
                if !ok {
                    failed.push(i);
                }
            }
        }
        assert!(
            failed.is_empty(),
            "ten-link legs without dimensions that assemble: {failed:?}"
        );
    }
}

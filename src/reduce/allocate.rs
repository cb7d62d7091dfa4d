//! How the tolerance is shared along chains of re-keyed nodes. A vertex below several
//! animated nodes carries all their errors, so along every chain from a root down, the nodes'
//! errors (each in scene units: its own bound times the stretch of the nodes above it) must
//! add up to the tolerance `T` at most.
//!
//! Each re-keyed node gets a menu: its own keys kept (no error, no bytes saved), or its
//! re-keying within each share of a ladder (`T`, `T/2`, `T/4`, ... down to a quarter of `T`
//! over the longest chain through it, and `T` over that chain's length), each with the bound
//! it reaches and the bytes it saves. The choice from every menu that saves most bytes in all
//! with every chain within `T` is found exactly on a grid of `T / GRID` (each bound rounded
//! up to it) by dynamic programming over the forest of re-keyed nodes: the best a subtree can
//! save within what its chain leaves, for every amount left. A node whose keys save little
//! thereby leaves its share to the nodes of its chains that save more with it; kept nodes add
//! nothing, so their chains go to the others whole. With 16-bit rotations, a node on a chain
//! of several moving nodes also has each share with float rotations on its menu (their
//! rounding adds to every chain through the node).

use rayon::prelude::*;

use super::channels::NodeChannels;
use super::kept::{Kept, KeptReason, Path};
use super::node::{rekey_node, rounded_rotation, NodeJob, Rekeyed};
use super::write::Data;
use super::ReduceOptions;
use crate::bake::Rotations;
use crate::measure::geometry::chain_others;
use crate::scene::SceneGraph;

/// Steps of the tolerance in the allocation.
const GRID: usize = 512;

/// One way to re-key a node: its new keys (`None`: its own kept) and what was said of it.
pub(super) struct Choice {
    pub(super) rekeyed: Option<Rekeyed>,
    pub(super) kept: Vec<Kept>,
    /// Its bound in scene units, as planned (or as certified once written).
    pub(super) error: f64,
    /// The share of the tolerance it was placed within (0 for the own keys).
    pub(super) share: f64,
    /// How its keys were placed.
    pub(super) placed: Placed,
}

/// How a choice's keys were placed: where at the input's key times, its share can be placed
/// again off the curve ([`super::off_curve`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Placed {
    /// Its own keys kept, or its own keys' rotation rounded to 16 bits.
    Own,
    /// LINEAR keys at the input's key times, straddled (CUBICSPLINE keys and keys of a
    /// CUBICSPLINE input over continuous time, as ever); `floats`: with float rotations where
    /// 16-bit ones were asked.
    AtKeys { floats: bool },
    /// LINEAR keys off the curve as well, the fewer taken; `floats` as for `AtKeys`.
    OffCurve { floats: bool },
}

impl Choice {
    pub(super) fn saved(&self) -> usize {
        self.rekeyed.as_ref().map_or(0, |r| r.saved)
    }

    pub(super) fn forced(&self) -> bool {
        self.rekeyed.as_ref().is_some_and(|r| r.forced)
    }
}

/// A re-keyed node's choices; the first keeps its own keys where that is allowed (not where
/// Blender plays them too far off).
pub(super) struct Menu {
    pub(super) node: usize,
    pub(super) choices: Vec<Choice>,
    /// Keys of this node written and certified beyond the tolerance, with their bound.
    pub(super) beyond: Vec<(Vec<Data>, f64)>,
    /// The shares (and whether with float rotations) placed again off the curve
    /// ([`super::off_curve`]), whether or not that joined the menu.
    pub(super) placed_again: Vec<(f64, bool)>,
}

impl Menu {
    /// Choice `c`, written, certified `bound`: its error becomes that where it is larger.
    /// Keys certified beyond `tolerance` on their own are taken to be in no file within it (a
    /// chain's total added up is at least each of its nodes' bounds; the bound of the world
    /// positions along chains can be less, so this only ever keeps such keys out of the plans
    /// made again, which settle files beyond the tolerance), and a node's certificate is of its keys
    /// (and, through the corners it is measured at, of what moves below it): every choice that
    /// wrote the same keys (made at another share) takes the bound too, now and once made
    /// again ([`Menu::carry`]), so that the allocation made again does not pick them for a
    /// planned bound the file has not borne out. Below the tolerance the
    /// other choices keep their planned bounds: the chains' total over time can be within
    /// where the nodes' largest bounds add up beyond it.
    pub(super) fn certified(&mut self, c: usize, bound: f64, tolerance: f64) {
        let choice = &mut self.choices[c];
        choice.error = choice.error.max(bound);
        if bound <= tolerance {
            return;
        }
        let Some(keys) = choice.rekeyed.as_ref().map(|r| r.samplers.clone()) else {
            return;
        };
        match self.beyond.iter_mut().find(|s| s.0 == keys) {
            Some(seen) => seen.1 = seen.1.max(bound),
            None => self.beyond.push((keys, bound)),
        }
        self.carry();
    }

    /// Every choice that wrote keys certified beyond the tolerance takes their bound.
    pub(super) fn carry(&mut self) {
        for (keys, bound) in &self.beyond {
            for choice in &mut self.choices {
                if choice.rekeyed.as_ref().is_some_and(|r| r.samplers == *keys) {
                    choice.error = choice.error.max(*bound);
                }
            }
        }
    }
}

/// The last resort where settling has run out of rounds with chains beyond `tolerance`: every
/// node of `menus` on a chain whose nodes' largest bounds in `bounds` add up beyond it keeps its
/// own keys where it may (the first choice, where it is its own keys), said so
/// ([`KeptReason::Settled`]). Under the glTF rules its own keys certify 0 (channels that play
/// alike bound 0). The others are certified again on the file written (their bounds can move a
/// little with what moves below them); where chains are still beyond, this is done again, and
/// every node's own keys at last certify 0. Returns whether any choice changed.
pub(super) fn keep_beyond(
    graph: &SceneGraph,
    menus: &mut [Menu],
    chosen: &mut [usize],
    bounds: &[(usize, f64)],
    tolerance: f64,
) -> bool {
    let own = |n: usize| bounds.iter().find(|x| x.0 == n).map_or(0.0, |x| x.1);
    let beyond: Vec<bool> = menus
        .iter()
        .map(|m| own(m.node) + chain_others(graph, bounds, m.node) > tolerance)
        .collect();
    let mut changed = false;
    for (i, m) in menus.iter_mut().enumerate() {
        if beyond[i] && chosen[i] != 0 && m.choices[0].rekeyed.is_none() {
            chosen[i] = 0;
            for k in &mut m.choices[0].kept {
                if k.reason == KeptReason::Allocated {
                    k.reason = KeptReason::Settled;
                }
            }
            changed = true;
        }
    }
    changed
}

/// The most moving nodes along a chain through each of `rekey` (above and below it).
fn depths(graph: &SceneGraph, rekey: &[usize]) -> Vec<usize> {
    let on_chain = |a: usize, b: usize| graph.is_ancestor_or_self(a, b);
    rekey
        .iter()
        .map(|&n| {
            let above = rekey.iter().filter(|&&o| on_chain(o, n)).count();
            // The longest chain below n: the most re-keyed nodes between n and one below it.
            let below = rekey
                .iter()
                .filter(|&&m| m != n && on_chain(n, m))
                .map(|&m| {
                    rekey
                        .iter()
                        .filter(|&&o| o != n && on_chain(n, o) && on_chain(o, m))
                        .count()
                })
                .max()
                .unwrap_or(0);
            above + below
        })
        .collect()
}

/// The shares of `tolerance` a node on chains of `depth` moving nodes is re-keyed within,
/// largest first.
fn ladder(tolerance: f64, depth: usize) -> Vec<f64> {
    let mut shares = vec![tolerance];
    if depth > 1 {
        let mut s = tolerance;
        while s > tolerance / (4.0 * depth as f64) {
            s *= 0.5;
            shares.push(s);
        }
        shares.push(tolerance / depth as f64);
    }
    shares.sort_by(|a, b| b.total_cmp(a));
    shares.dedup();
    shares
}

/// The channels a node keeps where it keeps its own keys.
fn own_paths(ch: &NodeChannels) -> Vec<Path> {
    [Path::Translation, Path::Rotation, Path::Scale]
        .into_iter()
        .filter(|&p| ch.channel(p).is_some())
        .collect()
}

/// Each node's menu: re-keyed within every share of its ladder, largest first, until a share
/// gains nothing; on all cores.
pub(super) fn menus(
    job: NodeJob,
    rekey: &[usize],
    per: &[Option<NodeChannels>],
    tolerance: f64,
) -> Vec<Menu> {
    let depth = depths(job.graph, rekey);
    // With 16-bit rotations, a node on a chain of several moving nodes is offered float
    // rotations too: their rounding, which adds to every chain through it, can cost the
    // nodes below more bytes than the floats' 8 more per key.
    let floats = ReduceOptions {
        rotations: Rotations::Float,
        ..job.opts.clone()
    };
    let float_job = NodeJob {
        opts: &floats,
        ..job
    };
    let short = job.opts.rotations == Rotations::Short;
    let jobs: Vec<(usize, usize, f64, bool)> = rekey
        .iter()
        .enumerate()
        .flat_map(|(i, &n)| {
            let shares = ladder(tolerance, depth[i]);
            let float = short && depth[i] > 1;
            let with_floats = shares.clone().into_iter().filter(move |_| float);
            shares
                .into_iter()
                .map(move |s| (i, n, s, false))
                .chain(with_floats.map(move |s| (i, n, s, true)))
        })
        .collect();
    // A node on no chain of several moving nodes has one share, which is the one taken: its
    // keys are placed off the curve as well at once ([`super::off_curve`]).
    let mut tried: Vec<(usize, Choice)> = jobs
        .par_iter()
        .map(|&(i, node, share, float)| {
            let j = if float { float_job } else { job };
            let j = NodeJob {
                off_curve: j.off_curve || depth[i] <= 1,
                ..j
            };
            (i, choice_at(j, node, per, share, float))
        })
        .collect();
    let mut menus: Vec<Menu> = rekey
        .iter()
        .map(|&node| Menu {
            node,
            choices: Vec::new(),
            beyond: Vec::new(),
            placed_again: Vec::new(),
        })
        .collect();
    tried.reverse();
    while let Some((i, c)) = tried.pop() {
        let m = &mut menus[i];
        if m.choices.is_empty() && !c.forced() {
            m.choices.push(keep_choice(job, m.node, per, &c));
        }
        // A share that gains nothing: smaller ones gain nothing either.
        if c.saved() > 0 || c.forced() {
            m.choices.push(c);
        }
    }
    // With 16-bit rotations, a node on a chain of several moving nodes is offered its own keys
    // with the rotation rounded too: its per-node bound, at the farthest points it moves,
    // rarely fits a share of the chain, but the certificate along chains may allow it
    // ([`super::polish`] tries it).
    let rounded: Vec<(usize, Choice)> = rekey
        .par_iter()
        .enumerate()
        .filter(|&(i, _)| short && depth[i] > 1)
        .filter_map(|(i, &node)| {
            let ch = per[node].as_ref().expect("re-keyed nodes have channels");
            let mut kept = Vec::new();
            let r = rounded_rotation(job, (node, ch), tolerance, &mut kept)?;
            let error = r.report.certified_error;
            Some((
                i,
                Choice {
                    rekeyed: Some(r),
                    kept,
                    error,
                    share: tolerance,
                    placed: Placed::Own,
                },
            ))
        })
        .collect();
    for (i, c) in rounded {
        if !menus[i].choices.is_empty() && c.saved() > 0 {
            menus[i].choices.push(c);
        }
    }
    menus
}

/// Node `node` re-keyed within `share` of the tolerance (in scene units); `floats`: `job`
/// stores float rotations where the animation's options ask for 16-bit ones.
pub(super) fn choice_at(
    job: NodeJob,
    node: usize,
    per: &[Option<NodeChannels>],
    share: f64,
    floats: bool,
) -> Choice {
    let ch = per[node].as_ref().expect("re-keyed nodes have channels");
    let mut kept = Vec::new();
    let rekeyed = rekey_node(job, (node, ch), share, &mut kept);
    let error = rekeyed.as_ref().map_or(0.0, |r| r.report.certified_error);
    Choice {
        rekeyed,
        kept,
        error,
        share,
        placed: if job.off_curve {
            Placed::OffCurve { floats }
        } else {
            Placed::AtKeys { floats }
        },
    }
}

/// Keeping a node's own keys: what its largest share said of the channels it keeps, or, where
/// that share re-keyed it, that the tolerance went to the other nodes of its chains.
fn keep_choice(job: NodeJob, node: usize, per: &[Option<NodeChannels>], first: &Choice) -> Choice {
    let kept = if first.rekeyed.is_none() {
        first.kept.clone()
    } else {
        let ch = per[node].as_ref().expect("re-keyed nodes have channels");
        vec![Kept::new(
            &job.graph.label(node),
            &own_paths(ch),
            KeptReason::Allocated,
        )]
    };
    Choice {
        rekeyed: None,
        kept,
        error: 0.0,
        share: 0.0,
        placed: Placed::Own,
    }
}

/// A bound in steps of the grid, rounded up.
fn steps(error: f64, tolerance: f64) -> usize {
    if error <= 0.0 {
        return 0;
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let s = (error / tolerance * GRID as f64).ceil().min(1e9) as usize;
    s
}

/// The choice per menu that saves most bytes in all with every chain's bounds within
/// `tolerance` (a forced choice wherever the keep choice is not allowed).
pub(super) fn allocate(graph: &SceneGraph, menus: &[Menu], tolerance: f64) -> Vec<usize> {
    let n = menus.len();
    let parent: Vec<Option<usize>> = (0..n)
        .map(|i| {
            // The nearest re-keyed node above.
            let mut p = graph.nodes[menus[i].node].parent;
            while let Some(q) = p {
                if let Some(j) = menus.iter().position(|m| m.node == q) {
                    return Some(j);
                }
                p = graph.nodes[q].parent;
            }
            None
        })
        .collect();
    let children: Vec<Vec<usize>> = (0..n)
        .map(|i| (0..n).filter(|&j| parent[j] == Some(i)).collect())
        .collect();
    // Below first: every node after the nodes below it.
    let mut order: Vec<usize> = Vec::with_capacity(n);
    let mut stack: Vec<usize> = (0..n).filter(|&i| parent[i].is_none()).collect();
    while let Some(i) = stack.pop() {
        order.push(i);
        stack.extend(&children[i]);
    }
    order.reverse();
    // best[i][g]: the most the subtree of i saves within g steps, and i's choice for it.
    let mut best: Vec<Vec<(i128, usize)>> = vec![Vec::new(); n];
    for &i in &order {
        let row: Vec<(i128, usize)> = (0..=GRID)
            .map(|g| subtree_best(&menus[i], &children[i], &best, (g, tolerance)))
            .collect();
        best[i] = row;
    }
    let mut chosen = vec![0; n];
    let mut todo: Vec<(usize, usize)> = (0..n)
        .filter(|&i| parent[i].is_none())
        .map(|i| (i, GRID))
        .collect();
    while let Some((i, g)) = todo.pop() {
        let c = best[i][g].1;
        chosen[i] = c;
        let left = g.saturating_sub(steps(menus[i].choices[c].error, tolerance));
        todo.extend(children[i].iter().map(|&j| (j, left)));
    }
    chosen
}

/// The most a node's subtree saves within `g` steps, and the node's choice for it: of the
/// choices within `g`, the one whose bytes and its children's best within what it leaves add
/// up most (on a tie the smaller bound). A subtree none of whose choices fits saves
/// `i128::MIN / 4`: such a `g` is never chosen where any fits.
fn subtree_best(
    menu: &Menu,
    children: &[usize],
    best: &[Vec<(i128, usize)>],
    (g, tolerance): (usize, f64),
) -> (i128, usize) {
    let none = (i128::MIN / 4, 0);
    menu.choices
        .iter()
        .enumerate()
        .filter(|(_, c)| steps(c.error, tolerance) <= g)
        .map(|(k, c)| {
            let left = g - steps(c.error, tolerance);
            let below: i128 = children.iter().map(|&j| best[j][left].0).sum();
            (i128::try_from(c.saved()).unwrap_or(i128::MAX) + below, k)
        })
        .fold(none, |a, b| if b.0 > a.0 { b } else { a })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reduce::NodeReport;
    use crate::scene::forest;

    fn choice(node: usize, error: f64, saved: usize) -> Choice {
        let rekeyed = (saved > 0).then(|| Rekeyed {
            report: NodeReport {
                node,
                name: None,
                keys_before: 0,
                keys_after: 0,
                max_error: error,
                certified_error: error,
            },
            samplers: Vec::new(),
            saved,
            forced: false,
        });
        Choice {
            rekeyed,
            kept: Vec::new(),
            error,
            share: error,
            placed: Placed::AtKeys { floats: false },
        }
    }

    /// The most bytes any choice per menu saves with every root-to-leaf chain's errors, each
    /// rounded up to the grid, within the tolerance: by trying every combination.
    fn brute_force(graph: &SceneGraph, menus: &[Menu], tolerance: f64) -> usize {
        let n = menus.len();
        let mut best = 0;
        let mut pick = vec![0usize; n];
        loop {
            let fits = (0..n).all(|leaf| {
                let sum: usize = (0..n)
                    .filter(|&i| graph.is_ancestor_or_self(menus[i].node, menus[leaf].node))
                    .map(|i| steps(menus[i].choices[pick[i]].error, tolerance))
                    .sum();
                sum <= GRID
            });
            if fits {
                let saved = (0..n).map(|i| menus[i].choices[pick[i]].saved()).sum();
                best = best.max(saved);
            }
            // The next combination.
            let mut k = 0;
            while k < n {
                pick[k] += 1;
                if pick[k] < menus[k].choices.len() {
                    break;
                }
                pick[k] = 0;
                k += 1;
            }
            if k == n {
                return best;
            }
        }
    }

    /// A xorshift generator: the tests' random forests and menus from a fixed seed.
    struct Xorshift(u64);

    impl Xorshift {
        /// The next number, below `m`.
        fn next(&mut self, m: u64) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0 % m
        }
    }

    /// A random forest of 1 to `most` nodes, each but the first a root or the child of one
    /// before it: its parents and its graph.
    #[allow(clippy::cast_possible_truncation)]
    fn random_forest(
        most: u64,
        next: &mut impl FnMut(u64) -> u64,
    ) -> (Vec<Option<usize>>, SceneGraph) {
        let n = 1 + next(most) as usize;
        let parents: Vec<Option<usize>> = (0..n)
            .map(|i| (i > 0 && next(4) > 0).then(|| next(i as u64) as usize))
            .collect();
        let graph = forest(&parents);
        (parents, graph)
    }

    #[test]
    #[allow(clippy::cast_possible_truncation)]
    fn the_allocation_saves_what_the_best_of_every_combination_saves() {
        // Random forests of up to 7 nodes and menus of up to 4 choices, from a fixed seed.
        let mut rng = Xorshift(0x9e37_79b9_7f4a_7c15);
        let mut next = |m: u64| rng.next(m);
        for _ in 0..300 {
            let (parents, graph) = random_forest(7, &mut next);
            let n = parents.len();
            let menus: Vec<Menu> = (0..n)
                .map(|node| {
                    let mut choices = vec![choice(node, 0.0, 0)];
                    for _ in 0..next(4) {
                        let error = (1 + next(600)) as f64 / 600.0;
                        choices.push(choice(node, error, 1 + next(1000) as usize));
                    }
                    Menu {
                        node,
                        choices,
                        beyond: Vec::new(),
                        placed_again: Vec::new(),
                    }
                })
                .collect();
            let chosen = allocate(&graph, &menus, 1.0);
            let saved: usize = chosen
                .iter()
                .zip(&menus)
                .map(|(&c, m)| m.choices[c].saved())
                .sum();
            // Every chain within, and as much saved as the best combination.
            for leaf in 0..n {
                let sum: f64 = (0..n)
                    .filter(|&i| graph.is_ancestor_or_self(i, leaf))
                    .map(|i| menus[i].choices[chosen[i]].error)
                    .sum();
                assert!(
                    sum <= 1.0 + 1e-12,
                    "{parents:?}: chain to {leaf} sums {sum}"
                );
            }
            assert_eq!(saved, brute_force(&graph, &menus, 1.0), "{parents:?}");
        }
    }

    #[test]
    fn a_certified_bound_holds_for_every_choice_that_wrote_the_same_keys() {
        let keys = |n: usize| Data::Linear {
            channel: 0,
            times: (0..n).map(|i| i as f64).collect(),
            values: vec![0.5; n],
            kind: "VEC3",
        };
        let with = |c: Choice, n: usize| Choice {
            rekeyed: c.rekeyed.map(|r| Rekeyed {
                samplers: vec![keys(n)],
                ..r
            }),
            ..c
        };
        let mut menu = Menu {
            node: 0,
            beyond: Vec::new(),
            placed_again: Vec::new(),
            choices: vec![
                choice(0, 0.0, 0),
                with(choice(0, 0.0, 40), 2),
                with(choice(0, 0.0, 40), 2),
                with(choice(0, 0.3, 30), 3),
                with(choice(0, 0.5, 40), 2),
            ],
        };
        menu.choices[0].rekeyed = None;
        let errors = |m: &Menu| m.choices.iter().map(|c| c.error).collect::<Vec<f64>>();
        // Within the tolerance 1: the choice alone takes its bound.
        menu.certified(1, 0.7, 1.0);
        assert_eq!(errors(&menu), vec![0.0, 0.7, 0.0, 0.3, 0.5]);
        // Beyond it: every choice that wrote the same keys, not the own keys nor other keys.
        menu.certified(2, 1.5, 1.0);
        assert_eq!(errors(&menu), vec![0.0, 1.5, 1.5, 0.3, 1.5]);
        // A bound below the planned one leaves it.
        menu.certified(3, 0.1, 1.0);
        assert_eq!(menu.choices[3].error, 0.3);
        // The own keys certified: no other choice has them.
        menu.certified(0, 2.0, 1.0);
        assert_eq!(errors(&menu), vec![2.0, 1.5, 1.5, 0.3, 1.5]);
        // The same keys made again (as `tighter` makes them) take their bound beyond.
        menu.choices.push(with(choice(0, 0.0, 40), 2));
        menu.choices.push(with(choice(0, 0.0, 40), 3));
        menu.carry();
        assert_eq!(errors(&menu)[5..], [1.5, 0.0]);
    }

    #[test]
    #[allow(clippy::cast_possible_truncation)]
    fn keeping_the_nodes_of_chains_beyond_leaves_every_chain_within() {
        // Random forests with random certified bounds, some chains beyond the tolerance 1: with
        // those bounds held (the nodes kept at 0, as their own keys certify), every
        // root-to-leaf chain is within, and no node kept was on chains all within. (The file
        // written is certified again: that a node's bound holds when the others change is the
        // certificate's, not this choice's.)
        let mut rng = Xorshift(0x2545_f491_4f6c_dd1d);
        let mut next = |m: u64| rng.next(m);
        for _ in 0..300 {
            let (parents, graph) = random_forest(8, &mut next);
            let n = parents.len();
            let mut menus: Vec<Menu> = (0..n)
                .map(|node| Menu {
                    node,
                    choices: vec![choice(node, 0.0, 0), choice(node, 0.5, 10)],
                    beyond: Vec::new(),
                    placed_again: Vec::new(),
                })
                .collect();
            for m in &mut menus {
                m.choices[0].rekeyed = None;
            }
            let bounds: Vec<(usize, f64)> =
                (0..n).map(|i| (i, next(700) as f64 / 1000.0)).collect();
            let mut chosen = vec![1; n];
            keep_beyond(&graph, &mut menus, &mut chosen, &bounds, 1.0);
            let after = |i: usize| if chosen[i] == 0 { 0.0 } else { bounds[i].1 };
            let chain = |leaf: usize, v: &dyn Fn(usize) -> f64| -> f64 {
                (0..n)
                    .filter(|&i| graph.is_ancestor_or_self(i, leaf))
                    .map(v)
                    .sum()
            };
            for leaf in 0..n {
                assert!(
                    chain(leaf, &after) <= 1.0,
                    "{parents:?} {bounds:?} {chosen:?}"
                );
            }
            // A node is kept only where some chain through it was beyond.
            for i in (0..n).filter(|&i| chosen[i] == 0) {
                let through_beyond = (0..n)
                    .filter(|&l| graph.is_ancestor_or_self(i, l))
                    .any(|l| chain(l, &|j| bounds[j].1) > 1.0);
                assert!(through_beyond, "{parents:?} {bounds:?}: node {i} kept");
            }
        }
    }

    #[test]
    fn ladders_reach_below_an_even_share_of_the_chain() {
        assert_eq!(ladder(1.0, 1), vec![1.0]);
        let l = ladder(1.0, 10);
        assert_eq!(l[0], 1.0);
        assert!(l.contains(&0.1));
        assert!(*l.last().unwrap() <= 1.0 / 40.0, "{l:?}");
        assert!(l.windows(2).all(|w| w[0] > w[1]));
    }

    #[test]
    fn steps_round_up_so_that_chains_stay_within() {
        assert_eq!(steps(0.0, 1.0), 0);
        assert_eq!(steps(1e-12, 1.0), 1);
        assert_eq!(steps(1.0, 1.0), GRID);
        // Bounds that fill the grid exactly add up to the tolerance at most.
        let k = 3;
        let e = k as f64 / GRID as f64;
        assert_eq!(steps(e, 1.0), k);
    }
}

//! LINEAR keys off the curve, for the shares the allocation takes (issue #27). A node on a
//! chain of several moving nodes has a menu of shares of the tolerance, each placed at the
//! input's key times, straddled ([`super::allocate::menus`]), and again for every plan made for
//! a larger tolerance. Keys placed off the curve over continuous time as well
//! ([`crate::bake::keys::KeyJob::off_curve`]) are fewer on most sampled inputs, but each of
//! their trial segments is sampled densely: made for every share and plan, they were most of
//! `reduce`'s time on deep rigs. So they are made for the share the allocation takes and the
//! shares beside it on the node's ladder ([`beside`]): each joins the node's menu where it saves
//! more bytes than the choice it places again, and the allocation is made again (it is exact on
//! its menus, so it saves at least as much as before); where that takes other shares, those
//! are placed off the curve in turn, for [`ROUNDS`] rounds at most. A node with a single share
//! (on no such chain) is placed off the curve at once, and so are the shares that settling
//! ([`super::settle`]) and [`super::polish`] try.

use rayon::prelude::*;

use super::allocate::{choice_at, Choice, Menu, Placed};
use super::channels::NodeChannels;
use super::node::NodeJob;
use super::ReduceOptions;
use crate::bake::Rotations;
use crate::bound::channels::Sampling;

/// Rounds of choices placed off the curve and allocations made again, at most. On the deep
/// rigs (walk24 and walk60, three modes each) a third round or more changed no byte but on
/// walk60 LINEAR, which it made 256 bytes larger (38456 against 38200).
pub(super) const ROUNDS: usize = 2;

/// Choice `c` of `menu` placed again off the curve as well: where it was placed at the input's
/// key times, re-keys the node, its share has not been placed off the curve yet
/// ([`Menu::placed_again`]) and the node has a LINEAR translation or rotation (off the curve
/// changes nothing of the others, whose keys are placed over continuous time already); `None`
/// otherwise.
pub(super) fn again(
    job: NodeJob,
    per: &[Option<NodeChannels>],
    menu: &Menu,
    c: usize,
) -> Option<Choice> {
    let Choice {
        rekeyed: Some(_),
        placed: Placed::AtKeys { floats },
        share,
        ..
    } = menu.choices[c]
    else {
        return None;
    };
    if menu.placed_again.contains(&(share, floats)) {
        return None;
    }
    let ch = per[menu.node].as_ref()?;
    let linear = [
        ch.translation.as_ref().map(|x| x.1),
        ch.rotation.as_ref().map(|x| x.1),
    ]
    .contains(&Some(Sampling::Linear));
    if !linear {
        return None;
    }
    let off = NodeJob {
        off_curve: true,
        ..job
    };
    let choice = if floats {
        let opts = ReduceOptions {
            rotations: Rotations::Float,
            ..job.opts.clone()
        };
        choice_at(NodeJob { opts: &opts, ..off }, menu.node, per, share, true)
    } else {
        choice_at(off, menu.node, per, share, false)
    };
    Some(choice)
}

/// `new`, choice `k` of `menu` placed again off the curve ([`again`]), on the menu where it
/// saves more bytes than `k` and is as forced (re-keyed whatever the bytes) as `k`; `k`'s
/// share is marked placed again either way. Returns the new choice's index where it joined.
pub(super) fn join(menu: &mut Menu, k: usize, new: Choice) -> Option<usize> {
    let old = &menu.choices[k];
    if let Placed::AtKeys { floats } = old.placed {
        menu.placed_again.push((old.share, floats));
    }
    let better = new.saved() > old.saved() && new.forced() == old.forced();
    better.then(|| {
        menu.choices.push(new);
        menu.choices.len() - 1
    })
}

/// Each menu's chosen choice (`chosen`, per menu) and the shares beside it ([`beside`]) placed
/// again off the curve ([`again`]), on all cores; each joins its menu as [`join`] says.
/// Returns whether any joined.
pub(super) fn add_choices(
    job: NodeJob,
    per: &[Option<NodeChannels>],
    (menus, chosen): (&mut [Menu], &[usize]),
) -> bool {
    let todo: Vec<(usize, usize)> = menus
        .iter()
        .zip(chosen)
        .enumerate()
        .flat_map(|(i, (m, &c))| beside(m, c).into_iter().map(move |k| (i, k)))
        .collect();
    let made: Vec<(usize, usize, Choice)> = todo
        .par_iter()
        .filter_map(|&(i, k)| again(job, per, &menus[i], k).map(|x| (i, k, x)))
        .collect();
    let mut any = false;
    for (i, k, c) in made {
        any |= join(&mut menus[i], k, c).is_some();
    }
    any
}

/// Choice `c` of `menu` and the choices at the next larger and the next smaller share of its
/// ladder that were placed at the input's key times with the same rotations (for a choice
/// placed off the curve, the shares beside its own): the allocation made again with the shares
/// placed off the curve may move a node's share a step either way. On the deep rigs (walk24
/// and walk60, three modes), placing the chosen shares alone came to 4.2% fewer to 3.4% more
/// bytes than placing every share off the curve; with the shares beside them, 0.5% fewer to
/// 1.8% more.
fn beside(menu: &Menu, c: usize) -> Vec<usize> {
    let (floats, share) = match menu.choices[c].placed {
        Placed::AtKeys { floats } | Placed::OffCurve { floats } => (floats, menu.choices[c].share),
        Placed::Own => return vec![c],
    };
    let mut ladder: Vec<(usize, f64)> = menu
        .choices
        .iter()
        .enumerate()
        .filter(|(_, x)| x.placed == (Placed::AtKeys { floats }) && x.rekeyed.is_some())
        .map(|(k, x)| (k, x.share))
        .collect();
    ladder.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut out = vec![c];
    out.extend(ladder.iter().find(|x| x.1 > share).map(|x| x.0));
    out.extend(ladder.iter().rev().find(|x| x.1 < share).map(|x| x.0));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reduce::node::Rekeyed;
    use crate::reduce::NodeReport;

    fn choice(share: f64, placed: Placed) -> Choice {
        Choice {
            rekeyed: Some(Rekeyed {
                report: NodeReport {
                    node: 0,
                    name: None,
                    keys_before: 0,
                    keys_after: 0,
                    max_error: share,
                    certified_error: share,
                },
                samplers: Vec::new(),
                saved: 1,
                forced: false,
            }),
            kept: Vec::new(),
            error: share,
            share,
            placed,
        }
    }

    #[test]
    fn the_shares_beside_a_choice_are_the_next_larger_and_smaller_of_its_kind() {
        let at = |floats| Placed::AtKeys { floats };
        let menu = Menu {
            node: 0,
            choices: vec![
                Choice {
                    rekeyed: None,
                    ..choice(0.0, Placed::Own)
                },
                choice(1.0, at(false)),
                choice(0.5, at(false)),
                choice(0.25, at(false)),
                choice(1.0, at(true)),
                choice(0.5, at(true)),
                choice(0.5, Placed::OffCurve { floats: false }),
            ],
            beyond: Vec::new(),
            placed_again: Vec::new(),
        };
        // The middle share: both neighbours, of the same rotations only.
        assert_eq!(beside(&menu, 2), vec![2, 1, 3]);
        // The ends of the ladder: one neighbour.
        assert_eq!(beside(&menu, 1), vec![1, 2]);
        assert_eq!(beside(&menu, 3), vec![3, 2]);
        assert_eq!(beside(&menu, 5), vec![5, 4]);
        // A choice placed off the curve: the shares beside its own, placed at the keys.
        assert_eq!(beside(&menu, 6), vec![6, 1, 3]);
        // The own keys: nothing beside.
        assert_eq!(beside(&menu, 0), vec![0]);
    }
}

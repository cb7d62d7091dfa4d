//! LINEAR keys off the curve, for the shares the allocation takes (issue #27). A node's menu
//! is made of placements at the input's key times, straddled, one per share of its ladder
//! ([`super::allocate::menus`]), and again for every plan made for a larger tolerance. Keys
//! placed off the curve over continuous time as well ([`crate::bake::keys::KeyJob::off_curve`])
//! are fewer on most sampled inputs, but each of their trial segments is sampled densely: made
//! for every share and plan, they were most of `reduce`'s time on deep rigs. So they are made
//! for the shares the allocation takes: each joins its node's menu where it saves more, and
//! the allocation is made again (it is exact on its menus, so it saves at least as much as
//! before); where that takes other shares, they are placed off the curve in turn, a few
//! rounds. The shares the file is settled at and those [`super::polish`] tries are placed off
//! the curve too.

use rayon::prelude::*;

use super::allocate::{choice_at, Choice, Menu, Placed};
use super::channels::NodeChannels;
use super::node::NodeJob;
use super::ReduceOptions;
use crate::bake::Rotations;

/// Rounds of choices placed off the curve and allocations made again, at most.
pub(super) const ROUNDS: usize = 3;

/// Choice `c` of `menu` placed again off the curve as well, where it was placed at the
/// input's key times and re-keys the node, and where its share has not been placed off the
/// curve yet; `None` otherwise.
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
    let done = menu
        .choices
        .iter()
        .any(|x| x.placed == (Placed::OffCurve { floats }) && x.share == share);
    if done {
        return None;
    }
    let opts = ReduceOptions {
        rotations: Rotations::Float,
        ..job.opts.clone()
    };
    let job = NodeJob {
        off_curve: true,
        opts: if floats { &opts } else { job.opts },
        ..job
    };
    Some(choice_at(job, menu.node, per, share, floats))
}

/// Each menu's chosen choice (`chosen`, per menu) and the shares beside it ([`beside`]) placed
/// again off the curve ([`again`]), on all cores; each joins its menu where it saves bytes.
/// Returns whether any did.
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
    let made: Vec<(usize, Choice)> = todo
        .par_iter()
        .filter_map(|&(i, c)| again(job, per, &menus[i], c).map(|x| (i, x)))
        .collect();
    let mut any = false;
    for (i, c) in made {
        let now = &menus[i].choices[chosen[i]];
        if c.saved() > 0 && c.forced() == now.forced() {
            menus[i].choices.push(c);
            any = true;
        }
    }
    any
}

/// Choice `c` of `menu` and, of the choices placed as it was, those at the next larger and the
/// next smaller share: the allocation made again with the shares placed off the curve may move
/// a node's share a step either way. On the deep rigs (walk24 and walk60, three modes),
/// placing the chosen shares alone came to 4.2% fewer to 3.4% more bytes than placing every
/// share off the curve; with the shares beside them, 0.5% fewer to 1.8% more.
fn beside(menu: &Menu, c: usize) -> Vec<usize> {
    let placed = menu.choices[c].placed;
    let mut same: Vec<(usize, f64)> = menu
        .choices
        .iter()
        .enumerate()
        .filter(|(_, x)| x.placed == placed && x.rekeyed.is_some())
        .map(|(k, x)| (k, x.share))
        .collect();
    same.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut out = vec![c];
    if let Some(p) = same.iter().position(|x| x.0 == c) {
        out.extend(same.get(p + 1).map(|x| x.0));
        out.extend(p.checked_sub(1).map(|q| same[q].0));
    }
    out
}

//! The plans for a node's moving translation and rotation, within what its still channels
//! and scale leave of its tolerance: keys for both on one set of times, the rotation's own
//! keys rounded to 16 bits, or one of them placed alone with the other's keys kept (a fast
//! rotation beside a translation that cannot be thinned, or the reverse: one set of key times
//! for both would need every key of the faster), each LINEAR or, where CUBICSPLINE is asked
//! for, CUBICSPLINE too (whichever writes fewer bytes). Each offer is followed by the other
//! channel alone within what it leaves (or its rotation rounded), and the plan that saves most
//! bytes in all is taken; a plan is worked out only where it could save more than the best so
//! far.

use super::kept::{Kept, KeptReason, Path};
use super::node::{placed, requantized, Group, Node, Taken};
use crate::bake::keys::KeyError;
use crate::bake::{Interpolation, Rotations};

/// Where one of a moving translation and rotation is placed alone, the other is placed alone
/// too only where more than this fraction of the budget is left for it.
const ALONE_REST: f64 = 0.25;

/// New keys offered for a node's moving translation and rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Offer {
    /// Both on one set of key times.
    Joint,
    /// The rotation's own keys rounded to 16-bit.
    Rounded,
    /// One of them placed alone, the other's keys kept.
    Alone(Path),
}

impl Offer {
    /// Which is taken first where they save as much.
    fn rank(self) -> u8 {
        match self {
            Offer::Rounded => 2,
            Offer::Joint => 1,
            Offer::Alone(_) => 0,
        }
    }

    /// The channel that follows the offer alone, where the node moves it.
    fn other(self, moving: &[Path]) -> Option<Path> {
        let other = match self {
            Offer::Joint => None,
            Offer::Rounded | Offer::Alone(Path::Rotation) => Some(Path::Translation),
            Offer::Alone(_) => Some(Path::Rotation),
        };
        other.filter(|o| moving.contains(o))
    }
}

/// An offer: its keys, what it is, and what its placement said (said only where it is taken).
struct Offered {
    group: Group,
    offer: Offer,
    said: Vec<Kept>,
}

/// What placing keys for both moving channels found where none could be placed.
struct Unplaceable {
    said: Kept,
    error: KeyError,
}

/// The interpolations offered: the one asked for, and LINEAR beside CUBICSPLINE (whichever
/// saves more is taken).
fn interpolations(n: &Node) -> Vec<Interpolation> {
    match n.job.opts.interpolation {
        Interpolation::Linear => vec![Interpolation::Linear],
        Interpolation::Cubic => vec![Interpolation::Cubic, Interpolation::Linear],
    }
}

/// New keys that would free `freed` are worth placing only while they can save more than
/// `beat`: placement stops beyond.
fn worth(freed: usize, beat: usize) -> usize {
    (freed.saturating_sub(beat).saturating_mul(10) / 9).min(freed)
}

/// The offers for the node's `moving` channels within `budget`: keys for both, the rotation
/// rounded, each alone; with what keys for both said where none could be placed.
fn offers(
    n: &Node,
    moving: &[Path],
    (budget, taken): (f64, &Taken),
    kept: &mut Vec<Kept>,
) -> (Vec<Offered>, Option<Unplaceable>) {
    let freed = taken.freed(n, moving, None);
    let rounded = moving
        .contains(&Path::Rotation)
        .then(|| requantized(n, budget))
        .flatten();
    let beat = rounded.as_ref().map_or(0, |q| taken.saves(q, n));
    let mut unplaceable = None;
    // Keys for both, in each interpolation, with what each placement said.
    let mut joint: Vec<(Group, Vec<Kept>)> = Vec::new();
    let mut said_first = None;
    if worth(freed, beat) > 0 {
        for interp in interpolations(n) {
            let mut said = Vec::new();
            match placed(n, moving, (budget, worth(freed, beat), interp), &mut said) {
                Ok(Some(g)) => joint.push((g, said)),
                Ok(None) => {
                    said_first.get_or_insert(said);
                }
                Err(error) => {
                    if unplaceable.is_none() {
                        // Keys that cannot meet the budget (f32 keys too coarse there) leave
                        // the channels as they are, exactly, said so unless another offer is
                        // taken.
                        let said = n.kept(moving, KeptReason::Unplaceable(error.clone()));
                        unplaceable = Some(Unplaceable { said, error });
                    }
                }
            }
        }
    }
    let best_joint = joint.into_iter().max_by_key(|(g, _)| taken.saves(g, n));
    match (&best_joint, &unplaceable) {
        (Some((_, said)), _) => kept.extend(said.iter().cloned()),
        (None, Some(u)) => kept.push(u.said.clone()),
        (None, None) => kept.extend(said_first.into_iter().flatten()),
    }
    let mut out: Vec<Offered> = Vec::new();
    let made = |group, offer| Offered {
        group,
        offer,
        said: Vec::new(),
    };
    out.extend(best_joint.map(|(g, _)| made(g, Offer::Joint)));
    out.extend(rounded.map(|g| made(g, Offer::Rounded)));
    if moving.len() == 2 {
        for p in [Path::Rotation, Path::Translation] {
            out.extend(alone(n, p, (budget, taken), &out));
        }
    }
    (out, unplaceable)
}

/// Channel `p` placed alone within `budget`, where that saves more than every offer so far
/// (a channel that cannot be placed alone keeps its keys: the others' stand).
fn alone(n: &Node, p: Path, (budget, taken): (f64, &Taken), so_far: &[Offered]) -> Option<Offered> {
    let beat = so_far
        .iter()
        .map(|o| taken.saves(&o.group, n))
        .max()
        .unwrap_or(0);
    let w = worth(taken.freed(n, &[p], None), beat);
    if w == 0 {
        return None;
    }
    // Each interpolation's keys with what its own placement said (what the other one said of
    // the channel does not hold where this one is taken).
    let placements: Vec<(Group, Vec<Kept>)> = interpolations(n)
        .into_iter()
        .filter_map(|interp| {
            let mut said = Vec::new();
            placed(n, &[p], (budget, w, interp), &mut said)
                .ok()
                .flatten()
                .map(|g| (g, said))
        })
        .collect();
    let (group, said) = placements
        .into_iter()
        .max_by_key(|(g, _)| taken.saves(g, n))
        .filter(|(g, _)| taken.saves(g, n) > beat)?;
    Some(Offered {
        group,
        offer: Offer::Alone(p),
        said,
    })
}

/// A plan's follow-up: channel `other` alone within what the offer leaves, or (a rotation,
/// with 16-bit rotations) its own keys rounded; taken where it gains, else what keeps it said.
fn follow(
    n: &Node,
    (offer, other, budget): (Offer, Path, f64),
    unplaceable: Option<&Unplaceable>,
    (t, k): (&mut Taken, &mut Vec<Kept>),
) {
    let left = n.tolerance - t.certified;
    let mut follow: Vec<(Group, Vec<Kept>)> = Vec::new();
    let mut failed = None;
    let tried = offer == Offer::Rounded || left > ALONE_REST * budget;
    if tried {
        let freed = t.freed(n, &[other], None);
        for interp in interpolations(n) {
            let mut said = Vec::new();
            match placed(n, &[other], (left, freed, interp), &mut said) {
                Ok(Some(f)) => follow.push((f, said)),
                Ok(None) => {}
                Err(e) => {
                    failed.get_or_insert(n.kept(&[other], KeptReason::Unplaceable(e)));
                }
            }
        }
    }
    if other == Path::Rotation && n.job.opts.rotations == Rotations::Short {
        follow.extend(requantized(n, left).map(|q| (q, Vec::new())));
    }
    follow.sort_by_key(|f| std::cmp::Reverse(t.gain(&f.0, n)));
    for (f, said) in follow {
        if t.offer(f, n) {
            k.extend(said);
            return;
        }
    }
    k.push(if let Some(why) = failed {
        why
    } else if tried {
        n.kept(&[other], KeptReason::NotSmaller)
    } else if let Some(u) = unplaceable {
        // Why keys for both could not be placed holds for this one.
        n.kept(&[other], KeptReason::Unplaceable(u.error.clone()))
    } else {
        let took = t.paths.last().copied().unwrap_or(Path::Translation);
        n.kept(&[other], KeptReason::OtherTookTolerance(took))
    });
}

/// Takes the plan for the node's `moving` channels that saves most, within `budget` beside
/// what is `taken` already; what stays goes into `kept`.
pub(super) fn take_moving(
    n: &Node,
    moving: &[Path],
    (budget, taken): (f64, &mut Taken),
    kept: &mut Vec<Kept>,
) {
    if moving.is_empty() {
        return;
    }
    let mark = kept.len();
    let (mut offers, unplaceable) = offers(n, moving, (budget, taken), kept);
    // In the order of what the offer alone saves (on a tie, the rounded rotation, which keeps
    // the translation exactly, then the joint keys, on one times accessor).
    offers.sort_by_key(|o| std::cmp::Reverse((taken.gain(&o.group, n), o.offer.rank())));
    let joint_offered = offers.iter().any(|o| o.offer == Offer::Joint);
    let mut best: Option<(Taken, Vec<Kept>)> = None;
    for o in offers {
        let other = o.offer.other(moving);
        // At most what the offer and the other channel free together (a times accessor they
        // share is freed only with both), less what the offer writes.
        let both: Vec<Path> = o.group.paths.iter().copied().chain(other).collect();
        let most = i128::try_from(taken.freed(n, &both, o.group.reuses)).unwrap_or(i128::MAX)
            - i128::try_from(o.group.bytes_after).unwrap_or(i128::MAX);
        let saved = |t: &Taken| i128::try_from(t.saved).unwrap_or(i128::MAX);
        if best
            .as_ref()
            .is_some_and(|b| saved(&b.0) >= saved(taken) + most)
        {
            continue;
        }
        let (mut t, mut k) = (taken.clone(), kept.clone());
        if !t.offer(o.group, n) {
            continue;
        }
        if o.offer != Offer::Joint {
            // What was said of the channels staying as they were no longer holds.
            let said = k.split_off(mark);
            let whole = n.kept(moving, KeptReason::NotSmaller);
            k.extend(
                said.into_iter()
                    .filter(|x| {
                        *x != whole
                            && !(x.as_floats() && x.paths == [Path::Rotation])
                            && Some(x) != unplaceable.as_ref().map(|u| &u.said)
                    })
                    .chain(o.said),
            );
        }
        if let Some(other) = other {
            follow(
                n,
                (o.offer, other, budget),
                unplaceable.as_ref(),
                (&mut t, &mut k),
            );
        }
        if best.as_ref().is_none_or(|b| t.saved > b.0.saved) {
            best = Some((t, k));
        }
    }
    match best {
        Some((t, k)) => {
            *taken = t;
            *kept = k;
        }
        None if joint_offered => kept.push(n.kept(moving, KeptReason::NotSmaller)),
        None => {}
    }
}

//! After the plans are made and settled within the tolerance: choices of the menus that save
//! more bytes than those taken, each tried on the file as written and kept where its
//! certificate stays within the tolerance. The allocation adds the nodes' largest bounds along
//! chains, each measured at the farthest points the node moves; the certificate of the file
//! bounds the world positions along chains ([`crate::measure::world`]), where the errors of
//! several nodes add up as vectors. So on a deep skeleton some choices that the allocation
//! cannot fit are within all the same: 16-bit rotations of the nodes near the root, above all
//! (issue #24).

use super::{off_curve, write, write_plans, AnimationPlan, ReduceError, ReduceOptions};
use crate::io::{Document, GltfView};
use crate::measure::certify_pair;
use crate::scene::SceneGraph;

/// Choices tried per animation, at most (each is a file written and certified).
const TRIES: usize = 8;

/// Tries, animation by animation, the menus' choices that save more bytes than those taken
/// (the most bytes per unit of the bound they add first), keeping each whose file certifies
/// within `tolerance` with fewer bytes of the animation's data than it has now (`bytes`, per
/// plan); only where some re-keyed node is below another (a chain the allocation shared).
/// Returns whether any choice changed.
pub(super) fn polish(
    doc: &Document,
    (view, graph): (&GltfView, &SceneGraph),
    (plans, bytes): (&mut [AnimationPlan], &[usize]),
    tolerance: f64,
    opts: &ReduceOptions,
) -> Result<bool, ReduceError> {
    let mut changed = false;
    for a in 0..plans.len() {
        // The animation's bytes as written now: a try is kept only where they drop.
        let mut bytes = bytes[a];
        if plans[a].left || !chained(graph, &plans[a]) {
            continue;
        }
        let p = &plans[a];
        let mut candidates: Vec<(usize, usize, f64)> = Vec::new();
        for (i, (m, &c)) in p.menus.iter().zip(&p.chosen).enumerate() {
            let now = &m.choices[c];
            for (k, x) in m.choices.iter().enumerate() {
                if k == c || x.saved() <= now.saved() || x.forced() != now.forced() {
                    continue;
                }
                let gain = (x.saved() - now.saved()) as f64;
                let added = (x.error - now.error).max(1e-6 * tolerance);
                candidates.push((i, k, gain / added));
            }
        }
        candidates.sort_by(|x, y| y.2.total_cmp(&x.2));
        for &(i, k, _) in candidates.iter().take(TRIES) {
            let before = plans[a].chosen[i];
            // A node whose choice changed since this list was made is tried no more.
            if plans[a].menus[i].choices[k].saved() <= plans[a].menus[i].choices[before].saved() {
                continue;
            }
            // Its share placed off the curve as well, where that saves more.
            let p = &plans[a];
            let off = off_curve::again(p.job((view, graph), opts), &p.per, &p.menus[i], k);
            let m = &mut plans[a].menus[i];
            let k = off.and_then(|c| off_curve::join(m, k, c)).unwrap_or(k);
            plans[a].chosen[i] = k;
            match within(doc, (view, graph), plans, a, (tolerance, opts))? {
                Some(b) if b < bytes => {
                    bytes = b;
                    changed = true;
                }
                _ => plans[a].chosen[i] = before,
            }
        }
    }
    Ok(changed)
}

/// Whether some re-keyed node of the plan is below another.
fn chained(graph: &SceneGraph, p: &AnimationPlan) -> bool {
    p.menus.iter().any(|m| {
        p.menus
            .iter()
            .any(|o| o.node != m.node && graph.is_ancestor_or_self(o.node, m.node))
    })
}

/// The bytes of animation `a` of the plans, written, where it certifies within `tolerance`.
fn within(
    doc: &Document,
    (view, graph): (&GltfView, &SceneGraph),
    plans: &[AnimationPlan],
    a: usize,
    (tolerance, opts): (f64, &ReduceOptions),
) -> Result<Option<usize>, ReduceError> {
    let (out, _) = write_plans(doc.clone(), view, plans);
    let p = &plans[a];
    let (_, bytes) = write::sampler_totals(&out, p.index);
    let out_view = GltfView::new(&out).map_err(|e| ReduceError::Written(e.to_string()))?;
    let b = crate::measure::channels::read(&out_view, &out.bin, p.index, &mut Vec::new())?;
    let bound = certify_pair(graph, (&p.input, &b), opts.player, tolerance);
    Ok((bound.total <= tolerance).then_some(bytes))
}

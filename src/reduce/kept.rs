//! Why a channel stays as it is (or is stored otherwise than asked): a typed reason per
//! channel, decided where re-keying decides it and rendered only in the report.

use serde::{Serialize, Serializer};

use crate::bake::keys::KeyError;

pub use crate::io::ChannelPath as Path;

/// Why channels stay (or are stored as they are). New reasons may be added (so a `match` on
/// it needs a wildcard arm outside this crate).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum KeptReason {
    /// Morph weights are not re-keyed.
    MorphWeights,
    /// A STEP channel.
    Step,
    /// A moving CUBICSPLINE scale.
    CubicScale,
    /// New keys would not be smaller than the channels' own.
    NotSmaller,
    /// New keys cannot be placed (f32 keys too coarse there, or too many).
    Unplaceable(KeyError),
    /// The other channel of the node, placed alone, took the tolerance.
    OtherTookTolerance(Path),
    /// The animation as a whole would not be smaller: everything in it stays.
    AnimationNotSmaller,
    /// The tolerance went to other nodes of its chains, which save more bytes with it.
    Allocated,
    /// Its new keys were certified on chains beyond the tolerance in every round of settling:
    /// its own keys, which certify 0, were written instead.
    Settled,
    /// The node's rotation alone was rounded to 16 bits (its own keys), the rest of its channels
    /// kept: what the certificate along its chains allows.
    BesideRounded,
    /// Rotation keys off unit length: played as stored, they move points farther than new keys
    /// could follow.
    OffUnit {
        /// How far they may put a point from their unit rotations.
        excess: f64,
        /// The node's tolerance.
        tolerance: f64,
    },
    /// Stored as floats: 16-bit rounding alone moves points beyond twice the tolerance.
    FloatsRoundTooFar {
        /// The farthest corner's distance from the origin.
        reach: f64,
        /// What 16-bit rounding can move it by.
        rounding: f64,
        /// The node's tolerance.
        tolerance: f64,
    },
    /// Stored as floats: 16-bit rounding needs more keys than floats save.
    FloatsMoreKeys,
    /// Stored as floats: 16-bit keys cannot be placed.
    FloatsUnplaceable(KeyError),
    /// Re-keyed whatever the bytes: Blender plays the channel's own keys too far off.
    BlenderForced {
        /// How far Blender's nlerp of the own keys departs from their slerp.
        departure: f64,
        /// What the node's tolerance leaves.
        left: f64,
    },
}

/// Channels of a node that stay, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Kept {
    /// How messages name the node.
    pub node: String,
    /// The channels (for [`KeptReason::AnimationNotSmaller`], none: the node as a whole).
    pub paths: Vec<Path>,
    /// Why.
    pub reason: KeptReason,
}

impl Kept {
    /// `node.paths` kept for `reason`.
    pub fn new(node: &str, paths: &[Path], reason: KeptReason) -> Kept {
        Kept {
            node: node.to_string(),
            paths: paths.to_vec(),
            reason,
        }
    }

    /// Whether this says that the channels stay as they are, exactly (what placing other
    /// keys for them takes back).
    pub fn stays(&self) -> bool {
        matches!(
            self.reason,
            KeptReason::NotSmaller
                | KeptReason::Unplaceable(_)
                | KeptReason::OtherTookTolerance(_)
                | KeptReason::Allocated
                | KeptReason::Settled
                | KeptReason::BesideRounded
                | KeptReason::OffUnit { .. }
        )
    }

    /// Whether this says that a rotation is stored as floats.
    pub fn as_floats(&self) -> bool {
        matches!(
            self.reason,
            KeptReason::FloatsRoundTooFar { .. }
                | KeptReason::FloatsMoreKeys
                | KeptReason::FloatsUnplaceable(_)
        )
    }
}

impl std::fmt::Display for Kept {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let paths = self
            .paths
            .iter()
            .map(|p| p.name())
            .collect::<Vec<_>>()
            .join("+");
        let (node, paths) = (&self.node, paths.as_str());
        match &self.reason {
            KeptReason::MorphWeights => write!(f, "{node}.{paths} (morph weights are kept)"),
            KeptReason::Step => write!(f, "{node}.{paths} (a STEP channel: kept as it is)"),
            KeptReason::CubicScale => write!(
                f,
                "{node}.{paths} (a moving CUBICSPLINE scale: kept as it is)"
            ),
            KeptReason::NotSmaller => write!(
                f,
                "{node}.{paths} (new keys would not be smaller: its own are kept, exactly)"
            ),
            KeptReason::Unplaceable(e) => {
                write!(f, "{node}.{paths} (its own keys kept, exactly: {e})")
            }
            KeptReason::OtherTookTolerance(p) => write!(
                f,
                "{node}.{paths} (its own keys kept, exactly: the {} alone took the tolerance)",
                p.name()
            ),
            KeptReason::Allocated => write!(
                f,
                "{node}.{paths} (its own keys kept, exactly: the tolerance went to the nodes of \
                 its chains that save more with it)"
            ),
            KeptReason::Settled => write!(
                f,
                "{node}.{paths} (its own keys kept, exactly: its new keys were certified on \
                 chains beyond the tolerance in every round of settling)"
            ),
            KeptReason::BesideRounded => write!(
                f,
                "{node}.{paths} (its own keys kept, exactly: the node's rotation alone is its own \
                 keys rounded to 16 bits, which the certificate along its chains allows)"
            ),
            KeptReason::OffUnit { excess, tolerance } => write!(
                f,
                "{node}.{paths} (its own keys kept, exactly: they are off unit length, and a \
                 player that slerps them as stored puts points up to {excess:.3e} from their \
                 unit rotations, more than half the tolerance {tolerance:.3e} here)"
            ),
            KeptReason::AnimationNotSmaller => write!(
                f,
                "{node} (the animation would not be smaller: kept as it is)"
            ),
            KeptReason::FloatsRoundTooFar {
                reach,
                rounding,
                tolerance,
            } => write!(
                f,
                "{node}.rotation as floats (16-bit rotations turn points up to {reach:.3e} from \
                 the origin by up to {rounding:.1e} through their rounding alone, more than \
                 twice the tolerance {tolerance:.3e} here)"
            ),
            KeptReason::FloatsMoreKeys => write!(
                f,
                "{node}.rotation as floats (16-bit rotations would not be smaller here: their \
                 rounding needs more keys)"
            ),
            KeptReason::FloatsUnplaceable(e) => write!(f, "{node}.rotation as floats ({e})"),
            KeptReason::BlenderForced { departure, left } => write!(
                f,
                "{node}.rotation re-keyed whatever the bytes (Blender plays its own keys by \
                 nlerp, up to {departure:.3e} from the input's slerp: beyond half the tolerance \
                 {left:.3e} left)"
            ),
        }
    }
}

impl Serialize for Kept {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

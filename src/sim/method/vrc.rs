//! The paper's method: every follower tracks its slot of the polygon around the Virtual Robot's Center
//! (docs/METHOD.md §3), through the potential field's safe waypoint (docs/METHOD.md §5) with Kanayama's tracking law (docs/METHOD.md §6).
//! The team stage does the rest: the size follows the gaps, the slots blend into a column, the
//! switching rule reassigns them, and the `predictive` rule aims each follower at its slot after a turn.

use super::{Drive, FollowerView, FormationMethod};

/// `formation.method = "vrc"`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Vrc;

impl FormationMethod for Vrc {
    fn name(&self) -> &'static str {
        "vrc"
    }

    fn summary(&self) -> &'static str {
        "the paper's: each follower tracks its slot around the VRc with Kanayama's law"
    }

    fn drive(&self, _view: &FollowerView<'_>) -> Drive {
        Drive::Slot
    }

    fn tracks_slots(&self) -> bool {
        true
    }
}

//! Formation methods (`formation.method`): how a follower is driven to its place in the formation.
//!
//! Every method shares the rest of the step: the team stage's shape (the VRc polygon of size `a`, shrunk
//! for a gap and blended into a column, with the slots assigned by `formation.switching`), the safety
//! stage's repulsion and speed governor, the robot's limits, the kinematic layer (its `motion` law
//! adapts on every robot; the `paper` law adapts on the tracking error, so only where a follower tracks
//! its slot), the torque layer, the plant and the odometry. A method differs only in what it asks of
//! each follower:
//!
//! - [`Drive::Slot`]: track the follower's slot through the potential field's safe waypoint with the
//!   tracking controller (Kanayama, docs/METHOD.md §5-6). This is the paper's VRc method ([`vrc`]).
//! - [`Drive::Velocity`]: move a control point `projection` ahead of the follower at a velocity. The
//!   safety stage's repulsion is added to it, and the near-identity map of the Robotarium's
//!   `create_si_to_uni_mapping` turns it into body speeds: `v = h . u`, `omega = (h_perp . u) /
//!   projection` for the unit heading `h`. Then the same limits and governor apply as to any command.
//!   The classic methods [`l_psi`] and [`consensus`] drive this way.
//!
//! A method is a [`FormationMethod`]; the built-ins are listed in [`builtin`], and a program adds its own
//! with [`register`] (see `examples/own_method.rs`). [`all`] is the registry the schema's validation,
//! the sandbox's panel, the random scenarios and `vrcsim study methods` read.

pub mod consensus;
pub mod l_psi;
pub mod vrc;

use super::ranges::FieldRange;
use super::robot::Pose;
use super::scenario::Scenario;
use super::{CommandOverride, DVec2, Role, World};
use std::fmt;
use std::sync::{Arc, RwLock};

/// What a method asks of one follower this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// Track the assigned slot through the safe waypoint with the tracking controller (VRc).
    Slot,
    /// Move the control point `projection` m ahead of the follower (along its heading) at `velocity`
    /// (world frame, m/s), before the safety stage's repulsion is added.
    Velocity { velocity: DVec2, projection: f64 },
}

/// One member of a team as a method sees it: its pose (as the controllers see it) and its place in the
/// formation now (the leader's place is where it is).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Member {
    pub pose: Pose,
    pub slot: DVec2,
}

/// What a method knows about the follower it drives.
#[derive(Clone, Copy, Debug)]
pub struct FollowerView<'a> {
    pub scenario: &'a Scenario,
    /// The follower's index among its team's followers (0-based).
    pub follower: usize,
    /// Its pose, as the controllers see it (`noise.localization`).
    pub pose: Pose,
    /// Its assigned slot now (the team's current shape, placed on the leader's pose).
    pub slot: DVec2,
    /// The leader's pose and the body speeds (v m/s, omega rad/s) it was commanded last step, which
    /// the team shares over its network.
    pub leader: Pose,
    pub leader_command: (f64, f64),
    /// The whole team: the leader first, then the followers in order (`members[follower + 1]` is this
    /// follower).
    pub members: &'a [Member],
    /// The time step, s.
    pub dt: f64,
}

/// A scenario field a method reads: where it lives, its unit and valid range, for validation and the
/// panel's slider.
#[derive(Clone, Copy)]
pub struct Param {
    /// Its key under `[formation]`, e.g. `l_psi.alpha1`.
    pub key: &'static str,
    /// The label on the panel's slider.
    pub label: &'static str,
    pub unit: &'static str,
    pub range: FieldRange,
    pub get: fn(&Scenario) -> f64,
    pub set: fn(&mut Scenario, f64),
}

impl fmt::Debug for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Param").field("key", &self.key).finish_non_exhaustive()
    }
}

/// A formation method: how each follower is driven (see the module's documentation).
pub trait FormationMethod: Send + Sync {
    /// Its name in `formation.method`.
    fn name(&self) -> &'static str;
    /// One line on what it does (the panel's tooltip, `docs/scenarios.md`).
    fn summary(&self) -> &'static str;
    /// The scenario fields it reads, for validation and the panel. None by default: a method of a
    /// program's own carries its gains in itself.
    fn params(&self) -> &'static [Param] {
        &[]
    }
    /// What follower `view.follower` should do this step.
    fn drive(&self, view: &FollowerView<'_>) -> Drive;
    /// True for a method that always answers [`Drive::Slot`] (VRc): the core then builds no view.
    fn tracks_slots(&self) -> bool {
        false
    }
}

/// The built-in methods, in the order the panel lists them.
pub fn builtin() -> [Arc<dyn FormationMethod>; 3] {
    [
        Arc::new(vrc::Vrc),
        Arc::new(l_psi::LPsi),
        Arc::new(consensus::Consensus),
    ]
}

/// The methods a program registered with [`register`].
static REGISTERED: RwLock<Vec<Arc<dyn FormationMethod>>> = RwLock::new(Vec::new());

/// Every method: the built-ins, then those registered, in order.
pub fn all() -> Vec<Arc<dyn FormationMethod>> {
    let mut v: Vec<_> = builtin().into();
    v.extend(REGISTERED.read().unwrap_or_else(|e| e.into_inner()).iter().cloned());
    v
}

/// The method named `name`, if there is one.
pub fn find(name: &str) -> Option<Arc<dyn FormationMethod>> {
    all().into_iter().find(|m| m.name() == name)
}

/// Every method's name, comma-separated (for messages).
pub fn names() -> String {
    all().iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
}

/// Adds a method to the registry, for this process: scenarios may then name it in `formation.method`.
/// Refused if its name is empty or already taken.
pub fn register(method: Arc<dyn FormationMethod>) -> Result<(), String> {
    let name = method.name();
    if name.trim().is_empty() {
        return Err("a formation method needs a name".to_owned());
    }
    let mut registered = REGISTERED.write().unwrap_or_else(|e| e.into_inner());
    if builtin().iter().chain(registered.iter()).any(|m| m.name() == name) {
        return Err(format!("a formation method named `{name}` is already registered"));
    }
    registered.push(method);
    Ok(())
}

/// Checks every registered method's fields: the name of the field and its valid range on a miss.
pub(crate) fn check_params(s: &Scenario) -> Result<(), (String, String)> {
    for m in all() {
        for p in m.params() {
            let x = (p.get)(s);
            if !p.range.admits(x) {
                return Err((
                    format!("formation.{}", p.key),
                    format!("{x} is out of range; valid range is {}", p.range.text()),
                ));
            }
        }
    }
    Ok(())
}

/// The body speeds that move a control point `projection` ahead of a unicycle with unit heading `h` at
/// `u` (the Robotarium's single-integrator-to-unicycle map): `v = h . u`, `omega = (h_perp . u) /
/// projection`.
pub fn unicycle_from_point(u: DVec2, h: DVec2, projection: f64) -> (f64, f64) {
    (h.dot(u), h.perp_dot(u) / projection)
}

impl World {
    /// Before the method stage: every team's members as its method sees them (`team_members`), unless
    /// the method tracks slots and reads none.
    pub(super) fn gather_members(&mut self) {
        self.team_members.resize_with(self.teams.len(), Vec::new);
        if self.method.tracks_slots() {
            return;
        }
        for (team, members) in self.teams.iter().zip(&mut self.team_members) {
            members.clear();
            members.push(Member {
                pose: self.seen[team.leader],
                slot: self.seen[team.leader].pos(),
            });
            members.extend(team.followers.iter().enumerate().map(|(k, &r)| Member {
                pose: self.seen[r],
                slot: team.slots[team.assignment.slot_of[k] - 1],
            }));
        }
    }

    /// The method stage for robot `i`: a follower of a method that drives by velocity gets that
    /// velocity plus the safety stage's repulsion (the field's displacement at the tracking
    /// controller's along-track gain K1, clamped to `potential.max_step` as the waypoint is), mapped to
    /// body speeds, as its command for this step under the robot's limits and the governor. A
    /// caller's command ([`World::set_command`]) is left alone; a caller's residual
    /// ([`World::add_command`]) is added to the method's command. A velocity or projection that is not
    /// a finite number (a projection not above zero) stops the follower for the step.
    pub(super) fn drive_by_method(&mut self, i: usize, dt: f64) {
        let Role::Follower(fi) = self.robots[i].role else {
            return;
        };
        let residual = match self.robots[i].command_override {
            Some(o) if !o.residual => return,
            Some(o) => (o.v, o.omega),
            None => (0.0, 0.0),
        };
        // A follower giving way to a moving obstacle is driven at its safe waypoint, whatever the
        // method (docs/METHOD.md §4.5).
        if self.method.tracks_slots() || self.robots[i].giving_way {
            return;
        }
        let team_idx = self.robots[i].team;
        let team = &self.teams[team_idx];
        let members = &self.team_members[team_idx];
        let view = FollowerView {
            scenario: &self.scenario,
            follower: fi,
            pose: self.seen[i],
            slot: members[fi + 1].slot,
            leader: self.seen[team.leader],
            leader_command: team.leader_command,
            members,
            dt,
        };
        let Drive::Velocity { velocity, projection } = self.method.drive(&view) else {
            return;
        };
        let s = &self.scenario;
        let robot = &self.robots[i];
        let away = (robot.force_repulsive + robot.force_escape).clamp_length_max(s.potential.max_step);
        let u = velocity + away * s.control.k1;
        let (v, omega) = if velocity.is_finite() && projection.is_finite() && projection > 0.0 {
            unicycle_from_point(u, self.seen_heading(i), projection)
        } else {
            (0.0, 0.0)
        };
        self.robots[i].command_override = Some(CommandOverride {
            v: v + residual.0,
            omega: omega + residual.1,
            governed: true,
            residual: false,
        });
    }
}

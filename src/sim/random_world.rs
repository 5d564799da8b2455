//! The random scenarios' moving obstacles and range sensing (docs/METHOD.md §4.5, 4.6), each drawn
//! from a stream of its own so that every other draw of a seed is what it is without them.
//!
//! The moving obstacles are drawn inside the conditions under which vrcsim claims no contact
//! ([`MOVER_SPEED_SHARE`], [`mover_room`]): `vrcsim safety` measures that claim.

use super::motion::{KINDS, Motion};
use super::obstacle_set::ObstacleSet;
use super::obstacles::{Obstacle, ObstacleShape};
use super::scenario::{Localization, Scenario, SensingModel};
use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use std::f64::consts::TAU;

/// Mixed into the seed for the moving obstacles' own stream.
const MOVER_STREAM: u64 = 0x6d6f_7669_6e67;
/// Mixed into the seed for the sensing model's own stream.
const SENSING_STREAM: u64 = 0x006c_6964_6172;
/// The share of scenarios with moving obstacles, and with lidar sensing.
const MOVER_SHARE: f64 = 0.35;
const LIDAR_SHARE: f64 = 0.3;

/// The guarantee's speed condition: no moving obstacle is faster than this share of `robot.max_v`.
pub const MOVER_SPEED_SHARE: f64 = 0.5;

/// The guarantee's room condition, m: every moving obstacle's bounding disc keeps this far from every
/// other obstacle's (static, or moving at the same time) wherever it goes, so that a robot it pushes
/// is never pinned: two robot diameters and the field's reach on either side.
pub fn mover_room(s: &Scenario) -> f64 {
    2.0 * (2.0 * s.robot.radius + s.potential.d0)
}

/// The disc round a shape (its box's centre, out to its farthest corner).
fn bounding_disc(o: &Obstacle) -> (DVec2, f64) {
    let shape = ObstacleShape::new(o);
    let c = 0.5 * (shape.min + shape.max);
    (c, c.distance(shape.max))
}

/// Whether `motion` moves the disc `(c, r)` only where the guarantee holds: clear of `fixed` by
/// `room` at every sampled time up to `duration` (a sample every 0.1 m of its way), and clear of the
/// others' discs at the same times.
fn room_everywhere(
    fixed: &ObstacleSet,
    others: &[((DVec2, f64), Motion)],
    (c, r, motion): (DVec2, f64, &Motion),
    room: f64,
    duration: f64,
) -> bool {
    let step = (0.1 / motion.max_speed().max(1e-6)).min(duration / 50.0).max(0.01);
    let samples = ((duration / step).ceil() as usize).min(20_000);
    (0..=samples).all(|k| {
        let t = k as f64 * step;
        let at = c + motion.at(t).0;
        let clear_of_fixed = fixed.nearest(at).is_none_or(|(_, d)| d - r >= room);
        clear_of_fixed
            && others.iter().all(|((oc, or), om)| {
                let there = *oc + om.at(t).0;
                at.distance(there) - r - or >= room
            })
    })
}

/// The longest time (s) the disc `(c, r)` moved by `motion` stays within `reach` of a point of `path`
/// (points along the teams' paths), sampled up to `duration`.
fn longest_on_path(path: &[DVec2], (c, r, motion): (DVec2, f64, &Motion), reach: f64, duration: f64) -> f64 {
    let step = 0.1;
    let (mut run, mut longest) = (0.0f64, 0.0f64);
    let mut t = 0.0;
    while t <= duration {
        let at = c + motion.at(t).0;
        if path.iter().any(|p| p.distance(at) < r + reach) {
            run += step;
            longest = longest.max(run);
        } else {
            run = 0.0;
        }
        t += step;
    }
    longest
}

/// The longest a moving obstacle may stand in a team's way, s: well within `leader.stall_time`, so a
/// team that waits for one gets through.
const LONGEST_IN_THE_WAY: f64 = 8.0;

/// A motion of `kind` at up to `top` m/s.
fn draw_motion(rng: &mut ChaCha12Rng, kind: &str, top: f64) -> Motion {
    let speed = rng.random_range(0.2..1.0) * top;
    let dir = DVec2::from_angle(rng.random_range(0.0..TAU));
    match kind {
        "velocity" => Motion::Velocity {
            velocity: (dir * speed).to_array(),
        },
        "loop" => {
            let corners = rng.random_range(1..=4usize);
            let offsets = (0..corners)
                .map(|_| [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)])
                .collect();
            Motion::Loop { offsets, speed }
        }
        _ => {
            let amplitude = rng.random_range(0.5..3.0);
            Motion::Oscillate {
                amplitude: (dir * amplitude).to_array(),
                period: TAU * amplitude / speed,
                phase: rng.random_range(0.0..TAU),
            }
        }
    }
}

/// Adds, to [`MOVER_SHARE`] of the scenarios, one to three moving obstacles inside the guarantee's
/// conditions, placed near the teams' paths (`path`: points 0.05 m apart along them) so they cross
/// their way, none standing in it for more than [`LONGEST_IN_THE_WAY`] at a time.
pub fn add_movers(s: &mut Scenario, seed: u64, path: &[DVec2], starts: &[DVec2]) {
    let near: Vec<DVec2> = path.iter().step_by(10).copied().collect();
    let mut rng = ChaCha12Rng::seed_from_u64(seed ^ MOVER_STREAM);
    // The guarantee's heading condition: a robot gives way in the direction it believes is away, so
    // its heading must not drift (`odometry` alone lets it drift without bound).
    if near.is_empty() || !rng.random_bool(MOVER_SHARE) || s.noise.localization == Localization::Odometry {
        return;
    }
    let fixed = ObstacleSet::new(&s.obstacles);
    let room = mover_room(s);
    let top = MOVER_SPEED_SHARE * s.robot.max_v;
    let start_clear = s.robot.radius + s.potential.d0 + 0.2;
    let wanted = rng.random_range(1..=3usize);
    let mut placed: Vec<((DVec2, f64), Motion)> = Vec::new();
    for _ in 0..60 {
        if placed.len() == wanted {
            break;
        }
        let size = rng.random_range(0.1..0.5);
        let centre = near[rng.random_range(0..near.len())]
            + DVec2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
        let kind = KINDS[rng.random_range(0..KINDS.len())];
        let motion = draw_motion(&mut rng, kind, top);
        let o = if rng.random_bool(0.5) {
            Obstacle::circle(centre.to_array(), size)
        } else {
            let k = rng.random_range(3..=6usize);
            let points = (0..k)
                .map(|j| {
                    let a = j as f64 * TAU / k as f64;
                    (centre + DVec2::from_angle(a) * size).to_array()
                })
                .collect();
            Obstacle::polygon(points)
        };
        let o = o.with_motion(Some(motion.clone()));
        let (c, r) = bounding_disc(&o);
        let at_start = c + motion.at(0.0).0;
        if starts.iter().any(|p| p.distance(at_start) - r < start_clear) {
            continue;
        }
        // (`near`'s points are 0.5 m apart: 0.25 m more reach covers the path between them.)
        let way = s.formation.a + s.robot.radius + s.formation.margin + 0.75;
        if longest_on_path(&near, (c, r, &motion), way, s.duration) > LONGEST_IN_THE_WAY {
            continue;
        }
        if room_everywhere(&fixed, &placed, (c, r, &motion), room, s.duration) {
            placed.push(((c, r), motion));
            s.obstacles.push(o);
        }
    }
}

/// Gives [`LIDAR_SHARE`] of the scenarios lidar sensing, all round (the guarantee's condition: a
/// robot that backs off sees what is behind it), its other settings drawn.
pub fn draw_sensing(s: &mut Scenario, seed: u64) {
    let mut rng = ChaCha12Rng::seed_from_u64(seed ^ SENSING_STREAM);
    if !rng.random_bool(LIDAR_SHARE) {
        return;
    }
    let l = &mut s.sensing.lidar;
    s.sensing.model = SensingModel::Lidar;
    l.beams = rng.random_range(180..=720);
    l.fov = TAU;
    l.max_range = rng.random_range(2.0..6.0);
    l.noise = rng.random_range(0.0..0.01);
    l.rate = rng.random_range(5.0..20.0);
}

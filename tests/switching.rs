//! The `predictive` switching rule against `off` on the turn study's cases, and the bound on how fast
//! what a follower tracks may move (a switch, a column blend and a size change never make it jump).

use vrcsim::sim::scenario::{FormationParams, LeaderParams, Scenario, Switching};
use vrcsim::sim::telemetry::{Summary, csv_header};
use vrcsim::sim::{Role, TARGET_SPEED_FACTOR, WAYPOINT_SPEED_FACTOR, World};
use vrcsim::study::turns::{REFORM_RESOLUTION_S, REFORM_SLACK, Side, TurnCase, TurnRun, run_case, run_case_with};

/// A case of the turn study with the leader's default corner radius (its corner on a 1 m arc).
fn case(angle_deg: f64, side: Side, followers: usize) -> TurnCase {
    TurnCase {
        angle_deg,
        side,
        followers,
        seed: 1,
        corner_radius_m: LeaderParams::default().corner_radius,
        frame_blend: FormationParams::default().frame_blend,
    }
}

/// The same with the formation's frame on the leader's heading (`formation.frame_blend = 0`).
fn unblended(angle_deg: f64, side: Side, followers: usize) -> TurnCase {
    TurnCase {
        frame_blend: 0.0,
        ..case(angle_deg, side, followers)
    }
}

/// The same at the paper's sharp corner, where the leader turns on the spot.
fn sharp(angle_deg: f64, side: Side, followers: usize) -> TurnCase {
    TurnCase {
        corner_radius_m: 0.0,
        ..case(angle_deg, side, followers)
    }
}

fn both(c: &TurnCase) -> (TurnRun, TurnRun) {
    let off = run_case(c, Switching::Off).unwrap();
    let predictive = run_case(c, Switching::Predictive).unwrap();
    (off, predictive)
}

fn reform(r: &TurnRun) -> f64 {
    r.turn
        .reform_s
        .unwrap_or_else(|| panic!("{:?} never re-formed", r.case))
}

/// Asserts that `pred` beats `off` as the targets at 150 deg and beyond ask: no collision, re-formed
/// sooner, on a shorter path, no closer.
fn assert_wins(off: &TurnRun, pred: &TurnRun, what: &str) {
    assert_eq!(pred.collisions, 0, "{what}");
    assert!(
        reform(pred) < reform(off),
        "{what}: {} against {}",
        reform(pred),
        reform(off)
    );
    assert!(pred.follower_path_m < off.follower_path_m, "{what}");
    assert!(pred.min_separation_m >= off.min_separation_m, "{what}");
}

/// `2 formation.margin` with the default margin.
fn two_margins() -> f64 {
    2.0 * vrcsim::sim::scenario::FormationParams::default().margin
}

#[test]
fn at_a_right_angle_predictive_is_no_slower_than_off_and_keeps_its_distance() {
    let cases = Side::BOTH
        .into_iter()
        .flat_map(|side| [2, 5].map(|n| [case(90.0, side, n), sharp(90.0, side, n)]))
        .flatten();
    for c in cases {
        let (side, n, radius) = (c.side, c.followers, c.corner_radius_m);
        let (off, pred) = both(&c);
        assert_eq!(pred.collisions, 0);
        assert!(
            reform(&pred) <= reform(&off) * (1.0 + REFORM_SLACK) + REFORM_RESOLUTION_S,
            "{side:?} {n} r {radius}: re-form {} against off {}",
            reform(&pred),
            reform(&off)
        );
        assert!(
            pred.min_separation_m >= two_margins(),
            "{side:?} {n} r {radius}: {}",
            pred.min_separation_m
        );
        assert!(
            pred.follower_path_m <= off.follower_path_m + 1e-9,
            "{side:?} {n} r {radius}: drives farther"
        );
        if n == 2 {
            // The mirror would lengthen the worst transfer: two followers keep their slots.
            assert_eq!(pred.switches, 0);
            assert!(pred.min_separation_m >= off.min_separation_m - 1e-9);
        }
    }
}

#[test]
fn at_a_sharp_150_degree_corner_two_followers_switch_re_form_faster_drive_less_and_keep_apart() {
    for side in Side::BOTH {
        let (off, pred) = both(&sharp(150.0, side, 2));
        assert_eq!(pred.switches, 1, "{side:?}");
        assert_wins(&off, &pred, &format!("{side:?}"));
    }
}

#[test]
fn at_150_degrees_five_followers_are_never_slower_nor_closer_than_2_margins() {
    for c in Side::BOTH
        .into_iter()
        .flat_map(|side| [case(150.0, side, 5), sharp(150.0, side, 5)])
    {
        let side = c.side;
        let (off, pred) = both(&c);
        assert_eq!(pred.collisions, 0);
        assert!(reform(&pred) <= reform(&off) * (1.0 + REFORM_SLACK) + REFORM_RESOLUTION_S);
        assert!(
            pred.min_separation_m >= two_margins(),
            "{side:?}: {}",
            pred.min_separation_m
        );
    }
}

#[test]
fn at_sharp_corners_past_135_degrees_predictive_switches_re_forms_faster_drives_less_and_keeps_apart() {
    for side in Side::BOTH {
        for (angle, n) in [(150.0, 2), (165.0, 2), (180.0, 2), (135.0, 5), (165.0, 5)] {
            let what = format!("{angle} deg {side:?} {n}");
            let (off, pred) = both(&sharp(angle, side, n));
            assert!(pred.switches >= 1, "{what}");
            assert_wins(&off, &pred, &what);
        }
    }
}

#[test]
fn at_a_sharp_hairpin_four_and_five_followers_switch_re_form_faster_drive_less_and_keep_apart() {
    // The formation after a hairpin has a slot beside the short stretch between its corners: a
    // follower waiting there stands where the leader drives by. With five followers every rollout that
    // wins has that follower yield to the leader (`switching::in_the_leaders_way`); with all of them
    // anticipating, the leader comes closer than the formation carried round.
    for n in [4, 5] {
        for side in Side::BOTH {
            for seed in 1..=3 {
                let c = TurnCase {
                    seed,
                    ..sharp(180.0, side, n)
                };
                let what = format!("hairpin, {n} followers, {side:?}, seed {seed}");
                let (off, pred) = both(&c);
                assert!(pred.switches >= 1, "{what}");
                assert_wins(&off, &pred, &what);
            }
        }
    }
}

#[test]
fn a_corner_on_an_arc_wider_than_the_formation_carries_it_round_with_no_switch() {
    for side in Side::BOTH {
        for (angle, n) in [(90.0, 2), (135.0, 3), (150.0, 5), (180.0, 2), (180.0, 5)] {
            let (off, pred) = both(&case(angle, side, n));
            let what = format!("{angle} deg {side:?} {n}");
            assert_eq!(pred.switches, 0, "{what}");
            // It keeps the assignment, so with the frame on the leader's heading it runs as `off`.
            let (_, unblended) = both(&unblended(angle, side, n));
            assert_eq!(
                (unblended.turn.reform_s, unblended.follower_path_m),
                (off.turn.reform_s, off.follower_path_m),
                "{what}"
            );
            assert_eq!(pred.collisions, 0, "{what}");
            // The formation never breaks: every follower stays within 0.35 m of its slot.
            assert!(pred.slot_error_max_m < 0.35, "{what}: {}", pred.slot_error_max_m);
            // At the sharp corner the same turn breaks it by metres.
            let (sharp_off, _) = both(&sharp(angle, side, n));
            assert!(
                sharp_off.slot_error_max_m > 1.0,
                "{what}: {}",
                sharp_off.slot_error_max_m
            );
        }
    }
}

#[test]
fn on_an_arc_predictive_s_frame_re_forms_sooner_with_smaller_slot_errors_and_no_closer() {
    // `formation.frame_blend` (docs/switching.md, "The frame on a rounded corner"): the frame turns
    // with the path's heading averaged 0.1 a either side of the leader, so the slots change direction
    // gradually where the arc starts and ends instead of at once.
    assert!(FormationParams::default().frame_blend > 0.0);
    for side in Side::BOTH {
        // Where `off`'s formation, carried round, leaves the tolerance at the arc's ends.
        for (angle, n) in [(135.0, 3), (150.0, 2), (150.0, 5), (165.0, 2), (165.0, 5)] {
            let (off, pred) = both(&case(angle, side, n));
            let what = format!("{angle} deg {side:?} {n}");
            assert_eq!(pred.switches, 0, "{what}");
            assert_wins(&off, &pred, &what);
            assert!(pred.slot_error_max_m < off.slot_error_max_m, "{what}");
        }
        // Where the frame's lead changes nothing that matters it is no slower and no closer.
        for (angle, n) in [(30.0, 2), (90.0, 5), (180.0, 3)] {
            let (off, pred) = both(&case(angle, side, n));
            let what = format!("{angle} deg {side:?} {n}");
            assert!(
                reform(&pred) <= reform(&off) * (1.0 + REFORM_SLACK) + REFORM_RESOLUTION_S,
                "{what}"
            );
            assert!(pred.min_separation_m >= off.min_separation_m, "{what}");
        }
    }
}

#[test]
fn an_arc_tighter_than_the_formation_carries_it_round_with_the_leader_slowed() {
    // A 165 deg corner: its arc ends 4 radii from the corner (`ARC_CUT_RADII`), so its radius is
    // 4 / tan(82.5 deg) = 0.53 m, less than the two followers' 0.87 m offset. The leader slows on it
    // until no slot outruns its follower, so keeping the slots still keeps the formation.
    for side in Side::BOTH {
        let c = case(165.0, side, 2);
        let (off, pred) = both(&c);
        assert_eq!(pred.switches, 0, "{side:?}");
        assert!(reform(&pred) <= reform(&off), "{side:?}");
        assert!(pred.follower_path_m <= off.follower_path_m, "{side:?}");
        assert!(pred.slot_error_max_m < 0.35, "{side:?}: {}", pred.slot_error_max_m);
        assert!(pred.min_separation_m >= two_margins(), "{side:?}");
        // The leader's mean speed along the arc is well below its cruise speed.
        let mut w = World::new(vrcsim::study::turns::turn_scenario(&c, Switching::Predictive).unwrap()).unwrap();
        let cruise = w.scenario.leader.speed;
        let mut on_arc: Option<(f64, f64)> = None;
        let mut last = (0.0, 0.0);
        while !w.finished() {
            w.step();
            let t = &w.teams[0];
            if t.path.curvature_at(t.s_projection) != 0.0 {
                on_arc.get_or_insert((w.time, t.s_projection));
                last = (w.time, t.s_projection);
            }
        }
        let (t0, s0) = on_arc.expect("the leader drives the arc");
        let mean = (last.1 - s0) / (last.0 - t0);
        assert!(
            mean > 0.0 && mean < 0.6 * cruise,
            "{side:?}: {mean} m/s against {cruise}"
        );
    }
}

#[test]
fn the_built_ins_track_waypoints_that_never_jump_with_headings_under_a_radian() {
    for name in ["paper-fig7", "paper-fig11", "paper-experiment", "u-turn", "narrow-gap"] {
        let mut w = World::new(Scenario::load(name).unwrap()).unwrap();
        w.run_to_end();
        let s = Summary::of(&w, 1.0);
        let jump = s.waypoint_jump_max_m.expect("formed, so measured");
        let heading = s.heading_error_max_rad.expect("formed, so measured");
        assert!(jump <= 0.02, "{name}: waypoint_jump_max_m {jump}");
        assert!(heading <= 1.0, "{name}: heading_error_max_rad {heading}");
        assert_eq!(s.collisions_robot_robot + s.collisions_robot_obstacle, 0, "{name}");
    }
}

/// Runs of sign reversals of a turn-rate command: a reversal counts where the command changes sign
/// beyond `band` (so dithering about zero reverses nothing), and reversals each within `spacing` s of
/// the one before make one run. `longest` is the longest run seen, as (reversals, seconds from its
/// first reversal to its last).
struct Reversals {
    band: f64,
    spacing: f64,
    sign: f64,
    last: f64,
    start: f64,
    count: usize,
    longest: (usize, f64),
}

impl Reversals {
    fn new(band: f64, spacing: f64) -> Self {
        Self {
            band,
            spacing,
            sign: 0.0,
            last: 0.0,
            start: 0.0,
            count: 0,
            longest: (0, 0.0),
        }
    }

    /// The command at time `t`, or `None` outside the stretch watched (which ends a run).
    fn observe(&mut self, t: f64, command: Option<f64>) {
        let Some(command) = command else {
            (self.sign, self.count) = (0.0, 0);
            return;
        };
        if command.abs() <= self.band {
            return;
        }
        let sign = command.signum();
        if self.sign != 0.0 && sign != self.sign {
            if self.count == 0 || t - self.last > self.spacing {
                (self.start, self.count) = (t, 0);
            }
            self.count += 1;
            self.last = t;
            let run = (self.count, t - self.start);
            if run.1 > self.longest.1 || (run.1 == self.longest.1 && run.0 > self.longest.0) {
                self.longest = run;
            }
        }
        self.sign = sign;
    }
}

/// What the omega_cmd check below calls a sustained oscillation: reversals at most 1 s apart (the
/// swing the issue measured reversed about once a second through the whole 14 s passage) that run on
/// for more than two of its periods.
const REVERSAL_SPACING_S: f64 = 1.0;
const SUSTAINED_S: f64 = 4.0;

#[test]
fn the_reversal_count_flags_a_sustained_swing_and_not_a_damped_correction() {
    let dt = 0.01;
    let run = |f: &dyn Fn(f64) -> f64| {
        let mut r = Reversals::new(0.3, REVERSAL_SPACING_S);
        for k in 0..1400 {
            let t = k as f64 * dt;
            r.observe(t, Some(f(t)));
        }
        r.longest
    };
    // About once a second (every 0.9 s) for 14 s, as in the gap before the fix.
    let sustained = run(&|t| 2.0 * (std::f64::consts::TAU * t / 1.8).sin());
    assert!(sustained.1 > SUSTAINED_S && sustained.0 >= 12, "{sustained:?}");
    // The same swing dying out within a period and a half.
    let damped = run(&|t| 2.0 * (std::f64::consts::TAU * t / 1.8).sin() * (-t / 0.8).exp());
    assert!(damped.1 <= SUSTAINED_S, "{damped:?}");
    // A run ends where the stretch watched ends.
    let mut r = Reversals::new(0.3, REVERSAL_SPACING_S);
    for k in 0..1400 {
        let t = k as f64 * dt;
        let watched = (k / 150) % 2 == 0;
        r.observe(t, watched.then(|| 2.0 * (std::f64::consts::TAU * t / 1.8).sin()));
    }
    assert!(r.longest.1 <= 1.5, "{:?}", r.longest);
}

#[test]
fn passing_a_gap_no_followers_turn_command_keeps_reversing() {
    // While a team is shrunk or in a column, each follower's omega_cmd may reverse where it follows
    // its slot round an obstacle or back in line (each such manoeuvre reverses it once or twice), but
    // reversals never follow each other for longer than `SUSTAINED_S`.
    for name in ["paper-fig7", "paper-fig11", "paper-experiment", "u-turn", "narrow-gap"] {
        let mut w = World::new(Scenario::load(name).unwrap()).unwrap();
        let band = 0.1 * w.scenario.robot.max_omega;
        let mut reversals: Vec<_> = w
            .robots
            .iter()
            .map(|_| Reversals::new(band, REVERSAL_SPACING_S))
            .collect();
        let mut passage = 0.0;
        while !w.finished() {
            w.step();
            let passing = !w.teams[0].at_full_size(w.scenario.formation.a);
            if passing {
                passage += w.dt();
            }
            for (r, rev) in w.robots.iter().zip(&mut reversals) {
                if r.role != Role::Leader {
                    rev.observe(w.time, passing.then_some(r.command.1));
                }
            }
        }
        let longest = reversals
            .iter()
            .map(|r| r.longest)
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        assert!(
            longest.1 <= SUSTAINED_S,
            "{name}: omega_cmd reversed {} times over {} s",
            longest.0,
            longest.1
        );
        if name != "u-turn" {
            assert!(passage > 5.0, "{name}: the team passes a constriction ({passage} s)");
        }
    }
}

#[test]
fn a_reference_heading_free_to_jump_or_free_to_reverse_behind_a_leader_turning_on_the_spot_breaks_the_heading_bound() {
    // What the bound depends on: without the rate bound the followers of `paper-experiment` face more
    // than a radian away from what they track, and so do those of `paper-fig11` behind a leader that
    // turns on the spot when their reference's turn rate may change at once.
    for (name, sets) in [
        ("paper-experiment", &["control.heading_rate=0"][..]),
        (
            "paper-fig11",
            &["leader.corner_radius=0", "control.heading_accel=0"][..],
        ),
    ] {
        let base = Scenario::load(name).unwrap();
        let sets: Vec<String> = sets.iter().map(|s| (*s).to_owned()).collect();
        let s = vrcsim::sim::scenario::apply_overrides(&base, &sets, name).unwrap();
        let mut w = World::new(s).unwrap();
        w.run_to_end();
        let heading = Summary::of(&w, 1.0).heading_error_max_rad.unwrap();
        assert!(heading > 1.0, "{name} {sets:?}: {heading}");
    }
}

#[test]
fn at_sharp_corners_the_reference_headings_bounded_acceleration_keeps_the_heading_error_under_a_radian() {
    // Where the leader turns on the spot, a follower's slot swings and swings back, and a reference
    // heading that reverses its turn at once leaves the follower, still turning the other way, more
    // than a radian behind (`control.heading_accel = 0`); with the default bound on the rate's change
    // it stays within one, with no collision.
    for (angle, side, n, seed) in [
        (30.0, Side::Left, 3, 1),
        (135.0, Side::Right, 4, 1),
        (150.0, Side::Right, 5, 1),
        (165.0, Side::Left, 5, 2),
    ] {
        let c = TurnCase {
            seed,
            ..sharp(angle, side, n)
        };
        let free = run_case_with(&c, Switching::Predictive, &["control.heading_accel=0".to_owned()]).unwrap();
        let bounded = run_case(&c, Switching::Predictive).unwrap();
        let what = format!("{angle} deg {side:?}, {n} followers, seed {seed}");
        assert!(
            free.heading_error_max_rad > 1.3,
            "{what}: {}",
            free.heading_error_max_rad
        );
        assert!(
            bounded.heading_error_max_rad < 1.0,
            "{what}: {}",
            bounded.heading_error_max_rad
        );
        assert_eq!(bounded.collisions, 0, "{what}");
        assert!(bounded.turn.reform_s.is_some(), "{what}: never re-formed");
    }
}

/// Steps `w` to its end; fails the first time a follower's target or any robot's safe waypoint moves
/// farther in one step than its bound. Returns (switches seen, largest column blend seen).
fn assert_continuous(mut w: World) -> (usize, f64) {
    let dt = w.dt();
    let max_v = w.scenario.robot.max_v;
    let target_bound = TARGET_SPEED_FACTOR * max_v * dt + 1e-12;
    let waypoint_bound = WAYPOINT_SPEED_FACTOR * max_v * dt + 1e-12;
    let mut column: f64 = 0.0;
    let mut targets: Vec<_> = w.robots.iter().map(|r| r.target).collect();
    let mut step = 0;
    while !w.finished() {
        w.step();
        step += 1;
        for (i, r) in w.robots.iter().enumerate() {
            if step > 1 && r.role != Role::Leader {
                let moved = r.target.distance(targets[i]);
                assert!(
                    moved <= target_bound,
                    "{}: robot {i}'s target moved {moved} m at t = {}",
                    w.scenario.name,
                    w.time
                );
            }
            assert!(
                r.waypoint_step <= waypoint_bound,
                "{}: robot {i}'s waypoint moved {} m at t = {}",
                w.scenario.name,
                r.waypoint_step,
                w.time
            );
            targets[i] = r.target;
        }
        column = column.max(w.teams[0].column_blend);
    }
    (w.switch_events.len(), column)
}

#[test]
fn targets_and_waypoints_never_jump_at_a_switch_or_a_column_blend() {
    // A sharp turn the rule switches at.
    let s = vrcsim::study::turns::turn_scenario(&sharp(165.0, Side::Left, 2), Switching::Predictive).unwrap();
    let (switches, _) = assert_continuous(World::new(s).unwrap());
    assert!(switches >= 1, "the turn must switch for the check to mean anything");
    // The paper's literal rule switches by a jump of the slots: the target still glides.
    let mut s = Scenario::load("u-turn").unwrap();
    s.formation.switching = Switching::Paper;
    let (switches, _) = assert_continuous(World::new(s).unwrap());
    assert!(switches >= 1);
    // A gap only a column passes, and the shrinking and growing around it.
    let (_, column) = assert_continuous(World::new(Scenario::load("narrow-gap").unwrap()).unwrap());
    assert!(column > 0.99, "narrow-gap must blend into a column");
}

#[test]
fn the_summary_reports_the_smoothness_keys_and_the_csv_each_step_of_the_waypoint() {
    let mut w = World::new(Scenario::load("paper-fig11").unwrap()).unwrap();
    w.run_to_end();
    let s = Summary::of(&w, 1.0);
    let jump = s.waypoint_jump_max_m.expect("formed, so measured");
    let heading = s.heading_error_max_rad.expect("formed, so measured");
    assert!(jump > 0.0 && jump <= 0.02, "{jump}");
    assert!(heading.is_finite() && heading > 0.0 && heading <= std::f64::consts::PI + 1e-9);
    let json = serde_json::to_value(&s).unwrap();
    assert!(json.get("waypoint_jump_max_m").is_some() && json.get("heading_error_max_rad").is_some());
    assert!(csv_header(&w).contains(",r1_waypoint_step,"));
}

#[test]
fn paper_experiment_with_the_turn_is_collision_free_and_keeps_30_cm() {
    let mut w = World::new(Scenario::load("paper-experiment").unwrap()).unwrap();
    w.run_to_end();
    let s = Summary::of(&w, 1.0);
    assert!(s.reached_goal, "{s:?}");
    assert_eq!(s.collisions_robot_robot + s.collisions_robot_obstacle, 0);
    assert!(s.min_separation_m.unwrap() >= 0.3, "{:?}", s.min_separation_m);
    // It is the paper's experiment: shrunk to 0.55 m in the gap and restored.
    assert!((s.a_min_reached_m - 0.55).abs() < 1e-3 && (s.a_final_m - 1.0).abs() < 1e-9);
}

#[test]
fn a_large_formations_frame_turns_no_later_than_the_leaders_heading_allows() {
    // At a = 2 one follower stands 4 m behind the leader: a frame averaged over 0.1 a either side
    // would trail the leader's heading at an arc's end by enough to carry that slot out of the formed
    // tolerance. The reach is bounded (`formation::frame_reach`), and predictive re-forms no later than
    // off and holds its slots closer, with one follower and with three.
    let sets = ["formation.a=2".to_owned()];
    for (angle, n, side) in [(90.0, 1, Side::Left), (150.0, 1, Side::Right), (90.0, 3, Side::Right)] {
        let c = case(angle, side, n);
        let off = run_case_with(&c, Switching::Off, &sets).unwrap();
        let predictive = run_case_with(&c, Switching::Predictive, &sets).unwrap();
        assert!(
            reform(&predictive) <= reform(&off) + 1e-9,
            "{angle} deg, {n}: {} s against {} s",
            reform(&predictive),
            reform(&off)
        );
        assert!(
            predictive.slot_error_max_m < off.slot_error_max_m,
            "{angle} deg, {n}: {} m against {} m",
            predictive.slot_error_max_m,
            off.slot_error_max_m
        );
        assert!(predictive.min_separation_m >= off.min_separation_m, "{angle} deg, {n}");
    }
}

#[test]
fn a_planned_turn_ends_when_another_rule_is_tuned_in_or_the_goal_moves() {
    let s = vrcsim::study::turns::turn_scenario(&sharp(165.0, Side::Left, 2), Switching::Predictive).unwrap();
    let start = World::new(s.clone()).unwrap();
    let mut w = start.clone();
    while !w.teams[0].assignment.anticipating() {
        assert!(!w.finished(), "the turn is never anticipated");
        w.step();
    }
    // Tuned to `off` in the middle of the turn: the followers aim at their slots again.
    let mut w_off = w.clone();
    let mut tuned = s.clone();
    tuned.formation.switching = Switching::Off;
    w_off.retune(&tuned).unwrap();
    w_off.step();
    assert!(!w_off.teams[0].assignment.anticipating());
    assert_eq!(w_off.teams[0].assignment.plan, None);
    // The goal dragged while the turn is anticipated: the plan, made for the old path, is dropped.
    let mut w_goal = w.clone();
    w_goal.set_goal(0, vrcsim::sim::DVec2::new(20.0, 0.0)).unwrap();
    assert_eq!(w_goal.teams[0].assignment.plan, None);
    w_goal.run_to_end();
    assert_eq!(
        w_goal.stats.collisions_robot_robot + w_goal.stats.collisions_robot_obstacle,
        0
    );
}

#[test]
fn retuning_the_corner_radius_rebuilds_the_path_where_the_leader_is() {
    let mut w = World::new(Scenario::load("paper-fig7").unwrap()).unwrap();
    let arcs = w.teams[0].path.points.len();
    while w.time < 5.0 {
        w.step();
    }
    let before = w.teams[0].path.point_at(w.teams[0].s_projection);
    let mut sharp = w.scenario.clone();
    sharp.leader.corner_radius = 0.0;
    w.retune(&sharp).unwrap();
    let t = &w.teams[0];
    let spec = &w.scenario.teams[0];
    let start = vrcsim::sim::DVec2::new(spec.leader[0], spec.leader[1]);
    assert_eq!(
        t.path.points,
        vrcsim::sim::leader::Path::new(start, &spec.path).points,
        "sharp corners"
    );
    assert!(t.path.points.len() < arcs);
    assert!(
        t.path.point_at(t.s_projection).distance(before) < 0.05,
        "progress carried over"
    );
    w.run_to_end();
    let s = Summary::of(&w, 1.0);
    assert!(
        s.reached_goal && s.collisions_robot_robot + s.collisions_robot_obstacle == 0,
        "{s:?}"
    );
}

#[test]
fn re_forming_counts_the_last_hold_so_a_later_switch_that_breaks_the_formation_shows() {
    use vrcsim::report::{REFORM_HOLD_S, TURN_ONSET_RAD, record_builtin};
    use vrcsim::sim::robot::wrap;
    // On paper-fig7's arc the formation holds its slots through the turn, then the paper's literal
    // rule mirrors the assignment at the end of the arc and sends both followers across.
    let off = record_builtin("paper-fig7", &["formation.switching=off"], "off").unwrap();
    let paper = record_builtin("paper-fig7", &["formation.switching=paper"], "paper").unwrap();
    assert_eq!(paper.summary.switch_events, 1);
    let (t_off, t_paper) = (off.reform_time().unwrap(), paper.reform_time().unwrap());
    assert!(t_paper > t_off + 3.0, "paper {t_paper} s against off {t_off} s");
    // From the re-forming to the end of the turn's window every follower stays within tolerance.
    for rec in [&off, &paper] {
        let phi0 = rec.samples[0].phi;
        let onset = rec
            .samples
            .iter()
            .position(|s| wrap(s.phi - phi0).abs() >= TURN_ONSET_RAD)
            .unwrap();
        let t0 = rec.samples[onset].time;
        let window = rec.turn_window(onset);
        let tol = rec.world.scenario.formation.formed_tolerance;
        let since = t0 + rec.reform_time().unwrap();
        assert!(window.last().unwrap().time - since >= REFORM_HOLD_S - 1e-9);
        assert!(
            window
                .iter()
                .filter(|s| s.time >= since)
                .all(|s| s.robots.iter().all(|r| r.slot_error < tol))
        );
        // ... and the sample before it, if the window has one, is outside (the earliest such start).
        if let Some(before) = window.iter().rev().find(|s| s.time < since - 1e-9) {
            assert!(before.robots.iter().any(|r| r.slot_error >= tol), "{}", rec.label);
        }
    }
}

/// A seeded random path of `corners` corners after a straight start along +x: each corner turns by
/// 30-170 deg to either side, each stretch 2.5-8 m (what the turn study's single corner does not
/// cover: corners in a row, in either direction, some closer together than the formation is long).
fn random_path(rng: &mut impl rand::Rng, corners: usize) -> Vec<[f64; 2]> {
    let mut p = glam::DVec2::new(rng.random_range(4.0..7.0), 0.0);
    let mut heading = 0.0f64;
    let mut path = vec![[p.x, p.y]];
    for _ in 0..corners {
        let turn = rng.random_range(30.0f64..170.0).to_radians();
        heading += if rng.random_bool(0.5) { turn } else { -turn };
        p += rng.random_range(2.5..8.0) * glam::DVec2::from_angle(heading);
        path.push([p.x, p.y]);
    }
    path
}

/// The turn study's formed team of `followers` on `path` (corners on arcs of `corner_radius_m`), run
/// to its goal with `mode`.
fn run_path(followers: usize, corner_radius_m: f64, path: &[[f64; 2]], mode: Switching) -> Summary {
    let c = TurnCase {
        corner_radius_m,
        ..case(90.0, Side::Left, followers)
    };
    let mut s = vrcsim::study::turns::turn_scenario(&c, mode).unwrap();
    s.duration = 300.0;
    s.teams[0].path = path.to_vec();
    let mut w = World::new(s).unwrap();
    w.run_to_end();
    Summary::of(&w, 1.0)
}

/// A sharp 160 deg corner 5.2 m after a sharp 95 deg one, with six followers: tracking their slots
/// they do not re-form within the rollouts' horizon after it, so a switch that re-forms may drive
/// farther over the horizon (`rollout::Outcome::beats`). The team switches at both corners, arrives
/// sooner and keeps farther apart than `off`; a rule that takes only switches that drive no farther
/// keeps the slots at the second corner and comes closer than `off` there.
#[test]
fn at_a_second_sharp_corner_soon_after_the_first_a_switch_re_forms_where_tracking_never_does() {
    let path = [[6.468, 0.0], [5.998, -5.222], [8.603, 0.172]];
    let off = run_path(6, 0.0, &path, Switching::Off);
    let pred = run_path(6, 0.0, &path, Switching::Predictive);
    assert!(pred.reached_goal && off.reached_goal);
    assert_eq!(pred.collisions_robot_robot, 0);
    assert!(pred.switch_events >= 2, "{} switches", pred.switch_events);
    assert!(
        pred.sim_time_s < off.sim_time_s,
        "{} s against {} s",
        pred.sim_time_s,
        off.sim_time_s
    );
    let (p, o) = (pred.min_separation_m.unwrap(), off.min_separation_m.unwrap());
    assert!(p > o, "{p} m against {o} m");
}

/// Seeded random paths of 2-4 corners for 1-8 followers, each at sharp corners and on 1 m arcs:
/// `predictive` never collides, always arrives, keeps `2 x margin` between robots, reaches the goal no
/// more than 5 % after `off` (the targets' slack on re-forming), and on average keeps the team farther
/// apart than `off` and arrives sooner at sharp corners (on arcs nothing switches, and it arrives with
/// `off`). Run by run it is not always the farther apart: two corners in a row start the second from
/// a different state; `-- --nocapture` prints each run.
#[test]
fn on_random_paths_of_several_corners_predictive_arrives_sooner_and_keeps_apart_on_average() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(2026);
    for corner_radius_m in [0.0, 1.0] {
        let mut sums = [0.0; 4];
        for followers in 1..=8 {
            let corners = rng.random_range(2..=4);
            let path = random_path(&mut rng, corners);
            let run = |mode| run_path(followers, corner_radius_m, &path, mode);
            let (off, pred) = (run(Switching::Off), run(Switching::Predictive));
            let what = format!("{followers} followers, corner radius {corner_radius_m}, path {path:?}");
            assert!(off.reached_goal && pred.reached_goal, "{what}");
            assert_eq!(pred.collisions_robot_robot, 0, "{what}");
            let (p, o) = (pred.min_separation_m.unwrap(), off.min_separation_m.unwrap());
            let (tp, to) = (pred.sim_time_s, off.sim_time_s);
            assert!(p >= two_margins(), "{what}: predictive came to {p} m");
            assert!(
                tp <= to * (1.0 + REFORM_SLACK),
                "{what}: predictive reached the goal at {tp} s against {to} s"
            );
            let switches = pred.switch_events;
            eprint!("{what}: at the goal {tp:.2} s against {to:.2} s, ");
            eprintln!("closest {p:.3} m against {o:.3} m, {switches} switches");
            for (sum, x) in sums.iter_mut().zip([tp, to, p, o]) {
                *sum += x;
            }
        }
        let [tp, to, sp, so] = sums.map(|x| x / 8.0);
        eprint!("corner radius {corner_radius_m}: mean at the goal {tp:.2} s against {to:.2} s, ");
        eprintln!("closest {sp:.3} m against {so:.3} m");
        let sooner = if corner_radius_m == 0.0 { tp < to } else { tp <= to };
        assert!(
            sooner && sp > so,
            "corner radius {corner_radius_m}: {tp} s / {sp} m against {to} s / {so} m"
        );
    }
}

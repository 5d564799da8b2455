//! Robustness of the simulation core over random scenarios: a seeded generator of valid
//! scenarios, property tests over them (no panic, everything finite, speed limits, bounded estimates),
//! the collision-free claim measured over many scenarios, and a soak of `u-turn` driven back and forth.
//!
//! Sizes: `VRCSIM_SAFETY_SCENARIOS` (default 20) scenarios in the safety run and
//! `VRCSIM_SOAK_SECONDS` (default 600) of simulated time in the soak. `.ci/run` runs the same safety check
//! over 2000 scenarios from a release build (`vrcsim safety`); docs/ROBUSTNESS.md has the full-length
//! numbers.

use proptest::prelude::*;
use vrcsim::sim::random::{PlantDraw, SafetyTally, Spread, random_scenario};
use vrcsim::sim::scenario::{ControlLevel, Scenario};
use vrcsim::sim::telemetry::{Summary, csv_header, csv_row};
use vrcsim::sim::{DVec2, World};

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Bound on how far robot `i` may move in one step: its speed limit scaled by how much faster the true
/// wheels may turn the plant than the nominal model says (wheel radius scale times the kinematic
/// estimate's upper bound over nominal), plus six sigma of wheel slip.
fn step_bound(s: &Scenario) -> f64 {
    let model = s.plant.wheel_radius_scale * (1.0 + s.control.estimate_bound);
    let slip = s.noise.wheel_mean.abs() + 6.0 * s.noise.wheel_sigma;
    (s.robot.max_v * model.max(1.0) + slip) * s.dt * 1.001 + 1e-12
}

/// Runs a world to its end (at most `max_steps`), checking every step: finite state and telemetry, per-step
/// motion within the speed limit (kinematic and adaptive levels: wheels follow commands), bounded estimates.
fn run_checked(s: Scenario, max_steps: u64) -> Result<World, TestCaseError> {
    let bound = step_bound(&s);
    let level = s.control.level;
    let mut w = World::new(s).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let header_fields = csv_header(&w).split(',').count();
    let mut row = String::new();
    while !w.finished() && w.steps < max_steps {
        let before: Vec<DVec2> = w.robots.iter().map(|r| r.pose.pos()).collect();
        w.step();
        for (i, r) in w.robots.iter().enumerate() {
            let state = [
                r.pose.x,
                r.pose.y,
                r.pose.theta,
                r.estimate.x,
                r.estimate.y,
                r.estimate.theta,
                r.v,
                r.omega,
                r.wheels[0],
                r.wheels[1],
                r.torque[0],
                r.torque[1],
                r.waypoint.x,
                r.waypoint.y,
                r.target.x,
                r.target.y,
            ];
            prop_assert!(
                state.iter().all(|x| x.is_finite()),
                "robot {i} at t={}: {state:?}",
                w.time
            );
            let k = r.kinematic;
            prop_assert!(
                (k.a1_bounds.0..=k.a1_bounds.1).contains(&k.a1) && (k.a2_bounds.0..=k.a2_bounds.1).contains(&k.a2),
                "robot {i}: kinematic estimates {k:?} outside their projection interval"
            );
            let p = r.torque_layer.p_hat;
            prop_assert!(p.iter().all(|x| x.is_finite()), "robot {i}: torque estimates {p:?}");
            if level != ControlLevel::Dynamic {
                let moved = r.pose.pos().distance(before[i]);
                prop_assert!(
                    moved <= bound,
                    "robot {i} moved {moved} m in one step at t={}, bound {bound}",
                    w.time
                );
            }
        }
        for t in &w.teams {
            prop_assert!(
                t.a.is_finite() && t.a > 0.0 && t.vrc.is_finite(),
                "team a={} vrc={}",
                t.a,
                t.vrc
            );
        }
        row.clear();
        csv_row(&w, &mut row);
        let fields: Vec<&str> = row.trim_end().split(',').collect();
        prop_assert_eq!(fields.len(), header_fields);
        for f in fields {
            prop_assert!(
                !f.contains("NaN") && !f.contains("inf"),
                "telemetry field `{}` not finite at t={}",
                f,
                w.time
            );
        }
    }
    let summary = serde_json::to_value(Summary::of(&w, 0.0)).expect("a summary serialises");
    check_finite_json(&summary)?;
    Ok(w)
}

/// Every number in a JSON value is finite (serde_json writes non-finite floats as null, so a null where a
/// number belongs is caught by the summary's own Option types; here we check the numbers present).
fn check_finite_json(v: &serde_json::Value) -> Result<(), TestCaseError> {
    match v {
        serde_json::Value::Number(n) => {
            prop_assert!(n.as_f64().is_some_and(f64::is_finite), "summary number {n}");
        }
        serde_json::Value::Array(a) => a.iter().try_for_each(check_finite_json)?,
        serde_json::Value::Object(o) => o.values().try_for_each(check_finite_json)?,
        _ => {}
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: env_usize("VRCSIM_PROPTEST_CASES", 24) as u32,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Gains, noise and plant mismatch over their documented ranges: no panic, everything finite,
    /// speed limits kept, estimates inside their projection intervals.
    #[test]
    fn random_scenarios_stay_finite_and_within_limits(seed in any::<u64>(), wide in any::<bool>()) {
        let s = random_scenario(seed, if wide { Spread::Wide } else { Spread::Safe });
        run_checked(s, 1500)?;
    }
}

#[test]
fn no_collisions_over_random_scenarios() {
    let count = env_usize("VRCSIM_SAFETY_SCENARIOS", 20) as u64;
    let started = std::time::Instant::now();
    let t = SafetyTally::run(0..count, PlantDraw::Drawn, None);
    println!("{} in {:.1} s", t.report(), started.elapsed().as_secs_f64());
    assert!(t.is_safe(), "{}", t.report());
}

#[test]
fn generator_is_deterministic_and_varied() {
    let a = random_scenario(7, Spread::Safe);
    assert_eq!(a, random_scenario(7, Spread::Safe));
    let followers: std::collections::BTreeSet<usize> = (0..200)
        .map(|s| random_scenario(s, Spread::Safe).teams[0].followers.len())
        .collect();
    assert_eq!(followers, (1..=8).collect(), "1 to 8 followers");
    let with_obstacles = (0..50)
        .filter(|&s| random_scenario(s, Spread::Safe).obstacles.len() >= 2)
        .count();
    assert!(with_obstacles >= 45, "obstacle fields: {with_obstacles} of 50");
}

#[test]
fn the_generator_ends_where_goals_cannot_be_kept_off_other_paths() {
    // The wide spread's d0 reaches 10 m, and a goal that far from every other team's path may not
    // exist: the generator gives the requirement up rather than draw forever. Its goals are kept apart
    // in the safe spread, where 2000 seeds are drawn in CI.
    let teams: usize = (0..300).map(|s| random_scenario(s, Spread::Wide).teams.len()).sum();
    assert!(teams > 300, "{teams} teams in 300 wide scenarios");
    let far = (0..300)
        .map(|s| random_scenario(s, Spread::Wide))
        .filter(|s| s.teams.len() > 1 && s.potential.d0 > 5.0)
        .count();
    assert!(far > 10, "{far} wide scenarios with several teams and d0 > 5 m");
}

/// Resident memory of this process now and at its peak, kB (Linux; 0 elsewhere).
fn rss_kb() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

/// `u-turn` driven back and forth: its path out, then back to the start, again and again, for
/// `seconds` of simulated time (one cycle is about 145 s at the leader's 0.3 m/s).
fn soak_scenario(seconds: f64) -> Scenario {
    let mut s = Scenario::load("u-turn").expect("u-turn is a built-in");
    let start = [s.teams[0].leader[0], s.teams[0].leader[1]];
    let out = s.teams[0].path.clone();
    let mut back: Vec<[f64; 2]> = out.iter().rev().skip(1).copied().collect();
    back.push(start);
    let cycles = (seconds / 100.0).ceil() as usize + 1;
    s.teams[0].path = (0..cycles)
        .flat_map(|_| out.iter().chain(back.iter()).copied())
        .collect();
    s.duration = seconds;
    s.name = "u-turn-soak".to_owned();
    s
}

#[test]
fn soak_u_turn_back_and_forth_stays_finite_bounded_and_formed() {
    let seconds = env_usize("VRCSIM_SOAK_SECONDS", 600) as f64;
    let mut w = World::new(soak_scenario(seconds)).expect("the soak scenario validates");
    let started = std::time::Instant::now();
    let quarter = (seconds / 4.0 / w.dt()) as u64;
    let mut rss_quarter = 0;
    // Worst slot error the controllers see, per cycle-length window: it must not grow over the run.
    let window = (150.0 / w.dt()) as u64;
    let mut windows: Vec<f64> = vec![0.0];
    while !w.finished() {
        w.step();
        if w.steps == quarter {
            rss_quarter = rss_kb().0;
        }
        if w.steps.is_multiple_of(window) {
            windows.push(0.0);
        }
        let worst = w.robots.iter().map(|r| r.slot_error_seen).fold(0.0, f64::max);
        let last = windows.last_mut().expect("one window at least");
        *last = last.max(worst);
        assert!(
            w.robots
                .iter()
                .all(|r| r.pose.pos().is_finite() && r.estimate.pos().is_finite() && r.v.is_finite()),
            "non-finite state at t={}",
            w.time
        );
    }
    let (rss_end, peak) = rss_kb();
    let st = &w.stats;
    let rms = (st.formation_error_sq_sum / st.formation_error_samples.max(1) as f64).sqrt();
    let drift = w
        .robots
        .iter()
        .map(|r| r.pose.pos().distance(r.estimate.pos()))
        .fold(0.0, f64::max);
    println!(
        "soak: {seconds} s simulated ({} steps) in {:.1} s; stop {:?}; collisions {} / {}; formation error \
         (true) rms {rms:.3} m, max {:.3} m; worst seen slot error per 150 s window {:?}; odometry drift at \
         the end {drift:.3} m; RSS {rss_quarter} kB at a quarter, {rss_end} kB at the end, peak {peak} kB; \
         {} switch events",
        w.steps,
        started.elapsed().as_secs_f64(),
        w.stop,
        st.collisions_robot_robot,
        st.collisions_robot_obstacle,
        st.formation_error_max,
        windows
            .iter()
            .map(|x| (x * 1000.0).round() / 1000.0)
            .collect::<Vec<_>>(),
        w.switch_events.len()
    );
    assert_eq!(
        w.stop.as_ref().map(|r| r.code()),
        Some("duration"),
        "the path outlasts the soak"
    );
    assert_eq!(st.collisions_robot_robot + st.collisions_robot_obstacle, 0);
    // Memory: trails are capped, nothing else grows per step; allow 4 MB of allocator noise.
    assert!(
        rss_end <= rss_quarter + 4096,
        "RSS grew from {rss_quarter} kB to {rss_end} kB"
    );
    // Formation error the controllers can correct stays within what the first cycle needed.
    let first = windows[0];
    let worst_later = windows[1..].iter().copied().fold(0.0, f64::max);
    assert!(
        worst_later <= first + 0.25,
        "seen slot error grew: first window {first:.3} m, later {worst_later:.3} m"
    );
    assert!(w.robots.iter().all(|r| r.trail.len() <= vrcsim::sim::TRAIL_LENGTH));
}

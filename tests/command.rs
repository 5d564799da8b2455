//! A caller's own command for a robot (`World::set_command`), the extension point the Python bindings
//! build on: it goes through the robot's limits, the speed governor (unless bypassed), the plant and
//! the measurement like any command.

use vrcsim::sim::{Scenario, World};

/// A leader at the origin heading +x with one follower behind it, a disc 3 m ahead (its path leads
/// north, away from it), at the kinematic level on ground truth with no wheel slip.
fn world() -> World {
    let text = r#"
        name = "command"
        duration = 60
        [control]
        level = "kinematic"
        [noise]
        localization = "ground_truth"
        wheel_mean = 0.0
        wheel_sigma = 0.0
        [[teams]]
        leader = [0.0, 0.0, 0.0]
        followers = [[-1.5, 0.0, 0.0]]
        path = [[0.0, 6.0]]
        [[obstacles]]
        shape = "circle"
        center = [3.0, 0.0]
        radius = 0.5
    "#;
    World::new(Scenario::from_toml(text, "command.toml").unwrap()).unwrap()
}

#[test]
fn a_callers_command_drives_the_robot_within_its_limits() {
    let mut w = world();
    let (accel, dt) = (w.scenario.robot.max_accel, w.dt());
    for _ in 0..200 {
        w.set_command(0, 0.3, 0.0, true).unwrap();
        w.step();
    }
    let p = w.robots[0].pose;
    // 2 s at 0.3 m/s, less what the acceleration limit's ramp to it loses (0.3^2 / (2 max_accel)).
    let expected = 0.3 * 200.0 * dt - 0.3 * 0.3 / (2.0 * accel);
    assert!((p.x - expected).abs() < 0.01, "x = {} against {expected}", p.x);
    assert!(p.y.abs() < 1e-9 && p.theta.abs() < 1e-9, "{p:?}");
    assert_eq!(w.robots[0].command, (0.3, 0.0));
    // A command beyond the robot's speed limit is saturated like the tracking law's.
    w.set_command(0, 50.0, 0.0, true).unwrap();
    w.step();
    assert!(w.robots[0].command.0 <= w.scenario.robot.max_v);
    // Without a command the tracking law steers again: the leader turns toward its path north.
    for _ in 0..100 {
        w.step();
    }
    assert!(w.robots[0].pose.theta > 0.5, "{:?}", w.robots[0].pose);
}

#[test]
fn the_governor_stops_a_commanded_robot_short_of_an_obstacle_unless_bypassed() {
    for governed in [true, false] {
        let mut w = world();
        for _ in 0..1000 {
            w.set_command(0, 0.5, 0.0, governed).unwrap();
            w.step();
        }
        let contacts = w.stats.collisions_robot_obstacle;
        if governed {
            assert_eq!(contacts, 0, "governed: {} m clearance", w.stats.min_clearance);
            assert!(w.stats.min_clearance > 0.0, "{}", w.stats.min_clearance);
        } else {
            assert!(contacts > 0, "ungoverned: closest {} m", w.stats.min_clearance);
        }
    }
}

#[test]
fn a_command_for_no_robot_or_not_a_number_is_refused() {
    let mut w = world();
    let e = w.set_command(7, 0.1, 0.0, true).unwrap_err().to_string();
    assert!(
        e.contains("robot 7 does not exist") && e.contains("robots 0 to 1"),
        "{e}"
    );
    let e = w.set_command(0, f64::NAN, 0.0, true).unwrap_err().to_string();
    assert!(e.contains("`v`") && e.contains("not a finite number"), "{e}");
    let e = w.set_command(0, 0.0, f64::INFINITY, true).unwrap_err().to_string();
    assert!(e.contains("`omega`"), "{e}");
    assert!(w.robots.iter().all(|r| r.command_override.is_none()));
}

#[test]
fn a_residual_adds_to_the_tracking_controllers_command() {
    // A zero residual leaves every step exactly as vrcsim's own controller drives it.
    let run = |residual: Option<(f64, f64)>| {
        let mut w = World::new(Scenario::load("paper-fig11").expect("a built-in")).expect("valid");
        for _ in 0..1500 {
            if let Some((dv, domega)) = residual {
                w.add_command(1, dv, domega).expect("robot 1 exists");
            }
            w.step();
        }
        w
    };
    let plain = run(None);
    let zero = run(Some((0.0, 0.0)));
    assert_eq!(plain.robots[1].pose, zero.robots[1].pose);
    assert_eq!(plain.robots[2].pose, zero.robots[2].pose);
    // A turn added every step turns follower 1 away from where its controller alone takes it, and
    // its own controller keeps correcting: it does not spin as a bare command would.
    let nudged = run(Some((0.0, 0.3)));
    let d = nudged.robots[1].pose.pos().distance(plain.robots[1].pose.pos());
    assert!(d > 0.01, "the residual moved follower 1 by {d} m");
    assert!(
        nudged.robots[1].slot_error < 1.0,
        "and it stays near its slot ({} m)",
        nudged.robots[1].slot_error
    );
    let mut w = world();
    assert!(w.add_command(9, 0.0, 0.0).is_err());
    assert!(w.add_command(1, f64::NAN, 0.0).is_err());
}

//! Richer worlds: obstacles that move, and robots that sense by lidar instead of knowing the map.

use vrcsim::sim::obstacles::{Motion, Obstacle};
use vrcsim::sim::scenario::{Scenario, SensingModel, apply_overrides};
use vrcsim::sim::{DVec2, World};

/// A team driving 14 m along the x axis with `obstacles`, nothing else in its way.
fn straight_run(obstacles: Vec<Obstacle>) -> Scenario {
    let mut s = Scenario::from_toml(
        r#"
        name = "crossing"
        duration = 150
        [[teams]]
        leader = [0.0, 0.0, 0.0]
        followers = [[-1.5, 0.87, 0.0], [-1.5, -0.87, 0.0]]
        path = [[14.0, 0.0]]
        "#,
        "test",
    )
    .expect("parses");
    s.obstacles = obstacles;
    s.validate("test").expect("valid");
    s
}

/// The run to its end, with the least clearance between any robot and obstacle `k` over it.
fn run_watching(s: Scenario, k: usize) -> (World, f64, bool) {
    let mut w = World::new(s).expect("builds");
    let radius = w.scenario.robot.radius;
    let (mut least, mut waited) = (f64::INFINITY, false);
    while !w.finished() {
        w.step();
        waited |= w.teams[0].moving.wait_at.is_some();
        for r in &w.robots {
            let d = w.obstacles.closest_of(k, r.pose.pos()).signed_distance - radius;
            least = least.min(d);
        }
    }
    (w, least, waited)
}

#[test]
fn a_disc_crossing_the_formations_path_is_avoided() {
    // A disc drives down across the path at x = 7, timed to be there when the leader (0.3 m/s) is:
    // the leader waits for it, and no robot touches it.
    let crossing = Obstacle::circle([7.0, 5.5], 0.4).with_motion(Some(Motion::Velocity { velocity: [0.0, -0.24] }));
    let s = straight_run(vec![crossing]);
    // Where it would be without any avoidance: on the path when the leader gets to x = 7.
    let (w, least, waited) = run_watching(s, 0);
    assert!(w.teams[0].arrived_at.is_some(), "{:?}", w.stop);
    assert_eq!(w.stats.collisions_robot_obstacle, 0);
    assert_eq!(w.stats.collisions_robot_robot, 0);
    assert!(least > 0.0, "closest approach to the moving disc: {least} m");
    assert!(waited, "the leader waits for the disc to pass its path");
    // And it did cross where the team was going: it ends up well below the path.
    let (c, _) = w.obstacles.shapes[0].circle().expect("a disc");
    assert!(c.y < -5.0, "the disc went on: {c}");
}

#[test]
fn a_box_swinging_across_the_path_is_avoided_at_every_phase() {
    for phase in [0.0, 1.0, 2.0, 3.0, 4.0, 5.0] {
        let swing = Obstacle::polygon(vec![[6.6, -0.4], [7.4, -0.4], [7.4, 0.4], [6.6, 0.4]]).with_motion(Some(
            Motion::Oscillate {
                amplitude: [0.0, 2.5],
                period: 60.0,
                phase,
            },
        ));
        let (w, least, _) = run_watching(straight_run(vec![swing]), 0);
        assert!(w.teams[0].arrived_at.is_some(), "phase {phase}: {:?}", w.stop);
        assert_eq!(w.stats.collisions_robot_obstacle, 0, "phase {phase}");
        assert!(least > 0.0, "phase {phase}: closest approach {least} m");
    }
}

#[test]
fn moving_obstacles_are_where_their_motion_puts_them() {
    let looped = Obstacle::circle([1.0, 1.0], 0.3).with_motion(Some(Motion::Loop {
        offsets: vec![[2.0, 0.0]],
        speed: 0.5,
    }));
    let mut w = World::new(straight_run(vec![Obstacle::circle([20.0, 5.0], 1.0), looped])).expect("builds");
    for _ in 0..200 {
        w.step();
    }
    // 2 s at 0.5 m/s: 1 m along the way out to (3, 1).
    let (c, r) = w.obstacles.shapes[1].circle().expect("a disc");
    assert!(
        (c - DVec2::new(2.0, 1.0)).length() < 1e-6 && (r - 0.3).abs() < 1e-6,
        "{c} {r}"
    );
    assert!((w.obstacles.velocity_of(1) - DVec2::new(0.5, 0.0)).length() < 1e-12);
    assert_eq!(w.obstacles.velocity_of(0), DVec2::ZERO);
    for _ in 0..400 {
        w.step();
    }
    // 6 s: out (4 s) and 2 s of the 4 s back.
    let (c, _) = w.obstacles.shapes[1].circle().expect("a disc");
    assert!((c - DVec2::new(2.0, 1.0)).length() < 1e-6, "{c}");
    assert!((w.obstacles.velocity_of(1) - DVec2::new(-0.5, 0.0)).length() < 1e-12);
}

#[test]
fn bad_motions_are_refused_naming_the_field() {
    let cases = [
        ("kind = \"loop\", offsets = [], speed = 0.3", "motion.offsets"),
        ("kind = \"loop\", offsets = [[0.0, 0.0]], speed = 0.3", "motion.offsets"),
        ("kind = \"loop\", offsets = [[1.0, 0.0]], speed = 0.0", "motion.speed"),
        ("kind = \"velocity\", velocity = [1e9, 0.0]", "motion.velocity"),
        (
            "kind = \"oscillate\", amplitude = [1.0, 0.0], period = 0.0",
            "motion.period",
        ),
        ("kind = \"oscillate\", amplitude = [100.0, 0.0], period = 1.0", "motion"),
    ];
    for (motion, field) in cases {
        let text = format!(
            "[[teams]]\nleader = [0.0, 0.0, 0.0]\nfollowers = [[-1.0, 0.0, 0.0]]\npath = [[5.0, 0.0]]\n[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 0.3\nmotion = {{ {motion} }}\n"
        );
        let s = Scenario::from_toml(&text, "test").expect("parses");
        let e = s.validate("test").expect_err(motion).to_string();
        assert!(e.contains(&format!("obstacles[0].{field}")), "{motion}: {e}");
    }
    let unknown =
        "[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 0.3\nmotion = { kind = \"teleport\" }\n";
    let e = Scenario::from_toml(unknown, "test")
        .expect_err("no such motion")
        .to_string();
    assert!(e.contains("teleport"), "{e}");
}

/// `paper-fig11` with `sets` applied, run to its end.
fn fig11(sets: &[&str]) -> World {
    let base = Scenario::load("paper-fig11").expect("built-in");
    let sets: Vec<String> = sets.iter().map(|s| (*s).to_owned()).collect();
    let mut w = World::new(apply_overrides(&base, &sets, "test").expect("overrides")).expect("builds");
    let mut least_a = f64::INFINITY;
    while !w.finished() {
        w.step();
        least_a = least_a.min(w.teams[0].a);
    }
    assert!(
        least_a < 0.6,
        "{sets:?}: the formation shrinks for the gap (smallest a {least_a})"
    );
    w
}

#[test]
fn lidar_sizing_on_paper_fig11_still_shrinks_through_the_gap() {
    let oracle = fig11(&[]);
    let lidar = fig11(&["sensing.model=lidar"]);
    assert_eq!(lidar.scenario.sensing.model, SensingModel::Lidar);
    for w in [&oracle, &lidar] {
        assert!(w.teams[0].arrived_at.is_some(), "{:?}", w.stop);
        assert_eq!(w.stats.collisions_robot_obstacle + w.stats.collisions_robot_robot, 0);
    }
    // The scans are real: every robot scanned, about 10 times a second.
    assert_eq!(lidar.scans.len(), 3);
    assert!(
        lidar
            .scans
            .iter()
            .all(|s| lidar.time - s.time <= 0.1 + 1e-9 && s.ranges.len() == 360)
    );
    let elapsed = |w: &World| w.elapsed().expect("arrived");
    assert!(
        (elapsed(&lidar) - elapsed(&oracle)).abs() < 0.1 * elapsed(&oracle),
        "lidar {} s against oracle {} s",
        elapsed(&lidar),
        elapsed(&oracle)
    );
}

#[test]
fn with_a_lidar_what_the_beams_miss_is_not_there() {
    // A post beyond the scanner's range is not there for the controllers; the oracle knows it.
    let s = straight_run(vec![Obstacle::circle([7.0, 3.0], 0.2)]);
    let mut lidar = s.clone();
    lidar.sensing.model = SensingModel::Lidar;
    lidar.sensing.lidar.max_range = 2.0;
    let mut w = World::new(lidar).expect("builds");
    for _ in 0..100 {
        w.step();
    }
    // The leader, at about x = 0.3, is 7 m from the post: its scan sees nothing.
    assert!(w.scans[0].ranges.iter().all(|r| r.is_infinite()));
    assert!(w.perceived(0).shapes.is_empty());
    // The oracle's world has the post all along.
    let w = World::new(s).expect("builds");
    assert_eq!(w.perceived(0).shapes.len(), 1);
}

#[test]
fn a_goal_team_held_by_a_moving_obstacle_plans_round_it() {
    // Two ways past a block: the short one north of it, where a disc that barely moves stands across
    // the way, and a longer one south. The leader plans north (moving obstacles are left to the field),
    // waits for the disc, and after `REPLAN_AFTER_WAIT` plans round where it stands.
    let mut s = Scenario::from_toml(
        r#"
        name = "held"
        duration = 200
        [[teams]]
        leader = [0.0, 0.0, 0.0]
        followers = [[-1.5, 0.87, 0.0], [-1.5, -0.87, 0.0]]
        goal = [13.0, 0.0]
        [[obstacles]]
        shape = "polygon"
        points = [[4.0, -1.5], [8.0, -1.5], [8.0, 0.5], [4.0, 0.5]]
        [[obstacles]]
        shape = "polygon"
        points = [[3.0, 3.5], [9.0, 3.5], [9.0, 4.0], [3.0, 4.0]]
        [[obstacles]]
        shape = "polygon"
        points = [[3.0, -5.0], [9.0, -5.0], [9.0, -4.5], [3.0, -4.5]]
        "#,
        "test",
    )
    .expect("parses");
    s.obstacles
        .push(Obstacle::circle([6.0, 2.0], 1.3).with_motion(Some(Motion::Velocity {
            velocity: [0.0, 0.0005],
        })));
    s.validate("test").expect("valid");
    let mut w = World::new(s).expect("builds");
    let north = |w: &World| {
        let path = &w.teams[0].path;
        (0..=(path.length() / 0.1) as usize)
            .map(|k| path.point_at(k as f64 * 0.1))
            .any(|p| p.x > 4.5 && p.x < 7.5 && p.y > 0.5)
    };
    assert!(north(&w), "the first plan goes north, through the disc's place");
    let (mut waited, mut replanned) = (false, false);
    while !w.finished() {
        w.step();
        waited |= w.teams[0].moving.wait_at.is_some();
        replanned |= !north(&w);
    }
    assert!(waited && replanned, "waited {waited}, replanned {replanned}");
    assert!(w.teams[0].arrived_at.is_some(), "{:?}", w.stop);
    assert_eq!(w.stats.collisions_robot_obstacle + w.stats.collisions_robot_robot, 0);
}

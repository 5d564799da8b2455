//! Formation methods: the registry the schema, panel, generator and study read, every built-in method
//! on every built-in scenario, and a method registered from outside the core (`examples/own_method.rs`).

#[path = "../examples/own_method.rs"]
mod own_method;

use vrcsim::sim::method::{self, Drive, FormationMethod};
use vrcsim::sim::scenario::BUILTINS;
use vrcsim::sim::{Scenario, World};

fn run(name: &str, method: &str) -> World {
    let mut s = Scenario::load(name).expect("a built-in loads");
    s.formation.method = method.to_owned();
    let mut w = World::new(s).expect("a built-in validates with any registered method");
    w.run_to_end();
    w
}

#[test]
fn every_builtin_method_drives_every_builtin_scenario_without_a_collision() {
    for &(name, _) in BUILTINS {
        for m in method::builtin() {
            let w = run(name, m.name());
            let st = &w.stats;
            assert_eq!(
                st.collisions_robot_robot + st.collisions_robot_obstacle,
                0,
                "{name} with {}: {:?}",
                m.name(),
                w.stop
            );
        }
    }
}

#[test]
fn an_unknown_method_is_refused_with_the_known_ones() {
    let mut s = Scenario::load("paper-fig7").expect("a built-in loads");
    s.formation.method = "nope".to_owned();
    let e = s
        .validate("test")
        .expect_err("an unknown method is refused")
        .to_string();
    assert!(
        e.contains("formation.method") && e.contains("vrc, l-psi, consensus"),
        "{e}"
    );
}

#[test]
fn a_method_gain_out_of_range_is_refused_naming_its_field() {
    let mut s = Scenario::load("paper-fig7").expect("a built-in loads");
    s.formation.l_psi.alpha1 = 0.0;
    let e = s.validate("test").expect_err("alpha1 must be positive").to_string();
    assert!(e.contains("formation.l_psi.alpha1") && e.contains("(0, 20]"), "{e}");
    let mut s = Scenario::load("paper-fig7").expect("a built-in loads");
    s.formation.consensus.projection = 2.0;
    let e = s.validate("test").expect_err("projection at most 1 m").to_string();
    assert!(e.contains("formation.consensus.projection"), "{e}");
}

#[test]
fn a_method_registered_outside_the_core_runs_and_reaches_the_goal() {
    own_method::register();
    assert!(method::find("go-to-slot").is_some());
    assert!(
        method::register(std::sync::Arc::new(own_method::GoToSlot {
            gain: 1.0,
            projection: 0.1
        }))
        .is_err()
    );
    assert!(
        method::register(std::sync::Arc::new(method::vrc::Vrc)).is_err(),
        "a built-in's name is taken"
    );
    let w = run("paper-fig7", "go-to-slot");
    assert_eq!(w.stats.collisions_robot_robot + w.stats.collisions_robot_obstacle, 0);
    assert!(w.elapsed().is_some(), "{:?}", w.stop);
    // It drove the followers, and they ended on their slots: the go-to-slot law with the leader's
    // velocity fed forward leaves no lag once the leader stops.
    let vrc = run("paper-fig7", "vrc");
    assert_ne!(w.robots[1].pose, vrc.robots[1].pose);
    for r in w.robots.iter().skip(1) {
        assert!(r.slot_error < 0.15, "a follower ended {} m from its slot", r.slot_error);
    }
}

#[test]
fn a_zero_residual_leaves_a_velocity_method_as_it_drives() {
    for name in ["l-psi", "consensus"] {
        let plain = run("paper-fig11", name);
        let mut s = Scenario::load("paper-fig11").expect("a built-in loads");
        s.formation.method = name.to_owned();
        let mut w = World::new(s).expect("valid");
        while !w.finished() {
            for i in 1..w.robots.len() {
                w.add_command(i, 0.0, 0.0).expect("a robot of this world");
            }
            w.step();
        }
        assert_eq!(w.steps, plain.steps, "{name}");
        assert_eq!(w.robots[1].pose, plain.robots[1].pose, "{name}");
    }
}

/// A method of a program's own that answers nonsense: a NaN velocity.
struct Broken;

impl FormationMethod for Broken {
    fn name(&self) -> &'static str {
        "broken"
    }
    fn summary(&self) -> &'static str {
        "answers NaN"
    }
    fn drive(&self, _view: &method::FollowerView<'_>) -> Drive {
        Drive::Velocity {
            velocity: glam::DVec2::NAN,
            projection: f64::NAN,
        }
    }
}

#[test]
fn a_method_that_answers_nan_stops_its_followers_instead_of_poisoning_them() {
    if method::find("broken").is_none() {
        method::register(std::sync::Arc::new(Broken)).expect("a free name");
    }
    let mut s = Scenario::load("paper-fig7").expect("a built-in loads");
    s.formation.method = "broken".to_owned();
    let mut w = World::new(s).expect("a registered method validates");
    let start = w.robots[1].pose;
    for _ in 0..500 {
        w.step();
    }
    for r in &w.robots {
        assert!(r.pose.x.is_finite() && r.pose.y.is_finite() && r.pose.theta.is_finite());
    }
    assert!(
        w.robots[1].pose.pos().distance(start.pos()) < 0.05,
        "the follower held still"
    );
}

/// The separation and bearing of a follower's control point from the leader, in the leader's frame.
fn l_psi_of(leader: vrcsim::sim::robot::Pose, z: glam::DVec2) -> (f64, f64) {
    let h = leader.heading();
    let w = z - leader.pos();
    let (x, y) = (h.dot(w), h.perp_dot(w));
    (x.hypot(y), y.atan2(x))
}

#[test]
fn the_separation_bearing_law_closes_l_and_psi_at_its_rates_while_the_leader_turns() {
    // Desai et al.'s outputs obey dl/dt = alpha1 (l_d - l) and dpsi/dt = alpha2 (psi_d - psi): moving
    // the control point at the law's velocity and the leader by its (v, omega) for a short time
    // changes l and psi by those rates.
    let mut s = Scenario::load("paper-fig7").expect("a built-in loads");
    s.formation.l_psi.alpha1 = 1.5;
    s.formation.l_psi.alpha2 = 0.7;
    let d = s.formation.l_psi.offset;
    let leader = vrcsim::sim::robot::Pose::new(1.0, 2.0, 0.4);
    let (v_l, omega_l) = (0.3, 0.5);
    let slot = leader.pos() + glam::DVec2::from_angle(0.4 + 2.3) * 1.6;
    let follower = vrcsim::sim::robot::Pose::new(slot.x + 0.3, slot.y - 0.2, 0.9);
    let members = [
        method::Member {
            pose: leader,
            slot: leader.pos(),
        },
        method::Member { pose: follower, slot },
    ];
    let view = method::FollowerView {
        scenario: &s,
        follower: 0,
        pose: follower,
        slot,
        leader,
        leader_command: (v_l, omega_l),
        members: &members,
        dt: 0.01,
    };
    let Drive::Velocity { velocity, projection } = FormationMethod::drive(&method::l_psi::LPsi, &view) else {
        panic!("l-psi drives by velocity");
    };
    assert_eq!(projection, d);
    let z = follower.pos() + follower.heading() * d;
    let z_d = slot + leader.heading() * d;
    let (l, psi) = l_psi_of(leader, z);
    let (l_d, psi_d) = l_psi_of(leader, z_d);
    let eps = 1e-6;
    let leader_later = vrcsim::sim::robot::Pose::new(
        leader.x + v_l * eps * leader.theta.cos(),
        leader.y + v_l * eps * leader.theta.sin(),
        leader.theta + omega_l * eps,
    );
    let (l2, psi2) = l_psi_of(leader_later, z + velocity * eps);
    let dl = (l2 - l) / eps;
    let dpsi = (psi2 - psi) / eps;
    assert!(
        (dl - 1.5 * (l_d - l)).abs() < 1e-4,
        "dl/dt {dl} against {}",
        1.5 * (l_d - l)
    );
    assert!(
        (dpsi - 0.7 * (psi_d - psi)).abs() < 1e-4,
        "dpsi/dt {dpsi} against {}",
        0.7 * (psi_d - psi)
    );
}

#[test]
fn the_separation_bearing_law_holds_a_follower_on_its_slot_behind_a_straight_leader() {
    // A follower already on its slot behind a leader driving straight asks for exactly the leader's
    // velocity (Desai et al.: l and psi at their desired values give dl/dt = dpsi/dt = 0).
    let s = Scenario::load("paper-fig7").expect("a built-in loads");
    let leader = vrcsim::sim::robot::Pose::new(0.0, 0.0, 0.3);
    let slot = leader.pos() + glam::DVec2::from_angle(0.3 + 2.6) * 1.5;
    let follower = vrcsim::sim::robot::Pose::new(slot.x, slot.y, 0.3);
    let members = [
        method::Member {
            pose: leader,
            slot: leader.pos(),
        },
        method::Member { pose: follower, slot },
    ];
    let view = method::FollowerView {
        scenario: &s,
        follower: 0,
        pose: follower,
        slot,
        leader,
        leader_command: (0.3, 0.0),
        members: &members,
        dt: 0.01,
    };
    let Drive::Velocity { velocity, .. } = FormationMethod::drive(&method::l_psi::LPsi, &view) else {
        panic!("l-psi drives by velocity");
    };
    assert!((velocity - leader.heading() * 0.3).length() < 1e-9, "{velocity}");
    // Consensus asks for nothing where every member is where the shape puts it.
    let Drive::Velocity { velocity, .. } = FormationMethod::drive(&method::consensus::Consensus, &view) else {
        panic!("consensus drives by velocity");
    };
    assert!(velocity.length() < 1e-9, "{velocity}");
}

#[test]
fn the_docs_name_every_builtin_method() {
    let read = |p: &str| std::fs::read_to_string(format!("{}/{p}", env!("CARGO_MANIFEST_DIR"))).expect("a doc");
    let (table, page) = (read("docs/scenarios.md"), read("docs/methods.md"));
    let row = table
        .lines()
        .find(|l| l.starts_with("| `method` |"))
        .expect("docs/scenarios.md has the `method` row");
    for m in method::builtin() {
        let name = format!("`\"{}\"`", m.name());
        assert!(
            row.contains(&name),
            "docs/scenarios.md's method row lacks {name}: {row}"
        );
        assert!(
            page.contains(&format!("`{}`", m.name())),
            "docs/methods.md never names `{}`",
            m.name()
        );
    }
}

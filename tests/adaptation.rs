//! The adaptation study's targets on its built-in (`vrcsim study adaptation --small`): each adaptive
//! layer removes most of the error it is for, its estimates converge towards the plant's values, and on
//! `mismatch` through ground truth each lowers the formation error.

use vrcsim::sim::World;
use vrcsim::sim::scenario::{KinematicLaw, Localization, Scenario, apply_overrides};
use vrcsim::study::adaptation::{self, AdaptRow, BUILTIN, MIN_CUT};

fn builtin_rows() -> Vec<AdaptRow> {
    let mut cases = adaptation::cases().unwrap();
    cases.retain(|c| c.scenario == BUILTIN);
    assert_eq!(cases.len(), 2, "the built-in through fused and through ground truth");
    adaptation::run(&cases, 1).unwrap()
}

#[test]
fn each_layer_earns_its_place_on_the_builtin() {
    let rows = builtin_rows();
    let checks = adaptation::check(&rows);
    assert!(checks.iter().all(|c| c.passed), "{}", adaptation::verdict(&checks));
    for r in &rows {
        let (on, k, t) = (&r.both, &r.kinematic_off, &r.torque_off);
        assert!(AdaptRow::cut(on.speed_error_rms, k.speed_error_rms) >= MIN_CUT, "{r:?}");
        assert!(AdaptRow::cut(on.wheel_error_rms, t.wheel_error_rms) >= MIN_CUT, "{r:?}");
        assert!(
            on.a1_error_end < 0.01 && on.a2_error_end < 0.5 * r.a2_error_start,
            "{r:?}"
        );
        assert!(on.reached_goal == 1.0 && on.collisions == 0.0, "{r:?}");
    }
    let truth = rows
        .iter()
        .find(|r| r.case.localization == Localization::GroundTruth)
        .unwrap();
    assert!(truth.both.formation_error_rms < truth.kinematic_off.formation_error_rms);
    assert!(truth.both.formation_error_rms < truth.torque_off.formation_error_rms);
}

/// With odometry alone the pose the controllers see is the dead reckoning of their own wheel model, so the
/// `motion` law has nothing to learn from and leaves the estimates nominal, whatever the plant.
#[test]
fn the_motion_law_learns_nothing_from_odometry_alone() {
    let base = Scenario::load(BUILTIN).unwrap();
    let sets = ["noise.localization=odometry".to_owned(), "duration=20".to_owned()];
    let s = apply_overrides(&base, &sets, BUILTIN).unwrap();
    assert_eq!(s.control.kinematic_law, KinematicLaw::Motion);
    let mut w = World::new(s).unwrap();
    let start: Vec<(f64, f64)> = w.robots.iter().map(|r| (r.kinematic.a1, r.kinematic.a2)).collect();
    w.run_to_end();
    for (r, (a1, a2)) in w.robots.iter().zip(start) {
        assert!(
            (r.kinematic.a1 / a1 - 1.0).abs() < 1e-9,
            "{} against {a1}",
            r.kinematic.a1
        );
        assert!(
            (r.kinematic.a2 / a2 - 1.0).abs() < 1e-9,
            "{} against {a2}",
            r.kinematic.a2
        );
    }
}

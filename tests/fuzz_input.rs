//! Fuzzing the scenario parser and the `--set` parser with arbitrary text (proptest): never a
//! panic, and every rejection names the problem (the source or the assignment, and what is wrong).

use proptest::prelude::*;
use vrcsim::sim::scenario::{BUILTINS, Scenario, ScenarioError, apply_overrides};

/// A rejection must say where and what: a non-empty message after the source or assignment it names.
fn assert_named(e: &ScenarioError, source: &str) -> Result<(), TestCaseError> {
    let text = e.to_string();
    match e {
        ScenarioError::Parse { source_name, message } | ScenarioError::Io { source_name, message } => {
            prop_assert!(source_name.starts_with(source) && !message.trim().is_empty(), "{text}");
        }
        ScenarioError::Invalid {
            source_name,
            field,
            message,
        } => {
            prop_assert!(
                source_name.starts_with(source) && !field.is_empty() && !message.trim().is_empty(),
                "{text}"
            );
        }
        ScenarioError::Override { assignment, message } => {
            prop_assert!(
                text.contains(&format!("`{assignment}`")) && !message.trim().is_empty(),
                "{text}"
            );
        }
        ScenarioError::Unknown(name) => prop_assert!(!name.is_empty(), "{text}"),
    }
    Ok(())
}

/// Parses and, if that succeeds, validates and serialises: any outcome but a panic is fine, and a
/// rejection names the source.
fn parse_fully(text: &str) -> Result<(), TestCaseError> {
    match Scenario::from_toml(text, "fuzz.toml") {
        Ok(s) => match s.validate("fuzz.toml") {
            Ok(()) => {
                let again = Scenario::from_toml(&s.to_toml(), "fuzz.toml").expect("a valid scenario round-trips");
                prop_assert_eq!(again, s);
            }
            Err(e) => assert_named(&e, "fuzz.toml")?,
        },
        Err(e) => assert_named(&e, "fuzz.toml")?,
    }
    Ok(())
}

/// Text made of scenario-ish pieces: keys, tables, numbers (non-finite ones too), brackets, quotes.
fn scenario_like() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        Just("[[teams]]\n".to_owned()),
        Just("[[obstacles]]\nshape = \"polygon\"\n".to_owned()),
        Just("shape = \"circle\"\n".to_owned()),
        Just("[formation]\n".to_owned()),
        Just("[robot]\n".to_owned()),
        Just("leader = [0.0, 0.0, 0.0]\n".to_owned()),
        Just("followers = [[-1.5, 0.9, 0.0]]\n".to_owned()),
        Just("path = [[3.0, 0.0]]\n".to_owned()),
        Just("points = [[1.0, 2.0], [2.0, 2.0], [2.0, 3.0]]\n".to_owned()),
        Just("center = [5.0, 5.0]\nradius = 0.5\n".to_owned()),
        Just("a = nan\n".to_owned()),
        Just("dt = inf\n".to_owned()),
        Just("radius = -inf\n".to_owned()),
        Just("duration = 1e308\n".to_owned()),
        Just("seed = -1\n".to_owned()),
        Just("switching = \"sideways\"\n".to_owned()),
        "[a-z_]{1,12} = -?[0-9]{1,4}(\\.[0-9]{1,3})?\n",
        "[\\[\\]{}=\",.\n a-z0-9]{0,24}",
    ];
    prop::collection::vec(piece, 0..16).prop_map(|v| v.concat())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics_the_scenario_parser(text in any::<String>()) {
        parse_fully(&text)?;
    }

    #[test]
    fn scenario_like_text_never_panics_and_rejections_name_the_problem(text in scenario_like()) {
        parse_fully(&text)?;
    }

    /// A built-in with arbitrary `--set` text appended: parsed, applied, validated, without a panic.
    #[test]
    fn arbitrary_set_assignments_never_panic(
        builtin in 0..BUILTINS.len(),
        sets in prop::collection::vec(
            prop_oneof![
                any::<String>(),
                "[a-z_.0-9]{0,24}=[^\n]{0,16}",
                "(formation|robot|teams\\.0|obstacles\\.0|teams\\.0\\.path\\.0|potential)\\.[a-z_0-9]{0,10}=(nan|inf|-inf|1e999|\\[\\]|\\{\\}|\"x\"|true|-?[0-9]{1,6})",
            ],
            1..4,
        ),
    ) {
        let (name, _) = BUILTINS[builtin];
        let base = Scenario::load(name).expect("built-ins are valid");
        match apply_overrides(&base, &sets, name) {
            Ok(s) => {
                if let Err(e) = s.validate(name) {
                    assert_named(&e, name)?;
                }
            }
            Err(e) => assert_named(&e, name)?,
        }
    }
}

#[test]
fn non_finite_values_are_refused_naming_the_field() {
    let base = Scenario::load("paper-fig11").unwrap();
    for (set, field) in [
        ("formation.a=nan", "formation.a"),
        ("robot.radius=inf", "robot.radius"),
        ("dt=-inf", "dt"),
        ("teams.0.leader.0=nan", "teams[0].leader"),
        ("teams.0.path.0.1=inf", "teams[0].path[0]"),
        ("obstacles.0.points.1.0=nan", "obstacles[0].points"),
    ] {
        let s = apply_overrides(&base, &[set.to_owned()], "t").unwrap();
        let e = s.validate("t").unwrap_err().to_string();
        assert!(e.contains(field) && e.contains("not a finite number"), "{set}: {e}");
    }
}

/// Every numeric leaf of a scenario as a `--set` path (`formation.a`, `teams.0.path.1.0`, ...).
fn numeric_paths(value: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_owned()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match value {
        toml::Value::Float(_) | toml::Value::Integer(_) => out.push(prefix.to_owned()),
        toml::Value::Table(t) => t.iter().for_each(|(k, v)| numeric_paths(v, &join(k), out)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, v)| numeric_paths(v, &join(&i.to_string()), out)),
        _ => {}
    }
}

/// Finite values at and past the edges of what arithmetic on them survives.
const EXTREMES: [&str; 10] = [
    "1e300",
    "-1e300",
    "1e155",
    "-1e155",
    "1e7",
    "1e-300",
    "0",
    "-0.0",
    "4294967296",
    "-9007199254740993",
];

/// Steps each accepted extreme scenario is run for: enough to build the world, sense, control and move.
const EXTREME_STEPS: usize = 200;

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    /// Extreme finite values in any numeric field of a built-in: refused with the field named, or a
    /// world whose step count is bounded (`duration / dt <= MAX_STEPS`) and whose every pose stays finite.
    #[test]
    fn extreme_finite_values_are_refused_or_run_bounded(
        builtin in 0..BUILTINS.len(),
        picks in prop::collection::vec((any::<prop::sample::Index>(), 0..EXTREMES.len()), 1..3),
    ) {
        let (name, _) = BUILTINS[builtin];
        let base = Scenario::load(name).expect("built-ins are valid");
        let mut paths = Vec::new();
        numeric_paths(&toml::Value::try_from(&base).unwrap(), "", &mut paths);
        let sets: Vec<String> = picks
            .iter()
            .map(|(i, e)| format!("{}={}", paths[i.index(paths.len())], EXTREMES[*e]))
            .collect();
        let s = match apply_overrides(&base, &sets, name) {
            Ok(s) => s,
            Err(e) => return assert_named(&e, name),
        };
        if let Err(e) = s.validate(name) {
            return assert_named(&e, name);
        }
        prop_assert!(s.duration / s.dt <= vrcsim::sim::scenario::MAX_STEPS, "{sets:?}");
        // A team that plans its path is checked for a way to its goal when the World is built (the
        // plan needs the map's clearance grid, too costly for every validation): an extreme size or
        // margin may leave no passage, refused then with the goal named.
        let plans = s.teams.iter().any(|t| t.goal.is_some());
        let mut w = match vrcsim::sim::World::new(s) {
            Ok(w) => w,
            Err(e) if plans => return assert_named(&e, name),
            Err(e) => panic!("a validated scenario builds: {e}"),
        };
        for _ in 0..EXTREME_STEPS {
            w.step();
        }
        for r in &w.robots {
            prop_assert!(r.pose.x.is_finite() && r.pose.y.is_finite() && r.pose.theta.is_finite(), "{sets:?}");
        }
    }
}

#[test]
fn coordinates_and_step_counts_beyond_their_bounds_are_refused() {
    let base = Scenario::load("paper-fig11").unwrap();
    for (set, field, needle) in [
        (
            "teams.0.path.0=[1e155, 4.5]",
            "teams[0].path[0]",
            "within [-1e6, 1e6] m",
        ),
        ("teams.0.leader.0=-2e6", "teams[0].leader", "within [-1e6, 1e6] m"),
        (
            "obstacles.0.points.1.0=1e7",
            "obstacles[0].points",
            "within [-1e6, 1e6] m",
        ),
        ("dt=1e-9", "duration", "at most 1e8"),
    ] {
        let s = apply_overrides(&base, &[set.to_owned()], "t").unwrap();
        let e = s.validate("t").unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(needle), "{set}: {e}");
    }
    // The bound itself is accepted.
    let s = apply_overrides(&base, &["teams.0.path.0=[1e6, 4.5]".to_owned()], "t").unwrap();
    s.validate("t").unwrap();
}

/// The time step, the constant slip and the disturbance the safety layer cannot hold are refused, naming
/// every field the bound is made of; the bound itself is accepted.
#[test]
fn a_time_step_slip_or_disturbance_beyond_what_the_governor_holds_is_refused() {
    let base = Scenario::load("paper-fig11").unwrap();
    let bound = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| (*s).to_owned()).collect();
        apply_overrides(&base, &sets, "t").unwrap()
    };
    // max_v = 0.7 m/s and d0 = 0.3 m hold dt <= 0.28 / 1.4 = 0.2 s; at max_v = 7 m/s, 0.02 s.
    let fast = bound(&["robot.max_v=7", "leader.speed=0.3", "dt=0.03"]);
    let e = fast.validate("t").unwrap_err().to_string();
    for needle in [
        "dt = 0.03 s",
        "robot.max_v = 7 m/s",
        "potential.d0 = 0.3 m",
        "dt <= 0.0200 s",
    ] {
        assert!(e.contains(needle), "{needle}: {e}");
    }
    bound(&["robot.max_v=7", "leader.speed=0.3", "dt=0.019"])
        .validate("t")
        .unwrap();
    // Larger wheels drive the plant faster than max_v until the estimates adapt: the bound shrinks.
    let e = bound(&[
        "robot.max_v=7",
        "leader.speed=0.3",
        "dt=0.019",
        "plant.wheel_radius_scale=1.5",
    ])
    .validate("t")
    .unwrap_err()
    .to_string();
    assert!(e.contains("plant.wheel_radius_scale = 1.5"), "{e}");

    // The slip: 0.02 x 0.7 / (4 x 0.28) = 0.0125 m/s.
    let e = bound(&["noise.wheel_mean=0.013"])
        .validate("t")
        .unwrap_err()
        .to_string();
    for needle in [
        "noise.wheel_mean = 0.013",
        "robot.max_v = 0.7",
        "potential.d0 = 0.3",
        "0.0125 m/s",
    ] {
        assert!(e.contains(needle), "{needle}: {e}");
    }
    bound(&["noise.wheel_mean=-0.0125"]).validate("t").unwrap();
    // d0 must reach past the governor's stop distance.
    let e = bound(&["potential.d0=0.02"]).validate("t").unwrap_err().to_string();
    assert!(e.contains("potential.d0"), "{e}");

    // The turn rate: 0.25 rad a step at max_omega = 10 rad/s is dt <= 0.025 s, and a plant whose wheels'
    // radius over separation is 2x turns twice as fast: dt <= 0.0125 s.
    let e = bound(&["robot.max_omega=10", "dt=0.03"])
        .validate("t")
        .unwrap_err()
        .to_string();
    for needle in [
        "dt = 0.03 s",
        "robot.max_omega = 10 rad/s",
        "0.25 rad a step",
        "dt <= 0.0250 s",
    ] {
        assert!(e.contains(needle), "{needle}: {e}");
    }
    bound(&["robot.max_omega=10", "dt=0.025"]).validate("t").unwrap();
    let e = bound(&["robot.max_omega=10", "dt=0.02", "plant.wheel_separation_scale=0.5"])
        .validate("t")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("= 2.000: the plant turns faster") && e.contains("dt <= 0.0125 s"),
        "{e}"
    );

    // The disturbance: 1 N m unlearnt, 4 N m at gamma_d = 1.
    let e = bound(&["plant.disturbance_torque=-3", "plant.disturbance_amplitude=1.5"])
        .validate("t")
        .unwrap_err()
        .to_string();
    for needle in ["= 4.5 N m", "control.gamma_d = 1", "= 4 N m"] {
        assert!(e.contains(needle), "{needle}: {e}");
    }
    bound(&["plant.disturbance_torque=-3", "plant.disturbance_amplitude=1"])
        .validate("t")
        .unwrap();
    let e = bound(&["plant.disturbance_torque=1.5", "control.gamma_d=0"])
        .validate("t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("= 1 N m"), "{e}");
}

/// Combinations the property test found or could find: a vanishing smooth-sign width (the torque layer's
/// robust damping then is capped) and a margin beyond `d0` (a follower's repulsion reach then is `d0`)
/// run with every pose finite.
#[test]
fn a_vanishing_sign_width_and_a_margin_past_d0_stay_finite() {
    for (name, sets) in [
        ("paper-fig7", vec!["control.sign_eps=1e-300"]),
        ("swarm-8", vec!["control.sign_eps=1e-300"]),
        ("swarm-8", vec!["formation.margin=1.5", "potential.d0=0.05"]),
    ] {
        let base = Scenario::load(name).unwrap();
        let sets: Vec<String> = sets.iter().map(|s| (*s).to_owned()).collect();
        let s = apply_overrides(&base, &sets, name).unwrap();
        s.validate(name).unwrap();
        let mut w = vrcsim::sim::World::new(s).unwrap();
        for _ in 0..2000 {
            w.step();
        }
        for r in &w.robots {
            assert!(
                r.pose.x.is_finite() && r.pose.y.is_finite(),
                "{name} {sets:?}: {:?}",
                r.pose
            );
        }
    }
}

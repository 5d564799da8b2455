//! The adaptation study (`vrcsim study adaptation`): does each adaptive layer earn its place? Every
//! case runs a scenario on a plant that is not the nominal robot three times, with the same seeds: with
//! both layers adapting, with the kinematic layer's estimates held nominal (`control.kinematic_law =
//! "off"`), and with the torque layer's adaptation off (`gamma_p = gamma3 = gamma4 = 0`). Each layer is
//! measured on the error it exists to remove, and on what that error feeds:
//!
//! - the **kinematic layer** (eq 22, with the `motion` law): the body-speed error between what the
//!   robot was commanded (v_f, omega_f) and what it did, which a wrong wheel radius or separation
//!   makes; and how far the estimates a1 = 1/r, a2 = L/(2r) end from the plant's values;
//! - the **torque layer** (eq 27-33): the wheel-speed error `E_c` between the kinematic layer's wheel
//!   commands and the wheels, which mass, inertia and disturbance torques make; and how far the P
//!   estimates end from the plant's;
//! - for both: the tracking error to the safe waypoint and the formation error.
//!
//! Cases are the built-in `mismatch` (with its own plant) and [`SCENARIOS`] on each plant of
//! [`PLANTS`], each seen through `fused` localization and through ground truth. With odometry alone the
//! controllers' pose is the dead reckoning of their own wheel model, so no law can learn a wheel error
//! from it (the `motion` law then keeps the nominal values).

use crate::sim::World;
use crate::sim::catalog::load_with_overrides;
use crate::sim::scenario::{KinematicLaw, Localization, PlantParams, Scenario, ScenarioError};
use crate::sim::telemetry::Summary;
use rayon::prelude::*;
use serde::Serialize;

/// The built-in made for this study: its own plant is the one case not drawn from [`PLANTS`].
pub const BUILTIN: &str = "mismatch";
/// The scenarios each plant of [`PLANTS`] is run on.
pub const SCENARIOS: [&str; 4] = ["paper-fig7", "paper-fig11", "u-turn", "two-teams"];
/// Seeds per case: the scenario's own seed and the next ones.
pub const SEEDS: u64 = 3;

/// A plant that differs from the nominal robot (`plant.*`), with a name for the tables.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plant {
    pub name: &'static str,
    #[serde(flatten)]
    pub params: PlantParams,
}

impl Plant {
    /// Whether the wheel geometry is off (what the kinematic layer is for).
    pub fn kinematic(&self) -> bool {
        let p = &self.params;
        p.wheel_radius_scale != 1.0 || p.wheel_separation_scale != 1.0
    }

    /// Whether the masses or the torques are off (what the torque layer is for).
    pub fn dynamic(&self) -> bool {
        let p = &self.params;
        p.mass_scale != 1.0 || p.inertia_scale != 1.0 || p.disturbance_torque != 0.0 || p.disturbance_amplitude != 0.0
    }
}

/// The plants every scenario of [`SCENARIOS`] runs on: wheels 8% small on a base 8% wide (the robot is
/// slower and turns slower than commanded), the opposite, three times the mass and inertia with a drag
/// torque, and with a 0.5 Hz wave torque.
pub const PLANTS: [Plant; 4] = [
    Plant {
        name: "small wheels, wide base",
        params: PlantParams {
            wheel_radius_scale: 0.92,
            wheel_separation_scale: 1.08,
            ..PlantParams::NOMINAL
        },
    },
    Plant {
        name: "large wheels, narrow base",
        params: PlantParams {
            wheel_radius_scale: 1.08,
            wheel_separation_scale: 0.92,
            ..PlantParams::NOMINAL
        },
    },
    Plant {
        name: "3x mass, drag 0.1 N m",
        params: PlantParams {
            mass_scale: 3.0,
            inertia_scale: 3.0,
            disturbance_torque: 0.1,
            ..PlantParams::NOMINAL
        },
    },
    Plant {
        name: "3x mass, wave 0.2 N m",
        params: PlantParams {
            mass_scale: 3.0,
            inertia_scale: 3.0,
            disturbance_amplitude: 0.2,
            ..PlantParams::NOMINAL
        },
    },
];

/// Which adaptation a run has on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ablation {
    /// Both layers adapt.
    Both,
    /// The kinematic estimates stay nominal.
    KinematicOff,
    /// The torque layer does not adapt.
    TorqueOff,
}

impl Ablation {
    pub const ALL: [Self; 3] = [Self::Both, Self::KinematicOff, Self::TorqueOff];

    fn apply(self, s: &mut Scenario) {
        let c = &mut s.control;
        match self {
            Self::Both => {}
            Self::KinematicOff => c.kinematic_law = KinematicLaw::Off,
            Self::TorqueOff => (c.gamma_p, c.gamma3, c.gamma4, c.gamma_d) = (0.0, 0.0, 0.0, 0.0),
        }
    }
}

/// One case: a scenario, its plant and what the controllers see.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AdaptCase {
    pub scenario: String,
    pub plant: Plant,
    pub localization: Localization,
}

impl AdaptCase {
    /// The case's scenario with seed offset `k` and `ablation`, at the dynamic level with the `motion`
    /// law (the defaults).
    pub fn scenario(&self, k: u64, ablation: Ablation) -> Result<Scenario, ScenarioError> {
        let mut s = load_with_overrides(&self.scenario, &[])?;
        s.plant = self.plant.params.clone();
        s.noise.localization = self.localization;
        s.seed = s.seed.wrapping_add(k);
        s.control.level = crate::sim::ControlLevel::Dynamic;
        s.control.kinematic_law = KinematicLaw::Motion;
        ablation.apply(&mut s);
        s.validate(&self.scenario)?;
        Ok(s)
    }
}

/// Every case of the study: the built-in with its own plant, then [`SCENARIOS`] x [`PLANTS`]; each with
/// `fused` and with ground truth.
pub fn cases() -> Result<Vec<AdaptCase>, ScenarioError> {
    let own = Plant {
        name: "as built",
        params: load_with_overrides(BUILTIN, &[])?.plant,
    };
    let mut out = Vec::new();
    for localization in [Localization::Fused, Localization::GroundTruth] {
        out.push(AdaptCase {
            scenario: BUILTIN.to_owned(),
            plant: own.clone(),
            localization,
        });
    }
    for scenario in SCENARIOS {
        for plant in &PLANTS {
            for localization in [Localization::Fused, Localization::GroundTruth] {
                out.push(AdaptCase {
                    scenario: scenario.to_owned(),
                    plant: plant.clone(),
                    localization,
                });
            }
        }
    }
    Ok(out)
}

/// What one run measured. RMS values are over every robot and step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Measures {
    /// |v - v_f|, the true forward speed against the command, m/s.
    pub speed_error_rms: f64,
    /// |omega - omega_f|, rad/s.
    pub turn_error_rms: f64,
    /// |w - w_c| over both wheels, the torque layer's error E_c, rad/s.
    pub wheel_error_rms: f64,
    /// sqrt(x_E^2 + y_E^2) to the tracked waypoint, m.
    pub tracking_error_rms: f64,
    /// The followers' slot error once formed (the summary's `formation_error_rms_m`), m.
    pub formation_error_rms: f64,
    /// The robots' mean relative error of a1 and a2 at the end, against the plant's values.
    pub a1_error_end: f64,
    pub a2_error_end: f64,
    /// The robots' mean relative error of P = [M11, M12, (r^2/L) m_c d_c] at the end.
    pub p_error_end: [f64; 3],
    /// How far each robot turned over the run, the mean over robots of the integral of |omega|, rad: the
    /// excitation a2 learns from.
    pub turned_rad: f64,
    /// Runs that reached the goal (of the seeds averaged), and their collisions.
    pub reached_goal: f64,
    pub collisions: f64,
}

impl Measures {
    /// The mean of `runs`, field by field.
    fn mean(runs: &[Measures]) -> Self {
        let n = runs.len().max(1) as f64;
        let m = |f: &dyn Fn(&Measures) -> f64| runs.iter().map(f).sum::<f64>() / n;
        Self {
            speed_error_rms: m(&|r| r.speed_error_rms),
            turn_error_rms: m(&|r| r.turn_error_rms),
            wheel_error_rms: m(&|r| r.wheel_error_rms),
            tracking_error_rms: m(&|r| r.tracking_error_rms),
            formation_error_rms: m(&|r| r.formation_error_rms),
            a1_error_end: m(&|r| r.a1_error_end),
            a2_error_end: m(&|r| r.a2_error_end),
            p_error_end: [0, 1, 2].map(|k| m(&|r| r.p_error_end[k])),
            turned_rad: m(&|r| r.turned_rad),
            reached_goal: m(&|r| r.reached_goal),
            collisions: runs.iter().map(|r| r.collisions).sum(),
        }
    }
}

/// The robots' mean relative errors of a1, a2 and each P entry against the plant's values.
pub type EstimateErrors = (f64, f64, [f64; 3]);

/// A world's estimates against its plant: the mean relative error of a1, a2 and each P entry.
pub fn estimate_errors(w: &World) -> EstimateErrors {
    let g = w.plant_geometry();
    let (a1, a2) = (1.0 / g.wheel_radius, g.separation / (2.0 * g.wheel_radius));
    let p = w.plant_p();
    let n = w.robots.len() as f64;
    let rel = |est: f64, truth: f64| ((est - truth) / truth).abs();
    let mean = |f: &dyn Fn(&crate::sim::Robot) -> f64| w.robots.iter().map(f).sum::<f64>() / n;
    (
        mean(&|r| rel(r.kinematic.a1, a1)),
        mean(&|r| rel(r.kinematic.a2, a2)),
        [0, 1, 2].map(|k| mean(&|r| rel(r.torque_layer.p_hat[k], p[k]))),
    )
}

/// Runs `scenario` to its end and measures it; also returns [`estimate_errors`] at the start.
pub fn measure(scenario: Scenario) -> Result<(Measures, EstimateErrors), ScenarioError> {
    let mut w = World::new(scenario)?;
    let start = estimate_errors(&w);
    let mut sq = [0.0; 4];
    let mut samples = 0usize;
    let mut turned = 0.0;
    while !w.finished() {
        w.step();
        for r in &w.robots {
            let (v_f, omega_f) = r.command;
            let e = [r.wheels[0] - r.wheel_command[0], r.wheels[1] - r.wheel_command[1]];
            sq[0] += (r.v - v_f).powi(2);
            sq[1] += (r.omega - omega_f).powi(2);
            sq[2] += e[0] * e[0] + e[1] * e[1];
            sq[3] += r.error[0] * r.error[0] + r.error[1] * r.error[1];
            turned += r.omega.abs() * w.dt();
            samples += 1;
        }
    }
    let rms = |s: f64| (s / samples.max(1) as f64).sqrt();
    let summary = Summary::of(&w, 0.0);
    let (a1_error_end, a2_error_end, p_error_end) = estimate_errors(&w);
    let measures = Measures {
        speed_error_rms: rms(sq[0]),
        turn_error_rms: rms(sq[1]),
        wheel_error_rms: rms(sq[2]),
        tracking_error_rms: rms(sq[3]),
        formation_error_rms: summary.formation_error_rms_m.unwrap_or(f64::NAN),
        a1_error_end,
        a2_error_end,
        p_error_end,
        turned_rad: turned / w.robots.len() as f64,
        reached_goal: f64::from(u8::from(summary.reached_goal)),
        collisions: (summary.collisions_robot_robot + summary.collisions_robot_obstacle) as f64,
    };
    Ok((measures, start))
}

/// One case's result: each ablation's measures, averaged over the seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AdaptRow {
    #[serde(flatten)]
    pub case: AdaptCase,
    pub seeds: u64,
    pub both: Measures,
    pub kinematic_off: Measures,
    pub torque_off: Measures,
    /// The estimates' errors at the start (the nominal values against the plant's).
    pub a1_error_start: f64,
    pub a2_error_start: f64,
    pub p_error_start: [f64; 3],
}

impl AdaptRow {
    /// `1 - with / without`: the fraction of the error the layer removes.
    pub fn cut(with: f64, without: f64) -> f64 {
        if without > 0.0 { 1.0 - with / without } else { 0.0 }
    }
}

/// Runs every case with `seeds` seeds and every ablation, on all cores; rows in the cases' order.
pub fn run(cases: &[AdaptCase], seeds: u64) -> Result<Vec<AdaptRow>, ScenarioError> {
    let jobs: Vec<(usize, u64, Ablation)> = (0..cases.len())
        .flat_map(|c| (0..seeds).flat_map(move |k| Ablation::ALL.map(|a| (c, k, a))))
        .collect();
    let measured: Vec<(Measures, EstimateErrors)> = jobs
        .par_iter()
        .map(|&(c, k, a)| measure(cases[c].scenario(k, a)?))
        .collect::<Result<_, _>>()?;
    cases
        .iter()
        .enumerate()
        .map(|(ci, case)| {
            let of = |a: Ablation| {
                let runs: Vec<Measures> = jobs
                    .iter()
                    .zip(&measured)
                    .filter(|((c, _, ab), _)| *c == ci && *ab == a)
                    .map(|(_, (m, _))| *m)
                    .collect();
                Measures::mean(&runs)
            };
            // The estimates start nominal in every run of a case: any run's start will do.
            let at = jobs.iter().position(|&(c, _, _)| c == ci).expect("every case has runs");
            let (a1_error_start, a2_error_start, p_error_start) = measured[at].1;
            Ok(AdaptRow {
                case: case.clone(),
                seeds,
                both: of(Ablation::Both),
                kinematic_off: of(Ablation::KinematicOff),
                torque_off: of(Ablation::TorqueOff),
                a1_error_start,
                a2_error_start,
                p_error_start,
            })
        })
        .collect()
}

fn pct(x: f64) -> String {
    format!("{:.0}%", 100.0 * x)
}

/// `with / without`, with `digits` decimals, and the share of the error the layer removes if `cut`.
fn with_without(with: f64, without: f64, digits: usize, cut: bool) -> String {
    let pair = format!("{with:.digits$} / {without:.digits$}");
    if cut {
        format!("{pair} ({})", pct(AdaptRow::cut(with, without)))
    } else {
        pair
    }
}

fn pose(l: Localization) -> &'static str {
    match l {
        Localization::Fused => "fused",
        Localization::GroundTruth => "truth",
        Localization::Odometry => "odometry",
    }
}

/// The kinematic layer's table (cases whose wheels are off) and the torque layer's (cases whose
/// masses or torques are off), as Markdown.
pub fn markdown(rows: &[AdaptRow]) -> String {
    let from_to = |start: f64, end: f64| format!("{} → {}", pct(start), pct(end));
    let case_cells = |r: &AdaptRow| {
        vec![
            r.case.scenario.clone(),
            r.case.plant.name.to_owned(),
            pose(r.case.localization).to_owned(),
        ]
    };
    let kin: Vec<Vec<String>> = rows
        .iter()
        .filter(|r| r.case.plant.kinematic())
        .map(|r| {
            let (on, off) = (&r.both, &r.kinematic_off);
            let mut cells = case_cells(r);
            cells.extend([
                with_without(on.speed_error_rms, off.speed_error_rms, 4, true),
                with_without(on.turn_error_rms, off.turn_error_rms, 3, true),
                with_without(on.tracking_error_rms, off.tracking_error_rms, 3, false),
                with_without(on.formation_error_rms, off.formation_error_rms, 3, false),
                from_to(r.a1_error_start, on.a1_error_end),
                from_to(r.a2_error_start, on.a2_error_end),
            ]);
            cells
        })
        .collect();
    let torque: Vec<Vec<String>> = rows
        .iter()
        .filter(|r| r.case.plant.dynamic())
        .map(|r| {
            let (on, off) = (&r.both, &r.torque_off);
            let mut cells = case_cells(r);
            cells.extend([
                with_without(on.wheel_error_rms, off.wheel_error_rms, 3, true),
                with_without(on.tracking_error_rms, off.tracking_error_rms, 3, false),
                with_without(on.formation_error_rms, off.formation_error_rms, 3, false),
            ]);
            cells.extend((0..3).map(|k| from_to(r.p_error_start[k], on.p_error_end[k])));
            cells
        })
        .collect();
    let mut s = String::from("Kinematic layer: with the `motion` law / with the estimates held nominal\n\n");
    s.push_str(&crate::report::markdown_table(
        &[
            "scenario",
            "plant",
            "pose",
            "speed error (m/s)",
            "turn-rate error (rad/s)",
            "tracking error (m)",
            "formation error (m)",
            "a1 error",
            "a2 error",
        ],
        &kin,
    ));
    s.push_str("\nTorque layer: adapting / not adapting\n\n");
    s.push_str(&crate::report::markdown_table(
        &[
            "scenario",
            "plant",
            "pose",
            "wheel-speed error (rad/s)",
            "tracking error (m)",
            "formation error (m)",
            "M11 error",
            "M12 error",
            "P3 error",
        ],
        &torque,
    ));
    s
}

/// The share of its own error a layer must remove in every case it applies to (speed and turn-rate
/// errors for the kinematic layer, the wheel-speed error for the torque layer).
pub const MIN_CUT: f64 = 0.3;
/// The turn-rate and a2 targets apply where each robot turned at least this much over a run, rad: a2 is
/// learnt from turning, and a team that drives straight gives it nothing to learn from.
pub const MIN_TURNING_RAD: f64 = std::f64::consts::TAU;

/// One target on one case: what it asks and whether it held.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TargetCheck {
    pub case: String,
    pub target: String,
    pub with: f64,
    pub without: f64,
    pub passed: bool,
}

/// The study's targets, checked on its rows:
/// - every case with a wheel error: the kinematic layer cuts the speed error by [`MIN_CUT`] and a1 ends
///   at most half as far from the plant's value as it started; where the robots turn
///   ([`MIN_TURNING_RAD`]), the same for the turn-rate error and a2;
/// - every case with a mass or torque error: the torque layer cuts the wheel-speed error by
///   [`MIN_CUT`], and M11 ends at most half as far from the plant's value as it started;
/// - the built-in, seen through ground truth: each layer lowers the formation error (through `fused`
///   the formation error is dominated by how the gap passage goes, which varies from seed to seed more
///   than either layer moves it: see `docs/REPRODUCTION.md`);
/// - no collisions, and every run that reaches the goal without adaptation reaches it with.
pub fn check(rows: &[AdaptRow]) -> Vec<TargetCheck> {
    let mut out = Vec::new();
    for r in rows {
        let case = format!(
            "{}, {}, {}",
            r.case.scenario,
            r.case.plant.name,
            pose(r.case.localization)
        );
        let mut push = |target: &str, with: f64, without: f64, passed: bool| {
            out.push(TargetCheck {
                case: case.clone(),
                target: target.to_owned(),
                with,
                without,
                passed,
            });
        };
        let (on, k_off, t_off) = (&r.both, &r.kinematic_off, &r.torque_off);
        if r.case.plant.kinematic() {
            let turns = k_off.turned_rad >= MIN_TURNING_RAD;
            let mut errors = vec![("speed error", on.speed_error_rms, k_off.speed_error_rms)];
            if turns {
                errors.push(("turn-rate error", on.turn_error_rms, k_off.turn_error_rms));
            }
            for (name, with, without) in errors {
                push(
                    &format!("kinematic layer cuts the {name} by {}", pct(MIN_CUT)),
                    with,
                    without,
                    AdaptRow::cut(with, without) >= MIN_CUT,
                );
            }
            push(
                "a1 converges halfway",
                on.a1_error_end,
                r.a1_error_start,
                on.a1_error_end <= 0.5 * r.a1_error_start,
            );
            if turns {
                push(
                    "a2 converges halfway",
                    on.a2_error_end,
                    r.a2_error_start,
                    on.a2_error_end <= 0.5 * r.a2_error_start,
                );
            }
        }
        if r.case.plant.dynamic() {
            push(
                &format!("torque layer cuts the wheel-speed error by {}", pct(MIN_CUT)),
                on.wheel_error_rms,
                t_off.wheel_error_rms,
                AdaptRow::cut(on.wheel_error_rms, t_off.wheel_error_rms) >= MIN_CUT,
            );
            push(
                "M11 converges halfway",
                on.p_error_end[0],
                r.p_error_start[0],
                on.p_error_end[0] <= 0.5 * r.p_error_start[0],
            );
        }
        if r.case.scenario == BUILTIN && r.case.localization == Localization::GroundTruth {
            for (layer, without) in [("kinematic", k_off), ("torque", t_off)] {
                push(
                    &format!("the {layer} layer lowers the formation error"),
                    on.formation_error_rms,
                    without.formation_error_rms,
                    on.formation_error_rms < without.formation_error_rms,
                );
            }
        }
        let collisions = on.collisions + k_off.collisions + t_off.collisions;
        push("no collisions", collisions, 0.0, collisions == 0.0);
        let reached_without = k_off.reached_goal.min(t_off.reached_goal);
        push(
            "reaches the goal wherever it does without adapting",
            on.reached_goal,
            reached_without,
            on.reached_goal >= reached_without,
        );
    }
    out
}

/// One line per missed target, then a count.
pub fn verdict(checks: &[TargetCheck]) -> String {
    let mut s = String::new();
    for c in checks.iter().filter(|c| !c.passed) {
        s.push_str(&format!(
            "MISSED {}: {} (with {:.4}, without {:.4})\n",
            c.case, c.target, c.with, c.without
        ));
    }
    let held = checks.iter().filter(|c| c.passed).count();
    s.push_str(&format!("targets: {held} of {} held\n", checks.len()));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cases_cover_both_layers_and_both_poses() {
        let cases = cases().unwrap();
        assert_eq!(cases.len(), 2 + SCENARIOS.len() * PLANTS.len() * 2);
        assert!(
            cases[0].plant.kinematic() && cases[0].plant.dynamic(),
            "the built-in is off in both ways"
        );
        assert!(PLANTS.iter().any(|p| p.kinematic() && !p.dynamic()));
        assert!(PLANTS.iter().any(|p| p.dynamic() && !p.kinematic()));
    }

    #[test]
    fn an_ablation_switches_off_only_its_layer() {
        let case = &cases().unwrap()[0];
        let both = case.scenario(0, Ablation::Both).unwrap();
        let k = case.scenario(0, Ablation::KinematicOff).unwrap();
        let t = case.scenario(0, Ablation::TorqueOff).unwrap();
        assert_eq!(k.control.kinematic_law, KinematicLaw::Off);
        assert_eq!(k.control.gamma_p, both.control.gamma_p);
        assert_eq!(t.control.kinematic_law, KinematicLaw::Motion);
        assert_eq!((t.control.gamma_p, t.control.gamma3, t.control.gamma4), (0.0, 0.0, 0.0));
        assert_eq!(
            case.scenario(1, Ablation::Both).unwrap().seed,
            both.seed.wrapping_add(1)
        );
    }
}

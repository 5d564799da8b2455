//! How an obstacle moves (`[[obstacles]] motion = { kind = ... }`, docs/METHOD.md §4.5): a translation
//! of its shape as the scenario writes it, `offset(t)`, and its velocity `offset'(t)`. The shape does not
//! turn. At `t = 0` every motion's offset is zero except an oscillation's with a phase: the shape as
//! written is where the obstacle starts (or the centre it swings about).

use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// An obstacle's motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub enum Motion {
    /// A constant velocity `[vx, vy]`, m/s.
    Velocity { velocity: [f64; 2] },
    /// A closed loop through `offsets` (from the shape as written, which is the loop's first corner, at
    /// `[0, 0]`), driven at `speed` m/s and started again at the end.
    Loop { offsets: Vec<[f64; 2]>, speed: f64 },
    /// `offset = amplitude sin(2 pi t / period + phase)`: a swing along `amplitude` (m) about the
    /// shape as written, `period` s, `phase` rad (default 0).
    Oscillate {
        amplitude: [f64; 2],
        period: f64,
        #[serde(default)]
        phase: f64,
    },
}

/// The fastest an obstacle may move, m/s (validation).
pub const MAX_SPEED: f64 = 100.0;

/// Every kind of motion by its name, in the order the docs and the random scenarios list them.
pub const KINDS: [&str; 3] = ["velocity", "loop", "oscillate"];

impl Motion {
    /// The kind's name, as the scenario file writes it.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Velocity { .. } => KINDS[0],
            Self::Loop { .. } => KINDS[1],
            Self::Oscillate { .. } => KINDS[2],
        }
    }

    /// The loop's corners, its first at the origin.
    fn corners(offsets: &[[f64; 2]]) -> impl Iterator<Item = DVec2> + '_ {
        std::iter::once(DVec2::ZERO).chain(offsets.iter().map(|&p| DVec2::from(p)))
    }

    /// The loop's length, m (0 for a loop that goes nowhere).
    fn loop_length(offsets: &[[f64; 2]]) -> f64 {
        let mut corners = Self::corners(offsets).peekable();
        let mut length = 0.0;
        while let Some(a) = corners.next() {
            let b = corners.peek().copied().unwrap_or(DVec2::ZERO);
            length += a.distance(b);
        }
        length
    }

    /// The offset and the velocity at time `t` (s).
    pub fn at(&self, t: f64) -> (DVec2, DVec2) {
        match self {
            Self::Velocity { velocity } => {
                let v = DVec2::from(*velocity);
                (v * t, v)
            }
            Self::Loop { offsets, speed } => {
                let length = Self::loop_length(offsets);
                if length <= 0.0 || *speed <= 0.0 {
                    return (DVec2::ZERO, DVec2::ZERO);
                }
                let mut s = (speed * t).rem_euclid(length);
                let mut corners = Self::corners(offsets).peekable();
                while let Some(a) = corners.next() {
                    let b = corners.peek().copied().unwrap_or(DVec2::ZERO);
                    let leg = a.distance(b);
                    if s <= leg && leg > 0.0 {
                        let dir = (b - a) / leg;
                        return (a + dir * s, dir * *speed);
                    }
                    s -= leg;
                }
                (DVec2::ZERO, DVec2::ZERO)
            }
            Self::Oscillate {
                amplitude,
                period,
                phase,
            } => {
                let amp = DVec2::from(*amplitude);
                let w = TAU / period;
                let arg = w * t + phase;
                (amp * arg.sin(), amp * (w * arg.cos()))
            }
        }
    }

    /// The fastest the obstacle ever moves, m/s.
    pub fn max_speed(&self) -> f64 {
        match self {
            Self::Velocity { velocity } => DVec2::from(*velocity).length(),
            Self::Loop { speed, .. } => *speed,
            Self::Oscillate { amplitude, period, .. } => DVec2::from(*amplitude).length() * TAU / period,
        }
    }

    /// Every offset the motion reaches is within this box (min, max) until time `horizon` (s): the
    /// region its shape sweeps is its box moved over this one.
    pub fn reach(&self, horizon: f64) -> (DVec2, DVec2) {
        match self {
            Self::Velocity { velocity } => {
                let end = DVec2::from(*velocity) * horizon;
                (end.min(DVec2::ZERO), end.max(DVec2::ZERO))
            }
            Self::Loop { offsets, .. } => {
                Self::corners(offsets).fold((DVec2::ZERO, DVec2::ZERO), |(lo, hi), p| (lo.min(p), hi.max(p)))
            }
            Self::Oscillate { amplitude, .. } => {
                let a = DVec2::from(*amplitude).abs();
                (-a, a)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_loop_goes_round_at_its_speed_and_comes_back() {
        let m = Motion::Loop {
            offsets: vec![[2.0, 0.0], [2.0, 1.0]],
            speed: 0.5,
        };
        // Corners 0 -> (2,0) -> (2,1) -> 0: legs 2, 1 and sqrt 5.
        let length = 3.0 + 5f64.sqrt();
        let (p, v) = m.at(1.0);
        assert!((p - DVec2::new(0.5, 0.0)).length() < 1e-12 && (v - DVec2::new(0.5, 0.0)).length() < 1e-12);
        let (p, v) = m.at(5.0);
        assert!((p - DVec2::new(2.0, 0.5)).length() < 1e-12 && (v - DVec2::new(0.0, 0.5)).length() < 1e-12);
        assert!(m.at(length / 0.5).0.length() < 1e-9, "back at the start after one lap");
        assert!(m.at(length / 0.5 + 1.0).0.distance(DVec2::new(0.5, 0.0)) < 1e-9);
        assert_eq!(m.max_speed(), 0.5);
    }

    #[test]
    fn the_velocity_is_the_offsets_derivative() {
        let motions = [
            Motion::Velocity { velocity: [0.3, -0.1] },
            Motion::Loop {
                offsets: vec![[1.0, 1.0], [-1.0, 2.0]],
                speed: 0.4,
            },
            Motion::Oscillate {
                amplitude: [1.5, 0.5],
                period: 7.0,
                phase: 0.3,
            },
        ];
        for m in &motions {
            for k in 0..200 {
                let t = 0.173 * k as f64;
                let h = 1e-6;
                let numeric = (m.at(t + h).0 - m.at(t - h).0) / (2.0 * h);
                let (_, v) = m.at(t);
                // A loop's corners are kinks: skip the steps that straddle one.
                if (m.at(t + h).1 - m.at(t - h).1).length() > 1e-6 {
                    continue;
                }
                assert!(
                    (numeric - v).length() < 1e-5,
                    "{} at {t}: {numeric} against {v}",
                    m.kind()
                );
                assert!(v.length() <= m.max_speed() + 1e-9);
                let (lo, hi) = m.reach(t.max(1.0));
                let p = m.at(t).0;
                if !matches!(m, Motion::Velocity { .. }) || t <= 1.0 {
                    assert!(
                        p.cmpge(lo - 1e-9).all() && p.cmple(hi + 1e-9).all(),
                        "{} at {t}",
                        m.kind()
                    );
                }
            }
        }
    }
}

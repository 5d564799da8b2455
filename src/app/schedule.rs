//! When the window runs egui. Laying the panels out and tessellating them costs milliseconds of CPU
//! a frame, so while only the simulation moves what they show the window lays them out at most every
//! [`UI_PERIOD`] and paints the last meshes again in between:
//!
//! - after any input event, when egui asked for a repaint (an animation, a tooltip's delay), on a
//!   screenshot frame: on the next frame;
//! - while only the simulation changes what the panels show: at most every [`UI_PERIOD`], so the
//!   panels' numbers and plots refresh at 10 Hz while the map moves every frame.

use std::time::{Duration, Instant};

/// The longest the panels go without being laid out again while the simulation moves on (10 Hz).
pub const UI_PERIOD: Duration = Duration::from_millis(100);

/// When the window runs egui: see the module documentation.
#[derive(Clone, Debug, Default)]
pub struct UiSchedule {
    /// When egui last ran and the simulated time it showed.
    last: Option<(Instant, f64)>,
    /// When egui asked to run again (`None`: it did not).
    due: Option<Instant>,
    /// Something egui has not seen yet happened (an input event, a change made outside it).
    dirty: bool,
}

impl UiSchedule {
    /// Something egui must see happened: it runs on the next frame.
    pub fn touch(&mut self) {
        self.dirty = true;
    }

    /// Must egui run for the frame at `now`, with the simulation at `world_time`?
    pub fn due(&self, now: Instant, world_time: f64) -> bool {
        let Some((ran, shown)) = self.last else {
            return true;
        };
        self.dirty
            || self.due.is_some_and(|d| now >= d)
            // An exact comparison: any step taken since is news (including one back to time 0).
            || (world_time.to_bits() != shown.to_bits() && now.duration_since(ran) >= UI_PERIOD)
    }

    /// egui ran at `now` showing `world_time` and asked to run again after `repaint_delay`
    /// (`Duration::MAX`: only on input).
    pub fn ran(&mut self, now: Instant, world_time: f64, repaint_delay: Duration) {
        self.last = Some((now, world_time));
        self.due = now.checked_add(repaint_delay);
        self.dirty = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn egui_runs_first_on_input_when_asked_and_at_ten_hertz_while_only_time_moves() {
        let t0 = Instant::now();
        let ms = |n: u64| t0 + Duration::from_millis(n);
        let mut s = UiSchedule::default();
        assert!(s.due(t0, 0.0), "the first frame lays out");
        s.ran(t0, 0.0, Duration::MAX);
        assert!(!s.due(ms(500), 0.0), "nothing changed: the last meshes stand");
        assert!(!s.due(ms(99), 0.5), "time moved, within the period");
        assert!(s.due(ms(100), 0.5), "time moved, a period on");
        s.ran(ms(100), 0.5, Duration::MAX);
        assert!(!s.due(ms(150), 0.6));
        s.touch();
        assert!(s.due(ms(150), 0.6), "input is answered on the next frame");
        s.ran(ms(150), 0.6, Duration::from_millis(20));
        assert!(!s.due(ms(169), 0.6));
        assert!(s.due(ms(170), 0.6), "egui's own repaint request");
        s.ran(ms(170), 0.6, Duration::ZERO);
        assert!(s.due(ms(170), 0.6), "an animation runs every frame");
        s.ran(ms(171), 0.6, Duration::MAX);
        assert!(!s.due(ms(10_000), 0.6), "paused: only input wakes it");
        assert!(s.due(ms(10_000), 0.0), "a reset to time 0 shows");
    }
}

//! `--exercise-window`: the steps CI drives a real window through (resize, minimise, restore, the
//! timeline, a reference and a preview), each logged on stderr for `.ci/run` to check.

use super::gfx::Gfx;
use super::{App, reference};
use crate::sim::World;

/// The window exercise of `--exercise-window`: after presented frame 10 the window is resized to
/// 800 x 600 (logical); after frame 20 it is minimised, which reaches the app as a 0 x 0 size (winit's
/// `Resized(0, 0)`, sent here as the window manager would: Xvfb has none), and stays so for 10 redraws,
/// none of which may draw; then it is restored and, after frame 30, resized back to the size asked for.
/// After frame 36 the timeline is scrubbed to half the run so far, and the World shown is checked bit
/// for bit against a fresh run stepped as far; after frame 40 it goes back to the newest instant and
/// plays on; after frame 42 the run is pinned as a reference, K2 raised by half and the live run re-run
/// to where it was, with the reference's ghosts drawn; after frame 44 a preview of K2 runs to its end.
/// Each step is logged on stderr.
#[derive(Debug)]
pub(super) struct Exercise {
    /// Redraws left while minimised, once minimised.
    pub(super) minimised_left: Option<u32>,
    pub(super) restored: bool,
}

impl App {
    /// A redraw while minimised: counts the redraws down and restores the window after the last.
    pub(super) fn exercise_minimised(&mut self, gfx: &mut Gfx) {
        let Some(ex) = self.exercise.as_mut() else {
            return;
        };
        let Some(left) = ex.minimised_left.as_mut() else {
            return;
        };
        *left = left.saturating_sub(1);
        if *left == 0 && !ex.restored {
            ex.restored = true;
            gfx.window.set_minimized(false);
            let size = gfx.window.inner_size();
            eprintln!("exercise: restored to {}x{}", size.width, size.height);
            gfx.resize(size);
        }
    }

    /// The `--exercise-window` step due after presented frame `index` (0-based).
    pub(super) fn exercise_step(&mut self, index: u64) {
        if self.exercise.is_some() {
            self.exercise_timeline(index);
        }
        let (Some(ex), Some(gfx)) = (self.exercise.as_mut(), self.gfx.as_mut()) else {
            return;
        };
        match index {
            10 => {
                eprintln!("exercise: resize to 800x600");
                let _ = gfx.window.request_inner_size(winit::dpi::LogicalSize::new(800, 600));
            }
            20 => {
                eprintln!("exercise: minimise (surface 0x0) for 10 redraws");
                gfx.window.set_minimized(true);
                ex.minimised_left = Some(10);
                gfx.resize(winit::dpi::PhysicalSize::new(0, 0));
            }
            30 => {
                let (w, h) = self.opts.size;
                eprintln!("exercise: resize back to {w}x{h}");
                let _ = gfx.window.request_inner_size(winit::dpi::LogicalSize::new(w, h));
            }
            _ => {}
        }
    }

    /// The timeline's part of the exercise: scrub back, compare with a fresh run, go back to the end.
    fn exercise_timeline(&mut self, index: u64) {
        let st = &mut self.state;
        match index {
            36 => {
                let step = st.timeline.end_step() / 2;
                st.scrub_to(step);
                let mut fresh = match World::new(st.timeline.world_at(0).scenario) {
                    Ok(w) => w,
                    Err(e) => return eprintln!("exercise: scrub failed: {e}"),
                };
                while fresh.steps < step {
                    fresh.step();
                }
                let bits = |w: &World| -> Vec<[u64; 3]> {
                    let b = |p: &crate::sim::robot::Pose| [p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()];
                    w.robots.iter().map(|r| b(&r.pose)).collect()
                };
                let same = bits(&st.world) == bits(&fresh) && st.world.steps == step;
                eprintln!(
                    "exercise: scrubbed to step {step} (t = {:.2} s), poses {} a fresh run",
                    st.world.time,
                    if same { "match" } else { "DIFFER FROM" }
                );
            }
            40 => {
                st.scrub_to(st.timeline.end_step());
                st.playing = true;
                eprintln!("exercise: back to step {} and playing", st.world.steps);
            }
            42 => {
                st.pin_reference();
                st.wait_background();
                let recorded = st
                    .reference
                    .as_ref()
                    .and_then(|r| r.track())
                    .map_or(0, |t| t.samples.len());
                eprintln!("exercise: pinned a reference, {recorded} samples recorded");
                st.scenario.control.k2 *= 1.5;
                st.retune();
                st.wait_background();
                let ghosts = st
                    .scene()
                    .lines
                    .iter()
                    .filter(|l| l.color[3] == reference::GHOST_ALPHA)
                    .count();
                eprintln!(
                    "exercise: re-ran to step {} with K2 = {}, {ghosts} ghost lines drawn",
                    st.world.steps, st.world.scenario.control.k2
                );
                st.playing = true;
            }
            44 => {
                st.start_preview();
                if let Some(p) = st.preview.as_mut() {
                    p.wait();
                    let shown: Vec<String> = p
                        .points(st.preview_metric)
                        .iter()
                        .map(|(v, m)| format!("{v}: {}", m.map_or("n/a".to_owned(), |m| format!("{m:.3}"))))
                        .collect();
                    eprintln!(
                        "exercise: previewed {} at {} values ({})",
                        &p.key,
                        shown.len(),
                        shown.join(", ")
                    );
                }
            }
            _ => {}
        }
    }
}

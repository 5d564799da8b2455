//! The panels that set one run beside another or beside its own past: the metrics (live, and the
//! pinned reference's at the same time with the difference), the Reference panel, the what-if Preview
//! and the timeline under the map. Plain functions of `&mut Ui` and [`AppState`], like
//! [`super::panels`], which lays them out.

use super::preview::PreviewMetric;
use super::reference::Metrics;
use super::state::AppState;
use crate::sim::ranges;
use egui::{Slider, SliderClamping, Ui};

/// Safety and formation metrics of the run so far; with a pinned reference, the reference's at the
/// same sim time beside them and the difference (live minus reference).
pub fn metrics(ui: &mut Ui, state: &AppState) {
    let w = &state.world;
    let st = &w.stats;
    let metres = |x: f64| {
        if x.is_finite() {
            format!("{x:.3} m")
        } else {
            "–".to_owned()
        }
    };
    let value = |x: f64, in_m: bool| if in_m { metres(x) } else { format!("{x:.0}") };
    let reference = state
        .reference
        .as_ref()
        .and_then(|r| r.track())
        .and_then(|t| t.at(w.time))
        .map(|s| s.metrics);
    let columns = if reference.is_some() { 4 } else { 2 };
    egui::Grid::new("metrics")
        .num_columns(columns)
        .striped(true)
        .show(ui, |ui| {
            if reference.is_some() {
                for h in ["", "live", "reference", "Δ"] {
                    ui.strong(h);
                }
                ui.end_row();
            }
            let live = Metrics::of(w);
            let theirs = reference.map(|m| m.rows());
            for (k, (name, x, in_m)) in live.rows().into_iter().enumerate() {
                ui.label(name);
                ui.label(value(x, in_m));
                if let Some(rows) = &theirs {
                    let r = rows[k].1;
                    ui.label(value(r, in_m));
                    let d = x - r;
                    ui.label(if d.is_finite() && d != 0.0 {
                        format!("{d:+.3}")
                    } else {
                        "0".to_owned()
                    });
                }
                ui.end_row();
            }
            let mut row = |k: &str, v: String| {
                ui.label(k);
                ui.label(v);
                ui.end_row();
            };
            if w.scenario.noise.localization.dead_reckoned() {
                let drift_now = w.robots.iter().map(|r| r.drift()).fold(0.0, f64::max);
                row("drift now / max", format!("{drift_now:.3} / {:.3} m", st.drift_max));
            }
            row(
                "formed at",
                st.formed_at.map_or("–".to_owned(), |t| format!("{t:.2} s")),
            );
            row("a now", crate::scene::sizes_text(w, 3));
        });
    if !w.switch_events.is_empty() {
        let recent: Vec<String> = w
            .switch_events
            .iter()
            .rev()
            .take(5)
            .map(|e| format!("{:.2} s", e.time))
            .collect();
        ui.label(format!("latest switches: {}", recent.join(", ")));
    }
}

/// Reference: pin the current run as the reference, clear it, and what differs from it.
pub fn reference(ui: &mut Ui, state: &mut AppState) {
    ui.horizontal(|ui| {
        if ui
            .button("Pin as reference")
            .on_hover_text("keep this run to compare with: a change then re-runs from t = 0")
            .clicked()
        {
            state.pin_reference();
        }
        if state.reference.is_some() && ui.button("Clear").clicked() {
            state.clear_reference();
        }
    });
    if state.rerun.is_some() {
        ui.label("re-running from t = 0 with the change…");
    }
    let Some(r) = &state.reference else {
        ui.weak("no reference pinned");
        return;
    };
    if r.track().is_none() {
        ui.label("recording the reference…");
    }
    let diff = r.differences(&state.scenario);
    if diff.is_empty() {
        ui.weak("same parameters as the reference");
    } else {
        ui.label("changed from the reference:");
        for d in diff.iter().take(6) {
            ui.monospace(d);
        }
        if diff.len() > 6 {
            ui.weak(format!("and {} more", diff.len() - 6));
        }
    }
}

/// What-if preview: a parameter, a metric, a small sweep around the parameter's value in the
/// background, and its chart (the current value marked; a click on the chart sets the value nearest
/// the click). A slider's context menu, or V while the pointer is on it, previews its own field
/// ([`request_preview`]).
pub fn preview(ui: &mut Ui, state: &mut AppState) {
    egui::ComboBox::from_label("parameter")
        .selected_text(state.preview_key.as_str())
        .height(400.0)
        .show_ui(ui, |ui| {
            for f in ranges::ALL {
                ui.selectable_value(&mut state.preview_key, f.key.to_owned(), f.key);
            }
        });
    egui::ComboBox::from_label("metric")
        .selected_text(state.preview_metric.label())
        .show_ui(ui, |ui| {
            for m in PreviewMetric::ALL {
                ui.selectable_value(&mut state.preview_metric, m, m.label());
            }
        });
    if ui
        .button("Preview")
        .on_hover_text("run the scenario to its end at five values around this one, in the background")
        .clicked()
    {
        state.start_preview();
    }
    let Some(p) = &state.preview else {
        return;
    };
    let (done, all) = p.progress();
    ui.weak(format!("{}: {done} of {all} runs done", p.key));
    let points: Vec<[f64; 2]> = p
        .points(state.preview_metric)
        .into_iter()
        .filter_map(|(v, m)| Some([v, m?]))
        .collect();
    let (key, current) = (p.key.clone(), p.current);
    let shown = egui_plot::Plot::new("preview_chart")
        .height(140.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .x_axis_label(key.as_str())
        .show(ui, |plot| {
            plot.vline(egui_plot::VLine::new("current", current));
            plot.line(egui_plot::Line::new(state.preview_metric.label(), points.clone()));
            plot.points(egui_plot::Points::new("runs", points.clone()).radius(4.0));
            plot.pointer_coordinate()
        });
    if shown.response.clicked()
        && let Some(at) = shown.inner
        && let Some(nearest) = points
            .iter()
            .min_by(|a, b| (a[0] - at.x).abs().total_cmp(&(b[0] - at.x).abs()))
    {
        state.set_value(&key, nearest[0]);
    }
}

/// The timeline under the map: a scrubber over the run so far (drag to any past instant; play goes
/// on from there), the buttons of the arrow keys and Home / End, and what the snapshots hold.
pub fn timeline(ui: &mut Ui, state: &mut AppState) {
    let (start, end) = (state.timeline.start_time(), state.timeline.end_time());
    ui.horizontal(|ui| {
        if ui.button("|<").on_hover_text("the start (Home)").clicked() {
            state.scrub_to(state.timeline.start_step());
        }
        if ui.button("<").on_hover_text("a step back (left arrow)").clicked() {
            state.step_back();
        }
        if ui.button(">").on_hover_text("a step on (right arrow)").clicked() {
            state.step_once();
        }
        if ui.button(">|").on_hover_text("the newest instant (End)").clicked() {
            state.scrub_to(state.timeline.end_step());
        }
        let mut t = state.world.time;
        let width = (ui.available_width() - 300.0).max(80.0);
        ui.spacing_mut().slider_width = width;
        let scrub = ui.add(
            Slider::new(&mut t, start..=end.max(start + 1e-9))
                .text("t")
                .suffix(" s")
                .fixed_decimals(2)
                .clamping(SliderClamping::Always),
        );
        if scrub.changed() {
            state.scrub_to_time(t);
        }
        let tl = &state.timeline;
        ui.weak(format!(
            "{} snapshots, {:.2} MB, every {:.2} s",
            tl.snapshot_count(),
            tl.bytes() as f64 / 1e6,
            tl.interval_steps() as f64 * state.world.dt()
        ))
        .on_hover_text("copies of the run kept for the scrubber, at most 256 MB");
    });
}

/// The egui memory slot a slider writes its field's key to when the user asks to preview it.
fn preview_request_id() -> egui::Id {
    egui::Id::unique("vrcsim_preview_request")
}

/// Offers a preview of the field `key` on a slider's `response`: "Preview around this value" in its
/// context menu (right click), or V while the pointer is on it. The request is taken by
/// [`take_preview_request`] after the panels are drawn.
pub fn request_preview(ui: &Ui, response: &egui::Response, key: &str) {
    let mut asked = response.hovered() && ui.input(|i| i.key_pressed(egui::Key::V));
    response.context_menu(|ui| {
        if ui.button("Preview around this value").clicked() {
            asked = true;
            ui.close();
        }
    });
    if asked {
        ui.ctx()
            .data_mut(|d| d.insert_temp(preview_request_id(), key.to_owned()));
    }
}

/// Starts the preview a slider asked for this frame, if any.
pub fn take_preview_request(ui: &Ui, state: &mut AppState) {
    if let Some(key) = ui.ctx().data_mut(|d| d.remove_temp::<String>(preview_request_id())) {
        state.preview_key = key;
        state.start_preview();
    }
}

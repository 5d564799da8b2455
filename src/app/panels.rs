//! The sandbox's panels: plain functions of `&mut Ui` and [`AppState`], no GPU resources, so tests
//! drive them headless with egui_kittest exactly as the window does.
//!
//! Sliders carry their unit and keep to the field's valid range (`Scenario::validate`,
//! docs/scenarios.md); a tunable applies at once through `World::retune`, a structural edit
//! (scenario, seed, followers) rebuilds the World. [`frame`] lays out the whole window: controls on
//! the left, view and metrics on the right, plots at the bottom, the map in the middle.

use super::compare;
pub use super::compare::{metrics, preview, reference, timeline};
use super::input;
use super::plots::{self, PlotKind};
use super::sensing;
use super::state::{AppState, SPEED_RANGE};
use crate::sim::scenario::BUILTINS;
use crate::sim::{ControlLevel, KinematicLaw, Switching, method, ranges};
use egui::{CollapsingHeader, ScrollArea, Slider, SliderClamping, Ui};
use std::ops::RangeInclusive;

/// Width of the left and right panels, points.
pub const SIDE_PANEL_WIDTH: f32 = 300.0;

/// The whole window: side panels, plots and the map (shown as `map` says). Also handles the keyboard
/// shortcuts and files dropped on the window.
pub fn frame(ui: &mut Ui, state: &mut AppState, plot_kind: &mut PlotKind, map: input::MapSource) {
    shortcuts(ui, state);
    dropped_files(ui, state);
    egui::Panel::left("controls")
        .default_size(SIDE_PANEL_WIDTH)
        .show(ui, |ui| controls(ui, state));
    egui::Panel::right("view_metrics").default_size(230.0).show(ui, |ui| {
        ScrollArea::vertical().show(ui, |ui| {
            section(ui, "Metrics", |ui| metrics(ui, state));
            section(ui, "Reference", |ui| reference(ui, state));
            section(ui, "Preview", |ui| preview(ui, state));
            section(ui, "View", |ui| view(ui, state));
        });
    });
    egui::Panel::bottom("plots")
        .resizable(true)
        .default_size(230.0)
        .min_size(160.0)
        .show(ui, |ui| plots_panel(ui, state, plot_kind));
    egui::Panel::bottom("timeline").show(ui, |ui| timeline(ui, state));
    egui::CentralPanel::no_frame().show(ui, |ui| input::map_view(ui, state, map));
    compare::take_preview_request(ui, state);
}

/// Space: play/pause; R: reset; S or right arrow: single step; left arrow: a step back in the
/// timeline; Home / End: its start / end; F: fit the view; F12 or P: screenshot. Ignored while a
/// text field has the keyboard.
pub fn shortcuts(ui: &Ui, state: &mut AppState) {
    if ui.ctx().egui_wants_keyboard_input() {
        return;
    }
    let (left, home, end) = ui.input(|i| {
        (
            i.key_pressed(egui::Key::ArrowLeft),
            i.key_pressed(egui::Key::Home),
            i.key_pressed(egui::Key::End),
        )
    });
    if left {
        state.step_back();
    }
    if home {
        state.scrub_to(state.timeline.start_step());
    }
    if end {
        state.scrub_to(state.timeline.end_step());
    }
    let (space, r, s, f, shot) = ui.input(|i| {
        (
            i.key_pressed(egui::Key::Space),
            i.key_pressed(egui::Key::R),
            i.key_pressed(egui::Key::S) || i.key_pressed(egui::Key::ArrowRight),
            i.key_pressed(egui::Key::F),
            i.key_pressed(egui::Key::F12) || i.key_pressed(egui::Key::P),
        )
    });
    if space {
        state.toggle_play();
    }
    if r {
        state.reset();
    }
    if s {
        state.step_once();
    }
    if f {
        state.fit_pending = true;
    }
    if shot {
        state.screenshot_requested = true;
    }
}

/// A `.toml` file dropped on the window opens as the scenario; an image (PNG, PGM) or a map_server YAML
/// file as the current scenario's map.
pub fn dropped_files(ui: &Ui, state: &mut AppState) {
    let dropped = ui.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_owned()));
    if let Some(path) = dropped {
        let p = path.to_string_lossy().into_owned();
        state.open_path.clone_from(&p);
        state.open(&p);
    }
}

/// The left panel: scenario, playback and every tunable.
pub fn controls(ui: &mut Ui, state: &mut AppState) {
    ScrollArea::vertical().show(ui, |ui| {
        ui.set_min_width(SIDE_PANEL_WIDTH - 20.0);
        section(ui, "Scenario", |ui| scenario(ui, state));
        section(ui, "Playback", |ui| playback(ui, state));
        section(ui, "Formation", |ui| formation(ui, state));
        section(ui, "Controller", |ui| controller(ui, state));
        section(ui, "Sensing", |ui| sensing::sensing(ui, state));
        section(ui, "Potential field", |ui| potential(ui, state));
        section(ui, "Noise and localisation", |ui| sensing::noise(ui, state));
    });
}

fn section(ui: &mut Ui, title: &str, body: impl FnOnce(&mut Ui)) {
    CollapsingHeader::new(title).default_open(true).show(ui, body);
}

/// A slider over field `key`'s valid range (`sim::ranges`) with its unit, which offers a preview of
/// the field ([`compare::request_preview`]); true when the user changed it.
pub(super) fn slider(
    ui: &mut Ui,
    key: &str,
    value: &mut f64,
    range: RangeInclusive<f64>,
    label: &str,
    unit: &str,
) -> bool {
    let r = ui.add(
        Slider::new(value, range)
            .text(label)
            .suffix(unit)
            .clamping(SliderClamping::Always),
    );
    compare::request_preview(ui, &r, key);
    r.changed()
}

/// [`slider`] on a logarithmic scale, for ranges spanning decades (gains up to 1e4).
pub(super) fn log_slider(
    ui: &mut Ui,
    key: &str,
    value: &mut f64,
    range: RangeInclusive<f64>,
    label: &str,
    unit: &str,
) -> bool {
    let smallest = (*range.end() * 1e-6).max(1e-9);
    let r = ui.add(
        Slider::new(value, range)
            .text(label)
            .suffix(unit)
            .logarithmic(true)
            .smallest_positive(smallest)
            .clamping(SliderClamping::Always),
    );
    compare::request_preview(ui, &r, key);
    r.changed()
}

/// Scenario: pick a built-in, open a file, seed, reset, save.
pub fn scenario(ui: &mut Ui, state: &mut AppState) {
    let mut pick = None;
    egui::ComboBox::from_label("Built-in")
        .selected_text(state.source.clone())
        .show_ui(ui, |ui| {
            for (name, _) in BUILTINS {
                if ui.selectable_label(state.source == *name, *name).clicked() {
                    pick = Some((*name).to_owned());
                }
            }
        });
    if let Some(name) = pick {
        state.open(&name);
    }
    ui.horizontal(|ui| {
        ui.add(
            egui::TextEdit::singleline(&mut state.open_path)
                .hint_text("scenario or map path")
                .desired_width(190.0),
        );
        if ui.button("Open").clicked() {
            let p = state.open_path.clone();
            state.open(&p);
        }
    });
    ui.label(
        egui::RichText::new("or drop a .toml, .png, .pgm or .yaml file on the window")
            .small()
            .weak(),
    );
    ui.horizontal(|ui| {
        let label = ui.label("Seed");
        let mut seed = state.scenario.seed;
        if ui.add(egui::DragValue::new(&mut seed)).labelled_by(label.id).changed() {
            state.set_seed(seed);
        }
        if ui.button("Reset").clicked() {
            state.reset();
        }
        if ui.button("Fit view").clicked() {
            state.fit_pending = true;
        }
    });
    ui.horizontal(|ui| {
        ui.add(
            egui::TextEdit::singleline(&mut state.save_path)
                .hint_text("file to save")
                .desired_width(170.0),
        );
        if ui.button("Save as TOML").clicked() {
            let path = std::path::PathBuf::from(&state.save_path);
            match state.save_toml(&path) {
                Ok(()) => state.info(format!("saved {}", path.display())),
                Err(e) => state.fail(format!("{}: cannot save: {e}", path.display())),
            }
        }
    });
    ui.horizontal(|ui| {
        ui.add(
            egui::TextEdit::singleline(&mut state.mcap_path)
                .hint_text("file to export")
                .desired_width(170.0),
        );
        if ui
            .button("Export MCAP")
            .on_hover_text("the run so far, with every edit, for Foxglove")
            .clicked()
        {
            let path = std::path::PathBuf::from(&state.mcap_path);
            match state.export_mcap(&path) {
                Ok(()) => state.info(format!("exported {}", path.display())),
                Err(e) => state.fail(e),
            }
        }
    });
    if let Some(st) = &state.status {
        let color = if st.error {
            ui.visuals().error_fg_color
        } else {
            ui.visuals().weak_text_color()
        };
        ui.label(egui::RichText::new(&st.text).color(color));
    }
}

/// Playback: play/pause, step, reset, speed, sim time.
pub fn playback(ui: &mut Ui, state: &mut AppState) {
    ui.horizontal(|ui| {
        if ui.button(if state.playing { "Pause" } else { "Play" }).clicked() {
            state.toggle_play();
        }
        if ui.button("Step").clicked() {
            state.step_once();
        }
        if ui.button("Restart").clicked() {
            state.reset();
        }
    });
    ui.add(
        Slider::new(&mut state.speed, SPEED_RANGE.0..=SPEED_RANGE.1)
            .text("speed")
            .prefix("×")
            .logarithmic(true)
            .clamping(SliderClamping::Always),
    );
    let w = &state.world;
    ui.label(format!(
        "t = {:.2} s of {:.0} s, step {} (dt {} s)",
        w.time,
        w.scenario.duration,
        w.steps,
        w.dt()
    ));
    if let Some(stop) = &w.stop {
        ui.label(format!("run ended: {}", stop.code()));
        if let Some(why) = stop.detail() {
            ui.label(egui::RichText::new(why).small());
        }
    }
    ui.label(
        egui::RichText::new(
            "Space play/pause · S/Right step · Left back · Home/End · R reset · F fit · F12 screenshot",
        )
        .small()
        .weak(),
    );
}

/// Formation: size, resizing rates, switching and `predictive`'s frame blend, the leader's corner
/// radius, followers.
pub fn formation(ui: &mut Ui, state: &mut AppState) {
    let f = &mut state.scenario.formation;
    let mut tuned = false;
    if slider(
        ui,
        "formation.a",
        &mut f.a,
        ranges::FORMATION_A.slider(),
        "a (nominal size)",
        " m",
    ) {
        f.a_min = f.a_min.min(f.a);
        tuned = true;
    }
    let a = f.a;
    tuned |= slider(ui, "formation.a_min", &mut f.a_min, 0.01..=a, "a_min", " m");
    tuned |= slider(
        ui,
        "formation.resize_rate",
        &mut f.resize_rate,
        ranges::FORMATION_RESIZE_RATE.slider(),
        "resize rate",
        " m/s",
    );
    tuned |= slider(
        ui,
        "formation.restore_rate",
        &mut f.restore_rate,
        ranges::FORMATION_RESTORE_RATE.slider(),
        "restore rate",
        " m/s",
    );
    egui::ComboBox::from_label("switching")
        .selected_text(f.switching.to_string())
        .show_ui(ui, |ui| {
            for s in Switching::ALL {
                tuned |= ui.selectable_value(&mut f.switching, s, s.to_string()).changed();
            }
        });
    let mut deg = f.switch_threshold.to_degrees();
    let span = ranges::FORMATION_SWITCH_THRESHOLD.slider();
    if slider(
        ui,
        "formation.switch_threshold",
        &mut deg,
        span.start().to_degrees()..=span.end().to_degrees(),
        "switch threshold",
        "°",
    ) {
        f.switch_threshold = deg.to_radians();
        tuned = true;
    }
    tuned |= slider(
        ui,
        "formation.frame_blend",
        &mut f.frame_blend,
        ranges::FORMATION_FRAME_BLEND.slider(),
        "frame blend (predictive)",
        " a",
    );
    tuned |= slider(
        ui,
        "leader.corner_radius",
        &mut state.scenario.leader.corner_radius,
        0.0..=5.0,
        "leader's corner radius",
        " m",
    );
    if tuned {
        state.retune();
    }
    let mut n = state.followers();
    let label = ui.label("followers (resets)");
    if ui
        .add(Slider::new(&mut n, 1..=super::state::MAX_FOLLOWERS).clamping(SliderClamping::Always))
        .labelled_by(label.id)
        .changed()
    {
        state.set_followers(n);
    }
}

/// Controller: the formation method and its gains, the level and the tracking and adaptive gains.
pub fn controller(ui: &mut Ui, state: &mut AppState) {
    let method = formation_method(ui, &mut state.scenario);
    let gains = control_gains(ui, &mut state.scenario.control);
    if method || gains {
        state.retune();
    }
}

/// The formation method and its own gains; whether any changed.
fn formation_method(ui: &mut Ui, scenario: &mut crate::sim::Scenario) -> bool {
    let mut tuned = false;
    let chosen = &mut scenario.formation.method;
    egui::ComboBox::from_label("formation method")
        .selected_text(chosen.as_str())
        .show_ui(ui, |ui| {
            for m in method::all() {
                tuned |= ui
                    .selectable_value(chosen, m.name().to_owned(), m.name())
                    .on_hover_text(m.summary())
                    .changed();
            }
        });
    if let Some(m) = method::find(&scenario.formation.method) {
        for p in m.params() {
            let mut x = (p.get)(scenario);
            if slider(
                ui,
                &format!("formation.{}", p.key),
                &mut x,
                p.range.slider(),
                p.label,
                p.unit,
            ) {
                (p.set)(scenario, x);
                tuned = true;
            }
        }
    }
    tuned
}

/// The control level, the kinematic law and the tracking and adaptive gains; whether any changed.
fn control_gains(ui: &mut Ui, c: &mut crate::sim::scenario::ControlParams) -> bool {
    let mut tuned = false;
    egui::ComboBox::from_label("level")
        .selected_text(c.level.to_string())
        .show_ui(ui, |ui| {
            for l in ControlLevel::ALL {
                tuned |= ui.selectable_value(&mut c.level, l, l.to_string()).changed();
            }
        });
    ui.horizontal(|ui| {
        ui.label("kinematic law");
        for law in KinematicLaw::ALL {
            tuned |= ui.radio_value(&mut c.kinematic_law, law, law.to_string()).changed();
        }
    });
    tuned |= slider(ui, "control.k1", &mut c.k1, ranges::CONTROL_K1.slider(), "K1", " 1/s");
    tuned |= log_slider(ui, "control.k2", &mut c.k2, ranges::CONTROL_K2.slider(), "K2", " 1/m²");
    tuned |= slider(ui, "control.k3", &mut c.k3, ranges::CONTROL_K3.slider(), "K3", " 1/s");
    tuned |= slider(
        ui,
        "control.heading_rate",
        &mut c.heading_rate,
        ranges::CONTROL_HEADING_RATE.slider(),
        "heading rate",
        " × max ω",
    );
    tuned |= slider(
        ui,
        "control.heading_accel",
        &mut c.heading_accel,
        ranges::CONTROL_HEADING_ACCEL.slider(),
        "heading accel",
        " × max α",
    );
    match c.kinematic_law {
        KinematicLaw::Motion => {
            tuned |= slider(
                ui,
                "control.motion_gain",
                &mut c.motion_gain,
                ranges::CONTROL_MOTION_GAIN.slider(),
                "motion gain",
                "",
            )
        }
        KinematicLaw::Paper => {
            tuned |= log_slider(
                ui,
                "control.gamma1",
                &mut c.gamma1,
                ranges::CONTROL_GAMMA1.slider(),
                "γ1",
                " 1/m³",
            );
            tuned |= log_slider(
                ui,
                "control.gamma2",
                &mut c.gamma2,
                ranges::CONTROL_GAMMA2.slider(),
                "γ2",
                "",
            );
        }
        KinematicLaw::Off => {}
    }
    tuned |= slider(
        ui,
        "control.k_d",
        &mut c.k_d,
        ranges::CONTROL_K_D.slider(),
        "K_d",
        " N m s/rad",
    );
    tuned |= log_slider(
        ui,
        "control.gamma_p",
        &mut c.gamma_p,
        ranges::CONTROL_GAMMA_P.slider(),
        "Γ (torque layer)",
        "",
    );
    tuned |= log_slider(
        ui,
        "control.gamma3",
        &mut c.gamma3,
        ranges::CONTROL_GAMMA3.slider(),
        "γ3",
        "",
    );
    tuned |= log_slider(
        ui,
        "control.gamma4",
        &mut c.gamma4,
        ranges::CONTROL_GAMMA4.slider(),
        "γ4",
        "",
    );
    tuned |= log_slider(
        ui,
        "control.gamma_d",
        &mut c.gamma_d,
        ranges::CONTROL_GAMMA_D.slider(),
        "γ_d (steady torque)",
        "",
    );
    tuned
}

/// Potential field gains.
pub fn potential(ui: &mut Ui, state: &mut AppState) {
    let p = &mut state.scenario.potential;
    let mut tuned = false;
    tuned |= slider(
        ui,
        "potential.k_a",
        &mut p.k_a,
        ranges::POTENTIAL_K_A.slider(),
        "K_a",
        "",
    );
    tuned |= log_slider(
        ui,
        "potential.k_r",
        &mut p.k_r,
        ranges::POTENTIAL_K_R.slider(),
        "K_r",
        " m³",
    );
    tuned |= slider(ui, "potential.d0", &mut p.d0, ranges::POTENTIAL_D0.slider(), "d0", " m");
    tuned |= slider(
        ui,
        "potential.lead_time",
        &mut p.lead_time,
        ranges::POTENTIAL_LEAD_TIME.slider(),
        "obstacle lead",
        " s",
    );
    if tuned {
        state.retune();
    }
}

/// The robots' names' checkbox, the one layer with a tooltip.
const ROBOT_LABELS: &str = "robot labels";

/// One checkbox per scene layer.
pub fn view(ui: &mut Ui, state: &mut AppState) {
    let v = &mut state.view;
    let layers: [(&mut bool, &str); 18] = [
        (&mut v.grid, "grid"),
        (&mut v.obstacles, "obstacles"),
        (&mut v.scans, "lidar scans"),
        (&mut v.robots, "robots"),
        (&mut v.ghosts, "odometry ghosts"),
        (&mut v.vrc, "VRc"),
        (&mut v.formation_polygon, "formation polygon"),
        (&mut v.a_circle, "a circle"),
        (&mut v.slots, "slots"),
        (&mut v.waypoints, "waypoints"),
        (&mut v.path, "path"),
        (&mut v.trails, "trails"),
        (&mut v.detection_radius, "detection radius"),
        (&mut v.d0_rings, "d0 rings"),
        (&mut v.forces, "forces"),
        (&mut v.robot_labels, ROBOT_LABELS),
        (&mut v.hud, "HUD"),
        (&mut v.legend, "legend"),
    ];
    egui::Grid::new("view_layers").num_columns(2).show(ui, |ui| {
        for (k, (flag, name)) in layers.into_iter().enumerate() {
            let checkbox = ui.checkbox(flag, name);
            if name == ROBOT_LABELS {
                checkbox.on_hover_text(format!(
                    "Names that would overlap another are left out, and all of them while more than {} robots are in view",
                    crate::scene::CROWD_LABELS
                ));
            }
            if k % 2 == 1 {
                ui.end_row();
            }
        }
    });
}

/// The plots panel: a choice of plot and the plot itself.
pub fn plots_panel(ui: &mut Ui, state: &AppState, kind: &mut PlotKind) {
    ui.horizontal_wrapped(|ui| {
        for k in PlotKind::ALL {
            ui.selectable_value(kind, k, k.label());
        }
        if let Some(caption) = state.history.caption() {
            ui.weak(format!("plotted: {caption}"));
        }
    });
    let h = (ui.available_height() - 4.0).max(60.0);
    let reference = state.reference.as_ref().and_then(|r| r.track()).map(|t| &t.history);
    plots::plot(ui, &state.history, reference, *kind, h);
}

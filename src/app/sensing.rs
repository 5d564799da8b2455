//! The panels of what the robots sense: the obstacles (the oracle's exact shapes or a lidar's
//! scans) and their own pose (wheel slip and localisation).

use super::panels::{log_slider, slider};
use super::state::AppState;
use crate::sim::scenario::SensingModel;
use crate::sim::{Localization, ranges};
use egui::Ui;

/// What the robots know of the obstacles: the oracle's exact shapes or a lidar's scans, and the lidar.
pub fn sensing(ui: &mut Ui, state: &mut AppState) {
    let sn = &mut state.scenario.sensing;
    let mut tuned = false;
    ui.horizontal(|ui| {
        for model in SensingModel::ALL {
            tuned |= ui.radio_value(&mut sn.model, model, model.to_string()).changed();
        }
    });
    if sn.model == SensingModel::Lidar {
        let l = &mut sn.lidar;
        let mut beams = f64::from(l.beams);
        let range = ranges::SENSING_LIDAR_BEAMS.slider();
        if log_slider(ui, "sensing.lidar.beams", &mut beams, range, "beams", "") {
            l.beams = beams.round() as u32;
            tuned = true;
        }
        tuned |= slider(
            ui,
            "sensing.lidar.fov",
            &mut l.fov,
            ranges::SENSING_LIDAR_FOV.slider(),
            "field of view",
            " rad",
        );
        let max_range = ranges::SENSING_LIDAR_MAX_RANGE.slider();
        tuned |= log_slider(
            ui,
            "sensing.lidar.max_range",
            &mut l.max_range,
            max_range,
            "range",
            " m",
        );
        tuned |= log_slider(
            ui,
            "sensing.lidar.rate",
            &mut l.rate,
            ranges::SENSING_LIDAR_RATE.slider(),
            "rate",
            " Hz",
        );
        let noise = ranges::SENSING_LIDAR_NOISE.slider();
        tuned |= log_slider(ui, "sensing.lidar.noise", &mut l.noise, noise, "range noise σ", " m");
    }
    if tuned {
        state.retune();
    }
}

/// Wheel-slip noise and which pose the controllers see.
pub fn noise(ui: &mut Ui, state: &mut AppState) {
    let n = &mut state.scenario.noise;
    let mut tuned = false;
    tuned |= slider(
        ui,
        "noise.wheel_mean",
        &mut n.wheel_mean,
        ranges::NOISE_WHEEL_MEAN.slider(),
        "wheel noise mean",
        " m/s",
    );
    tuned |= log_slider(
        ui,
        "noise.wheel_sigma",
        &mut n.wheel_sigma,
        ranges::NOISE_WHEEL_SIGMA.slider(),
        "wheel noise σ",
        " m/s",
    );
    ui.horizontal(|ui| {
        for mode in Localization::ALL {
            tuned |= ui
                .radio_value(&mut n.localization, mode, mode.to_string().replace('_', " "))
                .changed();
        }
    });
    if n.localization == Localization::Fused {
        tuned |= log_slider(
            ui,
            "noise.fix_rate",
            &mut n.fix_rate,
            ranges::NOISE_FIX_RATE.slider(),
            "fix rate",
            " Hz",
        );
        tuned |= log_slider(
            ui,
            "noise.fix_sigma",
            &mut n.fix_sigma,
            ranges::NOISE_FIX_SIGMA.slider(),
            "fix σ",
            " m",
        );
        tuned |= log_slider(
            ui,
            "noise.fix_heading_sigma",
            &mut n.fix_heading_sigma,
            ranges::NOISE_FIX_HEADING_SIGMA.slider(),
            "fix heading σ",
            " rad",
        );
        tuned |= slider(
            ui,
            "noise.fix_gain",
            &mut n.fix_gain,
            ranges::NOISE_FIX_GAIN.slider(),
            "fix gain",
            "",
        );
    }
    if tuned {
        state.retune();
    }
}

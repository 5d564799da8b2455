//! The measurement stage of a step (docs/METHOD.md §11): collisions, separations and the formation error on the
//! true poses, and whether the run stops (goal, blocked, stalled, duration).

use super::{Role, SETTLE_TIMEOUT, StopReason, TeamMode, World, diagnosis, formation, spatial};

impl World {
    /// Collisions, separations and formation error on the true poses.
    pub(super) fn measure(&mut self) {
        self.measure_contacts();
        self.measure_clearances();
        self.measure_formation();
    }

    /// Robot-robot separations and contacts on the true poses (a contact counts once per episode).
    fn measure_contacts(&mut self) {
        let rp = &self.scenario.robot;
        let radius = rp.radius;
        self.positions.clear();
        self.positions.extend(self.robots.iter().map(|r| r.pose.pos()));
        let mut contacts = std::mem::take(&mut self.contacts_scratch);
        contacts.clear();
        let mut min_sep = f64::INFINITY;
        let positions = &self.positions;
        let diameter = 2.0 * radius;
        if positions.len() < spatial::SCAN_ALL_BELOW {
            // The grid would visit every point: the same pairs, in the same order, without it.
            for (i, p) in positions.iter().enumerate() {
                for (j, q) in positions.iter().enumerate().skip(i + 1) {
                    let sep = p.distance(*q) - diameter;
                    min_sep = min_sep.min(sep);
                    if sep < 0.0 {
                        contacts.push((i as u32, j as u32));
                    }
                }
            }
        } else {
            let mut pair = |i: usize, j: usize| {
                let sep = positions[i].distance(positions[j]) - diameter;
                min_sep = min_sep.min(sep);
                if sep < 0.0 {
                    contacts.push((i as u32, j as u32));
                }
            };
            let reach = 2.0 * radius + 1.0;
            let grid = &mut self.measure_grid;
            grid.set_cell_size(reach);
            grid.rebuild(positions);
            for (i, p) in positions.iter().enumerate() {
                grid.for_each_near(*p, reach, |j| {
                    if j > i {
                        pair(i, j);
                    }
                });
            }
        }
        contacts.sort_unstable();
        let st = &mut self.stats;
        st.min_separation = st.min_separation.min(min_sep);
        st.collisions_robot_robot += contacts
            .iter()
            .filter(|c| st.contacts_rr.binary_search(c).is_err())
            .count();
        self.contacts_scratch = std::mem::replace(&mut st.contacts_rr, contacts);
    }

    /// Each robot's clearance to the nearest obstacle, and robot-obstacle contacts.
    fn measure_clearances(&mut self) {
        let radius = self.scenario.robot.radius;
        let st = &mut self.stats;
        let mut ob_contacts = std::mem::take(&mut self.contacts_ro_scratch);
        ob_contacts.clear();
        // Only a robot that may be closer than the closest approach so far (or touching) needs the query.
        let need = radius + st.min_clearance.max(0.0);
        let travel = self.obstacles.travel();
        for (i, p) in self.positions.iter().enumerate() {
            let probe = &mut self.robots[i].probe_true;
            if probe.bound(*p, travel) >= need {
                continue;
            }
            let nearest = self.obstacles.nearest(*p);
            probe.set(*p, nearest.map_or(f64::INFINITY, |(_, d)| d), travel);
            if let Some((oi, d)) = nearest {
                let clearance = d - radius;
                st.min_clearance = st.min_clearance.min(clearance);
                if clearance < 0.0 {
                    ob_contacts.push((i as u32, oi as u32));
                }
            }
        }
        ob_contacts.sort_unstable();
        st.collisions_robot_obstacle += ob_contacts
            .iter()
            .filter(|c| st.contacts_ro.binary_search(c).is_err())
            .count();
        self.contacts_ro_scratch = std::mem::replace(&mut st.contacts_ro, ob_contacts);
    }

    /// Each follower's slot error, the formed time, the drift, the smoothness maxima and the formation
    /// error's running sums.
    fn measure_formation(&mut self) {
        let radius = self.scenario.robot.radius;
        let st = &mut self.stats;
        // Each follower against its slot placed on the leader's true pose.
        let spacing = self.scenario.formation.column_pitch(radius);
        let mut all_formed = true;
        let mut sq = 0.0;
        let mut count = 0usize;
        let mut worst: f64 = 0.0;
        for team in &self.teams {
            let lp = self.robots[team.leader].pose;
            let frame = formation::Frame::along(lp.pos(), self.robots[team.leader].true_heading());
            let weight = team.column_weight();
            st.a_min_reached = st.a_min_reached.min(team.a);
            for &ri in &team.followers {
                let k = self.robots[ri].slot;
                let poly = frame.slot(team.a, team.slot_offsets[k - 1]);
                let col = frame.column_slot(spacing, k);
                let e = self.robots[ri].pose.pos().distance(poly.lerp(col, weight));
                self.robots[ri].slot_error = e;
                all_formed &= e < self.scenario.formation.formed_tolerance;
                sq += e * e;
                count += 1;
                worst = worst.max(e);
            }
        }
        if st.formed_at.is_none() && all_formed {
            st.formed_at = Some(self.time);
        }
        if self.scenario.noise.localization.dead_reckoned() {
            for r in &self.robots {
                st.drift_max = st.drift_max.max(r.drift());
            }
        }
        if st.formed_at.is_some() {
            for r in self.robots.iter().filter(|r| r.role != Role::Leader) {
                st.waypoint_jump_max = st.waypoint_jump_max.max(r.waypoint_step);
                st.heading_error_max = st.heading_error_max.max(r.error[2].abs());
            }
            st.formation_error_sq_sum += sq;
            st.formation_error_samples += count;
            st.formation_error_max = st.formation_error_max.max(worst);
        }
    }

    pub(super) fn check_stop(&mut self) {
        let tol = self.scenario.formation.formed_tolerance;
        if let Some(ti) = self.teams.iter().position(|t| t.mode.is_blocked()) {
            let since = *self.settle_since.get_or_insert(self.time);
            let team = &self.teams[ti];
            let still = std::iter::once(team.leader)
                .chain(team.followers.iter().copied())
                .all(|i| self.robots[i].v.abs() < 0.01);
            if (still || self.time - since >= 5.0)
                && let TeamMode::Blocked(why) = &team.mode
            {
                self.stop = Some(StopReason::Blocked(format!("{}: {why}", team.name)));
            }
        } else if self.teams.iter().all(|t| t.arrived_at.is_some()) {
            let arrived = self.teams.iter().filter_map(|t| t.arrived_at).fold(0.0, f64::max);
            // Settled: every formation back to its full size and every follower on its slot.
            let settled = self.teams.iter().all(|t| t.at_full_size(self.scenario.formation.a))
                && self.robots.iter().all(|r| r.role == Role::Leader || r.slot_error < tol);
            if settled || self.time - arrived >= SETTLE_TIMEOUT {
                self.stop = Some(StopReason::GoalReached);
            }
        }
        if self.stop.is_none() {
            let stall = self.scenario.leader.stall_time;
            let stalled = self.teams.iter().position(|t| {
                t.arrived_at.is_none() && !t.mode.is_blocked() && self.time - t.progress_at >= stall - 1e-9
            });
            if let Some(ti) = stalled {
                self.stop = Some(StopReason::Stalled(diagnosis::stalled(self, ti)));
            }
        }
        if self.stop.is_none() && self.time >= self.scenario.duration - 1e-9 {
            self.stop = Some(StopReason::Duration(diagnosis::out_of_time(self)));
        }
    }
}

//! The team stage of a step (docs/METHOD.md §2-4, 9): the leader senses the gaps ahead and the formation size
//! follows what they allow (`sizing`), the VRc and the slots are placed and the followers (re)assigned
//! (`formation`, `switching`), and the leader's carrot advances along its path (`leader`).

use super::{
    ARC_SPEED_SHARE, DVec2, PROGRESS_STEP, SwitchEvent, Switching, TARGET_SPEED_FACTOR, TeamMode, World, formation,
    sizing, switching,
};

impl World {
    /// The team stage for team `ti`: its size, its slots and their assignment, then the leader's carrot.
    pub(super) fn update_team(&mut self, ti: usize, dt: f64) {
        let lead = self.teams[ti].leader;
        let lp = self.seen[lead];
        let heading = self.seen_heading(lead);
        let leader_command = self.robots[lead].command;
        let team = &mut self.teams[ti];
        team.leader_command = leader_command;
        team.phi = lp.theta;
        // The formation's frame: phi is the leader's heading, or with `predictive` and a
        // `formation.frame_blend` that heading turned by as much as the path's heading averaged round
        // the leader leads or trails the path's own (docs/switching.md, "The frame on a rounded
        // corner"). A formation shrunk for a constriction keeps the leader's heading: its slots are
        // `margin` from the walls, and a frame turning ahead of the leader would swing them nearer.
        let f = &self.scenario.formation;
        let blend = f.switching == Switching::Predictive && f.frame_blend > 0.0 && team.at_full_size(f.a);
        let frame_heading = if blend {
            let reach = formation::frame_reach(
                f.frame_blend,
                team.a,
                &team.slot_offsets,
                f.formed_tolerance,
                team.path.least_arc_radius(),
            );
            let lead = team.path.mean_heading_offset(team.s_projection, reach);
            if lead == 0.0 {
                heading
            } else {
                DVec2::from_angle(lead).rotate(heading)
            }
        } else {
            heading
        };
        let frame = formation::Frame::along(lp.pos(), frame_heading);
        self.size_team(ti, dt, &frame, heading);
        let worst = self.place_slots(ti, dt, &frame, heading);
        self.advance_carrot(ti, dt, &frame, worst);
    }

    /// Sizing (docs/METHOD.md §4): the leader measures stations along the path ahead of its projection, the
    /// constrictions are remembered and forgotten, the team's mode (polygon, column, blocked) follows,
    /// and `a` and the column blend move towards what the gaps allow.
    fn size_team(&mut self, ti: usize, dt: f64, frame: &formation::Frame, heading: DVec2) {
        let s = &self.scenario;
        let f = &s.formation;
        let rp = &s.robot;
        let lead = self.teams[ti].leader;
        let lp = self.seen[lead];
        let team = &mut self.teams[ti];
        let extent = team.extent;
        team.s_projection = team
            .path
            .project(lp.pos(), team.s_projection, s.leader.lookahead * 2.0 + 1.0);
        if team.s_projection >= team.progress_s + PROGRESS_STEP {
            team.progress_s = team.s_projection;
            team.progress_at = self.time;
        }
        let spacing = s.sensing.station_spacing;
        let input = sizing::SizingInput {
            leader: lp.pos(),
            a_nominal: f.a,
            extent,
            radius: rp.radius,
            margin: f.margin,
            detection_radius: s.sensing.detection_radius,
            station_spacing: spacing,
        };
        // `x.floor() as usize` is `x as usize` for every `x` (the cast truncates, and saturates below zero
        // where the two differ) without the libm call.
        let first = (team.s_projection / spacing) as usize;
        let last = ((team.s_projection + s.sensing.safe_range).min(team.path.length() + 1e-9) / spacing) as usize;
        let last = last.max(first);
        // What the leader senses: the map, or its last scan's surfaces.
        let sensed_in = super::lidar::perceived(&self.obstacles, &self.scans, lead);
        if team.station_views.is_empty() || first < team.views_first {
            team.station_views.clear();
            team.views_first = first;
        }
        while team.views_first + team.station_views.len() <= last {
            let at = (team.views_first + team.station_views.len()) as f64 * spacing;
            let dir = team.path.tangent_at(at).unwrap_or(heading);
            let view = sizing::StationView::measure(sensed_in, team.path.point_at(at), dir, input.caps());
            team.station_views.push(view);
        }
        team.stations = first - team.views_first..last + 1 - team.views_first;
        sizing::sense_obstacles(sensed_in, &input, &mut team.sense_probe, &mut team.sensed);
        if !team
            .sense_memo
            .unchanged(&team.stations, &team.sensed, team.constrictions.len())
        {
            let views = &team.station_views[team.stations.clone()];
            let changed = sizing::constrict(&input, views, &team.sensed, &mut team.constrictions);
            if changed {
                team.limits.forget();
                team.forgetting.forget();
            }
            team.sense_memo
                .record(changed, &team.stations, &team.sensed, team.constrictions.len());
        }
        let clear = rp.radius + f.margin;
        let seen = &self.seen;
        // Forget a constriction once the leader, every follower and every slot of the full-size formation
        // are past it: growing the formation moves the slots back, and they must not grow into the gap.
        if !team.constrictions.is_empty() {
            // Checked in order: the leader, the followers, the full-size slots.
            let points = &mut self.points_scratch;
            points.clear();
            points.push(seen[lead].pos());
            points.extend(team.followers.iter().map(|&i| seen[i].pos()));
            points.extend(team.slot_offsets.iter().map(|&u| frame.slot(f.a, u)));
            let gone = team.forgetting.forget_passed(&mut team.constrictions, points, clear);
            if gone {
                team.limits.forget();
            }
        }
        let (need, narrowest) = team.limits.get(f.a, &team.constrictions);
        let robot_width = 2.0 * (rp.radius + f.margin);
        if !team.mode.is_blocked() {
            if narrowest < robot_width || (need < team.a_floor && !f.column_fallback) {
                let c = team
                    .constrictions
                    .iter()
                    .min_by(|a, b| a.width.total_cmp(&b.width))
                    .expect("a narrowest constriction exists when width is finite");
                let why = if narrowest < robot_width {
                    format!(
                        "gap of {:.3} m at ({:.2}, {:.2}) is narrower than one robot with margins ({robot_width:.3} m)",
                        c.width, c.point.x, c.point.y
                    )
                } else {
                    format!(
                        "gap of {:.3} m at ({:.2}, {:.2}) needs a = {:.3} m, below the minimal size {:.3} m, and formation.column_fallback is off",
                        c.width, c.point.x, c.point.y, need, team.a_floor
                    )
                };
                team.mode = TeamMode::Blocked(why);
            } else if need < team.a_floor {
                team.mode = TeamMode::Column;
            } else {
                team.mode = TeamMode::Formation;
            }
        }
        // Moving obstacles lower the target (down to the floor) while they are in the way, and make the
        // leader wait where one will hold the path, or leave less than a robot's width of it, when it
        // gets there.
        // (With a lidar a moving obstacle is a surface of the last scan like any other.)
        team.moving = if self.obstacles.movers.is_empty() || !self.scans.is_empty() || team.mode.is_blocked() {
            sizing::MovingNeed::NONE
        } else {
            moving_in_the_way(&self.obstacles, team, s, &input, robot_width)
        };
        let need = need.min(team.moving.a_req);
        team.a_target = need.max(team.a_floor).min(f.a);
        let da = team.a_target - team.a;
        team.a += da.clamp(-f.resize_rate * dt, f.restore_rate * dt);
        let blend_target = if team.mode == TeamMode::Column { 1.0 } else { 0.0 };
        team.column_blend += (blend_target - team.column_blend).clamp(-dt, dt);
    }

    /// VRc, slots and switching (docs/METHOD.md §3, 9): the slots placed on the leader's frame (blended toward the
    /// column), the followers (re)assigned, and each follower's target moved continuously toward its
    /// goal. Returns how far the follower farthest from its goal lags, m (what slows the leader).
    fn place_slots(&mut self, ti: usize, dt: f64, frame: &formation::Frame, heading: DVec2) -> f64 {
        let s = &self.scenario;
        let f = &s.formation;
        let rp = &s.robot;
        let lead = self.teams[ti].leader;
        let lp = self.seen[lead];
        let seen = &self.seen;
        let team = &mut self.teams[ti];
        let n = team.followers.len();
        let col_spacing = f.column_pitch(rp.radius);
        let weight = team.column_weight();
        team.vrc = frame.vrc(team.a);
        for (k, slot) in (1..=n).zip(&mut team.slots) {
            let poly = frame.slot(team.a, team.slot_offsets[k - 1]);
            *slot = poly.lerp(frame.column_slot(col_spacing, k), weight);
        }
        let followers = &mut self.followers_scratch;
        followers.clear();
        // Only the optimal assignment reads the followers' poses, and the predictive one their positions.
        if f.switching == Switching::Optimal {
            followers.extend(team.followers.iter().map(|&i| (seen[i].pos(), seen[i].theta)));
        }
        let positions = &mut self.points_scratch;
        positions.clear();
        if f.switching == Switching::Predictive {
            positions.extend(team.followers.iter().map(|&i| seen[i].pos()));
        }
        let ahead = switching::Ahead {
            path: &team.path,
            s: team.s_projection,
            heading,
            a: team.a,
            offsets: &team.slot_offsets,
            followers: positions,
            window: s.leader.lookahead,
            follower_clear: 2.0 * (rp.radius + 2.0 * f.margin),
            leader_speed: s.leader.speed,
            follower_speed: rp.max_v,
        };
        let switched = if team.column_blend > 0.0 {
            team.assignment.phi_at_assign = team.phi;
            team.assignment.plan = None;
            false
        } else if f.switching == Switching::Predictive {
            team.assignment
                .plan_turn_in_world(f, &ahead, self.time, self.in_rollout)
        } else {
            // A plan of the predictive rule ends when another rule is tuned in.
            team.assignment.forget_plan();
            team.assignment
                .update(f, team.phi, self.time, followers, &team.slots, team.phi)
        };
        if switched {
            self.switch_events.push(SwitchEvent {
                time: self.time,
                team: ti,
                slots: team.assignment.slot_of.clone(),
            });
        }
        for (fi, &ri) in team.followers.iter().enumerate() {
            self.robots[ri].slot = team.assignment.slot_of[fi];
        }
        team.hold_phi = match team.assignment.plan {
            Some(plan) if plan.anticipating() => plan.turn.heading_after.to_angle(),
            _ => frame.heading().to_angle(),
        };
        // What each follower aims at moves continuously: towards its goal (its slot or, in a planned
        // turn, its slot after the turn) at no more than `TARGET_SPEED_FACTOR` times the robots' top
        // speed, so a switch, a size change or a column blend never moves it by a jump. The leader waits
        // for the follower farthest from its goal.
        let glide = TARGET_SPEED_FACTOR * rp.max_v * dt;
        let clear_of_leader = switching::leader_clearance(team.a, &team.slot_offsets);
        // In an anticipated turn a follower lags only by what it could not cover before the leader
        // reaches the meeting point.
        let ahead_of_leader = team.assignment.meeting().map_or(0.0, |s_meet| {
            (s_meet - team.s_projection).max(0.0) * rp.max_v / s.leader.speed
        });
        let shrunk = !team.at_full_size(f.a);
        let mut worst: f64 = 0.0;
        for (fi, &ri) in team.followers.iter().enumerate() {
            let k = team.assignment.slot_of[fi];
            let slot = team.slots[k - 1];
            let goal = team.assignment.goal(k, slot, &ahead);
            let r = &mut self.robots[ri];
            let mut next = r.target + (goal - r.target).clamp_length_max(glide);
            if shrunk {
                // A formation shrunk for a constriction has its slots `margin` from the walls: when it
                // turns there, a slot swings towards them, and the target stays that clear of them.
                let sensed_in = super::lidar::perceived(&self.obstacles, &self.scans, lead);
                next = sensed_in.pushed_clear(next, rp.radius + f.margin);
            }
            if team.assignment.anticipating() {
                // On its way to the slot after a turn the target goes round the leader, not through it.
                next = switching::clear_of(next, lp.pos(), clear_of_leader);
            }
            r.target += (next - r.target).clamp_length_max(glide);
            r.slot_error_seen = seen[ri].pos().distance(slot);
            worst = worst.max(seen[ri].pos().distance(goal) - ahead_of_leader);
        }
        worst
    }

    /// The leader's carrot (docs/METHOD.md §10): it advances along the path at the cruise speed, slowed while a
    /// follower lags `worst` m behind its goal and on an arc where a slot would outrun its follower, and
    /// stops where the team is blocked. The slots' speeds on an arc are read in the formation's `frame`.
    fn advance_carrot(&mut self, ti: usize, dt: f64, frame: &formation::Frame, worst: f64) {
        let s = &self.scenario;
        let lead = self.teams[ti].leader;
        let lp = self.seen[lead];
        let team = &mut self.teams[ti];
        let l = &s.leader;
        team.speed_fraction = if worst <= l.lag_slow {
            1.0
        } else {
            let u = ((worst - l.lag_slow) / (l.lag_stop - l.lag_slow)).min(1.0);
            1.0 - u * (1.0 - l.min_speed_fraction)
        };
        // On an arc of the path the formation turns with its leader, and a slot at (x, y) from the
        // leader in its frame moves at `v |(1 - k y, k x)|` for curvature k: the leader slows so that no
        // slot moves faster than `ARC_SPEED_SHARE` of what a follower can drive.
        let k = team.path.curvature_at(team.s_carrot);
        let speed = if k == 0.0 {
            l.speed * team.speed_fraction
        } else {
            // Rotating by -phi: the heading's conjugate.
            let h = frame.heading();
            let to_frame = DVec2::new(h.x, -h.y);
            let fastest = team
                .slots
                .iter()
                .map(|&slot| {
                    let u = to_frame.rotate(slot - lp.pos());
                    DVec2::new(1.0 - k * u.y, k * u.x).length()
                })
                .fold(1.0, f64::max);
            (l.speed * team.speed_fraction).min(ARC_SPEED_SHARE * s.robot.max_v / fastest)
        };
        let waiting = team.mode.is_blocked() || team.moving.wait_at.is_some();
        if waiting {
            team.s_carrot = team.s_projection.min(team.s_carrot);
        } else {
            team.s_carrot = (team.s_carrot + speed * dt)
                .min(team.s_projection + l.lookahead)
                .min(team.path.length());
            team.s_carrot = team.s_carrot.max(team.s_projection.min(team.path.length()));
        }
        let (carrot, tangent) = team.path.point_and_tangent_at(team.s_carrot);
        let at_end = team.s_carrot >= team.path.length() - 1e-9;
        if team.arrived_at.is_none() && at_end && lp.pos().distance(team.path.end()) <= l.goal_tolerance {
            team.arrived_at = Some(self.time);
        }
        let leader = &mut self.robots[lead];
        leader.target = carrot;
        let moving = !at_end && !waiting;
        leader.ref_velocity = match (moving, tangent) {
            (true, Some(tan)) => tan * speed,
            _ => DVec2::ZERO,
        };
    }
}

/// What the moving obstacles the leader of `team` senses allow at its stations this step
/// ([`sizing::moving_need`]), each predicted to where the leader meets it at `leader.speed`.
fn moving_in_the_way(
    obstacles: &super::obstacle_set::ObstacleSet,
    team: &super::Team,
    s: &super::Scenario,
    input: &sizing::SizingInput,
    robot_width: f64,
) -> sizing::MovingNeed {
    let views = team.station_views.get(team.stations.clone()).unwrap_or(&[]);
    let horizon = s.sensing.safe_range / s.leader.speed.max(1e-6);
    let prediction = (team.s_projection, s.leader.speed, horizon);
    sizing::moving_need(
        obstacles,
        input,
        views,
        &team.sensed,
        team.views_first + team.stations.start,
        prediction,
        robot_width,
    )
}

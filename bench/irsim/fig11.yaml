# ir-sim's closest equivalent of vrcsim's `paper-fig11` scene (assets/scenarios/paper-fig11.toml): the same
# 19 m x 12 m map, the same three polygon obstacles O1, O2, O3, dt = 0.01 s, one differential-drive leader
# on the same waypoints at the same cruise speed and two differential-drive followers from the same starts.
# ir-sim has no formation controller: scene.py steers the followers towards their slots in a triangle
# behind the leader (a = 1 m). No sensors, no plotting.
world:
  height: 12
  width: 19
  offset: [-4, -4]
  step_time: 0.01
  sample_time: 0.01
  control_mode: auto
  collision_mode: unobstructed  # collisions are counted by neither side's step loop; keep stepping

robot:
  - kinematics: {name: diff}
    shape: {name: circle, radius: 0.15}
    state: [-1.0, 4.0, 1.5707963267948966]
    # One robot with several goals (waypoints) takes a list of lists of goals.
    goal: [[[-1.0, 4.5, 0], [4.3, 4.5, 0], [5.3, 3.5, 0], [14.0, 3.5, 0]]]
    vel_max: [0.3, 3.141592653589793]
    behavior: {name: dash}
  - kinematics: {name: diff}
    shape: {name: circle, radius: 0.15}
    state: [-3.0, -3.0, 1.5707963267948966]
    vel_min: [-0.7, -3.141592653589793]
    vel_max: [0.7, 3.141592653589793]
  - kinematics: {name: diff}
    shape: {name: circle, radius: 0.15}
    state: [-1.0, 2.0, 1.5707963267948966]
    vel_min: [-0.7, -3.141592653589793]
    vel_max: [0.7, 3.141592653589793]

obstacle:
  - shape: {name: polygon, vertices: [[2.0, 4.0], [2.0, 3.0], [3.5, 3.0], [3.5, 4.0]]}  # O1
  - shape: {name: polygon, vertices: [[2.0, 5.0], [2.0, 6.0], [3.5, 6.0], [3.5, 5.0]]}  # O2
  - shape: {name: polygon, vertices: [[5.0, 5.0], [6.0, 4.0], [6.433, 4.3], [5.433, 5.3]]}  # O3

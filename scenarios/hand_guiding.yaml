# Hand guiding: while the robot works, a person walks up to the tool; the task
# suspends; they take the tool, guide it 20 cm sideways, let go and
# leave. The task resumes from the interrupted waypoint and completes.
# (The hand touches the tool while guiding: counted as guided_contact_cycles,
# not as contacts.)
name: hand_guiding
robot: irb140
duration_s: 60
seed: 3
period_s: 0.004
start_q_deg: [0, 20, -70, 0, 70, 0]

generator:
  velocity_scale: 0.5

supervisor:
  df_sup: 42.0
  df_inf: 30.0
  min_suspension_s: 1.0
  gamma_ramp_s: 0.3
  max_obstacle_age_s: 0.2
  recovery_hold_s: 1.0

task:
  cycles: 2
  waypoints:
    - {name: left, q_deg: [-30, 20, -70, 0, 70, 0], dwell_s: 2.0}
    - {name: right, q_deg: [30, 20, -70, 0, 70, 0], dwell_s: 4.0}   # there when the person arrives

hand: {stiffness: 800, damping: 60, max_force: 150}

person:
  start: [2.5, 0.0]
  heading_deg: 180
  tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.005, dropout: 0.01}
  timeline:
    - {at: 6, walk_to: [0.8, 0.0], speed: 1.0, face_deg: 180}
    - {at: 10, guide_to: [0.45, 0.45, 1.0], arm: right, duration_s: 4.0}
    - {at: 17, release: right, duration_s: 0.8}
    - {at: 18.5, walk_to: [2.5, 0.0], speed: 1.2}

# ABB IRB 140: kinematics and limits from docs/design.md sec. 7 (ABB product
# specification). The URDF is generated from dh.json by robots/tools/dh_to_urdf.py.
name: irb140
urdf: irb140.urdf
tool:
  frame: flange            # the tool point; add `offset: {xyz: [..], rpy: [..]}` for a TCP
links:                     # the wire model: segments between frame origins
  - {name: column, from: link_1, to: link_2, radius: 0.15}      # base to shoulder (0.07 m out, 0.352 m up)
  - {name: upper_arm, from: link_2, to: link_3, radius: 0.09}   # a2 = 0.360 m
  - {name: forearm, from: link_4, to: link_5, radius: 0.07}     # d4 = 0.380 m (link_3, link_4 coincide)
  - {name: wrist, from: link_6, to: flange, radius: 0.05}       # d6 = 0.065 m
joints:
  # Position and velocity limits are in the URDF. Accelerations are not in
  # ABB's public data: these are our conservative choice (about 2-3x the
  # top speed per second), to be confirmed against the cell's own tuning.
  joint_1: {acceleration_deg: 400}
  joint_2: {acceleration_deg: 400}
  joint_3: {acceleration_deg: 500}
  joint_4: {acceleration_deg: 800}
  joint_5: {acceleration_deg: 800}
  joint_6: {acceleration_deg: 1000}
branches:
  # A configuration's inverse-kinematics branch is the sign of each of these
  # (waypoints given as a pose keep the branch of the waypoint before them):
  # the wrist centre ahead of or behind axis 1, the elbow above or below the
  # stretched arm (joint 3 at -90 deg), the wrist flipped or not (joint 5 at 0).
  - {name: shoulder, point: link_5, axes: [joint_1, joint_2], positive: back, negative: front}
  - {name: elbow, joint: joint_3, singular_deg: -90, positive: up, negative: down}
  - {name: wrist, joint: joint_5, singular_deg: 0, positive: noflip, negative: flip}

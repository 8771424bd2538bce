# KUKA LBR iiwa 14 R820: a 7-axis (redundant) arm, from KUKA's published
# kinematics and limits (dh.json names the source). The URDF is generated
# from dh.json by robots/tools/dh_to_urdf.py. Shipped so that nothing in
# dangerfield assumes six axes: `make test` checks it as every robot here.
name: iiwa14
urdf: iiwa14.urdf
tool:
  frame: flange
links:                     # the wire model: segments between frame origins
  - {name: base, from: link_1, to: link_2, radius: 0.08}        # 0.360 m (link_2, link_3 coincide)
  - {name: upper_arm, from: link_3, to: link_4, radius: 0.07}   # 0.420 m (link_4, link_5 coincide)
  - {name: forearm, from: link_5, to: link_6, radius: 0.065}    # 0.400 m (link_6, link_7 coincide)
  - {name: wrist, from: link_7, to: flange, radius: 0.055}      # 0.126 m
joints:
  # KUKA publishes no joint acceleration limits: these are our conservative
  # choice (about 3x the top speed per second), to be confirmed per cell.
  joint_1: {acceleration_deg: 250}
  joint_2: {acceleration_deg: 250}
  joint_3: {acceleration_deg: 300}
  joint_4: {acceleration_deg: 250}
  joint_5: {acceleration_deg: 400}
  joint_6: {acceleration_deg: 400}
  joint_7: {acceleration_deg: 400}
branches:
  # KUKA's own "status" of a redundant arm's configuration: the signs of
  # axes 2, 4 and 6 (each singular at 0, where the arm stretches or folds).
  # A branch holds a family of configurations (the elbow's swivel about the
  # shoulder-wrist line): a pose waypoint keeps the branch, and inverse
  # kinematics starts from the configuration before it.
  - {name: shoulder, joint: joint_2, singular_deg: 0, positive: a2_positive, negative: a2_negative}
  - {name: elbow, joint: joint_4, singular_deg: 0, positive: a4_positive, negative: a4_negative}
  - {name: wrist, joint: joint_6, singular_deg: 0, positive: a6_positive, negative: a6_negative}

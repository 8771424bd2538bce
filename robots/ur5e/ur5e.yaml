# Universal Robots UR5e-like arm from the published DH table (see dh.json for
# the sources). Included so that nothing in dangerfield is IRB 140-specific.
name: ur5e
urdf: ur5e.urdf
tool:
  frame: flange
links:
  - {name: base, from: link_1, to: link_2, radius: 0.075}        # d1 = 0.1625 m
  - {name: upper_arm, from: link_2, to: link_3, radius: 0.065}   # a2 = 0.425 m
  - {name: forearm, from: link_3, to: link_4, radius: 0.055}     # a3 = 0.3922 m
  - {name: wrist_1, from: link_4, to: link_5, radius: 0.045}     # d4 = 0.1333 m
  - {name: wrist_2, from: link_5, to: link_6, radius: 0.045}     # d5 = 0.0997 m
  - {name: wrist_3, from: link_6, to: flange, radius: 0.045}     # d6 = 0.0996 m
joints:
  # UR publishes no joint acceleration limits; this is our conservative choice.
  joint_1: {acceleration_deg: 300}
  joint_2: {acceleration_deg: 300}
  joint_3: {acceleration_deg: 300}
  joint_4: {acceleration_deg: 600}
  joint_5: {acceleration_deg: 600}
  joint_6: {acceleration_deg: 600}
branches:
  # As for the IRB 140 (see robots/irb140/irb140.yaml), named by the sign
  # they test: the wrist point (link_6's origin) ahead of or behind the plane
  # of axes 1 and 2 (along base x when joint 1 is at 0), joint 3 either side
  # of the stretched arm (0), joint 5 either side of 0.
  - {name: shoulder, point: link_6, axes: [joint_1, joint_2], positive: wrist_ahead, negative: wrist_behind}
  - {name: elbow, joint: joint_3, singular_deg: 0, positive: q3_positive, negative: q3_negative}
  - {name: wrist, joint: joint_5, singular_deg: 0, positive: q5_positive, negative: q5_negative}

name: gantry
urdf: gantry.urdf
tool:
  frame: tip_link
  offset: {xyz: [0.0, 0.0, 0.05], rpy: [0.1, 0.2, 0.3]}
links:
  - {name: carriage, from: carriage, to: {frame: arm, offset: [0, 0, 0]}, radius: 0.1}
  - {name: arm, from: arm, to: boom, radius: 0.08}
  - name: ram
    from: {frame: boom, offset: [0.0, 0.05, 0.0]}
    to: {frame: ram, offset: [0.3, 0.0, 0.0]}
    radius: 0.05
  - {name: hand, from: hand, to: tool, radius: 0.03}
joints:
  rail: {acceleration: 2.0}
  swing: {velocity: 1.5, acceleration: 4.0}
  tilt: {position: [-2.0, 2.0], velocity: 1.0, acceleration: 3.0}
  extend: {acceleration: 1.0}
  wrist: {position_deg: [-150, 150], acceleration_deg: 600}

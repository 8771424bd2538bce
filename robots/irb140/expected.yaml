# What `make test` checks this robot against (tests/test_util.hpp).
dof: 6
urdf_tip: flange                  # the URDF link of the tool frame (the KDL chain's end)
tool_at_zero: [0.515, 0, 0.712]   # m: ABB's calibration position, 0.070 + 0.380 + 0.065 out, 0.352 + 0.360 up

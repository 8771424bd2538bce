# What `make test` checks this robot against (tests/test_util.hpp).
dof: 6
urdf_tip: flange                          # the URDF link of the tool frame (the KDL chain's end)
tool_at_zero: [-0.8172, -0.2329, 0.0628]  # m: UR's zero pose, every a_i along -x and the d_i stacked

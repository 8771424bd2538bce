# What `make test` checks this robot against (tests/test_util.hpp).
dof: 7
urdf_tip: flange                  # the URDF link of the tool frame (the KDL chain's end)
tool_at_zero: [0, 0, 1.306]       # m: stretched upright, 0.360 + 0.420 + 0.400 + 0.126

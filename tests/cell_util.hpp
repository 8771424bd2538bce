// The loopback cell of the loop tests, in-process and over sockets alike.
#pragma once

#include <cmath>

#include "dangerfield/cell/cell.hpp"

namespace dangerfield::testing {

/// tests/data/cells/loopback.yaml: the IRB 140 between two waypoints.
inline cell::CellConfig loopback_cell() {
  return cell::load_cell_config(DANGERFIELD_TEST_DATA "/cells/loopback.yaml");
}

/// Where the robot of the loopback cell starts: [0, 20, -10, 0, 70, 0] deg.
inline VecX loopback_start_q() {
  VecX q(6);
  q << 0.0, 20.0, -10.0, 0.0, 70.0, 0.0;
  return q * (M_PI / 180.0);
}

}  // namespace dangerfield::testing

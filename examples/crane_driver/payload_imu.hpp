#pragma once
/// @file crane_driver/payload_imu.hpp
/// A simulated IMU on the payload after a move (crane_driver --plot; the paper's
/// Fig. 8): the payload's horizontal acceleration, mm/s², as its velocity's change
/// over 1 ms, sampled at `rate` Hz for `duration` s while the trolley stays at rest.

#include <vector>

namespace swayless::examples {

/// Advances `plant` (a plant of sim/plant.hpp or a RigPlant) with the trolley at rest.
template <typename Plant>
std::vector<double> sample_payload_imu(Plant& plant, double rate = 48, double duration = 10) {
  std::vector<double> a;
  const double h = 1.0 / rate, d = 1e-3;
  for (int i = 0; i < static_cast<int>(duration * rate); ++i) {
    const double v0 = plant.payload_velocity();
    plant.advance(d, 0.0);
    a.push_back((plant.payload_velocity() - v0) / d);
    plant.advance(h - d, 0.0);
  }
  return a;
}

}  // namespace swayless::examples

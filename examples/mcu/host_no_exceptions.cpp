// examples/mcu: the core and sim/plant.hpp compiled on the host with -fno-exceptions
// -fno-rtti (SWAYLESS_NO_EXCEPTIONS detected from __cpp_exceptions). A bad config is
// reported by check_config() / create() with the constructor's message; constructing with
// it anyway reaches the fatal handler (the program's handler here ends the run: "ok" if it
// was called for the shaper's config).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "swayless/design/ramped_profile.hpp"
#include "swayless/design/stepper_schedule.hpp"
#include "swayless/estimate/identify.hpp"
#include "swayless/model/step_response.hpp"
#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/sim/plant.hpp"

static_assert(SWAYLESS_NO_EXCEPTIONS == 1, "built with -fno-exceptions: SWAYLESS_NO_EXCEPTIONS must be detected");

namespace {
int failures = 0;
void expect(bool ok, const char* what) {
  if (!ok) ++failures;
  std::printf("%s %s\n", ok ? "ok  " : "MISS", what);
}
void on_fatal(const char* where, const char* what) {
  std::printf("fatal handler: %s: %s\n", where, what);
  const bool expected = std::strcmp(where, "RealTimeShaper") == 0 && std::strcmp(what, "config") == 0;
  expect(expected, "constructing with a rejected config calls the fatal handler (RealTimeShaper: config)");
  if (failures == 0) std::printf("no-exceptions build: ok\n");
  std::exit(failures == 0 ? 0 : 1);
}
}  // namespace

int main() {
  swayless::set_fatal_handler(on_fatal);
  {  // every throwing entry of the core, instantiated without exceptions (valid arguments here)
    const auto filter = swayless::design_tdf(4.273f, 0.01f, 0.25f);
    const auto profile = swayless::staircase(filter, 600.0f, 240.0f);
    swayless::require_velocity_step_model("host_no_exceptions", 4.273f, 0.01f, 60.0f);
    const swayless::RampedProfile<float> ramped(profile, 0.1f);
    const auto segments = swayless::to_step_segments(ramped, swayless::StepperGeometry{});
    std::vector<float> t, y, xi;
    for (int k = 0; k < 60; ++k) {
      t.push_back(k / 100.0f);
      xi.push_back(60.0f * t.back());
      y.push_back(swayless::velocity_step_response(t.back(), 4.273f, 0.01f, 60.0f).x - xi.back());
    }
    const auto mode = swayless::identify(t, y, xi);
    expect(profile.duration() > 3.0f && !segments.empty() && mode.ok() && std::abs(mode.wn - 4.273f) < 0.01f,
           "design_tdf, staircase, RampedProfile, to_step_segments and identify run");
  }
  swayless::ShaperConfig<float> good;
  good.capacity = 256;
  auto made = swayless::RealTimeShaper<float>::create(good);
  expect(made && made.status.ok(), "create() of the default config gives a shaper");
  if (made) {
    const auto c = made.shaper->update(0.0f, 0.0f);
    expect(c.phase == swayless::ShaperPhase::identifying && c.velocity == 0.25f * 240.0f,
           "its first command is K v_max");
  }
  swayless::ShaperConfig<float> bad = good;
  bad.K = 0.0f;
  const auto rejected = swayless::RealTimeShaper<float>::create(bad);
  std::printf("create(K = 0): %s\n", rejected.status.message.c_str());
  expect(!rejected && rejected.status.message ==
                          "RealTimeShaper: first-step gain K must be in (0, 1] (K = 0 gives no motion to identify "
                          "from), got 0",
         "create() of a bad config gives no shaper and the constructor's message");
  swayless::LinearModePlant<float> plant(4.273f, 0.01f);
  plant.advance(0.1f, 60.0f);
  expect(plant.trolley_position() > 5.9f && plant.trolley_position() < 6.1f, "sim/plant.hpp compiles and runs");
  swayless::RealTimeShaper<float> never(bad);  // the fatal handler ends the program here
  expect(false, "the constructor returned with a rejected config");
  return 1;
}

// examples/mcu: the rig's move of rig_maneuver.hpp on the host, in double (the reference
// the bare-metal float build is checked against) and in float (how much of a difference is
// the type rather than the target's arithmetic).
//   host_rig                 prints both runs ("host_double.<case>.<key> <value>")
//   host_rig --check FILE    reads the bare-metal program's output (main_mcu.cpp) and checks
//                            it against the double run; exit 1 on a miss.
// The bounds (a timing budget, not fitted to the results): every switch within 1e-4 s of
// the host's (the target); the lock at the same sample; the final trolley position within
// v_max · 1e-4 s (what a switch that late moves it) plus the float plant's rounding of its
// sum x_i += v·dt (½ ulp of the distance per sample); the residual swing at most the host's
// plus 2 v_max · 1e-4 s (the swing switch errors of 1e-4 s leave: Σ|Δv| = 2 v_max).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>

#include "rig_maneuver.hpp"

namespace {

constexpr double switch_tolerance = 1e-4;  // s

template <typename Scalar>
mcu_rig::Run<Scalar> host_run(int c) {
  auto made = swayless::RealTimeShaper<Scalar>::create(mcu_rig::config<Scalar>());
  if (!made) {
    std::fprintf(stderr, "host_rig: %s\n", made.status.message.c_str());
    std::exit(2);
  }
  auto plant = mcu_rig::plant<Scalar>();
  return mcu_rig::run(*made.shaper, plant, Scalar(mcu_rig::case_noise[c]), [](auto f) { return f(); });
}

int check(const char* path) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "host_rig: cannot read %s\n", path);
    return 2;
  }
  std::map<std::string, std::string> mcu;
  for (std::string line; std::getline(in, line);) {
    std::istringstream s(line);
    std::string key, value;
    if (s >> key >> value) mcu[key] = value;
  }
  const auto number = [&](const std::string& key) {
    const auto it = mcu.find(key);
    return it == mcu.end() ? std::numeric_limits<double>::quiet_NaN() : std::stod(it->second);
  };
  int failures = 0;
  const auto expect = [&](bool ok, const std::string& what) {
    if (!ok) ++failures;
    std::printf("%s %s\n", ok ? "ok  " : "MISS", what.c_str());
  };
  expect(mcu["mcu.done"] == "ok", "the bare-metal program: no allocation after start-up, every move finished");
  const auto cfg = mcu_rig::config<double>();
  for (int c = 0; c < 2; ++c) {
    const std::string name = mcu_rig::case_name[c], p = "mcu_float." + name + ".";
    const auto d = host_run<double>(c);
    const auto f = host_run<float>(c);
    char text[256];
    expect(mcu[p + "phase"] == "finished" && d.phase == swayless::ShaperPhase::finished,
           name + ": both finished (mcu " + mcu[p + "phase"] + ", fault " + mcu[p + "fault"] + ")");
    const double lock = number(p + "lock_time");
    std::snprintf(text, sizeof text, "%s: lock at %.9g s (host %.9g s)", name.c_str(), lock, d.lock_time);
    expect(std::abs(lock - d.lock_time) < 0.5 / mcu_rig::rate, text);
    std::snprintf(text, sizeof text, "%s: wn %.7g (host double %.9g, host float %.7g), zeta %.6g (host %.6g)",
                  name.c_str(), number(p + "wn"), d.wn, double(f.wn), number(p + "zeta"), d.zeta);
    expect(true, text);
    double worst = 0, worst_float = 0;
    for (int i = 0; i < 5; ++i) {
      const double s = number(p + "switch_time_" + std::to_string(i));
      const double diff = std::abs(s - d.switch_times[i]);
      worst = diff > worst || std::isnan(diff) ? diff : worst;
      worst_float = std::max(worst_float, std::abs(s - double(f.switch_times[i])));
      std::snprintf(text, sizeof text, "%s: switch %d at %.9g s, host double %.9g s: |diff| %.3g s <= %g s",
                    name.c_str(), i, s, d.switch_times[i], diff, switch_tolerance);
      expect(diff <= switch_tolerance, text);
    }
    std::snprintf(text, sizeof text, "%s: max |switch diff| %.3g s to the host's double run, %.3g s to its float run",
                  name.c_str(), worst, worst_float);
    expect(true, text);
    const double ulp_half = std::abs(double(cfg.distance)) * std::numeric_limits<float>::epsilon() / 2;
    const double position_bound = double(cfg.v_max) * switch_tolerance + double(number(p + "samples")) * ulp_half;
    const double x = number(p + "final_trolley");
    std::snprintf(text, sizeof text, "%s: final trolley %.9g mm (host %.9g mm): |diff| %.3g mm <= %.3g mm",
                  name.c_str(), x, d.final_trolley, std::abs(x - d.final_trolley), position_bound);
    expect(std::abs(x - d.final_trolley) <= position_bound, text);
    const double swing = number(p + "residual_swing"),
                 swing_bound = d.residual_swing + 2 * double(cfg.v_max) * switch_tolerance;
    std::snprintf(text, sizeof text, "%s: residual swing %.3g mm (host double %.3g mm, float %.3g mm) <= %.3g mm",
                  name.c_str(), swing, d.residual_swing, double(f.residual_swing), swing_bound);
    expect(swing <= swing_bound, text);
  }
  std::printf("%s\n", failures == 0 ? "the bare-metal float run matches the host's" : "MISMATCH");
  return failures == 0 ? 0 : 1;
}

template <typename Scalar>
void print_all(const char* label) {
  for (int c = 0; c < 2; ++c) mcu_rig::print(label, mcu_rig::case_name[c], host_run<Scalar>(c));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--check") == 0) return check(argv[2]);
  if (argc != 1) {
    std::fprintf(stderr, "usage: host_rig [--check MCU_OUTPUT]\n");
    return 2;
  }
  print_all<double>("host_double");
  print_all<float>("host_float");
  return 0;
}

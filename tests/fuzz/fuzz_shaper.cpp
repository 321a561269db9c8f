// Fuzz target: RealTimeShaper<double> and <float> under a random configuration and
// a random sample stream, checking the safety contract on every command.
//
// Input bytes → scalar type, ShaperConfig (mostly valid, sometimes extreme; a
// constructor's std::invalid_argument ends the input), a simulated crane mode
// (LinearModePlant driven in closed loop by the commands), then one sample per
// byte: regular frames with jitter, gaps, repeated / backward / NaN / infinite
// times, NaN / infinite / huge / garbage positions, glitches, bursts of lost
// frames, reset(). When the bytes run out the stream goes on with clean frames,
// or with lost frames while time advances, or stops (first byte: the scalar
// type, that tail, and the configuration's style).
//
// Configuration flag bits 6 and 7 add the real-rig options (drive_acceleration,
// damping, pre_roll, initial_state; valid or not) and the measured trolley
// (update(t, x, x_trolley), a garbage trolley reading with every lost frame).
//
// Checked after every update(t, x) (abort on violation):
//  - the velocity is finite, has the sign of the move or is 0, and |v| ≤ v_max
//    exactly (no tolerance, float as well);
//  - faulted ⇒ velocity exactly 0; once faulted, faulted until reset();
//    phase faulted ⇔ fault() ≠ none; the command's phase is phase();
//  - a sample at an unusable time (not finite, negative, before the latest usable
//    time) repeats the previous command (or is a fault's 0);
//  - the trolley position, the commands integrated between usable sample times
//    (each held until the next later one), never goes backwards and never passes
//    |distance| by more than one sample's travel, v_max · Δt (Δt: the longest
//    sample interval so far);
//  - SWAYLESS_FUZZ_CHECK_SAMPLE_TIMEOUT (on by default): while identifying, no
//    accepted sample (finite x) for longer than ShaperConfig::sample_timeout faults.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <stdexcept>

#include "fuzz_input.hpp"
#include "swayless/shaper/real_time_shaper.hpp"
#include "swayless/sim/plant.hpp"

// On: ShaperConfig::sample_timeout is checked (build with -DSWAYLESS_FUZZ_CHECK_SAMPLE_TIMEOUT=0 to skip). The member
// name below is the ShaperConfig field (seconds without an accepted sample after which the shaper faults).
#ifndef SWAYLESS_FUZZ_CHECK_SAMPLE_TIMEOUT
#define SWAYLESS_FUZZ_CHECK_SAMPLE_TIMEOUT 1
#endif
#ifndef SWAYLESS_FUZZ_SAMPLE_TIMEOUT_MEMBER
#define SWAYLESS_FUZZ_SAMPLE_TIMEOUT_MEMBER sample_timeout
#endif

namespace {

using namespace swayless;
using swayless_fuzz::Input;
using swayless_fuzz::to_scalar;

constexpr int kMaxUpdates = 20000;  // per input
constexpr int kAfterEnd = 64;       // updates still checked after finished / faulted

// SWAYLESS_FUZZ_VERBOSE=1: print the configuration and every update (fuzz_input.hpp).
using swayless_fuzz::verbose;

// style 0, 3: random geometry; 1: the paper's rig (K = 1/4, 240 mm/s, window
// [0.35, 0.45] s), a longer move at times; 2: the same with ζ known and near 1.
// adaptive (the first byte's bit 6): the library's defaults (the adaptive lock,
// the damping decided by the data, detect, the offset unknown) with a random
// target and trial spacing, else the paper's preset (inputs without the bit
// decode as before).
template <typename Scalar>
ShaperConfig<Scalar> make_config(Input& in, int style, bool& measured_trolley, bool adaptive) {
  ShaperConfig<Scalar> c = adaptive ? ShaperConfig<Scalar>{} : ShaperConfig<Scalar>::paper();
  double K = 0.25, v_max = 240, start = 0.35, end = 0.45, magnitude = 600;
  const bool backwards = in.boolean();
  if (style == 1 || style == 2) {
    if (in.boolean()) magnitude *= in.log_uniform(1, 100);
  } else {
    switch (in.byte() % 16) {
      case 12: K = 1; break;
      case 13: K = 0.5; break;
      case 14: K = in.log_uniform(1e-30, 1e-3); break;
      case 15: K = in.special(); break;
      default: K = std::max(in.unit(), 1e-3);
    }
    switch (in.byte() % 8) {
      case 6: v_max = in.log_uniform(1e-6, 1e9); break;
      case 7: v_max = in.special(); break;
      default: v_max = in.log_uniform(1, 1000);
    }
    switch (in.byte() % 8) {
      case 6: start = 0; break;
      case 7: start = in.boolean() ? in.special() : in.log_uniform(1e-9, 1e3); break;
      default: start = in.uniform(0, 1);
    }
    switch (in.byte() % 8) {
      case 6: end = start + in.log_uniform(1e-9, 100); break;
      case 7: end = in.special(); break;
      default: end = start + in.uniform(0.01, 1);
    }
    switch (in.byte() % 8) {
      case 6: magnitude = in.log_uniform(1e-6, 1e9); break;
      case 7: magnitude = in.special(); break;
      default: magnitude = v_max * end * (1 + in.log_uniform(1e-3, 100));  // t_f > window_end
    }
  }
  c.K = to_scalar<Scalar>(K);
  c.v_max = to_scalar<Scalar>(v_max);
  c.window_start = to_scalar<Scalar>(start);
  c.window_end = to_scalar<Scalar>(end);
  c.distance = to_scalar<Scalar>(backwards ? -magnitude : magnitude);
  switch (style == 2 ? 6 : in.byte() % 8) {
    case 4: c.known_damping = Scalar(0); break;
    case 5: c.known_damping = to_scalar<Scalar>(in.uniform(0, 1)); break;
    case 6: c.known_damping = to_scalar<Scalar>(1 - std::pow(10.0, -in.uniform(0, 16))); break;  // near 1
    case 7: c.known_damping = to_scalar<Scalar>(in.special()); break;
    default: break;  // unknown (fitted)
  }
  const std::uint8_t flags = in.byte();
  c.late_lock = (flags & 1) ? LateLockPolicy::stop : LateLockPolicy::postpone;
  c.estimator = (flags & 2) ? EstimatorKind::pointwise : EstimatorKind::refined;
  c.offset_known = !(flags & 4);
  measured_trolley = (flags & 128) != 0;
  switch ((flags >> 3) % 8) {
    case 6: c.max_extra_periods = -1; break;
    case 7: c.max_extra_periods = in.integer(0, 1000); break;
    default: c.max_extra_periods = in.integer(0, 8);
  }
  if (flags & 64) {  // the real-rig options (bit 6; inputs without it decode as before)
    switch (in.byte() % 4) {
      case 1: c.drive_acceleration = to_scalar<Scalar>(in.log_uniform(1, 1e5)); break;
      case 2: c.drive_acceleration = to_scalar<Scalar>(in.special()); break;
      case 3: c.drive_acceleration = to_scalar<Scalar>(in.log_uniform(1e-3, 10)); break;
      default: break;
    }
    const std::uint8_t damping = in.byte() % 4;
    c.damping = damping == 3 ? static_cast<DampingMechanism>(7) : static_cast<DampingMechanism>(damping);
    switch (in.byte() % 4) {
      case 1: c.pre_roll = to_scalar<Scalar>(in.uniform(0, 1)); break;
      case 2: c.pre_roll = to_scalar<Scalar>(in.special()); break;
      case 3: c.pre_roll = to_scalar<Scalar>(in.log_uniform(1e-9, 100)); break;
      default: break;
    }
    const std::uint8_t state = in.byte() % 4;
    c.initial_state = state == 3 ? static_cast<InitialState>(9) : static_cast<InitialState>(state);
  }
  const std::uint8_t samples = in.byte();
  c.capacity = samples < 8 ? std::size_t(samples) : std::size_t(8 + in.u32() % (4096 - 8 + 1));
  switch (in.byte() % 8) {
    case 5: c.outlier_threshold = 0; break;
    case 6: c.outlier_threshold = to_scalar<Scalar>(in.uniform(-1, 2)); break;
    case 7: c.outlier_threshold = to_scalar<Scalar>(in.special()); break;
    default: c.outlier_threshold = to_scalar<Scalar>(in.uniform(2, 10));
  }
  const double timeout = in.log_uniform(1e-3, 2);
#if SWAYLESS_FUZZ_CHECK_SAMPLE_TIMEOUT
  c.SWAYLESS_FUZZ_SAMPLE_TIMEOUT_MEMBER = to_scalar<Scalar>(timeout);
#else
  (void)timeout;  // the same bytes are read either way
#endif
  if (adaptive) {
    switch (in.byte() % 8) {
      case 5: c.lock_timing = LockTiming::window; break;
      case 6: c.target_residual = to_scalar<Scalar>(in.special()); break;
      case 7: c.target_residual = to_scalar<Scalar>(in.log_uniform(1e-9, 2)); break;
      default: c.target_residual = to_scalar<Scalar>(in.log_uniform(1e-4, 0.1));
    }
    // (spacings below 0.05 and buffers beyond 1024 samples: a fit nearly every frame of a
    // long identification, seconds per input under the sanitizers, the same paths)
    c.trial_spacing = in.byte() % 8 == 7 ? to_scalar<Scalar>(in.special()) : to_scalar<Scalar>(in.log_uniform(0.05, 2));
    if (c.capacity > 1024) c.capacity = 8 + c.capacity % (1024 - 8 + 1);
    const std::uint8_t policy = in.byte() % 4;
    c.late_lock = policy == 3 ? static_cast<LateLockPolicy>(7) : static_cast<LateLockPolicy>(policy);
    // the drive's latency (read last: older inputs decode as before, the default automatic)
    switch (in.byte() % 8) {
      case 1: c.latency_fit = LatencyFit::declared; break;
      case 2: c.latency_fit = LatencyFit::estimated; break;
      case 3: c.latency = to_scalar<Scalar>(in.uniform(0, 0.2)); break;
      case 4: c.latency = to_scalar<Scalar>(in.special()); break;
      case 5: c.max_latency = to_scalar<Scalar>(in.boolean() ? in.special() : in.log_uniform(1e-4, 20)); break;
      case 6: c.latency_fit = static_cast<LatencyFit>(5); break;
      default: break;
    }
    // the latency's profile makes a trial about 20 one-mode fits: fewer trials on a
    // smaller buffer keep a long identification within libFuzzer's 25 s under the
    // sanitizers (the same paths)
    const bool latency_estimated =
        c.latency_fit == LatencyFit::estimated || (c.latency_fit == LatencyFit::automatic && !measured_trolley);
    if (latency_estimated) {
      if (c.capacity > 256) c.capacity = 8 + c.capacity % (256 - 8 + 1);
      if (c.trial_spacing < Scalar(0.2)) c.trial_spacing = Scalar(0.2);
    }
    // a fast transient as the second mode (read after the latency): with the latency
    // estimated its profile is about 30 two-mode fits a trial, so fewer and smaller
    switch (in.byte() % 8) {
      case 1: c.second_mode_decay = SecondModeDecay::free; break;
      case 2: c.second_mode_decay = static_cast<SecondModeDecay>(3); break;
      default: break;
    }
    if (c.second_mode_decay == SecondModeDecay::free && latency_estimated) {
      if (c.capacity > 96) c.capacity = 8 + c.capacity % (96 - 8 + 1);
      if (c.trial_spacing < Scalar(0.5)) c.trial_spacing = Scalar(0.5);
    }
  }
  return c;
}

// The contract checks for one move (from construction or reset()).
template <typename Scalar>
class Checker {
 public:
  explicit Checker(const RealTimeShaper<Scalar>& s)
      : s_(s), distance_(double(s.config().distance)), v_max_(double(s.config().v_max)) {
    reset();
  }

  void reset() {
    tau_ = 0;
    position_ = 0;
    max_dt_ = 0;
    held_ = s_.velocity_at(Scalar(0));  // the step at t = 0 (0 with a pre-roll or a ramp)
    previous_ = held_;
    have_time_ = false;
    latest_ = 0;
    last_accepted_ = 0;  // the step counts as a sample
    faulted_ = false;
  }

  void after_update(Scalar t, Scalar x, const ShaperCommand<Scalar>& cmd) {
    const Scalar v = cmd.velocity;
    const Scalar v_max = s_.config().v_max, distance = s_.config().distance;
    const double tt = double(t), vd = double(v);
    SWAYLESS_FUZZ_CHECK(std::isfinite(v), "update(%.17g, %.17g) returned velocity %.17g", tt, double(x), vd);
    SWAYLESS_FUZZ_CHECK(v == Scalar(0) || (v > Scalar(0)) == (distance > Scalar(0)),
                        "update(%.17g, %.17g): velocity %.17g against the move (distance %.17g)", tt, double(x), vd,
                        double(distance));
    SWAYLESS_FUZZ_CHECK(std::abs(v) <= v_max, "update(%.17g, %.17g): |velocity| %.17g > v_max %.17g (excess %.3g)", tt,
                        double(x), vd, double(v_max), std::abs(vd) - double(v_max));
    SWAYLESS_FUZZ_CHECK(cmd.phase == s_.phase(), "command phase %s, shaper phase %s", to_string(cmd.phase),
                        to_string(s_.phase()));
    SWAYLESS_FUZZ_CHECK((s_.phase() == ShaperPhase::faulted) == (s_.fault() != ShaperFault::ok),
                        "phase %s with fault '%s'", to_string(s_.phase()), to_string(s_.fault()));
    if (cmd.phase == ShaperPhase::faulted)
      SWAYLESS_FUZZ_CHECK(v == Scalar(0), "faulted (%s) but commanding %.17g at t = %.17g", to_string(s_.fault()), vd,
                          tt);
    SWAYLESS_FUZZ_CHECK(!faulted_ || cmd.phase == ShaperPhase::faulted, "left the faulted state (now %s) at t = %.17g",
                        to_string(cmd.phase), tt);
    faulted_ = faulted_ || cmd.phase == ShaperPhase::faulted;

    // A sample whose time is unusable (not finite, negative, or before the latest
    // usable one) must leave the command as it was (or fault it to 0): update()
    // documents such samples as ignored.
    const bool usable = std::isfinite(t) && t >= Scalar(0) && !(have_time_ && t < latest_);
    if (!usable)
      SWAYLESS_FUZZ_CHECK(v == previous_ || (cmd.phase == ShaperPhase::faulted && v == Scalar(0)),
                          "sample at an unusable time (t = %.17g, x = %.17g; latest time %.17g) changed the command "
                          "%.17g -> %.17g (phase %s)",
                          tt, double(x), double(latest_), double(previous_), vd, to_string(cmd.phase));
    previous_ = v;
    if (!usable) {
      held_ = v;
      return;
    }
#if SWAYLESS_FUZZ_CHECK_SAMPLE_TIMEOUT
    // While identifying, no accepted sample (finite x, later than the last one) for
    // longer than the sample timeout must fault, at the latest at this sample.
    const double since = tt - double(last_accepted_);
    const double timeout = double(s_.config().SWAYLESS_FUZZ_SAMPLE_TIMEOUT_MEMBER);
    if (cmd.phase == ShaperPhase::identifying)
      SWAYLESS_FUZZ_CHECK(!(since > timeout * (1 + 1e-6) + 8 * std::numeric_limits<Scalar>::epsilon() * tt),
                          "no accepted sample for %.6g s > sample timeout %.6g s, still identifying at t = %.17g",
                          since, timeout, tt);
#endif
    if (std::isfinite(x) && t > last_accepted_) last_accepted_ = t;
    have_time_ = true;
    latest_ = t;

    // Trolley position: the held command integrated up to this sample time.
    if (tt > tau_) {
      const double dt = tt - tau_;
      position_ += double(held_) * dt;
      max_dt_ = std::max(max_dt_, dt);
      tau_ = tt;
      const double along = distance_ > 0 ? position_ : -position_;
      const double tol = 1e3 * std::numeric_limits<Scalar>::epsilon() * (std::abs(distance_) + v_max_ * max_dt_);
      SWAYLESS_FUZZ_CHECK(along >= -tol, "trolley went backwards: %.17g along the move at t = %.17g", along, tt);
      SWAYLESS_FUZZ_CHECK(along <= std::abs(distance_) + v_max_ * max_dt_ + tol,
                          "trolley at %.17g overshoots |distance| %.17g by %.6g > v_max*dt = %.6g at t = %.17g "
                          "(phase %s, fault '%s')",
                          along, std::abs(distance_), along - std::abs(distance_), v_max_ * max_dt_, tt,
                          to_string(cmd.phase), to_string(s_.fault()));
    }
    held_ = v;
  }

 private:
  const RealTimeShaper<Scalar>& s_;
  double distance_, v_max_;
  double tau_ = 0, position_ = 0, max_dt_ = 0;
  Scalar held_ = 0, previous_ = 0, latest_ = 0, last_accepted_ = 0;
  bool have_time_ = false, faulted_ = false;
};

template <typename Scalar>
void run(Input& in, int tail, int style, bool adaptive, bool listen) {
  bool measured_trolley = false;
  const ShaperConfig<Scalar> cfg = make_config<Scalar>(in, style, measured_trolley, adaptive);
  std::optional<RealTimeShaper<Scalar>> shaper;
  const validate::Status checked = check(cfg);  // the same rule set, reported
  try {
    shaper.emplace(cfg);
  } catch (const std::invalid_argument& e) {
    if (verbose()) std::fprintf(stderr, "configuration refused: %s\n", e.what());
    SWAYLESS_FUZZ_CHECK(checked.message == e.what(), "check() said '%s', the constructor '%s'", checked.message.c_str(),
                        e.what());
    return;  // the configuration was refused, as documented
  }
  SWAYLESS_FUZZ_CHECK(checked.ok(), "check() refused a config the constructor accepted: %s", checked.message.c_str());
  // The crane mode the shaper identifies.
  double wn, zeta;
  switch (in.byte() % 8) {
    case 6: wn = in.log_uniform(1e-3, 1e4); break;
    default: wn = in.log_uniform(0.3, 60);
  }
  switch (in.byte() % 8) {
    case 5: zeta = 0; break;
    case 6: zeta = 1 - std::pow(10.0, -in.uniform(0.5, 16)); break;
    case 7: zeta = in.uniform(0, 1 - 1e-12); break;
    default: zeta = in.uniform(0, 0.3);
  }
  if (!(zeta < 1)) zeta = 0.5;
  const double dt0 = (in.byte() % 8 == 7) ? in.log_uniform(1e-5, 2) : in.log_uniform(1e-3, 0.1);
  const double K = double(cfg.K), v_max = double(cfg.v_max), distance = double(cfg.distance);
  const double swing = K * v_max / wn;  // size of the swing the step excites
  const double noise = in.byte() % 4 == 0 ? 0.0 : swing * in.log_uniform(1e-7, 1);
  const double offset = in.byte() % 4 == 0 ? in.uniform(-100, 100) * swing : 0.0;
  swayless_fuzz::Gaussian gauss(in.u64());
  // lost frames at the end: long enough steps to run past the end of an unshaped K·v_max move
  const double dt_lost = std::max(dt0, 4 * (std::abs(distance) / v_max) / (K * 2000));

  if (verbose())
    std::fprintf(stderr,
                 "%s: K %.17g v_max %.17g distance %.17g window [%.17g, %.17g] known_damping %s%.17g late_lock %s "
                 "max_extra_periods %d estimator %s offset_known %d capacity %zu outlier_threshold %.17g\n"
                 "plant: wn %.17g zeta %.17g dt %.17g noise %.17g offset %.17g tail %d\n",
                 std::is_same<Scalar, float>::value ? "float" : "double", double(cfg.K), double(cfg.v_max),
                 double(cfg.distance), double(cfg.window_start), double(cfg.window_end),
                 cfg.known_damping ? "" : "(none) ", cfg.known_damping ? double(*cfg.known_damping) : 0.0,
                 cfg.late_lock == LateLockPolicy::stop ? "stop" : "postpone", cfg.max_extra_periods,
                 to_string(cfg.estimator), int(cfg.offset_known), cfg.capacity, double(cfg.outlier_threshold), wn, zeta,
                 dt0, noise, offset, int(tail));
  Checker<Scalar> check(*shaper);
  LinearModePlant<double> plant(wn, zeta);
  double now = 0, dt = dt0, held = double(shaper->velocity_at(Scalar(0)));
  Scalar last_t = 0;
  int after_end = 0;
  auto measure = [&] { return plant.payload_position() + offset + noise * gauss(); };
  auto step = [&](double h) {
    now += h;
    plant.advance(now - plant.time(), held);
  };
  // flags bit 7: the trolley is measured (update(t, x, x_trolley)); with a lost frame a garbage reading
  auto feed = [&](Scalar t, Scalar x) {
    Scalar trolley = to_scalar<Scalar>(plant.trolley_position());
    if (measured_trolley && std::isnan(double(x))) trolley = to_scalar<Scalar>(in.special());
    const ShaperCommand<Scalar> cmd = measured_trolley ? shaper->update(t, x, trolley) : shaper->update(t, x);
    if (verbose())
      std::fprintf(stderr, "  now %.9g  update(%.17g, %.17g) -> v %.17g, %s\n", now, double(t), double(x),
                   double(cmd.velocity), to_string(cmd.phase));
    check.after_update(t, x, cmd);
    held = double(cmd.velocity);
    if (std::isfinite(t)) last_t = t;
  };

  // listen (the first byte's bit 7): idle frames before the move, nothing commanded
  if (listen) {
    const int n = in.byte() * 4;
    for (int i = 0; i < n; ++i) {
      step(dt);
      const Scalar t = to_scalar<Scalar>(now), x = to_scalar<Scalar>(measure());
      const ShaperCommand<Scalar> cmd =
          measured_trolley ? shaper->listen(t, x, to_scalar<Scalar>(plant.trolley_position())) : shaper->listen(t, x);
      SWAYLESS_FUZZ_CHECK(cmd.velocity == Scalar(0) && cmd.phase == ShaperPhase::listening,
                          "listen(%.17g) commanded %.17g in phase %s", double(t), double(cmd.velocity),
                          to_string(cmd.phase));
      check.after_update(t, x, cmd);
      held = 0;
      if (std::isfinite(t)) last_t = t;
    }
  }
  for (int k = 0; k < kMaxUpdates; ++k) {
    const ShaperPhase phase = shaper->phase();
    if ((phase == ShaperPhase::finished || phase == ShaperPhase::faulted) && ++after_end > kAfterEnd) break;
    if (in.empty()) {
      if (tail == 7) break;
      if (tail >= 5) {
        step(dt_lost);
        feed(to_scalar<Scalar>(now), std::numeric_limits<Scalar>::quiet_NaN());
      } else {
        step(dt);
        feed(to_scalar<Scalar>(now), to_scalar<Scalar>(measure()));
      }
      continue;
    }
    const std::uint8_t b = in.byte();
    if (b < 192) {  // a regular frame, ±25 % jitter
      step(dt * (1 + ((b % 16) - 7.5) / 30));
      feed(to_scalar<Scalar>(now), to_scalar<Scalar>(measure()));
    } else if (b < 208) {  // a gap of 2^n frames
      step(dt * std::ldexp(1.0, b % 16));
      feed(to_scalar<Scalar>(now), to_scalar<Scalar>(measure()));
    } else if (b < 216) {  // the same time again
      step(dt);
      feed(last_t, to_scalar<Scalar>(measure()));
    } else if (b < 224) {  // a stale time stamp (may be negative)
      step(dt);
      feed(to_scalar<Scalar>(now - dt * (1 + b % 8) * in.log_uniform(0.1, 100)), to_scalar<Scalar>(measure()));
    } else if (b < 232) {  // a broken time stamp
      step(dt);
      const double t = b < 228    ? std::numeric_limits<double>::quiet_NaN()
                       : b == 228 ? std::numeric_limits<double>::infinity()
                       : b == 229 ? -std::numeric_limits<double>::infinity()
                                  : in.raw_double();
      feed(to_scalar<Scalar>(t), to_scalar<Scalar>(measure()));
    } else if (b < 246) {  // a broken position
      step(dt);
      double x;
      if (b < 240)
        x = std::numeric_limits<double>::quiet_NaN();
      else if (b < 242)
        x = b == 240 ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
      else if (b < 244)
        x = (b == 242 ? 1 : -1) * (in.boolean() ? 1e300 : double(std::numeric_limits<float>::max()));
      else
        x = std::is_same<Scalar, float>::value ? double(in.raw_float()) : in.raw_double();
      feed(to_scalar<Scalar>(now), to_scalar<Scalar>(x));
    } else if (b < 250) {  // a glitch (tracker outlier)
      step(dt);
      const double glitch = (b % 2 ? 20 : -20) * std::max(noise, 1e-3 * swing) * (1 + in.unit());
      feed(to_scalar<Scalar>(now), to_scalar<Scalar>(measure() + glitch));
    } else if (b < 252) {  // frames lost for a while, time advancing
      const int n = 1 + in.byte();
      for (int i = 0; i < n && k < kMaxUpdates; ++i, ++k) {
        step(dt);
        feed(to_scalar<Scalar>(now), std::numeric_limits<Scalar>::quiet_NaN());
      }
    } else if (b == 252) {  // a new move
      shaper->reset();
      check.reset();
      plant = LinearModePlant<double>(wn, zeta);
      now = 0;
      last_t = 0;
      held = double(shaper->first_step_velocity());
      after_end = 0;
    } else {  // the frame rate changes
      dt = dt0 * in.log_uniform(0.1, 10);
    }
  }
  if (verbose())
    std::fprintf(stderr, "end: phase %s, fault %s, %zu rejected samples\n", to_string(shaper->phase()),
                 to_string(shaper->fault()), shaper->rejected_samples());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  // bit 0: float; bits 1-3: after the bytes, 0-4 clean frames, 5-6 lost frames
  // while time advances, 7 no more updates; bits 4-5: configuration style;
  // bit 6: the library's defaults (else the paper's preset); bit 7: idle frames first (listen())
  const std::uint8_t b = in.byte();
  const int tail = (b >> 1) & 7, style = (b >> 4) & 3;
  const bool adaptive = (b & 64) != 0, listen = (b & 128) != 0;
  if (b & 1)
    run<float>(in, tail, style, adaptive, listen);
  else
    run<double>(in, tail, style, adaptive, listen);
  return 0;
}

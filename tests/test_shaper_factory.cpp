// RealTimeShaper::create() / check_config() and the Status forms of validate.hpp: the
// construction that cannot throw (for builds without exceptions, examples/mcu) reports
// exactly what the throwing constructor says.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "swayless/core.hpp"
#include "test_helpers.hpp"

using namespace swayless;

namespace {
template <typename F>
std::string thrown_message(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

template <typename Scalar>
using Mutation = std::pair<const char*, std::function<void(ShaperConfig<Scalar>&)>>;

template <typename Scalar>
std::vector<Mutation<Scalar>> bad_configs() {
  using C = ShaperConfig<Scalar>;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN(), inf = std::numeric_limits<Scalar>::infinity();
  return {
      {"K = 0", [](C& c) { c.K = 0; }},
      {"K > 1", [](C& c) { c.K = Scalar(1.5); }},
      {"v_max < 0", [](C& c) { c.v_max = -1; }},
      {"v_max NaN", [nan](C& c) { c.v_max = nan; }},
      {"distance 0", [](C& c) { c.distance = 0; }},
      {"window_start < 0", [](C& c) { c.window_start = Scalar(-0.1); }},
      {"window_end before window_start", [](C& c) { c.window_end = Scalar(0.2); }},
      {"known damping 1", [](C& c) { c.known_damping = Scalar(1); }},
      {"max_extra_periods -1", [](C& c) { c.max_extra_periods = -1; }},
      {"capacity 7", [](C& c) { c.capacity = 7; }},
      {"outlier_threshold inf", [inf](C& c) { c.outlier_threshold = inf; }},
      {"max_relative_std 0", [](C& c) { c.max_relative_std = 0; }},
      {"sample_timeout 0", [](C& c) { c.sample_timeout = 0; }},
      {"max_consecutive_rejected 0", [](C& c) { c.max_consecutive_rejected = 0; }},
      {"identification_travel_limit 2", [](C& c) { c.identification_travel_limit = 2; }},
      {"a move shorter than the window", [](C& c) { c.distance = Scalar(100); }},
      {"drive_acceleration 0", [](C& c) { c.drive_acceleration = Scalar(0); }},
      {"sharp_first_ramp_up_to NaN", [nan](C& c) { c.sharp_first_ramp_up_to = nan; }},
      {"damping 7", [](C& c) { c.damping = static_cast<DampingMechanism>(7); }},
      {"pre_roll < 0", [](C& c) { c.pre_roll = Scalar(-1); }},
      {"initial_state 9", [](C& c) { c.initial_state = static_cast<InitialState>(9); }},
      {"second_mode 5", [](C& c) { c.second_mode = static_cast<SecondMode>(5); }},
      {"command_latency < 0", [](C& c) { c.command_latency = Scalar(-0.01); }},
      {"initial_state estimate without a pre-roll", [](C& c) { c.initial_state = InitialState::estimate; }},
      {"the first step travels past the limit", [](C& c) { c.identification_travel_limit = Scalar(0.05); }},
  };
}

template <typename Scalar>
void check_reports_the_constructors_message() {
  for (const auto& [name, mutate] : bad_configs<Scalar>()) {
    CAPTURE(name);
    ShaperConfig<Scalar> c = ShaperConfig<Scalar>::paper();
    mutate(c);
    const std::string thrown = thrown_message([&] { RealTimeShaper<Scalar> s(c); });
    REQUIRE(!thrown.empty());
    CHECK_THAT(thrown, Catch::StartsWith("RealTimeShaper: "));
    const validate::Status status = RealTimeShaper<Scalar>::check_config(c);
    CHECK_FALSE(status.ok());
    CHECK(status.message == thrown);
    const ShaperOrError<Scalar> made = RealTimeShaper<Scalar>::create(c);
    CHECK_FALSE(made);
    CHECK_FALSE(made.shaper.has_value());
    CHECK(made.status.message == thrown);
  }
}
}  // namespace

TEST_CASE("create() and check_config() report what the constructor throws", "[shaper][factory]") {
  check_reports_the_constructors_message<double>();
  check_reports_the_constructors_message<float>();
}

TEST_CASE("check_config() covers the estimators the shaper holds (K v_max underflowing to 0)", "[shaper][factory]") {
  // Every field is valid alone, but the refined estimator's step K·v_max is 0 in float.
  ShaperConfig<float> c = ShaperConfig<float>::paper();
  c.K = 1e-30f;
  c.v_max = 1e-20f;
  REQUIRE(c.K * c.v_max == 0.0f);
  RefinedOptions<float> o;
  o.magnitude = 0.0f;
  const std::string estimators = thrown_message([&] { RefinedEstimator<float> r(o); });
  REQUIRE(!estimators.empty());
  CHECK(thrown_message([&] { RealTimeShaper<float> s(c); }) == estimators);
  CHECK(RealTimeShaper<float>::check_config(c).message == estimators);
  CHECK_FALSE(RealTimeShaper<float>::create(c));
}

TEST_CASE("create() of a valid config gives the shaper the constructor gives", "[shaper][factory]") {
  ShaperConfig<double> c = ShaperConfig<double>::paper();
  c.window_end = 0.45;
  const validate::Status ok = RealTimeShaper<double>::check_config(c);
  CHECK(ok.ok());
  CHECK(ok.message.empty());
  ShaperOrError<double> made = RealTimeShaper<double>::create(c);
  REQUIRE(made);
  REQUIRE(made.status.ok());
  RealTimeShaper<double> constructed(c);
  RealTimeShaper<double>& created = *made.shaper;
  // the analytic response of eq. 15 to the first step (tests/test_helpers.hpp), 300 Hz
  const double wn = 4.273, zeta = 0.01, V = constructed.first_step_velocity();
  for (int k = 0; k < 400; ++k) {
    const double t = k / 300.0, x = swayless_test::velocity_step_response(t, wn, zeta, V);
    const auto a = constructed.update(t, x), b = created.update(t, x);
    REQUIRE(a.velocity == b.velocity);
    REQUIRE(a.phase == b.phase);
  }
  REQUIRE(created.phase() == ShaperPhase::shaping);
  CHECK(created.switch_times() == constructed.switch_times());
  CHECK(created.lock_info().estimate.wn == Approx(wn).epsilon(1e-6));
}

TEST_CASE("validate::check forms carry the throwing forms' messages", "[validate][factory]") {
  const char* who = "who";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto same = [](const validate::Status& s, const std::string& thrown) {
    CHECK_FALSE(s.ok());
    CHECK(s.message == thrown);
    CHECK_FALSE(thrown.empty());
  };
  same(validate::check::finite(who, "x", nan), thrown_message([&] { validate::finite(who, "x", nan); }));
  same(validate::check::positive(who, "x", 0.0), thrown_message([&] { validate::positive(who, "x", 0.0); }));
  same(validate::check::nonnegative(who, "x", -1e-9), thrown_message([&] { validate::nonnegative(who, "x", -1e-9); }));
  same(validate::check::nonzero(who, "x", 0.0f), thrown_message([&] { validate::nonzero(who, "x", 0.0f); }));
  same(validate::check::damping_ratio(who, "zeta", 1.0),
       thrown_message([&] { validate::damping_ratio(who, "zeta", 1.0); }));
  same(validate::check::in_closed_range(who, "f", 2.0, 0.0, 1.0),
       thrown_message([&] { validate::in_closed_range(who, "f", 2.0, 0.0, 1.0); }));
  same(validate::check::count_in_range(who, "n", 9, 1, 8),
       thrown_message([&] { validate::count_in_range(who, "n", 9, 1, 8); }));
  CHECK(validate::check::positive(who, "x", 1.0).ok());
  CHECK(validate::check::count_in_range(who, "n", 8, 1, 8).ok());
  CHECK(thrown_message([&] { validate::positive(who, "x", -2.5); }) == "who: x must be positive and finite, got -2.5");
}

TEST_CASE("show_number prints what std::ostream with precision 10 prints", "[validate]") {
  // it formats with snprintf("%.10g") (no iostreams on a microcontroller); the stream is the reference
  const double values[] = {0.0,
                           -0.0,
                           1.0,
                           0.1,
                           1.0 / 3.0,
                           1e-9,
                           2.5e-7,
                           123456789012.0,
                           1e300,
                           -1e-300,
                           4.273,
                           600.0,
                           1e10,
                           9999999999.5,
                           5e-324,
                           std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::quiet_NaN()};
  for (const double v : values) {
    std::ostringstream s;
    s.precision(10);
    s << v;
    CAPTURE(s.str());
    CHECK(detail::show_number(v) == s.str());
  }
}

TEST_CASE("set_fatal_handler returns the previous handler; null restores the default", "[validate][factory]") {
  const auto mine = +[](const char*, const char*) {};
  const FatalHandler original = set_fatal_handler(mine);
  CHECK(set_fatal_handler(nullptr) == mine);
  CHECK(set_fatal_handler(original) == original);  // null installed the default, which is the original
}

namespace {
/// Every enumerator of E round-trips through its name; a cast integer that is no
/// enumerator has no name, fails one_of with the list of names, and no text
/// outside the table parses.
template <typename E>
void check_enum_names(std::initializer_list<E> all, const char* choices) {
  for (const E e : all) {
    const std::string name = to_string(e);
    INFO(name);
    CHECK(name != "unknown");
    E back = static_cast<E>(99);
    CHECK(from_string(name, back));
    CHECK(back == e);
    CHECK(is_enumerator(e));
    CHECK(validate::check::one_of("who", "what", e).ok());
  }
  const E bad = static_cast<E>(99);
  CHECK(std::string(to_string(bad)) == "unknown");
  CHECK_FALSE(is_enumerator(bad));
  CHECK(validate::check::one_of("who", "what", bad).message ==
        std::string("who: what must be ") + choices + ", got 99");
  E untouched = *all.begin();
  CHECK_FALSE(from_string("no such name", untouched));
  CHECK(untouched == *all.begin());
  CHECK(enum_choices<E>() == choices);
}
}  // namespace

TEST_CASE("every public enum has one table of names: to_string, from_string, one_of", "[enum][factory]") {
  check_enum_names({DampingMechanism::absolute, DampingMechanism::relative, DampingMechanism::midpoint},
                   "absolute, relative or midpoint");
  check_enum_names({InitialState::rest, InitialState::estimate, InitialState::detect}, "rest, estimate or detect");
  check_enum_names({DampingFit::declared, DampingFit::estimated, DampingFit::automatic},
                   "declared, estimated or automatic");
  check_enum_names({SecondMode::off, SecondMode::on, SecondMode::automatic}, "off, on or automatic");
  check_enum_names({SecondModeShare::chain, SecondModeShare::free}, "chain or free");
  check_enum_names({IdentifyStatus::ok, IdentifyStatus::no_excitation, IdentifyStatus::not_converged,
                    IdentifyStatus::damping_out_of_range, IdentifyStatus::too_short},
                   "ok, no_excitation, not_converged, damping_out_of_range or too_short");
  check_enum_names({EstimateStatus::not_yet_valid, EstimateStatus::ok, EstimateStatus::singular,
                    EstimateStatus::nonpositive_stiffness, EstimateStatus::damping_out_of_range,
                    EstimateStatus::rejected_sample, EstimateStatus::too_uncertain},
                   "not_yet_valid, ok, singular, nonpositive_stiffness, damping_out_of_range, rejected_sample or "
                   "too_uncertain");
  check_enum_names({StepInput::velocity, StepInput::position}, "velocity or position");
  check_enum_names({SampleStatus::ok, SampleStatus::rejected_time, SampleStatus::rejected_value},
                   "ok, rejected_time or rejected_value");
  check_enum_names({DesignStatus::ok, DesignStatus::natural_frequency_not_positive, DesignStatus::damping_out_of_range,
                    DesignStatus::gain_out_of_range, DesignStatus::negative_amplitude,
                    DesignStatus::extra_periods_out_of_range, DesignStatus::not_representable},
                   "ok, natural_frequency_not_positive, damping_out_of_range, gain_out_of_range, negative_amplitude, "
                   "extra_periods_out_of_range or not_representable");
  check_enum_names({LateLockPolicy::postpone, LateLockPolicy::stop, LateLockPolicy::reschedule},
                   "postpone, stop or reschedule");
  check_enum_names({LockTiming::adaptive, LockTiming::window}, "adaptive or window");
  check_enum_names(
      {LockReason::none, LockReason::window_end, LockReason::precision, LockReason::deadline, LockReason::first_switch},
      "none, window_end, precision, deadline or first_switch");
  check_enum_names({EstimatorKind::refined, EstimatorKind::pointwise}, "refined or pointwise");
  check_enum_names({ShaperPhase::identifying, ShaperPhase::shaping, ShaperPhase::finished, ShaperPhase::faulted,
                    ShaperPhase::listening},
                   "identifying, shaping, finished, faulted or listening");
  check_enum_names({LevenbergMarquardtStatus::ok, LevenbergMarquardtStatus::stalled,
                    LevenbergMarquardtStatus::iteration_limit, LevenbergMarquardtStatus::abandoned},
                   "ok, stalled, iteration_limit or abandoned");
  // success is spelled ok; the older spellings still parse, to the same value
  EstimateStatus es = EstimateStatus::singular;
  CHECK((from_string("valid", es) && es == EstimateStatus::ok));
  IdentifyStatus is = IdentifyStatus::too_short;
  CHECK((from_string("valid", is) && is == IdentifyStatus::ok));
  SampleStatus ss = SampleStatus::rejected_time;
  CHECK((from_string("accepted", ss) && ss == SampleStatus::ok));
  ShaperFault sf = ShaperFault::sample_timeout;
  CHECK((from_string("none", sf) && sf == ShaperFault::ok));
  CHECK(std::string(to_string(ShaperFault::ok)) == "ok");
  CHECK(std::string(to_string(ShaperFault::fit_buffer_full)) == "fit_buffer_full");
}

TEST_CASE("every options struct checks itself with the rules its constructor throws on", "[factory]") {
  IdentifyOptions<double> io;
  io.damping = static_cast<DampingMechanism>(7);  // was never range-checked: silently the midpoint
  CHECK(check(io, "identify").message == "identify: damping must be absolute, relative or midpoint, got 7");
  CHECK_THROWS_WITH(validate_identify_options("identify", io), check(io, "identify").message);
  io = {};
  io.initial_state = static_cast<InitialState>(5);
  CHECK(check(io).message == "IdentifyOptions: initial_state must be rest, estimate or detect, got 5");
  io = {};
  io.window = std::make_pair(1.0, 0.5);
  CHECK(check(io).message.find("window end must be after the window start 1") != std::string::npos);

  RefinedOptions<double> ro;
  ro.magnitude = 60;
  CHECK(check(ro).ok());
  ro.capacity = 3;
  CHECK(check(ro).message == thrown_message([&] { RefinedEstimator<double>{ro}; }));
  CHECK(check(ro).message.find("capacity") != std::string::npos);

  AlgebraicOptions<double> ao;
  ao.input = static_cast<StepInput>(4);
  CHECK(check(ao).message == thrown_message([&] { AlgebraicEstimator<double>{ao}; }));
  CHECK(check(ao).message == "AlgebraicEstimator: step input must be velocity or position, got 4");

  ShaperConfig<double> sc = ShaperConfig<double>::paper();
  sc.estimator = static_cast<EstimatorKind>(3);
  CHECK(check(sc).message == "RealTimeShaper: estimator must be refined or pointwise, got 3");
  CHECK(check(sc).message == thrown_message([&] { RealTimeShaper<double>{sc}; }));
  sc = ShaperConfig<double>::paper();
  sc.late_lock = static_cast<LateLockPolicy>(7);
  CHECK(check(sc).message == "RealTimeShaper: late_lock must be postpone, stop or reschedule, got 7");
  sc = ShaperConfig<double>{};
  sc.lock_timing = static_cast<LockTiming>(4);
  CHECK(check(sc).message == "RealTimeShaper: lock_timing must be adaptive or window, got 4");
  sc = ShaperConfig<double>{};
  sc.target_residual = 1.5;
  CHECK(check(sc).message == "RealTimeShaper: target_residual must be in (0, 1), got 1.5");
}

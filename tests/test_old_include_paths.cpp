// The flat include paths of earlier releases still work (one release of
// deprecation): every forwarding header, and a name each of them used to declare.
#include <catch2/catch.hpp>
#include <swayless/algebraic_estimator.hpp>
#include <swayless/driven_mode.hpp>
#include <swayless/identify.hpp>
#include <swayless/integrals.hpp>
#include <swayless/levenberg_marquardt.hpp>
#include <swayless/outlier_rejection.hpp>
#include <swayless/profile.hpp>
#include <swayless/ramped_profile.hpp>
#include <swayless/refined_estimator.hpp>
#include <swayless/shaper.hpp>
#include <swayless/step_response.hpp>
#include <swayless/stepper_schedule.hpp>
#include <swayless/swing_cancellation.hpp>
#include <swayless/tdf.hpp>
#include <swayless/validate.hpp>

TEST_CASE("the old include paths forward to the new headers", "[layout]") {
  using namespace swayless;
  CHECK(pi<double> > 3.14);                                                  // validate.hpp
  CHECK(input_damping_fraction<double>(DampingMechanism::midpoint) == 0.5);  // driven_mode.hpp
  CHECK(Dual<double, 2>::variable(2.0, 0).d[0] == 1.0);                      // driven_mode.hpp
  IteratedIntegrals<double, 3> integrals;                                    // integrals.hpp
  CHECK(integrals.count() == 0);
  AlgebraicOptions<double> algebraic;  // algebraic_estimator.hpp
  algebraic.magnitude = 60;
  CHECK(AlgebraicEstimator<double>(algebraic).estimate().status == EstimateStatus::not_yet_valid);
  RefinedOptions<double> refined;  // refined_estimator.hpp
  refined.magnitude = 60;
  CHECK(RefinedEstimator<double>(refined).stored_samples() == 0);
  CHECK(velocity_step_response(0.0, 4.0, 0.01, 60.0).x == 0.0);  // step_response.hpp
  const auto filter = design_tdf(4.273, 0.0, 0.25);              // tdf.hpp
  const auto profile = staircase(filter, 600.0, 240.0);          // profile.hpp
  CHECK(profile.switch_times().size() == 5);
  const RampedProfile<double> ramped(profile, 0.1);  // ramped_profile.hpp
  CHECK(ramped.duration() > profile.duration());
  CHECK(!to_step_segments(profile).empty());       // stepper_schedule.hpp
  const SwingMode<double> mode{4.273, 0.01, 1.0};  // swing_cancellation.hpp
  CHECK(mode.alpha() > 0);
  ShaperConfig<double> config;  // shaper.hpp, which also brought identify()
  RealTimeShaper<double> shaper(config);
  CHECK(shaper.phase() == ShaperPhase::identifying);
  IdentifyOptions<double> options;  // identify.hpp
  CHECK(check(options).ok());
  LevenbergMarquardtOptions<double> lm;  // levenberg_marquardt.hpp
  CHECK(lm.max_iterations > 0);
  CHECK(mad_to_std<double> > 1.48);  // outlier_rejection.hpp
}

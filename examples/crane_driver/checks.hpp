#pragma once
/// @file crane_driver/checks.hpp
/// What crane_driver refuses before it runs (exit 2, one line naming the flag and the
/// value, fail()): the modes that do not exist or do not go together, the flags a mode
/// does not take, what the simulation cannot represent, an infeasible move, the travel
/// limits of the hardware modes. The values themselves the library checks; its
/// messages get their flags from named_flag_message().

#include <CLI/CLI.hpp>
#include <string>
#include <swayless/shaper/real_time_shaper.hpp>
#include <vector>

#include "crane_driver/options.hpp"

namespace crane_driver {

struct PlantInfo;

/// The --camera and --stepper modes that exist and go together, and the flags each
/// takes, before anything runs (`app` tells which flags were given).
void check_modes(const Options& o, const CLI::App& app);

/// The flags only the rig plants simulate: exit 2 with the others.
void check_rig_flags(const Options& o, const swayless::ShaperConfig<double>& config);

/// What the simulation can represent: the camera (and the pendulum's
/// integrator) must resolve the swing period. The plant has checked wn; a
/// sample rate that is not positive is left to the simulation to name.
void check_simulable(const Options& o, double wn);

/// The closed-form filter of the true plant must fit the move (t_f > 2T).
void check_feasible(const PlantInfo& p, const swayless::ShaperConfig<double>& config);

/// --stepper PATH with the simulated crane: the flags of a simulation the host on a
/// real drive does not run.
void check_serial_flags(const Options& o);

/// --camera synthetic / --stepper sim: the flags the chain does not take.
void check_chain_flags(const Options& o);

/// --wire-error without the simulated serial line.
void check_wire_error(const Options& o);

/// The hardware modes' checks on the move itself, before anything would be sent: the
/// target within the travel limits.
void check_travel(const Options& o, const swayless::ShaperConfig<double>& config);

/// The whole shaped profile (the pre-roll, the first step, the schedule) within the limits.
void check_profile_travel(const Options& o, const std::vector<double>& switch_times,
                          const std::vector<double>& velocities, double pre_roll);

/// A library error (std::invalid_argument's message) in the CLI's words: the flag that
/// set the value it names (the shaper's and the simulation's flags).
std::string named_flag_message(const std::string& message);

}  // namespace crane_driver

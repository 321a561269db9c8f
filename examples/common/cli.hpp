#pragma once
/// @file common/cli.hpp
/// What every example program does with its command line in the same words:
/// parse it with CLI11, answer --help, and report bad input as one line
/// "<program>: error: <message>" on stderr with exit code 2.

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>
#include <swayless/common/enum_names.hpp>
#include <type_traits>

namespace swayless::examples {

/// The exit code of every example for bad input (a flag, a file, a request).
constexpr int exit_bad_input = 2;

/// "<program>: error: <message>" on stderr, then exit(exit_bad_input).
[[noreturn]] inline void exit_with_bad_input(const std::string& program, const std::string& message) {
  std::cerr << program << ": error: " << message << "\n";
  std::exit(exit_bad_input);
}

/// Parses the command line. nullopt: go on; else the program's exit code (0 after
/// printing --help; exit_bad_input after a one-line error).
[[nodiscard]] inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv,
                                                           const std::string& program) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::cerr << program << ": error: " << e.what() << "\n";
    return exit_bad_input;
  }
  return std::nullopt;
}

/// Rejects an empty value ('--K ""' would otherwise be read as 0).
inline const CLI::Validator non_empty(
    [](std::string& s) -> std::string { return s.empty() ? "needs a number, got an empty value" : std::string(); }, "",
    "NON_EMPTY");

/// The canonical names of a library enum in CLI11's choice syntax, "{a,b,c}".
template <typename E>
std::string enum_choice_list() {
  std::string names = "{";
  for (std::size_t i = 0; i < EnumNames<E>::canonical; ++i)
    names += (i > 0 ? "," : "") + std::string(EnumNames<E>::names[i].name);
  return names + "}";
}

/// Registers `--flag` for a library enum: one of its names (swayless::from_string:
/// the canonical names, the deprecated spellings accepted; "x not in {a,b,c}"
/// otherwise), stored into `value` as it is parsed; the help shows the names and
/// the default by name.
template <typename E>
CLI::Option* add_enum_option(CLI::App& app, const std::string& flag, E& value, const std::string& help) {
  const std::string names = enum_choice_list<E>();
  const CLI::Validator named(
      [names](std::string& s) -> std::string {
        E e{};
        return from_string(s, e) ? std::string() : s + " not in " + names;
      },
      names, "ENUM");
  return app
      .add_option_function<std::string>(
          flag, [&value](const std::string& s) { from_string(s, value); }, help)
      ->check(named)
      ->default_str(to_string(value));
}

}  // namespace swayless::examples

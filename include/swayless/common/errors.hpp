#pragma once
/// @file errors.hpp
/// What the library does where it reports a bad argument: it throws
/// std::invalid_argument (SWAYLESS_THROW); built without exceptions
/// (-fno-exceptions, detected from __cpp_exceptions, or SWAYLESS_NO_EXCEPTIONS
/// defined to 1) it calls fatal_error() instead, which calls the handler set by
/// set_fatal_handler() and then std::abort(); it formats no message (no heap, no
/// iostreams). A controller validates its configuration through the Status forms
/// of validate.hpp at start-up and so never reaches it (docs/architecture.md,
/// "Without exceptions"). Also the number formatting of every message
/// (detail::show_number).

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#ifndef SWAYLESS_NO_EXCEPTIONS
#if defined(__cpp_exceptions) || defined(__EXCEPTIONS) || defined(_CPPUNWIND)
#define SWAYLESS_NO_EXCEPTIONS 0
#else
#define SWAYLESS_NO_EXCEPTIONS 1
#endif
#endif

#define SWAYLESS_STRINGIFY_(x) #x
#define SWAYLESS_STRINGIFY(x) SWAYLESS_STRINGIFY_(x)
/// `throw exception(message)`; without exceptions fatal_error() naming the file and
/// line (the message is not evaluated, sizeof only marks its names used: no
/// formatting, no heap).
#if SWAYLESS_NO_EXCEPTIONS
#define SWAYLESS_THROW(exception, ...) \
  ((void)sizeof(__VA_ARGS__), ::swayless::fatal_error(__FILE__ ":" SWAYLESS_STRINGIFY(__LINE__), #exception))
#else
#define SWAYLESS_THROW(exception, ...) throw exception(__VA_ARGS__)
#endif

namespace swayless {

/// Called where the library would throw when it is built without exceptions:
/// `where` names the function (or file:line), `what` the argument (or the
/// exception's type). It must not return (fatal_error() aborts if it does).
using FatalHandler = void (*)(const char* where, const char* what);

namespace detail {
inline void abort_handler(const char*, const char*) { std::abort(); }
inline FatalHandler fatal_handler = abort_handler;

/// A number as a person would write it: 10 significant digits, 1e-9 stays 1e-9
/// (std::to_string prints it as 0.000000). "%.10g" is what std::ostream with
/// precision 10 prints ([facet.num.put.virtuals]), without the iostreams.
inline std::string show_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", v);
  return text;
}
}  // namespace detail

/// The handler fatal_error() calls (the default aborts at once); returns the previous one.
inline FatalHandler set_fatal_handler(FatalHandler handler) noexcept {
  const FatalHandler previous = detail::fatal_handler;
  detail::fatal_handler = handler ? handler : detail::abort_handler;
  return previous;
}

/// Without exceptions, what the library does instead of throwing: the handler, then std::abort().
[[noreturn]] inline void fatal_error(const char* where, const char* what) noexcept {
  detail::fatal_handler(where, what);
  std::abort();
}
}  // namespace swayless

#pragma once
/// @file enum_names.hpp
/// One table of names per public enum, and the three functions every enum gets
/// from it: to_string(e) (the canonical name, for logs and JSON), from_string(text,
/// e) (the canonical name or a deprecated one, for command lines and bindings) and
/// validate::check::one_of(who, what, e) (an enumerator of the enum, for the
/// options' checks). An enum joins by specialising EnumNames next to its
/// declaration:
///
///   template <> struct EnumNames<DampingMechanism> {
///     static constexpr EnumName<DampingMechanism> names[] = {
///         {DampingMechanism::absolute, "absolute"}, ...};
///     static constexpr std::size_t canonical = 3;  // the first 3 are the names; the rest are accepted aliases
///   };
///
/// (the ruckig pattern of one outcome vocabulary: a value has one spelling).

#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>

#include "swayless/common/validate.hpp"

namespace swayless {

/// One enumerator and its name.
template <typename E>
struct EnumName {
  E value;
  const char* name;
};

/// The names of enum E (specialised next to each enum; see the file comment).
template <typename E>
struct EnumNames;

namespace detail {
template <typename E, typename = void>
struct has_enum_names : std::false_type {};
template <typename E>
struct has_enum_names<E, std::void_t<decltype(EnumNames<E>::names)>> : std::true_type {};
template <typename E>
using if_named = std::enable_if_t<has_enum_names<E>::value, int>;

template <typename E>
constexpr std::size_t canonical_count() noexcept {
  return EnumNames<E>::canonical;
}
}  // namespace detail

/// The canonical name of e ("unknown" for a value outside the enum).
template <typename E, detail::if_named<E> = 0>
constexpr const char* to_string(E e) noexcept {
  for (std::size_t i = 0; i < detail::canonical_count<E>(); ++i)
    if (EnumNames<E>::names[i].value == e) return EnumNames<E>::names[i].name;
  return "unknown";
}

/// Sets e to the enumerator named `text` (its canonical name or an accepted
/// alias); false, e unchanged, if there is none.
template <typename E, detail::if_named<E> = 0>
constexpr bool from_string(std::string_view text, E& e) noexcept {
  for (const auto& n : EnumNames<E>::names)
    if (text == n.name) {
      e = n.value;
      return true;
    }
  return false;
}

/// True if e is one of the enum's enumerators.
template <typename E, detail::if_named<E> = 0>
constexpr bool is_enumerator(E e) noexcept {
  for (std::size_t i = 0; i < detail::canonical_count<E>(); ++i)
    if (EnumNames<E>::names[i].value == e) return true;
  return false;
}

/// The canonical names "a, b or c" (for messages and help texts).
template <typename E, detail::if_named<E> = 0>
std::string enum_choices(const char* last_separator = " or ") {
  std::string s;
  const std::size_t n = detail::canonical_count<E>();
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) s += i + 1 == n ? last_separator : ", ";
    s += EnumNames<E>::names[i].name;
  }
  return s;
}

namespace validate {
namespace check {
/// e is an enumerator of its enum: "<who>: <what> must be absolute, relative or midpoint, got 7".
template <typename E, detail::if_named<E> = 0>
Status one_of(const char* who, const std::string& what, E e) {
  if (is_enumerator(e)) return {};
  return {
      message(who, what, "be " + enum_choices<E>(), static_cast<double>(static_cast<std::underlying_type_t<E>>(e)))};
}
}  // namespace check

/// @throws std::invalid_argument unless e is an enumerator of its enum.
template <typename E, detail::if_named<E> = 0>
void one_of(const char* who, const std::string& what, E e) {
  require(check::one_of(who, what, e), who, what);
}
}  // namespace validate
}  // namespace swayless

#pragma once
// Shared by the fuzz targets: a reader that turns the fuzzer's bytes into numbers
// (0 once the bytes run out, so every input is valid), special floating-point
// values, a small deterministic Gaussian generator, and the abort-on-violation check.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <type_traits>

namespace swayless_fuzz {

/// SWAYLESS_FUZZ_VERBOSE=1 in the environment: the targets print what an input
/// does (run `<target>_replay FILE` to see a crashing input).
inline bool verbose() {
  static const bool v = [] {
    const char* e = std::getenv("SWAYLESS_FUZZ_VERBOSE");
    return e && *e && *e != '0';
  }();
  return v;
}

class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(data ? size : 0) {}

  bool empty() const noexcept { return pos_ >= size_; }
  std::uint8_t byte() noexcept { return empty() ? 0 : data_[pos_++]; }
  bool boolean() noexcept { return byte() & 1; }
  std::uint32_t u32() noexcept {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t(byte()) << (8 * i);
    return v;
  }
  std::uint64_t u64() noexcept { return std::uint64_t(u32()) | (std::uint64_t(u32()) << 32); }
  /// In [0, 1] (16 bits of resolution: inputs stay short).
  double unit() noexcept {
    const std::uint32_t v = std::uint32_t(byte()) | (std::uint32_t(byte()) << 8);
    return v / 65535.0;
  }
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * unit(); }
  /// Log-uniform in [lo, hi], 0 < lo < hi.
  double log_uniform(double lo, double hi) noexcept { return lo * std::pow(hi / lo, unit()); }
  /// In [lo, hi], inclusive.
  int integer(int lo, int hi) noexcept {
    const std::uint64_t span = std::uint64_t(std::int64_t(hi) - std::int64_t(lo)) + 1;
    return int(std::int64_t(lo) + std::int64_t(u32() % span));
  }
  /// Any bit pattern (NaN payloads, denormals, infinities included).
  double raw_double() noexcept {
    const std::uint64_t bits = u64();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  float raw_float() noexcept {
    const std::uint32_t bits = u32();
    float v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  /// A value that breaks careless arithmetic.
  double special() noexcept {
    constexpr double inf = std::numeric_limits<double>::infinity();
    const double values[] = {0.0,
                             -0.0,
                             std::numeric_limits<double>::quiet_NaN(),
                             inf,
                             -inf,
                             std::numeric_limits<double>::denorm_min(),
                             std::numeric_limits<double>::min(),
                             std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::lowest(),
                             std::numeric_limits<double>::epsilon(),
                             double(std::numeric_limits<float>::max()),
                             double(std::numeric_limits<float>::min()),
                             1.0,
                             -1.0,
                             1.0 - std::numeric_limits<double>::epsilon(),
                             1.0 + std::numeric_limits<double>::epsilon(),
                             1e-300,
                             1e300,
                             -1e-300,
                             0.5};
    const std::size_t n = sizeof values / sizeof values[0];
    const std::uint8_t b = byte();
    return b < n ? values[b] : raw_double();
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// double → Scalar without undefined behaviour: out of range → ±inf, NaN → NaN.
template <typename Scalar>
Scalar to_scalar(double v) noexcept {
  if (std::isnan(v)) return std::numeric_limits<Scalar>::quiet_NaN();
  if (std::is_same<Scalar, float>::value && std::isfinite(v) &&
      std::fabs(v) > double(std::numeric_limits<float>::max()))
    return std::signbit(v) ? -std::numeric_limits<Scalar>::infinity() : std::numeric_limits<Scalar>::infinity();
  return static_cast<Scalar>(v);
}

/// splitmix64 + Box–Muller: deterministic, identical under every compiler and library.
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) noexcept : state_(seed) {}
  double operator()() noexcept {
    const double u1 = (double(next() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = double(next() >> 11) * 0x1.0p-53;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::uint64_t next() noexcept {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t state_;
};

}  // namespace swayless_fuzz

/// Abort (a libFuzzer crash, a failed replay) with the condition and details,
/// prefixed "ERROR:" so that libFuzzer's fork mode echoes the line.
#define SWAYLESS_FUZZ_CHECK(cond, ...)                                                               \
  do {                                                                                               \
    if (!(cond)) {                                                                                   \
      std::fprintf(stderr, "ERROR: contract violation at %s:%d: %s\n  ", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, __VA_ARGS__);                                                             \
      std::fprintf(stderr, "\n");                                                                    \
      std::abort();                                                                                  \
    }                                                                                                \
  } while (0)

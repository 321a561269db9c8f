#pragma once
/// @file spectrum.hpp
/// Single-sided amplitude spectrum of a uniformly sampled signal (paper Fig. 8:
/// the spectrum of an IMU angular velocity), by FFT: Eigen's FFT module (its
/// default KISS FFT backend) for every length whose prime factors are small, and
/// Bluestein's chirp-z algorithm on power-of-two FFTs for lengths with a large
/// prime factor, so that any N costs O(N log N). Offline analysis: it allocates.

#include <cmath>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/FFT>
#include <vector>

#include "swayless/common/enum_names.hpp"
#include "swayless/common/validate.hpp"

namespace swayless {

/// The window applied to the signal before the transform.
enum class SpectrumWindow {
  rectangular,  ///< none (w_j = 1): exact amplitudes at bin frequencies, most leakage between them
  hann,         ///< periodic Hann, w_j = ½ (1 − cos(2π j / N)): far less leakage, main lobe 4 bins wide
};

template <>
struct EnumNames<SpectrumWindow> {
  static constexpr EnumName<SpectrumWindow> names[] = {
      {SpectrumWindow::rectangular, "rectangular"},
      {SpectrumWindow::hann, "hann"},
  };
  static constexpr std::size_t canonical = 2;
};

/// The window named by its identifier (as to_string() spells it).
/// @throws std::invalid_argument naming the value if it names no window.
inline SpectrumWindow spectrum_window(const std::string& name) {
  if (name == "rectangular") return SpectrumWindow::rectangular;
  if (name == "hann") return SpectrumWindow::hann;
  throw std::invalid_argument("amplitude_spectrum: window must be \"rectangular\" or \"hann\", got \"" + name + "\"");
}

/// A single-sided amplitude spectrum: bins k = 0 … ⌊N/2⌋ of an N-sample signal.
template <typename Scalar>
struct Spectrum {
  std::vector<Scalar> frequencies;          ///< Hz: f_k = k · fs / N
  std::vector<Scalar> angular_frequencies;  ///< rad/s: ω_k = 2π f_k (the unit of ωn)
  std::vector<Scalar> amplitudes;           ///< amplitude of the sinusoid at f_k, in signal units
};

namespace detail {

/// Largest prime factor of n ≥ 1 (1 for n = 1).
inline std::size_t largest_prime_factor(std::size_t n) noexcept {
  std::size_t largest = 1;
  for (std::size_t p = 2; p * p <= n; ++p)
    while (n % p == 0) {
      largest = p;
      n /= p;
    }
  return n > 1 ? n : largest;
}

/// Prime factors up to this are left to KISS FFT, whose butterfly for a factor p
/// other than 2, 3, 5 costs N·p per stage; a larger one goes through Bluestein.
inline constexpr std::size_t max_direct_prime_factor = 64;

/// X_k = Σ_j x_j e^{−2πi jk/N} for k = 0 … ⌊N/2⌋.
inline std::vector<std::complex<double>> half_spectrum(const std::vector<double>& x) {
  using Complex = std::complex<double>;
  const std::size_t n = x.size();
  const std::size_t bins = n / 2 + 1;
  if (n == 1) return {Complex(x[0], 0)};  // (KISS FFT has no plan for one point)
  Eigen::FFT<double> fft;
  if (largest_prime_factor(n) <= max_direct_prime_factor) {
    std::vector<Complex> out;
    fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
    fft.fwd(out, x);
    out.resize(bins);
    return out;
  }
  // Bluestein: jk = (j² + k² − (k − j)²)/2, so X_k = c̄_k Σ_j (x_j c̄_j) c_{k−j} with the
  // chirp c_j = e^{iπ j²/N}: a circular convolution, done by FFTs of a power of two
  // m ≥ 2N − 1. The chirp's angle uses j² mod 2N (exact in integers).
  std::size_t m = 1;
  while (m < 2 * n - 1) m *= 2;
  const auto mi = static_cast<Eigen::Index>(m);
  std::vector<Complex> chirp(n), a(m, Complex(0, 0)), b(m, Complex(0, 0)), fa(m), fb(m);
  const auto two_n = static_cast<std::uint64_t>(2 * n);
  for (std::size_t j = 0; j < n; ++j) {
    const auto jj = static_cast<std::uint64_t>(j);
    chirp[j] = std::polar(1.0, pi<double> * static_cast<double>((jj * jj) % two_n) / static_cast<double>(n));
  }
  for (std::size_t j = 0; j < n; ++j) a[j] = x[j] * std::conj(chirp[j]);
  b[0] = chirp[0];
  for (std::size_t j = 1; j < n; ++j) b[j] = b[m - j] = chirp[j];
  fft.fwd(fa.data(), a.data(), mi);
  fft.fwd(fb.data(), b.data(), mi);
  // The inverse transform as conj(fwd(conj(·)))/m reuses the forward plan (and a, b).
  for (std::size_t i = 0; i < m; ++i) a[i] = std::conj(fa[i] * fb[i]);
  fft.fwd(b.data(), a.data(), mi);
  std::vector<Complex> out(bins);
  const double inv_m = 1.0 / static_cast<double>(m);
  for (std::size_t k = 0; k < bins; ++k) out[k] = std::conj(chirp[k]) * std::conj(b[k]) * inv_m;
  return out;
}

}  // namespace detail

/// Single-sided amplitude spectrum of the uniformly sampled `signal` (sample
/// rate fs = `sample_rate`, Hz), any length N, O(N log N).
///
/// With the samples x_j (after subtracting their mean if `remove_mean`) times the
/// window w_j, X_k = Σ_j w_j x_j e^{−2πi jk/N} and
///   amplitudes[k] = c_k |X_k| / Σ_j w_j,   c_k = 1 at DC and at Nyquist (k = N/2, N even), 2 elsewhere,
/// i.e. corrected for the window's coherent gain Σw/N: a sinusoid of amplitude a
/// at a bin frequency reads a at its bin with either window (exactly, for the
/// Hann window, unless that bin is DC or next to Nyquist), and a constant reads
/// itself at DC. The Hann window spreads a sinusoid over the neighbouring bins
/// (a/2 there at a bin frequency) and, between bins, reads at least 0.85 a
/// (rectangular: 0.64 a).
/// @throws std::invalid_argument on an empty or non-finite signal, sample_rate
///         not positive and finite, or a Hann window on fewer than 2 samples.
template <typename Scalar>
Spectrum<Scalar> amplitude_spectrum(const std::vector<Scalar>& signal, Scalar sample_rate, bool remove_mean = false,
                                    SpectrumWindow window = SpectrumWindow::rectangular) {
  using std::isfinite;
  if (signal.empty()) throw std::invalid_argument("amplitude_spectrum: the signal is empty");
  validate::positive("amplitude_spectrum", "sample_rate", sample_rate);
  const std::size_t n = signal.size();
  if (window == SpectrumWindow::hann && n < 2)
    throw std::invalid_argument("amplitude_spectrum: the Hann window needs at least 2 samples, got 1");
  double mean = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!isfinite(signal[i]))
      throw std::invalid_argument("amplitude_spectrum: sample " + std::to_string(i) + " is not finite");
    mean += static_cast<double>(signal[i]);
  }
  mean = remove_mean ? mean / static_cast<double>(n) : 0.0;
  const double dn = static_cast<double>(n);
  std::vector<double> x(n);
  double gain = 0;  // Σ w_j
  for (std::size_t j = 0; j < n; ++j) {
    const double w =
        window == SpectrumWindow::hann ? 0.5 * (1.0 - std::cos(2.0 * pi<double> * static_cast<double>(j) / dn)) : 1.0;
    x[j] = w * (static_cast<double>(signal[j]) - mean);
    gain += w;
  }
  const auto spectrum = detail::half_spectrum(x);
  Spectrum<Scalar> out;
  const std::size_t bins = n / 2 + 1;
  out.frequencies.resize(bins);
  out.angular_frequencies.resize(bins);
  out.amplitudes.resize(bins);
  const double fs = static_cast<double>(sample_rate);
  for (std::size_t k = 0; k < bins; ++k) {
    const bool edge = (k == 0) || (n % 2 == 0 && k == n / 2);
    out.amplitudes[k] = static_cast<Scalar>(std::abs(spectrum[k]) / gain * (edge ? 1.0 : 2.0));
    const double f = static_cast<double>(k) * fs / dn;
    out.frequencies[k] = static_cast<Scalar>(f);
    out.angular_frequencies[k] = static_cast<Scalar>(2.0 * pi<double> * f);
  }
  return out;
}

}  // namespace swayless

// Bindings of sim/spectrum.hpp: amplitude_spectrum() and the Spectrum it
// returns.

#include <cstddef>
#include <sstream>
#include <string>
#include <vector>

#include "common.hpp"

namespace swayless_py {

void bind_spectrum(py::module_& m) {
  using Spectrum = swayless::Spectrum<double>;
  auto spectrum_array = [](const char* name, std::vector<double> Spectrum::*v, const char* doc) {
    return computed(
        name, [v](const Spectrum& s) { return to_numpy<double>(s.*v); },
        [v, name](Spectrum& s, const py::handle& h) { s.*v = vector_of(h, name); }, doc);
  };
  py::class_<Spectrum> spectrum(m, "Spectrum", R"doc(
Single-sided amplitude spectrum returned by amplitude_spectrum(): bins
k = 0 .. N//2 of an N-sample signal. Unpacks as ``freqs, amps = spectrum``
(Hz and signal units); the frequencies in rad/s are ``angular_frequencies``.
A value object: compares equal by value, pickles, to_dict().)doc");
  const auto spectrum_fields = std::make_tuple(
      spectrum_array("frequencies", &Spectrum::frequencies, "bin frequencies f_k = k fs / N, Hz (float64 array)"),
      spectrum_array("angular_frequencies", &Spectrum::angular_frequencies,
                     "bin frequencies 2 pi f_k, rad/s, the unit of wn (float64 array)"),
      spectrum_array("amplitudes", &Spectrum::amplitudes,
                     "amplitude of the sinusoid at each bin, signal units (float64 array)"));
  picklable_value_object(spectrum, spectrum_fields);
  spectrum.def("__len__", [](const Spectrum&) { return 2; })
      .def("__getitem__",
           [](const Spectrum& s, py::ssize_t i) {
             if (i < 0) i += 2;
             if (i == 0) return to_numpy<double>(s.frequencies);
             if (i == 1) return to_numpy<double>(s.amplitudes);
             throw py::index_error("Spectrum unpacks as (frequencies, amplitudes): index " + std::to_string(i));
           })
      .def("__iter__",
           [](const Spectrum& s) {
             return py::iter(py::make_tuple(to_numpy<double>(s.frequencies), to_numpy<double>(s.amplitudes)));
           })
      .def("__repr__", [](const Spectrum& s) {
        std::ostringstream os;
        os.precision(6);
        const std::size_t n = s.amplitudes.size() < s.frequencies.size() ? s.amplitudes.size() : s.frequencies.size();
        std::size_t peak = 0;  // the largest amplitude apart from DC
        for (std::size_t k = 1; k < n; ++k)
          if (peak == 0 || s.amplitudes[k] > s.amplitudes[peak]) peak = k;
        os << "Spectrum(bins=" << s.amplitudes.size();
        if (n > 1)
          os << ", df=" << s.frequencies[1] << " Hz, peak=" << s.amplitudes[peak] << " at " << s.frequencies[peak]
             << " Hz";
        os << ")";
        return os.str();
      });

  m.def(
      "amplitude_spectrum",
      [](const ArrayLike& signal, double sample_rate, bool remove_mean, const std::string& window) {
        const swayless::SpectrumWindow w = swayless::spectrum_window(window);
        std::vector<double> v = vector_of(signal, "signal");
        py::gil_scoped_release release;
        return swayless::amplitude_spectrum(v, sample_rate, remove_mean, w);
      },
      py::arg("signal"), py::arg("sample_rate"), py::arg("remove_mean") = false, py::kw_only(),
      py::arg("window") = "rectangular", R"doc(
Single-sided amplitude spectrum of a uniformly sampled 1-D signal (paper Fig. 8),
by FFT: O(N log N) for any length N (50 000 samples take about a millisecond).

Parameters
----------
signal : array_like, 1-D
    The samples, uniformly spaced in time.
sample_rate : float
    fs, Hz.
remove_mean : bool
    Subtract the mean before the window and the transform (the DC bin is then ~0).
window : {"rectangular", "hann"}, keyword-only
    "rectangular": no window; "hann": the periodic Hann window
    1/2 (1 - cos(2 pi j / N)), far less leakage between bins.

Returns
-------
Spectrum
    Bins k = 0 .. N//2: ``frequencies`` (Hz, k fs / N), ``angular_frequencies``
    (rad/s, 2 pi k fs / N) and ``amplitudes`` (signal units); unpacks as
    ``freqs, amps = amplitude_spectrum(...)``. Amplitudes are corrected for the
    window's coherent gain: a sinusoid of amplitude a at a bin frequency reads a
    at its bin with either window, a constant reads itself at DC (the DC and
    Nyquist bins are not doubled); amps = c |rfft(w x)| / sum(w), c = 2 except
    at DC and Nyquist.

Raises
------
ValueError
    On an empty or non-finite signal, sample_rate <= 0, an unknown window, or
    the Hann window on a single sample. Runs with the GIL released.)doc");
}

}  // namespace swayless_py

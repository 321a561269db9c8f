#pragma once
// Shared helpers of the swayless Python bindings: strict numpy argument
// conversion, string <-> enum parsing and small result structs.

#include <pybind11/complex.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstddef>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "swayless/swayless.hpp"

namespace py = pybind11;

namespace swayless_py {

/// Anything numpy.asarray accepts. Converted (strictly) inside the function so
/// that error messages can name the argument; the type name is only for
/// signatures in help().
struct ArrayLike {
  py::object obj;
};

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// Shape of an array as "(3, 2)".
/// A number for an error message (10 significant digits).
inline std::string fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

inline std::string shape_string(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(a.shape(i));
  }
  if (a.ndim() == 1) s += ",";
  return s + ")";
}

/// numpy.asarray(obj) checked to hold real numbers (integer or floating dtype),
/// then converted to a C-contiguous float64 array of the same shape.
/// @throws py::type_error for non-numeric input (strings, objects, complex, bool)
inline DoubleArray numeric_array(const py::handle& obj, const char* name) {
  py::array arr;
  if (py::isinstance<py::array>(obj)) {
    arr = py::reinterpret_borrow<py::array>(obj);
  } else {
    // numpy raises ValueError for ragged nested sequences; let it through.
    arr = py::module_::import("numpy").attr("asarray")(obj);
  }
  const char kind = arr.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(std::string(name) + " must hold real numbers (an integer or floating dtype), got dtype " +
                         py::str(arr.dtype()).cast<std::string>());
  }
  DoubleArray out = DoubleArray::ensure(arr);
  if (!out) throw py::type_error(std::string(name) + " cannot be converted to a float64 array");
  return out;
}

/// A 1-D float64 array (see numeric_array). @throws py::value_error if not 1-D.
inline DoubleArray vector_arg(const py::handle& obj, const char* name) {
  DoubleArray a = numeric_array(obj, name);
  if (a.ndim() != 1)
    throw py::value_error(std::string(name) + " must be a 1-D array, got a " + std::to_string(a.ndim()) +
                          "-D array of shape " + shape_string(a));
  return a;
}

/// Two 1-D arrays of the same length.
inline void require_same_length(const DoubleArray& a, const char* an, const DoubleArray& b, const char* bn) {
  if (a.shape(0) != b.shape(0))
    throw py::value_error(std::string(an) + " and " + bn + " must have the same length, got " +
                          std::to_string(a.shape(0)) + " and " + std::to_string(b.shape(0)));
}

/// A fresh 1-D numpy array holding a copy of v.
template <typename T, typename Container>
py::array_t<T> to_numpy(const Container& v) {
  py::array_t<T> out(static_cast<py::ssize_t>(v.size()));
  T* p = out.mutable_data();
  std::size_t i = 0;
  for (const auto& x : v) p[i++] = static_cast<T>(x);
  return out;
}

/// Applies f elementwise: a Python scalar in gives a Python scalar out; any
/// array (any shape) in gives an array of the same shape out.
template <typename Out, typename F>
py::object map_unary(const py::handle& obj, const char* name, F&& f) {
  const bool scalar_in = !py::isinstance<py::array>(obj) && !py::isinstance<py::sequence>(obj);
  DoubleArray a = numeric_array(obj, name);
  if (scalar_in && a.ndim() == 0) return py::cast(f(*a.data()));
  py::array_t<Out> out(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()));
  const double* in = a.data();
  Out* o = out.mutable_data();
  const py::ssize_t n = a.size();
  for (py::ssize_t i = 0; i < n; ++i) o[i] = f(in[i]);
  return std::move(out);
}

/// Applies f elementwise to numpy-broadcast (a, b); scalars in, scalar out.
template <typename Out, typename F>
py::object map_binary(const py::handle& ao, const char* an, const py::handle& bo, const char* bn, F&& f) {
  const bool scalar_in = !py::isinstance<py::array>(ao) && !py::isinstance<py::sequence>(ao) &&
                         !py::isinstance<py::array>(bo) && !py::isinstance<py::sequence>(bo);
  DoubleArray a = numeric_array(ao, an), b = numeric_array(bo, bn);
  if (scalar_in && a.ndim() == 0 && b.ndim() == 0) return py::cast(f(*a.data(), *b.data()));
  py::module_ np = py::module_::import("numpy");
  py::tuple both;
  try {
    both = np.attr("broadcast_arrays")(a, b);
  } catch (py::error_already_set& e) {
    if (!e.matches(PyExc_ValueError)) throw;
    throw py::value_error(std::string(an) + " of shape " + shape_string(a) + " and " + bn + " of shape " +
                          shape_string(b) + " cannot be broadcast together");
  }
  DoubleArray ab = DoubleArray::ensure(np.attr("ascontiguousarray")(both[0]));
  DoubleArray bb = DoubleArray::ensure(np.attr("ascontiguousarray")(both[1]));
  py::array_t<Out> out(std::vector<py::ssize_t>(ab.shape(), ab.shape() + ab.ndim()));
  const double* pa = ab.data();
  const double* pb = bb.data();
  Out* o = out.mutable_data();
  const py::ssize_t n = ab.size();
  for (py::ssize_t i = 0; i < n; ++i) o[i] = f(pa[i], pb[i]);
  return std::move(out);
}

/// Per-sample (pointwise, eq. 21) estimates of AlgebraicEstimator.run() and RefinedEstimator.run().
struct EstimatorRun {
  py::array_t<double> wn, zeta, cond, time;
  py::array_t<std::int8_t> status;
};

/// Feeds whole arrays to an estimator in one C++ call (GIL released), exactly a
/// loop of e.update(t[i], x[i]), and records estimate_of(e) after every sample.
template <typename Estimator, typename EstimateOf>
EstimatorRun run_estimator(Estimator& e, const ArrayLike& t_obj, const ArrayLike& x_obj, EstimateOf estimate_of) {
  DoubleArray t = vector_arg(t_obj.obj, "t"), x = vector_arg(x_obj.obj, "x");
  require_same_length(t, "t", x, "x");
  const py::ssize_t n = t.shape(0);
  EstimatorRun r{py::array_t<double>(n), py::array_t<double>(n), py::array_t<double>(n), py::array_t<double>(n),
                 py::array_t<std::int8_t>(n)};
  const double* pt = t.data();
  const double* px = x.data();
  double* wn = r.wn.mutable_data();
  double* zeta = r.zeta.mutable_data();
  double* cond = r.cond.mutable_data();
  double* time = r.time.mutable_data();
  std::int8_t* st = r.status.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      e.update(pt[i], px[i]);
      const auto& s = estimate_of(e);
      wn[i] = s.wn;
      zeta[i] = s.zeta;
      cond[i] = s.condition;
      time[i] = s.time;
      st[i] = static_cast<std::int8_t>(s.status);
    }
  }
  return r;
}

// ---- enums ----------------------------------------------------------------------

/// Makes a bound enum compare equal to its integer code (Python int or numpy
/// integer), so that `status_array == EstimateStatus.valid` works elementwise.
/// pybind11's enum class binding compares strictly by type otherwise.
template <typename E>
void int_comparable(py::enum_<E>& e) {
  auto compare = [](E a, const py::object& b, bool equal) -> py::object {
    using U = typename std::underlying_type<E>::type;
    if (py::isinstance<E>(b)) return py::bool_((a == b.cast<E>()) == equal);
    // Integers only: not bool, not another enum (a different enum's code is not this one's).
    if (!py::isinstance<py::bool_>(b) && !py::hasattr(py::type::of(b), "__members__") && PyIndex_Check(b.ptr())) {
      const auto code = py::reinterpret_steal<py::int_>(PyNumber_Index(b.ptr()));
      if (!code) throw py::error_already_set();
      return py::bool_((static_cast<long long>(static_cast<U>(a)) == code.cast<long long>()) == equal);
    }
    return py::reinterpret_borrow<py::object>(Py_NotImplemented);
  };
  // Replace (not overload) pybind11's strict __eq__/__ne__; __hash__ is unchanged.
  e.attr("__eq__") = py::cpp_function([compare](E a, const py::object& b) { return compare(a, b, true); },
                                      py::name("__eq__"), py::is_method(e), py::arg("other"));
  e.attr("__ne__") = py::cpp_function([compare](E a, const py::object& b) { return compare(a, b, false); },
                                      py::name("__ne__"), py::is_method(e), py::arg("other"));
}

// ---- enum parsing ---------------------------------------------------------------

swayless::StepInput parse_step(const py::handle& h);
swayless::LateLockPolicy parse_late_lock(const py::handle& h);
/// "refined" or "pointwise" (strings only). @throws TypeError / ValueError
swayless::EstimatorKind parse_estimator(const py::handle& h);
/// A count argument that must be >= minimum (before it becomes a size_t: a
/// negative Python int would otherwise wrap or raise an opaque TypeError).
std::size_t count_arg(long long value, long long minimum, const std::string& what);

/// The Shaper's keyword arguments (shared by Shaper() and simulate_maneuver()).
struct ShaperKwargs {
  double K = 0.25, v_max = 240.0, distance = 600.0;
  std::pair<double, double> window{0.35, 0.45};
  std::optional<double> zeta;
  py::object late_lock;
  int max_extra_periods = 4;
  py::object estimator;
  bool offset_known = true;
  long long max_samples = 4096;
  double outlier_threshold = 4.5;
  // the safety settings (docs/reliability.md)
  double max_relative_std = 0.25;
  double sample_timeout = 0.2;
  long long max_consecutive_rejected = 32;
  double identification_travel_limit = 0.5;
};
swayless::ShaperConfig<double> shaper_config(const ShaperKwargs& k);

// ---- registration, one per source file -------------------------------------------

void bind_core(py::module_& m);      // enums, estimator, integrals, tdf, profile
void bind_refined(py::module_& m);   // RefinedEstimator, step response, CRLB
void bind_shaper(py::module_& m);    // RealTimeShaper
void bind_analysis(py::module_& m);  // plants, maneuver, analysis

}  // namespace swayless_py

namespace pybind11 {
namespace detail {
template <>
struct type_caster<swayless_py::ArrayLike> {
  PYBIND11_TYPE_CASTER(swayless_py::ArrayLike, const_name("numpy.typing.ArrayLike"));
  bool load(handle src, bool) {
    if (!src) return false;
    value.obj = reinterpret_borrow<object>(src);
    return true;
  }
  static handle cast(const swayless_py::ArrayLike& v, return_value_policy, handle) { return v.obj.inc_ref(); }
};
}  // namespace detail
}  // namespace pybind11

#pragma once
// Shared helpers of the swayless Python bindings: strict numpy argument
// conversion, the one "feed whole arrays" loop, value semantics of the result
// objects (equality, pickling, to_dict), string <-> enum parsing and the one
// ShaperConfig builder. Keyword aliases of deprecated names and the "unexpected
// keyword argument" check are done on the Python side (swayless/__init__.py).

#include <pybind11/complex.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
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

/// A number for a message or a repr: the library's formatter (10 significant digits).
inline std::string fmt(double v) { return swayless::detail::show_number(v); }

/// Shape of an array as "(3, 2)".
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

/// A 1-D array argument as a std::vector (see vector_arg).
inline std::vector<double> vector_of(const py::handle& obj, const char* name) {
  const DoubleArray v = vector_arg(obj, name);
  return std::vector<double>(v.data(), v.data() + v.shape(0));
}
inline std::vector<double> vector_of(const ArrayLike& a, const char* name) { return vector_of(a.obj, name); }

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

/// Binds the const member function f(t) of T as the method `name`, a function
/// of time: a float t gives a float, an array of any shape an array of its shape
/// (map_unary). The docstring is `summary` followed by the sections on t and on
/// the result, named `result`(t).
template <typename T, typename F>
void def_function_of_time(py::class_<T>& c, const char* name, F f, const std::string& summary, const char* result) {
  const std::string doc = "\n" + summary + R"doc(

Parameters
----------
t : float or array_like
    Time(s), s (any shape).

Returns
-------
float or numpy.ndarray
    )doc" + result + "(t), of t's shape.";
  c.def(
      name,
      [f](const T& v, const ArrayLike& t) {
        return map_unary<double>(t.obj, "t", [&](double s) { return (v.*f)(s); });
      },
      py::arg("t"), doc.c_str());
}

// ---- the one "feed whole arrays" loop ---------------------------------------------

/// Feeds the samples (t[i], x[i]) of two 1-D arrays of the same length (checked:
/// real numbers, 1-D, same length) in one C++ call, in order, the GIL released.
/// make_sink(n) runs first, with the GIL: it allocates the outputs and returns
/// the per-sample step sink(i, t_i, x_i), which must not touch Python objects.
template <typename MakeSink>
void feed_samples(const ArrayLike& t_obj, const ArrayLike& x_obj, MakeSink&& make_sink) {
  const DoubleArray t = vector_arg(t_obj.obj, "t"), x = vector_arg(x_obj.obj, "x");
  require_same_length(t, "t", x, "x");
  const py::ssize_t n = t.shape(0);
  auto sink = make_sink(n);
  const double* pt = t.data();
  const double* px = x.data();
  py::gil_scoped_release release;
  for (py::ssize_t i = 0; i < n; ++i) sink(i, pt[i], px[i]);
}

/// Per-sample (pointwise, eq. 21) estimates of AlgebraicEstimator.run() and RefinedEstimator.run().
struct EstimatorRun {
  py::array_t<double> wn, zeta, condition, time;
  py::array_t<std::int8_t> status;
};

/// Feeds whole arrays to an estimator (feed_samples: exactly a loop of
/// e.update(t[i], x[i])) and records estimate_of(e) after every sample.
template <typename Estimator, typename EstimateOf>
EstimatorRun run_estimator(Estimator& e, const ArrayLike& t, const ArrayLike& x, EstimateOf estimate_of) {
  EstimatorRun r;
  feed_samples(t, x, [&](py::ssize_t n) {
    r = EstimatorRun{py::array_t<double>(n), py::array_t<double>(n), py::array_t<double>(n), py::array_t<double>(n),
                     py::array_t<std::int8_t>(n)};
    return [&e, estimate_of, wn = r.wn.mutable_data(), zeta = r.zeta.mutable_data(), cond = r.condition.mutable_data(),
            time = r.time.mutable_data(), st = r.status.mutable_data()](py::ssize_t i, double ti, double xi) {
      e.update(ti, xi);
      const auto& s = estimate_of(e);
      wn[i] = s.wn;
      zeta[i] = s.zeta;
      cond[i] = s.condition;
      time[i] = s.time;
      st[i] = static_cast<std::int8_t>(s.status);
    };
  });
  return r;
}

/// An estimator fed with a trolley array: update(t, x) feeds update(t, x,
/// trolley[i]), i counting the calls (feed_samples() and run_estimator() call it
/// once per sample, in order).
template <typename Estimator>
struct WithTrolley {
  Estimator& e;
  const double* trolley;
  py::ssize_t i = 0;
  swayless::EstimateStatus update(double t, double x) { return e.update(t, x, trolley[i++]); }
};

/// The trolley array of an estimator's run() or feed(): 1-D, the length of t.
inline DoubleArray trolley_array(const ArrayLike& t, const ArrayLike& trolley) {
  const DoubleArray tr = vector_arg(trolley.obj, "trolley"), tt = vector_arg(t.obj, "t");
  require_same_length(tt, "t", tr, "trolley");
  return tr;
}

// ---- plants: stepping that Ctrl-C interrupts ------------------------------------

/// Whether Plant is the PendulumPlant (its angle, its cost per simulated second).
template <typename Plant>
constexpr bool is_pendulum() {
  return std::is_same<Plant, swayless::PendulumPlant<double>>::value;
}

/// Runs Python's signal handlers from a loop that has released the GIL (Ctrl-C
/// raises KeyboardInterrupt instead of being ignored until the loop ends).
inline void check_signals() {
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
}

/// Simulated time a PendulumPlant advances between signal checks: 1e4 RK4
/// sub-steps at the default max_step of 1 ms.
constexpr double pendulum_chunk = 10.0;

/// swayless::advance_along, interruptible (call with the GIL released). A
/// LinearModePlant is integrated in closed form (O(1) per segment); a
/// PendulumPlant's cost grows with the interval, so a long one is advanced in
/// pendulum_chunk pieces with a signal check after each.
template <typename Plant, typename Switches, typename Velocity>
void advance_along_interruptibly(Plant& plant, double t_end, const Switches& switches, Velocity&& velocity) {
  if constexpr (is_pendulum<Plant>()) {
    const double start = plant.time();
    const double chunks = std::ceil((t_end - start) / pendulum_chunk);
    for (double i = 1; i < chunks; ++i) {
      swayless::advance_along(plant, start + i * pendulum_chunk, switches, velocity);
      check_signals();
    }
  }
  swayless::advance_along(plant, t_end, switches, velocity);
}

// ---- value semantics of the result objects ----------------------------------------

/// One attribute of a result object: its name and docstring, how to read it
/// (what Python sees) and how to restore it from that (unpickling).
template <typename Get, typename Set>
struct Field {
  const char* name;
  const char* doc;
  Get get;  ///< const T& -> the attribute's value
  Set set;  ///< (T&, py::handle) -> restores it
};

/// A data member of T as an attribute.
template <typename T, typename M>
auto member(const char* name, M T::*m, const char* doc) {
  auto get = [m](const T& v) -> M { return v.*m; };
  auto set = [m](T& v, const py::handle& h) { v.*m = h.cast<M>(); };
  return Field<decltype(get), decltype(set)>{name, doc, get, set};
}

/// An attribute computed from T (get) and written back into T (set).
template <typename Get, typename Set>
Field<Get, Set> computed(const char* name, Get get, Set set, const char* doc) {
  return {name, doc, get, set};
}

/// A C++ value (or a Python object) as a Python object.
template <typename V>
py::object to_python(const V& v) {
  if constexpr (std::is_base_of<py::handle, V>::value)
    return py::reinterpret_borrow<py::object>(v);
  else
    return py::cast(v);
}

/// Values as to_dict() gives them: a nested result object as its to_dict(), an
/// enum as its name (a string), anything else (float, int, bool, None, str,
/// numpy array) as is.
inline py::object plain_value(const py::object& v) {
  if (py::hasattr(v, "to_dict")) return v.attr("to_dict")();
  if (py::hasattr(py::type::of(v), "__members__")) return v.attr("name");
  return v;
}

/// Equality of two attribute values: NaN equals NaN (a not-yet-valid estimate
/// equals its copy), arrays compare elementwise with their shapes, nested result
/// objects with their own __eq__.
inline bool same_value(const py::object& a, const py::object& b) {
  if (a.is_none() || b.is_none()) return a.is_none() && b.is_none();
  if (py::isinstance<py::array>(a) || py::isinstance<py::array>(b)) {
    if (!py::isinstance<py::array>(a) || !py::isinstance<py::array>(b)) return false;
    const py::array x = py::reinterpret_borrow<py::array>(a), y = py::reinterpret_borrow<py::array>(b);
    const bool floating = x.dtype().kind() == 'f' && y.dtype().kind() == 'f';
    return py::module_::import("numpy").attr("array_equal")(x, y, py::arg("equal_nan") = floating).cast<bool>();
  }
  if (PyFloat_Check(a.ptr()) && PyFloat_Check(b.ptr())) {
    const double x = a.cast<double>(), y = b.cast<double>();
    return x == y || (std::isnan(x) && std::isnan(y));
  }
  return a.equal(b);
}

/// Binds the fields of a result object T as read-only attributes, plus value
/// equality (__eq__ over the fields, see same_value) and to_dict().
template <typename T, typename... Fs>
void value_object(py::class_<T>& c, const Fs&... fields) {
  (c.def_property_readonly(fields.name, fields.get, fields.doc), ...);
  c.def(
      "__eq__",
      [fields...](const T& a, const py::object& other) -> py::object {
        if (!py::isinstance<T>(other)) return py::reinterpret_borrow<py::object>(Py_NotImplemented);
        const T& b = other.cast<const T&>();
        return py::bool_((same_value(to_python(fields.get(a)), to_python(fields.get(b))) && ...));
      },
      py::arg("other"), "Equal when every attribute is (NaN equals NaN; arrays elementwise).");
  c.attr("__hash__") = py::none();  // mutable-looking value types with arrays: unhashable, like numpy arrays
  c.def(
      "to_dict",
      [fields...](const T& v) {
        py::dict d;
        ((d[fields.name] = plain_value(to_python(fields.get(v)))), ...);
        return d;
      },
      R"doc(The attributes as a dict of plain values.

Returns
-------
dict
    {attribute: value}: floats, ints, bools and None as they are, enums as their
    names (strings), nested result objects as their to_dict(), arrays as numpy
    arrays. Without arrays the dict is JSON-serialisable (json.dumps).)doc");
}

/// Pickling of a default-constructible result object from its fields (the
/// state is the tuple of the attribute values, restored in order).
template <typename T, typename... Fs>
void picklable(py::class_<T>& c, const Fs&... fields) {
  c.def(py::pickle([fields...](const T& v) { return py::make_tuple(to_python(fields.get(v))...); },
                   [fields...](const py::tuple& s) {
                     if (s.size() != sizeof...(fields))
                       throw std::runtime_error("cannot unpickle: expected " + std::to_string(sizeof...(fields)) +
                                                " fields, got " + std::to_string(s.size()));
                     T v{};
                     std::size_t i = 0;
                     (fields.set(v, s[i++]), ...);
                     return v;
                   }));
}

/// value_object() and picklable() over one tuple of fields: a result object that
/// compares equal by value, converts to a dict and pickles.
template <typename T, typename Fields>
void picklable_value_object(py::class_<T>& c, const Fields& fields) {
  std::apply([&](const auto&... f) { value_object(c, f...); }, fields);
  std::apply([&](const auto&... f) { picklable(c, f...); }, fields);
}

/// "Name(1051 samples, t from 0 to 3.5 s)" for the array-holding results.
inline std::string samples_repr(const char* name, const py::array& t) {
  const DoubleArray a = DoubleArray::ensure(t);
  const py::ssize_t n = a ? a.size() : 0;
  std::string s = std::string(name) + "(" + std::to_string(n) + " samples";
  if (n > 0) s += ", t from " + fmt(a.data()[0]) + " to " + fmt(a.data()[n - 1]) + " s";
  return s + ")";
}

/// "[1, 2.5, 3]" for a repr.
inline std::string list_repr(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + fmt(v[i]);
  return s + "]";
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

// ---- argument parsing -------------------------------------------------------------

/// One of named choices [first, last) of (name, value) pairs: the string name of
/// a choice, or (when `enum_name` is set) the enum value itself. @throws
/// ValueError for an unknown name (listing the first `listed` choices), TypeError
/// for anything else.
template <typename Enum, typename It>
Enum parse_choice_in(const py::handle& h, const char* what, It first, It last, std::size_t listed,
                     const char* enum_name) {
  // 'a', 'b' or 'c' (last_or) / 'a', 'b', 'c'
  const auto join = [&](bool last_or) {
    std::string out;
    std::size_t i = 0;
    for (It c = first; c != last && i < listed; ++c, ++i) {
      if (i > 0) out += (last_or && i + 1 == listed) ? " or " : ", ";
      out += std::string("'") + c->first + "'";
    }
    return out;
  };
  if (py::isinstance<py::str>(h)) {
    const std::string s = h.cast<std::string>();
    for (It c = first; c != last; ++c)
      if (s == c->first) return c->second;
    throw py::value_error(std::string(what) + " must be " + join(true) + ", got '" + s + "'");
  }
  if (enum_name && py::isinstance<Enum>(h)) return h.cast<Enum>();
  throw py::type_error(std::string(what) + " must be " +
                       (enum_name ? join(false) + " or a " + enum_name : "the string " + join(true)) + ", got " +
                       py::str(py::type::of(h)).cast<std::string>());
}

/// parse_choice_in() over a list of choices (a keyword of the bindings' own, such as identify()'s damping).
template <typename Enum>
Enum parse_choice(const py::handle& h, const char* what, std::initializer_list<std::pair<const char*, Enum>> choices,
                  const char* enum_name = nullptr) {
  return parse_choice_in<Enum>(h, what, choices.begin(), choices.end(), choices.size(), enum_name);
}

/// A library enum from its names (swayless::EnumNames: the canonical names, the
/// deprecated spellings accepted too), or the enum value itself when `enum_name` is set.
template <typename Enum>
Enum parse_enum(const py::handle& h, const char* what, const char* enum_name = nullptr) {
  const auto& names = swayless::EnumNames<Enum>::names;
  std::vector<std::pair<const char*, Enum>> choices;
  for (const auto& n : names) choices.emplace_back(n.name, n.value);
  return parse_choice_in<Enum>(h, what, choices.begin(), choices.end(), swayless::EnumNames<Enum>::canonical,
                               enum_name);
}

swayless::StepInput parse_step(const py::handle& h);
swayless::LateLockPolicy parse_late_lock(const py::handle& h);
swayless::LockTiming parse_lock_timing(const py::handle& h);
swayless::DampingFit parse_damping_fit(const py::handle& h);
/// "absolute", "relative" or "midpoint" (strings only). @throws TypeError / ValueError
inline swayless::DampingMechanism parse_damping(const py::handle& h) {
  return parse_enum<swayless::DampingMechanism>(h, "damping");
}
/// "rest", "estimate" or "detect" (strings only). @throws TypeError / ValueError
inline swayless::InitialState parse_initial_state(const py::handle& h) {
  return parse_enum<swayless::InitialState>(h, "initial_state");
}
/// "off", "on" or "automatic" (strings only). @throws TypeError / ValueError
inline swayless::SecondMode parse_second_mode(const py::handle& h) {
  return parse_enum<swayless::SecondMode>(h, "second_mode");
}
/// "chain" or "free" (strings only). @throws TypeError / ValueError
inline swayless::SecondModeShare parse_second_mode_share(const py::handle& h) {
  return parse_enum<swayless::SecondModeShare>(h, "second_mode_share");
}
/// "tied" or "free" (strings only). @throws TypeError / ValueError
inline swayless::SecondModeDecay parse_second_mode_decay(const py::handle& h) {
  return parse_enum<swayless::SecondModeDecay>(h, "second_mode_decay");
}
/// "declared", "estimated" or "automatic" (strings only). @throws TypeError / ValueError
inline swayless::LatencyFit parse_latency_fit(const py::handle& h) {
  return parse_enum<swayless::LatencyFit>(h, "latency_fit");
}
/// "refined" or "pointwise" (strings only). @throws TypeError / ValueError
swayless::EstimatorKind parse_estimator(const py::handle& h);

/// A count argument as a std::size_t. A negative Python int would wrap; the
/// library checks the range of the rest. @throws py::value_error if negative
inline std::size_t to_count(long long value, const char* who, const char* what) {
  if (value < 0) swayless::validate::fail(who, what, "be >= 0", static_cast<double>(value));
  return static_cast<std::size_t>(value);
}

/// The seed of a simulation: `seed` or, with `rng` (a numpy.random.Generator),
/// one draw of it over the whole uint64 range; 1 when neither is given.
/// @throws py::type_error if both are given or rng is not a Generator
std::uint64_t seed_from(std::optional<std::uint64_t> seed, const py::object& rng, const char* who);

// ---- the one ShaperConfig builder ---------------------------------------------------

/// The Shaper's keyword arguments (Shaper() and simulate_maneuver()), named as
/// ShaperConfig's fields (window = (window_start, window_end)).
struct ShaperKwargs {
  double K, v_max, distance;
  std::optional<std::pair<double, double>> window;  ///< None: the library's (and lock_timing 'adaptive')
  std::optional<double> known_damping;
  py::object late_lock;  ///< None: the preset's
  int max_extra_periods;
  py::object estimator;
  std::optional<bool> offset_known;   ///< None: true (simulate_maneuver: depends on the offset)
  std::optional<long long> capacity;  ///< None: ShaperConfig's (simulate_maneuver: sized for the window)
  double outlier_threshold, max_relative_std, sample_timeout;
  long long max_consecutive_rejected;
  double identification_travel_limit;
  std::optional<double> drive_acceleration;
  py::object damping;  ///< None: the preset's
  double pre_roll;
  py::object initial_state;  ///< None: the preset's
  bool scale_known;
  double sharp_first_ramp_up_to;
  py::object second_mode;
  py::object second_mode_share;
  py::object second_mode_decay;
  double command_latency;
  py::object lock_timing;  ///< None: 'window' if a window is given, else 'adaptive'
  double target_residual, trial_spacing;
  py::object damping_fit;  ///< None: the preset's ('declared' when damping is given)
  double latency;
  py::object latency_fit;  ///< None: the preset's
  double max_latency;
  py::object preset;  ///< 'default' (ShaperConfig{}) or 'paper' (ShaperConfig::paper())
};

/// The pybind11 arguments of ShaperKwargs, in its order, with ShaperConfig<double>'s
/// defaults (except capacity and offset_known, given: they differ between
/// Shaper() and simulate_maneuver()).
inline auto shaper_kwargs_args(const py::object& capacity_default, const py::object& offset_known_default) {
  const swayless::ShaperConfig<double> d;
  return std::make_tuple(
      py::arg("K") = d.K, py::arg("v_max") = d.v_max, py::arg("distance") = d.distance, py::arg("window") = py::none(),
      py::arg("known_damping") = py::none(), py::arg("late_lock") = py::none(),
      py::arg("max_extra_periods") = d.max_extra_periods,
      py::arg("estimator") = py::str(swayless::to_string(d.estimator)), py::arg("offset_known") = offset_known_default,
      py::arg("capacity") = capacity_default, py::arg("outlier_threshold") = d.outlier_threshold,
      py::arg("max_relative_std") = d.max_relative_std, py::arg("sample_timeout") = d.sample_timeout,
      py::arg("max_consecutive_rejected") = static_cast<long long>(d.max_consecutive_rejected),
      py::arg("identification_travel_limit") = d.identification_travel_limit,
      py::arg("drive_acceleration") = py::none(), py::arg("damping") = py::none(), py::arg("pre_roll") = d.pre_roll,
      py::arg("initial_state") = py::none(), py::arg("scale_known") = d.scale_known,
      py::arg("sharp_first_ramp_up_to") = d.sharp_first_ramp_up_to,
      py::arg("second_mode") = py::str(swayless::to_string(d.second_mode)),
      py::arg("second_mode_share") = py::str(swayless::to_string(d.second_mode_share)),
      py::arg("second_mode_decay") = py::str(swayless::to_string(d.second_mode_decay)),
      py::arg("command_latency") = d.command_latency, py::arg("lock_timing") = py::none(),
      py::arg("target_residual") = d.target_residual, py::arg("trial_spacing") = d.trial_spacing,
      py::arg("damping_fit") = py::none(), py::arg("latency") = d.latency, py::arg("latency_fit") = py::none(),
      py::arg("max_latency") = d.max_latency, py::arg("preset") = py::str("default"));
}

/// f(head..., ShaperKwargs) as a function of (head..., the ShaperKwargs fields),
/// the form pybind11 binds with shaper_kwargs_args(): the Shaper's keywords are
/// listed once, here, for every binding that takes them.
template <typename... Head, typename F>
auto taking_shaper_kwargs(F f) {
  return
      [f](Head... head, double K, double v_max, double distance, std::optional<std::pair<double, double>> window,
          std::optional<double> known_damping, const py::object& late_lock, int max_extra_periods,
          const py::object& estimator, std::optional<bool> offset_known, std::optional<long long> capacity,
          double outlier_threshold, double max_relative_std, double sample_timeout, long long max_consecutive_rejected,
          double identification_travel_limit, std::optional<double> drive_acceleration, const py::object& damping,
          double pre_roll, const py::object& initial_state, bool scale_known, double sharp_first_ramp_up_to,
          const py::object& second_mode, const py::object& second_mode_share, const py::object& second_mode_decay,
          double command_latency, const py::object& lock_timing, double target_residual, double trial_spacing,
          const py::object& damping_fit, double latency, const py::object& latency_fit, double max_latency,
          const py::object& preset) {
        return f(std::forward<Head>(head)..., ShaperKwargs{K,
                                                           v_max,
                                                           distance,
                                                           window,
                                                           known_damping,
                                                           late_lock,
                                                           max_extra_periods,
                                                           estimator,
                                                           offset_known,
                                                           capacity,
                                                           outlier_threshold,
                                                           max_relative_std,
                                                           sample_timeout,
                                                           max_consecutive_rejected,
                                                           identification_travel_limit,
                                                           drive_acceleration,
                                                           damping,
                                                           pre_roll,
                                                           initial_state,
                                                           scale_known,
                                                           sharp_first_ramp_up_to,
                                                           second_mode,
                                                           second_mode_share,
                                                           second_mode_decay,
                                                           command_latency,
                                                           lock_timing,
                                                           target_residual,
                                                           trial_spacing,
                                                           damping_fit,
                                                           latency,
                                                           latency_fit,
                                                           max_latency,
                                                           preset});
      };
}

/// The ShaperConfig of the keywords. The library validates it (RealTimeShaper's
/// constructor: std::invalid_argument -> ValueError).
swayless::ShaperConfig<double> shaper_config(const ShaperKwargs& k);

// ---- registration, one per source file -------------------------------------------

void bind_integrals(py::module_& m);            // estimate/integrals.hpp
void bind_algebraic_estimator(py::module_& m);  // estimate/algebraic_estimator.hpp
void bind_tdf(py::module_& m);                  // design/tdf.hpp
void bind_profile(py::module_& m);              // design/profile.hpp
void bind_robust_shapers(py::module_& m);       // design/robust_shapers.hpp
void bind_ramped_profile(py::module_& m);       // design/ramped_profile.hpp
void bind_stepper_schedule(py::module_& m);     // design/stepper_schedule.hpp
void bind_refined_estimator(py::module_& m);    // estimate/refined_estimator.hpp
void bind_step_response(py::module_& m);        // model/step_response.hpp
void bind_cramer_rao(py::module_& m);           // sim/cramer_rao.hpp: cramer_rao_bound()
void bind_shaper_config(py::module_& m);        // shaper/config.hpp
void bind_shaper_status(py::module_& m);        // shaper/status.hpp
void bind_lock_info(py::module_& m);            // shaper/lock_info.hpp
void bind_real_time_shaper(py::module_& m);     // shaper/real_time_shaper.hpp
void bind_plant(py::module_& m);                // sim/plant.hpp
void bind_maneuver(py::module_& m);             // sim/maneuver.hpp
void bind_analysis(py::module_& m);             // sim/analysis.hpp
void bind_spectrum(py::module_& m);             // sim/spectrum.hpp
void bind_identify(py::module_& m);             // identify(), IdentifyResult, its CRLB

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

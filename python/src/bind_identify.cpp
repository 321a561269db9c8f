// Bindings: offline identification of the swing mode from a log (identify.hpp,
// the driven mode of driven_mode.hpp) and the Cramér–Rao bound of that model
// (sim/cramer_rao.hpp).

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common.hpp"

namespace swayless_py {
namespace {

using IdResult = swayless::IdentifyResult<double>;
using IdOptions = swayless::IdentifyOptions<double>;
using Crlb = swayless::CramerRaoBound<double>;

/// identify()'s damping keyword: a declared mechanism ("absolute", "relative",
/// "midpoint"), "estimate" (β free: DampingFit::estimated) or "auto"
/// (DampingFit::automatic), set into `o` (strings only). @throws TypeError / ValueError
enum class IdentifyDamping { absolute, relative, midpoint, estimate, automatic };
constexpr const char* identify_damping_default = "auto";
void set_identify_damping(const py::handle& h, IdOptions& o) {
  using swayless::DampingFit;
  using swayless::DampingMechanism;
  switch (parse_choice<IdentifyDamping>(h, "damping",
                                        {{"auto", IdentifyDamping::automatic},
                                         {"estimate", IdentifyDamping::estimate},
                                         {"absolute", IdentifyDamping::absolute},
                                         {"relative", IdentifyDamping::relative},
                                         {"midpoint", IdentifyDamping::midpoint}})) {
    case IdentifyDamping::absolute: o.damping = DampingMechanism::absolute; break;
    case IdentifyDamping::relative: o.damping = DampingMechanism::relative; break;
    case IdentifyDamping::midpoint: o.damping = DampingMechanism::midpoint; break;
    case IdentifyDamping::estimate: o.damping_fit = DampingFit::estimated; return;
    case IdentifyDamping::automatic: o.damping_fit = DampingFit::automatic; return;
  }
  o.damping_fit = DampingFit::declared;
}

/// An IdentifyStatus from its to_string() identifier (unpickling).
swayless::IdentifyStatus parse_status(const py::handle& h) { return parse_enum<swayless::IdentifyStatus>(h, "status"); }

/// The options shared by identify() and identify_cramer_rao_bound(). The
/// library checks known_damping and max_iterations; the window's ends are
/// checked here (identify() compares the times with them: a NaN end would keep
/// every sample).
IdOptions identify_options(const py::object& damping, const py::object& initial_state, bool offset_known,
                           bool scale_known, std::optional<double> known_damping, double initial_trolley_velocity,
                           std::optional<std::pair<double, double>> window, const char* who) {
  IdOptions o;
  set_identify_damping(damping, o);
  o.initial_state = parse_initial_state(initial_state);
  o.offset_known = offset_known;
  o.scale_known = scale_known;
  o.known_damping = known_damping;
  o.initial_trolley_velocity = initial_trolley_velocity;
  if (window) {
    swayless::validate::finite(who, "window[0]", window->first);
    swayless::validate::finite(who, "window[1]", window->second);
    if (!(window->first <= window->second))
      swayless::validate::fail(who, "window[1]", "be >= window[0] = " + fmt(window->first), window->second);
  }
  o.window = window;
  return o;
}

/// The arrays of a log: 1-D, the same length (checked here, naming the Python arguments).
std::vector<double> log_array(const ArrayLike& a, const char* name, const DoubleArray* same_as, const char* same_name) {
  const DoubleArray v = vector_arg(a.obj, name);
  if (same_as) require_same_length(*same_as, same_name, v, name);
  return std::vector<double>(v.data(), v.data() + v.shape(0));
}

std::string identify_repr(const IdResult& r) {
  std::string s =
      "IdentifyResult(wn=" + fmt(r.wn) + " +- " + fmt(r.wn_std) + ", zeta=" + fmt(r.zeta) + " +- " + fmt(r.zeta_std);
  if (r.offset != 0 || r.offset_std != 0) s += ", offset=" + fmt(r.offset) + " +- " + fmt(r.offset_std);
  if (r.scale != 1 || r.scale_std != 0) s += ", scale=" + fmt(r.scale) + " +- " + fmt(r.scale_std);
  return s + ", noise_std=" + fmt(r.noise_std) + ", samples=" + std::to_string(r.samples) +
         (r.outliers ? ", outliers=" + std::to_string(r.outliers) : "") +
         (r.damping_clamped ? ", damping_clamped=True" : "") +
         (r.input_damping_estimated ? ", input_damping=" + fmt(r.input_damping) + " +- " + fmt(r.input_damping_std)
                                    : "") +
         (r.latency != 0 || r.latency_estimated ? ", latency=" + fmt(r.latency) + " +- " + fmt(r.latency_std) : "") +
         ", status='" + swayless::to_string(r.status) + "')";
}

const char* identify_doc = R"doc(
Offline identification of the swing mode (wn, zeta) from a log of the payload's
displacement relative to the trolley and the trolley's position, at the same
(possibly non-uniform) times (C++ swayless::identify(), identify.hpp).

Any trolley motion (ideal steps, drive ramps, S-curves, a stop, an arbitrary
move) drives the mode (driven_mode.hpp)

    r'' + 2 zeta wn r' + wn^2 r = -x_i'' - beta x_i',
    relative_k = scale * r(t_k) + offset + n_k,

with beta = 2 zeta wn when the damping acts on the payload's absolute velocity
(air drag, eq. 15 of the paper), 0 when it acts on the swing (rope, hook, pivot
friction), zeta wn (midpoint) when not known; or beta fitted as one more
linear parameter, projected onto its physical range [0, 2 zeta wn]
(damping='estimate'; wn_std widened as for zeta < 0 when projected); or, the
default damping='auto', fitted where the log carries it: the midpoint fit,
then beta estimated instead if the Fisher information of the free-beta model
there gives std(beta) <= zeta wn (the free fit's wn variance is then no more
than the midpoint's worst-case squared bias plus its variance; a short window
after one velocity step never qualifies, a long log with several moves does).
input_damping_estimated says which model the result is. The trolley is interpolated
linearly between samples and the mode discretised exactly (no integrator).
(wn, zeta) are fitted non-linearly from a grid of start values; the scale, the
initial swing and the offset by linear least squares inside (variable
projection); then Levenberg-Marquardt on all of them. Least squares on white
Gaussian noise: the maximum-likelihood estimate, whose wn_std approaches the
Cramer-Rao bound of the model fitted (identify_cramer_rao_bound()). A fitted
zeta < 0 (noise on a mode with zeta ~ 0) is reported as zeta = 0 with
damping_clamped=True; wn stays the unconstrained fit's and wn_std is widened
for the constraint (C++ clamped_damping_wn_std(): the shift of wn over every
plausible zeta >= 0), so that wn +- 1.96 wn_std covers the truth at the
nominal rate within the clamped runs too; unclamped_zeta and unclamped_wn_std
keep the fit's values. With outlier_threshold > 0, samples whose residual
exceeds that many robust standard deviations are dropped and the fit repeated
(at most three rounds). A non-finite value in `relative` marks a lost frame:
the trolley's position there still shapes the input, nothing is fitted there.
The fit runs in one C++ call with the GIL released.

Parameters
----------
t : array_like
    1-D array of sample times, s (finite, strictly increasing, any spacing; the
    log may start before the trolley moves).
relative : array_like
    1-D array of the measured payload displacement relative to the trolley
    (length unit; any unit with scale_known=False), same length as t.
trolley : array_like
    1-D array of the trolley position (length unit), same length as t.
damping : {'auto', 'estimate', 'absolute', 'relative', 'midpoint'}, default 'auto'
    Where the damping acts: beta = 2 zeta wn, 0 or zeta wn (not known: halves
    the worst-case bias of either guess); 'estimate': beta fitted in
    [0, 2 zeta wn]; 'auto': estimated where the log carries it, else the
    midpoint (above). Keyword-only, as are the following.
initial_state : {'rest', 'estimate', 'detect'}, default 'estimate'
    'rest': the payload hangs still at t[0] (r = r' = 0 before any trolley
    motion); 'estimate': r(t[0]) and r'(t[0]) are fitted (a payload already
    swinging); 'detect': both are fitted and the swing kept only if it
    explains significantly more (a chi-square test at 0.1 %;
    initial_state_estimated says which).
offset_known : bool, default False
    False: a constant measurement offset is fitted.
scale_known : bool, default True
    False: a gain of the measurement is fitted (relative in another unit).
known_damping : float or None, default None
    Known damping ratio in [0, 1): fit wn alone (with the nuisance parameters).
initial_trolley_velocity : float, default 0.0
    Trolley velocity before t[0] (0: stopped). With initial_state='rest' the
    velocity jump from it at t[0] kicks the swing.
window : (float, float) or None, default None
    Fit only the samples with window[0] <= t <= window[1] (None: all).
max_iterations : int, default 100
    Levenberg-Marquardt iterations per start, in [1, 100000].
outlier_threshold : float, default 0.0
    Outlier rejection in robust standard deviations (1.4826 * median |residual|);
    <= 0 turns it off.
second_mode : {'off', 'on', 'automatic'}, default 'off'
    A second mode of the same input (a hook-and-payload rig: the payload follows
    Gamma1 r1 + (1 - Gamma1) r2): 'on' fits it (Gamma1 and the second mode's
    frequency, its damping held at the first mode's decay rate); 'automatic'
    keeps it only where the one-mode wn is significantly biased (1 %) and the
    second mode's share is resolved, else the one-mode fit unchanged.
second_mode_share : {'chain', 'free'}, default 'chain'
    The two-mode model's Gamma1: 'chain' fixes it by the two frequencies,
    Gamma1 = w2^2 / (w2^2 - w1^2) (the payload at the end of hook and rope: right
    after a velocity step its jerk is 0); 'free' fits it (a marker elsewhere).
second_mode_decay : {'tied', 'free'}, default 'tied'
    The second mode's damping: 'tied' to the first mode's decay rate (a chain);
    'free' fits it too, with both modes' gains (a fast transient of rope, hook or
    sensor mount excited by the step's jerk, gone in a fraction of a second;
    shares then free). With a latency estimated, the transient is fitted at
    every latency of its profile.
latency : float, default 0.0
    s, >= 0: the swing sees the trolley column this late (a drive that executes
    each command late, the trolley given as commanded).
latency_fit : {'declared', 'estimated', 'automatic'}, default 'declared'
    'declared' uses `latency`; 'estimated' fits it in [0, max_latency] (a profile
    of the fit's cost; wn_std and zeta_std include its uncertainty); 'automatic'
    keeps the estimate only where it lowers the cost by more than chi-square(1)
    at 0.1 % of the noise variance, else `latency`.
max_latency : float, default 0.15
    s, in [0.001, 10]: the estimated latency's range.

Returns
-------
IdentifyResult
    wn, zeta and their standard deviations, the nuisance parameters, the noise
    std estimated from the residuals, and status ('valid' when usable).

Raises
------
TypeError
    For non-numeric arrays, or damping / initial_state not strings.
ValueError
    For arrays that are not 1-D or have different lengths, too few samples for
    the parameters (inside the window), non-finite or non-increasing times,
    non-finite values, known_damping outside [0, 1), max_iterations outside
    [1, 100000], a non-finite or reversed window, or an unknown damping or
    initial_state (the message names the value and the choices).

Examples
--------
>>> r = swayless.identify(t, relative, trolley, damping="absolute")
>>> r.wn, r.wn_std, r.zeta, r.valid
)doc";

const char* identify_crlb_doc = R"doc(
Cramer-Rao lower bound (CRLB) of the parameters identify() fits with the same
options, for a log sampled at t with the trolley at `trolley` and white
Gaussian noise sigma on the relative displacement: sigma^2 (J^T J)^-1, J the
exact Jacobian of the driven-mode model at the truth (sim/cramer_rao.hpp).
Every nuisance parameter fitted (offset, scale, initial swing) costs what it
costs.

Parameters
----------
t : array_like
    1-D array of sample times, s (finite, strictly increasing).
trolley : array_like
    1-D array of the trolley position, same length as t.
wn, zeta : float
    The true mode (wn > 0, 0 <= zeta < 1).
sigma : float
    Noise standard deviation (> 0, units of the relative displacement).
damping : {'auto', 'estimate', 'absolute', 'relative', 'midpoint'}, default 'auto'
    The damping model of the fit (as identify()): 'estimate', beta one more
    parameter; 'auto', the model identify()'s
    rule picks at the truth (estimate if its bound on beta is <= zeta wn, else
    the midpoint). Keyword-only, as are all but t and trolley.
initial_state : {'rest', 'estimate', 'detect'}, default 'estimate'
    As identify(): 'estimate' fits the initial swing ('detect': as 'estimate').
offset_known : bool, default False
    False: the offset is fitted.
scale_known : bool, default True
    False: the scale is fitted.
known_damping : float or None, default None
    Known damping ratio in [0, 1): zeta is not fitted (the model uses it).
initial_trolley_velocity : float, default 0.0
    Trolley velocity before t[0], as identify().
window : (float, float) or None, default None
    Only the samples inside [window[0], window[1]] are fitted.
scale, offset : float, default 1.0 and 0.0
    The true gain and offset of the measurement.
initial_position, initial_velocity : float, default 0.0
    The true r(t[0]) and r'(t[0]) (after the velocity jump at t[0]).
input_damping_fraction : float or None, default None
    The true beta / (2 zeta wn) in [0, 1] where beta is fitted ('estimate',
    'auto'); None: that of a declared damping, 0.5 otherwise.

Returns
-------
CramerRaoBound
    wn_std, zeta_std (NaN when zeta is known) and offset_std (NaN when the
    offset is known).

Raises
------
TypeError
    For non-numeric arrays, or damping / initial_state not strings.
ValueError
    For arrays that are not 1-D or have different lengths, non-finite or
    non-increasing times, non-finite trolley positions, wn <= 0, zeta outside
    [0, 1), sigma not finite and > 0, a non-finite or reversed window, an
    unknown damping or initial_state, too few samples, or a singular Fisher
    information (the log does not tell the fitted parameters apart).

Examples
--------
>>> b = swayless.identify_cramer_rao_bound(t, trolley, wn=4.273, zeta=0.01, sigma=1.0)
>>> b.wn_std
)doc";

}  // namespace

void bind_identify(py::module_& m) {
  // ---- IdentifyResult ---------------------------------------------------------------
  py::class_<IdResult> result(m, "IdentifyResult", R"doc(
The result of identify(): the least-squares fit of the driven mode to a log,
with standard deviations from the covariance s^2 (J^T J)^-1 at the solution,
s^2 = sum r^2 / (n - p).

status: 'ok' (a valid fit: wn > 0, 0 <= zeta < 1, covariance finite); 'no_excitation'
(the log does not tell the parameters apart); 'not_converged' (no fit
converged inside wn > 0, |zeta| < 1); 'damping_out_of_range' (zeta >= 1);
'too_short' (fewer samples than parameters + 2 after outlier rejection). The
numbers are meaningful only when valid.
A value object: compares equal by value (NaN equals NaN), pickles, to_dict().)doc");
  const auto result_fields = std::make_tuple(
      member("wn", &IdResult::wn, "natural frequency, rad/s"),
      member("zeta", &IdResult::zeta, "damping ratio (0 when damping_clamped; the known one when given)"),
      member("wn_std", &IdResult::wn_std, "standard deviation of wn from the fit's covariance, rad/s"),
      member("zeta_std", &IdResult::zeta_std, "standard deviation of zeta (0 when zeta is known)"),
      member("wn_zeta_correlation", &IdResult::wn_zeta_correlation,
             "correlation of the fitted (wn, zeta) (0 when zeta is known)"),
      member("offset", &IdResult::offset, "fitted constant measurement offset (0 when offset_known)"),
      member("offset_std", &IdResult::offset_std, "its standard deviation (0 when offset_known)"),
      member("scale", &IdResult::scale, "fitted gain of the measurement (1 when scale_known)"),
      member("scale_std", &IdResult::scale_std, "its standard deviation (0 when scale_known)"),
      member("initial_position", &IdResult::initial_position,
             "r(t[0]), the swing when the log starts (0 with initial_state='rest')"),
      member("initial_velocity", &IdResult::initial_velocity,
             "r'(t[0]) just after t[0] (with initial_state='rest': minus the trolley's velocity jump)"),
      member("initial_state_estimated", &IdResult::initial_state_estimated,
             "the fit estimated the initial swing (initial_state='estimate', or 'detect' finding one)"),
      member("noise_std", &IdResult::noise_std, "s: the measurement noise std estimated from the residuals"),
      member("samples", &IdResult::samples, "samples fitted (inside the window)"),
      member("parameters", &IdResult::parameters, "p: the number of parameters fitted"),
      member("iterations", &IdResult::iterations, "Levenberg-Marquardt iterations, all starts"),
      member("outliers", &IdResult::outliers, "samples rejected as outliers (0 with outlier_threshold <= 0)"),
      member("damping_clamped", &IdResult::damping_clamped,
             "the fit gave zeta < 0 (noise, zeta ~ 0): reported as zeta = 0, wn unchanged, wn_std widened"),
      member("unclamped_zeta", &IdResult::unclamped_zeta, "the fit's zeta before the clamp (= zeta unless clamped)"),
      member("unclamped_wn_std", &IdResult::unclamped_wn_std,
             "the fit's std of wn before the clamp or the damping bias bound widened it (= wn_std unless "
             "clamped or damping_bias_bound > 0), rad/s"),
      member("wn_input_damping_sensitivity", &IdResult::wn_input_damping_sensitivity,
             "beta held at the midpoint (damping='midpoint', or 'auto' keeping it): the shift of wn per rad/s "
             "that the true beta lies off zeta*wn (first order; NaN otherwise)"),
      member("zeta_input_damping_sensitivity", &IdResult::zeta_input_damping_sensitivity,
             "the same for zeta, per rad/s (NaN otherwise)"),
      member("damping_bias_bound", &IdResult::damping_bias_bound,
             "beta held at the midpoint: the largest shift of wn over the physical range of beta, rad/s, "
             "included in wn_std (0 otherwise)"),
      member("input_damping", &IdResult::input_damping,
             "beta of the model, rad/s: the declared 2 f zeta wn, or the fitted one in [0, 2 zeta wn]"),
      member("input_damping_std", &IdResult::input_damping_std, "its standard deviation (0 when declared), rad/s"),
      member("input_damping_fraction", &IdResult::input_damping_fraction,
             "f = beta / (2 zeta wn): 1 absolute, 0 relative, 0.5 midpoint, or fitted (NaN if zeta <= 0)"),
      member("input_damping_fraction_std", &IdResult::input_damping_fraction_std,
             "its standard deviation (0 when declared)"),
      member("unclamped_input_damping", &IdResult::unclamped_input_damping,
             "the fitted beta before the projection onto [0, 2 zeta wn], rad/s"),
      member("input_damping_estimated", &IdResult::input_damping_estimated,
             "beta was fitted (damping='estimate', or chosen by 'auto')"),
      member("input_damping_clamped", &IdResult::input_damping_clamped,
             "the fitted beta was outside [0, 2 zeta wn] and projected onto it; wn_std widened"),
      member("second_mode", &IdResult::second_mode,
             "the two-mode model (second_mode='on', or chosen by 'automatic') is the result"),
      member("second_wn", &IdResult::second_wn, "the second mode's natural frequency, rad/s (NaN: one mode)"),
      member("second_wn_std", &IdResult::second_wn_std, "its standard deviation, rad/s"),
      member("second_zeta", &IdResult::second_zeta,
             "the second mode's damping ratio: held at zeta wn / second_wn, or fitted (second_decay_free)"),
      member("second_zeta_std", &IdResult::second_zeta_std, "its standard deviation (0 where held)"),
      member("second_decay_free", &IdResult::second_decay_free,
             "second_zeta was fitted (second_mode_decay='free'): a fast transient"),
      member("first_mode_share", &IdResult::first_mode_share,
             "Gamma1, the first mode's share of the payload's response (1 for one mode)"),
      member("first_mode_share_std", &IdResult::first_mode_share_std, "its standard deviation (0 for one mode)"),
      member("share_from_frequencies", &IdResult::share_from_frequencies,
             "the two-mode fit's Gamma1 is the chain's w2^2 / (w2^2 - w1^2) (second_mode_share='chain'; "
             "False: fitted)"),
      member("second_mode_statistic", &IdResult::second_mode_statistic,
             "second_mode='automatic': (wn two - wn one)^2 / (var two - var one), chi-square with 1 dof"),
      member("second_mode_p_value", &IdResult::second_mode_p_value, "its p-value (NaN: not tested)"),
      member("latency", &IdResult::latency, "the input's dead time the result was fitted with, s"),
      member("latency_std", &IdResult::latency_std, "its standard deviation, s (0: declared)"),
      member("latency_estimated", &IdResult::latency_estimated,
             "the estimated latency is the result (latency_fit='estimated', or kept by 'automatic')"),
      member("latency_statistic", &IdResult::latency_statistic,
             "latency_fit='automatic': the cost the estimated latency removes, in noise variances (kept above "
             "10.83); NaN: not tried"),
      member("residual_whiteness_statistic", &IdResult::residual_whiteness_statistic,
             "the Ljung-Box statistic Q of the result's residuals (NaN: fewer than 8 samples)"),
      member("residual_whiteness_lags", &IdResult::residual_whiteness_lags, "its lags L (0: not computed)"),
      member("residual_whiteness_p_value", &IdResult::residual_whiteness_p_value,
             "its chi-square p-value with L dof (below 0.001: the residual is correlated, the model does not "
             "explain the log and wn_std may understate the error)"),
      computed(
          "status", [](const IdResult& r) { return std::string(swayless::to_string(r.status)); },
          [](IdResult& r, const py::handle& h) { r.status = parse_status(h); },
          "'ok', 'no_excitation', 'not_converged', 'damping_out_of_range' or 'too_short'"));
  picklable_value_object(result, result_fields);
  result.def_property_readonly("ok", &IdResult::ok, "status == 'ok'")
      .def_property_readonly("residual_white", &IdResult::residual_white,
                             "the residual passed the whiteness test (p >= 0.001), or it was not computed")
      .def_property_readonly("valid", &IdResult::ok, "status == 'ok' (the older name of ok)")
      .def_property_readonly(
          "participation", [](const IdResult& r) { return r.first_mode_share; }, "the older name of first_mode_share")
      .def_property_readonly(
          "participation_std", [](const IdResult& r) { return r.first_mode_share_std; },
          "the older name of first_mode_share_std")
      .def_property_readonly(
          "participation_from_frequencies", [](const IdResult& r) { return r.share_from_frequencies; },
          "the older name of share_from_frequencies")
      .def("__repr__", &identify_repr);

  // ---- identify() ---------------------------------------------------------------------
  const IdOptions defaults;
  m.def(
      "identify",
      [](const ArrayLike& t_obj, const ArrayLike& relative_obj, const ArrayLike& trolley_obj, const py::object& damping,
         const py::object& initial_state, bool offset_known, bool scale_known, std::optional<double> known_damping,
         double initial_trolley_velocity, std::optional<std::pair<double, double>> window, int max_iterations,
         double outlier_threshold, const py::object& second_mode, const py::object& second_mode_share,
         const py::object& second_mode_decay, double latency, const py::object& latency_fit, double max_latency) {
        const DoubleArray t_arr = vector_arg(t_obj.obj, "t");
        const std::vector<double> t(t_arr.data(), t_arr.data() + t_arr.shape(0));
        const std::vector<double> relative = log_array(relative_obj, "relative", &t_arr, "t");
        const std::vector<double> trolley = log_array(trolley_obj, "trolley", &t_arr, "t");
        IdOptions o = identify_options(damping, initial_state, offset_known, scale_known, known_damping,
                                       initial_trolley_velocity, window, "identify");
        o.max_iterations = max_iterations;
        o.outlier_threshold = outlier_threshold;
        o.second_mode = parse_second_mode(second_mode);
        o.second_mode_share = parse_second_mode_share(second_mode_share);
        o.second_mode_decay = parse_second_mode_decay(second_mode_decay);
        o.latency = latency;
        o.latency_fit = parse_latency_fit(latency_fit);
        o.max_latency = max_latency;
        py::gil_scoped_release release;
        // validates the rest; std::invalid_argument -> ValueError
        return swayless::identify(t, relative, trolley, o);
      },
      py::arg("t"), py::arg("relative"), py::arg("trolley"), py::kw_only(),
      py::arg("damping") = py::str(identify_damping_default),
      py::arg("initial_state") = py::str(swayless::to_string(defaults.initial_state)),
      py::arg("offset_known") = defaults.offset_known, py::arg("scale_known") = defaults.scale_known,
      py::arg("known_damping") = py::none(), py::arg("initial_trolley_velocity") = defaults.initial_trolley_velocity,
      py::arg("window") = py::none(), py::arg("max_iterations") = defaults.max_iterations,
      py::arg("outlier_threshold") = defaults.outlier_threshold,
      py::arg("second_mode") = py::str(swayless::to_string(defaults.second_mode)),
      py::arg("second_mode_share") = py::str(swayless::to_string(defaults.second_mode_share)),
      py::arg("second_mode_decay") = py::str(swayless::to_string(defaults.second_mode_decay)),
      py::arg("latency") = defaults.latency,
      py::arg("latency_fit") = py::str(swayless::to_string(defaults.latency_fit)),
      py::arg("max_latency") = defaults.max_latency, identify_doc);

  // ---- identify_cramer_rao_bound() ------------------------------------------------------
  m.def(
      "identify_cramer_rao_bound",
      [](const ArrayLike& t_obj, const ArrayLike& trolley_obj, double wn, double zeta, double sigma,
         const py::object& damping, const py::object& initial_state, bool offset_known, bool scale_known,
         std::optional<double> known_damping, double initial_trolley_velocity,
         std::optional<std::pair<double, double>> window, double scale, double offset, double initial_position,
         double initial_velocity, std::optional<double> input_damping_fraction) {
        constexpr const char* who = "identify_cramer_rao_bound";
        const DoubleArray t_arr = vector_arg(t_obj.obj, "t");
        const std::vector<double> t(t_arr.data(), t_arr.data() + t_arr.shape(0));
        const std::vector<double> trolley = log_array(trolley_obj, "trolley", &t_arr, "t");
        const IdOptions o = identify_options(damping, initial_state, offset_known, scale_known, known_damping,
                                             initial_trolley_velocity, window, who);
        if (known_damping) swayless::validate::damping_ratio(who, "known_damping", *known_damping);
        swayless::validate::finite(who, "initial_trolley_velocity", initial_trolley_velocity);
        swayless::validate::nonzero(who, "scale", scale);
        swayless::validate::finite(who, "offset", offset);
        swayless::validate::finite(who, "initial_position", initial_position);
        swayless::validate::finite(who, "initial_velocity", initial_velocity);
        swayless::DrivenModeTruth<double> truth;
        truth.wn = wn;
        truth.zeta = zeta;
        truth.scale = scale;
        truth.offset = offset;
        truth.initial_position = initial_position;
        truth.initial_velocity = initial_velocity;
        truth.input_damping_fraction = input_damping_fraction;
        py::gil_scoped_release release;
        // validates the rest (and the Fisher matrix); std::invalid_argument -> ValueError
        return swayless::cramer_rao_bound(t, trolley, o, truth, sigma);
      },
      py::arg("t"), py::arg("trolley"), py::kw_only(), py::arg("wn"), py::arg("zeta"), py::arg("sigma"),
      py::arg("damping") = py::str(identify_damping_default),
      py::arg("initial_state") = py::str(swayless::to_string(defaults.initial_state)),
      py::arg("offset_known") = defaults.offset_known, py::arg("scale_known") = defaults.scale_known,
      py::arg("known_damping") = py::none(), py::arg("initial_trolley_velocity") = defaults.initial_trolley_velocity,
      py::arg("window") = py::none(), py::arg("scale") = 1.0, py::arg("offset") = 0.0,
      py::arg("initial_position") = 0.0, py::arg("initial_velocity") = 0.0,
      py::arg("input_damping_fraction") = py::none(), identify_crlb_doc);
}

}  // namespace swayless_py

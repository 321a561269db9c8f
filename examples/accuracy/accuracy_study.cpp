// accuracy_study: Monte Carlo accuracy of the lock-time identification of one
// mode (issue 5, documentation part). See docs/accuracy.md for the results and
// `accuracy_study --help` for the options.
//
// Scenario: plant of eq. 15-16 (LinearModePlant, exact), ωn = 4.273 rad/s, a
// velocity step V = 60 mm/s at t = 0 from rest, absolute payload position sampled
// uniformly at `rate` on [0, t_lock] with white Gaussian noise σ, estimate taken
// at t_lock = 0.6 s. Methods, all on the same samples of every run:
//   pointwise_eq21      AlgebraicEstimator (eq. 21, ζ estimated) at the lock sample
//   refined             RefinedEstimator::refine(), ζ estimated
//   refined_zeta_known  RefinedEstimator::refine(), ζ known (= the true ζ)
//   rls_arx2            RLS (forgetting factor 1) on e_k = a1 e_{k-1} + a2 e_{k-2} + c,
//                       e = x − V t, poles → (ωn, ζ)  (benchmarks/rls_arx.hpp, u ≡ 1)
//   fft_peak            zero-padded FFT of the mean-removed e over the window,
//                       parabolic interpolation of the magnitude peak (ωn only)
// and the Cramér–Rao bound (step_response.hpp) of every cell.
//
// Outputs a CSV (every scenario × method) and a markdown file with the tables;
// --splice FILE replaces the generated blocks of FILE (docs/accuracy.md).
// Progress goes to stderr (every 10 % of the runs, at least every 5 s; --quiet
// turns it off). The command line is parsed by CLI11: a malformed value
// ("--runs abc", "--runs 5x") is an error naming the option.
// Exit status: 0 success, 1 a --check failed, 2 bad usage or I/O error.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/FFT>
#include <vector>

#include "../../benchmarks/rls_arx.hpp"
#include "swayless/common/validate.hpp"
#include "swayless/estimate/algebraic_estimator.hpp"
#include "swayless/estimate/refined_estimator.hpp"
#include "swayless/model/step_response.hpp"
#include "swayless/sim/cramer_rao.hpp"
#include "swayless/sim/plant.hpp"

namespace {

using swayless::EstimateStatus;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------- configuration

struct Config {
  int runs = 1000;
  int headline_runs = -1;  // -1: same as runs
  std::vector<double> rates{48, 100, 300};
  std::vector<double> sigmas{0, 0.2, 0.5, 1, 2};
  std::vector<double> zetas{0, 0.01, 0.1};
  bool headline = true;
  bool check = false;
  std::uint64_t seed = 1;
  double wn = 4.273, V = 60, t_lock = 0.6;
  double offset = 55, outlier_fraction = 0.01, outlier_size = 20;
  bool quiet = false;
  std::string csv = "accuracy.csv", md = "accuracy_tables.md", splice;
};

/// The whole text is one decimal integer within T's range, normalised to plain
/// digits before CLI11 converts it (CLI11 2.1 reads "010" as octal and "-1" as
/// 2^64 − 1 for an unsigned target).
template <typename T>
CLI::Validator decimal_integer() {
  constexpr bool is_signed = std::numeric_limits<T>::is_signed;
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const std::size_t sign = (is_signed && !s.empty() && s[0] == '-') ? 1 : 0;
        if (s.size() == sign || s.find_first_not_of("0123456789", sign) != std::string::npos)
          return std::string("must be ") + (is_signed ? "an integer" : "a non-negative integer") + ", got '" + s + "'";
        errno = 0;
        if (is_signed) {
          const long long v = std::strtoll(s.c_str(), nullptr, 10);
          if (errno != ERANGE && v >= static_cast<long long>(std::numeric_limits<T>::min()) &&
              v <= static_cast<long long>(std::numeric_limits<T>::max())) {
            s = std::to_string(v);
            return std::string();
          }
        } else {
          const unsigned long long v = std::strtoull(s.c_str(), nullptr, 10);
          if (errno != ERANGE && v <= static_cast<unsigned long long>(std::numeric_limits<T>::max())) {
            s = std::to_string(v);
            return std::string();
          }
        }
        return "must be in [" + std::to_string(std::numeric_limits<T>::min()) + ", " +
               std::to_string(std::numeric_limits<T>::max()) + "], got " + s;
      },
      "", is_signed ? "INT" : "UINT");
}

/// Each comma-separated item of a list is a whole number ("48,1x" names "1x").
const CLI::Validator number_item(
    [](std::string& s) -> std::string {
      char* end = nullptr;
      std::strtod(s.c_str(), &end);
      if (s.empty() || end != s.c_str() + s.size()) return "needs numbers separated by commas, got '" + s + "'";
      return std::string();
    },
    "", "NUMBER");

/// Parses the command line into `c`. Returns an exit status if the program
/// should stop (0 after --help, 2 on a usage error, message on stderr).
std::optional<int> parse(int argc, char** argv, Config& c) {
  CLI::App app{
      "accuracy_study: Monte Carlo accuracy of the lock-time identification of one mode (docs/accuracy.md). "
      "Writes a CSV of every scenario x method and a markdown file of tables. Exit status: 0 success, "
      "1 a --check failed, 2 bad usage or I/O error."};
  app.add_option("--runs", c.runs, "seeded runs per grid cell (at least 2)")
      ->check(decimal_integer<int>())
      ->capture_default_str();
  app.add_option("--headline-runs", c.headline_runs, "runs per headline scenario (at least 2; default: --runs)")
      ->check(decimal_integer<int>());
  auto list = [&](const char* flag, std::vector<double>& v, const char* help) {
    return app.add_option(flag, v, help)->delimiter(',')->type_name("LIST")->check(number_item)->capture_default_str();
  };
  list("--rates", c.rates, "sample rates, Hz, comma-separated (each >= 10)");
  list("--sigmas", c.sigmas, "noise std, mm, comma-separated (each >= 0)");
  list("--zetas", c.zetas, "plant damping ratios, comma-separated (each in [0, 1))");
  bool no_headline = false;
  app.add_flag("--no-headline", no_headline, "skip the headline scenarios (S1, S2, S1+offset, S1+outliers)");
  app.add_option("--seed", c.seed, "base seed (a non-negative integer)")
      ->check(decimal_integer<std::uint64_t>())
      ->capture_default_str();
  app.add_option("--csv", c.csv, "CSV output")->type_name("FILE")->capture_default_str();
  app.add_option("--md", c.md, "markdown tables output")->type_name("FILE")->capture_default_str();
  app.add_option("--splice", c.splice,
                 "also replace the generated blocks of FILE (between <!-- accuracy:NAME:begin --> and "
                 "<!-- accuracy:NAME:end -->)")
      ->type_name("FILE");
  app.add_flag("--check", c.check,
               "exit 1 unless refined std(wn) < pointwise std(wn) in every cell with sigma = 1 and rate = 300, and "
               "no refined result is NaN or unflagged-invalid (and, with headlines, all targets pass)");
  app.add_flag("--quiet,-q", c.quiet, "no progress report on stderr");
  const auto usage_error = [](const std::string& what) {
    std::cerr << "accuracy_study: error: " << what << "\n(run accuracy_study --help for the options)\n";
    return 2;
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return usage_error(e.what());
  }
  c.headline = !no_headline;
  if (c.runs < 2) return usage_error("--runs must be at least 2, got " + std::to_string(c.runs));
  if (c.headline_runs < 0) c.headline_runs = c.runs;
  if (c.headline_runs < 2)
    return usage_error("--headline-runs must be at least 2, got " + std::to_string(c.headline_runs));
  const auto num = swayless::detail::show_number;
  for (double r : c.rates)
    if (!(r >= 10)) return usage_error("--rates: every rate must be >= 10 Hz, got " + num(r));
  for (double s : c.sigmas)
    if (!(s >= 0) || !std::isfinite(s))
      return usage_error("--sigmas: every sigma must be finite and >= 0, got " + num(s));
  for (double z : c.zetas)
    if (!(z >= 0 && z < 1)) return usage_error("--zetas: every zeta must be in [0, 1), got " + num(z));
  return std::nullopt;
}

/// Progress on stderr while the study runs: a line every 10 % of the runs, or
/// at least every 5 s, with the time elapsed and an estimate of the time left.
class Progress {
 public:
  Progress(long long total, bool quiet) : total_(total), quiet_(quiet), start_(Clock::now()), last_(start_) {}
  /// One more run done.
  void tick() {
    ++done_;
    if (quiet_ || total_ <= 0) return;
    const auto now = Clock::now();
    const int decile = static_cast<int>(10 * done_ / total_);
    if (decile <= decile_ && now - last_ < std::chrono::seconds(5)) return;
    decile_ = decile;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double left = elapsed / static_cast<double>(done_) * static_cast<double>(total_ - done_);
    char line[160];
    std::snprintf(line, sizeof line, "accuracy_study: %3d %% (%lld / %lld runs), %.1f s elapsed, ~%.0f s left\n",
                  static_cast<int>(100 * done_ / total_), done_, total_, elapsed, left);
    std::cerr << line << std::flush;
  }

 private:
  using Clock = std::chrono::steady_clock;
  long long total_, done_ = 0;
  bool quiet_;
  int decile_ = 0;
  Clock::time_point start_, last_;
};

// ---------------------------------------------------------------- scenarios and methods

struct Scenario {
  std::string name = "grid";
  double rate = 300, sigma = 1, zeta = 0.01;
  double offset = 0;
  bool offset_known = true;
  double outlier_fraction = 0;
};

enum Method { pointwise = 0, refined, refined_known, rls, fft, method_count };
const char* const kMethodName[method_count] = {"pointwise_eq21", "refined", "refined_zeta_known", "rls_arx2",
                                               "fft_peak"};
const char* const kMethodLabel[method_count] = {"pointwise eq. 21", "refined (ζ fitted)", "refined, ζ KNOWN",
                                                "RLS ARX(2)", "FFT peak"};

enum class Outcome { valid, flagged, invalid };

// valid: status valid. flagged: damping_out_of_range with ζ̂ < 0 (finite ωn̂ > 0):
// its values are included in the statistics. Anything else: no estimate (counted).
Outcome classify(EstimateStatus s, double wn, double zeta) {
  if (!std::isfinite(wn) || !(wn > 0)) return Outcome::invalid;
  if (s == EstimateStatus::ok) return Outcome::valid;
  if (s == EstimateStatus::damping_out_of_range && std::isfinite(zeta) && zeta < 0) return Outcome::flagged;
  return Outcome::invalid;
}

struct Summary {
  double mean = kNaN, std = kNaN, rmse = kNaN, max_abs = kNaN;
};

Summary summarize(const std::vector<double>& v) {
  Summary s;
  if (v.empty()) return s;
  double sum = 0, sum2 = 0, mx = 0;
  for (double x : v) {
    sum += x;
    sum2 += x * x;
    mx = std::max(mx, std::abs(x));
  }
  const double n = static_cast<double>(v.size());
  s.mean = sum / n;
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(ss / (n - 1)) : kNaN;
  s.rmse = std::sqrt(sum2 / n);
  s.max_abs = mx;
  return s;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

struct MethodAcc {
  std::vector<double> wn_err, zeta_err, normalized, reported_std;
  std::vector<double> iterations, rejected;  // refined methods: LM iterations, samples rejected as outliers
  int valid = 0, flagged = 0, invalid = 0;
  std::map<std::string, int> invalid_status;
  void add(Outcome o, const char* status, double wn_err_v, double zeta_err_v) {
    if (o == Outcome::invalid) {
      ++invalid;
      ++invalid_status[status];
      return;
    }
    (o == Outcome::valid ? valid : flagged) += 1;
    wn_err.push_back(wn_err_v);
    if (std::isfinite(zeta_err_v)) zeta_err.push_back(zeta_err_v);
  }
};

struct CellResult {
  Scenario sc;
  int runs = 0;
  std::size_t samples = 0;
  double crlb_wn2 = kNaN, crlb_zeta2 = kNaN, crlb_wn1 = kNaN;  // 2-parameter (ωn, ζ) and 1-parameter (ωn)
  MethodAcc m[method_count];
  std::vector<double> refine_us, refine_known_us;
  int refined_nan = 0, refined_unflagged_invalid = 0;  // over both refined methods
  double rls_vs_batch_max = 0;                         // |ω̂_RLS − ω̂_batch LS| (cross-check of the reuse)
};

// Sample times k/rate, k = 0 … ⌊rate·t_lock⌋ (the lock sample is the last one ≤ t_lock).
std::vector<double> sample_times(double rate, double t_lock) {
  std::vector<double> t;
  for (int k = 0; k / rate <= t_lock + 1e-12; ++k) t.push_back(k / rate);
  return t;
}

// The truth: LinearModePlant (eq. 15-16 integrated exactly), independent of the
// analytic model (step_response.hpp) the refined fit uses.
std::vector<double> truth(const std::vector<double>& t, double wn, double zeta, double V) {
  swayless::LinearModePlant<double> plant(wn, zeta);
  std::vector<double> x;
  x.reserve(t.size());
  double now = 0;
  for (double tk : t) {
    plant.advance(tk - now, V);
    now = tk;
    x.push_back(plant.payload_position());
  }
  return x;
}

// FFT peak picking of the mean-removed relative motion, zero-padded to at least
// 100 s of data (frequency grid ≤ 0.063 rad/s before interpolation).
class FftPeak {
 public:
  explicit FftPeak(double rate) : rate_(rate) {
    n_ = 1;
    while (static_cast<double>(n_) < 100.0 * rate) n_ *= 2;
    in_.assign(n_, 0.0);
    fft_.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  }
  std::size_t size() const { return n_; }
  // Returns ω̂ (NaN if the peak is on the first bin after DC or at Nyquist).
  double operator()(const std::vector<double>& e) {
    double mean = 0;
    for (double v : e) mean += v;
    mean /= static_cast<double>(e.size());
    std::fill(in_.begin(), in_.end(), 0.0);
    for (std::size_t k = 0; k < e.size(); ++k) in_[k] = e[k] - mean;
    fft_.fwd(out_, in_);
    std::size_t best = 1;
    double best_mag = -1;
    for (std::size_t k = 1; k < out_.size(); ++k) {
      const double m = std::abs(out_[k]);
      if (m > best_mag) {
        best_mag = m;
        best = k;
      }
    }
    if (best <= 1 || best + 1 >= out_.size()) return kNaN;
    const double a = std::abs(out_[best - 1]), b = best_mag, c = std::abs(out_[best + 1]);
    const double den = a - 2 * b + c;
    const double delta = den != 0 ? 0.5 * (a - c) / den : 0.0;
    return 2 * M_PI * (static_cast<double>(best) + delta) * rate_ / static_cast<double>(n_);
  }

 private:
  double rate_;
  std::size_t n_;
  std::vector<double> in_;
  std::vector<std::complex<double>> out_;
  Eigen::FFT<double> fft_;
};

// ωn, ζ from the discrete poles of z² − a1 z − a2 (as RlsArx2 does). NaN if real.
std::pair<double, double> poles_to_mode(double a1, double a2, double h) {
  if (!(a1 * a1 + 4 * a2 < 0)) return {kNaN, kNaN};
  const double r = std::sqrt(-a2);
  const double c = std::clamp(a1 / (2 * r), -1.0, 1.0);
  const double sigma = -std::log(r) / h, wd = std::acos(c) / h;
  const double wn = std::sqrt(sigma * sigma + wd * wd);
  return {wn, sigma / wn};
}

std::uint64_t run_seed(std::uint64_t base, int run, double rate) {
  // Common random numbers: the same noise sequence for every σ and ζ of a rate.
  return base * 0x9E3779B97F4A7C15ull + 1000003ull * static_cast<std::uint64_t>(run) +
         static_cast<std::uint64_t>(std::llround(rate)) * 7919ull + 17ull;
}

CellResult run_cell(const Config& cfg, const Scenario& sc, int runs, Progress& progress) {
  CellResult res;
  res.sc = sc;
  res.runs = runs;
  const auto t = sample_times(sc.rate, cfg.t_lock);
  const std::size_t n = t.size();
  res.samples = n;
  const auto x = truth(t, cfg.wn, sc.zeta, cfg.V);
  const double h = 1.0 / sc.rate;
  // CRLB at σ = 1, scaled (it is proportional to σ; 0 for noise-free data).
  const swayless::FitParameters p2{true, !sc.offset_known}, p1{false, !sc.offset_known};
  const auto b2 = swayless::cramer_rao_bound(t, cfg.wn, sc.zeta, cfg.V, 1.0, p2);
  const auto b1 = swayless::cramer_rao_bound(t, cfg.wn, sc.zeta, cfg.V, 1.0, p1);
  res.crlb_wn2 = b2.wn_std * sc.sigma;
  res.crlb_zeta2 = b2.zeta_std * sc.sigma;
  res.crlb_wn1 = b1.wn_std * sc.sigma;

  swayless::RefinedOptions<double> o;
  o.magnitude = cfg.V;
  o.offset_known = sc.offset_known;
  o.capacity = std::max<std::size_t>(n, 8);
  swayless::RefinedOptions<double> ok = o;
  ok.known_damping = sc.zeta;
  swayless::RefinedEstimator<double> est(o), est_known(ok);
  FftPeak fft_peak(sc.rate);
  std::vector<double> y(n), e(n);
  res.refine_us.reserve(static_cast<std::size_t>(runs));
  res.refine_known_us.reserve(static_cast<std::size_t>(runs));

  auto check_refined = [&](const swayless::RefinedEstimate<double>& r) {
    if (!std::isfinite(r.wn) || !std::isfinite(r.zeta) || !std::isfinite(r.wn_std)) ++res.refined_nan;
    if (r.ok() && !(r.wn > 0 && r.zeta >= 0 && r.zeta < 1 && std::isfinite(r.wn_std))) ++res.refined_unflagged_invalid;
  };

  for (int run = 0; run < runs; ++run) {
    std::mt19937_64 rng(run_seed(cfg.seed, run, sc.rate));
    std::normal_distribution<double> gauss(0, 1);
    std::uniform_real_distribution<double> uni(0, 1);
    for (std::size_t k = 0; k < n; ++k) {
      y[k] = x[k] + sc.offset + sc.sigma * gauss(rng);
      if (sc.outlier_fraction > 0 && uni(rng) < sc.outlier_fraction)
        y[k] += uni(rng) < 0.5 ? -cfg.outlier_size : cfg.outlier_size;
      e[k] = y[k] - cfg.V * t[k];
    }

    // 1-3: the algebraic estimator runs inside RefinedEstimator (same eq. 21 solve).
    est.reset();
    est_known.reset();
    for (std::size_t k = 0; k < n; ++k) {
      est.update(t[k], y[k]);
      est_known.update(t[k], y[k]);
    }
    const auto& pw = est.pointwise();
    res.m[pointwise].add(classify(pw.status, pw.wn, pw.zeta), swayless::to_string(pw.status), pw.wn - cfg.wn,
                         pw.zeta - sc.zeta);

    auto t0 = std::chrono::steady_clock::now();
    const auto r = est.refine();
    auto t1 = std::chrono::steady_clock::now();
    res.refine_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    check_refined(r);
    res.m[refined].iterations.push_back(r.iterations);
    res.m[refined].rejected.push_back(static_cast<double>(r.outliers));
    {
      const Outcome oc = classify(r.status, r.wn, r.zeta);
      res.m[refined].add(oc, swayless::to_string(r.status), r.wn - cfg.wn, r.zeta - sc.zeta);
      if (oc != Outcome::invalid && r.wn_std > 0 && std::isfinite(r.wn_std)) {
        res.m[refined].normalized.push_back((r.wn - cfg.wn) / r.wn_std);
        res.m[refined].reported_std.push_back(r.wn_std);
      }
    }

    t0 = std::chrono::steady_clock::now();
    const auto rk = est_known.refine();
    t1 = std::chrono::steady_clock::now();
    res.refine_known_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    check_refined(rk);
    res.m[refined_known].iterations.push_back(rk.iterations);
    res.m[refined_known].rejected.push_back(static_cast<double>(rk.outliers));
    {
      const Outcome oc = classify(rk.status, rk.wn, rk.zeta);
      res.m[refined_known].add(oc, swayless::to_string(rk.status), rk.wn - cfg.wn, kNaN);
      if (oc != Outcome::invalid && rk.wn_std > 0 && std::isfinite(rk.wn_std)) {
        res.m[refined_known].normalized.push_back((rk.wn - cfg.wn) / rk.wn_std);
        res.m[refined_known].reported_std.push_back(rk.wn_std);
      }
    }

    // 4: RLS, forgetting factor 1, on e_k = a1 e_{k-1} + a2 e_{k-2} + c: RlsArx2 with
    //    the input held at u ≡ 1, so its three input terms add up to the constant c.
    swayless_bench::RlsArx2<double> arx(h, 1.0);
    for (std::size_t k = 0; k < n; ++k) arx.update(e[k], 1.0);
    const auto& ae = arx.estimate();
    res.m[rls].add(classify(ae.status, ae.wn, ae.zeta), swayless::to_string(ae.status), ae.wn - cfg.wn,
                   ae.zeta - sc.zeta);
    {
      // Cross-check: batch least squares of the same regression.
      Eigen::Matrix3d nn = Eigen::Matrix3d::Zero();
      Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
      for (std::size_t k = 2; k < n; ++k) {
        const Eigen::Vector3d phi(e[k - 1], e[k - 2], 1.0);
        nn += phi * phi.transpose();
        rhs += phi * e[k];
      }
      const Eigen::Vector3d th = nn.ldlt().solve(rhs);
      const auto batch = poles_to_mode(th(0), th(1), h);
      if (std::isfinite(batch.first) && std::isfinite(ae.wn))
        res.rls_vs_batch_max = std::max(res.rls_vs_batch_max, std::abs(batch.first - ae.wn));
    }

    // 5: FFT peak (ωn only).
    const double wf = fft_peak(e);
    res.m[fft].add(std::isfinite(wf) ? Outcome::valid : Outcome::invalid, "peak_at_edge", wf - cfg.wn, kNaN);
    progress.tick();
  }
  return res;
}

// ---------------------------------------------------------------- output

std::string fmt(double v, int sig = 3) {
  if (std::isnan(v)) return "n/a";
  if (v == 0) return "0";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", sig, v);
  return buf;
}
std::string fmt_signed(double v, int sig = 3) {
  if (std::isnan(v)) return "n/a";
  if (v == 0) return "0";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%+.*g", sig, v);
  return buf;
}
std::string pct(double f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", 100 * f);
  return buf;
}

double crlb_for(const CellResult& c, int m) { return m == refined_known ? c.crlb_wn1 : c.crlb_wn2; }

void write_csv(const std::string& path, const std::vector<CellResult>& cells) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << "scenario,rate_hz,sigma_mm,zeta,offset_mm,offset_known,outlier_fraction,samples,method,runs,n_valid,"
       "n_flagged,n_invalid,invalid_fraction,invalid_statuses,wn_bias,wn_std,wn_rmse,wn_max_abs_err,zeta_bias,"
       "zeta_std,crlb_wn,crlb_zeta,wn_std_over_crlb,wn_bias_over_crlb,calibration_std,mean_reported_wn_std,"
       "refine_median_us,refine_max_us,mean_iterations,max_iterations,mean_rejected_samples\n";
  f.precision(10);
  for (const auto& c : cells)
    for (int m = 0; m < method_count; ++m) {
      const auto& a = c.m[m];
      const auto w = summarize(a.wn_err), z = summarize(a.zeta_err), nz = summarize(a.normalized),
                 rs = summarize(a.reported_std);
      const double crlb = crlb_for(c, m);
      const double crlb_z = (m == refined_known || m == fft) ? kNaN : c.crlb_zeta2;
      std::string statuses;
      for (const auto& kv : a.invalid_status)
        statuses += (statuses.empty() ? "" : ";") + kv.first + ":" + std::to_string(kv.second);
      const bool timed = m == refined || m == refined_known;
      const auto& us = m == refined ? c.refine_us : c.refine_known_us;
      const bool noisy = c.sc.sigma > 0;
      f << c.sc.name << ',' << c.sc.rate << ',' << c.sc.sigma << ',' << c.sc.zeta << ',' << c.sc.offset << ','
        << (c.sc.offset_known ? 1 : 0) << ',' << c.sc.outlier_fraction << ',' << c.samples << ',' << kMethodName[m]
        << ',' << c.runs << ',' << a.valid << ',' << a.flagged << ',' << a.invalid << ','
        << static_cast<double>(a.invalid) / c.runs << ',' << statuses << ',' << w.mean << ',' << w.std << ',' << w.rmse
        << ',' << w.max_abs << ',' << z.mean << ',' << z.std << ',' << crlb << ',' << crlb_z << ','
        << (noisy ? w.std / crlb : kNaN) << ',' << (noisy ? w.mean / crlb : kNaN) << ','
        << (timed && noisy ? nz.std : kNaN) << ',' << (timed ? rs.mean : kNaN) << ','
        << (timed ? percentile(us, 0.5) : kNaN) << ',' << (timed ? percentile(us, 1.0) : kNaN) << ','
        << (timed ? summarize(a.iterations).mean : kNaN) << ',' << (timed ? percentile(a.iterations, 1.0) : kNaN) << ','
        << (timed ? summarize(a.rejected).mean : kNaN) << '\n';
    }
}

const CellResult* find(const std::vector<CellResult>& cells, const std::string& name, double rate, double sigma,
                       double zeta) {
  for (const auto& c : cells)
    if (c.sc.name == name && c.sc.rate == rate && c.sc.sigma == sigma && c.sc.zeta == zeta) return &c;
  return nullptr;
}

struct Target {
  std::string scenario, quantity, target;
  double measured;
  bool pass;
};

std::vector<Target> headline_targets(const std::vector<CellResult>& cells, int total_nan, int total_unflagged) {
  std::vector<Target> out;
  auto efficiency = [&](const CellResult* c, int m, const std::string& label, double std_factor) {
    if (!c) return;
    const auto w = summarize(c->m[m].wn_err), nz = summarize(c->m[m].normalized);
    const double crlb = crlb_for(*c, m);
    out.push_back({label, "std(ω̂) / CRLB", "≤ " + fmt(std_factor), w.std / crlb, w.std <= std_factor * crlb});
    out.push_back({label, "|bias(ω̂)| / CRLB", "≤ 0.25", std::abs(w.mean) / crlb, std::abs(w.mean) <= 0.25 * crlb});
    out.push_back({label, "std((ω̂ − ωn) / wn_std)", "in [0.8, 1.25]", nz.std, nz.std >= 0.8 && nz.std <= 1.25});
    out.push_back({label, "runs without an estimate", "0", static_cast<double>(c->m[m].invalid), c->m[m].invalid == 0});
  };
  efficiency(find(cells, "S1", 300, 1, 0.01), refined, "S1: ζ = 0.01 fitted, 300 Hz, σ = 1 mm", 1.25);
  efficiency(find(cells, "S2", 300, 1, 0), refined_known, "S2: ζ = 0 plant, ζ = 0 known", 1.25);
  efficiency(find(cells, "S1+offset", 300, 1, 0.01), refined, "S1 + 55 mm offset unknown (3-parameter CRLB)", 1.25);
  efficiency(find(cells, "S1+outliers", 300, 1, 0.01), refined, "S1 + 1 % ±20 mm outliers", 1.5);
  out.push_back({"whole study (every refine())", "NaN results", "0", static_cast<double>(total_nan), total_nan == 0});
  out.push_back({"whole study (every refine())", "status valid but ζ̂ ∉ [0, 1) or ωn̂ ≤ 0", "0",
                 static_cast<double>(total_unflagged), total_unflagged == 0});
  return out;
}

// A '|' inside a markdown table cell must be escaped.
std::string md_escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '|') out += '\\';
    out += ch;
  }
  return out;
}

std::string headline_markdown(const std::vector<CellResult>& cells, const std::vector<Target>& targets,
                              const Config& cfg) {
  std::ostringstream os;
  os << "| scenario | quantity | target | measured | |\n|---|---|---|---|---|\n";
  for (const auto& t : targets)
    os << "| " << t.scenario << " | " << md_escape(t.quantity) << " | " << t.target << " | " << fmt(t.measured) << " | "
       << (t.pass ? "pass" : "**FAIL**") << " |\n";
  os << "\nMeasured values behind the ratios (" << cfg.headline_runs << " runs each; ω in rad/s, ωn = " << cfg.wn
     << "):\n\n| scenario | CRLB(ω̂) | std(ω̂) | bias(ω̂) | mean reported wn_std | flagged (ζ̂ < 0) "
        "| refine() median / max µs |\n|---|---|---|---|---|---|---|\n";
  const struct {
    const char* name;
    double zeta;
    int m;
  } rows[] = {
      {"S1", 0.01, refined}, {"S2", 0, refined_known}, {"S1+offset", 0.01, refined}, {"S1+outliers", 0.01, refined}};
  for (const auto& r : rows) {
    const CellResult* c = find(cells, r.name, 300, 1, r.zeta);
    if (!c) continue;
    const auto w = summarize(c->m[r.m].wn_err), rs = summarize(c->m[r.m].reported_std);
    const auto& us = r.m == refined ? c->refine_us : c->refine_known_us;
    os << "| " << r.name << " | " << fmt(crlb_for(*c, r.m), 4) << " | " << fmt(w.std, 4) << " | "
       << fmt_signed(w.mean, 3) << " | " << fmt(rs.mean, 4) << " | " << c->m[r.m].flagged << " / " << c->runs << " | "
       << fmt(percentile(us, 0.5)) << " / " << fmt(percentile(us, 1.0)) << " |\n";
  }
  os << "\nEvery method on the headline data (ω̂ in rad/s; CRLB 2-parameter, or 1-parameter for ζ known; "
        "with the unknown offset both include the offset):\n\n"
        "| scenario | method | CRLB(ω̂) | std(ω̂) | bias(ω̂) | std(ζ̂) | bias(ζ̂) | no estimate | flagged (ζ̂ < 0) |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const char* name : {"S1", "S2", "S1+offset", "S1+outliers"})
    for (const auto& c : cells) {
      if (c.sc.name != name) continue;
      for (int m = 0; m < method_count; ++m) {
        const auto w = summarize(c.m[m].wn_err), z = summarize(c.m[m].zeta_err);
        const bool any = !c.m[m].wn_err.empty();
        os << "| " << name << " | " << kMethodLabel[m] << " | " << fmt(crlb_for(c, m)) << " | "
           << (any ? fmt(w.std) : "none") << " | " << (any ? fmt_signed(w.mean) : "none") << " | "
           << (z.std == z.std ? fmt(z.std) : "n/a") << " | " << (z.mean == z.mean ? fmt_signed(z.mean) : "n/a") << " | "
           << c.m[m].invalid << " / " << c.runs << " | " << c.m[m].flagged << " |\n";
      }
    }
  return os.str();
}

std::string tables_markdown(const std::vector<CellResult>& cells, const Config& cfg) {
  std::ostringstream os;
  const std::vector<int> wn_methods{pointwise, refined, refined_known, rls, fft};
  for (double zeta : cfg.zetas) {
    os << "#### ζ = " << fmt(zeta) << ": ω̂ error, std / bias (rad/s)\n\n"
       << "| rate | σ (mm) | CRLB, ζ fitted | pointwise eq. 21 | refined (ζ fitted) | CRLB, ζ known | "
          "refined, ζ KNOWN | RLS ARX(2) | FFT peak |\n|---|---|---|---|---|---|---|---|---|\n";
    for (double rate : cfg.rates)
      for (double sigma : cfg.sigmas) {
        const CellResult* c = find(cells, "grid", rate, sigma, zeta);
        if (!c) continue;
        auto cell = [&](int m) {
          const auto w = summarize(c->m[m].wn_err);
          if (c->m[m].wn_err.empty()) return std::string("none");
          if (sigma == 0) return "err " + fmt_signed(w.mean, 2);  // noise-free: every run identical
          return fmt(w.std) + " / " + fmt_signed(w.mean, 2);
        };
        os << "| " << fmt(rate) << " | " << fmt(sigma) << " | " << fmt(c->crlb_wn2) << " | " << cell(pointwise) << " | "
           << cell(refined) << " | " << fmt(c->crlb_wn1) << " | " << cell(refined_known) << " | " << cell(rls) << " | "
           << cell(fft) << " |\n";
      }
    os << "\n#### ζ = " << fmt(zeta) << ": ζ̂ error, std / bias; runs without an estimate; flagged (ζ̂ < 0, included)\n\n"
       << "| rate | σ (mm) | CRLB(ζ̂) | pointwise eq. 21 | refined (ζ fitted) | RLS ARX(2) | no estimate: pw / ref / "
          "ref-ζ-known / RLS / FFT | flagged: pw / ref / RLS |\n|---|---|---|---|---|---|---|---|\n";
    for (double rate : cfg.rates)
      for (double sigma : cfg.sigmas) {
        const CellResult* c = find(cells, "grid", rate, sigma, zeta);
        if (!c) continue;
        auto cell = [&](int m) {
          const auto z = summarize(c->m[m].zeta_err);
          if (c->m[m].zeta_err.empty()) return std::string("none");
          if (sigma == 0) return "err " + fmt_signed(z.mean, 2);
          return fmt(z.std) + " / " + fmt_signed(z.mean, 2);
        };
        auto frac = [&](int v) { return pct(static_cast<double>(v) / c->runs); };
        os << "| " << fmt(rate) << " | " << fmt(sigma) << " | " << fmt(c->crlb_zeta2) << " | " << cell(pointwise)
           << " | " << cell(refined) << " | " << cell(rls) << " | " << frac(c->m[pointwise].invalid) << " / "
           << frac(c->m[refined].invalid) << " / " << frac(c->m[refined_known].invalid) << " / "
           << frac(c->m[rls].invalid) << " / " << frac(c->m[fft].invalid) << " | " << frac(c->m[pointwise].flagged)
           << " / " << frac(c->m[refined].flagged) << " / " << frac(c->m[rls].flagged) << " |\n";
      }
    os << "\n";
  }
  // Calibration of the refined estimator's reported std over the noisy grid.
  os << "#### Calibration of the reported `wn_std`: std of (ω̂ − ωn) / wn_std (ideal 1)\n\n"
     << "| rate | σ (mm) |";
  for (double zeta : cfg.zetas) os << " ζ = " << fmt(zeta) << ": fitted / known |";
  os << "\n|---|---|";
  for (std::size_t i = 0; i < cfg.zetas.size(); ++i) os << "---|";
  os << "\n";
  for (double rate : cfg.rates)
    for (double sigma : cfg.sigmas) {
      if (sigma == 0) continue;
      os << "| " << fmt(rate) << " | " << fmt(sigma) << " |";
      for (double zeta : cfg.zetas) {
        const CellResult* c = find(cells, "grid", rate, sigma, zeta);
        if (!c) {
          os << " |";
          continue;
        }
        os << " " << fmt(summarize(c->m[refined].normalized).std) << " / "
           << fmt(summarize(c->m[refined_known].normalized).std) << " |";
      }
      os << "\n";
    }
  return os.str();
}

std::string timing_markdown(const std::vector<CellResult>& cells) {
  std::vector<double> fitted, known;
  for (const auto& c : cells) {
    fitted.insert(fitted.end(), c.refine_us.begin(), c.refine_us.end());
    known.insert(known.end(), c.refine_known_us.begin(), c.refine_known_us.end());
  }
  std::ostringstream os;
  os << "| refine() | calls | median µs | p99 µs | max µs |\n|---|---|---|---|---|\n"
     << "| ζ fitted (2 or 3 parameters) | " << fitted.size() << " | " << fmt(percentile(fitted, 0.5)) << " | "
     << fmt(percentile(fitted, 0.99)) << " | " << fmt(percentile(fitted, 1.0)) << " |\n"
     << "| ζ known (1 or 2 parameters) | " << known.size() << " | " << fmt(percentile(known, 0.5)) << " | "
     << fmt(percentile(known, 0.99)) << " | " << fmt(percentile(known, 1.0)) << " |\n";
  for (double rate : {48.0, 100.0, 300.0}) {
    std::vector<double> f;
    for (const auto& c : cells)
      if (c.sc.rate == rate) f.insert(f.end(), c.refine_us.begin(), c.refine_us.end());
    if (f.empty()) continue;
    os << "| ζ fitted, " << fmt(rate) << " Hz only | " << f.size() << " | " << fmt(percentile(f, 0.5)) << " | "
       << fmt(percentile(f, 0.99)) << " | " << fmt(percentile(f, 1.0)) << " |\n";
  }
  return os.str();
}

void splice(const std::string& path, const std::map<std::string, std::string>& blocks) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  for (const auto& kv : blocks) {
    const std::string begin = "<!-- accuracy:" + kv.first + ":begin -->",
                      end = "<!-- accuracy:" + kv.first + ":end -->";
    const auto b = text.find(begin), e = text.find(end);
    if (b == std::string::npos || e == std::string::npos || e < b) {
      std::cerr << "accuracy_study: " << path << " has no block '" << kv.first << "'; left as is\n";
      continue;
    }
    text = text.substr(0, b + begin.size()) + "\n" + kv.second + text.substr(e);
  }
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << text;
}

}  // namespace

int main(int argc, char** argv) {
  Config cfg;
  if (const auto stop = parse(argc, argv, cfg)) return *stop;
  const auto start = std::chrono::steady_clock::now();
  const long long cells_total = static_cast<long long>(cfg.zetas.size() * cfg.rates.size() * cfg.sigmas.size());
  Progress progress(cells_total * cfg.runs + (cfg.headline ? 4LL * cfg.headline_runs : 0), cfg.quiet);
  std::vector<CellResult> cells;
  try {
    for (double zeta : cfg.zetas)
      for (double rate : cfg.rates)
        for (double sigma : cfg.sigmas) {
          Scenario sc;
          sc.rate = rate;
          sc.sigma = sigma;
          sc.zeta = zeta;
          cells.push_back(run_cell(cfg, sc, cfg.runs, progress));
        }
    if (cfg.headline) {
      Scenario s1;
      s1.name = "S1";
      Scenario s2 = s1;
      s2.name = "S2";
      s2.zeta = 0;
      Scenario off = s1;
      off.name = "S1+offset";
      off.offset = cfg.offset;
      off.offset_known = false;
      Scenario out = s1;
      out.name = "S1+outliers";
      out.outlier_fraction = cfg.outlier_fraction;
      for (const auto& sc : {s1, s2, off, out}) cells.push_back(run_cell(cfg, sc, cfg.headline_runs, progress));
    }
  } catch (const std::exception& ex) {
    std::cerr << "accuracy_study: " << ex.what() << "\n";
    return 2;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  int total_nan = 0, total_unflagged = 0;
  double rls_max = 0;
  for (const auto& c : cells) {
    total_nan += c.refined_nan;
    total_unflagged += c.refined_unflagged_invalid;
    rls_max = std::max(rls_max, c.rls_vs_batch_max);
  }
  const auto targets = cfg.headline ? headline_targets(cells, total_nan, total_unflagged) : std::vector<Target>{};

  std::ostringstream cmd;
  for (int i = 1; i < argc; ++i) cmd << (i > 1 ? " " : "") << argv[i];
  std::ostringstream info;
  info << "Generated by `accuracy_study" << (argc > 1 ? " " : "") << cmd.str() << "`: " << cfg.runs
       << " runs per grid cell, seed " << cfg.seed << ", " << fmt(seconds, 3) << " s wall time. RLS cross-check: "
       << "max |ω̂(RLS) − ω̂(batch least squares)| = " << fmt(rls_max, 2) << " rad/s.\n";
  std::map<std::string, std::string> blocks;
  blocks["info"] = info.str();
  blocks["tables"] = tables_markdown(cells, cfg);
  blocks["timing"] = timing_markdown(cells);
  if (cfg.headline) blocks["headline"] = headline_markdown(cells, targets, cfg);

  try {
    write_csv(cfg.csv, cells);
    std::ofstream md(cfg.md);
    if (!md) throw std::runtime_error("cannot write " + cfg.md);
    md << "# swayless accuracy study: generated tables\n\n" << blocks["info"] << "\n";
    if (cfg.headline) md << "## Headline targets\n\n" << blocks["headline"] << "\n";
    md << "## refine() timing\n\n" << blocks["timing"] << "\n## Grid\n\n" << blocks["tables"];
    if (!cfg.splice.empty()) splice(cfg.splice, blocks);
  } catch (const std::exception& ex) {
    std::cerr << "accuracy_study: " << ex.what() << "\n";
    return 2;
  }

  // Console summary.
  std::cout << "accuracy_study: " << cells.size() << " scenarios, " << fmt(seconds, 3) << " s; CSV " << cfg.csv
            << ", tables " << cfg.md << "\n";
  std::cout << "refine(): NaN results " << total_nan << ", unflagged-invalid " << total_unflagged
            << "; RLS vs batch LS max |dw| " << fmt(rls_max, 2) << "\n";
  bool ok = total_nan == 0 && total_unflagged == 0;
  for (const auto& t : targets) {
    std::cout << (t.pass ? "  pass  " : "  FAIL  ") << t.scenario << ": " << t.quantity << " = " << fmt(t.measured)
              << " (target " << t.target << ")\n";
    ok = ok && t.pass;
  }
  for (const auto& c : cells) {
    if (c.sc.name != "grid" || c.sc.rate != 300 || c.sc.sigma != 1) continue;
    const double sp = summarize(c.m[pointwise].wn_err).std, sr = summarize(c.m[refined].wn_err).std;
    const bool beats = sr < sp;
    std::cout << "  " << (beats ? "pass" : "FAIL") << "  300 Hz, sigma 1, zeta " << c.sc.zeta << ": std(wn) refined "
              << fmt(sr) << " < pointwise " << fmt(sp) << "\n";
    ok = ok && beats;
  }
  if (cfg.check && !ok) {
    std::cerr << "accuracy_study: --check failed\n";
    return 1;
  }
  return 0;
}

/// @file crane_driver/replay.cpp
/// --input FILE: a recorded log through the shaper again (modes.hpp's replay()).

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <swayless/swayless.hpp>
#include <vector>

#include "crane_driver/exit_codes.hpp"
#include "crane_driver/modes.hpp"
#include "crane_driver/report_json.hpp"

namespace crane_driver {
namespace {

using swayless::detail::show_number;

/// One row of the log: the time, the measurement (NaN: a lost frame), the trolley
/// (NaN in a log of the swing relative to the trolley with no trolley column).
struct LogRow {
  double t = 0, measured = 0, trolley = 0;
};

/// The cells of one CSV line, split at its commas.
std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string c;
  while (std::getline(ss, c, ',')) cells.push_back(c);
  return cells;
}

/// The CSV of --log read row by row: the columns t_s, measured_mm and trolley_mm of its
/// header line, or t_s and relative_mm (the swing relative to the trolley, no trolley
/// column: a rig with a swing sensor on the trolley and no encoder, whose trolley is
/// the commanded one); a file, header, line or cell it cannot read exits 2 naming it.
class LogReader {
 public:
  explicit LogReader(const std::string& path) : path_(path), f_(path) {
    if (!f_) fail("--input " + path_ + ": cannot open the file");
    if (!std::getline(f_, header_line_))
      fail("--input " + path_ + ": empty file (a CSV with a header line is expected)");
    header_ = split_cells(header_line_);
    t_ = column("t_s");
    const bool has_relative = std::find(header_.begin(), header_.end(), "relative_mm") != header_.end();
    const bool has_trolley = std::find(header_.begin(), header_.end(), "trolley_mm") != header_.end();
    relative_ = has_relative && !has_trolley;
    measured_ = column(relative_ ? "relative_mm" : "measured_mm");
    if (!relative_) trolley_ = column("trolley_mm");
  }

  /// The log has the swing relative to the trolley and no trolley column.
  bool relative() const { return relative_; }

  /// The next row (empty lines skipped); nullopt at the end of the file.
  std::optional<LogRow> next() {
    std::string line;
    while (std::getline(f_, line)) {
      ++number_;
      if (line.empty()) continue;
      std::vector<std::string> cells = split_cells(line);
      if (line.back() == ',') cells.emplace_back();
      LogRow row;
      row.t = value(cells, t_, false);
      row.measured = value(cells, measured_, true);
      row.trolley = relative_ ? std::numeric_limits<double>::quiet_NaN() : value(cells, trolley_, false);
      return row;
    }
    return std::nullopt;
  }

 private:
  std::size_t column(const char* name) const {
    const auto it = std::find(header_.begin(), header_.end(), name);
    if (it == header_.end())
      fail("--input " + path_ + ": no column '" + name + "' in the header line '" + header_line_ + "'");
    return static_cast<std::size_t>(it - header_.begin());
  }

  /// Cell i of the current line as a number (empty: NaN if `may_be_empty`, a lost frame).
  double value(const std::vector<std::string>& cells, std::size_t i, bool may_be_empty) const {
    if (i >= cells.size()) fail("--input " + path_ + ": line " + std::to_string(number_) + " has too few columns");
    if (cells[i].empty() && may_be_empty) return std::numeric_limits<double>::quiet_NaN();
    char* end = nullptr;
    const double v = std::strtod(cells[i].c_str(), &end);
    if (cells[i].empty() || *end != '\0')
      fail("--input " + path_ + ": line " + std::to_string(number_) + ", column '" + header_[i] + "': '" + cells[i] +
           "' is not a number");
    return v;
  }

  std::string path_;
  std::ifstream f_;
  std::string header_line_;
  std::vector<std::string> header_;
  std::size_t t_ = 0, measured_ = 0, trolley_ = 0;
  bool relative_ = false;
  std::size_t number_ = 1;  // the current line's number (the header's is 1)
};

}  // namespace

nlohmann::json replay(const Options& o) {
  using namespace swayless;
  const std::string& path = *o.input;
  LogReader log(path);
  ShaperConfig<double> config = o.shaper.config();
  config.offset_known = false;
  RealTimeShaper<double> shaper(config);
  std::size_t rows = 0;
  double last_t = 0;
  // a relative log: the host knows the trolley only as commanded (no encoder), and
  // measures the payload as that plus the relative swing: update(t, x) alone
  // (the last command held from the latest time on: a row at an earlier time adds nothing)
  double commanded = 0, velocity = 0;
  std::optional<double> previous_t;
  while (const std::optional<LogRow> row = log.next()) {
    ++rows;
    last_t = row->t;
    ShaperCommand<double> cmd;
    if (log.relative()) {
      if (!previous_t || row->t > *previous_t) {
        if (previous_t) commanded += velocity * (row->t - *previous_t);
        previous_t = row->t;
      }
      cmd = shaper.update(row->t, row->measured + commanded);
      velocity = cmd.velocity;
    } else {
      cmd = shaper.update(row->t, row->measured, row->trolley);
    }
    if (cmd.phase != ShaperPhase::identifying) break;
  }
  if (shaper.phase() == ShaperPhase::identifying)
    fail("--input " + path + ": the log ends at t = " + show_number(last_t) + " s (" + std::to_string(rows) +
         " rows), before the identification window's end " + show_number(config.pre_roll + config.window_end) +
         " s: no lock");
  return replay_json(path, rows, shaper);
}

}  // namespace crane_driver

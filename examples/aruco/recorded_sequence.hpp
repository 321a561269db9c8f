#pragma once
/// @file aruco/recorded_sequence.hpp
/// A recorded camera sequence as aruco_replay --save and aruco_render write it, read
/// back by aruco_replay --load and crane_driver --camera video:DIR:
///
///     DIR/sequence.csv      frame,t_s,trolley_mm[,truth_relative_mm]   (a header line, then one row a frame)
///     DIR/frame_NNNNN.png   the frame of row `frame` (8-bit grey, as the camera gives it)
///
/// t_s is the frame's time stamp (s, increasing), trolley_mm the trolley's position when
/// it was taken (the encoder), truth_relative_mm (optional; synthetic sequences) the true
/// swing relative to the trolley. The rows are read and checked when the sequence is
/// opened; a frame's image when it is asked for.
///
/// Every problem throws std::invalid_argument naming the file, and for sequence.csv the
/// line and the cell: a missing directory or file, a header that is not this format, a
/// row with too few or too many cells, a cell that is not a number, a negative or
/// non-integer frame number, time stamps that do not increase, no rows; an image that
/// cannot be read.

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace swayless::aruco {

/// One row of sequence.csv.
struct RecordedFrame {
  long frame = 0;               ///< the image's number (frame_NNNNN.png)
  double t = 0;                 ///< s, the frame's time stamp
  double trolley = 0;           ///< mm, the trolley's position at the frame
  std::optional<double> truth;  ///< mm, the true swing relative to the trolley, if recorded
  std::size_t line = 0;         ///< its line in sequence.csv (1: the header)
};

class RecordedSequence {
 public:
  /// The header line sequence.csv starts with (a fourth column, truth_relative_mm, may follow).
  static constexpr const char* header = "frame,t_s,trolley_mm";

  /// Reads and checks DIR/sequence.csv (file comment). @throws std::invalid_argument
  explicit RecordedSequence(std::string dir) : dir_(std::move(dir)) {
    const std::string csv = csv_path();
    std::ifstream in(csv);
    if (!in) throw std::invalid_argument("cannot read '" + csv + "' (is '" + dir_ + "' a recorded sequence?)");
    std::string line;
    if (!std::getline(in, line))
      throw std::invalid_argument("'" + csv + "' is empty (expected the header '" + std::string(header) +
                                  "[,truth_relative_mm]')");
    strip_cr(line);
    if (line != header && line != std::string(header) + ",truth_relative_mm")
      throw std::invalid_argument("'" + csv + "' line 1: the header must be '" + std::string(header) +
                                  "[,truth_relative_mm]', got '" + line + "'");
    for (std::size_t number = 2; std::getline(in, line); ++number) {
      strip_cr(line);
      if (line.empty()) continue;
      rows_.push_back(parse_row(line, number));
    }
    if (rows_.empty()) throw std::invalid_argument("'" + csv + "' has no frames (only its header line)");
  }

  const std::string& dir() const noexcept { return dir_; }
  std::string csv_path() const { return dir_ + "/sequence.csv"; }
  const std::vector<RecordedFrame>& rows() const noexcept { return rows_; }
  std::size_t size() const noexcept { return rows_.size(); }

  /// The path of row i's image.
  std::string image_path(std::size_t i) const { return dir_ + "/" + frame_name(rows_.at(i).frame); }
  /// Row i's image as stored. @throws std::invalid_argument naming the file if it cannot be read.
  cv::Mat image(std::size_t i) const {
    const std::string path = image_path(i);
    const std::string where = " (line " + std::to_string(rows_[i].line) + " of '" + csv_path() + "')";
    if (!std::ifstream(path))  // before imread, which would log a warning of its own
      throw std::invalid_argument("cannot read frame '" + path + "'" + where + ": no such file");
    cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (m.empty()) throw std::invalid_argument("cannot read frame '" + path + "'" + where + ": not an image");
    return m;
  }

  /// frame_NNNNN.png
  static std::string frame_name(long k) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "frame_%05ld.png", k);
    return buf;
  }

 private:
  static void strip_cr(std::string& s) {
    if (!s.empty() && s.back() == '\r') s.pop_back();
  }

  RecordedFrame parse_row(const std::string& line, std::size_t number) const {
    const std::string where = "'" + csv_path() + "' line " + std::to_string(number);
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (line.back() == ',') cells.emplace_back();
    if (cells.size() < 3 || cells.size() > 4)
      throw std::invalid_argument(where + ": " + std::to_string(cells.size()) + " cells in '" + line +
                                  "', expected frame,t_s,trolley_mm[,truth_relative_mm]");
    static const char* const names[] = {"frame", "t_s", "trolley_mm", "truth_relative_mm"};
    auto number_of = [&](std::size_t i) {
      const std::string& cell = cells[i];
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
        throw std::invalid_argument(where + ", column '" + names[i] + "': '" + cell + "' is not a finite number");
      return v;
    };
    RecordedFrame r;
    r.line = number;
    const double frame = number_of(0);
    if (!(frame >= 0) || frame != std::floor(frame) || frame > 99999999)
      throw std::invalid_argument(where + ", column 'frame': '" + cells[0] +
                                  "' must be a non-negative integer (the image frame_NNNNN.png)");
    r.frame = static_cast<long>(frame);
    r.t = number_of(1);
    r.trolley = number_of(2);
    if (cells.size() == 4) r.truth = number_of(3);
    if (!rows_.empty() && !(r.t > rows_.back().t))
      throw std::invalid_argument(where + ", column 't_s': " + cells[1] + " s must be after the previous row's " +
                                  std::to_string(rows_.back().t) + " s (line " + std::to_string(rows_.back().line) +
                                  ")");
    return r;
  }

  std::string dir_;
  std::vector<RecordedFrame> rows_;
};

}  // namespace swayless::aruco

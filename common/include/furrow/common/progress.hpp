#pragma once
#include <chrono>
#include <cstdio>
#include <string>

namespace furrow {

// A terminal progress bar with rate and ETA. On a terminal it redraws one line at most ten
// times a second; when stderr is not a terminal (CI, pipes) it prints a plain line every 10 %.
class ProgressBar {
 public:
  ProgressBar(std::string label, double total, std::FILE* out = stderr);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void update(double done);
  void finish();
  // Fraction done in [0, 1], for APIs that report a percentage.
  double fraction() const { return total_ > 0 ? done_ / total_ : 1.0; }

  static std::string format_duration(double seconds);

 private:
  void draw(bool final_line);
  std::string label_;
  double total_;
  double done_ = 0;
  std::FILE* out_;
  bool tty_;
  bool finished_ = false;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace furrow

#include "furrow/common/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace furrow {

ProgressBar::ProgressBar(std::string label, double total, std::FILE* out)
    : label_(std::move(label)), total_(total), out_(out), tty_(isatty(fileno(out)) != 0),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

ProgressBar::~ProgressBar() { finish(); }

std::string ProgressBar::format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

void ProgressBar::update(double done) {
  done_ = std::clamp(done, 0.0, total_);
  const auto now = std::chrono::steady_clock::now();
  if (tty_) {
    if (now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    draw(false);
  } else {
    const int decile = static_cast<int>(fraction() * 10.0);
    if (decile != last_decile_) {
      last_decile_ = decile;
      draw(false);
    }
  }
}

void ProgressBar::finish() {
  if (finished_) return;
  finished_ = true;
  done_ = total_;
  draw(true);
}

void ProgressBar::draw(bool final_line) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double f = fraction();
  const double eta = f > 0 ? elapsed * (1.0 - f) / f : NAN;
  constexpr int width = 30;
  const int filled = static_cast<int>(f * width);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(width, '.');
  if (tty_) {
    std::fprintf(out_, "\r%s [%s] %5.1f%%  elapsed %s  ETA %s ", label_.c_str(), bar.c_str(),
                 100.0 * f, format_duration(elapsed).c_str(),
                 final_line ? "00:00" : format_duration(eta).c_str());
    if (final_line) std::fputc('\n', out_);
  } else {
    std::fprintf(out_, "%s %5.1f%%  elapsed %s  ETA %s\n", label_.c_str(), 100.0 * f,
                 format_duration(elapsed).c_str(),
                 final_line ? "00:00" : format_duration(eta).c_str());
  }
  std::fflush(out_);
}

}  // namespace furrow

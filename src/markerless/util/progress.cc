#include "markerless/util/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include <fmt/format.h>

namespace markerless {

ProgressBar::ProgressBar(std::string label, std::size_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled),
      is_terminal_(isatty(fileno(stderr)) != 0) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(std::size_t done, const std::string& extra) {
  if (!enabled_ || finished_) return;
  done = std::min(done, total_);
  const double fraction = total_ == 0 ? 1.0 : static_cast<double>(done) / total_;
  if (!is_terminal_) {
    const int decile = static_cast<int>(fraction * 10.0);
    if (decile == last_decile_) return;
    last_decile_ = decile;
  }
  constexpr int kWidth = 24;
  const int filled = static_cast<int>(fraction * kWidth);
  const double seconds = timer_.ElapsedSeconds();
  const double rate = seconds > 0 ? done / seconds : 0.0;
  const std::string line =
      fmt::format("{} [{}{}] {}/{}  {:.1f}/s  {}", label_, std::string(filled, '#'),
                  std::string(kWidth - filled, ' '), done, total_, rate, extra);
  std::fprintf(stderr, is_terminal_ ? "\r%s\033[K" : "%s\n", line.c_str());
  std::fflush(stderr);
}

void ProgressBar::Finish() {
  if (!enabled_ || finished_) return;
  finished_ = true;
  if (is_terminal_) std::fprintf(stderr, "\n");
}

}  // namespace markerless

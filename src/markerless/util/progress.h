// A one-line progress bar on stderr: "label [#####     ] 12/40  3.1 it/s  extra".
// Redrawn in place on a terminal; on a pipe or file it prints at most every 10%.
#pragma once

#include <cstddef>
#include <string>

#include "markerless/util/timer.h"

namespace markerless {

class ProgressBar {
 public:
  ProgressBar(std::string label, std::size_t total, bool enabled = true);
  ~ProgressBar();
  // Marks `done` items complete; `extra` is appended to the line (e.g. "E=0.12").
  void Update(std::size_t done, const std::string& extra = "");
  // Completes the line (called by the destructor if not called before).
  void Finish();

 private:
  std::string label_;
  std::size_t total_;
  bool enabled_;
  bool is_terminal_;
  bool finished_ = false;
  int last_decile_ = -1;
  Timer timer_;
};

}  // namespace markerless

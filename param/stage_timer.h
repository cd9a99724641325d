// Per-stage wall-clock times of a parameterization, appended to its stats and, unless quiet,
// printed on stderr as "[tag] stage seconds". Shared by pgp.cpp and integer_grid_map.cpp.
#pragma once
#include "field/design.h"
#include <chrono>
#include <cstdio>
#include <vector>

namespace qr {

class StageTimer {
 public:
  StageTimer(bool quiet, const char* tag, std::vector<StageTime>& times)
      : quiet_(quiet), tag_(tag), times_(times), last_(clock::now()) {}
  // Records the time since the previous stage (or construction) under `stage`.
  void done(const char* stage) {
    const auto now = clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    times_.push_back({stage, s});
    if (!quiet_) std::fprintf(stderr, "[%s] %-22s %8.3f s\n", tag_, stage, s);
  }

 private:
  using clock = std::chrono::steady_clock;
  bool quiet_;
  const char* tag_;
  std::vector<StageTime>& times_;
  clock::time_point last_;
};

}  // namespace qr

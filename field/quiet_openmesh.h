// Silencing OpenMesh: its readers, writers and add_face print to its own log streams (and some
// to std::cerr) when they refuse something we then report ourselves, once, in one line.
#pragma once
#include <OpenMesh/Core/System/omstream.hh>
#include <iostream>

namespace qr {

// Silences OpenMesh's log streams and std::cerr/std::clog (some readers write there directly)
// while alive: a refused file is reported once, by our InputError.
class QuietOpenMesh {
 public:
  QuietOpenMesh()
      : streams_{&omerr(), &omlog(), &omout()},
        cerr_(std::cerr.rdbuf(nullptr)),
        clog_(std::clog.rdbuf(nullptr)) {
    for (int i = 0; i < 3; ++i) {
      enabled_[i] = streams_[i]->is_enabled();
      streams_[i]->disable();
    }
  }
  ~QuietOpenMesh() {
    for (int i = 0; i < 3; ++i)
      if (enabled_[i]) streams_[i]->enable();
    std::cerr.rdbuf(cerr_);
    std::cerr.clear();
    std::clog.rdbuf(clog_);
    std::clog.clear();
  }
  QuietOpenMesh(const QuietOpenMesh&) = delete;
  QuietOpenMesh& operator=(const QuietOpenMesh&) = delete;

 private:
  OpenMesh::mostream* streams_[3];
  bool enabled_[3] = {};
  std::streambuf* cerr_;
  std::streambuf* clog_;
};

}  // namespace qr

// What the command-line programs share: one-line messages, CLI11 parsing with our exit codes, and
// a fixed BLAS thread count.
#pragma once
#include "field/field.h"
#include "field/field_io.h"

#include <CLI/CLI.hpp>
#include <dlfcn.h>
#include <map>
#include <vector>
#include <iostream>
#include <optional>
#include <string>

namespace qr {

// Same output on every machine: OpenBLAS (CHOLMOD's BLAS) splits its sums by its thread count,
// which follows the core count (or OPENBLAS_NUM_THREADS), and other splits round differently (the
// torus at 400 quads: 1 thread gives other coordinates than 2). Fixed at 2, this machine's count,
// so the outputs measured here stay; looked up at run time, as another BLAS has no such call.
inline void fix_blas_threads() {
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(2);
}

// Messages are one line: newlines become spaces, trailing spaces go.
inline std::string one_line(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

// Parses the command line; returns the exit code when the program must stop: 0 after --help,
// 2 (with one line "<program>: ... (see --help)") for a usage error.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv, const std::string& program) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << program << ": " << one_line(e.what()) << " (see --help)\n";
    return 2;
  }
  return std::nullopt;
}

// "3 x +1/4, 1 x -1/2" (or "none"), from the most negative index up.
inline std::string singularity_summary(const std::vector<Singularity>& list, int N) {
  std::map<int, int> count;
  for (const auto& s : list) ++count[s.numerator];
  std::string text;
  for (const auto& [numerator, n] : count)
    text += (text.empty() ? "" : ", ") + std::to_string(n) + " x " + (numerator > 0 ? "+" : "") + index_string(numerator, N);
  return text.empty() ? "none" : text;
}

}  // namespace qr

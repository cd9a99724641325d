// What the command-line programs share: one-line messages, CLI11 parsing with our exit codes, the
// automatic field's options, a fixed BLAS thread count and the libraries' idle threads kept quiet.
#pragma once
#include "field/auto_field.h"
#include "field/field.h"
#include "field/field_io.h"

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <dlfcn.h>
#include <unistd.h>
#include <map>
#include <sstream>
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

// Threads the libraries start that cost more than they give. Call first in main, with main's argv.
// - OpenBLAS's idle worker spins on sched_yield for 2^28 cycles after each job before it sleeps,
//   and CHOLMOD's calls come often enough that it never sleeps: igea at 10k quads made 450,000
//   calls, 2.3 s of system and 1 s of user time (of 10.4 s), a core taken from the other programs
//   and from our own threads. OPENBLAS_THREAD_TIMEOUT = 4 (2^4 cycles, the minimum) lets it sleep
//   at once; how the sums are split, and so the output, does not change.
// - CHOLMOD's supernodal factorization opens an OpenMP region of 4 threads (fixed when it was
//   built) for each of its small scatter and gather loops: spot at 5000 quads opens 380,000, and
//   the 4 threads on 2 cores spin, wait and wake each other: 50,000 context switches, 0.35 s of
//   system time and about 0.5 s of user time of 5.6 s. OMP_THREAD_LIMIT = 1 runs them on the
//   calling thread (the loops copy, they do not sum: the output does not change); its BLAS calls
//   keep OpenBLAS's 2 threads.
// Both are read when the libraries load, before main, so the program runs itself again with the
// ones not set (by the user, or in the program run again). Returns without doing anything when
// both are set or the libraries are others (no OpenBLAS, no GNU OpenMP), and when the new run
// cannot start (the threads then behave as before).
inline void quiet_library_threads(char** argv) {
  bool again = false;
  auto set = [&again](const char* name, const char* value, const char* library_symbol) {
    if (std::getenv(name) || !dlsym(RTLD_DEFAULT, library_symbol)) return;
    again = ::setenv(name, value, 1) == 0 || again;
  };
  set("OPENBLAS_THREAD_TIMEOUT", "4", "openblas_set_num_threads");
  set("OMP_THREAD_LIMIT", "1", "omp_get_thread_limit");
  if (again) ::execv("/proc/self/exe", argv);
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

// The automatic field's clean-up options (AutoFieldOptions) on the command line, each help text
// starting with `context` ("with --auto: " in nsymfield); `unit` is what --cancel-distance counts.
// --free-loops sets `free_loops` (AutoFieldOptions::seamless_loops is its negation).
inline void add_auto_field_options(CLI::App& app, AutoFieldOptions& options, bool& free_loops, const std::string& context,
                                   const std::string& unit) {
  app.add_option("--alignment-weight", options.alignment_weight,
                 context + "strength of the field's curvature alignment (0 = smoothest field; default 10)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--cancel-distance", options.cancel_distance,
                 context + "singularities of index sum 0 within this many " + unit + " cancel (default 2); wider ones " +
                     "too while the field's energy grows at most --cancel-tolerance per doubling of the radius")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--cancel-tolerance", options.cancel_energy_tolerance,
                 context + "relative growth of the field's smoothness energy a wider cancellation stage may cost " +
                     "(default 0.2; 0 = only stages that do not raise it)")
      ->check(CLI::NonNegativeNumber);
  std::ostringstream spread_default;  // the caller's default (nsymfield 1, quadremesh 0)
  spread_default << options.curvature_spread;
  app.add_option("--curvature-spread", options.curvature_spread,
                 context + "spread the surface's curvature over this many " + unit + " before placing singularities, " +
                     "so that a coarse and a fine mesh of one shape get the same ones (default " + spread_default.str() +
                     "; 0 = the mesh's own: cones at single vertices of a coarse mesh become singularities)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--free-loops", free_loops,
               context + "leave the field's turning numbers along the homology generator loops to its design " +
                   "(N = 4; default: whole turns, trivial Z4 holonomy, which a seamless quad grid needs)");
}

}  // namespace qr

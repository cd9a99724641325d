// Deterministic data parallelism for the solvers' long loops: [0, n) is cut into `chunk_count`
// chunks, a number fixed here and not taken from the machine, and the chunks run on up to that
// many threads. A caller that reduces keeps one partial per chunk and combines them in chunk
// order, so results are the same bit for bit on any machine and with any thread count (the
// guide's "same input, same output"). Short loops run the same chunks on the calling thread.
#pragma once
#include <algorithm>
#include <array>
#include <cstddef>
#include <thread>
#include <vector>

namespace qr {

constexpr int chunk_count = 8;

// Calls f(chunk, begin, end) for each of the `chunk_count` chunks of [0, n) (some may be empty), on
// the calling thread alone when n < serial_below (items too cheap to be worth a thread).
template <class F>
void for_each_chunk(std::size_t n, F&& f, std::size_t serial_below = std::size_t{1} << 15) {
  auto bounds = [n](int c) { return n * c / chunk_count; };
  const int threads = n < serial_below ? 1
                      : std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, chunk_count);
  auto run = [&](int t) {
    for (int c = t; c < chunk_count; c += threads) f(c, bounds(c), bounds(c + 1));
  };
  if (threads == 1) return run(0);
  std::vector<std::jthread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(run, t);
  run(0);
}

// The sum over [0, n) of term(i), in chunks: each chunk sums in index order, the chunks' sums are
// added in chunk order.
template <class F>
double chunked_sum(std::size_t n, F&& term) {
  std::array<double, chunk_count> partial{};
  for_each_chunk(n, [&](int c, std::size_t begin, std::size_t end) {
    double s = 0;
    for (std::size_t i = begin; i < end; ++i) s += term(i);
    partial[c] = s;
  });
  double total = 0;
  for (double s : partial) total += s;
  return total;
}

}  // namespace qr

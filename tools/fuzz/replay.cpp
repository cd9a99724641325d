// A libFuzzer target's entry point driven without libFuzzer, so that a g++ sanitizer build can fuzz
// for a bounded time (tools/test.sh runs it in build-asan/): every seed as it is, then mutations of
// the seeds drawn from a fixed-seed generator (the same sequence on every run) until SECONDS have
// passed or MAX inputs have run. A sanitizer report or a crash ends the process; an input running
// longer than TIMEOUT seconds is a hang. The input being run is kept in LAST_INPUT (removed at the
// end), so a finding can be replayed with the libFuzzer build: `build-fuzz/<target> LAST_INPUT`.
//   replay_<target> [--format-byte] SECONDS MAX TIMEOUT LAST_INPUT SEED...
// --format-byte prefixes each seed with the byte fuzz_load_mesh reads the format from ('0' .obj,
// '1' .off, '2' .ply, '3' .stl; other seeds are skipped), as tools/fuzz/run.sh does.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::string;

// Tokens the parsers treat specially: numbers at the edges of their ranges, and statements and
// header lines of the four mesh formats and of the constraints JSON.
const char* const tokens[] = {
    "nan", "inf", "-inf", "-1", "0", "1e308", "1e-320", "4294967297", "-2147483649", "99999999999999999999",
    "\nv 0 0 0\n", "\nf 1 2 3\n", "\nf -1 -2 -3\n", "/", "//", "OFF\n", "3 1 0\n", "ply\n",
    "format ascii 1.0\n", "format binary_little_endian 1.0\n", "element vertex 3\n", "element face 1\n",
    "property float x\n", "property list uchar int vertex_indices\n", "end_header\n", "solid x\n",
    "facet normal 0 0 1\n", "vertex 1 2 3\n", "endfacet\n", "\"vertex\": ", "\"face\": ", "\"position\": ",
    "\"index\": \"1/4\"", "\"direction\": [1, 0, 0]", "\"auto\": true", "[", "]", "{", "}", ",", "\"N\": 7"};

Bytes mutate(const std::vector<Bytes>& seeds, std::mt19937& random) {
  auto pick = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(random); };
  Bytes input = seeds[pick(seeds.size())];
  for (std::size_t k = 1 + pick(4); k > 0; --k) {
    const std::size_t at = input.empty() ? 0 : pick(input.size() + 1);
    const std::size_t length = input.size() > at ? 1 + pick(std::min<std::size_t>(input.size() - at, 64)) : 0;
    switch (pick(7)) {
      case 0:  // flip a bit
        if (at < input.size()) input[at] = static_cast<char>(input[at] ^ (1 << pick(8)));
        break;
      case 1:  // a random byte
        if (at < input.size()) input[at] = static_cast<char>(pick(256));
        break;
      case 2:  // delete a run
        input.erase(at, length);
        break;
      case 3:  // repeat a run
        input.insert(at, input.substr(at, length));
        break;
      case 4:  // insert a token
        input.insert(at, tokens[pick(std::size(tokens))]);
        break;
      case 5: {  // splice in a piece of another seed
        const Bytes& other = seeds[pick(seeds.size())];
        if (!other.empty()) {
          const std::size_t from = pick(other.size());
          input.insert(at, other.substr(from, 1 + pick(other.size() - from)));
        }
        break;
      }
      default:  // cut the end off
        input.resize(at);
    }
  }
  return input;
}

const char* last_input_path = nullptr;

extern "C" void on_timeout(int) {
  static const char message[] = "replay: an input ran past the timeout (a hang); it is in LAST_INPUT\n";
  [[maybe_unused]] const ssize_t written = write(2, message, sizeof message - 1);
  _exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  int first = 1;
  const bool format_byte = argc > 1 && std::string(argv[1]) == "--format-byte";
  first += format_byte;
  if (argc - first < 5) {
    std::cerr << "usage: " << argv[0] << " [--format-byte] SECONDS MAX TIMEOUT LAST_INPUT SEED...\n";
    return 2;
  }
  const double seconds = std::atof(argv[first]);
  const long long max_inputs = std::atoll(argv[first + 1]);
  const unsigned timeout = static_cast<unsigned>(std::atoi(argv[first + 2]));
  last_input_path = argv[first + 3];

  std::vector<Bytes> seeds;
  for (int i = first + 4; i < argc; ++i) {
    const std::string path = argv[i];
    std::ifstream in(path, std::ios::binary);
    Bytes seed((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (format_byte) {
      const std::string extension = path.size() > 4 ? path.substr(path.size() - 4) : "";
      const std::string known[] = {".obj", ".off", ".ply", ".stl"};
      int format = -1;
      for (int k = 0; k < 4; ++k)
        if (extension == known[k]) format = k;
      if (format < 0) continue;
      seed.insert(seed.begin(), static_cast<char>('0' + format));
    }
    seeds.push_back(std::move(seed));
  }
  if (seeds.empty()) {
    std::cerr << "replay: no seeds\n";
    return 2;
  }

  std::signal(SIGALRM, on_timeout);
  auto run = [&](const Bytes& input) {
    std::ofstream(last_input_path, std::ios::binary) << input;
    alarm(timeout);
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
    alarm(0);
  };
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  long long runs = 0;
  for (const Bytes& seed : seeds) run(seed), ++runs;
  std::mt19937 random(1);
  while (runs < max_inputs && elapsed() < seconds) run(mutate(seeds, random)), ++runs;
  std::remove(last_input_path);
  std::cout << argv[0] << ": " << runs << " inputs (" << seeds.size() << " seeds) in " << elapsed()
            << " s, no finding\n";
  return 0;
}

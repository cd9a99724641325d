// libFuzzer target: the mesh loading and validation path. The first byte picks the format (the
// loader dispatches on the extension), the rest is the file. Refusals (InputError) are expected;
// anything else (crash, sanitizer report, other exception, hang) is a finding. Conditioning runs
// on what load_mesh reads as well, so its CGAL repairs see the same inputs.
#include "field/conditioning.h"
#include "field/mesh.h"

#include <unistd.h>
#include <cstdint>
#include <cstdio>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char* extensions[] = {".obj", ".off", ".ply", ".stl"};
  if (size == 0) return 0;
  const std::string path = "/tmp/qr_fuzz_" + std::to_string(getpid()) + extensions[data[0] % 4];
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data + 1, 1, size - 1, f);
    std::fclose(f);
  } else {
    return 0;
  }
  try {
    qr::load_mesh(path);
  } catch (const qr::InputError&) {
  }
  if (size < 4096) {  // CGAL's repairs are slower; keep the executions per second up
    try {
      qr::load_and_condition(path);
    } catch (const qr::InputError&) {
    }
  }
  std::remove(path.c_str());
  return 0;
}

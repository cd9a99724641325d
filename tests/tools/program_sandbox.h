// Running a built program from a scratch directory, for the end-to-end tests of tools/.
#pragma once
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace qr_test {

namespace fs = std::filesystem;

inline std::string contents(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

inline std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct Run {
  int exit_code = -1;
  std::string out, err;
};

// A scratch directory per test case; runs `program` with `arguments` (already quoted) from it.
struct ProgramSandbox {
  std::string program;
  fs::path dir;
  ProgramSandbox(std::string program_path, const std::string& name)
      : program(std::move(program_path)),
        dir(fs::temp_directory_path() / ("qr_test_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~ProgramSandbox() { fs::remove_all(dir); }
  std::string operator/(const std::string& file) const { return (dir / file).string(); }

  Run run(const std::string& arguments) const {
    const std::string command = "cd " + quoted(dir.string()) + " && " + quoted(program) + " " + arguments + " > " +
                                quoted(*this / "stdout.txt") + " 2> " + quoted(*this / "stderr.txt");
    const int status = std::system(command.c_str());
    Run result;
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.out = contents(dir / "stdout.txt");
    result.err = contents(dir / "stderr.txt");
    fs::remove(dir / "stdout.txt");
    fs::remove(dir / "stderr.txt");
    return result;
  }

  // Files other than the captured streams.
  std::vector<std::string> files() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

  void write(const std::string& file, const std::string& text) const { std::ofstream(dir / file) << text; }
};

// The given exit code and a single "<name>: ..." line on stderr containing `part`, nothing on stdout.
inline void check_fails(const Run& run, const std::string& name, const std::string& part, int exit_code) {
  INFO("stderr: " << run.err);
  CHECK(run.exit_code == exit_code);
  CHECK(run.err.rfind(name + ": ", 0) == 0);
  CHECK(std::count(run.err.begin(), run.err.end(), '\n') == 1);
  CHECK(run.err.find(part) != std::string::npos);
  CHECK(run.out.empty());
}

}  // namespace qr_test

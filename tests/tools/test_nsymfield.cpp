// The nsymfield program end to end: outputs and report on the torus, exit codes and one-line
// messages naming the file for bad input, and no output left behind by a failed run.
#include <catch2/catch.hpp>
#include "tests/tools/program_sandbox.h"
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kProgram = QR_BUILD_DIR "/nsymfield";
const std::string kData = QR_DATA_DIR;

using qr_test::contents;
using qr_test::quoted;
using qr_test::Run;

struct Sandbox : qr_test::ProgramSandbox {
  explicit Sandbox(const std::string& name) : ProgramSandbox(kProgram, "nsymfield_" + name) {}
};

void check_fails(const Run& run, const std::string& part, int exit_code = 1) {
  qr_test::check_fails(run, "nsymfield", part, exit_code);
}

}  // namespace

TEST_CASE("nsymfield designs a field on the torus and reports it", "[nsymfield]") {
  REQUIRE(fs::exists(kProgram));
  Sandbox box("torus");
  const std::string mesh = kData + "/torus.obj";
  const Run run = box.run(quoted(mesh) + " --field " + quoted(box / "t.rawfield") + " --report " +
                          quoted(box / "t.json") + " --glyphs " + quoted(box / "t.obj"));
  INFO("stderr: " << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK(box.files() == std::vector<std::string>{"t.json", "t.obj", "t.rawfield"});
  // Progress per stage, and a one-line summary.
  CHECK(run.err.find("[nsymfield] load ") != std::string::npos);
  CHECK(run.err.find("[nsymfield] design ") != std::string::npos);
  CHECK(std::count(run.out.begin(), run.out.end(), '\n') == 1);
  CHECK(run.out.find("4608 faces, 0 singularities") != std::string::npos);

  const auto report = nlohmann::json::parse(contents(box.dir / "t.json"));
  CHECK(report["N"] == 4);
  CHECK(report["mesh"]["faces"] == 4608);
  CHECK(report["mesh"]["euler"] == 0);
  CHECK(report["mesh"]["genus"] == 1);
  CHECK(report["mesh"]["borders"] == 0);
  REQUIRE(report["components"].size() == 1);
  CHECK(report["singularities"].empty());
  CHECK(report["homology_cycles"].size() == 2);
  CHECK(report["energy"].get<double>() >= 0);
  CHECK(report["constraints"]["singularities"] == 0);

  const std::string rawfield = contents(box.dir / "t.rawfield");
  CHECK(rawfield.rfind("4 4608\n", 0) == 0);

  // Same input and options -> the same bytes; --quiet silences progress.
  const Run again = box.run(quoted(mesh) + " --quiet --field " + quoted(box / "u.rawfield"));
  REQUIRE(again.exit_code == 0);
  CHECK(again.err.empty());
  CHECK(contents(box.dir / "u.rawfield") == rawfield);
}

TEST_CASE("nsymfield -N and constraints files", "[nsymfield]") {
  REQUIRE(fs::exists(kProgram));
  Sandbox box("constraints");
  const std::string mesh = kData + "/torus.obj";
  // A +1/4, -1/4 pair keeps the sum at chi = 0; a direction constraint fixes the rotation.
  box.write("c.json", R"({"N": 4, "singularities": [{"vertex": 100, "index": "1/4"}, {"vertex": 1300, "index": "-1/4"}],
                          "directions": [{"face": 0, "direction": [0, 1, 0]}]})");
  const Run run = box.run(quoted(mesh) + " --quiet --constraints " + quoted(box / "c.json") + " --report " +
                          quoted(box / "r.json"));
  INFO("stderr: " << run.err);
  REQUIRE(run.exit_code == 0);
  const auto report = nlohmann::json::parse(contents(box.dir / "r.json"));
  REQUIRE(report["singularities"].size() == 2);
  CHECK(report["singularities"][0]["vertex"] == 100);
  CHECK(report["singularities"][0]["index"] == "1/4");
  CHECK(report["singularities"][0]["position"].size() == 3);
  CHECK(report["singularities"][1]["vertex"] == 1300);
  CHECK(report["singularities"][1]["index"] == "-1/4");
  CHECK(report["constraints"]["directions"] == 1);

  // -N on the command line wins over the file's N: a line field.
  const Run line_field = box.run(quoted(mesh) + " --quiet -N 2 --field " + quoted(box / "l.rawfield"));
  REQUIRE(line_field.exit_code == 0);
  CHECK(contents(box.dir / "l.rawfield").rfind("2 4608\n", 0) == 0);
}

TEST_CASE("nsymfield: bad input is one line naming the file, exit 1, nothing written", "[nsymfield]") {
  REQUIRE(fs::exists(kProgram));
  Sandbox box("errors");
  const std::string torus = kData + "/torus.obj";
  // --quiet: stderr then holds nothing but the error line.
  const std::string outputs = " --quiet --field " + quoted(box / "f.rawfield") + " --report " + quoted(box / "r.json");

  check_fails(box.run(quoted(box / "missing.obj") + outputs), box / "missing.obj");

  box.write("bad.json", R"({"N": 4, "singularities": [{"vertex": 3, "index": "1/3"}]})");
  check_fails(box.run(quoted(torus) + " --constraints " + quoted(box / "bad.json") + outputs),
              box / "bad.json" + ": singularities[0].index");
  box.write("broken.json", "{\"N\": 4,");
  check_fails(box.run(quoted(torus) + " --constraints " + quoted(box / "broken.json") + outputs),
              box / "broken.json" + ": malformed JSON at byte");
  box.write("unknown.json", R"({"singularites": []})");
  check_fails(box.run(quoted(torus) + " --constraints " + quoted(box / "unknown.json") + outputs),
              "unknown key \"singularites\"");
  check_fails(box.run(quoted(torus) + " --constraints " + quoted(box / "none.json") + outputs), box / "none.json");
  // Indices not summing to chi on a closed component.
  box.write("sum.json", R"({"singularities": [{"vertex": 3, "index": "1/4"}]})");
  check_fails(box.run(quoted(torus) + " --constraints " + quoted(box / "sum.json") + outputs),
              torus + " with " + box / "sum.json" + ": ");
  check_fails(box.run(quoted(torus) + " --remainder-vertex 99999" + outputs), "--remainder-vertex 99999");

  // An output in a missing directory fails before any work, naming the path.
  const std::string nowhere = box / "no/dir/f.rawfield";
  check_fails(box.run(quoted(torus) + " --quiet --field " + quoted(nowhere)),
              "cannot write " + nowhere + ": directory does not exist");

  // Without --quiet the error is still the last line, after the progress.
  const Run loud = box.run(quoted(torus) + " --constraints " + quoted(box / "sum.json"));
  CHECK(loud.exit_code == 1);
  CHECK(loud.err.find("[nsymfield] load ") == 0);
  CHECK(loud.err.find("\nnsymfield: " + torus + " with " + box / "sum.json" + ": ") != std::string::npos);

  // Nothing was written by any failed run: only the inputs are left.
  CHECK(box.files() == std::vector<std::string>{"bad.json", "broken.json", "sum.json", "unknown.json"});
}

TEST_CASE("nsymfield: usage errors exit 2, --help exits 0", "[nsymfield]") {
  REQUIRE(fs::exists(kProgram));
  Sandbox box("usage");
  const std::string torus = quoted(kData + "/torus.obj");
  check_fails(box.run(""), "MESH", 2);
  check_fails(box.run(torus + " -N 0"), "", 2);
  check_fails(box.run(torus + " -N 13"), "", 2);
  check_fails(box.run(torus + " --weights cotan"), "", 2);
  check_fails(box.run(torus + " --frobnicate"), "--frobnicate", 2);
  const Run help = box.run("--help");
  CHECK(help.exit_code == 0);
  for (const char* option : {"-N", "--constraints", "--field", "--report", "--glyphs", "--weights", "--fill-holes",
                             "--remainder-vertex", "--quiet", ".rawfield", "singularities", "--auto",
                             "--curvature-spread", "the same ones (default 1"})
    CHECK(help.out.find(option) != std::string::npos);
}

// The core's version() against the copies of the version a release carries: the project line of
// CMakeLists.txt (which scikit-build-core also reads for the wheel), the extension manifest and
// the legacy add-on's bl_info.  Bumping one of them without the others fails here.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "version.h"

namespace {

std::string project_file(const std::string& relative) {
  // LIGHT_TRANSFER_SHARED_DATA is <project>/tests/data.
  const std::string path = std::string(LIGHT_TRANSFER_SHARED_DATA) + "/../../" + relative;
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot read " << path;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string first_match(const std::string& text, const std::string& pattern) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(pattern))) return "(no match for " + pattern + ")";
  return m[1].str();
}

TEST(Version, IsSemanticVersion) {
  EXPECT_TRUE(std::regex_match(std::string(light_transfer::version()),
                               std::regex(R"([0-9]+\.[0-9]+\.[0-9]+)")))
      << light_transfer::version();
}

TEST(Version, AgreesWithEveryCopyInTheProject) {
  const std::string v = light_transfer::version();
  EXPECT_EQ(
      first_match(project_file("CMakeLists.txt"), R"(project\(light_transfer VERSION ([0-9.]+))"),
      v);
  EXPECT_EQ(first_match(project_file("addon/light_transfer/blender_manifest.toml"),
                        R"((?:^|\n)version = \"([0-9.]+)\")"),
            v);
  const std::string bl = first_match(project_file("addon/light_transfer/__init__.py"),
                                     R"(\"version\": \(([0-9]+, [0-9]+, [0-9]+)\))");
  EXPECT_EQ(std::regex_replace(bl, std::regex(", "), "."), v);
}

}  // namespace

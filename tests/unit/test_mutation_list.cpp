// tests/mutations.json, the list scripts/mutate applies: each entry replaces the text "old" in "file".
// A change of the code that rewrites that text leaves the mutation applying nowhere, and scripts/mutate
// would then report it as surviving (or, found twice, mutate the first place only); this test catches
// that in every run of the suite.
#include <crownlink/core/json.h>

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace crownlink {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int occurrences(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(MutationList, EveryMutationsTextIsFoundExactlyOnceInItsFile) {
  const std::string root = CROWNLINK_SOURCE_DIR;
  const json::Value list = json::parse_file(root + "/tests/mutations.json");
  std::set<std::string> ids;
  ASSERT_GT(list.as_array().size(), 100u);
  for (const json::Value& m : list.as_array()) {
    const std::string& id = m.at("id").as_string();
    EXPECT_TRUE(ids.insert(id).second) << id << " is listed twice";
    const std::string file = root + "/" + m.at("file").as_string();
    const std::string text = read_text(file);
    ASSERT_FALSE(text.empty()) << id << ": " << file << " is missing or empty";
    EXPECT_EQ(occurrences(text, m.at("old").as_string()), 1)
        << id << ": its \"old\" text must occur exactly once in " << m.at("file").as_string()
        << " (update the entry to the code as it is now)";
    EXPECT_NE(m.at("old").as_string(), m.at("new").as_string()) << id << " changes nothing";
  }
}

}  // namespace
}  // namespace crownlink

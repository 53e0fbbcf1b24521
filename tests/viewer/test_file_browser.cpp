// File browser helpers that need no window.
#include <crownlink/viewer/file_browser.h>

#include <gtest/gtest.h>

namespace cv = crownlink::viewer;

TEST(FileBrowser, ExtensionFilterIsCaseInsensitive) {
  const std::vector<std::string> meshes{".stl", ".ply", ".obj"};
  EXPECT_TRUE(cv::FileBrowser::matches("teeth/molar-16.stl", meshes));
  EXPECT_TRUE(cv::FileBrowser::matches("/a/b/SCAN.PLY", meshes));
  EXPECT_TRUE(cv::FileBrowser::matches("x.Obj", meshes));
  EXPECT_FALSE(cv::FileBrowser::matches("design.session.json", meshes));
  EXPECT_FALSE(cv::FileBrowser::matches("stl", meshes));
  EXPECT_TRUE(cv::FileBrowser::matches("anything.at.all", {}));
}

TEST(FileBrowser, StartsClosed) {
  cv::FileBrowser b;
  EXPECT_FALSE(b.is_open());
  b.open("Open", cv::FileBrowser::Mode::OpenFile, {".stl"}, "/nonexistent/folder");
  EXPECT_TRUE(b.is_open());  // opens on the next draw, in a folder that exists
}

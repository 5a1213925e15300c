// The panel's files: no way out of the root.
#include "touchshell/web/static_files.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace touchshell::web {
namespace {

TEST(StaticFiles, PathsResolveInsideTheRootOnly) {
  testing::TempDir dir;
  const auto root = dir / "web";
  std::filesystem::create_directories(root / "js");
  testing::write_file(root / "index.html", "<html>");
  testing::write_file(root / "js" / "app.js", "x");
  EXPECT_EQ(resolve_static(root, "/")->filename(), "index.html");
  EXPECT_EQ(resolve_static(root, "/js/app.js")->filename(), "app.js");
  EXPECT_FALSE(resolve_static(root, "/js/")) << "no index there: nothing";
}

TEST(StaticFiles, TraversalHiddenFilesAndLinksOutAreRefused) {
  testing::TempDir dir;
  const auto root = dir / "web";
  std::filesystem::create_directories(root / "js");
  testing::write_file(root / "index.html", "<html>");
  testing::write_file(root / ".secret", "x");
  testing::write_file(dir / "outside.txt", "x");
  std::filesystem::create_symlink(dir / "outside.txt", root / "link.txt");
  for (const char* bad : {"/../outside.txt", "/js/../../outside.txt", "/./index.html", "/.secret", "//index.html", "/a\\..\\b", "index.html",
                          "/link.txt", "/missing.html", "/index.html/"}) {
    EXPECT_FALSE(resolve_static(root, bad)) << bad;
  }
}

TEST(StaticFiles, MediaTypesByExtension) {
  EXPECT_EQ(media_type("a.html"), "text/html; charset=utf-8");
  EXPECT_EQ(media_type("a.js"), "application/javascript; charset=utf-8");
  EXPECT_EQ(media_type("a.css"), "text/css; charset=utf-8");
  EXPECT_EQ(media_type("a.png"), "image/png");
  EXPECT_EQ(media_type("a.exe"), "application/octet-stream");
}

}  // namespace
}  // namespace touchshell::web

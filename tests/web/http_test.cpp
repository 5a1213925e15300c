// The request and reply the handlers see (touchshell/web/http.h).
#include "touchshell/web/http.h"

#include <gtest/gtest.h>

namespace touchshell::web {
namespace {

TEST(HttpRequest, HeadersAreFoundByNameWhateverTheirCaseAndCounted) {
  HttpRequest r;
  r.headers = {{"Content-Length", "3"}, {"content-length", "4"}, {"Host", "box.local"}};
  EXPECT_TRUE(r.has_header("CONTENT-LENGTH"));
  EXPECT_EQ(r.header("content-length"), "3") << "the first";
  EXPECT_EQ(r.header_count("Content-Length"), 2u);
  EXPECT_EQ(r.header("X-Missing"), "");
  EXPECT_FALSE(r.has_header("X-Missing"));
}

TEST(HttpResponse, ASetHeaderReplacesOneOfTheSameNameAndContentSetsItsType) {
  HttpResponse r;
  r.set_header("Cache-Control", "no-cache");
  r.set_header("cache-control", "no-store");
  EXPECT_EQ(r.headers.size(), 1u);
  EXPECT_EQ(r.header("Cache-Control"), "no-store");
  r.set_content("{}", "application/json");
  EXPECT_EQ(r.body, "{}");
  EXPECT_EQ(r.header("content-type"), "application/json");
}

}  // namespace
}  // namespace touchshell::web

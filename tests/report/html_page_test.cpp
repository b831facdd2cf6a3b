// report::HtmlPage (report/html_page.hpp): escaped text, the tables' checks, PNGs embedded
// byte for byte, nothing loaded from elsewhere, the atomic write.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/binary.h>

#include <filesystem>
#include <stdexcept>

#include <linework/report/html_page.hpp>

#include "support/files.hpp"

namespace fs = std::filesystem;
using linework::report::HtmlPage;
using linework::report::pngDataUri;
using linework::testing::readText;
using linework::testing::testTempDir;
using linework::testing::writeText;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

// The smallest valid PNG: 1x1, one grey pixel (signature, IHDR, IDAT, IEND; CRCs by zlib).
const std::string kOnePixelPng(
    "\x89\x50\x4e\x47\x0d\x0a\x1a\x0a\x00\x00\x00\x0d\x49\x48\x44\x52\x00\x00\x00\x01"
    "\x00\x00\x00\x01\x08\x00\x00\x00\x00\x3a\x7e\x9b\x55\x00\x00\x00\x0a\x49\x44\x41"
    "\x54\x78\x9c\x63\x68\x00\x00\x00\x82\x00\x81\x77\xcd\x72\xb6\x00\x00\x00\x00\x49"
    "\x45\x4e\x44\xae\x42\x60\x82",
    67);

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(HtmlPage, EscapesEveryText) {
  HtmlPage page("<title> & co");
  page.heading("<h2>");
  page.paragraph("x < y");
  page.warning("warning: a & b");
  page.keyValues({{"<k>", "<v>"}});
  page.table({"<th>"}, {{"<td>"}});
  const std::string html = page.html();
  EXPECT_THAT(html, HasSubstr("<title>&lt;title&gt; &amp; co</title>"));
  EXPECT_THAT(html, HasSubstr("<h1>&lt;title&gt; &amp; co</h1>"));
  EXPECT_THAT(html, HasSubstr("<h2>&lt;h2&gt;</h2>"));
  EXPECT_THAT(html, HasSubstr("<p>x &lt; y</p>"));
  EXPECT_THAT(html, HasSubstr("<p class=\"warning\">warning: a &amp; b</p>"));
  EXPECT_THAT(html, HasSubstr("<th>&lt;k&gt;</th><td>&lt;v&gt;</td>"));
  EXPECT_THAT(html, HasSubstr("<th>&lt;th&gt;</th>"));
  EXPECT_THAT(html, HasSubstr("<td>&lt;td&gt;</td>"));
  // No raw tag from the texts got through: every '<' of the page starts one of its own tags.
  EXPECT_EQ(count(html, "<title>"), 1);
  EXPECT_EQ(count(html, "<h2>"), 1);
}

TEST(HtmlPage, LoadsNothingFromElsewhere) {
  const fs::path dir = testTempDir();
  writeText(dir / "a.png", kOnePixelPng);
  HtmlPage page("t");
  page.image((dir / "a.png").string(), "one pixel");
  const std::string html = page.html();
  EXPECT_EQ(html.rfind("<!DOCTYPE html>\n", 0), 0u);
  for (const char* external : {"http:", "https:", "<script", "<link", "url(", "@import"})
    EXPECT_THAT(html, Not(HasSubstr(external))) << external;
  // The browser is told to refuse anything but the inline style and data: images.
  EXPECT_THAT(html, HasSubstr("content=\"default-src 'none'; img-src data:; style-src "
                              "'unsafe-inline'\""));
  EXPECT_THAT(html, HasSubstr("<style>"));
}

TEST(HtmlPage, EmbedsThePngByteForByte) {
  const fs::path dir = testTempDir();
  writeText(dir / "a.png", kOnePixelPng);
  const std::string uri = pngDataUri((dir / "a.png").string());
  const std::string prefix = "data:image/png;base64,";
  ASSERT_EQ(uri.rfind(prefix, 0), 0u);
  const std::vector<unsigned char> bytes = YAML::DecodeBase64(uri.substr(prefix.size()));
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), kOnePixelPng);
  // Base64: 4 characters per 3 bytes, padded.
  EXPECT_EQ(uri.size() - prefix.size(), 4 * ((kOnePixelPng.size() + 2) / 3));
  HtmlPage page("t");
  page.image((dir / "a.png").string(), "a \"quoted\" caption");
  EXPECT_THAT(page.html(), HasSubstr("<figure><img src=\"" + uri +
                                     "\" alt=\"a &quot;quoted&quot; caption\"><figcaption>a "
                                     "&quot;quoted&quot; caption</figcaption></figure>"));
}

TEST(HtmlPage, RejectsWhatItCannotShow) {
  const fs::path dir = testTempDir();
  const std::string missing = (dir / "none.png").string();
  try {
    pngDataUri(missing);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot read '" + missing + "'");
  }
  writeText(dir / "a.jpg", "\xff\xd8\xff\xe0 not a png");
  HtmlPage page("t");
  try {
    page.image((dir / "a.jpg").string(), "c");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "'" + (dir / "a.jpg").string() + "' is not a PNG file (no PNG signature)");
  }
  try {
    page.table({"a", "b"}, {{"1", "2"}, {"3"}});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "table row 2 has 1 cells, the header 2");
  }
  try {
    page.table({}, {});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "table without columns");
  }
  // Nothing of a refused section is on the page.
  EXPECT_THAT(page.html(), Not(HasSubstr("<table>")));
  EXPECT_THAT(page.html(), Not(HasSubstr("<img")));
}

TEST(HtmlPage, SectionsInTheOrderAdded) {
  HtmlPage page("t");
  page.heading("first");
  page.table({"a"}, {{"1"}, {"2"}});
  page.paragraph("last");
  const std::string html = page.html();
  const auto h = html.find("<h2>first</h2>"), t = html.find("<td>1</td>"),
             t2 = html.find("<td>2</td>"), p = html.find("<p>last</p>");
  ASSERT_NE(p, std::string::npos);
  EXPECT_LT(h, t);
  EXPECT_LT(t, t2);
  EXPECT_LT(t2, p);
}

TEST(HtmlPage, WritesThePageAtomically) {
  const fs::path dir = testTempDir();
  HtmlPage page("t");
  page.write((dir / "report.html").string());
  EXPECT_EQ(readText(dir / "report.html"), page.html());
  // Only the page: the temporary file was renamed.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  const std::string bad = (dir / "no_such_folder" / "report.html").string();
  try {
    page.write(bad);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot write '" + bad + "'");
  }
}

#include <yaml-cpp/binary.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include <linework/models/atomic_file.hpp>
#include <linework/models/markup_text.hpp>
#include <linework/report/html_page.hpp>

namespace linework::report {

namespace {

// Light, printable, readable without any font download: the system sans-serif.
constexpr const char* kStyle = R"(
body { font-family: sans-serif; margin: 24px; color: #222; background: #fff; max-width: 1150px; }
h1 { font-size: 22px; margin: 0 0 12px 0; }
h2 { font-size: 17px; margin: 22px 0 8px 0; border-bottom: 1px solid #ccc; padding-bottom: 3px; }
p { margin: 6px 0; white-space: pre-line; }
table { border-collapse: collapse; margin: 6px 0 10px 0; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: left; vertical-align: top;
         white-space: pre-line; overflow-wrap: break-word; }
th { background: #eee; white-space: nowrap; }
table.kv th { background: #f6f6f6; font-weight: normal; }
.warning { background: #fff3cd; border-left: 4px solid #e0a800; padding: 6px 10px; margin: 6px 0; }
figure { margin: 10px 0; }
img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 13px; color: #555; }
)";

// The browser itself refuses anything but the inline style and data: images (a load
// elsewhere would be a console error).
constexpr const char* kPolicy =
    "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; "
    "style-src 'unsafe-inline'\">\n";

std::string cell(const char* tag, const std::string& text) {
  return std::string("<") + tag + ">" + models::escapeMarkup(text) + "</" + tag + ">";
}

}  // namespace

std::string pngDataUri(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  const std::string data = bytes.str();
  static const std::string kSignature = "\x89PNG\r\n\x1a\n";
  if (data.compare(0, kSignature.size(), kSignature) != 0)
    throw std::invalid_argument("'" + path + "' is not a PNG file (no PNG signature)");
  return "data:image/png;base64," +
         YAML::EncodeBase64(reinterpret_cast<const unsigned char*>(data.data()), data.size());
}

HtmlPage::HtmlPage(std::string title) : title_(std::move(title)) {}

void HtmlPage::heading(const std::string& text) { body_ += cell("h2", text) + "\n"; }

void HtmlPage::paragraph(const std::string& text) { body_ += cell("p", text) + "\n"; }

void HtmlPage::warning(const std::string& text) {
  body_ += "<p class=\"warning\">" + models::escapeMarkup(text) + "</p>\n";
}

void HtmlPage::keyValues(const std::vector<std::pair<std::string, std::string>>& rows) {
  body_ += "<table class=\"kv\">\n";
  for (const auto& [key, value] : rows)
    body_ += "<tr>" + cell("th", key) + cell("td", value) + "</tr>\n";
  body_ += "</table>\n";
}

void HtmlPage::table(const std::vector<std::string>& header, const Rows& rows) {
  if (header.empty()) throw std::invalid_argument("table without columns");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].size() != header.size())
      throw std::invalid_argument("table row " + std::to_string(i + 1) + " has " +
                                  std::to_string(rows[i].size()) + " cells, the header " +
                                  std::to_string(header.size()));
  }
  std::string t = "<table>\n<tr>";
  for (const auto& h : header) t += cell("th", h);
  t += "</tr>\n";
  for (const auto& row : rows) {
    t += "<tr>";
    for (const auto& c : row) t += cell("td", c);
    t += "</tr>\n";
  }
  body_ += t + "</table>\n";
}

void HtmlPage::image(const std::string& png_path, const std::string& caption) {
  const std::string uri = pngDataUri(png_path);
  body_ += "<figure><img src=\"" + uri + "\" alt=\"" + models::escapeMarkup(caption) +
           "\"><figcaption>" + models::escapeMarkup(caption) + "</figcaption></figure>\n";
}

std::string HtmlPage::html() const {
  return std::string("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n") +
         kPolicy + "<title>" + models::escapeMarkup(title_) + "</title>\n<style>" + kStyle +
         "</style>\n</head>\n<body>\n" + cell("h1", title_) + "\n" + body_ + "</body>\n</html>\n";
}

void HtmlPage::write(const std::string& path) const { models::writeFileAtomically(path, html()); }

}  // namespace linework::report

// One self-contained HTML page of a job's results (report.html): a title, then sections
// in the order they are added: headings, paragraphs, warnings, key-value tables, data
// tables and PNG images. Nothing is loaded from elsewhere: the style is an inline
// <style>, there is no script, no font and no link, and every image is embedded as a
// data:image/png;base64 URI (Base64 by yaml-cpp's YAML::EncodeBase64). Every text given
// is escaped (models::escapeMarkup, models/markup_text.hpp), so a file name or message holding '<'
// or '&' shows as it is; a '\n' in a text starts a new line (of its paragraph or table cell). Used
// by `linework eval` (REPORT/report.html) and `linework run` (OUT/report.html).
//
//   report::HtmlPage page("linework eval: CrossArm");
//   page.keyValues({{"frames ok", "10 of 10"}, {"translation RMSE", "0.61 mm"}});
//   page.image("REPORT/pose_errors.png", "Pose error over the frames");
//   page.write("REPORT/report.html");
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace linework::report {

/// "data:image/png;base64,..." of the PNG file at `path`. Throws std::runtime_error
/// "cannot read 'PATH'" when it cannot be read, std::invalid_argument "'PATH' is not a PNG
/// file (no PNG signature)" when it does not start with the 8-byte PNG signature.
std::string pngDataUri(const std::string& path);

class HtmlPage {
 public:
  using Rows = std::vector<std::vector<std::string>>;

  /// The page's <title> and top heading.
  explicit HtmlPage(std::string title);

  /// A section heading (<h2>).
  void heading(const std::string& text);
  /// A paragraph of plain text.
  void paragraph(const std::string& text);
  /// A highlighted warning line ("warning: " is not added: give the whole text).
  void warning(const std::string& text);
  /// A two-column table: name, value.
  void keyValues(const std::vector<std::pair<std::string, std::string>>& rows);
  /// A table with a header row. Throws std::invalid_argument "table row N has M cells,
  /// the header K" (N 1-based) when a row's length differs from the header's; an empty
  /// header throws "table without columns".
  void table(const std::vector<std::string>& header, const Rows& rows);
  /// The PNG at `png_path` embedded (pngDataUri, read now: its errors), shown at most
  /// the page's width, with `caption` below it and as its alt text.
  void image(const std::string& png_path, const std::string& caption);

  /// The whole page (<!DOCTYPE html> ... </html>), UTF-8.
  std::string html() const;
  /// html() written to `path` atomically (models/atomic_file.hpp: its errors).
  void write(const std::string& path) const;

 private:
  std::string title_;
  std::string body_;
};

}  // namespace linework::report

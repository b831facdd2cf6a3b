// `linework calibrate target SPEC --out FILE [--paper A4|A3] [--dpi 300]`: a printable
// calibration target at exact scale, with its spec and a check length printed in the
// bottom margin.
//
// Layout (millimetres, the paper either way up, portrait preferred): the pattern (the
// black parts only; the paper's white is their quiet zone) keeps kSideMarginMm from the
// top, left and right edges and kTextBandMm from the bottom edge, where the text line
// sits (centred 5 mm below the pattern); the pattern is centred in what is left. A pattern that
// does not fit is refused with both sizes.
//
// PNG (OpenCV): the page at --dpi; the pattern is the simulator's texture of the target
// (sim/targets.hpp: exact box-filter antialiasing) at dpi / 25.4 px per mm placed at a
// whole pixel, so one texture pixel is one page pixel and the scale is exact. OpenCV
// 4.6's PNG writer has no DPI parameter (no pHYs chunk), so the file does not say its
// DPI: the command prints it and the text line names it.
// PDF (cairo): vector squares and discs for chessboards and circle grids; AprilGrids as
// the texture at 600 dpi drawn to exact size (nearest-neighbour). Page size in points (1
// pt = 25.4 / 72 mm).
#include "calibration_target_command.hpp"

#include <cairo-pdf.h>
#include <cairo.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include <linework/calibration/targets.hpp>
#include <linework/sim/targets.hpp>

#include "cli_inputs.hpp"
#include "command_set.hpp"
#include "output_folders.hpp"
#include "sim_target.hpp"

namespace linework::apps {

namespace {

namespace fs = std::filesystem;
namespace lc = linework::calibration;
namespace ls = linework::sim;

constexpr double kSideMarginMm = 5.0;  ///< Top, left, right (most printers' reach).
constexpr double kTextBandMm = 10.0;   ///< Bottom: margin plus the text line.
constexpr double kTextHeightMm = 3.0;  ///< Cap height of the text line.
constexpr double kPdfRasterDpi = 600.0;

struct TargetArgs {
  std::string spec;
  std::string out;
  std::string paper = "A4";
  double dpi = 300.0;
};

std::string mm(double v_mm) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v_mm);
  return b;
}

/// The target without a white margin (the paper's white is) and its check length.
struct PrintableTarget {
  SimTarget sim;
  std::string check;  ///< "one square = 40.0 mm".
  const lc::TargetSpec& spec() const { return sim.spec; }
};

PrintableTarget printable(const std::string& text) {
  PrintableTarget t;
  t.sim = simTarget(lc::parseTargetSpec(text), false, "calibrate target");
  const lc::TargetSpec& s = t.sim.spec;
  switch (s.kind) {
    case lc::TargetKind::kChessboard:
      t.check = "one square = " + mm(s.size_m * 1e3) + " mm";
      break;
    case lc::TargetKind::kAprilGrid:
      t.check = "one tag = " + mm(s.size_m * 1e3) + " mm";
      break;
    default:
      t.check = "circle centres " + mm(s.size_m * 1e3) + " mm apart, circles " +
                mm(s.spacing * 1e3) + " mm across";
  }
  return t;
}

/// Where the pattern goes on the page, millimetres from the top-left corner.
struct PageLayout {
  double width_mm = 0, height_mm = 0;  ///< The paper, as it lies.
  bool landscape = false;
  double pattern_left_mm = 0, pattern_top_mm = 0;
  double pattern_width_mm = 0, pattern_height_mm = 0;
};

PageLayout layout(const PrintableTarget& t, const std::string& paper) {
  double short_mm = 0, long_mm = 0;
  if (paper == "A4") {
    short_mm = 210, long_mm = 297;
  } else if (paper == "A3") {
    short_mm = 297, long_mm = 420;
  } else {
    throw std::invalid_argument("--paper must be A4 or A3, got '" + paper + "'");
  }
  PageLayout l;
  l.pattern_width_mm = t.sim.geometry.board.width_m() * 1e3;
  l.pattern_height_mm = t.sim.geometry.board.height_m() * 1e3;
  const double need_w = l.pattern_width_mm + 2 * kSideMarginMm;
  const double need_h = l.pattern_height_mm + kSideMarginMm + kTextBandMm;
  const auto fits = [&](double w, double h) { return need_w <= w && need_h <= h; };
  if (fits(short_mm, long_mm)) {
    l.width_mm = short_mm, l.height_mm = long_mm;
  } else if (fits(long_mm, short_mm)) {
    l.width_mm = long_mm, l.height_mm = short_mm, l.landscape = true;
  } else {
    throw std::invalid_argument(
        "target '" + t.spec().toString() + "' is " + mm(l.pattern_width_mm) + " x " +
        mm(l.pattern_height_mm) + " mm; with " + mm(kSideMarginMm) + " mm margins and a " +
        mm(kTextBandMm) + " mm text band it needs " + mm(need_w) + " x " + mm(need_h) +
        " mm, but " + paper + " paper is " + mm(short_mm) + " x " + mm(long_mm) +
        " mm (either way up): use a larger --paper or a smaller target");
  }
  l.pattern_left_mm = (l.width_mm - l.pattern_width_mm) / 2;
  l.pattern_top_mm = kSideMarginMm + (l.height_mm - need_h) / 2;
  return l;
}

std::string caption(const PrintableTarget& t, const std::string& extra) {
  return t.spec().toString() + " (" + t.spec().describe() +
         ") - print at 100 %, check: " + t.check + extra;
}

void writePng(const std::string& path, const PrintableTarget& t, const PageLayout& l, double dpi) {
  const double px_per_mm = dpi / 25.4;
  const int w = static_cast<int>(std::lround(l.width_mm * px_per_mm));
  const int h = static_cast<int>(std::lround(l.height_mm * px_per_mm));
  cv::Mat page(h, w, CV_8UC1, cv::Scalar(255));
  const ls::TargetTexture tex = t.sim.texture(px_per_mm * 1e3);
  const int x0 = static_cast<int>(std::lround(l.pattern_left_mm * px_per_mm));
  const int y0 = static_cast<int>(std::lround(l.pattern_top_mm * px_per_mm));
  const cv::Mat src(tex.image.height, tex.image.width, CV_8UC1,
                    const_cast<std::uint8_t*>(tex.image.data.data()));
  const int cw = std::min(tex.image.width, w - x0), ch = std::min(tex.image.height, h - y0);
  src(cv::Rect(0, 0, cw, ch)).copyTo(page(cv::Rect(x0, y0, cw, ch)));
  // The text line, centred in the bottom band, shrunk to the page width if needed.
  const std::string text = caption(t, ", PNG at " + mm(dpi) + " dpi");
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  int baseline = 0;
  const cv::Size unit = cv::getTextSize(text, font, 1.0, 1, &baseline);
  double scale = kTextHeightMm * px_per_mm / unit.height;
  scale = std::min(scale, (w - 2 * kSideMarginMm * px_per_mm) / unit.width);
  const int thickness = std::max(1, static_cast<int>(std::lround(scale * 1.5)));
  const cv::Size size = cv::getTextSize(text, font, scale, thickness, &baseline);
  const double band_top = l.pattern_top_mm + l.pattern_height_mm;
  const int y_text =
      static_cast<int>(std::lround((band_top + kTextBandMm / 2) * px_per_mm + size.height / 2.0));
  cv::putText(page, text, {(w - size.width) / 2, y_text}, font, scale, cv::Scalar(0), thickness,
              cv::LINE_AA);
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", page, bytes)) throw std::runtime_error("cannot encode '" + path + "'");
  writeFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

/// Page millimetres of a target point (x right, y up in the target; page y down).
struct ToPage {
  const PageLayout& l;
  const ls::TargetRect& b;
  double x(double x_m) const { return l.pattern_left_mm + (x_m - b.x_min_m) * 1e3; }
  double y(double y_m) const { return l.pattern_top_mm + (b.y_max_m - y_m) * 1e3; }
};

void drawPdfPattern(cairo_t* cr, const PrintableTarget& t, const PageLayout& l) {
  const ToPage to{l, t.sim.geometry.board};
  cairo_set_source_rgb(cr, 0, 0, 0);
  if (t.spec().kind == lc::TargetKind::kChessboard) {
    const double s = t.spec().size_m;
    for (int j = 0; j <= t.spec().rows; ++j) {
      for (int i = 0; i <= t.spec().cols; ++i) {
        if ((i + j) % 2 != 0) continue;  // square (i, j) from the bottom-left; black when even
        const double x = (i - 1) * s, y = (j - 1) * s;
        cairo_rectangle(cr, to.x(x), to.y(y + s), s * 1e3, s * 1e3);
      }
    }
    cairo_fill(cr);
  } else if (t.spec().kind == lc::TargetKind::kCircleGrid) {
    for (const ls::TargetPoint& p : t.sim.geometry.points) {
      cairo_new_sub_path(cr);
      cairo_arc(cr, to.x(p.p_target_m.x()), to.y(p.p_target_m.y()), t.spec().spacing * 1e3 / 2, 0,
                2 * M_PI);
    }
    cairo_fill(cr);
  } else {
    const ls::TargetTexture tex = t.sim.texture(kPdfRasterDpi / 0.0254);
    cairo_surface_t* img =
        cairo_image_surface_create(CAIRO_FORMAT_A8, tex.image.width, tex.image.height);
    cairo_surface_flush(img);
    unsigned char* data = cairo_image_surface_get_data(img);
    const int stride = cairo_image_surface_get_stride(img);
    for (int v = 0; v < tex.image.height; ++v)
      for (int u = 0; u < tex.image.width; ++u)  // A8 mask: opaque where black
        data[v * stride + u] = static_cast<unsigned char>(
            255 - tex.image.data[static_cast<size_t>(v) * tex.image.width + u]);
    cairo_surface_mark_dirty(img);
    cairo_save(cr);
    cairo_translate(cr, to.x(tex.area.x_min_m), to.y(tex.area.y_max_m));
    cairo_scale(cr, 1e3 / tex.pixels_per_m, 1e3 / tex.pixels_per_m);
    cairo_pattern_t* mask = cairo_pattern_create_for_surface(img);
    cairo_pattern_set_filter(mask, CAIRO_FILTER_NEAREST);
    cairo_mask(cr, mask);
    cairo_pattern_destroy(mask);
    cairo_restore(cr);
    cairo_surface_destroy(img);
  }
}

void writePdf(const std::string& path, const PrintableTarget& t, const PageLayout& l) {
  constexpr double kPtPerMm = 72.0 / 25.4;
  const fs::path target(path);
  const fs::path tmp = fs::absolute(target).parent_path() /
                       ("." + target.filename().string() + ".tmp" + std::to_string(::getpid()));
  cairo_surface_t* surface =
      cairo_pdf_surface_create(tmp.c_str(), l.width_mm * kPtPerMm, l.height_mm * kPtPerMm);
  cairo_t* cr = cairo_create(surface);
  cairo_scale(cr, kPtPerMm, kPtPerMm);  // user units: millimetres
  drawPdfPattern(cr, t, l);
  const std::string text = caption(t, "");
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, kTextHeightMm / 0.72);  // cap height ~0.72 em
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  const double max_w = l.width_mm - 2 * kSideMarginMm;
  if (e.width > max_w) {
    cairo_set_font_size(cr, kTextHeightMm / 0.72 * max_w / e.width);
    cairo_text_extents(cr, text.c_str(), &e);
  }
  const double band_top = l.pattern_top_mm + l.pattern_height_mm;
  cairo_move_to(cr, (l.width_mm - e.width) / 2 - e.x_bearing,
                band_top + kTextBandMm / 2 - e.y_bearing / 2);
  cairo_show_text(cr, text.c_str());
  cairo_show_page(cr);
  cairo_destroy(cr);
  cairo_surface_finish(surface);
  const cairo_status_t status = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  std::error_code ec;
  if (status != CAIRO_STATUS_SUCCESS) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write '" + path + "': " + cairo_status_to_string(status));
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write '" + path + "': " + ec.message());
  }
}

int runTarget(const TargetArgs& a) {
  const std::string ext = fs::path(a.out).extension().string();
  if (ext != ".png" && ext != ".pdf")
    throw std::invalid_argument("--out '" + a.out + "': the file must end in .png or .pdf");
  if (!(a.dpi >= 72 && a.dpi <= 1200))
    throw std::invalid_argument("--dpi must be in [72, 1200], got " + mm(a.dpi));
  const PrintableTarget t = printable(a.spec);
  const PageLayout l = layout(t, a.paper);
  checkCreatableOutputPath(a.out, "--out");
  createOutputFolders(a.out);
  const std::string where = a.paper + (l.landscape ? " landscape" : " portrait");
  const std::string size = mm(l.pattern_width_mm) + " x " + mm(l.pattern_height_mm) + " mm";
  if (ext == ".png") {
    writePng(a.out, t, l, a.dpi);
    std::printf(
        "wrote %s: %s on %s at %s dpi, pattern %s (%s)\n"
        "note: OpenCV's PNG writer records no DPI (no pHYs chunk): print at %s dpi, 100 %% "
        "(not 'fit to page'), and measure\n",
        a.out.c_str(), t.spec().toString().c_str(), where.c_str(), mm(a.dpi).c_str(), size.c_str(),
        t.check.c_str(), mm(a.dpi).c_str());
  } else {
    writePdf(a.out, t, l);
    std::printf("wrote %s: %s on %s, pattern %s (%s); print at 100 %% (not 'fit to page')\n",
                a.out.c_str(), t.spec().toString().c_str(), where.c_str(), size.c_str(),
                t.check.c_str());
  }
  return 0;
}

}  // namespace

void addCalibrationTargetCommand(CLI::App& calibrate, CommandSet& commands) {
  static TargetArgs args;
  CLI::App* cmd = calibrate.add_subcommand(
      "target", "Write a printable calibration target (PNG or PDF) at exact scale");
  cmd->add_option("SPEC", args.spec,
                  "Target, as for --board: chessboard:COLSxROWS:SQUARE_M, "
                  "aprilgrid:COLSxROWS:TAG_M:SPACING, "
                  "circles:COLSxROWS:SPACING_M:DIAMETER_M[:asymmetric]")
      ->required();
  cmd->add_option("--out", args.out, "target.png or target.pdf")->required();
  cmd->add_option("--paper", args.paper, "A4 or A3")->capture_default_str();
  cmd->add_option("--dpi", args.dpi, "PNG resolution, dots per inch")->capture_default_str();
  commands.add(cmd, [] { return runTarget(args); });
}

}  // namespace linework::apps

// The report.html pages of `linework eval`, `run`, `calibrate stereo|mono` and `tune-vf`
// (report/html_page.hpp) as a person opens them: in a real browser, Debian's Chromium in headless
// mode (installed by scripts/install-deps.sh; without it these tests fail, they do not skip). What
// proves that a page rendered:
//   - the page itself logs nothing to the console: no blocked load (its Content Security
//     Policy allows only the inline style and data: images, so a load from elsewhere is a
//     console message, as the control case shows), no broken markup reported;
//   - the DOM Chromium built holds the expected tables and texts;
//   - every <img> decoded (a copy of the page with a probe script reports each image's
//     naturalWidth x naturalHeight after the load event), at the size of the PNG file
//     it embeds (read from the file's IHDR);
//   - the screenshot (1200x1600) shows the plots: many strongly coloured pixels, which the
//     page's own style does not have (the same page without images shows almost none).
// Chromium runs with a fresh profile in the test's folder, under `timeout` (5 minutes a
// launch: generous for a loaded 2-core machine; no time is asserted).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <linework/report/html_page.hpp>

#include "support/cli.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using linework::testing::readText;
using linework::testing::runLinework;
using linework::testing::testTempDir;
using linework::testing::writeText;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

const std::string kSample = std::string(LINEWORK_SOURCE_DIR) + "/datasets/samples/default_sweep";

const char* kFindMoveP =
    "Find/Hole/Hole_RoadSide_CrossArm/Auto\n"
    "MoveP/RobotArm/Hole_RoadSide_CrossArm/5/10/100/Position/1/0/0/0/0/1/0/0/0/0/1/-8.5/0/0/0/1/"
    "FALSE\n";

std::string shellQuoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// "chromium" (Debian's package) is on the PATH.
bool haveChromium() { return std::system("command -v chromium >/dev/null 2>&1") == 0; }

struct Browse {
  int status = -1;
  std::string stdout_text;           ///< --dump-dom: the DOM after the load event.
  std::vector<std::string> console;  ///< Chromium's ":CONSOLE" log lines.
  std::string stderr_text;
};

// One headless Chromium launch on `page` with `flags`, its own profile in work/profile_N.
Browse browse(const fs::path& work, const fs::path& page, const std::string& flags) {
  static int launch = 0;
  const fs::path profile = work / ("profile_" + std::to_string(++launch));
  const fs::path out = work / ("chromium_" + std::to_string(launch) + ".out");
  const fs::path err = work / ("chromium_" + std::to_string(launch) + ".err");
  const std::string cmd =
      "timeout -k 10 300 chromium --headless --disable-gpu --no-sandbox --no-first-run "
      "--no-default-browser-check --disable-extensions --disable-background-networking "
      "--disable-sync --hide-scrollbars --user-data-dir=" +
      shellQuoted(profile.string()) + " --enable-logging=stderr --v=0 " + flags + " " +
      shellQuoted("file://" + fs::absolute(page).string()) + " > " + shellQuoted(out.string()) +
      " 2> " + shellQuoted(err.string());
  Browse b;
  const int raw = std::system(cmd.c_str());
  b.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  b.stdout_text = readText(out);
  b.stderr_text = readText(err);
  std::istringstream lines(b.stderr_text);
  for (std::string line; std::getline(lines, line);)
    if (line.find(":CONSOLE") != std::string::npos) b.console.push_back(line);
  return b;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

// Width x height of a PNG file from its IHDR chunk (bytes 16..23, big-endian).
std::string pngSize(const fs::path& png) {
  const std::string b = readText(png);
  if (b.size() < 24 || b.compare(12, 4, "IHDR") != 0) return "not a PNG: " + png.string();
  const auto be32 = [&](std::size_t at) {
    return (unsigned(static_cast<unsigned char>(b[at])) << 24) |
           (unsigned(static_cast<unsigned char>(b[at + 1])) << 16) |
           (unsigned(static_cast<unsigned char>(b[at + 2])) << 8) |
           unsigned(static_cast<unsigned char>(b[at + 3]));
  };
  return std::to_string(be32(16)) + "x" + std::to_string(be32(20));
}

// A copy of the page with a probe script (and the policy opened for inline scripts only):
// after the load event it writes "<complete> <naturalWidth>x<naturalHeight>" per <img>
// into <pre id="probe"> and logs "linework-probe: N images" to the console.
fs::path probeCopy(const fs::path& page, const fs::path& work) {
  std::string html = readText(page);
  const std::string policy = "default-src 'none';";
  const auto at = html.find(policy);
  if (at != std::string::npos) html.insert(at + policy.size(), " script-src 'unsafe-inline';");
  const std::string probe =
      "<script>window.addEventListener('load', () => {"
      " const p = document.createElement('pre'); p.id = 'probe';"
      " p.textContent = Array.from(document.images).map(i => i.complete + ' ' +"
      " i.naturalWidth + 'x' + i.naturalHeight).join(';');"
      " document.body.appendChild(p);"
      " console.log('linework-probe: ' + document.images.length + ' images'); });</script>\n";
  html.insert(html.rfind("</body>"), probe);
  const fs::path copy = work / ("probe_" + page.parent_path().filename().string() + ".html");
  writeText(copy, html);
  return copy;
}

// What the probe wrote: one "true WxH" per image, in page order.
std::vector<std::string> probedImages(const std::string& dom) {
  std::smatch m;
  static const std::regex re("<pre id=\"probe\">([^<]*)</pre>");
  if (!std::regex_search(dom, m, re)) return {"no probe output"};
  std::vector<std::string> images;
  std::istringstream in(m[1].str());
  for (std::string item; std::getline(in, item, ';');) images.push_back(item);
  return images;
}

// Pixels whose channels differ by more than 80 (saturated colour: the plots' lines and
// fills, the renders' orange and blue); the page's style is greys, black and a pale
// yellow warning (its 4 px amber border is the one exception: at most ~100 pixels a
// warning).
int colourfulPixels(const cv::Mat& bgr) {
  int n = 0;
  for (int r = 0; r < bgr.rows; ++r) {
    for (int c = 0; c < bgr.cols; ++c) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(r, c);
      const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
      n += hi - lo > 80;
    }
  }
  return n;
}

cv::Mat screenshot(const fs::path& work, const fs::path& page, const std::string& name) {
  const fs::path png = work / name;
  const Browse b =
      browse(work, page, "--window-size=1200,1600 --screenshot=" + shellQuoted(png.string()));
  EXPECT_EQ(b.status, 0) << b.stderr_text;
  EXPECT_TRUE(b.console.empty()) << joined(b.console);
  return cv::imread(png.string(), cv::IMREAD_COLOR);
}

// The checks every report page passes: self-contained, no console message, the DOM
// holding `texts`, every image decoded at the size of `pngs` (in page order).
void expectRendered(const fs::path& work, const fs::path& page,
                    const std::vector<std::string>& texts, const std::vector<fs::path>& pngs) {
  const std::string html = readText(page);
  for (const char* external : {"http:", "https:", "<script", "<link", "url("})
    EXPECT_THAT(html, Not(HasSubstr(external))) << external;

  const Browse dom = browse(work, page, "--dump-dom");
  ASSERT_EQ(dom.status, 0) << dom.stderr_text;
  EXPECT_TRUE(dom.console.empty()) << joined(dom.console);
  for (const std::string& t : texts) EXPECT_THAT(dom.stdout_text, HasSubstr(t));

  const Browse probe = browse(work, probeCopy(page, work), "--dump-dom");
  ASSERT_EQ(probe.status, 0) << probe.stderr_text;
  // The console is read: the probe's own line is there, and nothing else.
  ASSERT_EQ(probe.console.size(), 1u) << joined(probe.console);
  EXPECT_THAT(probe.console[0],
              HasSubstr("linework-probe: " + std::to_string(pngs.size()) + " images"));
  std::vector<std::string> expected;
  for (const auto& p : pngs) expected.push_back("true " + pngSize(p));
  EXPECT_EQ(probedImages(probe.stdout_text), expected);
}

// dir/run: frames 0..9 of the sample tracked, the hole found once (as datasets_cli_test).
std::string replaySample(const fs::path& dir) {
  const auto run =
      runLinework("replay " + kSample + " --object CrossArm --to 9 --rate max " +
                  "--find Hole_RoadSide_CrossArm --find-once --out " + (dir / "run").string());
  EXPECT_EQ(run.status, 0) << run.output;
  return (dir / "run").string();
}

}  // namespace

TEST(HtmlReportBrowser, ChromiumIsInstalled) {
  ASSERT_TRUE(haveChromium())
      << "chromium is not installed: scripts/install-deps.sh installs it (Debian's chromium "
         "package); the report.html tests need a real browser";
}

// The control: a load from elsewhere is refused by the page's policy and shows on the
// console, so the empty console of the reports below means something.
TEST(HtmlReportBrowser, ALoadFromElsewhereIsAConsoleMessage) {
  ASSERT_TRUE(haveChromium()) << "chromium is not installed: run scripts/install-deps.sh";
  const fs::path dir = testTempDir();
  linework::report::HtmlPage page("control");
  page.paragraph("a page of report::HtmlPage with a load from elsewhere added");
  std::string html = page.html();
  ASSERT_NE(html.find("</body>"), std::string::npos);
  html.insert(html.rfind("</body>"), "<img src=\"http://127.0.0.1:9/x.png\" alt=\"x\">");
  writeText(dir / "external.html", html);
  const Browse b = browse(dir, dir / "external.html", "--dump-dom");
  ASSERT_EQ(b.status, 0) << b.stderr_text;
  ASSERT_EQ(b.console.size(), 1u) << joined(b.console);
  EXPECT_THAT(b.console[0], HasSubstr("Loading the image 'http://127.0.0.1:9/x.png' violates "
                                      "the following Content Security Policy directive"));
}

// `linework eval` after a short replay of the bundled sample (as datasets_cli_test).
TEST(HtmlReportBrowser, EvalReportRenders) {
  ASSERT_TRUE(haveChromium()) << "chromium is not installed: run scripts/install-deps.sh";
  const fs::path dir = testTempDir();
  replaySample(dir);
  const fs::path report = dir / "report", bare = dir / "bare";
  const auto ev = runLinework("eval " + kSample + " --estimates " + (dir / "run").string() +
                              " --out " + report.string());
  ASSERT_EQ(ev.status, 0) << ev.output;
  EXPECT_THAT(ev.output, HasSubstr("report: " + (report / "report.json").string() +
                                   ", report.html, pose_errors.png, pose_histogram.png, "
                                   "point_errors.png\n"));
  const auto ev_bare = runLinework("eval " + kSample + " --estimates " + (dir / "run").string() +
                                   " --out " + bare.string() + " --no-plots");
  ASSERT_EQ(ev_bare.status, 0) << ev_bare.output;

  std::vector<std::string> texts = {
      "<h1>linework eval: " + (dir / "run").string() + "</h1>",
      "<h2>Poses of CrossArm (in left_camera)</h2>",
      "<th>frames ok</th><td>10 of 10</td>",
      "<h2>Relative pose error at 1 frame</h2>",
      "<th>pairs</th><td>9</td>",
      "<th>points ok</th><td>1 of 1</td>",
      "<th>mean NEES</th>",
      "<figcaption>Translation and rotation error over the frames (pose_errors.png)"};
  // The NEES verdict eval printed is the page's warning (or there is none).
  const auto w = ev.output.find("; warning: ");
  if (w != std::string::npos) {
    const std::string warning = ev.output.substr(w + 2, ev.output.find('\n', w) - w - 2);
    texts.push_back("<p class=\"warning\">" + warning + "</p>");
  }
  expectRendered(
      dir, report / "report.html", texts,
      {report / "pose_errors.png", report / "pose_histogram.png", report / "point_errors.png"});
  expectRendered(dir, bare / "report.html", {"<th>frames ok</th><td>10 of 10</td>"}, {});

  const cv::Mat shot = screenshot(dir, report / "report.html", "eval.png");
  const cv::Mat bare_shot = screenshot(dir, bare / "report.html", "eval_bare.png");
  ASSERT_FALSE(shot.empty());
  ASSERT_FALSE(bare_shot.empty());
  EXPECT_EQ(shot.cols, 1200);
  EXPECT_EQ(shot.rows, 1600);
  // The plots' lines and the histogram bars (first screen: pose_errors.png and the top of
  // pose_histogram.png) are thousands of coloured pixels; the page without them has at
  // most its warning's border.
  EXPECT_GT(colourfulPixels(shot), 3000);
  EXPECT_LT(colourfulPixels(bare_shot), 500);
}

// Several runs (the same run twice): the side-by-side table, the comparison plot and every
// run's plots on one page.
TEST(HtmlReportBrowser, EvalComparisonRenders) {
  ASSERT_TRUE(haveChromium()) << "chromium is not installed: run scripts/install-deps.sh";
  const fs::path dir = testTempDir();
  const std::string run = replaySample(dir);
  const fs::path report = dir / "report";
  const auto ev = runLinework("eval " + kSample + " --estimates " + run + " " + run + " --out " +
                              report.string());
  ASSERT_EQ(ev.status, 0) << ev.output;
  expectRendered(dir, report / "report.html",
                 {"<h1>linework eval: 2 runs</h1>", "<th>RPE t RMSE mm</th>",
                  "<td>1: " + run + "</td><td>10/10</td>", "<td>2: " + run + "</td><td>10/10</td>",
                  "<h2>Run 2: " + run + " (run_2)</h2>"},
                 {report / "translation_errors.png", report / "run_1" / "pose_errors.png",
                  report / "run_1" / "pose_histogram.png", report / "run_1" / "point_errors.png",
                  report / "run_2" / "pose_errors.png", report / "run_2" / "pose_histogram.png",
                  report / "run_2" / "point_errors.png"});
}

// `linework run` of a short sheet in simulation (as run_cli_test), with its pictures.
TEST(HtmlReportBrowser, RunReportRenders) {
  ASSERT_TRUE(haveChromium()) << "chromium is not installed: run scripts/install-deps.sh";
  const fs::path dir = testTempDir();
  const std::string sheet = (dir / "TaskOrder_FindMoveP.txt").string();
  writeText(sheet, kFindMoveP);
  const fs::path out = dir / "out";
  const auto r = runLinework("run " + sheet + " --perturb none --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("page: " + (out / "report.html").string() + "\n"));
  expectRendered(
      dir, out / "report.html",
      {"<h1>linework run: FindMoveP</h1>", "<th>outcome</th><td>succeeded</td>",
       "<th>perturbation</th><td>none</td>",
       "<td>1</td><td>Find</td><td>VisionSystem</td><td>" + sheet + ":1:1</td><td>succeeded</td>",
       "<td>2</td><td>MoveP</td><td>MotionPlanner</td><td>" + sheet + ":2:1</td><td>succeeded</td>",
       "true_tip_error_mm = ", "<figcaption>The run's views, first trial"},
      {out / "fig9_strip.png", out / "find_left.png"});
  const cv::Mat shot = screenshot(dir, out / "report.html", "run.png");
  ASSERT_FALSE(shot.empty());
  // The strip and the left image (the arm's orange and blue) are on the first screen.
  EXPECT_GT(colourfulPixels(shot), 3000);
}

namespace {

// The "warning: ..." lines a command printed, as the page's warning paragraphs.
std::vector<std::string> warningParagraphs(const std::string& output) {
  std::vector<std::string> texts;
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("warning: ", 0) == 0) texts.push_back("<p class=\"warning\">" + line + "</p>");
  return texts;
}

// The first match of `re`'s group 1 in `text` ("" when none).
std::string firstMatch(const std::string& text, const std::string& re) {
  std::smatch m;
  return std::regex_search(text, m, std::regex(re)) ? m[1].str() : "";
}

}  // namespace

// `linework calibrate stereo` and `mono` on a small synthetic sweep (`dataset synth`: 8
// stereo views of a 9x6 chessboard, as dataset_synth_target_cli_test): report.html beside
// report.json, with the figures calibrate printed and its two plots.
TEST(HtmlReportBrowser, CalibrationReportRenders) {
  ASSERT_TRUE(haveChromium()) << "chromium is not installed: run scripts/install-deps.sh";
  const fs::path dir = testTempDir();
  const fs::path sweep = dir / "sweep", calib = dir / "calib", mono = dir / "mono";
  const auto synth = runLinework(
      "dataset synth --target chessboard:9x6:0.04 --views 8 --seed 3 "
      "--out " +
      shellQuoted(sweep.string()));
  ASSERT_EQ(synth.status, 0) << synth.output;
  const auto r = runLinework(
      "calibrate stereo --left " + shellQuoted((sweep / "left/*.png").string()) + " --right " +
      shellQuoted((sweep / "right/*.png").string()) + " --board chessboard:9x6:0.04 --out " +
      shellQuoted((calib / "stereo.yaml").string()) + " --report " +
      shellQuoted((calib / "report.json").string()) + " --plots " +
      shellQuoted((calib / "plots").string()) + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("wrote " + (calib / "stereo.yaml").string() + ", " +
                                  (calib / "report.json").string() + ", " +
                                  (calib / "report.html").string() + ", "));
  // The page shows the figures calibrate printed, with "±" for "+-" (same decimals).
  const std::string baseline = firstMatch(r.output, "baseline ([0-9.]+ \\+- [0-9.]+ m)");
  ASSERT_FALSE(baseline.empty()) << r.output;
  std::smatch k;
  const std::string line = r.output.substr(r.output.find("\nleft  fx ") + 1);
  ASSERT_TRUE(std::regex_search(line, k,
                                std::regex("left  fx ([0-9.]+) \\+- ([0-9.]+)  fy ([0-9.]+) \\+- "
                                           "([0-9.]+)  cx ([0-9.]+) \\+- ([0-9.]+)  cy ([0-9.]+) "
                                           "\\+- ([0-9.]+)")));
  const std::string left_row = "<td>left</td><td>" + k[1].str() + " ± " + k[2].str() + "</td><td>" +
                               k[3].str() + " ± " + k[4].str() + "</td><td>" + k[5].str() + " ± " +
                               k[6].str() + "</td><td>" + k[7].str() + " ± " + k[8].str() + "</td>";
  const std::string rms = firstMatch(r.output, "\nrms ([0-9.]+) px");
  ASSERT_FALSE(rms.empty()) << r.output;
  std::vector<std::string> texts = {
      "<h1>linework calibrate stereo: chessboard:9x6:0.04</h1>",
      "<th>rms</th><td>" + rms + " px (root mean square",
      "<th>pairs used</th><td>8 of 8</td>",
      "<th>baseline</th><td>" + std::regex_replace(baseline, std::regex("\\+-"), "±") + "</td>",
      "<th>camera</th><th>fx px</th><th>fy px</th><th>cx px</th><th>cy px</th><th>k1</th>",
      left_row,
      "<td>right</td>",
      "<th>view</th><th>name</th><th>rms px</th><th>left rms px</th><th>right rms px</th>"
      "<th>corners</th>",
      "<td>0</td><td>000000.png + 000000.png</td>",
      "<td>7</td><td>000007.png + 000007.png</td>",
      "<h2>Views not used</h2>\n<p>none: every view was used</p>",
      "<figcaption>Residual of every inlier corner",
      "<figcaption>Image coverage"};
  for (const std::string& w : warningParagraphs(r.output)) texts.push_back(w);
  expectRendered(dir, calib / "report.html", texts,
                 {calib / "plots" / "residuals.png", calib / "plots" / "coverage.png"});
  const cv::Mat shot = screenshot(dir, calib / "report.html", "calibration.png");
  ASSERT_FALSE(shot.empty());
  // The residual scatter and the coverage heat map are on the first screen.
  EXPECT_GT(colourfulPixels(shot), 3000);

  // Mono, without --plots: one camera, no image.
  const auto m = runLinework(
      "calibrate mono --images " + shellQuoted((sweep / "left/*.png").string()) +
      " --board chessboard:9x6:0.04 --folds 0 --out " + shellQuoted((mono / "left.yaml").string()) +
      " --report " + shellQuoted((mono / "report.json").string()) + " --quiet");
  ASSERT_EQ(m.status, 0) << m.output;
  const std::string cam = firstMatch(m.output, "camera fx ([0-9.]+ \\+- [0-9.]+)  fy");
  ASSERT_FALSE(cam.empty()) << m.output;
  expectRendered(
      dir, mono / "report.html",
      {"<h1>linework calibrate mono: chessboard:9x6:0.04</h1>",
       "<th>views used</th><td>8 of 8</td>", "<th>cross-validation</th><td>not computed</td>",
       "<td>camera</td><td>" + std::regex_replace(cam, std::regex("\\+-"), "±") + "</td>",
       "<th>view</th><th>name</th><th>rms px</th><th>corners</th>"},
      {});
}

// `linework tune-vf` on the smallest grid tune_vf_cli_test runs (2 gains x 1 trial):
// DIR/report.html with the rule, the ranked table, the recommendation and the two plots.
TEST(HtmlReportBrowser, TuneVfReportRenders) {
  ASSERT_TRUE(haveChromium()) << "chromium is not installed: run scripts/install-deps.sh";
  const fs::path dir = testTempDir();
  const fs::path out = dir / "tune";
  const auto r = runLinework("tune-vf --gains 'constant:0.8,1.6' --trials 1 --seed 3 --out " +
                             shellQuoted(out.string()));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr(", error_vs_time.png, summary.png, report.html\n"));
  const std::string recommended = firstMatch(r.output, "\nrecommended: (constant [0-9.]+) \\(");
  const std::string line = firstMatch(r.output, "\nrecommended: (constant [^\n]* mm\\)): ");
  ASSERT_FALSE(recommended.empty()) << r.output;
  ASSERT_FALSE(line.empty()) << r.output;
  // The table's first row is the recommended gain, its success cell as printed ("1/1 [...]").
  const std::string success =
      firstMatch(r.output, "\n  \\*  1  " + recommended + " +([0-9]/1 \\[[0-9.]+, [0-9.]+\\])");
  ASSERT_FALSE(success.empty()) << r.output;
  std::vector<std::string> texts = {
      "<h1>linework tune-vf: " + out.string() + "</h1>",
      "<th>gains x trials</th><td>2 x 1 (seeds 3..3)</td>",
      "<h2>Recommendation</h2>\n<p>" + line + "</p>",
      "<th>rule</th><td>the highest success rate, then the shortest mean time to converge, then "
      "the smallest mean final error",
      "<th>rank</th><th>gain</th><th>success [95 %]</th><th>time to converge s [95 %]</th>",
      "<td>1 (recommended)</td><td>" + recommended + "</td><td>" + success + "</td>",
      "<td>2</td><td>constant ",
      "<figcaption>Image error against time",
      "<figcaption>Time to converge"};
  for (const std::string& w : warningParagraphs(r.output)) texts.push_back(w);
  EXPECT_GE(texts.size(), 10u) << "the edge and noise warnings of a 2-gain, 1-trial grid";
  expectRendered(dir, out / "report.html", texts, {out / "error_vs_time.png", out / "summary.png"});
  const cv::Mat shot = screenshot(dir, out / "report.html", "tune_vf.png");
  ASSERT_FALSE(shot.empty());
  EXPECT_GT(colourfulPixels(shot), 3000);  // the plots' curves and bars

  // --no-plots (one gain: the shortest run): the same page without images.
  const fs::path bare = dir / "bare";
  const auto b = runLinework("tune-vf --gains constant:1.6 --trials 1 --seed 3 --no-plots --out " +
                             shellQuoted(bare.string()));
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_THAT(b.output, HasSubstr(", curves.dat, report.html\n"));
  expectRendered(dir, bare / "report.html",
                 {"<td>1 (recommended)</td><td>constant 1.6</td>",
                  "<p class=\"warning\">warning: the recommended gain 1.6 is the only one tried: "
                  "nothing to compare it with; try a grid</p>"},
                 {});
}

// The visual report: plot pixels against the documented data-to-pixel
// mapping, the folder Report::Write produces, and the BOP report's overlays
// on a hand-built scene whose errors are known.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <sys/wait.h>

#include "core/error.hpp"
#include "core/render.hpp"
#include "eval/bop_eval.hpp"
#include "eval/bop_report.hpp"
#include "eval/eval_test_util.hpp"
#include "eval/report.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"
#include "io/image_io.hpp"
#include "io/io_test_util.hpp"
#include "io/mesh_io.hpp"
#include "shared_data.hpp"

namespace binpick::eval {
namespace {

namespace fs = std::filesystem;
using Rgb = std::array<unsigned char, 3>;

using io::testutil::TempDir;  // a fresh folder per test, removed afterwards

Rgb Pixel(const RgbImage& img, int u, int v) {
  const std::size_t i = (std::size_t(v) * std::size_t(img.width) + std::size_t(u)) * 3;
  return {img.data[i], img.data[i + 1], img.data[i + 2]};
}

bool Near(const Rgb& a, const Rgb& b, int tol = 40) {
  return std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]) <= tol;
}

// Whether any pixel within `r` px of (u, v) has colour c.
bool ColourNear(const RgbImage& img, double u, double v, const Rgb& c, int r = 1) {
  for (int dv = -r; dv <= r; ++dv)
    for (int du = -r; du <= r; ++du) {
      const int x = int(std::lround(u)) + du, y = int(std::lround(v)) + dv;
      if (x >= 0 && y >= 0 && x < img.width && y < img.height && Near(Pixel(img, x, y), c)) return true;
    }
  return false;
}

PlotSpec LineSpec() {
  PlotSpec spec;
  spec.title = "a test plot";
  spec.x_label = "x axis";
  spec.y_label = "y axis";
  spec.x_min = 0;
  spec.x_max = 10;
  spec.y_min = 0;
  spec.y_max = 1;
  return spec;
}

TEST(RenderPlot, LinesLandOnTheMappedPixels) {
  PlotSpec spec = LineSpec();
  spec.series.push_back({"", {0, 10}, {0.5, 0.5}});  // horizontal
  spec.series.push_back({"", {0, 10}, {0, 1}});      // diagonal
  const RgbImage img = RenderPlot(spec);
  const PlotFrame f = ComputePlotFrame(spec);
  ASSERT_EQ(img.width, spec.width);
  ASSERT_EQ(img.height, spec.height);
  EXPECT_DOUBLE_EQ(f.x_min, 0);
  EXPECT_DOUBLE_EQ(f.x_max, 10);
  const Rgb c0 = PlotColor(0), c1 = PlotColor(1);
  ASSERT_FALSE(Near(c0, c1));
  // The horizontal line: every column of the row y = 0.5 (away from the crossing at x = 5).
  int on = 0, total = 0;
  for (double x = 0.2; x <= 9.8; x += 0.1) {
    if (std::abs(x - 5) < 0.5) continue;
    ++total;
    on += Near(Pixel(img, int(std::lround(f.PixelX(x))), int(std::lround(f.PixelY(0.5)))), c0);
    // ... and nothing of it 10 px above or below.
    EXPECT_FALSE(ColourNear(img, f.PixelX(x), f.PixelY(0.5) - 10, c0)) << x;
    EXPECT_FALSE(ColourNear(img, f.PixelX(x), f.PixelY(0.5) + 10, c0)) << x;
  }
  EXPECT_EQ(on, total);
  // The diagonal passes through (2.5, 0.25) and (7.5, 0.75), not (2.5, 0.75).
  EXPECT_TRUE(ColourNear(img, f.PixelX(2.5), f.PixelY(0.25), c1));
  EXPECT_TRUE(ColourNear(img, f.PixelX(7.5), f.PixelY(0.75), c1));
  EXPECT_FALSE(ColourNear(img, f.PixelX(2.5), f.PixelY(0.75), c1, 3));
  // Same spec, same pixels.
  EXPECT_EQ(RenderPlot(spec).data, img.data);
}

TEST(RenderPlot, StepsHoldEachValueUntilTheNextPoint) {
  PlotSpec spec = LineSpec();
  spec.kind = PlotSpec::Kind::kSteps;
  spec.series.push_back({"ecdf", {0, 2, 6}, {0, 0.25, 0.75}});
  const RgbImage img = RenderPlot(spec);
  const PlotFrame f = ComputePlotFrame(spec);
  const Rgb c = PlotColor(0);
  EXPECT_TRUE(ColourNear(img, f.PixelX(1), f.PixelY(0), c));
  EXPECT_TRUE(ColourNear(img, f.PixelX(4), f.PixelY(0.25), c));
  EXPECT_FALSE(ColourNear(img, f.PixelX(4), f.PixelY(0.5), c, 3));
  EXPECT_FALSE(ColourNear(img, f.PixelX(4), f.PixelY(0.75), c, 3));
  EXPECT_TRUE(ColourNear(img, f.PixelX(2), f.PixelY(0.12), c));  // the riser at x = 2
  EXPECT_TRUE(ColourNear(img, f.PixelX(9), f.PixelY(0.75), c));  // the last value holds to the edge
  // The legend sits right of the plot area.
  EXPECT_GT(spec.width - 1 - f.right, 40);
}

TEST(RenderPlot, BarHeightsAreProportional) {
  PlotSpec spec;
  spec.kind = PlotSpec::Kind::kBars;
  spec.categories = {"a", "b", "c"};
  spec.series.push_back({"", {}, {1, 2, 4}});
  spec.y_min = 0;
  spec.y_max = 5;
  const RgbImage img = RenderPlot(spec);
  const PlotFrame f = ComputePlotFrame(spec);
  ASSERT_EQ(f.categories, 3u);
  const Rgb c = PlotColor(0);
  std::vector<int> heights;
  for (std::size_t i = 0; i < 3; ++i) {
    const int u = int(std::lround(f.BarCentre(i)));
    int h = 0;
    for (int v = f.top; v <= f.bottom; ++v) h += Near(Pixel(img, u, v), c, 0);
    heights.push_back(h);
  }
  const double unit = (f.PixelY(0) - f.PixelY(1));
  EXPECT_NEAR(heights[0], unit, 2);
  EXPECT_NEAR(heights[1], 2 * unit, 2);
  EXPECT_NEAR(heights[2], 4 * unit, 2);
  // Nothing of the bar colour between the bars.
  const int gap_u = int(std::lround((f.BarCentre(0) + f.BarCentre(1)) / 2));
  for (int v = f.top; v <= f.bottom; ++v) EXPECT_FALSE(Near(Pixel(img, gap_u, v), c, 0));
}

TEST(RenderPlot, ReferenceLinesAndRangesFromData) {
  PlotSpec spec;
  spec.series.push_back({"s", {1, 3}, {10, 30}});
  spec.references.push_back({PlotReference::Axis::kY, 50, "target"});
  const PlotFrame f = ComputePlotFrame(spec);
  // From the data: y from 0 and up to the reference, x over the data, widened to ticks.
  EXPECT_LE(f.y_min, 0);
  EXPECT_GE(f.y_max, 50);
  EXPECT_LE(f.x_min, 1);
  EXPECT_GE(f.x_max, 3);
  const RgbImage img = RenderPlot(spec);
  // The dashed reference is dark red on part of its row.
  int red = 0;
  const int row = int(std::lround(f.PixelY(50)));
  for (int u = f.left + 1; u < f.right - 120; ++u) red += Near(Pixel(img, u, row), {170, 20, 20}, 60);
  EXPECT_GT(red, (f.right - 120 - f.left) / 3);
}

TEST(RenderPlot, BadSpecsAreInputErrors) {
  PlotSpec spec = LineSpec();
  spec.series.push_back({"bad", {0, 1, 2}, {0, 1}});
  EXPECT_THROW(RenderPlot(spec), InputError);
  PlotSpec small = LineSpec();
  small.width = 0;
  EXPECT_THROW(RenderPlot(small), InputError);
  PlotSpec bars;
  bars.kind = PlotSpec::Kind::kBars;
  bars.categories = {"a"};
  bars.series.push_back({"", {}, {1, 2}});
  EXPECT_THROW(RenderPlot(bars), InputError);
  // Empty, infinite and far-away data are fine.
  PlotSpec odd = LineSpec();
  odd.series.push_back({"empty", {}, {}});
  odd.series.push_back({"far", {0, 1e300, 5}, {0.1, 1e300, std::numeric_limits<double>::infinity()}});
  EXPECT_NO_THROW(RenderPlot(odd));
  PlotSpec offset;  // a huge offset with a tiny span, and an axis spanning all doubles
  offset.series.push_back({"o", {1e17, 1e17 + 64}, {1e17, 1e17 + 32}});
  EXPECT_NO_THROW(RenderPlot(offset));
  offset.x_min = -1e308;
  offset.x_max = 1e308;
  EXPECT_NO_THROW(RenderPlot(offset));
  EXPECT_NO_THROW(RenderPlot(PlotSpec{}));
}

// Every <img src> of index.html and every ![](...) of report.md exists in dir,
// and every PNG in dir is referenced by both.
void ExpectSelfContained(const fs::path& dir) {
  const std::string html = io::ReadFileBytes((dir / "index.html").string());
  const std::string md = io::ReadFileBytes((dir / "report.md").string());
  std::set<std::string> html_refs, md_refs, pngs;
  const std::regex img_re("<img src=\"([^\"]+)\""), md_re("!\\[[^\\]]*\\]\\(([^)]+)\\)");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), img_re); it != std::sregex_iterator(); ++it)
    html_refs.insert((*it)[1]);
  for (auto it = std::sregex_iterator(md.begin(), md.end(), md_re); it != std::sregex_iterator(); ++it)
    md_refs.insert((*it)[1]);
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") pngs.insert(e.path().filename().string());
  EXPECT_FALSE(pngs.empty());
  EXPECT_EQ(html_refs, pngs);
  EXPECT_EQ(md_refs, pngs);
  EXPECT_EQ(html.find("http"), std::string::npos) << "the page must not load anything from the network";
}

RgbImage SolidImage(int w, int h, Rgb c) {
  RgbImage img;
  img.width = w;
  img.height = h;
  for (int i = 0; i < w * h; ++i) img.data.insert(img.data.end(), c.begin(), c.end());
  return img;
}

Report SampleReport() {
  Report r("Title <&> \"q\"");
  r.Heading("Section");
  r.Paragraph("a <b>bold</b> & 'x'");
  r.Table({"name", "value"}, {{"a|b", "1"}, {"c"}});
  PlotSpec spec = LineSpec();
  spec.series.push_back({"s", {0, 10}, {0, 1}});
  r.Plot("line.png", spec, "A line");
  r.Figure("solid.png", SolidImage(8, 6, {1, 2, 3}), "A solid image");
  return r;
}

TEST(Report, WritesASelfContainedFolder) {
  TempDir tmp;
  const fs::path dir = tmp.path / "report";
  SampleReport().Write(dir.string());
  ExpectSelfContained(dir);
  const std::string html = io::ReadFileBytes((dir / "index.html").string());
  EXPECT_NE(html.find("a &lt;b&gt;bold&lt;/b&gt; &amp; &#39;x&#39;"), std::string::npos);
  EXPECT_EQ(html.find("<b>bold"), std::string::npos);
  EXPECT_NE(html.find("<title>Title &lt;&amp;&gt; &quot;q&quot;</title>"), std::string::npos);
  EXPECT_NE(html.find("<td>a|b</td>"), std::string::npos);
  const std::string md = io::ReadFileBytes((dir / "report.md").string());
  EXPECT_NE(md.find("| a\\|b | 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| c |   |"), std::string::npos) << md;  // short rows are padded
  EXPECT_NE(md.find("a \\<b\\>bold"), std::string::npos) << md;
  const RgbImage solid = io::ReadRgbImage((dir / "solid.png").string());
  EXPECT_EQ(Pixel(solid, 7, 5), (Rgb{1, 2, 3}));
  EXPECT_EQ(InspectReportDir(dir.string()), ReportDirState::kPreviousReport);

  // Deterministic: the same report gives byte-identical files.
  const fs::path again = tmp.path / "again";
  SampleReport().Write(again.string());
  for (const char* name : {"index.html", "report.md", "line.png", "solid.png"})
    EXPECT_EQ(io::ReadFileBytes((dir / name).string()), io::ReadFileBytes((again / name).string())) << name;
}

TEST(Report, BadFigureNamesAreRejectedBeforeWriting) {
  TempDir tmp;
  for (const std::string name : {"../up.png", "sub/x.png", "x.jpg", ".png", "index.html", "a b.png"}) {
    Report r("t");
    r.Figure(name, SolidImage(2, 2, {0, 0, 0}), "c");
    const fs::path dir = tmp.path / "bad";
    EXPECT_THROW(r.Write(dir.string()), InputError) << name;
    EXPECT_FALSE(fs::exists(dir)) << name;
  }
  Report dup("t");
  dup.Figure("a.png", SolidImage(2, 2, {0, 0, 0}), "one");
  dup.Figure("a.png", SolidImage(2, 2, {9, 9, 9}), "two");
  try {
    dup.Write((tmp.path / "dup").string());
    ADD_FAILURE() << "duplicate names accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a.png"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp.path / "dup"));
  Report empty_image("t");
  empty_image.Figure("e.png", RgbImage{}, "empty");
  EXPECT_THROW(empty_image.Write((tmp.path / "e").string()), InputError);
  EXPECT_THROW(Report("t").Table({"a"}, {{"1", "2"}}), InputError);
}

TEST(Report, NeverOverwritesFilesItDidNotWrite) {
  TempDir tmp;
  const fs::path dir = tmp.path / "mine";
  fs::create_directories(dir);
  io::WriteFileAtomic((dir / "notes.txt").string(), "keep me");
  EXPECT_EQ(InspectReportDir(dir.string()), ReportDirState::kForeign);
  EXPECT_THROW(CheckReportDir(dir.string()), InputError);
  EXPECT_THROW(SampleReport().Write(dir.string()), InputError);
  EXPECT_EQ(io::ReadFileBytes((dir / "notes.txt").string()), "keep me");
  EXPECT_FALSE(fs::exists(dir / "index.html"));
  // An index.html that binpick did not write is foreign too.
  const fs::path other = tmp.path / "site";
  fs::create_directories(other);
  io::WriteFileAtomic((other / "index.html").string(), "<html>my page</html>");
  EXPECT_THROW(SampleReport().Write(other.string()), InputError);
  // A file in the way.
  io::WriteFileAtomic((tmp.path / "file").string(), "x");
  EXPECT_EQ(InspectReportDir((tmp.path / "file").string()), ReportDirState::kForeign);
  EXPECT_EQ(InspectReportDir((tmp.path / "nothing").string()), ReportDirState::kAbsent);
}

TEST(Report, RewritingAPreviousReportDropsItsOldFigures) {
  TempDir tmp;
  const fs::path dir = tmp.path / "r";
  fs::create_directories(dir);
  EXPECT_EQ(InspectReportDir(dir.string()), ReportDirState::kEmpty);
  SampleReport().Write(dir.string());
  Report second("second");
  second.Figure("solid.png", SolidImage(4, 4, {7, 7, 7}), "only this");
  second.Write(dir.string());
  EXPECT_FALSE(fs::exists(dir / "line.png"));
  EXPECT_EQ(Pixel(io::ReadRgbImage((dir / "solid.png").string()), 0, 0), (Rgb{7, 7, 7}));
  ExpectSelfContained(dir);
}

// ---- The BOP report on the hand-built scene of eval_test_util.hpp ----

// Estimate 0 = GT 0 and estimate 2 = GT 2 exactly; estimate 1 is GT 1 moved
// 60 mm sideways (0.8 diameters: wrong at every BOP19 threshold), so GT 1 is missed.
struct BopCase {
  testing::Scene scene = testing::MakeScene();
  std::vector<BopResult> results;
  EvalResult result;
  BopCase() {
    results = scene.gt_results;
    results[0].score = 0.9;
    results[1].score = 0.8;
    results[2].score = 0.7;
    results[1].T_camera_object.translation().x() += 60;
    result = EvaluateBop(scene.dataset, results, scene.targets);
  }
};

Mask OracleSilhouette(const TriangleMesh& mesh, const Pose3d& T, const CameraIntrinsics& K) {
  const RenderOutput r = RenderDepth({{&mesh, T}}, K);
  Mask m(K.width, K.height, 0);
  for (std::size_t i = 0; i < m.data.size(); ++i) m.data[i] = r.depth.data[i] > 0 ? 255 : 0;
  return m;
}

// Fraction of the silhouette's boundary pixels (inside, with a 4-neighbour
// outside) that have exactly colour c in `img`.
double BoundaryFraction(const RgbImage& img, const Mask& m, const Rgb& c) {
  int n = 0, hit = 0;
  for (int v = 1; v + 1 < m.height; ++v)
    for (int u = 1; u + 1 < m.width; ++u) {
      if (!m.at(u, v)) continue;
      if (m.at(u - 1, v) && m.at(u + 1, v) && m.at(u, v - 1) && m.at(u, v + 1)) continue;
      ++n;
      hit += Pixel(img, u, v) == c;
    }
  return n == 0 ? 0.0 : double(hit) / n;
}

TEST(BopReport, ClassifiesCorrectWrongAndMissed) {
  const BopCase bc;
  ASSERT_EQ(bc.result.estimates.size(), 3u);
  const auto d = ClassifyDetections(bc.result, bc.scene.dataset, bc.results, bc.scene.targets, {});
  ASSERT_EQ(d.size(), 4u);
  // Estimates in EvalResult order (object, then score), then the missed GT.
  EXPECT_EQ(d[0].kind, DetectionKind::kCorrect);
  EXPECT_EQ(d[0].gt_id, 0);
  EXPECT_EQ(d[1].kind, DetectionKind::kWrong);
  EXPECT_EQ(d[1].gt_id, 1);
  EXPECT_EQ(d[2].kind, DetectionKind::kCorrect);
  EXPECT_EQ(d[2].gt_id, 2);
  EXPECT_EQ(d[3].kind, DetectionKind::kMissed);
  EXPECT_EQ(d[3].gt_id, 1);
  EXPECT_TRUE(d[3].T_camera_object.isApprox(bc.scene.dataset.images.at({1, 1}).gt[1].T_camera_object));
  const auto ex = SelectExamples(d, 1);
  ASSERT_EQ(ex.size(), 3u);
  EXPECT_EQ(ex[0].kind, DetectionKind::kCorrect);
  EXPECT_DOUBLE_EQ(ex[0].score, 0.9);  // the best-scoring correct one
  EXPECT_EQ(ex[1].kind, DetectionKind::kWrong);
  EXPECT_EQ(ex[2].kind, DetectionKind::kMissed);
  // The ground truth as results: everything correct, nothing missed.
  const EvalResult gt = EvaluateBop(bc.scene.dataset, bc.scene.gt_results, bc.scene.targets);
  for (const Detection& x : ClassifyDetections(gt, bc.scene.dataset, bc.scene.gt_results, bc.scene.targets, {}))
    EXPECT_EQ(x.kind, DetectionKind::kCorrect);
}

TEST(BopReport, OverlaysColourTheKnownErrors) {
  const BopCase bc;
  const EvalImage& image = bc.scene.dataset.images.at({1, 1});
  const TriangleMesh& box1 = bc.scene.dataset.objects.at(1).mesh;
  const TriangleMesh& box2 = bc.scene.dataset.objects.at(2).mesh;
  BopReportConfig config;
  config.title = "mini";
  TempDir tmp;
  const fs::path dir = tmp.path / "report";
  BuildBopReport(bc.result, bc.scene.dataset, bc.results, bc.scene.targets, {}, config).Write(dir.string());
  ExpectSelfContained(dir);

  const RgbImage overlay = io::ReadRgbImage((dir / "overlay_000001_000001.png").string());
  ASSERT_EQ(overlay.width, image.K.width);
  const Mask est0 = OracleSilhouette(box1, bc.results[0].T_camera_object, image.K);
  const Mask est1 = OracleSilhouette(box1, bc.results[1].T_camera_object, image.K);
  const Mask est2 = OracleSilhouette(box2, bc.results[2].T_camera_object, image.K);
  const Mask gt1 = OracleSilhouette(box1, image.gt[1].T_camera_object, image.K);
  EXPECT_GT(BoundaryFraction(overlay, est0, kCorrectColor), 0.6);
  EXPECT_GT(BoundaryFraction(overlay, est2, kCorrectColor), 0.6);
  EXPECT_GT(BoundaryFraction(overlay, est1, kWrongColor), 0.6);
  EXPECT_GT(BoundaryFraction(overlay, gt1, kMissedColor), 0.5);
  EXPECT_LT(BoundaryFraction(overlay, est0, kWrongColor), 0.1);
  EXPECT_LT(BoundaryFraction(overlay, est1, kCorrectColor), 0.1);
  // No photo: the background is the colour-mapped depth, black where there is none.
  EXPECT_EQ(Pixel(overlay, 2, 2), (Rgb{0, 0, 0}));

  for (const char* name : {"example_correct_1.png", "example_correct_2.png", "example_wrong_1.png",
                           "example_missed_1.png", "error_cdf_mssd.png", "error_cdf_add.png", "recall_mssd.png",
                           "recall_vsd.png", "recall_add.png", "recall_adi.png", "time_per_image.png"})
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  EXPECT_FALSE(fs::exists(dir / "example_wrong_2.png"));
  const std::string md = io::ReadFileBytes((dir / "report.md").string());
  // AR: est 0 and est 2 are exact, est 1 is lost: 2 of 3 targets.
  EXPECT_NEAR(bc.result.ar, 2.0 / 3.0, 1e-12);
  EXPECT_NE(md.find("| all | 3 | 3 | 0.667 |"), std::string::npos) << md;
}

TEST(BopReport, SameFilesForAnyThreadCount) {
  const BopCase bc;
  TempDir tmp;
  std::vector<fs::path> dirs;
  for (int threads : {1, 3}) {
    BopReportConfig config;
    config.threads = threads;
    dirs.push_back(tmp.path / (threads == 1 ? "one" : "three"));
    BuildBopReport(bc.result, bc.scene.dataset, bc.results, bc.scene.targets, {}, config).Write(dirs.back().string());
  }
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dirs[0])) {
    ++files;
    const std::string name = e.path().filename().string();
    EXPECT_EQ(io::ReadFileBytes(e.path().string()), io::ReadFileBytes((dirs[1] / name).string())) << name;
  }
  EXPECT_EQ(files, std::size_t(std::distance(fs::directory_iterator(dirs[1]), fs::directory_iterator())));
}

TEST(BopReport, PhotosAreTheBackgroundWhenGiven) {
  const BopCase bc;
  const EvalImage& image = bc.scene.dataset.images.at({1, 1});
  PhotoMap photos;
  photos[{1, 1}] = SolidImage(image.K.width, image.K.height, {200, 180, 160});
  EXPECT_EQ(Pixel(OverlayBackground(image, &photos.at({1, 1})), 2, 2), (Rgb{200, 180, 160}));
  const RgbImage wrong_size = SolidImage(10, 10, {0, 0, 0});
  EXPECT_THROW(OverlayBackground(image, &wrong_size), InputError);
  // Colour-mapped depth: nearer is brighter.
  DepthImage depth(3, 1, 0.f);
  depth.at(1, 0) = 500;
  depth.at(2, 0) = 900;
  const RgbImage c = ColorizeDepth(depth);
  EXPECT_EQ(Pixel(c, 0, 0), (Rgb{0, 0, 0}));
  EXPECT_GT(int(Pixel(c, 1, 0)[1]), int(Pixel(c, 2, 0)[1]));
}

// A BOP dataset root on disk with a gray photo, for the loader and the CLI.
void WriteDatasetWithPhoto(const testing::Scene& s, const fs::path& root) {
  const EvalImage& image = s.dataset.images.at({1, 1});
  BopCamera camera;
  camera.K = image.K;
  io::WriteBopCamera((root / "camera.json").string(), camera);
  std::map<int, BopModelInfo> infos;
  fs::create_directories(root / "models");
  for (const auto& [obj_id, object] : s.dataset.objects) {
    infos[obj_id] = object.info;
    io::WritePly(io::BopModelPath(root.string(), obj_id), object.mesh);
  }
  io::WriteModelsInfo((root / "models" / "models_info.json").string(), infos);
  const fs::path scene = io::BopSceneDir(root.string(), "test", 1);
  fs::create_directories(scene / "depth");
  fs::create_directories(scene / "gray");
  BopSceneCamera sc;
  sc.K = image.K;
  io::WriteSceneCamera((scene / "scene_camera.json").string(), {{1, sc}});
  io::WriteSceneGt((scene / "scene_gt.json").string(), {{1, image.gt}});
  io::WriteSceneGtInfo((scene / "scene_gt_info.json").string(), {{1, image.gt_info}});
  io::WriteDepthPng((scene / "depth" / "000001.png").string(), image.depth);
  io::WriteGrayPng((scene / "gray" / "000001.png").string(), GrayImage(image.K.width, image.K.height, 77));
  io::WriteTargets((root / "test_targets_bop19.json").string(), s.targets);
}

TEST(BopReport, LoadsGrayPhotos) {
  const testing::Scene s = testing::MakeScene();
  TempDir tmp;
  WriteDatasetWithPhoto(s, tmp.path);
  const PhotoMap photos = LoadBopPhotos(tmp.path.string(), "test", {{1, 1}, {1, 2}});
  ASSERT_EQ(photos.size(), 1u);  // image 2 has no photo
  EXPECT_EQ(Pixel(photos.at({1, 1}), 5, 5), (Rgb{77, 77, 77}));
}

TEST(BopReport, CliWritesTheReportAndRefusesForeignFolders) {
  REQUIRE_CLI();
  const testing::Scene s = testing::MakeScene();
  TempDir tmp;
  WriteDatasetWithPhoto(s, tmp.path);
  const fs::path csv = tmp.path / "results.csv";
  io::WriteResultsCsv(csv.string(), s.gt_results);
  const fs::path report = tmp.path / "report";
  const std::string base = std::string(BINPICK_CLI_PATH) + " --log-level error eval --dataset " +
                           tmp.path.string() + " --results " + csv.string() + " --report ";
  ASSERT_EQ(std::system((base + report.string() + " > /dev/null").c_str()), 0);
  ExpectSelfContained(report);
  // The gray photo is the overlay's background.
  EXPECT_EQ(Pixel(io::ReadRgbImage((report / "overlay_000001_000001.png").string()), 2, 2), (Rgb{77, 77, 77}));
  // Writing again into the previous report is fine; into a folder of the user's is not (exit 3).
  EXPECT_EQ(std::system((base + report.string() + " > /dev/null").c_str()), 0);
  const fs::path mine = tmp.path / "mine";
  fs::create_directories(mine);
  io::WriteFileAtomic((mine / "thesis.tex").string(), "x");
  const int status = std::system((base + mine.string() + " > /dev/null 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(status), 3);
  EXPECT_EQ(io::ReadFileBytes((mine / "thesis.tex").string()), "x");
  EXPECT_FALSE(fs::exists(mine / "index.html"));
}

// LM-O (one real frame): the ground truth as results draws every target as correct.
TEST(BopReport, LmoGroundTruthIsAllCorrect) {
  const fs::path root = test::SharedDataPath("lmo");
  REQUIRE_SHARED_DATA("lmo/test_targets_bop19.json");
  const auto targets = io::ReadTargets((root / "test_targets_bop19.json").string());
  EvalConfig config;
  config.vsd = config.vsd_fixed = false;  // keeps the test fast; VSD is checked in test_bop_dataset
  const EvalDataset dataset = LoadEvalDataset(root.string(), "test", targets, config);
  std::vector<BopResult> results;
  for (const auto& t : targets)
    for (const auto& g : dataset.images.at({t.scene_id, t.im_id}).gt)
      if (g.obj_id == t.obj_id) results.push_back({t.scene_id, t.im_id, g.obj_id, 1.0, g.T_camera_object, 1.0});
  const EvalResult r = EvaluateBop(dataset, results, targets, config);
  BopReportConfig rc;
  rc.eval = config;
  const auto d = ClassifyDetections(r, dataset, results, targets, rc);
  ASSERT_EQ(d.size(), 8u);
  for (const Detection& x : d) EXPECT_EQ(x.kind, DetectionKind::kCorrect) << x.obj_id;
  const PhotoMap photos = LoadBopPhotos(root.string(), "test", {{targets[0].scene_id, targets[0].im_id}});
  EXPECT_EQ(photos.size(), 1u);
}

}  // namespace
}  // namespace binpick::eval

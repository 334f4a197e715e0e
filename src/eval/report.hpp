#pragma once
// Self-contained evaluation reports: one folder with index.html, report.md and
// the PNG figures both refer to (relative links, no scripts, no network), so
// it opens offline in a browser and renders on any Markdown viewer.
//
//   Report r("binpick eval: lmo");
//   r.Heading("Recall");
//   r.Table({"object", "AR"}, {{"1", "0.71"}});
//   r.Plot("recall_vs_threshold.png", spec, "Recall against the MSSD threshold");
//   r.Write("out/report");   // every file written atomically
//
// Building a report does no I/O; only Write touches the file system.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "core/image.hpp"

namespace binpick::eval {

// One line (or set of bars) of a plot. x and y have the same length.
// Points whose x or y is not finite are skipped (a gap in kLines).
struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
};

// A dashed reference line across the plot (a threshold, a target), drawn in
// dark red with its label. kY: horizontal at y = value; kX: vertical at x = value.
struct PlotReference {
  enum class Axis { kX, kY };
  Axis axis = Axis::kY;
  double value = 0;
  std::string label;
};

struct PlotSpec {
  enum class Kind { kLines, kSteps, kBars };  // kSteps: cumulative curves (002 Figs. 6, 8)
  Kind kind = Kind::kLines;
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  // kBars: one category per x index; labels under the bars (series.x ignored).
  std::vector<std::string> categories;
  // Axis ranges; min == max means "from the data".
  // From the data: x spans the finite x values, y spans the finite y values
  // and 0; both are then widened to whole tick steps. kBars ignores x_min/x_max.
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  int width = 720, height = 420;  // pixels
  std::vector<PlotReference> references;
};

// Drawing conventions of RenderPlot, exposed so that callers and tests can map
// data to pixels. kLines: straight segments between consecutive points with a
// dot at each point. kSteps: a post-step curve (y_i holds from x_i to x_{i+1},
// the last value holds to the right edge), the shape of an empirical CDF.
// kBars: category i centred at pixel PlotFrame::BarCentre(i); series side by
// side within a category (at most 60 px a bar); bar height proportional to y from y = 0.
// Series k is drawn in PlotColor(k); data outside the axis ranges is clipped.
struct PlotFrame {
  int left = 0, top = 0, right = 0, bottom = 0;  // plot area in pixels, inclusive
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  // axis ranges after widening
  std::size_t categories = 0;  // kBars
  double PixelX(double x) const { return left + (x - x_min) / (x_max - x_min) * (right - left); }
  double PixelY(double y) const { return bottom - (y - y_min) / (y_max - y_min) * (bottom - top); }
  double BarCentre(std::size_t i) const {
    return left + (double(i) + 0.5) * double(right - left) / double(categories == 0 ? 1 : categories);
  }
};
PlotFrame ComputePlotFrame(const PlotSpec& spec);  // throws as RenderPlot does
// Fixed palette (RGB, the ten 'tab10' colours), repeating after 10.
std::array<unsigned char, 3> PlotColor(std::size_t series_index);

// Rasterises a plot: axes with ticks and labels, a legend, one colour per
// series (a fixed palette, so the same series order gives the same colours).
// Empty series are allowed (an empty plot with axes). Throws InputError when
// x and y lengths differ or a size is not positive.
RgbImage RenderPlot(const PlotSpec& spec);

class Report {
 public:
  explicit Report(std::string title);

  void Heading(const std::string& text, int level = 2);
  void Paragraph(const std::string& text);  // plain text, escaped for HTML
  void Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  // An image shown in the report, stored as DIR/file_name (a plain file name
  // ending in .png, no directories).
  void Figure(const std::string& file_name, const RgbImage& image, const std::string& caption);
  void Plot(const std::string& file_name, const PlotSpec& spec, const std::string& caption);

  // Writes DIR/index.html, DIR/report.md and every figure, creating DIR.
  // Each file is written atomically. Throws InputError naming the path when
  // DIR cannot be created or a file name is invalid or used twice.
  // Also throws (before writing anything) when DIR is not writable as a
  // report folder (see CheckReportDir). When DIR holds a previous report,
  // its PNGs that this report does not write are removed, so the folder
  // holds exactly this report.
  void Write(const std::string& dir) const;

  // The page as written (for tests and for callers that embed it).
  std::string Html() const;
  std::string Markdown() const;

  const std::string& title() const { return title_; }

 private:
  struct Block {
    enum class Kind { kHeading, kParagraph, kTable, kFigure } kind;
    int level = 2;
    std::string text;  // heading / paragraph / caption
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
    std::string file_name;
    RgbImage image;
  };
  std::string title_;
  std::vector<Block> blocks_;
};

// What a folder holds with respect to Report::Write.
enum class ReportDirState {
  kAbsent,          // does not exist: Write creates it
  kEmpty,           // an empty folder
  kPreviousReport,  // index.html written by Report::Write, and nothing but
                    // index.html, report.md, *.png and stale *.tmp-* files
  kForeign,         // anything else: a file, or a folder with other content
};
ReportDirState InspectReportDir(const std::string& dir);
// Throws InputError naming `dir` unless it is absent, empty or a previous
// report: nothing the user owns is overwritten. Call it before long work.
void CheckReportDir(const std::string& dir);

// Text escaping used by Report (exposed for tests and for callers that write
// their own pages): & < > " ' for HTML; Markdown backslash-escapes
// \ ` * _ [ ] < > # | and turns newlines into spaces.
std::string EscapeHtml(const std::string& text);
std::string EscapeMarkdown(const std::string& text);

}  // namespace binpick::eval

// RenderPlot: line, step and bar plots rasterised with OpenCV's drawing
// functions into an RGB image (no plotting library is packaged for this
// machine). Pure: no I/O. The drawing is deterministic (fixed fonts, fixed
// palette, no time or locale dependence), so the same spec gives the same pixels.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "eval/report.hpp"

namespace binpick::eval {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTitleScale = 0.55, kLabelScale = 0.45, kTickScale = 0.4;
constexpr int kSubPixelBits = 4;  // cv::line "shift": coordinates in 1/16 pixel
const cv::Scalar kBlack(0, 0, 0), kGrid(228, 228, 228), kReference(170, 20, 20);

cv::Scalar ToScalar(const std::array<unsigned char, 3>& rgb) { return cv::Scalar(rgb[0], rgb[1], rgb[2]); }

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `n` ticks over `range`.
double NiceStep(double range, int n) {
  const double raw = range / std::max(1, n);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw * (1 - 1e-9)) return m * p;
  return 10 * p;
}

std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

int TextWidth(const std::string& text, double scale) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, 1, &baseline).width;
}

void Text(cv::Mat& img, const std::string& text, cv::Point at, double scale, const cv::Scalar& colour = kBlack) {
  cv::putText(img, text, at, kFont, scale, colour, 1, cv::LINE_AA);
}

// Text on a white box, readable over curves and grid lines.
void BoxedText(cv::Mat& img, const std::string& text, cv::Point at, double scale, const cv::Scalar& colour) {
  if (text.empty()) return;
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  cv::rectangle(img, {at.x - 2, at.y - size.height - 2}, {at.x + size.width + 2, at.y + baseline}, cv::Scalar(255, 255, 255),
                cv::FILLED);
  Text(img, text, at, scale, colour);
}

// Black text rotated 90 degrees counter-clockwise (reading upwards), its
// left end (after rotation: bottom end) centred vertically at `centre_y`.
void TextUp(cv::Mat& img, const std::string& text, int x, int centre_y, double scale) {
  if (text.empty()) return;
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  cv::Mat patch(size.height + baseline + 4, size.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(patch, text, {2, size.height + 2}, kFont, scale, kBlack, 1, cv::LINE_AA);
  cv::Mat up;
  cv::rotate(patch, up, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect dst = cv::Rect(x, centre_y - up.rows / 2, up.cols, up.rows) & cv::Rect(0, 0, img.cols, img.rows);
  if (dst.area() == 0) return;
  const cv::Rect src(dst.x - x, dst.y - (centre_y - up.rows / 2), dst.width, dst.height);
  cv::Mat target = img(dst);
  cv::min(target, up(src), target);  // dark text over the white margin
}

// Liang-Barsky: clips the segment a-b to the rectangle [x0, x1] x [y0, y1]
// (doubles, so that far-away data never overflows int pixel coordinates).
bool ClipSegment(double& ax, double& ay, double& bx, double& by, double x0, double y0, double x1, double y1) {
  double t0 = 0, t1 = 1;
  const double dx = bx - ax, dy = by - ay;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {ax - x0, x1 - ax, ay - y0, y1 - ay};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0) t0 = std::max(t0, t);
    else t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  const double nax = ax + t0 * dx, nay = ay + t0 * dy;
  bx = ax + t1 * dx;
  by = ay + t1 * dy;
  ax = nax;
  ay = nay;
  return true;
}

cv::Point SubPixel(double x, double y) {
  return {int(std::lround(x * (1 << kSubPixelBits))), int(std::lround(y * (1 << kSubPixelBits)))};
}

// A segment in image pixels, clipped to the plot area of `f`.
void Segment(cv::Mat& img, const PlotFrame& f, double ax, double ay, double bx, double by, const cv::Scalar& c,
             int thickness) {
  if (!ClipSegment(ax, ay, bx, by, f.left, f.top, f.right, f.bottom)) return;
  cv::line(img, SubPixel(ax, ay), SubPixel(bx, by), c, thickness, cv::LINE_AA, kSubPixelBits);
}

void DashedSegment(cv::Mat& img, const PlotFrame& f, double ax, double ay, double bx, double by, const cv::Scalar& c) {
  const double length = std::hypot(bx - ax, by - ay);
  constexpr double kOn = 8, kPeriod = 13;
  for (double s = 0; s < length; s += kPeriod) {
    const double e = std::min(length, s + kOn);
    Segment(img, f, ax + (bx - ax) * s / length, ay + (by - ay) * s / length, ax + (bx - ax) * e / length,
            ay + (by - ay) * e / length, c, 1);
  }
}

bool Finite(double x, double y) { return std::isfinite(x) && std::isfinite(y); }

// Data range of one axis; `include_zero` for y.
void DataRange(const PlotSpec& spec, bool y_axis, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (const PlotSeries& s : spec.series)
    for (std::size_t i = 0; i < s.y.size(); ++i) {
      const double x = spec.kind == PlotSpec::Kind::kBars ? 0.0 : s.x[i];
      if (!Finite(x, s.y[i])) continue;
      const double v = y_axis ? s.y[i] : x;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  for (const PlotReference& r : spec.references)
    if ((r.axis == PlotReference::Axis::kY) == y_axis && std::isfinite(r.value)) {
      lo = std::min(lo, r.value);
      hi = std::max(hi, r.value);
    }
  if (y_axis) {
    lo = std::min(lo, 0.0);
    hi = std::max(hi, 0.0);
    if (hi > 0) hi *= 1.05;  // headroom above the highest point
  }
  if (!std::isfinite(lo)) lo = 0, hi = 1;
  constexpr double kMaxMagnitude = 1e300;  // keeps hi - lo finite
  lo = std::clamp(lo, -kMaxMagnitude, kMaxMagnitude);
  hi = std::clamp(hi, -kMaxMagnitude, kMaxMagnitude);
  if (hi <= lo) {
    const double pad = lo == 0 ? 1.0 : std::abs(lo) * 0.5;
    lo -= pad;
    hi += pad;
  }
}

// Axis range (explicit or widened to whole ticks) and the tick step.
void AxisRange(double spec_min, double spec_max, double data_lo, double data_hi, int ticks, double& lo, double& hi,
               double& step) {
  if (spec_min != spec_max) {
    lo = std::min(spec_min, spec_max);
    hi = std::max(spec_min, spec_max);
    step = NiceStep(hi - lo, ticks);
    return;
  }
  step = NiceStep(data_hi - data_lo, ticks);
  lo = std::floor(data_lo / step + 1e-9) * step;
  hi = std::ceil(data_hi / step - 1e-9) * step;
  if (hi <= lo) hi = lo + step;
}

bool HasLegend(const PlotSpec& spec) {
  return std::any_of(spec.series.begin(), spec.series.end(), [](const PlotSeries& s) { return !s.label.empty(); });
}

int LegendWidth(const PlotSpec& spec) {
  int w = 0;
  for (const PlotSeries& s : spec.series) w = std::max(w, TextWidth(s.label, kLabelScale));
  return w + 40;
}

// Category labels are drawn upright when they fit their slot, else rotated.
bool RotatedCategories(const PlotSpec& spec, double slot_px) {
  for (const std::string& c : spec.categories)
    if (TextWidth(c, kTickScale) > slot_px - 4) return true;
  return false;
}

int MaxCategoryWidth(const PlotSpec& spec) {
  int w = 0;
  for (const std::string& c : spec.categories) w = std::max(w, TextWidth(c, kTickScale));
  return w;
}

std::size_t CategoryCount(const PlotSpec& spec) {
  std::size_t n = spec.categories.size();
  for (const PlotSeries& s : spec.series) n = std::max(n, s.y.size());
  return n;
}

void CheckSpec(const PlotSpec& spec) {
  const std::string where = "plot '" + spec.title + "'";
  constexpr int kMaxSide = 8192;
  if (spec.width <= 0 || spec.height <= 0 || spec.width > kMaxSide || spec.height > kMaxSide)
    throw InputError(where, "size must be positive and at most " + std::to_string(kMaxSide) + " pixels a side, got " +
                                std::to_string(spec.width) + "x" + std::to_string(spec.height));
  for (const PlotSeries& s : spec.series) {
    if (spec.kind == PlotSpec::Kind::kBars) {
      if (!spec.categories.empty() && s.y.size() > spec.categories.size())
        throw InputError(where, "series '" + s.label + "' has " + std::to_string(s.y.size()) + " bars but there are " +
                                    std::to_string(spec.categories.size()) + " categories");
    } else if (s.x.size() != s.y.size()) {
      throw InputError(where, "series '" + s.label + "' has " + std::to_string(s.x.size()) + " x values but " +
                                  std::to_string(s.y.size()) + " y values");
    }
  }
  if (!std::isfinite(spec.x_min) || !std::isfinite(spec.x_max) || !std::isfinite(spec.y_min) ||
      !std::isfinite(spec.y_max))
    throw InputError(where, "axis ranges must be finite numbers");
}

constexpr int kXTicks = 8, kYTicks = 6;

// The tick values in [lo, hi]: whole multiples of step, at most 64 of them
// (an integer count, so that huge offsets with tiny steps cannot loop forever).
std::vector<double> TickValues(double lo, double hi, double step) {
  std::vector<double> out;
  if (!(step > 0) || !std::isfinite(step) || !std::isfinite(lo) || !std::isfinite(hi)) return out;
  const double first = std::ceil(lo / step - 1e-9);
  for (int i = 0; i < 64; ++i) {
    const double v = (first + i) * step;
    if (v > hi + 1e-9 * step) break;
    out.push_back(v);
  }
  return out;
}

struct Ticks {
  double x_step = 1, y_step = 1;
};

PlotFrame Frame(const PlotSpec& spec, Ticks* ticks) {
  CheckSpec(spec);
  PlotFrame f;
  const bool bars = spec.kind == PlotSpec::Kind::kBars;
  double lo = 0, hi = 1;
  Ticks t;
  if (bars) {
    f.categories = CategoryCount(spec);
    f.x_min = 0;
    f.x_max = double(std::max<std::size_t>(f.categories, 1));
  } else {
    DataRange(spec, false, lo, hi);
    AxisRange(spec.x_min, spec.x_max, lo, hi, kXTicks, f.x_min, f.x_max, t.x_step);
  }
  DataRange(spec, true, lo, hi);
  AxisRange(spec.y_min, spec.y_max, lo, hi, kYTicks, f.y_min, f.y_max, t.y_step);

  int y_tick_width = 0;
  for (double y : TickValues(f.y_min, f.y_max, t.y_step))
    y_tick_width = std::max(y_tick_width, TextWidth(FormatNumber(y), kTickScale));
  f.left = 12 + (spec.y_label.empty() ? 0 : 20) + y_tick_width + 8;
  f.top = spec.title.empty() ? 15 : 42;
  f.right = spec.width - 1 - 15 - (HasLegend(spec) ? LegendWidth(spec) : 0);
  int bottom_margin = 28 + (spec.x_label.empty() ? 0 : 22);
  if (bars && f.categories > 0) {
    const double slot = double(f.right - f.left) / double(f.categories);
    if (RotatedCategories(spec, slot)) bottom_margin = 16 + MaxCategoryWidth(spec) + (spec.x_label.empty() ? 0 : 22);
  }
  f.bottom = spec.height - 1 - bottom_margin;
  // Tiny images still get a (degenerate but valid) frame.
  f.right = std::max(f.right, f.left + 1);
  f.bottom = std::max(f.bottom, f.top + 1);
  if (ticks) *ticks = t;
  return f;
}

void DrawAxes(cv::Mat& img, const PlotSpec& spec, const PlotFrame& f, const Ticks& t) {
  const bool bars = spec.kind == PlotSpec::Kind::kBars;
  for (double y : TickValues(f.y_min, f.y_max, t.y_step)) {
    const int py = int(std::lround(f.PixelY(y)));
    cv::line(img, {f.left, py}, {f.right, py}, kGrid, 1);
    const std::string label = FormatNumber(y);
    Text(img, label, {f.left - 6 - TextWidth(label, kTickScale), py + 4}, kTickScale);
  }
  if (bars) {
    const double slot = double(f.right - f.left) / double(std::max<std::size_t>(f.categories, 1));
    const bool rotated = RotatedCategories(spec, slot);
    for (std::size_t i = 0; i < spec.categories.size(); ++i) {
      const int cx = int(std::lround(f.BarCentre(i)));
      if (rotated) {
        // Reading upwards, ending just below the axis.
        const int w = TextWidth(spec.categories[i], kTickScale);
        TextUp(img, spec.categories[i], cx - 8, f.bottom + 8 + w / 2, kTickScale);
      } else {
        Text(img, spec.categories[i], {cx - TextWidth(spec.categories[i], kTickScale) / 2, f.bottom + 18},
             kTickScale);
      }
    }
  } else {
    for (double x : TickValues(f.x_min, f.x_max, t.x_step)) {
      const int px = int(std::lround(f.PixelX(x)));
      cv::line(img, {px, f.top}, {px, f.bottom}, kGrid, 1);
      const std::string label = FormatNumber(x);
      Text(img, label, {px - TextWidth(label, kTickScale) / 2, f.bottom + 18}, kTickScale);
    }
  }
  cv::rectangle(img, {f.left, f.top}, {f.right, f.bottom}, kBlack, 1);
  if (!spec.title.empty()) Text(img, spec.title, {f.left, 27}, kTitleScale);
  if (!spec.x_label.empty())
    Text(img, spec.x_label, {(f.left + f.right) / 2 - TextWidth(spec.x_label, kLabelScale) / 2, spec.height - 12},
         kLabelScale);
  TextUp(img, spec.y_label, 6, (f.top + f.bottom) / 2, kLabelScale);
}

void DrawLines(cv::Mat& img, const PlotSpec& spec, const PlotFrame& f) {
  const bool steps = spec.kind == PlotSpec::Kind::kSteps;
  for (std::size_t k = 0; k < spec.series.size(); ++k) {
    const PlotSeries& s = spec.series[k];
    const cv::Scalar c = ToScalar(PlotColor(k));
    bool have_prev = false;
    double px = 0, py = 0;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!Finite(s.x[i], s.y[i])) {
        have_prev = steps && have_prev;  // steps bridge gaps, lines break
        continue;
      }
      const double x = f.PixelX(s.x[i]), y = f.PixelY(s.y[i]);
      if (have_prev) {
        if (steps) {
          Segment(img, f, px, py, x, py, c, 2);
          Segment(img, f, x, py, x, y, c, 2);
        } else {
          Segment(img, f, px, py, x, y, c, 2);
        }
      }
      if (!steps && x >= f.left && x <= f.right && y >= f.top && y <= f.bottom)
        cv::circle(img, SubPixel(x, y), 3 << kSubPixelBits, c, cv::FILLED, cv::LINE_AA, kSubPixelBits);
      have_prev = true;
      px = x;
      py = y;
    }
    if (steps && have_prev) Segment(img, f, px, py, f.right, py, c, 2);
  }
}

void DrawBars(cv::Mat& img, const PlotSpec& spec, const PlotFrame& f) {
  if (f.categories == 0 || spec.series.empty()) return;
  const double slot = double(f.right - f.left) / double(f.categories);
  constexpr double kMaxBarPx = 60;  // a lone bar should not fill the whole plot
  const double bar = std::min(kMaxBarPx, 0.8 * slot / double(spec.series.size()));
  const double group = bar * double(spec.series.size());
  std::size_t total_bars = 0;
  for (const PlotSeries& s : spec.series) total_bars += s.y.size();
  const double base = std::clamp(f.PixelY(0.0), double(f.top), double(f.bottom));
  for (std::size_t k = 0; k < spec.series.size(); ++k) {
    const PlotSeries& s = spec.series[k];
    const cv::Scalar c = ToScalar(PlotColor(k));
    for (std::size_t i = 0; i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      const double x0 = f.BarCentre(i) - 0.5 * group + double(k) * bar;
      const double top = std::clamp(f.PixelY(s.y[i]), double(f.top), double(f.bottom));
      const int u0 = int(std::lround(x0)), u1 = std::max(u0, int(std::lround(x0 + bar)) - 1);
      const int v0 = int(std::lround(std::min(top, base))), v1 = int(std::lround(std::max(top, base)));
      cv::rectangle(img, {u0, v0}, {u1, v1}, c, cv::FILLED);
      if (total_bars <= 16) {
        const std::string label = FormatNumber(std::round(s.y[i] * 1000) / 1000);
        const int ty = s.y[i] >= 0 ? std::max(f.top + 12, v0 - 4) : std::min(f.bottom - 4, v1 + 14);
        Text(img, label, {(u0 + u1) / 2 - TextWidth(label, kTickScale) / 2, ty}, kTickScale);
      }
    }
  }
}

void DrawReferences(cv::Mat& img, const PlotSpec& spec, const PlotFrame& f) {
  for (const PlotReference& r : spec.references) {
    if (!std::isfinite(r.value)) continue;
    if (r.axis == PlotReference::Axis::kY) {
      const double y = std::round(f.PixelY(r.value));  // snapped: a crisp 1 px dash
      if (y < f.top || y > f.bottom) continue;
      DashedSegment(img, f, f.left, y, f.right, y, kReference);
      BoxedText(img, r.label, {f.right - 6 - TextWidth(r.label, kTickScale), int(std::lround(y)) - 5}, kTickScale,
                kReference);
    } else {
      if (spec.kind == PlotSpec::Kind::kBars) continue;
      const double x = std::round(f.PixelX(r.value));
      if (x < f.left || x > f.right) continue;
      DashedSegment(img, f, x, f.top, x, f.bottom, kReference);
      BoxedText(img, r.label, {int(std::lround(x)) + 4, f.top + 30}, kTickScale, kReference);
    }
  }
}

void DrawLegend(cv::Mat& img, const PlotSpec& spec, const PlotFrame& f) {
  if (!HasLegend(spec)) return;
  const int x = f.right + 12;
  int y = f.top + 12;
  for (std::size_t k = 0; k < spec.series.size(); ++k) {
    if (spec.series[k].label.empty()) continue;
    const cv::Scalar c = ToScalar(PlotColor(k));
    if (spec.kind == PlotSpec::Kind::kBars) cv::rectangle(img, {x, y - 9}, {x + 20, y - 1}, c, cv::FILLED);
    else cv::line(img, {x, y - 5}, {x + 20, y - 5}, c, 2, cv::LINE_AA);
    Text(img, spec.series[k].label, {x + 26, y}, kLabelScale);
    y += 18;
  }
}

}  // namespace

std::array<unsigned char, 3> PlotColor(std::size_t series_index) {
  static constexpr std::array<std::array<unsigned char, 3>, 10> kPalette{{{31, 119, 180},
                                                                         {255, 127, 14},
                                                                         {44, 160, 44},
                                                                         {214, 39, 40},
                                                                         {148, 103, 189},
                                                                         {140, 86, 75},
                                                                         {227, 119, 194},
                                                                         {110, 110, 110},
                                                                         {188, 189, 34},
                                                                         {23, 190, 207}}};
  return kPalette[series_index % kPalette.size()];
}

PlotFrame ComputePlotFrame(const PlotSpec& spec) { return Frame(spec, nullptr); }

RgbImage RenderPlot(const PlotSpec& spec) {
  Ticks ticks;
  const PlotFrame f = Frame(spec, &ticks);
  // Channels are R, G, B in this Mat (every colour here is given as RGB).
  cv::Mat img(spec.height, spec.width, CV_8UC3, cv::Scalar(255, 255, 255));
  DrawAxes(img, spec, f, ticks);
  if (spec.kind == PlotSpec::Kind::kBars) DrawBars(img, spec, f);
  else DrawLines(img, spec, f);
  DrawReferences(img, spec, f);
  cv::rectangle(img, {f.left, f.top}, {f.right, f.bottom}, kBlack, 1);
  DrawLegend(img, spec, f);

  RgbImage out;
  out.width = spec.width;
  out.height = spec.height;
  out.data.assign(img.data, img.data + std::size_t(spec.width) * std::size_t(spec.height) * 3);
  return out;
}

}  // namespace binpick::eval

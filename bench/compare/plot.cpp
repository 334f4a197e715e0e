#include "plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"

namespace binpick::bench {
namespace {

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `n` ticks.
double NiceStep(double range, int n) {
  const double raw = range / std::max(1, n);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

std::string FormatTick(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

const cv::Scalar kColors[] = {{200, 80, 30}, {40, 40, 210}, {30, 150, 30}, {160, 40, 160}, {20, 140, 200}, {90, 90, 90}};

}  // namespace

void WriteLinePlot(const PlotSpec& spec, const std::string& path) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y1 = 0;
  for (const PlotSeries& s : spec.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y1 = std::max(y1, s.y[i]);
    }
  if (spec.reference_y > 0) y1 = std::max(y1, spec.reference_y);
  if (!std::isfinite(x0)) x0 = 0, x1 = 1;
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= 0) y1 = 1;
  const double x_step = NiceStep(x1 - x0, 8), y_step = NiceStep(y1, 6);
  x0 = std::floor(x0 / x_step) * x_step;
  x1 = std::ceil(x1 / x_step) * x_step;
  y1 = std::ceil(y1 * 1.05 / y_step) * y_step;

  cv::Mat img(spec.height, spec.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 80, right = 30, top = 50, bottom = 70;
  const int pw = spec.width - left - right, ph = spec.height - top - bottom;
  auto px = [&](double x) { return left + int(std::lround((x - x0) / (x1 - x0) * pw)); };
  auto py = [&](double y) { return top + ph - int(std::lround(y / y1 * ph)); };
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  for (double x = x0; x <= x1 + 1e-9 * x_step; x += x_step) {
    cv::line(img, {px(x), top}, {px(x), top + ph}, {230, 230, 230}, 1);
    cv::putText(img, FormatTick(x), {px(x) - 12, top + ph + 20}, font, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  }
  for (double y = 0; y <= y1 + 1e-9 * y_step; y += y_step) {
    cv::line(img, {left, py(y)}, {left + pw, py(y)}, {230, 230, 230}, 1);
    cv::putText(img, FormatTick(y), {8, py(y) + 5}, font, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  }
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, {0, 0, 0}, 1);
  cv::putText(img, spec.title, {left, 30}, font, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, spec.x_label, {left + pw / 2 - 60, spec.height - 20}, font, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, spec.y_label, {8, top - 10}, font, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  if (spec.reference_y > 0) {
    const int y = py(spec.reference_y);
    for (int x = left; x < left + pw; x += 12) cv::line(img, {x, y}, {std::min(x + 6, left + pw), y}, {0, 0, 160}, 1);
    cv::putText(img, spec.reference_label, {left + pw - 220, y - 6}, font, 0.45, {0, 0, 160}, 1, cv::LINE_AA);
  }
  int legend_y = top + 20;
  for (std::size_t k = 0; k < spec.series.size(); ++k) {
    const PlotSeries& s = spec.series[k];
    const cv::Scalar c = kColors[k % std::size(kColors)];
    cv::Point prev{-1, -1};
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      const cv::Point p{px(s.x[i]), py(s.y[i])};
      if (prev.x >= 0) cv::line(img, prev, p, c, 2, cv::LINE_AA);
      cv::circle(img, p, 4, c, cv::FILLED, cv::LINE_AA);
      prev = p;
    }
    cv::line(img, {left + 15, legend_y - 4}, {left + 40, legend_y - 4}, c, 2, cv::LINE_AA);
    cv::putText(img, s.label, {left + 48, legend_y}, font, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    legend_y += 20;
  }
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw InputError(path, "cannot write the PNG plot (is the folder writable?)");
}

}  // namespace binpick::bench

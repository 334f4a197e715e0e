#pragma once
// Line plots written as PNG: a thin adapter over eval::RenderPlot (the one
// plot renderer of the project) that keeps the benchmark's original API.
// Adapter ring: writes a file.
#include <string>
#include <vector>

namespace binpick::bench {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;  // same size; NaN y values are skipped
};

struct PlotSpec {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  // A horizontal reference line (e.g. a latency target); drawn when > 0.
  double reference_y = 0;
  std::string reference_label;
  int width = 900, height = 560;
};

// Writes the plot to `path` (PNG, atomically). Throws InputError when it
// cannot be written or a series has x and y of different lengths.
void WriteLinePlot(const PlotSpec& spec, const std::string& path);

}  // namespace binpick::bench

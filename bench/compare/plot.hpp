#pragma once
// Line plots written as PNG with OpenCV's drawing functions (no plotting
// library is packaged for this machine's Python). Adapter ring: writes a file.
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

// Writes the plot to `path` (PNG). Throws InputError when it cannot be written.
void WriteLinePlot(const PlotSpec& spec, const std::string& path);

}  // namespace binpick::bench

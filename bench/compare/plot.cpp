#include "plot.hpp"

#include "eval/report.hpp"
#include "io/image_io.hpp"

namespace binpick::bench {

void WriteLinePlot(const PlotSpec& spec, const std::string& path) {
  eval::PlotSpec p;
  p.kind = eval::PlotSpec::Kind::kLines;
  p.title = spec.title;
  p.x_label = spec.x_label;
  p.y_label = spec.y_label;
  p.width = spec.width;
  p.height = spec.height;
  for (const PlotSeries& s : spec.series) p.series.push_back({s.label, s.x, s.y});
  if (spec.reference_y > 0)
    p.references.push_back({eval::PlotReference::Axis::kY, spec.reference_y, spec.reference_label});
  io::WriteRgbPng(path, eval::RenderPlot(p));
}

}  // namespace binpick::bench

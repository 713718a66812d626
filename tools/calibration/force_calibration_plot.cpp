#include "tools/calibration/force_calibration_plot.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "core/plot/time_series_plot.hpp"
#include "tools/calibration/text_format.hpp"

namespace cubexr::tools::calibration {

cv::Mat render_force_calibration(const std::vector<ForcePlotChannel>& channels) {
  std::vector<plot::Panel> panels;
  for (const ForcePlotChannel& c : channels) {
    // The mean log resistance at each load: the x values of a series must ascend.
    std::map<double, std::pair<double, int>> by_load;
    for (const force::FsrCalibrationPoint& p : c.points) {
      if (!(p.force_n > 0.0) || !(p.resistance_ohm > 0.0) || !std::isfinite(p.resistance_ohm)) {
        continue;
      }
      auto& [sum, count] = by_load[std::log10(p.force_n)];
      sum += std::log10(p.resistance_ohm);
      ++count;
    }
    plot::Series measured{"measured", {}, {}, plot::kBlue, false};
    for (const auto& [log_f, sum_count] : by_load) {
      measured.t_s.push_back(log_f);
      measured.value.push_back(sum_count.first / sum_count.second);
    }
    plot::Series fitted{formatted("fit R = %.0f Ohm F^-%.3f", c.fit.k_ohm, c.fit.exponent),
                        {},
                        {},
                        plot::kOrange,
                        true};
    if (!measured.t_s.empty()) {
      const force::FsrCalibration model(c.fit);
      for (const double log_f : {measured.t_s.front(), measured.t_s.back()}) {
        fitted.t_s.push_back(log_f);
        fitted.value.push_back(std::log10(model.resistance_ohm(std::pow(10.0, log_f))));
      }
    }
    panels.push_back(plot::Panel{
        formatted("channel %d", c.channel), "log10 R [Ohm]", {fitted, measured}, std::nullopt});
  }
  plot::TimeSeriesPlotParams params;
  params.width_px = 800;
  params.panel_height_px = 220;
  params.title = "force calibration: resistance vs load (log-log)";
  params.time_label = "log10 load [N]";
  return plot::render_time_series(panels, params);
}

}  // namespace cubexr::tools::calibration

// A small SVG writer for `vmfer report`: line charts with bands, legends and
// ticked axes, and a 2-D path chart for the shooting task's actions. Every
// text is escaped, so the output is well-formed XML whatever the names.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vmfer::host::svg {

/// Escapes text for XML (element text and attribute values): & < > " ' as
/// entities; control characters and bytes that are not UTF-8 become '?'.
std::string escape(std::string_view text);

/// "nice" tick positions covering [lo, hi] (steps of 1, 2 or 5 x 10^k).
std::vector<double> ticks(double lo, double hi, int target = 5);

/// Labels of evenly spaced ticks: as many decimals as the step needs, and a
/// k or M suffix on every label when the values are large.
std::vector<std::string> tick_labels(const std::vector<double> &ticks);

struct Series {
  std::string label, color;
  bool dashed = false;
  std::vector<double> x, y;    ///< the line (NaN breaks it)
  std::vector<double> lo, hi;  ///< the band around it, or empty for none
};

struct Panel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  bool fixed_y = false;  ///< use [y_min, y_max] instead of the data's range
  double y_min = 0, y_max = 1;
  std::string empty = "no data";  ///< shown when no series has a point
};

struct LegendEntry {
  std::string label, color;
  bool dashed = false;
};

/// Panels side by side under a title and a note line, the legend below.
/// Lines are <path class="curve">, bands <path class="band">.
std::string line_chart(const std::string &title, const std::string &note,
                       const std::vector<Panel> &panels,
                       const std::vector<LegendEntry> &legend);

struct ActionPath {
  std::string color;
  std::vector<std::pair<double, double>> path;  ///< <path class="action-path">
  std::vector<std::pair<double, double>>
      dots;  ///< <circle class="train-action">
};

/// The square [-bound, bound]^2 with the paths, their start and end marked,
/// and every target drawn as <g class="target">.
std::string action_chart(const std::string &title, const std::string &note,
                         double bound,
                         const std::vector<std::pair<double, double>> &targets,
                         const std::vector<ActionPath> &paths,
                         const std::vector<LegendEntry> &legend);

}  // namespace vmfer::host::svg

#include "report/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>

namespace vmfer::host::svg {

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", std::fabs(v) < 5e-3 ? 0.0 : v);
  return buf;
}

std::string fmt(const char *f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

/// The length of a UTF-8 sequence starting at s[i] that is valid, or 0.
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto c = static_cast<unsigned char>(s[i]);
  std::size_t n;
  uint32_t cp;
  if (c < 0x80) return 1;
  if ((c & 0xE0) == 0xC0) {
    n = 2;
    cp = c & 0x1F;
  } else if ((c & 0xF0) == 0xE0) {
    n = 3;
    cp = c & 0x0F;
  } else if ((c & 0xF8) == 0xF0) {
    n = 4;
    cp = c & 0x07;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    const auto d = static_cast<unsigned char>(s[i + k]);
    if ((d & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (d & 0x3F);
  }
  // Overlong forms, surrogates, beyond U+10FFFF, and the non-characters
  // U+FFFE/U+FFFF, none of which XML allows.
  static const uint32_t min_for[5] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < min_for[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF) ||
      cp == 0xFFFE || cp == 0xFFFF)
    return 0;
  return n;
}

/// Text width estimate (no font metrics): ~0.6 em per character.
double text_width(const std::string &s, double size) {
  std::size_t chars = 0;
  for (unsigned char c : s)
    if ((c & 0xC0) != 0x80) ++chars;
  return 0.6 * size * double(chars);
}

/// Words of text in lines of at most width pixels (12 px font).
std::vector<std::string> wrap(const std::string &text, double width) {
  std::vector<std::string> lines;
  std::string line, word;
  std::istringstream in(text);
  while (in >> word) {
    const std::string next = line.empty() ? word : line + " " + word;
    if (!line.empty() && text_width(next, 12) > width) {
      lines.push_back(line);
      line = word;
    } else {
      line = next;
    }
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

struct Range {
  double lo, hi;
  std::vector<double> ticks;
  double map(double v, double a, double b) const {
    return a + (v - lo) / (hi - lo) * (b - a);
  }
};

Range make_range(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (hi - lo <= std::fabs(hi) * 1e-12) {
    const double pad = lo == 0 ? 1 : std::fabs(lo) * 0.1;
    lo -= pad;
    hi += pad;
  }
  Range r;
  r.ticks = ticks(lo, hi, target);
  r.lo = std::min(lo, r.ticks.front());
  r.hi = std::max(hi, r.ticks.back());
  return r;
}

class Doc {
 public:
  Doc(double w, double h) : w_(w), h_(h) {}
  void add(const std::string &element) {
    body_ += element;
    body_ += '\n';
  }
  void text(double x, double y, const std::string &s, const std::string &attrs,
            double size = 12) {
    add("<text x=\"" + num(x) + "\" y=\"" + num(y) + "\" font-size=\"" +
        num(size) + "\"" + (attrs.empty() ? "" : " " + attrs) + ">" +
        escape(s) + "</text>");
  }
  void line(double x1, double y1, double x2, double y2,
            const std::string &attrs) {
    add("<line x1=\"" + num(x1) + "\" y1=\"" + num(y1) + "\" x2=\"" + num(x2) +
        "\" y2=\"" + num(y2) + "\" " + attrs + "/>");
  }
  std::string str() const {
    return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
           "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
           num(w_) + "\" height=\"" + num(h_) + "\" viewBox=\"0 0 " + num(w_) +
           " " + num(h_) +
           "\" font-family=\"sans-serif\">\n"
           "<rect x=\"0\" y=\"0\" width=\"" +
           num(w_) + "\" height=\"" + num(h_) + "\" fill=\"white\"/>\n" +
           body_ + "</svg>\n";
  }

 private:
  double w_, h_;
  std::string body_;
};

/// The title and the note lines; returns the y below them.
double header(Doc &doc, const std::string &title,
              const std::vector<std::string> &note) {
  doc.text(20, 26, title, "font-weight=\"bold\"", 16);
  double y = 46;
  for (const std::string &line : note) {
    doc.text(20, y, line, "fill=\"#555\"", 12);
    y += 16;
  }
  return y;
}

const char *kGrid = "stroke=\"#e4e4e4\" stroke-width=\"1\"";
const char *kAxis = "stroke=\"#333\" stroke-width=\"1\"";
const char *kMiddle = "text-anchor=\"middle\"";
const char *kEnd = "text-anchor=\"end\"";

std::string stroke(const std::string &color, bool dashed) {
  return "stroke=\"" + escape(color) + "\" stroke-width=\"1.8\"" +
         (dashed ? " stroke-dasharray=\"6 4\"" : "");
}

/// Axes of a plot area: grid, ticks with labels, frame, axis titles.
void draw_axes(Doc &doc, const Range &xr, const Range &yr, double x0, double y0,
               double x1, double y1, const std::string &x_label,
               const std::string &y_label, double y_label_x) {
  const std::vector<std::string> xl = tick_labels(xr.ticks),
                                 yl = tick_labels(yr.ticks);
  for (std::size_t i = 0; i < xr.ticks.size(); ++i) {
    const double x = xr.map(xr.ticks[i], x0, x1);
    doc.line(x, y0, x, y1, kGrid);
    doc.line(x, y1, x, y1 + 4, kAxis);
    doc.text(x, y1 + 17, xl[i], kMiddle, 11);
  }
  for (std::size_t i = 0; i < yr.ticks.size(); ++i) {
    const double y = yr.map(yr.ticks[i], y1, y0);
    doc.line(x0, y, x1, y, kGrid);
    doc.line(x0 - 4, y, x0, y, kAxis);
    doc.text(x0 - 7, y + 4, yl[i], kEnd, 11);
  }
  doc.add("<rect x=\"" + num(x0) + "\" y=\"" + num(y0) + "\" width=\"" +
          num(x1 - x0) + "\" height=\"" + num(y1 - y0) + "\" fill=\"none\" " +
          kAxis + "/>");
  doc.text((x0 + x1) / 2, y1 + 36, x_label, kMiddle, 12);
  const double ym = (y0 + y1) / 2;
  doc.text(y_label_x, ym, y_label,
           std::string(kMiddle) + " transform=\"rotate(-90 " + num(y_label_x) +
               " " + num(ym) + ")\"",
           12);
}

double draw_legend(Doc &doc, const std::vector<LegendEntry> &legend, double x,
                   double y) {
  for (const LegendEntry &e : legend) {
    doc.line(x, y - 4, x + 28, y - 4,
             stroke(e.color, e.dashed) + " class=\"legend-line\"");
    doc.text(x + 36, y, e.label, "", 12);
    y += 20;
  }
  return y;
}

double legend_width(const std::vector<LegendEntry> &legend) {
  double w = 0;
  for (const auto &e : legend) w = std::max(w, 36 + text_width(e.label, 12));
  return w;
}

/// A plot area: the ranges of its axes and where they are drawn.
struct Frame {
  Range xr, yr;
  double x0, y0, x1, y1;
  double X(double v) const { return xr.map(v, x0, x1); }
  double Y(double v) const { return yr.map(v, y1, y0); }
};

/// The data extent of a panel (lines and bands); x starts at 0 for
/// non-negative steps, y is padded by 4% or widened to the fixed range.
/// False when the panel has no finite point (the extent is then [0, 1]^2).
bool panel_extent(const Panel &panel, double &xmin, double &xmax, double &ymin,
                  double &ymax) {
  xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  for (const Series &s : panel.series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xmin = std::min(xmin, s.x[i]);
      xmax = std::max(xmax, s.x[i]);
      for (double v : {s.y[i], i < s.lo.size() ? s.lo[i] : s.y[i],
                       i < s.hi.size() ? s.hi[i] : s.y[i]})
        if (std::isfinite(v)) {
          ymin = std::min(ymin, v);
          ymax = std::max(ymax, v);
        }
    }
  const bool empty = !std::isfinite(xmin);
  if (empty) xmin = 0, xmax = 1, ymin = 0, ymax = 1;
  if (xmin >= 0) xmin = 0;  // steps: the axis starts at 0
  if (panel.fixed_y) {
    ymin = std::min(ymin, panel.y_min);
    ymax = std::max(ymax, panel.y_max);
  } else if (!empty) {
    const double pad = (ymax - ymin) * 0.04;
    ymin -= pad;
    ymax += pad;
  }
  return !empty;
}

/// A series' band: one closed path per stretch of finite points.
void draw_band(Doc &doc, const Frame &f, const Series &s) {
  if (s.lo.size() != s.x.size() || s.hi.size() != s.x.size()) return;
  auto ok = [&](std::size_t k) {
    return std::isfinite(s.x[k]) && std::isfinite(s.lo[k]) &&
           std::isfinite(s.hi[k]);
  };
  std::string d;
  std::size_t i = 0;
  while (i < s.x.size()) {
    if (!ok(i)) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < s.x.size() && ok(j)) ++j;
    for (std::size_t k = i; k < j; ++k)
      d += (k == i ? "M" : "L") + num(f.X(s.x[k])) + " " + num(f.Y(s.hi[k])) +
           " ";
    for (std::size_t k = j; k-- > i;)
      d += "L" + num(f.X(s.x[k])) + " " + num(f.Y(s.lo[k])) + " ";
    d += "Z ";
    i = j;
  }
  if (d.empty()) return;
  d.pop_back();
  doc.add("<path class=\"band\" d=\"" + d + "\" fill=\"" + escape(s.color) +
          "\" fill-opacity=\"0.18\" stroke=\"none\"/>");
}

/// A series' line (NaN lifts the pen); a lone point gets a marker.
void draw_curve(Doc &doc, const Frame &f, const Series &s) {
  std::string d;
  bool pen = false;
  std::size_t points = 0;
  double px = 0, py = 0;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
      pen = false;
      continue;
    }
    px = f.X(s.x[i]);
    py = f.Y(s.y[i]);
    d += (pen ? "L" : "M") + num(px) + " " + num(py) + " ";
    pen = true;
    ++points;
  }
  if (points == 0) return;
  d.pop_back();
  doc.add("<path class=\"curve\" d=\"" + d + "\" fill=\"none\" " +
          stroke(s.color, s.dashed) + "/>");
  if (points == 1)
    doc.add("<circle class=\"marker\" cx=\"" + num(px) + "\" cy=\"" + num(py) +
            "\" r=\"3\" fill=\"" + escape(s.color) + "\"/>");
}

/// One panel of a line chart, its top left corner at (ox, oy).
void draw_panel(Doc &doc, const Panel &panel, double ox, double oy, double pw,
                double ph) {
  const double x0 = ox + 78, x1 = ox + pw - 18, y0 = oy + 24, y1 = oy + ph - 56;
  doc.text((x0 + x1) / 2, oy + 14, panel.title,
           std::string(kMiddle) + " font-weight=\"bold\"", 13);
  double xmin, xmax, ymin, ymax;
  const bool data = panel_extent(panel, xmin, xmax, ymin, ymax);
  const Frame f{
      make_range(xmin, xmax, 5), make_range(ymin, ymax, 5), x0, y0, x1, y1};
  draw_axes(doc, f.xr, f.yr, x0, y0, x1, y1, panel.x_label, panel.y_label,
            ox + 16);
  if (!data) {
    doc.text((x0 + x1) / 2, (y0 + y1) / 2, panel.empty,
             std::string(kMiddle) + " fill=\"#888\"", 13);
    return;
  }
  // Bands first, then the lines over them.
  for (const Series &s : panel.series) draw_band(doc, f, s);
  for (const Series &s : panel.series) draw_curve(doc, f, s);
}

/// The training actions as dots, then each run's evaluation path with its
/// start and end marked.
void draw_action_paths(Doc &doc, const Frame &f,
                       const std::vector<ActionPath> &paths) {
  for (const ActionPath &p : paths)
    for (const auto &[a, c] : p.dots)
      if (std::isfinite(a) && std::isfinite(c))
        doc.add("<circle class=\"train-action\" cx=\"" + num(f.X(a)) +
                "\" cy=\"" + num(f.Y(c)) + "\" r=\"1.6\" fill=\"" +
                escape(p.color) + "\" fill-opacity=\"0.25\"/>");
  for (const ActionPath &p : paths) {
    std::string d;
    std::vector<std::pair<double, double>> pts;
    for (const auto &[a, c] : p.path)
      if (std::isfinite(a) && std::isfinite(c))
        pts.emplace_back(f.X(a), f.Y(c));
    if (pts.empty()) continue;
    for (std::size_t i = 0; i < pts.size(); ++i)
      d += (i ? "L" : "M") + num(pts[i].first) + " " + num(pts[i].second) + " ";
    d.pop_back();
    doc.add("<path class=\"action-path\" d=\"" + d + "\" fill=\"none\" " +
            stroke(p.color, false) + "/>");
    for (const auto &[x, y] : pts)
      doc.add("<circle class=\"eval-action\" cx=\"" + num(x) + "\" cy=\"" +
              num(y) + "\" r=\"2.2\" fill=\"" + escape(p.color) + "\"/>");
    doc.add("<circle class=\"path-start\" cx=\"" + num(pts.front().first) +
            "\" cy=\"" + num(pts.front().second) +
            "\" r=\"4\" fill=\"white\" stroke=\"" + escape(p.color) +
            "\" stroke-width=\"1.5\"/>");
    doc.add("<circle class=\"path-end\" cx=\"" + num(pts.back().first) +
            "\" cy=\"" + num(pts.back().second) + "\" r=\"4\" fill=\"" +
            escape(p.color) + "\"/>");
  }
}

/// Each target as a circled cross labelled with its coordinates.
void draw_targets(Doc &doc, const Frame &f,
                  const std::vector<std::pair<double, double>> &targets) {
  for (const auto &[tx, ty] : targets) {
    const double x = f.X(tx), y = f.Y(ty);
    doc.add("<g class=\"target\">");
    doc.add("<circle cx=\"" + num(x) + "\" cy=\"" + num(y) +
            "\" r=\"8\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\"/>");
    doc.line(x - 12, y, x + 12, y, "stroke=\"black\" stroke-width=\"1.5\"");
    doc.line(x, y - 12, x, y + 12, "stroke=\"black\" stroke-width=\"1.5\"");
    doc.text(x + 11, y - 11,
             "a* = (" + fmt("%g", tx) + ", " + fmt("%g", ty) + ")",
             "font-weight=\"bold\" stroke=\"white\" stroke-width=\"3\" "
             "paint-order=\"stroke\"",
             12);
    doc.add("</g>");
  }
}

}  // namespace

std::string escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x80) {
      switch (c) {
        case '&':
          out += "&amp;";
          break;
        case '<':
          out += "&lt;";
          break;
        case '>':
          out += "&gt;";
          break;
        case '"':
          out += "&quot;";
          break;
        case '\'':
          out += "&apos;";
          break;
        default:
          out += (u < 0x20 || u == 0x7F) ? '?' : c;
      }
      ++i;
      continue;
    }
    const std::size_t n = utf8_length(text, i);
    if (n == 0) {
      out += '?';
      ++i;
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
  }
  return out;
}

std::vector<double> ticks(double lo, double hi, int target) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return {lo};
  const double raw = (hi - lo) / std::max(target, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double step = (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
  const double first = std::floor(lo / step + 1e-9) * step;
  const double last = std::ceil(hi / step - 1e-9) * step;
  std::vector<double> out;
  for (int k = 0; first + k * step <= last + step * 1e-6 && k < 1000; ++k) {
    double v = first + k * step;
    if (std::fabs(v) < step * 1e-9) v = 0;
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> tick_labels(const std::vector<double> &ticks) {
  std::vector<std::string> out;
  if (ticks.empty()) return out;
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1;
  double top = 0;
  for (double t : ticks) top = std::max(top, std::fabs(t));
  double scale = 1;
  const char *suffix = "";
  if (top >= 1e6 && step >= 1e5) {
    scale = 1e6;
    suffix = "M";
  } else if (top >= 1e4 && step >= 100) {
    scale = 1e3;
    suffix = "k";
  }
  const double s = step / scale;
  const int decimals = std::clamp(int(std::ceil(-std::log10(s) - 1e-9)), 0, 6);
  for (double t : ticks) {
    const double v = std::fabs(t) < step * 1e-9 ? 0.0 : t / scale;
    char buf[48];
    if (v == 0)
      std::snprintf(buf, sizeof buf, "0");
    else
      std::snprintf(buf, sizeof buf, "%.*f%s", decimals, v, suffix);
    out.push_back(buf);
  }
  return out;
}

std::string line_chart(const std::string &title, const std::string &note,
                       const std::vector<Panel> &panels,
                       const std::vector<LegendEntry> &legend) {
  const double pw = panels.size() == 1 ? 640 : 360;  // panel width
  const double ph = 350;                             // panel height
  const double width =
      std::max({pw * double(std::max<std::size_t>(panels.size(), 1)) + 20,
                text_width(title, 16) + 40, legend_width(legend) + 60});
  const std::vector<std::string> lines = wrap(note, width - 40);
  const double top = 46 + 16.0 * double(lines.size());
  const double height = top + ph + 14 + 20.0 * double(legend.size()) + 10;
  Doc doc(width, height);
  header(doc, title, lines);
  for (std::size_t p = 0; p < panels.size(); ++p)
    draw_panel(doc, panels[p], 10 + pw * double(p), top, pw, ph);
  draw_legend(doc, legend, 30, top + ph + 14);
  return doc.str();
}

std::string action_chart(const std::string &title, const std::string &note,
                         double bound,
                         const std::vector<std::pair<double, double>> &targets,
                         const std::vector<ActionPath> &paths,
                         const std::vector<LegendEntry> &legend) {
  const double side = 440;
  const double width = std::max(
      {side + 110, text_width(title, 16) + 40, legend_width(legend) + 60});
  const std::vector<std::string> lines = wrap(note, width - 40);
  const double top = 46 + 16.0 * double(lines.size());
  const double extra = 2 * 20.0;  // start/end key lines
  const double height =
      top + side + 60 + extra + 20.0 * double(legend.size()) + 10;
  Doc doc(width, height);
  header(doc, title, lines);
  const double x0 = 80, y0 = top + 10, x1 = x0 + side, y1 = y0 + side;
  const double b = std::isfinite(bound) && bound > 0 ? bound : 1;
  const Range r = make_range(-b, b, 4);
  draw_axes(doc, r, r, x0, y0, x1, y1, "action a0", "action a1", x0 - 56);
  const Frame f{r, r, x0, y0, x1, y1};
  // The action box [-b, b]^2.
  doc.add("<rect class=\"action-box\" x=\"" + num(f.X(-b)) + "\" y=\"" +
          num(f.Y(b)) + "\" width=\"" + num(f.X(b) - f.X(-b)) + "\" height=\"" +
          num(f.Y(-b) - f.Y(b)) +
          "\" fill=\"none\" stroke=\"#999\" stroke-dasharray=\"3 3\"/>");
  draw_action_paths(doc, f, paths);
  draw_targets(doc, f, targets);
  double ly = y1 + 60;
  doc.add("<circle cx=\"44\" cy=\"" + num(ly - 4) +
          "\" r=\"4\" fill=\"white\" stroke=\"#333\" stroke-width=\"1.5\"/>");
  doc.text(66, ly, "first evaluation", "", 12);
  ly += 20;
  doc.add("<circle cx=\"44\" cy=\"" + num(ly - 4) +
          "\" r=\"4\" fill=\"#333\"/>");
  doc.text(66, ly, "last evaluation", "", 12);
  ly += 20;
  draw_legend(doc, legend, 30, ly);
  return doc.str();
}

}  // namespace vmfer::host::svg

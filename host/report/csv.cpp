#include "report/csv.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>

namespace vmfer::host::report {

namespace {

std::string trim(const std::string &s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r'))
    --e;
  return s.substr(b, e - b);
}

void split(const std::string &line, std::vector<std::string> &cells) {
  cells.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
}

bool blank(const std::string &line) {
  for (char c : line)
    if (c != ' ' && c != '\t' && c != '\r') return false;
  return true;
}

/// A step as the messages write it: an integer when it is one.
std::string step_text(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15)
    return std::to_string(static_cast<long long>(v));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

const char *parse_number(const std::string &cell, double &out) {
  if (cell.empty()) {
    out = NAN;
    return "";
  }
  errno = 0;
  char *end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (end != cell.c_str() + cell.size()) return "is not a number";
  if (errno == ERANGE && std::isinf(v)) return "is out of range";
  // "nan" and "inf" as written: no measurement, which the report names
  // (summarise_csv) rather than passing over.
  out = v;
  return "";
}

std::string clip(const std::string &s, std::size_t n) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < n; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    out += c >= 0x20 && c < 0x7F ? char(c) : '?';
  }
  return s.size() <= n ? out : out + "...";
}

// --- CsvReader -----------------------------------------------------------

CsvReader::CsvReader(const std::string &path)
    : owned_(std::make_unique<std::ifstream>(path, std::ios::binary)),
      in_(owned_.get()),
      path_(path) {
  if (!*in_) throw CsvError(path + ": cannot read");
  read_header();
}

CsvReader::CsvReader(std::istream &in, std::string path)
    : in_(&in), path_(std::move(path)) {
  read_header();
}

void CsvReader::read_header() {
  while (std::getline(*in_, text_)) {
    ++line_;
    if (blank(text_)) continue;
    split(text_, header_);
    std::set<std::string> seen;
    for (const auto &h : header_) {
      if (h.empty())
        throw CsvError(path_ + ":" + std::to_string(line_) +
                       ": empty column name in the header");
      if (!seen.insert(h).second)
        throw CsvError(path_ + ":" + std::to_string(line_) + ": column '" +
                       clip(h) + "' appears twice");
    }
    return;
  }
  if (in_->bad()) throw CsvError(path_ + ": read error");
  throw CsvError(path_ + ":1: no header row");
}

int CsvReader::column(const std::string &name) const {
  for (std::size_t c = 0; c < header_.size(); ++c)
    if (header_[c] == name) return int(c);
  return -1;
}

bool CsvReader::next() {
  while (std::getline(*in_, text_)) {
    ++line_;
    if (blank(text_)) continue;
    split(text_, cells_);
    const std::string at = path_ + ":" + std::to_string(line_) + ": ";
    if (cells_.size() != header_.size())
      throw CsvError(at + std::to_string(cells_.size()) +
                     (cells_.size() == 1 ? " cell" : " cells") +
                     ", the header has " + std::to_string(header_.size()));
    row_.resize(cells_.size());
    for (std::size_t c = 0; c < cells_.size(); ++c)
      if (const char *wrong = parse_number(cells_[c], row_[c]); *wrong)
        throw CsvError(at + "column '" + clip(header_[c]) + "': '" +
                       clip(cells_[c]) + "' " + wrong);
    return true;
  }
  if (in_->bad()) throw CsvError(path_ + ": read error");
  return false;
}

// --- summaries -------------------------------------------------------------

int CsvSummary::column(const std::string &name) const {
  for (std::size_t c = 0; c < header.size(); ++c)
    if (header[c] == name) return int(c);
  return -1;
}

std::vector<double> CsvSummary::last(const std::string &name,
                                     std::size_t n) const {
  std::vector<double> out;
  const int c = column(name);
  if (c < 0) return out;
  const std::size_t k = std::min(n, tail.size());
  for (std::size_t i = tail.size() - k; i < tail.size(); ++i)
    out.push_back(tail[i][std::size_t(c)]);
  return out;
}

CsvSummary summarise_csv(CsvReader &reader, std::size_t keep) {
  CsvSummary s;
  s.path = reader.path();
  s.header = reader.header();
  s.non_finite.resize(s.header.size());
  const int step = reader.column("step");
  if (step < 0) throw CsvError(s.path + ": no column 'step'");
  double previous = NAN;
  std::size_t previous_line = 0;
  while (reader.next()) {
    const std::vector<double> &row = reader.row();
    for (std::size_t c = 0; c < row.size(); ++c)
      if (!std::isfinite(row[c]) && s.non_finite[c].count++ == 0) {
        s.non_finite[c].line = reader.line();
        s.non_finite[c].text = reader.cells()[c];
      }
    const double x = row[std::size_t(step)];
    if (s.disorder.empty()) {
      const std::string at =
          s.path + ":" + std::to_string(reader.line()) + ": ";
      if (!std::isfinite(x))
        s.disorder = at + "step '" + clip(reader.cells()[std::size_t(step)]) +
                     "' is not a number";
      else if (s.rows > 0 && x == previous)
        s.disorder = at + "step " + step_text(x) + " again (line " +
                     std::to_string(previous_line) + " has " +
                     step_text(previous) + ")";
      else if (s.rows > 0 && x < previous)
        s.disorder = at + "step " + step_text(x) + " after " +
                     step_text(previous) + " (line " +
                     std::to_string(previous_line) + "): the steps go back";
    }
    if (s.rows == 0) s.first_step = x;
    if (std::isfinite(x)) s.last_step = std::max(s.last_step, x);
    previous = x;
    previous_line = reader.line();
    ++s.rows;
    if (keep > 0) {
      if (s.tail.size() == keep) s.tail.pop_front();
      s.tail.push_back(row);
    }
  }
  return s;
}

}  // namespace vmfer::host::report

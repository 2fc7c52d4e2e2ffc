#include "check/output.hpp"

#include <cstdio>

namespace vmfer::host::check {

namespace {

std::string quoted(const std::string &s) {
  std::string q = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      q += '\\';
      q += char(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      q += buf;
    } else {
      q += char(c);
    }
  }
  return q + "\"";
}

}  // namespace

void Output::library(const std::string &path) {
  libs_.push_back({path, {}, {}});
  if (!json_) {
    std::printf("checking %s\n", path.c_str());
    std::fflush(stdout);
  }
}

void Output::check(const std::string &result, const std::string &name,
                   const std::string &message) {
  libs_.back().checks.push_back({result, name, message});
  (result == "ok" ? passed_ : result == "skip" ? skipped_ : failed_)++;
  if (json_) return;
  if (result == "ok")
    std::printf("  ok    %s\n", name.c_str());
  else if (result == "skip")
    std::printf("  skip  %s (%s)\n", name.c_str(), message.c_str());
  else
    std::printf("  FAIL  %s: %s\n", name.c_str(), message.c_str());
  std::fflush(stdout);
}

void Output::warning(const std::string &text) {
  libs_.back().warnings.push_back(text);
  if (!json_) std::printf("  warn  %s\n", text.c_str());
}

std::string Output::document() const {
  std::string out = "{\"libraries\": [";
  for (std::size_t i = 0; i < libs_.size(); ++i) {
    const Lib &l = libs_[i];
    out += std::string(i ? ", " : "") + "{\"path\": " + quoted(l.path) +
           ", \"checks\": [";
    for (std::size_t j = 0; j < l.checks.size(); ++j)
      out += std::string(j ? ", " : "") +
             "{\"name\": " + quoted(l.checks[j].name) +
             ", \"result\": " + quoted(l.checks[j].result) +
             ", \"message\": " + quoted(l.checks[j].message) + "}";
    out += "], \"warnings\": [";
    for (std::size_t j = 0; j < l.warnings.size(); ++j)
      out += std::string(j ? ", " : "") + quoted(l.warnings[j]);
    out += "]}";
  }
  out += "], \"passed\": " + std::to_string(passed_) +
         ", \"failed\": " + std::to_string(failed_) +
         ", \"skipped\": " + std::to_string(skipped_) + "}\n";
  return out;
}

int Output::finish() const {
  if (!json_)
    std::printf("%d passed, %d failed, %d skipped\n", passed_, failed_,
                skipped_);
  else
    std::fputs(document().c_str(), stdout);
  return failed_ ? 1 : 0;
}

}  // namespace vmfer::host::check

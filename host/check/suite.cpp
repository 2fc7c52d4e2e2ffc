#include "check/suite.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>

namespace vmfer::host::check {

void Suite::run(const std::string &name, const std::function<void()> &body) {
  emit("B " + name);
  try {
    body();
    emit("P");
  } catch (const Skip &e) {
    emit(std::string("S ") + e.what());
  } catch (const std::exception &e) {
    emit(std::string("F ") + e.what());
    ++failures_;
  }
}

void Suite::emit(std::string line) {
  for (char &c : line)
    if (c == '\n') c = ' ';
  line += '\n';
  ssize_t unused = ::write(fd_, line.data(), line.size());
  (void)unused;
}

ResolvedParams defaults(const Plugin &p) {
  return resolve_params(p.desc->params, p.desc->param_count, nullptr,
                        kind_name(p.kind), p.id, {});
}

std::string err(const char *e) { return e ? std::string(e) : "(NULL)"; }

bool finite(const std::vector<float> &v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

std::string str(float v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", double(v));
  return buf;
}

float Draw::non_finite() {
  const float v[3] = {std::numeric_limits<float>::quiet_NaN(),
                      std::numeric_limits<float>::infinity(),
                      -std::numeric_limits<float>::infinity()};
  return v[below(3)];
}

void expect_refused(int32_t st, int32_t want, const char *last_error,
                    const std::string &call) {
  EXPECT(st != VMFER_OK, call + " was accepted");
  EXPECT(want == kAnyError || st == want,
         call + " returned " + status_name(st) + ", not " + status_name(want));
  EXPECT(last_error && last_error[0],
         call + " was refused without a last_error message");
}

}  // namespace vmfer::host::check

// vmfer/sdk/host.hpp -- the host's services as one plugin instance sees them
// (vmfer/host.h): logging, metrics and the host's extensions.
//
// Read by plugin authors: every kind's context (EnvContext, AlgorithmContext,
// SamplerContext) carries a Host. Part of <vmfer/sdk/plugin.hpp>.
#pragma once

#include <cstdint>
#include <string>

#include <vmfer/host.h>

namespace vmfer::sdk {

/// The host's services for one instance (vmfer/host.h).
class Host {
 public:
  explicit Host(const vmfer_host_t *host) : h_(host) {}
  void log(int32_t level, const std::string &msg) const {
    h_->log(h_, level, msg.c_str());
  }
  void info(const std::string &msg) const { log(VMFER_LOG_INFO, msg); }
  void warn(const std::string &msg) const { log(VMFER_LOG_WARNING, msg); }
  /// Reports one value of a metric; the host averages per log interval.
  void metric(const char *name, double value) const {
    h_->metric(h_, name, value);
  }
  const void *extension(const char *id) const {
    return h_->get_extension(h_, id);
  }
  const vmfer_host_t *raw() const { return h_; }

 private:
  const vmfer_host_t *h_;
};

}  // namespace vmfer::sdk

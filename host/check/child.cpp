#include "check/child.hpp"

#include <fcntl.h>

#include "check/algorithm.hpp"
#include "check/env.hpp"
#include "check/host_runner.hpp"
#include "check/sampler.hpp"
#include "check/suite.hpp"

namespace vmfer::host::check {

int child_main(const std::string &library, int fd) {
  // The pipe stays with this process, not the host runs it starts.
  fcntl(fd, F_SETFD, FD_CLOEXEC);
  Suite suite(fd);
  PluginSet plugins;
  suite.run("loads and validates " + library, [&] {
    plugins.add_path(library);
    if (!plugins.refusals().empty())
      throw std::runtime_error(plugins.refusals().front());
  });
  // The ids, for the parent's check against the installed plugins.
  for (const Plugin &p : plugins.plugins())
    suite.note("I " + std::string(kind_name(p.kind)) + " " + p.id);
  Metrics metrics;
  Log log;
  log.min_stderr_level =
      VMFER_LOG_ERROR + 1;  // plugins' log lines are not checked
  Services svc("check", metrics, log);
  HostRunner host(library);
  for (const Plugin &p : plugins.plugins()) {
    switch (p.kind) {
      case Kind::Env:
        check_env(suite, p, svc, host);
        break;
      case Kind::Algorithm:
        check_algorithm(suite, p, svc, host);
        break;
      case Kind::Sampler:
        check_sampler(suite, p, svc, host);
        break;
    }
  }
  return suite.failures() ? 1 : 0;
}

}  // namespace vmfer::host::check

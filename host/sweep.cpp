#include "sweep.hpp"

#include <cstdio>

namespace vmfer::host {

int sweep_command(const SweepOptions &) {
  std::fprintf(stderr, "vmfer: sweep is not implemented yet\n");
  return 1;
}

}  // namespace vmfer::host

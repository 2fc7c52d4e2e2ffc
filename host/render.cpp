#include "render.hpp"

#include <cstdio>

namespace vmfer::host {

int render_command(const RenderOptions &) {
  std::fprintf(stderr, "vmfer: render is not implemented yet\n");
  return 1;
}

}  // namespace vmfer::host

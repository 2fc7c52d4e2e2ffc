#include "report.hpp"

#include <cstdio>

namespace vmfer::host {

int report_command(const ReportOptions &) {
  std::fprintf(stderr, "vmfer: report is not implemented yet\n");
  return 1;
}

}  // namespace vmfer::host

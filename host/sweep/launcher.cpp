// Whether a launcher (mpirun, srun) started this process, from the
// environment it sets. Built with or without MPI: a vmfer built without it
// refuses to run the whole sweep on every rank.
#include <cstdlib>

#include "sweep/mpi.hpp"

namespace vmfer::host::sweep {

namespace {
int env_int(const char *name) {
  const char *v = std::getenv(name);
  if (!v || !*v) return -1;
  char *end = nullptr;
  const long x = std::strtol(v, &end, 10);
  return end && *end == '\0' && x >= 0 ? int(x) : -1;
}
}  // namespace

bool under_launcher() {
  for (const char *v :
       {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

int launcher_size() {
  const int n = env_int("OMPI_COMM_WORLD_SIZE");
  return n >= 0 ? n : env_int("PMI_SIZE");
}

int launcher_rank() {
  for (const char *v : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
    if (const int r = env_int(v); r >= 0) return r;
  return -1;
}

}  // namespace vmfer::host::sweep

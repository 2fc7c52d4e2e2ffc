// `vmfer sweep`: every run of a grid as a `vmfer train` child process, on
// this machine's cores or, under mpirun/srun, on every rank's.
//
// Rank 0 (or the only process) makes the plan (plan.hpp: reads the sweep
// file, resolves every run's configuration, looks at what each run folder
// already holds) and the scheduler (scheduler.hpp) hands out the runs one
// at a time: to its own children and, under MPI, to the other ranks as
// they ask for work (mpi.hpp). The progress, the summary and the report
// of the finished runs are progress.hpp's.
#include "sweep/sweep.hpp"

#include <cstdio>
#include <exception>

#include "core/errors.hpp"
#include "sweep/mpi.hpp"
#include "sweep/plan.hpp"
#include "sweep/scheduler.hpp"

namespace vmfer::host {

namespace sweep {
namespace {

#ifdef VMFER_HAVE_MPI
/// The sweep on every rank: rank 0 plans and schedules, the others run
/// what it assigns them.
int mpi_sweep(const SweepOptions &opt) {
  MpiSession mpi;
  const unsigned jobs = opt.jobs ? opt.jobs : 1;
  if (mpi.rank() != 0) {
    if (mpi_wait_go() != 0) return 0;  // rank 0 says why
    return mpi_worker(jobs, mpi.rank());
  }
  Plan plan;
  try {
    plan = make_plan(opt);
  } catch (const ConfigError &) {
    mpi_send_go(2);
    throw;
  } catch (...) {
    mpi_send_go(1);
    throw;
  }
  if (opt.dry_run) {
    mpi_send_go(1);
    return print_dry_run(plan);
  }
  mpi_send_go(0);
  Remote remote;
  int rc = 1;
  try {
    rc = Coordinator(plan, jobs, &remote, 0).run();
  } catch (const std::exception &e) {
    std::fprintf(stderr, "vmfer: error: %s\n", e.what());
    mpi_abort(1);
  }
  mpi_send_done();
  return rc;
}
#endif

}  // namespace
}  // namespace sweep

int sweep_command(const SweepOptions &options) {
  using namespace sweep;
  if (under_launcher()) {
#ifdef VMFER_HAVE_MPI
    return mpi_sweep(options);
#else
    if (launcher_size() > 1 || launcher_rank() > 0)
      throw ConfigError(
          "vmfer sweep was started by an MPI launcher (" +
          (launcher_size() > 0 ? std::to_string(launcher_size()) + " ranks"
                               : "rank " + std::to_string(launcher_rank())) +
          "), but this vmfer was built without MPI, so every rank would run "
          "the whole sweep; rebuild with Open MPI (libopenmpi-dev) or run "
          "`vmfer sweep` without the launcher");
#endif
  }
  Plan plan = make_plan(options);
  if (options.dry_run) return print_dry_run(plan);
  const unsigned jobs = options.jobs ? options.jobs : available_cpus();
  return Coordinator(plan, jobs, nullptr, -1).run();
}

}  // namespace vmfer::host

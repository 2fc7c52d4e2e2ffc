// `vmfer sweep` under mpirun or srun: rank 0 hands out the runs, the other
// ranks ask for them. Point-to-point messages only, all small:
//
//   rank r -> 0  kTagRequest  int64 {run or -1, exit code, ms, runs wanted}
//                             the end of a run and/or a request for more
//   0 -> r       kTagAssign   "index\0name\0log\0arg\0arg..." one run
//   0 -> r       kTagStop     int: no run for one request (none left)
//   0 -> r       kTagSignal   int: forward this signal to the children
//   rank r -> 0  kTagBye      int: the rank has nothing left to do
//   0 -> r       kTagGo       int: 0 = start, else stop (at the start)
//   0 -> r       kTagDone     int: the report is written, finalize
//
// Every request gets exactly one reply (assign or stop), so a rank knows
// when it may leave. Waiting ranks poll (MPI_Iprobe, MPI_Test) with short
// sleeps instead of blocking in MPI calls, which would spin a core that a
// run needs.
#include <mpi.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <string>

#include "core/errors.hpp"
#include "sweep/mpi.hpp"

namespace vmfer::host::sweep {

namespace {

enum Tag : int {
  kTagGo = 1,
  kTagRequest,
  kTagAssign,
  kTagStop,
  kTagSignal,
  kTagBye,
  kTagDone,
};

constexpr int kPollMs = 50;

void send_int(int value, int rank, int tag) {
  MPI_Send(&value, 1, MPI_INT, rank, tag, MPI_COMM_WORLD);
}

int recv_int(const MPI_Status &st) {
  int value = 0;
  MPI_Recv(&value, 1, MPI_INT, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  return value;
}

/// Waits for an int with `tag` from rank 0, sleeping between tests;
/// other messages from rank 0 are read and dropped.
int wait_int(int tag) {
  while (true) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (flag) {
      if (st.MPI_TAG == tag) return recv_int(st);
      int count = 0;
      MPI_Get_count(&st, MPI_BYTE, &count);
      std::string drop(std::size_t(std::max(count, 1)), '\0');
      MPI_Recv(drop.data(), count, MPI_BYTE, 0, st.MPI_TAG, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
      continue;
    }
    nap(kPollMs);
  }
}

std::string encode(const Job &job) {
  std::string buf = std::to_string(job.index);
  buf += '\0';
  buf += job.name;
  buf += '\0';
  buf += job.log;
  for (const std::string &a : job.args) {
    buf += '\0';
    buf += a;
  }
  return buf;
}

Job decode(const std::string &buf) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (start <= buf.size()) {
    const std::size_t end = std::min(buf.find('\0', start), buf.size());
    parts.push_back(buf.substr(start, end - start));
    start = end + 1;
  }
  if (parts.size() < 3) throw RunError("sweep: a malformed run message");
  Job j;
  j.index = std::stoull(parts[0]);
  j.name = parts[1];
  j.log = parts[2];
  j.args.assign(parts.begin() + 3, parts.end());
  return j;
}

void send_request(const Outcome *o, int want) {
  int64_t m[4] = {o ? int64_t(o->index) : -1, o ? o->code : 0,
                  o ? int64_t(std::llround(o->seconds * 1000)) : 0, want};
  MPI_Send(m, 4, MPI_INT64_T, 0, kTagRequest, MPI_COMM_WORLD);
}

}  // namespace

MpiSession::MpiSession() {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized) MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

void mpi_send_go(int code) {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  for (int r = 1; r < size; ++r) send_int(code, r, kTagGo);
}

int mpi_wait_go() { return wait_int(kTagGo); }

void mpi_send_done() {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  for (int r = 1; r < size; ++r) send_int(0, r, kTagDone);
}

void mpi_abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

int Remote::workers() const {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  return size - 1;
}

std::vector<RemoteEvent> Remote::poll() {
  std::vector<RemoteEvent> events;
  while (true) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (!flag) break;
    if (st.MPI_TAG == kTagRequest) {
      int64_t m[4] = {-1, 0, 0, 0};
      MPI_Recv(m, 4, MPI_INT64_T, st.MPI_SOURCE, kTagRequest, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
      if (m[0] >= 0) {
        RemoteEvent e{RemoteEvent::Result, st.MPI_SOURCE, {}, 0};
        e.outcome.index = std::size_t(m[0]);
        e.outcome.code = int(m[1]);
        e.outcome.seconds = double(m[2]) / 1000.0;
        events.push_back(e);
      }
      if (m[3] > 0)
        events.push_back({RemoteEvent::Request, st.MPI_SOURCE, {}, int(m[3])});
    } else if (st.MPI_TAG == kTagBye) {
      recv_int(st);
      events.push_back({RemoteEvent::Bye, st.MPI_SOURCE, {}, 0});
    } else {
      int count = 0;
      MPI_Get_count(&st, MPI_BYTE, &count);
      std::string drop(std::size_t(std::max(count, 1)), '\0');
      MPI_Recv(drop.data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG,
               MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    }
  }
  return events;
}

void Remote::assign(int rank, const Job &job) {
  std::string buf = encode(job);
  MPI_Send(buf.data(), int(buf.size()), MPI_CHAR, rank, kTagAssign,
           MPI_COMM_WORLD);
}

void Remote::stop(int rank) { send_int(0, rank, kTagStop); }

void Remote::signal(int rank, int sig) { send_int(sig, rank, kTagSignal); }

int mpi_worker(unsigned jobs, int rank) {
  SignalCounter signals;
  Children children;
  int outstanding = 0, handled = 0;
  bool stopped = false, interrupted = false;
  auto report = [&](const Outcome *o, int want) {
    send_request(o, want);
    outstanding += want;
  };
  auto interrupt = [&](int sig) {
    if (sig == SIGKILL) {
      children.signal_all(SIGKILL);
    } else if (!interrupted) {
      interrupted = true;
      children.signal_all(sig);
    }
  };
  report(nullptr, int(jobs));
  while (true) {
    if (signals.count() > handled) {
      const bool again = interrupted;
      handled = signals.count();
      interrupt(again ? SIGKILL : signal_to_forward(signals.last()));
    }
    for (const Outcome &o : children.reap())
      report(&o, stopped || interrupted ? 0 : 1);
    while (true) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (!flag) break;
      if (st.MPI_TAG == kTagAssign) {
        int count = 0;
        MPI_Get_count(&st, MPI_CHAR, &count);
        std::string buf(std::size_t(count), '\0');
        MPI_Recv(buf.data(), count, MPI_CHAR, 0, kTagAssign, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
        --outstanding;
        const Job job = decode(buf);
        if (stopped || interrupted) {
          const Outcome o{job.index, kNotStarted, 0};
          report(&o, 0);
          continue;
        }
        std::string error;
        if (!children.start(job, rank, &error)) {
          std::fprintf(stderr, "vmfer: rank %d: cannot start %s: %s\n", rank,
                       job.name.c_str(), error.c_str());
          const Outcome o{job.index, kSpawnFailed, 0};
          report(&o, 1);
        }
      } else if (st.MPI_TAG == kTagStop) {
        recv_int(st);
        --outstanding;
        stopped = true;
      } else if (st.MPI_TAG == kTagSignal) {
        interrupt(recv_int(st));
      } else {
        int count = 0;
        MPI_Get_count(&st, MPI_BYTE, &count);
        std::string drop(std::size_t(std::max(count, 1)), '\0');
        MPI_Recv(drop.data(), count, MPI_BYTE, 0, st.MPI_TAG, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
      }
    }
    if ((stopped || interrupted) && children.size() == 0 && outstanding == 0)
      break;
    nap(kPollMs);
  }
  send_int(0, 0, kTagBye);
  wait_int(kTagDone);
  return interrupted ? 130 : 0;
}

}  // namespace vmfer::host::sweep

// The distributed evaluator over MPI (OpenMPI): rank 0 scatters contiguous row blocks, evaluates its own block,
// gathers every outcome field; ranks > 0 serve until the stop message. See mpi_rollouts.h.
//
// Messages (all between rank 0 and one server, in order; tags kRequest / kReply):
//   request  int64[4] {command (kEvaluate | kStop), rows, m, d}, then (rows > 0) contexts rows x m and theta
//            rows x d as doubles (column-major blocks);
//   reply    int64[2] {status (0 ok | 1 error), message length}, then either the message (chars) or
//            reward and distance (2 rows doubles) and collision, context_valid, simulated, unstable (4 rows ints).
#include <mpi.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "moeps/rollouts/mpi_rollouts.h"
#include "moeps/common/check.h"

namespace moeps {
namespace mpi {

namespace {
bool g_we_initialised = false;
bool g_finalised = false;

bool LaunchedByMpi() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMI_SIZE") != nullptr ||
         std::getenv("PMIX_RANK") != nullptr;
}
}  // namespace

bool Available() { return true; }

void Init(int* argc, char*** argv) {
  if (g_we_initialised || g_finalised || !LaunchedByMpi()) return;
  int flag = 0;
  MPI_Initialized(&flag);
  if (flag) return;  // someone else owns MPI
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
  g_we_initialised = true;
  // The sequential MUMPS that Debian's Ipopt links (libdmumps_seq) exports stub MPI functions that always say
  // rank 0. If the dynamic linker binds MPI_Comm_rank to them (the stub library comes first in the program's
  // library order), every rank would act as rank 0 and the run would hang: compare with the launcher's rank.
  const char* launcher_rank = std::getenv("OMPI_COMM_WORLD_RANK");
  if (!launcher_rank) launcher_rank = std::getenv("PMIX_RANK");
  if (!launcher_rank) launcher_rank = std::getenv("PMI_RANK");
  if (launcher_rank) {
    int r = -1;
    MPI_Comm_rank(MPI_COMM_WORLD, &r);
    if (std::to_string(r) != launcher_rank)
      throw std::runtime_error(std::string("MPI: MPI_Comm_rank says ") + std::to_string(r) +
                               " but the launcher started this process as rank " + launcher_rank +
                               ": MPI_Comm_rank is bound to a stub MPI (e.g. the sequential MUMPS that Ipopt links); "
                               "link the MPI library before Ipopt");
  }
  if (provided < MPI_THREAD_SERIALIZED)
    std::fprintf(stderr, "moeps: warning: the MPI library provides thread level %d < MPI_THREAD_SERIALIZED\n",
                 provided);
}

void Finalize() {
  if (!g_we_initialised || g_finalised) return;
  MPI_Finalize();
  g_finalised = true;
}

bool Initialized() { return g_we_initialised && !g_finalised; }

int Rank() {
  if (!Initialized()) return 0;
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int Size() {
  if (!Initialized()) return 1;
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

void Abort(int code) {
  if (Initialized()) MPI_Abort(MPI_COMM_WORLD, code);
}

}  // namespace mpi

namespace {

constexpr int kRequest = 4101, kReply = 4102;
constexpr std::int64_t kStop = 0, kEvaluate = 1;

void SendDoubles(const double* p, Eigen::Index n, int to, int tag) {
  if (n > 0) MPI_Send(p, static_cast<int>(n), MPI_DOUBLE, to, tag, MPI_COMM_WORLD);
}
void RecvDoubles(double* p, Eigen::Index n, int from, int tag) {
  if (n > 0) MPI_Recv(p, static_cast<int>(n), MPI_DOUBLE, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
}
void SendInts(const int* p, Eigen::Index n, int to, int tag) {
  if (n > 0) MPI_Send(p, static_cast<int>(n), MPI_INT, to, tag, MPI_COMM_WORLD);
}
void RecvInts(int* p, Eigen::Index n, int from, int tag) {
  if (n > 0) MPI_Recv(p, static_cast<int>(n), MPI_INT, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
}

std::string What(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& x) {
    return x.what();
  } catch (...) {
    return "unknown exception";
  }
}

}  // namespace

DistributedEvaluator::DistributedEvaluator(RolloutEngine* engine) : engine_(engine) {
  MOEPS_REQUIRE(engine != nullptr, "engine", "null", "must point to a RolloutEngine");
  rank_ = mpi::Rank();
  size_ = mpi::Size();
}

DistributedEvaluator::~DistributedEvaluator() {
  try {
    Stop();
  } catch (...) {
  }
}

void DistributedEvaluator::Stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopped_) return;
  stopped_ = true;
  if (rank_ != 0 || size_ == 1 || !mpi::Initialized()) return;
  const std::int64_t header[4] = {kStop, 0, 0, 0};
  for (int r = 1; r < size_; ++r) MPI_Send(header, 4, MPI_INT64_T, r, kRequest, MPI_COMM_WORLD);
}

void DistributedEvaluator::Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts,
                                    const Eigen::Ref<const Eigen::MatrixXd>& theta, TaskOutcome* out) {
  if (rank_ != 0) throw std::logic_error("DistributedEvaluator::Evaluate is for rank 0 (ranks > 0 call Serve)");
  MOEPS_REQUIRE(out != nullptr, "out", "null", "must point to a TaskOutcome");
  engine_->task().RequireBatch(contexts, theta);
  std::lock_guard<std::mutex> lock(mutex_);
  const Eigen::Index n = contexts.rows();
  const int ranks = (stopped_ || !mpi::Initialized()) ? 1 : size_;
  if (ranks == 1) {
    engine_->Evaluate(contexts, theta, out);
  } else {
    const Eigen::Index m = contexts.cols(), d = theta.cols();
    // Scatter blocks 1..P-1 (blocking sends: each server is waiting in Serve()).
    Eigen::MatrixXd cb, tb;
    for (int r = 1; r < ranks; ++r) {
      Eigen::Index b, e;
      Block(n, ranks, r, &b, &e);
      const std::int64_t header[4] = {kEvaluate, e - b, m, d};
      MPI_Send(header, 4, MPI_INT64_T, r, kRequest, MPI_COMM_WORLD);
      cb = contexts.middleRows(b, e - b);
      tb = theta.middleRows(b, e - b);
      SendDoubles(cb.data(), cb.size(), r, kRequest);
      SendDoubles(tb.data(), tb.size(), r, kRequest);
    }
    // Block 0 here, while the servers work.
    out->Resize(n);
    Eigen::Index b0, e0;
    Block(n, ranks, 0, &b0, &e0);
    std::exception_ptr own_error;
    TaskOutcome mine;
    try {
      engine_->Evaluate(contexts.middleRows(b0, e0 - b0), theta.middleRows(b0, e0 - b0), &mine);
      out->reward.segment(b0, e0 - b0) = mine.reward;
      out->distance.segment(b0, e0 - b0) = mine.distance;
      out->collision.segment(b0, e0 - b0) = mine.collision;
      out->context_valid.segment(b0, e0 - b0) = mine.context_valid;
      out->simulated.segment(b0, e0 - b0) = mine.simulated;
      out->unstable.segment(b0, e0 - b0) = mine.unstable;
      out->success.segment(b0, e0 - b0) = mine.success;
    } catch (...) {
      own_error = std::current_exception();
    }
    // Gather every reply (also after an error, so that the protocol stays in step).
    std::string server_error;
    Eigen::VectorXd dbuf;
    Eigen::VectorXi ibuf;
    for (int r = 1; r < ranks; ++r) {
      Eigen::Index b, e;
      Block(n, ranks, r, &b, &e);
      const Eigen::Index rows = e - b;
      std::int64_t reply[2];
      MPI_Recv(reply, 2, MPI_INT64_T, r, kReply, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (reply[0] != 0) {
        std::string msg(static_cast<std::size_t>(reply[1]), '\0');
        if (reply[1] > 0)
          MPI_Recv(&msg[0], static_cast<int>(reply[1]), MPI_CHAR, r, kReply, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (server_error.empty()) server_error = "rank " + std::to_string(r) + ": " + msg;
        continue;
      }
      dbuf.resize(2 * rows);
      ibuf.resize(5 * rows);
      RecvDoubles(dbuf.data(), dbuf.size(), r, kReply);
      RecvInts(ibuf.data(), ibuf.size(), r, kReply);
      out->reward.segment(b, rows) = dbuf.head(rows);
      out->distance.segment(b, rows) = dbuf.tail(rows);
      out->collision.segment(b, rows) = ibuf.segment(0, rows);
      out->context_valid.segment(b, rows) = ibuf.segment(rows, rows);
      out->simulated.segment(b, rows) = ibuf.segment(2 * rows, rows);
      out->unstable.segment(b, rows) = ibuf.segment(3 * rows, rows);
      out->success.segment(b, rows) = ibuf.segment(4 * rows, rows);
    }
    if (own_error) std::rethrow_exception(own_error);
    if (!server_error.empty()) throw std::runtime_error(server_error);
  }
  counters_.samples += n;
  counters_.simulated += out->simulated.cast<std::int64_t>().sum();
  counters_.unstable += out->unstable.cast<std::int64_t>().sum();
  counters_.batches += 1;
}

std::int64_t DistributedEvaluator::Serve() {
  if (rank_ == 0 || size_ == 1 || !mpi::Initialized()) return 0;
  std::int64_t served = 0;
  Eigen::MatrixXd c, th;
  Eigen::VectorXd dbuf;
  Eigen::VectorXi ibuf;
  TaskOutcome o;
  for (;;) {
    std::int64_t header[4];
    MPI_Recv(header, 4, MPI_INT64_T, 0, kRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (header[0] == kStop) break;
    const Eigen::Index rows = header[1], m = header[2], d = header[3];
    c.resize(rows, m);
    th.resize(rows, d);
    RecvDoubles(c.data(), c.size(), 0, kRequest);
    RecvDoubles(th.data(), th.size(), 0, kRequest);
    std::string error;
    try {
      engine_->Evaluate(c, th, &o);
    } catch (...) {
      error = What(std::current_exception());
      if (error.empty()) error = "(no message)";
    }
    if (!error.empty()) {
      const std::int64_t reply[2] = {1, static_cast<std::int64_t>(error.size())};
      MPI_Send(reply, 2, MPI_INT64_T, 0, kReply, MPI_COMM_WORLD);
      MPI_Send(error.data(), static_cast<int>(error.size()), MPI_CHAR, 0, kReply, MPI_COMM_WORLD);
    } else {
      const std::int64_t reply[2] = {0, 0};
      MPI_Send(reply, 2, MPI_INT64_T, 0, kReply, MPI_COMM_WORLD);
      dbuf.resize(2 * rows);
      ibuf.resize(5 * rows);
      if (rows > 0) {
        dbuf << o.reward, o.distance;
        ibuf << o.collision, o.context_valid, o.simulated, o.unstable, o.success;
      }
      SendDoubles(dbuf.data(), dbuf.size(), 0, kReply);
      SendInts(ibuf.data(), ibuf.size(), 0, kReply);
    }
    ++served;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stopped_ = true;
  return served;
}

}  // namespace moeps

// Rollouts distributed over MPI processes: `mpirun -n P moeps train ...`.
//
// Rank 0 runs the solver; ranks > 0 serve rollout requests. Every rank builds the same task and its own
// RolloutEngine (its own threads, --threads each) and a DistributedEvaluator over them:
//   rank 0    Evaluate(contexts, theta) splits the batch into P contiguous row blocks (rank r gets rows
//             [r N / P, (r + 1) N / P)), sends blocks 1..P-1, evaluates block 0 itself, gathers every outcome
//             field back in row order and returns it; Stop() (also in the destructor) releases the servers;
//   rank > 0  Serve() loops: receive a block, evaluate it, send the outcome back, until the stop message.
// Rows are independent and workers deterministic, so a P-rank run returns exactly what a single process returns
// (same seed, same bits). An exception on a server (e.g. a task mismatch) is sent back and rethrown on rank 0 as
// std::runtime_error("rank r: ...") after the whole batch has been gathered (the protocol stays in step).
//
// Without MPI (MOEPS_WITH_MPI=OFF, or a process not started by mpirun) everything runs in one process: Size() is 1,
// Evaluate() forwards to the engine, Serve() returns at once.
#pragma once

#include <cstdint>
#include <mutex>

#include <Eigen/Core>

#include "moeps/rollouts/rollout_engine.h"
#include "moeps/rollouts/task.h"

namespace moeps {
namespace mpi {

// True if this build has MPI (MOEPS_WITH_MPI).
bool Available();
// Initialises MPI (MPI_THREAD_SERIALIZED) if this build has it and the process was started by an MPI launcher
// (OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK in the environment); otherwise a no-op, so a plain `moeps train`
// never starts an MPI runtime. Idempotent; argc/argv may be null.
void Init(int* argc = nullptr, char*** argv = nullptr);
// Finalises MPI if Init() initialised it (idempotent).
void Finalize();
// True between Init() (that initialised MPI) and Finalize().
bool Initialized();
// This process's rank in MPI_COMM_WORLD and the number of ranks (0 and 1 when not initialised).
int Rank();
int Size();
// Aborts every rank (MPI_Abort) with this code; without MPI it returns.
void Abort(int code);

// Init() in the constructor, Finalize() in the destructor.
struct Session {
  Session(int* argc = nullptr, char*** argv = nullptr) { Init(argc, argv); }
  ~Session() { Finalize(); }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

}  // namespace mpi

class DistributedEvaluator {
 public:
  // The engine (this rank's) must outlive the evaluator. Construct on every rank.
  explicit DistributedEvaluator(RolloutEngine* engine);
  // Rank 0: Stop().
  ~DistributedEvaluator();
  DistributedEvaluator(const DistributedEvaluator&) = delete;
  DistributedEvaluator& operator=(const DistributedEvaluator&) = delete;

  // Rank 0 only (std::logic_error on other ranks). Same contract as RolloutEngine::Evaluate; thread-safe (calls are
  // serialised: one batch at a time goes over the network). Input errors are thrown before anything is sent.
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXd>& contexts, const Eigen::Ref<const Eigen::MatrixXd>& theta,
                TaskOutcome* out);

  // Ranks > 0: serve batches until rank 0 stops. Returns the number of batches served (0 on rank 0 / without MPI).
  std::int64_t Serve();

  // Rank 0: release the servers (idempotent; Evaluate() after Stop() runs on rank 0 alone).
  void Stop();

  // The row range [begin, end) of rank r for a batch of n rows over `ranks` ranks.
  static void Block(Eigen::Index n, int ranks, int r, Eigen::Index* begin, Eigen::Index* end);

  // Rank 0: what all ranks evaluated through this evaluator (rows, environment samples, unstable episodes).
  RolloutCounters counters() const;

  RolloutEngine& engine() { return *engine_; }
  // Rank 0: evaluate this rank's blocks with another engine from now on (e.g. once the config's thread count is
  // known). The engine must outlive the evaluator; not while an Evaluate() is running.
  void SetEngine(RolloutEngine* engine);

 private:
  RolloutEngine* engine_;
  int rank_ = 0, size_ = 1;
  bool stopped_ = false;
  mutable std::mutex mutex_;
  RolloutCounters counters_;
};

}  // namespace moeps

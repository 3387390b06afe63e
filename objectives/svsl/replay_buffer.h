// The FIFO replay buffers the SVSL trainer keeps per component (paper Algorithm 1: each component's steps fit
// their surrogates on its last samples).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace moeps {

// A FIFO replay buffer of (c, theta, R); rows [0, count) are valid, `head` is the next row to overwrite.
// stamps[row] changes whenever the row is written and is unique across every buffer of the process (0: an
// empty row), so that a cache of per-row values (responsibility_cache.h) sees which rows changed.
struct ReplayBuffer {
  Eigen::MatrixXd contexts, theta;
  Eigen::VectorXd rewards;
  std::vector<std::uint64_t> stamps;
  Eigen::VectorXi in_region;  // per row: 1 if its context lies in the task's valid region (SampleEvaluation)
  int count = 0, head = 0;
  void Reset(int capacity, int m, int d);
  // New stamps for rows [0, count), after their contents were set directly (e.g. read from a checkpoint).
  void Restamp();
  int capacity() const { return static_cast<int>(rewards.size()); }
  // region: the rows' in_region flags (empty: every row in the region).
  void Push(const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, const Eigen::VectorXd& r,
            const Eigen::VectorXi& region = Eigen::VectorXi());
  bool full() const { return count == capacity(); }
};

}  // namespace moeps

// The FIFO replay buffers the SVSL trainer keeps per component (paper Algorithm 1: each component's steps fit
// their surrogates on its last samples).
#pragma once

#include <Eigen/Core>

namespace moeps {

// A FIFO replay buffer of (c, theta, R); rows [0, count) are valid, `head` is the next row to overwrite.
struct ReplayBuffer {
  Eigen::MatrixXd contexts, theta;
  Eigen::VectorXd rewards;
  int count = 0, head = 0;
  void Reset(int capacity, int m, int d);
  int capacity() const { return static_cast<int>(rewards.size()); }
  void Push(const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, const Eigen::VectorXd& r);
  bool full() const { return count == capacity(); }
};

}  // namespace moeps

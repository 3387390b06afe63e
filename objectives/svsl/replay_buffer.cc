#include "moeps/objectives/svsl/replay_buffer.h"

#include <algorithm>

namespace moeps {

void ReplayBuffer::Reset(int capacity, int m, int d) {
  contexts.setZero(capacity, m);
  theta.setZero(capacity, d);
  rewards.setZero(capacity);
  count = head = 0;
}

void ReplayBuffer::Push(const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, const Eigen::VectorXd& r) {
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    contexts.row(head) = c.row(i);
    theta.row(head) = th.row(i);
    rewards(head) = r(i);
    head = (head + 1) % capacity();
    count = std::min(count + 1, capacity());
  }
}

}  // namespace moeps

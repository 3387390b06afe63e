#include "moeps/objectives/svsl/replay_buffer.h"

#include <algorithm>
#include <atomic>

namespace moeps {

namespace {
std::uint64_t NextStamp() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

void ReplayBuffer::Reset(int capacity, int m, int d) {
  contexts.setZero(capacity, m);
  theta.setZero(capacity, d);
  rewards.setZero(capacity);
  stamps.assign(capacity, 0);
  in_region.setOnes(capacity);
  count = head = 0;
}

void ReplayBuffer::Restamp() {
  for (int i = 0; i < count; ++i) stamps[i] = NextStamp();
}

void ReplayBuffer::Push(const Eigen::MatrixXd& c, const Eigen::MatrixXd& th, const Eigen::VectorXd& r,
                        const Eigen::VectorXi& region) {
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    in_region(head) = region.size() == r.size() ? region(i) : 1;
    contexts.row(head) = c.row(i);
    theta.row(head) = th.row(i);
    rewards(head) = r(i);
    stamps[head] = NextStamp();
    head = (head + 1) % capacity();
    count = std::min(count + 1, capacity());
  }
}

}  // namespace moeps

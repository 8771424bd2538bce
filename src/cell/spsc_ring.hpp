// A single-producer single-consumer ring of fixed capacity: the real-time
// loop pushes (never blocks, never allocates; full means dropped), a writer
// thread pops.
#pragma once

#include <atomic>
#include <cstddef>
#include <vector>

namespace dangerfield::cell {

template <class T>
class SpscRing {
 public:
  explicit SpscRing(std::size_t capacity) : items_(capacity + 1) {}

  /// Producer side. False when full. Real-time safe.
  bool push(const T& item) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t next = (head + 1) % items_.size();
    if (next == tail_.load(std::memory_order_acquire)) return false;
    items_[head] = item;
    head_.store(next, std::memory_order_release);
    return true;
  }

  /// Consumer side. False when empty.
  bool pop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    out = items_[tail];
    tail_.store((tail + 1) % items_.size(), std::memory_order_release);
    return true;
  }

 private:
  std::vector<T> items_;
  std::atomic<std::size_t> head_{0}, tail_{0};
};

}  // namespace dangerfield::cell

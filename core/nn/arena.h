// A bump allocator of 64-byte aligned blocks with mark/reset.
//
// Hot numerics never allocate per call: a caller reserves an Arena once, takes views from it and
// resets it to a mark when the views are dead. Blocks never move, so a View stays valid until the
// arena is reset below the point where it was taken.
#pragma once

#include <cstddef>
#include <cstring>
#include <memory>
#include <vector>

#include "nn/tensor.h"

namespace hoidini::nn {

class Arena {
 public:
  struct Mark {
    size_t block = 0;
    size_t offset = 0;
  };

  explicit Arena(size_t block_bytes = size_t{64} << 20) : block_bytes_(block_bytes) {}
  Arena(const Arena&) = delete;
  Arena& operator=(const Arena&) = delete;

  // Uninitialised storage for a tensor of this shape.
  template <class T>
  View<T> alloc(Shape s) {
    for (int i = 0; i < s.rank; ++i)
      HOI_CHECK(s.dims[i] >= 0, "arena: negative dimension in shape ", s.str());
    return {static_cast<T*>(alloc_bytes(sizeof(T) * static_cast<size_t>(s.numel()))), s};
  }
  template <class T>
  View<T> zeros(Shape s) {
    View<T> v = alloc<T>(s);
    std::memset(static_cast<void*>(v.data), 0, sizeof(T) * static_cast<size_t>(s.numel()));
    return v;
  }
  void* alloc_bytes(size_t bytes);

  Mark mark() const { return {current_, blocks_.empty() ? 0 : blocks_[current_].used}; }
  void reset(Mark m);
  void clear() { reset(Mark{}); }

  size_t bytes_in_use() const;
  size_t high_water() const { return high_water_; }
  size_t capacity() const;

 private:
  struct Block {
    std::unique_ptr<std::byte[], void (*)(std::byte*)> data;
    size_t capacity;
    size_t used;
  };
  size_t block_bytes_;
  std::vector<Block> blocks_;
  size_t current_ = 0;
  size_t high_water_ = 0;
};

// Resets the arena to the mark taken at construction when the scope ends.
class ArenaScope {
 public:
  explicit ArenaScope(Arena& a) : arena_(a), mark_(a.mark()) {}
  ~ArenaScope() { arena_.reset(mark_); }
  ArenaScope(const ArenaScope&) = delete;
  ArenaScope& operator=(const ArenaScope&) = delete;

 private:
  Arena& arena_;
  Arena::Mark mark_;
};

}  // namespace hoidini::nn

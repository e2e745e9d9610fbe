#include "nn/arena.h"

#include <new>

namespace hoidini::nn {

namespace {
constexpr size_t kAlign = 64;
size_t round_up(size_t n) {
  return (n + kAlign - 1) / kAlign * kAlign;
}
void free_block(std::byte* p) {
  ::operator delete[](p, std::align_val_t(kAlign));
}
}  // namespace

void* Arena::alloc_bytes(size_t bytes) {
  bytes = round_up(bytes == 0 ? kAlign : bytes);
  // Find the first block at or after the current one that still has room.
  while (current_ < blocks_.size() && blocks_[current_].capacity - blocks_[current_].used < bytes) {
    if (current_ + 1 < blocks_.size()) {
      ++current_;
      blocks_[current_].used = 0;
    } else {
      break;
    }
  }
  if (blocks_.empty() || blocks_[current_].capacity - blocks_[current_].used < bytes) {
    size_t cap = std::max(block_bytes_, bytes);
    auto* p = static_cast<std::byte*>(::operator new[](cap, std::align_val_t(kAlign)));
    Block b{std::unique_ptr<std::byte[], void (*)(std::byte*)>(p, free_block), cap, 0};
    // Insert right after the current block so that later blocks keep their reset order.
    size_t at = blocks_.empty() ? 0 : current_ + 1;
    blocks_.insert(blocks_.begin() + static_cast<std::ptrdiff_t>(at), std::move(b));
    current_ = at;
  }
  Block& blk = blocks_[current_];
  void* out = blk.data.get() + blk.used;
  blk.used += bytes;
  high_water_ = std::max(high_water_, bytes_in_use());
  return out;
}

void Arena::reset(Mark m) {
  if (blocks_.empty()) return;
  HOI_CHECK(m.block < blocks_.size(), "arena reset to an unknown block");
  current_ = m.block;
  blocks_[current_].used = m.offset;
  for (size_t i = current_ + 1; i < blocks_.size(); ++i) blocks_[i].used = 0;
}

size_t Arena::bytes_in_use() const {
  size_t n = 0;
  for (size_t i = 0; i <= current_ && i < blocks_.size(); ++i) n += blocks_[i].used;
  return n;
}

size_t Arena::capacity() const {
  size_t n = 0;
  for (const auto& b : blocks_) n += b.capacity;
  return n;
}

}  // namespace hoidini::nn

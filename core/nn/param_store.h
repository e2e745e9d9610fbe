// Parameters in one flat buffer with a name table (the reference implementation's state_dict keys).
//
// A ParamLayout lists (name, shape, trainable) in declaration order; a ParamStore owns one 64-byte
// aligned buffer laid out that way. Gradients and optimiser moments are ParamStores of the same
// layout, so zeroing, AdamW and EMA are single loops over the buffer. Non-trainable entries are
// buffers such as BatchNorm running statistics: optimisers skip them.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "nn/tensor.h"

namespace hoidini::nn {

struct ParamInfo {
  std::string name;
  Shape shape;
  int64_t offset = 0;  // in elements
  bool trainable = true;
};

class ParamLayout {
 public:
  void add(const std::string& name, Shape shape, bool trainable = true);
  const std::vector<ParamInfo>& entries() const { return entries_; }
  const ParamInfo* find(const std::string& name) const;
  int64_t size() const { return size_; }
  int64_t trainable_size() const;
  bool operator==(const ParamLayout& o) const;

 private:
  std::vector<ParamInfo> entries_;
  std::unordered_map<std::string, size_t> index_;
  int64_t size_ = 0;
};

template <class T>
class ParamStore {
 public:
  explicit ParamStore(ParamLayout layout);
  ParamStore(const ParamStore& o);
  // With the same layout the values are copied in place (views into this store stay valid).
  ParamStore& operator=(const ParamStore& o);
  ParamStore(ParamStore&&) noexcept = default;
  ParamStore& operator=(ParamStore&&) noexcept = default;

  const ParamLayout& layout() const { return *layout_; }
  T* data() { return data_.get(); }
  const T* data() const { return data_.get(); }
  int64_t size() const { return layout_->size(); }

  View<T> get(const std::string& name);
  CView<T> get(const std::string& name) const;
  View<T> at(size_t i) { return {data_.get() + layout_->entries()[i].offset, layout_->entries()[i].shape}; }
  CView<T> at(size_t i) const {
    return {data_.get() + layout_->entries()[i].offset, layout_->entries()[i].shape};
  }
  void zero();

 private:
  struct Free {
    void operator()(T* p) const;
  };
  std::shared_ptr<const ParamLayout> layout_;
  std::unique_ptr<T[], Free> data_;
};

template <class T>
using GradStore = ParamStore<T>;

// Declares parameters (layout pass) or hands out views of a store (bind pass), so one function per
// module describes its parameters once:  bind_linear(b.scope("linear1"), in, out).
template <class T>
class Binder {
 public:
  explicit Binder(ParamLayout* layout) : layout_(layout) {}
  explicit Binder(ParamStore<T>* store) : store_(store) {}

  Binder scope(const std::string& name) const {
    Binder b = *this;
    b.prefix_ = prefix_ + name + ".";
    return b;
  }
  // A view of the parameter (empty in the layout pass).
  View<T> param(const std::string& name, Shape shape, bool trainable = true) const;
  bool declaring() const { return layout_ != nullptr; }

 private:
  ParamLayout* layout_ = nullptr;
  ParamStore<T>* store_ = nullptr;
  std::string prefix_;
};

}  // namespace hoidini::nn

#include "nn/param_store.h"

#include <algorithm>
#include <cstring>
#include <new>

namespace hoidini::nn {

void ParamLayout::add(const std::string& name, Shape shape, bool trainable) {
  HOI_CHECK(!index_.count(name), "parameter '", name, "' declared twice");
  // Each tensor starts on a 64-byte boundary (16 floats) so aligned loads work per tensor.
  const int64_t offset = (size_ + 15) / 16 * 16;
  index_[name] = entries_.size();
  entries_.push_back({name, shape, offset, trainable});
  size_ = offset + shape.numel();
}

const ParamInfo* ParamLayout::find(const std::string& name) const {
  auto it = index_.find(name);
  return it == index_.end() ? nullptr : &entries_[it->second];
}

int64_t ParamLayout::trainable_size() const {
  int64_t n = 0;
  for (const auto& e : entries_)
    if (e.trainable) n += e.shape.numel();
  return n;
}

bool ParamLayout::operator==(const ParamLayout& o) const {
  if (entries_.size() != o.entries_.size()) return false;
  for (size_t i = 0; i < entries_.size(); ++i) {
    const auto &a = entries_[i], &b = o.entries_[i];
    if (a.name != b.name || !(a.shape == b.shape) || a.trainable != b.trainable) return false;
  }
  return true;
}

template <class T>
void ParamStore<T>::Free::operator()(T* p) const {
  ::operator delete[](p, std::align_val_t(64));
}

template <class T>
ParamStore<T>::ParamStore(ParamLayout layout)
    : layout_(std::make_shared<const ParamLayout>(std::move(layout))),
      data_(static_cast<T*>(
          ::operator new[](sizeof(T) * std::max<int64_t>(layout_->size(), 1), std::align_val_t(64)))) {
  zero();
}

template <class T>
ParamStore<T>::ParamStore(const ParamStore& o) : ParamStore(*o.layout_) {
  std::memcpy(data_.get(), o.data_.get(), sizeof(T) * size());
}

template <class T>
ParamStore<T>& ParamStore<T>::operator=(const ParamStore& o) {
  if (this == &o) return *this;
  // Same layout: copy in place, so views bound to this store (a module's weights) stay valid.
  if (*layout_ == *o.layout_)
    std::memcpy(data_.get(), o.data_.get(), sizeof(T) * size());
  else
    *this = ParamStore(o);
  return *this;
}

template <class T>
View<T> ParamStore<T>::get(const std::string& name) {
  const ParamInfo* e = layout_->find(name);
  HOI_CHECK(e, "no parameter named '", name, "'");
  return {data_.get() + e->offset, e->shape};
}

template <class T>
CView<T> ParamStore<T>::get(const std::string& name) const {
  return const_cast<ParamStore*>(this)->get(name);
}

template <class T>
void ParamStore<T>::zero() {
  std::memset(static_cast<void*>(data_.get()), 0, sizeof(T) * size());
}

template <class T>
View<T> Binder<T>::param(const std::string& name, Shape shape, bool trainable) const {
  const std::string full = prefix_ + name;
  if (layout_) {
    layout_->add(full, shape, trainable);
    return {};
  }
  View<T> v = store_->get(full);
  check_shape(v.shape, shape, full.c_str());
  return v;
}

template class ParamStore<float>;
template class ParamStore<double>;
template class Binder<float>;
template class Binder<double>;

}  // namespace hoidini::nn

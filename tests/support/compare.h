// Parity metrics between our tensors and a reference: max|ours - ref| / max|ref| and the NMSE.
#pragma once

#include <cstdint>
#include <string>

namespace hoidini::test {

struct Diff {
  double max_abs = 0, max_ref = 0, rel = 0, nmse = 0;
  std::string str() const;
};

template <class A, class B>
Diff diff(const A* ours, const B* ref, int64_t n);

}  // namespace hoidini::test

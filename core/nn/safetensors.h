// The safetensors format: an 8-byte little-endian header length, a JSON header naming each tensor's
// dtype, shape and byte range, then the raw little-endian data. `__metadata__` maps strings to
// strings; models keep their config and vocabulary there.
//
// Reading validates everything before any tensor is used: a truncated file, an absurd header
// length, malformed JSON, an unknown dtype, a shape that disagrees with the byte range, offsets
// outside the data section or overlapping ones all raise an Error naming the tensor or offset.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "nn/param_store.h"
#include "nn/tensor.h"

namespace hoidini::nn {

enum class DType { F16, BF16, F32, F64, I8, U8, BOOL, I16, I32, I64 };
const char* dtype_name(DType d);
size_t dtype_size(DType d);

struct TensorRecord {
  std::string name;
  DType dtype;
  std::vector<int64_t> shape;
  uint64_t begin = 0, end = 0;  // byte range inside the data section
  int64_t numel() const;
};

// Limits that make a hostile file fail fast instead of exhausting memory.
struct SafeTensorsLimits {
  uint64_t max_header_bytes = 100ull << 20;
  uint64_t max_file_bytes = 16ull << 30;
};

class SafeTensorsFile {
 public:
  static SafeTensorsFile read(const std::string& path, const SafeTensorsLimits& limits = {});
  static SafeTensorsFile parse(std::vector<uint8_t> bytes, const std::string& origin = "buffer",
                               const SafeTensorsLimits& limits = {});

  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  const std::vector<TensorRecord>& tensors() const { return tensors_; }
  const TensorRecord* find(const std::string& name) const;
  const TensorRecord& get(const std::string& name) const;
  const std::string& origin() const { return origin_; }

  // The tensor's values converted to T (floating dtypes to floating T, integer dtypes to anything).
  template <class T>
  std::vector<T> values(const std::string& name) const;
  // Copies the tensor into `out`, which must have the same shape; converts the dtype.
  template <class T>
  void copy_to(const std::string& name, View<T> out) const;

 private:
  std::string origin_;
  std::vector<uint8_t> bytes_;
  size_t data_start_ = 0;
  std::map<std::string, std::string> metadata_;
  std::vector<TensorRecord> tensors_;
  std::map<std::string, size_t> index_;
};

// Collects tensors, then writes them atomically (a temporary file renamed into place).
class SafeTensorsWriter {
 public:
  void set_metadata(const std::string& key, const std::string& value) { metadata_[key] = value; }
  template <class T>
  void add(const std::string& name, CView<T> v, DType stored = default_dtype<T>());
  void add_raw(const std::string& name, DType dtype, std::vector<int64_t> shape, const void* data,
               size_t bytes);
  std::vector<uint8_t> serialize() const;
  void write(const std::string& path) const;
  // The 8-byte length followed by the JSON header of what has been added so far.
  std::string header() const;

  template <class T>
  static constexpr DType default_dtype();

 private:
  struct Item {
    std::string name;
    DType dtype;
    std::vector<int64_t> shape;
    std::vector<uint8_t> data;
  };
  std::map<std::string, std::string> metadata_;
  std::vector<Item> items_;
};

template <class T>
constexpr DType SafeTensorsWriter::default_dtype() {
  if constexpr (std::is_same_v<T, float>) return DType::F32;
  if constexpr (std::is_same_v<T, double>) return DType::F64;
  if constexpr (std::is_same_v<T, int64_t>) return DType::I64;
  if constexpr (std::is_same_v<T, int32_t>) return DType::I32;
  if constexpr (std::is_same_v<T, uint8_t>) return DType::U8;
  return DType::F32;
}

// Parameter stores <-> files. Loading requires the file to hold exactly the layout's tensors
// (names listed in `ignore_prefixes` are skipped, e.g. tensors that are not parameters); every
// missing, unexpected or wrong-shape tensor is named in the error.
template <class T>
void add_params(SafeTensorsWriter& w, const ParamStore<T>& store, const std::string& prefix = "");
template <class T>
void load_params(const SafeTensorsFile& f, ParamStore<T>& store,
                 const std::vector<std::string>& ignore_prefixes = {}, const std::string& prefix = "");

}  // namespace hoidini::nn

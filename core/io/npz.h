// NumPy's .npy arrays and .npz archives (a zip of .npy entries, stored or deflated), read-only.
//
// Only plain numeric arrays are read: dtypes '<f8', '<f4', '<i8', '<i4', '<u8', '<u4', in C or
// Fortran order. Pickled object arrays ('|O'), structured, string and big-endian dtypes are refused
// with an Error naming the array, so a user's file never runs code or is silently misread.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace hoidini::io {

enum class NpyDType { F8, F4, I8, I4, U8, U4 };
const char* npy_dtype_name(NpyDType d);  // as numpy writes it, e.g. "<f8"
size_t npy_dtype_size(NpyDType d);

struct NpyArray {
  std::string origin;  // names the array in error messages, e.g. "model.npz: key 'f'"
  NpyDType dtype = NpyDType::F8;
  std::vector<int64_t> shape;
  bool fortran_order = false;

  // The raw little-endian elements, in the stored order.
  const uint8_t* data() const { return buffer_.get() + offset_; }
  size_t data_bytes() const { return size_ - offset_; }
  int64_t numel() const;
  bool is_integer() const { return dtype != NpyDType::F8 && dtype != NpyDType::F4; }
  std::string shape_str() const;  // "(10475, 3)"
  // The elements in C (row-major) order converted to T. Integer arrays convert to any T, floating
  // ones only to floating T (truncating vertex positions to ids is always a mistake).
  template <class T>
  std::vector<T> values() const;

 private:
  friend NpyArray parse_npy(std::unique_ptr<uint8_t[]> bytes, size_t size, const std::string& origin);
  std::unique_ptr<uint8_t[]> buffer_;  // the whole .npy file, kept so the data is never copied
  size_t size_ = 0, offset_ = 0;
};

// Parses one .npy file's bytes; `origin` names it in errors.
NpyArray parse_npy(std::span<const uint8_t> bytes, const std::string& origin);
// The same, adopting the buffer.
NpyArray parse_npy(std::unique_ptr<uint8_t[]> bytes, size_t size, const std::string& origin);

// An open .npz archive. Entries are read on demand; a missing key or a broken entry raises an Error
// naming the file and the key.
class NpzFile {
 public:
  explicit NpzFile(const std::string& path);
  ~NpzFile();
  NpzFile(NpzFile&&) noexcept;
  NpzFile& operator=(NpzFile&&) noexcept;

  const std::string& path() const { return path_; }
  const std::vector<std::string>& keys() const { return keys_; }  // entry names without ".npy"
  bool contains(const std::string& key) const;
  NpyArray get(const std::string& key) const;

 private:
  struct Zip;
  std::string path_;
  std::unique_ptr<Zip> zip_;
  std::vector<std::string> keys_;
};

}  // namespace hoidini::io

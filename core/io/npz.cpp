#include "io/npz.h"

#include <unzip.h>

#include <bit>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string_view>
#include <type_traits>
#include <utility>

#include "nn/check.h"

namespace hoidini::io {

static_assert(std::endian::native == std::endian::little, "npy data is read as little-endian");

namespace {

struct DTypeInfo {
  NpyDType d;
  const char* name;
  size_t size;
};
constexpr DTypeInfo kDTypes[] = {{NpyDType::F8, "<f8", 8}, {NpyDType::F4, "<f4", 4},
                                 {NpyDType::I8, "<i8", 8}, {NpyDType::I4, "<i4", 4},
                                 {NpyDType::U8, "<u8", 8}, {NpyDType::U4, "<u4", 4}};

// An .npz entry larger than this is a broken or hostile file (SMPL-X's largest is ~120 MB).
constexpr uint64_t kMaxEntryBytes = 16ull << 30;

// The header is a Python dict literal, e.g. {'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }.
class HeaderParser {
 public:
  HeaderParser(std::string_view s, const std::string& origin) : s_(s), origin_(origin) {}

  void parse(std::string* descr, bool* fortran, std::vector<int64_t>* shape) {
    bool has_descr = false, has_order = false, has_shape = false;
    expect('{');
    while (!eat('}')) {
      const std::string key = string();
      expect(':');
      if (key == "descr") {
        skip_ws();
        if (peek() == '[') fail("a structured dtype is not supported");
        *descr = string();
        has_descr = true;
      } else if (key == "fortran_order") {
        *fortran = boolean();
        has_order = true;
      } else if (key == "shape") {
        *shape = int_tuple();
        has_shape = true;
      } else {
        fail("unknown key '" + key + "'");
      }
      if (!eat(',')) {
        expect('}');
        break;
      }
    }
    if (!has_descr || !has_order || !has_shape) fail("it needs descr, fortran_order and shape");
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    HOI_FAIL(origin_, ": bad .npy header (", what, "): ", s_.substr(0, 200));
  }
  void skip_ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n')) ++i_;
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  bool eat(char c) {
    skip_ws();
    if (peek() != c) return false;
    ++i_;
    return true;
  }
  void expect(char c) {
    if (!eat(c)) fail(std::string("expected '") + c + "'");
  }
  std::string string() {
    skip_ws();
    const char q = peek();
    if (q != '\'' && q != '"') fail("expected a quoted string");
    const size_t end = s_.find(q, i_ + 1);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string out(s_.substr(i_ + 1, end - i_ - 1));
    i_ = end + 1;
    return out;
  }
  bool boolean() {
    skip_ws();
    for (const auto& [word, value] : {std::pair{"True", true}, std::pair{"False", false}})
      if (s_.substr(i_).starts_with(word)) {
        i_ += std::strlen(word);
        return value;
      }
    fail("expected True or False");
  }
  // (), (n,), (n, m), ...; Python 2 numpy wrote longs as "10475L".
  std::vector<int64_t> int_tuple() {
    std::vector<int64_t> out;
    expect('(');
    while (!eat(')')) {
      skip_ws();
      if (peek() < '0' || peek() > '9') fail("shape entries must be non-negative integers");
      int64_t v = 0;
      while (peek() >= '0' && peek() <= '9') {
        if (v > (std::numeric_limits<int64_t>::max() - 9) / 10) fail("shape entry overflows");
        v = v * 10 + (s_[i_++] - '0');
      }
      if (peek() == 'L') ++i_;
      out.push_back(v);
      if (!eat(',')) {
        expect(')');
        break;
      }
    }
    return out;
  }

  std::string_view s_;
  const std::string& origin_;
  size_t i_ = 0;
};

uint32_t read_le(const uint8_t* p, int bytes) {
  uint32_t v = 0;
  for (int k = bytes - 1; k >= 0; --k) v = (v << 8) | p[k];
  return v;
}

template <class T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

}  // namespace

const char* npy_dtype_name(NpyDType d) {
  for (const auto& i : kDTypes)
    if (i.d == d) return i.name;
  return "?";
}

size_t npy_dtype_size(NpyDType d) {
  for (const auto& i : kDTypes)
    if (i.d == d) return i.size;
  return 0;
}

int64_t NpyArray::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

std::string NpyArray::shape_str() const {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

template <class T>
std::vector<T> NpyArray::values() const {
  HOI_CHECK(is_integer() || std::is_floating_point_v<T>, origin, ": holds floating values (",
            npy_dtype_name(dtype), "); expected integers");
  const int64_t n = numel();
  const size_t item = npy_dtype_size(dtype);
  // The Fortran strides of each dimension, to gather a Fortran array in C order.
  std::vector<int64_t> fstride(shape.size(), 1);
  for (size_t d = 1; d < shape.size(); ++d) fstride[d] = fstride[d - 1] * shape[d - 1];
  // Integers keep their exact value or fail: a wrapped id would index the wrong vertex.
  auto convert = [this](auto v, int64_t i) -> T {
    if constexpr (std::is_integral_v<T> && std::is_integral_v<decltype(v)>)
      HOI_CHECK(std::in_range<T>(v), origin, ": element ", i, " = ", v, " does not fit the ", sizeof(T) * 8,
                "-bit integers it is read as");
    return static_cast<T>(v);
  };
  std::vector<T> out(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    int64_t src = i;
    if (fortran_order && shape.size() > 1) {
      src = 0;
      int64_t rem = i;
      for (size_t d = shape.size(); d-- > 0;) {
        src += (rem % shape[d]) * fstride[d];
        rem /= shape[d];
      }
    }
    const uint8_t* p = data() + static_cast<size_t>(src) * item;
    switch (dtype) {
      case NpyDType::F8:
        out[i] = convert(load<double>(p), i);
        break;
      case NpyDType::F4:
        out[i] = convert(load<float>(p), i);
        break;
      case NpyDType::I8:
        out[i] = convert(load<int64_t>(p), i);
        break;
      case NpyDType::I4:
        out[i] = convert(load<int32_t>(p), i);
        break;
      case NpyDType::U8:
        out[i] = convert(load<uint64_t>(p), i);
        break;
      case NpyDType::U4:
        out[i] = convert(load<uint32_t>(p), i);
        break;
    }
  }
  return out;
}

template std::vector<float> NpyArray::values<float>() const;
template std::vector<double> NpyArray::values<double>() const;
template std::vector<int32_t> NpyArray::values<int32_t>() const;
template std::vector<int64_t> NpyArray::values<int64_t>() const;

NpyArray parse_npy(std::unique_ptr<uint8_t[]> buffer, size_t size, const std::string& origin) {
  const std::span<const uint8_t> bytes(buffer.get(), size);
  static constexpr uint8_t kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  HOI_CHECK(bytes.size() >= 10 && std::memcmp(bytes.data(), kMagic, 6) == 0, origin,
            ": not an .npy array (no \\x93NUMPY magic)");
  const int major = bytes[6];
  HOI_CHECK(major >= 1 && major <= 3, origin, ": unsupported .npy format version ", major, ".",
            int{bytes[7]});
  const size_t len_bytes = major == 1 ? 2 : 4;
  HOI_CHECK(bytes.size() >= 8 + len_bytes, origin, ": truncated .npy header");
  const size_t start = 8 + len_bytes;
  const size_t header_len = read_le(bytes.data() + 8, static_cast<int>(len_bytes));
  HOI_CHECK(header_len <= bytes.size() - start, origin, ": .npy header length ", header_len,
            " runs past the end of the data (", bytes.size(), " bytes)");

  NpyArray a;
  a.origin = origin;
  std::string descr;
  HeaderParser(std::string_view(reinterpret_cast<const char*>(bytes.data()) + start, header_len), origin)
      .parse(&descr, &a.fortran_order, &a.shape);
  HOI_CHECK(descr != "|O", origin,
            ": is a pickled Python object array (dtype '|O'); only plain numeric arrays can be read");
  bool known = false;
  for (const auto& i : kDTypes)
    if (descr == i.name) a.dtype = i.d, known = true;
  HOI_CHECK(known, origin, ": unsupported dtype '", descr, "' (supported: <f8 <f4 <i8 <i4 <u8 <u4)");

  const size_t item = npy_dtype_size(a.dtype);
  const size_t available = bytes.size() - start - header_len;
  uint64_t n = 1;
  for (int64_t d : a.shape) {
    HOI_CHECK(d == 0 || n <= std::numeric_limits<uint64_t>::max() / item / static_cast<uint64_t>(d), origin,
              ": shape ", a.shape_str(), " is too large");
    n *= static_cast<uint64_t>(d);
  }
  HOI_CHECK(n * item == available, origin, ": shape ", a.shape_str(), " of ", descr, " needs ", n * item,
            " data bytes, the array has ", available);
  a.buffer_ = std::move(buffer);
  a.size_ = size;
  a.offset_ = start + header_len;
  return a;
}

NpyArray parse_npy(std::span<const uint8_t> bytes, const std::string& origin) {
  auto copy = std::make_unique_for_overwrite<uint8_t[]>(bytes.size());
  std::memcpy(copy.get(), bytes.data(), bytes.size());
  return parse_npy(std::move(copy), bytes.size(), origin);
}

struct NpzFile::Zip {
  unzFile f = nullptr;
  ~Zip() {
    if (f) unzClose(f);
  }
};

NpzFile::NpzFile(const std::string& path) : path_(path), zip_(std::make_unique<Zip>()) {
  HOI_CHECK(std::filesystem::is_regular_file(path), path, ": no such file");
  zip_->f = unzOpen64(path.c_str());
  HOI_CHECK(zip_->f, path, ": not a zip archive (an .npz is a zip of .npy files)");
  for (int r = unzGoToFirstFile(zip_->f); r != UNZ_END_OF_LIST_OF_FILE; r = unzGoToNextFile(zip_->f)) {
    HOI_CHECK(r == UNZ_OK, path, ": corrupt zip directory");
    unz_file_info64 info;
    HOI_CHECK(unzGetCurrentFileInfo64(zip_->f, &info, nullptr, 0, nullptr, 0, nullptr, 0) == UNZ_OK, path,
              ": corrupt zip directory");
    std::string name(info.size_filename, '\0');
    unzGetCurrentFileInfo64(zip_->f, nullptr, name.data(), name.size(), nullptr, 0, nullptr, 0);
    if (name.ends_with(".npy")) keys_.push_back(name.substr(0, name.size() - 4));
  }
}

NpzFile::~NpzFile() = default;
NpzFile::NpzFile(NpzFile&&) noexcept = default;
NpzFile& NpzFile::operator=(NpzFile&&) noexcept = default;

bool NpzFile::contains(const std::string& key) const {
  for (const auto& k : keys_)
    if (k == key) return true;
  return false;
}

NpyArray NpzFile::get(const std::string& key) const {
  const std::string origin = path_ + ": key '" + key + "'";
  if (!contains(key)) {
    std::string have;
    for (const auto& k : keys_) have += (have.empty() ? "" : ", ") + k;
    HOI_FAIL(origin, " is missing (the archive has: ", have.empty() ? "no .npy entries" : have, ")");
  }
  unzFile f = zip_->f;
  HOI_CHECK(unzLocateFile(f, (key + ".npy").c_str(), 1) == UNZ_OK, origin, ": cannot find the zip entry");
  unz_file_info64 info;
  HOI_CHECK(unzGetCurrentFileInfo64(f, &info, nullptr, 0, nullptr, 0, nullptr, 0) == UNZ_OK, origin,
            ": corrupt zip entry");
  HOI_CHECK(info.compression_method == 0 || info.compression_method == Z_DEFLATED, origin,
            ": zip compression method ", info.compression_method,
            " is not supported (stored or deflated only)");
  HOI_CHECK((info.flag & 1) == 0, origin, ": the zip entry is encrypted");
  HOI_CHECK(info.uncompressed_size <= kMaxEntryBytes, origin, ": entry of ", info.uncompressed_size,
            " bytes is too large");
  HOI_CHECK(unzOpenCurrentFile(f) == UNZ_OK, origin, ": cannot open the zip entry");
  const size_t size = static_cast<size_t>(info.uncompressed_size);
  auto bytes = std::make_unique_for_overwrite<uint8_t[]>(size);  // not zeroed: the entry overwrites it
  size_t got = 0;
  int n = 0;
  while (got < size) {
    const size_t chunk = std::min<size_t>(size - got, 1u << 30);
    n = unzReadCurrentFile(f, bytes.get() + got, static_cast<unsigned>(chunk));
    if (n <= 0) break;
    got += static_cast<size_t>(n);
  }
  // One more read must report the end; anything else means the sizes in the archive lie.
  uint8_t extra;
  const bool at_end = n >= 0 && got == size && unzReadCurrentFile(f, &extra, 1) == 0;
  const int closed = unzCloseCurrentFile(f);
  HOI_CHECK(at_end, origin, ": corrupt zip entry (", got, " of ", size, " bytes could be read)");
  HOI_CHECK(closed != UNZ_CRCERROR, origin, ": CRC mismatch (the archive is corrupt)");
  HOI_CHECK(closed == UNZ_OK, origin, ": corrupt zip entry");
  return parse_npy(std::move(bytes), size, origin);
}

}  // namespace hoidini::io

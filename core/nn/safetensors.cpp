#include "nn/safetensors.h"

#include <algorithm>
#include <bit>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "nn/atomic_file.h"

namespace hoidini::nn {

static_assert(std::endian::native == std::endian::little, "safetensors data is little-endian");

namespace {

struct DTypeInfo {
  DType d;
  const char* name;
  size_t size;
};
constexpr DTypeInfo kDTypes[] = {{DType::F16, "F16", 2},   {DType::BF16, "BF16", 2}, {DType::F32, "F32", 4},
                                 {DType::F64, "F64", 8},   {DType::I8, "I8", 1},     {DType::U8, "U8", 1},
                                 {DType::BOOL, "BOOL", 1}, {DType::I16, "I16", 2},   {DType::I32, "I32", 4},
                                 {DType::I64, "I64", 8}};

bool parse_dtype(const std::string& s, DType* out) {
  for (const auto& i : kDTypes)
    if (s == i.name) {
      *out = i.d;
      return true;
    }
  return false;
}

float half_to_float(uint16_t h) {
  const uint32_t sign = (h & 0x8000u) << 16, exp = (h >> 10) & 0x1f, mant = h & 0x3ffu;
  uint32_t bits;
  if (exp == 0) {
    if (mant == 0) {
      bits = sign;
    } else {  // subnormal: renormalise
      int e = -1;
      uint32_t m = mant;
      do {
        ++e;
        m <<= 1;
      } while (!(m & 0x400u));
      bits = sign | (static_cast<uint32_t>(127 - 15 - e) << 23) | ((m & 0x3ffu) << 13);
    }
  } else if (exp == 31) {
    bits = sign | 0x7f800000u | (mant << 13);
  } else {
    bits = sign | ((exp + 127 - 15) << 23) | (mant << 13);
  }
  return std::bit_cast<float>(bits);
}

template <class T>
T load_element(const uint8_t* p, DType d) {
  auto rd = [p]<class U>(U) {
    U v;
    std::memcpy(&v, p, sizeof(U));
    return v;
  };
  switch (d) {
    case DType::F16:
      return static_cast<T>(half_to_float(rd(uint16_t{})));
    case DType::BF16:
      return static_cast<T>(std::bit_cast<float>(static_cast<uint32_t>(rd(uint16_t{})) << 16));
    case DType::F32:
      return static_cast<T>(rd(float{}));
    case DType::F64:
      return static_cast<T>(rd(double{}));
    case DType::I8:
      return static_cast<T>(rd(int8_t{}));
    case DType::U8:
      return static_cast<T>(rd(uint8_t{}));
    case DType::BOOL:
      return static_cast<T>(rd(uint8_t{}) != 0);
    case DType::I16:
      return static_cast<T>(rd(int16_t{}));
    case DType::I32:
      return static_cast<T>(rd(int32_t{}));
    case DType::I64:
      return static_cast<T>(rd(int64_t{}));
  }
  return T{};
}

bool is_floating(DType d) {
  return d == DType::F16 || d == DType::BF16 || d == DType::F32 || d == DType::F64;
}

std::string shape_str(const std::vector<int64_t>& s) {
  std::string r = "[";
  for (size_t i = 0; i < s.size(); ++i) r += (i ? ", " : "") + std::to_string(s[i]);
  return r + "]";
}

}  // namespace

const char* dtype_name(DType d) {
  for (const auto& i : kDTypes)
    if (i.d == d) return i.name;
  return "?";
}
size_t dtype_size(DType d) {
  for (const auto& i : kDTypes)
    if (i.d == d) return i.size;
  return 0;
}

int64_t TensorRecord::numel() const {
  int64_t n = 1;
  for (int64_t v : shape) n *= v;
  return n;
}

SafeTensorsFile SafeTensorsFile::read(const std::string& path, const SafeTensorsLimits& limits) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  HOI_CHECK(!ec, path, ": cannot read (", ec.message(), ")");
  HOI_CHECK(size <= limits.max_file_bytes, path, ": file is ", size, " bytes, over the limit of ",
            limits.max_file_bytes);
  std::ifstream in(path, std::ios::binary);
  HOI_CHECK(in, path, ": cannot open");
  std::vector<uint8_t> bytes(size);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  HOI_CHECK(in.gcount() == static_cast<std::streamsize>(size), path, ": short read");
  return parse(std::move(bytes), path, limits);
}

SafeTensorsFile SafeTensorsFile::parse(std::vector<uint8_t> bytes, const std::string& origin,
                                       const SafeTensorsLimits& limits) {
  SafeTensorsFile f;
  f.origin_ = origin;
  const std::string& o = origin;
  HOI_CHECK(bytes.size() >= 8, o, ": truncated safetensors file (", bytes.size(),
            " bytes; the header length alone takes 8)");
  uint64_t header_len;
  std::memcpy(&header_len, bytes.data(), 8);
  HOI_CHECK(header_len <= limits.max_header_bytes, o, ": header length ", header_len,
            " is over the limit of ", limits.max_header_bytes, " bytes");
  HOI_CHECK(header_len <= bytes.size() - 8, o, ": header length ", header_len,
            " runs past the end of the file (", bytes.size(), " bytes)");
  f.data_start_ = 8 + header_len;
  const uint64_t data_bytes = bytes.size() - f.data_start_;

  nlohmann::json header;
  try {
    header =
        nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + static_cast<std::ptrdiff_t>(f.data_start_));
  } catch (const nlohmann::json::exception& e) {
    HOI_FAIL(o, ": header is not valid JSON (", e.what(), ")");
  }
  HOI_CHECK(header.is_object(), o, ": header is not a JSON object");

  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    const auto& v = it.value();
    if (name == "__metadata__") {
      HOI_CHECK(v.is_object(), o, ": __metadata__ is not an object");
      for (auto m = v.begin(); m != v.end(); ++m) {
        HOI_CHECK(m.value().is_string(), o, ": __metadata__ value '", m.key(), "' is not a string");
        f.metadata_[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    HOI_CHECK(v.is_object(), o, ": tensor '", name, "': entry is not an object");
    TensorRecord r;
    r.name = name;
    const auto dt = v.find("dtype");
    HOI_CHECK(dt != v.end() && dt->is_string(), o, ": tensor '", name, "': missing dtype");
    HOI_CHECK(parse_dtype(dt->get<std::string>(), &r.dtype), o, ": tensor '", name, "': unknown dtype '",
              dt->get<std::string>(), "'");
    const auto sh = v.find("shape");
    HOI_CHECK(sh != v.end() && sh->is_array(), o, ": tensor '", name, "': missing shape");
    HOI_CHECK(sh->size() <= 8, o, ": tensor '", name, "': rank ", sh->size(), " is too large");
    uint64_t numel = 1;
    for (const auto& d : *sh) {
      HOI_CHECK(d.is_number_unsigned() || (d.is_number_integer() && d.get<int64_t>() >= 0), o, ": tensor '",
                name, "': shape entries must be non-negative integers");
      const uint64_t dim = d.get<uint64_t>();
      HOI_CHECK(dim == 0 || numel <= std::numeric_limits<uint64_t>::max() / 16 / dim, o, ": tensor '", name,
                "': shape overflows");
      numel *= dim;
      r.shape.push_back(static_cast<int64_t>(dim));
    }
    const auto off = v.find("data_offsets");
    HOI_CHECK(off != v.end() && off->is_array() && off->size() == 2 && (*off)[0].is_number_unsigned() &&
                  (*off)[1].is_number_unsigned(),
              o, ": tensor '", name, "': data_offsets must be two non-negative integers");
    r.begin = (*off)[0].get<uint64_t>();
    r.end = (*off)[1].get<uint64_t>();
    HOI_CHECK(r.begin <= r.end, o, ": tensor '", name, "': data_offsets [", r.begin, ", ", r.end,
              "] are reversed");
    HOI_CHECK(r.end <= data_bytes, o, ": tensor '", name, "': data_offsets [", r.begin, ", ", r.end,
              "] run past the data section (", data_bytes, " bytes)");
    HOI_CHECK(r.end - r.begin == numel * dtype_size(r.dtype), o, ": tensor '", name, "': shape ",
              shape_str(r.shape), " of ", dtype_name(r.dtype), " needs ", numel * dtype_size(r.dtype),
              " bytes but data_offsets span ", r.end - r.begin);
    f.tensors_.push_back(std::move(r));
  }

  // Byte ranges must not overlap (the format also requires them to tile the data section). Ties on
  // begin sort the shorter range first: an empty tensor at the offset where the next one starts is
  // valid (the writer produces it), and must not be compared against that tensor's end.
  std::vector<const TensorRecord*> order;
  for (const auto& r : f.tensors_) order.push_back(&r);
  std::sort(order.begin(), order.end(),
            [](auto* a, auto* b) { return a->begin != b->begin ? a->begin < b->begin : a->end < b->end; });
  for (size_t i = 1; i < order.size(); ++i)
    HOI_CHECK(order[i]->begin >= order[i - 1]->end, o, ": tensors '", order[i - 1]->name, "' and '",
              order[i]->name, "' overlap at byte offset ", order[i]->begin);

  for (size_t i = 0; i < f.tensors_.size(); ++i) f.index_[f.tensors_[i].name] = i;
  f.bytes_ = std::move(bytes);
  return f;
}

const TensorRecord* SafeTensorsFile::find(const std::string& name) const {
  auto it = index_.find(name);
  return it == index_.end() ? nullptr : &tensors_[it->second];
}

const TensorRecord& SafeTensorsFile::get(const std::string& name) const {
  const TensorRecord* r = find(name);
  HOI_CHECK(r, origin_, ": no tensor named '", name, "'");
  return *r;
}

template <class T>
std::vector<T> SafeTensorsFile::values(const std::string& name) const {
  const TensorRecord& r = get(name);
  if constexpr (!std::is_floating_point_v<T>)
    HOI_CHECK(!is_floating(r.dtype), origin_, ": tensor '", name, "' is ", dtype_name(r.dtype),
              ", expected an integer dtype");
  std::vector<T> out(static_cast<size_t>(r.numel()));
  const size_t es = dtype_size(r.dtype);
  const uint8_t* p = bytes_.data() + data_start_ + r.begin;
  for (size_t i = 0; i < out.size(); ++i) out[i] = load_element<T>(p + i * es, r.dtype);
  return out;
}

template <class T>
void SafeTensorsFile::copy_to(const std::string& name, View<T> out) const {
  const TensorRecord& r = get(name);
  HOI_CHECK(std::is_floating_point_v<T> == is_floating(r.dtype), origin_, ": tensor '", name, "' is ",
            dtype_name(r.dtype), ", expected ",
            std::is_floating_point_v<T> ? "a floating-point" : "an integer", " dtype");
  HOI_CHECK(r.numel() == out.numel() && static_cast<int>(r.shape.size()) == out.shape.rank, origin_,
            ": tensor '", name, "' has shape ", shape_str(r.shape), ", expected ", out.shape.str());
  for (int i = 0; i < out.shape.rank; ++i)
    HOI_CHECK(r.shape[i] == out.shape.dims[i], origin_, ": tensor '", name, "' has shape ",
              shape_str(r.shape), ", expected ", out.shape.str());
  const size_t es = dtype_size(r.dtype);
  const uint8_t* p = bytes_.data() + data_start_ + r.begin;
  if (r.dtype == SafeTensorsWriter::default_dtype<T>()) {
    std::memcpy(out.data, p, r.end - r.begin);
    return;
  }
  for (int64_t i = 0; i < out.numel(); ++i) out.data[i] = load_element<T>(p + i * es, r.dtype);
}

template <class T>
void SafeTensorsWriter::add(const std::string& name, CView<T> v, DType stored) {
  std::vector<int64_t> shape(v.shape.dims.begin(), v.shape.dims.begin() + v.shape.rank);
  if (stored == default_dtype<T>()) {
    add_raw(name, stored, shape, v.data, sizeof(T) * v.numel());
    return;
  }
  HOI_CHECK(stored == DType::F32 || stored == DType::F64 || stored == DType::I64 || stored == DType::I32,
            "tensor '", name, "': cannot store as ", dtype_name(stored));
  std::vector<uint8_t> buf(dtype_size(stored) * v.numel());
  for (int64_t i = 0; i < v.numel(); ++i) {
    uint8_t* p = buf.data() + i * dtype_size(stored);
    switch (stored) {
      case DType::F32: {
        float x = static_cast<float>(v.data[i]);
        std::memcpy(p, &x, 4);
        break;
      }
      case DType::F64: {
        double x = static_cast<double>(v.data[i]);
        std::memcpy(p, &x, 8);
        break;
      }
      case DType::I64: {
        int64_t x = static_cast<int64_t>(v.data[i]);
        std::memcpy(p, &x, 8);
        break;
      }
      default: {
        int32_t x = static_cast<int32_t>(v.data[i]);
        std::memcpy(p, &x, 4);
        break;
      }
    }
  }
  add_raw(name, stored, shape, buf.data(), buf.size());
}

void SafeTensorsWriter::add_raw(const std::string& name, DType dtype, std::vector<int64_t> shape,
                                const void* data, size_t bytes) {
  HOI_CHECK(name != "__metadata__", "'__metadata__' is reserved");
  for (const auto& it : items_) HOI_CHECK(it.name != name, "tensor '", name, "' added twice");
  int64_t numel = 1;
  for (int64_t d : shape) numel *= d;
  HOI_CHECK(static_cast<size_t>(numel) * dtype_size(dtype) == bytes, "tensor '", name,
            "': byte count mismatch");
  const auto* p = static_cast<const uint8_t*>(data);
  items_.push_back({name, dtype, std::move(shape), std::vector<uint8_t>(p, p + bytes)});
}

std::string SafeTensorsWriter::header() const {
  nlohmann::ordered_json h = nlohmann::ordered_json::object();
  if (!metadata_.empty()) h["__metadata__"] = metadata_;
  uint64_t offset = 0;
  for (const auto& it : items_) {
    h[it.name] = {{"dtype", dtype_name(it.dtype)},
                  {"shape", it.shape},
                  {"data_offsets", {offset, offset + it.data.size()}}};
    offset += it.data.size();
  }
  std::string text = h.dump();
  text.append((8 - text.size() % 8) % 8,
              ' ');  // keeps the data section 8-byte aligned, as the format recommends
  const uint64_t n = text.size();
  return std::string(reinterpret_cast<const char*>(&n), 8) + text;
}

std::vector<uint8_t> SafeTensorsWriter::serialize() const {
  const std::string h = header();
  std::vector<uint8_t> out(h.begin(), h.end());
  for (const auto& it : items_) out.insert(out.end(), it.data.begin(), it.data.end());
  return out;
}

void SafeTensorsWriter::write(const std::string& path) const {
  // Streamed from the added tensors (no serialised copy is built).
  write_file_atomically(path, [&](std::ostream& out) {
    const std::string h = header();
    out.write(h.data(), static_cast<std::streamsize>(h.size()));
    for (const auto& it : items_)
      out.write(reinterpret_cast<const char*>(it.data.data()), static_cast<std::streamsize>(it.data.size()));
  });
}

template <class T>
void add_params(SafeTensorsWriter& w, const ParamStore<T>& store, const std::string& prefix) {
  for (size_t i = 0; i < store.layout().entries().size(); ++i)
    w.add<T>(prefix + store.layout().entries()[i].name, store.at(i), DType::F32);
}

template <class T>
void load_params(const SafeTensorsFile& f, ParamStore<T>& store,
                 const std::vector<std::string>& ignore_prefixes, const std::string& prefix) {
  std::vector<std::string> missing, unexpected, problems;
  for (size_t i = 0; i < store.layout().entries().size(); ++i) {
    const ParamInfo& e = store.layout().entries()[i];
    const std::string name = prefix + e.name;
    if (!f.find(name)) {
      missing.push_back("'" + name + "' " + e.shape.str());
      continue;
    }
    try {
      f.copy_to<T>(name, store.at(i));
    } catch (const Error& err) {
      problems.push_back(err.what());
    }
  }
  for (const auto& r : f.tensors()) {
    if (r.name.rfind(prefix, 0) != 0) continue;
    bool ignored = false;
    for (const auto& p : ignore_prefixes) ignored |= r.name.rfind(p, 0) == 0;
    if (!ignored && !store.layout().find(r.name.substr(prefix.size())))
      unexpected.push_back("'" + r.name + "'");
  }
  if (missing.empty() && unexpected.empty() && problems.empty()) return;
  auto join = [](const std::vector<std::string>& v, size_t most = 8) {
    std::string s;
    for (size_t i = 0; i < v.size() && i < most; ++i) s += (i ? ", " : "") + v[i];
    if (v.size() > most) s += ", ... (" + std::to_string(v.size()) + " in all)";
    return s;
  };
  std::string msg = f.origin() + ": does not match the model:";
  if (!missing.empty()) msg += " missing tensors " + join(missing) + ";";
  if (!unexpected.empty()) msg += " unexpected tensors " + join(unexpected) + ";";
  if (!problems.empty()) msg += " " + join(problems, 4) + ";";
  msg.pop_back();
  throw Error(msg);
}

#define HOI_INSTANTIATE(T)                                                      \
  template std::vector<T> SafeTensorsFile::values<T>(const std::string&) const; \
  template void SafeTensorsFile::copy_to<T>(const std::string&, View<T>) const; \
  template void SafeTensorsWriter::add<T>(const std::string&, CView<T>, DType);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
HOI_INSTANTIATE(int64_t)
HOI_INSTANTIATE(int32_t)
#undef HOI_INSTANTIATE
template std::vector<uint8_t> SafeTensorsFile::values<uint8_t>(const std::string&) const;
template void add_params<float>(SafeTensorsWriter&, const ParamStore<float>&, const std::string&);
template void add_params<double>(SafeTensorsWriter&, const ParamStore<double>&, const std::string&);
template void load_params<float>(const SafeTensorsFile&, ParamStore<float>&, const std::vector<std::string>&,
                                 const std::string&);
template void load_params<double>(const SafeTensorsFile&, ParamStore<double>&,
                                  const std::vector<std::string>&, const std::string&);

}  // namespace hoidini::nn

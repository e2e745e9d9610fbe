// The safetensors reader and writer: round trips, parameter stores, dtype conversion, and hostile
// input. A malformed file must end in hoidini::Error naming what is wrong, never in a crash, a hang
// or another exception type; the fuzz tests below check that over thousands of seeded corruptions.
#include <gtest/gtest.h>

#include "support/errors.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "nn/rng.h"
#include "nn/safetensors.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nn::CView;
using nn::DType;
using nn::SafeTensorsFile;
using nn::SafeTensorsWriter;
using nn::Shape;
using nn::View;

// Parses and, on success, reads every tensor. True if it parsed, false if it threw hoidini::Error;
// anything else thrown fails the test.
bool parses(std::vector<uint8_t> bytes, const nn::SafeTensorsLimits& limits = {}) {
  try {
    const SafeTensorsFile f = SafeTensorsFile::parse(std::move(bytes), "fuzz", limits);
    for (const auto& r : f.tensors()) {
      const std::vector<double> v = f.values<double>(r.name);
      EXPECT_EQ(static_cast<int64_t>(v.size()), r.numel()) << r.name;
    }
    return true;
  } catch (const Error&) {
    return false;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw something other than hoidini::Error: " << e.what();
  } catch (...) {
    ADD_FAILURE() << "threw a non-standard exception";
  }
  return false;
}

// The message of the Error that parsing throws ("" if it parses).
std::string parse_error(std::vector<uint8_t> bytes) {
  try {
    SafeTensorsFile::parse(std::move(bytes));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A file from a raw header string and a data section of `data_bytes` bytes.
std::vector<uint8_t> with_header(const std::string& header, size_t data_bytes) {
  std::vector<uint8_t> out(8 + header.size() + data_bytes, 0x3f);
  const uint64_t n = header.size();
  std::memcpy(out.data(), &n, 8);
  std::memcpy(out.data() + 8, header.data(), header.size());
  return out;
}

uint64_t header_length(const std::vector<uint8_t>& bytes) {
  uint64_t n;
  std::memcpy(&n, bytes.data(), 8);
  return n;
}

// A small valid file: metadata and one tensor of each dtype the writer stores natively.
std::vector<uint8_t> small_file() {
  SafeTensorsWriter w;
  w.set_metadata("format", "pt");
  const float a[6] = {1.5f, -2.f, 0.25f, 3.f, -0.5f, 8.f};
  const int64_t b[2] = {-7, 1ll << 40};
  const double c = -0.125;
  const uint8_t d[3] = {0, 7, 255};
  w.add<float>("a", CView<float>(a, {2, 3}));
  w.add<int64_t>("b", CView<int64_t>(b, {2}));
  w.add<double>("c", CView<double>(&c, Shape{}));
  w.add_raw("d", DType::U8, {3}, d, 3);
  return w.serialize();
}

TEST(SafeTensors, RoundTrip) {
  SafeTensorsWriter w;
  const std::string tricky = "quote \" backslash \\ newline \n unicode na\xc3\xafve \xe2\x9c\x93";
  w.set_metadata("config", "{\"dim\": 16}");
  w.set_metadata("tricky", tricky);
  const std::vector<float> f32 = {1.f, -2.5f, 3.25f, 1e-30f, -0.f, 7.f};
  const std::vector<double> f64 = {M_PI, -1e300, 5e-324};
  const std::vector<int64_t> i64 = {std::numeric_limits<int64_t>::min(), -1, 0,
                                    std::numeric_limits<int64_t>::max()};
  const std::vector<int32_t> i32 = {std::numeric_limits<int32_t>::min(), 42};
  const std::vector<uint8_t> u8 = {0, 1, 128, 255};
  const double scalar = 2.75;
  w.add<float>("f32", CView<float>(f32.data(), {2, 3}));
  w.add<double>("f64", CView<double>(f64.data(), {3}));
  w.add<int64_t>("i64", CView<int64_t>(i64.data(), {2, 1, 2}));
  w.add<int32_t>("i32", CView<int32_t>(i32.data(), {2}));
  w.add_raw("u8", DType::U8, {4}, u8.data(), u8.size());
  w.add<float>("empty", CView<float>(nullptr, {0, 3}));
  w.add<double>("scalar", CView<double>(&scalar, Shape{}));

  const std::string path = work_dir("safetensors") + "/round_trip.safetensors";
  w.write(path);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  const SafeTensorsFile f = SafeTensorsFile::read(path);
  EXPECT_EQ(f.origin(), path);
  EXPECT_EQ(f.metadata().at("config"), "{\"dim\": 16}");
  EXPECT_EQ(f.metadata().at("tricky"), tricky);
  EXPECT_EQ(f.tensors().size(), 7u);

  EXPECT_EQ(f.get("f32").dtype, DType::F32);
  EXPECT_EQ(f.get("f32").shape, (std::vector<int64_t>{2, 3}));
  const auto rf32 = f.values<float>("f32");
  EXPECT_EQ(std::memcmp(rf32.data(), f32.data(), f32.size() * 4), 0);  // bitwise, -0 included
  EXPECT_EQ(f.get("f64").dtype, DType::F64);
  EXPECT_EQ(f.values<double>("f64"), f64);
  EXPECT_EQ(f.get("i64").shape, (std::vector<int64_t>{2, 1, 2}));
  EXPECT_EQ(f.values<int64_t>("i64"), i64);
  EXPECT_EQ(f.get("i32").dtype, DType::I32);
  EXPECT_EQ(f.values<int32_t>("i32"), i32);
  EXPECT_EQ(f.get("u8").dtype, DType::U8);
  EXPECT_EQ(f.values<uint8_t>("u8"), u8);
  EXPECT_EQ(f.get("empty").shape, (std::vector<int64_t>{0, 3}));
  EXPECT_TRUE(f.values<float>("empty").empty());
  EXPECT_TRUE(f.get("scalar").shape.empty());
  EXPECT_EQ(f.values<double>("scalar"), std::vector<double>{scalar});
  double out = 0;
  f.copy_to<double>("scalar", View<double>(&out, Shape{}));
  EXPECT_EQ(out, scalar);

  EXPECT_EQ(f.find("nothing"), nullptr);
  try {
    f.get("nothing");
    ADD_FAILURE() << "get() of a missing tensor did not throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'nothing'"), std::string::npos) << e.what();
  }
}

// An empty tensor shares its offset with the next tensor's start; whatever the name order, the
// file the writer produced must read back (the overlap check once rejected it).
TEST(SafeTensors, EmptyTensorSharingAnOffset) {
  const float x[2] = {1.f, 2.f};
  for (const char* empty_name : {"a_empty", "z_empty"}) {
    SCOPED_TRACE(empty_name);
    SafeTensorsWriter w;
    w.add<float>(empty_name, CView<float>(nullptr, {0}));
    w.add<float>("m", CView<float>(x, {2}));
    w.add<float>(std::string(empty_name) + "2", CView<float>(nullptr, {3, 0}));
    const SafeTensorsFile f = SafeTensorsFile::parse(w.serialize());
    EXPECT_EQ(f.values<float>("m"), (std::vector<float>{1.f, 2.f}));
  }
  // An empty range strictly inside another tensor's bytes is not a valid layout.
  EXPECT_NE(parse_error(with_header(R"({"m":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                                    R"("e":{"dtype":"F32","shape":[0],"data_offsets":[4,4]}})",
                                    8)),
            "");
}

TEST(SafeTensors, WriterRejectsBadInput) {
  SafeTensorsWriter w;
  const float x = 1.f;
  w.add<float>("t", CView<float>(&x, {1}));
  EXPECT_THROW(w.add<float>("t", CView<float>(&x, {1})), Error);
  EXPECT_THROW(w.add<float>("__metadata__", CView<float>(&x, {1})), Error);
  EXPECT_THROW(w.add_raw("u", DType::F32, {2}, &x, 4), Error);
  EXPECT_THROW(w.write(work_dir("safetensors") + "/no/such/dir/file.safetensors"), Error);
}

TEST(SafeTensors, ReadMissingFileAndDirectory) {
  const std::string dir = work_dir("safetensors");
  for (const std::string& path : {dir + "/does_not_exist.safetensors", dir}) {
    try {
      SafeTensorsFile::read(path);
      ADD_FAILURE() << path << ": read did not throw";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
}

nn::ParamLayout test_layout() {
  nn::ParamLayout l;
  l.add("enc.weight", {3, 4});
  l.add("enc.bias", {3});
  l.add("bn.running_mean", {3}, /*trainable=*/false);
  l.add("gain", Shape{});
  return l;
}

template <class T>
nn::ParamStore<T> random_store(uint64_t seed) {
  nn::ParamStore<T> s(test_layout());
  nn::Rng rng(seed);
  for (size_t i = 0; i < s.layout().entries().size(); ++i)
    for (T& x : s.at(i)) x = static_cast<T>(rng.normal());
  return s;
}

TEST(SafeTensors, ParamStoreSaveLoad) {
  const auto src = random_store<float>(1);
  SafeTensorsWriter w;
  nn::add_params(w, src, "model.");
  const float other = 5.f;
  w.add<float>("optim.lr", CView<float>(&other, {1}));  // outside the prefix: not the model's
  const SafeTensorsFile f = SafeTensorsFile::parse(w.serialize());
  nn::ParamStore<float> dst(test_layout());
  nn::load_params(f, dst, {}, "model.");
  EXPECT_EQ(std::memcmp(dst.data(), src.data(), sizeof(float) * src.size()), 0);

  // A double store is saved as F32 and comes back rounded to float.
  const auto dsrc = random_store<double>(2);
  SafeTensorsWriter wd;
  nn::add_params(wd, dsrc);
  EXPECT_EQ(SafeTensorsFile::parse(wd.serialize()).get("enc.weight").dtype, DType::F32);
  nn::ParamStore<double> ddst(test_layout());
  nn::load_params(SafeTensorsFile::parse(wd.serialize()), ddst);
  for (size_t i = 0; i < test_layout().entries().size(); ++i)
    for (int64_t k = 0; k < dsrc.at(i).numel(); ++k)
      EXPECT_EQ(ddst.at(i)[k], static_cast<double>(static_cast<float>(dsrc.at(i)[k])));
}

// The Error of load_params for a file built by `fill`; the file always holds every parameter
// unless fill leaves one out.
template <class Fill>
std::string load_error(Fill fill, const std::vector<std::string>& ignore = {}) {
  const auto src = random_store<float>(3);
  SafeTensorsWriter w;
  fill(w, src);
  nn::ParamStore<float> dst(test_layout());
  try {
    nn::load_params(SafeTensorsFile::parse(w.serialize(), "ckpt"), dst, ignore);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void add_all_but(SafeTensorsWriter& w, const nn::ParamStore<float>& s, const std::string& skip) {
  for (size_t i = 0; i < s.layout().entries().size(); ++i)
    if (s.layout().entries()[i].name != skip) w.add<float>(s.layout().entries()[i].name, s.at(i));
}

TEST(SafeTensors, LoadParamsErrorsNameTheTensor) {
  const float buf[12] = {};
  std::string e = load_error([](auto& w, const auto& s) { add_all_but(w, s, "enc.bias"); });
  EXPECT_TRUE(contains(e, "missing") && contains(e, "'enc.bias'") && !contains(e, "enc.weight")) << e;

  e = load_error([](auto& w, const auto& s) {
    add_all_but(w, s, "");
    const float x = 1.f;
    w.template add<float>("extra.thing", CView<float>(&x, {1}));
  });
  EXPECT_TRUE(contains(e, "unexpected") && contains(e, "'extra.thing'")) << e;
  e = load_error(
      [](auto& w, const auto& s) {
        add_all_but(w, s, "");
        const float x = 1.f;
        w.template add<float>("extra.thing", CView<float>(&x, {1}));
      },
      {"extra."});
  EXPECT_EQ(e, "");

  for (const Shape& bad : {Shape{4, 3}, Shape{12}, Shape{3, 4, 1}}) {
    e = load_error([&](auto& w, const auto& s) {
      add_all_but(w, s, "enc.weight");
      w.template add<float>("enc.weight", CView<float>(buf, bad));
    });
    EXPECT_TRUE(contains(e, "'enc.weight'") && contains(e, bad.str())) << e;
  }

  e = load_error([&](auto& w, const auto& s) {
    add_all_but(w, s, "enc.bias");
    const int64_t ints[3] = {1, 2, 3};
    w.template add<int64_t>("enc.bias", CView<int64_t>(ints, {3}));
  });
  EXPECT_TRUE(contains(e, "'enc.bias'") && contains(e, "I64")) << e;
}

TEST(SafeTensors, DTypeConversion) {
  SafeTensorsWriter w;
  // F16: 1, -2, 65504 (max), 2^-24 (smallest subnormal), 1023 * 2^-24 (largest subnormal),
  // 2^-14 (smallest normal), -0, +inf, -inf, NaN.
  const uint16_t f16[] = {0x3C00, 0xC000, 0x7BFF, 0x0001, 0x03FF, 0x0400, 0x8000, 0x7C00, 0xFC00, 0x7E00};
  const float f16_want[] = {1.f,      -2.f, 65504.f,  0x1p-24f,  1023 * 0x1p-24f,
                            0x1p-14f, -0.f, INFINITY, -INFINITY, NAN};
  // BF16: 1, -2.5, 3.140625, 2^-133 (subnormal), +inf.
  const uint16_t bf16[] = {0x3F80, 0xC020, 0x4049, 0x0001, 0x7F80};
  const float bf16_want[] = {1.f, -2.5f, 3.140625f, 0x1p-133f, INFINITY};
  const double f64[] = {0.1, -1e10, 1e-50, 3.0};
  const int32_t i32[] = {-3, 1 << 24};
  w.add_raw("f16", DType::F16, {10}, f16, sizeof f16);
  w.add_raw("bf16", DType::BF16, {5}, bf16, sizeof bf16);
  w.add<double>("f64", CView<double>(f64, {4}));
  w.add<int32_t>("i32", CView<int32_t>(i32, {2}));
  const SafeTensorsFile f = SafeTensorsFile::parse(w.serialize());

  float h[10];
  f.copy_to<float>("f16", View<float>(h, {10}));
  for (int i = 0; i < 10; ++i) {
    if (std::isnan(f16_want[i])) {
      EXPECT_TRUE(std::isnan(h[i])) << i;
    } else {
      EXPECT_EQ(std::bit_cast<uint32_t>(h[i]), std::bit_cast<uint32_t>(f16_want[i])) << i << ": " << h[i];
    }
  }
  const auto b = f.values<float>("bf16");
  for (int i = 0; i < 5; ++i) EXPECT_EQ(b[i], bf16_want[i]) << i;
  float d[4];
  f.copy_to<float>("f64", View<float>(d, {4}));
  for (int i = 0; i < 4; ++i) EXPECT_EQ(d[i], static_cast<float>(f64[i])) << i;
  EXPECT_EQ(d[2], 0.f);
  EXPECT_EQ(f.values<float>("i32"), (std::vector<float>{-3.f, 16777216.f}));

  // Floats never silently become integers, and integers never fill a parameter.
  EXPECT_THROW(f.values<int64_t>("f64"), Error);
  float p[2];
  EXPECT_THROW(f.copy_to<float>("i32", View<float>(p, {2})), Error);
}

TEST(SafeTensors, HeaderErrorsAreReported) {
  const std::string ok = R"({"blk.0.w":{"dtype":"F32","shape":[2,2],"data_offsets":[0,16]}})";
  EXPECT_EQ(parse_error(with_header(ok, 16)), "");
  // Each entry: header, data bytes; the error must name the tensor.
  const std::vector<std::pair<std::string, size_t>> tensor_errors = {
      {R"({"blk.0.w":{"dtype":"F33","shape":[2,2],"data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"dtype":5,"shape":[2,2],"data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"shape":[2,2],"data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[-2,-2],"data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[2.0,2],"data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":"2,2","data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[18446744073709551615],"data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[4294967296,4294967296],"data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[1e300],"data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[1,1,1,1,1,1,1,1,4],"data_offsets":[0,16]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[2,2],"data_offsets":[16,0]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[2,2],"data_offsets":[4,20]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[2,2],"data_offsets":[0,12]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[2,2],"data_offsets":[-1,15]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[2,2],"data_offsets":[0.0,16.0]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[2,2],"data_offsets":[0,16,32]}})", 32},
      {R"({"blk.0.w":{"dtype":"F32","shape":[2,2],"data_offsets":[0,18446744073709551615]}})", 16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[2,2]}})", 16},
      {R"({"blk.0.w":5})", 16},
      {R"({"blk.0.w":"F32"})", 16},
      {R"({"blk.0.w":[0,16]})", 16},
      {R"({"blk.0.w":null})", 16},
      // Overlapping ranges (also identical ones).
      {R"({"blk.0.w":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
       R"("blk.1.w":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
       16},
      {R"({"blk.0.w":{"dtype":"F32","shape":[4],"data_offsets":[0,16]},)"
       R"("blk.1.w":{"dtype":"F32","shape":[4],"data_offsets":[0,16]}})",
       16},
  };
  for (const auto& [header, n] : tensor_errors) {
    const std::string e = parse_error(with_header(header, n));
    EXPECT_TRUE(contains(e, "'blk.0.w'")) << header << " -> \"" << e << "\"";
  }
  const std::vector<std::pair<std::string, std::string>> file_errors = {
      {R"({"__metadata__":{"k":1}})", "'k'"},
      {R"({"__metadata__":{"k":null}})", "'k'"},
      {R"({"__metadata__":{"k":{"x":"y"}}})", "'k'"},
      {R"({"__metadata__":{"k":["a"]}})", "'k'"},
      {R"({"__metadata__":"str"})", "__metadata__"},
      {R"({"__metadata__":[]})", "__metadata__"},
      {R"([])", "not a JSON object"},
      {R"("x")", "not a JSON object"},
      {R"(5)", "not a JSON object"},
      {"", "not valid JSON"},
      {"{", "not valid JSON"},
      {"{}}", "not valid JSON"},
      {"{\"\xff\":{}}", "not valid JSON"},
      {std::string("{\"a\0b\":{}}", 9), "not valid JSON"},
  };
  for (const auto& [header, part] : file_errors) {
    const std::string e = parse_error(with_header(header, 0));
    EXPECT_TRUE(contains(e, part)) << header << " -> \"" << e << "\"";
  }
  // Valid oddities.
  EXPECT_EQ(parse_error(with_header("{}", 0)), "");
  EXPECT_EQ(parse_error(with_header(R"({"__metadata__":{}})", 0)), "");
  EXPECT_EQ(parse_error(with_header(R"({"s":{"dtype":"I32","shape":[],"data_offsets":[0,4],"x":1}})", 4)),
            "");
  EXPECT_EQ(parse_error(with_header(R"({"z":{"dtype":"BOOL","shape":[1099511627776,0],)"
                                    R"("data_offsets":[3,3]}})",
                                    4)),
            "");
}

TEST(SafeTensors, LengthsAndLimits) {
  const auto good = small_file();
  ASSERT_TRUE(parses(good));
  // Every proper prefix of the file is rejected.
  for (size_t n = 0; n < good.size(); ++n)
    EXPECT_FALSE(parses(std::vector<uint8_t>(good.begin(), good.begin() + n))) << "truncated to " << n;
  // The header-length field is checked against the limit before anything is read.
  nn::SafeTensorsLimits tight;
  tight.max_header_bytes = header_length(good) - 1;
  const std::string e = [&] {
    try {
      SafeTensorsFile::parse(good, "x", tight);
    } catch (const Error& err) {
      return std::string(err.what());
    }
    return std::string();
  }();
  EXPECT_TRUE(contains(e, "over the limit")) << e;
  // A data section longer than the tensors need is tolerated (the format asks for tiling, but
  // trailing bytes are harmless); 1 MiB of it still parses quickly.
  auto longer = good;
  longer.resize(good.size() + (1 << 20), 0);
  EXPECT_TRUE(parses(longer));
  // Deeply nested JSON must not overflow the stack.
  auto deep = with_header(R"({"t":)" + std::string(100000, '[') + std::string(100000, ']') + "}", 0);
  EXPECT_FALSE(parses(deep));
}

// Seeded corruptions of a valid file: every parse ends in success or hoidini::Error.
TEST(SafeTensorsFuzz, ByteFlips) {
  const auto good = small_file();
  const uint64_t hl = header_length(good);
  nn::Rng rng(11);
  int ok = 0;
  for (int it = 0; it < 4000; ++it) {
    auto bytes = good;
    const int flips = 1 + static_cast<int>(rng.uniform_int(3));
    for (int k = 0; k < flips; ++k) {
      // Half of the flips land in the JSON header, where they do the most damage.
      const size_t at = rng.uniform() < 0.5
                            ? 8 + static_cast<size_t>(rng.uniform_int(static_cast<int64_t>(hl)))
                            : static_cast<size_t>(rng.uniform_int(static_cast<int64_t>(good.size())));
      bytes[at] ^= static_cast<uint8_t>(1 + rng.uniform_int(255));
    }
    ok += parses(std::move(bytes));
  }
  // Flips of tensor data and of JSON whitespace keep the file valid: both outcomes occur.
  EXPECT_GT(ok, 20);
  EXPECT_LT(ok, 3980);
}

TEST(SafeTensorsFuzz, HeaderLengths) {
  const auto good = small_file();
  const uint64_t hl = header_length(good);
  nn::Rng rng(12);
  const uint64_t size = good.size(), limit = 100ull << 20;
  // Off by one either way, the whole file, the limit, and far beyond it.
  std::vector<uint64_t> lengths = {0,          1,          7,        hl - 1,   hl,    hl + 1,
                                   hl + 8,     size - 8,   size - 7, size,     limit, limit + 1,
                                   1ull << 32, 1ull << 63, ~0ull,    ~0ull - 7};
  for (int it = 0; it < 2000; ++it) {
    const int kind = static_cast<int>(rng.uniform_int(3));
    if (kind == 0) lengths.push_back(rng.next_u64());
    if (kind == 1)
      lengths.push_back(static_cast<uint64_t>(rng.uniform_int(static_cast<int64_t>(good.size()) + 16)));
    if (kind == 2) lengths.push_back(rng.next_u64() >> rng.uniform_int(64));
  }
  int ok = 0;
  for (uint64_t n : lengths) {
    auto bytes = good;
    std::memcpy(bytes.data(), &n, 8);
    ok += parses(std::move(bytes));
  }
  // The exact length is valid, and so are the ones that only drop trailing padding spaces.
  EXPECT_GE(ok, 1);
}

// Random headers from a generator that mostly writes sensible entries and sometimes breaks one:
// wrong dtypes, negative/huge/fractional shapes, overlapping/reversed/out-of-range offsets,
// non-string metadata, non-object entries.
TEST(SafeTensorsFuzz, HeaderEdits) {
  nn::Rng rng(13);
  const char* dtypes[] = {"F16", "BF16", "F32", "F64", "I8", "U8", "BOOL", "I16", "I32", "I64"};
  const size_t sizes[] = {2, 2, 4, 8, 1, 1, 1, 2, 4, 8};
  int ok = 0, clean = 0, clean_ok = 0;
  for (int it = 0; it < 3000; ++it) {
    nlohmann::ordered_json h = nlohmann::ordered_json::object();
    bool broken = false;
    auto maybe = [&](double p) {
      const bool b = rng.uniform() < p;
      broken |= b;
      return b;
    };
    if (rng.uniform() < 0.5) {
      h["__metadata__"] = {{"format", "pt"}};
      if (maybe(0.1)) h["__metadata__"]["n"] = rng.uniform_int(10);
      if (maybe(0.05)) h["__metadata__"]["o"] = {{"a", "b"}};
      if (maybe(0.05)) h["__metadata__"] = nlohmann::ordered_json::array({"a"});
    }
    uint64_t offset = 0;
    const int n = static_cast<int>(rng.uniform_int(5));
    // Names in random order relative to the offsets (the reader sees them sorted by name).
    std::vector<int> names(n);
    for (int t = 0; t < n; ++t) names[t] = t;
    for (int t = n - 1; t > 0; --t) std::swap(names[t], names[rng.uniform_int(t + 1)]);
    for (int t = 0; t < n; ++t) {
      const int di = static_cast<int>(rng.uniform_int(10));
      nlohmann::ordered_json shape = nlohmann::ordered_json::array();
      uint64_t numel = 1;
      for (int r = static_cast<int>(rng.uniform_int(4)); r > 0; --r) {
        const int64_t dim = rng.uniform_int(4);
        shape.push_back(dim);
        numel *= static_cast<uint64_t>(dim);
      }
      uint64_t begin = offset, end = offset + numel * sizes[di];
      offset = end;
      nlohmann::ordered_json e = {{"dtype", dtypes[di]}, {"shape", shape}, {"data_offsets", {begin, end}}};
      if (maybe(0.03)) e["dtype"] = "F31";
      if (maybe(0.02)) e["dtype"] = 7;
      if (maybe(0.03)) e["shape"].push_back(-1 - rng.uniform_int(3));
      if (maybe(0.03)) e["shape"].push_back(rng.next_u64());
      if (maybe(0.02)) e["shape"].push_back(1.5);
      if (maybe(0.03)) e["data_offsets"] = {end, begin + (end == begin)};
      if (maybe(0.03)) e["data_offsets"] = {begin + 1 + rng.uniform_int(8), end + 1 + rng.uniform_int(8)};
      if (maybe(0.03)) e["data_offsets"] = {rng.next_u64(), rng.next_u64()};
      if (maybe(0.02)) e["data_offsets"] = {begin > 0 ? begin - 1 : 0, end > 0 ? end - 1 : 0};
      if (maybe(0.02)) e["data_offsets"][1] = -static_cast<int64_t>(end);
      if (maybe(0.02)) e.erase(rng.uniform() < 0.5 ? "shape" : "data_offsets");
      if (maybe(0.02)) e = rng.uniform() < 0.5 ? nlohmann::ordered_json(3) : nlohmann::ordered_json("x");
      h["t" + std::to_string(names[t])] = e;
    }
    std::string text = h.dump();
    if (maybe(0.02) && !text.empty())
      text.resize(static_cast<size_t>(rng.uniform_int(static_cast<int64_t>(text.size()))));
    // Sometimes a shorter data section than the offsets promise.
    const uint64_t data = maybe(0.05) && offset > 0 ? offset - 1 : offset;
    const bool parsed = parses(with_header(text, data));
    ok += parsed;
    if (!broken) {
      ++clean;
      clean_ok += parsed;
    }
  }
  // Every unbroken header is valid and must parse; the broken ones exercise the error paths.
  EXPECT_EQ(clean_ok, clean);
  EXPECT_GT(clean, 500);
  EXPECT_LT(ok, 3000);
}

}  // namespace
}  // namespace hoidini::test

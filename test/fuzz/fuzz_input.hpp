#pragma once

// Shared by the libFuzzer targets (test/fuzz/*_fuzz.cpp, built with clang by scripts/fuzz.sh) and by their replay in
// the catkin gcc build (test/unit/fuzz_regressions_ros_test.cpp), which has no clang headers: so no
// FuzzedDataProvider, but this small reader and a writer that encodes seeds in the same format.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace ilg_fuzz {

/// Thrown by ILG_FUZZ_CHECK: a documented property of a core result does not hold. It is no core::Error, so the
/// fuzzer reports it (uncaught exception -> abort) and the replay test fails on it.
class InvariantViolation : public std::logic_error {
 public:
  explicit InvariantViolation(const std::string& what) : std::logic_error(what) {}
};

#define ILG_FUZZ_CHECK(cond, what)                                                                                  \
  do {                                                                                                              \
    if (!(cond))                                                                                                    \
      throw ::ilg_fuzz::InvariantViolation(std::string(__FILE__) + ":" + std::to_string(__LINE__) + ": " + (what) + \
                                           " (" #cond ")");                                                         \
  } while (0)

/// Special values a tagged real can take: what bad messages carry (NaN, infinities, extremes, tiny steps).
inline double specialReal(uint8_t k) {
  static const double kSpecials[] = {std::numeric_limits<double>::quiet_NaN(),
                                     std::numeric_limits<double>::infinity(),
                                     -std::numeric_limits<double>::infinity(),
                                     0.0,
                                     -0.0,
                                     1e-30,
                                     -1e-30,
                                     1e9,
                                     -1e9,
                                     1e30,
                                     -1e30,
                                     std::numeric_limits<double>::denorm_min(),
                                     std::numeric_limits<double>::max(),
                                     std::numeric_limits<double>::lowest(),
                                     2147483648.0};
  return kSpecials[k % (sizeof(kSpecials) / sizeof(kSpecials[0]))];
}

/// Reads values from the fuzz input front to back; past the end every value is 0 (so every input decodes).
class ByteReader {
 public:
  ByteReader(const uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  std::size_t remaining() const { return size_ - pos_; }
  const uint8_t* here() const { return data_ + pos_; }

  uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  uint16_t u16() { return static_cast<uint16_t>(u8() | (u8() << 8)); }
  uint32_t u32() { return static_cast<uint32_t>(u16()) | (static_cast<uint32_t>(u16()) << 16); }
  uint64_t u64() { return static_cast<uint64_t>(u32()) | (static_cast<uint64_t>(u32()) << 32); }
  int32_t i32() { return static_cast<int32_t>(u32()); }
  bool boolean() { return (u8() & 1) != 0; }
  /// In [0, n) (0 when n == 0).
  uint32_t below(uint32_t n) { return n == 0 ? 0 : u32() % n; }
  double raw() {
    const uint64_t bits = u64();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  /// Tag byte < 240: a value in [lo, hi] (32-bit fraction follows); 240..254: a special value; 255: any 8 bytes.
  double real(double lo, double hi) {
    const uint8_t tag = u8();
    if (tag < 240) return lo + (hi - lo) * (static_cast<double>(u32()) / 4294967295.0);
    if (tag < 255) return specialReal(static_cast<uint8_t>(tag - 240));
    return raw();
  }
  /// Takes n bytes (fewer at the end).
  std::vector<uint8_t> bytes(std::size_t n) {
    n = std::min(n, remaining());
    std::vector<uint8_t> out(data_ + pos_, data_ + pos_ + n);
    pos_ += n;
    return out;
  }
  std::vector<uint8_t> rest() { return bytes(remaining()); }

 private:
  const uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// Encodes values the way ByteReader decodes them (seed generation).
class ByteWriter {
 public:
  void u8(uint8_t v) { out_.push_back(v); }
  void u16(uint16_t v) {
    u8(static_cast<uint8_t>(v));
    u8(static_cast<uint8_t>(v >> 8));
  }
  void u32(uint32_t v) {
    u16(static_cast<uint16_t>(v));
    u16(static_cast<uint16_t>(v >> 16));
  }
  void u64(uint64_t v) {
    u32(static_cast<uint32_t>(v));
    u32(static_cast<uint32_t>(v >> 32));
  }
  void i32(int32_t v) { u32(static_cast<uint32_t>(v)); }
  void boolean(bool v) { u8(v ? 1 : 0); }
  void below(uint32_t v) { u32(v); }
  void raw(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof v);
    u64(bits);
  }
  /// Exact value (tag 255 + its bits): seeds should decode to what they say.
  void real(double v) {
    u8(255);
    raw(v);
  }
  void bytes(const void* p, std::size_t n) {
    const uint8_t* b = static_cast<const uint8_t*>(p);
    out_.insert(out_.end(), b, b + n);
  }
  const std::vector<uint8_t>& data() const { return out_; }

 private:
  std::vector<uint8_t> out_;
};

/// A named seed input of a target.
struct Seed {
  std::string name;
  std::vector<uint8_t> data;
};

}  // namespace ilg_fuzz

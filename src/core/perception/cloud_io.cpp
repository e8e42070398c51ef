#include "interaction_lane_grid/core/perception/cloud_io.hpp"

#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

[[noreturn]] void fail(const char* who, const std::string& path, const std::string& why) {
  throw Error(std::string(who) + ": " + path + ": " + why);
}

std::string readAll(const char* who, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(who, path, std::string("cannot open (") + std::strerror(errno) + ")");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(who, path, "read error");
  return bytes;
}

/// Where a PCD field lands in CloudPoint.
enum class Target { kSkip, kX, kY, kZ, kIntensity, kRing, kTime };

struct PcdField {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::size_t count = 1;
  std::size_t offset = 0;  ///< Byte offset in a binary record.
  Target target = Target::kSkip;
};

bool parseSize(const std::string& token, std::size_t* out) {
  if (token.empty() || token[0] == '-') return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(token.c_str(), &end, 10);
  if (errno != 0 || end == token.c_str() || *end != '\0') return false;
  *out = static_cast<std::size_t>(v);
  return true;
}

/// One binary value of a PCD field, converted to double.
double decode(const char* p, char type, std::size_t size) {
  switch (type) {
    case 'F':
      if (size == 4) {
        float v;
        std::memcpy(&v, p, 4);
        return v;
      } else {
        double v;
        std::memcpy(&v, p, 8);
        return v;
      }
    case 'U': {
      std::uint64_t v = 0;  // little-endian, as PCL writes it on every platform it supports
      std::memcpy(&v, p, size);
      return static_cast<double>(v);
    }
    default: {  // 'I'
      std::uint64_t raw = 0;
      std::memcpy(&raw, p, size);
      if (size < 8 && (raw >> (8 * size - 1)) != 0) raw |= ~std::uint64_t{0} << (8 * size);  // sign-extend
      std::int64_t v;
      std::memcpy(&v, &raw, 8);
      return static_cast<double>(v);
    }
  }
}

void store(CloudPoint* pt, Target target, double v) {
  switch (target) {
    case Target::kX:
      pt->x = static_cast<float>(v);
      break;
    case Target::kY:
      pt->y = static_cast<float>(v);
      break;
    case Target::kZ:
      pt->z = static_cast<float>(v);
      break;
    case Target::kIntensity:
      pt->intensity = static_cast<float>(v);
      break;
    case Target::kRing:
      pt->ring = static_cast<std::uint16_t>(std::isfinite(v) && v >= 0 && v <= 65535 ? v : 0);
      break;
    case Target::kTime:
      pt->time = static_cast<float>(v);
      break;
    case Target::kSkip:
      break;
  }
}

}  // namespace

PointCloudView LoadedCloud::view() const {
  PointCloudView v = PointCloudView::of(points.data(), points.size());
  if (has_ring) v.ring_offset = static_cast<int>(offsetof(CloudPoint, ring));
  if (has_time) v.time_offset = static_cast<int>(offsetof(CloudPoint, time));
  if (has_intensity) v.intensity_offset = static_cast<int>(offsetof(CloudPoint, intensity));
  return v;
}

LoadedCloud readPcd(const std::string& path) {
  constexpr const char* kWho = "readPcd";
  const std::string bytes = readAll(kWho, path);

  std::vector<PcdField> fields;
  bool have_size = false, have_type = false;
  std::size_t width = 0, height = 1, points = 0;
  bool have_width = false, have_points = false;
  std::string data_kind;
  std::size_t pos = 0;
  int line_no = 0;
  while (data_kind.empty()) {
    if (pos >= bytes.size()) fail(kWho, path, "header ends without a DATA line");
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    std::string line = bytes.substr(pos, eol - pos);
    pos = std::min(eol + 1, bytes.size());
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    std::vector<std::string> values;
    for (std::string t; ls >> t;) values.push_back(t);
    const std::string where = "header line " + std::to_string(line_no) + " (" + key + ")";
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      fields.clear();
      for (const auto& name : values) {
        PcdField f;
        f.name = name;
        fields.push_back(f);
      }
    } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      if (values.size() != fields.size()) {
        fail(kWho, path,
             where + ": " + std::to_string(values.size()) + " values for " + std::to_string(fields.size()) + " FIELDS");
      }
      for (std::size_t i = 0; i < values.size(); ++i) {
        if (key == "TYPE") {
          if (values[i].size() != 1 || std::strchr("FUI", values[i][0]) == nullptr) {
            fail(kWho, path, where + ": unknown type '" + values[i] + "'");
          }
          fields[i].type = values[i][0];
        } else {
          std::size_t v = 0;
          if (!parseSize(values[i], &v) || v == 0) fail(kWho, path, where + ": bad value '" + values[i] + "'");
          (key == "SIZE" ? fields[i].size : fields[i].count) = v;
        }
      }
      if (key == "SIZE") have_size = true;
      if (key == "TYPE") have_type = true;
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::size_t v = 0;
      if (values.size() != 1 || !parseSize(values[0], &v)) fail(kWho, path, where + ": expected one count");
      if (key == "WIDTH") {
        width = v;
        have_width = true;
      } else if (key == "HEIGHT") {
        height = v;
      } else {
        points = v;
        have_points = true;
      }
    } else if (key == "DATA") {
      if (values.size() != 1) fail(kWho, path, where + ": expected ascii or binary");
      data_kind = values[0];
    } else {
      fail(kWho, path, where + ": unknown header key");
    }
  }
  if (fields.empty() || !have_size || !have_type) fail(kWho, path, "header lacks FIELDS, SIZE or TYPE");
  if (!have_width) fail(kWho, path, "header lacks WIDTH");
  if (!have_points) points = width * height;
  if (points != width * height) {
    fail(kWho, path, "POINTS " + std::to_string(points) + " != WIDTH * HEIGHT " + std::to_string(width * height));
  }

  LoadedCloud cloud;
  cloud.width = width;
  cloud.height = height;
  bool has_x = false, has_y = false, has_z = false;
  std::size_t record = 0;
  for (auto& f : fields) {
    const bool size_ok =
        f.type == 'F' ? (f.size == 4 || f.size == 8) : (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8);
    if (!size_ok) fail(kWho, path, "field " + f.name + ": unsupported size " + std::to_string(f.size));
    f.offset = record;
    record += f.size * f.count;
    if (f.count != 1) continue;  // arrays (padding "_", histograms) are skipped
    if (f.name == "x") f.target = Target::kX;
    if (f.name == "y") f.target = Target::kY;
    if (f.name == "z") f.target = Target::kZ;
    if (f.name == "intensity" || f.name == "i") f.target = Target::kIntensity;
    if ((f.name == "ring" || f.name == "channel") && f.type != 'F') f.target = Target::kRing;
    if (f.name == "time" && f.type == 'F') f.target = Target::kTime;
    has_x = has_x || f.target == Target::kX;
    has_y = has_y || f.target == Target::kY;
    has_z = has_z || f.target == Target::kZ;
    cloud.has_intensity = cloud.has_intensity || f.target == Target::kIntensity;
    cloud.has_ring = cloud.has_ring || f.target == Target::kRing;
    cloud.has_time = cloud.has_time || f.target == Target::kTime;
  }
  if (!has_x || !has_y || !has_z) fail(kWho, path, "FIELDS lacks x, y or z (single-count)");

  cloud.points.resize(points);
  if (data_kind == "binary") {
    const std::size_t available = bytes.size() - pos;
    if (available / record < points) {
      fail(kWho, path,
           "truncated binary data: " + std::to_string(available) + " bytes for " + std::to_string(points) +
               " points of " + std::to_string(record) + " bytes");
    }
    const char* base = bytes.data() + pos;
    for (std::size_t i = 0; i < points; ++i) {
      const char* rec = base + i * record;
      CloudPoint& pt = cloud.points[i];
      for (const auto& f : fields) {
        if (f.target != Target::kSkip) store(&pt, f.target, decode(rec + f.offset, f.type, f.size));
      }
    }
  } else if (data_kind == "ascii") {
    const char* p = bytes.c_str() + pos;  // std::string keeps a terminating NUL: strtod stops there
    for (std::size_t i = 0; i < points; ++i) {
      CloudPoint& pt = cloud.points[i];
      for (const auto& f : fields) {
        for (std::size_t c = 0; c < f.count; ++c) {
          while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') ++p;
          char* end = nullptr;
          const double v = std::strtod(p, &end);
          if (end == p) {
            fail(kWho, path,
                 "ascii data: point " + std::to_string(i) + " field " + f.name +
                     (*p == '\0' ? ": file ends early" : ": not a number"));
          }
          p = end;
          if (c == 0) store(&pt, f.target, v);
        }
      }
    }
  } else if (data_kind == "binary_compressed") {
    fail(kWho, path, "DATA binary_compressed is not supported (convert with pcl_convert_pcd_ascii_binary)");
  } else {
    fail(kWho, path, "unknown DATA kind '" + data_kind + "'");
  }
  return cloud;
}

LoadedCloud readKittiBin(const std::string& path) {
  constexpr const char* kWho = "readKittiBin";
  const std::string bytes = readAll(kWho, path);
  if (bytes.size() % 16 != 0) {
    fail(kWho, path, "size " + std::to_string(bytes.size()) + " bytes is not a multiple of 16 (float32 x y z i)");
  }
  LoadedCloud cloud;
  const std::size_t n = bytes.size() / 16;
  cloud.points.resize(n);
  cloud.width = n;
  cloud.height = 1;
  cloud.has_intensity = true;
  for (std::size_t i = 0; i < n; ++i) {
    float v[4];
    std::memcpy(v, bytes.data() + 16 * i, sizeof(v));
    CloudPoint& pt = cloud.points[i];
    pt.x = v[0];
    pt.y = v[1];
    pt.z = v[2];
    pt.intensity = v[3];
  }
  return cloud;
}

LoadedCloud readCloud(const std::string& path) {
  const auto endsWith = [&](const char* suffix) {
    const std::size_t n = std::strlen(suffix);
    return path.size() >= n && path.compare(path.size() - n, n, suffix) == 0;
  };
  if (endsWith(".pcd")) return readPcd(path);
  if (endsWith(".bin")) return readKittiBin(path);
  throw Error("readCloud: " + path + ": unknown extension (expected .pcd or .bin)");
}

}  // namespace core
}  // namespace interaction_lane_grid

#pragma once
// Strict text-to-number for command lines and parameters: the whole text must be the number ("12abc", "", " 1"
// and out-of-range values are not), so a mistyped lane id or option never reads as another value.

#include <cctype>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace interaction_lane_grid::core {

/// The whole of @p text as a 64-bit integer, or nothing.
inline std::optional<std::int64_t> parseInt64(const std::string& text) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text.front()))) return std::nullopt;
  try {
    std::size_t used = 0;
    const long long v = std::stoll(text, &used);
    if (used == text.size()) return static_cast<std::int64_t>(v);
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

}  // namespace interaction_lane_grid::core

// SPDX-License-Identifier: LGPL-3.0-or-later
#include <fmt/format.h>
#include <rendergirl/error.h>
#include <rendergirl/parse.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <system_error>
#include <vector>

namespace rg {
namespace {

std::string_view Trim(std::string_view s) {
  auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

/// The number in `text`, or the reason it is none.
struct Parsed {
  float value = 0.0f;
  const char* problem = nullptr;
};

// std::from_chars rather than strtof/stof: those follow LC_NUMERIC, which a GUI
// toolkit may set to a locale whose decimal point is a comma.
Parsed ParseNumber(std::string_view text) {
  std::string_view s = Trim(text);
  // from_chars takes no '+'; strtof did, and scripts write "+1".
  const bool plus = !s.empty() && s.front() == '+';
  if (plus) s.remove_prefix(1);
  if (s.empty() || (plus && s.front() == '-')) return {0.0f, "is not a number"};
  double d = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), d, std::chars_format::general);
  if (end != s.data() + s.size() || (ec != std::errc() && ec != std::errc::result_out_of_range))
    return {0.0f, "is not a number"};
  if (ec == std::errc::result_out_of_range) return {0.0f, "is out of range"};
  if (!std::isfinite(d)) return {0.0f, "is not a finite number"};
  if (std::fabs(d) > std::numeric_limits<float>::max()) return {0.0f, "is out of range"};
  return {static_cast<float>(d), nullptr};
}

std::vector<std::string_view> SplitCommas(std::string_view s) {
  std::vector<std::string_view> parts;
  size_t start = 0;
  for (;;) {
    const size_t comma = s.find(',', start);
    parts.push_back(s.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) return parts;
    start = comma + 1;
  }
}

}  // namespace

float ParseFloat(std::string_view what, std::string_view text) {
  const Parsed p = ParseNumber(text);
  if (p.problem) throw Error(fmt::format("{}: '{}' {}", what, text, p.problem));
  return p.value;
}

Vec3 ParseVec3(std::string_view what, std::string_view text) {
  const std::vector<std::string_view> parts = SplitCommas(text);
  if (parts.size() != 3) throw Error(fmt::format("{}: expected X,Y,Z but got '{}'", what, text));
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    const std::string_view part = parts[static_cast<size_t>(i)];
    const Parsed p = ParseNumber(part);
    if (p.problem) throw Error(fmt::format("{}: '{}' {} (in '{}')", what, Trim(part), p.problem, text));
    v[i] = p.value;
  }
  return v;
}

std::string FormatVec3(Vec3 v) {
  return fmt::format("{:.6g}, {:.6g}, {:.6g}", v.x, v.y, v.z);
}

}  // namespace rg

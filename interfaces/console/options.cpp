// SPDX-License-Identifier: LGPL-3.0-or-later
#include "options.h"

#include <rendergirl/error.h>
#include <rendergirl/parse.h>
#include <rendergirl/settings.h>

#include <fmt/format.h>

#include <sstream>
#include <vector>

namespace rg::console {
namespace {

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(s);
  while (std::getline(in, part, sep)) parts.push_back(part);
  if (!s.empty() && s.back() == sep) parts.emplace_back();
  return parts;
}

}  // namespace

LightSpec ParseLight(const std::string& text) {
  const std::string option = "--light";
  auto fields = Split(text, ':');
  if (fields.size() < 2) throw Error(fmt::format("{}: expected KIND:... but got '{}'", option, text));
  LightSpec spec;
  const std::string& kind = fields[0];
  size_t next = 2;
  if (kind == "point") {
    spec.light.type = Light::Type::Point;
    spec.light.position = ParseVec3(option, fields[1]);
  } else if (kind == "sun") {
    spec.light.type = Light::Type::Sun;
    spec.light.direction = ParseVec3(option, fields[1]);
    if (Length(spec.light.direction) == 0.0f) throw Error(fmt::format("{}: sun direction is zero in '{}'", option, text));
    spec.light.intensity = 3.14159265f;
  } else if (kind == "spot") {
    if (fields.size() < 3) throw Error(fmt::format("{}: spot needs spot:X,Y,Z:TX,TY,TZ, got '{}'", option, text));
    spec.light.type = Light::Type::Spot;
    spec.light.position = ParseVec3(option, fields[1]);
    Vec3 target = ParseVec3(option, fields[2]);
    spec.light.direction = target - spec.light.position;
    if (Length(spec.light.direction) == 0.0f)
      throw Error(fmt::format("{}: spot position and target coincide in '{}'", option, text));
    next = 3;
  } else {
    throw Error(fmt::format("{}: unknown light kind '{}' (expected point, sun or spot) in '{}'", option, kind, text));
  }
  if (fields.size() > next) spec.light.color = ParseVec3(option, fields[next]);
  if (fields.size() > next + 1) {
    spec.light.intensity = ParseFloat("--light intensity", fields[next + 1]);
    spec.hasIntensity = true;
    if (spec.light.intensity < 0.0f) throw Error(fmt::format("{}: negative intensity in '{}'", option, text));
  }
  if (kind == "sun") spec.hasIntensity = true;
  if (kind == "spot" && fields.size() > next + 2) {
    float cone = ParseFloat("--light cone", fields[next + 2]);
    if (!(cone > 0.0f && cone <= 90.0f))
      throw Error(fmt::format("{}: spot cone {} out of range (0, 90] in '{}'", option, cone, text));
    spec.light.outerConeDeg = cone;
    spec.light.innerConeDeg = cone * 0.8f;
  }
  if (fields.size() > next + (kind == "spot" ? 3 : 2))
    throw Error(fmt::format("{}: too many fields in '{}'", option, text));
  return spec;
}

uint32_t ParseAovs(const std::string& text) {
  uint32_t flags = kAovNone;
  for (const auto& name : Split(text, ',')) {
    if (name == "depth") flags |= kAovDepth;
    else if (name == "normal") flags |= kAovNormal;
    else if (name == "object") flags |= kAovObject;
    else if (name == "triangle") flags |= kAovTriangle;
    else throw Error(fmt::format("--aov: unknown AOV '{}' (expected depth, normal, object, triangle)", name));
  }
  return flags;
}

}  // namespace rg::console

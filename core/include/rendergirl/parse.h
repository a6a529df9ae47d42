// SPDX-License-Identifier: LGPL-3.0-or-later
// The text form of numbers and vectors in every front end's options and fields.
#pragma once

#include <rendergirl/math.h>

#include <string>
#include <string_view>

namespace rg {

/// Parses a decimal number ("1.5", "-2", "3e2", a leading '+'; spaces around it
/// allowed), the same in every locale. Throws rg::Error naming `what` (the
/// option or field) and the text when it is not a number, not finite ("inf",
/// "nan") or outside the float range.
float ParseFloat(std::string_view what, std::string_view text);

/// Parses "X,Y,Z" (spaces around each number allowed), each number as
/// ParseFloat does. Throws rg::Error naming `what` and the text otherwise.
Vec3 ParseVec3(std::string_view what, std::string_view text);

/// "x, y, z" with up to 6 significant digits, which ParseVec3 reads back.
std::string FormatVec3(Vec3 v);

}  // namespace rg

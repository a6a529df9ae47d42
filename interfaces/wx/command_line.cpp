// SPDX-License-Identifier: LGPL-3.0-or-later
#include "command_line.h"

#include <rendergirl/error.h>
#include <rendergirl/limits.h>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <filesystem>
#include <string_view>

namespace rg::wx {
namespace {

constexpr std::array<std::string_view, 21> kValueOptions = {
    "orbit", "pan", "zoom", "open", "save", "screenshot", "width", "height", "spp", "max-depth", "bvh",
    "spatial-splits", "device",
    "camera-pos", "camera-target", "camera-up", "fov", "light-pos", "light-color", "light-intensity", "world"};
constexpr std::array<std::string_view, 5> kFlagSteps = {"render", "start-render", "cancel", "frame", "auto-intensity"};

bool Contains(auto& list, std::string_view name) { return std::find(list.begin(), list.end(), name) != list.end(); }

}  // namespace

CommandLine ParseCommandLine(const std::vector<std::string>& args) {
  CommandLine cl;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg.rfind("--", 0) != 0) {
      cl.steps.push_back({"open", arg});
      continue;
    }
    std::string name = arg.substr(2), value;
    const size_t eq = name.find('=');
    const bool inlineValue = eq != std::string::npos;
    if (inlineValue) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const bool takesValue = Contains(kValueOptions, name) || name == "config";
    if (takesValue && !inlineValue) {
      if (i + 1 >= args.size()) throw Error(fmt::format("--{} needs a value (see --help)", name));
      value = args[++i];
    } else if (!takesValue && inlineValue) {
      throw Error(fmt::format("--{} takes no value (see --help)", name));
    }
    if (name == "config") cl.configPath = value;
    else if (name == "quit-after") cl.quitAfter = true;
    else if (name == "verbose") cl.verbose = true;
    else if (name == "help") cl.help = true;
    else if (Contains(kValueOptions, name) || Contains(kFlagSteps, name)) cl.steps.push_back({name, value});
    else throw Error(fmt::format("unknown option '{}' (see --help)", arg));
  }
  return cl;
}

std::string Usage() {
  return fmt::format(R"(usage: rendergirl-wx [SCENE.obj] [options]

Opens the RenderGirl window. Options run in the order given, each as the
matching control of the window would (a scripted session):
  --open PATH             open an OBJ (also a bare argument)
  --width W --height H    image size, 1..{} a side
  --spp N                 samples per pixel, 1..{}
  --max-depth N           bounce depth, 0..{}
  --bvh paper|sah|ordered|wide
  --spatial-splits on|off bottom levels with spatial splits (not paper)
  --device INDEX|NAME|gpu|cpu|all   (or a list: 0,1 | gpu,cpu)
  --camera-pos X,Y,Z --camera-target X,Y,Z --camera-up X,Y,Z --fov DEGREES
  --frame                 frame the scene (the "Frame scene" button)
  --orbit DX,DY           drag on the picture by DX, DY pixels (as the mouse does)
  --pan DX,DY             Shift+drag on the picture by DX, DY pixels
  --zoom STEPS            turn the mouse wheel by STEPS notches (negative: away)
  --light-pos X,Y,Z --light-color R,G,B (linear)
  --light-intensity I     (turns automatic intensity off)   --auto-intensity
  --world R,G,B           background and ambient colour (linear)
  --render                render and wait for it
  --start-render          start a render without waiting
  --cancel                cancel the render once it has made progress, and wait
  --save PATH             save the last render (.png, .jpg, .bmp or .exr)
  --screenshot PATH       save a PNG of the window
  --quit-after            close after the last step; exit status 1 if a step failed
  --config PATH           settings file (default $XDG_CONFIG_HOME/rendergirl/rendergirl-wx.ini)
  --verbose               copy the log pane to stderr
Errors are shown in a dialog and printed to stderr as "error: ..." lines.
)",
                     kMaxImageSide, kMaxSamplesPerPixel, kMaxDepth);
}

std::string DefaultConfigPath() {
  std::filesystem::path base = ".";
  if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg && *xdg) base = xdg;
  else if (const char* home = std::getenv("HOME"); home && *home) base = std::filesystem::path(home) / ".config";
  return (base / "rendergirl" / "rendergirl-wx.ini").string();
}

}  // namespace rg::wx

// SPDX-License-Identifier: LGPL-3.0-or-later
// The app's command line: a scripted session of the same actions the window
// offers (open, set fields, render, save, screenshot), run in order.
#pragma once

#include <string>
#include <vector>

namespace rg::wx {

/// One action of a scripted session: an option without its "--" and its value.
struct ScriptStep {
  std::string option;
  std::string value;
};

/// What the command line asked for.
struct CommandLine {
  std::vector<ScriptStep> steps;
  std::string configPath;  ///< --config; empty for the default (see DefaultConfigPath)
  bool quitAfter = false;  ///< close once the steps ran; exit status 1 if any failed
  bool verbose = false;    ///< copy the log pane to stderr
  bool help = false;
};

/// Parses argv[1..]. A bare argument opens that OBJ. Throws rg::Error naming
/// an unknown option or a missing value.
CommandLine ParseCommandLine(const std::vector<std::string>& args);

/// The --help text.
std::string Usage();

/// $XDG_CONFIG_HOME/rendergirl/rendergirl-wx.ini, else ~/.config/rendergirl/rendergirl-wx.ini.
std::string DefaultConfigPath();

}  // namespace rg::wx

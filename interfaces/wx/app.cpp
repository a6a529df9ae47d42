// SPDX-License-Identifier: LGPL-3.0-or-later
// rendergirl-wx: the desktop front end. Parses the command line, routes the
// core's log to the window and shuts the facades down after the window closes.
#include "command_line.h"
#include "main_frame.h"

#include <rendergirl/error.h>
#include <rendergirl/facades.h>
#include <rendergirl/log.h>

#include <wx/app.h>
#include <wx/image.h>
#include <wx/msgdlg.h>

#include <cstdio>
#include <string>
#include <vector>

namespace rg::wx {

/// The application object.
class App : public wxApp {
 public:
  explicit App(CommandLine commandLine) : m_commandLine(std::move(commandLine)) {}

  bool OnInit() override {
    SetAppName("rendergirl-wx");
    SetVendorName("RenderGirl");
    wxInitAllImageHandlers();
    SetLogLevel(LogLevel::Info);
    // The sink runs on whichever thread logs; the line is handed to the UI thread.
    SetLogSink([this](LogLevel level, std::string_view message) {
      std::string text(message);
      CallAfter([this, level, text] {
        if (m_frame) m_frame->AppendLog(level, text);
      });
    });
    m_frame = new MainFrame(m_commandLine);
    m_frame->Bind(wxEVT_DESTROY, [this](wxWindowDestroyEvent& e) {
      if (e.GetEventObject() == m_frame) {
        m_exitCode = m_frame->ExitCode();
        m_frame = nullptr;
      }
      e.Skip();
    });
    m_frame->Show();
    CallAfter([this] {
      if (m_frame) m_frame->StartScript();
    });
    return true;
  }

  int OnExit() override {
    SetLogSink({});
    return wxApp::OnExit();
  }

  int OnRun() override {
    const int code = wxApp::OnRun();
    return code != 0 ? code : m_exitCode;
  }

  bool OnExceptionInMainLoop() override {
    // An action that escaped its own handler: report it and keep the window.
    try {
      throw;
    } catch (const std::exception& e) {
      wxMessageBox(wxString::FromUTF8(e.what()), "RenderGirl error", wxOK | wxICON_ERROR);
    }
    return true;
  }

 private:
  CommandLine m_commandLine;
  MainFrame* m_frame = nullptr;
  int m_exitCode = 0;
};

}  // namespace rg::wx

int main(int argc, char** argv) {
  // The command line is read before wx starts, so --help and a bad option
  // exit 0 and 1 as the console does, without opening a window.
  std::vector<std::string> args(argv + 1, argv + argc);
  rg::wx::CommandLine commandLine;
  try {
    commandLine = rg::wx::ParseCommandLine(args);
  } catch (const rg::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  if (commandLine.help) {
    std::fputs(rg::wx::Usage().c_str(), stdout);
    return 0;
  }
  wxApp::SetInstance(new rg::wx::App(std::move(commandLine)));
  return wxEntry(argc, argv);
}

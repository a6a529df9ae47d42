// SPDX-License-Identifier: LGPL-3.0-or-later
// rendergirl-wx run for real (under Xvfb, see CMakeLists.txt) through its
// scripted command line, which presses the same actions as the window's
// buttons. Saved images are compared with the console's render of the same
// scene, camera, light, size and samples; the window's screenshot must show
// that render.
#include <rendergirl/frame.h>
#include <rendergirl/image_io.h>

#include <rendergirl/error.h>
#include <rendergirl/limits.h>

#include "camera_control.h"
#include "support/image_compare.h"
#include "support/run_program.h"
#include "support/test_paths.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <wx/image.h>
#include <wx/init.h>
#include <wx/log.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#ifndef RG_CONSOLE_PATH
#error "the gui tests compare with the rendergirl console"
#endif

namespace rg {
namespace {

using Result = test::ProgramResult;
using test::ReadWholeFile;

std::string Quote(const std::string& s) { return "'" + s + "'"; }

// Runs `program args` with stdout and stderr kept; a hung app is stopped by
// timeout(1) (exit 124) rather than hanging the suite.
Result RunProgram(const std::string& program, const std::string& args, const std::string& dir,
                  const std::string& env = "") {
  return test::RunProgram(program, args, dir, env, 60);
}

// The app never touches the user's settings: each run gets a settings file
// (and XDG_CONFIG_HOME) inside the test's folder.
Result RunApp(const std::string& args, const std::string& dir) {
  return RunProgram(RG_WX_APP_PATH, "--config " + Quote(dir + "/settings.ini") + " " + args, dir,
             "XDG_CONFIG_HOME=" + Quote(dir + "/xdg"));
}

std::string Cornell() { return Quote(test::BundledScene("cornell_box/cornell_box.obj")); }

// scripts/render_default.sh's view of the box, small and with few samples.
constexpr int kWidth = 160, kHeight = 120, kSpp = 4;
const std::string kView = "--camera-pos 278,273,-800 --camera-target 278,273,0 --fov 39";
const std::string kConsoleLight = "--light point:278,500,280";
const std::string kAppLight = "--light-pos 278,500,280";
const std::string kSize =
    "--width " + std::to_string(kWidth) + " --height " + std::to_string(kHeight) + " --spp " + std::to_string(kSpp);

// Renders the same view with the console to dir/console.EXT.
std::string ConsoleRender(const std::string& dir, const std::string& ext) {
  const std::string out = dir + "/console" + ext;
  Result r = RunProgram(RG_CONSOLE_PATH, "render " + Cornell() + " -o " + Quote(out) + " " + kSize + " " + kView + " " +
                                      kConsoleLight, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  return out;
}

// wx's image readers, without a display.
wxImage Load8Bit(const std::string& path) {
  static wxInitializer init;
  static bool handlers = (wxInitAllImageHandlers(), true);
  (void)handlers;
  wxLogNull quiet;
  wxImage image;
  image.LoadFile(wxString::FromUTF8(path));
  return image;
}

// Largest channel difference of `b` from `a` at (ax, ay) / (bx, by).
int PixelDiff(const wxImage& a, int ax, int ay, const wxImage& b, int bx, int by) {
  const unsigned char* p = a.GetData() + 3 * (static_cast<size_t>(ay) * a.GetWidth() + ax);
  const unsigned char* q = b.GetData() + 3 * (static_cast<size_t>(by) * b.GetWidth() + bx);
  int d = 0;
  for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(static_cast<int>(p[c]) - static_cast<int>(q[c])));
  return d;
}

struct Placement {
  int x = -1, y = -1;
  double matching = 0.0;  ///< fraction of the render's pixels found within tolerance
};

// Looks for `render` drawn 1:1 anywhere inside `shot`: a grid of 64 pixels
// screens each offset, the best candidate is then compared in full.
Placement FindInScreenshot(const wxImage& shot, const wxImage& render, int tolerance) {
  Placement best;
  const int w = render.GetWidth(), h = render.GetHeight();
  for (int oy = 0; oy + h <= shot.GetHeight(); ++oy)
    for (int ox = 0; ox + w <= shot.GetWidth(); ++ox) {
      bool candidate = true;
      for (int gy = 0; gy < 8 && candidate; ++gy)
        for (int gx = 0; gx < 8 && candidate; ++gx) {
          const int x = (2 * gx + 1) * w / 16, y = (2 * gy + 1) * h / 16;
          candidate = PixelDiff(render, x, y, shot, ox + x, oy + y) <= tolerance;
        }
      if (!candidate) continue;
      size_t good = 0;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) good += PixelDiff(render, x, y, shot, ox + x, oy + y) <= tolerance;
      const double matching = static_cast<double>(good) / (static_cast<double>(w) * h);
      if (matching > best.matching) best = {ox, oy, matching};
    }
  return best;
}

// The app and the console run the same kernels on the same device, so their
// PNGs agree to the last bit in practice; the thresholds leave room only for a
// different rounding of one channel step (sRGB-encoded units, as in
// docs/TESTING.md): RMSE <= 0.002, at most 0.1% of pixels off by more than 1/255.
constexpr double kRmse = 0.002;
constexpr double kStep = 1.0 / 255.0 + 1e-6;
constexpr double kFractionOver = 0.001;

void ExpectMatchesConsole(const Frame& app, const Frame& console) {
  ASSERT_EQ(app.width, console.width);
  ASSERT_EQ(app.height, console.height);
  test::ImageDiff d = test::CompareImages(app, console, kStep);
  EXPECT_LE(d.rmse, kRmse);
  EXPECT_LE(d.fractionOver, kFractionOver);
}

// One scripted session: open, set the view, render, save in every format,
// screenshot, quit. The checks below share it.
class WxSession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    s_dir = test::TempDir("gui_session_" + std::to_string(getpid()));
    s_console = ConsoleRender(s_dir, ".png");
    s_consoleExr = ConsoleRender(s_dir, ".exr");
    s_app = RunApp("--open " + Cornell() + " " + kSize + " " + kView + " " + kAppLight + " --render" +
                       " --save " + Quote(s_dir + "/app.png") + " --save " + Quote(s_dir + "/app.jpg") +
                       " --save " + Quote(s_dir + "/app.bmp") + " --save " + Quote(s_dir + "/app.exr") +
                       " --screenshot " + Quote(s_dir + "/window.png") + " --quit-after --verbose",
                   s_dir);
  }
  static std::string s_dir, s_console, s_consoleExr;
  static Result s_app;
};
std::string WxSession::s_dir, WxSession::s_console, WxSession::s_consoleExr;
Result WxSession::s_app;

TEST_F(WxSession, ExitsZeroWithoutErrors) {
  EXPECT_EQ(s_app.code, 0) << s_app.err;
  EXPECT_EQ(s_app.err.find("error:"), std::string::npos) << s_app.err;
  EXPECT_NE(s_app.err.find("rendered 160 x 120 at 4 spp"), std::string::npos) << s_app.err;
}

TEST_F(WxSession, SavedPngMatchesConsole) {
  Frame app = ReadPng(s_dir + "/app.png");
  Frame console = ReadPng(s_console);
  ExpectMatchesConsole(app, console);
  // Not a flat image: the walls differ from the floor by far more than the threshold.
  test::ImageDiff flat = test::CompareImages(console, [&] {
    Frame f = console;
    for (size_t i = 0; i < f.rgba.size(); ++i) f.rgba[i] = console.rgba[i % 4];
    return f;
  }(), kStep);
  EXPECT_GT(flat.rmse, 0.1);
}

TEST_F(WxSession, SavedExrMatchesConsole) {
  Frame app = ReadExr(s_dir + "/app.exr");
  Frame console = ReadExr(s_consoleExr);
  ASSERT_EQ(app.rgba.size(), console.rgba.size());
  double worst = 0.0;
  for (size_t i = 0; i < app.rgba.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(app.rgba[i] - console.rgba[i]) / std::max(1.0f, std::abs(console.rgba[i]))));
  // The render tests' device-to-device allowance (docs/TESTING.md).
  EXPECT_LE(worst, 1e-3);
}

TEST_F(WxSession, BmpIsThePngAndJpegIsClose) {
  wxImage png = Load8Bit(s_dir + "/app.png"), bmp = Load8Bit(s_dir + "/app.bmp"), jpg = Load8Bit(s_dir + "/app.jpg");
  ASSERT_TRUE(png.IsOk() && bmp.IsOk() && jpg.IsOk());
  ASSERT_EQ(bmp.GetSize(), png.GetSize());
  ASSERT_EQ(jpg.GetSize(), png.GetSize());
  int bmpWorst = 0;
  double jpgSquares = 0.0;
  for (int y = 0; y < png.GetHeight(); ++y)
    for (int x = 0; x < png.GetWidth(); ++x) {
      bmpWorst = std::max(bmpWorst, PixelDiff(png, x, y, bmp, x, y));
      for (int c = 0; c < 3; ++c) {
        const double d = (png.GetData()[3 * (y * png.GetWidth() + x) + c] -
                          jpg.GetData()[3 * (y * png.GetWidth() + x) + c]) / 255.0;
        jpgSquares += d * d;
      }
    }
  EXPECT_EQ(bmpWorst, 0);
  // JPEG at quality 95: RMSE 0.015 measured on this image; 0.03 allows other libjpeg builds.
  EXPECT_LE(std::sqrt(jpgSquares / (3.0 * png.GetWidth() * png.GetHeight())), 0.03);
}

TEST_F(WxSession, ScreenshotShowsTheRender) {
  wxImage shot = Load8Bit(s_dir + "/window.png");
  wxImage render = Load8Bit(s_console);
  ASSERT_TRUE(shot.IsOk()) << "no screenshot at " << s_dir << "/window.png";
  ASSERT_TRUE(render.IsOk());
  // The whole window, not only the picture.
  EXPECT_GE(shot.GetWidth(), 640);
  EXPECT_GE(shot.GetHeight(), 480);
  // On a 24-bit screen the picture is drawn 1:1 from the same 8-bit pixels.
  Placement p = FindInScreenshot(shot, render, 2);
  std::printf("render found at (%d, %d) of the %d x %d screenshot, %.2f%% of its pixels matching\n", p.x, p.y,
              shot.GetWidth(), shot.GetHeight(), 100.0 * p.matching);
  EXPECT_GE(p.matching, 0.99) << "render not found in the window screenshot (best " << p.matching << " at " << p.x
                              << ", " << p.y << ")";
}

class WxErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = test::TempDir(std::string("gui_errors_") + ::testing::UnitTest::GetInstance()->current_test_info()->name() +
                        "_" + std::to_string(getpid()));
  }
  std::string dir;
};

TEST_F(WxErrors, MissingObjIsReportedAndTheLastImageKept) {
  const std::string missing = dir + "/no_such_scene.obj";
  Result r = RunApp("--open " + Cornell() + " " + kSize + " " + kView + " " + kAppLight + " --render --open " +
                        Quote(missing) + " --save " + Quote(dir + "/kept.png") + " --render --save " +
                        Quote(dir + "/again.png") + " --quit-after",
                    dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("error: Cannot open the scene: cannot open '" + missing + "'"), std::string::npos) << r.err;
  // The failed open left the render in place, and it still saves; the scene
  // stayed too, so rendering again gives the same image.
  const Frame console = ReadPng(ConsoleRender(dir, ".png"));
  ExpectMatchesConsole(ReadPng(dir + "/kept.png"), console);
  ExpectMatchesConsole(ReadPng(dir + "/again.png"), console);
}

TEST_F(WxErrors, EmptyObjRendersTheWorldColour) {
  const std::string empty = dir + "/empty.obj";
  std::ofstream(empty) << "# nothing here\n";
  Result r = RunApp("--open " + Quote(empty) + " --width 24 --height 16 --world 0.2,0.1,0.05 --render --save " +
                        Quote(dir + "/empty.png") + " --quit-after",
                    dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + empty + " holds no geometry"), std::string::npos) << r.err;
  const Frame f = ReadPng(dir + "/empty.png");
  ASSERT_EQ(f.width, 24u);
  for (size_t i = 0; i < f.rgba.size(); i += 4) {
    // One 8-bit step of sRGB near these values is below 0.003 in linear terms.
    ASSERT_NEAR(f.rgba[i], 0.2f, 0.003f);
    ASSERT_NEAR(f.rgba[i + 1], 0.1f, 0.003f);
    ASSERT_NEAR(f.rgba[i + 2], 0.05f, 0.003f);
  }
}

TEST_F(WxErrors, MalformedObjNamesFileAndLine) {
  const std::string bad = dir + "/bad.obj";
  std::ofstream(bad) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
  Result r = RunApp("--open " + Quote(bad) + " --render --quit-after", dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("error: Cannot open the scene: " + bad + ":4:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("vertex index 9 is out of range"), std::string::npos) << r.err;
  // Rendering with no scene is refused with its own message, not a crash.
  EXPECT_NE(r.err.find("error: open a scene before rendering"), std::string::npos) << r.err;
}

TEST_F(WxErrors, UnknownDeviceIsReported) {
  Result r = RunApp("--open " + Cornell() + " --width 32 --height 24 --device no_such_device --render --quit-after",
                    dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("error: Render failed: unknown device 'no_such_device'; available devices:"),
            std::string::npos)
      << r.err;
}

TEST_F(WxErrors, BadFieldsAndSavesAreReported) {
  // The app's bounds are the core's (rendergirl/limits.h): the largest side is
  // accepted, one more is refused, and so on for samples and depth.
  const std::string side = std::to_string(kMaxImageSide);
  Result r = RunApp("--save " + Quote(dir + "/early.png") + " --open " + Cornell() +
                        " --camera-pos 1,2 --width 0 --width " + side + " --width " + std::to_string(kMaxImageSide + 1) +
                        " --spp " + std::to_string(kMaxSamplesPerPixel + 1) + " --max-depth " +
                        std::to_string(kMaxDepth + 1) + " --max-depth " + std::to_string(kMaxDepth) +
                        " --width 32 --height 24 --camera-target 278,273,0"
                        " --camera-pos 278,273,0 --render --camera-pos 278,273,-800 --render --save " +
                        Quote(dir + "/out.tiff") + " --quit-after",
                    dir);
  EXPECT_EQ(r.code, 1) << r.err;
  for (const std::string& expected :
       {std::string("error: nothing has been rendered yet"), std::string("error: --camera-pos: expected X,Y,Z but got '1,2'"),
        fmt::format("error: --width: 0 is out of range [1, {}]", kMaxImageSide),
        fmt::format("error: --width: {} is out of range [1, {}]", kMaxImageSide + 1, kMaxImageSide),
        fmt::format("error: --spp: {} is out of range [1, {}]", kMaxSamplesPerPixel + 1, kMaxSamplesPerPixel),
        fmt::format("error: --max-depth: {} is out of range [0, {}]", kMaxDepth + 1, kMaxDepth),
        std::string("error: camera position and target are the same point (278, 273, 0)"),
        std::string("error: cannot save '"), std::string("unknown image extension")})
    EXPECT_NE(r.err.find(expected), std::string::npos) << expected << "\n" << r.err;
  EXPECT_EQ(r.err.find("error: --width: " + side + " "), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("error: --max-depth: " + std::to_string(kMaxDepth) + " "), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/early.png"));
}

TEST_F(WxErrors, UnknownOptionExitsOne) {
  Result r = RunApp("--no-such-option", dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("error: unknown option '--no-such-option'"), std::string::npos) << r.err;
}

TEST_F(WxErrors, SpatialSplitsRenderTheSameImageAndBadValuesAreRefused) {
  // Spatial splits change the tree, not the hits: the console's image without them.
  Result r = RunApp("--open " + Cornell() + " " + kSize + " " + kView + " " + kAppLight +
                        " --bvh wide --spatial-splits on --render --save " + Quote(dir + "/spatial.png") +
                        " --spatial-splits maybe --quit-after --verbose",
                    dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("bvh wide with spatial splits"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("error: --spatial-splits: expected on or off but got 'maybe'"), std::string::npos) << r.err;
  ExpectMatchesConsole(ReadPng(dir + "/spatial.png"), ReadPng(ConsoleRender(dir, ".png")));
}

TEST(WxSettings, SizeSamplesBvhAndFolderAreRemembered) {
  const std::string dir = test::TempDir("gui_settings_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir + "/renders");
  Result first = RunApp("--open " + Cornell() + " --width 48 --height 36 --spp 2 --bvh paper --spatial-splits on "
                        "--render --save " + Quote(dir + "/renders/first.exr") + " --quit-after",
                        dir);
  ASSERT_EQ(first.code, 0) << first.err;
  const std::string ini = ReadWholeFile(dir + "/settings.ini");
  EXPECT_NE(ini.find("SpatialSplits=1"), std::string::npos) << ini;
  EXPECT_NE(ini.find("SaveDir=" + dir + "/renders"), std::string::npos) << ini;
  EXPECT_NE(ini.find("Bvh=paper"), std::string::npos) << ini;
  EXPECT_NE(ini.find("SaveFormat=3"), std::string::npos) << ini;
  // A second run with no size given renders at the remembered size.
  Result second = RunApp("--open " + Cornell() + " --render --save " + Quote(dir + "/second.png") + " --quit-after",
                         dir);
  ASSERT_EQ(second.code, 0) << second.err;
  Frame f = ReadPng(dir + "/second.png");
  EXPECT_EQ(f.width, 48u);
  EXPECT_EQ(f.height, 36u);
}

TEST(WxSettings, DefaultFileFollowsXdgConfigHome) {
  const std::string dir = test::TempDir("gui_xdg_" + std::to_string(getpid()));
  Result r = RunProgram(RG_WX_APP_PATH, "--width 40 --quit-after", dir, "XDG_CONFIG_HOME=" + Quote(dir + "/xdg"));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string ini = ReadWholeFile(dir + "/xdg/rendergirl/rendergirl-wx.ini");
  EXPECT_NE(ini.find("Width=40"), std::string::npos) << ini;
}

TEST(WxCancel, CancelledRenderKeepsThePreviousImage) {
  const std::string dir = test::TempDir("gui_cancel_" + std::to_string(getpid()));
  // Minutes of work on a CPU device (about 268 million samples); cancelled
  // after its first launch, so the small render before it stays the image.
  Result r = RunApp("--open " + Cornell() + " " + kSize + " " + kView + " " + kAppLight +
                        " --render --width 1024 --height 1024 --spp 256 --start-render --cancel --save " +
                        Quote(dir + "/kept.png") + " --quit-after --verbose",
                    dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("render cancelled; the previous image is kept"), std::string::npos) << r.err;
  Frame kept = ReadPng(dir + "/kept.png");
  ExpectMatchesConsole(kept, ReadPng(ConsoleRender(dir, ".png")));
}

// The mouse's camera moves, driven through the picture's own drag and wheel
// handling (--orbit and --zoom are a drag and wheel notches on the picture).
TEST(WxMouse, OrbitAndZoomMoveTheCameraAsDocumented) {
  const std::string dir = test::TempDir("gui_mouse_" + std::to_string(getpid()));
  // 75 px right is 30 degrees about the up axis, the camera swinging to +X
  // (the scene turns with the mouse); 2 notches bring it to 0.85^2 of the distance.
  Result r = RunApp("--open " + Cornell() + " " + kSize + " " + kView + " " + kAppLight +
                        " --orbit 75,0 --zoom 2 --render --save " + Quote(dir + "/moved.png") + " --quit-after",
                    dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const double distance = 800.0 * 0.85 * 0.85;
  const double x = 278.0 + distance * 0.5, z = -distance * std::sqrt(3.0) / 2.0;
  const std::string expected = dir + "/expected.png";
  ASSERT_EQ(RunProgram(RG_CONSOLE_PATH, "render " + Cornell() + " -o " + Quote(expected) + " " + kSize +
                                            " --camera-pos " + std::to_string(x) + ",273," + std::to_string(z) +
                                            " --camera-target 278,273,0 --fov 39 " + kConsoleLight, dir)
                .code,
            0);
  const Frame moved = ReadPng(dir + "/moved.png");
  // The reference tests' budget (docs/TESTING.md): the printed position rounds
  // the camera's last bits, which may flip a pixel centre on an edge.
  test::ImageDiff d = test::CompareImages(moved, ReadPng(expected), 0.1);
  EXPECT_LE(d.rmse, 0.01);
  EXPECT_LE(d.fractionOver, 0.005);
  // And the move is no small change: the unmoved view is far from it.
  test::ImageDiff fromStart = test::CompareImages(moved, ReadPng(ConsoleRender(dir, ".png")), 0.1);
  EXPECT_GT(fromStart.rmse, 0.05);
}

TEST(WxMouse, PanMovesPositionAndTargetTogether) {
  const std::string dir = test::TempDir("gui_pan_" + std::to_string(getpid()));
  // 16 px of a 120 px tall picture at fov 39 and distance 800: the view slides
  // 16 * 2 * 800 * tan(19.5 deg) / 120 world units along the camera's right (-X).
  Result r = RunApp("--open " + Cornell() + " " + kSize + " " + kView + " " + kAppLight + " --render --pan 16,0" +
                        " --render --save " + Quote(dir + "/panned.png") + " --quit-after",
                    dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const double shift = 16.0 * 2.0 * 800.0 * std::tan(19.5 * 3.14159265358979 / 180.0) / 120.0;
  const std::string x = std::to_string(278.0 + shift);
  const std::string expected = dir + "/expected.png";
  ASSERT_EQ(RunProgram(RG_CONSOLE_PATH, "render " + Cornell() + " -o " + Quote(expected) + " " + kSize +
                                            " --camera-pos " + x + ",273,-800 --camera-target " + x +
                                            ",273,0 --fov 39 " + kConsoleLight, dir)
                .code,
            0);
  test::ImageDiff d = test::CompareImages(ReadPng(dir + "/panned.png"), ReadPng(expected), 0.1);
  EXPECT_LE(d.rmse, 0.01);
  EXPECT_LE(d.fractionOver, 0.005);
}

TEST(WxCamera, OrbitKeepsTargetAndDistanceAndStopsAtThePole) {
  Camera c;
  c.position = {0, 0, 10};
  c.target = {0, 0, 0};
  Camera o = wx::Orbit(c, 90.0f, 0.0f);
  EXPECT_NEAR(o.position.x, -10.0f, 1e-4f);
  EXPECT_NEAR(o.position.z, 0.0f, 1e-4f);
  EXPECT_NEAR(Length(o.position - o.target), 10.0f, 1e-4f);
  // A drag down (positive pitch) raises the camera to look down on the target.
  Camera tilted = wx::Orbit(c, 0.0f, 30.0f);
  EXPECT_NEAR(tilted.position.y, 5.0f, 1e-3f);
  EXPECT_NEAR(tilted.position.z, 10.0f * std::sqrt(3.0f) / 2.0f, 1e-3f);
  // A huge pitch stops 1 degree short of straight above, so the view never flips.
  Camera up = wx::Orbit(c, 0.0f, 500.0f);
  const float angle = std::acos(Dot(Normalize(up.position), Vec3{0, 1, 0})) * 180.0f / 3.14159265f;
  EXPECT_NEAR(angle, 1.0f, 1e-2f);
  EXPECT_NEAR(Length(up.position), 10.0f, 1e-3f);
}

TEST(WxCamera, ZoomNeverReachesTheTarget) {
  Camera c;
  c.position = {0, 0, 10};
  Camera z = wx::Zoom(c, 2.0f);
  EXPECT_NEAR(z.position.z, 10.0f * 0.85f * 0.85f, 1e-4f);
  Camera far = wx::Zoom(c, -1.0f);
  EXPECT_NEAR(far.position.z, 10.0f / 0.85f, 1e-4f);
  Camera close = wx::Zoom(c, 1000.0f);
  EXPECT_GT(Length(close.position - close.target), 0.0f);
}

}  // namespace
}  // namespace rg

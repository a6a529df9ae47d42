// SPDX-License-Identifier: LGPL-3.0-or-later
// Fuzzes the OBJ/MTL loader through its public entry point. The input is an
// OBJ file; a line "#%mtl" splits off an MTL file written beside it as f.mtl
// (the seeds name it with "mtllib f.mtl"). Loading must either succeed or
// throw rg::Error naming the problem; a scene that loaded must hold the
// scene invariants and trace the same in every BVH mode.
#include <rendergirl/error.h>
#include <rendergirl/log.h>
#include <rendergirl/obj_loader.h>

#include "fuzz_common.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace {

std::string WorkDir() {
  static const std::string dir = [] {
    const char* base = std::getenv("TMPDIR");
    std::string templ = std::string(base && *base ? base : "/tmp") + "/rg_fuzz_obj_XXXXXX";
    rg::fuzz::Require(mkdtemp(templ.data()) != nullptr, "a temporary directory");
    return templ;
  }();
  return dir;
}

void Write(const std::string& path, std::string_view bytes) {
  FILE* f = std::fopen(path.c_str(), "wb");
  rg::fuzz::Require(f != nullptr, "writing " + path);
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  rg::SetLogLevel(rg::LogLevel::Error);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kSplit = "\n#%mtl\n";
  const size_t split = input.find(kSplit);
  const std::string dir = WorkDir();
  const std::string obj = dir + "/f.obj", mtl = dir + "/f.mtl";
  Write(obj, input.substr(0, split));
  if (split != std::string_view::npos)
    Write(mtl, input.substr(split + kSplit.size()));
  else
    std::remove(mtl.c_str());

  rg::Scene scene;
  rg::ObjLoadReport report;
  try {
    report = rg::LoadObj(obj, scene);
  } catch (const rg::Error& e) {
    // A refusal must say where: "path:line: ..." or name the file.
    rg::fuzz::Require(std::string_view(e.what()).find(dir) != std::string_view::npos,
                      std::string("the error names the file: ") + e.what());
    rg::fuzz::Require(scene.Triangles().empty() && scene.Vertices().empty(), "a failed load leaves the scene empty");
    return 0;
  }
  rg::fuzz::Require(report.triangles == scene.Triangles().size(), "report counts the scene's triangles");
  rg::fuzz::Require(report.meshes == scene.Meshes().size(), "report counts the scene's meshes");
  rg::fuzz::CheckSceneInvariants(scene);
  rg::fuzz::CheckTracing(scene, {});
  return 0;
}

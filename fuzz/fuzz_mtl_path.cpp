// SPDX-License-Identifier: LGPL-3.0-or-later
// Fuzzes the resolver that turns a name written after mtllib (or a map_*
// statement) into a file path confined to the scene's directory tree
// (rg::ResolveScenePath), and the escaping of the names its messages quote.
// The input's first byte picks the options and the scene directory's
// spelling; the rest is the name. The scene tree holds a file, a
// subdirectory, a link that stays inside, a link that points out and a FIFO,
// with a file beside the tree that must never be reached without permission.
#include <rendergirl/log.h>
#include <rendergirl/obj_loader.h>

#include "fuzz_common.h"

#include <sys/stat.h>
#include <unistd.h>

#include <climits>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace {

struct Tree {
  std::string root;   ///< canonical; holds secret.mtl and scene/
  std::string scene;  ///< canonical scene directory
};

void Touch(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "wb");
  rg::fuzz::Require(f != nullptr, "writing " + path);
  std::fputs("newmtl a\n", f);
  std::fclose(f);
}

const Tree& MakeTree() {
  static const Tree tree = [] {
    const char* base = std::getenv("TMPDIR");
    std::string templ = std::string(base && *base ? base : "/tmp") + "/rg_fuzz_path_XXXXXX";
    rg::fuzz::Require(mkdtemp(templ.data()) != nullptr, "a temporary directory");
    char real[PATH_MAX];
    rg::fuzz::Require(realpath(templ.c_str(), real) != nullptr, "realpath of the temporary directory");
    Tree t{real, std::string(real) + "/scene"};
    rg::fuzz::Require(mkdir(t.scene.c_str(), 0755) == 0, "mkdir scene");
    rg::fuzz::Require(mkdir((t.scene + "/sub").c_str(), 0755) == 0, "mkdir scene/sub");
    Touch(t.root + "/secret.mtl");
    Touch(t.scene + "/a.mtl");
    Touch(t.scene + "/sub/b.mtl");
    rg::fuzz::Require(symlink("sub/b.mtl", (t.scene + "/in.mtl").c_str()) == 0, "symlink in");
    rg::fuzz::Require(symlink("../secret.mtl", (t.scene + "/out.mtl").c_str()) == 0, "symlink out");
    rg::fuzz::Require(symlink("..", (t.scene + "/sub/up").c_str()) == 0, "symlink up (inside)");
    rg::fuzz::Require(symlink("../..", (t.scene + "/sub/upup").c_str()) == 0, "symlink up out");
    rg::fuzz::Require(mkfifo((t.scene + "/pipe.mtl").c_str(), 0600) == 0, "mkfifo");
    return t;
  }();
  return tree;
}

bool Inside(const std::string& base, const std::string& p) {
  return p == base || (p.size() > base.size() && p.compare(0, base.size(), base) == 0 && p[base.size()] == '/');
}

void RequireEscaped(const std::string& text, const char* what) {
  for (unsigned char c : text) rg::fuzz::Require(c >= 0x20 && c != 0x7f, std::string(what) + " holds a raw control byte");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  rg::SetLogLevel(rg::LogLevel::Error);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const Tree& tree = MakeTree();
  const bool allowOutside = data[0] & 1;
  // The scene directory as a caller may spell it: canonical, with a trailing
  // slash, with "." and "sub/.." in it.
  const std::string dirs[4] = {tree.scene, tree.scene + "/", tree.scene + "/./sub/..", tree.root + "/scene/sub/../"};
  const std::string& dir = dirs[(data[0] >> 1) & 3];
  const std::string_view name(reinterpret_cast<const char*>(data + 1), size - 1);

  rg::ScenePathResolution r;
  try {
    r = rg::ResolveScenePath(dir, name, allowOutside);
  } catch (...) {
    rg::fuzz::Require(false, "ResolveScenePath threw");
  }
  using Status = rg::ScenePathResolution::Status;
  if (name.empty() || name.find('\0') != std::string_view::npos)
    rg::fuzz::Require(r.status == Status::Invalid, "an empty name or one with a NUL byte is invalid");
  if (r.status != Status::Ok) {
    rg::fuzz::Require(!r.reason.empty(), "a refusal says why");
    RequireEscaped(r.reason, "the reason");
    return 0;
  }
  rg::fuzz::Require(!r.path.empty() && r.path.front() == '/', "a resolved path is absolute");
  char real[PATH_MAX];
  rg::fuzz::Require(realpath(r.path.c_str(), real) != nullptr && r.path == real,
                    "a resolved path exists and is canonical: " + r.path);
  if (!allowOutside) {
    rg::fuzz::Require(Inside(tree.scene, r.path), "a confined path stays in the scene's directory: " + r.path);
    rg::fuzz::Require(r.path != tree.root + "/secret.mtl", "the file beside the scene is never reached");
  }

  // The escaping used for every name a message quotes.
  const std::string escaped = rg::EscapeExcerpt(name, 1 + data[0] % 80);
  RequireEscaped(escaped, "an escaped excerpt");
  return 0;
}

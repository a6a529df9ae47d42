// SPDX-License-Identifier: LGPL-3.0-or-later
// Hostile and broken inputs to the OBJ loader: FIFOs, devices, junk, huge
// polygons, paths out of the scene's directory, NUL bytes, floods of warnings.
// Each load runs in a child process with a deadline, so a hang is a failure
// of that test and never a stuck run; a crash or exit() is one too.
#include <gtest/gtest.h>
#include <rendergirl/error.h>
#include <rendergirl/log.h>
#include <rendergirl/obj_loader.h>

#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "support/io_test_util.h"
#include "support/test_paths.h"

// GCC names its sanitizers with macros, clang with __has_feature.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define RG_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define RG_TEST_SANITIZED 1
#endif
#endif
#ifndef RG_TEST_SANITIZED
#define RG_TEST_SANITIZED 0
#endif

namespace rg::test {
namespace {

constexpr int kDeadlineSeconds = 20;

/// What a load in the child did.
struct Outcome {
  bool finished = false;  ///< false: killed at the deadline, crashed or exited otherwise
  bool threw = false;     ///< rg::Error (the only exception allowed)
  std::string message;    ///< the error, or the warnings joined by '\n'
  uint32_t triangles = 0, materials = 0;
  size_t warnings = 0;
  double seconds = 0.0;
  std::string how;  ///< for failures: how the child ended
};

void WriteAll(int fd, const std::string& s) {
  size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n <= 0) return;
    done += static_cast<size_t>(n);
  }
}

/// Loads `path` in a forked child and waits at most kDeadlineSeconds.
Outcome LoadInChild(const std::string& path, const ObjLoadOptions& options = {}) {
  Outcome out;
  int fds[2];
  if (::pipe(fds) != 0) {
    out.how = "pipe() failed";
    return out;
  }
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
#if !RG_TEST_SANITIZED
    // A runaway read (the unfixed loader on /dev/zero) ends in bad_alloc at
    // 4 GiB instead of taking the host's memory. (Sanitizers reserve more.)
    const rlimit limit{4ull << 30, 4ull << 30};
    ::setrlimit(RLIMIT_AS, &limit);
#endif
    SetLogLevel(LogLevel::Error);
    std::string reply;
    try {
      Scene scene;
      const ObjLoadReport r = LoadObj(path, scene, options);
      reply = fmt::format("OK {} {} {}\n", r.triangles, r.materials, r.warnings.size());
      for (const std::string& w : r.warnings) reply += w + "\n";
    } catch (const Error& e) {
      reply = std::string("ERR\n") + e.what();
    } catch (const std::exception& e) {
      reply = std::string("OTHER\n") + e.what();
    }
    WriteAll(fds[1], reply);
    ::_exit(0);
  }
  ::close(fds[1]);
  if (pid < 0) {
    ::close(fds[0]);
    out.how = "fork() failed";
    return out;
  }
  std::string reply;
  bool timedOut = false;
  for (;;) {
    const auto left = std::chrono::seconds(kDeadlineSeconds) - (std::chrono::steady_clock::now() - start);
    const int ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(left).count());
    if (ms <= 0) {
      timedOut = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, ms);
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) {
      timedOut = ready == 0;
      break;
    }
    char buffer[4096];
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n <= 0) break;
    reply.append(buffer, static_cast<size_t>(n));
  }
  ::close(fds[0]);
  if (timedOut) ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (timedOut) {
    out.how = fmt::format("still running after {} s (a hang), killed", kDeadlineSeconds);
    return out;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    out.how = WIFSIGNALED(status) ? fmt::format("killed by signal {}", WTERMSIG(status))
                                  : fmt::format("exit({}) from inside the library", WEXITSTATUS(status));
    return out;
  }
  if (reply.rfind("ERR\n", 0) == 0) {
    out.finished = out.threw = true;
    out.message = reply.substr(4);
  } else if (reply.rfind("OK ", 0) == 0) {
    out.finished = true;
    const size_t nl = reply.find('\n');
    std::sscanf(reply.c_str(), "OK %u %u %zu", &out.triangles, &out.materials, &out.warnings);
    out.message = reply.substr(nl + 1);
  } else {
    out.how = "not an rg::Error: " + reply;
  }
  return out;
}

std::string Describe(const Outcome& o) {
  return o.finished ? fmt::format("{} in {:.2f} s: {}", o.threw ? "threw" : "loaded", o.seconds, o.message) : o.how;
}

/// The load must throw rg::Error naming `named`.
void ExpectRefused(const std::string& path, const std::string& named, const std::string& reason = "",
                   const ObjLoadOptions& options = {}) {
  const Outcome o = LoadInChild(path, options);
  ASSERT_TRUE(o.finished) << path << ": " << Describe(o);
  ASSERT_TRUE(o.threw) << path << ": " << Describe(o);
  EXPECT_NE(o.message.find(named), std::string::npos) << o.message;
  if (!reason.empty()) {
    EXPECT_NE(o.message.find(reason), std::string::npos) << o.message;
  }
  EXPECT_EQ(o.message.find('\0'), std::string::npos) << "no raw NUL in messages";
}

const char kSquare[] = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

TEST(RobustInputs, FifoAsObjIsRefusedNotAwaited) {
  const std::string dir = TempDir("robust_fifo_obj");
  const std::string fifo = dir + "/pipe.obj";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ExpectRefused(fifo, fifo, "FIFO");
}

TEST(RobustInputs, FifoAsMtlIsSkippedNotAwaited) {
  const std::string dir = TempDir("robust_fifo_mtl");
  ASSERT_EQ(::mkfifo((dir + "/pipe.mtl").c_str(), 0600), 0);
  const std::string obj = WriteTextFile(dir, "s.obj", "mtllib pipe.mtl\n" + std::string(kSquare) + "f 1 2 3\n");
  const Outcome o = LoadInChild(obj);
  ASSERT_TRUE(o.finished && !o.threw) << Describe(o);
  EXPECT_EQ(o.triangles, 1u);
  EXPECT_NE(o.message.find("FIFO"), std::string::npos) << o.message;
}

TEST(RobustInputs, DevicesAreRefusedByName) {
  for (const char* device : {"/dev/zero", "/dev/null", "/dev/urandom"}) ExpectRefused(device, device, "not a regular file");
  // Even when outside paths are allowed, an MTL must be a regular file.
  const std::string dir = TempDir("robust_dev_mtl");
  const std::string obj = WriteTextFile(dir, "s.obj", "mtllib /dev/zero\n" + std::string(kSquare) + "f 1 2 3\n");
  ObjLoadOptions allow;
  allow.allowOutsidePaths = true;
  const Outcome o = LoadInChild(obj, allow);
  ASSERT_TRUE(o.finished && !o.threw) << Describe(o);
  EXPECT_NE(o.message.find("/dev/zero"), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("not a regular file"), std::string::npos) << o.message;
}

TEST(RobustInputs, JunkIsAnErrorNamingTheFile) {
  const std::string dir = TempDir("robust_junk");
  uint64_t x = 88172645463325252ull;
  for (int seed = 0; seed < 16; ++seed) {
    std::string junk(1024 + 512 * seed, '\0');
    for (char& c : junk) {
      x ^= x << 13, x ^= x >> 7, x ^= x << 17;
      c = static_cast<char>(x);
    }
    if (seed % 4 == 1) junk = std::string("\x1f\x8b\x08\x00", 4) + junk;  // a gzip header
    if (seed % 4 == 2)
      for (char& c : junk) c = static_cast<char>(0x20 + (static_cast<unsigned char>(c) % 95));  // printable junk
    if (seed % 4 == 3)
      for (size_t i = 0; i < junk.size(); i += 61) junk[i] = '\n';
    const std::string path = WriteTextFile(dir, fmt::format("junk{}.obj", seed), junk);
    ExpectRefused(path, path);
  }
}

TEST(RobustInputs, HugePolygonsKeepEveryTriangle) {
  const std::string dir = TempDir("robust_huge_polygon");
  // Under ASan, strtol's interceptor measures the rest of the line at every
  // number tinyobjloader reads, so a 100k-vertex face line takes minutes there.
  const uint32_t largest = RG_TEST_SANITIZED ? 20000u : 100000u;
  for (const uint32_t n : {256u, 4097u, largest}) {
    std::string obj;
    obj.reserve(n * 24);
    for (uint32_t i = 0; i < n; ++i) obj += fmt::format("v {} {} 0\n", i % 1000, i / 1000 + (i % 7) * 0.01);
    obj += "f";
    for (uint32_t i = 1; i <= n; ++i) obj += fmt::format(" {}", i);
    obj += "\nf 1 2 3\n";
    const Outcome o = LoadInChild(WriteTextFile(dir, "huge.obj", obj));
    ASSERT_TRUE(o.finished && !o.threw) << n << ": " << Describe(o);
    EXPECT_EQ(o.triangles, n - 2 + 1) << n << "-gon and one triangle after it";
  }
}

TEST(RobustInputs, TraversalPathsAreNotReadNorEchoed) {
  const std::string dir = TempDir("robust_traversal");
  const std::string sub = dir + "/scene";
  ASSERT_EQ(::mkdir(sub.c_str(), 0755), 0);
  ASSERT_EQ(::symlink("/etc/passwd", (sub + "/passwd.mtl").c_str()), 0);
  for (const char* name : {"../../../../../../../../etc/passwd", "/etc/passwd", "/etc/shadow", "/proc/self/environ",
                           "passwd.mtl", "./../scene/../../../../etc/passwd", "/dev/zero"}) {
    const std::string obj = WriteTextFile(sub, "s.obj", fmt::format("mtllib {}\n{}f 1 2 3\n", name, kSquare));
    const Outcome o = LoadInChild(obj);
    ASSERT_TRUE(o.finished && !o.threw) << name << ": " << Describe(o);
    EXPECT_EQ(o.materials, 0u) << name;
    EXPECT_NE(o.message.find("outside the scene's directory"), std::string::npos) << name << ": " << o.message;
    EXPECT_EQ(o.message.find("root:"), std::string::npos) << "file contents echoed: " << o.message;
    EXPECT_EQ(o.message.find("PATH="), std::string::npos) << "environment echoed: " << o.message;
  }
}

TEST(RobustInputs, NulBytesAreRefusedEscaped) {
  const std::string dir = TempDir("robust_nul");
  WriteTextFile(dir, "nul.mtl", std::string("newmtl a\nKd 1 \0 1\n", 18));
  const std::pair<std::string, int> cases[] = {
      {std::string(kSquare) + std::string("f 1 2\0 3\n", 9), 5},
      {std::string("v 0 0 0\0\n", 9) + kSquare + "f 1 2 3\n", 1},
      {std::string(kSquare) + std::string("usemtl a\0b\nf 1 2 3\n", 19), 5},
      {std::string("mtllib a\0.mtl\n", 14) + kSquare + "f 1 2 3\n", 1},
      {"mtllib nul.mtl\n" + std::string(kSquare) + "f 1 2 3\n", 2},  // in the MTL
  };
  int i = 0;
  for (const auto& [content, line] : cases) {
    const std::string path = WriteTextFile(dir, fmt::format("nul{}.obj", i++), content);
    const Outcome o = LoadInChild(path);
    ASSERT_TRUE(o.finished) << Describe(o);
    ASSERT_TRUE(o.threw) << content << ": " << Describe(o);
    EXPECT_NE(o.message.find(fmt::format(":{}: NUL byte", line)), std::string::npos) << o.message;
    EXPECT_NE(o.message.find("\\0"), std::string::npos) << o.message;
    EXPECT_EQ(o.message.find('\0'), std::string::npos) << o.message;
  }
}

TEST(RobustInputs, IndexPast64BitsIsNamedAsWritten) {
  const std::string path = WriteTextFile(TempDir("robust_index"), "i.obj",
                                         std::string(kSquare) + "f 9223372036854775808 1 2\n");
  ExpectRefused(path, "i.obj:5:", "index 9223372036854775808 is out of range");
  const Outcome o = LoadInChild(path);
  EXPECT_EQ(o.message.find("index 0"), std::string::npos) << "not reported as index 0: " << o.message;
}

TEST(RobustInputs, FloodsOfWarningsAreSummarised) {
  const std::string dir = TempDir("robust_flood");
  WriteTextFile(dir, "one.mtl", "newmtl one\n");
  std::string obj = "mtllib one.mtl\n" + std::string(kSquare) + "f 1 2 3\n";
  for (int i = 0; i < 100000; ++i) obj += fmt::format("usemtl m{}\n", i);
  const Outcome o = LoadInChild(WriteTextFile(dir, "flood.obj", obj));
  ASSERT_TRUE(o.finished && !o.threw) << Describe(o);
  EXPECT_LE(o.warnings, 10u) << o.message.substr(0, 2000);
  EXPECT_NE(o.message.find("99995 more like this"), std::string::npos) << o.message.substr(0, 2000);
}

}  // namespace
}  // namespace rg::test

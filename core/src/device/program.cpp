// SPDX-License-Identifier: LGPL-3.0-or-later
#include "device/program.h"

#include <rendergirl/log.h>

#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace rg::detail {
const std::map<std::string, std::string>& EmbeddedKernelSources();
}

namespace rg::cl {
namespace {

namespace fs = std::filesystem;

std::string ReadKernelFile(const std::string& relative) {
  if (const char* dir = std::getenv(kKernelDirEnv); dir && *dir) {
    fs::path p = fs::path(dir) / relative;
    std::ifstream in(p, std::ios::binary);
    if (!in) throw Error(fmt::format("cannot read kernel file '{}' ({} is set)", p.string(), kKernelDirEnv));
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  const auto& sources = detail::EmbeddedKernelSources();
  auto it = sources.find(relative);
  if (it == sources.end()) throw Error(fmt::format("kernel file '{}' is not embedded in this build", relative));
  return it->second;
}

// Inlines #include "x" relative to the including file, each file once: the
// device compiler then needs no include path, embedded or not.
void Resolve(const std::string& relative, std::set<std::string>& seen, std::string& out) {
  if (!seen.insert(relative).second) return;
  std::string text = ReadKernelFile(relative);
  fs::path base = fs::path(relative).parent_path();
  std::istringstream lines(text);
  std::string line;
  int number = 0;
  out += fmt::format("#line 1 \"{}\"\n", relative);
  while (std::getline(lines, line)) {
    ++number;
    size_t pos = line.find_first_not_of(" \t");
    if (pos != std::string::npos && line.compare(pos, 8, "#include") == 0) {
      size_t q1 = line.find('"', pos);
      size_t q2 = q1 == std::string::npos ? q1 : line.find('"', q1 + 1);
      if (q1 != std::string::npos && q2 != std::string::npos) {
        std::string inc = (base / line.substr(q1 + 1, q2 - q1 - 1)).lexically_normal().generic_string();
        Resolve(inc, seen, out);
        out += fmt::format("#line {} \"{}\"\n", number + 1, relative);
        continue;
      }
    }
    out += line;
    out += '\n';
  }
}

uint64_t Fnv1a(const std::string& s, uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

fs::path CacheDir() {
  if (const char* dir = std::getenv(kCacheDirEnv); dir && *dir) {
    if (std::string(dir) == "off") return {};
    return dir;
  }
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return fs::path(xdg) / "rendergirl";
  if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache" / "rendergirl";
  return {};
}

std::string BuildLog(cl_program program, cl_device_id device) {
  size_t size = 0;
  clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, 0, nullptr, &size);
  std::string log(size, '\0');
  if (size) clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, size, log.data(), nullptr);
  while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
  return log;
}

Program TryLoadBinary(cl_context context, cl_device_id device, const fs::path& file, const std::string& options) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return {};
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) return {};
  const unsigned char* data = reinterpret_cast<const unsigned char*>(bytes.data());
  size_t size = bytes.size();
  cl_int status = CL_SUCCESS, err = CL_SUCCESS;
  Program program(clCreateProgramWithBinary(context, 1, &device, &size, &data, &status, &err));
  if (err != CL_SUCCESS || status != CL_SUCCESS || !program) return {};
  if (clBuildProgram(program.Get(), 1, &device, options.c_str(), nullptr, nullptr) != CL_SUCCESS) return {};
  return program;
}

void StoreBinary(cl_program program, const fs::path& file) {
  size_t size = 0;
  if (clGetProgramInfo(program, CL_PROGRAM_BINARY_SIZES, sizeof size, &size, nullptr) != CL_SUCCESS || size == 0)
    return;
  std::string bytes(size, '\0');
  unsigned char* ptr = reinterpret_cast<unsigned char*>(bytes.data());
  if (clGetProgramInfo(program, CL_PROGRAM_BINARIES, sizeof ptr, &ptr, nullptr) != CL_SUCCESS) return;
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  if (ec) return;
  // Write then rename, so a concurrent reader never sees half a binary.
  fs::path tmp = file;
  tmp += fmt::format(".tmp{}", static_cast<unsigned long>(std::chrono::steady_clock::now().time_since_epoch().count()));
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) return;
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) return;
  }
  fs::rename(tmp, file, ec);
  if (ec) fs::remove(tmp, ec);
}

}  // namespace

std::string LoadKernelSource(const std::string& entry) {
  std::set<std::string> seen;
  std::string out;
  Resolve(entry, seen, out);
  return out;
}

BuiltProgram BuildProgram(cl_context context, cl_device_id device, cl_platform_id platform,
                          const std::string& source, const std::string& options) {
  auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  };
  uint64_t key = Fnv1a(source);
  for (const std::string& part :
       {options, DeviceString(device, CL_DEVICE_NAME), DeviceString(device, CL_DEVICE_VERSION),
        DeviceString(device, CL_DRIVER_VERSION), PlatformString(platform, CL_PLATFORM_NAME),
        PlatformString(platform, CL_PLATFORM_VERSION)})
    key = Fnv1a(part + '\x1f', key);
  fs::path dir = CacheDir();
  fs::path file = dir.empty() ? fs::path() : dir / fmt::format("program-{:016x}.bin", key);

  BuiltProgram result;
  if (!file.empty()) {
    result.program = TryLoadBinary(context, device, file, options);
    if (result.program) {
      result.fromCache = true;
      result.buildMs = elapsed();
      LogInfo("kernels loaded from cache {} in {:.1f} ms", file.string(), result.buildMs);
      return result;
    }
  }
  const char* text = source.c_str();
  size_t length = source.size();
  cl_int err = CL_SUCCESS;
  Program program(clCreateProgramWithSource(context, 1, &text, &length, &err));
  Check(err, "clCreateProgramWithSource");
  err = clBuildProgram(program.Get(), 1, &device, options.c_str(), nullptr, nullptr);
  if (err != CL_SUCCESS) {
    std::string log = BuildLog(program.Get(), device);
    throw Error(fmt::format("OpenCL kernel build failed on {} ({}):\n{}", DeviceString(device, CL_DEVICE_NAME),
                            ErrorName(err), log.empty() ? "(the compiler gave no log)" : log),
                err, "clBuildProgram");
  }
  if (!file.empty()) StoreBinary(program.Get(), file);
  result.program = std::move(program);
  result.buildMs = elapsed();
  LogInfo("kernels built in {:.1f} ms", result.buildMs);
  return result;
}

}  // namespace rg::cl

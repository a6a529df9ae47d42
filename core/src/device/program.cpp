// SPDX-License-Identifier: LGPL-3.0-or-later
#include "device/program.h"

#include <rendergirl/log.h>

#include <fmt/format.h>

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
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

uint64_t Fnv1a(std::string_view s, uint64_t h = 1469598103934665603ull) {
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

// Bounds what is read from a cache file: a program binary is a few MiB at
// most, and a file far larger than that is not one of ours.
constexpr uintmax_t kMaxCacheFileBytes = 1ull << 30;
constexpr char kCacheMagic[8] = {'R', 'G', 'P', 'R', 'O', 'G', 'C', '\0'};

void PutU32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutU64(std::string& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
uint64_t GetU64(std::string_view bytes, size_t at) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(static_cast<unsigned char>(bytes[at + i])) << (8 * i);
  return v;
}
uint32_t GetU32(std::string_view bytes, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(bytes[at + i])) << (8 * i);
  return v;
}

uint64_t EntryChecksum(std::string_view header32, std::string_view key, std::string_view binary) {
  return Fnv1a(binary, Fnv1a(key, Fnv1a(header32)));
}

// "; the process may be out of memory (address-space limit N MiB)" when a
// limit is set (ulimit -v), else nothing: clBuildProgram fails that way when
// the compiler cannot allocate, with an empty or unhelpful log.
std::string AddressSpaceNote() {
  const AddressSpace as = QueryAddressSpace();
  if (as.limit == 0) return {};
  return fmt::format("; the process may be out of memory (address-space limit {} MiB, ulimit -v)", as.limit >> 20);
}

// Address space a compile from source takes on top of what is mapped before
// it, with room to spare over what PoCL's LLVM was measured to take for the
// scene kernels (docs/RELIABILITY.md); under less it throws std::bad_alloc,
// asserts or aborts with "LLVM ERROR: out of memory", none of which the
// caller could survive, so it is refused first.
constexpr uint64_t kCompileAddressSpace = 160ull << 20;

// Refuses a compile that cannot fit the address-space limit (ulimit -v).
void CheckCompileFits(cl_device_id device) {
  const AddressSpace as = QueryAddressSpace();
  if (as.limit == 0 || as.Left() >= kCompileAddressSpace) return;
  throw Error(fmt::format(
      "not enough memory to compile the kernels for {}: the compiler needs about {} MiB of address space, {} MiB of "
      "the {} MiB limit is left ({} MiB in use; ulimit -v)",
      DeviceString(device, CL_DEVICE_NAME), kCompileAddressSpace >> 20, as.Left() >> 20, as.limit >> 20,
      as.used >> 20));
}

// Runs clBuildProgram. PoCL's LLVM throws std::bad_alloc out of it when it
// cannot allocate (ulimit -v 350000 to 500000 on a 16 x 16 render), still
// holding the program's lock: releasing that program then blocks forever in
// clReleaseProgram. So a program whose build failed, whichever way, is never
// released here but abandoned (one leaked program per failed build is the
// lesser harm), and an exception from the driver becomes an rg::Error.
cl_int BuildOrAbandon(Program& program, cl_device_id device, const std::string& options) {
  cl_int err = CL_SUCCESS;
  try {
    err = clBuildProgram(program.Get(), 1, &device, options.c_str(), nullptr, nullptr);
  } catch (const std::exception& e) {
    program.Abandon();
    throw Error(fmt::format("OpenCL kernel build ran out of memory on {} ({} inside the driver{})",
                            DeviceString(device, CL_DEVICE_NAME), e.what(), AddressSpaceNote()));
  } catch (...) {
    program.Abandon();
    throw Error(fmt::format("OpenCL kernel build failed on {} (an exception inside the driver{})",
                            DeviceString(device, CL_DEVICE_NAME), AddressSpaceNote()));
  }
  if (err != CL_SUCCESS) program.Abandon();
  return err;
}

struct WriteInjection {
  std::mutex mutex;
  int error = 0;
  size_t afterBytes = 0;
  int remaining = 0;
};
WriteInjection& WriteInjected() {
  static WriteInjection w;
  return w;
}

// Takes the next injected write failure, if one is armed: returns its errno
// and how many bytes may be written first.
int TakeWriteInjection(size_t* afterBytes) {
  WriteInjection& w = WriteInjected();
  std::lock_guard lock(w.mutex);
  if (w.remaining <= 0) return 0;
  --w.remaining;
  *afterBytes = w.afterBytes;
  return w.error;
}

// Reads a cache file. Returns false when there is none (a plain miss); true
// with `why` set when it exists but cannot be read.
bool ReadCacheFile(const fs::path& file, std::string& bytes, std::string& why) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return false;
  const uintmax_t size = fs::file_size(file, ec);
  if (ec) {
    why = fmt::format("cannot stat it: {}", ec.message());
    return true;
  }
  if (size > kMaxCacheFileBytes) {
    why = fmt::format("{} bytes, larger than any program", size);
    return true;
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    why = "cannot open it";
    return true;
  }
  bytes.assign(static_cast<size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (static_cast<uintmax_t>(in.gcount()) != size) {
    why = "cannot read it";
    bytes.clear();
  }
  return true;
}

// Hands a validated binary to the driver. Returns the program, or an empty
// one with `why` set when the driver refuses it.
Program LoadBinary(cl_context context, cl_device_id device, std::string_view binary, const std::string& options,
                   std::string& why) {
  const unsigned char* data = reinterpret_cast<const unsigned char*>(binary.data());
  size_t size = binary.size();
  cl_int status = CL_SUCCESS, err = CL_SUCCESS;
  Program program(clCreateProgramWithBinary(context, 1, &device, &size, &data, &status, &err));
  if (err != CL_SUCCESS || status != CL_SUCCESS || !program) {
    why = fmt::format("the driver refused the binary ({})", ErrorName(err != CL_SUCCESS ? err : status));
    // Released only once it exists and no build ran on it.
    return {};
  }
  if (cl_int b = BuildOrAbandon(program, device, options); b != CL_SUCCESS) {
    why = fmt::format("the driver could not build the binary ({})", ErrorName(b));
    return {};
  }
  return program;
}

// The program's binary for the cache; empty when the driver gives none.
std::string ProgramBinary(cl_program program) {
  size_t size = 0;
  if (clGetProgramInfo(program, CL_PROGRAM_BINARY_SIZES, sizeof size, &size, nullptr) != CL_SUCCESS || size == 0)
    return {};
  std::string bytes(size, '\0');
  unsigned char* ptr = reinterpret_cast<unsigned char*>(bytes.data());
  if (clGetProgramInfo(program, CL_PROGRAM_BINARIES, sizeof ptr, &ptr, nullptr) != CL_SUCCESS) return {};
  return bytes;
}

void StoreBinary(cl_program program, const fs::path& file, const std::string& key) {
  try {
    const std::string binary = ProgramBinary(program);
    if (binary.empty()) return;
    const std::string why = WriteCacheFile(file, EncodeCacheEntry(key, binary));
    if (!why.empty()) LogWarning("cannot write program cache file {}: {}", file.string(), why);
  } catch (const std::exception& e) {  // bad_alloc: the cache is an optimisation
    LogWarning("cannot write program cache file {}: {}", file.string(), e.what());
  }
}

}  // namespace

std::string LoadKernelSource(const std::string& entry) {
  std::set<std::string> seen;
  std::string out;
  Resolve(entry, seen, out);
  return out;
}

std::string EncodeCacheEntry(std::string_view key, std::string_view binary) {
  std::string out;
  out.reserve(kCacheHeaderBytes + key.size() + binary.size());
  out.append(kCacheMagic, sizeof kCacheMagic);
  PutU32(out, kCacheFormatVersion);
  PutU32(out, 0);
  PutU64(out, key.size());
  PutU64(out, binary.size());
  PutU64(out, EntryChecksum(out, key, binary));
  out.append(key);
  out.append(binary);
  return out;
}

std::string DecodeCacheEntry(std::string_view bytes, CacheEntry& entry) {
  entry = CacheEntry{};
  if (bytes.size() < kCacheHeaderBytes)
    return fmt::format("truncated: {} bytes, shorter than the {}-byte header", bytes.size(), kCacheHeaderBytes);
  if (bytes.substr(0, sizeof kCacheMagic) != std::string_view(kCacheMagic, sizeof kCacheMagic))
    return "not a RenderGirl program cache file (bad magic)";
  const uint32_t version = GetU32(bytes, 8);
  if (version != kCacheFormatVersion)
    return fmt::format("cache format version {}, this build reads {}", version, kCacheFormatVersion);
  if (GetU32(bytes, 12) != 0) return "reserved header field is not zero";
  const uint64_t keyLength = GetU64(bytes, 16), binaryLength = GetU64(bytes, 24);
  const uint64_t body = bytes.size() - kCacheHeaderBytes;
  if (binaryLength == 0) return "the entry holds no binary";
  // Compared without adding the lengths, which could wrap.
  if (keyLength > body || binaryLength > body - keyLength)
    return fmt::format("truncated: the header promises a {}-byte key and a {}-byte binary, {} bytes follow it",
                       keyLength, binaryLength, body);
  if (binaryLength != body - keyLength)
    return fmt::format("{} stray bytes after the binary", body - keyLength - binaryLength);
  const std::string_view key = bytes.substr(kCacheHeaderBytes, keyLength);
  const std::string_view binary = bytes.substr(kCacheHeaderBytes + keyLength);
  if (EntryChecksum(bytes.substr(0, 32), key, binary) != GetU64(bytes, 32)) return "checksum mismatch";
  entry.key = key;
  entry.binary = binary;
  return {};
}

void InjectCacheWriteFailure(int error, size_t afterBytes, int count) {
  WriteInjection& w = WriteInjected();
  std::lock_guard lock(w.mutex);
  w.error = error;
  w.afterBytes = afterBytes;
  w.remaining = count;
}

std::string WriteCacheFile(const fs::path& file, std::string_view bytes) {
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  if (ec) return fmt::format("cannot create {}: {}", file.parent_path().string(), ec.message());
  static std::atomic<unsigned> sequence{0};
  fs::path tmp = file;
  tmp += fmt::format(".tmp{}-{}", static_cast<long>(getpid()), sequence.fetch_add(1));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return fmt::format("cannot create {}: {}", tmp.string(), std::strerror(errno));
  // From here every way out that is not the rename removes the temporary.
  struct RemoveUnlessKept {
    const fs::path& path;
    bool keep = false;
    ~RemoveUnlessKept() {
      if (!keep) {
        std::error_code ignored;
        fs::remove(path, ignored);
      }
    }
  } guard{tmp};
  size_t allowed = bytes.size();
  const int injected = TakeWriteInjection(&allowed);
  size_t done = 0;
  int error = 0;
  while (done < bytes.size()) {
    if (injected && done >= allowed) {
      error = injected;
      break;
    }
    const size_t chunk = std::min(bytes.size() - done, injected ? allowed - done : bytes.size() - done);
    const ssize_t n = ::write(fd, bytes.data() + done, chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error = n < 0 ? errno : ENOSPC;
      break;
    }
    done += static_cast<size_t>(n);
  }
  // close() reports what a delayed write could not store (NFS, some FUSE).
  if (::close(fd) != 0 && error == 0) error = errno;
  if (error != 0) return fmt::format("writing {}: {}", tmp.string(), std::strerror(error));
  fs::rename(tmp, file, ec);
  if (ec) return fmt::format("renaming {} to {}: {}", tmp.string(), file.string(), ec.message());
  guard.keep = true;
  return {};
}

BuiltProgram BuildProgram(cl_context context, cl_device_id device, cl_platform_id platform,
                          const std::string& source, const std::string& options) {
  auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  };
  // The full key travels in the cache file and is compared on load; its hash
  // only names the file.
  std::string fullKey = source;
  for (const std::string& part :
       {options, DeviceString(device, CL_DEVICE_NAME), DeviceString(device, CL_DEVICE_VERSION),
        DeviceString(device, CL_DRIVER_VERSION), PlatformString(platform, CL_PLATFORM_NAME),
        PlatformString(platform, CL_PLATFORM_VERSION)}) {
    fullKey += part;
    fullKey += '\x1f';
  }
  const uint64_t key = Fnv1a(fullKey);
  fs::path dir = CacheDir();
  fs::path file = dir.empty() ? fs::path() : dir / fmt::format("program-{:016x}.bin", key);

  BuiltProgram result;
  if (!file.empty()) {
    std::string bytes, why;
    if (ReadCacheFile(file, bytes, why)) {
      CacheEntry entry;
      if (why.empty()) why = DecodeCacheEntry(bytes, entry);
      if (why.empty() && entry.key != fullKey) why = "it holds the program of another key";
      if (why.empty()) result.program = LoadBinary(context, device, entry.binary, options, why);
      if (result.program) {
        result.fromCache = true;
        result.buildMs = elapsed();
        LogInfo("kernels loaded from cache {} in {:.1f} ms", file.string(), result.buildMs);
        return result;
      }
      LogWarning("program cache file {} is not usable ({}); building the kernels and rewriting it", file.string(),
                 why);
    }
  }
  CheckCompileFits(device);
  const char* text = source.c_str();
  size_t length = source.size();
  cl_int err = CL_SUCCESS;
  Program program(clCreateProgramWithSource(context, 1, &text, &length, &err));
  if (err != CL_SUCCESS)
    throw Error(fmt::format("OpenCL call failed: {} ({}) in clCreateProgramWithSource{}", ErrorName(err), err,
                            AddressSpaceNote()),
                err, "clCreateProgramWithSource");
  const cl_program raw = program.Get();
  err = BuildOrAbandon(program, device, options);  // abandons `program` on failure
  if (err != CL_SUCCESS) {
    std::string log;
    try {
      log = BuildLog(raw, device);
    } catch (const std::exception&) {  // bad_alloc: the log is not worth more than the error
    }
    throw Error(fmt::format("OpenCL kernel build failed on {} ({}{}):\n{}", DeviceString(device, CL_DEVICE_NAME),
                            ErrorName(err), AddressSpaceNote(), log.empty() ? "(the compiler gave no log)" : log),
                err, "clBuildProgram");
  }
  if (!file.empty()) StoreBinary(program.Get(), file, fullKey);
  result.program = std::move(program);
  result.buildMs = elapsed();
  LogInfo("kernels built in {:.1f} ms", result.buildMs);
  return result;
}

}  // namespace rg::cl
